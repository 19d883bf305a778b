//! Praat TextGrids: label tiers as interval tiers.
//!
//! Written in Praat's long text format. Praat needs each tier's intervals
//! to cover it without gaps, so the gaps between segments are written as
//! intervals with empty text; on reading, empty intervals are dropped.
//! Read: the long and the short text formats (both are the same sequence of
//! strings, numbers and flags; the long one adds labels, which are
//! skipped), in UTF-8 or, with a byte-order mark, UTF-16 as Praat may save.
//! Point tiers (`TextTier`) have no durations and are skipped.

use super::error::{read_bytes, write_bytes, FormatError, Result};
use super::tiers::{FrameClock, Tier};
use crate::model::Segment;
use std::fmt::Write as _;
use std::path::Path;

/// One interval of a tier being written, in seconds.
struct Interval<'a> {
    xmin: f64,
    xmax: f64,
    text: &'a str,
}

/// A string as Praat quotes it: inner quotes doubled.
fn praat_str(s: &str) -> String {
    format!("\"{}\"", s.replace('"', "\"\""))
}

/// A tier's intervals from `xmin` to `xmax`, gaps filled with empty text.
fn intervals<'a>(t: &'a Tier, clock: &FrameClock, xmin: f64, xmax: f64) -> Result<Vec<Interval<'a>>> {
    let mut segs: Vec<&Segment> = t.segments.iter().collect();
    segs.sort_by_key(|s| s.start);
    let mut out = Vec::new();
    let mut cursor = xmin;
    let mut last_end: Option<usize> = None;
    for s in segs {
        if s.end < s.start || last_end.is_some_and(|e| s.start <= e) {
            return Err(FormatError::invalid(
                format!("tier {:?}", t.name),
                format!(
                    "segment {:?} at frames {}..={} overlaps the one before or is reversed",
                    s.label, s.start, s.end
                ),
            ));
        }
        let (a, b) = clock.segment_times(s);
        if a > cursor {
            out.push(Interval { xmin: cursor, xmax: a, text: "" });
        }
        out.push(Interval { xmin: a, xmax: b, text: &s.label });
        cursor = b;
        last_end = Some(s.end);
    }
    if cursor < xmax || out.is_empty() {
        out.push(Interval { xmin: cursor, xmax, text: "" });
    }
    Ok(out)
}

/// The tiers as a TextGrid in Praat's long text format, times from `clock`.
pub fn write_textgrid_string(tiers: &[Tier], clock: &FrameClock) -> Result<String> {
    let xmin = clock.frame_start(0);
    let last = tiers.iter().flat_map(|t| t.segments.iter().map(|s| s.end)).max().unwrap_or(0);
    let xmax = clock.frame_end(last);
    let mut out = String::new();
    let _ = write!(
        out,
        "File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n\nxmin = {xmin} \nxmax = {xmax} \ntiers? <exists> \nsize = {} \nitem []: \n",
        tiers.len()
    );
    for (k, t) in tiers.iter().enumerate() {
        let iv = intervals(t, clock, xmin, xmax)?;
        let _ = write!(
            out,
            "    item [{}]:\n        class = \"IntervalTier\" \n        name = {} \n        xmin = {xmin} \n        xmax = {xmax} \n        intervals: size = {} \n",
            k + 1,
            praat_str(&t.name),
            iv.len()
        );
        for (i, v) in iv.iter().enumerate() {
            let _ = write!(
                out,
                "        intervals [{}]:\n            xmin = {} \n            xmax = {} \n            text = {} \n",
                i + 1,
                v.xmin,
                v.xmax,
                praat_str(v.text)
            );
        }
    }
    Ok(out)
}

/// Writes tiers to a TextGrid file (UTF-8).
pub fn write_textgrid_file(path: impl AsRef<Path>, tiers: &[Tier], clock: &FrameClock) -> Result<()> {
    write_bytes(path.as_ref(), write_textgrid_string(tiers, clock)?.as_bytes())
}

/// What the reader takes from a TextGrid.
#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Str(String),
    Num(f64),
    Flag(String),
}

/// Praat's text objects as a sequence of strings, numbers and `<flags>`,
/// each with its line and column. Labels (`xmin =`, `item [1]:`), bracketed
/// indices and `!` comments are skipped.
fn lex(name: &str, text: &str) -> Result<Vec<(Tok, usize, usize)>> {
    let mut out = Vec::new();
    for (ln, line) in text.lines().enumerate() {
        let chars: Vec<char> = line.chars().collect();
        let mut i = 0;
        while i < chars.len() {
            let c = chars[i];
            let col = i + 1;
            if c.is_whitespace() {
                i += 1;
            } else if c == '!' {
                break;
            } else if c == '"' {
                // Strings may span lines in Praat; grasplab's labels do not, and
                // a string left open at the end of a line is reported there.
                let mut s = String::new();
                i += 1;
                loop {
                    match chars.get(i) {
                        Some('"') if chars.get(i + 1) == Some(&'"') => {
                            s.push('"');
                            i += 2;
                        }
                        Some('"') => {
                            i += 1;
                            break;
                        }
                        Some(d) => {
                            s.push(*d);
                            i += 1;
                        }
                        None => return Err(FormatError::text(name, ln + 1, col, "string not closed on its line")),
                    }
                }
                out.push((Tok::Str(s), ln + 1, col));
            } else if c == '<' {
                let end = chars[i..].iter().position(|d| *d == '>').map(|p| i + p);
                let Some(end) = end else {
                    return Err(FormatError::text(name, ln + 1, col, "flag not closed by '>'"));
                };
                out.push((Tok::Flag(chars[i + 1..end].iter().collect()), ln + 1, col));
                i = end + 1;
            } else if c == '[' {
                i = chars[i..].iter().position(|d| *d == ']').map_or(chars.len(), |p| i + p + 1);
            } else {
                let start = i;
                while i < chars.len() && !chars[i].is_whitespace() {
                    i += 1;
                }
                let w: String = chars[start..i].iter().collect();
                if c.is_ascii_digit() || c == '-' || c == '+' || c == '.' {
                    if let Ok(v) = w.parse::<f64>() {
                        out.push((Tok::Num(v), ln + 1, col));
                    }
                }
            }
        }
    }
    Ok(out)
}

/// A cursor over the tokens.
struct Cursor<'a> {
    name: &'a str,
    toks: Vec<(Tok, usize, usize)>,
    pos: usize,
    end_line: usize,
}

impl Cursor<'_> {
    fn err(&self, reason: impl Into<String>) -> FormatError {
        let (l, c) = self.toks.get(self.pos).map_or((self.end_line, 1), |t| (t.1, t.2));
        FormatError::text(self.name, l, c, reason)
    }

    fn err_prev(&self, reason: impl Into<String>) -> FormatError {
        let (l, c) = self.pos.checked_sub(1).and_then(|p| self.toks.get(p)).map_or((self.end_line, 1), |t| (t.1, t.2));
        FormatError::text(self.name, l, c, reason)
    }

    fn string(&mut self, what: &str) -> Result<String> {
        match self.toks.get(self.pos) {
            Some((Tok::Str(s), _, _)) => {
                let s = s.clone();
                self.pos += 1;
                Ok(s)
            }
            _ => Err(self.err(format!("expected {what} (a quoted string)"))),
        }
    }

    fn number(&mut self, what: &str) -> Result<f64> {
        match self.toks.get(self.pos) {
            Some((Tok::Num(v), _, _)) if v.is_finite() => {
                let v = *v;
                self.pos += 1;
                Ok(v)
            }
            _ => Err(self.err(format!("expected {what} (a number)"))),
        }
    }

    fn count(&mut self, what: &str) -> Result<u64> {
        let v = self.number(what)?;
        if v < 0.0 || v.fract() != 0.0 || v > 1e15 {
            return Err(self.err_prev(format!("{what} {v} is not a count")));
        }
        Ok(v as u64)
    }
}

/// Reads the interval tiers of a TextGrid held in memory; `name` names it
/// in errors. Times map to the nearest frames of `clock`.
pub fn read_textgrid_str(name: &str, text: &str, clock: &FrameClock) -> Result<Vec<Tier>> {
    let toks = lex(name, text)?;
    let mut c = Cursor { name, toks, pos: 0, end_line: text.lines().count().max(1) };
    if c.string("the file type")? != "ooTextFile" {
        return Err(c.err_prev("the file type is not \"ooTextFile\""));
    }
    if c.string("the object class")? != "TextGrid" {
        return Err(c.err_prev("the object class is not \"TextGrid\""));
    }
    c.number("xmin")?;
    c.number("xmax")?;
    let exists = match c.toks.get(c.pos) {
        Some((Tok::Flag(f), _, _)) => {
            let f = f.clone();
            c.pos += 1;
            f == "exists"
        }
        _ => return Err(c.err("expected <exists> or <absent>")),
    };
    let mut tiers = Vec::new();
    if !exists {
        return Ok(tiers);
    }
    let n = c.count("the number of tiers")?;
    for _ in 0..n {
        let class = c.string("the tier class")?;
        let tier_name = c.string("the tier name")?;
        c.number("the tier's xmin")?;
        c.number("the tier's xmax")?;
        let m = c.count("the number of intervals")?;
        match class.as_str() {
            "IntervalTier" => {
                let mut segments = Vec::new();
                let mut left_out = Vec::new();
                for _ in 0..m {
                    let a = c.number("an interval's xmin")?;
                    let b = c.number("an interval's xmax")?;
                    let label = c.string("an interval's text")?;
                    if b < a {
                        return Err(c.err_prev(format!("interval [{a}, {b}] ends before it starts")));
                    }
                    if label.trim().is_empty() {
                        continue;
                    }
                    match clock.frames_of(a, b) {
                        Some((s, e)) => segments.push(Segment::new(label, s, e)),
                        None => left_out.push(format!("{label:?} [{a} s, {b} s]")),
                    }
                }
                tiers.push(Tier { left_out, ..Tier::new(tier_name, segments) });
            }
            "TextTier" => {
                for _ in 0..m {
                    c.number("a point's time")?;
                    c.string("a point's mark")?;
                }
            }
            other => return Err(c.err_prev(format!("unknown tier class {other:?}"))),
        }
    }
    Ok(tiers)
}

/// Decodes a TextGrid's bytes: UTF-16 with a byte-order mark (as Praat saves
/// non-ASCII text), otherwise UTF-8 with or without one.
fn decode(name: &str, bytes: &[u8]) -> Result<String> {
    let utf16 = |be: bool| -> Result<String> {
        let body = &bytes[2..];
        if !body.len().is_multiple_of(2) {
            return Err(FormatError::binary(name, bytes.len() as u64, "odd number of bytes in UTF-16 text"));
        }
        let units: Vec<u16> = body
            .chunks_exact(2)
            .map(|p| if be { u16::from_be_bytes([p[0], p[1]]) } else { u16::from_le_bytes([p[0], p[1]]) })
            .collect();
        String::from_utf16(&units).map_err(|_| FormatError::binary(name, 2, "invalid UTF-16 text"))
    };
    match bytes {
        [0xFE, 0xFF, ..] => utf16(true),
        [0xFF, 0xFE, ..] => utf16(false),
        [0xEF, 0xBB, 0xBF, rest @ ..] => super::error::utf8(name, rest.to_vec()),
        _ => super::error::utf8(name, bytes.to_vec()),
    }
}

/// Reads the interval tiers of a TextGrid given as bytes.
pub fn read_textgrid_bytes(name: &str, bytes: &[u8], clock: &FrameClock) -> Result<Vec<Tier>> {
    read_textgrid_str(name, &decode(name, bytes)?, clock)
}

/// Reads the interval tiers of a TextGrid file.
pub fn read_textgrid_file(path: impl AsRef<Path>, clock: &FrameClock) -> Result<Vec<Tier>> {
    let path = path.as_ref();
    read_textgrid_bytes(&path.display().to_string(), &read_bytes(path)?, clock)
}
