//! Observers of a [`crate::simulation::Simulation`], each called after the steps its
//! [`Trigger`] names: the health check ([`Health`], every step), the last good state
//! ([`LastGood`]), the time series and profiles ([`Sampler`]), the trajectory
//! ([`Trajectory`]), checkpoints ([`Checkpoints`]) and snapshots ([`Snapshots`]). An observer
//! reads; it never changes the state.

mod checkpoint;
mod fluid;
mod health;
mod sampler;
mod snapshots;
mod trajectory;

pub use checkpoint::Checkpoints;
pub use fluid::{FluidRecorder, FluidSummary};
pub use health::{Health, LastGood, check_health};
pub use sampler::{ProfileAccumulator, Sample, Sampler};
pub use snapshots::Snapshots;
pub use trajectory::Trajectory;

use crate::error::Result;
use crate::integrate::Dynamics;
use crate::system::System;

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
            Trigger::Every(n) => n > 0 && k % n == 0,
            Trigger::EveryAndLast(n) => (n > 0 && k % n == 0) || k == steps,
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
