//! The solved fluid's record: its flow rate at every sample (`fluid_timeseries.csv`), and over
//! the last half of the run the x-averaged velocity profile with its fluctuation along x and in
//! time (`fluid_profile.csv`), against the pure fluid's laminar profile and a parabolic fit,
//! with the flattening and the stationarity that `summary.json` reports, and its pictures
//! (`snapshot_fluid.png`, `fluid_profile.png`).

use super::{Built, Entry, Observer, Report, Setup, Trigger, View};
use crate::error::Result;
use crate::flow::Fluid;
use crate::io::folder::Folder;
use crate::io::{AtomicFile, FileMark};
use crate::system::System;
use serde::Serialize;

/// What a run reports of its solved fluid.
#[derive(Debug, Clone, Serialize)]
pub struct FluidSummary {
    /// Re = rho u_c (L/2) / eta, u_c the pure fluid's centre velocity (the walls' speed for
    /// Couette), L the height.
    pub reynolds: f64,
    pub fluid_density: f64,
    pub grid_spacing: f64,
    pub grid_cells: [usize; 2],
    /// The viscous term's time stepping: "explicit" or "crank_nicolson".
    pub viscous_scheme: crate::fluid::ViscousScheme,
    /// The drag's coupling to the fluid: "uncorrected", "undisturbed" or "filtered".
    pub coupling: crate::fluid::selfinduced::Coupling,
    /// The filtered coupling's kernel half-width W (only with it).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub filter_width: Option<f64>,
    /// The mean flow rate (integral of u_x over y, per unit depth) over the last half.
    pub flow_rate: f64,
    /// The pure fluid's laminar flow rate under the same driving, on the same grid (h times the
    /// sum of the laminar profile at the rows: the flow rate the solver gives the pure fluid).
    pub flow_rate_pure: f64,
    /// The relative standard deviation of the flow rate over the last half.
    pub stationarity: f64,
    /// The flow rate's drift over the last half: the least-squares line's change across the
    /// window, relative to the mean (negative: falling).
    pub flow_rate_drift: f64,
    /// The relative standard deviation of the flow rate about that line (the fluctuation
    /// without the drift).
    pub stationarity_detrended: f64,
    /// Re with the disks: rho u(centre) (L/2) / eta, u(centre) the mean profile's centre value
    /// (the rows within L/10 of the centre line) over the last half.
    pub reynolds_with_disks: f64,
    /// The mean profile's shape against a parabola: a driven channel's only (whose laminar
    /// profile is one); absent for Couette flow and a periodic box.
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub shape: Option<ProfileShape>,
    /// The largest |div u| after a step, in units of u_c / h (0 for a fluid without a velocity
    /// scale).
    pub max_divergence: f64,
    /// The fluid's x-momentum change since its start less the impulses of its budget (body
    /// force, walls' stress, point forces; [`crate::fluid::Budget`]), over the largest of those
    /// impulses: rounding level.
    pub momentum_budget_residual: f64,
}

/// A driven channel's mean profile against its parabolic fit.
#[derive(Debug, Clone, Serialize)]
pub struct ProfileShape {
    /// 1 - u(centre) / fit(centre): how much flatter than the parabolic fit the mean profile is
    /// in the centre (u and the fit averaged over the rows within L/10 of the centre line;
    /// positive: flatter; 0 for a parabola).
    pub flattening: f64,
    /// The parabolic fit u = a + b y + c y^2 of the mean profile (least squares over the rows).
    pub parabolic_fit: [f64; 3],
    /// The mean profile's deviation from its parabolic fit over all rows, root mean square and
    /// largest, in units of the fit's largest value.
    pub fit_deviation_rms: f64,
    pub fit_deviation_max: f64,
    /// The fit at the two walls (y = 0, L) in units of its largest value (0 for a parabola
    /// that meets the no-slip walls).
    pub fit_wall_values: [f64; 2],
}

/// The columns of `fluid_timeseries.csv`: the flow rate, then the x forces of the fluid's last
/// step (the body force over the box, the bottom and the top wall's stress on the fluid, the
/// drag on the disks, whose opposite the fluid takes) and the x-momenta of the fluid and of
/// the disks. (The walls reflect the disks specularly: they give them no x-impulse.)
pub const TIMESERIES_HEADER: &str = "step,t,flow_rate,driving_force,wall_stress_bottom,wall_stress_top,drag_on_disks,fluid_momentum,disk_momentum";

/// [`FluidSummary::momentum_budget_residual`] of the fluid now.
fn budget_residual(ns: &crate::fluid::NavierStokes) -> f64 {
    let b = ns.budget;
    let scale = [
        b.impulse_driving.abs(),
        b.impulse_walls[0].abs() + b.impulse_walls[1].abs(),
        b.impulse_points.abs(),
    ]
    .into_iter()
    .fold(0.0, f64::max);
    match scale > 0.0 {
        true => b.residual(ns.momentum().x) / scale,
        false => 0.0,
    }
}

/// Records the solved fluid at the steps it observes.
pub struct FluidRecorder {
    out: AtomicFile,
    /// The first step of the run whose samples enter the profile (the last half).
    pub window_start: u64,
    /// (step, time, flow rate) of every sample.
    pub flow_rates: Vec<(u64, f64, f64)>,
    /// Per row: sum of u over x and the samples, and of u^2; the number of values.
    sum: Vec<f64>,
    sum2: Vec<f64>,
    count: usize,
    max_div: f64,
    /// Where the profile and pictures go at the end, whether pictures are drawn, and gdot.
    finals: Option<(Folder, bool, f64)>,
}

fn fluid<'a>(v: &View<'a>) -> Option<&'a dyn Fluid> {
    v.dynamics.forces.flow.fluid()
}

impl FluidRecorder {
    /// A recorder writing the file `out`, averaging the profile from `window_start` on.
    pub fn new(out: impl Into<std::path::PathBuf>, window_start: u64) -> FluidRecorder {
        FluidRecorder {
            out: AtomicFile::new(out),
            window_start,
            flow_rates: vec![],
            sum: vec![],
            sum2: vec![],
            count: 0,
            max_div: 0.0,
            finals: None,
        }
    }

    fn sample(&mut self, v: &View) -> Result<()> {
        let Some(f) = fluid(v) else {
            return Ok(());
        };
        let q = f.flow_rate();
        let b = f.grid().budget;
        let disks: f64 = (v.state.mass.iter().zip(&v.state.vel))
            .map(|(m, u)| m * u.x)
            .sum();
        writeln!(
            self.out.writer(),
            "{},{},{},{},{},{},{},{},{}",
            v.state.step,
            v.state.time,
            q,
            b.driving,
            b.walls[0],
            b.walls[1],
            -b.points,
            f.grid().momentum().x,
            disks
        )
        .map_err(|e| self.out.err(e))?;
        self.flow_rates.push((v.step, v.state.time, q));
        let scale = f.u_centre().abs();
        if scale > 0.0 {
            self.max_div = self.max_div.max(f.grid().divergence_max() / scale);
        }
        if v.step >= self.window_start {
            let nx = f.grid().params.nx;
            if self.sum.is_empty() {
                self.sum = vec![0.0; f.grid().params.ny];
                self.sum2 = vec![0.0; f.grid().params.ny];
            }
            let g = f.grid();
            for (j, row) in g.u.chunks(nx).enumerate() {
                // Lees-Edwards: the fields are peculiar; the profile is the lab frame's.
                if g.shear_rate().is_some() {
                    let s = g.mean_shear((j as f64 + 0.5) * g.params.h);
                    self.sum[j] += row.iter().map(|u| u + s).sum::<f64>();
                    self.sum2[j] += row.iter().map(|u| (u + s) * (u + s)).sum::<f64>();
                    continue;
                }
                self.sum[j] += row.iter().sum::<f64>();
                self.sum2[j] += row.iter().map(|u| u * u).sum::<f64>();
            }
            self.count += nx;
        }
        Ok(())
    }

    /// The flow rate over the window: its mean, its standard deviation, its drift across the
    /// window (the least-squares line's change) and its standard deviation about that line.
    fn window_flow_rate(&self) -> (f64, f64, f64, f64) {
        let half: Vec<f64> = (self.flow_rates.iter())
            .filter(|r| r.0 >= self.window_start)
            .map(|r| r.2)
            .collect();
        let q_mean = half.iter().sum::<f64>() / half.len().max(1) as f64;
        let q_std = (half.iter().map(|q| (q - q_mean).powi(2)).sum::<f64>()
            / half.len().max(1) as f64)
            .sqrt();
        // The least-squares line through the window's flow rates (against the sample index:
        // the samples are evenly spaced), its change across the window and the rest about it.
        let m = half.len() as f64;
        let (drift, q_std_detrended) = if half.len() >= 3 {
            let kc = 0.5 * (m - 1.0);
            let sxx: f64 = (0..half.len()).map(|k| (k as f64 - kc).powi(2)).sum();
            let sxy: f64 = (half.iter().enumerate())
                .map(|(k, q)| (k as f64 - kc) * (q - q_mean))
                .sum();
            let slope = sxy / sxx;
            let rest = (half.iter().enumerate())
                .map(|(k, q)| (q - q_mean - slope * (k as f64 - kc)).powi(2))
                .sum::<f64>();
            (slope * (m - 1.0), (rest / m).sqrt())
        } else {
            (0.0, q_std)
        };
        (q_mean, q_std, drift, q_std_detrended)
    }

    /// The profile table (`fluid_profile.csv`) and the summary, from the fluid at the end.
    pub fn profile_and_summary(&self, f: &dyn Fluid) -> (String, FluidSummary) {
        let (h, ny) = (f.grid().params.h, f.grid().params.ny);
        let height = f.grid().size().1;
        let n = self.count.max(1) as f64;
        let ys: Vec<f64> = (0..ny).map(|j| (j as f64 + 0.5) * h).collect();
        let (mean, std): (Vec<f64>, Vec<f64>) = if self.count == 0 {
            (f.grid().mean_profile(), vec![0.0; ny])
        } else {
            (0..ny)
                .map(|j| {
                    let m = self.sum[j] / n;
                    (m, (self.sum2[j] / n - m * m).max(0.0).sqrt())
                })
                .unzip()
        };
        let fit = parabola(&ys, &mean);
        let at = |y: f64| fit[0] + fit[1] * y + fit[2] * y * y;
        // The rows within L/10 of the centre line: their mean against the fit's mean there.
        let centre: Vec<(f64, f64)> = (ys.iter().zip(&mean))
            .filter(|(y, _)| (**y - 0.5 * height).abs() <= 0.1 * height)
            .map(|(y, u)| (*u, at(*y)))
            .collect();
        let u_centre = centre.iter().map(|c| c.0).sum::<f64>();
        let fit_centre = centre.iter().map(|c| c.1).sum::<f64>();
        let (q_mean, q_std, drift, q_std_detrended) = self.window_flow_rate();
        let relative = |x: f64| if q_mean != 0.0 { x / q_mean.abs() } else { 0.0 };
        // The fit's largest value (its vertex inside the channel, else the larger end).
        let fit_max = [0.0, height, -fit[1] / (2.0 * fit[2])]
            .into_iter()
            .filter(|y| (0.0..=height).contains(y))
            .map(|y| at(y).abs())
            .fold(0.0, f64::max);
        let unit = |x: f64| if fit_max > 0.0 { x / fit_max } else { 0.0 };
        let dev: Vec<f64> = ys.iter().zip(&mean).map(|(y, u)| u - at(*y)).collect();
        let dev_rms = (dev.iter().map(|d| d * d).sum::<f64>() / ny.max(1) as f64).sqrt();
        let dev_max = dev.iter().map(|d| d.abs()).fold(0.0, f64::max);
        let centre_rows = centre.len().max(1) as f64;
        let eta = f.grid().params.viscosity;
        let reynolds_with_disks =
            f.grid().params.density * (u_centre / centre_rows) * 0.5 * height / eta;
        // A driven channel (walls at rest, a body force): its laminar profile is a parabola, and
        // the mean profile is held against a parabolic fit.
        let p = &f.grid().params;
        let channel = matches!(p.boundary, crate::fluid::FluidBoundary::Walls { bottom, top } if bottom == 0.0 && top == 0.0)
            && p.body_force[0] != 0.0;
        let mut csv = String::from(match channel {
            true => "y,ux,ux_std,laminar,parabolic_fit\n",
            false => "y,ux,ux_std,laminar\n",
        });
        for j in 0..ny {
            csv.push_str(&format!(
                "{},{},{},{}",
                ys[j],
                mean[j],
                std[j],
                f.laminar(ys[j])
            ));
            match channel {
                true => csv.push_str(&format!(",{}\n", at(ys[j]))),
                false => csv.push('\n'),
            }
        }
        let summary = FluidSummary {
            reynolds: f.reynolds(),
            fluid_density: f.grid().params.density,
            grid_spacing: h,
            grid_cells: [f.grid().params.nx, ny],
            viscous_scheme: f.grid().params.viscous,
            coupling: f.coupling(),
            filter_width: f.filter_width(),
            flow_rate: q_mean,
            flow_rate_pure: ys.iter().map(|&y| f.laminar(y)).sum::<f64>() * h,
            stationarity: relative(q_std),
            flow_rate_drift: relative(drift),
            stationarity_detrended: relative(q_std_detrended),
            reynolds_with_disks,
            shape: channel.then(|| ProfileShape {
                flattening: if fit_centre != 0.0 {
                    1.0 - u_centre / fit_centre
                } else {
                    0.0
                },
                parabolic_fit: fit,
                fit_deviation_rms: unit(dev_rms),
                fit_deviation_max: unit(dev_max),
                fit_wall_values: [unit(at(0.0)), unit(at(height))],
            }),
            max_divergence: self.max_div,
            momentum_budget_residual: budget_residual(f.grid()),
        };
        (csv, summary)
    }
}

/// The least-squares parabola a + b y + c y^2 through the points (normal equations, centred in
/// y for conditioning).
pub fn parabola(y: &[f64], u: &[f64]) -> [f64; 3] {
    let n = y.len() as f64;
    let yc = y.iter().sum::<f64>() / n.max(1.0);
    let mut a = [[0.0f64; 3]; 3];
    let mut r = [0.0f64; 3];
    for (&yi, &ui) in y.iter().zip(u) {
        let t = yi - yc;
        let basis = [1.0, t, t * t];
        for p in 0..3 {
            for q in 0..3 {
                a[p][q] += basis[p] * basis[q];
            }
            r[p] += basis[p] * ui;
        }
    }
    // Gaussian elimination of the 3 x 3 system.
    #[allow(clippy::needless_range_loop)]
    for k in 0..3 {
        let piv = a[k][k];
        if piv == 0.0 {
            return [0.0; 3];
        }
        for i in k + 1..3 {
            let m = a[i][k] / piv;
            for j in k..3 {
                a[i][j] -= m * a[k][j];
            }
            r[i] -= m * r[k];
        }
    }
    let mut c = [0.0f64; 3];
    for k in (0..3).rev() {
        let s: f64 = (k + 1..3).map(|j| a[k][j] * c[j]).sum();
        c[k] = (r[k] - s) / a[k][k];
    }
    // Back from t = y - yc: a + b (y - yc) + c (y - yc)^2.
    [
        c[0] - c[1] * yc + c[2] * yc * yc,
        c[1] - 2.0 * c[2] * yc,
        c[2],
    ]
}

/// What a [`FluidRecorder`] keeps in a checkpoint.
#[derive(serde::Serialize, serde::Deserialize)]
struct RecorderState {
    file: FileMark,
    flow_rates: Vec<(u64, f64, f64)>,
    sum: Vec<f64>,
    sum2: Vec<f64>,
    count: usize,
    max_div: f64,
}

/// The registry's fluid recorder, for a solved fluid: `fluid_timeseries.csv` every
/// `output.sample_every` steps and after the last, the profile over the last half.
pub const ENTRY: Entry = Entry {
    name: "fluid recorder",
    appends: &["fluid_timeseries.csv"],
    build: |s: &Setup| -> Result<Built> {
        if !s.solved {
            return Ok(None);
        }
        let mut rec = FluidRecorder::new(s.folder.file(ENTRY.appends[0])?, s.steps / 2);
        rec.finals = Some((s.folder.clone(), s.pictures, s.shear_rate));
        let rec: Box<dyn Observer> = Box::new(rec);
        Ok(Some((Trigger::EveryAndLast(s.sample_every), rec)))
    },
};

impl Observer for FluidRecorder {
    fn name(&self) -> &'static str {
        ENTRY.name
    }

    /// `fluid_profile.csv` and the summary; with pictures `snapshot_fluid.png` and
    /// `fluid_profile.png`.
    fn finish(&mut self, v: &View, report: &mut Report) -> Result<()> {
        let (Some(f), Some((folder, pictures, gdot))) = (fluid(v), &self.finals) else {
            return Ok(());
        };
        let (csv, summary) = self.profile_and_summary(f);
        crate::io::write_atomic(&folder.file("fluid_profile.csv")?, csv.as_bytes())?;
        if *pictures {
            fluid_pictures(v.state, f, &summary, *gdot, folder)?;
        }
        report.fluid = Some(summary);
        Ok(())
    }

    fn save(&mut self, _v: &View) -> Result<Option<String>> {
        crate::checkpoint::to_json(&RecorderState {
            file: self.out.mark()?,
            flow_rates: self.flow_rates.clone(),
            sum: self.sum.clone(),
            sum2: self.sum2.clone(),
            count: self.count,
            max_div: self.max_div,
        })
        .map(Some)
    }

    fn resume(&mut self, saved: Option<&str>, v: &View) -> Result<()> {
        let rows = fluid(v).map_or(0, |f| f.grid().params.ny);
        let s: RecorderState =
            super::saved_state_fitting(self.name(), saved, |s: &RecorderState| {
                match s.sum.is_empty() || (s.sum.len() == rows && s.sum2.len() == rows) {
                    true => Ok(()),
                    false => Err(format!(
                        "its profile sums do not have the fluid's {rows} rows"
                    )),
                }
            })?;
        self.out.resume(&s.file)?;
        self.flow_rates = s.flow_rates;
        self.sum = s.sum;
        self.sum2 = s.sum2;
        self.count = s.count;
        self.max_div = s.max_div;
        Ok(())
    }

    fn begin(&mut self, v: &View) -> Result<()> {
        self.out.start()?;
        writeln!(self.out.writer(), "{}", TIMESERIES_HEADER).map_err(|e| self.out.err(e))?;
        self.sample(v)
    }

    fn observe(&mut self, v: &View) -> Result<()> {
        self.sample(v)
    }

    fn end(&mut self, _v: &View) -> Result<()> {
        self.out.finish()
    }
}

/// A solved fluid's pictures: `snapshot_fluid.png`, the final configuration over the fluid's
/// speed (the paper's Fig. 8), and `fluid_profile.png`, the mean profile of the last half against
/// the laminar one and the parabolic fit (Fig. 9).
fn fluid_pictures(
    sys: &System,
    f: &dyn Fluid,
    summary: &FluidSummary,
    gdot: f64,
    folder: &Folder,
) -> Result<()> {
    let ns = f.grid();
    let (nx, ny, h) = (ns.params.nx, ns.params.ny, ns.params.h);
    let speed: Vec<f64> = (0..ny)
        .flat_map(|j| (0..nx).map(move |i| (i, j)))
        .map(|(i, j)| {
            let x = crate::boundary::Vec2::new((i as f64 + 0.5) * h, (j as f64 + 0.5) * h);
            ns.velocity_at(x).norm()
        })
        .collect();
    let max = speed.iter().cloned().fold(0.0, f64::max);
    let field = crate::plot::Field {
        nx,
        ny,
        values: &speed,
        max,
    };
    let title = format!(
        "gdot*t = {:.1}   Re = {:.0}   fluid speed (white 0, blue {:.3})",
        gdot * sys.time,
        f.reynolds(),
        max
    );
    let path = folder.file("snapshot_fluid.png")?;
    crate::plot::snapshot_on(sys, &path, 800, max.max(1e-12), &title, Some(&field))?;
    let csv = crate::io::text::read_text(&folder.file("fluid_profile.csv")?)?;
    let rows: Vec<Vec<f64>> = (csv.lines().skip(1))
        .map(|l| l.split(',').filter_map(|v| v.parse().ok()).collect())
        .collect();
    let col = |k: usize| -> Vec<(f64, f64)> {
        (rows.iter())
            .filter_map(|r| Some((*r.first()?, *r.get(k)?)))
            .collect()
    };
    let (measured, laminar, fit) = (col(1), col(3), col(4));
    let series = |label: &str, points| crate::plot::Series {
        label: label.into(),
        points,
    };
    let (shape, mut lines) = match &summary.shape {
        Some(s) => (
            format!("flattening {:.3}, ", s.flattening),
            vec![series("parabolic fit", &fit)],
        ),
        None => (String::new(), vec![]),
    };
    lines.insert(0, series("laminar, pure fluid", &laminar));
    crate::plot::points_and_lines(
        &folder.file("fluid_profile.png")?,
        &format!(
            "fluid velocity profile, last half ({shape}flow rate {:.3} of laminar {:.3})",
            summary.flow_rate, summary.flow_rate_pure
        ),
        "y",
        "u_x",
        &[series("with disks", &measured)],
        &lines,
    )
}

#[cfg(test)]
mod tests {
    #[test]
    fn parabola_fits_a_parabola_exactly() {
        let y: Vec<f64> = (0..11).map(|j| 2.0 * j as f64 + 1.0).collect();
        let u: Vec<f64> = y.iter().map(|y| 0.3 - 0.02 * y + 0.001 * y * y).collect();
        let [a, b, c] = super::parabola(&y, &u);
        assert!((a - 0.3).abs() < 1e-12 && (b + 0.02).abs() < 1e-13 && (c - 0.001).abs() < 1e-14);
    }
}
