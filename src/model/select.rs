//! Choosing a configuration per model (emitting states, mixtures) by the
//! likelihood of held-out data, as an HTK user compares HVite `-a` forced
//! alignment scores of held-out utterances under candidate model sets.
//!
//! Every candidate is scored on the *same* segmentation of each held-out
//! example, so that a model's figures under two candidates cover the same
//! frames and can be compared directly: the example's own time-aligned
//! segments when it has them, else the forced alignment (HVite `-a`) of its
//! prepared transcription under the first candidate (pass the baseline
//! first). Each segment is then scored by the Viterbi path of its model
//! through it (entry to exit, transitions included), under every candidate.

use super::align::viterbi_model;
use super::decode::force_align;
use super::hmm::ModelSet;
use super::segment::Segment;
use super::train::{Example, Skipped, TranscriptionPrep};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// One model's held-out figures under one candidate.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ModelScore {
    /// Σ of the Viterbi log-likelihoods of the segments the model explains.
    pub log_likelihood: f64,
    /// Frames of those segments.
    pub frames: usize,
    /// Segments of this model in the held-out data.
    pub segments: usize,
    /// Segments it cannot explain (shorter than its minimum duration, or no
    /// such model in the candidate): a candidate with any loses to one with
    /// fewer.
    pub unexplained: usize,
}

/// The held-out scores of every candidate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HeldOutScores {
    /// The models scored (the first candidate's, in its order).
    pub models: Vec<String>,
    /// `scores[c][m]`: model `models[m]` under candidate `c`.
    pub scores: Vec<Vec<ModelScore>>,
    /// Held-out examples that could not be segmented, and why.
    pub skipped: Vec<Skipped>,
}

/// The chosen candidate for one model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Choice {
    /// The model.
    pub model: String,
    /// The index of the chosen candidate.
    pub candidate: usize,
    /// Its held-out figures.
    pub score: ModelScore,
}

/// Held-out scoring that cannot be done.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SelectError {
    /// No candidate set.
    #[error("no candidate model sets to compare")]
    NoCandidates,
    /// No held-out example.
    #[error("no held-out examples to score the candidates on")]
    NoExamples,
    /// Features of a dimension a candidate does not have.
    #[error("held-out example {id} has {got} features per frame but candidate {candidate} has {want}")]
    Dimension {
        /// The example.
        id: String,
        /// The candidate.
        candidate: usize,
        /// The example's dimension.
        got: usize,
        /// The candidate's dimension.
        want: usize,
    },
    /// A segment or transcription names a model the first candidate lacks.
    #[error("held-out example {id}: label {label:?} has no model in the first candidate")]
    UnknownLabel {
        /// The example.
        id: String,
        /// The label.
        label: String,
    },
}

/// Scores every candidate's models on the held-out examples (see the module
/// documentation for the segmentation). Examples without segments are
/// forced-aligned with their transcription prepared by `prep`; those that
/// cannot be aligned are skipped and named.
pub fn held_out_scores(
    candidates: &[&ModelSet],
    held_out: &[Example<'_>],
    prep: &TranscriptionPrep,
) -> Result<HeldOutScores, SelectError> {
    let first = *candidates.first().ok_or(SelectError::NoCandidates)?;
    if held_out.is_empty() {
        return Err(SelectError::NoExamples);
    }
    for e in held_out {
        for (c, set) in candidates.iter().enumerate() {
            if !e.obs.is_empty() && e.obs.dim() != set.dim() {
                return Err(SelectError::Dimension {
                    id: e.id.to_string(),
                    candidate: c,
                    got: e.obs.dim(),
                    want: set.dim(),
                });
            }
        }
    }
    let models: Vec<String> = first.models.iter().map(|m| m.name.clone()).collect();
    let mut scores = vec![vec![ModelScore::default(); models.len()]; candidates.len()];
    let mut skipped = Vec::new();
    for e in held_out {
        let segs: Vec<Segment> = match e.segments {
            Some(s) => s.to_vec(),
            None => {
                let labels = prep.apply(e.labels, &first.inventory);
                if let Some(l) = labels.iter().find(|l| first.index_of(l).is_none()) {
                    return Err(SelectError::UnknownLabel { id: e.id.to_string(), label: l.clone() });
                }
                match force_align(first, &labels, e.obs) {
                    Ok(d) => d.segments,
                    Err(err) => {
                        skipped.push(Skipped { id: e.id.to_string(), reason: err.to_string() });
                        continue;
                    }
                }
            }
        };
        for s in &segs {
            let m = models
                .iter()
                .position(|n| *n == s.label)
                .ok_or_else(|| SelectError::UnknownLabel { id: e.id.to_string(), label: s.label.clone() })?;
            for (c, set) in candidates.iter().enumerate() {
                let sc = &mut scores[c][m];
                sc.segments += 1;
                match set.index_of(&s.label).and_then(|mi| viterbi_model(set, mi, e.obs, s.start, s.end)) {
                    Some((_, ll)) => {
                        sc.log_likelihood += ll;
                        sc.frames += s.len();
                    }
                    None => sc.unexplained += 1,
                }
            }
        }
    }
    Ok(HeldOutScores { models, scores, skipped })
}

impl HeldOutScores {
    /// For every model, the candidate that explains the most of its held-out
    /// segments and, among those, has the highest log-likelihood (the
    /// earliest on a tie). Models without held-out segments keep candidate 0.
    pub fn best_per_model(&self) -> Vec<Choice> {
        self.models
            .iter()
            .enumerate()
            .map(|(m, name)| {
                let mut best = 0;
                for c in 1..self.scores.len() {
                    let (a, b) = (&self.scores[c][m], &self.scores[best][m]);
                    if a.unexplained < b.unexplained
                        || (a.unexplained == b.unexplained && a.log_likelihood > b.log_likelihood)
                    {
                        best = c;
                    }
                }
                Choice { model: name.clone(), candidate: best, score: self.scores[best][m] }
            })
            .collect()
    }

    /// The total held-out log-likelihood of candidate `c` over all models
    /// (segments it cannot explain count nothing; see `unexplained`).
    pub fn total(&self, c: usize) -> f64 {
        self.scores.get(c).map_or(0.0, |s| s.iter().map(|m| m.log_likelihood).sum())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{ClassDef, ClassInventory, ClassRole, Gaussian, Hmm, Mixture, ObsMatrix, Topology};

    fn set_of(states: usize, mean_b: f64) -> ModelSet {
        let inventory = ClassInventory {
            classes: ["A", "B"]
                .iter()
                .map(|n| ClassDef { name: n.to_string(), role: ClassRole::Grasp, description: String::new() })
                .collect(),
        };
        let topo = Topology::LeftToRight { states, skip: false };
        let mut a = Hmm::new("A", &topo, &Gaussian::new(vec![0.0], vec![1.0]));
        let mut b = Hmm::new("B", &topo, &Gaussian::new(vec![mean_b], vec![1.0]));
        for h in [&mut a, &mut b] {
            for i in 1..=states {
                h.trans.set(i, i, 0.5);
                h.trans.set(i, i + 1, 0.5);
            }
        }
        b.states[0] = Mixture::single(Gaussian::new(vec![mean_b], vec![1.0]));
        ModelSet { models: vec![a, b], inventory, var_floor: None }
    }

    /// One-state models, a given segmentation: A on frames 0..=1 (values
    /// 0, 1) scores ln 1 + ln N(0) + ln 0.5 + ln N(1) + ln 0.5 under the
    /// first candidate; B (mean 5 in candidate 0, 4 in candidate 1) on the
    /// frames 4, 4, 4 is better explained by candidate 1; a three-state
    /// candidate cannot explain A's two-frame segment.
    #[test]
    fn held_out_scores_worked_by_hand() {
        let c0 = set_of(1, 5.0);
        let c1 = set_of(1, 4.0);
        let c2 = set_of(3, 4.0);
        let obs = ObsMatrix::from_flat(1, vec![0.0, 1.0, 4.0, 4.0, 4.0]).unwrap();
        let segs = [Segment::new("A", 0, 1), Segment::new("B", 2, 4)];
        let labels = vec!["A".to_string(), "B".to_string()];
        let ex = [Example { id: "h", obs: &obs, labels: &labels, segments: Some(&segs) }];
        let r = held_out_scores(&[&c0, &c1, &c2], &ex, &TranscriptionPrep::none()).unwrap();
        let ln_n = |x: f64, m: f64| -0.5 * ((2.0 * std::f64::consts::PI).ln() + (x - m) * (x - m));
        let want_a = ln_n(0.0, 0.0) + ln_n(1.0, 0.0) + 2.0 * 0.5f64.ln();
        assert!((r.scores[0][0].log_likelihood - want_a).abs() < 1e-9, "{:?}", r.scores[0][0]);
        assert_eq!((r.scores[0][0].frames, r.scores[0][0].segments), (2, 1));
        assert_eq!(r.scores[2][0].unexplained, 1);
        let best = r.best_per_model();
        assert_eq!(best[0].candidate, 0, "A: c0 and c1 tie, c2 cannot explain it");
        assert_eq!(best[1].candidate, 1, "B: mean 4 fits the frames");
        assert!(r.total(1) > r.total(0));
        // Without segments the first candidate's forced alignment is used.
        let ex = [Example { id: "h", obs: &obs, labels: &labels, segments: None }];
        let r2 = held_out_scores(&[&c0, &c1], &ex, &TranscriptionPrep::none()).unwrap();
        assert_eq!(r2.scores[0][0].frames + r2.scores[0][1].frames, 5);
        assert_eq!(r2.best_per_model()[1].candidate, 1);
    }

    /// Candidates trained with 1 and with 4 emitting states on data drawn
    /// from 4-state models: held-out data chooses 4 states for most grasp
    /// models (10 of 14 when this was written) and overall.
    #[test]
    fn held_out_likelihood_prefers_the_true_state_count() {
        use crate::model::sample::SyntheticTask;
        use crate::model::train::{train_flat_start, Control, FlatStartConfig, ReestConfig};
        use crate::model::TopologyConfig;
        use rand::SeedableRng;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let inv = ClassInventory::kamakura();
        let task = SyntheticTask::new(&inv, 4, 4, 0.8, 2.0, 24, &mut rng);
        let ex: Vec<Example<'_>> = task
            .demos
            .iter()
            .map(|(obs, segs, words)| Example { id: "d", obs, labels: words, segments: Some(segs) })
            .collect();
        let (train, held) = ex.split_at(16);
        let prep = TranscriptionPrep::default();
        let train_with = |n: usize| {
            let out = train_flat_start(
                &inv,
                &TopologyConfig::with_states(n),
                train,
                &prep,
                &FlatStartConfig::default(),
                &ReestConfig::default(),
                8,
                &Control::default(),
            )
            .unwrap();
            out.models().clone()
        };
        let (one, four) = (train_with(1), train_with(4));
        let r = held_out_scores(&[&one, &four], held, &prep).unwrap();
        let best = r.best_per_model();
        let grasps: Vec<&Choice> = best.iter().filter(|c| inv.role_of(&c.model) == Some(ClassRole::Grasp)).collect();
        let four_wins = grasps.iter().filter(|c| c.candidate == 1).count();
        // Each grasp occurs in only one or two of the eight held-out
        // demonstrations, so the choice is noisy per model; most must be right.
        assert!(four_wins * 2 > grasps.len(), "4 states chosen for {four_wins} of {} grasps", grasps.len());
        assert!(r.total(1) > r.total(0));
    }

    #[test]
    fn bad_input_is_refused() {
        let c0 = set_of(1, 5.0);
        assert_eq!(held_out_scores(&[], &[], &TranscriptionPrep::none()), Err(SelectError::NoCandidates));
        assert_eq!(held_out_scores(&[&c0], &[], &TranscriptionPrep::none()), Err(SelectError::NoExamples));
        let obs = ObsMatrix::from_flat(2, vec![0.0; 4]).unwrap();
        let labels = vec!["A".to_string()];
        let ex = [Example { id: "h", obs: &obs, labels: &labels, segments: None }];
        assert!(matches!(
            held_out_scores(&[&c0], &ex, &TranscriptionPrep::none()),
            Err(SelectError::Dimension { got: 2, want: 1, .. })
        ));
    }
}
