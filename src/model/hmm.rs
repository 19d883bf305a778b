//! Hidden Markov models with non-emitting entry and exit states, as in HTK,
//! their topologies, and model sets.
//!
//! State numbering follows HTK: state 0 is the non-emitting entry, states
//! `1..=N` emit, state `N + 1` is the non-emitting exit. HTK's `<NumStates>` is
//! `N + 2`; grasplab always speaks of *emitting* states.

use super::gaussian::{Gaussian, Mixture};
use super::labels::{ClassInventory, ClassRole};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// A square matrix of transition probabilities (linear, rows sum to one except
/// the exit row, which is all zero).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TransMatrix {
    n: usize,
    p: Vec<f64>,
}

impl TransMatrix {
    /// An all-zero `n x n` matrix.
    pub fn zeros(n: usize) -> Self {
        Self { n, p: vec![0.0; n * n] }
    }

    /// A matrix from rows; `None` unless square.
    pub fn from_rows(rows: &[Vec<f64>]) -> Option<Self> {
        let n = rows.len();
        if rows.iter().any(|r| r.len() != n) {
            return None;
        }
        Some(Self { n, p: rows.iter().flatten().copied().collect() })
    }

    /// The number of states, entry and exit included.
    pub fn size(&self) -> usize {
        self.n
    }

    /// `a_ij`.
    #[inline]
    pub fn get(&self, i: usize, j: usize) -> f64 {
        self.p[i * self.n + j]
    }

    /// Sets `a_ij`.
    pub fn set(&mut self, i: usize, j: usize, v: f64) {
        self.p[i * self.n + j] = v;
    }

    /// Row `i`.
    pub fn row(&self, i: usize) -> &[f64] {
        &self.p[i * self.n..(i + 1) * self.n]
    }

    /// Rescales every non-exit row to sum to one (rows summing to zero stay zero).
    pub fn normalise(&mut self) {
        for i in 0..self.n.saturating_sub(1) {
            let s: f64 = self.row(i).iter().sum();
            if s > 0.0 {
                for j in 0..self.n {
                    self.p[i * self.n + j] /= s;
                }
            }
        }
    }
}

/// How a model's states are connected.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Topology {
    /// The thesis's "flat" topology: each emitting state loops on itself and
    /// goes to its successor; with `skip`, also to the one after.
    LeftToRight {
        /// Emitting states.
        states: usize,
        /// Allow skipping one state.
        skip: bool,
    },
    /// Every emitting state connects to every emitting state and to the exit;
    /// the entry connects to every emitting state (the thesis's GARBAGE model).
    Ergodic {
        /// Emitting states.
        states: usize,
    },
    /// Any given transition matrix, entry and exit included.
    Matrix(TransMatrix),
}

impl Topology {
    /// The number of emitting states.
    pub fn emitting_states(&self) -> usize {
        match self {
            Topology::LeftToRight { states, .. } | Topology::Ergodic { states } => *states,
            Topology::Matrix(m) => m.size().saturating_sub(2),
        }
    }

    /// The initial transition matrix, as an HTK prototype would give it.
    pub fn transitions(&self) -> TransMatrix {
        match self {
            Topology::LeftToRight { states, skip } => {
                let n = *states;
                let mut m = TransMatrix::zeros(n + 2);
                m.set(0, 1, 1.0);
                for i in 1..=n {
                    m.set(i, i, 0.6);
                    m.set(i, i + 1, 0.4);
                    if *skip && i + 2 <= n + 1 {
                        m.set(i, i, 0.5);
                        m.set(i, i + 1, 0.3);
                        m.set(i, i + 2, 0.2);
                    }
                }
                m
            }
            Topology::Ergodic { states } => {
                let n = *states;
                let mut m = TransMatrix::zeros(n + 2);
                for j in 1..=n {
                    m.set(0, j, 1.0 / n as f64);
                }
                for i in 1..=n {
                    for j in 1..=n + 1 {
                        m.set(i, j, 1.0 / (n + 1) as f64);
                    }
                }
                m
            }
            Topology::Matrix(m) => m.clone(),
        }
    }

    /// A short description ("left-to-right, 9 emitting states").
    pub fn describe(&self) -> String {
        match self {
            Topology::LeftToRight { states, skip: false } => format!("left-to-right, {states} emitting states"),
            Topology::LeftToRight { states, skip: true } => {
                format!("left-to-right with skips, {states} emitting states")
            }
            Topology::Ergodic { states } => format!("ergodic, {states} emitting states"),
            Topology::Matrix(m) => format!("custom matrix, {} emitting states", m.size().saturating_sub(2)),
        }
    }
}

/// One hidden Markov model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Hmm {
    /// The model's name: the label it recognises.
    pub name: String,
    /// Output densities of the emitting states `1..=N` (index 0 is state 1).
    pub states: Vec<Mixture>,
    /// The transition matrix, `(N + 2) x (N + 2)`.
    pub trans: TransMatrix,
}

impl Hmm {
    /// A model of the given topology whose every state outputs `init`.
    pub fn new(name: impl Into<String>, topology: &Topology, init: &Gaussian) -> Self {
        let trans = topology.transitions();
        let n = trans.size().saturating_sub(2);
        Self { name: name.into(), states: vec![Mixture::single(init.clone()); n], trans }
    }

    /// The number of emitting states.
    pub fn num_emitting(&self) -> usize {
        self.states.len()
    }

    /// The feature dimension.
    pub fn dim(&self) -> usize {
        self.states.first().map_or(0, Mixture::dim)
    }

    /// True when the entry connects straight to the exit (an HTK "tee" model,
    /// which may consume no frame).
    pub fn is_tee(&self) -> bool {
        let n = self.trans.size();
        n >= 2 && self.trans.get(0, n - 1) > 0.0
    }

    /// The fewest frames a pass through the model takes (0 for a tee model;
    /// `usize::MAX` when the exit cannot be reached).
    pub fn min_duration(&self) -> usize {
        let n = self.trans.size();
        // Breadth-first over emitting states: the distance counts emitting states.
        let mut dist = vec![usize::MAX; n];
        dist[0] = 0;
        let mut frontier = vec![0usize];
        while !frontier.is_empty() {
            let mut next = Vec::new();
            for &i in &frontier {
                for j in 1..n {
                    if j != i && self.trans.get(i, j) > 0.0 {
                        let d = dist[i] + usize::from(j != n - 1);
                        if d < dist[j] {
                            dist[j] = d;
                            next.push(j);
                        }
                    }
                }
            }
            frontier = next;
        }
        dist[n - 1]
    }

    /// Checks the model's structure: square transitions of the right size, rows
    /// summing to one, matching dimensions, finite parameters.
    pub fn validate(&self) -> Result<(), String> {
        let n = self.states.len();
        if self.trans.size() != n + 2 {
            return Err(format!(
                "model {}: transition matrix is {}x{} but the model has {} emitting states (needs {}x{})",
                self.name,
                self.trans.size(),
                self.trans.size(),
                n,
                n + 2,
                n + 2
            ));
        }
        if n == 0 {
            return Err(format!("model {}: no emitting state", self.name));
        }
        for i in 0..=n {
            let s: f64 = self.trans.row(i).iter().sum();
            if !s.is_finite() || (s - 1.0).abs() > 1e-3 || self.trans.row(i).iter().any(|v| *v < 0.0) {
                return Err(format!("model {}: transition row {} sums to {} (needs 1)", self.name, i, s));
            }
        }
        let d = self.dim();
        for (k, st) in self.states.iter().enumerate() {
            if st.is_empty() || st.weights.len() != st.components.len() {
                return Err(format!("model {}: state {} has no valid mixture", self.name, k + 1));
            }
            for g in &st.components {
                if g.dim() != d {
                    return Err(format!(
                        "model {}: state {} has dimension {} (others {})",
                        self.name,
                        k + 1,
                        g.dim(),
                        d
                    ));
                }
                if g.mean().iter().chain(g.var()).any(|v| !v.is_finite()) {
                    return Err(format!("model {}: state {} has a non-finite parameter", self.name, k + 1));
                }
            }
        }
        if self.min_duration() == usize::MAX {
            return Err(format!("model {}: the exit state cannot be reached", self.name));
        }
        Ok(())
    }
}

/// Which topology each group of classes gets, with per-class overrides.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TopologyConfig {
    /// Topology of every grasp model.
    pub grasp: Topology,
    /// Topology of the release model(s).
    pub release: Topology,
    /// Topology of the garbage model(s).
    pub garbage: Topology,
    /// Topology of the silence model(s).
    pub silence: Topology,
    /// Topologies for individual classes, overriding their group.
    #[serde(default)]
    pub overrides: BTreeMap<String, Topology>,
}

impl Default for TopologyConfig {
    /// The thesis's choice (4.4.2, 5.2.2): 9-state left-to-right grasp and
    /// release models, an ergodic garbage model with the same number of states.
    /// The thesis does not give the silence model's size; a short 3-state
    /// left-to-right model is the usual choice in HTK systems.
    fn default() -> Self {
        Self::with_states(9)
    }
}

impl TopologyConfig {
    /// The thesis's layout with `n` emitting states for grasps, RLS and GARBAGE.
    pub fn with_states(n: usize) -> Self {
        Self {
            grasp: Topology::LeftToRight { states: n, skip: false },
            release: Topology::LeftToRight { states: n, skip: false },
            garbage: Topology::Ergodic { states: n },
            silence: Topology::LeftToRight { states: 3, skip: false },
            overrides: BTreeMap::new(),
        }
    }

    /// The topology for a class of the given name and role.
    pub fn for_class(&self, name: &str, role: ClassRole) -> &Topology {
        if let Some(t) = self.overrides.get(name) {
            return t;
        }
        match role {
            ClassRole::Grasp => &self.grasp,
            ClassRole::Release => &self.release,
            ClassRole::Garbage => &self.garbage,
            ClassRole::Silence => &self.silence,
        }
    }
}

/// A set of named models with the inventory they recognise.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelSet {
    /// The models, one per class.
    pub models: Vec<Hmm>,
    /// The classes and their roles.
    pub inventory: ClassInventory,
    /// Per-dimension variance floor used in re-estimation, if any.
    #[serde(default)]
    pub var_floor: Option<Vec<f64>>,
}

impl ModelSet {
    /// The index of the model called `name`.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.models.iter().position(|m| m.name == name)
    }

    /// The model called `name`.
    pub fn get(&self, name: &str) -> Option<&Hmm> {
        self.models.iter().find(|m| m.name == name)
    }

    /// The feature dimension (0 for an empty set).
    pub fn dim(&self) -> usize {
        self.models.first().map_or(0, Hmm::dim)
    }

    /// The model set over the feature dimensions `keep` only (in that order):
    /// every state's density marginalised ([`Mixture::marginal`]), the
    /// transitions and the variance floor's kept dimensions unchanged. For
    /// features known to be missing in a recording (a sensor dead in it),
    /// decoding with this set is decoding with those dimensions integrated
    /// out, as missing-feature recognisers do with diagonal Gaussians.
    pub fn marginal(&self, keep: &[usize]) -> ModelSet {
        let models = self
            .models
            .iter()
            .map(|m| Hmm {
                name: m.name.clone(),
                states: m.states.iter().map(|s| s.marginal(keep)).collect(),
                trans: m.trans.clone(),
            })
            .collect();
        let var_floor =
            self.var_floor.as_ref().map(|f| keep.iter().filter_map(|&k| f.get(k).copied()).collect::<Vec<f64>>());
        ModelSet { models, inventory: self.inventory.clone(), var_floor }
    }

    /// A model set whose every model has the topology of its class and every
    /// state the density `init`.
    pub fn uniform(inventory: &ClassInventory, topologies: &TopologyConfig, init: &Gaussian) -> Self {
        let models = inventory
            .classes
            .iter()
            .map(|c| Hmm::new(c.name.clone(), topologies.for_class(&c.name, c.role), init))
            .collect();
        Self { models, inventory: inventory.clone(), var_floor: None }
    }

    /// Validates every model and that all share one dimension.
    pub fn validate(&self) -> Result<(), String> {
        let d = self.dim();
        for m in &self.models {
            m.validate()?;
            if m.dim() != d {
                return Err(format!("model {} has dimension {} but the set has {}", m.name, m.dim(), d));
            }
        }
        if let Some(f) = &self.var_floor {
            if f.len() != d {
                return Err(format!("variance floor has dimension {} but the models have {}", f.len(), d));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn g() -> Gaussian {
        Gaussian::new(vec![0.0; 2], vec![1.0; 2])
    }

    #[test]
    fn left_to_right_rows_sum_to_one_and_min_duration_is_states() {
        for skip in [false, true] {
            let h = Hmm::new("A", &Topology::LeftToRight { states: 5, skip }, &g());
            h.validate().unwrap();
            assert_eq!(h.min_duration(), if skip { 3 } else { 5 });
            assert!(!h.is_tee());
        }
    }

    #[test]
    fn ergodic_min_duration_is_one() {
        let h = Hmm::new("G", &Topology::Ergodic { states: 4 }, &g());
        h.validate().unwrap();
        assert_eq!(h.min_duration(), 1);
    }

    #[test]
    fn bad_matrix_is_reported() {
        let m = TransMatrix::from_rows(&[vec![0.0, 1.0, 0.0], vec![0.0, 0.5, 0.2], vec![0.0; 3]]).unwrap();
        let h = Hmm::new("X", &Topology::Matrix(m), &g());
        assert!(h.validate().unwrap_err().contains("sums to"));
    }

    /// A set without some dimensions scores the remaining ones as before,
    /// whatever the left-out dimensions hold.
    #[test]
    fn a_marginal_set_scores_the_kept_dimensions_only() {
        let inv = ClassInventory::kamakura();
        let init = Gaussian::new(vec![0.0, 1.0, 2.0], vec![1.0, 2.0, 3.0]);
        let mut set = ModelSet::uniform(&inv, &TopologyConfig::default(), &init);
        set.var_floor = Some(vec![0.1, 0.2, 0.3]);
        set.models[0].states[1] = Mixture::single(Gaussian::new(vec![5.0, -1.0, 0.5], vec![0.5, 4.0, 1.5]));
        let keep = [0, 2];
        let m = set.marginal(&keep);
        assert_eq!(m.dim(), 2);
        assert!(m.validate().is_ok());
        assert_eq!(m.var_floor, Some(vec![0.1, 0.3]));
        assert_eq!(m.models[0].trans, set.models[0].trans);
        let obs = crate::model::ObsMatrix::from_rows(&[vec![4.0, 100.0, 1.0], vec![0.0, -50.0, 2.0]]).expect("rows");
        let kept = obs.select_dims(&keep);
        assert_eq!(kept.frame(0), [4.0, 1.0]);
        let by_hand = Gaussian::new(vec![5.0, 0.5], vec![0.5, 1.5]).log_pdf(&[4.0, 1.0]);
        assert!((m.models[0].states[1].log_pdf(kept.frame(0)) - by_hand).abs() < 1e-12);
    }
}

/// Fixtures shared by the engine's unit tests.
#[cfg(test)]
pub(crate) mod fixtures {
    use super::Hmm;

    /// Unequal transitions of a three-state ergodic model (row 0 the entry,
    /// column 4 the exit), so that ties between paths are rare.
    const ERGODIC_3: [[f64; 5]; 4] =
        [[0.0, 0.5, 0.3, 0.2, 0.0], [0.0, 0.6, 0.2, 0.1, 0.1], [0.0, 0.1, 0.5, 0.2, 0.2], [0.0, 0.2, 0.3, 0.4, 0.1]];

    /// Gives a three-state ergodic `h` the unequal transitions of [`ERGODIC_3`].
    pub(crate) fn set_unequal_ergodic_3(h: &mut Hmm) {
        for (i, row) in ERGODIC_3.iter().enumerate() {
            for (j, p) in row.iter().enumerate() {
                h.trans.set(i, j, *p);
            }
        }
    }
}
