//! The self-induced velocity of a point force on the grid: what a disk's own drag reaction does
//! to the fluid velocity interpolated at the disk, removed so that the disk feels the model's
//! drag 6 pi eta r (u~ - v), u~ the fluid's velocity without the disk's own disturbance
//! (`fluid.coupling = "undisturbed"`; `"uncorrected"`, the default, keeps the interpolated
//! velocity, as Kalthoff and Schwarzer's and the paper's two-way coupling does).
//!
//! ## Why a correction, and why this one
//!
//! A point force F spread bilinearly onto the staggered grid moves the fluid at the point by
//! about F dt / (rho h^2) per step, and the momentum stays there for the time h^2 / nu it takes
//! to diffuse out of a cell (in the paper's channel 330 time units, 2200 steps; a big disk's
//! drag relaxes in m / (6 pi eta r) = 18.6). A disk thus drags its own cells along and feels a
//! drag toward its own wake: measured before this correction, 5-8% of 6 pi eta r for a big
//! disk and 17-25% for a small one, changing with the grid. In 2D the disturbance does not
//! settle (the Stokes paradox: a steady point force's velocity grows as the logarithm of the
//! domain), so the correction must follow the disturbance in time, not only its steady value.
//!
//! The fluid's response is linear in the point forces while the disturbance is small (the
//! advection is second order in it), so the disk's own disturbance is a convolution of its
//! force history with the grid's impulse response:
//!
//! u_self(t_n) = sum_{k < n} I(x_n) R(t_n - t_k) S(x_k) F_k dt,
//!
//! with S the spreading (per unit area), I the interpolation and R the discrete unsteady
//! Stokes response of this grid, box and boundaries. For a point that stays in its cell (the
//! disk moves with the fluid, and its disturbance is carried along with it), S(x_k) = S(x_n),
//! and because the interpolation is bilinear the response is a quadratic form in the point's
//! weights over the four nodes around it: with w the interpolation and s the spreading weights
//! (s = w, except that a share on a wall's node goes to the interior node of its column),
//! u_self = sum_{a, b} w_a s_b R_ab(t) * F dt / (rho h^2), and R_ab depends only on whether a and
//! b are the same node, horizontal, vertical or diagonal neighbours, and on their rows (walls;
//! in a periodic box on nothing). These functions of tau = nu t / h^2 are *measured* on a copy
//! of the run's own grid when the fluid is built: a unit impulse on one node per row, the
//! unforced linear fluid stepped (Crank-Nicolson, steps growing from tau = 0.002 to the box's
//! diffusion time), the responses at the node and its neighbours read off (a periodic box's
//! uniform part, the disks' and fluid's common velocity, left out: it is not a disturbance).
//! So the correction is exact for this grid, box and walls for a disk that stays put, and
//! needs no assumption about the kernel's shape; in a large box the functions follow the
//! continuum's 1 / (8 pi tau) (the 2D unsteady Stokeslet at its own point, checked in the tests).
//!
//! The history is kept in [`MODES`] exponential modes per disk: each function is fitted by
//! least squares as sum_j c_j exp(-mu_j tau), rates log-spaced from the box's diffusion time
//! to tau = 0.005, and the mode j of disk i holds M_j = sum_k exp(-mu_j (tau_n - tau_k)) F_k dt,
//! updated once per particle step (after the coupling takes the force). The disk's self-induced
//! velocity at step n is then sum_pairs (w s)_pair sum_j c_pair,j M_j / (rho h^2).
//!
//! What it does not yet do: follow a disk pulled steadily through the fluid. A disk pulled by a
//! constant force F through the periodic 80 x 40 box (h = 4, big disk, 40 drag times) should
//! settle at F / (6 pi eta r) relative to the fluid's mean; it settles at -0.74 of it. Measured
//! by [`probe`] (examples/self_velocity.rs; the table in docs/navier-stokes.md): in 2D the
//! disturbance at the disk is 1.1 to 14 times the slip F / gamma, so the slip's error is that
//! multiple of the estimate's relative error; in the linear regime the estimate is within 0.3%
//! for a point that stays with its wake and 2-11% off for one that slips 0.01 steadily (the
//! fall-off below, per mode); and at the model's force a big disk's disturbance has a Reynolds
//! number of 3.5 to 9 and carries itself away from the disk, 25-28% below the linear response,
//! which a correction linear in the force history cannot follow. A lone disk kicked into fluid
//! at rest, whose force falls off before its disturbance grows, travels the model's distance
//! within 3.3% (big and small disk, h = 1, 4, 8; tests/coupling.rs), against 2.6 to 3.5 times
//! it uncorrected. Hence not the default.
//!
//! And not for two disks or more: in 2D the response G(d) at another disk's distance is large
//! enough that the pair's mobility [[1 / gamma_1, G], [G, 1 / gamma_2]] is not positive for
//! lanes' radii ([`pair_response`]; measured: two disks pulled apart close in,
//! examples/pulled_disk.rs), so `lanes::recipe::check_coupling` refuses the coupling for a
//! system with such a pair.
//!
//! What it neglects besides: the off-diagonal response (an x force's v disturbance; zero where the
//! point is symmetric in its cell, measured at most 3% of the diagonal), the motion of a disk
//! across cells within the memory of its disturbance (the current weights stand for the past
//! ones), and advection of the disturbance relative to the disk.

use super::{FluidBoundary, FluidParams, NavierStokes, ViscousScheme};
use crate::boundary::Vec2;
use serde::{Deserialize, Serialize};

/// Exponential modes of the history.
pub const MODES: usize = 16;

/// The six node-pair functions of a block of four nodes (lower row `lo`, upper `hi`): the same
/// node in `lo` and in `hi`, the horizontal neighbour in `lo` and in `hi`, the vertical and the
/// diagonal neighbour.
const PAIRS: usize = 6;

/// Which coupling a solved fluid uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Coupling {
    /// The drag toward the velocity without the disk's own disturbance (this module).
    Undisturbed,
    /// The drag toward the interpolated velocity, the disk's own disturbance included (the
    /// default: the correction holds for a disk that stays near its own wake, not yet for one
    /// that slips steadily away from it; see the module doc).
    #[default]
    Uncorrected,
    /// The drag toward the velocity filtered over a kernel of physical width
    /// (`fluid.filter_width`), its reaction spread with the same kernel (`fluid::filter`).
    Filtered,
}

impl Coupling {
    pub fn name(self) -> &'static str {
        match self {
            Coupling::Undisturbed => "undisturbed",
            Coupling::Uncorrected => "uncorrected",
            Coupling::Filtered => "filtered",
        }
    }
}

/// The measured response of one lattice (u or v): per lower node row of a block, the fitted
/// coefficients of the six pair functions.
#[derive(Debug, Clone, PartialEq)]
struct Lattice {
    coeffs: Vec<[[f64; MODES]; PAIRS]>,
    /// Rows of nodes (u between walls: with the walls' rows; v between walls: with the walls').
    rows: usize,
}

/// What the grid's responses give: the modes' rates and decays and both lattices' fitted
/// coefficients (measured once per grid and time step, shared).
#[derive(Debug, Clone, PartialEq)]
pub struct Tables {
    rates: [f64; MODES],
    /// exp(-mu_j dtau) over one particle step.
    decay: [f64; MODES],
    u: Lattice,
    v: Lattice,
    /// 1 / (rho h^2).
    scale: f64,
    /// The particle step dt (a force's impulse is F dt).
    dt: f64,
    nx: usize,
    walls: bool,
    /// The largest error of the fits, relative to the response at its own node at tau -> 0.
    pub fit_error: f64,
    /// w_j^2 = h^2 (1/3 + 2 / mu_j): the variance per direction of the disturbance at the
    /// mode's lag h^2 / (nu mu_j) as the interpolation sees it, a bilinear deposit's (its
    /// spreading's and interpolation's variances, h^2/6 each) diffused for that time (2 nu t).
    width2: [f64; MODES],
    /// The cell side (the slip's origin moves on by whole steps of it).
    h: f64,
}

/// One disk's memory of its own disturbance: where it is relative to the fluid (its slip, the
/// integral of v - u~), and per mode the decayed sums of its impulses I = F dt on the fluid
/// and of their products with the slip at the time: A = sum I, B = sum I (x) s, C = sum I |s|^2
/// (A the x and y of I; B the four products; C two), from which a deposit at slip s_k seen
/// from slip s is weighed by 1 - |s - s_k|^2 / (2 w_j^2) (the disturbance's Gaussian fall-off
/// over the distance the disk has slipped away from it, to second order).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Memory {
    pub slip: [f64; 2],
    /// [A_x, A_y, B_xx, B_xy, B_yx, B_yy, C_x, C_y] per mode.
    pub modes: [[f64; 8]; MODES],
}

impl Default for Memory {
    fn default() -> Self {
        Memory {
            slip: [0.0; 2],
            modes: [[0.0; 8]; MODES],
        }
    }
}

/// The self-induced velocity of every disk's own drag reaction (see the module doc).
#[derive(Debug, Clone, PartialEq)]
pub struct SelfInduced {
    pub tables: std::sync::Arc<Tables>,
    /// Per disk.
    pub history: Vec<Memory>,
}

impl std::ops::Deref for SelfInduced {
    type Target = Tables;
    fn deref(&self) -> &Tables {
        &self.tables
    }
}

/// An impulse's response: (tau, the six readings) after each step.
type Response = Vec<(f64, [f64; 6])>;

/// The grid `params` without its driving: no body force, walls at rest (the responses do not
/// depend on them).
fn unforced(params: &FluidParams) -> FluidParams {
    let mut p = *params;
    p.body_force = [0.0, 0.0];
    if let FluidBoundary::Walls { .. } = p.boundary {
        p.boundary = FluidBoundary::Walls {
            bottom: 0.0,
            top: 0.0,
        };
    }
    p
}

/// A unit impulse on one node, the linear fluid's response read at the node and its
/// neighbours: (tau, [same, right, up, up-right, down, down-right]) after each step.
fn impulse_response(params: &FluidParams, component: usize, row: usize, tau_end: f64) -> Response {
    let mut p = unforced(params);
    p.viscous = ViscousScheme::CrankNicolson;
    let mut ns = NavierStokes::new(p);
    let (nx, ny, h) = (p.nx, p.ny, p.h);
    let nu = p.viscosity / p.density;
    let walls = matches!(p.boundary, FluidBoundary::Walls { .. });
    let i0 = nx / 2;
    let eps = 1e-6;
    let mut dt = 0.002 * h * h / nu;
    // The impulse eps over the first step, as a force per unit area on the node.
    let f = eps / (dt * h * h);
    match component {
        // f_u between walls has a row for each wall below and above.
        0 => ns.f_u[(row + usize::from(walls)) * nx + i0] = f,
        _ => ns.f_v[row * nx + i0] = f,
    }
    ns.step(dt);
    ns.clear_point_forces();
    let mean = match walls {
        true => 0.0,
        false => eps / (p.density * nx as f64 * ny as f64 * h * h),
    };
    let rows = match (component, walls) {
        (1, true) => ny + 1,
        _ => ny,
    };
    let read = |ns: &NavierStokes, r: isize, di: usize| -> f64 {
        let field = if component == 0 { &ns.u } else { &ns.v };
        let r = match walls {
            true if r < 0 || r >= rows as isize => return 0.0,
            true => r as usize,
            false => r.rem_euclid(rows as isize) as usize,
        };
        (field[r * nx + (i0 + di) % nx] - mean) * p.density * h * h / eps
    };
    let mut out = vec![];
    let mut t = dt;
    loop {
        let r = row as isize;
        out.push((
            nu * t / (h * h),
            [
                read(&ns, r, 0),
                read(&ns, r, 1),
                read(&ns, r + 1, 0),
                read(&ns, r + 1, 1),
                read(&ns, r - 1, 0),
                read(&ns, r - 1, 1),
            ],
        ));
        if nu * t / (h * h) > tau_end {
            return out;
        }
        dt *= STEP_GROWTH;
        ns.step(dt);
        t += dt;
    }
}

/// Least-squares coefficients of sum_j c_j exp(-mu_j tau) for the samples, weighted evenly in
/// log tau; and the largest error at the samples.
fn fit(rates: &[f64; MODES], samples: &[(f64, f64)]) -> ([f64; MODES], f64) {
    let mut a = [[0.0; MODES]; MODES];
    let mut b = [0.0; MODES];
    for (k, &(tau, y)) in samples.iter().enumerate() {
        // d(ln tau) about the sample.
        let lo = samples[k.saturating_sub(1)].0;
        let hi = samples[(k + 1).min(samples.len() - 1)].0;
        let w = 0.5 * (hi / lo).ln().max(1e-3);
        let e: [f64; MODES] = std::array::from_fn(|j| (-rates[j] * tau).exp());
        for i in 0..MODES {
            b[i] += w * e[i] * y;
            for j in 0..MODES {
                a[i][j] += w * e[i] * e[j];
            }
        }
    }
    let ridge = 1e-12 * (0..MODES).map(|i| a[i][i]).sum::<f64>();
    for (i, row) in a.iter_mut().enumerate() {
        row[i] += ridge;
    }
    let c = cholesky_solve(a, b);
    let err = (samples.iter())
        .map(|&(tau, y)| {
            let m: f64 = (0..MODES).map(|j| c[j] * (-rates[j] * tau).exp()).sum();
            (m - y).abs()
        })
        .fold(0.0, f64::max);
    (c, err)
}

/// Solve a x = b for a symmetric positive definite a.
fn cholesky_solve(a: [[f64; MODES]; MODES], b: [f64; MODES]) -> [f64; MODES] {
    let mut l = [[0.0; MODES]; MODES];
    for i in 0..MODES {
        for j in 0..=i {
            let s: f64 = (0..j).map(|k| l[i][k] * l[j][k]).sum();
            l[i][j] = match i == j {
                true => (a[i][i] - s).max(1e-300).sqrt(),
                false => (a[i][j] - s) / l[j][j],
            };
        }
    }
    let mut y = [0.0; MODES];
    for i in 0..MODES {
        let s: f64 = (0..i).map(|k| l[i][k] * y[k]).sum();
        y[i] = (b[i] - s) / l[i][i];
    }
    let mut x = [0.0; MODES];
    for i in (0..MODES).rev() {
        let s: f64 = (i + 1..MODES).map(|k| l[k][i] * x[k]).sum();
        x[i] = (y[i] - s) / l[i][i];
    }
    x
}

impl SelfInduced {
    /// The correction for this grid and particle step: its tables measured once per process
    /// (validating a config builds its fluid too), the history empty; or why the grid's
    /// response is not measured (more than [`MEASURE_LIMIT`] cell updates).
    pub fn cached(params: &FluidParams, dt: f64) -> Result<SelfInduced, String> {
        let cost = Tables::measure_cost(params);
        if cost > MEASURE_LIMIT {
            return Err(format!(
                "measuring the {} x {} grid's response would take {cost:.1e} cell updates (allowed {MEASURE_LIMIT:.0e}, about half a minute): choose a coarser fluid.grid_spacing or fluid.coupling = \"uncorrected\"",
                params.nx, params.ny
            ));
        }
        type Cache = Vec<(FluidParams, f64, std::sync::Arc<Tables>)>;
        static CACHE: std::sync::Mutex<Cache> = std::sync::Mutex::new(vec![]);
        // The response does not depend on the driving or on the walls' speeds.
        let key = unforced(params);
        let mut cache = CACHE.lock().unwrap_or_else(|p| p.into_inner());
        let tables = match cache.iter().find(|(p, d, _)| *p == key && *d == dt) {
            Some((_, _, t)) => t.clone(),
            None => {
                let t = std::sync::Arc::new(Tables::measure(&key, dt));
                cache.push((key, dt, t.clone()));
                t
            }
        };
        Ok(SelfInduced {
            tables,
            history: vec![],
        })
    }
}

/// The most cell updates [`Tables::measure`] may take (about 30 s on one core of a 2-core AMD
/// EPYC host: the 88 x 44 channel's 4.6e7 took 3.8 s); a finer grid is refused.
pub const MEASURE_LIMIT: f64 = 4e8;

/// The impulse's steps: from tau = 0.002 growing by this factor.
const STEP_GROWTH: f64 = 1.06;

/// The grid's responses to an impulse in each of the `interior` node rows of `component`
/// (`rows` rows in all; by the field's own row index), measured to `tau_end`.
fn row_responses(
    params: &FluidParams,
    component: usize,
    rows: usize,
    interior: &[usize],
    tau_end: f64,
) -> Vec<Option<Response>> {
    let walls = matches!(params.boundary, FluidBoundary::Walls { .. });
    // The responses of an impulse in each interior row (by the field's own row index).
    let field_row = |r: usize| if component == 0 && walls { r - 1 } else { r };
    // Between walls the grid is symmetric about the centre line (an impulse in row r is
    // the mirror of one in row rows - 1 - r, up and down exchanged; v's sign flips with
    // the impulse's): half the rows are measured.
    let mut by_row: Vec<Option<Response>> = vec![None; rows];
    for &r in interior {
        let mirror = rows - 1 - r;
        by_row[r] = match (walls, mirror < r) {
            (true, true) => by_row[mirror].as_ref().map(|resp| {
                (resp.iter())
                    .map(|&(t, [a, b, c, d, e, f])| (t, [a, b, e, f, c, d]))
                    .collect()
            }),
            _ => Some(impulse_response(params, component, field_row(r), tau_end)),
        };
    }
    by_row
}

impl Tables {
    /// The box's diffusion time in tau = nu t / h^2: past it the disturbance has left (walls)
    /// or spread evenly (periodic, where the even part is the common velocity).
    fn tau_end(params: &FluidParams) -> f64 {
        (params.nx.max(params.ny) as f64).powi(2)
    }

    /// The cell updates [`measure`](Self::measure) takes: grid cells times impulse steps times
    /// the rows measured (between walls half of u's and v's interior rows, else one each).
    pub fn measure_cost(params: &FluidParams) -> f64 {
        let (nx, ny) = (params.nx as f64, params.ny as f64);
        // The steps' times grow geometrically from 0.002: sum 0.002 g^k up to tau_end.
        let steps = (Self::tau_end(params) / 0.002 * (STEP_GROWTH - 1.0) + 1.0).ln()
            / STEP_GROWTH.ln()
            + 2.0;
        let rows = match params.boundary {
            FluidBoundary::Walls { .. } => ny.max(1.0),
            FluidBoundary::Periodic | FluidBoundary::Sheared { .. } => 2.0,
        };
        nx * ny * steps * rows
    }

    /// Measure the grid's own responses (see the module doc) for particle steps of `dt`.
    pub fn measure(params: &FluidParams, dt: f64) -> Tables {
        let (nx, ny, h) = (params.nx, params.ny, params.h);
        let nu = params.viscosity / params.density;
        let walls = matches!(params.boundary, FluidBoundary::Walls { .. });
        let tau_end = Self::tau_end(params);
        let (tau_lo, tau_hi) = (0.005, tau_end);
        let rates: [f64; MODES] = std::array::from_fn(|j| {
            let f = j as f64 / (MODES - 1) as f64;
            (1.0 / tau_lo) * (tau_lo / tau_hi).powf(f)
        });
        let dtau = nu * dt / (h * h);
        let decay = rates.map(|mu| (-mu * dtau).exp());
        let mut fit_error = 0.0f64;
        let mut lattice = |component: usize| -> Lattice {
            // Node rows: u between walls has the walls' rows below and above (which do not
            // move), v between walls its own first and last rows on the walls.
            let (rows, interior): (usize, Vec<usize>) = match (component, walls) {
                (0, true) => (ny + 2, (1..=ny).collect()),
                (_, true) => (ny + 1, (1..ny).collect()),
                _ => (ny, vec![0]),
            };
            let by_row = row_responses(params, component, rows, &interior, tau_end);
            let blocks = if walls { rows - 1 } else { 1 };
            let mut coeffs = vec![[[0.0; MODES]; PAIRS]; blocks];
            for (lo, c) in coeffs.iter_mut().enumerate() {
                let hi = lo + 1;
                let (rl, rh) = match walls {
                    true => (by_row[lo].as_ref(), by_row[hi].as_ref()),
                    false => (by_row[0].as_ref(), by_row[0].as_ref()),
                };
                // same lo, same hi, horizontal lo, horizontal hi, vertical, diagonal (the last
                // two of the lower row's impulse read one row up; none with a wall row, whose
                // nodes do not move).
                let both = rl.is_some() && rh.is_some();
                let pick = [
                    (rl, 0),
                    (rh, 0),
                    (rl, 1),
                    (rh, 1),
                    (rl.filter(|_| both), 2),
                    (rl.filter(|_| both), 3),
                ];
                for (p, (resp, k)) in pick.into_iter().enumerate() {
                    let Some(resp) = resp else { continue };
                    let samples: Vec<(f64, f64)> = resp.iter().map(|(t, r)| (*t, r[k])).collect();
                    let (cj, err) = fit(&rates, &samples);
                    let r0 = resp[0].1[0].abs().max(1e-300);
                    fit_error = fit_error.max(err / r0);
                    c[p] = cj;
                }
            }
            Lattice { coeffs, rows }
        };
        let u = lattice(0);
        let v = lattice(1);
        let width2 = rates.map(|mu| h * h * (1.0 / 3.0 + 2.0 / mu));
        Tables {
            rates,
            decay,
            u,
            v,
            scale: 1.0 / (params.density * h * h),
            dt,
            nx,
            walls,
            fit_error,
            width2,
            h,
        }
    }

    /// The coefficients of one lattice's component for a disk with the nodes `k` and
    /// interpolation weights `w` (in the order lower left, lower right, upper left, upper
    /// right): sum over the pairs of nodes of w_a s_b c_pair,j, per mode.
    #[inline(always)]
    fn coefficients(&self, lat: &Lattice, k: [usize; 4], w: [f64; 4]) -> [f64; MODES] {
        let (lo, block) = match self.walls {
            true => {
                let lo = k[0] / self.nx;
                (lo, lo.min(lat.coeffs.len() - 1))
            }
            false => (0, 0),
        };
        // Spreading weights: a wall row's share to the interior node of its column.
        let mut s = w;
        if self.walls {
            if lo == 0 {
                (s[2], s[3], s[0], s[1]) = (w[2] + w[0], w[3] + w[1], 0.0, 0.0);
            }
            if lo + 1 == lat.rows - 1 {
                (s[0], s[1], s[2], s[3]) = (w[0] + w[2], w[1] + w[3], 0.0, 0.0);
            }
        }
        let pair = [
            w[0] * s[0] + w[1] * s[1],
            w[2] * s[2] + w[3] * s[3],
            w[0] * s[1] + w[1] * s[0],
            w[2] * s[3] + w[3] * s[2],
            w[0] * s[2] + w[2] * s[0] + w[1] * s[3] + w[3] * s[1],
            w[0] * s[3] + w[3] * s[0] + w[1] * s[2] + w[2] * s[1],
        ];
        let c = &lat.coeffs[block];
        std::array::from_fn(|j| {
            pair[0] * c[0][j]
                + pair[1] * c[1][j]
                + pair[2] * c[2][j]
                + pair[3] * c[3][j]
                + pair[4] * c[4][j]
                + pair[5] * c[5][j]
        })
    }

    /// The modes' rates mu_j (per unit tau).
    pub fn rates(&self) -> &[f64; MODES] {
        &self.rates
    }
}

/// What of a mode's deposits (impulse sum `a`, its first moment `b` and second `c` about the
/// slip's origin) reaches a disk at slip `s`: the deposits as one blob at their centroid
/// b / a with their spread sigma^2 = (c / a - |b / a|^2) / 2 per direction, widened by the
/// mode's own width w^2 (`w2`, per direction), seen at distance d from the centroid as
/// a / ((1 + sigma^2 / w^2) (1 + d^2 / (2 W^2))), W^2 = w^2 + sigma^2: the Gaussian blob's
/// peak a w^2 / W^2 and fall-off exp(-d^2 / (2 W^2)) to second order in d and sigma, but
/// bounded and positive at any distance (a disk that slips steadily away from its wake, as a
/// pulled one does, leaves it behind instead of seeing a second-order term grow without
/// bound), and without the exponential's cost.
///
/// With one division: W^2 (1 + d^2 / (2 W^2)) = w^2 + sigma^2 + d^2 / 2, and multiplied
/// through by a^2, sigma^2 a^2 = max(c a - |b|^2, 0) / 2 and d^2 a^2 = |a s - b|^2, so the
/// value is a^3 w^2 / (a^2 w^2 + (max(c a - |b|^2, 0) + |a s - b|^2) / 2). (Measured:
/// the correction's two divisions per mode took most of a coupled step.)
#[inline(always)]
fn seen(a: f64, b: [f64; 2], c: f64, s: [f64; 2], w2: f64) -> f64 {
    let a2 = a * a;
    let spread = (c * a - (b[0] * b[0] + b[1] * b[1])).max(0.0);
    let (dx, dy) = (a * s[0] - b[0], a * s[1] - b[1]);
    let value = a2 * a * w2 / (a2 * w2 + 0.5 * (spread + dx * dx + dy * dy));
    // (A select, not a branch, so that the modes' loop vectorises; a = 0 may give 0 / 0.)
    if a == 0.0 { 0.0 } else { value }
}

impl SelfInduced {
    /// Disk `i`'s self-induced velocity at the stencil (u nodes and weights, v nodes and
    /// weights).
    #[inline]
    pub fn velocity(
        &self,
        i: usize,
        ku: [usize; 4],
        wu: [f64; 4],
        kv: [usize; 4],
        wv: [f64; 4],
    ) -> Vec2 {
        let Some(m) = self.history.get(i) else {
            return Vec2::zeros();
        };
        let t = &*self.tables;
        let (cu, cv) = (t.coefficients(&t.u, ku, wu), t.coefficients(&t.v, kv, wv));
        // Every mode's share first (independent: the loop vectorises), then the two sums.
        let (mut seen_x, mut seen_y) = ([0.0; MODES], [0.0; MODES]);
        for j in 0..MODES {
            let [ax, ay, bxx, bxy, byx, byy, cx, cy] = m.modes[j];
            let w2 = t.width2[j];
            seen_x[j] = seen(ax, [bxx, bxy], cx, m.slip, w2);
            seen_y[j] = seen(ay, [byx, byy], cy, m.slip, w2);
        }
        let dot = super::dot;
        Vec2::new(dot(&cu, &seen_x) * t.scale, dot(&cv, &seen_y) * t.scale)
    }

    /// Take this step's forces of the disks on the fluid (minus their drag, the drag's
    /// coefficient `gamma(i)` of disk i) into their memories: each disk's slip moves on by
    /// (v - u~) dt = -F_drag dt / gamma, and each mode becomes exp(-mu_j dtau) (M_j + its
    /// impulse's terms).
    pub fn deposit(
        &mut self,
        force_on_fluid: impl ExactSizeIterator<Item = Vec2>,
        gamma: impl Fn(usize) -> f64,
    ) {
        let n = force_on_fluid.len();
        if self.history.len() != n {
            self.history = vec![Memory::default(); n];
        }
        let t = &*self.tables;
        for (i, (m, f)) in self.history.iter_mut().zip(force_on_fluid).enumerate() {
            let [sx, sy] = m.slip;
            let s2 = sx * sx + sy * sy;
            let (ix, iy) = (f.x * t.dt, f.y * t.dt);
            let terms = [ix, iy, ix * sx, ix * sy, iy * sx, iy * sy, ix * s2, iy * s2];
            for (mode, d) in m.modes.iter_mut().zip(t.decay) {
                for (a, b) in mode.iter_mut().zip(terms) {
                    *a = d * (*a + b);
                }
            }
            let g = gamma(i);
            if g > 0.0 {
                m.slip = [sx + ix / g, sy + iy / g];
            }
            // The origin follows the disk when it has slipped a cell away from it (exact:
            // the moments translate with it).
            if m.slip[0].abs().max(m.slip[1].abs()) > t.h {
                let c = m.slip;
                for mode in m.modes.iter_mut() {
                    let [ax, ay, bxx, bxy, byx, byy, cx, cy] = *mode;
                    let cc = c[0] * c[0] + c[1] * c[1];
                    *mode = [
                        ax,
                        ay,
                        bxx - c[0] * ax,
                        bxy - c[1] * ax,
                        byx - c[0] * ay,
                        byy - c[1] * ay,
                        cx - 2.0 * (c[0] * bxx + c[1] * bxy) + cc * ax,
                        cy - 2.0 * (c[0] * byx + c[1] * byy) + cc * ay,
                    ];
                }
                m.slip = [0.0, 0.0];
            }
        }
    }

    /// Follow a renumbering of the disks (`order[k]` is the old index of the new disk k).
    pub fn reorder(&mut self, order: &[u32]) {
        if self.history.len() == order.len() {
            self.history = order.iter().map(|&k| self.history[k as usize]).collect();
        }
    }
}

/// What a probe of the correction measures at one time: the point's own disturbance (the
/// interpolated velocity less the fluid's mean, exact with nothing else in a periodic box) and
/// the correction's estimate of it, both along the force (x).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Probe {
    pub t: f64,
    pub truth: f64,
    pub estimate: f64,
}

/// The correction against the truth: a constant point force `force` (x) on the periodic fluid
/// `params` at rest, its point carried at the fluid's mean velocity plus a constant `slip` (x)
/// for particle steps of `dt` to the time `t_end`; the disturbance at the point is then the
/// point's own, which the correction estimates from the force's history. Read at times
/// growing by half from `dt` on. (A force small enough that its disturbance's Reynolds number
/// is far below 1 tests the linear response the correction assumes; the model's forces and a
/// slip test how far the assumption holds: the module doc.)
pub fn probe(params: &FluidParams, dt: f64, force: f64, slip: f64, t_end: f64) -> Vec<Probe> {
    let mut p = *params;
    p.boundary = FluidBoundary::Periodic;
    p.body_force = [0.0, 0.0];
    let mut ns = NavierStokes::new(p);
    let Ok(mut c) = SelfInduced::cached(&p, dt) else {
        return vec![];
    };
    let (lx, ly) = (p.nx as f64 * p.h, p.ny as f64 * p.h);
    let mass = p.density * lx * ly;
    let f = Vec2::new(force, 0.0);
    // The history's slip moves on by F dt / g = slip dt.
    let g = if slip > 0.0 { force / slip } else { 0.0 };
    let mut x = Vec2::new(0.503 * lx, 0.517 * ly);
    let (mut forces, mut out) = (super::PointForces::default(), [Vec2::zeros()]);
    let (mut next, mut probes) = (dt, vec![]);
    let steps = (t_end / dt).ceil() as u64;
    for n in 0..=steps {
        let t = n as f64 * dt;
        if t >= next {
            // The estimate: a drag with gamma 1 on a point at rest is u - u_self.
            ns.drag(
                &[x],
                &[Vec2::zeros()],
                |_| 1.0,
                Some(&c),
                &mut out,
                &mut forces,
            );
            let u = ns.velocity_at(x);
            probes.push(Probe {
                t,
                truth: u.x - ns.momentum().x / mass,
                estimate: u.x - out[0].x,
            });
            next *= 1.5;
        }
        ns.clear_point_forces();
        ns.add_point_force(x, f);
        ns.step(dt);
        c.deposit([f].into_iter(), |_| g);
        x += (ns.momentum() / mass + Vec2::new(slip, 0.0)) * dt;
        x.x = x.x.rem_euclid(lx);
    }
    probes
}

/// The steady velocity a constant x point force gives the fluid at a distance `d` from it, per
/// unit force: G(d), the largest of the longitudinal (offset along x) and the transverse (along
/// y) response, measured on a copy of the grid `params` (the linear fluid, Crank-Nicolson, the
/// steps growing from nu dt / h^2 = 0.002 to the box's diffusion time, the force spread and the
/// velocity interpolated as a disk's; between walls on the centre line, where it is largest; a
/// periodic box's uniform part, the common velocity, left out). One value per distance.
///
/// Why it matters: two disks feeling the drag gamma (u~ - v) toward the velocity without their
/// own disturbances move, under forces F_1 and F_2 and in the steady state, by
/// v_1 = F_1 / gamma_1 + G F_2 and v_2 = F_2 / gamma_2 + G F_1; the pair's mobility matrix
/// [[1 / gamma_1, G], [G, 1 / gamma_2]] has a negative eigenvalue once gamma_1 gamma_2 G^2 > 1:
/// pulled apart, they close in, and the coupling puts energy into their relative motion instead
/// of taking it out. In 3D, G = 1 / (8 pi eta d) and 6 pi eta r G <= 3 / 8 for disks that do not
/// overlap; in 2D G grows as the logarithm of the box over d, and for the paper's radii the
/// product is several times 1 (docs/navier-stokes.md, examples/pulled_disk.rs).
pub fn pair_response(params: &FluidParams, distances: &[f64]) -> Vec<f64> {
    let mut p = unforced(params);
    p.viscous = ViscousScheme::CrankNicolson;
    let walls = matches!(p.boundary, FluidBoundary::Walls { .. });
    let mut ns = NavierStokes::new(p);
    let (lx, ly) = (p.nx as f64 * p.h, p.ny as f64 * p.h);
    let nu = p.viscosity / p.density;
    let eps = 1e-9;
    let x = Vec2::new(0.503 * lx, 0.5 * ly);
    let tau_end = Tables::tau_end(&p);
    let mut dt = 0.002 * p.h * p.h / nu;
    let mut t = 0.0;
    while nu * t / (p.h * p.h) < tau_end {
        ns.clear_point_forces();
        ns.add_point_force(x, Vec2::new(eps, 0.0));
        ns.step(dt);
        t += dt;
        dt *= STEP_GROWTH;
    }
    let mean = match walls {
        true => 0.0,
        false => ns.momentum().x / (p.density * lx * ly),
    };
    let at = |x: Vec2| (ns.velocity_at(x).x - mean) / eps;
    (distances.iter())
        .map(|&d| {
            let along = at(Vec2::new((x.x + d).rem_euclid(lx), x.y));
            let across = at(Vec2::new(x.x, (x.y + d).rem_euclid(ly)));
            if along.abs() >= across.abs() {
                along
            } else {
                across
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn channel(nx: usize, ny: usize) -> FluidParams {
        FluidParams {
            nx,
            ny,
            h: 2.0,
            density: 0.25,
            viscosity: 0.01,
            body_force: [0.0, 0.0],
            boundary: FluidBoundary::Walls {
                bottom: 0.0,
                top: 0.0,
            },
            viscous: ViscousScheme::Explicit,
        }
    }

    /// Between walls an impulse in row r is the mirror of one in row rows - 1 - r (what lets
    /// the tables measure half the rows): both measured, up and down exchanged, they agree.
    #[test]
    fn an_impulse_near_one_wall_mirrors_one_near_the_other() {
        let p = channel(12, 7);
        for (component, rows) in [(0, 7), (1, 8)] {
            for row in [0usize, 1, 2] {
                // Interior rows of the lattice: u's rows are the field's, v's start at 1.
                let r = if component == 0 { row } else { row + 1 };
                let m = rows - 1 - r;
                let a = impulse_response(&p, component, r, 50.0);
                let b = impulse_response(&p, component, m, 50.0);
                assert_eq!(a.len(), b.len());
                let scale = a[0].1[0].abs();
                for ((ta, x), (tb, y)) in a.iter().zip(&b) {
                    assert_eq!(ta, tb);
                    let y = [y[0], y[1], y[4], y[5], y[2], y[3]];
                    for (p, q) in x.iter().zip(y) {
                        // Agreement to about 1e-7 of the response's scale: the O(eps^2) advection of
                        // the small impulse and rounding.
                        assert!((p - q).abs() < 1e-6 * scale, "row {r} and {m}: {x:?} {y:?}");
                    }
                }
            }
        }
    }

    /// The fitted modes reproduce the measured responses (the largest error relative to the
    /// response at its own node at the first sample), in a periodic box and between walls.
    #[test]
    fn the_modes_fit_the_responses() {
        let mut periodic = channel(20, 10);
        periodic.boundary = FluidBoundary::Periodic;
        for p in [periodic, channel(20, 10)] {
            let t = Tables::measure(&p, 0.15);
            assert!(t.fit_error < 0.01, "fit error {}", t.fit_error);
        }
    }

    /// In a large periodic box, before the disturbance reaches the box's size, the response at
    /// its own node follows the continuum's 2D unsteady Stokeslet smeared over the bilinear
    /// node: u(0, t) = 1 / (8 pi (nu t + s^2)) per unit impulse and density (half the momentum
    /// the diffusing impulse's own velocity, the rest in the pressure's solenoidal projection),
    /// s^2 = h^2 / 6 the node's variance in each direction: measured within 2% for nu t / h^2
    /// from 10 to 40 (7% at 4, where the grid's stencil still shows), checked to 3%.
    #[test]
    fn the_response_at_its_node_follows_the_continuum() {
        let mut p = channel(128, 128);
        p.boundary = FluidBoundary::Periodic;
        let r = impulse_response(&p, 0, 64, 40.0);
        for &(tau, resp) in r.iter().filter(|(tau, _)| (10.0..40.0).contains(tau)) {
            // resp is per unit impulse over rho h^2; the continuum's in tau = nu t / h^2.
            let continuum = 1.0 / (8.0 * std::f64::consts::PI * (tau + 1.0 / 6.0));
            let err = (resp[0] / continuum - 1.0).abs();
            assert!(err < 0.03, "tau {tau}: {} against {continuum}", resp[0]);
        }
    }
}
