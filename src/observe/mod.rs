//! Observers of a [`crate::simulation::Simulation`], each called after the steps its
//! [`Trigger`] names: the health check ([`Health`], every step), the last good state
//! ([`LastGood`]), the time series and profiles ([`Sampler`]), the trajectory
//! ([`Trajectory`]), snapshots ([`Snapshots`]) and the solved fluid's record
//! ([`FluidRecorder`]). An observer reads; it never changes the state. What it has gathered
//! (sums, the bytes of its files) goes into a checkpoint ([`Observer::save`]) and comes back
//! when the run is resumed ([`Observer::resume`]), so that the resumed run's files are those of
//! an uninterrupted one.

mod fluid;
mod health;
mod sampler;
mod snapshots;
mod trajectory;

pub use fluid::{FluidRecorder, FluidSummary};
pub use health::{Health, LastGood, check_health};
pub use sampler::{ProfileAccumulator, Sample, Sampler};
pub use snapshots::Snapshots;
pub use trajectory::Trajectory;

use crate::error::Result;
use crate::integrate::Dynamics;
use crate::system::System;

/// An observer's state read back from a checkpoint.
fn saved_state<T: serde::de::DeserializeOwned>(name: &str, saved: Option<&str>) -> Result<T> {
    let text = saved
        .ok_or_else(|| crate::Error::io("checkpoint", format!("holds no state of the {name}")))?;
    crate::checkpoint::from_json(text)
        .map_err(|e| crate::Error::io("checkpoint", format!("the {name}'s state: {e}")))
}

/// [`saved_state`], then `fits` (whether the state fits the run it is resumed into), its
/// refusal reported as the state's.
fn saved_state_fitting<T: serde::de::DeserializeOwned>(
    name: &str,
    saved: Option<&str>,
    fits: impl FnOnce(&T) -> std::result::Result<(), String>,
) -> Result<T> {
    let state = saved_state(name, saved)?;
    fits(&state).map_err(|e| crate::Error::io("checkpoint", format!("the {name}'s state: {e}")))?;
    Ok(state)
}

/// Which steps of a run (1..=steps) an observer is called after.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Trigger {
    /// After every step.
    Always,
    /// After every n-th step (never for n = 0).
    Every(u64),
    /// After every n-th step and after the last (the last only for n = 0).
    EveryAndLast(u64),
}

impl Trigger {
    /// Whether step `k` of a run of `steps` steps fires.
    pub fn fires(&self, k: u64, steps: u64) -> bool {
        match *self {
            Trigger::Always => true,
            Trigger::Every(n) => n > 0 && k.is_multiple_of(n),
            Trigger::EveryAndLast(n) => (n > 0 && k.is_multiple_of(n)) || k == steps,
        }
    }

    /// The first step after `k` that fires (within the run).
    pub fn next_after(&self, k: u64, steps: u64) -> Option<u64> {
        let next_multiple = |n: u64| (n > 0).then(|| (k / n + 1) * n);
        let next = match *self {
            Trigger::Always => Some(k + 1),
            Trigger::Every(n) => next_multiple(n),
            Trigger::EveryAndLast(n) => Some(next_multiple(n).map_or(steps, |m| m.min(steps))),
        };
        next.filter(|&m| m <= steps && m > k)
    }
}

/// What an observer sees: the state and dynamics after step `step` of a run of `steps`.
pub struct View<'a> {
    pub state: &'a System,
    pub dynamics: &'a Dynamics,
    /// Steps of this run done (0 before the first).
    pub step: u64,
    /// Steps of this run.
    pub steps: u64,
}

/// An observer of a run.
pub trait Observer: Send {
    /// Called once before the run's first step.
    fn begin(&mut self, view: &View) -> Result<()> {
        let _ = view;
        Ok(())
    }

    /// Called after each step the trigger names; an error stops the run.
    fn observe(&mut self, view: &View) -> Result<()>;

    /// Called once at the end of the run, also after an error (to complete files).
    fn end(&mut self, view: &View) -> Result<()> {
        let _ = view;
        Ok(())
    }

    /// Its name in a checkpoint (which checks that a resumed run has the same observers).
    fn name(&self) -> &'static str {
        std::any::type_name::<Self>()
    }

    /// What it has gathered up to the checkpoint after step `view.step`, as JSON, with its
    /// files flushed to the disk and marked ([`crate::io::FileMark`]); `None` when it keeps
    /// nothing.
    fn save(&mut self, view: &View) -> Result<Option<String>> {
        let _ = view;
        Ok(None)
    }

    /// Continue from a checkpoint, instead of [`begin`](Self::begin): `saved` is what
    /// [`save`](Self::save) returned, `view` the checkpoint's state.
    fn resume(&mut self, saved: Option<&str>, view: &View) -> Result<()> {
        let _ = (saved, view);
        Ok(())
    }

    /// Whether it reads the whole contact statistics (virial, elastic energy), which the steps
    /// it observes then gather.
    fn reads_contact_stats(&self) -> bool {
        false
    }
}

#[cfg(test)]
mod tests {
    use super::Trigger;

    #[test]
    fn triggers_fire_where_they_say_and_find_their_next_step() {
        let steps = 10;
        let fired = |t: Trigger| {
            (1..=steps)
                .filter(|&k| t.fires(k, steps))
                .collect::<Vec<_>>()
        };
        assert_eq!(fired(Trigger::Always).len(), 10);
        assert_eq!(fired(Trigger::Every(4)), vec![4, 8]);
        assert_eq!(fired(Trigger::Every(0)), Vec::<u64>::new());
        assert_eq!(fired(Trigger::EveryAndLast(4)), vec![4, 8, 10]);
        assert_eq!(fired(Trigger::EveryAndLast(0)), vec![10]);
        for t in [
            Trigger::Always,
            Trigger::Every(3),
            Trigger::Every(0),
            Trigger::EveryAndLast(3),
            Trigger::EveryAndLast(0),
        ] {
            let mut walked = vec![];
            let mut k = 0;
            while let Some(n) = t.next_after(k, steps) {
                walked.push(n);
                k = n;
            }
            assert_eq!(walked, fired(t), "{t:?}");
        }
    }
}
