//! The segregation parameter: exact on hand-computed states, small for random mixtures, large
//! for striped states.

mod common;
use lanes::analysis::{Strips, segregation};
use lanes::boundary::{Cell, Vec2};
use lanes::config::BoundaryKind;
use lanes::system::{Species, System};
use std::f64::consts::PI;

fn two_species(cell: Cell, r_big: f64, r_small: f64) -> System {
    System::new(
        cell,
        vec![
            Species {
                name: "small".into(),
                radius: r_small,
                mass: 1.0,
            },
            Species {
                name: "big".into(),
                radius: r_big,
                mass: 1.0,
            },
        ],
    )
}

#[test]
fn hand_computed_two_strip_example() {
    // Box 4 x 2, strips of height 1. A big disk (r = 0.5) fills part of strip 0, a small one
    // (r = 0.5) part of strip 1: a_b - a_s = +pi/16, -pi/16, so delta = pi/16.
    let mut sys = two_species(Cell::periodic(4.0, 2.0), 0.5, 0.5);
    sys.push(1, Vec2::new(1.0, 0.5), Vec2::zeros());
    sys.push(0, Vec2::new(3.0, 1.5), Vec2::zeros());
    let s = Strips::measure(&sys, 1.0);
    assert!((s.area_fraction[1][0] - PI / 16.0).abs() < 1e-15);
    assert!((s.delta(1, 0) - PI / 16.0).abs() < 1e-15);
}

#[test]
fn disk_on_a_strip_boundary_splits_in_halves_and_wraps() {
    // A disk centred on y = 1 puts half its area in each strip; one centred on y = 0 of a
    // periodic box puts half in the top strip.
    let mut sys = two_species(Cell::periodic(4.0, 3.0), 0.8, 0.5);
    sys.push(1, Vec2::new(1.0, 1.0), Vec2::zeros());
    sys.push(1, Vec2::new(3.0, 0.0), Vec2::zeros());
    let s = Strips::measure(&sys, 1.0);
    let half = 0.5 * PI * 0.64 / 4.0;
    assert!((s.area_fraction[1][0] - 2.0 * half).abs() < 1e-14);
    assert!((s.area_fraction[1][1] - half).abs() < 1e-14);
    assert!((s.area_fraction[1][2] - half).abs() < 1e-14);
    let total: f64 = s.area_fraction[1].iter().sum::<f64>() * 4.0;
    assert!((total - 2.0 * PI * 0.64).abs() < 1e-13, "area is conserved");
}

#[test]
fn random_mixture_is_small_and_stripes_are_large() {
    let (_, sys) = common::dense(100.0, 100.0, 0.6, 11, BoundaryKind::LeesEdwards);
    let (big, small) = sys.big_and_small();
    let random = Strips::measure(&sys, 1.0).delta(big, small);
    // Striped: bigs in bands y in [0, 10) + k*20, smalls elsewhere, same numbers.
    let mut striped = sys.clone();
    let (mut nb, mut ns) = (0usize, 0usize);
    for i in 0..striped.len() {
        let y = if striped.kind[i] as usize == big {
            nb += 1;
            3.5 + ((nb * 7) % 20) as f64 * 0.1 + 20.0 * ((nb % 5) as f64)
        } else {
            ns += 1;
            10.9 + (ns % 8) as f64 + 20.0 * ((ns % 5) as f64)
        };
        striped.pos[i].y = y;
    }
    let banded = Strips::measure(&striped, 1.0).delta(big, small);
    assert!(random < 0.2, "random delta {random}");
    assert!(banded > 2.0 * random, "striped {banded} vs random {random}");
}

#[test]
fn segregation_is_the_standard_deviation() {
    assert_eq!(segregation(&[1.0, 0.0], &[0.0, 1.0]), 1.0);
    assert_eq!(segregation(&[0.3, 0.3, 0.3], &[0.1, 0.1, 0.1]), 0.0);
}
