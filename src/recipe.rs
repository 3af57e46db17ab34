//! From a config to the engine's components: the species table and the cell, the random start,
//! the flow (from [`crate::flow::REGISTRY`]), the contact law, the force field and the clock of
//! each stage, the integrator, and the paper's preparation. The one module where the config
//! meets the core: everything below it takes plain values.

use crate::boundary::{Cell, Vec2};
use crate::config::Config;
use crate::error::{Error, Result};
use crate::flow::{self, Flow, FlowParams};
use crate::integrate::{self, Dynamics, Integrator, TiltSchedule};
use crate::model::{ContactModel, Drag, ForceField, ForceTerm};
use crate::neighbor::{RebuildRule, VerletList};
use crate::observe::{Health, LastGood, Trigger};
use crate::simulation::Simulation;
use crate::system::{Species, System};

/// Loading a config whole: its keys checked, then the components it names built once, so that
/// what only they can check (a flow's or a contact law's own table, a solved fluid's grid and
/// limits, the time step against the disks) is refused at load, naming the key.
impl Config {
    /// Check every range and build the components; the first violation is returned.
    pub fn validate(&self) -> Result<()> {
        self.check_keys()?;
        // The flow: its own table, a solved fluid's grid, density and stability limits.
        let flow = flow(self, &cell(self))?;
        // The contact law (its own table checked by it).
        contacts(self, self.contact.restitution, &species(self))?;
        if !self.is_pure_fluid() {
            check_config_time_steps(self)?;
            let (species, counts) = (species(self), self.species_counts());
            check_coupling(flow.as_ref(), self.fluid.viscosity, &species, &counts)?;
        }
        Ok(())
    }

    /// Parse a TOML text (`source_name` names it in errors), apply `key=value` overrides,
    /// validate.
    pub fn from_toml_str(text: &str, source_name: &str, overrides: &[String]) -> Result<Config> {
        let config = Config::parse_toml(text, source_name, overrides)?;
        config.validate()?;
        Ok(config)
    }

    /// Read a config file, or the embedded default when `path` is None; validate.
    pub fn load(path: Option<&std::path::Path>, overrides: &[String]) -> Result<Config> {
        match path {
            None => Config::from_toml_str(crate::config::DEFAULT_TOML, "default config", overrides),
            Some(p) => {
                let text = crate::io::text::read_text(p)?;
                Config::from_toml_str(&text, &p.display().to_string(), overrides)
            }
        }
    }
}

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
        &config.tuning,
    )
}

/// How a state read from a file is fitted to the config (see [`crate::initial::Fit`]).
pub fn fit(config: &Config) -> crate::initial::Fit {
    crate::initial::Fit {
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
    entry.build_with(&FlowParams {
        shear_rate: f.shear_rate,
        lx: cell.lx,
        ly: cell.ly,
        viscosity: f.viscosity,
        density: f.density,
        reynolds: f.reynolds,
        grid_spacing: f.grid_spacing,
        substeps: f.substeps,
        viscous_scheme: f.viscous_scheme,
        coupling: f.coupling,
        filter_width: f.filter_width,
        dt: config.integrator.dt,
        r_max: config.scaled_radii().iter().cloned().fold(0.0, f64::max),
        tilt: cell.tilt,
        table: config.flow_table(),
    })
}

/// The config's contact law (from the registry) with restitution `restitution`, for
/// `species`; an unknown name is refused listing the registered laws.
pub fn contacts(
    config: &Config,
    restitution: f64,
    species: &[Species],
) -> Result<Box<dyn ContactModel>> {
    let c = &config.contact;
    let entry = crate::model::contact::lookup(&c.law).ok_or_else(|| {
        let names: Vec<String> = (crate::model::contact::law_names().iter())
            .map(|l| format!("\"{l}\""))
            .collect();
        Error::config(
            "contact.law",
            format!("\"{}\"", c.law),
            format!("must be one of {}", names.join(", ")),
        )
    })?;
    entry.build_with(&crate::model::contact::LawParams {
        restitution,
        stiffness: c.stiffness,
        table: config.law_table(),
        species,
    })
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
    /// A stage of `steps` steps at restitution `restitution`, with the fluid or without.
    pub const fn new(restitution: f64, fluid: bool, steps: u64) -> Stage {
        Stage {
            restitution,
            fluid,
            steps,
        }
    }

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
    let mut list = VerletList::new(config.integrator.skin, config.tuning);
    list.rule = match config.integrator.rebuild_rule() {
        RebuildKind::Lammps => RebuildRule::Lammps { box_changes },
        RebuildKind::EveryStep => RebuildRule::EveryStep,
        _ => RebuildRule::Lanes,
    };
    list
}

/// Forces, schedule and time step for one stage of `config` on `sys` (sets the cell's tilt
/// rate: the flow's boundary shear rate on a Lees-Edwards cell, else 0). The flow is built
/// for the state's own cell: one it cannot be built for (a grid that does not divide a box
/// read from a file) is an error naming its key, never replaced by another flow.
pub fn dynamics(config: &Config, sys: &mut System, stage: Stage) -> Result<Dynamics> {
    let tuning = config.tuning;
    let contacts = contacts(config, stage.restitution, &sys.species)?;
    let (flow, eta): (Box<dyn Flow>, f64) = match stage.fluid {
        true => (flow(config, &sys.cell)?, config.fluid.viscosity),
        false => (Box::new(flow::rest::Rest), 0.0),
    };
    let drag: Box<dyn ForceTerm> = Box::new(Drag::new(eta, &sys.species, flow.as_ref()));
    let dt = config.integrator.dt;
    let rate = flow.boundary_rate().filter(|_| sys.cell.triclinic);
    let schedule = match rate {
        None => {
            sys.cell.tilt_rate = 0.0;
            TiltSchedule::Fixed
        }
        Some(gdot) => integrator(config.integrator.kind).tilt_schedule(sys, gdot, dt, stage.steps),
    };
    let list = list(config, rate.is_some());
    Ok(Dynamics {
        forces: ForceField::new(vec![drag], contacts, flow, list, tuning),
        schedule,
        dt,
        sort_every: config.integrator.sort_every,
    })
}

/// A simulation of one stage of `config` from `sys` (the integrator set up).
pub fn simulation(config: &Config, mut sys: System, stage: Stage) -> Result<Simulation> {
    let d = dynamics(config, &mut sys, stage)?;
    Ok(Simulation::new(sys, d, integrator(config.integrator.kind)))
}

/// The production a checkpoint (read from `path`) holds, made from `config` and continued
/// from where the checkpoint was written (see [`Simulation::restored`]).
pub fn restored(
    config: &Config,
    body: &crate::checkpoint::Body,
    path: &std::path::Path,
) -> Result<Simulation> {
    let mut state = body.system(path)?;
    let cell = state.cell.clone();
    let d = dynamics(config, &mut state, Stage::production(config, body.steps))?;
    // The cell as the checkpoint holds it (the schedule made above sets its tilt rate anew).
    state.cell = cell;
    Simulation::restored(state, body, path, d, integrator(config.integrator.kind))
}

/// The production of `config` from `sys`, as long as the config's run.
pub fn production(config: &Config, sys: System) -> Result<Simulation> {
    simulation(
        config,
        sys,
        Stage::production(config, config.production_steps()),
    )
}

/// The fewest time steps a contact must last: below, the restitution and the overlaps are
/// wrong by tens of percent, and below about 2 per contact (velocity Verlet's limit
/// omega dt < 2) the integration is unstable. The paper's dt = 0.15 gives 21.
pub const MIN_STEPS_PER_CONTACT: f64 = 10.0;

/// Whether the time step `dt` (the config key `key`) resolves what the stage's dynamics `d`
/// holds for `sys`: the shortest contact ([`MIN_STEPS_PER_CONTACT`] steps; a speed-dependent
/// law at impact speed max(1, twice the flow's largest speed)), and the drag's relaxation time
/// m / (6 pi r eta) of the lightest disk for its size (the explicit drag overshoots beyond it,
/// and is unstable beyond twice it).
pub fn check_time_step(key: &str, dt: f64, sys: &System, d: &Dynamics, eta: f64) -> Result<()> {
    let flow = d.forces.flow.as_ref();
    check_speeds(key, dt, sys, Some(flow))?;
    let r_min = sys.radius.iter().cloned().fold(f64::INFINITY, f64::min);
    let r_max = sys.radius.iter().cloned().fold(0.0, f64::max);
    // What the contacts must resolve is how fast the flow moves two touching disks against each
    // other, not how fast it carries them: the engine's neighbour list follows the flow's own
    // motion (neighbor/mod.rs), so a large box sheared at the paper's rate is no harder to step
    // than a small one. Its largest shear rate across 2 r_max, for a flow with a profile (or a
    // solved fluid's reference profile); else, conservatively, its largest speed.
    let max_rate = |p: flow::Profile| p.amplitude.max_abs() * p.shape.max_slope();
    let (du, what) = match flow
        .profile()
        .or_else(|| flow.reference_profile())
        .map(max_rate)
    {
        Some(rate) => (rate * 2.0 * r_max, "two touching disks apart"),
        None => (
            (0..=16)
                .map(|k| flow::max_velocity_x(flow, sys.cell.ly * k as f64 / 16.0, sys.time))
                .fold(0.0, f64::max),
            "a disk",
        ),
    };
    if du * dt > r_min || !du.is_finite() {
        return Err(Error::config(
            key,
            dt,
            format!(
                "the flow moves {what} by {:.4e} per step ({du:.4e} per unit time), more than the smallest radius {r_min:.4}; lower the time step or the flow's rate",
                du * dt
            ),
        ));
    }
    // LAMMPS's fix deform changes the tilt after the forces, so that in its stepping (which
    // `lammps_verlet` follows) the images across the sheared boundary lag the disks by the
    // tilt's step gdot L_y dt: a pair across it meets at the wrong place by that much.
    if let (TiltSchedule::LammpsDeform(_), Some(rate)) = (&d.schedule, flow.profile().map(max_rate))
    {
        let lag = rate * sys.cell.ly * dt;
        if lag > 2.0 * r_min || !lag.is_finite() {
            return Err(Error::config(
                key,
                dt,
                format!(
                    "lets LAMMPS's images across the sheared boundary lag by the tilt's step {lag:.4e} (its fix deform moves the box after the forces, as integrator.kind = \"lammps_verlet\" does), more than the smallest diameter {:.4}; lower the time step or the shear rate, or use another integrator",
                    2.0 * r_min
                ),
            ));
        }
    }
    let speed = 2.0 * du.max(0.5);
    let (tc, [a, b]) = d.forces.contacts.shortest_contact(speed);
    if tc.is_finite() && dt > tc / MIN_STEPS_PER_CONTACT {
        let (sa, sb) = (&sys.species[a].name, &sys.species[b].name);
        return Err(Error::config(
            key,
            dt,
            format!(
                "resolves the {sa}-{sb} contact (it lasts {}) with {} steps; at most {} (t_c / {MIN_STEPS_PER_CONTACT}) is allowed",
                crate::error::decimals(tc, 4),
                crate::error::decimals(tc / dt, 1),
                crate::error::decimals(tc / MIN_STEPS_PER_CONTACT, 4)
            ),
        ));
    }
    if eta > 0.0 {
        let tau = |i: usize| sys.mass[i] / (6.0 * std::f64::consts::PI * sys.radius[i] * eta);
        if let Some(i) = (0..sys.len()).min_by(|&i, &j| tau(i).total_cmp(&tau(j)))
            && dt > tau(i)
        {
            return Err(Error::config(
                key,
                dt,
                format!(
                    "exceeds the drag's relaxation time m / (6 pi r eta) = {:.4e} of a {} disk (id {}); lower the time step or fluid.viscosity",
                    tau(i),
                    sys.species[sys.kind[i] as usize].name,
                    sys.id[i] + 1
                ),
            ));
        }
    }
    Ok(())
}

/// The disks' own speeds in a start state against the time step, relative to `flow` when
/// given (the neighbour list follows the flow's motion, neighbor/mod.rs): no disk may move
/// more than the smallest radius in one step against it (|v_i - u(x_i)| dt <= r_min), else
/// the contacts are not resolved (and a speed of 1e30 would carry a disk out of any neighbour
/// search). The fastest disk is named.
pub fn check_speeds(key: &str, dt: f64, sys: &System, flow: Option<&dyn Flow>) -> Result<()> {
    let r_min = sys.radius.iter().cloned().fold(f64::INFINITY, f64::min);
    let own = |i: usize| match flow {
        Some(f) => {
            let u = f.velocity(sys.pos[i], sys.time);
            sys.vel[i] - Vec2::new(u.x, u.y)
        }
        None => sys.vel[i],
    };
    // hypot: a speed of 1e300 is named as such (its square would overflow to infinity).
    let speed = |i: usize| own(i).x.hypot(own(i).y);
    let Some(i) = (0..sys.len()).max_by(|&i, &j| speed(i).total_cmp(&speed(j))) else {
        return Ok(());
    };
    let v = speed(i);
    if v * dt > r_min || !v.is_finite() {
        return Err(Error::config(
            key,
            dt,
            format!(
                "moves the disk with id {} (speed {}{} in the start state) by {} per step, more than the smallest radius {r_min:.4}; lower the time step or check the start state's velocities",
                sys.id[i] + 1,
                crate::error::num(v),
                if flow.is_some() {
                    " against the flow"
                } else {
                    ""
                },
                crate::error::num(v * dt)
            ),
        ));
    }
    Ok(())
}

/// Whether the solved fluid's coupling is dissipative for every pair of disks the state can
/// hold (`counts` of each of `species`). Only the undisturbed coupling can
/// fail: two touching disks of radii r_a and r_b feeling 6 pi eta r (u~ - v) toward the velocity
/// without their own disturbances have a negative pair mobility when
/// 6 pi eta sqrt(r_a r_b) G(r_a + r_b) > 1, G the fluid's steady response at their distance on
/// this grid ([`crate::fluid::selfinduced::pair_response`]); such a pair pulled apart closes in.
/// One disk alone is not refused.
pub fn check_coupling(
    flow: &dyn Flow,
    eta: f64,
    species: &[Species],
    counts: &[usize],
) -> Result<()> {
    use crate::fluid::selfinduced::{Coupling, pair_response};
    let Some(fluid) = flow.fluid() else {
        return Ok(());
    };
    if fluid.coupling() != Coupling::Undisturbed {
        return Ok(());
    }
    let pairs: Vec<(usize, usize)> = (0..species.len())
        .flat_map(|a| (a..species.len()).map(move |b| (a, b)))
        .filter(|&(a, b)| match a == b {
            true => counts[a] >= 2,
            false => counts[a] >= 1 && counts[b] >= 1,
        })
        .collect();
    let r = |k: usize| species[k].radius;
    let distances: Vec<f64> = pairs.iter().map(|&(a, b)| r(a) + r(b)).collect();
    let g = pair_response(&fluid.grid().params, &distances);
    let gamma = |k: usize| 6.0 * std::f64::consts::PI * eta * r(k);
    let worst = (pairs.iter().zip(&g))
        .map(|(&(a, b), g)| ((a, b), (gamma(a) * gamma(b)).sqrt() * g.abs()))
        .max_by(|x, y| x.1.total_cmp(&y.1));
    match worst {
        Some(((a, b), x)) if x > 1.0 => Err(Error::config(
            "fluid.coupling",
            "\"undisturbed\"",
            format!(
                "two touching {} and {} disks (radii {:.4} and {:.4}) would have a negative pair mobility on this grid: 6 pi eta sqrt(r_a r_b) G(r_a + r_b) = {x:.3} > 1 (G the fluid's steady response at their distance), so pulled apart they would close in (docs/navier-stokes.md); allowed with more than one disk: \"uncorrected\" or \"filtered\"",
                species[a].name,
                species[b].name,
                r(a),
                r(b)
            ),
        )),
        _ => Ok(()),
    }
}

/// The time steps of `config` against its integrator's arithmetic
/// ([`Integrator::refuses_time_step`]), then [`check_time_step`] for the production and the
/// preparation stages, on one disk of each species with its species' mass (a state read from
/// a file, whose masses may differ, is checked again when the run starts).
pub fn check_config_time_steps(config: &Config) -> Result<()> {
    let stepper = integrator(config.integrator.kind);
    let p = &config.preparation;
    let mut steps = vec![("integrator.dt", config.integrator.dt)];
    if p.enabled {
        steps.push(("preparation.dt", p.dt));
    }
    for (key, dt) in steps {
        if let Some(why) = stepper.refuses_time_step(dt) {
            return Err(Error::config(key, dt, why));
        }
    }
    let mut sys = System::new(cell(config), species(config));
    let (lx, ly) = (sys.cell.lx, sys.cell.ly);
    for k in 0..sys.species.len() {
        sys.push(
            k,
            Vec2::new(lx * (k as f64 + 0.5) / 256.0, 0.5 * ly),
            Vec2::zeros(),
        );
    }
    let mut production = sys.clone();
    let d = dynamics(config, &mut production, Stage::production(config, 1))?;
    let (dt, eta) = (config.integrator.dt, config.fluid.viscosity);
    check_time_step("integrator.dt", dt, &production, &d, eta)?;
    let p = &config.preparation;
    if p.enabled {
        let mut prep = config.clone();
        prep.integrator.dt = p.dt;
        for restitution in [p.damped_restitution, 1.0] {
            let stage = Stage {
                restitution,
                fluid: false,
                steps: 1,
            };
            let mut s = sys.clone();
            let d = dynamics(&prep, &mut s, stage)?;
            check_time_step("preparation.dt", p.dt, &s, &d, 0.0)?;
        }
    }
    Ok(())
}

/// Run `stage` of `config` on `sys`, checking the time step first ([`check_time_step`]; a
/// stage without fluid is a preparation stage, its key `preparation.dt`) and the state after
/// every step (a blow-up is an error).
pub fn run_stage(config: &Config, sys: &mut System, stage: Stage) -> Result<()> {
    run_stage_keeping(config, sys, stage, None)
}

/// [`run_stage`], keeping the state of every 100th step; on a blow-up that state is written
/// to `last_good` (a state file, with its LAMMPS data file beside it) and the error names it.
pub fn run_stage_keeping(
    config: &Config,
    sys: &mut System,
    stage: Stage,
    last_good: Option<&std::path::Path>,
) -> Result<()> {
    let state = std::mem::replace(sys, System::new(sys.cell.clone(), vec![]));
    let cell = state.cell.clone();
    let mut sim = match simulation(config, state, stage) {
        Ok(s) => s,
        Err(e) => {
            *sys = System::new(cell, vec![]);
            return Err(e);
        }
    };
    let (key, eta) = match stage.fluid {
        true => ("integrator.dt", config.fluid.viscosity),
        false => ("preparation.dt", 0.0),
    };
    if let Err(e) = check_time_step(key, config.integrator.dt, &sim.state, &sim.dynamics, eta) {
        *sys = sim.state;
        return Err(e);
    }
    sim.observe(Trigger::Always, Box::new(Health::new(None)));
    if let Some(path) = last_good {
        let kept = LastGood::new(&sim.state, path);
        sim.observe(Trigger::Every(100), Box::new(kept));
    }
    let outcome = sim.run(stage.steps);
    let kept = match &outcome {
        Err(Error::BlowUp { .. }) => Some(sim.keep_after_blow_up()),
        _ => None,
    };
    *sys = sim.state;
    match (outcome, kept) {
        (Err(Error::BlowUp { step, message }), Some(kept)) => {
            let kept = kept?;
            let message = match kept.is_empty() {
                true => message,
                false => format!("{message} (in the preparation); {}", kept.join("; ")),
            };
            Err(Error::BlowUp { step, message })
        }
        (outcome, _) => outcome,
    }
}

/// The paper's preparation: random positions (overlaps allowed) in a box without fluid,
/// restitution `damped_restitution` until `damped_until`, then e = 1 until `elastic_until`
/// (time step `preparation.dt`); finally v = u(y), time and step reset to 0. Returns the
/// prepared state, its disks in id order (as every file lists them; the stages may have
/// renumbered them in memory).
pub fn prepare(config: &Config) -> Result<System> {
    prepare_keeping(config, None)
}

/// [`prepare`], writing the last good state to `last_good` on a blow-up
/// ([`run_stage_keeping`]).
pub fn prepare_keeping(config: &Config, last_good: Option<&std::path::Path>) -> Result<System> {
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
        run_stage_keeping(config, &mut sys, damped, last_good)?;
        let elastic = Stage {
            restitution: 1.0,
            fluid: false,
            steps: n2,
        };
        run_stage_keeping(config, &mut sys, elastic, last_good)?;
    }
    start_flow(config, &mut sys)?;
    sys.put_in_id_order();
    Ok(sys)
}

/// Wrap every disk into the cell, set every velocity to the local flow velocity u(x) and reset
/// time and step.
pub fn start_flow(config: &Config, sys: &mut System) -> Result<()> {
    sys.wrap_all(&config.tuning);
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
