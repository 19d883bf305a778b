//! Timed label sheets: one CSV or tab-separated table holding the labelled
//! intervals of many recordings, one interval per row. This is how labs keep
//! the grasp onsets and offsets an experimenter read off a video, and what
//! ELAN's "Export as tab-delimited text" and most spreadsheets write.
//!
//! ```text
//! file,label,start,end
//! rec/p1_task01.csv,bottle,1.20,3.45
//! rec/p1_task01.csv,RLS,3.45,3.90
//! p1_task02,ball,0.95,2.80
//! ```
//!
//! - The first row names the columns (any order, case and surrounding spaces
//!   ignored): the recording (`file`, `demo`, `recording` or `trial`), the
//!   label (`label`, `annotation`, `class`, `grasp` or `object`), the start
//!   (`start`, `begin`, `onset`, `begin time`) and the end (`end`, `stop`,
//!   `offset`, `end time`) or the `duration`; optionally a `tier` (ELAN's tier
//!   name). ELAN's time headers are read too (`Begin Time - ss.msec`,
//!   `End Time - hh:mm:ss.ms`, `Duration - msec`...).
//! - The delimiter is the header's: a tab, else `;`, else `,`.
//! - Times are seconds from the start of the recording (its first frame at
//!   0 s). A header ending in `ms`, `(ms)`, `_ms` or `msec` (but not ELAN's
//!   `ss.msec`) means milliseconds. A cell written as a clock time
//!   (`1:02.350`, `00:01:02.350`) is read as minutes and seconds, or hours,
//!   minutes and seconds.
//! - A recording is named by its demonstration id or by its file: the file
//!   name without folders and extension must be the demonstration id (as
//!   `import csv` names demonstrations). A sheet without a recording column
//!   (ELAN exports one document per file) labels one recording, the one the
//!   caller reads it for.
//! - Rows whose label cell is empty are skipped (an unlabelled stretch);
//!   intervals need not cover the whole recording.
//!
//! Errors name the sheet, the line and the column and say why.

use std::collections::BTreeMap;
use std::path::Path;

use super::error::{read_bytes, utf8, FormatError, Result};
use super::tiers::{FrameClock, Tier};
use crate::model::Segment;

/// One labelled interval of a sheet.
#[derive(Debug, Clone, PartialEq)]
pub struct SheetRow {
    /// The recording as the sheet names it (a demonstration id or a file).
    pub recording: String,
    /// The tier, when the sheet has a tier column.
    pub tier: Option<String>,
    /// The label.
    pub label: String,
    /// Start, in seconds from the recording's first frame.
    pub start_s: f64,
    /// End, in seconds.
    pub end_s: f64,
    /// The row's line in the file, from 1.
    pub line: usize,
}

/// A parsed label sheet.
#[derive(Debug, Clone, PartialEq)]
pub struct LabelSheet {
    /// The name of the sheet (its path), used in messages.
    pub name: String,
    /// Whether the sheet has a tier column.
    pub has_tiers: bool,
    /// Whether the sheet has a recording column; without one every row
    /// belongs to the one recording it is read for.
    pub has_recordings: bool,
    /// The rows, in file order.
    pub rows: Vec<SheetRow>,
}

/// The column names, by role (lowercase, without ELAN's time-format suffix).
const RECORDING: [&str; 4] = ["file", "demo", "recording", "trial"];
const LABEL: [&str; 5] = ["label", "annotation", "class", "grasp", "object"];
const START: [&str; 5] = ["start", "begin", "onset", "begin time", "start time"];
const END: [&str; 5] = ["end", "stop", "offset", "end time", "stop time"];
const DURATION: [&str; 1] = ["duration"];
const TIER: [&str; 2] = ["tier", "tier name"];

/// A time column: where it is and in which unit its numbers are.
#[derive(Debug, Clone, Copy)]
struct TimeCol {
    index: usize,
    /// Seconds per unit of a plain number in this column.
    scale: f64,
}

/// A header cell without its unit, and the unit's scale: `start_ms` is
/// (`start`, 0.001), `Begin Time - ss.msec` is (`begin time`, 1).
fn split_unit(header: &str) -> (String, f64) {
    let h = header.trim().to_ascii_lowercase();
    // ELAN: "Begin Time - hh:mm:ss.ms", "Begin Time - ss.msec", "Begin Time - msec".
    if let Some((base, fmt)) = h.split_once(" - ") {
        let scale = if fmt.trim() == "msec" { 0.001 } else { 1.0 };
        return (base.trim().to_string(), scale);
    }
    for (suffix, scale) in [
        ("(ms)", 0.001),
        ("[ms]", 0.001),
        ("_ms", 0.001),
        (" ms", 0.001),
        ("(s)", 1.0),
        ("[s]", 1.0),
        ("_s", 1.0),
        (" s", 1.0),
    ] {
        if let Some(base) = h.strip_suffix(suffix) {
            return (base.trim().to_string(), scale);
        }
    }
    (h, 1.0)
}

/// Parses a time cell: a number (times `scale` seconds), or a clock time
/// `m:ss.fff` / `h:mm:ss.fff` in seconds whatever the column's unit.
fn parse_time(cell: &str, scale: f64) -> std::result::Result<f64, String> {
    let c = cell.trim();
    if c.is_empty() {
        return Err("the time cell is empty".into());
    }
    let v = if c.contains(':') {
        let parts: Vec<&str> = c.split(':').collect();
        if parts.len() > 3 {
            return Err(format!("{c:?} is not a time (h:mm:ss.fff)"));
        }
        let mut total = 0.0;
        for (i, p) in parts.iter().enumerate() {
            let x: f64 = p.trim().parse().map_err(|_| format!("{c:?} is not a time (h:mm:ss.fff)"))?;
            // Only the seconds may have a fraction; minutes and seconds stay below 60.
            let last = i + 1 == parts.len();
            if !(x.is_finite() && x >= 0.0) || (!last && x.fract() != 0.0) || (i > 0 && x >= 60.0) {
                return Err(format!("{c:?} is not a time (h:mm:ss.fff)"));
            }
            total = total * 60.0 + x;
        }
        total
    } else {
        let x: f64 = c.parse().map_err(|_| format!("{c:?} is not a number of seconds nor a time (h:mm:ss.fff)"))?;
        x * scale
    };
    if !v.is_finite() {
        return Err(format!("{c:?} is not a finite time"));
    }
    if v < 0.0 {
        return Err(format!("{c:?} is before the start of the recording"));
    }
    Ok(v)
}

/// The delimiter of a sheet, from its header line: a tab, else `;`, else `,`.
fn delimiter_of(header: &str) -> u8 {
    if header.contains('\t') {
        b'\t'
    } else if header.contains(';') && !header.contains(',') {
        b';'
    } else {
        b','
    }
}

/// Reads a label sheet from text; `name` is used in errors.
pub fn read_label_sheet_str(name: &str, text: &str) -> Result<LabelSheet> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let header_line = text.lines().next().unwrap_or("");
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .flexible(true)
        .delimiter(delimiter_of(header_line))
        .from_reader(text.as_bytes());
    let headers = rdr.headers().map_err(|e| FormatError::text(name, 1, 1, e.to_string()))?.clone();
    let mut by_role: BTreeMap<&'static str, (usize, f64, String)> = BTreeMap::new();
    for (i, h) in headers.iter().enumerate() {
        let (base, scale) = split_unit(h);
        let role = [
            ("recording", &RECORDING[..]),
            ("label", &LABEL[..]),
            ("start", &START[..]),
            ("end", &END[..]),
            ("duration", &DURATION[..]),
            ("tier", &TIER[..]),
        ]
        .into_iter()
        .find(|(_, names)| names.contains(&base.as_str()))
        .map(|(r, _)| r);
        let Some(role) = role else { continue };
        // ELAN writes a time in several formats side by side: the first wins.
        by_role.entry(role).or_insert((i, scale, h.to_string()));
    }
    // "no end column (name one end, stop, ...; the header has: ...)".
    let missing = |what: &str, names: &str| {
        let has = headers.iter().collect::<Vec<_>>().join(", ");
        FormatError::text(name, 1, 1, format!("no {what} column (name one {names}; the header has: {has})"))
    };
    let col = |role: &str| by_role.get(role).map(|c| TimeCol { index: c.0, scale: c.1 });
    let recording = by_role.get("recording").map(|c| c.0);
    let label = by_role.get("label").map(|c| c.0).ok_or_else(|| missing("label", &LABEL.join(", ")))?;
    let start = col("start").ok_or_else(|| missing("start", &START.join(", ")))?;
    let end = col("end");
    let duration = col("duration");
    if end.is_none() && duration.is_none() {
        return Err(missing("end or duration", &format!("{} or duration", END.join(", "))));
    }
    let tier = by_role.get("tier").map(|c| c.0);
    // The 1-based column of a field, for messages.
    let col_of = |i: usize| i + 1;
    let mut rows = Vec::new();
    for record in rdr.records() {
        let record = record.map_err(|e| {
            let line = e.position().map_or(0, |p| p.line() as usize);
            FormatError::text(name, line, 1, e.to_string())
        })?;
        let line = record.position().map_or(0, |p| p.line() as usize);
        if record.iter().all(|c| c.trim().is_empty()) {
            continue;
        }
        let cell = |i: usize| record.get(i).unwrap_or("").trim();
        let lab = cell(label);
        if lab.is_empty() {
            continue;
        }
        let rec = recording.map_or("", |i| cell(i));
        if let (Some(i), true) = (recording, rec.is_empty()) {
            return Err(FormatError::text(name, line, col_of(i), "the recording cell is empty"));
        }
        let time = |c: TimeCol| {
            parse_time(cell(c.index), c.scale).map_err(|e| FormatError::text(name, line, col_of(c.index), e))
        };
        let start_s = time(start)?;
        let end_s = match (end, duration) {
            (Some(e), _) => time(e)?,
            (None, Some(d)) => start_s + time(d)?,
            (None, None) => return Err(missing("end or duration", "end or duration")),
        };
        if end_s <= start_s {
            let at = end.or(duration).map_or(1, |c| col_of(c.index));
            return Err(FormatError::text(
                name,
                line,
                at,
                format!("the interval of {lab:?} ends at {end_s} s, not after its start {start_s} s"),
            ));
        }
        rows.push(SheetRow {
            recording: rec.to_string(),
            tier: tier.map(|t| cell(t).to_string()),
            label: lab.to_string(),
            start_s,
            end_s,
            line,
        });
    }
    Ok(LabelSheet { name: name.to_string(), has_tiers: tier.is_some(), has_recordings: recording.is_some(), rows })
}

/// Reads a label sheet file (UTF-8, with or without a byte-order mark).
pub fn read_label_sheet_file(path: impl AsRef<Path>) -> Result<LabelSheet> {
    let path = path.as_ref();
    let name = path.display().to_string();
    let text = utf8(&name, read_bytes(path)?)?;
    read_label_sheet_str(&name, &text)
}

/// Whether a sheet's recording cell names demonstration `id`: the id itself,
/// or a file whose name without folders and extension is the id.
pub fn names_demo(recording: &str, id: &str) -> bool {
    if recording == id {
        return true;
    }
    let base = recording.rsplit(['/', '\\']).next().unwrap_or(recording);
    let stem = base.rsplit_once('.').map_or(base, |(s, _)| s);
    stem == id
}

impl LabelSheet {
    /// The tiers the sheet names (empty without a tier column).
    pub fn tiers(&self) -> Vec<String> {
        let mut v: Vec<String> = self.rows.iter().filter_map(|r| r.tier.clone()).collect();
        v.sort();
        v.dedup();
        v
    }

    /// The recordings the sheet names, in first-seen order (none without a
    /// recording column).
    pub fn recordings(&self) -> Vec<&str> {
        let mut seen = Vec::new();
        if !self.has_recordings {
            return seen;
        }
        for r in &self.rows {
            if !seen.contains(&r.recording.as_str()) {
                seen.push(r.recording.as_str());
            }
        }
        seen
    }

    /// The tier of demonstration `id` as segments on `clock`: the rows that
    /// name it (and, when the sheet has tiers, belong to `tier`), in time
    /// order. `None` when no row names it. Intervals that cover no frame
    /// (inside a gap of the recording) go to [`Tier::left_out`]; overlapping
    /// intervals are refused with both lines.
    pub fn tier_for(&self, id: &str, tier: &str, clock: &FrameClock) -> Result<Option<Tier>> {
        let mut rows: Vec<&SheetRow> = self
            .rows
            .iter()
            .filter(|r| {
                (!self.has_recordings || names_demo(&r.recording, id))
                    && (!self.has_tiers || r.tier.as_deref() == Some(tier))
            })
            .collect();
        if rows.is_empty() {
            return Ok(None);
        }
        rows.sort_by(|a, b| a.start_s.total_cmp(&b.start_s));
        for w in rows.windows(2) {
            // A shared boundary is not an overlap; half a millisecond is rounding.
            if w[1].start_s < w[0].end_s - 5e-4 {
                return Err(FormatError::text(
                    &self.name,
                    w[1].line,
                    1,
                    format!(
                        "{:?} [{} s, {} s] overlaps {:?} [{} s, {} s] of line {} in recording {id}",
                        w[1].label, w[1].start_s, w[1].end_s, w[0].label, w[0].start_s, w[0].end_s, w[0].line
                    ),
                ));
            }
        }
        let mut out = Tier::new(if self.has_tiers { tier } else { "sheet" }, Vec::new());
        for r in rows {
            match clock.frames_of(r.start_s, r.end_s) {
                Some((start, end)) => {
                    // Boundaries rounded to frames can meet: the later interval starts after the earlier.
                    let start = out.segments.last().map_or(start, |p: &Segment| start.max(p.end + 1));
                    if start <= end {
                        out.segments.push(Segment::new(r.label.clone(), start, end));
                    } else {
                        out.left_out.push(format!("{:?} [{} s, {} s] (line {})", r.label, r.start_s, r.end_s, r.line));
                    }
                }
                None => out.left_out.push(format!("{:?} [{} s, {} s] (line {})", r.label, r.start_s, r.end_s, r.line)),
            }
        }
        Ok(Some(out))
    }
}

/// One row to write: recording, tier, label, start and end in seconds.
pub type SheetLine<'a> = (&'a str, &'a str, &'a str, f64, f64);

/// Writes rows as a label sheet (`file,tier,label,start,end`, times in
/// seconds with microsecond precision) that [`read_label_sheet_str`] reads.
pub fn write_label_sheet_string(rows: &[SheetLine<'_>]) -> Result<String> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let bad = |e: csv::Error| FormatError::invalid("a label sheet", e.to_string());
    w.write_record(["file", "tier", "label", "start", "end"]).map_err(bad)?;
    for (rec, tier, label, start, end) in rows {
        w.write_record([
            rec.to_string(),
            tier.to_string(),
            label.to_string(),
            format!("{start:.6}"),
            format!("{end:.6}"),
        ])
        .map_err(bad)?;
    }
    let bytes = w.into_inner().map_err(|e| FormatError::invalid("a label sheet", e.to_string()))?;
    String::from_utf8(bytes).map_err(|e| FormatError::invalid("a label sheet", e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn clock() -> FrameClock {
        FrameClock::from_period(0.01).unwrap()
    }

    #[test]
    fn reads_a_csv_sheet_by_file_or_demo_and_times_it_in_frames() {
        let text = "file,label,start,end\nrec/p1_task01.csv,bottle,1.20,3.45\nrec/p1_task01.csv,RLS,3.45,3.90\n\
                    p1_task02,ball,0.5,1.0\n";
        let s = read_label_sheet_str("s.csv", text).unwrap();
        assert_eq!(s.rows.len(), 3);
        assert_eq!(s.recordings(), vec!["rec/p1_task01.csv", "p1_task02"]);
        let t = s.tier_for("p1_task01", "reference", &clock()).unwrap().unwrap();
        assert_eq!(t.segments, vec![Segment::new("bottle", 120, 344), Segment::new("RLS", 345, 389)]);
        let t2 = s.tier_for("p1_task02", "reference", &clock()).unwrap().unwrap();
        assert_eq!(t2.segments, vec![Segment::new("ball", 50, 99)]);
        assert!(s.tier_for("p9", "reference", &clock()).unwrap().is_none());
    }

    #[test]
    fn reads_elan_tab_delimited_headers_units_and_clock_times() {
        // ELAN's export with column headers: several time formats side by side, the tier first.
        let text = "Tier\tBegin Time - hh:mm:ss.ms\tBegin Time - ss.msec\tEnd Time - hh:mm:ss.ms\tEnd Time - ss.msec\tAnnotation\n\
                    grasps\t00:00:01.200\t1.200\t00:00:02.000\t2.000\tPoS\n\
                    notes\t00:00:00.100\t0.100\t00:00:00.300\t0.300\tPoS\n";
        // No recording column (ELAN exports one document per file): every
        // row is the recording the sheet is read for.
        let one = read_label_sheet_str("e.txt", text).unwrap();
        assert!(!one.has_recordings && one.recordings().is_empty());
        let t = one.tier_for("any", "grasps", &clock()).unwrap().unwrap();
        assert_eq!(t.segments, vec![Segment::new("PoS", 120, 199)]);
        let text = text
            .replace("Tier\t", "Tier\tFile\t")
            .replace("grasps\t", "grasps\td1\t")
            .replace("notes\t", "notes\td1\t");
        let s = read_label_sheet_str("e.txt", &text).unwrap();
        assert!(s.has_tiers);
        assert_eq!(s.tiers(), vec!["grasps", "notes"]);
        let t = s.tier_for("d1", "grasps", &clock()).unwrap().unwrap();
        assert_eq!(t.segments, vec![Segment::new("PoS", 120, 199)]);
        // Milliseconds by header, and a duration instead of an end.
        let ms = read_label_sheet_str("m.csv", "demo;class;onset (ms);duration_ms\nd1;Tip;250;100\n").unwrap();
        assert_eq!(ms.rows[0].start_s, 0.25);
        assert!((ms.rows[0].end_s - 0.35).abs() < 1e-12);
        assert_eq!(parse_time("1:02.5", 1.0).unwrap(), 62.5);
        assert_eq!(parse_time("01:00:01", 0.001).unwrap(), 3601.0);
        assert!(parse_time("1:75", 1.0).is_err());
    }

    #[test]
    fn bad_rows_name_the_line_and_column() {
        let bad = |text: &str| read_label_sheet_str("b.csv", text).unwrap_err().to_string();
        assert!(bad("file,label,start,end\nd1,PoS,x,2\n").contains("b.csv:2:3: \"x\" is not a number"));
        assert!(bad("file,label,start,end\nd1,PoS,2,1\n").contains("b.csv:2:4: the interval of \"PoS\" ends at 1 s"));
        assert!(bad("file,label,start,end\nd1,PoS,-1,1\n").contains("before the start"));
        assert!(bad("file,label,start,end\n,PoS,0,1\n").contains("b.csv:2:1: the recording cell is empty"));
        assert!(bad("file,label,start\nd1,PoS,0\n").contains("no end or duration column"));
        let s = read_label_sheet_str("o.csv", "file,label,start,end\nd1,PoS,0,2\nd1,Tip,1,3\n").unwrap();
        let e = s.tier_for("d1", "reference", &clock()).unwrap_err().to_string();
        assert!(e.contains("o.csv:3:1: \"Tip\" [1 s, 3 s] overlaps \"PoS\" [0 s, 2 s] of line 2"), "{e}");
        // An empty label is an unlabelled stretch; a byte-order mark is no part of the header.
        let s = read_label_sheet_str("k.csv", "\u{feff}file,label,start,end\nd1,,0,1\nd1,PoS,1,2\n").unwrap();
        assert_eq!(s.rows.len(), 1);
    }

    #[test]
    fn a_written_sheet_reads_back() {
        let text =
            write_label_sheet_string(&[("d1", "reference", "PoS", 0.5, 1.25), ("d1", "reference", "RLS", 1.25, 2.0)])
                .unwrap();
        let s = read_label_sheet_str("w.csv", &text).unwrap();
        let t = s.tier_for("d1", "reference", &clock()).unwrap().unwrap();
        assert_eq!(t.segments, vec![Segment::new("PoS", 50, 124), Segment::new("RLS", 125, 199)]);
    }

    #[test]
    fn a_recording_is_named_by_id_or_file_stem() {
        assert!(names_demo("p1_task01", "p1_task01"));
        assert!(names_demo("rec/p1_task01.csv", "p1_task01"));
        assert!(names_demo("C:\\data\\p1_task01.csv", "p1_task01"));
        assert!(!names_demo("rec/p1_task011.csv", "p1_task01"));
    }
}
