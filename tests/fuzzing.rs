//! The fuzz targets' entry points (`lanes::fuzzing`, driven by `fuzz/` with cargo-fuzz) on their
//! seeds, which must be accepted, and on every input the fuzzer found failing
//! (`tests/fuzz/<target>/`), which must now give a one-line error or a valid state: no panic.

use std::path::Path;

/// The files in `dir` (a missing folder fails the test: it would test nothing).
fn inputs(dir: &Path) -> Vec<std::path::PathBuf> {
    let mut v: Vec<_> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .collect();
    v.sort();
    v
}

/// The regression inputs each target has in tests/fuzz/ (a file added there is counted here).
const REGRESSIONS: [(&str, usize); 4] =
    [("config", 1), ("data", 17), ("dump", 13), ("checkpoint", 3)];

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
    for (t, expected) in REGRESSIONS {
        let found = inputs(&Path::new("tests/fuzz").join(t));
        assert_eq!(
            found.len(),
            expected,
            "{t}: regression inputs in tests/fuzz/{t}"
        );
        for input in found {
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
