//! lanes: sheared suspensions of disks in 2D, the model of Santra, Schwarzer and Herrmann
//! ("Fluid induced particle size segregation in sheared granular assemblies"), verified
//! against LAMMPS.
//!
//! A simulation is a recipe ([`simulation::Simulation`]): a [`system::System`] (the state),
//! the dynamics (a [`model::ForceField`] of force terms, a contact law, a [`flow::Flow`] and
//! the neighbour list, with the clock of the boundary), one [`integrate::Integrator`], and
//! [`observe`]rs with their triggers. [`recipe`] builds one from a [`config::Config`]; [`run`]
//! is `lanes run`. The layout and one step's data flow are in docs/architecture.md.

pub mod analysis;
pub mod bench;
pub mod boundary;
pub mod checkpoint;
pub mod config;
pub mod error;
pub mod flow;
pub mod fluid;
pub mod integrate;
pub mod io;
pub mod lammps;
pub mod model;
pub mod neighbor;
pub mod observe;
pub mod parallel;
pub mod params;
pub mod plot;
pub mod recipe;
pub mod reproduce;
pub mod run;
pub mod simulation;
pub mod system;

pub use error::{Error, Result};
