//! Cross-verification: one config and one initial state run by LAMMPS (the exported deck) and
//! by `lanes run` in its LAMMPS-compatible mode (`lammps_verlet`), and the files a user gets
//! compared with LAMMPS's own: every frame of the trajectory dump column by column (ids, types,
//! radii, masses and image counts exactly, positions as stored and velocities to the case's
//! tolerance, the box), `final_state.data` against LAMMPS's `write_data`, and time averages
//! (delta, kinetic energy, contact stress) with their standard errors.

use super::deck::{self, DeckOptions, Segment};
use super::runner;
use crate::analysis;
use crate::boundary::Vec2;
use crate::config::{BoundaryKind, Config, IntegratorKind, RebuildKind, SpeciesConfig};
use crate::error::{Error, Result};
use crate::integrate::{self, Integrator};
use crate::io::folder::{Folder, Kind};
use crate::io::{data, dump};
use crate::recipe::{self, Stage};
use crate::system::System;
use rand::{RngExt, SeedableRng};
use std::path::{Path, PathBuf};

/// One verification case: a config (its integrator `lammps_verlet`, its run length, dump and
/// sample interval), the state both codes start from, and the tolerances.
#[derive(Debug, Clone)]
pub struct Case {
    pub name: String,
    pub about: String,
    pub config: Config,
    pub state: System,
    /// Absolute tolerance on positions and velocities...
    pub tolerance: f64,
    /// ...over the frames of the first this many steps.
    pub tolerance_steps: u64,
    /// Compare time averages (delta, kinetic energy, shear stress) over the whole run.
    pub statistics: bool,
    /// A user's config that asks for Gear or plain Verlet: its integrator, at the config's dt,
    /// also run from the same state and its time averages compared with LAMMPS's.
    pub native: Option<IntegratorKind>,
}

impl Case {
    /// A case of `config` from `state`, run for `steps` with a frame every `every` steps, in the
    /// LAMMPS-compatible mode with the neighbour rule `rebuild` (`every_step` as the verification
    /// decks' `check no`, or `lammps` as the exported deck's `check yes`).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        name: &str,
        about: &str,
        mut config: Config,
        state: System,
        steps: u64,
        every: u64,
        rebuild: RebuildKind,
        tolerance: f64,
    ) -> Case {
        config.integrator.kind = IntegratorKind::LammpsVerlet;
        config.integrator.rebuild = rebuild;
        config.run.steps = steps;
        config.output.trajectory_every = every;
        config.output.sample_every = every;
        config.output.checkpoint_every = 0;
        config.output.pictures = false;
        Case {
            name: name.into(),
            about: about.into(),
            config,
            state,
            tolerance,
            tolerance_steps: steps,
            statistics: false,
            native: None,
        }
    }

    /// Steps of the run.
    pub fn steps(&self) -> u64 {
        self.config.run.steps
    }

    /// Steps between frames.
    pub fn dump_every(&self) -> u64 {
        self.config.output.trajectory_every
    }

    /// The case's initial state with its dynamics and a set-up integrator of `kind`.
    pub fn stepper(
        &self,
        kind: IntegratorKind,
    ) -> Result<(System, integrate::Dynamics, Box<dyn Integrator>)> {
        let mut cfg = self.config.clone();
        cfg.integrator.kind = kind;
        let mut sys = self.state.clone();
        let stage = Stage {
            restitution: cfg.contact.restitution,
            fluid: true,
            steps: self.steps(),
        };
        let mut d = recipe::dynamics(&cfg, &mut sys, stage)?;
        let mut integ = crate::recipe::integrator(kind);
        integ.setup(&mut sys, &mut d);
        Ok((sys, d, integ))
    }
}

/// Largest deviations of one frame.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct Deviation {
    pub step: u64,
    pub position: f64,
    pub velocity: f64,
    pub kinetic_energy: f64,
}

impl Deviation {
    /// The larger of two deviations, field by field (the step of the larger position deviation).
    fn max(self, f: Deviation) -> Deviation {
        Deviation {
            step: if f.position > self.position {
                f.step
            } else {
                self.step
            },
            position: self.position.max(f.position),
            velocity: self.velocity.max(f.velocity),
            kinetic_energy: self.kinetic_energy.max(f.kinetic_energy),
        }
    }
}

/// Mean and standard error (10 blocks) of a series.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct MeanError {
    pub mean: f64,
    pub error: f64,
}

/// Block-averaged mean and standard error.
pub fn mean_error(x: &[f64]) -> MeanError {
    let blocks = 10.min(x.len()).max(1);
    let size = x.len() / blocks;
    let means: Vec<f64> = (0..blocks)
        .map(|b| x[b * size..(b + 1) * size].iter().sum::<f64>() / size as f64)
        .collect();
    let mean = means.iter().sum::<f64>() / blocks as f64;
    let var =
        means.iter().map(|m| (m - mean).powi(2)).sum::<f64>() / (blocks as f64 - 1.0).max(1.0);
    MeanError {
        mean,
        error: (var / blocks as f64).sqrt(),
    }
}

/// A time-average comparison of one observable.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Statistic {
    pub name: &'static str,
    pub lammps: MeanError,
    pub engine: MeanError,
}

impl Statistic {
    /// |difference| within two combined standard errors.
    pub fn agrees(&self) -> bool {
        (self.lammps.mean - self.engine.mean).abs()
            <= 2.0 * (self.lammps.error.powi(2) + self.engine.error.powi(2)).sqrt()
    }
}

/// Outcome of one case.
#[derive(Debug, Clone, serde::Serialize)]
pub struct CaseResult {
    pub name: String,
    pub frames: Vec<Deviation>,
    pub tolerance: f64,
    pub tolerance_steps: u64,
    /// Frames within the tolerance window.
    pub frames_compared: usize,
    /// Largest deviations within the tolerance window.
    pub worst: Deviation,
    /// Exponential growth rate of the position deviation (per unit time), where it is measurable.
    pub growth_rate: Option<f64>,
    pub statistics: Vec<Statistic>,
    /// The config's own integrator (Gear or Verlet) and its time averages against LAMMPS's.
    pub native_integrator: Option<String>,
    pub native_statistics: Vec<Statistic>,
    /// What else the files disagree on (frame steps, ids, types, radii, masses, image counts,
    /// box), one line each.
    pub mismatches: Vec<String>,
    /// `final_state.data` against LAMMPS's `write_data` (None when the run ends past the
    /// tolerance window).
    pub final_state: Option<Deviation>,
    /// Frames in which some disk of the engine's dump lies outside the cell in y: it crossed a
    /// boundary since the last wrap (the window in which a dump shows how a code wraps).
    pub frames_with_disks_outside: usize,
    pub pass: bool,
}

impl CaseResult {
    /// One line for the report.
    pub fn line(&self) -> String {
        let mut s = format!(
            "{:<14} {} dx {:.2e} dv {:.2e} dKE {:.2e} over {} frames, {} steps (tolerance {:.0e})",
            self.name,
            if self.pass { "PASS" } else { "FAIL" },
            self.worst.position,
            self.worst.velocity,
            self.worst.kinetic_energy,
            self.frames_compared,
            self.tolerance_steps,
            self.tolerance
        );
        if let Some(f) = self.final_state {
            s.push_str(&format!(
                "; final_state.data dx {:.2e} dv {:.2e}",
                f.position, f.velocity
            ));
        }
        if self.frames_with_disks_outside > 0 {
            s.push_str(&format!(
                "; {} frames with disks outside the cell",
                self.frames_with_disks_outside
            ));
        }
        if let Some(g) = self.growth_rate {
            s.push_str(&format!("; deviation grows as exp({g:.3} t)"));
        }
        let engines =
            std::iter::repeat_n("engine", self.statistics.len()).chain(std::iter::repeat_n(
                self.native_integrator.as_deref().unwrap_or("engine"),
                self.native_statistics.len(),
            ));
        for (st, engine) in self
            .statistics
            .iter()
            .chain(&self.native_statistics)
            .zip(engines)
        {
            s.push_str(&format!(
                "; <{}> LAMMPS {:.6e}+-{:.1e} {engine} {:.6e}+-{:.1e}{}",
                st.name,
                st.lammps.mean,
                st.lammps.error,
                st.engine.mean,
                st.engine.error,
                if st.agrees() { "" } else { " (DISAGREE)" }
            ));
        }
        for m in self.mismatches.iter().take(3) {
            s.push_str(&format!("; {m}"));
        }
        if self.mismatches.len() > 3 {
            s.push_str(&format!("; {} more mismatches", self.mismatches.len() - 3));
        }
        s
    }
}

/// The files both codes write into their folders.
pub const TRAJECTORY: &str = "trajectory.lammpstrj";

/// What writes the `-o` folder of `lanes lammps verify`: a sub-folder per case.
pub const KIND: Kind = Kind {
    program: "lanes lammps verify",
    manifest: "verify.json",
    version: 2,
    hint: "",
};

/// What writes a case's folder: its LAMMPS run (`lammps/`), the engine's run (`engine/`), the
/// engine's native run (`native/`), the Gear-order runs (`dt0/`, ...).
pub const CASE_KIND: Kind = Kind {
    program: "lanes lammps verify case",
    manifest: "case.json",
    version: 2,
    hint: "",
};

/// What writes a LAMMPS run's folder: the data file and deck lanes writes and the log,
/// trajectory and final state LAMMPS writes (listed before LAMMPS runs).
pub const LAMMPS_KIND: Kind = Kind {
    program: "lanes lammps run",
    manifest: "lammps.json",
    version: 2,
    hint: "",
};

/// See [`TRAJECTORY`].
pub const FINAL_STATE: &str = "final_state.data";

/// Run the case as `lanes run` does into `dir` (its trajectory, time series, final state).
pub fn run_engine(case: &Case, dir: &Path) -> Result<()> {
    let opts = crate::run::RunOptions {
        out_dir: dir.to_path_buf(),
        progress: false,
        // The verification's own working folder, written afresh by each check.
        replace: true,
    };
    let start = crate::run::Start::State(Box::new(case.state.clone()));
    crate::run::execute(&case.config, start, &opts).map(|_| ())
}

/// Write the case's data file and deck into `dir` and run LAMMPS on `ranks` MPI ranks (its
/// trajectory, log and final state in `dir`). Returns the log path.
pub fn run_lammps(case: &Case, dir: &Path, ranks: usize) -> Result<PathBuf> {
    // The verification's own working folder, written afresh by each check.
    let folder = Folder::claim(dir, &LAMMPS_KIND, true, Default::default())?;
    let result = lammps_in(case, &folder, ranks);
    folder.finish(result)
}

/// [`run_lammps`] in its claimed folder.
fn lammps_in(case: &Case, folder: &Folder, ranks: usize) -> Result<PathBuf> {
    let dir = folder.dir();
    for name in ["log.lammps", TRAJECTORY, FINAL_STATE] {
        folder.file(name)?;
    }
    let opts = DeckOptions {
        title: format!("verification case {}: {}", case.name, case.about),
        data_file: "state.data".into(),
        dump_file: TRAJECTORY.into(),
        final_data: Some(FINAL_STATE.into()),
        thermo_every: case.dump_every(),
        check: case.config.integrator.rebuild_rule() != RebuildKind::EveryStep,
        skin: case.config.integrator.skin,
        sort: false,
    };
    let seg = Segment {
        name: case.name.clone(),
        stage: Stage {
            restitution: case.config.contact.restitution,
            fluid: true,
            steps: case.steps(),
        },
        dt: case.config.integrator.dt,
        start_flow: false,
        dump_every: case.dump_every(),
    };
    let text = deck::deck(&case.config, &case.state, &[seg], &opts)?;
    crate::io::write_atomic(
        &folder.file("state.data")?,
        deck::data_file(&case.state).as_bytes(),
    )?;
    crate::io::write_atomic(&folder.file("in.lanes")?, text.as_bytes())?;
    runner::run_deck(dir, "in.lanes", ranks)
}

/// A frame read from a dump as a system with the case's species (for delta).
fn frame_system(case: &Case, f: &dump::Frame) -> System {
    let mut sys = case.state.clone();
    sys.cell = f.cell.clone();
    sys.cell.y_periodic = case.state.cell.y_periodic;
    sys.pos = f.pos.clone();
    sys
}

/// Kinetic energy sum m v^2 / 2 of a frame.
fn frame_kinetic_energy(f: &dump::Frame) -> f64 {
    let (vel, mass) = (
        f.vel.as_deref().unwrap_or(&[]),
        f.mass.as_deref().unwrap_or(&[]),
    );
    vel.iter()
        .zip(mass)
        .map(|(v, m)| 0.5 * m * v.norm_squared())
        .sum()
}

/// Compare one pair of frames (or data files) of the same step: largest position and
/// velocity deviations, and what else differs (pushed to `mismatches` when `strict`).
#[allow(clippy::too_many_arguments)]
fn compare_atoms(
    what: &str,
    step: u64,
    engine: (&dump::Frame, &[[i32; 2]]),
    lammps: (&dump::Frame, &[[i32; 2]]),
    strict: bool,
    tolerance: f64,
    mismatches: &mut Vec<String>,
) -> Deviation {
    let ((e, e_img), (l, l_img)) = (engine, lammps);
    let mut dev = Deviation {
        step,
        ..Default::default()
    };
    let mut bad = |m: String| {
        if strict {
            mismatches.push(format!("{what} step {step}: {m}"));
        }
    };
    if e.id != l.id {
        bad(format!(
            "atom ids differ ({} and {} atoms)",
            e.id.len(),
            l.id.len()
        ));
        return dev;
    }
    if e.kind != l.kind {
        bad("atom types differ".into());
    }
    if e.radius != l.radius {
        bad("radii differ".into());
    }
    let masses = (e.mass.as_deref(), l.mass.as_deref());
    if let (Some(a), Some(b)) = masses
        && let Some(i) = (0..a.len()).find(|&i| (a[i] - b[i]).abs() > 1e-15 * a[i].abs())
    {
        bad(format!(
            "masses differ (atom {}: {} and {})",
            e.id[i], a[i], b[i]
        ));
    }
    if e_img != l_img {
        bad("image counts differ".into());
    }
    if (e.cell.tilt - l.cell.tilt).abs() > tolerance
        || e.cell.lx != l.cell.lx
        || e.cell.ly != l.cell.ly
    {
        bad(format!(
            "boxes differ (tilt {} and {}, {} x {} and {} x {})",
            e.cell.tilt, l.cell.tilt, e.cell.lx, e.cell.ly, l.cell.lx, l.cell.ly
        ));
    }
    for i in 0..e.pos.len() {
        dev.position = dev.position.max((e.pos[i] - l.pos[i]).amax());
    }
    if let (Some(a), Some(b)) = (&e.vel, &l.vel) {
        for i in 0..a.len() {
            dev.velocity = dev.velocity.max((a[i] - b[i]).amax());
        }
    }
    dev.kinetic_energy = (frame_kinetic_energy(e) - frame_kinetic_energy(l)).abs();
    dev
}

/// A data file as a frame (for [`compare_atoms`]) and its image counts.
fn data_frame(path: &Path) -> Result<(dump::Frame, Vec<[i32; 2]>)> {
    let d = data::read_data(path)?;
    let n = d.kind.len();
    Ok((
        dump::Frame {
            timestep: 0,
            cell: d.cell,
            id: (1..=n as u64).collect(),
            kind: d.kind,
            pos: d.pos,
            vel: Some(d.vel),
            radius: Some(d.radius),
            mass: Some(d.mass),
            image: None,
        },
        d.image,
    ))
}

/// The column `name` of a CSV file with a header row.
fn csv_column(path: &Path, name: &str) -> Result<Vec<f64>> {
    let text = crate::io::text::read_text(path)?;
    let mut lines = text.lines();
    let header = lines.next().unwrap_or_default();
    let k = header
        .split(',')
        .position(|c| c == name)
        .ok_or_else(|| Error::parse(path, 1, format!("no column `{name}`")))?;
    lines
        .enumerate()
        .map(|(n, l)| {
            let v = l.split(',').nth(k).unwrap_or_default();
            v.parse()
                .map_err(|_| Error::parse(path, n + 2, format!("bad number `{v}` in `{name}`")))
        })
        .collect()
}

/// Compare the files of the engine's run in `engine_dir` with LAMMPS's in `lammps_dir` (its
/// trajectory, `final_state.data` when the run stops within the tolerance window, and its
/// log's thermo rows for the statistics).
pub fn compare(case: &Case, engine_dir: &Path, lammps_dir: &Path) -> Result<CaseResult> {
    let engine = dump::read_frames(&engine_dir.join(TRAJECTORY))?;
    let lammps = dump::read_frames(&lammps_dir.join(TRAJECTORY))?;
    let mut mismatches = vec![];
    let steps = |f: &[dump::Frame]| f.iter().map(|f| f.timestep).collect::<Vec<_>>();
    if steps(&engine) != steps(&lammps) {
        mismatches.push(format!(
            "the dumps hold different steps ({} and {} frames)",
            engine.len(),
            lammps.len()
        ));
    }
    let start = case.state.step;
    let in_window = |step: u64| step.saturating_sub(start) <= case.tolerance_steps;
    let no_images = |f: &dump::Frame| f.image.clone().unwrap_or_default();
    let mut frames = vec![];
    let mut outside = 0;
    for (e, l) in engine.iter().zip(&lammps) {
        let (ei, li) = (no_images(e), no_images(l));
        let strict = in_window(e.timestep);
        let dev = compare_atoms(
            "dump",
            e.timestep,
            (e, &ei),
            (l, &li),
            strict,
            case.tolerance,
            &mut mismatches,
        );
        frames.push(dev);
        let ly = e.cell.ly;
        if e.pos.iter().any(|p| p.y < 0.0 || p.y >= ly) && case.state.cell.y_periodic {
            outside += 1;
        }
    }
    let window: Vec<Deviation> = frames
        .iter()
        .filter(|f| in_window(f.step))
        .copied()
        .collect();
    let worst = window.iter().fold(Deviation::default(), |a, f| a.max(*f));
    let final_state = if in_window(start + case.steps()) {
        let (e, ei) = data_frame(&engine_dir.join(FINAL_STATE))?;
        let (l, li) = data_frame(&lammps_dir.join(FINAL_STATE))?;
        Some(compare_atoms(
            FINAL_STATE,
            start + case.steps(),
            (&e, &ei),
            (&l, &li),
            true,
            case.tolerance,
            &mut mismatches,
        ))
    } else {
        None
    };
    let dt = case.config.integrator.dt;
    let growth: Vec<(f64, f64)> = frames
        .iter()
        .filter(|f| f.position > 1e-14 && f.position < 1e-3)
        .map(|f| ((f.step - start) as f64 * dt, f.position.ln()))
        .collect();
    let growth_rate = (growth.len() >= 5).then(|| slope(&growth));
    let statistics = match case.statistics {
        true => time_averages(case, engine_dir, lammps_dir, &engine, &lammps)?,
        false => vec![],
    };
    let native_dir = engine_dir.with_file_name(NATIVE);
    let (native_integrator, native_statistics) = match case.native {
        Some(kind) if case.statistics => {
            let frames = dump::read_frames(&native_dir.join(TRAJECTORY))?;
            if steps(&frames) != steps(&lammps) {
                mismatches.push(format!(
                    "the {kind:?} run's dump holds other steps than LAMMPS's"
                ));
            }
            let name = format!("{kind:?}").to_lowercase();
            (
                Some(name),
                time_averages(case, &native_dir, lammps_dir, &frames, &lammps)?,
            )
        }
        _ => (None, vec![]),
    };
    let final_ok =
        final_state.is_none_or(|f| f.position <= case.tolerance && f.velocity <= case.tolerance);
    let pass = worst.position <= case.tolerance
        && worst.velocity <= case.tolerance
        && final_ok
        && mismatches.is_empty()
        && statistics
            .iter()
            .chain(&native_statistics)
            .all(|s| s.agrees());
    Ok(CaseResult {
        name: case.name.clone(),
        frames,
        tolerance: case.tolerance,
        tolerance_steps: case.tolerance_steps,
        frames_compared: window.len(),
        worst,
        growth_rate,
        statistics,
        native_integrator,
        native_statistics,
        mismatches,
        final_state,
        frames_with_disks_outside: outside,
        pass,
    })
}

/// The folder of a case's run with the config's own integrator (beside `engine`).
pub const NATIVE: &str = "engine_native";

/// The time averages of delta, the kinetic energy and the contact stress over an engine run's
/// frames and time series against LAMMPS's dump and thermo output.
fn time_averages(
    case: &Case,
    engine_dir: &Path,
    lammps_dir: &Path,
    engine: &[dump::Frame],
    lammps: &[dump::Frame],
) -> Result<Vec<Statistic>> {
    let thermo = runner::thermo_rows(&lammps_dir.join("log.lammps"))?;
    let delta = |f: &[dump::Frame]| -> Vec<f64> {
        f.iter()
            .map(|f| analysis::delta(&frame_system(case, f)))
            .collect()
    };
    let ke = |f: &[dump::Frame]| -> Vec<f64> { f.iter().map(frame_kinetic_energy).collect() };
    let p_l: Vec<f64> = thermo.iter().map(|r| r.2).collect();
    let p_e = csv_column(&engine_dir.join("timeseries.csv"), "pressure_xy_contact")?;
    Ok(vec![
        Statistic {
            name: "delta",
            lammps: mean_error(&delta(lammps)),
            engine: mean_error(&delta(engine)),
        },
        Statistic {
            name: "kinetic energy",
            lammps: mean_error(&ke(lammps)),
            engine: mean_error(&ke(engine)),
        },
        Statistic {
            name: "contact P_xy",
            lammps: mean_error(&p_l),
            engine: mean_error(&p_e),
        },
    ])
}

/// Least-squares slope of (x, y) points.
pub fn slope(p: &[(f64, f64)]) -> f64 {
    let n = p.len() as f64;
    let (sx, sy) = p.iter().fold((0.0, 0.0), |a, q| (a.0 + q.0, a.1 + q.1));
    let (mx, my) = (sx / n, sy / n);
    let num: f64 = p.iter().map(|q| (q.0 - mx) * (q.1 - my)).sum();
    let den: f64 = p.iter().map(|q| (q.0 - mx).powi(2)).sum();
    num / den
}

/// Run one case end to end into `dir` (LAMMPS on one rank in `dir/lammps`, the engine in
/// `dir/engine`).
pub fn run_case(case: &Case, dir: &Path) -> Result<CaseResult> {
    run_case_on(case, dir, 1)
}

/// Run one case end to end with LAMMPS on `ranks` MPI ranks.
pub fn run_case_on(case: &Case, dir: &Path, ranks: usize) -> Result<CaseResult> {
    let folder = Folder::claim(dir, &CASE_KIND, true, Default::default())?;
    let result = case_in(case, &folder, ranks);
    folder.finish(result)
}

/// [`run_case_on`] in its claimed folder.
fn case_in(case: &Case, folder: &Folder, ranks: usize) -> Result<CaseResult> {
    let ldir = folder.child("lammps", LAMMPS_KIND.manifest)?;
    let edir = folder.child("engine", crate::run::KIND.manifest)?;
    run_lammps(case, &ldir, ranks)?;
    run_engine(case, &edir)?;
    if let (Some(kind), true) = (case.native, case.statistics) {
        let mut native = case.clone();
        native.config.integrator.kind = kind;
        native.config.integrator.rebuild = RebuildKind::Auto;
        run_engine(&native, &folder.child(NATIVE, crate::run::KIND.manifest)?)?;
    }
    compare(case, &edir, &ldir)
}

// ----------------------------------------------------------------------------- the cases

/// The default config stepped as LAMMPS steps (the cases' start).
pub fn base_config() -> Config {
    let mut c = Config::default();
    c.integrator.kind = IntegratorKind::LammpsVerlet;
    c
}

fn one_species(radius_ratio: f64) -> Vec<SpeciesConfig> {
    vec![SpeciesConfig {
        name: "disk".into(),
        radius_ratio,
        number_ratio: 1.0,
        mass: None,
    }]
}

/// Place `n` disks of species chosen by `kind_of` at random without overlap (seeded).
fn scatter(sys: &mut System, n: usize, seed: u64, kind_of: impl Fn(usize) -> usize) {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let c = sys.cell.clone();
    let mut tries = 0;
    while sys.len() < n && tries < 100_000 {
        tries += 1;
        let k = kind_of(sys.len());
        let r = sys.species[k].radius;
        let x = Vec2::new(
            rng.random::<f64>() * c.lx,
            r + rng.random::<f64>() * (c.ly - 2.0 * r),
        );
        let free =
            (0..sys.len()).all(|j| c.min_image(x - sys.pos[j]).0.norm() > r + sys.radius[j] + 0.05);
        if free {
            sys.push(k, x, Vec2::zeros());
        }
    }
}

/// A case's start: `n` disks scattered without overlap (seeded; the first `big` of the second
/// species, the rest of the first) in `cfg`'s cell, moving with its flow, every other one kicked
/// up and the others down by `kick` (so that they reach the walls or cross the sheared
/// boundary).
pub fn scattered(cfg: &Config, n: usize, big: usize, seed: u64, kick: f64) -> Result<System> {
    let mut sys = System::new(recipe::cell(cfg), recipe::species(cfg));
    scatter(&mut sys, n, seed, |i| usize::from(i < big));
    recipe::start_flow(cfg, &mut sys)?;
    for (i, v) in sys.vel.iter_mut().enumerate() {
        v.y = if i % 2 == 0 { kick } else { -kick };
    }
    Ok(sys)
}

/// Case 1: head-on and oblique binary collisions for each species pair, e = 0.8, no fluid.
pub fn case_collisions() -> Case {
    let mut cfg = base_config();
    cfg.system.boundary = BoundaryKind::Periodic;
    cfg.fluid.flow = "rest".into();
    cfg.fluid.viscosity = 0.0;
    cfg.system.box_size = [90.0, 90.0];
    let mut sys = System::new(recipe::cell(&cfg), recipe::species(&cfg));
    let mut slot = 0;
    for (a, b) in [(0, 0), (0, 1), (1, 1)] {
        for impact in [0.0, 0.6] {
            let (ra, rb) = (sys.species[a].radius, sys.species[b].radius);
            let (cx, cy) = (
                15.0 + 30.0 * (slot % 3) as f64,
                20.0 + 45.0 * (slot / 3) as f64,
            );
            sys.push(a, Vec2::new(cx, cy), Vec2::new(0.05, 0.0));
            sys.push(
                b,
                Vec2::new(cx + ra + rb + 0.2, cy + impact * (ra + rb)),
                Vec2::new(-0.05, 0.0),
            );
            slot += 1;
        }
    }
    let about = "binary collisions, every species pair, head-on and oblique";
    Case::new(
        "collisions",
        about,
        cfg,
        sys,
        2000,
        50,
        RebuildKind::EveryStep,
        1e-10,
    )
}

/// Case 2: one disk relaxing to the shear flow, crossing the sheared boundary.
pub fn case_relaxation() -> Case {
    let mut cfg = base_config();
    cfg.system.box_size = [30.0, 30.0];
    let mut sys = System::new(recipe::cell(&cfg), recipe::species(&cfg));
    sys.push(0, Vec2::new(10.0, 28.5), Vec2::new(-0.3, 0.4));
    let about = "one disk relaxing to the flow across the Lees-Edwards boundary";
    Case::new(
        "relaxation",
        about,
        cfg,
        sys,
        2000,
        50,
        RebuildKind::EveryStep,
        1e-10,
    )
}

/// Case 3: disks in contact across the Lees-Edwards boundary, through several box flips.
pub fn case_lees_edwards() -> Result<Case> {
    let mut cfg = base_config();
    cfg.species = one_species(1.0);
    cfg.system.box_size = [14.0, 14.0];
    cfg.integrator.skin = 0.5;
    cfg.fluid.shear_rate = 0.02;
    let mut sys = System::new(recipe::cell(&cfg), recipe::species(&cfg));
    // Two stacks that straddle the bottom/top boundary, plus a few disks in between.
    for (x, y) in [
        (3.0, 0.9),
        (3.5, 13.0),
        (9.0, 0.5),
        (8.2, 12.6),
        (6.0, 7.0),
        (11.5, 5.0),
    ] {
        sys.push(0, Vec2::new(x, y), Vec2::zeros());
    }
    recipe::start_flow(&cfg, &mut sys)?;
    let about = "contacts across the sheared boundary through box flips";
    let rule = RebuildKind::EveryStep;
    Ok(Case::new(
        "lees_edwards",
        about,
        cfg,
        sys,
        2000,
        50,
        rule,
        1e-10,
    ))
}

/// Case 4: the paper's dense case (c = 0.6, 1455 disks), prepared by the engine; `steps` > 200
/// compares statistics over the whole run.
pub fn case_dense(steps: u64) -> Result<Case> {
    let cfg = base_config();
    let state = recipe::prepare(&cfg)?;
    let long = steps > 200;
    let (name, every) = if long {
        ("dense_long", 100)
    } else {
        ("dense", 10)
    };
    let about = "the paper's dense case, gdot = 0.01, eta = 0.01";
    let mut c = Case::new(
        name,
        about,
        cfg,
        state,
        steps,
        every,
        RebuildKind::EveryStep,
        1e-8,
    );
    c.tolerance_steps = 200;
    c.statistics = long;
    Ok(c)
}

/// The frames of a user's config are compared to rounding over this many steps (a dense
/// system's rounding-level difference grows as exp(0.1 t): past some hundred steps the
/// trajectories part, and only the statistics can agree).
pub const CONFIG_TOLERANCE_STEPS: u64 = 200;

/// A user's config (`lanes lammps verify --config FILE`) as a case: from `state` (its prepared
/// state, or a given one), `steps` steps in the LAMMPS-compatible mode with the decks'
/// `check no` list rule; the frames of the first [`CONFIG_TOLERANCE_STEPS`] (or all, when
/// fewer) compared to 1e-8, and over a longer run the time averages of delta, the kinetic
/// energy and the contact stress within two standard errors.
pub fn config_case(name: &str, config: Config, state: System, steps: u64) -> Case {
    let native =
        (config.integrator.kind != IntegratorKind::LammpsVerlet).then_some(config.integrator.kind);
    let every = if steps <= 2000 {
        steps.clamp(1, 10)
    } else {
        steps / 200
    };
    let window = steps.min(CONFIG_TOLERANCE_STEPS);
    let about = format!("the config {name}, {} disks", state.len());
    let mut c = Case::new(
        name,
        &about,
        config,
        state,
        steps,
        every,
        RebuildKind::EveryStep,
        1e-8,
    );
    c.tolerance_steps = window;
    c.statistics = steps > window;
    c.native = native;
    c
}

/// Case 5: three species with e = 0.5, tens of disks.
pub fn case_three_species() -> Result<Case> {
    let mut cfg = base_config();
    cfg.species = vec![
        SpeciesConfig {
            name: "small".into(),
            radius_ratio: 1.0,
            number_ratio: 1.0,
            mass: None,
        },
        SpeciesConfig {
            name: "medium".into(),
            radius_ratio: 1.5,
            number_ratio: 0.5,
            mass: None,
        },
        SpeciesConfig {
            name: "big".into(),
            radius_ratio: 2.0,
            number_ratio: 0.25,
            mass: None,
        },
    ];
    cfg.contact.restitution = 0.5;
    cfg.system.box_size = [24.0, 24.0];
    cfg.system.area_fraction = 0.45;
    cfg.integrator.skin = 0.5;
    cfg.fluid.shear_rate = 0.02;
    let mut sys = System::new(recipe::cell(&cfg), recipe::species(&cfg));
    let counts = cfg.species_counts();
    let total: usize = counts.iter().sum();
    scatter(&mut sys, total, 5, |i| {
        if i < counts[2] {
            2
        } else if i < counts[2] + counts[1] {
            1
        } else {
            0
        }
    });
    recipe::start_flow(&cfg, &mut sys)?;
    let about = "three species, e = 0.5";
    let every = RebuildKind::EveryStep;
    Ok(Case::new(
        "three_species",
        about,
        cfg,
        sys,
        500,
        10,
        every,
        1e-10,
    ))
}

/// A case between reflecting walls: `flow` at gdot = 0.02 in a 30 x 30 box, `disks` disks
/// scattered from `seed` and kicked toward the walls so that reflections happen.
fn walled_case(name: &str, flow: &str, disks: usize, seed: u64, about: &str) -> Result<Case> {
    let mut cfg = base_config();
    cfg.system.boundary = BoundaryKind::Walls;
    cfg.fluid.flow = flow.into();
    cfg.fluid.shear_rate = 0.02;
    cfg.system.box_size = [30.0, 30.0];
    let sys = scattered(&cfg, disks, 3, seed, 0.3)?;
    let rule = RebuildKind::EveryStep;
    Ok(Case::new(name, about, cfg, sys, 2000, 50, rule, 1e-10))
}

/// Case 6: the channel with reflecting walls and Poiseuille flow.
pub fn case_channel() -> Result<Case> {
    let about = "reflecting walls and Poiseuille flow";
    walled_case("channel", "poiseuille", 16, 6, about)
}

/// Case 7: a sheared dense box stepped with LAMMPS's own rebuild rule on both sides (`check
/// yes` in the deck, [`RebuildKind::Lammps`] in the engine), a frame every other step: disks
/// cross the sheared boundary between builds, and both dumps show them outside the cell until
/// the next build, at the same place.
pub fn case_crossing() -> Result<Case> {
    let mut cfg = base_config();
    cfg.system.box_size = [40.0, 40.0];
    cfg.fluid.shear_rate = 0.03;
    cfg.preparation.damped_until = 10.0;
    cfg.preparation.elastic_until = 20.0;
    let state = recipe::prepare(&cfg)?;
    let about =
        "dense shear with LAMMPS's check-yes rebuilds: disks outside the cell between builds";
    let rule = RebuildKind::Lammps;
    Ok(Case::new("crossing", about, cfg, state, 400, 2, rule, 1e-9))
}

/// Case 8: the Hertz law with Tsuji's damping (`contact.law = "hertz"`, e = 0.7): binary
/// collisions of every species pair and a sheared dense box of two species.
pub fn case_hertz() -> Result<Case> {
    let mut cfg = base_config();
    cfg.contact.law = "hertz".into();
    cfg.contact.restitution = 0.7;
    cfg.system.box_size = [30.0, 30.0];
    cfg.system.area_fraction = 0.5;
    cfg.integrator.skin = 0.5;
    cfg.fluid.shear_rate = 0.02;
    let mut sys = System::new(recipe::cell(&cfg), recipe::species(&cfg));
    let counts = cfg.species_counts();
    let total: usize = counts.iter().sum();
    scatter(&mut sys, total, 8, |i| usize::from(i < counts[1]));
    recipe::start_flow(&cfg, &mut sys)?;
    // Random kicks, so that disks collide at once.
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(8);
    for v in &mut sys.vel {
        *v += Vec2::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5) * 0.4;
    }
    let about = "Hertz contacts with Tsuji damping, e = 0.7, sheared";
    let rule = RebuildKind::EveryStep;
    Ok(Case::new("hertz", about, cfg, sys, 1000, 20, rule, 1e-10))
}

/// Case 9: Couette flow between walls moving with the fluid (`fluid.flow = "couette"`), disks
/// kicked toward the walls.
pub fn case_couette() -> Result<Case> {
    walled_case(
        "couette",
        "couette",
        20,
        9,
        "Couette flow between moving walls",
    )
}

/// A case's builder.
type CaseBuilder = fn() -> Result<Case>;

/// The built-in cases, by name (the flows' own cases follow them: [`names`]).
const BUILT_IN: [(&str, CaseBuilder); 10] = [
    ("collisions", || Ok(case_collisions())),
    ("relaxation", || Ok(case_relaxation())),
    ("lees_edwards", case_lees_edwards),
    ("dense", || case_dense(200)),
    ("three_species", case_three_species),
    ("channel", case_channel),
    ("crossing", case_crossing),
    ("hertz", case_hertz),
    ("couette", case_couette),
    ("dense_long", || case_dense(20000)),
];

/// A flow's own case ([`crate::flow::VerifyCase`]), named after the flow.
fn flow_case(name: &'static str, c: &crate::flow::VerifyCase) -> Result<Case> {
    let mut cfg = base_config();
    cfg.fluid.flow = name.into();
    let table: toml::Table = toml::from_str(c.table)
        .map_err(|e| Error::config(&format!("fluid.{name}"), "", e.to_string()))?;
    cfg.fluid
        .tables
        .insert(name.into(), toml::Value::Table(table));
    cfg.system.box_size = [c.box_side, c.box_side];
    cfg.integrator.skin = c.skin;
    let sys = scattered(&cfg, c.disks, c.big, c.seed, c.kick)?;
    let rule = RebuildKind::EveryStep;
    let (steps, every, tol) = (c.steps, c.every, c.tolerance);
    Ok(Case::new(name, c.about, cfg, sys, steps, every, rule, tol))
}

/// Every case's name: the built-in ones, then those the registry's flows bring (each named
/// after its flow).
fn case_names() -> Vec<&'static str> {
    let flows = (crate::flow::REGISTRY.iter()).filter(|e| e.lammps_case.is_some());
    (BUILT_IN.iter().map(|c| c.0))
        .chain(flows.map(|e| e.name))
        .collect()
}

/// All case names (`lanes lammps verify all` runs them in this order).
pub fn names() -> Vec<&'static str> {
    case_names()
}

/// Build a case by name.
pub fn case(name: &str) -> Result<Case> {
    if let Some((_, build)) = BUILT_IN.iter().find(|c| c.0 == name) {
        return build();
    }
    let flow = crate::flow::lookup(name).and_then(|e| e.lammps_case.as_ref().map(|c| (e.name, c)));
    match flow {
        Some((name, c)) => flow_case(name, c),
        None => Err(Error::config(
            "CASE",
            name,
            format!("must be one of {} or all", names().join(", ")),
        )),
    }
}

/// One row of the Gear-vs-LAMMPS study: at time step `dt`, the largest position and velocity
/// difference between the engine's Gear run and LAMMPS's velocity Verlet at the same time T.
#[derive(Debug, Clone, Copy)]
pub struct OrderRow {
    pub dt: f64,
    pub position: f64,
    pub velocity: f64,
}

/// Run `case` to the same final time with LAMMPS (velocity Verlet) and with the engine's Gear
/// integrator at each of `dts`; the differences and their convergence order show what the
/// integrator choice costs.
pub fn gear_vs_lammps(case: &Case, dts: &[f64], dir: &Path) -> Result<Vec<OrderRow>> {
    let folder = Folder::claim(dir, &CASE_KIND, true, Default::default())?;
    let result = gear_in(case, dts, &folder);
    folder.finish(result)
}

/// [`gear_vs_lammps`] in its claimed folder.
fn gear_in(case: &Case, dts: &[f64], folder: &Folder) -> Result<Vec<OrderRow>> {
    let t_end = case.steps() as f64 * case.config.integrator.dt;
    let mut rows = vec![];
    for (k, &dt) in dts.iter().enumerate() {
        let mut c = case.clone();
        c.config.integrator.dt = dt;
        c.config.run.steps = (t_end / dt).round() as u64;
        c.config.output.trajectory_every = c.steps();
        c.config.output.sample_every = c.steps();
        let ldir = folder.child(&format!("dt{k}"), LAMMPS_KIND.manifest)?;
        run_lammps(&c, &ldir, 1)?;
        let lf = dump::read_frames(&ldir.join(TRAJECTORY))?
            .pop()
            .ok_or_else(|| Error::parse(ldir.join(TRAJECTORY), 0, "no frame"))?;
        let (mut sys, mut d, mut g) = c.stepper(IntegratorKind::Gear)?;
        for _ in 0..c.steps() {
            g.step(&mut sys, &mut d);
        }
        let vel = lf.vel.unwrap_or_default();
        let mut row = OrderRow {
            dt,
            position: 0.0,
            velocity: 0.0,
        };
        for (i, (x, v, _)) in sys.by_id().wrapped_states().enumerate() {
            row.position = row.position.max(sys.cell.min_image(lf.pos[i] - x).0.amax());
            row.velocity = row.velocity.max((vel[i] - v).amax());
        }
        rows.push(row);
    }
    Ok(rows)
}

/// Convergence orders log2(e(dt_k)/e(dt_{k+1})) for halving time steps.
pub fn orders(rows: &[OrderRow]) -> Vec<f64> {
    rows.windows(2)
        .map(|w| (w[0].position / w[1].position).ln() / (w[0].dt / w[1].dt).ln())
        .collect()
}
