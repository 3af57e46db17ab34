//! Observers of a [`crate::simulation::Simulation`], each called after the steps its
//! [`Trigger`] names: the health check ([`Health`], every step), the last good state
//! ([`LastGood`]), the time series and profiles ([`Sampler`]), the trajectory
//! ([`Trajectory`]), snapshots ([`Snapshots`]) and the solved fluid's record
//! ([`FluidRecorder`]). An observer reads; it never changes the state. What it has gathered
//! (sums, the bytes of its files) goes into a checkpoint ([`Observer::save`]) and comes back
//! when the run is resumed ([`Observer::resume`]), so that the resumed run's files are those of
//! an uninterrupted one. At the end it writes its final files and gives its numbers to the
//! run's [`Report`] ([`Observer::finish`]).
//!
//! [`REGISTRY`] lists the observers of `lanes run`, each built by its own file from a
//! [`Setup`] of plain values, with the files it appends to (which a resumed run continues):
//! adding an observer is its file and a line there.

mod apart;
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
use crate::io::folder::Folder;
use crate::system::System;

/// What a run gives its observers to build them: its folder and start state, and plain values
/// (no config).
pub struct Setup<'a> {
    /// The run's folder (every file an observer writes is listed in its manifest first).
    pub folder: &'a Folder,
    /// The state before the first step.
    pub state: &'a System,
    /// Whether the flow is a solved fluid.
    pub solved: bool,
    /// Steps of the run.
    pub steps: u64,
    /// gdot, for strains.
    pub shear_rate: f64,
    /// eta, for the profiles' drag columns.
    pub viscosity: f64,
    /// Steps between samples (`output.sample_every`).
    pub sample_every: u64,
    /// Steps between trajectory frames (`output.trajectory_every`; 0: the first and last).
    pub trajectory_every: u64,
    /// Whether pictures are drawn.
    pub pictures: bool,
    /// The first step of the profiles' window.
    pub window_start: u64,
    /// The deepest overlap allowed (see [`Health`]).
    pub overlap_limit: Option<f64>,
    /// The |v_x| the snapshots draw black.
    pub v_scale: f64,
    /// Whether a progress bar is shown.
    pub progress: bool,
}

/// What the observers measured over a run, for its summary: each fills its part in
/// [`Observer::finish`].
#[derive(Debug, Clone, Default)]
pub struct Report {
    /// delta of the start state, the last sample's and the mean over the profiles' window
    /// (NaN when no sample fell in it).
    pub delta_initial: f64,
    pub delta_final: f64,
    pub delta_final_window_mean: f64,
    /// The deepest overlap of the run, in units of the smaller radius of the pair.
    pub max_overlap_ratio: f64,
    /// A solved fluid's numbers.
    pub fluid: Option<FluidSummary>,
}

/// An observer built for a run: when it is called, and the observer.
pub type Built = Option<(Trigger, Box<dyn Observer>)>;

/// One observer of the registry.
pub struct Entry {
    /// Its name in checkpoints.
    pub name: &'static str,
    /// The files it appends to step by step, which a resumed run continues from the
    /// checkpoint's marks (every other file of the run is written whole).
    pub appends: &'static [&'static str],
    /// Build it for a run (None: the run has no use for it, e.g. pictures off).
    pub build: fn(&Setup) -> Result<Built>,
}

/// The observers of `lanes run`, in the order they are called (and named in checkpoints).
pub const REGISTRY: &[Entry] = &[
    health::HEALTH,
    sampler::ENTRY,
    health::LAST_GOOD,
    trajectory::ENTRY,
    snapshots::ENTRY,
    fluid::ENTRY,
];

/// Every file an observer of the registry appends to.
pub fn appended() -> impl Iterator<Item = &'static str> {
    REGISTRY.iter().flat_map(|e| e.appends.iter().copied())
}

/// The registry's observers for a run.
pub fn build(setup: &Setup) -> Result<Vec<(Trigger, Box<dyn Observer>)>> {
    let mut out = vec![];
    for e in REGISTRY {
        out.extend((e.build)(setup)?);
    }
    Ok(out)
}

/// A progress bar of `len` on stderr with an indicatif `template`, hidden when not `enabled`
/// or when stderr is not a terminal (a bar never goes into a log file).
pub fn progress_bar(enabled: bool, len: u64, template: &str) -> indicatif::ProgressBar {
    use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
    if !enabled || !std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr());
    bar.set_style(ProgressStyle::with_template(template).expect("template"));
    bar
}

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
    /// The work the state lacks (Verlet's closing kick, Gear's corrector: the step's state is
    /// the held one plus it), within a stretch of steps an integrator folds; only for an
    /// observer that runs there ([`Observer::between_steps`]).
    pub pending: Option<crate::integrate::Pending<'a>>,
}

impl<'a> View<'a> {
    /// The view after step `step` of a run of `steps`.
    pub fn new(state: &'a System, dynamics: &'a Dynamics, step: u64, steps: u64) -> View<'a> {
        View {
            state,
            dynamics,
            step,
            steps,
            pending: None,
        }
    }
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

    /// For an observer of every step ([`Trigger::Always`]): the first step after `k` at which a
    /// call could do anything, so that the steps before it are folded (one that waits for a
    /// condition it can foresee, a strain, says when; foreseen early, never late). k + 1
    /// unless it says otherwise.
    fn next_needed(&self, k: u64, state: &System, dt: f64) -> u64 {
        let _ = (state, dt);
        k + 1
    }

    /// Whether it can be called between the steps an integrator folds, where the state may
    /// lack the step's pending work (the view's `pending`), so that calling it after every step
    /// does not make the integrator close every step. At a step it runs before the observers
    /// that cannot.
    fn between_steps(&self) -> bool {
        false
    }

    /// Whether it reads the whole contact statistics (virial, elastic energy), which the steps
    /// it observes then gather.
    fn reads_contact_stats(&self) -> bool {
        false
    }

    /// After a run that completed (`view` its last state): write its final files and give its
    /// numbers to `report`.
    fn finish(&mut self, view: &View, report: &mut Report) -> Result<()> {
        let _ = (view, report);
        Ok(())
    }

    /// After a run that blew up: write what it kept for the user; the words that say so, for
    /// the error's message.
    fn keep_after_blow_up(&mut self) -> Result<Option<String>> {
        Ok(None)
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
