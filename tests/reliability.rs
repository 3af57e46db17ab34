//! Runs that never lose a user's file, refuse bad input in one line and never hang, done as a
//! user does it: real folders with files of the user's own, a real second `lanes` process, real
//! signals, states with absurd values, endless files.

mod common;

use common::cli::{LANES, lanes, ok, one_line_error, wait_for};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

/// The --set overrides of a run of a few seconds (58 disks).
fn small() -> Vec<String> {
    [
        "system.box=[20.0,20.0]",
        "run.strain=5",
        "output.pictures=false",
        "output.checkpoint_every=500",
    ]
    .iter()
    .flat_map(|s| ["--set".to_string(), s.to_string()])
    .collect()
}

fn args(words: &[&str]) -> Vec<String> {
    words.iter().map(|s| s.to_string()).collect()
}

fn run_into(out: &Path, extra: &[&str]) -> Vec<String> {
    let mut a = args(&["run", "--quiet", "-o"]);
    a.push(out.display().to_string());
    a.extend(small());
    a.extend(args(extra));
    a
}

fn write(path: &Path, text: &str) {
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    std::fs::write(path, text).unwrap();
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn status(dir: &Path, manifest: &str) -> String {
    let m: serde_json::Value = serde_json::from_str(&read(&dir.join(manifest))).unwrap();
    m["status"].as_str().unwrap().to_string()
}

/// `lanes sweep --force` removes what that sweep wrote and nothing else: not the base config
/// it was started from (in `configs/`), not a run of the user's own in `runs_2023/`, not a
/// note inside `runs/`.
#[test]
fn sweep_force_removes_exactly_what_the_sweep_wrote() {
    let t = tempfile::tempdir().unwrap();
    let study = t.path().join("study");
    let base = study.join("configs/base.toml");
    write(&base, &read(Path::new("configs/shear_no_bands.toml")));
    let sweep = |vary: &str, force: bool| {
        let mut a = args(&["sweep", "--quiet"]);
        a.push(base.display().to_string());
        a.extend(args(&["--vary", vary, "-o"]));
        a.push(study.display().to_string());
        a.extend(small());
        if force {
            a.push("--force".into());
        }
        a
    };
    ok(&sweep("fluid.viscosity=0.01", false));
    let mine = [
        study.join("runs_2023/myrun/config.toml"),
        study.join("runs_2023/myrun/summary.json"),
        study.join("runs/notes.txt"),
        study.join("configs/other.toml"),
    ];
    for f in &mine {
        write(f, "mine");
    }
    let e = one_line_error(&sweep("fluid.viscosity=0.02", false));
    assert!(
        e.contains("other arguments")
            && e.contains("--force to remove exactly what that sweep wrote")
            && e.contains("sweep.json")
            && e.contains("keeps the 5 file(s) lanes did not write")
            && e.contains("configs/base.toml"),
        "{e}"
    );
    ok(&sweep("fluid.viscosity=0.02", true));
    assert_eq!(
        read(&base),
        read(Path::new("configs/shear_no_bands.toml")),
        "the base config is kept"
    );
    for f in &mine {
        assert_eq!(read(f), "mine", "{} is the user's", f.display());
    }
    let runs: Vec<String> = std::fs::read_dir(study.join("runs"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .collect();
    assert!(
        runs.iter().any(|r| r.contains("0.02")) && !runs.iter().any(|r| r.contains("0.01")),
        "the earlier sweep's run is removed, the new one written: {runs:?}"
    );
    assert_eq!(status(&study, "sweep.json"), "complete");
}

/// `lanes run --force` keeps files lanes did not write, also when they carry lanes' names in
/// sub-folders, and the refusal without it lists what would go and what stays.
#[test]
fn run_force_keeps_foreign_files_and_the_refusal_says_which() {
    let t = tempfile::tempdir().unwrap();
    let out = t.path().join("run");
    ok(&run_into(&out, &[]));
    write(&out.join("notes.txt"), "mine");
    write(&out.join("old/summary.json"), "mine");
    let e = one_line_error(&run_into(&out, &[]));
    assert!(
        e.contains("--force to remove exactly those")
            && e.contains("keeps the 2 file(s) lanes did not write")
            && e.contains("notes.txt"),
        "{e}"
    );
    ok(&run_into(&out, &["--force"]));
    assert_eq!(read(&out.join("notes.txt")), "mine");
    assert_eq!(read(&out.join("old/summary.json")), "mine");
    // A file of a name lanes writes, not written by lanes: never replaced.
    let other = t.path().join("other");
    write(&other.join("config.toml"), "mine");
    let e = one_line_error(&run_into(&other, &["--force"]));
    assert!(
        e.contains("config.toml") && e.contains("never replaces"),
        "{e}"
    );
    assert_eq!(read(&other.join("config.toml")), "mine");
}

/// One writer per folder: a second `lanes run` into a folder being written is refused naming
/// the first's pid, and the first ends with its own config; after a SIGKILL the folder is free.
#[test]
fn a_second_writer_is_refused_and_a_killed_one_leaves_no_lock() {
    let t = tempfile::tempdir().unwrap();
    let out = t.path().join("run");
    let mut first = Command::new(LANES)
        .args(run_into(
            &out,
            &["--set", "system.box=[60.0,60.0]", "--set", "run.strain=100"],
        ))
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_for(|| out.join("run.json").exists(), Duration::from_secs(60));
    for second in [
        run_into(&out, &["--set", "fluid.viscosity=0.02"]),
        run_into(&out, &["--set", "fluid.viscosity=0.02", "--force"]),
        args(&["run", "--resume", &out.display().to_string()]),
    ] {
        let e = one_line_error(&second);
        assert!(
            e.contains("being written by another lanes process")
                && e.contains(&format!("pid {}", first.id())),
            "{e}"
        );
    }
    assert_eq!(status(&out, "run.json"), "running");
    first.kill().unwrap(); // SIGKILL
    first.wait().unwrap();
    // Killed: the manifest still says running (incomplete); the lock went with the process.
    assert_eq!(status(&out, "run.json"), "running");
    ok(&args(&[
        "run",
        "--quiet",
        "--resume",
        &out.display().to_string(),
    ]));
    assert!(read(&out.join("config.toml")).contains("strain = 100"));
    assert_eq!(status(&out, "run.json"), "complete");
}

/// Two runs started into one folder at the same moment: one runs, the other is refused, and
/// the folder holds the config of the one that ran (6 trials).
#[test]
fn two_runs_started_at_once_never_mix() {
    let t = tempfile::tempdir().unwrap();
    for trial in 0..6 {
        let out = t.path().join(format!("run{trial}"));
        let children: Vec<_> = ["0.01", "0.02"]
            .iter()
            .map(|eta| {
                Command::new(LANES)
                    .args(run_into(
                        &out,
                        &["--set", &format!("fluid.viscosity={eta}")],
                    ))
                    .stdout(Stdio::null())
                    .stderr(Stdio::piped())
                    .spawn()
                    .unwrap()
            })
            .collect();
        let outcomes: Vec<_> = children
            .into_iter()
            .map(|c| c.wait_with_output().unwrap())
            .collect();
        let won: Vec<usize> = (0..2).filter(|&k| outcomes[k].status.success()).collect();
        assert_eq!(won.len(), 1, "trial {trial}: exactly one runs");
        let lost = String::from_utf8_lossy(&outcomes[1 - won[0]].stderr).to_string();
        assert!(
            lost.contains("being written by another lanes process")
                || lost.contains("holds the outputs of an earlier lanes run"),
            "trial {trial}: {lost}"
        );
        let eta = ["0.01", "0.02"][won[0]];
        assert!(
            read(&out.join("config.toml")).contains(&format!("viscosity = {eta}")),
            "trial {trial}: the folder holds the other run's config"
        );
    }
}

/// `lanes analyze -o RUN` refuses a run's folder, and with --force still never replaces the
/// run's own files (nothing is written then); the run stays complete and whole.
#[test]
fn analyze_never_replaces_a_runs_files() {
    let t = tempfile::tempdir().unwrap();
    let run = t.path().join("run");
    ok(&run_into(
        &run,
        &[
            "--set",
            "output.pictures=true",
            "--set",
            "output.trajectory_every=500",
        ],
    ));
    let dump = run.join("trajectory.lammpstrj").display().to_string();
    let before: Vec<(PathBuf, Vec<u8>)> = std::fs::read_dir(&run)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| !p.file_name().unwrap().to_string_lossy().starts_with('.'))
        .map(|p| (p.clone(), std::fs::read(&p).unwrap()))
        .collect();
    let into = run.display().to_string();
    let e = one_line_error(&args(&["analyze", &dump, "-o", &into]));
    assert!(e.contains("did not write") && e.contains("--force"), "{e}");
    let e = one_line_error(&args(&["analyze", &dump, "-o", &into, "--force"]));
    assert!(
        e.contains("profiles.csv") && e.contains("never replaces"),
        "{e}"
    );
    for (p, bytes) in &before {
        assert_eq!(&std::fs::read(p).unwrap(), bytes, "{} changed", p.display());
    }
    assert!(!run.join("delta.csv").exists());
    assert_eq!(status(&run, "analyze.json"), "failed");
    let out = ok(&args(&["run", "--resume", &into]));
    assert!(out.contains("complete"), "{out}");
    // Into a folder of its own: written; again, refused unless --force.
    let a = t.path().join("analysis").display().to_string();
    ok(&args(&["analyze", &dump, "-o", &a]));
    let e = one_line_error(&args(&["analyze", &dump, "-o", &a]));
    assert!(e.contains("earlier lanes analyze"), "{e}");
    ok(&args(&["analyze", &dump, "-o", &a, "--force"]));
}

/// A data file whose one velocity is 1e20, 1e30 or 1e300 is refused in one line naming the
/// disk, at once (1e30 and 1e300 made the neighbour build loop forever).
#[test]
fn absurd_speeds_are_refused_naming_the_disk() {
    let t = tempfile::tempdir().unwrap();
    let run = t.path().join("run");
    ok(&run_into(&run, &[]));
    let data = read(&run.join("final_state.data"));
    let (head, atoms) = data.split_once("Velocities").unwrap();
    let mut lines: Vec<String> = atoms.lines().map(String::from).collect();
    let k = lines.iter().position(|l| l.starts_with("7 ")).unwrap();
    for v in ["1e20", "1e30", "1e300", "-1e300"] {
        let mut f: Vec<&str> = lines[k].split_whitespace().collect();
        f[1] = v;
        let line = f.join(" ");
        let mut l2 = lines.clone();
        l2[k] = line;
        let path = t.path().join(format!("fast_{v}.data"));
        write(&path, &format!("{head}Velocities{}\n", l2.join("\n")));
        let mut a = run_into(&t.path().join(format!("out_{v}")), &[]);
        a.extend(args(&["--initial", &path.display().to_string()]));
        let e = one_line_error(&a);
        assert!(
            e.contains("integrator.dt") && e.contains("id 7"),
            "{v}: {e}"
        );
    }
    lines.truncate(0);
}

/// Endless or enormous inputs are refused in one line, without a backtrace: a dump that is
/// /dev/zero, a fluid grid that cannot fit in memory.
#[test]
fn endless_files_and_oversized_grids_are_refused_in_one_line() {
    let e = one_line_error(&args(&["analyze", "/dev/zero"]));
    assert!(e.contains("/dev/zero") && e.contains("longer than"), "{e}");
    let t = tempfile::tempdir().unwrap();
    let mut a = args(&["run", "configs/ns_channel.toml", "-o"]);
    a.push(t.path().join("x").display().to_string());
    a.extend(args(&[
        "--set",
        "fluid.grid_spacing=0.005",
        "--set",
        "fluid.substeps=16",
    ]));
    let o = lanes(&a);
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains("fluid.grid_spacing") && e.contains("GiB"), "{e}");
    assert!(!t.path().join("x").exists(), "nothing written");
}

/// A run that could not end is refused in one line naming its key, before anything is written:
/// a strain of 1e300, a time step of 1e-300 (for the run and for the preparation), more than
/// 1e12 steps.
#[test]
fn runs_that_could_not_end_are_refused() {
    let t = tempfile::tempdir().unwrap();
    for (set, key) in [
        ("run.strain=1e300", "run.strain"),
        ("integrator.dt=1e-300", "run.strain"),
        ("fluid.shear_rate=1e-300", "run.strain"),
        ("run.steps=2000000000000", "run.steps"),
        (
            "preparation.elastic_until=1e300",
            "preparation.elastic_until",
        ),
        ("preparation.dt=1e-300", "preparation.elastic_until"),
    ] {
        let out = t.path().join("x");
        let mut a = args(&["run", "-o"]);
        a.push(out.display().to_string());
        a.extend(args(&["--set", set]));
        let e = one_line_error(&a);
        assert!(e.contains(key) && e.contains("at most 1e12"), "{set}: {e}");
        assert!(!out.exists(), "{set}: nothing written");
    }
}

/// A state of 0 disks is refused in one line (a state file and a data file).
#[test]
fn a_state_of_no_disks_is_refused() {
    let t = tempfile::tempdir().unwrap();
    let run = t.path().join("run");
    ok(&run_into(&run, &[]));
    let mut state: serde_json::Value =
        serde_json::from_str(&read(&run.join("final_state.json"))).unwrap();
    for k in [
        "id", "kind", "radius", "mass", "pos", "vel", "image", "force",
    ] {
        if let Some(v) = state.get_mut(k) {
            *v = serde_json::json!([]);
        }
    }
    let empty = t.path().join("empty.json");
    write(&empty, &state.to_string());
    let data = read(&run.join("final_state.data"));
    let header_end = data.find("Atoms").unwrap();
    let no_atoms = t.path().join("empty.data");
    write(
        &no_atoms,
        &data[..header_end].replacen(&format!("{} atoms", 58), "0 atoms", 1),
    );
    for f in [&empty, &no_atoms] {
        let mut a = run_into(&t.path().join("out"), &[]);
        a.extend(args(&["--initial", &f.display().to_string()]));
        let e = one_line_error(&a);
        assert!(e.contains("0 disks") || e.contains("atom count `0`"), "{e}");
    }
}

/// Temporary names are created without following links: a link put at a temporary name
/// pointing at a file outside is removed, its target untouched.
#[test]
fn temporaries_never_follow_a_symlink() {
    let t = tempfile::tempdir().unwrap();
    let out = t.path().join("run");
    std::fs::create_dir_all(&out).unwrap();
    let precious = t.path().join("precious.txt");
    write(&precious, "keep me");
    for tmp in [
        ".checkpoint.json.partial",
        ".timeseries.csv.partial",
        ".config.toml.partial",
        ".run.json.partial",
    ] {
        std::os::unix::fs::symlink(&precious, out.join(tmp)).unwrap();
    }
    ok(&run_into(&out, &[]));
    assert_eq!(read(&precious), "keep me");
    assert!(out.join("summary.json").exists());
    // The lock file itself as a link: refused, not followed.
    let other = t.path().join("other");
    std::fs::create_dir_all(&other).unwrap();
    std::os::unix::fs::symlink(&precious, other.join(".lanes.lock")).unwrap();
    let e = one_line_error(&run_into(&other, &[]));
    assert!(
        e.contains(".lanes.lock") && e.contains("symbolic link"),
        "{e}"
    );
    assert_eq!(read(&precious), "keep me");
}

/// The folder of an uninterrupted run, for comparison.
fn reference_run(dir: &Path, extra: &[&str]) -> PathBuf {
    let out = dir.join("reference");
    ok(&run_into(&out, extra));
    out
}

/// SIGTERM and SIGINT: the run finishes its step, writes a checkpoint, says where it stopped
/// and how to continue, exits 143 / 130 with its manifest saying stopped; the resumed folder is
/// the uninterrupted run's, byte for byte.
#[test]
fn signals_stop_with_a_checkpoint_and_resume_exactly() {
    let t = tempfile::tempdir().unwrap();
    // About 2 s of production on a 2-core AMD EPYC host (524 disks, 266 667 steps), so that
    // the signals below (0.1-0.9 s into it) land within it.
    let extra = [
        "--set",
        "system.box=[60.0,60.0]",
        "--set",
        "run.strain=400",
        "--set",
        "output.checkpoint_every=0",
    ];
    let reference = reference_run(t.path(), &extra);
    for (k, (signal, code)) in [
        (libc::SIGTERM, 143),
        (libc::SIGINT, 130),
        (libc::SIGTERM, 143),
    ]
    .into_iter()
    .enumerate()
    {
        let out = t.path().join(format!("stopped{k}"));
        let child = Command::new(LANES)
            .args(run_into(&out, &extra))
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // In the production (its time series begun), at a moment that differs per round.
        wait_for(
            || out.join(".timeseries.csv.partial").exists(),
            Duration::from_secs(120),
        );
        std::thread::sleep(Duration::from_millis(100 + 400 * k as u64));
        // SAFETY: a signal to the child this test started.
        unsafe { libc::kill(child.id() as i32, signal) };
        let o = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(code), "{err}");
        assert!(
            err.lines().count() == 1
                && err.contains("at step")
                && err.contains(&format!("lanes run --resume {}", out.display())),
            "{err}"
        );
        assert_eq!(status(&out, "run.json"), "stopped");
        ok(&args(&[
            "run",
            "--quiet",
            "--resume",
            &out.display().to_string(),
        ]));
        common::cli::assert_same_folders(&reference, &out, "stopped and resumed");
    }
}

/// A sweep stopped by SIGTERM: its running run checkpoints, the sweep names the command that
/// continues, exits 143; that command finishes it.
#[test]
fn a_stopped_sweep_says_how_to_continue() {
    let t = tempfile::tempdir().unwrap();
    let dir = t.path().join("sweep");
    let mut a = args(&[
        "sweep",
        "--quiet",
        "--jobs",
        "1",
        "--vary",
        "fluid.viscosity=0.01,0.02",
        "-o",
    ]);
    a.push(dir.display().to_string());
    a.extend(small());
    a.extend(args(&[
        "--set",
        "system.box=[60.0,60.0]",
        "--set",
        "run.strain=50",
    ]));
    let child = Command::new(LANES)
        .args(&a)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_for(
        || {
            std::fs::read_dir(dir.join("runs")).is_ok_and(|mut d| {
                d.any(|e| e.unwrap().path().join(".timeseries.csv.partial").exists())
            })
        },
        Duration::from_secs(120),
    );
    // SAFETY: a signal to the child this test started.
    unsafe { libc::kill(child.id() as i32, libc::SIGTERM) };
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(143), "{err}");
    assert!(
        err.contains("stopped by SIGTERM")
            && err.contains("1 stopped at a checkpoint")
            && err.contains("lanes sweep")
            && err.contains("continues"),
        "{err}"
    );
    assert_eq!(status(&dir, "sweep.json"), "stopped");
    let out = ok(&a);
    assert!(out.contains("2 runs (2 run now)"), "{out}");
    assert_eq!(status(&dir, "sweep.json"), "complete");
}

/// Messages name the path and what is wrong: an output folder that is a dangling link, a
/// truncated checkpoint.
#[test]
fn messages_name_the_path_and_the_trouble() {
    let t = tempfile::tempdir().unwrap();
    let link = t.path().join("link");
    std::os::unix::fs::symlink(t.path().join("nowhere"), &link).unwrap();
    let e = one_line_error(&run_into(&link, &[]));
    assert!(
        e.contains("symbolic link") && e.contains("does not exist"),
        "{e}"
    );
    let run = t.path().join("run");
    ok(&run_into(&run, &[]));
    std::fs::remove_file(run.join("summary.json")).unwrap();
    let cp = run.join("checkpoint.json");
    let text = read(&cp);
    write(&cp, &text[..text.len() / 2]);
    let e = one_line_error(&args(&["run", "--resume", &run.display().to_string()]));
    assert!(
        e.contains("checkpoint.json") && e.contains("truncated"),
        "{e}"
    );
}
