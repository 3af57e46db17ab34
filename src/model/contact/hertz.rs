//! A Hertzian normal contact with Tsuji's damping, as LAMMPS's `pair granular hertz K e
//! damping tsuji`: with the overlap delta and R = r_i r_j/(r_i + r_j),
//! a = sqrt(R delta), F = K a delta - alpha(e) sqrt(meff K a) v_n, K = s mu_ij (s the
//! `contact.stiffness` scale), and alpha(e) LAMMPS's polynomial fit of Tsuji et al. (1992),
//! alpha = 1.2728 - 4.2783 e + 11.087 e^2 - 22.348 e^3 + 27.467 e^4 - 18.022 e^5 + 4.8218 e^6.
//! The damping scales with the spring as the overlap grows, so the restitution does not depend
//! on the impact speed (the fit gives about e: see the tests); an elastic contact (e = 1, alpha
//! = 0 exactly here, where the fit would leave 3e-4) lasts
//! t_c = 3.2181 (meff^2 / (K^2 R v))^(1/5) at impact speed v.
//!
//! LAMMPS: `pair_coeff I J hertz K e damping tsuji tangential linear_nohistory 0 0`
//! (src/GRANULAR/pair_granular.cpp: knfac = K a, Fne = K delta a, damp_normal =
//! sqrt(meff knfac), Fdamp = -alpha damp_normal vnnr), and for e = 1 `hertz K 0 damping
//! velocity` (no damping).

use super::{ContactLaw, LANES, Overlap, Real, lanes, reduced_mass};
use crate::io::g17;
use crate::system::Species;
use wide::f64x4;

/// The law's name in configs.
pub const NAME: &str = "hertz";

/// LAMMPS's `powint(x, n)` (src/math_special.h): x^n by squaring, in its operation order.
fn powint(x: f64, n: u32) -> f64 {
    if x == 0.0 {
        return 0.0;
    }
    let (mut yy, mut ww, mut nn) = (1.0, x, n);
    while nn != 0 {
        if nn & 1 == 1 {
            yy *= ww;
        }
        nn >>= 1;
        ww *= ww;
    }
    yy
}

/// Tsuji's damping coefficient alpha(e) as LAMMPS computes it from the restitution e
/// (`PairGranular::coeff`), 0 for e = 1.
pub fn tsuji_alpha(e: f64) -> f64 {
    if e == 1.0 {
        return 0.0;
    }
    1.2728 - 4.2783 * e + 11.087 * (e * e) - 22.348 * (e * e * e) + 27.467 * powint(e, 4)
        - 18.022 * powint(e, 5)
        + 4.8218 * powint(e, 6)
}

/// The elastic Hertz contact time at impact speed v for F = K sqrt(R) delta^(3/2):
/// t_c = 2 (5/4)^(2/5) I (meff^2 / (K^2 R v))^(1/5) = 3.2181 (...)^(1/5), with
/// I = int_0^1 (1 - x^(5/2))^(-1/2) dx = Gamma(2/5) Gamma(1/2) / (5/2 Gamma(9/10)) = 1.47164
/// (the overlap peaks at delta_m = (5 meff v^2 / (4 K sqrt(R)))^(2/5)).
pub fn elastic_contact_time(meff: f64, k: f64, r_eff: f64, v: f64) -> f64 {
    const I: f64 = 1.471_637_592_162_352;
    2.0 * 1.25f64.powf(0.4) * I * (meff * meff / (k * k * r_eff * v)).powf(0.2)
}

/// The Hertz law with Tsuji damping.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HertzTsuji {
    /// Restitution e in (0, 1].
    pub restitution: f64,
    /// s: K = s mu_ij.
    pub stiffness: f64,
}

/// The coefficients of one species pair.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coeffs<R> {
    /// K.
    pub k: R,
    /// R = r_a r_b / (r_a + r_b).
    pub r_eff: R,
    /// alpha(e).
    pub alpha: R,
}

impl ContactLaw for HertzTsuji {
    type Coeffs<R: Real> = Coeffs<R>;
    type History = ();

    fn name(&self) -> &'static str {
        NAME
    }

    fn coeffs(&self, a: &Species, b: &Species) -> Coeffs<f64> {
        let radsum = a.radius + b.radius;
        Coeffs {
            k: self.stiffness * reduced_mass(a.mass, b.mass),
            r_eff: a.radius * b.radius / radsum,
            alpha: tsuji_alpha(self.restitution),
        }
    }

    #[inline(always)]
    fn gather(c: [&Coeffs<f64>; LANES]) -> Coeffs<f64x4> {
        Coeffs {
            k: lanes(|l| c[l].k),
            r_eff: lanes(|l| c[l].r_eff),
            alpha: lanes(|l| c[l].alpha),
        }
    }

    #[inline(always)]
    fn normal_force<R: Real, const PER_ATOM_MASS: bool>(
        c: &Coeffs<R>,
        o: &Overlap<R>,
        _history: &mut (),
    ) -> R {
        let d_r = o.delta * c.r_eff;
        let a = d_r.sqrt();
        let fne = c.k * o.delta * a;
        let knfac = c.k * a;
        let damp_normal = (o.meff * knfac).sqrt();
        let fdamp = -(c.alpha * damp_normal) * o.vn;
        fne + fdamp
    }

    fn elastic_energy(c: &Coeffs<f64>, delta: f64) -> f64 {
        0.4 * c.k * (c.r_eff * delta).sqrt() * delta * delta
    }

    fn lammps_pair_coeff(&self, c: &Coeffs<f64>) -> Result<String, String> {
        Ok(if self.restitution == 1.0 {
            format!("hertz {} 0 damping velocity", g17(c.k))
        } else {
            format!("hertz {} {} damping tsuji", g17(c.k), g17(self.restitution))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tsuji_alpha_is_lammps_polynomial_and_zero_when_elastic() {
        assert_eq!(tsuji_alpha(1.0), 0.0);
        let e: f64 = 0.8;
        let direct = 1.2728 - 4.2783 * e + 11.087 * e.powi(2) - 22.348 * e.powi(3)
            + 27.467 * e.powi(4)
            - 18.022 * e.powi(5)
            + 4.8218 * e.powi(6);
        approx::assert_relative_eq!(tsuji_alpha(e), direct, max_relative = 1e-12);
        assert!(tsuji_alpha(0.5) > tsuji_alpha(0.8));
        assert_eq!(powint(2.0, 5), 32.0);
    }
}
