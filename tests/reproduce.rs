//! `lanes reproduce --quick` end to end: every figure and table, and only the qualitative
//! results that the full reproduction established (reference/REPRODUCTION.md): delta_inf falls
//! as zeta grows, eta = 0.03 ends more segregated than eta = 0.001 by more than twice the
//! standard error of the difference, and the Poiseuille channel gathers the disks in its
//! centre and the small disks at its walls; the solved fluid's flow rate is below the pure
//! fluid's. A second call with the same options continues
//! (nothing runs again); other options on the folder are refused, and --force removes what the
//! earlier reproduction wrote and none of the user's files, whatever their names.

use lanes::reproduce::{ReproduceOptions, reproduce};

#[test]
fn quick_reproduction_gives_every_figure_and_the_qualitative_results() {
    let dir = tempfile::tempdir().unwrap();
    let mut o = ReproduceOptions {
        out_dir: dir.path().to_path_buf(),
        quick: true,
        extended: false,
        seeds: None,
        jobs: 2,
        progress: false,
        replace: false,
    };
    let r = reproduce(&o).unwrap();
    for section in [
        "## Figs. 3 and 4",
        "## Fig. 5",
        "## Fig. 6",
        "## Fig. 7",
        "## The paper's claims",
    ] {
        assert!(r.report.contains(section), "report lacks {section}");
    }
    for f in [
        "report.md",
        "fig3_snapshots.png",
        "fig4_snapshots.png",
        "fig5_delta_t.png",
        "fig5_delta_t.csv",
        "fig6_collapse.png",
        "fig6_collapse.csv",
        "scatter_box.csv",
        "large_zeta.csv",
        "fig7_profiles_c0.4.png",
        "fig7_profiles_c0.6.png",
        "fig7_snapshots.png",
        "fig8_snapshots.png",
        "fig9_profile.png",
        "fig9_profile.csv",
        "fig8_ns/summary.csv",
        "shear_eta/sweep.csv",
        "shear_gdot/summary.csv",
        "channel/summary.csv",
    ] {
        assert!(dir.path().join(f).exists(), "{f} missing");
    }
    // 7 + 4 shear points of 4 seeds, zeta_paper = (16/17)(1 + 4) gdot / (6 pi eta).
    assert_eq!(r.by_eta.len(), 7);
    assert_eq!(r.by_gdot.len(), 4);
    for &(eta, z, d) in &r.by_eta {
        let expected = 16.0 / 17.0 * 5.0 * 0.01 / (6.0 * std::f64::consts::PI * eta);
        assert!((z / expected - 1.0).abs() < 1e-12, "eta {eta}: zeta {z}");
        assert_eq!(d.n, 4);
    }
    // delta_inf falls as zeta grows (by_eta is in the order of ETAS: zeta falling).
    let claim = |name: &str| r.claims.iter().find(|c| c.claim == name).unwrap();
    assert!(
        claim("delta_inf falls as zeta grows").agrees,
        "{:?}",
        claim("delta_inf falls as zeta grows")
    );
    let (large_zeta, small_zeta) = (&r.by_eta[0], &r.by_eta[6]);
    assert_eq!((large_zeta.0, small_zeta.0), (0.001, 0.03));
    let w = lanes::stats::welch(&small_zeta.2, &large_zeta.2);
    assert!(w.difference > 2.0 * w.se, "eta 0.03 against 0.001: {w:?}");
    assert!(claim("Poiseuille: the disks gather in the centre, small disks at the walls").agrees);
    assert!(claim("Fig. 5's zeta values").agrees);
    assert!(claim("Navier-Stokes: the particle load reduces the flow rate").agrees);
    assert!(r.collapse.is_some());
    // The statistics of the collapse, the scatter and large zeta are reported.
    for section in [
        "equal within ±0.03",
        "## The scatter between seeds against the box size",
        "## Large zeta",
        "| no fluid |",
    ] {
        assert!(r.report.contains(section), "report lacks {section}");
    }
    for name in [
        "the two series collapse onto one curve of zeta",
        "sample-to-sample scatter of about 0.2 delta_inf",
        "no significant segregation at large zeta",
    ] {
        claim(name);
    }

    // Again with the same options: the sweeps are complete, the same report.
    let again = reproduce(&o).unwrap();
    assert_eq!(again.report, r.report);
    // Other options: refused, naming --force.
    o.seeds = Some(3);
    let e = reproduce(&o).unwrap_err().to_string();
    assert!(
        e.contains("lanes reproduce") && e.contains("--force"),
        "{e}"
    );
    // --force removes what the reproduction wrote and nothing else, whatever the names.
    let mine = [
        "figures/summary.csv",
        "figures/configs/plotstyle.toml",
        "areas_notes/plan.txt",
        "fig5_notes.md",
        "shear_eta/my_runs/config.toml",
    ];
    for f in mine {
        let p = dir.path().join(f);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(&p, "mine").unwrap();
    }
    o.seeds = Some(2);
    o.replace = true;
    let r2 = reproduce(&o).unwrap();
    assert!(r2.report.contains("## Fig. 6"));
    for f in mine {
        assert_eq!(
            std::fs::read_to_string(dir.path().join(f)).unwrap(),
            "mine",
            "{f} is the user's"
        );
    }
    let runs = std::fs::read_dir(dir.path().join("shear_eta/runs"))
        .unwrap()
        .count();
    assert_eq!(
        runs,
        7 * 2,
        "the earlier reproduction's 4 seeds per point are gone"
    );
}
