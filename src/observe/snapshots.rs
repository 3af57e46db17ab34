//! Snapshots like the paper's Figs. 3 and 4 (`snapshot_initial.png`, then one at each of the
//! figure's strains the run passes: `snapshot_strain_020.png`, ..., and `snapshot_final.png`).

use super::{Built, Entry, Observer, Report, Setup, Trigger, View};
use crate::error::Result;
use crate::io::folder::Folder;
use crate::system::System;

/// Draws the start state, and the state at each strain of `strains` the run reaches.
#[derive(Clone)]
pub struct Snapshots {
    /// The run's folder (each picture listed in its manifest before it is drawn).
    pub folder: Folder,
    /// gdot, for the strain gdot t.
    pub gdot: f64,
    /// The |v_x| drawn black.
    pub v_scale: f64,
    /// The strains to draw at, ascending.
    pub strains: Vec<f64>,
    next: usize,
}

impl Snapshots {
    /// Snapshots into `dir` at the strains of the paper's Figs. 3 and 4: 0, 20, 70, 110, 195, 220.
    pub fn new(folder: Folder, gdot: f64, v_scale: f64) -> Snapshots {
        Snapshots {
            folder,
            gdot,
            v_scale,
            strains: vec![0.0, 20.0, 70.0, 110.0, 195.0, 220.0],
            next: 0,
        }
    }

    /// Draw `sys` to `name` in the folder.
    pub fn draw(&self, sys: &System, name: &str) -> Result<()> {
        let title = format!(
            "gdot*t = {:.1}   delta = {:.4}",
            self.gdot * sys.time,
            crate::analysis::delta(sys)
        );
        crate::plot::snapshot(sys, &self.folder.file(name)?, 800, self.v_scale, &title)
    }
}

/// The registry's snapshots: looked at after every step from shortly before each strain
/// (drawn when it is reached), when pictures are on.
pub const ENTRY: Entry = Entry {
    name: "snapshots",
    appends: &[],
    build: |s: &Setup| -> Result<Built> {
        let snapshots = Snapshots::new(s.folder.clone(), s.shear_rate, s.v_scale);
        let snapshots: Box<dyn Observer> = Box::new(snapshots);
        Ok(s.pictures.then_some((Trigger::Always, snapshots)))
    },
};

impl Observer for Snapshots {
    fn name(&self) -> &'static str {
        ENTRY.name
    }

    fn finish(&mut self, v: &View, _report: &mut Report) -> Result<()> {
        self.draw(v.state, "snapshot_final.png")
    }

    fn save(&mut self, _v: &View) -> Result<Option<String>> {
        crate::checkpoint::to_json(&self.next).map(Some)
    }

    fn resume(&mut self, saved: Option<&str>, _v: &View) -> Result<()> {
        self.next = super::saved_state(self.name(), saved)?;
        Ok(())
    }

    fn begin(&mut self, v: &View) -> Result<()> {
        let strain = self.gdot * v.state.time;
        while self.next < self.strains.len() && self.strains[self.next] <= strain + 1e-9 {
            self.next += 1;
        }
        self.draw(v.state, "snapshot_initial.png")
    }

    /// Two steps before the next strain by the time step (against the rounding of the
    /// accumulated time; it is then looked at after every step until it is reached), never
    /// when no strain is left or nothing shears.
    fn next_needed(&self, k: u64, state: &System, dt: f64) -> u64 {
        match self.strains.get(self.next) {
            Some(&strain) if self.gdot > 0.0 => {
                let ahead = ((strain - 1e-9) / self.gdot - state.time) / dt;
                // (A float cast saturates; NaN gives 0.)
                k.saturating_add(((ahead.floor() as u64).saturating_sub(2)).max(1))
            }
            _ => u64::MAX,
        }
    }

    fn observe(&mut self, v: &View) -> Result<()> {
        let strain = self.gdot * v.state.time;
        if self.next < self.strains.len() && strain >= self.strains[self.next] - 1e-9 {
            let name = format!("snapshot_strain_{:03}.png", self.strains[self.next] as u64);
            self.draw(v.state, &name)?;
            self.next += 1;
        }
        Ok(())
    }
}
