//! Time on the app's one time axis: [`TimeAxis`] maps frames to seconds
//! (frames may be skipped, so times come from the timestamps) and
//! [`TimeView`] is the visible window, whose pan and zoom return a new view
//! (as Rerun's time ruler does). Pure, shared by the timeline, the channel
//! plots and the reducer.

/// The shortest visible span, in seconds (a few frames).
pub const MIN_SPAN: f64 = 0.05;

/// The time of every frame of one demonstration, relative to its first frame.
#[derive(Debug, Clone, PartialEq)]
pub struct TimeAxis {
    /// Seconds since the first frame, one per frame, non-decreasing.
    times: Vec<f64>,
    /// The nominal frame period, for the end of the last frame.
    period: f64,
    /// The first frame's absolute timestamp (for [`TimeAxis::extend`]).
    origin: f64,
}

impl TimeAxis {
    /// An axis from absolute timestamps; `period` is the nominal frame period.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    pub fn new(timestamps: &[f64], period: f64) -> Self {
        let t0 = timestamps.first().copied().unwrap_or(0.0);
        let period = if period.is_finite() && period > 0.0 { period } else { 0.01 };
        let mut times: Vec<f64> = timestamps.iter().map(|t| t - t0).collect();
        // Guard the binary searches against a recording whose clock went back
        // (or holds a NaN: the negated comparison catches it).
        for i in 1..times.len() {
            if !(times[i] >= times[i - 1]) {
                times[i] = times[i - 1];
            }
        }
        Self { times, period, origin: t0 }
    }

    /// Appends frames at these absolute timestamps (on the clock of
    /// [`TimeAxis::new`]'s): a live recording's axis grows chunk by chunk
    /// without being rebuilt.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    pub fn extend(&mut self, timestamps: &[f64]) {
        if self.times.is_empty() {
            if let Some(&t0) = timestamps.first() {
                self.origin = t0;
            }
        }
        for &t in timestamps {
            let rel = t - self.origin;
            // The same guard as `new`: never earlier than the frame before.
            let rel = match self.times.last() {
                Some(&last) if !(rel >= last) => last,
                _ => rel,
            };
            self.times.push(rel);
        }
    }

    /// Number of frames.
    pub fn len(&self) -> usize {
        self.times.len()
    }

    /// True without frames.
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }

    /// The nominal frame period in seconds.
    pub fn period(&self) -> f64 {
        self.period
    }

    /// When frame `f` starts.
    pub fn frame_start(&self, f: usize) -> f64 {
        match self.times.get(f) {
            Some(&t) => t,
            None => self.duration(),
        }
    }

    /// When frame `f` ends: where the next frame starts.
    pub fn frame_end(&self, f: usize) -> f64 {
        match self.times.get(f + 1) {
            Some(&t) => t,
            None => self.times.last().map_or(0.0, |t| t + self.period),
        }
    }

    /// The length of the recording.
    pub fn duration(&self) -> f64 {
        self.times.last().map_or(0.0, |t| t + self.period)
    }

    /// The frame shown at time `t`: the last one starting at or before it.
    pub fn frame_at(&self, t: f64) -> usize {
        if self.times.is_empty() {
            return 0;
        }
        let after = self.times.partition_point(|&x| x <= t);
        after.saturating_sub(1).min(self.times.len() - 1)
    }
}

/// The visible window of the timeline in seconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimeView {
    /// The time at the left edge.
    pub start: f64,
    /// The visible span.
    pub span: f64,
}

impl TimeView {
    /// The whole recording.
    pub fn fit(duration: f64) -> Self {
        Self { start: 0.0, span: duration.max(MIN_SPAN) }
    }

    /// The time at the right edge.
    pub fn end(&self) -> f64 {
        self.start + self.span
    }

    /// The x coordinate of time `t` in a strip `[left, left + width]`.
    pub fn x_of(&self, t: f64, left: f32, width: f32) -> f32 {
        left + ((t - self.start) / self.span * width as f64) as f32
    }

    /// The time at x coordinate `x` in a strip `[left, left + width]`.
    pub fn time_at(&self, x: f32, left: f32, width: f32) -> f64 {
        self.start + (x - left) as f64 / (width.max(1.0) as f64) * self.span
    }

    /// Zoomed in by `factor` (> 1 zooms in), keeping `anchor` where it is on screen.
    pub fn zoomed(&self, factor: f64, anchor: f64) -> Self {
        if !(factor.is_finite() && factor > 0.0) {
            return *self;
        }
        let span = (self.span / factor).max(MIN_SPAN);
        let frac = (anchor - self.start) / self.span;
        Self { start: anchor - frac * span, span }
    }

    /// Moved later by `dt` seconds.
    pub fn panned(&self, dt: f64) -> Self {
        Self { start: self.start + dt, span: self.span }
    }

    /// Kept inside a recording of `duration`: never wider than it, never past its ends.
    pub fn clamped(&self, duration: f64) -> Self {
        let duration = duration.max(MIN_SPAN);
        let span = self.span.clamp(MIN_SPAN, duration);
        let start = self.start.clamp(0.0, duration - span);
        Self { start, span }
    }

    /// Scrolled just enough to show time `t` (for playback past the right edge).
    pub fn following(&self, t: f64) -> Self {
        if t < self.start {
            Self { start: t, span: self.span }
        } else if t > self.end() {
            Self { start: t - self.span * 0.1, span: self.span }
        } else {
            *self
        }
    }

    /// The ruler's tick step: the smallest "round" step at least `min_px` apart.
    pub fn tick_step(&self, width: f32, min_px: f32) -> f64 {
        const STEPS: [f64; 20] = [
            0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0, 15.0, 30.0, 60.0, 120.0, 300.0, 600.0, 900.0, 1800.0,
            3600.0, 7200.0,
        ];
        let px_per_s = width.max(1.0) as f64 / self.span;
        STEPS.iter().copied().find(|s| s * px_per_s >= min_px as f64).unwrap_or(14400.0)
    }

    /// The ruler's tick times inside the view, every `step` seconds.
    pub fn ticks(&self, step: f64) -> Vec<f64> {
        let first = (self.start / step).ceil() as i64;
        let last = (self.end() / step).floor() as i64;
        (first..=last).map(|k| k as f64 * step).collect()
    }
}

/// A typed time in seconds: "12.5", "12.5 s", or minutes and seconds
/// "1:02.5"; `None` when it is not one.
pub fn parse_time(text: &str) -> Option<f64> {
    let text = text.trim().trim_end_matches('s').trim();
    let t = match text.split_once(':') {
        Some((m, s)) => {
            let (m, s) = (m.trim().parse::<u64>().ok()?, s.trim().parse::<f64>().ok()?);
            (0.0..60.0).contains(&s).then_some(m as f64 * 60.0 + s)?
        }
        None => text.parse::<f64>().ok()?,
    };
    (t.is_finite() && t >= 0.0).then_some(t)
}

/// A ruler label: seconds with as many decimals as the step needs, minutes past a minute.
pub fn format_time(t: f64, step: f64) -> String {
    let decimals = if step >= 1.0 {
        0
    } else if step >= 0.1 {
        1
    } else {
        2
    };
    if t >= 60.0 {
        let m = (t / 60.0).floor();
        format!("{}:{:0w$.d$}", m as i64, t - m * 60.0, w = if decimals == 0 { 2 } else { 3 + decimals }, d = decimals)
    } else {
        format!("{t:.decimals$} s")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axis_maps_frames_and_times_with_skipped_frames() {
        // Frame 2 is missing from the clock: 0, 10, 30, 40 ms.
        let a = TimeAxis::new(&[1.0, 1.01, 1.03, 1.04], 0.01);
        assert_eq!(a.frame_at(0.0), 0);
        assert_eq!(a.frame_at(0.025), 1);
        assert_eq!(a.frame_at(a.frame_start(2)), 2);
        assert_eq!(a.frame_at(0.031), 2);
        assert_eq!(a.frame_at(99.0), 3);
        assert_eq!(a.frame_at(-1.0), 0);
        assert!((a.frame_end(1) - 0.03).abs() < 1e-12);
        assert!((a.duration() - 0.05).abs() < 1e-12);
    }

    #[test]
    fn zoom_keeps_the_anchor_in_place_and_pan_moves() {
        let v = TimeView { start: 10.0, span: 20.0 };
        let z = v.zoomed(2.0, 15.0);
        assert!((z.span - 10.0).abs() < 1e-12);
        let frac_before = (15.0 - v.start) / v.span;
        let frac_after = (15.0 - z.start) / z.span;
        assert!((frac_before - frac_after).abs() < 1e-12);
        assert_eq!(v.panned(3.0), TimeView { start: 13.0, span: 20.0 });
        assert_eq!(v.zoomed(f64::NAN, 1.0), v);
        assert_eq!(v.zoomed(1e9, 12.0).span, MIN_SPAN);
    }

    #[test]
    fn clamped_and_fit_views_stay_inside_the_recording() {
        let v = TimeView { start: -5.0, span: 100.0 }.clamped(30.0);
        assert_eq!(v, TimeView { start: 0.0, span: 30.0 });
        let v = TimeView { start: 25.0, span: 10.0 }.clamped(30.0);
        assert_eq!(v, TimeView { start: 20.0, span: 10.0 });
        assert_eq!(TimeView::fit(12.0), TimeView { start: 0.0, span: 12.0 });
        assert_eq!(TimeView::fit(0.0).span, MIN_SPAN);
        let f = TimeView { start: 0.0, span: 10.0 }.following(12.0);
        assert!(f.start <= 12.0 && f.end() >= 12.0);
    }

    #[test]
    fn ticks_are_round_and_far_enough_apart() {
        let v = TimeView { start: 0.3, span: 10.0 };
        let step = v.tick_step(1000.0, 70.0);
        assert_eq!(step, 1.0);
        assert_eq!(v.ticks(step), vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0]);
        let hour = TimeView { start: 0.0, span: 3600.0 };
        assert_eq!(hour.tick_step(1000.0, 70.0), 300.0);
        assert_eq!(format_time(2.5, 0.5), "2.5 s");
        assert_eq!(format_time(125.0, 5.0), "2:05");
    }

    #[test]
    fn typed_times_parse_as_seconds_or_minutes_and_seconds() {
        assert_eq!(parse_time("12.5"), Some(12.5));
        assert_eq!(parse_time(" 3 s "), Some(3.0));
        assert_eq!(parse_time("1:02.5"), Some(62.5));
        assert_eq!(parse_time("0:59"), Some(59.0));
        for bad in ["", "x", "-1", "1:75", "1:-2", "inf", "NaN"] {
            assert_eq!(parse_time(bad), None, "{bad}");
        }
    }
}
