//! The Hertz law with Tsuji's damping (`contact.law = "hertz"`): an elastic contact lasts the
//! analytic Hertz time at every impact speed (it scales as v^(-1/5)); a damped one keeps the
//! same restitution at every speed and for every species pair: the configured e (lanes takes the
//! alpha that gives it, where LAMMPS's own polynomial fit of alpha(e) would be off by up to 0.12).

mod common;
use lanes::config::{Config, IntegratorKind};
use lanes::model::contact::hertz::elastic_contact_time;
use lanes::model::contact::reduced_mass;
use lanes::recipe::Stage;

fn hertz_config(dt: f64) -> Config {
    let mut cfg = common::config(IntegratorKind::Verlet, dt);
    cfg.contact.law = "hertz".into();
    cfg
}

/// A head-on collision of species a and b at relative speed `v`: (restitution, contact time).
fn collide(a: usize, b: usize, v: f64, e: f64) -> (f64, f64) {
    let dt = 0.002;
    let cfg = hertz_config(dt);
    let mut sys = common::binary(&cfg, a, b, 0.0);
    sys.vel[0].x = 0.5 * v;
    sys.vel[1].x = -0.5 * v;
    // Start the gap small, so that the run is short at small speeds.
    let gap_dt = 0.05 / v;
    let steps = ((gap_dt + 60.0 / v.powf(0.2)) / dt) as u64;
    let stage = Stage::new(e, false, steps);
    let (mut d, mut integ) = common::stepper(&cfg, &mut sys, stage);
    let (mut first, mut last) = (None, None);
    for _ in 0..steps {
        let t0 = sys.time;
        integ.step(&mut sys, &mut d);
        if d.forces.stats.contacts > 0 {
            first.get_or_insert(t0);
            last = Some(sys.time);
        }
        if last.is_some() && d.forces.stats.contacts == 0 {
            break;
        }
    }
    let after = sys.vel[1].x - sys.vel[0].x;
    (after / v, last.unwrap() - first.unwrap())
}

#[test]
fn elastic_hertz_contact_lasts_the_analytic_time_at_every_speed() {
    let cfg = hertz_config(0.002);
    let sp = lanes::recipe::species(&cfg);
    for (a, b) in [(0, 0), (0, 1), (1, 1)] {
        let meff = reduced_mass(sp[a].mass, sp[b].mass);
        let r_eff = sp[a].radius * sp[b].radius / (sp[a].radius + sp[b].radius);
        let k = cfg.contact.stiffness * meff;
        for v in [0.02, 0.1, 0.5, 1.0] {
            let (e, tc) = collide(a, b, v, 1.0);
            let want = elastic_contact_time(meff, k, r_eff, v);
            eprintln!("pair {a}{b} v {v}: t_c {tc:.4} (analytic {want:.4}), e {e:.6}");
            assert!((e - 1.0).abs() < 1e-6, "pair {a}{b} v {v}: elastic e = {e}");
            assert!(
                (tc - want).abs() < 2.0 * 0.002 + 1e-3 * want,
                "pair {a}{b} v {v}: t_c = {tc}, analytic {want}"
            );
        }
    }
}

#[test]
fn hertz_tsuji_restitution_does_not_depend_on_speed_or_pair() {
    for e in [0.5, 0.8, 0.95] {
        let mut seen = vec![];
        for (a, b) in [(0, 0), (0, 1), (1, 1)] {
            for v in [0.02, 0.1, 0.5, 1.0] {
                let (measured, _) = collide(a, b, v, e);
                seen.push(measured);
            }
        }
        let (lo, hi) = seen
            .iter()
            .fold((f64::MAX, f64::MIN), |(l, h), &x| (l.min(x), h.max(x)));
        let mean = seen.iter().sum::<f64>() / seen.len() as f64;
        eprintln!("e {e}: measured {mean:.4} (from {lo:.5} to {hi:.5} over speeds and pairs)");
        // The spread and the offset are the Verlet steps' (dt = 0.002) error.
        assert!(
            hi - lo < 1e-4,
            "e {e}: restitution varies from {lo} to {hi}"
        );
        assert!((mean - e).abs() < 1e-4, "e {e}: measured {mean}");
    }
}
