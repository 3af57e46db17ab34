//! Interaction model: the normal contact law (a trait, so other laws can join), the per
//! species-pair coefficient table, and the Stokes drag toward a background flow.

pub mod forces;

use crate::boundary::Vec2;
use crate::flow::Flow;
use crate::system::{Species, System};
use rayon::prelude::*;

/// A normal contact law: scalar normal force (positive = repulsive) from the overlap
/// `delta = r_i + r_j - |x_i - x_j| > 0` and the normal relative velocity `vn = (v_i - v_j).n`.
pub trait ContactLaw: Send + Sync {
    /// Coefficients for a pair of species with radii and masses.
    fn pair(&self, a: &Species, b: &Species) -> PairCoeffs;
    /// Short name for reports.
    fn name(&self) -> &'static str;
}

/// Coefficients of one species pair for the linear damped law
/// F = k*delta - eta_n*meff*vn, meff = m_i m_j/(m_i + m_j) of the two disks
/// (LAMMPS `hooke K eta_n damping mass_velocity`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairCoeffs {
    /// Spring constant k.
    pub stiffness: f64,
    /// Damping prefactor eta_n (= 2 kappa): damping coefficient = eta_n * meff.
    pub damping_ratio: f64,
    /// eta_n * meff for the species masses (used when every disk has its species' mass).
    pub damping: f64,
    /// 1 / min(r_a, r_b), to report overlaps in units of the smaller radius.
    pub inv_min_radius: f64,
}

/// The paper's law: k = mu_ij (reduced mass), damping 2 kappa mu_ij, so the restitution
/// e = exp(-pi kappa / sqrt(1 - kappa^2)) is the same for every pair, independent of mass and
/// speed, and an elastic contact lasts pi.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConstantRestitution {
    /// Restitution coefficient e in (0, 1].
    pub restitution: f64,
}

impl ConstantRestitution {
    /// kappa = 1/sqrt(1 + (pi/ln e)^2); 0 for e = 1.
    pub fn kappa(&self) -> f64 {
        kappa(self.restitution)
    }
}

/// kappa = 1/sqrt(1 + (pi/ln e)^2), the damping parameter of restitution e.
pub fn kappa(e: f64) -> f64 {
    1.0 / (1.0 + (std::f64::consts::PI / e.ln()).powi(2)).sqrt()
}

/// Contact duration pi/sqrt(1 - kappa^2) of the linear damped law in the paper's units.
pub fn contact_time(e: f64) -> f64 {
    std::f64::consts::PI / (1.0 - kappa(e).powi(2)).sqrt()
}

/// Reduced mass m_a m_b/(m_a + m_b), in the operation order LAMMPS uses for meff.
#[inline]
pub fn reduced_mass(ma: f64, mb: f64) -> f64 {
    ma * mb / (ma + mb)
}

impl ContactLaw for ConstantRestitution {
    fn pair(&self, a: &Species, b: &Species) -> PairCoeffs {
        let mu = reduced_mass(a.mass, b.mass);
        let eta_n = 2.0 * self.kappa();
        PairCoeffs {
            stiffness: mu,
            damping_ratio: eta_n,
            damping: eta_n * mu,
            inv_min_radius: 1.0 / a.radius.min(b.radius),
        }
    }
    fn name(&self) -> &'static str {
        "constant_restitution"
    }
}

/// Coefficients for every species pair (row-major, symmetric).
#[derive(Debug, Clone, PartialEq)]
pub struct PairTable {
    n: usize,
    coeffs: Vec<PairCoeffs>,
}

impl PairTable {
    /// Evaluate `law` for every species pair.
    pub fn new(law: &dyn ContactLaw, species: &[Species]) -> PairTable {
        let n = species.len();
        let mut coeffs = Vec::with_capacity(n * n);
        for a in species {
            for b in species {
                coeffs.push(law.pair(a, b));
            }
        }
        PairTable { n, coeffs }
    }

    /// Coefficients of species pair (a, b).
    #[inline(always)]
    pub fn get(&self, a: usize, b: usize) -> &PairCoeffs {
        &self.coeffs[a * self.n + b]
    }

    /// Number of species.
    pub fn len(&self) -> usize {
        self.n
    }

    /// True when there are no species.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }
}

/// Stokes drag f = -gamma_k v + gamma_k u(y) e_x with gamma_k = 6 pi eta r_k, split as LAMMPS
/// applies it (`fix viscous` for -gamma v, then `fix addforce` for +gamma u(y)).
#[derive(Debug, Clone, PartialEq)]
pub struct Drag {
    /// 6 pi eta (LAMMPS's `fix viscous` gamma; scaled by r_k per type).
    pub six_pi_eta: f64,
    /// (gamma_k, push_k) at every species byte k (zero past the species), with gamma_k = 6 pi
    /// eta r_k and push_k = gamma_k * the flow's amplitude (the coefficient of `fix addforce`):
    /// indexed by a disk's byte without a bounds check.
    by_kind: Box<[[f64; 2]; 256]>,
}

/// The forms of the drag at one disk ([`DragKernel::form`]): those of the flow's shape
/// ([`crate::flow::form`]; `FLAT` also when the flow does not move, as LAMMPS then has no
/// `fix addforce`), or `OFF` (no drag at all).
pub mod drag_form {
    pub use crate::flow::form::{FLAT, LINEAR, PARABOLIC};
    /// No drag: zero force.
    pub const OFF: u8 = 3;
}

/// Run `$body` with `$F` a constant equal to the drag form `$form` (one of [`drag_form`]), so
/// that a loop in it is compiled once per form.
#[macro_export]
macro_rules! with_drag_form {
    ($form:expr, $F:ident => $body:expr) => {
        match $form {
            $crate::model::drag_form::FLAT => {
                const $F: u8 = $crate::model::drag_form::FLAT;
                $body
            }
            $crate::model::drag_form::LINEAR => {
                const $F: u8 = $crate::model::drag_form::LINEAR;
                $body
            }
            $crate::model::drag_form::PARABOLIC => {
                const $F: u8 = $crate::model::drag_form::PARABOLIC;
                $body
            }
            _ => {
                const $F: u8 = $crate::model::drag_form::OFF;
                $body
            }
        }
    };
}

/// The drag on a disk of species k at velocity v and height y, -gamma_k v + gamma_k u(y) e_x
/// ([`at`](Self::at) with its own [`form`](Self::form)): the push only when the flow moves,
/// zero when the drag is off. Plain values, so that a loop keeps them in registers.
#[derive(Debug, Clone, Copy)]
pub struct DragKernel<'a> {
    coeffs: &'a [[f64; 2]; 256],
    shape: crate::flow::Shape,
    /// One of [`drag_form`].
    pub form: u8,
}

impl DragKernel<'_> {
    /// The drag on a disk of species byte `k` at velocity `v` and height `y`, for `FORM` =
    /// `self.form`.
    #[inline(always)]
    pub fn at<const FORM: u8>(&self, k: u8, v: Vec2, y: f64) -> Vec2 {
        if FORM == drag_form::OFF {
            return Vec2::zeros();
        }
        let [g, push] = self.coeffs[k as usize];
        let mut f = Vec2::new(-(g * v.x), -(g * v.y));
        if FORM != drag_form::FLAT {
            f.x += push * self.shape.at::<FORM>(y);
        }
        f
    }
}

impl Drag {
    /// Drag of viscosity `eta` (0: no drag) toward `flow`.
    pub fn new(eta: f64, species: &[Species], flow: &Flow) -> Drag {
        let six_pi_eta = 6.0 * std::f64::consts::PI * eta;
        let mut by_kind = Box::new([[0.0; 2]; 256]);
        for (c, s) in by_kind.iter_mut().zip(species) {
            let gamma = six_pi_eta * s.radius;
            *c = [gamma, gamma * flow.amplitude()];
        }
        Drag {
            six_pi_eta,
            by_kind,
        }
    }

    /// push_k = gamma_k * amplitude of species k (the coefficient of `fix addforce`).
    pub fn push(&self, k: usize) -> f64 {
        self.by_kind.get(k).map_or(0.0, |c| c[1])
    }

    /// True when the drag is zero.
    pub fn is_off(&self) -> bool {
        self.six_pi_eta == 0.0
    }

    /// The drag at one disk as a small copyable kernel for the passes over all disks.
    pub fn kernel(&self, flow: &Flow) -> DragKernel<'_> {
        let shape = flow.shape_fn();
        let form = if self.is_off() {
            drag_form::OFF
        } else if flow.amplitude() == 0.0 {
            drag_form::FLAT
        } else {
            shape.form
        };
        DragKernel {
            coeffs: &self.by_kind,
            shape,
            form,
        }
    }

    /// Start a force evaluation: every force set to the drag alone, -gamma_k v + gamma_k u(y)
    /// e_x (the pair forces are then added to it; one pass instead of clearing and adding).
    pub fn start(&self, sys: &mut System, flow: &Flow) {
        let n = sys.len();
        sys.force.resize(n, Vec2::zeros());
        if self.is_off() {
            sys.clear_forces();
            return;
        }
        // One run of disks: a plain loop, which the compiler keeps tight (the parallel path
        // hands each thread blocks of it rather than single disks).
        let drag = self.kernel(flow);
        let run = |f: &mut [Vec2], v: &[Vec2], x: &[Vec2], k: &[u8]| {
            crate::with_drag_form!(drag.form, F => {
                for (f, ((v, x), k)) in f.iter_mut().zip(v.iter().zip(x).zip(k)) {
                    *f = drag.at::<F>(*k, *v, x.y);
                }
            })
        };
        if crate::system::parallel(n) {
            (sys.force
                .par_chunks_mut(crate::system::BLOCK)
                .zip(sys.vel.par_chunks(crate::system::BLOCK)))
            .zip(
                sys.pos
                    .par_chunks(crate::system::BLOCK)
                    .zip(sys.kind.par_chunks(crate::system::BLOCK)),
            )
            .for_each(|((f, v), (x, k))| run(f, v, x, k));
        } else {
            run(&mut sys.force, &sys.vel, &sys.pos, &sys.kind);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kappa_of_paper_restitution() {
        approx::assert_abs_diff_eq!(kappa(0.8), 0.070_850, epsilon = 1e-6);
        approx::assert_abs_diff_eq!(contact_time(0.8), 3.14951, epsilon = 1e-5);
        assert_eq!(kappa(1.0), 0.0);
    }
}
