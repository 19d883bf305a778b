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

use crate::data::demonstration::check_segments;
use crate::data::features::feature_names;
use crate::data::session::SESSION_FILE;
use crate::data::{Demonstration, DeviceProfile, FeatureSet, Session, UserRecord};
use crate::experiment::pipeline::{features_of, TrainSpec, TrainedModels};
use crate::formats::contact::{reference_from_contacts, ContactParams};
use crate::formats::csv_import::{median_period, read_csv_file_with, resample, CsvMapping, InterpolatedRun, NonFinite};
use crate::formats::eaf::{read_eaf_file, write_eaf_file};
use crate::formats::htk_label::{
    read_lab_segments_file, segments_to_labels, transcription_to_labels, write_lab_file, write_mlf_file, Mlf, MlfEntry,
};
use crate::formats::htk_param::{write_param_file, HtkParams, ParmKind};
use crate::formats::mmf::write_mmf_file;
use crate::formats::textgrid::{read_textgrid_file, write_textgrid_file};
use crate::formats::{FrameClock, Tier};
use crate::model::{ClassRole, Segment};
use anyhow::{anyhow, bail, Context, Result};
use clap::{Args, Subcommand, ValueEnum};
use std::collections::BTreeSet;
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
}

/// Which split imported demonstrations join.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SplitJoin {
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
/// Prints one line per file: `ID: N frames, D s, median period P ms` and,
/// with --contacts, `ID: reference from contacts: ...`; warnings go to
/// stderr as `warning: ...`.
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
    /// The user who performed the demonstrations.
    #[arg(long, value_name = "U")]
    pub user: String,
    /// The grasps performed, in order; each is followed by RLS in the
    /// transcription (`--label PoS --label Tip` gives PoS RLS Tip RLS).
    #[arg(long = "label", value_name = "GRASP")]
    pub labels: Vec<String>,
    /// Resample to this fixed rate (linear interpolation); without it the
    /// recorded timestamps are kept.
    #[arg(long, value_name = "HZ")]
    pub resample: Option<f64>,
    /// Make reference segments from the tactile contacts (needs --label).
    #[arg(long)]
    pub contacts: bool,
    /// Contact-on threshold (fraction of the pad range); overrides the mapping.
    #[arg(long, value_name = "X")]
    pub contact_on: Option<f64>,
    /// Contact-off threshold (fraction of the pad range); overrides the mapping.
    #[arg(long, value_name = "X")]
    pub contact_off: Option<f64>,
    /// Shortest contact kept, in ms; overrides the mapping.
    #[arg(long, value_name = "MS")]
    pub min_contact_ms: Option<f64>,
    /// Which split the new demonstrations join.
    #[arg(long, value_enum, default_value = "none")]
    pub split: SplitJoin,
    /// Replace NaN and infinite cells by linear interpolation between the
    /// finite values around them in the same column, with a warning naming
    /// how many and where. Without it such a file is refused with its line and
    /// column. Time cells must always be finite.
    #[arg(long)]
    pub interpolate_non_finite: bool,
    /// The CSV files.
    #[arg(required = true, value_name = "FILES")]
    pub files: Vec<PathBuf>,
}

/// The tiers a demonstration has.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum TierChoice {
    /// Labels a person checked or corrected.
    Reference,
    /// The latest recognition result.
    Hypothesis,
    /// The simulator's ground truth.
    Truth,
}

impl TierChoice {
    /// The tier's name in files (`reference`...).
    pub fn name(self) -> &'static str {
        match self {
            TierChoice::Reference => "reference",
            TierChoice::Hypothesis => "hypothesis",
            TierChoice::Truth => "truth",
        }
    }

    /// The demonstration's segments of this tier, if it has them.
    pub fn of(self, d: &Demonstration) -> Option<&[Segment]> {
        match self {
            TierChoice::Reference => d.reference.as_deref(),
            TierChoice::Hypothesis => d.hypothesis.as_ref().map(|h| h.segments.as_slice()),
            TierChoice::Truth => d.truth.as_deref(),
        }
    }
}

/// Tier file formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum TierFormat {
    /// ELAN annotation file.
    Eaf,
    /// Praat TextGrid (long text format).
    Textgrid,
    /// HTK label file (one tier).
    Lab,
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
    pub format: TierFormat,
    /// Only these tiers (default: every one the demonstration has; for lab, reference).
    #[arg(long, value_enum)]
    pub tier: Vec<TierChoice>,
    /// The file to write.
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
}

/// `grasplab import tiers`.
///
/// Reads the tier called NAME from FILE (the format from `--format` or the
/// extension: .eaf, .TextGrid, .lab; a .lab file has one tier and NAME is not
/// looked up) and stores its segments as the demonstration's reference
/// labels, replacing any. Every label must be a class of the session.
#[derive(Debug, Clone, Args)]
pub struct ImportTiersArgs {
    /// The session folder.
    #[arg(long, value_name = "DIR")]
    pub session: PathBuf,
    /// The demonstration.
    #[arg(long, value_name = "ID")]
    pub demo: String,
    /// The tier to read.
    #[arg(long, value_name = "NAME", default_value = "reference")]
    pub tier: String,
    /// The format (default: from the file's extension).
    #[arg(long, value_enum)]
    pub format: Option<TierFormat>,
    /// The tier file.
    #[arg(value_name = "FILE")]
    pub file: PathBuf,
}

/// `grasplab htk export`.
///
/// Writes into OUT: `<id>.htk` per demonstration (HTK USER parameter files
/// of the model set's features, or of --features, Ang+Tac by default, at the
/// demonstration's median frame period), `files.scp` (their paths),
/// `features.txt` (one feature name per dimension), `words.mlf` (the
/// transcriptions), `reference.mlf` and `truth.mlf` (timed segments, for the
/// demonstrations that have them), `hyp.mlf` (hypotheses: the named model
/// set's stored results, or without --models each demonstration's latest)
/// and, with --models, `models.mmf`. MLF entries are `"*/<id>.lab"`
/// (`.rec` for hypotheses), so `htk train --mlf OUT/words.mlf OUT/*.htk` finds them.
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
    }
}

/// Runs an `export` subcommand.
pub fn run_export(a: &ExportArgs) -> Result<()> {
    match &a.command {
        ExportCommand::Tiers(a) => export_tiers(a),
    }
}

fn show(p: &Path) -> String {
    p.display().to_string()
}

/// A demonstration id from a file name: its stem, characters outside the
/// portable alphabet replaced by `_`, a leading dot dropped.
pub fn demo_id_for(path: &Path) -> String {
    let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let id: String = stem
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.') { c } else { '_' })
        .take(128)
        .collect();
    let id = id.trim_start_matches('.').to_string();
    if id.is_empty() {
        "demo".into()
    } else {
        id
    }
}

/// The profile for a new session: the mapping's profile file, else the
/// built-in profile when the names agree.
fn profile_for_new_session(mapping: &CsvMapping, mapping_path: &Path) -> Result<DeviceProfile> {
    if let Some(p) = mapping.profile_path(mapping_path) {
        let profile = DeviceProfile::load(&p)?;
        if profile.name != mapping.profile {
            bail!(
                "{}: profile_file {} defines profile {:?}, the mapping says {:?}",
                show(mapping_path),
                show(&p),
                profile.name,
                mapping.profile
            );
        }
        return Ok(profile);
    }
    let builtin = DeviceProfile::cyberglove18_tactile16();
    if builtin.name == mapping.profile {
        return Ok(builtin);
    }
    bail!(
        "{}: profile {:?} is not built in; name its JSON file in the mapping's \"profile_file\" to create a session",
        show(mapping_path),
        mapping.profile
    )
}

/// The transcription of `grasps`: each followed by the release class.
pub fn transcription_for(session: &Session, grasps: &[String]) -> Result<Vec<String>> {
    let inv = &session.inventory;
    let release = inv.first_with_role(ClassRole::Release).unwrap_or("RLS").to_string();
    let mut out = Vec::with_capacity(grasps.len() * 2);
    for g in grasps {
        if inv.role_of(g) != Some(ClassRole::Grasp) {
            bail!(
                "--label {g}: not a grasp of the session (its grasps are: {})",
                inv.names_with_role(ClassRole::Grasp).join(", ")
            );
        }
        out.push(g.clone());
        out.push(release.clone());
    }
    Ok(out)
}

/// What an import of CSV recordings does besides reading them (the options
/// of `import csv` and of the app's import dialog).
#[derive(Debug, Clone, PartialEq)]
pub struct CsvImportOptions {
    /// The user who performed the demonstrations (added if the session does not know them).
    pub user: String,
    /// The grasps performed, in order (each followed by RLS in the transcription).
    pub labels: Vec<String>,
    /// Resample to this fixed rate (Hz).
    pub resample: Option<f64>,
    /// Make reference segments from the tactile contacts with these settings.
    pub contacts: Option<ContactParams>,
    /// Which split the new demonstrations join.
    pub split: SplitJoin,
    /// Interpolate non-finite cells (with a warning) instead of refusing the file.
    pub interpolate_non_finite: bool,
}

/// CSV recordings read and checked, ready to join a session: the session is
/// changed only by [`DemoImport::apply_to`], so a failed import changes nothing.
#[derive(Debug, Clone, PartialEq)]
pub struct DemoImport {
    /// The new demonstrations, one per file, in file order.
    pub demos: Vec<Demonstration>,
    /// Users the session does not know yet.
    pub new_users: Vec<UserRecord>,
    /// Which split the demonstrations join.
    pub split: SplitJoin,
    /// One line per file (frames, duration, period, contacts), then the users added.
    pub notes: Vec<String>,
    /// What went wrong without stopping the import (a file without contacts...).
    pub warnings: Vec<String>,
}

impl DemoImport {
    /// Adds the users and demonstrations to `session` (and to the split).
    pub fn apply_to(self, session: &mut Session) {
        session.users.extend(self.new_users);
        for d in self.demos {
            match self.split {
                SplitJoin::Train => session.split.train.push(d.id.clone()),
                SplitJoin::Test => session.split.test.push(d.id.clone()),
                SplitJoin::None => {}
            }
            session.demonstrations.push(d);
        }
    }
}

/// Reads every file through the mapping into demonstrations for `session`,
/// checking ids, labels, the contact settings and each demonstration before
/// returning; the session itself is not touched.
pub fn prepare_csv_import(
    session: &Session,
    mapping: &CsvMapping,
    files: &[PathBuf],
    opts: &CsvImportOptions,
) -> Result<DemoImport> {
    mapping.check(&session.profile)?;
    let transcription = transcription_for(session, &opts.labels)?;
    if let Some(params) = &opts.contacts {
        params.check().map_err(|e| anyhow!("contact detector: {e}"))?;
        if opts.labels.is_empty() {
            bail!("labelling contacts needs the grasps performed (--label); give at least one");
        }
    }
    if let Some(hz) = opts.resample {
        if !(hz.is_finite() && hz > 0.0) {
            bail!("--resample {hz}: must be a positive number of Hz");
        }
    }
    if opts.user.trim().is_empty() {
        bail!("the user must have a name");
    }
    // Ids: unique among the files and new to the session.
    let mut ids = BTreeSet::new();
    for f in files {
        let id = demo_id_for(f);
        if session.demonstration(&id).is_some() {
            bail!("{}: the session already has a demonstration {id:?} (rename the file)", show(f));
        }
        if !ids.insert(id.clone()) {
            bail!("{}: two files give the demonstration id {id:?}", show(f));
        }
    }
    let mut out = DemoImport {
        demos: Vec::new(),
        new_users: Vec::new(),
        split: opts.split,
        notes: Vec::new(),
        warnings: Vec::new(),
    };
    for f in files {
        let name = show(f);
        let policy = if opts.interpolate_non_finite { NonFinite::Interpolate } else { NonFinite::Refuse };
        let (mut rec, repaired) = read_csv_file_with(f, mapping, &session.profile, policy)?;
        if !repaired.is_empty() {
            out.warnings.push(interpolation_warning(&name, &repaired));
        }
        if let Some(hz) = opts.resample {
            rec = resample(&rec, hz, &name)?;
        }
        let id = demo_id_for(f);
        let mut demo = Demonstration {
            id: id.clone(),
            user: opts.user.clone(),
            timestamps: rec.timestamps,
            raw: rec.raw,
            profile: session.profile.name.clone(),
            transcription: transcription.clone(),
            reference: None,
            truth: None,
            hypothesis: None,
        };
        demo.validate(Some(session.profile.channel_count())).with_context(|| name.clone())?;
        let period = median_period(&demo.timestamps);
        let mut line = format!(
            "{id}: {} frames, {:.2} s, median period {}",
            demo.frame_count(),
            demo.duration(),
            period.map_or_else(|| "-".to_string(), |p| format!("{:.2} ms", p * 1000.0))
        );
        if let Some(hz) = opts.resample {
            line.push_str(&format!(", resampled to {hz} Hz"));
        }
        out.notes.push(line);
        if let Some(params) = &opts.contacts {
            match reference_from_contacts(
                &demo.raw,
                &demo.timestamps,
                &demo.transcription,
                &session.profile,
                &session.mask,
                &session.inventory,
                params,
            ) {
                Ok(segs) => {
                    let grasps = segs.iter().filter(|s| session.inventory.role_of(&s.label) == Some(ClassRole::Grasp));
                    let starts: Vec<String> = grasps.map(|s| format!("{}@{}", s.label, s.start)).collect();
                    out.notes.push(format!("{id}: reference from contacts: {}", starts.join(" ")));
                    demo.reference = Some(segs);
                }
                Err(e) => out.warnings.push(format!("{name}: no reference labels from contacts: {e}")),
            }
        }
        out.demos.push(demo);
    }
    if session.user(&opts.user).is_none() {
        out.new_users.push(UserRecord {
            id: opts.user.clone(),
            description: String::new(),
            calibration: None,
            calibration_poses: None,
            hand_scale: None,
        });
        out.notes.push(format!("added user {:?} (no calibration yet: the profile's nominal one applies)", opts.user));
    }
    Ok(out)
}

/// The warning for interpolated cells: how many, and where (the first few runs).
pub fn interpolation_warning(file: &str, runs: &[InterpolatedRun]) -> String {
    const SHOWN: usize = 5;
    let values: usize = runs.iter().map(|r| r.frames.1 - r.frames.0 + 1).sum();
    let places: Vec<String> = runs
        .iter()
        .take(SHOWN)
        .map(|r| {
            let lines = if r.lines.0 == r.lines.1 {
                format!("line {}", r.lines.0)
            } else {
                format!("lines {}-{}", r.lines.0, r.lines.1)
            };
            let frames = if r.frames.0 == r.frames.1 {
                format!("frame {}", r.frames.0)
            } else {
                format!("frames {}-{}", r.frames.0, r.frames.1)
            };
            format!("column {} ({}) {lines} ({frames})", r.column, r.channel)
        })
        .collect();
    let more = if runs.len() > SHOWN { format!(" and {} more runs", runs.len() - SHOWN) } else { String::new() };
    format!(
        "{file}: interpolated {values} non-finite value{} in {} run{}: {}{more}",
        if values == 1 { "" } else { "s" },
        runs.len(),
        if runs.len() == 1 { "" } else { "s" },
        places.join("; ")
    )
}

/// Runs `import csv`.
pub fn import_csv(a: &ImportCsvArgs) -> Result<()> {
    let mapping = CsvMapping::load(&a.mapping)?;
    let map_name = show(&a.mapping);
    let mut session = if a.new_session {
        if a.session.join(SESSION_FILE).exists() {
            bail!("{} already holds a session; leave out --new-session to add to it", show(&a.session));
        }
        let profile = profile_for_new_session(&mapping, &a.mapping)?;
        let name = a.session.file_name().map_or_else(|| "imported".to_string(), |n| n.to_string_lossy().into_owned());
        let mut s = Session::new(name, profile);
        s.description = format!("imported with {map_name}");
        s
    } else {
        if !a.session.join(SESSION_FILE).exists() {
            bail!("{} holds no session: create one with `grasplab simulate` or add --new-session", show(&a.session));
        }
        Session::load(&a.session)?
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
        user: a.user.clone(),
        labels: a.labels.clone(),
        resample: a.resample,
        contacts: a.contacts.then_some(params),
        split: a.split,
        interpolate_non_finite: a.interpolate_non_finite,
    };
    let import = prepare_csv_import(&session, &mapping, &a.files, &opts)?;
    for w in &import.warnings {
        eprintln!("warning: {w}");
    }
    let notes = import.notes.clone();
    import.apply_to(&mut session);
    session.save(&a.session)?;
    for n in notes {
        println!("{n}");
    }
    println!("imported {} files into {}", a.files.len(), show(&a.session));
    Ok(())
}

/// The frame period of a demonstration in HTK's 100 ns units: its median
/// step, else the profile's nominal rate.
pub fn period_100ns(d: &Demonstration, profile: &DeviceProfile) -> Result<u32> {
    let secs = median_period(&d.timestamps).unwrap_or(1.0 / profile.frame_rate_hz);
    let units = (secs * 1e7).round();
    if !(units >= 1.0 && units <= f64::from(i32::MAX)) {
        bail!("demonstration {}: frame period {secs} s does not fit an HTK header", d.id);
    }
    Ok(units as u32)
}

/// The clock of a demonstration's timestamps (the profile's period when
/// there are fewer than two or they repeat a time).
pub fn clock_of(d: &Demonstration, profile: &DeviceProfile) -> Result<FrameClock> {
    FrameClock::from_timestamps(d.timestamps.clone())
        .or_else(|| FrameClock::from_period(1.0 / profile.frame_rate_hz))
        .ok_or_else(|| anyhow!("the profile's frame rate {} Hz gives no clock", profile.frame_rate_hz))
}

fn load_with_demo(dir: &Path, id: &str) -> Result<(Session, usize)> {
    let session = Session::load(dir)?;
    let i = session.demonstrations.iter().position(|d| d.id == id).ok_or_else(|| {
        anyhow!("{}: no demonstration {id:?} ({} demonstrations)", show(dir), session.demonstrations.len())
    })?;
    Ok((session, i))
}

/// Writes the tiers `wanted` of demonstration `d` to `out` in `format`
/// (EAF and TextGrid: all tiers in one file; a `.lab` file: exactly one tier)
/// and returns the names of the tiers written.
pub fn write_demo_tiers(
    session: &Session,
    d: &Demonstration,
    wanted: &[TierChoice],
    format: TierFormat,
    out: &Path,
) -> Result<Vec<String>> {
    let mut tiers = Vec::with_capacity(wanted.len());
    for t in wanted {
        let segs = t.of(d).ok_or_else(|| anyhow!("demonstration {} has no {} labels", d.id, t.name()))?;
        tiers.push(Tier::new(t.name(), segs.to_vec()));
    }
    if tiers.is_empty() {
        bail!("demonstration {} has no reference, hypothesis or truth labels to export", d.id);
    }
    match format {
        TierFormat::Eaf => write_eaf_file(out, &tiers, &clock_of(d, &session.profile)?)?,
        TierFormat::Textgrid => write_textgrid_file(out, &tiers, &clock_of(d, &session.profile)?)?,
        TierFormat::Lab => {
            if tiers.len() != 1 {
                bail!("a .lab file holds one tier; name one with --tier");
            }
            let labels = segments_to_labels(&tiers[0].segments, period_100ns(d, &session.profile)?, false)?;
            write_lab_file(out, &labels)?;
        }
    }
    Ok(tiers.into_iter().map(|t| t.name).collect())
}

/// Runs `export tiers`.
pub fn export_tiers(a: &ExportTiersArgs) -> Result<()> {
    let (session, i) = load_with_demo(&a.session, &a.demo)?;
    let d = &session.demonstrations[i];
    let wanted: Vec<TierChoice> = if !a.tier.is_empty() {
        a.tier.clone()
    } else if a.format == TierFormat::Lab {
        vec![TierChoice::Reference]
    } else {
        [TierChoice::Reference, TierChoice::Hypothesis, TierChoice::Truth]
            .into_iter()
            .filter(|t| t.of(d).is_some())
            .collect()
    };
    let names = write_demo_tiers(&session, d, &wanted, a.format, &a.out)?;
    println!("wrote tiers {} of {} to {}", names.join(", "), d.id, show(&a.out));
    Ok(())
}

/// The format of a tier file: `given`, else from the extension
/// (.eaf, .TextGrid, .lab or .rec).
pub fn format_of(path: &Path, given: Option<TierFormat>) -> Result<TierFormat> {
    if let Some(f) = given {
        return Ok(f);
    }
    let ext = path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase()).unwrap_or_default();
    match ext.as_str() {
        "eaf" => Ok(TierFormat::Eaf),
        "textgrid" => Ok(TierFormat::Textgrid),
        "lab" | "rec" => Ok(TierFormat::Lab),
        _ => bail!("{}: cannot tell the format from the extension; give --format", show(path)),
    }
}

/// The name [`read_tier_file`] gives the one tier of an HTK label file.
pub const LAB_TIER: &str = "lab";

/// Reads the tiers of a tier file, timed by demonstration `d`'s clock (an
/// HTK label file gives one tier, named [`LAB_TIER`]).
pub fn read_tier_file(session: &Session, d: &Demonstration, path: &Path, format: TierFormat) -> Result<Vec<Tier>> {
    Ok(match format {
        TierFormat::Eaf => read_eaf_file(path, &clock_of(d, &session.profile)?)?,
        TierFormat::Textgrid => read_textgrid_file(path, &clock_of(d, &session.profile)?)?,
        TierFormat::Lab => vec![Tier::new(LAB_TIER, read_lab_segments_file(path, period_100ns(d, &session.profile)?)?)],
    })
}

/// Checks segments read from `file` can be demonstration `d`'s reference:
/// not empty, every label a class of the session, covering its frames.
pub fn check_reference(session: &Session, d: &Demonstration, segments: &[Segment], file: &str) -> Result<()> {
    if segments.is_empty() {
        bail!("{file}: the tier has no labelled segment");
    }
    if let Some(s) = segments.iter().find(|s| session.inventory.get(&s.label).is_none()) {
        bail!("{file}: label {:?} (frames {}-{}) is not a class of the session", s.label, s.start, s.end);
    }
    check_segments(segments, d.frame_count()).map_err(|e| anyhow!("{file}: {e}"))?;
    Ok(())
}

/// Runs `import tiers`.
pub fn import_tiers(a: &ImportTiersArgs) -> Result<()> {
    let (mut session, i) = load_with_demo(&a.session, &a.demo)?;
    let file = show(&a.file);
    let segments = {
        let d = &session.demonstrations[i];
        let format = format_of(&a.file, a.format)?;
        let tiers = read_tier_file(&session, d, &a.file, format)?;
        let names: Vec<String> = tiers.iter().map(|t| t.name.clone()).collect();
        let found = if format == TierFormat::Lab {
            tiers.into_iter().next()
        } else {
            tiers.into_iter().find(|t| t.name == a.tier)
        };
        let segments = found.map(|t| t.segments).ok_or_else(|| {
            anyhow!(
                "{file}: no tier {:?} (it has: {})",
                a.tier,
                if names.is_empty() { "none".into() } else { names.join(", ") }
            )
        })?;
        if segments.is_empty() {
            bail!("{file}: tier {:?} has no labelled segment", a.tier);
        }
        check_reference(&session, d, &segments, &file)?;
        segments
    };
    let n = segments.len();
    session.demonstrations[i].reference = Some(segments);
    session.validate()?;
    Session::save_demonstration(&a.session, &session.demonstrations[i])?;
    println!("set the reference labels of {} from tier {:?} of {file}: {n} segments", a.demo, a.tier);
    Ok(())
}

/// Segments as an MLF entry for a demonstration.
fn mlf_entry(id: &str, ext: &str, segs: &[Segment], period: u32, scores: bool) -> Result<MlfEntry> {
    Ok(MlfEntry {
        pattern: format!("*/{id}.{ext}"),
        labels: segments_to_labels(segs, period, scores).with_context(|| format!("demonstration {id}"))?,
    })
}

/// Runs `htk export`.
pub fn htk_export(a: &HtkExportArgs) -> Result<()> {
    let session = Session::load(&a.session)?;
    let tm = match &a.models {
        Some(name) => Some(TrainedModels::from_session(&session, name)?),
        None => None,
    };
    let spec = match &tm {
        Some(t) => t.spec.clone(),
        None => TrainSpec::with_features(a.features.map_or(FeatureSet::AngTac, FeatureSet::from)),
    };
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", show(&a.out)))?;
    let mask = spec.mask.as_ref().unwrap_or(&session.mask);
    let names = feature_names(&spec.features, &session.profile, mask);
    let (mut words, mut reference, mut truth, mut hyp) =
        (Mlf::default(), Mlf::default(), Mlf::default(), Mlf::default());
    let mut scp = String::new();
    for d in &session.demonstrations {
        let period = period_100ns(d, &session.profile)?;
        let obs = features_of(&session, d, &spec).with_context(|| format!("features of {}", d.id))?;
        let path = a.out.join(format!("{}.htk", d.id));
        write_param_file(&path, &HtkParams::user(obs, period))?;
        scp.push_str(&show(&path));
        scp.push('\n');
        words
            .entries
            .push(MlfEntry { pattern: format!("*/{}.lab", d.id), labels: transcription_to_labels(&d.transcription) });
        if let Some(r) = &d.reference {
            reference.entries.push(mlf_entry(&d.id, "lab", r, period, false)?);
        }
        if let Some(t) = &d.truth {
            truth.entries.push(mlf_entry(&d.id, "lab", t, period, false)?);
        }
        let h = match &a.models {
            Some(name) => session.results.iter().find(|r| &r.model_set == name && r.demo == d.id).map(|r| &r.segments),
            None => d.hypothesis.as_ref().map(|h| &h.segments),
        };
        if let Some(h) = h {
            hyp.entries.push(mlf_entry(&d.id, "rec", h, period, true)?);
        }
    }
    let write_text = |name: &str, text: &str| -> Result<()> {
        let p = a.out.join(name);
        std::fs::write(&p, text).with_context(|| format!("writing {}", show(&p)))
    };
    write_text("files.scp", &scp)?;
    write_text("features.txt", &(names.join("\n") + "\n"))?;
    let mut written = vec![format!("{} parameter files of {} features", session.demonstrations.len(), names.len())];
    for (name, mlf) in [("words.mlf", &words), ("reference.mlf", &reference), ("truth.mlf", &truth), ("hyp.mlf", &hyp)]
    {
        if !mlf.entries.is_empty() || name == "words.mlf" {
            write_mlf_file(a.out.join(name), mlf)?;
            written.push(format!("{name} ({} entries)", mlf.entries.len()));
        }
    }
    if let Some(t) = &tm {
        write_mmf_file(a.out.join("models.mmf"), &t.models, ParmKind::USER)?;
        written.push(format!("models.mmf ({} models)", t.models.models.len()));
    }
    println!("exported {} to {}: {}", show(&a.session), show(&a.out), written.join(", "));
    Ok(())
}
