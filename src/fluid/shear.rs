//! The Lees-Edwards boundary of a solved fluid: shear-periodic in y, the image one period
//! above displaced by the offset s(t) = s_0 + gdot L_y t and moving with gdot L_y,
//! u(x, y + L_y, t) = u(x - s, y, t) + gdot L_y e_x.
//!
//! The fluid is solved for the peculiar velocity u' = u - U(y) e_x, U(y) = gdot (y - L_y / 2),
//! which is shear-periodic without the jump: u'(x, y + L_y) = u'(x - s, y). With U linear
//! (lap U = 0, no pressure), Navier-Stokes becomes
//! du'/dt + div(u' u') + U du'/dx + gdot v' e_x = -grad p / rho + nu lap u' + f / rho:
//! the pure shear is u' = 0 exactly, at any strain. The fields' rows beyond the box are their
//! first and last rows shifted along x by -s and +s ([`RowShift`]: exact on the grid's Fourier
//! modes, a phase e^(-2 pi i k s / L_x) per wavenumber, the Nyquist mode of an even width scaled
//! by the phase's real part, which is all a shift can do with it on the grid); the solves take
//! the same shift as a phase across the boundary ([`super::spectral::Rows::Sheared`]), so the
//! projected field is divergence-free to rounding. Nonlinear fluxes across the boundary are
//! computed once, at the top, and shifted to the bottom, so that every flux leaving the box
//! enters it again: the peculiar momentum changes only by the point forces and the mean
//! shear's -rho gdot sum v' h^2 (zero while the y momentum is).
//!
//! LAMMPS mapping: none (LAMMPS has no 2D Navier-Stokes fluid); the disks' side of the
//! boundary is `fix deform xy erate gdot remap v`, as for the prescribed shear.

use realfft::num_complex::Complex;
use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};
use rustfft::{Fft, FftPlanner};
use std::sync::Arc;

/// Shifts rows of `nx` values along x by a fraction of the period, spectrally.
pub struct RowShift {
    nx: usize,
    forward: Arc<dyn RealToComplex<f64>>,
    inverse: Arc<dyn ComplexToReal<f64>>,
    /// Complex transforms of the width, for two rows at once ([`shift_pair`](Self::shift_pair)).
    complex: (Arc<dyn Fft<f64>>, Arc<dyn Fft<f64>>),
    /// A row, its spectrum and the transforms' scratch, kept between shifts (a shift's own
    /// allocations took a tenth of a Lees-Edwards step on 29 x 29 cells).
    scratch: std::sync::Mutex<Scratch>,
}

/// [`RowShift`]'s row, spectrum and transform scratch.
type Scratch = (Vec<f64>, Vec<Complex<f64>>, Vec<Complex<f64>>);

impl Clone for RowShift {
    fn clone(&self) -> Self {
        RowShift::new(self.nx)
    }
}

impl std::fmt::Debug for RowShift {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "RowShift({})", self.nx)
    }
}

impl RowShift {
    pub fn new(nx: usize) -> RowShift {
        let mut planner = RealFftPlanner::<f64>::new();
        let (forward, inverse) = (planner.plan_fft_forward(nx), planner.plan_fft_inverse(nx));
        let mut cp = FftPlanner::<f64>::new();
        let complex = (cp.plan_fft_forward(nx), cp.plan_fft_inverse(nx));
        let len = [
            forward.get_scratch_len(),
            inverse.get_scratch_len(),
            complex.0.get_inplace_scratch_len(),
            complex.1.get_inplace_scratch_len(),
        ];
        let scratch = (
            vec![0.0; nx],
            vec![Complex::new(0.0, 0.0); nx],
            vec![Complex::new(0.0, 0.0); len.into_iter().max().unwrap_or(0)],
        );
        RowShift {
            nx,
            forward,
            inverse,
            complex,
            scratch: std::sync::Mutex::new(scratch),
        }
    }

    /// `out(x) = src(x - fraction L_x)` on the row's nodes: each Fourier mode k multiplied by
    /// e^(-2 pi i k fraction), the Nyquist mode of an even width by the phase's real part.
    /// The mean (k = 0) is kept to rounding; the transpose of a shift is the opposite shift.
    pub fn shift(&self, src: &[f64], fraction: f64, out: &mut [f64]) {
        let nx = self.nx;
        let mut guard = self.scratch.lock().unwrap_or_else(|p| p.into_inner());
        let (row, spectrum, scratch) = &mut *guard;
        row.copy_from_slice(&src[..nx]);
        let n = self.forward.get_scratch_len();
        let spectrum = &mut spectrum[..nx / 2 + 1];
        let _ = (self.forward).process_with_scratch(row, spectrum, &mut scratch[..n]);
        let nk = spectrum.len();
        // e^(-2 pi i k fraction) by a rotation from one sin_cos (the phases drift by k ulps;
        // a sin_cos per mode took 8% of a Lees-Edwards fluid step on 100 x 100 cells, perf).
        // The opposite shift's rotation is the conjugate, bit for bit.
        let (s, co) = (-std::f64::consts::TAU * fraction.fract()).sin_cos();
        let step = Complex::new(co, s);
        let mut phase = Complex::new(1.0, 0.0);
        for (k, c) in spectrum.iter_mut().enumerate().skip(1) {
            phase *= step;
            *c = if nx.is_multiple_of(2) && k == nk - 1 {
                Complex::new(c.re * phase.re, 0.0)
            } else {
                *c * phase
            };
        }
        spectrum[0].im = 0.0;
        let n = self.inverse.get_scratch_len();
        let _ = (self.inverse).process_with_scratch(spectrum, row, &mut scratch[..n]);
        let scale = 1.0 / nx as f64;
        for (o, r) in out[..nx].iter_mut().zip(row.iter()) {
            *o = r * scale;
        }
    }

    /// Two rows shifted at once, `a` by `fa` into `out_a` and `b` by `fb` into `out_b` (each as
    /// [`shift`](Self::shift) does it, to rounding): one complex transform of a + i b and back
    /// (the spectra of the two real rows separated by their symmetry, A_k = (Z_k + conj
    /// Z_-k) / 2, B_k = (Z_k - conj Z_-k) / 2i), the cost of one shift.
    pub fn shift_pair(
        &self,
        a: &[f64],
        fa: f64,
        b: &[f64],
        fb: f64,
        out_a: &mut [f64],
        out_b: &mut [f64],
    ) {
        let nx = self.nx;
        let mut guard = self.scratch.lock().unwrap_or_else(|p| p.into_inner());
        let (_, z, scratch) = &mut *guard;
        for (z, (a, b)) in z.iter_mut().zip(a.iter().zip(b)) {
            *z = Complex::new(*a, *b);
        }
        let (fwd, inv) = &self.complex;
        fwd.process_with_scratch(z, &mut scratch[..fwd.get_inplace_scratch_len()]);
        // The phases of mode k >= 0 by rotations; mode -k takes the conjugate.
        let rotation = |f: f64| {
            let (s, c) = (-std::f64::consts::TAU * f.fract()).sin_cos();
            Complex::new(c, s)
        };
        let (ra, rb) = (rotation(fa), rotation(fb));
        let (mut pa, mut pb) = (Complex::new(1.0, 0.0), Complex::new(1.0, 0.0));
        let half = nx / 2;
        let i = Complex::new(0.0, 1.0);
        for k in 1..=half {
            pa *= ra;
            pb *= rb;
            let (zk, zm) = (z[k], z[nx - k]);
            let (ak, bk) = (
                (zk + zm.conj()) * 0.5,
                (zk - zm.conj()) * Complex::new(0.0, -0.5),
            );
            if nx.is_multiple_of(2) && k == half {
                // The Nyquist mode: real, scaled by the phase's real part.
                z[k] = Complex::new(ak.re * pa.re, 0.0) + i * (bk.re * pb.re);
                continue;
            }
            let (a2, b2) = (ak * pa, bk * pb);
            z[k] = a2 + i * b2;
            z[nx - k] = a2.conj() + i * b2.conj();
        }
        inv.process_with_scratch(z, &mut scratch[..inv.get_inplace_scratch_len()]);
        let scale = 1.0 / nx as f64;
        for ((oa, ob), z) in out_a[..nx].iter_mut().zip(&mut out_b[..nx]).zip(z.iter()) {
            *oa = z.re * scale;
            *ob = z.im * scale;
        }
    }
}

/// The ghost rows of a step: the first and last rows of u and of v beyond the box (u at
/// y = -h/2 and L_y + h/2, v at y = -h and L_y), and scratch rows.
#[derive(Debug, Default)]
pub struct Ghosts {
    pub u_below: Vec<f64>,
    pub u_above: Vec<f64>,
    pub v_below: Vec<f64>,
    pub v_above: Vec<f64>,
    /// The pressure's last row shifted below the box (at the step's middle).
    pub p_below: Vec<f64>,
    /// What the four rows beyond were made from: the offset and the rows shifted (the last
    /// and first of u, then of v). The end of a step and the next step's start ask for the
    /// same rows: made once.
    pub key: Option<(f64, Vec<f64>)>,
}

impl Ghosts {
    pub fn resize(&mut self, nx: usize) {
        for r in [
            &mut self.u_below,
            &mut self.u_above,
            &mut self.v_below,
            &mut self.v_above,
            &mut self.p_below,
        ] {
            r.resize(nx, 0.0);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fluid::spectral::{Rows, Spectral};
    use rand::{RngExt, SeedableRng};

    /// A shift moves a band-limited row exactly, keeps the mean, and the opposite shift undoes
    /// it (odd width); the transpose of a shift is the opposite shift (even width, Nyquist
    /// included).
    #[test]
    fn a_shift_is_exact_on_the_grids_modes() {
        let nx = 15;
        let s = RowShift::new(nx);
        let f = |x: f64| {
            0.3 + (std::f64::consts::TAU * 2.0 * x).sin()
                - 0.2 * (std::f64::consts::TAU * 7.0 * x).cos()
        };
        let row: Vec<f64> = (0..nx).map(|i| f(i as f64 / nx as f64)).collect();
        let mut out = vec![0.0; nx];
        s.shift(&row, 0.237, &mut out);
        for (i, o) in out.iter().enumerate() {
            let want = f(i as f64 / nx as f64 - 0.237);
            assert!((o - want).abs() < 1e-13, "{i}: {o} against {want}");
        }
        let mut back = vec![0.0; nx];
        s.shift(&out, -0.237, &mut back);
        // Two at once as each alone, odd and even widths.
        for n in [15, 12] {
            let s = RowShift::new(n);
            let a: Vec<f64> = (0..n)
                .map(|i| (i as f64 * 0.7).sin() + 0.1 * i as f64)
                .collect();
            let b: Vec<f64> = (0..n)
                .map(|i| (i as f64 * 1.3).cos() - 0.05 * i as f64)
                .collect();
            let (mut pa, mut pb, mut sa, mut sb) =
                (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            s.shift_pair(&a, 0.31, &b, -0.77, &mut pa, &mut pb);
            s.shift(&a, 0.31, &mut sa);
            s.shift(&b, -0.77, &mut sb);
            let d = (pa.iter().zip(&sa))
                .chain(pb.iter().zip(&sb))
                .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
            assert!(d < 1e-14, "{n}: {d:e}");
        }
        assert!(back.iter().zip(&row).all(|(a, b)| (a - b).abs() < 1e-14));
        assert!((out.iter().sum::<f64>() - row.iter().sum::<f64>()).abs() < 1e-13);
        let nx = 12;
        let s = RowShift::new(nx);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let a: Vec<f64> = (0..nx).map(|_| rng.random::<f64>() - 0.5).collect();
        let b: Vec<f64> = (0..nx).map(|_| rng.random::<f64>() - 0.5).collect();
        let (mut sa, mut sb) = (vec![0.0; nx], vec![0.0; nx]);
        s.shift(&a, 0.31, &mut sa);
        s.shift(&b, -0.31, &mut sb);
        let dot = |x: &[f64], y: &[f64]| x.iter().zip(y).map(|(x, y)| x * y).sum::<f64>();
        assert!((dot(&sa, &b) - dot(&a, &sb)).abs() < 1e-14);
    }

    /// The sheared solves invert the operator they stand for, with the boundary rows taken by
    /// [`RowShift`]: Helmholtz (the plain twisted second difference) and the projection's
    /// Poisson operator (the divergence of the gradient, each with its shift), odd and even
    /// widths (the Nyquist mode's cyclic solve), residuals at rounding.
    #[test]
    fn sheared_solves_are_exact_to_rounding() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        for (nx, rows) in [(16, 9), (15, 8), (22, 11)] {
            let h = 0.7;
            let inv_h2 = 1.0 / (h * h);
            let shift = RowShift::new(nx);
            for fraction in [0.0, 0.137, -0.41, 0.5] {
                for (alpha, beta, bc) in [
                    (1.0, -0.37, Rows::Sheared),
                    (0.0, 1.0, Rows::ShearedPoisson),
                ] {
                    let r =
                        crate::fluid::spectral::right_hand_side(&mut rng, nx * rows, alpha == 0.0);
                    let mut x = r.clone();
                    let mut s = Spectral::new(nx, rows, h, alpha, beta, bc);
                    s.set_shift(fraction);
                    s.solve(&mut x);
                    let row = |m: usize| &x[m * nx..][..nx];
                    let (mut below, mut above) = (vec![0.0; nx], vec![0.0; nx]);
                    // Helmholtz: the rows beyond are the last shifted by +s and the first by -s.
                    shift.shift(row(rows - 1), -fraction, &mut below);
                    shift.shift(row(0), fraction, &mut above);
                    let mut back = vec![0.0; nx * rows];
                    if bc == Rows::ShearedPoisson {
                        // The gradient's row at the bottom boundary (y faces of row 0), with the
                        // last row shifted; the divergence's above the last row, the bottom's
                        // gradient shifted.
                        let grad0: Vec<f64> = (0..nx).map(|i| row(0)[i] - below[i]).collect();
                        let mut grad_top = vec![0.0; nx];
                        shift.shift(&grad0, fraction, &mut grad_top);
                        for m in 0..rows {
                            for i in 0..nx {
                                let (ip, im) = ((i + 1) % nx, (i + nx - 1) % nx);
                                let lx = row(m)[ip] - 2.0 * row(m)[i] + row(m)[im];
                                let g_lo = if m == 0 {
                                    grad0[i]
                                } else {
                                    row(m)[i] - row(m - 1)[i]
                                };
                                let g_hi = if m + 1 == rows {
                                    grad_top[i]
                                } else {
                                    row(m + 1)[i] - row(m)[i]
                                };
                                back[m * nx + i] = beta * (lx + g_hi - g_lo) * inv_h2;
                            }
                        }
                    } else {
                        for m in 0..rows {
                            let b = if m == 0 { &below[..] } else { row(m - 1) };
                            let a = if m + 1 == rows {
                                &above[..]
                            } else {
                                row(m + 1)
                            };
                            for i in 0..nx {
                                let (ip, im) = ((i + 1) % nx, (i + nx - 1) % nx);
                                let c = row(m);
                                let l = c[ip] + c[im] + a[i] + b[i] - 4.0 * c[i];
                                back[m * nx + i] = alpha * c[i] + beta * l * inv_h2;
                            }
                        }
                    }
                    let scale = r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                    let res = (back.iter().zip(&r)).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
                    assert!(
                        res < 1e-12 * scale,
                        "{nx}x{rows} {bc:?} shift {fraction}: residual {res:e}"
                    );
                }
            }
        }
    }
}
