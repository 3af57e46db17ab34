//! The trajectory: LAMMPS dump frames (`lanes run`'s `trajectory.lammpstrj`), the first before
//! the first step.

use super::apart::{self, Apart};
use super::{Built, Entry, Observer, Setup, Trigger, View};
use crate::boundary::Cell;
use crate::error::Result;
use crate::io::{AtomicFile, FileMark, dump};
use crate::system::System;

/// Appends a frame at the start and at the steps it observes; the file gets its name at the end.
pub struct Trajectory {
    out: AtomicFile,
    /// The thread that writes a frame's text (`%.17g` of six numbers a disk, the costliest
    /// part of a frame) from a copy of the state ([`super::apart`]; None where it is not worth
    /// one or could not be started: then on the run's thread).
    text: Option<Apart<Frame, std::io::Result<()>>>,
    /// The buffers of the last frame.
    spare: Option<Frame>,
    /// A frame is in flight.
    in_flight: bool,
    /// Whether frames are written apart (None: when the process may use more than one CPU).
    apart: Option<bool>,
}

/// A frame to write: a copy of the state, the cell its positions are wrapped into, the step,
/// and the text.
struct Frame {
    state: System,
    wrap: Option<Cell>,
    text: Vec<u8>,
}

impl Frame {
    /// The frame's text.
    fn write(&mut self) -> std::io::Result<()> {
        self.text.clear();
        let step = self.state.step;
        dump::write_frame_in(&mut self.text, &self.state, self.wrap.as_ref(), step)
    }
}

impl Trajectory {
    /// Write the file `out` (under a temporary name until the end).
    pub fn new(out: impl Into<std::path::PathBuf>) -> Trajectory {
        Trajectory {
            out: AtomicFile::new(out),
            text: None,
            spare: None,
            in_flight: false,
            apart: None,
        }
    }

    /// The same trajectory with every frame written on the run's thread (`false`) or on a
    /// thread of its own however many CPUs (`true`).
    pub fn frames_apart(mut self, apart: bool) -> Trajectory {
        self.apart = Some(apart);
        self
    }

    fn frame(&mut self, v: &View) -> Result<()> {
        self.complete()?;
        let wrap = v.dynamics.frame_cell(&v.state.cell);
        let Some(text) = self.text.as_mut() else {
            let sys = v.state;
            return dump::write_frame_in(self.out.writer(), sys, wrap.as_ref(), sys.step)
                .map_err(|e| self.out.err(e));
        };
        let frame = match self.spare.take() {
            Some(mut f) => {
                f.state.clone_from(v.state);
                f.wrap = wrap;
                f
            }
            None => Frame {
                state: v.state.clone(),
                wrap,
                text: vec![],
            },
        };
        text.send(frame);
        self.in_flight = true;
        Ok(())
    }

    /// Append the frame in flight, if any.
    fn complete(&mut self) -> Result<()> {
        let Some(text) = self.text.as_mut().filter(|_| self.in_flight) else {
            return Ok(());
        };
        self.in_flight = false;
        let (frame, written) = text.receive();
        let out = &mut self.out;
        let appended = written.and_then(|()| out.writer().write_all(&frame.text));
        self.spare = Some(frame);
        appended.map_err(|e| self.out.err(e))
    }

    /// The frames' thread, where it is worth one.
    fn prepare(&mut self) {
        if self.text.is_none() && self.apart.unwrap_or_else(apart::worth_a_thread) {
            self.text = Apart::start("lanes-frames", Frame::write);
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
        self.out.start()?;
        self.prepare();
        self.frame(v)
    }
    fn save(&mut self, _v: &View) -> Result<Option<String>> {
        self.complete()?;
        crate::checkpoint::to_json(&self.out.mark()?).map(Some)
    }
    fn resume(&mut self, saved: Option<&str>, _v: &View) -> Result<()> {
        let mark: FileMark = super::saved_state(self.name(), saved)?;
        self.out.resume(&mark)?;
        self.prepare();
        Ok(())
    }
    fn observe(&mut self, v: &View) -> Result<()> {
        self.frame(v)
    }
    fn end(&mut self, _v: &View) -> Result<()> {
        self.complete()?;
        self.out.writer().flush().map_err(|e| self.out.err(e))?;
        self.out.finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Frames written on their own thread are the bytes of frames written on the run's
    /// thread.
    #[test]
    fn the_frames_thread_changes_no_byte() {
        let [apart, inline] = apart::both_ways(90, 20, |path, apart| {
            Box::new(Trajectory::new(path).frames_apart(apart))
        });
        let frames = String::from_utf8_lossy(&apart.0)
            .matches("ITEM: TIMESTEP")
            .count();
        assert_eq!(frames, 6);
        assert!(apart.0 == inline.0, "the frames differ");
    }
}
