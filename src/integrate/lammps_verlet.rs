//! Velocity Verlet stepped exactly as LAMMPS steps it: the steps of [`VelocityVerlet`] (`fix
//! nve` order, walls after the drift) with LAMMPS's `fix deform xy erate gdot remap v flip yes`
//! schedule for a sheared boundary ([`TiltSchedule::lammps`]: the tilt of step n is set at its
//! end, so the forces of step n see the tilt of step n - 1, and a flip lands on the next step).
//! With the neighbour list on LAMMPS's rebuild rule (`integrator.rebuild = "auto"`) it wraps the
//! disks on LAMMPS's steps too, and reproduces LAMMPS's trajectories to rounding.

use super::{Dynamics, Integrator, TiltSchedule, VelocityVerlet};
use crate::params::Tuning;
use crate::system::System;

/// Velocity Verlet with LAMMPS's `fix deform` clock.
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub struct LammpsVerlet(VelocityVerlet);

impl LammpsVerlet {
    fn fits(&self, sys: &System) -> Result<(), String> {
        self.0.fits(sys)
    }
}

impl Integrator for LammpsVerlet {
    fn setup(&mut self, sys: &mut System, d: &mut Dynamics) {
        self.0.setup(sys, d)
    }
    fn step(&mut self, sys: &mut System, d: &mut Dynamics) {
        self.0.step(sys, d)
    }
    fn step_then(&mut self, sys: &mut System, d: &mut Dynamics, sync: bool) {
        self.0.step_then(sys, d, sync)
    }
    fn pending(&self) -> Option<super::Pending<'_>> {
        self.0.pending()
    }
    fn sync(&mut self, sys: &mut System, d: &mut Dynamics) {
        self.0.sync(sys, d)
    }
    super::state_is_self!();

    fn name(&self) -> &'static str {
        "lammps_verlet"
    }
    fn reorder(&mut self, order: &[u32], tuning: &Tuning) {
        self.0.reorder(order, tuning)
    }
    fn tilt_schedule(
        &self,
        sys: &mut System,
        gdot: crate::flow::Rate,
        dt: f64,
        steps: u64,
    ) -> TiltSchedule {
        TiltSchedule::lammps(sys, gdot, dt, steps)
    }
}
