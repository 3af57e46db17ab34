//! `lanes reproduce`: the paper's results from its configs, run side by side on all cores:
//! delta(t) for four viscosities (Fig. 5), the final delta against zeta for several viscosities
//! and shear rates (Fig. 6), the Poiseuille channel at c = 0.4 and 0.6 (Fig. 7), with pictures,
//! CSV tables and a short report.

use crate::config::{BoundaryKind, Config};
use crate::error::{Error, Result};
use crate::io::write_atomic;
use crate::plot::{self, Series};
use crate::run::{self, RunOptions, Start, Summary};
use rayon::prelude::*;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// One run of the reproduction.
#[derive(Debug, Clone)]
struct Job {
    name: String,
    config: Config,
}

/// Options: `strain_scale` shortens every run (1 = the paper's lengths), `box_size` overrides
/// the 100 x 100 box (for quick checks).
#[derive(Debug, Clone)]
pub struct ReproduceOptions {
    pub out_dir: PathBuf,
    pub strain_scale: f64,
    pub box_size: Option<f64>,
    /// Replace an earlier reproduction's outputs in the folder (`--force`).
    pub replace: bool,
}

/// The files `lanes reproduce` writes: its report and figures, and a `lanes run` folder per
/// run (`fig5_*`, `fig6_*`, `fig7_*`).
pub const OUTPUTS: crate::io::Outputs = crate::io::Outputs {
    program: "lanes reproduce",
    names: &[
        "report.md",
        "fig5_delta_t.png",
        "fig6_collapse.csv",
        "fig6_collapse.png",
    ],
    patterns: &[("fig7_", ".png")],
    folders: &[("fig", "", &run::OUTPUTS)],
};

fn shear(eta: f64, gdot: f64, o: &ReproduceOptions) -> Config {
    let mut c = Config::default();
    c.fluid.viscosity = eta;
    c.fluid.shear_rate = gdot;
    c.run.strain = 220.0 * o.strain_scale;
    c.output.trajectory_every = 0;
    if let Some(l) = o.box_size {
        c.system.box_size = [l, l];
    }
    c
}

fn jobs(o: &ReproduceOptions) -> Vec<Job> {
    let mut v = vec![];
    for eta in [0.001, 0.004, 0.01, 0.03] {
        v.push(Job {
            name: format!("fig5_eta{eta}"),
            config: shear(eta, 0.01, o),
        });
    }
    for eta in [0.002, 0.006, 0.02] {
        v.push(Job {
            name: format!("fig6_eta{eta}"),
            config: shear(eta, 0.01, o),
        });
    }
    for gdot in [0.005, 0.02, 0.04] {
        v.push(Job {
            name: format!("fig6_gdot{gdot}"),
            config: shear(0.01, gdot, o),
        });
    }
    for c in [0.4, 0.6] {
        let mut cfg = shear(0.01, 0.01, o);
        cfg.system.boundary = BoundaryKind::Walls;
        cfg.fluid.flow = "poiseuille".into();
        cfg.system.area_fraction = c;
        cfg.run.strain = 100.0 * o.strain_scale;
        v.push(Job {
            name: format!("fig7_c{c}"),
            config: cfg,
        });
    }
    v
}

fn read_series(path: &Path, col: usize) -> Result<Vec<(f64, f64)>> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    Ok(text
        .lines()
        .skip(1)
        .filter_map(|l| {
            let t: Vec<&str> = l.split(',').collect();
            Some((t.get(2)?.parse().ok()?, t.get(col)?.parse().ok()?))
        })
        .collect())
}

/// Run everything into `o.out_dir`; returns the report text.
pub fn reproduce(o: &ReproduceOptions) -> Result<String> {
    OUTPUTS.claim(&o.out_dir, o.replace)?;
    let jobs = jobs(o);
    let results: Vec<Result<Summary>> = jobs
        .par_iter()
        .map(|j| {
            let opts = RunOptions {
                out_dir: o.out_dir.join(&j.name),
                progress: false,
                replace: true,
            };
            run::execute(&j.config, Start::Prepare, &opts)
        })
        .collect();
    let mut done = vec![];
    for (j, r) in jobs.iter().zip(results) {
        done.push((
            j,
            r.map_err(|e| Error::Verification(format!("{}: {e}", j.name)))?,
        ));
    }
    let mut report = String::from("# lanes reproduce: Santra, Schwarzer, Herrmann\n\n");
    let _ = writeln!(
        report,
        "Runs of {} disks (box {}), strain scale {}.\n",
        done[0].1.n_particles, done[0].0.config.system.box_size[0], o.strain_scale
    );

    // Fig. 5: delta(t) for four viscosities.
    let fig5: Vec<(String, Vec<(f64, f64)>)> = done
        .iter()
        .filter(|(j, _)| j.name.starts_with("fig5"))
        .map(|(j, s)| {
            let pts =
                read_series(&o.out_dir.join(&j.name).join("timeseries.csv"), 3).unwrap_or_default();
            (
                format!(
                    "eta = {}, zeta = {:.2}",
                    j.config.fluid.viscosity, s.zeta_paper
                ),
                pts,
            )
        })
        .collect();
    let series: Vec<Series> = fig5
        .iter()
        .map(|(l, p)| Series {
            label: l.clone(),
            points: p,
        })
        .collect();
    plot::lines(
        &o.out_dir.join("fig5_delta_t.png"),
        "Fig. 5: segregation parameter",
        "gdot t",
        "delta",
        &series,
    )?;
    report.push_str("## Fig. 5: delta(t), gdot = 0.01\n\n| eta | zeta (paper's convention) | delta at start | final delta (mean over the last fifth) |\n| --- | --- | --- | --- |\n");
    for (j, s) in done.iter().filter(|(j, _)| j.name.starts_with("fig5")) {
        let _ = writeln!(
            report,
            "| {} | {:.3} | {:.3} | {:.3} |",
            j.config.fluid.viscosity, s.zeta_paper, s.delta_initial, s.delta_final_window_mean
        );
    }

    // Fig. 6: final delta against zeta.
    let mut csv = String::from("name,eta,gdot,zeta,zeta_paper,delta_final\n");
    let (mut by_eta, mut by_gdot) = (vec![], vec![]);
    for (j, s) in done.iter().filter(|(j, _)| !j.name.starts_with("fig7")) {
        let _ = writeln!(
            csv,
            "{},{},{},{},{},{}",
            j.name,
            j.config.fluid.viscosity,
            j.config.fluid.shear_rate,
            s.zeta,
            s.zeta_paper,
            s.delta_final_window_mean
        );
        let p = (s.zeta_paper.log10(), s.delta_final_window_mean);
        if j.config.fluid.shear_rate == 0.01 {
            by_eta.push(p);
        }
        if j.config.fluid.viscosity == 0.01 {
            by_gdot.push(p);
        }
    }
    by_eta.sort_by(|a, b| a.0.total_cmp(&b.0));
    by_gdot.sort_by(|a, b| a.0.total_cmp(&b.0));
    write_atomic(&o.out_dir.join("fig6_collapse.csv"), csv.as_bytes())?;
    plot::points(
        &o.out_dir.join("fig6_collapse.png"),
        "Fig. 6: final delta against zeta",
        "log10 zeta (paper's convention)",
        "delta",
        &[
            Series {
                label: "gdot = 0.01, eta varied".into(),
                points: &by_eta,
            },
            Series {
                label: "eta = 0.01, gdot varied".into(),
                points: &by_gdot,
            },
        ],
    )?;
    report.push_str("\n## Fig. 6: final delta against zeta\n\n| run | eta | gdot | zeta (paper) | final delta |\n| --- | --- | --- | --- | --- |\n");
    let mut rows: Vec<_> = done
        .iter()
        .filter(|(j, _)| !j.name.starts_with("fig7"))
        .collect();
    rows.sort_by(|a, b| a.1.zeta_paper.total_cmp(&b.1.zeta_paper));
    for (j, s) in rows {
        let _ = writeln!(
            report,
            "| {} | {} | {} | {:.3} | {:.3} |",
            j.name,
            j.config.fluid.viscosity,
            j.config.fluid.shear_rate,
            s.zeta_paper,
            s.delta_final_window_mean
        );
    }

    // Fig. 7: Poiseuille concentration profiles.
    report.push_str("\n## Fig. 7: Poiseuille channel, eta = 0.01, gdot(L/4) = 0.01\n\n| c | area fraction, middle fifth | within L/10 of the walls | small / big area fraction in the 3 strips at each wall |\n| --- | --- | --- | --- |\n");
    for (j, _) in done.iter().filter(|(j, _)| j.name.starts_with("fig7")) {
        let path = o.out_dir.join(&j.name).join("profiles.csv");
        let text = std::fs::read_to_string(&path).map_err(|e| Error::io(&path, e))?;
        let rows: Vec<Vec<f64>> = text
            .lines()
            .skip(1)
            .map(|l| {
                l.split(',')
                    .map(|t| t.parse().unwrap_or(f64::NAN))
                    .collect()
            })
            .collect();
        let n = rows.len();
        let mean = |range: &[usize], col: usize| {
            range.iter().map(|&k| rows[k][col]).sum::<f64>() / range.len() as f64
        };
        let middle: Vec<usize> = (2 * n / 5..3 * n / 5).collect();
        let walls: Vec<usize> = (0..n / 10).chain(n - n / 10..n).collect();
        let edge: Vec<usize> = (0..3).chain(n - 3..n).collect();
        // Columns: y, a_small, a_big, c, ...
        let _ = writeln!(
            report,
            "| {} | {:.3} | {:.3} | {:.3} / {:.3} |",
            j.config.system.area_fraction,
            mean(&middle, 3),
            mean(&walls, 3),
            mean(&edge, 1),
            mean(&edge, 2)
        );
    }
    report.push_str("\nEach run's folder holds its snapshots, delta(t), profiles and summary.\n");
    write_atomic(&o.out_dir.join("report.md"), report.as_bytes())?;
    Ok(report)
}
