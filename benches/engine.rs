//! criterion benchmarks of the hot paths on the paper's standard case (1455 disks): the contact
//! force loop, the neighbour-list build and a full production step with each integrator.
//! Run with `cargo bench`; `lanes bench` gives the end-to-end rates against LAMMPS.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use lanes::config::IntegratorKind;
use lanes::model::ContactModel;
use lanes::recipe::{self, Stage};

fn engine(c: &mut Criterion) {
    let cfg = lanes::bench::config_for(None);
    let state = lanes::bench::bench_state(&cfg).expect("state");
    let n = state.len() as u64;
    let mut list = lanes::neighbor::VerletList::new(cfg.integrator.skin);
    list.build(&state);
    let mut contacts = lanes::model::Contacts::new(
        lanes::model::contact::linear::LinearDamped::paper(0.8),
        &state.species,
    );
    let tuning = lanes::params::Tuning::default();
    let mut spills = [vec![], vec![]];

    let mut g = c.benchmark_group("standard_case");
    g.throughput(Throughput::Elements(n));
    g.bench_function("contact_forces", |b| {
        let mut sys = state.clone();
        b.iter(|| {
            sys.clear_forces(&tuning);
            contacts.add_forces(true, &list, &mut spills, false, &tuning, &mut sys)
        })
    });
    g.bench_function("neighbor_build", |b| {
        let mut l = lanes::neighbor::VerletList::new(cfg.integrator.skin);
        b.iter(|| l.build(&state))
    });
    for kind in [IntegratorKind::Verlet, IntegratorKind::Gear] {
        g.bench_function(format!("step_{kind:?}").to_lowercase(), |b| {
            let mut c2 = cfg.clone();
            c2.integrator.kind = kind;
            let mut sys = state.clone();
            let mut d = recipe::dynamics(
                &c2,
                &mut sys,
                Stage {
                    restitution: 0.8,
                    fluid: true,
                    steps: 0,
                },
            );
            let mut integ = lanes::recipe::integrator(kind);
            integ.setup(&mut sys, &mut d);
            b.iter(|| integ.step(&mut sys, &mut d))
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    // No HTML plots: criterion's plotters backend finds no font next to the project's own
    // plotters build (ab_glyph); the numbers are printed.
    config = Criterion::default().without_plots();
    targets = engine
}
criterion_main!(benches);
