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
}

/// The y second difference of `rows` rows with boundary `bc`, times h^2: (lower, diagonal,
/// upper) of each row (lower of the first and upper of the last unused).
fn y_operator(bc: Rows, rows: usize) -> Vec<[f64; 3]> {
    (0..rows)
        .map(|m| {
            let (first, last) = (m == 0, m + 1 == rows);
            match bc {
                Rows::Periodic | Rows::WallNodes => [1.0, -2.0, 1.0],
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
        if bc == Rows::Periodic {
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
            None => {
                // Forward sweep: d'_m = (d_m - lo_m d'_{m-1}) / denom_m (d'_{-1} = 0).
                let zero = &self.zero[..];
                for m in 0..rows {
                    let (done, rest) = self.spectrum.split_at_mut(m * nk);
                    let prev = if m == 0 { zero } else { &done[(m - 1) * nk..] };
                    let f = &self.thomas[m * nk..][..nk];
                    for ((d, p), &[_, inv_denom, lo]) in rest[..nk].iter_mut().zip(prev).zip(f) {
                        *d = (*d - *p * lo) * inv_denom;
                    }
                }
                // Back substitution: x_m = d'_m - c'_m x_{m+1} (x_rows = 0).
                for m in (0..rows).rev() {
                    let (cur, after) = self.spectrum[m * nk..].split_at_mut(nk);
                    let next = if m + 1 == rows { zero } else { &after[..nk] };
                    let f = &self.thomas[m * nk..][..nk];
                    for ((d, n), &[cp, ..]) in cur.iter_mut().zip(next).zip(f) {
                        *d -= *n * cp;
                    }
                }
            }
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

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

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
                    let mut r: Vec<f64> =
                        (0..nx * rows).map(|_| rng.random::<f64>() - 0.5).collect();
                    if alpha == 0.0 {
                        let mean = r.iter().sum::<f64>() / r.len() as f64;
                        r.iter_mut().for_each(|x| *x -= mean);
                    }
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
