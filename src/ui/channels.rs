//! Plots of chosen channels under the timeline (issue 4, item 5): the
//! calibrated joint angles and tactile pads the user picks from the session's
//! device profile, drawn with egui_plot on the timeline's time axis.
//!
//! The plots share the timeline's [`TimeView`]: the view sets their x range
//! every frame, and panning or zooming a plot pushes [`TimeCommand::SetView`], so
//! timeline and plots always show the same window. The current frame is a
//! vertical line, and a click seeks.
//!
//! An hour of data plots fast because nothing is drawn per frame of data:
//! every channel keeps an [`Envelope`], a min/max pyramid over blocks of 2^k
//! frames built once, and each pixel column of the plot asks it for the
//! minimum and maximum of its frames in O(log n) ([`column_frames`],
//! [`envelope_columns`]). One
//! filled band with its two edges is drawn per channel, one point per column.

use egui::{Color32, Stroke};
use egui_plot::{AxisHints, Corner, FilledArea, Legend, Plot, VLine};

use crate::data::{ChannelKind, Demonstration, DeviceProfile};

use crate::app::time::{format_time, TimeAxis, TimeView};
use crate::app::{Command, LoadedSession, TimeCommand};

/// The height of one plot, in points.
pub const PLOT_HEIGHT: f32 = 96.0;
/// The height of the picker row above the plots (with the panel's margins).
pub const PICKER_HEIGHT: f32 = 34.0;
/// The height one more plot takes in the panel (with the spacing).
pub const PLOT_SLOT: f32 = PLOT_HEIGHT + 8.0;

/// How many plots fit in `height` points of panel (with the picker row);
/// `None` when not even the picker row fits and the panel is left out
/// (small windows: the plots go before the timeline does).
pub fn plots_fitting(height: f32) -> Option<usize> {
    if height < PICKER_HEIGHT {
        None
    } else {
        Some(((height - PICKER_HEIGHT) / PLOT_SLOT).floor() as usize)
    }
}

/// The channels shown before the user picks any: one finger flexion and the
/// pad under it, so a fresh window shows what the plots are for.
const DEFAULT_CHANNELS: [&str; 2] = ["index_mpj", "tac_index_tip"];

/// Minimum and maximum of a series over blocks of 2^k samples, for every k:
/// the min/max of any range of samples is a combination of O(log n) blocks.
/// Non-finite samples are ignored.
#[derive(Debug, Clone, PartialEq)]
pub struct Envelope {
    /// Level k: per block of 2^k samples, [minimum, maximum] side by side (one
    /// cache line serves both); level 0 is the series itself. A block with no
    /// finite sample holds [+inf, -inf].
    levels: Vec<Vec<[f32; 2]>>,
}

/// Columns of at least this many frames are summed up from blocks of an
/// eighth of a column or less (see [`Envelope::range_coarse`]).
const COARSE_FRAMES: usize = 16;

impl Envelope {
    /// Builds the pyramid of a series (O(n) time, about 4n floats of memory).
    pub fn new(values: &[f32]) -> Self {
        let base: Vec<[f32; 2]> =
            values.iter().map(|&v| if v.is_finite() { [v, v] } else { [f32::INFINITY, f32::NEG_INFINITY] }).collect();
        let mut levels = vec![base];
        while let Some(last) = levels.last().filter(|l| l.len() > 1) {
            let next = last
                .chunks(2)
                .map(|c| c.iter().fold([f32::INFINITY, f32::NEG_INFINITY], |m, x| [m[0].min(x[0]), m[1].max(x[1])]))
                .collect();
            levels.push(next);
        }
        Self { levels }
    }

    /// Appends samples: only the blocks at the end change, so a live
    /// recording's envelope grows in O(new samples + log n) per chunk
    /// instead of being rebuilt. The result equals [`Self::new`] of the
    /// whole series.
    pub fn extend(&mut self, values: &[f32]) {
        if values.is_empty() {
            return;
        }
        if self.levels.is_empty() {
            *self = Self::new(values);
            return;
        }
        let mut from = self.levels[0].len();
        self.levels[0].extend(values.iter().map(|&v| {
            if v.is_finite() {
                [v, v]
            } else {
                [f32::INFINITY, f32::NEG_INFINITY]
            }
        }));
        let mut k = 1;
        while self.levels[k - 1].len() > 1 {
            if k == self.levels.len() {
                self.levels.push(Vec::new());
            }
            let (below, above) = self.levels.split_at_mut(k);
            let (below, level) = (&below[k - 1], &mut above[0]);
            // Blocks from the one holding the first new sample below are redone.
            let start = from / 2;
            level.truncate(start);
            level.extend(
                below[2 * start..].chunks(2).map(|c| {
                    c.iter().fold([f32::INFINITY, f32::NEG_INFINITY], |m, x| [m[0].min(x[0]), m[1].max(x[1])])
                }),
            );
            from = start;
            k += 1;
        }
    }

    /// The number of samples.
    pub fn len(&self) -> usize {
        self.levels.first().map_or(0, Vec::len)
    }

    /// True without samples.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The minimum and maximum of samples `a..b` (clamped to the series);
    /// `None` when the range holds no finite sample.
    pub fn range(&self, a: usize, b: usize) -> Option<(f32, f32)> {
        let b = b.min(self.len());
        let top = self.levels.len() - 1;
        let mut m = [f32::INFINITY, f32::NEG_INFINITY];
        let mut i = a;
        while i < b {
            // The largest block that starts at i (aligned: k <= trailing zeros of
            // i) and ends inside the range (2^k <= b - i), found in O(1).
            let aligned = if i == 0 { top } else { i.trailing_zeros() as usize };
            let fits = (b - i).ilog2() as usize;
            let k = aligned.min(fits).min(top);
            let x = self.levels[k][i >> k];
            m = [m[0].min(x[0]), m[1].max(x[1])];
            i += 1 << k;
        }
        (m[0] <= m[1]).then_some((m[0], m[1]))
    }

    /// Like [`Self::range`] for a long range, from the blocks of 2^k samples
    /// with 2^k at most an eighth of it that overlap it: contiguous in one level
    /// (one or two cache lines, where the exact sum visits two blocks on every
    /// level), at the price of reaching less than an eighth of the range past
    /// either end, a fraction of a pixel when the range is a column.
    pub fn range_coarse(&self, a: usize, b: usize) -> Option<(f32, f32)> {
        let b = b.min(self.len());
        if b <= a {
            return None;
        }
        let k = ((b - a) / 8).max(1).ilog2().min(self.levels.len() as u32 - 1) as usize;
        let m = self.levels[k][a >> k..=(b - 1) >> k]
            .iter()
            .fold([f32::INFINITY, f32::NEG_INFINITY], |m, x| [m[0].min(x[0]), m[1].max(x[1])]);
        (m[0] <= m[1]).then_some((m[0], m[1]))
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

/// The frames under each pixel column of a view `columns` pixels wide, found
/// once per view and width and shared by every channel plotted.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ColumnFrames {
    /// Column centres in seconds (columns past the recording are left out).
    pub t: Vec<f64>,
    /// Per column, the frames `a..b` shown anywhere in its time span.
    pub frames: Vec<(usize, usize)>,
}

/// The frame shown at time `t`, searching forwards from frame `from` (which
/// starts at or before `t`): galloping, so a sweep over increasing times costs
/// O(log gap) per step and stays in cache, where a binary search over an hour
/// of timestamps per column misses it.
fn frame_at_from(axis: &TimeAxis, from: usize, t: f64) -> usize {
    let n = axis.len();
    let (mut lo, mut step) = (from, 1);
    let mut hi = lo + 1;
    while hi < n && axis.frame_start(hi) <= t {
        lo = hi;
        step *= 2;
        hi = lo + step;
    }
    let mut hi = hi.min(n);
    while hi - lo > 1 {
        let mid = lo + (hi - lo) / 2;
        if axis.frame_start(mid) <= t {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

/// Which frames each pixel column of the view covers. A column covers every
/// frame shown anywhere in its time span, so a spike of one frame is never lost
/// when zoomed out; zoomed in past one frame per column, neighbouring columns
/// repeat the frame they show. O(columns log(frames per column)).
pub fn column_frames(axis: &TimeAxis, view: &TimeView, columns: usize) -> ColumnFrames {
    let mut out = ColumnFrames::default();
    if axis.is_empty() || columns == 0 {
        return out;
    }
    let duration = axis.duration();
    let step = view.span / columns as f64;
    // Both edges of a column from its index, so neighbours share them exactly;
    // the frame shown at an edge is found once and serves both its columns.
    let edge = |c: usize| view.start + c as f64 * step;
    let mut shown_at_left = axis.frame_at(edge(0));
    for c in 0..columns {
        let (t0, t1) = (edge(c), edge(c + 1));
        let first = shown_at_left;
        let last = frame_at_from(axis, first, t1);
        shown_at_left = last;
        if t1 <= 0.0 || t0 >= duration {
            continue;
        }
        // A frame starting exactly at t1 belongs to the next column.
        let end = if axis.frame_start(last) < t1 { last + 1 } else { last };
        out.t.push(t0 + step / 2.0);
        out.frames.push((first, end.max(first + 1)));
    }
    out
}

/// The min/max envelope of one channel over the columns: O(columns log n);
/// columns of many frames may reach a sub-pixel distance past their edges
/// ([`Envelope::range_coarse`]).
pub fn envelope_columns(env: &Envelope, columns: &ColumnFrames) -> Columns {
    let mut out = Columns::default();
    for (&t, &(a, b)) in columns.t.iter().zip(&columns.frames) {
        let m = if b - a >= COARSE_FRAMES { env.range_coarse(a, b) } else { env.range(a, b) };
        if let Some((lo, hi)) = m {
            out.t.push(t);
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
    dir: std::path::PathBuf,
    demo: String,
    /// Where the demonstration's samples were when the envelope was built: a
    /// demonstration replaced under the same id (another process's change)
    /// has its samples elsewhere and is rebuilt, not extended.
    source: usize,
    frames: usize,
    channel: usize,
    envelope: Envelope,
    /// The last columns drawn and the view and width they were for: while the
    /// view stands still (scrubbing, playback inside the view) they are reused.
    columns: Option<(TimeView, usize, Columns)>,
}

/// The panel's own state: the chosen channels and their envelopes for the
/// demonstration shown (rebuilt when it changes).
#[derive(Default)]
pub struct ChannelPanel {
    /// The profile channels shown, in the order picked; `None` until the first
    /// session is shown, when [`DEFAULT_CHANNELS`] are picked.
    chosen: Option<Vec<usize>>,
    cache: Vec<Cached>,
    /// The frames under each plot column, for the demonstration (id and
    /// frame count: a live recording grows), view and width they were found for.
    frames: Option<((String, usize), TimeView, usize, ColumnFrames)>,
    /// The last frame's longest series (points) and plot width (pixel columns).
    last_points: (usize, usize),
    /// How far a plot's data area sat inside the plot widget last frame
    /// (left: the value axis; right: the frame's inset), to put the data
    /// area exactly under the timeline's bars this frame.
    insets: Option<(f32, f32)>,
    /// The last plot's data area (left and right x), to check it against
    /// the timeline's bars.
    last_area: Option<(f32, f32)>,
    /// The last drawn plot's time range (seconds): its x bounds.
    last_range: Option<(f64, f64)>,
    /// How many plots the last frame drew (fewer than chosen in a small window).
    drawn: usize,
}

impl ChannelPanel {
    /// How many plots the last frame drew.
    pub fn plots_drawn(&self) -> usize {
        self.drawn
    }

    /// The panel was left out this frame (no room): no plot drawn.
    pub fn left_out(&mut self) {
        self.drawn = 0;
    }

    /// The last drawn plot's data area (left and right x, points).
    pub fn last_data_area(&self) -> Option<(f32, f32)> {
        self.last_area
    }

    /// The last drawn plot's time range in seconds (its x bounds).
    pub fn last_time_range(&self) -> Option<(f64, f64)> {
        self.last_range
    }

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

    /// The cache index of `channel`'s envelope in `demo`, built on first use
    /// (and extended when the demonstration has grown: a live recording).
    fn envelope(&mut self, loaded: &LoadedSession, demo: &Demonstration, channel: usize) -> usize {
        let frames = demo.frame_count();
        let source = demo.raw.data.as_ptr() as usize;
        let same = |e: &Cached| e.channel == channel && e.source == source && e.demo == demo.id && e.dir == loaded.dir;
        match self.cache.iter().position(|e| same(e) && e.frames <= frames) {
            Some(k) if self.cache[k].frames == frames => k,
            Some(k) => {
                let e = &mut self.cache[k];
                e.envelope.extend(&loaded.channel_values_from(demo, channel, e.frames));
                e.frames = frames;
                e.columns = None;
                k
            }
            None => {
                let envelope = Envelope::new(&loaded.channel_values(demo, channel));
                let dir = loaded.dir.clone();
                let demo_id = demo.id.clone();
                self.cache.push(Cached { dir, demo: demo_id, source, frames, channel, envelope, columns: None });
                self.cache.len() - 1
            }
        }
    }

    /// Draws the picker and one plot per kind of chosen channel (angles in
    /// degrees, pads 0..1), at most `max_plots` of them (the window's room,
    /// see [`plots_fitting`]); pushes seeks and view changes.
    #[allow(clippy::too_many_arguments)]
    pub fn ui(
        &mut self,
        ui: &mut egui::Ui,
        loaded: &LoadedSession,
        demo: &Demonstration,
        axis: &TimeAxis,
        view: TimeView,
        frame: usize,
        max_plots: usize,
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
        // Envelopes of channels no longer shown or of another demonstration
        // (or one replaced under the same id) go; one of fewer frames is
        // extended: a live recording grows.
        let (frames, source) = (demo.frame_count(), demo.raw.data.as_ptr() as usize);
        self.cache.retain(|e| {
            e.demo == demo.id
                && e.source == source
                && e.frames <= frames
                && e.dir == loaded.dir
                && chosen.contains(&e.channel)
        });
        let is_pad = |c: &usize| profile.channels[*c].kind == ChannelKind::TactilePad;
        let angles: Vec<usize> = chosen.iter().copied().filter(|c| !is_pad(c)).collect();
        let pads: Vec<usize> = chosen.iter().copied().filter(is_pad).collect();
        let groups: Vec<_> =
            [("angles", "deg", angles), ("pads", "0-1", pads)].into_iter().filter(|(_, _, g)| !g.is_empty()).collect();
        let hidden = groups.len().saturating_sub(max_plots);
        ui.add_space(4.0);
        self.picker_ui(ui, loaded, &chosen, hidden);

        let mut last_points = (0, 0);
        self.drawn = groups.len().min(max_plots);
        for (name, unit, group) in groups.into_iter().take(max_plots) {
            let plot = PlotRequest { name, unit, channels: &group, axis, view, t_frame: axis.frame_start(frame) };
            let (points, columns) = self.plot_ui(ui, loaded, demo, &plot, commands);
            last_points = (last_points.0.max(points), last_points.1.max(columns));
        }
        self.last_points = last_points;
    }

    /// The channel picker: a menu of checkboxes per kind of channel.
    fn picker_ui(&mut self, ui: &mut egui::Ui, loaded: &LoadedSession, chosen: &[usize], hidden: usize) {
        let profile = &loaded.session.profile;
        ui.horizontal(|ui| {
            ui.strong("Channels");
            type IsKind = fn(ChannelKind) -> bool;
            let kinds: [(&str, IsKind); 2] =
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
            if hidden > 0 {
                ui.weak(format!("{hidden} plot{} hidden: the window is too small", if hidden == 1 { "" } else { "s" }));
            }
        });
    }

    /// One plot of `plot.channels` on the view's time range; panning or
    /// zooming it pushes the new view, a click seeks. Returns the points of
    /// its longest series and its width in pixel columns.
    fn plot_ui(
        &mut self,
        ui: &mut egui::Ui,
        loaded: &LoadedSession,
        demo: &Demonstration,
        plot: &PlotRequest<'_>,
        commands: &mut Vec<Command>,
    ) -> (usize, usize) {
        // The envelopes exist before the plot borrows the cache.
        let entries: Vec<usize> = plot.channels.iter().map(|&c| self.envelope(loaded, demo, c)).collect();
        let (cache, frames_cache) = (&mut self.cache, &mut self.frames);
        let profile = &loaded.session.profile;
        let view = plot.view;
        // egui_plot names none of its widgets; screen readers and kittest need a name.
        // The plot's data area goes exactly under the timeline's bars (one
        // time-to-x mapping for tiers, ruler and plots, as in ELAN and Praat):
        // the widget is placed so that, with last frame's measured insets
        // (the value axis on the left), its data area spans the bars.
        let (left_inset, right_inset) = self.insets.unwrap_or((VALUE_AXIS_WIDTH, 0.0));
        let avail = ui.available_rect_before_wrap();
        let (x0, x1) = super::timeline::bars_x(ui.ctx())
            .map(|(l, r)| (l - left_inset, r + right_inset))
            .filter(|(a, b)| b > a && *a >= avail.left() - 1.0)
            .unwrap_or((avail.left(), avail.right()));
        let slot = egui::Rect::from_min_max(egui::pos2(x0, avail.top()), egui::pos2(x1, avail.bottom()));
        let scope = ui.scope_builder(egui::UiBuilder::new().max_rect(slot), |ui| {
            ui.name_inputs(format!("Channel plot ({})", plot.name), |ui| {
                plot_widget(plot.name, plot.unit).show(ui, |plot_ui| {
                    plot_ui.set_plot_bounds_x(view.start..=view.end());
                    let columns = plot_ui.response().rect.width().floor().max(0.0) as usize;
                    let shown = (demo.id.as_str(), plot.axis.len());
                    let same = |(id, n): &(String, usize)| (id.as_str(), *n) == shown;
                    if !matches!(frames_cache, Some((d, v, n, _)) if same(d) && *v == view && *n == columns) {
                        let key = (demo.id.clone(), plot.axis.len());
                        *frames_cache = Some((key, view, columns, column_frames(plot.axis, &view, columns)));
                    }
                    let Some((_, _, _, under)) = frames_cache.as_ref() else { return (0, columns) };
                    let mut points = 0;
                    for (k, &e) in entries.iter().enumerate() {
                        let entry = &mut cache[e];
                        let channel = entry.channel;
                        let cols = entry.columns_for(view, columns, under);
                        points = points.max(cols.t.len());
                        let color = series_color(k);
                        plot_ui.add(
                            FilledArea::new(channel_label(profile, channel), &cols.t, &cols.lo, &cols.hi)
                                .fill_color(color.gamma_multiply(0.35))
                                .stroke(Stroke::new(1.0, color)),
                        );
                    }
                    // The current frame, as the timeline's white bar.
                    plot_ui.vline(VLine::new("", plot.t_frame).color(Color32::WHITE).width(1.5));
                    (points, columns)
                })
            })
        });
        let response = scope.inner;
        // The scope's rect is the whole plot widget (value axis included);
        // the transform's frame is its data area.
        let (widget, area) = (scope.response.rect, *response.transform.frame());
        self.insets = Some((area.left() - widget.left(), widget.right() - area.right()));
        self.last_area = Some((area.left(), area.right()));
        let bounds = response.transform.bounds();
        let (x0, x1) = (bounds.min()[0], bounds.max()[0]);
        self.last_range = Some((x0, x1));
        let tolerance = view.span * 1e-6;
        if x1 > x0 && ((x0 - view.start).abs() > tolerance || (x1 - view.end()).abs() > tolerance) {
            commands.push(TimeCommand::SetView(TimeView { start: x0, span: x1 - x0 }).into());
        }
        if response.response.clicked() {
            if let Some(pos) = response.response.interact_pointer_pos() {
                let t = response.transform.value_from_position(pos).x;
                commands.push(TimeCommand::Seek(t.clamp(0.0, plot.axis.duration())).into());
            }
        }
        response.inner
    }
}

/// The width of a channel plot's value axis (ticks and unit): fixed, so that
/// its data area can be put under the timeline's bars.
pub const VALUE_AXIS_WIDTH: f32 = 60.0;

/// A plot that pans and zooms in time only (the view's), its values fit to
/// the data, its ruler in the timeline's format.
fn plot_widget(name: &'static str, unit: &'static str) -> Plot<'static> {
    // Small value labels that show from 12 px apart: egui_plot drops a label
    // taller than the spacing and fades them in from 20 to 30 px, which at
    // this height left a plot with no value on its axis at all.
    let y_axis =
        AxisHints::new_y().label(unit).label_spacing(12.0..=14.0).tick_label_font(egui::FontId::proportional(10.0));
    Plot::new(("channel plot", name))
        .height(PLOT_HEIGHT)
        .custom_y_axes(vec![y_axis])
        .y_axis_min_width(VALUE_AXIS_WIDTH)
        .legend(Legend::default().position(Corner::LeftTop))
        .allow_zoom([true, false])
        .allow_drag([true, false])
        .allow_scroll([true, false])
        .allow_boxed_zoom(false)
        .allow_double_click_reset(false)
        .auto_bounds([false, true])
        .x_axis_formatter(|mark, _| format_time(mark.value, mark.step_size))
}

/// One plot to draw: its name and unit, its channels, and the time axis,
/// window and current frame's time it shows them on.
struct PlotRequest<'a> {
    name: &'static str,
    unit: &'static str,
    channels: &'a [usize],
    axis: &'a TimeAxis,
    view: TimeView,
    t_frame: f64,
}

impl Cached {
    /// The envelope's columns for this view and width: the last ones drawn
    /// while the view stands still, else computed from `under`.
    fn columns_for(&mut self, view: TimeView, columns: usize, under: &ColumnFrames) -> &Columns {
        if !matches!(&self.columns, Some((v, n, _)) if *v == view && *n == columns) {
            self.columns = None;
        }
        let envelope = &self.envelope;
        &self.columns.get_or_insert_with(|| (view, columns, envelope_columns(envelope, under))).2
    }
}

/// Distinct colours for the series of one plot.
pub fn series_color(k: usize) -> Color32 {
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
        let v: Vec<f32> =
            values[a.min(values.len())..b.min(values.len())].iter().copied().filter(|x| x.is_finite()).collect();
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
        for (a, b) in [(0, 1037), (0, 1), (5, 6), (3, 900), (600, 640), (599, 641), (1000, 2000), (17, 17), (512, 1024)]
        {
            assert_eq!(env.range(a, b), brute(&values, a, b), "{a}..{b}");
        }
        // The coarse sum covers the range and reaches at most an eighth past it.
        for (a, b) in [(0, 1037), (3, 900), (100, 164), (599, 1000)] {
            let (lo, hi) = env.range_coarse(a, b).expect("finite samples");
            let exact = brute(&values, a, b).expect("finite samples");
            let reach = (b - a) / 8;
            let wide = brute(&values, a.saturating_sub(reach), b + reach).expect("finite samples");
            assert!(lo <= exact.0 && hi >= exact.1 && lo >= wide.0 && hi <= wide.1, "{a}..{b}");
        }
        for a in (0..1037).step_by(37) {
            for b in (a..1100).step_by(53) {
                assert_eq!(env.range(a, b), brute(&values, a, b), "{a}..{b}");
            }
        }
    }

    /// Grown chunk by chunk (chunks of 1, 2, 3, 64, 1000 samples, a NaN on
    /// the way), the envelope equals the one built from the whole series.
    #[test]
    fn an_extended_envelope_equals_the_one_built_at_once() {
        let mut values: Vec<f32> = (0..2500).map(|i| ((i * 7919) % 613) as f32 - 300.0).collect();
        values[700] = f32::NAN;
        for chunk in [1, 2, 3, 64, 1000] {
            let mut env = Envelope::new(&[]);
            let mut at = 0;
            while at < values.len() {
                let end = (at + chunk).min(values.len());
                env.extend(&values[at..end]);
                at = end;
                assert_eq!(env, Envelope::new(&values[..at]), "chunks of {chunk}, {at} samples");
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
        let cols = envelope_columns(&env, &column_frames(&axis, &whole, 900));
        assert_eq!(cols.t.len(), 900);
        assert!(cols.t.windows(2).all(|w| w[0] < w[1]));
        assert_eq!(cols.hi.iter().filter(|&&h| h == 50.0).count(), 1, "the spike shows in exactly one column");
        // Zoomed to one second: 100 frames over 900 columns, each column one frame.
        let second = TimeView { start: 1234.5, span: 1.0 };
        let cols = envelope_columns(&env, &column_frames(&axis, &second, 900));
        assert_eq!(cols.t.len(), 900);
        for (k, (&lo, &hi)) in cols.lo.iter().zip(&cols.hi).enumerate() {
            let f = axis.frame_at(cols.t[k]);
            assert!(lo <= values[f] as f64 + 1e-6 && hi >= values[f] as f64 - 1e-6, "column {k}");
            assert!(hi - lo < 0.01, "one or two frames per column: {lo}..{hi}");
        }
    }

    #[test]
    fn column_frames_agree_with_binary_searches_on_a_clock_that_skips() {
        // Every 7th frame skipped: the index drifts away from t / period.
        let mut ts = Vec::new();
        let mut tick = 0u64;
        while ts.len() < 20_000 {
            ts.push(tick as f64 * 0.01);
            tick += if ts.len() % 7 == 0 { 2 } else { 1 };
        }
        let axis = TimeAxis::new(&ts, 0.01);
        for view in
            [TimeView::fit(axis.duration()), TimeView { start: 33.3, span: 0.4 }, TimeView { start: 1.0, span: 17.0 }]
        {
            let cf = column_frames(&axis, &view, 613);
            assert_eq!(cf.t.len(), 613);
            for (&t, &(a, b)) in cf.t.iter().zip(&cf.frames) {
                let half = view.span / 613.0 / 2.0;
                assert_eq!(a, axis.frame_at(t - half), "first frame of the column at {t}");
                let last = axis.frame_at(t + half);
                let end = if axis.frame_start(last) < t + half - 1e-9 { last + 1 } else { last };
                assert!(b == end.max(a + 1) || b == end.max(a + 1) + 1 || b + 1 == end.max(a + 1), "{a}..{b} at {t}");
            }
        }
    }

    /// One frame of the panel alone in an 800x400 window; returns its commands.
    fn panel_frame(
        ctx: &egui::Context,
        panel: &mut ChannelPanel,
        loaded: &LoadedSession,
        view: TimeView,
        events: Vec<egui::Event>,
        time: f64,
    ) -> Vec<Command> {
        let demo = &loaded.session.demonstrations[0];
        let axis = TimeAxis::new(&demo.timestamps, 0.01);
        let input = egui::RawInput {
            screen_rect: Some(egui::Rect::from_min_size(egui::Pos2::ZERO, egui::vec2(800.0, 400.0))),
            time: Some(time),
            events,
            ..Default::default()
        };
        let mut commands = Vec::new();
        // No renderer takes the font texture in this test.
        ctx.run_ui(input, |ui| panel.ui(ui, loaded, demo, &axis, view, 10, 2, &mut commands)).textures_delta.clear();
        commands
    }

    #[test]
    fn the_view_drives_the_plots_and_zooming_or_dragging_a_plot_sets_the_view() {
        let session = crate::sim::simulate_session(&crate::sim::CorpusConfig::small(4), "plots").expect("simulates");
        let loaded = LoadedSession::from_session(std::path::PathBuf::from("<test>"), session);
        let ctx = egui::Context::default();
        let mut panel = ChannelPanel::default();
        let view = TimeView { start: 2.0, span: 4.0 };
        // Left alone, the plots follow the view and push nothing back (no feedback loop).
        for k in 0..3 {
            let commands = panel_frame(&ctx, &mut panel, &loaded, view, Vec::new(), k as f64 * 0.1);
            assert!(commands.is_empty(), "{commands:?}");
        }
        assert_eq!(panel.chosen().len(), 2, "the default channels");
        let (points, columns) = panel.last_points();
        assert!(points > 0 && points <= columns && columns < 800, "{points} points, {columns} columns");
        // Zooming over the first plot (the angles) zooms the view about the pointer.
        let over = egui::pos2(500.0, 80.0);
        let commands = panel_frame(
            &ctx,
            &mut panel,
            &loaded,
            view,
            vec![egui::Event::PointerMoved(over), egui::Event::Zoom(2.0)],
            0.4,
        );
        let zoomed = commands.iter().find_map(|c| match c {
            Command::Time(TimeCommand::SetView(v)) => Some(*v),
            _ => None,
        });
        let zoomed = zoomed.expect("zooming a plot sets the view");
        assert!((zoomed.span - 2.0).abs() < 0.05, "{zoomed:?}");
        assert!(zoomed.start > view.start && zoomed.end() < view.end(), "{zoomed:?}");
        // Dragging left shows later times.
        let press = |pressed| egui::Event::PointerButton {
            pos: over,
            button: egui::PointerButton::Primary,
            pressed,
            modifiers: egui::Modifiers::NONE,
        };
        let _ = panel_frame(&ctx, &mut panel, &loaded, view, vec![egui::Event::PointerMoved(over), press(true)], 0.5);
        let to = over - egui::vec2(100.0, 0.0);
        let commands = panel_frame(&ctx, &mut panel, &loaded, view, vec![egui::Event::PointerMoved(to)], 0.6);
        let dragged = commands.iter().find_map(|c| match c {
            Command::Time(TimeCommand::SetView(v)) => Some(*v),
            _ => None,
        });
        let dragged = dragged.expect("dragging a plot sets the view");
        assert!(dragged.start > view.start && (dragged.span - view.span).abs() < 1e-6, "{dragged:?}");
    }

    #[test]
    fn columns_past_the_end_are_left_out() {
        let axis = TimeAxis::new(&[0.0, 0.01, 0.02, 0.03], 0.01);
        let env = Envelope::new(&[1.0, 2.0, 3.0, 4.0]);
        let cols = envelope_columns(&env, &column_frames(&axis, &TimeView { start: 0.0, span: 0.08 }, 8));
        assert_eq!(cols.t.len(), 4);
        assert_eq!(cols.lo, vec![1.0, 2.0, 3.0, 4.0]);
        assert!(column_frames(&axis, &TimeView { start: 0.0, span: 0.08 }, 0).t.is_empty());
    }
}
