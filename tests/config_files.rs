//! Data-driven config tests: every file in tests/config/good loads; every file in
//! tests/config/bad fails with exactly the message on its first line (`# error: ...`).

use lanes::config::{Config, DEFAULT_TOML};
use std::path::Path;

fn files(dir: &str) -> Vec<std::path::PathBuf> {
    let mut v: Vec<_> = std::fs::read_dir(Path::new(env!("CARGO_MANIFEST_DIR")).join(dir))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    v.sort();
    v
}

#[test]
fn good_configs_load() {
    let good = files("tests/config/good");
    assert!(good.len() >= 5);
    for p in good {
        let text = std::fs::read_to_string(&p).unwrap();
        if let Err(e) = Config::from_toml_str(&text, "config.toml", &[]) {
            panic!("{}: {e}", p.display());
        }
    }
}

#[test]
fn bad_configs_give_their_exact_message() {
    let bad = files("tests/config/bad");
    assert!(bad.len() >= 10);
    for p in bad {
        let text = std::fs::read_to_string(&p).unwrap();
        let expected = text
            .lines()
            .next()
            .unwrap()
            .strip_prefix("# error: ")
            .unwrap_or_else(|| panic!("{} lacks `# error:`", p.display()));
        match Config::from_toml_str(&text, "config.toml", &[]) {
            Ok(_) => panic!("{} loaded but should fail", p.display()),
            Err(e) => assert_eq!(e.to_string(), expected, "{}", p.display()),
        }
    }
}

#[test]
fn commented_default_is_the_default_and_every_key_has_a_comment() {
    let cfg = Config::from_toml_str(DEFAULT_TOML, "default", &[]).unwrap();
    assert_eq!(cfg, Config::default());
    let lines: Vec<&str> = DEFAULT_TOML.lines().collect();
    for (k, l) in lines.iter().enumerate() {
        if l.contains(" = ") && !l.trim_start().starts_with('#') {
            assert!(
                k > 0 && lines[k - 1].trim_start().starts_with('#'),
                "key without comment: {l}"
            );
        }
    }
}

#[test]
fn set_overrides_keys_and_names_bad_ones() {
    let c = Config::load(
        None,
        &[
            "fluid.viscosity=0.001".into(),
            "species.1.radius_ratio=3".into(),
        ],
    )
    .unwrap();
    assert_eq!(c.fluid.viscosity, 0.001);
    assert_eq!(c.species[1].radius_ratio, 3.0);
    let e = Config::load(None, &["fluid.viscosity=-1".into()]).unwrap_err();
    assert_eq!(
        e.to_string(),
        "config key `fluid.viscosity` = -1: must be a finite number >= 0 (0: no fluid, no drag)"
    );
    let e = Config::load(None, &["species.5.radius_ratio=3".into()]).unwrap_err();
    assert_eq!(
        e.to_string(),
        "config key `species.5.radius_ratio` = 3: index 5 is out of range (length 2)"
    );
    let e = Config::load(None, &["system.box=abc".into()]).unwrap_err();
    assert_eq!(
        e.to_string(),
        "--set system.box=abc: invalid type: string \"abc\", expected an array of length 2"
    );
    let e = Config::load(None, &["novalue".into()]).unwrap_err();
    assert!(e.to_string().contains("key=value"), "{e}");
    let resolved = Config::from_toml_str(&Config::default().to_toml(), "resolved", &[]).unwrap();
    assert_eq!(
        resolved,
        Config::default(),
        "the resolved config round-trips"
    );
}

#[test]
fn paper_counts() {
    let c = Config::default();
    assert_eq!(c.species_counts(), vec![1386, 69]);
    let r = c.scaled_radii();
    assert!((r[0] - 0.875).abs() < 1e-15 && (r[1] - 3.5).abs() < 1e-15);
}

#[test]
fn fig5_zeta_values_from_the_default_species() {
    // The paper's Fig. 5 caption: zeta = 2.5, 0.63, 0.25, 0.08 for eta = 0.001, 0.004, 0.01, 0.03
    // at gdot = 0.01, with mu in units of the small disk's mass (16/17 for disks of ratio 4).
    let sys = lanes::recipe::random_state(&Config::default());
    for (eta, paper) in [(0.001, 2.5), (0.004, 0.63), (0.01, 0.25), (0.03, 0.08)] {
        let (engine, zeta_paper) = lanes::analysis::zeta_both(&sys, 0.01, eta);
        let printed_digits = if paper >= 1.0 { 0.05 } else { 0.006 };
        assert!(
            (zeta_paper - paper).abs() < printed_digits,
            "eta {eta}: {zeta_paper} vs {paper}"
        );
        // In the engine's unit (the mean-radius disk's mass) mu is 0.7206 instead of 16/17.
        assert!((engine / zeta_paper - 0.720_588_235 / (16.0 / 17.0)).abs() < 1e-6);
    }
}

/// `lanes config --set ...` prints the commented default with the resolved values: the same
/// comments and order, and it reads back as the resolved config (also with keys the default
/// does not write, and with max_velocity in place of the shear rate).
#[test]
fn resolved_config_keeps_the_default_comments_and_reads_back() {
    use lanes::config::{Config, DEFAULT_TOML};
    let comments = |t: &str| t.lines().filter(|l| l.starts_with('#')).count();
    for set in [
        vec!["fluid.viscosity=0.001", "system.box=[50.0,50.0]"],
        vec!["species.1.mass=20.0", "integrator.kind=\"verlet\""],
        vec!["fluid.flow=\"poiseuille\"", "system.boundary=\"walls\""],
    ] {
        let set: Vec<String> = set.iter().map(|s| s.to_string()).collect();
        let c = Config::load(None, &set).unwrap();
        let text = c.to_commented_toml();
        assert_eq!(comments(&text), comments(DEFAULT_TOML), "{set:?}");
        let back = Config::from_toml_str(&text, "resolved", &[]).unwrap();
        assert_eq!(back, c, "{set:?}:\n{text}");
    }
    let mut c = Config::load(
        None,
        &[
            "fluid.flow=\"poiseuille\"".into(),
            "system.boundary=\"walls\"".into(),
        ],
    )
    .unwrap();
    c.fluid.max_velocity = Some(0.3);
    c.fluid.shear_rate = 0.0;
    let text = c.to_commented_toml();
    assert!(!text.contains("shear_rate ="), "{text}");
    assert_eq!(
        Config::from_toml_str(&text, "resolved", &[])
            .unwrap()
            .fluid
            .max_velocity,
        Some(0.3)
    );
}
