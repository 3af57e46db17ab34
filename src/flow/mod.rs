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

/// A flow's shape without a branch: (c0 + c2 q^2) + c1 d with d = y - y_c and q = s d. Shear
/// (c0, c1, c2, s) = (0, 1, 0, 0) gives d, Poiseuille (1, 0, -1, 2/L) gives 1 - q^2, rest 0;
/// the terms that vanish add an exact zero, so these are the bits of the formulas themselves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShapeFormula {
    y_center: f64,
    s: f64,
    c0: f64,
    c1: f64,
    c2: f64,
}

impl ShapeFormula {
    /// The shape at height y.
    #[inline(always)]
    pub fn at(&self, y: f64) -> f64 {
        let d = y - self.y_center;
        let q = d * self.s;
        (self.c0 + self.c2 * (q * q)) + self.c1 * d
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
        self.shape_formula().at(y)
    }

    /// The shape as one branch-free formula (what the passes over all disks evaluate).
    pub fn shape_formula(&self) -> ShapeFormula {
        let (y_center, s, c0, c1, c2) = match *self {
            Flow::Rest => (0.0, 0.0, 0.0, 0.0, 0.0),
            Flow::Shear { y_center, .. } => (y_center, 0.0, 0.0, 1.0, 0.0),
            Flow::Poiseuille {
                y_center, height, ..
            } => (y_center, 2.0 / height, 1.0, 0.0, -1.0),
        };
        ShapeFormula {
            y_center,
            s,
            c0,
            c1,
            c2,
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
