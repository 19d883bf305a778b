//! CSV recordings: a mapping file says which column feeds which channel of a
//! device profile, and the importer turns the rows into raw frames with
//! timestamps.
//!
//! # The mapping file (JSON)
//! ```json
//! {
//!   "profile": "cyberglove18_tactile16",
//!   "delimiter": ",",
//!   "header": true,
//!   "time": { "column": "time", "unit": "seconds" },
//!   "columns": [
//!     { "column": "thumb_tmj", "channel": "thumb_tmj" },
//!     { "column": "pad3", "channel": "tac_thumb_tip", "scale": -1.0, "offset": 4095.0 },
//!     { "columns": { "abd_a": 1, "abd_b": -1 }, "channel": "index_middle_abduction" },
//!     { "column": "Index_MCP_Flex", "channel": "index_mpj", "unit": "deg" }
//!   ],
//!   "contacts": { "on": 0.08, "off": 0.05 }
//! }
//! ```
//! - `profile`: the name of the device profile the channels belong to (the
//!   session's profile must have this name); `profile_file` optionally names
//!   the profile's JSON file, relative to the mapping file, for creating a
//!   session with it.
//! - `delimiter`: one ASCII character (`","`, `";"`, `"\t"`, `" "`); default `,`.
//! - `header`: whether the first row names the columns (default `true`).
//!   Columns are referred to by header name (a string) or by 0-based index
//!   (a number); names need a header.
//! - `comment`: optional: lines starting with this ASCII character are skipped.
//! - `skip_lines`: optional: lines at the top to skip before the header (a
//!   logger's preamble); `skip_rows`: rows right after the header to skip
//!   (a row of units). Line numbers in errors stay the file's own.
//! - `decimal`: optional: `","` for numbers written `12,5` (a spreadsheet in a
//!   German or French locale, with `";"` as the delimiter); default `"."`.
//! - `time`: the time column and its unit: `seconds`, `milliseconds`,
//!   `microseconds`, `nanoseconds`, `datetime` (text: `2026-12-21T14:03:05.120Z`,
//!   `2026-12-21 14:03:05.120`, or a time of day `14:03:05.120`), or `frame`
//!   (a frame index, with `rate_hz`).
//! - `columns`: per channel, where its values come from and a linear
//!   transform `raw = scale * cell + offset` (defaults 1 and 0), e.g. scale
//!   -1, offset 4095 for a 12-bit pressure sensor that reads high without
//!   contact (or leave the cells as they are and give the profile channel a
//!   decreasing `raw_range`). The values come from one `column`, or from a
//!   linear combination of several: `"columns": {"a": 1, "b": -1}` is
//!   `cell(a) - cell(b)` (weights are any non-zero numbers; keys are header
//!   names, or `"#N"` for the 0-based column N, which files without a header
//!   need), then `raw = scale * combination + offset`. A channel may be fed once.
//! - `unit` (per channel, optional): the unit the cells are written in, when
//!   it differs from the profile channel's `raw_unit`: the transformed value
//!   is converted (`"unit": "deg"` into a channel whose readings are in rad
//!   multiplies by pi/180). Units that do not convert are refused.
//! - `contacts`: optional contact detector settings ([`ContactParams`]).
//!
//! # What the importer does
//! - Timestamps are made relative to the first row (the first frame is at 0 s).
//!   Irregular sampling is kept as recorded; [`resample`] turns it into a
//!   fixed rate on request.
//! - A time that goes backwards is refused; equal consecutive times are
//!   allowed (the data layer accepts non-decreasing timestamps).
//! - Channels no column feeds get their **rest value**: for an angle channel
//!   the profile's `nominal_zero` (the raw reading of a nominal hand at 0
//!   degrees, i.e. the flat hand), for a tactile pad the low end of its
//!   `raw_range` (no pressure).
//! - Transformed values outside the channel's `raw_range` are kept as they
//!   are (calibration clamps pads to 0..1); only NaN and infinities are refused.
//! - Errors name the file, the line (as the CSV reader counts it, from 1)
//!   and, for a cell, the column, and say why: a non-numeric, empty, NaN or
//!   infinite cell, a time that goes backwards, a missing column, a row too
//!   short, a mapping naming a channel the profile does not have.
//!
//! Memory grows with the rows actually read and nothing is sized from a
//! number in the input; resampling is capped at [`MAX_RESAMPLE_FACTOR`] times
//! the recorded frames, so a wrong time unit cannot make it allocate without bound.

use std::collections::BTreeMap;
use std::io::Read;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::data::{interpolate_non_finite, DeviceProfile, RawFrames, RepairError, Unit};

use crate::data::contacts::ContactParams;

/// Resampling may produce at most this many frames per recorded frame (plus
/// [`RESAMPLE_SLACK`]): far above any sensible rate change, far below what
/// would exhaust memory when a time column's unit is wrong.
pub const MAX_RESAMPLE_FACTOR: usize = 64;
/// Frames resampling may produce beyond the factor, for very short recordings.
pub const RESAMPLE_SLACK: usize = 1024;

/// What can go wrong importing a CSV recording.
#[derive(Debug, thiserror::Error)]
pub enum CsvImportError {
    /// A file could not be opened or read.
    #[error("{file}: {source}")]
    Io {
        /// The path.
        file: String,
        /// What the operating system said.
        #[source]
        source: std::io::Error,
    },
    /// The mapping file is not valid JSON of the expected shape.
    #[error("{file}:{line}:{col}: {reason}")]
    MappingJson {
        /// The mapping file.
        file: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        col: usize,
        /// What serde_json said.
        reason: String,
    },
    /// The mapping parses but cannot be used (unknown channel, bad delimiter...).
    #[error("{file}: {reason}")]
    Mapping {
        /// The mapping file.
        file: String,
        /// Why.
        reason: String,
    },
    /// A cell of the CSV cannot be used.
    #[error("{file}:{line}: column {column}: {reason}")]
    Cell {
        /// The CSV file.
        file: String,
        /// The line, from 1.
        line: u64,
        /// The column's header name, or `#index` without a header.
        column: String,
        /// Why.
        reason: String,
    },
    /// A row or the file as a whole cannot be used.
    #[error("{file}:{line}: {reason}")]
    Row {
        /// The CSV file.
        file: String,
        /// The line, from 1 (0 when not tied to a line).
        line: u64,
        /// Why.
        reason: String,
    },
}

/// Results of this module.
pub type Result<T> = std::result::Result<T, CsvImportError>;

/// A column by header name or by 0-based index.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum ColumnRef {
    /// The 0-based position in the row.
    Index(usize),
    /// The name in the header row.
    Name(String),
}

impl std::fmt::Display for ColumnRef {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ColumnRef::Index(i) => write!(f, "#{i}"),
            ColumnRef::Name(n) => write!(f, "{n:?}"),
        }
    }
}

/// How the time column is written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TimeUnit {
    /// Seconds.
    #[serde(alias = "s")]
    Seconds,
    /// Milliseconds.
    #[serde(alias = "ms")]
    Milliseconds,
    /// Microseconds (a driver's clock).
    #[serde(alias = "us")]
    Microseconds,
    /// Nanoseconds (`time.monotonic_ns()`, a ROS header stamp).
    #[serde(alias = "ns")]
    Nanoseconds,
    /// A date and time as text, as spreadsheets and vendors' exports write
    /// it: RFC 3339 / ISO 8601 with an offset (`2026-12-21T14:03:05.120Z`,
    /// `...+01:00`), a date and time without one (`2026-12-21 14:03:05.120`,
    /// `T` or a space between), or a time of day alone (`14:03:05.120`; a
    /// time more than 12 h before the previous row's is the next day's).
    #[serde(alias = "iso8601", alias = "clock")]
    Datetime,
    /// A frame index at `rate_hz`.
    Frame,
}

/// A time cell of unit [`TimeUnit::Datetime`] in nanoseconds: since the
/// Unix epoch for a date and time (one without an offset is taken as UTC:
/// only differences matter), since midnight for a time of day (`true`).
fn parse_datetime(text: &str) -> std::result::Result<(i128, bool), String> {
    let t = text.trim();
    if let Ok(ts) = t.parse::<jiff::Timestamp>() {
        return Ok((ts.as_nanosecond(), false));
    }
    if let Ok(dt) = t.parse::<jiff::civil::DateTime>() {
        if let Ok(ts) = jiff::tz::TimeZone::UTC.to_timestamp(dt) {
            return Ok((ts.as_nanosecond(), false));
        }
    }
    if let Ok(tod) = t.parse::<jiff::civil::Time>() {
        return Ok((tod.duration_since(jiff::civil::Time::midnight()).as_nanos(), true));
    }
    Err(format!(
        "{t:?} is not a date and time (e.g. 2026-12-21T14:03:05.120Z, 2026-12-21 14:03:05.120) nor a time of day \
         (14:03:05.120)"
    ))
}

/// The time column.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeColumn {
    /// Where it is.
    pub column: ColumnRef,
    /// How it is written.
    pub unit: TimeUnit,
    /// Frames per second, for `unit: frame` only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rate_hz: Option<f64>,
}

/// One column, or a combination of columns, feeding one channel.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ColumnMap {
    /// Where the values are (one column); `columns` is the alternative.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub column: Option<ColumnRef>,
    /// A linear combination of columns: header name (or `#N`, the 0-based
    /// index) to weight; `{"a": 1, "b": -1}` is `cell(a) - cell(b)`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub columns: Option<BTreeMap<String, f64>>,
    /// The profile channel they feed.
    pub channel: String,
    /// `raw = scale * cell + offset`.
    #[serde(default = "one")]
    pub scale: f64,
    /// `raw = scale * cell + offset`.
    #[serde(default)]
    pub offset: f64,
    /// The unit of the cells, when it differs from the channel's `raw_unit`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unit: Option<Unit>,
}

impl ColumnMap {
    /// The source as written in messages: `"a"`, `#3`, or `"a" - "b"`.
    pub fn source_label(&self) -> String {
        if let Some(c) = &self.column {
            return c.to_string();
        }
        let mut out = String::new();
        for (k, (name, w)) in self.columns.iter().flatten().enumerate() {
            let sign = if *w < 0.0 { "-" } else { "+" };
            let mag = w.abs();
            let term = if mag == 1.0 { format!("{name:?}") } else { format!("{mag} * {name:?}") };
            match (k, sign) {
                (0, "+") => out.push_str(&term),
                (0, _) => out.push_str(&format!("-{term}")),
                _ => out.push_str(&format!(" {sign} {term}")),
            }
        }
        out
    }
}

/// A `#N` key of a combination: column index N.
fn hash_index(key: &str) -> Option<usize> {
    key.strip_prefix('#').and_then(|n| n.parse().ok())
}

fn one() -> f64 {
    1.0
}

fn yes() -> bool {
    true
}

/// A time column read row by row into seconds from the first row.
struct RowClock {
    unit: TimeUnit,
    /// Units per second for numeric cells.
    div: f64,
    /// The first row's number, and its integer when it was one.
    first: Option<f64>,
    first_int: Option<i128>,
    /// Date-and-time cells: the first row's instant in nanoseconds, the
    /// previous row's, and the days a time of day has run over midnight.
    first_ns: Option<i128>,
    prev_ns: Option<i128>,
    days: i128,
}

impl RowClock {
    const DAY_NS: i128 = 86_400_000_000_000;

    fn new(time: &TimeColumn) -> Self {
        let div = match time.unit {
            TimeUnit::Seconds | TimeUnit::Datetime => 1.0,
            TimeUnit::Milliseconds => 1000.0,
            TimeUnit::Microseconds => 1e6,
            TimeUnit::Nanoseconds => 1e9,
            TimeUnit::Frame => time.rate_hz.unwrap_or(1.0),
        };
        Self { unit: time.unit, div, first: None, first_int: None, first_ns: None, prev_ns: None, days: 0 }
    }

    /// Seconds of the row whose time cell is `text`; `number` reads the cell
    /// as a number (with the mapping's decimal separator and its errors),
    /// `err` names a date-and-time cell that is none.
    fn seconds(
        &mut self,
        text: &str,
        number: impl FnOnce() -> Result<f64>,
        err: impl FnOnce(String) -> CsvImportError,
    ) -> Result<f64> {
        if self.unit == TimeUnit::Datetime {
            let (mut ns, time_of_day) = parse_datetime(text).map_err(err)?;
            if time_of_day {
                if self.prev_ns.is_some_and(|p| ns + self.days * Self::DAY_NS < p - Self::DAY_NS / 2) {
                    self.days += 1;
                }
                ns += self.days * Self::DAY_NS;
            }
            self.prev_ns = Some(ns);
            let base = *self.first_ns.get_or_insert(ns);
            // In nanoseconds, exact, before the one division.
            return Ok((ns - base) as f64 / 1e9);
        }
        // Integer clocks (nanoseconds since 1970 are 19 digits, past an
        // f64's 16) are made relative exactly, in integers.
        match (text.trim().parse::<i128>().ok(), self.first_int) {
            (Some(i), Some(b)) => Ok((i - b) as f64 / self.div),
            (Some(i), None) if self.first.is_none() => {
                self.first_int = Some(i);
                self.first = Some(i as f64);
                Ok(0.0)
            }
            _ => {
                let t = number()?;
                let base = *self.first.get_or_insert(t);
                Ok((t - base) / self.div)
            }
        }
    }
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

fn comma() -> String {
    ",".into()
}

/// A mapping from CSV columns to the channels of a device profile.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CsvMapping {
    /// The device profile the channels belong to, by name.
    pub profile: String,
    /// The profile's JSON file, relative to the mapping file (optional; used
    /// when a new session is created for the mapping).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub profile_file: Option<PathBuf>,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// The field delimiter: one ASCII character.
    #[serde(default = "comma")]
    pub delimiter: String,
    /// Whether the first row is a header.
    #[serde(default = "yes")]
    pub header: bool,
    /// Lines starting with this ASCII character are skipped.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub comment: Option<String>,
    /// The decimal separator of numbers: `"."` (the default) or `","`, as a
    /// spreadsheet in a German or French locale writes them (with `;`
    /// between fields).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub decimal: Option<String>,
    /// Lines at the top of the file to skip before the header (or the first
    /// row): a logger's preamble (device, date, subject).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub skip_lines: usize,
    /// Rows right after the header to skip: a row of units under the names.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub skip_rows: usize,
    /// The time column.
    pub time: TimeColumn,
    /// The channel columns.
    pub columns: Vec<ColumnMap>,
    /// Contact detector settings for recordings without time-aligned labels.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contacts: Option<ContactParams>,
    /// Where the mapping came from (its path), for error messages; not in the file.
    #[serde(skip)]
    pub source: String,
}

/// One ASCII character from a mapping field.
fn ascii_char(s: &str, what: &str) -> std::result::Result<u8, String> {
    match s.as_bytes() {
        [b] if b.is_ascii() && *b != b'\n' && *b != b'\r' && *b != b'"' => Ok(*b),
        _ => Err(format!("{what} must be one ASCII character other than a quote or a line break, got {s:?}")),
    }
}

impl CsvMapping {
    /// Parses a mapping; `name` names it in errors. The mapping is not checked
    /// against a profile here ([`CsvMapping::check`] does that).
    pub fn from_json_str(name: &str, text: &str) -> Result<Self> {
        let mut m: CsvMapping = serde_json::from_str(text).map_err(|e| CsvImportError::MappingJson {
            file: name.to_string(),
            line: e.line(),
            col: e.column(),
            reason: match e.to_string().rsplit_once(" at line ") {
                Some((msg, _)) => msg.to_string(),
                None => e.to_string(),
            },
        })?;
        m.check_shape().map_err(|reason| CsvImportError::Mapping { file: name.to_string(), reason })?;
        m.source = name.to_string();
        Ok(m)
    }

    /// Loads a mapping file.
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| CsvImportError::Io { file: path.display().to_string(), source: e })?;
        Self::from_json_str(&path.display().to_string(), &text)
    }

    /// The profile file named by the mapping, resolved against the folder of
    /// the mapping file at `mapping_path`.
    pub fn profile_path(&self, mapping_path: &Path) -> Option<PathBuf> {
        let p = self.profile_file.as_ref()?;
        Some(if p.is_absolute() { p.clone() } else { mapping_path.parent().unwrap_or(Path::new("")).join(p) })
    }

    /// Checks what does not need the profile.
    fn check_shape(&self) -> std::result::Result<(), String> {
        ascii_char(&self.delimiter, "delimiter")?;
        if let Some(c) = &self.comment {
            ascii_char(c, "comment")?;
        }
        match self.decimal.as_deref() {
            None | Some(".") => {}
            Some(",") if self.delimiter == "," => {
                return Err("\"decimal\" is \",\" and so is \"delimiter\": give the field delimiter, e.g. \";\"".into())
            }
            Some(",") => {}
            Some(d) => return Err(format!("\"decimal\" must be \".\" or \",\", got {d:?}")),
        }
        if self.columns.is_empty() {
            return Err("the mapping feeds no channel (\"columns\" is empty)".into());
        }
        for c in &self.columns {
            match (&c.column, &c.columns) {
                (Some(_), None) => {}
                (None, Some(terms)) if !terms.is_empty() => {
                    if let Some((k, w)) = terms.iter().find(|(_, w)| !(w.is_finite() && **w != 0.0)) {
                        return Err(format!(
                            "channel {:?}: the weight of column {k:?} must be a finite, non-zero number, got {w}",
                            c.channel
                        ));
                    }
                    if !self.header {
                        if let Some(k) = terms.keys().find(|k| hash_index(k).is_none()) {
                            return Err(format!(
                                "channel {:?}: column {k:?} is named but \"header\" is false: without a header, \
                                 write \"#N\" for the 0-based column N",
                                c.channel
                            ));
                        }
                    }
                }
                (None, Some(_)) => return Err(format!("channel {:?}: \"columns\" is empty", c.channel)),
                (None, None) => {
                    return Err(format!(
                        "channel {:?}: say where its values are: \"column\" (one column) or \"columns\" (a \
                         combination such as {{\"a\": 1, \"b\": -1}})",
                        c.channel
                    ))
                }
                (Some(_), Some(_)) => {
                    return Err(format!("channel {:?}: give either \"column\" or \"columns\", not both", c.channel))
                }
            }
        }
        if !self.header {
            let named = std::iter::once(&self.time.column)
                .chain(self.columns.iter().filter_map(|c| c.column.as_ref()))
                .find(|c| matches!(c, ColumnRef::Name(_)));
            if let Some(c) = named {
                return Err(format!(
                    "column {c} is named but \"header\" is false: without a header, use 0-based indices"
                ));
            }
        }
        match (self.time.unit, self.time.rate_hz) {
            (TimeUnit::Frame, Some(r)) if r.is_finite() && r > 0.0 => {}
            (TimeUnit::Frame, _) => return Err("time unit \"frame\" needs a positive, finite \"rate_hz\"".into()),
            (_, Some(_)) => return Err("\"rate_hz\" belongs to time unit \"frame\" only".into()),
            _ => {}
        }
        for c in &self.columns {
            if !(c.scale.is_finite() && c.offset.is_finite()) {
                return Err(format!("column {} -> {:?}: scale and offset must be finite", c.source_label(), c.channel));
            }
            if c.scale == 0.0 {
                return Err(format!(
                    "column {} -> {:?}: a scale of 0 discards the column",
                    c.source_label(),
                    c.channel
                ));
            }
        }
        if let Some(p) = &self.contacts {
            p.check()?;
        }
        Ok(())
    }

    /// Checks the mapping against the profile it will feed: the profile's
    /// name, every channel known, no channel fed twice. Errors name the
    /// mapping by its [`CsvMapping::source`].
    pub fn check(&self, profile: &DeviceProfile) -> Result<()> {
        let name = if self.source.is_empty() { "<mapping>" } else { self.source.as_str() };
        let err = |reason: String| CsvImportError::Mapping { file: name.to_string(), reason };
        if self.profile != profile.name {
            return Err(err(format!(
                "the mapping is for profile {:?}, the session's is {:?}",
                self.profile, profile.name
            )));
        }
        let mut fed: BTreeMap<&str, String> = BTreeMap::new();
        for c in &self.columns {
            let Some(def) = profile.index_of(&c.channel).and_then(|i| profile.channels.get(i)) else {
                let names: Vec<&str> = profile.channels.iter().map(|c| c.name.as_str()).collect();
                return Err(err(format!(
                    "column {} feeds channel {:?}, which profile {:?} does not have (it has: {})",
                    c.source_label(),
                    c.channel,
                    profile.name,
                    names.join(", ")
                )));
            };
            if let Some(u) = c.unit {
                if u.factor_to(def.raw_unit).is_none() {
                    return Err(err(format!(
                        "column {} is in {u} but channel {:?} reads {} (profile {:?}): these units do not convert",
                        c.source_label(),
                        c.channel,
                        def.raw_unit,
                        profile.name
                    )));
                }
            }
            if let Some(prev) = fed.insert(&c.channel, c.source_label()) {
                return Err(err(format!(
                    "channel {:?} is fed by both column {prev} and column {}",
                    c.channel,
                    c.source_label()
                )));
            }
        }
        Ok(())
    }
}

/// The raw value of each channel no column feeds: angle and other channels
/// at the profile's `nominal_zero`, contact sensors at the no-contact end of
/// their raw range (`raw_range[0]`, which may be its high end).
pub fn rest_frame(profile: &DeviceProfile) -> Vec<f64> {
    profile.channels.iter().map(|c| c.rest_raw()).collect()
}

/// A recording read from a CSV file.
#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    /// Seconds from the first row, one per frame.
    pub timestamps: Vec<f64>,
    /// Raw frames in the profile's channel order.
    pub raw: RawFrames,
    /// The file's last row when it was left out: cut short, or cut inside a
    /// number (a logger stopped while writing it).
    pub cut_last_row: Option<CutRow>,
}

/// A last row [`read_csv_with`] left out.
#[derive(Debug, Clone, PartialEq)]
pub struct CutRow {
    /// Its line in the file (from 1).
    pub line: u64,
    /// The fields it has.
    pub fields: usize,
    /// Why it could not be read, as the error would have said.
    pub reason: String,
}

/// Whether a row looks cut off while being written: fewer fields than
/// `expected`, or a last field that is the start of a number but none
/// (`-`, `2.5e`; `x` or `12,5` without the decimal comma are no start of one).
fn cut_looking(record: &csv::StringRecord, expected: usize, comma_decimal: bool) -> bool {
    if record.len() < expected {
        return true;
    }
    let last = record.get(record.len().saturating_sub(1)).unwrap_or("");
    let point = if comma_decimal { ',' } else { '.' };
    let number_chars = last.chars().all(|c| c.is_ascii_digit() || c == point || matches!(c, '-' | '+' | 'e' | 'E'));
    let last = if comma_decimal { last.replace(',', ".") } else { last.to_string() };
    !last.is_empty() && number_chars && last.parse::<f64>().is_err()
}

/// Whether nothing but empty lines follows in `rdr` (it reads them).
fn is_last_record<R: Read>(rdr: &mut csv::Reader<R>) -> bool {
    let mut next = csv::StringRecord::new();
    loop {
        match rdr.read_record(&mut next) {
            Ok(false) => return true,
            Ok(true) if next.iter().all(str::is_empty) => continue,
            Ok(true) | Err(_) => return false,
        }
    }
}

impl Recording {
    /// The number of frames.
    pub fn len(&self) -> usize {
        self.timestamps.len()
    }

    /// True when there are no frames.
    pub fn is_empty(&self) -> bool {
        self.timestamps.is_empty()
    }

    /// The median frame period in seconds (`None` with fewer than two frames
    /// or when every step is zero).
    pub fn median_period(&self) -> Option<f64> {
        median_period(&self.timestamps)
    }
}

pub use crate::data::timing::median_period;

/// A channel's source resolved to column positions, with what to do with it.
struct Resolved {
    /// (column index, label for errors, weight).
    terms: Vec<(usize, String, f64)>,
    /// The source as a whole, for warnings.
    label: String,
    channel: usize,
    scale: f64,
    offset: f64,
    /// The cells' unit into the channel's raw unit.
    factor: f64,
}

fn column_label(c: &ColumnRef, headers: Option<&csv::StringRecord>) -> String {
    match c {
        ColumnRef::Name(n) => n.clone(),
        ColumnRef::Index(i) => match headers.and_then(|h| h.get(*i)) {
            Some(h) => format!("{h} (#{i})"),
            None => format!("#{i}"),
        },
    }
}

/// The column a mapping's reference names; the header is the file's line
/// `header_line`.
fn resolve(c: &ColumnRef, headers: Option<&csv::StringRecord>, file: &str, header_line: u64) -> Result<usize> {
    match (c, headers) {
        (ColumnRef::Index(i), _) => Ok(*i),
        (ColumnRef::Name(n), Some(h)) => h.iter().position(|x| x.trim() == n).ok_or_else(|| CsvImportError::Cell {
            file: file.to_string(),
            line: header_line,
            column: n.clone(),
            reason: format!(
                "missing: the header has no such column (it has: {}){}",
                h.iter().map(|x| format!("{:?}", x.trim())).collect::<Vec<_>>().join(", "),
                missing_column_hint(n, h)
            ),
        }),
        (ColumnRef::Name(n), None) => Err(CsvImportError::Row {
            file: file.to_string(),
            line: 0,
            reason: format!("column {n:?} is named but the mapping says there is no header"),
        }),
    }
}

/// Why a named column may be missing, when the header suggests it: a
/// name differing only in case, or a header that is one field holding
/// another delimiter.
fn missing_column_hint(name: &str, h: &csv::StringRecord) -> String {
    if let Some(x) = h.iter().find(|x| x.trim().eq_ignore_ascii_case(name)) {
        return format!("; names are matched exactly: {:?}?", x.trim());
    }
    if h.len() == 1 {
        let field = h.get(0).unwrap_or("");
        let named = |d: char| match d {
            '\t' => "\"\\t\"".to_string(),
            d => format!("{:?}", d.to_string()),
        };
        if let Some(d) = [';', '\t', ',', '|'].into_iter().find(|&d| field.contains(d)) {
            return format!(
                "; the header is one field with {} in it: is the mapping's \"delimiter\" {}?",
                named(d),
                named(d)
            );
        }
    }
    String::new()
}

/// A CSV reader's error; `skipped` lines were read past before the reader
/// started, so its line numbers are the file's less that.
fn csv_error(file: &str, e: csv::Error, skipped: u64) -> CsvImportError {
    let line = e.position().map_or(0, |p| p.line()) + skipped;
    match e.into_kind() {
        csv::ErrorKind::Io(source) => CsvImportError::Io { file: file.to_string(), source },
        csv::ErrorKind::Utf8 { pos, err } => CsvImportError::Row {
            file: file.to_string(),
            line: pos.map_or(line, |p| p.line() + skipped),
            reason: format!("field {} is not valid UTF-8", err.field() + 1),
        },
        other => CsvImportError::Row { file: file.to_string(), line, reason: format!("{other:?}") },
    }
}

/// What to do with NaN and infinite cells of channel columns (time cells
/// must always be finite).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum NonFinite {
    /// Refuse the file, naming the line and column (the default).
    #[default]
    Refuse,
    /// Replace each run of them by linear interpolation between the finite
    /// values around it in the same channel ([`interpolate_non_finite`]); the
    /// runs are returned so that the caller warns about them.
    Interpolate,
}

/// One run of non-finite cells that [`NonFinite::Interpolate`] replaced.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct InterpolatedRun {
    /// The column, as errors name it.
    pub column: String,
    /// The profile channel it feeds.
    pub channel: String,
    /// The first and last frame of the run (0-based, inclusive).
    pub frames: (usize, usize),
    /// The CSV lines of those frames (from 1).
    pub lines: (u64, u64),
}

/// Reads a CSV recording from a reader; `file` names it in errors. The
/// mapping is checked against `profile` first ([`CsvMapping::check`]).
/// NaN and infinite cells are refused ([`read_csv_with`] can interpolate them).
pub fn read_csv<R: Read>(file: &str, reader: R, mapping: &CsvMapping, profile: &DeviceProfile) -> Result<Recording> {
    read_csv_with(file, reader, mapping, profile, NonFinite::Refuse).map(|(r, _)| r)
}

/// [`read_csv`] with a choice for non-finite cells; returns the recording
/// and, with [`NonFinite::Interpolate`], the runs that were replaced.
pub fn read_csv_with<R: Read>(
    file: &str,
    reader: R,
    mapping: &CsvMapping,
    profile: &DeviceProfile,
    non_finite: NonFinite,
) -> Result<(Recording, Vec<InterpolatedRun>)> {
    let keep_non_finite = non_finite == NonFinite::Interpolate;
    mapping.check(profile)?;
    let mut builder = csv::ReaderBuilder::new();
    builder
        .delimiter(ascii_char(&mapping.delimiter, "delimiter").unwrap_or(b','))
        .has_headers(mapping.header)
        .flexible(true)
        .trim(csv::Trim::All);
    if let Some(c) = &mapping.comment {
        builder.comment(ascii_char(c, "comment").ok());
    }
    // The preamble is skipped as lines, before the CSV reader sees anything
    // (its lines need not have the file's fields or quoting).
    let mut reader = std::io::BufReader::new(reader);
    let skipped = mapping.skip_lines as u64;
    let mut discard = Vec::new();
    for k in 0..mapping.skip_lines {
        discard.clear();
        let n = std::io::BufRead::read_until(&mut reader, b'\n', &mut discard)
            .map_err(|source| CsvImportError::Io { file: file.to_string(), source })?;
        if n == 0 {
            return Err(CsvImportError::Row {
                file: file.to_string(),
                line: k as u64 + 1,
                reason: format!(
                    "the file ends within the {} lines the mapping skips (\"skip_lines\")",
                    mapping.skip_lines
                ),
            });
        }
    }
    let mut rdr = builder.from_reader(reader);
    let headers =
        if mapping.header { Some(rdr.headers().map_err(|e| csv_error(file, e, skipped))?.clone()) } else { None };
    let mut rows_to_skip = mapping.skip_rows;
    let h = headers.as_ref();
    let header_line = skipped + 1;
    let time_index = resolve(&mapping.time.column, h, file, header_line)?;
    let time_label = column_label(&mapping.time.column, h);
    let mut cols = Vec::with_capacity(mapping.columns.len());
    for c in &mapping.columns {
        // Checked by `mapping.check` above.
        let channel = profile.index_of(&c.channel).unwrap_or(usize::MAX);
        let raw_unit = profile.channels.get(channel).map_or(Unit::Counts, |d| d.raw_unit);
        let factor = c.unit.and_then(|u| u.factor_to(raw_unit)).unwrap_or(1.0);
        let mut terms = Vec::new();
        if let Some(col) = &c.column {
            terms.push((resolve(col, h, file, header_line)?, column_label(col, h), 1.0));
        }
        for (key, &w) in c.columns.iter().flatten() {
            let by_name = h.and_then(|h| h.iter().position(|x| x.trim() == key));
            let col = match (by_name, hash_index(key)) {
                (Some(i), _) => ColumnRef::Index(i),
                (None, Some(i)) => ColumnRef::Index(i),
                (None, None) => ColumnRef::Name(key.clone()),
            };
            let label = if by_name.is_some() { key.clone() } else { column_label(&col, h) };
            terms.push((resolve(&col, h, file, header_line)?, label, w));
        }
        let label =
            if c.column.is_some() { terms.first().map_or_else(String::new, |t| t.1.clone()) } else { c.source_label() };
        cols.push(Resolved { terms, label, channel, scale: c.scale, offset: c.offset, factor });
    }
    // Times are made relative in the file's own unit first, then divided, so
    // that 110 ms after 100 ms is exactly 0.01 s.
    let mut clock = RowClock::new(&mapping.time);
    let rest = rest_frame(profile);
    let n = profile.channel_count();
    let comma_decimal = mapping.decimal.as_deref() == Some(",");
    let mut timestamps: Vec<f64> = Vec::new();
    let mut data: Vec<f64> = Vec::new();
    // The CSV line of each frame, kept only to place interpolation warnings.
    let mut lines: Vec<u64> = Vec::new();
    let mut record = csv::StringRecord::new();
    let mut cut_last_row = None;
    // A row has the header's fields, or at least as many as the mapping reads.
    let read_fields =
        cols.iter().flat_map(|c| c.terms.iter().map(|t| t.0)).chain([time_index]).max().map_or(0, |i| i + 1);
    let expected_fields = h.map_or(read_fields, |h| h.len().max(read_fields));
    loop {
        match rdr.read_record(&mut record) {
            Ok(true) => {}
            Ok(false) => break,
            Err(e) => return Err(csv_error(file, e, skipped)),
        }
        let line = record.position().map_or(0, |p| p.line()) + skipped;
        // A line with nothing on it is not a frame.
        if record.iter().all(str::is_empty) {
            continue;
        }
        if rows_to_skip > 0 {
            rows_to_skip -= 1;
            continue;
        }
        let start = data.len();
        let outcome = (|| -> Result<f64> {
            let cell = |index: usize, label: &str, allow_non_finite: bool| -> Result<f64> {
                let text = record.get(index).ok_or_else(|| CsvImportError::Cell {
                    file: file.to_string(),
                    line,
                    column: label.to_string(),
                    reason: format!("missing: the row has {} fields", record.len()),
                })?;
                let text: std::borrow::Cow<'_, str> =
                    if comma_decimal { text.replace(',', ".").into() } else { text.into() };
                parse_cell(&text, allow_non_finite).map_err(|reason| {
                    // `12,5`: most likely a spreadsheet's decimal comma.
                    let hint = !comma_decimal && text.contains(',') && text.replace(',', ".").parse::<f64>().is_ok();
                    CsvImportError::Cell {
                        file: file.to_string(),
                        line,
                        column: label.to_string(),
                        reason: if hint {
                            format!("{reason} (a decimal comma? the mapping's \"decimal\": \",\" reads it)")
                        } else {
                            reason
                        },
                    }
                })
            };
            let rel = clock.seconds(
                record.get(time_index).unwrap_or(""),
                || cell(time_index, &time_label, false),
                |reason| CsvImportError::Cell { file: file.to_string(), line, column: time_label.clone(), reason },
            )?;
            if !rel.is_finite() {
                return Err(CsvImportError::Cell {
                    file: file.to_string(),
                    line,
                    column: time_label.clone(),
                    reason: "the time overflows when converted to seconds".into(),
                });
            }
            if let Some(&prev) = timestamps.last() {
                if rel < prev {
                    return Err(CsvImportError::Cell {
                        file: file.to_string(),
                        line,
                        column: time_label.clone(),
                        reason: format!(
                            "time goes backwards: {} s after the first row, the previous row was at {} s",
                            rel, prev
                        ),
                    });
                }
            }
            data.extend_from_slice(&rest);
            for c in &cols {
                let mut v = 0.0;
                for (index, label, w) in &c.terms {
                    v += w * cell(*index, label, keep_non_finite)?;
                }
                let raw = c.factor * (c.scale * v + c.offset);
                if !raw.is_finite() && keep_non_finite {
                    // Interpolated below, once the whole channel is known.
                    data[start + c.channel] = f64::NAN;
                    continue;
                }
                if !raw.is_finite() {
                    return Err(CsvImportError::Cell {
                        file: file.to_string(),
                        line,
                        column: c.label.clone(),
                        reason: format!("{v} * {} + {} is not a finite number", c.scale, c.offset),
                    });
                }
                data[start + c.channel] = raw;
            }
            Ok(rel)
        })();
        let rel = match outcome {
            Ok(rel) => rel,
            // A logger stopped while writing its last row (a cable pulled,
            // Ctrl-C) leaves it short or cut inside a number: that row is
            // left out with a note; anywhere else the error stands.
            Err(e @ CsvImportError::Cell { .. })
                if !timestamps.is_empty() && cut_looking(&record, expected_fields, comma_decimal) =>
            {
                data.truncate(start);
                if !is_last_record(&mut rdr) {
                    return Err(e);
                }
                cut_last_row = Some(CutRow { line, fields: record.len(), reason: e.to_string() });
                break;
            }
            Err(e) => return Err(e),
        };
        timestamps.push(rel);
        if keep_non_finite {
            lines.push(line);
        }
    }
    if timestamps.is_empty() {
        return Err(CsvImportError::Row { file: file.to_string(), line: 0, reason: "no data rows".into() });
    }
    let mut raw = RawFrames::new(n, data).ok_or_else(|| CsvImportError::Row {
        file: file.to_string(),
        line: 0,
        reason: "the frames do not fit the profile's channel count".into(),
    })?;
    let mut repaired = Vec::new();
    if keep_non_finite {
        let label_of = |channel: usize| {
            cols.iter()
                .find(|c| c.channel == channel)
                .map_or_else(|| format!("channel #{channel}"), |c| c.label.clone())
        };
        let runs = interpolate_non_finite(&mut raw).map_err(|RepairError::NoFiniteValue { channel }| {
            CsvImportError::Cell {
                file: file.to_string(),
                line: 0,
                column: label_of(channel),
                reason: "no finite value in the whole column: nothing to interpolate from".into(),
            }
        })?;
        for r in runs {
            let line_of = |f: usize| lines.get(f).copied().unwrap_or(0);
            repaired.push(InterpolatedRun {
                column: label_of(r.channel),
                channel: profile.channels.get(r.channel).map_or_else(String::new, |c| c.name.clone()),
                frames: (r.first, r.last),
                lines: (line_of(r.first), line_of(r.last)),
            });
        }
    }
    Ok((Recording { timestamps, raw, cut_last_row }, repaired))
}

/// A cell as a number: finite unless `allow_non_finite`, which also reads an
/// empty cell as NaN (a logger leaves a value out when a sensor's packet was
/// lost), so that it is interpolated like one.
fn parse_cell(text: &str, allow_non_finite: bool) -> std::result::Result<f64, String> {
    if text.is_empty() {
        return if allow_non_finite {
            Ok(f64::NAN)
        } else {
            Err("empty cell (a value the logger left out? `import csv --interpolate-non-finite` fills empty, NaN \
                 and infinite cells by interpolation)"
                .into())
        };
    }
    match text.parse::<f64>() {
        Ok(v) if v.is_finite() || allow_non_finite => Ok(v),
        Ok(v) => Err(format!(
            "{text:?} is {v}: NaN and infinite values are refused (`import csv --interpolate-non-finite` \
             replaces them by interpolation)"
        )),
        Err(_) => Err(format!("{text:?} is not a number")),
    }
}

/// Reads a CSV recording from a file.
pub fn read_csv_file(path: &Path, mapping: &CsvMapping, profile: &DeviceProfile) -> Result<Recording> {
    read_csv_file_with(path, mapping, profile, NonFinite::Refuse).map(|(r, _)| r)
}

/// Reads a CSV recording from a file with a choice for non-finite cells.
pub fn read_csv_file_with(
    path: &Path,
    mapping: &CsvMapping,
    profile: &DeviceProfile,
    non_finite: NonFinite,
) -> Result<(Recording, Vec<InterpolatedRun>)> {
    let name = path.display().to_string();
    let f = std::fs::File::open(path).map_err(|e| CsvImportError::Io { file: name.clone(), source: e })?;
    read_csv_with(&name, std::io::BufReader::new(f), mapping, profile, non_finite)
}

/// Reads a CSV recording held in memory; `name` names it in errors.
pub fn read_csv_str(name: &str, text: &str, mapping: &CsvMapping, profile: &DeviceProfile) -> Result<Recording> {
    read_csv(name, text.as_bytes(), mapping, profile)
}

/// Resamples a recording to a fixed rate: output frame `k` is at `k / rate_hz`
/// seconds for every `k` with `k / rate_hz` not past the last timestamp, and
/// each channel is linearly interpolated between the two recorded frames
/// around that time (a recorded frame at exactly that time is copied; where
/// several share a time, the last one counts). `name` names the recording in errors.
pub fn resample(rec: &Recording, rate_hz: f64, name: &str) -> Result<Recording> {
    resample_within(rec, rate_hz, None, name).map(|(r, _)| r)
}

/// The default `--max-gap-ms` of `import csv --resample`: steps between
/// recorded frames longer than this are not interpolated across.
pub const DEFAULT_MAX_GAP_MS: f64 = 100.0;

/// [`resample`] that never interpolates across a step between recorded frames
/// longer than `max_gap_s`: output frames that would fall strictly inside
/// such a step are left out, so the resampled timestamps keep the gap (a
/// frame exactly at a recorded time is still copied). Returns the recording
/// and the number of output frames left out. `None` interpolates everywhere.
pub fn resample_within(
    rec: &Recording,
    rate_hz: f64,
    max_gap_s: Option<f64>,
    name: &str,
) -> Result<(Recording, usize)> {
    let err = |reason: String| CsvImportError::Row { file: name.to_string(), line: 0, reason };
    if !(rate_hz.is_finite() && rate_hz > 0.0) {
        return Err(err(format!("resampling rate {rate_hz} Hz must be positive and finite")));
    }
    if let Some(g) = max_gap_s {
        if !(g.is_finite() && g >= 0.0) {
            return Err(err(format!("the longest step to interpolate across must be a non-negative time, got {g} s")));
        }
    }
    let (Some(&first), Some(&last)) = (rec.timestamps.first(), rec.timestamps.last()) else {
        return Err(err("nothing to resample: no frames".into()));
    };
    let span = last - first;
    let limit = rec.len().saturating_mul(MAX_RESAMPLE_FACTOR).saturating_add(RESAMPLE_SLACK);
    // A tiny tolerance so that a last stamp of 0.3 at 10 Hz yields frame 3.
    let count_f = (span * rate_hz * (1.0 + 1e-12)).floor() + 1.0;
    if !(count_f.is_finite() && count_f <= limit as f64) {
        return Err(err(format!(
            "resampling {span} s at {rate_hz} Hz gives {count_f} frames, more than {MAX_RESAMPLE_FACTOR} per recorded \
             frame ({} recorded); is the time unit in the mapping right?",
            rec.len()
        )));
    }
    let count = count_f as usize;
    let nc = rec.raw.channels;
    let mut timestamps = Vec::with_capacity(count);
    let mut data = Vec::with_capacity(count.saturating_mul(nc));
    let mut j = 0usize;
    let mut absent = 0usize;
    for k in 0..count {
        let t = first + k as f64 / rate_hz;
        // Advance to the last recorded frame at or before t.
        while j + 1 < rec.len() && rec.timestamps[j + 1] <= t {
            j += 1;
        }
        if let (Some(limit), Some(&next)) = (max_gap_s, rec.timestamps.get(j + 1)) {
            if next - rec.timestamps[j] > limit && t > rec.timestamps[j] {
                absent += 1;
                continue;
            }
        }
        let a = rec.raw.frame(j).unwrap_or(&[]);
        match rec.raw.frame(j + 1) {
            Some(b) if rec.timestamps[j + 1] > rec.timestamps[j] && t > rec.timestamps[j] => {
                let w = (t - rec.timestamps[j]) / (rec.timestamps[j + 1] - rec.timestamps[j]);
                data.extend(a.iter().zip(b).map(|(x, y)| x + w * (y - x)));
            }
            _ => data.extend_from_slice(a),
        }
        timestamps.push(k as f64 / rate_hz);
    }
    let raw = RawFrames::new(nc, data).ok_or_else(|| err("resampled frames do not fit the channel count".into()))?;
    Ok((Recording { timestamps, raw, cut_last_row: rec.cut_last_row.clone() }, absent))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn profile() -> DeviceProfile {
        DeviceProfile::cyberglove18_tactile16()
    }

    fn mapping(json: &str) -> CsvMapping {
        match CsvMapping::from_json_str("m.json", json) {
            Ok(m) => m,
            Err(e) => panic!("{e}"),
        }
    }

    const BASIC: &str = r#"{"profile": "cyberglove18_tactile16", "time": {"column": "t", "unit": "ms"},
        "columns": [{"column": "a", "channel": "index_mpj"},
                    {"column": "p", "channel": "tac_index_tip", "scale": -1, "offset": 4095}]}"#;

    #[test]
    fn header_columns_transform_and_rest_values() {
        let m = mapping(BASIC);
        let r = read_csv_str("x.csv", "t,p,a\n100,4095,10\n110,95,20\n", &m, &profile());
        let r = match r {
            Ok(r) => r,
            Err(e) => panic!("{e}"),
        };
        let p = profile();
        assert_eq!(r.timestamps, vec![0.0, 0.01]);
        let (im, tip, mm) = (p.index_of("index_mpj"), p.index_of("tac_index_tip"), p.index_of("middle_mpj"));
        let (im, tip, mm) = (im.unwrap_or(0), tip.unwrap_or(0), mm.unwrap_or(0));
        assert_eq!(r.raw.get(1, im), Some(20.0));
        assert_eq!(r.raw.get(0, tip), Some(0.0));
        assert_eq!(r.raw.get(1, tip), Some(4000.0));
        assert_eq!(r.raw.get(0, mm), Some(p.channels[mm].nominal_zero));
    }

    #[test]
    fn a_last_row_cut_short_is_left_out_and_one_inside_is_refused() {
        let m = mapping(BASIC);
        let p = profile();
        // Cut short, then cut inside a number, each followed by blank lines.
        for (text, fields) in
            [("t,p,a\n100,4095,10\n110,95,20\n120,9\n\n", 2), ("t,p,a\n100,4095,10\n110,95,20\n120,95,2e-\n", 3)]
        {
            let r = read_csv_str("x.csv", text, &m, &p).unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(r.timestamps, vec![0.0, 0.01]);
            let cut = r.cut_last_row.expect("the last row left out");
            assert_eq!((cut.line, cut.fields), (4, fields));
            assert!(cut.reason.starts_with("x.csv:4: column a"), "{}", cut.reason);
        }
        // The same row anywhere else is an error.
        let e = read_csv_str("x.csv", "t,p,a\n100,4095,10\n120,9\n130,95,20\n", &m, &p).unwrap_err().to_string();
        assert!(e.starts_with("x.csv:3: column a: missing"), "{e}");
        let whole = read_csv_str("x.csv", "t,p,a\n100,4095,10\n110,95,20\n", &m, &p).unwrap_or_else(|e| panic!("{e}"));
        assert!(whole.cut_last_row.is_none());
    }

    #[test]
    fn non_finite_cells_are_refused_by_default_and_interpolated_on_request() {
        let m = mapping(BASIC);
        let p = profile();
        let text = "t,p,a\n100,4095,10\n110,4095,nan\n120,4095,inf\n130,NaN,40\n";
        let e = read_csv_str("x.csv", text, &m, &p).unwrap_err().to_string();
        assert!(e.starts_with("x.csv:3: column a: \"nan\" is NaN"), "{e}");
        assert!(e.contains("--interpolate-non-finite"), "{e}");
        let (r, runs) = read_csv_with("x.csv", text.as_bytes(), &m, &p, NonFinite::Interpolate).unwrap();
        let im = p.index_of("index_mpj").unwrap();
        let tip = p.index_of("tac_index_tip").unwrap();
        assert_eq!((0..4).map(|t| r.raw.get(t, im).unwrap()).collect::<Vec<_>>(), vec![10.0, 20.0, 30.0, 40.0]);
        // The pad's last cell copies the previous (transformed) value.
        assert_eq!(r.raw.get(3, tip), Some(0.0));
        assert!(r.raw.data.iter().all(|v| v.is_finite()));
        assert_eq!(
            runs,
            vec![
                InterpolatedRun { column: "a".into(), channel: "index_mpj".into(), frames: (1, 2), lines: (3, 4) },
                InterpolatedRun { column: "p".into(), channel: "tac_index_tip".into(), frames: (3, 3), lines: (5, 5) },
            ]
        );
        // Empty cells (values a logger left out) are refused with the same
        // hint, and interpolated like NaN on request.
        let gaps = "t,p,a\n100,4095,10\n110,4095,\n120,4095,30\n";
        let e = read_csv_str("x.csv", gaps, &m, &p).unwrap_err().to_string();
        assert!(e.starts_with("x.csv:3: column a: empty cell") && e.contains("--interpolate-non-finite"), "{e}");
        let (r, runs) = read_csv_with("x.csv", gaps.as_bytes(), &m, &p, NonFinite::Interpolate).unwrap();
        assert_eq!(r.raw.get(1, im), Some(20.0));
        assert_eq!(runs.len(), 1);
        // A column with nothing finite cannot be repaired; a NaN time never can.
        let e = read_csv_with("x.csv", "t,p,a\n100,1,nan\n110,2,nan\n".as_bytes(), &m, &p, NonFinite::Interpolate)
            .unwrap_err()
            .to_string();
        assert!(e.contains("column a: no finite value"), "{e}");
        let e = read_csv_with("x.csv", "t,p,a\nnan,1,1\n".as_bytes(), &m, &p, NonFinite::Interpolate)
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("x.csv:2: column t:"), "{e}");
    }

    #[test]
    fn errors_name_line_and_column() {
        let m = mapping(BASIC);
        let e = read_csv_str("x.csv", "t,p,a\n0,1,2\n10,abc,3\n", &m, &profile()).err().map(|e| e.to_string());
        assert_eq!(e.as_deref(), Some("x.csv:3: column p: \"abc\" is not a number"));
        let e = read_csv_str("x.csv", "t,p,a\n0,1,2\n10,NaN,3\n", &m, &profile()).err().map(|e| e.to_string());
        assert!(e.as_deref().is_some_and(|e| e.starts_with("x.csv:3: column p:") && e.contains("NaN")), "{e:?}");
        let e = read_csv_str("x.csv", "t,p,a\n10,1,2\n5,1,3\n", &m, &profile()).err().map(|e| e.to_string());
        assert!(e.as_deref().is_some_and(|e| e.starts_with("x.csv:3: column t: time goes backwards")), "{e:?}");
        let e = read_csv_str("x.csv", "t,a\n10,1\n", &m, &profile()).err().map(|e| e.to_string());
        assert!(e.as_deref().is_some_and(|e| e.starts_with("x.csv:1: column p: missing")), "{e:?}");
        let e = read_csv_str("x.csv", "t,p,a\n10,1\n", &m, &profile()).err().map(|e| e.to_string());
        assert!(e.as_deref().is_some_and(|e| e.starts_with("x.csv:2: column a: missing")), "{e:?}");
    }

    #[test]
    fn unknown_channels_and_double_feeds_are_refused() {
        let m = mapping(
            r#"{"profile": "cyberglove18_tactile16", "time": {"column": 0, "unit": "s"},
            "columns": [{"column": 1, "channel": "index_dij"}]}"#,
        );
        let e = m.check(&profile()).err().map(|e| e.to_string()).unwrap_or_default();
        assert!(e.starts_with("m.json: column #1 feeds channel \"index_dij\""), "{e}");
        let m = mapping(
            r#"{"profile": "cyberglove18_tactile16", "time": {"column": 0, "unit": "s"},
            "columns": [{"column": 1, "channel": "index_mpj"}, {"column": 2, "channel": "index_mpj"}]}"#,
        );
        assert!(m.check(&profile()).is_err());
        let e = CsvMapping::from_json_str(
            "m.json",
            r#"{"profile": "p", "header": false,
            "time": {"column": "t", "unit": "s"}, "columns": [{"column": 1, "channel": "x"}]}"#,
        );
        assert!(e.is_err());
        let e = CsvMapping::from_json_str(
            "m.json",
            r#"{"profile": "p", "time": {"column": 0, "unit": "frame"},
            "columns": [{"column": 1, "channel": "x"}]}"#,
        );
        assert!(e.is_err());
    }

    #[test]
    fn combined_columns_and_cell_units_feed_one_channel() {
        let m = mapping(
            r##"{"profile": "cyberglove18_tactile16", "time": {"column": "t", "unit": "s"},
            "columns": [{"columns": {"a": 1, "b": -1}, "channel": "index_middle_abduction", "offset": 100},
                        {"columns": {"#3": 2}, "channel": "palm_arch"}]}"##,
        );
        let p = profile();
        let r = read_csv_str("x.csv", "t,a,b,c\n0,50,20,7\n0.01,40,45,8\n", &m, &p).unwrap_or_else(|e| panic!("{e}"));
        let imab = p.index_of("index_middle_abduction").unwrap_or(0);
        let arch = p.index_of("palm_arch").unwrap_or(0);
        assert_eq!(r.raw.get(0, imab), Some(130.0));
        assert_eq!(r.raw.get(1, imab), Some(95.0));
        assert_eq!(r.raw.get(1, arch), Some(16.0));
        let e = read_csv_str("x.csv", "t,a,b,c\n0,50,x,7\n", &m, &p).unwrap_err().to_string();
        assert_eq!(e, "x.csv:2: column b: \"x\" is not a number");
        let e = read_csv_str("x.csv", "t,a,c\n0,50,7\n", &m, &p).unwrap_err().to_string();
        assert!(e.starts_with("x.csv:1: column b: missing"), "{e}");
        // Shape errors: both forms, neither, a zero weight, names without a header.
        for (json, want) in [
            (r#"{"column": "a", "columns": {"b": 1}, "channel": "palm_arch"}"#, "not both"),
            (r#"{"channel": "palm_arch"}"#, "say where its values are"),
            (r#"{"columns": {"a": 0}, "channel": "palm_arch"}"#, "finite, non-zero"),
            (r#"{"columns": {}, "channel": "palm_arch"}"#, "is empty"),
        ] {
            let text = format!(r#"{{"profile": "p", "time": {{"column": 0, "unit": "s"}}, "columns": [{json}]}}"#);
            let e = CsvMapping::from_json_str("m.json", &text).err().map(|e| e.to_string()).unwrap_or_default();
            assert!(e.contains(want), "{json}: {e}");
        }
        let text = r#"{"profile": "p", "header": false, "time": {"column": 0, "unit": "s"},
            "columns": [{"columns": {"a": 1}, "channel": "x"}]}"#;
        let e = CsvMapping::from_json_str("m.json", text).err().map(|e| e.to_string()).unwrap_or_default();
        assert!(e.contains("write \"#N\""), "{e}");
        // A column in degrees into a channel whose readings are in counts does not convert.
        let m = mapping(
            r#"{"profile": "cyberglove18_tactile16", "time": {"column": 0, "unit": "s"}, "header": false,
            "columns": [{"column": 1, "channel": "index_mpj", "unit": "deg"}]}"#,
        );
        let e = m.check(&p).err().map(|e| e.to_string()).unwrap_or_default();
        assert!(e.contains("is in deg but channel \"index_mpj\" reads counts"), "{e}");
    }

    #[test]
    fn a_preamble_and_a_units_row_are_skipped_and_lines_stay_the_files() {
        let m = mapping(
            r#"{"profile": "cyberglove18_tactile16", "skip_lines": 2, "skip_rows": 1,
            "time": {"column": "t", "unit": "ms"}, "columns": [{"column": "a", "channel": "index_mpj"}]}"#,
        );
        let text = "Device: glove, serial 42\nDate: 2026-12-21\nt,a\nms,deg\n100,1\n110,2\n";
        let r = read_csv_str("x.csv", text, &m, &profile()).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(r.timestamps, vec![0.0, 0.01]);
        // Line 6 of the file is the one named.
        let bad = "Device: glove, serial 42\nDate: 2026-12-21\nt,a\nms,deg\n100,1\n110,x\n";
        let e = read_csv_str("x.csv", bad, &m, &profile()).err().map(|e| e.to_string()).unwrap_or_default();
        assert!(e.starts_with("x.csv:6: column a"), "{e}");
        // A file shorter than its preamble says so.
        let e =
            read_csv_str("x.csv", "Device: glove\n", &m, &profile()).err().map(|e| e.to_string()).unwrap_or_default();
        assert!(e.contains("skip_lines"), "{e}");
        // A name is looked up in the file's header line, exactly.
        let mc = mapping(
            r#"{"profile": "cyberglove18_tactile16", "skip_lines": 2, "skip_rows": 1,
            "time": {"column": "T", "unit": "ms"}, "columns": [{"column": "a", "channel": "index_mpj"}]}"#,
        );
        let e = read_csv_str("x.csv", text, &mc, &profile()).err().map(|e| e.to_string()).unwrap_or_default();
        assert!(e.starts_with("x.csv:3: column T") && e.contains("matched exactly: \"t\"?"), "{e}");
        // Another delimiter: the header is one field.
        let semi = text.replace(',', ";");
        let e = read_csv_str("x.csv", &semi, &m, &profile()).err().map(|e| e.to_string()).unwrap_or_default();
        assert!(e.contains("is the mapping's \"delimiter\" \";\"?"), "{e}");
        // Without skip_rows the units row is no number.
        let m0 = mapping(
            r#"{"profile": "cyberglove18_tactile16", "skip_lines": 2,
            "time": {"column": "t", "unit": "ms"}, "columns": [{"column": "a", "channel": "index_mpj"}]}"#,
        );
        let e = read_csv_str("x.csv", text, &m0, &profile()).err().map(|e| e.to_string()).unwrap_or_default();
        assert!(e.starts_with("x.csv:4: column t"), "{e}");
    }

    #[test]
    fn decimal_commas_are_read_where_the_mapping_says_so() {
        let json = |decimal: &str, delimiter: &str| {
            format!(
                r#"{{"profile": "cyberglove18_tactile16", "delimiter": "{delimiter}", "decimal": "{decimal}",
                "time": {{"column": "t", "unit": "s"}}, "columns": [{{"column": "a", "channel": "index_mpj"}}]}}"#
            )
        };
        let m = mapping(&json(",", ";"));
        let r = read_csv_str("x.csv", "t;a\n0,00;12,5\n0,01;-3,25\n", &m, &profile()).unwrap_or_else(|e| panic!("{e}"));
        let im = profile().index_of("index_mpj").unwrap_or(0);
        assert_eq!(r.timestamps, vec![0.0, 0.01]);
        assert_eq!((r.raw.get(0, im), r.raw.get(1, im)), (Some(12.5), Some(-3.25)));
        // Without it, a comma is no number, and the error says where.
        let plain = mapping(&json(".", ";"));
        let e = read_csv_str("x.csv", "t;a\n0;12,5\n", &plain, &profile()).err().map(|e| e.to_string());
        assert!(
            e.as_deref().is_some_and(|e| e.contains("x.csv:2")
                && e.contains("\"12,5\" is not a number")
                && e.contains("\"decimal\": \",\"")),
            "{e:?}"
        );
        // A comma cannot be both.
        for bad in [json(",", ","), json(";", ";")] {
            let e = CsvMapping::from_json_str("m.json", &bad).and_then(|m| m.check(&profile()).map(|_| m));
            assert!(e.is_err(), "{bad}");
        }
    }

    #[test]
    fn times_in_any_unit_and_as_dates_and_times_of_day() {
        let read = |unit: &str, rows: &str| {
            let m = mapping(&format!(
                r#"{{"profile": "cyberglove18_tactile16", "header": false, "time": {{"column": 0, "unit": "{unit}"}},
                "columns": [{{"column": 1, "channel": "index_mpj"}}]}}"#
            ));
            read_csv_str("x.csv", rows, &m, &profile())
        };
        let ts = |unit: &str, rows: &str| -> Vec<String> {
            let r = read(unit, rows).unwrap_or_else(|e| panic!("{unit}: {e}"));
            r.timestamps.iter().map(|t| format!("{t:.4}")).collect()
        };
        assert_eq!(ts("us", "1000000,0\n1016667,1\n"), ["0.0000", "0.0167"]);
        assert_eq!(ts("nanoseconds", "1734790985000000000,0\n1734790985010000000,1\n"), ["0.0000", "0.0100"]);
        // Exactly: 19-digit clocks are made relative in integers.
        let r = read("ns", "1734790985000000000,0\n1734790985010000001,1\n").unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(r.timestamps, vec![0.0, 0.010000001]);
        // RFC 3339 with offsets, one row an hour ahead in its own zone.
        assert_eq!(
            ts("datetime", "2026-12-21T14:03:05.120Z,0\n2026-12-21T15:03:05.130+01:00,1\n"),
            ["0.0000", "0.0100"]
        );
        // A spreadsheet's date and time without an offset, with a space.
        assert_eq!(ts("iso8601", "2026-12-21 14:03:05.120,0\n2026-12-21 14:03:05.140,1\n"), ["0.0000", "0.0200"]);
        // Times of day over midnight.
        assert_eq!(ts("clock", "23:59:59.990,0\n00:00:00.000,1\n00:00:00.010,2\n"), ["0.0000", "0.0100", "0.0200"]);
        // A cell that is no time names the file, line and column.
        let e = read("datetime", "14:03:05.120,0\nsoon,1\n").err().map(|e| e.to_string()).unwrap_or_default();
        assert!(e.starts_with("x.csv:2") && e.contains("\"soon\" is not a date and time"), "{e}");
    }

    #[test]
    fn resampling_leaves_long_gaps_absent() {
        let m = mapping(
            r#"{"profile": "cyberglove18_tactile16", "header": false, "time": {"column": 0, "unit": "s"},
            "columns": [{"column": 1, "channel": "index_mpj"}]}"#,
        );
        // 10 Hz, then a 1 s pause, then 10 Hz again.
        let r = read_csv_str("x.csv", "0,0\n0.1,10\n0.2,20\n1.2,120\n1.3,130\n", &m, &profile())
            .unwrap_or_else(|e| panic!("{e}"));
        let (s, absent) = resample_within(&r, 20.0, Some(0.5), "x.csv").unwrap_or_else(|e| panic!("{e}"));
        let ts: Vec<String> = s.timestamps.iter().map(|t| format!("{t:.2}")).collect();
        assert_eq!(ts, ["0.00", "0.05", "0.10", "0.15", "0.20", "1.20", "1.25", "1.30"]);
        assert_eq!(absent, 19);
        let im = profile().index_of("index_mpj").unwrap_or(0);
        assert_eq!(s.raw.get(5, im), Some(120.0));
        // Without a limit the pause is a straight ramp.
        let (all, none) = resample_within(&r, 20.0, None, "x.csv").unwrap_or_else(|e| panic!("{e}"));
        assert_eq!((all.len(), none), (27, 0));
        assert!((all.raw.get(10, im).unwrap_or(0.0) - 50.0).abs() < 1e-9);
    }

    #[test]
    fn resampling_interpolates_and_is_bounded() {
        let m = mapping(
            r#"{"profile": "cyberglove18_tactile16", "header": false, "time": {"column": 0, "unit": "s"},
            "columns": [{"column": 1, "channel": "index_mpj"}]}"#,
        );
        let r = match read_csv_str("x.csv", "0,0\n0.1,10\n0.3,30\n", &m, &profile()) {
            Ok(r) => r,
            Err(e) => panic!("{e}"),
        };
        let im = profile().index_of("index_mpj").unwrap_or(0);
        let s = match resample(&r, 20.0, "x.csv") {
            Ok(s) => s,
            Err(e) => panic!("{e}"),
        };
        assert_eq!(s.len(), 7);
        let vals: Vec<f64> = (0..7).filter_map(|t| s.raw.get(t, im)).collect();
        for (v, want) in vals.iter().zip([0.0, 5.0, 10.0, 15.0, 20.0, 25.0, 30.0]) {
            assert!((v - want).abs() < 1e-9, "{vals:?}");
        }
        let huge = Recording { timestamps: vec![0.0, 1e9], raw: r.raw.clone(), cut_last_row: None };
        assert!(resample(&huge, 100.0, "x").is_err());
    }
}
