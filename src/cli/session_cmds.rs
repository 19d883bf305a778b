//! The session subcommands: `simulate`, `train`, `recognize`, `align`, `evaluate`.

use super::progress::TrainProgress;
use crate::data::timing::span_times;
use crate::data::{FeatureSet, RecognitionResult, Session};
use crate::experiment::report;
use crate::model::decode::Decoded;
use crate::model::train::Control;
use crate::model::{Topology, TopologyConfig};
use crate::pipeline::{self, InitMode, TrainSpec, TrainedModels};
use crate::sim::{simulate_session, CorpusConfig};
use anyhow::{bail, Context, Result};
use std::path::PathBuf;
use std::time::Instant;

/// Which demonstrations to work on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SplitChoice {
    /// The training split.
    Train,
    /// The test split.
    Test,
    /// Every demonstration.
    All,
}

/// `grasplab simulate`.
#[derive(Debug, Clone, clap::Args)]
pub struct SimulateArgs {
    /// The session folder to write (created; must not hold a session unless --force).
    #[arg(long)]
    pub out: PathBuf,
    /// Users.
    #[arg(long, default_value_t = 4)]
    pub users: usize,
    /// Demonstrations per user.
    #[arg(long, default_value_t = 56)]
    pub demos: usize,
    /// Training demonstrations per user (the rest test).
    #[arg(long, default_value_t = 28)]
    pub train: usize,
    /// Random seed: the same seed gives the same session.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// No sensor degradation (and so no sensor mask).
    #[arg(long)]
    pub no_degradation: bool,
    /// Overwrite an existing session, or write into a folder that holds other files.
    #[arg(long)]
    pub force: bool,
    /// The glove: the thesis's CyberGlove with 16 pads, two bend sensors per
    /// digit with a force sensor on each fingertip, or the bend sensors alone.
    #[arg(long, value_enum, default_value = "thesis")]
    pub glove: GloveChoice,
    /// Grasp classes the tasks draw from (comma-separated Kamakura names;
    /// default: all 14).
    #[arg(long, value_delimiter = ',')]
    pub classes: Vec<String>,
    /// Grasps per demonstration.
    #[arg(long, default_value_t = 3)]
    pub grasps: usize,
    /// What real gloves do: contact sensors resting at 10-30 % of their range,
    /// one stuck channel, drift, users 20-30 deg apart per joint.
    #[arg(long)]
    pub real_glove: bool,
    /// A driver that pauses 0.3-1 s every 1-2 s (about 30 % of the time missing).
    #[arg(long)]
    pub gaps: bool,
    /// One recording per grasp instead of one per task.
    #[arg(long)]
    pub per_grasp_files: bool,
    /// Recordings end while the last grasp is held (no release).
    #[arg(long)]
    pub no_release: bool,
}

/// The simulated gloves, on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum GloveChoice {
    /// The thesis's 18-sensor CyberGlove over 16 capacitive pads.
    Thesis,
    /// Two bend sensors per digit and a force-sensing resistor per fingertip.
    BendTip,
    /// Two bend sensors per digit, no contact sensors.
    Bend,
}

/// Runs `simulate`.
pub fn simulate(a: &SimulateArgs) -> Result<()> {
    super::checks::output_folder("--out", &a.out, false, a.force)?;
    if a.users == 0 || a.demos == 0 {
        bail!("--users and --demos must be at least 1");
    }
    if a.grasps == 0 {
        bail!("--grasps must be at least 1");
    }
    let mut classes = Vec::new();
    for c in &a.classes {
        match crate::sim::postures::GRASPS.iter().find(|g| g.eq_ignore_ascii_case(c)) {
            Some(g) => classes.push(*g),
            None => bail!(
                "--classes: the simulator has no grasp {c:?} (it has: {})",
                crate::sim::postures::GRASPS.join(", ")
            ),
        }
    }
    let glove = match a.glove {
        GloveChoice::Thesis => crate::sim::GloveLayout::Thesis,
        GloveChoice::BendTip => crate::sim::GloveLayout::BendTip,
        GloveChoice::Bend => crate::sim::GloveLayout::Bend,
    };
    let mut artefacts =
        if a.real_glove { crate::sim::GloveArtefacts::real_glove() } else { crate::sim::GloveArtefacts::none() };
    artefacts.gaps = a.gaps.then(crate::sim::StreamGaps::flaky_driver);
    artefacts.per_grasp_files = a.per_grasp_files;
    artefacts.no_release = a.no_release;
    let thesis_glove = glove == crate::sim::GloveLayout::Thesis;
    let cfg = CorpusConfig {
        users: a.users,
        demos_per_user: a.demos,
        train_per_user: a.train.min(a.demos),
        grasps_per_demo: a.grasps,
        // The fragile pads that degrade are the thesis glove's.
        degradation: !a.no_degradation && thesis_glove,
        loose_user: (a.users >= 4).then_some(3),
        careful_user: (a.users >= 3).then_some(2),
        glove,
        classes: if classes.is_empty() { crate::sim::postures::GRASPS.to_vec() } else { classes },
        artefacts,
        ..CorpusConfig::thesis(a.seed)
    };
    let start = Instant::now();
    let name = a.out.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_else(|| "simulated".into());
    let session = simulate_session(&cfg, &name)?;
    session.save(&a.out)?;
    let frames: usize = session.demonstrations.iter().map(|d| d.frame_count()).sum();
    println!(
        "simulated {} users x {} demonstrations ({} frames, {:.0} s of recording) into {} in {:.2} s",
        a.users,
        a.demos,
        frames,
        session.demonstrations.iter().map(|d| d.duration()).sum::<f64>(),
        a.out.display(),
        start.elapsed().as_secs_f64()
    );
    println!(
        "split: {} train, {} test; masked sensors: {}",
        session.split.train.len(),
        session.split.test.len(),
        session.mask.names().collect::<Vec<_>>().join(", ")
    );
    Ok(())
}

/// `grasplab train`.
#[derive(Debug, Clone, clap::Args)]
pub struct TrainArgs {
    /// The session folder.
    #[arg(long)]
    pub session: PathBuf,
    /// A name for the model set (stored in the session).
    #[arg(long, default_value = "models")]
    pub name: String,
    /// Replace a model set of the same name (otherwise refused).
    #[arg(long)]
    pub replace: bool,
    /// Train only on these users (default: all).
    #[arg(long)]
    pub user: Vec<String>,
    /// How to train.
    #[command(flatten)]
    pub opts: TrainOptions,
}

/// The training options `train` and `crossval` share.
#[derive(Debug, Clone, clap::Args)]
pub struct TrainOptions {
    /// Feature preset; `auto` follows the glove: Ang+AngDiff+Tac when the
    /// profile has unmasked tactile or pressure channels, else Ang+AngDiff.
    #[arg(long, value_enum, default_value = "auto")]
    pub features: FeatureChoice,
    /// Emitting states of grasp, release and garbage models. Default: 5 or 9,
    /// whichever recognises held-out training demonstrations better.
    #[arg(long)]
    pub states: Option<usize>,
    /// Emitting states of the silence model.
    #[arg(long, default_value_t = 3)]
    pub silence_states: usize,
    /// Let left-to-right models skip a state.
    #[arg(long)]
    pub skips: bool,
    /// Gaussian components per state. Default: 1 or 2, chosen with the
    /// states on held-out training demonstrations.
    #[arg(long)]
    pub mixtures: Option<usize>,
    /// Embedded Baum-Welch passes.
    #[arg(long, default_value_t = 8)]
    pub iterations: usize,
    /// Do not insert GARBAGE between grasp-release pairs (thesis 5.3.3's "clean labels").
    #[arg(long)]
    pub no_garbage: bool,
    /// Insert GARBAGE only between grasp-release pairs, not also before the
    /// first grasp and after the last release.
    #[arg(long)]
    pub no_garbage_at_ends: bool,
    /// How models start: `auto` bootstraps from the training demonstrations'
    /// reference labels when at least half have them, else from segments made
    /// from their tactile contacts when the glove has pads, else starts flat.
    #[arg(long, value_enum, default_value = "auto")]
    pub init: InitChoice,
    /// Recognise only these grasp classes (comma-separated or repeated; each
    /// must occur in the training transcriptions). Default: every grasp class
    /// the training demonstrations show.
    #[arg(long, value_delimiter = ',')]
    pub classes: Vec<String>,
    /// The task grammar (a file in the notation of the README's "Task
    /// grammars"); it may name only models the training demonstrations show.
    /// Default: built from the trained classes.
    #[arg(long, value_name = "FILE")]
    pub grammar: Option<PathBuf>,
    /// Leave the session's sensor mask off (use every sensor).
    #[arg(long)]
    pub no_mask: bool,
    /// Do not normalise the hand angles per user (by default each user's mean
    /// posture is moved onto the training users' mean: hands differ by a
    /// constant offset per joint).
    #[arg(long)]
    pub no_user_norm: bool,
    /// A linear feature transform fitted on the training split and stored
    /// with the models: `lda` (needs reference labels or contacts; the
    /// within-class covariance made the identity, for classes that diagonal
    /// Gaussians cannot separate) or `pca`.
    #[arg(long, value_enum, default_value = "none")]
    pub transform: TransformArg,
    /// Dimensions the transform keeps (default: all).
    #[arg(long, value_name = "K")]
    pub transform_dims: Option<usize>,
    /// Forward-backward pruning beam (default: none).
    #[arg(long)]
    pub beam: Option<f64>,
    /// Do not choose the insertion penalty on the training split; decode
    /// with this penalty instead (0 = HVite's default).
    #[arg(long, allow_hyphen_values = true)]
    pub penalty: Option<f64>,
}

/// Feature transforms, on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum TransformArg {
    /// The features as they are.
    None,
    /// Principal components.
    Pca,
    /// Linear discriminant analysis.
    Lda,
}

/// How models start, on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum InitChoice {
    /// From reference labels, or labels made from contacts, where there are
    /// any; else flat.
    Auto,
    /// From transcriptions only: flat start, then embedded Baum-Welch (thesis 4.4.4).
    Flat,
    /// From time-aligned segments (corrected reference labels, or the
    /// simulator's ground truth when there are none): HInit, HRest, then
    /// embedded training.
    Bootstrap,
}

impl From<InitChoice> for InitMode {
    fn from(c: InitChoice) -> Self {
        match c {
            InitChoice::Auto => InitMode::Auto,
            InitChoice::Flat => InitMode::Flat,
            InitChoice::Bootstrap => InitMode::Bootstrap,
        }
    }
}

/// The feature presets on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum FeatureChoice {
    /// Chosen from the glove's channels (see `grasplab train --help`).
    Auto,
    /// Joint angles.
    Ang,
    /// Tactile pads and their maximum.
    Tac,
    /// Angles, pads and the maximum.
    AngTac,
    /// Angles, their deltas, pads and the maximum.
    AngAngdiffTac,
    /// Angles and their deltas (gloves without tactile sensors).
    AngAngdiff,
}

impl FeatureChoice {
    /// The preset, `None` for `auto`.
    pub fn preset(self) -> Option<FeatureSet> {
        match self {
            FeatureChoice::Auto => None,
            FeatureChoice::Ang => Some(FeatureSet::Ang),
            FeatureChoice::Tac => Some(FeatureSet::Tac),
            FeatureChoice::AngTac => Some(FeatureSet::AngTac),
            FeatureChoice::AngAngdiffTac => Some(FeatureSet::AngAngDiffTac),
            FeatureChoice::AngAngdiff => Some(FeatureSet::AngAngDiff),
        }
    }
}

fn load(path: &PathBuf) -> Result<Session> {
    Ok(Session::load(path)?)
}

fn pick<'a>(s: &'a Session, split: SplitChoice, users: &[String]) -> Vec<&'a crate::data::Demonstration> {
    let ids: Vec<&String> = match split {
        SplitChoice::Train => s.split.train.iter().collect(),
        SplitChoice::Test => s.split.test.iter().collect(),
        SplitChoice::All => s.demonstrations.iter().map(|d| &d.id).collect(),
    };
    ids.into_iter()
        .filter_map(|id| s.demonstration(id))
        .filter(|d| users.is_empty() || users.contains(&d.user))
        .collect()
}

/// The training configuration the options describe, for `demos` of `session`
/// (the grammar file is checked against the classes they show).
pub fn spec_from(o: &TrainOptions, session: &Session, demos: &[&crate::data::Demonstration]) -> Result<TrainSpec> {
    if o.states == Some(0) || o.silence_states == 0 || o.mixtures == Some(0) {
        bail!("--states, --silence-states and --mixtures must be at least 1");
    }
    if o.iterations == 0 {
        bail!("--iterations must be at least 1");
    }
    if let Some(p) = o.penalty {
        super::checks::finite("--penalty", p)?;
    }
    if let Some(b) = o.beam {
        super::checks::positive("--beam", b)?;
    }
    let mask = if o.no_mask { crate::data::SensorMask::none() } else { session.mask.clone() };
    let features = match o.features.preset() {
        Some(f) => f,
        None => {
            let (f, why) = pipeline::recipe::features_for(session, &mask);
            eprintln!("note: {why}");
            f
        }
    };
    // The grammar is built from the trained classes unless a file gives it.
    let mut spec = pipeline::recipe::default_spec(features, mask);
    if !o.classes.is_empty() {
        spec.classes = Some(o.classes.clone());
    }
    let states = o.states.unwrap_or(9);
    let mut topo = TopologyConfig::with_states(states);
    topo.silence = Topology::LeftToRight { states: o.silence_states, skip: o.skips };
    if o.skips {
        topo.grasp = Topology::LeftToRight { states, skip: true };
        topo.release = Topology::LeftToRight { states, skip: true };
    }
    spec.topologies = topo;
    spec.mixtures = o.mixtures.unwrap_or(1);
    // What is not given is chosen per model on held-out training demonstrations.
    spec.shapes = if o.states.is_none() || o.mixtures.is_none() {
        let search = pipeline::shape::ShapeSearch::default();
        Some(pipeline::shape::ShapeSearch {
            states: o.states.map_or(search.states, |n| vec![n]),
            mixtures: o.mixtures.map_or(search.mixtures, |n| vec![n]),
            ..search
        })
    } else {
        None
    };
    spec.iterations = o.iterations;
    spec.prep.garbage_between_pairs = !o.no_garbage;
    spec.prep.garbage_at_ends = !o.no_garbage_at_ends && !o.no_garbage;
    spec.init = o.init.into();
    if o.no_user_norm {
        spec.user_norm = None;
    }
    if o.transform_dims == Some(0) {
        bail!("--transform-dims must be at least 1");
    }
    spec.transform = match o.transform {
        TransformArg::None => {
            if o.transform_dims.is_some() {
                bail!("--transform-dims needs --transform pca or --transform lda");
            }
            None
        }
        TransformArg::Pca => Some(pipeline::transform_choice::TransformChoice::new(
            crate::model::transform::TransformKind::Pca,
            o.transform_dims,
        )),
        TransformArg::Lda => Some(pipeline::transform_choice::TransformChoice::new(
            crate::model::transform::TransformKind::Lda,
            o.transform_dims,
        )),
    };
    spec.reest.beam = o.beam;
    if let Some(p) = o.penalty {
        spec.tune_penalty = false;
        spec.decode.insertion_penalty = p;
    }
    if let Some(path) = &o.grammar {
        let text = std::fs::read_to_string(path).with_context(|| format!("reading the grammar {}", path.display()))?;
        let inv = &session.inventory;
        let used: Vec<String> = demos.iter().flat_map(|d| spec.prep.apply(&d.transcription, inv)).collect();
        let trained = pipeline::task::TrainedClasses::from_labels(inv, &used);
        spec.grammar = pipeline::task::check_grammar(&text, &path.display().to_string(), inv, &trained)?;
    }
    Ok(spec)
}

/// Runs `train`.
pub fn train(a: &TrainArgs) -> Result<()> {
    super::checks::model_set_name(&a.name)?;
    let mut session = load(&a.session)?;
    if !a.replace && session.model_sets.iter().any(|m| m.name == a.name) {
        bail!("the session already has a model set {:?}; choose another --name or add --replace", a.name);
    }
    let demos = pick(&session, SplitChoice::Train, &a.user);
    let spec = spec_from(&a.opts, &session, &demos)?;
    // The session must be able to take the models before minutes of
    // training, not after (a generous size: every class, 9 states, two
    // components, features twice the channels).
    let classes = session.inventory.classes.len() as u64 + 3;
    let dims = 2 * session.profile.channel_count() as u64;
    crate::data::store::preflight::check_writable(
        &a.session,
        crate::data::store::preflight::model_set_bytes(classes, 9, dims, 2),
    )?;
    let frames: usize = demos.iter().map(|d| d.frame_count()).sum();
    eprintln!("training {:?} on {} demonstrations ({} frames)", a.name, demos.len(), frames);
    let bar = TrainProgress::new(spec.iterations, demos.len());
    let start = Instant::now();
    let progress = |p| bar.update(p);
    let (tm, cancelled) =
        pipeline::train(&session, &demos, &spec, &a.name, &Control { progress: Some(&progress), cancel: None })?;
    bar.finish();
    if cancelled {
        bail!("training was cancelled");
    }
    print!("{}", report::training_report(&tm.report));
    println!("trained in {:.2} s", start.elapsed().as_secs_f64());
    let record = tm.to_record()?;
    session.model_sets.retain(|m| m.name != a.name);
    session.model_sets.push(record);
    session.save(&a.session)?;
    println!("saved model set {:?} in {}", a.name, a.session.display());
    Ok(())
}

/// `grasplab recognize`.
#[derive(Debug, Clone, clap::Args)]
pub struct RecognizeArgs {
    /// The session folder.
    #[arg(long)]
    pub session: PathBuf,
    /// The model set to use.
    #[arg(long, default_value = "models")]
    pub models: String,
    /// Which demonstrations.
    #[arg(long, value_enum, default_value = "test")]
    pub split: SplitChoice,
    /// Only these users.
    #[arg(long)]
    pub user: Vec<String>,
    /// Insertion penalty (log score added per model entered; negative discourages insertions).
    #[arg(long, allow_hyphen_values = true)]
    pub penalty: Option<f64>,
    /// Decoding beam (default: none).
    #[arg(long)]
    pub beam: Option<f64>,
    /// Print the hypotheses only, without storing them in the session.
    #[arg(long)]
    pub dry_run: bool,
    /// For each demonstration use the set adapted from --models to its user
    /// (`grasplab adapt`) when there is one, else --models itself; hypotheses
    /// are stored under the set that made them.
    #[arg(long)]
    pub adapted: bool,
}

/// The model set each demonstration is recognised or scored with: with
/// `adapted`, the set adapted from `models` to its user when the session has
/// one, else `models`. With `print`, says which set serves which user.
fn sets_for(
    session: &Session,
    models: &str,
    demos: &[&crate::data::Demonstration],
    adapted: bool,
    print: bool,
) -> Vec<String> {
    let mut said = std::collections::BTreeMap::new();
    let sets: Vec<String> = demos
        .iter()
        .map(|d| {
            let set = if adapted {
                pipeline::adapt::adapted_set_for(session, models, &d.user).unwrap_or(models).to_string()
            } else {
                models.to_string()
            };
            said.entry(d.user.clone()).or_insert_with(|| set.clone());
            set
        })
        .collect();
    if adapted && print {
        for (user, set) in &said {
            if set == models {
                println!("{user}: {models:?} (no set adapted from it for this user)");
            } else {
                println!("{user}: {set:?} (adapted from {models:?})");
            }
        }
    }
    sets
}

/// Segments as `LABEL[start-end]` in recorded seconds from the first frame.
pub(crate) fn hyp_text(d: &Decoded, ts: &[f64], nominal: f64) -> String {
    d.segments
        .iter()
        .map(|s| {
            let (a, b) = span_times(ts, s.start, s.end, nominal);
            format!("{}[{a:.2}-{b:.2}]", s.label)
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// Runs `recognize`.
pub fn recognize(a: &RecognizeArgs) -> Result<()> {
    if let Some(p) = a.penalty {
        super::checks::finite("--penalty", p)?;
    }
    if let Some(b) = a.beam {
        super::checks::positive("--beam", b)?;
    }
    let mut session = load(&a.session)?;
    let demos = pick(&session, a.split, &a.user);
    let sets = sets_for(&session, &a.models, &demos, a.adapted, true);
    let mut names: Vec<&String> = sets.iter().collect();
    names.sort();
    names.dedup();
    let mut loaded = std::collections::BTreeMap::new();
    for n in std::iter::once(&a.models).chain(names) {
        let mut tm = TrainedModels::from_session(&session, n)?;
        if let Some(p) = a.penalty {
            tm.spec.decode.insertion_penalty = p;
        }
        if a.beam.is_some() {
            tm.spec.decode.beam = a.beam;
        }
        loaded.insert(n.clone(), tm);
    }
    if !a.dry_run {
        // Hypotheses are small: segments of a few dozen bytes each.
        let segments: u64 = demos.iter().map(|d| d.transcription.len() as u64 * 4 + 8).sum();
        crate::data::store::preflight::check_writable(&a.session, segments * 64)?;
    }
    let start = Instant::now();
    let mut hyps: Vec<Option<Decoded>> = vec![None; demos.len()];
    for (name, tm) in &loaded {
        let idx: Vec<usize> = (0..demos.len()).filter(|&i| &sets[i] == name).collect();
        let these: Vec<&crate::data::Demonstration> = idx.iter().map(|&i| demos[i]).collect();
        for note in
            pipeline::dead_sensors::notes(&session, &pipeline::dead_sensors::dead_for_users(&session, tm, &these))
        {
            eprintln!("note: {note}");
        }
        for (i, h) in idx.into_iter().zip(pipeline::recognize(&session, tm, &these)?) {
            hyps[i] = Some(h);
        }
    }
    let hyps: Vec<Decoded> = hyps.into_iter().flatten().collect();
    let secs = start.elapsed().as_secs_f64();
    let nominal = 1.0 / session.profile.frame_rate_hz;
    for (d, h) in demos.iter().zip(&hyps) {
        println!("{}: {}", d.id, hyp_text(h, &d.timestamps, nominal));
    }
    let frames: usize = demos.iter().map(|d| d.frame_count()).sum();
    println!("recognised {} demonstrations ({} frames) in {:.2} s", demos.len(), frames, secs);
    if a.dry_run {
        return Ok(());
    }
    let ids: Vec<String> = demos.iter().map(|d| d.id.clone()).collect();
    // Only each demonstration's own (demonstration, set) result is replaced:
    // another set's hypotheses of it stay.
    session.results.retain(|r| !ids.iter().zip(&sets).any(|(id, set)| &r.demo == id && &r.model_set == set));
    for ((d, h), set) in ids.iter().zip(hyps).zip(&sets) {
        session.results.push(RecognitionResult { model_set: set.clone(), demo: d.clone(), segments: h.segments });
    }
    for (id, set) in ids.iter().zip(&sets) {
        let segs = session.results.iter().find(|r| &r.model_set == set && &r.demo == id).map(|r| r.segments.clone());
        if let (Some(d), Some(segments)) = (session.demonstrations.iter_mut().find(|d| &d.id == id), segs) {
            d.hypothesis = Some(crate::data::Hypothesis { model_set: set.clone(), segments });
        }
    }
    session.save(&a.session)?;
    let mut names = sets.clone();
    names.sort();
    names.dedup();
    let names: Vec<String> = names.iter().map(|n| format!("{n:?}")).collect();
    println!("stored the hypotheses of {} in {}", names.join(", "), a.session.display());
    Ok(())
}

/// `grasplab align`.
#[derive(Debug, Clone, clap::Args)]
pub struct AlignArgs {
    /// The session folder.
    #[arg(long)]
    pub session: PathBuf,
    /// The model set to align with.
    #[arg(long, default_value = "models")]
    pub models: String,
    /// Which demonstrations.
    #[arg(long, value_enum, default_value = "all")]
    pub split: SplitChoice,
    /// Only this demonstration.
    #[arg(long)]
    pub demo: Option<String>,
    /// Store the alignments as the demonstrations' reference labels (starting
    /// boundaries for hand correction). Existing references are kept unless --overwrite.
    #[arg(long)]
    pub write_reference: bool,
    /// Replace existing reference labels.
    #[arg(long)]
    pub overwrite: bool,
}

/// Runs `align`.
pub fn align(a: &AlignArgs) -> Result<()> {
    let mut session = load(&a.session)?;
    let tm = TrainedModels::from_session(&session, &a.models)?;
    let demos: Vec<_> = match &a.demo {
        Some(id) => vec![session.demonstration(id).with_context(|| format!("no demonstration {id:?}"))?],
        None => pick(&session, a.split, &[]),
    };
    let aligned = pipeline::align(&session, &tm, &demos)?;
    let nominal = 1.0 / session.profile.frame_rate_hz;
    for (d, al) in demos.iter().zip(&aligned) {
        println!("{}:", d.id);
        for s in &al.segments {
            let (t0, t1) = span_times(&d.timestamps, s.start, s.end, nominal);
            println!("  {t0:>8.2} {t1:>8.2}  {:<8} {:>12.3}", s.label, s.score);
        }
    }
    if a.write_reference {
        let ids: Vec<String> = demos.iter().map(|d| d.id.clone()).collect();
        let mut written = 0;
        for (id, al) in ids.iter().zip(aligned) {
            if let Some(d) = session.demonstrations.iter_mut().find(|d| &d.id == id) {
                if d.reference.is_none() || a.overwrite {
                    d.reference = Some(al.segments);
                    written += 1;
                }
            }
        }
        session.save(&a.session)?;
        println!("wrote reference labels of {written} demonstrations");
    }
    Ok(())
}

/// `grasplab evaluate`.
#[derive(Debug, Clone, clap::Args)]
pub struct EvaluateArgs {
    /// The session folder.
    #[arg(long)]
    pub session: PathBuf,
    /// The model set whose stored hypotheses are scored.
    #[arg(long, default_value = "models")]
    pub models: String,
    /// Which demonstrations.
    #[arg(long, value_enum, default_value = "test")]
    pub split: SplitChoice,
    /// Print the confusion matrix.
    #[arg(long)]
    pub confusion: bool,
    /// Print every error.
    #[arg(long)]
    pub errors: bool,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
    /// What to score against: `reference` (the reference labels, else the
    /// simulator's truth: the default), `truth`, `transcription` (untimed), or
    /// a tier file (.eaf, .TextGrid, .lab; for one demonstration, see --demo),
    /// a folder of them named `<id>.eaf`, `<id>.TextGrid` or `<id>.lab`, or a
    /// label sheet (.csv, .tsv, .txt: one row per labelled interval of any
    /// recording, see `grasplab import tiers`).
    #[arg(long, value_name = "TIER|PATH", default_value = "reference")]
    pub reference: String,
    /// The tier to read from EAF/TextGrid files or a label sheet with a tier
    /// column given with --reference.
    #[arg(long, value_name = "NAME", default_value = "reference")]
    pub tier: String,
    /// Only this demonstration.
    #[arg(long, value_name = "ID")]
    pub demo: Option<String>,
    /// Score each demonstration's hypothesis from the set adapted from
    /// --models to its user when there is one (`grasplab adapt`, then
    /// `recognize --adapted`), else from --models.
    #[arg(long)]
    pub adapted: bool,
}

/// The reference tier each demonstration is scored against (`None`: its
/// transcription, untimed).
fn references_for(
    session: &Session,
    demos: &[&crate::data::Demonstration],
    choice: &str,
    tier: &str,
) -> Result<Vec<Option<Vec<crate::model::Segment>>>> {
    use crate::ingest::tiers::{format_of, read_tier_file, reference_from_tiers, TierFormat};
    match choice {
        "reference" => return Ok(demos.iter().map(|d| pipeline::aligned_segments(d).map(<[_]>::to_vec)).collect()),
        "truth" => {
            if let Some(d) = demos.iter().find(|d| d.truth.is_none()) {
                let hint = if std::path::Path::new("truth").exists() {
                    "; for the files in ./truth, give --reference ./truth"
                } else {
                    ""
                };
                bail!("demonstration {} has no truth tier (only simulated sessions have one){hint}", d.id);
            }
            return Ok(demos.iter().map(|d| d.truth.clone()).collect());
        }
        "transcription" => return Ok(vec![None; demos.len()]),
        _ => {}
    }
    let path = PathBuf::from(choice);
    if !path.exists() {
        bail!("--reference {choice}: not reference, truth, transcription, nor an existing file or folder");
    }
    // A label sheet holds many recordings: read it once, take each one's rows.
    if path.is_file() && format_of(&path, None).ok() == Some(TierFormat::Sheet) {
        let sheet = crate::formats::label_sheet::read_label_sheet_file(&path)?;
        if !sheet.has_recordings && demos.len() != 1 {
            bail!(
                "{}: the sheet has no recording column (file, demo, recording or trial), so it labels one \
                 recording: add --demo ID",
                path.display()
            );
        }
        if sheet.has_tiers && !sheet.tiers().iter().any(|t| t == tier) {
            bail!(
                "{}: no tier {tier:?} (it has: {}); choose one with --tier",
                path.display(),
                sheet.tiers().join(", ")
            );
        }
        let name = path.display().to_string();
        return demos
            .iter()
            .map(|d| {
                let tiers = crate::ingest::tiers::sheet_tiers(session, d, &sheet)?;
                let (segs, notes) = reference_from_tiers(session, d, tiers, TierFormat::Sheet, tier, &name)?;
                for note in notes {
                    eprintln!("note: {}: {note}", d.id);
                }
                Ok(Some(segs))
            })
            .collect();
    }
    let file_for = |d: &crate::data::Demonstration| -> Result<PathBuf> {
        if path.is_file() {
            if demos.len() != 1 {
                bail!("{}: one tier file scores one demonstration; add --demo ID or give a folder", path.display());
            }
            return Ok(path.clone());
        }
        ["eaf", "TextGrid", "textgrid", "lab"]
            .iter()
            .map(|ext| path.join(format!("{}.{ext}", d.id)))
            .find(|p| p.is_file())
            .with_context(|| {
                format!("{}: no {}.eaf, .TextGrid or .lab for demonstration {}", path.display(), d.id, d.id)
            })
    };
    demos
        .iter()
        .map(|d| {
            let file = file_for(d)?;
            let format = format_of(&file, None)?;
            let tiers = read_tier_file(session, d, &file, format)?;
            let (segs, notes) = reference_from_tiers(session, d, tiers, format, tier, &file.display().to_string())?;
            for note in notes {
                eprintln!("note: {note}");
            }
            Ok(Some(segs))
        })
        .collect()
}

/// Runs `evaluate`.
pub fn evaluate(a: &EvaluateArgs) -> Result<()> {
    let session = load(&a.session)?;
    let demos: Vec<_> = match &a.demo {
        Some(id) => vec![session.demonstration(id).with_context(|| format!("no demonstration {id:?}"))?],
        None => pick(&session, a.split, &[]),
    };
    if !session.model_sets.iter().any(|m| m.name == a.models)
        && !session.results.iter().any(|r| r.model_set == a.models)
    {
        let names: Vec<&str> = session.model_sets.iter().map(|m| m.name.as_str()).collect();
        bail!(
            "the session has no model set {:?} (it has: {})",
            a.models,
            if names.is_empty() { "none".to_string() } else { names.join(", ") }
        );
    }
    if demos.is_empty() {
        bail!("nothing to score: the {:?} split of the session is empty (try --split all)", a.split);
    }
    let sets = sets_for(&session, &a.models, &demos, a.adapted, !a.json);
    let mut hyps = Vec::with_capacity(demos.len());
    for (d, set) in demos.iter().zip(&sets) {
        let r = session.results.iter().find(|r| &r.model_set == set && r.demo == d.id).with_context(|| {
            format!(
                "demonstration {} has no hypothesis from {:?}: run `grasplab recognize --models {}{}` first",
                d.id,
                set,
                a.models,
                if a.adapted { " --adapted" } else { "" }
            )
        })?;
        hyps.push(r.segments.clone());
    }
    let refs = references_for(&session, &demos, &a.reference, &a.tier)?;
    let refs: Vec<Option<&[crate::model::Segment]>> = refs.iter().map(Option::as_deref).collect();
    let ev = pipeline::score_against(&session, &demos, &hyps, &refs);
    if a.json {
        println!("{}", serde_json::to_string_pretty(&ev)?);
        return Ok(());
    }
    print!("{}", report::evaluation_summary(&ev, &session, &demos));
    if a.confusion {
        print!("{}", report::confusion_table(&ev.confusion));
    }
    if a.errors {
        print!("{}", report::error_list(&ev, &session));
    }
    Ok(())
}
