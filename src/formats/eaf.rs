//! ELAN annotation files (EAF): label tiers as time-aligned annotations.
//!
//! Written: an `ANNOTATION_DOCUMENT` with a `HEADER` in milliseconds, a
//! `TIME_ORDER` with two `TIME_SLOT`s per annotation, one `TIER` per label
//! tier with `ALIGNABLE_ANNOTATION`s, and the linguistic type they refer to.
//! Read: every tier's alignable annotations, mapped back to the nearest
//! frames by a [`FrameClock`]. Reference annotations (symbolic tiers) have
//! no times of their own and are skipped; annotations with an empty value
//! are dropped, as they carry no label; time slots without a value (ELAN's
//! unaligned slots) are refused.

use super::error::{line_col, read_text, utf8, write_bytes, FormatError, Result};
use super::tiers::{FrameClock, Tier};
use crate::model::Segment;
use quick_xml::escape::{escape, resolve_predefined_entity};
use quick_xml::events::{BytesStart, Event};
use quick_xml::Reader;
use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::Path;

/// The linguistic type every written tier uses.
const LINGUISTIC_TYPE: &str = "grasplab-label";

/// Milliseconds, as EAF stores time slots.
fn ms(secs: f64) -> Result<u64> {
    if secs.is_finite() && secs >= 0.0 {
        Ok((secs * 1000.0).round() as u64)
    } else {
        Err(FormatError::invalid("an EAF time", format!("{secs} s is negative or not finite")))
    }
}

/// The tiers as the text of an EAF document, times from `clock`.
pub fn write_eaf_string(tiers: &[Tier], clock: &FrameClock) -> Result<String> {
    let mut slots = String::new();
    let mut body = String::new();
    let mut slot = 0usize;
    let mut ann = 0usize;
    for t in tiers {
        let _ = writeln!(
            body,
            "    <TIER LINGUISTIC_TYPE_REF=\"{LINGUISTIC_TYPE}\" TIER_ID=\"{}\">",
            escape(t.name.as_str())
        );
        for s in &t.segments {
            let (a, b) = clock.segment_times(s);
            for v in [ms(a)?, ms(b)?] {
                slot += 1;
                let _ = writeln!(slots, "        <TIME_SLOT TIME_SLOT_ID=\"ts{slot}\" TIME_VALUE=\"{v}\"/>");
            }
            ann += 1;
            let _ = writeln!(
                body,
                "        <ANNOTATION>\n            <ALIGNABLE_ANNOTATION ANNOTATION_ID=\"a{ann}\" \
                 TIME_SLOT_REF1=\"ts{}\" TIME_SLOT_REF2=\"ts{slot}\">\n                \
                 <ANNOTATION_VALUE>{}</ANNOTATION_VALUE>\n            </ALIGNABLE_ANNOTATION>\n        </ANNOTATION>",
                slot - 1,
                escape(s.label.as_str())
            );
        }
        body.push_str("    </TIER>\n");
    }
    let mut out = String::new();
    let _ = write!(
        out,
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n\
         <ANNOTATION_DOCUMENT AUTHOR=\"grasplab\" DATE=\"{}\" FORMAT=\"3.0\" VERSION=\"3.0\" \
         xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" \
         xsi:noNamespaceSchemaLocation=\"http://www.mpi.nl/tools/elan/EAFv3.0.xsd\">\n    \
         <HEADER MEDIA_FILE=\"\" TIME_UNITS=\"milliseconds\"/>\n    <TIME_ORDER>\n{slots}    </TIME_ORDER>\n{body}    \
         <LINGUISTIC_TYPE GRAPHIC_REFERENCES=\"false\" LINGUISTIC_TYPE_ID=\"{LINGUISTIC_TYPE}\" TIME_ALIGNABLE=\"true\"/>\n\
         </ANNOTATION_DOCUMENT>\n",
        now_utc()
    );
    Ok(out)
}

/// Writes tiers to an EAF file.
pub fn write_eaf_file(path: impl AsRef<Path>, tiers: &[Tier], clock: &FrameClock) -> Result<()> {
    write_bytes(path.as_ref(), write_eaf_string(tiers, clock)?.as_bytes())
}

/// The current time as an XML dateTime (the schema requires a `DATE`).
fn now_utc() -> String {
    jiff::Timestamp::now().strftime("%Y-%m-%dT%H:%M:%SZ").to_string()
}

/// An annotation as read, before its time slots are resolved.
struct RawAnnotation {
    tier: usize,
    ref1: String,
    ref2: String,
    value: String,
    offset: usize,
}

/// The reading state of one document.
struct EafReader<'a> {
    name: &'a str,
    text: &'a str,
}

impl EafReader<'_> {
    fn at(&self, offset: usize, reason: impl Into<String>) -> FormatError {
        let (l, c) = line_col(self.text, offset);
        FormatError::text(self.name, l, c, reason)
    }

    /// The value of attribute `key`, if present.
    fn attr(&self, e: &BytesStart<'_>, key: &str, offset: usize) -> Result<Option<String>> {
        for a in e.attributes() {
            let a = a.map_err(|err| self.at(offset, format!("bad attribute: {err}")))?;
            if a.key.as_ref() == key {
                let v = a
                    .normalized_value(quick_xml::XmlVersion::Implicit1_0)
                    .map_err(|err| self.at(offset, format!("bad attribute {key}: {err}")))?;
                return Ok(Some(v.into_owned()));
            }
        }
        Ok(None)
    }

    fn required(&self, e: &BytesStart<'_>, key: &str, offset: usize) -> Result<String> {
        let el = e.name().as_ref().to_string();
        self.attr(e, key, offset)?.ok_or_else(|| self.at(offset, format!("<{el}> without {key}")))
    }
}

/// Reads the tiers of an EAF document held in memory; `name` names it in
/// errors. Times map to the nearest frames of `clock`.
pub fn read_eaf_str(name: &str, text: &str, clock: &FrameClock) -> Result<Vec<Tier>> {
    let r = EafReader { name, text };
    let mut xml = Reader::from_str(text);
    let mut slots: HashMap<String, Option<u64>> = HashMap::new();
    let mut tiers: Vec<Tier> = Vec::new();
    let mut raw: Vec<RawAnnotation> = Vec::new();
    let mut tier: Option<usize> = None;
    let mut pending: Option<RawAnnotation> = None;
    let mut in_value = false;
    let mut seen_root = false;
    loop {
        let offset = xml.buffer_position() as usize;
        let ev = xml.read_event().map_err(|e| r.at(xml.error_position() as usize, format!("malformed XML: {e}")))?;
        let (start, empty) = match &ev {
            Event::Start(e) => (Some(e), false),
            Event::Empty(e) => (Some(e), true),
            _ => (None, false),
        };
        if let Some(e) = start {
            let el = e.name();
            let el = el.as_ref();
            if !seen_root {
                if el != "ANNOTATION_DOCUMENT" {
                    return Err(r.at(offset, "the root element is not ANNOTATION_DOCUMENT"));
                }
                seen_root = true;
            }
            match el {
                "HEADER" => {
                    if let Some(u) = r.attr(e, "TIME_UNITS", offset)? {
                        if u != "milliseconds" {
                            let (l, c) = line_col(text, offset);
                            return Err(FormatError::unsupported(
                                name,
                                format!("line {l}, column {c}"),
                                format!("TIME_UNITS=\"{u}\" (only milliseconds)"),
                            ));
                        }
                    }
                }
                "TIME_SLOT" => {
                    let id = r.required(e, "TIME_SLOT_ID", offset)?;
                    let value = match r.attr(e, "TIME_VALUE", offset)? {
                        None => None,
                        Some(v) => Some(
                            v.trim()
                                .parse::<u64>()
                                .map_err(|_| r.at(offset, format!("TIME_VALUE {v:?} is not a whole number of ms")))?,
                        ),
                    };
                    slots.insert(id, value);
                }
                "TIER" => {
                    let id = r.required(e, "TIER_ID", offset)?;
                    tiers.push(Tier::new(id, Vec::new()));
                    tier = (!empty).then_some(tiers.len() - 1);
                }
                "ALIGNABLE_ANNOTATION" => {
                    let Some(t) = tier else {
                        return Err(r.at(offset, "ALIGNABLE_ANNOTATION outside a TIER"));
                    };
                    let ann = RawAnnotation {
                        tier: t,
                        ref1: r.required(e, "TIME_SLOT_REF1", offset)?,
                        ref2: r.required(e, "TIME_SLOT_REF2", offset)?,
                        value: String::new(),
                        offset,
                    };
                    if empty {
                        raw.push(ann);
                    } else {
                        pending = Some(ann);
                    }
                }
                "ANNOTATION_VALUE" => in_value = !empty && pending.is_some(),
                _ => {}
            }
            continue;
        }
        match ev {
            Event::End(e) => match e.name().as_ref() {
                "TIER" => tier = None,
                "ANNOTATION_VALUE" => in_value = false,
                "ALIGNABLE_ANNOTATION" => raw.extend(pending.take()),
                _ => {}
            },
            Event::Text(t) if in_value => {
                if let Some(p) = pending.as_mut() {
                    p.value.push_str(&t.xml10_content());
                }
            }
            Event::CData(t) if in_value => {
                if let Some(p) = pending.as_mut() {
                    p.value.push_str(&t.xml10_content());
                }
            }
            Event::GeneralRef(g) if in_value => {
                let ch = match g.resolve_char_ref() {
                    Ok(Some(c)) => c.to_string(),
                    Ok(None) => resolve_predefined_entity(&g)
                        .map(str::to_string)
                        .ok_or_else(|| r.at(offset, format!("unknown entity &{};", &*g)))?,
                    Err(e) => return Err(r.at(offset, format!("bad character reference: {e}"))),
                };
                if let Some(p) = pending.as_mut() {
                    p.value.push_str(&ch);
                }
            }
            Event::Eof => break,
            _ => {}
        }
    }
    if !seen_root {
        return Err(r.at(text.len(), "no ANNOTATION_DOCUMENT element"));
    }
    for a in raw {
        if a.value.trim().is_empty() {
            continue;
        }
        let time = |id: &str| -> Result<f64> {
            match slots.get(id) {
                None => Err(r.at(a.offset, format!("time slot {id:?} is not in the TIME_ORDER"))),
                Some(None) => {
                    let (l, c) = line_col(text, a.offset);
                    Err(FormatError::unsupported(
                        name,
                        format!("line {l}, column {c}"),
                        format!("unaligned time slot {id:?}"),
                    ))
                }
                Some(Some(v)) => Ok(*v as f64 / 1000.0),
            }
        };
        let (t1, t2) = (time(&a.ref1)?, time(&a.ref2)?);
        match clock.frames_of(t1, t2) {
            Some((start, end)) => tiers[a.tier].segments.push(Segment::new(a.value, start, end)),
            None => tiers[a.tier].left_out.push(format!("{:?} [{t1} s, {t2} s]", a.value)),
        }
    }
    for t in &mut tiers {
        t.segments.sort_by_key(|s| s.start);
    }
    Ok(tiers)
}

/// Reads the tiers of an EAF document given as bytes (UTF-8).
pub fn read_eaf_bytes(name: &str, bytes: &[u8], clock: &FrameClock) -> Result<Vec<Tier>> {
    read_eaf_str(name, &utf8(name, bytes.to_vec())?, clock)
}

/// Reads the tiers of an EAF file.
pub fn read_eaf_file(path: impl AsRef<Path>, clock: &FrameClock) -> Result<Vec<Tier>> {
    let path = path.as_ref();
    read_eaf_str(&path.display().to_string(), &read_text(path)?, clock)
}
