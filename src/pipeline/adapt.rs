//! Adapting a trained model set to one user from that user's demonstrations
//! (thesis 6.3's future work; HTK's HERest with MAP or MLLR, HTKBook 9).
//!
//! - **Supervised**: every demonstration's transcription, prepared as for
//!   training, is aligned with the model set by forward-backward (as HERest
//!   aligns; the Viterbi alignment HVite -a gives is its best path), and the
//!   statistics adapt the means by MAP, MLLR or both ([`crate::model::adapt`]).
//! - **Unsupervised / progressive**: no transcription is used. The
//!   demonstrations come one at a time; each is recognised with the set
//!   adapted from the ones before it (the trained set for the first), and the
//!   segments of the hypothesis whose per-frame log-likelihood margin over the
//!   best competing model passes a confidence threshold join the adaptation
//!   data; the others get frame weight 0, so a misrecognised segment does not
//!   teach its model the wrong thing. The set is then adapted again from the
//!   trained set with all data kept so far: HTK's incremental adaptation
//!   accumulates statistics the same way, and every step stays anchored to the
//!   speaker-independent prior instead of drifting.

use super::{features_of, network, TrainedModels};
use crate::data::{Demonstration, FeatureBlock, Session};
use crate::model::adapt::{adapt, AdaptConfig, AdaptError, AdaptExample, AdaptReport, MapConfig, Method, MllrConfig};
use crate::model::decode::force_align;
use crate::model::score::Evaluation;
use crate::model::train::{Example, TranscriptionPrep};
use crate::model::{ModelSet, ObsMatrix, Segment};
use anyhow::{anyhow, bail, Context, Result};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// The default confidence threshold of unsupervised adaptation: a segment is
/// kept when its model explains it by at least this many nats per frame more
/// than the best other model does. Chosen where wrong segments end on a user
/// the models never saw, not on the users adaptation is measured on: thesis
/// system trained on User1-2 of the simulated thesis corpus (seed 1),
/// User3's 28 training demonstrations recognised
/// (`margins_of_correct_and_wrong_segments`, run by hand): 90 % of the wrong
/// segments (label at the segment's middle frame not the truth's) had a
/// margin below 19.1, a quarter of the correct ones below 17.3, the median
/// correct one 38.9. Most wrong segments there are not grasps but RLS
/// segments that run over the GARBAGE and SIL after them (the flat-start
/// models rarely recognise SIL); of the grasp segments 74 were correct
/// (10 % below 12.6) and 6 wrong (median 7.6).
pub const DEFAULT_CONFIDENCE: f64 = 20.0;

/// What a stored model set records when it was adapted to a user (in its
/// [`super::TrainSpec::adapted`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Adaptation {
    /// The user the models were adapted to.
    pub user: String,
    /// The model set they were adapted from (its name in the session).
    pub base: String,
    /// The method that ran (MLLR may have fallen back to MAP; see the notes).
    pub method: Method,
    /// The MAP prior weight τ.
    pub tau: f64,
    /// The shape of MLLR's transform (sets adapted before it was recorded:
    /// `None`, per-block).
    #[serde(default)]
    pub mllr: Option<MllrShape>,
    /// The demonstrations adapted from, in order.
    pub demos: Vec<String>,
    /// Unsupervised: the recognition results were used, not the transcriptions.
    pub unsupervised: bool,
    /// The confidence threshold (nats per frame) of unsupervised adaptation.
    #[serde(default)]
    pub confidence: Option<f64>,
}

/// How the adaptation data are labelled.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Supervision {
    /// From the demonstrations' transcriptions.
    Supervised,
    /// From the recognition results, progressively, keeping only segments
    /// whose per-frame margin reaches `confidence` nats.
    Unsupervised {
        /// The threshold, in nats per frame.
        confidence: f64,
    },
}

/// What to run.
#[derive(Debug, Clone, PartialEq)]
pub struct AdaptOptions {
    /// MAP, MLLR or both.
    pub method: Method,
    /// MAP's prior weight τ, in frames (HTK's default 20).
    pub tau: f64,
    /// Supervised or unsupervised.
    pub supervision: Supervision,
    /// The shape of MLLR's transform.
    pub mllr: MllrShape,
}

/// The shape of an MLLR mean transform `μ' = A μ + b`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MllrShape {
    /// `A` full: every feature may follow every other (HTK's default), a
    /// transform per class of an 8-class regression tree.
    Full,
    /// `A` block-diagonal with one block per feature block (joint angles,
    /// their deltas, pads, the pads' maximum: HADAPT:BLOCKSIZE per stream):
    /// a full matrix lets pad pressures follow joint angles, which no hand
    /// does. A transform per class of an 8-class tree.
    PerBlock,
    /// `A` diagonal: a gain and an offset per feature, one global transform
    /// (`2 d` parameters). A user's glove fit changes each sensor's gain and
    /// zero; this is that model.
    Diagonal,
    /// `A` = I: an offset per joint angle, one global transform
    /// ([`MllrConfig::bias_only`]), the thesis's "constant bias in the input
    /// features" (6.3) from a user's hand shape. Every model moves together;
    /// deltas (where an offset cancels) and pads (glued in place) stay. When
    /// the features have no angles, or a PCA/LDA transform mixed them, every
    /// feature takes an offset.
    Bias,
}

impl MllrShape {
    /// The shape's name as the command line spells it.
    pub fn name(self) -> &'static str {
        match self {
            MllrShape::Full => "full",
            MllrShape::PerBlock => "per-block",
            MllrShape::Diagonal => "diagonal",
            MllrShape::Bias => "bias",
        }
    }

    /// The engine's MLLR configuration for this shape; `blocks` are the
    /// feature blocks of the models (kind and size), when known.
    fn config(self, blocks: Option<&[(FeatureBlock, usize)]>, dim: usize) -> MllrConfig {
        let global = MllrConfig { classes: 1, min_occupancy: GLOBAL_MIN_OCCUPANCY, ..MllrConfig::default() };
        let sizes = || blocks.filter(|b| b.len() > 1).map(|b| b.iter().map(|x| x.1).collect());
        match self {
            MllrShape::Full => MllrConfig::default(),
            MllrShape::PerBlock => MllrConfig { blocks: sizes(), ..MllrConfig::default() },
            MllrShape::Diagonal => MllrConfig { blocks: Some(vec![1; dim]), ..global },
            MllrShape::Bias => {
                // Only the joint angles take an offset (see `Bias`), when the
                // features are known block by block and have angles.
                let dims = blocks.filter(|b| b.iter().any(|x| x.0 == FeatureBlock::Ang)).map(|b| {
                    b.iter().flat_map(|&(kind, n)| std::iter::repeat_n(kind == FeatureBlock::Ang, n)).collect()
                });
                MllrConfig { bias_only: true, bias_prior: BIAS_PRIOR, dims, ..global }
            }
        }
    }
}

/// The prior weight (frames) pulling the bias transform's offsets toward
/// zero ([`MllrConfig::bias_prior`]): from one demonstration's confident
/// frames (a few hundred) the offset is a fraction of its ML estimate, from
/// ten nearly all of it.
pub const BIAS_PRIOR: f64 = 1000.0;

/// The occupancy (frames) a global diagonal or bias transform needs: with
/// `2` or `1` parameters per feature instead of HTK's `d + 1`, one second of
/// data at 100 Hz determines them (HTK's 1000 frames are for full rows).
pub const GLOBAL_MIN_OCCUPANCY: f64 = 100.0;

impl Default for AdaptOptions {
    /// Supervised: the shared offset of the joint angles (MLLR of the bias),
    /// then MAP (τ = 20) from the offset models, HTK's MLLR-then-MAP. The
    /// offset moves every model, also those the few demonstrations do not
    /// show; MAP then refines the ones they do. On the simulated thesis
    /// corpus, 3 seeds x 4 users, 5 demonstrations closed at least half the
    /// gap to the best system with the user's data for 9 of 9 measurable
    /// pairs (MAP alone: 4 of 9; README, "Adapting to a new user").
    fn default() -> Self {
        Self {
            method: Method::Both,
            tau: MapConfig::default().tau,
            supervision: Supervision::Supervised,
            mllr: MllrShape::Bias,
        }
    }
}

impl AdaptOptions {
    /// The defaults for `supervision`: supervised, the offset then MAP
    /// ([`AdaptOptions::default`]); unsupervised, the offset alone. MAP
    /// moves each model by its own recognised frames, so a recognition error
    /// moves the wrong model and the models the hypotheses miss fall behind
    /// the ones they hit; a shared offset moves them all together. Measured
    /// with `grasplab experiment adaptation --all-users` (README).
    pub fn for_supervision(supervision: Supervision) -> Self {
        match supervision {
            Supervision::Supervised => Self::default(),
            Supervision::Unsupervised { .. } => Self { method: Method::Mllr, supervision, ..Self::default() },
        }
    }
}

/// One demonstration's step of an unsupervised adaptation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Step {
    /// The demonstration.
    pub demo: String,
    /// Segments of its hypothesis.
    pub segments: usize,
    /// Segments left out for low confidence.
    pub rejected: usize,
    /// Frames of the kept segments.
    pub frames_kept: usize,
    /// The hypothesis, with each segment's margin in nats per frame.
    pub margins: Vec<(String, f64)>,
}

/// What an adaptation did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AdaptSummary {
    /// The user.
    pub user: String,
    /// The trained set adapted from.
    pub base: String,
    /// The method asked for.
    pub requested: Method,
    /// The method that ran.
    pub method: Method,
    /// The shape of MLLR's transform (when MLLR ran).
    pub mllr: MllrShape,
    /// The demonstrations used.
    pub demos: Vec<String>,
    /// Frames of those demonstrations.
    pub frames: usize,
    /// Frames that entered the statistics (all of them, supervised; the kept
    /// segments' frames, unsupervised).
    pub frames_used: usize,
    /// Segments of the hypotheses (unsupervised; 0 supervised).
    pub segments: usize,
    /// Segments left out for low confidence (unsupervised).
    pub segments_rejected: usize,
    /// Log-likelihood per frame of the adaptation data under the trained set.
    pub log_likelihood_per_frame_before: f64,
    /// The same under the adapted set.
    pub log_likelihood_per_frame_after: f64,
    /// Unsupervised: one step per demonstration.
    pub steps: Vec<Step>,
    /// What else happened (fallbacks, skipped steps).
    pub notes: Vec<String>,
    /// The engine's report of the final adaptation.
    pub engine: AdaptReport,
}

/// An adapted model set with its report.
#[derive(Debug, Clone)]
pub struct UserAdaptation {
    /// The adapted models, named `name`, recording the adaptation in
    /// `spec.adapted`.
    pub models: TrainedModels,
    /// What happened.
    pub summary: AdaptSummary,
}

/// The demonstrations of `user` among `ids` (in that order), with a clear
/// error for an unknown user, an unknown id or a demonstration of another
/// user.
pub fn user_demos<'a>(session: &'a Session, user: &str, ids: &[String]) -> Result<Vec<&'a Demonstration>> {
    check_user(session, user)?;
    let mut out = Vec::with_capacity(ids.len());
    for id in ids {
        let d = session.demonstration(id).ok_or_else(|| anyhow!("no demonstration {id:?} in the session"))?;
        if d.user != user {
            bail!("demonstration {id} is of user {}, not {user}: adapt to one user at a time", d.user);
        }
        out.push(d);
    }
    Ok(out)
}

/// Refuses a user the session does not know, listing those it does.
pub fn check_user(session: &Session, user: &str) -> Result<()> {
    if session.users.iter().any(|u| u.id == user) || session.demonstrations.iter().any(|d| d.user == user) {
        return Ok(());
    }
    let mut names: Vec<&str> = session.users.iter().map(|u| u.id.as_str()).collect();
    if names.is_empty() {
        names = session.demonstrations.iter().map(|d| d.user.as_str()).collect();
        names.dedup();
    }
    bail!(
        "the session has no user {user:?} (it has: {})",
        if names.is_empty() { "none".into() } else { names.join(", ") }
    )
}

/// The first `n` demonstrations of `user` in the training split (all when
/// fewer).
pub fn first_training_demos<'a>(session: &'a Session, user: &str, n: usize) -> Vec<&'a Demonstration> {
    session.split.train.iter().filter_map(|id| session.demonstration(id)).filter(|d| d.user == user).take(n).collect()
}

/// Adapts `base` to `user` from `demos` (all of that user) and names the
/// result `name`. Nothing in the session changes; the caller stores the set.
pub fn adapt_to_user(
    session: &Session,
    base: &TrainedModels,
    user: &str,
    demos: &[&Demonstration],
    opts: &AdaptOptions,
    name: &str,
) -> Result<UserAdaptation> {
    check_user(session, user)?;
    if demos.is_empty() {
        bail!("no demonstrations of user {user} to adapt from: give at least one (--demos N or --demo ID)");
    }
    if let Some(d) = demos.iter().find(|d| d.user != user) {
        bail!("demonstration {} is of user {}, not {user}: adapt to one user at a time", d.id, d.user);
    }
    if !(opts.tau.is_finite() && opts.tau >= 0.0) {
        bail!("the MAP prior weight tau must be a finite number >= 0, not {}", opts.tau);
    }
    if let Supervision::Unsupervised { confidence } = opts.supervision {
        if !confidence.is_finite() {
            bail!("the confidence threshold must be a finite number of nats per frame, not {confidence}");
        }
    }
    let obs: Vec<ObsMatrix> = demos
        .par_iter()
        .map(|d| {
            features_of(session, d, &base.spec).with_context(|| {
                format!(
                    "model set {:?} reads features ({}) this session cannot give for {}",
                    base.name,
                    feature_label(&base.spec.features),
                    d.id
                )
            })
        })
        .collect::<Result<_>>()?;
    let want = base.models.dim();
    if let Some((d, o)) = demos.iter().zip(&obs).find(|(_, o)| o.dim() != want) {
        bail!(
            "model set {:?} was trained on {want} features per frame ({}), but this session gives {} for {} \
             (another glove profile or sensor mask?): it cannot be adapted with these demonstrations",
            base.name,
            feature_label(&base.spec.features),
            o.dim(),
            d.id
        );
    }
    let blocks = feature_blocks(session, base);
    let mllr = opts.mllr.config(blocks.as_deref(), base.models.dim());
    let cfg = |method: Method| AdaptConfig {
        method,
        map: MapConfig { tau: opts.tau, ..MapConfig::default() },
        mllr: mllr.clone(),
        beam: base.spec.reest.beam,
    };
    let mut notes = Vec::new();
    let (adapted, steps, method, prep_frames) = match opts.supervision {
        Supervision::Supervised => {
            let examples: Vec<AdaptExample<'_>> = demos
                .iter()
                .zip(&obs)
                .map(|(d, o)| Example { id: &d.id, obs: o, labels: &d.transcription, segments: None }.into())
                .collect();
            let (a, m) = run_engine(&base.models, &examples, &base.spec.prep, opts.method, &cfg, &mut notes)?;
            // The frames of the demonstrations the engine could align.
            let used = a.1.frames;
            (a, Vec::new(), m, used)
        }
        Supervision::Unsupervised { confidence } => {
            progressive(base, demos, &obs, confidence, opts.method, &cfg, &mut notes)?
        }
    };
    let (models, report) = adapted;
    let frames = demos.iter().map(|d| d.frame_count()).sum::<usize>();
    let per_frame = |ll: f64| if report.frames > 0 { ll / report.frames as f64 } else { f64::NAN };
    let summary = AdaptSummary {
        user: user.to_string(),
        base: base.name.clone(),
        requested: opts.method,
        method,
        mllr: opts.mllr,
        demos: demos.iter().map(|d| d.id.clone()).collect(),
        frames,
        frames_used: prep_frames,
        segments: steps.iter().map(|s| s.segments).sum(),
        segments_rejected: steps.iter().map(|s| s.rejected).sum(),
        log_likelihood_per_frame_before: per_frame(report.log_likelihood_before),
        log_likelihood_per_frame_after: per_frame(report.log_likelihood_after),
        steps,
        notes,
        engine: report,
    };
    let mut tm = TrainedModels { name: name.to_string(), spec: base.spec.clone(), models, report: base.report.clone() };
    tm.spec.adapted = Some(Adaptation {
        user: user.to_string(),
        base: base.name.clone(),
        method,
        tau: opts.tau,
        mllr: (method != Method::Map).then_some(opts.mllr),
        demos: summary.demos.clone(),
        unsupervised: matches!(opts.supervision, Supervision::Unsupervised { .. }),
        confidence: match opts.supervision {
            Supervision::Unsupervised { confidence } => Some(confidence),
            Supervision::Supervised => None,
        },
    });
    tm.report.notes.push(format!(
        "adapted from {:?} to user {user} by {} ({}) from {} demonstrations, {} of {} frames used",
        base.name,
        method_label(method, opts.mllr),
        if tm.spec.adapted.as_ref().is_some_and(|a| a.unsupervised) { "unsupervised" } else { "supervised" },
        summary.demos.len(),
        summary.frames_used,
        summary.frames
    ));
    tm.models.validate().map_err(|e| anyhow!("adaptation produced invalid models ({e}); nothing was saved"))?;
    Ok(UserAdaptation { models: tm, summary })
}

/// Each feature block of the base set's features with its size, when they
/// add up to the models' dimension (not so after a PCA/LDA transform).
fn feature_blocks(session: &Session, base: &TrainedModels) -> Option<Vec<(FeatureBlock, usize)>> {
    let mask = base.spec.mask.as_ref().unwrap_or(&session.mask);
    let sizes: Vec<(FeatureBlock, usize)> = base
        .spec
        .features
        .blocks
        .iter()
        .map(|b| {
            let one = crate::data::FeatureConfig { blocks: vec![*b], ..base.spec.features.clone() };
            (*b, crate::data::features::feature_names(&one, &session.profile, mask).len())
        })
        .filter(|&(_, n)| n > 0)
        .collect();
    (sizes.iter().map(|x| x.1).sum::<usize>() == base.models.dim()).then_some(sizes)
}

/// The feature blocks of a configuration ("Ang+Tac+TacMax").
fn feature_label(c: &crate::data::FeatureConfig) -> String {
    c.blocks.iter().map(|b| format!("{b:?}")).collect::<Vec<_>>().join("+")
}

/// Whether a model set normalises users (the default recipe's per-user
/// normalisation, fitted), read from its session record without loading its
/// models (the app asks every frame).
pub fn record_normalises_users(r: &crate::data::ModelSetRecord) -> bool {
    r.config.get("user_norm").and_then(|n| n.get("target")).and_then(|t| t.as_array()).is_some_and(|t| !t.is_empty())
}

/// What to tell someone adapting model set `name` when it already normalises
/// users ([`record_normalises_users`]).
pub fn normalised_base_note(name: &str) -> String {
    format!(
        "{name:?} already moves each user's mean posture onto the training users' (the default recipe's per-user \
         normalisation, from all of the user's recordings); on the simulated thesis corpus, adapting such a set \
         from 5 demonstrations did not close the gap to a set trained with the user's data (README, \"Adapting \
         to a new user\"; `grasplab experiment adaptation --default-recipe`)"
    )
}

/// The method with MLLR's shape where it runs ("map", "mllr (bias)",
/// "both (per-block)").
pub fn method_label(m: Method, shape: MllrShape) -> String {
    match m {
        Method::Map => method_name(m).to_string(),
        Method::Mllr | Method::Both => format!("{} ({})", method_name(m), shape.name()),
    }
}

/// The method's name as the command line spells it.
pub fn method_name(m: Method) -> &'static str {
    match m {
        Method::Map => "map",
        Method::Mllr => "mllr",
        Method::Both => "both",
    }
}

type Engine = (ModelSet, AdaptReport);

/// One engine adaptation; `Both` falls back to MAP (with a note) when the
/// data cannot support even a global MLLR transform.
fn run_engine(
    set: &ModelSet,
    examples: &[AdaptExample<'_>],
    prep: &TranscriptionPrep,
    method: Method,
    cfg: &dyn Fn(Method) -> AdaptConfig,
    notes: &mut Vec<String>,
) -> Result<(Engine, Method)> {
    match adapt(set, examples, prep, &cfg(method)) {
        Ok(a) => Ok(((a.models, a.report), method)),
        Err(AdaptError::TooLittleOccupancy { occupancy, needed }) if method == Method::Both => {
            notes.push(format!(
                "MLLR skipped: the data give an occupancy of {occupancy:.0} frames, below the {needed:.0} a global \
                 transform needs; MAP only"
            ));
            let a = adapt(set, examples, prep, &cfg(Method::Map))?;
            Ok(((a.models, a.report), Method::Map))
        }
        Err(AdaptError::TooLittleOccupancy { occupancy, needed }) => bail!(
            "MLLR needs an occupancy of {needed:.0} frames for a global transform, the adaptation data give \
             {occupancy:.0}: add demonstrations or use --method map"
        ),
        Err(e) => Err(e.into()),
    }
}

/// Per segment of `segs`: how many nats per frame its own model explains the
/// segment's frames better than the best other model does (Viterbi scores of
/// each model alone over the span; +∞ when no other model fits the span).
pub fn segment_margins(models: &ModelSet, obs: &ObsMatrix, segs: &[Segment]) -> Vec<f64> {
    segs.iter()
        .map(|s| {
            if s.end < s.start || s.end >= obs.len() {
                return f64::NEG_INFINITY;
            }
            let span = obs.slice(s.start, s.end);
            let frames = (s.end - s.start + 1) as f64;
            let (mut own, mut other) = (f64::NEG_INFINITY, f64::NEG_INFINITY);
            for m in &models.models {
                let score =
                    force_align(models, std::slice::from_ref(&m.name), &span).map_or(f64::NEG_INFINITY, |d| d.score);
                if m.name == s.label {
                    own = score;
                } else {
                    other = other.max(score);
                }
            }
            if own == f64::NEG_INFINITY {
                f64::NEG_INFINITY
            } else if other == f64::NEG_INFINITY {
                f64::INFINITY
            } else {
                (own - other) / frames
            }
        })
        .collect()
}

/// Unsupervised, progressive adaptation (see the module documentation).
fn progressive(
    base: &TrainedModels,
    demos: &[&Demonstration],
    obs: &[ObsMatrix],
    confidence: f64,
    method: Method,
    cfg: &dyn Fn(Method) -> AdaptConfig,
    notes: &mut Vec<String>,
) -> Result<(Engine, Vec<Step>, Method, usize)> {
    let net = network(base)?;
    let mut current = base.models.clone();
    let mut labels: Vec<Vec<String>> = Vec::with_capacity(demos.len());
    let mut weights: Vec<Vec<f64>> = Vec::with_capacity(demos.len());
    let mut steps = Vec::with_capacity(demos.len());
    let mut last: Option<(Engine, Method)> = None;
    for (k, (d, o)) in demos.iter().zip(obs).enumerate() {
        let hyp = super::decode_demo(&current, &net, o, d, &base.spec.decode)
            .with_context(|| format!("recognising {}", d.id))?;
        let margins = segment_margins(&current, o, &hyp.segments);
        let mut w = vec![0.0; o.len()];
        let (mut rejected, mut kept) = (0, 0);
        for (s, m) in hyp.segments.iter().zip(&margins) {
            if *m >= confidence {
                w[s.start..=s.end.min(o.len() - 1)].iter_mut().for_each(|x| *x = 1.0);
                kept += s.end - s.start + 1;
            } else {
                rejected += 1;
            }
        }
        steps.push(Step {
            demo: d.id.clone(),
            segments: hyp.segments.len(),
            rejected,
            frames_kept: kept,
            margins: hyp.segments.iter().zip(&margins).map(|(s, m)| (s.label.clone(), *m)).collect(),
        });
        labels.push(hyp.segments.iter().map(|s| s.label.clone()).collect());
        weights.push(w);
        if steps.iter().all(|s| s.frames_kept == 0) {
            notes.push(format!("{}: no segment reached the confidence threshold; nothing to adapt from yet", d.id));
            continue;
        }
        let examples: Vec<AdaptExample<'_>> = demos[..=k]
            .iter()
            .zip(obs)
            .zip(labels.iter().zip(&weights))
            .map(|((d, o), (l, w))| AdaptExample {
                example: Example { id: &d.id, obs: o, labels: l, segments: None },
                frame_weights: Some(w),
            })
            .collect();
        let mut step_notes = Vec::new();
        match run_engine(&base.models, &examples, &TranscriptionPrep::none(), method, cfg, &mut step_notes) {
            Ok((engine, m)) => {
                current = engine.0.clone();
                last = Some((engine, m));
            }
            // Too little confident data for MLLR yet: the next demonstration may bring it.
            Err(e) if k + 1 < demos.len() => {
                notes.push(format!("after {}: not adapted yet ({e:#})", d.id));
                continue;
            }
            Err(e) => return Err(e),
        }
        if k + 1 == demos.len() {
            notes.extend(step_notes);
        }
    }
    let frames_used = steps.iter().map(|s| s.frames_kept).sum();
    let Some((engine, m)) = last else {
        let best = steps.iter().flat_map(|s| s.margins.iter().map(|m| m.1)).fold(f64::NEG_INFINITY, f64::max);
        bail!(
            "no segment of the {} demonstrations reached the confidence threshold of {confidence} nats per frame \
             (the best margin was {best:.2}): lower --confidence, or adapt supervised",
            demos.len()
        );
    };
    Ok((engine, steps, m, frames_used))
}

/// The model set a stored record adapted from `base` to `user`, when the
/// session has one (the last stored, when several).
pub fn adapted_set_for<'a>(session: &'a Session, base: &str, user: &str) -> Option<&'a str> {
    session
        .model_sets
        .iter()
        .rev()
        .find(|r| {
            r.config
                .get("adapted")
                .and_then(|a| serde_json::from_value::<Adaptation>(a.clone()).ok())
                .is_some_and(|a| a.base == base && a.user == user)
        })
        .map(|r| r.name.as_str())
}

/// Recognises `demos` with `tm` and scores them.
pub fn evaluate_on(session: &Session, tm: &TrainedModels, demos: &[&Demonstration]) -> Result<Evaluation> {
    let hyps: Vec<Vec<Segment>> = super::recognize(session, tm, demos)?.into_iter().map(|d| d.segments).collect();
    Ok(super::score(session, demos, &hyps))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The app reads the normalisation from a record, the command line from
    /// the loaded spec: both must agree on what a fitted one looks like.
    #[test]
    fn a_record_tells_whether_its_set_normalises_users() {
        use crate::pipeline::user_norm::UserNorm;
        let mut spec = crate::pipeline::TrainSpec::thesis();
        let record = |spec: &crate::pipeline::TrainSpec| crate::data::ModelSetRecord {
            name: "m".into(),
            config: serde_json::to_value(spec).expect("serialises"),
            report: serde_json::Value::Null,
            models: serde_json::Value::Null,
        };
        assert!(!record_normalises_users(&record(&spec)));
        spec.user_norm = Some(UserNorm::default());
        assert!(!record_normalises_users(&record(&spec)), "asked for, not fitted");
        spec.user_norm = Some(UserNorm { dims: vec![0], target: vec![1.0], offsets: Default::default() });
        assert!(record_normalises_users(&record(&spec)));
        assert!(normalised_base_note("m").contains("--default-recipe"));
    }
    use crate::model::train::Control;
    use crate::model::TopologyConfig;
    use crate::sim::{simulate_session, CorpusConfig};

    fn trained() -> (Session, TrainedModels) {
        let cfg = CorpusConfig { users: 2, demos_per_user: 6, train_per_user: 4, ..CorpusConfig::thesis(3) };
        let s = simulate_session(&cfg, "t").expect("simulate");
        let mut spec = super::super::TrainSpec::thesis();
        spec.topologies = TopologyConfig::with_states(5);
        spec.iterations = 3;
        spec.tune_penalty = false;
        let train: Vec<&Demonstration> = first_training_demos(&s, "User1", 4);
        let (tm, _) = super::super::train(&s, &train, &spec, "base", &Control::default()).expect("train");
        (s, tm)
    }

    #[test]
    fn supervised_map_raises_the_likelihood_and_records_where_it_came_from() {
        let (s, tm) = trained();
        let demos = first_training_demos(&s, "User2", 2);
        let a = adapt_to_user(&s, &tm, "User2", &demos, &AdaptOptions::default(), "u2").expect("adapt");
        let sum = &a.summary;
        assert!(sum.log_likelihood_per_frame_after > sum.log_likelihood_per_frame_before, "{sum:?}");
        assert_eq!(sum.frames_used, sum.frames);
        // The default: the angles' offset, then MAP.
        assert_eq!((sum.method, sum.mllr), (Method::Both, MllrShape::Bias));
        let rec = a.models.spec.adapted.as_ref().expect("recorded");
        assert_eq!((rec.user.as_str(), rec.base.as_str(), rec.demos.len()), ("User2", "base", 2));
        assert_eq!(a.models.name, "u2");
        assert_ne!(a.models.models, tm.models);
    }

    /// The unsupervised default: one offset per joint angle, the same for
    /// every Gaussian of every model (also those the hypotheses never
    /// reached), pads and the pads' maximum untouched.
    #[test]
    fn the_unsupervised_default_moves_every_model_by_one_offset_of_the_angles() {
        let (s, tm) = trained();
        let demos = first_training_demos(&s, "User2", 2);
        let opts = AdaptOptions::for_supervision(Supervision::Unsupervised { confidence: DEFAULT_CONFIDENCE });
        assert_eq!((opts.method, opts.mllr), (Method::Mllr, MllrShape::Bias));
        let a = adapt_to_user(&s, &tm, "User2", &demos, &opts, "u2").expect("adapt");
        let blocks = feature_blocks(&s, &tm).expect("blocks");
        let angles: usize = blocks.iter().filter(|b| b.0 == FeatureBlock::Ang).map(|b| b.1).sum();
        assert!(angles > 0 && angles < tm.models.dim(), "{blocks:?}");
        let offset = |m: usize, j: usize| -> Vec<f64> {
            let g0 = &tm.models.models[m].states[j].components[0];
            let g1 = &a.models.models.models[m].states[j].components[0];
            g1.mean().iter().zip(g0.mean()).map(|(x, y)| x - y).collect()
        };
        let first = offset(0, 0);
        assert!(first[..angles].iter().any(|v| v.abs() > 1e-9), "{first:?}");
        assert!(first[angles..].iter().all(|v| *v == 0.0), "{first:?}");
        for (m, model) in tm.models.models.iter().enumerate() {
            for j in 0..model.states.len() {
                let o = offset(m, j);
                assert!(o.iter().zip(&first).all(|(x, y)| (x - y).abs() < 1e-9), "{} state {j}: {o:?}", model.name);
            }
        }
        assert_eq!(a.models.spec.adapted.as_ref().and_then(|r| r.mllr), Some(MllrShape::Bias));
    }

    #[test]
    fn unsupervised_keeps_confident_segments_and_rejects_the_rest() {
        let (s, tm) = trained();
        let demos = first_training_demos(&s, "User2", 2);
        let opts = AdaptOptions {
            method: Method::Map,
            supervision: Supervision::Unsupervised { confidence: 0.0 },
            ..AdaptOptions::default()
        };
        let a = adapt_to_user(&s, &tm, "User2", &demos, &opts, "u2").expect("adapt");
        assert_eq!(a.summary.steps.len(), 2);
        assert!(a.summary.frames_used > 0 && a.summary.frames_used <= a.summary.frames);
        let kept = a.summary.steps.iter().flat_map(|s| &s.margins).filter(|m| m.1 >= 0.0).count();
        assert_eq!(a.summary.segments - a.summary.segments_rejected, kept);
        // A threshold no segment reaches is refused with the best margin.
        let strict = AdaptOptions { supervision: Supervision::Unsupervised { confidence: 1e6 }, ..opts };
        let e = adapt_to_user(&s, &tm, "User2", &demos, &strict, "u2").expect_err("nothing confident");
        assert!(format!("{e:#}").contains("confidence threshold"), "{e:#}");
    }

    #[test]
    fn bad_input_is_refused_clearly() {
        let (s, tm) = trained();
        let u1 = first_training_demos(&s, "User1", 1);
        let e = adapt_to_user(&s, &tm, "User2", &u1, &AdaptOptions::default(), "x").expect_err("other user");
        assert!(format!("{e:#}").contains("is of user User1, not User2"), "{e:#}");
        let e = adapt_to_user(&s, &tm, "User2", &[], &AdaptOptions::default(), "x").expect_err("none");
        assert!(format!("{e:#}").contains("no demonstrations of user User2"), "{e:#}");
        let e = adapt_to_user(&s, &tm, "Nobody", &u1, &AdaptOptions::default(), "x").expect_err("unknown");
        assert!(format!("{e:#}").contains("it has: User1, User2"), "{e:#}");
        let mut other = tm.clone();
        other.spec.features = crate::data::FeatureSet::Ang.config();
        let u2 = first_training_demos(&s, "User2", 1);
        let e = adapt_to_user(&s, &other, "User2", &u2, &AdaptOptions::default(), "x").expect_err("features");
        assert!(format!("{e:#}").contains("features per frame"), "{e:#}");
        let mllr = AdaptOptions { method: Method::Mllr, ..AdaptOptions::default() };
        let short: Vec<&Demonstration> = u2.clone();
        if let Err(e) = adapt_to_user(&s, &tm, "User2", &short, &mllr, "x") {
            assert!(format!("{e:#}").contains("--method map"), "{e:#}");
        }
    }

    /// Margins of correct and wrong segments on a user the models never saw
    /// (models of User1-2, User3's training split of the thesis corpus); run
    /// by hand to see where a confidence threshold separates them.
    #[test]
    #[ignore]
    fn margins_of_correct_and_wrong_segments() {
        let s = simulate_session(&CorpusConfig::thesis(1), "t").expect("simulate");
        let train: Vec<&Demonstration> = s
            .split
            .train
            .iter()
            .filter_map(|id| s.demonstration(id))
            .filter(|d| d.user == "User1" || d.user == "User2")
            .collect();
        let (tm, _) = super::super::train(&s, &train, &super::super::TrainSpec::thesis(), "b", &Control::default())
            .expect("train");
        let net = network(&tm).expect("net");
        let (mut good, mut bad, mut good_grasp, mut bad_grasp) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for d in first_training_demos(&s, "User3", 28) {
            let o = features_of(&s, d, &tm.spec).expect("features");
            let h = crate::model::decode::decode(&tm.models, &net, &o, &tm.spec.decode).expect("decode");
            let truth = super::super::aligned_segments(d).expect("truth");
            for (seg, m) in h.segments.iter().zip(segment_margins(&tm.models, &o, &h.segments)) {
                let mid = (seg.start + seg.end) / 2;
                let t = truth.iter().find(|t| t.start <= mid && mid <= t.end).map(|t| t.label.as_str());
                let right = t == Some(seg.label.as_str());
                if s.inventory.role_of(&seg.label) == Some(crate::model::ClassRole::Grasp) {
                    if right {
                        good_grasp.push(m)
                    } else {
                        bad_grasp.push(m)
                    }
                }
                if right {
                    good.push(m)
                } else {
                    bad.push(m)
                }
            }
            if d.id.ends_with("00") {
                let hs: Vec<String> =
                    h.segments.iter().map(|x| format!("{}[{}-{}]", x.label, x.start, x.end)).collect();
                let ts: Vec<String> = truth.iter().map(|x| format!("{}[{}-{}]", x.label, x.start, x.end)).collect();
                println!("{}: hyp {}\n  truth {}", d.id, hs.join(" "), ts.join(" "));
            }
        }
        for v in [&mut good, &mut bad, &mut good_grasp, &mut bad_grasp] {
            v.sort_by(f64::total_cmp);
        }
        let q = |v: &[f64], p: f64| v.get(((v.len() as f64 - 1.0) * p) as usize).copied().unwrap_or(f64::NAN);
        for (name, v) in
            [("correct", &good), ("wrong", &bad), ("correct grasp", &good_grasp), ("wrong grasp", &bad_grasp)]
        {
            println!(
                "{name}: {} segments, margin quantiles 10% {:.2} 25% {:.2} 50% {:.2} 75% {:.2} 90% {:.2}",
                v.len(),
                q(v, 0.1),
                q(v, 0.25),
                q(v, 0.5),
                q(v, 0.75),
                q(v, 0.9)
            );
        }
    }

    #[test]
    fn the_adapted_set_is_found_for_its_user_and_base() {
        let (mut s, tm) = trained();
        s.model_sets.push(tm.to_record().expect("record"));
        let demos = first_training_demos(&s, "User2", 1);
        let a = adapt_to_user(&s, &tm, "User2", &demos, &AdaptOptions::default(), "u2").expect("adapt");
        s.model_sets.push(a.models.to_record().expect("record"));
        assert_eq!(adapted_set_for(&s, "base", "User2"), Some("u2"));
        assert_eq!(adapted_set_for(&s, "base", "User1"), None);
        assert_eq!(adapted_set_for(&s, "u2", "User2"), None);
        let back = TrainedModels::from_session(&s, "u2").expect("loads");
        assert_eq!(back.spec.adapted.map(|a| a.user), Some("User2".to_string()));
        // A model set stored before adaptation existed still loads.
        let mut old = tm.to_record().expect("record");
        old.config.as_object_mut().expect("object").remove("adapted");
        assert!(TrainedModels::from_record(&old).expect("old loads").spec.adapted.is_none());
    }
}
