//! CSV recordings into a session: the options of `grasplab import csv` and of
//! the app's import dialog, read and checked into a [`DemoImport`] before the
//! session is touched, so a failed import changes nothing.
//!
//! Each file is one demonstration ([`prepare_csv_import`]), or a labels
//! manifest names the files with their users, grasps and splits
//! ([`prepare_manifest_import`], [`Manifest`]), optionally joining the files
//! of one group into one demonstration: the next file's first frame comes
//! [`ImportSettings::join_gap_ms`] after the previous file's last, so the join
//! is a gap of the time axis. Every demonstration's gaps are reported
//! ([`GapReport`]: count, time missing, longest, fraction of the time); with
//! resampling, steps longer than [`ImportSettings::max_gap_ms`] are not
//! interpolated across. A recording in which no time passes, or whose every
//! step is a gap, is refused.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use anyhow::{anyhow, bail, Context, Result};

use crate::data::contacts::{reference_with_report, ContactParams};
use crate::data::timing::{median_period, GapParams, GapReport};
use crate::data::{Demonstration, DeviceProfile, RawFrames, Session, UserRecord};
use crate::formats::csv_import::{
    read_csv_file_with, read_csv_with, resample_within, CsvImportError, CsvMapping, InterpolatedRun, NonFinite,
    Recording, DEFAULT_MAX_GAP_MS,
};
use crate::model::ClassRole;

pub use super::manifest::Manifest;
use super::show;

/// Which split imported demonstrations join.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SplitJoin {
    /// The training split.
    Train,
    /// The test split.
    Test,
    /// Neither.
    None,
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
pub fn profile_for_new_session(mapping: &CsvMapping, mapping_path: &Path) -> Result<DeviceProfile> {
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

/// The transcription of `grasps`: each followed by the session's release
/// class, or by nothing when its inventory has none (tasks without a release:
/// reach and hold until the recording stops).
pub fn transcription_for(session: &Session, grasps: &[String]) -> Result<Vec<String>> {
    transcription_with(session, grasps, true)
}

/// [`transcription_for`] with a choice: `with_release` false never appends
/// the release class (`import csv --no-release`).
pub fn transcription_with(session: &Session, grasps: &[String], with_release: bool) -> Result<Vec<String>> {
    let inv = &session.inventory;
    let release = if with_release { inv.first_with_role(ClassRole::Release).map(str::to_string) } else { None };
    let mut out = Vec::with_capacity(grasps.len() * 2);
    for g in grasps {
        if inv.role_of(g) != Some(ClassRole::Grasp) {
            bail!(
                "label {g:?}: not a grasp of the session (its grasps are: {})",
                inv.names_with_role(ClassRole::Grasp).join(", ")
            );
        }
        out.push(g.clone());
        if let Some(r) = &release {
            out.push(r.clone());
        }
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

/// The default [`ImportSettings::join_gap_ms`].
pub const DEFAULT_JOIN_GAP_MS: f64 = 1000.0;

/// Settings of `import csv` beyond [`CsvImportOptions`]: gap detection,
/// resampling across gaps, transcriptions without release, joining files.
#[derive(Debug, Clone, PartialEq)]
pub struct ImportSettings {
    /// When a step between frames is a gap (reported per file).
    pub gaps: GapParams,
    /// `resample` never interpolates across a step longer than this (ms):
    /// those frames are left out ([`resample_within`]).
    pub max_gap_ms: f64,
    /// Transcribe the grasps without the release class (also what happens
    /// when the session's inventory has no release class).
    pub no_release: bool,
    /// With a manifest, join the files of one group into one demonstration.
    pub concat: bool,
    /// The time put between two joined files (ms); it is recorded as a gap.
    pub join_gap_ms: f64,
    /// Told how many bytes of the files were read so far, as they are read
    /// (a progress bar for long imports).
    pub on_read: Option<ReadObserver>,
}

/// A callback told the running total of bytes read by an import.
#[derive(Clone)]
pub struct ReadObserver(pub std::sync::Arc<dyn Fn(u64) + Send + Sync>);

impl std::fmt::Debug for ReadObserver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("ReadObserver")
    }
}

impl PartialEq for ReadObserver {
    /// Observers do not change what an import does: any two are equal.
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

/// A reader that adds what it reads to a running total and tells the observer.
struct Observed<'a, R> {
    inner: R,
    total: &'a std::cell::Cell<u64>,
    observer: &'a ReadObserver,
}

impl<R: std::io::Read> std::io::Read for Observed<'_, R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        self.total.set(self.total.get() + n as u64);
        (self.observer.0)(self.total.get());
        Ok(n)
    }
}

/// Reads one CSV file, telling `observer` (when given) of the bytes read.
fn read_file(
    path: &Path,
    mapping: &CsvMapping,
    profile: &DeviceProfile,
    policy: NonFinite,
    observer: Option<&ReadObserver>,
    total: &std::cell::Cell<u64>,
) -> Result<(Recording, Vec<InterpolatedRun>)> {
    let Some(observer) = observer else { return Ok(read_csv_file_with(path, mapping, profile, policy)?) };
    let name = show(path);
    let f = std::fs::File::open(path).map_err(|e| CsvImportError::Io { file: name.clone(), source: e })?;
    let reader = Observed { inner: std::io::BufReader::new(f), total, observer };
    Ok(read_csv_with(&name, reader, mapping, profile, policy)?)
}

impl Default for ImportSettings {
    fn default() -> Self {
        Self {
            gaps: GapParams::default(),
            max_gap_ms: DEFAULT_MAX_GAP_MS,
            no_release: false,
            concat: false,
            join_gap_ms: DEFAULT_JOIN_GAP_MS,
            on_read: None,
        }
    }
}

impl ImportSettings {
    /// Checks every number is usable.
    pub fn check(&self) -> Result<()> {
        self.gaps.check().map_err(|e| anyhow!("gap detection: {e}"))?;
        if !(self.max_gap_ms.is_finite() && self.max_gap_ms >= 0.0) {
            bail!(
                "the longest step to interpolate across must be a non-negative number of ms, got {}",
                self.max_gap_ms
            );
        }
        if !(self.join_gap_ms.is_finite() && self.join_gap_ms > 0.0) {
            bail!("the time between joined files must be a positive number of ms, got {}", self.join_gap_ms);
        }
        Ok(())
    }
}

/// CSV recordings read and checked, ready to join a session: the session is
/// changed only by [`DemoImport::apply_to`], so a failed import changes nothing.
#[derive(Debug, Clone, PartialEq)]
pub struct DemoImport {
    /// The new demonstrations, in file (or manifest) order.
    pub demos: Vec<Demonstration>,
    /// Which split each demonstration joins (same order as `demos`).
    pub splits: Vec<SplitJoin>,
    /// The gaps of each demonstration (same order as `demos`).
    pub gaps: Vec<GapReport>,
    /// Users the session does not know yet.
    pub new_users: Vec<UserRecord>,
    /// One line per demonstration (frames, duration, period, gaps, contacts), then the users added.
    pub notes: Vec<String>,
    /// What went wrong without stopping the import (a file without contacts...).
    pub warnings: Vec<String>,
}

impl DemoImport {
    /// Adds the users and demonstrations to `session` (and to the splits).
    pub fn apply_to(self, session: &mut Session) {
        session.users.extend(self.new_users);
        for (d, split) in self.demos.into_iter().zip(self.splits) {
            match split {
                SplitJoin::Train => session.split.train.push(d.id.clone()),
                SplitJoin::Test => session.split.test.push(d.id.clone()),
                SplitJoin::None => {}
            }
            session.demonstrations.push(d);
        }
    }
}

/// One demonstration to make: its files (one, or several joined in order).
#[derive(Debug, Clone, PartialEq)]
struct Planned {
    id: String,
    user: String,
    grasps: Vec<String>,
    split: SplitJoin,
    files: Vec<PathBuf>,
    /// Where it was asked for, for errors ("manifest.csv:4", or the file).
    origin: String,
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
    prepare_csv_import_with(session, mapping, files, opts, &ImportSettings::default())
}

/// [`prepare_csv_import`] with the settings for gaps, release and joining.
pub fn prepare_csv_import_with(
    session: &Session,
    mapping: &CsvMapping,
    files: &[PathBuf],
    opts: &CsvImportOptions,
    settings: &ImportSettings,
) -> Result<DemoImport> {
    if opts.user.trim().is_empty() {
        bail!("the user must have a name");
    }
    if let Some(params) = &opts.contacts {
        if opts.labels.is_empty() {
            params.check().map_err(|e| anyhow!("contact detector: {e}"))?;
            bail!("labelling contacts needs the grasps performed; give at least one");
        }
    }
    let planned: Vec<Planned> = files
        .iter()
        .map(|f| Planned {
            id: demo_id_for(f),
            user: opts.user.clone(),
            grasps: opts.labels.clone(),
            split: opts.split,
            files: vec![f.clone()],
            origin: show(f),
        })
        .collect();
    build_import(session, mapping, planned, opts, settings)
}

/// The demonstrations a labels manifest asks for ([`Manifest`]): per entry its
/// user, grasps, split and id; with `settings.concat` the entries of one group
/// joined, in manifest order, into one demonstration. `opts.user`, when not
/// empty, is the user of entries without one; `opts.split` the split of
/// entries without one; `opts.labels` must be empty (the manifest has them).
pub fn prepare_manifest_import(
    session: &Session,
    mapping: &CsvMapping,
    manifest: &Manifest,
    opts: &CsvImportOptions,
    settings: &ImportSettings,
) -> Result<DemoImport> {
    if !opts.labels.is_empty() {
        bail!("{}: the manifest gives each file's grasps; leave out the labels", show(&manifest.path));
    }
    let mut planned: Vec<Planned> = Vec::new();
    // Group key -> index into `planned`.
    let mut groups: std::collections::BTreeMap<String, usize> = std::collections::BTreeMap::new();
    for e in &manifest.entries {
        let user = match (&e.user, opts.user.trim()) {
            (Some(u), _) => u.clone(),
            (None, u) if !u.is_empty() => u.to_string(),
            (None, _) => bail!("{}: no user for {} (give the manifest a user column or --user)", e.origin, e.file_text),
        };
        let split = e.split.unwrap_or(opts.split);
        if let (true, Some(g)) = (settings.concat, &e.group) {
            if let Some(&k) = groups.get(g) {
                let p = &mut planned[k];
                if p.user != user {
                    bail!("{}: group {g:?} is by user {:?} in {}, here by {user:?}", e.origin, p.user, p.origin);
                }
                if p.split != split {
                    bail!("{}: group {g:?} joins split {:?} in {}, here {split:?}", e.origin, p.split, p.origin);
                }
                if let Some(id) = &e.demo {
                    if *id != p.id {
                        bail!("{}: group {g:?} is demonstration {:?} in {}, here {id:?}", e.origin, p.id, p.origin);
                    }
                }
                p.grasps.extend(e.grasps.iter().cloned());
                p.files.push(e.file.clone());
                continue;
            }
            groups.insert(g.clone(), planned.len());
            planned.push(Planned {
                id: e.demo.clone().unwrap_or_else(|| sanitize_id(g)),
                user,
                grasps: e.grasps.clone(),
                split,
                files: vec![e.file.clone()],
                origin: e.origin.clone(),
            });
            continue;
        }
        planned.push(Planned {
            id: e.demo.clone().unwrap_or_else(|| demo_id_for(&e.file)),
            user,
            grasps: e.grasps.clone(),
            split,
            files: vec![e.file.clone()],
            origin: e.origin.clone(),
        });
    }
    if planned.is_empty() {
        bail!("{}: the manifest names no file", show(&manifest.path));
    }
    let mut import = build_import(session, mapping, planned, opts, settings)?;
    if !settings.concat && manifest.entries.iter().any(|e| e.group.is_some()) {
        import.notes.push(format!(
            "{}: the group column was not used (each file is its own demonstration; --concat joins groups)",
            show(&manifest.path)
        ));
    }
    Ok(import)
}

/// A demonstration id from free text (a group key): as [`demo_id_for`] does with a file stem.
fn sanitize_id(text: &str) -> String {
    demo_id_for(Path::new(&format!("{text}.csv")))
}

/// Reads and checks what `planned` asks for.
fn build_import(
    session: &Session,
    mapping: &CsvMapping,
    planned: Vec<Planned>,
    opts: &CsvImportOptions,
    settings: &ImportSettings,
) -> Result<DemoImport> {
    mapping.check(&session.profile)?;
    settings.check()?;
    if let Some(params) = &opts.contacts {
        params.check().map_err(|e| anyhow!("contact detector: {e}"))?;
    }
    if let Some(hz) = opts.resample {
        if !(hz.is_finite() && hz > 0.0) {
            bail!("resampling to {hz} Hz: the rate must be a positive number of Hz");
        }
    }
    // Ids: unique among the demonstrations and new to the session; labels known.
    let mut ids = BTreeSet::new();
    let mut transcriptions = Vec::with_capacity(planned.len());
    for p in &planned {
        if let Err(reason) = check_id(&p.id) {
            bail!("{}: {reason}", p.origin);
        }
        if session.demonstration(&p.id).is_some() {
            bail!("{}: the session already has a demonstration {:?} (rename the file)", p.origin, p.id);
        }
        if !ids.insert(p.id.clone()) {
            bail!("{}: two files give the demonstration id {:?}", p.origin, p.id);
        }
        if p.user.trim().is_empty() {
            bail!("{}: the user must have a name", p.origin);
        }
        if opts.contacts.is_some() && p.grasps.is_empty() {
            bail!("{}: labelling contacts needs the grasps performed; give at least one", p.origin);
        }
        let t = transcription_with(session, &p.grasps, !settings.no_release).with_context(|| p.origin.clone())?;
        transcriptions.push(t);
    }
    let mut out = DemoImport {
        demos: Vec::new(),
        splits: Vec::new(),
        gaps: Vec::new(),
        new_users: Vec::new(),
        notes: Vec::new(),
        warnings: Vec::new(),
    };
    let policy = if opts.interpolate_non_finite { NonFinite::Interpolate } else { NonFinite::Refuse };
    let max_gap_s = settings.max_gap_ms / 1000.0;
    let read_so_far = std::cell::Cell::new(0u64);
    for (p, transcription) in planned.iter().zip(transcriptions) {
        let mut timestamps: Vec<f64> = Vec::new();
        let mut data: Vec<f64> = Vec::new();
        let mut left_out = 0usize;
        for f in &p.files {
            let name = show(f);
            let (mut rec, repaired) =
                read_file(f, mapping, &session.profile, policy, settings.on_read.as_ref(), &read_so_far)?;
            if !repaired.is_empty() {
                out.warnings.push(interpolation_warning(&name, &repaired));
            }
            if let Some(cut) = &rec.cut_last_row {
                out.warnings.push(format!(
                    "{name}: the last row (line {}, {} fields) is left out: {} (a logger stopped while writing it?)",
                    cut.line, cut.fields, cut.reason
                ));
            }
            if let Some(spread) = crate::data::timing::spread_repeated(&mut rec.timestamps) {
                out.notes.push(format!("{name}: {}", spread.note()));
            }
            if median_period(&rec.timestamps).is_none() {
                bail!(
                    "{name}: no time passes in the recording ({} row{}, all at the same time): it has no frame \
                     period and nothing to recognise",
                    rec.len(),
                    if rec.len() == 1 { "" } else { "s" }
                );
            }
            if let Some(hz) = opts.resample {
                let (r, absent) = resample_within(&rec, hz, Some(max_gap_s), &name)?;
                rec = r;
                left_out += absent;
            }
            // Joined files continue the time axis after a gap of join_gap_ms.
            let shift = timestamps.last().map_or(0.0, |&t| t + settings.join_gap_ms / 1000.0);
            timestamps.extend(rec.timestamps.iter().map(|t| t + shift));
            data.extend_from_slice(&rec.raw.data);
        }
        let n = session.profile.channel_count();
        let raw = RawFrames::new(n, data)
            .ok_or_else(|| anyhow!("{}: the frames do not fit the profile's {n} channels", p.origin))?;
        let demo_place = p.files.first().map_or_else(|| p.origin.clone(), |f| show(f));
        let mut demo = Demonstration {
            id: p.id.clone(),
            user: p.user.clone(),
            timestamps,
            raw,
            profile: session.profile.name.clone(),
            transcription,
            reference: None,
            truth: None,
            hypothesis: None,
        };
        demo.validate(Some(n)).with_context(|| demo_place.clone())?;
        let report = GapReport::of(&demo.timestamps, &settings.gaps);
        if report.gaps.len() + 1 >= demo.frame_count() && demo.frame_count() > 1 {
            bail!(
                "{demo_place}: every step between its {} frames is a gap ({}): nothing was recorded between them",
                demo.frame_count(),
                report.summary()
            );
        }
        let mut line = format!(
            "{}: {} frames, {:.2} s, median period {}, {}",
            p.id,
            demo.frame_count(),
            demo.duration(),
            report.median_period_s.map_or_else(|| "-".to_string(), |p| format!("{:.2} ms", p * 1000.0)),
            report.summary()
        );
        if p.files.len() > 1 {
            let names: Vec<String> = p.files.iter().map(|f| show(f)).collect();
            line.push_str(&format!(
                "; joined {} files ({}) with {} ms between them",
                p.files.len(),
                names.join(", "),
                settings.join_gap_ms
            ));
        }
        if let Some(hz) = opts.resample {
            line.push_str(&format!(", resampled to {hz} Hz"));
            if left_out > 0 {
                line.push_str(&format!(
                    " ({left_out} frames left out in steps longer than {} ms)",
                    settings.max_gap_ms
                ));
            }
        }
        out.notes.push(line);
        if report.fraction_missing > 0.5 {
            out.warnings.push(format!(
                "{demo_place}: {:.1} % of the recording's time is missing in gaps ({})",
                100.0 * report.fraction_missing,
                report.summary()
            ));
        }
        if let Some(params) = &opts.contacts {
            let labels = reference_with_report(
                &demo.raw,
                &demo.timestamps,
                &demo.transcription,
                &session.profile,
                &session.mask,
                &session.inventory,
                params,
            );
            out.notes.push(format!("{}: {}", p.id, labels.report.summary()));
            match labels.segments {
                Ok(segs) => {
                    let grasps = segs.iter().filter(|s| session.inventory.role_of(&s.label) == Some(ClassRole::Grasp));
                    let starts: Vec<String> = grasps.map(|s| format!("{}@{}", s.label, s.start)).collect();
                    out.notes.push(format!("{}: reference from contacts: {}", p.id, starts.join(" ")));
                    demo.reference = Some(segs);
                }
                Err(e) => out.warnings.push(format!("{demo_place}: no reference labels from contacts: {e}")),
            }
        }
        out.demos.push(demo);
        out.splits.push(p.split);
        out.gaps.push(report);
    }
    let mut added = BTreeSet::new();
    for p in &planned {
        if session.user(&p.user).is_none() && added.insert(p.user.clone()) {
            out.new_users.push(UserRecord {
                id: p.user.clone(),
                description: String::new(),
                calibration: None,
                calibration_poses: None,
                hand_scale: None,
            });
            out.notes.push(format!("added user {:?} (no calibration yet: the profile's nominal one applies)", p.user));
        }
    }
    Ok(out)
}

/// Checks an id would be accepted by the session (the same rule as its files).
fn check_id(id: &str) -> std::result::Result<(), String> {
    let ok = !id.is_empty()
        && id.len() <= 128
        && !id.starts_with('.')
        && id.chars().all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'));
    if ok {
        Ok(())
    } else {
        Err(format!("demonstration id {id:?} must be 1-128 characters of A-Z a-z 0-9 _ - . and not start with '.'"))
    }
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
