//! XDF (extensible data format) files, as LabRecorder writes them from LSL
//! streams: read per the format's specification (XDF 1.0, the sccn/xdf
//! wiki's "Specifications").
//!
//! A file is the magic `XDF:` and then chunks. Each chunk is a
//! variable-length count (one byte saying 1, 4 or 8, then an unsigned
//! little-endian integer of that many bytes) of the bytes that follow it, a
//! 16-bit tag and the content:
//!
//! | tag | chunk        | content                                                      |
//! |-----|--------------|--------------------------------------------------------------|
//! | 1   | FileHeader   | XML                                                          |
//! | 2   | StreamHeader | stream id (u32), XML: name, type, channel_count, nominal_srate, channel_format, desc |
//! | 3   | Samples      | stream id, a variable-length sample count, per sample a timestamp byte (8: a double follows; 0: none, the previous + 1/srate) and the values |
//! | 4   | ClockOffset  | stream id, collection time (f64), offset (f64)              |
//! | 5   | Boundary     | 16 bytes                                                     |
//! | 6   | StreamFooter | stream id, XML                                               |
//!
//! Values are little-endian int8/16/32/64, float32 or double64, or strings
//! (a variable-length byte count each). Unknown tags are skipped, as the
//! specification asks. Clock offsets map each stream's timestamps onto the
//! recording computer's clock: [`XdfStream::synced_timestamps`] adds the
//! offset interpolated linearly between measurements (held constant before
//! the first and after the last).
//!
//! Like every reader here it names the file and the byte offset of a
//! problem, never panics, and never sizes a buffer from a count in the file
//! before checking it against the bytes that are left.

use std::path::Path;

use super::error::{FormatError, Result};

/// The channel format of a stream.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ChannelFormat {
    /// 32-bit float.
    Float32,
    /// 64-bit float.
    Double64,
    /// Text.
    String,
    /// 32-bit integer.
    Int32,
    /// 16-bit integer.
    Int16,
    /// 8-bit integer.
    Int8,
    /// 64-bit integer.
    Int64,
}

impl ChannelFormat {
    fn parse(s: &str) -> Option<Self> {
        Some(match s.trim() {
            "float32" => Self::Float32,
            "double64" => Self::Double64,
            "string" => Self::String,
            "int32" => Self::Int32,
            "int16" => Self::Int16,
            "int8" => Self::Int8,
            "int64" => Self::Int64,
            _ => return None,
        })
    }

    /// Bytes per value (0 for strings, which carry their length).
    fn width(self) -> usize {
        match self {
            Self::Float32 | Self::Int32 => 4,
            Self::Double64 | Self::Int64 => 8,
            Self::Int16 => 2,
            Self::Int8 => 1,
            Self::String => 0,
        }
    }
}

/// A channel of a stream description (`desc/channels/channel`): label, unit, type.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ChannelMeta {
    /// The channel's label.
    pub label: String,
    /// Its unit.
    pub unit: String,
    /// Its type.
    pub kind: String,
}

/// One stream of an XDF file.
#[derive(Debug, Clone, PartialEq)]
pub struct XdfStream {
    /// The stream id of its chunks.
    pub id: u32,
    /// `info/name`.
    pub name: String,
    /// `info/type`.
    pub kind: String,
    /// Values per sample.
    pub channel_count: usize,
    /// Hz; 0 for irregular streams.
    pub nominal_rate: f64,
    /// How values are stored.
    pub format: ChannelFormat,
    /// The channels its description lists (may be empty).
    pub channels: Vec<ChannelMeta>,
    /// The stream header's XML.
    pub header_xml: String,
    /// The footer's XML, if the file has one.
    pub footer_xml: Option<String>,
    /// Per sample, its timestamp on the sender's clock (seconds).
    pub timestamps: Vec<f64>,
    /// Numeric values, sample-major (empty for string streams).
    pub values: Vec<f64>,
    /// String values, sample-major (string streams only).
    pub strings: Vec<String>,
    /// Clock offset measurements: (collection time, offset), in file order.
    pub clock_offsets: Vec<(f64, f64)>,
}

impl XdfStream {
    /// Samples read.
    pub fn sample_count(&self) -> usize {
        self.timestamps.len()
    }

    /// The timestamps on the recording computer's clock: each plus the clock
    /// offset interpolated at it.
    pub fn synced_timestamps(&self) -> Vec<f64> {
        let mut off: Vec<(f64, f64)> =
            self.clock_offsets.iter().copied().filter(|(t, o)| t.is_finite() && o.is_finite()).collect();
        off.sort_by(|a, b| a.0.total_cmp(&b.0));
        self.timestamps.iter().map(|&t| t + offset_at(&off, t)).collect()
    }
}

/// The offset at `t`: linear between measurements, constant outside them.
fn offset_at(off: &[(f64, f64)], t: f64) -> f64 {
    match off {
        [] => 0.0,
        [(_, o)] => *o,
        _ => {
            let k = off.partition_point(|(ct, _)| *ct <= t);
            if k == 0 {
                return off[0].1;
            }
            if k == off.len() {
                return off[k - 1].1;
            }
            let ((t0, o0), (t1, o1)) = (off[k - 1], off[k]);
            if t1 - t0 <= 0.0 {
                return o1;
            }
            o0 + (o1 - o0) * (t - t0) / (t1 - t0)
        }
    }
}

/// A whole XDF file.
#[derive(Debug, Clone, PartialEq)]
pub struct XdfFile {
    /// The FileHeader's XML.
    pub header_xml: String,
    /// The streams, in the order their headers came.
    pub streams: Vec<XdfStream>,
}

/// Reads an XDF file.
pub fn read_xdf_file(path: &Path) -> Result<XdfFile> {
    let name = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| FormatError::Io { file: name.clone(), source })?;
    read_xdf_bytes(&bytes, &name)
}

/// A cursor over the file's bytes that reports where it failed.
struct Cursor<'a> {
    b: &'a [u8],
    pos: usize,
    file: &'a str,
}

impl<'a> Cursor<'a> {
    fn err(&self, at: usize, reason: impl Into<String>) -> FormatError {
        FormatError::binary(self.file, at as u64, reason)
    }

    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8]> {
        let end = self.pos.checked_add(n).filter(|&e| e <= self.b.len());
        match end {
            Some(e) => {
                let s = &self.b[self.pos..e];
                self.pos = e;
                Ok(s)
            }
            None => Err(self.err(
                self.pos,
                format!("the file ends inside {what} ({n} bytes needed, {} left)", self.b.len() - self.pos),
            )),
        }
    }

    fn u8(&mut self, what: &str) -> Result<u8> {
        Ok(self.take(1, what)?[0])
    }

    fn fixed<const N: usize>(&mut self, what: &str) -> Result<[u8; N]> {
        let s = self.take(N, what)?;
        let mut a = [0u8; N];
        a.copy_from_slice(s);
        Ok(a)
    }

    fn u32(&mut self, what: &str) -> Result<u32> {
        Ok(u32::from_le_bytes(self.fixed::<4>(what)?))
    }

    fn f64(&mut self, what: &str) -> Result<f64> {
        Ok(f64::from_le_bytes(self.fixed::<8>(what)?))
    }

    /// XDF's variable-length integer: a byte saying 1, 4 or 8, then that many bytes.
    fn varlen(&mut self, what: &str) -> Result<u64> {
        let at = self.pos;
        match self.u8(what)? {
            1 => Ok(u64::from(self.u8(what)?)),
            4 => Ok(u64::from(self.u32(what)?)),
            8 => Ok(u64::from_le_bytes(self.fixed::<8>(what)?)),
            n => Err(self.err(at, format!("{what}: a length field of {n} bytes (XDF allows 1, 4 or 8)"))),
        }
    }
}

/// Reads XDF from memory; `file` names it in errors.
pub fn read_xdf_bytes(bytes: &[u8], file: &str) -> Result<XdfFile> {
    let mut c = Cursor { b: bytes, pos: 0, file };
    if c.take(4, "the magic code").ok() != Some(b"XDF:".as_slice()) {
        return Err(c.err(0, "not an XDF file (it does not start with \"XDF:\")"));
    }
    let mut header_xml = None;
    let mut streams: Vec<XdfStream> = Vec::new();
    while c.pos < bytes.len() {
        let chunk_at = c.pos;
        let len = c.varlen("a chunk length")?;
        let left = (bytes.len() - c.pos) as u64;
        if len < 2 || len > left {
            return Err(c.err(
                chunk_at,
                format!(
                    "a chunk of {len} bytes, but {left} bytes are left (and a chunk holds at least its 2-byte tag)"
                ),
            ));
        }
        let body = c.take(len as usize, "a chunk")?;
        let body_at = c.pos - body.len();
        let tag = u16::from_le_bytes([body[0], body[1]]);
        let mut k = Cursor { b: &bytes[..body_at + body.len()], pos: body_at + 2, file };
        match tag {
            1 => header_xml = Some(text(&k, &body[2..], body_at + 2)?),
            2 => {
                let id = k.u32("a stream id")?;
                let xml = text(&k, k.b.get(k.pos..).unwrap_or_default(), k.pos)?;
                if streams.iter().any(|s| s.id == id) {
                    return Err(k.err(chunk_at, format!("a second header for stream {id}")));
                }
                streams.push(stream_from_header(id, xml, file, chunk_at)?);
            }
            3 => {
                let id = k.u32("a stream id")?;
                let Some(s) = streams.iter_mut().find(|s| s.id == id) else {
                    return Err(k.err(chunk_at, format!("samples of stream {id}, whose header has not come")));
                };
                read_samples(&mut k, s)?;
            }
            4 => {
                let id = k.u32("a stream id")?;
                let t = k.f64("a clock offset's time")?;
                let o = k.f64("a clock offset's value")?;
                if let Some(s) = streams.iter_mut().find(|s| s.id == id) {
                    s.clock_offsets.push((t, o));
                }
            }
            6 => {
                let id = k.u32("a stream id")?;
                let xml = text(&k, k.b.get(k.pos..).unwrap_or_default(), k.pos)?;
                if let Some(s) = streams.iter_mut().find(|s| s.id == id) {
                    s.footer_xml = Some(xml);
                }
            }
            // Boundary chunks (5) help readers resynchronise in damaged
            // files; other tags are for future versions: both skipped.
            _ => {}
        }
    }
    let header_xml = header_xml.ok_or_else(|| FormatError::binary(file, 4, "no FileHeader chunk"))?;
    Ok(XdfFile { header_xml, streams })
}

fn text(c: &Cursor<'_>, b: &[u8], at: usize) -> Result<String> {
    String::from_utf8(b.to_vec()).map_err(|e| c.err(at + e.utf8_error().valid_up_to(), "XML that is not UTF-8"))
}

/// The first text of `info/<field>` in a header.
fn info_field(xml: &str, field: &str) -> Option<String> {
    use quick_xml::events::Event;
    let mut r = quick_xml::Reader::from_str(xml);
    let mut path: Vec<String> = Vec::new();
    loop {
        match r.read_event() {
            Ok(Event::Start(e)) => path.push(e.name().as_ref().to_string()),
            Ok(Event::End(_)) => {
                path.pop();
            }
            Ok(Event::Text(t)) if path.len() == 2 && path[0] == "info" && path[1] == field => {
                return Some(t.xml10_content().trim().to_string());
            }
            Ok(Event::Eof) | Err(_) => return None,
            _ => {}
        }
    }
}

fn stream_from_header(id: u32, xml: String, file: &str, at: usize) -> Result<XdfStream> {
    let bad = |reason: String| FormatError::binary(file, at as u64, format!("stream {id}'s header: {reason}"));
    let count: usize = info_field(&xml, "channel_count")
        .and_then(|s| s.parse().ok())
        .filter(|&n: &usize| n > 0 && n <= 1 << 16)
        .ok_or_else(|| bad("no channel_count between 1 and 65536".into()))?;
    let fmt = info_field(&xml, "channel_format").unwrap_or_default();
    let format = ChannelFormat::parse(&fmt).ok_or_else(|| bad(format!("channel_format {fmt:?} is none of XDF's")))?;
    let nominal_rate = info_field(&xml, "nominal_srate")
        .and_then(|s| s.parse::<f64>().ok())
        .filter(|r| r.is_finite() && *r >= 0.0)
        .unwrap_or(0.0);
    Ok(XdfStream {
        id,
        name: info_field(&xml, "name").unwrap_or_default(),
        kind: info_field(&xml, "type").unwrap_or_default(),
        channel_count: count,
        nominal_rate,
        format,
        channels: channels_of_xml(&xml),
        header_xml: xml,
        footer_xml: None,
        timestamps: Vec::new(),
        values: Vec::new(),
        strings: Vec::new(),
        clock_offsets: Vec::new(),
    })
}

fn read_samples(k: &mut Cursor<'_>, s: &mut XdfStream) -> Result<()> {
    let at = k.pos;
    let n = k.varlen("a sample count")?;
    let nc = s.channel_count;
    // Each sample takes at least its timestamp byte and, for numbers, its values.
    let min_each = 1 + nc * s.format.width().max(1);
    let left = (k.b.len() - k.pos) as u64;
    if n.saturating_mul(min_each as u64) > left {
        return Err(
            k.err(at, format!("{n} samples of stream {} cannot fit in the {left} bytes left of the chunk", s.id))
        );
    }
    let step = if s.nominal_rate > 0.0 { 1.0 / s.nominal_rate } else { 0.0 };
    for _ in 0..n {
        let ts_at = k.pos;
        let t = match k.u8("a timestamp length")? {
            8 => k.f64("a timestamp")?,
            0 => s.timestamps.last().map_or(0.0, |l| l + step),
            b => return Err(k.err(ts_at, format!("a timestamp of {b} bytes (XDF allows 0 or 8)"))),
        };
        s.timestamps.push(t);
        match s.format {
            ChannelFormat::String => {
                for _ in 0..nc {
                    let len = k.varlen("a string length")?;
                    let left = (k.b.len() - k.pos) as u64;
                    if len > left {
                        return Err(k.err(k.pos, format!("a string of {len} bytes, {left} left")));
                    }
                    let b = k.take(len as usize, "a string")?;
                    s.strings.push(String::from_utf8_lossy(b).into_owned());
                }
            }
            f => {
                let w = f.width();
                let b = k.take(nc * w, "a sample's values")?;
                s.values.extend(b.chunks_exact(w).map(|v| match f {
                    ChannelFormat::Float32 => f64::from(f32::from_le_bytes([v[0], v[1], v[2], v[3]])),
                    ChannelFormat::Double64 => f64::from_le_bytes([v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7]]),
                    ChannelFormat::Int32 => f64::from(i32::from_le_bytes([v[0], v[1], v[2], v[3]])),
                    ChannelFormat::Int16 => f64::from(i16::from_le_bytes([v[0], v[1]])),
                    ChannelFormat::Int8 => f64::from(v[0] as i8),
                    ChannelFormat::Int64 => i64::from_le_bytes([v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7]]) as f64,
                    ChannelFormat::String => f64::NAN,
                }));
            }
        }
    }
    Ok(())
}

/// Reads the channel list of a stream description's XML: LSL's and XDF's
/// stream headers use the same `desc/channels/channel/{label,unit,type}`.
pub fn channels_of_xml(xml: &str) -> Vec<ChannelMeta> {
    use quick_xml::events::Event;
    let mut reader = quick_xml::Reader::from_str(xml);
    let mut path: Vec<String> = Vec::new();
    let mut out = Vec::new();
    let in_channel = |p: &[String]| p.len() >= 3 && p[p.len() - 3..] == ["desc", "channels", "channel"];
    loop {
        match reader.read_event() {
            Ok(Event::Start(e)) => {
                path.push(e.name().as_ref().to_string());
                if in_channel(&path) {
                    out.push(ChannelMeta::default());
                }
            }
            Ok(Event::Empty(e)) => {
                path.push(e.name().as_ref().to_string());
                if in_channel(&path) {
                    out.push(ChannelMeta::default());
                }
                path.pop();
            }
            Ok(Event::End(_)) => {
                path.pop();
            }
            Ok(Event::Text(t)) => {
                let n = path.len();
                if n >= 4 && in_channel(&path[..n - 1]) {
                    let text = t.xml10_content().trim().to_string();
                    if let Some(ch) = out.last_mut() {
                        match path[n - 1].as_str() {
                            "label" => ch.label = text,
                            "unit" => ch.unit = text,
                            "type" => ch.kind = text,
                            _ => {}
                        }
                    }
                }
            }
            Ok(Event::Eof) | Err(_) => break,
            _ => {}
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chunk(tag: u16, content: &[u8]) -> Vec<u8> {
        let mut v = vec![4u8];
        v.extend(((content.len() + 2) as u32).to_le_bytes());
        v.extend(tag.to_le_bytes());
        v.extend(content);
        v
    }

    fn header(id: u32, xml: &str) -> Vec<u8> {
        let mut c = id.to_le_bytes().to_vec();
        c.extend(xml.as_bytes());
        chunk(2, &c)
    }

    #[test]
    fn a_small_file_reads_with_deduced_stamps_and_interpolated_offsets() {
        let mut f = b"XDF:".to_vec();
        f.extend(chunk(1, b"<?xml version=\"1.0\"?><info><version>1.0</version></info>"));
        f.extend(header(
            7,
            "<?xml version=\"1.0\"?><info><name>g</name><type>Glove</type><channel_count>2</channel_count>\
             <nominal_srate>10</nominal_srate><channel_format>int16</channel_format>\
             <desc><channels><channel><label>a</label></channel><channel><label>b</label></channel></channels></desc></info>",
        ));
        let mut s = 7u32.to_le_bytes().to_vec();
        s.extend([1u8, 3]);
        s.push(8);
        s.extend(5.0f64.to_le_bytes());
        s.extend(1i16.to_le_bytes());
        s.extend((-2i16).to_le_bytes());
        for v in [3i16, 5] {
            s.push(0);
            s.extend(v.to_le_bytes());
            s.extend(v.to_le_bytes());
        }
        f.extend(chunk(3, &s));
        for (t, o) in [(5.0f64, 0.0f64), (6.0, 1.0)] {
            let mut c = 7u32.to_le_bytes().to_vec();
            c.extend(t.to_le_bytes());
            c.extend(o.to_le_bytes());
            f.extend(chunk(4, &c));
        }
        f.extend(chunk(5, &[0u8; 16]));
        let x = read_xdf_bytes(&f, "t.xdf").unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(x.streams.len(), 1);
        let st = &x.streams[0];
        assert_eq!((st.name.as_str(), st.kind.as_str(), st.channel_count), ("g", "Glove", 2));
        assert_eq!(st.channels.iter().map(|c| c.label.as_str()).collect::<Vec<_>>(), ["a", "b"]);
        assert_eq!(st.values, [1.0, -2.0, 3.0, 3.0, 5.0, 5.0]);
        assert!((st.timestamps[2] - 5.2).abs() < 1e-12);
        let synced = st.synced_timestamps();
        assert!((synced[1] - (5.1 + 0.1)).abs() < 1e-9, "{synced:?}");
        // Damaged files fail with a place, never a panic.
        for cut in [3, 9, f.len() - 5] {
            assert!(read_xdf_bytes(&f[..cut], "t.xdf").is_err());
        }
    }

    #[test]
    fn hostile_counts_are_refused_before_any_allocation() {
        let mut f = b"XDF:".to_vec();
        f.extend(chunk(1, b"<info/>"));
        f.extend(header(1, "<info><channel_count>3</channel_count><channel_format>double64</channel_format></info>"));
        let mut s = 1u32.to_le_bytes().to_vec();
        s.push(8);
        s.extend(u64::MAX.to_le_bytes());
        f.extend(chunk(3, &s));
        let e = read_xdf_bytes(&f, "h.xdf").map(|_| ()).unwrap_err().to_string();
        assert!(e.contains("cannot fit"), "{e}");
        let e = read_xdf_bytes(b"XDX:", "n.xdf").map(|_| ()).unwrap_err().to_string();
        assert!(e.contains("not an XDF file"), "{e}");
    }
}
