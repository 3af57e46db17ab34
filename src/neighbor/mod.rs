//! Neighbour search: a cell list builds a Verlet list of pairs closer than r_i + r_j + skin,
//! Lees-Edwards aware (rows across the sheared boundary are searched at the offset columns).
//! Each pair is found from its larger disk, which searches 2 r_i + skin on cells of
//! 2 r_min + skin (a half stencil among disks of equal radius).
//!
//! Rebuild rule (never misses a contact, and does not rebuild for the affine motion of the flow):
//! a pair outside the list was at least R = r_i + r_j + skin apart at the build (d0, through
//! the image it uses). Write each disk's displacement since the build as A_i + U(y_i0) e_x with
//! U an affine reference: U(y) = s (y - y_c) in a Lees-Edwards cell (s = d tilt / L_y, the
//! strain since the build), u(y) dt in a channel, 0 in a plain periodic cell. Then the
//! separation is d = M d0 + A_i - A_j with M = [[1, s], [0, 1]] (in a channel s = u'(y*) dt for
//! some y* between the two disks, |s| <= max |u'| dt), and |M d0| >= sigma(s) |d0| with
//! sigma(s) = sqrt(1 + s^2/4) - |s|/2 its smallest singular value. Such a pair can touch only
//! once |A_i| + |A_j| + lambda R >= skin with lambda = 1 - sigma(|s|) <= |s|/2. So the list is
//! rebuilt as soon as q1 + q2 + lambda skin >= skin, with q_i = |A_i| + lambda r_i and q1 >= q2
//! the two largest (checked only once the cheaper bound 2 max_i |A_i| + lambda (2 r_max + skin)
//! reaches the skin).
//!
//! Every pair also carries the image of j it uses, as integer periods (nx, ny): the separation
//! is d = x_i - x_j - (nx a + ny b) with a = (lx, 0), b = (tilt, ly), so the force loop needs no
//! rounding. As in LAMMPS (`Domain::pbc` on reneighbouring steps only), positions are wrapped
//! into the cell only when the list is built: between builds every disk moves continuously (a
//! disk may lie up to a skin outside the cell), so the codes stay valid until the next build,
//! and a box flip (b changes by a multiple of a) rebuilds the list.

use crate::boundary::{MinImage, Vec2, round_fast};
use crate::flow::Flow;
use crate::model::forces::PARALLEL_MIN_PARTICLES;
use crate::system::System;
use rayon::prelude::*;

/// Largest |nx|, |ny| of a pair's image code.
const IMAGE_RANGE: i32 = 2;
/// Number of image codes, (2 IMAGE_RANGE + 1)^2.
pub const IMAGE_CODES: usize = ((2 * IMAGE_RANGE + 1) * (2 * IMAGE_RANGE + 1)) as usize;

/// Pairs per chunk of the list: each chunk holds its pairs touching at the build first (see
/// [`VerletList::contacts_first`]); the force loop also sums its statistics per chunk.
pub const CHUNK: usize = 4096;

/// Marks a pair whose image lies beyond the table.
const NO_CODE: u8 = u8::MAX;

/// Code of the image x_j + nx a + ny b: (nx + 2) * 5 + (ny + 2); None outside |n| <= 2.
fn image_code(nx: i64, ny: i64) -> Option<u8> {
    let (r, w) = (IMAGE_RANGE as i64, 2 * IMAGE_RANGE as i64 + 1);
    (nx.abs() <= r && ny.abs() <= r).then(|| ((nx + r) * w + ny + r) as u8)
}

/// (nx, ny) of an image code.
fn image_periods(code: u8) -> (i64, i64) {
    let (r, w) = (IMAGE_RANGE as i64, 2 * IMAGE_RANGE as i64 + 1);
    let c = code as i64;
    (c / w - r, c % w - r)
}

/// Entries of the shift table: the codes padded to a power of two, so that `code & (len - 1)`
/// indexes it without a bounds check.
const SHIFT_TABLE: usize = IMAGE_CODES.next_power_of_two();

/// For the current cell, the shift nx a + ny b of every image code and its ny (the image's
/// velocity is v_j + ny tilt_rate e_x).
#[derive(Debug, Clone, Copy)]
pub struct ImageShifts {
    shift: [Vec2; SHIFT_TABLE],
    ny: [f64; SHIFT_TABLE],
}

impl ImageShifts {
    /// The shifts of `cell`'s periods.
    pub fn new(cell: &crate::boundary::Cell) -> ImageShifts {
        let mut s = ImageShifts {
            shift: [Vec2::zeros(); SHIFT_TABLE],
            ny: [0.0; SHIFT_TABLE],
        };
        for code in 0..IMAGE_CODES as u8 {
            let (nx, ny) = image_periods(code);
            let (nx, ny) = (nx as f64, ny as f64);
            s.shift[code as usize] = Vec2::new(nx * cell.lx + ny * cell.tilt, ny * cell.ly);
            s.ny[code as usize] = ny;
        }
        s
    }

    /// (shift, ny) of an image code (a code of the list: below IMAGE_CODES).
    #[inline(always)]
    pub fn get(&self, code: u8) -> (Vec2, f64) {
        let c = code as usize & (SHIFT_TABLE - 1);
        (self.shift[c], self.ny[c])
    }
}

/// A half Verlet list (each pair once, as [i, j] with i the disk it was found from).
#[derive(Debug, Clone, Default)]
pub struct VerletList {
    /// Skin added to r_i + r_j.
    pub skin: f64,
    /// The pairs [i, j], each unordered pair once.
    pub pairs: Vec<[u32; 2]>,
    /// Image code of each pair (see [`ImageShifts`]), valid for the current wrapped positions;
    /// empty when some pair's image lies beyond the table (disks far outside the cell), and
    /// then the force loop takes the minimum image.
    pub codes: Vec<u8>,
    /// Per chunk of CHUNK pairs, how many of its first pairs touched at the build (empty when
    /// the list was not ordered so).
    pub contacts: Vec<u32>,
    /// Number of builds so far.
    pub builds: u64,
    /// Positions at the build (wrapped into the cell).
    ref_pos: Vec<Vec2>,
    ref_tilt_total: f64,
    ref_time: f64,
    /// Box flips so far at the build, (tilt_total - tilt)/lx.
    ref_flips: f64,
    cell_start: Vec<u32>,
    cell_items: Vec<u32>,
    cell_of: Vec<u32>,
    built: bool,
}

impl VerletList {
    /// An empty list with the given skin; it is built on first use.
    pub fn new(skin: f64) -> VerletList {
        VerletList {
            skin,
            ..Default::default()
        }
    }

    /// Force a rebuild at the next `update`.
    pub fn invalidate(&mut self) {
        self.built = false;
    }

    /// True when some contact could be missing from the list (see the module doc for the rule),
    /// or when the box flipped since the build.
    fn needs_rebuild(&self, sys: &System, flow: &Flow) -> bool {
        if !self.built || self.ref_pos.len() != sys.len() {
            return true;
        }
        let c = &sys.cell;
        if (flips(c) - self.ref_flips).abs() > 0.5 {
            return true;
        }
        let dt = sys.time - self.ref_time;
        let s = (c.tilt_total - self.ref_tilt_total) / c.ly;
        let yc = c.y_center();
        // The non-affine displacement A = x - x0 - U(y0) e_x since the build, with the affine
        // reference U(y0) = s (y0 - yc) (Lees-Edwards) or u(y0) dt (channel): positions are
        // not wrapped between builds, so x - x0 is the displacement itself.
        let periodic = c.y_periodic;
        let nonaffine2 = |(x, x0): (&Vec2, &Vec2)| {
            let u = if periodic {
                s * (x0.y - yc)
            } else {
                flow.velocity(x0.y) * dt
            };
            let (ax, ay) = (x.x - x0.x - u, x.y - x0.y);
            ax * ax + ay * ay
        };
        let parallel = crate::system::parallel(sys.len());
        let max2 = if parallel {
            (sys.pos.par_iter().zip(self.ref_pos.par_iter()))
                .map(nonaffine2)
                .reduce(|| 0.0, f64::max)
        } else {
            let mut m = 0.0f64;
            for a2 in sys.pos.iter().zip(&self.ref_pos).map(nonaffine2) {
                if a2 > m {
                    m = a2;
                }
            }
            m
        };
        let strain = if periodic {
            s.abs()
        } else {
            flow.max_shear_rate() * dt.abs()
        };
        let lambda = shrink(strain);
        let r_max = sys.species.iter().map(|s| s.radius).fold(0.0, f64::max);
        if 2.0 * max2.sqrt() + lambda * (2.0 * r_max + self.skin) < self.skin {
            return false;
        }
        // The bound for the worst pair of the two fastest disks: with q_i = |A_i| + lambda r_i,
        // every pair has |A_i| + |A_j| + lambda (r_i + r_j + skin) <= q1 + q2 + lambda skin,
        // where q1 >= q2 are the two largest q (a sharper form of the same rule).
        let q = |(a, r): ((&Vec2, &Vec2), &f64)| nonaffine2(a).sqrt() + lambda * *r;
        let top2 = |(m1, m2): (f64, f64), v: f64| {
            if v > m1 { (v, m1) } else { (m1, m2.max(v)) }
        };
        let (q1, q2) = if parallel {
            (sys.pos.par_iter().zip(self.ref_pos.par_iter()))
                .zip(sys.radius.par_iter())
                .map(q)
                .fold(|| (0.0, 0.0), top2)
                .reduce(|| (0.0, 0.0), |a, b| top2(top2(a, b.0), b.1))
        } else {
            (sys.pos.iter().zip(&self.ref_pos))
                .zip(&sys.radius)
                .map(q)
                .fold((0.0, 0.0), top2)
        };
        q1 + q2 + lambda * self.skin >= self.skin
    }

    /// If some contact could be missing, wrap every disk into the cell and rebuild; returns
    /// true when it rebuilt.
    pub fn update(&mut self, sys: &mut System, flow: &Flow) -> bool {
        if !self.needs_rebuild(sys, flow) {
            return false;
        }
        sys.wrap_all();
        self.build(sys);
        true
    }

    /// Build the list from the current positions (as they are: [`update`](Self::update) wraps
    /// them first).
    pub fn build(&mut self, sys: &System) {
        self.ref_flips = flips(&sys.cell);
        self.build_pairs(sys);
        self.contacts_first(sys);
        // Growth by doubling may leave up to twice the room needed; keep an eighth spare.
        trim(&mut self.pairs);
        trim(&mut self.codes);
    }

    /// Reorder the pairs of every chunk of CHUNK: the touching ones first, then the others,
    /// each in build order, and note how many touch. Contacts last: over a list's life (some 50
    /// steps in the standard case) fewer than a tenth of the pairs change between touching and
    /// not, so the force loop's touching test is then predictable (measured: 34 -> 27 us a force
    /// loop at 1 455 disks). Chunks keep each pair near its build position, so the two halves of
    /// a large list keep equal work.
    fn contacts_first(&mut self, sys: &System) {
        let shifts = ImageShifts::new(&sys.cell);
        let image = MinImage::new(&sys.cell);
        let touching = |[i, j]: [u32; 2], code: Option<u8>| {
            let (xi, xj) = (sys.pos[i as usize], sys.pos[j as usize]);
            let d = match code {
                Some(c) => xi - xj - shifts.get(c).0,
                None => image.apply(xi - xj).0,
            };
            let rc = sys.radius[i as usize] + sys.radius[j as usize];
            d.norm_squared() < rc * rc
        };
        // One chunk: a stable partition of its pairs (and codes), returning the touching count.
        let partition = |pairs: &mut [[u32; 2]], codes: Option<&mut [u8]>| {
            let flags: Vec<bool> = match &codes {
                Some(c) => pairs
                    .iter()
                    .zip(c.iter())
                    .map(|(p, c)| touching(*p, Some(*c)))
                    .collect(),
                None => pairs.iter().map(|p| touching(*p, None)).collect(),
            };
            let order: Vec<usize> = (0..pairs.len())
                .filter(|&k| flags[k])
                .chain((0..pairs.len()).filter(|&k| !flags[k]))
                .collect();
            let moved: Vec<[u32; 2]> = order.iter().map(|&k| pairs[k]).collect();
            pairs.copy_from_slice(&moved);
            if let Some(codes) = codes {
                let moved: Vec<u8> = order.iter().map(|&k| codes[k]).collect();
                codes.copy_from_slice(&moved);
            }
            flags.iter().filter(|&&t| t).count() as u32
        };
        let parallel = crate::system::parallel(sys.len());
        let (pairs, codes) = (&mut self.pairs, &mut self.codes);
        self.contacts = match (codes.len() == pairs.len(), parallel) {
            (true, true) => (pairs.par_chunks_mut(CHUNK).zip(codes.par_chunks_mut(CHUNK)))
                .map(|(p, c)| partition(p, Some(c)))
                .collect(),
            (true, false) => (pairs.chunks_mut(CHUNK).zip(codes.chunks_mut(CHUNK)))
                .map(|(p, c)| partition(p, Some(c)))
                .collect(),
            (false, true) => pairs
                .par_chunks_mut(CHUNK)
                .map(|p| partition(p, None))
                .collect(),
            (false, false) => pairs
                .chunks_mut(CHUNK)
                .map(|p| partition(p, None))
                .collect(),
        };
    }

    /// Image codes of the pairs from the minimum image of the current positions (the listed
    /// pairs are closer than half a period, so it is the image the search found).
    fn build_codes(&mut self, sys: &System) {
        let c = &sys.cell;
        self.codes.clear();
        let image = MinImage::new(c);
        for &[i, j] in &self.pairs {
            let raw = sys.pos[i as usize] - sys.pos[j as usize];
            let (d, ny) = image.apply(raw);
            let nx = round_fast((raw.x - d.x - ny * c.tilt) / c.lx);
            match image_code(nx as i64, ny as i64) {
                Some(code) => self.codes.push(code),
                None => {
                    self.codes.clear();
                    return;
                }
            }
        }
    }

    fn build_pairs(&mut self, sys: &System) {
        let n = sys.len();
        self.pairs.clear();
        self.codes.clear();
        self.builds += 1;
        self.built = true;
        self.ref_pos.clear();
        self.ref_pos.extend_from_slice(&sys.pos);
        self.ref_tilt_total = sys.cell.tilt_total;
        self.ref_time = sys.time;
        if n < 2 {
            return;
        }
        let r_max = sys.radius.iter().cloned().fold(0.0, f64::max);
        let r_min = sys.radius.iter().cloned().fold(f64::INFINITY, f64::min);
        let cell = &sys.cell;
        // Every pair is found from its larger disk: disk i searches reach 2 r_i + skin for the
        // disks no larger than itself, so cells are as large as the smallest reach.
        let target = 2.0 * r_min + self.skin;
        let nx = (cell.lx / target).floor() as usize;
        let ny = (cell.ly / target).floor() as usize;
        let csx = cell.lx / nx.max(1) as f64;
        let csy = cell.ly / ny.max(1) as f64;
        let reach_max = 2.0 * r_max + self.skin;
        let kx = (reach_max / csx).ceil() as usize;
        let ky = (reach_max / csy).ceil() as usize;
        if nx < 2 * kx + 2 || ny < 2 * ky + 1 {
            self.build_all_pairs(sys);
            self.build_codes(sys);
            return;
        }
        let inv_csx = 1.0 / csx;
        let ncell = nx * ny;
        // Counting sort of particles into cells (the per-disk maps on all threads for large
        // systems; the same result at any thread count).
        let parallel = crate::system::parallel(n);
        let xb = |x: f64| x - floor_i64(x / cell.lx) as f64 * cell.lx;
        let cell_index = |p: &Vec2| {
            let cx = ((xb(p.x) / csx) as usize).min(nx - 1);
            let cy = ((p.y.max(0.0) / csy) as usize).min(ny - 1);
            (cy * nx + cx) as u32
        };
        self.cell_of.clear();
        if parallel {
            sys.pos
                .par_iter()
                .map(cell_index)
                .collect_into_vec(&mut self.cell_of);
        } else {
            self.cell_of.extend(sys.pos.iter().map(cell_index));
        }
        self.cell_start.clear();
        self.cell_start.resize(ncell + 1, 0);
        for &c in &self.cell_of {
            self.cell_start[c as usize + 1] += 1;
        }
        for c in 0..ncell {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        self.cell_items.clear();
        self.cell_items.resize(n, 0);
        let mut fill = self.cell_start.clone();
        for (i, &c) in self.cell_of.iter().enumerate() {
            self.cell_items[fill[c as usize] as usize] = i as u32;
            fill[c as usize] += 1;
        }
        // Disk i takes the disks j smaller than itself in its whole reach and, among the disks
        // of its own radius, a half stencil: the rows above its own, and in its own row the
        // disks "ahead" of it (the image of j higher, or level and to the right, or at the
        // same point with the larger index), so every pair is found once. Disks are searched
        // in fixed chunks (in parallel for large systems) and the chunks joined in order, so
        // the list is the same at any thread count.
        // The disks in cell order, with their wrapped-in-x coordinates and radii, so the search
        // reads memory in sequence and builds each candidate's image shift from the cell visit;
        // beside them each disk's x period floor(x / lx) (-1, 0 or 1 for a wrapped disk), from
        // which a pair's image code follows; a disk far outside gets i8::MIN, whose pairs have
        // no code (the list then falls back to the minimum image).
        let bin = |&j: &u32| {
            let p = sys.pos[j as usize];
            let f = floor_i64(p.x / cell.lx);
            let period = if f.abs() <= 100 { f as i8 } else { i8::MIN };
            ([xb(p.x), p.y, sys.radius[j as usize]], period)
        };
        let (binned, periods): (Vec<[f64; 3]>, Vec<i8>) = if parallel {
            self.cell_items.par_iter().map(bin).unzip()
        } else {
            self.cell_items.iter().map(bin).unzip()
        };
        let (cell_start, cell_items, cell_of) = (
            &self.cell_start[..],
            &self.cell_items[..],
            &self.cell_of[..],
        );
        let (binned, periods) = (&binned[..], &periods[..]);
        let skin = self.skin;
        let (lx, ly, tilt, y_periodic) = (cell.lx, cell.ly, cell.tilt, cell.y_periodic);
        let (pos, radius) = (&sys.pos[..], &sys.radius[..]);
        // A `move` closure of copies: nothing it reads can alias the pairs it pushes, so the
        // loop keeps its constants in registers.
        let search = move |i: usize, out: &mut Vec<[u32; 2]>, codes: &mut Vec<u8>| {
            let pi = pos[i];
            let fi = floor_i64(pi.x / lx);
            let xi = pi.x - fi as f64 * lx;
            let ri = radius[i];
            let reach = 2.0 * ri + skin;
            let rows = -floor_i64(-reach / csy);
            // Only a disk larger than the smallest has partners in the rows below.
            let first_row = if ri > r_min { -rows } else { 0 };
            let cy = cell_of[i] as usize / nx;
            for dy in first_row..=rows {
                let mut row = cy as i64 + dy;
                // Image of the row: y shift and the x shift of the sheared boundary.
                let (mut sy, mut sx, mut up) = (0.0, 0.0, 0);
                if row >= ny as i64 || row < 0 {
                    if !y_periodic {
                        continue;
                    }
                    up = if row < 0 { -1 } else { 1 };
                    row -= up * ny as i64;
                    sy = up as f64 * ly;
                    sx = up as f64 * tilt;
                }
                let lo = floor_i64((xi - reach - sx) * inv_csx);
                let hi = floor_i64((xi + reach - sx) * inv_csx);
                let row_start = row as usize * nx;
                // Columns lo..=hi as runs of whole periods: cells of one row are consecutive
                // in the binned arrays, so each run is one contiguous range of disks.
                let (below, own_row) = (dy < 0, dy == 0);
                let nxi = nx as i64;
                for w in period(lo, nxi)..=period(hi, nxi) {
                    let c0 = (lo.max(w * nxi) - w * nxi) as usize;
                    let c1 = (hi.min(w * nxi + nxi - 1) - w * nxi) as usize;
                    let shift = sx + w as f64 * lx;
                    let a = cell_start[row_start + c0] as usize;
                    let b = cell_start[row_start + c1 + 1] as usize;
                    // Branch-free acceptance (non-short-circuit `&`, `|`): equal radii take the
                    // half stencil, which also excludes the disk itself.
                    let run = binned[a..b]
                        .iter()
                        .zip(&cell_items[a..b])
                        .zip(&periods[a..b]);
                    for ((q, &j), &fj) in run {
                        let rj = q[2];
                        let d = Vec2::new(xi - (q[0] + shift), pi.y - (q[1] + sy));
                        let ahead = (d.y < 0.0)
                            | ((d.y == 0.0) & ((d.x < 0.0) | ((d.x == 0.0) & (j as usize > i))));
                        let half = !below & (!own_row | ahead);
                        let rc = ri + rj + skin;
                        let near = d.x * d.x + d.y * d.y < rc * rc;
                        if near & ((rj < ri) | ((rj == ri) & half)) {
                            out.push([i as u32, j]);
                            // j's image: x_j + (w + fi - fj) a + up b.
                            let nx = w + fi - fj as i64;
                            codes.push(image_code(nx, up).unwrap_or(NO_CODE));
                        }
                    }
                }
            }
        };
        const CHUNK: usize = 4096;
        let chunks = n.div_ceil(CHUNK);
        let mut codes = std::mem::take(&mut self.codes);
        codes.clear();
        if n >= PARALLEL_MIN_PARTICLES && rayon::current_num_threads() > 1 {
            let parts: Vec<(Vec<[u32; 2]>, Vec<u8>)> = (0..chunks)
                .into_par_iter()
                .map(|c| {
                    let mut out = Vec::with_capacity(4 * CHUNK);
                    let mut codes = Vec::with_capacity(4 * CHUNK);
                    for i in c * CHUNK..((c + 1) * CHUNK).min(n) {
                        search(i, &mut out, &mut codes);
                    }
                    (out, codes)
                })
                .collect();
            for (p, c) in parts {
                self.pairs.extend_from_slice(&p);
                codes.extend_from_slice(&c);
            }
        } else {
            let mut out = std::mem::take(&mut self.pairs);
            for i in 0..n {
                search(i, &mut out, &mut codes);
            }
            self.pairs = out;
        }
        if codes.contains(&NO_CODE) {
            codes.clear();
        }
        self.codes = codes;
    }

    fn build_all_pairs(&mut self, sys: &System) {
        let n = sys.len();
        for i in 0..n {
            for j in i + 1..n {
                let (d, _) = sys.cell.min_image(sys.pos[i] - sys.pos[j]);
                let rc = sys.radius[i] + sys.radius[j] + self.skin;
                if d.norm_squared() < rc * rc {
                    self.pairs.push([i as u32, j as u32]);
                }
            }
        }
    }
}

/// 1 - sigma(s), sigma(s) = sqrt(1 + s^2/4) - |s|/2 the smallest singular value of the shear
/// [[1, s], [0, 1]]: a shear of strain s shortens no vector by more than this fraction of its
/// length. Written as |s|/2 - (s^2/4) / (1 + sqrt(1 + s^2/4)) (no cancellation); <= |s|/2.
fn shrink(s: f64) -> f64 {
    let h = 0.5 * s.abs();
    h - h * h / (1.0 + (1.0 + h * h).sqrt())
}

/// Release a vector's capacity beyond an eighth over its length.
fn trim<T>(v: &mut Vec<T>) {
    let keep = v.len() + v.len() / 8 + 64;
    if v.capacity() > keep + v.len() / 8 {
        v.shrink_to(keep);
    }
}

/// Box flips so far, (tilt_total - tilt)/lx: changes by a whole number at each flip.
fn flips(c: &crate::boundary::Cell) -> f64 {
    (c.tilt_total - c.tilt) / c.lx
}

/// The period w of column `col` of a row of `nx` cells, floor(col / nx), for |col| < 3 nx
/// (comparisons instead of an integer division).
#[inline(always)]
fn period(col: i64, nx: i64) -> i64 {
    let (mut c, mut w) = (col, 0);
    while c < 0 {
        c += nx;
        w -= 1;
    }
    while c >= nx {
        c -= nx;
        w += 1;
    }
    w
}

/// floor(x) as an integer without a libm call (|x| < 2^31).
#[inline(always)]
fn floor_i64(x: f64) -> i64 {
    let t = x as i64;
    if (t as f64) > x { t - 1 } else { t }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 1 - shrink(s) is the smallest singular value of the shear: no vector is shortened more,
    /// and some vector is shortened exactly that much.
    #[test]
    fn shrink_is_one_minus_the_smallest_singular_value_of_the_shear() {
        for s in [0.0, 1e-6, 0.01, 0.065, 0.3, -0.3, 1.0, -2.5] {
            let sigma = 1.0 - shrink(s);
            let mut least = f64::INFINITY;
            for k in 0..100_000 {
                let phi = k as f64 * std::f64::consts::TAU / 100_000.0;
                let (dx, dy) = (phi.cos(), phi.sin());
                least = least.min(((dx + s * dy).powi(2) + dy * dy).sqrt());
            }
            assert!(
                least >= sigma * (1.0 - 1e-14),
                "s {s}: |M d| = {least} < {sigma}"
            );
            assert!(
                least - sigma < 1e-8,
                "s {s}: bound {sigma} not tight ({least})"
            );
            assert!(shrink(s) <= 0.5 * s.abs());
        }
    }
}
