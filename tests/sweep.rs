//! `lanes sweep` as a user runs it: the table of a sweep run twice, run with another number of
//! jobs, killed with SIGKILL and continued, or planned, run command by command and collected,
//! is the same table (the wall-time column aside); a complete sweep is left as it was; other
//! arguments on its folder are refused.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

mod common;
use common::cli::{LANES, lanes, ok};

/// A small sweep: 2 x 2 points of 2 seeds in a 24 x 24 box, short runs with checkpoints.
fn args(out: &Path, extra: &[&str]) -> Vec<String> {
    let mut a: Vec<String> = [
        "sweep",
        "--quiet",
        "--seeds",
        "2",
        "--vary",
        "fluid.viscosity=0.003,0.03",
        "--vary",
        "contact.restitution=0.7,0.9",
        "--set",
        "system.box=[24.0,24.0]",
        "--set",
        "run.strain=15",
        "--set",
        "output.pictures=false",
        "--set",
        "output.checkpoint_every=1000",
        "-o",
    ]
    .map(String::from)
    .to_vec();
    a.push(out.display().to_string());
    a.extend(extra.iter().map(|s| s.to_string()));
    a
}

/// sweep.csv without its last column (the wall time).
fn untimed(dir: &Path) -> String {
    let text = std::fs::read_to_string(dir.join("sweep.csv")).unwrap();
    text.lines()
        .map(|l| l.rsplit_once(',').unwrap().0.to_string() + "\n")
        .collect()
}

fn tmp() -> tempfile::TempDir {
    tempfile::tempdir().unwrap()
}

#[test]
fn a_sweep_gives_its_table_and_is_left_alone_when_complete() {
    let t = tmp();
    let a = t.path().join("a");
    let out = ok(&args(&a, &["--jobs", "2"]));
    assert!(out.contains("8 runs (8 run now)"), "{out}");
    let table = std::fs::read_to_string(a.join("sweep.csv")).unwrap();
    let lines: Vec<&str> = table.lines().collect();
    assert_eq!(
        lines[0],
        "run,fluid.viscosity,contact.restitution,seed,zeta,zeta_paper,delta_initial,delta_final,delta_inf,wall_seconds"
    );
    assert_eq!(lines.len(), 9);
    assert!(
        lines[1]
            .starts_with("\"fluid.viscosity=0.003,contact.restitution=0.7,seed=1\",0.003,0.7,1,")
    );
    assert!(
        lines[8].starts_with("\"fluid.viscosity=0.03,contact.restitution=0.9,seed=2\",0.03,0.9,2,")
    );
    // The seeds of a point start apart; the points of a seed start alike (the preparation
    // does not depend on the flow's viscosity nor on the production's restitution).
    let field = |l: &str, k: usize| l.rsplit(',').nth(k).unwrap().to_string();
    assert_ne!(field(lines[1], 3), field(lines[2], 3));
    assert_eq!(field(lines[1], 3), field(lines[3], 3));
    let summary = std::fs::read_to_string(a.join("summary.csv")).unwrap();
    assert_eq!(summary.lines().count(), 5);
    assert!(summary.starts_with(
        "fluid.viscosity,contact.restitution,seeds,zeta,zeta_paper,delta_initial_mean,"
    ));
    // Again, the same arguments: nothing runs, the tables stay byte for byte.
    let (sweep_before, summary_before) = (
        std::fs::metadata(a.join("sweep.csv"))
            .unwrap()
            .modified()
            .unwrap(),
        std::fs::read(a.join("summary.csv")).unwrap(),
    );
    let t0 = Instant::now();
    let out = ok(&args(&a, &[]));
    assert!(out.contains("0 run now, tables unchanged"), "{out}");
    assert!(t0.elapsed() < Duration::from_secs(5));
    assert_eq!(std::fs::read_to_string(a.join("sweep.csv")).unwrap(), table);
    assert_eq!(
        std::fs::metadata(a.join("sweep.csv"))
            .unwrap()
            .modified()
            .unwrap(),
        sweep_before
    );
    assert_eq!(
        std::fs::read(a.join("summary.csv")).unwrap(),
        summary_before
    );
    // The same sweep in another folder, one job at a time: the same table.
    let b = t.path().join("b");
    ok(&args(&b, &["--jobs", "1"]));
    assert_eq!(untimed(&a), untimed(&b));
    assert_eq!(
        std::fs::read(a.join("summary.csv")).unwrap(),
        std::fs::read(b.join("summary.csv")).unwrap()
    );
    // A missing run is run again, alone.
    std::fs::remove_dir_all(b.join("runs/fluid.viscosity=0.03,contact.restitution=0.7,seed=2"))
        .unwrap();
    let out = ok(&args(&b, &[]));
    assert!(out.contains("8 runs (1 run now)"), "{out}");
    assert_eq!(untimed(&a), untimed(&b));
    // Other arguments on the folder: refused, nothing touched.
    let mut other = args(&b, &[]);
    other[3] = "3".into();
    let o = lanes(&other);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("--seeds 2") && err.lines().count() == 1,
        "{err}"
    );
    assert_eq!(untimed(&a), untimed(&b));
    // ... unless forced.
    let out = ok(&[other, vec!["--force".into()]].concat());
    assert!(out.contains("12 runs (12 run now)"), "{out}");
}

/// SIGKILL a sweep at random moments, then run it again until it finishes: the same table and
/// the same run folders as an uninterrupted sweep's.
#[test]
fn a_killed_sweep_continues_to_the_uninterrupted_table() {
    let t = tmp();
    let full = t.path().join("full");
    let t0 = Instant::now();
    ok(&args(&full, &[]));
    let full_time = t0.elapsed();
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut total = 0;
    for round in 0..4 {
        let cut = t.path().join(format!("cut{round}"));
        let mut kills = 0;
        loop {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let after = full_time.mul_f64((state % 1000) as f64 / 1000.0 * 0.8);
            let mut child = Command::new(LANES)
                .args(args(&cut, &[]))
                .stdout(Stdio::null())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap();
            let start = Instant::now();
            let mut finished = false;
            while start.elapsed() < after {
                if let Some(s) = child.try_wait().unwrap() {
                    assert!(s.success(), "round {round}: the sweep failed");
                    finished = true;
                    break;
                }
                std::thread::sleep(Duration::from_millis(2));
            }
            if finished || child.try_wait().unwrap().is_some_and(|s| s.success()) {
                break;
            }
            child.kill().unwrap();
            child.wait().unwrap();
            kills += 1;
            assert!(kills < 100, "no sweep finished after 100 kills");
        }
        if !cut.join("sweep.csv").exists() {
            ok(&args(&cut, &[]));
        }
        assert_eq!(
            untimed(&full),
            untimed(&cut),
            "round {round}, {kills} kills"
        );
        for run in std::fs::read_dir(full.join("runs")).unwrap() {
            let name = run.unwrap().file_name();
            for f in [
                "timeseries.csv",
                "final_state.json",
                "profiles.csv",
                "trajectory.lammpstrj",
            ] {
                let (x, y) = (
                    full.join("runs").join(&name).join(f),
                    cut.join("runs").join(&name).join(f),
                );
                assert!(
                    std::fs::read(&x).unwrap() == std::fs::read(&y).unwrap(),
                    "round {round}: {} differs",
                    y.display()
                );
            }
        }
        eprintln!("round {round}: {kills} kills");
        total += kills;
    }
    assert!(total > 0, "no kill landed before a sweep ended");
}

/// --plan writes one lanes run command per run; run by a shell, then --collect: the local
/// sweep's table. Collecting before the runs are done is refused, naming what is missing.
#[test]
fn a_planned_sweep_collects_to_the_local_table() {
    let t = tmp();
    let local = t.path().join("local");
    ok(&args(&local, &[]));
    let planned = t.path().join("planned");
    let plan = ok(&args(&planned, &["--plan"]));
    let lines: Vec<&str> = plan.lines().collect();
    assert_eq!(lines.len(), 8);
    assert!(
        lines
            .iter()
            .all(|l| l.contains(" run ") && l.contains(" -o ")),
        "{plan}"
    );
    assert_eq!(
        std::fs::read_to_string(planned.join("plan.txt")).unwrap(),
        plan
    );
    let o = lanes(&args(&planned, &["--collect"]));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("8 of 8 runs are not finished"),
        "{err}"
    );
    // Half the commands, then the plan again: only the other half is left.
    for l in &lines[..4] {
        let s = Command::new("sh").arg("-c").arg(l).status().unwrap();
        assert!(s.success(), "{l}");
    }
    let rest = ok(&args(&planned, &["--plan"]));
    assert_eq!(rest.lines().collect::<Vec<_>>(), lines[4..]);
    for l in rest.lines() {
        assert!(
            Command::new("sh")
                .arg("-c")
                .arg(l)
                .status()
                .unwrap()
                .success(),
            "{l}"
        );
    }
    ok(&args(&planned, &["--collect"]));
    assert_eq!(untimed(&local), untimed(&planned));
    assert_eq!(
        std::fs::read(local.join("summary.csv")).unwrap(),
        std::fs::read(planned.join("summary.csv")).unwrap()
    );
}

#[test]
fn bad_sweep_arguments_are_one_line_errors() {
    let t = tmp();
    let out: PathBuf = t.path().join("x");
    for (extra, expect) in [
        (vec!["--vary", "fluid.viscosity"], "--vary"),
        (vec!["--vary", "fluid.viscosity=0.01,-2"], "fluid.viscosity"),
        (vec!["--vary", "fluid.nonsense=1,2"], "nonsense"),
        (vec!["--vary", "seed=1,2"], "--seeds"),
        (vec!["--vary", "integrator.dt=0.15,9"], "integrator.dt"),
    ] {
        let mut a: Vec<String> = vec!["sweep".into(), "-o".into(), out.display().to_string()];
        a.extend(extra.iter().map(|s| s.to_string()));
        let o = lanes(&a);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{a:?}");
        assert!(
            err.contains(expect) && err.lines().count() == 1,
            "{a:?}: {err}"
        );
        assert!(!out.join("runs").exists(), "{a:?} ran something");
    }
}

/// A sweep killed while it wrote its manifest left only the temporary: the next call starts it.
/// A damaged manifest is refused in one line, also with --force (which removes only what a
/// manifest lists).
#[test]
fn a_half_written_or_damaged_manifest() {
    let t = tmp();
    let dir = t.path().join("s");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join(".sweep.json.partial"), "{\"format\": \"lanes sw").unwrap();
    let small = |extra: &[&str]| -> Vec<String> {
        let mut a: Vec<String> = ["sweep", "--quiet", "--set", "system.box=[20.0,20.0]"]
            .map(String::from)
            .to_vec();
        a.extend(
            [
                "--set",
                "run.strain=5",
                "--set",
                "output.pictures=false",
                "-o",
            ]
            .map(String::from),
        );
        a.push(dir.display().to_string());
        a.extend(extra.iter().map(|s| s.to_string()));
        a
    };
    let out = ok(&small(&[]));
    assert!(out.contains("1 runs (1 run now)"), "{out}");
    assert!(!dir.join(".sweep.json.partial").exists());
    std::fs::write(dir.join("sweep.json"), "not json").unwrap();
    let o = lanes(&small(&[]));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success()
            && err.contains("not a lanes sweep manifest")
            && err.lines().count() == 1,
        "{err}"
    );
    // --force cannot tell the damaged sweep's files from others': it removes none.
    let o = lanes(&small(&["--force"]));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("removes none") && err.lines().count() == 1,
        "{err}"
    );
    // Its files removed by hand, the sweep starts again and takes up its finished run.
    for f in ["sweep.json", "sweep.csv", "summary.csv"] {
        std::fs::remove_file(dir.join(f)).unwrap();
    }
    let out = ok(&small(&[]));
    assert!(out.contains("1 runs (0 run now)"), "{out}");
}
