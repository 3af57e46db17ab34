//! Renumbering the disks in memory (`integrator.sort_every`) moves them, not their physics: the
//! trajectories agree to rounding with and without it, and every output lists the disks in id
//! order whatever their order in memory.

use lanes::config::IntegratorKind;
use lanes::recipe::{self, Stage};
use lanes::system::System;

/// A prepared sheared state of about 3 000 disks, then `steps` steps of flow, renumbering every
/// `sort_every` steps (0: never), with `kind`.
fn sheared(kind: IntegratorKind, sort_every: u64, steps: u64) -> System {
    let mut c = lanes::bench::config_for(Some(3000));
    c.integrator.kind = kind;
    c.integrator.sort_every = sort_every;
    c.preparation.damped_until = 2.0;
    c.preparation.elastic_until = 2.0;
    let mut sys = recipe::prepare(&c).unwrap();
    let stage = Stage::new(0.8, true, steps);
    recipe::run_stage(&c, &mut sys, stage).unwrap();
    sys
}

#[test]
fn renumbered_runs_follow_the_same_trajectories() {
    for kind in [IntegratorKind::Verlet, IntegratorKind::Gear] {
        let plain = sheared(kind, 0, 300);
        let sorted = sheared(kind, 7, 300);
        assert!(plain.in_id_order());
        assert!(
            !sorted.in_id_order(),
            "{kind:?}: the disks were never moved"
        );
        let sorted = sorted.by_id();
        let (mut dx, mut dv) = (0.0f64, 0.0f64);
        // Wrapped states: the two runs wrap on different steps (a renumbering rebuilds the list).
        let states = plain.wrapped_states().zip(sorted.wrapped_states());
        for (i, ((xa, va, ia), (xb, vb, ib))) in states.enumerate() {
            dx = dx.max(plain.cell.min_image(xa - xb).0.amax());
            dv = dv.max((va - vb).amax());
            assert_eq!(plain.kind[i], sorted.kind[i]);
            assert_eq!(ia, ib, "{kind:?}: disk {i}");
        }
        eprintln!("{kind:?}: renumbered every 7 steps, largest deviation dx {dx:e}, dv {dv:e}");
        // Sums of forces in another order: rounding, grown by the chaos of 300 dense steps.
        assert!(dx < 1e-9 && dv < 1e-9, "{kind:?}: dx {dx:e}, dv {dv:e}");
    }
}

#[test]
fn spatial_order_is_a_permutation_and_by_id_undoes_it() {
    let sys = sheared(IntegratorKind::Verlet, 0, 20);
    let order = sys.spatial_order(&lanes::params::Tuning::default());
    let mut seen = vec![false; sys.len()];
    for &k in &order {
        assert!(!seen[k as usize]);
        seen[k as usize] = true;
    }
    let mut moved = sys.clone();
    moved.reorder(&order, &lanes::params::Tuning::default());
    assert!(!moved.in_id_order());
    assert_eq!(*moved.by_id(), sys);
    // Neighbours in memory are neighbours in space: the mean distance of consecutive disks
    // falls well below that of the Morton numbering the shear has mixed.
    let gap = |s: &System| {
        (1..s.len())
            .map(|k| s.cell.min_image(s.pos[k] - s.pos[k - 1]).0.norm())
            .sum::<f64>()
            / (s.len() - 1) as f64
    };
    assert!(gap(&moved) <= gap(&sys), "{} vs {}", gap(&moved), gap(&sys));
}

#[test]
fn outputs_list_the_disks_in_id_order() {
    let sys = sheared(IntegratorKind::Verlet, 0, 20);
    let mut moved = sys.clone();
    let reversed: Vec<u32> = (0..sys.len() as u32).rev().collect();
    moved.reorder(&reversed, &lanes::params::Tuning::default());
    let dump = |s: &System| {
        let mut out = Vec::new();
        lanes::io::dump::write_frame(&mut out, s, 7).unwrap();
        String::from_utf8(out).unwrap()
    };
    assert_eq!(dump(&moved), dump(&sys));
    assert_eq!(
        lanes::io::data::to_data_string(&moved),
        lanes::io::data::to_data_string(&sys)
    );
    let dir = tempfile::tempdir().unwrap();
    let cfg = lanes::bench::config_for(Some(3000));
    let saved = |s: &System, name: &str| {
        let json = dir.path().join(name);
        lanes::io::write_state(s, &json).unwrap();
        lanes::initial::read_checkpoint(&json, cfg.system.boundary).unwrap()
    };
    let back = saved(&moved, "moved.json");
    assert!(back.in_id_order());
    assert_eq!(back, saved(&sys, "plain.json"));
}
