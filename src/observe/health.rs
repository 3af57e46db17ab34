//! The health check after every step: finite positions and velocities, and no overlap deeper
//! than a limit; and the last good state to fall back on.

use super::{Built, Entry, Observer, Report, Setup, Trigger, View};
use crate::boundary::Vec2;
use crate::error::{Error, Result};
use crate::integrate::{Dynamics, Pending};
use crate::pairwise::spread;
use crate::system::System;
use wide::f64x4;

/// Check a state after a step: finite positions and velocities, and (when `overlap_limit` is
/// given) no overlap deeper than `overlap_limit` times the smaller radius of the pair.
pub fn check_health(sys: &System, dyn_: &Dynamics, overlap_limit: Option<f64>) -> Result<()> {
    check_step(sys, None, dyn_, overlap_limit)
}

/// The sum of a disk's coordinates: non-finite when one is.
#[inline(always)]
fn coordinate_sum(x: Vec2, v: Vec2) -> f64 {
    (x.x + x.y) + (v.x + v.y)
}

/// The larger of two numbers by `>`, not f64::max, so that the loops vectorise (a NaN is
/// caught by the coordinate sum).
#[inline(always)]
fn larger(a: f64, b: f64) -> f64 {
    if a > b { a } else { b }
}

/// A velocity's largest component.
#[inline(always)]
fn speed(v: Vec2) -> f64 {
    larger(v.x.abs(), v.y.abs())
}

/// Two disks' vectors in one f64x4: (a.x, a.y, b.x, b.y), one load from a slice.
#[inline(always)]
fn two(a: Vec2, b: Vec2) -> f64x4 {
    f64x4::new([a.x, a.y, b.x, b.y])
}

/// The sum of every coordinate (non-finite when one is) and the largest velocity component
/// of the step, in one pass over two disks at a time in vector lanes (a NaN, which the sum
/// reports, may leave the largest component NaN: `fast_max`); with a `pending` step's work the
/// positions and velocities are the held ones plus it, each component rounded as
/// [`Pending::step_state`] rounds it: Verlet's kick v + (dtfm f), Gear's corrector
/// x + (f/m - a) k0, v + (f/m - a) k1. (The sum's order differs from a disk-by-disk sum: it
/// only tells whether a coordinate is not finite, and an overflow of the sum alone is found
/// out by the search for the disk.)
fn scan(sys: &System, pending: Option<Pending>) -> (f64, f64) {
    let (mut sum, mut fastest) = ([f64x4::ZERO; 2], [f64x4::ZERO; 2]);
    let (pos, vel) = (sys.pos.chunks_exact(4), sys.vel.chunks_exact(4));
    let (force, mass) = (sys.force.chunks_exact(4), sys.mass.chunks_exact(4));
    let whole = 4 * pos.len();
    let mut add = |h: usize, x: f64x4, v: f64x4| {
        sum[h] += x + v;
        fastest[h] = fastest[h].fast_max(v.abs());
    };
    match pending {
        Some(Pending::Kick(dtfm)) => {
            for (((x, v), f), m) in pos.zip(vel).zip(force).zip(dtfm.chunks_exact(4)) {
                for h in 0..2 {
                    let (a, b) = (2 * h, 2 * h + 1);
                    let kick = spread(&m[a..=b]);
                    add(h, two(x[a], x[b]), two(v[a], v[b]) + kick * two(f[a], f[b]));
                }
            }
        }
        Some(Pending::Correction { acc, k0, k1 }) => {
            let (k0, k1) = (f64x4::splat(k0), f64x4::splat(k1));
            let state = pos.zip(vel).zip(force.zip(mass));
            for (((x, v), (f, m)), acc) in state.zip(acc.chunks_exact(4)) {
                for h in 0..2 {
                    let (a, b) = (2 * h, 2 * h + 1);
                    let da = two(f[a], f[b]) / spread(&m[a..=b]) - two(acc[a], acc[b]);
                    add(h, two(x[a], x[b]) + da * k0, two(v[a], v[b]) + da * k1);
                }
            }
        }
        None => {
            for (x, v) in pos.zip(vel) {
                for h in 0..2 {
                    let (a, b) = (2 * h, 2 * h + 1);
                    add(h, two(x[a], x[b]), two(v[a], v[b]));
                }
            }
        }
    }
    // The last disks (fewer than 4) one at a time.
    let (mut rest_sum, mut rest_max) = (0.0, 0.0f64);
    for i in whole..sys.len() {
        let (x, v) = step_state(sys, pending, i);
        rest_sum += coordinate_sum(x, v);
        rest_max = rest_max.max(speed(v));
    }
    let lanes = (sum[0] + sum[1]).to_array();
    let v_max = (fastest[0].max(fastest[1]).to_array())
        .iter()
        .fold(rest_max, |a, &b| a.max(b));
    (lanes.iter().sum::<f64>() + rest_sum, v_max)
}

/// Disk `i`'s position and velocity at the step: the held ones plus the `pending` work.
fn step_state(sys: &System, pending: Option<Pending>, i: usize) -> (Vec2, Vec2) {
    let (x, v) = (sys.pos[i], sys.vel[i]);
    match pending {
        Some(p) => p.step_state(i, x, v, sys.force[i], sys.mass[i]),
        None => (x, v),
    }
}

/// [`check_health`] of the step's state: the held one, or the held one plus the work
/// `pending` the integrator left to the next step ([`Pending::step_state`]).
fn check_step(
    sys: &System,
    pending: Option<Pending>,
    dyn_: &Dynamics,
    overlap_limit: Option<f64>,
) -> Result<()> {
    // A NaN or an infinity in any coordinate makes the sum non-finite (the disk is looked for
    // only then); the same pass keeps the largest velocity component.
    let (total, v_max) = scan(sys, pending);
    let step_velocity = |i: usize| step_state(sys, pending, i).1;
    let bad = if total.is_finite() {
        None
    } else {
        (0..sys.len()).find(|&i| {
            let (x, v) = step_state(sys, pending, i);
            !coordinate_sum(x, v).is_finite()
        })
    };
    if let Some(i) = bad {
        return Err(Error::BlowUp {
            step: sys.step,
            message: format!(
                "the particle with id {} has a non-finite position or velocity",
                sys.id[i] + 1
            ),
        });
    }
    // A disk that crosses half the box in one step: nothing of the model is resolved any more
    // (and the next neighbour build would search a box's worth of cells).
    let half_box = 0.5 * sys.cell.lx.min(sys.cell.ly);
    if v_max * dyn_.dt > half_box {
        let i = (0..sys.len())
            .find(|&i| speed(step_velocity(i)) == v_max)
            .unwrap_or(0);
        return Err(Error::BlowUp {
            step: sys.step,
            message: format!(
                "the particle with id {} moves {:.3e} per step (speed {:.3e}), more than half the box ({half_box})",
                sys.id[i] + 1,
                v_max * dyn_.dt,
                step_velocity(i).norm()
            ),
        });
    }
    if let Some(Err(why)) = dyn_.forces.flow.fluid().map(|f| f.check(dyn_.dt)) {
        return Err(Error::BlowUp {
            step: sys.step,
            message: why,
        });
    }
    let st = &dyn_.forces.stats;
    let limit = overlap_limit.unwrap_or(f64::INFINITY);
    if st.max_overlap_ratio > limit {
        let [i, j] = st.max_overlap_pair;
        return Err(Error::BlowUp {
            step: sys.step,
            message: format!(
                "the particles with ids {} and {} overlap by {:.3} of the smaller radius (limit {limit:.3})",
                sys.id[i] + 1,
                sys.id[j] + 1,
                st.max_overlap_ratio
            ),
        });
    }
    Ok(())
}

/// [`check_health`] after every step it observes; keeps the deepest overlap seen. It runs
/// between the steps an integrator folds ([`Observer::between_steps`]): where the velocities
/// lack a pending kick it checks the step's, v + pending f, rounded as the kick rounds them.
#[derive(Debug, Clone)]
pub struct Health {
    /// The deepest overlap allowed, in units of the smaller radius (None: any).
    pub overlap_limit: Option<f64>,
    /// The deepest overlap seen so far, in units of the smaller radius.
    pub max_overlap: f64,
}

impl Health {
    /// A check with this overlap limit.
    pub fn new(overlap_limit: Option<f64>) -> Health {
        Health {
            overlap_limit,
            max_overlap: 0.0,
        }
    }
}

/// The registry's health check: after every step, with the run's overlap limit.
pub const HEALTH: Entry = Entry {
    name: "health",
    appends: &[],
    build: |s: &Setup| -> Result<Built> {
        let health: Box<dyn Observer> = Box::new(Health::new(s.overlap_limit));
        Ok(Some((Trigger::Always, health)))
    },
};

impl Observer for Health {
    fn name(&self) -> &'static str {
        HEALTH.name
    }

    fn finish(&mut self, _v: &View, report: &mut Report) -> Result<()> {
        report.max_overlap_ratio = self.max_overlap;
        Ok(())
    }

    fn save(&mut self, _v: &View) -> Result<Option<String>> {
        crate::checkpoint::to_json(&(self.overlap_limit, self.max_overlap)).map(Some)
    }

    fn resume(&mut self, saved: Option<&str>, _v: &View) -> Result<()> {
        (self.overlap_limit, self.max_overlap) = super::saved_state(self.name(), saved)?;
        Ok(())
    }

    fn between_steps(&self) -> bool {
        true
    }

    fn observe(&mut self, v: &View) -> Result<()> {
        check_step(v.state, v.pending, v.dynamics, self.overlap_limit)?;
        self.max_overlap = self
            .max_overlap
            .max(v.dynamics.forces.stats.max_overlap_ratio);
        Ok(())
    }
}

/// A copy of the state at the steps it observes (and at the start), to write when a later step
/// fails; copied into the same buffers each time.
#[derive(Debug, Clone)]
pub struct LastGood {
    pub state: System,
    /// Where the state is written after a blow-up (`.json`, with its `.data` beside).
    pub path: std::path::PathBuf,
}

impl LastGood {
    /// Keep `state` until the first observed step; written to `path` after a blow-up.
    pub fn new(state: &System, path: impl Into<std::path::PathBuf>) -> LastGood {
        LastGood {
            state: state.clone(),
            path: path.into(),
        }
    }
}

/// The registry's last good state: copied at every sample, `last_good_state.json` after a
/// blow-up.
pub const LAST_GOOD: Entry = Entry {
    name: "last good state",
    appends: &[],
    build: |s: &Setup| -> Result<Built> {
        s.folder.file("last_good_state.data")?;
        let kept = LastGood::new(s.state, s.folder.file("last_good_state.json")?);
        let kept: Box<dyn Observer> = Box::new(kept);
        Ok(Some((Trigger::EveryAndLast(s.sample_every), kept)))
    },
};

impl Observer for LastGood {
    fn name(&self) -> &'static str {
        LAST_GOOD.name
    }

    fn keep_after_blow_up(&mut self) -> Result<Option<String>> {
        crate::io::write_state(&self.state, &self.path)?;
        Ok(Some(format!(
            "last good state (step {}) written to {}",
            self.state.step,
            self.path.display()
        )))
    }

    /// The state it holds (`held`), none when that is the checkpoint's own state.
    fn save(&mut self, v: &View) -> Result<Option<String>> {
        let same = self.state == *v.state;
        #[derive(serde::Serialize)]
        struct Saved<'a> {
            held: Option<&'a System>,
        }
        let held = (!same).then_some(&self.state);
        crate::checkpoint::to_json(&Saved { held }).map(Some)
    }

    fn resume(&mut self, saved: Option<&str>, v: &View) -> Result<()> {
        #[derive(serde::Deserialize)]
        struct Saved {
            held: Option<System>,
        }
        let saved: Saved = super::saved_state_fitting(self.name(), saved, |s: &Saved| {
            s.held.as_ref().map_or(Ok(()), System::check)
        })?;
        self.state = saved.held.unwrap_or_else(|| v.state.clone());
        Ok(())
    }

    fn observe(&mut self, v: &View) -> Result<()> {
        self.state.clone_from(v.state);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A random state of the default species in an 18 x 18 box (not a multiple of four disks)
    /// and its dynamics.
    fn small_case() -> (System, Dynamics) {
        let mut cfg = crate::config::Config::default();
        cfg.system.box_size = [18.0, 18.0];
        let mut sys = crate::recipe::random_state(&cfg);
        let stage = crate::recipe::Stage::production(&cfg, 1);
        let d = crate::recipe::dynamics(&cfg, &mut sys, stage).unwrap();
        (sys, d)
    }

    /// A NaN or an infinity in any coordinate of any disk (also among the last disks, past the
    /// blocks of four) is a blow-up naming that disk by its id.
    #[test]
    fn check_health_finds_every_non_finite_coordinate() {
        let (sys, d) = small_case();
        let n = sys.len();
        assert!(check_health(&sys, &d, None).is_ok());
        for (i, coord) in [(0, 0), (n / 2, 1), (n - 1, 2), (n - 2, 3)] {
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let mut s = sys.clone();
                s.id.reverse();
                match coord {
                    0 => s.pos[i].x = bad,
                    1 => s.pos[i].y = bad,
                    2 => s.vel[i].x = bad,
                    _ => s.vel[i].y = bad,
                }
                let e = check_health(&s, &d, None).unwrap_err().to_string();
                let id = format!("id {} ", n - i);
                assert!(e.contains(&id), "{e} should name {id}");
            }
        }
    }

    /// A disk that would cross half the box in a step is named by its id, with its step and
    /// speed: the state's velocities and those with a pending kick (v + dt/2m f, the disk's
    /// speed only from the kick, or from the velocity against the kick), for a disk in the
    /// blocks of four and one among the last disks; a speed just below the limit passes.
    #[test]
    fn check_step_names_the_disk_too_fast() {
        let (mut sys, d) = small_case();
        let n = sys.len();
        assert!(
            !n.is_multiple_of(4),
            "{n} disks: none past the blocks of four"
        );
        sys.force
            .iter_mut()
            .for_each(|f| *f = Vec2::new(1e-3, -2e-3));
        let dtfm: Vec<f64> = sys.mass.iter().map(|m| 0.5 * d.dt / m).collect();
        let limit = 0.5 * sys.cell.lx.min(sys.cell.ly) / d.dt;
        assert!(check_step(&sys, Some(Pending::Kick(&dtfm)), &d, None).is_ok());
        for i in [1, n / 2 + 1, n - 1] {
            for (pending, v, f) in [
                (false, Vec2::new(0.0, -1.01 * limit), Vec2::zeros()),
                (true, Vec2::zeros(), Vec2::new(1.02 * limit / dtfm[i], 0.0)),
                (
                    true,
                    Vec2::new(3.0 * limit, 0.0),
                    Vec2::new(-1.5 * limit / dtfm[i], 0.0),
                ),
            ] {
                let mut s = sys.clone();
                s.id.reverse();
                (s.vel[i], s.force[i]) = (v, f);
                let kick = pending.then_some(Pending::Kick(&dtfm));
                let e = check_step(&s, kick, &d, None).unwrap_err().to_string();
                let id = format!("id {} moves", n - i);
                assert!(e.contains(&id), "{e} should name {id}");
                // Just below the limit in the step's velocity: no blow-up.
                let step_v = match kick {
                    Some(p) => p.step_state(i, s.pos[i], v, f, s.mass[i]).1,
                    None => v,
                };
                s.vel[i] = v * (0.98 * limit / step_v.norm());
                s.force[i] = f * (0.98 * limit / step_v.norm());
                assert!(check_step(&s, kick, &d, None).is_ok(), "{i} {pending}");
            }
        }
    }

    /// The lanes of the scan give, for every kind of pending work (none, Verlet's kick, Gear's
    /// corrector), the largest velocity component of the step's state disk by disk
    /// ([`Pending::step_state`]), the sum finite; and a Gear step whose corrector alone makes
    /// a disk too fast or non-finite is a blow-up naming it.
    #[test]
    fn the_scan_sees_the_step_state_of_each_pending_work() {
        use rand::{RngExt, SeedableRng};
        let (mut sys, d) = small_case();
        let n = sys.len();
        let mut rng = rand::rngs::StdRng::seed_from_u64(7);
        let mut random = |scale: f64| {
            Vec2::new(
                rng.random_range(-scale..scale),
                rng.random_range(-scale..scale),
            )
        };
        for i in 0..n {
            sys.vel[i] = random(1.0);
            sys.force[i] = random(50.0);
        }
        let acc: Vec<Vec2> = (0..n).map(|_| random(3.0)).collect();
        let dtfm: Vec<f64> = sys.mass.iter().map(|m| 0.5 * d.dt / m).collect();
        let (k0, k1) = (0.3, 0.8);
        let correction = Pending::Correction { acc: &acc, k0, k1 };
        for pending in [None, Some(Pending::Kick(&dtfm)), Some(correction)] {
            let (total, v_max) = scan(&sys, pending);
            let want = (0..n)
                .map(|i| speed(step_state(&sys, pending, i).1))
                .fold(0.0, f64::max);
            assert!(total.is_finite());
            assert_eq!(v_max, want, "{pending:?}");
        }
        let limit = 0.5 * sys.cell.lx.min(sys.cell.ly) / d.dt;
        for i in [2, n / 2, n - 1] {
            let mut s = sys.clone();
            s.id.reverse();
            // The corrector alone: v + (f/m - a) k1 beyond the limit.
            s.vel[i] = Vec2::zeros();
            s.force[i] = Vec2::new(0.0, 1.01 * limit / k1 * s.mass[i]);
            let mut a = acc.clone();
            a[i] = Vec2::zeros();
            let p = Some(Pending::Correction { acc: &a, k0, k1 });
            let e = check_step(&s, p, &d, None).unwrap_err().to_string();
            assert!(e.contains(&format!("id {} moves", n - i)), "{e}");
            assert!(check_step(&s, None, &d, None).is_ok());
            s.force[i] = Vec2::new(f64::INFINITY, 0.0);
            let e = check_step(&s, p, &d, None).unwrap_err().to_string();
            assert!(e.contains(&format!("id {} has a non-finite", n - i)), "{e}");
        }
    }
}
