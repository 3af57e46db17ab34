//! The force field: the per-disk force terms (the drag first), the contacts of one law over the
//! neighbour list, the flow they act in, and the statistics of the last evaluation.

use super::contact::{ContactLaw, HistoryStore, PairTable};
use super::pairs::{self, ContactStats};
use super::{DragKernel, ForceTerm};
use crate::boundary::Vec2;
use crate::flow::Flow;
use crate::neighbor::VerletList;
use crate::params::Tuning;
use crate::system::{Species, System};

/// The contacts of one law, its type erased: the force field holds one.
pub trait ContactModel: Send + Sync + std::fmt::Debug {
    /// The law's name.
    fn name(&self) -> &'static str;

    /// Add the listed pairs' contact forces to `sys.force` (the list up to date); the whole
    /// statistics when `full`, else the count and the deepest overlap.
    #[allow(clippy::too_many_arguments)]
    fn add_forces(
        &mut self,
        full: bool,
        list: &VerletList,
        scratch: &mut crate::model::pairs::Scratch,
        per_atom_mass: bool,
        tuning: &Tuning,
        sys: &mut System,
    ) -> ContactStats;

    /// The list was rebuilt: carry the contacts' history over to its new pairs.
    fn rebuilt(&mut self, list: &VerletList, sys: &System);

    /// A reference: the contact forces of the given pairs (each by the minimum image) added to
    /// `sys.force` on one thread, in pair order, with no history (for tests against the list).
    fn pair_forces(&self, pairs: &[[u32; 2]], sys: &mut System) -> ContactStats;

    /// The `pair_coeff` lines of every species pair, or why LAMMPS cannot express the law.
    fn lammps_pair_coeffs(&self) -> Result<String, String>;

    /// The shortest contact time over the species pairs of the table (reduced mass of the
    /// species' masses) at impact speed `speed`, with the pair (a, b).
    fn shortest_contact(&self, speed: f64) -> (f64, [usize; 2]);

    /// The contacts' history as JSON, for a checkpoint (`None` for a law without history).
    fn save(&self) -> crate::error::Result<Option<String>>;

    /// Take back the history [`save`](Self::save) gave, for a list of `pairs` pairs.
    fn restore(&mut self, json: &str, pairs: usize) -> Result<(), String>;

    /// A boxed copy.
    fn clone_box(&self) -> Box<dyn ContactModel>;

    /// The model as `Any`, to reach a law's own type (its history, its coefficients).
    fn as_any(&self) -> &dyn std::any::Any;
}

impl Clone for Box<dyn ContactModel> {
    fn clone(&self) -> Self {
        self.clone_box()
    }
}

/// A law with its table for a species list and its contacts' history.
#[derive(Debug, Clone)]
pub struct Contacts<L: ContactLaw> {
    pub law: L,
    pub table: PairTable<L>,
    pub history: HistoryStore<L::History>,
}

impl<L: ContactLaw> Contacts<L> {
    /// `law` for `species`.
    pub fn new(law: L, species: &[Species]) -> Contacts<L> {
        Contacts {
            table: PairTable::new(&law, species),
            law,
            history: HistoryStore::default(),
        }
    }
}

impl<L: ContactLaw> ContactModel for Contacts<L> {
    fn name(&self) -> &'static str {
        self.law.name()
    }

    fn add_forces(
        &mut self,
        full: bool,
        list: &VerletList,
        scratch: &mut crate::model::pairs::Scratch,
        per_atom_mass: bool,
        tuning: &Tuning,
        sys: &mut System,
    ) -> ContactStats {
        let history = &mut self.history.values[..];
        pairs::list_forces(
            full,
            &self.table,
            list,
            scratch,
            per_atom_mass,
            history,
            tuning,
            sys,
        )
    }

    fn rebuilt(&mut self, list: &VerletList, sys: &System) {
        if std::mem::size_of::<L::History>() != 0 {
            self.history.rebuilt(&list.pairs, &sys.id, L::reverse);
        }
    }

    fn pair_forces(&self, pairs: &[[u32; 2]], sys: &mut System) -> ContactStats {
        pairs::contact_forces(&self.table, pairs, sys)
    }

    fn shortest_contact(&self, speed: f64) -> (f64, [usize; 2]) {
        let n = self.table.len();
        let mut best = (f64::INFINITY, [0, 0]);
        for a in 0..n {
            for b in a..n {
                let e = self.table.get(a, b);
                let t = L::contact_time(&e.coeffs, e.meff, speed);
                if t < best.0 {
                    best = (t, [a, b]);
                }
            }
        }
        best
    }

    fn save(&self) -> crate::error::Result<Option<String>> {
        match std::mem::size_of::<L::History>() {
            0 => Ok(None),
            _ => crate::checkpoint::to_json(&self.history).map(Some),
        }
    }

    fn restore(&mut self, json: &str, pairs: usize) -> Result<(), String> {
        let history: HistoryStore<L::History> = crate::checkpoint::from_json(json)?;
        if !history.fits(pairs) {
            return Err(format!(
                "the contacts' history does not list the {pairs} pairs of the list"
            ));
        }
        self.history = history;
        Ok(())
    }

    fn lammps_pair_coeffs(&self) -> Result<String, String> {
        let n = self.table.len();
        let mut s = String::new();
        for a in 0..n {
            for b in a..n {
                let args = self.law.lammps_pair_coeff(&self.table.get(a, b).coeffs)?;
                s.push_str(&format!(
                    "pair_coeff      {} {} {args} tangential linear_nohistory 0 0\n",
                    a + 1,
                    b + 1
                ));
            }
        }
        Ok(s.trim_end().to_string())
    }

    fn clone_box(&self) -> Box<dyn ContactModel> {
        Box::new(self.clone())
    }

    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
}

/// Everything that produces forces: the per-disk terms, the contacts, the flow and the
/// neighbour list.
#[derive(Debug, Clone)]
pub struct ForceField {
    /// Per-disk force terms in order (the first sets the forces, the others add to them).
    pub terms: Vec<Box<dyn ForceTerm>>,
    /// The contacts of the disks.
    pub contacts: Box<dyn ContactModel>,
    /// The flow the terms act in.
    pub flow: Box<dyn Flow>,
    pub list: VerletList,
    /// The engine's tuning parameters.
    pub tuning: Tuning,
    /// Statistics of the last evaluation.
    pub stats: ContactStats,
    /// Whether the next evaluations gather the whole [`ContactStats`] (true) or only the
    /// contact count and the deepest overlap (false: virial and elastic energy stay zero),
    /// for the steps whose statistics nobody reads.
    pub full_stats: bool,
    /// The force loop's scratch: the set-aside forces of a large list's halves, the team's
    /// segments of a small one.
    scratch: crate::model::pairs::Scratch,
    /// Whether some disk's mass differs from its species' (masses do not change within a
    /// stage, so this is found once, on the first evaluation).
    per_atom_mass: Option<bool>,
}

/// The evolving part of a [`ForceField`] in a checkpoint (the terms and the law's coefficients
/// come from the config).
#[derive(serde::Serialize)]
struct SavedRef<'a> {
    list: &'a VerletList,
    stats: &'a ContactStats,
    full_stats: bool,
    per_atom_mass: Option<bool>,
    contacts: Option<Box<serde_json::value::RawValue>>,
    flow: Option<Box<serde_json::value::RawValue>>,
}

/// [`SavedRef`] read back.
#[derive(serde::Deserialize)]
struct Saved {
    list: VerletList,
    stats: ContactStats,
    full_stats: bool,
    per_atom_mass: Option<bool>,
    contacts: Option<Box<serde_json::value::RawValue>>,
    flow: Option<Box<serde_json::value::RawValue>>,
}

impl ForceField {
    /// What changes from step to step (the neighbour list whole, the statistics, the contacts'
    /// history, a solved fluid's state) as JSON, for a checkpoint.
    pub fn save(&self) -> crate::error::Result<Box<serde_json::value::RawValue>> {
        let raw = |s: Option<String>| s.map(crate::checkpoint::raw).transpose();
        crate::checkpoint::raw_json(&SavedRef {
            list: &self.list,
            stats: &self.stats,
            full_stats: self.full_stats,
            per_atom_mass: self.per_atom_mass,
            contacts: raw(self.contacts.save()?)?,
            flow: raw(self.flow.fluid().map(|f| f.save()).transpose()?)?,
        })
    }

    /// Take back what [`save`](Self::save) gave, for `sys` (the checkpoint's state).
    pub fn restore(&mut self, json: &str, sys: &System) -> Result<(), String> {
        let saved: Saved = crate::checkpoint::from_json(json)?;
        if !saved.list.same_kind(&self.list) {
            return Err(
                "the neighbour list's skin or rebuild rule differs from the config's".into(),
            );
        }
        saved.list.check(sys)?;
        let mut list = saved.list;
        list.tuning = self.tuning;
        self.list = list;
        self.stats = saved.stats;
        self.full_stats = saved.full_stats;
        self.per_atom_mass = saved.per_atom_mass;
        match (
            saved.contacts,
            self.contacts.save().map_err(|e| e.to_string())?,
        ) {
            (Some(h), Some(_)) => self.contacts.restore(h.get(), self.list.pairs.len())?,
            (None, None) => {}
            _ => {
                return Err(format!(
                    "the contact law {} keeps another history",
                    self.contacts.name()
                ));
            }
        }
        let name = self.flow.name();
        match (saved.flow, self.flow.fluid_mut()) {
            (Some(f), Some(fluid)) => fluid.restore(f.get())?,
            (None, Some(_)) => return Err(format!("the flow {name} needs its fluid's state")),
            (Some(_), None) => return Err(format!("the flow {name} keeps no state")),
            (None, None) => {}
        }
        Ok(())
    }

    /// A force field; the list is built on first use.
    pub fn new(
        terms: Vec<Box<dyn ForceTerm>>,
        contacts: Box<dyn ContactModel>,
        flow: Box<dyn Flow>,
        mut list: VerletList,
        tuning: Tuning,
    ) -> ForceField {
        list.tuning = tuning;
        ForceField {
            terms,
            contacts,
            flow,
            list,
            tuning,
            stats: ContactStats::default(),
            full_stats: true,
            scratch: Default::default(),
            per_atom_mass: None,
        }
    }

    /// Follow a [`System::reorder`]: the list is rebuilt on the next evaluation and the
    /// statistics name the particles at their new indices.
    pub fn reorder(&mut self, order: &[u32]) {
        self.list.invalidate();
        if let Some(f) = self.flow.fluid_mut() {
            f.reorder(order);
        }
        let mut new_index = vec![0u32; order.len()];
        for (k, &old) in order.iter().enumerate() {
            new_index[old as usize] = k as u32;
        }
        for i in &mut self.stats.max_overlap_pair {
            if let Some(&k) = new_index.get(*i) {
                *i = k as usize;
            }
        }
    }

    /// Compute all forces on `sys` from its positions and velocities, at its time. A solved
    /// fluid takes the per-disk forces (its drag) before the contacts are added: their
    /// opposite pushes it.
    pub fn compute(&mut self, sys: &mut System) {
        self.compute_at(sys, sys.time);
    }

    /// [`compute`](Self::compute) with the flow at time `t` (an integrator's force evaluation
    /// at the end of a step, before the state's time moves on).
    pub fn compute_at(&mut self, sys: &mut System, t: f64) {
        self.update_list(sys);
        self.apply_terms(sys, t);
        self.add_pair_forces(sys);
    }

    /// Advance a solved fluid by one step `dt` (nothing for a prescribed flow): the
    /// integrators call it before the force evaluation of each step.
    pub fn advance_flow(&mut self, dt: f64) {
        if let Some(f) = self.flow.fluid_mut() {
            f.advance(dt);
        }
    }

    /// [`compute_at`](Self::compute_at) after an integrator's pass over the disks; when
    /// `drag_set`, every force already holds [`fused`](Self::fused) at its disk's current state
    /// (set by that pass, which saves a pass over memory), and the terms are redone only when
    /// the list's rebuild wrapped the disks into the cell. The same bits as `compute_at`.
    pub fn compute_after_pass(&mut self, sys: &mut System, t: f64, drag_set: bool) {
        if self.update_list(sys) || !drag_set {
            self.apply_terms(sys, t);
        }
        self.add_pair_forces(sys);
    }

    /// The per-disk forces as one kernel an integrator may fuse into its pass over the disks:
    /// when the field has one term and that term offers one.
    pub fn fused(&self, t: f64) -> Option<DragKernel<'_>> {
        match &self.terms[..] {
            [only] => only.fused(t),
            _ => None,
        }
    }

    /// Bring the list up to date (the contacts' history follows a rebuild); true when it
    /// rebuilt.
    fn update_list(&mut self, sys: &mut System) -> bool {
        let rebuilt = self.list.update(sys, self.flow.as_ref());
        if rebuilt {
            self.contacts.rebuilt(&self.list, sys);
        }
        rebuilt
    }

    /// Set the forces to the per-disk terms at time `t` (zero without terms). A solved fluid
    /// takes minus the first term, the drag (the others, external forces on the disks, are
    /// not the fluid's): the coupling's reaction.
    pub fn apply_terms(&mut self, sys: &mut System, t: f64) {
        let mut force = std::mem::take(&mut sys.force);
        force.resize(sys.len(), Vec2::zeros());
        match self.terms.split_first() {
            Some((first, rest)) => {
                first.set(sys, self.flow.as_ref(), t, &self.tuning, &mut force);
                if let Some(f) = self.flow.fluid_mut() {
                    f.couple(&sys.pos, &force);
                }
                for term in rest {
                    term.add(sys, self.flow.as_ref(), t, &self.tuning, &mut force);
                }
            }
            None => force.fill(Vec2::zeros()),
        }
        sys.force = force;
    }

    /// Add the listed pairs' contact forces to the forces (the list up to date).
    fn add_pair_forces(&mut self, sys: &mut System) {
        let per_atom_mass = *self
            .per_atom_mass
            .get_or_insert_with(|| pairs::has_per_atom_mass(sys));
        self.stats = self.contacts.add_forces(
            self.full_stats,
            &self.list,
            &mut self.scratch,
            per_atom_mass,
            &self.tuning,
            sys,
        );
    }
}
