//! The Verlet list gives exactly the brute-force forces on dense states with Lees-Edwards
//! offsets (pairs across the sheared boundary included, species or per-disk masses), never
//! misses a contact while shearing, and the pair forces conserve momentum.

mod common;
use lanes::boundary::Vec2;
use lanes::config::{BoundaryKind, IntegratorKind, RebuildKind};
use lanes::integrate::Dynamics;
use lanes::recipe::{Stage, dynamics};
use rand::{RngExt, SeedableRng};

fn brute_pairs(n: usize) -> Vec<[u32; 2]> {
    (0..n)
        .flat_map(|i| (i + 1..n).map(move |j| [i as u32, j as u32]))
        .collect()
}

/// The dynamics of one step without fluid (contacts only), e = 0.8.
fn dry_forces(cfg: &lanes::config::Config, sys: &mut lanes::system::System) -> Dynamics {
    let stage = Stage::new(0.8, false, 1);
    dynamics(cfg, sys, stage).unwrap()
}

#[test]
fn list_forces_equal_all_pairs_with_lees_edwards_offsets() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let mut crossing = 0;
    for seed in 0..6u64 {
        let (mut cfg, mut sys) = common::dense(40.0, 36.0, 0.6, seed, BoundaryKind::LeesEdwards);
        cfg.fluid.viscosity = 0.01;
        // A random tilt (including across a flip) and random velocities.
        let tilt = (rng.random::<f64>() - 0.5) * sys.cell.lx;
        sys.set_tilt(tilt);
        sys.cell.tilt_rate = 0.36;
        for v in &mut sys.vel {
            *v = Vec2::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5);
        }
        if seed % 2 == 1 {
            // Per-disk masses: the loops' variant with a reduced mass per pair.
            for m in &mut sys.mass {
                *m *= 0.5 + rng.random::<f64>();
            }
        }
        sys.wrap_all(&lanes::params::Tuning::default());
        let mut d = dry_forces(&cfg, &mut sys);
        d.forces.compute(&mut sys);
        let list_forces = sys.force.clone();
        let stats = d.forces.stats;
        let mut brute = sys.clone();
        brute.clear_forces(&lanes::params::Tuning::default());
        let bstats = d
            .forces
            .contacts
            .pair_forces(&brute_pairs(brute.len()), &mut brute);
        assert_eq!(
            stats.contacts, bstats.contacts,
            "seed {seed}: contact count"
        );
        assert!(
            stats.contacts > 100,
            "seed {seed}: dense state has {} contacts",
            stats.contacts
        );
        for [i, j] in brute_pairs(sys.len()) {
            let (i, j) = (i as usize, j as usize);
            let raw = sys.pos[i] - sys.pos[j];
            let (dd, ny) = sys.cell.min_image(raw);
            if ny != 0.0 && dd.norm() < sys.radius[i] + sys.radius[j] {
                crossing += 1;
            }
        }
        for (i, (f, b)) in list_forces.iter().zip(&brute.force).enumerate() {
            let diff = (f - b).norm();
            assert!(
                diff < 1e-12,
                "seed {seed} particle {i}: list vs brute force differ by {diff:e}"
            );
        }
        let total: Vec2 = list_forces.iter().sum();
        assert!(
            total.norm() < 1e-12,
            "seed {seed}: pair forces sum to {}",
            total.norm()
        );
    }
    assert!(
        crossing > 20,
        "only {crossing} contacts across the sheared boundary were tested"
    );
}

/// Step a dense state and check at every step that the list holds every contact.
fn check_no_contact_missed(
    boundary: BoundaryKind,
    flow: &str,
    kind: IntegratorKind,
    check_budget: Option<usize>,
    rebuild: RebuildKind,
) {
    let (mut cfg, mut sys) = common::dense(36.0, 36.0, 0.6, 3, boundary);
    cfg.integrator.kind = kind;
    cfg.integrator.rebuild = rebuild;
    cfg.fluid.flow = flow.into();
    cfg.fluid.shear_rate = 0.05;
    cfg.integrator.skin = 0.4;
    let steps = 600;
    let mut d = dynamics(&cfg, &mut sys, Stage::new(0.8, true, steps)).unwrap();
    if let Some(b) = check_budget {
        d.forces.list.tuning.check_budget = b;
    }
    let mut integ = lanes::recipe::integrator(cfg.integrator.kind);
    integ.setup(&mut sys, &mut d);
    let all = brute_pairs(sys.len());
    // Force evaluations of disks lying outside the cell (positions are wrapped only at builds).
    let mut outside = 0;
    for step in 0..steps {
        integ.step(&mut sys, &mut d);
        let mut probe = sys.clone();
        d.forces.apply_terms(&mut probe, sys.time);
        let b = d.forces.contacts.pair_forces(&all, &mut probe);
        // The force field's own path (image codes of the build, disks moved on continuously).
        let mut listed = sys.clone();
        let mut field = d.forces.clone();
        field.compute(&mut listed);
        assert_eq!(
            field.stats.contacts, b.contacts,
            "{boundary:?} {kind:?} step {step}: the list misses contacts"
        );
        for i in 0..sys.len() {
            let diff = (listed.force[i] - probe.force[i]).norm();
            assert!(
                diff < 1e-12,
                "{boundary:?} {kind:?} step {step} disk {i}: force differs from all pairs by {diff:e}"
            );
        }
        outside += (sys.wrapped_states().zip(&sys.pos))
            .filter(|((x, _, _), p)| x != *p)
            .count();
    }
    assert!(
        outside > 20,
        "{boundary:?}: only {outside} forces on disks outside the cell were checked"
    );
    let list = &d.forces.list;
    eprintln!(
        "{boundary:?} {kind:?} budget {check_budget:?}: {} builds, {} kept",
        list.builds, list.kept
    );
    assert!(list.builds > 10, "the test must exercise rebuilds");
    if rebuild == RebuildKind::Lanes {
        assert!(
            list.kept > 50,
            "the test must exercise kept lists ({})",
            list.kept
        );
    }
}

#[test]
fn no_contact_missed_under_shear() {
    let cases = [
        (BoundaryKind::LeesEdwards, "shear", IntegratorKind::Verlet),
        (BoundaryKind::LeesEdwards, "shear", IntegratorKind::Gear),
        (
            BoundaryKind::LeesEdwards,
            "shear",
            IntegratorKind::LammpsVerlet,
        ),
        (BoundaryKind::Walls, "poiseuille", IntegratorKind::Verlet),
        (BoundaryKind::Periodic, "rest", IntegratorKind::Verlet),
    ];
    // The default budget of the fast-disk checks, and none: lists then live until the check
    // finds a pair outside the list touching (or a box flip), so the check alone keeps every
    // contact.
    for (boundary, flow, kind) in cases {
        for budget in [None, Some(usize::MAX)] {
            check_no_contact_missed(boundary, flow, kind, budget, RebuildKind::Lanes);
        }
    }
    // LAMMPS's own rule (check yes, reduced by the motion of the box's corners), as the
    // LAMMPS-compatible mode runs it, on the sheared and the walled boxes.
    for (boundary, flow) in [
        (BoundaryKind::LeesEdwards, "shear"),
        (BoundaryKind::Walls, "poiseuille"),
    ] {
        let kind = IntegratorKind::LammpsVerlet;
        check_no_contact_missed(boundary, flow, kind, None, RebuildKind::Lammps);
    }
}

#[test]
fn walls_and_small_boxes_fall_back_to_all_pairs_contacts_first() {
    let (_, sys) = common::dense(16.0, 16.0, 0.5, 1, BoundaryKind::Walls);
    let mut list = lanes::neighbor::VerletList::new(0.5, Default::default());
    list.build(&sys);
    let all: Vec<[u32; 2]> = brute_pairs(sys.len())
        .into_iter()
        .filter(|&[i, j]| {
            let (d, _) = sys
                .cell
                .min_image(sys.pos[i as usize] - sys.pos[j as usize]);
            d.norm() < sys.radius[i as usize] + sys.radius[j as usize] + 0.5
        })
        .collect();
    let mut listed = list.pairs.clone();
    listed.sort();
    assert_eq!(listed, all);
    // Touching pairs first (one chunk here), each part in build order.
    let touching = |&[i, j]: &[u32; 2]| {
        let (d, _) = sys
            .cell
            .min_image(sys.pos[i as usize] - sys.pos[j as usize]);
        d.norm() < sys.radius[i as usize] + sys.radius[j as usize]
    };
    let contacts = list.pairs.iter().take_while(|p| touching(p)).count();
    assert!(contacts > 10, "only {contacts} contacts");
    assert!(list.pairs[contacts..].iter().all(|p| !touching(p)));
    for part in [&list.pairs[..contacts], &list.pairs[contacts..]] {
        assert!(part.is_sorted(), "each part keeps the build order");
    }
}

/// Disks shifted by whole periods far outside the cell: the pairs' images lie beyond the code
/// table, the list falls back to the minimum image, and the forces are still those of all pairs.
#[test]
fn far_images_fall_back_to_the_minimum_image() {
    let (cfg, mut sys) = common::dense(40.0, 36.0, 0.6, 11, BoundaryKind::LeesEdwards);
    sys.set_tilt(3.0);
    sys.wrap_all(&lanes::params::Tuning::default());
    let lx = sys.cell.lx;
    for (k, p) in sys.pos.iter_mut().enumerate() {
        p.x += (k % 7) as f64 * 4.0 * lx;
    }
    let mut d = dry_forces(&cfg, &mut sys);
    d.forces.list.build(&sys);
    assert!(
        d.forces.list.codes.is_empty(),
        "images up to 24 periods away cannot all be coded"
    );
    let mut listed = sys.clone();
    listed.clear_forces(&lanes::params::Tuning::default());
    let tuning = d.forces.tuning;
    let mut scratch = lanes::model::pairs::Scratch::default();
    let l = (d.forces.contacts).add_forces(
        true,
        &d.forces.list,
        &mut scratch,
        false,
        &tuning,
        &mut listed,
    );
    let mut brute = sys.clone();
    brute.clear_forces(&lanes::params::Tuning::default());
    let b = d
        .forces
        .contacts
        .pair_forces(&brute_pairs(brute.len()), &mut brute);
    assert!(b.contacts > 100);
    assert_eq!(l.contacts, b.contacts);
    for i in 0..sys.len() {
        let diff = (listed.force[i] - brute.force[i]).norm();
        assert!(diff < 1e-12, "disk {i}: {diff:e}");
    }
}

/// Rows of disks sliding past each other with the flow, v = u(y) exactly: the non-affine
/// displacement stays zero and only the shear brings the rows into contact, so the list must be
/// rebuilt on the affine term of the rule alone (with that term dropped this test fails).
#[test]
fn shear_alone_never_hides_a_contact() {
    use lanes::boundary::Cell;
    use lanes::system::{Species, System};
    let (rows, per_row, h, w) = (8, 12, 1.7, 3.0);
    let (lx, ly, gdot) = (per_row as f64 * w, rows as f64 * h, 0.05);
    let mut cfg = lanes::config::Config::default();
    cfg.system.boundary = BoundaryKind::LeesEdwards;
    cfg.system.box_size = [lx, ly];
    cfg.fluid.flow = "shear".into();
    cfg.fluid.shear_rate = gdot;
    cfg.integrator.skin = 0.2;
    let disk = Species {
        name: "a".into(),
        radius: 1.0,
        mass: std::f64::consts::PI,
    };
    let mut sys = System::new(Cell::lees_edwards(lx, ly, gdot), vec![disk]);
    for r in 0..rows {
        let y = (r as f64 + 0.5) * h;
        for k in 0..per_row {
            let x = (k as f64 + 0.5 * (r % 2) as f64) * w;
            sys.push(0, Vec2::new(x, y), Vec2::new(gdot * (y - 0.5 * ly), 0.0));
        }
    }
    let steps = 100;
    cfg.integrator.kind = IntegratorKind::Verlet;
    let stage = Stage::new(0.8, true, steps);
    let (mut d, mut integ) = common::stepper(&cfg, &mut sys, stage);
    assert_eq!(d.forces.stats.contacts, 0, "the rows start apart");
    let all = brute_pairs(sys.len());
    let mut touched = 0;
    for step in 0..steps {
        integ.step(&mut sys, &mut d);
        let mut probe = sys.clone();
        probe.clear_forces(&lanes::params::Tuning::default());
        let b = d.forces.contacts.pair_forces(&all, &mut probe);
        assert_eq!(
            d.forces.stats.contacts, b.contacts,
            "step {step}: the list misses contacts brought by the shear"
        );
        touched = touched.max(b.contacts);
    }
    assert!(touched > 50, "the rows must collide ({touched} contacts)");
}

/// A build lists exactly the pairs whose nearest images lie within r_i + r_j + skin, each once,
/// with the image code of that image (Lees-Edwards at random tilts, walls, periodic; two
/// skins): no pair missing, none extra, none twice.
#[test]
fn a_build_lists_exactly_the_pairs_within_the_cutoff() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    for (seed, boundary) in [
        (0, BoundaryKind::LeesEdwards),
        (1, BoundaryKind::LeesEdwards),
        (2, BoundaryKind::LeesEdwards),
        (3, BoundaryKind::Walls),
        (4, BoundaryKind::Periodic),
    ] {
        let (_, mut sys) = common::dense(40.0, 36.0, 0.6, seed, boundary);
        if boundary == BoundaryKind::LeesEdwards {
            sys.set_tilt((rng.random::<f64>() - 0.5) * sys.cell.lx);
        }
        sys.wrap_all(&lanes::params::Tuning::default());
        for skin in [0.3, 1.0] {
            let mut list = lanes::neighbor::VerletList::new(skin, Default::default());
            list.build(&sys);
            let shifts = lanes::neighbor::ImageShifts::new(&sys.cell);
            let cut = |i: usize, j: usize| sys.radius[i] + sys.radius[j] + skin;
            let mut listed = std::collections::BTreeSet::new();
            for (k, &[i, j]) in list.pairs.iter().enumerate() {
                let (i, j) = (i as usize, j as usize);
                assert!(
                    listed.insert((i.min(j), i.max(j))),
                    "seed {seed} skin {skin}: pair ({i}, {j}) listed twice"
                );
                let d = match list.codes.get(k) {
                    Some(&c) => sys.pos[i] - sys.pos[j] - shifts.get(c).0,
                    None => sys.cell.min_image(sys.pos[i] - sys.pos[j]).0,
                };
                assert!(
                    d.norm() < cut(i, j) * (1.0 + 1e-12),
                    "seed {seed} skin {skin}: pair ({i}, {j}) listed {} apart, cutoff {}",
                    d.norm(),
                    cut(i, j)
                );
            }
            let mut within = 0;
            for [i, j] in brute_pairs(sys.len()) {
                let (i, j) = (i as usize, j as usize);
                let d = sys.cell.min_image(sys.pos[i] - sys.pos[j]).0.norm();
                if d < cut(i, j) * (1.0 - 1e-12) {
                    within += 1;
                    assert!(
                        listed.contains(&(i, j)),
                        "seed {seed} skin {skin}: pair ({i}, {j}) {d} apart not listed"
                    );
                }
            }
            assert!(
                within > 100,
                "seed {seed}: only {within} pairs within the cutoff"
            );
            assert!(
                listed.len() <= within + 2,
                "seed {seed} skin {skin}: {} pairs listed, {within} within the cutoff",
                listed.len()
            );
        }
    }
}
