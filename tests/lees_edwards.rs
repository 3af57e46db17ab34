//! The solved fluid under Lees-Edwards boundaries (`fluid.flow = "ns_lees_edwards"`): the pure
//! shear kept exactly at any strain; a sheared (Kelvin) mode against its analytic decay, its
//! error falling at second order under refinement; the peculiar momentum of the fluid and the
//! disks changing only by the mean shear's terms, to rounding, and the y momentum conserved;
//! the pure shear across the sheared boundary as the disks see it.

use lanes::boundary::Vec2;
use lanes::fluid::{FluidBoundary, FluidParams, NavierStokes, ViscousScheme};
use lanes::system::System;
use std::f64::consts::PI;

fn sheared(
    nx: usize,
    ny: usize,
    h: f64,
    rho: f64,
    eta: f64,
    rate: f64,
    viscous: ViscousScheme,
) -> NavierStokes {
    NavierStokes::new(FluidParams {
        nx,
        ny,
        h,
        density: rho,
        viscosity: eta,
        body_force: [0.0, 0.0],
        boundary: FluidBoundary::Sheared { rate },
        viscous,
    })
}

const SCHEMES: [ViscousScheme; 2] = [ViscousScheme::CrankNicolson, ViscousScheme::Explicit];

/// The pure fluid at rest in the frame of the mean shear stays so to the bit, through several
/// periods of the boundary's offset (odd and even widths), and the velocity at any point,
/// beyond the box too, is gdot (y - L_y / 2) to rounding.
#[test]
fn the_pure_shear_is_kept_exactly_at_any_strain() {
    for (nx, ny) in [(12, 10), (13, 10)] {
        for viscous in SCHEMES {
            let (h, rate) = (1.5, 0.02);
            let mut ns = sheared(nx, ny, h, 0.25, 0.01, rate, viscous);
            ns.set_shift(3.7);
            let (lx, ly) = ns.size();
            let dt = 0.4;
            // Strain 3 * L_x / L_y: the offset goes round the box three times.
            let steps = (3.0 * lx / (rate * ly) / dt).ceil() as u64;
            for _ in 0..steps {
                ns.step(dt);
            }
            assert!(
                ns.u.iter().chain(&ns.v).chain(&ns.p).all(|&x| x == 0.0),
                "{nx}x{ny} {viscous:?}"
            );
            for (x, y) in [
                (0.3, 0.1),
                (5.0, ly - 0.2),
                (-3.0, ly + 0.4),
                (17.0, -0.7),
                (2.0, 0.5 * ly),
            ] {
                let u = ns.velocity_at(Vec2::new(x, y));
                let want = rate * (y - 0.5 * ly);
                assert!(
                    (u.x - want).abs() < 1e-15 && u.y == 0.0,
                    "at ({x}, {y}): {u:?} against {want}"
                );
            }
        }
    }
}

/// A sheared mode of the vorticity, omega = A(t) cos(k_x x + k_y(t) y + k_x gdot L_y t / 2) with
/// k_y(t) = k_y0 - k_x gdot t (the mean shear tilts it; shear-periodic when k_y0 L_y = 2 pi n)
/// and A(t) = A_0 exp(-nu (k_x^2 t + (k_y0^3 - k_y(t)^3) / (3 k_x gdot))), is an exact solution
/// of the linear and (a single mode) the nonlinear equations; its velocity is
/// (-k_y, k_x) A sin(...) / |k|^2. Run through the Orr peak (k_y = 0 at gdot t = 1) to gdot t =
/// 2 on 16, 32, 64 cells a side with dt proportional to h: the largest velocity error against
/// the exact field falls at second order with both viscous schemes; the divergence stays at
/// rounding.
#[test]
fn a_sheared_mode_decays_as_the_analytic_kelvin_mode() {
    let (l, rate, rho, eta) = (20.0, 0.05, 0.25, 0.025);
    let nu = eta / rho;
    let (kx, ky0) = (2.0 * PI / l, 2.0 * PI / l);
    let a0 = 0.02;
    let exact = |p: Vec2, t: f64| {
        let ky = ky0 - kx * rate * t;
        let decay = (-nu * (kx * kx * t + (ky0.powi(3) - ky.powi(3)) / (3.0 * kx * rate))).exp();
        let a = a0 * decay / (kx * kx + ky * ky);
        let s = (kx * p.x + ky * p.y + kx * rate * l * t / 2.0).sin();
        Vec2::new(-ky * a * s, kx * a * s)
    };
    let t_end = 2.0 / rate;
    for viscous in SCHEMES {
        let mut errors = vec![];
        for n in [16, 32, 64] {
            let h = l / n as f64;
            // (nu dt / h^2 = 0.08 at 64 cells: within the explicit limit)
            let dt = 0.25 * h;
            let mut ns = sheared(n, n, h, rho, eta, rate, viscous);
            // The lab field: the mean shear plus the mode.
            ns.set_field(|p| exact(p, 0.0) + Vec2::new(rate * (p.y - 0.5 * l), 0.0));
            let steps = (t_end / dt).round() as u64;
            let mut div = 0.0f64;
            for _ in 0..steps {
                ns.step(dt);
                div = div.max(ns.divergence_max());
            }
            let t = ns.time;
            let scale = a0 / (kx * kx + ky0 * ky0).sqrt();
            let mut e = 0.0f64;
            for j in 0..n {
                for i in 0..n {
                    let pu = Vec2::new(i as f64 * h, (j as f64 + 0.5) * h);
                    let pv = Vec2::new((i as f64 + 0.5) * h, j as f64 * h);
                    e = e.max((ns.u[j * n + i] - exact(pu, t).x).abs());
                    e = e.max((ns.v[j * n + i] - exact(pv, t).y).abs());
                }
            }
            let amplitude = (0..n * n)
                .map(|k| ns.u[k].abs().max(ns.v[k].abs()))
                .fold(0.0, f64::max);
            eprintln!(
                "{viscous:?} {n}x{n}: error {:.3e} of the initial amplitude, amplitude now {:.3e} (exact {:.3e}), divergence {div:.1e}",
                e / scale,
                amplitude,
                (0..n)
                    .map(|i| exact(Vec2::new(i as f64 * h, 0.37 * l), t).x.abs())
                    .fold(0.0, f64::max)
                    .max(
                        (0..n)
                            .map(|i| exact(Vec2::new(0.0, i as f64 * h), t).y.abs())
                            .fold(0.0, f64::max)
                    )
            );
            assert!(div < 1e-14 * scale, "divergence {div:e}");
            errors.push(e / scale);
        }
        let orders: Vec<f64> = errors.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
        eprintln!("{viscous:?}: Kelvin mode errors {errors:?}, orders {orders:?}");
        assert!(
            errors[0] < 0.1,
            "{viscous:?}: the coarsest grid's error {}",
            errors[0]
        );
        for o in &orders {
            assert!((o - 2.0).abs() < 0.3, "{viscous:?}: order {o}");
        }
    }
}

// ----------------------------------------------------------------------------- with disks

use lanes::config::{Config, IntegratorKind};

/// A Lees-Edwards box with a solved fluid and disks at area fraction `c`, Verlet.
fn coupled(l: f64, c: f64) -> Config {
    let mut cfg = Config::default();
    cfg.system.box_size = [l, l];
    cfg.system.boundary = lanes::config::BoundaryKind::LeesEdwards;
    cfg.system.area_fraction = c;
    cfg.fluid.flow = "ns_lees_edwards".into();
    cfg.fluid.density = Some(0.25);
    cfg.fluid.grid_spacing = Some(2.0);
    cfg.fluid.viscosity = 0.01;
    cfg.fluid.shear_rate = 0.01;
    cfg.integrator.kind = IntegratorKind::Verlet;
    cfg
}

/// The peculiar x momentum of the fluid and the disks (v_x - gdot (y - L_y / 2) of each
/// disk) changes only by the mean shear's terms: the fluid's booked driving (-rho gdot h^2 sum v'
/// as the step applies it) and, for the disks, -gdot m times their unwrapped displacement in y.
/// With velocity Verlet the fluid takes the drag of each evaluation for the next step (the
/// -dt/2 F_d of the periodic box's test). The budget closes to rounding over 2000 steps with
/// contacts and boundary crossings; the y momentum, which the mean shear does not touch, is
/// conserved to rounding. Started without y momentum, the two mean-shear terms cancel but for
/// the half step by which the fluid's y momentum lags the disks': the peculiar x momentum
/// itself then moves by O(dt) (measured: 4.7e-3 of the momenta over 300 time units at dt =
/// 0.15, half that at half the step).
#[test]
fn the_peculiar_momentum_changes_only_by_the_mean_shear() {
    let (budget, y, plain) = peculiar_run(1, false);
    let (budget_2, y_2, plain_2) = peculiar_run(2, false);
    // The filtered coupling (W = 7 on cells of 2: 5 rows beyond the box each side).
    let (budget_f, y_f, _) = peculiar_run(1, true);
    assert!(
        budget_f < 1e-12 && y_f < 1e-12,
        "filtered: budget {budget_f:e}, y {y_f:e}"
    );
    assert!(
        budget.max(budget_2) < 1e-12,
        "the peculiar budget misses {budget:e}, {budget_2:e}"
    );
    assert!(y.max(y_2) < 1e-12, "y momentum drifts by {y:e}, {y_2:e}");
    let order = (plain / plain_2).log2();
    assert!(
        plain < 1e-2 && (order - 1.0).abs() < 0.15,
        "the peculiar x momentum moves by {plain:e}, {plain_2:e} at dt, dt/2"
    );
}

/// [`the_peculiar_momentum_changes_only_by_the_mean_shear`] at dt / `k` for 2000 k steps: the
/// largest residual of the peculiar budget, the y momentum's drift and the peculiar x
/// momentum's, in units of the momenta.
fn peculiar_run(k: u64, filtered: bool) -> (f64, f64, f64) {
    use rand::{RngExt, SeedableRng};
    let mut cfg = coupled(40.0, 0.4);
    cfg.integrator.dt /= k as f64;
    if filtered {
        cfg.fluid.coupling = Some(lanes::fluid::selfinduced::Coupling::Filtered);
    }
    let mut sys = lanes::recipe::random_state(&cfg);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
    let (ly, rate) = (40.0, 0.01);
    for (v, x) in sys.vel.iter_mut().zip(&sys.pos) {
        *v = Vec2::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5) * 0.2
            + Vec2::new(rate * (x.y - 0.5 * ly), 0.0);
    }
    let (m, py) = (
        sys.mass.iter().sum::<f64>(),
        sys.mass
            .iter()
            .zip(&sys.vel)
            .map(|(m, v)| m * v.y)
            .sum::<f64>(),
    );
    for v in &mut sys.vel {
        v.y -= py / m;
    }
    let steps = 2000 * k;
    let stage = lanes::recipe::Stage::production(&cfg, steps);
    let mut sim = lanes::recipe::simulation(&cfg, sys, stage).unwrap();
    let y_unwrapped = |s: &lanes::system::System| -> Vec<f64> {
        s.pos
            .iter()
            .zip(&s.image)
            .map(|(x, im)| x.y + f64::from(im[1]) * ly)
            .collect()
    };
    let y0 = y_unwrapped(&sim.state);
    let totals = |sim: &lanes::simulation::Simulation| {
        let (s, d) = (&sim.state, &sim.dynamics);
        let g = d.forces.flow.fluid().unwrap().grid();
        let drag = -g.point_force_total();
        let disks: Vec2 = (0..s.len())
            .map(|i| s.mass[i] * (s.vel[i] - Vec2::new(rate * (s.pos[i].y - 0.5 * ly), 0.0)))
            .sum();
        let shear: f64 = (y_unwrapped(s).iter().zip(&y0).zip(&s.mass))
            .map(|((y, y0), m)| rate * m * (y - y0))
            .sum();
        let p = g.momentum() + disks - drag * (0.5 * d.dt);
        // (x: the peculiar total less the mean shear's impulses; y: the total; the plain x
        // total; the scale)
        (
            p.x - g.budget.impulse_driving + shear,
            p.y,
            p.x,
            disks.norm() + g.momentum().norm(),
        )
    };
    let (x0, py0, plain0, scale) = totals(&sim);
    let (mut worst_x, mut worst_y, mut plain) = (0.0f64, 0.0f64, 0.0f64);
    let mut crossings = 0;
    for _ in 0..steps {
        let before: Vec<i32> = sim.state.image.iter().map(|im| im[1]).collect();
        sim.integrator.step(&mut sim.state, &mut sim.dynamics);
        crossings += (sim.state.image.iter().zip(&before))
            .filter(|(im, b)| im[1] != **b)
            .count();
        let (x, py, p, _) = totals(&sim);
        worst_x = worst_x.max((x - x0).abs() / scale);
        worst_y = worst_y.max((py - py0).abs() / scale);
        plain = plain.max((p - plain0).abs() / scale);
    }
    let g = sim.dynamics.forces.flow.fluid().unwrap().grid();
    eprintln!(
        "dt / {k}{}: {} disks, {crossings} crossings: budget residual {worst_x:.2e}, y momentum drift {worst_y:.2e}, the peculiar x momentum moved {plain:.2e} of {scale:.3e}; fluid momentum {:.3e}",
        if filtered { ", filtered" } else { "" },
        sim.state.len(),
        g.momentum().norm()
    );
    assert!(
        crossings > 0 && sim.dynamics.forces.stats.contacts > 0,
        "the test must cross and collide"
    );
    assert!(
        g.momentum().norm() > 1e-3 * scale,
        "the test must exchange momentum"
    );
    (worst_x, worst_y, plain)
}

/// The pure fluid with disks absent as a run sees it: `lanes`' flow at points across the
/// sheared boundary is the mean shear, and a lone disk moving with the mean shear feels no drag
/// anywhere, its image across the boundary included.
#[test]
fn a_disk_moving_with_the_pure_shear_feels_no_drag() {
    let cfg = coupled(30.0, 0.0);
    let sys = lanes::recipe::random_state(&cfg);
    let flow = lanes::recipe::flow(&cfg, &sys.cell).unwrap();
    let ly = 30.0;
    for (x, y) in [
        (1.0, 0.2),
        (29.5, 29.9),
        (12.0, 30.4),
        (3.0, -0.3),
        (15.0, 15.0),
    ] {
        let p = Vec2::new(x, y);
        let u = flow.velocity(p, 0.0);
        let want = 0.01 * (y - 0.5 * ly);
        assert!(
            (u.x - want).abs() < 1e-16 && u.y == 0.0,
            "({x}, {y}): {u:?}"
        );
    }
}

/// The fluid's offset across the sheared boundary follows the cell's tilt (to rounding, modulo
/// the width) through a run with each integrator, from a cell already tilted.
#[test]
fn the_fluids_offset_follows_the_cells_tilt() {
    for kind in [
        IntegratorKind::Gear,
        IntegratorKind::Verlet,
        IntegratorKind::LammpsVerlet,
    ] {
        let mut cfg = coupled(30.0, 0.3);
        cfg.integrator.kind = kind;
        cfg.fluid.shear_rate = 0.05;
        let mut sys = lanes::recipe::random_state(&cfg);
        sys.cell.tilt = 4.25;
        sys.cell.tilt_total = 4.25;
        let mut sim = lanes::recipe::production(&cfg, sys).unwrap();
        let mut worst = 0.0f64;
        for _ in 0..20 {
            sim.advance(100);
            let c = &sim.state.cell;
            let g = sim.dynamics.forces.flow.fluid().unwrap().grid();
            let d = (g.offset() - c.tilt).rem_euclid(c.lx);
            worst = worst.max(d.min(c.lx - d));
        }
        eprintln!("{kind:?}: offset against the tilt {worst:.1e}");
        assert!(
            worst < 1e-10,
            "{kind:?}: the fluid's offset is {worst:e} off the cell's tilt"
        );
    }
}

/// The filtered coupling across the sheared boundary: the spread forces sum to the point forces
/// (momentum) and spreading is the transpose of the filtered interpolation (sum over the nodes
/// of f . u h^2 = sum over the points of F . u~), for points in the box, at its edges and
/// beyond it, even and odd widths, at a fixed offset (no mean shear, so that u~ is the
/// peculiar field's); with the mean shear a point and its image across the boundary differ by
/// gdot L_y exactly as the lab field does, and the pure shear filtered is the point's own to the
/// kernel's first-moment error.
#[test]
fn the_filtered_kernel_is_exact_across_the_sheared_boundary() {
    use lanes::fluid::filter::Filter;
    use rand::{RngExt, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
    for (nx, ny) in [(16, 12), (15, 12)] {
        let h = 1.25;
        let (lx, ly) = (nx as f64 * h, ny as f64 * h);
        let filter = Filter {
            half_width: 2.6 * h,
        };
        let mut ns = sheared(nx, ny, h, 0.25, 0.01, 0.0, ViscousScheme::Explicit);
        ns.set_band((filter.half_width / h).ceil() as usize + 1);
        ns.set_shift(0.37 * lx);
        let (kx, ky) = (2.0 * PI / lx, 2.0 * PI / ly);
        ns.set_field(|p| {
            Vec2::new(
                0.3 + (kx * p.x + 0.4).sin() * (2.0 * ky * p.y).cos()
                    + 0.1 * (3.0 * kx * p.x).cos(),
                -0.2 * (kx * p.x).cos() * (ky * p.y + 0.2).sin(),
            )
        });
        let mut pos: Vec<Vec2> = (0..200)
            .map(|_| {
                Vec2::new(
                    (3.0 * rng.random::<f64>() - 1.0) * lx,
                    (3.0 * rng.random::<f64>() - 1.0) * ly,
                )
            })
            .collect();
        pos.extend([
            Vec2::new(1.0, 0.0),
            Vec2::new(3.3, ly - 1e-12),
            Vec2::new(-2.0, 0.01),
            Vec2::new(7.0, ly + 0.3),
        ]);
        let forces: Vec<Vec2> = (0..pos.len())
            .map(|_| Vec2::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5))
            .collect();
        ns.clear_point_forces();
        ns.add_filtered_forces(filter, &pos, forces.iter().copied());
        let total = ns.point_force_total();
        let want: Vec2 = forces.iter().sum();
        assert!(
            (total - want).norm() < 1e-13,
            "{nx}: forces sum to {total:?}, not {want:?}"
        );
        let mut pf = lanes::fluid::PointForces::default();
        pf.zeroed_like(&ns);
        ns.swap_point_forces(&mut pf);
        // The node forces against the peculiar field (u's field rows a row on).
        let nodes: f64 = (0..nx * ny)
            .map(|k| pf.u[nx + k] * ns.u[k] + pf.v[k] * ns.v[k])
            .sum::<f64>()
            * h
            * h;
        let points: f64 = (pos.iter().zip(&forces))
            .map(|(x, f)| f.dot(&ns.filtered_velocity(filter, *x)))
            .sum();
        eprintln!(
            "{nx} x {ny}: forces {:.1e} off, transpose {:.1e} off",
            (total - want).norm(),
            (nodes - points).abs()
        );
        assert!(
            (nodes - points).abs() < 1e-12 * points.abs().max(1.0),
            "{nx}: {nodes} against {points}"
        );
    }
    // With the mean shear: a point and its image across the boundary.
    let (nx, ny, h, rate) = (16, 12, 1.25, 0.05);
    let (lx, ly) = (nx as f64 * h, ny as f64 * h);
    let filter = Filter {
        half_width: 2.6 * h,
    };
    let mut ns = sheared(nx, ny, h, 0.25, 0.01, rate, ViscousScheme::Explicit);
    ns.set_band((filter.half_width / h).ceil() as usize + 1);
    ns.set_field(|p| {
        Vec2::new(
            rate * (p.y - 0.5 * ly) + 0.01 * (2.0 * PI * p.x / lx).sin(),
            0.0,
        )
    });
    for _ in 0..7 {
        ns.step(0.3);
    }
    let s = ns.offset();
    for (x, y) in [(3.0, 0.4), (10.0, ly - 0.3), (1.0, 5.0)] {
        let a = ns.filtered_velocity(filter, Vec2::new(x, y));
        let b = ns.filtered_velocity(filter, Vec2::new(x + s, y + ly));
        assert!(
            (b.x - a.x - rate * ly).abs() < 1e-14 && (b.y - a.y).abs() < 1e-14,
            "({x}, {y}): {a:?}, {b:?}"
        );
    }
    // The pure shear filtered: the point's shear to the kernel's first-moment error (at most
    // 1.05% of W).
    let mut pure = sheared(nx, ny, h, 0.25, 0.01, rate, ViscousScheme::Explicit);
    pure.set_band((filter.half_width / h).ceil() as usize + 1);
    for (x, y) in [(3.0, 0.4), (10.0, ly - 0.3), (-4.0, ly + 2.0), (1.0, -3.0)] {
        let u = pure.filtered_velocity(filter, Vec2::new(x, y));
        let want = rate * (y - 0.5 * ly);
        assert!(
            (u.x - want).abs() <= rate * 0.0105 * filter.half_width && u.y == 0.0,
            "({x}, {y}): {u:?} against {want}"
        );
    }
}

/// Simple shear under Lees-Edwards boundaries is the same everywhere in y: a state and the same
/// state moved up by half the box, its velocities by the flow's gdot L_y / 2 (wrapped through
/// the sheared boundary), are one trajectory, whatever speed the flow carries the disks at. A
/// 40 x 40 box at gdot = 0.3, so that the flow carries the disks at its edges by 0.9 per step,
/// more than the smallest radius (the engine's neighbour list follows the flow's motion, and
/// the time step is checked against the flow's shear across a contact, not its speed): after
/// 150 Gear and Verlet steps every disk's position differs from its shifted twin's by the
/// shift (through the lattice of the sheared cell) within 1e-9. Measured: 2.6e-11 (Gear) and
/// 4.7e-11 (Verlet), grown smoothly from 1e-14 after one step as exp(0.36 t), the dense
/// system's chaos amplifying the twins' different rounding (9e-8 at 300 steps).
#[test]
fn a_sheared_state_moved_up_by_half_the_box_follows_the_same_trajectory() {
    for kind in [IntegratorKind::Gear, IntegratorKind::Verlet] {
        let sets = [
            "system.box=[40.0, 40.0]".to_string(),
            "fluid.shear_rate=0.3".into(),
            "preparation.damped_until=2.0".into(),
            "preparation.elastic_until=2.0".into(),
        ];
        let mut cfg = Config::load(None, &sets).unwrap();
        cfg.integrator.kind = kind;
        let a = lanes::recipe::prepare(&cfg).unwrap();
        let (l, gdot) = (40.0, 0.3);
        assert!(gdot * l / 2.0 * cfg.integrator.dt > a.radius.iter().cloned().fold(9.0, f64::min));
        let mut b = System::new(a.cell.clone(), a.species.clone());
        for i in 0..a.len() {
            let (mut x, mut v) = (a.pos[i], a.vel[i]);
            x.y += l / 2.0;
            v.x += gdot * l / 2.0;
            if x.y >= l {
                // Through the sheared boundary (the tilt is 0 at the start).
                x.y -= l;
                v.x -= gdot * l;
            }
            b.push(a.kind[i] as usize, x, v);
        }
        let steps = 150;
        let run = |s: System| {
            let mut sim = lanes::recipe::production(&cfg, s).unwrap();
            sim.advance(steps);
            let mut st = sim.state;
            st.put_in_id_order();
            st
        };
        let (ra, rb) = (run(a.clone()), run(b));
        let t = steps as f64 * cfg.integrator.dt;
        let tilt = (gdot * l * t).rem_euclid(l);
        let mut worst = 0.0f64;
        for i in 0..ra.len() {
            // b's disk less a's, less the shift carried along with the flow: a lattice vector.
            let mut d = rb.pos[i] - ra.pos[i] - Vec2::new(gdot * l / 2.0 * t, l / 2.0);
            let ny = (d.y / l).round();
            d -= Vec2::new(ny * tilt, ny * l);
            d.x -= (d.x / l).round() * l;
            worst = worst.max(d.norm());
        }
        eprintln!("{kind:?}: largest difference {worst:.2e}");
        assert!(worst < 1e-9, "{kind:?}: the twins part by {worst:e}");
    }
}

/// A config whose tilt moves by more than the smallest diameter per step (a 262 x 262 box at
/// gdot = 0.06: 2.36) runs with the engine's integrators, but its LAMMPS deck is refused in one
/// line (LAMMPS's fix deform moves the box after the forces, so its images across the sheared
/// boundary would lag by that step; measured: a pair 2.56 apart in LAMMPS's stepping where the
/// consistent tilt puts it 4.65 apart, overlapping by 2.1 small radii), writing nothing; at
/// gdot = 0.03 (1.18 per step) the deck is written.
#[test]
fn a_deck_whose_images_would_lag_by_more_than_a_diameter_is_refused() {
    let dir = std::env::temp_dir().join(format!("lanes-lag-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for (rate, ok) in [(0.06, false), (0.03, true)] {
        let cfg = dir.join(format!("shear{rate}.toml"));
        std::fs::write(
            &cfg,
            format!("[system]\nbox = [262.0, 262.0]\n[fluid]\nshear_rate = {rate}\n"),
        )
        .unwrap();
        let out = dir.join(format!("deck{rate}"));
        let r = std::process::Command::new(env!("CARGO_BIN_EXE_lanes"))
            .args(["lammps", "export"])
            .arg(&cfg)
            .arg("-o")
            .arg(&out)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.success(), ok, "gdot {rate}: {err}");
        if !ok {
            assert_eq!(err.trim().lines().count(), 1, "{err}");
            assert!(
                err.contains("integrator.dt") && err.contains("lag by the tilt's step 2.3580e0"),
                "{err}"
            );
            assert!(
                !out.exists(),
                "gdot {rate}: a refused export wrote {}",
                out.display()
            );
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
