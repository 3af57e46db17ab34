//! Cross-verification: the same model and initial state run by LAMMPS (exported deck) and by
//! the engine's LAMMPS-compatible stepper; every dumped frame compared (positions under the
//! minimum image of the sheared cell, velocities, kinetic energy), plus time averages.

use super::deck::{self, DeckOptions, Segment};
use super::runner;
use crate::analysis;
use crate::boundary::Vec2;
use crate::config::{BoundaryKind, Config, FlowKind, IntegratorKind, SpeciesConfig};
use crate::error::{Error, Result};
use crate::integrate::{self, Integrator};
use crate::io::dump;
use crate::simulation::{self, Stage};
use crate::system::System;
use rand::{RngExt, SeedableRng};
use std::path::Path;

/// One verification case.
#[derive(Debug, Clone)]
pub struct Case {
    pub name: &'static str,
    pub about: &'static str,
    pub config: Config,
    pub state: System,
    pub fluid: bool,
    pub steps: u64,
    pub dump_every: u64,
    /// Absolute tolerance on positions and velocities...
    pub tolerance: f64,
    /// ...over the frames up to this step.
    pub tolerance_steps: u64,
    /// Compare time averages (delta, kinetic energy, shear stress) over the whole run.
    pub statistics: bool,
}

/// Largest deviations of one frame.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Deviation {
    pub step: u64,
    pub position: f64,
    pub velocity: f64,
    pub kinetic_energy: f64,
}

/// Mean and standard error (10 blocks) of a series.
#[derive(Debug, Clone, Copy, PartialEq)]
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
#[derive(Debug, Clone)]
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
#[derive(Debug, Clone)]
pub struct CaseResult {
    pub name: &'static str,
    pub frames: Vec<Deviation>,
    pub tolerance: f64,
    pub tolerance_steps: u64,
    /// Largest deviations within the tolerance window.
    pub worst: Deviation,
    /// Exponential growth rate of the position deviation (per unit time), where it is measurable.
    pub growth_rate: Option<f64>,
    pub statistics: Vec<Statistic>,
    pub pass: bool,
}

impl CaseResult {
    /// One line for the report.
    pub fn line(&self) -> String {
        let mut s = format!(
            "{:<14} {} dx {:.2e} dv {:.2e} dKE {:.2e} over steps 0..{} (tolerance {:.0e})",
            self.name,
            if self.pass { "PASS" } else { "FAIL" },
            self.worst.position,
            self.worst.velocity,
            self.worst.kinetic_energy,
            self.tolerance_steps,
            self.tolerance
        );
        if let Some(g) = self.growth_rate {
            s.push_str(&format!("; deviation grows as exp({g:.3} t)"));
        }
        for st in &self.statistics {
            s.push_str(&format!(
                "; <{}> LAMMPS {:.6e}+-{:.1e} engine {:.6e}+-{:.1e}{}",
                st.name,
                st.lammps.mean,
                st.lammps.error,
                st.engine.mean,
                st.engine.error,
                if st.agrees() { "" } else { " (DISAGREE)" }
            ));
        }
        s
    }
}

/// A frame of the engine's run.
#[derive(Debug, Clone)]
pub struct EngineFrame {
    pub step: u64,
    pub pos: Vec<Vec2>,
    pub vel: Vec<Vec2>,
    pub kinetic_energy: f64,
    pub delta: f64,
    pub pressure_xy: f64,
}

impl Case {
    /// The case's initial state with its dynamics and a set-up integrator of `kind`.
    pub fn stepper(
        &self,
        kind: IntegratorKind,
    ) -> (System, integrate::Dynamics, Box<dyn Integrator>) {
        let mut cfg = self.config.clone();
        cfg.integrator.kind = kind;
        let mut sys = self.state.clone();
        let stage = Stage {
            restitution: cfg.contact.restitution,
            fluid: self.fluid,
            steps: self.steps,
        };
        let mut d = simulation::dynamics(&cfg, &mut sys, stage);
        let mut integ = integrate::from_kind(kind);
        integ.setup(&mut sys, &mut d);
        (sys, d, integ)
    }
}

/// The engine's run of a case (LAMMPS-compatible stepping), frames every `dump_every` steps.
pub fn engine_frames(case: &Case) -> Vec<EngineFrame> {
    let (mut sys, mut d, mut integ) = case.stepper(IntegratorKind::LammpsVerlet);
    // The engine wraps at its list builds, LAMMPS (`check no`) at every step, in the cell of
    // that step's forces: the frames are compared wrapped in that cell.
    let frame = |sys: &System, d: &integrate::Dynamics| {
        let cell = d.schedule.forces_cell(&sys.cell);
        let (pos, vel) = sys.wrapped_states_in(&cell).map(|(x, v, _)| (x, v)).unzip();
        EngineFrame {
            step: sys.step,
            pos,
            vel,
            // The velocity of a disk's image in the cell does not depend on the tilt.
            kinetic_energy: analysis::kinetic_energy(sys),
            delta: analysis::delta(sys),
            pressure_xy: d.forces.stats.virial[1] / sys.cell.area(),
        }
    };
    let mut frames = vec![frame(&sys, &d)];
    for k in 1..=case.steps {
        integ.step(&mut sys, &mut d);
        if k % case.dump_every == 0 {
            frames.push(frame(&sys, &d));
        }
    }
    frames
}

/// Write the case's data file and deck into `dir` and run LAMMPS. Returns (dump path, log path).
pub fn lammps_run(
    case: &Case,
    dir: &Path,
    ranks: usize,
) -> Result<(std::path::PathBuf, std::path::PathBuf)> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let opts = DeckOptions {
        title: format!("verification case {}: {}", case.name, case.about),
        data_file: "state.data".into(),
        dump_file: "lammps.lammpstrj".into(),
        thermo_every: case.dump_every,
        check: false,
        skin: case.config.integrator.skin,
    };
    let seg = Segment {
        name: case.name.into(),
        stage: Stage {
            restitution: case.config.contact.restitution,
            fluid: case.fluid,
            steps: case.steps,
        },
        dt: case.config.integrator.dt,
        start_flow: false,
        dump_every: case.dump_every,
    };
    let text = deck::deck(&case.config, &case.state, &[seg], &opts);
    crate::io::write_atomic(
        &dir.join("state.data"),
        deck::data_file(&case.state).as_bytes(),
    )?;
    crate::io::write_atomic(&dir.join("in.lanes"), text.as_bytes())?;
    let log = runner::run_deck(dir, "in.lanes", ranks)?;
    Ok((dir.join("lammps.lammpstrj"), log))
}

/// Compare LAMMPS's dump (read through chemfiles) and thermo log with the engine's frames.
pub fn compare(
    case: &Case,
    dump_path: &Path,
    log: &Path,
    engine: &[EngineFrame],
) -> Result<CaseResult> {
    let n = dump::frame_count_chemfiles(dump_path)?;
    if n != engine.len() {
        return Err(Error::Verification(format!(
            "{}: LAMMPS wrote {n} frames, the engine {}",
            case.name,
            engine.len()
        )));
    }
    let thermo = runner::thermo_rows(log)?;
    let mut frames = vec![];
    let mut lammps_delta = vec![];
    let masses = &case.state.mass;
    for (k, ef) in engine.iter().enumerate() {
        let lf = dump::read_frame_chemfiles(dump_path, k)?;
        let mut dev = Deviation {
            step: ef.step,
            ..Default::default()
        };
        let vel = lf
            .vel
            .as_ref()
            .ok_or_else(|| Error::parse(dump_path, 0, "LAMMPS dump has no velocities"))?;
        let mut cell = lf.cell.clone();
        cell.y_periodic = case.state.cell.y_periodic;
        let mut ke = 0.0;
        for i in 0..ef.pos.len() {
            let (d, _) = cell.min_image(lf.pos[i] - ef.pos[i]);
            dev.position = dev.position.max(d.amax());
            dev.velocity = dev.velocity.max((vel[i] - ef.vel[i]).amax());
            ke += 0.5 * masses[i] * vel[i].norm_squared();
        }
        dev.kinetic_energy = (ke - ef.kinetic_energy).abs();
        frames.push(dev);
        if case.statistics {
            let mut sys = case.state.clone();
            sys.cell = cell;
            sys.pos = lf.pos.clone();
            lammps_delta.push(analysis::delta(&sys));
        }
    }
    let window: Vec<&Deviation> = frames
        .iter()
        .filter(|f| f.step <= case.tolerance_steps)
        .collect();
    let worst = window.iter().fold(Deviation::default(), |a, f| Deviation {
        step: if f.position > a.position {
            f.step
        } else {
            a.step
        },
        position: a.position.max(f.position),
        velocity: a.velocity.max(f.velocity),
        kinetic_energy: a.kinetic_energy.max(f.kinetic_energy),
    });
    let dt = case.config.integrator.dt;
    let growth: Vec<(f64, f64)> = frames
        .iter()
        .filter(|f| f.position > 1e-14 && f.position < 1e-3)
        .map(|f| (f.step as f64 * dt, f.position.ln()))
        .collect();
    let growth_rate = (growth.len() >= 5).then(|| slope(&growth));
    let mut statistics = vec![];
    if case.statistics {
        let ke_l: Vec<f64> = thermo.iter().map(|r| r.1).collect();
        let p_l: Vec<f64> = thermo.iter().map(|r| r.2).collect();
        let ke_e: Vec<f64> = engine.iter().map(|f| f.kinetic_energy).collect();
        let p_e: Vec<f64> = engine.iter().map(|f| f.pressure_xy).collect();
        let de: Vec<f64> = engine.iter().map(|f| f.delta).collect();
        statistics.push(Statistic {
            name: "delta",
            lammps: mean_error(&lammps_delta),
            engine: mean_error(&de),
        });
        statistics.push(Statistic {
            name: "kinetic energy",
            lammps: mean_error(&ke_l),
            engine: mean_error(&ke_e),
        });
        statistics.push(Statistic {
            name: "contact P_xy",
            lammps: mean_error(&p_l),
            engine: mean_error(&p_e),
        });
    }
    let pass = worst.position <= case.tolerance
        && worst.velocity <= case.tolerance
        && statistics.iter().all(|s| s.agrees());
    Ok(CaseResult {
        name: case.name,
        frames,
        tolerance: case.tolerance,
        tolerance_steps: case.tolerance_steps,
        worst,
        growth_rate,
        statistics,
        pass,
    })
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

/// Run one case end to end into `dir` (LAMMPS on one rank).
pub fn run_case(case: &Case, dir: &Path) -> Result<CaseResult> {
    Ok(run_case_on(case, dir, 1)?.0)
}

/// Run one case end to end with LAMMPS on `ranks` MPI ranks; also returns LAMMPS's dump.
pub fn run_case_on(
    case: &Case,
    dir: &Path,
    ranks: usize,
) -> Result<(CaseResult, std::path::PathBuf)> {
    let (dump_path, log) = lammps_run(case, dir, ranks)?;
    let engine = engine_frames(case);
    Ok((compare(case, &dump_path, &log, &engine)?, dump_path))
}

// ----------------------------------------------------------------------------- the cases

fn base_config() -> Config {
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

/// Case 1: head-on and oblique binary collisions for each species pair, e = 0.8, no fluid.
pub fn case_collisions() -> Case {
    let mut cfg = base_config();
    cfg.system.boundary = BoundaryKind::Periodic;
    cfg.fluid.flow = FlowKind::Rest;
    cfg.system.box_size = [90.0, 90.0];
    let mut sys = System::new(System::cell_of(&cfg), System::species_of(&cfg));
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
    Case {
        name: "collisions",
        about: "binary collisions, every species pair, head-on and oblique",
        config: cfg,
        state: sys,
        fluid: false,
        steps: 2000,
        dump_every: 50,
        tolerance: 1e-10,
        tolerance_steps: 2000,
        statistics: false,
    }
}

/// Case 2: one disk relaxing to the shear flow, crossing the sheared boundary.
pub fn case_relaxation() -> Case {
    let mut cfg = base_config();
    cfg.system.box_size = [30.0, 30.0];
    let mut sys = System::new(System::cell_of(&cfg), System::species_of(&cfg));
    sys.push(0, Vec2::new(10.0, 28.5), Vec2::new(-0.3, 0.4));
    Case {
        name: "relaxation",
        about: "one disk relaxing to the flow across the Lees-Edwards boundary",
        config: cfg,
        state: sys,
        fluid: true,
        steps: 2000,
        dump_every: 50,
        tolerance: 1e-10,
        tolerance_steps: 2000,
        statistics: false,
    }
}

/// Case 3: disks in contact across the Lees-Edwards boundary, through several box flips.
pub fn case_lees_edwards() -> Case {
    let mut cfg = base_config();
    cfg.species = one_species(1.0);
    cfg.system.box_size = [14.0, 14.0];
    cfg.integrator.skin = 0.5;
    cfg.fluid.shear_rate = 0.02;
    let mut sys = System::new(System::cell_of(&cfg), System::species_of(&cfg));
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
    simulation::start_flow(&cfg, &mut sys);
    Case {
        name: "lees_edwards",
        about: "contacts across the sheared boundary through box flips",
        config: cfg,
        state: sys,
        fluid: true,
        steps: 2000,
        dump_every: 50,
        tolerance: 1e-10,
        tolerance_steps: 2000,
        statistics: false,
    }
}

/// Case 4: the paper's dense case (c = 0.6, 1455 disks), prepared by the engine.
pub fn case_dense(steps: u64) -> Result<Case> {
    let cfg = base_config();
    let state = simulation::prepare(&cfg)?;
    let long = steps > 200;
    Ok(Case {
        name: if long { "dense_long" } else { "dense" },
        about: "the paper's dense case, gdot = 0.01, eta = 0.01",
        config: cfg,
        state,
        fluid: true,
        steps,
        dump_every: if long { 100 } else { 10 },
        tolerance: 1e-8,
        tolerance_steps: 200,
        statistics: long,
    })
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
    let mut sys = System::new(System::cell_of(&cfg), System::species_of(&cfg));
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
    simulation::start_flow(&cfg, &mut sys);
    Ok(Case {
        name: "three_species",
        about: "three species, e = 0.5",
        config: cfg,
        state: sys,
        fluid: true,
        steps: 500,
        dump_every: 10,
        tolerance: 1e-10,
        tolerance_steps: 500,
        statistics: false,
    })
}

/// Case 6: the channel with reflecting walls and Poiseuille flow.
pub fn case_channel() -> Case {
    let mut cfg = base_config();
    cfg.system.boundary = BoundaryKind::Walls;
    cfg.fluid.flow = FlowKind::Poiseuille;
    cfg.fluid.shear_rate = 0.02;
    cfg.system.box_size = [30.0, 30.0];
    let mut sys = System::new(System::cell_of(&cfg), System::species_of(&cfg));
    scatter(&mut sys, 16, 6, |i| usize::from(i < 3));
    simulation::start_flow(&cfg, &mut sys);
    // Kick some disks toward the walls so that reflections happen.
    for (i, v) in sys.vel.iter_mut().enumerate() {
        v.y = if i % 2 == 0 { 0.3 } else { -0.3 };
    }
    Case {
        name: "channel",
        about: "reflecting walls and Poiseuille flow",
        config: cfg,
        state: sys,
        fluid: true,
        steps: 2000,
        dump_every: 50,
        tolerance: 1e-10,
        tolerance_steps: 2000,
        statistics: false,
    }
}

/// All case names.
pub const CASES: [&str; 7] = [
    "collisions",
    "relaxation",
    "lees_edwards",
    "dense",
    "three_species",
    "channel",
    "dense_long",
];

/// Build a case by name.
pub fn case(name: &str) -> Result<Case> {
    match name {
        "collisions" => Ok(case_collisions()),
        "relaxation" => Ok(case_relaxation()),
        "lees_edwards" => Ok(case_lees_edwards()),
        "dense" => case_dense(200),
        "dense_long" => case_dense(20000),
        "three_species" => case_three_species(),
        "channel" => Ok(case_channel()),
        other => Err(Error::config(
            "CASE",
            other,
            format!("must be one of {} or all", CASES.join(", ")),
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
    let t_end = case.steps as f64 * case.config.integrator.dt;
    let mut rows = vec![];
    for (k, &dt) in dts.iter().enumerate() {
        let mut c = case.clone();
        c.config.integrator.dt = dt;
        c.steps = (t_end / dt).round() as u64;
        c.dump_every = c.steps;
        let (dump_path, _) = lammps_run(&c, &dir.join(format!("dt{k}")), 1)?;
        let n = dump::frame_count_chemfiles(&dump_path)?;
        let lf = dump::read_frame_chemfiles(&dump_path, n - 1)?;
        let (mut sys, mut d, mut g) = c.stepper(IntegratorKind::Gear);
        for _ in 0..c.steps {
            g.step(&mut sys, &mut d);
        }
        let vel = lf.vel.unwrap_or_default();
        let mut row = OrderRow {
            dt,
            position: 0.0,
            velocity: 0.0,
        };
        for (i, (x, v, _)) in sys.wrapped_states().enumerate() {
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
