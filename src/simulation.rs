//! A simulation as a recipe: state, forces, one integrator, and observers with triggers.
//! `prepare` runs the paper's preparation; `Run::execute` the production with its outputs.

use crate::analysis::{self, Strips};
use crate::boundary::Vec2;
use crate::config::{BoundaryKind, Config, FlowKind, IntegratorKind, RebuildKind};
use crate::error::{Error, Result};
use crate::flow::Flow;
use crate::integrate::{self, Dynamics, TiltSchedule};
use crate::model::forces::ForceField;
use crate::model::{ConstantRestitution, Drag, PairTable};
use crate::neighbor::{RebuildRule, VerletList};
use crate::system::System;

/// The background flow of a config in a cell of height `ly`.
pub fn flow_of(config: &Config, ly: f64) -> Flow {
    let y_center = 0.5 * ly;
    match config.fluid.flow {
        FlowKind::Rest => Flow::Rest,
        FlowKind::Shear => Flow::Shear {
            rate: config.fluid.shear_rate,
            y_center,
        },
        // gdot at y = L/4 from the centre is 2 u_max / L.
        FlowKind::Poiseuille => Flow::Poiseuille {
            max_velocity: config.fluid.shear_rate * ly / 2.0,
            y_center,
            height: ly,
        },
    }
}

/// What drives a stage: restitution, and whether the fluid (drag and flow) is on.
#[derive(Debug, Clone, Copy)]
pub struct Stage {
    pub restitution: f64,
    pub fluid: bool,
    /// Number of steps (needed in advance by the LAMMPS tilt schedule).
    pub steps: u64,
}

/// Forces, schedule and time step for one stage of `config` on `sys`.
pub fn dynamics(config: &Config, sys: &mut System, stage: Stage) -> Dynamics {
    let law = ConstantRestitution {
        restitution: stage.restitution,
    };
    let pairs = PairTable::new(&law, &sys.species);
    let (flow, eta) = if stage.fluid {
        (flow_of(config, sys.cell.ly), config.fluid.viscosity)
    } else {
        (Flow::Rest, 0.0)
    };
    let drag = Drag::new(eta, &sys.species, &flow);
    let dt = config.integrator.dt;
    let sheared = stage.fluid
        && config.system.boundary == BoundaryKind::LeesEdwards
        && config.fluid.shear_rate > 0.0;
    let schedule = if !sheared {
        sys.cell.tilt_rate = 0.0;
        TiltSchedule::Fixed
    } else if config.integrator.kind == IntegratorKind::LammpsVerlet {
        TiltSchedule::lammps(sys, config.fluid.shear_rate, dt, stage.steps)
    } else {
        TiltSchedule::exact(sys, config.fluid.shear_rate)
    };
    let mut list = VerletList::new(config.integrator.skin);
    list.rule = match config.integrator.rebuild_rule() {
        RebuildKind::Lammps => RebuildRule::Lammps {
            box_changes: sheared,
        },
        RebuildKind::EveryStep => RebuildRule::EveryStep,
        _ => RebuildRule::Lanes,
    };
    Dynamics {
        forces: ForceField::new(pairs, drag, flow, list),
        schedule,
        dt,
        sort_every: config.integrator.sort_every,
    }
}

/// Check a state after a step: finite positions and velocities, and (when `overlap_limit` is
/// given) no overlap deeper than `overlap_limit` times the smaller radius of the pair.
pub fn check_health(sys: &System, dyn_: &Dynamics, overlap_limit: Option<f64>) -> Result<()> {
    // A NaN or an infinity in any coordinate makes the sum non-finite (one vectorisable pass;
    // the disk is looked for only then).
    let coordinate_sum = |x: &Vec2, v: &Vec2| (x.x + x.y) + (v.x + v.y);
    let mut lanes = [0.0f64; 4];
    let (pos, vel) = (sys.pos.chunks_exact(4), sys.vel.chunks_exact(4));
    let (pos_rest, vel_rest) = (pos.remainder(), vel.remainder());
    for (x, v) in pos.zip(vel) {
        for l in 0..4 {
            lanes[l] += coordinate_sum(&x[l], &v[l]);
        }
    }
    let rest: f64 = pos_rest
        .iter()
        .zip(vel_rest)
        .map(|(x, v)| coordinate_sum(x, v))
        .sum();
    let total = lanes.iter().sum::<f64>() + rest;
    let bad = if total.is_finite() {
        None
    } else {
        (0..sys.len()).find(|&i| !coordinate_sum(&sys.pos[i], &sys.vel[i]).is_finite())
    };
    if let Some(i) = bad {
        return Err(Error::BlowUp {
            step: sys.step,
            message: format!(
                "the particle with id {} has a non-finite position or velocity",
                sys.id[i] + 1
            ),
        });
    }
    let st = &dyn_.forces.stats;
    let limit = overlap_limit.unwrap_or(f64::INFINITY);
    if st.max_overlap_ratio > limit {
        let [i, j] = st.max_overlap_pair;
        return Err(Error::BlowUp {
            step: sys.step,
            message: format!(
                "the particles with ids {} and {} overlap by {:.3} of the smaller radius (limit {limit:.3})",
                sys.id[i] + 1,
                sys.id[j] + 1,
                st.max_overlap_ratio
            ),
        });
    }
    Ok(())
}

/// Run `steps` steps of one stage from the current state (a new integrator set-up).
pub fn run_stage(config: &Config, sys: &mut System, stage: Stage) -> Result<()> {
    let mut d = dynamics(config, sys, stage);
    let mut integ = integrate::from_kind(config.integrator.kind);
    integ.setup(sys, &mut d);
    // Nothing reads the virial of a stage run here (preparation, benchmark warm-up).
    d.forces.full_stats = false;
    crate::system::keep_awake(sys.len(), || {
        for _ in 0..stage.steps {
            integ.advance(sys, &mut d);
            check_health(sys, &d, None)?;
        }
        Ok(())
    })
}

/// The paper's preparation: random positions (overlaps allowed) in a box without fluid,
/// restitution `damped_restitution` until `damped_until`, then e = 1 until `elastic_until`;
/// finally v = u(y), time and step reset to 0. Returns the prepared state, its disks in id
/// order (as every file lists them; the stages may have renumbered them in memory).
pub fn prepare(config: &Config) -> Result<System> {
    let mut sys = System::random(config);
    let p = &config.preparation;
    let dt = p.dt;
    let mut prep = config.clone();
    prep.integrator.dt = dt;
    let config = &prep;
    if p.enabled {
        let n1 = (p.damped_until / dt).round() as u64;
        let n2 = ((p.elastic_until - p.damped_until) / dt).round() as u64;
        run_stage(
            config,
            &mut sys,
            Stage {
                restitution: p.damped_restitution,
                fluid: false,
                steps: n1,
            },
        )?;
        run_stage(
            config,
            &mut sys,
            Stage {
                restitution: 1.0,
                fluid: false,
                steps: n2,
            },
        )?;
    }
    start_flow(config, &mut sys);
    sys.put_in_id_order();
    Ok(sys)
}

/// Wrap every disk into the cell, set every velocity to the local flow velocity u(y_i) e_x
/// and reset time and step.
pub fn start_flow(config: &Config, sys: &mut System) {
    sys.wrap_all();
    let flow = flow_of(config, sys.cell.ly);
    for i in 0..sys.len() {
        sys.vel[i] = Vec2::new(flow.velocity(sys.pos[i].y), 0.0);
    }
    sys.time = 0.0;
    sys.step = 0;
    sys.cell.tilt_total = 0.0;
}

/// One row of the time series.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    pub step: u64,
    pub time: f64,
    pub strain: f64,
    pub delta: f64,
    pub kinetic_energy: f64,
    pub contacts: usize,
    pub max_overlap: f64,
    /// Contact part of the pressure tensor, sum d_x f_y / A.
    pub pressure_xy_contact: f64,
    /// Kinetic part of the pressure tensor, sum m dv_x dv_y / A.
    pub pressure_xy_kinetic: f64,
    pub tilt: f64,
}

impl Sample {
    /// Column names of timeseries.csv.
    pub const HEADER: &'static str = "step,t,strain,delta,kinetic_energy,contacts,max_overlap,pressure_xy_contact,pressure_xy_kinetic,shear_stress,tilt";

    /// Measure the current state.
    pub fn measure(sys: &System, d: &Dynamics, gdot: f64) -> Sample {
        let st = &d.forces.stats;
        let pc = st.virial[1] / sys.cell.area();
        let pk = analysis::kinetic_pressure_xy(sys, &d.forces.flow);
        Sample {
            step: sys.step,
            time: sys.time,
            strain: gdot * sys.time,
            delta: analysis::delta(sys),
            kinetic_energy: analysis::fluctuation_kinetic_energy(sys, &d.forces.flow),
            contacts: st.contacts,
            max_overlap: st.max_overlap_ratio,
            pressure_xy_contact: pc,
            pressure_xy_kinetic: pk,
            tilt: sys.cell.tilt,
        }
    }

    /// The CSV row (shear_stress = -(P_xy contact + P_xy kinetic)).
    pub fn csv(&self) -> String {
        format!(
            "{},{},{},{},{},{},{},{},{},{},{}",
            self.step,
            self.time,
            self.strain,
            self.delta,
            self.kinetic_energy,
            self.contacts,
            self.max_overlap,
            self.pressure_xy_contact,
            self.pressure_xy_kinetic,
            -(self.pressure_xy_contact + self.pressure_xy_kinetic),
            self.tilt
        )
    }
}

/// Time-averaged strip profiles.
#[derive(Debug, Clone, Default)]
pub struct ProfileAccumulator {
    pub samples: usize,
    pub area_fraction: Vec<Vec<f64>>,
    pub vx_sum: Vec<f64>,
    pub vx_count: Vec<usize>,
    pub height: f64,
}

impl ProfileAccumulator {
    /// Add one measurement.
    pub fn add(&mut self, s: &Strips) {
        if self.samples == 0 {
            self.area_fraction = vec![vec![0.0; s.count.len()]; s.area_fraction.len()];
            self.vx_sum = vec![0.0; s.count.len()];
            self.vx_count = vec![0; s.count.len()];
            self.height = s.height;
        }
        self.samples += 1;
        for (acc, a) in self.area_fraction.iter_mut().zip(&s.area_fraction) {
            for (x, y) in acc.iter_mut().zip(a) {
                *x += y;
            }
        }
        for k in 0..s.count.len() {
            if s.count[k] > 0 {
                self.vx_sum[k] += s.mean_vx[k] * s.count[k] as f64;
                self.vx_count[k] += s.count[k];
            }
        }
    }

    /// profiles.csv text: y, the area fraction of each species a_<name> and in total c, the mean
    /// particle velocity vx against the flow u, the local shear rate, the local viscous length
    /// (Eq. zeta-final with the local |du/dy|, both mass conventions) and centres per sample.
    pub fn csv(&self, sys: &System, flow: &Flow, eta: f64) -> String {
        let mut s = String::from("y");
        for sp in &sys.species {
            s.push_str(&format!(",a_{}", sp.name));
        }
        s.push_str(",c,vx,u,shear_rate,zeta,zeta_paper,centres_per_sample\n");
        let n = self.samples.max(1) as f64;
        for k in 0..self.vx_sum.len() {
            let y = (k as f64 + 0.5) * self.height;
            s.push_str(&format!("{y}"));
            let mut c = 0.0;
            for a in &self.area_fraction {
                s.push_str(&format!(",{}", a[k] / n));
                c += a[k] / n;
            }
            let vx = if self.vx_count[k] > 0 {
                self.vx_sum[k] / self.vx_count[k] as f64
            } else {
                f64::NAN
            };
            let g = flow.shear_rate(y);
            let (z, zp) = analysis::zeta_both(sys, g.abs(), eta);
            s.push_str(&format!(
                ",{c},{vx},{},{g},{z},{zp},{}\n",
                flow.velocity(y),
                self.vx_count[k] as f64 / n
            ));
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A NaN or an infinity in any coordinate of any disk (also among the last disks, past the
    /// blocks of four) is a blow-up naming that disk by its id.
    #[test]
    fn check_health_finds_every_non_finite_coordinate() {
        let cfg = crate::bench::config_for(Some(30));
        let mut sys = System::random(&cfg);
        let n = sys.len();
        let stage = Stage {
            restitution: 0.8,
            fluid: true,
            steps: 1,
        };
        let d = dynamics(&cfg, &mut sys, stage);
        assert!(check_health(&sys, &d, None).is_ok());
        for (i, coord) in [(0, 0), (n / 2, 1), (n - 1, 2), (n - 2, 3)] {
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let mut s = sys.clone();
                s.id.reverse();
                match coord {
                    0 => s.pos[i].x = bad,
                    1 => s.pos[i].y = bad,
                    2 => s.vel[i].x = bad,
                    _ => s.vel[i].y = bad,
                }
                let e = check_health(&s, &d, None).unwrap_err().to_string();
                let id = format!("id {} ", n - i);
                assert!(e.contains(&id), "{e} should name {id}");
            }
        }
    }
}
