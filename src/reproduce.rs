//! `lanes reproduce`: the paper's results as sweeps with several seeds per point (one queue on
//! all cores), with statistics: the snapshot sequences of Figs. 3 and 4, delta(t) for four
//! viscosities with a band of one standard deviation (Fig. 5), delta_inf against zeta for the
//! constant-gdot and constant-eta series with standard errors and their collapse as an
//! equivalence test at the zetas they share (Fig. 6), the scatter between seeds against the box
//! size with its own interval, the rise of delta over its start out to zeta 25 and without fluid,
//! the Poiseuille channel at c = 0.4 and 0.6 (Fig. 7), and `report.md` with a row per
//! claim of the paper. `--quick` is the same on smaller boxes with fewer seeds (minutes);
//! `--extended` adds the question of Appendix B (zeta / ell across area fractions).
//!
//! Every part is a [`crate::sweep`] in a sub-folder: a killed reproduction run again with the
//! same options continues where it was.

use crate::config::{NS_CHANNEL, NS_CHANNEL_FIXED};
use crate::error::{Error, Result};
use crate::io::folder::{Existing, Folder, Kind, from_record, record_of};
use crate::io::write_atomic;
use crate::plot::{self, Spread};
use crate::stats::{self, Stats};
use crate::sweep::{self, Job, Mode, Outcome, Spec, Vary};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Options of a reproduction.
#[derive(Debug, Clone)]
pub struct ReproduceOptions {
    pub out_dir: PathBuf,
    /// Smaller boxes and fewer seeds.
    pub quick: bool,
    /// Also the area-fraction series of Appendix B.
    pub extended: bool,
    /// Seeds per point instead of the scale's (10, quick 4).
    pub seeds: Option<u64>,
    /// Runs at a time.
    pub jobs: usize,
    pub progress: bool,
    /// Replace another reproduction's outputs in the folder (`--force`).
    pub replace: bool,
}

/// The sizes of a reproduction.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Scale {
    pub box_size: f64,
    pub strain: f64,
    pub channel_strain: f64,
    pub seeds: u64,
    pub extended: bool,
}

impl Scale {
    pub fn of(o: &ReproduceOptions) -> Scale {
        let (box_size, seeds) = if o.quick { (50.0, 4) } else { (100.0, 10) };
        Scale {
            box_size,
            strain: 220.0,
            channel_strain: 100.0,
            seeds: o.seeds.unwrap_or(seeds),
            extended: o.extended,
        }
    }
}

/// The viscosities of the constant-gdot series (gdot = 0.01): Fig. 5's four and three more,
/// so that the zeta of each point of the constant-eta series is also one of this series'.
pub const ETAS: [f64; 7] = [0.001, 0.0025, 0.004, 0.005, 0.01, 0.02, 0.03];
/// Fig. 5's viscosities.
pub const FIG5_ETAS: [f64; 4] = [0.001, 0.004, 0.01, 0.03];
/// The constant-gdot series continued to large zeta (zeta_paper = 10 and 25) and without fluid
/// (eta = 0: no drag), from the same starts as [`ETAS`].
pub const LARGE_ZETA_ETAS: [f64; 3] = [2.5e-4, 1e-4, 0.0];
/// The viscosity of the scatter's box series (its box of the scale's size is the
/// constant-gdot series' point at this viscosity).
pub const SCATTER_ETA: f64 = 0.01;
/// The fluid densities of the solved-fluid study (`--extended`): fluid-to-disk mass ratios
/// rho L^2 / sum m of 0.30, 2.99 and 29.9 (the default config's disks carry 0.1906 of mass per
/// unit area, [`disk_mass_per_area`]).
pub const SOLVED_DENSITIES: [f64; 3] = [0.057, 0.57, 5.7];
/// The study's series at one Reynolds number across zeta, Re = rho (gdot L / 2)(L / 2) / eta
/// (rho follows eta; 625 is rho = 0.25 at eta = 0.01 in the 100 x 100 box).
pub const SOLVED_RE: f64 = 625.0;
/// The study's sweep folders: a mass ratio each, then the matched Reynolds number.
const SOLVED_SWEEPS: [&str; 4] = [
    "solved_ratio0.3",
    "solved_ratio3",
    "solved_ratio30",
    "solved_re625",
];

/// The disks' mass per unit area of the default config (the same at every box size: the area
/// fraction fixes it).
pub fn disk_mass_per_area() -> f64 {
    let c = crate::config::Config::default();
    let m: f64 = (crate::recipe::species(&c).iter().zip(c.species_counts()))
        .map(|(s, n)| s.mass * n as f64)
        .sum();
    m / (c.system.box_size[0] * c.system.box_size[1])
}

/// The shear rates of the constant-eta series (eta = 0.01).
pub const GDOTS: [f64; 4] = [0.005, 0.01, 0.02, 0.04];
/// The channel's area fractions (Fig. 7).
pub const CHANNEL_C: [f64; 2] = [0.4, 0.6];
/// The area fractions of the extended series (Appendix B).
pub const AREA_C: [f64; 4] = [0.4, 0.5, 0.6, 0.7];
/// Three species of radii 1, 2, 4 (the paper's ratio 4 between the extremes) with numbers
/// 1 : 1/4 : 1/16, so that each holds the same area.
pub const THREE_SPECIES: [(f64, f64); 3] = [(1.0, 1.0), (2.0, 0.25), (4.0, 0.0625)];
/// Classes of the continuous radius distribution: uniform in number between 1 and 4.
pub const CONTINUUM_CLASSES: usize = 16;

/// The continuous distribution as [`CONTINUUM_CLASSES`] species (radius ratio, number ratio).
pub fn continuum() -> Vec<(f64, f64)> {
    (0..CONTINUUM_CLASSES)
        .map(|k| (1.0 + 3.0 * k as f64 / (CONTINUUM_CLASSES - 1) as f64, 1.0))
        .collect()
}

/// What writes a reproduction's folder: `lanes reproduce`, its manifest `reproduce.json` (its
/// sweeps are sub-folders with their own manifests).
pub const KIND: Kind = Kind {
    program: "lanes reproduce",
    manifest: "reproduce.json",
    version: 2,
    hint: "",
};

/// `lanes reproduce`'s own field of `reproduce.json`: the scale, so that a reproduction of
/// other options is not mixed in.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Manifest {
    scale: Scale,
}

/// One claim of the paper, its words, what lanes measured, and whether that agrees.
#[derive(Debug, Clone)]
pub struct Claim {
    pub claim: String,
    pub paper: String,
    pub measured: String,
    pub agrees: bool,
}

/// A point with its error bar: (x, y, error).
type Bar = (f64, f64, f64);
/// A varied value and the statistics of its point.
type Valued = (f64, Stats);

/// The numbers of a reproduction.
#[derive(Debug, Clone)]
pub struct Reproduction {
    pub report: String,
    pub claims: Vec<Claim>,
    /// The constant-gdot series: (eta, zeta_paper, delta_inf statistics).
    pub by_eta: Vec<(f64, f64, Stats)>,
    /// The constant-eta series: (gdot, zeta_paper, delta_inf statistics).
    pub by_gdot: Vec<(f64, f64, Stats)>,
    /// The F-test of one common curve against one per series (None: too few points).
    pub collapse: Option<stats::NestedF>,
}

/// The box sizes of the scatter's series besides the scale's own: half and twice it (the
/// quick scale: half only).
fn scatter_boxes(s: &Scale) -> Vec<f64> {
    match s.box_size >= 100.0 {
        true => vec![0.5 * s.box_size, 2.0 * s.box_size],
        false => vec![0.5 * s.box_size],
    }
}

/// The sweeps of a reproduction: (folder, spec).
fn specs(s: &Scale) -> Vec<(&'static str, Spec)> {
    let common = |pictures: bool| -> Vec<String> {
        vec![
            format!("system.box=[{0:?},{0:?}]", s.box_size),
            format!("run.strain={:?}", s.strain),
            "output.trajectory_every=0".into(),
            format!("output.pictures={pictures}"),
        ]
    };
    let spec = |set: Vec<String>, vary: Vec<Vary>, seeds: u64| Spec {
        config: crate::config::DEFAULT_TOML.into(),
        set,
        vary,
        seeds,
    };
    let vary = |key: &str, v: &[f64]| Vary {
        key: key.into(),
        values: v.iter().map(|x| format!("{x:?}")).collect(),
    };
    let channel = |c: &[f64], pictures: bool| {
        let mut set = common(pictures);
        set.extend([
            "system.boundary=walls".to_string(),
            "fluid.flow=poiseuille".into(),
            format!("run.strain={:?}", s.channel_strain),
        ]);
        spec(set, vec![vary("system.area_fraction", c)], s.seeds)
    };
    let mut v = vec![
        (
            "shear_eta",
            spec(common(false), vec![vary("fluid.viscosity", &ETAS)], s.seeds),
        ),
        (
            "shear_gdot",
            // Seeds apart from the other series', so that its point at eta = gdot = 0.01 is
            // an independent sample.
            spec(
                [common(false), vec!["seed=1001".into()]].concat(),
                vec![vary("fluid.shear_rate", &GDOTS)],
                s.seeds,
            ),
        ),
        ("channel", channel(&CHANNEL_C, true)),
        (
            "shear_large_zeta",
            spec(
                common(false),
                vec![vary("fluid.viscosity", &LARGE_ZETA_ETAS)],
                s.seeds,
            ),
        ),
        (
            "scatter_box",
            // The scatter between seeds at other box sizes (the scale's own is shear_eta's).
            spec(
                (common(false).into_iter())
                    .filter(|k| !k.starts_with("system.box="))
                    .chain([format!("fluid.viscosity={SCATTER_ETA:?}")])
                    .collect(),
                vec![Vary {
                    key: "system.box".into(),
                    values: (scatter_boxes(s).iter())
                        .map(|b| format!("[{b:?},{b:?}]"))
                        .collect(),
                }],
                s.seeds,
            ),
        ),
        (
            "fig3",
            spec(
                [common(true), vec!["fluid.viscosity=0.001".into()]].concat(),
                vec![],
                1,
            ),
        ),
        (
            "fig4",
            spec(
                [common(true), vec!["fluid.viscosity=0.01".into()]].concat(),
                vec![],
                1,
            ),
        ),
        // Figs. 8 and 9: the paper's Navier-Stokes channel at its own size (80 x 40), and the
        // same channel with the fixed parabolic profile.
        (
            "fig8_ns",
            Spec {
                config: NS_CHANNEL.into(),
                set: vec![],
                vary: vec![],
                seeds: s.seeds,
            },
        ),
        (
            "fig8_fixed",
            Spec {
                config: NS_CHANNEL_FIXED.into(),
                set: vec![],
                vary: vec![],
                seeds: s.seeds,
            },
        ),
    ];
    if s.extended {
        let species = |list: &[(f64, f64)]| {
            let tables: Vec<String> = (list.iter().enumerate())
                .map(|(k, (r, n))| {
                    format!(
                        "{{name=\"s{}\",radius_ratio={r:?},number_ratio={n:?}}}",
                        k + 1
                    )
                })
                .collect();
            format!("species=[{}]", tables.join(","))
        };
        for (name, list) in [
            ("species3", THREE_SPECIES.to_vec()),
            ("continuum", continuum()),
        ] {
            v.push((
                name,
                spec(
                    [common(false), vec![species(&list)]].concat(),
                    vec![vary("fluid.viscosity", &FIG5_ETAS)],
                    s.seeds,
                ),
            ));
        }
        // The solved fluid in the paper's simple shear (Lees-Edwards), the constant-gdot
        // series' viscosities and starts (the same seeds: paired with its prescribed runs), at
        // three mass loadings and at one Reynolds number.
        let solved = |key: String| {
            spec(
                [
                    common(false),
                    vec!["fluid.flow=ns_lees_edwards".into(), key],
                ]
                .concat(),
                vec![vary("fluid.viscosity", &ETAS)],
                s.seeds,
            )
        };
        for (name, rho) in SOLVED_SWEEPS.iter().zip(SOLVED_DENSITIES) {
            v.push((name, solved(format!("fluid.density={rho:?}"))));
        }
        v.push((
            SOLVED_SWEEPS[3],
            solved(format!("fluid.reynolds={SOLVED_RE:?}")),
        ));
        v.push((
            "area",
            spec(
                common(false),
                vec![
                    vary("system.area_fraction", &AREA_C),
                    vary("fluid.viscosity", &ETAS),
                ],
                s.seeds,
            ),
        ));
    }
    v
}

/// The folder, locked: new, a reproduction of the same scale (continued), or another's
/// (refused unless `replace`, which removes exactly what that reproduction wrote).
fn claim(o: &ReproduceOptions, scale: &Scale) -> Result<Folder> {
    let locked = Folder::lock(&o.out_dir, &KIND)?;
    let path = o.out_dir.join(KIND.manifest);
    match locked.existing() {
        Existing::Current(record, _) => {
            let m: Manifest = from_record(record)
                .map_err(|e| Error::io(&path, format!("not a lanes reproduce manifest: {e}")))?;
            if m.scale == *scale {
                return locked.resume();
            }
            if !o.replace {
                return Err(Error::io(
                    &o.out_dir,
                    format!(
                        "holds the outputs of an earlier lanes reproduce of other options ({}, {} seeds{}); give the same options to continue it, another output folder or --force to remove exactly what it wrote ({})",
                        if m.scale.box_size < 100.0 {
                            "--quick"
                        } else {
                            "full"
                        },
                        m.scale.seeds,
                        if m.scale.extended { ", --extended" } else { "" },
                        locked.removal()?
                    ),
                ));
            }
        }
        Existing::None => {}
        Existing::Unusable(why) => {
            return Err(Error::io(
                &path,
                format!(
                    "{why}; lanes cannot tell which files of {} are its own, so it removes none; remove them by hand or give another output folder",
                    o.out_dir.display()
                ),
            ));
        }
    }
    locked.fresh(o.replace, record_of(&Manifest { scale: *scale })?)
}

/// Run (or continue) everything into `o.out_dir`, then draw the figures and write the report.
pub fn reproduce(o: &ReproduceOptions) -> Result<Reproduction> {
    let scale = Scale::of(o);
    let folder = claim(o, &scale)?;
    let result = reproduce_in(o, scale, &folder);
    folder.finish(result)
}

/// [`reproduce`] in its claimed folder.
fn reproduce_in(o: &ReproduceOptions, scale: Scale, folder: &Folder) -> Result<Reproduction> {
    let specs = specs(&scale);
    let source = "default config";
    let jobs: Vec<Job> = (specs.iter())
        .map(|(name, spec)| {
            Ok(Job {
                spec,
                source,
                dir: folder.child(name, sweep::KIND.manifest)?,
            })
        })
        .collect::<Result<_>>()?;
    let sweep_options = sweep::Options {
        jobs: o.jobs,
        progress: o.progress,
        replace: true,
        mode: Mode::Run,
    };
    let outcomes = sweep::sweep_all(&jobs, &sweep_options)?;
    let done = Done {
        names: specs.iter().map(|s| s.0).collect(),
        outcomes,
        root: o.out_dir.clone(),
    };
    Figures { folder, scale }.draw(&done)
}

/// The finished sweeps of a reproduction, by folder name.
struct Done {
    names: Vec<&'static str>,
    outcomes: Vec<Outcome>,
    root: PathBuf,
}

impl Done {
    /// The sweep in folder `name`: its outcome and folder.
    fn get(&self, name: &str) -> (&Outcome, PathBuf) {
        let k = (self.names.iter())
            .position(|n| *n == name)
            .expect("a sweep of the reproduction");
        (&self.outcomes[k], self.root.join(name))
    }
}

/// The figures and the report from the finished sweeps.
struct Figures<'a> {
    folder: &'a Folder,
    scale: Scale,
}

/// The number of disks the default config places in a square box of side `b`.
fn disks_in(b: f64) -> Result<usize> {
    let c = crate::config::Config::load(None, &[format!("system.box=[{b:?},{b:?}]")])?;
    Ok(c.species_counts().iter().sum())
}

/// The value of a sweep point's first varied key as a number.
fn value(p: &sweep::Point, k: usize) -> f64 {
    p.values[k].parse().unwrap_or(f64::NAN)
}

/// The rows of the run folders of a point (the runs of `point` in `outcome`).
fn folders(outcome: &Outcome, dir: &Path, point: usize) -> Vec<PathBuf> {
    (outcome.rows.iter())
        .filter(|r| r.point == point)
        .map(|r| sweep::run_folder(dir, &r.name))
        .collect()
}

/// Mean and standard deviation over runs of a column of their CSV tables, row by row (the
/// runs' tables have the same rows; the shortest decides): (x, mean, std) per row.
fn mean_rows(files: &[PathBuf], x: &str, y: &str) -> Result<Vec<(f64, f64, f64)>> {
    let tables: Vec<Vec<Vec<f64>>> = (files.iter())
        .map(|f| crate::io::read_columns(f, &[x, y]))
        .collect::<Result<_>>()?;
    let rows = tables.iter().map(Vec::len).min().unwrap_or(0);
    Ok((0..rows)
        .map(|i| {
            let s = Stats::of(&tables.iter().map(|t| t[i][1]).collect::<Vec<_>>());
            (tables[0][i][0], s.mean, s.std)
        })
        .collect())
}

/// The height of a panel of [`panels`], in pixels (a snapshot is drawn 800 pixels high).
const PANEL_HEIGHT: u32 = 400;

/// Panels side by side in one picture (the PNGs at `paths`, in grey when `grey`: the
/// snapshots of disks alone are, and compress three times better so), each scaled to
/// [`PANEL_HEIGHT`] or the first's height if lower.
fn panels(paths: &[PathBuf], out: &Path, grey: bool) -> Result<()> {
    let images: Vec<image::RgbImage> = (paths.iter())
        .map(|p| {
            image::open(p)
                .map(|i| i.to_rgb8())
                .map_err(|e| Error::io(p, format!("cannot read picture: {e}")))
        })
        .collect::<Result<_>>()?;
    let height = images.first().map_or(1, |i| i.height()).min(PANEL_HEIGHT);
    let images: Vec<image::RgbImage> = (images.into_iter())
        .map(|i| {
            let w = (i.width() as f64 * height as f64 / i.height() as f64).round() as u32;
            image::imageops::resize(&i, w.max(1), height, image::imageops::FilterType::Triangle)
        })
        .collect();
    let width: u32 = images.iter().map(|i| i.width()).sum();
    let mut canvas = image::RgbImage::from_pixel(width.max(1), height, image::Rgb([255, 255, 255]));
    let mut x = 0;
    for i in &images {
        image::imageops::replace(&mut canvas, i, x as i64, 0);
        x += i.width();
    }
    let (w, h) = (canvas.width(), canvas.height());
    match grey {
        true => {
            let luma = image::DynamicImage::ImageRgb8(canvas).to_luma8();
            plot::write_png(out, luma.as_raw(), w, h, image::ColorType::L8)
        }
        false => plot::write_png(out, canvas.as_raw(), w, h, image::ColorType::Rgb8),
    }
}

/// mean ± standard error, to three decimals or to the error's first two digits when it is
/// smaller.
fn pm(s: &Stats) -> String {
    let digits = match s.se {
        e if e.is_finite() && e > 0.0 => ((-e.log10()).ceil() as usize + 1).clamp(3, 6),
        _ => 3,
    };
    format!("{:.*} ± {:.*}", digits, s.mean, digits, s.se)
}

/// The fixed parameter of each of Fig. 6's series: gdot of the constant-gdot series, eta of
/// the constant-eta series (the default config's).
const FIG6_FIXED: f64 = 0.01;
/// The margin within which the two series' delta_inf count as equal (the collapse's
/// equivalence test).
pub const COLLAPSE_MARGIN: f64 = 0.03;

/// The two series at a zeta they share: Welch's comparison of their delta_inf, and whether
/// the two points are the same parameters (eta = gdot = [`FIG6_FIXED`]), which tests nothing.
#[derive(Debug, Clone, Copy)]
struct Shared {
    zeta: f64,
    identity: bool,
    w: stats::Welch,
}

/// Fig. 6's table of the two series side by side (the report's rows), and the Welch test at
/// each zeta both series share.
fn fig6_table(
    by_eta: &[(f64, f64, Stats)],
    by_gdot: &[(f64, f64, Stats)],
    r: &mut String,
) -> Vec<Shared> {
    r.push_str("\n## Fig. 6: delta_inf against zeta\n\n| zeta | gdot = 0.01, eta varied | eta = 0.01, gdot varied | difference / its standard error (Welch t) | p |\n| --- | --- | --- | --- | --- |\n");
    let mut rows: Vec<(f64, Option<Valued>, Option<Valued>)> = vec![];
    for &(eta, z, d) in by_eta {
        rows.push((z, Some((eta, d)), None));
    }
    for &(gdot, z, d) in by_gdot {
        match rows.iter_mut().find(|r| (r.0 / z - 1.0).abs() < 1e-6) {
            Some(row) => row.2 = Some((gdot, d)),
            None => rows.push((z, None, Some((gdot, d)))),
        }
    }
    rows.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut pairs = vec![];
    for (z, a, b) in &rows {
        let cell = |x: &Option<(f64, Stats)>, what: &str| match x {
            Some((v, d)) => format!("{} ({what} = {v})", pm(d)),
            None => String::new(),
        };
        let (t, p) = match (a, b) {
            (Some(a), Some(b)) => {
                let w = stats::welch(&a.1, &b.1);
                pairs.push(Shared {
                    zeta: *z,
                    identity: a.0 == FIG6_FIXED && b.0 == FIG6_FIXED,
                    w,
                });
                (format!("{:.2}", w.t), format!("{:.2}", w.p))
            }
            _ => (String::new(), String::new()),
        };
        let _ = writeln!(
            r,
            "| {z:.3} | {} | {} | {t} | {p} |",
            cell(a, "eta"),
            cell(b, "gdot")
        );
    }
    pairs
}

/// Fig. 6's collapse: at each zeta both series share, the difference of their delta_inf with
/// its 95% interval, the two one-sided tests of equivalence within [`COLLAPSE_MARGIN`] and the
/// smallest offset the comparison detects (80% power); the series start from independent
/// states (seeds 1-10 and 1001-1010), so Welch's comparison of independent samples holds.
/// "Collapses" means equivalence shown at every shared zeta but the identity point. The
/// F-test of one common curve over the shared zeta range is reported beside it.
fn fig6_collapse(
    eta_sweep: &Outcome,
    gdot_sweep: &Outcome,
    by_eta: &[(f64, f64, Stats)],
    by_gdot: &[(f64, f64, Stats)],
    pairs: &[Shared],
    r: &mut String,
    claims: &mut Vec<Claim>,
) -> Option<stats::NestedF> {
    let _ = writeln!(
        r,
        "\nThe two series at the zetas they share: difference (constant gdot minus constant eta) with its 95% interval; \
         equivalence within ±{COLLAPSE_MARGIN} by the two one-sided tests (the 90% interval inside the margin); \
         the smallest true offset the comparison detects with 80% power at 5%.\n\n\
         | zeta | difference | 95% interval | 90% interval | equal within ±{COLLAPSE_MARGIN} | detectable offset |\n| --- | --- | --- | --- | --- | --- |"
    );
    let mut tested = vec![];
    for p in pairs {
        let (lo95, hi95) = p.w.interval(0.95);
        let (lo90, hi90) = p.w.interval(0.90);
        let verdict = match (p.identity, p.w.equivalent_within(COLLAPSE_MARGIN)) {
            (true, _) => "identity check (the same parameters, eta = gdot = 0.01)".to_string(),
            (false, true) => "shown".into(),
            (false, false) => "not shown".into(),
        };
        let _ = writeln!(
            r,
            "| {:.3} | {:+.4} | ({:+.4}, {:+.4}) | ({:+.4}, {:+.4}) | {verdict} | {:.3} |",
            p.zeta,
            p.w.difference,
            lo95,
            hi95,
            lo90,
            hi90,
            p.w.detectable(0.8)
        );
        if !p.identity {
            tested.push(p);
        }
    }
    // The common-curve test over the zeta range both series cover.
    let (lo, hi) = by_gdot.iter().fold((f64::MAX, f64::MIN), |(lo, hi), p| {
        (lo.min(p.1), hi.max(p.1))
    });
    let lo = lo.max(by_eta.iter().map(|p| p.1).fold(f64::MAX, f64::min));
    let hi = hi.min(by_eta.iter().map(|p| p.1).fold(f64::MIN, f64::max));
    let mut samples = vec![];
    for (g, sw) in [eta_sweep, gdot_sweep].iter().enumerate() {
        for row in &sw.rows {
            if row.zeta_paper >= lo * (1.0 - 1e-9) && row.zeta_paper <= hi * (1.0 + 1e-9) {
                samples.push((row.zeta_paper.ln(), row.delta_inf, g));
            }
        }
    }
    let collapse = stats::common_curve_test(&samples, 2);
    let f_text = match &collapse {
        Some(f) => {
            let _ = writeln!(
                r,
                "\nOne quadratic in ln zeta through both series against one per series over zeta in [{lo:.3}, {hi:.3}] ({} runs): \
                 F = {:.2} with ({}, {}) degrees of freedom, p = {:.3} (residual sums of squares {:.4} and {:.4}). \
                 Within a series every zeta starts from the same states, so the residuals are correlated and these degrees of freedom overstate the evidence; \
                 failing to reject one curve is not a collapse.\n",
                samples.len(),
                f.f,
                f.dof_numerator,
                f.dof_denominator,
                f.p,
                f.rss_common,
                f.rss_separate,
            );
            format!(
                "; the F-test of one curve against two (zeta {lo:.3}-{hi:.3}, residuals correlated within a series) p = {:.3}",
                f.p
            )
        }
        None => {
            r.push_str("\nToo few runs for the common-curve test.\n");
            String::new()
        }
    };
    let shown = tested
        .iter()
        .filter(|p| p.w.equivalent_within(COLLAPSE_MARGIN))
        .count();
    let detectable = tested.iter().map(|p| p.w.detectable(0.8));
    let (dmin, dmax) = detectable.fold((f64::MAX, f64::MIN), |(a, b), d| (a.min(d), b.max(d)));
    claims.push(Claim {
        claim: "the two series collapse onto one curve of zeta".into(),
        paper: "Final values of delta plotted vs. viscous length zeta ... for several values of viscosity and shear rate (Fig. 6; the scatter is rather large)".into(),
        measured: format!(
            "equal within ±{COLLAPSE_MARGIN} (two one-sided tests) at {shown} of the {} shared zetas that test anything ({}); offsets below {dmin:.3}-{dmax:.3} are not detectable (80% power){f_text}",
            tested.len(),
            (tested.iter())
                .map(|p| {
                    let (lo, hi) = p.w.interval(0.95);
                    format!("zeta {:.3}: {:+.3}, 95% interval ({lo:+.3}, {hi:+.3})", p.zeta, p.w.difference)
                })
                .collect::<Vec<_>>()
                .join("; ")
        ),
        agrees: !tested.is_empty() && shown == tested.len(),
    });
    collapse
}

/// Fig. 6's series (constant gdot, constant eta: parameter, zeta_paper, delta_inf) and the
/// common-curve test.
type Fig6 = (
    Vec<(f64, f64, Stats)>,
    Vec<(f64, f64, Stats)>,
    Option<stats::NestedF>,
);

/// The labelled curves of a plot with their spreads, all drawn alike (crosses or lines).
fn spreads<L: std::fmt::Display>(curves: &[(L, Vec<Bar>)], markers: bool) -> Vec<Spread<'_>> {
    (curves.iter())
        .map(|(label, points)| Spread {
            label: label.to_string(),
            points,
            markers,
        })
        .collect()
}

impl Figures<'_> {
    /// The path of the output file `name`, listed in the manifest.
    fn out(&self, name: &str) -> Result<PathBuf> {
        self.folder.file(name)
    }

    fn draw(&self, by: &Done) -> Result<Reproduction> {
        let s = &self.scale;
        let mut r = String::from("# lanes reproduce: Santra, Schwarzer, Herrmann\n\n");
        let n = disks_in(s.box_size)?;
        let _ = writeln!(
            r,
            "Shear runs of {n} disks (box {0} x {0}, c = 0.6) to gdot t = {1}, the channel to gdot t = {2}; {3} seeds per point. \
             delta_inf is the mean delta over the last fifth of a run; ± is the standard error of the mean over the seeds; \
             zeta is the paper's convention (Eq. zeta-final, mu in units of the small disk's mass).\n",
            s.box_size, s.strain, s.channel_strain, s.seeds
        );
        let mut claims = vec![];

        self.snapshots(by, &mut r)?;
        self.fig5(by, &mut r, &mut claims)?;
        let (by_eta, by_gdot, collapse) = self.fig6(by, &mut r, &mut claims)?;
        self.scatter(by, &mut r, &mut claims)?;
        self.large_zeta(by, &mut r, &mut claims)?;
        self.fig7(by, &mut r, &mut claims)?;
        self.navier_stokes(by, &mut r, &mut claims)?;

        if s.extended {
            self.appendix_b(by, &mut r, &mut claims)?;
            self.species(by, &mut r)?;
            self.solved_shear(by, &mut r)?;
        }

        r.push_str("\n## The paper's claims\n\n| claim | the paper | lanes measured | agrees |\n| --- | --- | --- | --- |\n");
        for c in &claims {
            let _ = writeln!(
                r,
                "| {} | {} | {} | {} |",
                c.claim,
                c.paper,
                c.measured,
                if c.agrees { "yes" } else { "no" }
            );
        }
        r.push_str("\nEach point's runs are in the sweep folders (`shear_eta/`, `shear_gdot/`, `shear_large_zeta/`, `scatter_box/`, `channel/`, `fig3/`, `fig4/`, `fig8_ns/`, `fig8_fixed/`), with `sweep.csv` and `summary.csv`.\n");
        write_atomic(&self.out("report.md")?, r.as_bytes())?;
        Ok(Reproduction {
            report: r,
            claims,
            by_eta,
            by_gdot,
            collapse,
        })
    }

    /// Figs. 3 and 4: the snapshot sequences as panels.
    fn snapshots(&self, by: &Done, r: &mut String) -> Result<()> {
        for (fig, strains) in [("fig3", vec![0, 195]), ("fig4", vec![0, 20, 70, 110, 220])] {
            let run = sweep::run_folder(&by.get(fig).1, "seed=1");
            let paths: Vec<PathBuf> = (strains.iter())
                .map(|&k| match k {
                    0 => run.join("snapshot_initial.png"),
                    k => run.join(format!("snapshot_strain_{k:03}.png")),
                })
                .collect();
            panels(&paths, &self.out(&format!("{fig}_snapshots.png"))?, true)?;
        }
        r.push_str("## Figs. 3 and 4: snapshots\n\n`fig3_snapshots.png` (eta = 0.001, gdot t = 0 and 195) and `fig4_snapshots.png` (eta = 0.01, gdot t = 0, 20, 70, 110, 220), seed 1.\n\n");
        Ok(())
    }

    /// Fig. 5: delta(t), mean over seeds with a band of one standard deviation, and the claims
    /// on its zeta values, saturation, bands and segregation at large zeta.
    fn fig5(&self, by: &Done, r: &mut String, claims: &mut Vec<Claim>) -> Result<()> {
        let s = &self.scale;
        let (eta_sweep, eta_dir) = by.get("shear_eta");
        let mut bands = vec![];
        let mut csv = String::from("eta,zeta_paper,strain,delta_mean,delta_std\n");
        r.push_str("## Fig. 5: delta(t), gdot = 0.01\n\n| eta | zeta | delta at start | delta_inf | std over seeds | std / delta_inf |\n| --- | --- | --- | --- | --- | --- |\n");
        for (k, p) in eta_sweep.points.iter().enumerate() {
            let eta = value(p, 0);
            if !FIG5_ETAS.contains(&eta) {
                continue;
            }
            let files: Vec<PathBuf> = (folders(eta_sweep, &eta_dir, k).iter())
                .map(|f| f.join("timeseries.csv"))
                .collect();
            let rows = mean_rows(&files, "strain", "delta")?;
            for (x, m, sd) in &rows {
                let _ = writeln!(csv, "{eta},{},{x},{m},{sd}", p.zeta_paper);
            }
            bands.push((format!("eta = {eta}, zeta = {:.2}", p.zeta_paper), rows));
            let _ = writeln!(
                r,
                "| {eta} | {:.3} | {:.3} | {} | {:.3} | {:.2} |",
                p.zeta_paper,
                p.delta_initial.mean,
                pm(&p.delta_inf),
                p.delta_inf.std,
                p.delta_inf.std / p.delta_inf.mean
            );
        }
        write_atomic(&self.out("fig5_delta_t.csv")?, csv.as_bytes())?;
        let spreads = spreads(&bands, false);
        plot::with_spread(
            &self.out("fig5_delta_t.png")?,
            &format!(
                "Fig. 5: delta(t), mean and one standard deviation over {} seeds",
                s.seeds
            ),
            "gdot t",
            "delta",
            &spreads,
        )?;
        let fig5: Vec<&sweep::Point> = (eta_sweep.points.iter())
            .filter(|p| FIG5_ETAS.contains(&value(p, 0)))
            .collect();
        let zetas: Vec<String> = fig5
            .iter()
            .map(|p| format!("{:.3}", p.zeta_paper))
            .collect();
        let expected = [2.5, 0.63, 0.25, 0.08];
        claims.push(Claim {
            claim: "Fig. 5's zeta values".into(),
            paper: "eta = 0.001, 0.004, 0.01, 0.03 correspond to zeta ≈ 2.5, 0.63, 0.25, 0.08"
                .into(),
            measured: format!("zeta = {}", zetas.join(", ")),
            agrees: (fig5.iter().zip(expected)).all(|(p, z)| (p.zeta_paper / z - 1.0).abs() < 0.05),
        });
        // Saturation: the last fifth against the fifth before, in units of the total rise.
        let mut sat = vec![];
        for (eta, rows) in FIG5_ETAS.iter().zip(&bands) {
            let rows = &rows.1;
            let m = rows.len();
            let mean = |a: usize, b: usize| {
                rows[a..b].iter().map(|p| p.1).sum::<f64>() / (b - a).max(1) as f64
            };
            let (d3, d4) = (mean(3 * m / 5, 4 * m / 5), mean(4 * m / 5, m));
            let rise = d4 - rows.first().map_or(0.0, |p| p.1);
            sat.push((eta, d4 - d3, rise));
        }
        claims.push(Claim {
            claim: "delta(t) saturates".into(),
            paper: "an initially fast size segregation process which becomes slower and slower and finally saturates to a value delta_inf that depends on zeta".into(),
            measured: format!(
                "change of the seed-mean delta from the fourth fifth of the run to the last: {}",
                (sat.iter())
                    .map(|(eta, d, rise)| format!("eta {eta}: {d:+.3} ({:.0}% of the rise {rise:.3})", 100.0 * d / rise))
                    .collect::<Vec<_>>()
                    .join("; ")
            ),
            agrees: sat.iter().all(|(_, d, rise)| d.abs() <= 0.25 * rise.abs().max(0.02)),
        });
        let small = fig5.last().copied();
        let large = fig5.first().copied();
        if let (Some(small), Some(large)) = (small, large) {
            let w = stats::welch(&small.delta_inf, &large.delta_inf);
            claims.push(Claim {
                claim: "bands at small zeta, none at zeta = 2.5".into(),
                paper: "at small zeta the friction with the liquid is very large and causes ordering in bands ... parallel to the flow".into(),
                measured: format!(
                    "delta_inf {} at zeta {:.2} against {} at zeta {:.2} (start {:.3}): difference {:.3} ± {:.3}, t = {:.1}",
                    pm(&small.delta_inf), small.zeta_paper, pm(&large.delta_inf), large.zeta_paper,
                    small.delta_initial.mean, w.difference, w.se, w.t
                ),
                agrees: w.difference > 2.0 * w.se,
            });
        }
        Ok(())
    }

    /// Fig. 6: delta_inf against zeta, both series, and the collapse test; gives the two
    /// series and the test.
    fn fig6(&self, by: &Done, r: &mut String, claims: &mut Vec<Claim>) -> Result<Fig6> {
        let (eta_sweep, _) = by.get("shear_eta");
        let (gdot_sweep, _) = by.get("shear_gdot");
        let series = |o: &Outcome| -> Vec<(f64, f64, Stats)> {
            (o.points.iter())
                .map(|p| (value(p, 0), p.zeta_paper, p.delta_inf))
                .collect()
        };
        let (by_eta, by_gdot) = (series(eta_sweep), series(gdot_sweep));
        self.fig6_files(eta_sweep, gdot_sweep, &by_eta, &by_gdot)?;
        let pairs = fig6_table(&by_eta, &by_gdot, r);
        let collapse = fig6_collapse(eta_sweep, gdot_sweep, &by_eta, &by_gdot, &pairs, r, claims);
        self.fig6_claims(&by_eta, claims);
        Ok((by_eta, by_gdot, collapse))
    }

    /// Fig. 6's table `fig6_collapse.csv` and picture `fig6_collapse.png`.
    fn fig6_files(
        &self,
        eta_sweep: &Outcome,
        gdot_sweep: &Outcome,
        by_eta: &[(f64, f64, Stats)],
        by_gdot: &[(f64, f64, Stats)],
    ) -> Result<()> {
        let s = &self.scale;
        let mut csv = String::from(
            "series,eta,gdot,zeta,zeta_paper,seeds,delta_inf_mean,delta_inf_std,delta_inf_se\n",
        );
        for (series, sw) in [("gdot=0.01", eta_sweep), ("eta=0.01", gdot_sweep)] {
            for p in &sw.points {
                let (eta, gdot) = match series {
                    "gdot=0.01" => (value(p, 0), 0.01),
                    _ => (0.01, value(p, 0)),
                };
                let d = &p.delta_inf;
                let _ = writeln!(
                    csv,
                    "{series},{eta},{gdot},{},{},{},{},{},{}",
                    p.zeta, p.zeta_paper, d.n, d.mean, d.std, d.se
                );
            }
        }
        write_atomic(&self.out("fig6_collapse.csv")?, csv.as_bytes())?;
        let pts = |v: &[(f64, f64, Stats)]| -> Vec<(f64, f64, f64)> {
            v.iter()
                .map(|(_, z, d)| (z.log10(), d.mean, d.se))
                .collect()
        };
        let (pe, pg) = (pts(by_eta), pts(by_gdot));
        plot::with_spread(
            &self.out("fig6_collapse.png")?,
            &format!(
                "Fig. 6: delta_inf against zeta, mean and standard error over {} seeds",
                s.seeds
            ),
            "log10 zeta (paper's convention)",
            "delta_inf",
            &[
                Spread {
                    label: "gdot = 0.01, eta varied".into(),
                    points: &pe,
                    markers: true,
                },
                Spread {
                    label: "eta = 0.01, gdot varied".into(),
                    points: &pg,
                    markers: true,
                },
            ],
        )?;
        Ok(())
    }

    /// Fig. 6's claim on the trend of delta_inf with zeta.
    fn fig6_claims(&self, by_eta: &[(f64, f64, Stats)], claims: &mut Vec<Claim>) {
        let trend = {
            let first = by_eta.last().map(|p| p.2);
            let last = by_eta.first().map(|p| p.2);
            (first, last)
        };
        if let (Some(a), Some(b)) = trend {
            let w = stats::welch(&a, &b);
            let rho = spearman(&by_eta.iter().map(|p| (p.1, p.2.mean)).collect::<Vec<_>>());
            claims.push(Claim {
                claim: "delta_inf falls as zeta grows".into(),
                paper: "The decreasing dependence of delta_inf on zeta, which demonstrates the mixing or destabilizing effects of large zeta (Fig. 6)".into(),
                measured: format!(
                    "constant-gdot series: Spearman's rank correlation of delta_inf with zeta {rho:.2}; smallest against largest zeta: {:.3} ± {:.3}",
                    w.difference, w.se
                ),
                agrees: rho < 0.0 && w.difference > 2.0 * w.se,
            });
        }
    }

    /// The scatter between seeds against the box size at eta = [`SCATTER_ETA`]: std / mean of
    /// delta_inf (the mean over the last fifth) and of the final instantaneous delta, each with
    /// its 95% interval (chi-squared at n - 1 degrees of freedom on the standard deviation; the
    /// mean's own relative error, about the ratio over sqrt(n), is left out), in
    /// `scatter_box.csv`; and the claim on the paper's 0.2 from every shear point of the
    /// scale's box, pooled: sqrt(sum (n_i - 1)(s_i / m_i)^2 / sum (n_i - 1)) at sum (n_i - 1)
    /// degrees of freedom.
    fn scatter(&self, by: &Done, r: &mut String, claims: &mut Vec<Claim>) -> Result<()> {
        let s = &self.scale;
        let (eta_sweep, _) = by.get("shear_eta");
        let (gdot_sweep, _) = by.get("shear_gdot");
        let (box_sweep, _) = by.get("scatter_box");
        // The sweep's points are its boxes in order (its one varied key).
        let mut rows: Vec<(f64, &sweep::Point)> = (scatter_boxes(s).into_iter())
            .zip(&box_sweep.points)
            .chain(
                (eta_sweep.points.iter())
                    .filter(|p| value(p, 0) == SCATTER_ETA)
                    .map(|p| (s.box_size, p)),
            )
            .collect();
        rows.sort_by(|a, b| a.0.total_cmp(&b.0));
        let relative = |d: &Stats| {
            let (lo, hi) = stats::std_interval(d.std, d.n as f64 - 1.0, 0.95);
            (d.std / d.mean, lo / d.mean, hi / d.mean)
        };
        let mut csv = String::from(
            "box,disks,seeds,delta_inf_mean,delta_inf_std,delta_inf_rel,delta_inf_rel_lo,delta_inf_rel_hi,delta_final_mean,delta_final_std,delta_final_rel,delta_final_rel_lo,delta_final_rel_hi\n",
        );
        let _ = writeln!(
            r,
            "\n## The scatter between seeds against the box size (eta = {SCATTER_ETA}, gdot = 0.01, c = 0.6, gdot t = {})\n\n\
             std / mean over the seeds with its 95% interval (chi-squared on the standard deviation).\n\n\
             | box | disks | seeds | delta_inf | its std / mean | final delta | its std / mean |\n| --- | --- | --- | --- | --- | --- | --- |",
            s.strain
        );
        let mut by_box = vec![];
        for (b, p) in &rows {
            let disks = disks_in(*b)?;
            let (ri, li, hi) = relative(&p.delta_inf);
            let (rf, lf, hf) = relative(&p.delta_final);
            let _ = writeln!(
                csv,
                "{b},{disks},{},{},{},{ri},{li},{hi},{},{},{rf},{lf},{hf}",
                p.delta_inf.n,
                p.delta_inf.mean,
                p.delta_inf.std,
                p.delta_final.mean,
                p.delta_final.std
            );
            let _ = writeln!(
                r,
                "| {b} | {disks} | {} | {} | {ri:.3} ({li:.3}, {hi:.3}) | {} | {rf:.3} ({lf:.3}, {hf:.3}) |",
                p.delta_inf.n,
                pm(&p.delta_inf),
                pm(&p.delta_final)
            );
            by_box.push((*b, ri, li, hi, rf));
        }
        write_atomic(&self.out("scatter_box.csv")?, csv.as_bytes())?;
        // Every shear point of the scale's box, pooled.
        let (mut sum, mut dof, mut count) = (0.0, 0.0, 0);
        for p in eta_sweep.points.iter().chain(&gdot_sweep.points) {
            let d = &p.delta_inf;
            let x = d.std / d.mean;
            if x.is_finite() && d.n >= 2 {
                sum += (d.n as f64 - 1.0) * x * x;
                dof += d.n as f64 - 1.0;
                count += 1;
            }
        }
        let pooled = (sum / dof).sqrt();
        let (plo, phi) = stats::std_interval(pooled, dof, 0.95);
        let _ = writeln!(
            r,
            "\nPooled over the {count} shear points of the {0} x {0} box (both series): std / mean of delta_inf {pooled:.3}, 95% interval ({plo:.3}, {phi:.3}) at {dof} degrees of freedom.",
            s.box_size
        );
        let slope = match (by_box.first(), by_box.last()) {
            (Some(a), Some(b)) if b.0 > a.0 => {
                let slope = (b.1 / a.1).ln() / (b.0 / a.0).ln();
                let _ = writeln!(
                    r,
                    "From box {} to {} the relative scatter of delta_inf scales as box^{slope:.2} (independent regions: box^-1).",
                    a.0, b.0
                );
                format!("; against the box from {} to {}: box^{slope:.2}", a.0, b.0)
            }
            _ => String::new(),
        };
        claims.push(Claim {
            claim: "sample-to-sample scatter of about 0.2 delta_inf".into(),
            paper: "the sample-to-sample fluctuations are large and values of 0.2 delta_inf are typical in samples of size 100 x 100".into(),
            measured: format!(
                "std / mean of delta_inf pooled over the {count} shear points of box {}: {pooled:.3}, 95% interval ({plo:.3}, {phi:.3}); at eta = {SCATTER_ETA}: {}{slope}",
                s.box_size,
                (by_box.iter())
                    .map(|(b, ri, li, hi, rf)| format!("box {b}: {ri:.3} ({li:.3}, {hi:.3}), final delta {rf:.3}"))
                    .collect::<Vec<_>>()
                    .join("; ")
            ),
            // "About 0.2": the interval meets 0.2 within 30%.
            agrees: plo <= 0.26 && phi >= 0.14,
        });
        Ok(())
    }

    /// Large zeta: the rise of delta over its start, delta_inf - delta_initial seed by seed
    /// (the same runs), at every viscosity of the constant-gdot series, its continuation to
    /// [`LARGE_ZETA_ETAS`] and without fluid, in `large_zeta.csv`; the zeta from which on the
    /// rise is within 2 standard errors of 0.
    fn large_zeta(&self, by: &Done, r: &mut String, claims: &mut Vec<Claim>) -> Result<()> {
        let mut points: Vec<(f64, f64, f64, Stats)> = vec![];
        for name in ["shear_eta", "shear_large_zeta"] {
            let (sw, _) = by.get(name);
            for (k, p) in sw.points.iter().enumerate() {
                let rise: Vec<f64> = (sw.rows.iter())
                    .filter(|row| row.point == k)
                    .map(|row| row.delta_inf - row.delta_initial)
                    .collect();
                let eta = value(p, 0);
                let zeta = if eta > 0.0 {
                    p.zeta_paper
                } else {
                    f64::INFINITY
                };
                points.push((eta, zeta, p.delta_initial.mean, Stats::of(&rise)));
            }
        }
        points.sort_by(|a, b| a.1.total_cmp(&b.1));
        let zeta_text = |z: f64| match z.is_finite() {
            true => format!("{z:.3}"),
            false => "no fluid".to_string(),
        };
        let mut csv =
            String::from("eta,zeta_paper,seeds,delta_initial_mean,rise_mean,rise_std,rise_se\n");
        r.push_str("\n## Large zeta: the rise of delta over its start (gdot = 0.01)\n\ndelta_inf - delta_initial of each run (the same runs' start), mean ± standard error over the seeds.\n\n| eta | zeta | delta at start | rise | rise / its standard error |\n| --- | --- | --- | --- | --- |\n");
        for (eta, z, d0, rise) in &points {
            let _ = writeln!(
                csv,
                "{eta},{z},{},{d0},{},{},{}",
                rise.n, rise.mean, rise.std, rise.se
            );
            let _ = writeln!(
                r,
                "| {eta} | {} | {d0:.3} | {} | {:.1} |",
                zeta_text(*z),
                pm(rise),
                rise.mean / rise.se
            );
        }
        write_atomic(&self.out("large_zeta.csv")?, csv.as_bytes())?;
        // The smallest zeta from which on every rise is within 2 standard errors of 0.
        let vanished = |p: &(f64, f64, f64, Stats)| p.3.mean.abs() < 2.0 * p.3.se;
        let from = (0..points.len()).find(|&k| points[k..].iter().all(vanished));
        let crossover = match from {
            Some(0) => "the rise is within 2 standard errors of 0 at every zeta".to_string(),
            Some(k) => format!(
                "the rise is within 2 standard errors of 0 from zeta {} (eta = {}) on, and beyond 2 below",
                zeta_text(points[k].1),
                points[k].0
            ),
            None => format!(
                "the rise is beyond 2 standard errors at the largest zeta ({})",
                points.last().map_or(String::new(), |p| zeta_text(p.1))
            ),
        };
        let _ = writeln!(r, "\n{}.", crossover[..1].to_uppercase() + &crossover[1..]);
        let fig5_large = (points.iter()).find(|p| p.0 == FIG5_ETAS[0]);
        claims.push(Claim {
            claim: "no significant segregation at large zeta".into(),
            paper: "At large zeta, the segregation does not increase significantly over the initial value".into(),
            measured: format!(
                "delta_inf - delta_initial seed by seed: {}; {crossover}",
                (points.iter())
                    .filter(|p| !p.1.is_finite() || p.1 > 1.0)
                    .map(|p| format!("zeta {}: {:.3} ± {:.3}", zeta_text(p.1), p.3.mean, p.3.se))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            // The paper's large zeta is Fig. 5's largest (eta = 0.001, zeta 2.5).
            agrees: fig5_large.is_some_and(vanished),
        });
        Ok(())
    }

    /// Fig. 7: the channel's profiles, snapshots and claims.
    fn fig7(&self, by: &Done, r: &mut String, claims: &mut Vec<Claim>) -> Result<()> {
        let s = &self.scale;
        let (ch, ch_dir) = by.get("channel");
        r.push_str("\n## Fig. 7: Poiseuille channel, eta = 0.01, gdot(L/4) = 0.01\n\n| c | area fraction, middle fifth | within L/10 of the walls | small-disk share of the area in the 3 strips at each wall | overall |\n| --- | --- | --- | --- | --- |\n");
        let mut snaps = vec![];
        let mut gathering = vec![];
        for (k, p) in ch.points.iter().enumerate() {
            let c = value(p, 0);
            let runs = folders(ch, &ch_dir, k);
            let files: Vec<PathBuf> = runs.iter().map(|f| f.join("profiles.csv")).collect();
            let cols = ["a_small", "a_big", "c"].map(|col| mean_rows(&files, "y", col));
            let [a_s, a_b, total] = cols;
            let (a_s, a_b, total) = (a_s?, a_b?, total?);
            let m = total.len();
            let mean = |v: &[(f64, f64, f64)], idx: &[usize]| {
                idx.iter().map(|&i| v[i].1).sum::<f64>() / idx.len() as f64
            };
            let middle: Vec<usize> = (2 * m / 5..3 * m / 5).collect();
            let walls: Vec<usize> = (0..m / 10).chain(m - m / 10..m).collect();
            let edge: Vec<usize> = (0..3).chain(m - 3..m).collect();
            let all: Vec<usize> = (0..m).collect();
            let share = |idx: &[usize]| mean(&a_s, idx) / (mean(&a_s, idx) + mean(&a_b, idx));
            let _ = writeln!(
                r,
                "| {c} | {:.3} | {:.3} | {:.3} | {:.3} |",
                mean(&total, &middle),
                mean(&total, &walls),
                share(&edge),
                share(&all)
            );
            gathering.push((
                c,
                mean(&total, &middle),
                mean(&total, &walls),
                share(&edge),
                share(&all),
            ));
            let spreads = [("small", &a_s), ("big", &a_b), ("all", &total)].map(|(l, v)| Spread {
                label: format!("{l} disks"),
                points: v,
                markers: false,
            });
            plot::with_spread(
                &self.out(&format!("fig7_profiles_c{c}.png"))?,
                &format!(
                    "Fig. 7: area fraction across the channel, c = {c}, mean and std over {} seeds",
                    s.seeds
                ),
                "y",
                "area fraction",
                &spreads,
            )?;
            snaps.push(runs[0].join("snapshot_final.png"));
        }
        panels(&snaps, &self.out("fig7_snapshots.png")?, true)?;
        claims.push(Claim {
            claim: "Poiseuille: the disks gather in the centre, small disks at the walls".into(),
            paper: "(Fig. 7) stationary configurations with imposed parabolic Poiseuille flow at c = 0.4 and 0.6".into(),
            measured: (gathering.iter())
                .map(|(c, mid, wall, edge, all)| format!("c = {c}: middle fifth {mid:.3} against {wall:.3} near the walls; small-disk share at the walls {edge:.3} against {all:.3} overall"))
                .collect::<Vec<_>>()
                .join("; "),
            agrees: gathering.iter().all(|(_, mid, wall, edge, all)| mid > wall && edge > all),
        });
        Ok(())
    }

    /// Appendix B: delta_inf for c = 0.4 ... 0.7 against zeta and against zeta / ell, ell / r =
    /// c0 / c - 1 (c0 = pi / 4), and which of the two collapses the curves better: the residual
    /// standard deviation about one common quadratic in the log of the variable.
    fn appendix_b(&self, by: &Done, r: &mut String, claims: &mut Vec<Claim>) -> Result<()> {
        let (area, _) = by.get("area");
        let ell = |c: f64| std::f64::consts::FRAC_PI_4 / c - 1.0;
        let mut csv = String::from(
            "c,ell,eta,zeta_paper,zeta_over_ell,seeds,delta_inf_mean,delta_inf_std,delta_inf_se\n",
        );
        let mut by_c: Vec<(f64, Vec<Bar>, Vec<Bar>)> = vec![];
        for p in &area.points {
            let (c, eta) = (value(p, 0), value(p, 1));
            let d = &p.delta_inf;
            let _ = writeln!(
                csv,
                "{c},{},{eta},{},{},{},{},{},{}",
                ell(c),
                p.zeta_paper,
                p.zeta_paper / ell(c),
                d.n,
                d.mean,
                d.std,
                d.se
            );
            if by_c.last().is_none_or(|b| b.0 != c) {
                by_c.push((c, vec![], vec![]));
            }
            let b = by_c.last_mut().expect("pushed");
            b.1.push((p.zeta_paper.log10(), d.mean, d.se));
            b.2.push(((p.zeta_paper / ell(c)).log10(), d.mean, d.se));
        }
        write_atomic(&self.out("appB.csv")?, csv.as_bytes())?;
        for (k, (file, x)) in [
            ("appB_zeta.png", "log10 zeta"),
            ("appB_zeta_over_ell.png", "log10 (zeta / ell)"),
        ]
        .iter()
        .enumerate()
        {
            let spreads: Vec<Spread> = (by_c.iter())
                .map(|(c, a, b)| Spread {
                    label: format!("c = {c} (ell = {:.3})", ell(*c)),
                    points: if k == 0 { a } else { b },
                    markers: true,
                })
                .collect();
            plot::with_spread(
                &self.out(file)?,
                "Appendix B: delta_inf across area fractions",
                x,
                "delta_inf",
                &spreads,
            )?;
        }
        // The spread about a common curve: residual standard deviation of one quadratic through
        // every run, in each variable.
        let samples = |scaled: bool| -> Vec<(f64, f64, usize)> {
            (area.rows.iter())
                .map(|row| {
                    let c: f64 = row.values[0].parse().unwrap_or(f64::NAN);
                    let x = if scaled {
                        row.zeta_paper / ell(c)
                    } else {
                        row.zeta_paper
                    };
                    let group = AREA_C.iter().position(|&a| a == c).unwrap_or(0);
                    (x.ln(), row.delta_inf, group)
                })
                .collect()
        };
        let (plain, scaled) = (samples(false), samples(true));
        let (s_plain, s_scaled) = (
            stats::residual_std(&plain, 2),
            stats::residual_std(&scaled, 2),
        );
        // The floor: one curve per c (the same for both variables, which differ by a shift of
        // ln ell within each c), and the F-test of one curve against one per c.
        let (f_plain, f_scaled) = (
            stats::common_curve_test(&plain, 2),
            stats::common_curve_test(&scaled, 2),
        );
        let floor = f_plain.map_or(f64::NAN, |f| {
            (f.rss_separate / f.dof_denominator as f64).sqrt()
        });
        let p = |f: Option<stats::NestedF>| {
            f.map_or("n/a".to_string(), |f| {
                format!("F = {:.1}, p = {:.2e}", f.f, f.p)
            })
        };
        let _ = writeln!(
            r,
            "\n## Appendix B: zeta / ell across area fractions\n\n`appB_zeta.png` and `appB_zeta_over_ell.png`, table `appB.csv`. \
             ell / r = c0 / c - 1, c0 = pi / 4 (ell = {}). The residual standard deviation of delta_inf (every run) about one quadratic in ln x through all c: \
             x = zeta: {s_plain:.4}; x = zeta / ell: {s_scaled:.4}; with one quadratic per c (the floor of the seeds' scatter): {floor:.4}. \
             One curve against one per c: x = zeta: {}; x = zeta / ell: {}.\n",
            AREA_C
                .iter()
                .map(|&c| format!("{:.3} at c = {c}", ell(c)))
                .collect::<Vec<_>>()
                .join(", "),
            p(f_plain),
            p(f_scaled)
        );
        let one_curve = |f: Option<stats::NestedF>| f.is_some_and(|f| f.p >= 0.05);
        let verdict = format!(
            "{} collapses the data better than {}, {} onto one curve",
            if s_scaled < s_plain {
                "zeta / ell"
            } else {
                "zeta"
            },
            if s_scaled < s_plain {
                "zeta"
            } else {
                "zeta / ell"
            },
            match (one_curve(f_plain), one_curve(f_scaled)) {
                (_, true) => "and zeta / ell",
                (true, false) => "and zeta",
                (false, false) => "but neither",
            }
        );
        claims.push(Claim {
            claim: "zeta / ell as a scaling variable across area fractions (Appendix B)".into(),
            paper: "we presume that zeta / ell may be a good scaling variable, even at different area fractions. This may be an interesting question to investigate".into(),
            measured: format!(
                "{}: spread about one common curve {s_plain:.4} against zeta, {s_scaled:.4} against zeta / ell, {floor:.4} with a curve per c; one curve against one per c: {} (zeta), {} (zeta / ell)",
                verdict,
                p(f_plain),
                p(f_scaled)
            ),
            // A scaling variable collapses the curves of all c onto one: the F-test does not
            // reject one curve (p >= 0.05).
            agrees: one_curve(f_scaled),
        });
        Ok(())
    }

    /// More than two species: delta (by size, [`crate::analysis::Strips::delta_by_size`]) at
    /// Fig. 5's viscosities for two species, three, and a continuous radius distribution.
    fn species(&self, by: &Done, r: &mut String) -> Result<()> {
        let mut csv = String::from(
            "system,eta,zeta_paper,seeds,delta_initial_mean,delta_inf_mean,delta_inf_std,delta_inf_se\n",
        );
        let mut curves = vec![];
        r.push_str("\n## More than two species: delta by size\n\n\
            delta generalised to any number of species: the standard deviation over the strips of sum_k w_k a_k, with w_k = ((r_k - r_min) - (r_max - r_k)) / (r_max - r_min) \
            (-1 for the smallest species, +1 for the biggest); for two species it is the paper's delta, bitwise (`analysis::tests`). \
            Three species: radii 1, 2, 4 with numbers 1 : 1/4 : 1/16 (equal areas); the continuum: 16 classes of radii uniform in number from 1 to 4. \
            zeta is that of the smallest and biggest species.\n\n\
            | system | eta | zeta | delta at start | delta_inf |\n| --- | --- | --- | --- | --- |\n");
        for (name, label) in [
            ("shear_eta", "two species"),
            ("species3", "three species"),
            ("continuum", "continuum (16 classes)"),
        ] {
            let (sw, _) = by.get(name);
            let mut pts = vec![];
            for p in sw
                .points
                .iter()
                .filter(|p| FIG5_ETAS.contains(&value(p, 0)))
            {
                let d = &p.delta_inf;
                let _ = writeln!(
                    csv,
                    "{name},{},{},{},{},{},{},{}",
                    value(p, 0),
                    p.zeta_paper,
                    d.n,
                    p.delta_initial.mean,
                    d.mean,
                    d.std,
                    d.se
                );
                let _ = writeln!(
                    r,
                    "| {label} | {} | {:.3} | {:.3} | {} |",
                    value(p, 0),
                    p.zeta_paper,
                    p.delta_initial.mean,
                    pm(d)
                );
                pts.push((p.zeta_paper.log10(), d.mean, d.se));
            }
            curves.push((label, pts));
        }
        write_atomic(&self.out("species_delta.csv")?, csv.as_bytes())?;
        let spreads = spreads(&curves, true);
        plot::with_spread(
            &self.out("species_delta.png")?,
            "delta by size against zeta: two species, three, a continuum",
            "log10 zeta (paper's convention)",
            "delta_inf",
            &spreads,
        )
    }

    /// Figs. 8 and 9: the Navier-Stokes channel against the fixed profile, over the seeds.
    /// The solved fluid in the paper's simple shear (`--extended`): delta_inf against zeta of
    /// each loading and of the matched Reynolds number beside the prescribed fluid's, the
    /// difference paired by seed (the same starts), `solved_shear.csv` and `solved_shear.png`.
    fn solved_shear(&self, by: &Done, r: &mut String) -> Result<()> {
        let s = &self.scale;
        let (prescribed, _) = by.get("shear_eta");
        let half = 0.5 * s.box_size;
        // Re = rho (gdot L / 2)(L / 2) / eta at gdot = 0.01.
        let reynolds = |rho: f64, eta: f64| rho * 0.01 * half * half / eta;
        let rho_disks = disk_mass_per_area();
        let mut csv = String::from(
            "series,eta,zeta_paper,rho,reynolds,seeds,delta_inf_mean,delta_inf_se,prescribed_mean,prescribed_se,paired_difference,paired_difference_se\n",
        );
        let mut curves = vec![(
            "prescribed".to_string(),
            (prescribed.points.iter())
                .map(|p| (p.zeta_paper.log10(), p.delta_inf.mean, p.delta_inf.se))
                .collect::<Vec<_>>(),
        )];
        let _ = writeln!(
            r,
            "\n## The bands in a solved fluid (Lees-Edwards, gdot = 0.01)\n\n`fluid.flow = \"ns_lees_edwards\"`: the fluid solved on its default grid (cells about a big disk's radius), coupled `uncorrected` (the disk feels a grid-dependent fraction of its Stokes drag, docs/navier-stokes.md), from the same starts as the prescribed series (paired by seed). delta_inf mean ± standard error; the difference solved - prescribed seed by seed. Mass ratio: the fluid's mass over the disks' (rho L^2 / sum m, the disks {rho_disks:.4} per unit area).\n"
        );
        for (k, name) in SOLVED_SWEEPS.iter().enumerate() {
            let (sw, _) = by.get(name);
            let density = SOLVED_DENSITIES.get(k).copied();
            let title = match density {
                Some(rho) => format!(
                    "rho = {rho}: fluid-to-disk mass ratio {:.3}",
                    rho / rho_disks
                ),
                None => format!("Re = {SOLVED_RE} at every zeta (rho = Re eta / (gdot L^2 / 4))"),
            };
            let _ = writeln!(
                r,
                "\n### {title}\n\n| eta | zeta | rho | Re | prescribed | solved | solved - prescribed | / its standard error |\n| --- | --- | --- | --- | --- | --- | --- | --- |"
            );
            let mut curve = vec![];
            for (k, p) in sw.points.iter().enumerate() {
                let eta = value(p, 0);
                let rho = density.unwrap_or(SOLVED_RE * eta / (0.01 * half * half));
                let re = reynolds(rho, eta);
                let pk = prescribed.points.iter().position(|q| value(q, 0) == eta);
                let diffs: Vec<f64> = (sw.rows.iter())
                    .filter(|row| row.point == k)
                    .filter_map(|row| {
                        let q = (prescribed.rows.iter())
                            .find(|x| Some(x.point) == pk && x.seed == row.seed)?;
                        Some(row.delta_inf - q.delta_inf)
                    })
                    .collect();
                let d = Stats::of(&diffs);
                let pres = pk.map(|k| prescribed.points[k].delta_inf);
                let nan = Stats::of(&[]);
                let pres = pres.unwrap_or(nan);
                let _ = writeln!(
                    csv,
                    "{name},{eta},{},{rho},{re},{},{},{},{},{},{},{}",
                    p.zeta_paper,
                    p.delta_inf.n,
                    p.delta_inf.mean,
                    p.delta_inf.se,
                    pres.mean,
                    pres.se,
                    d.mean,
                    d.se
                );
                let _ = writeln!(
                    r,
                    "| {eta} | {:.3} | {rho:.4} | {re:.0} | {} | {} | {} | {:.1} |",
                    p.zeta_paper,
                    pm(&pres),
                    pm(&p.delta_inf),
                    pm(&d),
                    d.mean / d.se
                );
                curve.push((p.zeta_paper.log10(), p.delta_inf.mean, p.delta_inf.se));
            }
            curves.push((title, curve));
        }
        write_atomic(&self.out("solved_shear.csv")?, csv.as_bytes())?;
        plot::with_spread(
            &self.out("solved_shear.png")?,
            &format!(
                "delta_inf against zeta, prescribed and solved fluid (Lees-Edwards), {} seeds",
                s.seeds
            ),
            "log10 zeta (paper's convention)",
            "delta_inf",
            &spreads(&curves, true),
        )?;
        Ok(())
    }

    fn navier_stokes(&self, by: &Done, r: &mut String, claims: &mut Vec<Claim>) -> Result<()> {
        let (ns, ns_dir) = by.get("fig8_ns");
        let (fixed, fixed_dir) = by.get("fig8_fixed");
        let ns_runs = folders(ns, &ns_dir, 0);
        let fixed_runs = folders(fixed, &fixed_dir, 0);
        let summaries = (ns_runs.iter())
            .map(|f| sweep::RunSummary::read(f))
            .collect::<Result<Vec<_>>>()?;
        let of = |key: &str| -> Result<Stats> {
            let v = (summaries.iter())
                .map(|s| s.number(key))
                .collect::<Result<Vec<_>>>()?;
            Ok(Stats::of(&v))
        };
        let (q, q_pure) = (of("flow_rate")?, of("flow_rate_pure")?);
        let flattening = of("flattening")?;
        let stationarity = of("stationarity")?;
        let reynolds = of("reynolds")?;
        // The area fraction in the middle fifth and near the walls, both channels.
        let gathering = |runs: &[PathBuf]| -> Result<(Stats, Stats)> {
            let mut mid = vec![];
            let mut wall = vec![];
            for run in runs {
                let rows = crate::io::read_columns(&run.join("profiles.csv"), &["c"])?;
                let m = rows.len();
                let mean = |idx: &mut dyn Iterator<Item = usize>| {
                    let v: Vec<f64> = idx.map(|i| rows[i][0]).collect();
                    v.iter().sum::<f64>() / v.len().max(1) as f64
                };
                mid.push(mean(&mut (2 * m / 5..3 * m / 5)));
                wall.push(mean(&mut (0..m / 10).chain(m - m / 10..m)));
            }
            Ok((Stats::of(&mid), Stats::of(&wall)))
        };
        let (ns_mid, ns_wall) = gathering(&ns_runs)?;
        let (fx_mid, fx_wall) = gathering(&fixed_runs)?;
        let (ns_delta, fx_delta) = (&ns.points[0].delta_inf, &fixed.points[0].delta_inf);
        let _ = writeln!(
            r,
            "\n## Figs. 8 and 9: the Navier-Stokes channel (80 x 40, Re = {:.0}) against the fixed profile\n\n\
             `fig8_snapshots.png`: seed 1 with the solved fluid (its speed in blue) and with the fixed parabolic profile; \
             `fig9_profile.png`: u_x(y) of the solved fluid, mean over the seeds with one standard deviation, the pure fluid's laminar profile and seed 1's parabolic fit.\n\n\
             | | solved fluid | fixed profile |\n| --- | --- | --- |\n\
             | area fraction, middle fifth | {} | {} |\n| within L/10 of the walls | {} | {} |\n| delta_inf | {} | {} |\n\n\
             Flow rate {} against {:.3} for the pure fluid under the same driving ({:.0}% less); flattening of the centre against the parabolic fit {}; \
             stationarity (relative std of the flow rate over the last half) {}.\n",
            reynolds.mean,
            pm(&ns_mid),
            pm(&fx_mid),
            pm(&ns_wall),
            pm(&fx_wall),
            pm(ns_delta),
            pm(fx_delta),
            pm(&q),
            q_pure.mean,
            100.0 * (1.0 - q.mean / q_pure.mean),
            pm(&flattening),
            pm(&stationarity)
        );
        panels(
            &[
                ns_runs[0].join("snapshot_fluid.png"),
                fixed_runs[0].join("snapshot_final.png"),
            ],
            &self.out("fig8_snapshots.png")?,
            false,
        )?;
        let files: Vec<PathBuf> = ns_runs
            .iter()
            .map(|f| f.join("fluid_profile.csv"))
            .collect();
        let ux = mean_rows(&files, "y", "ux")?;
        let laminar = crate::io::read_columns(&files[0], &["y", "laminar"])?;
        let fit = crate::io::read_columns(&files[0], &["y", "parabolic_fit"])?;
        let line = |v: &[Vec<f64>]| -> Vec<(f64, f64, f64)> {
            v.iter().map(|p| (p[0], p[1], 0.0)).collect()
        };
        let (laminar, fit) = (line(&laminar), line(&fit));
        let mut csv = String::from("y,ux_mean,ux_std_over_seeds,laminar,parabolic_fit_seed1\n");
        for ((a, b), c) in ux.iter().zip(&laminar).zip(&fit) {
            let _ = writeln!(csv, "{},{},{},{},{}", a.0, a.1, a.2, b.1, c.1);
        }
        write_atomic(&self.out("fig9_profile.csv")?, csv.as_bytes())?;
        plot::with_spread(
            &self.out("fig9_profile.png")?,
            &format!(
                "Fig. 9: u_x across the Navier-Stokes channel, {} seeds",
                self.scale.seeds
            ),
            "y",
            "u_x",
            &[
                Spread {
                    label: "solved fluid with disks (mean, std)".into(),
                    points: &ux,
                    markers: true,
                },
                Spread {
                    label: "laminar, pure fluid".into(),
                    points: &laminar,
                    markers: false,
                },
                Spread {
                    label: "parabolic fit (seed 1)".into(),
                    points: &fit,
                    markers: false,
                },
            ],
        )?;
        claims.push(Claim {
            claim: "Navier-Stokes: the particle load reduces the flow rate".into(),
            paper: "the particle load increases the effective viscosity of the mixture and thus the overall flow velocity is reduced in comparison to the case of the pure liquid".into(),
            measured: format!("flow rate {} against {:.3} for the pure fluid ({:.0}% less)", pm(&q), q_pure.mean, 100.0 * (1.0 - q.mean / q_pure.mean)),
            // The pure fluid's rate is the same for every seed (no disks, no randomness).
            agrees: q_pure.mean - q.mean > 2.0 * q.se,
        });
        claims.push(Claim {
            claim: "Navier-Stokes: a slight flattening in the centre, a stationary profile".into(),
            paper: "we recognize a slight flattening of the parabolic profile near the center of the flow ... the profile is stationary".into(),
            measured: format!("flattening {}; relative std of the flow rate over the last half {}", pm(&flattening), pm(&stationarity)),
            agrees: flattening.mean > 2.0 * flattening.se && flattening.mean < 0.2 && stationarity.mean < 0.05,
        });
        let w = stats::welch(&ns_mid, &fx_mid);
        let (w_wall, w_delta) = (
            stats::welch(&ns_wall, &fx_wall),
            stats::welch(ns_delta, fx_delta),
        );
        claims.push(Claim {
            claim: "Navier-Stokes: no drastic difference from the fixed profile".into(),
            paper: "Since there is no drastic visible difference to the fixed profile calculation shown in Fig. 7(b) with the same physical parameters, we have a posteriori justified the choice a fixed liquid profile".into(),
            measured: format!(
                "the same picture, the disks gathered in the centre: area fraction in the middle fifth {} solved against {} fixed (t = {:.1}); but near the walls {} against {} (t = {:.1}) and delta_inf {} against {} (t = {:.1})",
                pm(&ns_mid),
                pm(&fx_mid),
                w.t,
                pm(&ns_wall),
                pm(&fx_wall),
                w_wall.t,
                pm(ns_delta),
                pm(fx_delta),
                w_delta.t
            ),
            agrees: (ns_mid.mean - fx_mid.mean).abs() < 0.1 && ns_mid.mean > ns_wall.mean,
        });
        Ok(())
    }
}

/// Spearman's rank correlation of the pairs (no ties expected; ties get their order's rank).
fn spearman(v: &[(f64, f64)]) -> f64 {
    let rank = |k: usize| -> Vec<f64> {
        let mut idx: Vec<usize> = (0..v.len()).collect();
        idx.sort_by(|&a, &b| {
            let (x, y) = if k == 0 {
                (v[a].0, v[b].0)
            } else {
                (v[a].1, v[b].1)
            };
            x.total_cmp(&y)
        });
        let mut r = vec![0.0; v.len()];
        for (pos, &i) in idx.iter().enumerate() {
            r[i] = pos as f64;
        }
        r
    };
    let (a, b) = (rank(0), rank(1));
    let n = v.len() as f64;
    let d2: f64 = a.iter().zip(&b).map(|(x, y)| (x - y).powi(2)).sum();
    1.0 - 6.0 * d2 / (n * (n * n - 1.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every run of the full and the extended reproduction is a config lanes accepts (the
    /// solved-fluid study's densities within the fluid's limits at every viscosity), and the
    /// study's densities are the mass ratios asked for.
    #[test]
    fn every_run_of_the_extended_reproduction_is_a_valid_config() {
        let scale = Scale {
            box_size: 100.0,
            strain: 220.0,
            channel_strain: 100.0,
            seeds: 10,
            extended: true,
        };
        let list = specs(&scale);
        for name in SOLVED_SWEEPS {
            assert!(list.iter().any(|(n, _)| *n == name), "{name}");
        }
        for (name, spec) in &list {
            let mut combos: Vec<Vec<String>> = vec![vec![]];
            for v in &spec.vary {
                combos = (combos.iter())
                    .flat_map(|c| {
                        (v.values.iter())
                            .map(move |x| [c.clone(), vec![format!("{}={x}", v.key)]].concat())
                    })
                    .collect();
            }
            for c in combos {
                let set = [spec.set.clone(), c].concat();
                if let Err(e) = crate::config::Config::from_toml_str(&spec.config, name, &set) {
                    panic!("{name} {set:?}: {e}");
                }
            }
        }
        let mass = disk_mass_per_area() * 100.0 * 100.0;
        assert!((mass - 1906.4).abs() < 0.1, "{mass}");
    }
}
