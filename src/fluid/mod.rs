//! A finite-difference Navier-Stokes fluid for two-way coupling with the disks (the paper's
//! verification run, after Kalthoff and Schwarzer 1995): 2D incompressible flow,
//! rho (du/dt + (u.grad) u) = -grad p + eta lap u + f, div u = 0, on a staggered (MAC) grid of
//! square cells of side h, periodic in x; in y periodic, or between walls at y = 0 and y = L_y
//! moving along x with given velocities (no slip; at rest for a channel driven by a body force).
//!
//! Discretisation (second order in space and time):
//! - u on the x faces (i h, (j + 1/2) h), v on the y faces ((i + 1/2) h, j h), p at the centres;
//!   divergence, gradient and Laplacian the usual central differences; at a wall the tangential
//!   velocity enters by quadratic extrapolation to the ghost row (exact for a parabola: the
//!   steady channel is the analytic profile to rounding), v = 0 on the wall's faces.
//! - advection in conservative form (Harlow and Welch), which conserves momentum exactly in a
//!   periodic box, by Adams-Bashforth 2 (Euler for the first step); the viscosity by
//!   Crank-Nicolson or, explicit, by Adams-Bashforth 2 with the advection ([`ViscousScheme`]);
//!   the pressure by an incremental projection (Brown, Cortez and Minion 2001). Crank-Nicolson:
//!   (u* - u^n)/dt = -(3/2 N^n - 1/2 N^(n-1)) - grad p^(n-1/2) + nu/2 lap (u* + u^n) + f/rho,
//!   lap phi = div u* / dt, u^(n+1) = u* - dt grad phi, p^(n+1/2) = p^(n-1/2) + phi - nu dt/2 lap phi;
//!   explicit: N = (u.grad) u - nu lap u in the Adams-Bashforth terms, no lap (u* + u^n) (so no
//!   Helmholtz solve: the pressure's Poisson equation is the step's only solve) and
//!   p^(n+1/2) = p^(n-1/2) + phi.
//! - every linear solve direct and exact to rounding ([`spectral`]: FFT in x, tridiagonal in y),
//!   so the projected field is divergence-free to rounding after every step.
//!
//! Stability: the advection is explicit, |u| dt / h <= 0.5 ([`NavierStokes::cfl`]); the
//! viscosity, Crank-Nicolson, has no limit, explicit nu dt / h^2 <= [`EXPLICIT_LIMIT`]; a
//! point force is explicit, its relaxation of the cell it acts on, dt gamma / (rho h^2), must
//! stay <= 0.5 (checked by the coupling's builder). With gamma = 6 pi eta r this last gives
//! nu dt / h^2 <= 0.5 / (6 pi r): below the explicit limit for every disk of radius above
//! 0.27 (lanes' radii are >= 1), so a coupled run can always take the explicit scheme.
//!
//! Coupling (see `crate::flow::navier_stokes`): a disk at x feels the drag toward u(x), u
//! interpolated bilinearly from the staggered components ([`NavierStokes::velocity_at`]);
//! the opposite force enters the fluid as a point force spread with the same weights (the
//! transpose, [`NavierStokes::add_point_force`]), so that in a periodic box the momentum of the
//! disks and the fluid is conserved to rounding.

pub mod filter;
pub mod selfinduced;
pub mod shear;
pub mod spectral;

use crate::boundary::Vec2;
use serde::{Deserialize, Serialize};
use shear::{Ghosts, RowShift};
use spectral::{Rows, Spectral};

/// The interpolation (and spreading) stencil of one point: four u nodes and four v nodes with
/// their bilinear weights. Between walls the u nodes index the rows of u with a row of the
/// wall's velocity below and above ([`NavierStokes::u_nodes`]), the v nodes the rows of v
/// (whose first and last lie on the walls); periodic, the fields' own rows.
///
/// Each of the two is the node (i0, r0) below and left of the point, the offsets of its right
/// and upper neighbours (periodic wraps included, two's complement) and the four weights
/// (1 - tx)(1 - ty), tx (1 - ty), (1 - tx) ty and tx ty of the point's fractions (tx, ty).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Stencil {
    /// u: [node, right offset, up offset].
    pub u: [u32; 3],
    /// v: [node, right offset, up offset].
    pub v: [u32; 3],
    /// u's weights.
    pub wu: [f64; 4],
    /// v's weights.
    pub wv: [f64; 4],
}

impl Stencil {
    /// The four nodes of one component.
    #[inline(always)]
    fn nodes([k0, dx, dy]: [u32; 3]) -> [usize; 4] {
        let k1 = k0.wrapping_add(dx);
        [k0, k1, k0.wrapping_add(dy), k1.wrapping_add(dy)].map(|k| k as usize)
    }

    /// The four weights of the fractions (tx, ty).
    #[inline(always)]
    fn weights(tx: f64, ty: f64) -> [f64; 4] {
        [
            (1.0 - tx) * (1.0 - ty),
            tx * (1.0 - ty),
            (1.0 - tx) * ty,
            tx * ty,
        ]
    }

    /// The interpolation of a component's nodes, read by `at`, with their weights.
    #[inline(always)]
    fn interpolate(nodes: [usize; 4], weights: [f64; 4], at: impl Fn(usize) -> f64) -> f64 {
        let mut a = 0.0;
        for (k, w) in nodes.into_iter().zip(weights) {
            a += w * at(k);
        }
        a
    }

    /// Add the force `f` at a point as forces per unit area (`inv_area` = 1 / h^2) with the
    /// interpolation's nodes and weights of u (`u`) and v (`v`): `add_u(k, x)` adds x to u
    /// node k, `add_v` to v's.
    #[inline(always)]
    fn spread(
        f: Vec2,
        inv_area: f64,
        u: ([usize; 4], [f64; 4]),
        v: ([usize; 4], [f64; 4]),
        mut add_u: impl FnMut(usize, f64),
        mut add_v: impl FnMut(usize, f64),
    ) {
        let (fx, fy) = (f.x * inv_area, f.y * inv_area);
        for (k, w) in u.0.into_iter().zip(u.1) {
            add_u(k, w * fx);
        }
        for (k, w) in v.0.into_iter().zip(v.1) {
            add_v(k, w * fy);
        }
    }
}

/// The stencils of a batch of points, four points to a block and lane by lane within it (the
/// scratch of [`NavierStokes::drag`]): the placing of four points in f64x4 lanes writes a block
/// at once, the passes that read them need no bounds checks.
#[derive(Debug, Clone, Default)]
pub struct Stencils {
    blocks: Vec<Four>,
    len: usize,
}

/// The stencils of four points: for each its four u nodes and four v nodes (indices into the
/// node arrays, in the order of [`Stencil`]'s weights) and their eight weights, by lane.
#[derive(Debug, Clone, Copy, Default)]
struct Four {
    /// u's four nodes, then v's.
    nodes: [[u32; 4]; 8],
    /// u's four weights, then v's.
    weights: [[f64; 4]; 8],
}

impl Four {
    /// Lane `l`'s u nodes, u weights, v nodes and v weights.
    #[inline(always)]
    fn get(&self, l: usize) -> ([usize; 4], [f64; 4], [usize; 4], [f64; 4]) {
        let l = l & 3;
        let k = |c: usize| std::array::from_fn(|m| self.nodes[4 * c + m][l] as usize);
        let w = |c: usize| std::array::from_fn(|m| self.weights[4 * c + m][l]);
        (k(0), w(0), k(1), w(1))
    }
}

impl Stencils {
    fn resize(&mut self, n: usize) {
        self.blocks.resize(n.div_ceil(4), Four::default());
        self.len = n;
    }

    /// Point `i`'s stencil.
    fn set(&mut self, i: usize, s: &Stencil) {
        let (b, l) = (&mut self.blocks[i / 4], i % 4);
        let nodes = Stencil::nodes(s.u).into_iter().chain(Stencil::nodes(s.v));
        for (a, k) in b.nodes.iter_mut().zip(nodes) {
            a[l] = k as u32;
        }
        for (a, w) in b.weights.iter_mut().zip(s.wu.into_iter().chain(s.wv)) {
            a[l] = w;
        }
    }

    /// `f(i, stencil)` for each point i in order, the stencil as its u nodes, u weights, v
    /// nodes and v weights (whole blocks four lanes at a time, unrolled: an iterator over the
    /// points cost the passes of `NavierStokes::drag` a fifth more instructions).
    #[inline(always)]
    fn for_each(&self, f: impl FnMut(usize, ([usize; 4], [f64; 4], [usize; 4], [f64; 4]))) {
        self.for_each_from(0, f);
    }

    /// [`for_each`](Self::for_each) from point `start` (a multiple of 4) on.
    #[inline(always)]
    fn for_each_from(
        &self,
        start: usize,
        mut f: impl FnMut(usize, ([usize; 4], [f64; 4], [usize; 4], [f64; 4])),
    ) {
        let full = self.len / 4;
        for (b, four) in self.blocks[..full].iter().enumerate().skip(start / 4) {
            for l in 0..4 {
                f(4 * b + l, four.get(l));
            }
        }
        if let Some(four) = self.blocks.get(full) {
            for l in 0..self.len % 4 {
                f(4 * full + l, four.get(l));
            }
        }
    }
}

/// The x components of four vectors.
#[inline(always)]
fn v4_x(v: &[Vec2]) -> [f64; 4] {
    std::array::from_fn(|l| v[l].x)
}

/// The y components of four vectors.
#[inline(always)]
fn v4_y(v: &[Vec2]) -> [f64; 4] {
    std::array::from_fn(|l| v[l].y)
}

/// Where a point lies on the grid: the numbers of [`NavierStokes::stencil`], by value (a loop
/// keeps them in registers).
#[derive(Debug, Clone, Copy)]
struct Locator {
    inv_h: f64,
    nx: i32,
    ny: i32,
    walls: bool,
    /// Lees-Edwards: the offset s of the image above (in [0, L_x)) and L_y; None otherwise.
    sheared: Option<(f64, f64)>,
}

/// How [`Locator::place`] brings a point's cell within a period each way of the grid's.
mod reach {
    /// The caller checked that it lies there ([`Locator::all_near`](super::Locator::all_near)).
    pub const KNOWN: u8 = 0;
    /// Clamped there, and flagged when it was not (the stencil is then wrong).
    pub const CLAMP: u8 = 1;
    /// Wrapped there by a division.
    pub const WRAP: u8 = 2;
}

impl Locator {
    /// The stencil of a point. Points lie within a period of the box in x (the disks are
    /// wrapped at the list's builds; one farther off is wrapped here), between the walls in y.
    #[inline(always)]
    fn stencil(self, x: Vec2) -> Stencil {
        if let Some((shift, ly)) = self.sheared {
            return self.place_sheared(x, shift, ly);
        }
        let near = if self.walls {
            self.place::<true, { reach::CLAMP }>(x)
        } else {
            self.place::<false, { reach::CLAMP }>(x)
        };
        match (near, self.walls) {
            ((s, false), _) => s,
            (_, true) => self.place::<true, { reach::WRAP }>(x).0,
            (_, false) => self.place::<false, { reach::WRAP }>(x).0,
        }
    }

    /// Whether every point's cell lies within a period each way of the grid's (in x, and in y
    /// when periodic): then [`place`](Self::place) needs neither clamp nor flag. A NaN is not
    /// near.
    fn all_near(self, pos: &[Vec2]) -> bool {
        let (nx, ny) = (f64::from(self.nx), f64::from(self.ny));
        // floor(g) >= -n and < 2 n exactly when g >= -n and g < 2 n (n an integer).
        let near = |g: f64, n: f64| (g >= -n) & (g < 2.0 * n);
        pos.iter().fold(true, |all, x| {
            let (gx, gy) = (x.x * self.inv_h, x.y * self.inv_h);
            all & near(gx, nx) & (self.walls | near(gy, ny))
        })
    }

    /// The stencils of the points into `out`. One pass checks that every point lies within a
    /// period of the box; then the points are placed without clamps or flags, between walls
    /// four at a time in f64x4 lanes ([`place4`](Self::place4)); else each point with its own
    /// check.
    fn stencils(self, pos: &[Vec2], out: &mut Stencils) {
        out.resize(pos.len());
        if let Some((shift, ly)) = self.sheared {
            for (i, x) in pos.iter().enumerate() {
                out.set(i, &self.place_sheared(*x, shift, ly));
            }
            return;
        }
        let near = self.all_near(pos);
        let mut done = 0;
        if near && self.walls {
            for (b, x) in out.blocks.iter_mut().zip(pos.chunks_exact(4)) {
                *b = self.place4(x);
            }
            done = pos.len() / 4 * 4;
        }
        for (i, x) in pos.iter().enumerate().skip(done) {
            let s = match (near, self.walls) {
                (true, true) => self.place::<true, { reach::KNOWN }>(*x).0,
                (true, false) => self.place::<false, { reach::KNOWN }>(*x).0,
                (false, _) => self.stencil(*x),
            };
            out.set(i, &s);
        }
    }

    /// [`place`](Self::place) four points between walls, all known to lie within a period, in
    /// f64x4 lanes: each lane's arithmetic is the scalar's, the
    /// same bits (the cell indices are exact small integers in the lanes; a clamp and a min
    /// written as selects keep the scalar's signed zeros). The stencils of the paper's
    /// channel: 110 instructions a disk in the scalar loop, 45 so (cachegrind).
    #[inline(always)]
    fn place4(self, x: &[Vec2]) -> Four {
        use wide::f64x4 as F;
        let Locator { inv_h, nx, ny, .. } = self;
        let (nxf, nyf) = (F::splat(f64::from(nx)), F::splat(f64::from(ny)));
        let (zero, one, half) = (F::splat(0.0), F::splat(1.0), F::splat(0.5));
        let lanes = |f: fn(&Vec2) -> f64| F::from([f(&x[0]), f(&x[1]), f(&x[2]), f(&x[3])]);
        // Into the grid: one wrap each way; the next column, wrapped.
        let wrap = |i: F| i + i.simd_lt(zero).select(nxf, zero) - i.simd_ge(nxf).select(nxf, zero);
        let next = |i: F| (i + one).simd_ge(nxf).select(zero, i + one);
        // The half-cell shift ([`place`]): t - 1/2 with the sign of t - 1/2 is t + -(1/2).
        let shift = |i: F, t: F| {
            (
                t.simd_ge(half).select(i, i - one),
                t - half.copysign(t - half),
            )
        };
        let weights = |tx: F, ty: F| {
            let (ox, oy) = (one - tx, one - ty);
            [ox * oy, tx * oy, ox * ty, tx * ty]
        };
        // x: the u nodes at i h, the v nodes at (i + 1/2) h.
        let gx = lanes(|p| p.x) * F::splat(inv_h);
        let fx = gx.floor();
        let tu = gx - fx;
        let iu = wrap(fx);
        let (iv, tv) = shift(iu, tu);
        let iv = wrap(iv);
        // y between the walls: as [`place`]'s, f64::clamp and f64::min as selects.
        let gy = lanes(|p| p.y) * F::splat(inv_h);
        let fy = gy
            .simd_lt(zero)
            .select(zero, gy.simd_gt(nyf).select(nyf, gy));
        let last = nyf - one;
        let jvf = fy.floor();
        let jv = jvf.simd_gt(last).select(last, jvf);
        let t = fy - jv;
        let (ju, tu_y) = shift(jv + one, t);
        let top_edge = nyf - half;
        let (bottom, top) = (fy.simd_lt(half), fy.simd_gt(top_edge));
        let ju = bottom.select(zero, top.select(nyf, ju));
        let two = F::splat(2.0);
        let tu_y = bottom.select(two * fy, top.select(two * (fy - top_edge), tu_y));
        // The lower-left and lower-right nodes of u and of v; the upper ones a row (nx) on.
        let corner = [
            ju * nxf + iu,
            ju * nxf + next(iu),
            jv * nxf + iv,
            jv * nxf + next(iv),
        ];
        // The indices to integers: an exact integer k in [0, 2^52) plus 2^52 has k in its low
        // bits (a float-to-int cast per lane, saturating, took a fifth of the loop).
        let magic = F::splat(4_503_599_627_370_496.0);
        // (Arrays written out: `[T; N]::map` here was not always inlined.)
        let int = |k: F| {
            let b = (k + magic).to_bits().to_array();
            [b[0] as u32, b[1] as u32, b[2] as u32, b[3] as u32]
        };
        let [u0, u1, v0, v1] = [
            int(corner[0]),
            int(corner[1]),
            int(corner[2]),
            int(corner[3]),
        ];
        let nx = nx as u32;
        let up = |k: [u32; 4]| [k[0] + nx, k[1] + nx, k[2] + nx, k[3] + nx];
        let [wu, wv] = [weights(tu, tu_y), weights(tv, t)];
        let w = [wu[0], wu[1], wu[2], wu[3], wv[0], wv[1], wv[2], wv[3]];
        Four {
            nodes: [u0, u1, up(u0), up(u1), v0, v1, up(v0), up(v1)],
            weights: [
                w[0].to_array(),
                w[1].to_array(),
                w[2].to_array(),
                w[3].to_array(),
                w[4].to_array(),
                w[5].to_array(),
                w[6].to_array(),
                w[7].to_array(),
            ],
        }
    }

    /// The stencil of a point in a Lees-Edwards box (offset `shift`, height `ly`): the point is
    /// first taken to its image in the box, (x - n s, y - n L_y) with n = floor(y / L_y) (the
    /// peculiar field is the same there), then placed on the node rows with the rows beyond the
    /// box ([`NavierStokes::u_nodes`]: u's rows at (j - 1/2) h for j in 0..=ny + 1; v's at j h
    /// for j in 0..=ny). A point that is not finite is placed at the origin (the run's health
    /// check stops on it): every node lies in the arrays.
    fn place_sheared(self, x: Vec2, shift: f64, ly: f64) -> Stencil {
        let Locator { inv_h, nx, ny, .. } = self;
        let x = match x.x.is_finite() && x.y.is_finite() {
            true => lees_edwards_image(x, shift, ly).0,
            false => Vec2::zeros(),
        };
        let (mut s, _) = self.place::<false, { reach::WRAP }>(Vec2::new(x.x, 0.5 / inv_h));
        let gy = x.y * inv_h;
        // v: the row below (0..ny - 1) and the next (up to the row beyond, ny).
        let jv = (gy.floor().max(0.0) as i32).min(ny - 1);
        let tv = (gy - f64::from(jv)).clamp(0.0, 1.0);
        // u: node row r at (r - 1/2) h.
        let gu = gy + 0.5;
        let ju = (gu.floor().max(0.0) as i32).min(ny);
        let tu = (gu - f64::from(ju)).clamp(0.0, 1.0);
        let wx = |w: [f64; 4]| (w[0] + w[2], w[1] + w[3]);
        let ((u0, u1), (v0, v1)) = (wx(s.wu), wx(s.wv));
        let (iu, iv) = (s.u[0] % nx as u32, s.v[0] % nx as u32);
        s.u = [ju as u32 * nx as u32 + iu, s.u[1], nx as u32];
        s.v = [jv as u32 * nx as u32 + iv, s.v[1], nx as u32];
        s.wu = [u0 * (1.0 - tu), u1 * (1.0 - tu), u0 * tu, u1 * tu];
        s.wv = [v0 * (1.0 - tv), v1 * (1.0 - tv), v0 * tv, v1 * tv];
        s
    }

    /// The stencil of a point between walls (`WALLS`) or in a periodic box, and whether its
    /// cell lay beyond a period of the box (`REACH`: known not to, clamped and flagged, or
    /// wrapped into the grid by a division; clamped, the stencil lies in the arrays but is
    /// wrong). The u and v nodes are half a cell apart in each direction, so one floor per
    /// direction serves both.
    ///
    /// Which side of a node a disk lies on is a coin toss: every such choice is a select, not
    /// a branch, which mispredicted half the time cost more than the rest of the stencil (perf
    /// of the paper's channel, docs/navier-stokes.md#performance).
    #[inline(always)]
    fn place<const WALLS: bool, const REACH: u8>(self, x: Vec2) -> (Stencil, bool) {
        let Locator { inv_h, nx, ny, .. } = self;
        let nyf = ny as f64;
        use std::hint::select_unpredictable as pick;
        let mut far = false;
        // A cell index within a period each way of the grid's.
        let mut within = |i: i32, n: i32| match REACH {
            reach::WRAP => i.rem_euclid(n),
            reach::CLAMP => {
                far |= i < -n || i >= 2 * n;
                i.max(-n).min(2 * n - 1)
            }
            _ => i,
        };
        // Into the grid: one wrap each way.
        let wrap = |i: i32, n: i32| i + pick(i < 0, n, 0) - pick(i >= n, n, 0);
        // The offset to the next node, with the wrap at the last.
        let next = |i: i32, n: i32, step: i32| pick(i + 1 == n, (1 - n) * step, step);
        // The node below a point on the grid shifted by half a cell, and the fraction there,
        // from the node i below it on the unshifted grid and the fraction t: (i, t - 1/2) for
        // t >= 1/2, else (i - 1, t + 1/2). The -+1/2 is 1/2 with the sign of 1/2 - t (t - 1/2
        // is +0 at t = 1/2): a select of two floats becomes a branch on x86.
        let half = |i: i32, t: f64| (pick(t >= 0.5, i, i - 1), t + -(0.5f64).copysign(t - 0.5));
        // A select of two floats by their bits (a cmov, not a branch).
        let pick_f = |c: bool, a: f64, b: f64| f64::from_bits(pick(c, a.to_bits(), b.to_bits()));
        // x: the u nodes at i h, the v nodes at (i + 1/2) h.
        let gx = x.x * inv_h;
        let fx = gx.floor();
        let tu = gx - fx;
        let iu = wrap(within(fx as i32, nx), nx);
        let (iv, tv) = half(iu, tu);
        let iv = wrap(iv, nx);
        let gy = x.y * inv_h;
        // y: (lower row, its offset to the upper, fraction) of u (at (j + 1/2) h) and of v
        // (at j h).
        let ((ju, su, ty_u), (jv, sv, ty_v)) = if WALLS {
            // v rows 0..=ny (the walls' at 0 and ny); u node rows: the bottom wall's (0, at
            // y = 0), the field's rows j + 1 at (j + 1/2) h, the top wall's (ny + 1, at L).
            let fy = gy.clamp(0.0, nyf);
            let jvf = fy.floor().min(nyf - 1.0);
            let t = fy - jvf;
            let jv = jvf as i32;
            let (ju, tu_y) = half(jv + 1, t);
            // Within half a cell of a wall, u between the wall's node and the first row's.
            let (bottom, top) = (fy < 0.5, fy > nyf - 0.5);
            let ju = pick(bottom, 0, pick(top, ny, ju));
            let tu_y = pick_f(
                bottom,
                2.0 * fy,
                pick_f(top, 2.0 * (fy - (nyf - 0.5)), tu_y),
            );
            ((ju, nx, tu_y), (jv, nx, t))
        } else {
            let fy = gy.floor();
            let t = gy - fy;
            let jv = wrap(within(fy as i32, ny), ny);
            let (ju, tu_y) = half(jv, t);
            let ju = wrap(ju, ny);
            ((ju, next(ju, ny, nx), tu_y), (jv, next(jv, ny, nx), t))
        };
        let k = |r: i32, i: i32, up: i32| [(r * nx + i) as u32, next(i, nx, 1) as u32, up as u32];
        let s = Stencil {
            u: k(ju, iu, su),
            v: k(jv, iv, sv),
            wu: Stencil::weights(tu, ty_u),
            wv: Stencil::weights(tv, ty_v),
        };
        (s, far)
    }
}

/// Point forces per unit area at the u nodes (between walls with a row for each wall, whose
/// share goes to the wall) and at the v nodes, as the fluid holds them.
#[derive(Debug, Clone, Default)]
pub struct PointForces {
    pub u: Vec<f64>,
    pub v: Vec<f64>,
    /// The stencils they were spread with (scratch of [`NavierStokes::drag`]).
    stencils: Stencils,
    /// The disks' self-induced velocities (scratch of [`NavierStokes::drag`]).
    self_velocity: Vec<Vec2>,
}

impl PointForces {
    /// Zero forces in the layout of `ns`'s point-force arrays.
    pub fn zeroed_like(&mut self, ns: &NavierStokes) {
        for (f, len) in [(&mut self.u, ns.f_u.len()), (&mut self.v, ns.f_v.len())] {
            f.clear();
            f.resize(len, 0.0);
        }
    }
}

/// sum a_i b_i, in four partial sums (so that the loop vectorises): (l0 + l1) + (l2 + l3),
/// then the remainder's terms past the last whole four (none added when there are none).
#[inline(always)]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut lanes = [0.0; 4];
    let (a4, b4) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (a4.remainder(), b4.remainder());
    for (a, b) in a4.zip(b4) {
        for l in 0..4 {
            lanes[l] += a[l] * b[l];
        }
    }
    let whole = (lanes[0] + lanes[1]) + (lanes[2] + lanes[3]);
    if ra.is_empty() {
        return whole;
    }
    let mut rest = 0.0;
    for (a, b) in ra.iter().zip(rb) {
        rest += a * b;
    }
    whole + rest
}

/// Add the walls' rows of a wall-bounded grid's point forces (u: rows 0 and ny + 1, v: rows 0
/// and ny) to the interior row next to them, and clear them.
fn fold_wall_rows(nx: usize, ny: usize, f_u: &mut [f64], f_v: &mut [f64]) {
    let fold = |f: &mut [f64], wall: usize, inner: usize| {
        for i in 0..nx {
            let x = std::mem::take(&mut f[wall * nx + i]);
            f[inner * nx + i] += x;
        }
    };
    fold(f_u, 0, 1);
    fold(f_u, ny + 1, ny);
    fold(f_v, 0, 1);
    fold(f_v, ny, ny - 1);
}

/// Run `f(i - 1, i, i + 1)` for i in 0..n (n >= 3) with the neighbours wrapped periodically:
/// the two ends apart, so that the loop between them has no wrap to test and vectorises (each
/// cell's arithmetic unchanged; with the Thomas sweeps over all wavenumbers at once, the
/// solver alone took 75 instead of 89 us a step on 80 x 40 cells, docs/navier-stokes.md).
#[inline(always)]
fn periodic_row(n: usize, mut f: impl FnMut(usize, usize, usize)) {
    f(n - 1, 0, 1);
    for i in 1..n - 1 {
        f(i - 1, i, i + 1);
    }
    f(n - 2, n - 1, 0);
}

/// A point's image in a Lees-Edwards box of height `ly` whose image above is offset by
/// `shift`: (x - n shift, y - n ly) with n = floor(y / ly) (0 when that is not finite), and n.
#[inline]
fn lees_edwards_image(x: Vec2, shift: f64, ly: f64) -> (Vec2, f64) {
    let n = (x.y / ly).floor();
    let n = if n.is_finite() { n } else { 0.0 };
    (Vec2::new(x.x - n * shift, x.y - n * ly), n)
}

/// The rows below and above row `j` of a field of `rows` rows: rows `below` and `above`, or
/// at the first and last row the rows beyond the box when `edges` gives them (Lees-Edwards).
#[inline(always)]
fn edge_rows<'a>(
    field: &'a [f64],
    nx: usize,
    rows: usize,
    j: usize,
    below: usize,
    above: usize,
    edges: Option<(&'a [f64], &'a [f64])>,
) -> (&'a [f64], &'a [f64]) {
    let (mut b, mut a) = (&field[below * nx..][..nx], &field[above * nx..][..nx]);
    if let Some((eb, ea)) = edges {
        if j == 0 {
            b = eb;
        }
        if j + 1 == rows {
            a = ea;
        }
    }
    (b, a)
}

/// The fluid's boundary in y.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum FluidBoundary {
    /// Periodic in y (a doubly periodic box).
    Periodic,
    /// Walls at y = 0 and y = L_y moving along x with velocities `bottom` and `top`.
    Walls { bottom: f64, top: f64 },
    /// Lees-Edwards: shear-periodic in y with shear rate `rate` (the image above moves with
    /// rate L_y; [`shear`]); the fields hold the peculiar velocity u - rate (y - L_y/2) e_x.
    Sheared { rate: f64 },
}

/// The fluid's grid and physical parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FluidParams {
    /// Cells along x and y.
    pub nx: usize,
    pub ny: usize,
    /// Cell side.
    pub h: f64,
    /// Mass per unit area.
    pub density: f64,
    /// Dynamic viscosity eta.
    pub viscosity: f64,
    /// Force per unit area on the fluid (a channel's driving pressure gradient).
    pub body_force: [f64; 2],
    pub boundary: FluidBoundary,
    /// The viscous term's time stepping (Crank-Nicolson in a checkpoint without it).
    #[serde(default)]
    pub viscous: ViscousScheme,
}

/// How the viscous term advances in time; both second order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ViscousScheme {
    /// Crank-Nicolson: implicit, no time-step limit, a Helmholtz solve for u and one for v
    /// every step.
    #[default]
    CrankNicolson,
    /// Adams-Bashforth 2 with the advection: explicit, stable for nu dt / h^2 <=
    /// [`EXPLICIT_LIMIT`]; the pressure's is the step's only solve.
    Explicit,
}

impl ViscousScheme {
    /// The name in configs (`fluid.viscous_scheme`).
    pub fn name(self) -> &'static str {
        match self {
            ViscousScheme::CrankNicolson => "crank_nicolson",
            ViscousScheme::Explicit => "explicit",
        }
    }
}

/// The explicit viscosity's limit on nu dt / h^2. Adams-Bashforth 2 is stable for real
/// eigenvalues lambda dt in [-1, 0]; the discrete Laplacian's most negative eigenvalue is
/// -8 nu / h^2 periodic and -8.92 nu / h^2 between walls (x: -4; y: -4.92 for 3 rows with the
/// quadratic extrapolation to the wall, -4.62 for many), so nu dt / h^2 <= 0.112; 0.1 leaves a
/// margin. With the advection added (|u| dt / h <= 0.5) the largest amplification of a Fourier
/// mode is within 8% of Crank-Nicolson's up to this limit (docs/navier-stokes.md).
pub const EXPLICIT_LIMIT: f64 = 0.1;

/// Memory a grid cell of a solved fluid takes at most, for the estimate made before a grid is
/// allocated: peak resident memory grew by 660-800 B per cell between grids of 12 800,
/// 51 200 and 204 800 cells (the NS channel at `fluid.grid_spacing` 0.5, 0.25, 0.125, with
/// checkpoints: the fields, the Adams-Bashforth history, the solvers' buffers, the work
/// arrays and the checkpoint's text).
pub const BYTES_PER_CELL: f64 = 1024.0;

/// Scratch arrays of a step, kept between steps.
#[derive(Debug, Default)]
struct Work {
    /// The rows beyond a Lees-Edwards box.
    ghost: Ghosts,
    corners: Vec<f64>,
    adv_u: Vec<f64>,
    adv_v: Vec<f64>,
    lap_u: Vec<f64>,
    lap_v: Vec<f64>,
    ru: Vec<f64>,
    /// A row's pressure gradient.
    grad: Vec<f64>,
    rv: Vec<f64>,
    vs: Vec<f64>,
    phi: Vec<f64>,
    lap_phi: Vec<f64>,
}

/// The solvers of one time step (built for a dt; rebuilt when it changes).
#[derive(Debug)]
struct Solvers {
    dt: f64,
    helm_u: Spectral,
    helm_v: Spectral,
    poisson: Spectral,
}

/// The fluid's x-momentum budget, kept by its steps: the forces each step applied (the body
/// force over the box, the viscous stress of each wall, the point forces), and their impulses
/// summed from the fluid's start, so that its momentum change can be checked against them:
/// P(t) - P(0) = sum of the impulses, to rounding (the advection and the pressure gradient sum
/// to zero over the nodes: flux form and periodic in x).
///
/// The wall stress is the scheme's own: with the walls' values by quadratic extrapolation the
/// viscous term summed over a column leaves, at the bottom wall, eta (8 u_w - 9 u_0 + u_1) / 3
/// (u_0, u_1 the first two rows; the same at the top), applied as Adams-Bashforth 2 of the last
/// two steps' (explicit viscosity) or as the mean of the step's start and its predictor's
/// (Crank-Nicolson).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Budget {
    /// The forces of the last step: the body force over the box, the bottom and the top wall's
    /// stress, the point forces (x components, per unit depth).
    pub driving: f64,
    pub walls: [f64; 2],
    pub points: f64,
    /// Their impulses since the start.
    pub impulse_driving: f64,
    pub impulse_walls: [f64; 2],
    pub impulse_points: f64,
    /// The fluid's x-momentum at the start.
    pub start_momentum: f64,
    /// The walls' stress of the last step from its own field (Adams-Bashforth's history).
    pub last_walls: [f64; 2],
    /// Lees-Edwards: the mean shear's term rate sum v' over the u nodes of the last step
    /// (Adams-Bashforth's history; the driving is -rho h^2 times its extrapolation).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub last_production: f64,
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

impl Budget {
    /// The fluid's momentum now less what the impulses account for: zero to rounding.
    pub fn residual(&self, momentum: f64) -> f64 {
        let walls = self.impulse_walls[0] + self.impulse_walls[1];
        (momentum - self.start_momentum) - (self.impulse_driving + walls + self.impulse_points)
    }
}

/// The fluid's state and solvers.
#[derive(Debug, Serialize, Deserialize)]
pub struct NavierStokes {
    pub params: FluidParams,
    /// u at the x faces, `ny` rows of `nx`.
    pub u: Vec<f64>,
    /// v at the y faces: `ny` rows (periodic) or `ny + 1` rows (walls: rows 0 and ny on the
    /// walls, zero).
    pub v: Vec<f64>,
    /// The pressure at the centres (p^(n-1/2)).
    pub p: Vec<f64>,
    /// The advection terms of the last step (Adams-Bashforth history; empty before the first).
    n_u: Vec<f64>,
    n_v: Vec<f64>,
    /// Force per unit area from point forces at the u nodes (between walls with a row for each
    /// wall, whose share goes to the wall) and the v nodes (set by the coupling, held over the
    /// steps until changed).
    f_u: Vec<f64>,
    f_v: Vec<f64>,
    /// u with the walls' velocity rows below and above (walls; Lees-Edwards: the rows beyond
    /// the box; empty for a periodic box): the nodes the interpolation reads, refreshed after
    /// every change of u.
    #[serde(skip)]
    u_nodes: Vec<f64>,
    /// Lees-Edwards: v with the row beyond the top (empty otherwise).
    #[serde(skip)]
    v_nodes: Vec<f64>,
    /// Lees-Edwards: the offset of the image above at time 0 (the cell's tilt when the fluid
    /// started); the offset at time t is this + rate L_y t.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub shift_origin: f64,
    #[serde(skip)]
    row_shift: Option<RowShift>,
    /// Lees-Edwards with a filtered kernel: the rows kept beyond the box on each side, and u
    /// and v with them (ny + 2 band rows each, row k of the field at k + band; empty
    /// otherwise), refreshed with the nodes.
    #[serde(skip)]
    band: usize,
    #[serde(skip)]
    u_band: Vec<f64>,
    #[serde(skip)]
    v_band: Vec<f64>,
    /// 1 / h.
    #[serde(skip)]
    inv_h: f64,
    /// Time and steps done.
    pub time: f64,
    pub steps: u64,
    /// The x-momentum budget (absent in checkpoints of an older lanes: from the resume on).
    #[serde(default)]
    pub budget: Budget,
    #[serde(skip)]
    solvers: Option<Solvers>,
    #[serde(skip)]
    work: Work,
}

impl Clone for NavierStokes {
    fn clone(&self) -> Self {
        NavierStokes {
            params: self.params,
            u: self.u.clone(),
            v: self.v.clone(),
            p: self.p.clone(),
            n_u: self.n_u.clone(),
            n_v: self.n_v.clone(),
            f_u: self.f_u.clone(),
            f_v: self.f_v.clone(),
            u_nodes: self.u_nodes.clone(),
            v_nodes: self.v_nodes.clone(),
            shift_origin: self.shift_origin,
            row_shift: self.row_shift.clone(),
            band: self.band,
            u_band: self.u_band.clone(),
            v_band: self.v_band.clone(),
            inv_h: self.inv_h,
            time: self.time,
            steps: self.steps,
            budget: self.budget,
            solvers: None,
            work: Work::default(),
        }
    }
}

impl PartialEq for NavierStokes {
    fn eq(&self, o: &Self) -> bool {
        (self.params, &self.u, &self.v, &self.p, &self.n_u, &self.n_v)
            == (o.params, &o.u, &o.v, &o.p, &o.n_u, &o.n_v)
            && (&self.f_u, &self.f_v, self.time, self.steps) == (&o.f_u, &o.f_v, o.time, o.steps)
            && self.budget == o.budget
            && self.shift_origin == o.shift_origin
    }
}

impl NavierStokes {
    /// A fluid at rest with these parameters (nx, ny >= 3).
    pub fn new(params: FluidParams) -> NavierStokes {
        let (nx, ny) = (params.nx, params.ny);
        let (v_rows, u_node_rows, v_node_rows) = match params.boundary {
            FluidBoundary::Periodic => (ny, ny, ny),
            FluidBoundary::Walls { .. } => (ny + 1, ny + 2, ny + 1),
            FluidBoundary::Sheared { .. } => (ny, ny + 2, ny + 1),
        };
        let sheared = matches!(params.boundary, FluidBoundary::Sheared { .. });
        let mut ns = NavierStokes {
            params,
            u: vec![0.0; nx * ny],
            v: vec![0.0; nx * v_rows],
            p: vec![0.0; nx * ny],
            n_u: vec![],
            n_v: vec![],
            f_u: vec![0.0; nx * u_node_rows],
            f_v: vec![0.0; nx * v_node_rows],
            u_nodes: vec![],
            v_nodes: vec![],
            shift_origin: 0.0,
            row_shift: sheared.then(|| RowShift::new(nx)),
            band: 0,
            u_band: vec![],
            v_band: vec![],
            inv_h: 1.0 / params.h,
            time: 0.0,
            steps: 0,
            budget: Budget::default(),
            solvers: None,
            work: Work::default(),
        };
        ns.refresh_nodes();
        ns
    }

    /// Width and height of the box.
    pub fn size(&self) -> (f64, f64) {
        let p = &self.params;
        (p.nx as f64 * p.h, p.ny as f64 * p.h)
    }

    fn walls(&self) -> Option<(f64, f64)> {
        match self.params.boundary {
            FluidBoundary::Walls { bottom, top } => Some((bottom, top)),
            FluidBoundary::Periodic | FluidBoundary::Sheared { .. } => None,
        }
    }

    /// The Lees-Edwards shear rate (None for walls and a periodic box).
    pub fn shear_rate(&self) -> Option<f64> {
        match self.params.boundary {
            FluidBoundary::Sheared { rate } => Some(rate),
            _ => None,
        }
    }

    /// Whether the point-force arrays have a row below and above the field's (walls and
    /// Lees-Edwards): the u forces of the field's rows start a row on.
    fn ghost_rows(&self) -> bool {
        !matches!(self.params.boundary, FluidBoundary::Periodic)
    }

    /// The mean shear's velocity at height y, rate (y - L_y / 2) (zero but under Lees-Edwards).
    pub fn mean_shear(&self, y: f64) -> f64 {
        match self.params.boundary {
            FluidBoundary::Sheared { rate } => {
                rate * (y - 0.5 * self.params.ny as f64 * self.params.h)
            }
            _ => 0.0,
        }
    }

    /// The Lees-Edwards offset at time t as a fraction of the width, in [0, 1).
    fn shift_at(&self, t: f64) -> f64 {
        let Some(rate) = self.shear_rate() else {
            return 0.0;
        };
        let (lx, ly) = self.size();
        let f = ((self.shift_origin + rate * ly * t) / lx).rem_euclid(1.0);
        if f < 1.0 { f } else { 0.0 }
    }

    /// The Lees-Edwards offset now, in [0, L_x) (zero without the boundary).
    pub fn offset(&self) -> f64 {
        self.shift_at(self.time) * self.size().0
    }

    /// Set the Lees-Edwards offset at the fluid's present time to `tilt` (the cell's).
    pub fn set_shift(&mut self, tilt: f64) {
        if let Some(rate) = self.shear_rate() {
            self.shift_origin = tilt - rate * self.size().1 * self.time;
            self.refresh_nodes();
        }
    }

    /// Shift a row by `fraction` of the width (Lees-Edwards).
    fn shift_row(&self, src: &[f64], fraction: f64, out: &mut [f64]) {
        self.row_shift
            .as_ref()
            .expect("a Lees-Edwards fluid")
            .shift(src, fraction, out);
    }

    /// The rows beyond the box of the fields (u, v) at offset `f` (a fraction of the width):
    /// u's and v's last rows shifted by +s (below the box) and first rows by -s (above).
    fn edges(&self, u: &[f64], v: &[f64], f: f64, g: &mut Ghosts) {
        let (nx, ny) = (self.params.nx, self.params.ny);
        let rows = [
            &u[(ny - 1) * nx..][..nx],
            &u[..nx],
            &v[(ny - 1) * nx..][..nx],
            &v[..nx],
        ];
        let same = |(kf, kr): &(f64, Vec<f64>)| {
            *kf == f
                && kr.len() == 4 * nx
                && (rows.iter().enumerate()).all(|(k, r)| kr[k * nx..][..nx] == **r)
        };
        if g.key.as_ref().is_some_and(same) {
            return;
        }
        g.key = Some((f, rows.concat()));
        g.resize(nx);
        let s = self.row_shift.as_ref().expect("a Lees-Edwards fluid");
        s.shift_pair(rows[0], -f, rows[1], f, &mut g.u_below, &mut g.u_above);
        s.shift_pair(rows[2], -f, rows[3], f, &mut g.v_below, &mut g.v_above);
    }

    /// Rows of v.
    fn v_rows(&self) -> usize {
        self.v.len() / self.params.nx
    }

    /// Set u(y) on every x face (v = 0): a laminar profile.
    pub fn set_profile(&mut self, u: impl Fn(f64) -> f64) {
        let (nx, ny, h) = (self.params.nx, self.params.ny, self.params.h);
        for j in 0..ny {
            let y = (j as f64 + 0.5) * h;
            let uj = u(y) - self.mean_shear(y);
            self.u[j * nx..(j + 1) * nx].fill(uj);
        }
        self.v.fill(0.0);
        self.refresh_nodes();
        self.restart_budget();
    }

    /// Start the momentum budget afresh from the fluid as it is.
    fn restart_budget(&mut self) {
        self.budget = Budget {
            start_momentum: self.momentum().x,
            ..Budget::default()
        };
    }

    /// The x stress of the bottom and the top wall on the fluid for the field `u` (see
    /// [`Budget`]): eta (8 u_w - 9 u_0 + u_1) / 3 summed along each wall; zero without walls.
    fn wall_stress(&self, u: &[f64]) -> [f64; 2] {
        let Some((bottom, top)) = self.walls() else {
            return [0.0, 0.0];
        };
        let (nx, ny, eta) = (self.params.nx, self.params.ny, self.params.viscosity);
        let row = |j: usize| &u[j * nx..][..nx];
        let wall = |uw: f64, first: &[f64], second: &[f64]| -> f64 {
            let s: f64 = (first.iter().zip(second))
                .map(|(a, b)| 8.0 * uw - 9.0 * a + b)
                .sum();
            eta * s / 3.0
        };
        [
            wall(bottom, row(0), row(1)),
            wall(top, row(ny - 1), row(ny - 2)),
        ]
    }

    /// Take the state of `saved` (a fluid read back from a checkpoint: its fields, the
    /// Adams-Bashforth history, the point forces, time and steps), keeping this fluid's solvers;
    /// the parameters must be the same.
    pub fn restore(&mut self, saved: NavierStokes) -> Result<(), String> {
        if saved.params.viscous != self.params.viscous {
            // (A checkpoint written before the key existed is Crank-Nicolson's.)
            return Err(format!(
                "the checkpoint's fluid was advanced with fluid.viscous_scheme = \"{}\", the \
                 config's takes \"{}\": set fluid.viscous_scheme = \"{}\" to continue it",
                saved.params.viscous.name(),
                self.params.viscous.name(),
                saved.params.viscous.name()
            ));
        }
        if saved.params != self.params {
            return Err(format!(
                "the checkpoint's fluid has parameters {:?}, the config's {:?}",
                saved.params, self.params
            ));
        }
        let sizes = |f: &NavierStokes| [f.u.len(), f.v.len(), f.p.len(), f.f_u.len(), f.f_v.len()];
        if sizes(&saved) != sizes(self) {
            return Err("the checkpoint's fluid fields have other sizes than the grid's".into());
        }
        let history = saved.n_u.len();
        if !(history == 0 || (history == self.u.len() && saved.n_v.len() == self.v.len())) {
            return Err(
                "the checkpoint's advection history has other sizes than the grid's".into(),
            );
        }
        let finite = |a: &[f64]| a.iter().all(|x| x.is_finite());
        if ![
            &saved.u, &saved.v, &saved.p, &saved.n_u, &saved.n_v, &saved.f_u, &saved.f_v,
        ]
        .iter()
        .all(|a| finite(a))
        {
            return Err("the checkpoint's fluid holds a non-finite value".into());
        }
        if !saved.shift_origin.is_finite() {
            return Err(
                "the checkpoint's fluid has a Lees-Edwards offset that is not finite".into(),
            );
        }
        let (solvers, work) = (self.solvers.take(), std::mem::take(&mut self.work));
        *self = NavierStokes {
            solvers,
            work,
            band: self.band,
            ..saved
        };
        self.refresh_nodes();
        Ok(())
    }

    /// Rebuild [`Self::u_nodes`] from u and the walls (and the other caches a field read from a
    /// file lacks).
    pub fn refresh_nodes(&mut self) {
        let nx = self.params.nx;
        self.inv_h = 1.0 / self.params.h;
        self.u_nodes.clear();
        self.v_nodes.clear();
        if let Some((bottom, top)) = self.walls() {
            self.u_nodes.extend(std::iter::repeat_n(bottom, nx));
            self.u_nodes.extend_from_slice(&self.u);
            self.u_nodes.extend(std::iter::repeat_n(top, nx));
        }
        if self.shear_rate().is_some() {
            if self.row_shift.is_none() {
                self.row_shift = Some(RowShift::new(nx));
            }
            let mut g = std::mem::take(&mut self.work.ghost);
            self.edges(&self.u, &self.v, self.shift_at(self.time), &mut g);
            let mut u_nodes = std::mem::take(&mut self.u_nodes);
            u_nodes.extend_from_slice(&g.u_below);
            u_nodes.extend_from_slice(&self.u);
            u_nodes.extend_from_slice(&g.u_above);
            self.u_nodes = u_nodes;
            let mut v_nodes = std::mem::take(&mut self.v_nodes);
            v_nodes.extend_from_slice(&self.v);
            v_nodes.extend_from_slice(&g.v_above);
            self.v_nodes = v_nodes;
            self.work.ghost = g;
            if self.band > 0 {
                let f = self.shift_at(self.time);
                self.u_band = self.banded(&self.u, f);
                self.v_band = self.banded(&self.v, f);
            }
        }
    }

    /// Lees-Edwards: keep `rows` rows beyond the box on each side for a kernel that reaches
    /// that far (`filter`; no effect without the boundary).
    pub fn set_band(&mut self, rows: usize) {
        if self.shear_rate().is_some() {
            self.band = rows.min(self.params.ny);
            self.refresh_nodes();
        }
    }

    /// A field of `ny` rows with [`band`](Self::band) rows beyond the box on each side at offset
    /// `f`: row k < 0 is row k + ny shifted by +s (x + s), row k >= ny row k - ny by -s.
    fn banded(&self, field: &[f64], f: f64) -> Vec<f64> {
        let (nx, ny, b) = (self.params.nx, self.params.ny, self.band);
        let mut out = vec![0.0; nx * (ny + 2 * b)];
        out[b * nx..(b + ny) * nx].copy_from_slice(&field[..ny * nx]);
        let s = self.row_shift.as_ref().expect("a Lees-Edwards fluid");
        for m in 0..b {
            // Row -1 - m (below) from row ny - 1 - m; row ny + m (above) from row m.
            let (below, above) = (b - 1 - m, b + ny + m);
            let (lo, rest) = out.split_at_mut((b + ny) * nx);
            s.shift_pair(
                &field[(ny - 1 - m) * nx..][..nx],
                -f,
                &field[m * nx..][..nx],
                f,
                &mut lo[below * nx..][..nx],
                &mut rest[(above - b - ny) * nx..][..nx],
            );
        }
        out
    }

    /// The transpose of [`banded`](Self::banded): the forces on a banded grid's rows added to
    /// the field rows they are images of (`field` of `ny` rows).
    fn fold_band(&self, banded: &[f64], field: &mut [f64]) {
        let (nx, ny, b) = (self.params.nx, self.params.ny, self.band);
        let f = self.shift_at(self.time);
        for (o, x) in field[..ny * nx]
            .iter_mut()
            .zip(&banded[b * nx..(b + ny) * nx])
        {
            *o += x;
        }
        let s = self.row_shift.as_ref().expect("a Lees-Edwards fluid");
        let (mut lo, mut hi) = (vec![0.0; nx], vec![0.0; nx]);
        for m in 0..b {
            let (below, above) = (b - 1 - m, b + ny + m);
            s.shift_pair(
                &banded[below * nx..][..nx],
                f,
                &banded[above * nx..][..nx],
                -f,
                &mut lo,
                &mut hi,
            );
            for (o, x) in field[(ny - 1 - m) * nx..][..nx].iter_mut().zip(&lo) {
                *o += x;
            }
            for (o, x) in field[m * nx..][..nx].iter_mut().zip(&hi) {
                *o += x;
            }
        }
    }

    /// The u nodes the interpolation reads: u between rows of the walls' velocity (walls),
    /// between the rows beyond the box (Lees-Edwards: the peculiar velocity), or u.
    pub fn u_nodes(&self) -> &[f64] {
        if self.u_nodes.is_empty() {
            &self.u
        } else {
            &self.u_nodes
        }
    }

    /// The v nodes the interpolation reads: v, with the row beyond the top under Lees-Edwards.
    pub fn v_nodes(&self) -> &[f64] {
        if self.v_nodes.is_empty() {
            &self.v
        } else {
            &self.v_nodes
        }
    }

    /// Set the velocity field from u(x, y) at every face (the lab frame's: under Lees-Edwards
    /// the fields take u less the mean shear).
    pub fn set_field(&mut self, f: impl Fn(Vec2) -> Vec2) {
        let (nx, ny, h) = (self.params.nx, self.params.ny, self.params.h);
        for j in 0..ny {
            let y = (j as f64 + 0.5) * h;
            for i in 0..nx {
                self.u[j * nx + i] = f(Vec2::new(i as f64 * h, y)).x - self.mean_shear(y);
            }
        }
        let walls = self.walls().is_some();
        for j in 0..self.v_rows() {
            for i in 0..nx {
                let on_wall = walls && (j == 0 || j == ny);
                self.v[j * nx + i] = if on_wall {
                    0.0
                } else {
                    f(Vec2::new((i as f64 + 0.5) * h, j as f64 * h)).y
                };
            }
        }
        self.refresh_nodes();
        self.restart_budget();
    }

    /// The largest |u| dt / h and |v| dt / h of the field: the advective CFL number.
    pub fn cfl(&self, dt: f64) -> f64 {
        let m = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let u = match self.shear_rate() {
            None => m(&self.u),
            Some(_) => (self.u.chunks(self.params.nx).enumerate())
                .map(|(j, r)| {
                    let s = self.mean_shear((j as f64 + 0.5) * self.params.h);
                    r.iter().fold(0.0f64, |m, x| m.max((x + s).abs()))
                })
                .fold(0.0, f64::max),
        };
        u.max(m(&self.v)) * dt / self.params.h
    }

    /// The interpolation stencil of a point (bilinear in the staggered grid; see [`Stencil`]).
    #[inline(always)]
    pub fn stencil(&self, x: Vec2) -> Stencil {
        self.locator().stencil(x)
    }

    /// The grid's numbers that [`Locator::stencil`] needs, by value (a loop keeps them in
    /// registers).
    #[inline(always)]
    fn locator(&self) -> Locator {
        let p = &self.params;
        Locator {
            inv_h: self.inv_h,
            nx: p.nx as i32,
            ny: p.ny as i32,
            walls: self.walls().is_some(),
            sheared: self
                .shear_rate()
                .map(|_| (self.shift_at(self.time) * self.size().0, self.size().1)),
        }
    }

    /// The fluid velocity of a stencil's point.
    #[inline(always)]
    pub fn velocity_of(&self, s: &Stencil) -> Vec2 {
        let (u, v) = (self.u_nodes(), self.v_nodes());
        Vec2::new(
            Stencil::interpolate(Stencil::nodes(s.u), s.wu, |k| u[k]),
            Stencil::interpolate(Stencil::nodes(s.v), s.wv, |k| v[k]),
        )
    }

    /// The fluid velocity at `x`, interpolated bilinearly from the u and v nodes (the walls'
    /// nodes with the walls' values; Lees-Edwards: the peculiar velocity at the point's image
    /// in the box, plus the mean shear at `x`).
    pub fn velocity_at(&self, x: Vec2) -> Vec2 {
        let mut u = self.velocity_of(&self.stencil(x));
        if self.shear_rate().is_some() {
            u.x += self.mean_shear(x.y);
        }
        u
    }

    /// Forget the point forces.
    pub fn clear_point_forces(&mut self) {
        self.f_u.fill(0.0);
        self.f_v.fill(0.0);
    }

    /// Add a point force `f` at a stencil's point, spread onto the u and v nodes with the
    /// interpolation's weights (per unit area, so that the nodes' forces sum to `f`; the share
    /// of a node on a wall goes to the wall).
    #[inline(always)]
    pub fn add_force_at(&mut self, s: &Stencil, f: Vec2) {
        let inv_area = 1.0 / (self.params.h * self.params.h);
        let (f_u, f_v) = (&mut self.f_u, &mut self.f_v);
        let (u, v) = ((Stencil::nodes(s.u), s.wu), (Stencil::nodes(s.v), s.wv));
        Stencil::spread(f, inv_area, u, v, |k, x| f_u[k] += x, |k, x| f_v[k] += x);
    }

    /// The Stokes drag gamma_i (u(x_i) - v_i) on each point into `out` (gamma_i =
    /// `gamma(i)`), and its opposite spread onto `forces` (cleared first): the coupling's
    /// interpolation and spreading in one call, whose forces
    /// [`swap_point_forces`](Self::swap_point_forces) then hands to the fluid. The same bits
    /// as [`velocity_at`](Self::velocity_at) followed by
    /// [`add_point_force`](Self::add_point_force) of minus the drag at each point in turn.
    pub fn drag(
        &self,
        pos: &[Vec2],
        vel: &[Vec2],
        gamma: impl Fn(usize) -> f64,
        correction: Option<&selfinduced::SelfInduced>,
        out: &mut [Vec2],
        forces: &mut PointForces,
    ) {
        forces.zeroed_like(self);
        // Three passes: the stencils, the interpolation with the drag, the spreading. As one
        // loop (or the first two as one) it ran out of registers and took 20% longer.
        self.locator().stencils(pos, &mut forces.stencils);
        // The nodes are read and written without bounds checks (they took a third of the
        // instructions of the two passes below: 153 -> 98 a disk, cachegrind of the paper's
        // channel). SAFETY: the stencils were placed just now by this grid's `Locator`, and
        // every node it places lies in the node and force arrays, for any position, NaN and
        // infinities included: the cell index is wrapped into 0..nx (clamped or wrapped first
        // when it lies beyond a period, `Locator::place`), the row into the rows of u's nodes
        // (0..=ny + 1 between walls and under Lees-Edwards, 0..ny periodic) and of v (0..=ny,
        // 0..ny), and the offsets lead to the neighbouring column and row, wrapped (under
        // Lees-Edwards the lower row clamped to ny for u and ny - 1 for v, the image found
        // first, `Locator::place_sheared`); `forces` has the node arrays' lengths (above).
        // Checked in debug builds and by `batch_drag_is_point_by_point`.
        let (u_nodes, v_nodes) = (self.u_nodes(), self.v_nodes());
        let (f_u, f_v) = (&mut forces.u[..], &mut forces.v[..]);
        let st = &forces.stencils;
        if cfg!(debug_assertions) {
            let (lu, lv) = (u_nodes.len().min(f_u.len()), v_nodes.len().min(f_v.len()));
            st.for_each(|_, (ku, _, kv, _)| {
                assert!(ku.iter().all(|&k| k < lu) && kv.iter().all(|&k| k < lv));
            });
            assert!(st.len == pos.len() && out.len() == pos.len() && vel.len() == pos.len());
        }
        // The disks' own disturbances, removed from the interpolated velocity (the undisturbed
        // coupling; zero without a correction).
        let sv = &mut forces.self_velocity;
        sv.clear();
        if let Some(c) = correction {
            sv.resize(pos.len(), Vec2::zeros());
            st.for_each(|i, (ku, wu, kv, wv)| sv[i] = c.velocity(i, ku, wu, kv, wv));
        }
        // Lees-Edwards: the nodes hold the peculiar velocity; the mean shear at the disk is
        // added as minus a velocity removed.
        if self.shear_rate().is_some() {
            sv.resize(pos.len(), Vec2::zeros());
            for (o, x) in sv.iter_mut().zip(pos) {
                o.x -= self.mean_shear(x.y);
            }
        }
        let sv = &forces.self_velocity;
        // The interpolation and the drag of whole blocks in f64x4 lanes (each lane the scalar's
        // arithmetic in the scalar's order: the same bits), the rest point by point.
        use wide::f64x4 as F;
        let full = st.len / 4;
        let blocks = (st.blocks[..full].iter())
            .zip(out.chunks_exact_mut(4).zip(vel.chunks_exact(4)))
            .enumerate();
        for (b, (four, (o4, v4))) in blocks {
            let interpolate = |nodes: &[f64], c: usize| {
                let mut a = F::splat(0.0);
                for m in 4 * c..4 * c + 4 {
                    // SAFETY: see above.
                    let k = four.nodes[m];
                    let at = |l: usize| unsafe { *nodes.get_unchecked(k[l] as usize) };
                    let at = [at(0), at(1), at(2), at(3)];
                    a += F::from(four.weights[m]) * F::from(at);
                }
                a
            };
            let (mut ux, mut uy) = (interpolate(u_nodes, 0), interpolate(v_nodes, 1));
            if !sv.is_empty() {
                let s = &sv[4 * b..4 * b + 4];
                ux -= F::from(v4_x(s));
                uy -= F::from(v4_y(s));
            }
            let g = F::from(std::array::from_fn(|l| gamma(4 * b + l)));
            let (vx, vy) = (F::from(v4_x(v4)), F::from(v4_y(v4)));
            let (fx, fy) = ((g * (ux - vx)).to_array(), (g * (uy - vy)).to_array());
            for (l, o) in o4.iter_mut().enumerate() {
                *o = Vec2::new(fx[l & 3], fy[l & 3]);
            }
        }
        st.for_each_from(4 * full, |i, (ku, wu, kv, wv)| {
            // SAFETY: see above.
            let mut u = Vec2::new(
                Stencil::interpolate(ku, wu, |k| unsafe { *u_nodes.get_unchecked(k) }),
                Stencil::interpolate(kv, wv, |k| unsafe { *v_nodes.get_unchecked(k) }),
            );
            if let Some(s) = sv.get(i) {
                u -= *s;
            }
            let (g, v) = (gamma(i), vel[i]);
            out[i] = Vec2::new(g * (u.x - v.x), g * (u.y - v.y));
        });
        let inv_area = 1.0 / (self.params.h * self.params.h);
        // The spreading: the weighted forces of whole blocks in lanes, then added to the nodes
        // point by point in the points' order (the order of each node's sum, its bits).
        for (four, o4) in st.blocks[..full].iter().zip(out.chunks_exact(4)) {
            let area = F::splat(inv_area);
            let f = [-o4[0], -o4[1], -o4[2], -o4[3]];
            let (fx, fy) = (F::from(v4_x(&f)) * area, F::from(v4_y(&f)) * area);
            let w = |m: usize, f: F| (F::from(four.weights[m]) * f).to_array();
            let pu = [w(0, fx), w(1, fx), w(2, fx), w(3, fx)];
            let pv = [w(4, fy), w(5, fy), w(6, fy), w(7, fy)];
            for l in 0..4 {
                for (k, p) in four.nodes[..4].iter().zip(&pu) {
                    // SAFETY: see above.
                    unsafe { *f_u.get_unchecked_mut(k[l] as usize) += p[l] };
                }
                for (k, p) in four.nodes[4..].iter().zip(&pv) {
                    // SAFETY: see above.
                    unsafe { *f_v.get_unchecked_mut(k[l] as usize) += p[l] };
                }
            }
        }
        st.for_each_from(4 * full, |i, (ku, wu, kv, wv)| {
            // SAFETY: see above.
            Stencil::spread(
                -out[i],
                inv_area,
                (ku, wu),
                (kv, wv),
                |k, x| unsafe { *f_u.get_unchecked_mut(k) += x },
                |k, x| unsafe { *f_v.get_unchecked_mut(k) += x },
            );
        });
        self.fold_wall_shares(&mut forces.u, &mut forces.v);
    }

    /// Give the shares of point forces that fell on the walls' rows of nodes (u's rows of the
    /// walls' velocity, v's rows on the walls, which the fluid does not take) to the interior
    /// node of their column: the forces the fluid takes then sum to the forces spread, next to
    /// the walls too (momentum kept exactly). Nothing to do in a periodic box.
    /// Lees-Edwards: the shares on the rows beyond the box go to the rows they are images of,
    /// by the transpose of the shift that made the rows beyond (the opposite shift): the
    /// forces the fluid takes then sum to the forces spread.
    pub fn fold_wall_shares(&self, f_u: &mut [f64], f_v: &mut [f64]) {
        if self.walls().is_some() {
            fold_wall_rows(self.params.nx, self.params.ny, f_u, f_v);
        }
        if self.shear_rate().is_some() {
            let (nx, ny) = (self.params.nx, self.params.ny);
            let f = self.shift_at(self.time);
            let mut row = vec![0.0; nx];
            // (ghost row, the row it folds into, the shift): u's below into the last field
            // row, u's above into the first, v's above into the first. (One row at a time:
            // `RowShift::shift_pair` would round differently and change the committed runs.)
            let mut fold = |a: &mut [f64], ghost: usize, inner: usize, by: f64| {
                let g = a[ghost * nx..][..nx].to_vec();
                a[ghost * nx..][..nx].fill(0.0);
                self.shift_row(&g, by, &mut row);
                for (x, r) in a[inner * nx..][..nx].iter_mut().zip(&row) {
                    *x += r;
                }
            };
            fold(f_u, 0, ny, f);
            fold(f_u, ny + 1, 1, -f);
            fold(f_v, ny, 0, -f);
        }
    }

    /// [`fold_wall_shares`](Self::fold_wall_shares) of the fluid's own point forces.
    pub fn fold_own_wall_shares(&mut self) {
        let (mut f_u, mut f_v) = (std::mem::take(&mut self.f_u), std::mem::take(&mut self.f_v));
        self.fold_wall_shares(&mut f_u, &mut f_v);
        (self.f_u, self.f_v) = (f_u, f_v);
    }

    /// Exchange the fluid's point forces with `forces` (of the same layout, as
    /// [`drag`](Self::drag) fills them).
    pub fn swap_point_forces(&mut self, forces: &mut PointForces) {
        debug_assert_eq!(
            (forces.u.len(), forces.v.len()),
            (self.f_u.len(), self.f_v.len())
        );
        std::mem::swap(&mut self.f_u, &mut forces.u);
        std::mem::swap(&mut self.f_v, &mut forces.v);
    }

    /// [`add_force_at`](Self::add_force_at) the point `x`.
    pub fn add_point_force(&mut self, x: Vec2, f: Vec2) {
        let s = self.stencil(x);
        self.add_force_at(&s, f);
    }

    /// The sum of the point forces on the fluid (what the coupling spread, less the walls'
    /// shares).
    pub fn point_force_total(&self) -> Vec2 {
        let area = self.params.h * self.params.h;
        Vec2::new(
            self.f_u.iter().sum::<f64>() * area,
            self.f_v.iter().sum::<f64>() * area,
        )
    }

    /// The fluid's momentum, rho h^2 sum u (x) and sum v (y) (Lees-Edwards: the peculiar
    /// momentum, u less the mean shear).
    pub fn momentum(&self) -> Vec2 {
        let area = self.params.h * self.params.h * self.params.density;
        Vec2::new(
            self.u.iter().sum::<f64>() * area,
            self.v.iter().sum::<f64>() * area,
        )
    }

    /// u averaged along x in each row (at y = (j + 1/2) h; Lees-Edwards: with the mean
    /// shear).
    pub fn mean_profile(&self) -> Vec<f64> {
        let nx = self.params.nx;
        let m = self.u.chunks(nx).map(|r| r.iter().sum::<f64>() / nx as f64);
        match self.shear_rate() {
            None => m.collect(),
            Some(_) => (m.enumerate())
                .map(|(j, u)| u + self.mean_shear((j as f64 + 0.5) * self.params.h))
                .collect(),
        }
    }

    /// The largest |div u| of the cells times h (a velocity: divided by the velocity scale U
    /// it is the divergence in units of U/h).
    pub fn divergence_max(&self) -> f64 {
        let mut d = vec![0.0; self.params.nx * self.params.ny];
        let above = self.v_above(&self.v, self.shift_at(self.time));
        self.divergence(&self.u, &self.v, above.as_deref(), &mut d);
        d.iter().fold(0.0f64, |m, x| m.max(x.abs()))
    }

    /// Lees-Edwards: v's first row shifted to the row beyond the top at offset `f` (None
    /// otherwise).
    fn v_above(&self, v: &[f64], f: f64) -> Option<Vec<f64>> {
        self.shear_rate().map(|_| {
            let mut a = vec![0.0; self.params.nx];
            self.shift_row(&v[..self.params.nx], f, &mut a);
            a
        })
    }

    /// The divergence of (u, v) at every cell, div * h (`above`: Lees-Edwards, the v row
    /// beyond the top).
    fn divergence(&self, u: &[f64], v: &[f64], above: Option<&[f64]>, out: &mut [f64]) {
        let (nx, ny) = (self.params.nx, self.params.ny);
        let vr = v.len() / nx;
        for j in 0..ny {
            let jn = if j + 1 == vr { 0 } else { j + 1 };
            let (ur, vr0) = (&u[j * nx..][..nx], &v[j * nx..][..nx]);
            let vr1 = match above {
                Some(a) if j + 1 == ny => a,
                _ => &v[jn * nx..][..nx],
            };
            let o = &mut out[j * nx..][..nx];
            periodic_row(nx, |_, i, ip| o[i] = (ur[ip] - ur[i]) + (vr1[i] - vr0[i]));
        }
    }

    /// The conservative advection terms N_u, N_v of the field (u, v) (Harlow and Welch): the
    /// products u v at the cell corners once, then the flux differences.
    fn advection(&self, u: &[f64], v: &[f64], w: &mut Work) {
        let (nx, ny, h) = (self.params.nx, self.params.ny, self.params.h);
        let walls = self.walls().is_some();
        let vr = v.len() / nx;
        let inv_h = 1.0 / h;
        // uv at the corners (i h, j h), j in 0..=ny (zero on walls, where v = 0; periodic: row
        // ny is row 0).
        let sheared = self.shear_rate().map(|_| self.shift_at(self.time));
        let g = &w.ghost;
        let corners = &mut w.corners;
        corners.resize((ny + 1) * nx, 0.0);
        for j in 0..=ny {
            let row = &mut corners[j * nx..][..nx];
            if walls && (j == 0 || j == ny) {
                row.fill(0.0);
                continue;
            }
            if sheared.is_some() && j == ny {
                // The flux through the top is the bottom's, shifted (below).
                continue;
            }
            let (js, jc) = if j == 0 { (ny - 1, 0) } else { (j - 1, j % ny) };
            let jv = if j == vr { 0 } else { j };
            let (us, un, vv) = (
                match sheared {
                    Some(_) if j == 0 => &g.u_below[..],
                    _ => &u[js * nx..][..nx],
                },
                &u[jc * nx..][..nx],
                &v[jv * nx..][..nx],
            );
            periodic_row(nx, |im, i, _| {
                row[i] = 0.25 * (us[i] + un[i]) * (vv[im] + vv[i]);
            });
        }
        // Lees-Edwards: the y fluxes through the boundary computed once and shifted, so that
        // what leaves through the top enters through the bottom: uv at the top's corners, and
        // v^2 at the centres below the first row (from those above the last).
        let mut south = None;
        if let Some(f) = sheared {
            let (first, top) = corners.split_at_mut(ny * nx);
            let (last, above) = (&v[(ny - 1) * nx..][..nx], &g.v_above);
            let flux: Vec<f64> = (0..nx)
                .map(|i| {
                    let c = 0.5 * (last[i] + above[i]);
                    c * c
                })
                .collect();
            let mut below = vec![0.0; nx];
            let s = self.row_shift.as_ref().expect("a Lees-Edwards fluid");
            s.shift_pair(&first[..nx], f, &flux, -f, &mut top[..nx], &mut below);
            south = Some(below);
        }
        for j in 0..ny {
            let (ur, c0, c1) = (
                &u[j * nx..][..nx],
                &corners[j * nx..][..nx],
                &corners[(j + 1) * nx..][..nx],
            );
            let o = &mut w.adv_u[j * nx..][..nx];
            periodic_row(nx, |im, i, ip| {
                let uc = 0.5 * (ur[i] + ur[ip]);
                let uc_w = 0.5 * (ur[im] + ur[i]);
                o[i] = ((uc * uc - uc_w * uc_w) + (c1[i] - c0[i])) * inv_h;
            });
        }
        for j in 0..vr {
            let o = &mut w.adv_v[j * nx..][..nx];
            if walls && (j == 0 || j == ny) {
                o.fill(0.0);
                continue;
            }
            let js = if j == 0 { vr - 1 } else { j - 1 };
            let jn = if j + 1 == vr { 0 } else { j + 1 };
            let (vs, vc, vn) = (&v[js * nx..][..nx], &v[j * nx..][..nx], &v[jn * nx..][..nx]);
            let vn = match sheared {
                Some(_) if j + 1 == ny => &g.v_above[..],
                _ => vn,
            };
            let c = &corners[j * nx..][..nx];
            if let (Some(fs), 0) = (&south, j) {
                periodic_row(nx, |_, i, ip| {
                    let vc_n = 0.5 * (vc[i] + vn[i]);
                    o[i] = ((c[ip] - c[i]) + (vc_n * vc_n - fs[i])) * inv_h;
                });
                continue;
            }
            periodic_row(nx, |_, i, ip| {
                let vc_n = 0.5 * (vc[i] + vn[i]);
                let vc_s = 0.5 * (vs[i] + vc[i]);
                o[i] = ((c[ip] - c[i]) + (vc_n * vc_n - vc_s * vc_s)) * inv_h;
            });
        }
    }

    /// Lees-Edwards: the mean shear's terms of the peculiar field joined to the advection,
    /// U du'/dx + rate v' (x) and U dv'/dx (y), U = rate (y - L_y / 2) at each row, central
    /// differences, v' at a u node the mean of its four neighbours (the row above the last from
    /// the rows beyond, `w.ghost`); returns rate times the sum of v' over the u nodes (the
    /// term's sum, the budget's driving).
    fn mean_shear_terms(&self, u: &[f64], v: &[f64], w: &mut Work) -> f64 {
        let Some(rate) = self.shear_rate() else {
            return 0.0;
        };
        let (nx, ny, h) = (self.params.nx, self.params.ny, self.params.h);
        let half_inv_h = 0.5 / h;
        let mut production = 0.0;
        for j in 0..ny {
            let shear = self.mean_shear((j as f64 + 0.5) * h);
            let (ur, vb) = (&u[j * nx..][..nx], &v[j * nx..][..nx]);
            let va = if j + 1 == ny {
                &w.ghost.v_above[..]
            } else {
                &v[(j + 1) * nx..][..nx]
            };
            let o = &mut w.adv_u[j * nx..][..nx];
            periodic_row(nx, |im, i, ip| {
                let vm = 0.25 * ((vb[im] + vb[i]) + (va[im] + va[i]));
                o[i] += shear * (ur[ip] - ur[im]) * half_inv_h + rate * vm;
            });
        }
        // The term's sum: over the u nodes the means of v count each v node once, the rows
        // beyond the top for the first (the same sum, to rounding): (S_0 + S_ny) / 2 + S_1 +
        // ... + S_(ny-1) with S_j the row sums (in lanes: a sum of the terms in their order
        // is a chain of dependent additions).
        let ones = vec![1.0; nx];
        let row_sum = |r: &[f64]| dot(r, &ones);
        let inner: f64 = (1..ny).map(|j| row_sum(&v[j * nx..][..nx])).sum();
        production += rate * (inner + 0.5 * (row_sum(&v[..nx]) + row_sum(&w.ghost.v_above)));
        for j in 0..ny {
            let shear = self.mean_shear(j as f64 * h);
            let vr = &v[j * nx..][..nx];
            let o = &mut w.adv_v[j * nx..][..nx];
            periodic_row(nx, |im, i, ip| {
                o[i] += shear * (vr[ip] - vr[im]) * half_inv_h
            });
        }
        production
    }

    /// The Laplacian of u at its nodes, with the walls' values by quadratic extrapolation
    /// (`edges`: Lees-Edwards, the rows beyond the box, below and above).
    fn laplacian_u(&self, u: &[f64], edges: Option<(&[f64], &[f64])>, out: &mut [f64]) {
        let (nx, ny, h) = (self.params.nx, self.params.ny, self.params.h);
        let inv_h2 = 1.0 / (h * h);
        let walls = self.walls();
        for j in 0..ny {
            let c = &u[j * nx..][..nx];
            let o = &mut out[j * nx..][..nx];
            // (weight below, row below, weight of the centre, weight above, row above, constant)
            let (wb, below, wc, wa, above, k) = match walls {
                None => {
                    let (b, a) = (
                        if j == 0 { ny - 1 } else { j - 1 },
                        if j + 1 == ny { 0 } else { j + 1 },
                    );
                    (1.0, b, -2.0, 1.0, a, 0.0)
                }
                Some((bottom, _)) if j == 0 => (0.0, 0, -4.0, 4.0 / 3.0, 1, 8.0 / 3.0 * bottom),
                Some((_, top)) if j == ny - 1 => (4.0 / 3.0, ny - 2, -4.0, 0.0, 0, 8.0 / 3.0 * top),
                Some(_) => (1.0, j - 1, -2.0, 1.0, j + 1, 0.0),
            };
            let (b, a) = edge_rows(u, nx, ny, j, below, above, edges);
            periodic_row(nx, |im, i, ip| {
                let lx = c[ip] - 2.0 * c[i] + c[im];
                let ly = wa * a[i] + wc * c[i] + wb * b[i] + k;
                o[i] = (lx + ly) * inv_h2;
            });
        }
    }

    /// The Laplacian of v at its nodes (zero on the walls' rows; `edges` as for u).
    fn laplacian_v(&self, v: &[f64], edges: Option<(&[f64], &[f64])>, out: &mut [f64]) {
        let (nx, ny, h) = (self.params.nx, self.params.ny, self.params.h);
        let inv_h2 = 1.0 / (h * h);
        let vr = v.len() / nx;
        let walls = self.walls().is_some();
        for j in 0..vr {
            let o = &mut out[j * nx..][..nx];
            if walls && (j == 0 || j == ny) {
                o.fill(0.0);
                continue;
            }
            let (js, jn) = (
                if j == 0 { vr - 1 } else { j - 1 },
                if j + 1 == vr { 0 } else { j + 1 },
            );
            let c = &v[j * nx..][..nx];
            let (b, a) = edge_rows(v, nx, vr, j, js, jn, edges);
            periodic_row(nx, |im, i, ip| {
                let lx = c[ip] - 2.0 * c[i] + c[im];
                let ly = a[i] - 2.0 * c[i] + b[i];
                o[i] = (lx + ly) * inv_h2;
            });
        }
    }

    /// The Neumann (walls) or periodic Laplacian of a cell field (`edges` as for u).
    fn laplacian_p(&self, p: &[f64], edges: Option<(&[f64], &[f64])>, out: &mut [f64]) {
        let (nx, ny, h) = (self.params.nx, self.params.ny, self.params.h);
        let inv_h2 = 1.0 / (h * h);
        let walls = self.walls().is_some();
        for j in 0..ny {
            let c = &p[j * nx..][..nx];
            let o = &mut out[j * nx..][..nx];
            // The neighbour rows with their weights (a wall's neighbour counts zero: Neumann).
            let (wb, b, wa, a) = if walls {
                (
                    f64::from(u8::from(j > 0)),
                    j.saturating_sub(1),
                    f64::from(u8::from(j + 1 < ny)),
                    (j + 1).min(ny - 1),
                )
            } else {
                (
                    1.0,
                    if j == 0 { ny - 1 } else { j - 1 },
                    1.0,
                    if j + 1 == ny { 0 } else { j + 1 },
                )
            };
            let (rb, ra) = edge_rows(p, nx, ny, j, b, a, edges);
            periodic_row(nx, |im, i, ip| {
                let lx = c[ip] - 2.0 * c[i] + c[im];
                let ly = wa * (ra[i] - c[i]) + wb * (rb[i] - c[i]);
                o[i] = (lx + ly) * inv_h2;
            });
        }
    }

    fn solvers(&mut self, dt: f64) -> &mut Solvers {
        let p = self.params;
        let nu = p.viscosity / p.density;
        if self.solvers.as_ref().is_none_or(|s| s.dt != dt) {
            let beta = -0.5 * nu * dt;
            let (bc_u, bc_v, bc_p, v_rows) = match p.boundary {
                FluidBoundary::Periodic => (Rows::Periodic, Rows::Periodic, Rows::Periodic, p.ny),
                FluidBoundary::Sheared { .. } => {
                    (Rows::Sheared, Rows::Sheared, Rows::ShearedPoisson, p.ny)
                }
                FluidBoundary::Walls { .. } => {
                    (Rows::WallRows, Rows::WallNodes, Rows::Neumann, p.ny - 1)
                }
            };
            self.solvers = Some(Solvers {
                dt,
                helm_u: Spectral::new(p.nx, p.ny, p.h, 1.0, beta, bc_u),
                helm_v: Spectral::new(p.nx, v_rows, p.h, 1.0, beta, bc_v),
                poisson: Spectral::new(p.nx, p.ny, p.h, 0.0, 1.0, bc_p),
            });
        }
        self.solvers.as_mut().expect("built")
    }

    /// Advance the fluid by `dt` under the body force and the point forces.
    pub fn step(&mut self, dt: f64) {
        let p = self.params;
        let (nx, ny) = (p.nx, p.ny);
        let nu = p.viscosity / p.density;
        let (nu_len, nv_len) = (self.u.len(), self.v.len());
        let mut w = std::mem::take(&mut self.work);
        for (buf, len) in [
            (&mut w.adv_u, nu_len),
            (&mut w.lap_u, nu_len),
            (&mut w.ru, nu_len),
            (&mut w.adv_v, nv_len),
            (&mut w.lap_v, nv_len),
            (&mut w.vs, nv_len),
            (&mut w.phi, nx * ny),
            (&mut w.lap_phi, nx * ny),
        ] {
            buf.resize(len, 0.0);
        }
        // Lees-Edwards: the offset at the step's start, middle and end, and the rows beyond
        // the box at its start.
        let sheared = self.shear_rate().is_some();
        let (f_start, f_mid, f_end) = (
            self.shift_at(self.time),
            self.shift_at(self.time + 0.5 * dt),
            self.shift_at(self.time + dt),
        );
        if sheared {
            self.edges(&self.u, &self.v, f_start, &mut w.ghost);
        }
        self.advection(&self.u, &self.v, &mut w);
        let production = self.mean_shear_terms(&self.u, &self.v, &mut w);
        let g = &w.ghost;
        let (eu, ev) = match sheared {
            true => (
                Some((&g.u_below[..], &g.u_above[..])),
                Some((&g.v_below[..], &g.v_above[..])),
            ),
            false => (None, None),
        };
        self.laplacian_u(&self.u, eu, &mut w.lap_u);
        self.laplacian_v(&self.v, ev, &mut w.lap_v);
        let explicit = p.viscous == ViscousScheme::Explicit;
        if explicit {
            // N = advection - nu lap: the viscous term joins the Adams-Bashforth terms.
            for (n, l) in [(&mut w.adv_u, &w.lap_u), (&mut w.adv_v, &w.lap_v)] {
                n.iter_mut().zip(l.iter()).for_each(|(n, l)| *n -= nu * l);
            }
        }
        let first_step = self.n_u.is_empty();
        if first_step {
            self.n_u = w.adv_u.clone();
            self.n_v = w.adv_v.clone();
        }
        // The mean shear's term as Adams-Bashforth 2 applies it (the first step: its own).
        let production = sheared.then(|| {
            let last = match first_step {
                true => production,
                false => self.budget.last_production,
            };
            (1.5 * production - 0.5 * last, production)
        });
        if sheared {
            // The pressure's row below the box, at the middle of the step.
            let (nx, ny) = (p.nx, p.ny);
            let mut below = std::mem::take(&mut w.ghost.p_below);
            below.resize(nx, 0.0);
            self.shift_row(&self.p[(ny - 1) * nx..][..nx], -f_mid, &mut below);
            w.ghost.p_below = below;
        }
        // The predictor's right-hand sides: u^n + dt (-AB2 N - grad p / rho + nu/2 lap u^n +
        // f / rho), and the implicit half's wall terms (Crank-Nicolson; explicit: neither, the
        // viscous term being in N).
        let half_nu = if explicit { 0.0 } else { 0.5 * nu };
        let walls_now = self.wall_stress(&self.u);
        self.predict_u(&mut w, dt, half_nu);
        let (v_first, v_last) = self.predict_v(&mut w, dt, half_nu);
        std::mem::swap(&mut self.n_u, &mut w.adv_u);
        std::mem::swap(&mut self.n_v, &mut w.adv_v);
        if sheared {
            let s = self.solvers(dt);
            for s in [&mut s.helm_u, &mut s.helm_v, &mut s.poisson] {
                s.set_shift(f_end);
            }
        }
        if !explicit {
            let s = self.solvers(dt);
            s.helm_u.solve(&mut w.ru);
            s.helm_v.solve(&mut w.rv);
        }
        let walls_applied = match explicit {
            // Adams-Bashforth 2 of the last two steps' stress (the first step: its own).
            true => {
                let last = match first_step {
                    true => walls_now,
                    false => self.budget.last_walls,
                };
                [0, 1].map(|k| 1.5 * walls_now[k] - 0.5 * last[k])
            }
            // Crank-Nicolson: the mean of the step's start and its predictor's.
            false => {
                let predicted = self.wall_stress(&w.ru);
                [0, 1].map(|k| 0.5 * (walls_now[k] + predicted[k]))
            }
        };
        self.book(dt, walls_now, walls_applied, production);
        // u* = ru, v* = vs (wall rows zero).
        w.vs.fill(0.0);
        w.vs[v_first * nx..(v_last + 1) * nx].copy_from_slice(&w.rv);
        self.project(&mut w, dt, f_end);
        self.update_pressure(&mut w, dt, f_end);
        self.work = w;
        self.time += dt;
        self.steps += 1;
        self.refresh_nodes();
    }

    /// The predictor's right-hand sides of u into `w.ru` (see [`step`](Self::step)); `half_nu`
    /// is nu/2 for Crank-Nicolson, 0 for explicit viscosity.
    fn predict_u(&self, w: &mut Work, dt: f64, half_nu: f64) {
        let p = self.params;
        let (nx, ny, h) = (p.nx, p.ny, p.h);
        let (inv_rho, inv_h) = (1.0 / p.density, 1.0 / h);
        let walls = self.walls();
        let wall_term = half_nu * dt * 8.0 / 3.0 / (h * h);
        // The u forces' rows: after the bottom wall's node row between walls.
        let f_off = if self.ghost_rows() { nx } else { 0 };
        for j in 0..ny {
            let wall_u = match walls {
                Some((bottom, _)) if j == 0 => wall_term * bottom,
                Some((_, top)) if j == ny - 1 => wall_term * top,
                _ => 0.0,
            };
            let r = j * nx..(j + 1) * nx;
            let (pr, adv, old) = (
                &self.p[r.clone()],
                &w.adv_u[r.clone()],
                &self.n_u[r.clone()],
            );
            let (f, lap, u) = (
                &self.f_u[r.start + f_off..r.end + f_off],
                &w.lap_u[r.clone()],
                &self.u[r.clone()],
            );
            let ru = &mut w.ru[r];
            // The pressure gradient first, then a loop without neighbours: as one closure in
            // `periodic_row` this was not inlined (a call per cell, 17% of the fluid's step).
            let grad = &mut w.grad;
            grad.resize(nx, 0.0);
            periodic_row(nx, |im, i, _| grad[i] = (pr[i] - pr[im]) * inv_h);
            let rows = ru.iter_mut().zip(u).zip(adv.iter().zip(old));
            for ((((ru, u), (adv, old)), (f, lap)), gp) in rows.zip(f.iter().zip(lap)).zip(&*grad) {
                let a = 1.5 * adv - 0.5 * old;
                let fi = (p.body_force[0] + f) * inv_rho;
                *ru = u + dt * (-a - gp * inv_rho + half_nu * lap + fi) + wall_u;
            }
        }
    }

    /// The predictor's right-hand sides of v into `w.rv` (the rows between the walls' rows);
    /// the first and last row it covers.
    fn predict_v(&self, w: &mut Work, dt: f64, half_nu: f64) -> (usize, usize) {
        let p = self.params;
        let (nx, ny, h) = (p.nx, p.ny, p.h);
        let (inv_rho, inv_h) = (1.0 / p.density, 1.0 / h);
        let (walls, vr) = (self.walls(), self.v_rows());
        let (v_first, v_last) = if walls.is_some() {
            (1, ny - 1)
        } else {
            (0, vr - 1)
        };
        w.rv.resize((v_last + 1 - v_first) * nx, 0.0);
        let sheared = self.shear_rate().is_some();
        for j in v_first..=v_last {
            let (jc, jm) = (j % ny, if j == 0 { ny - 1 } else { j - 1 });
            let r = j * nx..(j + 1) * nx;
            let (pc, pm) = (&self.p[jc * nx..][..nx], &self.p[jm * nx..][..nx]);
            // Lees-Edwards: the row below the box, shifted (`w.ghost.p_below`, set by the step).
            let pm = if sheared && j == 0 {
                &w.ghost.p_below[..]
            } else {
                pm
            };
            let (adv, old, f) = (
                &w.adv_v[r.clone()],
                &self.n_v[r.clone()],
                &self.f_v[r.clone()],
            );
            let (lap, v) = (&w.lap_v[r.clone()], &self.v[r]);
            let rv = &mut w.rv[(j - v_first) * nx..][..nx];
            for i in 0..nx {
                let gp = (pc[i] - pm[i]) * inv_h;
                let a = 1.5 * adv[i] - 0.5 * old[i];
                let fi = (p.body_force[1] + f[i]) * inv_rho;
                rv[i] = v[i] + dt * (-a - gp * inv_rho + half_nu * lap[i] + fi);
            }
        }
        (v_first, v_last)
    }

    /// The projection: lap phi = div u* / dt, then u = u* - dt grad phi (u* in `w.ru`, v*
    /// in `w.vs`).
    fn project(&mut self, w: &mut Work, dt: f64, f_end: f64) {
        let (nx, ny, h) = (self.params.nx, self.params.ny, self.params.h);
        let inv_h = 1.0 / h;
        let (walls, vr) = (self.walls(), self.v_rows());
        // Projection: lap phi = div u* / dt (Lees-Edwards: with the shift at the step's end).
        let above = self.v_above(&w.vs, f_end);
        self.divergence(&w.ru, &w.vs, above.as_deref(), &mut w.phi);
        let scale = 1.0 / (h * dt);
        w.phi.iter_mut().for_each(|x| *x *= scale);
        self.solvers(dt).poisson.solve(&mut w.phi);
        let g = dt * inv_h;
        let phi = &w.phi;
        let phi_below = self.shear_rate().map(|_| {
            let mut b = vec![0.0; nx];
            self.shift_row(&phi[(ny - 1) * nx..][..nx], -f_end, &mut b);
            b
        });
        for j in 0..ny {
            let (ph, us) = (&phi[j * nx..][..nx], &w.ru[j * nx..][..nx]);
            let u = &mut self.u[j * nx..][..nx];
            periodic_row(nx, |im, i, _| u[i] = us[i] - g * (ph[i] - ph[im]));
        }
        for j in 0..vr {
            let row = &mut self.v[j * nx..][..nx];
            if walls.is_some() && (j == 0 || j == ny) {
                row.fill(0.0);
                continue;
            }
            let (jc, jm) = (j % ny, if j == 0 { ny - 1 } else { j - 1 });
            let (vs, pc, pm) = (
                &w.vs[j * nx..][..nx],
                &phi[jc * nx..][..nx],
                match (&phi_below, j) {
                    (Some(b), 0) => &b[..],
                    _ => &phi[jm * nx..][..nx],
                },
            );
            for i in 0..nx {
                row[i] = vs[i] - g * (pc[i] - pm[i]);
            }
        }
    }

    /// Book a step of `dt` in the budget: the body force over the box, the walls' stress
    /// applied (`walls`; `walls_now` from the step's own field, for the next step's history)
    /// and the point forces (the u nodes between the walls); Lees-Edwards: the mean shear's
    /// term as applied and as computed this step (`production`, sum over the u nodes).
    fn book(
        &mut self,
        dt: f64,
        walls_now: [f64; 2],
        walls: [f64; 2],
        production: Option<(f64, f64)>,
    ) {
        let p = self.params;
        let area = p.h * p.h;
        let off = if self.ghost_rows() { p.nx } else { 0 };
        let points = self.f_u[off..off + p.nx * p.ny].iter().sum::<f64>() * area;
        let mut driving = p.body_force[0] * area * (p.nx * p.ny) as f64;
        if let Some((applied, now)) = production {
            driving -= p.density * area * applied;
            self.budget.last_production = now;
        }
        let b = &mut self.budget;
        (b.driving, b.walls, b.points, b.last_walls) = (driving, walls, points, walls_now);
        b.impulse_driving += dt * driving;
        b.impulse_walls[0] += dt * walls[0];
        b.impulse_walls[1] += dt * walls[1];
        b.impulse_points += dt * points;
    }

    /// The pressure after the projection's phi (in `w.phi`).
    fn update_pressure(&mut self, w: &mut Work, dt: f64, f_end: f64) {
        let p = self.params;
        let nu = p.viscosity / p.density;
        let explicit = p.viscous == ViscousScheme::Explicit;
        // p^(n+1/2) = p^(n-1/2) + rho (phi - nu dt/2 lap phi) (phi is the kinematic pressure;
        // explicit viscosity: p^(n-1/2) + rho phi).
        if explicit {
            for (p_, ph) in self.p.iter_mut().zip(&w.phi) {
                *p_ += p.density * ph;
            }
        } else {
            let (nx, ny) = (p.nx, p.ny);
            let edges = self.row_shift.as_ref().map(|s| {
                let (mut b, mut a) = (vec![0.0; nx], vec![0.0; nx]);
                let (last, first) = (&w.phi[(ny - 1) * nx..][..nx], &w.phi[..nx]);
                s.shift_pair(last, -f_end, first, f_end, &mut b, &mut a);
                (b, a)
            });
            let edges = edges.as_ref().map(|(b, a)| (&b[..], &a[..]));
            self.laplacian_p(&w.phi, edges, &mut w.lap_phi);
            for ((p_, ph), l) in self.p.iter_mut().zip(&w.phi).zip(&w.lap_phi) {
                *p_ += p.density * (ph - 0.5 * nu * dt * l);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn channel(nx: usize, ny: usize, h: f64) -> NavierStokes {
        NavierStokes::new(FluidParams {
            nx,
            ny,
            h,
            density: 0.25,
            viscosity: 0.01,
            body_force: [1e-4, 0.0],
            boundary: FluidBoundary::Walls {
                bottom: 0.0,
                top: 0.0,
            },
            viscous: ViscousScheme::CrankNicolson,
        })
    }

    /// The coupling's batch pass ([`NavierStokes::drag`]) gives the bits of interpolating and
    /// spreading point by point, between walls and periodic, with points on nodes and half
    /// nodes (where the branchless choices flip), at the walls, a period off and farther off
    /// (the pass's redo); a point farther off sees the fluid of its image in the box.
    /// Points for the batch drag test: random ones over three periods (between walls, x only),
    /// the grid's nodes and cell centres, the walls' half-cell edges, a signed zero, points just
    /// beyond the walls.
    fn probe_points(
        rng: &mut rand_chacha::ChaCha8Rng,
        walls: bool,
        nx: usize,
        ny: usize,
        h: f64,
    ) -> Vec<Vec2> {
        use rand::RngExt;
        let (lx, ly) = (nx as f64 * h, ny as f64 * h);
        let mut pos: Vec<Vec2> = (0..400)
            .map(|_| {
                let y = if walls {
                    rng.random::<f64>() * ly
                } else {
                    (3.0 * rng.random::<f64>() - 1.0) * ly
                };
                Vec2::new((3.0 * rng.random::<f64>() - 1.0) * lx, y)
            })
            .collect();
        for (i, j) in [(0.0, 0.0), (0.5, 0.5), (3.0, 2.5), (9.5, 7.5), (10.0, 8.0)] {
            pos.push(Vec2::new(i * h, j * h));
        }
        pos.push(Vec2::new(0.25 * h, 0.25 * h));
        pos.push(Vec2::new(-0.3 * h, (ny as f64 - 0.2) * h));
        // The walls' half-cell edges, a signed zero, just beyond the walls (clamped).
        for (i, j) in [
            (2.2, 0.5),
            (4.7, ny as f64 - 0.5),
            (-0.0, -0.0),
            (6.1, -0.2),
        ] {
            pos.push(Vec2::new(i * h, j * h));
        }
        pos.push(Vec2::new(1.3 * h, ly + 0.3 * h));
        pos.push(Vec2::new(8.0 * h, 3.0 * h));
        pos
    }

    #[test]
    fn batch_drag_is_point_by_point() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let (nx, ny, h) = (10, 8, 1.5);
        let (lx, ly) = (nx as f64 * h, ny as f64 * h);
        let periodic = |ns: &mut NavierStokes| {
            ns.params.boundary = FluidBoundary::Periodic;
            *ns = NavierStokes::new(ns.params);
        };
        for walls in [true, false] {
            let mut ns = channel(nx, ny, h);
            if !walls {
                periodic(&mut ns);
            }
            let (kx, ky) = (std::f64::consts::TAU / lx, std::f64::consts::TAU / ly);
            ns.set_field(|p| {
                Vec2::new(
                    0.3 + (kx * p.x).sin() * (ky * p.y).cos(),
                    -0.2 * (kx * p.x).cos() + 0.1 * (ky * p.y).sin(),
                )
            });
            let pos = probe_points(&mut rng, walls, nx, ny, h);
            let far = [
                Vec2::new(7.3 * lx + 2.0, 5.0),
                Vec2::new(-4.0 * lx - 1.0, 3.0),
            ];
            // With points beyond a period (each point placed with its own check) and without
            // (between walls four at a time in lanes; 413 points, one placed alone).
            for with_far in [true, false] {
                let mut pos = pos.clone();
                if with_far {
                    pos.extend(far);
                }
                let vel: Vec<Vec2> = (0..pos.len())
                    .map(|_| Vec2::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5))
                    .collect();
                let gamma = |i: usize| 0.1 + 0.01 * (i % 3) as f64;
                let mut out = vec![Vec2::zeros(); pos.len()];
                let mut forces = PointForces::default();
                ns.drag(&pos, &vel, gamma, None, &mut out, &mut forces);
                let mut one = ns.clone();
                one.clear_point_forces();
                for (i, (x, v)) in pos.iter().zip(&vel).enumerate() {
                    let u = ns.velocity_at(*x);
                    let g = gamma(i);
                    let f = Vec2::new(g * (u.x - v.x), g * (u.y - v.y));
                    assert_eq!(out[i], f, "point {i} at {x:?} (walls {walls})");
                    one.add_point_force(*x, -f);
                }
                // The batch gives the walls' rows' shares to the interior (the fold).
                one.fold_own_wall_shares();
                assert_eq!((&forces.u, &forces.v), (&one.f_u, &one.f_v));
            }
            for x in far {
                let image = Vec2::new(x.x - (x.x / lx).floor() * lx, x.y);
                let (a, b) = (ns.velocity_at(x), ns.velocity_at(image));
                assert!((a - b).norm() < 1e-12, "{x:?}: {a:?} against {b:?}");
            }
        }
    }

    /// A checkpoint keeps its viscous scheme: one written before the key existed reads as
    /// Crank-Nicolson, and a fluid of the other scheme refuses it with the key to set.
    #[test]
    fn a_checkpoint_keeps_its_viscous_scheme() {
        let cn = channel(6, 5, 1.0);
        let mut json: serde_json::Value = serde_json::to_value(&cn).unwrap();
        json["params"].as_object_mut().unwrap().remove("viscous");
        let old: NavierStokes = serde_json::from_value(json).unwrap();
        assert_eq!(old.params.viscous, ViscousScheme::CrankNicolson);
        let mut explicit = NavierStokes::new(FluidParams {
            viscous: ViscousScheme::Explicit,
            ..cn.params
        });
        let e = explicit.restore(old).unwrap_err();
        assert!(
            e.contains("fluid.viscous_scheme = \"crank_nicolson\" to continue"),
            "{e}"
        );
        let mut same = channel(6, 5, 1.0);
        same.restore(cn.clone()).unwrap();
    }

    /// Point forces spread with the interpolation's weights: the nodes' forces sum to the force
    /// (away from the walls), and the weights reproduce a linear field exactly.
    #[test]
    fn spreading_is_the_transpose_of_interpolation() {
        let mut ns = channel(10, 8, 1.5);
        let f = Vec2::new(0.3, -0.7);
        let x = Vec2::new(4.2, 5.1);
        ns.add_point_force(x, f);
        let h2 = 1.5 * 1.5;
        let total = Vec2::new(
            ns.f_u.iter().sum::<f64>() * h2,
            ns.f_v.iter().sum::<f64>() * h2,
        );
        let (lo, hi) = (&ns.f_u[..10], &ns.f_u[90..]);
        assert!(
            lo.iter().chain(hi).all(|&f| f == 0.0),
            "no share for the walls' rows"
        );
        assert!((total - f).norm() < 1e-15, "{total:?}");
        ns.set_field(|p| Vec2::new(0.1 * p.y + 0.3, 0.0));
        let u = ns.velocity_at(x);
        assert!((u.x - (0.1 * x.y + 0.3)).abs() < 1e-14, "{u:?}");
    }
}
