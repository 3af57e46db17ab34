//! criterion benchmarks of the hot paths on the paper's standard case (1455 disks): the contact
//! force loop, the neighbour-list build and a full production step with each integrator; and
//! of the solved fluid's parts on the paper's Navier-Stokes channel (466 disks, 22 x 11 cells):
//! the coupling's drag (stencils, interpolation, spreading), the fluid's step (explicit
//! viscosity, the default there, and Crank-Nicolson), a coupled step and a particle-only step
//! of the same disks toward the fixed parabola.
//! Run with `cargo bench`; `lanes bench` (`--fluid`) gives the end-to-end rates.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use lanes::config::IntegratorKind;
use lanes::model::ContactModel;
use lanes::recipe::{self, Stage};

fn engine(c: &mut Criterion) {
    let cfg = lanes::bench::config_for(None);
    let state = lanes::bench::bench_state(&cfg).expect("state");
    let n = state.len() as u64;
    let mut list = lanes::neighbor::VerletList::new(cfg.integrator.skin, cfg.tuning);
    list.build(&state);
    let mut contacts = lanes::model::Contacts::new(
        lanes::model::contact::linear::LinearDamped::paper(0.8),
        &state.species,
    );
    let tuning = lanes::params::Tuning::default();
    let mut scratch = lanes::model::pairs::Scratch::default();

    let mut g = c.benchmark_group("standard_case");
    g.throughput(Throughput::Elements(n));
    g.bench_function("contact_forces", |b| {
        let mut sys = state.clone();
        b.iter(|| {
            sys.clear_forces(&tuning);
            contacts.add_forces(true, &list, &mut scratch, false, &tuning, &mut sys)
        })
    });
    g.bench_function("neighbor_build", |b| {
        let mut l = lanes::neighbor::VerletList::new(cfg.integrator.skin, cfg.tuning);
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
            )
            .unwrap();
            let mut integ = lanes::recipe::integrator(kind);
            integ.setup(&mut sys, &mut d);
            b.iter(|| integ.step(&mut sys, &mut d))
        });
    }
    g.finish();
}

fn ns_channel(c: &mut Criterion) {
    let cfg = lanes::config::Config::from_toml_str(
        lanes::config::NS_CHANNEL,
        "configs/ns_channel.toml",
        &[],
    )
    .expect("config");
    let state = recipe::prepare(&cfg).expect("state");
    let stage = Stage {
        restitution: cfg.contact.restitution,
        fluid: true,
        steps: 0,
    };
    let mut g = c.benchmark_group("ns_channel");
    g.throughput(Throughput::Elements(state.len() as u64));
    let flow = recipe::flow(&cfg, &state.cell).expect("flow");
    let mut gamma = [0.0; 256];
    for (g, s) in gamma.iter_mut().zip(&state.species) {
        *g = 6.0 * std::f64::consts::PI * cfg.fluid.viscosity * s.radius;
    }
    let mut out = vec![lanes::boundary::Vec2::zeros(); state.len()];
    g.bench_function("drag", |b| {
        b.iter(|| {
            let d = lanes::flow::DragInput {
                pos: &state.pos,
                vel: &state.vel,
                kind: &state.kind,
                gamma: &gamma,
                time: 0.0,
            };
            flow.drag(d, &mut out)
        })
    });
    g.bench_function("fluid_step", |b| {
        let mut f = flow.clone();
        b.iter(|| {
            f.fluid_mut()
                .expect("a solved fluid")
                .advance(cfg.integrator.dt)
        })
    });
    // The same with the viscosity by Crank-Nicolson (two Helmholtz solves more).
    let mut cn = cfg.clone();
    cn.fluid.viscous_scheme = Some(lanes::fluid::ViscousScheme::CrankNicolson);
    g.bench_function("fluid_step_crank_nicolson", |b| {
        let mut f = recipe::flow(&cn, &state.cell).expect("flow");
        b.iter(|| {
            f.fluid_mut()
                .expect("a solved fluid")
                .advance(cfg.integrator.dt)
        })
    });
    g.bench_function("coupled_step", |b| {
        let mut sim = recipe::simulation(&cfg, state.clone(), stage).unwrap();
        b.iter(|| sim.advance(1))
    });
    // The same disks dragged toward the fixed parabola (what `lanes bench --fluid` compares).
    let mut fixed = cfg.clone();
    fixed.fluid.flow = "poiseuille".into();
    fixed.fluid.reynolds = None;
    g.bench_function("particle_step", |b| {
        let mut sim = recipe::simulation(&fixed, state.clone(), stage).unwrap();
        b.iter(|| sim.advance(1))
    });
    g.finish();
}

criterion_group! {
    name = benches;
    // No HTML plots: criterion's plotters backend finds no font next to the project's own
    // plotters build (ab_glyph); the numbers are printed.
    config = Criterion::default().without_plots();
    targets = engine, ns_channel
}
criterion_main!(benches);
