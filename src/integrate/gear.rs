//! The fourth-order (five-value) Gear predictor-corrector for x'' = f(x, x')/m.
//!
//! Predictor: Taylor series of x, v, a, b = x''', c = x'''' over dt. Forces are evaluated at
//! the predicted positions and velocities; with dr2 = (dt^2/2)(f/m - a_pred) the scaled values
//! r_k = dt^k/k! x^(k) are corrected by r_k += c_k dr2. The coefficients are Gear's for a
//! five-value method, c = (19/90, 3/4, 1, 1/2, 1/12), with c0 = 19/90 instead of 19/120
//! because the forces depend on velocity (Allen & Tildesley, Computer Simulation of Liquids,
//! Table E.1 and its note on velocity-dependent forces).
//!
//! Within [`Integrator::advance_by`] (periodic in y) a step's corrector is left to the next
//! step, whose predictor runs in the same pass over the disks (each disk loaded and stored
//! once, the same operations in the same order: trajectories are bit-identical); the state is
//! the step's whenever `advance_by` returns.

use super::{Dynamics, Integrator, Pending, reflect_walls};
use crate::boundary::Vec2;
use crate::model::DragKernel;
use crate::model::contact::Real;
use crate::parallel;
use crate::params::Tuning;
use crate::system::System;

/// Corrector coefficients c_0..c_4 for velocity-dependent forces.
pub const GEAR_COEFFS: [f64; 5] = [19.0 / 90.0, 3.0 / 4.0, 1.0, 1.0 / 2.0, 1.0 / 12.0];

/// Gear state: acceleration and the third and fourth derivatives of each position.
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub struct Gear {
    pub acc: Vec<Vec2>,
    pub jerk: Vec<Vec2>,
    pub snap: Vec<Vec2>,
    /// The scaled corrector coefficients of the last step when it left its corrector to the
    /// next one (see [`Gear::coefficients`]); never in a checkpoint, which is written after a
    /// step whose state is whole.
    #[serde(skip)]
    pending: Option<[f64; 5]>,
}

impl Gear {
    /// Whether a Gear state read back fits `sys` ([`super::per_disk_fit`]).
    fn fits(&self, sys: &System) -> Result<(), String> {
        let finite = |v: Vec2| v.x.is_finite() && v.y.is_finite();
        super::per_disk_fit("accelerations", &self.acc, sys, finite)?;
        super::per_disk_fit("jerks", &self.jerk, sys, finite)?;
        super::per_disk_fit("snaps", &self.snap, sys, finite)
    }
}

/// The time steps Gear's arithmetic takes: its predictor's powers up to dt^4 and its
/// corrector's coefficients from dt^2 to 1/dt^2 ([`Gear::coefficients`]) stay finite and normal.
pub const GEAR_TIME_STEPS: std::ops::RangeInclusive<f64> = 1e-150..=1e75;

impl Integrator for Gear {
    fn refuses_time_step(&self, dt: f64) -> Option<String> {
        (!GEAR_TIME_STEPS.contains(&dt)).then(|| {
            format!(
                "the Gear integrator scales by dt^4 and 1/dt^2, which leave the range of f64; must lie in [{:e}, {:e}]",
                GEAR_TIME_STEPS.start(),
                GEAR_TIME_STEPS.end()
            )
        })
    }

    fn setup(&mut self, sys: &mut System, d: &mut Dynamics) {
        d.forces.compute(sys);
        let n = sys.len();
        self.acc = (0..n).map(|i| sys.force[i] / sys.mass[i]).collect();
        self.jerk = vec![Vec2::zeros(); n];
        self.snap = vec![Vec2::zeros(); n];
        self.pending = None;
    }

    fn step(&mut self, sys: &mut System, d: &mut Dynamics) {
        self.step_then(sys, d, true);
    }

    fn step_then(&mut self, sys: &mut System, d: &mut Dynamics, sync: bool) {
        let dt = d.dt;
        let (dt2, dt3, dt4) = (dt * dt / 2.0, dt * dt * dt / 6.0, dt * dt * dt * dt / 24.0);
        let steps = [dt, dt2, dt3, dt4];
        let tuning = d.forces.tuning;
        // Plain loops over runs of disks; the parallel path hands each thread blocks of them.
        let (acc, jerk, snap) = (&mut self.acc[..], &mut self.jerk[..], &mut self.snap[..]);
        // Without walls the pass also starts the next forces from the drag at the predicted
        // state (walls reflect some disks after it: there the force evaluation sets the drag).
        // The forces of the step's end: the flow at its time (sys.time moves on below).
        let t = sys.time + dt;
        let drag = d.forces.fused(t).filter(|_| sys.cell.y_periodic);
        let fused = drag.is_some();
        // The last step's corrector, when it left it to this one, then this step's predictor.
        let k = self.pending.take();
        let (x, v, f) = (&mut sys.pos[..], &mut sys.vel[..], &mut sys.force[..]);
        let data = (x, v, acc, jerk, snap, f, &sys.mass[..], &sys.kind[..]);
        let off = DragKernel::OFF;
        parallel::blocks(&tuning, data, |_, run| match (k, drag) {
            (Some(k), Some(dr)) => {
                crate::with_drag_form!(dr.form, F => pass::<true, true, F>(run, k, steps, dr))
            }
            (None, Some(dr)) => {
                crate::with_drag_form!(dr.form, F => pass::<false, true, F>(run, [0.0; 5], steps, dr))
            }
            (Some(k), None) => pass::<true, true, KEEP_FORCE>(run, k, steps, off),
            (None, None) => pass::<false, true, KEEP_FORCE>(run, [0.0; 5], steps, off),
        });
        self.reflect(sys);
        let n = sys.step + 1;
        d.schedule.before_forces(sys, n, dt);
        d.forces.advance_flow(dt);
        d.forces.compute_after_pass(sys, t, fused);
        let k = Gear::coefficients(dt);
        // Between walls the corrected disks are reflected at once; else the next step may
        // take the corrector.
        if sync || !sys.cell.y_periodic {
            self.correct(sys, &tuning, k);
        } else {
            self.pending = Some(k);
        }
        sys.step = n;
        sys.time += dt;
        d.schedule.end_of_step(sys, n);
    }

    fn pending(&self) -> Option<Pending<'_>> {
        let [k0, k1, ..] = self.pending?;
        Some(Pending::Correction {
            acc: &self.acc,
            k0,
            k1,
        })
    }

    fn sync(&mut self, sys: &mut System, d: &mut Dynamics) {
        if let Some(k) = self.pending.take() {
            self.correct(sys, &d.forces.tuning, k);
        }
    }

    fn save(&self) -> crate::error::Result<String> {
        if self.pending.is_some() {
            let why = "a Gear state whose corrector is left to the next step";
            return Err(crate::error::Error::io("checkpoint", why));
        }
        crate::checkpoint::to_json(self)
    }

    fn restore(&mut self, json: &str, sys: &System) -> Result<(), String> {
        let saved: Self = crate::checkpoint::from_json(json)?;
        saved.fits(sys)?;
        *self = saved;
        Ok(())
    }

    fn name(&self) -> &'static str {
        "gear"
    }

    fn reorder(&mut self, order: &[u32], tuning: &Tuning) {
        for d in [&mut self.acc, &mut self.jerk, &mut self.snap] {
            if d.len() == order.len() {
                crate::system::permute(d, order, tuning);
            }
        }
    }
}

/// The arrays of a run of disks a pass reads and writes: x, v, a, b, c, the forces, the
/// masses and the species bytes.
type Run<'a> = (
    &'a mut [Vec2],
    &'a mut [Vec2],
    &'a mut [Vec2],
    &'a mut [Vec2],
    &'a mut [Vec2],
    &'a mut [Vec2],
    &'a [f64],
    &'a [u8],
);

/// The form of [`pass`] that leaves the forces alone (walls: the drag follows the reflections;
/// a force field without a single fusable term).
const KEEP_FORCE: u8 = u8::MAX;

/// A pass over a run of disks: with CORRECT the corrector of the scaled coefficients `k`
/// ([`Gear::coefficients`]) from the forces f and masses m, then with PREDICT the predictor,
/// the Taylor series of x, v, a, b over dt with `steps` = [dt, dt^2/2, dt^3/6, dt^4/24], and
/// then, unless DRAG is [`KEEP_FORCE`], the force set to the `drag` of that form at the
/// predicted state (the forces of the next evaluation start from it). Both
/// in one pass when a step's corrector is left to the next step, each disk's values loaded and
/// stored once. Two disks at a time in the lanes of an f64x4, (x.x, x.y) of one and of the
/// next ([`crate::pairwise`]), the last one of an odd run coordinate by coordinate: the
/// operations of the formulas in their order, lane by lane.
#[inline(always)]
fn pass<const CORRECT: bool, const PREDICT: bool, const DRAG: u8>(
    (x, v, a, b, c, f, m, kind): Run,
    k: [f64; 5],
    steps: [f64; 4],
    drag: DragKernel,
) {
    use crate::pairwise::{flat_mut, load, spread, store};
    use wide::f64x4;
    let (x, v, a, b, c) = (
        flat_mut(x),
        flat_mut(v),
        flat_mut(a),
        flat_mut(b),
        flat_mut(c),
    );
    let f = flat_mut(f);
    let (k4, steps4) = (k.map(f64x4::splat), steps.map(f64x4::splat));
    let state = (x.chunks_exact_mut(4).zip(v.chunks_exact_mut(4)))
        .zip(a.chunks_exact_mut(4).zip(b.chunks_exact_mut(4)))
        .zip(c.chunks_exact_mut(4));
    let given = f
        .chunks_exact_mut(4)
        .zip(m.chunks_exact(2).zip(kind.chunks_exact(2)));
    for ((((x, v), (a, b)), c), (f, (m, kind))) in state.zip(given) {
        let mut r = [load(x), load(v), load(a), load(b), load(c)];
        if CORRECT {
            correct(&mut r, load(f), spread(m), k4);
        }
        if PREDICT {
            predict(&mut r, steps4);
        }
        if DRAG != KEEP_FORCE {
            store(f, drag.at_two::<DRAG>([kind[0], kind[1]], r[1], r[0]));
        }
        for (out, r) in [x, v, a, b, c].into_iter().zip(r) {
            store(out, r);
        }
    }
    // The last disk of an odd run: its x and y parts one at a time.
    if m.len() % 2 == 1 {
        let i = m.len() - 1;
        for j in [2 * i, 2 * i + 1] {
            let mut r = [x[j], v[j], a[j], b[j], c[j]];
            if CORRECT {
                correct(&mut r, f[j], m[i], k);
            }
            if PREDICT {
                predict(&mut r, steps);
            }
            [x[j], v[j], a[j], b[j], c[j]] = r;
        }
        if DRAG != KEEP_FORCE {
            let g = drag.at::<DRAG>(kind[i], Vec2::new(v[2 * i], v[2 * i + 1]), x[2 * i + 1]);
            (f[2 * i], f[2 * i + 1]) = (g.x, g.y);
        }
    }
}

/// The corrector on lanes `r` = [x, v, a, b, c] (f64x4, or f64 for one coordinate) from the
/// force `f` and mass `m` of each lane's disk: da = f/m - a, r_k += k_k da.
#[inline(always)]
fn correct<T: Real>(r: &mut [T; 5], f: T, m: T, [k0, k1, c2, k3, k4]: [T; 5]) {
    let [x, v, a, b, c] = *r;
    let da = f / m - a;
    *r = [
        x + da * k0,
        v + da * k1,
        a + da * c2,
        b + da * k3,
        c + da * k4,
    ];
}

/// The predictor on lanes `r` = [x, v, a, b, c]: the Taylor series of x, v, a, b over dt.
#[inline(always)]
fn predict<T: Real>(r: &mut [T; 5], [dt, dt2, dt3, dt4]: [T; 4]) {
    let [x, v, a, b, c] = *r;
    *r = [
        x + (((v * dt + a * dt2) + b * dt3) + c * dt4),
        v + ((a * dt + b * dt2) + c * dt3),
        a + (b * dt + c * dt2),
        b + c * dt,
        c,
    ];
}

impl Gear {
    /// The corrector's coefficients scaled to the values r_k of a step `dt`:
    /// [c0 dt^2/2, c1 dt/2, c2, 3 c3/dt, 12 c4/dt^2].
    fn coefficients(dt: f64) -> [f64; 5] {
        let [c0, c1, c2, c3, c4] = GEAR_COEFFS;
        [
            c0 * dt * dt / 2.0,
            c1 * dt / 2.0,
            c2,
            c3 * 3.0 / dt,
            c4 * 12.0 / (dt * dt),
        ]
    }

    /// The corrector of every disk with the coefficients `k`, then the walls' reflection.
    fn correct(&mut self, sys: &mut System, tuning: &Tuning, k: [f64; 5]) {
        let (acc, jerk, snap) = (&mut self.acc[..], &mut self.jerk[..], &mut self.snap[..]);
        let (x, v, f) = (&mut sys.pos[..], &mut sys.vel[..], &mut sys.force[..]);
        let data = (x, v, acc, jerk, snap, f, &sys.mass[..], &sys.kind[..]);
        let off = DragKernel::OFF;
        parallel::blocks(tuning, data, |_, run| {
            pass::<true, false, KEEP_FORCE>(run, k, [0.0; 4], off)
        });
        self.reflect(sys);
    }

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
