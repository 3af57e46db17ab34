//! From a config to the engine's components: the species table and the cell, the random start,
//! the flow (from [`crate::flow::REGISTRY`]), the contact law, the force field and the clock of
//! each stage, the integrator, and the paper's preparation. The one module where the config
//! meets the core: everything below it takes plain values.

use crate::boundary::{Cell, Vec2};
use crate::config::Config;
use crate::error::{Error, Result};
use crate::flow::{self, Flow, FlowParams};
use crate::integrate::{self, Dynamics, Integrator, TiltSchedule};
use crate::model::contact::{hertz, linear};
use crate::model::{ContactModel, Contacts, Drag, ForceField, ForceTerm};
use crate::neighbor::{RebuildRule, VerletList};
use crate::observe::{Health, Trigger};
use crate::params::Tuning;
use crate::simulation::Simulation;
use crate::system::{Species, System};

/// The species table of a config (radii scaled to a number-mean radius of 1).
pub fn species(config: &Config) -> Vec<Species> {
    let radii = config.scaled_radii();
    let masses = config.masses();
    config
        .species
        .iter()
        .zip(radii.iter().zip(&masses))
        .map(|(s, (&radius, &mass))| Species {
            name: s.name.clone(),
            radius,
            mass,
        })
        .collect()
}

/// The cell of a config, with tilt 0.
pub fn cell(config: &Config) -> Cell {
    let [lx, ly] = config.system.box_size;
    Cell::new(config.system.boundary, lx, ly)
}

/// The paper's initial state for a config: its disk counts at uniformly random positions from
/// the config's seed (overlaps allowed), at rest.
pub fn random_state(config: &Config) -> System {
    System::random(
        cell(config),
        species(config),
        &config.species_counts(),
        config.seed,
    )
}

/// How a state read from a file is fitted to the config (see [`crate::io::initial::Fit`]).
pub fn fit(config: &Config) -> crate::io::initial::Fit {
    crate::io::initial::Fit {
        species: species(config),
        fixed_mass: config.species.iter().map(|s| s.mass).collect(),
        mass_exponent: config.system.mass_exponent,
        boundary: config.system.boundary,
    }
}

/// The config's flow in `cell`.
pub fn flow(config: &Config, cell: &Cell) -> Result<Box<dyn Flow>> {
    let entry = flow::lookup(&config.fluid.flow).ok_or_else(|| {
        Error::config(
            "fluid.flow",
            &config.fluid.flow,
            format!("must be one of {}", flow::names()),
        )
    })?;
    let f = &config.fluid;
    (entry.build)(&FlowParams {
        shear_rate: f.shear_rate,
        lx: cell.lx,
        ly: cell.ly,
        viscosity: f.viscosity,
        density: f.density,
        reynolds: f.reynolds,
        grid_spacing: f.grid_spacing,
        substeps: f.substeps,
        dt: config.integrator.dt,
        r_max: config.scaled_radii().iter().cloned().fold(0.0, f64::max),
    })
}

/// The config's contact law with restitution `restitution`, for `species`.
pub fn contacts(config: &Config, restitution: f64, species: &[Species]) -> Box<dyn ContactModel> {
    let stiffness = config.contact.stiffness;
    match config.contact.law.as_str() {
        hertz::NAME => Box::new(Contacts::new(
            hertz::HertzTsuji::new(restitution, stiffness),
            species,
        )),
        _ => Box::new(Contacts::new(
            linear::LinearDamped {
                restitution,
                stiffness,
            },
            species,
        )),
    }
}

/// The integrator a config names.
pub fn integrator(kind: crate::config::IntegratorKind) -> Box<dyn Integrator> {
    use crate::config::IntegratorKind;
    match kind {
        IntegratorKind::Gear => Box::new(integrate::Gear::default()),
        IntegratorKind::Verlet => Box::new(integrate::VelocityVerlet::default()),
        IntegratorKind::LammpsVerlet => Box::new(integrate::LammpsVerlet::default()),
    }
}

/// What drives a stage: restitution, and whether the fluid (drag and flow) is on.
#[derive(Debug, Clone, Copy)]
pub struct Stage {
    pub restitution: f64,
    pub fluid: bool,
    /// Number of steps (needed in advance by the LAMMPS tilt schedule).
    pub steps: u64,
}

impl Stage {
    /// The production stage of a config: its restitution, the fluid on, `steps` steps.
    pub fn production(config: &Config, steps: u64) -> Stage {
        Stage {
            restitution: config.contact.restitution,
            fluid: true,
            steps,
        }
    }
}

/// The neighbour list of a config: its skin and rebuild rule (`box_changes`: a sheared
/// boundary, for LAMMPS's rule).
pub fn list(config: &Config, box_changes: bool) -> VerletList {
    use crate::config::RebuildKind;
    let mut list = VerletList::new(config.integrator.skin);
    list.rule = match config.integrator.rebuild_rule() {
        RebuildKind::Lammps => RebuildRule::Lammps { box_changes },
        RebuildKind::EveryStep => RebuildRule::EveryStep,
        _ => RebuildRule::Lanes,
    };
    list
}

/// Forces, schedule and time step for one stage of `config` on `sys` (sets the cell's tilt
/// rate: the flow's boundary shear rate on a Lees-Edwards cell, else 0).
pub fn dynamics(config: &Config, sys: &mut System, stage: Stage) -> Dynamics {
    let tuning = Tuning::default();
    let contacts = contacts(config, stage.restitution, &sys.species);
    let (flow, eta): (Box<dyn Flow>, f64) = match flow(config, &sys.cell) {
        Ok(f) if stage.fluid => (f, config.fluid.viscosity),
        _ => (Box::new(flow::rest::Rest), 0.0),
    };
    let drag: Box<dyn ForceTerm> = Box::new(Drag::new(eta, &sys.species, flow.as_ref()));
    let dt = config.integrator.dt;
    let rate = flow.boundary_shear_rate().filter(|_| sys.cell.triclinic);
    let schedule = match rate {
        None => {
            sys.cell.tilt_rate = 0.0;
            TiltSchedule::Fixed
        }
        Some(gdot) => integrator(config.integrator.kind).tilt_schedule(sys, gdot, dt, stage.steps),
    };
    let list = list(config, rate.is_some());
    Dynamics {
        forces: ForceField::new(vec![drag], contacts, flow, list, tuning),
        schedule,
        dt,
        sort_every: config.integrator.sort_every,
    }
}

/// A simulation of one stage of `config` from `sys` (the integrator set up).
pub fn simulation<'o>(config: &Config, mut sys: System, stage: Stage) -> Simulation<'o> {
    let d = dynamics(config, &mut sys, stage);
    Simulation::new(sys, d, integrator(config.integrator.kind))
}

/// The production a checkpoint (read from `path`) holds, made from `config` and continued
/// from where the checkpoint was written (see [`Simulation::restored`]).
pub fn restored<'o>(
    config: &Config,
    body: &crate::checkpoint::Body,
    path: &std::path::Path,
) -> Result<Simulation<'o>> {
    let mut state = body.system(path)?;
    let cell = state.cell.clone();
    let d = dynamics(config, &mut state, Stage::production(config, body.steps));
    // The cell as the checkpoint holds it (the schedule made above sets its tilt rate anew).
    state.cell = cell;
    Simulation::restored(state, body, path, d, integrator(config.integrator.kind))
}

/// The production of `config` from `sys`, as long as the config's run.
pub fn production<'o>(config: &Config, sys: System) -> Simulation<'o> {
    simulation(
        config,
        sys,
        Stage::production(config, config.production_steps()),
    )
}

/// Run `stage` of `config` on `sys`, checking the state after every step (a blow-up is an
/// error).
pub fn run_stage(config: &Config, sys: &mut System, stage: Stage) -> Result<()> {
    let state = std::mem::replace(sys, System::new(sys.cell.clone(), vec![]));
    let mut sim = simulation(config, state, stage);
    let mut health = Health::new(None);
    sim.observe(Trigger::Always, &mut health);
    let outcome = sim.run(stage.steps);
    *sys = sim.detach().state;
    outcome
}

/// The paper's preparation: random positions (overlaps allowed) in a box without fluid,
/// restitution `damped_restitution` until `damped_until`, then e = 1 until `elastic_until`
/// (time step `preparation.dt`); finally v = u(y), time and step reset to 0. Returns the
/// prepared state, its disks in id order (as every file lists them; the stages may have
/// renumbered them in memory).
pub fn prepare(config: &Config) -> Result<System> {
    let mut sys = random_state(config);
    let p = &config.preparation;
    let dt = p.dt;
    let mut prep = config.clone();
    prep.integrator.dt = dt;
    let config = &prep;
    if p.enabled {
        let n1 = (p.damped_until / dt).round() as u64;
        let n2 = ((p.elastic_until - p.damped_until) / dt).round() as u64;
        let damped = Stage {
            restitution: p.damped_restitution,
            fluid: false,
            steps: n1,
        };
        run_stage(config, &mut sys, damped)?;
        let elastic = Stage {
            restitution: 1.0,
            fluid: false,
            steps: n2,
        };
        run_stage(config, &mut sys, elastic)?;
    }
    start_flow(config, &mut sys)?;
    sys.put_in_id_order();
    Ok(sys)
}

/// Wrap every disk into the cell, set every velocity to the local flow velocity u(x) and reset
/// time and step.
pub fn start_flow(config: &Config, sys: &mut System) -> Result<()> {
    sys.wrap_all(&Tuning::default());
    let flow = flow(config, &sys.cell)?;
    for i in 0..sys.len() {
        let u = flow.velocity(sys.pos[i], 0.0);
        sys.vel[i] = Vec2::new(u.x, u.y);
    }
    sys.time = 0.0;
    sys.step = 0;
    sys.cell.tilt_total = 0.0;
    Ok(())
}
