//! Profile target: production steps: `profile_steps [gear] [threads=T] [state=FILE] SKIN STEPS
//! PARTICLES`. With state=FILE the warmed-up state is read from that checkpoint, or made and
//! written there when it does not exist (so that A/B runs at 10^6 disks skip the preparation).
use lanes::config::IntegratorKind;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let kind = if args.iter().any(|a| a == "gear") {
        IntegratorKind::Gear
    } else {
        IntegratorKind::Verlet
    };
    let threads = (args.iter())
        .find_map(|a| a.strip_prefix("threads=").and_then(|t| t.parse().ok()))
        .unwrap_or(1);
    let nums: Vec<f64> = args.iter().filter_map(|a| a.parse().ok()).collect();
    let particles = nums.get(2).map(|&n| n as usize);
    let mut cfg = lanes::bench::config_for(particles);
    cfg.integrator.skin = nums.first().copied().unwrap_or(1.0);
    let steps = nums.get(1).copied().unwrap_or(10000.0) as u64;
    let cache = (args.iter()).find_map(|a| a.strip_prefix("state=").map(std::path::PathBuf::from));
    let make = || lanes::bench::warm_up(&cfg, &lanes::bench::bench_state(&cfg).unwrap(), 500);
    let mut state = match &cache {
        Some(p) if p.exists() => lanes::initial::read_checkpoint(p, cfg.system.boundary).unwrap(),
        Some(p) => {
            let s = make().unwrap();
            lanes::io::write_state(&s, p).unwrap();
            s
        }
        None => make().unwrap(),
    };
    // Files list the disks in id order; the engine keeps them along a space-filling curve.
    let tuning = lanes::params::Tuning::default();
    let order = state.spatial_order(&tuning);
    state.reorder(&order, &tuning);
    let (r, b) = lanes::parallel::with_threads(threads, || {
        lanes::bench::time_engine(&cfg, &state, kind, steps)
    });
    println!(
        "{kind:?} skin {} N {} threads {threads}: {r:.3e} particle-steps/s, {b:.3} builds/step",
        cfg.integrator.skin,
        state.len()
    );
}
