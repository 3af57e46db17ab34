//! Background flows u(y) e_x: simple shear, Poiseuille, rest. A flow is an amplitude times a
//! shape, u(y) = amplitude * shape(y), so the drag can be written exactly as LAMMPS's
//! `fix addforce` evaluates it.

/// The background velocity field.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Flow {
    /// Fluid at rest.
    Rest,
    /// u = gdot (y - y_c).
    Shear { rate: f64, y_center: f64 },
    /// u = u_max (1 - (2 (y - y_c)/L)^2), zero at y = y_c +- L/2.
    Poiseuille {
        max_velocity: f64,
        y_center: f64,
        height: f64,
    },
}

/// The forms of a flow's shape, for loops specialised on one at compile time.
pub mod form {
    /// Zero (fluid at rest).
    pub const FLAT: u8 = 0;
    /// y - y_c (simple shear).
    pub const LINEAR: u8 = 1;
    /// 1 - q^2, q = (y - y_c)(2/L) (Poiseuille).
    pub const PARABOLIC: u8 = 2;
}

/// A flow's shape as plain numbers: [`at`](Self::at) with the flow's own form is
/// [`Flow::shape`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shape {
    /// One of [`form`].
    pub form: u8,
    y_center: f64,
    two_over_height: f64,
}

impl Shape {
    /// The shape at height y for the form `FORM`.
    #[inline(always)]
    pub fn at<const FORM: u8>(&self, y: f64) -> f64 {
        match FORM {
            form::LINEAR => y - self.y_center,
            form::PARABOLIC => {
                let q = (y - self.y_center) * self.two_over_height;
                1.0 - q * q
            }
            _ => 0.0,
        }
    }
}

impl Flow {
    /// The amplitude: gdot for shear, u_max for Poiseuille, 0 at rest.
    #[inline]
    pub fn amplitude(&self) -> f64 {
        match *self {
            Flow::Rest => 0.0,
            Flow::Shear { rate, .. } => rate,
            Flow::Poiseuille { max_velocity, .. } => max_velocity,
        }
    }

    /// The dimensional shape: (y - y_c) for shear, 1 - q^2 with q = (y - y_c)*(2/L) for Poiseuille.
    #[inline]
    pub fn shape(&self, y: f64) -> f64 {
        let s = self.shape_fn();
        match s.form {
            form::LINEAR => s.at::<{ form::LINEAR }>(y),
            form::PARABOLIC => s.at::<{ form::PARABOLIC }>(y),
            _ => 0.0,
        }
    }

    /// The shape as plain numbers, for the passes over all disks.
    pub fn shape_fn(&self) -> Shape {
        let (form, y_center, height) = match *self {
            Flow::Rest => (form::FLAT, 0.0, 1.0),
            Flow::Shear { y_center, .. } => (form::LINEAR, y_center, 1.0),
            Flow::Poiseuille {
                y_center, height, ..
            } => (form::PARABOLIC, y_center, height),
        };
        Shape {
            form,
            y_center,
            two_over_height: 2.0 / height,
        }
    }

    /// u_x(y).
    #[inline]
    pub fn velocity(&self, y: f64) -> f64 {
        self.amplitude() * self.shape(y)
    }

    /// Largest |du_x/dy| between the walls (the Poiseuille rate at the walls, 4 u_max / L).
    pub fn max_shear_rate(&self) -> f64 {
        match *self {
            Flow::Rest => 0.0,
            Flow::Shear { rate, .. } => rate.abs(),
            Flow::Poiseuille {
                max_velocity,
                height,
                ..
            } => (4.0 * max_velocity / height).abs(),
        }
    }

    /// Local shear rate du_x/dy.
    pub fn shear_rate(&self, y: f64) -> f64 {
        match *self {
            Flow::Rest => 0.0,
            Flow::Shear { rate, .. } => rate,
            Flow::Poiseuille {
                max_velocity,
                y_center,
                height,
            } => -8.0 * max_velocity * (y - y_center) / (height * height),
        }
    }
}
