//! How far the disks of the paper's Navier-Stokes channel slip through the fluid, and how large
//! their own disturbance is, with the undisturbed coupling: at every `EVERY` steps of the run
//! (configs/ns_channel.toml), per disk the slip |v - u~| = |F_drag| / (6 pi eta r), the
//! self-induced velocity |u - u~| (u interpolated, u~ = u less the disk's own disturbance) and
//! its Reynolds number |u - u~| max(h, r) / nu; printed as quantiles over disks and samples,
//! by species.
//! Usage: cargo run --release --example channel_slips -- [GRID_SPACING] [STRAIN] [COUPLING]
use lanes::boundary::Vec2;
use lanes::config::Config;

fn quantiles(mut v: Vec<f64>) -> String {
    v.sort_by(|a, b| a.total_cmp(b));
    let q = |p: f64| v[((v.len() - 1) as f64 * p).round() as usize];
    format!(
        "median {:.2e}  90% {:.2e}  99% {:.2e}  max {:.2e}",
        q(0.5),
        q(0.9),
        q(0.99),
        q(1.0)
    )
}

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let h: f64 = a.get(1).map_or(40.0 / 11.0, |s| s.parse().unwrap());
    let strain: f64 = a.get(2).map_or(100.0, |s| s.parse().unwrap());
    let coupling = a.get(3).cloned().unwrap_or("undisturbed".into());
    let sets = [
        format!("fluid.grid_spacing={h}"),
        format!("fluid.coupling=\"{coupling}\""),
    ];
    // Parsed without validation: `lanes run` refuses the undisturbed coupling for these disks
    // (their pair mobility is negative, lanes::recipe::check_coupling); this studies why.
    let text = std::fs::read_to_string("configs/ns_channel.toml").unwrap();
    let cfg = Config::parse_toml(&text, "configs/ns_channel.toml", &sets).unwrap();
    let sys = lanes::recipe::prepare(&cfg).unwrap();
    let mut sim = lanes::recipe::production(&cfg, sys).unwrap();
    let eta = cfg.fluid.viscosity;
    let nu = eta / cfg.fluid.density.unwrap_or(0.25);
    let steps = (strain / cfg.fluid.shear_rate / cfg.integrator.dt).round() as u64;
    let every = 500;
    let (mut slip, mut own, mut re) = ([vec![], vec![]], [vec![], vec![]], [vec![], vec![]]);
    let mut done = 0;
    while done < steps {
        sim.advance(every);
        done += every;
        // The first fifth is the start-up.
        if done < steps / 5 {
            continue;
        }
        let s = &sim.state;
        let d = &sim.dynamics;
        let mut f = vec![Vec2::zeros(); s.len()];
        let drag = d.forces.terms.iter().find(|t| t.name() == "drag").unwrap();
        drag.set(s, &*d.forces.flow, s.time, &d.forces.tuning, &mut f);
        let grid = d.forces.flow.fluid().unwrap().grid();
        for (i, f) in f.iter().enumerate() {
            let r = s.radius[i];
            let gamma = 6.0 * std::f64::consts::PI * eta * r;
            let k = usize::from(r > 2.0);
            // u~ - v = F / gamma; u - u~ = (u - v) - F / gamma.
            let rel = f / gamma;
            let u = grid.velocity_at(s.pos[i]);
            let w = (u - s.vel[i]) - rel;
            slip[k].push(rel.norm());
            own[k].push(w.norm());
            re[k].push(w.norm() * h.max(r) / nu);
        }
    }
    for (k, name) in ["small", "big"].iter().enumerate() {
        println!("h {h:.4} {coupling} {name} ({} samples)", slip[k].len());
        println!("  slip |v - u~|        {}", quantiles(slip[k].clone()));
        println!("  own  |u - u~|        {}", quantiles(own[k].clone()));
        println!("  Re   |u - u~| l / nu {}", quantiles(re[k].clone()));
    }
}
