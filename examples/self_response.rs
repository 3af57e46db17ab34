//! The solved fluid's own disturbance: the response of the u nodes to a unit impulse of force
//! on one u node, read at that node and its three neighbours (x, y, diagonal), in a periodic
//! box large enough that its images play no part, as functions of tau = nu s / h^2 (in units of
//! 1 / (rho h^2) per unit impulse, the box's mean velocity removed). These four functions give
//! the self-induced velocity of a point force at any position in a cell (the bilinear weights'
//! quadratic form): the tables of `fluid::selfinduced` are this program's output.
//! Usage: cargo run --release --example self_response -- [CELLS] [NU_DT_OVER_H2] [TAU_MAX]
use lanes::boundary::Vec2;
use lanes::fluid::{FluidBoundary, FluidParams, NavierStokes, ViscousScheme};

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let n: usize = a.get(1).map_or(128, |s| s.parse().unwrap());
    let c: f64 = a.get(2).map_or(0.01, |s| s.parse().unwrap());
    let tau_max: f64 = a.get(3).map_or(200.0, |s| s.parse().unwrap());
    let (h, rho, dt) = (1.0, 1.0, 0.1);
    let eta = c * rho * h * h / dt;
    let p = FluidParams {
        nx: n,
        ny: n,
        h,
        density: rho,
        viscosity: eta,
        body_force: [0.0, 0.0],
        boundary: FluidBoundary::Periodic,
        viscous: ViscousScheme::Explicit,
    };
    let mut ns = NavierStokes::new(p);
    let (i0, j0) = (n / 2, n / 2);
    // A u node: (i h, (j + 1/2) h).
    let x = Vec2::new(i0 as f64 * h, (j0 as f64 + 0.5) * h);
    ns.add_point_force(x, Vec2::new(1.0 / dt, 0.0));
    ns.step(dt);
    ns.clear_point_forces();
    let mean = 1.0 / (rho * (n * n) as f64 * h * h);
    let scale = rho * h * h;
    let at =
        |ns: &NavierStokes, di: usize, dj: usize| (ns.u[(j0 + dj) * n + i0 + di] - mean) * scale;
    // Samples at 16 per decade of tau, from the first step on.
    let mut next = c;
    let mut k = 1u64;
    println!("tau,r00,r10,r01,r11");
    loop {
        let tau = k as f64 * c;
        if tau >= next * (1.0 - 1e-12) {
            println!(
                "{tau:.9e},{:.9e},{:.9e},{:.9e},{:.9e}",
                at(&ns, 0, 0),
                at(&ns, 1, 0),
                at(&ns, 0, 1),
                at(&ns, 1, 1)
            );
            next *= 10f64.powf(1.0 / 16.0);
        }
        if tau > tau_max {
            break;
        }
        ns.step(dt);
        k += 1;
    }
}
