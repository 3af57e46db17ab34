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
use crate::io::folder::{Existing, Folder, Kind, Status, from_record, record_of};
use crate::io::write_atomic;
use crate::observe::{FluidSummary, Report, Setup, Trigger};
use crate::recipe::{self, Stage};
use crate::simulation::{CheckpointPlan, Simulation};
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
        Start::File(p) => Start::State(Box::new(crate::initial::initial_state(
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
        if !crate::observe::appended().any(|a| a == name) {
            crate::io::folder::remove_if_there(&crate::io::temp_name(&dir.join(&name)))?;
        }
    }
    let from = resume_from(dir, &config, &config_text, &config_path, &manifest)?;
    let at = match &from {
        From::Checkpoint(b) => Some(b.step),
        From::Start(_) => None,
    };
    // (The production keeps the pool awake itself: Simulation::run and resume.)
    let result = produce(&config, from, &opts, &folder);
    Ok(Some((folder.finish(result)?, at)))
}

/// Where a resumed run starts: its checkpoint (written with `config_text`), else its start
/// again (the initial state's file unchanged since).
fn resume_from(
    dir: &Path,
    config: &Config,
    config_text: &str,
    config_path: &Path,
    manifest: &Manifest,
) -> Result<From> {
    let checkpoint = body_path(dir);
    Ok(if checkpoint.exists() {
        let body = crate::checkpoint::read(&checkpoint)?;
        if body.config != config_text {
            return Err(Error::io(
                config_path,
                "differs from the config the checkpoint was written with",
            ));
        }
        From::Checkpoint(Box::new(body))
    } else {
        match (&manifest.initial, manifest.in_memory) {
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
                let sys = crate::initial::initial_state(&f.path, &recipe::fit(config))?;
                From::Start(Start::State(Box::new(sys)))
            }
            (None, _) => From::Start(Start::Prepare),
        }
    })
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
/// [`crate::simulation::Simulation`] with the observers of [`crate::observe::REGISTRY`] and
/// checkpoints, then the final files, on the calling thread.
fn produce(config: &Config, from: From, opts: &RunOptions, folder: &Folder) -> Result<Summary> {
    let dir = &opts.out_dir;
    let t0 = Instant::now();
    let steps = config.production_steps();
    let checkpoint_path = folder.file("checkpoint.json")?;
    folder.file("checkpoint.data")?;
    let stop_path = folder.file(STOP_CHECKPOINT)?;
    folder.file("stop_checkpoint.data")?;
    let (mut sim, record, k0) = match &from {
        From::Start(start) => fresh_production(config, start, folder, dir)?,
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
            recipe::check_speeds(
                "integrator.dt",
                config.integrator.dt,
                &sim.state,
                Some(sim.dynamics.forces.flow.as_ref()),
            )?;
            (sim, record, body.step)
        }
    };
    let preparation_seconds = match &from {
        From::Start(_) => t0.elapsed().as_secs_f64(),
        // The preparation was another process's.
        From::Checkpoint(_) => 0.0,
    };
    observe_production(&mut sim, config, &record, opts, folder)?;
    // With output.checkpoint_every = 0 the plan never fires: only a stop writes one.
    sim.checkpoint(CheckpointPlan {
        trigger: Trigger::Every(config.output.checkpoint_every),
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
    if let Err(e) = outcome {
        return Err(failed(e, &mut sim, dir));
    }
    folder.file("final_state.data")?;
    crate::io::write_state(&sim.state, &folder.file("final_state.json")?)?;
    let report = sim.finish()?;
    let mut summary = summarize(config, &sim, report, (steps - k0) as f64 / run_seconds);
    (summary.preparation_seconds, summary.wall_seconds) =
        (preparation_seconds, t0.elapsed().as_secs_f64());
    let json = serde_json::to_string_pretty(&summary).map_err(|e| Error::io(dir, e))?;
    // The stop's checkpoint goes: the finished folder is the uninterrupted run's.
    crate::checkpoint::remove(&stop_path)?;
    write_atomic(&folder.file("summary.json")?, json.as_bytes())?;
    Ok(summary)
}

/// A production from its start: the preparation (or the given state), the time step checked
/// on the start state, and what the run's checkpoints record of it.
fn fresh_production(
    config: &Config,
    start: &Start,
    folder: &Folder,
    dir: &Path,
) -> Result<(Simulation, Record, u64)> {
    // The preparation keeps its last good state where the production's goes (see LastGood).
    let last_good_path = folder.file("last_good_state.json")?;
    folder.file("last_good_state.data")?;
    let sys = match start {
        Start::Prepare => recipe::prepare_keeping(config, Some(&last_good_path))
            .map_err(|e| stopped_in_preparation(e, dir))?,
        Start::State(s) => (**s).clone(),
        Start::File(_) => unreachable!("read by execute"),
    };
    let steps = config.production_steps();
    let sim = recipe::simulation(config, sys, Stage::production(config, steps))?;
    let (eta, dt) = (config.fluid.viscosity, config.integrator.dt);
    recipe::check_time_step("integrator.dt", dt, &sim.state, &sim.dynamics, eta)?;
    let (sys, d) = (&sim.state, &sim.dynamics);
    recipe::check_coupling(
        d.forces.flow.as_ref(),
        eta,
        &sys.species,
        &sys.species_counts(),
    )?;
    // A blow-up is an overlap deeper than the smaller diameter (a disk wholly inside a
    // bigger one, or two equal disks past each other's centre: the contact law no
    // longer describes them), or than the deepest overlap of the starting state if
    // that is deeper. Overlaps of about the smaller radius are the model's own: the
    // elastic preparation stage leaves up to 1.08 radii (a 50 x 50 box, seed 4), and
    // hard collisions at gdot = 0.04 reach 1.01 radii and part again as any other.
    let overlap_limit = Some(d.forces.stats.max_overlap_ratio.max(2.0));
    let flow = d.forces.flow.as_ref();
    let v_scale = (0..sys.len())
        .map(|i| crate::flow::max_velocity_x(flow, sys.pos[i].y, sys.time))
        .fold(0.0, f64::max)
        .max(1e-12);
    let record = Record {
        overlap_limit,
        v_scale,
    };
    Ok((sim, record, 0))
}

/// Give the production the registry's observers, built for this run.
fn observe_production(
    sim: &mut Simulation,
    config: &Config,
    record: &Record,
    opts: &RunOptions,
    folder: &Folder,
) -> Result<()> {
    let (out, steps) = (&config.output, config.production_steps());
    let setup = Setup {
        folder,
        state: &sim.state,
        solved: sim.dynamics.forces.flow.fluid().is_some(),
        steps,
        shear_rate: config.fluid.shear_rate,
        viscosity: config.fluid.viscosity,
        sample_every: out.sample_every,
        trajectory_every: out.trajectory_every,
        pictures: out.pictures,
        window_start: steps - ((steps as f64 * out.profile_window) as u64).min(steps),
        overlap_limit: record.overlap_limit,
        v_scale: record.v_scale,
        progress: opts.progress,
    };
    for (trigger, observer) in crate::observe::build(&setup)? {
        sim.observe(trigger, observer);
    }
    Ok(())
}

/// The error of a production that did not complete, with what the user has: after a blow-up
/// what the observers kept, after a stop the command that continues.
fn failed(e: Error, sim: &mut Simulation, dir: &Path) -> Error {
    match e {
        Error::BlowUp { step, message } => match sim.keep_after_blow_up() {
            Ok(kept) => Error::BlowUp {
                step,
                message: std::iter::once(message)
                    .chain(kept)
                    .collect::<Vec<_>>()
                    .join("; "),
            },
            Err(e) => e,
        },
        Error::Stopped { signal, message } => Error::Stopped {
            signal,
            message: format!(
                "{message}, checkpoint written; `lanes run --resume {}` continues",
                shell_word(dir)
            ),
        },
        other => other,
    }
}

/// The summary of a completed production from the observers' report, its run's steps per
/// second `steps_per_second` (the timing of the whole left for the caller to set).
fn summarize(config: &Config, sim: &Simulation, report: Report, steps_per_second: f64) -> Summary {
    let (sys, d) = (&sim.state, &sim.dynamics);
    let gdot = config.fluid.shear_rate;
    let (zeta, zeta_paper) = analysis::zeta_both(sys, gdot, config.fluid.viscosity);
    Summary {
        n_particles: sys.len(),
        n_per_species: (sys.species.iter().zip(sys.species_counts()))
            .map(|(s, n)| (s.name.clone(), n))
            .collect(),
        integrator: format!("{:?}", config.integrator.kind).to_lowercase(),
        dt: config.integrator.dt,
        steps: config.production_steps(),
        strain: gdot * sys.time,
        delta_initial: report.delta_initial,
        delta_final: report.delta_final,
        delta_final_window_mean: report.delta_final_window_mean,
        zeta,
        zeta_paper,
        preparation_seconds: 0.0,
        wall_seconds: 0.0,
        particle_steps_per_second: match steps_per_second.is_finite() {
            true => sys.len() as f64 * steps_per_second,
            false => 0.0,
        },
        neighbor_builds: d.forces.list.builds,
        max_overlap_ratio: report.max_overlap_ratio,
        fluid: report.fluid,
    }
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
