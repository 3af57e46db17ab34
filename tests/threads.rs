//! Results do not depend on the thread count: the same state stepped on 1 and 2 threads (a
//! system large enough for the multi-threaded paths) ends bit for bit identical.

mod common;
use lanes::config::IntegratorKind;
use lanes::recipe::{self, Stage};

/// The state after 60 steps on `threads` threads, with the list's builds and kept steps.
fn run(threads: usize, kind: IntegratorKind) -> (lanes::system::System, u64, u64) {
    run_with(common::large(), threads, kind)
}

/// [`run`] for `disks` disks.
fn run_with(
    disks: usize,
    threads: usize,
    kind: IntegratorKind,
) -> (lanes::system::System, u64, u64) {
    let cfg = common::standard(disks);
    let mut c = cfg.clone();
    c.integrator.kind = kind;
    c.preparation.damped_until = 1.0;
    c.preparation.elastic_until = 1.0;
    // Renumbered in memory along the way (the parallel gathers of the re-sort).
    c.integrator.sort_every = 25;
    common::with_threads(threads, || {
        let mut sys = recipe::prepare(&c).unwrap();
        let mut d = recipe::dynamics(&c, &mut sys, Stage::new(0.8, true, 60)).unwrap();
        let mut integ = lanes::recipe::integrator(kind);
        integ.setup(&mut sys, &mut d);
        // In one stretch, as the runs step: a small system on two threads is stepped by a team.
        let tuning = d.forces.tuning;
        lanes::parallel::keep_awake(sys.len(), &tuning, || {
            let t0 = std::time::Instant::now();
            while threads > 1
                && tuning.team_sized(sys.len())
                && !lanes::parallel::team::active()
                && t0.elapsed().as_secs() < 10
            {
                std::hint::spin_loop();
            }
            assert_eq!(
                lanes::parallel::teamed(&tuning, sys.len()),
                threads > 1 && tuning.team_sized(sys.len())
            );
            for _ in 0..60 {
                integ.advance(&mut sys, &mut d);
            }
        });
        assert!(d.forces.list.builds >= 2);
        assert!(!sys.in_id_order());
        (sys, d.forces.list.builds, d.forces.list.kept)
    })
}

#[test]
fn one_and_two_threads_give_identical_trajectories() {
    for kind in [IntegratorKind::Verlet, IntegratorKind::Gear] {
        let (a, builds_a, kept_a) = run(1, kind);
        let (b, builds_b, kept_b) = run(2, kind);
        assert!(a.len() > lanes::params::Tuning::default().parallel_min_disks);
        // The fast-disk check of the kept list ran (on all threads with two) and decided alike.
        assert!(kept_a > 0, "{kind:?}: the check never kept the list");
        assert_eq!((builds_a, kept_a), (builds_b, kept_b), "{kind:?}");
        assert!(
            a.pos == b.pos && a.vel == b.vel && a.image == b.image,
            "{kind:?}: thread count changed the result"
        );
    }
}

/// The paper's 1 455 disks on two threads (a team: the helper takes half of every pass, the
/// force loop's segments and the neighbour search) end bit for bit where one thread ends.
#[test]
fn a_team_of_two_gives_the_trajectory_of_one_thread() {
    for kind in [IntegratorKind::Verlet, IntegratorKind::Gear] {
        let (a, builds_a, kept_a) = run_with(1455, 1, kind);
        let (b, builds_b, kept_b) = run_with(1455, 2, kind);
        assert!(
            builds_a >= 2 && kept_a > 0,
            "{kind:?}: {builds_a} builds, {kept_a} kept"
        );
        assert_eq!((builds_a, kept_a), (builds_b, kept_b), "{kind:?}");
        assert!(
            a.pos == b.pos && a.vel == b.vel && a.image == b.image,
            "{kind:?}: the team changed the result"
        );
    }
}

/// Above the threshold the list is scattered in two halves, each owning a range of disks and
/// setting aside its forces on the other's: the sum equals one scatter of the same pairs.
#[test]
fn two_halves_give_the_forces_of_one_scatter() {
    let cfg = common::standard(common::large());
    let mut c = cfg.clone();
    c.preparation.damped_until = 1.0;
    c.preparation.elastic_until = 1.0;
    let mut sys = recipe::prepare(&c).unwrap();
    let stage = Stage::new(0.8, true, 1);
    let mut d = recipe::dynamics(&c, &mut sys, stage).unwrap();
    d.forces.compute(&mut sys);
    let mut one = sys.clone();
    d.forces.apply_terms(&mut one, sys.time);
    let b = d
        .forces
        .contacts
        .pair_forces(&d.forces.list.pairs, &mut one);
    assert_eq!(d.forces.stats.contacts, b.contacts);
    assert!(b.contacts > 10_000, "{} contacts", b.contacts);
    let worst = (sys.force.iter().zip(&one.force))
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, f64::max);
    assert!(worst < 1e-12, "halves and one scatter differ by {worst:e}");
}

/// `keep_awake` returns what its work returns, from outside the pool, inside it, nested, and
/// inside jobs of a parallel iterator (as `lanes reproduce` runs its simulations), without
/// hanging: a poller that lands on the thread of the work returns at once.
#[test]
fn keep_awake_runs_its_work_wherever_it_is_called() {
    use lanes::parallel::keep_awake;
    use rayon::prelude::*;
    let tuning = lanes::params::Tuning::default();
    let big = tuning.parallel_min_disks;
    let sum = |k: u64| (0..10_000u64).into_par_iter().map(|i| i * k).sum::<u64>();
    let want = |k: u64| k * 10_000 * 9_999 / 2;
    assert_eq!(keep_awake(big, &tuning, || sum(1)), want(1));
    assert_eq!(keep_awake(10, &tuning, || sum(2)), want(2));
    for threads in [1, 2, 3] {
        common::with_threads(threads, || {
            assert_eq!(
                keep_awake(big, &tuning, || keep_awake(big, &tuning, || sum(3))),
                want(3)
            );
            let jobs: Vec<u64> = (0..8u64)
                .into_par_iter()
                .map(|k| keep_awake(big, &tuning, || sum(k)))
                .collect();
            assert_eq!(jobs, (0..8).map(want).collect::<Vec<_>>());
            // A panic in the work reaches the caller (the pollers stop).
            let caught =
                std::panic::catch_unwind(|| keep_awake(big, &tuning, || -> u64 { panic!("work") }));
            assert!(caught.is_err());
            assert_eq!(keep_awake(big, &tuning, || sum(4)), want(4));
        });
    }
}
