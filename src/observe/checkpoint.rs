//! Checkpoints: the state as JSON (exact) with a LAMMPS data file beside it.

use super::{Observer, View};
use crate::error::Result;
use std::path::PathBuf;

/// Writes `path` (and `path` with the extension `data`) at the steps it observes.
#[derive(Debug, Clone)]
pub struct Checkpoints {
    pub path: PathBuf,
}

impl Observer for Checkpoints {
    fn observe(&mut self, v: &View) -> Result<()> {
        crate::io::write_state(v.state, &self.path)
    }
}
