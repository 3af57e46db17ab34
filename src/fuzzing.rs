//! Entry points for the fuzz targets in `fuzz/` (cargo-fuzz) and for the regression inputs they
//! found (`tests/fuzzing.rs`): each reader of lanes fed arbitrary bytes, as a user's file would
//! reach it. A reader may refuse its input, but only with a one-line error; it may accept it
//! only with a state that passes [`System::check`]. Anything else (a panic, a hang, a crash, a
//! message of several lines, a state that breaks its invariants) is a bug: these functions
//! panic on it so that the fuzzer records the input.
//!
//! Each call writes its input to a file in a folder of its own under the system's temporary
//! folder (the readers take paths, as the command line gives them).

use crate::config::Config;
use crate::error::{Error, Result};
use crate::system::System;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// The folder of this process's fuzz inputs.
fn scratch() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let d = std::env::temp_dir().join(format!("lanes-fuzz-{}", std::process::id()));
        std::fs::create_dir_all(&d).expect("a temporary folder for fuzz inputs");
        d
    })
}

/// This thread's folder inside [`scratch`] (tests call the targets on several threads).
fn own() -> PathBuf {
    static NEXT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    thread_local! {
        static K: usize = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    }
    let d = scratch().join(format!("thread{}", K.with(|k| *k)));
    std::fs::create_dir_all(&d).expect("a temporary folder for fuzz inputs");
    d
}

/// `bytes` written to this thread's scratch file `name`.
fn input(name: &str, bytes: &[u8]) -> PathBuf {
    let path = own().join(name);
    std::fs::write(&path, bytes).expect("the fuzz input written");
    path
}

/// An error must be one line.
fn one_line<T>(what: &str, r: Result<T>) -> Result<T> {
    if let Err(e) = &r {
        let text = e.to_string();
        assert!(
            !text.trim_end().contains('\n'),
            "{what}: an error of {} lines:\n{text}",
            text.lines().count()
        );
    }
    r
}

/// A state a reader accepted must pass the state's own checks.
fn valid(what: &str, sys: &System) {
    if let Err(e) = sys.check() {
        panic!("{what}: accepted a state that fails its check: {e}");
    }
    assert!(!sys.is_empty(), "{what}: accepted a state without disks");
}

/// The config lanes runs when nothing is given, with `overrides` (`--set` syntax).
fn default_config(overrides: &[&str]) -> Config {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Config::load(None, &o).expect("the default config with the fuzzing overrides")
}

/// How the default config reads a state file (made once: the targets call it per input).
fn default_fit() -> &'static crate::initial::Fit {
    static FIT: OnceLock<crate::initial::Fit> = OnceLock::new();
    FIT.get_or_init(|| crate::recipe::fit(&default_config(&[])))
}

/// A TOML config: refused in one line, or accepted, and then the TOML lanes writes of it
/// (`config.toml` of a run) reads back as the same config.
pub fn config(text: &str) -> Result<()> {
    let c = one_line("config", Config::from_toml_str(text, "fuzz.toml", &[]))?;
    let again = Config::from_toml_str(&c.to_toml(), "config.toml", &[])
        .unwrap_or_else(|e| panic!("the written config does not read back: {e}"));
    assert_eq!(c, again, "the written config reads back different");
    Ok(())
}

/// A LAMMPS data file as `--initial`.
pub fn data(bytes: &[u8]) -> Result<()> {
    let path = input("input.data", bytes);
    let fit = default_fit();
    let sys = one_line("data", crate::initial::initial_state(&path, fit))?;
    valid("data", &sys);
    Ok(())
}

/// A LAMMPS dump, as `--initial` (its last frame) and as `lanes analyze` reads it.
pub fn dump(bytes: &[u8]) -> Result<()> {
    let path = input("input.lammpstrj", bytes);
    let fit = default_fit();
    let initial = one_line("dump", crate::initial::initial_state(&path, fit));
    if let Ok(sys) = &initial {
        valid("dump", sys);
    }
    let report = one_line("dump", crate::analysis::analyze_dump(&path));
    initial.and(report.map(|_| ()))
}

/// The settings of the small run whose checkpoint the checkpoint target varies.
const TEMPLATE: &[&str] = &[
    "system.box=[16.0,16.0]",
    "preparation.damped_until=2.0",
    "preparation.elastic_until=4.0",
    "run.steps=40",
    "output.sample_every=10",
    "output.trajectory_every=10",
    "output.checkpoint_every=20",
    "output.pictures=false",
];

/// The folder of a finished small run (made once per process).
fn template() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = scratch().join("template");
        let opts = crate::run::RunOptions {
            out_dir: dir.clone(),
            progress: false,
            replace: true,
        };
        crate::run::execute(&default_config(TEMPLATE), crate::run::Start::Prepare, &opts)
            .expect("the template run");
        dir
    })
}

/// The body of the template run's checkpoint: the seed of the checkpoint target.
pub fn checkpoint_seed() -> String {
    let text = std::fs::read_to_string(template().join("checkpoint.json")).expect("checkpoint");
    let parts: std::collections::HashMap<String, Box<serde_json::value::RawValue>> =
        serde_json::from_str(&text).expect("checkpoint JSON");
    parts["body"].get().to_string()
}

/// A checkpoint's body (sealed with its correct CRC-32, so that the fuzzer reaches past the
/// checksum) resumed with `lanes run --resume` in a copy of the template run's folder: refused in
/// one line, or the run finished with its summary.
pub fn checkpoint(bytes: &[u8]) -> Result<()> {
    let Ok(body) = String::from_utf8(bytes.to_vec()) else {
        return Ok(());
    };
    let Ok(sealed) = crate::checkpoint::seal(body) else {
        return Ok(());
    };
    let dir = own().join("resume");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
    for entry in std::fs::read_dir(template()).map_err(|e| Error::io(template(), e))? {
        let from = entry.map_err(|e| Error::io(template(), e))?.path();
        let name = from.file_name().unwrap_or_default();
        if name != "summary.json" && name != "checkpoint.json" {
            std::fs::copy(&from, dir.join(name)).map_err(|e| Error::io(&from, e))?;
        }
    }
    // The copy is a run killed after its checkpoint: its manifest says running.
    let manifest = dir.join(crate::run::KIND.manifest);
    let text = std::fs::read_to_string(&manifest).map_err(|e| Error::io(&manifest, e))?;
    let mut m: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| Error::io(&manifest, e))?;
    m["status"] = "running".into();
    std::fs::write(&manifest, m.to_string()).map_err(|e| Error::io(&manifest, e))?;
    std::fs::write(dir.join("checkpoint.json"), sealed).map_err(|e| Error::io(&dir, e))?;
    let done = one_line("checkpoint", crate::run::resume(&dir, false))?;
    assert!(
        done.is_some(),
        "a folder without summary.json resumed as finished"
    );
    assert!(
        dir.join("summary.json").exists(),
        "a resumed run ended without its summary"
    );
    Ok(())
}

/// Seed inputs for the four targets in `dir/<target>/`: the project's configs, and the data
/// file, dump and checkpoint body of the template run.
pub fn write_seeds(dir: &Path, configs: &Path) -> Result<()> {
    let put = |target: &str, name: &str, bytes: &[u8]| -> Result<()> {
        let d = dir.join(target);
        std::fs::create_dir_all(&d).map_err(|e| Error::io(&d, e))?;
        std::fs::write(d.join(name), bytes).map_err(|e| Error::io(d.join(name), e))
    };
    for entry in std::fs::read_dir(configs).map_err(|e| Error::io(configs, e))? {
        let p = entry.map_err(|e| Error::io(configs, e))?.path();
        if p.extension().is_some_and(|e| e == "toml") {
            let text = std::fs::read(&p).map_err(|e| Error::io(&p, e))?;
            put(
                "config",
                &p.file_name().unwrap_or_default().to_string_lossy(),
                &text,
            )?;
        }
    }
    put(
        "config",
        "default.toml",
        default_config(&[]).to_toml().as_bytes(),
    )?;
    let t = template();
    for (target, file) in [
        ("data", "final_state.data"),
        ("data", "checkpoint.data"),
        ("dump", "trajectory.lammpstrj"),
    ] {
        let bytes = std::fs::read(t.join(file)).map_err(|e| Error::io(t.join(file), e))?;
        put(target, file, &bytes)?;
    }
    put("checkpoint", "body.json", checkpoint_seed().as_bytes())
}
