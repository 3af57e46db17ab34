//! LAMMPS text dumps (`dump custom`): the writer used for trajectories (17 significant digits,
//! `ITEM: BOX BOUNDS xy xz yz` with the bounding-box bounds LAMMPS writes, so OVITO and LAMMPS
//! tools see the sheared cell) and a reader for any `dump custom` with id, type and x y columns.
//!
//! chemfiles 0.10 reads these files too (see `read_frame_chemfiles`), but its own writer is lossy
//! (6 digits, no radius, wrong triclinic bounds), and its reader takes xhi_bound - xlo_bound as the
//! cell length; `read_frame_chemfiles` corrects the cell.

use super::g17;
use crate::boundary::{Cell, Vec2};
use crate::error::{Error, Result};
use crate::system::System;
use std::io::Write;
use std::path::Path;

/// Columns written for every atom.
pub const COLUMNS: &str = "id type radius mass x y z vx vy vz ix iy";

/// Write one frame of `sys` at `timestep` to `out`, every disk wrapped into its own cell.
/// Particles are written in id order, whatever their order in memory.
pub fn write_frame(out: &mut impl Write, sys: &System, timestep: u64) -> std::io::Result<()> {
    write_frame_in(out, sys, Some(&sys.cell), timestep)
}

/// Write one frame of `sys` at `timestep`, the disks wrapped into `wrap` (the cell's periods with
/// the tilt of the step's forces), or as held when `wrap` is None; the header shows `sys.cell`.
/// In LAMMPS's stepping the tilt of step n is set after its forces, so LAMMPS wraps a disk with
/// the tilt of step n - 1, while its dump header shows the tilt of step n: a disk wrapped in
/// `sys.cell` instead would sit gdot Ly dt off along x (see
/// [`crate::integrate::Dynamics::frame_cell`]).
pub fn write_frame_in(
    out: &mut (impl Write + ?Sized),
    sys: &System,
    wrap: Option<&Cell>,
    timestep: u64,
) -> std::io::Result<()> {
    let sys = &*sys.by_id();
    let c = &sys.cell;
    writeln!(out, "ITEM: TIMESTEP\n{timestep}")?;
    writeln!(out, "ITEM: NUMBER OF ATOMS\n{}", sys.len())?;
    let yb = if c.y_periodic { "pp" } else { "ff" };
    if c.triclinic {
        let (xlo, xhi) = c.x_bounds();
        writeln!(out, "ITEM: BOX BOUNDS xy xz yz pp {yb} pp")?;
        writeln!(out, "{} {} {}", g17(xlo), g17(xhi), g17(c.tilt))?;
        writeln!(out, "{} {} {}", g17(0.0), g17(c.ly), g17(0.0))?;
        writeln!(out, "{} {} {}", g17(-0.5), g17(0.5), g17(0.0))?;
    } else {
        writeln!(out, "ITEM: BOX BOUNDS pp {yb} pp")?;
        writeln!(out, "{} {}", g17(0.0), g17(c.lx))?;
        writeln!(out, "{} {}", g17(0.0), g17(c.ly))?;
        writeln!(out, "{} {}", g17(-0.5), g17(0.5))?;
    }
    writeln!(out, "ITEM: ATOMS {COLUMNS}")?;
    let as_held =
        || (sys.pos.iter().zip(&sys.vel).zip(&sys.image)).map(|((x, v), im)| (*x, *v, *im));
    let states: Box<dyn Iterator<Item = (Vec2, Vec2, [i32; 2])>> = match wrap {
        Some(cell) => Box::new(sys.wrapped_states_in(cell)),
        None => Box::new(as_held()),
    };
    // Each line made in one buffer (the numbers appended, not formatted into strings of
    // their own), then written.
    let mut line = String::with_capacity(200);
    for (i, (x, v, image)) in states.enumerate() {
        line.clear();
        super::push_int(&mut line, i + 1);
        line.push(' ');
        super::push_int(&mut line, sys.kind[i] as usize + 1);
        for (k, value) in [sys.radius[i], sys.mass[i], x.x, x.y, 0.0, v.x, v.y, 0.0]
            .into_iter()
            .enumerate()
        {
            line.push(' ');
            match k {
                // The z columns, written as the integer 0.
                4 | 7 => line.push('0'),
                _ => super::push_g17(&mut line, value),
            }
        }
        line.push(' ');
        super::push_int(&mut line, image[0]);
        line.push(' ');
        super::push_int(&mut line, image[1]);
        line.push('\n');
        out.write_all(line.as_bytes())?;
    }
    Ok(())
}

/// One frame read from a dump: the cell and per-atom columns, sorted by id.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    pub timestep: u64,
    pub cell: Cell,
    pub id: Vec<u64>,
    pub kind: Vec<usize>,
    pub pos: Vec<Vec2>,
    pub vel: Option<Vec<Vec2>>,
    pub radius: Option<Vec<f64>>,
    pub mass: Option<Vec<f64>>,
    pub image: Option<Vec<[i32; 2]>>,
}

/// Read every frame of a LAMMPS text dump.
pub fn read_frames(path: &Path) -> Result<Vec<Frame>> {
    let mut frames = vec![];
    for_each_frame(path, |f, _| {
        frames.push(f);
        Ok(())
    })?;
    Ok(frames)
}

/// The columns a reader of a dump needs besides `id`, `type`, `x` and `y`.
#[derive(Debug, Clone, Copy, Default)]
pub struct Needs {
    pub radius: bool,
    pub velocity: bool,
}

/// Check every frame of a dump ([`check_frame`]) before it is read through chemfiles (which
/// trusts its input: an atom id of 999999999 makes it allocate that many atoms, a non-UTF-8
/// byte makes it panic); returns the number of frames.
pub fn check(path: &Path, needs: Needs) -> Result<usize> {
    let mut frames = 0;
    for_each_frame(path, |f, line| {
        frames += 1;
        check_frame(&f, needs).map_err(|e| {
            Error::parse(
                path,
                line,
                format!("frame {} (timestep {}): {e}", frames, f.timestep),
            )
        })
    })?;
    Ok(frames)
}

/// Whether a frame is a state lanes can use: the box's sides positive and finite and its tilt
/// within its width; ids 1..N, each once; types from 1 to [`crate::system::MAX_SPECIES`];
/// positions and velocities finite, positions within 1000 box lengths of the box; radii and
/// masses (when given) positive and finite, radii below half the box's shorter side; the
/// columns `needs` names present.
pub fn check_frame(f: &Frame, needs: Needs) -> std::result::Result<(), String> {
    let c = &f.cell;
    if !(c.lx.is_finite() && c.lx > 0.0 && c.ly.is_finite() && c.ly > 0.0) {
        return Err(format!(
            "box sides {} x {} (must be positive and finite)",
            c.lx, c.ly
        ));
    }
    if !(c.tilt.is_finite() && c.tilt.abs() <= c.lx) {
        return Err(format!(
            "tilt xy = {} (must be finite, at most the box width {})",
            c.tilt, c.lx
        ));
    }
    if needs.radius && f.radius.is_none() {
        return Err("no `radius` column (lanes needs the disks' radii)".into());
    }
    if needs.velocity && f.vel.is_none() {
        return Err("no `vx vy` columns (a state to continue needs velocities)".into());
    }
    let n = f.id.len();
    for (k, &id) in f.id.iter().enumerate() {
        // Sorted by id: 1..N each once is id k + 1 at k.
        if id != k as u64 + 1 {
            return Err(format!(
                "atom ids must be 1..{n}, each once; found {id} (or a repeat) at rank {}",
                k + 1
            ));
        }
    }
    let reach = 1000.0 * c.lx.max(c.ly);
    for i in 0..n {
        let id = f.id[i];
        if f.kind[i] >= crate::system::MAX_SPECIES {
            return Err(format!(
                "atom {id} has type {} (at most {})",
                f.kind[i] + 1,
                crate::system::MAX_SPECIES
            ));
        }
        let p = f.pos[i];
        if !(p.x.is_finite() && p.y.is_finite() && p.x.abs() <= reach && p.y.abs() <= reach) {
            return Err(format!(
                "atom {id} at ({}, {}) (must be finite, within 1000 box lengths)",
                p.x, p.y
            ));
        }
        if let Some(v) = f.vel.as_ref().map(|v| v[i])
            && !(v.x.is_finite() && v.y.is_finite())
        {
            return Err(format!(
                "atom {id} has velocity ({}, {}) (must be finite)",
                v.x, v.y
            ));
        }
        if let Some(r) = f.radius.as_ref().map(|r| r[i])
            && !(r.is_finite() && r > 0.0 && r < 0.5 * c.lx.min(c.ly))
        {
            return Err(format!(
                "atom {id} has radius {r} (must be positive, below half the box's shorter side)"
            ));
        }
        if let Some(m) = f.mass.as_ref().map(|m| m[i])
            && !(m.is_finite() && m > 0.0)
        {
            return Err(format!(
                "atom {id} has mass {m} (must be positive and finite)"
            ));
        }
    }
    Ok(())
}

/// The lines of a dump as a reader of frames: each part of a frame's header, and its atoms.
struct DumpLines<'p> {
    path: &'p Path,
    lines: super::text::Lines<'p, std::io::BufReader<std::fs::File>>,
    /// The number of the last line read.
    last: usize,
}

/// The columns of a frame's `ITEM: ATOMS` line that lanes reads.
struct Columns {
    count: usize,
    names: Vec<String>,
    id: usize,
    kind: usize,
    pos: (usize, usize),
    vel: Option<(usize, usize)>,
    radius: Option<usize>,
    mass: Option<usize>,
    image: Option<(usize, usize)>,
}

/// Per atom: id, type index, position, velocity, radius, mass, image.
type AtomRow = (u64, usize, Vec2, Vec2, f64, f64, [i32; 2]);

impl<'p> DumpLines<'p> {
    /// The next line; at the end of the file None, or an error naming `what` was expected
    /// (unless `what` is empty: the end is allowed there).
    fn next(&mut self, what: &str) -> Result<Option<(usize, String)>> {
        match self.lines.next_line()? {
            Some((n, l)) => {
                self.last = n;
                Ok(Some((n, l)))
            }
            None if what.is_empty() => Ok(None),
            None => Err(Error::parse(
                self.path,
                self.last,
                format!("the file ends where {what} was expected (truncated?)"),
            )),
        }
    }

    /// The next line, which must be there (`what` names it).
    fn expect(&mut self, what: &str) -> Result<(usize, String)> {
        Ok(self.next(what)?.expect("an error at the end"))
    }

    /// The next line, which must start with `item` (`ITEM: ...`): the rest of it.
    fn item(&mut self, item: &str) -> Result<(usize, String)> {
        let (n, l) = self.expect(item)?;
        match l.trim().strip_prefix(item) {
            Some(rest) => Ok((n, rest.to_string())),
            None => Err(Error::parse(
                self.path,
                n,
                format!("expected `{item}`, found `{}`", shown(&l)),
            )),
        }
    }

    /// The timestep and the atom count of the frame after `frames` frames (its lines after
    /// `ITEM: TIMESTEP`).
    fn counts(&mut self, frames: usize) -> Result<(u64, usize)> {
        let (n, ts) = self.expect("the timestep")?;
        let timestep: u64 = ts
            .trim()
            .parse()
            .map_err(|_| Error::parse(self.path, n, format!("bad timestep `{}`", shown(ts))))?;
        let (n, h) = self.expect("ITEM: NUMBER OF ATOMS")?;
        if h.trim() != "ITEM: NUMBER OF ATOMS" {
            return Err(Error::parse(
                self.path,
                n,
                format!("expected `ITEM: NUMBER OF ATOMS`, found `{}`", shown(h)),
            ));
        }
        let (n, na) = self.expect("the number of atoms")?;
        let natoms: usize = na
            .trim()
            .parse()
            .map_err(|_| Error::parse(self.path, n, format!("bad atom count `{}`", shown(na))))?;
        if natoms == 0 {
            return Err(Error::parse(
                self.path,
                n,
                format!(
                    "frame {} (timestep {timestep}) has no atoms (lanes needs at least one disk)",
                    frames + 1
                ),
            ));
        }
        Ok((timestep, natoms))
    }

    /// `ITEM: BOX BOUNDS` and its three lines, as the cell.
    fn cell(&mut self) -> Result<Cell> {
        let (_, rest) = self.item("ITEM: BOX BOUNDS")?;
        let flags: Vec<&str> = rest.split_whitespace().collect();
        let triclinic = flags.first() == Some(&"xy");
        let bflags: Vec<&str> = flags
            .iter()
            .filter(|f| f.len() == 2 && !f.starts_with('x') && !f.starts_with('y'))
            .cloned()
            .collect();
        let y_periodic = bflags.get(1).map(|f| *f == "pp").unwrap_or(true);
        let mut bounds = [[0.0f64; 3]; 3];
        for row in bounds.iter_mut() {
            let (n, l) = self.expect("box bounds")?;
            let vals: Vec<f64> = l
                .split_whitespace()
                .map(|t| t.parse::<f64>())
                .collect::<std::result::Result<_, _>>()
                .map_err(|_| {
                    Error::parse(self.path, n, format!("bad box bounds `{}`", shown(&l)))
                })?;
            let need = if triclinic { 3 } else { 2 };
            if vals.len() < need {
                return Err(Error::parse(
                    self.path,
                    n,
                    format!("box bounds line needs {need} numbers: `{l}`"),
                ));
            }
            row[..vals.len().min(3)].copy_from_slice(&vals[..vals.len().min(3)]);
        }
        let tilt = if triclinic { bounds[0][2] } else { 0.0 };
        let xlo = bounds[0][0] - 0.0f64.min(tilt);
        let xhi = bounds[0][1] - 0.0f64.max(tilt);
        let (ylo, yhi) = (bounds[1][0], bounds[1][1]);
        Ok(Cell {
            lx: xhi - xlo,
            ly: yhi - ylo,
            tilt,
            tilt_rate: 0.0,
            tilt_total: tilt,
            y_periodic,
            triclinic,
        })
    }

    /// `ITEM: ATOMS` and the columns it names.
    fn columns(&mut self) -> Result<Columns> {
        let (n, cols) = self.item("ITEM: ATOMS")?;
        let names: Vec<String> = cols.split_whitespace().map(String::from).collect();
        // A column named twice is ambiguous (and chemfiles frees memory twice on a repeated
        // `id`: found by fuzzing, tests/fuzz/dump/).
        if let Some(twice) =
            (names.iter().enumerate()).find_map(|(k, c)| names[..k].contains(c).then_some(c))
        {
            return Err(Error::parse(
                self.path,
                n,
                format!("dump names the column `{twice}` twice in `ITEM: ATOMS`; each column once"),
            ));
        }
        let col = |name: &str| names.iter().position(|c| c == name);
        let (Some(id), Some(kind)) = (col("id"), col("type")) else {
            return Err(Error::parse(
                self.path,
                n,
                "dump needs `id` and `type` columns",
            ));
        };
        let pos = match (col("x"), col("y"), col("xu"), col("yu")) {
            (Some(x), Some(y), _, _) => (x, y),
            (_, _, Some(x), Some(y)) => (x, y),
            _ => {
                return Err(Error::parse(
                    self.path,
                    n,
                    "dump needs `x y` (or `xu yu`) columns",
                ));
            }
        };
        Ok(Columns {
            count: names.len(),
            id,
            kind,
            pos,
            vel: col("vx").zip(col("vy")),
            radius: col("radius"),
            mass: col("mass"),
            image: col("ix").zip(col("iy")),
            names,
        })
    }

    /// One atom line of a frame with columns `c`.
    fn atom(&mut self, c: &Columns) -> Result<AtomRow> {
        let path = self.path;
        let (n, l) = self.expect("an atom line")?;
        let t: Vec<&str> = l.split_whitespace().collect();
        if t.len() != c.count {
            return Err(Error::parse(
                path,
                n,
                format!(
                    "atom line has {} fields, the header names {}",
                    t.len(),
                    c.count
                ),
            ));
        }
        let f = |k: usize| -> Result<f64> {
            t[k].parse::<f64>().map_err(|_| {
                Error::parse(
                    path,
                    n,
                    format!("bad number `{}` in column `{}`", t[k], c.names[k]),
                )
            })
        };
        let id: u64 = t[c.id]
            .parse()
            .map_err(|_| Error::parse(path, n, format!("bad id `{}`", t[c.id])))?;
        let ty: usize = t[c.kind]
            .parse()
            .map_err(|_| Error::parse(path, n, format!("bad type `{}`", t[c.kind])))?;
        if ty == 0 {
            return Err(Error::parse(path, n, "atom type 0 (types start at 1)"));
        }
        let v = match c.vel {
            Some((a, b)) => Vec2::new(f(a)?, f(b)?),
            None => Vec2::zeros(),
        };
        let r = c.radius.map_or(Ok(f64::NAN), f)?;
        let m = c.mass.map_or(Ok(f64::NAN), f)?;
        let im = match c.image {
            Some((a, b)) => [f(a)? as i32, f(b)? as i32],
            None => [0, 0],
        };
        Ok((id, ty - 1, Vec2::new(f(c.pos.0)?, f(c.pos.1)?), v, r, m, im))
    }
}

/// Read the frames of a LAMMPS text dump one by one, calling `visit` with each and the line
/// its `ITEM: TIMESTEP` is on.
pub fn for_each_frame(
    path: &Path,
    mut visit: impl FnMut(Frame, usize) -> Result<()>,
) -> Result<()> {
    let file = super::text::open(path)?;
    let lines = super::text::Lines::new(path, std::io::BufReader::new(file));
    let mut d = DumpLines {
        path,
        lines,
        last: 0,
    };
    let mut frames = 0usize;
    loop {
        // The end of the file is allowed only between frames.
        let Some((n, head)) = d.next("")? else {
            if frames == 0 {
                return Err(Error::parse(path, d.last, "no frame (an empty dump)"));
            }
            break;
        };
        let frame_line = n;
        if head.trim().is_empty() {
            continue;
        }
        if head.trim() != "ITEM: TIMESTEP" {
            return Err(Error::parse(
                path,
                n,
                if head.starts_with("LAMMPS data file") {
                    "this is a LAMMPS data file, not a dump (`ITEM: TIMESTEP` expected)".to_string()
                } else {
                    format!("expected `ITEM: TIMESTEP`, found `{}`", shown(head))
                },
            ));
        }
        let (timestep, natoms) = d.counts(frames)?;
        let cell = d.cell()?;
        let c = d.columns()?;
        // (Grown as the lines come: the count is the file's claim.)
        let mut rows: Vec<AtomRow> = Vec::with_capacity(natoms.min(1 << 16));
        for _ in 0..natoms {
            rows.push(d.atom(&c)?);
        }
        rows.sort_by_key(|r| r.0);
        frames += 1;
        let column = |present: bool, k: fn(&AtomRow) -> Vec2| {
            present.then(|| rows.iter().map(k).collect::<Vec<_>>())
        };
        let frame = Frame {
            timestep,
            cell,
            id: rows.iter().map(|r| r.0).collect(),
            kind: rows.iter().map(|r| r.1).collect(),
            pos: rows.iter().map(|r| r.2).collect(),
            vel: column(c.vel.is_some(), |r| r.3),
            radius: c.radius.map(|_| rows.iter().map(|r| r.4).collect()),
            mass: c.mass.map(|_| rows.iter().map(|r| r.5).collect()),
            image: c.image.map(|_| rows.iter().map(|r| r.6).collect()),
        };
        visit(frame, frame_line)?;
    }
    Ok(())
}

/// Open a dump with chemfiles, its warnings (one per atom for a missing column) silenced and
/// its errors made one line. Check the dump first ([`check`]): chemfiles trusts its input.
fn open_chemfiles(path: &Path) -> Result<chemfiles::Trajectory> {
    static QUIET: std::sync::Once = std::sync::Once::new();
    QUIET.call_once(|| chemfiles::set_warning_callback(|_| {}));
    chemfiles::Trajectory::open_with_format(path, 'r', "LAMMPS")
        .map_err(|e| chemfiles_error(path, e))
}

/// A chemfiles error as one line naming the file.
fn chemfiles_error(path: &Path, e: chemfiles::Error) -> Error {
    let one_line: Vec<&str> = e
        .message
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect();
    Error::io(path, format!("chemfiles: {}", one_line.join("; ")))
}

/// Number of frames of a LAMMPS dump, as chemfiles counts them.
pub fn frame_count_chemfiles(path: &Path) -> Result<usize> {
    Ok(open_chemfiles(path)?.nsteps())
}

/// A LAMMPS dump opened once with chemfiles, its frames read by index
/// ([`read_frame_chemfiles`] for each): chemfiles finds the frames when it opens a file, by
/// reading all of it, so that reading every frame of a dump through one opening is linear in
/// its size (opened again per frame, `lanes analyze` of 300 frames took 7.6 s, of 75 frames
/// 0.96 s).
pub struct ChemfilesDump {
    path: std::path::PathBuf,
    traj: chemfiles::Trajectory,
    /// The box origin of the first frame, read when a frame first needs it.
    origin: Option<(f64, f64)>,
}

impl ChemfilesDump {
    /// Open a dump (check it first with [`check`]: chemfiles trusts its input).
    pub fn open(path: &Path) -> Result<ChemfilesDump> {
        Ok(ChemfilesDump {
            path: path.to_path_buf(),
            traj: open_chemfiles(path)?,
            origin: None,
        })
    }

    /// The number of frames.
    pub fn len(&mut self) -> usize {
        self.traj.nsteps()
    }

    /// Whether the dump has no frame.
    pub fn is_empty(&mut self) -> bool {
        self.len() == 0
    }

    /// Frame `index`, corrected as [`read_frame_chemfiles`] says.
    pub fn read(&mut self, index: usize) -> Result<Frame> {
        let ChemfilesDump { path, traj, origin } = self;
        let mut frame = chemfiles::Frame::new();
        traj.read_step(index, &mut frame)
            .map_err(|e| chemfiles_error(path, e))?;
        corrected(path, &frame, || match origin {
            Some(o) => Ok(*o),
            None => Ok(*origin.insert(box_origin(path)?)),
        })
    }
}

/// Read frame `index` of a LAMMPS dump through chemfiles, correcting what chemfiles 0.10 gets
/// wrong for a triclinic box: it takes W = xhi_bound - xlo_bound as the cell width, and when the
/// dump has image columns it "unwraps" positions with that W (x + ix*W + iy*xy). The cell is
/// corrected to lx = W - |xy|, and unwrapped positions are mapped back into the cell (the box
/// origin is read from the file's first BOX BOUNDS). chemfiles' number parser is not always
/// correctly rounded: values can be a few ulps off (measured in tests/interop.rs).
pub fn read_frame_chemfiles(path: &Path, index: usize) -> Result<Frame> {
    ChemfilesDump::open(path)?.read(index)
}

/// A frame chemfiles read from `path`, corrected (see [`read_frame_chemfiles`]); `origin` gives
/// the box origin of the file's first frame.
fn corrected(
    path: &Path,
    frame: &chemfiles::Frame,
    origin: impl FnOnce() -> Result<(f64, f64)>,
) -> Result<Frame> {
    let m = frame.cell().matrix();
    // chemfiles' matrix: a = (xhi_bound - xlo_bound, 0, 0), b = (xy, yhi - ylo, 0).
    let tilt = m[0][1];
    let ly = m[1][1];
    let w = m[0][0];
    let lx = w - tilt.abs();
    let n = frame.size();
    let mut pos: Vec<Vec2> = frame
        .positions()
        .iter()
        .map(|p| Vec2::new(p[0], p[1]))
        .collect();
    if let Some(chemfiles::Property::Bool(true)) = frame.get("is_unwrapped") {
        let (xlo, ylo) = origin()?;
        for p in &mut pos {
            let iy = ((p.y - ylo) / ly).floor();
            p.y -= iy * ly;
            let l1 = (p.y - ylo) / ly;
            let xs = p.x - iy * tilt;
            let ix = ((xs - xlo - l1 * tilt) / w).floor();
            p.x = xs - ix * w;
        }
    }
    let vel = frame
        .velocities()
        .map(|v| v.iter().map(|p| Vec2::new(p[0], p[1])).collect());
    let mut kind = Vec::with_capacity(n);
    let mut radius = Vec::with_capacity(n);
    let mut mass = Vec::with_capacity(n);
    let mut id = Vec::with_capacity(n);
    for i in 0..n {
        let atom = frame.atom(i);
        mass.push(atom.mass());
        let ty: usize = atom.atomic_type().parse().map_err(|_| {
            Error::parse(
                path,
                0,
                format!(
                    "atom {} has a non-numeric type `{}`",
                    i + 1,
                    atom.atomic_type()
                ),
            )
        })?;
        kind.push(ty.saturating_sub(1));
        id.push(i as u64 + 1);
        match atom.get("radius") {
            Some(chemfiles::Property::Double(r)) => radius.push(r),
            _ => radius.push(f64::NAN),
        }
    }
    let has_radius = radius.iter().all(|r| r.is_finite());
    // Without a mass column chemfiles gives element masses (0 for numeric types).
    let has_mass = mass.iter().all(|m| m.is_finite() && *m > 0.0);
    Ok(Frame {
        timestep: frame.step() as u64,
        cell: Cell {
            lx,
            ly,
            tilt,
            tilt_rate: 0.0,
            tilt_total: tilt,
            y_periodic: true,
            triclinic: tilt != 0.0,
        },
        id,
        kind,
        pos,
        vel,
        radius: has_radius.then_some(radius),
        mass: has_mass.then_some(mass),
        image: None,
    })
}

/// (xlo, ylo) of the box from the first `ITEM: BOX BOUNDS` of a dump (xlo = xlo_bound - min(0, xy)).
fn box_origin(path: &Path) -> Result<(f64, f64)> {
    let file = super::text::open(path)?;
    let mut lines = super::text::Lines::new(path, std::io::BufReader::new(file));
    let mut n = 0;
    while let Some((_, l)) = lines.next_line()? {
        n += 1;
        if l.starts_with("ITEM: BOX BOUNDS") {
            let mut row = |k: usize| -> Result<Vec<f64>> {
                let l = lines.next_line()?.map(|(_, l)| l).unwrap_or_default();
                l.split_whitespace()
                    .map(|t| t.parse::<f64>())
                    .collect::<std::result::Result<Vec<_>, _>>()
                    .map_err(|_| {
                        Error::parse(path, n + k, format!("bad box bounds `{}`", shown(&l)))
                    })
            };
            let x = row(1)?;
            let y = row(2)?;
            let tilt = x.get(2).copied().unwrap_or(0.0);
            return Ok((x[0] - 0.0f64.min(tilt), y[0]));
        }
    }
    Err(Error::parse(path, n, "no ITEM: BOX BOUNDS"))
}

/// A line of a file as an error message shows it: at most 60 characters.
fn shown(line: impl AsRef<str>) -> String {
    let line = line.as_ref();
    let line = line.trim();
    match line.char_indices().nth(60) {
        Some((i, _)) => format!("{}...", &line[..i]),
        None => line.to_string(),
    }
}
