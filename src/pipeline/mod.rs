//! The path from a session to trained models, hypotheses and scores, shared by
//! the command line, the thesis experiments and the desktop app.
//!
//! Session demonstrations → calibrated features → training examples →
//! `model::train` → a [`TrainedModels`] → `model::decode` over the grammar →
//! hypotheses → `model::score` against the reference segments.

pub mod adapt;
pub mod baseline;
pub mod dead_sensors;
pub mod online;
pub mod recipe;
pub mod shape;
pub mod snap;
pub mod task;
pub mod transform_choice;
pub mod user_norm;

use crate::data::{extract, Demonstration, FeatureConfig, FeatureSet, ModelSetRecord, SensorMask, Session};
use crate::model::decode::{decode_with_missing, force_align, DecodeConfig, DecodeError, Decoded};
use crate::model::grammar::THESIS_GRAMMAR;
use crate::model::network::{LinkWeights, Network};
use crate::model::score::{evaluate, untimed, Evaluation, ScoreConfig, Utterance};
use crate::model::train::{
    bootstrap, split_mixtures, train_embedded, train_flat_start, Control, Example, FlatStartConfig, Outcome,
    ReestConfig, SymmetryBreak, TrainReport, TranscriptionPrep,
};
use crate::model::{Grammar, ModelSet, ObsMatrix, Segment, TopologyConfig};
use anyhow::{anyhow, bail, Context, Result};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// How models are initialised.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InitMode {
    /// From transcriptions only: flat start, then embedded Baum-Welch (thesis 4.4.4).
    Flat,
    /// From time-aligned segments (corrected reference labels, or the
    /// simulator's ground truth when there are none): HInit, HRest, then
    /// embedded training.
    Bootstrap,
    /// Bootstrap from reference labels, or from segments made from the
    /// tactile contacts, where the training data has them; else flat (see
    /// [`recipe::resolve_start`]).
    Auto,
}

/// Everything that decides a training run, stored with its models.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainSpec {
    /// The feature pipeline.
    pub features: FeatureConfig,
    /// Faulty sensors to leave out; `None` uses the session's mask.
    #[serde(default)]
    pub mask: Option<SensorMask>,
    /// Topology per model group.
    pub topologies: TopologyConfig,
    /// Gaussian components per state (1 = the thesis's single Gaussian).
    pub mixtures: usize,
    /// Components per state for individual models, overriding `mixtures`
    /// (set by the shape choice, [`shape`]).
    #[serde(default)]
    pub mixture_overrides: std::collections::BTreeMap<String, usize>,
    /// Choose each grasp and release model's states and mixtures among these
    /// candidates by held-out likelihood before training ([`shape::choose`]);
    /// none: the shapes as given. A trained model set stores the choice in
    /// `topologies.overrides` and `mixture_overrides`, and none here.
    #[serde(default)]
    pub shapes: Option<shape::ShapeSearch>,
    /// Embedded Baum-Welch passes (thesis: 8).
    pub iterations: usize,
    /// Passes after each mixture split.
    #[serde(default = "default_mixture_iterations")]
    pub mixture_iterations: usize,
    /// How transcriptions are prepared (GARBAGE insertion, SIL at the ends).
    pub prep: TranscriptionPrep,
    /// How models start.
    pub init: InitMode,
    /// Variance floor as a fraction of the global variance.
    pub var_floor: f64,
    /// How a flat start sets apart the interchangeable states of ergodic
    /// models (GARBAGE): the thesis and HTK leave them identical
    /// ([`SymmetryBreak::Never`], also what model sets stored without this
    /// field were trained with); `grasplab train` splits them by k-means.
    #[serde(default = "no_symmetry_break")]
    pub symmetry: SymmetryBreak,
    /// Re-estimation settings.
    pub reest: ReestConfig,
    /// Decoding settings for recognition with these models.
    pub decode: DecodeConfig,
    /// The task grammar, in the thesis's notation. Empty: built from the
    /// classes the training transcriptions use ([`task::TrainedClasses`]),
    /// and stored here once trained.
    pub grammar: String,
    /// Recognise only these grasp classes (all must be trained); `None`: every
    /// trained grasp. Used when the grammar is built.
    #[serde(default)]
    pub classes: Option<Vec<String>>,
    /// Choose the insertion penalty on the training split after training
    /// (see [`tune_insertion_penalty`]); otherwise `decode.insertion_penalty`
    /// is used as given.
    #[serde(default)]
    pub tune_penalty: bool,
    /// At most this many training demonstrations are decoded per candidate
    /// penalty (spread over the split); the thesis experiments use 32 to stay
    /// fast, `grasplab train` the whole split.
    #[serde(default = "default_tuning_demos")]
    pub tuning_demos: usize,
    /// Per-user mean normalisation of the hand angles ([`user_norm`]): an
    /// empty one asks for it and training fits it; `None` (the thesis, and
    /// model sets stored without it) normalises nothing.
    #[serde(default)]
    pub user_norm: Option<user_norm::UserNorm>,
    /// A linear feature transform (PCA or LDA) applied after the
    /// normalisation ([`transform_choice`]): asked for without a fitted
    /// matrix, fitted at training. `None`: the features as they are.
    #[serde(default)]
    pub transform: Option<transform_choice::TransformChoice>,
    /// After decoding, move each recognised grasp's start to a contact onset
    /// near it ([`snap`]); model sets stored without this field do not.
    #[serde(default)]
    pub snap_to_contacts: bool,
    /// Set when these models were adapted to one user from another model set
    /// ([`adapt::adapt_to_user`]); model sets stored without it were trained.
    #[serde(default)]
    pub adapted: Option<adapt::Adaptation>,
}

fn no_symmetry_break() -> SymmetryBreak {
    SymmetryBreak::Never
}

fn default_tuning_demos() -> usize {
    TUNING_DEMOS
}

fn default_mixture_iterations() -> usize {
    4
}

impl TrainSpec {
    /// The thesis's system (4.4, 5.2.2): Ang+Tac features, 9 emitting states,
    /// 8 iterations from a flat start, GARBAGE inserted between grasp-release
    /// pairs, the thesis grammar.
    pub fn thesis() -> Self {
        Self::with_features(FeatureSet::AngTac)
    }

    /// The thesis's system with another feature preset.
    pub fn with_features(f: FeatureSet) -> Self {
        Self {
            features: f.config(),
            mask: None,
            topologies: TopologyConfig::with_states(9),
            mixtures: 1,
            mixture_overrides: std::collections::BTreeMap::new(),
            shapes: None,
            iterations: 8,
            mixture_iterations: default_mixture_iterations(),
            // GARBAGE also before the first grasp and after the last release:
            // the reach to the first object is garbage motion as much as the
            // moves between grasps. On the simulated thesis corpus (seed 1,
            // `grasplab train`) this raised multi-user Ang+Tac accuracy from
            // 54.8 % to 68.5 %, mostly by removing insertions at the reach.
            prep: TranscriptionPrep { garbage_at_ends: true, ..TranscriptionPrep::default() },
            init: InitMode::Flat,
            var_floor: 0.01,
            symmetry: SymmetryBreak::Never,
            reest: ReestConfig::default(),
            decode: DecodeConfig::default(),
            grammar: THESIS_GRAMMAR.to_string(),
            classes: None,
            tune_penalty: true,
            tuning_demos: TUNING_DEMOS,
            user_norm: None,
            transform: None,
            snap_to_contacts: false,
            adapted: None,
        }
    }
}

/// Candidate insertion penalties, doubling: frame log-likelihoods of glove
/// features are tens of nats, so useful penalties span zero to thousands.
pub const PENALTY_GRID: [f64; 6] = [0.0, -100.0, -200.0, -400.0, -800.0, -1600.0];

/// The thesis experiments decode at most this many training demonstrations
/// per candidate penalty.
pub const TUNING_DEMOS: usize = 32;

/// Chooses the insertion penalty that gives the best grasp accuracy on (a
/// spread-out subset of at most 32 of) the training demonstrations, the way HTK
/// users tune HVite's `-p`: test data is never looked at. Ties go to the
/// penalty closer to zero. Returns the penalty and its training accuracy.
/// The grid is searched from its strongest penalty towards zero and the
/// search stops after two candidates in a row are worse than the best.
pub fn tune_insertion_penalty(session: &Session, tm: &TrainedModels, train: &[&Demonstration]) -> Result<(f64, f64)> {
    let step = train.len().div_ceil(tm.spec.tuning_demos.max(1)).max(1);
    let subset: Vec<&Demonstration> = train.iter().step_by(step).copied().collect();
    let net = network(tm)?;
    let obs: Vec<ObsMatrix> = subset.par_iter().map(|d| features_of(session, d, &tm.spec)).collect::<Result<_>>()?;
    // From the strongest penalty towards zero: accuracy rises as insertions
    // go and falls once deletions come, so the search stops after two
    // candidates in a row do worse than the best. `>=` gives ties to the
    // penalty closer to zero.
    let mut best = (0.0, f64::NEG_INFINITY);
    let mut worse = 0;
    for &p in PENALTY_GRID.iter().rev() {
        let cfg = DecodeConfig { insertion_penalty: p, ..tm.spec.decode.clone() };
        let hyps: Vec<Vec<Segment>> = obs
            .par_iter()
            .zip(&subset)
            .map(|(o, d)| decode_demo(&tm.models, &net, o, d, &cfg).map(|d| d.segments))
            .collect::<Result<_, _>>()?;
        let acc = score(session, &subset, &hyps).counts.acc();
        if acc >= best.1 - 1e-9 {
            best = (p, acc.max(best.1));
            worse = 0;
        } else {
            worse += 1;
            if worse == 2 {
                break;
            }
        }
    }
    Ok(best)
}

/// A trained model set with what made it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainedModels {
    /// Its name in the session.
    pub name: String,
    /// The configuration.
    pub spec: TrainSpec,
    /// The models.
    pub models: ModelSet,
    /// The training report.
    pub report: TrainReport,
}

impl TrainedModels {
    /// The session record of these models.
    pub fn to_record(&self) -> Result<ModelSetRecord> {
        Ok(ModelSetRecord {
            name: self.name.clone(),
            config: serde_json::to_value(&self.spec)?,
            report: serde_json::to_value(&self.report)?,
            models: serde_json::to_value(&self.models)?,
        })
    }

    /// Models from a session record.
    pub fn from_record(r: &ModelSetRecord) -> Result<Self> {
        let spec: TrainSpec = serde_json::from_value(r.config.clone())
            .with_context(|| format!("model set {:?}: its configuration is not readable", r.name))?;
        let report: TrainReport = serde_json::from_value(r.report.clone())
            .with_context(|| format!("model set {:?}: its training report is not readable", r.name))?;
        let models: ModelSet = serde_json::from_value(r.models.clone())
            .with_context(|| format!("model set {:?}: its models are not readable", r.name))?;
        models.validate().map_err(|e| anyhow!("model set {:?}: {e}", r.name))?;
        Ok(Self { name: r.name.clone(), spec, models, report })
    }

    /// The named model set of a session.
    pub fn from_session(session: &Session, name: &str) -> Result<Self> {
        let r = session.model_sets.iter().find(|m| m.name == name).ok_or_else(|| {
            let names: Vec<&str> = session.model_sets.iter().map(|m| m.name.as_str()).collect();
            anyhow!(
                "the session has no model set {name:?} (it has: {})",
                if names.is_empty() { "none".to_string() } else { names.join(", ") }
            )
        })?;
        Self::from_record(r)
    }
}

/// The features of one demonstration under a spec.
/// With a fitted [`user_norm::UserNorm`] the hand angles are shifted by the
/// user's offset (estimated from the session's recordings of a user the
/// models never saw; [`user_norm::spec_for`] does that once for many).
pub fn features_of(session: &Session, demo: &Demonstration, spec: &TrainSpec) -> Result<ObsMatrix> {
    let mask = spec.mask.as_ref().unwrap_or(&session.mask);
    let cal = session.calibration_for(&demo.user);
    let mut obs = extract(demo, &session.profile, &cal, mask, &spec.features)?.obs;
    if let Some(norm) = spec.user_norm.as_ref().filter(|n| n.is_fitted()) {
        let offset = norm.offset_for(session, &demo.user, spec)?;
        norm.apply(&mut obs, &offset);
    }
    if let Some(t) = spec.transform.as_ref().and_then(|t| t.fitted.as_ref()) {
        obs = t.apply(&obs).with_context(|| format!("the feature transform on {}", demo.id))?;
    }
    Ok(obs)
}

/// The time-aligned segments of a demonstration to learn from or score
/// against: the corrected reference when there is one, else the simulator's
/// ground truth.
pub fn aligned_segments(demo: &Demonstration) -> Option<&[Segment]> {
    demo.reference.as_deref().or(demo.truth.as_deref())
}

/// Demonstrations by id, in the given order.
pub fn demos<'a>(session: &'a Session, ids: &[String]) -> Result<Vec<&'a Demonstration>> {
    ids.iter()
        .map(|id| session.demonstration(id).ok_or_else(|| anyhow!("no demonstration {id:?} in the session")))
        .collect()
}

/// Trains a model set on the given demonstrations.
pub fn train(
    session: &Session,
    train: &[&Demonstration],
    spec: &TrainSpec,
    name: &str,
    control: &Control<'_>,
) -> Result<(TrainedModels, bool)> {
    if train.is_empty() {
        bail!("no training demonstrations (is the train split empty, or does the filter match nothing?)");
    }
    // The normalisation is fitted once, on the whole training set, before
    // the shape search splits it.
    let fitted;
    let spec = match &spec.user_norm {
        Some(n) if !n.is_fitted() => {
            let mut s = spec.clone();
            s.user_norm = Some(user_norm::UserNorm::fit(session, train, spec)?);
            fitted = s;
            &fitted
        }
        _ => spec,
    };
    let transformed;
    let spec = match &spec.transform {
        Some(t) if t.fitted.is_none() => {
            let mut s = spec.clone();
            s.transform = Some(t.fit(session, train, spec)?);
            transformed = s;
            &transformed
        }
        _ => spec,
    };
    if let Some(search) = &spec.shapes {
        let (chosen, note) = shape::choose(session, train, spec, search, control)?;
        let (mut tm, cancelled, _) = train_shaped(session, train, &chosen, name, control, None)?;
        tm.report.notes.insert(0, note);
        return Ok((tm, cancelled));
    }
    let (tm, cancelled, _) = train_shaped(session, train, spec, name, control, None)?;
    Ok((tm, cancelled))
}

/// The single-Gaussian models of a training run before any mixture split,
/// with their report: what every component count of one shape starts from.
pub(crate) type SingleStage = (ModelSet, TrainReport);

/// The training examples of `train` with their features and the segments
/// `start` gives them.
fn examples_of<'a>(train: &[&'a Demonstration], obs: &'a [ObsMatrix], start: &'a recipe::Start) -> Vec<Example<'a>> {
    train
        .iter()
        .zip(obs)
        .enumerate()
        .map(|(k, (d, o))| Example { id: &d.id, obs: o, labels: &d.transcription, segments: start.segments(k, d) })
        .collect()
}

/// [`train`] with the shapes as the spec gives them. `single` is the
/// single-Gaussian stage of this shape on these demonstrations when a run
/// with another component count made it already: the mixture passes then
/// start from it, which is what a run of its own would do. Returns the
/// single-Gaussian stage too (`None` when cancelled before it was made).
fn train_shaped(
    session: &Session,
    train: &[&Demonstration],
    spec: &TrainSpec,
    name: &str,
    control: &Control<'_>,
    single: Option<&SingleStage>,
) -> Result<(TrainedModels, bool, Option<SingleStage>)> {
    let obs: Vec<ObsMatrix> = train.par_iter().map(|d| features_of(session, d, spec)).collect::<Result<Vec<_>>>()?;
    let input_notes = check_training_input(session, train, &obs, spec);
    let inv = &session.inventory;
    let resolved = recipe::resolve_start(session, train, spec);
    let realigned = match single {
        None => realigned_start(inv, spec, &examples_of(train, &obs, &resolved), &resolved, control)?,
        Some(_) => None,
    };
    let start = realigned.as_ref().unwrap_or(&resolved);
    let examples = examples_of(train, &obs, start);
    let (mut models, mut report) = match single {
        Some((m, r)) => (m.clone(), r.clone()),
        None => {
            let mut outcome = match start.mode {
                InitMode::Flat | InitMode::Auto => flat_trained(inv, spec, &examples, control)?,
                InitMode::Bootstrap => bootstrap(
                    inv,
                    &spec.topologies,
                    &examples,
                    spec.var_floor,
                    &spec.prep,
                    &spec.reest,
                    3,
                    spec.iterations,
                    control,
                )?,
            };
            let (Outcome::Done(_, r) | Outcome::Cancelled(_, r)) = &mut outcome;
            r.init = start.note.clone();
            r.notes.extend(start.notes.iter().cloned());
            match outcome {
                Outcome::Done(m, r) => (m, r),
                Outcome::Cancelled(m, r) => {
                    let tm = TrainedModels { name: name.to_string(), spec: spec.clone(), models: m, report: r };
                    return Ok((tm, true, None));
                }
            }
        }
    };
    let stage: SingleStage = (models.clone(), report.clone());
    // Components per model: the overrides, else the spec's count.
    let mut by_count: std::collections::BTreeMap<usize, Vec<String>> = std::collections::BTreeMap::new();
    for m in &models.models {
        let n = spec.mixture_overrides.get(&m.name).copied().unwrap_or(spec.mixtures);
        by_count.entry(n).or_default().push(m.name.clone());
    }
    by_count.remove(&1);
    if !by_count.is_empty() {
        let mut split = models.clone();
        for (n, names) in &by_count {
            split = split_mixtures(&split, *n, names);
        }
        let what: Vec<String> = by_count
            .iter()
            .map(|(n, names)| {
                if names.len() == models.models.len() {
                    format!("{n} components per state")
                } else {
                    format!("{n} components per state for {}", names.join(", "))
                }
            })
            .collect();
        match train_embedded(&split, &examples, &spec.prep, &spec.reest, spec.mixture_iterations, control)? {
            Outcome::Done(m, r) => {
                report.notes.push(format!("split to {}, then {} passes", what.join("; "), spec.mixture_iterations));
                report.iterations.extend(r.iterations.into_iter().map(|mut it| {
                    it.iteration += spec.iterations;
                    it
                }));
                models = m;
            }
            Outcome::Cancelled(_, _) => {
                let tm = TrainedModels { name: name.to_string(), spec: spec.clone(), models, report };
                return Ok((tm, true, Some(stage)));
            }
        }
    }
    // The engine floors variances and keeps unoccupied states, so this should
    // never fire; if it does, the caller must not store the models.
    models.validate().map_err(|e| {
        anyhow!("training produced invalid models ({e}); nothing was saved, the previous models are unchanged")
    })?;
    report.notes.extend(input_notes);
    report.notes.extend(rate_note(train));
    if let Some(norm) = spec.user_norm.as_ref().filter(|n| n.is_fitted()) {
        report.notes.push(norm.note());
    }
    if let Some(t) = &spec.transform {
        report.notes.push(t.note());
    }
    if spec.snap_to_contacts {
        let (onset, late) = if session.profile.pad_channels().is_empty() {
            ("the onset of the hand's hold (its posture coming to rest)", snap::MAX_LATE_HOLD_S)
        } else {
            ("the contact onset", snap::MAX_LATE_S)
        };
        report.notes.push(format!(
            "a recognised grasp starts at {onset} inside it or up to {:.0} ms before it, where the sensors show one",
            late * 1000.0
        ));
    }
    let mut tm = TrainedModels { name: name.to_string(), spec: spec.clone(), models, report };
    let (grammar, note) = task_grammar(session, train, spec)?;
    tm.spec.grammar = grammar;
    tm.report.notes.extend(note);
    if spec.tune_penalty {
        let (p, acc) = tune_insertion_penalty(session, &tm, train)?;
        tm.spec.decode.insertion_penalty = p;
        tm.report.notes.push(format!(
            "insertion penalty {p} chosen on {} training demonstrations (grasp accuracy {acc:.1}% there)",
            train.len().min(spec.tuning_demos)
        ));
    }
    Ok((tm, false, Some(stage)))
}

/// Recordings whose median sampling rates differ by more than this factor
/// are reported: the models count frames.
const RATE_SPREAD: f64 = 1.2;

/// A note when the training recordings were sampled at different rates (by
/// their median frame period): HMM durations and the deltas count frames, so
/// a grasp held for a second is twice as many frames at 120 Hz as at 60 Hz.
/// `None` when every rate is within [`RATE_SPREAD`] of the others.
pub fn rate_note(demos: &[&Demonstration]) -> Option<String> {
    let mut rates: Vec<f64> = demos
        .iter()
        .filter_map(|d| crate::data::timing::median_period(&d.timestamps))
        .filter(|p| *p > 0.0)
        .map(|p| 1.0 / p)
        .collect();
    rates.sort_by(f64::total_cmp);
    let (lo, hi) = (*rates.first()?, *rates.last()?);
    if hi <= RATE_SPREAD * lo {
        return None;
    }
    // Rates rounded to whole hertz, with how many recordings have each.
    let mut counts: Vec<(i64, usize)> = Vec::new();
    for r in &rates {
        let hz = r.round() as i64;
        match counts.last_mut() {
            Some((h, n)) if *h == hz => *n += 1,
            _ => counts.push((hz, 1)),
        }
    }
    let listed: Vec<String> = counts.iter().map(|(h, n)| format!("{h} Hz: {n}")).collect();
    Some(format!(
        "the training recordings were sampled at different rates ({}); the models count frames, so a grasp \
         lasts more frames in the faster ones (`grasplab import csv --resample HZ` imports at one rate)",
        listed.join(", ")
    ))
}

/// A flat start (HCompV) and the spec's embedded passes, ergodic states set
/// apart as the spec says.
fn flat_trained(
    inv: &crate::model::ClassInventory,
    spec: &TrainSpec,
    examples: &[Example<'_>],
    control: &Control<'_>,
) -> Result<Outcome> {
    let flat = FlatStartConfig { floor_fraction: spec.var_floor, ergodic: spec.symmetry.clone() };
    Ok(train_flat_start(inv, &spec.topologies, examples, &spec.prep, &flat, &spec.reest, spec.iterations, control)?)
}

/// Labels for a bootstrap where some trained models have few segments (a
/// grasp whose contacts no unmasked pad sees rarely gets contact labels):
/// those would keep the broad flat-start model, which then loses every
/// alignment to the sharp bootstrapped ones and is deleted in recognition.
/// They take instead their segments from a forced alignment of every
/// training demonstration with the models of a flat-start embedded training
/// over the same demonstrations; every other model keeps its labels (a
/// [`recipe::LabelSource::Realigned`] start, which the run bootstraps from).
/// Before, the flat-start models of the few-labelled classes were set beside
/// the bootstrapped ones, refined together and aligned: the broad ones
/// swallowed the reach before them; this is as accurate on the thesis corpus
/// (94.9 %), better on the gappy fingertip glove (76.7 -> 82.2 %) and skips
/// a bootstrap and eight passes. `None` when the start's labels cover every
/// model (or the run was cancelled: the caller's own training then stops).
fn realigned_start(
    inv: &crate::model::ClassInventory,
    spec: &TrainSpec,
    examples: &[Example<'_>],
    start: &recipe::Start,
    control: &Control<'_>,
) -> Result<Option<recipe::Start>> {
    use recipe::LabelSource;
    if start.mode != InitMode::Bootstrap
        || matches!(start.source, LabelSource::ReferenceOrTruth | LabelSource::Realigned | LabelSource::None)
    {
        return Ok(None);
    }
    // Occurrences of each model in the transcriptions and among the segments:
    // a model labelled in less than half of the occurrences the labelled
    // share would give it (a grasp whose contacts the pads mostly miss) is
    // trained from the flat start instead.
    // Measured against the share of demonstrations labelled at all: when
    // only 40 % of them have segments (contacts matched every grasp), a model
    // labelled in 40 % of its occurrences is covered as well as the labels go.
    let mut occurs: std::collections::BTreeMap<String, (usize, usize)> = std::collections::BTreeMap::new();
    for e in examples {
        for l in spec.prep.apply(e.labels, inv) {
            occurs.entry(l).or_default().0 += 1;
        }
        for seg in e.segments.unwrap_or_default() {
            occurs.entry(seg.label.clone()).or_default().1 += 1;
        }
    }
    let share = examples.iter().filter(|e| e.segments.is_some()).count() as f64 / examples.len().max(1) as f64;
    let uncovered: Vec<&String> = occurs
        .iter()
        .filter(|(_, &(n, labelled))| n > 0 && (labelled as f64) < 0.5 * share * n as f64)
        .map(|(m, _)| m)
        .collect();
    if uncovered.is_empty() {
        return Ok(None);
    }
    let no_segments: Vec<Example<'_>> = examples.iter().map(|e| Example { segments: None, ..*e }).collect();
    let Outcome::Done(fallback, _) = flat_trained(inv, spec, &no_segments, control)? else { return Ok(None) };
    let names: Vec<String> = uncovered
        .iter()
        .map(|m| {
            let (n, labelled) = occurs[*m];
            format!("{m} ({labelled} of {n})")
        })
        .collect();
    let note = format!(
        "labelled segments for few of the occurrences of {} (the labelled demonstrations are {:.0} % of the \
         training set): {} segments from a forced alignment with flat-start models trained on every training \
         demonstration, the other models theirs from the labels",
        names.join(", "),
        100.0 * share,
        if names.len() == 1 { "it takes its" } else { "they take their" }
    );
    // A forced alignment (HVite -a) with the flat-start models, trained
    // together as equals, places the uncovered models; every other model
    // keeps the segments of the labels. (Aligning with the labelled models'
    // sharp bootstraps beside the broad flat-start ones let the broad ones
    // swallow the reach before them.)
    let made: Vec<Option<Vec<Segment>>> = examples
        .par_iter()
        .map(|e| {
            let flat = force_align(&fallback, &spec.prep.apply(e.labels, inv), e.obs).ok().map(|d| d.segments);
            let mut segs: Vec<Segment> = e.segments.map(<[Segment]>::to_vec).unwrap_or_default();
            segs.retain(|s| !uncovered.contains(&&s.label));
            segs.extend(flat.unwrap_or_default().into_iter().filter(|s| uncovered.contains(&&s.label)));
            (!segs.is_empty()).then_some(segs)
        })
        .collect();
    let mut notes = start.notes.clone();
    notes.push(note);
    Ok(Some(recipe::Start {
        mode: InitMode::Bootstrap,
        source: LabelSource::Realigned,
        made,
        note: start.note.clone(),
        notes,
    }))
}

/// The grammar of a training run: the spec's when it has one (checked to name
/// only trained models), else built from the trained classes; with a note
/// saying which classes the network holds when it was built.
pub fn task_grammar(session: &Session, train: &[&Demonstration], spec: &TrainSpec) -> Result<(String, Option<String>)> {
    let inv = &session.inventory;
    let prepared: Vec<Vec<String>> = train.iter().map(|d| spec.prep.apply(&d.transcription, inv)).collect();
    let mut trained = task::TrainedClasses::from_transcriptions(inv, &prepared);
    if let Some(classes) = &spec.classes {
        trained.restrict(classes)?;
    }
    if !spec.grammar.trim().is_empty() {
        return Ok((spec.grammar.clone(), None));
    }
    let grammar = trained.grammar()?;
    let release =
        if trained.releases.is_empty() { "no release model".to_string() } else { trained.releases.join(", ") };
    let note = format!(
        "recognition network built from the {} trained grasp classes ({}; {release}){}",
        trained.grasps.len(),
        trained.grasps.join(", "),
        if trained.one_grasp_each {
            "; one grasp per recording, as every training transcription has (`--grammar FILE` for others)"
        } else {
            ""
        }
    );
    Ok((grammar, Some(note)))
}

/// Checks what the engine cannot judge on its own and returns notes for the
/// training report (each says what to do):
/// - feature dimensions that are constant over the whole training set (a dead
///   or unplugged sensor): they train, with the variance floor as their
///   variance, but then dominate every likelihood;
/// - grammar models no training transcription names: they keep their
///   flat-start parameters;
/// - demonstrations with fewer frames than their transcription's shortest
///   path through the models (9 frames per grasp model by default): the
///   engine skips them (when it must skip all, it fails with that advice).
pub fn check_training_input(
    session: &Session,
    train: &[&Demonstration],
    obs: &[ObsMatrix],
    spec: &TrainSpec,
) -> Vec<String> {
    let mut notes = Vec::new();
    let dim = obs.first().map_or(0, ObsMatrix::dim);
    let mask = spec.mask.as_ref().unwrap_or(&session.mask);
    let names = crate::data::features::feature_names(&spec.features, &session.profile, mask);
    let mut constant = Vec::new();
    for k in 0..dim {
        let mut values = obs.iter().flat_map(|o| o.frames().map(move |f| f[k]));
        if let Some(first) = values.next() {
            if values.all(|v| v == first) {
                let name = names.get(k).cloned().unwrap_or_else(|| format!("#{k}"));
                constant.push(format!("{name} (always {first})"));
            }
        }
    }
    if !constant.is_empty() {
        notes.push(format!(
            "{} feature{} constant over all {} training demonstrations: {}; a dead sensor? \
             mask it in the session (or record it again) so that recognition does not depend on it",
            constant.len(),
            if constant.len() == 1 { " is" } else { "s are" },
            train.len(),
            constant.join(", ")
        ));
    }
    // Models of the grammar that no transcription names.
    let inv = &session.inventory;
    let used: std::collections::BTreeSet<String> =
        train.iter().flat_map(|d| spec.prep.apply(&d.transcription, inv)).collect();
    let classes: Vec<&str> = inv.classes.iter().map(|c| c.name.as_str()).collect();
    if let Ok(g) = Grammar::parse(&spec.grammar, &classes) {
        let unseen: Vec<String> = g.main.models().into_iter().filter(|m| !used.contains(m)).collect();
        if !unseen.is_empty() {
            notes.push(format!(
                "no training demonstration of {}: {} keep{} the flat-start parameters and will be \
                 recognised by chance; record demonstrations of {} or remove {} from the grammar",
                unseen.join(", "),
                if unseen.len() == 1 { "it" } else { "they" },
                if unseen.len() == 1 { "s" } else { "" },
                if unseen.len() == 1 { "it" } else { "them" },
                if unseen.len() == 1 { "it" } else { "them" },
            ));
        }
    }
    // Demonstrations too short for their transcription (shortest path: one
    // frame per emitting state of a left-to-right model without skips).
    let probe = ModelSet::uniform(inv, &spec.topologies, &crate::model::Gaussian::new(vec![0.0], vec![1.0]));
    let short: Vec<String> = train
        .iter()
        .filter_map(|d| {
            let need: usize = spec
                .prep
                .apply(&d.transcription, inv)
                .iter()
                .filter_map(|l| probe.index_of(l).map(|i| probe.models[i].min_duration()))
                .fold(0usize, usize::saturating_add);
            (d.frame_count() < need).then(|| format!("{} ({} frames, needs {need})", d.id, d.frame_count()))
        })
        .collect();
    if !short.is_empty() {
        notes.push(format!(
            "{} demonstration{} shorter than {} transcription's minimum duration and will be skipped: {}; \
             use fewer emitting states (--states) or check the recordings",
            short.len(),
            if short.len() == 1 { " is" } else { "s are" },
            if short.len() == 1 { "its" } else { "their" },
            short.iter().take(10).cloned().collect::<Vec<_>>().join(", ")
        ));
    }
    notes
}

/// The decoding network of a model set's grammar.
pub fn network(tm: &TrainedModels) -> Result<Network> {
    let names: Vec<&str> = tm.models.models.iter().map(|m| m.name.as_str()).collect();
    let g = Grammar::parse(&tm.spec.grammar, &names).context("the model set's grammar")?;
    Ok(Network::compile(&g, &tm.models, LinkWeights::Flat)?)
}

/// Recognises demonstrations (in parallel); one result per demonstration.
///
/// A sensor dead in all of a user's recordings is left out of that user's
/// recognition ([`dead_sensors`]; [`dead_sensors::notes`] says which), as
/// in [`align`].
pub fn recognize(session: &Session, tm: &TrainedModels, demos: &[&Demonstration]) -> Result<Vec<Decoded>> {
    let net = network(tm)?;
    let spec = user_norm::spec_for(session, &tm.spec, demos)?;
    let marginal = dead_sensors::marginal_models(session, tm, demos);
    demos
        .par_iter()
        .map(|d| {
            let (models, obs) = dead_sensors::for_user(&marginal, &tm.models, &d.user, features_of(session, d, &spec)?);
            let mut out =
                decode_demo(models, &net, &obs, d, &tm.spec.decode).with_context(|| format!("recognising {}", d.id))?;
            if spec.snap_to_contacts {
                snap::snap_grasp_starts(session, &spec, d, &mut out.segments);
            }
            Ok(out)
        })
        .collect()
}

/// The longest missing time decoded for one gap (seconds): a clock jump or a
/// stream lost for minutes is not that much silence to fill.
pub const MAX_MISSING_S: f64 = 5.0;

/// Decodes one demonstration's features with its gaps as missing time
/// ([`decode_with_missing`]): on recordings without gaps, plain decoding.
pub fn decode_demo(
    models: &ModelSet,
    net: &Network,
    obs: &ObsMatrix,
    demo: &Demonstration,
    cfg: &DecodeConfig,
) -> Result<Decoded, DecodeError> {
    let missing = crate::data::timing::missing_frames(&demo.timestamps, MAX_MISSING_S);
    decode_with_missing(models, net, obs, &missing, cfg)
}

/// Forced alignment of each demonstration's transcription (prepared as for
/// training, so GARBAGE and SIL get their own segments).
pub fn align(session: &Session, tm: &TrainedModels, demos: &[&Demonstration]) -> Result<Vec<Decoded>> {
    let spec = user_norm::spec_for(session, &tm.spec, demos)?;
    let marginal = dead_sensors::marginal_models(session, tm, demos);
    demos
        .par_iter()
        .map(|d| {
            let (models, obs) = dead_sensors::for_user(&marginal, &tm.models, &d.user, features_of(session, d, &spec)?);
            let labels = tm.spec.prep.apply(&d.transcription, &tm.models.inventory);
            force_align(models, &labels, &obs).with_context(|| format!("aligning {}", d.id))
        })
        .collect()
}

/// Scores hypotheses against each demonstration's aligned segments (or its
/// transcription when it has none), as the thesis did: grasps only.
pub fn score(session: &Session, demos: &[&Demonstration], hyps: &[Vec<Segment>]) -> Evaluation {
    let refs: Vec<Option<&[Segment]>> = demos.iter().map(|d| aligned_segments(d)).collect();
    score_against(session, demos, hyps, &refs)
}

/// Scores hypotheses against the given reference tier of each demonstration
/// (its transcription, untimed, where `None`), with boundary offsets in
/// recorded time.
pub fn score_against(
    session: &Session,
    demos: &[&Demonstration],
    hyps: &[Vec<Segment>],
    refs: &[Option<&[Segment]>],
) -> Evaluation {
    let refs: Vec<(Vec<Segment>, bool)> = demos
        .iter()
        .zip(refs)
        .map(|(d, r)| match r {
            Some(s) => (s.to_vec(), true),
            None => (untimed(&d.transcription), false),
        })
        .collect();
    let utts: Vec<Utterance<'_>> = demos
        .iter()
        .zip(&refs)
        .zip(hyps)
        .map(|((d, (r, timed)), h)| Utterance {
            id: &d.id,
            reference: r,
            hypothesis: h,
            timed: *timed,
            times: Some(&d.timestamps),
        })
        .collect();
    let mut cfg = ScoreConfig::grasps_only(&session.inventory);
    cfg.frame_ms = session.profile.frame_rate_hz.recip() * 1000.0;
    evaluate(&utts, &cfg, &session.inventory)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::{simulate_session, CorpusConfig};

    #[test]
    fn recordings_at_different_rates_are_reported_and_one_rate_is_not() {
        let s = simulate_session(&CorpusConfig { demos_per_user: 2, ..CorpusConfig::small(5) }, "rates")
            .expect("simulates");
        let mut demos: Vec<Demonstration> = s.demonstrations.clone();
        assert_eq!(rate_note(&demos.iter().collect::<Vec<_>>()), None);
        // One recording at 50 Hz among 100 Hz ones.
        for t in &mut demos[0].timestamps {
            *t *= 2.0;
        }
        let note = rate_note(&demos.iter().collect::<Vec<_>>()).expect("a note");
        assert!(note.contains("50 Hz: 1") && note.contains(&format!("100 Hz: {}", demos.len() - 1)), "{note}");
        assert!(note.contains("--resample"), "{note}");
    }

    /// The shape search trains the single-Gaussian stage once per state
    /// count and starts each component count's mixture passes from it: the
    /// models must be those of a run of their own.
    #[test]
    fn a_shared_single_gaussian_stage_gives_the_models_of_a_run_of_its_own() {
        let cfg = CorpusConfig { demos_per_user: 4, train_per_user: 3, ..CorpusConfig::small(7) };
        let s = simulate_session(&cfg, "shared").expect("simulates");
        let train = s.train_demos();
        let mut spec = TrainSpec::thesis();
        spec.topologies = TopologyConfig::with_states(3);
        spec.iterations = 2;
        spec.mixture_iterations = 1;
        spec.tune_penalty = false;
        spec.grammar = String::new();
        spec.mixtures = 2;
        let control = Control::default();
        let (own, _, _) = train_shaped(&s, &train, &spec, "own", &control, None).expect("trains");
        let single = TrainSpec { mixtures: 1, ..spec.clone() };
        let (_, _, stage) = train_shaped(&s, &train, &single, "single", &control, None).expect("trains");
        let stage = stage.expect("the single-Gaussian stage");
        let (shared, _, _) = train_shaped(&s, &train, &spec, "shared", &control, Some(&stage)).expect("trains");
        assert!(own.models.models.iter().all(|m| m.states.iter().all(|st| st.len() == 2)));
        assert_eq!(own.models, shared.models);
        assert_eq!(own.report.iterations.len(), shared.report.iterations.len());
    }
}
