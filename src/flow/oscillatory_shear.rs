//! Oscillatory shear in a Lees-Edwards cell: the strain gamma(t) = gamma0 sin(omega t),
//! omega = 2 pi / T, so the flow is u = gamma0 omega cos(omega t) (y - y_c) e_x and the
//! boundary's tilt gamma0 L_y sin(omega t) (the image one period above moves with
//! gamma0 omega cos(omega t) L_y). Its parameters are its own table:
//!
//! ```toml
//! [fluid]
//! flow = "oscillatory_shear"
//! [fluid.oscillatory_shear]
//! strain_amplitude = 0.5   # gamma0 > 0
//! period = 300.0           # T > 0
//! ```
//!
//! `fluid.shear_rate` plays no part (the rate's scale is gamma0 omega; give `run.steps`).
//!
//! LAMMPS: `fix deform 1 xy wiggle A T units box remap v flip yes` with A = gamma0 L_y (fix
//! deform sets the tilt and its rate h_rate = A omega cos(omega t) at the end of each step,
//! and h_rate = 0 before the end of the first: `TiltSchedule::lammps` mirrors both), and
//! `fix addforce` with push_T v_amp (y - y_c), `v_amp` the equal-style variable
//! gamma0 omega cos(omega time) ([`Rate::lammps`]).

use super::{Flow, FlowEntry, FlowParams, Profile, Rate, Shape};
use crate::boundary::{BoundaryKind, Vec2};

/// The name in configs and the table's.
const NAME: &str = "oscillatory_shear";

/// u = gamma0 omega cos(omega t) (y - y_c) e_x.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OscillatoryShear {
    /// gamma0 omega cos(omega t): a wiggle of amplitude gamma0 and period T.
    pub rate: Rate,
    /// y_c.
    pub y_center: f64,
}

/// The registry's entry.
pub const ENTRY: FlowEntry = FlowEntry {
    name: NAME,
    about: "oscillatory shear u = gamma0 omega cos(omega t) (y - y_c), Lees-Edwards [fluid.oscillatory_shear]",
    boundaries: &[BoundaryKind::LeesEdwards],
    build: |p: &FlowParams| {
        let [amplitude, period] = super::table_keys(NAME, p.table, ["strain_amplitude", "period"])?;
        Ok(Box::new(OscillatoryShear {
            rate: Rate::Wiggle { amplitude, period },
            y_center: 0.5 * p.ly,
        }))
    },
    solved: false,
    lammps_case: Some(LAMMPS_CASE),
    table: Some("strain_amplitude = 0.5\nperiod = 300.0"),
};

impl Flow for OscillatoryShear {
    fn name(&self) -> &'static str {
        NAME
    }
    fn velocity(&self, x: Vec2, t: f64) -> Vec2 {
        Vec2::new(self.rate.at(t) * (x.y - self.y_center), 0.0)
    }
    fn profile(&self) -> Option<Profile> {
        Some(Profile {
            amplitude: self.rate,
            shape: Shape::linear(self.y_center),
        })
    }
    fn shear_rate(&self, _y: f64, t: f64) -> f64 {
        self.rate.at(t)
    }
    fn max_shear_rate(&self) -> f64 {
        self.rate.max_abs()
    }
    fn boundary_rate(&self) -> Option<Rate> {
        Some(self.rate)
    }
}

/// `lanes lammps verify oscillatory_shear`: 2000 steps (two periods of T = 150) of a sheared
/// box of both species with gamma0 = 0.4, disks kicked so that they collide across the
/// oscillating boundary; positions and velocities within 1e-10 of LAMMPS.
const LAMMPS_CASE: super::VerifyCase = super::VerifyCase {
    about: "oscillatory shear (fix deform wiggle) with contacts across the moving boundary",
    table: "strain_amplitude = 0.4\nperiod = 150.0",
    box_side: 24.0,
    skin: 0.5,
    disks: 40,
    big: 4,
    seed: 11,
    kick: 0.3,
    steps: 2000,
    every: 50,
    tolerance: 1e-10,
};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_strain_oscillates_and_the_table_is_checked() {
        let table: toml::Table = toml::from_str("strain_amplitude = 0.5\nperiod = 40.0").unwrap();
        let mut p = FlowParams::prescribed(0.01, 20.0, 20.0);
        p.table = Some(&table);
        let f = (ENTRY.build)(&p).unwrap();
        let w = std::f64::consts::TAU / 40.0;
        assert_eq!(f.velocity(Vec2::new(0.0, 20.0), 0.0).x, (0.5 * w) * 10.0);
        assert!(
            f.velocity(Vec2::new(0.0, 20.0), 10.0).x.abs() < 1e-15,
            "a quarter period"
        );
        let tilt = |t: f64| 20.0 * f.boundary_rate().unwrap().integral(0.0, t);
        assert!(
            (tilt(10.0) - 10.0).abs() < 1e-12,
            "gamma0 L_y at a quarter period"
        );
        super::super::tests::check_flow(f.as_ref(), 20.0);
        for (text, key) in [
            ("period = 40.0", "fluid.oscillatory_shear.strain_amplitude"),
            (
                "strain_amplitude = 0.5\nperiod = -1.0",
                "fluid.oscillatory_shear.period",
            ),
            (
                "strain_amplitude = 0.5\nperiod = 4.0\nphase = 1.0",
                "fluid.oscillatory_shear.phase",
            ),
        ] {
            let t: toml::Table = toml::from_str(text).unwrap();
            let mut q = FlowParams::prescribed(0.01, 20.0, 20.0);
            q.table = Some(&t);
            let e = (ENTRY.build)(&q).err().unwrap().to_string();
            assert!(e.contains(key), "{e}");
        }
        let q = FlowParams::prescribed(0.01, 20.0, 20.0);
        let e = (ENTRY.build)(&q).err().unwrap().to_string();
        assert!(e.contains("needs its table"), "{e}");
    }
}
