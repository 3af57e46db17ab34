//! `lanes bench`: particle-steps per second of the engine (both integrators) and of LAMMPS on
//! the same physics and state, one after the other in one process run.

use crate::config::{Config, IntegratorKind};
use crate::error::{Error, Result};
use crate::integrate;
use crate::lammps::{deck, runner};
use crate::simulation::{self, Stage};
use crate::system::System;
use serde::Serialize;
use std::time::Instant;

/// Results of one benchmark.
#[derive(Debug, Clone, Serialize)]
pub struct BenchResult {
    pub particles: usize,
    pub steps: u64,
    /// Untimed steps of the flow before the timed runs (see [`warm_up`]).
    pub warmup_steps: u64,
    /// Rounds of runs; every rate is the best of its rounds.
    pub repeat: usize,
    pub engine_verlet: f64,
    pub engine_gear: f64,
    /// LAMMPS's best particle-steps/s over the skins tried (None when lmp is missing).
    pub lammps: Option<f64>,
    pub lammps_skin: Option<f64>,
    pub ratio_verlet: Option<f64>,
    pub ratio_gear: Option<f64>,
    /// Neighbour-list builds per step in the Verlet run.
    pub builds_per_step: f64,
    /// Threads of the parallel run.
    pub threads: usize,
    /// Verlet particle-steps/s on `threads` threads.
    pub engine_verlet_parallel: f64,
    /// engine_verlet_parallel / engine_verlet.
    pub parallel_speedup: f64,
    /// Peak resident memory of this process so far, bytes (VmHWM).
    pub peak_rss_bytes: Option<u64>,
}

/// The standard case scaled to about `particles` disks at the same area fraction.
pub fn config_for(particles: Option<usize>) -> Config {
    let mut cfg = Config::default();
    if let Some(n) = particles {
        let n0 = cfg.species_counts().iter().sum::<usize>() as f64;
        let scale = (n as f64 / n0).sqrt();
        cfg.system.box_size = [100.0 * scale, 100.0 * scale];
    }
    cfg
}

/// A dense, relaxed starting state: random positions, a short damped stage (t = 5), v = u(y).
pub fn bench_state(cfg: &Config) -> Result<System> {
    let mut c = cfg.clone();
    c.preparation.damped_until = 5.0;
    c.preparation.elastic_until = 5.0;
    simulation::prepare(&c)
}

/// `state` after `steps` untimed steps of the sheared flow (Verlet, all threads): the fresh
/// flow heats the disks for the first few hundred steps (at 10^5 disks, with the rebuild rule
/// before the kept lists, 0.13 neighbour builds per step over the first 100 steps, 0.04 from
/// step 300 on), which the paper's 150 000-step
/// runs never see; the engine and LAMMPS are both timed from the state after it.
pub fn warm_up(cfg: &Config, state: &System, steps: u64) -> Result<System> {
    let mut sys = state.clone();
    let mut c = cfg.clone();
    c.integrator.kind = IntegratorKind::Verlet;
    let stage = Stage {
        restitution: c.contact.restitution,
        fluid: true,
        steps,
    };
    simulation::run_stage(&c, &mut sys, stage)?;
    Ok(sys)
}

/// Time `steps` production steps of `kind` from `state`; returns (particle-steps/s, builds/step).
pub fn time_engine(cfg: &Config, state: &System, kind: IntegratorKind, steps: u64) -> (f64, f64) {
    let mut c = cfg.clone();
    c.integrator.kind = kind;
    let mut sys = state.clone();
    let stage = Stage {
        restitution: c.contact.restitution,
        fluid: true,
        steps,
    };
    let mut d = simulation::dynamics(&c, &mut sys, stage);
    let mut integ = integrate::from_kind(kind);
    integ.setup(&mut sys, &mut d);
    // Contact count and deepest overlap only (as `lanes run` between its samples); the steps in
    // one `advance_by`, as a caller that observes nothing in between.
    d.forces.full_stats = false;
    let b0 = d.forces.list.builds;
    let t = Instant::now();
    integ.advance_by(&mut sys, &mut d, steps);
    let secs = t.elapsed().as_secs_f64();
    (
        sys.len() as f64 * steps as f64 / secs,
        (d.forces.list.builds - b0) as f64 / steps as f64,
    )
}

/// LAMMPS's particle-steps/s on the exported deck of the same state (`neigh_modify check yes`),
/// best over `skins`. Returns (rate, skin).
pub fn time_lammps(cfg: &Config, state: &System, steps: u64, skins: &[f64]) -> Result<(f64, f64)> {
    let dir = tempfile_dir()?;
    let mut best = (0.0, 0.0);
    for &skin in skins {
        let opts = deck::DeckOptions {
            title: format!("benchmark, skin {skin}"),
            data_file: "state.data".into(),
            dump_file: "unused.lammpstrj".into(),
            thermo_every: steps,
            check: true,
            skin,
        };
        let seg = deck::Segment {
            name: "benchmark".into(),
            stage: Stage {
                restitution: cfg.contact.restitution,
                fluid: true,
                steps,
            },
            dt: cfg.integrator.dt,
            start_flow: false,
            dump_every: 0,
        };
        let text = deck::deck(cfg, state, &[seg], &opts);
        std::fs::write(dir.join("state.data"), deck::data_file(state))
            .map_err(|e| Error::io(&dir, e))?;
        std::fs::write(dir.join("in.lanes"), text).map_err(|e| Error::io(&dir, e))?;
        let log = runner::run_deck(&dir, "in.lanes", 1)?;
        let text = std::fs::read_to_string(&log).map_err(|e| Error::io(&log, e))?;
        let secs: f64 = text
            .lines()
            .find_map(|l| {
                l.strip_prefix("Loop time of ")
                    .and_then(|r| r.split_whitespace().next())
                    .and_then(|t| t.parse().ok())
            })
            .ok_or_else(|| Error::Lammps(format!("no `Loop time` in {}", log.display())))?;
        let rate = state.len() as f64 * steps as f64 / secs;
        if rate > best.0 {
            best = (rate, skin);
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    Ok(best)
}

fn tempfile_dir() -> Result<std::path::PathBuf> {
    let dir = std::env::temp_dir().join(format!("lanes-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
    Ok(dir)
}

/// Peak resident set size of this process (Linux VmHWM), bytes.
pub fn peak_rss() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let l = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = l.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// Give the memory freed by a finished run back to the system, so that the peak RSS is that of
/// the largest single run: each run allocates on the threads of its own pool, and glibc keeps
/// the freed memory of every thread's arena resident (without this the three runs at 10^6 disks
/// add up to 535 B/disk, where each alone peaks below 400).
fn release_free_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        unsafe extern "C" {
            fn malloc_trim(pad: usize) -> i32;
        }
        // SAFETY: glibc's malloc_trim only returns free heap pages to the kernel.
        unsafe {
            malloc_trim(0);
        }
    }
}

/// Run `f` on a pool of `threads` threads.
pub fn with_threads<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool")
        .install(f)
}

/// What to time, and how often.
#[derive(Debug, Clone, Copy)]
pub struct BenchOptions {
    /// Scale the standard case to about this many disks (None: the standard 1455).
    pub particles: Option<usize>,
    /// Steps timed per run.
    pub steps: u64,
    /// Untimed steps of the flow first (see [`warm_up`]).
    pub warmup_steps: u64,
    /// Time LAMMPS too (when `lmp` is found).
    pub with_lammps: bool,
    /// Threads of the parallel engine run.
    pub threads: usize,
    /// Rounds of all the runs, one round after the other; each figure is the best of its
    /// rounds (on a shared machine the speed of one run varies with the neighbours' load).
    pub repeat: usize,
}

/// The whole benchmark from the warmed-up state: single-thread engine (both integrators), the
/// engine on `threads` threads (Verlet), and LAMMPS on one core, in `repeat` rounds.
pub fn run(o: &BenchOptions) -> Result<BenchResult> {
    let (steps, threads, repeat) = (o.steps, o.threads, o.repeat.max(1));
    let cfg = config_for(o.particles);
    let state = warm_up(&cfg, &bench_state(&cfg)?, o.warmup_steps)?;
    let lmp = o.with_lammps && runner::lmp_available();
    let (mut verlet, mut builds, mut gear, mut parallel) = (0.0f64, 0.0, 0.0f64, 0.0f64);
    let mut lammps: Option<(f64, f64)> = None;
    for _ in 0..repeat {
        release_free_memory();
        let (v, b) = with_threads(1, || {
            time_engine(&cfg, &state, IntegratorKind::Verlet, steps)
        });
        if v > verlet {
            (verlet, builds) = (v, b);
        }
        release_free_memory();
        let (g, _) = with_threads(1, || time_engine(&cfg, &state, IntegratorKind::Gear, steps));
        gear = gear.max(g);
        release_free_memory();
        let (p, _) = with_threads(threads, || {
            time_engine(&cfg, &state, IntegratorKind::Verlet, steps)
        });
        parallel = parallel.max(p);
        if lmp {
            let l = time_lammps(&cfg, &state, steps, &[0.5, 1.0, 2.0, 3.0, 4.0, 5.0])?;
            if lammps.is_none_or(|best| l.0 > best.0) {
                lammps = Some(l);
            }
        }
    }
    Ok(BenchResult {
        particles: state.len(),
        steps,
        warmup_steps: o.warmup_steps,
        repeat,
        engine_verlet: verlet,
        engine_gear: gear,
        lammps: lammps.map(|l| l.0),
        lammps_skin: lammps.map(|l| l.1),
        ratio_verlet: lammps.map(|l| verlet / l.0),
        ratio_gear: lammps.map(|l| gear / l.0),
        builds_per_step: builds,
        threads,
        engine_verlet_parallel: parallel,
        parallel_speedup: parallel / verlet,
        peak_rss_bytes: peak_rss(),
    })
}
