//! `lanes bench`: particle-steps per second of the engine (both integrators) and of LAMMPS on
//! the same physics and state, one after the other in one process run.

use crate::config::{Config, IntegratorKind};
use crate::error::{Error, Result};
use crate::lammps::{deck, runner};
use crate::recipe::{self, Stage};
use crate::system::System;
use serde::Serialize;
use std::time::Instant;

pub mod fluid;

/// Results of one benchmark. Rates are the best of their rounds; every ratio is the median over
/// the rounds of the ratio of two runs of one round (runs minutes apart on a shared machine see
/// different speeds, runs side by side mostly the same).
#[derive(Debug, Clone, Serialize)]
pub struct BenchResult {
    pub particles: usize,
    pub steps: u64,
    /// Untimed steps of the flow before the timed runs (see [`warm_up`]).
    pub warmup_steps: u64,
    /// Rounds of runs.
    pub repeat: usize,
    pub engine_verlet: f64,
    pub engine_gear: f64,
    /// LAMMPS's best particle-steps/s over the skins tried (None when lmp is missing).
    pub lammps: Option<f64>,
    pub lammps_skin: Option<f64>,
    /// Engine (Verlet) / LAMMPS, median over the rounds.
    pub ratio_verlet: Option<f64>,
    /// Engine (Gear) / LAMMPS, median over the rounds.
    pub ratio_gear: Option<f64>,
    /// Gear's cost per particle-step over Verlet's, median over the rounds.
    pub gear_cost: f64,
    /// Neighbour-list builds per step in the Verlet run.
    pub builds_per_step: f64,
    /// Threads of the parallel run.
    pub threads: usize,
    /// CPU time the host took from the machine during the rounds, seconds (see
    /// [`stolen_cpu_seconds`]; None off Linux).
    pub stolen_seconds: Option<f64>,
    /// Verlet particle-steps/s on `threads` threads.
    pub engine_verlet_parallel: f64,
    /// Verlet on `threads` threads over one thread, median over the rounds.
    pub parallel_speedup: f64,
    /// The smallest system the engine runs on all threads (its tuning).
    pub parallel_min_disks: usize,
    /// The smallest system a team of two steps (its tuning; up to `parallel_min_disks`).
    pub team_min_disks: usize,
    /// Peak resident memory of this process so far, bytes (VmHWM).
    pub peak_rss_bytes: Option<u64>,
    /// LAMMPS on `threads` MPI ranks (`mpirun -np threads lmp`) at the round's best skin, best
    /// of the rounds (None with one thread, or without lmp or mpirun).
    pub lammps_parallel: Option<f64>,
    /// The engine on `threads` threads over LAMMPS on as many ranks, median over the rounds.
    pub ratio_verlet_parallel: Option<f64>,
    /// `lanes run`'s particle-steps/s on the same state and steps (Verlet, one thread, with its
    /// observers and outputs: [`timed_production`]), best of the rounds.
    pub lanes_run: f64,
    /// `lanes run`'s rate over the engine's Verlet rate, median over the rounds.
    pub run_over_engine: f64,
    /// Each round's rates, in the order run: Verlet, Gear, Verlet on `threads` threads,
    /// `lanes run`, LAMMPS, LAMMPS on `threads` ranks.
    pub rounds: Vec<Round>,
}

/// The rates of one round of [`run`], particle-steps/s.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Round {
    pub verlet: f64,
    pub gear: f64,
    pub verlet_parallel: f64,
    /// `lanes run` (Verlet, one thread) on the same state and steps: [`timed_production`].
    pub run: f64,
    pub lammps: Option<f64>,
    pub lammps_parallel: Option<f64>,
}

/// The largest of `v` (0 when empty): the best of a run's rounds.
pub fn best(v: impl IntoIterator<Item = f64>) -> f64 {
    v.into_iter().fold(0.0, f64::max)
}

/// The median of `v` (the mean of the middle two for an even count; NaN when empty).
pub fn median(v: impl IntoIterator<Item = f64>) -> f64 {
    let mut v: Vec<f64> = v.into_iter().collect();
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => v[n / 2],
        n => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    }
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

/// [`config_for`] with `particles` checked as a config file is ([`Config::validate`]; the
/// standard case itself is the default config): a disk count the scaled case cannot take (none, a box smaller than two big diameters and two skins, more than memory
/// holds) is refused in one line naming the argument `arg` that asked for it.
pub fn checked_config_for(particles: Option<usize>, arg: &str) -> Result<Config> {
    let cfg = config_for(particles);
    if let Some(n) = particles {
        cfg.validate().map_err(|e| {
            let why = format!("the standard case scaled to {n} disks is refused: {e}");
            Error::config(arg, n, why)
        })?;
    }
    Ok(cfg)
}

/// A dense, relaxed starting state: random positions, a short damped stage (t = 5), v = u(y).
pub fn bench_state(cfg: &Config) -> Result<System> {
    let mut c = cfg.clone();
    c.preparation.damped_until = 5.0;
    c.preparation.elastic_until = 5.0;
    recipe::prepare(&c)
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
    recipe::run_stage(&c, &mut sys, stage)?;
    Ok(sys)
}

/// The warmed-up state of `cfg` (see [`warm_up`]), numbered along the space-filling curve; with
/// a folder `keep`, read from its checkpoint for this case when there (the disk count
/// checked), else made and written there (the checkpoint and its LAMMPS data file).
pub fn warmed_state(cfg: &Config, warmup: u64, keep: Option<&std::path::Path>) -> Result<System> {
    let disks: usize = cfg.species_counts().iter().sum();
    let [lx, ly] = cfg.system.box_size;
    let file = keep.map(|d| {
        d.join(format!(
            "bench-{disks}-disks-{lx:.4}x{ly:.4}-warmup-{warmup}.json"
        ))
    });
    let mut state = match &file {
        Some(f) if f.exists() => {
            let s = crate::initial::read_checkpoint(f, cfg.system.boundary)?;
            if s.len() != disks {
                return Err(Error::parse(
                    f,
                    1,
                    format!("{} disks where the case has {disks}", s.len()),
                ));
            }
            s
        }
        _ => {
            let s = warm_up(cfg, &bench_state(cfg)?, warmup)?;
            if let (Some(f), Some(dir)) = (&file, keep) {
                std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
                crate::io::write_state(&s, f)?;
            }
            s
        }
    };
    let order = state.spatial_order(&cfg.tuning);
    state.reorder(&order, &cfg.tuning);
    Ok(state)
}

/// Time `steps` production steps of `kind` from `state`; returns (particle-steps/s, builds/step).
pub fn time_engine(cfg: &Config, state: &System, kind: IntegratorKind, steps: u64) -> (f64, f64) {
    let (secs, builds) = timed_run(cfg, state, kind, steps);
    (state.len() as f64 * steps as f64 / secs, builds)
}

/// `steps` production steps of `kind` from `state`: (seconds, builds per step).
pub(crate) fn timed_run(
    cfg: &Config,
    state: &System,
    kind: IntegratorKind,
    steps: u64,
) -> (f64, f64) {
    let mut c = cfg.clone();
    c.integrator.kind = kind;
    let sys = state.clone();
    let stage = Stage {
        restitution: c.contact.restitution,
        fluid: true,
        steps,
    };
    let mut sim = recipe::simulation(&c, sys, stage).expect("the benchmark's config builds");
    // Contact count and deepest overlap only (as `lanes run` between its samples); the steps in
    // one `advance_by`, as a caller that observes nothing in between.
    let b0 = sim.dynamics.forces.list.builds;
    let t = Instant::now();
    sim.advance(steps);
    let secs = t.elapsed().as_secs_f64();
    let builds = (sim.dynamics.forces.list.builds - b0) as f64 / steps as f64;
    (secs, builds)
}

/// `steps` steps of `lanes run` from `state` into `dir` (replaced): Verlet, the run's
/// observers and outputs at the config's cadence (the health check after every step, a sample
/// and the last good state every `output.sample_every` steps, a checkpoint every
/// `output.checkpoint_every`), no trajectory frames and no pictures, no preparation: the run
/// of `lanes run --initial STATE --set integrator.kind=verlet --set run.steps=STEPS --set
/// output.trajectory_every=0 --set output.pictures=false --set preparation.enabled=false`.
/// Its seconds are those the run itself times (its steps and observers, not the folder's
/// set-up and final files).
pub(crate) fn timed_production(
    cfg: &Config,
    state: &System,
    steps: u64,
    dir: &std::path::Path,
) -> Result<f64> {
    let mut c = cfg.clone();
    c.integrator.kind = IntegratorKind::Verlet;
    c.run.steps = steps;
    c.output.trajectory_every = 0;
    c.output.pictures = false;
    c.preparation.enabled = false;
    let opts = crate::run::RunOptions {
        out_dir: dir.to_path_buf(),
        progress: false,
        replace: true,
    };
    let start = crate::run::Start::State(Box::new(state.clone()));
    let summary = crate::run::execute(&c, start, &opts)?;
    Ok(state.len() as f64 * steps as f64 / summary.particle_steps_per_second)
}

/// The least wall time each engine rate of a [`run`] round (and each time of `lanes bench
/// --fluid`, [`fluid::run`]) is measured over. A run of the standard case's 5 000 steps takes
/// about 0.08 s, and such runs of one binary on this
/// project's VM spread by 25% (83, 71 and 90 M/s in one bench's three rounds, LAMMPS's 1.2 s
/// runs between them by 5%): the runs are repeated from the same state until they span this,
/// about as long as one LAMMPS run of the same steps.
pub const ENGINE_SPAN_SECONDS: f64 = 1.0;

/// The most runs an engine rate of a round spans (a run of very few steps costs more to set up
/// than to time).
pub(crate) const SPAN_MAX_RUNS: u32 = 200;

/// One round's engine rates, particle-steps/s: Verlet and Gear on one thread, Verlet on
/// `threads` threads and `lanes run` on one thread ([`timed_production`], into `dir`), each a
/// run of `steps` steps from `state`, the four taken in turn (so that each sees the machine as
/// the others do) until each kind's runs span [`ENGINE_SPAN_SECONDS`] (at most
/// [`SPAN_MAX_RUNS`] runs); each rate is the kind's particle-steps over its runs' total time.
/// With the Verlet runs' builds per step.
fn engine_round(
    cfg: &Config,
    state: &System,
    steps: u64,
    threads: usize,
    dir: &std::path::Path,
) -> Result<([f64; 4], f64)> {
    let kinds = [
        (Some(IntegratorKind::Verlet), 1),
        (Some(IntegratorKind::Gear), 1),
        (Some(IntegratorKind::Verlet), threads),
        (None, 1),
    ];
    let (mut secs, mut runs, mut builds) = ([0.0f64; 4], 0u32, 0.0);
    while runs < SPAN_MAX_RUNS && secs.iter().any(|&s| s < ENGINE_SPAN_SECONDS) {
        for (k, &(kind, t)) in kinds.iter().enumerate() {
            release_free_memory();
            let (run_secs, b) = match kind {
                Some(kind) => with_threads(t, || timed_run(cfg, state, kind, steps)),
                None => (
                    with_threads(t, || timed_production(cfg, state, steps, dir))?,
                    0.0,
                ),
            };
            secs[k] += run_secs;
            if k == 0 {
                builds += b;
            }
        }
        runs += 1;
    }
    let total = state.len() as f64 * steps as f64 * runs as f64;
    Ok((secs.map(|s| total / s), builds / runs as f64))
}

/// LAMMPS's particle-steps/s on the exported deck of the same state (`neigh_modify check yes`)
/// on `ranks` MPI ranks (1: plain `lmp`), best over `skins`. Returns (rate, skin).
pub fn time_lammps(
    cfg: &Config,
    state: &System,
    steps: u64,
    skins: &[f64],
    ranks: usize,
) -> Result<(f64, f64)> {
    let dir = tempfile_dir()?;
    let mut best = (0.0, 0.0);
    for &skin in skins {
        let opts = deck::DeckOptions {
            title: format!("benchmark, skin {skin}"),
            sort: true,
            data_file: "state.data".into(),
            dump_file: "unused.lammpstrj".into(),
            final_data: None,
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
        let text = deck::deck(cfg, state, &[seg], &opts)?;
        std::fs::write(dir.join("state.data"), deck::data_file(state))
            .map_err(|e| Error::io(&dir, e))?;
        std::fs::write(dir.join("in.lanes"), text).map_err(|e| Error::io(&dir, e))?;
        let log = runner::run_deck(&dir, "in.lanes", ranks)?;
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

/// CPU time the host has taken from this virtual machine's CPUs since boot (the steal column of
/// /proc/stat, in USER_HZ = 1/100 s), in seconds; None where there is no /proc/stat. A
/// benchmark reports the difference over its timed runs: on a shared host it tells a slow
/// round from a slow engine.
pub fn stolen_cpu_seconds() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/stat").ok()?;
    let cpu = s.lines().find(|l| l.starts_with("cpu "))?;
    let steal: f64 = cpu.split_whitespace().nth(8)?.parse().ok()?;
    Some(steal / 100.0)
}

/// Seconds stolen since `start` (a reading of [`stolen_cpu_seconds`]).
fn stolen_since(start: Option<f64>) -> Option<f64> {
    Some(stolen_cpu_seconds()? - start?)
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

use crate::parallel::with_threads;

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
    /// Rounds of all the runs, one round after the other; each rate is the best of its rounds,
    /// each ratio the median of its rounds' (on a shared machine the speed of one run varies
    /// with the neighbours' load).
    pub repeat: usize,
}

/// One round of LAMMPS on `state`: its rate at its best skin on one core, the skin, and the
/// same deck on `threads` MPI ranks (None with one thread or without mpirun).
fn lammps_round(
    cfg: &Config,
    state: &System,
    steps: u64,
    threads: usize,
) -> Result<(f64, f64, Option<f64>)> {
    let skins = [0.5, 1.0, 2.0, 3.0, 4.0, 5.0];
    let (rate, skin) = time_lammps(cfg, state, steps, &skins, 1)?;
    let parallel = (threads > 1)
        .then(|| time_lammps(cfg, state, steps, &[skin], threads).ok())
        .flatten()
        .map(|(r, _)| r);
    Ok((rate, skin, parallel))
}

/// The whole benchmark from the warmed-up state: single-thread engine (both integrators), the
/// engine on `threads` threads (Verlet), and LAMMPS on one core, in `repeat` rounds.
pub fn run(o: &BenchOptions) -> Result<BenchResult> {
    let (steps, threads, repeat) = (o.steps, o.threads, o.repeat.max(1));
    let cfg = checked_config_for(o.particles, "--particles")?;
    let state = warmed_state(&cfg, o.warmup_steps, None)?;
    let lmp = o.with_lammps && runner::lmp_available();
    let (mut rounds, mut builds, mut lammps_skin) = (Vec::with_capacity(repeat), 0.0, None);
    let mut lammps_best = 0.0f64;
    let stolen_at_start = stolen_cpu_seconds();
    // Apart from the LAMMPS runs' folder, which each of them removes.
    let run_dir = std::env::temp_dir().join(format!("lanes-bench-run-{}", std::process::id()));
    for _ in 0..repeat {
        let ([verlet, gear, verlet_parallel, run], b) =
            engine_round(&cfg, &state, steps, threads, &run_dir)?;
        if rounds.iter().all(|r: &Round| verlet > r.verlet) {
            builds = b;
        }
        let (mut lammps, mut lammps_parallel) = (None, None);
        if lmp {
            let (rate, skin, parallel) = lammps_round(&cfg, &state, steps, threads)?;
            if rate > lammps_best {
                (lammps_best, lammps_skin) = (rate, Some(skin));
            }
            (lammps, lammps_parallel) = (Some(rate), parallel);
        }
        rounds.push(Round {
            verlet,
            gear,
            verlet_parallel,
            run,
            lammps,
            lammps_parallel,
        });
    }
    let _ = std::fs::remove_dir_all(&run_dir);
    let best = |f: fn(&Round) -> f64| best(rounds.iter().map(f));
    let ratio = |f: fn(&Round) -> f64| median(rounds.iter().map(f));
    let vs_lammps = |f: fn(&Round) -> f64| {
        lmp.then(|| median(rounds.iter().map(|r| f(r) / r.lammps.unwrap_or(f64::NAN))))
    };
    Ok(BenchResult {
        particles: state.len(),
        steps,
        warmup_steps: o.warmup_steps,
        repeat,
        engine_verlet: best(|r| r.verlet),
        engine_gear: best(|r| r.gear),
        lammps: lmp.then_some(lammps_best),
        lammps_skin,
        ratio_verlet: vs_lammps(|r| r.verlet),
        ratio_gear: vs_lammps(|r| r.gear),
        gear_cost: ratio(|r| r.verlet / r.gear),
        builds_per_step: builds,
        threads,
        stolen_seconds: stolen_since(stolen_at_start),
        engine_verlet_parallel: best(|r| r.verlet_parallel),
        parallel_speedup: ratio(|r| r.verlet_parallel / r.verlet),
        lanes_run: best(|r| r.run),
        run_over_engine: ratio(|r| r.run / r.verlet),
        parallel_min_disks: cfg.tuning.parallel_min_disks,
        team_min_disks: cfg.tuning.team_min_disks,
        peak_rss_bytes: peak_rss(),
        lammps_parallel: (rounds.iter().filter_map(|r| r.lammps_parallel))
            .fold(None, |b: Option<f64>, r| Some(b.map_or(r, |b| b.max(r)))),
        ratio_verlet_parallel: (!rounds.is_empty()
            && rounds.iter().all(|r| r.lammps_parallel.is_some()))
        .then(|| {
            median(
                rounds
                    .iter()
                    .map(|r| r.verlet_parallel / r.lammps_parallel.unwrap_or(f64::NAN)),
            )
        }),
        rounds,
    })
}

/// What the scaling benchmark times: the standard case scaled to each of `sizes` disks.
#[derive(Debug, Clone)]
pub struct ScalingOptions {
    /// Disk counts (each rounded as [`config_for`] scales the box).
    pub sizes: Vec<usize>,
    /// Particle-steps per timed run: a run of N disks takes max(min_steps, this / N) steps.
    pub particle_steps: f64,
    /// The fewest steps of a run (a list lives about 60 steps: a run must see several).
    pub min_steps: u64,
    /// Untimed steps of the flow first (see [`warm_up`]).
    pub warmup_steps: u64,
    /// Threads of the parallel runs (sizes from the tuning's team_min_disks on).
    pub threads: usize,
    /// Rounds; each round runs every size once, one after the other.
    pub repeat: usize,
    /// Folder that keeps the warmed-up states between runs (read when there, else written).
    pub states: Option<std::path::PathBuf>,
    /// Time LAMMPS too (when lmp runs) at the sizes asked for up to `lammps_max` disks: on one rank at
    /// its best skin of [`SCALING_SKINS`] (found in the first round), and on `threads` MPI
    /// ranks at that skin.
    pub with_lammps: bool,
    pub lammps_max: usize,
}

/// The skins LAMMPS is tried at in the scaling benchmark's first round.
pub const SCALING_SKINS: [f64; 4] = [1.0, 2.0, 3.0, 4.0];

/// One size of the scaling benchmark; the rates of every round, particle-steps/s.
#[derive(Debug, Clone, Serialize)]
pub struct ScalingRow {
    pub particles: usize,
    pub steps: u64,
    /// Verlet on one thread, per round.
    pub verlet: Vec<f64>,
    /// Verlet on `threads` threads, per round (empty below the tuning's team_min_disks).
    pub verlet_parallel: Vec<f64>,
    /// Best of the rounds, one thread.
    pub verlet_best: f64,
    /// verlet_parallel / verlet, median over the rounds (None when not run in parallel).
    pub parallel_speedup: Option<f64>,
    /// Neighbour builds per step (first round).
    pub builds_per_step: f64,
    /// LAMMPS on one rank per round (empty when not timed), at `lammps_skin`.
    pub lammps: Vec<f64>,
    pub lammps_skin: Option<f64>,
    /// LAMMPS on `threads` ranks per round (empty without mpirun or one thread).
    pub lammps_parallel: Vec<f64>,
    /// The engine over LAMMPS, median of the rounds' ratios: one thread against one rank, and
    /// `threads` threads against as many ranks.
    pub vs_lammps: Option<f64>,
    pub vs_lammps_parallel: Option<f64>,
}

/// The scaling benchmark.
#[derive(Debug, Clone, Serialize)]
pub struct ScalingResult {
    pub rows: Vec<ScalingRow>,
    pub threads: usize,
    pub repeat: usize,
    /// Per round: the largest cost per particle-step over the smallest among the sizes (one
    /// thread), i.e. the fastest size's rate over the slowest's.
    pub cost_spread: Vec<f64>,
    /// The median of `cost_spread`.
    pub cost_spread_median: f64,
    /// CPU time the host took from the machine during the rounds, seconds (see
    /// [`stolen_cpu_seconds`]).
    pub stolen_seconds: Option<f64>,
}

impl ScalingRow {
    /// The row's best rate and its medians over the rounds (parallel speed-up, against
    /// LAMMPS on one core and on as many ranks as threads).
    fn summarize(&mut self) {
        self.verlet_best = best(self.verlet.iter().copied());
        self.parallel_speedup = (!self.verlet_parallel.is_empty())
            .then(|| median((self.verlet_parallel.iter().zip(&self.verlet)).map(|(p, s)| p / s)));
        self.vs_lammps = (!self.lammps.is_empty())
            .then(|| median((self.verlet.iter().zip(&self.lammps)).map(|(e, l)| e / l)));
        // The engine runs threaded from its tuning's team_min_disks; below, its one-thread
        // rate is its rate on any number of threads.
        let engine_parallel = match self.verlet_parallel.is_empty() {
            true => &self.verlet,
            false => &self.verlet_parallel,
        };
        self.vs_lammps_parallel = (!self.lammps_parallel.is_empty()).then(|| {
            median((engine_parallel.iter().zip(&self.lammps_parallel)).map(|(e, l)| e / l))
        });
    }
}

/// The standard case at every size, from each size's warmed-up state: `repeat` rounds, each
/// timing every size on one thread (and on `threads` threads where the engine uses them: a
/// team of two from `Tuning::team_min_disks`, all threads from `Tuning::parallel_min_disks`)
/// back to back, so that the sizes of one round see the machine at about the same speed.
pub fn scaling(o: &ScalingOptions) -> Result<ScalingResult> {
    let repeat = o.repeat.max(1);
    let mut cases = Vec::with_capacity(o.sizes.len());
    for &n in &o.sizes {
        let cfg = checked_config_for(Some(n), "--scaling")?;
        let state = warmed_state(&cfg, o.warmup_steps, o.states.as_deref())?;
        let steps = ((o.particle_steps / state.len() as f64) as u64).max(o.min_steps);
        cases.push((cfg, state, steps));
    }
    let mut rows: Vec<ScalingRow> = (cases.iter())
        .map(|(_, state, steps)| ScalingRow {
            particles: state.len(),
            steps: *steps,
            verlet: vec![],
            verlet_parallel: vec![],
            verlet_best: 0.0,
            parallel_speedup: None,
            builds_per_step: 0.0,
            lammps: vec![],
            lammps_skin: None,
            lammps_parallel: vec![],
            vs_lammps: None,
            vs_lammps_parallel: None,
        })
        .collect();
    let lmp = o.with_lammps && runner::lmp_available();
    let stolen_at_start = stolen_cpu_seconds();
    for _ in 0..repeat {
        for (((cfg, state, steps), row), &asked) in cases.iter().zip(&mut rows).zip(&o.sizes) {
            release_free_memory();
            let (rate, builds) = with_threads(1, || {
                time_engine(cfg, state, IntegratorKind::Verlet, *steps)
            });
            if row.verlet.is_empty() {
                row.builds_per_step = builds;
            }
            row.verlet.push(rate);
            let n = state.len();
            if (cfg.tuning.large(n) || cfg.tuning.team_sized(n)) && o.threads > 1 {
                release_free_memory();
                let (p, _) = with_threads(o.threads, || {
                    time_engine(cfg, state, IntegratorKind::Verlet, *steps)
                });
                row.verlet_parallel.push(p);
            }
            // By the size asked for (the scaled box holds a few disks more or less).
            if lmp && asked <= o.lammps_max {
                let skins = match row.lammps_skin {
                    Some(skin) => vec![skin],
                    None => SCALING_SKINS.to_vec(),
                };
                let (rate, skin) = time_lammps(cfg, state, *steps, &skins, 1)?;
                row.lammps_skin = Some(skin);
                row.lammps.push(rate);
                if o.threads > 1
                    && let Ok((p, _)) = time_lammps(cfg, state, *steps, &[skin], o.threads)
                {
                    row.lammps_parallel.push(p);
                }
            }
        }
    }
    rows.iter_mut().for_each(ScalingRow::summarize);
    let cost_spread: Vec<f64> = (0..repeat)
        .map(|k| {
            let rates = rows.iter().map(|r| r.verlet[k]);
            let (lo, hi) = rates.fold((f64::INFINITY, 0.0f64), |(lo, hi), r| {
                (lo.min(r), hi.max(r))
            });
            hi / lo
        })
        .collect();
    Ok(ScalingResult {
        stolen_seconds: stolen_since(stolen_at_start),
        cost_spread_median: median(cost_spread.iter().copied()),
        rows,
        threads: o.threads,
        repeat,
        cost_spread,
    })
}
