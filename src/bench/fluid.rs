//! `lanes bench --fluid`: the cost of the solved fluid. (1) One coupled step of the paper's
//! Navier-Stokes channel (`configs/ns_channel.toml`, 80 x 40, c = 0.6) against a particle-only
//! step of the same disks with the drag toward the fixed parabola (`fluid.flow = "poiseuille"`,
//! the same eta and centre velocity), in rounds that time both back to back, and the same for
//! the filtered coupling ([`COUPLINGS`]: at W = 80/11 on the default grid and on the grid of
//! half its spacing; the undisturbed one is refused for the channel's disks); (2) the solver
//! alone (no disks) on grids from 80 x 40 to 1024 x 512 cells of the same box, with the time per
//! cell and per cell and log2(cells), with the viscosity explicit (the default there: one
//! Poisson solve a step) and by Crank-Nicolson (two Helmholtz solves more): an FFT solver's cost
//! grows as N log N; (3) a step of the Lees-Edwards fluid (`ns_lees_edwards`) against one of
//! the periodic fluid (`ns_periodic`) on the same grid ([`SHEARED_GRIDS`] of the default
//! config's 100 x 100 box, no disks), in rounds that time both back to back.

use super::{median, stolen_cpu_seconds, stolen_since};
use crate::config::{Config, NS_CHANNEL};
use crate::error::Result;
use crate::recipe;
use crate::system::System;
use serde::Serialize;

/// The grids of the solver's scaling (columns x rows of the 80 x 40 box).
pub const GRIDS: [[usize; 2]; 5] = [[80, 40], [160, 80], [320, 160], [640, 320], [1024, 512]];

/// The grids of the Lees-Edwards fluid's rows: the default config's (its spacing about the
/// largest radius) and spacings 1 and 0.5.
pub const SHEARED_GRIDS: [f64; 3] = [100.0 / 29.0, 1.0, 0.5];

/// The Lees-Edwards fluid against the periodic fluid on one grid.
#[derive(Debug, Clone, Serialize)]
pub struct ShearedRow {
    pub nx: usize,
    pub ny: usize,
    pub steps: u64,
    /// Seconds per step, the best of the rounds.
    pub sheared_step_seconds: f64,
    pub periodic_step_seconds: f64,
    /// The median over the rounds of the round's Lees-Edwards / periodic ratio.
    pub cost: f64,
}

/// The other couplings the benchmark times against the particle-only step: (name, its keys).
pub const COUPLINGS: [(&str, &[&str]); 2] = [
    (
        "filtered W = 80/11, 22 x 11",
        &[
            "fluid.coupling=\"filtered\"",
            "fluid.filter_width=7.2727272727272725",
        ],
    ),
    (
        "filtered W = 80/11, 44 x 22",
        &[
            "fluid.coupling=\"filtered\"",
            "fluid.filter_width=7.2727272727272725",
            "fluid.grid_spacing=1.8181818181818181",
        ],
    ),
];

/// One of [`COUPLINGS`] timed.
#[derive(Debug, Clone, Serialize)]
pub struct CouplingRow {
    pub name: String,
    /// Seconds per step, the best of the rounds.
    pub step_seconds: f64,
    /// The median over the rounds of the round's coupled / particle-only ratio.
    pub cost: f64,
}

/// What `lanes bench --fluid` measures.
#[derive(Debug, Clone, Serialize)]
pub struct FluidBench {
    pub disks: usize,
    pub grid: [usize; 2],
    pub steps: u64,
    pub repeat: usize,
    /// Seconds per step, the best of the rounds.
    pub coupled_step_seconds: f64,
    pub particle_step_seconds: f64,
    /// The median over the rounds of the round's coupled / particle-only ratio.
    pub coupled_cost: f64,
    pub couplings: Vec<CouplingRow>,
    pub scaling: Vec<GridRow>,
    pub sheared: Vec<ShearedRow>,
    pub stolen_seconds: Option<f64>,
}

/// The solver alone on one grid.
#[derive(Debug, Clone, Serialize)]
pub struct GridRow {
    pub nx: usize,
    pub ny: usize,
    pub steps: u64,
    /// Seconds per fluid step (best of the rounds).
    pub step_seconds: f64,
    /// Nanoseconds per cell and step.
    pub ns_per_cell: f64,
    /// Nanoseconds per cell, step and log2(cells).
    pub ns_per_cell_log: f64,
    /// The same three with the viscosity by Crank-Nicolson (the default there is explicit).
    pub crank_nicolson_step_seconds: f64,
    pub crank_nicolson_ns_per_cell: f64,
    pub crank_nicolson_ns_per_cell_log: f64,
}

/// The shortest of the rounds' times.
fn fastest(v: impl IntoIterator<Item = f64>) -> f64 {
    v.into_iter().fold(f64::INFINITY, f64::min)
}

/// The channel config with `overrides` (`--set` syntax).
fn channel(overrides: &[&str]) -> Result<Config> {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Config::from_toml_str(NS_CHANNEL, "configs/ns_channel.toml", &o)
}

/// Seconds per step of `steps` production steps of `cfg` from `state`: runs from the same state
/// repeated back to back until they span `span` seconds (at most [`super::SPAN_MAX_RUNS`]; one
/// run for `span` 0), their total time over their steps (a run of the channel's 2 000 steps
/// takes 15-30 ms, as exposed to the host's moments as the standard bench's single runs were).
fn time_steps(cfg: &Config, state: &System, steps: u64, span: f64) -> f64 {
    let (mut secs, mut runs) = (0.0, 0u32);
    while runs == 0 || (secs < span && runs < super::SPAN_MAX_RUNS) {
        secs += super::timed_run(cfg, state, cfg.integrator.kind, steps).0;
        runs += 1;
    }
    secs / (steps as f64 * runs as f64)
}

/// The whole fluid benchmark: `steps` steps a run, `repeat` rounds, each time over runs spanning
/// `span` seconds ([`super::ENGINE_SPAN_SECONDS`] for `lanes bench --fluid`; 0: one run).
pub fn run(steps: u64, repeat: usize, span: f64) -> Result<FluidBench> {
    let repeat = repeat.max(1);
    let coupled = channel(&[])?;
    let state = recipe::prepare(&coupled)?;
    // The same disks dragged toward the fixed parabola of the pure fluid's centre velocity
    // (configs/ns_channel_fixed.toml: gdot(L/4) L / 2 = u_c).
    let mut fixed = coupled.clone();
    fixed.fluid.flow = "poiseuille".into();
    fixed.fluid.reynolds = None;
    fixed.validate()?;
    let others: Vec<Config> = (COUPLINGS.iter())
        .map(|(_, keys)| channel(keys))
        .collect::<Result<_>>()?;
    let stolen = stolen_cpu_seconds();
    let mut rounds = vec![];
    let mut other_rounds = vec![vec![]; others.len()];
    for _ in 0..repeat {
        let c = time_steps(&coupled, &state, steps, span);
        let p = time_steps(&fixed, &state, steps, span);
        rounds.push((c, p));
        for (k, cfg) in others.iter().enumerate() {
            other_rounds[k].push((time_steps(cfg, &state, steps, span), p));
        }
    }
    let couplings = (COUPLINGS.iter().zip(&other_rounds))
        .map(|((name, _), r)| CouplingRow {
            name: name.to_string(),
            step_seconds: fastest(r.iter().map(|r| r.0)),
            cost: median(r.iter().map(|r| r.0 / r.1)),
        })
        .collect();
    let mut scaling = vec![];
    let mut times = vec![vec![]; GRIDS.len()];
    let mut times_cn = vec![vec![]; GRIDS.len()];
    let fluid_steps = |nx: usize| (steps * 80 / nx as u64).max(20);
    for _ in 0..repeat {
        for (k, &[nx, _]) in GRIDS.iter().enumerate() {
            let h = coupled.system.box_size[0] / nx as f64;
            // No disks; a dense fluid (Re 1e5: rho 1000 times the channel's) so that the point-force limit, checked for the species
            // whatever their number, allows the finest grid (the cost does not depend on it).
            let spacing = format!("fluid.grid_spacing={h}");
            // The solver alone: no disks, so no coupling's correction to measure.
            let keys = [
                "system.area_fraction=0.0",
                "fluid.reynolds=1.0e5",
                "fluid.coupling=\"uncorrected\"",
                &spacing,
            ];
            let cfg = channel(&keys)?;
            let empty = recipe::prepare(&cfg)?;
            times[k].push(time_steps(&cfg, &empty, fluid_steps(nx), span));
            let mut cn = cfg.clone();
            cn.fluid.viscous_scheme = Some(crate::fluid::ViscousScheme::CrankNicolson);
            times_cn[k].push(time_steps(&cn, &empty, fluid_steps(nx), span));
        }
    }
    for (k, &[nx, ny]) in GRIDS.iter().enumerate() {
        let (t, t_cn) = (
            fastest(times[k].iter().copied()),
            fastest(times_cn[k].iter().copied()),
        );
        let cells = (nx * ny) as f64;
        // Nanoseconds per cell, and per cell and log2(cells), of a step of t seconds.
        let per_cell = |t: f64| (t / cells * 1e9, t / (cells * cells.log2()) * 1e9);
        let ((ns_per_cell, ns_per_cell_log), (cn_per_cell, cn_per_cell_log)) =
            (per_cell(t), per_cell(t_cn));
        scaling.push(GridRow {
            nx,
            ny,
            steps: fluid_steps(nx),
            step_seconds: t,
            ns_per_cell,
            ns_per_cell_log,
            crank_nicolson_step_seconds: t_cn,
            crank_nicolson_ns_per_cell: cn_per_cell,
            crank_nicolson_ns_per_cell_log: cn_per_cell_log,
        });
    }
    let sheared = sheared_rows(steps, repeat, span)?;
    let flow = recipe::flow(&coupled, &state.cell)?;
    let grid = (flow.fluid()).map_or([0, 0], |f| [f.grid().params.nx, f.grid().params.ny]);
    Ok(FluidBench {
        disks: state.len(),
        grid,
        steps,
        repeat,
        coupled_step_seconds: fastest(rounds.iter().map(|r| r.0)),
        particle_step_seconds: fastest(rounds.iter().map(|r| r.1)),
        coupled_cost: median(rounds.iter().map(|r| r.0 / r.1)),
        couplings,
        scaling,
        sheared,
        stolen_seconds: stolen_since(stolen),
    })
}

/// The rows of [`SHEARED_GRIDS`]: the pure fluid (no disks, fluid density 2.5, which the drag
/// limit of the default species allows on the finest grid; the default's
/// eta = 0.01 and gdot = 0.01) under Lees-Edwards and in the periodic box.
fn sheared_rows(steps: u64, repeat: usize, span: f64) -> Result<Vec<ShearedRow>> {
    let config = |flow: &str, boundary: &str, h: f64| {
        let keys = [
            format!("fluid.flow=\"{flow}\""),
            format!("system.boundary=\"{boundary}\""),
            "system.area_fraction=0.0".into(),
            "fluid.density=2.5".into(),
            format!("fluid.grid_spacing={h}"),
        ];
        Config::from_toml_str(crate::config::DEFAULT_TOML, "default", &keys)
    };
    let mut rows = vec![];
    for h in SHEARED_GRIDS {
        let (le, periodic) = (
            config("ns_lees_edwards", "lees_edwards", h)?,
            config("ns_periodic", "periodic", h)?,
        );
        let (s_le, s_p) = (recipe::prepare(&le)?, recipe::prepare(&periodic)?);
        let n = (le.system.box_size[0] / h).round() as usize;
        let fluid_steps = (steps * 30 / n as u64).max(20);
        let mut rounds = vec![];
        for _ in 0..repeat {
            rounds.push((
                time_steps(&le, &s_le, fluid_steps, span),
                time_steps(&periodic, &s_p, fluid_steps, span),
            ));
        }
        rows.push(ShearedRow {
            nx: n,
            ny: n,
            steps: fluid_steps,
            sheared_step_seconds: fastest(rounds.iter().map(|r| r.0)),
            periodic_step_seconds: fastest(rounds.iter().map(|r| r.1)),
            cost: median(rounds.iter().map(|r| r.0 / r.1)),
        });
    }
    Ok(rows)
}
