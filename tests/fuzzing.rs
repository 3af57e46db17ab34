//! The fuzz targets' entry points (`lanes::fuzzing`, driven by `fuzz/` with cargo-fuzz) on their
//! seeds, which must be accepted, and on every input the fuzzer found failing
//! (`tests/fuzz/<target>/`), which must now give a one-line error or a valid state: no panic.

use std::path::Path;

fn inputs(dir: &Path) -> Vec<std::path::PathBuf> {
    let mut v: Vec<_> = std::fs::read_dir(dir)
        .map(|d| d.map(|e| e.unwrap().path()).collect())
        .unwrap_or_default();
    v.sort();
    v
}

fn target(name: &str) -> fn(&[u8]) {
    match name {
        "config" => |b| {
            if let Ok(t) = std::str::from_utf8(b) {
                let _ = lanes::fuzzing::config(t);
            }
        },
        "data" => |b| drop(lanes::fuzzing::data(b)),
        "dump" => |b| drop(lanes::fuzzing::dump(b)),
        "checkpoint" => |b| drop(lanes::fuzzing::checkpoint(b)),
        _ => unreachable!(),
    }
}

/// The seeds are real files lanes wrote: every target accepts them (a harness that refused them
/// would fuzz nothing past its first error).
#[test]
fn every_target_accepts_its_seeds() {
    let dir = tempfile::tempdir().unwrap();
    lanes::fuzzing::write_seeds(dir.path(), Path::new("configs")).unwrap();
    for t in ["config", "data", "dump", "checkpoint"] {
        let seeds = inputs(&dir.path().join(t));
        assert!(!seeds.is_empty(), "{t}: no seeds");
        for s in seeds {
            let bytes = std::fs::read(&s).unwrap();
            let r = match t {
                "config" => lanes::fuzzing::config(std::str::from_utf8(&bytes).unwrap()),
                "data" => lanes::fuzzing::data(&bytes),
                "dump" => lanes::fuzzing::dump(&bytes),
                _ => lanes::fuzzing::checkpoint(&bytes),
            };
            assert!(
                r.is_ok(),
                "{t}: seed {} refused: {}",
                s.display(),
                r.unwrap_err()
            );
        }
    }
}

/// Every input the fuzzers found failing, run again through its target.
#[test]
fn fuzz_regression_inputs_give_errors_not_panics() {
    let mut count = 0;
    for t in ["config", "data", "dump", "checkpoint"] {
        for input in inputs(&Path::new("tests/fuzz").join(t)) {
            let bytes = std::fs::read(&input).unwrap();
            let run = target(t);
            if std::panic::catch_unwind(|| run(&bytes)).is_err() {
                panic!("{t}: {} panicked", input.display());
            }
            count += 1;
        }
    }
    println!("{count} regression inputs");
}
