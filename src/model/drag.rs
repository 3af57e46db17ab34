//! Stokes drag toward the flow, f_i = -6 pi eta r_i (v_i - u(x_i, t)), the one force the fluid
//! puts on a disk. For a flow that is a profile u = A shape(y) e_x it is written as LAMMPS
//! applies it, -gamma_k v + gamma_k A shape(y) e_x with gamma_k = 6 pi eta r_k (`fix viscous`
//! for -gamma v, then `fix addforce` for the push), one compiled loop per shape form; any other
//! flow is asked for u at each disk.
//!
//! The drag at one disk is also a small copyable kernel ([`DragKernel`]) that an integrator may
//! fuse into its own pass over the disks (velocity Verlet sets each force to the drag at the
//! new state as it moves the disk: the same bits, one pass fewer).

use super::{ForceTerm, LammpsFix};
use crate::boundary::Vec2;
use crate::flow::{Flow, Profile, Shape};
use crate::io::g17;
use crate::params::Tuning;
use crate::system::{Species, System};
use wide::f64x4;

/// Stokes drag f = -gamma_k v + gamma_k u e_x, gamma_k = 6 pi eta r_k.
#[derive(Debug, Clone, PartialEq)]
pub struct Drag {
    /// 6 pi eta (LAMMPS's `fix viscous` gamma; scaled by r_k per type).
    pub six_pi_eta: f64,
    /// The flow's profile when it is one (None: u asked for at each disk).
    profile: Option<Profile>,
    /// (gamma_k, push_k) at every species byte k (zero past the species), with gamma_k = 6 pi
    /// eta r_k and push_k = gamma_k * the profile's amplitude a (the coefficient of `fix
    /// addforce`; for an amplitude that varies in time gamma_k, multiplied by a(t) at each
    /// evaluation): indexed by a disk's byte without a bounds check.
    by_kind: Box<[[f64; 2]; 256]>,
    /// gamma_k alone at every species byte (for [`Flow::drag`](crate::flow::Flow::drag)).
    gamma: Box<[f64; 256]>,
    /// The species radii (for LAMMPS's `scale` keywords).
    radii: Vec<f64>,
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

/// The drag on a disk of species k at velocity v and height y, -gamma_k v + push_k shape(y)
/// e_x ([`at`](Self::at) with its own [`form`](Self::form)): the push only when the flow moves,
/// zero when the drag is off. Plain values, so that a loop keeps them in registers.
#[derive(Debug, Clone, Copy)]
pub struct DragKernel<'a> {
    coeffs: &'a [[f64; 2]; 256],
    shape: Shape,
    /// One of [`drag_form`].
    pub form: u8,
    /// The factor of push_k: 1 for a steady flow (push_k holds the amplitude; `push * 1` is
    /// `push`, bit for bit), a(t) for an amplitude in time.
    scale: f64,
}

/// The coefficients of no drag.
static NO_DRAG: [[f64; 2]; 256] = [[0.0; 2]; 256];

impl DragKernel<'static> {
    /// No drag (form `OFF`).
    pub const OFF: DragKernel<'static> = DragKernel {
        coeffs: &NO_DRAG,
        shape: Shape::FLAT,
        form: drag_form::OFF,
        scale: 1.0,
    };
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
            f.x += (push * self.scale) * self.shape.at::<FORM>(y);
        }
        f
    }

    /// [`at`](Self::at) on two disks at once, of species bytes `k`, with their velocities `v`
    /// and positions `x` in the lanes of an f64x4 ([`crate::pairwise`]): the same operations
    /// lane by lane, so the same bits.
    #[inline(always)]
    pub fn at_two<const FORM: u8>(&self, k: [u8; 2], v: f64x4, x: f64x4) -> f64x4 {
        if FORM == drag_form::OFF {
            return f64x4::ZERO;
        }
        let ([ga, pa], [gb, pb]) = (self.coeffs[k[0] as usize], self.coeffs[k[1] as usize]);
        let f = -(f64x4::new([ga, ga, gb, gb]) * v);
        if FORM == drag_form::FLAT {
            return f;
        }
        let (x, f) = (x.to_array(), f.to_array());
        let push = |p: f64, y: f64| (p * self.scale) * self.shape.at::<FORM>(y);
        f64x4::new([f[0] + push(pa, x[1]), f[1], f[2] + push(pb, x[3]), f[3]])
    }
}

impl DragKernel<'_> {
    /// `f[i]` = the drag at disk i for a run of disks (velocities, positions, species), one loop
    /// per form. (Plain slice arguments, which the compiler knows do not overlap.)
    #[inline(always)]
    pub fn set(&self, f: &mut [Vec2], v: &[Vec2], x: &[Vec2], k: &[u8]) {
        crate::with_drag_form!(self.form, F => {
            for (f, ((v, x), k)) in f.iter_mut().zip(v.iter().zip(x).zip(k)) {
                *f = self.at::<F>(*k, *v, x.y);
            }
        })
    }
}

impl Drag {
    /// Drag of viscosity `eta` (0: no drag) toward `flow`.
    pub fn new(eta: f64, species: &[Species], flow: &dyn Flow) -> Drag {
        let six_pi_eta = 6.0 * std::f64::consts::PI * eta;
        let profile = flow.profile();
        // A steady amplitude is folded into push_k (LAMMPS's coefficient); one in time is
        // applied at each evaluation.
        let amplitude = profile.map_or(0.0, |p| match p.amplitude {
            crate::flow::Rate::Constant(a) => a,
            _ => 1.0,
        });
        let mut by_kind = Box::new([[0.0; 2]; 256]);
        for (c, s) in by_kind.iter_mut().zip(species) {
            let gamma = six_pi_eta * s.radius;
            *c = [gamma, gamma * amplitude];
        }
        let mut gamma = Box::new([0.0; 256]);
        for (g, c) in gamma.iter_mut().zip(by_kind.iter()) {
            *g = c[0];
        }
        Drag {
            six_pi_eta,
            profile,
            by_kind,
            gamma,
            radii: species.iter().map(|s| s.radius).collect(),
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

    /// The drag at one disk at time `t` as a small copyable kernel (None when the flow is
    /// not a profile).
    pub fn kernel(&self, t: f64) -> Option<DragKernel<'_>> {
        let p = self.profile?;
        let form = if self.is_off() {
            drag_form::OFF
        } else if p.amplitude.is_zero() {
            drag_form::FLAT
        } else {
            p.shape.form
        };
        let scale = match p.amplitude {
            crate::flow::Rate::Constant(_) => 1.0,
            a => a.at(t),
        };
        Some(DragKernel {
            coeffs: &self.by_kind,
            shape: p.shape,
            form,
            scale,
        })
    }
}

impl ForceTerm for Drag {
    fn name(&self) -> &'static str {
        "drag"
    }

    /// Every force set to the drag alone (one pass instead of clearing and adding).
    fn set(&self, sys: &System, flow: &dyn Flow, t: f64, tuning: &Tuning, force: &mut [Vec2]) {
        let data = (force, &sys.vel[..], &sys.pos[..], &sys.kind[..]);
        if self.is_off() {
            crate::parallel::blocks(tuning, data, |_, (f, ..)| f.fill(Vec2::zeros()));
            return;
        }
        match self.kernel(t) {
            // One run of disks: a plain loop, which the compiler keeps tight (the parallel
            // path hands each thread blocks of it rather than single disks).
            Some(drag) => {
                crate::parallel::blocks(tuning, data, |_, (f, v, x, k)| drag.set(f, v, x, k));
            }
            // A field: the flow computes the drag in one call (a solved fluid interpolates
            // and spreads the reaction for its coupling in the same pass).
            None => {
                let d = crate::flow::DragInput {
                    pos: &sys.pos,
                    vel: &sys.vel,
                    kind: &sys.kind,
                    gamma: &self.gamma,
                    time: t,
                };
                flow.drag(d, data.0);
            }
        }
    }

    fn add(&self, sys: &System, flow: &dyn Flow, t: f64, tuning: &Tuning, force: &mut [Vec2]) {
        let mut own = vec![Vec2::zeros(); force.len()];
        self.set(sys, flow, t, tuning, &mut own);
        for (f, g) in force.iter_mut().zip(own) {
            *f += g;
        }
    }

    fn fused(&self, t: f64) -> Option<DragKernel<'_>> {
        self.kernel(t)
    }

    /// `fix viscous` with gamma = 6 pi eta scaled by r_T per type, and `fix addforce` with the
    /// atom-style variable push_T * shape(y), exactly as [`DragKernel::at`] evaluates it.
    fn lammps(&self, _sys: &System, flow: &dyn Flow) -> Result<LammpsFix, String> {
        let mut fix = LammpsFix::default();
        if self.is_off() {
            return Ok(fix);
        }
        let Some(p) = self.profile else {
            return Err(format!(
                "the drag toward the flow `{}` needs u at every disk, which LAMMPS's fix \
                 addforce cannot evaluate",
                flow.name()
            ));
        };
        let scales: Vec<String> = (self.radii.iter().enumerate())
            .map(|(k, r)| format!("scale {} {}", k + 1, g17(*r)))
            .collect();
        fix.add(
            &format!(
                "fix             drag all viscous {} {}",
                g17(self.six_pi_eta),
                scales.join(" ")
            ),
            "unfix           drag",
        );
        if !p.amplitude.is_zero() {
            let coef: Vec<String> = (0..self.radii.len())
                .map(|k| format!("{}*(type=={})", g17(self.push(k)), k + 1))
                .collect();
            // An amplitude in time: an equal-style variable of `time` multiplies push_k.
            let (amp, coef) = match p.amplitude {
                crate::flow::Rate::Constant(_) => (String::new(), format!("({})", coef.join("+"))),
                a => (
                    format!("variable        amp equal {}\n", a.lammps()),
                    format!("(({})*v_amp)", coef.join("+")),
                ),
            };
            fix.add(
                &format!(
                    "{amp}variable        fx atom {coef}*{}\nfix             push all addforce v_fx 0.0 0.0",
                    p.shape.lammps()
                ),
                "unfix           push",
            );
        }
        Ok(fix)
    }

    fn clone_box(&self) -> Box<dyn ForceTerm> {
        Box::new(self.clone())
    }
}
