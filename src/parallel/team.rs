//! A team of two threads for a small system: the thread that steps it (the owner) and one
//! helper from its rayon pool that waits for the owner's jobs spinning, so that a step's
//! halves change hands in about 0.1 us (a ping-pong of two atomics between the 2 vCPUs of the
//! project's machine: 60-120 ns the round trip when the host places them close, see [`mid`]).
//! A rayon join hands work to a thread that may
//! be asleep, and wakes it in microseconds, which is as long as the parallel part of a whole
//! step at 1 455 disks.
//!
//! [`with_team`] runs its work with a helper beside it (when the pool has another thread free
//! to take it; otherwise alone), and within that work [`join2`] runs its first closure on the
//! owner and its second on the helper. Without a team, or nested, or on the helper itself,
//! `join2(a, b)` is `(a(), b())`: callers give it two halves of independent work, so the
//! results are the same either way.

use std::cell::{Cell, UnsafeCell};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};

/// Where a team cuts `n` disks in two: the owner takes those below, the helper the others
/// (a multiple of 8, so that each half's loops start on whole vectors). Every pass that the
/// team splits by disks cuts here, so that each thread keeps reading and writing the same
/// disks step after step: on this project's machine a cache line that passes between the two
/// vCPUs costs 30-250 ns (the ping-pong's round trip is 60-120 ns at some hours and 480-530 ns
/// at others, as the host places them).
pub fn mid(n: usize) -> usize {
    (n / 2) & !7
}

/// A job handed to the helper: a closure on the owner's stack, its lifetime erased (the owner
/// waits for it to finish before the closure goes out of scope, on unwinding too).
type Job = *mut (dyn FnMut() + Send + 'static);

/// Spins of a waiting thread (about 20 us) before it yields its CPU to the operating system
/// between looks, so that a helper whose owner is busy in a long serial stretch (the
/// observers' files, a preparation) lets other processes run.
const SPINS_BEFORE_YIELD: u32 = 1 << 14;

/// Yields of an idle helper (about 0.1-1 ms) before it sleeps between looks: while the owner
/// steps alone (the team does not pay now, [`Tuner`]) or writes its files, the helper costs
/// a wake-up every `SLEEP` instead of a core (a job posted meanwhile waits for the wake-up).
const YIELDS_BEFORE_SLEEP: u32 = 1 << 10;
const SLEEP: std::time::Duration = std::time::Duration::from_micros(50);

/// One pause of a thread waiting for an atomic to change, the `spins`-th: a spin, then yields
/// of its CPU, then (when it may `sleep`) sleeps of `SLEEP`.
fn pause(spins: &mut u32, sleep: bool) {
    *spins = spins.saturating_add(1);
    if *spins < SPINS_BEFORE_YIELD {
        std::hint::spin_loop();
    } else if !sleep || *spins < SPINS_BEFORE_YIELD + YIELDS_BEFORE_SLEEP {
        std::thread::yield_now();
    } else {
        std::thread::sleep(SLEEP);
    }
}

/// A value on cache lines of its own (what one thread writes is not on the line the other
/// one writes).
#[repr(align(128))]
struct Own<T>(T);

impl<T> std::ops::Deref for Own<T> {
    type Target = T;
    fn deref(&self) -> &T {
        &self.0
    }
}

/// The helper's count of finished jobs and whether one of them panicked.
struct Finished {
    count: AtomicU64,
    panicked: AtomicBool,
}

/// What owner and helper share.
struct Slot {
    /// Jobs posted by the owner so far; the helper runs a job whenever this passes its count
    /// (written by the owner only).
    posted: Own<AtomicU64>,
    /// Jobs the helper has finished, and whether one of them panicked (written by the helper;
    /// the owner clears the flag when it resumes the panic).
    finished: Own<Finished>,
    /// The helper is in its loop (set once it started; jobs are handed over only then).
    attached: AtomicBool,
    /// The owner wants the team now ([`Tuner`]): while it does not, the helper is parked.
    wanted: AtomicBool,
    /// The helper's thread, to unpark it.
    helper: Mutex<Option<std::thread::Thread>>,
    /// The work is over: the helper leaves its loop.
    stop: AtomicBool,
    /// The rayon index of the owner's thread (a helper that lands on it returns at once).
    owner: AtomicUsize,
    /// The job of number `posted` (written by the owner before it posts, read by the helper
    /// after it sees the post).
    job: UnsafeCell<Option<Job>>,
    /// A panic of the helper's job, for the owner to resume.
    panic: Mutex<Option<Box<dyn std::any::Any + Send>>>,
}

// SAFETY: `job` is written only by the owner while the helper is not reading it (before a post,
// after the previous job finished) and read by the helper only between a post and its finish;
// the release/acquire pairs on `posted` and `finished` order those accesses. The pointer it
// holds is used by the helper alone and only while the owner waits.
unsafe impl Sync for Slot {}

thread_local! {
    /// The team of the work running on this thread (null: none, or a `join2` is in progress).
    static TEAM: Cell<*const Slot> = const { Cell::new(std::ptr::null()) };
    /// Whether the team's halves pay on this machine now (see [`step_done`]).
    static TUNER: Cell<Tuner> = const { Cell::new(Tuner::START) };
}

/// Whether this thread has a helper waiting for jobs (inside [`with_team`]'s work, the helper
/// attached, no `join2` in progress) and the team is in use (see [`step_done`]).
pub fn active() -> bool {
    let slot = TEAM.with(|t| t.get());
    // SAFETY: a non-null TEAM points to the slot of a `with_team` frame below on this stack.
    !slot.is_null()
        && TUNER.with(|t| t.get().on)
        && unsafe { &*slot }.attached.load(Ordering::Acquire)
}

/// Steps per probe of the team's gain, and steps run the faster way after a probe (doubled
/// after each probe the team loses, up to `2^MAX_BACKOFF` times).
const PROBE_STEPS: u32 = 256;
const KEEP_STEPS: u32 = 16384;
const MAX_BACKOFF: u32 = 6;

/// The choice between the team's halves and one thread, made by timing both: a probe of
/// `PROBE_STEPS` steps with the team, one without, then steps the faster way, and again. The
/// host decides what two threads gain: on this project's VM a cache line passes between the
/// vCPUs in about 30 ns at some hours and 250 ns at others (the same binary then steps 1 455
/// disks 1.2-1.3x faster on the team, or 0.6x), and two runs on two cores leave no core for a
/// helper. Results are the same bits either way, so the choice changes only the time.
#[derive(Clone, Copy)]
struct Tuner {
    /// The team is in use.
    on: bool,
    /// Steps into the current phase, which one, and when it began.
    steps: u32,
    phase: Phase,
    since: Option<std::time::Instant>,
    /// Seconds per step of the probe with the team.
    with_team: f64,
    /// Probes in a row that the team lost.
    losses: u32,
}

#[derive(Clone, Copy, PartialEq)]
enum Phase {
    ProbeOn,
    ProbeOff,
    Keep,
}

impl Tuner {
    const START: Tuner = Tuner {
        on: true,
        steps: 0,
        phase: Phase::ProbeOn,
        since: None,
        with_team: 0.0,
        losses: 0,
    };

    /// After a step: move through the phases.
    fn step(mut self) -> Tuner {
        let now = std::time::Instant::now;
        let since = *self.since.get_or_insert_with(now);
        self.steps += 1;
        let per_step = |steps: u32| since.elapsed().as_secs_f64() / steps as f64;
        match self.phase {
            Phase::ProbeOn if self.steps >= PROBE_STEPS => {
                self.with_team = per_step(self.steps);
                (self.phase, self.on) = (Phase::ProbeOff, false);
            }
            Phase::ProbeOff if self.steps >= PROBE_STEPS => {
                self.on = self.with_team < per_step(self.steps);
                self.losses = if self.on {
                    0
                } else {
                    (self.losses + 1).min(MAX_BACKOFF)
                };
                self.phase = Phase::Keep;
            }
            Phase::Keep if self.steps >= KEEP_STEPS << self.losses => {
                (self.phase, self.on) = (Phase::ProbeOn, true);
            }
            _ => return self,
        }
        self.steps = 0;
        self.since = Some(now());
        self
    }
}

/// Called after every step of a system stepped by a team (nothing without one): times the
/// team's probes and chooses between the team and one thread ([`Tuner`]).
pub fn step_done() {
    let slot = TEAM.with(|t| t.get());
    if slot.is_null() {
        return;
    }
    let (was, now) = TUNER.with(|t| {
        let was = t.get().on;
        t.set(t.get().step());
        (was, t.get().on)
    });
    if was != now {
        // SAFETY: a non-null TEAM points to the slot of a `with_team` frame below.
        let slot = unsafe { &*slot };
        slot.wanted.store(now, Ordering::Release);
        if now {
            slot.wake();
        }
    }
}

/// Run `work` with a helper thread of the current rayon pool waiting for its [`join2`] jobs.
/// The helper is the pool's job that the other thread picks up; if none does (a pool of one
/// thread, or its threads busy), `work` runs alone and every `join2` runs both halves in turn.
/// Outside a pool or nested in a team: just `work()`. A panic in `work` or in a helper's job
/// reaches the caller.
pub fn with_team<T: Send>(work: impl FnOnce() -> T + Send) -> T {
    if rayon::current_thread_index().is_none()
        || rayon::current_num_threads() < 2
        || !TEAM.with(|t| t.get()).is_null()
    {
        return work();
    }
    let slot = Slot {
        posted: Own(AtomicU64::new(0)),
        finished: Own(Finished {
            count: AtomicU64::new(0),
            panicked: AtomicBool::new(false),
        }),
        attached: AtomicBool::new(false),
        wanted: AtomicBool::new(true),
        helper: Mutex::new(None),
        stop: AtomicBool::new(false),
        owner: AtomicUsize::new(usize::MAX),
        job: UnsafeCell::new(None),
        panic: Mutex::new(None),
    };
    let slot = &slot;
    /// Ends the team when the work returns or unwinds: TEAM cleared, the helper stopped.
    struct Owner<'s>(&'s Slot);
    impl Drop for Owner<'_> {
        fn drop(&mut self) {
            TEAM.with(|t| t.set(std::ptr::null()));
            self.0.stop.store(true, Ordering::Release);
            self.0.wake();
        }
    }
    let (result, ()) = rayon::join(
        || {
            let here = rayon::current_thread_index().unwrap_or(usize::MAX);
            slot.owner.store(here, Ordering::Release);
            TEAM.with(|t| t.set(slot));
            TUNER.with(|t| t.set(Tuner::START));
            let _owner = Owner(slot);
            work()
        },
        || {
            // Run by the owner's own thread only after the work ended (not stolen): nothing
            // to do. Stolen, the owner's index is set (the work started before the steal).
            if rayon::current_thread_index() == Some(slot.owner.load(Ordering::Acquire)) {
                return;
            }
            serve(slot)
        },
    );
    result
}

impl Slot {
    /// Unpark the helper (if it is parked).
    fn wake(&self) {
        if let Some(t) = self
            .helper
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .as_ref()
        {
            t.unpark();
        }
    }
}

/// The helper's loop: wait for a post, run its job, mark it finished; until `stop`. While the
/// owner does not want the team, parked (a run that steps alone, or two runs on two cores,
/// then keep the CPU).
fn serve(slot: &Slot) {
    *slot.helper.lock().unwrap_or_else(|e| e.into_inner()) = Some(std::thread::current());
    slot.attached.store(true, Ordering::Release);
    let mut seen = slot.finished.count.load(Ordering::Acquire);
    loop {
        let mut spins = 0u32;
        let posted = loop {
            let p = slot.posted.load(Ordering::Acquire);
            if p != seen {
                break p;
            }
            if slot.stop.load(Ordering::Acquire) {
                slot.attached.store(false, Ordering::Release);
                return;
            }
            if !slot.wanted.load(Ordering::Acquire) {
                // Unparked by the owner when it wants the team again, or at the end.
                std::thread::park_timeout(std::time::Duration::from_millis(100));
            } else {
                pause(&mut spins, true);
            }
        };
        seen = posted;
        // SAFETY: the owner wrote the job before posting it (acquired above) and waits for
        // `finished` before it touches the closure again.
        let job = unsafe { (*slot.job.get()).expect("a posted job") };
        // SAFETY: the closure lives on the owner's stack until this job is marked finished.
        let run = std::panic::AssertUnwindSafe(|| unsafe { (*job)() });
        if let Err(p) = std::panic::catch_unwind(run) {
            *slot.panic.lock().unwrap_or_else(|e| e.into_inner()) = Some(p);
            slot.finished.panicked.store(true, Ordering::Release);
        }
        slot.finished.count.store(seen, Ordering::Release);
    }
}

/// `(a(), b())`, with `b` on the team's helper while `a` runs here when this thread has an
/// attached team (see [`with_team`]); else one after the other. `a` and `b` must be independent
/// (they are: each takes its own data), so the results do not depend on which ran where.
pub fn join2<A, B, RA, RB>(a: A, b: B) -> (RA, RB)
where
    A: FnOnce() -> RA + Send,
    B: FnOnce() -> RB + Send,
    RA: Send,
    RB: Send,
{
    if !active() {
        return (a(), b());
    }
    let slot_ptr = TEAM.with(|t| t.get());
    // SAFETY: `active` saw a non-null TEAM: the slot of a `with_team` frame below.
    let slot = unsafe { &*slot_ptr };
    let mut b = Some(b);
    let mut rb = None;
    let mut job = || rb = Some((b.take().expect("run once"))());
    let erased: *mut (dyn FnMut() + Send + '_) = &mut job;
    // SAFETY: only the lifetime is erased; the helper calls the job before `finished` reaches
    // this post, and `Wait` below holds this frame until then, on unwinding too.
    let erased: Job = unsafe { std::mem::transmute(erased) };
    // SAFETY: the helper finished every earlier job (each join2 waits for its own), so it does
    // not read the slot's job now.
    unsafe { *slot.job.get() = Some(erased) };
    let n = slot.posted.load(Ordering::Relaxed) + 1;
    slot.posted.store(n, Ordering::Release);
    /// Waits for the helper's job and gives the thread its team back, when `a` returns or
    /// unwinds.
    struct Wait<'s>(&'s Slot, u64);
    impl Drop for Wait<'_> {
        fn drop(&mut self) {
            let mut spins = 0u32;
            while self.0.finished.count.load(Ordering::Acquire) != self.1 {
                pause(&mut spins, false);
            }
            TEAM.with(|t| t.set(self.0));
        }
    }
    TEAM.with(|t| t.set(std::ptr::null()));
    let wait = Wait(slot, n);
    let ra = a();
    drop(wait);
    if slot.finished.panicked.load(Ordering::Acquire) {
        slot.finished.panicked.store(false, Ordering::Relaxed);
        let panic = slot.panic.lock().unwrap_or_else(|e| e.into_inner()).take();
        if let Some(p) = panic {
            std::panic::resume_unwind(p);
        }
    }
    (ra, rb.expect("the helper ran the job"))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Both halves run, and their results come back in order, with a team and without one
    /// (outside a pool, a pool of one thread, nested); panics on either side reach the caller.
    #[test]
    fn join2_runs_both_halves_with_and_without_a_team() {
        let halves = || {
            let (mut x, mut y) = (vec![0u64; 1000], vec![0u64; 1000]);
            for round in 0..2000u64 {
                let (a, b) = join2(
                    || {
                        x.iter_mut().for_each(|v| *v += round);
                        x[0]
                    },
                    || {
                        y.iter_mut().for_each(|v| *v += 2 * round);
                        // Nested: runs in turn on the helper.
                        join2(|| y[1], || 7).0
                    },
                );
                assert_eq!((a, b), (x[0], y[1]));
            }
            x[999] + y[999]
        };
        let want = 3 * (1999 * 2000 / 2);
        assert_eq!(with_team(halves), want);
        for threads in [1, 2, 3] {
            let (got, was_active) = crate::parallel::with_threads(threads, || {
                with_team(|| {
                    // The helper may take a moment to be picked up.
                    let t0 = std::time::Instant::now();
                    while !active() && threads > 1 && t0.elapsed().as_secs() < 10 {
                        std::hint::spin_loop();
                    }
                    (halves(), active())
                })
            });
            assert_eq!(got, want);
            assert_eq!(was_active, threads > 1, "{threads} threads");
            for side in [0, 1] {
                let caught = std::panic::catch_unwind(|| {
                    crate::parallel::with_threads(threads, || {
                        with_team(|| {
                            join2(
                                || assert!(side != 0, "owner's half"),
                                || assert!(side != 1, "helper's half"),
                            )
                        })
                    })
                });
                assert!(caught.is_err(), "side {side}, {threads} threads");
            }
        }
    }
}
