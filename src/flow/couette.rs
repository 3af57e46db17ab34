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

use super::shear::Shear;
use super::{Flow, FlowEntry, FlowParams, Profile};
use crate::boundary::{BoundaryKind, Vec2};

/// u = gdot (y - y_c) e_x between walls moving with u(0) and u(L): the simple shear's field.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Couette {
    /// The field, gdot (y - y_c).
    pub shear: Shear,
    /// L.
    pub height: f64,
}

/// The registry's entry.
pub const ENTRY: FlowEntry = FlowEntry {
    name: "couette",
    about: "Couette u = gdot (y - y_c) between walls moving with -+ gdot L/2",
    boundaries: &[BoundaryKind::Walls],
    build: |p: &FlowParams| {
        Ok(Box::new(Couette {
            shear: Shear {
                rate: p.shear_rate,
                y_center: 0.5 * p.ly,
            },
            height: p.ly,
        }))
    },
    solved: false,
    lammps_case: None,
    table: None,
};

impl Flow for Couette {
    fn name(&self) -> &'static str {
        ENTRY.name
    }
    fn velocity(&self, x: Vec2, t: f64) -> Vec2 {
        self.shear.velocity(x, t)
    }
    fn profile(&self) -> Option<Profile> {
        self.shear.profile()
    }
    fn shear_rate(&self, y: f64, t: f64) -> f64 {
        self.shear.shear_rate(y, t)
    }
    fn max_shear_rate(&self) -> f64 {
        self.shear.max_shear_rate()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn couette_walls_move_with_the_fluid_there() {
        let f = (ENTRY.build)(&FlowParams::prescribed(0.01, 80.0, 40.0)).unwrap();
        let u = |y| f.velocity(Vec2::new(0.0, y), 0.0).x;
        assert_eq!((u(0.0), u(40.0)), (-0.2, 0.2));
        assert_eq!(f.boundary_rate(), None);
        super::super::tests::check_flow(f.as_ref(), 40.0);
    }
}
