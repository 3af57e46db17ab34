//! LAMMPS input decks equivalent to a config and a state, filled into the templates of
//! `lammps_inputs/`. Every coefficient is printed with `%.17g` from the engine's own doubles,
//! so LAMMPS reads exactly the numbers the engine uses.

use crate::config::{BoundaryKind, Config};
use crate::flow::Flow;
use crate::io::{data, g17};
use crate::model::{ConstantRestitution, ContactLaw};
use crate::simulation::{Stage, flow_of};
use crate::system::System;

const DECK: &str = include_str!("../../lammps_inputs/deck.in");
const SEGMENT: &str = include_str!("../../lammps_inputs/segment.in");

/// One `run` of the deck.
#[derive(Debug, Clone)]
pub struct Segment {
    pub name: String,
    pub stage: Stage,
    pub dt: f64,
    /// Set v = u(y) e_x before this run (the start of the flow).
    pub start_flow: bool,
    /// Dump every this many steps (0: no dump).
    pub dump_every: u64,
}

/// Deck-wide options.
#[derive(Debug, Clone)]
pub struct DeckOptions {
    pub title: String,
    pub data_file: String,
    pub dump_file: String,
    /// Write the final state with `write_data FILE nocoeff` after the last run (the engine's
    /// `final_state.data`).
    pub final_data: Option<String>,
    pub thermo_every: u64,
    /// `neigh_modify check yes` (fast) or `no` (rebuild and wrap every step, bitwise reference).
    pub check: bool,
    pub skin: f64,
}

fn fill(template: &str, pairs: &[(&str, String)]) -> String {
    let mut s = template.to_string();
    for (k, v) in pairs {
        s = s.replace(&format!("{{{{{k}}}}}"), v);
    }
    // Drop lines that became empty placeholders.
    s.lines()
        .filter(|l| !l.trim().is_empty() || l.is_empty())
        .collect::<Vec<_>>()
        .join("\n")
        + "\n"
}

/// `pair_coeff` lines for every species pair (I <= J), K = mu_IJ, damping ratio 2*kappa.
pub fn pair_coeffs(sys: &System, restitution: f64) -> String {
    let law = ConstantRestitution { restitution };
    let mut s = String::new();
    for a in 0..sys.species.len() {
        for b in a..sys.species.len() {
            let c = law.pair(&sys.species[a], &sys.species[b]);
            s.push_str(&format!(
                "pair_coeff      {} {} hooke {} {} damping mass_velocity tangential linear_nohistory 0 0\n",
                a + 1,
                b + 1,
                g17(c.stiffness),
                g17(c.damping_ratio)
            ));
        }
    }
    s.trim_end().to_string()
}

/// Per-type (or, where masses differ within a type, per-atom) mass assignments.
fn masses(sys: &System) -> String {
    let mut s = String::new();
    for (k, sp) in sys.species.iter().enumerate() {
        let uniform = (0..sys.len())
            .filter(|&i| sys.kind[i] as usize == k)
            .all(|i| sys.mass[i] == sp.mass);
        if uniform {
            s.push_str(&format!(
                "set             type {} mass {}\n",
                k + 1,
                g17(sp.mass)
            ));
        } else {
            for i in (0..sys.len()).filter(|&i| sys.kind[i] as usize == k) {
                s.push_str(&format!(
                    "set             atom {} mass {}\n",
                    i + 1,
                    g17(sys.mass[i])
                ));
            }
        }
    }
    s.trim_end().to_string()
}

/// The atom-style variable of `fix addforce`: gamma_T * amplitude * shape(y), exactly as the
/// engine's `Drag::start` evaluates it.
fn push_variable(sys: &System, config: &Config, flow: &Flow) -> String {
    let drag = crate::model::Drag::new(config.fluid.viscosity, &sys.species, flow);
    let coef: Vec<String> = (0..sys.species.len())
        .map(|k| format!("{}*(type=={})", g17(drag.push(k)), k + 1))
        .collect();
    let shape = match *flow {
        Flow::Shear { y_center, .. } => format!("(y-{})", g17(y_center)),
        Flow::Poiseuille {
            y_center, height, ..
        } => {
            format!("(1-((y-{})*{})^2)", g17(y_center), g17(2.0 / height))
        }
        Flow::Rest => "0".into(),
    };
    format!("({})*{}", coef.join("+"), shape)
}

fn fluid_block(sys: &System, config: &Config, seg: &Segment) -> (String, String) {
    if !seg.stage.fluid {
        return (String::new(), String::new());
    }
    let flow = flow_of(config, sys.cell.ly);
    let drag = crate::model::Drag::new(config.fluid.viscosity, &sys.species, &flow);
    let scales: Vec<String> = sys
        .species
        .iter()
        .enumerate()
        .map(|(k, s)| format!("scale {} {}", k + 1, g17(s.radius)))
        .collect();
    let (mut s, mut unfix) = (String::new(), String::new());
    if !drag.is_off() {
        s.push_str(&format!(
            "fix             drag all viscous {} {}\n",
            g17(drag.six_pi_eta),
            scales.join(" ")
        ));
        unfix.push_str("unfix           drag\n");
    }
    if flow.amplitude() != 0.0 && !drag.is_off() {
        s.push_str(&format!(
            "variable        fx atom {}\n",
            push_variable(sys, config, &flow)
        ));
        s.push_str("fix             push all addforce v_fx 0.0 0.0\n");
        unfix.push_str("unfix           push\n");
    }
    if config.system.boundary == BoundaryKind::LeesEdwards && config.fluid.shear_rate > 0.0 {
        s.push_str(&format!(
            "fix             shear all deform 1 xy erate {} remap v flip yes\n",
            g17(config.fluid.shear_rate)
        ));
        unfix.push_str("unfix           shear\n");
    }
    (s.trim_end().to_string(), unfix)
}

/// The complete deck text for `segments` run from the data file of `sys`.
pub fn deck(config: &Config, sys: &System, segments: &[Segment], opts: &DeckOptions) -> String {
    let walls = !sys.cell.y_periodic;
    let groups = if walls {
        (0..sys.species.len())
            .map(|k| format!("group           type{} type {}", k + 1, k + 1))
            .collect::<Vec<_>>()
            .join("\n")
    } else {
        String::new()
    };
    let wall_fixes = if walls {
        sys.species
            .iter()
            .enumerate()
            .map(|(k, s)| {
                format!(
                    "fix             wall{} type{} wall/reflect ylo {} yhi {} units box",
                    k + 1,
                    k + 1,
                    g17(0.0 + s.radius),
                    g17(sys.cell.ly - s.radius)
                )
            })
            .collect::<Vec<_>>()
            .join("\n")
    } else {
        String::new()
    };
    let mut segs = String::new();
    for (k, seg) in segments.iter().enumerate() {
        let start_flow = if seg.start_flow {
            let flow = flow_of(config, sys.cell.ly);
            match flow {
                Flow::Rest => "velocity        all set 0.0 0.0 0.0 units box".to_string(),
                _ => format!(
                    "variable        ux atom {}*{}\nvelocity        all set v_ux 0.0 0.0 units box",
                    g17(flow.amplitude()),
                    match flow {
                        Flow::Shear { y_center, .. } => format!("(y-{})", g17(y_center)),
                        Flow::Poiseuille {
                            y_center, height, ..
                        } => format!("(1-((y-{})*{})^2)", g17(y_center), g17(2.0 / height)),
                        Flow::Rest => unreachable!(),
                    }
                ),
            }
        } else {
            String::new()
        };
        let (fluid, mut unfix) = fluid_block(sys, config, seg);
        let dump = if seg.dump_every > 0 {
            unfix.push_str("undump          traj\n");
            format!(
                "dump            traj all custom {} {} {}\ndump_modify     traj format float %.17g sort id",
                seg.dump_every,
                opts.dump_file,
                crate::io::dump::COLUMNS
            )
        } else {
            String::new()
        };
        unfix.push_str("unfix           twod\n");
        if let Some(f) = opts.final_data.as_ref().filter(|_| k + 1 == segments.len()) {
            // Before the fixes go: write_data wraps the atoms with fix deform's velocity remap.
            unfix.insert_str(0, &format!("write_data      {f} nocoeff\n"));
        }
        segs.push_str(&fill(
            SEGMENT,
            &[
                ("NAME", seg.name.clone()),
                ("STEPS", seg.stage.steps.to_string()),
                ("DT", g17(seg.dt)),
                ("RESTITUTION", g17(seg.stage.restitution)),
                ("PAIR_COEFFS", pair_coeffs(sys, seg.stage.restitution)),
                ("START_FLOW", start_flow),
                ("FLUID", fluid),
                ("DUMP", dump),
                ("THERMO", opts.thermo_every.to_string()),
                ("UNFIX", unfix.trim_end().to_string()),
            ],
        ));
    }
    fill(
        DECK,
        &[
            ("VERSION", env!("CARGO_PKG_VERSION").to_string()),
            ("TITLE", opts.title.clone()),
            ("DECK", "in.lanes".to_string()),
            ("YBOUNDARY", if walls { "f".into() } else { "p".into() }),
            ("DATA", opts.data_file.clone()),
            (
                "RESET_TIMESTEP",
                // A continued state keeps its step count, so that both codes number frames alike.
                if sys.step > 0 {
                    format!("reset_timestep  {}", sys.step)
                } else {
                    String::new()
                },
            ),
            ("MASSES", masses(sys)),
            ("GROUPS", groups),
            ("SKIN", g17(opts.skin)),
            (
                "CHECK",
                if opts.check {
                    "yes".into()
                } else {
                    "no".into()
                },
            ),
            ("WALLS", wall_fixes),
            ("SEGMENTS", segs),
        ],
    )
}

/// The data file text for a state (re-exported for the harness).
pub fn data_file(sys: &System) -> String {
    data::to_data_string(sys)
}

/// The deck of a whole config: the paper's preparation from `sys` (random positions) and the
/// production, as `lanes run` would do it, but with LAMMPS's velocity Verlet.
pub fn export_segments(config: &Config, with_preparation: bool) -> Vec<Segment> {
    let p = &config.preparation;
    let mut segs = vec![];
    if with_preparation && p.enabled {
        segs.push(Segment {
            name: "preparation, damped".into(),
            stage: Stage {
                restitution: p.damped_restitution,
                fluid: false,
                steps: (p.damped_until / p.dt).round() as u64,
            },
            dt: p.dt,
            start_flow: false,
            dump_every: 0,
        });
        segs.push(Segment {
            name: "preparation, elastic".into(),
            stage: Stage {
                restitution: 1.0,
                fluid: false,
                steps: ((p.elastic_until - p.damped_until) / p.dt).round() as u64,
            },
            dt: p.dt,
            start_flow: false,
            dump_every: 0,
        });
    }
    segs.push(Segment {
        name: "production".into(),
        stage: Stage {
            restitution: config.contact.restitution,
            fluid: true,
            steps: config.production_steps(),
        },
        dt: config.integrator.dt,
        start_flow: with_preparation,
        dump_every: config.output.trajectory_every,
    });
    segs
}
