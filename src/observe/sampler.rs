//! The time series (`timeseries.csv`: delta, kinetic energy, stresses) and the strip profiles
//! averaged over the end of a run (`profiles.csv`, with `profiles.png`, `velocity.png` and
//! `delta.png`), with the progress bar's report.

use super::apart::Apart;
use super::{Built, Entry, Observer, Report, Setup, Trigger, View};
use crate::analysis::{self, StripCopy, Strips};
use crate::error::Result;
use crate::flow::Flow;
use crate::integrate::Dynamics;
use crate::io::folder::Folder;
use crate::io::{AtomicFile, FileMark};
use crate::system::System;
use std::time::Instant;

/// One row of the time series.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Sample {
    pub step: u64,
    pub time: f64,
    pub strain: f64,
    pub delta: f64,
    pub kinetic_energy: f64,
    pub contacts: usize,
    pub max_overlap: f64,
    /// Contact part of the pressure tensor, sum d_x f_y / A.
    pub pressure_xy_contact: f64,
    /// Kinetic part of the pressure tensor, sum m dv_x dv_y / A.
    pub pressure_xy_kinetic: f64,
    pub tilt: f64,
}

impl Sample {
    /// Column names of timeseries.csv.
    pub const HEADER: &'static str = "step,t,strain,delta,kinetic_energy,contacts,max_overlap,pressure_xy_contact,pressure_xy_kinetic,shear_stress,tilt";

    /// Measure the current state (`gdot` gives the strain gdot t).
    pub fn measure(sys: &System, d: &Dynamics, gdot: f64) -> Sample {
        Sample::with_strips(sys, d, gdot, &Strips::measure(sys, 1.0))
    }

    /// [`measure`](Self::measure) with the state's unit strips already measured (delta is
    /// theirs: [`analysis::delta`] measures the same strips).
    pub fn with_strips(sys: &System, d: &Dynamics, gdot: f64, strips: &Strips) -> Sample {
        let radii: Vec<f64> = sys.species.iter().map(|s| s.radius).collect();
        Sample {
            delta: strips.delta_by_size(&radii),
            ..Sample::without_delta(sys, d, gdot)
        }
    }

    /// [`measure`](Self::measure) but for delta (NaN), which the strips give.
    pub fn without_delta(sys: &System, d: &Dynamics, gdot: f64) -> Sample {
        let st = &d.forces.stats;
        let flow = d.forces.flow.as_ref();
        let pc = st.virial[1] / sys.cell.area();
        let pk = analysis::kinetic_pressure_xy(sys, flow);
        Sample {
            step: sys.step,
            time: sys.time,
            strain: gdot * sys.time,
            delta: f64::NAN,
            kinetic_energy: analysis::fluctuation_kinetic_energy(sys, flow),
            contacts: st.contacts,
            max_overlap: st.max_overlap_ratio,
            pressure_xy_contact: pc,
            pressure_xy_kinetic: pk,
            tilt: sys.cell.tilt,
        }
    }

    /// The CSV row (shear_stress = -(P_xy contact + P_xy kinetic)).
    pub fn csv(&self) -> String {
        format!(
            "{},{},{},{},{},{},{},{},{},{},{}",
            self.step,
            self.time,
            self.strain,
            self.delta,
            self.kinetic_energy,
            self.contacts,
            self.max_overlap,
            self.pressure_xy_contact,
            self.pressure_xy_kinetic,
            -(self.pressure_xy_contact + self.pressure_xy_kinetic),
            self.tilt
        )
    }
}

/// Time-averaged strip profiles.
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub struct ProfileAccumulator {
    pub samples: usize,
    pub area_fraction: Vec<Vec<f64>>,
    pub vx_sum: Vec<f64>,
    pub vx_count: Vec<usize>,
    pub height: f64,
}

impl ProfileAccumulator {
    /// Whether sums read back from a checkpoint fit the strips `s` of the state: none yet (the
    /// first sample shapes them), or as many species and strips and the same strip height.
    pub fn fits(&self, s: &Strips) -> std::result::Result<(), String> {
        let fresh =
            self.area_fraction.is_empty() && self.vx_sum.is_empty() && self.vx_count.is_empty();
        if fresh && self.samples == 0 {
            return Ok(());
        }
        let strips = s.count.len();
        let shaped = self.area_fraction.len() == s.area_fraction.len()
            && self.area_fraction.iter().all(|a| a.len() == strips)
            && self.vx_sum.len() == strips
            && self.vx_count.len() == strips
            && self.height == s.height;
        if !shaped {
            return Err(format!(
                "the profile sums have another shape than the state's {} species in {strips} strips",
                s.area_fraction.len()
            ));
        }
        Ok(())
    }

    /// Add one measurement.
    pub fn add(&mut self, s: &Strips) {
        if self.samples == 0 {
            self.area_fraction = vec![vec![0.0; s.count.len()]; s.area_fraction.len()];
            self.vx_sum = vec![0.0; s.count.len()];
            self.vx_count = vec![0; s.count.len()];
            self.height = s.height;
        }
        self.samples += 1;
        for (acc, a) in self.area_fraction.iter_mut().zip(&s.area_fraction) {
            for (x, y) in acc.iter_mut().zip(a) {
                *x += y;
            }
        }
        for k in 0..s.count.len() {
            if s.count[k] > 0 {
                self.vx_sum[k] += s.mean_vx[k] * s.count[k] as f64;
                self.vx_count[k] += s.count[k];
            }
        }
    }

    /// profiles.csv text: y, the area fraction of each species `a_<name>` and in total c, the mean
    /// particle velocity vx against the flow u, the local shear rate, the local viscous length
    /// (Eq. zeta-final with the local |du/dy|, both mass conventions) and centres per sample.
    pub fn csv(&self, sys: &System, flow: &dyn Flow, eta: f64) -> String {
        let mut s = String::from("y");
        for sp in &sys.species {
            s.push_str(&format!(",a_{}", sp.name));
        }
        s.push_str(",c,vx,u,shear_rate,zeta,zeta_paper,centres_per_sample\n");
        let n = self.samples.max(1) as f64;
        for k in 0..self.vx_sum.len() {
            let y = (k as f64 + 0.5) * self.height;
            s.push_str(&format!("{y}"));
            let mut c = 0.0;
            for a in &self.area_fraction {
                s.push_str(&format!(",{}", a[k] / n));
                c += a[k] / n;
            }
            let vx = if self.vx_count[k] > 0 {
                self.vx_sum[k] / self.vx_count[k] as f64
            } else {
                f64::NAN
            };
            let g = flow.shear_rate(y, sys.time);
            let (z, zp) = analysis::zeta_both(sys, g.abs(), eta);
            s.push_str(&format!(
                ",{c},{vx},{},{g},{z},{zp},{}\n",
                crate::flow::velocity_x(flow, y, sys.time),
                self.vx_count[k] as f64 / n
            ));
        }
        s
    }
}

/// Samples the time series at the start and at the steps it observes, and accumulates the
/// strip profiles from step `window_start` of the run on; reports on the progress bar.
pub struct Sampler {
    out: AtomicFile,
    /// gdot, for the strain gdot t.
    pub gdot: f64,
    /// The first step of the run whose samples enter the profiles.
    pub window_start: u64,
    /// The first sample (of the start state).
    pub first: Option<Sample>,
    /// (strain, delta) of every sample.
    pub delta_series: Vec<(f64, f64)>,
    /// delta of the samples in the profile window.
    pub window_deltas: Vec<f64>,
    pub profiles: ProfileAccumulator,
    bar: indicatif::ProgressBar,
    started: Instant,
    /// Where the profiles and pictures go at the end, whether pictures are drawn, and eta (for
    /// the profiles' drag columns).
    finals: Option<(Folder, bool, f64)>,
    /// The radius of each species (for delta) and the number of disks.
    radii: Vec<f64>,
    disks: usize,
    /// The thread that measures the strips of a sample, the costliest part of it (the disks'
    /// areas in each strip, an asin and a square root per strip boundary a disk crosses), from
    /// a copy of the state ([`super::apart`]; None where it is not worth one or could not be
    /// started: then on the run's thread).
    strips: Option<Apart<StripCopy, Strips>>,
    /// The buffers of the last copy.
    spare: Option<StripCopy>,
    /// The sample whose strips that thread measures, and its step of the run.
    in_flight: Option<(Sample, u64)>,
    /// Whether the strips are measured on a thread of their own (else on the run's); None:
    /// when the process may use more than one CPU.
    strips_apart: Option<bool>,
}

/// The registry's sampler: `timeseries.csv` every `output.sample_every` steps and after the
/// last, the profiles over the window, and their table and pictures at the end.
pub const ENTRY: Entry = Entry {
    name: "sampler",
    appends: &["timeseries.csv"],
    build: |s: &Setup| -> Result<Built> {
        let bar = super::progress_bar(
            s.progress,
            s.steps,
            "{bar:30} {pos}/{len} steps  {msg}  ETA {eta}",
        );
        let out = s.folder.file(ENTRY.appends[0])?;
        let mut sampler = Sampler::new(out, s.shear_rate, s.window_start, bar);
        sampler.finals = Some((s.folder.clone(), s.pictures, s.viscosity));
        let sampler: Box<dyn Observer> = Box::new(sampler);
        Ok(Some((Trigger::EveryAndLast(s.sample_every), sampler)))
    },
};

impl Sampler {
    /// A sampler writing the file `out`, reporting on `bar`.
    pub fn new(
        out: impl Into<std::path::PathBuf>,
        gdot: f64,
        window_start: u64,
        bar: indicatif::ProgressBar,
    ) -> Self {
        Sampler {
            out: AtomicFile::new(out),
            gdot,
            window_start,
            first: None,
            delta_series: vec![],
            window_deltas: vec![],
            profiles: ProfileAccumulator::default(),
            bar,
            started: Instant::now(),
            finals: None,
            radii: vec![],
            disks: 0,
            strips: None,
            spare: None,
            in_flight: None,
            strips_apart: None,
        }
    }

    /// The same sampler measuring the strips on the run's thread (`false`) or on a thread of
    /// their own however many CPUs (`true`).
    pub fn strips_apart(mut self, apart: bool) -> Self {
        self.strips_apart = Some(apart);
        self
    }

    /// Record sample `s` taken after step `k` of the run with its `strips`: its delta, its
    /// row, the profile window, the progress bar.
    fn record(&mut self, mut s: Sample, k: u64, strips: &Strips) -> Result<()> {
        s.delta = strips.delta_by_size(&self.radii);
        self.row(&s)?;
        if k >= self.window_start {
            self.profiles.add(strips);
            self.window_deltas.push(s.delta);
        }
        let elapsed = self.started.elapsed().as_secs_f64();
        self.bar.set_message(format!(
            "strain {:.1}  delta {:.4}  {:.2e} particle-steps/s",
            s.strain,
            s.delta,
            self.rate(k, elapsed)
        ));
        Ok(())
    }

    /// Complete the sample in flight, if any.
    fn complete(&mut self) -> Result<()> {
        match (self.in_flight.take(), self.strips.as_mut()) {
            (Some((s, k)), Some(t)) => {
                let (copy, strips) = t.receive();
                self.spare = Some(copy);
                self.record(s, k, &strips)
            }
            _ => Ok(()),
        }
    }

    /// Particle-steps per second of `k` steps over `elapsed` seconds.
    fn rate(&self, k: u64, elapsed: f64) -> f64 {
        self.disks as f64 * k as f64 / elapsed.max(1e-9)
    }

    /// What the samples of a run of `sys` need: its species' radii, its disk count and the
    /// strips' thread.
    fn prepare(&mut self, sys: &System) {
        self.radii = sys.species.iter().map(|s| s.radius).collect();
        self.disks = sys.len();
        if self.strips.is_none() {
            let measure = |copy: &mut StripCopy| Strips::measure_disks(copy.disks(), 1.0);
            self.strips = Apart::start_if(self.strips_apart, "lanes-strips", measure);
        }
    }

    fn row(&mut self, s: &Sample) -> Result<()> {
        writeln!(self.out.writer(), "{}", s.csv()).map_err(|e| self.out.err(e))?;
        self.delta_series.push((s.strain, s.delta));
        Ok(())
    }
}

/// What a [`Sampler`] keeps in a checkpoint.
#[derive(serde::Serialize, serde::Deserialize)]
struct SamplerState {
    file: FileMark,
    first: Option<Sample>,
    delta_series: Vec<(f64, f64)>,
    window_deltas: Vec<f64>,
    profiles: ProfileAccumulator,
}

impl Observer for Sampler {
    fn name(&self) -> &'static str {
        ENTRY.name
    }

    /// delta at the start, at the end and over the window; `profiles.csv`, and with pictures
    /// `profiles.png`, `velocity.png` and `delta.png`.
    fn finish(&mut self, v: &View, report: &mut Report) -> Result<()> {
        self.complete()?;
        let first = self.first.expect("the sampler begins with the run");
        let deltas = &self.window_deltas;
        report.delta_initial = first.delta;
        report.delta_final = self.delta_series.last().map_or(first.delta, |p| p.1);
        report.delta_final_window_mean = match deltas.is_empty() {
            true => f64::NAN,
            false => deltas.iter().sum::<f64>() / deltas.len() as f64,
        };
        let Some((folder, pictures, eta)) = &self.finals else {
            return Ok(());
        };
        let (sys, flow) = (v.state, v.dynamics.forces.flow.as_ref());
        let csv = self.profiles.csv(sys, flow, *eta);
        crate::io::write_atomic(&folder.file("profiles.csv")?, csv.as_bytes())?;
        if *pictures {
            profile_pictures(&self.profiles, sys, flow, folder)?;
            crate::plot::lines(
                &folder.file("delta.png")?,
                "segregation parameter",
                "gdot t",
                "delta",
                &[crate::plot::Series {
                    label: String::new(),
                    points: &self.delta_series,
                }],
            )?;
        }
        Ok(())
    }

    fn save(&mut self, _v: &View) -> Result<Option<String>> {
        self.complete()?;
        crate::checkpoint::to_json(&SamplerState {
            file: self.out.mark()?,
            first: self.first,
            delta_series: self.delta_series.clone(),
            window_deltas: self.window_deltas.clone(),
            profiles: self.profiles.clone(),
        })
        .map(Some)
    }

    fn resume(&mut self, saved: Option<&str>, v: &View) -> Result<()> {
        let strips = Strips::measure(v.state, 1.0);
        let s: SamplerState =
            super::saved_state_fitting(self.name(), saved, |s: &SamplerState| {
                if s.first.is_none() {
                    return Err("no first sample (a run's checkpoint always holds one)".into());
                }
                s.profiles.fits(&strips)
            })?;
        self.out.resume(&s.file)?;
        self.first = s.first;
        self.delta_series = s.delta_series;
        self.window_deltas = s.window_deltas;
        self.profiles = s.profiles;
        self.started = Instant::now();
        self.bar.set_position(v.step);
        self.prepare(v.state);
        Ok(())
    }

    fn begin(&mut self, v: &View) -> Result<()> {
        self.out.start()?;
        writeln!(self.out.writer(), "{}", Sample::HEADER).map_err(|e| self.out.err(e))?;
        let s = Sample::measure(v.state, v.dynamics, self.gdot);
        self.first = Some(s);
        self.started = Instant::now();
        self.prepare(v.state);
        self.row(&s)
    }

    fn observe(&mut self, v: &View) -> Result<()> {
        // The last sample's row first; this one's strips (measured once: the sample's delta
        // and the profiles' window both read them) on their thread while the run goes on.
        self.complete()?;
        let s = Sample::without_delta(v.state, v.dynamics, self.gdot);
        self.bar.set_position(v.step);
        match self.strips.as_mut() {
            Some(t) => {
                let copy = match self.spare.take() {
                    Some(mut c) => {
                        c.copy_from(v.state);
                        c
                    }
                    None => StripCopy::of(v.state),
                };
                t.send(copy);
                self.in_flight = Some((s, v.step));
                Ok(())
            }
            None => self.record(s, v.step, &Strips::measure(v.state, 1.0)),
        }
    }

    fn end(&mut self, _v: &View) -> Result<()> {
        let completed = self.complete();
        self.bar.finish_and_clear();
        completed.and(self.out.finish())
    }

    fn reads_contact_stats(&self) -> bool {
        true
    }
}

/// profiles.png (area fractions against y) and velocity.png (mean v_x of the disks against u(y)).
fn profile_pictures(
    p: &ProfileAccumulator,
    sys: &System,
    flow: &dyn Flow,
    folder: &Folder,
) -> Result<()> {
    let n = p.samples.max(1) as f64;
    let ys: Vec<f64> = (0..p.vx_sum.len())
        .map(|k| (k as f64 + 0.5) * p.height)
        .collect();
    let mut curves: Vec<(String, Vec<(f64, f64)>)> = sys
        .species
        .iter()
        .zip(&p.area_fraction)
        .map(|(s, a)| {
            (
                format!("a_{}", s.name),
                ys.iter().zip(a).map(|(y, v)| (*y, v / n)).collect(),
            )
        })
        .collect();
    let total: Vec<(f64, f64)> = (0..ys.len())
        .map(|k| (ys[k], p.area_fraction.iter().map(|a| a[k] / n).sum()))
        .collect();
    curves.push(("c (all)".into(), total));
    let series: Vec<crate::plot::Series> = curves
        .iter()
        .map(|(l, pts)| crate::plot::Series {
            label: l.clone(),
            points: pts,
        })
        .collect();
    crate::plot::lines(
        &folder.file("profiles.png")?,
        "area fraction profiles (end of run)",
        "y",
        "area fraction",
        &series,
    )?;
    let vx: Vec<(f64, f64)> = (0..ys.len())
        .filter(|&k| p.vx_count[k] > 0)
        .map(|k| (ys[k], p.vx_sum[k] / p.vx_count[k] as f64))
        .collect();
    let u: Vec<(f64, f64)> = (ys.iter())
        .map(|&y| (y, crate::flow::velocity_x(flow, y, sys.time)))
        .collect();
    crate::plot::lines(
        &folder.file("velocity.png")?,
        "velocity profile (end of run)",
        "y",
        "v_x",
        &[
            crate::plot::Series {
                label: "disks".into(),
                points: &vx,
            },
            crate::plot::Series {
                label: "u(y)".into(),
                points: &u,
            },
        ],
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;
    use crate::observe::apart;
    use crate::recipe;

    /// The strips measured on their own thread give the time series and the window's deltas
    /// that measuring them on the run's thread gives, bit for bit (the profiles, which the
    /// same strips feed, are compared in the run folders of `scripts/regression-outputs`).
    #[test]
    fn the_strips_thread_changes_no_bit() {
        let runs = apart::both_ways(330, 40, |path, apart| {
            let bar = indicatif::ProgressBar::hidden();
            let sampler = Sampler::new(path, 0.01, 150, bar);
            Box::new(sampler.strips_apart(apart))
        });
        let (apart, inline) = (&runs[0], &runs[1]);
        let numbers = |r: &Report| {
            [r.delta_initial, r.delta_final, r.delta_final_window_mean].map(f64::to_bits)
        };
        assert_eq!(apart.0.iter().filter(|&&b| b == b'\n').count(), 11);
        assert!(apart.0 == inline.0, "the time series differ");
        assert_eq!(numbers(&apart.1), numbers(&inline.1));
    }

    /// A copy of the state measures as the state does.
    #[test]
    fn strips_of_a_copy_are_the_strips_of_the_state() {
        let set = ["system.box=[20.0,20.0]".to_string()];
        let cfg = Config::load(None, &set).unwrap();
        let sys = recipe::prepare(&cfg).unwrap();
        let mut copy = StripCopy::of(&System::new(sys.cell.clone(), vec![]));
        copy.copy_from(&sys);
        let (a, b) = (
            Strips::measure(&sys, 1.0),
            Strips::measure_disks(copy.disks(), 1.0),
        );
        assert_eq!(format!("{a:?}"), format!("{b:?}"));
        assert!(a.area_fraction.iter().flatten().any(|&x| x > 0.0));
    }
}
