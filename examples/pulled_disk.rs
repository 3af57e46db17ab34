//! A disk pulled by a constant force F through the solved fluid at rest (the periodic 80 x 40
//! box, rho = 0.25, eta = 0.01) for 40 of its drag times: its velocity relative to the fluid's
//! mean against the model's F / (6 pi eta r) (less the share m / M_total of F that accelerates
//! the whole box). The undisturbed coupling does not yet follow a pulled disk (why, measured:
//! fluid/selfinduced.rs, examples/self_velocity.rs): this prints how far off it is.
//!
//! With DISTANCE, two disks DISTANCE apart along AXIS pulled apart by +F and -F until TIME:
//! their relative velocity (v_0 - v_1) / 2 over F / (6 pi eta r), printed as the run goes. For a
//! passive, dissipative pair it is positive; the drag toward the velocity without each disk's
//! own disturbance gives 1 - gamma G(d), G(d) the fluid's response at the other disk's
//! distance, negative once gamma G(d) > 1 (lanes::fluid::selfinduced::pair_response).
//! Usage: cargo run --release --example pulled_disk -- [GRID_SPACING] [SPECIES 0|1] [COUPLING]
//! [SLIP: F / (6 pi eta r), default 0.01] [DISTANCE] [AXIS x|y, default x] [TIME, default 2560]
use lanes::boundary::Vec2;
use lanes::config::Config;
use lanes::flow::Flow;
use lanes::model::{ForceTerm, LammpsFix};
use lanes::params::Tuning;
use lanes::system::System;

/// +F on the disk of id 0, -F on any other (an external term after the drag).
#[derive(Debug, Clone)]
struct Pull(Vec2);

impl ForceTerm for Pull {
    fn name(&self) -> &'static str {
        "pull"
    }
    fn add(&self, sys: &System, _: &dyn Flow, _: f64, _: &Tuning, force: &mut [Vec2]) {
        // The engine reorders its disks in memory: found by id.
        for (i, f) in force.iter_mut().enumerate() {
            *f += if sys.id[i] == 0 { self.0 } else { -self.0 };
        }
    }
    fn lammps(&self, _: &System, _: &dyn Flow) -> Result<LammpsFix, String> {
        Err("a test's force".into())
    }
    fn clone_box(&self) -> Box<dyn ForceTerm> {
        Box::new(self.clone())
    }
}

const L: [f64; 2] = [80.0, 40.0];
const RHO: f64 = 0.25;
const ETA: f64 = 0.01;

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let arg = |k: usize, d: f64| a.get(k).map_or(d, |s| s.parse().unwrap());
    let (h, species) = (arg(1, 4.0), arg(2, 1.0) as usize);
    let coupling = a.get(3).cloned().unwrap_or("undisturbed".into());
    let target = arg(4, 0.01);
    let pair = a.get(5).map(|s| s.parse::<f64>().unwrap());
    let axis = a.get(6).cloned().unwrap_or("x".into());
    let time = arg(7, 2560.0);
    let sets = [
        "system.boundary=\"periodic\"".to_string(),
        "fluid.flow=\"ns_periodic\"".into(),
        format!("system.box=[{}, {}]", L[0], L[1]),
        format!("fluid.density={RHO}"),
        format!("fluid.viscosity={ETA}"),
        format!("fluid.grid_spacing={h}"),
        format!("fluid.coupling=\"{coupling}\""),
        "integrator.kind=\"verlet\"".into(),
    ];
    // Parsed without the config's validation: the disks are placed by hand (the undisturbed
    // coupling is refused for the config's own many disks, lanes::recipe::check_coupling).
    let cfg = Config::parse_toml(lanes::config::DEFAULT_TOML, "default config", &sets).unwrap();
    let mut sys = System::new(lanes::recipe::cell(&cfg), lanes::recipe::species(&cfg));
    let c = Vec2::new(40.3, 20.7);
    let off = match (pair, axis.as_str()) {
        (Some(d), "y") => Vec2::new(0.0, d / 2.0),
        (Some(d), _) => Vec2::new(d / 2.0, 0.0),
        (None, _) => Vec2::zeros(),
    };
    sys.push(species, c + off, Vec2::zeros());
    if pair.is_some() {
        sys.push(species, c - off, Vec2::zeros());
    }
    let (m, r) = (sys.mass[0], sys.radius[0]);
    let gamma = 6.0 * std::f64::consts::PI * ETA * r;
    let f = Vec2::new(target * gamma, 0.0);
    let mut sim = lanes::recipe::production(&cfg, sys).unwrap();
    sim.dynamics.forces.terms.push(Box::new(Pull(f)));
    let dt = cfg.integrator.dt;
    let Some(d) = pair else {
        let fluid_mass = RHO * L[0] * L[1];
        let want = f.x / gamma * (1.0 - m / (m + fluid_mass));
        sim.advance((40.0 * m / gamma / dt) as u64);
        let fluid = sim.dynamics.forces.flow.fluid().unwrap();
        let slip = sim.state.vel[0].x - fluid.grid().momentum().x / fluid_mass;
        println!(
            "h {h}, species {species} (r {r}), {coupling}: slip {slip:.5e} against {want:.5e}: ratio {:.4}",
            slip / want
        );
        return;
    };
    println!(
        "h {h}, species {species} (r {r}), {coupling}, a pair {d} apart along {axis}, F / gamma {target:e}"
    );
    let (mut t, mut next) = (0.0, 10.0);
    while next <= time {
        let steps = ((next - t) / dt).round() as u64;
        sim.advance(steps);
        t += steps as f64 * dt;
        let (v, x) = (&sim.state.vel, &sim.state.pos);
        let (a, b) = if sim.state.id[0] == 0 { (0, 1) } else { (1, 0) };
        let sep = x[a] - x[b];
        println!(
            "t {t:9.1}  (v0 - v1) / 2 over F / gamma {:8.4}  separation ({:.4}, {:.4})",
            (v[a].x - v[b].x) / 2.0 / target,
            sep.x,
            sep.y
        );
        next *= 2.0;
    }
}
