//! Timing of recorded frames: what the timestamps of a demonstration say about
//! its sampling, shared by importers, contact detection and exporters.
//!
//! # Gaps
//! Real drivers pause: a glove may stop sending for up to a second every second
//! or two, so that a quarter to a half of the time is missing while the median
//! frame period still looks perfect. A **gap** is a step between two recorded
//! frames longer than [`GapParams::factor`] times the median period (and at
//! least [`GapParams::min_gap_ms`]). The default factor, [`GAP_FACTOR`] (3,
//! the same that splits features into [`contiguous_runs`]), keeps a single
//! skipped frame (a step of twice the period, which the thesis's 100 Hz capture
//! had now and then) and ordinary jitter out; three or more skipped frames in
//! a row are a gap. The time a gap misses is its step minus one
//! median period (the frame that should have come first would have been there).
//! [`gaps`] lists them; [`GapReport`] sums them up for a recording.

use serde::{Deserialize, Serialize};

/// The median of the positive steps between timestamps, in seconds (`None`
/// with fewer than two frames or when every step is zero).
pub fn median_period(ts: &[f64]) -> Option<f64> {
    let mut d: Vec<f64> = ts.windows(2).map(|w| w[1] - w[0]).filter(|d| *d > 0.0).collect();
    if d.is_empty() {
        return None;
    }
    d.sort_by(f64::total_cmp);
    Some(d[d.len() / 2])
}

/// A step between two frames longer than this many median periods is a gap in
/// the stream (a driver pause, a dropped connection), not irregular sampling:
/// the thesis's 100 Hz capture skipped single frames (a step of 2 periods),
/// which stay inside a run.
pub const GAP_FACTOR: f64 = 3.0;

/// The runs of frames without a gap between them, as `start..end` ranges that
/// cover every frame in order (one run without gaps; none without frames).
pub fn contiguous_runs(ts: &[f64]) -> Vec<std::ops::Range<usize>> {
    if ts.is_empty() {
        return Vec::new();
    }
    let Some(p) = median_period(ts) else { return vec![0..ts.len()] };
    let mut runs = Vec::new();
    let mut start = 0;
    for k in 1..ts.len() {
        if ts[k] - ts[k - 1] > GAP_FACTOR * p {
            runs.push(start..k);
            start = k;
        }
    }
    runs.push(start..ts.len());
    runs
}

/// The frames of missing time before each frame: for a gap (a step over
/// [`GAP_FACTOR`] median periods, as [`contiguous_runs`] splits), the step in
/// median periods less one, rounded, and at most `max_s` seconds of them (a
/// clock jump is not hours of silence). Empty when no frame has any, so that
/// recordings without gaps cost nothing.
pub fn missing_frames(ts: &[f64], max_s: f64) -> Vec<usize> {
    let Some(p) = median_period(ts) else { return Vec::new() };
    let mut out = vec![0; ts.len()];
    let mut any = false;
    for k in 1..ts.len() {
        out[k] = missing_in_step(ts[k] - ts[k - 1], p, max_s);
        any |= out[k] > 0;
    }
    if any {
        out
    } else {
        Vec::new()
    }
}

/// The frames of missing time in one step of `step` seconds between two
/// frames of a stream with frame period `period`: none unless the step is a
/// gap (over [`GAP_FACTOR`] periods), else the step in periods less one,
/// rounded, and at most `max_s` seconds of them. The rule of
/// [`missing_frames`], for a stream seen one frame at a time.
pub fn missing_in_step(step: f64, period: f64, max_s: f64) -> usize {
    if !(period > 0.0 && period.is_finite() && step > GAP_FACTOR * period) {
        return 0;
    }
    let cap = (max_s / period).round().max(0.0) as usize;
    ((step / period).round() as usize).saturating_sub(1).min(cap)
}

/// Recorded time of frame `frame` in seconds from the first frame, as shown
/// to people and used in scores (never frame index x nominal period, which is
/// wrong on data with gaps). Past the last frame: the last time plus median
/// periods (or `nominal_period` with fewer than two frames).
pub fn frame_time(ts: &[f64], frame: usize, nominal_period: f64) -> f64 {
    let Some(&t0) = ts.first() else { return frame as f64 * nominal_period };
    match ts.get(frame) {
        Some(t) => t - t0,
        None => {
            let last = ts.len() - 1;
            let p = median_period(ts).unwrap_or(nominal_period);
            ts[last] - t0 + (frame - last) as f64 * p
        }
    }
}

/// The recorded span of frames `start..=end` in seconds from the first frame:
/// the start of the first frame to the start of the frame after the last.
pub fn span_times(ts: &[f64], start: usize, end: usize, nominal_period: f64) -> (f64, f64) {
    (frame_time(ts, start, nominal_period), frame_time(ts, end + 1, nominal_period))
}

/// The default [`GapParams::factor`].
pub const DEFAULT_GAP_FACTOR: f64 = GAP_FACTOR;

/// When a step between two frames is a gap.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GapParams {
    /// A step longer than this many median periods is a gap (default [`GAP_FACTOR`], 3).
    pub factor: f64,
    /// ... and at least this long, in milliseconds (default 0: the factor alone decides).
    pub min_gap_ms: f64,
}

impl Default for GapParams {
    fn default() -> Self {
        Self { factor: DEFAULT_GAP_FACTOR, min_gap_ms: 0.0 }
    }
}

impl GapParams {
    /// Checks the factor is above 1 and the minimum a non-negative time.
    pub fn check(&self) -> Result<(), String> {
        if !(self.factor.is_finite() && self.factor > 1.0) {
            return Err(format!(
                "the gap factor must be a number above 1 (times the median frame period), got {}",
                self.factor
            ));
        }
        if !(self.min_gap_ms.is_finite() && self.min_gap_ms >= 0.0) {
            return Err(format!("the shortest gap must be a non-negative number of ms, got {}", self.min_gap_ms));
        }
        Ok(())
    }

    /// The step (seconds) above which a step is a gap, for a median period.
    pub fn threshold_s(&self, median_period_s: f64) -> f64 {
        (self.factor * median_period_s).max(self.min_gap_ms / 1000.0)
    }
}

/// One gap: frames `before` and `before + 1` are further apart than the threshold.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Gap {
    /// The last frame before the gap (0-based); the next frame is `before + 1`.
    pub before: usize,
    /// The timestamp of frame `before` (seconds).
    pub start_s: f64,
    /// The timestamp of frame `before + 1` (seconds).
    pub end_s: f64,
    /// The time missing: the step minus one median period (seconds).
    pub missing_s: f64,
}

/// The gaps of a recording's timestamps (non-decreasing seconds), in order.
/// Empty with fewer than two frames or no positive step (no median period).
pub fn gaps(timestamps: &[f64], params: &GapParams) -> Vec<Gap> {
    let Some(period) = median_period(timestamps) else {
        return Vec::new();
    };
    let threshold = params.threshold_s(period);
    timestamps
        .windows(2)
        .enumerate()
        .filter(|(_, w)| w[1] - w[0] > threshold)
        .map(|(i, w)| Gap { before: i, start_s: w[0], end_s: w[1], missing_s: w[1] - w[0] - period })
        .collect()
}

/// The gaps of one recording summed up, as `import csv` reports them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GapReport {
    /// The gaps, in order.
    pub gaps: Vec<Gap>,
    /// The median frame period (seconds), if any step is positive.
    pub median_period_s: Option<f64>,
    /// From the first to the last timestamp (seconds).
    pub duration_s: f64,
    /// The sum of the gaps' missing time (seconds).
    pub missing_s: f64,
    /// The longest gap's missing time (seconds; 0 without gaps).
    pub longest_s: f64,
    /// `missing_s / duration_s` (0 for a recording without duration).
    pub fraction_missing: f64,
}

impl GapReport {
    /// The report of a recording's timestamps.
    pub fn of(timestamps: &[f64], params: &GapParams) -> Self {
        let gaps = gaps(timestamps, params);
        let duration_s = match (timestamps.first(), timestamps.last()) {
            (Some(a), Some(b)) => b - a,
            _ => 0.0,
        };
        let missing_s: f64 = gaps.iter().map(|g| g.missing_s).sum();
        let longest_s = gaps.iter().map(|g| g.missing_s).fold(0.0, f64::max);
        let fraction_missing = if duration_s > 0.0 { missing_s / duration_s } else { 0.0 };
        Self { gaps, median_period_s: median_period(timestamps), duration_s, missing_s, longest_s, fraction_missing }
    }

    /// The number of gaps.
    pub fn count(&self) -> usize {
        self.gaps.len()
    }

    /// One line for people, e.g. `3 gaps, 1.20 s missing (25.0 % of 4.80 s), longest 0.60 s at 2.10 s`,
    /// or `no gaps`.
    pub fn summary(&self) -> String {
        if self.gaps.is_empty() {
            return "no gaps".into();
        }
        let longest = self.gaps.iter().max_by(|a, b| a.missing_s.total_cmp(&b.missing_s));
        let at = longest.map_or(0.0, |g| g.start_s);
        format!(
            "{} gap{}, {:.2} s missing ({:.1} % of {:.2} s), longest {:.2} s at {:.2} s",
            self.gaps.len(),
            if self.gaps.len() == 1 { "" } else { "s" },
            self.missing_s,
            100.0 * self.fraction_missing,
            self.duration_s,
            self.longest_s,
            at
        )
    }
}

/// What [`spread_repeated`] did to a recording's timestamps.
#[derive(Debug, Clone, PartialEq)]
pub struct Spread {
    /// Runs of two or more frames that shared one timestamp.
    pub runs: usize,
    /// Frames in those runs.
    pub frames: usize,
    /// The longest run.
    pub longest: usize,
    /// The frame period the runs were spread at (seconds): the median, over
    /// frames, of each run's time since the previous stamp per frame of it.
    pub period_s: f64,
}

impl Spread {
    /// One line for an import report.
    pub fn note(&self) -> String {
        format!(
            "{} frames in {} runs (up to {}) shared a timestamp (a logger stamping each packet of samples when it \
             arrived): spread {:.2} ms apart, each run ending at its stamp, times counted from the first sample",
            self.frames,
            self.runs,
            self.longest,
            self.period_s * 1000.0
        )
    }
}

/// Gives frames that share a timestamp times of their own. A logger that
/// stamps each USB or serial packet on arrival writes one time for the
/// several samples in it (runs of 2-4 equal times at 100 Hz), and a clock of
/// coarse resolution repeats a time now and then; the median step is then
/// zero or a packet's length, gaps are misjudged, and times map to the wrong
/// frames. Each run's frames are placed one typical period apart ending at
/// the run's stamp (the last sample arrived with the packet), and never
/// before the previous stamp, so a packet delivered after a pause keeps the
/// pause. The typical period is the median over runs of the time since the
/// previous stamp divided by the run's length (a median over frames). The
/// first run has no previous stamp to bound it; once it is back-dated too,
/// every time is moved so that the first frame keeps its time: times then
/// count from the first sample as it was taken, not from the first packet's
/// arrival (annotations of the recording count from its first sample).
/// Returns `None` (and changes nothing) when no time repeats, or when every
/// frame has the same time.
pub fn spread_repeated(ts: &mut [f64]) -> Option<Spread> {
    // Runs as (start, length).
    let mut runs: Vec<(usize, usize)> = Vec::new();
    let mut i = 0;
    while i < ts.len() {
        let mut j = i + 1;
        while j < ts.len() && ts[j] == ts[i] {
            j += 1;
        }
        runs.push((i, j - i));
        i = j;
    }
    if runs.len() < 2 || runs.iter().all(|r| r.1 == 1) {
        return None;
    }
    // The median over frames (each run's period counted once per frame of it).
    let mut per: Vec<(f64, usize)> =
        runs.windows(2).map(|w| ((ts[w[1].0] - ts[w[0].0]) / w[1].1 as f64, w[1].1)).filter(|p| p.0 > 0.0).collect();
    per.sort_by(|a, b| a.0.total_cmp(&b.0));
    let half = per.iter().map(|p| p.1).sum::<usize>().div_ceil(2);
    let mut seen = 0;
    let period = per
        .iter()
        .find(|p| {
            seen += p.1;
            seen >= half
        })?
        .0;
    let mut out = Spread { runs: 0, frames: 0, longest: 0, period_s: period };
    let first = ts[0];
    // Each run is bounded by the last stamp of the run before it: later runs
    // first, so that stamp is read before its own run is spread.
    for r in (0..runs.len()).rev() {
        let (start, k) = runs[r];
        if k < 2 {
            continue;
        }
        out.runs += 1;
        out.frames += k;
        out.longest = out.longest.max(k);
        let stamp = ts[start];
        let prev = (r > 0).then(|| ts[runs[r - 1].0 + runs[r - 1].1 - 1]);
        for (m, t) in ts[start..start + k].iter_mut().enumerate() {
            let back = (k - 1 - m) as f64;
            let dated = stamp - back * period;
            *t = match prev {
                Some(p) => dated.max(p + (stamp - p) * (m + 1) as f64 / k as f64),
                None => dated,
            };
        }
    }
    let shift = first - ts[0];
    for t in ts.iter_mut() {
        *t += shift;
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn repeated_stamps_are_spread_within_their_packet_and_keep_a_pause() {
        // Packets of 3 samples at 100 Hz stamped on arrival, a 0.5 s pause before the fourth.
        let mut ts = vec![0.0, 0.0, 0.0, 0.03, 0.03, 0.03, 0.06, 0.06, 0.06, 0.56, 0.56, 0.56, 0.59];
        let sp = spread_repeated(&mut ts).expect("repeats");
        assert_eq!((sp.runs, sp.frames, sp.longest), (4, 12, 3));
        assert!((sp.period_s - 0.01).abs() < 1e-12);
        // Every packet ends at its stamp, 10 ms apart, the pause kept; then
        // all 20 ms later, so the first frame keeps its time.
        let want = [0.0, 0.01, 0.02, 0.03, 0.04, 0.05, 0.06, 0.07, 0.08, 0.56, 0.57, 0.58, 0.61];
        for (i, (a, b)) in ts.iter().zip(&want).enumerate() {
            assert!((a - b).abs() < 1e-9, "frame {i}: {a} vs {b}");
        }
        assert!(ts.windows(2).all(|w| w[1] > w[0]), "{ts:?}");
        // The pause is still a pause.
        assert!(gaps(&ts, &GapParams::default()).iter().any(|g| g.end_s - g.start_s > 0.4));
        // Nothing repeats: nothing changes.
        let mut plain = vec![0.0, 0.01, 0.02];
        assert!(spread_repeated(&mut plain).is_none());
        assert_eq!(plain, [0.0, 0.01, 0.02]);
        let mut same = vec![1.0; 4];
        assert!(spread_repeated(&mut same).is_none());
    }

    #[test]
    fn median_of_steps_ignores_repeats() {
        assert_eq!(median_period(&[0.0, 0.01, 0.01, 0.02, 0.05]), Some(0.01));
        assert_eq!(median_period(&[1.0]), None);
        assert_eq!(median_period(&[1.0, 1.0]), None);
    }

    #[test]
    fn runs_split_at_gaps_not_at_skipped_frames() {
        let ts = [0.0, 0.01, 0.03, 0.04, 0.5, 0.51, 0.52];
        assert_eq!(contiguous_runs(&ts), vec![0..4, 4..7]);
        assert_eq!(contiguous_runs(&[0.0]), vec![0..1]);
        assert!(contiguous_runs(&[]).is_empty());
    }

    #[test]
    fn missing_frames_count_a_gap_in_median_periods_up_to_a_cap() {
        // 10 ms frames, a step of 0.5 s before frame 4 and one of 20 ms
        // (a skipped frame: not a gap) before frame 6.
        let ts = [0.0, 0.01, 0.02, 0.03, 0.53, 0.54, 0.56, 0.57];
        let m = missing_frames(&ts, 5.0);
        assert_eq!(m, vec![0, 0, 0, 0, 49, 0, 0, 0]);
        assert_eq!(missing_frames(&ts, 0.2)[4], 20);
        // No gap: nothing to allocate.
        assert!(missing_frames(&[0.0, 0.01, 0.02, 0.04], 5.0).is_empty());
        assert!(missing_frames(&[], 5.0).is_empty());
    }

    #[test]
    fn frame_times_are_recorded_times_across_a_gap() {
        let ts = [10.0, 10.01, 10.02, 10.9, 10.91];
        assert!((frame_time(&ts, 3, 0.01) - 0.9).abs() < 1e-12);
        let (a, b) = span_times(&ts, 2, 4, 0.01);
        assert!((a - 0.02).abs() < 1e-12 && (b - 0.92).abs() < 1e-9, "{a} {b}");
        assert!((frame_time(&[], 3, 0.01) - 0.03).abs() < 1e-12);
    }

    #[test]
    fn gaps_are_steps_well_above_the_median_and_a_skipped_frame_is_not_one() {
        // 10 ms frames; one skipped frame at 0.03 -> 0.05 (2x: not a gap); a 0.5 s
        // pause after 0.09; a 40 ms step (4x: a gap) after 0.66.
        let mut ts = vec![0.0, 0.01, 0.02, 0.03, 0.05, 0.06, 0.07, 0.08, 0.09];
        ts.extend((0..8).map(|k| 0.59 + 0.01 * k as f64));
        ts.push(0.70);
        ts.push(0.71);
        let g = gaps(&ts, &GapParams::default());
        assert_eq!(g.len(), 2, "{g:?}");
        assert_eq!(g[0].before, 8);
        assert!((g[0].missing_s - 0.49).abs() < 1e-9);
        assert_eq!(g[1].before, 16);
        assert!((g[1].missing_s - 0.03).abs() < 1e-9);
        let r = GapReport::of(&ts, &GapParams::default());
        assert_eq!(r.count(), 2);
        assert!((r.missing_s - 0.52).abs() < 1e-9);
        assert!((r.longest_s - 0.49).abs() < 1e-9);
        assert!((r.fraction_missing - 0.52 / 0.71).abs() < 1e-9);
        assert_eq!(r.summary(), "2 gaps, 0.52 s missing (73.2 % of 0.71 s), longest 0.49 s at 0.09 s");
        // A larger factor or an absolute minimum leaves only the pause.
        assert_eq!(gaps(&ts, &GapParams { factor: 5.0, min_gap_ms: 0.0 }).len(), 1);
        assert_eq!(gaps(&ts, &GapParams { factor: 3.0, min_gap_ms: 100.0 }).len(), 1);
        // The gaps split the frames where `contiguous_runs` does.
        let runs = contiguous_runs(&ts);
        assert_eq!(runs.len(), g.len() + 1);
        for (run, gap) in runs.iter().zip(&g) {
            assert_eq!(run.end, gap.before + 1);
        }
        assert!(gaps(&[0.0], &GapParams::default()).is_empty());
        assert_eq!(GapReport::of(&[0.0, 0.01], &GapParams::default()).summary(), "no gaps");
        assert!(GapParams { factor: 1.0, min_gap_ms: 0.0 }.check().is_err());
        assert!(GapParams::default().check().is_ok());
    }
}
