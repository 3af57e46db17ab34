//! The engine's tuning parameters in one documented struct (as rapier's
//! `IntegrationParameters`): how work is split into blocks and threads, how far the force loop
//! prefetches, how much checking may keep a neighbour list. None of them changes the physics;
//! [`Tuning::default`] is what every measurement in `docs/performance.md` used.
//!
//! Results are the same at any thread count for given tuning; `pair_chunk` also fixes the order
//! in which contact forces and statistics are summed, so another value changes results at the
//! level of rounding.

use serde::{Deserialize, Serialize};

/// Tuning parameters of the engine's loops.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Tuning {
    /// Smallest system whose per-disk passes, neighbour search and force loop run on several
    /// threads, whose force loop prefetches the second disks of its pairs, and whose thread
    /// pool is kept awake while it steps. Default 20 000: below it one step is too short
    /// (about 25 us at 1 455 disks) for the threads' hand-offs to pay.
    pub parallel_min_disks: usize,
    /// Smallest system that, below `parallel_min_disks` and on a pool of two or more threads,
    /// is stepped by a team of two (`parallel::team`: one helper spinning for the halves of
    /// the per-disk passes, the force loop and the neighbour search, handed over in about
    /// 0.1 us). Default 1000. (Checkpoints hold it only when it is not the default, so that
    /// they read back in versions without it and are the same bytes as before it.)
    #[serde(
        default = "default_team_min",
        skip_serializing_if = "is_default_team_min"
    )]
    pub team_min_disks: usize,
    /// Disks per block of a per-disk pass on several threads: each thread runs plain loops
    /// over whole blocks. Default 4096.
    pub disk_block: usize,
    /// Pairs per chunk of the neighbour list: each chunk holds its pairs touching at the build
    /// first, and the force loop sums its statistics per chunk (fixed, so that sums do not
    /// depend on the thread count). Default 4096.
    pub pair_chunk: usize,
    /// Disks per chunk of the parallel neighbour search (the chunks' pairs are joined in
    /// order). Default 4096.
    pub search_chunk: usize,
    /// Pairs ahead of the current ones whose second disk the force loop of a large system
    /// prefetches. Default 16 (8 and 32 measured the same within noise).
    pub prefetch_ahead: usize,
    /// Candidates per disk that the checks of the fast disks may visit over a list's life
    /// before the list is rebuilt instead. Default 2 (a build visits about 9 per disk in the
    /// standard case and costs several times more per candidate; measured best of 2, 4, 8, 16).
    pub check_budget: usize,
    /// Side, in mean radii, of the squares of the Z-order (Morton) curve along which disks are
    /// renumbered. Default 4 (a few disks each).
    pub order_square: f64,
}

fn default_team_min() -> usize {
    Tuning::DEFAULT.team_min_disks
}

fn is_default_team_min(n: &usize) -> bool {
    *n == Tuning::DEFAULT.team_min_disks
}

impl Default for Tuning {
    fn default() -> Self {
        Tuning::DEFAULT
    }
}

impl Tuning {
    /// The defaults with every loop on one thread and on the small-system paths: for one-off
    /// passes outside the step (putting a state read from a file or written to one in id order,
    /// the tests' reference forces), which no thread count should reach.
    pub const SERIAL: Tuning = Tuning {
        parallel_min_disks: usize::MAX,
        team_min_disks: usize::MAX,
        ..Tuning::DEFAULT
    };

    /// The defaults (see each field).
    pub const DEFAULT: Tuning = Tuning {
        parallel_min_disks: 20_000,
        team_min_disks: 1000,
        disk_block: 4096,
        pair_chunk: 4096,
        search_chunk: 4096,
        prefetch_ahead: 16,
        check_budget: 2,
        order_square: 4.0,
    };

    /// True when per-disk loops over `n` disks run on several threads (results are the same).
    pub fn parallel(&self, n: usize) -> bool {
        n >= self.parallel_min_disks && rayon::current_num_threads() > 1
    }

    /// True when a system of `n` disks is stepped by a team of two when it has one: from
    /// `team_min_disks` to below `parallel_min_disks`.
    pub fn team_sized(&self, n: usize) -> bool {
        n >= self.team_min_disks && n < self.parallel_min_disks
    }

    /// True when a system of `n` disks takes the large-system paths (the force loop in two
    /// halves, prefetching), at any thread count.
    pub fn large(&self, n: usize) -> bool {
        n >= self.parallel_min_disks
    }
}
