//! Exact resume: a real `lanes run` process killed with SIGKILL at random moments (also while
//! it writes a checkpoint), then `lanes run --resume` (killed again, until one finishes), gives
//! the folder of the uninterrupted run, every file byte for byte (the timing fields of
//! summary.json aside), for every integrator and kind of flow.

use rand::{RngExt, SeedableRng};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

mod common;
use common::cli::{LANES, assert_same_folders};

/// The small runs: each a list of --set overrides on the default config.
fn cases() -> Vec<(&'static str, Vec<&'static str>)> {
    let common = vec![
        "system.box=[30.0,30.0]",
        "preparation.elastic_until=25.0",
        "run.steps=3000",
        "output.sample_every=10",
        "output.trajectory_every=20",
        "output.checkpoint_every=50",
    ];
    let with = |extra: &[&'static str]| {
        let mut v = common.clone();
        v.extend_from_slice(extra);
        v
    };
    vec![
        ("gear", with(&[])),
        (
            "verlet_sorted",
            with(&["integrator.kind=\"verlet\"", "integrator.sort_every=70"]),
        ),
        (
            "lammps_verlet",
            with(&["integrator.kind=\"lammps_verlet\""]),
        ),
        (
            "poiseuille_hertz",
            with(&[
                "system.boundary=\"walls\"",
                "fluid.flow=\"poiseuille\"",
                "contact.law=\"hertz\"",
            ]),
        ),
        (
            "ns_channel",
            with(&[
                "system.boundary=\"walls\"",
                "system.box=[40.0,20.0]",
                "fluid.flow=\"ns_channel\"",
                "fluid.reynolds=10.0",
            ]),
        ),
        (
            "ns_channel_filtered",
            with(&[
                "system.boundary=\"walls\"",
                "system.box=[40.0,20.0]",
                "fluid.flow=\"ns_channel\"",
                "fluid.reynolds=10.0",
                "fluid.coupling=\"filtered\"",
                "fluid.grid_spacing=2.5",
            ]),
        ),
        (
            "ns_lees_edwards",
            with(&[
                "fluid.flow=\"ns_lees_edwards\"",
                "fluid.density=0.25",
                "fluid.shear_rate=0.05",
            ]),
        ),
        (
            "ns_lees_edwards_filtered",
            with(&[
                "fluid.flow=\"ns_lees_edwards\"",
                "fluid.density=0.25",
                "fluid.shear_rate=0.05",
                "fluid.coupling=\"filtered\"",
                "fluid.grid_spacing=2.5",
            ]),
        ),
    ]
}

fn run_args(set: &[&str], out: &Path) -> Vec<String> {
    let mut a = vec!["run".to_string(), "--quiet".into(), "-o".into()];
    a.push(out.display().to_string());
    for s in set {
        a.push("--set".into());
        a.push(s.to_string());
    }
    a
}

/// Run lanes with `args` to the end (its stdout) or kill it with SIGKILL after `after` (None).
fn run_or_kill(args: &[String], after: Option<Duration>) -> Option<String> {
    let mut child = Command::new(LANES)
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("lanes starts");
    let read = |r: &mut dyn std::io::Read| {
        let mut s = String::new();
        r.read_to_string(&mut s).unwrap();
        s
    };
    let t0 = Instant::now();
    while after.is_none_or(|a| t0.elapsed() < a) {
        if let Some(status) = child.try_wait().unwrap() {
            let err = read(child.stderr.as_mut().unwrap());
            assert!(status.success(), "{args:?}: {err}");
            return Some(read(child.stdout.as_mut().unwrap()));
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    None
}

/// What became of one interrupted run.
struct Outcome {
    kills: usize,
    /// Kills that left a checkpoint half-written.
    in_checkpoint: usize,
    /// The step of the checkpoint the finishing process continued from (none: it started the
    /// run again, or was never killed).
    resumed_at: Option<u64>,
}

/// Kills at random moments within the uninterrupted run's time `full_time`, each followed by
/// a resume, until a process finishes.
fn kill_and_resume(
    set: &[&str],
    out: &Path,
    full_time: Duration,
    rng: &mut impl rand::Rng,
) -> Outcome {
    let fresh = run_args(set, out);
    let resume = vec![
        "run".to_string(),
        "--quiet".into(),
        "--resume".into(),
        out.display().to_string(),
    ];
    let (mut kills, mut in_checkpoint) = (0, 0);
    let mut started = false;
    loop {
        let after = full_time.mul_f64(rng.random_range(0.05..1.1));
        // Until the folder holds a run manifest, the run is started afresh.
        let args = if started { &resume } else { &fresh };
        if let Some(stdout) = run_or_kill(args, Some(after)) {
            let resumed_at = (stdout.split("after step ").nth(1))
                .and_then(|r| r.split(':').next())
                .map(|k| k.parse().unwrap());
            return Outcome {
                kills,
                in_checkpoint,
                resumed_at,
            };
        }
        kills += 1;
        in_checkpoint += out.join(".checkpoint.json.partial").exists() as usize;
        if out.join("run.json").exists() {
            started = true;
        } else if out.exists() {
            std::fs::remove_dir_all(out).unwrap();
        }
        assert!(kills < 200, "no process finished after 200 kills");
    }
}

#[test]
fn killed_runs_resume_to_the_uninterrupted_runs_files() {
    let dir = tempfile::tempdir().unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    for (name, set) in cases() {
        let full = dir.path().join(format!("{name}_full"));
        let t0 = Instant::now();
        run_or_kill(&run_args(&set, &full), None);
        let full_time = t0.elapsed();
        let mut from_checkpoints = 0;
        for round in 0..4 {
            let cut = dir.path().join(format!("{name}_cut{round}"));
            let o = kill_and_resume(&set, &cut, full_time, &mut rng);
            let what = format!("{name}, round {round}, {} kills", o.kills);
            assert_same_folders(&full, &cut, &what);
            eprintln!("{what}: resumed at {:?} to the same files", o.resumed_at);
            from_checkpoints += o.resumed_at.is_some_and(|k| k > 0) as usize;
        }
        assert!(
            from_checkpoints > 0,
            "{name}: no round resumed from a checkpoint in the run"
        );
    }
}

/// With a checkpoint after every step, kills land while a checkpoint is being written: the
/// checkpoint is renamed whole, so the resume starts from the one before, and still ends in the
/// uninterrupted run's files.
#[test]
fn a_kill_during_a_checkpoint_write_loses_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let set = vec![
        "system.box=[30.0,30.0]",
        "preparation.elastic_until=25.0",
        "run.steps=600",
        "output.sample_every=10",
        "output.trajectory_every=5",
        "output.checkpoint_every=1",
    ];
    let full = dir.path().join("full");
    let t0 = Instant::now();
    run_or_kill(&run_args(&set, &full), None);
    let full_time = t0.elapsed();
    let mut caught = 0;
    for round in 0..20 {
        let cut = dir.path().join(format!("cut{round}"));
        let o = kill_and_resume(&set, &cut, full_time, &mut rng);
        assert_same_folders(&full, &cut, &format!("round {round}, {} kills", o.kills));
        caught += o.in_checkpoint;
        if caught >= 3 {
            break;
        }
    }
    eprintln!("{caught} kills during a checkpoint write");
    assert!(
        caught >= 1,
        "no kill landed in a checkpoint write in 20 rounds"
    );
}

/// The resume refuses a checkpoint whose bytes were changed, and a config.toml changed since.
#[test]
fn a_damaged_checkpoint_or_a_changed_config_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let set = [
        "system.box=[30.0,30.0]",
        "preparation.elastic_until=25.0",
        "run.steps=400",
        "output.checkpoint_every=100",
    ];
    run_or_kill(&run_args(&set, &out), None);
    std::fs::remove_file(out.join("summary.json")).unwrap();
    let resume = |out: &Path| {
        Command::new(LANES)
            .args(["run", "--quiet", "--resume"])
            .arg(out)
            .output()
            .unwrap()
    };
    let cp = out.join("checkpoint.json");
    let good = std::fs::read_to_string(&cp).unwrap();
    // One digit of a velocity changed: the checksum fails.
    let at = good.find("\"vel\":[[").unwrap() + 8;
    let mut bad = good.clone().into_bytes();
    bad[at + 3] = if bad[at + 3] == b'1' { b'2' } else { b'1' };
    std::fs::write(&cp, &bad).unwrap();
    let o = resume(&out);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("CRC-32") && err.lines().count() == 1,
        "{err}"
    );
    std::fs::write(&cp, &good).unwrap();
    let config = out.join("config.toml");
    let text = std::fs::read_to_string(&config).unwrap();
    std::fs::write(
        &config,
        text.replace("viscosity = 0.01", "viscosity = 0.02"),
    )
    .unwrap();
    let o = resume(&out);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("differs from the config"),
        "{err}"
    );
    std::fs::write(&config, text).unwrap();
    let o = resume(&out);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // Complete now: a second resume changes nothing.
    let summary = std::fs::read(out.join("summary.json")).unwrap();
    let o = resume(&out);
    assert!(o.status.success() && String::from_utf8_lossy(&o.stdout).contains("complete"));
    assert_eq!(std::fs::read(out.join("summary.json")).unwrap(), summary);
}

/// One run per folder: a second run into it is refused, --force replaces only lanes' files.
#[test]
fn a_folder_holding_a_run_is_refused_unless_forced() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let set = [
        "system.box=[30.0,30.0]",
        "preparation.elastic_until=25.0",
        "run.steps=100",
    ];
    run_or_kill(&run_args(&set, &out), None);
    std::fs::write(out.join("notes.txt"), "my notes").unwrap();
    let o = Command::new(LANES)
        .args(run_args(&set, &out))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("--force") && err.lines().count() == 1,
        "{err}"
    );
    let mut forced = run_args(&set, &out);
    forced.push("--force".into());
    forced.extend(["--set".into(), "output.pictures=false".into()]);
    let o = Command::new(LANES).args(&forced).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        !out.join("snapshot_initial.png").exists(),
        "the earlier run's pictures are removed"
    );
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "my notes"
    );
}
