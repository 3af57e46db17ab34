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
//! LAMMPS: none (a solved fluid is not exported, `lanes lammps export` refuses it). Tests: the
//! weights' sums and moments and the checks below; momentum, the transpose and the grid
//! independence of a kicked disk in tests/coupling.rs; the channel's budget in tests/fluid.rs.

use super::{FluidBoundary, NavierStokes, PointForces, dot};
use crate::boundary::Vec2;
use serde::{Deserialize, Serialize};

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

/// A point's weights along one axis: the nodes k0, k0 + 1, ... (unwrapped, unmirrored) and
/// their normalised weights.
#[derive(Debug, Clone, Copy)]
pub struct Span {
    pub k0: i64,
    pub n: usize,
    pub w: [f64; MAX_NODES],
}

impl Axis {
    /// The weights of a point at `x` along this axis: phi at the nodes within W, normalised.
    /// The cosines by rotation from the first node's (one sin_cos a point and axis: the
    /// recurrence's rounding over at most 65 nodes is some 1e-15, against 36% of the
    /// coupling's instructions for a cosine per node, callgrind of the paper's channel).
    pub fn span(self, filter: Filter, x: f64) -> Span {
        let mut out = Span {
            k0: 0,
            n: 0,
            w: [0.0; MAX_NODES],
        };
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

    /// The spans of one point on the two lattices of an axis, `self` at offset 0 and `half` at
    /// offset 1/2, with one sine and cosine: the first node of `half` lies a half spacing
    /// above or below the first of `self`, so its angle is that one's rotated by
    /// +- pi h / (2 W) (`half_rot`). (A sin_cos per span was a fifth of the coupling's
    /// instructions.)
    #[inline]
    #[allow(clippy::too_many_arguments)]
    fn span_pair(
        self,
        half: Axis,
        filter: Filter,
        rot: (f64, f64),
        (hs, hc): (f64, f64),
        x: f64,
        out: &mut Span,
        out_half: &mut Span,
    ) {
        let first = self.first(filter, x);
        let (s, c) = self.first_angle(filter, first);
        self.span_from(filter, rot, first, (s, c), out);
        let first_half = half.first(filter, x);
        // lo_half is lo or lo - 1: the angle theta h (lo_half - g + 1/2) = the first's +- theta h / 2.
        let hs = if first_half.1 == first.1 { hs } else { -hs };
        half.span_from(
            filter,
            rot,
            first_half,
            (s * hc + c * hs, c * hc - s * hs),
            out_half,
        );
    }

    /// The span from the point's (g, lo) and the first node's sine and cosine of pi d / W.
    #[inline(always)]
    fn span_from(
        self,
        filter: Filter,
        (sa, ca): (f64, f64),
        (g, lo): (f64, f64),
        (s, c): (f64, f64),
        out: &mut Span,
    ) {
        let (h, w) = (self.h, filter.half_width);
        // Within MAX_NODES also for a NaN or an infinite position (the weights are then NaN,
        // the nodes valid).
        let n = ((g + w / h).floor() - lo + 1.0).clamp(0.0, MAX_NODES as f64);
        let n = if n.is_nan() { 1 } else { n as usize };
        out.k0 = if lo.is_finite() { lo as i64 } else { 0 };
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
            return k.rem_euclid(n) as usize;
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
    /// cleared before).
    acc: [f64; MAX_NODES],
}

impl Weights {
    /// The weights' scratch for `filter` on a grid of spacing `h`.
    fn new(filter: Filter, h: f64) -> Weights {
        let span = Span {
            k0: 0,
            n: 0,
            w: [0.0; MAX_NODES],
        };
        Weights {
            filter,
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
        }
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
        let first = span.k0.rem_euclid(nx as i64) as usize;
        Columns {
            first,
            len1: span.n.min(nx - first),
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

    /// A point's weights with `w`'s filter into `w`.
    #[inline]
    ///
    /// Under Lees-Edwards the point is first taken to its image in the box (x - n s, y - n L_y,
    /// [`super::lees_edwards_image`]), its y nodes lie on the banded rows (row k at k + band,
    /// clamped into them: a point not finite gets valid nodes, NaN weights), and the filtered
    /// mean shear is rate (sum_k w_k y_k + n L_y - L_y / 2) over u's y weights.
    fn filter_weights(&self, x: Vec2, w: &mut Weights) {
        let [ux, uy, vx, vy] = self.filter_axes();
        // Positions as the bilinear coupling takes them: x wrapped into the period, y into the
        // box (between the walls: clamped to them; Lees-Edwards: the image's).
        let (lx, ly) = self.size();
        let sheared = self.shear_rate();
        let (x, n) = match sheared {
            Some(_) => super::lees_edwards_image(x, self.offset(), ly),
            None => (x, 0.0),
        };
        let px = x.x.rem_euclid(lx).min(lx);
        let py = match (self.walls(), sheared) {
            (Some(_), _) => x.y.clamp(0.0, ly),
            (None, Some(_)) => x.y,
            (None, None) => x.y.rem_euclid(ly).min(ly),
        };
        let h = self.params.h;
        let (filter, rot, half) = (w.filter, w.rot, w.half);
        ux.span_pair(vx, filter, rot, half, px, &mut w.ux, &mut w.vx);
        vy.span_pair(uy, filter, rot, half, py, &mut w.vy, &mut w.uy);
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

    /// Spread the force `f` of the weights' point onto `f_u` and `f_v` (the fluid's layout:
    /// between walls f_u has a row for each wall, which the filter never reaches), per unit
    /// area.
    #[inline]
    fn filtered_spread(&self, w: &Weights, f: Vec2, f_u: &mut [f64], f_v: &mut [f64]) {
        let nx = self.params.nx;
        let inv_area = 1.0 / (self.params.h * self.params.h);
        let below = usize::from(self.walls().is_some());
        let add = |out: &mut [f64], wx: &Span, wy: &Span, rows: &[u32], f: f64, shift| {
            let Columns { first, len1 } = Columns::of(wx, nx);
            let (w1, w2) = wx.w[..wx.n].split_at(len1);
            for (&j, &b) in rows.iter().zip(&wy.w[..wy.n]) {
                let row = &mut out[(j as usize + shift) * nx..][..nx];
                let fb = f * inv_area * b;
                let (tail, head) = row.split_at_mut(first);
                for (a, o) in w1.iter().zip(head) {
                    *o += a * fb;
                }
                for (a, o) in w2.iter().zip(tail) {
                    *o += a * fb;
                }
            }
        };
        add(f_u, &w.ux, &w.uy, &w.u_rows, f.x, below);
        add(f_v, &w.vx, &w.vy, &w.v_rows, f.y, 0);
    }

    /// The fluid velocity at `x` filtered with `filter`.
    pub fn filtered_velocity(&self, filter: Filter, x: Vec2) -> Vec2 {
        let mut w = Weights::new(filter, self.params.h);
        self.filter_weights(x, &mut w);
        self.filtered_of(&mut w)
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
        for (i, (x, v)) in pos.iter().zip(vel).enumerate() {
            self.filter_weights(*x, &mut w);
            let u = self.filtered_of(&mut w);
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
