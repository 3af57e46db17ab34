//! Background flows u(x, t) as components, each in its own file with its formula, what the
//! neighbour list needs to bound the affine motion, its LAMMPS mapping (or a refusal) and its
//! tests. [`REGISTRY`] names them for configs (`fluid.flow`): adding a flow is its file and a
//! line there.
//!
//! A flow that is a profile in y, u = amplitude * shape(y) e_x with a [`Shape`] of the closed
//! set in [`form`], hands the drag its compiled passes (one loop per form) and LAMMPS its
//! `fix addforce` variable; any other flow (a solved fluid) gives u(x, t) point by point.

pub mod couette;
pub mod navier_stokes;
pub mod oscillatory_shear;
pub mod poiseuille;
pub mod rate;
pub mod rest;
pub mod shear;

pub use rate::Rate;

use crate::boundary::{BoundaryKind, Vec2};

/// The forms of a profile's shape, for loops specialised on one at compile time.
pub mod form {
    /// Zero (fluid at rest).
    pub const FLAT: u8 = 0;
    /// y - y_c (simple shear, Couette).
    pub const LINEAR: u8 = 1;
    /// 1 - q^2, q = (y - y_c)(2/L) (Poiseuille).
    pub const PARABOLIC: u8 = 2;
}

/// A profile's shape as plain numbers: [`at`](Self::at) with its own form.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shape {
    /// One of [`form`].
    pub form: u8,
    y_center: f64,
    two_over_height: f64,
}

impl Shape {
    /// Zero everywhere.
    pub const FLAT: Shape = Shape {
        form: form::FLAT,
        y_center: 0.0,
        two_over_height: 2.0,
    };

    /// y - y_c.
    pub fn linear(y_center: f64) -> Shape {
        Shape {
            form: form::LINEAR,
            y_center,
            two_over_height: 2.0,
        }
    }

    /// 1 - ((y - y_c) (2 / height))^2: 1 at y_c, 0 at y_c +- height/2.
    pub fn parabolic(y_center: f64, height: f64) -> Shape {
        Shape {
            form: form::PARABOLIC,
            y_center,
            two_over_height: 2.0 / height,
        }
    }

    /// The shape at height y for the form `FORM` (which must be `self.form`).
    #[inline(always)]
    pub fn at<const FORM: u8>(&self, y: f64) -> f64 {
        match FORM {
            form::LINEAR => y - self.y_center,
            form::PARABOLIC => {
                let q = (y - self.y_center) * self.two_over_height;
                1.0 - q * q
            }
            _ => 0.0,
        }
    }

    /// The shape at height y.
    #[inline]
    pub fn eval(&self, y: f64) -> f64 {
        match self.form {
            form::LINEAR => self.at::<{ form::LINEAR }>(y),
            form::PARABOLIC => self.at::<{ form::PARABOLIC }>(y),
            _ => 0.0,
        }
    }

    /// d shape / dy at height y.
    pub fn slope(&self, y: f64) -> f64 {
        match self.form {
            form::LINEAR => 1.0,
            form::PARABOLIC => {
                -2.0 * (y - self.y_center) * self.two_over_height * self.two_over_height
            }
            _ => 0.0,
        }
    }

    /// The largest |d shape / dy| between y_c -+ height/2.
    pub fn max_slope(&self) -> f64 {
        match self.form {
            form::LINEAR => 1.0,
            form::PARABOLIC => 2.0 * self.two_over_height,
            _ => 0.0,
        }
    }

    /// The shape as a LAMMPS atom-style expression of `y`, with the engine's numbers (`%.17g`)
    /// and operation order, so that LAMMPS evaluates the same bits.
    pub fn lammps(&self) -> String {
        use crate::io::g17;
        match self.form {
            form::LINEAR => format!("(y-{})", g17(self.y_center)),
            form::PARABOLIC => format!(
                "(1-((y-{})*{})^2)",
                g17(self.y_center),
                g17(self.two_over_height)
            ),
            _ => "0".into(),
        }
    }
}

/// A flow u = a(t) shape(y) e_x, its amplitude a [`Rate`] in time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Profile {
    pub amplitude: Rate,
    pub shape: Shape,
}

impl Profile {
    /// A steady profile u = a shape(y) e_x.
    pub fn steady(a: f64, shape: Shape) -> Profile {
        Profile {
            amplitude: Rate::Constant(a),
            shape,
        }
    }

    /// u_x(y, t) = a(t) shape(y).
    #[inline]
    pub fn velocity(&self, y: f64, t: f64) -> f64 {
        self.amplitude.at(t) * self.shape.eval(y)
    }

    /// How far the flow carries a point at height y along x from `t0` to `t1`: u(y) (t1 - t0)
    /// for a steady profile, shape(y) times the integral of a(t) otherwise.
    #[inline]
    pub fn displacement(&self, y: f64, t0: f64, t1: f64) -> f64 {
        match self.amplitude {
            Rate::Constant(a) => (a * self.shape.eval(y)) * (t1 - t0),
            r => self.shape.eval(y) * r.integral(t0, t1),
        }
    }

    /// The largest |u_x| at height y over all t.
    pub fn max_velocity(&self, y: f64) -> f64 {
        self.amplitude.max_abs() * self.shape.eval(y).abs()
    }
}

/// What [`Flow::drag`] reads: the disks' positions, velocities and species, the drag
/// coefficient 6 pi eta r of each species byte, and the time.
#[derive(Debug, Clone, Copy)]
pub struct DragInput<'a> {
    pub pos: &'a [Vec2],
    pub vel: &'a [Vec2],
    pub kind: &'a [u8],
    pub gamma: &'a [f64; 256],
    pub time: f64,
}

/// A background flow.
pub trait Flow: FlowClone + Send + Sync + std::fmt::Debug {
    /// The name in configs (`fluid.flow`).
    fn name(&self) -> &'static str;

    /// The fluid velocity u at point `x` and time `t`.
    fn velocity(&self, x: Vec2, t: f64) -> Vec2;

    /// u at every point of `pos` into `out`.
    fn velocities(&self, pos: &[Vec2], t: f64, out: &mut [Vec2]) {
        for (o, x) in out.iter_mut().zip(pos) {
            *o = self.velocity(*x, t);
        }
    }

    /// The Stokes drag gamma_k (u(x_i) - v_i) on every disk into `out`, gamma_k =
    /// `gamma[kind[i]]`, for a flow that is not a profile (the drag term's compiled passes
    /// serve those): by default from [`velocities`](Self::velocities). A solved fluid
    /// interpolates, and spreads the drag's reaction for the [`couple`](Self::couple) that
    /// follows, in the same pass.
    fn drag(&self, d: DragInput<'_>, out: &mut [Vec2]) {
        self.velocities(d.pos, d.time, out);
        for (f, (v, k)) in out.iter_mut().zip(d.vel.iter().zip(d.kind)) {
            let (g, u) = (d.gamma[*k as usize], *f);
            *f = Vec2::new(g * (u.x - v.x), g * (u.y - v.y));
        }
    }

    /// The flow as a profile in y, when it is one: the drag's compiled passes, the neighbour
    /// list's affine reference and the LAMMPS mapping use it. None for a field.
    fn profile(&self) -> Option<Profile>;

    /// The profile the neighbour list measures the disks' affine motion against: the flow's
    /// own, or for a solved fluid a profile near it (any profile is correct; a near one keeps
    /// the list longer).
    fn reference_profile(&self) -> Option<Profile> {
        self.profile()
    }

    /// du_x/dy at height y and time t (averaged along x for a field).
    fn shear_rate(&self, y: f64, t: f64) -> f64;

    /// The largest |du_x/dy| in the cell at any time: over a time tau the flow displaces two
    /// points a distance d apart in y by at most this * tau * d relative to each other along x,
    /// which the neighbour list allows for (the affine motion).
    fn max_shear_rate(&self) -> f64;

    /// The shear rate the flow imposes on a Lees-Edwards boundary, in time (its image one
    /// period above moves with rate(t) * L_y), if it shears the cell.
    fn boundary_rate(&self) -> Option<Rate> {
        None
    }

    /// Whether LAMMPS can express the flow: Ok when the deck's `fix addforce`, `velocity set`
    /// and `fix deform` (from [`profile`](Self::profile) and
    /// [`boundary_shear_rate`](Self::boundary_shear_rate)) and `fix wall/reflect` give it
    /// exactly (by default: when it is a profile); otherwise the reason, for a refusal that
    /// names `fluid.flow`.
    fn lammps(&self) -> Result<(), String> {
        match self.profile() {
            Some(_) => Ok(()),
            None => Err(format!(
                "the flow `{}` is not a profile u(y) that fix addforce can evaluate",
                self.name()
            )),
        }
    }

    /// The flow as a solved fluid, when it is one: the field the disks' drag pushes back on,
    /// with its own state.
    fn fluid(&self) -> Option<&dyn Fluid> {
        None
    }

    /// [`fluid`](Self::fluid), to change.
    fn fluid_mut(&mut self) -> Option<&mut dyn Fluid> {
        None
    }
}

/// A solved fluid: the part of a [`Flow`] that has a state of its own (a field stepped in time,
/// its coupling to the disks, its checkpoint), which a prescribed flow, a function of position
/// and time alone, does not have.
pub trait Fluid {
    /// Take the drag on each disk after a force evaluation (`force_on_disks`, at `pos`): the
    /// opposite force enters the fluid as a point force until the next evaluation (when its
    /// own [`Flow::drag`] at these positions spread it already, that).
    fn couple(&mut self, pos: &[Vec2], force_on_disks: &[Vec2]);

    /// Advance by one particle step `dt` (called by the integrators before each force
    /// evaluation of a step).
    fn advance(&mut self, dt: f64);

    /// Whether the fluid is still sound after a step of `dt` (finite, within its stability
    /// limit); else why not.
    fn check(&self, dt: f64) -> Result<(), String>;

    /// The state (fields and their history) as JSON, for a checkpoint.
    fn save(&self) -> crate::error::Result<String>;

    /// Take back the state [`save`](Self::save) gave.
    fn restore(&mut self, json: &str) -> Result<(), String>;

    /// Follow a renumbering of the disks (`order[k]` is the old index of the new disk k): the
    /// per-disk state.
    fn reorder(&mut self, order: &[u32]);

    /// The grid and its fields.
    fn grid(&self) -> &crate::fluid::NavierStokes;

    /// The grid, to set its fields.
    fn grid_mut(&mut self) -> &mut crate::fluid::NavierStokes;

    /// The drag's coupling to the fluid.
    fn coupling(&self) -> crate::fluid::selfinduced::Coupling;

    /// The filtered coupling's kernel half-width (none with another coupling).
    fn filter_width(&self) -> Option<f64> {
        None
    }

    /// The flow rate per unit depth, the integral of the x-averaged u over y.
    fn flow_rate(&self) -> f64 {
        let g = self.grid();
        g.mean_profile().iter().sum::<f64>() * g.params.h
    }

    /// The pure fluid's laminar profile u(y) under the same driving.
    fn laminar(&self, y: f64) -> f64;

    /// The pure fluid's laminar flow rate under the same driving.
    fn laminar_flow_rate(&self) -> f64;

    /// The pure fluid's centre velocity (channel), the walls' speed (Couette), 0 (periodic).
    fn u_centre(&self) -> f64;

    /// The pure fluid's Reynolds number.
    fn reynolds(&self) -> f64;

    /// Fluid steps per particle step.
    fn substeps(&self) -> u64;
}

/// Boxed copies of flows (every `Flow + Clone` has one).
pub trait FlowClone {
    /// A boxed copy.
    fn clone_box(&self) -> Box<dyn Flow>;
}

impl<T: Flow + Clone + 'static> FlowClone for T {
    fn clone_box(&self) -> Box<dyn Flow> {
        Box::new(self.clone())
    }
}

impl Clone for Box<dyn Flow> {
    fn clone(&self) -> Self {
        self.clone_box()
    }
}

/// What a config gives a flow: `fluid.shear_rate` (gdot; for Poiseuille the rate at L/4 from the
/// centre) and the cell; for a solved fluid also its viscosity, density (or Reynolds number),
/// grid spacing, fluid steps per particle step, the particle time step and the largest disk
/// radius (for the default grid and the stability limits); and the flow's own table
/// `[fluid.<name>]`, which the flow reads and checks itself ([`table_keys`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlowParams<'a> {
    pub shear_rate: f64,
    pub lx: f64,
    pub ly: f64,
    pub viscosity: f64,
    pub density: Option<f64>,
    pub reynolds: Option<f64>,
    pub grid_spacing: Option<f64>,
    pub substeps: u64,
    pub viscous_scheme: Option<crate::fluid::ViscousScheme>,
    pub coupling: Option<crate::fluid::selfinduced::Coupling>,
    pub filter_width: Option<f64>,
    pub dt: f64,
    pub r_max: f64,
    /// The cell's Lees-Edwards offset (its tilt) when the flow is built.
    pub tilt: f64,
    /// `[fluid.<name>]`, when the config gives it.
    pub table: Option<&'a toml::Table>,
}

impl FlowParams<'static> {
    /// The parameters of a prescribed flow (the solved fluid's fields at their defaults).
    pub fn prescribed(shear_rate: f64, lx: f64, ly: f64) -> FlowParams<'static> {
        FlowParams {
            shear_rate,
            lx,
            ly,
            viscosity: 0.0,
            density: None,
            reynolds: None,
            grid_spacing: None,
            substeps: 1,
            viscous_scheme: None,
            coupling: None,
            filter_width: None,
            dt: 0.0,
            r_max: 0.0,
            tilt: 0.0,
            table: None,
        }
    }
}

/// The numbers of a flow's table `[fluid.<name>]` at `keys` (each required, finite and > 0),
/// every other key refused: the component's own validation, its errors naming
/// `fluid.<name>.<key>`.
pub fn table_keys<const N: usize>(
    name: &str,
    table: Option<&toml::Table>,
    keys: [&str; N],
) -> crate::Result<[f64; N]> {
    let key = |k: &str| format!("fluid.{name}.{k}");
    let needs = || {
        let all: Vec<String> = keys.iter().map(|k| format!("`{k}`")).collect();
        format!("[fluid.{name}] takes {}", all.join(", "))
    };
    let Some(table) = table else {
        return Err(crate::Error::config(
            &format!("fluid.{name}"),
            "missing",
            format!("fluid.flow = \"{name}\" needs its table: {}", needs()),
        ));
    };
    if let Some(other) = table.keys().find(|k| !keys.contains(&k.as_str())) {
        return Err(crate::Error::config(
            &key(other),
            "given",
            format!("unknown key: {}", needs()),
        ));
    }
    let mut out = [0.0; N];
    for (o, k) in out.iter_mut().zip(keys) {
        let v = table.get(k).ok_or_else(|| {
            crate::Error::config(&key(k), "missing", format!("required: {}", needs()))
        })?;
        let x = v.as_float().or_else(|| v.as_integer().map(|i| i as f64));
        *o = match x {
            Some(x) if x.is_finite() && x > 0.0 => x,
            _ => {
                return Err(crate::Error::config(
                    &key(k),
                    crate::error::one_line(&v.to_string()),
                    "must be a finite number > 0",
                ));
            }
        };
    }
    Ok(out)
}

/// A flow's own `lanes lammps verify` case as plain values (`crate::lammps::verify` builds
/// it): the flow with its table `table` in a square box of side `box_side` with neighbour
/// skin `skin`; `disks` disks, `big` of them big, scattered without overlap from `seed` and
/// kicked by up to `kick`; `steps` steps with a frame every `every`, the list rebuilt every
/// step; positions and velocities within `tolerance` of LAMMPS.
#[derive(Debug, Clone, Copy)]
pub struct VerifyCase {
    pub about: &'static str,
    pub table: &'static str,
    pub box_side: f64,
    pub skin: f64,
    pub disks: usize,
    pub big: usize,
    pub seed: u64,
    pub kick: f64,
    pub steps: u64,
    pub every: u64,
    pub tolerance: f64,
}

/// One flow of the registry.
pub struct FlowEntry {
    /// The name in configs.
    pub name: &'static str,
    /// One line: the formula.
    pub about: &'static str,
    /// The boundaries the flow runs with.
    pub boundaries: &'static [BoundaryKind],
    /// Build the flow for a config's parameters (an error names the config key).
    pub build: fn(&FlowParams<'_>) -> crate::Result<Box<dyn Flow>>,
    /// Whether it is a solved fluid (which takes the keys `fluid.density`, `fluid.reynolds`,
    /// `fluid.grid_spacing`, `fluid.substeps`).
    pub solved: bool,
    /// The flow's own `lanes lammps verify` case, if it has one (its name is the flow's).
    pub lammps_case: Option<VerifyCase>,
    /// The flow's own table `[fluid.<name>]`, as an example of it (the tests build the flow
    /// with it); None: the flow takes no table, and one given is refused.
    pub table: Option<&'static str>,
}

impl FlowEntry {
    /// Build the flow for `p`, refusing a table for a flow that takes none.
    pub fn build_with(&self, p: &FlowParams<'_>) -> crate::Result<Box<dyn Flow>> {
        if self.table.is_none() && p.table.is_some() {
            return Err(crate::Error::config(
                &format!("fluid.{}", self.name),
                "a table",
                format!("fluid.flow = \"{}\" takes no table of its own", self.name),
            ));
        }
        (self.build)(p)
    }
}

/// Every flow, by its config name.
pub const REGISTRY: &[FlowEntry] = &[
    rest::ENTRY,
    shear::ENTRY,
    poiseuille::ENTRY,
    couette::ENTRY,
    oscillatory_shear::ENTRY,
    navier_stokes::CHANNEL,
    navier_stokes::COUETTE,
    navier_stokes::PERIODIC,
    navier_stokes::LEES_EDWARDS,
];

/// The registry's flow of this name.
pub fn lookup(name: &str) -> Option<&'static FlowEntry> {
    REGISTRY.iter().find(|e| e.name == name)
}

/// The registry's names, for messages.
pub fn names() -> String {
    let names: Vec<String> = REGISTRY.iter().map(|e| format!("\"{}\"", e.name)).collect();
    names.join(", ")
}

/// u_x of `flow` at a point at time `t` as a function (the profile looked up once; a field
/// asked at the point).
pub fn u_x_at(flow: &dyn Flow, t: f64) -> impl Fn(Vec2) -> f64 + '_ {
    let profile = flow.profile();
    move |x| match profile {
        Some(p) => p.velocity(x.y, t),
        None => flow.velocity(x, t).x,
    }
}

/// u_x of `flow` at height y and time t: its profile's, or for a field u_x at x = 0.
pub fn velocity_x(flow: &dyn Flow, y: f64, t: f64) -> f64 {
    u_of_y(flow, t)(y)
}

/// u_x(y) of `flow` at time `t` as a function (the profile looked up once): see
/// [`velocity_x`].
pub fn u_of_y(flow: &dyn Flow, t: f64) -> impl Fn(f64) -> f64 + '_ {
    let profile = flow.profile();
    move |y| match profile {
        Some(p) => p.velocity(y, t),
        None => flow.velocity(Vec2::new(0.0, y), t).x,
    }
}

/// The largest |u_x| of `flow` at height y over the run: a profile's over all time, a field's
/// now (at `t`).
pub fn max_velocity_x(flow: &dyn Flow, y: f64, t: f64) -> f64 {
    match flow.profile() {
        Some(p) => p.max_velocity(y),
        None => flow.velocity(Vec2::new(0.0, y), t).x.abs(),
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// The checks every flow passes: u(x, t) is its profile where it has one, the shear rate is
    /// the profile's slope (by central differences) and bounded by the maximum; a solved fluid
    /// (no profile) starts as its reference profile at the grid's rows and is refused by LAMMPS.
    pub fn check_flow(flow: &dyn Flow, ly: f64) {
        if flow.profile().is_none() {
            assert!(flow.lammps().is_err() && flow.fluid().is_some());
            if let Some(p) = flow.reference_profile() {
                let u = flow.velocity(Vec2::new(0.0, 0.5 * ly), 0.0).x;
                assert!(
                    (u - p.velocity(0.5 * ly, 0.0)).abs() < 1e-3 * p.amplitude.max_abs() + 1e-12
                );
            }
            return;
        }
        let h = 1e-5 * ly;
        for k in 1..20 {
            let y = ly * k as f64 / 20.0;
            let t = 7.0 * k as f64;
            let u = flow.velocity(Vec2::new(3.0, y), t);
            if let Some(p) = flow.profile() {
                assert_eq!(
                    u.x,
                    p.velocity(y, t),
                    "{}: u(y) is its profile",
                    flow.name()
                );
                assert_eq!(u.y, 0.0);
            }
            let fd = (flow.velocity(Vec2::new(0.0, y + h), t).x
                - flow.velocity(Vec2::new(0.0, y - h), t).x)
                / (2.0 * h);
            let rate = flow.shear_rate(y, t);
            assert!(
                (fd - rate).abs() <= 1e-7 * (1.0 + rate.abs()),
                "{}: du/dy {rate} against {fd} at y = {y}",
                flow.name()
            );
            assert!(rate.abs() <= flow.max_shear_rate() * (1.0 + 1e-12));
        }
    }

    #[test]
    fn every_registry_flow_builds_and_passes_the_common_checks() {
        let mut base = FlowParams::prescribed(0.01, 80.0, 40.0);
        (base.viscosity, base.dt, base.r_max) = (0.01, 0.15, 3.5);
        for e in REGISTRY {
            let table: Option<toml::Table> = e.table.map(|t| toml::from_str(t).unwrap());
            let mut params = base;
            params.table = table.as_ref();
            let flow = e.build_with(&params).unwrap();
            assert_eq!(flow.name(), e.name);
            check_flow(flow.as_ref(), params.ly);
            assert!(lookup(e.name).is_some());
        }
        assert!(lookup("vortex").is_none());
    }

    #[test]
    fn shapes_print_as_lammps_evaluates_them() {
        assert_eq!(Shape::linear(50.0).lammps(), "(y-50)");
        assert_eq!(
            Shape::parabolic(50.0, 100.0).lammps(),
            "(1-((y-50)*0.02)^2)"
        );
        assert_eq!(Shape::FLAT.lammps(), "0");
    }
}
