//! Cross-verification against LAMMPS. Offline: the engine against golden LAMMPS outputs in
//! reference/lammps (made by `lanes lammps verify CASE -o reference/lammps`). Live, when `lmp`
//! is found (with CI set, a missing `lmp` fails): every case run by LAMMPS and the engine.

use lanes::config::BoundaryKind;
use lanes::lammps::{runner, verify};
use std::path::Path;

/// True when LAMMPS can be run; with CI set a missing lmp is a failure.
fn lmp() -> bool {
    if runner::lmp_available() {
        return true;
    }
    if std::env::var_os("CI").is_some() {
        panic!("{}", runner::missing_lmp());
    }
    eprintln!("skipping live LAMMPS test: {}", runner::missing_lmp());
    false
}

fn golden(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("reference/lammps")
        .join(name)
}

/// The cases whose LAMMPS outputs are kept in reference/lammps (small files).
const GOLDEN: [&str; 7] = [
    "collisions",
    "relaxation",
    "lees_edwards",
    "three_species",
    "channel",
    "hertz",
    "couette",
];

#[test]
fn engine_files_match_golden_lammps_outputs() {
    let tmp = tempfile::tempdir().unwrap();
    for name in GOLDEN {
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
    for name in GOLDEN {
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
fn live_few_disk_cases_agree_to_1e10() {
    if !lmp() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    for name in GOLDEN {
        let case = verify::case(name).unwrap();
        let r = verify::run_case(&case, &tmp.path().join(name)).unwrap();
        eprintln!("live {}", r.line());
        assert!(r.pass, "{}", r.line());
    }
}

#[test]
fn live_dense_case_agrees_and_analyze_reproduces_delta() {
    if !lmp() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let case = verify::case("dense").unwrap();
    let r = verify::run_case_on(&case, tmp.path(), 1).unwrap();
    eprintln!("live {}", r.line());
    assert!(r.pass, "{}", r.line());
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
fn live_disks_crossing_between_builds_are_where_lammps_has_them() {
    if !lmp() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let case = verify::case("crossing").unwrap();
    let r = verify::run_case(&case, tmp.path()).unwrap();
    eprintln!("live {}", r.line());
    assert!(r.pass, "{}", r.line());
    assert!(
        r.frames_with_disks_outside > 0,
        "no frame shows a disk between its crossing and the next build"
    );
}

#[test]
fn live_final_state_continued_by_lammps_continues_the_engine() {
    if !lmp() {
        return;
    }
    // A run of the dense case writes final_state.{json,data}; LAMMPS reads the data file and the
    // engine the checkpoint, and both continue: the same trajectory to rounding.
    let tmp = tempfile::tempdir().unwrap();
    let tmp = tmp.path();
    let first = verify::case("dense").unwrap();
    verify::run_engine(&first, &tmp.join("first")).unwrap();
    let mut next = first.clone();
    next.name = "continued".into();
    next.state = lanes::io::initial::read_checkpoint(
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
fn live_dense_long_time_averages_agree() {
    if !lmp() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let case = verify::case("dense_long").unwrap();
    let r = verify::run_case(&case, tmp.path()).unwrap();
    eprintln!("live {}", r.line());
    assert_eq!(r.statistics.len(), 3);
    assert!(r.pass, "{}", r.line());
}

#[test]
fn live_two_mpi_ranks_agree_to_rounding() {
    if !lmp() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let case = verify::case("dense").unwrap();
    let r = verify::run_case_on(&case, tmp.path(), 2).unwrap();
    eprintln!("live, 2 ranks: {}", r.line());
    assert!(r.pass, "{}", r.line());
}

#[test]
fn live_exported_deck_runs_with_preparation_serial_and_mpi() {
    if !lmp() {
        return;
    }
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
fn live_gear_against_lammps_converges_at_first_order() {
    if !lmp() {
        return;
    }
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

#[test]
fn missing_lmp_and_failing_decks_explain_themselves() {
    let tmp = tempfile::tempdir().unwrap();
    // SAFETY of the environment change: this test alone reads LANES_LMP.
    unsafe { std::env::set_var("LANES_LMP", "/nonexistent/lmp") };
    let e = runner::run_deck(tmp.path(), "in.lanes", 1)
        .unwrap_err()
        .to_string();
    unsafe { std::env::remove_var("LANES_LMP") };
    assert!(e.contains("apt-get install -y lammps"), "{e}");
    if !lmp() {
        return;
    }
    std::fs::write(tmp.path().join("in.bad"), "units lj\nbogus_command 1 2 3\n").unwrap();
    let e = runner::run_deck(tmp.path(), "in.bad", 1)
        .unwrap_err()
        .to_string();
    assert!(e.contains("ERROR") && e.contains("log.lammps"), "{e}");
}

#[test]
fn lees_edwards_case_has_contacts_across_the_boundary_and_flips() {
    let case = verify::case("lees_edwards").unwrap();
    let (mut sys, mut d, mut integ) = case.stepper(lanes::config::IntegratorKind::LammpsVerlet);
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
