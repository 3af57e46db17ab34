//! LAMMPS data files in `atom_style sphere` (Atoms: id type diameter density x y z ix iy iz;
//! Velocities: id vx vy vz wx wy wz), written with 17 significant digits and read back here:
//! chemfiles 0.10 skips the diameter and density columns of sphere-style files.

use super::{g17, push_g17, push_int};
use crate::boundary::{Cell, Vec2};
use crate::error::{Error, Result};
use crate::system::System;
use std::fmt::Write as _;
use std::path::Path;

/// 4*pi/3 as LAMMPS computes it at run time (`4.0*MY_PI/3.0`).
pub const FOUR_PI_OVER_3: f64 = 4.0 * std::f64::consts::PI / 3.0;

/// The mass LAMMPS's read_data assigns to a sphere: density * (4 pi/3 r^3), in its operation order.
pub fn lammps_sphere_mass(radius: f64, density: f64) -> f64 {
    density * (FOUR_PI_OVER_3 * radius * radius * radius)
}

/// The density that makes LAMMPS's sphere mass equal `mass` (up to rounding; decks set masses exactly).
pub fn density_for_mass(radius: f64, mass: f64) -> f64 {
    mass / (FOUR_PI_OVER_3 * radius * radius * radius)
}

/// The data file text of `sys`.
pub fn to_data_string(sys: &System) -> String {
    let sys = &*sys.by_id();
    let c = &sys.cell;
    let mut s = String::new();
    let _ = writeln!(s, "LAMMPS data file written by lanes (atom_style sphere)\n");
    let _ = writeln!(s, "{} atoms", sys.len());
    let _ = writeln!(s, "{} atom types\n", sys.species.len());
    let _ = writeln!(s, "{} {} xlo xhi", g17(0.0), g17(c.lx));
    let _ = writeln!(s, "{} {} ylo yhi", g17(0.0), g17(c.ly));
    let _ = writeln!(s, "{} {} zlo zhi", g17(-0.5), g17(0.5));
    if c.triclinic {
        let _ = writeln!(s, "{} {} {} xy xz yz", g17(c.tilt), g17(0.0), g17(0.0));
    }
    let _ = writeln!(s, "\nAtoms # sphere\n");
    let wrapped: Vec<_> = sys.wrapped_states().collect();
    // The lines' numbers appended to the text (not formatted into strings of their own):
    // "id type diameter density x y 0 ix iy 0", then "id vx vy 0 0 0 0".
    for (i, (x, _, image)) in wrapped.iter().enumerate() {
        let r = sys.radius[i];
        push_int(&mut s, i + 1);
        s.push(' ');
        push_int(&mut s, sys.kind[i] as usize + 1);
        for value in [2.0 * r, density_for_mass(r, sys.mass[i]), x.x, x.y] {
            s.push(' ');
            push_g17(&mut s, value);
        }
        s.push_str(" 0 ");
        push_int(&mut s, image[0]);
        s.push(' ');
        push_int(&mut s, image[1]);
        s.push_str(" 0\n");
    }
    let _ = writeln!(s, "\nVelocities\n");
    for (i, (_, v, _)) in wrapped.iter().enumerate() {
        push_int(&mut s, i + 1);
        for value in [v.x, v.y] {
            s.push(' ');
            push_g17(&mut s, value);
        }
        s.push_str(" 0 0 0 0\n");
    }
    s
}

/// Contents of a sphere-style data file.
#[derive(Debug, Clone, PartialEq)]
pub struct DataFile {
    pub cell: Cell,
    pub n_types: usize,
    /// Per atom, sorted by id: type (0-based), radius, LAMMPS mass, position, image, velocity.
    pub kind: Vec<usize>,
    pub radius: Vec<f64>,
    pub mass: Vec<f64>,
    pub pos: Vec<Vec2>,
    pub image: Vec<[i32; 2]>,
    pub vel: Vec<Vec2>,
}

/// A data file's header: atom and type counts, box sides and tilt.
struct Header {
    natoms: usize,
    ntypes: usize,
    lx: f64,
    ly: f64,
    tilt: f64,
    triclinic: bool,
}

/// Per atom of the Atoms section: type index, radius, mass, position, image.
type Row = (usize, f64, f64, Vec2, [i32; 2]);

/// A number of a data file's line `ln`.
fn number(path: &Path, tok: &str, ln: usize) -> Result<f64> {
    tok.parse::<f64>()
        .map_err(|_| Error::parse(path, ln, format!("bad number `{tok}`")))
}

/// The header of `lines` (the first a title), and the index of the first section's line.
fn read_header(path: &Path, lines: &[&str]) -> Result<(Header, usize)> {
    let num = |tok: &str, ln: usize| number(path, tok, ln);
    let (mut natoms, mut ntypes) = (None, None);
    let (mut lx, mut ly, mut tilt, mut triclinic) = (None, None, 0.0, false);
    let mut i = 1; // first line is a title
    while i < lines.len() {
        let l = lines[i].split('#').next().unwrap_or("").trim();
        let ln = i + 1;
        if l.is_empty() {
            i += 1;
            continue;
        }
        let t: Vec<&str> = l.split_whitespace().collect();
        let count = |what: &str, max: usize| -> Result<usize> {
            match t[0].parse::<usize>() {
                Ok(n) if n >= 1 && n <= max => Ok(n),
                _ => Err(Error::parse(
                    path,
                    ln,
                    format!("{what} `{}` (must be a whole number from 1 to {max})", t[0]),
                )),
            }
        };
        if t.len() >= 2 && t[1] == "atoms" {
            // Each atom needs a line of its own in the file.
            natoms = Some(count("atom count", lines.len())?);
        } else if t.len() >= 3 && t[1] == "atom" && t[2] == "types" {
            ntypes = Some(count("atom type count", crate::system::MAX_SPECIES)?);
        } else if t.len() >= 4 && t[2] == "xlo" {
            lx = Some(num(t[1], ln)? - num(t[0], ln)?);
        } else if t.len() >= 4 && t[2] == "ylo" {
            ly = Some(num(t[1], ln)? - num(t[0], ln)?);
        } else if t.len() >= 4 && t[2] == "zlo" {
        } else if t.len() >= 6 && t[3] == "xy" {
            tilt = num(t[0], ln)?;
            triclinic = true;
        } else if t[0].chars().next().is_some_and(|c| c.is_ascii_alphabetic()) {
            break; // first section
        } else if t.len() >= 2
            && (t[1] == "bonds" || t[1] == "angles" || t[1] == "dihedrals" || t[1] == "impropers")
        {
        } else {
            return Err(Error::parse(path, ln, format!("unknown header line `{l}`")));
        }
        i += 1;
    }
    let natoms = natoms.ok_or_else(|| Error::parse(path, 1, "no `N atoms` line in the header"))?;
    let ntypes =
        ntypes.ok_or_else(|| Error::parse(path, 1, "no `N atom types` line in the header"))?;
    let (Some(lx), Some(ly)) = (lx, ly) else {
        return Err(Error::parse(
            path,
            1,
            "header needs `xlo xhi` and `ylo yhi` lines",
        ));
    };
    let header = Header {
        natoms,
        ntypes,
        lx,
        ly,
        tilt,
        triclinic,
    };
    Ok((header, i))
}

/// An atom id of line `ln` (1..=natoms), as an index.
fn atom_index(path: &Path, tok: &str, ln: usize, natoms: usize) -> Result<usize> {
    let id = number(path, tok, ln)? as usize;
    if id == 0 || id > natoms {
        return Err(Error::parse(
            path,
            ln,
            format!("atom id {id} outside 1..{natoms}"),
        ));
    }
    Ok(id - 1)
}

/// One line of the Atoms section (its tokens `t`): the atom's index and row.
fn atom_row(path: &Path, t: &[&str], ln: usize, h: &Header) -> Result<(usize, Row)> {
    let num = |tok: &str| number(path, tok, ln);
    if t.len() != 7 && t.len() != 10 {
        return Err(Error::parse(
            path,
            ln,
            format!(
                "Atoms line has {} columns; atom_style sphere has 7 (id type diameter density x y z) or 10 (with ix iy iz)",
                t.len()
            ),
        ));
    }
    let k = atom_index(path, t[0], ln, h.natoms)?;
    let ty = num(t[1])? as usize;
    if ty == 0 || ty > h.ntypes {
        return Err(Error::parse(
            path,
            ln,
            format!("atom type {ty} outside 1..{}", h.ntypes),
        ));
    }
    let r = 0.5 * num(t[2])?;
    let density = num(t[3])?;
    let x = Vec2::new(num(t[4])?, num(t[5])?);
    let im = match t.len() {
        10 => [num(t[7])? as i32, num(t[8])? as i32],
        _ => [0, 0],
    };
    Ok((k, (ty - 1, r, lammps_sphere_mass(r, density), x, im)))
}

/// One line of the Velocities section: the atom's index and velocity.
fn velocity_row(path: &Path, t: &[&str], ln: usize, h: &Header) -> Result<(usize, Vec2)> {
    if t.len() < 4 {
        return Err(Error::parse(
            path,
            ln,
            format!("Velocities line has {} columns, needs at least 4", t.len()),
        ));
    }
    let k = atom_index(path, t[0], ln, h.natoms)?;
    let num = |tok: &str| number(path, tok, ln);
    Ok((k, Vec2::new(num(t[1])?, num(t[2])?)))
}

/// The number of lines of the section `name` at line `ln` (its style comment `style`), or
/// why lanes does not read it.
fn section_lines(
    path: &Path,
    name: &str,
    style: Option<&str>,
    ln: usize,
    h: &Header,
) -> Result<usize> {
    let count = match name {
        "Atoms" | "Velocities" => h.natoms,
        "Masses" => h.ntypes,
        other => {
            return Err(Error::parse(
                path,
                ln,
                format!("unsupported section `{other}` (lanes reads Atoms, Velocities, Masses)"),
            ));
        }
    };
    if name == "Atoms"
        && let Some(st) = style
        && st != "sphere"
    {
        return Err(Error::parse(
            path,
            ln,
            format!("unsupported atom style `{st}`: lanes reads `atom_style sphere` data files"),
        ));
    }
    Ok(count)
}

/// The data file of a header `h` and the atoms' rows and velocities (every atom listed, else
/// an error at line `last`).
fn assemble(
    path: &Path,
    h: &Header,
    rows: Vec<Option<Row>>,
    vels: Vec<Vec2>,
    last: usize,
) -> Result<DataFile> {
    let cell = Cell {
        lx: h.lx,
        ly: h.ly,
        tilt: h.tilt,
        tilt_rate: 0.0,
        tilt_total: 0.0,
        y_periodic: true,
        triclinic: h.triclinic,
    };
    let mut out = DataFile {
        cell,
        n_types: h.ntypes,
        kind: vec![],
        radius: vec![],
        mass: vec![],
        pos: vec![],
        image: vec![],
        vel: vels,
    };
    for (k, r) in rows.into_iter().enumerate() {
        let (ty, rad, m, x, im) = r.ok_or_else(|| {
            Error::parse(
                path,
                last,
                format!("atom id {} is missing from Atoms", k + 1),
            )
        })?;
        out.kind.push(ty);
        out.radius.push(rad);
        out.mass.push(m);
        out.pos.push(x);
        out.image.push(im);
    }
    Ok(out)
}

/// Read a LAMMPS data file with `Atoms # sphere` (the style comment may be absent; 7 or 10
/// columns are then taken as sphere style).
pub fn read_data(path: &Path) -> Result<DataFile> {
    let text = super::text::read_text(path)?;
    let lines: Vec<&str> = text.lines().collect();
    let (h, mut i) = read_header(path, &lines)?;
    let mut rows: Vec<Option<Row>> = vec![None; h.natoms];
    let mut vels: Vec<Vec2> = vec![Vec2::zeros(); h.natoms];
    let mut seen_atoms = false;
    let mut previous: Option<(&str, usize)> = None;
    // Sections.
    while i < lines.len() {
        let full = lines[i];
        let name = full.split('#').next().unwrap_or("").trim();
        let style = full.split_once('#').map(|(_, s)| s.trim());
        let ln = i + 1;
        if name.is_empty() {
            i += 1;
            continue;
        }
        i += 1;
        if let Some((section, n)) =
            previous.filter(|_| name.starts_with(|c: char| c.is_ascii_digit() || c == '-'))
        {
            return Err(Error::parse(
                path,
                ln,
                format!("section `{section}` holds more lines than the header's {n} (`{name}`)"),
            ));
        }
        let count = section_lines(path, name, style, ln, &h)?;
        seen_atoms |= name == "Atoms";
        // Skip blank lines, then read the section's lines.
        let mut got = 0;
        while got < count {
            if i >= lines.len() {
                return Err(Error::parse(
                    path,
                    i,
                    format!("section `{name}` ends after {got} of {count} lines (truncated?)"),
                ));
            }
            let l = lines[i].split('#').next().unwrap_or("").trim();
            let ln = i + 1;
            i += 1;
            if l.is_empty() {
                continue;
            }
            let t: Vec<&str> = l.split_whitespace().collect();
            got += 1;
            previous = Some((name, count));
            match name {
                "Masses" => {}
                "Atoms" => {
                    let (k, row) = atom_row(path, &t, ln, &h)?;
                    if rows[k].is_some() {
                        let id = k + 1;
                        return Err(Error::parse(path, ln, format!("atom id {id} listed twice")));
                    }
                    rows[k] = Some(row);
                }
                _ => {
                    let (k, v) = velocity_row(path, &t, ln, &h)?;
                    vels[k] = v;
                }
            }
        }
    }
    if !seen_atoms {
        return Err(Error::parse(path, lines.len(), "no Atoms section"));
    }
    assemble(path, &h, rows, vels, lines.len())
}
