//! `advance_by(n)` is `advance` n times, bit for bit, whatever the integrator leaves to the
//! next step in between (Verlet folds each closing half kick into the next opening one, Gear
//! each corrector into the next predictor): the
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
        (800, BoundaryKind::Walls, IntegratorKind::Gear),
        (800, BoundaryKind::Periodic, IntegratorKind::Gear),
        (big, BoundaryKind::LeesEdwards, IntegratorKind::Verlet),
        (big, BoundaryKind::LeesEdwards, IntegratorKind::Gear),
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

/// The health check runs between the steps Verlet and Gear fold (the state there lacks the
/// closing half kick or the corrector, which the check adds as the integrator would): a run
/// that blows up stops at the same step, with the same words, as with a check that makes every
/// step close.
#[test]
fn the_health_check_between_folded_steps_sees_the_closed_steps() {
    use lanes::observe::{Health, Observer, Trigger, View};
    /// The same check, but not allowed between folded steps.
    struct Closing(Health);
    impl Observer for Closing {
        fn name(&self) -> &'static str {
            "closing health"
        }
        fn observe(&mut self, v: &View) -> lanes::error::Result<()> {
            assert!(
                v.pending.is_none(),
                "a step left open for an observer that needs it closed"
            );
            self.0.observe(v)
        }
    }
    /// A sampler's trigger, so that the steps between are folded.
    struct Idle;
    impl Observer for Idle {
        fn name(&self) -> &'static str {
            "idle"
        }
        fn observe(&mut self, _v: &View) -> lanes::error::Result<()> {
            Ok(())
        }
    }
    // Pairs of small disks meeting head on, far apart at the start: with the model's contact
    // the overlap limit stops the run; with a contact far too stiff for the time step the
    // first collision throws the disks off faster than half the box per step.
    let blow_up = |kind: &str, stiffness: f64, limit: Option<f64>, closing: bool| {
        let kind = format!("integrator.kind=\"{kind}\"");
        let set = ["system.box=[30.0,30.0]".to_string(), kind];
        let mut cfg = Config::load(None, &set).unwrap();
        // (Past the time-step check, which lanes run makes and a Simulation does not.)
        cfg.contact.stiffness = stiffness;
        let mut sys = System::new(recipe::cell(&cfg), recipe::species(&cfg));
        for k in 0..6 {
            let y = 2.5 + 5.0 * k as f64;
            for (x, v) in [(5.0 + 0.3 * k as f64, 2.0), (12.0, -2.0)] {
                let (x, v) = (
                    lanes::boundary::Vec2::new(x, y),
                    lanes::boundary::Vec2::new(v, 0.0),
                );
                sys.push(0, x, v);
            }
        }
        let d = recipe::dynamics(&cfg, &mut sys, Stage::new(0.8, true, 3000)).unwrap();
        let integrator = recipe::integrator(cfg.integrator.kind);
        let mut sim = lanes::simulation::Simulation::new(sys, d, integrator);
        sim.observe(Trigger::Every(50), Box::new(Idle));
        let health = Health::new(limit);
        match closing {
            true => sim.observe(Trigger::Always, Box::new(Closing(health))),
            false => sim.observe(Trigger::Always, Box::new(health)),
        }
        let e = sim.run(3000).expect_err("the run blows up").to_string();
        (e, sim.state.step)
    };
    let model = Config::default().contact.stiffness;
    let cases = [(model, Some(0.5)), (1e12, None)];
    for (kind, (stiffness, limit)) in ["verlet", "gear"]
        .into_iter()
        .flat_map(|k| cases.map(|c| (k, c)))
    {
        let folded = blow_up(kind, stiffness, limit, false);
        let closed = blow_up(kind, stiffness, limit, true);
        assert_eq!(
            folded, closed,
            "{kind}, stiffness {stiffness}, limit {limit:?}"
        );
        assert!(
            folded.0.starts_with("simulation blew up at step"),
            "{}",
            folded.0
        );
        assert!(folded.1 % 50 != 0, "at a folded step: {}", folded.1);
    }
}

/// Between folded steps the forces are those of the held (predicted) state: the drag that
/// Gear's and Verlet's passes set as they move the disks, plus the contacts, is to the bit what
/// a whole evaluation of the forces at that state gives, for every drag form of a box without
/// walls (a sheared flow, a fluid at rest, no drag).
#[test]
fn the_drag_set_by_the_integrators_pass_is_the_force_fields() {
    for kind in [IntegratorKind::Verlet, IntegratorKind::Gear] {
        for (boundary, viscosity) in [
            (BoundaryKind::LeesEdwards, 0.01),
            (BoundaryKind::Periodic, 0.01),
            (BoundaryKind::LeesEdwards, 0.0),
        ] {
            let mut c = config(800, boundary, kind);
            c.fluid.viscosity = viscosity;
            let mut sys = recipe::prepare(&c).unwrap();
            let mut d = recipe::dynamics(&c, &mut sys, Stage::new(0.8, true, STEPS)).unwrap();
            let mut integ = recipe::integrator(kind);
            integ.setup(&mut sys, &mut d);
            let mut compared = 0;
            for k in 0..30 {
                integ.step_then(&mut sys, &mut d, false);
                assert!(integ.pending().is_some(), "{kind:?}: the step left no work");
                let (mut whole, mut d2) = (sys.clone(), d.clone());
                let builds = d2.forces.list.builds;
                d2.forces.compute_at(&mut whole, sys.time);
                // (An evaluation that rebuilds the list sums the contacts in another order.)
                if d2.forces.list.builds == builds {
                    compared += 1;
                    let case = format!("{kind:?} {boundary:?} viscosity {viscosity}: step {k}");
                    assert!(whole.force == sys.force, "{case}");
                }
            }
            assert!(
                compared >= 25,
                "{kind:?} {boundary:?}: {compared} steps compared"
            );
        }
    }
}
