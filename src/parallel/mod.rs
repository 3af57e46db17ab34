//! The thread policy: per-disk passes split into blocks on all threads for large systems, into
//! two halves on a [`team`] of two for small ones on two or more threads (one plain loop
//! otherwise), and the pool kept awake while a large system steps. Results do not depend on the
//! thread count: every pass here works on each disk on its own, and every reduction is a
//! maximum or a concatenation, or is taken over fixed blocks in order.

use crate::params::Tuning;
use rayon::prelude::*;

pub mod team;

/// A set of equally long slices that can be cut at an index (tuples of `&[T]` and `&mut [T]`).
pub trait Blocks: Sized + Send {
    /// The common length.
    fn len(&self) -> usize;
    /// True when empty.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// The parts before and from `mid`.
    fn split_at(self, mid: usize) -> (Self, Self);
}

impl<T: Sync> Blocks for &[T] {
    fn len(&self) -> usize {
        <[T]>::len(self)
    }
    fn split_at(self, mid: usize) -> (Self, Self) {
        <[T]>::split_at(self, mid)
    }
}

impl<T: Send> Blocks for &mut [T] {
    fn len(&self) -> usize {
        <[T]>::len(self)
    }
    fn split_at(self, mid: usize) -> (Self, Self) {
        <[T]>::split_at_mut(self, mid)
    }
}

macro_rules! blocks_for_tuple {
    ($($name:ident $idx:tt),+) => {
        impl<$($name: Blocks),+> Blocks for ($($name,)+) {
            fn len(&self) -> usize {
                let lens = [$(self.$idx.len()),+];
                debug_assert!(lens.iter().all(|&l| l == lens[0]), "blocks of unequal slices");
                lens[0]
            }
            #[allow(non_snake_case)]
            fn split_at(self, mid: usize) -> (Self, Self) {
                $(let $name = self.$idx.split_at(mid);)+
                (($($name.0,)+), ($($name.1,)+))
            }
        }
    };
}
blocks_for_tuple!(A 0, B 1);
blocks_for_tuple!(A 0, B 1, C 2);
blocks_for_tuple!(A 0, B 1, C 2, D 3);
blocks_for_tuple!(A 0, B 1, C 2, D 3, E 4);
blocks_for_tuple!(A 0, B 1, C 2, D 3, E 4, F 5);
blocks_for_tuple!(A 0, B 1, C 2, D 3, E 4, F 5, G 6);
blocks_for_tuple!(A 0, B 1, C 2, D 3, E 4, F 5, G 6, H 7);

/// True when this thread steps `n` disks with a team's helper at hand
/// ([`Tuning::team_sized`] and the team active): its passes go in two halves.
pub fn teamed(tuning: &Tuning, n: usize) -> bool {
    tuning.team_sized(n) && team::active()
}

/// Run `body(offset, part)` over `data`: on all threads in blocks of `tuning.disk_block` disks
/// (block boundaries at multiples of it) when `tuning.parallel(len)`; in two halves, one on
/// this thread and one on its team's helper, when [`teamed`] (a small system stepped
/// on two threads, [`team`]); else once over the whole (a plain loop, which the compiler keeps
/// tight). `offset` is the index of the part's first disk. Returns the parts' results in
/// order. Every caller's body works on each disk on its own and reduces its parts with a
/// maximum or a concatenation, so the parts change no result.
#[inline]
pub fn blocks<D: Blocks, R: Send>(
    tuning: &Tuning,
    data: D,
    body: impl Fn(usize, D) -> R + Sync,
) -> Vec<R> {
    let n = data.len();
    if !tuning.parallel(n) {
        if teamed(tuning, n) {
            let mid = team::mid(n);
            let (a, b) = data.split_at(mid);
            let (ra, rb) = team::join2(|| body(0, a), || body(mid, b));
            return vec![ra, rb];
        }
        return vec![body(0, data)];
    }
    let block = tuning.disk_block.max(1);
    let mut parts = Vec::with_capacity(n.div_ceil(block));
    let mut rest = data;
    let mut offset = 0;
    while rest.len() > block {
        let (part, tail) = rest.split_at(block);
        parts.push((offset, part));
        offset += block;
        rest = tail;
    }
    parts.push((offset, rest));
    parts
        .into_par_iter()
        .map(|(offset, part)| body(offset, part))
        .collect()
}

/// Run `body(part)` over `data` cut into parts of `chunk` items (the last shorter), on all
/// threads when `parallel`, else one after the other; returns the parts' results in order. The
/// parts are the same either way (for work whose result depends on them).
pub fn chunks<D: Blocks, R: Send>(
    parallel: bool,
    chunk: usize,
    data: D,
    body: impl Fn(D) -> R + Sync,
) -> Vec<R> {
    let chunk = chunk.max(1);
    let mut parts = Vec::with_capacity(data.len().div_ceil(chunk));
    let mut rest = data;
    while rest.len() > chunk {
        let (part, tail) = rest.split_at(chunk);
        parts.push(part);
        rest = tail;
    }
    if !rest.is_empty() {
        parts.push(rest);
    }
    if parallel {
        parts.into_par_iter().map(&body).collect()
    } else {
        parts.into_iter().map(body).collect()
    }
}

/// `f(item)` for every item of `items`, collected in order (on all threads for a large system).
pub fn map_collect<T: Sync, U: Send>(
    tuning: &Tuning,
    items: &[T],
    f: impl Fn(&T) -> U + Sync + Send,
) -> Vec<U> {
    if tuning.parallel(items.len()) {
        items.par_iter().map(f).collect()
    } else {
        items.iter().map(f).collect()
    }
}

thread_local! {
    /// Whether this thread is inside [`keep_awake`] (nested calls add no pollers).
    static AWAKE: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Run `work` (stepping `n` disks) in the rayon pool with its other threads kept awake while it
/// runs: each polls the pool for jobs (`rayon::yield_now`) instead of going to sleep between
/// the short parallel phases of the steps, as OpenMP's active wait policy. On a virtual machine
/// a sleeping thread halts its virtual CPU, and the host may take long to run it again: on
/// this project's 2-CPU machine, 10^5 disks on two threads ran at 1.2-1.5e7 particle-steps/s
/// (once 2.1e7) with 5-9 s of CPU time stolen by the host per run of about 10 s, against
/// 1.8-2.5e7 and 0.2-2.5 s stolen with the threads awake (one thread: 1.1-1.3e7). Below
/// [`Tuning::parallel`]'s size, from [`Tuning::team_min_disks`] on, `work` runs with a
/// [`team`] (one helper spinning for the halves of its passes); smaller, or nested, just
/// `work()`. The results do not change (the parallel phases split their work as before).
pub fn keep_awake<T: Send>(n: usize, tuning: &Tuning, work: impl FnOnce() -> T + Send) -> T {
    use std::sync::atomic::{AtomicBool, Ordering};
    /// Marks this thread as inside `keep_awake` until dropped (when `work` returns or
    /// panics), then ends the polling if there is any (a panic then reaches the caller
    /// instead of the scope waiting for pollers that never stop).
    struct Awake<'a>(Option<&'a AtomicBool>);
    impl Awake<'_> {
        fn enter(done: Option<&AtomicBool>) -> Awake<'_> {
            AWAKE.with(|a| a.set(true));
            Awake(done)
        }
    }
    impl Drop for Awake<'_> {
        fn drop(&mut self) {
            AWAKE.with(|a| a.set(false));
            if let Some(done) = self.0 {
                done.store(true, Ordering::Release);
            }
        }
    }
    if AWAKE.with(|a| a.get()) {
        return work();
    }
    if !tuning.parallel(n) {
        if !tuning.team_sized(n) {
            return work();
        }
        return team::with_team(|| {
            let _awake = Awake::enter(None);
            work()
        });
    }
    let done = &AtomicBool::new(false);
    rayon::scope(|s| {
        let owner = rayon::current_thread_index();
        for _ in 1..rayon::current_num_threads() {
            s.spawn(move |_| {
                // If the thread of `work` picks a poller up (while it waits for a stolen job),
                // it must not poll until `work` ends: `work` is below it on its stack.
                if rayon::current_thread_index() == owner {
                    return;
                }
                while !done.load(Ordering::Acquire) {
                    if rayon::yield_now() != Some(rayon::Yield::Executed) {
                        std::hint::spin_loop();
                    }
                }
            });
        }
        let _awake = Awake::enter(Some(done));
        work()
    })
}

/// Run `f` on a rayon pool of `threads` threads.
pub fn with_threads<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads.max(1))
        .build()
        .expect("thread pool")
        .install(f)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The blocks cover every disk once, in order, with their offsets, serial or parallel.
    #[test]
    fn blocks_cover_every_disk_once_in_order() {
        for n in [0, 1, 7, 4096, 4097, 20_000, 33_333] {
            let tuning = Tuning::default();
            let a: Vec<u32> = (0..n as u32).collect();
            let mut b = vec![0u32; n];
            let parts = with_threads(2, || {
                blocks(&tuning, (&a[..], &mut b[..]), |offset, (a, b)| {
                    for (k, (x, y)) in a.iter().zip(b.iter_mut()).enumerate() {
                        assert_eq!(*x as usize, offset + k);
                        *y = x + 1;
                    }
                    (offset, a.len())
                })
            });
            assert!(b.iter().enumerate().all(|(k, &y)| y as usize == k + 1));
            let covered: usize = parts.iter().map(|p| p.1).sum();
            assert_eq!(covered, n);
            assert!(parts.windows(2).all(|w| w[0].0 + w[0].1 == w[1].0));
            let expect = if tuning.parallel_min_disks <= n {
                n.div_ceil(4096)
            } else {
                1
            };
            assert_eq!(parts.len(), expect.max(1), "{n} disks");
        }
    }

    /// Chunks are the same serial and parallel, in order, covering every item once.
    #[test]
    fn chunks_are_the_same_serial_and_parallel() {
        let a: Vec<u32> = (0..10_001).collect();
        let sums = |par: bool| with_threads(2, || chunks(par, 4096, &a[..], |c| (c[0], c.len())));
        assert_eq!(sums(true), sums(false));
        assert_eq!(sums(false), vec![(0, 4096), (4096, 4096), (8192, 1809)]);
        assert!(chunks(false, 8, &a[..0], |c| c.len()).is_empty());
    }
}
