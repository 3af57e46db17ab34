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
    Checkpoints, FluidRecorder, FluidSummary, Health, LastGood, ProfileAccumulator, Sampler,
    Snapshots, Trajectory, Trigger,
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
    /// The deepest overlap of the run, in units of the smaller radius of the pair (a blow-up is
    /// one beyond 1, or beyond the start's deepest).
    pub max_overlap_ratio: f64,
    /// A solved fluid's numbers (Reynolds number, flow rates, flattening, stationarity).
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub fluid: Option<FluidSummary>,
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
    let solved = d.forces.flow.is_solved();
    let mut fluid = match solved {
        true => Some(FluidRecorder::new(
            AtomicFile::create(dir.join("fluid_timeseries.csv"))?,
            steps / 2,
        )),
        false => None,
    };
    sim.observe(Trigger::Always, &mut health);
    sim.observe(Trigger::EveryAndLast(out.sample_every), &mut sampler);
    sim.observe(Trigger::EveryAndLast(out.sample_every), &mut last_good);
    sim.observe(Trigger::EveryAndLast(out.trajectory_every), &mut trajectory);
    sim.observe(Trigger::Every(out.checkpoint_every), &mut checkpoints);
    if out.pictures {
        sim.observe(Trigger::Always, &mut snapshots);
    }
    if let Some(f) = fluid.as_mut() {
        sim.observe(Trigger::EveryAndLast(out.sample_every), f);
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
    let fluid_summary = match (fluid.as_ref(), solved_fluid(flow)) {
        (Some(rec), Some(f)) => {
            let (csv, summary) = rec.finish(f);
            write_atomic(&dir.join("fluid_profile.csv"), csv.as_bytes())?;
            if out.pictures {
                fluid_pictures(sys, f, &summary, gdot, dir)?;
            }
            Some(summary)
        }
        _ => None,
    };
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
        fluid: fluid_summary,
    };
    let json = serde_json::to_string_pretty(&summary).map_err(|e| Error::io(dir, e))?;
    write_atomic(&dir.join("summary.json"), json.as_bytes())?;
    Ok(summary)
}

/// The flow as a solved fluid, when it is one.
fn solved_fluid(flow: &dyn Flow) -> Option<&crate::flow::navier_stokes::SolvedFluid> {
    flow.as_any().downcast_ref()
}

/// A solved fluid's pictures: `snapshot_fluid.png`, the final configuration over the fluid's
/// speed (the paper's Fig. 8), and `fluid_profile.png`, the mean profile of the last half against
/// the laminar one and the parabolic fit (Fig. 9).
fn fluid_pictures(
    sys: &System,
    f: &crate::flow::navier_stokes::SolvedFluid,
    summary: &FluidSummary,
    gdot: f64,
    dir: &Path,
) -> Result<()> {
    let ns = &f.ns;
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
        f.reynolds,
        max
    );
    let path = dir.join("snapshot_fluid.png");
    crate::plot::snapshot_on(sys, &path, 800, max.max(1e-12), &title, Some(&field))?;
    let csv =
        std::fs::read_to_string(dir.join("fluid_profile.csv")).map_err(|e| Error::io(dir, e))?;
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
        &dir.join("fluid_profile.png"),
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
