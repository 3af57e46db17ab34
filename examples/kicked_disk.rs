//! A lone disk kicked with v0 = 0.01 into the solved fluid at rest (the periodic 80 x 40 box,
//! rho = 0.25, eta = 0.01): how far it travels relative to the common motion, against the
//! model's drag, (v0 - U) tau with tau = m / (6 pi eta r) / (1 + m / M_fluid).
//! Usage: cargo run --release --example kicked_disk -- [GRID_SPACING] [SPECIES 0|1] [COUPLING] [X Y]
use lanes::boundary::Vec2;
use lanes::config::Config;

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let h = a.get(1).cloned().unwrap_or("4".into());
    let k: usize = a.get(2).map_or(1, |s| s.parse().unwrap());
    let coupling = a.get(3).cloned().unwrap_or("undisturbed".into());
    let (x0, y0): (f64, f64) = (
        a.get(4).map_or(40.3, |s| s.parse().unwrap()),
        a.get(5).map_or(20.7, |s| s.parse().unwrap()),
    );
    let sets: Vec<String> = [
        "system.boundary=\"periodic\"".to_string(),
        "fluid.flow=\"ns_periodic\"".into(),
        "system.box=[80.0,40.0]".into(),
        "fluid.density=0.25".into(),
        format!("fluid.grid_spacing={h}"),
        format!("fluid.coupling=\"{coupling}\""),
        "integrator.kind=\"verlet\"".into(),
        format!(
            "fluid.substeps={}",
            std::env::var("SUB").unwrap_or("1".into())
        ),
    ]
    .to_vec();
    let cfg = Config::load(None, &sets).unwrap();
    let mut sys =
        lanes::system::System::new(lanes::recipe::cell(&cfg), lanes::recipe::species(&cfg));
    let v0: f64 = std::env::var("V0").map_or(0.01, |s| s.parse().unwrap());
    sys.push(k, Vec2::new(x0, y0), Vec2::new(v0, 0.0));
    let (m, r) = (sys.mass[0], sys.radius[0]);
    let rho = 0.25;
    let big_m = rho * 80.0 * 40.0;
    let gamma = 6.0 * std::f64::consts::PI * 0.01 * r;
    let tau = m / gamma / (1.0 + m / big_m);
    let u_common = m * v0 / (m + big_m);
    let steps = (12.0 * tau / cfg.integrator.dt) as u64;
    let mut sim = lanes::recipe::production(&cfg, sys).unwrap();
    let mut unwrapped = x0;
    let mut last = x0;
    for _ in 0..steps {
        sim.advance(1);
        let x = sim.state.pos[0].x;
        let mut d = x - last;
        d -= 80.0 * (d / 80.0).round();
        unwrapped += d;
        last = x;
    }
    let t = sim.state.time;
    let travelled = unwrapped - x0 - u_common * t;
    let model = (v0 - u_common) * tau;
    println!(
        "h {h} species {k} (r {r}, m {m}) {coupling}: tau {tau:.3}, travelled {travelled:.5} against {model:.5}: ratio {:.4}; v now {:.3e}",
        travelled / model,
        sim.state.vel[0].x
    );
}
