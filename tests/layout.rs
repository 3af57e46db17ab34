//! The repository's layout: no run's outputs are tracked outside `reference/` (a folder a run
//! wrote, committed by mistake at the top level, fails here).

use std::path::Path;

/// Files only a run writes.
const RUN_FILES: [&str; 5] = [
    "run.json",
    "checkpoint.json",
    "summary.json",
    "timeseries.csv",
    "trajectory.lammpstrj",
];

#[test]
fn no_run_output_is_tracked_outside_reference() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = std::process::Command::new("git")
        .args(["ls-files"])
        .current_dir(root)
        .output();
    let listed = match out {
        Ok(o) if o.status.success() => String::from_utf8(o.stdout).unwrap(),
        // Not a git checkout (a source archive): the folders on disk instead.
        _ => {
            let mut v = vec![];
            for e in std::fs::read_dir(root).unwrap() {
                let p = e.unwrap().path();
                if p.is_dir() {
                    for f in std::fs::read_dir(&p).unwrap() {
                        let f = f.unwrap().path();
                        v.push(f.strip_prefix(root).unwrap().display().to_string());
                    }
                }
            }
            v.join("\n")
        }
    };
    let stray: Vec<&str> = listed
        .lines()
        .filter(|f| {
            RUN_FILES
                .iter()
                .any(|r| f.ends_with(&format!("/{r}")) || f == r)
        })
        .filter(|f| !(f.starts_with("reference/") || f.starts_with("tests/")))
        .collect();
    assert!(
        stray.is_empty(),
        "run outputs tracked outside reference/: {stray:?}"
    );
}
