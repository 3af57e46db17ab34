//! lanes: sheared suspensions of disks in 2D, the model of Santra, Schwarzer and Herrmann
//! ("Fluid induced particle size segregation in sheared granular assemblies"), verified
//! against LAMMPS.
//!
//! A simulation is a recipe ([`simulation::Simulation`]): a [`system::System`] (the state),
//! the dynamics (a [`model::ForceField`] of force terms, a contact law, a [`flow::Flow`] and
//! the neighbour list, with the clock of the boundary), one [`integrate::Integrator`], and
//! [`observe`]rs with their triggers. [`recipe`] builds one from a [`config::Config`]; [`run`]
//! is `lanes run`. The layout and one step's data flow are in docs/architecture.md.
//!
//! Driving a simulation from Rust: a small sheared box, prepared as the paper prepares it,
//! then sheared for 200 steps with the delta of the final state:
//!
//! ```
//! use lanes::config::Config;
//!
//! let set = ["system.box=[20.0,20.0]", "preparation.elastic_until=30.0"].map(String::from);
//! let config = Config::load(None, &set)?; // the embedded default with overrides
//! let state = lanes::recipe::prepare(&config)?; // random start, damped and elastic relaxation
//! let before = lanes::analysis::delta(&state);
//! let mut sim = lanes::recipe::production(&config, state).unwrap();
//! let health = lanes::observe::Health::new(None); // stops a run that blows up
//! sim.observe(lanes::observe::Trigger::Always, Box::new(health));
//! sim.run(200)?;
//! let after = lanes::analysis::delta(&sim.state);
//! assert!(before.is_finite() && after.is_finite());
//! println!("{} disks: delta {before:.3} -> {after:.3}", sim.state.len());
//! # Ok::<(), lanes::Error>(())
//! ```

pub mod analysis;
pub mod bench;
pub mod boundary;
pub mod checkpoint;
pub mod config;
pub mod error;
pub mod flow;
pub mod fluid;
pub mod fuzzing;
pub mod initial;
pub mod integrate;
pub mod io;
pub mod lammps;
pub mod model;
pub mod neighbor;
pub mod observe;
pub mod pairwise;
pub mod parallel;
pub mod params;
pub mod plot;
pub mod recipe;
pub mod reproduce;
pub mod run;
pub mod simulation;
pub mod stats;
pub mod stop;
pub mod sweep;
pub mod system;

pub use error::{Error, Result};
