//! The state of a simulation as a structure of arrays: positions, velocities, forces, radii,
//! species, masses, image counts, the cell, time and step; random initial states; snapshots.

use crate::boundary::{Cell, Vec2};
use crate::parallel;
use crate::params::Tuning;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Z-order index of the square (cx, cy): the bits of cx and cy interleaved.
fn morton(cx: u32, cy: u32) -> u64 {
    let spread = |v: u32| {
        let mut v = v as u64;
        v = (v | (v << 16)) & 0x0000_ffff_0000_ffff;
        v = (v | (v << 8)) & 0x00ff_00ff_00ff_00ff;
        v = (v | (v << 4)) & 0x0f0f_0f0f_0f0f_0f0f;
        v = (v | (v << 2)) & 0x3333_3333_3333_3333;
        (v | (v << 1)) & 0x5555_5555_5555_5555
    };
    spread(cx) | (spread(cy) << 1)
}

/// Z-order key of the square of side `side` holding `x` (x inside the cell).
fn morton_key(x: Vec2, side: f64) -> u64 {
    let square = |c: f64| (c.max(0.0) / side) as u32;
    morton(square(x.x), square(x.y))
}

/// `v[k] = old v[order[k]]` for every k (on all threads for large arrays).
pub fn permute<T: Copy + Send + Sync>(v: &mut Vec<T>, order: &[u32], tuning: &Tuning) {
    let gathered: Vec<T> = parallel::map_collect(tuning, order, |&k| v[k as usize]);
    *v = gathered;
}

/// One species: label, radius and mass in the engine's units.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Species {
    pub name: String,
    pub radius: f64,
    pub mass: f64,
}

impl Species {
    /// A disk of radius 1 and mass 1 (the engine's units), for tests and examples.
    pub fn default_disk() -> Species {
        Species {
            name: "disk".into(),
            radius: 1.0,
            mass: 1.0,
        }
    }
}

/// The most disk centres a state read from a file may have in one square of side 2 r_min
/// ([`System::check`]).
pub const MAX_PER_CELL: usize = 64;

/// The memory a disk needs at most in a run, in bytes: its state, the integrator's, the
/// neighbour list and cell grid, and a checkpoint's text while it is written (the engine holds
/// 295 B per disk at 10^6 disks; a checkpoint about 480 B more).
pub const BYTES_PER_DISK: f64 = 1024.0;

/// Whether `n` disks fit in the memory this machine has available (`MemAvailable` of
/// /proc/meminfo; no limit where that cannot be read), else why not.
pub fn memory_for(n: f64) -> std::result::Result<(), String> {
    if !(n.is_finite() && n < u32::MAX as f64) {
        return Err(format!("at most {} disks (ids are 32-bit)", u32::MAX));
    }
    fits_in_memory(n * BYTES_PER_DISK, &format!("{BYTES_PER_DISK} B per disk"))
}

/// Whether `need` bytes fit in the memory this machine has available (`MemAvailable` of
/// /proc/meminfo; no limit where that cannot be read), else why not (`per` says how `need` was
/// estimated).
pub fn fits_in_memory(need: f64, per: &str) -> std::result::Result<(), String> {
    let available = std::fs::read_to_string("/proc/meminfo").ok().and_then(|m| {
        let line = m.lines().find(|l| l.starts_with("MemAvailable:"))?;
        let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
        Some(kib * 1024.0)
    });
    match available {
        Some(a) if need > a || need.is_nan() => Err(format!(
            "about {:.1} GiB of memory ({per}), {:.1} GiB available",
            need / 1073741824.0,
            a / 1073741824.0
        )),
        _ => Ok(()),
    }
}

/// Most species a system holds (species indices are one byte).
pub const MAX_SPECIES: usize = 256;

/// All per-particle arrays plus the cell, time and step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct System {
    /// The species table, indexed by `kind`.
    pub species: Vec<Species>,
    /// Identity of each particle, 0-based (LAMMPS atom id - 1): the index it was created with.
    /// [`reorder`](Self::reorder) moves particles in memory for locality; outputs are
    /// written in id order ([`by_id`](Self::by_id)).
    #[serde(default)]
    pub id: Vec<u32>,
    /// Species index of each particle (one byte: the per-disk passes stream it every step).
    pub kind: Vec<u8>,
    /// Radius of each particle.
    pub radius: Vec<f64>,
    /// Mass of each particle.
    pub mass: Vec<f64>,
    /// Wrapped positions.
    pub pos: Vec<Vec2>,
    /// Velocities (lab frame).
    pub vel: Vec<Vec2>,
    /// Forces of the last force evaluation.
    #[serde(skip)]
    pub force: Vec<Vec2>,
    /// Image counts [ix, iy] as in LAMMPS.
    pub image: Vec<[i32; 2]>,
    /// The simulation cell.
    pub cell: Cell,
    /// Time.
    pub time: f64,
    /// Step counter.
    pub step: u64,
}

impl System {
    /// An empty system in `cell` with the given species.
    pub fn new(cell: Cell, species: Vec<Species>) -> System {
        System {
            species,
            id: vec![],
            kind: vec![],
            radius: vec![],
            mass: vec![],
            pos: vec![],
            vel: vec![],
            force: vec![],
            image: vec![],
            cell,
            time: 0.0,
            step: 0,
        }
    }

    /// Add one particle of species `kind` (an index of the species table, below
    /// [`MAX_SPECIES`]) at `x` with velocity `v`.
    pub fn push(&mut self, kind: usize, x: Vec2, v: Vec2) {
        self.id.push(self.id.len() as u32);
        self.kind
            .push(u8::try_from(kind).expect("species index below MAX_SPECIES"));
        self.radius.push(self.species[kind].radius);
        self.mass.push(self.species[kind].mass);
        self.pos.push(x);
        self.vel.push(v);
        self.force.push(Vec2::zeros());
        self.image.push([0, 0]);
    }

    /// The paper's initial state: `counts[k]` disks of species k at uniformly random positions
    /// in `cell` (overlaps allowed), at rest, from the ChaCha8 stream of `seed`. With walls the
    /// centres keep a radius from each wall.
    pub fn random(
        cell: Cell,
        species: Vec<Species>,
        counts: &[usize],
        seed: u64,
        tuning: &Tuning,
    ) -> System {
        let mut sys = System::new(cell, species);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (lx, ly) = (sys.cell.lx, sys.cell.ly);
        let mut placed = vec![];
        for (k, &n) in counts.iter().enumerate() {
            let r = sys.species[k].radius;
            for _ in 0..n {
                let x = rng.random::<f64>() * lx;
                let y = if sys.cell.y_periodic {
                    rng.random::<f64>() * ly
                } else {
                    r + rng.random::<f64>() * (ly - 2.0 * r)
                };
                placed.push((k, x, y));
            }
        }
        // Number the disks along a Z-order (Morton) curve over squares of side 4, so that
        // neighbours in space are mostly neighbours in memory at any system size.
        let side = tuning.order_square;
        placed.sort_by_key(|&(_, x, y)| morton_key(Vec2::new(x, y), side));
        for (k, x, y) in placed {
            sys.push(k, Vec2::new(x, y), Vec2::zeros());
        }
        sys
    }

    /// The order that numbers the particles along a Z-order (Morton) curve over squares of
    /// side 4 of their wrapped positions (ties kept in the current order): `order[k]` is the
    /// index of the particle to put at k. Sheared flow mixes particles that were neighbours in
    /// memory; renumbering along the curve restores the locality of the force loop.
    pub fn spatial_order(&self, tuning: &Tuning) -> Vec<u32> {
        let w = crate::boundary::Wrapper::new(&self.cell);
        let side = tuning.order_square;
        let keys: Vec<u64> = parallel::blocks(
            tuning,
            (&self.pos[..], &self.vel[..], &self.image[..]),
            |_, (x, v, im)| {
                (x.iter().zip(v).zip(im))
                    .map(|((x, v), im)| morton_key(w.wrapped(*x, *v, *im).0, side))
                    .collect::<Vec<u64>>()
            },
        )
        .concat();
        let mut order: Vec<u32> = (0..self.len() as u32).collect();
        order.par_sort_by_key(|&k| keys[k as usize]);
        order
    }

    /// Move the particles in memory: the particle at `order[k]` goes to index k, for every
    /// per-particle array (`order` a permutation of 0..n). Nothing physical changes.
    pub fn reorder(&mut self, order: &[u32], tuning: &Tuning) {
        assert_eq!(
            order.len(),
            self.len(),
            "a reorder must move every particle"
        );
        permute(&mut self.id, order, tuning);
        permute(&mut self.kind, order, tuning);
        permute(&mut self.radius, order, tuning);
        permute(&mut self.mass, order, tuning);
        permute(&mut self.pos, order, tuning);
        permute(&mut self.vel, order, tuning);
        permute(&mut self.image, order, tuning);
        if self.force.len() == order.len() {
            permute(&mut self.force, order, tuning);
        }
    }
    /// Check a state read from a file: its arrays of one length, ids a permutation of 0..n,
    /// species indices within the table, radii and masses positive and finite, radii below
    /// half the cell's shorter side, the cell's sides positive and finite and its offsets
    /// finite, positions and velocities finite, positions within 1000 cell lengths of the cell
    /// (and between the walls, for walls), time finite. The error names the particle (by its
    /// id, 1-based as in LAMMPS) and the value.
    pub fn check(&self) -> std::result::Result<(), String> {
        let n = self.pos.len();
        let lens = [
            ("id", self.id.len()),
            ("kind", self.kind.len()),
            ("radius", self.radius.len()),
            ("mass", self.mass.len()),
            ("vel", self.vel.len()),
            ("image", self.image.len()),
        ];
        if let Some((name, l)) = lens.iter().find(|(_, l)| *l != n) {
            return Err(format!("{name} lists {l} particles, pos lists {n}"));
        }
        let c = &self.cell;
        for (name, v) in [("lx", c.lx), ("ly", c.ly)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!(
                    "box side {name} = {v} (must be positive and finite)"
                ));
            }
        }
        for (name, v) in [
            ("tilt", c.tilt),
            ("tilt_rate", c.tilt_rate),
            ("tilt_total", c.tilt_total),
            ("time", self.time),
        ] {
            if !v.is_finite() {
                return Err(format!("{name} = {v} (must be finite)"));
            }
        }
        if c.tilt.abs() > c.lx {
            return Err(format!(
                "tilt {} beyond the box width {} (LAMMPS keeps |xy| <= lx/2)",
                c.tilt, c.lx
            ));
        }
        let mut seen = vec![false; n];
        for (k, &id) in self.id.iter().enumerate() {
            let ok = (id as usize) < n && !std::mem::replace(&mut seen[id as usize], true);
            if !ok {
                return Err(format!(
                    "particle {k} has id {} (ids must be 1..{n}, each once)",
                    id as u64 + 1
                ));
            }
        }
        for i in 0..n {
            self.check_particle(i)?;
        }
        self.check_crowding()
    }

    /// One particle of [`check`](Self::check): its species, radius, mass, position and
    /// velocity.
    fn check_particle(&self, i: usize) -> std::result::Result<(), String> {
        let c = &self.cell;
        let who = self.id[i] + 1;
        if self.kind[i] as usize >= self.species.len() {
            return Err(format!(
                "particle {who} has species {} of {}",
                self.kind[i] as u32 + 1,
                self.species.len()
            ));
        }
        for (name, v) in [("radius", self.radius[i]), ("mass", self.mass[i])] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!(
                    "particle {who} has {name} {v} (must be positive and finite)"
                ));
            }
        }
        if self.radius[i] >= 0.5 * c.lx.min(c.ly) {
            return Err(format!(
                "particle {who} has radius {} (must be below half the box's shorter side, {})",
                self.radius[i],
                0.5 * c.lx.min(c.ly)
            ));
        }
        let (x, v) = (self.pos[i], self.vel[i]);
        if !(x.x.is_finite() && x.y.is_finite() && v.x.is_finite() && v.y.is_finite()) {
            return Err(format!(
                "particle {who} has position ({}, {}) and velocity ({}, {}) (must be finite)",
                x.x, x.y, v.x, v.y
            ));
        }
        let reach = 1000.0 * c.lx.max(c.ly);
        if x.x.abs() > reach || x.y.abs() > reach {
            return Err(format!(
                "particle {who} at ({}, {}) is more than 1000 box lengths from the box",
                x.x, x.y
            ));
        }
        if !c.y_periodic && !(0.0..=c.ly).contains(&x.y) {
            return Err(format!(
                "particle {who} at y = {} is outside the walls at 0 and {}",
                x.y, c.ly
            ));
        }
        Ok(())
    }

    /// At most [`MAX_PER_CELL`] centres in any square of side 2 r_min (r_min the smallest
    /// radius): a random start with overlaps has about one, and a state beyond it (disks piled
    /// on one point) would have the neighbour list hold every pair of the pile.
    fn check_crowding(&self) -> std::result::Result<(), String> {
        if self.len() <= MAX_PER_CELL {
            return Ok(());
        }
        let side = 2.0 * self.radius.iter().cloned().fold(f64::INFINITY, f64::min);
        let lx = self.cell.lx;
        let mut count: std::collections::HashMap<(i64, i64), usize> =
            std::collections::HashMap::with_capacity(self.len());
        for p in &self.pos {
            let x = p.x - (p.x / lx).floor() * lx;
            let key = ((x / side).floor() as i64, (p.y / side).floor() as i64);
            let k = count.entry(key).or_insert(0);
            *k += 1;
            if *k > MAX_PER_CELL {
                return Err(format!(
                    "more than {MAX_PER_CELL} disks have their centres in the square of side {side} at ({}, {}) (at most {MAX_PER_CELL}: the disks are piled up)",
                    key.0 as f64 * side,
                    key.1 as f64 * side
                ));
            }
        }
        Ok(())
    }

    /// True when every particle sits at the index of its id.
    pub fn in_id_order(&self) -> bool {
        self.id.iter().enumerate().all(|(k, &id)| id as usize == k)
    }

    /// The system with its particles at the indices of their ids (borrowed when they are): what
    /// outputs write, so that files list the particles in id order however memory is ordered.
    pub fn by_id(&self) -> std::borrow::Cow<'_, System> {
        if self.in_id_order() {
            return std::borrow::Cow::Borrowed(self);
        }
        let mut s = self.clone();
        s.put_in_id_order();
        std::borrow::Cow::Owned(s)
    }

    /// Move every particle to the index of its id.
    pub fn put_in_id_order(&mut self) {
        if self.in_id_order() {
            return;
        }
        let mut order = vec![0u32; self.len()];
        for (k, &id) in self.id.iter().enumerate() {
            order[id as usize] = k as u32;
        }
        self.reorder(&order, &Tuning::SERIAL);
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    /// Number of particles of each species, in the species' order.
    pub fn species_counts(&self) -> Vec<usize> {
        let mut n = vec![0; self.species.len()];
        for &k in &self.kind {
            n[k as usize] += 1;
        }
        n
    }

    /// True when there are no particles.
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// Unwrapped position of particle i as LAMMPS defines it, (x + ix lx + iy tilt, y + iy ly).
    /// It is continuous through wraps and flips, and in a Lees-Edwards cell it moves with the
    /// velocity of the image it continues (v_x + iy tilt_rate), i.e. with the affine flow.
    #[inline]
    pub fn unwrapped(&self, i: usize) -> Vec2 {
        let [ix, iy] = self.image[i];
        let c = &self.cell;
        Vec2::new(
            self.pos[i].x + ix as f64 * c.lx + iy as f64 * c.tilt,
            self.pos[i].y + iy as f64 * c.ly,
        )
    }

    /// Every particle as a wrap would leave it: (position in the cell, velocity of that image,
    /// image counts), in index order. Positions are wrapped only at neighbour-list builds (as
    /// LAMMPS wraps only on reneighbouring steps), so outputs that expect disks inside the cell
    /// read them through this.
    pub fn wrapped_states(&self) -> impl Iterator<Item = (Vec2, Vec2, [i32; 2])> + '_ {
        self.wrapped_states_in(&self.cell)
    }

    /// [`wrapped_states`](Self::wrapped_states) for the same periods with another tilt (the
    /// cell of an earlier force evaluation).
    pub fn wrapped_states_in(
        &self,
        cell: &Cell,
    ) -> impl Iterator<Item = (Vec2, Vec2, [i32; 2])> + '_ {
        let w = crate::boundary::Wrapper::new(cell);
        (self.pos.iter().zip(&self.vel).zip(&self.image))
            .map(move |((x, v), im)| w.wrapped(*x, *v, *im))
    }

    /// Wrap every particle into the cell (LAMMPS `Domain::pbc` semantics).
    pub fn wrap_all(&mut self, tuning: &Tuning) {
        let w = crate::boundary::Wrapper::new(&self.cell);
        let data = (&mut self.pos[..], &mut self.vel[..], &mut self.image[..]);
        parallel::blocks(tuning, data, |_, (x, v, im)| {
            for ((x, v), im) in x.iter_mut().zip(v.iter_mut()).zip(im.iter_mut()) {
                w.wrap(x, v, im);
            }
        });
    }

    /// Set a new Lees-Edwards tilt. A change by a multiple k of lx is a box flip: image counts
    /// become ix += k*iy (unwrapped LAMMPS coordinates stay continuous) and particles are
    /// remapped in x, velocities unchanged.
    pub fn set_tilt(&mut self, tilt: f64) {
        let k = ((self.cell.tilt - tilt) / self.cell.lx).round() as i32;
        self.cell.tilt = tilt;
        if k != 0 {
            for i in 0..self.pos.len() {
                self.image[i][0] += k * self.image[i][1];
                self.cell.remap_x(&mut self.pos[i], &mut self.image[i]);
            }
        }
    }

    /// Reset forces to zero (allocating if needed).
    pub fn clear_forces(&mut self, tuning: &Tuning) {
        self.force.resize(self.pos.len(), Vec2::zeros());
        parallel::blocks(tuning, &mut self.force[..], |_, f| f.fill(Vec2::zeros()));
    }

    /// Index of the species with the largest and the smallest radius (big, small).
    pub fn big_and_small(&self) -> (usize, usize) {
        let mut big = 0;
        let mut small = 0;
        for (k, s) in self.species.iter().enumerate() {
            if s.radius > self.species[big].radius {
                big = k;
            }
            if s.radius < self.species[small].radius {
                small = k;
            }
        }
        (big, small)
    }

    /// Total momentum.
    pub fn momentum(&self) -> Vec2 {
        self.vel
            .iter()
            .zip(&self.mass)
            .fold(Vec2::zeros(), |acc, (v, m)| acc + v * *m)
    }
}

#[cfg(test)]
mod tests {
    use super::morton;

    #[test]
    fn morton_interleaves_bits() {
        let cases = [
            ((0, 0), 0),
            ((1, 0), 1),
            ((0, 1), 2),
            ((1, 1), 3),
            ((2, 0), 4),
            ((3, 5), 39),
        ];
        for ((x, y), z) in cases {
            assert_eq!(morton(x, y), z, "({x}, {y})");
        }
    }

    /// A pile of disks on one point is refused; the same disks spread out are not.
    #[test]
    fn piled_up_disks_are_refused() {
        use super::{Species, System, Vec2};
        use crate::boundary::Cell;
        let species = vec![Species {
            name: "small".into(),
            radius: 0.5,
            mass: 1.0,
        }];
        let mut pile = System::new(Cell::periodic(50.0, 50.0), species.clone());
        let mut spread = System::new(Cell::periodic(50.0, 50.0), species);
        for k in 0..200 {
            pile.push(0, Vec2::new(10.0 + 1e-3 * k as f64, 10.0), Vec2::zeros());
            let (x, y) = ((k % 20) as f64 * 2.5, (k / 20) as f64 * 2.5);
            spread.push(0, Vec2::new(x + 0.1, y + 0.1), Vec2::zeros());
        }
        let e = pile.check().unwrap_err();
        assert!(e.contains("piled up"), "{e}");
        spread.check().unwrap();
    }
}
