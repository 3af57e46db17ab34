//! The force loop of a small system on a team of two threads (`parallel::team`), in the bits
//! of one scatter: every disk's force is the same sum in the same order.
//!
//! The list is cut into segments, in list order: each chunk's head and each chunk's tail in two,
//! at the first disk M where the team cuts the disks for its per-disk passes
//! (`parallel::team::mid`; the pairs are in order of their first disks in each head and each
//! tail, so the first segment of each holds the pairs of disks below M, up to a few touching
//! pairs that the head's lanes leave to the tail). The segments alternate between the owner
//! (even) and the helper (odd), so each thread reads and writes mostly the disks it moves. A
//! thread adds a force to a disk directly while no earlier segment of the other thread names
//! the disk (then the earlier contributions to it are all its own and already added);
//! any other force it sets aside, in order. After both, the owner adds the set-aside forces
//! segment by segment: each disk's contributions end up in list order.
//!
//! A tail sums the forces of a run of pairs of one first disk in a register and adds the sum
//! when the run ends (`scatter_forces`), and that end may lie in a later segment, of either
//! thread. So each tail segment starts from an unknown run ([`PENDING`]): its first run, which
//! may continue the run before, is kept force by force; the marks where it begins and ends go
//! among the set-aside forces; and every force on a disk whose run is still open, or on the
//! segment's first run's disk, is set aside from then on ("late" disks). The owner resolves
//! the runs in segment order when it adds the set-aside forces.
//!
//! Statistics: count and deepest overlap only (full statistics, on sampled steps, take the
//! one-thread scatter); the parts' strict maxima merged in list order are the list's.

use super::{
    ContactLaw, ContactStats, PENDING, Part, Pending, Scatter, Separation, Sink, Vec2,
    scatter_forces,
};
use crate::model::contact::LANES;
use std::ops::Range;

/// The marks among the set-aside forces: a segment's first run begins (the run before it
/// ends there unless it is the same disk's), and it ends.
const RUN_BEGINS: u32 = u32::MAX;
const RUN_ENDS: u32 = u32::MAX - 1;

/// Segments handed to one thread: each segment's index and its pairs' history.
type Segments<'h, H> = Vec<(usize, &'h mut [H])>;

/// The team's cut of the current list and its scratch.
#[derive(Debug, Clone, Default)]
pub struct TeamScatter {
    /// The list's build and length the segments were made for.
    key: Option<(u64, usize)>,
    /// The segments in list order: even ones the owner's, odd ones the helper's.
    segments: Vec<Range<usize>>,
    /// Per disk, the first segment of the owner and of the helper whose pairs name it
    /// (`u32::MAX`: none).
    first: Vec<[u32; 2]>,
    /// Per thread: its set-aside forces, its first runs' forces, the late disks.
    sides: [Side; 2],
}

/// One thread's scratch, on cache lines of its own (its vectors' lengths change with every
/// push; on a line shared with the other thread's, each push would move the line between the
/// cores).
#[derive(Debug, Clone, Default)]
#[repr(align(128))]
struct Side {
    spill: Vec<(u32, Vec2)>,
    prefix: Vec<Vec2>,
    late: Vec<bool>,
    late_list: Vec<u32>,
    ends: Vec<SegmentEnd>,
    /// The disks of the other thread's half that this thread's pairs name, one per cache line
    /// of positions, asked for all at once before the segments (one by one, in the loop, each
    /// stalls it for a transfer between the cores: with the prefetch the team stepped 1 455
    /// disks 1.055x faster, the median of 5 pairs with the vCPUs close).
    foreign: Vec<u32>,
}

/// What a segment left: where its set-aside forces and first-run forces end, its first run's
/// disk and whether that run was still open at its end, the run it ended with, its statistics.
#[derive(Debug, Clone, Copy)]
struct SegmentEnd {
    spill_end: usize,
    prefix_end: usize,
    prefix_disk: usize,
    in_prefix: bool,
    pending: Pending,
    stats: ContactStats,
}

impl TeamScatter {
    /// The list's forces on the team (see the module doc), or None when the list cannot be
    /// cut (then the caller scatters it on one thread).
    pub(super) fn scatter<L: ContactLaw, S: Separation>(
        &mut self,
        job: &Scatter<L, S>,
        key: u64,
        per_atom_mass: bool,
        history: &mut [L::History],
        force: &mut [Vec2],
    ) -> Option<ContactStats> {
        let n = force.len();
        if self.key != Some((key, job.pairs.len())) || self.first.len() != n {
            self.key = Some((key, job.pairs.len()));
            self.cut(
                job.pairs,
                job.contacts,
                job.chunk,
                n,
                super::keeps_history::<L>(),
            );
        }
        if self.segments.is_empty() || job.disks.pos.len() < n {
            return None;
        }
        // Each segment's history (the segments tile the list in order), handed to the thread
        // that takes the segment.
        let has_history = !history.is_empty();
        let mut parts: [Segments<L::History>; 2] = [vec![], vec![]];
        let mut rest = history;
        for (s, seg) in self.segments.iter().enumerate() {
            let h = if has_history {
                let (mine, tail) = std::mem::take(&mut rest).split_at_mut(seg.len());
                rest = tail;
                mine
            } else {
                &mut []
            };
            parts[s % 2].push((s, h));
        }
        let ptr = SharedForces(force.as_mut_ptr());
        let (segments, first) = (&self.segments[..], &self.first[..]);
        let [side_a, side_b] = &mut self.sides;
        let [parts_a, parts_b] = parts;
        let run = |side: &mut Side, parts: Segments<L::History>, me: usize| {
            if per_atom_mass {
                run_side::<true, L, S>(job, segments, first, ptr, side, parts, me, n)
            } else {
                run_side::<false, L, S>(job, segments, first, ptr, side, parts, me, n)
            }
        };
        crate::parallel::team::join2(|| run(side_a, parts_a, 0), || run(side_b, parts_b, 1));
        Some(self.merge(force))
    }

    /// Add the set-aside forces segment by segment, resolving the runs; the statistics.
    fn merge(&mut self, force: &mut [Vec2]) -> ContactStats {
        let mut total = ContactStats::default();
        let mut carried: Pending = (usize::MAX, Vec2::zeros());
        let flush = |force: &mut [Vec2], (k, acc): Pending| {
            if k != usize::MAX {
                force[k] += acc;
            }
        };
        // A run's sum: from where it started, then its first forces in order.
        let sum = |mut acc: Vec2, forces: &[Vec2]| {
            for &f in forces {
                acc += f;
            }
            acc
        };
        let mut from = [(0usize, 0usize); 2];
        for s in 0..self.segments.len() {
            let side = &self.sides[s % 2];
            let end = side.ends[s / 2];
            let (spill_from, prefix_from) = from[s % 2];
            let prefix = &side.prefix[prefix_from..end.prefix_end];
            let p = end.prefix_disk;
            let mut run_acc = Vec2::zeros();
            let mut began = false;
            for &(k, f) in &side.spill[spill_from..end.spill_end] {
                match k {
                    RUN_BEGINS => {
                        began = true;
                        if p == carried.0 {
                            run_acc = carried.1;
                        } else {
                            flush(force, carried);
                        }
                        carried = (usize::MAX, Vec2::zeros());
                    }
                    RUN_ENDS => force[p] += sum(run_acc, prefix),
                    k => force[k as usize] += f,
                }
            }
            if end.in_prefix {
                carried = (p, sum(run_acc, prefix));
            } else if began {
                carried = end.pending;
            }
            from[s % 2] = (end.spill_end, end.prefix_end);
            total.merge(&end.stats);
        }
        flush(force, carried);
        total
    }

    /// Make the segments of `pairs` for `n` disks (none when it cannot be cut in two) and
    /// each disk's first segment per thread.
    fn cut(
        &mut self,
        pairs: &[[u32; 2]],
        contacts: &[u32],
        chunk: usize,
        n: usize,
        all_tail: bool,
    ) {
        self.segments.clear();
        self.first.clear();
        self.first.resize(n, [u32::MAX; 2]);
        for side in &mut self.sides {
            side.late.clear();
            side.late.resize(n, false);
        }
        let chunk = chunk.max(1);
        if pairs.len() < 2
            || pairs
                .iter()
                .any(|p| p[0] as usize >= n || p[1] as usize >= n)
        {
            return;
        }
        // Each chunk's head as the force loop cuts it (none for a law with history).
        let head_of = |c: usize| {
            let len = chunk.min(pairs.len() - c * chunk);
            if all_tail {
                0
            } else {
                contacts.get(c).map_or(0, |&h| h as usize).min(len) / LANES * LANES
            }
        };
        let chunks = pairs.len().div_ceil(chunk);
        // M: where the team cuts the disks for its other passes, so that each thread works
        // on the same disks throughout the step.
        let m = crate::parallel::team::mid(n) as u32;
        // Per chunk: head below M (cut at a whole lane group), head from M, tail below M (with
        // the head's leftover touching pairs, which lead the tail), tail from M.
        for c in 0..chunks {
            let (first, head) = (c * chunk, head_of(c));
            let end = (first + chunk).min(pairs.len());
            let below = |r: Range<usize>| {
                r.start + pairs[r.clone()].iter().take_while(|p| p[0] < m).count()
            };
            let h = first + (below(first..first + head) - first) / LANES * LANES;
            let touching = contacts.get(c).map_or(0, |&t| t as usize).min(end - first);
            let leftover = if all_tail { 0 } else { touching - head };
            let t = below(first + head + leftover..end);
            #[cfg(test)]
            let (h, t) = tests::shuffled(first, head, end).unwrap_or((h, t));
            self.segments
                .extend([first..h, h..first + head, first + head..t, t..end]);
        }
        for (s, seg) in self.segments.iter().enumerate() {
            for &[i, j] in &pairs[seg.clone()] {
                for k in [i, j] {
                    let f = &mut self.first[k as usize][s % 2];
                    *f = (*f).min(s as u32);
                }
            }
        }
        // Per thread, the other half's disks its pairs name (one per line of four positions).
        for (me, side) in self.sides.iter_mut().enumerate() {
            let theirs = |k: usize| (k >= m as usize) == (me == 0);
            side.foreign.clear();
            side.foreign.extend(
                (0..n)
                    .filter(|&k| theirs(k) && self.first[k][me] != u32::MAX)
                    .map(|k| (k / 4 * 4) as u32),
            );
            side.foreign.dedup();
        }
    }
}

/// The force array both threads add to, each to disks the other does not touch meanwhile.
#[derive(Clone, Copy)]
struct SharedForces(*mut Vec2);

// SAFETY: at most one thread adds directly to any disk (see `PartForces::add`), and the owner
// reads the array only after both finished.
unsafe impl Send for SharedForces {}
unsafe impl Sync for SharedForces {}

/// One thread's forces: see the module doc.
struct PartForces<'a> {
    force: SharedForces,
    /// Per disk, the first segment of the other thread naming it.
    first: &'a [[u32; 2]],
    other: usize,
    /// The segment being scattered.
    segment: u32,
    side: &'a mut Side,
    /// The segment's first run: its disk (usize::MAX until found) and whether it is open.
    prefix_disk: usize,
    in_prefix: bool,
}

impl PartForces<'_> {
    /// From now on every force on disk k is set aside.
    #[inline(always)]
    fn make_late(&mut self, k: usize) {
        if !self.side.late[k] {
            self.side.late[k] = true;
            self.side.late_list.push(k as u32);
        }
    }
}

impl Sink for PartForces<'_> {
    const PREFETCH: bool = false;

    fn disks(&self) -> usize {
        self.first.len()
    }

    #[inline(always)]
    fn add(&mut self, k: usize, f: Vec2) {
        // Bounds-checked: k < n before any write.
        if (self.first[k][self.other] > self.segment) & !self.side.late[k] {
            // SAFETY: k is in bounds. This thread adds directly to k in its segment s only
            // while the other's first segment naming k comes after s; the other adds directly
            // to k only in a segment s' that names k (so s' comes after s) and before this
            // thread's first segment naming k (so s' comes before s): never both.
            unsafe { *self.force.0.add(k) += f }
        } else {
            self.side.spill.push((k as u32, f));
        }
    }

    #[inline(always)]
    fn flush(&mut self, current: usize, acc: Vec2, last: usize, next: usize) {
        if current == PENDING {
            self.side.spill.push((RUN_BEGINS, Vec2::zeros()));
            (self.prefix_disk, self.in_prefix) = (next.min(last), true);
            self.make_late(next.min(last));
        } else if self.in_prefix {
            self.side.spill.push((RUN_ENDS, Vec2::zeros()));
            self.in_prefix = false;
        } else if current != usize::MAX {
            self.add(current.min(last), acc);
        }
    }

    #[inline(always)]
    fn accumulate(&mut self, acc: &mut Vec2, f: Vec2) {
        if self.in_prefix {
            self.side.prefix.push(f);
        } else {
            *acc += f;
        }
    }
}

/// One thread's segments in order (`me`: 0 the owner, 1 the helper).
#[allow(clippy::too_many_arguments)]
fn run_side<const PER_ATOM_MASS: bool, L: ContactLaw, S: Separation>(
    job: &Scatter<L, S>,
    segments: &[Range<usize>],
    first: &[[u32; 2]],
    force: SharedForces,
    side: &mut Side,
    parts: Segments<L::History>,
    me: usize,
    n: usize,
) {
    side.spill.clear();
    side.prefix.clear();
    side.ends.clear();
    debug_assert_eq!(side.late.len(), n);
    for &k in &side.foreign {
        let k = k as usize;
        if k < job.disks.pos.len() && k < job.disks.vel.len() {
            super::prefetch(&job.disks.pos[k]);
            super::prefetch(&job.disks.vel[k]);
        }
    }
    let mut sink = PartForces {
        force,
        first,
        other: 1 - me,
        segment: 0,
        side,
        prefix_disk: usize::MAX,
        in_prefix: false,
    };
    for (s, history) in parts {
        let seg = segments[s].clone();
        (sink.segment, sink.prefix_disk, sink.in_prefix) = (s as u32, usize::MAX, false);
        let part = Part {
            history_base: seg.start,
            window: seg,
            pending: (PENDING, Vec2::zeros()),
        };
        let (stats, pending) =
            scatter_forces::<false, PER_ATOM_MASS, L, S, _>(job, &mut sink, history, part);
        // The run the segment ends with is added in the merge: its disk is late from now on.
        if !sink.in_prefix && pending.0 < n {
            sink.make_late(pending.0);
        }
        let end = SegmentEnd {
            spill_end: sink.side.spill.len(),
            prefix_end: sink.side.prefix.len(),
            prefix_disk: sink.prefix_disk,
            in_prefix: sink.in_prefix,
            pending,
            stats,
        };
        sink.side.ends.push(end);
    }
    let side = sink.side;
    for &k in &side.late_list {
        side.late[k as usize] = false;
    }
    side.late_list.clear();
}

#[cfg(test)]
mod tests {
    use super::super::{Scratch, list_forces};
    use crate::boundary::{Cell, Vec2};
    use crate::model::contact::{ContactLaw, PairTable, hertz::HertzTsuji, linear::LinearDamped};
    use crate::neighbor::VerletList;
    use crate::params::Tuning;
    use crate::system::System;
    use rand::{RngExt, SeedableRng};

    /// The paper's mixture, 1 455 disks pressed together in a tilted Lees-Edwards box (about a
    /// third of the listed pairs touch), random velocities; masses per disk when `per_atom`.
    fn pressed(seed: u64, per_atom: bool) -> System {
        let species = super::super::tests::paper_species();
        let tuning = Tuning::SERIAL;
        let cell = Cell::lees_edwards(100.0, 100.0, 0.01);
        let mut sys = System::random(cell, species, &[1212, 243], seed, &tuning);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let order = sys.spatial_order(&tuning);
        sys.reorder(&order, &tuning);
        let s = 0.9;
        let mut pressed = System::new(Cell::lees_edwards(90.0, 90.0, 0.01), sys.species.clone());
        for k in 0..sys.len() {
            let v = Vec2::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5);
            pressed.push(sys.kind[k] as usize, sys.pos[k] * s, v);
            if per_atom {
                pressed.mass[k] *= 0.5 + rng.random::<f64>();
            }
        }
        pressed.set_tilt(13.0);
        pressed
    }

    /// The list's forces on the team (two threads, the helper attached) and on one thread:
    /// the same bits for every disk and the same count and deepest overlap, for both laws,
    /// with species' and per-disk masses, at several sizes of chunk (one to four chunks, so
    /// that the cut falls in heads and in tails); and without a helper (the halves in turn).
    fn team_gives_the_bits_of_one_scatter<L: ContactLaw>(law: L) {
        for (seed, per_atom) in [(1, false), (2, true)] {
            let sys = pressed(seed, per_atom);
            for chunk in [4096, 1500, 1024, 997] {
                let serial = Tuning {
                    pair_chunk: chunk,
                    ..Tuning::SERIAL
                };
                let team = Tuning {
                    team_min_disks: 1,
                    ..serial
                };
                let mut list = VerletList::new(1.0, serial);
                list.build(&sys);
                let touching: u32 = list.contacts.iter().sum();
                assert!(touching > 500, "{touching} pairs touch");
                // Moved since the build, so that pairs of the tails touch too.
                let mut sys = sys.clone();
                let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed + 7);
                for p in &mut sys.pos {
                    *p += Vec2::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5) * 0.6;
                }
                let table = PairTable::new(&law, &sys.species);
                let shuffle = SHUFFLE.with(|s| s.get());
                let forces = |tuning: Tuning, threads: usize| {
                    let mut s = sys.clone();
                    s.force = (0..s.len())
                        .map(|k| Vec2::new(k as f64 * 1e-3, -0.5))
                        .collect();
                    let mut scratch = Scratch::default();
                    let stats = crate::parallel::with_threads(threads, || {
                        crate::parallel::team::with_team(|| {
                            SHUFFLE.with(|s| s.set(shuffle));
                            let t0 = std::time::Instant::now();
                            while threads > 1
                                && !crate::parallel::team::active()
                                && t0.elapsed().as_secs() < 10
                            {
                                std::hint::spin_loop();
                            }
                            assert_eq!(
                                crate::parallel::teamed(&tuning, s.len()),
                                threads > 1 && tuning.team_min_disks == 1
                            );
                            let mut none: [L::History; 0] = [];
                            (0..3)
                                .map(|_| {
                                    list_forces(
                                        false,
                                        &table,
                                        &list,
                                        &mut scratch,
                                        per_atom,
                                        &mut none,
                                        &tuning,
                                        &mut s,
                                    )
                                })
                                .last()
                                .unwrap()
                        })
                    });
                    (s.force, stats)
                };
                let (one, one_stats) = forces(serial, 1);
                for threads in [1, 2] {
                    let (two, two_stats) = forces(team, threads);
                    assert_eq!(one_stats, two_stats, "chunk {chunk}, {threads} threads");
                    for (k, (a, b)) in one.iter().zip(&two).enumerate() {
                        assert!(
                            a.x.to_bits() == b.x.to_bits() && a.y.to_bits() == b.y.to_bits(),
                            "disk {k}, chunk {chunk}, {threads} threads: {a:?} against {b:?}"
                        );
                    }
                }
            }
        }
    }

    thread_local! {
        /// Cut the heads and tails at random places instead (a seed), so that runs of one
        /// first disk cross the cuts.
        static SHUFFLE: std::cell::Cell<Option<u64>> = const { std::cell::Cell::new(None) };
    }

    /// With [`SHUFFLE`] set: a random cut of the head (a whole number of lane groups) and of
    /// the tail of the chunk at `first`.
    pub(super) fn shuffled(first: usize, head: usize, end: usize) -> Option<(usize, usize)> {
        let seed = SHUFFLE.with(|s| s.get())?;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ first as u64);
        let groups = head / super::LANES;
        let h = first + rng.random_range(0..=groups) * super::LANES;
        Some((h, rng.random_range(first + head..=end)))
    }

    #[test]
    fn the_team_gives_the_bits_of_one_scatter() {
        team_gives_the_bits_of_one_scatter(LinearDamped::paper(0.8));
        team_gives_the_bits_of_one_scatter(HertzTsuji::new(0.7, 1.0));
    }

    /// The same with the heads and tails cut at random places (runs of one first disk then
    /// cross the cuts, and a part's first run may continue the other part's last one).
    #[test]
    fn the_team_gives_the_bits_of_one_scatter_for_any_cut() {
        for seed in 0..12 {
            SHUFFLE.with(|s| s.set(Some(seed)));
            team_gives_the_bits_of_one_scatter(LinearDamped::paper(0.8));
        }
        SHUFFLE.with(|s| s.set(None));
    }
}
