//! Trajectory interop: our LAMMPS dumps read back exactly by chemfiles (with the triclinic cell
//! corrected) and by the project's own reader; data files round-trip; runs are deterministic;
//! blow-ups stop with the step, the particles and the last good state.

mod common;
use lanes::boundary::Vec2;
use lanes::config::{BoundaryKind, Config};
use lanes::io::{data, dump};

fn sheared_state() -> lanes::system::System {
    let (_, mut sys) = common::dense(24.0, 24.0, 0.5, 5, BoundaryKind::LeesEdwards);
    sys.cell.tilt_rate = 0.24;
    sys.set_tilt(-4.8);
    for (i, v) in sys.vel.iter_mut().enumerate() {
        *v = Vec2::new(0.1 * (i as f64).sin(), 1.0 / 3.0 * (i as f64).cos());
    }
    sys.wrap_all(&lanes::params::Tuning::default());
    sys
}

#[test]
fn dump_round_trips_through_chemfiles_and_own_reader() {
    let sys = sheared_state();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("t.lammpstrj");
    let mut f = std::fs::File::create(&path).unwrap();
    dump::write_frame(&mut f, &sys, 42).unwrap();
    drop(f);
    let text = std::fs::read_to_string(&path).unwrap();
    // LAMMPS's bounds: xlo_bound = min(0, xy), xhi_bound = lx + max(0, xy).
    assert!(
        text.contains(
            "ITEM: BOX BOUNDS xy xz yz pp pp pp\n-4.7999999999999998 24 -4.7999999999999998\n"
        ),
        "{}",
        &text[..300]
    );
    let c = dump::read_frame_chemfiles(&path, 0).unwrap();
    assert_eq!(c.timestep, 42);
    assert_eq!(
        c.cell.lx, 24.0,
        "chemfiles cell corrected to the real width"
    );
    assert_eq!(c.cell.tilt, -4.8);
    let own = &dump::read_frames(&path).unwrap()[0];
    assert_eq!(own.cell.lx, 24.0);
    // chemfiles 0.10 parses numbers with its own routine, which is not always correctly rounded,
    // and unwraps positions with image flags (undone by read_frame_chemfiles): measured here, a
    // few ulps off. The project's reader is exact.
    let ulps = |a: f64, b: f64| (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs();
    let mut worst = 0;
    let mut worst_pos: f64 = 0.0;
    for i in 0..sys.len() {
        let cv = c.vel.as_ref().unwrap()[i];
        for (a, b) in [(cv.x, sys.vel[i].x), (cv.y, sys.vel[i].y)] {
            worst = worst.max(ulps(a, b));
        }
        worst_pos = worst_pos.max((c.pos[i] - sys.pos[i]).amax());
        worst = worst.max(ulps(c.radius.as_ref().unwrap()[i], sys.radius[i]));
        assert_eq!(c.kind[i], sys.kind[i] as usize);
        assert_eq!(own.pos[i], sys.pos[i], "own reader position {i} is exact");
        assert_eq!(own.vel.as_ref().unwrap()[i], sys.vel[i]);
        assert_eq!(own.mass.as_ref().unwrap()[i], sys.mass[i]);
        assert_eq!(own.image.as_ref().unwrap()[i], sys.image[i]);
    }
    eprintln!(
        "chemfiles read-back: velocities and radii within {worst} ulps, positions within {worst_pos:e}"
    );
    assert!(worst <= 4, "chemfiles is {worst} ulps off");
    // Un-unwrapping subtracts ix*W + iy*xy again: rounding of numbers of the size of the box.
    assert!(
        worst_pos <= 8.0 * f64::EPSILON * 30.0,
        "chemfiles positions off by {worst_pos:e}"
    );
}

/// Between list builds disks may lie outside the cell; dumps and data files hold them wrapped
/// (as LAMMPS would after its next wrap), the same unwrapped positions and image velocities.
#[test]
fn disks_outside_the_cell_are_written_wrapped() {
    let mut sys = sheared_state();
    let (lx, ly) = (sys.cell.lx, sys.cell.ly);
    // Move every third disk past a side, the top or the bottom, as a drift between builds does.
    let moved: Vec<usize> = (0..sys.len()).step_by(3).collect();
    for (k, &i) in moved.iter().enumerate() {
        let p = &mut sys.pos[i];
        match k % 3 {
            0 => p.x += lx,
            1 => p.y = ly + 0.25,
            _ => p.y = -0.25,
        }
    }
    let before: Vec<Vec2> = (0..sys.len()).map(|i| sys.unwrapped(i)).collect();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("t.lammpstrj");
    let mut f = std::fs::File::create(&path).unwrap();
    dump::write_frame(&mut f, &sys, 0).unwrap();
    drop(f);
    let own = &dump::read_frames(&path).unwrap()[0];
    let data_path = dir.path().join("t.data");
    std::fs::write(&data_path, data::to_data_string(&sys)).unwrap();
    let data = data::read_data(&data_path).unwrap();
    let mut wrapped = sys.clone();
    wrapped.wrap_all(&lanes::params::Tuning::default());
    for (i, b) in before.iter().enumerate() {
        let lamda = sys.cell.to_lamda(own.pos[i]);
        assert!(
            (0.0..1.0).contains(&lamda.x) && (0.0..1.0).contains(&lamda.y),
            "disk {i} written outside the cell at {:?}",
            own.pos[i]
        );
        assert_eq!(own.pos[i], wrapped.pos[i]);
        assert_eq!(own.vel.as_ref().unwrap()[i], wrapped.vel[i]);
        assert_eq!(data.pos[i], wrapped.pos[i]);
        assert_eq!(data.vel[i], wrapped.vel[i]);
        let [ix, iy] = own.image.as_ref().unwrap()[i];
        let u = own.pos[i] + Vec2::new(ix as f64 * lx + iy as f64 * sys.cell.tilt, iy as f64 * ly);
        assert!((u - b).amax() < 1e-12, "disk {i}: unwrapped position moved");
    }
    // The disks moved across y are written with the image's velocity, v_x -+ tilt_rate.
    let i = moved[1];
    assert_eq!(
        own.vel.as_ref().unwrap()[i].x,
        sys.vel[i].x - sys.cell.tilt_rate
    );
}

#[test]
fn data_file_round_trips() {
    let sys = sheared_state();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.data");
    std::fs::write(&path, data::to_data_string(&sys)).unwrap();
    let d = data::read_data(&path).unwrap();
    assert_eq!(d.cell.tilt, sys.cell.tilt);
    for i in 0..sys.len() {
        assert_eq!(d.pos[i], sys.pos[i]);
        assert_eq!(d.vel[i], sys.vel[i]);
        assert_eq!(d.radius[i], sys.radius[i]);
        assert!((d.mass[i] - sys.mass[i]).abs() < 1e-14 * sys.mass[i]);
        assert_eq!(d.image[i], sys.image[i]);
    }
}

#[test]
fn bad_data_files_name_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let sys = sheared_state();
    let good = data::to_data_string(&sys);
    let cases = [
        (
            "truncated.data",
            good[..good[..good.len() / 2].rfind('\n').unwrap() + 1].to_string(),
            "ends after",
        ),
        (
            "style.data",
            good.replace("Atoms # sphere", "Atoms # full"),
            "unsupported atom style `full`",
        ),
        (
            "columns.data",
            good.replacen(" 0 0 0\n", " 0 0 0 7 7\n", 1),
            "columns",
        ),
        (
            "number.data",
            good.replacen("24 xlo xhi", "2x4 xlo xhi", 1),
            "bad number `2x4`",
        ),
    ];
    for (name, text, msg) in cases {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        let e = data::read_data(&p).unwrap_err().to_string();
        assert!(e.contains(name) && e.contains(msg), "{name}: {e}");
        assert!(
            e.split(':').nth(1).unwrap().parse::<usize>().is_ok(),
            "{name}: no line number in {e}"
        );
    }
}

#[test]
fn truncated_dump_is_an_error_not_a_panic() {
    let sys = sheared_state();
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("cut.lammpstrj");
    let mut buf = vec![];
    dump::write_frame(&mut buf, &sys, 0).unwrap();
    let cut = buf[..buf.len() * 2 / 3]
        .iter()
        .rposition(|&b| b == b'\n')
        .unwrap()
        + 1;
    std::fs::write(&p, &buf[..cut]).unwrap();
    let e = dump::read_frames(&p).unwrap_err().to_string();
    assert!(
        e.contains("cut.lammpstrj") && e.contains("truncated"),
        "{e}"
    );
}

fn small_run(dir: &std::path::Path, extra: &[&str]) -> lanes::Result<lanes::run::Summary> {
    let mut set: Vec<String> = vec![
        "system.box=[30.0,30.0]".into(),
        "run.steps=300".into(),
        "preparation.elastic_until=25.0".into(),
        "output.trajectory_every=100".into(),
        "output.pictures=false".into(),
    ];
    set.extend(extra.iter().map(|s| s.to_string()));
    let cfg = Config::load(None, &set)?;
    let opts = lanes::run::RunOptions {
        out_dir: dir.to_path_buf(),
        progress: false,
        replace: false,
    };
    lanes::run::execute(&cfg, lanes::run::Start::Prepare, &opts)
}

#[test]
fn same_config_and_seed_give_identical_files() {
    let a = tempfile::tempdir().unwrap();
    let b = tempfile::tempdir().unwrap();
    small_run(a.path(), &[]).unwrap();
    small_run(b.path(), &[]).unwrap();
    for f in [
        "timeseries.csv",
        "trajectory.lammpstrj",
        "profiles.csv",
        "final_state.json",
        "final_state.data",
        "config.toml",
    ] {
        let x = std::fs::read(a.path().join(f)).unwrap();
        let y = std::fs::read(b.path().join(f)).unwrap();
        assert!(x == y, "{f} differs between identical runs");
    }
    let c = tempfile::tempdir().unwrap();
    small_run(c.path(), &["seed=2"]).unwrap();
    assert_ne!(
        std::fs::read(a.path().join("final_state.json")).unwrap(),
        std::fs::read(c.path().join("final_state.json")).unwrap()
    );
    let ts = std::fs::read_to_string(a.path().join("timeseries.csv")).unwrap();
    assert!(ts.starts_with("step,t,strain,delta,kinetic_energy"));
    assert_eq!(ts.lines().count(), 1 + 1 + 3);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(a.path().join("summary.json")).unwrap())
            .unwrap();
    for k in [
        "n_particles",
        "steps",
        "strain",
        "delta_initial",
        "delta_final",
        "zeta",
        "zeta_paper",
        "wall_seconds",
        "particle_steps_per_second",
    ] {
        assert!(summary.get(k).is_some(), "summary.json lacks {k}");
    }
    let frames = dump::read_frames(&a.path().join("trajectory.lammpstrj")).unwrap();
    assert_eq!(frames.len(), 4);
}

#[test]
fn blow_up_stops_with_step_particles_and_last_good_state() {
    let dir = tempfile::tempdir().unwrap();
    // Two disks meeting at ten times the contact's speed scale overlap by far more than their
    // radii (a time step too coarse for the contact is refused up front, so the state is the
    // cause here).
    let set = [
        "system.box=[30.0,30.0]",
        "run.steps=300",
        "output.trajectory_every=100",
        "output.pictures=false",
    ]
    .map(String::from);
    let cfg = Config::load(None, &set).unwrap();
    let mut sys =
        lanes::system::System::new(lanes::recipe::cell(&cfg), lanes::recipe::species(&cfg));
    for k in 0..40 {
        let (x, y) = (3.0 + 6.0 * (k % 4) as f64, 3.0 + 3.0 * (k / 4) as f64);
        sys.push(
            k % 2,
            Vec2::new(x, y),
            Vec2::new(if k % 2 == 0 { 5.0 } else { -5.0 }, 0.0),
        );
    }
    let opts = lanes::run::RunOptions {
        out_dir: dir.path().to_path_buf(),
        progress: false,
        replace: false,
    };
    let e = lanes::run::execute(&cfg, lanes::run::Start::State(Box::new(sys)), &opts).unwrap_err();
    let msg = e.to_string();
    assert!(msg.starts_with("simulation blew up at step "), "{msg}");
    assert!(
        msg.contains("particles") && msg.contains("last good state"),
        "{msg}"
    );
    assert!(dir.path().join("last_good_state.json").exists());
    assert!(
        dir.path().join("timeseries.csv").exists(),
        "what was measured is kept"
    );
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .filter(|n| n.ends_with(".partial"))
        .collect();
    assert!(
        leftovers.is_empty(),
        "half-written files left: {leftovers:?}"
    );
}

/// The dump opened by a real OVITO (the `ovito` Python package, in `.venv-ovito` after
/// scripts/setup; `LANES_OVITO_PYTHON` names its Python). Ignored by a plain `cargo test`;
/// scripts/test runs it (and skips it by name, saying so, when the package is missing).
#[test]
#[ignore = "needs the ovito Python package: scripts/test runs it with LANES_OVITO_PYTHON"]
fn dump_opens_in_ovito_with_the_sheared_cell() {
    let python = std::env::var("LANES_OVITO_PYTHON").unwrap_or_else(|_| "python3".into());
    let probe = std::process::Command::new(&python)
        .args(["-c", "import ovito"])
        .output();
    assert!(
        probe.is_ok_and(|o| o.status.success()),
        "{python} cannot import ovito: run scripts/setup (it installs the package into .venv-ovito) or set LANES_OVITO_PYTHON"
    );
    let sys = sheared_state();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("t.lammpstrj");
    let mut f = std::fs::File::create(&path).unwrap();
    dump::write_frame(&mut f, &sys, 0).unwrap();
    drop(f);
    let script = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/ovito_check.py");
    let out = std::process::Command::new(&python)
        .arg(script)
        .arg(&path)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    let v: serde_json::Value = serde_json::from_str(text.lines().last().unwrap()).unwrap();
    assert_eq!(v["particles"], sys.len());
    assert_eq!(
        v["a"][0].as_f64().unwrap(),
        24.0,
        "OVITO sees the real cell width: {text}"
    );
    assert_eq!(v["b"][0].as_f64().unwrap(), -4.8, "and the tilt: {text}");
    assert_eq!(v["b"][1].as_f64().unwrap(), 24.0);
    let props: Vec<String> = v["properties"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p.as_str().unwrap().to_string())
        .collect();
    for p in [
        "Radius",
        "Velocity",
        "Particle Type",
        "Mass",
        "Periodic Image",
    ] {
        assert!(
            props.contains(&p.to_string()),
            "OVITO did not map {p}: {props:?}"
        );
    }
    assert_eq!(v["radius"][1].as_f64().unwrap(), 3.5);
    // The file holds the exact value (17 significant digits; lanes' own reader gets every bit
    // back). OVITO's number parser is not correctly rounded: measured 1 ulp off for this value
    // (7.862536722015133 read as 7.8625367220151325), like chemfiles' parser.
    let seen = v["first_position"][0].as_f64().unwrap();
    let ulps = (seen.to_bits() as i64 - sys.pos[0].x.to_bits() as i64).unsigned_abs();
    assert!(
        ulps <= 1,
        "OVITO reads x = {seen}, lanes wrote {} ({ulps} ulps)",
        sys.pos[0].x
    );
}

#[test]
fn initial_states_from_data_files_and_dumps() {
    let sys = sheared_state();
    let dir = tempfile::tempdir().unwrap();
    let mut cfg = Config::default();
    cfg.system.box_size = [24.0, 24.0];
    // A data file: positions, velocities, image flags and tilt come back; masses as LAMMPS
    // assigns them (density * 4 pi/3 r^3), here equal to the engine's to rounding.
    let data_path = dir.path().join("s.data");
    std::fs::write(&data_path, data::to_data_string(&sys)).unwrap();
    let back = lanes::initial::initial_state(&data_path, &lanes::recipe::fit(&cfg)).unwrap();
    assert_eq!(back.pos, sys.pos);
    assert_eq!(back.vel, sys.vel);
    assert_eq!(back.image, sys.image);
    assert_eq!(back.cell.tilt, sys.cell.tilt);
    assert!(
        back.mass
            .iter()
            .zip(&sys.mass)
            .all(|(a, b)| (a - b).abs() < 1e-14 * b)
    );
    // With masses in the config, those win.
    let mut cfg_m = cfg.clone();
    cfg_m.species[1].mass = Some(20.0);
    let back = lanes::initial::initial_state(&data_path, &lanes::recipe::fit(&cfg_m)).unwrap();
    assert!(
        back.kind
            .iter()
            .zip(&back.mass)
            .all(|(&k, &m)| k != 1 || m == 20.0)
    );
    // A dump, through chemfiles (cell corrected, unwrapping undone).
    let dump_path = dir.path().join("s.lammpstrj");
    let mut f = std::fs::File::create(&dump_path).unwrap();
    dump::write_frame(&mut f, &sys, 0).unwrap();
    drop(f);
    let back = lanes::initial::initial_state(&dump_path, &lanes::recipe::fit(&cfg)).unwrap();
    assert_eq!(back.cell.lx, 24.0);
    assert_eq!(back.cell.tilt, -4.8);
    // chemfiles' parser leaves values a few ulps off (see above).
    for i in 0..sys.len() {
        assert!((back.pos[i] - sys.pos[i]).amax() < 1e-13);
        assert!((back.vel[i] - sys.vel[i]).amax() < 1e-15);
        assert!((back.mass[i] - sys.mass[i]).abs() < 4.0 * f64::EPSILON * sys.mass[i]);
        assert!((back.radius[i] - sys.radius[i]).abs() < 4.0 * f64::EPSILON * sys.radius[i]);
    }
    // A file with more types than the config has species is refused with its name.
    let mut one = Config::default();
    one.species.truncate(1);
    let e = lanes::initial::initial_state(&data_path, &lanes::recipe::fit(&one))
        .unwrap_err()
        .to_string();
    assert!(e.contains("s.data") && e.contains("2 atom types"), "{e}");
}

/// A checkpoint read back holds the same bits: written again it is the same text (serde_json
/// parses floats exactly only with its `float_roundtrip` feature; without it some values came
/// back one unit in the last place off).
#[test]
fn a_checkpoint_reads_back_bit_for_bit() {
    let a = tempfile::tempdir().unwrap();
    small_run(a.path(), &["integrator.kind=\"verlet\""]).unwrap();
    let cfg = Config::load(None, &["system.box=[30.0,30.0]".into()]).unwrap();
    let first = a.path().join("final_state.json");
    let state = lanes::initial::read_checkpoint(&first, cfg.system.boundary).unwrap();
    let again = a.path().join("again.json");
    lanes::io::write_state(&state, &again).unwrap();
    let (x, y) = (
        std::fs::read(&first).unwrap(),
        std::fs::read(&again).unwrap(),
    );
    assert!(x == y, "the checkpoint changed on a read and write");
}

#[test]
fn a_run_continues_from_its_checkpoint() {
    let a = tempfile::tempdir().unwrap();
    small_run(a.path(), &["integrator.kind=\"verlet\""]).unwrap();
    let mut cfg = Config::load(
        None,
        &[
            "system.box=[30.0,30.0]".into(),
            "run.steps=200".into(),
            "output.pictures=false".into(),
            "integrator.kind=\"verlet\"".into(),
        ],
    )
    .unwrap();
    cfg.output.trajectory_every = 0;
    let state = lanes::initial::initial_state(
        &a.path().join("final_state.json"),
        &lanes::recipe::fit(&cfg),
    )
    .unwrap();
    assert_eq!(state.step, 300);
    let b = tempfile::tempdir().unwrap();
    let opts = lanes::run::RunOptions {
        out_dir: b.path().to_path_buf(),
        progress: false,
        replace: false,
    };
    lanes::run::execute(
        &cfg,
        lanes::run::Start::State(Box::new(state.clone())),
        &opts,
    )
    .unwrap();
    let end = lanes::initial::initial_state(
        &b.path().join("final_state.json"),
        &lanes::recipe::fit(&cfg),
    )
    .unwrap();
    assert_eq!(end.step, 500);
    assert!((end.time - 500.0 * 0.15).abs() < 1e-9);
    // The Lees-Edwards offset goes on from where it was: gdot * Ly * t, reduced to the cell.
    let total = 0.01 * 30.0 * end.time;
    assert!(
        (end.cell.tilt_total - total).abs() < 1e-9,
        "{} vs {total}",
        end.cell.tilt_total
    );
    assert!((end.cell.tilt - end.cell.reduce_tilt(total)).abs() < 1e-9);
    // A checkpoint with other boundaries is refused.
    let mut walls = cfg.clone();
    walls.system.boundary = BoundaryKind::Walls;
    walls.fluid.flow = "poiseuille".into();
    let e = lanes::initial::initial_state(
        &a.path().join("final_state.json"),
        &lanes::recipe::fit(&walls),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("system.boundary") && e.contains("final_state.json"),
        "{e}"
    );
}

/// Every file a run writes is read back: the dumps and data files by lanes and by chemfiles, the
/// states by `--initial`, the tables and JSON files as numbers. The start holds velocities of
/// the size that once came out as subnormals (-7.4e-323), which chemfiles refuses ("out of
/// range for double"): they are written as signed zeros.
#[test]
fn every_file_a_run_writes_reads_back_by_lanes_and_chemfiles() {
    let mut sys = sheared_state();
    sys.vel[0] = Vec2::new(-7.4e-323, f64::MIN_POSITIVE / 4.0);
    sys.vel[1] = Vec2::new(5e-324, -1e-310);
    let dir = tempfile::tempdir().unwrap();
    let set: Vec<String> = [
        "system.box=[24.0,24.0]",
        "run.steps=40",
        "output.sample_every=10",
        "output.trajectory_every=10",
        "output.checkpoint_every=20",
        "output.pictures=false",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let cfg = Config::load(None, &set).unwrap();
    let opts = lanes::run::RunOptions {
        out_dir: dir.path().to_path_buf(),
        progress: false,
        replace: false,
    };
    lanes::run::execute(&cfg, lanes::run::Start::State(Box::new(sys)), &opts).unwrap();
    let fit = lanes::recipe::fit(&cfg);
    let mut seen = vec![];
    for entry in std::fs::read_dir(dir.path()).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(
            !text.contains("e-32") || name.ends_with(".json"),
            "{name} holds a subnormal"
        );
        match path.extension().and_then(|e| e.to_str()).unwrap_or("") {
            "lammpstrj" => {
                let own = dump::read_frames(&path).unwrap();
                let n = dump::frame_count_chemfiles(&path).unwrap();
                assert_eq!(n, own.len(), "{name}");
                // One opening for all frames reads what an opening per frame reads.
                let mut once = dump::ChemfilesDump::open(&path).unwrap();
                assert_eq!(once.len(), n, "{name}");
                for (k, f) in own.iter().enumerate() {
                    let c = dump::read_frame_chemfiles(&path, k).unwrap();
                    assert_eq!(c.id.len(), f.id.len(), "{name} frame {k}");
                    let d = once.read(k).unwrap();
                    assert_eq!(
                        (
                            d.timestep,
                            &d.pos,
                            &d.vel,
                            &d.radius,
                            d.cell.lx,
                            d.cell.tilt
                        ),
                        (
                            c.timestep,
                            &c.pos,
                            &c.vel,
                            &c.radius,
                            c.cell.lx,
                            c.cell.tilt
                        ),
                        "{name} frame {k}"
                    );
                }
                lanes::initial::initial_state(&path, &fit).unwrap();
                lanes::analysis::analyze_dump(&path).unwrap();
            }
            "data" => {
                data::read_data(&path).unwrap();
                lanes::initial::initial_state(&path, &fit).unwrap();
                let mut t = chemfiles::Trajectory::open_with_format(&path, 'r', "LAMMPS Data")
                    .unwrap_or_else(|e| panic!("{name}: {e}"));
                let mut frame = chemfiles::Frame::new();
                t.read(&mut frame).unwrap_or_else(|e| panic!("{name}: {e}"));
                assert!(frame.size() > 0);
            }
            "json" => {
                let v: serde_json::Value = serde_json::from_str(&text).unwrap();
                assert!(v.is_object(), "{name}");
                if name.starts_with("final_state") || name.starts_with("checkpoint") {
                    lanes::initial::initial_state(&path, &fit).unwrap();
                }
            }
            "csv" => {
                let mut lines = text.lines();
                let header = lines.next().unwrap().split(',').count();
                for l in lines {
                    let cells: Vec<&str> = l.split(',').collect();
                    assert_eq!(cells.len(), header, "{name}: {l}");
                    for c in cells {
                        let x: f64 = c.parse().unwrap_or_else(|_| panic!("{name}: `{c}`"));
                        assert!(x.is_finite() && !x.is_subnormal(), "{name}: {c}");
                    }
                }
            }
            "toml" => drop(Config::load(Some(&path), &[]).unwrap()),
            _ => {}
        }
        seen.push(name);
    }
    seen.sort();
    for must in [
        "trajectory.lammpstrj",
        "final_state.data",
        "checkpoint.data",
        "timeseries.csv",
    ] {
        assert!(
            seen.iter().any(|s| s == must),
            "{must} not written: {seen:?}"
        );
    }
}
