//! `lanes bench` on a small system: both integrators and the parallel run are timed from the
//! warmed-up state, and the JSON line carries the keys the issue names.

mod common;

#[test]
fn bench_reports_rates_builds_and_the_json_keys() {
    let r = lanes::bench::run(&lanes::bench::BenchOptions {
        particles: Some(400),
        steps: 30,
        warmup_steps: 20,
        with_lammps: false,
        threads: 2,
        repeat: 2,
    })
    .unwrap();
    assert!(
        r.particles > 300 && r.particles < 500,
        "{} disks",
        r.particles
    );
    assert_eq!((r.steps, r.warmup_steps, r.repeat), (30, 20, 2));
    for rate in [r.engine_verlet, r.engine_gear, r.engine_verlet_parallel] {
        assert!(rate.is_finite() && rate > 0.0, "rate {rate}");
    }
    assert!(r.builds_per_step > 0.0 && r.builds_per_step < 1.0);
    assert!(r.lammps.is_none() && r.ratio_verlet.is_none());
    // Rates the best of the rounds, ratios the median of the rounds' ratios.
    assert_eq!(r.rounds.len(), 2);
    let best = r.rounds.iter().map(|x| x.verlet).fold(0.0, f64::max);
    assert_eq!(r.engine_verlet, best);
    let cost = lanes::bench::median(r.rounds.iter().map(|x| x.verlet / x.gear));
    assert_eq!(r.gear_cost, cost);
    let json: serde_json::Value = serde_json::to_value(&r).unwrap();
    for key in [
        "engine_verlet",
        "engine_gear",
        "lammps",
        "ratio_verlet",
        "ratio_gear",
    ] {
        assert!(json.get(key).is_some(), "JSON has no {key}");
    }
}

/// A scaling benchmark small enough for a test: 300 and 600 disks, 6000 particle-steps a
/// size, on `threads` threads for `repeat` rounds, LAMMPS up to `lammps_max` disks if given.
fn small_scaling(
    threads: usize,
    repeat: usize,
    lammps_max: Option<usize>,
) -> lanes::bench::ScalingOptions {
    lanes::bench::ScalingOptions {
        sizes: vec![300, 600],
        particle_steps: 6000.0,
        min_steps: 15,
        warmup_steps: 10,
        threads,
        repeat,
        states: None,
        with_lammps: lammps_max.is_some(),
        lammps_max: lammps_max.unwrap_or(100_000),
    }
}

/// The scaling benchmark: every size timed in every round, the spread the fastest size's rate
/// over the slowest's within each round, and the parallel runs only from
/// PARALLEL_MIN_PARTICLES disks.
#[test]
fn scaling_times_every_size_in_every_round() {
    let r = lanes::bench::scaling(&small_scaling(2, 3, None)).unwrap();
    assert_eq!((r.rows.len(), r.repeat, r.cost_spread.len()), (2, 3, 3));
    for row in &r.rows {
        assert_eq!(row.verlet.len(), 3);
        assert!(row.verlet_parallel.is_empty() && row.parallel_speedup.is_none());
        assert_eq!(row.steps, (6000 / row.particles as u64).max(15));
        let best = row.verlet.iter().copied().fold(0.0, f64::max);
        assert_eq!(row.verlet_best, best);
        assert!(row.lammps.is_empty() && row.vs_lammps.is_none());
    }
    for (k, &s) in r.cost_spread.iter().enumerate() {
        let (a, b) = (r.rows[0].verlet[k], r.rows[1].verlet[k]);
        assert_eq!(s, a.max(b) / a.min(b));
    }
    let mut sorted = r.cost_spread.clone();
    sorted.sort_by(f64::total_cmp);
    assert_eq!(r.cost_spread_median, sorted[1]);
}

#[test]
fn median_of_odd_and_even_counts() {
    use lanes::bench::median;
    assert_eq!(median([3.0, 1.0, 2.0]), 2.0);
    assert_eq!(median([4.0, 1.0, 3.0, 2.0]), 2.5);
    assert!(median([]).is_nan());
}

/// The scaling bench's kept states: made and written once, then read back the same (in the
/// same order); a file whose disk count is not the case's is refused, naming the file.
#[test]
fn warmed_states_are_kept_and_checked() {
    let dir = std::env::temp_dir().join(format!("lanes-bench-states-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let cfg = lanes::bench::config_for(Some(300));
    let made = lanes::bench::warmed_state(&cfg, 10, Some(&dir)).unwrap();
    let checkpoints = || -> Vec<std::path::PathBuf> {
        (std::fs::read_dir(&dir).unwrap())
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "json"))
            .collect()
    };
    assert_eq!(checkpoints().len(), 1, "{:?}", checkpoints());
    let read = lanes::bench::warmed_state(&cfg, 10, Some(&dir)).unwrap();
    assert_eq!(
        (&made.pos, &made.vel, &made.id),
        (&read.pos, &read.vel, &read.id)
    );
    // The file of another size under this case's name.
    let other = lanes::bench::config_for(Some(600));
    let theirs = lanes::bench::warmed_state(&other, 10, Some(&dir)).unwrap();
    assert!(theirs.len() != read.len());
    let files = checkpoints();
    let (mine, big) = (files_of(&files, read.len()), files_of(&files, theirs.len()));
    std::fs::copy(&big, &mine).unwrap();
    let err = lanes::bench::warmed_state(&cfg, 10, Some(&dir))
        .unwrap_err()
        .to_string();
    assert!(
        err.contains(mine.to_str().unwrap()) && err.contains("disks where the case has"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The file among `files` named for `disks` disks.
fn files_of(files: &[std::path::PathBuf], disks: usize) -> std::path::PathBuf {
    let tag = format!("bench-{disks}-disks-");
    files
        .iter()
        .find(|f| f.to_str().unwrap().contains(&tag))
        .unwrap()
        .clone()
}

/// Bad bench flags are refused before anything runs, naming the flag and the value.
#[test]
fn bad_bench_flags_are_refused_by_name() {
    for (args, flag, value) in [
        (&["--steps", "0"][..], "--steps", "'0'"),
        (&["--scaling", "1000,50"][..], "--scaling", "'50'"),
        (
            &["--scaling", "1000", "--particle-steps=-3"][..],
            "--particle-steps",
            "'-3'",
        ),
        (&["--repeat", "0"][..], "--repeat", "'0'"),
        (&["--threads", "0"][..], "--threads", "'0'"),
        // Counts the scaled case cannot take (no disk; a box smaller than its biggest disks
        // and skins), refused as a config is.
        (
            &["--particles", "0", "--no-lammps"][..],
            "--particles",
            "= 0:",
        ),
        (
            &["--particles", "5", "--no-lammps"][..],
            "--particles",
            "= 5:",
        ),
    ] {
        let mut all = vec!["bench".to_string()];
        all.extend(args.iter().map(|a| a.to_string()));
        let out = common::cli::lanes(&all);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?} ran");
        assert!(err.contains(flag) && err.contains(value), "{args:?}: {err}");
    }
}

/// `lanes bench --fluid` times the coupled and the particle-only step of the same disks on the
/// channel's grid, and the solver on every grid of its scaling (no speed asserted: that is what
/// the benchmark reports).
#[test]
fn fluid_bench_times_the_coupled_step_and_every_grid() {
    let r = lanes::bench::fluid::run(20, 1, 0.0).unwrap();
    assert_eq!(r.grid, [22, 11]);
    assert!(r.disks > 400, "{} disks", r.disks);
    assert!(r.coupled_step_seconds > 0.0 && r.particle_step_seconds > 0.0);
    assert!(
        r.coupled_cost.is_finite() && r.coupled_cost > 0.0,
        "{}",
        r.coupled_cost
    );
    let names: Vec<&str> = r.couplings.iter().map(|c| c.name.as_str()).collect();
    let want: Vec<&str> = lanes::bench::fluid::COUPLINGS.iter().map(|c| c.0).collect();
    assert_eq!(names, want);
    assert!(
        (r.couplings.iter()).all(|c| c.step_seconds > 0.0 && c.cost.is_finite() && c.cost > 0.0),
        "{:?}",
        r.couplings
    );
    let grids: Vec<[usize; 2]> = r.scaling.iter().map(|g| [g.nx, g.ny]).collect();
    assert_eq!(grids, lanes::bench::fluid::GRIDS);
    for g in &r.scaling {
        assert!(
            g.step_seconds > 0.0
                && g.ns_per_cell_log.is_finite()
                && g.crank_nicolson_step_seconds > 0.0
                && g.crank_nicolson_ns_per_cell_log.is_finite(),
            "{g:?}"
        );
    }
    let sheared: Vec<usize> = r.sheared.iter().map(|g| g.nx).collect();
    assert_eq!(sheared, [29, 100, 200]);
    assert!(
        (r.sheared.iter()).all(|g| g.sheared_step_seconds > 0.0
            && g.periodic_step_seconds > 0.0
            && g.cost.is_finite()),
        "{:?}",
        r.sheared
    );
}

/// The scaling benchmark with LAMMPS: every size up to `lammps_max` timed by LAMMPS in every
/// round at one skin (the best of the first round's), larger ones not.
#[test]
#[ignore = "runs LAMMPS (scripts/test includes it when lmp is installed)"]
fn live_scaling_times_lammps_up_to_its_largest_size() {
    let runner = lanes::lammps::runner::lmp_available();
    assert!(runner, "{}", lanes::lammps::runner::missing_lmp());
    let r = lanes::bench::scaling(&small_scaling(1, 2, Some(400))).unwrap();
    let (small, large) = (&r.rows[0], &r.rows[1]);
    assert_eq!(small.lammps.len(), 2);
    assert!(lanes::bench::SCALING_SKINS.contains(&small.lammps_skin.unwrap()));
    assert!(small.vs_lammps.unwrap() > 0.0 && small.lammps.iter().all(|&x| x > 0.0));
    assert!(large.lammps.is_empty() && large.vs_lammps.is_none());
}
