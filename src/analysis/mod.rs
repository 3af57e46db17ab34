//! Read-only measurements: strip area fractions with exact disk-strip intersections, the
//! segregation parameter delta, velocity profiles, fluctuation kinetic energy, pressure tensor,
//! and the viscous length zeta.

use crate::boundary::{Cell, Vec2};
use crate::flow::Flow;
use crate::system::System;
use std::f64::consts::PI;

/// Area of a disk of radius r below the line at height d above its centre:
/// A(d) = d sqrt(r^2 - d^2) + r^2 asin(d/r) + pi r^2 / 2, clamped to [0, pi r^2].
#[inline]
pub fn disk_area_below(r: f64, d: f64) -> f64 {
    if d <= -r {
        0.0
    } else if d >= r {
        PI * r * r
    } else {
        d * (r * r - d * d).sqrt() + r * r * (d / r).asin() + 0.5 * PI * r * r
    }
}

/// Horizontal strips of equal height covering [0, ly): area fractions per species and
/// centre-counted velocity statistics per strip.
#[derive(Debug, Clone, PartialEq)]
pub struct Strips {
    /// Strip height (ly / count).
    pub height: f64,
    /// `area_fraction[k][s]`: area of species k inside strip s divided by the strip area.
    pub area_fraction: Vec<Vec<f64>>,
    /// Mean v_x of the disks whose centres lie in each strip (NaN when empty).
    pub mean_vx: Vec<f64>,
    /// Number of disk centres in each strip.
    pub count: Vec<usize>,
}

/// What a strip measurement reads of a state: the cell, the species count and the disks'
/// positions, velocities, images, radii and species.
#[derive(Debug, Clone, Copy)]
pub struct StripDisks<'a> {
    pub cell: &'a Cell,
    pub species: usize,
    pub pos: &'a [Vec2],
    pub vel: &'a [Vec2],
    pub image: &'a [[i32; 2]],
    pub radius: &'a [f64],
    pub kind: &'a [u8],
}

impl<'a> StripDisks<'a> {
    /// The parts of `sys` a strip measurement reads.
    pub fn of(sys: &'a System) -> StripDisks<'a> {
        StripDisks {
            cell: &sys.cell,
            species: sys.species.len(),
            pos: &sys.pos,
            vel: &sys.vel,
            image: &sys.image,
            radius: &sys.radius,
            kind: &sys.kind,
        }
    }
}

/// A copy of what a strip measurement reads of a state ([`StripDisks`]), to measure apart from
/// it (on another thread while the run goes on); copied into the same buffers each time.
#[derive(Debug, Clone)]
pub struct StripCopy {
    cell: Cell,
    species: usize,
    pos: Vec<Vec2>,
    vel: Vec<Vec2>,
    image: Vec<[i32; 2]>,
    radius: Vec<f64>,
    kind: Vec<u8>,
}

impl StripCopy {
    /// A copy of the parts of `sys` a strip measurement reads.
    pub fn of(sys: &System) -> StripCopy {
        let d = StripDisks::of(sys);
        StripCopy {
            cell: sys.cell.clone(),
            species: d.species,
            pos: d.pos.to_vec(),
            vel: d.vel.to_vec(),
            image: d.image.to_vec(),
            radius: d.radius.to_vec(),
            kind: d.kind.to_vec(),
        }
    }

    /// Copy the parts of `sys` a strip measurement reads into this copy's buffers.
    pub fn copy_from(&mut self, sys: &System) {
        self.cell = sys.cell.clone();
        self.species = sys.species.len();
        self.pos.clone_from(&sys.pos);
        self.vel.clone_from(&sys.vel);
        self.image.clone_from(&sys.image);
        self.radius.clone_from(&sys.radius);
        self.kind.clone_from(&sys.kind);
    }

    /// The copy as the disks [`Strips::measure_disks`] reads.
    pub fn disks(&self) -> StripDisks<'_> {
        StripDisks {
            cell: &self.cell,
            species: self.species,
            pos: &self.pos,
            vel: &self.vel,
            image: &self.image,
            radius: &self.radius,
            kind: &self.kind,
        }
    }
}

impl Strips {
    /// Strips of height as close as possible to `height` (count = round(ly/height)).
    pub fn measure(sys: &System, height: f64) -> Strips {
        Strips::measure_disks(StripDisks::of(sys), height)
    }

    /// [`measure`](Self::measure) of the disks `d` (of a state or of a copy of it: the same
    /// bits).
    pub fn measure_disks(d: StripDisks, height: f64) -> Strips {
        let ly = d.cell.ly;
        let n = ((ly / height).round() as usize).max(1);
        let h = ly / n as f64;
        let strip_area = d.cell.lx * h;
        let mut area_fraction = vec![vec![0.0; n]; d.species];
        let mut vx_sum = vec![0.0; n];
        let mut count = vec![0usize; n];
        let periodic = d.cell.y_periodic;
        let w = crate::boundary::Wrapper::new(d.cell);
        let states =
            (d.pos.iter().zip(d.vel).zip(d.image)).map(|((x, v), im)| w.wrapped(*x, *v, *im));
        for (i, (x, v, _)) in states.enumerate() {
            let (y, r, k) = (x.y, d.radius[i], d.kind[i] as usize);
            let first = ((y - r) / h).floor() as i64;
            let last = ((y + r) / h).floor() as i64;
            // A strip's top is the next one's bottom: its area below is reused when the two
            // heights round to the same number, (m h - y) + h and (m + 1) h - y (most
            // boundaries; the others are evaluated apart, so every strip's area has the bits
            // of A(lo + h) - A(lo)).
            let mut top = (f64::NAN, 0.0);
            for m in first..=last {
                let lo = m as f64 * h - y;
                let below_lo = match top {
                    (d, area) if d == lo => area,
                    _ => disk_area_below(r, lo),
                };
                top = (lo + h, disk_area_below(r, lo + h));
                let s = if periodic {
                    m.rem_euclid(n as i64) as usize
                } else if m < 0 || m >= n as i64 {
                    continue;
                } else {
                    m as usize
                };
                area_fraction[k][s] += (top.1 - below_lo) / strip_area;
            }
            let c = ((y / h).floor() as i64).clamp(0, n as i64 - 1) as usize;
            vx_sum[c] += v.x;
            count[c] += 1;
        }
        let mean_vx = vx_sum
            .iter()
            .zip(&count)
            .map(|(s, &c)| if c > 0 { s / c as f64 } else { f64::NAN })
            .collect();
        Strips {
            height: h,
            area_fraction,
            mean_vx,
            count,
        }
    }

    /// Centre height of strip s.
    pub fn center(&self, s: usize) -> f64 {
        (s as f64 + 0.5) * self.height
    }

    /// delta = sqrt(< (a_b - a_s - <a_b - a_s>)^2 >) over the strips, for species `big`, `small`.
    pub fn delta(&self, big: usize, small: usize) -> f64 {
        segregation(&self.area_fraction[big], &self.area_fraction[small])
    }

    /// The segregation parameter of any number of species (or of a radius distribution cut
    /// into classes), by size: the standard deviation over the strips of
    /// sum_k w_k a_k, w_k = ((r_k - r_min) - (r_max - r_k)) / (r_max - r_min), which weighs the
    /// smallest species -1, the biggest +1 and the others by their radius in between. For two
    /// species the sum is a_b - a_s, bitwise, and this is the paper's delta; it is 0 when all
    /// radii are equal. `radii[k]` is species k's radius (species of radius 0, absent from a
    /// dump, are left out of r_min).
    pub fn delta_by_size(&self, radii: &[f64]) -> f64 {
        let present = radii.iter().copied().filter(|&r| r > 0.0);
        let r_min = present.clone().fold(f64::INFINITY, f64::min);
        let r_max = present.fold(0.0, f64::max);
        let spread = r_max - r_min;
        if spread.is_nan() || spread <= 0.0 || self.area_fraction.is_empty() {
            return 0.0;
        }
        let w: Vec<f64> = (radii.iter())
            .map(|&r| ((r - r_min) - (r_max - r)) / spread)
            .collect();
        let strips = self.area_fraction[0].len();
        let weighted: Vec<f64> = (0..strips)
            .map(|s| {
                (self.area_fraction.iter().zip(&w))
                    .filter(|(_, w)| w.is_finite())
                    .fold(0.0, |sum, (a, w)| sum + w * a[s])
            })
            .collect();
        population_std(&weighted)
    }
}

/// The segregation parameter of two strip profiles a_b, a_s (population standard deviation of
/// a_b - a_s over the strips).
pub fn segregation(a_b: &[f64], a_s: &[f64]) -> f64 {
    let diff: Vec<f64> = a_b.iter().zip(a_s).map(|(b, s)| b - s).collect();
    population_std(&diff)
}

/// sqrt(< (x - <x>)^2 >).
fn population_std(x: &[f64]) -> f64 {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    (x.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / n).sqrt()
}

/// delta of a system with strips of one mean radius: the paper's delta for two species, its
/// generalisation by size ([`Strips::delta_by_size`]) for more.
pub fn delta(sys: &System) -> f64 {
    let radii: Vec<f64> = sys.species.iter().map(|s| s.radius).collect();
    Strips::measure(sys, 1.0).delta_by_size(&radii)
}

/// Kinetic energy of the velocity fluctuations about the flow: sum m |v - u(y)|^2 / 2.
pub fn fluctuation_kinetic_energy(sys: &System, flow: &dyn Flow) -> f64 {
    let u = crate::flow::u_x_at(flow, sys.time);
    (0..sys.len())
        .map(|i| {
            let mut dv = sys.vel[i];
            dv.x -= u(sys.pos[i]);
            0.5 * sys.mass[i] * dv.norm_squared()
        })
        .sum()
}

/// Total kinetic energy sum m v^2 / 2 (lab frame, each disk's image in the cell).
pub fn kinetic_energy(sys: &System) -> f64 {
    (sys.wrapped_states().zip(&sys.mass))
        .map(|((_, v, _), m)| 0.5 * m * v.norm_squared())
        .sum()
}

/// Kinetic part of the pressure tensor's xy component, sum m dv_x dv_y / A, dv = v - u(y).
pub fn kinetic_pressure_xy(sys: &System, flow: &dyn Flow) -> f64 {
    let u = crate::flow::u_x_at(flow, sys.time);
    (0..sys.len())
        .map(|i| {
            let dvx = sys.vel[i].x - u(sys.pos[i]);
            sys.mass[i] * dvx * sys.vel[i].y
        })
        .sum::<f64>()
        / sys.cell.area()
}

/// The viscous length of Eq. (zeta-final), zeta = mu (1 + r_b/r_s) gdot / (6 pi eta), with mu
/// the reduced mass of a small-big pair `mu` in whatever mass unit the caller chooses.
pub fn viscous_length(mu: f64, radius_ratio: f64, gdot: f64, eta: f64) -> f64 {
    mu * (1.0 + radius_ratio) * gdot / (6.0 * PI * eta)
}

/// zeta in the engine's units (mu in units of the mean-radius disk's mass) and in the paper's
/// convention (mu in units of the small disk's mass, 16/17 for r_b/r_s = 4 disks).
pub fn zeta_both(sys: &System, gdot: f64, eta: f64) -> (f64, f64) {
    let (big, small) = sys.big_and_small();
    let (b, s) = (&sys.species[big], &sys.species[small]);
    let mu = crate::model::contact::reduced_mass(b.mass, s.mass);
    let ratio = b.radius / s.radius;
    (
        viscous_length(mu, ratio, gdot, eta),
        viscous_length(mu / s.mass, ratio, gdot, eta),
    )
}

/// Appendix A, Eq. (xmu): the integrated displacement against the flow of a disk kicked to
/// velocity (vx0, vy0) relative to the fluid at its position, in simple shear gdot,
/// zeta = tau || (vx0 - gdot tau vy0, vy0) ||, tau = m / (6 pi r eta).
pub fn kicked_displacement(m: f64, r: f64, eta: f64, gdot: f64, vx0: f64, vy0: f64) -> f64 {
    let tau = m / (6.0 * PI * r * eta);
    tau * ((vx0 - gdot * tau * vy0).powi(2) + vy0 * vy0).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn half_and_full_disk() {
        approx::assert_abs_diff_eq!(disk_area_below(2.0, 0.0), 2.0 * PI, epsilon = 1e-14);
        approx::assert_abs_diff_eq!(disk_area_below(2.0, 2.0), 4.0 * PI, epsilon = 1e-14);
        approx::assert_abs_diff_eq!(disk_area_below(2.0, -3.0), 0.0, epsilon = 0.0);
    }

    #[test]
    fn paper_zeta_values() {
        // mu = 16/17 in units of the small disk's mass, r_b/r_s = 4, gdot = 0.01.
        let mu = 16.0 / 17.0;
        for (eta, z) in [(0.001, 2.5), (0.004, 0.63), (0.01, 0.25), (0.03, 0.08)] {
            let zeta = viscous_length(mu, 4.0, 0.01, eta);
            assert!(
                (zeta - z).abs() < 0.005 + 0.01 * z,
                "eta {eta}: {zeta} vs {z}"
            );
        }
    }

    /// The strips' areas with each boundary's area shared between its two strips have the
    /// bits of A(lo + h) - A(lo) per strip evaluated apart: random states periodic and between
    /// walls, strip heights 1 and ly/round(ly) != 1, both species orders of size.
    #[test]
    fn shared_boundaries_keep_the_bits_of_each_strip_apart() {
        let direct = |sys: &System, height: f64| {
            let n = ((sys.cell.ly / height).round() as usize).max(1);
            let h = sys.cell.ly / n as f64;
            let mut af = vec![vec![0.0; n]; sys.species.len()];
            for (i, (x, _, _)) in sys.wrapped_states().enumerate() {
                let (y, r, k) = (x.y, sys.radius[i], sys.kind[i] as usize);
                for m in ((y - r) / h).floor() as i64..=((y + r) / h).floor() as i64 {
                    let s = match sys.cell.y_periodic {
                        true => m.rem_euclid(n as i64) as usize,
                        false if m < 0 || m >= n as i64 => continue,
                        false => m as usize,
                    };
                    let lo = m as f64 * h - y;
                    let a = disk_area_below(r, lo + h) - disk_area_below(r, lo);
                    af[k][s] += a / (sys.cell.lx * h);
                }
            }
            af
        };
        let bits = |a: &[Vec<f64>]| -> Vec<Vec<u64>> {
            a.iter()
                .map(|v| v.iter().map(|x| x.to_bits()).collect())
                .collect()
        };
        for (seed, boxed, walls, ratio) in [
            (1, "[30.0,30.0]", false, 4.0),
            (2, "[27.3,31.7]", false, 4.0),
            (3, "[30.0,24.4]", true, 2.5),
            (4, "[30.0,41.9]", true, 7.0),
        ] {
            let mut set = vec![
                format!("system.box={boxed}"),
                format!("species.1.radius_ratio={ratio:?}"),
                format!("seed={seed}"),
            ];
            if walls {
                set.extend([
                    "system.boundary=\"walls\"".into(),
                    "fluid.flow=\"poiseuille\"".into(),
                ]);
            }
            let config = crate::config::Config::load(None, &set).unwrap();
            let sys = crate::recipe::random_state(&config);
            assert_eq!(sys.cell.y_periodic, !walls);
            for height in [1.0, 0.7, 2.3] {
                let strips = Strips::measure(&sys, height);
                assert_eq!(bits(&strips.area_fraction), bits(&direct(&sys, height)));
            }
        }
    }

    /// For two species the size-weighted delta is the paper's delta bitwise (random states of
    /// several seeds and radius ratios, either species order); with equal radii it is 0.
    #[test]
    fn delta_by_size_is_the_papers_delta_for_two_species() {
        for (seed, ratio) in [(1, 4.0), (2, 4.0), (3, 1.5), (4, 7.0)] {
            let set = [
                "system.box=[30.0,30.0]".to_string(),
                format!("species.1.radius_ratio={ratio:?}"),
                format!("seed={seed}"),
            ];
            let config = crate::config::Config::load(None, &set).unwrap();
            let sys = crate::recipe::random_state(&config);
            let strips = Strips::measure(&sys, 1.0);
            let (big, small) = sys.big_and_small();
            let radii: Vec<f64> = sys.species.iter().map(|s| s.radius).collect();
            let paper = strips.delta(big, small);
            assert!(paper > 0.0);
            assert_eq!(strips.delta_by_size(&radii).to_bits(), paper.to_bits());
            assert_eq!(delta(&sys).to_bits(), paper.to_bits());
            // The species the other way round.
            let swapped = Strips {
                area_fraction: strips.area_fraction.iter().rev().cloned().collect(),
                ..strips.clone()
            };
            let r: Vec<f64> = radii.iter().rev().copied().collect();
            assert_eq!(swapped.delta_by_size(&r).to_bits(), paper.to_bits());
            assert_eq!(strips.delta_by_size(&[1.0, 1.0]), 0.0);
        }
    }

    /// Three species: big and small in alternate strips, the medium species spread evenly,
    /// count for its weight only; a medium species in the big disks' strips raises delta.
    #[test]
    fn delta_by_size_weighs_a_medium_species_by_its_radius() {
        let strips = |medium: [f64; 4]| Strips {
            height: 1.0,
            area_fraction: vec![
                vec![0.4, 0.0, 0.4, 0.0],
                medium.to_vec(),
                vec![0.0, 0.4, 0.0, 0.4],
            ],
            mean_vx: vec![0.0; 4],
            count: vec![1; 4],
        };
        let radii = [1.0, 2.5, 4.0];
        let even = strips([0.2; 4]).delta_by_size(&radii);
        assert!((even - 0.4).abs() < 1e-15, "{even}");
        let with_big = strips([0.0, 0.2, 0.0, 0.2]).delta_by_size(&radii);
        // w_medium = 0: no effect at the middle radius.
        assert!((with_big - 0.4).abs() < 1e-15, "{with_big}");
        let radii = [1.0, 3.0, 4.0];
        let with_big = strips([0.0, 0.2, 0.0, 0.2]).delta_by_size(&radii);
        // w_medium = 1/3: the sums are -0.4 and 0.4 + 0.2/3 in turn, their spread 0.4 + 0.1/3.
        assert!(
            (with_big - (0.4 + 0.2 / 3.0 / 2.0)).abs() < 1e-12,
            "{with_big}"
        );
    }
}

/// delta(t) and time-averaged profiles of a LAMMPS dump.
#[derive(Debug, Clone)]
pub struct DumpReport {
    /// (timestep, delta) per frame.
    pub frames: Vec<(u64, f64)>,
    /// Species names (type 1, 2, ...).
    pub species: Vec<String>,
    /// Strip profiles averaged over the last fifth of the frames.
    pub profiles: Vec<Vec<f64>>,
    /// Strip height.
    pub strip_height: f64,
    /// The frames the profiles average: the last fifth, at least the last one.
    pub profile_frames: usize,
}

/// The names of a dump's atom types for the columns: with two types of different radii those
/// of the run's default species, `small` and `big` (so that `a_small`, `a_big` match the
/// run's `profiles.csv`); else `type1`, `type2`, ...
pub fn type_names(radii: &[f64]) -> Vec<String> {
    match radii {
        [a, b] if a != b => {
            let small = if a < b { 0 } else { 1 };
            (0..2)
                .map(|k| if k == small { "small" } else { "big" }.to_string())
                .collect()
        }
        _ => (1..=radii.len()).map(|k| format!("type{k}")).collect(),
    }
}

impl DumpReport {
    /// delta.csv text.
    pub fn delta_csv(&self) -> String {
        let mut s = String::from("timestep,delta\n");
        for (t, d) in &self.frames {
            s.push_str(&format!("{t},{d}\n"));
        }
        s
    }

    /// profiles.csv text.
    pub fn profiles_csv(&self) -> String {
        let mut s = String::from("y");
        for n in &self.species {
            s.push_str(&format!(",a_{n}"));
        }
        s.push('\n');
        let nstrips = self.profiles.first().map(|p| p.len()).unwrap_or(0);
        for k in 0..nstrips {
            s.push_str(&format!("{}", (k as f64 + 0.5) * self.strip_height));
            for p in &self.profiles {
                s.push_str(&format!(",{}", p[k]));
            }
            s.push('\n');
        }
        s
    }
}

/// What writes `lanes analyze -o DIR`: its manifest `analyze.json`.
pub const KIND: crate::io::folder::Kind = crate::io::folder::Kind {
    program: "lanes analyze",
    manifest: "analyze.json",
    version: 2,
    hint: "",
};

/// A dump frame as a system (its types named by size, masses 1) and the radius of each type.
fn frame_system(
    path: &std::path::Path,
    f: &crate::io::dump::Frame,
) -> crate::Result<(crate::system::System, Vec<f64>)> {
    use crate::error::Error;
    use crate::system::{Species, System};
    let radius = f.radius.clone().ok_or_else(|| {
        Error::parse(
            path,
            1,
            "dump has no `radius` column; delta needs the disk radii",
        )
    })?;
    let ntypes = f.kind.iter().max().map(|k| k + 1).unwrap_or(0);
    if ntypes > crate::system::MAX_SPECIES {
        return Err(Error::parse(
            path,
            1,
            format!(
                "dump has {ntypes} atom types; lanes handles at most {}",
                crate::system::MAX_SPECIES
            ),
        ));
    }
    let radii: Vec<f64> = (0..ntypes)
        .map(|k| {
            (f.kind.iter().position(|&t| t == k))
                .map(|i| radius[i])
                .unwrap_or(0.0)
        })
        .collect();
    let species: Vec<Species> = (type_names(&radii).into_iter().zip(&radii))
        .map(|(name, &radius)| Species {
            name,
            radius,
            mass: 1.0,
        })
        .collect();
    let mut sys = System::new(f.cell.clone(), species);
    for (i, &r) in radius.iter().enumerate().take(f.pos.len()) {
        sys.push(f.kind[i], f.pos[i], Default::default());
        sys.radius[i] = r;
    }
    Ok((sys, radii))
}

/// Analyse every frame of a LAMMPS dump read through chemfiles (cell corrected). Needs a
/// `radius` column; types are named by [`type_names`].
pub fn analyze_dump(path: &std::path::Path) -> crate::Result<DumpReport> {
    let needs = crate::io::dump::Needs {
        radius: true,
        velocity: false,
    };
    crate::io::dump::check(path, needs)?;
    let mut dump = crate::io::dump::ChemfilesDump::open(path)?;
    let n = dump.len();
    let mut frames = vec![];
    let mut profiles: Vec<Vec<f64>> = vec![];
    let mut species_names = vec![];
    let mut height = 1.0;
    let window = n - (n / 5).max(1);
    let mut counted = 0usize;
    for index in 0..n {
        let f = dump.read(index)?;
        let (sys, radii) = frame_system(path, &f)?;
        let ntypes = radii.len();
        species_names = sys.species.iter().map(|s| s.name.clone()).collect();
        let strips = Strips::measure(&sys, 1.0);
        frames.push((f.timestep, strips.delta_by_size(&radii)));
        if index >= window {
            if profiles.is_empty() {
                profiles = vec![vec![0.0; strips.count.len()]; ntypes];
                height = strips.height;
            }
            for (acc, a) in profiles.iter_mut().zip(&strips.area_fraction) {
                for (x, y) in acc.iter_mut().zip(a) {
                    *x += y;
                }
            }
            counted += 1;
        }
    }
    for p in &mut profiles {
        for x in p.iter_mut() {
            *x /= counted.max(1) as f64;
        }
    }
    Ok(DumpReport {
        frames,
        species: species_names,
        profiles,
        strip_height: height,
        profile_frames: counted,
    })
}
