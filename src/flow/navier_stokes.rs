//! The solved fluid as a flow: a [`NavierStokes`] field that the disks' drag pushes back on
//! (two-way coupling by point forces, the method of the paper's Navier-Stokes check after
//! Kalthoff and Schwarzer 1995). Three registry entries:
//! - `ns_channel`: walls at rest at y = 0 and L, driven by a uniform body force G (a pressure
//!   gradient) that gives the pure fluid the centre velocity u_c = gdot_{L/4} L / 2 (the
//!   Poiseuille flow's), G = 8 eta u_c / L^2; the counterpart of `poiseuille`;
//! - `ns_couette`: walls moving with -+ gdot L / 2, the counterpart of `couette`;
//! - `ns_periodic`: a doubly periodic box, no driving (for tests and relaxation studies);
//! - `ns_lees_edwards`: shear-periodic in y (Lees-Edwards, `system.boundary = "lees_edwards"`),
//!   driven by the boundary alone, the counterpart of `shear` ([`crate::fluid::shear`]); it
//!   starts as the pure shear gdot (y - L_y / 2), the image above offset by the cell's tilt.
//!
//! The fluid starts as the pure fluid's laminar profile. Its density is `fluid.density`, or
//! follows from `fluid.reynolds`, Re = rho u_c (L/2) / eta: the pure fluid's centre velocity
//! (the walls' speed for Couette and Lees-Edwards, gdot L / 2) and the half-width. Its viscosity is the drag's, `eta`. The
//! grid's cells are squares of side `fluid.grid_spacing` (default: about the largest disk
//! radius, L_y / round(L_y / r_max)), which must divide both box sides. The fluid takes
//! `fluid.substeps` steps per particle step; the limits: advective CFL u dt_f / h <= 0.5, and
//! the drag's relaxation of a cell dt_f 6 pi eta r_max / (rho h^2) <= 0.5. The viscous term is
//! explicit (Adams-Bashforth 2, no Helmholtz solves) when nu dt_f / h^2 <= 0.1, else
//! Crank-Nicolson; `fluid.viscous_scheme` (`explicit`, `crank_nicolson`) chooses.
//! (The paper's channel: nu dt_f / h^2 = 4.5e-4.)
//!
//! `fluid.coupling`: `uncorrected` (default, bilinear on the cell: the paper's kind),
//! `undisturbed` (the disk's own disturbance removed, `crate::fluid::selfinduced`) or
//! `filtered` (over a kernel of half-width `fluid.filter_width`, `crate::fluid::filter`; the
//! relaxation limit then takes the kernel's area, h^2 over the product of its axes' sums of
//! squared weights, instead of h^2).
//!
//! LAMMPS has no 2D Navier-Stokes fluid: exporting a config with a solved fluid is refused.

use super::{DragInput, Flow, FlowEntry, FlowParams, Fluid, Profile, Shape};
use crate::boundary::{BoundaryKind, Vec2};
use crate::error::{Error, Result};
use crate::fluid::filter::Filter;
use crate::fluid::selfinduced::{Coupling, SelfInduced};
use crate::fluid::{
    EXPLICIT_LIMIT, FluidBoundary, FluidParams, NavierStokes, PointForces, ViscousScheme,
};

/// A solved fluid's state in a checkpoint: its fields, the coupling, the disks' histories of
/// their own disturbances.
#[derive(serde::Serialize)]
struct SavedFluid<'a> {
    fluid: &'a NavierStokes,
    coupling: Coupling,
    history: Option<&'a Vec<crate::fluid::selfinduced::Memory>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    filter: Option<Filter>,
}

/// [`SavedFluid`] read back.
#[derive(serde::Deserialize)]
struct LoadedFluid {
    fluid: NavierStokes,
    coupling: Coupling,
    history: Option<Vec<crate::fluid::selfinduced::Memory>>,
    #[serde(default)]
    filter: Option<Filter>,
}

/// The drag's reaction spread onto the fluid's point-force arrays, and the points it was
/// spread from.
#[derive(Debug, Default)]
struct Reaction {
    points: Vec<Vec2>,
    forces: PointForces,
}

/// Which solved flow.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Kind {
    Channel,
    Couette,
    Periodic,
    LeesEdwards,
}

/// The solved fluid and what it was built with.
#[derive(Debug)]
pub struct SolvedFluid {
    pub kind: Kind,
    pub ns: NavierStokes,
    /// Fluid steps per particle step.
    pub substeps: u64,
    /// The pure fluid's centre velocity (channel), the walls' speed (Couette), 0 (periodic).
    pub u_centre: f64,
    /// Re = rho u_c (L/2) / eta.
    pub reynolds: f64,
    /// The reaction the last [`Flow::drag`] spread, for the coupling that follows at the same
    /// points.
    reaction: std::sync::Mutex<Reaction>,
    /// The channel's reference profile's centre velocity: u_c Q / Q_0, Q the fluid's flow
    /// rate and Q_0 that of the laminar profile on the grid's rows (the parabola of the
    /// fluid's flow rate, which the pure fluid's steady state gives exactly), updated after
    /// every step (see [`reference_profile`](Flow::reference_profile)).
    reference_centre: f64,
    /// Q_0.
    laminar_rate: f64,
    /// The undisturbed coupling's removal of each disk's own disturbance (none: the
    /// uncorrected coupling, toward the interpolated velocity).
    pub correction: Option<SelfInduced>,
    /// The disks' drag coefficients of the last drag (for the slip of their memories).
    gammas: std::sync::Mutex<Vec<f64>>,
    /// The filtered coupling's kernel (none: bilinear on the cell).
    pub filter: Option<Filter>,
}

impl Clone for SolvedFluid {
    fn clone(&self) -> Self {
        SolvedFluid {
            kind: self.kind,
            ns: self.ns.clone(),
            substeps: self.substeps,
            u_centre: self.u_centre,
            reynolds: self.reynolds,
            reaction: Default::default(),
            reference_centre: self.reference_centre,
            laminar_rate: self.laminar_rate,
            correction: self.correction.clone(),
            gammas: Default::default(),
            filter: self.filter,
        }
    }
}

impl PartialEq for SolvedFluid {
    fn eq(&self, o: &Self) -> bool {
        (
            self.kind,
            &self.ns,
            self.substeps,
            self.u_centre,
            self.reynolds,
        ) == (o.kind, &o.ns, o.substeps, o.u_centre, o.reynolds)
            && self.correction == o.correction
            && self.filter == o.filter
    }
}

/// The registry's entries.
pub const CHANNEL: FlowEntry = FlowEntry {
    name: "ns_channel",
    about: "Navier-Stokes channel between walls at rest, driven by a body force",
    boundaries: &[BoundaryKind::Walls],
    build: |p| build(p, Kind::Channel),
    solved: true,
    lammps_case: None,
    table: None,
};
/// See [`CHANNEL`].
pub const COUETTE: FlowEntry = FlowEntry {
    name: "ns_couette",
    about: "Navier-Stokes Couette flow between walls moving with -+ gdot L/2",
    boundaries: &[BoundaryKind::Walls],
    build: |p| build(p, Kind::Couette),
    solved: true,
    lammps_case: None,
    table: None,
};
/// See [`CHANNEL`].
pub const PERIODIC: FlowEntry = FlowEntry {
    name: "ns_periodic",
    about: "Navier-Stokes fluid in a doubly periodic box, at rest",
    boundaries: &[BoundaryKind::Periodic],
    build: |p| build(p, Kind::Periodic),
    solved: true,
    lammps_case: None,
    table: None,
};

/// See [`CHANNEL`].
pub const LEES_EDWARDS: FlowEntry = FlowEntry {
    name: "ns_lees_edwards",
    about: "Navier-Stokes simple shear with Lees-Edwards boundaries, driven by the boundary",
    boundaries: &[BoundaryKind::LeesEdwards],
    build: |p| build(p, Kind::LeesEdwards),
    solved: true,
    lammps_case: None,
    table: None,
};

/// The number of cells of side `h` along `l`, when they fit to 1e-9.
fn cells(l: f64, h: f64) -> Option<usize> {
    let n = (l / h).round();
    ((n >= 3.0) && (n * h - l).abs() <= 1e-9 * l).then_some(n as usize)
}

/// Build a solved fluid from a config's parameters, checking its keys and limits.
pub fn build(p: &FlowParams, kind: Kind) -> Result<Box<dyn Flow>> {
    let eta = p.viscosity;
    if !(eta.is_finite() && eta > 0.0) {
        return Err(Error::config(
            "fluid.viscosity",
            eta,
            "a solved fluid needs a finite viscosity > 0",
        ));
    }
    let height = p.ly;
    let u_centre = match kind {
        Kind::Channel | Kind::Couette | Kind::LeesEdwards => p.shear_rate * height / 2.0,
        Kind::Periodic => 0.0,
    };
    let density = density(p, u_centre)?;
    let (h, nx, ny) = grid(p)?;
    let coupling = p.coupling.unwrap_or_default();
    if kind == Kind::LeesEdwards && coupling == Coupling::Undisturbed {
        return Err(Error::config(
            "fluid.coupling",
            format!("\"{}\"", coupling.name()),
            "fluid.flow = \"ns_lees_edwards\" is coupled \"uncorrected\" or \"filtered\" \
             (the undisturbed coupling's measured responses are built for walls and periodic \
             boxes)",
        ));
    }
    let filter = filter(p, coupling, h)?;
    // The area a filtered disk's force acts on, as its relaxation of the fluid sees it.
    let kernel_area = filter.map(|f| h * h / f.self_weight(h).powi(2));
    let viscous = limits(p, u_centre, density, h, kernel_area)?;
    let (boundary, body_force) = match kind {
        Kind::Channel => (
            FluidBoundary::Walls {
                bottom: 0.0,
                top: 0.0,
            },
            8.0 * eta * u_centre / (height * height),
        ),
        Kind::Couette => (
            FluidBoundary::Walls {
                bottom: -u_centre,
                top: u_centre,
            },
            0.0,
        ),
        Kind::Periodic => (FluidBoundary::Periodic, 0.0),
        Kind::LeesEdwards => (FluidBoundary::Sheared { rate: p.shear_rate }, 0.0),
    };
    let mut ns = NavierStokes::new(FluidParams {
        nx,
        ny,
        h,
        density,
        viscosity: eta,
        body_force: [body_force, 0.0],
        boundary,
        viscous,
    });
    if let (Some(f), Kind::LeesEdwards) = (filter, kind) {
        // The kernel's rows beyond the box: it reaches W / h rows past a point's.
        ns.set_band((f.half_width / h).ceil() as usize + 1);
    }
    match kind {
        // At rest in the frame of the mean shear: the pure shear, exactly.
        Kind::LeesEdwards => ns.set_shift(p.tilt),
        _ => ns.set_profile(|y| laminar(kind, u_centre, height, y)),
    }
    let correction = match coupling {
        Coupling::Undisturbed => Some(
            SelfInduced::cached(&ns.params, p.dt)
                .map_err(|why| Error::config("fluid.coupling", "\"undisturbed\"", why))?,
        ),
        Coupling::Uncorrected | Coupling::Filtered => None,
    };
    let mut fluid = SolvedFluid {
        kind,
        ns,
        substeps: p.substeps,
        u_centre,
        reynolds: density * u_centre * (height / 2.0) / eta,
        reaction: Default::default(),
        reference_centre: u_centre,
        laminar_rate: 0.0,
        correction,
        gammas: Default::default(),
        filter,
    };
    fluid.laminar_rate = fluid.flow_rate();
    fluid.follow_flow_rate();
    Ok(Box::new(fluid))
}

/// The filtered coupling's kernel: `fluid.filter_width` (default twice the largest radius),
/// which must fit the grid; the key is refused with another coupling.
fn filter(p: &FlowParams, coupling: Coupling, h: f64) -> Result<Option<Filter>> {
    match (coupling, p.filter_width) {
        (Coupling::Filtered, w) => {
            let f = Filter {
                half_width: w.unwrap_or(2.0 * p.r_max.max(1.0)),
            };
            let value = match w {
                Some(w) => format!("{w}"),
                None => format!("{} (unset: twice the largest radius)", f.half_width),
            };
            f.check(h, p.lx, p.ly)
                .map_err(|why| Error::config("fluid.filter_width", value, why))?;
            Ok(Some(f))
        }
        (c, Some(w)) => Err(Error::config(
            "fluid.filter_width",
            w,
            format!(
                "applies to fluid.coupling = \"filtered\" only (the coupling is \"{}\")",
                c.name()
            ),
        )),
        (_, None) => Ok(None),
    }
}

/// The fluid's density: `fluid.density`, or from `fluid.reynolds` with the flow's velocity
/// scale `u_centre` (1 when neither is given).
fn density(p: &FlowParams, u_centre: f64) -> Result<f64> {
    let (eta, height) = (p.viscosity, p.ly);
    let density = match (p.density, p.reynolds) {
        (Some(_), Some(re)) => {
            return Err(Error::config(
                "fluid.reynolds",
                re,
                "give either fluid.density or fluid.reynolds, not both",
            ));
        }
        (Some(rho), None) => rho,
        (None, Some(re)) => {
            if !(re.is_finite() && re > 0.0) || u_centre == 0.0 {
                return Err(Error::config(
                    "fluid.reynolds",
                    re,
                    "must be a finite number > 0, for a flow with a velocity scale (fluid.shear_rate > 0)",
                ));
            }
            re * eta / (u_centre * height / 2.0)
        }
        (None, None) => 1.0,
    };
    if !(density.is_finite() && density > 0.0) {
        return Err(Error::config(
            "fluid.density",
            density,
            "must be a finite number > 0",
        ));
    }
    Ok(density)
}

/// The grid: its spacing (`fluid.grid_spacing`, default about the largest radius) and cells,
/// which must divide the box and fit in memory.
fn grid(p: &FlowParams) -> Result<(f64, usize, usize)> {
    let height = p.ly;
    let h = match p.grid_spacing {
        Some(h) if !(h.is_finite() && h > 0.0) => {
            return Err(Error::config(
                "fluid.grid_spacing",
                h,
                "must be a finite number > 0",
            ));
        }
        Some(h) => h,
        None => height / (height / p.r_max.max(1.0)).round().max(3.0),
    };
    let (Some(nx), Some(ny)) = (cells(p.lx, h), cells(p.ly, h)) else {
        return Err(Error::config(
            "fluid.grid_spacing",
            h,
            format!(
                "square cells of this side must divide the box {} x {} into at least 3 x 3 \
                 (give a spacing that divides both sides)",
                p.lx, p.ly
            ),
        ));
    };
    let cells = nx as f64 * ny as f64;
    if let Err(why) = crate::system::fits_in_memory(
        cells * crate::fluid::BYTES_PER_CELL,
        &format!("{} B per cell", crate::fluid::BYTES_PER_CELL),
    ) {
        return Err(Error::config(
            "fluid.grid_spacing",
            h,
            format!("gives a grid of {nx} x {ny} cells, which needs {why}"),
        ));
    }
    Ok((h, nx, ny))
}

/// The stability limits of a fluid step (advective CFL, the drag's relaxation of a cell), and
/// the viscous scheme (explicit within its limit).
fn limits(
    p: &FlowParams,
    u_centre: f64,
    density: f64,
    h: f64,
    kernel_area: Option<f64>,
) -> Result<ViscousScheme> {
    let eta = p.viscosity;
    if p.substeps == 0 {
        return Err(Error::config("fluid.substeps", 0, "must be >= 1"));
    }
    let dt_f = p.dt / p.substeps as f64;
    let cfl = u_centre.abs() * dt_f / h;
    if cfl > 0.5 {
        return Err(Error::config(
            "integrator.dt",
            p.dt,
            format!(
                "the fluid's advective CFL number u dt / (substeps h) = {cfl:.3} exceeds 0.5: \
                 lower integrator.dt or raise fluid.substeps"
            ),
        ));
    }
    let relax = dt_f * 6.0 * std::f64::consts::PI * eta * p.r_max
        / (density * kernel_area.unwrap_or(h * h));
    if relax > 0.5 {
        let what = match kernel_area {
            None => format!(
                "the drag relaxes a fluid cell by dt 6 pi eta r / (rho h^2) = {relax:.3} per \
                 fluid step, above 0.5: lower integrator.dt, raise fluid.substeps, \
                 fluid.density or fluid.grid_spacing"
            ),
            Some(a) => format!(
                "the drag relaxes the fluid under its kernel by dt 6 pi eta r / (rho A) = \
                 {relax:.3} per fluid step (A = {a:.3}, the kernel's area), above 0.5: lower \
                 integrator.dt, raise fluid.substeps, fluid.density or fluid.filter_width"
            ),
        };
        return Err(Error::config("integrator.dt", p.dt, what));
    }
    let nu_number = dt_f * eta / (density * h * h);
    Ok(match p.viscous_scheme {
        Some(ViscousScheme::Explicit) if nu_number > EXPLICIT_LIMIT => {
            return Err(Error::config(
                "fluid.viscous_scheme",
                "\"explicit\"",
                format!(
                    "explicit viscosity needs nu dt / (substeps h^2) <= {EXPLICIT_LIMIT}, here \
                     {nu_number:.3}: use \"crank_nicolson\" (or leave the key unset), lower \
                     integrator.dt or raise fluid.substeps"
                ),
            ));
        }
        Some(s) => s,
        None if nu_number <= EXPLICIT_LIMIT => ViscousScheme::Explicit,
        None => ViscousScheme::CrankNicolson,
    })
}

/// The pure fluid's laminar profile u(y) in a box of height `height`: the channel's parabola
/// 4 u_c y (L - y) / L^2, Couette's line u_c (2 y / L - 1), rest in a periodic box.
pub fn laminar(kind: Kind, u_centre: f64, height: f64, y: f64) -> f64 {
    match kind {
        Kind::Channel => 4.0 * u_centre * y * (height - y) / (height * height),
        Kind::Couette | Kind::LeesEdwards => u_centre * (2.0 * y / height - 1.0),
        Kind::Periodic => 0.0,
    }
}

impl SolvedFluid {
    /// Set the channel's reference centre velocity from the fluid's flow rate (kept when that
    /// is not finite: a fluid gone unstable, which the health check stops).
    fn follow_flow_rate(&mut self) {
        if self.kind == Kind::Channel && self.laminar_rate != 0.0 {
            let centre = self.u_centre * (self.flow_rate() / self.laminar_rate);
            if centre.is_finite() {
                self.reference_centre = centre;
            }
        }
    }
}

impl Flow for SolvedFluid {
    fn name(&self) -> &'static str {
        match self.kind {
            Kind::Channel => CHANNEL.name,
            Kind::Couette => COUETTE.name,
            Kind::Periodic => PERIODIC.name,
            Kind::LeesEdwards => LEES_EDWARDS.name,
        }
    }

    fn boundary_rate(&self) -> Option<super::Rate> {
        let rate = self.ns.shear_rate()?;
        (rate != 0.0).then_some(super::Rate::Constant(rate))
    }

    fn velocity(&self, x: Vec2, _t: f64) -> Vec2 {
        match self.filter {
            Some(f) => self.ns.filtered_velocity(f, x),
            None => self.ns.velocity_at(x),
        }
    }

    fn velocities(&self, pos: &[Vec2], t: f64, out: &mut [Vec2]) {
        if let Some(f) = self.filter {
            return self.ns.filtered_velocities(f, pos, out);
        }
        for (o, x) in out.iter_mut().zip(pos) {
            *o = self.velocity(*x, t);
        }
    }

    fn drag(&self, d: DragInput<'_>, out: &mut [Vec2]) {
        let mut r = self.reaction.lock().unwrap_or_else(|p| p.into_inner());
        let Reaction { points, forces } = &mut *r;
        points.clear();
        points.extend_from_slice(d.pos);
        let gamma = |i: usize| d.gamma[d.kind[i] as usize];
        if let Some(f) = self.filter {
            (self.ns).filtered_drag(f, d.pos, d.vel, gamma, out, forces);
            return;
        }
        (self.ns).drag(d.pos, d.vel, gamma, self.correction.as_ref(), out, forces);
        // The disks' drag coefficients, for the slip their memories follow.
        if self.correction.is_some() {
            let mut g = self.gammas.lock().unwrap_or_else(|p| p.into_inner());
            g.clear();
            g.extend((0..d.pos.len()).map(gamma));
        }
    }

    fn profile(&self) -> Option<Profile> {
        None
    }

    /// The channel: the parabola of the fluid's flow rate, centre velocity u_c Q / Q_0 (Q_0
    /// the flow rate of the laminar profile on the grid's rows, which the pure fluid keeps).
    /// The disks slow the fluid (at the paper's c = 0.6 to about 70% of the pure fluid's flow
    /// rate): against the pure fluid's parabola the list of the paper's run was built 2067
    /// times, twice as often as with the fixed profile (1000); against this one 936 times, and
    /// the run took 2.0 s instead of 2.3 s. Couette: the walls' line. Any profile is correct
    /// for the list, also one that changes from step to step (the list measures the
    /// displacements since its build against the profile of the moment and bounds its shear by
    /// the profile's largest slope).
    fn reference_profile(&self) -> Option<Profile> {
        let height = self.ns.size().1;
        match self.kind {
            Kind::Channel => Some(Profile::steady(
                self.reference_centre,
                Shape::parabolic(0.5 * height, height),
            )),
            Kind::Couette | Kind::LeesEdwards => Some(Profile::steady(
                2.0 * self.u_centre / height,
                Shape::linear(0.5 * height),
            )),
            Kind::Periodic => None,
        }
    }

    /// du_x/dy of the x-averaged field by central differences of the rows (one-sided at the
    /// first and last).
    fn shear_rate(&self, y: f64, _t: f64) -> f64 {
        let m = self.ns.mean_profile();
        let h = self.ns.params.h;
        let j = ((y / h - 0.5).round().max(0.0) as usize).min(m.len() - 1);
        let (a, b) = (j.saturating_sub(1), (j + 1).min(m.len() - 1));
        (m[b] - m[a]) / ((b - a).max(1) as f64 * h)
    }

    fn max_shear_rate(&self) -> f64 {
        let m = self.ns.mean_profile();
        let h = self.ns.params.h;
        m.windows(2)
            .map(|w| ((w[1] - w[0]) / h).abs())
            .fold(0.0, f64::max)
    }

    fn lammps(&self) -> std::result::Result<(), String> {
        Err("LAMMPS has no 2D Navier-Stokes fluid to couple the disks to".into())
    }

    fn fluid(&self) -> Option<&dyn Fluid> {
        Some(self)
    }

    fn fluid_mut(&mut self) -> Option<&mut dyn Fluid> {
        Some(self)
    }
}

impl Fluid for SolvedFluid {
    fn save(&self) -> crate::error::Result<String> {
        let saved = SavedFluid {
            fluid: &self.ns,
            coupling: self.coupling(),
            history: self.correction.as_ref().map(|c| &c.history),
            filter: self.filter,
        };
        crate::checkpoint::to_json(&saved)
    }

    fn restore(&mut self, json: &str) -> std::result::Result<(), String> {
        // A checkpoint of an older lanes holds the fluid alone, with the uncorrected coupling.
        let saved: LoadedFluid = match crate::checkpoint::from_json::<LoadedFluid>(json) {
            Ok(s) => s,
            Err(_) => LoadedFluid {
                fluid: crate::checkpoint::from_json(json)?,
                coupling: Coupling::Uncorrected,
                history: None,
                filter: None,
            },
        };
        if saved.coupling != self.coupling() {
            return Err(format!(
                "the checkpoint's fluid was coupled with fluid.coupling = \"{}\", the config's is \"{}\": set fluid.coupling = \"{}\" to continue it",
                saved.coupling.name(),
                self.coupling().name(),
                saved.coupling.name()
            ));
        }
        if saved.filter != self.filter {
            let w = |f: Option<Filter>| f.map_or(f64::NAN, |f| f.half_width);
            return Err(format!(
                "the checkpoint's fluid was filtered with fluid.filter_width = {}, the config's is {}: set fluid.filter_width = {} to continue it",
                w(saved.filter),
                w(self.filter),
                w(saved.filter)
            ));
        }
        self.ns.restore(saved.fluid)?;
        if let (Some(c), Some(h)) = (self.correction.as_mut(), saved.history) {
            let finite = |m: &crate::fluid::selfinduced::Memory| {
                m.slip
                    .iter()
                    .chain(m.modes.iter().flatten())
                    .all(|x| x.is_finite())
            };
            if !h.iter().all(finite) {
                return Err("the coupling's history holds a number that is not finite".into());
            }
            c.history = h;
        }
        self.follow_flow_rate();
        Ok(())
    }

    fn reorder(&mut self, order: &[u32]) {
        if let Some(c) = self.correction.as_mut() {
            c.reorder(order);
        }
    }

    fn couple(&mut self, pos: &[Vec2], force_on_disks: &[Vec2]) {
        let r = self.reaction.get_mut().unwrap_or_else(|p| p.into_inner());
        if !r.points.is_empty() && r.points == pos {
            // The drag of this evaluation spread its reaction already.
            self.ns.swap_point_forces(&mut r.forces);
            r.points.clear();
        } else {
            self.ns.clear_point_forces();
            let on_fluid = force_on_disks.iter().map(|f| -*f);
            match self.filter {
                Some(filter) => self.ns.add_filtered_forces(filter, pos, on_fluid),
                None => {
                    for (x, f) in pos.iter().zip(on_fluid) {
                        self.ns.add_point_force(*x, f);
                    }
                    self.ns.fold_own_wall_shares();
                }
            }
        }
        // The fluid takes these forces for the next step: into each disk's own history.
        if let Some(c) = self.correction.as_mut() {
            let gamma = self.gammas.get_mut().unwrap_or_else(|p| p.into_inner());
            let g = |i: usize| gamma.get(i).copied().unwrap_or(0.0);
            c.deposit(force_on_disks.iter().map(|f| -*f), g);
        }
    }

    fn advance(&mut self, dt: f64) {
        let dt_f = dt / self.substeps as f64;
        for _ in 0..self.substeps {
            self.ns.step(dt_f);
        }
        self.follow_flow_rate();
    }

    fn check(&self, dt: f64) -> std::result::Result<(), String> {
        let dt_f = dt / self.substeps as f64;
        let cfl = self.ns.cfl(dt_f);
        if !cfl.is_finite() {
            return Err("the fluid's velocity is not finite".into());
        }
        if cfl > 1.0 {
            return Err(format!(
                "the fluid's CFL number reached {cfl:.2} (stable to about 0.5): lower \
                 integrator.dt or raise fluid.substeps"
            ));
        }
        Ok(())
    }

    fn grid(&self) -> &NavierStokes {
        &self.ns
    }

    fn grid_mut(&mut self) -> &mut NavierStokes {
        &mut self.ns
    }

    fn filter_width(&self) -> Option<f64> {
        self.filter.map(|f| f.half_width)
    }

    /// Undisturbed when a correction removes the disks' own disturbances, filtered with a
    /// kernel, else uncorrected.
    fn coupling(&self) -> Coupling {
        match (&self.correction, self.filter) {
            (Some(_), _) => Coupling::Undisturbed,
            (None, Some(_)) => Coupling::Filtered,
            (None, None) => Coupling::Uncorrected,
        }
    }

    fn laminar(&self, y: f64) -> f64 {
        laminar(self.kind, self.u_centre, self.ns.size().1, y)
    }

    /// Channel: 2/3 u_c L; zero otherwise.
    fn laminar_flow_rate(&self) -> f64 {
        let height = self.ns.size().1;
        match self.kind {
            Kind::Channel => 2.0 / 3.0 * self.u_centre * height,
            _ => 0.0,
        }
    }

    fn u_centre(&self) -> f64 {
        self.u_centre
    }

    fn reynolds(&self) -> f64 {
        self.reynolds
    }

    fn substeps(&self) -> u64 {
        self.substeps
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The paper's channel with a time step `dt` and disks of radius `r_max`.
    fn params(dt: f64, r_max: f64, scheme: Option<ViscousScheme>) -> FlowParams<'static> {
        FlowParams {
            shear_rate: 0.01,
            lx: 80.0,
            ly: 40.0,
            viscosity: 0.01,
            density: None,
            reynolds: Some(100.0),
            grid_spacing: None,
            substeps: 1,
            viscous_scheme: scheme,
            coupling: None,
            filter_width: None,
            dt,
            r_max,
            tilt: 0.0,
            table: None,
        }
    }

    fn scheme_of(p: &FlowParams) -> Result<ViscousScheme> {
        let f = build(p, Kind::Channel)?;
        Ok(f.fluid().expect("solved").grid().params.viscous)
    }

    /// Unset, the viscous scheme is explicit within its limit (the paper's channel: nu dt / h^2
    /// = 4.5e-4) and Crank-Nicolson past it; asked for past it, explicit is refused naming the
    /// key. Past the limit the drag's is broken first unless the disks are small (radius 0.05
    /// here; a config's disks have radii >= 1).
    #[test]
    fn the_viscous_scheme_follows_its_limit() {
        assert_eq!(
            scheme_of(&params(0.15, 1.8, None)).unwrap(),
            ViscousScheme::Explicit
        );
        assert_eq!(
            scheme_of(&params(0.15, 1.8, Some(ViscousScheme::CrankNicolson))).unwrap(),
            ViscousScheme::CrankNicolson
        );
        // A light fluid, nu = eta / rho = 10, on cells of 40/11: nu dt / h^2 = 0.113 at dt =
        // 0.15, 0.057 with two substeps.
        let past = FlowParams {
            density: Some(0.001),
            reynolds: None,
            grid_spacing: Some(40.0 / 11.0),
            ..params(0.15, 0.05, None)
        };
        assert_eq!(scheme_of(&past).unwrap(), ViscousScheme::CrankNicolson);
        let e = scheme_of(&FlowParams {
            viscous_scheme: Some(ViscousScheme::Explicit),
            ..past
        })
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("fluid.viscous_scheme") && e.contains("0.113"),
            "{e}"
        );
        let within = FlowParams {
            substeps: 2,
            ..past
        };
        assert_eq!(scheme_of(&within).unwrap(), ViscousScheme::Explicit);
    }
}
