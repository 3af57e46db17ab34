//! The fourth-order (five-value) Gear predictor-corrector for x'' = f(x, x')/m.
//!
//! Predictor: Taylor series of x, v, a, b = x''', c = x'''' over dt. Forces are evaluated at
//! the predicted positions and velocities; with dr2 = (dt^2/2)(f/m - a_pred) the scaled values
//! r_k = dt^k/k! x^(k) are corrected by r_k += c_k dr2. The coefficients are Gear's for a
//! five-value method, c = (19/90, 3/4, 1, 1/2, 1/12), with c0 = 19/90 instead of 19/120
//! because the forces depend on velocity (Allen & Tildesley, Computer Simulation of Liquids,
//! Table E.1 and its note on velocity-dependent forces).

use super::{Dynamics, Integrator, reflect_walls};
use crate::boundary::Vec2;
use crate::system::System;

/// Corrector coefficients c_0..c_4 for velocity-dependent forces.
pub const GEAR_COEFFS: [f64; 5] = [19.0 / 90.0, 3.0 / 4.0, 1.0, 1.0 / 2.0, 1.0 / 12.0];

/// Gear state: acceleration and the third and fourth derivatives of each position.
#[derive(Debug, Clone, Default)]
pub struct Gear {
    pub acc: Vec<Vec2>,
    pub jerk: Vec<Vec2>,
    pub snap: Vec<Vec2>,
}

impl Integrator for Gear {
    fn setup(&mut self, sys: &mut System, d: &mut Dynamics) {
        d.forces.compute(sys);
        let n = sys.len();
        self.acc = (0..n).map(|i| sys.force[i] / sys.mass[i]).collect();
        self.jerk = vec![Vec2::zeros(); n];
        self.snap = vec![Vec2::zeros(); n];
    }

    fn step(&mut self, sys: &mut System, d: &mut Dynamics) {
        let dt = d.dt;
        let (dt2, dt3, dt4) = (dt * dt / 2.0, dt * dt * dt / 6.0, dt * dt * dt * dt / 24.0);
        for i in 0..sys.len() {
            let (a, b, c) = (self.acc[i], self.jerk[i], self.snap[i]);
            sys.pos[i] += sys.vel[i] * dt + a * dt2 + b * dt3 + c * dt4;
            sys.vel[i] += a * dt + b * dt2 + c * dt3;
            self.acc[i] += b * dt + c * dt2;
            self.jerk[i] += c * dt;
        }
        self.reflect(sys);
        let n = sys.step + 1;
        d.schedule.before_forces(sys, n, dt);
        d.forces.compute(sys);
        let [c0, c1, c2, c3, c4] = GEAR_COEFFS;
        for i in 0..sys.len() {
            let da = sys.force[i] / sys.mass[i] - self.acc[i];
            sys.pos[i] += da * (c0 * dt * dt / 2.0);
            sys.vel[i] += da * (c1 * dt / 2.0);
            self.acc[i] += da * c2;
            self.jerk[i] += da * (c3 * 3.0 / dt);
            self.snap[i] += da * (c4 * 12.0 / (dt * dt));
        }
        self.reflect(sys);
        sys.step = n;
        sys.time += dt;
        d.schedule.end_of_step(sys, n);
    }

    fn name(&self) -> &'static str {
        "gear"
    }

    fn reorder(&mut self, order: &[u32]) {
        for d in [&mut self.acc, &mut self.jerk, &mut self.snap] {
            if d.len() == order.len() {
                crate::system::permute(d, order);
            }
        }
    }
}

impl Gear {
    /// Wall reflection mirrors the whole trajectory: every y derivative changes sign.
    fn reflect(&mut self, sys: &mut System) {
        let (acc, jerk, snap) = (&mut self.acc, &mut self.jerk, &mut self.snap);
        reflect_walls(sys, |i| {
            acc[i].y = -acc[i].y;
            jerk[i].y = -jerk[i].y;
            snap[i].y = -snap[i].y;
        });
    }
}
