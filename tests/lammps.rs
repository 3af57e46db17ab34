//! Cross-verification against LAMMPS. Offline: the engine against golden LAMMPS outputs in
//! reference/lammps (made by `lanes lammps verify CASE -o reference/lammps`). Live, when `lmp`
//! is found (with CI set, a missing `lmp` fails): every case run by LAMMPS and the engine.

use lanes::config::BoundaryKind;
use lanes::lammps::{runner, verify};
use std::path::Path;

/// The live tests run LAMMPS. They are `#[ignore]`d, so that a plain `cargo test` without
/// `lmp` reports them as ignored rather than passed; scripts/test runs them
/// (`--include-ignored`) whenever `lmp` is there, and always when CI is set. Run, they need it.
/// LAMMPS, which a live test needs: a missing `lmp` fails it.
fn require_lmp() {
    if !runner::lmp_available() {
        panic!("{}", runner::missing_lmp());
    }
}

/// The built-in case `name` run live by LAMMPS (on `ranks` MPI ranks) and the engine in a new
/// folder, which must pass: the folder and the result.
fn live(name: &str, ranks: usize) -> (tempfile::TempDir, verify::CaseResult) {
    require_lmp();
    let tmp = tempfile::tempdir().unwrap();
    let case = verify::case(name).unwrap();
    let r = verify::run_case_on(&case, tmp.path(), ranks).unwrap();
    eprintln!("live on {ranks} rank(s): {}", r.line());
    assert!(r.pass, "{}", r.line());
    (tmp, r)
}

fn golden(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("reference/lammps")
        .join(name)
}

/// The built-in cases whose LAMMPS outputs are kept in reference/lammps (small files)...
const BUILT_IN_GOLDEN: [&str; 7] = [
    "collisions",
    "relaxation",
    "lees_edwards",
    "three_species",
    "channel",
    "hertz",
    "couette",
];

/// ...and every flow's own case (a flow that brings a case brings its golden files).
fn golden_cases() -> Vec<&'static str> {
    let flows = (lanes::flow::REGISTRY.iter()).filter(|e| e.lammps_case.is_some());
    (BUILT_IN_GOLDEN.iter().copied())
        .chain(flows.map(|e| e.name))
        .collect()
}

#[test]
fn engine_files_match_golden_lammps_outputs() {
    let tmp = tempfile::tempdir().unwrap();
    for name in golden_cases() {
        let case = verify::case(name).unwrap();
        let dir = tmp.path().join(name);
        verify::run_engine(&case, &dir).unwrap();
        let r = verify::compare(&case, &dir, &golden(name)).unwrap();
        eprintln!("golden {}", r.line());
        assert!(r.pass, "{}", r.line());
        assert!(r.frames_compared > 10 && r.final_state.is_some());
    }
}

#[test]
fn golden_inputs_are_what_the_exporter_writes_today() {
    // The stored inputs (deck and data file) are those the harness writes now, so the goldens
    // stay meaningful: a change to the exporter's physics fails here, offline.
    let tmp = tempfile::tempdir().unwrap();
    for name in golden_cases() {
        let case = verify::case(name).unwrap();
        let dir = tmp.path().join(name);
        // Writes the inputs, then runs LAMMPS (which may be missing: the inputs are there).
        let _ = verify::run_lammps(&case, &dir, 1);
        for file in ["in.lanes", "state.data"] {
            let now = std::fs::read_to_string(dir.join(file)).unwrap();
            let stored = std::fs::read_to_string(golden(name).join(file)).unwrap();
            assert_eq!(
                now, stored,
                "{name}: {file} changed; regenerate reference/lammps (see its README)"
            );
        }
    }
}

#[test]
#[ignore = "runs LAMMPS (scripts/test includes it when lmp is installed)"]
fn live_few_disk_cases_agree_to_1e10() {
    require_lmp();
    let tmp = tempfile::tempdir().unwrap();
    for name in golden_cases() {
        let case = verify::case(name).unwrap();
        let r = verify::run_case(&case, &tmp.path().join(name)).unwrap();
        eprintln!("live {}", r.line());
        assert!(r.pass, "{}", r.line());
    }
}

#[test]
#[ignore = "runs LAMMPS (scripts/test includes it when lmp is installed)"]
fn live_dense_case_agrees_and_analyze_reproduces_delta() {
    let (tmp, _) = live("dense", 1);
    // `lanes analyze` on LAMMPS's dump (read through chemfiles) gives the engine's delta(t).
    let dump = tmp.path().join("lammps").join(verify::TRAJECTORY);
    let report = lanes::analysis::analyze_dump(&dump).unwrap();
    let series = std::fs::read_to_string(tmp.path().join("engine/timeseries.csv")).unwrap();
    let engine: Vec<f64> = (series.lines().skip(1))
        .map(|l| l.split(',').nth(3).unwrap().parse().unwrap())
        .collect();
    assert_eq!(report.frames.len(), engine.len());
    let worst = (report.frames.iter().zip(&engine))
        .map(|(a, e)| (a.1 - e).abs())
        .fold(0.0, f64::max);
    eprintln!("analyze: largest delta difference {worst:e}");
    assert!(worst < 1e-8, "delta differs by {worst}");
}

#[test]
#[ignore = "runs LAMMPS (scripts/test includes it when lmp is installed)"]
fn live_disks_crossing_between_builds_are_where_lammps_has_them() {
    let (_tmp, r) = live("crossing", 1);
    assert!(
        r.frames_with_disks_outside > 0,
        "no frame shows a disk between its crossing and the next build"
    );
}

#[test]
#[ignore = "runs LAMMPS (scripts/test includes it when lmp is installed)"]
fn live_final_state_continued_by_lammps_continues_the_engine() {
    require_lmp();
    // A run of the dense case writes final_state.{json,data}; LAMMPS reads the data file and the
    // engine the checkpoint, and both continue: the same trajectory to rounding.
    let tmp = tempfile::tempdir().unwrap();
    let tmp = tmp.path();
    let first = verify::case("dense").unwrap();
    verify::run_engine(&first, &tmp.join("first")).unwrap();
    let mut next = first.clone();
    next.name = "continued".into();
    next.state = lanes::initial::read_checkpoint(
        &tmp.join("first/final_state.json"),
        BoundaryKind::LeesEdwards,
    )
    .unwrap();
    let r = verify::run_case(&next, &tmp.join("next")).unwrap();
    let read_by_lammps = std::fs::read(tmp.join("next/lammps/state.data")).unwrap();
    let written = std::fs::read(tmp.join("first").join(verify::FINAL_STATE)).unwrap();
    assert!(
        read_by_lammps == written,
        "LAMMPS did not start from final_state.data itself"
    );
    eprintln!("live {}", r.line());
    assert!(r.pass, "{}", r.line());
    assert!(r.frames_compared == 21 && r.final_state.is_some());
}

#[test]
#[ignore = "runs LAMMPS (scripts/test includes it when lmp is installed)"]
fn live_dense_long_time_averages_agree() {
    let (_tmp, r) = live("dense_long", 1);
    assert_eq!(r.statistics.len(), 3);
}

#[test]
#[ignore = "runs LAMMPS (scripts/test includes it when lmp is installed)"]
fn live_two_mpi_ranks_agree_to_rounding() {
    live("dense", 2);
}

#[test]
#[ignore = "runs LAMMPS (scripts/test includes it when lmp is installed)"]
fn live_exported_deck_runs_with_preparation_serial_and_mpi() {
    require_lmp();
    let cfg = lanes::config::Config::load(
        None,
        &[
            "system.box=[40.0,40.0]".into(),
            "run.steps=300".into(),
            "output.trajectory_every=100".into(),
            "preparation.elastic_until=30.0".into(),
        ],
    )
    .unwrap();
    let sys = lanes::recipe::random_state(&cfg);
    for ranks in [1, 2] {
        let tmp = tempfile::tempdir().unwrap();
        let opts = lanes::lammps::deck::DeckOptions {
            title: "export test".into(),
            data_file: "state.data".into(),
            dump_file: "trajectory.lammpstrj".into(),
            final_data: None,
            thermo_every: 100,
            check: true,
            skin: cfg.integrator.skin,
            sort: false,
        };
        let text = lanes::lammps::deck::deck(
            &cfg,
            &sys,
            &lanes::lammps::deck::export_segments(&cfg, true),
            &opts,
        )
        .unwrap();
        assert!(
            text.contains("preparation, damped") && text.contains("velocity        all set v_ux")
        );
        std::fs::write(
            tmp.path().join("state.data"),
            lanes::lammps::deck::data_file(&sys),
        )
        .unwrap();
        std::fs::write(tmp.path().join("in.lanes"), &text).unwrap();
        runner::run_deck(tmp.path(), "in.lanes", ranks).unwrap();
        let report =
            lanes::analysis::analyze_dump(&tmp.path().join("trajectory.lammpstrj")).unwrap();
        assert_eq!(
            report.frames.len(),
            4,
            "{ranks} ranks: frames of the production run"
        );
        assert!(report.frames.iter().all(|f| f.1.is_finite() && f.1 > 0.0));
    }
}

#[test]
#[ignore = "runs LAMMPS (scripts/test includes it when lmp is installed)"]
fn live_gear_against_lammps_converges_at_first_order() {
    require_lmp();
    // LAMMPS's velocity Verlet feeds the half-step velocity into the drag: first order, which
    // dominates the difference to the Gear integrator.
    let tmp = tempfile::tempdir().unwrap();
    let case = verify::case("relaxation").unwrap();
    let rows = verify::gear_vs_lammps(&case, &[0.15, 0.075, 0.0375], tmp.path()).unwrap();
    let ord = verify::orders(&rows);
    eprintln!("Gear vs LAMMPS: {rows:?} orders {ord:?}");
    for o in ord {
        assert!((o - 1.0).abs() < 0.1, "order {o}");
    }
}

/// A fake `lmp`: a shell script that answers `-h` at once and runs `body` for a deck.
fn fake_lmp(dir: &Path, body: &str) -> std::path::PathBuf {
    use std::os::unix::fs::PermissionsExt;
    let p = dir.join("fake-lmp");
    std::fs::write(
        &p,
        format!("#!/bin/sh\nif [ \"$1\" = -h ]; then echo usage; exit 0; fi\n{body}\n"),
    )
    .unwrap();
    std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o755)).unwrap();
    p
}

fn alive(pid: u32) -> bool {
    // A zombie is dead (its parent has not reaped it yet).
    std::fs::read_to_string(format!("/proc/{pid}/stat"))
        .is_ok_and(|s| s.split_whitespace().nth(2).is_none_or(|st| st != "Z"))
}

fn pid_in(path: &Path) -> u32 {
    for _ in 0..500 {
        if let Some(pid) = std::fs::read_to_string(path)
            .ok()
            .and_then(|s| s.trim().parse().ok())
        {
            return pid;
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    panic!("{} never written", path.display());
}

#[test]
fn missing_crashing_and_hanging_lmp_explain_themselves() {
    let tmp = tempfile::tempdir().unwrap();
    let missing = runner::Lmp::new("/nonexistent/lmp");
    assert!(!missing.available());
    let e = missing
        .run_deck(tmp.path(), "in.lanes", 1)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("apt-get install -y lammps") && e.contains("/nonexistent/lmp"),
        "{e}"
    );

    // A crash before any log: the message says so and names no log file.
    let crash = runner::Lmp::new(fake_lmp(
        tmp.path(),
        "echo 'Segmentation fault' >&2; kill -SEGV $$",
    ));
    let e = crash
        .run_deck(tmp.path(), "in.lanes", 1)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("wrote no log") && !e.contains("log.lammps"),
        "{e}"
    );
    assert!(!e.contains('\n'), "{e}");

    // A run past its time limit is stopped, with its child (the shell's `sleep`) gone.
    let pidfile = tmp.path().join("pid");
    let mut hang = runner::Lmp::new(fake_lmp(
        tmp.path(),
        &format!("sleep 1000 & echo $! > {}; wait", pidfile.display()),
    ));
    hang.time_limit = std::time::Duration::from_millis(300);
    let t0 = std::time::Instant::now();
    let e = hang
        .run_deck(tmp.path(), "in.lanes", 1)
        .unwrap_err()
        .to_string();
    assert!(e.contains("time limit"), "{e}");
    assert!(t0.elapsed().as_secs_f64() < 10.0);
    let grandchild = pid_in(&pidfile);
    std::thread::sleep(std::time::Duration::from_millis(100));
    assert!(
        !alive(grandchild),
        "the run's process group outlived its time limit"
    );

    // A binary whose `-h` never answers is reported missing within the probe's limit, not
    // waited for.
    let p = tmp.path().join("mute-lmp");
    std::fs::write(&p, "#!/bin/sh\nexec sleep 1000\n").unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o755)).unwrap();
    let t0 = std::time::Instant::now();
    assert!(!runner::Lmp::new(&p).available());
    assert!(t0.elapsed() <= runner::PROBE_LIMIT + std::time::Duration::from_secs(5));
}

/// `lanes lammps verify` killed with SIGKILL while LAMMPS runs leaves no LAMMPS behind.
#[test]
fn lammps_dies_with_the_lanes_that_started_it() {
    let tmp = tempfile::tempdir().unwrap();
    let pidfile = tmp.path().join("pid");
    let fake = fake_lmp(
        tmp.path(),
        &format!("echo $$ > {}; exec sleep 1000", pidfile.display()),
    );
    let mut lanes = std::process::Command::new(env!("CARGO_BIN_EXE_lanes"))
        .args(["lammps", "verify", "collisions", "-o"])
        .arg(tmp.path().join("out"))
        .env("LANES_LMP", &fake)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let lmp = pid_in(&pidfile);
    assert!(alive(lmp));
    lanes.kill().unwrap();
    lanes.wait().unwrap();
    for _ in 0..200 {
        if !alive(lmp) {
            return;
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    panic!("lmp (pid {lmp}) outlived the lanes that started it");
}

#[test]
#[ignore = "runs LAMMPS (scripts/test includes it when lmp is installed)"]
fn live_failing_deck_quotes_its_error_and_log() {
    require_lmp();
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("in.bad"), "units lj\nbogus_command 1 2 3\n").unwrap();
    let e = runner::run_deck(tmp.path(), "in.bad", 1)
        .unwrap_err()
        .to_string();
    assert!(e.contains("ERROR") && e.contains("log.lammps"), "{e}");
}

#[test]
fn lees_edwards_case_has_contacts_across_the_boundary_and_flips() {
    let case = verify::case("lees_edwards").unwrap();
    let (mut sys, mut d, mut integ) = case
        .stepper(lanes::config::IntegratorKind::LammpsVerlet)
        .unwrap();
    let (mut across, mut flips, mut last_tilt) = (0, 0, sys.cell.tilt);
    for _ in 0..case.steps() {
        integ.step(&mut sys, &mut d);
        if (sys.cell.tilt - last_tilt).abs() > 0.5 * sys.cell.lx {
            flips += 1;
        }
        last_tilt = sys.cell.tilt;
        for i in 0..sys.len() {
            for j in i + 1..sys.len() {
                let (dd, ny) = sys.cell.min_image(sys.pos[i] - sys.pos[j]);
                if ny != 0.0 && dd.norm() < sys.radius[i] + sys.radius[j] {
                    across += 1;
                }
            }
        }
    }
    assert!(flips >= 1, "no box flip in the case");
    assert!(
        across >= 50,
        "only {across} contact-steps across the sheared boundary"
    );
    eprintln!("lees_edwards case: {flips} flips, {across} contact-steps across the boundary");
}

/// `lanes lammps verify --help` names every case there is.
#[test]
fn verify_help_lists_every_case() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_lanes"))
        .args(["lammps", "verify", "--help"])
        .output()
        .unwrap();
    let help = String::from_utf8_lossy(&out.stdout);
    for case in verify::names() {
        assert!(help.contains(case), "`{case}` missing from:\n{help}");
    }
}

/// `lanes lammps verify --config FILE --json`: a user's config checked against LAMMPS, frames
/// to 1e-8 over the first 200 steps and the statistics over the run (also of the config's own
/// Gear integrator), one JSON line last.
#[test]
#[ignore = "runs LAMMPS (scripts/test includes it when lmp is installed)"]
fn live_verify_checks_a_users_config() {
    require_lmp();
    let tmp = tempfile::tempdir().unwrap();
    let config = tmp.path().join("mine.toml");
    std::fs::write(
        &config,
        "[system]\nbox = [30.0, 30.0]\nboundary = \"walls\"\n[fluid]\nflow = \"couette\"\nviscosity = 0.02\n[contact]\nrestitution = 0.6\n",
    )
    .unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_lanes"))
        .args(["lammps", "verify", "--config"])
        .arg(&config)
        .args(["--steps", "600", "--json", "-o"])
        .arg(tmp.path().join("out"))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_str(stdout.lines().last().unwrap()).unwrap();
    assert_eq!(v["passed"], true, "{v}");
    assert!(v["frames_compared"].as_u64().unwrap() > 10, "{v}");
    assert!(v["max_position_deviation"].as_f64().unwrap() < 1e-8, "{v}");
    assert_eq!(v["statistics"].as_array().unwrap().len(), 3, "{v}");
    assert!(tmp.path().join("out/mine/lammps/in.lanes").exists());
    // The config asks for the default Gear integrator: its statistics at the config's dt
    // against LAMMPS's, from the same state.
    assert_eq!(v["native_integrator"], "gear", "{v}");
    assert_eq!(v["native_statistics"].as_array().unwrap().len(), 3, "{v}");
    assert!(
        tmp.path()
            .join("out/mine/engine_native/trajectory.lammpstrj")
            .exists()
    );
    assert!(stdout.contains("gear"), "{stdout}");
}

/// A config LAMMPS cannot express is refused with the key named, before LAMMPS runs.
#[test]
fn verify_refuses_a_config_lammps_cannot_run() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_lanes"))
        .args([
            "lammps",
            "verify",
            "--config",
            "configs/ns_channel.toml",
            "--set",
        ])
        .args(["system.area_fraction=0.2", "-o"])
        .arg(tempfile::tempdir().unwrap().path())
        .env("LANES_LMP", "/nonexistent/lmp")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        err.contains("fluid.flow") && err.lines().count() == 1,
        "{err}"
    );
}
