//! The trajectory: LAMMPS dump frames (`lanes run`'s `trajectory.lammpstrj`), the first before
//! the first step.

use super::{Built, Entry, Observer, Setup, Trigger, View};
use crate::error::Result;
use crate::io::{AtomicFile, FileMark, dump};

/// Appends a frame at the start and at the steps it observes; the file gets its name at the end.
pub struct Trajectory {
    out: AtomicFile,
}

impl Trajectory {
    /// Write the file `out` (under a temporary name until the end).
    pub fn new(out: impl Into<std::path::PathBuf>) -> Trajectory {
        Trajectory {
            out: AtomicFile::new(out),
        }
    }

    fn frame(&mut self, v: &View) -> Result<()> {
        let wrap = v.dynamics.frame_cell(&v.state.cell);
        let sys = v.state;
        dump::write_frame_in(self.out.writer(), sys, wrap.as_ref(), sys.step)
            .map_err(|e| self.out.err(e))
    }
}

/// The registry's trajectory: `trajectory.lammpstrj`, a frame every `output.trajectory_every`
/// steps and after the last.
pub const ENTRY: Entry = Entry {
    name: "trajectory",
    appends: &["trajectory.lammpstrj"],
    build: |s: &Setup| -> Result<Built> {
        let t: Box<dyn Observer> = Box::new(Trajectory::new(s.folder.file(ENTRY.appends[0])?));
        Ok(Some((Trigger::EveryAndLast(s.trajectory_every), t)))
    },
};

impl Observer for Trajectory {
    fn name(&self) -> &'static str {
        ENTRY.name
    }
    fn begin(&mut self, v: &View) -> Result<()> {
        self.out.start()?;
        self.frame(v)
    }
    fn save(&mut self, _v: &View) -> Result<Option<String>> {
        crate::checkpoint::to_json(&self.out.mark()?).map(Some)
    }
    fn resume(&mut self, saved: Option<&str>, _v: &View) -> Result<()> {
        let mark: FileMark = super::saved_state(self.name(), saved)?;
        self.out.resume(&mark)
    }
    fn observe(&mut self, v: &View) -> Result<()> {
        self.frame(v)
    }
    fn end(&mut self, _v: &View) -> Result<()> {
        self.out.writer().flush().map_err(|e| self.out.err(e))?;
        self.out.finish()
    }
}
