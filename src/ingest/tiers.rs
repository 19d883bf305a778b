//! Label tiers in and out of a session: ELAN EAF, Praat TextGrid and HTK
//! label files, timed by each demonstration's recorded clock (`grasplab
//! import tiers` / `export tiers` and the app's File menu).

use std::path::{Path, PathBuf};

use anyhow::{anyhow, bail, Result};

use crate::data::demonstration::check_segments;
use crate::data::timing::median_period;
use crate::data::{Demonstration, DeviceProfile, Session};
use crate::formats::eaf::{read_eaf_file, write_eaf_file};
use crate::formats::htk_label::{read_lab_segments_file, segments_to_labels, write_lab_file};
use crate::formats::label_sheet::{read_label_sheet_file, write_label_sheet_string, LabelSheet};
use crate::formats::textgrid::{read_textgrid_file, write_textgrid_file};
use crate::formats::{FrameClock, Tier};
use crate::model::{ClassRole, Segment};

use super::show;

/// The tiers a demonstration has.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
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
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TierFormat {
    /// ELAN annotation file.
    Eaf,
    /// Praat TextGrid (long text format).
    Textgrid,
    /// HTK label file (one tier).
    Lab,
    /// A timed label sheet (CSV or tab-separated; [`crate::formats::label_sheet`]):
    /// many recordings in one table, one tier per value of its tier column.
    Sheet,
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

/// The clock of a demonstration's timestamps. Frames that share a time (a
/// session imported before `import csv` spread them) get times of their own
/// as at import ([`crate::data::timing::spread_repeated`]); the profile's
/// period is used only with fewer than two frames or no time passing.
pub fn clock_of(d: &Demonstration, profile: &DeviceProfile) -> Result<FrameClock> {
    FrameClock::from_timestamps(d.timestamps.clone())
        .or_else(|| {
            let mut ts = d.timestamps.clone();
            crate::data::timing::spread_repeated(&mut ts)?;
            FrameClock::from_timestamps(ts)
        })
        .or_else(|| FrameClock::from_period(1.0 / profile.frame_rate_hz))
        .ok_or_else(|| anyhow!("the profile's frame rate {} Hz gives no clock", profile.frame_rate_hz))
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
                bail!("a .lab file holds one tier; choose one of the {} tiers", tiers.len());
            }
            let labels = segments_to_labels(&tiers[0].segments, period_100ns(d, &session.profile)?, false)?;
            write_lab_file(out, &labels)?;
        }
        TierFormat::Sheet => {
            let clock = clock_of(d, &session.profile)?;
            let rows: Vec<_> = tiers
                .iter()
                .flat_map(|t| {
                    t.segments.iter().map(|g| {
                        let (a, b) = clock.segment_times(g);
                        (d.id.as_str(), t.name.as_str(), g.label.as_str(), a, b)
                    })
                })
                .collect();
            std::fs::write(out, write_label_sheet_string(&rows)?).map_err(|e| anyhow!("{}: {e}", show(out)))?;
        }
    }
    Ok(tiers.into_iter().map(|t| t.name).collect())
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
        "csv" | "tsv" | "txt" => Ok(TierFormat::Sheet),
        _ => bail!(
            "{}: cannot tell the tier format from the extension (.eaf, .TextGrid, .lab or .rec, or a label sheet: \
             .csv, .tsv, .txt)",
            show(path)
        ),
    }
}

/// The name [`read_tier_file`] gives the one tier of an HTK label file.
pub const LAB_TIER: &str = "lab";

/// The name [`read_tier_file`] gives the one tier of a label sheet without
/// a tier column.
pub const SHEET_TIER: &str = "sheet";

/// Reads the tiers of a tier file, timed by demonstration `d`'s clock (an
/// HTK label file gives one tier, named [`LAB_TIER`]; a label sheet the rows
/// naming `d`, one tier per value of its tier column, or one named
/// [`SHEET_TIER`] without one).
pub fn read_tier_file(session: &Session, d: &Demonstration, path: &Path, format: TierFormat) -> Result<Vec<Tier>> {
    Ok(match format {
        TierFormat::Eaf => read_eaf_file(path, &clock_of(d, &session.profile)?)?,
        TierFormat::Textgrid => read_textgrid_file(path, &clock_of(d, &session.profile)?)?,
        TierFormat::Lab => vec![Tier::new(LAB_TIER, read_lab_segments_file(path, period_100ns(d, &session.profile)?)?)],
        TierFormat::Sheet => sheet_tiers(session, d, &read_label_sheet_file(path)?)?,
    })
}

/// Whether a file of this format holds a single tier that is read whatever
/// tier name was asked for (an HTK label file, a sheet without tiers).
pub fn single_tier(format: TierFormat, tiers: &[Tier]) -> bool {
    format == TierFormat::Lab || (format == TierFormat::Sheet && tiers.len() == 1 && tiers[0].name == SHEET_TIER)
}

/// Demonstration `d`'s reference from the tiers of one file read in
/// `format`: the tier named `name` (the only one, where the file holds a
/// single tier: [`single_tier`]), checked by [`fit_reference`]. Returns its
/// segments and notes; an error names the file and the tiers it has.
pub fn reference_from_tiers(
    session: &Session,
    d: &Demonstration,
    tiers: Vec<Tier>,
    format: TierFormat,
    name: &str,
    file: &str,
) -> Result<(Vec<Segment>, Vec<String>)> {
    let names: Vec<String> = tiers.iter().map(|t| t.name.clone()).collect();
    let found =
        if single_tier(format, &tiers) { tiers.into_iter().next() } else { tiers.into_iter().find(|t| t.name == name) };
    let found = found.ok_or_else(|| {
        anyhow!(
            "{file}: no tier {name:?} for {} (it has: {})",
            d.id,
            if names.is_empty() { "none".into() } else { names.join(", ") }
        )
    })?;
    fit_reference(session, d, &found, file)
}

/// The tiers a label sheet holds for demonstration `d`, timed by its clock;
/// an error naming the recordings the sheet has when none of its rows names `d`.
pub fn sheet_tiers(session: &Session, d: &Demonstration, sheet: &LabelSheet) -> Result<Vec<Tier>> {
    let clock = clock_of(d, &session.profile)?;
    let names = if sheet.has_tiers { sheet.tiers() } else { vec![SHEET_TIER.to_string()] };
    let mut out = Vec::new();
    for name in &names {
        if let Some(t) = sheet.tier_for(&d.id, name, &clock)? {
            out.push(Tier { name: name.clone(), ..t });
        }
    }
    if out.is_empty() {
        let recs = sheet.recordings();
        let shown: Vec<&str> = recs.iter().take(8).copied().collect();
        bail!(
            "{}: no row names demonstration {} (a row names a recording by its id or its file; the sheet names {}{})",
            sheet.name,
            d.id,
            shown.join(", "),
            if recs.len() > shown.len() { format!(" and {} more", recs.len() - shown.len()) } else { String::new() }
        );
    }
    Ok(out)
}

/// The recordings a label sheet names that are no demonstration of the
/// session (by id or file name), in the sheet's order.
pub fn sheet_unknown_recordings<'a>(session: &Session, sheet: &'a LabelSheet) -> Vec<&'a str> {
    sheet
        .recordings()
        .into_iter()
        .filter(|r| !session.demonstrations.iter().any(|d| crate::formats::label_sheet::names_demo(r, &d.id)))
        .collect()
}

/// Checks a tier read from `file` can be demonstration `d`'s reference:
/// not empty, every label a class of the session, inside its frames; returns
/// its segments and notes for the user.
///
/// A tier may run past the recording's last frame: an annotation tool's tier
/// ends with the video, and a glove stream often stops a moment earlier (a
/// driver's pause at the end, a logger stopped first). The tier is cut at the
/// last frame, and a note says so. A grasp or release that starts after the
/// last frame is refused: that tier describes something the recording does
/// not hold (often the file of another one). Intervals the reader left out
/// (covering no recorded frame: inside a gap) are named in a note too.
pub fn fit_reference(
    session: &Session,
    d: &Demonstration,
    tier: &Tier,
    file: &str,
) -> Result<(Vec<Segment>, Vec<String>)> {
    let mut segments = tier.segments.clone();
    let mut notes = Vec::new();
    if !tier.left_out.is_empty() {
        notes.push(format!(
            "{file}: {} interval(s) cover no recorded frame (inside a gap of the recording, or shorter than half \
             a frame) and are left out: {}",
            tier.left_out.len(),
            tier.left_out.join(", ")
        ));
    }
    if segments.is_empty() {
        bail!("{file}: the tier has no labelled segment");
    }
    if let Some(s) = segments.iter().find(|s| session.inventory.get(&s.label).is_none()) {
        bail!("{file}: label {:?} (frames {}-{}) is not a class of the session", s.label, s.start, s.end);
    }
    let frames = d.frame_count();
    if let Some(last) = frames.checked_sub(1) {
        let over = segments.last().map_or(0, |s| s.end.saturating_sub(last));
        if over > 0 {
            if let Some(s) = segments.iter().find(|s| {
                s.start > last
                    && matches!(session.inventory.role_of(&s.label), Some(ClassRole::Grasp | ClassRole::Release))
            }) {
                bail!(
                    "{file}: {} starts at frame {}, after the recording's last frame {last} ({frames} frames): \
                     is it the file of another recording?",
                    s.label,
                    s.start
                );
            }
            let dropped = segments.iter().filter(|s| s.start > last).count();
            segments.retain(|s| s.start <= last);
            if let Some(s) = segments.last_mut() {
                s.end = s.end.min(last);
            }
            notes.push(format!(
                "{file}: the tier runs {over} frame(s) past the recording's last frame {last}; cut there{}",
                if dropped > 0 { format!(" ({dropped} segment(s) after it dropped)") } else { String::new() }
            ));
        }
    }
    if segments.is_empty() {
        bail!("{file}: the tier has no labelled segment inside the recording");
    }
    check_segments(&segments, frames).map_err(|e| anyhow!("{file}: {e}"))?;
    Ok((segments, notes))
}

/// The tier formats with a name for people and their file extension.
pub const EXPORT_FORMATS: [(TierFormat, &str, &str); 4] = [
    (TierFormat::Eaf, "ELAN (.eaf)", "eaf"),
    (TierFormat::Textgrid, "Praat TextGrid", "TextGrid"),
    (TierFormat::Lab, "HTK label files (.lab/.rec)", "lab"),
    (TierFormat::Sheet, "label sheet (.csv)", "csv"),
];

/// The file extension of a format.
pub fn extension(format: TierFormat) -> &'static str {
    EXPORT_FORMATS.iter().find(|f| f.0 == format).map_or("txt", |f| f.2)
}

/// What an export wrote.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ExportReport {
    /// The files written.
    pub written: Vec<PathBuf>,
    /// Demonstrations left out because they have neither tier.
    pub skipped: Vec<String>,
}

/// Writes the reference and hypothesis tiers of `demos`. With `folder` set,
/// `dest` is a folder and each demonstration goes to `<id>.<ext>` in it;
/// otherwise `dest` is the file for the one demonstration. For HTK the
/// reference goes to `.lab` and the hypothesis to `.rec` beside it.
pub fn export_tiers(
    session: &Session,
    demos: &[&Demonstration],
    format: TierFormat,
    dest: &Path,
    folder: bool,
) -> Result<ExportReport> {
    if !folder && demos.len() != 1 {
        bail!("exporting {} demonstrations needs a folder", demos.len());
    }
    if folder {
        std::fs::create_dir_all(dest).map_err(|e| anyhow::anyhow!("creating {}: {e}", dest.display()))?;
    }
    let mut report = ExportReport::default();
    for d in demos {
        let base = if folder { dest.join(format!("{}.{}", d.id, extension(format))) } else { dest.to_path_buf() };
        let present: Vec<TierChoice> =
            [TierChoice::Reference, TierChoice::Hypothesis].into_iter().filter(|t| t.of(d).is_some()).collect();
        if present.is_empty() {
            report.skipped.push(d.id.clone());
            continue;
        }
        if format == TierFormat::Lab {
            for t in present {
                let path = base.with_extension(if t == TierChoice::Reference { "lab" } else { "rec" });
                write_demo_tiers(session, d, &[t], format, &path)?;
                report.written.push(path);
            }
        } else {
            write_demo_tiers(session, d, &present, format, &base)?;
            report.written.push(base);
        }
    }
    Ok(report)
}
