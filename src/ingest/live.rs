//! Live capture over the Lab Streaming Layer, without any front end: publish
//! a demonstration as a glove driver would ([`publish`], [`replay`]), and
//! record a stream into a demonstration with online recognition
//! ([`ChannelMap`], [`record`], [`to_demonstration`]).
//!
//! Recording keeps exactly the samples that arrived, in the profile's channel
//! order, with their LSL timestamps put on this machine's clock (liblsl's
//! time correction, measured again every second) and made relative to the
//! first sample. What can go wrong is reported as it happens and never loses
//! what was recorded: a step longer than 3 nominal periods is a gap; a step
//! backwards, a changed clock offset or liblsl's clock-reset flag is a clock
//! jump (a backward step is re-based one period after the previous sample, so
//! time keeps rising); a stream that stops ends the recording with what came.

use std::sync::atomic::{AtomicBool, Ordering};

use rand::seq::SliceRandom;
use rand::Rng;
use thiserror::Error;

use super::lsl::{channels_of_xml, ChannelMeta, Inlet, Lsl, LslError, Outlet, StreamInfo};
use crate::data::timing::{median_period, GAP_FACTOR};
use crate::data::{Demonstration, DeviceProfile, Hypothesis, RawFrames, Session, UserRecord};
use crate::model::{ClassRole, Segment};
use crate::pipeline::online::OnlineRecognizer;

/// The LSL content type grasplab's outlets declare (and `record` looks for by default).
pub const STREAM_TYPE: &str = "Glove";

/// A change of liblsl's clock offset larger than this is reported as a clock jump.
pub const OFFSET_JUMP_S: f64 = 0.05;

/// What live capture can refuse.
#[derive(Debug, Error)]
pub enum LiveError {
    /// LSL failed.
    #[error(transparent)]
    Lsl(#[from] LslError),
    /// The stream's channels do not fit the session's device profile.
    #[error("{0}")]
    Channels(String),
    /// A label set that the session cannot use.
    #[error("{0}")]
    Labels(String),
}

/// Where each of the profile's channels is in the stream's samples.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelMap {
    /// Per profile channel, its index in a stream sample.
    pub index: Vec<usize>,
    /// How the map was made (by label, or by order without labels).
    pub note: String,
}

impl ChannelMap {
    /// Maps a stream's channels onto a profile: by label when the stream's
    /// description labels its channels, else in order. The stream must have
    /// the profile's channel count.
    pub fn new(profile: &DeviceProfile, stream: &str, count: usize, meta: &[ChannelMeta]) -> Result<Self, LiveError> {
        let want = profile.channel_count();
        if count != want {
            return Err(LiveError::Channels(format!(
                "stream {stream:?} has {count} channels, but the session's device profile {:?} has {want} ({}); \
                 use a session whose profile fits this device (import csv --new-session with its mapping makes one)",
                profile.name,
                profile_channel_list(profile)
            )));
        }
        let labelled = meta.len() == count && meta.iter().all(|m| !m.label.is_empty());
        if !labelled {
            return Ok(Self {
                index: (0..want).collect(),
                note: format!("stream {stream:?} does not label its channels: taken in the profile's order"),
            });
        }
        let mut index = Vec::with_capacity(want);
        let mut missing = Vec::new();
        for ch in &profile.channels {
            match meta.iter().position(|m| m.label == ch.name) {
                Some(i) => index.push(i),
                None => missing.push(ch.name.as_str()),
            }
        }
        if !missing.is_empty() {
            let unknown: Vec<&str> = meta
                .iter()
                .map(|m| m.label.as_str())
                .filter(|l| !profile.channels.iter().any(|c| c.name == *l))
                .collect();
            return Err(LiveError::Channels(format!(
                "stream {stream:?} labels its channels, but not as the profile {:?} names them: missing {}; \
                 the stream has {}",
                profile.name,
                missing.join(", "),
                if unknown.is_empty() { "no other".to_string() } else { unknown.join(", ") }
            )));
        }
        let reordered = index.iter().enumerate().any(|(a, &b)| a != b);
        Ok(Self {
            note: format!(
                "stream {stream:?}: {want} channels matched to the profile {:?} by label{}",
                profile.name,
                if reordered { " (in another order)" } else { "" }
            ),
            index,
        })
    }
}

fn profile_channel_list(profile: &DeviceProfile) -> String {
    let names: Vec<&str> = profile.channels.iter().map(|c| c.name.as_str()).collect();
    if names.len() > 6 {
        format!("{}, ... {}", names[..4].join(", "), names[names.len() - 1])
    } else {
        names.join(", ")
    }
}

/// A stream description for a glove of `profile`: its channels' labels,
/// units (of the raw readings: that is what streams) and kinds in
/// `desc/channels`, as LSL's meta-data conventions and glove drivers have them.
pub fn publish(
    lsl: &Lsl,
    profile: &DeviceProfile,
    name: &str,
    rate: f64,
    source_id: &str,
) -> Result<StreamInfo, LiveError> {
    let info = lsl.stream_info(name, STREAM_TYPE, profile.channel_count(), rate, source_id)?;
    {
        let desc = info.desc();
        let chans = desc.append_child("channels")?;
        for c in &profile.channels {
            let ch = chans.append_child("channel")?;
            ch.append_value("label", &c.name)?;
            ch.append_value("unit", &serde_name(&c.raw_unit))?;
            ch.append_value("type", &serde_name(&c.kind))?;
            ch.append_value("calibrated_unit", &serde_name(&c.unit))?;
        }
        let acq = desc.append_child("acquisition")?;
        acq.append_value("manufacturer", "grasplab")?;
        acq.append_value("model", &profile.name)?;
        desc.append_value("grasplab_profile", &profile.name)?;
    }
    Ok(info)
}

/// The name serde gives a unit or kind (`deg`, `joint_flexion`).
fn serde_name<T: serde::Serialize>(v: &T) -> String {
    match serde_json::to_value(v) {
        Ok(serde_json::Value::String(s)) => s,
        _ => String::new(),
    }
}

/// Plays a demonstration into an outlet at `speed` times its recorded pace
/// (stamps on the LSL clock, compressed by the same factor), again and again
/// with `looped`, until done or `stop` is set. Returns the samples pushed.
pub fn replay(
    lsl: &Lsl,
    outlet: &Outlet,
    demo: &Demonstration,
    speed: f64,
    looped: bool,
    stop: &AtomicBool,
) -> Result<u64, LiveError> {
    let ts = &demo.timestamps;
    let Some(&t0) = ts.first() else { return Ok(0) };
    let period = median_period(ts).unwrap_or(0.01);
    let pass_s = ts.last().map_or(0.0, |l| l - t0) + period;
    let start = lsl.local_clock();
    let mut pushed = 0u64;
    let mut pass = 0u64;
    loop {
        for (t, frame) in ts.iter().zip(demo.raw.frames()) {
            if stop.load(Ordering::Relaxed) {
                return Ok(pushed);
            }
            let at = start + ((pass as f64) * pass_s + (t - t0)) / speed;
            let ahead = at - lsl.local_clock();
            // Sleeping for less than a millisecond costs more than it waits:
            // such samples go out in a small burst with their own stamps.
            if ahead > 0.001 {
                std::thread::sleep(std::time::Duration::from_secs_f64(ahead));
            }
            outlet.push(frame, at)?;
            pushed += 1;
        }
        pass += 1;
        if !looped {
            return Ok(pushed);
        }
    }
}

/// A recording being made.
#[derive(Debug, Clone, Default)]
pub struct Capture {
    /// Seconds since the first sample, one per sample, non-decreasing.
    pub timestamps: Vec<f64>,
    /// The samples in the profile's channel order, frame-major.
    pub data: Vec<f64>,
    /// Per sample, its stamp on this machine's LSL clock (for latencies).
    pub lsl_times: Vec<f64>,
    /// The gaps seen (as events said).
    pub gaps: usize,
    /// The clock jumps seen.
    pub clock_jumps: usize,
    /// Why the recording ended.
    pub end: EndReason,
    /// The online hypothesis (when recognition ran to the end).
    pub segments: Vec<Segment>,
    /// Latency of each final segment (seconds from its last sample's stamp
    /// to its decision), in the order they came.
    pub latencies: Vec<f64>,
    /// Why recognition stopped early, if it did.
    pub recognition_error: Option<String>,
    /// How many of the last segments were decided only when the recording
    /// ended (their latency is the time to the end, not the decoder's).
    pub decided_at_end: usize,
}

/// Why a recording ended.
#[derive(Debug, Clone, Default, PartialEq)]
pub enum EndReason {
    /// The asked duration was reached.
    #[default]
    Duration,
    /// Stopped from outside (Ctrl+C, the app's Stop).
    Stopped,
    /// The outlet closed or the connection broke.
    Lost,
    /// No sample came for this many seconds.
    Idle(f64),
}

/// What happens while recording, for a front end to show.
#[derive(Debug, Clone, PartialEq)]
pub enum LiveEvent {
    /// A step longer than 3 nominal periods.
    Gap {
        /// Recording time of the sample after it.
        at_s: f64,
        /// Time missing (the step less one period).
        missing_s: f64,
    },
    /// The sender's clock (or liblsl's offset to it) jumped.
    ClockJump {
        /// Recording time where it happened.
        at_s: f64,
        /// By how much (negative: backwards).
        by_s: f64,
        /// What showed it.
        what: String,
    },
    /// A segment became final.
    Segment {
        /// The segment (frames of the recording).
        segment: Segment,
        /// Its start and end in recording seconds.
        start_s: f64,
        /// End, in recording seconds (the start of the next frame when known).
        end_s: f64,
        /// Seconds from its last sample's stamp to now.
        latency_s: f64,
    },
    /// Recognition failed and stopped; recording goes on.
    RecognitionStopped(String),
    /// A chunk's samples, as recorded (for a front end that draws them live).
    Samples {
        /// Their recording times (seconds since the first sample).
        timestamps: Vec<f64>,
        /// Their values in the profile's channel order, frame-major.
        data: Vec<f64>,
    },
    /// Samples arrived (after each chunk): the frame count and recording time.
    Progress {
        /// Frames so far.
        frames: usize,
        /// Recording time of the last.
        at_s: f64,
    },
}

/// How long to record and when to give up on a silent stream.
#[derive(Debug, Clone)]
pub struct RecordConfig {
    /// Stop after this much recording time (seconds); `None`: until stopped or the stream ends.
    pub seconds: Option<f64>,
    /// Stop when no sample comes for this long (seconds).
    pub idle_timeout_s: f64,
    /// The stream's nominal period (seconds), for gaps.
    pub period: f64,
}

/// Records from an open inlet until the duration, a stop, a lost stream or
/// silence, recognising online with `recognizer` when given. Every sample
/// that arrived is in the returned capture, whatever ended it.
pub fn record(
    lsl: &Lsl,
    inlet: &Inlet,
    map: &ChannelMap,
    mut recognizer: Option<OnlineRecognizer<'_>>,
    cfg: &RecordConfig,
    stop: &AtomicBool,
    on_event: &mut dyn FnMut(&LiveEvent),
) -> Result<Capture, LiveError> {
    let nc = inlet.channels();
    let mut cap = Capture::default();
    let mut offset = inlet.time_correction(5.0)?;
    let mut offset_checked = lsl.local_clock();
    let mut first: Option<f64> = None;
    // Added to stamps after a backward jump, so time keeps rising.
    let mut shift = 0.0;
    let (mut data, mut stamps) = (Vec::new(), Vec::new());
    let mut last_sample_at = lsl.local_clock();
    let mut frame = vec![0.0; map.index.len()];
    let mut ready: Vec<Segment> = Vec::new();
    loop {
        if stop.load(Ordering::Relaxed) {
            cap.end = EndReason::Stopped;
            break;
        }
        // liblsl waits up to the timeout to fill the buffer: a short one
        // keeps the decisions (and the latency figures) within 10 ms of
        // the samples' arrival.
        let n = match inlet.pull(&mut data, &mut stamps, 512, 0.01) {
            Ok(n) => n,
            Err(LslError::Lost) => {
                cap.end = EndReason::Lost;
                break;
            }
            Err(e) => return Err(e.into()),
        };
        let now = lsl.local_clock();
        if now - offset_checked > 1.0 {
            offset_checked = now;
            if let Ok(o) = inlet.time_correction(0.5) {
                if (o - offset).abs() > OFFSET_JUMP_S {
                    on_event(&LiveEvent::ClockJump {
                        at_s: cap.timestamps.last().copied().unwrap_or(0.0),
                        by_s: o - offset,
                        what: "the clock offset to the sender changed".into(),
                    });
                    cap.clock_jumps += 1;
                }
                offset = o;
            }
            if inlet.was_clock_reset() {
                on_event(&LiveEvent::ClockJump {
                    at_s: cap.timestamps.last().copied().unwrap_or(0.0),
                    by_s: 0.0,
                    what: "liblsl reports the sender's clock was reset".into(),
                });
                cap.clock_jumps += 1;
            }
        }
        if n == 0 {
            if now - last_sample_at > cfg.idle_timeout_s {
                cap.end = EndReason::Idle(cfg.idle_timeout_s);
                break;
            }
            continue;
        }
        last_sample_at = now;
        let mut done = false;
        let chunk_from = cap.timestamps.len();
        for (k, &stamp) in stamps.iter().enumerate() {
            let corrected = stamp + offset;
            let t0 = *first.get_or_insert(corrected);
            let mut t = corrected - t0 + shift;
            if let Some(&last) = cap.timestamps.last() {
                let step = t - last;
                if step < 0.0 {
                    let rebased = last + cfg.period;
                    on_event(&LiveEvent::ClockJump {
                        at_s: rebased,
                        by_s: step,
                        what: "a sample's stamp is earlier than the one before".into(),
                    });
                    cap.clock_jumps += 1;
                    shift += rebased - t;
                    t = rebased;
                } else if step > GAP_FACTOR * cfg.period {
                    on_event(&LiveEvent::Gap { at_s: t, missing_s: step - cfg.period });
                    cap.gaps += 1;
                }
            }
            if let Some(s) = cfg.seconds {
                if t > s + 1e-9 {
                    done = true;
                    break;
                }
            }
            let sample = &data[k * nc..(k + 1) * nc];
            for (f, &i) in frame.iter_mut().zip(&map.index) {
                *f = sample[i];
            }
            cap.timestamps.push(t);
            cap.lsl_times.push(corrected);
            cap.data.extend_from_slice(&frame);
            if let Some(r) = recognizer.as_mut() {
                match r.push(t, &frame) {
                    Ok(segs) => ready.extend(segs),
                    Err(e) => {
                        let msg = format!("{e:#}");
                        on_event(&LiveEvent::RecognitionStopped(msg.clone()));
                        cap.recognition_error = Some(msg);
                        recognizer = None;
                    }
                }
            }
        }
        // Segments are announced once per chunk, after its samples: the
        // decision time is when the front end can show it.
        let now = lsl.local_clock();
        if cap.timestamps.len() > chunk_from {
            on_event(&LiveEvent::Samples {
                timestamps: cap.timestamps[chunk_from..].to_vec(),
                data: cap.data[chunk_from * frame.len()..].to_vec(),
            });
        }
        for s in ready.drain(..) {
            announce(&mut cap, s, now, cfg.period, on_event);
        }
        on_event(&LiveEvent::Progress {
            frames: cap.timestamps.len(),
            at_s: cap.timestamps.last().copied().unwrap_or(0.0),
        });
        if done {
            cap.end = EndReason::Duration;
            break;
        }
    }
    if let Some(r) = recognizer {
        if cap.timestamps.is_empty() {
            return Ok(cap);
        }
        match r.finish() {
            Ok(segs) => {
                let now = lsl.local_clock();
                cap.decided_at_end = segs.len();
                for s in segs {
                    announce(&mut cap, s, now, cfg.period, on_event);
                }
            }
            Err(e) => {
                let msg = format!("{e:#}");
                on_event(&LiveEvent::RecognitionStopped(msg.clone()));
                cap.recognition_error = Some(msg);
            }
        }
    }
    Ok(cap)
}

fn announce(cap: &mut Capture, s: Segment, now: f64, period: f64, on_event: &mut dyn FnMut(&LiveEvent)) {
    let ts = &cap.timestamps;
    let start_s = ts.get(s.start).copied().unwrap_or(0.0);
    let end_s = ts.get(s.end + 1).copied().unwrap_or_else(|| ts.get(s.end).map_or(0.0, |t| t + period));
    let latency_s = cap.lsl_times.get(s.end).map_or(0.0, |t| now - t);
    cap.latencies.push(latency_s);
    on_event(&LiveEvent::Segment { segment: s.clone(), start_s, end_s, latency_s });
    cap.segments.push(s);
}

/// The capture as a demonstration of `user` performing `grasps` (each
/// followed by the session's release class, when it has one). With
/// `model_set` (the set that recognised online), the online hypothesis is
/// kept as the demonstration's, when recognition ran to the end.
pub fn to_demonstration(
    session: &Session,
    cap: &Capture,
    id: &str,
    user: &str,
    grasps: &[String],
    model_set: Option<&str>,
) -> Demonstration {
    let release = session.inventory.classes.iter().find(|c| c.role == ClassRole::Release).map(|c| c.name.clone());
    let transcription =
        grasps.iter().flat_map(|g| std::iter::once(g.clone()).chain(release.clone())).collect::<Vec<String>>();
    Demonstration {
        id: id.to_string(),
        user: user.to_string(),
        timestamps: cap.timestamps.clone(),
        raw: RawFrames { channels: session.profile.channel_count(), data: cap.data.clone() },
        profile: session.profile.name.clone(),
        transcription,
        reference: None,
        truth: None,
        hypothesis: match model_set {
            Some(name) if cap.recognition_error.is_none() && !cap.segments.is_empty() => {
                Some(Hypothesis { model_set: name.to_string(), segments: cap.segments.clone() })
            }
            _ => None,
        },
    }
}

/// The user to add with a live recording: none when the session knows
/// `user`, else a new one described as recorded live.
pub fn new_users(session: &Session, user: &str) -> Vec<UserRecord> {
    if session.user(user).is_some() {
        return Vec::new();
    }
    vec![UserRecord {
        id: user.to_string(),
        description: "recorded live".into(),
        calibration: None,
        calibration_poses: None,
        hand_scale: None,
    }]
}

/// A new demonstration id for `user`'s live recordings: `USER_live_N`
/// with the first free N (characters unsafe in file names become `_`).
pub fn new_id(session: &Session, user: &str) -> String {
    let safe: String =
        user.chars().map(|c| if c.is_ascii_alphanumeric() || "_-.".contains(c) { c } else { '_' }).collect();
    (1..)
        .map(|n| format!("{safe}_live_{n}"))
        .find(|id| session.demonstration(id).is_none())
        .unwrap_or_else(|| format!("{safe}_live"))
}

/// The grasps to prompt: `given` (checked to be grasp classes of the
/// session), or `k` drawn balanced as the thesis's label sets are (5.1): the
/// classes this user has recorded least, ties broken at random, none twice.
/// `classes` limits the draw (e.g. to the model set's trained grasps).
pub fn label_set<R: Rng>(
    session: &Session,
    user: &str,
    given: &[String],
    classes: &[String],
    k: usize,
    rng: &mut R,
) -> Result<Vec<String>, LiveError> {
    let inv = &session.inventory;
    let grasps: Vec<String> = if classes.is_empty() {
        inv.classes.iter().filter(|c| c.role == ClassRole::Grasp).map(|c| c.name.clone()).collect()
    } else {
        classes.to_vec()
    };
    if !given.is_empty() {
        for g in given {
            if inv.role_of(g) != Some(ClassRole::Grasp) {
                return Err(LiveError::Labels(format!(
                    "{g:?} is not a grasp class of the session (its grasps: {})",
                    grasps.join(", ")
                )));
            }
        }
        return Ok(given.to_vec());
    }
    if grasps.is_empty() {
        return Err(LiveError::Labels("the session has no grasp classes to prompt".into()));
    }
    let mut counted: Vec<(usize, String)> = grasps
        .iter()
        .map(|g| {
            let n = session
                .demonstrations
                .iter()
                .filter(|d| d.user == user)
                .flat_map(|d| d.transcription.iter())
                .filter(|l| *l == g)
                .count();
            (n, g.clone())
        })
        .collect();
    counted.shuffle(rng);
    counted.sort_by_key(|(n, _)| *n);
    let mut set: Vec<String> = counted.into_iter().take(k.max(1)).map(|(_, g)| g).collect();
    set.shuffle(rng);
    Ok(set)
}

/// The stream's channel list from an inlet's full description.
pub fn stream_channels(info: &StreamInfo) -> Vec<ChannelMeta> {
    channels_of_xml(&info.xml())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn meta(labels: &[&str]) -> Vec<ChannelMeta> {
        labels.iter().map(|l| ChannelMeta { label: l.to_string(), ..ChannelMeta::default() }).collect()
    }

    #[test]
    fn channels_map_by_label_in_any_order_and_a_wrong_count_is_refused() {
        let p = DeviceProfile::cyberglove18_tactile16();
        let names: Vec<&str> = p.channels.iter().map(|c| c.name.as_str()).collect();
        let same = ChannelMap::new(&p, "s", names.len(), &meta(&names)).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(same.index, (0..names.len()).collect::<Vec<_>>());
        let mut rev = names.clone();
        rev.reverse();
        let m = ChannelMap::new(&p, "s", rev.len(), &meta(&rev)).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(m.index[0], names.len() - 1);
        let e = ChannelMap::new(&p, "s", 20, &[]).map(|_| ()).unwrap_err().to_string();
        assert!(e.contains("20 channels") && e.contains("34"), "{e}");
        let mut wrong = names.clone();
        wrong[3] = "elbow";
        let e = ChannelMap::new(&p, "s", wrong.len(), &meta(&wrong)).map(|_| ()).unwrap_err().to_string();
        assert!(e.contains("missing") && e.contains("elbow"), "{e}");
        let unlabelled = ChannelMap::new(&p, "s", names.len(), &[]).unwrap_or_else(|e| panic!("{e}"));
        assert!(unlabelled.note.contains("order"));
    }
}
