//! The filtered coupling's kernel (`fluid.coupling = "filtered"`): a disk exchanges momentum
//! with the fluid over a region of physical size, not over the four nodes of its cell, so that
//! what it feels does not change with the grid once the grid resolves that region.
//!
//! ## The kernel
//!
//! A tensor product of one raised cosine per axis, phi(d) = (1 + cos(pi d / W)) / 2 for
//! |d| < W (W = `fluid.filter_width`, the support's half-width; standard deviation
//! W sqrt(1/3 - 2/pi^2) = 0.362 W per axis), sampled at the nodes of each staggered component
//! and normalised on them: w_k = phi(d_k) / sum_k phi(d_k) per axis. So the weights of a point
//! sum to 1 on either lattice, whatever its position: a uniform field interpolates exactly and
//! the spread force sums to the point force. The drag's interpolation u(x_p) = sum w_a u_a and
//! the spreading f_a = w_a F / h^2 use the same weights (the transpose), as the bilinear
//! coupling does: momentum is exchanged exactly, and the drag's work on the fluid is the
//! fluid's velocity at the disk times the force.
//!
//! Periodic axes wrap (W <= half the period, so a node is reached once). Under Lees-Edwards a
//! point is taken to its image in the box and its y nodes read from rows kept beyond the box
//! (the field's rows shifted by -+s, `NavierStokes::set_band`), its forces on them folded back
//! by the opposite shifts; the mean shear enters as sum_k w_k gdot (y_k - L_y / 2) over the u
//! lattice's y weights (the peculiar field's filtered velocity plus the filtered mean shear: the
//! lab field filtered). Between walls the
//! share of a node beyond a wall goes to its mirror image inside (the even reflection: the
//! kernel folded at the wall), and the share of a node on a wall (v's rows on the walls, which
//! the fluid does not move) to the first row inside, as the bilinear coupling's folding does:
//! every share lands on a node the fluid advances, so momentum is kept next to the walls too.
//!
//! ## Why a raised cosine
//!
//! Compact (a disk reaches 2W/h + 1 nodes per axis, no truncation) and continuous with its
//! first derivative (the forces on the nodes change smoothly as a disk crosses them). Sampled
//! on the grid it is resolved from W = 2h on: the normalised weights' first moment about the
//! point (how far the point's centre on the grid lies from the point) is then at most 1.05% of
//! W, 0.30% at W = 3h, 0.13% at 4h, and their second moment varies with the position in the
//! cell by 8%, 1.5%, 0.5% (at W = h: 10% of W and a factor 2, unusable). So
//! `fluid.filter_width < 2 fluid.grid_spacing` is refused. (cos^4, smoother, has an eighth of
//! the first-moment error at W = 3h but a narrower core, std 0.283 W; the triweight
//! (1 - (d/W)^2)^3 needs no cosine and has 0.6 of the error at W = 2h, std 0.333 W: measured,
//! not chosen, the channel's studies were run with this kernel.)
//!
//! What it does not do: remove the disk's own disturbance. A disk feels the filtered fluid
//! velocity including what its own force did to it, as in the uncorrected coupling, but now
//! over a fixed physical size: the fraction of 6 pi eta r a lone disk feels is a function of W
//! (and of the box, the 2D Stokes paradox), no longer of h (docs/navier-stokes.md).
//!
//! ## Speed
//!
//! A pass over the disks (the drag, the spreading, the observers' velocities) makes each
//! disk's four spans at once, one span to a lane of an f64x4; interpolates from a copy of the
//! fields made once a pass whose rows repeat their first columns past the end (so that a
//! span's columns are one run, read four at a time), the rows weighed into blocks of four;
//! and spreads a span that does not wrap in blocks of four, masked past its end. Every sum
//! keeps its order and operations, so the bits are those of the code one node at a time
//! (kept as the reference and for wrapping spans; the test
//! `the_fast_paths_keep_the_bits_of_one_node_at_a_time`). Measured on the paper's channel
//! (callgrind, instructions a step): 1.34 M -> 0.99 M at W = 2h on 22 x 11, 2.04 M -> 1.49 M
//! at W = 4h on 44 x 22.
//!
//! LAMMPS: none (a solved fluid is not exported, `lanes lammps export` refuses it). Tests: the
//! weights' sums and moments, the fast paths' bits and the checks below; momentum, the
//! transpose and the grid independence of a kicked disk in tests/coupling.rs; the channel's
//! budget in tests/fluid.rs.

use super::{FluidBoundary, NavierStokes, PointForces, dot};
use crate::boundary::Vec2;
use serde::{Deserialize, Serialize};
use wide::f64x4;

/// The filter's size.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Filter {
    /// The support's half-width W.
    pub half_width: f64,
}

/// One axis of a lattice: `n` nodes at (k + offset) h, periodic or between walls at 0 and
/// n_cells h.
#[derive(Debug, Clone, Copy)]
pub struct Axis {
    pub h: f64,
    pub offset: f64,
    /// Cells along the axis (the period, or the distance between the walls, over h).
    pub cells: usize,
    pub walls: bool,
}

/// sin and cos of pi h / W, the step of the kernel's cosine from node to node.
#[inline(always)]
fn rotation(filter: Filter, h: f64) -> (f64, f64) {
    (std::f64::consts::PI * h / filter.half_width).sin_cos()
}

/// The most nodes a point reaches along an axis (W <= 32 h: 2W/h + 1).
pub const MAX_NODES: usize = 65;

/// A span's room: [`MAX_NODES`] in whole blocks of four (the vector loops read the weights
/// four at a time; the entries past `n` are never used).
const ROOM: usize = MAX_NODES.div_ceil(4) * 4;

/// A point's weights along one axis: the nodes k0, k0 + 1, ... (unwrapped, unmirrored) and
/// their normalised weights (the first `n` of `w`).
#[derive(Debug, Clone, Copy)]
pub struct Span {
    pub k0: i64,
    pub n: usize,
    pub w: [f64; ROOM],
}

impl Span {
    const EMPTY: Span = Span {
        k0: 0,
        n: 0,
        w: [0.0; ROOM],
    };

    /// The weights `4 q .. 4 q + 4` as one vector (past `n`: whatever the room holds).
    #[inline(always)]
    fn block(&self, q: usize) -> f64x4 {
        load(&self.w[4 * q..])
    }

    /// Which lanes of block `q` are nodes of the span.
    #[inline(always)]
    fn mask(&self, q: usize) -> f64x4 {
        let first = (4 * q) as f64;
        f64x4::new([first, first + 1.0, first + 2.0, first + 3.0])
            .simd_lt(f64x4::splat(self.n as f64))
    }
}

/// Four consecutive numbers from the start of `s` as one vector.
#[inline(always)]
fn load(s: &[f64]) -> f64x4 {
    f64x4::new([s[0], s[1], s[2], s[3]])
}

impl Axis {
    /// The weights of a point at `x` along this axis: phi at the nodes within W, normalised.
    /// The cosines by rotation from the first node's (one sin_cos a point and axis: the
    /// recurrence's rounding over at most 65 nodes is some 1e-15, against 36% of the
    /// coupling's instructions for a cosine per node, callgrind of the paper's channel).
    pub fn span(self, filter: Filter, x: f64) -> Span {
        let mut out = Span::EMPTY;
        let first = self.first(filter, x);
        let angle = self.first_angle(filter, first);
        self.span_from(filter, rotation(filter, self.h), first, angle, &mut out);
        out
    }

    /// The point's position in node spacings, g, and the first node within W of it, lo.
    #[inline(always)]
    fn first(self, filter: Filter, x: f64) -> (f64, f64) {
        let g = x / self.h - self.offset;
        (g, (g - filter.half_width / self.h).ceil())
    }

    /// sin and cos of pi d / W at the first node ((g, lo) of [`first`](Self::first)).
    #[inline(always)]
    fn first_angle(self, filter: Filter, (g, lo): (f64, f64)) -> (f64, f64) {
        (std::f64::consts::PI / filter.half_width * (lo - g) * self.h).sin_cos()
    }

    /// Where the spans of one point on the two lattices of an axis start, `self` at offset 0
    /// and `half` at offset 1/2: each lattice's (g, lo) of [`first`](Self::first) and the
    /// sine and cosine of pi d / W at its first node, with one sin_cos: the first node of
    /// `half` lies a half spacing above or below the first of `self`, so its angle is that
    /// one's rotated by +- pi h / (2 W) (`half_rot`). (A sin_cos per span was a fifth of the
    /// coupling's instructions.)
    #[inline]
    #[allow(clippy::type_complexity)]
    fn pair_start(
        self,
        half: Axis,
        filter: Filter,
        (hs, hc): (f64, f64),
        x: f64,
    ) -> ([(f64, f64); 2], [(f64, f64); 2]) {
        let first = self.first(filter, x);
        let (s, c) = self.first_angle(filter, first);
        let first_half = half.first(filter, x);
        // lo_half is lo or lo - 1: the angle theta h (lo_half - g + 1/2) = the first's +- theta h / 2.
        let hs = if first_half.1 == first.1 { hs } else { -hs };
        (
            [first, first_half],
            [(s, c), (s * hc + c * hs, c * hc - s * hs)],
        )
    }

    /// The spans of one point on the two lattices of an axis (see
    /// [`pair_start`](Self::pair_start)), one after the other.
    #[cfg(test)]
    #[allow(clippy::too_many_arguments)]
    fn span_pair(
        self,
        half: Axis,
        filter: Filter,
        rot: (f64, f64),
        half_rot: (f64, f64),
        x: f64,
        out: &mut Span,
        out_half: &mut Span,
    ) {
        let (first, angle) = self.pair_start(half, filter, half_rot, x);
        self.span_from(filter, rot, first[0], angle[0], out);
        half.span_from(filter, rot, first[1], angle[1], out_half);
    }

    /// The span's first node and its number of nodes from the point's (g, lo) (within
    /// MAX_NODES also for a NaN or an infinite position: the weights are then NaN, the nodes
    /// valid).
    #[inline(always)]
    fn extent(self, filter: Filter, (g, lo): (f64, f64)) -> (i64, usize) {
        let (h, w) = (self.h, filter.half_width);
        let n = ((g + w / h).floor() - lo + 1.0).clamp(0.0, MAX_NODES as f64);
        // (n is in [0, 65]: through i32, whose conversion is the cheaper one.)
        let n = if n.is_nan() { 1 } else { n as i32 as usize };
        (if lo.is_finite() { lo as i64 } else { 0 }, n)
    }

    /// The span from the point's (g, lo) and the first node's sine and cosine of pi d / W.
    #[inline(always)]
    fn span_from(
        self,
        filter: Filter,
        (sa, ca): (f64, f64),
        first: (f64, f64),
        (s, c): (f64, f64),
        out: &mut Span,
    ) {
        let (k0, n) = self.extent(filter, first);
        out.k0 = k0;
        out.n = n;
        let (mut s, mut c) = (s, c);
        let mut sum = 0.0;
        for p in out.w[..n].iter_mut() {
            let phi = (0.5 * (1.0 + c)).max(0.0);
            *p = phi;
            sum += phi;
            (c, s) = (c * ca - s * sa, s * ca + c * sa);
        }
        let inv = 1.0 / sum;
        for p in out.w[..n].iter_mut() {
            *p *= inv;
        }
    }

    /// The lattice's node of the axis's node k (see [`span`](Self::span)): wrapped on a
    /// periodic axis; between walls mirrored into the interior (for offset 1/2, k -> -k - 1
    /// below and 2n - k - 1 above; for offset 0, k -> -k and 2n - k, and a node on a wall, k = 0
    /// or n, to the row next to it), once (W is at most half the gap).
    #[inline(always)]
    pub fn node(self, k: i64) -> usize {
        let n = self.cells as i64;
        if !self.walls {
            return column(k, self.cells);
        }
        let k = match self.offset == 0.0 {
            true => match k {
                0 => 1,
                k if k == n => n - 1,
                k if k < 0 => -k,
                k if k > n => 2 * n - k,
                k => k,
            },
            false => match k {
                k if k < 0 => -k - 1,
                k if k >= n => 2 * n - k - 1,
                k => k,
            },
        };
        // (Within the interior already for W <= half the gap: a guard.)
        let (lo, hi) = if self.offset == 0.0 {
            (1, n - 1)
        } else {
            (0, n - 1)
        };
        k.clamp(lo, hi) as usize
    }

    /// The weights of a point at `x` along this axis into `out` as (lattice node, weight),
    /// summing to 1 (the [`span`](Self::span) with its nodes placed).
    pub fn weights(self, filter: Filter, x: f64, out: &mut Vec<(u32, f64)>) {
        let sp = self.span(filter, x);
        out.clear();
        for (i, &w) in sp.w[..sp.n].iter().enumerate() {
            out.push((self.node(sp.k0 + i as i64) as u32, w));
        }
    }
}

/// The four spans of a point at once, lane l of an f64x4 making span l from its (g, lo)
/// `first[l]` and its first node's sine and cosine `angle[l]` with the operations of
/// [`Axis::span_from`] in the same order (so each span has the bits that function gives it);
/// a lane's nodes past its own count add +0 to its sum. `phi` is scratch. (The four
/// recurrences one after another were 0.23 of the filtered coupling's instructions.)
#[inline]
fn spans_in_lanes(
    axes: [Axis; 4],
    filter: Filter,
    (sa, ca): (f64, f64),
    first: [(f64, f64); 4],
    angle: [(f64, f64); 4],
    phi: &mut [f64x4; MAX_NODES],
    out: [&mut Span; 4],
) {
    let extent: [(i64, usize); 4] = std::array::from_fn(|l| axes[l].extent(filter, first[l]));
    let most = extent.iter().map(|e| e.1).max().unwrap_or(0);
    let count = f64x4::new(extent.map(|e| e.1 as f64));
    let (sa, ca) = (f64x4::splat(sa), f64x4::splat(ca));
    let (mut s, mut c) = (
        f64x4::new(angle.map(|a| a.0)),
        f64x4::new(angle.map(|a| a.1)),
    );
    let (half, one) = (f64x4::splat(0.5), f64x4::splat(1.0));
    let mut sum = f64x4::ZERO;
    let mut k = f64x4::ZERO;
    for p in phi[..most].iter_mut() {
        // max(phi, 0) as f64::max takes it (NaN -> 0), then 0 past the lane's count.
        let v = k
            .simd_lt(count)
            .select((half * (one + c)).fast_max(f64x4::ZERO), f64x4::ZERO);
        *p = v;
        sum += v;
        (c, s) = (c * ca - s * sa, s * ca + c * sa);
        k += one;
    }
    let inv = one / sum;
    let [a, b, c, d] = out;
    for (q, p) in phi[..most].iter().enumerate() {
        let w = (*p * inv).to_array();
        (a.w[q], b.w[q], c.w[q], d.w[q]) = (w[0], w[1], w[2], w[3]);
    }
    for (o, (k0, n)) in [a, b, c, d].into_iter().zip(extent) {
        (o.k0, o.n) = (k0, n);
    }
}

impl Filter {
    /// Why this filter does not fit the grid (cell side `h`, box `lx` x `ly`), if it does not.
    pub fn check(self, h: f64, lx: f64, ly: f64) -> Result<(), String> {
        let w = self.half_width;
        if !(w.is_finite() && w > 0.0) {
            return Err("must be a finite number > 0".into());
        }
        if w < 2.0 * h * (1.0 - 1e-12) {
            return Err(format!(
                "is below twice the grid spacing {h}: the grid does not resolve the kernel \
                 (give fluid.filter_width >= 2 fluid.grid_spacing, or a finer \
                 fluid.grid_spacing)"
            ));
        }
        if w > 32.0 * h {
            return Err(format!(
                "is more than 32 grid spacings ({h}): a disk would reach more than 65 x 65 \
                 nodes per lattice (give a smaller fluid.filter_width or a coarser \
                 fluid.grid_spacing)"
            ));
        }
        let half = 0.5 * lx.min(ly);
        if w > half {
            return Err(format!(
                "exceeds half the box's shorter side ({half}): the kernel would wrap onto itself"
            ));
        }
        Ok(())
    }

    /// The largest sum of squared weights of a point along one axis of spacing `h` (over
    /// positions in a cell): the kernel's self-coupling, which bounds how fast a disk's drag
    /// relaxes the fluid it acts on (dt gamma s^2 / (rho h^2) per step, s^2 this for both axes).
    pub fn self_weight(self, h: f64) -> f64 {
        let axis = Axis {
            h,
            offset: 0.0,
            cells: 1 << 20,
            walls: false,
        };
        let mut out = vec![];
        (0..64)
            .map(|k| {
                axis.weights(self, (k as f64 / 64.0 + 1000.0) * h, &mut out);
                out.iter().map(|(_, w)| w * w).sum::<f64>()
            })
            .fold(0.0, f64::max)
    }
}

/// A point's weights on both lattices: u along x and y, v along x and y, with the y nodes
/// placed on their rows; made once per pass over the points with the kernel's constants (the
/// rotations from node to node and by half a node, two sin_cos a pass instead of a point) and
/// a row of the interpolation's sums.
#[derive(Debug, Clone)]
pub struct Weights {
    filter: Filter,
    /// The grid's spacing.
    h: f64,
    /// sin and cos of pi h / W and of pi h / (2 W).
    rot: (f64, f64),
    half: (f64, f64),
    ux: Span,
    uy: Span,
    vx: Span,
    vy: Span,
    /// The rows of uy's and vy's nodes.
    u_rows: [u32; MAX_NODES],
    v_rows: [u32; MAX_NODES],
    /// Lees-Edwards: the filtered mean shear at the point (0 otherwise).
    mean: f64,
    /// The interpolation's rows weighed into one (only the span's first nodes are used, each
    /// cleared before), one at a time and in blocks of four.
    acc: [f64; MAX_NODES],
    blocks: [f64x4; ROOM / 4],
    /// The spans' kernel values, four spans in lanes.
    phi: [f64x4; MAX_NODES],
}

impl Weights {
    /// The weights' scratch for `filter` on a grid of spacing `h`.
    fn new(filter: Filter, h: f64) -> Weights {
        let span = Span::EMPTY;
        Weights {
            filter,
            h,
            rot: rotation(filter, h),
            half: rotation(filter, 0.5 * h),
            ux: span,
            uy: span,
            vx: span,
            vy: span,
            u_rows: [0; MAX_NODES],
            v_rows: [0; MAX_NODES],
            mean: 0.0,
            acc: [0.0; MAX_NODES],
            blocks: [f64x4::ZERO; ROOM / 4],
            phi: [f64x4::ZERO; MAX_NODES],
        }
    }
}

/// Node k's column on a periodic axis of n columns, k mod n (without a division for k
/// within a period of the row: a span's first node is, unless the point lies far outside).
#[inline(always)]
fn column(k: i64, n: usize) -> usize {
    let n = n as i64;
    match k {
        k if (0..n).contains(&k) => k as usize,
        k if (-n..0).contains(&k) => (k + n) as usize,
        k => k.rem_euclid(n) as usize,
    }
}

/// Where a periodic x span's nodes lie in a row: from column `first`, `len1` nodes to the
/// row's end, the rest from column 0 (at most two runs of consecutive columns, so that the
/// loops over a run read and write contiguous nodes).
#[derive(Debug, Clone, Copy, Default)]
struct Columns {
    first: usize,
    len1: usize,
}

impl Columns {
    #[inline(always)]
    fn of(span: &Span, nx: usize) -> Columns {
        let first = column(span.k0, nx);
        Columns {
            first,
            len1: span.n.min(nx - first),
        }
    }
}

/// One lattice's interpolation from a padded field: the span `wx`'s columns from `first` in
/// each of `rows` (weighed by `wy`).
struct Rows<'a> {
    field: &'a [f64],
    stride: usize,
    first: usize,
    wx: &'a Span,
    wy: &'a Span,
    rows: &'a [u32],
}

impl Rows<'_> {
    /// The rows weighed into one row of blocks of four (`acc`, one block per four columns),
    /// then its dot with the column weights as [`dot`] sums it (read from the blocks: laying
    /// them out for `dot` itself cost 4% of the channel's step): the sums and operations of
    /// [`NavierStokes::filtered_of`], so its bits. None if a row's blocks leave the field.
    #[inline(always)]
    fn weigh(&self, acc: &mut [f64x4]) -> Option<f64> {
        acc.fill(f64x4::ZERO);
        let b4 = 4 * acc.len();
        for (&j, &b) in self.rows.iter().zip(&self.wy.w[..self.wy.n]) {
            let start = j as usize * self.stride + self.first;
            let (row, _) = self.field.get(start..start + b4)?.as_chunks::<4>();
            let b = f64x4::splat(b);
            for (q, a) in acc.iter_mut().enumerate() {
                *a += b * f64x4::new(row[q]);
            }
        }
        // dot(&wx.w[..n], acc[..n]): the whole fours in lanes, then the rest in turn.
        let n = self.wx.n;
        let whole = n / 4;
        let mut lanes = f64x4::ZERO;
        for (q, a) in acc[..whole].iter().enumerate() {
            lanes += self.wx.block(q) * *a;
        }
        let l = lanes.to_array();
        let sum = (l[0] + l[1]) + (l[2] + l[3]);
        if n.is_multiple_of(4) {
            return Some(sum);
        }
        let (wr, ar) = (self.wx.block(whole).to_array(), acc[whole].to_array());
        let mut rest = 0.0;
        for (w, a) in wr.iter().zip(&ar).take(n % 4) {
            rest += w * a;
        }
        Some(sum + rest)
    }
}

/// One lattice's spreading: f w_a onto the nodes of the span `wx` in each of `rows` (weighed
/// by `wy`), per unit area (`f` is the force over h^2), onto the rows of `out` `shift` rows on.
struct Spread<'a> {
    nx: usize,
    shift: usize,
    columns: Columns,
    wx: &'a Span,
    wy: &'a Span,
    rows: &'a [u32],
    f: f64,
}

impl Spread<'_> {
    /// Each node o of the span gets o + w_a (f b), b its row's weight, in the rows' order. A
    /// span that does not wrap goes in `B` blocks of four (the block's lanes past the span
    /// keep their values; B = 0: one node at a time), a wrapping span and a row whose blocks
    /// would leave `out` one node at a time, with the same operations.
    #[inline(always)]
    fn add<const B: usize>(&self, out: &mut [f64]) {
        let blocks: [(f64x4, f64x4); B] =
            std::array::from_fn(|q| (self.wx.block(q), self.wx.mask(q)));
        self.add_blocks(out, &blocks);
    }

    /// [`add`](Self::add) with the block count known only when run (any span).
    fn add_any(&self, out: &mut [f64]) {
        let mut blocks = [(f64x4::ZERO, f64x4::ZERO); ROOM / 4];
        let blocks = &mut blocks[..self.wx.n.div_ceil(4)];
        for (q, b) in blocks.iter_mut().enumerate() {
            *b = (self.wx.block(q), self.wx.mask(q));
        }
        self.add_blocks(out, blocks);
    }

    /// The rows in the blocks `blocks` (the span's weights and masks; none: one node at a
    /// time).
    #[inline(always)]
    fn add_blocks(&self, out: &mut [f64], blocks: &[(f64x4, f64x4)]) {
        let first = self.columns.first;
        let width = 4 * blocks.len();
        let in_blocks = width > 0 && self.columns.len1 == self.wx.n;
        for (&j, &b) in self.rows.iter().zip(&self.wy.w[..self.wy.n]) {
            let start = (j as usize + self.shift) * self.nx;
            let fb = self.f * b;
            match out
                .get_mut(start + first..start + first + width)
                .filter(|_| in_blocks)
            {
                Some(run) => {
                    let fb = f64x4::splat(fb);
                    let (run, _) = run.as_chunks_mut::<4>();
                    for (o, (w, mask)) in run.iter_mut().zip(blocks) {
                        let old = f64x4::new(*o);
                        *o = mask.select(old + *w * fb, old).to_array();
                    }
                }
                None => self.add_row(&mut out[start..][..self.nx], fb),
            }
        }
    }

    /// One row's nodes one at a time: o + w_a fb.
    #[inline(never)]
    fn add_row(&self, row: &mut [f64], fb: f64) {
        let Columns { first, len1 } = self.columns;
        let (w1, w2) = self.wx.w[..self.wx.n].split_at(len1);
        let (tail, head) = row.split_at_mut(first);
        for (a, o) in w1.iter().zip(head) {
            *o += a * fb;
        }
        for (a, o) in w2.iter().zip(tail) {
            *o += a * fb;
        }
    }
}

/// The fields a pass interpolates from (u and v, or under Lees-Edwards their banded rows),
/// each row continued by `stride - nx` columns that repeat the row's first ones (x is
/// periodic): every span's columns are then one run from its first column, read in blocks of
/// four. A copy per pass (2 (nx + 4 b) rows numbers, b the blocks of the widest span) rather
/// than the span's two runs per row.
struct Padded {
    u: Vec<f64>,
    v: Vec<f64>,
    stride: usize,
}

impl Padded {
    fn of(u: &[f64], v: &[f64], nx: usize, filter: Filter, h: f64) -> Padded {
        // The widest span: 2 W / h + 1 nodes, one more for the rounding of its ends.
        let widest = ((2.0 * filter.half_width / h).floor() as usize + 2).min(MAX_NODES);
        let stride = nx + widest.div_ceil(4) * 4;
        let pad = |f: &[f64]| {
            let mut out = Vec::with_capacity(f.len() / nx * stride);
            for row in f.chunks_exact(nx) {
                out.extend_from_slice(row);
                out.extend((0..stride - nx).map(|c| row[c % nx]));
            }
            out
        };
        Padded {
            u: pad(u),
            v: pad(v),
            stride,
        }
    }
}

impl NavierStokes {
    /// The four axes: u's x and y, v's x and y.
    fn filter_axes(&self) -> [Axis; 4] {
        let p = &self.params;
        let walls = matches!(p.boundary, FluidBoundary::Walls { .. });
        let axis = |offset, cells, walls| Axis {
            h: p.h,
            offset,
            cells,
            walls,
        };
        [
            axis(0.0, p.nx, false),
            axis(0.5, p.ny, walls),
            axis(0.5, p.nx, false),
            axis(0.0, p.ny, walls),
        ]
    }

    /// A point's position as the kernel takes it, with the bilinear coupling's rules: x
    /// wrapped into the period, y into the box (between the walls clamped to them, periodic
    /// wrapped, Lees-Edwards the image's: x - n s, y - n L_y, and n).
    #[inline(always)]
    fn filter_position(&self, x: Vec2) -> (f64, f64, f64) {
        let (lx, ly) = self.size();
        let sheared = self.shear_rate();
        let (x, n) = match sheared {
            Some(_) => super::lees_edwards_image(x, self.offset(), ly),
            None => (x, 0.0),
        };
        // (rem_euclid leaves a number in [0, l) as it is: the division only for the others.)
        let wrap = |x: f64, l: f64| match (0.0..l).contains(&x) {
            true => x,
            false => x.rem_euclid(l).min(l),
        };
        let px = wrap(x.x, lx);
        let py = match (self.walls(), sheared) {
            (Some(_), _) => x.y.clamp(0.0, ly),
            (None, Some(_)) => x.y,
            (None, None) => wrap(x.y, ly),
        };
        (px, py, n)
    }

    /// A point's weights with `w`'s filter into `w`.
    #[inline]
    ///
    /// Under Lees-Edwards the point is first taken to its image in the box (x - n s, y - n L_y,
    /// [`super::lees_edwards_image`]), its y nodes lie on the banded rows (row k at k + band,
    /// clamped into them: a point not finite gets valid nodes, NaN weights), and the filtered
    /// mean shear is rate (sum_k w_k y_k + n L_y - L_y / 2) over u's y weights.
    fn filter_weights(&self, x: Vec2, w: &mut Weights) {
        let [ux, uy, vx, vy] = self.filter_axes();
        let (px, py, n) = self.filter_position(x);
        let sheared = self.shear_rate();
        let ly = self.size().1;
        let h = self.params.h;
        let (filter, rot, half) = (w.filter, w.rot, w.half);
        let (fx, ax) = ux.pair_start(vx, filter, half, px);
        let (fy, ay) = vy.pair_start(uy, filter, half, py);
        spans_in_lanes(
            [ux, vx, vy, uy],
            filter,
            rot,
            [fx[0], fx[1], fy[0], fy[1]],
            [ax[0], ax[1], ay[0], ay[1]],
            &mut w.phi,
            [&mut w.ux, &mut w.vx, &mut w.vy, &mut w.uy],
        );
        let (b, banded) = (self.band as i64, (self.params.ny + 2 * self.band) as i64);
        let node = |axis: Axis, k: i64| match sheared {
            Some(_) => (k + b).clamp(0, banded - 1) as u32,
            None => axis.node(k) as u32,
        };
        for (i, r) in w.u_rows[..w.uy.n].iter_mut().enumerate() {
            *r = node(uy, w.uy.k0 + i as i64);
        }
        for (i, r) in w.v_rows[..w.vy.n].iter_mut().enumerate() {
            *r = node(vy, w.vy.k0 + i as i64);
        }
        if let Some(rate) = sheared {
            let y_mean: f64 = (0..w.uy.n)
                .map(|i| w.uy.w[i] * ((w.uy.k0 + i as i64) as f64 + 0.5) * h)
                .sum();
            w.mean = rate * (y_mean + n * ly - 0.5 * ly);
        }
    }

    /// The filtered velocity of the weights' point: sum w_a u_a over each lattice.
    #[inline]
    fn filtered_of(&self, w: &mut Weights) -> Vec2 {
        let nx = self.params.nx;
        // The rows weighed into one row of the span's columns first (a loop along the row
        // that vectorises), then its dot with the column weights: 0.6 of the instructions of a
        // dot per row (callgrind).
        let sum =
            |acc: &mut [f64; MAX_NODES], field: &[f64], wx: &Span, wy: &Span, rows: &[u32]| {
                let Columns { first, len1 } = Columns::of(wx, nx);
                let n = wx.n;
                let acc = &mut acc[..n];
                acc.fill(0.0);
                let (a1, a2) = acc.split_at_mut(len1);
                for (&j, &b) in rows.iter().zip(&wy.w[..wy.n]) {
                    let row = &field[j as usize * nx..][..nx];
                    let (tail, head) = row.split_at(first);
                    for (a, u) in a1.iter_mut().zip(head) {
                        *a += b * u;
                    }
                    for (a, u) in a2.iter_mut().zip(tail) {
                        *a += b * u;
                    }
                }
                dot(&wx.w[..n], acc)
            };
        let acc = &mut w.acc;
        match self.shear_rate() {
            Some(_) => Vec2::new(
                sum(acc, &self.u_band, &w.ux, &w.uy, &w.u_rows) + w.mean,
                sum(acc, &self.v_band, &w.vx, &w.vy, &w.v_rows),
            ),
            None => Vec2::new(
                sum(acc, &self.u, &w.ux, &w.uy, &w.u_rows),
                sum(acc, &self.v, &w.vx, &w.vy, &w.v_rows),
            ),
        }
    }

    /// [`filtered_of`](Self::filtered_of) from the padded fields of the pass: each row's
    /// span in blocks of four (the rows weighed into one row of blocks, then its dot with the
    /// column weights as [`dot`] sums it), every sum in the order and with the operations of
    /// `filtered_of`, so with its bits.
    #[inline(always)]
    fn filtered_of_padded(&self, w: &mut Weights, p: &Padded) -> Vec2 {
        let nx = self.params.nx;
        let sum =
            |blocks: &mut [f64x4; ROOM / 4], field: &[f64], wx: &Span, wy: &Span, rows: &[u32]| {
                let rows = Rows {
                    field,
                    stride: p.stride,
                    first: column(wx.k0, nx),
                    wx,
                    wy,
                    rows,
                };
                // One to four blocks (W below 8h) with the block count known to the compiler.
                match wx.n.div_ceil(4) {
                    1 => rows.weigh(&mut [f64x4::ZERO; 1]),
                    2 => rows.weigh(&mut [f64x4::ZERO; 2]),
                    3 => rows.weigh(&mut [f64x4::ZERO; 3]),
                    4 => rows.weigh(&mut [f64x4::ZERO; 4]),
                    b => rows.weigh(&mut blocks[..b]),
                }
            };
        let blocks = &mut w.blocks;
        let (u, v) = (
            sum(blocks, &p.u, &w.ux, &w.uy, &w.u_rows[..w.uy.n]),
            sum(blocks, &p.v, &w.vx, &w.vy, &w.v_rows[..w.vy.n]),
        );
        // (Not reached: the padding holds the widest span.)
        let (Some(u), Some(v)) = (u, v) else {
            return self.filtered_of_cold(w);
        };
        match self.shear_rate() {
            Some(_) => Vec2::new(u + w.mean, v),
            None => Vec2::new(u, v),
        }
    }

    /// [`filtered_of`](Self::filtered_of) kept out of its callers' code.
    #[cold]
    #[inline(never)]
    fn filtered_of_cold(&self, w: &mut Weights) -> Vec2 {
        self.filtered_of(w)
    }

    /// Spread the force `f` of the weights' point onto `f_u` and `f_v` (the fluid's layout:
    /// between walls f_u has a row for each wall, which the filter never reaches), per unit
    /// area.
    #[inline]
    fn filtered_spread(&self, w: &Weights, f: Vec2, f_u: &mut [f64], f_v: &mut [f64]) {
        self.spread(w, f, f_u, f_v, false)
    }

    /// [`filtered_spread`](Self::filtered_spread), or with `one_at_a_time` its reference: every
    /// node one at a time.
    #[inline(always)]
    fn spread(&self, w: &Weights, f: Vec2, f_u: &mut [f64], f_v: &mut [f64], one_at_a_time: bool) {
        let nx = self.params.nx;
        let inv_area = 1.0 / (self.params.h * self.params.h);
        let below = usize::from(self.walls().is_some());
        let add = |out: &mut [f64], wx: &Span, wy: &Span, rows: &[u32], f: f64, shift| {
            let columns = Columns::of(wx, nx);
            let spread = Spread {
                nx,
                shift,
                columns,
                wx,
                wy,
                rows,
                f: f * inv_area,
            };
            match wx.n.div_ceil(4) {
                _ if one_at_a_time => spread.add::<0>(out),
                1 => spread.add::<1>(out),
                2 => spread.add::<2>(out),
                3 => spread.add::<3>(out),
                4 => spread.add::<4>(out),
                _ => spread.add_any(out),
            }
        };
        add(f_u, &w.ux, &w.uy, &w.u_rows, f.x, below);
        add(f_v, &w.vx, &w.vy, &w.v_rows, f.y, 0);
    }

    /// The fluid velocity at `x` filtered with `filter`.
    pub fn filtered_velocity(&self, filter: Filter, x: Vec2) -> Vec2 {
        // The scratch of one point kept per thread for the next (observers ask point by point:
        // a new one, its 6 kB cleared and its rotations made, cost 5 times the point).
        thread_local! {
            static SCRATCH: std::cell::RefCell<Option<Weights>> =
                const { std::cell::RefCell::new(None) };
        }
        let h = self.params.h;
        SCRATCH.with_borrow_mut(|slot| {
            let w = match slot {
                Some(w) if w.filter == filter && w.h == h => w,
                _ => slot.insert(Weights::new(filter, h)),
            };
            self.filter_weights(x, w);
            self.filtered_of(w)
        })
    }

    /// The fluid velocity filtered with `filter` at each of `x` into `out` (the bits of
    /// [`filtered_velocity`](Self::filtered_velocity) at each point, in one pass).
    pub fn filtered_velocities(&self, filter: Filter, x: &[Vec2], out: &mut [Vec2]) {
        let mut w = Weights::new(filter, self.params.h);
        let padded = self.padded(filter, x.len());
        for (o, x) in out.iter_mut().zip(x) {
            self.filter_weights(*x, &mut w);
            *o = self.filtered_at(&mut w, &padded);
        }
    }

    /// The fields a pass of `filter` reads, padded ([`Padded`]).
    /// None where the copy would cost more than it saves: `points` points that reach
    /// (2W/h + 1)^2 nodes each on a lattice are read from the fields as they are when they
    /// reach fewer nodes than the grid has (a lone disk on a fine grid).
    fn padded(&self, filter: Filter, points: usize) -> Option<Padded> {
        let reach = (2.0 * filter.half_width / self.params.h + 1.0).powi(2);
        if (points as f64) * reach < (self.params.nx * self.params.ny) as f64 {
            return None;
        }
        let (u, v) = match self.shear_rate() {
            Some(_) => (&self.u_band, &self.v_band),
            None => (&self.u, &self.v),
        };
        Some(Padded::of(u, v, self.params.nx, filter, self.params.h))
    }

    /// The filtered velocity of the weights' point, from the padded fields if there are.
    #[inline(always)]
    fn filtered_at(&self, w: &mut Weights, padded: &Option<Padded>) -> Vec2 {
        match padded {
            Some(p) => self.filtered_of_padded(w, p),
            None => self.filtered_of(w),
        }
    }

    /// Add the point forces `f[i]` at `x[i]` to the fluid's own point forces, spread with
    /// `filter`.
    pub fn add_filtered_forces(
        &mut self,
        filter: Filter,
        x: &[Vec2],
        f: impl Iterator<Item = Vec2>,
    ) {
        let mut w = Weights::new(filter, self.params.h);
        let (mut f_u, mut f_v) = (std::mem::take(&mut self.f_u), std::mem::take(&mut self.f_v));
        let mut banded = self.banded_forces();
        for (x, f) in x.iter().zip(f) {
            self.filter_weights(*x, &mut w);
            match &mut banded {
                Some((bu, bv)) => self.filtered_spread(&w, f, bu, bv),
                None => self.filtered_spread(&w, f, &mut f_u, &mut f_v),
            }
        }
        if let Some((bu, bv)) = banded {
            self.fold_banded_forces(&bu, &bv, &mut f_u, &mut f_v);
        }
        (self.f_u, self.f_v) = (f_u, f_v);
    }

    /// Lees-Edwards: zero forces on the banded rows (None otherwise).
    fn banded_forces(&self) -> Option<(Vec<f64>, Vec<f64>)> {
        self.shear_rate().map(|_| {
            let len = self.params.nx * (self.params.ny + 2 * self.band);
            (vec![0.0; len], vec![0.0; len])
        })
    }

    /// Lees-Edwards: the banded rows' forces onto the fluid's point-force layout (u's field
    /// rows a row on, v's from row 0).
    fn fold_banded_forces(&self, bu: &[f64], bv: &[f64], f_u: &mut [f64], f_v: &mut [f64]) {
        let (nx, ny) = (self.params.nx, self.params.ny);
        self.fold_band(bu, &mut f_u[nx..(ny + 1) * nx]);
        self.fold_band(bv, &mut f_v[..ny * nx]);
    }

    /// The drag gamma_i (u~_i - v_i) on each point into `out`, u~_i the fluid velocity filtered
    /// with `filter` at the point, and its opposite spread with the same weights onto
    /// `forces` (cleared first): [`drag`](Self::drag)'s contract with the filtered kernel.
    pub fn filtered_drag(
        &self,
        filter: Filter,
        pos: &[Vec2],
        vel: &[Vec2],
        gamma: impl Fn(usize) -> f64,
        out: &mut [Vec2],
        forces: &mut PointForces,
    ) {
        forces.zeroed_like(self);
        let mut w = Weights::new(filter, self.params.h);
        let mut banded = self.banded_forces();
        let padded = self.padded(filter, pos.len());
        for (i, (x, v)) in pos.iter().zip(vel).enumerate() {
            self.filter_weights(*x, &mut w);
            let u = self.filtered_at(&mut w, &padded);
            let drag = (u - v) * gamma(i);
            out[i] = drag;
            match &mut banded {
                Some((bu, bv)) => self.filtered_spread(&w, -drag, bu, bv),
                None => self.filtered_spread(&w, -drag, &mut forces.u, &mut forces.v),
            }
        }
        if let Some((bu, bv)) = banded {
            self.fold_banded_forces(&bu, &bv, &mut forces.u, &mut forces.v);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn moments(w: &[(u32, f64)], x0: f64, h: f64, off: f64, unwrap: i64) -> (f64, f64, f64) {
        // Node positions unwrapped near x0.
        let (mut s, mut m1, mut m2) = (0.0, 0.0, 0.0);
        for &(k, p) in w {
            let mut y = (k as f64 + off) * h;
            while y - x0 > 0.5 * unwrap as f64 * h {
                y -= unwrap as f64 * h;
            }
            while x0 - y > 0.5 * unwrap as f64 * h {
                y += unwrap as f64 * h;
            }
            s += p;
            m1 += p * (y - x0);
            m2 += p * (y - x0) * (y - x0);
        }
        (s, m1, m2)
    }

    /// The weights sum to 1 anywhere, periodic and between walls (mirrored shares included);
    /// on a periodic axis their first moment about the point is within 1.1% of W and their
    /// second the kernel's variance W^2 (1/3 - 2/pi^2) within 5% for W / h from 2 on (the
    /// module doc's figures).
    #[test]
    fn weights_sum_to_one_and_keep_the_kernels_moments() {
        let h = 1.0;
        for wh in [2.0, 3.0, 4.0] {
            let f = Filter { half_width: wh * h };
            let var = wh * wh * (1.0 / 3.0 - 2.0 / std::f64::consts::PI.powi(2));
            let mut out = vec![];
            for off in [0.0, 0.5] {
                for k in 0..40 {
                    let x = 10.0 + k as f64 / 40.0;
                    let periodic = Axis {
                        h,
                        offset: off,
                        cells: 20,
                        walls: false,
                    };
                    periodic.weights(f, x, &mut out);
                    let (s, m1, m2) = moments(&out, x, h, off, 20);
                    assert!((s - 1.0).abs() < 1e-14, "sum {s}");
                    assert!(m1.abs() < 0.011 * wh, "W/h {wh}, x {x}: first moment {m1}");
                    let m2 = m2 - m1 * m1;
                    assert!(
                        (m2 / var - 1.0).abs() < 0.05,
                        "W/h {wh}: {m2} against {var}"
                    );
                    // Between walls, near the bottom and the top.
                    let walled = Axis {
                        walls: true,
                        ..periodic
                    };
                    for y in [0.0, 0.3, 1.1, 19.7, 20.0, x] {
                        walled.weights(f, y, &mut out);
                        let s: f64 = out.iter().map(|(_, w)| w).sum();
                        assert!((s - 1.0).abs() < 1e-14);
                        // Every share on a node the fluid moves: u rows 0..n, v rows 1..n-1.
                        for &(k, _) in &out {
                            match off == 0.0 {
                                true => assert!((1..20).contains(&k), "v row {k} at {y}"),
                                false => assert!(k < 20, "u row {k} at {y}"),
                            }
                        }
                    }
                }
            }
        }
    }

    /// The two lattices' spans from one sine and cosine are the spans each computes alone, to
    /// rounding, wherever the point lies in the cell.
    #[test]
    fn a_pair_of_spans_is_two_spans() {
        let f = Filter { half_width: 2.7 };
        let axis = |offset| Axis {
            h: 1.0,
            offset,
            cells: 30,
            walls: true,
        };
        let (a, b) = (axis(0.0), axis(0.5));
        let rot = (rotation(f, 1.0), rotation(f, 0.5));
        for k in 0..200 {
            let x = 3.0 + k as f64 / 100.0;
            let (mut p, mut q) = (a.span(f, x), b.span(f, x));
            a.span_pair(b, f, rot.0, rot.1, x, &mut p, &mut q);
            for (one, alone) in [(p, a.span(f, x)), (q, b.span(f, x))] {
                assert_eq!((one.k0, one.n), (alone.k0, alone.n));
                for (u, v) in one.w[..one.n].iter().zip(&alone.w[..one.n]) {
                    assert!((u - v).abs() < 1e-14, "x {x}: {u} against {v}");
                }
            }
        }
    }

    /// The pass's fast paths (the four spans in lanes, the interpolation from the padded
    /// fields in blocks, the spreading in blocks) give the bits of the one-at-a-time code:
    /// between walls, periodic and under Lees-Edwards, for kernels of one to five blocks
    /// (W from 2h to 9.3h), points inside, at the edges and beyond the box.
    #[test]
    fn the_fast_paths_keep_the_bits_of_one_node_at_a_time() {
        use super::super::{FluidParams, ViscousScheme};
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let boundaries = [
            FluidBoundary::Walls {
                bottom: 0.0,
                top: 0.0,
            },
            FluidBoundary::Periodic,
            FluidBoundary::Sheared { rate: 0.01 },
        ];
        for boundary in boundaries {
            for (nx, ny, wh) in [
                (22, 11, 2.0),
                (23, 12, 2.6),
                (44, 22, 4.0),
                (40, 40, 7.3),
                (60, 44, 9.3),
            ] {
                let h = 40.0 / ny as f64;
                let mut ns = NavierStokes::new(FluidParams {
                    nx,
                    ny,
                    h,
                    density: 0.25,
                    viscosity: 0.01,
                    body_force: [0.0, 0.0],
                    boundary,
                    viscous: ViscousScheme::Explicit,
                });
                let filter = Filter { half_width: wh * h };
                if matches!(boundary, FluidBoundary::Sheared { .. }) {
                    ns.set_band((filter.half_width / h).ceil() as usize + 1);
                    ns.set_shift(0.37 * nx as f64 * h);
                }
                let (lx, ly) = ns.size();
                ns.set_field(|p| {
                    Vec2::new(
                        (0.3 * p.x).sin() + 0.02 * p.y,
                        if matches!(boundary, FluidBoundary::Walls { .. }) {
                            0.0
                        } else {
                            (0.2 * p.y).cos() * 0.01
                        },
                    )
                });
                let mut pos: Vec<Vec2> = (0..300)
                    .map(|_| {
                        Vec2::new(
                            (1.4 * rng.random::<f64>() - 0.2) * lx,
                            (1.4 * rng.random::<f64>() - 0.2) * ly,
                        )
                    })
                    .collect();
                pos.extend([
                    Vec2::new(0.0, 0.0),
                    Vec2::new(lx - 1e-13, ly),
                    Vec2::new(-1e-300, 0.5 * h),
                    Vec2::new(3.0 * h, ly - 1e-12),
                ]);
                let what = format!("{boundary:?}, {nx} x {ny}, W = {wh} h");
                let mut w = Weights::new(filter, h);
                let padded = ns
                    .padded(filter, usize::MAX)
                    .expect("padded for many points");
                let [ux, uy, vx, vy] = ns.filter_axes();
                for x in &pos {
                    ns.filter_weights(*x, &mut w);
                    // The spans against one at a time.
                    let mut one = w.clone();
                    let (rot, half) = (w.rot, w.half);
                    let (px, py, _) = ns.filter_position(*x);
                    ux.span_pair(vx, filter, rot, half, px, &mut one.ux, &mut one.vx);
                    vy.span_pair(uy, filter, rot, half, py, &mut one.vy, &mut one.uy);
                    for (a, b) in [
                        (&w.ux, &one.ux),
                        (&w.vx, &one.vx),
                        (&w.vy, &one.vy),
                        (&w.uy, &one.uy),
                    ] {
                        assert_eq!((a.k0, a.n), (b.k0, b.n), "{what}, {x:?}");
                        assert!(
                            a.w[..a.n]
                                .iter()
                                .zip(&b.w[..b.n])
                                .all(|(p, q)| p.to_bits() == q.to_bits()),
                            "{what}, {x:?}: spans"
                        );
                    }
                    let fast = ns.filtered_of_padded(&mut w, &padded);
                    let slow = ns.filtered_of(&mut w);
                    assert_eq!(
                        (fast.x.to_bits(), fast.y.to_bits()),
                        (slow.x.to_bits(), slow.y.to_bits()),
                        "{what}, {x:?}: {fast:?} against {slow:?}"
                    );
                    // The spreading onto forces already there.
                    let f = Vec2::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5);
                    let (len_u, len_v) = match ns.banded_forces() {
                        Some((bu, bv)) => (bu.len(), bv.len()),
                        None => {
                            let mut p = PointForces::default();
                            p.zeroed_like(&ns);
                            (p.u.len(), p.v.len())
                        }
                    };
                    let start: Vec<f64> =
                        (0..len_u.max(len_v)).map(|_| rng.random::<f64>()).collect();
                    let (mut fu, mut fv) = (start[..len_u].to_vec(), start[..len_v].to_vec());
                    ns.filtered_spread(&w, f, &mut fu, &mut fv);
                    let (mut gu, mut gv) = (start[..len_u].to_vec(), start[..len_v].to_vec());
                    ns.spread(&w, f, &mut gu, &mut gv, true);
                    let same = |a: &[f64], b: &[f64]| {
                        a.iter().zip(b).all(|(p, q)| p.to_bits() == q.to_bits())
                    };
                    assert!(same(&fu, &gu) && same(&fv, &gv), "{what}, {x:?}: spreading");
                }
            }
        }
    }

    /// The grid's resolution and the box bound the width; the self-weight falls as h / W.
    #[test]
    fn the_filter_fits_the_grid_or_says_why() {
        let f = |w| Filter { half_width: w };
        assert!(f(4.0).check(2.0, 80.0, 40.0).is_ok());
        assert!(
            f(3.9)
                .check(2.0, 80.0, 40.0)
                .unwrap_err()
                .contains("grid spacing")
        );
        assert!(
            f(21.0)
                .check(1.0, 80.0, 40.0)
                .unwrap_err()
                .contains("half the box")
        );
        assert!(f(f64::NAN).check(1.0, 80.0, 40.0).is_err());
        let (s2, s8) = (f(2.0).self_weight(1.0), f(8.0).self_weight(1.0));
        // sum w^2 -> (3/4) h / W for W >> h.
        assert!((s8 / (0.75 / 8.0) - 1.0).abs() < 0.02, "{s8}");
        assert!(s2 > s8 && s2 <= 1.0);
    }
}
