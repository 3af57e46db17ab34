//! `lanes run`: preparation, production and every output file of a run directory.
//!
//! Files are written under temporary names and renamed when complete, so an interrupted or
//! failed run never leaves a half-written file under a final name. A run that blows up writes
//! what it had (time series, trajectory frames) and the last good state, then reports the step
//! and the particles involved. One run per folder, held as a [`Folder`] (locked, every file
//! listed in `run.json` before it is written): a folder holding another run's outputs is
//! refused unless replaced (`--force`, removing what its `run.json` lists) or continued
//! ([`resume`]: from the last checkpoint, byte for byte the run that was not interrupted).

use crate::analysis;
use crate::config::Config;
use crate::error::{Error, Result};
use crate::flow::Flow;
use crate::io::folder::{Existing, Folder, Kind, Status, from_record, record_of};
use crate::io::write_atomic;
use crate::observe::{
    FluidRecorder, FluidSummary, Health, LastGood, ProfileAccumulator, Sampler, Snapshots,
    Trajectory, Trigger,
};
use crate::recipe::{self, Stage};
use crate::simulation::CheckpointPlan;
use crate::system::System;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Where a run starts.
pub enum Start {
    /// The paper's preparation from random positions.
    Prepare,
    /// The state in a file (`--initial`: a data file, a dump, or a state lanes wrote): no
    /// preparation, velocities kept.
    File(PathBuf),
    /// A given state: no preparation, velocities kept (a run started so can be resumed only
    /// from a checkpoint).
    State(Box<System>),
}

/// The run summary written to summary.json.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    pub n_particles: usize,
    pub n_per_species: Vec<(String, usize)>,
    pub integrator: String,
    pub dt: f64,
    pub steps: u64,
    pub strain: f64,
    pub delta_initial: f64,
    pub delta_final: f64,
    /// Mean delta over the profile window at the end of the run.
    pub delta_final_window_mean: f64,
    /// zeta = mu (1 + r_b/r_s) gdot/(6 pi eta), mu in units of the mean-radius disk's mass.
    pub zeta: f64,
    /// The same with mu in units of the small disk's mass (the paper's Fig. 5 convention).
    pub zeta_paper: f64,
    /// Timing of the process that finished the run (a resumed run: the preparation 0, the wall
    /// time and rate of the resumed part).
    pub preparation_seconds: f64,
    pub wall_seconds: f64,
    pub particle_steps_per_second: f64,
    pub neighbor_builds: u64,
    /// The deepest overlap of the run, in units of the smaller radius of the pair (a blow-up is
    /// one beyond 2, or beyond the start's deepest).
    pub max_overlap_ratio: f64,
    /// A solved fluid's numbers (Reynolds number, flow rates, flattening, stationarity).
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub fluid: Option<FluidSummary>,
}

/// Options of one run.
pub struct RunOptions {
    pub out_dir: PathBuf,
    pub progress: bool,
    /// Replace the outputs of an earlier run in the folder (`--force`); else such a folder is
    /// refused.
    pub replace: bool,
}

/// What writes a run folder: `lanes run`, its manifest `run.json` (version 2 lists the files
/// it wrote, see [`crate::io::folder`]).
pub const KIND: Kind = Kind {
    program: "lanes run",
    manifest: "run.json",
    version: 2,
    hint: ", --resume DIR to continue that run",
};

/// The files a run appends to, continued by a resumed run.
const APPENDED: [&str; 3] = [
    "timeseries.csv",
    "trajectory.lammpstrj",
    "fluid_timeseries.csv",
];

/// `lanes run`'s own fields of `run.json` (beside its status and the files it wrote): what
/// `--resume` needs to start the run again when it was killed before its first checkpoint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// The initial state's file and its CRC-32 (none: the preparation, or a state given in
    /// memory when `in_memory`).
    pub initial: Option<InitialFile>,
    #[serde(default)]
    pub in_memory: bool,
    /// The resolved config (as config.toml holds it), so that a run killed before it wrote
    /// config.toml can be resumed.
    #[serde(default)]
    pub config: Option<String>,
}

/// An initial state's file, by absolute path and CRC-32.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct InitialFile {
    pub path: PathBuf,
    pub crc32: u32,
}

/// `lanes run`'s own record in its checkpoints: what it measured of the start state (no
/// timing, so that the checkpoints of a resumed run are those of an uninterrupted one).
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
struct Record {
    /// A blow-up is an overlap deeper than this (see [`Health`]).
    overlap_limit: Option<f64>,
    /// The |v_x| the snapshots draw black.
    v_scale: f64,
}

/// Execute a whole run into `opts.out_dir` (with the thread pool kept awake for a system large
/// enough for its parallel phases, see [`crate::parallel::keep_awake`]). The folder must not
/// hold an earlier run's outputs unless `opts.replace`; the start state is read and checked
/// before the folder is touched.
pub fn execute(config: &Config, start: Start, opts: &RunOptions) -> Result<Summary> {
    let dir = &opts.out_dir;
    let (initial, in_memory) = match &start {
        Start::File(p) => (Some(initial_file(p)?), false),
        Start::State(_) => (None, true),
        Start::Prepare => (None, false),
    };
    let start = match start {
        Start::File(p) => Start::State(Box::new(crate::io::initial_state(
            &p,
            &recipe::fit(config),
        )?)),
        other => other,
    };
    let record = record_of(&Manifest {
        initial,
        in_memory,
        config: Some(config.to_toml()),
    })?;
    let folder = Folder::claim(dir, &KIND, opts.replace, record)?;
    write_atomic(&folder.file("config.toml")?, config.to_toml().as_bytes())?;
    let n = match &start {
        Start::State(s) => s.len(),
        _ => config.species_counts().iter().sum(),
    };
    let result = crate::parallel::keep_awake(n, &config.tuning, || {
        produce(config, From::Start(start), opts, &folder)
    });
    folder.finish(result)
}

/// Continue the run in `dir` that was killed or stopped: from its last checkpoint, its files
/// cut back to what the checkpoint recorded and continued, so that the finished folder is the
/// one an uninterrupted run writes (the timing fields of summary.json aside); without a
/// checkpoint, from its start again. `None` when the run is complete; else the summary and the
/// step of the checkpoint it continued from (none: started again).
pub fn resume(dir: &Path, progress: bool) -> Result<Option<(Summary, Option<u64>)>> {
    let manifest_path = dir.join(KIND.manifest);
    if !dir.is_dir() {
        return Err(Error::io(dir, "is not a folder: there is no run to resume"));
    }
    let locked = Folder::lock(dir, &KIND)?;
    let (manifest, status) = match locked.existing() {
        Existing::Current(record, status) => (
            from_record::<Manifest>(record).map_err(|e| {
                Error::parse(&manifest_path, 1, format!("not a lanes run manifest: {e}"))
            })?,
            *status,
        ),
        Existing::None => {
            return Err(Error::io(
                &manifest_path,
                "not found: the folder holds no run to resume (a run killed before it wrote run.json starts again with --force)",
            ));
        }
        Existing::Unusable(why) => {
            return Err(Error::io(
                &manifest_path,
                format!("{why}: the folder holds no run this lanes can resume"),
            ));
        }
    };
    // Complete when its summary is written (the last file a run writes; a run killed between
    // that and the status complete is complete all the same).
    if dir.join("summary.json").exists() {
        if status != Status::Complete {
            locked.resume()?.set_status(Status::Complete)?;
        }
        return Ok(None);
    }
    let folder = locked.resume()?;
    let config_path = folder.file("config.toml")?;
    if !config_path.exists() {
        // Killed between its manifest and its config: the manifest holds the config.
        let Some(text) = &manifest.config else {
            return Err(Error::io(
                &config_path,
                "not found, and run.json holds no config",
            ));
        };
        write_atomic(&config_path, text.as_bytes())?;
    }
    let config_text = crate::io::text::read_text(&config_path)?;
    let config = Config::load(Some(&config_path), &[])?;
    let opts = RunOptions {
        out_dir: dir.to_path_buf(),
        progress,
        replace: false,
    };
    // Temporaries of the killed process that nothing continues (a checkpoint or a picture being
    // written); the appended files' temporaries are continued from the checkpoint's marks.
    for name in folder.written() {
        if !APPENDED.contains(&name.as_str()) {
            crate::io::folder::remove_if_there(&crate::io::temp_name(&dir.join(&name)))?;
        }
    }
    let checkpoint = body_path(dir);
    let from = if checkpoint.exists() {
        let body = crate::checkpoint::read(&checkpoint)?;
        if body.config != config_text {
            return Err(Error::io(
                &config_path,
                "differs from the config the checkpoint was written with",
            ));
        }
        From::Checkpoint(Box::new(body))
    } else {
        match (manifest.initial, manifest.in_memory) {
            (_, true) => {
                return Err(Error::io(
                    dir,
                    "the run started from a state given in memory and was stopped before its first checkpoint: it cannot be resumed",
                ));
            }
            (Some(f), _) => {
                let now = initial_file(&f.path)?;
                if now.crc32 != f.crc32 {
                    return Err(Error::io(
                        &f.path,
                        "changed since the run started from it (CRC-32)",
                    ));
                }
                let sys = crate::io::initial_state(&f.path, &recipe::fit(&config))?;
                From::Start(Start::State(Box::new(sys)))
            }
            (None, _) => From::Start(Start::Prepare),
        }
    };
    let at = match &from {
        From::Checkpoint(b) => Some(b.step),
        From::Start(_) => None,
    };
    // (The production keeps the pool awake itself: Simulation::run and resume.)
    let result = produce(&config, from, &opts, &folder);
    Ok(Some((folder.finish(result)?, at)))
}

/// The checkpoint a stop writes (beside the periodic `checkpoint.json`; the newer of the two
/// when it is there).
const STOP_CHECKPOINT: &str = "stop_checkpoint.json";

/// The checkpoint a resume continues from: the stop's when there, else the periodic one.
fn body_path(dir: &Path) -> PathBuf {
    match dir.join(STOP_CHECKPOINT).exists() {
        true => dir.join(STOP_CHECKPOINT),
        false => dir.join("checkpoint.json"),
    }
}

/// The absolute path and CRC-32 of an initial state's file.
fn initial_file(path: &Path) -> Result<InitialFile> {
    let bytes = crate::io::text::read_bytes(path, crate::io::text::MAX_JSON)?;
    let path = std::path::absolute(path)
        .map_err(|e| Error::io(path, format!("cannot make the path absolute: {e}")))?;
    Ok(InitialFile {
        path,
        crc32: crc32fast::hash(&bytes),
    })
}

/// Where the production starts: the start of the run, or a checkpoint.
enum From {
    Start(Start),
    Checkpoint(Box<crate::checkpoint::Body>),
}

/// The preparation (or the given state, or the checkpoint's), then the production as a
/// [`crate::simulation::Simulation`] with its observers (health check, time series, last good
/// state, trajectory, snapshots, a solved fluid's record) and checkpoints, then the final
/// files, on the calling thread.
fn produce(config: &Config, from: From, opts: &RunOptions, folder: &Folder) -> Result<Summary> {
    let dir = &opts.out_dir;
    let t0 = Instant::now();
    let steps = config.production_steps();
    let gdot = config.fluid.shear_rate;
    let checkpoint_path = folder.file("checkpoint.json")?;
    folder.file("checkpoint.data")?;
    let stop_path = folder.file(STOP_CHECKPOINT)?;
    folder.file("stop_checkpoint.data")?;
    let last_good_path = folder.file("last_good_state.json")?;
    folder.file("last_good_state.data")?;
    let (mut sim, record, k0, preparation_seconds) = match &from {
        From::Start(start) => {
            let sys = match start {
                Start::Prepare => recipe::prepare_keeping(config, Some(&last_good_path))
                    .map_err(|e| stopped_in_preparation(e, dir))?,
                Start::State(s) => (**s).clone(),
                Start::File(_) => unreachable!("read by execute"),
            };
            let preparation_seconds = t0.elapsed().as_secs_f64();
            let sim = recipe::simulation(config, sys, Stage::production(config, steps))?;
            let eta = config.fluid.viscosity;
            let dt = config.integrator.dt;
            recipe::check_time_step("integrator.dt", dt, &sim.state, &sim.dynamics, eta)?;
            let (sys, d) = (&sim.state, &sim.dynamics);
            // A blow-up is an overlap deeper than the smaller diameter (a disk wholly inside a
            // bigger one, or two equal disks past each other's centre: the contact law no
            // longer describes them), or than the deepest overlap of the starting state if
            // that is deeper. Overlaps of about the smaller radius are the model's own: the
            // elastic preparation stage leaves up to 1.08 radii (a 50 x 50 box, seed 4), and
            // hard collisions at gdot = 0.04 reach 1.01 radii and part again as any other.
            let overlap_limit = Some(d.forces.stats.max_overlap_ratio.max(2.0));
            let v_scale = (0..sys.len())
                .map(|i| {
                    crate::flow::max_velocity_x(d.forces.flow.as_ref(), sys.pos[i].y, sys.time)
                })
                .fold(0.0, f64::max)
                .max(1e-12);
            let record = Record {
                overlap_limit,
                v_scale,
            };
            (sim, record, 0, preparation_seconds)
        }
        From::Checkpoint(body) => {
            let checkpoint_path = body_path(dir);
            if body.steps != steps {
                return Err(crate::checkpoint::bad(
                    &checkpoint_path,
                    format!("a run of {} steps, the config's has {steps}", body.steps),
                ));
            }
            let record: Record = crate::checkpoint::from_json(body.record.get())
                .map_err(|e| crate::checkpoint::bad(&checkpoint_path, e))?;
            let sim = recipe::restored(config, body, &checkpoint_path)?;
            recipe::check_speeds("integrator.dt", config.integrator.dt, &sim.state)?;
            // The preparation was another process's.
            (sim, record, body.step, 0.0)
        }
    };
    let out = &config.output;
    let window_start = steps - ((steps as f64 * out.profile_window) as u64).min(steps);
    let mut health = Health::new(record.overlap_limit);
    let mut sampler = Sampler::new(
        folder.file("timeseries.csv")?,
        gdot,
        window_start,
        progress_bar(opts.progress, steps),
    );
    let mut last_good = LastGood::new(&sim.state);
    let mut trajectory = Trajectory::new(folder.file("trajectory.lammpstrj")?);
    let mut snapshots = Snapshots::new(folder.clone(), gdot, record.v_scale);
    let solved = sim.dynamics.forces.flow.fluid().is_some();
    let mut fluid = match solved {
        true => Some(FluidRecorder::new(
            folder.file("fluid_timeseries.csv")?,
            steps / 2,
        )),
        false => None,
    };
    sim.observe(Trigger::Always, &mut health);
    sim.observe(Trigger::EveryAndLast(out.sample_every), &mut sampler);
    sim.observe(Trigger::EveryAndLast(out.sample_every), &mut last_good);
    sim.observe(Trigger::EveryAndLast(out.trajectory_every), &mut trajectory);
    if out.pictures {
        sim.observe(Trigger::Always, &mut snapshots);
    }
    if let Some(f) = fluid.as_mut() {
        sim.observe(Trigger::EveryAndLast(out.sample_every), f);
    }
    // With output.checkpoint_every = 0 the plan never fires: only a stop writes one.
    sim.checkpoint(CheckpointPlan {
        trigger: Trigger::Every(out.checkpoint_every),
        path: checkpoint_path.clone(),
        stop_path: stop_path.clone(),
        config: config.to_toml(),
        record: serde_json::to_string(&record).map_err(|e| Error::io(dir, e))?,
    });
    let t_run = Instant::now();
    let outcome = match &from {
        From::Start(_) => sim.run(steps),
        From::Checkpoint(body) => sim.resume(body, &body_path(dir)),
    };
    let run_seconds = t_run.elapsed().as_secs_f64();
    let sim = sim.detach();
    if let Err(e) = outcome {
        return Err(match e {
            Error::BlowUp { step, message } => {
                let path = last_good_path;
                crate::io::write_state(&last_good.state, &path)?;
                Error::BlowUp {
                    step,
                    message: format!(
                        "{message}; last good state (step {}) written to {}",
                        last_good.state.step,
                        path.display()
                    ),
                }
            }
            Error::Stopped { signal, message } => Error::Stopped {
                signal,
                message: format!(
                    "{message}, checkpoint written; `lanes run --resume {}` continues",
                    shell_word(dir)
                ),
            },
            other => other,
        });
    }
    let (sys, d) = (&sim.state, &sim.dynamics);
    let flow = d.forces.flow.as_ref();
    folder.file("final_state.data")?;
    crate::io::write_state(sys, &folder.file("final_state.json")?)?;
    write_atomic(
        &folder.file("profiles.csv")?,
        sampler
            .profiles
            .csv(sys, flow, config.fluid.viscosity)
            .as_bytes(),
    )?;
    let fluid_summary = match (fluid.as_ref(), flow.fluid()) {
        (Some(rec), Some(f)) => {
            let (csv, summary) = rec.finish(f);
            write_atomic(&folder.file("fluid_profile.csv")?, csv.as_bytes())?;
            if out.pictures {
                fluid_pictures(sys, f, &summary, gdot, folder)?;
            }
            Some(summary)
        }
        _ => None,
    };
    let first = sampler.first.expect("the sampler begins with the run");
    let delta_series = &sampler.delta_series;
    if out.pictures {
        snapshots.draw(sys, "snapshot_final.png")?;
        profile_pictures(&sampler.profiles, sys, flow, folder)?;
        crate::plot::lines(
            &folder.file("delta.png")?,
            "segregation parameter",
            "gdot t",
            "delta",
            &[crate::plot::Series {
                label: String::new(),
                points: delta_series,
            }],
        )?;
    }
    let (zeta, zeta_paper) = analysis::zeta_both(sys, gdot, config.fluid.viscosity);
    let window_deltas = &sampler.window_deltas;
    let summary = Summary {
        n_particles: sys.len(),
        n_per_species: sys
            .species
            .iter()
            .enumerate()
            .map(|(k, s)| {
                (
                    s.name.clone(),
                    sys.kind.iter().filter(|&&x| x as usize == k).count(),
                )
            })
            .collect(),
        integrator: format!("{:?}", config.integrator.kind).to_lowercase(),
        dt: config.integrator.dt,
        steps,
        strain: gdot * sys.time,
        delta_initial: first.delta,
        delta_final: delta_series.last().map(|p| p.1).unwrap_or(first.delta),
        delta_final_window_mean: if window_deltas.is_empty() {
            f64::NAN
        } else {
            window_deltas.iter().sum::<f64>() / window_deltas.len() as f64
        },
        zeta,
        zeta_paper,
        preparation_seconds,
        wall_seconds: t0.elapsed().as_secs_f64(),
        particle_steps_per_second: if run_seconds > 0.0 {
            sys.len() as f64 * (steps - k0) as f64 / run_seconds
        } else {
            0.0
        },
        neighbor_builds: d.forces.list.builds,
        max_overlap_ratio: health.max_overlap,
        fluid: fluid_summary,
    };
    let json = serde_json::to_string_pretty(&summary).map_err(|e| Error::io(dir, e))?;
    // The stop's checkpoint goes: the finished folder is the uninterrupted run's.
    crate::checkpoint::remove(&stop_path)?;
    write_atomic(&folder.file("summary.json")?, json.as_bytes())?;
    Ok(summary)
}

/// A stop during the preparation (no checkpoint yet): the message that says a resume starts
/// the run again.
fn stopped_in_preparation(e: Error, dir: &Path) -> Error {
    match e {
        Error::Stopped { signal, message } => Error::Stopped {
            signal,
            message: format!(
                "{message} of the preparation, before the first checkpoint; `lanes run --resume {}` starts the run again",
                shell_word(dir)
            ),
        },
        e => e,
    }
}

/// A path as one word of a POSIX shell command: as is when plain, else in single quotes.
pub fn shell_word(p: &Path) -> String {
    let s = p.display().to_string();
    let plain = !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "/._-+=,:@%".contains(c));
    match plain {
        true => s,
        false => format!("'{}'", s.replace('\'', "'\\''")),
    }
}

/// A solved fluid's pictures: `snapshot_fluid.png`, the final configuration over the fluid's
/// speed (the paper's Fig. 8), and `fluid_profile.png`, the mean profile of the last half against
/// the laminar one and the parabolic fit (Fig. 9).
fn fluid_pictures(
    sys: &System,
    f: &dyn crate::flow::Fluid,
    summary: &FluidSummary,
    gdot: f64,
    folder: &Folder,
) -> Result<()> {
    let ns = f.grid();
    let (nx, ny, h) = (ns.params.nx, ns.params.ny, ns.params.h);
    let speed: Vec<f64> = (0..ny)
        .flat_map(|j| (0..nx).map(move |i| (i, j)))
        .map(|(i, j)| {
            let x = crate::boundary::Vec2::new((i as f64 + 0.5) * h, (j as f64 + 0.5) * h);
            ns.velocity_at(x).norm()
        })
        .collect();
    let max = speed.iter().cloned().fold(0.0, f64::max);
    let field = crate::plot::Field {
        nx,
        ny,
        values: &speed,
        max,
    };
    let title = format!(
        "gdot*t = {:.1}   Re = {:.0}   fluid speed (white 0, blue {:.3})",
        gdot * sys.time,
        f.reynolds(),
        max
    );
    let path = folder.file("snapshot_fluid.png")?;
    crate::plot::snapshot_on(sys, &path, 800, max.max(1e-12), &title, Some(&field))?;
    let csv = crate::io::text::read_text(&folder.file("fluid_profile.csv")?)?;
    let rows: Vec<Vec<f64>> = (csv.lines().skip(1))
        .map(|l| l.split(',').filter_map(|v| v.parse().ok()).collect())
        .collect();
    let col = |k: usize| -> Vec<(f64, f64)> { rows.iter().map(|r| (r[0], r[k])).collect() };
    let (measured, laminar, fit) = (col(1), col(3), col(4));
    let series = |label: &str, points| crate::plot::Series {
        label: label.into(),
        points,
    };
    crate::plot::points_and_lines(
        &folder.file("fluid_profile.png")?,
        &format!(
            "fluid velocity profile, last half (flattening {:.3}, flow rate {:.3} of laminar {:.3})",
            summary.flattening, summary.flow_rate, summary.flow_rate_pure
        ),
        "y",
        "u_x",
        &[series("with disks", &measured)],
        &[
            series("laminar, pure fluid", &laminar),
            series("parabolic fit", &fit),
        ],
    )
}

/// profiles.png (area fractions against y) and velocity.png (mean v_x of the disks against u(y)).
fn profile_pictures(
    p: &ProfileAccumulator,
    sys: &System,
    flow: &dyn Flow,
    folder: &Folder,
) -> Result<()> {
    let n = p.samples.max(1) as f64;
    let ys: Vec<f64> = (0..p.vx_sum.len())
        .map(|k| (k as f64 + 0.5) * p.height)
        .collect();
    let mut curves: Vec<(String, Vec<(f64, f64)>)> = sys
        .species
        .iter()
        .zip(&p.area_fraction)
        .map(|(s, a)| {
            (
                format!("a_{}", s.name),
                ys.iter().zip(a).map(|(y, v)| (*y, v / n)).collect(),
            )
        })
        .collect();
    let total: Vec<(f64, f64)> = (0..ys.len())
        .map(|k| (ys[k], p.area_fraction.iter().map(|a| a[k] / n).sum()))
        .collect();
    curves.push(("c (all)".into(), total));
    let series: Vec<crate::plot::Series> = curves
        .iter()
        .map(|(l, pts)| crate::plot::Series {
            label: l.clone(),
            points: pts,
        })
        .collect();
    crate::plot::lines(
        &folder.file("profiles.png")?,
        "area fraction profiles (end of run)",
        "y",
        "area fraction",
        &series,
    )?;
    let vx: Vec<(f64, f64)> = (0..ys.len())
        .filter(|&k| p.vx_count[k] > 0)
        .map(|k| (ys[k], p.vx_sum[k] / p.vx_count[k] as f64))
        .collect();
    let u: Vec<(f64, f64)> = (ys.iter())
        .map(|&y| (y, crate::flow::velocity_x(flow, y, sys.time)))
        .collect();
    crate::plot::lines(
        &folder.file("velocity.png")?,
        "velocity profile (end of run)",
        "y",
        "v_x",
        &[
            crate::plot::Series {
                label: "disks".into(),
                points: &vx,
            },
            crate::plot::Series {
                label: "u(y)".into(),
                points: &u,
            },
        ],
    )
}

fn progress_bar(enabled: bool, steps: u64) -> indicatif::ProgressBar {
    bar(
        enabled,
        steps,
        "{bar:30} {pos}/{len} steps  {msg}  ETA {eta}",
    )
}

/// A progress bar of `len` on stderr with an indicatif `template`, hidden when not `enabled`
/// or when stderr is not a terminal (a bar never goes into a log file).
pub fn bar(enabled: bool, len: u64, template: &str) -> indicatif::ProgressBar {
    use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
    if !enabled || !std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr());
    bar.set_style(ProgressStyle::with_template(template).expect("template"));
    bar
}
