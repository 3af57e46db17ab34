//! Velocity Verlet in LAMMPS's order (`fix nve`): v += dt/2 f/m; x += dt v; walls; forces from
//! x(n+1) and the half-step velocity (wrapping and rebuilding the list when it needs it, as
//! LAMMPS on its reneighbouring steps); v += dt/2 f/m.
//!
//! Within [`Integrator::advance_by`] the closing half kick of a step is folded into the opening
//! one of the next, v = (v + dt/2 f/m) + dt/2 f/m in one pass over the disks (the same two
//! roundings in the same order, so trajectories are bit-identical); velocities are at the step
//! whenever `advance_by` returns.

use super::{Dynamics, Integrator, reflect_walls};
use crate::boundary::Vec2;
use crate::parallel;
use crate::params::Tuning;
use crate::system::System;

/// Velocity Verlet; the tilt schedule of [`Dynamics`] decides exact or LAMMPS-lagged shear.
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub struct VelocityVerlet {
    /// dtf/m_i with dtf = dt/2, per disk (the same division as LAMMPS's `fix nve`, made once:
    /// masses do not change within a stage).
    dtfm: Vec<f64>,
    /// The dt `dtfm` was made for.
    dt: f64,
    /// The last step left out its closing half kick (the next one begins with it).
    kick_pending: bool,
}

impl VelocityVerlet {
    /// Whether a Verlet state read back fits `sys`: dt/2m of every disk, positive and finite.
    pub(crate) fn fits(&self, sys: &System) -> Result<(), String> {
        super::per_disk_fit("dt/2m", &self.dtfm, sys, |x: f64| x.is_finite() && x > 0.0)
    }

    /// dt/2m of every disk for the step `dt`.
    fn make_dtfm(&mut self, sys: &System, dt: f64) {
        let dtf = 0.5 * dt;
        self.dtfm = sys.mass.iter().map(|m| dtf / m).collect();
        self.dt = dt;
    }
}

/// The form in [`KickDrift::go`] that leaves the forces alone (walls: the drag follows the
/// reflections).
const KEEP_FORCE: u8 = u8::MAX;

/// The opening of a step over a run of disks: v += dt/2 f/m (twice when the last step's closing
/// kick was left to it), x += dt v, and, with a `drag`, f = the drag at the new state.
struct KickDrift<'a> {
    dt: f64,
    twice: bool,
    drag: Option<crate::model::DragKernel<'a>>,
}

/// The arrays of a run of disks that [`KickDrift`] reads and writes.
struct Run<'a> {
    x: &'a mut [Vec2],
    v: &'a mut [Vec2],
    f: &'a mut [Vec2],
    dtfm: &'a [f64],
    kind: &'a [u8],
}

impl KickDrift<'_> {
    /// One plain loop per case, so that each stays tight.
    #[inline(always)]
    fn run(&self, r: Run) {
        let off = crate::model::DragKernel::OFF;
        match (self.drag, self.twice) {
            (None, true) => self.go::<true, KEEP_FORCE>(r, off),
            (None, false) => self.go::<false, KEEP_FORCE>(r, off),
            (Some(d), true) => crate::with_drag_form!(d.form, F => self.go::<true, F>(r, d)),
            (Some(d), false) => crate::with_drag_form!(d.form, F => self.go::<false, F>(r, d)),
        }
    }

    /// The loop for one case: the forces set to the drag of form `DRAG`, or left alone for
    /// [`KEEP_FORCE`].
    #[inline(always)]
    fn go<const TWICE: bool, const DRAG: u8>(&self, r: Run, drag: crate::model::DragKernel) {
        let dt = self.dt;
        let disks = (r.x.iter_mut().zip(r.v)).zip(r.f.iter_mut().zip(r.dtfm).zip(r.kind));
        // Each disk's values are loaded once and stored once, whole (a vector load of a
        // value just stored as two halves would stall on store forwarding).
        for ((x, v), ((f, &dtfm), &k)) in disks {
            let (mut pos, mut vel, force) = (*x, *v, *f);
            if TWICE {
                vel.x += dtfm * force.x;
                vel.y += dtfm * force.y;
            }
            vel.x += dtfm * force.x;
            vel.y += dtfm * force.y;
            pos.x += dt * vel.x;
            pos.y += dt * vel.y;
            (*x, *v) = (pos, vel);
            if DRAG != KEEP_FORCE {
                *f = drag.at::<DRAG>(k, vel, pos.y);
            }
        }
    }
}

impl VelocityVerlet {
    /// v += dt/2 f/m: the velocities at the step from the forces of the step.
    fn closing_kick(&self, sys: &mut System, tuning: &Tuning) {
        let data = (&mut sys.vel[..], &sys.force[..], &self.dtfm[..]);
        parallel::blocks(tuning, data, |_, (v, f, dtfm)| kick(v, f, dtfm));
    }
}

/// v += dtfm f over a run of disks. (Plain slice arguments, which the compiler knows do not
/// overlap.)
#[inline(always)]
fn kick(v: &mut [Vec2], f: &[Vec2], dtfm: &[f64]) {
    for (v, (f, dtfm)) in v.iter_mut().zip(f.iter().zip(dtfm)) {
        v.x += dtfm * f.x;
        v.y += dtfm * f.y;
    }
}

impl Integrator for VelocityVerlet {
    fn setup(&mut self, sys: &mut System, d: &mut Dynamics) {
        d.forces.compute(sys);
        self.make_dtfm(sys, d.dt);
        self.kick_pending = false;
    }

    fn step(&mut self, sys: &mut System, d: &mut Dynamics) {
        self.step_then(sys, d, true);
    }

    fn step_then(&mut self, sys: &mut System, d: &mut Dynamics, sync: bool) {
        if self.dtfm.len() != sys.len() || self.dt != d.dt {
            assert!(
                !self.kick_pending,
                "dt or the disks changed within advance_by"
            );
            self.make_dtfm(sys, d.dt);
        }
        let twice = std::mem::take(&mut self.kick_pending);
        let tuning = d.forces.tuning;
        // Without walls the same pass starts the next forces from the drag at the new state
        // (walls reflect some disks after it: there the force evaluation sets the drag).
        // The forces of the step's end: the flow at its time (sys.time moves on below).
        let t = sys.time + d.dt;
        let drag = d.forces.fused(t).filter(|_| sys.cell.y_periodic);
        let fused = drag.is_some();
        let pass = KickDrift {
            dt: d.dt,
            twice,
            drag,
        };
        let data = (
            &mut sys.pos[..],
            &mut sys.vel[..],
            &mut sys.force[..],
            &self.dtfm[..],
            &sys.kind[..],
        );
        parallel::blocks(&tuning, data, |_, (x, v, f, dtfm, kind)| {
            pass.run(Run {
                x,
                v,
                f,
                dtfm,
                kind,
            })
        });
        reflect_walls(sys, |_| {});
        let n = sys.step + 1;
        d.schedule.before_forces(sys, n, d.dt);
        d.forces.advance_flow(d.dt);
        d.forces.compute_after_pass(sys, t, fused);
        if sync {
            self.closing_kick(sys, &tuning);
        } else {
            self.kick_pending = true;
        }
        sys.step = n;
        sys.time += d.dt;
        d.schedule.end_of_step(sys, n);
    }

    fn pending(&self) -> Option<super::Pending<'_>> {
        (self.kick_pending).then_some(super::Pending::Kick(&self.dtfm[..]))
    }

    fn sync(&mut self, sys: &mut System, d: &mut Dynamics) {
        if std::mem::take(&mut self.kick_pending) {
            self.closing_kick(sys, &d.forces.tuning);
        }
    }

    super::state_is_self!();

    fn name(&self) -> &'static str {
        "verlet"
    }

    fn reorder(&mut self, order: &[u32], tuning: &Tuning) {
        if self.dtfm.len() == order.len() {
            crate::system::permute(&mut self.dtfm, order, tuning);
        }
    }
}
