//! Plane Couette flow between walls at y = 0 and y = L that move along x with the fluid's speed
//! there: u = gdot (y - y_c) e_x, the walls at -gdot L/2 and +gdot L/2. Simple shear bounded by
//! walls instead of Lees-Edwards images (and, for a solved fluid, its no-slip walls).
//!
//! A disk reflected at a wall leaves with the wall's velocity added to its reflected velocity
//! relative to the wall: (v_x - U, -v_y) + (U, 0) = (v_x, -v_y). A wall moving along itself
//! gives a frictionless disk nothing, so the reflection is the same as at a wall at rest, and
//! LAMMPS's `fix wall/reflect` (which cannot move) gives it exactly; `fix wall/gran` with its
//! `shear` keyword moves a wall but pushes with a contact force, another model.
//!
//! LAMMPS: `fix addforce` with 6 pi eta r_T gdot (y - y_c), `fix wall/reflect` per species.

use super::{Flow, FlowEntry, FlowParams, Profile, Shape};
use crate::boundary::{BoundaryKind, Vec2};

/// u = gdot (y - y_c) e_x between walls moving with u(0) and u(L).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Couette {
    /// gdot.
    pub rate: f64,
    /// y_c.
    pub y_center: f64,
    /// L.
    pub height: f64,
}

/// The registry's entry.
pub const ENTRY: FlowEntry = FlowEntry {
    name: "couette",
    about: "Couette u = gdot (y - y_c) between walls moving with -+ gdot L/2",
    boundaries: &[BoundaryKind::Walls],
    build: |p: &FlowParams| {
        Box::new(Couette {
            rate: p.shear_rate,
            y_center: 0.5 * p.ly,
            height: p.ly,
        })
    },
};

impl Flow for Couette {
    fn name(&self) -> &'static str {
        ENTRY.name
    }
    fn velocity(&self, x: Vec2, _t: f64) -> Vec2 {
        Vec2::new(self.rate * (x.y - self.y_center), 0.0)
    }
    fn profile(&self) -> Option<Profile> {
        Some(Profile {
            amplitude: self.rate,
            shape: Shape::linear(self.y_center),
        })
    }
    fn shear_rate(&self, _y: f64) -> f64 {
        self.rate
    }
    fn max_shear_rate(&self) -> f64 {
        self.rate.abs()
    }
    fn wall_velocity(&self) -> [f64; 2] {
        [
            self.rate * (0.0 - self.y_center),
            self.rate * (self.height - self.y_center),
        ]
    }
    fn lammps(&self) -> Result<(), String> {
        Ok(())
    }
    fn clone_box(&self) -> Box<dyn Flow> {
        Box::new(*self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn couette_walls_move_with_the_fluid_there() {
        let f = (ENTRY.build)(&FlowParams {
            shear_rate: 0.01,
            lx: 80.0,
            ly: 40.0,
        });
        let [lo, hi] = f.wall_velocity();
        assert_eq!(lo, f.velocity(Vec2::new(0.0, 0.0), 0.0).x);
        assert_eq!(hi, f.velocity(Vec2::new(0.0, 40.0), 0.0).x);
        assert_eq!((lo, hi), (-0.2, 0.2));
        assert_eq!(f.boundary_shear_rate(), None);
        super::super::tests::check_flow(f.as_ref(), 40.0);
    }
}
