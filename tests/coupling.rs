//! The solved fluid's coupling against the model's drag 6 pi eta r (u~ - v), u~ the fluid's
//! velocity without the disk's own disturbance (`fluid.coupling = "undisturbed"`): the
//! correction against a point force's own disturbance, a lone disk kicked into the fluid at
//! rest, and the drag's reaction kept whole between walls. A disk pulled gently (F / gamma = 1e-4)
//! settles at the model's slip; at the model's slips of 1e-2 it does not
//! (examples/pulled_disk.rs, examples/self_velocity.rs). Two disks
//! pulled apart close in with it (a negative pair mobility, why it is refused for more than one
//! disk), and the grid's pair response against the periodic Stokeslet. And the
//! filtered coupling (`fluid.coupling = "filtered"`, a kernel of physical half-width W): what a
//! disk feels no longer changes with the grid, momentum kept exactly.

use lanes::boundary::Vec2;
use lanes::config::Config;
use lanes::system::System;

const L: [f64; 2] = [80.0, 40.0];
const RHO: f64 = 0.25;
const ETA: f64 = 0.01;

/// The periodic 80 x 40 box of the solved fluid at rest (rho 0.25, eta 0.01), Verlet.
fn periodic_box(h: f64, coupling: &str) -> Config {
    let mut sets = vec![
        "system.boundary=\"periodic\"".to_string(),
        "fluid.flow=\"ns_periodic\"".into(),
        format!("system.box=[{}, {}]", L[0], L[1]),
        format!("fluid.density={RHO}"),
        format!("fluid.viscosity={ETA}"),
        format!("fluid.grid_spacing={h}"),
        format!("fluid.coupling=\"{coupling}\""),
        "integrator.kind=\"verlet\"".into(),
    ];
    // The filtered coupling at its default width, twice the largest radius (7).
    if coupling == "filtered" {
        sets.push("fluid.filter_width=7.0".into());
    }
    // Parsed without the config's validation: the disks are placed by hand (the undisturbed
    // coupling is refused for the config's own many disks, lanes::recipe::check_coupling).
    Config::parse_toml(lanes::config::DEFAULT_TOML, "default config", &sets)
        .expect("the test's config")
}

/// The grid of [`periodic_box`] alone (no disks) at spacing `h`.
fn periodic_grid(h: f64) -> lanes::fluid::FluidParams {
    lanes::fluid::FluidParams {
        nx: (L[0] / h) as usize,
        ny: (L[1] / h) as usize,
        h,
        density: RHO,
        viscosity: ETA,
        body_force: [0.0, 0.0],
        boundary: lanes::fluid::FluidBoundary::Periodic,
        viscous: lanes::fluid::ViscousScheme::Explicit,
    }
}

/// One disk of `species` at `x` with velocity `v`.
fn one_disk(cfg: &Config, species: usize, x: Vec2, v: Vec2) -> System {
    let mut sys = System::new(lanes::recipe::cell(cfg), lanes::recipe::species(cfg));
    sys.push(species, x, v);
    sys
}

/// The distance a disk kicked with v0 travels relative to the common motion, against the
/// model's (v0 - U) tau, tau = m / (6 pi eta r) / (1 + m / M_fluid), U = m v0 / (m + M_fluid).
fn kicked(h: f64, species: usize, coupling: &str) -> f64 {
    let cfg = periodic_box(h, coupling);
    let v0 = 0.01;
    let x0 = Vec2::new(40.3, 20.7);
    let sys = one_disk(&cfg, species, x0, Vec2::new(v0, 0.0));
    let (m, r) = (sys.mass[0], sys.radius[0]);
    let big_m = RHO * L[0] * L[1];
    let tau = m / (6.0 * std::f64::consts::PI * ETA * r) / (1.0 + m / big_m);
    let u_common = m * v0 / (m + big_m);
    let steps = (12.0 * tau / cfg.integrator.dt) as u64;
    let mut sim = lanes::recipe::production(&cfg, sys).unwrap();
    let (mut travelled, mut last) = (0.0, x0.x);
    for _ in 0..steps {
        sim.advance(1);
        let x = sim.state.pos[0].x;
        let d = x - last;
        travelled += d - L[0] * (d / L[0]).round();
        last = x;
    }
    let ratio = (travelled - u_common * sim.state.time) / ((v0 - u_common) * tau);
    eprintln!("h {h}, species {species} (r {r}), {coupling}: travelled / model {ratio:.4}");
    ratio
}

#[test]
fn a_kicked_disk_travels_the_models_distance_at_any_grid() {
    let mut worst = 0.0f64;
    for h in [1.0, 4.0, 8.0] {
        for species in [0, 1] {
            let ratio = kicked(h, species, "undisturbed");
            worst = worst.max((ratio - 1.0).abs());
        }
    }
    assert!(worst < 0.05, "a kicked disk's distance off by {worst:.3}");
}

/// The correction's estimate of a point force's own disturbance against the disturbance itself
/// (the interpolated velocity less the fluid's mean, with nothing else in the periodic box), for
/// a point carried with the fluid and a force small enough for the linear response the
/// correction assumes (the disturbance's Reynolds number about 1e-3): within 2% from the first
/// step to 5000 time units (33 000 steps), at grid spacings 1, 4 and 8 (measured: within 0.4%,
/// 1.5% and 0.4%). A steady slip and the model's own forces are outside what it follows (the
/// module doc of fluid/selfinduced.rs, examples/self_velocity.rs).
#[test]
fn the_correction_removes_a_point_forces_own_disturbance() {
    use lanes::fluid::selfinduced::probe;
    for h in [1.0, 4.0, 8.0] {
        let params = periodic_grid(h);
        let force = 6.0 * std::f64::consts::PI * ETA * 3.5 * 1e-4;
        let probes = probe(&params, 0.15, force, 0.0, 5000.0);
        assert!(probes.len() > 20);
        let worst = (probes.iter())
            .map(|p| (p.estimate / p.truth - 1.0).abs())
            .fold(0.0, f64::max);
        eprintln!("h {h}: worst {worst:.4}");
        assert!(worst < 0.02, "h {h}: the estimate off by {worst:.4}");
    }
}

/// The uncorrected coupling lets a disk feel its own wake: it travels several times the
/// model's distance (the failure the correction removes).
#[test]
fn without_the_correction_a_kicked_disk_travels_too_far() {
    for (h, species) in [(4.0, 1), (1.0, 0)] {
        let ratio = kicked(h, species, "uncorrected");
        assert!(ratio > 2.0, "uncorrected: ratio {ratio}");
    }
}

/// +F on the disk of id 0, -F on any other (an external term after the drag).
#[derive(Debug, Clone)]
struct Pull(Vec2);

impl lanes::model::ForceTerm for Pull {
    fn name(&self) -> &'static str {
        "pull"
    }
    fn add(
        &self,
        sys: &System,
        _: &dyn lanes::flow::Flow,
        _: f64,
        _: &lanes::params::Tuning,
        force: &mut [Vec2],
    ) {
        // The engine reorders its disks in memory: found by id.
        for (i, f) in force.iter_mut().enumerate() {
            *f += if sys.id[i] == 0 { self.0 } else { -self.0 };
        }
    }
    fn lammps(
        &self,
        _: &System,
        _: &dyn lanes::flow::Flow,
    ) -> Result<lanes::model::LammpsFix, String> {
        Err("a test's force".into())
    }
    fn clone_box(&self) -> Box<dyn lanes::model::ForceTerm> {
        Box::new(self.clone())
    }
}

/// A disk pulled by a constant force F with F / (6 pi eta r) = 1e-4 (its disturbance's Reynolds
/// number about 1e-2, the linear response the correction assumes) settles at the model's slip
/// F / (6 pi eta r) relative to the fluid's mean (less the share m / M_total of F that moves
/// the whole box), after 40 of its drag times, with the undisturbed coupling: measured 1.029,
/// 1.001, 0.996 (big disk) and 1.006, 0.999, 0.999 (small) at h = 1, 4, 8; checked within 5%.
/// At the model's slips of 1e-2 it does not (examples/pulled_disk.rs, docs/navier-stokes.md).
#[test]
fn a_gently_pulled_disk_settles_at_the_models_slip_at_any_grid() {
    let mut worst = 0.0f64;
    for h in [1.0, 4.0, 8.0] {
        for species in [0, 1] {
            let cfg = periodic_box(h, "undisturbed");
            let sys = one_disk(&cfg, species, Vec2::new(40.3, 20.7), Vec2::zeros());
            let (m, r) = (sys.mass[0], sys.radius[0]);
            let gamma = 6.0 * std::f64::consts::PI * ETA * r;
            let f = 1e-4 * gamma;
            let mut sim = lanes::recipe::production(&cfg, sys).unwrap();
            (sim.dynamics.forces.terms).push(Box::new(Pull(Vec2::new(f, 0.0))));
            sim.advance((40.0 * m / gamma / cfg.integrator.dt) as u64);
            let fluid_mass = RHO * L[0] * L[1];
            let want = f / gamma * (1.0 - m / (m + fluid_mass));
            let fluid = sim.dynamics.forces.flow.fluid().unwrap();
            let slip = sim.state.vel[0].x - fluid.grid().momentum().x / fluid_mass;
            eprintln!(
                "h {h}, species {species}: slip over the model's {:.4}",
                slip / want
            );
            worst = worst.max((slip / want - 1.0).abs());
        }
    }
    assert!(worst < 0.05, "a pulled disk's slip off by {worst:.3}");
}

/// Two big disks `d` apart along x, pulled apart by +-F (F / (6 pi eta r) = `slip`) for the
/// time `t`: their relative velocity (v_0 - v_1) / 2 over the slip, and their final distance.
fn pulled_pair(h: f64, coupling: &str, d: f64, t: f64, slip: f64) -> (f64, f64) {
    let cfg = periodic_box(h, coupling);
    let mut sys = System::new(lanes::recipe::cell(&cfg), lanes::recipe::species(&cfg));
    let c = Vec2::new(40.3, 20.7);
    sys.push(1, c + Vec2::new(d / 2.0, 0.0), Vec2::zeros());
    sys.push(1, c - Vec2::new(d / 2.0, 0.0), Vec2::zeros());
    let gamma = 6.0 * std::f64::consts::PI * ETA * sys.radius[0];
    let mut sim = lanes::recipe::production(&cfg, sys).unwrap();
    (sim.dynamics.forces.terms).push(Box::new(Pull(Vec2::new(slip * gamma, 0.0))));
    sim.advance((t / cfg.integrator.dt).round() as u64);
    let (v, x) = (&sim.state.vel, &sim.state.pos);
    let (a, b) = if sim.state.id[0] == 0 { (0, 1) } else { (1, 0) };
    let ratio = (v[a].x - v[b].x) / 2.0 / slip;
    let dist = x[a].x - x[b].x;
    eprintln!(
        "h {h}, {coupling}, d {d}, t {t}: (v_0 - v_1) / 2 over F / gamma {ratio:.4}, now {dist:.4} apart"
    );
    (ratio, dist)
}

/// Two big disks pulled apart (F / (6 pi eta r) = 1e-4, the linear response) move apart with
/// the uncorrected and the filtered coupling, whose mobilities include each disk's own
/// disturbance (positive: measured 5.27 and 2.55 at t = 1280, h = 4 and 8, uncorrected), and
/// close in with the undisturbed one (measured -2.32 and -2.75): its pair mobility
/// 1 / gamma - G(d) is negative where gamma G(d) > 1, as it is for these disks in 2D. Over a
/// long run (F / gamma = 1e-5, to t = 41 000) the pair's ratio approaches the steady
/// 1 - gamma G(d) of the grid's measured response (`pair_response`): measured -2.99 at 7.97
/// apart against -2.82 for G(8) (within 10% checked).
#[test]
fn a_pair_pulled_apart_closes_in_when_each_disk_feels_the_undisturbed_drag() {
    for h in [4.0, 8.0] {
        let (uncorrected, _) = pulled_pair(h, "uncorrected", 8.0, 1280.0, 1e-4);
        let (undisturbed, dist) = pulled_pair(h, "undisturbed", 8.0, 1280.0, 1e-4);
        assert!(uncorrected > 1.0, "h {h}: uncorrected {uncorrected}");
        assert!(undisturbed < -1.0, "h {h}: undisturbed {undisturbed}");
        assert!(
            dist < 8.0,
            "h {h}: pulled apart, they must close in ({dist})"
        );
    }
    let (filtered, _) = pulled_pair(2.0, "filtered", 8.0, 1280.0, 1e-4);
    assert!(filtered > 1.0, "filtered {filtered}");
    let (late, dist) = pulled_pair(4.0, "undisturbed", 10.0, 40960.0, 1e-5);
    let g = lanes::fluid::selfinduced::pair_response(&periodic_grid(4.0), &[dist])[0];
    let steady = 1.0 - 6.0 * std::f64::consts::PI * ETA * 3.5 * g;
    eprintln!("steady 1 - gamma G({dist:.3}) = {steady:.4}");
    assert!(
        (late / steady - 1.0).abs() < 0.1,
        "late {late} against the steady {steady}"
    );
}

/// `lanes::fluid::selfinduced::pair_response` against the continuum: in the periodic 80 x 40
/// box the steady 2D Stokeslet's longitudinal velocity, per unit force, is
/// G(d) = (1 / (eta A)) sum_{k != 0} (k_y^2 / |k|^4) cos(k_x d) (the mean left out); the
/// series summed with a Gaussian cutoff of width s = 0.1 (an error of order (s / d)^2), at
/// d = 8 and 12. Measured on the grid at h = 1 and 0.5, the error falls with h.
#[test]
fn the_pair_response_is_the_periodic_stokeslet() {
    use lanes::fluid::selfinduced::pair_response;
    let tau = 2.0 * std::f64::consts::PI;
    let series = |d: f64| {
        let s: f64 = 0.1;
        let (mut sum, kmax) = (0.0, 400i64);
        for m in -kmax..=kmax {
            for n in -kmax / 2..=kmax / 2 {
                if m == 0 && n == 0 {
                    continue;
                }
                let (kx, ky) = (tau * m as f64 / L[0], tau * n as f64 / L[1]);
                let k2 = kx * kx + ky * ky;
                sum += ky * ky / (k2 * k2) * (kx * d).cos() * (-k2 * s * s / 2.0).exp();
            }
        }
        sum / (ETA * L[0] * L[1])
    };
    let mut errors = vec![];
    for h in [1.0, 0.5] {
        let params = periodic_grid(h);
        let g = pair_response(&params, &[8.0, 12.0]);
        let err = [8.0, 12.0]
            .iter()
            .zip(&g)
            .map(|(&d, &g)| (g / series(d) - 1.0).abs())
            .fold(0.0, f64::max);
        eprintln!(
            "h {h}: G(8) {:.5}, G(12) {:.5} against {:.5}, {:.5}: error {err:.2e}",
            g[0],
            g[1],
            series(8.0),
            series(12.0)
        );
        errors.push(err);
    }
    assert!(
        errors[0] < 0.02 && errors[1] < errors[0],
        "errors {errors:?}"
    );
}

/// 40 disks along the 80 x 40 channel in the middle, next to both walls and on them, with
/// velocities.
fn disks_at_the_walls() -> (Vec<Vec2>, Vec<Vec2>) {
    let pos = (0..40)
        .map(|k| {
            Vec2::new(
                2.0 * k as f64 + 0.3,
                [0.0, 0.5, 1.7, 3.0, 20.2, 38.4, 39.6, 40.0][k % 8],
            )
        })
        .collect();
    let vel = (0..40)
        .map(|k| Vec2::new(0.01 * (k % 5) as f64, -0.003 * (k % 3) as f64))
        .collect();
    (pos, vel)
}

/// Between walls the fluid takes the whole reaction of the drag: the shares of a disk's spread
/// force that fall on the walls' rows of nodes go to the interior nodes of their columns, so
/// the point forces sum to minus the drag on the disks, also for disks touching the walls.
#[test]
fn between_walls_the_fluid_takes_the_whole_reaction() {
    use lanes::fluid::{FluidBoundary, FluidParams, NavierStokes, PointForces, ViscousScheme};
    let ns = NavierStokes::new(FluidParams {
        nx: 22,
        ny: 11,
        h: 40.0 / 11.0,
        density: RHO,
        viscosity: ETA,
        body_force: [1e-5, 0.0],
        boundary: FluidBoundary::Walls {
            bottom: 0.0,
            top: 0.0,
        },
        viscous: ViscousScheme::Explicit,
    });
    // Disks next to both walls, in the middle and at a wall.
    let (pos, vel) = disks_at_the_walls();
    let mut out = vec![Vec2::zeros(); pos.len()];
    let mut forces = PointForces::default();
    ns.drag(&pos, &vel, |_| 0.2, None, &mut out, &mut forces);
    the_reaction_is_whole(&ns, &forces, &out, true);
}

/// The spread forces sum to minus the drag `out` to 1e-13 of the drags' sum of sizes (and,
/// between walls, the walls' rows hold nothing); that sum.
fn the_reaction_is_whole(
    ns: &lanes::fluid::NavierStokes,
    forces: &lanes::fluid::PointForces,
    out: &[Vec2],
    walls: bool,
) -> f64 {
    let area = ns.params.h * ns.params.h;
    let spread = Vec2::new(
        forces.u.iter().sum::<f64>() * area,
        forces.v.iter().sum::<f64>() * area,
    );
    let drag: Vec2 = out.iter().sum();
    let scale: f64 = out.iter().map(|f| f.norm()).sum();
    eprintln!("spread {spread:?}, drag {drag:?}, scale {scale:.3e}");
    assert!(scale > 0.0 && drag.norm() > 0.1 * scale);
    assert!(
        (spread + drag).norm() < 1e-13 * scale,
        "{spread:?} against the drag {drag:?}"
    );
    if walls {
        let (nx, ny) = (ns.params.nx, ns.params.ny);
        let wall_rows = [
            &forces.u[..nx],
            &forces.u[(ny + 1) * nx..],
            &forces.v[..nx],
            &forces.v[ny * nx..],
        ];
        assert!(wall_rows.iter().all(|r| r.iter().all(|f| *f == 0.0)));
    }
    scale
}

/// The filtered coupling's kicked disk at W = 7 on grids of spacing 2, 1 and 0.5 (W / h = 3.5
/// to 14): the distance it travels, which the kernel and the box set (the disk feels its own
/// disturbance over the kernel, as uncorrected), agrees between the grids within 1% for the
/// big and the small disk; the uncorrected coupling's changes by 20% and more between h = 1
/// and 4 (docs/navier-stokes.md).
#[test]
fn the_filtered_coupling_does_not_change_with_the_grid() {
    for species in [0, 1] {
        let r: Vec<f64> = [2.0, 1.0, 0.5]
            .iter()
            .map(|&h| kicked(h, species, "filtered"))
            .collect();
        let spread = r.iter().fold(0.0f64, |m, x| m.max((x / r[2] - 1.0).abs()));
        assert!(spread < 0.01, "species {species}: {r:?}");
    }
}

/// The filtered coupling keeps momentum exactly: the spread forces sum to minus the drag,
/// between walls (disks at and near both walls: the kernel's shares beyond a wall mirrored in,
/// none on the walls' rows) and periodic; it is the interpolation's transpose (the power the
/// point forces put into the fluid, sum f_a u_a h^2, is minus the drag times the filtered
/// velocity of each disk); and a uniform field interpolates to itself.
#[test]
fn the_filtered_coupling_keeps_momentum_and_is_the_transpose() {
    use lanes::fluid::filter::Filter;
    use lanes::fluid::{FluidBoundary, FluidParams, NavierStokes, PointForces, ViscousScheme};
    let walls = FluidBoundary::Walls {
        bottom: 0.0,
        top: 0.0,
    };
    for boundary in [walls, FluidBoundary::Periodic] {
        let mut ns = NavierStokes::new(FluidParams {
            nx: 44,
            ny: 22,
            h: 40.0 / 22.0,
            density: RHO,
            viscosity: ETA,
            body_force: [0.0, 0.0],
            boundary,
            viscous: ViscousScheme::Explicit,
        });
        let filter = Filter { half_width: 7.0 };
        ns.set_field(|_| Vec2::new(0.3, -0.2));
        if boundary == walls {
            // v vanishes on the walls: a uniform u only.
            ns.set_field(|_| Vec2::new(0.3, 0.0));
        }
        let uniform = ns.filtered_velocity(filter, Vec2::new(3.3, 0.4));
        let want = ns.velocity_at(Vec2::new(40.0, 20.0));
        assert!(
            (uniform - want).norm() < 1e-14,
            "{uniform:?} against {want:?}"
        );
        // A field that varies, for the transpose.
        ns.set_field(|x| Vec2::new((0.1 * x.x).sin() + 0.02 * x.y, (0.2 * x.y).cos() * 0.01));
        let (pos, vel) = disks_at_the_walls();
        let mut out = vec![Vec2::zeros(); pos.len()];
        let mut forces = PointForces::default();
        ns.filtered_drag(filter, &pos, &vel, |_| 0.2, &mut out, &mut forces);
        let scale = the_reaction_is_whole(&ns, &forces, &out, boundary == walls);
        let area = ns.params.h * ns.params.h;
        let (nx, ny) = (ns.params.nx, ns.params.ny);
        // The power: the fluid's nodes (u between walls without its walls' rows).
        let u_interior = match boundary == walls {
            true => &forces.u[nx..(ny + 1) * nx],
            false => &forces.u[..],
        };
        let power = (u_interior.iter().zip(ns.u.iter()))
            .map(|(f, u)| f * u)
            .chain(forces.v.iter().zip(ns.v.iter()).map(|(f, v)| f * v))
            .sum::<f64>()
            * area;
        let want: f64 = (pos.iter().zip(&out))
            .map(|(x, f)| -f.dot(&ns.filtered_velocity(filter, *x)))
            .sum();
        assert!(
            (power - want).abs() < 1e-13 * scale,
            "{boundary:?}: power {power} against {want}"
        );
    }
}
