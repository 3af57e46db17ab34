//! The TOML configuration: schema, defaults (the paper's Fig. 4 case), `--set` overrides and
//! validation. Unknown keys are rejected; every range check names the key, the value and what
//! is allowed.

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

pub use crate::boundary::BoundaryKind;

/// The commented default configuration printed by `lanes config` (kept equal to
/// `Config::default()` by a test).
pub const DEFAULT_TOML: &str = include_str!("default.toml");

/// The paper's Navier-Stokes channel (`configs/ns_channel.toml`, Figs. 8 and 9), embedded for
/// `lanes bench --fluid` and `lanes reproduce`.
pub const NS_CHANNEL: &str = include_str!("../configs/ns_channel.toml");

/// The same channel with the fixed parabolic profile (`configs/ns_channel_fixed.toml`).
pub const NS_CHANNEL_FIXED: &str = include_str!("../configs/ns_channel_fixed.toml");

/// The most production steps a run may take (about a year of the paper's 1 455 disks).
pub const MAX_STEPS: u64 = 1_000_000_000_000;

/// A complete simulation set-up.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Config {
    /// Seed of the random initial positions (ChaCha8). Same seed and config, same output.
    pub seed: u64,
    /// Box, area fraction and boundaries.
    pub system: SystemConfig,
    /// The species, smallest first or in any order; radii are scaled so that the number-mean
    /// radius is 1.
    pub species: Vec<SpeciesConfig>,
    /// The contact law.
    pub contact: ContactConfig,
    /// The background fluid: viscosity and flow profile.
    pub fluid: FluidConfig,
    /// Time integration.
    pub integrator: IntegratorConfig,
    /// The paper's preparation protocol.
    pub preparation: PreparationConfig,
    /// Length of the production run.
    pub run: RunConfig,
    /// What is written and how often.
    pub output: OutputConfig,
    /// How the engine's loops split their work (no config key: none of it changes the physics);
    /// every component that loops over the disks takes it from here.
    #[serde(skip)]
    pub tuning: crate::params::Tuning,
}

/// Geometry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SystemConfig {
    /// Box size [Lx, Ly] in mean radii. Default [100, 100].
    #[serde(rename = "box")]
    pub box_size: [f64; 2],
    /// Total area fraction c = sum_k N_k pi r_k^2 / (Lx Ly). Default 0.6.
    pub area_fraction: f64,
    /// Mass m = (r / r_mean)^exponent: 2 for disks (default), 3 for spheres.
    pub mass_exponent: f64,
    /// `lees_edwards` (sheared periodic, default), `periodic`, or `walls` (reflecting at y = 0, Ly).
    pub boundary: BoundaryKind,
}

/// One species of disks.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpeciesConfig {
    /// Label used in outputs.
    pub name: String,
    /// Radius relative to the other species (only ratios matter).
    pub radius_ratio: f64,
    /// Number relative to the other species (only ratios matter).
    pub number_ratio: f64,
    /// Mass of one disk; when absent m = r^mass_exponent (r in mean radii).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass: Option<f64>,
}

/// The normal contact law (see `crate::model::contact`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ContactConfig {
    /// `linear` (default: the paper's f_n = -k xi - 2 kappa mu_ij v_n, k = s mu_ij) or `hertz`
    /// (f_n = K sqrt(R xi) xi with Tsuji's damping, K = s mu_ij).
    pub law: String,
    /// Restitution coefficient e in (0, 1]. Default 0.8.
    pub restitution: f64,
    /// The stiffness scale s > 0. Default 1 (the paper's units: an elastic linear contact lasts
    /// pi).
    pub stiffness: f64,
    /// The laws' own tables, `[contact.<law>]`, each read and checked by its law (any other
    /// key is refused: [`Config::check_tables`]).
    #[serde(flatten)]
    pub tables: std::collections::BTreeMap<String, toml::Value>,
}

/// Stokes drag f = -6 pi r eta (v - u(y)) toward a background flow.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct FluidConfig {
    /// Viscosity eta >= 0 (0: no fluid, no drag). Default 0.01 (bands); 0.001 gives no bands.
    pub viscosity: f64,
    /// The flow, a name of `crate::flow::REGISTRY`: `shear` (default), `poiseuille`, `couette`
    /// or `rest`.
    pub flow: String,
    /// Shear rate gdot (for `poiseuille`: the rate at y = L/4 from the centre, |du/dy| = 2 u_max/L).
    /// Default 0.01.
    pub shear_rate: f64,
    /// Poiseuille only: the centre-line velocity u_max, instead of `shear_rate` (give one of them).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_velocity: Option<f64>,
    /// A solved fluid (`ns_*`) only: its mass per unit area (default 1), or instead...
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub density: Option<f64>,
    /// ...its Reynolds number Re = rho u_c (L/2) / eta, u_c the pure fluid's centre velocity
    /// (the walls' speed for Couette).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reynolds: Option<f64>,
    /// A solved fluid only: the side of its square grid cells (default about the largest disk
    /// radius); must divide both box sides.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub grid_spacing: Option<f64>,
    /// A solved fluid only: fluid steps per particle step (default 1).
    pub substeps: u64,
    /// A solved fluid only: the viscous term's time stepping, `explicit` (Adams-Bashforth 2,
    /// nu dt / h^2 <= 0.1) or `crank_nicolson` (implicit); unset: explicit within that limit,
    /// else Crank-Nicolson.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub viscous_scheme: Option<crate::fluid::ViscousScheme>,
    /// A solved fluid only: the drag's coupling, `uncorrected` (default: toward the
    /// interpolated velocity, the disk's own disturbance included), `undisturbed` (toward
    /// the velocity without the disk's own disturbance; refused where two touching disks
    /// would have a negative pair mobility, `recipe::check_coupling`; see
    /// fluid/selfinduced.rs) or `filtered` (toward the velocity filtered over a kernel of
    /// half-width `filter_width`, the reaction spread with it; fluid/filter.rs).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coupling: Option<crate::fluid::selfinduced::Coupling>,
    /// `fluid.coupling = "filtered"` only: the half-width W of the kernel a disk exchanges
    /// momentum over (a raised cosine per axis, standard deviation 0.362 W; default twice the
    /// largest disk radius); at least twice `grid_spacing`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub filter_width: Option<f64>,
    /// The flows' own tables, `[fluid.<flow>]`, each read
    /// and checked by its flow (any other key is refused: [`Config::check_tables`]).
    #[serde(flatten)]
    pub tables: std::collections::BTreeMap<String, toml::Value>,
}

/// The keys of `[fluid]` beside the flows' tables (for the message of an unknown one).
const FLUID_KEYS: [&str; 11] = [
    "viscosity",
    "flow",
    "shear_rate",
    "max_velocity",
    "density",
    "reynolds",
    "grid_spacing",
    "substeps",
    "viscous_scheme",
    "coupling",
    "filter_width",
];

/// The keys of `[contact]` beside the laws' tables.
const CONTACT_KEYS: [&str; 3] = ["law", "restitution", "stiffness"];

/// Integrator choice.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum IntegratorKind {
    /// Fourth-order (five-value) Gear predictor-corrector, the paper's.
    Gear,
    /// Velocity Verlet with the exact Lees-Edwards offset.
    Verlet,
    /// Velocity Verlet stepped exactly as LAMMPS does (lagged tilt, fix deform schedule).
    LammpsVerlet,
}

/// Time integration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IntegratorConfig {
    /// `gear` (default), `verlet` or `lammps_verlet`.
    pub kind: IntegratorKind,
    /// Time step in units where an elastic contact lasts pi. Default 0.15.
    pub dt: f64,
    /// Verlet-list skin in mean radii; larger means fewer rebuilds, more pairs. Default 1.0.
    pub skin: f64,
    /// Steps between renumberings of the disks along a space-filling curve, which keep
    /// neighbours in space near in memory as the shear mixes them (0: never). Default 1000.
    pub sort_every: u64,
    /// When the neighbour list is rebuilt and the disks wrapped into the cell: `auto` (default:
    /// `lammps` for `lammps_verlet`, else `lanes`), `lanes` (the engine's exact rule), `lammps`
    /// (LAMMPS's `neigh_modify every 1 delay 0 check yes`, as the exported deck runs) or
    /// `every_step` (LAMMPS's `check no`).
    pub rebuild: RebuildKind,
}

/// The neighbour-list rebuild rule of a config (see [`crate::neighbor::RebuildRule`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RebuildKind {
    Auto,
    Lanes,
    Lammps,
    EveryStep,
}

impl IntegratorConfig {
    /// The rebuild rule with `auto` resolved.
    pub fn rebuild_rule(&self) -> RebuildKind {
        match (self.rebuild, self.kind) {
            (RebuildKind::Auto, IntegratorKind::LammpsVerlet) => RebuildKind::Lammps,
            (RebuildKind::Auto, _) => RebuildKind::Lanes,
            (r, _) => r,
        }
    }
}

/// The paper's preparation: random positions, periodic box, no fluid; e = damped_restitution
/// until damped_until, then e = 1 until elastic_until; then v = u(y) and the flow starts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PreparationConfig {
    /// Run the preparation (default true). If false the production starts from the random state.
    pub enabled: bool,
    /// Restitution of the first, overlap-removing stage. Default 0.1.
    pub damped_restitution: f64,
    /// End time of the damped stage. Default 20.
    pub damped_until: f64,
    /// End time of the elastic stage. Default 100.
    pub elastic_until: f64,
    /// Time step of both preparation stages. Default 0.05: the Gear integrator at the paper's
    /// dt = 0.15 is unstable in the damped stage, where random placement leaves deep,
    /// many-neighbour overlaps (measured: kinetic energy per disk 0.11 after t = 20, against
    /// 0.021 at dt = 0.1 or 0.05 and with Verlet).
    pub dt: f64,
}

/// Production run length.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RunConfig {
    /// Run until gdot * t = strain (t counted from the start of the flow). Default 220.
    pub strain: f64,
    /// If set (> 0), the number of production steps, overriding `strain`.
    pub steps: u64,
}

/// Output cadence.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OutputConfig {
    /// Steps between rows of timeseries.csv (delta, energy, stress). Default 100.
    pub sample_every: u64,
    /// Steps between trajectory frames (0: first and last only). Default 2000.
    pub trajectory_every: u64,
    /// Steps between checkpoints (0: only the final state). Default 20000.
    pub checkpoint_every: u64,
    /// Fraction of the run, at its end, over which profiles.csv is averaged. Default 0.2.
    pub profile_window: f64,
    /// Write PNG pictures (snapshots and delta(t)). Default true.
    pub pictures: bool,
}

impl Default for Config {
    fn default() -> Self {
        Config {
            seed: 1,
            system: SystemConfig::default(),
            species: vec![
                SpeciesConfig {
                    name: "small".into(),
                    radius_ratio: 1.0,
                    number_ratio: 1.0,
                    mass: None,
                },
                SpeciesConfig {
                    name: "big".into(),
                    radius_ratio: 4.0,
                    number_ratio: 0.05,
                    mass: None,
                },
            ],
            contact: ContactConfig::default(),
            fluid: FluidConfig::default(),
            integrator: IntegratorConfig::default(),
            preparation: PreparationConfig::default(),
            run: RunConfig::default(),
            output: OutputConfig::default(),
            tuning: crate::params::Tuning::default(),
        }
    }
}

impl Default for SystemConfig {
    fn default() -> Self {
        SystemConfig {
            box_size: [100.0, 100.0],
            area_fraction: 0.6,
            mass_exponent: 2.0,
            boundary: BoundaryKind::LeesEdwards,
        }
    }
}

impl Default for ContactConfig {
    fn default() -> Self {
        ContactConfig {
            law: "linear".into(),
            restitution: 0.8,
            stiffness: 1.0,
            tables: Default::default(),
        }
    }
}

impl Default for FluidConfig {
    fn default() -> Self {
        FluidConfig {
            viscosity: 0.01,
            flow: "shear".into(),
            shear_rate: 0.01,
            max_velocity: None,
            density: None,
            reynolds: None,
            grid_spacing: None,
            substeps: 1,
            viscous_scheme: None,
            coupling: None,
            filter_width: None,
            tables: Default::default(),
        }
    }
}

impl Default for IntegratorConfig {
    fn default() -> Self {
        IntegratorConfig {
            kind: IntegratorKind::Gear,
            dt: 0.15,
            skin: 1.0,
            sort_every: 1000,
            rebuild: RebuildKind::Auto,
        }
    }
}

impl Default for PreparationConfig {
    fn default() -> Self {
        PreparationConfig {
            enabled: true,
            damped_restitution: 0.1,
            damped_until: 20.0,
            elastic_until: 100.0,
            dt: 0.05,
        }
    }
}

impl Default for RunConfig {
    fn default() -> Self {
        RunConfig {
            strain: 220.0,
            steps: 0,
        }
    }
}

impl Default for OutputConfig {
    fn default() -> Self {
        OutputConfig {
            sample_every: 100,
            trajectory_every: 2000,
            checkpoint_every: 20000,
            profile_window: 0.2,
            pictures: true,
        }
    }
}

/// `v` as the value of `key`: a finite number > 0.
fn positive(key: &str, v: f64) -> Result<()> {
    match v.is_finite() && v > 0.0 {
        true => Ok(()),
        false => Err(Error::config(key, v, "must be a finite number > 0")),
    }
}

impl Config {
    /// Parse a TOML text (`source_name` names it in errors), apply `key=value` overrides and
    /// check the keys ([`check_keys`](Self::check_keys)); `Config::from_toml_str` (in
    /// [`crate::recipe`], which builds the components) also checks what needs them.
    pub fn parse_toml(text: &str, source_name: &str, overrides: &[String]) -> Result<Config> {
        // The file alone first, so that its errors carry a line number.
        let located = |e: toml::de::Error| {
            let line = e.span().map(|s| {
                (text.as_bytes().iter().take(s.start))
                    .filter(|&&b| b == b'\n')
                    .count()
                    + 1
            });
            Error::Toml {
                source_name: match line {
                    Some(l) => format!("{source_name}:{l}"),
                    None => source_name.to_string(),
                },
                message: crate::error::one_line(e.message()),
            }
        };
        let mut value: toml::Table = toml::from_str(text).map_err(located)?;
        toml::from_str::<Config>(text)
            .map_err(located)?
            .check_tables(|key| {
                let line = (text.lines().position(|l| {
                    l.trim_start().strip_prefix(key).is_some_and(|r| {
                        r.trim_start().starts_with('=') || r.trim_start().starts_with('.')
                    })
                }))
                .map_or(String::new(), |k| format!(":{}", k + 1));
                format!("{source_name}{line}")
            })?;
        // Then each override in turn, so that a bad one is named.
        for ov in overrides {
            apply_override(&mut value, ov)?;
            let source = crate::error::one_line(&format!("--set {ov}"));
            toml::Value::Table(value.clone())
                .try_into::<Config>()
                .map_err(|e: toml::de::Error| Error::Toml {
                    source_name: source.clone(),
                    message: crate::error::one_line(e.message()),
                })?
                .check_tables(|_| source.clone())?;
        }
        let fluid = value.get("fluid").and_then(|f| f.as_table());
        let both =
            fluid.is_some_and(|f| f.contains_key("shear_rate") && f.contains_key("max_velocity"));
        let mut cfg: Config =
            toml::Value::Table(value)
                .try_into()
                .map_err(|e: toml::de::Error| Error::Toml {
                    source_name: source_name.to_string(),
                    message: crate::error::one_line(e.message()),
                })?;
        if both {
            return Err(Error::config(
                "fluid.max_velocity",
                cfg.fluid.max_velocity.unwrap_or(f64::NAN),
                "give either fluid.shear_rate (the rate at y = L/4) or fluid.max_velocity, not both",
            ));
        }
        if let Some(u) = cfg.fluid.max_velocity {
            if !["poiseuille", "ns_channel"].contains(&cfg.fluid.flow.as_str()) {
                return Err(Error::config(
                    "fluid.max_velocity",
                    u,
                    "only applies to fluid.flow = \"poiseuille\" or \"ns_channel\"",
                ));
            }
            if !(u.is_finite() && u >= 0.0) {
                return Err(Error::config(
                    "fluid.max_velocity",
                    u,
                    "must be a finite number >= 0",
                ));
            }
            cfg.fluid.shear_rate = 2.0 * u / cfg.system.box_size[1];
        }
        cfg.check_keys()?;
        Ok(cfg)
    }

    /// The resolved config as TOML (with `max_velocity` set, the derived `shear_rate` is left out
    /// so that the file loads again).
    pub fn to_toml(&self) -> String {
        let mut v = toml::Table::try_from(self).expect("config serializes");
        if self.fluid.max_velocity.is_some()
            && let Some(toml::Value::Table(f)) = v.get_mut("fluid")
        {
            f.remove("shear_rate");
        }
        toml::to_string(&v).expect("config serializes")
    }

    /// The resolved config as the commented default (`lanes config --set ...`): every value of
    /// the embedded default replaced by this config's, its comments and order kept; keys the
    /// default does not write (a species' mass, fluid.max_velocity) added where they belong.
    pub fn to_commented_toml(&self) -> String {
        let resolved: toml_edit::DocumentMut = self.to_toml().parse().expect("own TOML parses");
        let mut doc: toml_edit::DocumentMut = DEFAULT_TOML.parse().expect("default parses");
        merge_kept(doc.as_table_mut(), resolved.as_table());
        // A key the resolved config leaves out (the derived shear rate beside max_velocity).
        if let (Some(f), Some(r)) = (doc.get_mut("fluid"), resolved.get("fluid"))
            && let (Some(f), Some(r)) = (f.as_table_like_mut(), r.as_table_like())
        {
            let gone: Vec<String> = (f.iter())
                .filter(|(k, _)| !r.contains_key(k))
                .map(|(k, _)| k.to_string())
                .collect();
            for k in gone {
                f.remove(&k);
            }
        }
        doc.to_string()
    }

    /// The keys of `[fluid]` and `[contact]` that are not their own: each must be the table of
    /// a registered component, and of the one the config selects (its keys the component's to
    /// check); anything else is an unknown key (`source(key)` says where, for the message).
    pub fn check_tables(&self, source: impl Fn(&str) -> String) -> Result<()> {
        let sections = [
            (
                "fluid",
                &FLUID_KEYS[..],
                &self.fluid.tables,
                "flow",
                self.fluid.flow.as_str(),
            ),
            (
                "contact",
                &CONTACT_KEYS[..],
                &self.contact.tables,
                "law",
                self.contact.law.as_str(),
            ),
        ];
        for (section, keys, tables, selector, selected) in sections {
            for (key, value) in tables {
                let known = match section {
                    "fluid" => crate::flow::lookup(key).is_some(),
                    _ => crate::model::contact::law_names().contains(&key.as_str()),
                };
                if !value.is_table() || !known {
                    let expected: Vec<String> = keys.iter().map(|k| format!("`{k}`")).collect();
                    let what = match value.is_table() {
                        true => {
                            format!("unknown table `[{section}.{key}]`: no {selector} of this name")
                        }
                        false => format!(
                            "unknown field `{key}`, expected one of {}",
                            expected.join(", ")
                        ),
                    };
                    return Err(Error::Toml {
                        source_name: source(key),
                        message: crate::error::one_line(&what),
                    });
                }
                if key != selected {
                    return Err(Error::config(
                        &format!("{section}.{key}"),
                        "a table",
                        format!(
                            "holds the parameters of {section}.{selector} = \"{key}\", and the config's {selector} is \"{selected}\""
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// The table `[fluid.<flow>]` of the config's flow, if given.
    pub fn flow_table(&self) -> Option<&toml::Table> {
        self.fluid
            .tables
            .get(&self.fluid.flow)
            .and_then(toml::Value::as_table)
    }

    /// The table `[contact.<law>]` of the config's contact law, if given.
    pub fn law_table(&self) -> Option<&toml::Table> {
        self.contact
            .tables
            .get(&self.contact.law)
            .and_then(toml::Value::as_table)
    }

    /// Check every key's range, the first violation returned: what the config can tell
    /// without building a component (the flow's and the contact law's own tables, a solved
    /// fluid's grid and the time step against the disks are checked by [`Config::validate`],
    /// which builds them).
    pub fn check_keys(&self) -> Result<()> {
        self.check_species()?;
        self.check_system()?;
        self.check_contact()?;
        self.check_fluid()?;
        self.check_preparation()?;
        self.check_run_and_output()?;
        self.check_geometry()
    }

    /// A pure solved fluid: no disks (area fraction 0) in a solved flow.
    pub fn is_pure_fluid(&self) -> bool {
        self.system.area_fraction == 0.0
            && crate::flow::lookup(&self.fluid.flow).is_some_and(|f| f.solved)
    }

    /// The species table: one to [`crate::system::MAX_SPECIES`], positive ratios and masses.
    fn check_species(&self) -> Result<()> {
        if self.species.is_empty() {
            return Err(Error::config(
                "species",
                "[]",
                "at least one species is needed",
            ));
        }
        if self.species.len() > crate::system::MAX_SPECIES {
            return Err(Error::config(
                "species",
                format!("{} tables", self.species.len()),
                format!("at most {} species", crate::system::MAX_SPECIES),
            ));
        }
        for (k, s) in self.species.iter().enumerate() {
            positive(&format!("species.{k}.radius_ratio"), s.radius_ratio)?;
            positive(&format!("species.{k}.number_ratio"), s.number_ratio)?;
            if let Some(m) = s.mass {
                positive(&format!("species.{k}.mass"), m)?;
            }
        }
        Ok(())
    }

    /// The box, the area fraction and the mass exponent.
    fn check_system(&self) -> Result<()> {
        positive("system.box[0]", self.system.box_size[0])?;
        positive("system.box[1]", self.system.box_size[1])?;
        let c = self.system.area_fraction;
        let pure_fluid = self.is_pure_fluid();
        if !(pure_fluid || (c.is_finite() && c > 0.0 && c < 0.9069)) {
            return Err(Error::config(
                "system.area_fraction",
                c,
                "must lie in (0, 0.9069), below hexagonal close packing (0: the pure fluid, for a solved fluid)",
            ));
        }
        if !self.system.mass_exponent.is_finite() {
            return Err(Error::config(
                "system.mass_exponent",
                self.system.mass_exponent,
                "must be finite (2 for disks, 3 for spheres)",
            ));
        }
        Ok(())
    }

    /// The contact law's name, restitution and stiffness.
    fn check_contact(&self) -> Result<()> {
        let e = self.contact.restitution;
        if !(e > 0.0 && e <= 1.0) {
            return Err(Error::config(
                "contact.restitution",
                e,
                "must lie in (0, 1]",
            ));
        }
        let laws = crate::model::contact::law_names();
        if !laws.contains(&self.contact.law.as_str()) {
            let names: Vec<String> = laws.iter().map(|l| format!("\"{l}\"")).collect();
            return Err(Error::config(
                "contact.law",
                format!("\"{}\"", self.contact.law),
                format!("must be one of {}", names.join(", ")),
            ));
        }
        positive("contact.stiffness", self.contact.stiffness)?;
        Ok(())
    }

    /// The viscosity, shear rate, time step, skin, the flow's name and boundaries, and the
    /// solved fluid's keys only for a solved fluid.
    fn check_fluid(&self) -> Result<()> {
        let eta = self.fluid.viscosity;
        if !(eta.is_finite() && eta >= 0.0) {
            return Err(Error::config(
                "fluid.viscosity",
                eta,
                "must be a finite number >= 0 (0: no fluid, no drag)",
            ));
        }
        if !(self.fluid.shear_rate.is_finite() && self.fluid.shear_rate >= 0.0) {
            return Err(Error::config(
                "fluid.shear_rate",
                self.fluid.shear_rate,
                "must be a finite number >= 0",
            ));
        }
        positive("integrator.dt", self.integrator.dt)?;
        if !(self.integrator.skin.is_finite() && self.integrator.skin >= 0.0) {
            return Err(Error::config(
                "integrator.skin",
                self.integrator.skin,
                "must be a finite number >= 0",
            ));
        }
        let Some(flow) = crate::flow::lookup(&self.fluid.flow) else {
            return Err(Error::config(
                "fluid.flow",
                format!("\"{}\"", self.fluid.flow),
                format!("must be one of {}", crate::flow::names()),
            ));
        };
        let b = self.system.boundary;
        if !flow.boundaries.contains(&b) {
            let needs: Vec<String> = (flow.boundaries.iter())
                .map(|b| format!("\"{}\"", b.name()))
                .collect();
            return Err(Error::config(
                "system.boundary",
                b.name(),
                format!(
                    "fluid.flow = \"{}\" needs system.boundary = {}",
                    flow.name,
                    needs.join(" or ")
                ),
            ));
        }
        self.check_solved_keys(flow.solved)
    }

    /// The solved fluid's keys, refused for a prescribed flow (`solved` false).
    fn check_solved_keys(&self, solved: bool) -> Result<()> {
        let f = &self.fluid;
        if !solved {
            let set = [
                ("fluid.density", f.density),
                ("fluid.reynolds", f.reynolds),
                ("fluid.grid_spacing", f.grid_spacing),
                ("fluid.filter_width", f.filter_width),
            ];
            if let Some((key, Some(v))) = set.into_iter().find(|(_, v)| v.is_some()) {
                return Err(Error::config(
                    key,
                    v,
                    "only applies to a solved fluid (fluid.flow = \"ns_channel\", \"ns_couette\" or \"ns_periodic\")",
                ));
            }
            if f.substeps != 1 {
                return Err(Error::config(
                    "fluid.substeps",
                    f.substeps,
                    "only applies to a solved fluid (fluid.flow = \"ns_...\")",
                ));
            }
            let named = [
                ("fluid.viscous_scheme", f.viscous_scheme.map(|v| v.name())),
                ("fluid.coupling", f.coupling.map(|c| c.name())),
            ];
            if let Some((key, Some(name))) = named.into_iter().find(|(_, v)| v.is_some()) {
                return Err(Error::config(
                    key,
                    format!("\"{name}\""),
                    "only applies to a solved fluid (fluid.flow = \"ns_...\")",
                ));
            }
        }
        Ok(())
    }

    /// The preparation's restitution, times and time step.
    fn check_preparation(&self) -> Result<()> {
        let p = &self.preparation;
        if !(p.damped_restitution > 0.0 && p.damped_restitution <= 1.0) {
            return Err(Error::config(
                "preparation.damped_restitution",
                p.damped_restitution,
                "must lie in (0, 1]",
            ));
        }
        if !(p.damped_until >= 0.0 && p.damped_until.is_finite()) {
            return Err(Error::config(
                "preparation.damped_until",
                p.damped_until,
                "must be a finite time >= 0",
            ));
        }
        if !(p.elastic_until >= p.damped_until && p.elastic_until.is_finite()) {
            return Err(Error::config(
                "preparation.elastic_until",
                p.elastic_until,
                format!(
                    "must be finite and >= preparation.damped_until = {}",
                    p.damped_until
                ),
            ));
        }
        positive("preparation.dt", p.dt)?;
        let steps = p.elastic_until / p.dt;
        if p.enabled && (steps.is_nan() || steps > MAX_STEPS as f64) {
            return Err(Error::config(
                "preparation.elastic_until",
                p.elastic_until,
                format!(
                    "takes {steps:.2e} steps of preparation.dt = {} (at most {MAX_STEPS:.0e})",
                    crate::error::num(p.dt)
                ),
            ));
        }
        Ok(())
    }

    /// The run's length and the outputs' intervals.
    fn check_run_and_output(&self) -> Result<()> {
        if !(self.run.strain.is_finite() && self.run.strain >= 0.0) {
            return Err(Error::config(
                "run.strain",
                self.run.strain,
                "must be a finite number >= 0",
            ));
        }
        if self.run.steps == 0 && self.run.strain > 0.0 && self.fluid.shear_rate == 0.0 {
            return Err(Error::config(
                "run.strain",
                self.run.strain,
                "needs fluid.shear_rate > 0; with no shear give run.steps instead",
            ));
        }
        // A run that could not end (1e12 steps take about a year at the paper's size).
        if self.run.steps > MAX_STEPS {
            return Err(Error::config(
                "run.steps",
                self.run.steps,
                format!("must be at most {MAX_STEPS:.0e}"),
            ));
        }
        let steps = self.run.strain / self.fluid.shear_rate / self.integrator.dt;
        if self.run.steps == 0
            && self.run.strain > 0.0
            && (steps.is_nan() || steps > MAX_STEPS as f64)
        {
            return Err(Error::config(
                "run.strain",
                self.run.strain,
                format!(
                    "takes {steps:.2e} steps of integrator.dt = {} at fluid.shear_rate = {} (at most {MAX_STEPS:.0e})",
                    crate::error::num(self.integrator.dt),
                    crate::error::num(self.fluid.shear_rate)
                ),
            ));
        }
        if self.output.sample_every == 0 {
            return Err(Error::config("output.sample_every", 0, "must be >= 1"));
        }
        let w = self.output.profile_window;
        if !(w > 0.0 && w <= 1.0) {
            return Err(Error::config(
                "output.profile_window",
                w,
                "must lie in (0, 1]",
            ));
        }
        Ok(())
    }

    /// The box against the biggest disks, and the disk count against memory and zero.
    fn check_geometry(&self) -> Result<()> {
        // Geometry checks that need the scaled radii.
        let radii = self.scaled_radii();
        let r_max = radii.iter().cloned().fold(0.0, f64::max);
        let need = 2.0 * (2.0 * r_max + self.integrator.skin);
        for (k, l) in self.system.box_size.iter().enumerate() {
            if *l < need {
                return Err(Error::config(
                    &format!("system.box[{k}]"),
                    l,
                    format!(
                        "must be at least two big diameters plus two skins, 2*(2*{r_max} + {}) = {need}",
                        self.integrator.skin
                    ),
                ));
            }
        }
        let (c, pure_fluid) = (self.system.area_fraction, self.is_pure_fluid());
        let n = self.disk_count();
        if let Err(why) = crate::system::memory_for(n) {
            return Err(Error::config(
                "system.box",
                format!(
                    "[{}, {}]",
                    crate::error::num(self.system.box_size[0]),
                    crate::error::num(self.system.box_size[1])
                ),
                format!("at area fraction {c} holds {n:.3e} disks: {why}"),
            ));
        }
        let counts = self.species_counts();
        if counts.iter().sum::<usize>() == 0 && !pure_fluid {
            return Err(Error::config(
                "system.area_fraction",
                c,
                "places no disk in this box; raise it or enlarge the box",
            ));
        }
        Ok(())
    }

    /// Radii scaled so that the number-weighted mean radius is 1.
    pub fn scaled_radii(&self) -> Vec<f64> {
        let wsum: f64 = self.species.iter().map(|s| s.number_ratio).sum();
        let rmean: f64 = self
            .species
            .iter()
            .map(|s| s.number_ratio * s.radius_ratio)
            .sum::<f64>()
            / wsum;
        self.species
            .iter()
            .map(|s| s.radius_ratio / rmean)
            .collect()
    }

    /// Masses m_k = r_k^mass_exponent (mass of a mean-radius disk = 1).
    pub fn masses(&self) -> Vec<f64> {
        self.scaled_radii()
            .iter()
            .zip(&self.species)
            .map(|(r, s)| s.mass.unwrap_or_else(|| r.powf(self.system.mass_exponent)))
            .collect()
    }

    /// c Lx Ly / (pi <r^2>), the number of disks before rounding (checked against the memory
    /// before anything is allocated).
    pub fn disk_count(&self) -> f64 {
        let radii = self.scaled_radii();
        let wsum: f64 = self.species.iter().map(|s| s.number_ratio).sum();
        let r2: f64 = (self.species.iter().zip(&radii))
            .map(|(s, r)| s.number_ratio * r * r)
            .sum::<f64>()
            / wsum;
        let area = self.system.box_size[0] * self.system.box_size[1];
        self.system.area_fraction * area / (std::f64::consts::PI * r2)
    }

    /// Number of disks of each species: N = round(c Lx Ly / (pi <r^2>)), split by the number
    /// ratios (largest remainders last, so the total is N).
    pub fn species_counts(&self) -> Vec<usize> {
        let wsum: f64 = self.species.iter().map(|s| s.number_ratio).sum();
        let n_total = self.disk_count().round() as usize;
        let mut counts: Vec<usize> = self
            .species
            .iter()
            .map(|s| (n_total as f64 * s.number_ratio / wsum).round() as usize)
            .collect();
        // Fix rounding so the total is n_total: adjust the most numerous species.
        let sum: usize = counts.iter().sum();
        if let Some(imax) = (0..counts.len()).max_by_key(|&k| counts[k]) {
            if sum > n_total {
                counts[imax] -= (sum - n_total).min(counts[imax]);
            } else {
                counts[imax] += n_total - sum;
            }
        }
        counts
    }

    /// Number of production steps (at most [`MAX_STEPS`] in a valid config).
    pub fn production_steps(&self) -> u64 {
        if self.run.steps > 0 {
            self.run.steps
        } else if self.run.strain == 0.0 {
            0
        } else {
            (self.run.strain / self.fluid.shear_rate / self.integrator.dt).round() as u64
        }
    }
}

/// Apply one `a.b.c=value` override to a TOML table. The value is parsed as a TOML value, and
/// taken as a string when it does not parse. Array elements are addressed by index (`species.1.radius_ratio`).
pub fn apply_override(table: &mut toml::Table, spec: &str) -> Result<()> {
    let (key, raw) = spec.split_once('=').ok_or_else(|| {
        Error::config(
            "--set",
            spec,
            "must have the form key=value, e.g. fluid.viscosity=0.001",
        )
    })?;
    let key = key.trim();
    let raw = raw.trim();
    let value: toml::Value = match toml::from_str::<toml::Table>(&format!("v = {raw}")) {
        Ok(mut t) => t.remove("v").expect("parsed key"),
        Err(_) => toml::Value::String(raw.to_string()),
    };
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(Error::config(
            "--set",
            spec,
            "key must be dotted names like fluid.viscosity",
        ));
    }
    // Start from the full default so that any valid key can be set even if the file omits its table.
    let mut current: &mut toml::Value = {
        let first = parts[0];
        if !table.contains_key(first) {
            let defaults = toml::Value::try_from(Config::default()).expect("default serializes");
            if let Some(v) = defaults.get(first) {
                table.insert(first.to_string(), v.clone());
            } else if parts.len() > 1 {
                return Err(Error::config(key, raw, "unknown key"));
            }
        }
        if parts.len() == 1 {
            table.insert(first.to_string(), value);
            return Ok(());
        }
        table.get_mut(first).expect("inserted")
    };
    for (depth, part) in parts.iter().enumerate().skip(1) {
        let last = depth == parts.len() - 1;
        match current {
            toml::Value::Table(t) => {
                if last {
                    t.insert(part.to_string(), value);
                    return Ok(());
                }
                current = t
                    .entry(part.to_string())
                    .or_insert_with(|| toml::Value::Table(toml::Table::new()));
            }
            toml::Value::Array(a) => {
                let idx: usize = part.parse().map_err(|_| {
                    Error::config(key, raw, format!("`{part}` must be an array index"))
                })?;
                let len = a.len();
                let slot = a.get_mut(idx).ok_or_else(|| {
                    Error::config(
                        key,
                        raw,
                        format!("index {idx} is out of range (length {len})"),
                    )
                })?;
                if last {
                    *slot = value;
                    return Ok(());
                }
                current = slot;
            }
            _ => return Err(Error::config(key, raw, "unknown key")),
        }
    }
    Ok(())
}

/// Set every value of `from` into `into`, keeping `into`'s comments and order: tables and arrays
/// of tables entry by entry, other values replaced with their decor kept; entries `from` has
/// beyond `into` appended.
fn merge_kept(into: &mut toml_edit::Table, from: &toml_edit::Table) {
    use toml_edit::Item;
    for (key, item) in from.iter() {
        match (into.get_mut(key), item) {
            (Some(Item::Table(t)), Item::Table(f)) => merge_kept(t, f),
            (Some(Item::ArrayOfTables(a)), Item::ArrayOfTables(f)) => {
                for (k, ft) in f.iter().enumerate() {
                    match a.get_mut(k) {
                        Some(t) => merge_kept(t, ft),
                        None => a.push(ft.clone()),
                    }
                }
                while a.len() > f.len() {
                    a.remove(a.len() - 1);
                }
            }
            (Some(Item::Value(v)), Item::Value(f)) => {
                let decor = v.decor().clone();
                *v = f.clone();
                *v.decor_mut() = decor;
            }
            _ => {
                into.insert(key, item.clone());
            }
        }
    }
}
