//! Contact laws as components. A [`ContactLaw`] owns its per species-pair coefficients, its
//! normal force written once for one pair and for [`LANES`] pairs in vector lanes (generic over
//! [`Real`]: `f64` and `wide`'s f64x4 round alike, so each lane gives the bits of the scalar
//! kernel), its LAMMPS `pair_coeff` arguments, and what it keeps per contact between steps
//! ([`ContactLaw::History`], carried across neighbour-list rebuilds and renumberings by the
//! disks' ids, see [`HistoryStore`]).
//!
//! The laws: [`linear::LinearDamped`] (the paper's, constant restitution) and
//! [`hertz::HertzTsuji`]. [`REGISTRY`] names them for configs (`contact.law`): adding a law is
//! its file and a line there.

pub mod hertz;
pub mod linear;

use crate::system::Species;
use std::ops::{Add, Div, Mul, Neg, Sub};
use wide::f64x4;

/// Pairs per vector step of the force loop.
pub const LANES: usize = 4;

/// The arithmetic a contact law's kernel is written in: `f64` for one pair, [`f64x4`] for
/// [`LANES`] pairs (IEEE operations lane by lane: the same bits as `f64`).
pub trait Real:
    Copy
    + Send
    + Sync
    + std::fmt::Debug
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// The number in every lane.
    fn splat(x: f64) -> Self;
    /// The correctly rounded square root, lane by lane.
    fn sqrt(self) -> Self;
}

impl Real for f64 {
    #[inline(always)]
    fn splat(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
}

impl Real for f64x4 {
    #[inline(always)]
    fn splat(x: f64) -> Self {
        f64x4::splat(x)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64x4::sqrt(self)
    }
}

/// Gather one number per lane.
#[inline(always)]
pub fn lanes(f: impl Fn(usize) -> f64) -> f64x4 {
    f64x4::from(std::array::from_fn::<f64, 4, _>(f))
}

/// What the kernel of one touching pair knows, in f64 or in lanes.
#[derive(Debug, Clone, Copy)]
pub struct Overlap<R> {
    /// delta = r_i + r_j - |d| > 0.
    pub delta: R,
    /// Normal relative velocity v_n = (v_i - v_j).n (negative when approaching).
    pub vn: R,
    /// Effective mass m_i m_j/(m_i + m_j) of the two disks (of their species when every disk
    /// has its species' mass).
    pub meff: R,
}

/// A normal contact law: the scalar normal force (positive = repulsive) of a touching pair.
pub trait ContactLaw: Clone + std::fmt::Debug + Send + Sync + 'static {
    /// The law's coefficients for one species pair, as numbers or as lanes of numbers.
    type Coeffs<R: Real>: Copy + std::fmt::Debug + Send + Sync;
    /// What the law keeps per contact from step to step (`()` for none; a law with history is
    /// evaluated one pair at a time).
    type History: Copy
        + Default
        + PartialEq
        + std::fmt::Debug
        + Send
        + Sync
        + serde::Serialize
        + serde::de::DeserializeOwned;

    /// The name in configs (`contact.law`).
    fn name(&self) -> &'static str;

    /// The coefficients for species `a` and `b`.
    fn coeffs(&self, a: &Species, b: &Species) -> Self::Coeffs<f64>;

    /// The coefficients of LANES pairs in lanes.
    fn gather(c: [&Self::Coeffs<f64>; LANES]) -> Self::Coeffs<f64x4>;

    /// The normal force of a touching pair; `PER_ATOM_MASS`: some disk's mass differs from its
    /// species', so `o.meff` is the pair's own (else the species pair's, which the
    /// coefficients may hold precomputed). `history` is the contact's, updated in place.
    fn normal_force<R: Real, const PER_ATOM_MASS: bool>(
        c: &Self::Coeffs<R>,
        o: &Overlap<R>,
        history: &mut Self::History,
    ) -> R;

    /// The elastic energy stored at overlap `delta`.
    fn elastic_energy(c: &Self::Coeffs<f64>, delta: f64) -> f64;

    /// How long a contact of the pair (coefficients `c`, reduced mass `meff`) lasts when the
    /// disks meet at normal speed `speed`: the time step must resolve it.
    fn contact_time(c: &Self::Coeffs<f64>, meff: f64, speed: f64) -> f64;

    /// The contact history seen from the other disk (the pair listed the other way round).
    fn reverse(h: Self::History) -> Self::History {
        h
    }

    /// The arguments of LAMMPS's `pair_coeff I J` for `pair_style granular` that give this law
    /// for the species pair (with `tangential linear_nohistory 0 0`), or why LAMMPS cannot.
    fn lammps_pair_coeff(&self, c: &Self::Coeffs<f64>) -> Result<String, String>;
}

/// What the table holds for one species pair: the law's coefficients and the pair's geometry.
#[derive(Debug, Clone, Copy)]
pub struct PairEntry<L: ContactLaw> {
    pub coeffs: L::Coeffs<f64>,
    /// 1 / min(r_a, r_b), to report overlaps in units of the smaller radius.
    pub inv_min_radius: f64,
    /// The reduced mass m_a m_b / (m_a + m_b) of the species.
    pub meff: f64,
}

/// A law's entries for every species pair (row-major, symmetric).
#[derive(Debug, Clone)]
pub struct PairTable<L: ContactLaw> {
    n: usize,
    entries: Vec<PairEntry<L>>,
}

/// Reduced mass m_a m_b/(m_a + m_b), in the operation order LAMMPS uses for meff.
#[inline]
pub fn reduced_mass(ma: f64, mb: f64) -> f64 {
    ma * mb / (ma + mb)
}

impl<L: ContactLaw> PairTable<L> {
    /// Evaluate `law` for every species pair.
    pub fn new(law: &L, species: &[Species]) -> PairTable<L> {
        let n = species.len();
        let mut entries = Vec::with_capacity(n * n);
        for a in species {
            for b in species {
                entries.push(PairEntry {
                    coeffs: law.coeffs(a, b),
                    inv_min_radius: 1.0 / a.radius.min(b.radius),
                    meff: reduced_mass(a.mass, b.mass),
                });
            }
        }
        PairTable { n, entries }
    }

    /// The entry of species pair (a, b).
    #[inline(always)]
    pub fn get(&self, a: usize, b: usize) -> &PairEntry<L> {
        &self.entries[a * self.n + b]
    }

    /// Number of species.
    pub fn len(&self) -> usize {
        self.n
    }

    /// True when there are no species.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }
}

/// The contacts' history of a law that keeps one, one entry per listed pair (in list order),
/// with the pair's disk ids: when the list is rebuilt (also after a renumbering, which keeps
/// ids), every pair that is listed again gets its entry back by its ids, turned round when it is
/// listed the other way; a new pair starts from the default.
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub struct HistoryStore<H> {
    /// The ids of each listed pair, as the list holds it.
    ids: Vec<[u32; 2]>,
    /// The history of each listed pair.
    pub values: Vec<H>,
}

impl<H: Copy + Default + PartialEq> HistoryStore<H> {
    /// Follow a rebuilt list: `pairs` (indices) with the disks' `id`s now; `reverse` turns an
    /// entry round.
    pub fn rebuilt(&mut self, pairs: &[[u32; 2]], id: &[u32], reverse: impl Fn(H) -> H) {
        let old: std::collections::HashMap<[u32; 2], H> = (self.ids.iter().copied())
            .zip(self.values.iter().copied())
            .filter(|(_, h)| *h != H::default())
            .collect();
        self.ids.clear();
        self.values.clear();
        for &[i, j] in pairs {
            let key = [id[i as usize], id[j as usize]];
            let h = match old.get(&key) {
                Some(h) => *h,
                None => old
                    .get(&[key[1], key[0]])
                    .map_or(H::default(), |h| reverse(*h)),
            };
            self.ids.push(key);
            self.values.push(h);
        }
    }

    /// Whether the store holds one entry for each of `pairs` listed pairs.
    pub fn fits(&self, pairs: usize) -> bool {
        self.ids.len() == pairs && self.values.len() == pairs
    }

    /// The entry of the pair with these ids (in either order), if listed.
    pub fn get(&self, a: u32, b: u32) -> Option<H> {
        let k = self.ids.iter().position(|&p| p == [a, b] || p == [b, a])?;
        Some(self.values[k])
    }
}

/// What a config gives a contact law: the stage's restitution, the stiffness scale, the law's
/// own table `[contact.<name>]` (when given; a law that takes none refuses it) and the species.
#[derive(Debug, Clone, Copy)]
pub struct LawParams<'a> {
    pub restitution: f64,
    pub stiffness: f64,
    pub table: Option<&'a toml::Table>,
    pub species: &'a [Species],
}

/// One law of the registry.
pub struct LawEntry {
    /// The name in configs (`contact.law`).
    pub name: &'static str,
    /// One line: the formula.
    pub about: &'static str,
    /// The law with its coefficients for every species pair (an error names the config key).
    pub build: fn(&LawParams<'_>) -> crate::Result<Box<dyn crate::model::ContactModel>>,
}

impl LawEntry {
    /// Build the law for `p`; a law without its own parameters refuses a table.
    pub fn build_with(
        &self,
        p: &LawParams<'_>,
    ) -> crate::Result<Box<dyn crate::model::ContactModel>> {
        (self.build)(p)
    }

    /// The refusal of a table for a law that takes none.
    pub fn no_table(&self, p: &LawParams<'_>) -> crate::Result<()> {
        match p.table {
            None => Ok(()),
            Some(_) => Err(crate::Error::config(
                &format!("contact.{}", self.name),
                "a table",
                format!("contact.law = \"{}\" takes no table of its own", self.name),
            )),
        }
    }
}

/// Every contact law, by its config name.
pub const REGISTRY: &[LawEntry] = &[linear::ENTRY, hertz::ENTRY];

/// The registry's law of this name.
pub fn lookup(name: &str) -> Option<&'static LawEntry> {
    REGISTRY.iter().find(|e| e.name == name)
}

/// The laws, by config name.
pub fn law_names() -> Vec<&'static str> {
    REGISTRY.iter().map(|e| e.name).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn history_follows_pairs_by_id_through_renumbering_and_turning() {
        let mut h = HistoryStore::<i32>::default();
        // Ids 10, 11, 12 at indices 0, 1, 2.
        h.rebuilt(&[[0, 1], [1, 2]], &[10, 11, 12], |x| -x);
        h.values = vec![5, 7];
        // Renumbered: id 12 now at index 0, 10 at 1, 11 at 2; both old pairs listed the other
        // way round, and one new pair.
        h.rebuilt(&[[2, 1], [0, 2], [0, 1]], &[12, 10, 11], |x| -x);
        assert_eq!(h.values, vec![-5, -7, 0]);
        assert_eq!(h.get(11, 10), Some(-5));
        assert_eq!(h.get(10, 12), Some(0));
        assert_eq!(h.get(10, 13), None);
    }
}
