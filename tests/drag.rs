//! A disk in the fluid: exponential relaxation with tau = m/(6 pi r eta), and the integrated
//! displacement of a kicked disk against the flow equals Appendix A's Eq. (xmu).

mod common;
use lanes::analysis::kicked_displacement;
use lanes::boundary::{Cell, Vec2};
use lanes::config::{BoundaryKind, IntegratorKind};
use lanes::recipe::Stage;
use lanes::system::System;

#[test]
fn single_disk_relaxes_exponentially() {
    for kind in [IntegratorKind::Gear, IntegratorKind::Verlet] {
        for k in [0usize, 1] {
            let mut cfg = common::config(kind, 0.01);
            cfg.fluid.viscosity = 0.01;
            let mut sys = System::new(Cell::periodic(40.0, 40.0), lanes::recipe::species(&cfg));
            sys.push(k, Vec2::new(20.0, 20.0), Vec2::new(0.3, -0.2));
            let (m, r) = (sys.mass[0], sys.radius[0]);
            let tau = m / (6.0 * std::f64::consts::PI * r * 0.01);
            let steps = (2.0 * tau / 0.01) as u64;
            let (mut d, mut integ) = common::stepper(&cfg, &mut sys, Stage::new(0.8, true, steps));
            let mut worst: f64 = 0.0;
            for _ in 0..steps {
                integ.step(&mut sys, &mut d);
                let exact = (-sys.time / tau).exp();
                worst = worst
                    .max((sys.vel[0].x / 0.3 - exact).abs())
                    .max((sys.vel[0].y / -0.2 - exact).abs());
            }
            // Gear is accurate to dt^2 from its start-up; Verlet's half-step drag is first order.
            let tol = if kind == IntegratorKind::Gear {
                1e-6
            } else {
                1e-3
            };
            assert!(
                worst < tol,
                "{kind:?} species {k}: worst relative error {worst:e} (tau {tau})"
            );
        }
    }
}

#[test]
fn kicked_disk_displacement_matches_appendix_a() {
    for kind in [IntegratorKind::Gear, IntegratorKind::Verlet] {
        let mut cfg = common::config(kind, 0.02);
        cfg.system.boundary = BoundaryKind::LeesEdwards;
        cfg.fluid.flow = "shear".into();
        cfg.fluid.shear_rate = 0.01;
        cfg.fluid.viscosity = 0.01;
        let (vx0, vy0) = (0.05, 0.08);
        let mut sys = System::new(
            Cell::lees_edwards(200.0, 200.0, 0.0),
            lanes::recipe::species(&cfg),
        );
        // At the centre line u = 0, so the kick is the velocity relative to the fluid.
        sys.push(0, Vec2::new(100.0, 100.0), Vec2::new(vx0, vy0));
        let (m, r) = (sys.mass[0], sys.radius[0]);
        let tau = m / (6.0 * std::f64::consts::PI * r * 0.01);
        let steps = (40.0 * tau / 0.02) as u64;
        let (mut d, mut integ) = common::stepper(&cfg, &mut sys, Stage::new(0.8, true, steps));
        let flow = d.forces.flow.clone();
        let mut integral = Vec2::zeros();
        let rel = |s: &System| {
            let mut v = s.vel[0];
            v.x -= lanes::flow::velocity_x(flow.as_ref(), s.pos[0].y, s.time);
            v
        };
        let mut prev = rel(&sys);
        for _ in 0..steps {
            integ.step(&mut sys, &mut d);
            let now = rel(&sys);
            integral += (prev + now) * (0.5 * 0.02);
            prev = now;
        }
        let zeta = kicked_displacement(m, r, 0.01, 0.01, vx0, vy0);
        let err = (integral.norm() - zeta).abs() / zeta;
        assert!(
            err < 0.01,
            "{kind:?}: integral {} vs Eq. (xmu) {zeta}: relative error {err}",
            integral.norm()
        );
    }
}
