//! `advance_by(n)` is `advance` n times, bit for bit, whatever the integrator leaves to the
//! next step in between (Verlet folds each closing half kick into the next opening one): the
//! same state after 60 steps taken one at a time and in runs of 1, 23 and 36 steps, with
//! renumberings inside the runs, for each boundary, flow and integrator, on one thread and on
//! the multi-threaded path.

mod common;
use lanes::config::{BoundaryKind, Config, IntegratorKind};
use lanes::recipe::{self, Stage};
use lanes::system::System;

const STEPS: u64 = 60;

fn config(disks: usize, boundary: BoundaryKind, kind: IntegratorKind) -> Config {
    let mut c = common::standard(disks);
    c.integrator.kind = kind;
    c.integrator.sort_every = 25;
    c.preparation.damped_until = 1.0;
    c.preparation.elastic_until = 1.0;
    c.system.boundary = boundary;
    c.fluid.flow = common::flow_for(boundary);
    c
}

/// The state after `STEPS` steps taken in `runs` (their sum is `STEPS`).
fn stepped(c: &Config, runs: &[u64]) -> System {
    let mut sys = recipe::prepare(c).unwrap();
    let stage = Stage::new(0.8, true, STEPS);
    let mut d = recipe::dynamics(c, &mut sys, stage).unwrap();
    let mut integ = lanes::recipe::integrator(c.integrator.kind);
    integ.setup(&mut sys, &mut d);
    for &n in runs {
        integ.advance_by(&mut sys, &mut d, n);
    }
    assert_eq!(sys.step, STEPS);
    assert!(!sys.in_id_order(), "no renumbering happened");
    sys
}

#[test]
fn advance_by_equals_single_steps() {
    let big = common::large();
    let cases = [
        (800, BoundaryKind::LeesEdwards, IntegratorKind::Verlet),
        (800, BoundaryKind::LeesEdwards, IntegratorKind::LammpsVerlet),
        (800, BoundaryKind::Walls, IntegratorKind::Verlet),
        (800, BoundaryKind::Periodic, IntegratorKind::Verlet),
        (800, BoundaryKind::LeesEdwards, IntegratorKind::Gear),
        (big, BoundaryKind::LeesEdwards, IntegratorKind::Verlet),
        (big, BoundaryKind::Walls, IntegratorKind::Verlet),
    ];
    for (disks, boundary, kind) in cases {
        let c = config(disks, boundary, kind);
        let one_by_one = stepped(&c, &[1; STEPS as usize]);
        let in_runs = stepped(&c, &[1, 23, 36]);
        let same = one_by_one.pos == in_runs.pos
            && one_by_one.vel == in_runs.vel
            && one_by_one.image == in_runs.image
            && one_by_one.id == in_runs.id
            && one_by_one.cell.tilt == in_runs.cell.tilt;
        assert!(same, "{disks} disks, {boundary:?}, {kind:?}: runs differ");
    }
}
