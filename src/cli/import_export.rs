//! `grasplab import ...`, `grasplab export ...` and `grasplab htk export`
//! (project issue 5): recordings from CSV files into a session, label tiers
//! in and out (ELAN EAF, Praat TextGrid, HTK label files), and a session's
//! features, labels and models as HTK files.
//!
//! | command                 | what                                                      |
//! |-------------------------|-----------------------------------------------------------|
//! | `import csv`            | CSV recordings through a mapping file into a session      |
//! | `import tiers`          | one tier of an EAF/TextGrid/.lab file as a demo's reference |
//! | `export tiers`          | a demo's reference, hypothesis and truth as tiers         |
//! | `htk export`            | parameter files, MLFs and an MMF of a session             |
//!
//! Importing is all or nothing: every file is read and checked before the
//! session is saved, so one bad file leaves the session as it was.

use crate::data::store::{self, preflight, SplitPart, Store};
use crate::data::timing::{GapParams, DEFAULT_GAP_FACTOR};
use crate::data::{ModelSetRecord, Session};
use crate::formats::csv_import::CsvMapping;
use crate::formats::csv_import::DEFAULT_MAX_GAP_MS;
use crate::ingest::csv::{
    prepare_csv_import_with, prepare_manifest_import, profile_for_new_session, CsvImportOptions, ImportSettings,
    Manifest, ReadObserver, SplitJoin, DEFAULT_JOIN_GAP_MS,
};
use crate::ingest::htk_export;
use crate::ingest::tiers::{
    format_of, read_tier_file, reference_from_tiers, sheet_tiers, sheet_unknown_recordings, write_demo_tiers,
    TierChoice, TierFormat,
};
use anyhow::{anyhow, bail, Context, Result};
use clap::{Args, Subcommand, ValueEnum};
use std::path::{Path, PathBuf};

use super::session_cmds::FeatureChoice;

/// `grasplab import`.
#[derive(Debug, Clone, Args)]
pub struct ImportArgs {
    /// What to import.
    #[command(subcommand)]
    pub command: ImportCommand,
}

/// The importers.
#[derive(Debug, Clone, Subcommand)]
pub enum ImportCommand {
    /// CSV recordings, through a mapping file, as new demonstrations.
    Csv(ImportCsvArgs),
    /// One tier of an EAF, TextGrid or HTK label file as a demonstration's reference labels.
    Tiers(ImportTiersArgs),
    /// A model set kept in a recovery file (after a failed save) back into a session.
    ModelSet(ImportModelSetArgs),
    /// An XDF file (LabRecorder's LSL recordings): each glove stream as a new demonstration.
    Xdf(ImportXdfArgs),
}

/// `grasplab import xdf`: the glove streams of an XDF file as new
/// demonstrations, their channels matched to the session's device profile
/// by label (in order when the stream does not label them), their
/// timestamps synchronised with the file's clock offsets. Streams that do
/// not fit (markers, other devices) are skipped with a note.
#[derive(Debug, Clone, Args)]
pub struct ImportXdfArgs {
    /// The XDF file.
    #[arg(value_name = "FILE.xdf")]
    pub file: PathBuf,
    /// The session folder.
    #[arg(long, value_name = "DIR")]
    pub session: PathBuf,
    /// The user who performed (added when the session does not know them).
    #[arg(long, value_name = "U")]
    pub user: String,
    /// The grasps performed, in order; each is followed by the release class.
    #[arg(long = "label", value_name = "GRASP", value_delimiter = ',')]
    pub labels: Vec<String>,
    /// Import only this stream (by name; repeatable). Default: every stream that fits.
    #[arg(long = "stream", value_name = "NAME")]
    pub streams: Vec<String>,
    /// The demonstration's id (one stream). Default: the file's name.
    #[arg(long)]
    pub id: Option<String>,
    /// Which split the new demonstrations join.
    #[arg(long, value_enum, default_value = "none")]
    pub split: SplitArg,
}

/// `grasplab import model-set`: puts a model set written to a recovery file
/// (`recovered-model-sets/NAME-TIME-PID.json`, when the save after training
/// failed) into a session, in one transaction.
#[derive(Debug, Clone, Args)]
pub struct ImportModelSetArgs {
    /// The session folder.
    #[arg(long, value_name = "DIR")]
    pub session: PathBuf,
    /// Replace a model set of the same name.
    #[arg(long)]
    pub replace: bool,
    /// The recovery file (JSON of one model set).
    #[arg(value_name = "FILE")]
    pub file: PathBuf,
}

/// `grasplab export`.
#[derive(Debug, Clone, Args)]
pub struct ExportArgs {
    /// What to export.
    #[command(subcommand)]
    pub command: ExportCommand,
}

/// The exporters.
#[derive(Debug, Clone, Subcommand)]
pub enum ExportCommand {
    /// A demonstration's reference, hypothesis and truth as label tiers.
    Tiers(ExportTiersArgs),
    /// The whole session in the JSON folder format (session.json + demos/*.json).
    Json(ExportJsonArgs),
}

/// `grasplab export json`: writes a session (from its database, or a JSON
/// folder) as `session.json` and `demos/<id>.json` in OUT, the format every
/// grasplab before the session store wrote and still reads.
#[derive(Debug, Clone, Args)]
pub struct ExportJsonArgs {
    /// The session folder.
    #[arg(long, value_name = "DIR")]
    pub session: PathBuf,
    /// The folder to write (created; must be empty or missing unless --force).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Write into a folder that is not empty (files of the same names are replaced).
    #[arg(long)]
    pub force: bool,
}

/// Which split imported demonstrations join (the command line's names for [`SplitJoin`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SplitArg {
    /// The training split.
    Train,
    /// The test split.
    Test,
    /// Neither.
    None,
}

/// `grasplab import csv`.
///
/// Each file becomes one demonstration whose id is the file name without
/// its extension (characters other than A-Z a-z 0-9 _ - . become `_`). The
/// session must exist, or `--new-session` creates it with the mapping's
/// profile (its `profile_file`, or the built-in profile of that name). A user
/// the session does not know is added without calibration (the profile's
/// nominal calibration applies until one is made).
///
/// Prints one line per demonstration: `ID: N frames, D s, median period P ms,
/// GAPS` where GAPS is `no gaps` or `K gaps, M s missing (F % of D s),
/// longest L s at T s` (a gap is a step longer than --gap-factor times the
/// median period), and, with --contacts, `ID: reference from contacts: ...`;
/// warnings go to stderr as `warning: ...`.
///
/// With --manifest, a CSV (with header) or JSON file names per recording its
/// user, its grasps in order (column `transcription`), its split, and
/// optionally a demonstration id (`demo`) and a group key (`group`); files
/// are relative to the manifest's folder. --concat joins the files of a group
/// into one demonstration, in manifest order, each file starting
/// --join-gap-ms after the previous one ends (a gap of the time axis).
#[derive(Debug, Clone, Args)]
pub struct ImportCsvArgs {
    /// The mapping file (JSON; see `assets/mappings/`).
    #[arg(long, value_name = "MAP.json")]
    pub mapping: PathBuf,
    /// The session folder.
    #[arg(long, value_name = "DIR")]
    pub session: PathBuf,
    /// Create the session (the folder must not hold one yet).
    #[arg(long)]
    pub new_session: bool,
    /// With --new-session: the session's grasp classes are these labels
    /// (object names, your own taxonomy; comma-separated) instead of
    /// Kamakura's; RLS, GARBAGE and SIL are added.
    #[arg(long, value_delimiter = ',', value_name = "LABEL", requires = "new_session")]
    pub classes: Vec<String>,
    /// The user who performed the demonstrations (with --manifest: of the
    /// entries whose user cell is empty).
    #[arg(long, value_name = "U", required_unless_present = "manifest")]
    pub user: Option<String>,
    /// The grasps performed, in order (repeat or comma-separate); each is
    /// followed by RLS in the transcription (`--label PoS --label Tip` or
    /// `--label PoS,Tip` gives PoS RLS Tip RLS).
    #[arg(long = "label", value_name = "GRASP", value_delimiter = ',', conflicts_with = "manifest")]
    pub labels: Vec<String>,
    /// Transcribe the grasps without the release class (tasks without a
    /// release: reach and hold until the recording stops). Automatic when the
    /// session's classes have no release class.
    #[arg(long)]
    pub no_release: bool,
    /// A labels manifest (CSV with header, or JSON) naming per file its user,
    /// transcription, split, and optionally demo id and group.
    #[arg(long, value_name = "FILE")]
    pub manifest: Option<PathBuf>,
    /// With --manifest: join the files of one group into one demonstration.
    #[arg(long, requires = "manifest")]
    pub concat: bool,
    /// With --concat: the time between two joined files, recorded as a gap.
    #[arg(long, value_name = "MS", default_value_t = DEFAULT_JOIN_GAP_MS)]
    pub join_gap_ms: f64,
    /// Resample to this fixed rate (linear interpolation); without it the
    /// recorded timestamps are kept.
    #[arg(long, value_name = "HZ")]
    pub resample: Option<f64>,
    /// With --resample: never interpolate across a step between recorded
    /// frames longer than this; the frames inside it are left out (the gap stays).
    #[arg(long, value_name = "MS", default_value_t = DEFAULT_MAX_GAP_MS)]
    pub max_gap_ms: f64,
    /// A step longer than this many median frame periods is reported as a gap.
    #[arg(long, value_name = "X", default_value_t = DEFAULT_GAP_FACTOR)]
    pub gap_factor: f64,
    /// Make reference segments from the tactile contacts (needs --label).
    #[arg(long)]
    pub contacts: bool,
    /// Contact-on threshold: the fraction of the way from each pad's own
    /// baseline (its rest reading) to the top of its range at which the pad
    /// is in contact (or more noise deviations above the baseline, if that is
    /// higher); overrides the mapping.
    #[arg(long, value_name = "X")]
    pub contact_on: Option<f64>,
    /// Contact-off threshold, as `--contact-on` (below it the pad is free
    /// again; lower than the on threshold, for hysteresis); overrides the mapping.
    #[arg(long, value_name = "X")]
    pub contact_off: Option<f64>,
    /// Shortest contact kept, in ms; overrides the mapping.
    #[arg(long, value_name = "MS")]
    pub min_contact_ms: Option<f64>,
    /// Which split the new demonstrations join.
    #[arg(long, value_enum, default_value = "none")]
    pub split: SplitArg,
    /// Replace empty, NaN and infinite cells by linear interpolation between
    /// the finite values around them in the same column, with a warning naming
    /// how many and where (a logger leaves a cell empty when a sensor's packet
    /// was lost). Without it such a file is refused with its line and column.
    /// Time cells must always be finite.
    #[arg(long)]
    pub interpolate_non_finite: bool,
    /// The CSV files (none with --manifest).
    #[arg(required_unless_present = "manifest", conflicts_with = "manifest", value_name = "FILES")]
    pub files: Vec<PathBuf>,
}

/// The tiers a demonstration has (the command line's names for [`TierChoice`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum TierArg {
    /// Labels a person checked or corrected.
    Reference,
    /// The latest recognition result.
    Hypothesis,
    /// The simulator's ground truth.
    Truth,
}

impl From<SplitArg> for SplitJoin {
    fn from(a: SplitArg) -> Self {
        match a {
            SplitArg::Train => SplitJoin::Train,
            SplitArg::Test => SplitJoin::Test,
            SplitArg::None => SplitJoin::None,
        }
    }
}

impl From<TierArg> for TierChoice {
    fn from(a: TierArg) -> Self {
        match a {
            TierArg::Reference => TierChoice::Reference,
            TierArg::Hypothesis => TierChoice::Hypothesis,
            TierArg::Truth => TierChoice::Truth,
        }
    }
}

impl From<TierFormatArg> for TierFormat {
    fn from(a: TierFormatArg) -> Self {
        match a {
            TierFormatArg::Eaf => TierFormat::Eaf,
            TierFormatArg::Textgrid => TierFormat::Textgrid,
            TierFormatArg::Lab => TierFormat::Lab,
            TierFormatArg::Sheet => TierFormat::Sheet,
        }
    }
}

/// Tier file formats (the command line's names for [`TierFormat`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum TierFormatArg {
    /// ELAN annotation file.
    Eaf,
    /// Praat TextGrid (long text format).
    Textgrid,
    /// HTK label file (one tier).
    Lab,
    /// Timed label sheet (CSV or tab-separated: recording, label, start, end;
    /// optionally tier).
    Sheet,
}

/// `grasplab export tiers`.
///
/// EAF and TextGrid get one tier per label list the demonstration has
/// (named `reference`, `hypothesis`, `truth`), timed by the recorded
/// timestamps; a `.lab` file holds one tier at the demonstration's median
/// frame period (as `htk export` writes it).
#[derive(Debug, Clone, Args)]
pub struct ExportTiersArgs {
    /// The session folder.
    #[arg(long, value_name = "DIR")]
    pub session: PathBuf,
    /// The demonstration.
    #[arg(long, value_name = "ID")]
    pub demo: String,
    /// The file format.
    #[arg(long, value_enum)]
    pub format: TierFormatArg,
    /// Only these tiers (default: every one the demonstration has; for lab, reference).
    #[arg(long, value_enum)]
    pub tier: Vec<TierArg>,
    /// The file to write.
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
}

/// `grasplab import tiers`.
///
/// Reads the tier called NAME from FILE (the format from `--format` or the
/// extension: .eaf, .TextGrid, .lab, or a label sheet .csv/.tsv/.txt; a .lab
/// file and a sheet without a tier column have one tier and NAME is not
/// looked up) and stores its segments as the demonstration's reference
/// labels, replacing any. Every label must be a class of the session. A
/// label sheet names its recordings: without --demo, every demonstration it
/// names gets its reference, all in one transaction (nothing is written when
/// one of them fails).
#[derive(Debug, Clone, Args)]
pub struct ImportTiersArgs {
    /// The session folder.
    #[arg(long, value_name = "DIR")]
    pub session: PathBuf,
    /// The demonstration (needed unless FILE is a label sheet).
    #[arg(long, value_name = "ID")]
    pub demo: Option<String>,
    /// The tier to read.
    #[arg(long, value_name = "NAME", default_value = "reference")]
    pub tier: String,
    /// The format (default: from the file's extension).
    #[arg(long, value_enum)]
    pub format: Option<TierFormatArg>,
    /// The tier file.
    #[arg(value_name = "FILE")]
    pub file: PathBuf,
}

/// `grasplab htk export`.
///
/// Writes into OUT an HTK recipe: `data/<id>.htk` per demonstration (USER
/// parameter files of the model set's features, or of --features, at the
/// recording's median frame period), `train.scp`, `test.scp` and `files.scp`,
/// `protos/<MODEL>` (one HMM prototype per model, of the configuration's
/// topologies), `models.list`, `dict`, `train.mlf` (the transcriptions as
/// grasplab trains on them, SIL and GARBAGE inserted), `words.mlf` (as
/// recorded), `reference.mlf` (the test split's reference in recorded times),
/// `truth.mlf`, `hyp.mlf` (hypotheses, when there are), `grammar.hparse`
/// (HParse notation) and `grammar.txt` (grasplab's), `ignore.list` (labels
/// HResults must map to ??? to score grasps only), `features.txt`,
/// `sampling-notes.txt` when a recording was sampled irregularly, with
/// --models `models.mmf`, and `run-htk.sh`, which runs HCompV, HERest,
/// HParse, HVite and HResults on the test split with grasplab's settings
/// (HTK's tools must be on PATH). MLF entries are `"*/<id>.lab"` (`.rec`
/// for hypotheses).
#[derive(Debug, Clone, Args)]
pub struct HtkExportArgs {
    /// The session folder.
    #[arg(long, value_name = "DIR")]
    pub session: PathBuf,
    /// The folder to write (created if missing; files of the same names are replaced).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// The model set whose features, hypotheses and models to export.
    #[arg(long, value_name = "NAME")]
    pub models: Option<String>,
    /// The feature preset when no model set is named.
    #[arg(long, value_enum, conflicts_with = "models")]
    pub features: Option<FeatureChoice>,
}

/// Runs an `import` subcommand.
pub fn run_import(a: &ImportArgs) -> Result<()> {
    match &a.command {
        ImportCommand::Csv(a) => import_csv(a),
        ImportCommand::Tiers(a) => import_tiers(a),
        ImportCommand::ModelSet(a) => import_model_set(a),
        ImportCommand::Xdf(a) => import_xdf(a),
    }
}

/// Runs an `export` subcommand.
pub fn run_export(a: &ExportArgs) -> Result<()> {
    match &a.command {
        ExportCommand::Tiers(a) => export_tiers(a),
        ExportCommand::Json(a) => export_json(a),
    }
}

fn show(p: &Path) -> String {
    p.display().to_string()
}

/// Imports of more CSV than this (bytes) show a progress bar.
const READ_PROGRESS_FROM: u64 = 16 << 20;

/// Runs `import csv`. Into an existing session the new demonstrations and
/// users are added in one transaction of the session store (nothing else is
/// rewritten, so the import's cost does not grow with the session); a new
/// session is created whole. The folder's writability and free space are
/// checked before the files are read and again, with the exact size, before
/// anything is written.
pub fn import_csv(a: &ImportCsvArgs) -> Result<()> {
    let mapping = CsvMapping::load(&a.mapping)?;
    let map_name = show(&a.mapping);
    let csv_bytes: u64 = a.files.iter().filter_map(|f| std::fs::metadata(f).ok()).map(|m| m.len()).sum();
    // Text of a few characters a value stores in about as many bytes: a first
    // check with the files' size, before the long part (reading them).
    preflight::check_writable(&a.session, csv_bytes)?;
    let (session, store) = if a.new_session {
        if store::holds_session(&a.session) {
            bail!("{} already holds a session; leave out --new-session to add to it", show(&a.session));
        }
        let profile = profile_for_new_session(&mapping, &a.mapping)?;
        for w in profile.warnings() {
            eprintln!("warning: {w}");
        }
        let name = a.session.file_name().map_or_else(|| "imported".to_string(), |n| n.to_string_lossy().into_owned());
        let mut s = Session::new(name, profile);
        s.description = format!("imported with {map_name}");
        if !a.classes.is_empty() {
            s.inventory = crate::data::taxonomies::own_labels(&a.classes).map_err(anyhow::Error::msg)?;
        }
        (s, None)
    } else {
        if !a.classes.is_empty() {
            bail!("--classes sets the classes of a new session; for an existing one use `grasplab classes`");
        }
        if !store::holds_session(&a.session) {
            bail!("{} holds no session: create one with `grasplab simulate` or add --new-session", show(&a.session));
        }
        // Only the index is read: the import needs the ids, users and
        // profile, not the frames of every recording already there.
        let store = Store::open(&a.session)?;
        (store.load_session_without_frames()?, Some(store))
    };
    let mut params = mapping.contacts.clone().unwrap_or_default();
    if let Some(v) = a.contact_on {
        params.on = v;
    }
    if let Some(v) = a.contact_off {
        params.off = v;
    }
    if let Some(v) = a.min_contact_ms {
        params.min_contact_ms = v;
    }
    let opts = CsvImportOptions {
        user: a.user.clone().unwrap_or_default(),
        labels: a.labels.clone(),
        resample: a.resample,
        contacts: a.contacts.then_some(params),
        split: a.split.into(),
        interpolate_non_finite: a.interpolate_non_finite,
    };
    let settings = ImportSettings {
        gaps: GapParams { factor: a.gap_factor, ..GapParams::default() },
        max_gap_ms: a.max_gap_ms,
        no_release: a.no_release,
        concat: a.concat,
        join_gap_ms: a.join_gap_ms,
        on_read: None,
    };
    // A bar over the bytes read for imports that take more than a moment
    // (indicatif draws nothing when stderr is not a terminal).
    let bar = (csv_bytes > READ_PROGRESS_FROM).then(|| {
        let bar = indicatif::ProgressBar::new(csv_bytes);
        bar.set_style(
            indicatif::ProgressStyle::with_template("reading {bytes}/{total_bytes} [{bar:30}] {eta}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        bar
    });
    let settings = ImportSettings {
        on_read: bar.clone().map(|b| ReadObserver(std::sync::Arc::new(move |n| b.set_position(n)))),
        ..settings
    };
    let import = match &a.manifest {
        Some(m) => {
            let manifest = Manifest::load(m, &session)?;
            prepare_manifest_import(&session, &mapping, &manifest, &opts, &settings)?
        }
        None => prepare_csv_import_with(&session, &mapping, &a.files, &opts, &settings)?,
    };
    if let Some(bar) = bar {
        bar.finish_and_clear();
    }
    for w in &import.warnings {
        eprintln!("warning: {w}");
    }
    let bytes: u64 = import
        .demos
        .iter()
        .map(|d| preflight::demonstration_bytes(d.frame_count() as u64, d.raw.channels as u64))
        .sum();
    preflight::check_writable(&a.session, bytes)?;
    let notes = import.notes.clone();
    let n_demos = import.demos.len();
    match store {
        Some(store) => {
            let splits: Vec<Option<SplitPart>> = import
                .splits
                .iter()
                .map(|j| match j {
                    SplitJoin::Train => Some(SplitPart::Train),
                    SplitJoin::Test => Some(SplitPart::Test),
                    SplitJoin::None => None,
                })
                .collect();
            store.add_demonstrations(&import.demos, &import.new_users, &splits)?;
        }
        None => {
            let mut session = session;
            import.apply_to(&mut session);
            session.save(&a.session)?;
        }
    }
    for n in notes {
        println!("{n}");
    }
    println!("imported {} demonstrations into {}", n_demos, show(&a.session));
    Ok(())
}

fn load_with_demo(dir: &Path, id: &str) -> Result<(Session, usize)> {
    let session = Session::load(dir)?;
    let i = session.demonstrations.iter().position(|d| d.id == id).ok_or_else(|| {
        anyhow!("{}: no demonstration {id:?} ({} demonstrations)", show(dir), session.demonstrations.len())
    })?;
    Ok((session, i))
}

/// Runs `export tiers`.
pub fn export_tiers(a: &ExportTiersArgs) -> Result<()> {
    let (session, i) = load_with_demo(&a.session, &a.demo)?;
    let d = &session.demonstrations[i];
    let format = TierFormat::from(a.format);
    let wanted: Vec<TierChoice> = if !a.tier.is_empty() {
        a.tier.iter().map(|&t| t.into()).collect()
    } else if format == TierFormat::Lab {
        vec![TierChoice::Reference]
    } else {
        [TierChoice::Reference, TierChoice::Hypothesis, TierChoice::Truth]
            .into_iter()
            .filter(|t| t.of(d).is_some())
            .collect()
    };
    let names = write_demo_tiers(&session, d, &wanted, format, &a.out)?;
    println!("wrote tiers {} of {} to {}", names.join(", "), d.id, show(&a.out));
    Ok(())
}

/// Runs `import tiers`.
pub fn import_tiers(a: &ImportTiersArgs) -> Result<()> {
    let file = show(&a.file);
    let format = format_of(&a.file, a.format.map(TierFormat::from))?;
    let mut session = Session::load(&a.session)?;
    // A sheet is read once for all the recordings it names.
    let sheet = match format {
        TierFormat::Sheet => Some(crate::formats::label_sheet::read_label_sheet_file(&a.file)?),
        _ => None,
    };
    let ids: Vec<String> = match (&a.demo, &sheet) {
        (Some(id), _) => {
            if session.demonstration(id).is_none() {
                bail!(
                    "{}: no demonstration {id:?} ({} demonstrations)",
                    show(&a.session),
                    session.demonstrations.len()
                );
            }
            vec![id.clone()]
        }
        (None, Some(sheet)) => {
            if !sheet.has_recordings {
                bail!(
                    "{file}: the sheet has no recording column (file, demo, recording or trial), so it labels one \
                     recording: give it with --demo ID"
                );
            }
            let unknown = sheet_unknown_recordings(&session, sheet);
            if !unknown.is_empty() {
                bail!(
                    "{file}: {} recording(s) named in the sheet are no demonstration of {} (a row names a \
                     demonstration by its id or its file name): {}; nothing was imported",
                    unknown.len(),
                    show(&a.session),
                    unknown.join(", ")
                );
            }
            session
                .demonstrations
                .iter()
                .filter(|d| sheet.rows.iter().any(|r| crate::formats::label_sheet::names_demo(&r.recording, &d.id)))
                .map(|d| d.id.clone())
                .collect()
        }
        (None, None) => bail!("--demo ID is needed: only a label sheet (.csv, .tsv, .txt) names its recordings"),
    };
    let mut refs: Vec<(String, Vec<crate::model::Segment>)> = Vec::with_capacity(ids.len());
    for id in &ids {
        let d = session.demonstration(id).ok_or_else(|| anyhow!("no demonstration {id:?}"))?;
        let tiers = match &sheet {
            Some(sheet) => sheet_tiers(&session, d, sheet)?,
            None => read_tier_file(&session, d, &a.file, format)?,
        };
        let (segments, notes) = reference_from_tiers(&session, d, tiers, format, &a.tier, &file)
            .with_context(|| format!("{id}: nothing was imported"))?;
        for note in notes {
            eprintln!("note: {id}: {note}");
        }
        refs.push((id.clone(), segments));
    }
    for (id, segs) in &refs {
        if let Some(d) = session.demonstrations.iter_mut().find(|d| &d.id == id) {
            d.reference = Some(segs.clone());
        }
    }
    session.validate()?;
    let rows: Vec<(&str, Option<&[crate::model::Segment]>)> =
        refs.iter().map(|(id, segs)| (id.as_str(), Some(segs.as_slice()))).collect();
    Store::open(&a.session)?.set_references(&rows)?;
    for (id, segs) in &refs {
        println!("set the reference labels of {id} from {file}: {} segments", segs.len());
    }
    if refs.len() > 1 {
        println!("{} demonstrations labelled from {file}", refs.len());
    }
    Ok(())
}

/// Runs `htk export`.
pub fn htk_export(a: &HtkExportArgs) -> Result<()> {
    let session = Session::load(&a.session)?;
    let written =
        htk_export::htk_export(&session, &a.out, a.models.as_deref(), a.features.and_then(FeatureChoice::preset))?;
    println!("exported {} to {}: {written}", show(&a.session), show(&a.out));
    Ok(())
}

/// Runs `export json`.
pub fn export_json(a: &ExportJsonArgs) -> Result<()> {
    let session = Session::load(&a.session)?;
    let occupied = std::fs::read_dir(&a.out).map(|mut d| d.next().is_some()).unwrap_or(false);
    if occupied && !a.force {
        bail!("{} is not empty (use --force to write into it)", show(&a.out));
    }
    session.save_json(&a.out)?;
    println!(
        "exported {} ({} demonstrations, {} model sets) as JSON into {}",
        show(&a.session),
        session.demonstrations.len(),
        session.model_sets.len(),
        show(&a.out)
    );
    Ok(())
}

/// Runs `import model-set`.
pub fn import_model_set(a: &ImportModelSetArgs) -> Result<()> {
    let file = show(&a.file);
    let text = std::fs::read_to_string(&a.file).map_err(|e| anyhow!("{file}: {e}"))?;
    let record: ModelSetRecord =
        serde_json::from_str(&text).map_err(|e| anyhow!("{file}: not a model set record: {e}"))?;
    // The models must load as the pipeline loads them.
    crate::pipeline::TrainedModels::from_record(&record)?;
    let store = Store::open(&a.session)?;
    let index = store.load_index()?;
    if index.model_sets.iter().any(|m| m.name == record.name) && !a.replace {
        bail!(
            "{}: the session already has a model set {:?} (use --replace to replace it)",
            show(&a.session),
            record.name
        );
    }
    store.put_model_set(&record)?;
    println!("put model set {:?} from {file} into {}", record.name, show(&a.session));
    Ok(())
}

/// Runs `import xdf`: all or nothing, like `import csv`.
fn import_xdf(a: &ImportXdfArgs) -> Result<()> {
    if a.user.trim().is_empty() {
        bail!("--user must name someone");
    }
    if !store::holds_session(&a.session) {
        bail!("{} holds no session: create one first (grasplab simulate, import csv --new-session)", show(&a.session));
    }
    let bytes = std::fs::metadata(&a.file).map(|m| m.len()).unwrap_or(0);
    preflight::check_writable(&a.session, bytes)?;
    let store = Store::open(&a.session)?;
    let session = store.load_session_without_frames()?;
    let opts = crate::ingest::xdf::XdfImportOptions {
        user: a.user.clone(),
        labels: a.labels.clone(),
        streams: a.streams.clone(),
        id: a.id.clone(),
    };
    let import = crate::ingest::xdf::prepare_xdf_import(&session, &a.file, &opts)?;
    let part = match a.split {
        SplitArg::Train => Some(SplitPart::Train),
        SplitArg::Test => Some(SplitPart::Test),
        SplitArg::None => None,
    };
    let splits: Vec<Option<SplitPart>> = if part.is_some() { vec![part; import.demos.len()] } else { Vec::new() };
    store.add_demonstrations(&import.demos, &import.new_users, &splits)?;
    for n in &import.notes {
        println!("{n}");
    }
    println!("imported {} demonstrations into {}", import.demos.len(), show(&a.session));
    Ok(())
}
