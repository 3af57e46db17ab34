//! Do the bands survive when the fluid is solved? The paper's standard case between walls, the
//! drag toward the prescribed Couette profile (`couette`) against a solved Couette fluid
//! (`ns_couette`, rho = 0.25), at zeta_paper = 0.08, 0.25 and 2.5 (eta = 0.03, 0.01, 0.001,
//! gdot = 0.01), `SEEDS` seeds each, to gdot t = 220.
//!
//! `cargo run --release --example solved_vs_prescribed -- OUT [SEEDS] [STRAIN]` writes each run
//! into OUT/<flow>_eta<eta>_seed<seed>/, the table OUT/summary.csv (per flow and eta: the mean
//! and standard deviation over the seeds of delta_inf, the mean of delta over the last fifth),
//! and OUT/delta_t.png (delta(t), mean over the seeds, per flow and eta).
use lanes::config::{BoundaryKind, Config};
use lanes::run::{RunOptions, Start};
use rayon::prelude::*;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// delta(strain) of a run's timeseries.csv.
fn delta_series(dir: &Path) -> Vec<(f64, f64)> {
    let text = std::fs::read_to_string(dir.join("timeseries.csv")).expect("timeseries.csv");
    (text.lines().skip(1))
        .map(|l| {
            let v: Vec<f64> = l
                .split(',')
                .map(|x| x.parse().unwrap_or(f64::NAN))
                .collect();
            (v[2], v[3])
        })
        .collect()
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let out = PathBuf::from(args.get(1).map_or("solved-vs-prescribed", |s| s.as_str()));
    let seeds: u64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(4);
    let strain: f64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(220.0);
    let etas = [0.03, 0.01, 0.001];
    let flows = ["couette", "ns_couette"];
    let mut jobs = vec![];
    for flow in flows {
        for eta in etas {
            for seed in 1..=seeds {
                let mut c = Config {
                    seed,
                    ..Config::default()
                };
                c.system.boundary = BoundaryKind::Walls;
                c.fluid.flow = flow.into();
                c.fluid.viscosity = eta;
                if flow == "ns_couette" {
                    c.fluid.density = Some(0.25);
                }
                c.run.strain = strain;
                c.output.trajectory_every = 0;
                c.output.checkpoint_every = 0;
                c.output.pictures = false;
                let dir = out.join(format!("{flow}_eta{eta}_seed{seed}"));
                jobs.push((flow, eta, seed, c, dir));
            }
        }
    }
    let t0 = std::time::Instant::now();
    jobs.par_iter().for_each(|(flow, eta, seed, c, dir)| {
        let opts = RunOptions {
            out_dir: dir.clone(),
            progress: false,
            replace: true,
        };
        match lanes::run::execute(c, Start::Prepare, &opts) {
            Ok(s) => eprintln!(
                "{flow} eta {eta} seed {seed}: delta {:.4} -> {:.4} (zeta_paper {:.3}), {:.0} s",
                s.delta_initial, s.delta_final_window_mean, s.zeta_paper, s.wall_seconds
            ),
            Err(e) => eprintln!("{flow} eta {eta} seed {seed}: {e}"),
        }
    });
    let mut table = String::from(
        "flow,eta,zeta_paper,seeds,delta_initial_mean,delta_inf_mean,delta_inf_std,delta_inf_stderr\n",
    );
    let mut curves: Vec<(String, Vec<(f64, f64)>)> = vec![];
    for flow in flows {
        for eta in etas {
            let runs: Vec<(Vec<(f64, f64)>, f64)> = (jobs.iter())
                .filter(|j| j.0 == flow && j.1 == eta)
                .filter_map(|j| {
                    let s = std::fs::read_to_string(j.4.join("summary.json")).ok()?;
                    let v: serde_json::Value = serde_json::from_str(&s).ok()?;
                    Some((delta_series(&j.4), v["zeta_paper"].as_f64()?))
                })
                .collect();
            if runs.is_empty() {
                continue;
            }
            let inf: Vec<f64> = (runs.iter())
                .map(|(d, _)| {
                    let tail = &d[d.len() - d.len() / 5..];
                    tail.iter().map(|p| p.1).sum::<f64>() / tail.len() as f64
                })
                .collect();
            let init: f64 = runs.iter().map(|(d, _)| d[0].1).sum::<f64>() / runs.len() as f64;
            let n = inf.len() as f64;
            let mean = inf.iter().sum::<f64>() / n;
            let std =
                (inf.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0)).sqrt();
            let _ = writeln!(
                table,
                "{flow},{eta},{:.4},{},{init:.4},{mean:.4},{std:.4},{:.4}",
                runs[0].1,
                inf.len(),
                std / n.sqrt()
            );
            let len = runs.iter().map(|r| r.0.len()).min().unwrap_or(0);
            let mean_curve: Vec<(f64, f64)> = (0..len)
                .map(|k| {
                    let d = runs.iter().map(|r| r.0[k].1).sum::<f64>() / runs.len() as f64;
                    (runs[0].0[k].0, d)
                })
                .collect();
            curves.push((format!("{flow}, zeta {:.2}", runs[0].1), mean_curve));
        }
    }
    std::fs::create_dir_all(&out).expect("out");
    std::fs::write(out.join("summary.csv"), &table).expect("summary.csv");
    let series: Vec<lanes::plot::Series> = (curves.iter())
        .map(|(l, p)| lanes::plot::Series {
            label: l.clone(),
            points: p,
        })
        .collect();
    lanes::plot::lines(
        &out.join("delta_t.png"),
        "delta(t), prescribed Couette profile against a solved Couette fluid",
        "gdot t",
        "delta (mean over seeds)",
        &series,
    )
    .expect("delta_t.png");
    print!("{table}");
    eprintln!("{} runs in {:.0} s", jobs.len(), t0.elapsed().as_secs_f64());
}
