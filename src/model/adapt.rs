//! Adapting a trained model set to a new user: MAP (HTKBook 9.3) and MLLR
//! mean transforms with a regression-class tree (HTKBook 9.1), as HERest does
//! with `-u p` (MAP, with `m`, `v`, `w` choosing what) and `-u a` with
//! `HADAPT:TRANSKIND = MLLRMEAN` (MLLR).
//!
//! The statistics are HERest's: forward-backward of every adaptation example
//! through the composite model of its (prepared) transcription, by the same
//! code that trains ([`super::train`]). An optional weight per frame lets an
//! unsupervised caller keep low-confidence segments out of the statistics
//! without cutting the demonstration (HTK has no such weight).
//!
//! - **MAP** (HMap.c): `μ = (τ μ_prior + Σ γ x) / (τ + Σ γ)`; variances
//!   `σ² = (τ σ²_prior + Σ γ (x - μ)²) / (τ + Σ γ)`; mixture weights with
//!   HTK's Dirichlet prior `ν_m = τ D w_m`. HTK's default `HMAP:MAPTAU` is 20.
//! - **MLLR** (HAdapt.c, MLLRMEAN): every adapted mean is `W ξ` with
//!   `ξ = [1, μ]` (`[0, μ]` without bias, HADAPT:USEBIAS) and `W = [b A]`,
//!   full or block-diagonal (HADAPT:BLOCKSIZE). With diagonal covariances each
//!   row has the closed form `w_i = G_i⁻¹ k_i`,
//!   `G_i = Σ_m (1/σ²_mi) Σ_t γ_m(t) ξ_m ξ_mᵀ`,
//!   `k_i = Σ_m (1/σ²_mi) Σ_t γ_m(t) o_i(t) ξ_m`. Transforms are tied by a
//!   regression-class tree built by centroid splitting of the Gaussians'
//!   means (HHEd `RC`): each Gaussian uses the transform of the deepest node
//!   above it whose occupancy reaches the threshold (HADAPT:SPLITTHRESH,
//!   default 1000), estimated from the statistics of every Gaussian below that
//!   node; one class is HTK's global transform.
//! - **Both**: MLLR first, then MAP with the MLLR-adapted models as the prior
//!   (HERest run with an input transform and MAP).

use super::forward_backward::Accumulators;
use super::gaussian::Gaussian;
use super::hmm::ModelSet;
use super::train::{
    accumulate_examples, check_examples, positions_of, Control, Example, Skipped, TrainError, TranscriptionPrep,
};
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Which adaptation to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// MAP only (HERest `-u p`, HTKBook 9.3).
    Map,
    /// MLLR mean transforms only (HERest `-u a`, HTKBook 9.1).
    Mllr,
    /// MLLR, then MAP with the MLLR-adapted models as the prior.
    Both,
}

/// MAP settings (HTK's HMAP configuration).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MapConfig {
    /// The prior weight τ, in frames (HMAP:MAPTAU; HTK's default 20).
    pub tau: f64,
    /// Update means (HERest `-u pm`).
    pub means: bool,
    /// Update variances (`-u pv`).
    pub variances: bool,
    /// Update mixture weights (`-u pw`).
    pub weights: bool,
    /// Passes of re-alignment and update, each from the same prior (HTK runs
    /// one per HERest call).
    pub passes: usize,
}

impl Default for MapConfig {
    /// τ = 20, means only, one pass.
    fn default() -> Self {
        Self { tau: 20.0, means: true, variances: false, weights: false, passes: 1 }
    }
}

/// MLLR mean-transform settings (HTK's HADAPT configuration).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MllrConfig {
    /// Terminal nodes of the regression-class tree (HHEd `RC N`); 1 is a
    /// global transform.
    pub classes: usize,
    /// The occupancy a tree node needs for a transform of its own
    /// (HADAPT:SPLITTHRESH; HTK's default 1000 frames).
    pub min_occupancy: f64,
    /// Sizes of the diagonal blocks of `A`, summing to the feature dimension
    /// (HADAPT:BLOCKSIZE); `None` is a full matrix.
    pub blocks: Option<Vec<usize>>,
    /// Estimate the bias `b` (HADAPT:USEBIAS; HTK's default true).
    pub bias: bool,
    /// Estimate the bias only, `A` held at the identity: one offset per
    /// feature shared by every Gaussian of a class. The thesis (6.3) names a
    /// user's hand shape as "a constant bias in the input features"; this is
    /// that model, with `d` parameters per transform instead of `d (d + 1)`,
    /// so a few hundred frames determine it and every model moves together
    /// (which keeps models seen in the adaptation data from outscoring the
    /// ones not seen). Needs `bias`.
    #[serde(default)]
    pub bias_only: bool,
    /// With `bias_only`: a prior weight in frames pulling the offset toward
    /// zero, the MAP estimate under a zero-mean prior worth that many frames
    /// of the node's average precision: the offset found from `N` frames of
    /// occupancy is scaled by `N / (N + bias_prior)`. 0: the ML offset.
    #[serde(default)]
    pub bias_prior: f64,
    /// Per feature: whether the transforms change it; the others keep the
    /// identity's row (`None`: all). A sensor offset moves joint angles but
    /// cancels in their deltas, and glued pads have none.
    #[serde(default)]
    pub dims: Option<Vec<bool>>,
    /// Passes of re-alignment and re-estimation. Every pass estimates the
    /// transforms from the original means, aligning with the models the
    /// previous pass adapted.
    pub passes: usize,
}

impl Default for MllrConfig {
    /// A tree of up to 8 classes, HTK's threshold of 1000, full matrices
    /// with bias, one pass. With little data the tree falls back to a global
    /// transform by itself.
    fn default() -> Self {
        Self {
            classes: 8,
            min_occupancy: 1000.0,
            blocks: None,
            bias: true,
            bias_only: false,
            bias_prior: 0.0,
            dims: None,
            passes: 1,
        }
    }
}

/// Adaptation settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AdaptConfig {
    /// MAP, MLLR or both.
    pub method: Method,
    /// MAP settings (used by `Map` and `Both`).
    pub map: MapConfig,
    /// MLLR settings (used by `Mllr` and `Both`).
    pub mllr: MllrConfig,
    /// Forward-backward pruning beam (HERest `-t`); `None` computes everything.
    #[serde(default)]
    pub beam: Option<f64>,
}

impl Default for AdaptConfig {
    /// MLLR then MAP, with the defaults of each.
    fn default() -> Self {
        Self { method: Method::Both, map: MapConfig::default(), mllr: MllrConfig::default(), beam: None }
    }
}

/// One adaptation demonstration, with an optional weight per frame.
#[derive(Debug, Clone, Copy)]
pub struct AdaptExample<'a> {
    /// The features and transcription (its `segments` are not used).
    pub example: Example<'a>,
    /// One weight in `[0, ∞)` per frame multiplying that frame's statistics;
    /// 0 leaves a frame out (a mask), `None` weights every frame 1.
    pub frame_weights: Option<&'a [f64]>,
}

impl<'a> From<Example<'a>> for AdaptExample<'a> {
    fn from(example: Example<'a>) -> Self {
        Self { example, frame_weights: None }
    }
}

/// Adaptation that cannot be done, with what to do about it.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum AdaptError {
    /// No demonstration, or none with a frame.
    #[error("no adaptation data: give at least one demonstration of the user with frames")]
    NoData,
    /// Features of another dimension than the models'.
    #[error("adaptation example {id} has {got} features per frame but the models have {want} (were the models trained on other features?)")]
    Dimension {
        /// The example.
        id: String,
        /// Its dimension.
        got: usize,
        /// The models' dimension.
        want: usize,
    },
    /// A NaN or infinite feature value.
    #[error("adaptation example {id}: feature {dim} of frame {frame} is not a finite number")]
    NonFinite {
        /// The example.
        id: String,
        /// The frame.
        frame: usize,
        /// The feature index.
        dim: usize,
    },
    /// A transcription names a model the set lacks.
    #[error("adaptation example {id}: label {label:?} has no model in the set")]
    UnknownLabel {
        /// The example.
        id: String,
        /// The label.
        label: String,
    },
    /// Frame weights that do not fit the example.
    #[error("adaptation example {id}: {got} frame weights for {frames} frames (one finite, non-negative weight per frame is needed)")]
    FrameWeights {
        /// The example.
        id: String,
        /// Weights given.
        got: usize,
        /// Frames in the example.
        frames: usize,
    },
    /// No example could be aligned with its transcription.
    #[error("none of the {0} adaptation examples could be aligned with its transcription (shorter than the transcription's minimum duration?)")]
    NothingUsable(usize),
    /// The frame weights leave no occupancy at all.
    #[error("the frame weights exclude every frame of the adaptation data: nothing to adapt from")]
    NoOccupancy,
    /// Even the global MLLR transform lacks data.
    #[error("the adaptation data give an occupancy of {occupancy:.1} frames, below the {needed} needed for a global MLLR transform (add demonstrations, lower the threshold, or use MAP)")]
    TooLittleOccupancy {
        /// The occupancy of the whole set.
        occupancy: f64,
        /// The threshold.
        needed: f64,
    },
    /// Settings that make no sense.
    #[error("invalid adaptation settings: {0}")]
    Config(String),
    /// The model set itself is unusable.
    #[error("invalid model set: {0}")]
    Models(String),
}

impl From<TrainError> for AdaptError {
    fn from(e: TrainError) -> Self {
        match e {
            TrainError::NoExamples => AdaptError::NoData,
            TrainError::NothingUsable(n) => AdaptError::NothingUsable(n),
            TrainError::UnknownLabel { id, label } => AdaptError::UnknownLabel { id, label },
            TrainError::Dimension { id, got, want } => AdaptError::Dimension { id, got, want },
            TrainError::NonFinite { id, frame, dim } => AdaptError::NonFinite { id, frame, dim },
        }
    }
}

/// One Gaussian of a model set: model index, emitting state (0-based) and
/// mixture component.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct GaussianId {
    /// Index of the model in the set.
    pub model: usize,
    /// Emitting state, from 0 (HTK state `state + 2`).
    pub state: usize,
    /// Mixture component.
    pub component: usize,
}

/// Every Gaussian of the set, model by model, state by state.
pub fn gaussian_ids(set: &ModelSet) -> Vec<GaussianId> {
    let mut out = Vec::new();
    for (model, m) in set.models.iter().enumerate() {
        for (state, st) in m.states.iter().enumerate() {
            for component in 0..st.len() {
                out.push(GaussianId { model, state, component });
            }
        }
    }
    out
}

fn gaussian<'s>(set: &'s ModelSet, g: &GaussianId) -> &'s Gaussian {
    &set.models[g.model].states[g.state].components[g.component]
}

/// One node of a regression-class tree.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TreeNode {
    /// The parent node (`None` for the root).
    pub parent: Option<usize>,
    /// The two children, or none for a terminal node (a regression class).
    pub children: Vec<usize>,
    /// The Gaussians below this node.
    pub gaussians: Vec<GaussianId>,
}

/// A regression-class tree over the Gaussians of a model set (HHEd `RC`):
/// node 0 is the root holding every Gaussian; terminal nodes are the
/// regression classes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RegressionTree {
    /// The nodes; node 0 is the root, children follow their parents.
    pub nodes: Vec<TreeNode>,
}

impl RegressionTree {
    /// A tree of one node: the global transform.
    pub fn global(set: &ModelSet) -> Self {
        Self { nodes: vec![TreeNode { parent: None, children: Vec::new(), gaussians: gaussian_ids(set) }] }
    }

    /// Builds a tree with up to `classes` terminal nodes by HTK's centroid
    /// splitting (HHEd `RC`): the terminal node with the most Gaussians is
    /// split in two, the children's centres starting at the node's centroid
    /// moved by ±0.2 standard deviations of its means, each Gaussian going
    /// to the nearer centre and the centres re-computed until no Gaussian
    /// moves. Distances are Euclidean in units of the set's average standard
    /// deviation per feature (HTK uses plain Euclidean distance; scaling
    /// keeps features of different units comparable). Nodes whose Gaussians
    /// cannot be told apart are not split.
    pub fn build(set: &ModelSet, classes: usize) -> Self {
        let ids = gaussian_ids(set);
        let d = set.dim();
        let mut avg_var = vec![0.0; d];
        for g in &ids {
            avg_var.iter_mut().zip(gaussian(set, g).var()).for_each(|(a, v)| *a += v / ids.len() as f64);
        }
        let scale: Vec<f64> = avg_var.iter().map(|v| if *v > 0.0 { 1.0 / v.sqrt() } else { 1.0 }).collect();
        let pts: Vec<Vec<f64>> =
            ids.iter().map(|g| gaussian(set, g).mean().iter().zip(&scale).map(|(m, s)| m * s).collect()).collect();
        // Members by index into `ids`.
        let mut members: Vec<Vec<usize>> = vec![(0..ids.len()).collect()];
        let mut nodes = vec![TreeNode { parent: None, children: Vec::new(), gaussians: ids.clone() }];
        let mut unsplittable = vec![false];
        while nodes.iter().filter(|n| n.children.is_empty()).count() < classes.max(1) {
            let pick = (0..nodes.len())
                .filter(|&i| nodes[i].children.is_empty() && !unsplittable[i])
                .max_by(|&a, &b| members[a].len().cmp(&members[b].len()).then(b.cmp(&a)));
            let Some(p) = pick else { break };
            match centroid_split(&members[p], &pts) {
                Some((left, right)) => {
                    for half in [left, right] {
                        let id = nodes.len();
                        nodes.push(TreeNode {
                            parent: Some(p),
                            children: Vec::new(),
                            gaussians: half.iter().map(|&i| ids[i]).collect(),
                        });
                        members.push(half);
                        unsplittable.push(false);
                        nodes[p].children.push(id);
                    }
                }
                None => unsplittable[p] = true,
            }
        }
        Self { nodes }
    }

    /// The terminal nodes (regression classes), in node order.
    pub fn leaves(&self) -> Vec<usize> {
        (0..self.nodes.len()).filter(|&i| self.nodes[i].children.is_empty()).collect()
    }
}

/// Splits `members` (indices into `pts`) in two by centroid splitting, or
/// `None` when they cannot be separated.
fn centroid_split(members: &[usize], pts: &[Vec<f64>]) -> Option<(Vec<usize>, Vec<usize>)> {
    if members.len() < 2 {
        return None;
    }
    let d = pts[members[0]].len();
    let n = members.len() as f64;
    let mut mean = vec![0.0; d];
    for &i in members {
        mean.iter_mut().zip(&pts[i]).for_each(|(m, x)| *m += x / n);
    }
    let mut sd = vec![0.0; d];
    for &i in members {
        sd.iter_mut().zip(&pts[i]).zip(&mean).for_each(|((s, x), m)| *s += (x - m) * (x - m) / n);
    }
    sd.iter_mut().for_each(|s| *s = s.sqrt());
    if sd.iter().all(|s| *s <= 1e-12) {
        return None;
    }
    let mut c = [
        mean.iter().zip(&sd).map(|(m, s)| m + 0.2 * s).collect::<Vec<f64>>(),
        mean.iter().zip(&sd).map(|(m, s)| m - 0.2 * s).collect::<Vec<f64>>(),
    ];
    let dist2 = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>();
    let mut side = vec![2u8; members.len()];
    for _ in 0..100 {
        let mut changed = false;
        for (k, &i) in members.iter().enumerate() {
            let s = u8::from(dist2(&pts[i], &c[1]) < dist2(&pts[i], &c[0]));
            if side[k] != s {
                side[k] = s;
                changed = true;
            }
        }
        if !changed {
            break;
        }
        for (h, centre) in c.iter_mut().enumerate() {
            let mine: Vec<usize> =
                members.iter().zip(&side).filter(|(_, s)| **s as usize == h).map(|(i, _)| *i).collect();
            if !mine.is_empty() {
                let m = mine.len() as f64;
                *centre = vec![0.0; d];
                for i in mine {
                    centre.iter_mut().zip(&pts[i]).for_each(|(cc, x)| *cc += x / m);
                }
            }
        }
    }
    let left: Vec<usize> = members.iter().zip(&side).filter(|(_, s)| **s == 0).map(|(i, _)| *i).collect();
    let right: Vec<usize> = members.iter().zip(&side).filter(|(_, s)| **s == 1).map(|(i, _)| *i).collect();
    (!left.is_empty() && !right.is_empty()).then_some((left, right))
}

/// One MLLR mean transform `μ̂ = W ξ`, `W = [b A]` (`d x (d + 1)`), as in an
/// HTK `<LINXFORM>` with its bias (`<XFORMBIAS>`) as column 0.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MllrTransform {
    /// `[b A]`, `d` rows and `d + 1` columns.
    pub w: DMatrix<f64>,
}

impl MllrTransform {
    /// The transform that changes nothing (`b = 0`, `A = I`).
    pub fn identity(d: usize) -> Self {
        let mut w = DMatrix::zeros(d, d + 1);
        for i in 0..d {
            w[(i, i + 1)] = 1.0;
        }
        Self { w }
    }

    /// The feature dimension.
    pub fn dim(&self) -> usize {
        self.w.nrows()
    }

    /// The bias `b`.
    pub fn bias(&self) -> Vec<f64> {
        self.w.column(0).iter().copied().collect()
    }

    /// The matrix `A`.
    pub fn matrix(&self) -> DMatrix<f64> {
        self.w.columns(1, self.dim()).into_owned()
    }

    /// `A μ + b`.
    pub fn apply(&self, mean: &[f64]) -> Vec<f64> {
        let d = self.dim();
        (0..d).map(|i| self.w[(i, 0)] + (0..d).map(|j| self.w[(i, j + 1)] * mean[j]).sum::<f64>()).collect()
    }
}

/// A transform estimated at one node of the tree.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NodeTransform {
    /// The tree node.
    pub node: usize,
    /// The transform.
    pub transform: MllrTransform,
}

/// A set of MLLR transforms tied by a regression tree: what HERest writes as
/// a speaker's transform file. Apply it with [`apply_mllr`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MllrTransforms {
    /// The tree the transforms are tied by.
    pub tree: RegressionTree,
    /// The transforms, one per node that has one.
    pub transforms: Vec<NodeTransform>,
    /// Per terminal node (in [`RegressionTree::leaves`] order): the index
    /// into `transforms` that adapts its Gaussians.
    pub class_transform: Vec<usize>,
}

/// How one regression class was adapted.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClassUse {
    /// The terminal node.
    pub class: usize,
    /// Its Gaussians.
    pub gaussians: usize,
    /// Its occupancy in the adaptation data (frames, weighted).
    pub occupancy: f64,
    /// The node whose transform adapts it.
    pub transform_node: usize,
    /// True when that is an ancestor because the class had too little data.
    pub fell_back: bool,
}

/// One estimated transform.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TransformUse {
    /// The tree node.
    pub node: usize,
    /// The node's occupancy (frames, weighted): the data it was estimated from.
    pub occupancy: f64,
    /// Gaussians below the node (its statistics).
    pub gaussians: usize,
    /// Gaussians it adapts (those of classes falling back to it included).
    pub adapts: usize,
}

/// What MLLR estimated.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MllrReport {
    /// The occupancy a node needed for a transform of its own.
    pub threshold: f64,
    /// The occupancy of the whole set.
    pub occupancy: f64,
    /// The transforms estimated (of the last pass).
    pub transforms: Vec<TransformUse>,
    /// Every regression class and the transform it got.
    pub classes: Vec<ClassUse>,
}

/// What MAP did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MapReport {
    /// The prior weight.
    pub tau: f64,
    /// Gaussians with occupancy, hence updated (of the last pass).
    pub gaussians_updated: usize,
    /// Variance elements raised to the set's floor.
    pub variances_floored: usize,
}

/// The report of an adaptation run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AdaptReport {
    /// The method run.
    pub method: Method,
    /// Total log-likelihood of the adaptation data under the given models.
    pub log_likelihood_before: f64,
    /// The same under the adapted models.
    pub log_likelihood_after: f64,
    /// Frames of the examples used.
    pub frames: usize,
    /// Examples used.
    pub examples: usize,
    /// Total occupancy of the statistics (the weighted frame count).
    pub occupancy: f64,
    /// Examples left out and why.
    pub skipped: Vec<Skipped>,
    /// MLLR's transforms and classes, when MLLR ran.
    pub mllr: Option<MllrReport>,
    /// MAP's updates, when MAP ran.
    pub map: Option<MapReport>,
    /// Gaussians whose mean, variance or weight the adaptation changed.
    pub gaussians_changed: usize,
    /// Gaussians in the set.
    pub gaussians: usize,
}

/// The result of [`adapt`].
#[derive(Debug, Clone, PartialEq)]
pub struct Adapted {
    /// The adapted model set.
    pub models: ModelSet,
    /// What was done.
    pub report: AdaptReport,
    /// The MLLR transforms (of the original models), when MLLR ran.
    pub mllr: Option<MllrTransforms>,
}

/// Adapts `set` to the user of `data` (HERest with MAP and/or MLLR; see the
/// module documentation). Transcriptions are prepared with `prep`, as for
/// training. Nothing is changed on error.
pub fn adapt(
    set: &ModelSet,
    data: &[AdaptExample<'_>],
    prep: &TranscriptionPrep,
    cfg: &AdaptConfig,
) -> Result<Adapted, AdaptError> {
    set.validate().map_err(AdaptError::Models)?;
    check_config(set, cfg)?;
    let examples: Vec<Example<'_>> = data.iter().map(|a| a.example).collect();
    if examples.iter().all(|e| e.obs.is_empty()) {
        return Err(AdaptError::NoData);
    }
    check_examples(&examples, Some(set.dim()))?;
    for a in data {
        if let Some(w) = a.frame_weights {
            if w.len() != a.example.obs.len() || w.iter().any(|v| !(v.is_finite() && *v >= 0.0)) {
                return Err(AdaptError::FrameWeights {
                    id: a.example.id.to_string(),
                    got: w.len(),
                    frames: a.example.obs.len(),
                });
            }
        }
    }
    let positions: Vec<Vec<usize>> = examples
        .iter()
        .map(|e| positions_of(set, e, &prep.apply(e.labels, &set.inventory)))
        .collect::<Result<_, _>>()?;
    let weights: Vec<Option<&[f64]>> = data.iter().map(|a| a.frame_weights).collect();
    let stats = |models: &ModelSet| -> Result<(Accumulators, Vec<Skipped>), AdaptError> {
        let (acc, skipped) =
            accumulate_examples(models, &examples, &positions, &weights, cfg.beam, &Control::default(), &|_| {});
        if acc.utterances == 0 {
            return Err(AdaptError::NothingUsable(examples.len()));
        }
        Ok((acc, skipped))
    };
    let (acc0, skipped) = stats(set)?;
    let occupancy = total_occupancy(&acc0);
    if occupancy <= 0.0 {
        return Err(AdaptError::NoOccupancy);
    }
    let mut cur = set.clone();
    let mut first = Some(acc0.clone());
    let (mut mllr, mut mllr_report, mut map_report) = (None, None, None);
    if matches!(cfg.method, Method::Mllr | Method::Both) {
        let tree = if cfg.mllr.classes <= 1 {
            RegressionTree::global(set)
        } else {
            RegressionTree::build(set, cfg.mllr.classes)
        };
        for _ in 0..cfg.mllr.passes.max(1) {
            let acc = match first.take() {
                Some(a) => a,
                None => stats(&cur)?.0,
            };
            let (xf, rep) = estimate_mllr(set, &cur, &acc, &tree, &cfg.mllr)?;
            cur = apply_mllr(set, &xf)?;
            mllr = Some(xf);
            mllr_report = Some(rep);
        }
    }
    if matches!(cfg.method, Method::Map | Method::Both) {
        let prior = cur.clone();
        for _ in 0..cfg.map.passes.max(1) {
            let acc = match first.take() {
                Some(a) => a,
                None => stats(&cur)?.0,
            };
            let (next, rep) = map_update(&prior, &cur, &acc, &cfg.map);
            cur = next;
            map_report = Some(rep);
        }
    }
    let (after, _) = stats(&cur)?;
    let ids = gaussian_ids(set);
    let gaussians_changed = ids
        .iter()
        .filter(|g| {
            gaussian(set, g) != gaussian(&cur, g)
                || set.models[g.model].states[g.state].weights[g.component]
                    != cur.models[g.model].states[g.state].weights[g.component]
        })
        .count();
    let report = AdaptReport {
        method: cfg.method,
        log_likelihood_before: acc0.log_prob,
        log_likelihood_after: after.log_prob,
        frames: acc0.frames,
        examples: acc0.utterances,
        occupancy,
        skipped,
        mllr: mllr_report,
        map: map_report,
        gaussians_changed,
        gaussians: ids.len(),
    };
    Ok(Adapted { models: cur, report, mllr })
}

fn check_config(set: &ModelSet, cfg: &AdaptConfig) -> Result<(), AdaptError> {
    let bad = |s: String| Err(AdaptError::Config(s));
    if matches!(cfg.method, Method::Map | Method::Both) && !(cfg.map.tau.is_finite() && cfg.map.tau >= 0.0) {
        return bad(format!("MAP prior weight tau must be a finite number >= 0, not {}", cfg.map.tau));
    }
    if matches!(cfg.method, Method::Mllr | Method::Both) {
        if !(cfg.mllr.min_occupancy.is_finite() && cfg.mllr.min_occupancy >= 0.0) {
            return bad(format!("MLLR occupancy threshold must be >= 0, not {}", cfg.mllr.min_occupancy));
        }
        if !(cfg.mllr.bias_prior.is_finite() && cfg.mllr.bias_prior >= 0.0) {
            return bad(format!(
                "the MLLR bias prior must be a finite number of frames >= 0, not {}",
                cfg.mllr.bias_prior
            ));
        }
        if cfg.mllr.bias_only && !cfg.mllr.bias {
            return bad("an MLLR transform of the bias only needs the bias estimated (bias: true)".to_string());
        }
        if let Some(m) = &cfg.mllr.dims {
            if m.len() != set.dim() {
                return bad(format!("MLLR names {} features to adapt, the models have {}", m.len(), set.dim()));
            }
        }
        if let Some(b) = &cfg.mllr.blocks {
            if b.contains(&0) || b.iter().sum::<usize>() != set.dim() {
                return bad(format!(
                    "MLLR block sizes {b:?} must be positive and sum to the feature dimension {}",
                    set.dim()
                ));
            }
        }
    }
    Ok(())
}

fn total_occupancy(acc: &Accumulators) -> f64 {
    acc.models.iter().flat_map(|m| m.states.iter()).map(|s| s.occ).sum()
}

/// Per Gaussian: occupancy and `Σ γ x`, from statistics gathered with the
/// means of `current` (the accumulators hold `Σ γ (x - μ_current)`).
fn first_order(current: &ModelSet, acc: &Accumulators, ids: &[GaussianId]) -> Vec<(f64, Vec<f64>)> {
    ids.iter()
        .map(|g| {
            let sa = &acc.models[g.model].states[g.state];
            let occ = sa.comp_occ[g.component];
            let mu = gaussian(current, g).mean();
            (occ, sa.s1[g.component].iter().zip(mu).map(|(s, m)| s + occ * m).collect())
        })
        .collect()
}

/// Estimates MLLR mean transforms of the means of `prior` (HERest `-u a`,
/// HTKBook 9.1.1) from statistics `acc` gathered by aligning with `current`
/// (the prior itself, or the models a previous pass adapted), tied by `tree`.
/// Each terminal node gets the transform of the deepest node on its way to
/// the root whose occupancy reaches `cfg.min_occupancy`; that node's
/// transform is estimated from every Gaussian below it. Rows are solved as
/// `w_i = w0_i + G_i⁺ (k_i - G_i w0_i)` with `w0` the identity and `G⁺` the
/// pseudo-inverse (HTK inverts `G_i` by SVD too): where the data do not
/// determine a direction (fewer Gaussians than the transform's columns) the
/// transform stays the identity there instead of collapsing to zero.
pub fn estimate_mllr(
    prior: &ModelSet,
    current: &ModelSet,
    acc: &Accumulators,
    tree: &RegressionTree,
    cfg: &MllrConfig,
) -> Result<(MllrTransforms, MllrReport), AdaptError> {
    let d = prior.dim();
    let ids = gaussian_ids(prior);
    let positions: std::collections::HashMap<GaussianId, usize> =
        ids.iter().enumerate().map(|(i, g)| (*g, i)).collect();
    let index = |g: &GaussianId| positions.get(g).copied();
    let stats = first_order(current, acc, &ids);
    let node_occ: Vec<f64> =
        tree.nodes.iter().map(|n| n.gaussians.iter().filter_map(index).map(|i| stats[i].0).sum()).collect();
    let root_occ = node_occ.first().copied().unwrap_or(0.0);
    if root_occ < cfg.min_occupancy || root_occ <= 0.0 {
        return Err(AdaptError::TooLittleOccupancy { occupancy: root_occ, needed: cfg.min_occupancy });
    }
    let leaves = tree.leaves();
    // The node whose transform adapts each terminal node.
    let owner: Vec<usize> = leaves
        .iter()
        .map(|&leaf| {
            let mut n = leaf;
            while node_occ[n] < cfg.min_occupancy || node_occ[n] <= 0.0 {
                match tree.nodes[n].parent {
                    Some(p) => n = p,
                    None => break,
                }
            }
            n
        })
        .collect();
    let mut used: Vec<usize> = owner.clone();
    used.sort_unstable();
    used.dedup();
    // Columns of W each row may use: the bias (if estimated) and its block.
    let blocks = cfg.blocks.clone().unwrap_or_else(|| vec![d]);
    let mut block_of = Vec::with_capacity(d);
    let mut start = 0;
    for b in &blocks {
        for _ in 0..*b {
            block_of.push((start, start + b));
        }
        start += b;
    }
    let mut transforms = Vec::new();
    let mut uses = Vec::new();
    for &node in &used {
        let members: Vec<usize> = tree.nodes[node].gaussians.iter().filter_map(index).collect();
        let mut w = MllrTransform::identity(d);
        for i in 0..d {
            if cfg.dims.as_ref().is_some_and(|m| !m[i]) {
                continue;
            }
            let (b0, b1) = block_of[i];
            let mut cols: Vec<usize> = Vec::with_capacity(b1 - b0 + 1);
            if cfg.bias {
                cols.push(0);
            }
            if !cfg.bias_only {
                cols.extend(b0 + 1..b1 + 1);
            }
            let c = cols.len();
            let mut g_mat = DMatrix::<f64>::zeros(c, c);
            let mut k = DVector::<f64>::zeros(c);
            for &gi in &members {
                let (occ, sx) = (stats[gi].0, &stats[gi].1);
                if occ <= 0.0 {
                    continue;
                }
                let gauss = gaussian(prior, &ids[gi]);
                let iv = gauss.inv_var()[i];
                let xi: Vec<f64> = cols.iter().map(|&col| if col == 0 { 1.0 } else { gauss.mean()[col - 1] }).collect();
                // The part of the mean the row does not estimate: with the
                // bias only, the identity's `μ_i` stays, so only the rest of
                // the observation is left to explain.
                let fixed = if cfg.bias_only { occ * gauss.mean()[i] } else { 0.0 };
                for a in 0..c {
                    k[a] += iv * (sx[i] - fixed) * xi[a];
                    for b in 0..c {
                        g_mat[(a, b)] += iv * occ * xi[a] * xi[b];
                    }
                }
            }
            // The identity's entries among the estimated columns (none with
            // the bias only: the identity's 1 is held fixed above).
            let w0 = DVector::from_iterator(c, cols.iter().map(|&col| if col == i + 1 { 1.0 } else { 0.0 }));
            let rhs = &k - &g_mat * &w0;
            let svd = g_mat.svd(true, true);
            let eps = svd.singular_values.max() * 1e-10;
            if let Ok(delta) = svd.solve(&rhs, eps.max(f64::MIN_POSITIVE)) {
                if delta.iter().all(|v| v.is_finite()) {
                    // The zero-mean prior of a bias-only transform (see `bias_prior`).
                    let shrink = if cfg.bias_only && cfg.bias_prior > 0.0 {
                        node_occ[node] / (node_occ[node] + cfg.bias_prior)
                    } else {
                        1.0
                    };
                    for (a, &col) in cols.iter().enumerate() {
                        w.w[(i, col)] = w0[a] + shrink * delta[a];
                    }
                }
            }
        }
        uses.push(TransformUse {
            node,
            occupancy: node_occ[node],
            gaussians: members.len(),
            adapts: leaves
                .iter()
                .zip(&owner)
                .filter(|(_, o)| **o == node)
                .map(|(l, _)| tree.nodes[*l].gaussians.len())
                .sum(),
        });
        transforms.push(NodeTransform { node, transform: w });
    }
    let class_transform: Vec<usize> = owner.iter().map(|o| used.iter().position(|u| u == o).unwrap_or(0)).collect();
    let classes = leaves
        .iter()
        .zip(&owner)
        .map(|(&leaf, &o)| ClassUse {
            class: leaf,
            gaussians: tree.nodes[leaf].gaussians.len(),
            occupancy: node_occ[leaf],
            transform_node: o,
            fell_back: o != leaf,
        })
        .collect();
    let report = MllrReport { threshold: cfg.min_occupancy, occupancy: root_occ, transforms: uses, classes };
    Ok((MllrTransforms { tree: tree.clone(), transforms, class_transform }, report))
}

/// Applies MLLR transforms to the means of `set` (HERest/HVite with an input
/// transform, `-J`): every Gaussian of a regression class gets its class's
/// transform. Refused when the transforms belong to a set of another shape.
pub fn apply_mllr(set: &ModelSet, xf: &MllrTransforms) -> Result<ModelSet, AdaptError> {
    let leaves = xf.tree.leaves();
    if leaves.len() != xf.class_transform.len() {
        return Err(AdaptError::Models(format!(
            "the transforms name {} classes but their tree has {}",
            xf.class_transform.len(),
            leaves.len()
        )));
    }
    let mut out = set.clone();
    for (&leaf, &t) in leaves.iter().zip(&xf.class_transform) {
        let tr = xf
            .transforms
            .get(t)
            .ok_or_else(|| AdaptError::Models(format!("class {leaf} names transform {t}, which does not exist")))?;
        if tr.transform.dim() != set.dim() {
            return Err(AdaptError::Models(format!(
                "transform of dimension {} for models of dimension {}",
                tr.transform.dim(),
                set.dim()
            )));
        }
        for g in &xf.tree.nodes[leaf].gaussians {
            let gauss = out
                .models
                .get_mut(g.model)
                .and_then(|m| m.states.get_mut(g.state))
                .and_then(|s| s.components.get_mut(g.component))
                .ok_or_else(|| {
                    AdaptError::Models(format!("the transforms' tree names a Gaussian the set lacks ({g:?})"))
                })?;
            let mean = tr.transform.apply(gauss.mean());
            gauss.set_mean(mean);
        }
    }
    Ok(out)
}

/// One MAP update (HMap.c, HTKBook 9.3) of the parameters of `prior`, from
/// statistics `acc` gathered by aligning with `current` (the prior itself in
/// HTK's single pass). Only Gaussians with occupancy change:
/// - means `μ = (τ μ_p + Σγx) / (τ + Σγ)`;
/// - variances `σ² = (τ σ²_p + Σγ(x - μ)²) / (τ + Σγ)`, around the new mean
///   when means are updated (HTK's formula), floored by the set's floor;
/// - weights `w_m = (ν_m + c_m) / (Σ_k ν_k + c)` with `ν_m = max(0, τ D w_m - 1)`,
///   `c_m` the component's and `c` the state's occupancy.
pub fn map_update(prior: &ModelSet, current: &ModelSet, acc: &Accumulators, cfg: &MapConfig) -> (ModelSet, MapReport) {
    let tau = cfg.tau;
    let mut out = prior.clone();
    let mut updated = 0;
    let mut floored = 0;
    let d = prior.dim();
    for (m, model) in out.models.iter_mut().enumerate() {
        for (j, st) in model.states.iter_mut().enumerate() {
            let sa = &acc.models[m].states[j];
            if sa.occ <= 0.0 {
                continue;
            }
            for (c, g) in st.components.iter_mut().enumerate() {
                let occ = sa.comp_occ[c];
                if occ <= 0.0 {
                    continue;
                }
                updated += 1;
                let mu_p = prior.models[m].states[j].components[c].mean().to_vec();
                let var_p = prior.models[m].states[j].components[c].var().to_vec();
                let mu_c = current.models[m].states[j].components[c].mean();
                // Statistics about the prior mean.
                let mut s1p = vec![0.0; d];
                let mut s2p = vec![0.0; d];
                for k in 0..d {
                    let dc = mu_c[k] - mu_p[k];
                    s1p[k] = sa.s1[c][k] + occ * dc;
                    s2p[k] = sa.s2[c][k] + 2.0 * dc * sa.s1[c][k] + occ * dc * dc;
                }
                let dmu: Vec<f64> = s1p.iter().map(|s| s / (tau + occ)).collect();
                if cfg.variances {
                    let mut var: Vec<f64> = (0..d)
                        .map(|k| {
                            let shift = if cfg.means { 2.0 * dmu[k] * s1p[k] - dmu[k] * dmu[k] * occ } else { 0.0 };
                            ((tau * var_p[k] + s2p[k] - shift) / (tau + occ)).max(0.0)
                        })
                        .collect();
                    if let Some(f) = &prior.var_floor {
                        for (v, fl) in var.iter_mut().zip(f) {
                            if *v < *fl {
                                *v = *fl;
                                floored += 1;
                            }
                        }
                    }
                    g.set_var(var);
                }
                if cfg.means {
                    g.set_mean(mu_p.iter().zip(&dmu).map(|(m0, dm)| m0 + dm).collect());
                }
            }
            if cfg.weights {
                let nu: Vec<f64> = st.weights.iter().map(|w| (w * d as f64 * tau - 1.0).max(0.0)).collect();
                let denom: f64 = nu.iter().sum::<f64>() + sa.occ;
                if denom > 0.0 {
                    let w: Vec<f64> = nu.iter().zip(&sa.comp_occ).map(|(n, c)| (n + c) / denom).collect();
                    let sum: f64 = w.iter().sum();
                    if sum > 0.0 {
                        st.weights = w.iter().map(|v| v / sum).collect();
                    }
                }
            }
        }
    }
    (out, MapReport { tau, gaussians_updated: updated, variances_floored: floored })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{ClassDef, ClassInventory, ClassRole, Hmm, Mixture, ObsMatrix, Topology};

    /// A set of one-state models, one per mean, 1-state left-to-right, so
    /// that an example labelled with one model has occupancy one per frame.
    fn one_state_set(means: &[Vec<f64>], var: f64) -> ModelSet {
        let names: Vec<String> = (0..means.len()).map(|i| format!("M{i}")).collect();
        let inventory = ClassInventory {
            classes: names
                .iter()
                .map(|n| ClassDef { name: n.clone(), role: ClassRole::Grasp, description: String::new() })
                .collect(),
        };
        let models = names
            .iter()
            .zip(means)
            .map(|(n, mu)| {
                let g = Gaussian::new(mu.clone(), vec![var; mu.len()]);
                let mut h = Hmm::new(n.clone(), &Topology::LeftToRight { states: 1, skip: false }, &g);
                h.states[0] = Mixture::single(g);
                h
            })
            .collect();
        ModelSet { models, inventory, var_floor: None }
    }

    fn map_only(tau: f64, variances: bool) -> AdaptConfig {
        AdaptConfig {
            method: Method::Map,
            map: MapConfig { tau, means: true, variances, weights: false, passes: 1 },
            ..Default::default()
        }
    }

    /// One 1-D Gaussian N(0, 1), frames 1, 2, 3 (occupancy exactly one each),
    /// τ = 2: μ = (2·0 + 6) / (2 + 3) = 1.2; HTK's variance
    /// (τσ² + Σ(x-μ)²) / (τ + 3) = (2 + 0.04 + 0.64 + 3.24) / 5 = 1.184.
    #[test]
    fn map_mean_and_variance_worked_by_hand() {
        let set = one_state_set(&[vec![0.0]], 1.0);
        let obs = ObsMatrix::from_flat(1, vec![1.0, 2.0, 3.0]).unwrap();
        let labels = vec!["M0".to_string()];
        let ex = [AdaptExample::from(Example { id: "a", obs: &obs, labels: &labels, segments: None })];
        let out = adapt(&set, &ex, &TranscriptionPrep::none(), &map_only(2.0, true)).unwrap();
        let g = &out.models.models[0].states[0].components[0];
        assert!((g.mean()[0] - 1.2).abs() < 1e-12, "{}", g.mean()[0]);
        assert!((g.var()[0] - 1.184).abs() < 1e-12, "{}", g.var()[0]);
        assert_eq!(out.report.gaussians_changed, 1);
        assert!(out.report.log_likelihood_after > out.report.log_likelihood_before);
        // τ = 0 is maximum likelihood: the sample mean.
        let ml = adapt(&set, &ex, &TranscriptionPrep::none(), &map_only(0.0, false)).unwrap();
        assert!((ml.models.models[0].states[0].components[0].mean()[0] - 2.0).abs() < 1e-12);
    }

    /// Frame weights of zero keep frames out: frames 1, 2, 100 with the last
    /// masked give μ = (2·0 + 3) / (2 + 2) = 0.75.
    #[test]
    fn masked_frames_do_not_count() {
        let set = one_state_set(&[vec![0.0]], 1.0);
        let obs = ObsMatrix::from_flat(1, vec![1.0, 2.0, 100.0]).unwrap();
        let labels = vec!["M0".to_string()];
        let w = [1.0, 1.0, 0.0];
        let ex = [AdaptExample {
            example: Example { id: "a", obs: &obs, labels: &labels, segments: None },
            frame_weights: Some(&w),
        }];
        let out = adapt(&set, &ex, &TranscriptionPrep::none(), &map_only(2.0, false)).unwrap();
        assert!((out.models.models[0].states[0].components[0].mean()[0] - 0.75).abs() < 1e-12);
        assert!((out.report.occupancy - 2.0).abs() < 1e-12);
        let bad = [AdaptExample {
            example: Example { id: "a", obs: &obs, labels: &labels, segments: None },
            frame_weights: Some(&w[..2]),
        }];
        assert!(matches!(
            adapt(&set, &bad, &TranscriptionPrep::none(), &map_only(2.0, false)),
            Err(AdaptError::FrameWeights { got: 2, frames: 3, .. })
        ));
        let none = [0.0; 3];
        let all_masked = [AdaptExample {
            example: Example { id: "a", obs: &obs, labels: &labels, segments: None },
            frame_weights: Some(&none),
        }];
        assert_eq!(
            adapt(&set, &all_masked, &TranscriptionPrep::none(), &map_only(2.0, false)),
            Err(AdaptError::NoOccupancy)
        );
    }

    /// MAP weights with HTK's prior: two components, weights 0.5 / 0.5,
    /// D = 1, τ = 4: ν = 4·0.5 - 1 = 1 each; all three frames on component 0
    /// (far from component 1) give (1 + 3) / (2 + 3) = 0.8 and 1 / 5 = 0.2.
    #[test]
    fn map_weights_worked_by_hand() {
        let mut set = one_state_set(&[vec![0.0]], 1.0);
        set.models[0].states[0] = Mixture {
            weights: vec![0.5, 0.5],
            components: vec![Gaussian::new(vec![0.0], vec![1.0]), Gaussian::new(vec![1000.0], vec![1.0])],
        };
        let obs = ObsMatrix::from_flat(1, vec![0.0, 0.5, -0.5]).unwrap();
        let labels = vec!["M0".to_string()];
        let ex = [AdaptExample::from(Example { id: "a", obs: &obs, labels: &labels, segments: None })];
        let cfg = AdaptConfig {
            method: Method::Map,
            map: MapConfig { tau: 4.0, means: false, variances: false, weights: true, passes: 1 },
            ..Default::default()
        };
        let out = adapt(&set, &ex, &TranscriptionPrep::none(), &cfg).unwrap();
        let w = &out.models.models[0].states[0].weights;
        assert!((w[0] - 0.8).abs() < 1e-12 && (w[1] - 0.2).abs() < 1e-12, "{w:?}");
    }

    /// Data that is an exact affine map of four models' means: a global MLLR
    /// transform recovers A and b exactly (G_i is full rank with four
    /// affinely independent 2-D means).
    #[test]
    fn mllr_recovers_an_exact_affine_map() {
        let means = vec![vec![0.0, 0.0], vec![4.0, 1.0], vec![-2.0, 3.0], vec![1.0, -5.0]];
        let set = one_state_set(&means, 1.0);
        let a = [[1.2, 0.3], [-0.2, 0.9]];
        let b = [0.5, -1.0];
        let target = |mu: &[f64]| [a[0][0] * mu[0] + a[0][1] * mu[1] + b[0], a[1][0] * mu[0] + a[1][1] * mu[1] + b[1]];
        // Per model: frames symmetric about the mapped mean.
        let data: Vec<(ObsMatrix, Vec<String>)> = means
            .iter()
            .enumerate()
            .map(|(i, mu)| {
                let t = target(mu);
                let rows = vec![
                    vec![t[0] + 0.3, t[1]],
                    vec![t[0] - 0.3, t[1]],
                    vec![t[0], t[1] + 0.7],
                    vec![t[0], t[1] - 0.7],
                ];
                (ObsMatrix::from_rows(&rows).unwrap(), vec![format!("M{i}")])
            })
            .collect();
        let ids: Vec<String> = (0..data.len()).map(|i| format!("e{i}")).collect();
        let ex: Vec<AdaptExample<'_>> = data
            .iter()
            .zip(&ids)
            .map(|((o, l), id)| AdaptExample::from(Example { id, obs: o, labels: l, segments: None }))
            .collect();
        let cfg = AdaptConfig {
            method: Method::Mllr,
            mllr: MllrConfig { classes: 1, min_occupancy: 1.0, ..Default::default() },
            ..Default::default()
        };
        let out = adapt(&set, &ex, &TranscriptionPrep::none(), &cfg).unwrap();
        let xf = &out.mllr.as_ref().unwrap().transforms[0].transform;
        let am = xf.matrix();
        for i in 0..2 {
            assert!((xf.bias()[i] - b[i]).abs() < 1e-9, "b {:?}", xf.bias());
            for j in 0..2 {
                assert!((am[(i, j)] - a[i][j]).abs() < 1e-9, "A {am}");
            }
        }
        for (k, mu) in means.iter().enumerate() {
            let got = out.models.models[k].states[0].components[0].mean();
            let t = target(mu);
            assert!((got[0] - t[0]).abs() < 1e-9 && (got[1] - t[1]).abs() < 1e-9);
        }
        assert_eq!(out.report.gaussians_changed, 4);
        assert!(out.report.log_likelihood_after > out.report.log_likelihood_before);
        // Without a bias, b is forced to zero.
        let nb = AdaptConfig { mllr: MllrConfig { bias: false, ..cfg.mllr.clone() }, ..cfg.clone() };
        let out = adapt(&set, &ex, &TranscriptionPrep::none(), &nb).unwrap();
        assert_eq!(out.mllr.unwrap().transforms[0].transform.bias(), vec![0.0, 0.0]);
        // A diagonal (1+1 block) transform has no off-diagonal terms.
        let diag = AdaptConfig { mllr: MllrConfig { blocks: Some(vec![1, 1]), ..cfg.mllr.clone() }, ..cfg };
        let out = adapt(&set, &ex, &TranscriptionPrep::none(), &diag).unwrap();
        let am = out.mllr.unwrap().transforms[0].transform.matrix();
        assert_eq!((am[(0, 1)], am[(1, 0)]), (0.0, 0.0));
    }

    /// The bias-only transform worked by hand: two one-state models with
    /// means 0 and 10 (variances 1 and 4) and data 2 above the first, 1
    /// above the second. With A = I the offset is the precision-weighted mean
    /// residual: per frame (1·2 + ¼·1) / (1 + ¼) = 1.8 with equal frame
    /// counts; every mean moves by it, A stays the identity.
    #[test]
    fn a_bias_only_transform_is_the_precision_weighted_residual() {
        let mut set = one_state_set(&[vec![0.0], vec![10.0]], 1.0);
        set.models[1].states[0].components[0].set_var(vec![4.0]);
        let o0 = ObsMatrix::from_rows(&[vec![1.0], vec![3.0]]).unwrap();
        let o1 = ObsMatrix::from_rows(&[vec![10.0], vec![12.0]]).unwrap();
        let (l0, l1) = (vec!["M0".to_string()], vec!["M1".to_string()]);
        let ex = [
            AdaptExample::from(Example { id: "a", obs: &o0, labels: &l0, segments: None }),
            AdaptExample::from(Example { id: "b", obs: &o1, labels: &l1, segments: None }),
        ];
        let cfg = AdaptConfig {
            method: Method::Mllr,
            mllr: MllrConfig { classes: 1, min_occupancy: 1.0, bias_only: true, ..Default::default() },
            ..Default::default()
        };
        let out = adapt(&set, &ex, &TranscriptionPrep::none(), &cfg).unwrap();
        let xf = &out.mllr.as_ref().unwrap().transforms[0].transform;
        assert!((xf.bias()[0] - 1.8).abs() < 1e-12, "{:?}", xf.bias());
        assert_eq!(xf.matrix()[(0, 0)], 1.0);
        let m0 = out.models.models[0].states[0].components[0].mean()[0];
        let m1 = out.models.models[1].states[0].components[0].mean()[0];
        assert!((m0 - 1.8).abs() < 1e-12 && (m1 - 11.8).abs() < 1e-12, "{m0} {m1}");
        // A prior of 4 frames against the 4 frames of data halves the offset.
        let prior = AdaptConfig { mllr: MllrConfig { bias_prior: 4.0, ..cfg.mllr.clone() }, ..cfg.clone() };
        let out = adapt(&set, &ex, &TranscriptionPrep::none(), &prior).unwrap();
        let b = out.mllr.as_ref().unwrap().transforms[0].transform.bias()[0];
        assert!((b - 0.9).abs() < 1e-12, "{b}");
        // Without the bias there is nothing to estimate: refused.
        let nb = AdaptConfig { mllr: MllrConfig { bias: false, ..cfg.mllr.clone() }, ..cfg };
        assert!(matches!(adapt(&set, &ex, &TranscriptionPrep::none(), &nb), Err(AdaptError::Config(_))));
    }

    /// Two far-apart groups of Gaussians: a two-class tree separates them;
    /// with data for one group only, the other class falls back to the root's
    /// transform and says so; with less data than the threshold in all, the
    /// adaptation is refused.
    #[test]
    fn regression_tree_splits_groups_and_falls_back() {
        let means = vec![vec![0.0, 0.0], vec![1.0, 0.5], vec![0.5, 1.5], vec![100.0, 100.0], vec![101.0, 99.0]];
        let set = one_state_set(&means, 1.0);
        let tree = RegressionTree::build(&set, 2);
        let leaves = tree.leaves();
        assert_eq!(leaves.len(), 2);
        let mut groups: Vec<Vec<usize>> =
            leaves.iter().map(|&l| tree.nodes[l].gaussians.iter().map(|g| g.model).collect()).collect();
        groups.sort();
        assert_eq!(groups, vec![vec![0, 1, 2], vec![3, 4]]);
        // 30 frames for each model of the first group, 2 for one of the second.
        let mk = |k: usize, n: usize| {
            let rows: Vec<Vec<f64>> =
                (0..n).map(|t| vec![means[k][0] + 1.0 + 0.1 * (t % 3) as f64, means[k][1] - 0.5]).collect();
            (ObsMatrix::from_rows(&rows).unwrap(), vec![format!("M{k}")])
        };
        let data = [mk(0, 30), mk(1, 30), mk(2, 30), mk(3, 2)];
        let ex: Vec<AdaptExample<'_>> = data
            .iter()
            .map(|(o, l)| AdaptExample::from(Example { id: "x", obs: o, labels: l, segments: None }))
            .collect();
        let cfg = AdaptConfig {
            method: Method::Mllr,
            mllr: MllrConfig { classes: 2, min_occupancy: 20.0, ..Default::default() },
            ..Default::default()
        };
        let out = adapt(&set, &ex, &TranscriptionPrep::none(), &cfg).unwrap();
        let rep = out.report.mllr.as_ref().unwrap();
        let by_size = |n: usize| rep.classes.iter().find(|c| c.gaussians == n).unwrap();
        assert!(!by_size(3).fell_back && (by_size(3).occupancy - 90.0).abs() < 1e-9);
        assert!(by_size(2).fell_back && by_size(2).transform_node == 0);
        assert!((by_size(2).occupancy - 2.0).abs() < 1e-9);
        assert_eq!(rep.transforms.len(), 2);
        assert!((rep.occupancy - 92.0).abs() < 1e-9);
        // Every Gaussian is adapted, the second group by the root's transform.
        assert_eq!(out.report.gaussians_changed, 5);
        let high = AdaptConfig { mllr: MllrConfig { min_occupancy: 500.0, ..cfg.mllr.clone() }, ..cfg };
        match adapt(&set, &ex, &TranscriptionPrep::none(), &high) {
            Err(AdaptError::TooLittleOccupancy { occupancy, needed }) => {
                assert!((occupancy - 92.0).abs() < 1e-9 && needed == 500.0)
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn bad_input_is_refused() {
        let set = one_state_set(&[vec![0.0, 0.0]], 1.0);
        assert_eq!(adapt(&set, &[], &TranscriptionPrep::none(), &AdaptConfig::default()), Err(AdaptError::NoData));
        let obs = ObsMatrix::from_flat(3, vec![0.0; 6]).unwrap();
        let labels = vec!["M0".to_string()];
        let ex = [AdaptExample::from(Example { id: "u4_d1", obs: &obs, labels: &labels, segments: None })];
        let e = adapt(&set, &ex, &TranscriptionPrep::none(), &AdaptConfig::default()).unwrap_err();
        assert_eq!(e, AdaptError::Dimension { id: "u4_d1".into(), got: 3, want: 2 });
        assert!(e.to_string().contains("u4_d1") && e.to_string().contains("other features"));
        let obs = ObsMatrix::from_flat(2, vec![0.0; 6]).unwrap();
        let labels = vec!["Nope".to_string()];
        let ex = [AdaptExample::from(Example { id: "x", obs: &obs, labels: &labels, segments: None })];
        assert!(matches!(
            adapt(&set, &ex, &TranscriptionPrep::none(), &AdaptConfig::default()),
            Err(AdaptError::UnknownLabel { .. })
        ));
        let labels = vec!["M0".to_string()];
        let ex = [AdaptExample::from(Example { id: "x", obs: &obs, labels: &labels, segments: None })];
        let cfg = AdaptConfig {
            mllr: MllrConfig { blocks: Some(vec![1, 2]), min_occupancy: 0.0, ..Default::default() },
            ..Default::default()
        };
        assert!(matches!(adapt(&set, &ex, &TranscriptionPrep::none(), &cfg), Err(AdaptError::Config(_))));
    }
}
