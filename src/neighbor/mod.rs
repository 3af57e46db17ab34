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
//! once |A_i| + |A_j| + lambda R >= skin with lambda = 1 - sigma(|s|) <= |s|/2, i.e. once
//! q_i + q_j >= (1 - lambda) skin with q_i = |A_i| + lambda r_i. Nothing can be missing while
//! the cheap bound 2 max_i |A_i| + lambda (2 r_max + skin) < skin holds, nor while no disk is
//! fast (q_i >= (1 - lambda) skin / 2: every pair that could touch has one). Once some are, the
//! list is kept as long as a check of the fast disks finds no pair outside the list touching
//! now: each fast disk searches the grid of the build for the disks that could touch it,
//! sigma |d0| < r_i + r_j + |A_i| + max |A|, and those that were not listed must not touch at the
//! current positions. The check is exact; its cost grows with the number of fast disks, so
//! after `check_budget` candidates per disk over a list's life the list is rebuilt instead. In
//! a large system some disk is always fast, so the fastest two alone would rebuild the list
//! far more often than a contact is at stake (at 10^6 disks every 19 steps; with the check
//! every 60 or so, as at 10^3). Without a grid (small boxes) or image codes, the rule is the
//! bound of the two fastest: rebuild once q1 + q2 + lambda skin >= skin.
//!
//! Every pair also carries the image of j it uses, as integer periods (nx, ny): the separation
//! is d = x_i - x_j - (nx a + ny b) with a = (lx, 0), b = (tilt, ly), so the force loop needs no
//! rounding. As in LAMMPS (`Domain::pbc` on reneighbouring steps only), positions are wrapped
//! into the cell only when the list is built: between builds every disk moves continuously (a
//! disk may lie up to a skin outside the cell), so the codes stay valid until the next build,
//! and a box flip (b changes by a multiple of a) rebuilds the list.

use crate::boundary::{MinImage, Vec2, round_fast};
use crate::flow::Flow;
use crate::params::Tuning;
use crate::system::System;
use rayon::prelude::*;
use std::ops::Range;

/// The pairs and image codes one run of disks' search found (joined in order into the list).
type SearchPart = (Vec<[u32; 2]>, Vec<u8>);

/// Largest |nx|, |ny| of a pair's image code.
const IMAGE_RANGE: i32 = 2;
/// Number of image codes, (2 IMAGE_RANGE + 1)^2.
pub const IMAGE_CODES: usize = ((2 * IMAGE_RANGE + 1) * (2 * IMAGE_RANGE + 1)) as usize;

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

/// When the list is rebuilt (and the disks wrapped into the cell).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum RebuildRule {
    /// The engine's own rule (the module doc): exact, and blind to the affine motion of the flow.
    #[default]
    Lanes,
    /// LAMMPS's `neigh_modify every 1 delay 0 check yes` (src/neighbor.cpp,
    /// `Neighbor::check_distance`): rebuild once some disk moved more than half the skin since
    /// the build, the half skin reduced by the motion of the box's corners when the box deforms
    /// (`box_changes`, LAMMPS's `boxcheck`: a `fix deform` in the run), and on a box flip. With it
    /// the engine wraps its disks on the steps LAMMPS wraps its atoms, so that their positions
    /// agree as stored, also for a disk outside the cell between two builds.
    Lammps { box_changes: bool },
    /// Every step (LAMMPS's `check no`): every disk wrapped at every step.
    EveryStep,
}

/// The x of the 8 corners of a triclinic box with its lower corner at the origin, as LAMMPS's
/// `Domain::box_corners` computes them (`lamda2x` of the unit cube's corners, xz = 0).
fn box_corners_x(c: &crate::boundary::Cell) -> [f64; 8] {
    std::array::from_fn(|k| {
        let (l0, l1, l2) = ((k & 1) as f64, ((k >> 1) & 1) as f64, ((k >> 2) & 1) as f64);
        c.lx * l0 + c.tilt * l1 + 0.0 * l2 + 0.0
    })
}

/// A half Verlet list (each pair once, as [i, j] with i the disk it was found from). It is
/// saved whole in a checkpoint (pairs, codes, the reference state of its rule, the grid), so
/// that a resumed run sums its forces in the same order.
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub struct VerletList {
    /// Skin added to r_i + r_j.
    pub skin: f64,
    /// When the list is rebuilt.
    pub rule: RebuildRule,
    /// The x of the box's corners at the build (for [`RebuildRule::Lammps`]).
    ref_corners: [f64; 8],
    /// The pairs [i, j], each unordered pair once.
    pub pairs: Vec<[u32; 2]>,
    /// Image code of each pair (see [`ImageShifts`]), valid for the current wrapped positions;
    /// empty when some pair's image lies beyond the table (disks far outside the cell), and
    /// then the force loop takes the minimum image.
    pub codes: Vec<u8>,
    /// Per chunk of `tuning.pair_chunk` pairs, how many of its first pairs touched at the build (empty when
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
    /// The cell grid of the last build (no cells when it took all pairs).
    grid: Grid,
    /// Steps on which some disk was fast, so that the bound alone could not keep the list, and
    /// the check of the fast disks kept it (no pair outside the list touching).
    pub kept: u64,
    /// The tuning parameters (chunk sizes, the parallel threshold, the check's budget: see
    /// [`Tuning::check_budget`]).
    pub tuning: Tuning,
    /// Candidates the checks of the fast disks visited since the build.
    checked: usize,
    built: bool,
    /// The pairs and codes of each chunk of disks searched in parallel, kept from build to
    /// build (fresh ones cost a page fault per 4 KiB at every build of a large list).
    #[serde(skip)]
    parts: Vec<SearchPart>,
}

/// The cell grid of a build: the disks binned row by row by their positions then, and the
/// cell's geometry then. The build's search and the check of the fast disks both walk it.
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
struct Grid {
    /// Cells per row and rows (0 when the build took all pairs).
    nx: usize,
    ny: usize,
    /// Cell sides.
    csx: f64,
    csy: f64,
    lx: f64,
    ly: f64,
    /// The Lees-Edwards offset at the build.
    tilt: f64,
    y_periodic: bool,
    /// First binned index of each cell (one more entry than cells).
    start: Vec<u32>,
    /// The disk at each binned index.
    items: Vec<u32>,
    /// The cell of each disk.
    cell_of: Vec<u32>,
    /// Per binned index: [x wrapped into [0, lx), y, r].
    binned: Vec<[f64; 3]>,
    /// Per binned index: the disk's x period floor(x / lx), -1, 0 or 1 for a wrapped disk;
    /// i8::MIN for a disk far outside (its pairs have no image code).
    periods: Vec<i8>,
}

/// A run of a search: the consecutive binned disks a..b of the cells of one row within one x
/// period, seen through the image shifted by (sx, sy) (row image `up`, x period `w`).
struct Run {
    dy: i64,
    up: i64,
    w: i64,
    sx: f64,
    sy: f64,
    a: usize,
    b: usize,
}

impl Grid {
    /// Whether a search of `reach` stays within one period of the grid (sees no disk twice).
    fn fits(&self, reach: f64) -> bool {
        let kx = (reach / self.csx).ceil() as usize;
        let ky = (reach / self.csy).ceil() as usize;
        self.nx >= 2 * kx + 2 && self.ny > 2 * ky
    }

    /// The runs of disks in the cells within `reach` of the point (xi, yi) (xi in [0, lx)) of
    /// row `cy`: the rows from the one of yi - reach (from cy when not `below`) to the one of
    /// yi + reach (within cy -+ ceil(reach / csy)), rows beyond the cell seen through the
    /// sheared boundary's image, each row's columns as runs of whole x periods (cells of one
    /// row are consecutive in the binned arrays).
    #[inline(always)]
    fn runs(
        &self,
        [xi, yi]: [f64; 2],
        cy: usize,
        reach: f64,
        below: bool,
        mut visit: impl FnMut(Run),
    ) {
        let (nx, ny, nxi) = (self.nx, self.ny as i64, self.nx as i64);
        let (inv_csx, inv_csy) = (1.0 / self.csx, 1.0 / self.csy);
        let rows = -floor_i64(-reach * inv_csy);
        let cyi = cy as i64;
        let first_row = if below {
            (floor_i64((yi - reach) * inv_csy) - cyi).clamp(-rows, 0)
        } else {
            0
        };
        let last_row = (floor_i64((yi + reach) * inv_csy) - cyi).clamp(0, rows);
        for dy in first_row..=last_row {
            let mut row = cy as i64 + dy;
            // Image of the row: y shift and the x shift of the sheared boundary.
            let (mut sy, mut sx, mut up) = (0.0, 0.0, 0);
            if row >= ny || row < 0 {
                if !self.y_periodic {
                    continue;
                }
                up = if row < 0 { -1 } else { 1 };
                row -= up * ny;
                sy = up as f64 * self.ly;
                sx = up as f64 * self.tilt;
            }
            let lo = floor_i64((xi - reach - sx) * inv_csx);
            let hi = floor_i64((xi + reach - sx) * inv_csx);
            let row_start = row as usize * nx;
            for w in period(lo, nxi)..=period(hi, nxi) {
                let c0 = (lo.max(w * nxi) - w * nxi) as usize;
                let c1 = (hi.min(w * nxi + nxi - 1) - w * nxi) as usize;
                visit(Run {
                    dy,
                    up,
                    w,
                    sx: sx + w as f64 * self.lx,
                    sy,
                    a: self.start[row_start + c0] as usize,
                    b: self.start[row_start + c1 + 1] as usize,
                });
            }
        }
    }
}

impl VerletList {
    /// An empty list with the given skin and tuning; it is built on first use.
    pub fn new(skin: f64, tuning: Tuning) -> VerletList {
        VerletList {
            skin,
            tuning,
            ..Default::default()
        }
    }

    /// Whether a list read back from a checkpoint fits `sys` (indices within the disks, one
    /// image code per pair, a grid whose entries point at disks and cells), else why not: a
    /// list that does not is never walked.
    pub fn check(&self, sys: &System) -> Result<(), String> {
        let n = sys.len();
        let bad = |what: &str| {
            Err(format!(
                "the neighbour list's {what} does not fit the state"
            ))
        };
        if self.pairs.iter().flatten().any(|&i| i as usize >= n) {
            return bad("pairs");
        }
        if !(self.codes.is_empty() || self.codes.len() == self.pairs.len()) {
            return bad("image codes");
        }
        let chunk = self.tuning.pair_chunk.max(1);
        if !self.contacts.is_empty()
            && (self.contacts.len() != self.pairs.len().div_ceil(chunk)
                || (self.contacts.iter().enumerate())
                    .any(|(c, &k)| k as usize > chunk || c * chunk + k as usize > self.pairs.len()))
        {
            return bad("contact counts");
        }
        if self.built && self.ref_pos.len() != n {
            return bad("reference positions");
        }
        let g = &self.grid;
        let cells = g.nx * g.ny;
        let sound = g.items.len() == g.binned.len()
            && g.periods.len() == g.binned.len()
            && (g.items.iter()).all(|&i| (i as usize) < n)
            && (g.cell_of.iter()).all(|&c| (c as usize) < cells.max(1))
            && (cells == 0 || g.start.len() == cells + 1)
            && g.start.windows(2).all(|w| w[0] <= w[1])
            && g.start.last().is_none_or(|&e| e as usize <= g.items.len());
        if !sound {
            return bad("cell grid");
        }
        Ok(())
    }

    /// Whether two lists are made the same way (skin and rebuild rule).
    pub fn same_kind(&self, other: &VerletList) -> bool {
        self.skin == other.skin && self.rule == other.rule
    }

    /// Force a rebuild at the next `update`.
    pub fn invalidate(&mut self) {
        self.built = false;
    }

    /// True when the rule asks for a rebuild: for [`RebuildRule::Lanes`], when some contact could
    /// be missing from the list (see the module doc); for every rule when the box flipped since
    /// the build.
    fn needs_rebuild(&mut self, sys: &System, flow: &dyn Flow) -> bool {
        if !self.built || self.ref_pos.len() != sys.len() {
            return true;
        }
        let c = &sys.cell;
        if (flips(c) - self.ref_flips).abs() > 0.5 {
            return true;
        }
        match self.rule {
            RebuildRule::Lanes => {}
            RebuildRule::EveryStep => return true,
            RebuildRule::Lammps { box_changes } => return self.lammps_check(sys, box_changes),
        }
        let dt = sys.time - self.ref_time;
        let s = (c.tilt_total - self.ref_tilt_total) / c.ly;
        let yc = c.y_center();
        // The non-affine displacement A = x - x0 - U(y0) e_x since the build, with the affine
        // reference U(y0) = s (y0 - yc) (Lees-Edwards) or u(y0) dt (channel): positions are
        // not wrapped between builds, so x - x0 is the displacement itself.
        let periodic = c.y_periodic;
        // The flow's profile, or for a solved fluid its reference profile (the pure fluid's;
        // none: rest, U = 0).
        let own = flow.profile().is_some();
        let profile = (flow.reference_profile())
            .unwrap_or(crate::flow::Profile::steady(0.0, crate::flow::Shape::FLAT));
        let (t0, t1) = (self.ref_time, sys.time);
        let u_sheared = |y0| s * (y0 - yc);
        let u_channel = |y0| profile.displacement(y0, t0, t1);
        let strain = if periodic {
            s.abs()
        } else if own {
            flow.max_shear_rate() * dt.abs()
        } else {
            // The reference's own largest slope bounds its shear.
            (profile.amplitude.max_abs() * profile.shape.max_slope()).abs() * dt.abs()
        };
        let lambda = shrink(strain);
        let r_max = sys.species.iter().map(|s| s.radius).fold(0.0, f64::max);
        // With q_i = |A_i| + lambda r_i, a pair that could touch has q_i + q_j >= (1 - lambda)
        // skin, so one of its disks is fast: |A_i| >= (1 - lambda) skin / 2 - lambda r_max
        // (less a rounding margin). The pass for max |A| gathers those, with their |A|^2.
        let fast = Fast {
            q: 0.5 * (1.0 - lambda) * self.skin - 1e-9 * self.skin,
            lambda,
            r_max,
        };
        let tuning = self.tuning;
        let parallel = tuning.parallel(sys.len());
        let (max2, fast) = if periodic {
            scan_displacements(sys, &self.ref_pos, u_sheared, fast, &tuning)
        } else {
            scan_displacements(sys, &self.ref_pos, u_channel, fast, &tuning)
        };
        if fast.is_empty() || 2.0 * max2.sqrt() + lambda * (2.0 * r_max + self.skin) < self.skin {
            return false;
        }
        match self.no_unlisted_contact(sys, &fast, max2.sqrt(), lambda, r_max) {
            Some(true) => {
                self.kept += 1;
                return false;
            }
            Some(false) => return true,
            None => {}
        }
        // Without the check: the bound for the worst pair of the two fastest disks, every
        // pair has |A_i| + |A_j| + lambda (r_i + r_j + skin) <= q1 + q2 + lambda skin, where
        // q1 >= q2 are the two largest q (a sharper form of the first test).
        let u = |y0| {
            if periodic {
                u_sheared(y0)
            } else {
                u_channel(y0)
            }
        };
        let q =
            |((x, x0), r): ((&Vec2, &Vec2), &f64)| nonaffine2(x, x0, u(x0.y)).sqrt() + lambda * *r;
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

    /// LAMMPS's distance check: some disk moved more than delta since the build, delta = skin/2,
    /// or, when the box deforms, (skin - (d1 + d2))/2 (at least 0) with d1, d2 the two largest
    /// displacements of the box's corners as LAMMPS picks them; in LAMMPS's operation order.
    fn lammps_check(&self, sys: &System, box_changes: bool) -> bool {
        let deltasq = if box_changes && sys.cell.triclinic {
            let now = box_corners_x(&sys.cell);
            let (mut d1, mut d2) = (0.0f64, 0.0f64);
            for (x, x0) in now.iter().zip(&self.ref_corners) {
                let delx = x - x0;
                let delta = (delx * delx + 0.0 * 0.0 + 0.0 * 0.0).sqrt();
                if delta > d1 {
                    d1 = delta;
                } else if delta > d2 {
                    d2 = delta;
                }
            }
            let delta = (0.5 * (self.skin - (d1 + d2))).max(0.0);
            delta * delta
        } else {
            0.25 * self.skin * self.skin
        };
        (sys.pos.iter().zip(&self.ref_pos)).any(|(x, x0)| {
            let (dx, dy) = (x.x - x0.x, x.y - x0.y);
            dx * dx + dy * dy > deltasq
        })
    }

    /// Whether no pair outside the list touches now among the pairs of the `fast` disks (every
    /// pair that could touch has one; given with their |A_i|^2): each fast disk i is searched in
    /// the grid of the build for the disks j that could touch it now, those with
    /// sigma |d0| < r_i + r_j + |A_i| + max |A| (d = M d0 + A_i - A_j, |M d0| >= sigma |d0|);
    /// of those, the ones that were not within r_i + r_j + skin at the build (not listed; with
    /// a rounding margin) must not touch now (d through the image of the search, at the
    /// current positions and cell). None when the check cannot tell (no grid or no image codes,
    /// a reach beyond the grid, a disk far outside); Some(false), so that the list is rebuilt,
    /// when a pair outside the list touches or when the checks since the build have visited
    /// more than `check_budget` candidates per disk.
    fn no_unlisted_contact(
        &mut self,
        sys: &System,
        fast: &[(u32, f64)],
        a_max: f64,
        lambda: f64,
        r_max: f64,
    ) -> Option<bool> {
        let g = &self.grid;
        if g.nx == 0 || self.codes.len() != self.pairs.len() {
            return None;
        }
        let sigma = 1.0 - lambda;
        let shifts = ImageShifts::new(&sys.cell);
        let (pos, radius, lx, skin) = (&sys.pos[..], &sys.radius[..], g.lx, self.skin);
        let ref_pos = &self.ref_pos[..];
        // One fast disk: None when the check cannot tell, else (candidates visited, whether
        // one of them touches unlisted).
        let check = |&(i, a2): &(u32, f64)| -> Option<(usize, bool)> {
            let i = i as usize;
            let ri = radius[i];
            let gap = a2.sqrt() + a_max;
            let reach = (ri + r_max + gap) / sigma * (1.0 + 1e-9);
            let p0 = ref_pos[i];
            let fi = floor_i64(p0.x / lx);
            if !g.fits(reach) || fi.abs() > 100 {
                return None;
            }
            let xi0 = p0.x - fi as f64 * lx;
            let mut unlisted = false;
            let mut visited = 0;
            g.runs(
                [xi0, p0.y],
                g.cell_of[i] as usize / g.nx,
                reach,
                true,
                |run| {
                    visited += run.b - run.a;
                    for k in run.a..run.b {
                        let q = g.binned[k];
                        let d0 = Vec2::new(xi0 - (q[0] + run.sx), p0.y - (q[1] + run.sy));
                        let rc = ri + q[2];
                        let (listed, near) = (rc + skin, (rc + gap) / sigma * (1.0 + 1e-9));
                        let d02 = d0.norm_squared();
                        // Listed at the build, or too far to touch now (the disk itself is listed
                        // in neither, and sits at d0 = 0).
                        if d02 < listed * listed * (1.0 - 1e-9) || d02 >= near * near {
                            continue;
                        }
                        let (j, fj) = (g.items[k] as usize, g.periods[k]);
                        let code = (fj != i8::MIN)
                            .then(|| image_code(run.w + fi - fj as i64, run.up))
                            .flatten();
                        unlisted |= match code {
                            Some(code) => {
                                let d = pos[i] - pos[j] - shifts.get(code).0;
                                d.norm_squared() < rc * rc
                            }
                            None => true,
                        };
                    }
                },
            );
            Some((visited, unlisted))
        };
        // The disks in order, each checked on its own (on all threads for a large system,
        // then all of them; else one by one up to the verdict): the same verdict and count.
        let budget = self.tuning.check_budget.saturating_mul(sys.len());
        let verdict = |checked: &mut usize, r: Option<(usize, bool)>| -> Option<Option<bool>> {
            let (visited, unlisted) = match r {
                None => return Some(None),
                Some(r) => r,
            };
            if *checked > budget {
                return Some(Some(false));
            }
            *checked += visited;
            unlisted.then_some(Some(false))
        };
        let mut checked = self.checked;
        let found = if self.tuning.parallel(sys.len()) {
            let each: Vec<Option<(usize, bool)>> = fast.par_iter().map(check).collect();
            each.into_iter().find_map(|r| verdict(&mut checked, r))
        } else {
            fast.iter().find_map(|f| verdict(&mut checked, check(f)))
        };
        self.checked = checked;
        found.unwrap_or(Some(true))
    }

    /// If some contact could be missing, wrap every disk into the cell and rebuild; returns
    /// true when it rebuilt.
    pub fn update(&mut self, sys: &mut System, flow: &dyn Flow) -> bool {
        if !self.needs_rebuild(sys, flow) {
            return false;
        }
        sys.wrap_all(&self.tuning);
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

    /// Reorder the pairs of every chunk of `tuning.pair_chunk`: the touching ones first, then the others,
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
        let parallel = self.tuning.parallel(sys.len());
        let chunk = self.tuning.pair_chunk;
        let (pairs, codes) = (&mut self.pairs[..], &mut self.codes[..]);
        self.contacts = if codes.len() == pairs.len() {
            crate::parallel::chunks(parallel, chunk, (pairs, codes), |(p, c)| {
                partition(p, c, |pair, &code| touching(pair, Some(code)))
            })
        } else {
            crate::parallel::chunks(parallel, chunk, pairs, |p| {
                partition(p, &mut vec![(); p.len()], |pair, _| touching(pair, None))
            })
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
        self.checked = 0;
        self.grid.nx = 0;
        self.ref_pos.clear();
        self.ref_pos.extend_from_slice(&sys.pos);
        self.ref_tilt_total = sys.cell.tilt_total;
        self.ref_corners = box_corners_x(&sys.cell);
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
        let (nx, ny) = grid_shape(cell.lx / target, cell.ly / target, n);
        let g = &mut self.grid;
        (g.csx, g.csy) = (cell.lx / nx.max(1) as f64, cell.ly / ny.max(1) as f64);
        (g.lx, g.ly, g.tilt, g.y_periodic) = (cell.lx, cell.ly, cell.tilt, cell.y_periodic);
        (g.nx, g.ny) = (nx, ny);
        if !g.fits(2.0 * r_max + self.skin) {
            g.nx = 0;
            self.build_all_pairs(sys);
            self.build_codes(sys);
            return;
        }
        self.bin(sys);
        let parallel = self.tuning.parallel(n);
        // Disk i takes the disks j smaller than itself in its whole reach and, among the disks
        // of its own radius, a half stencil: the rows above its own, and in its own row the
        // disks "ahead" of it (the image of j higher, or level and to the right, or at the
        // same point with the larger index), so every pair is found once. Disks are searched
        // in fixed chunks (in parallel for large systems) and the chunks joined in order, so
        // the list is the same at any thread count.
        let g = &self.grid;
        let (cell_of, items, binned, periods) =
            (&g.cell_of[..], &g.items[..], &g.binned[..], &g.periods[..]);
        let skin = self.skin;
        let lx = cell.lx;
        let (pos, radius) = (&sys.pos[..], &sys.radius[..]);
        let search = move |i: usize, out: &mut Vec<[u32; 2]>, codes: &mut Vec<u8>| {
            let pi = pos[i];
            let fi = floor_i64(pi.x / lx);
            let xi = pi.x - fi as f64 * lx;
            let ri = radius[i];
            // Only a disk larger than the smallest has partners in the rows below.
            let below = ri > r_min;
            let from = Searcher {
                i: i as u32,
                x: Vec2::new(xi, pi.y),
                r: ri,
                skin,
                period: fi,
            };
            g.runs(
                [xi, pi.y],
                (cell_of[i] / nx as u32) as usize,
                2.0 * ri + skin,
                below,
                |run| {
                    // Above its row a disk takes the disks no larger than itself, below the
                    // smaller ones, in its own row the smaller ones and, among equal radii,
                    // the half stencil's disks "ahead" of it (the image of j higher, or level
                    // and to the right, or at the same point with the larger index), which
                    // also excludes the disk itself.
                    let (a, b) = (run.a, run.b);
                    let cands = (&binned[a..b], &items[a..b], &periods[a..b]);
                    match run.dy.signum() {
                        1 => take_run(cands, &from, &run, out, codes, |rj, _, _| rj <= ri),
                        -1 => take_run(cands, &from, &run, out, codes, |rj, _, _| rj < ri),
                        _ => take_run(cands, &from, &run, out, codes, |rj, d: Vec2, j| {
                            // Branch-free (non-short-circuit `&`, `|`).
                            let ahead = (d.y < 0.0)
                                | ((d.y == 0.0)
                                    & ((d.x < 0.0) | ((d.x == 0.0) & (j as usize > i))));
                            (rj < ri) | ((rj == ri) & ahead)
                        }),
                    }
                },
            );
        };
        let chunk = self.tuning.search_chunk.max(1);
        let chunks = n.div_ceil(chunk);
        let mut codes = std::mem::take(&mut self.codes);
        codes.clear();
        let teamed = !parallel && crate::parallel::teamed(&self.tuning, n);
        if parallel || teamed {
            // Runs of disks searched apart and joined in order (the same list): fixed chunks on
            // all threads, or two halves on a small system's team.
            let runs: Vec<Range<usize>> = if parallel {
                (0..chunks)
                    .map(|c| c * chunk..((c + 1) * chunk).min(n))
                    .collect()
            } else {
                let mid = crate::parallel::team::mid(n);
                vec![0..mid, mid..n]
            };
            let mut parts = std::mem::take(&mut self.parts);
            parts.resize_with(runs.len(), || {
                (Vec::with_capacity(4 * chunk), Vec::with_capacity(4 * chunk))
            });
            let fill = |((out, codes), disks): (&mut SearchPart, Range<usize>)| {
                out.clear();
                codes.clear();
                for i in disks {
                    search(i, out, codes);
                }
            };
            if parallel {
                (parts.par_iter_mut().zip(runs.clone())).for_each(fill);
            } else {
                let (low, high) = parts.split_at_mut(1);
                let (a, b) = (runs[0].clone(), runs[1].clone());
                crate::parallel::team::join2(|| fill((&mut low[0], a)), || fill((&mut high[0], b)));
            }
            for (p, c) in &parts[..runs.len()] {
                self.pairs.extend_from_slice(p);
                codes.extend_from_slice(c);
            }
            self.parts = parts;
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

    /// Sort the disks into the grid's cells (a counting sort; the per-disk maps on all
    /// threads for large systems, the same result at any thread count), with their
    /// wrapped-in-x coordinates, radii and x periods in cell order.
    fn bin(&mut self, sys: &System) {
        let n = sys.len();
        let cell = &sys.cell;
        let g = &mut self.grid;
        let (nx, ny) = (g.nx, g.ny);
        let (csx, csy) = (g.csx, g.csy);
        let ncell = nx * ny;
        let parallel = self.tuning.parallel(n);
        let xb = |x: f64| x - floor_i64(x / cell.lx) as f64 * cell.lx;
        let cell_index = |p: &Vec2| {
            let cx = ((xb(p.x) / csx) as usize).min(nx - 1);
            let cy = ((p.y.max(0.0) / csy) as usize).min(ny - 1);
            (cy * nx + cx) as u32
        };
        g.cell_of.clear();
        if parallel {
            sys.pos
                .par_iter()
                .map(cell_index)
                .collect_into_vec(&mut g.cell_of);
        } else {
            g.cell_of.extend(sys.pos.iter().map(cell_index));
        }
        g.start.clear();
        g.start.resize(ncell + 1, 0);
        for &c in &g.cell_of {
            g.start[c as usize + 1] += 1;
        }
        for c in 0..ncell {
            g.start[c + 1] += g.start[c];
        }
        g.items.clear();
        g.items.resize(n, 0);
        let mut fill = g.start.clone();
        for (i, &c) in g.cell_of.iter().enumerate() {
            g.items[fill[c as usize] as usize] = i as u32;
            fill[c as usize] += 1;
        }
        // The disks in cell order, with their wrapped-in-x coordinates and radii, so the search
        // reads memory in sequence and builds each candidate's image shift from the cell visit;
        // beside them each disk's x period floor(x / lx), from which a pair's image code
        // follows (a disk far outside gets i8::MIN, whose pairs have no code: the list then
        // falls back to the minimum image).
        let bin = |&j: &u32| {
            let p = sys.pos[j as usize];
            let f = floor_i64(p.x / cell.lx);
            let period = if f.abs() <= 100 { f as i8 } else { i8::MIN };
            ([xb(p.x), p.y, sys.radius[j as usize]], period)
        };
        if parallel {
            (g.items.par_iter().map(bin)).unzip_into_vecs(&mut g.binned, &mut g.periods);
        } else {
            g.binned.clear();
            g.periods.clear();
            for (b, p) in g.items.iter().map(bin) {
                g.binned.push(b);
                g.periods.push(p);
            }
        }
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

/// |A|^2 for a disk at x that was at x0 at the build, A = x - x0 - u e_x with u the affine
/// reference motion U(y0) (see the module doc; positions are not wrapped between builds, so
/// x - x0 is the displacement itself).
#[inline(always)]
fn nonaffine2(x: &Vec2, x0: &Vec2, u: f64) -> f64 {
    let (ax, ay) = (x.x - x0.x - u, x.y - x0.y);
    ax * ax + ay * ay
}

/// The fast disks: q_i = |A_i| + lambda r_i >= q.
#[derive(Clone, Copy)]
struct Fast {
    q: f64,
    lambda: f64,
    r_max: f64,
}

/// max |A_i|^2 over the disks, and the fast disks as (index, |A_i|^2) in index order, where
/// A_i = x_i - x0_i - U(y0_i) e_x with U = `affine`: plain loops over blocks of disks (all
/// threads for large systems; the same result at any thread count), the maximum in four lanes,
/// the fast disks looked for only in a run of disks with |A| >= q - lambda r_max.
fn scan_displacements(
    sys: &System,
    ref_pos: &[Vec2],
    affine: impl Fn(f64) -> f64 + Sync,
    fast: Fast,
    tuning: &Tuning,
) -> (f64, Vec<(u32, f64)>) {
    const RUN: usize = 64;
    let fast_a2 = (fast.q - fast.lambda * fast.r_max).max(0.0).powi(2);
    let radius = &sys.radius[..];
    let is_fast = |i: usize, a2: f64| a2.sqrt() + fast.lambda * radius[i] >= fast.q;
    let block = |offset: usize, x: &[Vec2], x0: &[Vec2]| {
        let (mut lanes, mut fast) = ([0.0f64; 4], vec![]);
        let mut a2 = [0.0f64; RUN];
        for (r, (x, x0)) in x.chunks(RUN).zip(x0.chunks(RUN)).enumerate() {
            let a2 = &mut a2[..x.len()];
            for ((a2, x), x0) in a2.iter_mut().zip(x).zip(x0) {
                *a2 = nonaffine2(x, x0, affine(x0.y));
            }
            let mut m = [0.0f64; 4];
            let quads = a2.chunks_exact(4);
            let rest = quads.remainder();
            for q in quads {
                for (m, &v) in m.iter_mut().zip(q) {
                    *m = if v > *m { v } else { *m };
                }
            }
            for (m, &v) in m.iter_mut().zip(rest) {
                *m = if v > *m { v } else { *m };
            }
            if m.iter().any(|&m| m >= fast_a2) {
                let first = offset + r * RUN;
                for (k, &a) in a2.iter().enumerate() {
                    if a >= fast_a2 && is_fast(first + k, a) {
                        fast.push(((first + k) as u32, a));
                    }
                }
            }
            for (l, m) in lanes.iter_mut().zip(m) {
                *l = if m > *l { m } else { *l };
            }
        }
        (lanes.into_iter().fold(0.0, f64::max), fast)
    };
    let n = sys.len();
    let parts =
        crate::parallel::blocks(tuning, (&sys.pos[..n], &ref_pos[..n]), |offset, (x, x0)| {
            block(offset, x, x0)
        });
    let max2 = parts.iter().map(|p| p.0).fold(0.0, f64::max);
    (max2, parts.into_iter().flat_map(|p| p.1).collect())
}

/// 1 - sigma(s), sigma(s) = sqrt(1 + s^2/4) - |s|/2 the smallest singular value of the shear
/// [[1, s], [0, 1]]: a shear of strain s shortens no vector by more than this fraction of its
/// length. Written as |s|/2 - (s^2/4) / (1 + sqrt(1 + s^2/4)) (no cancellation); <= |s|/2.
fn shrink(s: f64) -> f64 {
    let h = 0.5 * s.abs();
    h - h * h / (1.0 + (1.0 + h * h).sqrt())
}

/// At most this many cells per disk (plus [`CELLS_BASE`]) in the neighbour grid: a sparse or
/// huge box gets coarser cells (more disks searched per cell, the same pairs) instead of a
/// grid whose memory grows with its area rather than with its disks.
pub const CELLS_PER_DISK: f64 = 64.0;
/// The cells a grid may always have, whatever its number of disks.
pub const CELLS_BASE: f64 = 1024.0;

/// The columns and rows of the neighbour grid of a box `fx` x `fy` cells of the target size
/// holding `n` disks: floor(fx) x floor(fy), coarsened by a common factor (and then along the
/// longer side) to at most `CELLS_PER_DISK n + CELLS_BASE` cells. Computed in f64 so that no
/// box side overflows it.
fn grid_shape(fx: f64, fy: f64, n: usize) -> (usize, usize) {
    let cap = CELLS_PER_DISK * n as f64 + CELLS_BASE;
    let (mut nx, mut ny) = (fx.floor().max(0.0), fy.floor().max(0.0));
    if nx * ny > cap {
        let s = (nx * ny / cap).sqrt();
        (nx, ny) = ((fx / s).floor().max(1.0), (fy / s).floor().max(1.0));
        if nx * ny > cap {
            if nx > ny {
                nx = (cap / ny).floor();
            } else {
                ny = (cap / nx).floor();
            }
        }
    }
    (nx.min(cap) as usize, ny.min(cap) as usize)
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

/// The period w of column `col` of a row of `nx` cells, floor(col / nx): comparisons instead
/// of an integer division for |col| < 3 nx (a disk within a period of the cell), the division
/// beyond (so that no position, however far, makes it loop long).
#[inline(always)]
fn period(col: i64, nx: i64) -> i64 {
    if col < -nx || col >= 2 * nx {
        return col.div_euclid(nx);
    }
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

/// The disk whose reach a build searches: its index, position (x wrapped into the cell), radius,
/// the skin and its x period floor(x / lx).
struct Searcher {
    i: u32,
    x: Vec2,
    r: f64,
    skin: f64,
    period: i64,
}

/// A stable partition of one chunk of pairs and their codes: the pairs that `touching` accepts
/// first, then the others, each in their order; returns how many touch. The touching pairs
/// move forward in place, the others are set aside and appended; each pair is written to both
/// places and the counts advanced by its verdict, so the loop has no branch on it (about half
/// the pairs touch, in no predictable pattern).
fn partition<C: Copy + Default>(
    pairs: &mut [[u32; 2]],
    codes: &mut [C],
    touching: impl Fn([u32; 2], &C) -> bool,
) -> u32 {
    let len = pairs.len().min(codes.len());
    let mut apart = vec![([0u32; 2], C::default()); len];
    let (mut near, mut far) = (0, 0);
    for k in 0..len {
        let (p, c) = (pairs[k], codes[k]);
        let t = touching(p, &c);
        pairs[near] = p;
        codes[near] = c;
        apart[far] = (p, c);
        near += t as usize;
        far += !t as usize;
    }
    for (k, &(p, c)) in apart[..far].iter().enumerate() {
        pairs[near + k] = p;
        codes[near + k] = c;
    }
    near as u32
}

/// One run of a build's search: each binned disk j of the run (its [x, y, r], index and x
/// period) that lies within r_i + r_j + skin of the searcher's image and that `take(r_j, d, j)`
/// accepts is added as the pair (i, j) with its image code, in the run's order. Each kind of
/// row gets its own loop (`take` inlined): the half stencil's test only in the own row.
#[inline(always)]
fn take_run(
    (binned, items, periods): (&[[f64; 3]], &[u32], &[i8]),
    from: &Searcher,
    run: &Run,
    out: &mut Vec<[u32; 2]>,
    codes: &mut Vec<u8>,
    take: impl Fn(f64, Vec2, u32) -> bool,
) {
    // Without a branch on the verdict (found near half the time, unpredictably): every
    // candidate is written past the found ones and kept by counting it.
    let m = binned.len().min(items.len()).min(periods.len());
    out.reserve(m);
    codes.reserve(m);
    let (found_pairs, found_codes) = (out.spare_capacity_mut(), codes.spare_capacity_mut());
    let mut found = 0;
    for ((q, &j), &fj) in binned[..m].iter().zip(&items[..m]).zip(&periods[..m]) {
        let rj = q[2];
        let d = Vec2::new(from.x.x - (q[0] + run.sx), from.x.y - (q[1] + run.sy));
        let rc = from.r + rj + from.skin;
        // Non-short-circuit `&`: `take` is a pure test.
        let keep = (d.x * d.x + d.y * d.y < rc * rc) & take(rj, d, j);
        // j's image: x_j + (w + fi - fj) a + up b.
        let nx = run.w + from.period - fj as i64;
        // found <= the candidates before this one < m <= the spare capacity of both.
        found_pairs[found].write([from.i, j]);
        found_codes[found].write(image_code(nx, run.up).unwrap_or(NO_CODE));
        found += keep as usize;
    }
    // SAFETY: the first `found` spare entries of both vectors were written above (each kept
    // candidate at its count, before the count moved past it), and found <= m <= the spare
    // capacity reserved.
    unsafe {
        out.set_len(out.len() + found);
        codes.set_len(codes.len() + found);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The contacts-first partition is stable on both sides, moves each pair's code with it and
    /// counts the touching ones, for any pattern of verdicts (here every pair whose first disk
    /// is a multiple of 3 or 7 "touches").
    #[test]
    fn the_partition_keeps_order_on_both_sides() {
        let pairs: Vec<[u32; 2]> = (0..50).map(|k| [k, 100 + k]).collect();
        let codes: Vec<u8> = (0..50).map(|k| k as u8).collect();
        let touches = |p: [u32; 2]| p[0].is_multiple_of(3) || p[0].is_multiple_of(7);
        let (mut p, mut c) = (pairs.clone(), codes.clone());
        let near = partition(&mut p, &mut c, |pair, _| touches(pair));
        let expect: Vec<[u32; 2]> = (pairs.iter().filter(|&&q| touches(q)))
            .chain(pairs.iter().filter(|&&q| !touches(q)))
            .copied()
            .collect();
        assert_eq!(near as usize, pairs.iter().filter(|&&q| touches(q)).count());
        assert_eq!(p, expect);
        for (q, code) in p.iter().zip(&c) {
            assert_eq!(*code as u32, q[0], "a code left its pair");
        }
    }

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

    /// The grid never holds more than 64 n + 1024 cells, whatever the box, and a box within
    /// the cap keeps its floor(side / target) shape.
    #[test]
    fn grid_cells_are_bounded_by_the_disks() {
        assert_eq!(grid_shape(50.3, 20.9, 1000), (50, 20));
        assert_eq!(grid_shape(0.5, 3.0, 10), (0, 3));
        for (fx, fy, n) in [
            (1e300, 10.0, 58),
            (10.0, 1e300, 58),
            (1e300, 1e300, 2),
            (1e6, 1e6, 100),
            (f64::MAX, 0.5, 3),
            (3000.0, 3000.0, 10_000),
        ] {
            let (nx, ny) = grid_shape(fx, fy, n);
            let cap = CELLS_PER_DISK * n as f64 + CELLS_BASE;
            assert!((nx * ny) as f64 <= cap, "{fx} x {fy}, {n}: {nx} x {ny}");
            assert!(nx as f64 <= fx.floor() && ny as f64 <= fy.floor().max(1.0));
        }
    }
}
