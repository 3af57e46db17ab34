//! Direct solves of (alpha I + beta L) x = r on the fluid's grid, L the 5-point Laplacian with
//! spacing h: periodic in x, so a real FFT along each row diagonalises L's x part
//! (eigenvalue -(4/h^2) sin^2(pi k / nx) for wavenumber k), and each wavenumber leaves one
//! tridiagonal system in y, solved by the Thomas algorithm (factorised once: the operator is
//! fixed for a run); periodic in y, a complex FFT along each column diagonalises the rest. Exact
//! to rounding: the residual of a solve is a few ulps of the right-hand side (tested).

use realfft::num_complex::Complex;
use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};
use rustfft::{Fft, FftPlanner};
use std::sync::Arc;

/// The y boundary of the rows a solver works on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rows {
    /// Periodic rows.
    Periodic,
    /// Cell-centred rows between walls with a zero normal derivative at the walls (the
    /// pressure): the first row's y operator is (x_1 - x_0)/h^2, the last's alike.
    Neumann,
    /// Cell-centred rows between walls where the variable has a given value (the x velocity):
    /// the wall value enters by quadratic extrapolation to a ghost row,
    /// x_ghost = (8 x_wall - 6 x_0 + x_1)/3, exact for quadratics, so the first row's operator
    /// is (4/3 x_1 - 4 x_0)/h^2 plus (8/3) x_wall/h^2, which the caller moves to the
    /// right-hand side.
    WallRows,
    /// Rows of nodes strictly between walls at whose nodes the variable is zero (the y
    /// velocity): the plain second difference with zero ends.
    WallNodes,
    /// Shear-periodic rows (Lees-Edwards): the row above the last is the first shifted by the
    /// offset s along x, x_rows(x) = x_0(x - s), and the row below the first the last shifted
    /// back; in the wavenumber domain x_rows = e^(i theta_k) x_0 with theta_k = -2 pi k s / L_x
    /// ([`Spectral::set_shift`]). The Nyquist mode of an even width, which a shift cannot move
    /// on the grid, is scaled by cos theta instead (the real part of the phase, as
    /// [`crate::fluid::shear::RowShift`] shifts rows).
    Sheared,
    /// [`Sheared`](Rows::Sheared) rows of cell centres for the projection's Poisson equation,
    /// whose operator is the divergence of the gradient with the shift applied once to the
    /// gradient's row on the boundary and once to the divergence's: the same as `Sheared` for
    /// every mode but the Nyquist mode, whose last row's diagonal is -(1 + cos^2 theta).
    ShearedPoisson,
}

/// The y second difference of `rows` rows with boundary `bc`, times h^2: (lower, diagonal,
/// upper) of each row (lower of the first and upper of the last unused).
fn y_operator(bc: Rows, rows: usize) -> Vec<[f64; 3]> {
    (0..rows)
        .map(|m| {
            let (first, last) = (m == 0, m + 1 == rows);
            match bc {
                Rows::Periodic | Rows::WallNodes | Rows::Sheared | Rows::ShearedPoisson => {
                    [1.0, -2.0, 1.0]
                }
                Rows::Neumann => match (first, last) {
                    (true, true) => [0.0, 0.0, 0.0],
                    (true, false) => [0.0, -1.0, 1.0],
                    (false, true) => [1.0, -1.0, 0.0],
                    _ => [1.0, -2.0, 1.0],
                },
                Rows::WallRows => match (first, last) {
                    (true, false) => [0.0, -4.0, 4.0 / 3.0],
                    (false, true) => [4.0 / 3.0, -4.0, 0.0],
                    (true, true) => [0.0, -8.0, 0.0],
                    _ => [1.0, -2.0, 1.0],
                },
            }
        })
        .collect()
}

/// The column FFTs (forward, inverse) of a periodic-rows solver and the operator's eigenvalues.
type Columns = (Arc<dyn Fft<f64>>, Arc<dyn Fft<f64>>, Vec<f64>);

/// A factorised solver of (alpha I + beta L) x = r for fields of `rows` rows of `nx` values.
pub struct Spectral {
    nx: usize,
    rows: usize,
    bc: Rows,
    forward: Arc<dyn RealToComplex<f64>>,
    inverse: Arc<dyn ComplexToReal<f64>>,
    /// Periodic rows: the column FFTs and the full operator's eigenvalues (k-major); a zero
    /// eigenvalue (the mean of a Poisson problem) gives zero.
    columns: Option<Columns>,
    /// Walls: the Thomas factors (c'_m, 1 / denominator_m) and the lower coefficient of each
    /// row m and wavenumber k, at m nk + k (the sweeps go over the rows, every wavenumber at
    /// once: a loop over k that vectorises).
    thomas: Vec<[f64; 3]>,
    spectrum: Vec<Complex<f64>>,
    /// A row of zeros of the wavenumbers (the sweeps' values beyond the first and last rows).
    zero: Vec<Complex<f64>>,
    row: Vec<f64>,
    scratch: Vec<Complex<f64>>,
    column: Vec<Complex<f64>>,
    /// Sheared rows: the offset as a fraction of the width (s / L_x), the operator's numbers
    /// and the Nyquist mode's scratch.
    shear: Option<Twist>,
}

/// What a solve of [`Rows::Sheared`] rows needs beyond the Thomas factors of its tridiagonal
/// part (see [`sheared_solve`]).
#[derive(Debug, Clone)]
struct Twist {
    /// s / L_x.
    fraction: f64,
    alpha: f64,
    beta: f64,
    inv_h2: f64,
    /// lambda_x of each wavenumber.
    lambda_x: Vec<f64>,
    /// The k = 0 column's eigenvalues (periodic: no offset at k = 0).
    eig0: Vec<f64>,
    poisson: bool,
    /// T'^-1 e_0 and T'^-1 e_(rows-1) of each wavenumber (m nk + k), T' the tridiagonal part.
    p: Vec<f64>,
    q: Vec<f64>,
    /// The Sherman-Morrison coefficients of a solve (by wavenumber), the columns solved apart
    /// (k = 0 and the Nyquist mode) and scratch.
    a: Vec<Complex<f64>>,
    b: Vec<Complex<f64>>,
    apart: Vec<Complex<f64>>,
    nyquist: Vec<f64>,
    work: Vec<f64>,
}

impl std::fmt::Debug for Spectral {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Spectral({} x {}, {:?})", self.nx, self.rows, self.bc)
    }
}

impl Spectral {
    /// The solver of (alpha I + beta L) for `rows` rows of `nx` cells of side `h` with y
    /// boundary `bc`. A singular operator (alpha = 0, Neumann or periodic) is solved with the
    /// mean of the k = 0 mode fixed by its first row (x_0 of that mode = 0), which a right-hand
    /// side of zero sum satisfies exactly.
    pub fn new(nx: usize, rows: usize, h: f64, alpha: f64, beta: f64, bc: Rows) -> Spectral {
        let mut planner = RealFftPlanner::<f64>::new();
        let (forward, inverse) = (planner.plan_fft_forward(nx), planner.plan_fft_inverse(nx));
        let nk = nx / 2 + 1;
        let inv_h2 = 1.0 / (h * h);
        let lambda_x = |k: usize| {
            let s = (std::f64::consts::PI * k as f64 / nx as f64).sin();
            -4.0 * inv_h2 * s * s
        };
        let mut columns = None;
        let mut thomas = vec![[0.0; 3]; nk * rows];
        let sheared = matches!(bc, Rows::Sheared | Rows::ShearedPoisson);
        let mut shear = None;
        if sheared {
            let mut cp = FftPlanner::<f64>::new();
            let (fwd, inv) = (cp.plan_fft_forward(rows), cp.plan_fft_inverse(rows));
            columns = Some((fwd, inv, vec![]));
            let angle = |l: usize| std::f64::consts::TAU * l as f64 / rows as f64;
            let off = beta * inv_h2;
            let (mut p, mut q) = (vec![0.0; nk * rows], vec![0.0; nk * rows]);
            for k in 0..nk {
                // T': the cyclic matrix less u v^T (Sherman-Morrison with gamma = -d): the first
                // diagonal 2 d, the last d + off^2 / d (the corners' product off^2 whatever the
                // offset).
                let d = alpha + beta * (lambda_x(k) - 2.0 * inv_h2);
                let diag = |m: usize| match m {
                    0 => 2.0 * d,
                    m if m + 1 == rows => d + off * off / d,
                    _ => d,
                };
                let mut c_prev = 0.0;
                for m in 0..rows {
                    let lo = if m == 0 { 0.0 } else { off };
                    let denom = diag(m) - lo * c_prev;
                    let cp = off / denom;
                    thomas[m * nk + k] = [cp, 1.0 / denom, lo];
                    c_prev = cp;
                }
                for (target, at) in [(&mut p, 0), (&mut q, rows - 1)] {
                    let mut x = vec![0.0; rows];
                    x[at] = 1.0;
                    thomas_real(&thomas, nk, k, &mut x);
                    for m in 0..rows {
                        target[m * nk + k] = x[m];
                    }
                }
            }
            shear = Some(Twist {
                fraction: 0.0,
                alpha,
                beta,
                inv_h2,
                lambda_x: (0..nk).map(lambda_x).collect(),
                eig0: (0..rows)
                    .map(|l| alpha + beta * (-2.0 * inv_h2 * (1.0 - angle(l).cos())))
                    .collect(),
                poisson: bc == Rows::ShearedPoisson,
                p,
                q,
                a: vec![Complex::new(0.0, 0.0); nk],
                b: vec![Complex::new(0.0, 0.0); nk],
                apart: vec![Complex::new(0.0, 0.0); rows],
                nyquist: vec![0.0; rows],
                work: vec![0.0; 2 * rows],
            });
        } else if bc == Rows::Periodic {
            let mut cp = FftPlanner::<f64>::new();
            let (fwd, inv) = (cp.plan_fft_forward(rows), cp.plan_fft_inverse(rows));
            let mut eig = Vec::with_capacity(nk * rows);
            for k in 0..nk {
                for l in 0..rows {
                    let s = (std::f64::consts::PI * l as f64 / rows as f64).sin();
                    let lambda_y = -4.0 * inv_h2 * s * s;
                    eig.push(alpha + beta * (lambda_x(k) + lambda_y));
                }
            }
            columns = Some((fwd, inv, eig));
        } else {
            let ops = y_operator(bc, rows);
            for k in 0..nk {
                let mut c_prev = 0.0;
                for (m, &[a, b, c]) in ops.iter().enumerate() {
                    let (mut lo, mut di, mut up) = (
                        beta * a * inv_h2,
                        alpha + beta * (lambda_x(k) + b * inv_h2),
                        beta * c * inv_h2,
                    );
                    if m == 0 && di == 0.0 && up == 0.0 {
                        (lo, di, up) = (0.0, 1.0, 0.0);
                    }
                    if k == 0 && m == 0 && alpha == 0.0 && bc == Rows::Neumann {
                        // Fix the singular mode: this row says x_0 = 0.
                        (lo, di, up) = (0.0, 1.0, 0.0);
                    }
                    let denom = di - lo * c_prev;
                    let cp = up / denom;
                    thomas[m * nk + k] = [cp, 1.0 / denom, lo];
                    c_prev = cp;
                }
            }
        }
        Spectral {
            nx,
            rows,
            bc,
            scratch: forward.make_scratch_vec(),
            spectrum: vec![Complex::new(0.0, 0.0); nk * rows],
            zero: vec![Complex::new(0.0, 0.0); nk],
            row: vec![0.0; nx],
            column: vec![Complex::new(0.0, 0.0); rows],
            forward,
            inverse,
            columns,
            thomas,
            shear,
        }
    }

    /// The offset of sheared rows for the solves that follow, as a fraction of the width: the
    /// row above the last is the first at x - fraction L_x ([`Rows::Sheared`]; no effect on
    /// other rows).
    pub fn set_shift(&mut self, fraction: f64) {
        if let Some(t) = self.shear.as_mut() {
            t.fraction = fraction;
        }
    }

    /// Solve in place: `x` holds the right-hand side (rows of `nx`, row-major) and gets the
    /// solution.
    pub fn solve(&mut self, x: &mut [f64]) {
        let (nx, rows) = (self.nx, self.rows);
        let nk = nx / 2 + 1;
        debug_assert_eq!(x.len(), nx * rows);
        // Rows to the wavenumber domain: spectrum[m * nk + k].
        for m in 0..rows {
            self.row.copy_from_slice(&x[m * nx..(m + 1) * nx]);
            let out = &mut self.spectrum[m * nk..(m + 1) * nk];
            let _ = (self.forward).process_with_scratch(&mut self.row, out, &mut self.scratch);
        }
        match &self.columns {
            Some((fwd, inv, _)) if self.shear.is_some() => {
                let t = self.shear.as_mut().expect("sheared");
                let (spectrum, zero) = (&mut self.spectrum, &self.zero);
                sheared_solve(
                    t,
                    &self.thomas,
                    nx,
                    rows,
                    fwd,
                    inv,
                    spectrum,
                    zero,
                    &mut self.column,
                );
            }
            Some((fwd, inv, eig)) => {
                for k in 0..nk {
                    for m in 0..rows {
                        self.column[m] = self.spectrum[m * nk + k];
                    }
                    fwd.process(&mut self.column);
                    for (l, c) in self.column.iter_mut().enumerate() {
                        let e = eig[k * rows + l];
                        *c = if e == 0.0 {
                            Complex::new(0.0, 0.0)
                        } else {
                            *c / e
                        };
                    }
                    inv.process(&mut self.column);
                    for m in 0..rows {
                        self.spectrum[m * nk + k] = self.column[m] / rows as f64;
                    }
                }
            }
            None => sweeps(&self.thomas, nk, rows, &mut self.spectrum, &self.zero),
        }
        // Back to rows; the imaginary parts of the k = 0 and (even nx) Nyquist modes are those
        // of a real field, zero.
        let scale = 1.0 / nx as f64;
        for m in 0..rows {
            let spec = &mut self.spectrum[m * nk..(m + 1) * nk];
            spec[0].im = 0.0;
            if nx % 2 == 0 {
                spec[nk - 1].im = 0.0;
            }
            let _ = (self.inverse).process_with_scratch(spec, &mut self.row, &mut self.scratch);
            for (o, r) in x[m * nx..(m + 1) * nx].iter_mut().zip(&self.row) {
                *o = r * scale;
            }
        }
    }

    /// y boundary of the rows.
    pub fn rows_bc(&self) -> Rows {
        self.bc
    }
}

/// The Thomas sweeps of every wavenumber at once (`thomas[m nk + k]` = (c'_m, 1 / denominator_m,
/// lower_m)): forward, d'_m = (d_m - lo_m d'_(m-1)) / denom_m (d'_(-1) = 0), then back,
/// x_m = d'_m - c'_m x_(m+1) (x_rows = 0); the loops over k vectorise.
fn sweeps(
    thomas: &[[f64; 3]],
    nk: usize,
    rows: usize,
    spectrum: &mut [Complex<f64>],
    zero: &[Complex<f64>],
) {
    for m in 0..rows {
        let (done, rest) = spectrum.split_at_mut(m * nk);
        let prev = if m == 0 { zero } else { &done[(m - 1) * nk..] };
        let f = &thomas[m * nk..][..nk];
        for ((d, p), &[_, inv_denom, lo]) in rest[..nk].iter_mut().zip(prev).zip(f) {
            *d = (*d - *p * lo) * inv_denom;
        }
    }
    for m in (0..rows).rev() {
        let (cur, after) = spectrum[m * nk..].split_at_mut(nk);
        let next = if m + 1 == rows { zero } else { &after[..nk] };
        let f = &thomas[m * nk..][..nk];
        for ((d, n), &[cp, ..]) in cur.iter_mut().zip(next).zip(f) {
            *d -= *n * cp;
        }
    }
}

/// One wavenumber's Thomas solve of a real right-hand side (the factors of [`sweeps`]).
fn thomas_real(thomas: &[[f64; 3]], nk: usize, k: usize, x: &mut [f64]) {
    let rows = x.len();
    for m in 0..rows {
        let [_, inv_denom, lo] = thomas[m * nk + k];
        let prev = if m == 0 { 0.0 } else { x[m - 1] };
        x[m] = (x[m] - prev * lo) * inv_denom;
    }
    for m in (0..rows - 1).rev() {
        x[m] -= thomas[m * nk + k][0] * x[m + 1];
    }
}

/// The solve of sheared rows in the wavenumber domain (`spectrum[m nk + k]`). For a wavenumber
/// k the phase across the boundary is e^(i theta), theta = -2 pi k s / L_x: the rows' system is
/// cyclic tridiagonal, off-diagonals o = beta / h^2, corners o e^(-i theta) (top right) and
/// o e^(i theta) (bottom left). Sherman-Morrison with gamma = -d (d the diagonal) splits it
/// into a real tridiagonal T' that does not depend on the offset (its last diagonal takes the
/// corners' product o^2, the same for every offset) and a rank-one term: x = y - (v.y) / (1 +
/// v.z) z with y = T'^-1 r (the sweeps of every wavenumber at once), z = T'^-1 u = gamma p +
/// o e^(i theta) q (p, q factorised once), u = (gamma, 0, .., o e^(i theta)), v = (1, 0, ..,
/// o e^(-i theta) / gamma). The k = 0 column has no offset: periodic, by a column FFT (its
/// zero eigenvalue, a Poisson problem's mean, gives zero). The Nyquist mode of an even width is
/// real, its phase the real factor c = cos theta: a cyclic tridiagonal system with corners o c
/// (the Poisson operator's last diagonal -(1 + c^2) / h^2 in place of -2 / h^2), solved
/// directly.
#[allow(clippy::too_many_arguments)]
fn sheared_solve(
    t: &mut Twist,
    thomas: &[[f64; 3]],
    nx: usize,
    rows: usize,
    fwd: &Arc<dyn Fft<f64>>,
    inv: &Arc<dyn Fft<f64>>,
    spectrum: &mut [Complex<f64>],
    zero: &[Complex<f64>],
    column: &mut [Complex<f64>],
) {
    let nk = nx / 2 + 1;
    let nyquist = nx.is_multiple_of(2).then_some(nk - 1);
    let off = t.beta * t.inv_h2;
    // The columns solved apart: k = 0 by its FFT, the Nyquist mode directly.
    for (m, c) in column.iter_mut().enumerate() {
        *c = spectrum[m * nk];
    }
    fwd.process(column);
    for (c, e) in column.iter_mut().zip(&t.eig0) {
        *c = if *e == 0.0 {
            Complex::new(0.0, 0.0)
        } else {
            *c / *e
        };
    }
    inv.process(column);
    for (a, c) in t.apart.iter_mut().zip(column.iter()) {
        *a = *c / rows as f64;
    }
    if let Some(k) = nyquist {
        let c = (-std::f64::consts::TAU * (k as f64 * t.fraction).fract()).cos();
        let d = t.alpha + t.beta * (t.lambda_x[k] - 2.0 * t.inv_h2);
        let last = match t.poisson {
            true => t.alpha + t.beta * (t.lambda_x[k] - (1.0 + c * c) * t.inv_h2),
            false => d,
        };
        for m in 0..rows {
            t.nyquist[m] = spectrum[m * nk + k].re;
        }
        cyclic(rows, off, d, last, off * c, &mut t.nyquist, &mut t.work);
    }
    sweeps(thomas, nk, rows, spectrum, zero);
    // The rank-one terms: e^(i theta_k) = e^(-2 pi i k fraction) by a rotation over k.
    let (s1, c1) = (-std::f64::consts::TAU * t.fraction.fract()).sin_cos();
    let step = Complex::new(c1, s1);
    let mut phase = Complex::new(1.0, 0.0);
    let last = (rows - 1) * nk;
    for k in 0..nk {
        let (a, b) = (&mut t.a[k], &mut t.b[k]);
        if k > 0 {
            phase *= step;
        }
        if k == 0 || Some(k) == nyquist {
            (*a, *b) = (Complex::new(0.0, 0.0), Complex::new(0.0, 0.0));
            continue;
        }
        let gamma = -(t.alpha + t.beta * (t.lambda_x[k] - 2.0 * t.inv_h2));
        let (alpha_c, beta_c) = (phase * off, phase.conj() * off);
        let z0 = alpha_c * t.q[k] + gamma * t.p[k];
        let zl = alpha_c * t.q[last + k] + gamma * t.p[last + k];
        let vy = spectrum[k] + beta_c * spectrum[last + k] / gamma;
        let vz = z0 + beta_c * zl / gamma;
        let fact = vy / (1.0 + vz);
        (*a, *b) = (fact * gamma, fact * alpha_c);
    }
    for m in 0..rows {
        let row = &mut spectrum[m * nk..][..nk];
        let (p, q) = (&t.p[m * nk..][..nk], &t.q[m * nk..][..nk]);
        for ((((x, a), b), p), q) in row.iter_mut().zip(&t.a).zip(&t.b).zip(p).zip(q) {
            *x -= *a * *p + *b * *q;
        }
    }
    for m in 0..rows {
        spectrum[m * nk] = t.apart[m];
        if let Some(k) = nyquist {
            spectrum[m * nk + k] = Complex::new(t.nyquist[m], 0.0);
        }
    }
}

/// Solve the symmetric cyclic tridiagonal system of `n` rows with off-diagonal `a`, diagonal
/// `b` (the last row's `last`) and corners `corner` in place (`x` the right-hand side, `work`
/// 2 n scratch): Sherman-Morrison on the tridiagonal part, two Thomas sweeps.
fn cyclic(n: usize, a: f64, b: f64, last: f64, corner: f64, x: &mut [f64], work: &mut [f64]) {
    let gamma = -b;
    let (z, cp) = work.split_at_mut(n);
    let diag = |m: usize| match m {
        0 => b - gamma,
        m if m + 1 == n => last - corner * corner / gamma,
        _ => b,
    };
    z.fill(0.0);
    z[0] = gamma;
    z[n - 1] = corner;
    // Thomas on x and z at once.
    let mut c_prev = 0.0;
    for m in 0..n {
        let lo = if m == 0 { 0.0 } else { a };
        let denom = diag(m) - lo * c_prev;
        cp[m] = a / denom;
        let (xp, zp) = if m == 0 {
            (0.0, 0.0)
        } else {
            (x[m - 1], z[m - 1])
        };
        x[m] = (x[m] - lo * xp) / denom;
        z[m] = (z[m] - lo * zp) / denom;
        c_prev = cp[m];
    }
    for m in (0..n - 1).rev() {
        x[m] -= cp[m] * x[m + 1];
        z[m] -= cp[m] * z[m + 1];
    }
    let fact = (x[0] + corner * x[n - 1] / gamma) / (1.0 + z[0] + corner * z[n - 1] / gamma);
    for (x, z) in x.iter_mut().zip(z.iter()) {
        *x -= fact * *z;
    }
}

/// (alpha I + beta L) x for a field of `rows` rows of `nx` (the operator of [`Spectral`],
/// wall values zero): for residual checks.
pub fn apply(
    x: &[f64],
    nx: usize,
    rows: usize,
    h: f64,
    alpha: f64,
    beta: f64,
    bc: Rows,
) -> Vec<f64> {
    let ops = y_operator(bc, rows);
    let inv_h2 = 1.0 / (h * h);
    let at = |i: usize, m: usize| x[m * nx + i];
    let mut out = vec![0.0; nx * rows];
    for m in 0..rows {
        for i in 0..nx {
            let (ip, im) = ((i + 1) % nx, (i + nx - 1) % nx);
            let lx = (at(ip, m) - 2.0 * at(i, m) + at(im, m)) * inv_h2;
            let [a, b, c] = ops[m];
            let (below, above) = match bc {
                Rows::Periodic => (at(i, (m + rows - 1) % rows), at(i, (m + 1) % rows)),
                _ => (
                    if m > 0 { at(i, m - 1) } else { 0.0 },
                    if m + 1 < rows { at(i, m + 1) } else { 0.0 },
                ),
            };
            let ly = (a * below + b * at(i, m) + c * above) * inv_h2;
            out[m * nx + i] = alpha * at(i, m) + beta * (lx + ly);
        }
    }
    out
}

/// A random right-hand side of `n` values in [-1/2, 1/2), of zero mean when `zero_mean` (a
/// singular Poisson problem's).
#[cfg(test)]
pub(crate) fn right_hand_side(
    rng: &mut rand_chacha::ChaCha8Rng,
    n: usize,
    zero_mean: bool,
) -> Vec<f64> {
    use rand::RngExt;
    let mut r: Vec<f64> = (0..n).map(|_| rng.random::<f64>() - 0.5).collect();
    if zero_mean {
        let mean = r.iter().sum::<f64>() / r.len() as f64;
        r.iter_mut().for_each(|x| *x -= mean);
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    /// Every kind of solve leaves a residual at rounding: Helmholtz (alpha 1, beta < 0) and
    /// Poisson (alpha 0; a right-hand side of zero mean), odd and even widths.
    #[test]
    fn solves_are_exact_to_rounding() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        for (nx, rows) in [(22, 11), (16, 9), (33, 8)] {
            for bc in [
                Rows::Periodic,
                Rows::Neumann,
                Rows::WallRows,
                Rows::WallNodes,
            ] {
                for (alpha, beta) in [(1.0, -0.37), (0.0, 1.0)] {
                    if alpha == 0.0 && matches!(bc, Rows::WallRows | Rows::WallNodes) {
                        continue;
                    }
                    let h = 0.7;
                    let r = right_hand_side(&mut rng, nx * rows, alpha == 0.0);
                    let mut x = r.clone();
                    let mut s = Spectral::new(nx, rows, h, alpha, beta, bc);
                    s.solve(&mut x);
                    let back = apply(&x, nx, rows, h, alpha, beta, bc);
                    let scale = r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                    let res = (back.iter().zip(&r)).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
                    assert!(
                        res < 1e-13 * scale,
                        "{nx}x{rows} {bc:?} alpha {alpha}: residual {res:e}"
                    );
                }
            }
        }
    }
}
