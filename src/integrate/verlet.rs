//! Velocity Verlet in LAMMPS's order (`fix nve`): v += dt/2 f/m; x += dt v; walls; forces from
//! x(n+1) and the half-step velocity (wrapping and rebuilding the list when it needs it, as
//! LAMMPS on its reneighbouring steps); v += dt/2 f/m.

use super::{Dynamics, Integrator, reflect_walls};
use crate::boundary::Vec2;
use crate::system::System;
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
        let kick_drift = |((x, v), (f, dtfm)): ((&mut Vec2, &mut Vec2), (&Vec2, &f64))| {
            let dtfm = *dtfm;
            v.x += dtfm * f.x;
            v.y += dtfm * f.y;
            x.x += dtv * v.x;
            x.y += dtv * v.y;
        };
        if par {
            sys.pos
                .par_iter_mut()
                .zip(sys.vel.par_iter_mut())
                .zip(sys.force.par_iter().zip(self.dtfm.par_iter()))
                .for_each(kick_drift);
        } else {
            sys.pos
                .iter_mut()
                .zip(sys.vel.iter_mut())
                .zip(sys.force.iter().zip(self.dtfm.iter()))
                .for_each(kick_drift);
        }
        reflect_walls(sys, |_| {});
        let n = sys.step + 1;
        d.schedule.before_forces(sys, n, d.dt);
        d.forces.compute(sys);
        let kick = |(v, (f, dtfm)): (&mut Vec2, (&Vec2, &f64))| {
            let dtfm = *dtfm;
            v.x += dtfm * f.x;
            v.y += dtfm * f.y;
        };
        if par {
            sys.vel
                .par_iter_mut()
                .zip(sys.force.par_iter().zip(self.dtfm.par_iter()))
                .for_each(kick);
        } else {
            sys.vel
                .iter_mut()
                .zip(sys.force.iter().zip(self.dtfm.iter()))
                .for_each(kick);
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
