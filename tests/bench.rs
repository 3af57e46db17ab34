//! `lanes bench` on a small system: both integrators and the parallel run are timed from the
//! warmed-up state, and the JSON line carries the keys the issue names.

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
