//! Initial states from files: a LAMMPS data file (atom_style sphere, read here) or one frame
//! of a LAMMPS dump (read through chemfiles, cell corrected), turned into a [`System`] fitted
//! to a run's species table and boundaries ([`Fit`]).

use crate::boundary::{BoundaryKind, Cell};
use crate::error::{Error, Result};
use crate::io::{data, dump};
use crate::params::Tuning;
use crate::system::{Species, System};
use std::path::Path;

/// What a state read from a file is fitted to: the run's species table (type k + 1 is species
/// k), the masses the run fixes per species (else the file's, or r^mass_exponent), its boundary.
#[derive(Debug, Clone, PartialEq)]
pub struct Fit {
    pub species: Vec<Species>,
    pub fixed_mass: Vec<Option<f64>>,
    pub mass_exponent: f64,
    pub boundary: BoundaryKind,
}

/// True when `path` looks like a LAMMPS data file rather than a dump.
pub fn is_data_file(path: &Path) -> Result<bool> {
    if path.extension().is_some_and(|e| e == "data") {
        return Ok(true);
    }
    // The first line that is not blank (bounded, whatever the file).
    let file = crate::io::text::open(path)?;
    let mut lines = crate::io::text::Lines::new(path, std::io::BufReader::new(file));
    while let Some((_, l)) = lines.next_line()? {
        if !l.trim().is_empty() {
            return Ok(!l.trim_start().starts_with("ITEM:"));
        }
    }
    Ok(true)
}

/// A state written by `lanes run`: a checkpoint (`checkpoint.json`, any version) or a state
/// file (`final_state.json`, `last_good_state.json`): the exact state, with its own species
/// table, time, step and Lees-Edwards offset, its disks put in id order.
pub fn read_checkpoint(path: &Path, boundary: BoundaryKind) -> Result<System> {
    let text = crate::io::text::read_file(path, crate::io::text::MAX_JSON)?;
    let mut sys = if crate::checkpoint::is_checkpoint(&text) {
        crate::checkpoint::parse(path, &text)?.system(path)?
    } else {
        let mut sys: System = serde_json::from_str(&text)
            .map_err(|e| Error::parse(path, e.line(), crate::checkpoint::not_json(&e)))?;
        // State files list the particles in id order; older ones carry no ids.
        if sys.id.is_empty() {
            sys.id = (0..sys.pos.len() as u32).collect();
        }
        sys
    };
    sys.check().map_err(|e| Error::parse(path, 1, e))?;
    if sys.is_empty() {
        return Err(Error::parse(
            path,
            1,
            "holds a state of 0 disks; lanes needs at least one",
        ));
    }
    sys.clear_forces(&Tuning::SERIAL);
    sys.put_in_id_order();
    if sys.cell.kind() != boundary {
        return Err(Error::config(
            "system.boundary",
            boundary.name(),
            format!("{} holds a state with other boundaries", path.display()),
        ));
    }
    sys.clear_forces(&Tuning::SERIAL);
    Ok(sys)
}

/// The atoms of a data file or of a dump's last frame, as they are: cell, types, radii,
/// masses (when the file has them), positions, velocities, images.
type Atoms = (
    Cell,
    Vec<usize>,
    Vec<f64>,
    Vec<Option<f64>>,
    Vec<crate::boundary::Vec2>,
    Vec<crate::boundary::Vec2>,
    Vec<[i32; 2]>,
);

/// The atoms of `path`, a data file or a dump (its last frame).
fn read_atoms(path: &Path) -> Result<Atoms> {
    if is_data_file(path)? {
        let d = data::read_data(path)?;
        let m = d.mass.iter().map(|&m| Some(m)).collect::<Vec<_>>();
        return Ok((d.cell, d.kind, d.radius, m, d.pos, d.vel, d.image));
    }
    dump::check(
        path,
        dump::Needs {
            radius: true,
            velocity: true,
        },
    )?;
    let mut frames = dump::ChemfilesDump::open(path)?;
    let n = frames.len();
    if n == 0 {
        return Err(Error::parse(path, 1, "dump holds no frame"));
    }
    let f = frames.read(n - 1)?;
    let radius = f.radius.ok_or_else(|| {
        Error::parse(
            path,
            1,
            "dump has no `radius` column; lanes needs it to know the disks",
        )
    })?;
    let k = f.pos.len();
    let vel = f.vel.unwrap_or_else(|| vec![Default::default(); k]);
    let mass = f
        .mass
        .map(|m| m.into_iter().map(Some).collect())
        .unwrap_or(vec![None; k]);
    Ok((f.cell, f.kind, radius, mass, f.pos, vel, vec![[0, 0]; k]))
}

/// Read a state for `config` from `path` (a `lanes run` checkpoint `.json`, a data file, or the
/// last frame of a dump). Species k
/// is LAMMPS type k+1; its radius comes from the file, its mass from `species.k.mass` when
/// the config sets it, else from the file (a data file's density*4*pi/3*r^3, a dump's `mass`
/// column) or r^mass_exponent.
pub fn initial_state(path: &Path, fit: &Fit) -> Result<System> {
    if path.extension().is_some_and(|e| e == "json") {
        return read_checkpoint(path, fit.boundary);
    }
    let (cell, kind, radius, mass, pos, vel, image) = read_atoms(path)?;
    let ntypes = kind.iter().max().map(|k| k + 1).unwrap_or(0);
    if ntypes > fit.species.len() {
        return Err(Error::config(
            "species",
            fit.species.len(),
            format!(
                "{} has {} atom types; the config must list at least that many species",
                path.display(),
                ntypes
            ),
        ));
    }
    let mut species: Vec<Species> = fit.species.clone();
    for (k, sp) in species.iter_mut().enumerate().take(ntypes) {
        let Some(first) = kind.iter().position(|&t| t == k) else {
            continue;
        };
        sp.radius = radius[first];
        sp.mass = match fit.fixed_mass[k] {
            Some(m) => m,
            None => mass[first].unwrap_or_else(|| radius[first].powf(fit.mass_exponent)),
        };
        if let Some(bad) = (0..kind.len()).find(|&i| kind[i] == k && radius[i] != sp.radius) {
            return Err(Error::parse(
                path,
                1,
                format!(
                    "atoms of type {} have different radii ({} and {}); lanes needs one radius per type",
                    k + 1,
                    sp.radius,
                    radius[bad]
                ),
            ));
        }
    }
    let mut c = Cell::new(fit.boundary, cell.lx, cell.ly);
    if c.triclinic {
        c.tilt = cell.tilt;
    }
    let mut sys = System::new(c, species);
    for i in 0..kind.len() {
        sys.push(kind[i], pos[i], vel[i]);
        if fit.fixed_mass[kind[i]].is_none()
            && let Some(m) = mass[i]
        {
            sys.mass[i] = m;
        }
        sys.image[i] = image[i];
    }
    if sys.is_empty() {
        return Err(Error::parse(
            path,
            1,
            "holds no atom (a state of 0 disks); lanes needs at least one",
        ));
    }
    sys.check().map_err(|e| Error::parse(path, 1, e))?;
    Ok(sys)
}
