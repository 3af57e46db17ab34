//! The Poiseuille channel: reflecting walls keep an elastic disk's energy and never let a disk
//! through; the flow profile and its shear rate follow the formulas; a uniform state has a flat
//! concentration profile.

mod common;
use lanes::analysis::Strips;
use lanes::boundary::Vec2 as V;
use lanes::boundary::{Cell, Vec2};
use lanes::config::{BoundaryKind, Config, IntegratorKind};
use lanes::recipe::{self, Stage};
use lanes::system::System;

fn channel_config(kind: IntegratorKind) -> Config {
    let mut c = Config::default();
    c.integrator.kind = kind;
    c.system.boundary = BoundaryKind::Walls;
    c.fluid.flow = "poiseuille".into();
    c
}

#[test]
fn elastic_disk_bouncing_between_walls_keeps_its_energy() {
    for kind in [
        IntegratorKind::Gear,
        IntegratorKind::Verlet,
        IntegratorKind::LammpsVerlet,
    ] {
        let cfg = channel_config(kind);
        let mut sys = System::new(Cell::walls(30.0, 30.0), lanes::recipe::species(&cfg));
        sys.push(1, Vec2::new(10.0, 15.0), Vec2::new(0.13, 0.71));
        let r = sys.radius[0];
        let e0 = lanes::analysis::kinetic_energy(&sys);
        let (mut d, mut integ) = common::stepper(&cfg, &mut sys, Stage::new(1.0, false, 5000));
        let mut bounces = 0;
        let mut vy = sys.vel[0].y;
        for _ in 0..5000 {
            integ.step(&mut sys, &mut d);
            let y = sys.pos[0].y;
            assert!(
                y >= r && y <= 30.0 - r,
                "{kind:?}: centre at {y} beyond a wall"
            );
            if sys.vel[0].y.signum() != vy.signum() {
                bounces += 1;
                vy = sys.vel[0].y;
            }
        }
        let e1 = lanes::analysis::kinetic_energy(&sys);
        assert!(bounces >= 20, "{kind:?}: only {bounces} bounces");
        assert!(
            ((e1 - e0) / e0).abs() < 1e-14,
            "{kind:?}: energy {e0} -> {e1}"
        );
    }
}

#[test]
fn no_disk_ever_crosses_a_wall_in_a_dense_channel() {
    for kind in [IntegratorKind::Gear, IntegratorKind::Verlet] {
        let mut cfg = channel_config(kind);
        cfg.system.box_size = [40.0, 40.0];
        cfg.fluid.shear_rate = 0.05;
        cfg.preparation.damped_until = 5.0;
        cfg.preparation.elastic_until = 10.0;
        let mut sys = recipe::prepare(&cfg).unwrap();
        let (mut d, mut integ) = common::stepper(&cfg, &mut sys, Stage::new(0.8, true, 2000));
        for step in 0..2000 {
            integ.step(&mut sys, &mut d);
            for i in 0..sys.len() {
                let (y, r) = (sys.pos[i].y, sys.radius[i]);
                assert!(
                    y >= r && y <= 40.0 - r,
                    "{kind:?} step {step}: disk {i} at y = {y} (r = {r})"
                );
            }
        }
    }
}

#[test]
fn poiseuille_profile_and_shear_rate_follow_the_formulas() {
    let cfg = channel_config(IntegratorKind::Gear);
    let flow = recipe::flow(&cfg, &Cell::walls(100.0, 100.0)).unwrap();
    let u = |y: f64| flow.velocity(V::new(0.0, y), 0.0).x;
    assert_eq!(
        flow.profile().unwrap().amplitude,
        lanes::flow::Rate::Constant(0.5)
    );
    assert_eq!(
        u(0.0),
        0.0,
        "gdot(L/4) = 0.01 gives u_max = 0.5 for L = 100"
    );
    assert_eq!(u(100.0), 0.0);
    assert_eq!(u(50.0), 0.5);
    for y in [3.0, 25.0, 50.0, 61.0, 75.0, 97.0] {
        let h = 1e-5;
        let numeric = (u(y + h) - u(y - h)) / (2.0 * h);
        assert!((flow.shear_rate(y, 0.0) - numeric).abs() < 1e-9, "y {y}");
        assert!((flow.shear_rate(y, 0.0) + 8.0 * 0.5 * (y - 50.0) / 1e4).abs() < 1e-15);
    }
    assert!((flow.shear_rate(25.0, 0.0) - 0.01).abs() < 1e-15);
    assert!((flow.shear_rate(75.0, 0.0) + 0.01).abs() < 1e-15);
    // Given u_max instead.
    let c = Config::load(
        None,
        &[
            "system.boundary=\"walls\"".into(),
            "fluid.flow=\"poiseuille\"".into(),
            "fluid.max_velocity=0.25".into(),
        ],
    );
    let e = c.unwrap_err().to_string();
    assert!(e.contains("not both"), "{e}");
    let text =
        "[system]\nboundary = \"walls\"\n[fluid]\nflow = \"poiseuille\"\nmax_velocity = 0.25\n";
    let c = Config::from_toml_str(text, "t", &[]).unwrap();
    assert!((c.fluid.shear_rate - 0.005).abs() < 1e-18);
    let again = Config::from_toml_str(&c.to_toml(), "resolved", &[]).unwrap();
    assert_eq!(again, c, "the resolved config loads again");
}

#[test]
fn uniform_state_has_a_flat_concentration_profile() {
    // Average over independent uniform states; away from the walls (where centres cannot come
    // closer than a radius) every strip agrees with the mean within 4 standard errors.
    let mut cfg = channel_config(IntegratorKind::Gear);
    cfg.system.area_fraction = 0.3;
    let samples = 60;
    let mut per_strip: Vec<Vec<f64>> = vec![];
    for seed in 0..samples {
        cfg.seed = seed;
        let sys = lanes::recipe::random_state(&cfg);
        let s = Strips::measure(&sys, 1.0);
        let total: Vec<f64> = (0..s.count.len())
            .map(|k| s.area_fraction.iter().map(|a| a[k]).sum())
            .collect();
        per_strip.push(total);
    }
    let n = per_strip[0].len();
    let interior: Vec<usize> = (8..n - 8).collect();
    let mean_of = |k: usize| per_strip.iter().map(|p| p[k]).sum::<f64>() / samples as f64;
    let overall = interior.iter().map(|&k| mean_of(k)).sum::<f64>() / interior.len() as f64;
    // Centres of species k are uniform in [r_k, L - r_k]: the interior holds N_k pi r_k^2 / (Lx (L - 2 r_k)).
    let sys = lanes::recipe::random_state(&cfg);
    let counts = cfg.species_counts();
    let expected: f64 = sys
        .species
        .iter()
        .zip(&counts)
        .map(|(s, &n)| {
            n as f64 * std::f64::consts::PI * s.radius * s.radius
                / (100.0 * (100.0 - 2.0 * s.radius))
        })
        .sum();
    assert!(
        (overall - expected).abs() < 0.002,
        "mean interior concentration {overall}, expected {expected}"
    );
    for &k in &interior {
        let m = mean_of(k);
        let var =
            per_strip.iter().map(|p| (p[k] - m).powi(2)).sum::<f64>() / (samples as f64 - 1.0);
        let se = (var / samples as f64).sqrt();
        assert!(
            (m - overall).abs() < 4.0 * se + 1e-12,
            "strip {k}: {m} vs {overall} (se {se})"
        );
    }
}

/// Couette flow between walls moving with the fluid: the reflection at a moving wall is the
/// wall's velocity plus the reflected relative velocity, which for a wall moving along itself is
/// the reflection at rest; the disks' mean velocity follows u = gdot (y - y_c); a Couette config
/// needs walls.
#[test]
fn couette_walls_reflect_in_their_frame_and_the_disks_follow_the_linear_profile() {
    let mut cfg = channel_config(IntegratorKind::Verlet);
    cfg.fluid.flow = "couette".into();
    cfg.fluid.shear_rate = 0.02;
    cfg.system.box_size = [40.0, 40.0];
    let flow = recipe::flow(&cfg, &Cell::walls(40.0, 40.0)).unwrap();
    let u = |y| flow.velocity(V::new(0.0, y), 0.0).x;
    assert_eq!((u(0.0), u(40.0)), (-0.4, 0.4));
    // One disk through the lower wall: reflected in the wall's frame (dyadic numbers, exact).
    let mut sys = System::new(Cell::walls(40.0, 40.0), lanes::recipe::species(&cfg));
    sys.push(0, V::new(5.0, 0.5), V::new(0.5, -0.5));
    lanes::integrate::reflect_walls(&mut sys, |_| {});
    let u = -0.25;
    let relative = V::new(0.5 - u, 0.5);
    assert_eq!(sys.vel[0], relative + V::new(u, 0.0));
    assert_eq!(sys.pos[0].y, 2.0 * sys.radius[0] - 0.5);
    // A dense Couette channel: the mean v_x of each band of disks follows the profile.
    cfg.preparation.damped_until = 5.0;
    cfg.preparation.elastic_until = 10.0;
    let sys = recipe::prepare(&cfg).unwrap();
    let mut sim = recipe::simulation(&cfg, sys, Stage::production(&cfg, 3000)).unwrap();
    sim.advance(3000);
    let s = Strips::measure(&sim.state, 4.0);
    for k in 1..s.count.len() - 1 {
        let y = s.center(k);
        let want = 0.02 * (y - 20.0);
        assert!(
            (s.mean_vx[k] - want).abs() < 0.05,
            "band at y = {y}: v_x {} against u {want}",
            s.mean_vx[k]
        );
    }
    let e = Config::load(None, &["fluid.flow=\"couette\"".into()])
        .unwrap_err()
        .to_string();
    assert!(e.contains("needs system.boundary = \"walls\""), "{e}");
}
