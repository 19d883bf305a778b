//! Choosing the models' shape (emitting states, Gaussian components per
//! state) for the data at hand: the recipe's answer to "the thesis's 9
//! single-Gaussian states fit the thesis's glove; what fits mine?". A quick
//! cross-validation on the training split: every candidate shape is trained
//! on most of the split and recognises the held-out rest (with the insertion
//! penalty tuned there, as HTK users tune HVite's `-p` on a development set);
//! the shape with the best held-out grasp accuracy wins, and the models are
//! then trained on the whole split in that shape. Held-out *accuracy*, not
//! likelihood, decides: a larger ergodic GARBAGE model is always more likely
//! and swallows grasps, which only recognition shows.

use anyhow::Result;
use serde::{Deserialize, Serialize};

use super::{score, train_shaped, tune_insertion_penalty, SingleStage, TrainSpec};
use crate::data::{Demonstration, Session};
use crate::model::train::Control;
use crate::model::Topology;

/// The candidate shapes: every combination of the states and components.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShapeSearch {
    /// Emitting states to try.
    pub states: Vec<usize>,
    /// Gaussian components per state to try.
    pub mixtures: Vec<usize>,
    /// Every `held_out_every`-th training demonstration is held out to score
    /// the candidates (5: a fifth).
    pub held_out_every: usize,
}

impl Default for ShapeSearch {
    /// 5 or 9 states (the thesis's 9; 5 won on a real glove's 2-object task
    /// in the issue that asked for this), 1 or 2 components, a fifth held out.
    fn default() -> Self {
        Self { states: vec![5, 9], mixtures: vec![1, 2], held_out_every: 5 }
    }
}

/// Holding some out needs at least this many demonstrations in the split.
pub const MIN_DEMOS: usize = 10;

/// A shape of the grasp, release and garbage models.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Shape {
    /// Emitting states.
    pub states: usize,
    /// Gaussian components per state.
    pub mixtures: usize,
}

/// `spec` with every grasp, release and garbage model in `shape` (skips as
/// the spec has them; the silence model keeps its size).
fn with_shape(spec: &TrainSpec, shape: Shape) -> TrainSpec {
    let mut s = spec.clone();
    let resize = |t: &Topology| match t {
        Topology::LeftToRight { skip, .. } => Topology::LeftToRight { states: shape.states, skip: *skip },
        Topology::Ergodic { .. } => Topology::Ergodic { states: shape.states },
        other => other.clone(),
    };
    s.topologies.grasp = resize(&spec.topologies.grasp);
    s.topologies.release = resize(&spec.topologies.release);
    s.topologies.garbage = resize(&spec.topologies.garbage);
    s.topologies.overrides.clear();
    s.mixtures = shape.mixtures;
    s.mixture_overrides.clear();
    s.shapes = None;
    s
}

/// Chooses the shape by held-out grasp accuracy (see the module
/// documentation) and returns the spec that trains in it, with a note of
/// every candidate's held-out result. Returns the spec unchanged, with a
/// note, when the split is too small to hold some of it out or no candidate
/// trains.
///
/// The component counts of one number of states share the single-Gaussian
/// training ([`SingleStage`]: the same models a run of their own would make
/// before its mixture split) and differ only in the mixture passes.
pub fn choose(
    session: &Session,
    demos: &[&Demonstration],
    spec: &TrainSpec,
    search: &ShapeSearch,
    control: &Control<'_>,
) -> Result<(TrainSpec, String)> {
    let mut base = spec.clone();
    base.shapes = None;
    if demos.len() < MIN_DEMOS || search.held_out_every < 2 {
        return Ok((
            base,
            format!(
                "shape as given: {} training demonstrations are too few to hold some out for choosing states and \
                 mixtures (at least {MIN_DEMOS})",
                demos.len()
            ),
        ));
    }
    let every = search.held_out_every;
    let (held, fit): (Vec<(usize, &Demonstration)>, Vec<(usize, &Demonstration)>) =
        demos.iter().copied().enumerate().partition(|(k, _)| k % every == every - 1);
    let held: Vec<&Demonstration> = held.into_iter().map(|(_, d)| d).collect();
    let fit: Vec<&Demonstration> = fit.into_iter().map(|(_, d)| d).collect();

    // (shape, held-out accuracy, penalty there)
    let mut results: Vec<(Shape, f64, f64)> = Vec::new();
    let mut failed = Vec::new();
    for &states in &search.states {
        let mut single: Option<SingleStage> = None;
        for &mixtures in &search.mixtures {
            let shape = Shape { states, mixtures };
            let mut candidate = with_shape(&base, shape);
            candidate.tune_penalty = false;
            match train_shaped(session, &fit, &candidate, "shape-candidate", control, single.as_ref()) {
                Ok((_, true, _)) => anyhow::bail!("training was cancelled while choosing the models' shape"),
                Ok((mut tm, false, stage)) => {
                    if single.is_none() {
                        single = stage;
                    }
                    tm.spec.tuning_demos = usize::MAX;
                    let (penalty, acc) = tune_insertion_penalty(session, &tm, &held)?;
                    results.push((shape, acc, penalty));
                }
                Err(e) => failed.push(format!("{}x{} ({e:#})", shape.states, shape.mixtures)),
            }
        }
    }
    // The best held-out accuracy; on a tie the earlier candidate (fewer
    // states, then fewer components: the smaller model).
    let Some(best) = results.iter().fold(None::<&(Shape, f64, f64)>, |b, r| match b {
        Some(b) if b.1 >= r.1 => Some(b),
        _ => Some(r),
    }) else {
        return Ok((base, format!("shape as given: no candidate shape trained: {}", failed.join("; "))));
    };
    let grasps: usize = score(session, &held, &vec![Vec::new(); held.len()]).counts.n;
    let list: Vec<String> =
        results.iter().map(|(s, acc, p)| format!("{}x{} {acc:.1}% (penalty {p})", s.states, s.mixtures)).collect();
    let mut note = format!(
        "shape chosen by recognising {} held-out training demonstrations ({grasps} grasps) with models trained on \
         the other {}: {} states x {} component{} for grasp, release and garbage models (held-out grasp accuracy, \
         states x components: {})",
        held.len(),
        fit.len(),
        best.0.states,
        best.0.mixtures,
        if best.0.mixtures == 1 { "" } else { "s" },
        list.join(", ")
    );
    if !failed.is_empty() {
        note.push_str(&format!("; not trained: {}", failed.join("; ")));
    }
    Ok((with_shape(&base, best.0), note))
}
