//! `lanes reproduce` end to end on a small, short version: every figure, table and run folder.

#[test]
fn reproduce_writes_figures_tables_and_report() {
    let dir = tempfile::tempdir().unwrap();
    let o = lanes::reproduce::ReproduceOptions {
        out_dir: dir.path().to_path_buf(),
        strain_scale: 0.02,
        box_size: Some(40.0),
        replace: false,
    };
    let report = lanes::reproduce::reproduce(&o).unwrap();
    // A second reproduction into the same folder is refused, naming --force.
    let e = lanes::reproduce::reproduce(&o).unwrap_err().to_string();
    assert!(
        e.contains("lanes reproduce") && e.contains("--force"),
        "{e}"
    );
    for section in ["## Fig. 5", "## Fig. 6", "## Fig. 7"] {
        assert!(report.contains(section), "report lacks {section}");
    }
    for f in [
        "fig5_delta_t.png",
        "fig6_collapse.png",
        "fig6_collapse.csv",
        "report.md",
        "fig7_c0.6/profiles.png",
        "fig5_eta0.01/snapshot_final.png",
    ] {
        assert!(dir.path().join(f).exists(), "{f} missing");
    }
    let csv = std::fs::read_to_string(dir.path().join("fig6_collapse.csv")).unwrap();
    assert_eq!(
        csv.lines().count(),
        1 + 10,
        "ten shear runs in the collapse table"
    );
    // The zeta column follows Eq. (zeta-final): zeta_paper = (16/17) (1 + 4) gdot / (6 pi eta).
    for l in csv.lines().skip(1) {
        let t: Vec<f64> = l.split(',').skip(1).map(|x| x.parse().unwrap()).collect();
        let expected = 16.0 / 17.0 * 5.0 * t[1] / (6.0 * std::f64::consts::PI * t[0]);
        assert!((t[3] - expected).abs() < 1e-12 * expected, "{l}");
    }
}
