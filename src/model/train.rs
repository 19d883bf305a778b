//! Training: flat start, embedded Baum-Welch, bootstrap from time-aligned
//! segments, mixture splitting; with reports, progress and cancellation.
//!
//! The semantics follow HTK: `flat_start` is HCompV, `embedded_iteration` one
//! pass of HERest, `bootstrap` HInit followed by HRest, `split_mixtures` HHEd's
//! `MU` command.
//!
//! Accumulation runs in parallel over training examples (rayon) in fixed
//! chunks whose statistics are summed in example order, so the same input gives
//! the same models bit for bit whatever the number of threads.

use super::align::viterbi_model;
use super::forward_backward::{accumulate, accumulate_weighted, min_duration, Accumulators, FbFailure};
use super::gaussian::{Gaussian, Mixture};
use super::hmm::{ModelSet, TopologyConfig};
use super::labels::{ClassInventory, ClassRole};
use super::obs::ObsMatrix;
use super::segment::Segment;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use thiserror::Error;

/// Examples accumulated together before their statistics are merged. Fixed, so
/// that the reduction order does not depend on the thread count.
const CHUNK: usize = 4;

/// One training demonstration: its features and its transcription.
#[derive(Debug, Clone, Copy)]
pub struct Example<'a> {
    /// A name for reports (the demonstration id).
    pub id: &'a str,
    /// The observation matrix.
    pub obs: &'a ObsMatrix,
    /// The label sequence (model names).
    pub labels: &'a [String],
    /// Time-aligned segments, when a person corrected them (used by `bootstrap`).
    pub segments: Option<&'a [Segment]>,
}

/// Which parameters re-estimation updates (HERest's `-u tmvw`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct UpdateFlags {
    /// Transition probabilities.
    pub transitions: bool,
    /// Means.
    pub means: bool,
    /// Variances.
    pub variances: bool,
    /// Mixture weights.
    pub weights: bool,
}

impl Default for UpdateFlags {
    fn default() -> Self {
        Self { transitions: true, means: true, variances: true, weights: true }
    }
}

impl UpdateFlags {
    /// Parses HERest's letters, any of `t`, `m`, `v`, `w`.
    pub fn parse(s: &str) -> Option<Self> {
        let mut f = Self { transitions: false, means: false, variances: false, weights: false };
        for c in s.chars() {
            match c {
                't' => f.transitions = true,
                'm' => f.means = true,
                'v' => f.variances = true,
                'w' => f.weights = true,
                _ => return None,
            }
        }
        Some(f)
    }
}

/// Re-estimation settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReestConfig {
    /// What to update.
    pub update: UpdateFlags,
    /// A model seen in fewer examples keeps its parameters (HERest `-m`).
    pub min_examples: usize,
    /// A component with less occupancy than this keeps its parameters.
    pub min_occupancy: f64,
    /// Forward-backward pruning beam (HERest `-t`); `None` computes everything.
    #[serde(default)]
    pub beam: Option<f64>,
}

impl Default for ReestConfig {
    fn default() -> Self {
        Self { update: UpdateFlags::default(), min_examples: 1, min_occupancy: 1e-6, beam: None }
    }
}

/// How transcriptions are prepared for training (thesis 5.1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TranscriptionPrep {
    /// Insert the garbage model between a release and the next grasp, "even
    /// where the execution was made very smoothly" (thesis 5.1, 5.3.3).
    pub garbage_between_pairs: bool,
    /// Put the silence model at the start and end of every transcription that
    /// does not already begin or end with it.
    pub silence_at_ends: bool,
    /// Also insert the garbage model before the first grasp and after the
    /// last release (inside the silence): the reach to the first object and
    /// the move away from the last are garbage motion too.
    #[serde(default)]
    pub garbage_at_ends: bool,
}

impl Default for TranscriptionPrep {
    fn default() -> Self {
        Self { garbage_between_pairs: true, silence_at_ends: true, garbage_at_ends: false }
    }
}

impl TranscriptionPrep {
    /// Transcriptions used as they are (what HTK's HERest does).
    pub fn none() -> Self {
        Self { garbage_between_pairs: false, silence_at_ends: false, garbage_at_ends: false }
    }

    /// Applies the preparation to one transcription. Labels missing from the
    /// inventory are left as they are.
    ///
    /// A transcription without any release that ends on a grasp is a task of
    /// reach and hold: the hand holds the last object until the recording
    /// stops, so nothing is added after that grasp (a garbage and silence
    /// there would teach the silence model the held posture, and recognition
    /// then ends every hold early on silence). Write the silence into the
    /// transcription where the hand does return to rest.
    pub fn apply(&self, labels: &[String], inv: &ClassInventory) -> Vec<String> {
        let garbage = inv.first_with_role(ClassRole::Garbage);
        let silence = inv.first_with_role(ClassRole::Silence);
        let role = |l: &str| inv.role_of(l);
        let holds_to_end = !labels.iter().any(|l| role(l) == Some(ClassRole::Release))
            && labels.last().is_some_and(|l| role(l) == Some(ClassRole::Grasp));
        let mut out: Vec<String> = Vec::with_capacity(labels.len() + 6);
        for (i, l) in labels.iter().enumerate() {
            if let (true, Some(g)) = (self.garbage_between_pairs, garbage) {
                // After a release, or after a grasp in tasks without releases
                // (reach and hold: the hand moves on from a held object).
                let prev = if i > 0 { role(&labels[i - 1]) } else { None };
                let after_pair = matches!(prev, Some(ClassRole::Release) | Some(ClassRole::Grasp));
                if after_pair && role(l) == Some(ClassRole::Grasp) {
                    out.push(g.to_string());
                }
            }
            out.push(l.clone());
        }
        if let (true, Some(g)) = (self.garbage_at_ends, garbage) {
            if out.iter().position(|l| role(l) == Some(ClassRole::Grasp)).is_some() {
                let first = out.iter().position(|l| role(l) == Some(ClassRole::Grasp)).unwrap_or(0);
                if first == 0 || out[first - 1] != g {
                    out.insert(first, g.to_string());
                }
                // After the last release, or the last grasp when there is none.
                let last_pair = out
                    .iter()
                    .rposition(|l| role(l) == Some(ClassRole::Release))
                    .or_else(|| out.iter().rposition(|l| role(l) == Some(ClassRole::Grasp)));
                if let Some(last) = last_pair.filter(|_| !holds_to_end) {
                    if out.get(last + 1).map(String::as_str) != Some(g) {
                        out.insert(last + 1, g.to_string());
                    }
                }
            }
        }
        if let (true, Some(s)) = (self.silence_at_ends, silence) {
            if out.first().map(String::as_str) != Some(s) {
                out.insert(0, s.to_string());
            }
            if out.last().map(String::as_str) != Some(s) && !holds_to_end {
                out.push(s.to_string());
            }
        }
        out
    }
}

/// Why an example was left out of a pass.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Skipped {
    /// The example.
    pub id: String,
    /// Why, in words.
    pub reason: String,
}

/// What one re-estimation pass did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IterationReport {
    /// The pass, from 1.
    pub iteration: usize,
    /// Total log-likelihood of the examples used, under the models before the
    /// pass's update.
    pub log_likelihood: f64,
    /// Frames used.
    pub frames: usize,
    /// Examples used.
    pub examples: usize,
    /// Examples skipped and why.
    pub skipped: Vec<Skipped>,
    /// Variance elements raised to the floor.
    pub variances_floored: usize,
    /// States (model, 1-based HTK state number) that got no occupancy and kept
    /// their parameters.
    pub unoccupied_states: Vec<(String, usize)>,
    /// Models seen in too few examples, left unchanged (name, examples).
    pub models_not_updated: Vec<(String, usize)>,
}

impl IterationReport {
    /// Average log-likelihood per frame (what HERest prints).
    pub fn avg_per_frame(&self) -> f64 {
        if self.frames == 0 {
            0.0
        } else {
            self.log_likelihood / self.frames as f64
        }
    }
}

/// The report of a whole training run.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TrainReport {
    /// How the models were initialised.
    pub init: String,
    /// One entry per embedded pass.
    pub iterations: Vec<IterationReport>,
    /// Notes from initialisation (models without segments, ...).
    pub notes: Vec<String>,
}

/// Progress of a training run, for progress bars.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// The current pass, from 1.
    pub iteration: usize,
    /// Passes in all.
    pub iterations: usize,
    /// Examples done in this pass.
    pub done: usize,
    /// Examples in a pass.
    pub total: usize,
    /// The log-likelihood of the last finished pass, if any.
    pub last_log_likelihood: Option<f64>,
}

/// How the caller watches and stops a run.
#[derive(Default, Clone, Copy)]
pub struct Control<'a> {
    /// Called now and then from worker threads.
    pub progress: Option<&'a (dyn Fn(Progress) + Sync)>,
    /// Set to stop the run; it then returns the models it started from.
    pub cancel: Option<&'a AtomicBool>,
}

impl Control<'_> {
    fn cancelled(&self) -> bool {
        self.cancel.is_some_and(|c| c.load(Ordering::Relaxed))
    }
}

/// Training that cannot be done, with what to do about it.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TrainError {
    /// No example at all.
    #[error("no training examples: add demonstrations to the training split")]
    NoExamples,
    /// No example could be used.
    #[error("none of the {0} training examples could be aligned with its transcription (are they shorter than their transcriptions' minimum durations? use fewer emitting states)")]
    NothingUsable(usize),
    /// A transcription names a model the set lacks.
    #[error("example {id}: label {label:?} has no model (add it to the class inventory or fix the transcription)")]
    UnknownLabel {
        /// The example.
        id: String,
        /// The label.
        label: String,
    },
    /// Features of different dimensions.
    #[error("example {id} has {got} features per frame but the models have {want}")]
    Dimension {
        /// The example.
        id: String,
        /// Its dimension.
        got: usize,
        /// The models' dimension.
        want: usize,
    },
    /// A NaN or infinite feature value.
    #[error("example {id}: feature {dim} of frame {frame} is not a finite number")]
    NonFinite {
        /// The example.
        id: String,
        /// The frame.
        frame: usize,
        /// The feature index.
        dim: usize,
    },
}

/// The result of a run: finished, or cancelled with the models it started from.
#[derive(Debug, Clone)]
pub enum Outcome {
    /// The run finished.
    Done(ModelSet, TrainReport),
    /// The run was cancelled; the models are the ones it started from.
    Cancelled(ModelSet, TrainReport),
}

impl Outcome {
    /// The models, whichever way the run ended.
    pub fn models(&self) -> &ModelSet {
        match self {
            Outcome::Done(m, _) | Outcome::Cancelled(m, _) => m,
        }
    }

    /// The report.
    pub fn report(&self) -> &TrainReport {
        match self {
            Outcome::Done(_, r) | Outcome::Cancelled(_, r) => r,
        }
    }
}

pub(crate) fn check_examples(examples: &[Example<'_>], dim: Option<usize>) -> Result<usize, TrainError> {
    let first = examples.first().ok_or(TrainError::NoExamples)?;
    let want = dim.unwrap_or(first.obs.dim());
    for e in examples {
        if e.obs.dim() != want && !e.obs.is_empty() {
            return Err(TrainError::Dimension { id: e.id.to_string(), got: e.obs.dim(), want });
        }
        if let Some((frame, dim)) = e.obs.first_non_finite() {
            return Err(TrainError::NonFinite { id: e.id.to_string(), frame, dim });
        }
    }
    Ok(want)
}

/// The mean and variance of every feature over all frames of the examples.
/// Returns `None` when there are no frames.
pub fn global_stats(examples: &[Example<'_>]) -> Option<(Vec<f64>, Vec<f64>)> {
    let d = examples.iter().find(|e| !e.obs.is_empty())?.obs.dim();
    let mut n = 0usize;
    let mut mean = vec![0.0; d];
    let mut m2 = vec![0.0; d];
    // Welford's update: exact enough for long recordings with large offsets.
    for e in examples {
        for x in e.obs.frames() {
            n += 1;
            for k in 0..d {
                let delta = x[k] - mean[k];
                mean[k] += delta / n as f64;
                m2[k] += delta * (x[k] - mean[k]);
            }
        }
    }
    if n == 0 {
        return None;
    }
    Some((mean, m2.into_iter().map(|v| v / n as f64).collect()))
}

/// Flat start (HCompV): every state of every model gets the global mean and
/// variance; the variance floor is `floor_fraction` times the global variance.
///
/// A feature that never varies (a masked or broken sensor) would get zero
/// variance; its variance and floor are set to a small positive value so the
/// densities stay finite, and it then carries no information.
///
/// The states of ergodic models start identical here, as in HTK, and
/// Baum-Welch alone never sets them apart: [`train_flat_start`] does.
pub fn flat_start(
    inventory: &ClassInventory,
    topologies: &TopologyConfig,
    examples: &[Example<'_>],
    floor_fraction: f64,
) -> Result<ModelSet, TrainError> {
    check_examples(examples, None)?;
    let (mean, mut var) = global_stats(examples).ok_or(TrainError::NoExamples)?;
    for v in &mut var {
        if *v < 1e-8 {
            *v = 1e-8;
        }
    }
    let mut set = ModelSet::uniform(inventory, topologies, &Gaussian::new(mean, var.clone()));
    set.var_floor = Some(var.iter().map(|v| v * floor_fraction).collect());
    Ok(set)
}

/// How the states of ergodic models are set apart during flat-start training.
///
/// From HCompV's flat start every state of every model is the same Gaussian.
/// For left-to-right models the transcription's order breaks the symmetry
/// during Baum-Welch; the states of an ergodic model (every emitting state
/// linked to every other, the thesis's GARBAGE) are interchangeable, get the
/// same statistics in every pass and stay identical for ever, in HTK too: the
/// model has one state's worth of density however many states it has.
///
/// Setting them apart at the flat start itself (k-means of all frames, or
/// moved means) makes the ergodic model explain every frame better than the
/// still-flat models around it, so it swallows their frames: on synthetic
/// thesis-like tasks that ended *below* the symmetric start's likelihood in 3
/// of 4 cases. Splitting after a few symmetric passes, once the other models
/// have found their frames, beat the symmetric start in all 6 cases tried
/// (HTK users do the same with HHEd's `MU` between HERest passes).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum SymmetryBreak {
    /// Never: the ergodic states stay identical (plain HCompV + HERest).
    Never,
    /// After `after_passes` passes, the frames forced alignment (HVite `-a`)
    /// gives each ergodic model are clustered by k-means into as many
    /// clusters as it has states (k-means++ seeded by `seed`, at most
    /// `iterations` Lloyd passes, distances in units of the model's standard
    /// deviations); each state gets its cluster's mean and keeps its variance.
    KMeans {
        /// Symmetric passes before the split.
        after_passes: usize,
        /// Lloyd iterations at most.
        iterations: usize,
        /// Seed of the k-means++ seeding.
        seed: u64,
    },
    /// After `after_passes` passes, each state's mean moves by `fraction` of
    /// its standard deviation times a standard normal draw per state and
    /// feature (seeded), so the states move in different directions.
    Perturb {
        /// Symmetric passes before the split.
        after_passes: usize,
        /// The size of the move, in the state's standard deviations.
        fraction: f64,
        /// Seed of the draws.
        seed: u64,
    },
}

impl Default for SymmetryBreak {
    /// k-means of the aligned frames after 4 passes (half of the thesis's 8).
    fn default() -> Self {
        SymmetryBreak::KMeans { after_passes: 4, iterations: 20, seed: 0 }
    }
}

impl SymmetryBreak {
    /// The symmetric passes before the split (`None` for [`SymmetryBreak::Never`]).
    pub fn after_passes(&self) -> Option<usize> {
        match self {
            SymmetryBreak::Never => None,
            SymmetryBreak::KMeans { after_passes, .. } | SymmetryBreak::Perturb { after_passes, .. } => {
                Some(*after_passes)
            }
        }
    }
}

/// Flat-start training settings: HCompV's `-f` and how ergodic models are
/// set apart (which HCompV and HERest do not do).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FlatStartConfig {
    /// The variance floor as a fraction of the global variance (HCompV `-f`).
    pub floor_fraction: f64,
    /// How the states of ergodic models are set apart.
    #[serde(default)]
    pub ergodic: SymmetryBreak,
}

impl Default for FlatStartConfig {
    /// HCompV `-f 0.01`, ergodic states split by k-means after 4 passes.
    fn default() -> Self {
        Self { floor_fraction: 0.01, ergodic: SymmetryBreak::default() }
    }
}

/// True when every emitting state of the model links to every emitting state
/// (and it has more than one): its states are interchangeable under a flat
/// start.
pub fn is_ergodic(model: &super::hmm::Hmm) -> bool {
    let n = model.num_emitting();
    n > 1 && (1..=n).all(|i| (1..=n).all(|j| model.trans.get(i, j) > 0.0))
}

/// Flat start and embedded training (HCompV, then `iterations` passes of
/// HERest), with the states of ergodic models set apart after
/// `cfg.ergodic`'s passes ([`break_ergodic_symmetry`]). With
/// [`SymmetryBreak::Never`], or fewer passes than the split needs, this is
/// exactly [`flat_start`] followed by [`train_embedded`]. The report holds
/// every pass, numbered from 1; a cancelled run returns the flat start.
#[allow(clippy::too_many_arguments)]
pub fn train_flat_start(
    inventory: &ClassInventory,
    topologies: &TopologyConfig,
    examples: &[Example<'_>],
    prep: &TranscriptionPrep,
    flat: &FlatStartConfig,
    cfg: &ReestConfig,
    iterations: usize,
    control: &Control<'_>,
) -> Result<Outcome, TrainError> {
    let start = flat_start(inventory, topologies, examples, flat.floor_fraction)?;
    let init = "flat start (HCompV)".to_string();
    let split_at = flat.ergodic.after_passes().filter(|&k| k < iterations && start.models.iter().any(is_ergodic));
    let Some(k) = split_at else {
        return Ok(match train_embedded(&start, examples, prep, cfg, iterations, control)? {
            Outcome::Done(m, r) => Outcome::Done(m, TrainReport { init, ..r }),
            Outcome::Cancelled(m, r) => Outcome::Cancelled(m, TrainReport { init, ..r }),
        });
    };
    let first = train_embedded(&start, examples, prep, cfg, k, control)?;
    let mut report = TrainReport { init, ..first.report().clone() };
    if let Outcome::Cancelled(..) = first {
        return Ok(Outcome::Cancelled(start, report));
    }
    let (split, notes) = break_ergodic_symmetry(first.models(), examples, prep, &flat.ergodic);
    report.notes.extend(notes);
    let second = train_embedded(&split, examples, prep, cfg, iterations - k, control)?;
    report.iterations.extend(second.report().iterations.iter().cloned().map(|mut r| {
        r.iteration += k;
        r
    }));
    Ok(match second {
        Outcome::Done(m, _) => Outcome::Done(m, report),
        Outcome::Cancelled(..) => Outcome::Cancelled(start, report),
    })
}

/// Sets apart the states of every ergodic model of `set` as `how` says (the
/// pass count in it is the caller's business and not used here). For
/// [`SymmetryBreak::KMeans`] the examples are forced-aligned (HVite `-a`)
/// with their prepared transcriptions; an ergodic model with fewer aligned
/// frames than states is moved as `Perturb` with 0.3 standard deviations
/// instead. Returns the new set and a note per model.
pub fn break_ergodic_symmetry(
    set: &ModelSet,
    examples: &[Example<'_>],
    prep: &TranscriptionPrep,
    how: &SymmetryBreak,
) -> (ModelSet, Vec<String>) {
    let mut out = set.clone();
    let mut notes = Vec::new();
    let ergodic: Vec<usize> = (0..set.models.len()).filter(|&m| is_ergodic(&set.models[m])).collect();
    if ergodic.is_empty() {
        return (out, notes);
    }
    // Frames forced alignment gives each ergodic model (KMeans only).
    let mut frames: Vec<Vec<&[f64]>> = vec![Vec::new(); set.models.len()];
    if let SymmetryBreak::KMeans { .. } = how {
        let aligned: Vec<Vec<super::segment::Segment>> = examples
            .par_iter()
            .map(|e| {
                let labels = prep.apply(e.labels, &set.inventory);
                super::decode::force_align(set, &labels, e.obs).map(|d| d.segments).unwrap_or_default()
            })
            .collect();
        for (e, segs) in examples.iter().zip(&aligned) {
            for s in segs {
                if let Some(m) = set.index_of(&s.label).filter(|m| ergodic.contains(m)) {
                    frames[m].extend((s.start..=s.end).map(|t| e.obs.frame(t)));
                }
            }
        }
    }
    for &m in &ergodic {
        let model = &mut out.models[m];
        let n = model.num_emitting();
        // The model's states are identical after a symmetric start; when they
        // are not, each state is split about its own density.
        let means: Vec<Vec<f64>> = match how {
            SymmetryBreak::Never => continue,
            SymmetryBreak::KMeans { iterations, seed, .. } if frames[m].len() >= n => {
                let sd: Vec<f64> = model.states[0].components[0].var().iter().map(|v| v.sqrt()).collect();
                let c = kmeans(&frames[m], &sd, n, *iterations, *seed);
                notes.push(format!(
                    "{}: {} states set apart by k-means of its {} aligned frames",
                    model.name,
                    n,
                    frames[m].len()
                ));
                c
            }
            SymmetryBreak::KMeans { seed, .. } => {
                notes.push(format!(
                    "{}: only {} aligned frames for {} states, states moved by 0.3 standard deviations instead",
                    model.name,
                    frames[m].len(),
                    n
                ));
                perturbed(model, 0.3, *seed)
            }
            SymmetryBreak::Perturb { fraction, seed, .. } => {
                notes.push(format!("{}: {} states moved by {} standard deviations", model.name, n, fraction));
                perturbed(model, *fraction, *seed)
            }
        };
        for (st, mu) in model.states.iter_mut().zip(means) {
            for g in &mut st.components {
                g.set_mean(mu.clone());
            }
        }
    }
    (out, notes)
}

/// Each state's first component's mean moved by `fraction` of its standard
/// deviation times a seeded standard normal draw per feature.
fn perturbed(model: &super::hmm::Hmm, fraction: f64, seed: u64) -> Vec<Vec<f64>> {
    use rand::SeedableRng;
    use rand_distr::{Distribution, StandardNormal};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    model
        .states
        .iter()
        .map(|st| {
            let g = &st.components[0];
            g.mean()
                .iter()
                .zip(g.var())
                .map(|(m, v)| {
                    let z: f64 = StandardNormal.sample(&mut rng);
                    m + fraction * v.sqrt() * z
                })
                .collect()
        })
        .collect()
}

/// The `k` centroids of a k-means clustering of `points` (at least `k` of
/// them), distances in units of `sd` per feature, k-means++ seeding from
/// `seed`, at most `iterations` Lloyd passes. An emptied cluster keeps its
/// centre.
fn kmeans(points: &[&[f64]], sd: &[f64], k: usize, iterations: usize, seed: u64) -> Vec<Vec<f64>> {
    use rand::{Rng, SeedableRng};
    let d = sd.len();
    let scale: Vec<f64> = sd.iter().map(|s| if *s > 0.0 { 1.0 / s } else { 1.0 }).collect();
    let pts: Vec<Vec<f64>> = points.iter().map(|x| x.iter().zip(&scale).map(|(v, s)| v * s).collect()).collect();
    let n = pts.len();
    let dist2 = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    // k-means++: each new centre drawn with probability proportional to the
    // squared distance to the nearest centre so far.
    let mut centres: Vec<Vec<f64>> = vec![pts[rng.random_range(0..n)].clone()];
    let mut near: Vec<f64> = pts.iter().map(|p| dist2(p, &centres[0])).collect();
    while centres.len() < k {
        let sum: f64 = near.iter().sum();
        let pick = if sum > 0.0 {
            let mut u = rng.random::<f64>() * sum;
            let mut pick = n - 1;
            for (i, w) in near.iter().enumerate() {
                if u < *w {
                    pick = i;
                    break;
                }
                u -= w;
            }
            pick
        } else {
            // Every point sits on a centre: repeat one (the states stay
            // apart where the data are apart, which here they are not).
            rng.random_range(0..n)
        };
        let c = pts[pick].clone();
        for (p, nd) in pts.iter().zip(near.iter_mut()) {
            *nd = nd.min(dist2(p, &c));
        }
        centres.push(c);
    }
    let mut assign = vec![usize::MAX; n];
    for _ in 0..iterations {
        let mut changed = false;
        for (p, a) in pts.iter().zip(assign.iter_mut()) {
            let best = (0..k)
                .map(|c| (c, dist2(p, &centres[c])))
                .fold((0, f64::INFINITY), |b, (c, dd)| if dd < b.1 { (c, dd) } else { b })
                .0;
            if *a != best {
                *a = best;
                changed = true;
            }
        }
        if !changed {
            break;
        }
        let mut sums = vec![vec![0.0; d]; k];
        let mut counts = vec![0usize; k];
        for (p, &a) in pts.iter().zip(&assign) {
            counts[a] += 1;
            sums[a].iter_mut().zip(p).for_each(|(s, x)| *s += x);
        }
        for c in 0..k {
            if counts[c] > 0 {
                centres[c] = sums[c].iter().map(|s| s / counts[c] as f64).collect();
            }
        }
    }
    centres.into_iter().map(|c| c.iter().zip(&scale).map(|(z, s)| z / s).collect()).collect()
}

/// Model indices of a transcription.
pub(crate) fn positions_of(set: &ModelSet, e: &Example<'_>, labels: &[String]) -> Result<Vec<usize>, TrainError> {
    labels
        .iter()
        .map(|l| set.index_of(l).ok_or_else(|| TrainError::UnknownLabel { id: e.id.to_string(), label: l.clone() }))
        .collect()
}

/// Accumulates statistics over units of work (an example, or a segment of one),
/// in parallel with a fixed reduction order. `work(i, acc)` adds unit `i`.
fn accumulate_all<F>(
    set: &ModelSet,
    n: usize,
    control: &Control<'_>,
    progress: &(dyn Fn(usize) + Sync),
    work: F,
) -> (Accumulators, Vec<(usize, String)>)
where
    F: Fn(usize, &mut Accumulators) -> Option<String> + Sync,
{
    let done = AtomicUsize::new(0);
    let idx: Vec<usize> = (0..n).collect();
    let parts: Vec<(Accumulators, Vec<(usize, String)>)> = idx
        .par_chunks(CHUNK)
        .map(|chunk| {
            let mut acc = Accumulators::new(set);
            let mut skipped = Vec::new();
            for &i in chunk {
                if control.cancelled() {
                    break;
                }
                if let Some(why) = work(i, &mut acc) {
                    skipped.push((i, why));
                }
                let d = done.fetch_add(1, Ordering::Relaxed) + 1;
                progress(d);
            }
            (acc, skipped)
        })
        .collect();
    let mut total = Accumulators::new(set);
    let mut skipped = Vec::new();
    for (a, s) in parts {
        total.add(&a);
        skipped.extend(s);
    }
    (total, skipped)
}

/// Why forward-backward left an example out, in words for reports.
pub(crate) fn describe_failure(f: &FbFailure) -> String {
    match f {
        FbFailure::TooShort { frames, needed } => {
            format!("{frames} frames, shorter than the {needed}-frame minimum duration of its transcription")
        }
        FbFailure::NoPath => "no path through its composite model has non-zero probability".into(),
        FbFailure::BadWeights { frames, weights } => {
            format!("{weights} frame weights for {frames} frames (one finite, non-negative weight per frame is needed)")
        }
    }
}

/// The E-step of HERest over many examples: forward-backward of every example
/// through the chain `positions[i]`, statistics summed in parallel in a fixed
/// order (so the result does not depend on the thread count). `weights[i]`,
/// when `weights` is not empty, weights example `i`'s frames (see
/// [`accumulate_weighted`]). Returns the statistics and the examples left out.
/// Shared by training and adaptation (`adapt`), so both see the same
/// statistics.
pub(crate) fn accumulate_examples(
    set: &ModelSet,
    examples: &[Example<'_>],
    positions: &[Vec<usize>],
    weights: &[Option<&[f64]>],
    beam: Option<f64>,
    control: &Control<'_>,
    progress: &(dyn Fn(usize) + Sync),
) -> (Accumulators, Vec<Skipped>) {
    let (acc, skipped) = accumulate_all(set, examples.len(), control, progress, |i, acc| {
        let w = weights.get(i).copied().flatten();
        accumulate_weighted(set, &positions[i], examples[i].obs, w, acc, beam).err().map(|f| describe_failure(&f))
    });
    let skipped = skipped.into_iter().map(|(i, reason)| Skipped { id: examples[i].id.to_string(), reason }).collect();
    (acc, skipped)
}

/// One pass of embedded Baum-Welch re-estimation (HERest): a composite model
/// per example from its (prepared) transcription, all models re-estimated
/// together. Returns the new models and the pass's report.
pub fn embedded_iteration(
    set: &ModelSet,
    examples: &[Example<'_>],
    transcriptions: &[Vec<String>],
    cfg: &ReestConfig,
    iteration: usize,
    control: &Control<'_>,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<(ModelSet, IterationReport), TrainError> {
    let positions: Vec<Vec<usize>> =
        examples.iter().zip(transcriptions).map(|(e, t)| positions_of(set, e, t)).collect::<Result<_, _>>()?;
    let (acc, skipped) = accumulate_examples(set, examples, &positions, &[], cfg.beam, control, progress);
    if acc.utterances == 0 {
        return Err(TrainError::NothingUsable(examples.len()));
    }
    let (new, mut report) = reestimate(set, &acc, cfg);
    report.iteration = iteration;
    report.skipped = skipped;
    Ok((new, report))
}

/// Re-estimates a model set from accumulated statistics. Parameters without
/// enough occupancy keep their values and are reported; the variance floor of
/// the set is applied to every updated variance.
pub fn reestimate(set: &ModelSet, acc: &Accumulators, cfg: &ReestConfig) -> (ModelSet, IterationReport) {
    let mut new = set.clone();
    let mut floored = 0;
    let mut unoccupied = Vec::new();
    let mut not_updated = Vec::new();
    let floor = set.var_floor.clone();
    for (m, (model, macc)) in new.models.iter_mut().zip(&acc.models).enumerate() {
        if macc.examples == 0 {
            continue;
        }
        if macc.examples < cfg.min_examples {
            not_updated.push((model.name.clone(), macc.examples));
            continue;
        }
        let old = &set.models[m];
        for (j, (st, sacc)) in model.states.iter_mut().zip(&macc.states).enumerate() {
            if sacc.occ < cfg.min_occupancy {
                unoccupied.push((model.name.clone(), j + 1));
                continue;
            }
            let mut weights = st.weights.clone();
            for (c, g) in st.components.iter_mut().enumerate() {
                let occ = sacc.comp_occ[c];
                if cfg.update.weights {
                    weights[c] = occ / sacc.occ;
                }
                if occ < cfg.min_occupancy {
                    continue;
                }
                let mu0 = old.states[j].components[c].mean();
                let shift: Vec<f64> = sacc.s1[c].iter().map(|s| s / occ).collect();
                let mean: Vec<f64> = mu0.iter().zip(&shift).map(|(m0, s)| m0 + s).collect();
                if cfg.update.variances {
                    let mut var: Vec<f64> =
                        sacc.s2[c].iter().zip(&shift).map(|(s2, s)| (s2 / occ - s * s).max(0.0)).collect();
                    if let Some(f) = &floor {
                        for (v, fl) in var.iter_mut().zip(f) {
                            if *v < *fl {
                                *v = *fl;
                                floored += 1;
                            }
                        }
                    }
                    g.set_var(var);
                }
                if cfg.update.means {
                    g.set_mean(mean);
                }
            }
            if cfg.update.weights {
                // Components without occupancy keep a tiny weight so they can recover.
                let sum: f64 = weights.iter().sum();
                if sum > 0.0 {
                    st.weights = weights.iter().map(|w| w / sum).collect();
                }
            }
        }
        if cfg.update.transitions {
            let n = model.trans.size();
            for i in 0..n - 1 {
                let row = &macc.trans[i * n..(i + 1) * n];
                let sum: f64 = row.iter().sum();
                if sum > cfg.min_occupancy {
                    for (jj, v) in row.iter().enumerate() {
                        model.trans.set(i, jj, v / sum);
                    }
                }
            }
        }
    }
    let report = IterationReport {
        iteration: 0,
        log_likelihood: acc.log_prob,
        frames: acc.frames,
        examples: acc.utterances,
        skipped: Vec::new(),
        variances_floored: floored,
        unoccupied_states: unoccupied,
        models_not_updated: not_updated,
    };
    (new, report)
}

/// Runs `iterations` passes of embedded re-estimation.
pub fn train_embedded(
    set: &ModelSet,
    examples: &[Example<'_>],
    prep: &TranscriptionPrep,
    cfg: &ReestConfig,
    iterations: usize,
    control: &Control<'_>,
) -> Result<Outcome, TrainError> {
    check_examples(examples, Some(set.dim()))?;
    let transcriptions: Vec<Vec<String>> = examples.iter().map(|e| prep.apply(e.labels, &set.inventory)).collect();
    let mut report = TrainReport { init: "given models".into(), ..Default::default() };
    let mut cur = set.clone();
    for it in 1..=iterations {
        if control.cancelled() {
            return Ok(Outcome::Cancelled(set.clone(), report));
        }
        let last = report.iterations.last().map(|r| r.log_likelihood);
        let total = examples.len();
        let progress = |done: usize| {
            if let Some(p) = control.progress {
                p(Progress { iteration: it, iterations, done, total, last_log_likelihood: last });
            }
        };
        let (next, rep) = embedded_iteration(&cur, examples, &transcriptions, cfg, it, control, &progress)?;
        if control.cancelled() {
            return Ok(Outcome::Cancelled(set.clone(), report));
        }
        report.iterations.push(rep);
        cur = next;
    }
    Ok(Outcome::Done(cur, report))
}

/// The segments of each model in the examples: (example index, start, end).
fn segments_by_model(set: &ModelSet, examples: &[Example<'_>]) -> Vec<Vec<(usize, usize, usize)>> {
    let mut by = vec![Vec::new(); set.models.len()];
    for (i, e) in examples.iter().enumerate() {
        for s in e.segments.unwrap_or(&[]) {
            if let Some(m) = set.index_of(&s.label) {
                if s.end < e.obs.len() && s.start <= s.end {
                    by[m].push((i, s.start, s.end));
                }
            }
        }
    }
    by
}

/// Initialises one model from its segments by segmental k-means (HInit): a
/// uniform split of every segment over the states, then repeated Viterbi
/// alignment and re-estimation of means, variances and transitions from the
/// alignment. Returns false when no segment is long enough.
fn init_model_from_segments(
    set: &mut ModelSet,
    m: usize,
    segs: &[(usize, usize, usize)],
    examples: &[Example<'_>],
    max_iter: usize,
) -> bool {
    let n = set.models[m].num_emitting();
    let min_len = set.models[m].min_duration().max(1);
    let segs: Vec<_> = segs.iter().copied().filter(|(_, s, e)| e + 1 - s >= min_len.max(n.min(e + 1 - s))).collect();
    if segs.is_empty() {
        return false;
    }
    let d = set.dim();
    // Uniform segmentation first.
    let mut assign: Vec<Vec<usize>> =
        segs.iter().map(|(_, s, e)| (0..e + 1 - s).map(|t| (t * n / (e + 1 - s)).min(n - 1)).collect()).collect();
    let mut last_score = f64::NEG_INFINITY;
    for _ in 0..max_iter {
        // Re-estimate from the assignment.
        let mut cnt = vec![0.0f64; n];
        let mut sum = vec![vec![0.0; d]; n];
        let mut sq = vec![vec![0.0; d]; n];
        let nt = n + 2;
        let mut tc = vec![0.0f64; nt * nt];
        for ((ex, s, _), a) in segs.iter().zip(&assign) {
            let obs = examples[*ex].obs;
            tc[a[0] + 1] += 1.0;
            for (t, &st) in a.iter().enumerate() {
                let x = obs.frame(s + t);
                cnt[st] += 1.0;
                for k in 0..d {
                    sum[st][k] += x[k];
                    sq[st][k] += x[k] * x[k];
                }
                let next = a.get(t + 1).map_or(n + 1, |&v| v + 1);
                tc[(st + 1) * nt + next] += 1.0;
            }
        }
        let floor = set.var_floor.clone();
        let model = &mut set.models[m];
        for j in 0..n {
            if cnt[j] < 1.0 {
                continue;
            }
            let mean: Vec<f64> = sum[j].iter().map(|v| v / cnt[j]).collect();
            let mut var: Vec<f64> = sq[j].iter().zip(&mean).map(|(q, mu)| (q / cnt[j] - mu * mu).max(0.0)).collect();
            if let Some(f) = &floor {
                var.iter_mut().zip(f).for_each(|(v, fl)| *v = v.max(*fl));
            }
            model.states[j] = Mixture::single(Gaussian::new(mean, var));
        }
        // Transitions: keep the topology (only links that exist may get counts).
        for i in 0..nt - 1 {
            let allowed: Vec<usize> = (0..nt).filter(|&j| model.trans.get(i, j) > 0.0).collect();
            let total: f64 = allowed.iter().map(|&j| tc[i * nt + j]).sum();
            if total > 0.0 {
                // A small share for every allowed link keeps them alive.
                let eps = 1e-3;
                let denom = total + eps * allowed.len() as f64;
                for &j in &allowed {
                    model.trans.set(i, j, (tc[i * nt + j] + eps) / denom);
                }
            }
        }
        // Viterbi re-alignment.
        let mut score = 0.0;
        let mut changed = false;
        for ((ex, s, e), a) in segs.iter().zip(assign.iter_mut()) {
            if let Some((path, sc)) = viterbi_model(set, m, examples[*ex].obs, *s, *e) {
                score += sc;
                if path != *a {
                    changed = true;
                    *a = path;
                }
            }
        }
        if !changed || (score - last_score).abs() < 1e-4 * score.abs().max(1.0) {
            break;
        }
        last_score = score;
    }
    true
}

/// Bootstrap from time-aligned segments (labels a person corrected): every
/// model is initialised from its own segments by segmental k-means (HInit),
/// re-estimated by Baum-Welch on them in isolation (HRest, `rest_iterations`
/// passes), then all are trained together (`embedded_iterations` passes of
/// HERest). Models without segments keep the flat start.
#[allow(clippy::too_many_arguments)]
pub fn bootstrap(
    inventory: &ClassInventory,
    topologies: &TopologyConfig,
    examples: &[Example<'_>],
    floor_fraction: f64,
    prep: &TranscriptionPrep,
    cfg: &ReestConfig,
    rest_iterations: usize,
    embedded_iterations: usize,
    control: &Control<'_>,
) -> Result<Outcome, TrainError> {
    let flat = flat_start(inventory, topologies, examples, floor_fraction)?;
    let mut set = flat.clone();
    let by_model = segments_by_model(&set, examples);
    // Models no transcription names keep the flat start without a note: they
    // are not part of this task (a few-object task among 14 classes).
    let used: std::collections::BTreeSet<String> =
        examples.iter().flat_map(|e| prep.apply(e.labels, inventory)).collect();
    let mut notes = Vec::new();
    for (m, segs) in by_model.iter().enumerate() {
        if control.cancelled() {
            return Ok(Outcome::Cancelled(flat, TrainReport::default()));
        }
        if !init_model_from_segments(&mut set, m, segs, examples, 20) && used.contains(&set.models[m].name) {
            notes.push(format!(
                "model {} has no segment long enough for its {} emitting states: it keeps the flat start",
                set.models[m].name,
                set.models[m].num_emitting()
            ));
        }
    }
    // HRest: Baum-Welch on the isolated segments of each model.
    let units: Vec<(usize, usize, usize, usize)> =
        by_model.iter().enumerate().flat_map(|(m, v)| v.iter().map(move |&(e, s, t)| (m, e, s, t))).collect();
    let slices: Vec<ObsMatrix> = units.iter().map(|&(_, e, s, t)| examples[e].obs.slice(s, t)).collect();
    for _ in 0..rest_iterations {
        if control.cancelled() {
            return Ok(Outcome::Cancelled(flat, TrainReport::default()));
        }
        let (acc, _) = accumulate_all(&set, units.len(), control, &|_| {}, |i, acc| {
            accumulate(&set, &[units[i].0], &slices[i], acc, cfg.beam).err().map(|_| "too short".to_string())
        });
        if acc.utterances == 0 {
            break;
        }
        set = reestimate(&set, &acc, cfg).0;
    }
    let outcome = train_embedded(&set, examples, prep, cfg, embedded_iterations, control)?;
    Ok(match outcome {
        Outcome::Done(m, mut r) => {
            r.init = format!("bootstrap from time-aligned segments ({} segments)", units.len());
            r.notes = notes;
            Outcome::Done(m, r)
        }
        Outcome::Cancelled(_, r) => Outcome::Cancelled(flat, r),
    })
}

/// Grows every state of the named models (all when `models` is empty) to
/// `target` components by repeatedly splitting the heaviest one (HHEd `MU`):
/// the copy and the original get half the weight and means moved by ±0.2
/// standard deviations.
pub fn split_mixtures(set: &ModelSet, target: usize, models: &[String]) -> ModelSet {
    let mut out = set.clone();
    for model in &mut out.models {
        if !models.is_empty() && !models.contains(&model.name) {
            continue;
        }
        for st in &mut model.states {
            while st.len() < target {
                let (c, _) = st
                    .weights
                    .iter()
                    .enumerate()
                    .fold((0, f64::MIN), |best, (i, &w)| if w > best.1 { (i, w) } else { best });
                let g = st.components[c].clone();
                let sd: Vec<f64> = g.var().iter().map(|v| v.sqrt()).collect();
                let up: Vec<f64> = g.mean().iter().zip(&sd).map(|(m, s)| m + 0.2 * s).collect();
                let down: Vec<f64> = g.mean().iter().zip(&sd).map(|(m, s)| m - 0.2 * s).collect();
                let w = st.weights[c] / 2.0;
                st.weights[c] = w;
                st.components[c] = Gaussian::new(up, g.var().to_vec());
                st.weights.push(w);
                st.components.push(Gaussian::new(down, g.var().to_vec()));
            }
        }
    }
    out
}

/// The minimum number of frames of a prepared transcription.
pub fn transcription_min_duration(set: &ModelSet, labels: &[String]) -> Option<usize> {
    let pos: Option<Vec<usize>> = labels.iter().map(|l| set.index_of(l)).collect();
    pos.map(|p| min_duration(set, &p))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{ClassDef, Topology};

    fn inv1() -> ClassInventory {
        ClassInventory {
            classes: vec![ClassDef { name: "A".into(), role: ClassRole::Grasp, description: String::new() }],
        }
    }

    /// A single-state model on data it must explain alone: occupancy is one per
    /// frame, so the update is the sample mean, the sample variance, and a
    /// self-loop of (T-1)/T (HTK's composite ends with one exit per utterance).
    #[test]
    fn reestimation_of_a_single_state_model_worked_by_hand() {
        let topo = TopologyConfig {
            overrides: [("A".to_string(), Topology::LeftToRight { states: 1, skip: false })].into(),
            ..TopologyConfig::with_states(1)
        };
        let data = ObsMatrix::from_flat(1, vec![1.0, 2.0, 4.0, 5.0]).unwrap();
        let labels = vec!["A".to_string()];
        let ex = [Example { id: "x", obs: &data, labels: &labels, segments: None }];
        let set = flat_start(&inv1(), &topo, &ex, 0.0).unwrap();
        // Flat start: mean 3, variance (4 + 1 + 1 + 4) / 4 = 2.5.
        assert!((set.models[0].states[0].components[0].mean()[0] - 3.0).abs() < 1e-12);
        assert!((set.models[0].states[0].components[0].var()[0] - 2.5).abs() < 1e-12);
        let prep = TranscriptionPrep::none();
        let out = train_embedded(&set, &ex, &prep, &ReestConfig::default(), 1, &Control::default()).unwrap();
        let m = &out.models().models[0];
        assert!((m.states[0].components[0].mean()[0] - 3.0).abs() < 1e-12);
        assert!((m.states[0].components[0].var()[0] - 2.5).abs() < 1e-12);
        assert!((m.trans.get(1, 1) - 0.75).abs() < 1e-12);
        assert!((m.trans.get(1, 2) - 0.25).abs() < 1e-12);
        assert_eq!(m.trans.get(0, 1), 1.0);
    }

    /// Two single-state models in sequence over data that is split 2 + 2 by the
    /// only likely alignment: each model's mean and variance come from its own
    /// two frames.
    #[test]
    fn two_model_reestimation_worked_by_hand() {
        let inv = ClassInventory {
            classes: vec![
                ClassDef { name: "A".into(), role: ClassRole::Grasp, description: String::new() },
                ClassDef { name: "B".into(), role: ClassRole::Release, description: String::new() },
            ],
        };
        let topo = TopologyConfig::with_states(1);
        // With the transition structure fixed (one frame each is the minimum),
        // far-apart data makes the alignment certain.
        let data = ObsMatrix::from_flat(1, vec![0.0, 2.0, 100.0, 104.0]).unwrap();
        let labels = vec!["A".to_string(), "B".to_string()];
        let ex = [Example { id: "x", obs: &data, labels: &labels, segments: None }];
        let mut set = flat_start(&inv, &topo, &ex, 0.0).unwrap();
        set.models[0].states[0] = Mixture::single(Gaussian::new(vec![1.0], vec![1.0]));
        set.models[1].states[0] = Mixture::single(Gaussian::new(vec![102.0], vec![4.0]));
        let prep = TranscriptionPrep::none();
        let out = train_embedded(&set, &ex, &prep, &ReestConfig::default(), 1, &Control::default()).unwrap();
        let ms = out.models();
        assert!((ms.models[0].states[0].components[0].mean()[0] - 1.0).abs() < 1e-9);
        assert!((ms.models[0].states[0].components[0].var()[0] - 1.0).abs() < 1e-9);
        assert!((ms.models[1].states[0].components[0].mean()[0] - 102.0).abs() < 1e-9);
        assert!((ms.models[1].states[0].components[0].var()[0] - 4.0).abs() < 1e-9);
        // Two frames each, one exit each: self-loop 1/2, exit 1/2.
        assert!((ms.models[0].trans.get(1, 1) - 0.5).abs() < 1e-9);
        assert!((ms.models[1].trans.get(1, 2) - 0.5).abs() < 1e-9);
    }

    #[test]
    fn transcription_prep_inserts_garbage_and_silence() {
        let inv = ClassInventory::kamakura();
        let l: Vec<String> = ["PoS", "RLS", "Tip", "RLS"].iter().map(|s| s.to_string()).collect();
        let p = TranscriptionPrep::default().apply(&l, &inv);
        assert_eq!(p, ["SIL", "PoS", "RLS", "GARBAGE", "Tip", "RLS", "SIL"]);
        // Reach and hold (no release): nothing after the last grasp, which
        // is held until the recording stops; a written end silence stays.
        let all = TranscriptionPrep { garbage_at_ends: true, ..TranscriptionPrep::default() };
        let hold: Vec<String> = ["PoS", "Tip"].iter().map(|s| s.to_string()).collect();
        assert_eq!(all.apply(&hold, &inv), ["SIL", "GARBAGE", "PoS", "GARBAGE", "Tip"]);
        let rest: Vec<String> = ["PoS", "SIL"].iter().map(|s| s.to_string()).collect();
        assert_eq!(all.apply(&rest, &inv), ["SIL", "GARBAGE", "PoS", "GARBAGE", "SIL"]);
    }

    #[test]
    fn update_flags_parse() {
        assert_eq!(UpdateFlags::parse("tmvw"), Some(UpdateFlags::default()));
        assert_eq!(UpdateFlags::parse("mv").map(|f| f.transitions), Some(false));
        assert_eq!(UpdateFlags::parse("x"), None);
    }

    /// The largest distance between two states' means of a model.
    fn state_spread(m: &crate::model::Hmm) -> f64 {
        let mut best = 0.0f64;
        for a in &m.states {
            for b in &m.states {
                let d: f64 = a.components[0]
                    .mean()
                    .iter()
                    .zip(b.components[0].mean())
                    .map(|(x, y)| (x - y) * (x - y))
                    .sum::<f64>()
                    .sqrt();
                best = best.max(d);
            }
        }
        best
    }

    /// Issue 17 item 7: from HCompV's flat start the ergodic GARBAGE states
    /// stay identical through Baum-Welch; split after four passes they
    /// differ, and the training data's likelihood ends higher.
    #[test]
    fn ergodic_states_break_symmetry_and_gain_likelihood() {
        use crate::model::sample::SyntheticTask;
        use rand::SeedableRng;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let inv = ClassInventory::kamakura();
        let task = SyntheticTask::new(&inv, 4, 3, 0.8, 1.5, 16, &mut rng);
        let ex: Vec<Example<'_>> = task
            .demos
            .iter()
            .map(|(obs, segs, words)| Example { id: "d", obs, labels: words, segments: Some(segs) })
            .collect();
        let topo = TopologyConfig::with_states(3);
        let garbage = inv.first_with_role(ClassRole::Garbage).unwrap();
        let prep = TranscriptionPrep::default();
        let run = |ergodic: SymmetryBreak| {
            let flat = FlatStartConfig { floor_fraction: 0.01, ergodic };
            train_flat_start(&inv, &topo, &ex, &prep, &flat, &ReestConfig::default(), 8, &Control::default()).unwrap()
        };
        let same = run(SymmetryBreak::Never);
        let split = run(SymmetryBreak::default());
        let start = flat_start(&inv, &topo, &ex, 0.01).unwrap();
        assert!(is_ergodic(start.get(garbage).unwrap()) && !is_ergodic(start.get("PoS").unwrap()));
        // Never is plain HCompV + HERest.
        let plain = train_embedded(&start, &ex, &prep, &ReestConfig::default(), 8, &Control::default()).unwrap();
        assert_eq!(same.models(), plain.models());
        assert_eq!(state_spread(same.models().get(garbage).unwrap()), 0.0, "HCompV's start stays symmetric");
        assert!(state_spread(split.models().get(garbage).unwrap()) > 0.1, "split: states differ");
        let ll = |o: &Outcome| o.report().iterations.last().map(|r| r.log_likelihood).unwrap();
        assert_eq!(split.report().iterations.len(), 8);
        assert_eq!(split.report().iterations[7].iteration, 8);
        assert!(split.report().notes.iter().any(|n| n.contains("k-means")), "{:?}", split.report().notes);
        assert!(ll(&split) > ll(&same), "split {} vs symmetric {}", ll(&split), ll(&same));
        // Moving the states apart is seeded, and works too.
        let p1 = run(SymmetryBreak::Perturb { after_passes: 2, fraction: 0.3, seed: 4 });
        let p2 = run(SymmetryBreak::Perturb { after_passes: 2, fraction: 0.3, seed: 4 });
        assert_eq!(p1.models(), p2.models());
        assert!(state_spread(p1.models().get(garbage).unwrap()) > 0.1);
        assert!(ll(&p1) > ll(&same), "perturbed {} vs symmetric {}", ll(&p1), ll(&same));
    }

    #[test]
    fn splitting_doubles_components_and_keeps_weight() {
        let set = ModelSet::uniform(&inv1(), &TopologyConfig::with_states(2), &Gaussian::new(vec![0.0], vec![4.0]));
        let s = split_mixtures(&set, 3, &[]);
        let st = &s.models[0].states[0];
        assert_eq!(st.len(), 3);
        assert!((st.weights.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        assert!((st.components[1].mean()[0] + 0.4).abs() < 1e-12);
    }
}
