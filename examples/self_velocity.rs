//! The undisturbed coupling's estimate of a point force's own disturbance against the truth
//! (`lanes::fluid::selfinduced::probe`): one constant point force in the solved periodic fluid
//! at rest (80 x 40, rho = 0.25, eta = 0.01, dt = 0.15), its point carried at the fluid's mean
//! velocity plus a constant slip. The force is the model's drag of a disk of radius `RADIUS` at
//! the slip 0.01, 6 pi eta r 0.01, times `SCALE` (0.01: the linear response the correction
//! assumes; 1: the model's own, whose disturbance is not small).
//! Usage: cargo run --release --example self_velocity -- [GRID_SPACING] [SLIP] [RADIUS] [SCALE]
use lanes::fluid::selfinduced::probe;
use lanes::fluid::{FluidBoundary, FluidParams, ViscousScheme};

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let arg = |k: usize, d: f64| a.get(k).map_or(d, |s| s.parse().unwrap());
    let (h, slip, r, scale) = (arg(1, 4.0), arg(2, 0.01), arg(3, 3.5), arg(4, 1.0));
    let (lx, ly, rho, eta, dt) = (80.0, 40.0, 0.25, 0.01, 0.15);
    let params = FluidParams {
        nx: (lx / h).round() as usize,
        ny: (ly / h).round() as usize,
        h,
        density: rho,
        viscosity: eta,
        body_force: [0.0, 0.0],
        boundary: FluidBoundary::Periodic,
        viscous: ViscousScheme::Explicit,
    };
    let force = 6.0 * std::f64::consts::PI * eta * r * 0.01 * scale;
    println!("h {h}, r {r}, slip {slip}, force {force:.4e}");
    for p in probe(&params, dt, force, slip, 20000.0) {
        println!(
            "t {:9.1}  disturbance {:.5e} ({:7.3} x F / gamma)  estimate / disturbance {:.4}",
            p.t,
            p.truth,
            p.truth / (0.01 * scale),
            p.estimate / p.truth
        );
    }
}
