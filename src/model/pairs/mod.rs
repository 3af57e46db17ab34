//! The contact forces of the listed pairs, for any [`ContactLaw`]: the pair geometry and the
//! law's normal force written once (generic over [`Real`]) and run one pair at a time or
//! [`LANES`] pairs at a time in vector lanes, with the contact statistics (count, deepest
//! overlap, virial, elastic energy) that the analysis and the blow-up check read.
//!
//! Deterministic at any thread count: statistics are reduced over fixed chunks of pairs in
//! order, and every disk's force is the sum of its pair forces in a fixed order; large systems
//! split the list into two fixed halves (each owning one range of disks' forces, its forces on
//! the other range set aside and added after), whatever the thread count; a small system on a
//! team of two cuts the list into segments that give the bits of one scatter ([`team`]).

use super::contact::{ContactLaw, LANES, Overlap, PairEntry, PairTable, Real, lanes};
use crate::boundary::{MinImage, Vec2};
use crate::neighbor::{ImageShifts, VerletList};
use crate::params::Tuning;
use crate::system::System;
use std::borrow::Cow;
use wide::f64x4 as F64s;

mod team;

/// What the force loop keeps between evaluations: the two halves' forces set aside (large
/// systems) and the team's parts of the current list (small systems on two threads).
#[derive(Debug, Clone, Default)]
pub struct Scratch {
    spills: [Vec<(u32, Vec2)>; 2],
    team: team::TeamScatter,
}

/// Statistics of the last force evaluation.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ContactStats {
    /// Number of overlapping pairs.
    pub contacts: usize,
    /// Largest overlap divided by the smaller radius of the pair.
    pub max_overlap_ratio: f64,
    /// The pair with the largest overlap ratio.
    pub max_overlap_pair: [usize; 2],
    /// Contact virial sum d (x) f: [xx, xy, yx, yy] (d = x_i - x_j, f on i).
    pub virial: [f64; 4],
    /// Elastic energy stored in the contacts.
    pub elastic_energy: f64,
}

impl ContactStats {
    /// Add the statistics of a later block.
    fn merge(&mut self, o: &ContactStats) {
        self.contacts += o.contacts;
        if o.max_overlap_ratio > self.max_overlap_ratio {
            self.max_overlap_ratio = o.max_overlap_ratio;
            self.max_overlap_pair = o.max_overlap_pair;
        }
        for k in 0..4 {
            self.virial[k] += o.virial[k];
        }
        self.elastic_energy += o.elastic_energy;
    }
}

/// What one overlapping pair contributes.
struct PairForce {
    f: Vec2,
    d: Vec2,
    delta: f64,
    ratio: f64,
}

/// How the force loop finds the separation d = x_i - x_j' of a pair and the y period ny of the
/// image j' it uses, from the pair's image code.
trait Separation: Sync {
    /// The image codes of the pairs from list index `offset` on, `len` of them (zeros when the
    /// separation uses no codes).
    fn codes(&self, offset: usize, len: usize) -> Cow<'_, [u8]>;
    fn get(&self, code: u8, xi: Vec2, xj: Vec2) -> (Vec2, f64);
}

/// From the list's image codes: d = x_i - x_j - shift[code] (no rounding in the loop).
struct ByCode<'a> {
    codes: &'a [u8],
    shifts: ImageShifts,
}

impl Separation for ByCode<'_> {
    fn codes(&self, offset: usize, len: usize) -> Cow<'_, [u8]> {
        Cow::Borrowed(&self.codes[offset..offset + len])
    }

    #[inline(always)]
    fn get(&self, code: u8, xi: Vec2, xj: Vec2) -> (Vec2, f64) {
        let (s, ny) = self.shifts.get(code);
        (Vec2::new(xi.x - xj.x - s.x, xi.y - xj.y - s.y), ny)
    }
}

/// By the minimum image, for pairs without codes.
struct ByMinImage(MinImage);

impl Separation for ByMinImage {
    fn codes(&self, _offset: usize, len: usize) -> Cow<'_, [u8]> {
        Cow::Owned(vec![0; len])
    }

    #[inline(always)]
    fn get(&self, _code: u8, xi: Vec2, xj: Vec2) -> (Vec2, f64) {
        self.0.apply(xi - xj)
    }
}

/// The per-disk arrays the pair loop reads.
#[derive(Clone, Copy)]
struct Disks<'a> {
    pos: &'a [Vec2],
    vel: &'a [Vec2],
    radius: &'a [f64],
    kind: &'a [u8],
    mass: &'a [f64],
}

impl<'a> Disks<'a> {
    /// The arrays of `sys` and its forces (sized n) as a mutable slice beside them.
    fn with_forces(sys: &'a mut System) -> (Disks<'a>, &'a mut [Vec2]) {
        let n = sys.len();
        sys.force.resize(n, Vec2::zeros());
        let d = Disks {
            pos: &sys.pos,
            vel: &sys.vel,
            radius: &sys.radius,
            kind: &sys.kind,
            mass: &sys.mass,
        };
        (d, &mut sys.force[..n])
    }
}

/// The per-disk arrays cut to one length n, held by value in the loop (so no store to the
/// forces can alias them), read through accessors that clamp the index to n - 1 and skip the
/// bounds check (the list holds only indices below n: it is rebuilt when the count changes, so
/// the clamp never changes an index). The compiler kept the checks of plain indexing, each
/// slice's length being a separate value: without them a step of the standard case is
/// 12-24% faster (three paired series).
#[derive(Clone, Copy)]
struct Local<'a> {
    last: usize,
    d: Disks<'a>,
}

impl<'a> Local<'a> {
    /// `d` cut to `n >= 1` disks.
    #[inline(always)]
    fn new(d: &Disks<'a>, n: usize) -> Local<'a> {
        Local {
            last: n - 1,
            d: Disks {
                pos: &d.pos[..n],
                vel: &d.vel[..n],
                radius: &d.radius[..n],
                kind: &d.kind[..n],
                mass: &d.mass[..n],
            },
        }
    }

    /// `slice[i]` for i clamped to `last`, without a bounds check.
    ///
    /// # Safety
    /// `slice` must be one of this Local's slices (each has length last + 1).
    #[inline(always)]
    unsafe fn read<T: Copy>(&self, slice: &[T], i: usize) -> T {
        debug_assert_eq!(slice.len(), self.last + 1);
        // SAFETY: the caller passes a slice of length last + 1; the index is at most last.
        unsafe { *slice.get_unchecked(i.min(self.last)) }
    }

    /// Position of disk i (clamped to the last disk).
    #[inline(always)]
    fn pos(&self, i: usize) -> Vec2 {
        // SAFETY: a slice of this Local.
        unsafe { self.read(self.d.pos, i) }
    }

    /// Velocity of disk i (clamped).
    #[inline(always)]
    fn vel(&self, i: usize) -> Vec2 {
        // SAFETY: a slice of this Local.
        unsafe { self.read(self.d.vel, i) }
    }

    /// Radius of disk i (clamped).
    #[inline(always)]
    fn radius(&self, i: usize) -> f64 {
        // SAFETY: a slice of this Local.
        unsafe { self.read(self.d.radius, i) }
    }

    /// Species of disk i (clamped).
    #[inline(always)]
    fn kind(&self, i: usize) -> usize {
        // SAFETY: a slice of this Local.
        unsafe { self.read(self.d.kind, i) as usize }
    }

    /// Mass of disk i (clamped).
    #[inline(always)]
    fn mass(&self, i: usize) -> f64 {
        // SAFETY: a slice of this Local.
        unsafe { self.read(self.d.mass, i) }
    }

    /// The pair's indices, clamped (see the type's doc).
    #[inline(always)]
    fn index(&self, [i, j]: [u32; 2]) -> (usize, usize) {
        ((i as usize).min(self.last), (j as usize).min(self.last))
    }
}

/// The geometry of a touching pair: the unit normal n = d/|d|, the normal relative velocity
/// vn = (v_i - v_j').n and the overlap delta = r_i + r_j - |d|, in LAMMPS `pair granular`
/// arithmetic (r = sqrt(rsq), n = d * (1/r)).
#[inline(always)]
fn geometry<R: Real>(dx: R, dy: R, rsq: R, radsum: R, vr: [R; 2]) -> (R, R, R, R) {
    let r = rsq.sqrt();
    let rinv = R::splat(1.0) / r;
    let (nx, ny) = (dx * rinv, dy * rinv);
    let vnnr = vr[0] * nx + vr[1] * ny;
    (nx, ny, vnnr, radsum - r)
}

/// The force on i of pair (i, j) with separation d through the image j' of j (y period ny):
/// f = n F with the law's normal force F, where v_j' = v_j + ny tilt_rate e_x. None when the
/// disks do not touch.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn pair_force<'t, L: ContactLaw, const PER_ATOM_MASS: bool>(
    table: &'t PairTable<L>,
    tilt_rate: f64,
    sys: &Local,
    i: usize,
    j: usize,
    d: Vec2,
    ny: f64,
    history: &mut L::History,
) -> Option<(PairForce, &'t PairEntry<L>)> {
    let rsq = d.x * d.x + d.y * d.y;
    let radsum = sys.radius(i) + sys.radius(j);
    if rsq >= radsum * radsum {
        return None;
    }
    let (vi, vj) = (sys.vel(i), sys.vel(j));
    let vj_x = vj.x + ny * tilt_rate;
    let vr = [vi.x - vj_x, vi.y - vj.y];
    let (nx, ny, vn, delta) = geometry(d.x, d.y, rsq, radsum, vr);
    let c = table.get(sys.kind(i), sys.kind(j));
    let meff = if PER_ATOM_MASS {
        let (mi, mj) = (sys.mass(i), sys.mass(j));
        mi * mj / (mi + mj)
    } else {
        c.meff
    };
    let o = Overlap { delta, vn, meff };
    let ftot = L::normal_force::<f64, PER_ATOM_MASS>(&c.coeffs, &o, history);
    let p = PairForce {
        f: Vec2::new(nx * ftot, ny * ftot),
        d,
        delta,
        ratio: delta * c.inv_min_radius,
    };
    Some((p, c))
}

/// [`pair_force`] for LANES pairs at once in vector lanes (`wide`'s f64x4: packed square
/// roots and divisions), the same definitions lane by lane, so each lane gives the bits of
/// `pair_force`. None for a lane whose disks do not touch. For laws without history.
#[inline(always)]
fn pair_forces_lanes<'t, L: ContactLaw, const PER_ATOM_MASS: bool, S: Separation>(
    table: &'t PairTable<L>,
    tilt_rate: f64,
    sys: &Local,
    sep: &S,
    ij: [(usize, usize); LANES],
    codes: [u8; LANES],
) -> [Option<(PairForce, &'t PairEntry<L>)>; LANES] {
    let s = sys;
    let sepn: [(Vec2, f64); LANES] =
        std::array::from_fn(|l| sep.get(codes[l], s.pos(ij[l].0), s.pos(ij[l].1)));
    let (dx, dy) = (lanes(|l| sepn[l].0.x), lanes(|l| sepn[l].0.y));
    let rsq = dx * dx + dy * dy;
    let radsum = lanes(|l| s.radius(ij[l].0)) + lanes(|l| s.radius(ij[l].1));
    let touch = {
        let (q, c) = (rsq.to_array(), (radsum * radsum).to_array());
        std::array::from_fn::<bool, LANES, _>(|l| q[l] < c[l])
    };
    let vj_x = lanes(|l| s.vel(ij[l].1).x) + lanes(|l| sepn[l].1) * F64s::splat(tilt_rate);
    let vr_x = lanes(|l| s.vel(ij[l].0).x) - vj_x;
    let vr_y = lanes(|l| s.vel(ij[l].0).y) - lanes(|l| s.vel(ij[l].1).y);
    let (nx, ny, vn, delta) = geometry(dx, dy, rsq, radsum, [vr_x, vr_y]);
    let c: [&PairEntry<L>; LANES] =
        std::array::from_fn(|l| table.get(s.kind(ij[l].0), s.kind(ij[l].1)));
    let meff = if PER_ATOM_MASS {
        lanes(|l| {
            let (mi, mj) = (s.mass(ij[l].0), s.mass(ij[l].1));
            mi * mj / (mi + mj)
        })
    } else {
        lanes(|l| c[l].meff)
    };
    let coeffs = L::gather(std::array::from_fn(|l| &c[l].coeffs));
    let o = Overlap { delta, vn, meff };
    let mut none = L::History::default();
    let ftot = L::normal_force::<F64s, PER_ATOM_MASS>(&coeffs, &o, &mut none);
    let (fx, fy) = ((nx * ftot).to_array(), (ny * ftot).to_array());
    let ratio = (delta * lanes(|l| c[l].inv_min_radius)).to_array();
    let delta = delta.to_array();
    std::array::from_fn(|l| {
        touch[l].then(|| {
            let p = PairForce {
                f: Vec2::new(fx[l], fy[l]),
                d: sepn[l].0,
                delta: delta[l],
                ratio: ratio[l],
            };
            (p, c[l])
        })
    })
}

/// Add a contact to the statistics: all of them when FULL, else the count and deepest overlap.
#[inline(always)]
fn record<const FULL: bool, L: ContactLaw>(
    st: &mut ContactStats,
    p: &PairForce,
    c: &PairEntry<L>,
    i: usize,
    j: usize,
) {
    st.contacts += 1;
    if p.ratio > st.max_overlap_ratio {
        st.max_overlap_ratio = p.ratio;
        st.max_overlap_pair = [i, j];
    }
    if !FULL {
        return;
    }
    st.virial[0] += p.d.x * p.f.x;
    st.virial[1] += p.d.x * p.f.y;
    st.virial[2] += p.d.y * p.f.x;
    st.virial[3] += p.d.y * p.f.y;
    st.elastic_energy += L::elastic_energy(&c.coeffs, p.delta);
}

/// Whether some disk's mass differs from its species'.
pub fn has_per_atom_mass(sys: &System) -> bool {
    (0..sys.len()).any(|i| sys.mass[i] != sys.species[sys.kind[i] as usize].mass)
}

/// The pairs, per chunk how many of its first pairs touched at the build, and which build of
/// its list they are (the key of the team's segments, [`team::TeamScatter`]; 0 for pairs not
/// from a list).
type Listed<'a> = (&'a [[u32; 2]], &'a [u32], u64);

/// Where a scatter adds its pair forces.
trait Sink {
    /// The number of disks n it takes forces for.
    fn disks(&self) -> usize;
    /// force[k] += f (k < n).
    fn add(&mut self, k: usize, f: Vec2);
    /// Ask the cache for force[k] ahead of its use (with PREFETCH).
    fn prefetch(&self, _k: usize) {}
    /// Add the summed forces `acc` of the tail's run of pairs of first disk `current` (none:
    /// `usize::MAX`) when the run ends and one of first disk `next` begins.
    #[inline(always)]
    fn flush(&mut self, current: usize, acc: Vec2, last: usize, _next: usize) {
        if current != usize::MAX {
            self.add(current.min(last), acc);
        }
    }
    /// Add a pair's force on its first disk to the run's sum.
    #[inline(always)]
    fn accumulate(&mut self, acc: &mut Vec2, f: Vec2) {
        *acc += f;
    }
    /// Whether the loop prefetches the second disks of its pairs: for large systems only (the
    /// two halves' sinks), whose disks do not stay in cache from one step to the next.
    const PREFETCH: bool;
}

/// The forces of all n disks.
struct AllForces<'a>(&'a mut [Vec2]);

impl Sink for AllForces<'_> {
    const PREFETCH: bool = false;

    fn disks(&self) -> usize {
        self.0.len()
    }

    #[inline(always)]
    fn add(&mut self, k: usize, f: Vec2) {
        self.0[k] += f;
    }
}

/// The forces of the disks from `lo` on that `force` covers; a force on any other disk is kept,
/// in order, in `spill` (each half of a large list owns one range of disks).
struct RangeForces<'a> {
    n: usize,
    lo: usize,
    force: &'a mut [Vec2],
    spill: &'a mut Vec<(u32, Vec2)>,
}

impl Sink for RangeForces<'_> {
    const PREFETCH: bool = true;

    fn disks(&self) -> usize {
        self.n
    }

    #[inline(always)]
    fn add(&mut self, k: usize, f: Vec2) {
        match self.force.get_mut(k.wrapping_sub(self.lo)) {
            Some(x) => *x += f,
            None => self.spill.push((k as u32, f)),
        }
    }

    #[inline(always)]
    fn prefetch(&self, k: usize) {
        prefetch(self.force.as_ptr().wrapping_add(k.wrapping_sub(self.lo)));
    }
}

/// A hint to load the cache line at `p` (no access: any address is allowed).
#[inline(always)]
fn prefetch<T>(p: *const T) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: a prefetch does not access memory and cannot fault.
    unsafe {
        std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(p as *const i8)
    };
}

/// One scatter of listed pairs (starting at list index `offset`) into a force array.
struct Scatter<'a, L: ContactLaw, S: Separation> {
    table: &'a PairTable<L>,
    pairs: &'a [[u32; 2]],
    /// Per chunk of the pairs, how many of its first pairs touched at the build (may be empty).
    contacts: &'a [u32],
    offset: usize,
    sep: &'a S,
    tilt_rate: f64,
    disks: &'a Disks<'a>,
    chunk: usize,
    ahead: usize,
}

impl<L: ContactLaw, S: Separation> Scatter<'_, L, S> {
    /// Run the variant for the statistics and masses chosen at run time; `history` holds one
    /// entry per pair for a law that keeps one (else it is empty).
    fn run(
        &self,
        full: bool,
        per_atom_mass: bool,
        force: &mut impl Sink,
        history: &mut [L::History],
    ) -> ContactStats {
        let whole = Part::whole(self.pairs.len());
        let (stats, (current, acc)) = match (full, per_atom_mass) {
            (true, true) => scatter_forces::<true, true, L, S, _>(self, force, history, whole),
            (true, false) => scatter_forces::<true, false, L, S, _>(self, force, history, whole),
            (false, true) => scatter_forces::<false, true, L, S, _>(self, force, history, whole),
            (false, false) => scatter_forces::<false, false, L, S, _>(self, force, history, whole),
        };
        if current != usize::MAX {
            force.add(current, acc);
        }
        stats
    }
}

/// Whether a law keeps a history per contact (then every pair is evaluated one at a time).
const fn keeps_history<L: ContactLaw>() -> bool {
    std::mem::size_of::<L::History>() != 0
}

// The contact test is `!(rsq >= cut)`, as `pair_force` rejects a pair (a NaN goes on).
#[allow(clippy::neg_cmp_op_on_partial_ord)]
fn scatter_forces<
    const FULL: bool,
    const PER_ATOM_MASS: bool,
    L: ContactLaw,
    S: Separation,
    K: Sink,
>(
    job: &Scatter<L, S>,
    force: &mut K,
    history: &mut [L::History],
    part: Part,
) -> (ContactStats, Pending) {
    let Scatter {
        table,
        pairs,
        contacts,
        offset,
        sep,
        tilt_rate,
        disks,
        chunk,
        ahead,
    } = *job;
    // The disks' slices and (for all forces) the force slice cut to one length n, so that the
    // clamped indices need no bounds checks.
    let n = disks.pos.len().min(force.disks());
    let mut total = ContactStats::default();
    if n == 0 {
        return (total, part.pending);
    }
    let Part {
        window,
        history_base,
        pending: (mut current, mut acc),
    } = part;
    let disks = Local::new(disks, n);
    let codes = sep.codes(offset, pairs.len());
    let history_of = keeps_history::<L>();
    let mut no_history = L::History::default();
    // The pairs of one first disk are consecutive in the list: in each chunk's tail their
    // forces on it are summed in a register and added once (`current`, `acc`: the run so far,
    // carried from one chunk's tail to the next).
    for (c, (pairs, codes)) in pairs.chunks(chunk).zip(codes.chunks(chunk)).enumerate() {
        let first = c * chunk;
        if first + pairs.len() <= window.start || first >= window.end {
            continue;
        }
        let mut st = ContactStats::default();
        // The head (the pairs touching at the build, most still touching) LANES at a time in
        // vector lanes; the rest of the head and the tail one at a time (all of them for a law
        // with history).
        let head = if history_of {
            0
        } else {
            contacts.get(c).map_or(0, |&h| h as usize).min(pairs.len()) / LANES * LANES
        };
        // The window's part of the head (a window starts and ends at a whole number of lane
        // groups into a head, in a tail, or at the list's ends) and of the tail.
        let local = |r: std::ops::Range<usize>| {
            r.start.clamp(window.start, window.end) - first
                ..r.end.clamp(window.start, window.end) - first
        };
        let (in_head, in_tail) = (
            local(first..first + head),
            local(first + head..first + pairs.len()),
        );
        debug_assert!(in_head.start % LANES == 0 && in_head.end % LANES == 0);
        let (head_pairs, head_codes) = (&pairs[in_head.clone()], &codes[in_head]);
        let (tail_pairs, tail_codes) = (&pairs[in_tail.clone()], &codes[in_tail.clone()]);
        let tail = in_tail.start + first..in_tail.end + first;
        for (q, (pl, cl)) in head_pairs
            .chunks_exact(LANES)
            .zip(head_codes.chunks_exact(LANES))
            .enumerate()
        {
            let ahead = q * LANES + ahead..q * LANES + ahead + LANES;
            if let Some(ahead) = head_pairs.get(ahead).filter(|_| K::PREFETCH) {
                for p in ahead {
                    let j = p[1] as usize;
                    prefetch(disks.d.pos.as_ptr().wrapping_add(j));
                    prefetch(disks.d.vel.as_ptr().wrapping_add(j));
                    force.prefetch(j);
                }
            }
            let ij: [(usize, usize); LANES] = std::array::from_fn(|l| disks.index(pl[l]));
            let codes: [u8; LANES] = std::array::from_fn(|l| cl[l]);
            let forces =
                pair_forces_lanes::<L, PER_ATOM_MASS, S>(table, tilt_rate, &disks, sep, ij, codes);
            for ((i, j), p) in ij.into_iter().zip(&forces) {
                if let Some((p, e)) = p {
                    force.add(i, p.f);
                    force.add(j, -p.f);
                    record::<FULL, L>(&mut st, p, e, i, j);
                }
            }
        }
        // The tail, mostly pairs apart: which touch is found LANES pairs at a time (the
        // test of `pair_force`, so that the same pairs go on, in the same order).
        let mut one = |pair: [u32; 2], code: u8, h: &mut L::History| {
            let (i, j) = disks.index(pair);
            let (d, ny) = sep.get(code, disks.pos(i), disks.pos(j));
            let found = pair_force::<L, PER_ATOM_MASS>(table, tilt_rate, &disks, i, j, d, ny, h);
            match found {
                Some((p, e)) => {
                    if i != current {
                        force.flush(current, acc, disks.last, i);
                        (current, acc) = (i, Vec2::zeros());
                    }
                    force.accumulate(&mut acc, p.f);
                    force.add(j, -p.f);
                    record::<FULL, L>(&mut st, &p, e, i, j);
                }
                // A contact that ended forgets its history.
                None => *h = L::History::default(),
            }
        };
        if history_of {
            let history = &mut history[tail.start - history_base..tail.end - history_base];
            for ((&pair, &code), h) in tail_pairs.iter().zip(tail_codes).zip(history) {
                one(pair, code, h);
            }
            total.merge(&st);
            continue;
        }
        let (tail_lanes, tail_codes_lanes) = (
            tail_pairs.chunks_exact(LANES),
            tail_codes.chunks_exact(LANES),
        );
        let rest = tail_lanes
            .remainder()
            .iter()
            .zip(tail_codes_lanes.remainder());
        for (pl, cl) in tail_lanes.zip(tail_codes_lanes) {
            let touch: [bool; LANES] = std::array::from_fn(|l| {
                let (i, j) = disks.index(pl[l]);
                let (d, _) = sep.get(cl[l], disks.pos(i), disks.pos(j));
                let radsum = disks.radius(i) + disks.radius(j);
                !(d.x * d.x + d.y * d.y >= radsum * radsum)
            });
            if touch.iter().any(|&t| t) {
                for l in 0..LANES {
                    if touch[l] {
                        one(pl[l], cl[l], &mut no_history);
                    }
                }
            }
        }
        for (&pair, &code) in rest {
            one(pair, code, &mut no_history);
        }
        total.merge(&st);
    }
    (total, (current, acc))
}

/// The tail's run of pairs of one first disk still being summed when a part of the list ends:
/// the disk (`usize::MAX`: none; [`PENDING`]: the run the part before left, not known yet) and
/// the sum so far.
type Pending = (usize, Vec2);

/// A part's run of pairs "left by the part before": see [`team`].
const PENDING: usize = usize::MAX - 1;

/// Which pairs a scatter takes: the list indices `window` (starting and ending in chunks'
/// tails, a whole number of lane groups into a head, or at the list's ends), its history from
/// list index `history_base`, and the run it starts with.
struct Part {
    window: std::ops::Range<usize>,
    history_base: usize,
    pending: Pending,
}

impl Part {
    /// All of `len` pairs, from no run.
    fn whole(len: usize) -> Part {
        Part {
            window: 0..len,
            history_base: 0,
            pending: (usize::MAX, Vec2::zeros()),
        }
    }
}

/// The pairs' forces on `sys`: one scatter without `scratch` or below the large-system size
/// (on a small system's team, its segments in the bits of that scatter: [`team`]).
/// Otherwise the pairs in two fixed halves (split at a chunk boundary), scattered side by side:
/// the pairs are in order of their first disk, so the first half owns the forces of the disks
/// below the second half's first disk m and the second half those from m on; a force on a disk
/// of the other range (pairs across the boundary of the two halves' regions, a small fraction)
/// is kept aside in `spills` and added afterwards, the first half's before the second's. The
/// halves do not depend on the thread count, so one thread (running them in turn) gives the
/// same bits as two.
#[allow(clippy::too_many_arguments)]
fn scatter<L: ContactLaw>(
    full: bool,
    table: &PairTable<L>,
    (pairs, contacts, key): Listed,
    sep: &impl Separation,
    scratch: Option<&mut Scratch>,
    per_atom_mass: bool,
    history: &mut [L::History],
    tuning: &Tuning,
    sys: &mut System,
) -> ContactStats {
    let tilt_rate = sys.cell.tilt_rate;
    let n = sys.len();
    let chunk = tuning.pair_chunk;
    let (disks, force) = Disks::with_forces(sys);
    let job = |pairs, contacts, offset| Scatter {
        table,
        pairs,
        contacts,
        offset,
        sep,
        tilt_rate,
        disks: &disks,
        chunk,
        ahead: tuning.prefetch_ahead,
    };
    let large = tuning.large(n);
    let mut scratch = scratch;
    if let Some(s) = scratch.as_mut()
        && !large
        && !full
        && crate::parallel::teamed(tuning, n)
    {
        let job = job(pairs, contacts, 0);
        if let Some(stats) = s.team.scatter(&job, key, per_atom_mass, history, force) {
            return stats;
        }
    }
    let Some(spills) = scratch.map(|s| &mut s.spills).filter(|_| large) else {
        let all = &mut AllForces(force);
        return job(pairs, contacts, 0).run(full, per_atom_mass, all, history);
    };
    let half = ((pairs.len() / 2).div_ceil(chunk) * chunk).min(pairs.len());
    // The smallest first disk of the second half (its first chunk: a chunk's head and tail
    // are each in order). Any m is correct; this one keeps the spills small.
    let m = (pairs[half..(half + chunk).min(pairs.len())].iter())
        .map(|p| p[0] as usize)
        .min()
        .map_or(n, |m| m.min(n));
    let split = (half / chunk).min(contacts.len());
    let (first, second) = (
        job(&pairs[..half], &contacts[..split], 0),
        job(&pairs[half..], &contacts[split..], half),
    );
    let (low, high) = force.split_at_mut(m);
    let [spill_low, spill_high] = spills;
    spill_low.clear();
    spill_high.clear();
    let mut low = RangeForces {
        n,
        lo: 0,
        force: low,
        spill: spill_low,
    };
    let mut high = RangeForces {
        n,
        lo: m,
        force: high,
        spill: spill_high,
    };
    let (h_low, h_high) = history.split_at_mut(if history.is_empty() { 0 } else { half });
    let (a, b) = rayon::join(
        || first.run(full, per_atom_mass, &mut low, h_low),
        || second.run(full, per_atom_mass, &mut high, h_high),
    );
    for &(k, f) in spills.iter().flatten() {
        force[k as usize] += f;
    }
    let mut total = a;
    total.merge(&b);
    total
}

/// Pair contact forces of `law` for the given pairs (minimum image) on one thread: f_i += f,
/// f_j -= f in pair order (a reference for tests; no history).
pub fn contact_forces<L: ContactLaw>(
    table: &PairTable<L>,
    pairs: &[[u32; 2]],
    sys: &mut System,
) -> ContactStats {
    let per_atom_mass = has_per_atom_mass(sys);
    let sep = ByMinImage(MinImage::new(&sys.cell));
    let mut history = vec![L::History::default(); pairs.len()];
    let h = if keeps_history::<L>() {
        &mut history[..]
    } else {
        &mut []
    };
    let tuning = Tuning::SERIAL;
    scatter(
        true,
        table,
        (pairs, &[], 0),
        &sep,
        None,
        per_atom_mass,
        h,
        &tuning,
        sys,
    )
}

/// The listed pairs' forces, by the list's image codes when it has them: on one scatter below
/// the large-system size, in two halves above (see `scatter`).
#[allow(clippy::too_many_arguments)]
pub fn list_forces<L: ContactLaw>(
    full: bool,
    table: &PairTable<L>,
    list: &VerletList,
    scratch: &mut Scratch,
    per_atom_mass: bool,
    history: &mut [L::History],
    tuning: &Tuning,
    sys: &mut System,
) -> ContactStats {
    let listed = (&list.pairs[..], &list.contacts[..], list.builds);
    let h = if keeps_history::<L>() {
        history
    } else {
        &mut []
    };
    if list.codes.len() == list.pairs.len() {
        let sep = ByCode {
            codes: &list.codes,
            shifts: ImageShifts::new(&sys.cell),
        };
        scatter(
            full,
            table,
            listed,
            &sep,
            Some(&mut *scratch),
            per_atom_mass,
            h,
            tuning,
            sys,
        )
    } else {
        let sep = ByMinImage(MinImage::new(&sys.cell));
        scatter(
            full,
            table,
            listed,
            &sep,
            Some(&mut *scratch),
            per_atom_mass,
            h,
            tuning,
            sys,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::boundary::Cell;
    use crate::model::contact::{hertz::HertzTsuji, linear::LinearDamped};
    use crate::system::Species;
    use rand::{RngExt, SeedableRng};

    /// The paper's two species (radii 0.875 and 3.5, masses as the area).
    pub(super) fn paper_species() -> Vec<Species> {
        vec![
            Species {
                name: "small".into(),
                radius: 0.875,
                mass: 0.765625,
            },
            Species {
                name: "big".into(),
                radius: 3.5,
                mass: 12.25,
            },
        ]
    }

    /// A small sheared box crowded with disks of two sizes (most pairs touch), random velocities,
    /// and masses of their species or (`per_atom`) their own.
    fn crowd(per_atom: bool) -> System {
        let species = paper_species();
        let mut cell = Cell::lees_edwards(9.0, 9.0, 0.3);
        cell.tilt = 1.7;
        let mut sys = System::new(cell, species);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for k in 0..48 {
            let x = Vec2::new(rng.random::<f64>() * 9.0, rng.random::<f64>() * 9.0);
            let v = Vec2::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5);
            sys.push(usize::from(k % 6 == 0), x, v);
            if per_atom {
                let m = sys.mass[k] * (0.5 + rng.random::<f64>());
                sys.mass[k] = m;
            }
        }
        sys
    }

    /// Every lane of the vector kernel gives the bits of the one-pair kernel, for both laws,
    /// with species and with per-disk masses, on random pairs (touching or not).
    fn lanes_equal_scalar<L: ContactLaw>(law: L) {
        for per_atom in [false, true] {
            let sys = crowd(per_atom);
            let table = PairTable::new(&law, &sys.species);
            let disks = Disks {
                pos: &sys.pos,
                vel: &sys.vel,
                radius: &sys.radius,
                kind: &sys.kind,
                mass: &sys.mass,
            };
            let local = Local::new(&disks, sys.len());
            let sep = ByMinImage(MinImage::new(&sys.cell));
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
            let (mut touching, mut apart) = (0, 0);
            for _ in 0..2000 {
                let ij: [(usize, usize); LANES] = std::array::from_fn(|_| {
                    let i = rng.random_range(0..sys.len());
                    let j = (i + rng.random_range(1..sys.len())) % sys.len();
                    (i, j)
                });
                let tilt_rate = sys.cell.tilt_rate;
                let lanes = if per_atom {
                    pair_forces_lanes::<L, true, _>(&table, tilt_rate, &local, &sep, ij, [0; 4])
                } else {
                    pair_forces_lanes::<L, false, _>(&table, tilt_rate, &local, &sep, ij, [0; 4])
                };
                for (l, &(i, j)) in ij.iter().enumerate() {
                    let (d, ny) = sep.get(0, local.pos(i), local.pos(j));
                    let mut h = L::History::default();
                    let one = if per_atom {
                        pair_force::<L, true>(&table, tilt_rate, &local, i, j, d, ny, &mut h)
                    } else {
                        pair_force::<L, false>(&table, tilt_rate, &local, i, j, d, ny, &mut h)
                    };
                    match (&lanes[l], one) {
                        (Some((a, _)), Some((b, _))) => {
                            touching += 1;
                            let bits =
                                |p: &PairForce| [p.f.x, p.f.y, p.delta, p.ratio].map(f64::to_bits);
                            assert_eq!(bits(a), bits(&b), "pair {i} {j}");
                        }
                        (None, None) => apart += 1,
                        _ => panic!("pair {i} {j}: the kernels disagree on touching"),
                    }
                }
            }
            assert!(
                touching > 1000 && apart > 1000,
                "{touching} touching, {apart} apart"
            );
        }
    }

    #[test]
    fn vector_lanes_give_the_bits_of_the_scalar_kernel() {
        lanes_equal_scalar(LinearDamped::paper(0.8));
        lanes_equal_scalar(HertzTsuji::new(0.7, 1.0));
    }
}
