//! Velocity Verlet in LAMMPS's order (`fix nve`): v += dt/2 f/m; x += dt v; walls; forces from
//! x(n+1) and the half-step velocity (wrapping and rebuilding the list when it needs it, as
//! LAMMPS on its reneighbouring steps); v += dt/2 f/m.

use super::{Dynamics, Integrator, reflect_walls};
use crate::boundary::Vec2;
use crate::system::{BLOCK, System};
use rayon::prelude::*;

/// Velocity Verlet; the tilt schedule of [`Dynamics`] decides exact or LAMMPS-lagged shear.
#[derive(Debug, Clone, Default)]
pub struct VelocityVerlet {
    /// dtf/m_i with dtf = dt/2, per disk (the same division as LAMMPS's `fix nve`, made once:
    /// masses do not change within a stage).
    dtfm: Vec<f64>,
    /// The dt `dtfm` was made for.
    dt: f64,
}

impl VelocityVerlet {
    /// dt/2m of every disk for the step `dt`.
    fn make_dtfm(&mut self, sys: &System, dt: f64) {
        let dtf = 0.5 * dt;
        self.dtfm = sys.mass.iter().map(|m| dtf / m).collect();
        self.dt = dt;
    }
}

impl Integrator for VelocityVerlet {
    fn setup(&mut self, sys: &mut System, d: &mut Dynamics) {
        d.forces.compute(sys);
        self.make_dtfm(sys, d.dt);
    }

    fn step(&mut self, sys: &mut System, d: &mut Dynamics) {
        if self.dtfm.len() != sys.len() || self.dt != d.dt {
            self.make_dtfm(sys, d.dt);
        }
        let dtv = d.dt;
        let par = crate::system::parallel(sys.len());
        // Without walls the same pass starts the next forces from the drag at the new state
        // (walls reflect some disks after it: there the force evaluation sets the drag).
        let drag_here = sys.cell.y_periodic;
        {
            let drag = d.forces.drag_on();
            // Plain loops over runs of disks; the parallel path hands each thread blocks of them.
            let kick_drift =
                |x: &mut [Vec2], v: &mut [Vec2], f: &mut [Vec2], dtfm: &[f64], k: &[u8]| {
                    let disks = x.iter_mut().zip(v).zip(f.iter_mut().zip(dtfm).zip(k));
                    for ((x, v), ((f, dtfm), k)) in disks {
                        v.x += dtfm * f.x;
                        v.y += dtfm * f.y;
                        x.x += dtv * v.x;
                        x.y += dtv * v.y;
                        if drag_here {
                            *f = drag(*k as usize, *v, x.y);
                        }
                    }
                };
            if par {
                (sys.pos
                    .par_chunks_mut(BLOCK)
                    .zip(sys.vel.par_chunks_mut(BLOCK)))
                .zip(
                    sys.force
                        .par_chunks_mut(BLOCK)
                        .zip(self.dtfm.par_chunks(BLOCK)),
                )
                .zip(sys.kind.par_chunks(BLOCK))
                .for_each(|(((x, v), (f, m)), k)| kick_drift(x, v, f, m, k));
            } else {
                kick_drift(
                    &mut sys.pos,
                    &mut sys.vel,
                    &mut sys.force,
                    &self.dtfm,
                    &sys.kind,
                );
            }
        }
        reflect_walls(sys, |_| {});
        let n = sys.step + 1;
        d.schedule.before_forces(sys, n, d.dt);
        if drag_here {
            d.forces.compute_from_drag(sys);
        } else {
            d.forces.compute(sys);
        }
        let kick = |v: &mut [Vec2], f: &[Vec2], dtfm: &[f64]| {
            for (v, (f, dtfm)) in v.iter_mut().zip(f.iter().zip(dtfm)) {
                v.x += dtfm * f.x;
                v.y += dtfm * f.y;
            }
        };
        if par {
            (sys.vel.par_chunks_mut(BLOCK))
                .zip(sys.force.par_chunks(BLOCK).zip(self.dtfm.par_chunks(BLOCK)))
                .for_each(|(v, (f, m))| kick(v, f, m));
        } else {
            kick(&mut sys.vel, &sys.force, &self.dtfm);
        }
        sys.step = n;
        sys.time += d.dt;
        d.schedule.end_of_step(sys, n);
    }

    fn name(&self) -> &'static str {
        "verlet"
    }

    fn reorder(&mut self, order: &[u32]) {
        if self.dtfm.len() == order.len() {
            crate::system::permute(&mut self.dtfm, order);
        }
    }
}
