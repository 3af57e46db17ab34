//! Time integrators and the Lees-Edwards tilt schedule they drive.
//!
//! An integrator has `setup` (forces of the initial state) and `step`; the system and the force
//! field are passed in, never owned, with the clock that moves the Lees-Edwards boundary, which
//! the integrator chooses ([`Integrator::tilt_schedule`]). Three integrators:
//! - [`Gear`]: the paper's fourth-order (five-value) Gear predictor-corrector, with the exact
//!   Lees-Edwards offset gdot L t at the time of each force evaluation;
//! - [`VelocityVerlet`]: velocity Verlet in LAMMPS's `fix nve` order, with the exact offset;
//! - [`LammpsVerlet`]: the same steps with LAMMPS's `fix deform` schedule (tilt set at the end
//!   of a step, so forces of step n see the tilt of step n-1; flips on the next step), which
//!   reproduces LAMMPS's trajectories to rounding.

mod gear;
mod lammps_verlet;
mod schedule;
mod verlet;

pub use gear::Gear;
pub use lammps_verlet::LammpsVerlet;
pub use schedule::TiltSchedule;
pub use verlet::VelocityVerlet;

use crate::flow::Rate;
use crate::model::ForceField;
use crate::params::Tuning;
use crate::system::System;

/// The forces and the clock that moves the boundary, handed to every step.
#[derive(Debug, Clone)]
pub struct Dynamics {
    pub forces: ForceField,
    pub schedule: TiltSchedule,
    /// Time step.
    pub dt: f64,
    /// Steps between spatial re-sorts of the particles in memory by [`Integrator::advance`]
    /// (0: never; LAMMPS's `atom_modify sort` does the same, every 1000 steps by default).
    pub sort_every: u64,
}

impl Dynamics {
    /// How a trajectory frame shows the disks of a state in `cell`: as held (None) when the list
    /// follows LAMMPS's rebuild rule, as LAMMPS's dumps show its atoms (some outside the cell
    /// between two builds); else wrapped into the cell of the step's forces (the tilt LAMMPS
    /// wraps with: see [`TiltSchedule::forces_cell`]).
    pub fn frame_cell(&self, cell: &crate::boundary::Cell) -> Option<crate::boundary::Cell> {
        match self.forces.list.rule {
            crate::neighbor::RebuildRule::Lammps { .. } => None,
            _ => Some(self.schedule.forces_cell(cell)),
        }
    }
}

/// The evolving part of [`Dynamics`] in a checkpoint.
#[derive(serde::Serialize, serde::Deserialize)]
struct SavedDynamics {
    schedule: TiltSchedule,
    dt: f64,
    sort_every: u64,
    forces: Box<serde_json::value::RawValue>,
}

impl Dynamics {
    /// The tilt schedule, the force field's evolving state ([`ForceField::save`]), and the time
    /// step and sort interval (which a resumed run checks against its config), as JSON.
    pub fn save(&self) -> crate::error::Result<Box<serde_json::value::RawValue>> {
        crate::checkpoint::raw_json(&SavedDynamics {
            schedule: self.schedule.clone(),
            dt: self.dt,
            sort_every: self.sort_every,
            forces: self.forces.save()?,
        })
    }

    /// Take back what [`save`](Self::save) gave, for the checkpoint's state `sys`.
    pub fn restore(&mut self, json: &str, sys: &System) -> Result<(), String> {
        let saved: SavedDynamics = crate::checkpoint::from_json(json)?;
        if (saved.dt, saved.sort_every) != (self.dt, self.sort_every) {
            return Err(format!(
                "dt {} and sort_every {} differ from the config's {} and {}",
                saved.dt, saved.sort_every, self.dt, self.sort_every
            ));
        }
        if std::mem::discriminant(&saved.schedule) != std::mem::discriminant(&self.schedule) {
            return Err("the boundary's tilt schedule is of another kind than the config's".into());
        }
        self.forces.restore(saved.forces.get(), sys)?;
        self.schedule = saved.schedule;
        Ok(())
    }
}

/// A time integrator.
pub trait Integrator: Send {
    /// Prepare for stepping from the current state (computes the initial forces).
    fn setup(&mut self, sys: &mut System, dyn_: &mut Dynamics);
    /// Advance one step of `dyn_.dt`.
    fn step(&mut self, sys: &mut System, dyn_: &mut Dynamics);
    /// One step, after which another step follows unless `sync`: without `sync` the
    /// integrator may leave work to the next step (velocities then are not those of the step).
    fn step_then(&mut self, sys: &mut System, dyn_: &mut Dynamics, sync: bool) {
        let _ = sync;
        self.step(sys, dyn_);
    }
    /// Name for reports.
    fn name(&self) -> &'static str;
    /// Why this integrator's arithmetic cannot take steps of `dt` (a finite dt > 0), in words
    /// for the config key's error; None when it can.
    fn refuses_time_step(&self, dt: f64) -> Option<String> {
        let _ = dt;
        None
    }
    /// Move the integrator's per-particle state as [`System::reorder`] moves the particles.
    fn reorder(&mut self, order: &[u32], tuning: &Tuning);

    /// Its own state between steps (per-disk derivatives, a kick left to the next step) as
    /// JSON, for a checkpoint.
    fn save(&self) -> crate::error::Result<String>;

    /// Take back the state [`save`](Self::save) gave for the checkpoint's state `sys` (the
    /// error says why it does not fit: another number of disks, a non-finite value).
    fn restore(&mut self, json: &str, sys: &System) -> Result<(), String>;

    /// The clock of a Lees-Edwards boundary sheared at rate `gdot` (in time) over a run of
    /// `steps` steps of `dt` from the current state (sets `sys.cell.tilt_rate`): the exact
    /// offset unless the integrator steps as LAMMPS does.
    fn tilt_schedule(&self, sys: &mut System, gdot: Rate, dt: f64, steps: u64) -> TiltSchedule {
        let _ = (dt, steps);
        TiltSchedule::exact(sys, gdot)
    }

    /// One step, then, every `sort_every` steps, renumber the particles along a space-filling
    /// curve ([`System::spatial_order`]): the system, this integrator's per-particle state and
    /// the force field follow the same order, and the neighbour list is rebuilt on the next
    /// step. Trajectories are those of [`step`](Self::step) up to rounding (sums of forces
    /// in another order).
    fn advance(&mut self, sys: &mut System, d: &mut Dynamics) {
        self.advance_by(sys, d, 1);
    }

    /// The work the last step left to the next when it was taken without `sync` ([`Pending`]:
    /// the step's state is the held one plus it, rounded as the integrator rounds it). None
    /// when the state is the step's.
    fn pending(&self) -> Option<Pending<'_>> {
        None
    }

    /// Make the state the step's: the work the last step left to the next, if any (the next
    /// step then begins with its own work only; the same roundings in the same order, so the
    /// trajectory is unchanged to the bit).
    fn sync(&mut self, sys: &mut System, dyn_: &mut Dynamics) {
        let _ = (sys, dyn_);
    }

    /// `steps` times [`advance`](Self::advance), the state whole (velocities at the step) only
    /// at the end: what a caller that observes nothing in between should call.
    fn advance_by(&mut self, sys: &mut System, d: &mut Dynamics, steps: u64) {
        let (_, outcome) = self.advance_checked(sys, d, steps, &mut |_| Ok(false));
        debug_assert!(outcome.is_ok(), "a check that cannot fail failed");
    }

    /// [`advance_by`](Self::advance_by) with `check` called after every step on the state as
    /// it stands ([`Between`]: within the stretch the velocities may lack a pending kick). A
    /// check's error, or its `true` (stop), ends the stretch after that step; the velocities
    /// are made the step's ([`sync`](Self::sync)) whenever this returns. Gives the steps done
    /// and the check's error.
    fn advance_checked(
        &mut self,
        sys: &mut System,
        d: &mut Dynamics,
        steps: u64,
        check: &mut Check,
    ) -> (u64, crate::error::Result<()>) {
        let tuning = d.forces.tuning;
        crate::parallel::keep_awake(sys.len(), &tuning, || {
            for k in 1..=steps {
                self.step_then(sys, d, k == steps);
                crate::parallel::team::step_done();
                if d.sort_every > 0 && sys.step.is_multiple_of(d.sort_every) {
                    let order = sys.spatial_order(&tuning);
                    sys.reorder(&order, &tuning);
                    self.reorder(&order, &tuning);
                    d.forces.reorder(&order);
                }
                let seen = check(Between {
                    step: k,
                    state: sys,
                    dynamics: d,
                    pending: self.pending(),
                });
                if !matches!(seen, Ok(false)) {
                    self.sync(sys, d);
                    return (k, seen.map(|_| ()));
                }
            }
            (steps, Ok(()))
        })
    }
}

/// The state after a step of [`Integrator::advance_checked`]'s stretch, for its check.
pub struct Between<'a> {
    /// The step's index within the stretch (1 for the first).
    pub step: u64,
    pub state: &'a System,
    pub dynamics: &'a Dynamics,
    /// The work the state lacks ([`Integrator::pending`]).
    pub pending: Option<Pending<'a>>,
}

/// What a step taken without `sync` left to the next one: the step's state is the held one
/// plus this, each component rounded as the integrator rounds it.
#[derive(Debug, Clone, Copy)]
pub enum Pending<'a> {
    /// Velocity Verlet's closing half kick, dt/2m per disk: the step's velocities are
    /// v + dtfm f (positions as held).
    Kick(&'a [f64]),
    /// Gear's corrector with the accelerations `acc` it corrects: with da = f/m - a, the
    /// step's positions are x + da k0 and its velocities v + da k1.
    Correction {
        acc: &'a [crate::boundary::Vec2],
        k0: f64,
        k1: f64,
    },
}

impl Pending<'_> {
    /// Disk `i`'s position and velocity at the step, from the held `x`, `v` and its force
    /// `f` and mass `m`, rounded as the pending work rounds them.
    #[inline(always)]
    pub fn step_state(
        &self,
        i: usize,
        x: crate::boundary::Vec2,
        v: crate::boundary::Vec2,
        f: crate::boundary::Vec2,
        m: f64,
    ) -> (crate::boundary::Vec2, crate::boundary::Vec2) {
        match *self {
            Pending::Kick(dtfm) => {
                let mut v = v;
                v.x += dtfm[i] * f.x;
                v.y += dtfm[i] * f.y;
                (x, v)
            }
            Pending::Correction { acc, k0, k1 } => {
                let da = f / m - acc[i];
                (x + da * k0, v + da * k1)
            }
        }
    }
}

/// A check after each step of a stretch: `Ok(true)` stops it, an error ends it.
pub type Check<'c> = dyn FnMut(Between) -> crate::error::Result<bool> + Send + 'c;

/// [`Integrator::save`] and [`Integrator::restore`] for an integrator that is its own state.
macro_rules! state_is_self {
    () => {
        fn save(&self) -> crate::error::Result<String> {
            crate::checkpoint::to_json(self)
        }
        fn restore(&mut self, json: &str, sys: &System) -> Result<(), String> {
            let saved: Self = crate::checkpoint::from_json(json)?;
            saved.fits(sys)?;
            *self = saved;
            Ok(())
        }
    };
}
pub(crate) use state_is_self;

/// Per-disk vectors of an integrator's state read back from a checkpoint: one per disk of
/// `sys`, every value finite.
pub(crate) fn per_disk_fit<T: Copy>(
    name: &str,
    v: &[T],
    sys: &System,
    finite: impl Fn(T) -> bool,
) -> Result<(), String> {
    if v.len() != sys.len() {
        return Err(format!(
            "the integrator's {name} lists {} disks, the state {}",
            v.len(),
            sys.len()
        ));
    }
    if !v.iter().all(|&x| finite(x)) {
        return Err(format!("the integrator's {name} holds a non-finite value"));
    }
    Ok(())
}

/// Reflect every disk whose surface passed a wall (centre beyond r_i from y = 0 or y = ly) as
/// LAMMPS's `fix wall/reflect` with one wall per species at ylo + r and yhi - r:
/// y -> 2c - y and v_y -> -v_y. Calls `mirror(i)` for each reflected disk. A wall moving along x
/// with velocity U (Couette) gives the same: the reflected velocity relative to the wall plus
/// the wall's, (v_x - U, -v_y) + (U, 0), is (v_x, -v_y).
pub fn reflect_walls(sys: &mut System, mut mirror: impl FnMut(usize)) {
    if sys.cell.y_periodic {
        return;
    }
    let ly = sys.cell.ly;
    for i in 0..sys.len() {
        let r = sys.radius[i];
        let lo = 0.0 + r;
        let hi = ly - r;
        let y = &mut sys.pos[i].y;
        if *y < lo {
            *y = lo + (lo - *y);
            sys.vel[i].y = -sys.vel[i].y;
            mirror(i);
        }
        let y = &mut sys.pos[i].y;
        if *y > hi {
            *y = hi - (*y - hi);
            sys.vel[i].y = -sys.vel[i].y;
            mirror(i);
        }
    }
}
