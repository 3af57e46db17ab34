//! The trajectory: LAMMPS dump frames (`lanes run`'s `trajectory.lammpstrj`), the first before
//! the first step.

use super::apart::Apart;
use super::{Built, Entry, Observer, Setup, Trigger, View};
use crate::boundary::Cell;
use crate::error::Result;
use crate::io::{AtomicFile, FileMark, dump};
use crate::system::System;

/// Appends a frame at the start and at the steps it observes; the file gets its name at the end.
pub struct Trajectory {
    /// The file; with the frames' thread while a frame is in flight.
    out: Option<AtomicFile>,
    /// The thread that writes a frame (`%.17g` of six numbers a disk, the costliest part of
    /// it) from a copy of the state into the file, which it holds meanwhile
    /// ([`super::apart`]; None where it is not worth one or could not be started: then on the
    /// run's thread).
    text: Option<Apart<Frame, std::io::Result<()>>>,
    /// Whether frames are written apart (None: when the process may use more than one CPU).
    apart: Option<bool>,
}

/// A frame to write: a copy of the state, the cell its positions are wrapped into, and the
/// file.
struct Frame {
    state: System,
    wrap: Option<Cell>,
    out: AtomicFile,
}

impl Frame {
    /// Append the frame to the file.
    fn write(&mut self) -> std::io::Result<()> {
        let step = self.state.step;
        let out = self.out.writer();
        dump::write_frame_in(out, &self.state, self.wrap.as_ref(), step)
    }
}

impl Trajectory {
    /// Write the file `out` (under a temporary name until the end).
    pub fn new(out: impl Into<std::path::PathBuf>) -> Trajectory {
        Trajectory {
            out: Some(AtomicFile::new(out)),
            text: None,
            apart: None,
        }
    }

    /// The same trajectory with every frame written on the run's thread (`false`) or on a
    /// thread of its own however many CPUs (`true`).
    pub fn frames_apart(mut self, apart: bool) -> Trajectory {
        self.apart = Some(apart);
        self
    }

    /// The file, back from the frames' thread ([`complete`](Self::complete) first).
    fn file(&mut self) -> &mut AtomicFile {
        self.out
            .as_mut()
            .expect("the file is back from the frames' thread")
    }

    fn frame(&mut self, v: &View) -> Result<()> {
        self.complete()?;
        let wrap = v.dynamics.frame_cell(&v.state.cell);
        let Some(text) = self.text.as_mut() else {
            let sys = v.state;
            let out = self.file();
            let written = dump::write_frame_in(out.writer(), sys, wrap.as_ref(), sys.step);
            return written.map_err(|e| out.err(e));
        };
        let out = self.out.take().expect("back before the next frame");
        text.send(Frame {
            state: v.state.clone(),
            wrap,
            out,
        });
        Ok(())
    }

    /// Take the file back from the frame in flight, if any.
    fn complete(&mut self) -> Result<()> {
        let Some(text) = self.text.as_mut().filter(|_| self.out.is_none()) else {
            return Ok(());
        };
        let (frame, written) = text.receive();
        let out = self.out.insert(frame.out);
        written.map_err(|e| out.err(e))
    }

    /// The frames' thread, where it is worth one.
    fn prepare(&mut self) {
        if self.text.is_none() {
            self.text = Apart::start_if(self.apart, "lanes-frames", Frame::write);
        }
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
        self.file().start()?;
        self.prepare();
        self.frame(v)
    }
    fn save(&mut self, _v: &View) -> Result<Option<String>> {
        self.complete()?;
        crate::checkpoint::to_json(&self.file().mark()?).map(Some)
    }
    fn resume(&mut self, saved: Option<&str>, _v: &View) -> Result<()> {
        let mark: FileMark = super::saved_state(self.name(), saved)?;
        self.file().resume(&mark)?;
        self.prepare();
        Ok(())
    }
    fn observe(&mut self, v: &View) -> Result<()> {
        self.frame(v)
    }
    fn end(&mut self, _v: &View) -> Result<()> {
        self.complete()?;
        let out = self.file();
        out.writer().flush().map_err(|e| out.err(e))?;
        out.finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::observe::apart;

    /// Frames written on their own thread are the bytes of frames written on the run's
    /// thread.
    #[test]
    fn the_frames_thread_changes_no_byte() {
        let runs = apart::both_ways(90, 20, |path, apart| {
            Box::new(Trajectory::new(path).frames_apart(apart))
        });
        let (apart, inline) = (&runs[0], &runs[1]);
        let frames = String::from_utf8_lossy(&apart.0)
            .matches("ITEM: TIMESTEP")
            .count();
        assert_eq!(frames, 6);
        assert!(apart.0 == inline.0, "the frames differ");
    }
}
