//! The Navier-Stokes solver against analytic flows: steady channel and Couette profiles to
//! rounding; the start-up of channel flow against its series solution and a decaying
//! Taylor-Green vortex against its analytic decay, with errors falling at second order under
//! refinement (in h, with dt proportional to h: the orders are printed); the divergence after
//! every projection at rounding.

use lanes::boundary::Vec2;
use lanes::fluid::{EXPLICIT_LIMIT, FluidBoundary, FluidParams, NavierStokes, ViscousScheme};
use std::f64::consts::PI;

const ETA: f64 = 0.01;
const RHO: f64 = 0.25;

const SCHEMES: [ViscousScheme; 2] = [ViscousScheme::CrankNicolson, ViscousScheme::Explicit];

fn fluid_with(
    viscous: ViscousScheme,
    nx: usize,
    ny: usize,
    h: f64,
    g: f64,
    boundary: FluidBoundary,
) -> NavierStokes {
    NavierStokes::new(FluidParams {
        nx,
        ny,
        h,
        density: RHO,
        viscosity: ETA,
        body_force: [g, 0.0],
        boundary,
        viscous,
    })
}

/// The largest time step of the explicit viscosity on cells of side h (nu dt / h^2 at the
/// limit).
fn explicit_dt(h: f64) -> f64 {
    EXPLICIT_LIMIT * h * h * RHO / ETA
}

const WALLS_AT_REST: FluidBoundary = FluidBoundary::Walls {
    bottom: 0.0,
    top: 0.0,
};

/// The largest relative deviation of the rows' u from `exact(y)`.
fn profile_error(ns: &NavierStokes, exact: impl Fn(f64) -> f64) -> f64 {
    let (nx, h) = (ns.params.nx, ns.params.h);
    let scale = ns.u.iter().fold(0.0f64, |m, x| m.max(x.abs())).max(1e-300);
    let mut worst = 0.0f64;
    for (k, u) in ns.u.iter().enumerate() {
        let y = ((k / nx) as f64 + 0.5) * h;
        worst = worst.max((u - exact(y)).abs() / scale);
    }
    worst
}

/// Step until the field stops changing (or `max` steps); returns the steps taken.
fn to_steady(ns: &mut NavierStokes, dt: f64, max: u64) -> u64 {
    for k in 0..max {
        let before = ns.u.clone();
        ns.step(dt);
        let change = (ns.u.iter().zip(&before)).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        if change < 1e-16 {
            return k;
        }
    }
    max
}

#[test]
fn steady_channel_and_couette_are_the_analytic_profiles() {
    let (nx, ny, h) = (8, 16, 2.5);
    let height = ny as f64 * h;
    for viscous in SCHEMES {
        // Crank-Nicolson takes any step; the explicit scheme at its limit (nu dt / h^2 = 0.1).
        let dt = match viscous {
            ViscousScheme::CrankNicolson => 40.0,
            ViscousScheme::Explicit => explicit_dt(h),
        };
        // Channel: G = 8 eta u_c / H^2 gives u = 4 u_c y (H - y) / H^2.
        let uc = 0.2;
        let g = 8.0 * ETA * uc / (height * height);
        let mut ns = fluid_with(viscous, nx, ny, h, g, WALLS_AT_REST);
        let steps = to_steady(&mut ns, dt, 40_000);
        let exact = |y: f64| 4.0 * uc * y * (height - y) / (height * height);
        let e = profile_error(&ns, exact);
        eprintln!(
            "{viscous:?}: steady channel after {steps} steps: largest relative error {e:.2e}"
        );
        assert!(e < 1e-10, "{viscous:?} channel: {e:e}");
        assert!(ns.v.iter().all(|v| v.abs() < 1e-15));
        // Couette: walls at -U and +U give u = U (2 y / H - 1).
        let wall = 0.4;
        let walls = FluidBoundary::Walls {
            bottom: -wall,
            top: wall,
        };
        let mut ns = fluid_with(viscous, nx, ny, h, 0.0, walls);
        let steps = to_steady(&mut ns, dt, 40_000);
        let e = profile_error(&ns, |y| wall * (2.0 * y / height - 1.0));
        eprintln!(
            "{viscous:?}: steady Couette after {steps} steps: largest relative error {e:.2e}"
        );
        assert!(e < 1e-10, "{viscous:?} Couette: {e:e}");
    }
}

/// Both schemes are second order in time: on a fixed grid (the spatial error the same at every
/// step size) the start-up of channel flow with dt halved from near the explicit limit, the
/// differences of successive solutions fall by 4 (the orders are printed).
#[test]
fn channel_startup_is_second_order_in_time() {
    let height = 40.0;
    let g = 8.0 * ETA * 0.2 / (height * height);
    let ny = 16;
    let h = height / ny as f64;
    let t_end = 200.0;
    for viscous in SCHEMES {
        let mut fields = vec![];
        for k in 0..5 {
            // dt from 6.25 (nu dt / h^2 = 0.04) to 0.39.
            let steps = 32u64 << k;
            let dt = t_end / steps as f64;
            assert!(dt <= explicit_dt(h), "dt {dt} past the explicit limit");
            let mut ns = fluid_with(viscous, 2, ny, h, g, WALLS_AT_REST);
            for _ in 0..steps {
                ns.step(dt);
            }
            fields.push(ns.u.clone());
        }
        let diffs: Vec<f64> = (fields.windows(2))
            .map(|w| (w[0].iter().zip(&w[1])).fold(0.0f64, |m, (a, b)| m.max((a - b).abs())))
            .collect();
        let o = orders(&diffs);
        eprintln!("{viscous:?}: start-up, dt halved: differences {diffs:?}, orders {o:?}");
        for x in &o {
            assert!((x - 2.0).abs() < 0.15, "{viscous:?}: order {x}");
        }
    }
}

/// Start-up of channel flow from rest: u(y, t) = G/(2 eta) y (H - y) minus the series
/// sum over odd n of 4 G H^2 / (eta pi^3 n^3) sin(n pi y / H) exp(-n^2 pi^2 nu t / H^2).
fn startup_exact(g: f64, height: f64, y: f64, t: f64) -> f64 {
    let nu = ETA / RHO;
    let mut u = g / (2.0 * ETA) * y * (height - y);
    for n in (1..400).step_by(2) {
        let n = n as f64;
        let a = 4.0 * g * height * height / (ETA * PI.powi(3) * n.powi(3));
        u -=
            a * (n * PI * y / height).sin() * (-n * n * PI * PI * nu * t / (height * height)).exp();
    }
    u
}

/// Convergence orders of successive errors for halved spacings.
fn orders(errors: &[f64]) -> Vec<f64> {
    errors.windows(2).map(|w| (w[0] / w[1]).log2()).collect()
}

#[test]
fn channel_startup_converges_at_second_order() {
    let height = 40.0;
    let g = 8.0 * ETA * 0.2 / (height * height);
    // Late enough that the impulsive start's high modes (which decay as exp(-n^2 pi^2 nu t/H^2))
    // are gone: at t = 600 the coarse grids are not yet in the asymptotic range (orders 2.6,
    // 1.6, 1.8 for 8 to 64 rows). The time step adds errors below those of space here
    // (dt = 0.1 h gives the same errors to three digits).
    let t_end = 4000.0;
    for viscous in SCHEMES {
        let mut errors = vec![];
        for ny in [16, 32, 64, 128] {
            let h = height / ny as f64;
            // dt = 2 h; the explicit scheme within its limit (from 64 rows on dt ~ h^2).
            let dt_max = match viscous {
                ViscousScheme::CrankNicolson => 2.0 * h,
                ViscousScheme::Explicit => (2.0 * h).min(explicit_dt(h)),
            };
            let steps = (t_end / dt_max).ceil() as u64;
            let dt = t_end / steps as f64;
            let mut ns = fluid_with(viscous, 2, ny, h, g, WALLS_AT_REST);
            for _ in 0..steps {
                ns.step(dt);
            }
            let scale = 0.2;
            let e = (ns.u.iter().enumerate())
                .map(|(k, u)| {
                    let y = ((k / 2) as f64 + 0.5) * h;
                    (u - startup_exact(g, height, y, t_end)).abs() / scale
                })
                .fold(0.0f64, f64::max);
            errors.push(e);
        }
        let o = orders(&errors);
        eprintln!("{viscous:?}: channel start-up: errors {errors:?}, orders {o:?}");
        assert!(o.iter().all(|&x| x > 1.75), "{viscous:?}: orders {o:?}");
        assert!(
            (o[o.len() - 1] - 2.0).abs() < 0.1,
            "{viscous:?}: orders {o:?}"
        );
    }
}

#[test]
fn taylor_green_vortex_decays_at_second_order() {
    let l = 40.0;
    let k = 2.0 * PI / l;
    let nu = ETA / RHO;
    let u0 = 0.05;
    let t_end = 200.0;
    let exact = |p: Vec2, t: f64| {
        let d = u0 * (-2.0 * nu * k * k * t).exp();
        Vec2::new(
            -d * (k * p.x).cos() * (k * p.y).sin(),
            d * (k * p.x).sin() * (k * p.y).cos(),
        )
    };
    for viscous in SCHEMES {
        let mut errors = vec![];
        for n in [8, 16, 32, 64] {
            let h = l / n as f64;
            // (nu dt / h^2 up to 0.064 at 64 cells: within the explicit limit)
            let dt = 1.0 * h;
            let mut ns = fluid_with(viscous, n, n, h, 0.0, FluidBoundary::Periodic);
            ns.set_field(|p| exact(p, 0.0));
            let steps = (t_end / dt).round() as u64;
            let mut div = 0.0f64;
            for _ in 0..steps {
                ns.step(dt);
                div = div.max(ns.divergence_max() / u0);
            }
            assert!(div < 1e-12, "divergence {div:e} (units of U/h)");
            let mut e = 0.0f64;
            for j in 0..n {
                for i in 0..n {
                    let p = Vec2::new(i as f64 * h, (j as f64 + 0.5) * h);
                    e = e.max((ns.u[j * n + i] - exact(p, t_end).x).abs() / u0);
                }
            }
            errors.push(e);
        }
        let o = orders(&errors);
        eprintln!("{viscous:?}: Taylor-Green: errors {errors:?}, orders {o:?}");
        for x in &o {
            assert!((x - 2.0).abs() < 0.25, "{viscous:?}: order {x}");
        }
    }
}

// ----------------------------------------------------------------------------- the coupling

use lanes::config::{Config, IntegratorKind};
use lanes::flow::Fluid;

/// A periodic box of `disks` disks with a solved fluid (`ns_periodic`), Verlet.
fn coupled_box(l: f64, c: f64) -> Config {
    let mut cfg = Config::default();
    cfg.system.box_size = [l, l];
    cfg.system.boundary = lanes::config::BoundaryKind::Periodic;
    cfg.system.area_fraction = c;
    cfg.fluid.flow = "ns_periodic".into();
    cfg.fluid.density = Some(0.25);
    cfg.fluid.grid_spacing = Some(2.0);
    cfg.fluid.viscosity = 0.01;
    cfg.integrator.kind = IntegratorKind::Verlet;
    cfg
}

fn solved(d: &lanes::integrate::Dynamics) -> &dyn Fluid {
    d.forces.flow.fluid().expect("a solved fluid")
}

/// In a periodic box with no body force the momentum of the disks plus the fluid is conserved
/// to rounding. With velocity Verlet the fluid takes the drag F_d of each force evaluation (at
/// the half-step velocities) for the next step, so the conserved sum is
/// P_fluid + sum m v - dt/2 sum F_d: the disks' momentum at the half step.
#[test]
fn disks_and_fluid_conserve_momentum_to_rounding() {
    use rand::{RngExt, SeedableRng};
    let cfg = coupled_box(40.0, 0.4);
    let mut sys = lanes::recipe::random_state(&cfg);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
    for v in &mut sys.vel {
        *v = Vec2::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5) * 0.2;
    }
    let stage = lanes::recipe::Stage::production(&cfg, 2000);
    let mut sim = lanes::recipe::simulation(&cfg, sys, stage).unwrap();
    let total = |sim: &lanes::simulation::Simulation| {
        let (sys, d) = (&sim.state, &sim.dynamics);
        // The drag the fluid took at the last evaluation: the opposite of its point forces.
        let drag = -solved(d).grid().point_force_total();
        let fluid = solved(d).grid().momentum();
        (
            fluid + sys.momentum() - drag * (0.5 * d.dt),
            sys.momentum().norm() + fluid.norm(),
        )
    };
    let (p0, scale) = total(&sim);
    let mut worst = 0.0f64;
    let mut div = 0.0f64;
    for _ in 0..2000 {
        sim.integrator.step(&mut sim.state, &mut sim.dynamics);
        worst = worst.max((total(&sim).0 - p0).norm() / scale);
        div = div.max(solved(&sim.dynamics).grid().divergence_max() / 0.1);
    }
    let (sys, d) = (&sim.state, &sim.dynamics);
    let moved = solved(d).grid().momentum().norm();
    eprintln!(
        "{} disks: momentum drift {worst:.2e} of {scale:.3e}; fluid momentum now {moved:.3e}; divergence {div:.1e} U/h",
        sys.len()
    );
    assert!(
        d.forces.stats.contacts > 0 && moved > 1e-3 * scale,
        "the test must exchange momentum"
    );
    assert!(worst < 1e-12, "momentum drifts by {worst:e}");
    assert!(div < 1e-12, "divergence {div:e}");
}

/// One disk released at rest in a fluid moving uniformly reaches the common velocity that
/// momentum conservation gives: (rho A U0 - dt/2 F_d(0)) / (rho A + m), the conserved sum of
/// the test above with the drag F_d(0) = 6 pi eta r U0 at the start (an O(dt) offset of velocity
/// Verlet's half step).
#[test]
fn a_disk_released_at_rest_reaches_the_common_velocity() {
    let mut cfg = coupled_box(20.0, 0.1);
    // A light fluid (nu = 0.2) relaxes in time: its slowest mode decays as exp(-4 pi^2 nu t/L^2).
    cfg.fluid.density = Some(0.05);
    cfg.fluid.grid_spacing = Some(2.5);
    let mut sys =
        lanes::system::System::new(lanes::recipe::cell(&cfg), lanes::recipe::species(&cfg));
    sys.push(1, Vec2::new(7.3, 11.1), Vec2::zeros());
    let stage = lanes::recipe::Stage::production(&cfg, 1);
    let mut d = lanes::recipe::dynamics(&cfg, &mut sys, stage).unwrap();
    let u0 = 0.05;
    let fluid = d.forces.flow.fluid_mut().unwrap();
    fluid.grid_mut().set_field(|_| Vec2::new(u0, 0.0));
    let (m, rho_a) = (sys.mass[0], 0.05 * 20.0 * 20.0);
    let drag0 = 6.0 * std::f64::consts::PI * 0.01 * sys.radius[0] * u0;
    let integ = lanes::recipe::integrator(cfg.integrator.kind);
    let mut sim = lanes::simulation::Simulation::new(sys, d, integ);
    // The disk and the fluid near it relax in some 2000 steps an e-fold.
    sim.advance(40_000);
    let want = (rho_a * u0 - 0.5 * cfg.integrator.dt * drag0) / (rho_a + m);
    let v = sim.state.vel[0];
    let fluid_mean = solved(&sim.dynamics).grid().momentum().x / rho_a;
    eprintln!("disk {v:?}, fluid mean {fluid_mean}, common velocity {want}");
    assert!(
        (v.x - want).abs() < 1e-9 * u0 && v.y.abs() < 1e-9 * u0,
        "disk at {v:?}"
    );
    assert!((fluid_mean - want).abs() < 1e-9 * u0);
}

/// A config with a solved fluid cannot be exported to LAMMPS: a refusal naming the key and why.
#[test]
fn lammps_export_of_a_solved_fluid_is_refused() {
    for (boundary, flow) in [
        (lanes::config::BoundaryKind::Walls, "ns_channel"),
        (lanes::config::BoundaryKind::LeesEdwards, "ns_lees_edwards"),
    ] {
        let mut cfg = Config::default();
        cfg.system.boundary = boundary;
        cfg.system.box_size = [80.0, 40.0];
        cfg.fluid.flow = flow.into();
        let sys = lanes::recipe::random_state(&cfg);
        let opts = lanes::lammps::deck::DeckOptions {
            title: "t".into(),
            data_file: "state.data".into(),
            dump_file: "t.lammpstrj".into(),
            final_data: None,
            thermo_every: 10,
            check: true,
            skin: 1.0,
            sort: false,
        };
        let segs = lanes::lammps::deck::export_segments(&cfg, true);
        let e = lanes::lammps::deck::deck(&cfg, &sys, &segs, &opts)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("fluid.flow") && e.contains(flow) && e.contains("no 2D Navier-Stokes"),
            "{e}"
        );
    }
}

/// The solved fluid's x-momentum budget closes every step: the change of the fluid's momentum
/// over a particle step is the impulse of the body force, the two walls' stress and the point
/// forces the budget booked, to 1e-10 of the largest, in the paper's channel with its disks
/// (Gear and Verlet; explicit and Crank-Nicolson viscosity, two substeps; the three couplings)
/// and in a solved Couette flow.
#[test]
fn the_fluids_momentum_budget_closes_every_step() {
    let base = lanes::config::Config::load(
        Some(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/ns_channel.toml")),
        &[],
    )
    .unwrap();
    let couette = [
        "system.box=[40.0,40.0]",
        "fluid.flow=\"ns_couette\"",
        "fluid.reynolds=50",
    ];
    let cases: [(&str, Vec<&str>); 5] = [
        ("channel, Gear, explicit", vec![]),
        (
            "channel, Verlet, Crank-Nicolson, 2 substeps",
            vec![
                "integrator.kind=\"verlet\"",
                "fluid.viscous_scheme=\"crank_nicolson\"",
                "fluid.substeps=2",
            ],
        ),
        (
            "channel, undisturbed coupling",
            vec!["fluid.coupling=\"undisturbed\""],
        ),
        (
            "channel, filtered coupling",
            vec![
                "fluid.coupling=\"filtered\"",
                "fluid.grid_spacing=1.8181818181818181",
            ],
        ),
        ("Couette", couette.to_vec()),
    ];
    for (name, set) in cases {
        let set: Vec<String> = set.iter().map(|s| s.to_string()).collect();
        let toml = base.to_toml();
        // Parsed without validation: the undisturbed coupling is refused for the channel's
        // disks (lanes::recipe::check_coupling), but its bookkeeping is checked all the same.
        let cfg = lanes::config::Config::parse_toml(&toml, "ns_channel", &set).unwrap();
        let sys = lanes::recipe::random_state(&cfg);
        let mut sim = lanes::recipe::production(&cfg, sys).unwrap();
        let budget = |sim: &lanes::simulation::Simulation| {
            let g = sim.dynamics.forces.flow.fluid().unwrap().grid();
            (g.budget, g.momentum().x)
        };
        let (mut worst, mut moved) = (0.0f64, 0.0f64);
        let (b0, _) = budget(&sim);
        let mut last = b0.residual(budget(&sim).1);
        for _ in 0..300 {
            sim.integrator.step(&mut sim.state, &mut sim.dynamics);
            let (b, p) = budget(&sim);
            let r = b.residual(p);
            let dt = sim.dynamics.dt;
            let scale =
                dt * (b.driving.abs() + b.walls[0].abs() + b.walls[1].abs() + b.points.abs());
            worst = worst.max((r - last).abs() / scale);
            last = r;
            moved = moved.max(b.walls[0].abs() + b.points.abs());
        }
        eprintln!("{name}: largest step residual {worst:.2e} of the step's impulses");
        assert!(
            moved > 0.0,
            "{name}: the walls and the disks must push the fluid"
        );
        assert!(
            worst < 1e-10,
            "{name}: the budget misses {worst:e} of a step's impulses"
        );
    }
}

/// Only a driven channel (walls at rest, a body force), whose laminar profile is a parabola,
/// reports its mean profile against a parabolic fit (`flattening`, `parabolic_fit`,
/// `fit_deviation_*`, `fit_wall_values` in summary.json, the fit's column in
/// fluid_profile.csv); a solved Couette flow and a periodic box report neither, and draw their
/// profile without it.
#[test]
fn only_a_driven_channel_reports_its_profile_against_a_parabola() {
    let channel = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/ns_channel.toml");
    let small = [
        "system.box=[40.0,40.0]",
        "run.strain=2",
        "output.trajectory_every=0",
    ];
    let cases: [(&str, Option<&std::path::Path>, Vec<&str>, bool); 3] = [
        (
            "channel",
            Some(&channel),
            vec!["run.strain=2", "output.trajectory_every=0"],
            true,
        ),
        (
            "Couette",
            None,
            [
                &small[..],
                &[
                    "system.boundary=\"walls\"",
                    "fluid.flow=\"ns_couette\"",
                    "fluid.reynolds=50",
                ],
            ]
            .concat(),
            false,
        ),
        (
            "periodic",
            None,
            [
                &small[..],
                &[
                    "system.boundary=\"periodic\"",
                    "fluid.flow=\"ns_periodic\"",
                    "fluid.density=1",
                ],
            ]
            .concat(),
            false,
        ),
    ];
    for (name, file, set, shaped) in cases {
        let dir = tempfile::tempdir().unwrap();
        let set: Vec<String> = set.iter().map(|s| s.to_string()).collect();
        let cfg = Config::load(file, &set).unwrap();
        let opts = lanes::run::RunOptions {
            out_dir: dir.path().to_path_buf(),
            progress: false,
            replace: false,
        };
        lanes::run::execute(&cfg, lanes::run::Start::Prepare, &opts).unwrap();
        let summary: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(dir.path().join("summary.json")).unwrap(),
        )
        .unwrap();
        for key in [
            "flattening",
            "parabolic_fit",
            "fit_deviation_rms",
            "fit_deviation_max",
            "fit_wall_values",
        ] {
            assert_eq!(summary.get(key).is_some(), shaped, "{name}: {key}");
        }
        assert!(summary.get("flow_rate").is_some(), "{name}: flow_rate");
        let profile = std::fs::read_to_string(dir.path().join("fluid_profile.csv")).unwrap();
        let header = profile.lines().next().unwrap();
        assert_eq!(
            header.ends_with(",parabolic_fit"),
            shaped,
            "{name}: {header}"
        );
        assert!(
            dir.path().join("fluid_profile.png").exists(),
            "{name}: the picture"
        );
    }
}

/// The filtered coupling's bad input, one line each naming the key: its width with another
/// coupling, below twice the grid spacing (the grid does not resolve it), beyond half the box;
/// and a checkpoint of another coupling or of another width.
#[test]
fn the_filtered_couplings_bad_input_is_refused_by_name() {
    let channel = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/ns_channel.toml");
    let load = |set: &[&str]| {
        let set: Vec<String> = set.iter().map(|s| s.to_string()).collect();
        lanes::config::Config::load(Some(&channel), &set)
            .and_then(|cfg| lanes::recipe::flow(&cfg, &lanes::recipe::cell(&cfg)))
    };
    let refused = |set: &[&str], key: &str, why: &str| {
        let e = load(set).unwrap_err().to_string();
        assert!(
            e.contains(key) && e.contains(why) && e.lines().count() == 1,
            "{e}"
        );
    };
    refused(
        &["fluid.filter_width=8.0"],
        "fluid.filter_width",
        "applies to fluid.coupling = \"filtered\" only",
    );
    // The default grid (40/11) is coarser than half the default width (7).
    refused(
        &["fluid.coupling=\"filtered\""],
        "fluid.filter_width",
        "below twice the grid spacing",
    );
    refused(
        &["fluid.coupling=\"filtered\"", "fluid.filter_width=21"],
        "fluid.filter_width",
        "half the box",
    );
    let filtered = |w: &str| {
        let width = format!("fluid.filter_width={w}");
        load(&[
            "fluid.coupling=\"filtered\"",
            "fluid.grid_spacing=2",
            &width,
        ])
        .unwrap()
    };
    let (a, mut b, mut c) = (filtered("7"), filtered("8"), load(&[]).unwrap());
    let saved = a.fluid().unwrap().save().unwrap();
    let e = b.fluid_mut().unwrap().restore(&saved).unwrap_err();
    assert!(e.contains("fluid.filter_width = 7"), "{e}");
    let e = c.fluid_mut().unwrap().restore(&saved).unwrap_err();
    assert!(e.contains("fluid.coupling = \"filtered\""), "{e}");
    let mut same = filtered("7");
    same.fluid_mut().unwrap().restore(&saved).unwrap();
}
