//! `lanes run`: preparation, production and every output file of a run directory.
//!
//! Files are written under temporary names and renamed when complete, so an interrupted or
//! failed run never leaves a half-written file under a final name. A run that blows up writes
//! what it had (time series, trajectory frames) and the last good state, then reports the step
//! and the particles involved.

use crate::analysis::{self, Strips};
use crate::config::Config;
use crate::error::{Error, Result};
use crate::io::{self, dump, write_atomic};
use crate::simulation::{self, ProfileAccumulator, Sample, Stage, check_health};
use crate::system::System;
use serde::Serialize;
use std::io::Write;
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

/// Streams a file under a temporary name; `finish` renames it.
struct Stream {
    path: PathBuf,
    tmp: PathBuf,
    out: std::io::BufWriter<std::fs::File>,
}

impl Stream {
    fn create(path: PathBuf) -> Result<Stream> {
        let tmp = io::temp_name(&path);
        let f = std::fs::File::create(&tmp).map_err(|e| Error::io(&tmp, e))?;
        Ok(Stream {
            path,
            tmp,
            out: std::io::BufWriter::new(f),
        })
    }
    fn finish(mut self) -> Result<()> {
        self.out.flush().map_err(|e| Error::io(&self.tmp, e))?;
        drop(self.out);
        std::fs::rename(&self.tmp, &self.path).map_err(|e| Error::io(&self.path, e))
    }
    fn err(&self, e: std::io::Error) -> Error {
        Error::io(&self.tmp, e)
    }
}

/// Append a trajectory frame of `sys`, its disks shown as [`Dynamics::frame_cell`] says (so that
/// a LAMMPS-compatible run's frames are LAMMPS's).
///
/// [`Dynamics::frame_cell`]: crate::integrate::Dynamics::frame_cell
fn write_frame(out: &mut Stream, sys: &System, d: &crate::integrate::Dynamics) -> Result<()> {
    let wrap = d.frame_cell(&sys.cell);
    dump::write_frame_in(&mut out.out, sys, wrap.as_ref(), sys.step).map_err(|e| out.err(e))
}

/// Save a state as a JSON checkpoint and a LAMMPS data file beside it.
pub fn write_state(sys: &System, json: &Path) -> Result<()> {
    let sys = &*sys.by_id();
    let text = serde_json::to_string(sys).map_err(|e| Error::io(json, e))?;
    write_atomic(json, text.as_bytes())?;
    write_atomic(
        &json.with_extension("data"),
        io::data::to_data_string(sys).as_bytes(),
    )
}

/// Options of one run.
pub struct RunOptions {
    pub out_dir: PathBuf,
    pub progress: bool,
}

/// Execute a whole run into `opts.out_dir` (with the thread pool kept awake for a system large
/// enough for its parallel phases, see [`crate::system::keep_awake`]).
pub fn execute(config: &Config, start: Start, opts: &RunOptions) -> Result<Summary> {
    let n = match &start {
        Start::Prepare => config.species_counts().iter().sum(),
        Start::State(s) => s.len(),
    };
    crate::system::keep_awake(n, || execute_here(config, start, opts))
}

/// [`execute`] on the calling thread.
fn execute_here(config: &Config, start: Start, opts: &RunOptions) -> Result<Summary> {
    let dir = &opts.out_dir;
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    write_atomic(&dir.join("config.toml"), config.to_toml().as_bytes())?;
    let t0 = Instant::now();
    let mut sys = match start {
        Start::Prepare => simulation::prepare(config)?,
        Start::State(s) => *s,
    };
    let prep_seconds = t0.elapsed().as_secs_f64();
    let steps = config.production_steps();
    let gdot = config.fluid.shear_rate;
    let stage = Stage {
        restitution: config.contact.restitution,
        fluid: true,
        steps,
    };
    let mut d = simulation::dynamics(config, &mut sys, stage);
    let mut integ = crate::integrate::from_kind(config.integrator.kind);
    integ.setup(&mut sys, &mut d);
    // A blow-up is an overlap deeper than the smaller radius, or than the deepest overlap of the
    // starting state if that is deeper (the elastic preparation stage can leave a few).
    let overlap_limit = Some(d.forces.stats.max_overlap_ratio.max(1.0));

    let mut ts = Stream::create(dir.join("timeseries.csv"))?;
    writeln!(ts.out, "{}", Sample::HEADER).map_err(|e| ts.err(e))?;
    let mut traj = Stream::create(dir.join("trajectory.lammpstrj"))?;
    let first = Sample::measure(&sys, &d, gdot);
    writeln!(ts.out, "{}", first.csv()).map_err(|e| ts.err(e))?;
    write_frame(&mut traj, &sys, &d)?;
    let mut delta_series = vec![(first.strain, first.delta)];
    let pictures = config.output.pictures;
    let v_scale = (0..sys.len())
        .map(|i| d.forces.flow.velocity(sys.pos[i].y).abs())
        .fold(0.0, f64::max)
        .max(1e-12);
    let fig_strains = [0.0, 20.0, 70.0, 110.0, 220.0];
    let mut next_fig = 0;
    let snapshot = |sys: &System, name: &str| -> Result<()> {
        if pictures {
            let title = format!(
                "gdot*t = {:.1}   delta = {:.4}",
                gdot * sys.time,
                analysis::delta(sys)
            );
            crate::plot::snapshot(sys, &dir.join(name), 800, v_scale, &title)?;
        }
        Ok(())
    };
    while next_fig < fig_strains.len() && fig_strains[next_fig] <= first.strain + 1e-9 {
        next_fig += 1;
    }
    snapshot(&sys, "snapshot_initial.png")?;

    let bar = progress_bar(opts.progress, steps);
    let window_start = steps - ((steps as f64 * config.output.profile_window) as u64).min(steps);
    let mut profiles = ProfileAccumulator::default();
    let mut window_deltas = vec![];
    let mut last_good = sys.clone();
    let mut max_overlap: f64 = 0.0;
    let t_run = Instant::now();
    let mut failure = None;
    let out = &config.output;
    for k in 1..=steps {
        let sampled = k % out.sample_every == 0 || k == steps;
        // The full contact statistics only for the steps that are sampled.
        d.forces.full_stats = sampled;
        integ.advance(&mut sys, &mut d);
        if let Err(e) = check_health(&sys, &d, overlap_limit) {
            failure = Some(e);
            break;
        }
        max_overlap = max_overlap.max(d.forces.stats.max_overlap_ratio);
        if sampled {
            let s = Sample::measure(&sys, &d, gdot);
            writeln!(ts.out, "{}", s.csv()).map_err(|e| ts.err(e))?;
            delta_series.push((s.strain, s.delta));
            if k >= window_start {
                profiles.add(&Strips::measure(&sys, 1.0));
                window_deltas.push(s.delta);
            }
            last_good = sys.clone();
            bar.set_position(k);
            let rate = sys.len() as f64 * k as f64 / t_run.elapsed().as_secs_f64().max(1e-9);
            bar.set_message(format!(
                "strain {:.1}  delta {:.4}  {:.2e} particle-steps/s",
                s.strain, s.delta, rate
            ));
        }
        if (out.trajectory_every > 0 && k % out.trajectory_every == 0) || k == steps {
            write_frame(&mut traj, &sys, &d)?;
        }
        if out.checkpoint_every > 0 && k % out.checkpoint_every == 0 {
            write_state(&sys, &dir.join("checkpoint.json"))?;
        }
        if next_fig < fig_strains.len() && gdot * sys.time >= fig_strains[next_fig] - 1e-9 {
            snapshot(
                &sys,
                &format!("snapshot_strain_{:03}.png", fig_strains[next_fig] as u64),
            )?;
            next_fig += 1;
        }
    }
    bar.finish_and_clear();
    let run_seconds = t_run.elapsed().as_secs_f64();
    ts.finish()?;
    traj.finish()?;
    if let Some(e) = failure {
        write_state(&last_good, &dir.join("last_good_state.json"))?;
        return Err(match e {
            Error::BlowUp { step, message } => Error::BlowUp {
                step,
                message: format!(
                    "{message}; last good state (step {}) written to {}",
                    last_good.step,
                    dir.join("last_good_state.json").display()
                ),
            },
            other => other,
        });
    }
    write_state(&sys, &dir.join("final_state.json"))?;
    write_atomic(
        &dir.join("profiles.csv"),
        profiles
            .csv(&sys, &d.forces.flow, config.fluid.viscosity)
            .as_bytes(),
    )?;
    if pictures {
        snapshot(&sys, "snapshot_final.png")?;
        profile_pictures(&profiles, &sys, &d.forces.flow, dir)?;
        crate::plot::lines(
            &dir.join("delta.png"),
            "segregation parameter",
            "gdot t",
            "delta",
            &[crate::plot::Series {
                label: String::new(),
                points: &delta_series,
            }],
        )?;
    }
    let (zeta, zeta_paper) = analysis::zeta_both(&sys, gdot, config.fluid.viscosity);
    let counts = config.species_counts();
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
        max_overlap_ratio: max_overlap,
    };
    let _ = counts;
    let json = serde_json::to_string_pretty(&summary).map_err(|e| Error::io(dir, e))?;
    write_atomic(&dir.join("summary.json"), json.as_bytes())?;
    Ok(summary)
}

/// profiles.png (area fractions against y) and velocity.png (mean v_x of the disks against u(y)).
fn profile_pictures(
    p: &ProfileAccumulator,
    sys: &System,
    flow: &crate::flow::Flow,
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
    let u: Vec<(f64, f64)> = ys.iter().map(|&y| (y, flow.velocity(y))).collect();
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
