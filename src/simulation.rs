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
//! let mut sim = lanes::recipe::production(&config, state);
//! let mut health = Health::new(Some(1.0));
//! sim.observe(Trigger::Always, &mut health);
//! sim.run(200).unwrap();
//! assert_eq!(sim.state.step, 200);
//! println!("delta = {:.4}", lanes::analysis::delta(&sim.state));
//! ```

use crate::error::Result;
use crate::integrate::{Dynamics, Integrator};
use crate::observe::{Observer, Trigger, View};
use crate::system::System;

/// State, dynamics, integrator and observers.
pub struct Simulation<'o> {
    /// The disks.
    pub state: System,
    /// Forces, the boundary's clock, the time step.
    pub dynamics: Dynamics,
    /// The integrator (set up for `state` and `dynamics`).
    pub integrator: Box<dyn Integrator>,
    observers: Vec<(Trigger, &'o mut dyn Observer)>,
}

impl<'o> Simulation<'o> {
    /// A simulation of `state` with `dynamics` and `integrator`; sets the integrator up (the
    /// forces of the initial state).
    pub fn new(
        mut state: System,
        mut dynamics: Dynamics,
        mut integrator: Box<dyn Integrator>,
    ) -> Simulation<'o> {
        integrator.setup(&mut state, &mut dynamics);
        Simulation {
            state,
            dynamics,
            integrator,
            observers: vec![],
        }
    }

    /// Call `observer` after the steps `trigger` names, in the order observers were added.
    pub fn observe(&mut self, trigger: Trigger, observer: &'o mut dyn Observer) {
        self.observers.push((trigger, observer));
    }

    /// Run `steps` steps. Each observer is begun (with the state before the first step), then
    /// called after each step its trigger names (step k of 1..=steps of this run; `Last` is
    /// step `steps`), and ended. The steps whose observers read the contact statistics gather
    /// them whole. An observer's error stops the run after that step; the observers are ended
    /// all the same (so that their files are complete up to it), and the error is returned.
    /// Between steps no observer reads, the integrator may fold its work (see
    /// [`Integrator::advance_by`]).
    pub fn run(&mut self, steps: u64) -> Result<()> {
        let tuning = self.dynamics.forces.tuning;
        crate::parallel::keep_awake(self.state.len(), &tuning, || self.run_here(steps))
    }

    /// [`run`](Self::run) on the calling thread.
    fn run_here(&mut self, steps: u64) -> Result<()> {
        let mut outcome = Ok(());
        for (_, o) in self.observers.iter_mut() {
            let view = View {
                state: &self.state,
                dynamics: &self.dynamics,
                step: 0,
                steps,
            };
            o.begin(&view)?;
        }
        let mut k = 0;
        while k < steps && outcome.is_ok() {
            // The next step some observer reads.
            let next = (self.observers.iter())
                .filter_map(|(t, _)| t.next_after(k, steps))
                .min()
                .unwrap_or(steps)
                .min(steps);
            let full = self
                .observers
                .iter()
                .any(|(t, o)| o.reads_contact_stats() && t.fires(next, steps));
            let (sys, d) = (&mut self.state, &mut self.dynamics);
            let mut todo = next - k;
            if full && todo > 1 {
                d.forces.full_stats = false;
                self.integrator.advance_by(sys, d, todo - 1);
                todo = 1;
            }
            d.forces.full_stats = full;
            self.integrator.advance_by(sys, d, todo);
            k = next;
            for (t, o) in self.observers.iter_mut() {
                if !t.fires(k, steps) {
                    continue;
                }
                let view = View {
                    state: &self.state,
                    dynamics: &self.dynamics,
                    step: k,
                    steps,
                };
                if let Err(e) = o.observe(&view) {
                    outcome = Err(e);
                    break;
                }
            }
        }
        for (_, o) in self.observers.iter_mut() {
            let view = View {
                state: &self.state,
                dynamics: &self.dynamics,
                step: k,
                steps,
            };
            let ended = o.end(&view);
            if outcome.is_ok() {
                outcome = ended;
            }
        }
        outcome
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

    /// Detach the observers (ending their borrow) and return the simulation.
    pub fn detach<'p>(self) -> Simulation<'p> {
        Simulation {
            state: self.state,
            dynamics: self.dynamics,
            integrator: self.integrator,
            observers: vec![],
        }
    }
}
