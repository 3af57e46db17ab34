//! The trajectory: LAMMPS dump frames (`lanes run`'s `trajectory.lammpstrj`), the first before
//! the first step.

use super::{Observer, View};
use crate::error::Result;
use crate::io::{AtomicFile, dump};

/// Appends a frame at the start and at the steps it observes; the file gets its name at the end.
pub struct Trajectory {
    out: AtomicFile,
}

impl Trajectory {
    /// Write into `out` (renamed at the end).
    pub fn new(out: AtomicFile) -> Trajectory {
        Trajectory { out }
    }

    fn frame(&mut self, v: &View) -> Result<()> {
        let wrap = v.dynamics.frame_cell(&v.state.cell);
        let sys = v.state;
        dump::write_frame_in(self.out.writer(), sys, wrap.as_ref(), sys.step)
            .map_err(|e| self.out.err(e))
    }
}

impl Observer for Trajectory {
    fn begin(&mut self, v: &View) -> Result<()> {
        self.frame(v)
    }
    fn observe(&mut self, v: &View) -> Result<()> {
        self.frame(v)
    }
    fn end(&mut self, _v: &View) -> Result<()> {
        self.out.writer().flush().map_err(|e| self.out.err(e))?;
        self.out.finish()
    }
}
