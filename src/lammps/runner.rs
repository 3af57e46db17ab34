//! Running `lmp` on a deck in a folder, with clear errors: a missing binary names the install
//! command, a failed run quotes its ERROR line and the path of its log.

use crate::error::{Error, Result};
use std::path::{Path, PathBuf};
use std::process::Command;

/// The LAMMPS binary: `$LANES_LMP` or `lmp` on the PATH.
pub fn lmp_binary() -> String {
    std::env::var("LANES_LMP").unwrap_or_else(|_| "lmp".to_string())
}

/// True when `lmp` can be started.
pub fn lmp_available() -> bool {
    Command::new(lmp_binary())
        .arg("-h")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .status()
        .is_ok()
}

/// The message for a missing `lmp`.
pub fn missing_lmp() -> Error {
    Error::Lammps(format!(
        "LAMMPS not found (`{}`): install Debian's package with `apt-get install -y lammps` (or run scripts/setup), or point LANES_LMP at a binary",
        lmp_binary()
    ))
}

/// Run `deck` (file name inside `dir`) with `ranks` MPI ranks (1: plain `lmp`). Returns the log path.
pub fn run_deck(dir: &Path, deck: &str, ranks: usize) -> Result<PathBuf> {
    if !lmp_available() {
        return Err(missing_lmp());
    }
    let log = dir.join("log.lammps");
    let mut cmd = if ranks > 1 {
        let mut c = Command::new("mpirun");
        c.args(["-np", &ranks.to_string(), "--oversubscribe", &lmp_binary()]);
        c.env("OMPI_ALLOW_RUN_AS_ROOT", "1")
            .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1");
        c
    } else {
        Command::new(lmp_binary())
    };
    cmd.current_dir(dir).args([
        "-in",
        deck,
        "-log",
        "log.lammps",
        "-screen",
        "none",
        "-nocite",
    ]);
    let out = cmd
        .output()
        .map_err(|e| Error::Lammps(format!("cannot start {}: {e}", lmp_binary())))?;
    if !out.status.success() {
        let text = std::fs::read_to_string(&log).unwrap_or_default()
            + &String::from_utf8_lossy(&out.stdout)
            + &String::from_utf8_lossy(&out.stderr);
        let line = text
            .lines()
            .find(|l| l.contains("ERROR"))
            .unwrap_or("no ERROR line (see the log)")
            .trim()
            .to_string();
        return Err(Error::Lammps(format!(
            "LAMMPS failed: {line} (log: {})",
            log.display()
        )));
    }
    Ok(log)
}

/// Thermo rows (step, ke, pxy_virial) of a log written with `thermo_style custom step ke c_pv[4]`.
pub fn thermo_rows(log: &Path) -> Result<Vec<(u64, f64, f64)>> {
    let text = std::fs::read_to_string(log).map_err(|e| Error::io(log, e))?;
    let mut rows = vec![];
    let mut inside = false;
    for l in text.lines() {
        let t: Vec<&str> = l.split_whitespace().collect();
        if t.first() == Some(&"Step") {
            inside = true;
            continue;
        }
        if t.first() == Some(&"Loop") {
            inside = false;
            continue;
        }
        if inside
            && t.len() == 3
            && let (Ok(s), Ok(k), Ok(p)) = (t[0].parse(), t[1].parse(), t[2].parse())
        {
            rows.push((s, k, p));
        }
    }
    Ok(rows)
}
