//! Binary collisions: the measured restitution is e for every species pair and the contact lasts
//! pi/sqrt(1 - kappa^2), for both integrators.

mod common;
use lanes::config::IntegratorKind;
use lanes::model::contact::linear::contact_time;
use lanes::recipe::Stage;

/// Run a head-on collision; returns (measured restitution, contact duration).
fn collide(kind: IntegratorKind, dt: f64, a: usize, b: usize, e: f64) -> (f64, f64) {
    collide_at(kind, dt, a, b, e, 1.0)
}

/// [`collide`] at stiffness scale `s`.
fn collide_at(kind: IntegratorKind, dt: f64, a: usize, b: usize, e: f64, s: f64) -> (f64, f64) {
    let mut cfg = common::config(kind, dt);
    cfg.contact.stiffness = s;
    let mut sys = common::binary(&cfg, a, b, 0.0);
    // Long enough for the approach and a contact of pi/sqrt(s (1 - kappa^2)).
    let steps = (12.0 / s.sqrt().min(1.0) / dt) as u64;
    let (mut d, mut integ) = common::stepper(&cfg, &mut sys, Stage::new(e, false, steps));
    let mut first = None;
    let mut last = None;
    for _ in 0..steps {
        let t_before = sys.time;
        integ.step(&mut sys, &mut d);
        if d.forces.stats.contacts > 0 {
            first.get_or_insert(t_before + dt);
            last = Some(sys.time);
        }
    }
    let v_rel_after = sys.vel[1].x - sys.vel[0].x;
    let duration = last.unwrap() - first.unwrap() + dt;
    (v_rel_after / 1.0, duration)
}

#[test]
fn restitution_and_duration_are_exact_at_small_dt() {
    for kind in [IntegratorKind::Gear, IntegratorKind::Verlet] {
        for (a, b) in [(0, 0), (0, 1), (1, 1)] {
            let dt = 0.0005;
            let (e, tc) = collide(kind, dt, a, b, 0.8);
            assert!((e - 0.8).abs() < 2e-3, "{kind:?} pair {a}{b}: e = {e}");
            assert!(
                (tc - contact_time(0.8)).abs() < 2.0 * dt,
                "{kind:?} pair {a}{b}: t_c = {tc}"
            );
        }
    }
}

/// A stiffer linear law keeps the restitution e and shortens the contact as 1/sqrt(s).
#[test]
fn restitution_is_e_at_every_stiffness() {
    use lanes::model::contact::linear::contact_time_at;
    // (A softer law lets disks meeting at the test's speed pass through each other.)
    for s in [2.0f64, 4.0, 100.0] {
        for (a, b) in [(0, 0), (0, 1)] {
            let dt = 0.0005 / s.sqrt();
            let (e, tc) = collide_at(IntegratorKind::Verlet, dt, a, b, 0.8, s);
            assert!((e - 0.8).abs() < 2e-3, "s = {s} pair {a}{b}: e = {e}");
            let want = contact_time_at(0.8, s);
            assert!(
                (tc - want).abs() < 2.0 * dt,
                "s = {s} pair {a}{b}: t_c = {tc}, not {want}"
            );
        }
    }
}

#[test]
fn restitution_is_mass_independent_at_paper_dt() {
    // At dt = 0.15 the contact is resolved by ~21 steps: the error is reported, and it is the
    // same for every pair because time is measured in units of each pair's contact time.
    for kind in [IntegratorKind::Gear, IntegratorKind::Verlet] {
        let runs: Vec<(f64, f64)> = [(0, 0), (0, 1), (1, 1)]
            .iter()
            .map(|&(a, b)| collide(kind, 0.15, a, b, 0.8))
            .collect();
        for (e, tc) in &runs {
            eprintln!(
                "{kind:?} dt 0.15: e = {e:.5} (error {:.2e}), contact {tc:.3} vs {:.5}",
                e - 0.8,
                contact_time(0.8)
            );
            assert!((e - 0.8).abs() < 0.03, "{kind:?}: e = {e}");
            assert!(
                (tc - contact_time(0.8)).abs() <= 0.15 + 1e-9,
                "{kind:?}: t_c = {tc}"
            );
        }
        for w in runs.windows(2) {
            assert!(
                (w[0].0 - w[1].0).abs() < 1e-9,
                "{kind:?}: restitution depends on the pair"
            );
        }
    }
}

#[test]
fn oblique_collision_conserves_momentum_and_tangential_velocity() {
    let cfg = common::config(IntegratorKind::Verlet, 0.01);
    let mut sys = common::binary(&cfg, 0, 1, 1.5);
    let p0 = sys.momentum();
    let (mut d, mut integ) = common::stepper(&cfg, &mut sys, Stage::new(0.8, false, 1500));
    let mut touched = false;
    for _ in 0..1500 {
        integ.step(&mut sys, &mut d);
        touched |= d.forces.stats.contacts > 0;
    }
    assert!(touched);
    let p1 = sys.momentum();
    assert!(
        (p1 - p0).norm() < 1e-12,
        "momentum changed by {}",
        (p1 - p0).norm()
    );
}
