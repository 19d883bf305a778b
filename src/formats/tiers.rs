//! Named label tiers and the clock that maps frames to seconds, shared by
//! the EAF and TextGrid formats.

use crate::model::Segment;

/// One named tier of labelled segments (a reference, a hypothesis, a
/// ground truth...), in frames.
#[derive(Debug, Clone, PartialEq)]
pub struct Tier {
    /// The tier's name, as ELAN and Praat show it.
    pub name: String,
    /// The segments in time order.
    pub segments: Vec<Segment>,
    /// Labelled intervals of the file that cover no frame of the recording
    /// (inside one of its gaps, or shorter than half a frame), described for
    /// a note: an annotation made on video stays valid where the glove
    /// stream paused, so they are left out rather than refused.
    pub left_out: Vec<String>,
}

impl Tier {
    /// A tier from a name and segments.
    pub fn new(name: impl Into<String>, segments: Vec<Segment>) -> Self {
        Self { name: name.into(), segments, left_out: Vec::new() }
    }
}

/// How frames map to times.
#[derive(Debug, Clone, PartialEq)]
enum Clock {
    /// Frame `f` starts at `f * period`.
    Period(f64),
    /// Frame `f` starts at `stamps[f]`; past the last stamp the last
    /// interval repeats.
    Stamps(Vec<f64>),
}

/// Maps frames to seconds and back: a fixed period, or the frame
/// timestamps of a recording. Frame `f` spans `[start(f), start(f + 1))`.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameClock(Clock);

impl FrameClock {
    /// A clock with a fixed frame period in seconds; `None` unless it is
    /// finite and positive.
    pub fn from_period(secs: f64) -> Option<Self> {
        (secs.is_finite() && secs > 0.0).then_some(Self(Clock::Period(secs)))
    }

    /// A clock from frame timestamps in seconds; `None` unless there are at
    /// least two, all finite and strictly increasing (the last frame lasts as
    /// long as the one before it).
    pub fn from_timestamps(stamps: Vec<f64>) -> Option<Self> {
        let ok = stamps.len() >= 2 && stamps.iter().all(|t| t.is_finite()) && stamps.windows(2).all(|w| w[1] > w[0]);
        ok.then_some(Self(Clock::Stamps(stamps)))
    }

    /// The time at which frame `f` starts.
    pub fn frame_start(&self, f: usize) -> f64 {
        match &self.0 {
            Clock::Period(p) => f as f64 * p,
            Clock::Stamps(s) => match s.get(f) {
                Some(t) => *t,
                None => {
                    let n = s.len();
                    let dt = s[n - 1] - s[n - 2];
                    s[n - 1] + (f + 1 - n) as f64 * dt
                }
            },
        }
    }

    /// The time at which frame `f` ends (the start of frame `f + 1`).
    pub fn frame_end(&self, f: usize) -> f64 {
        self.frame_start(f.saturating_add(1))
    }

    /// The start and end times of a segment.
    pub fn segment_times(&self, s: &Segment) -> (f64, f64) {
        (self.frame_start(s.start), self.frame_end(s.end))
    }

    /// The frame boundary nearest to a time: `b` such that
    /// `frame_start(b)` is closest to `t`.
    pub fn nearest_boundary(&self, t: f64) -> usize {
        match &self.0 {
            Clock::Period(p) => round_index(t / p),
            Clock::Stamps(s) => {
                let n = s.len();
                let last = s[n - 1] + (s[n - 1] - s[n - 2]);
                if t >= last {
                    return n.saturating_add(round_index((t - last) / (s[n - 1] - s[n - 2])));
                }
                // The first stamp at or after t, then the nearer of it and the one before.
                let i = s.partition_point(|x| *x < t);
                let after = if i < n { s[i] } else { last };
                if i > 0 && t - s[i - 1] <= after - t {
                    i - 1
                } else {
                    i
                }
            }
        }
    }

    /// The frames `first..=last` covered by `[start, end)`, each end taken to
    /// its nearest frame boundary; `None` when that leaves no frame.
    pub fn frames_of(&self, start: f64, end: f64) -> Option<(usize, usize)> {
        let first = self.nearest_boundary(start);
        let past = self.nearest_boundary(end);
        (past > first).then(|| (first, past - 1))
    }
}

/// `x` rounded to a non-negative index (saturating, NaN to 0).
fn round_index(x: f64) -> usize {
    if x.is_nan() || x <= 0.0 {
        0
    } else {
        x.round().min(usize::MAX as f64) as usize
    }
}
