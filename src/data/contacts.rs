//! Reference segments from the tactile channels (project issues 5.5 and 17.2):
//! a recording imported without time-aligned labels gets grasp boundaries
//! from its contacts, the way the thesis found the tactile sensors mark the
//! start and end of grasps sharply (4.3.3). It works on any pressure sensor:
//! pad arrays that read a small offset at rest (the thesis's PPS pads),
//! fingertip sensors pressed by the glove itself (10-30 % of the range at
//! rest) and sensors that read high without contact.
//!
//! # Pads and their readings
//! The pads are the profile's tactile channels the sensor mask leaves in. A
//! reading is normalised by the channel's `raw_range`, which is `[reading with
//! no contact, reading at full pressure]`: `x = (raw - r0) / (r1 - r0)`, so 0
//! is no contact and 1 full pressure for every sensor, including inverted
//! ones such as `[999, 0]` (the same map the nominal calibration uses, but not
//! clamped, so noise below the rest level is measured, not cut off).
//!
//! # Baseline and noise per pad
//! Each pad gets a rest level `b` and a noise `σ` (normalised units):
//! - from a rest recording when one is given ([`ContactDetector::with_rest`]):
//!   the median of the rest frames and their standard deviation;
//! - else from the recording's quiet part: the recording is cut into windows
//!   of 200 ms (at least 5 frames); each window has a median and a standard
//!   deviation; `b` is the median of the medians of the lowest 20 % of the
//!   windows (ranked by median) and `σ` the median of their deviations.
//!   Why: a grasp can fill most of a recording (reach and hold until the
//!   recording stops), so the overall median is no rest level; but as long as
//!   a tenth of the windows is at rest, more than half of the lowest fifth
//!   is, and their median is a rest window's. A low percentile of single
//!   frames would sit about 1.6 σ below the rest level and follow single
//!   spikes; window medians do neither, and deviations inside quiet windows
//!   measure the sensor's noise, not the slower changes of the recording.
//!
//! `σ` is at least 0.05 % of the range (a quantised sensor can read one
//! constant value at rest).
//!
//! # Pads that cannot be used
//! A pad whose readings are all equal (a dead or stuck sensor), whose rest
//! level is within 5 % of full pressure (it cannot show a contact), or that
//! is erratic (at least 3 bursts above its on threshold shorter than
//! `min_contact_ms`, and more of them than longer ones: a cable fault firing,
//! thesis 5.1), is left out and reported. Pads that never leave their noise in a recording are
//! simply inactive there (a grasp need not touch every pad);
//! [`survey_pads`] finds the pads that are dead or inactive in every one of a
//! set of recordings.
//!
//! # Thresholds, relative to each pad
//! With `s = 1 - b` the pad's span above its rest level:
//! `on = b + max(on_noise · σ, on · s)` and `off = b + max(off_noise · σ,
//! off · s)`, with `off < on` (hysteresis). A pad's activation is
//! `a = (x - b) / (on - b)`: 1 at its on threshold, `α = (off - b) / (on - b)`
//! at its off threshold.
//!
//! # The multi-pad rule
//! A contact starts at a frame where one pad reaches its on threshold, or
//! where at least two pads are above their off thresholds and their
//! activations sum to `sum_on` or more (a light grip spread over several pads
//! that each stay under their own threshold). It lasts while any pad stays
//! above its off threshold. Its first frame is taken back over the frames
//! just before the start that were already above an off threshold (the rise
//! of the pressure, at most 150 ms). Its last frame is the last at or above
//! `end_fraction` of the contact's median strength (the strongest activation
//! of a frame), so the grasp ends where the pads start to unload, not where
//! they have finished; with `end_fraction` 0 it is the last frame above off.
//!
//! Contacts less than `min_gap_ms` apart are merged (a grip loosened during
//! manipulation), then contacts shorter than `min_contact_ms` are dropped (a
//! brush against the object). Durations are recorded time (timestamps), so
//! gaps in the stream count as the time they last.
//!
//! # Matching contacts to grasps
//! The grasps are the transcription's labels whose role is grasp, in order;
//! a grasp followed in the transcription by a label with the release role
//! gets a release segment. When there are more contacts than grasps, in this
//! order, while there are still too many:
//! 1. the weakest contact is dropped while its strength (the sum over its
//!    frames of the strongest activation, times the frame period) is below
//!    `weak_fraction` of the median strength of the contacts (a bump, not a
//!    grasp);
//! 2. the two contacts with the shortest gap are merged while that gap is at
//!    most `merge_gap_ms` (a regrip: between two objects the hand releases,
//!    moves and reaches, which takes longer);
//! 3. the weakest contact is dropped (the N strongest are kept: merging
//!    across a long gap would join two grasps and shift every later label).
//!
//! When there are fewer, no segments are made ([`ContactError::Mismatch`]):
//! a wrong guess would train and score against wrong boundaries. The report
//! then names the grasps most likely without contact, by an order-keeping
//! assignment of the contacts to grasps spread evenly over the recording.
//!
//! # Labelling rule
//! The k-th contact becomes a segment of the k-th grasp. Right after it, when
//! the transcription has a release after that grasp, comes a release segment
//! of `release_ms` (shortened to end before the next contact or the
//! recording). The gaps are labelled so: between a release (or, without one,
//! a grasp) and the next contact `GARBAGE` (the hand moves to the next
//! object); before the first contact `SIL`, except its last `approach_ms`,
//! `GARBAGE` (the reach); after the last grasp or release `GARBAGE` for
//! `approach_ms` (the hand returning), then `SIL`. With `approach_ms` 0 the
//! ends are `SIL` only. A task without release (reach and hold until the
//! recording stops) may have its last contact last to the end.
//!
//! Every call returns a [`ContactReport`] beside the segments: pads used,
//! their baselines and thresholds, the dead pads, contacts found against
//! grasps expected, what matching did, and why nothing was labelled.
//!
//! # Measured
//! On the simulator's thesis-size corpus (seed 1, 224 demonstrations of 3
//! grasps, 10 ms frames, its mask of 8 degraded pads;
//! `cargo test --locked --test contacts_gloves thesis -- --nocapture`): 150
//! demonstrations get labels, every one whose grasps all touch an unmasked pad
//! (the other 74 have a PoH or Add grasp with no contact; the report names
//! that grasp rightly in all 74). Grasp starts are at the truth's frame (max
//! 0 frames off); ends fall a median 4 frames (p95 5, max 6) after the
//! truth's, where the pads are half unloaded. The detector before issue 17
//! (absolute thresholds on TacMax) labelled the same 150 with starts up to 4
//! frames off and ends a median 7 frames (p95 9, max 10) late.

use serde::{Deserialize, Serialize};

use super::{DeviceProfile, RawFrames, SensorMask};
use crate::model::{ClassInventory, ClassRole, Segment};

/// Length of the windows the baseline is estimated over (seconds).
const BASELINE_WINDOW_S: f64 = 0.2;
/// Fewest frames in a baseline window.
const BASELINE_WINDOW_MIN_FRAMES: usize = 5;
/// The fraction of windows (lowest medians first) taken as the quiet part.
const QUIET_FRACTION: f64 = 0.2;
/// The smallest noise a pad is credited with (fraction of its range).
const NOISE_FLOOR: f64 = 0.0005;
/// A pad resting closer than this to full pressure cannot show a contact.
const MIN_SPAN: f64 = 0.05;
/// How far a contact's first frame may be taken back before its on crossing (seconds).
const BACKTRACK_S: f64 = 0.15;
/// A pad with at least this many bursts shorter than `min_contact_ms`, and
/// more of them than longer ones, is erratic.
const ERRATIC_BURSTS: usize = 3;

/// A pad's bursts (runs above its off threshold that reach its on
/// threshold): how many are shorter than `min_len` seconds, how many not.
fn bursts(pad: &PadTrace, timestamps: &[f64], period: f64, min_len: f64) -> (usize, usize) {
    let (alpha, mut short, mut long) = (pad.thresholds.alpha(), 0, 0);
    let mut run: Option<(usize, bool)> = None; // (first frame, reached on)
    let n = pad.values.len().min(timestamps.len());
    for t in 0..=n {
        let a = if t < n { pad.thresholds.activation(pad.values[t]) } else { f64::NEG_INFINITY };
        match (&mut run, a >= alpha) {
            (None, true) => run = Some((t, a >= 1.0)),
            (Some((_, on)), true) => *on |= a >= 1.0,
            (Some((s, on)), false) => {
                if *on {
                    if timestamps[t - 1] - timestamps[*s] + period < min_len - eps(period) {
                        short += 1;
                    } else {
                        long += 1;
                    }
                }
                run = None;
            }
            (None, false) => {}
        }
    }
    (short, long)
}

/// The contact detector's settings. Thresholds are fractions of each pad's
/// span above its own baseline, or multiples of its noise; durations are in
/// milliseconds of recorded time. Every field has a default, so older mapping
/// files (with `on`, `off` and the four durations) still load.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ContactParams {
    /// A pad is on at `baseline + on · (1 - baseline)` (or `on_noise` σ above its baseline, if higher).
    pub on: f64,
    /// A pad is off below `baseline + off · (1 - baseline)` (or `off_noise` σ, if higher).
    pub off: f64,
    /// The on threshold is at least this many noise deviations above the baseline.
    pub on_noise: f64,
    /// The off threshold is at least this many noise deviations above the baseline.
    pub off_noise: f64,
    /// Multi-pad rule: pads above their off thresholds whose activations
    /// (1 = at the pad's on threshold) sum to this start a contact.
    pub sum_on: f64,
    /// A contact ends at its last frame at or above this fraction of its median strength (0: at off).
    pub end_fraction: f64,
    /// Shorter contacts are dropped.
    pub min_contact_ms: f64,
    /// Contacts closer than this are merged.
    pub min_gap_ms: f64,
    /// With more contacts than grasps: gaps up to this long are merged before strong contacts are dropped.
    pub merge_gap_ms: f64,
    /// With more contacts than grasps: contacts weaker than this fraction of the median are dropped first.
    pub weak_fraction: f64,
    /// The length of the release segment after each contact.
    pub release_ms: f64,
    /// The GARBAGE before the first contact and after the last release.
    pub approach_ms: f64,
}

impl Default for ContactParams {
    /// Defaults for any pressure sensor: on at 5 % of the pad's span above its
    /// rest level (a light grip loads the thesis's pads by 10 % or more, a
    /// fingertip sensor more), off at 3 %, and never closer to the rest level
    /// than 6 σ / 3 σ of the pad's noise (6 σ: about one false start in 10⁹
    /// frames of Gaussian noise). A release takes about 0.3 s.
    fn default() -> Self {
        Self {
            on: 0.05,
            off: 0.03,
            on_noise: 6.0,
            off_noise: 3.0,
            sum_on: 1.5,
            end_fraction: 0.5,
            min_contact_ms: 150.0,
            min_gap_ms: 100.0,
            merge_gap_ms: 500.0,
            weak_fraction: 0.1,
            release_ms: 300.0,
            approach_ms: 400.0,
        }
    }
}

impl ContactParams {
    /// Checks the thresholds are ordered and the durations sensible.
    pub fn check(&self) -> Result<(), String> {
        if !(self.on.is_finite() && self.off.is_finite() && 0.0 <= self.off && self.off < self.on && self.on <= 1.0) {
            return Err(format!(
                "contact thresholds must satisfy 0 <= off < on <= 1 (fractions of each pad's span above its baseline), got on {} off {}",
                self.on, self.off
            ));
        }
        if !(self.on_noise.is_finite()
            && self.off_noise.is_finite()
            && 0.0 <= self.off_noise
            && self.off_noise < self.on_noise)
        {
            return Err(format!(
                "contact noise multiples must satisfy 0 <= off_noise < on_noise, got on_noise {} off_noise {}",
                self.on_noise, self.off_noise
            ));
        }
        if !(self.sum_on.is_finite() && self.sum_on >= 1.0) {
            return Err(format!(
                "contact setting sum_on must be at least 1 (one pad's on threshold), got {}",
                self.sum_on
            ));
        }
        for (name, v) in [("end_fraction", self.end_fraction), ("weak_fraction", self.weak_fraction)] {
            if !(v.is_finite() && (0.0..1.0).contains(&v)) {
                return Err(format!("contact setting {name} must be at least 0 and below 1, got {v}"));
            }
        }
        for (name, v) in [
            ("min_contact_ms", self.min_contact_ms),
            ("min_gap_ms", self.min_gap_ms),
            ("merge_gap_ms", self.merge_gap_ms),
            ("release_ms", self.release_ms),
            ("approach_ms", self.approach_ms),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("contact setting {name} must be a non-negative number of milliseconds, got {v}"));
            }
        }
        Ok(())
    }
}

/// Why a demonstration gets no reference segments from its contacts.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ContactError {
    /// The profile has no pad, or every pad is masked.
    #[error("no unmasked tactile pad to detect contacts with")]
    NoPads,
    /// Every unmasked pad is dead or saturated.
    #[error("no usable tactile pad: {0}")]
    NoUsablePads(String),
    /// The transcription names no grasp.
    #[error("the transcription has no grasp to label contacts with")]
    NoGrasps,
    /// The recording has fewer than two frames or no positive time step.
    #[error("the recording is too short to detect contacts in")]
    TooShort,
    /// The timestamps do not match the frames.
    #[error("the recording has {frames} frames but {timestamps} timestamps")]
    TimestampCount {
        /// Frames of readings.
        frames: usize,
        /// Timestamps.
        timestamps: usize,
    },
    /// Fewer contacts than grasps.
    #[error("found {found} contacts but the transcription has {expected} grasps ({grasps}); most likely without contact: {missing}")]
    Mismatch {
        /// Contacts detected.
        found: usize,
        /// Grasps in the transcription.
        expected: usize,
        /// The grasps, space separated.
        grasps: String,
        /// The grasps most likely without a contact ("2 PoH", comma separated).
        missing: String,
    },
    /// A contact lasts to the end of the recording, leaving no frame for its release.
    #[error("the contact of grasp {0} lasts to the end of the recording: no frame is left for its release")]
    NoRelease(String),
    /// The settings do not pass [`ContactParams::check`].
    #[error("contact detector settings: {0}")]
    Settings(String),
}

/// Rest level and noise of one pad (normalised units, 0 = no contact, 1 = full pressure).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PadLevel {
    /// The reading with no contact.
    pub baseline: f64,
    /// The standard deviation of the reading at rest.
    pub noise: f64,
}

/// Where the baselines came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BaselineSource {
    /// A rest recording.
    Rest,
    /// The recording's own quiet part.
    Recording,
}

/// What became of one pad.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PadStatus {
    /// Detection used it.
    Used,
    /// The sensor mask leaves it out.
    Masked,
    /// Every reading is the same (or none is a number): dead or stuck.
    Constant,
    /// It rests within 5 % of full pressure, so it cannot show a contact.
    Saturated,
    /// It fires in short bursts more often than in contacts (a cable fault).
    Erratic,
}

/// One pad in the report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PadReport {
    /// The channel name.
    pub name: String,
    /// What became of it.
    pub status: PadStatus,
    /// Its rest level and noise (normalised), when it has readings.
    pub level: Option<PadLevel>,
    /// Its on and off thresholds (normalised), when used.
    pub thresholds: Option<(f64, f64)>,
    /// Its largest normalised reading in the recording.
    pub peak: Option<f64>,
    /// Whether it reached its on threshold anywhere in the recording.
    pub active: bool,
}

/// A contact found, in frames (inclusive) and recorded seconds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Contact {
    /// Its first frame.
    pub first: usize,
    /// Its last frame.
    pub last: usize,
    /// Timestamp of the first frame.
    pub start_s: f64,
    /// Timestamp of the last frame.
    pub end_s: f64,
    /// The sum over its frames of the strongest activation, times the frame period.
    pub strength: f64,
    /// The pads above their off thresholds during it.
    pub pads: Vec<String>,
}

/// What contact detection did for one demonstration, returned beside the
/// segments so an import can say what it could not label and why.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ContactReport {
    /// Where the baselines came from.
    pub baseline_source: BaselineSource,
    /// Every tactile pad of the profile, in profile order.
    pub pads: Vec<PadReport>,
    /// Contacts found (after merging short gaps and dropping short blips).
    pub contacts_found: usize,
    /// Grasps in the transcription.
    pub grasps_expected: usize,
    /// The contacts after matching them to the grasps, in time order.
    pub contacts: Vec<Contact>,
    /// What matching did (merges and drops), in order.
    pub adjustments: Vec<String>,
    /// The grasps most likely without a contact ("2 PoH"), when too few were found.
    pub missing: Vec<String>,
    /// Why no segments were made, when none were.
    pub failure: Option<String>,
}

impl ContactReport {
    fn empty(source: BaselineSource, grasps_expected: usize) -> Self {
        Self {
            baseline_source: source,
            pads: Vec::new(),
            contacts_found: 0,
            grasps_expected,
            contacts: Vec::new(),
            adjustments: Vec::new(),
            missing: Vec::new(),
            failure: None,
        }
    }

    /// The names of the pads detection used.
    pub fn used_pads(&self) -> Vec<&str> {
        self.pads.iter().filter(|p| p.status == PadStatus::Used).map(|p| p.name.as_str()).collect()
    }

    /// The pads left out as dead, stuck or saturated, with why.
    pub fn dead_pads(&self) -> Vec<(&str, PadStatus)> {
        self.pads
            .iter()
            .filter(|p| matches!(p.status, PadStatus::Constant | PadStatus::Saturated | PadStatus::Erratic))
            .map(|p| (p.name.as_str(), p.status))
            .collect()
    }

    /// One line: contacts against grasps, pads, what matching did, and the outcome.
    pub fn summary(&self) -> String {
        let plural = |n: usize, w: &str| format!("{n} {w}{}", if n == 1 { "" } else { "s" });
        let mut parts = vec![format!(
            "{} found for {}",
            plural(self.contacts_found, "contact"),
            plural(self.grasps_expected, "grasp")
        )];
        let used: Vec<&PadReport> = self.pads.iter().filter(|p| p.status == PadStatus::Used).collect();
        if !used.is_empty() {
            let base: Vec<f64> = used.iter().filter_map(|p| p.level.map(|l| l.baseline * 100.0)).collect();
            let (lo, hi) = base.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
            let from = match self.baseline_source {
                BaselineSource::Rest => "from the rest recording",
                BaselineSource::Recording => "from the recording's quiet part",
            };
            let active: Vec<&str> = used.iter().filter(|p| p.active).map(|p| p.name.as_str()).collect();
            parts.push(format!(
                "{} pads used, baselines {lo:.1}-{hi:.1} % of range {from}, active: {}",
                used.len(),
                if active.is_empty() { "none".to_string() } else { active.join(" ") }
            ));
        }
        let dead = self.dead_pads();
        if !dead.is_empty() {
            let d: Vec<String> = dead
                .iter()
                .map(|(n, s)| {
                    let why = match s {
                        PadStatus::Constant => "constant",
                        PadStatus::Saturated => "saturated",
                        _ => "erratic",
                    };
                    format!("{n} ({why})")
                })
                .collect();
            parts.push(format!("ignored: {}", d.join(", ")));
        }
        parts.extend(self.adjustments.iter().cloned());
        match &self.failure {
            None => parts.push("labelled".into()),
            Some(why) => parts.push(format!("not labelled: {why}")),
        }
        format!("contacts: {}", parts.join("; "))
    }
}

/// Reference segments (or why there are none) and the report of how they were found.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactLabels {
    /// The segments, covering the recording.
    pub segments: Result<Vec<Segment>, ContactError>,
    /// What detection saw and did.
    pub report: ContactReport,
}

/// A pad's thresholds in normalised units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PadThresholds {
    /// Rest level.
    pub baseline: f64,
    /// On threshold.
    pub on: f64,
    /// Off threshold.
    pub off: f64,
}

impl PadThresholds {
    /// The thresholds of a pad with rest level `level`, by the rule of the module documentation.
    pub fn of(level: PadLevel, p: &ContactParams) -> Self {
        let b = level.baseline;
        let span = (1.0 - b).max(0.0);
        let sigma = level.noise.max(NOISE_FLOOR);
        let on = b + (p.on_noise * sigma).max(p.on * span);
        let off = b + (p.off_noise * sigma).max(p.off * span);
        Self { baseline: b, on, off }
    }

    fn activation(&self, x: f64) -> f64 {
        if x.is_finite() {
            (x - self.baseline) / (self.on - self.baseline)
        } else {
            0.0
        }
    }

    fn alpha(&self) -> f64 {
        (self.off - self.baseline) / (self.on - self.baseline)
    }
}

/// One used pad's normalised trace and thresholds.
#[derive(Debug, Clone, PartialEq)]
pub struct PadTrace {
    /// The channel name.
    pub name: String,
    /// Normalised readings per frame (non-finite values count as rest).
    pub values: Vec<f64>,
    /// Its thresholds.
    pub thresholds: PadThresholds,
}

/// The normalised reading of a pad: 0 with no contact, 1 at full pressure
/// (`raw_range` is [no contact, full pressure], either order). Not clamped.
pub fn normalise(raw: f64, raw_range: [f64; 2]) -> f64 {
    let [r0, r1] = raw_range;
    let span = r1 - r0;
    if raw.is_finite() && span.is_finite() && span != 0.0 {
        (raw - r0) / span
    } else {
        f64::NAN
    }
}

fn median_of(v: &mut [f64]) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    Some(if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) })
}

fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len().max(1) as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / n;
    (m, var.sqrt())
}

/// The rest level of a pad from a whole recording (`quiet_fraction` < 1) or a
/// rest recording (`quiet_fraction` 1), windows of `window` frames: see the
/// module documentation. `None` when no reading is a number.
pub fn estimate_level(values: &[f64], window: usize, quiet_fraction: f64) -> Option<PadLevel> {
    let window = window.max(1);
    let mut wins: Vec<(f64, f64)> = values
        .chunks(window)
        .filter_map(|c| {
            let mut f: Vec<f64> = c.iter().copied().filter(|x| x.is_finite()).collect();
            if f.len() * 2 < c.len() || f.is_empty() {
                return None; // mostly missing: no evidence of rest
            }
            let (_, sd) = mean_std(&f);
            median_of(&mut f).map(|m| (m, sd))
        })
        .collect();
    if wins.is_empty() {
        return None;
    }
    wins.sort_by(|a, b| a.0.total_cmp(&b.0));
    let k = ((wins.len() as f64 * quiet_fraction.clamp(0.0, 1.0)).ceil() as usize).clamp(1, wins.len());
    let mut meds: Vec<f64> = wins[..k].iter().map(|w| w.0).collect();
    let mut sds: Vec<f64> = wins[..k].iter().map(|w| w.1).collect();
    Some(PadLevel { baseline: median_of(&mut meds)?, noise: median_of(&mut sds)?.max(NOISE_FLOOR) })
}

/// A pad's rest level in one recording (its normalised readings, frames at
/// `timestamps`), estimated from the recording's quiet part as contact
/// detection does; `None` for a recording too short to tell.
pub fn recording_rest_level(values: &[f64], timestamps: &[f64]) -> Option<PadLevel> {
    let period = super::timing::median_period(timestamps)?;
    let window = ((BASELINE_WINDOW_S / period).round() as usize).max(BASELINE_WINDOW_MIN_FRAMES);
    estimate_level(values, window, QUIET_FRACTION)
}

/// Index of the first frame at or after `t` seconds (timestamps ascending).
fn first_at_or_after(ts: &[f64], t: f64) -> usize {
    ts.partition_point(|&x| x < t)
}

/// A slack for comparing timestamps with durations (float rounding).
fn eps(period: f64) -> f64 {
    period * 1e-6
}

/// Contacts in the pads' traces (frames aligned with `timestamps`) by the
/// multi-pad rule, hysteresis, gap merging and blip dropping of the module
/// documentation. `period` is the recording's median frame period (s).
pub fn detect_contacts(pads: &[PadTrace], timestamps: &[f64], period: f64, p: &ContactParams) -> Vec<Contact> {
    let n = timestamps.len();
    if pads.is_empty() || n == 0 {
        return Vec::new();
    }
    let alphas: Vec<f64> = pads.iter().map(|t| t.thresholds.alpha()).collect();
    // Per frame: the strongest activation, whether a contact may start, whether it holds.
    let mut strength = vec![0.0; n];
    let mut start_ok = vec![false; n];
    let mut hold = vec![false; n];
    for t in 0..n {
        let (mut max_a, mut sum_above, mut above) = (0.0_f64, 0.0, 0usize);
        for (pad, &alpha) in pads.iter().zip(&alphas) {
            let a = pad.thresholds.activation(pad.values.get(t).copied().unwrap_or(f64::NAN));
            max_a = max_a.max(a);
            if a >= alpha {
                above += 1;
                sum_above += a;
            }
        }
        strength[t] = max_a;
        hold[t] = above > 0;
        start_ok[t] = max_a >= 1.0 || (above >= 2 && sum_above >= p.sum_on);
    }
    let backtrack = ((BACKTRACK_S / period).round() as usize).max(1);
    let mut spans: Vec<(usize, usize)> = Vec::new();
    let mut t = 0;
    while t < n {
        if !start_ok[t] {
            t += 1;
            continue;
        }
        let floor = spans.last().map_or(0, |s| s.1 + 1);
        let mut s = t;
        while s > floor && t - s < backtrack && hold[s - 1] {
            s -= 1;
        }
        let mut e = t;
        while e + 1 < n && hold[e + 1] {
            e += 1;
        }
        spans.push((s, e));
        t = e + 1;
    }
    // Merge contacts separated by less than min_gap_ms of recorded time.
    let min_gap = p.min_gap_ms / 1000.0;
    let mut merged: Vec<(usize, usize)> = Vec::with_capacity(spans.len());
    for (s, e) in spans {
        match merged.last_mut() {
            Some(last) if timestamps[s] - timestamps[last.1 + 1] < min_gap - eps(period) => last.1 = e,
            _ => merged.push((s, e)),
        }
    }
    let min_len = p.min_contact_ms / 1000.0;
    merged.retain(|&(s, e)| timestamps[e] - timestamps[s] + period >= min_len - eps(period));
    merged
        .into_iter()
        .map(|(s, mut e)| {
            if p.end_fraction > 0.0 {
                let mut v: Vec<f64> = strength[s..=e].to_vec();
                let level = median_of(&mut v).unwrap_or(0.0);
                let cut = p.end_fraction * level;
                if let Some(last) = (s..=e).rev().find(|&f| strength[f] >= cut) {
                    e = last;
                }
            }
            let names = pads
                .iter()
                .zip(&alphas)
                .filter(|(pad, alpha)| {
                    pad.values[s..=e.min(pad.values.len().saturating_sub(1))]
                        .iter()
                        .any(|&x| pad.thresholds.activation(x) >= **alpha)
                })
                .map(|(pad, _)| pad.name.clone())
                .collect();
            Contact {
                first: s,
                last: e,
                start_s: timestamps[s],
                end_s: timestamps[e],
                strength: strength[s..=e].iter().sum::<f64>() * period,
                pads: names,
            }
        })
        .collect()
}

/// Reduces `contacts` to at most `grasps` by the matching rule of the module
/// documentation; returns what it did, one line per step.
pub fn match_contacts(contacts: &mut Vec<Contact>, grasps: usize, p: &ContactParams) -> Vec<String> {
    let mut notes = Vec::new();
    let weakest = |c: &[Contact]| {
        c.iter().enumerate().min_by(|a, b| a.1.strength.total_cmp(&b.1.strength)).map(|(i, x)| (i, x.strength))
    };
    // 1. Weak bumps.
    while contacts.len() > grasps {
        let mut s: Vec<f64> = contacts.iter().map(|c| c.strength).collect();
        let median = median_of(&mut s).unwrap_or(0.0);
        let Some((i, w)) = weakest(contacts) else { break };
        if w >= p.weak_fraction * median {
            break;
        }
        let c = contacts.remove(i);
        notes.push(format!(
            "dropped a weak contact at {:.2}-{:.2} s ({:.0} % of the median strength)",
            c.start_s,
            c.end_s,
            100.0 * w / median.max(f64::MIN_POSITIVE)
        ));
    }
    // 2. Regrips.
    while contacts.len() > grasps {
        let Some((i, gap)) = contacts
            .windows(2)
            .enumerate()
            .map(|(i, w)| (i, w[1].start_s - w[0].end_s))
            .min_by(|a, b| a.1.total_cmp(&b.1))
        else {
            break;
        };
        if gap > p.merge_gap_ms / 1000.0 {
            break;
        }
        let next = contacts.remove(i + 1);
        let c = &mut contacts[i];
        notes.push(format!(
            "merged the contacts at {:.2} s and {:.2} s across a {gap:.2} s gap",
            c.start_s, next.start_s
        ));
        c.last = next.last;
        c.end_s = next.end_s;
        c.strength += next.strength;
        for n in next.pads {
            if !c.pads.contains(&n) {
                c.pads.push(n);
            }
        }
    }
    // 3. Keep the strongest.
    while contacts.len() > grasps {
        let Some((i, _)) = weakest(contacts) else { break };
        let c = contacts.remove(i);
        notes.push(format!(
            "dropped the weakest contact at {:.2}-{:.2} s (more contacts than grasps)",
            c.start_s, c.end_s
        ));
    }
    notes
}

/// The grasps (indices into `n` grasps) most likely without a contact when
/// only `centres.len() < n` contacts were found: the order-keeping
/// assignment of contacts (centre times) to grasps spread evenly over
/// `[t0, t1]` with the least squared distance.
pub fn likely_missing(centres: &[f64], n: usize, t0: f64, t1: f64) -> Vec<usize> {
    let m = centres.len();
    if m >= n {
        return Vec::new();
    }
    if m == 0 {
        return (0..n).collect();
    }
    let slot = |k: usize| t0 + (k as f64 + 0.5) / n as f64 * (t1 - t0);
    let cost = |j: usize, k: usize| (centres[j] - slot(k)).powi(2);
    // best[j][k]: least cost with contacts 0..=j placed in slots 0..=k, contact j in slot <= k.
    let inf = f64::INFINITY;
    let mut best = vec![vec![inf; n]; m];
    let mut took = vec![vec![false; n]; m]; // contact j sits in slot k
    for j in 0..m {
        for k in j..n {
            let here = if j == 0 { cost(0, k) } else { best[j - 1][k - 1] + cost(j, k) };
            let skip = if k > j { best[j][k - 1] } else { inf };
            if here <= skip {
                best[j][k] = here;
                took[j][k] = true;
            } else {
                best[j][k] = skip;
            }
        }
    }
    let mut used = vec![false; n];
    let (mut j, mut k) = (m as isize - 1, n as isize - 1);
    while j >= 0 && k >= 0 {
        if took[j as usize][k as usize] {
            used[k as usize] = true;
            j -= 1;
        }
        k -= 1;
    }
    (0..n).filter(|&k| !used[k]).collect()
}

/// A grasp of the transcription and the release label that follows it, if any.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct GraspEntry {
    /// The grasp label.
    pub grasp: String,
    /// The release label right after it in the transcription.
    pub release: Option<String>,
}

/// The grasps of a transcription in order, each with its release (the next
/// label, when its role is release).
pub fn grasp_entries(transcription: &[String], inventory: &ClassInventory) -> Vec<GraspEntry> {
    transcription
        .iter()
        .enumerate()
        .filter(|(_, l)| inventory.role_of(l) == Some(ClassRole::Grasp))
        .map(|(i, l)| GraspEntry {
            grasp: l.clone(),
            release: transcription.get(i + 1).filter(|r| inventory.role_of(r) == Some(ClassRole::Release)).cloned(),
        })
        .collect()
}

/// The labels of the gaps: (silence, garbage).
fn gap_labels(inventory: &ClassInventory) -> (String, String) {
    (
        inventory.first_with_role(ClassRole::Silence).unwrap_or("SIL").to_string(),
        inventory.first_with_role(ClassRole::Garbage).unwrap_or("GARBAGE").to_string(),
    )
}

/// Labels contact spans `(first, last)` with grasps by the rule of the module
/// documentation; `timestamps` has one entry per frame, `period` is its
/// median step, `gaps` the (silence, garbage) labels.
pub fn label_contacts(
    spans: &[(usize, usize)],
    grasps: &[GraspEntry],
    timestamps: &[f64],
    period: f64,
    gaps: (&str, &str),
    p: &ContactParams,
) -> Result<Vec<Segment>, ContactError> {
    let (sil, garbage) = gaps;
    if grasps.is_empty() {
        return Err(ContactError::NoGrasps);
    }
    if spans.len() != grasps.len() {
        return Err(ContactError::Mismatch {
            found: spans.len(),
            expected: grasps.len(),
            grasps: grasps.iter().map(|g| g.grasp.as_str()).collect::<Vec<_>>().join(" "),
            missing: String::new(),
        });
    }
    let frames = timestamps.len();
    let (release, approach, e) = (p.release_ms / 1000.0, p.approach_ms / 1000.0, eps(period));
    let mut out: Vec<Segment> = Vec::new();
    let mut free = 0usize; // the first frame not yet labelled
    for (k, (&(s, end), g)) in spans.iter().zip(grasps).enumerate() {
        if s > free {
            if k == 0 {
                // The reach: frames within approach_ms before the contact.
                let reach_from = first_at_or_after(timestamps, timestamps[s] - approach - e).max(free);
                if reach_from > free {
                    out.push(Segment::new(sil, free, reach_from - 1));
                }
                if reach_from < s {
                    out.push(Segment::new(garbage, reach_from, s - 1));
                }
            } else {
                out.push(Segment::new(garbage, free, s - 1));
            }
        }
        out.push(Segment::new(g.grasp.clone(), s, end));
        free = end + 1;
        let limit = spans.get(k + 1).map_or(frames, |n| n.0); // exclusive
        if let Some(rls) = &g.release {
            if end + 1 >= limit {
                return Err(ContactError::NoRelease(g.grasp.clone()));
            }
            let r_end =
                (first_at_or_after(timestamps, timestamps[end + 1] + release - e).max(end + 2) - 1).min(limit - 1);
            out.push(Segment::new(rls.clone(), end + 1, r_end));
            free = r_end + 1;
        }
    }
    if free < frames {
        let back_end = first_at_or_after(timestamps, timestamps[free] + approach - e).min(frames); // exclusive
        if back_end > free {
            out.push(Segment::new(garbage, free, back_end - 1));
        }
        if back_end < frames {
            out.push(Segment::new(sil, back_end, frames - 1));
        }
    }
    Ok(out)
}

/// Contact detection for one device and session: the pads, the transcription's
/// classes, the settings, and optionally rest levels from a rest recording.
#[derive(Debug, Clone)]
pub struct ContactDetector<'a> {
    profile: &'a DeviceProfile,
    mask: &'a SensorMask,
    inventory: &'a ClassInventory,
    params: &'a ContactParams,
    /// Per profile channel, the rest level from a rest recording.
    rest: Option<Vec<Option<PadLevel>>>,
}

impl<'a> ContactDetector<'a> {
    /// A detector estimating baselines from each recording's quiet part.
    pub fn new(
        profile: &'a DeviceProfile,
        mask: &'a SensorMask,
        inventory: &'a ClassInventory,
        params: &'a ContactParams,
    ) -> Self {
        Self { profile, mask, inventory, params, rest: None }
    }

    /// Takes the pads' baselines and noise from a rest recording (frames of
    /// the profile's channels with no contact): the median and the standard
    /// deviation of each pad over all its frames.
    pub fn with_rest(mut self, rest: &RawFrames) -> Self {
        let levels = (0..self.profile.channel_count())
            .map(|c| {
                let range = self.profile.channels.get(c)?.raw_range;
                let v: Vec<f64> = (0..rest.len()).filter_map(|t| rest.get(t, c)).map(|r| normalise(r, range)).collect();
                estimate_level(&v, v.len().max(1), 1.0)
            })
            .collect();
        self.rest = Some(levels);
        self
    }

    /// The pads' rest levels this detector was given, by profile channel.
    pub fn rest_levels(&self) -> Option<&[Option<PadLevel>]> {
        self.rest.as_deref()
    }

    /// Reference segments for a recording (raw frames in the profile's order,
    /// one timestamp per frame in seconds) from its contacts, labelled with the
    /// grasps of `transcription`, and the report.
    pub fn label(&self, raw: &RawFrames, timestamps: &[f64], transcription: &[String]) -> ContactLabels {
        let source = if self.rest.is_some() { BaselineSource::Rest } else { BaselineSource::Recording };
        let grasps = grasp_entries(transcription, self.inventory);
        let mut report = ContactReport::empty(source, grasps.len());
        let result = self.label_into(raw, timestamps, &grasps, &mut report);
        if let Err(e) = &result {
            report.failure = Some(e.to_string());
        }
        ContactLabels { segments: result, report }
    }

    fn label_into(
        &self,
        raw: &RawFrames,
        timestamps: &[f64],
        grasps: &[GraspEntry],
        report: &mut ContactReport,
    ) -> Result<Vec<Segment>, ContactError> {
        self.params.check().map_err(ContactError::Settings)?;
        if grasps.is_empty() {
            return Err(ContactError::NoGrasps);
        }
        let (traces, period) = self.traces(raw, timestamps, report)?;
        let contacts = detect_contacts(&traces, timestamps, period, self.params);
        self.labelled_from(contacts, raw, timestamps, grasps, report, period)
    }

    /// The usable pads' traces of a recording and its median period; every
    /// pad's status goes into `report`.
    fn traces(
        &self,
        raw: &RawFrames,
        timestamps: &[f64],
        report: &mut ContactReport,
    ) -> Result<(Vec<PadTrace>, f64), ContactError> {
        let frames = raw.len();
        if frames != timestamps.len() {
            return Err(ContactError::TimestampCount { frames, timestamps: timestamps.len() });
        }
        let period = super::timing::median_period(timestamps).ok_or(ContactError::TooShort)?;
        let pad_channels = self.profile.pad_channels();
        if pad_channels.iter().all(|&c| self.mask.masks_index(self.profile, c)) {
            return Err(ContactError::NoPads);
        }
        let window = ((BASELINE_WINDOW_S / period).round() as usize).max(BASELINE_WINDOW_MIN_FRAMES);
        let mut traces = Vec::new();
        for &c in &pad_channels {
            let def = &self.profile.channels[c];
            let mut pr = PadReport {
                name: def.name.clone(),
                status: PadStatus::Masked,
                level: None,
                thresholds: None,
                peak: None,
                active: false,
            };
            if self.mask.masks_index(self.profile, c) {
                report.pads.push(pr);
                continue;
            }
            let values: Vec<f64> =
                (0..frames).map(|t| normalise(raw.get(t, c).unwrap_or(f64::NAN), def.raw_range)).collect();
            let (lo, hi) = values
                .iter()
                .filter(|x| x.is_finite())
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
            pr.peak = hi.is_finite().then_some(hi);
            let level = match &self.rest {
                Some(levels) => levels.get(c).copied().flatten(),
                None => estimate_level(&values, window, QUIET_FRACTION),
            };
            pr.level = level;
            let Some(level) = level.filter(|_| hi > lo) else {
                pr.status = PadStatus::Constant;
                report.pads.push(pr);
                continue;
            };
            if level.baseline > 1.0 - MIN_SPAN {
                pr.status = PadStatus::Saturated;
                report.pads.push(pr);
                continue;
            }
            let th = PadThresholds::of(level, self.params);
            pr.thresholds = Some((th.on, th.off));
            pr.active = values.iter().any(|&x| x >= th.on);
            let trace = PadTrace { name: def.name.clone(), values, thresholds: th };
            let (short, long) = bursts(&trace, timestamps, period, self.params.min_contact_ms / 1000.0);
            if short >= ERRATIC_BURSTS && short > long {
                pr.status = PadStatus::Erratic;
                report.pads.push(pr);
                continue;
            }
            pr.status = PadStatus::Used;
            report.pads.push(pr);
            traces.push(trace);
        }
        if traces.is_empty() {
            let d: Vec<String> = report.dead_pads().iter().map(|(n, s)| format!("{n} {s:?}").to_lowercase()).collect();
            return Err(ContactError::NoUsablePads(d.join(", ")));
        }
        Ok((traces, period))
    }

    /// The contacts of a recording by the detection rules alone (no
    /// transcription, so no matching to grasps): what recognition can use to
    /// place a grasp's start where the hand touched the object.
    pub fn contacts(&self, raw: &RawFrames, timestamps: &[f64]) -> Result<Vec<Contact>, ContactError> {
        self.params.check().map_err(ContactError::Settings)?;
        let source = if self.rest.is_some() { BaselineSource::Rest } else { BaselineSource::Recording };
        let mut report = ContactReport::empty(source, 0);
        let (traces, period) = self.traces(raw, timestamps, &mut report)?;
        Ok(detect_contacts(&traces, timestamps, period, self.params))
    }

    fn labelled_from(
        &self,
        mut contacts: Vec<Contact>,
        raw: &RawFrames,
        timestamps: &[f64],
        grasps: &[GraspEntry],
        report: &mut ContactReport,
        period: f64,
    ) -> Result<Vec<Segment>, ContactError> {
        let frames = raw.len();
        report.contacts_found = contacts.len();
        report.adjustments = match_contacts(&mut contacts, grasps.len(), self.params);
        report.contacts = contacts.clone();
        if contacts.len() < grasps.len() {
            let centres: Vec<f64> = contacts.iter().map(|c| 0.5 * (c.start_s + c.end_s)).collect();
            let (t0, t1) = (timestamps[0], timestamps[frames - 1]);
            report.missing = likely_missing(&centres, grasps.len(), t0, t1)
                .into_iter()
                .map(|k| format!("{} {}", k + 1, grasps[k].grasp))
                .collect();
            return Err(ContactError::Mismatch {
                found: contacts.len(),
                expected: grasps.len(),
                grasps: grasps.iter().map(|g| g.grasp.as_str()).collect::<Vec<_>>().join(" "),
                missing: report.missing.join(", "),
            });
        }
        let spans: Vec<(usize, usize)> = contacts.iter().map(|c| (c.first, c.last)).collect();
        let (sil, garbage) = gap_labels(self.inventory);
        label_contacts(&spans, grasps, timestamps, period, (sil.as_str(), garbage.as_str()), self.params)
    }
}

/// Reference segments for a recording from its contacts and the report of
/// how they were found, baselines estimated from the recording itself:
/// [`ContactDetector::label`] with the session's profile, mask, inventory and
/// settings.
pub fn reference_with_report(
    raw: &RawFrames,
    timestamps: &[f64],
    transcription: &[String],
    profile: &DeviceProfile,
    mask: &SensorMask,
    inventory: &ClassInventory,
    p: &ContactParams,
) -> ContactLabels {
    ContactDetector::new(profile, mask, inventory, p).label(raw, timestamps, transcription)
}

/// One pad over a set of recordings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PadSurvey {
    /// The channel name.
    pub name: String,
    /// Recordings in which it read one constant value.
    pub constant_in: usize,
    /// Recordings in which it reached its on threshold.
    pub active_in: usize,
    /// Recordings in which it was erratic (short bursts, a cable fault).
    pub erratic_in: usize,
    /// Recordings looked at.
    pub recordings: usize,
}

impl PadSurvey {
    /// Dead or stuck: constant in every recording, or never active in any.
    pub fn is_dead(&self) -> bool {
        self.recordings > 0 && (self.constant_in == self.recordings || self.active_in == 0)
    }

    /// Erratic in more than half of the recordings.
    pub fn is_erratic(&self) -> bool {
        self.erratic_in * 2 > self.recordings
    }
}

/// How each unmasked pad behaved over a set of recordings (baselines from
/// each recording's quiet part): the pads [`PadSurvey::is_dead`] or
/// [`PadSurvey::is_erratic`] finds are candidates for the sensor mask.
pub fn survey_pads<'r>(
    recordings: impl IntoIterator<Item = (&'r RawFrames, &'r [f64])>,
    profile: &DeviceProfile,
    mask: &SensorMask,
    p: &ContactParams,
) -> Vec<PadSurvey> {
    let inv = ClassInventory::kamakura();
    let probe = [inv.first_with_role(ClassRole::Grasp).unwrap_or("PoS").to_string()];
    let det = ContactDetector::new(profile, mask, &inv, p);
    let mut out: Vec<PadSurvey> = profile
        .pad_channels()
        .into_iter()
        .filter(|&c| !mask.masks_index(profile, c))
        .map(|c| PadSurvey {
            name: profile.channels[c].name.clone(),
            constant_in: 0,
            active_in: 0,
            erratic_in: 0,
            recordings: 0,
        })
        .collect();
    for (raw, ts) in recordings {
        let report = det.label(raw, ts, &probe).report;
        for pr in report.pads.iter().filter(|pr| pr.status != PadStatus::Masked) {
            if let Some(s) = out.iter_mut().find(|s| s.name == pr.name) {
                s.recordings += 1;
                s.constant_in += usize::from(pr.status == PadStatus::Constant);
                s.active_in += usize::from(pr.active);
                s.erratic_in += usize::from(pr.status == PadStatus::Erratic);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p() -> ContactParams {
        ContactParams {
            min_contact_ms: 30.0,
            min_gap_ms: 20.0,
            release_ms: 30.0,
            approach_ms: 20.0,
            end_fraction: 0.0,
            ..Default::default()
        }
    }

    fn ts(n: usize) -> Vec<f64> {
        (0..n).map(|i| i as f64 * 0.01).collect()
    }

    fn trace(name: &str, values: Vec<f64>) -> PadTrace {
        PadTrace {
            name: name.into(),
            values,
            thresholds: PadThresholds::of(PadLevel { baseline: 0.0, noise: 0.001 }, &ContactParams::default()),
        }
    }

    fn entries(g: &[&str], release: bool) -> Vec<GraspEntry> {
        g.iter().map(|x| GraspEntry { grasp: x.to_string(), release: release.then(|| "RLS".to_string()) }).collect()
    }

    #[test]
    fn hysteresis_merges_short_gaps_and_drops_short_contacts() {
        // Baseline 0, on at 0.05, off at 0.03. 10 ms frames: contact 3..=8
        // with a one-frame dip to 0.04 (above off), a blip at 12, a dip below
        // off for one frame at 17, contact to 22.
        let mut v = vec![0.0; 30];
        for x in &mut v[3..=8] {
            *x = 0.3;
        }
        v[5] = 0.04;
        v[12] = 0.5;
        for x in &mut v[15..=22] {
            *x = 0.3;
        }
        v[17] = 0.01;
        let c = detect_contacts(&[trace("a", v)], &ts(30), 0.01, &p());
        let spans: Vec<(usize, usize)> = c.iter().map(|c| (c.first, c.last)).collect();
        assert_eq!(spans, vec![(3, 8), (15, 22)]);
        assert_eq!(c[0].pads, vec!["a".to_string()]);
    }

    #[test]
    fn the_start_goes_back_over_the_rise_and_the_end_forward_of_the_unloading() {
        // Rise 0.035 (above off, below on) at 10, on from 11 at 0.4; unloading over 30-34.
        let mut v = vec![0.0; 50];
        v[10] = 0.035;
        for x in &mut v[11..30] {
            *x = 0.4;
        }
        v[30..35].copy_from_slice(&[0.3, 0.15, 0.1, 0.05, 0.035]);
        let at_off = detect_contacts(&[trace("a", v.clone())], &ts(50), 0.01, &p());
        assert_eq!((at_off[0].first, at_off[0].last), (10, 34));
        let half = ContactParams { end_fraction: 0.5, ..p() };
        let c = detect_contacts(&[trace("a", v)], &ts(50), 0.01, &half);
        assert_eq!((c[0].first, c[0].last), (10, 30), "the last frame at half the held level or more");
    }

    #[test]
    fn several_light_pads_make_a_contact_one_alone_does_not() {
        // Two pads at 0.04 (activation 0.8 each, above off, below on): sum 1.6 >= 1.5.
        let mut a = vec![0.0; 40];
        let mut b = vec![0.0; 40];
        for x in &mut a[10..30] {
            *x = 0.04;
        }
        for x in &mut b[12..30] {
            *x = 0.04;
        }
        let both = detect_contacts(&[trace("a", a.clone()), trace("b", b)], &ts(40), 0.01, &p());
        assert_eq!(both.len(), 1);
        assert_eq!((both[0].first, both[0].last), (10, 29));
        let alone = detect_contacts(&[trace("a", a), trace("b", vec![0.0; 40])], &ts(40), 0.01, &p());
        assert!(alone.is_empty());
    }

    #[test]
    fn baselines_come_from_the_quiet_part_even_when_the_grasp_is_long() {
        // 70 % of the recording pressed at 0.6, the rest at 0.2 with noise 0.01.
        let v: Vec<f64> = (0..1000)
            .map(|i| if (200..900).contains(&i) { 0.6 } else { 0.2 + 0.01 * ((i * 7919) % 13) as f64 / 6.0 - 0.01 })
            .collect();
        let l = estimate_level(&v, 20, QUIET_FRACTION).expect("level");
        assert!((l.baseline - 0.2).abs() < 0.003, "{l:?}");
        assert!(l.noise > 0.003 && l.noise < 0.012, "{l:?}");
    }

    #[test]
    fn bursts_shorter_than_a_contact_are_counted_apart() {
        // Three 50 ms bursts and one 300 ms contact at 10 ms frames.
        let mut v = vec![0.0; 100];
        for s in [5, 20, 35] {
            for x in &mut v[s..s + 5] {
                *x = 0.5;
            }
        }
        for x in &mut v[50..80] {
            *x = 0.5;
        }
        assert_eq!(bursts(&trace("a", v), &ts(100), 0.01, 0.15), (3, 1));
    }

    #[test]
    fn normalising_handles_inverted_ranges() {
        assert_eq!(normalise(999.0, [999.0, 0.0]), 0.0);
        assert_eq!(normalise(0.0, [999.0, 0.0]), 1.0);
        assert!((normalise(799.2, [999.0, 0.0]) - 0.2).abs() < 1e-12);
        assert!(normalise(5.0, [3.0, 3.0]).is_nan());
    }

    #[test]
    fn labels_follow_the_rule_and_mismatches_are_refused() {
        let spans = vec![(5, 9), (16, 20)];
        let g = entries(&["PoS", "Tip"], true);
        let segs = label_contacts(&spans, &g, &ts(30), 0.01, ("SIL", "GARBAGE"), &p()).unwrap_or_default();
        let got: Vec<(&str, usize, usize)> = segs.iter().map(|s| (s.label.as_str(), s.start, s.end)).collect();
        assert_eq!(
            got,
            vec![
                ("SIL", 0, 2),
                ("GARBAGE", 3, 4),
                ("PoS", 5, 9),
                ("RLS", 10, 12),
                ("GARBAGE", 13, 15),
                ("Tip", 16, 20),
                ("RLS", 21, 23),
                ("GARBAGE", 24, 25),
                ("SIL", 26, 29)
            ]
        );
        assert!(matches!(
            label_contacts(&spans[..1], &g, &ts(30), 0.01, ("SIL", "GARBAGE"), &p()),
            Err(ContactError::Mismatch { found: 1, expected: 2, .. })
        ));
        assert!(matches!(
            label_contacts(&[(5, 29)], &g[..1], &ts(30), 0.01, ("SIL", "GARBAGE"), &p()),
            Err(ContactError::NoRelease(_))
        ));
    }

    #[test]
    fn without_a_release_the_gaps_are_garbage_and_the_last_grasp_may_reach_the_end() {
        let g = entries(&["PoS", "Tip"], false);
        let segs = label_contacts(&[(5, 9), (16, 29)], &g, &ts(30), 0.01, ("SIL", "GARBAGE"), &p()).unwrap_or_default();
        let got: Vec<(&str, usize, usize)> = segs.iter().map(|s| (s.label.as_str(), s.start, s.end)).collect();
        assert_eq!(got, vec![("SIL", 0, 2), ("GARBAGE", 3, 4), ("PoS", 5, 9), ("GARBAGE", 10, 15), ("Tip", 16, 29)]);
    }

    #[test]
    fn transcriptions_give_grasps_with_their_releases() {
        let inv = ClassInventory::kamakura();
        let t: Vec<String> = ["PoS", "RLS", "Tip", "PoD", "RLS"].iter().map(|s| s.to_string()).collect();
        let e = grasp_entries(&t, &inv);
        assert_eq!(e.len(), 3);
        assert_eq!(e[0].release.as_deref(), Some("RLS"));
        assert_eq!(e[1].release, None);
        assert_eq!(e[2].release.as_deref(), Some("RLS"));
    }

    fn contact(start: f64, end: f64, strength: f64) -> Contact {
        Contact {
            first: (start * 100.0) as usize,
            last: (end * 100.0) as usize,
            start_s: start,
            end_s: end,
            strength,
            pads: vec![],
        }
    }

    #[test]
    fn matching_drops_bumps_merges_regrips_then_keeps_the_strongest() {
        let pr = ContactParams::default();
        // A weak bump, a grasp split by a 0.3 s regrip, a second grasp.
        let mut c =
            vec![contact(1.0, 1.2, 0.01), contact(2.0, 3.0, 10.0), contact(3.3, 4.0, 8.0), contact(6.0, 7.0, 9.0)];
        let notes = match_contacts(&mut c, 2, &pr);
        assert_eq!(c.len(), 2);
        assert_eq!((c[0].start_s, c[0].end_s), (2.0, 4.0));
        assert_eq!((c[1].start_s, c[1].end_s), (6.0, 7.0));
        assert_eq!(notes.len(), 2, "{notes:?}");
        assert!(notes[0].starts_with("dropped a weak contact at 1.00-1.20 s"), "{notes:?}");
        assert!(notes[1].starts_with("merged"), "{notes:?}");
        // Strong contacts far apart: the weakest goes.
        let mut c = vec![contact(1.0, 2.0, 5.0), contact(4.0, 5.0, 3.0), contact(7.0, 8.0, 6.0)];
        match_contacts(&mut c, 2, &pr);
        let starts: Vec<f64> = c.iter().map(|c| c.start_s).collect();
        assert_eq!(starts, vec![1.0, 7.0]);
    }

    #[test]
    fn the_grasp_without_contact_is_found_by_timing() {
        // Three grasps over 0..9 s (slots centred 1.5, 4.5, 7.5); contacts at 1.4 and 7.7.
        assert_eq!(likely_missing(&[1.4, 7.7], 3, 0.0, 9.0), vec![1]);
        assert_eq!(likely_missing(&[4.4, 7.7], 3, 0.0, 9.0), vec![0]);
        assert_eq!(likely_missing(&[], 2, 0.0, 9.0), vec![0, 1]);
        assert!(likely_missing(&[1.0, 2.0], 2, 0.0, 9.0).is_empty());
    }

    #[test]
    fn settings_are_checked_and_old_mapping_fields_still_load() {
        assert!(ContactParams::default().check().is_ok());
        assert!(ContactParams { on: 0.02, off: 0.03, ..Default::default() }.check().is_err());
        assert!(ContactParams { on_noise: 2.0, off_noise: 3.0, ..Default::default() }.check().is_err());
        assert!(ContactParams { sum_on: 0.5, ..Default::default() }.check().is_err());
        assert!(ContactParams { end_fraction: 1.0, ..Default::default() }.check().is_err());
        let old: ContactParams = serde_json::from_str(
            r#"{"on": 0.08, "off": 0.05, "min_contact_ms": 150.0, "min_gap_ms": 100.0, "release_ms": 300.0, "approach_ms": 400.0}"#,
        )
        .expect("an old mapping's contact settings load");
        assert_eq!(old.on, 0.08);
        assert_eq!(old.sum_on, ContactParams::default().sum_on);
        assert!(serde_json::from_str::<ContactParams>(r#"{"onn": 0.08}"#).is_err());
    }
}
