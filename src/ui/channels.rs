//! Plots of chosen channels under the timeline (issue 4, item 5): the
//! calibrated joint angles and tactile pads the user picks from the session's
//! device profile, drawn with egui_plot on the timeline's time axis.
//!
//! The plots share the timeline's [`TimeView`]: the view sets their x range
//! every frame, and panning or zooming a plot pushes [`Command::SetView`], so
//! timeline and plots always show the same window. The current frame is a
//! vertical line, and a click seeks.
//!
//! An hour of data plots fast because nothing is drawn per frame of data:
//! every channel keeps an [`Envelope`], a min/max pyramid over blocks of 2^k
//! frames built once, and each pixel column of the plot asks it for the
//! minimum and maximum of its frames in O(log n) ([`envelope_columns`]). One
//! filled band with its two edges is drawn per channel, one point per column.

use egui::{Color32, Stroke};
use egui_plot::{Corner, FilledArea, Legend, Plot, VLine};

use crate::data::{ChannelKind, DeviceProfile, Demonstration};

use super::commands::Command;
use super::loaded::LoadedSession;
use super::timeline::{format_time, TimeAxis, TimeView};

/// The height of one plot, in points.
pub const PLOT_HEIGHT: f32 = 96.0;

/// The channels shown before the user picks any: one finger flexion and the
/// pad under it, so a fresh window shows what the plots are for.
const DEFAULT_CHANNELS: [&str; 2] = ["index_mpj", "tac_index_tip"];

/// Minimum and maximum of a series over blocks of 2^k samples, for every k:
/// the min/max of any range of samples is a combination of O(log n) blocks.
/// Non-finite samples are ignored.
#[derive(Debug, Clone, PartialEq)]
pub struct Envelope {
    /// Level k: per block of 2^k samples, (minimum, maximum); level 0 is the
    /// series itself. A block with no finite sample holds (+inf, -inf).
    levels: Vec<(Vec<f32>, Vec<f32>)>,
}

impl Envelope {
    /// Builds the pyramid of a series (O(n) time, about 4n floats of memory).
    pub fn new(values: &[f32]) -> Self {
        let lo: Vec<f32> = values.iter().map(|&v| if v.is_finite() { v } else { f32::INFINITY }).collect();
        let hi: Vec<f32> = values.iter().map(|&v| if v.is_finite() { v } else { f32::NEG_INFINITY }).collect();
        let mut levels = vec![(lo, hi)];
        while let Some((lo, hi)) = levels.last().filter(|(lo, _)| lo.len() > 1) {
            let next_lo = lo.chunks(2).map(|c| c.iter().copied().fold(f32::INFINITY, f32::min)).collect();
            let next_hi = hi.chunks(2).map(|c| c.iter().copied().fold(f32::NEG_INFINITY, f32::max)).collect();
            levels.push((next_lo, next_hi));
        }
        Self { levels }
    }

    /// The number of samples.
    pub fn len(&self) -> usize {
        self.levels.first().map_or(0, |(lo, _)| lo.len())
    }

    /// True without samples.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The minimum and maximum of samples `a..b` (clamped to the series);
    /// `None` when the range holds no finite sample.
    pub fn range(&self, a: usize, b: usize) -> Option<(f32, f32)> {
        let b = b.min(self.len());
        let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
        let mut i = a;
        while i < b {
            // The largest block that starts at i and ends inside the range.
            let mut k = 0;
            while k + 1 < self.levels.len() && i % (2 << k) == 0 && i + (2 << k) <= b {
                k += 1;
            }
            let (l, h) = &self.levels[k];
            lo = lo.min(l[i >> k]);
            hi = hi.max(h[i >> k]);
            i += 1 << k;
        }
        (lo <= hi).then_some((lo, hi))
    }
}

/// One channel's envelope in the visible window: per pixel column its centre
/// time, minimum and maximum (columns without data are left out).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Columns {
    /// Column centres in seconds.
    pub t: Vec<f64>,
    /// Minimum per column.
    pub lo: Vec<f64>,
    /// Maximum per column.
    pub hi: Vec<f64>,
}

/// The min/max envelope of a channel per pixel column of a view `columns`
/// pixels wide. A column covers the frames shown anywhere in its time span, so
/// a spike of one frame is never lost when zoomed out; zoomed in past one frame
/// per column, neighbouring columns repeat the frame they show. O(columns log n).
pub fn envelope_columns(env: &Envelope, axis: &TimeAxis, view: &TimeView, columns: usize) -> Columns {
    let mut out = Columns::default();
    if axis.is_empty() || env.is_empty() || columns == 0 {
        return out;
    }
    let duration = axis.duration();
    let step = view.span / columns as f64;
    for c in 0..columns {
        // Both edges from the column index, so neighbours share them exactly.
        let t0 = view.start + c as f64 * step;
        let t1 = view.start + (c + 1) as f64 * step;
        if t1 <= 0.0 || t0 >= duration {
            continue;
        }
        let first = axis.frame_at(t0);
        let last = axis.frame_at(t1);
        // Frames starting exactly at t1 belong to the next column.
        let end = if axis.frame_start(last) < t1 { last + 1 } else { last };
        if let Some((lo, hi)) = env.range(first, end.max(first + 1)) {
            out.t.push(t0 + step / 2.0);
            out.lo.push(lo as f64);
            out.hi.push(hi as f64);
        }
    }
    out
}

/// A channel's name as the picker and the legend show it.
pub fn channel_label(profile: &DeviceProfile, channel: usize) -> String {
    profile.channels.get(channel).map_or_else(|| format!("channel {channel}"), |c| c.name.clone())
}

struct Cached {
    demo: String,
    frames: usize,
    channel: usize,
    envelope: Envelope,
}

/// The panel's own state: the chosen channels and their envelopes for the
/// demonstration shown (rebuilt when it changes).
#[derive(Default)]
pub struct ChannelPanel {
    /// The profile channels shown, in the order picked; `None` until the first
    /// session is shown, when [`DEFAULT_CHANNELS`] are picked.
    chosen: Option<Vec<usize>>,
    cache: Vec<Cached>,
    /// The last frame's longest series (points) and plot width (pixel columns).
    last_points: (usize, usize),
}

impl ChannelPanel {
    /// The channels shown (profile indices).
    pub fn chosen(&self) -> &[usize] {
        self.chosen.as_deref().unwrap_or(&[])
    }

    /// Shows exactly these profile channels.
    pub fn set_chosen(&mut self, channels: Vec<usize>) {
        self.chosen = Some(channels);
    }

    /// The points of the longest series drawn in the last frame and the plots'
    /// width in pixel columns (the benchmark checks one bounds the other).
    pub fn last_points(&self) -> (usize, usize) {
        self.last_points
    }

    fn toggle(&mut self, channel: usize) {
        let chosen = self.chosen.get_or_insert_with(Vec::new);
        match chosen.iter().position(|&c| c == channel) {
            Some(k) => {
                chosen.remove(k);
            }
            None => chosen.push(channel),
        }
    }

    /// The envelope of `channel` in `demo`, built on first use.
    fn envelope(&mut self, loaded: &LoadedSession, demo: &Demonstration, channel: usize) -> &Envelope {
        let frames = demo.frame_count();
        let k = match self.cache.iter().position(|e| e.channel == channel && e.frames == frames && e.demo == demo.id) {
            Some(k) => k,
            None => {
                let envelope = Envelope::new(&loaded.channel_values(demo, channel));
                self.cache.push(Cached { demo: demo.id.clone(), frames, channel, envelope });
                self.cache.len() - 1
            }
        };
        &self.cache[k].envelope
    }

    /// Draws the picker and one plot per kind of chosen channel (angles in
    /// degrees, pads 0..1); pushes seeks and view changes.
    #[allow(clippy::too_many_arguments)]
    pub fn ui(
        &mut self,
        ui: &mut egui::Ui,
        loaded: &LoadedSession,
        demo: &Demonstration,
        axis: &TimeAxis,
        view: TimeView,
        frame: usize,
        commands: &mut Vec<Command>,
    ) {
        let profile = &loaded.session.profile;
        let chosen: Vec<usize> = self
            .chosen
            .get_or_insert_with(|| DEFAULT_CHANNELS.iter().filter_map(|n| profile.index_of(n)).collect())
            .iter()
            .copied()
            .filter(|&c| c < profile.channels.len())
            .collect();
        // Envelopes of channels no longer shown (or of another demonstration) go.
        self.cache.retain(|e| e.demo == demo.id && chosen.contains(&e.channel));

        ui.add_space(4.0);
        ui.horizontal(|ui| {
            ui.strong("Channels");
            let kinds: [(&str, fn(ChannelKind) -> bool); 2] =
                [("Joint angles", ChannelKind::is_angle), ("Tactile pads", |k| k == ChannelKind::TactilePad)];
            for (title, is_kind) in kinds {
                ui.menu_button(title, |ui| {
                    for (c, def) in profile.channels.iter().enumerate().filter(|(_, d)| is_kind(d.kind)) {
                        let mut on = chosen.contains(&c);
                        let masked = loaded.session.mask.masks_index(profile, c);
                        let text = if masked { format!("{} (masked)", def.name) } else { def.name.clone() };
                        if ui.checkbox(&mut on, text).changed() {
                            self.toggle(c);
                        }
                    }
                });
            }
            if chosen.is_empty() {
                ui.weak("none chosen");
            }
        });

        let t_frame = axis.frame_start(frame);
        let mut last_points = (0, 0);
        let is_pad = |c: &usize| profile.channels[*c].kind == ChannelKind::TactilePad;
        let angles: Vec<usize> = chosen.iter().copied().filter(|c| !is_pad(c)).collect();
        let pads: Vec<usize> = chosen.iter().copied().filter(is_pad).collect();
        for (name, unit, group) in [("angles", "deg", angles), ("pads", "0-1", pads)] {
            if group.is_empty() {
                continue;
            }
            // The envelopes exist before the plot borrows them.
            for &c in &group {
                self.envelope(loaded, demo, c);
            }
            let envelopes: Vec<(usize, &Envelope)> = group
                .iter()
                .filter_map(|&c| self.cache.iter().find(|e| e.channel == c).map(|e| (c, &e.envelope)))
                .collect();
            let response = Plot::new(("channel plot", name))
                .height(PLOT_HEIGHT)
                .legend(Legend::default().position(Corner::LeftTop))
                .allow_zoom([true, false])
                .allow_drag([true, false])
                .allow_scroll([true, false])
                .allow_boxed_zoom(false)
                .allow_double_click_reset(false)
                .auto_bounds([false, true])
                .y_axis_label(unit)
                .x_axis_formatter(|mark, _| format_time(mark.value, mark.step_size))
                .show(ui, |plot_ui| {
                    plot_ui.set_plot_bounds_x(view.start..=view.end());
                    let columns = plot_ui.response().rect.width().floor().max(0.0) as usize;
                    let mut points = (0, columns);
                    for (k, &(c, env)) in envelopes.iter().enumerate() {
                        let cols = envelope_columns(env, axis, &view, columns);
                        points.0 = cols.t.len().max(points.0);
                        let color = series_color(k);
                        plot_ui.add(
                            FilledArea::new(channel_label(profile, c), &cols.t, &cols.lo, &cols.hi)
                                .fill_color(color.gamma_multiply(0.35))
                                .stroke(Stroke::new(1.0, color)),
                        );
                    }
                    // The current frame, as the timeline's white bar.
                    plot_ui.vline(VLine::new("", t_frame).color(Color32::WHITE).width(1.5));
                    points
                });
            last_points = (last_points.0.max(response.inner.0), last_points.1.max(response.inner.1));
            let bounds = response.transform.bounds();
            let (x0, x1) = (bounds.min()[0], bounds.max()[0]);
            let tolerance = view.span * 1e-6;
            if x1 > x0 && ((x0 - view.start).abs() > tolerance || (x1 - view.end()).abs() > tolerance) {
                commands.push(Command::SetView(TimeView { start: x0, span: x1 - x0 }));
            }
            if response.response.clicked() {
                if let Some(pos) = response.response.interact_pointer_pos() {
                    let t = response.transform.value_from_position(pos).x;
                    commands.push(Command::Seek(t.clamp(0.0, axis.duration())));
                }
            }
        }
        self.last_points = last_points;
    }
}

/// Distinct colours for the series of one plot.
fn series_color(k: usize) -> Color32 {
    const COLORS: [Color32; 6] = [
        Color32::from_rgb(240, 170, 60),
        Color32::from_rgb(90, 180, 240),
        Color32::from_rgb(150, 220, 110),
        Color32::from_rgb(230, 110, 200),
        Color32::from_rgb(240, 230, 120),
        Color32::from_rgb(160, 140, 250),
    ];
    COLORS[k % COLORS.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn brute(values: &[f32], a: usize, b: usize) -> Option<(f32, f32)> {
        let v: Vec<f32> = values[a.min(values.len())..b.min(values.len())].iter().copied().filter(|x| x.is_finite()).collect();
        if v.is_empty() {
            None
        } else {
            Some((v.iter().copied().fold(f32::INFINITY, f32::min), v.iter().copied().fold(f32::NEG_INFINITY, f32::max)))
        }
    }

    #[test]
    fn envelope_ranges_match_a_scan() {
        // An odd length, a NaN and an all-NaN stretch exercise partial blocks and gaps.
        let mut values: Vec<f32> = (0..1037).map(|i| ((i * 7919) % 613) as f32 - 300.0).collect();
        values[5] = f32::NAN;
        for v in &mut values[600..640] {
            *v = f32::NAN;
        }
        let env = Envelope::new(&values);
        assert_eq!(env.len(), 1037);
        for (a, b) in [(0, 1037), (0, 1), (5, 6), (3, 900), (600, 640), (599, 641), (1000, 2000), (17, 17), (512, 1024)] {
            assert_eq!(env.range(a, b), brute(&values, a, b), "{a}..{b}");
        }
        for a in (0..1037).step_by(37) {
            for b in (a..1100).step_by(53) {
                assert_eq!(env.range(a, b), brute(&values, a, b), "{a}..{b}");
            }
        }
    }

    #[test]
    fn an_hour_plots_one_point_per_column_and_keeps_one_frame_spikes() {
        let n = 360_000;
        let ts: Vec<f64> = (0..n).map(|i| i as f64 * 0.01).collect();
        let axis = TimeAxis::new(&ts, 0.01);
        let mut values: Vec<f32> = (0..n).map(|i| (i as f32 * 0.001).sin()).collect();
        values[123_457] = 50.0; // one frame, 20.6 min in
        let env = Envelope::new(&values);
        let whole = TimeView::fit(axis.duration());
        let cols = envelope_columns(&env, &axis, &whole, 900);
        assert_eq!(cols.t.len(), 900);
        assert!(cols.t.windows(2).all(|w| w[0] < w[1]));
        assert_eq!(cols.hi.iter().filter(|&&h| h == 50.0).count(), 1, "the spike shows in exactly one column");
        // Zoomed to one second: 100 frames over 900 columns, each column one frame.
        let second = TimeView { start: 1234.5, span: 1.0 };
        let cols = envelope_columns(&env, &axis, &second, 900);
        assert_eq!(cols.t.len(), 900);
        for (k, (&lo, &hi)) in cols.lo.iter().zip(&cols.hi).enumerate() {
            let f = axis.frame_at(cols.t[k]);
            assert!(lo <= values[f] as f64 + 1e-6 && hi >= values[f] as f64 - 1e-6, "column {k}");
            assert!(hi - lo < 0.01, "one or two frames per column: {lo}..{hi}");
        }
    }

    #[test]
    fn columns_past_the_end_are_left_out() {
        let axis = TimeAxis::new(&[0.0, 0.01, 0.02, 0.03], 0.01);
        let env = Envelope::new(&[1.0, 2.0, 3.0, 4.0]);
        let cols = envelope_columns(&env, &axis, &TimeView { start: 0.0, span: 0.08 }, 8);
        assert_eq!(cols.t.len(), 4);
        assert_eq!(cols.lo, vec![1.0, 2.0, 3.0, 4.0]);
        assert!(envelope_columns(&env, &axis, &TimeView { start: 0.0, span: 0.08 }, 0).t.is_empty());
    }
}
