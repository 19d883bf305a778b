//! `grasplab htk ...`: HTK-compatible tools over HTK files (project issues 7
//! and 5.2-5.3).
//!
//! | grasplab            | HTK                          |
//! |---------------------|------------------------------|
//! | `htk init`          | `HCompV -m -f F`             |
//! | `htk train`         | `HERest` (N passes)          |
//! | `htk recognize`     | `HVite -w` over a grammar    |
//! | `htk align`         | `HVite -a` (forced alignment)|
//! | `htk results`       | `HResults [-e ??? L] [-p]`   |
//! | `htk export`        | a session as an HTK recipe   |
//!
//! Inputs are HTK parameter files (any base kind, compressed files
//! included), HTK MMFs, MLFs, and grammars in the thesis's notation, in
//! HParse's, or as SLF word networks; outputs are MMFs and MLFs HTK reads.
//! `htk recognize` and `htk align` read parameter files frame by frame
//! through the streaming decoder, so their memory does not grow with a
//! file's length. The names of the subcommands and options and
//! the lines they print are interfaces that outside scripts call: they are
//! documented on each subcommand and must not change.
//!
//! Messages: results go to stdout, warnings to stderr as `warning: ...`
//! lines, and every error names the file (and, where the format module
//! knows it, the line and column) and ends the run with a non-zero exit.

mod results;

pub use results::{match_entries, render_results, ResultsInput};

use crate::formats::htk_label::{read_mlf_file, segments_to_labels, transcription, write_mlf_file, Mlf, MlfEntry};
use crate::formats::htk_param::{read_param_file, HtkParams, ParamReader, ParmKind, QUAL_C, QUAL_K};
use crate::formats::mmf::{read_mmf_file, write_mmf_file, Mmf};
use crate::formats::slf::{looks_like_slf, read_slf_str};
use crate::model::decode::{DecodeConfig, DecodeError, Decoder};
use crate::model::network::{LinkWeights, Network};
use crate::model::train::{
    embedded_iteration, global_stats, transcription_min_duration, Control, Example, ReestConfig, TrainError,
    TranscriptionPrep, UpdateFlags,
};
use crate::model::{ClassInventory, Gaussian, Grammar, ModelSet};
use anyhow::{anyhow, bail, Context, Result};
use clap::{Args, Subcommand};
use std::collections::{BTreeMap, BTreeSet, HashSet};
use std::path::{Path, PathBuf};

/// HTK-compatible tools: init, train, recognize, align, results.
#[derive(Debug, Clone, Args)]
pub struct HtkArgs {
    /// The tool to run.
    #[command(subcommand)]
    pub command: HtkCommand,
}

/// The HTK-compatible tools.
#[derive(Debug, Clone, Subcommand)]
pub enum HtkCommand {
    /// Flat start (HCompV -m -f): every state of every prototype gets the
    /// global mean and variance of the data; writes one MMF with varFloor1.
    Init(InitArgs),
    /// Embedded Baum-Welch re-estimation (HERest) on the MLF's transcriptions.
    Train(TrainArgs),
    /// Viterbi recognition over a grammar (HVite); writes an MLF of results.
    ///
    /// One entry `"*/NAME.rec"` per file, each label line `START END LABEL
    /// SCORE` (100 ns units). SCORE is, by default, the segment's model score:
    /// the log-likelihood of its frames and of the transitions inside its
    /// model, without the insertion penalty; HVite's scores include the
    /// penalty and the grammar weight (`--scores hvite`). Files are read frame
    /// by frame, so memory does not grow with their length; files of more
    /// than a million frames show a progress bar on a terminal.
    Recognize(RecognizeArgs),
    /// Forced alignment of transcriptions (HVite -a); writes a timed MLF.
    ///
    /// Each label's score is its segment's model log-likelihood (alignment
    /// has no insertion penalty, so HVite -a writes the same). Files are read
    /// frame by frame, as by `htk recognize`.
    Align(AlignArgs),
    /// Scores hypotheses against references in HResults' layout.
    ///
    /// Nothing is ignored unless named with --ignore, as in HResults; this
    /// differs from grasplab's own evaluation, which scores grasps only
    /// (it ignores SIL, GARBAGE and RLS by default).
    Results(ResultsArgs),
    /// Writes a session as an HTK recipe: parameter files, prototypes,
    /// scripts, MLFs, grammar, dictionary, model list and `run-htk.sh`, which
    /// trains and tests with HTK's own tools.
    ///
    /// OUT gets `data/<id>.htk` (USER parameter files at the recording's
    /// median period), `train.scp`, `test.scp`, `files.scp`, `protos/<MODEL>`
    /// (one HMM prototype per model), `models.list`, `dict`, `train.mlf` (the
    /// transcriptions as grasplab trains on them, SIL and GARBAGE inserted),
    /// `words.mlf` (as recorded), `reference.mlf` (the test split in recorded
    /// time), `truth.mlf` and `hyp.mlf` when there are, `grammar.hparse` and
    /// `grammar.txt` (HParse's notation and grasplab's), `ignore.list` (labels
    /// HResults maps to ??? to score grasps only), `mixtures.hed` (HHEd MU
    /// splits, when a model has more than one Gaussian per state),
    /// `features.txt`, `sampling-notes.txt` (when a recording was sampled
    /// irregularly), `models.mmf` (with --models) and `run-htk.sh`: HCompV,
    /// HERest, HHEd, HParse, HVite and HResults with grasplab's settings on
    /// the test split, runnable from any folder with HTK on PATH.
    Export(super::import_export::HtkExportArgs),
}

/// `htk init`.
///
/// Prints one line: `init: N models, D features, global statistics from F
/// frames in K files, variance floor X * global variance`.
#[derive(Debug, Clone, Args)]
pub struct InitArgs {
    /// Prototype MMFs, each with one or more `~h` models (topology and
    /// transitions are kept, every Gaussian is replaced).
    #[arg(long = "protos", num_args = 1.., required = true, value_name = "PROTO")]
    pub protos: Vec<PathBuf>,
    /// The variance floor as a fraction of the global variance (HCompV -f).
    #[arg(long, value_name = "F")]
    pub floor: f64,
    /// The MMF to write.
    #[arg(long, value_name = "MODELS.mmf")]
    pub out: PathBuf,
    /// HTK parameter files whose frames give the global statistics.
    #[arg(required = true, value_name = "FILES")]
    pub files: Vec<PathBuf>,
}

/// `htk train`.
///
/// After each pass prints `pass K: average log prob per frame = X` (X the
/// total log-likelihood under the models before the pass's update, divided by
/// the frames used, in C's `%e` as HERest prints it: `-5.453294e+01`), then
/// at the end `used F frames from U of T files`. Warnings (files skipped, models not updated) go to stderr.
#[derive(Debug, Clone, Args)]
pub struct TrainArgs {
    /// The models to start from.
    #[arg(long, value_name = "MODELS.mmf")]
    pub mmf: PathBuf,
    /// Word-level transcriptions, one entry per file (times are ignored).
    #[arg(long, value_name = "WORDS.mlf")]
    pub mlf: PathBuf,
    /// Passes of re-estimation.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    pub iterations: u32,
    /// A model seen in fewer files keeps its parameters (HERest -m).
    #[arg(long, default_value_t = 3)]
    pub min_examples: usize,
    /// What to update, any of t (transitions), m (means), v (variances),
    /// w (mixture weights) (HERest -u).
    #[arg(short = 'u', long = "update", default_value = "tmvw", value_parser = parse_update)]
    pub update: UpdateFlags,
    /// Forward-backward pruning beam (HERest -t): backward values more than B
    /// below a frame's best are dropped; a file left without a path is
    /// retried with the beam doubled (up to three times), then unpruned.
    /// Off when absent: training is then exact.
    #[arg(long, value_name = "B", allow_hyphen_values = true)]
    pub beam: Option<f64>,
    /// The MMF to write.
    #[arg(long, value_name = "TRAINED.mmf")]
    pub out: PathBuf,
    /// HTK parameter files, each with an entry in the MLF.
    #[arg(required = true, value_name = "FILES")]
    pub files: Vec<PathBuf>,
}

/// How segment scores are written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum ScoreChoice {
    /// The segment's model score: the log-likelihood of its frames and the
    /// transitions inside its model, without the insertion penalty or the
    /// grammar weight of its entry.
    #[default]
    Model,
    /// HVite's label scores: the model score plus the insertion penalty and
    /// the scaled grammar weight of the link into the segment.
    Hvite,
}

/// `htk recognize`.
///
/// Writes one MLF entry `"*/NAME.rec"` per file, each label line
/// `START END LABEL SCORE` (100 ns units). SCORE is, by default, the
/// segment's model score: the log-likelihood of its frames and of the
/// transitions inside its model, without the insertion penalty (HVite's
/// scores include the penalty: `--scores hvite`). Files are read frame by
/// frame; files of more than a million frames show a progress bar on a
/// terminal.
#[derive(Debug, Clone, Args)]
pub struct RecognizeArgs {
    /// The models.
    #[arg(long, value_name = "MODELS.mmf")]
    pub mmf: PathBuf,
    /// The task grammar: the thesis's notation, HParse's (`$g = PoS | Tip;
    /// ( < $g > )`), or an SLF word network (`VERSION=1.0`, `N= L=`, `I= W=`,
    /// `J= S= E=`) as HParse writes, told apart by the file's content.
    #[arg(long, value_name = "GRAMMAR")]
    pub grammar: PathBuf,
    /// What the score of each label line holds: `model` (the segment's model
    /// log-likelihood) or `hvite` (that plus the insertion penalty and the
    /// scaled grammar weight of its entry, as HVite writes).
    #[arg(long, value_enum, default_value_t = ScoreChoice::Model)]
    pub scores: ScoreChoice,
    /// Word insertion penalty (HVite -p).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub penalty: f64,
    /// Grammar scale factor (HVite -s).
    #[arg(long, default_value_t = 1.0)]
    pub scale: f64,
    /// Pruning beam (HVite -t); off when absent.
    #[arg(long, value_name = "B", allow_hyphen_values = true)]
    pub beam: Option<f64>,
    /// The MLF to write.
    #[arg(long, value_name = "HYP.mlf")]
    pub out: PathBuf,
    /// HTK parameter files to recognise.
    #[arg(required = true, value_name = "FILES")]
    pub files: Vec<PathBuf>,
}

/// `htk align`.
///
/// Writes one MLF entry `"*/NAME.rec"` per file, each label line
/// `START END LABEL SCORE` with the segment's model log-likelihood as its
/// score (no insertion penalty applies in alignment, so HVite `-a` writes the
/// same). Files are read frame by frame, as by `htk recognize`.
#[derive(Debug, Clone, Args)]
pub struct AlignArgs {
    /// The models.
    #[arg(long, value_name = "MODELS.mmf")]
    pub mmf: PathBuf,
    /// The transcriptions to align, one entry per file.
    #[arg(long, value_name = "TRANSCRIPTS.mlf")]
    pub mlf: PathBuf,
    /// The MLF to write.
    #[arg(long, value_name = "ALIGNED.mlf")]
    pub out: PathBuf,
    /// HTK parameter files, each with an entry in the MLF.
    #[arg(required = true, value_name = "FILES")]
    pub files: Vec<PathBuf>,
}

/// `htk results`.
///
/// Prints the HResults block (see [`render_results`]). Unlike grasplab's
/// own evaluation, which scores grasps only (it ignores SIL, GARBAGE and RLS
/// by default), this follows HResults: nothing is ignored unless named.
#[derive(Debug, Clone, Args)]
pub struct ResultsArgs {
    /// The reference MLF.
    #[arg(long = "ref", value_name = "REF.mlf")]
    pub reference: PathBuf,
    /// The hypothesis MLF (recogniser output).
    #[arg(long, value_name = "HYP.mlf")]
    pub hyp: PathBuf,
    /// Labels removed from both sides before scoring (HResults -e ??? LABEL).
    #[arg(long, value_name = "LABEL")]
    pub ignore: Vec<String>,
    /// Also print the confusion matrix (HResults -p).
    #[arg(long)]
    pub confusion: bool,
    /// The label list giving the matrix's order, one label a line (HResults'
    /// labelList, e.g. an HMM list); every scored label must be in it.
    /// Without it labels are in order of first appearance, reference first.
    #[arg(long, value_name = "FILE")]
    pub labels: Option<PathBuf>,
}

fn parse_update(s: &str) -> std::result::Result<UpdateFlags, String> {
    if s.is_empty() {
        return Err("expected one or more of the letters t, m, v, w".into());
    }
    UpdateFlags::parse(s).ok_or_else(|| format!("{s:?}: expected only the letters t, m, v, w (as HERest -u)"))
}

/// Runs an `htk` subcommand.
pub fn run(args: &HtkArgs) -> Result<()> {
    match &args.command {
        HtkCommand::Init(a) => init(a),
        HtkCommand::Train(a) => train(a),
        HtkCommand::Recognize(a) => recognize(a),
        HtkCommand::Align(a) => align(a),
        HtkCommand::Results(a) => results_cmd(a),
        HtkCommand::Export(a) => super::import_export::htk_export(a),
    }
}

/// A parameter file with its name as given on the command line.
struct Data {
    name: String,
    params: HtkParams,
}

fn show(p: &Path) -> String {
    p.display().to_string()
}

/// Reads parameter files; all must share one dimension (`dim` when given)
/// and hold only finite numbers.
fn load_data(files: &[PathBuf], dim: Option<(usize, &str)>) -> Result<Vec<Data>> {
    let mut out: Vec<Data> = Vec::with_capacity(files.len());
    for f in files {
        let params = read_param_file(f)?;
        let name = show(f);
        let d = params.obs.dim();
        if let Some((want, what)) = dim {
            if d != want && !params.obs.is_empty() {
                bail!("{name}: {d} features per frame but {what} has {want}");
            }
        } else if let Some(first) = out.iter().find(|x| !x.params.obs.is_empty()) {
            let want = first.params.obs.dim();
            if d != want && !params.obs.is_empty() {
                bail!("{name}: {d} features per frame but {} has {want}", first.name);
            }
        }
        if let Some((frame, k)) = params.obs.first_non_finite() {
            bail!("{name}: feature {} of frame {frame} is not a finite number", k + 1);
        }
        out.push(Data { name, params });
    }
    Ok(out)
}

/// Loads an MMF and checks the models are usable.
fn load_mmf(path: &Path) -> Result<Mmf> {
    let mmf = read_mmf_file(path, &ClassInventory::kamakura())?;
    if mmf.set.models.is_empty() {
        bail!("{}: defines no model (~h)", show(path));
    }
    mmf.set.validate().map_err(|e| anyhow!("{}: {e}", show(path)))?;
    Ok(mmf)
}

/// Storage qualifiers, which say how samples are stored, not what they are.
const STORAGE: u16 = QUAL_C | QUAL_K;

fn same_kind(a: ParmKind, b: ParmKind) -> bool {
    a.base == b.base && (a.qualifiers & !STORAGE) == (b.qualifiers & !STORAGE)
}

/// Checks every file's parameter kind against the models' (as HTK does).
fn check_kinds(data: &[Data], models: Option<ParmKind>, mmf: &str) -> Result<()> {
    if let Some(k) = models {
        for d in data {
            if !same_kind(d.params.kind, k) {
                bail!("{}: parameter kind {} but {mmf} was made for {k}", d.name, d.params.kind);
            }
        }
    }
    Ok(())
}

/// The kind to write in an MMF: the models', else the data's, else USER.
fn kind_to_write(models: Option<ParmKind>, data: &[Data]) -> ParmKind {
    let k = models.or_else(|| data.first().map(|d| d.params.kind)).unwrap_or(ParmKind::USER);
    ParmKind::new(k.base, k.qualifiers & !STORAGE)
}

/// A file's transcription from an MLF, every label checked against the models.
fn transcription_of(mlf: &Mlf, mlf_name: &str, file: &str, set: &ModelSet, mmf_name: &str) -> Result<Vec<String>> {
    let entry = mlf.find(file).ok_or_else(|| anyhow!("{mlf_name}: no entry for {file}"))?;
    let words = transcription(&entry.labels);
    if words.is_empty() {
        bail!("{mlf_name}: the entry {:?} for {file} has no labels", entry.pattern);
    }
    if let Some(w) = words.iter().find(|w| set.index_of(w).is_none()) {
        bail!("{mlf_name}: the entry {:?} for {file} names {w:?}, which {mmf_name} does not define", entry.pattern);
    }
    Ok(words)
}

/// The MLF pattern for a result file: `*/NAME.rec`.
fn rec_pattern(file: &Path) -> String {
    let stem = file.file_stem().map_or_else(|| show(file), |s| s.to_string_lossy().into_owned());
    format!("*/{stem}.rec")
}

fn init(a: &InitArgs) -> Result<()> {
    if !(a.floor.is_finite() && a.floor > 0.0) {
        bail!("--floor {}: must be a positive number (HCompV -f; 0.01 is usual)", a.floor);
    }
    let mut models = Vec::new();
    let mut inventory = ClassInventory { classes: Vec::new() };
    let mut kind: Option<ParmKind> = None;
    let mut origin: BTreeMap<String, String> = BTreeMap::new();
    let mut proto_dim: Option<(usize, String)> = None;
    for p in &a.protos {
        let mmf = load_mmf(p)?;
        let name = show(p);
        let d = mmf.set.dim();
        if let Some((want, first)) = &proto_dim {
            if d != *want {
                bail!("{name}: prototypes of dimension {d} but {first} has {want}");
            }
        } else {
            proto_dim = Some((d, name.clone()));
        }
        if let Some(k) = mmf.options.parm_kind {
            match kind {
                Some(k0) if !same_kind(k0, k) => {
                    bail!("{name}: parameter kind {k} but an earlier prototype has {k0}")
                }
                _ => kind = Some(k),
            }
        }
        for (m, c) in mmf.set.models.into_iter().zip(mmf.set.inventory.classes) {
            if let Some(prev) = origin.insert(m.name.clone(), name.clone()) {
                bail!("{name}: model {:?} is already defined in {prev}", m.name);
            }
            models.push(m);
            inventory.classes.push(c);
        }
    }
    let (dim, proto_name) = proto_dim.ok_or_else(|| anyhow!("no prototype given"))?;
    let data = load_data(&a.files, Some((dim, &proto_name)))?;
    check_kinds(&data, kind, &proto_name)?;
    let examples: Vec<Example<'_>> =
        data.iter().map(|d| Example { id: &d.name, obs: &d.params.obs, labels: &[], segments: None }).collect();
    let frames: usize = data.iter().map(|d| d.params.obs.len()).sum();
    let (mean, var) = global_stats(&examples).ok_or_else(|| anyhow!("the {} files hold no frame", data.len()))?;
    for (k, v) in var.iter().enumerate() {
        if *v <= 0.0 {
            eprintln!("warning: feature {} does not vary over the {frames} frames: its variance is 0", k + 1);
        }
    }
    let g = Gaussian::new(mean, var.clone());
    for m in &mut models {
        for st in &mut m.states {
            for c in &mut st.components {
                *c = g.clone();
            }
        }
    }
    let n_models = models.len();
    let set = ModelSet { models, inventory, var_floor: Some(var.iter().map(|v| v * a.floor).collect()) };
    write_mmf_file(&a.out, &set, kind_to_write(kind, &data))?;
    println!(
        "init: {n_models} models, {dim} features, global statistics from {frames} frames in {} files, variance floor {} * global variance",
        data.len(),
        a.floor
    );
    Ok(())
}

fn train(a: &TrainArgs) -> Result<()> {
    if let Some(b) = a.beam {
        if !(b.is_finite() && b > 0.0) {
            bail!("--beam {b}: must be a positive number");
        }
    }
    let mmf_name = show(&a.mmf);
    let mlf_name = show(&a.mlf);
    let mmf = load_mmf(&a.mmf)?;
    let mlf = read_mlf_file(&a.mlf)?;
    let data = load_data(&a.files, Some((mmf.set.dim(), &mmf_name)))?;
    check_kinds(&data, mmf.options.parm_kind, &mmf_name)?;
    let words: Vec<Vec<String>> =
        data.iter().map(|d| transcription_of(&mlf, &mlf_name, &d.name, &mmf.set, &mmf_name)).collect::<Result<_>>()?;
    let examples: Vec<Example<'_>> = data
        .iter()
        .zip(&words)
        .map(|(d, w)| Example { id: &d.name, obs: &d.params.obs, labels: w, segments: None })
        .collect();
    // HERest uses the MLF as it is: no silence or garbage is added.
    let prep = TranscriptionPrep::none();
    let trans: Vec<Vec<String>> = words.iter().map(|w| prep.apply(w, &mmf.set.inventory)).collect();
    let cfg = ReestConfig { update: a.update, min_examples: a.min_examples, beam: a.beam, ..ReestConfig::default() };
    let mut set = mmf.set.clone();
    let mut warned: HashSet<String> = HashSet::new();
    let mut warn = |msg: String| {
        if warned.insert(msg.clone()) {
            eprintln!("warning: {msg}");
        }
    };
    let mut last = None;
    for k in 1..=a.iterations as usize {
        let (next, rep) = match embedded_iteration(&set, &examples, &trans, &cfg, k, &Control::default(), &|_| {}) {
            Ok(x) => x,
            Err(TrainError::NothingUsable(n)) => bail!(
                "none of the {n} files can be aligned with its transcription: {}",
                too_short(&set, &examples, &trans)
            ),
            Err(e) => bail!("{e}"),
        };
        for s in &rep.skipped {
            warn(format!("{}: skipped: {}", s.id, s.reason));
        }
        // Models in no used file at all are not in the report; HERest names them too.
        let skipped: BTreeSet<&str> = rep.skipped.iter().map(|s| s.id.as_str()).collect();
        let mut seen: BTreeMap<&str, usize> = BTreeMap::new();
        for (e, t) in examples.iter().zip(&trans) {
            if !skipped.contains(e.id) {
                for w in t.iter().collect::<BTreeSet<_>>() {
                    *seen.entry(w.as_str()).or_default() += 1;
                }
            }
        }
        for m in &set.models {
            if !seen.contains_key(m.name.as_str()) {
                warn(format!("model {} is in none of the files used: not updated", m.name));
            }
        }
        for (name, n) in &rep.models_not_updated {
            warn(format!(
                "model {name} is in only {n} of the files used (fewer than --min-examples {}): not updated",
                a.min_examples
            ));
        }
        for (name, st) in &rep.unoccupied_states {
            warn(format!("model {name} state {} got no occupancy: not updated", st + 1));
        }
        println!("pass {k}: average log prob per frame = {}", c_exp(rep.avg_per_frame()));
        set = next;
        last = Some(rep);
    }
    write_mmf_file(&a.out, &set, kind_to_write(mmf.options.parm_kind, &data))?;
    if let Some(r) = last {
        println!("used {} frames from {} of {} files", r.frames, r.examples, data.len());
    }
    Ok(())
}

/// The files shorter than their transcription's minimum duration, for messages.
fn too_short(set: &ModelSet, examples: &[Example<'_>], trans: &[Vec<String>]) -> String {
    let v: Vec<String> = examples
        .iter()
        .zip(trans)
        .filter_map(|(e, t)| {
            let need = transcription_min_duration(set, t)?;
            (e.obs.len() < need).then(|| format!("{} ({} frames, needs {need})", e.id, e.obs.len()))
        })
        .collect();
    if v.is_empty() {
        "no path through their composite models has non-zero probability".into()
    } else {
        v.join(", ")
    }
}

/// Segments to timed labels with scores, at a file's frame period.
fn entry_for(file: &Path, period: u32, segs: &[crate::model::Segment]) -> Result<MlfEntry> {
    let labels = segments_to_labels(segs, period, true).with_context(|| show(file))?;
    Ok(MlfEntry { pattern: rec_pattern(file), labels })
}

/// A number in C's `%e` layout (`-5.453294e+01`): six decimals, a signed
/// exponent of at least two digits. HERest prints its averages so.
pub fn c_exp(x: f64) -> String {
    if !x.is_finite() {
        return if x.is_nan() {
            "nan".into()
        } else if x > 0.0 {
            "inf".into()
        } else {
            "-inf".into()
        };
    }
    let s = format!("{x:.6e}");
    match s.split_once('e') {
        Some((mant, exp)) => {
            let (sign, digits) = match exp.strip_prefix('-') {
                Some(d) => ('-', d),
                None => ('+', exp),
            };
            format!("{mant}e{sign}{digits:0>2}")
        }
        None => s,
    }
}

/// The decoding network of a grammar file: an SLF word network, or grammar
/// text in the thesis's or HParse's notation, told apart by content.
pub fn network_of_file(path: &Path, set: &ModelSet, mmf_name: &str) -> Result<Network> {
    let gname = show(path);
    let text = std::fs::read_to_string(path).with_context(|| gname.clone())?;
    if looks_like_slf(&text) {
        let g = read_slf_str(&gname, &text)?;
        return Network::from_word_graph(&g, set).map_err(|e| anyhow!("{gname}: {e} (models are those of {mmf_name})"));
    }
    let names: Vec<&str> = set.models.iter().map(|m| m.name.as_str()).collect();
    let grammar =
        Grammar::parse(&text, &names).map_err(|e| anyhow!("{gname}: {e} (models are those of {mmf_name})"))?;
    Network::compile(&grammar, set, LinkWeights::Flat).map_err(|e| anyhow!("{gname}: {e}"))
}

/// Files of more frames than this show a progress bar while decoded.
const PROGRESS_FROM: u64 = 1_000_000;

/// Opens every file once to check its header, length, dimension and kind
/// before any is decoded (as the whole-file readers did).
fn check_streams(files: &[PathBuf], dim: usize, kind: Option<ParmKind>, mmf_name: &str) -> Result<()> {
    for f in files {
        let r = ParamReader::open(f)?;
        if r.dim() != dim && r.frames() > 0 {
            bail!("{}: {} features per frame but {mmf_name} has {dim}", r.name(), r.dim());
        }
        if let Some(k) = kind {
            if !same_kind(r.kind(), k) {
                bail!("{}: parameter kind {} but {mmf_name} was made for {k}", r.name(), r.kind());
            }
        }
    }
    Ok(())
}

/// Streams one parameter file through a decoder of `net`: frames are read one
/// at a time, so memory stays bounded whatever the file's length. The outer
/// error is the file's (unreadable, not finite); the inner one the decoder's
/// verdict (no path).
pub fn decode_file(
    set: &ModelSet,
    net: &Network,
    cfg: &DecodeConfig,
    hvite_scores: bool,
    path: &Path,
) -> Result<(u32, std::result::Result<Vec<crate::model::Segment>, DecodeError>)> {
    let mut r = ParamReader::open(path)?;
    let period = r.period();
    if r.frames() == 0 {
        return Ok((period, Err(DecodeError::NoPath(0))));
    }
    let mut dec = Decoder::new(set, net, DecodeConfig { max_latency: None, ..cfg.clone() })?;
    dec.scores_include_entry(hvite_scores);
    let bar = (r.frames() >= PROGRESS_FROM).then(|| super::progress::counter(r.frames(), r.name()));
    let mut x = vec![0.0; r.dim()];
    let mut segments = Vec::new();
    let mut k: u64 = 0;
    while r.read_frame(&mut x)? {
        match dec.push(&x) {
            Ok(()) => {}
            Err(DecodeError::NonFinite { frame, dim }) => {
                bail!("{}: feature {} of frame {frame} is not a finite number", r.name(), dim + 1)
            }
            Err(e) => bail!("{}: {e}", r.name()),
        }
        k += 1;
        if k % 8192 == 0 {
            segments.extend(dec.take_ready());
            if let Some(b) = &bar {
                b.set_position(k);
            }
        }
    }
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    Ok((
        period,
        dec.finish().map(|(rest, _)| {
            segments.extend(rest);
            segments
        }),
    ))
}

fn recognize(a: &RecognizeArgs) -> Result<()> {
    let mmf_name = show(&a.mmf);
    let mmf = load_mmf(&a.mmf)?;
    let net = network_of_file(&a.grammar, &mmf.set, &mmf_name)?;
    if let Some(b) = a.beam {
        if !(b.is_finite() && b > 0.0) {
            bail!("--beam {b}: must be a positive number");
        }
    }
    let cfg = DecodeConfig {
        insertion_penalty: a.penalty,
        grammar_scale: a.scale,
        beam: a.beam,
        max_latency: None,
        decision_margin: None,
    };
    check_streams(&a.files, mmf.set.dim(), mmf.options.parm_kind, &mmf_name)?;
    let mut out = Mlf::default();
    for f in &a.files {
        match decode_file(&mmf.set, &net, &cfg, a.scores == ScoreChoice::Hvite, f)? {
            (period, Ok(segs)) => out.entries.push(entry_for(f, period, &segs)?),
            // HVite warns and goes on when no token reaches the end.
            (_, Err(e @ DecodeError::NoPath(_))) => {
                eprintln!("warning: {}: not recognised: {e}", show(f))
            }
            (_, Err(e)) => bail!("{}: {e}", show(f)),
        }
    }
    if out.entries.is_empty() {
        bail!("no file could be recognised");
    }
    write_mlf_file(&a.out, &out)?;
    Ok(())
}

fn align(a: &AlignArgs) -> Result<()> {
    let mmf_name = show(&a.mmf);
    let mlf_name = show(&a.mlf);
    let mmf = load_mmf(&a.mmf)?;
    let mlf = read_mlf_file(&a.mlf)?;
    check_streams(&a.files, mmf.set.dim(), mmf.options.parm_kind, &mmf_name)?;
    let mut out = Mlf::default();
    for f in &a.files {
        let words = transcription_of(&mlf, &mlf_name, &show(f), &mmf.set, &mmf_name)?;
        let net = Network::linear(&words, &mmf.set).map_err(|e| anyhow!("{mlf_name}: {e}"))?;
        match decode_file(&mmf.set, &net, &DecodeConfig::default(), false, f)? {
            (period, Ok(segs)) => out.entries.push(entry_for(f, period, &segs)?),
            (_, Err(e @ DecodeError::NoPath(_))) => {
                let frames = ParamReader::open(f).map(|r| r.frames()).unwrap_or(0);
                eprintln!(
                    "warning: {}: skipped: {frames} frames cannot be aligned with its transcription ({e})",
                    show(f)
                )
            }
            (_, Err(e)) => bail!("{}: {e}", show(f)),
        }
    }
    if out.entries.is_empty() {
        bail!("no file could be aligned");
    }
    write_mlf_file(&a.out, &out)?;
    Ok(())
}

fn results_cmd(a: &ResultsArgs) -> Result<()> {
    let reference = read_mlf_file(&a.reference)?;
    let hyp = read_mlf_file(&a.hyp)?;
    let (ref_name, hyp_name) = (show(&a.reference), show(&a.hyp));
    let labels = match &a.labels {
        Some(p) => Some(results::read_label_list(p)?),
        None => None,
    };
    let input = ResultsInput {
        ref_name: &ref_name,
        hyp_name: &hyp_name,
        reference: &reference,
        hypothesis: &hyp,
        ignore: &a.ignore,
        confusion: a.confusion,
        labels: labels.as_deref(),
        date: results::now_ctime(),
    };
    let (text, unscored) = render_results(&input)?;
    if unscored > 0 {
        eprintln!("warning: {ref_name}: {unscored} reference entries have no hypothesis in {hyp_name} (not scored)");
    }
    print!("{text}");
    Ok(())
}
