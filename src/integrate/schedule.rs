//! How the Lees-Edwards tilt evolves in time.

use crate::system::System;

/// The clock of the sheared boundary.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum TiltSchedule {
    /// No shear: the tilt stays as it is.
    Fixed,
    /// Exact offset: tilt_total = start_total + rate * (step - start_step) * dt, reduced to
    /// [-lx/2, lx/2), set before each force evaluation. `rate` = gdot * ly.
    Exact {
        rate: f64,
        start_step: u64,
        start_total: f64,
    },
    /// LAMMPS `fix deform xy erate gdot remap v flip yes` over a run of `end - begin` steps.
    LammpsDeform(Deform),
}

/// State of a LAMMPS `fix deform` (src/fix_deform.cpp) for the xy tilt.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Deform {
    pub begin: u64,
    pub end: u64,
    pub tilt_start: f64,
    pub tilt_stop: f64,
    /// Tilt to flip to at the start of the next step.
    pub pending_flip: Option<f64>,
    /// The tilt of the last force evaluation (the end of a step moves the tilt on after it).
    pub forces_tilt: f64,
}

impl TiltSchedule {
    /// The LAMMPS schedule for a run of `steps` steps of `dt` from the current state of `sys`,
    /// engineering shear rate `gdot`. Sets `sys.cell.tilt_rate` to fix deform's h_rate.
    pub fn lammps(sys: &mut System, gdot: f64, dt: f64, steps: u64) -> TiltSchedule {
        let delt = steps as f64 * dt;
        let tilt_start = sys.cell.tilt;
        let tilt_stop = tilt_start + delt * gdot * sys.cell.ly;
        sys.cell.tilt_rate = if delt != 0.0 {
            (tilt_stop - tilt_start) / delt
        } else {
            0.0
        };
        TiltSchedule::LammpsDeform(Deform {
            begin: sys.step,
            end: sys.step + steps,
            tilt_start,
            tilt_stop,
            pending_flip: None,
            forces_tilt: tilt_start,
        })
    }

    /// The exact schedule starting now, shear rate `gdot`.
    pub fn exact(sys: &mut System, gdot: f64) -> TiltSchedule {
        sys.cell.tilt_rate = gdot * sys.cell.ly;
        TiltSchedule::Exact {
            rate: gdot * sys.cell.ly,
            start_step: sys.step,
            start_total: sys.cell.tilt_total,
        }
    }

    /// Called after the drift of step `n` (the step being completed), before the
    /// force evaluation.
    pub fn before_forces(&mut self, sys: &mut System, n: u64, dt: f64) {
        match self {
            TiltSchedule::Fixed => {}
            TiltSchedule::Exact {
                rate,
                start_step,
                start_total,
            } => {
                let total = *start_total + *rate * ((n - *start_step) as f64 * dt);
                let delta_total = total - sys.cell.tilt_total;
                sys.cell.tilt_total = total;
                let reduced = sys.cell.reduce_tilt(sys.cell.tilt + delta_total);
                sys.set_tilt(reduced);
            }
            TiltSchedule::LammpsDeform(d) => {
                if let Some(t) = d.pending_flip.take() {
                    sys.set_tilt(t);
                }
            }
        }
    }

    /// `cell` as the last force evaluation saw it (LAMMPS wraps atoms with that tilt: compare
    /// with LAMMPS's positions after wrapping in this cell).
    pub fn forces_cell(&self, cell: &crate::boundary::Cell) -> crate::boundary::Cell {
        let mut c = cell.clone();
        if let TiltSchedule::LammpsDeform(d) = self {
            c.tilt = d.forces_tilt;
        }
        c
    }

    /// Called at the end of step `n` (LAMMPS `FixDeform::end_of_step`).
    pub fn end_of_step(&mut self, sys: &mut System, n: u64) {
        let TiltSchedule::LammpsDeform(d) = self else {
            return;
        };
        d.forces_tilt = sys.cell.tilt;
        let mut delta = (n - d.begin) as f64;
        if delta != 0.0 {
            delta /= (d.end - d.begin) as f64;
        }
        let mut target = d.tilt_start + delta * (d.tilt_stop - d.tilt_start);
        sys.cell.tilt_total = target - d.tilt_start;
        // The image of the target nearest to the current tilt.
        let denom = sys.cell.lx;
        let current = sys.cell.tilt / denom;
        while target / denom - current > 0.0 {
            target -= denom;
        }
        while target / denom - current < 0.0 {
            target += denom;
        }
        if (target / denom - 1.0 - current).abs() < (target / denom - current).abs() {
            target -= denom;
        }
        let xprdinv = 1.0 / denom;
        if target * xprdinv < -0.5 {
            d.pending_flip = Some(target + denom);
        } else if target * xprdinv > 0.5 {
            d.pending_flip = Some(target - denom);
        }
        sys.set_tilt(target);
    }
}
