//! `lanes run`: preparation, production and every output file of a run directory.
//!
//! Files are written under temporary names and renamed when complete, so an interrupted or
//! failed run never leaves a half-written file under a final name. A run that blows up writes
//! what it had (time series, trajectory frames) and the last good state, then reports the step
//! and the particles involved.

use crate::analysis;
use crate::config::Config;
use crate::error::{Error, Result};
use crate::flow::Flow;
use crate::io::{AtomicFile, write_atomic};
use crate::observe::{
    Checkpoints, Health, LastGood, ProfileAccumulator, Sampler, Snapshots, Trajectory, Trigger,
};
use crate::recipe::{self, Stage};
use crate::system::System;
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Where a run starts.
pub enum Start {
    /// The paper's preparation from random positions.
    Prepare,
    /// A given state (from `--initial`): no preparation, velocities kept.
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
    pub preparation_seconds: f64,
    pub wall_seconds: f64,
    pub particle_steps_per_second: f64,
    pub neighbor_builds: u64,
    pub max_overlap_ratio: f64,
}

/// Options of one run.
pub struct RunOptions {
    pub out_dir: PathBuf,
    pub progress: bool,
}

/// Execute a whole run into `opts.out_dir` (with the thread pool kept awake for a system large
/// enough for its parallel phases, see [`crate::parallel::keep_awake`]).
pub fn execute(config: &Config, start: Start, opts: &RunOptions) -> Result<Summary> {
    let n = match &start {
        Start::Prepare => config.species_counts().iter().sum(),
        Start::State(s) => s.len(),
    };
    let tuning = crate::params::Tuning::default();
    crate::parallel::keep_awake(n, &tuning, || execute_here(config, start, opts))
}

/// [`execute`] on the calling thread: the preparation (or the given state), then the
/// production as a [`crate::simulation::Simulation`] with its observers (health check, time
/// series, last good state, trajectory, checkpoints, snapshots), then the final files.
fn execute_here(config: &Config, start: Start, opts: &RunOptions) -> Result<Summary> {
    let dir = &opts.out_dir;
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    write_atomic(&dir.join("config.toml"), config.to_toml().as_bytes())?;
    let t0 = Instant::now();
    let sys = match start {
        Start::Prepare => recipe::prepare(config)?,
        Start::State(s) => *s,
    };
    let prep_seconds = t0.elapsed().as_secs_f64();
    let steps = config.production_steps();
    let gdot = config.fluid.shear_rate;
    let mut sim = recipe::simulation(config, sys, Stage::production(config, steps));
    let (sys, d) = (&sim.state, &sim.dynamics);
    // A blow-up is an overlap deeper than the smaller radius, or than the deepest overlap of the
    // starting state if that is deeper (the elastic preparation stage can leave a few).
    let overlap_limit = Some(d.forces.stats.max_overlap_ratio.max(1.0));
    let out = &config.output;
    let window_start = steps - ((steps as f64 * out.profile_window) as u64).min(steps);
    let v_scale = (0..sys.len())
        .map(|i| crate::flow::velocity_x(d.forces.flow.as_ref(), sys.pos[i].y).abs())
        .fold(0.0, f64::max)
        .max(1e-12);
    let mut health = Health::new(overlap_limit);
    let series = AtomicFile::create(dir.join("timeseries.csv"))?;
    let mut sampler = Sampler::new(
        series,
        gdot,
        window_start,
        progress_bar(opts.progress, steps),
    );
    let mut last_good = LastGood::new(sys);
    let mut trajectory = Trajectory::new(AtomicFile::create(dir.join("trajectory.lammpstrj"))?);
    let mut checkpoints = Checkpoints {
        path: dir.join("checkpoint.json"),
    };
    let mut snapshots = Snapshots::new(dir.clone(), gdot, v_scale);
    sim.observe(Trigger::Always, &mut health);
    sim.observe(Trigger::EveryAndLast(out.sample_every), &mut sampler);
    sim.observe(Trigger::EveryAndLast(out.sample_every), &mut last_good);
    sim.observe(Trigger::EveryAndLast(out.trajectory_every), &mut trajectory);
    sim.observe(Trigger::Every(out.checkpoint_every), &mut checkpoints);
    if out.pictures {
        sim.observe(Trigger::Always, &mut snapshots);
    }
    let t_run = Instant::now();
    let outcome = sim.run(steps);
    let run_seconds = t_run.elapsed().as_secs_f64();
    let sim = sim.detach();
    if let Err(e) = outcome {
        return Err(match e {
            Error::BlowUp { step, message } => {
                let path = dir.join("last_good_state.json");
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
            other => other,
        });
    }
    let (sys, d) = (&sim.state, &sim.dynamics);
    let flow = d.forces.flow.as_ref();
    crate::io::write_state(sys, &dir.join("final_state.json"))?;
    write_atomic(
        &dir.join("profiles.csv"),
        sampler
            .profiles
            .csv(sys, flow, config.fluid.viscosity)
            .as_bytes(),
    )?;
    let first = sampler.first.expect("the sampler begins with the run");
    let delta_series = &sampler.delta_series;
    if out.pictures {
        snapshots.draw(sys, "snapshot_final.png")?;
        profile_pictures(&sampler.profiles, sys, flow, dir)?;
        crate::plot::lines(
            &dir.join("delta.png"),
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
        preparation_seconds: prep_seconds,
        wall_seconds: t0.elapsed().as_secs_f64(),
        particle_steps_per_second: if run_seconds > 0.0 {
            sys.len() as f64 * steps as f64 / run_seconds
        } else {
            0.0
        },
        neighbor_builds: d.forces.list.builds,
        max_overlap_ratio: health.max_overlap,
    };
    let json = serde_json::to_string_pretty(&summary).map_err(|e| Error::io(dir, e))?;
    write_atomic(&dir.join("summary.json"), json.as_bytes())?;
    Ok(summary)
}

/// profiles.png (area fractions against y) and velocity.png (mean v_x of the disks against u(y)).
fn profile_pictures(
    p: &ProfileAccumulator,
    sys: &System,
    flow: &dyn Flow,
    dir: &Path,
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
        &dir.join("profiles.png"),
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
        .map(|&y| (y, crate::flow::velocity_x(flow, y)))
        .collect();
    crate::plot::lines(
        &dir.join("velocity.png"),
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
    use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
    if !enabled || !std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::with_draw_target(Some(steps), ProgressDrawTarget::stderr());
    bar.set_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} steps  {msg}  ETA {eta}")
            .expect("template"),
    );
    bar
}
