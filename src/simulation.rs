//! A simulation as a recipe (as HOOMD-blue's): a state, the dynamics (force field and the clock
//! of the boundary), one integrator, and observers, each with its trigger. Observers read the
//! state after the steps their trigger names (computes and writers: sampling, trajectory,
//! checkpoints, pictures, health checks); only the integrator changes it.
//!
//! ```
//! use lanes::config::Config;
//! use lanes::observe::{Health, Trigger};
//!
//! // The paper's case in a small box, prepared as the paper does, then sheared.
//! let mut config = Config::default();
//! config.system.box_size = [30.0, 30.0];
//! config.preparation.damped_until = 10.0;
//! config.preparation.elastic_until = 12.0;
//! let state = lanes::recipe::prepare(&config).unwrap();
//! let mut sim = lanes::recipe::production(&config, state).unwrap();
//! sim.observe(Trigger::Always, Box::new(Health::new(Some(1.0))));
//! sim.run(200).unwrap();
//! assert_eq!(sim.state.step, 200);
//! println!("delta = {:.4}", lanes::analysis::delta(&sim.state));
//! ```

use crate::checkpoint::{Body, Part};
use crate::error::Result;
use crate::integrate::{Dynamics, Integrator};
use crate::observe::{Observer, Report, Trigger, View};
use crate::system::System;
use std::path::{Path, PathBuf};

/// Where and when a simulation writes its checkpoints ([`crate::checkpoint`]), with what the
/// program that runs it keeps there (its config and its own record).
#[derive(Debug, Clone)]
pub struct CheckpointPlan {
    /// After which steps (and, for a run from its start, before the first).
    pub trigger: Trigger,
    pub path: PathBuf,
    /// Where the checkpoint of a stop ([`crate::stop`]) goes, beside the periodic one so that
    /// a finished run keeps the periodic checkpoints an uninterrupted run keeps; removed by the
    /// next periodic checkpoint (it is then older).
    pub stop_path: PathBuf,
    pub config: String,
    /// JSON.
    pub record: String,
}

/// State, dynamics, integrator and observers (owned, each with its trigger).
pub struct Simulation {
    /// The disks.
    pub state: System,
    /// Forces, the boundary's clock, the time step.
    pub dynamics: Dynamics,
    /// The integrator (set up for `state` and `dynamics`).
    pub integrator: Box<dyn Integrator>,
    observers: Vec<(Trigger, Box<dyn Observer>)>,
    checkpoints: Option<CheckpointPlan>,
    /// The checkpoint being written.
    pending: Pending,
    /// (steps done, steps) of the last run, for the observers' views after it.
    reached: (u64, u64),
}

/// A checkpoint being written on a thread of its own ([`Simulation::write_checkpoint`]):
/// waited for before the next checkpoint, before the observers of a run end (so that a
/// checkpoint never lands after the files it describes are renamed) and when dropped.
#[derive(Default)]
struct Pending(Option<std::thread::JoinHandle<Result<()>>>);

impl Pending {
    /// Wait for the checkpoint in flight, if any: its error, or the panic of its thread.
    fn wait(&mut self) -> Result<()> {
        match self.0.take().map(|h| h.join()) {
            None => Ok(()),
            Some(Ok(written)) => written,
            Some(Err(panic)) => std::panic::resume_unwind(panic),
        }
    }
}

impl Drop for Pending {
    fn drop(&mut self) {
        if let Some(h) = self.0.take() {
            let _ = h.join();
        }
    }
}

impl Simulation {
    /// A simulation of `state` with `dynamics` and `integrator`; sets the integrator up (the
    /// forces of the initial state).
    pub fn new(
        mut state: System,
        mut dynamics: Dynamics,
        mut integrator: Box<dyn Integrator>,
    ) -> Simulation {
        integrator.setup(&mut state, &mut dynamics);
        Simulation {
            state,
            dynamics,
            integrator,
            observers: vec![],
            checkpoints: None,
            pending: Pending::default(),
            reached: (0, 0),
        }
    }

    /// The simulation a checkpoint holds (read from `path`): its `state` ([`Body::system`]),
    /// and `dynamics` and `integrator` (made from the run's config) given the checkpoint's
    /// evolving state, so that the next step is the one the checkpointed run would have taken.
    /// The observers are added as for the checkpointed run, then [`resume`](Self::resume) runs
    /// the rest.
    pub fn restored(
        state: System,
        body: &Body,
        path: &Path,
        mut dynamics: Dynamics,
        mut integrator: Box<dyn Integrator>,
    ) -> Result<Simulation> {
        let bad = |e: String| crate::checkpoint::bad(path, e);
        dynamics.restore(body.dynamics.get(), &state).map_err(bad)?;
        if body.integrator.name != integrator.name() {
            return Err(bad(format!(
                "written by the integrator {}, the config asks for {}",
                body.integrator.name,
                integrator.name()
            )));
        }
        let json = body.integrator.json().unwrap_or("null");
        integrator.restore(json, &state).map_err(bad)?;
        Ok(Simulation {
            state,
            dynamics,
            integrator,
            observers: vec![],
            checkpoints: None,
            pending: Pending::default(),
            reached: (body.step, body.steps),
        })
    }

    /// Write checkpoints as `plan` says.
    pub fn checkpoint(&mut self, plan: CheckpointPlan) {
        self.checkpoints = Some(plan);
    }

    /// Call `observer` after the steps `trigger` names, in the order observers were added.
    pub fn observe(&mut self, trigger: Trigger, observer: Box<dyn Observer>) {
        self.observers.push((trigger, observer));
    }

    /// After a run that completed: each observer writes its final files and gives its numbers
    /// to the report, in the order they were added.
    pub fn finish(&mut self) -> Result<Report> {
        let mut report = Report::default();
        let (step, steps) = self.reached;
        for (_, o) in self.observers.iter_mut() {
            let view = View::new(&self.state, &self.dynamics, step, steps);
            o.finish(&view, &mut report)?;
        }
        Ok(report)
    }

    /// After a run that blew up: what the observers kept for the user (written), in words.
    pub fn keep_after_blow_up(&mut self) -> Result<Vec<String>> {
        let mut kept = vec![];
        for (_, o) in self.observers.iter_mut() {
            kept.extend(o.keep_after_blow_up()?);
        }
        Ok(kept)
    }

    /// Run `steps` steps. Each observer is begun (with the state before the first step), then
    /// called after each step its trigger names (step k of 1..=steps of this run; `Last` is
    /// step `steps`), and ended. The steps whose observers read the contact statistics gather
    /// them whole. An observer's error stops the run after that step; the observers are ended
    /// all the same (so that their files are complete up to it), and the error is returned.
    /// Between steps no observer reads, the integrator may fold its work (see
    /// [`Integrator::advance_by`]).
    /// With a [`CheckpointPlan`], a checkpoint is written before the first step and after the
    /// steps its trigger names, after the observers of the step.
    /// When SIGTERM or SIGINT has asked to stop ([`crate::stop`]), the run ends between two
    /// steps with [`crate::Error::Stopped`], after the checkpoint of the step it reached (with a
    /// plan), its observers not ended.
    pub fn run(&mut self, steps: u64) -> Result<()> {
        let tuning = self.dynamics.forces.tuning;
        crate::parallel::keep_awake(self.state.len(), &tuning, || {
            for (_, o) in self.observers.iter_mut() {
                let view = View::new(&self.state, &self.dynamics, 0, steps);
                o.begin(&view)?;
            }
            // (A plan that never fires, Every(0), writes only the checkpoint of a stop.)
            if (self.checkpoints.as_ref()).is_some_and(|p| p.trigger != Trigger::Every(0)) {
                self.write_checkpoint(0, steps, false)?;
            }
            self.run_here(0, steps)
        })
    }

    /// Run the rest of the run a checkpoint holds (this simulation made by
    /// [`restored`](Self::restored) from it, with the same observers in the same order as the
    /// checkpointed run): each observer takes back what it had gathered, then the steps after the
    /// checkpoint's run as [`run`](Self::run) would have.
    pub fn resume(&mut self, body: &Body, path: &Path) -> Result<()> {
        let bad = |e: String| crate::checkpoint::bad(path, e);
        let names: Vec<&str> = self.observers.iter().map(|(_, o)| o.name()).collect();
        let saved: Vec<&str> = body.observers.iter().map(|p| p.name.as_str()).collect();
        if names != saved {
            return Err(bad(format!(
                "written with the observers {saved:?}, resumed with {names:?}"
            )));
        }
        for ((_, o), part) in self.observers.iter_mut().zip(&body.observers) {
            let view = View::new(&self.state, &self.dynamics, body.step, body.steps);
            o.resume(part.json(), &view).map_err(|e| match e {
                // An observer's state that does not fit: the error names the checkpoint.
                crate::Error::Io { path: p, message } if p.as_os_str() == "checkpoint" => {
                    crate::checkpoint::bad(path, message)
                }
                e => e,
            })?;
        }
        let tuning = self.dynamics.forces.tuning;
        crate::parallel::keep_awake(self.state.len(), &tuning, || {
            self.run_here(body.step, body.steps)
        })
    }

    /// The checkpoint after step `k` of a run of `steps`, written where the plan says (the
    /// stop's path when `stop`). What changes with the next step is taken here (the observers',
    /// the integrator's and the dynamics' parts, a copy of the state); the state's JSON, the
    /// data file and the files themselves are made on a thread of their own while the run goes
    /// on ([`Pending`]), except for a stop's checkpoint, written before this returns. The one
    /// in flight is waited for first, so that checkpoints land in order.
    fn write_checkpoint(&mut self, k: u64, steps: u64, stop: bool) -> Result<()> {
        self.pending.wait()?;
        if self.checkpoints.is_none() {
            return Ok(());
        }
        let mut observers = vec![];
        for (_, o) in self.observers.iter_mut() {
            let view = View::new(&self.state, &self.dynamics, k, steps);
            let saved = o.save(&view)?;
            observers.push(Part::new(o.name(), saved)?);
        }
        let plan = self.checkpoints.as_ref().expect("a plan");
        let (record, integrator) = (
            crate::checkpoint::raw(plan.record.clone())?,
            Part::new(self.integrator.name(), Some(self.integrator.save()?))?,
        );
        let (dynamics, state, config) = (
            self.dynamics.save()?,
            self.state.clone(),
            plan.config.clone(),
        );
        let (path, stop_path) = (plan.path.clone(), plan.stop_path.clone());
        let write = move || -> Result<()> {
            use crate::checkpoint::raw_json;
            let body = Body {
                config,
                record,
                step: k,
                steps,
                state: raw_json(&state)?,
                force: raw_json(&state.force)?,
                integrator,
                dynamics,
                observers,
            };
            match stop {
                true => crate::checkpoint::write(&stop_path, &body, &state),
                false => {
                    crate::checkpoint::write(&path, &body, &state)?;
                    crate::checkpoint::remove(&stop_path)
                }
            }
        };
        match stop {
            true => write(),
            false => {
                self.pending.0 = Some(std::thread::spawn(write));
                Ok(())
            }
        }
    }

    /// Steps `k0 + 1..=steps` of a run with its observers begun, on the calling thread.
    fn run_here(&mut self, k0: u64, steps: u64) -> Result<()> {
        let mut outcome = Ok(());
        let mut k = k0;
        let checkpoint = self.checkpoints.as_ref().map(|p| p.trigger);
        while k < steps && outcome.is_ok() {
            if let Some(signal) = crate::stop::requested() {
                // Stopped between steps: the checkpoint after step k (the observers' files
                // stay under their temporary names, as a kill leaves them), not ended.
                if self.checkpoints.is_some() {
                    self.write_checkpoint(k, steps, true)?;
                }
                return Err(crate::Error::Stopped {
                    signal,
                    message: format!(
                        "stopped by {} at step {k} of {steps}",
                        crate::stop::name(signal)
                    ),
                });
            }
            // The next step some observer reads whole (or a checkpoint is written after); the
            // observers that run between folded steps run within the stretch up to it.
            let (state, dt) = (&self.state, self.dynamics.dt);
            let next = (self.observers.iter())
                .filter(|(_, o)| !o.between_steps())
                .map(|(t, o)| match t {
                    Trigger::Always => Some(o.next_needed(k, state, dt)),
                    t => t.next_after(k, steps),
                })
                .chain(checkpoint.map(|t| t.next_after(k, steps)))
                .flatten()
                .min()
                .unwrap_or(steps)
                .min(steps);
            let full = self
                .observers
                .iter()
                .any(|(t, o)| o.reads_contact_stats() && t.fires(next, steps));
            // Without the whole statistics up to the step before the one that reads them.
            let first = if full { next - k - 1 } else { 0 };
            let mut whole = true;
            if first > 0 {
                self.dynamics.forces.full_stats = false;
                let (done, seen) = self.stretch(k, steps, first);
                whole = done == first;
                (k, outcome) = (k + done, seen);
            }
            if outcome.is_ok() && whole {
                self.dynamics.forces.full_stats = full;
                let (done, seen) = self.stretch(k, steps, next - k);
                (k, outcome) = (k + done, seen);
            }
            if outcome.is_err() || k < next {
                // An observer between the steps failed, or a stop was asked for (handled at
                // the top of the loop).
                continue;
            }
            for (t, o) in self.observers.iter_mut() {
                if o.between_steps() || !t.fires(k, steps) {
                    continue;
                }
                let view = View::new(&self.state, &self.dynamics, k, steps);
                if let Err(e) = o.observe(&view) {
                    outcome = Err(e);
                    break;
                }
            }
            if outcome.is_ok() && checkpoint.is_some_and(|t| t.fires(k, steps)) {
                outcome = self.write_checkpoint(k, steps, false);
            }
        }
        self.reached = (k, steps);
        // The last checkpoint on the disk before the observers' files take their names.
        let written = self.pending.wait();
        if outcome.is_ok() {
            outcome = written;
        }
        for (_, o) in self.observers.iter_mut() {
            let view = View::new(&self.state, &self.dynamics, k, steps);
            let ended = o.end(&view);
            if outcome.is_ok() {
                outcome = ended;
            }
        }
        outcome
    }

    /// `todo` steps from step `k` of a run of `steps`, the observers that run between folded
    /// steps called after each step their trigger names; stops early after a step at which one
    /// of them fails or a stop is asked for. Gives the steps done and the failure.
    fn stretch(&mut self, k: u64, steps: u64, todo: u64) -> (u64, Result<()>) {
        let observers = &mut self.observers;
        let mut check = |b: crate::integrate::Between| -> Result<bool> {
            if crate::stop::requested().is_some() {
                return Ok(true);
            }
            let j = k + b.step;
            for (t, o) in observers.iter_mut() {
                if o.between_steps() && t.fires(j, steps) {
                    let mut view = View::new(b.state, b.dynamics, j, steps);
                    view.pending = b.pending;
                    o.observe(&view)?;
                }
            }
            Ok(false)
        };
        let (sys, d) = (&mut self.state, &mut self.dynamics);
        self.integrator.advance_checked(sys, d, todo, &mut check)
    }

    /// Run `steps` steps with no observer (the integrator folds its work between them; the
    /// contact statistics are gathered only in part).
    pub fn advance(&mut self, steps: u64) {
        if steps > 0 {
            let (sys, d) = (&mut self.state, &mut self.dynamics);
            d.forces.full_stats = false;
            self.integrator.advance_by(sys, d, steps);
        }
    }
}
