//! The timeline: the thesis's coloured segmentation bar (5.2.1), one tier for
//! the hypothesis (with its label sequence printed above it) and one for the
//! reference, a ruler in seconds and the current frame as a thin white bar.
//!
//! The math is pure and tested: [`TimeAxis`] maps frames to seconds (frames may
//! be skipped, so times come from the timestamps), [`TimeView`] is the visible
//! window whose pan and zoom return a new view (as in Rerun's time panel), and
//! [`column_runs`] turns segments into at most one rectangle per pixel column,
//! so a one-hour recording draws as fast as a ten-second one.

use egui::{Color32, CornerRadius, Pos2, Rect, Sense, Stroke, Vec2};

use crate::model::label_edit::{boundary_range, segment_at, Edge, LabelEdit};
use crate::model::labels::{ClassInventory, ClassRole};
use crate::model::score::ErrorKind;
use crate::model::Segment;

use super::commands::Command;

/// The shortest visible span, in seconds (a few frames).
pub const MIN_SPAN: f64 = 0.05;

/// The time of every frame of one demonstration, relative to its first frame.
#[derive(Debug, Clone, PartialEq)]
pub struct TimeAxis {
    /// Seconds since the first frame, one per frame, non-decreasing.
    times: Vec<f64>,
    /// The nominal frame period, for the end of the last frame.
    period: f64,
}

impl TimeAxis {
    /// An axis from absolute timestamps; `period` is the nominal frame period.
    pub fn new(timestamps: &[f64], period: f64) -> Self {
        let t0 = timestamps.first().copied().unwrap_or(0.0);
        let period = if period.is_finite() && period > 0.0 { period } else { 0.01 };
        let mut times: Vec<f64> = timestamps.iter().map(|t| t - t0).collect();
        // Guard the binary searches against a recording whose clock went back.
        for i in 1..times.len() {
            if !(times[i] >= times[i - 1]) {
                times[i] = times[i - 1];
            }
        }
        Self { times, period }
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

/// A horizontal run of pixel columns showing one segment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Run {
    /// Left edge.
    pub x0: f32,
    /// Right edge.
    pub x1: f32,
    /// Index of the segment in the tier.
    pub segment: usize,
}

/// The segments of a tier as runs of whole pixel columns: each column shows the
/// segment under its centre, and neighbouring columns of one segment merge. The
/// work is O(columns + segments) and the output never exceeds one run per column.
pub fn column_runs(view: &TimeView, left: f32, width: f32, axis: &TimeAxis, segments: &[Segment]) -> Vec<Run> {
    let columns = width.max(0.0).floor() as usize;
    let mut runs: Vec<Run> = Vec::new();
    // Skip the segments that end before the view.
    let mut cursor = segments.partition_point(|s| axis.frame_end(s.end) <= view.start);
    for c in 0..columns {
        let tc = view.time_at(left + c as f32 + 0.5, left, width);
        while cursor < segments.len() && axis.frame_end(segments[cursor].end) <= tc {
            cursor += 1;
        }
        let Some(seg) = segments.get(cursor) else { break };
        if axis.frame_start(seg.start) > tc {
            continue; // a gap between segments
        }
        let x0 = left + c as f32;
        match runs.last_mut() {
            Some(r) if r.segment == cursor && r.x1 == x0 => r.x1 = x0 + 1.0,
            _ => runs.push(Run { x0, x1: x0 + 1.0, segment: cursor }),
        }
    }
    runs
}

/// The thesis's colour of a role (5.2.1): black silence, red grasp, green release, blue garbage.
pub fn role_color(role: Option<ClassRole>) -> Color32 {
    match role {
        Some(ClassRole::Silence) => SILENCE_COLOR,
        Some(ClassRole::Grasp) => GRASP_COLOR,
        Some(ClassRole::Release) => RELEASE_COLOR,
        Some(ClassRole::Garbage) => GARBAGE_COLOR,
        None => Color32::GRAY,
    }
}

/// Silence segments.
pub const SILENCE_COLOR: Color32 = Color32::from_rgb(0, 0, 0);
/// Grasp segments.
pub const GRASP_COLOR: Color32 = Color32::from_rgb(204, 32, 32);
/// Release segments.
pub const RELEASE_COLOR: Color32 = Color32::from_rgb(32, 168, 64);
/// Garbage segments.
pub const GARBAGE_COLOR: Color32 = Color32::from_rgb(40, 84, 224);

/// One tier to draw.
pub struct Tier<'a> {
    /// Its name in the left margin.
    pub name: &'a str,
    /// Its segments (none: the tier says so).
    pub segments: Option<&'a [Segment]>,
}

/// An error marker between the tiers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ErrorMark {
    /// Its kind.
    pub kind: ErrorKind,
    /// The frames it spans in either tier.
    pub span: (usize, usize),
}

/// What the timeline needs to draw one demonstration.
pub struct TimelineInput<'a> {
    /// Frame times.
    pub axis: &'a TimeAxis,
    /// The label inventory (roles give colours).
    pub inventory: &'a ClassInventory,
    /// The tiers, top to bottom.
    pub tiers: Vec<Tier<'a>>,
    /// The tier whose boundaries can be dragged and segments edited (the reference).
    pub edit_tier: Option<usize>,
    /// Insertion, deletion and substitution markers, drawn between the first two tiers.
    pub errors: Vec<ErrorMark>,
    /// Frames to outline in every tier (the error the inspector jumped to).
    pub highlight: Option<(usize, usize)>,
    /// The selected span, in seconds.
    pub selection: Option<(f64, f64)>,
    /// The current frame.
    pub frame: usize,
    /// The visible window.
    pub view: TimeView,
}

const MARGIN: f32 = 76.0;
const TIER_H: f32 = 22.0;
/// The strip between tiers where error markers go.
const GAP: f32 = 14.0;
const RULER_H: f32 = 20.0;
/// How close (pixels) the pointer must be to a boundary to grab it.
const GRAB_PX: f32 = 5.0;

/// A boundary being dragged: which segment edge, and the frame it would move to.
#[derive(Debug, Clone, Copy, PartialEq)]
struct BoundaryDrag {
    segment: usize,
    edge: Edge,
    to: usize,
}

/// The segment edge within [`GRAB_PX`] of `x`, if any: (segment, edge, x of the edge).
fn boundary_near(
    view: &TimeView,
    left: f32,
    width: f32,
    axis: &TimeAxis,
    segments: &[Segment],
    x: f32,
) -> Option<(usize, Edge, f32)> {
    let t = view.time_at(x, left, width);
    // Only the segments around the pointer: O(log n) however long the recording.
    let k = segments.partition_point(|s| axis.frame_end(s.end) < t);
    let mut best: Option<(usize, Edge, f32)> = None;
    for j in k.saturating_sub(1)..(k + 2).min(segments.len()) {
        let s = &segments[j];
        for (edge, tb) in [(Edge::Start, axis.frame_start(s.start)), (Edge::End, axis.frame_end(s.end))] {
            let bx = view.x_of(tb, left, width);
            let d = (bx - x).abs();
            if d <= GRAB_PX && best.is_none_or(|(_, _, b)| d < (b - x).abs()) {
                best = Some((j, edge, bx));
            }
        }
    }
    best
}

/// The frame boundary nearest time `t`: the first frame after it.
fn boundary_frame(axis: &TimeAxis, t: f64) -> usize {
    let f = axis.frame_at(t);
    if t - axis.frame_start(f) > axis.frame_end(f) - t {
        f + 1
    } else {
        f
    }
}

/// Draws the tiers and the ruler and pushes the commands of the user's input:
/// seek, pan and zoom; dragging a boundary of the edited tier; Shift-drag to
/// select; the right-click menu of label edits.
pub fn timeline_ui(ui: &mut egui::Ui, input: &TimelineInput<'_>, commands: &mut Vec<Command>) {
    let n_tiers = input.tiers.len() as f32;
    let height = n_tiers * TIER_H + (n_tiers - 1.0).max(0.0) * GAP + 4.0 + RULER_H;
    let (rect, response) = ui.allocate_exact_size(Vec2::new(ui.available_width(), height), Sense::click_and_drag());
    response.widget_info(|| egui::WidgetInfo::labeled(egui::Role::Slider, true, "Timeline"));
    let bars = Rect::from_min_max(Pos2::new(rect.left() + MARGIN, rect.top()), rect.max);
    let (left, width) = (bars.left(), bars.width().max(1.0));
    let view = input.view;
    let axis = input.axis;
    let duration = axis.duration();
    let painter = ui.painter_at(rect);
    let text_color = ui.visuals().text_color();
    let font = egui::FontId::proportional(12.0);
    let tier_top = |k: usize| rect.top() + k as f32 * (TIER_H + GAP);
    let span_x = |(a, b): (usize, usize)| {
        (view.x_of(axis.frame_start(a), left, width), view.x_of(axis.frame_end(b), left, width))
    };

    // The selection goes under the tiers' outlines.
    for (k, tier) in input.tiers.iter().enumerate() {
        let top = tier_top(k);
        let bar = Rect::from_min_max(Pos2::new(left, top), Pos2::new(bars.right(), top + TIER_H));
        let name = if input.edit_tier == Some(k) { format!("{} (edit)", tier.name) } else { tier.name.to_string() };
        painter.text(
            Pos2::new(rect.left() + 2.0, bar.center().y),
            egui::Align2::LEFT_CENTER,
            name,
            font.clone(),
            text_color,
        );
        painter.rect_filled(bar, CornerRadius::ZERO, ui.visuals().extreme_bg_color);
        let Some(segments) = tier.segments else {
            painter.text(
                bar.left_center() + Vec2::new(6.0, 0.0),
                egui::Align2::LEFT_CENTER,
                "(none)",
                font.clone(),
                Color32::GRAY,
            );
            continue;
        };
        for run in column_runs(&view, left, width, axis, segments) {
            let seg = &segments[run.segment];
            let r = Rect::from_min_max(Pos2::new(run.x0, bar.top()), Pos2::new(run.x1, bar.bottom()));
            painter.rect_filled(r, CornerRadius::ZERO, role_color(input.inventory.role_of(&seg.label)));
            // The label where it fits: measured once per run, never per frame.
            if run.x1 - run.x0 > 8.0 * seg.label.len() as f32 + 6.0 {
                painter.text(r.center(), egui::Align2::CENTER_CENTER, &seg.label, font.clone(), Color32::WHITE);
            }
        }
        painter.rect_stroke(
            bar,
            CornerRadius::ZERO,
            Stroke::new(1.0, Color32::from_gray(90)),
            egui::StrokeKind::Inside,
        );
    }
    let tiers_bottom = tier_top(input.tiers.len().saturating_sub(1)) + TIER_H;

    // Error markers in the strip under the first tier: one box per error,
    // never narrower than 3 px so a one-frame insertion still shows. Zoomed
    // out, a marker that starts inside the one drawn before it is skipped, so
    // an hour of errors draws at most one box per pixel column.
    if input.tiers.len() > 1 {
        let strip_top = tier_top(0) + TIER_H + 2.0;
        let mut drawn_to = f32::NEG_INFINITY;
        for e in &input.errors {
            let (x0, x1) = span_x(e.span);
            if x1 < left || x0 > bars.right() || x0.max(left) < drawn_to {
                continue;
            }
            let (x0, x1) = (x0.max(left), x1.min(bars.right()).max(x0.max(left) + 3.0));
            drawn_to = x1.max(x0 + 1.0);
            let r = Rect::from_min_max(Pos2::new(x0, strip_top), Pos2::new(x1, strip_top + GAP - 4.0));
            let color = super::inspector::kind_color(e.kind);
            painter.rect_filled(r, CornerRadius::same(2), color);
            if x1 - x0 > 10.0 {
                let letter = match e.kind {
                    ErrorKind::Substitution => "S",
                    ErrorKind::Deletion => "D",
                    ErrorKind::Insertion => "I",
                };
                painter.text(
                    r.center(),
                    egui::Align2::CENTER_CENTER,
                    letter,
                    egui::FontId::monospace(9.0),
                    Color32::BLACK,
                );
            }
        }
    }

    if let Some((a, b)) = input.selection {
        let (x0, x1) = (view.x_of(a.min(b), left, width), view.x_of(a.max(b), left, width));
        let r = Rect::from_min_max(Pos2::new(x0.max(left), rect.top()), Pos2::new(x1.min(bars.right()), tiers_bottom));
        painter.rect_filled(r, CornerRadius::ZERO, Color32::from_white_alpha(40));
    }
    if let Some(span) = input.highlight {
        let (x0, x1) = span_x(span);
        let r = Rect::from_min_max(Pos2::new(x0, rect.top()), Pos2::new(x1.max(x0 + 2.0), tiers_bottom));
        painter.rect_stroke(
            r,
            CornerRadius::ZERO,
            Stroke::new(2.0, Color32::from_rgb(255, 255, 120)),
            egui::StrokeKind::Outside,
        );
    }

    // Ruler.
    let ruler_top = rect.bottom() - RULER_H;
    let step = view.tick_step(width, 70.0);
    for t in view.ticks(step) {
        if t > duration + 1e-9 {
            break;
        }
        let x = view.x_of(t, left, width);
        painter.line_segment([Pos2::new(x, ruler_top), Pos2::new(x, ruler_top + 5.0)], Stroke::new(1.0, text_color));
        painter.text(
            Pos2::new(x + 2.0, ruler_top + 4.0),
            egui::Align2::LEFT_TOP,
            format_time(t, step),
            font.clone(),
            text_color,
        );
    }

    // The current frame: a thin white bar over every tier, as in the thesis,
    // with a small handle above the bars so it shows even on the left edge.
    if !axis.is_empty() {
        let t = axis.frame_start(input.frame);
        let x = view.x_of(t, left, width);
        if x >= left - 1.0 && x <= bars.right() + 1.0 {
            let x = x.max(left + 1.0);
            painter.line_segment([Pos2::new(x, rect.top()), Pos2::new(x, ruler_top)], Stroke::new(2.0, Color32::WHITE));
            painter.add(egui::Shape::convex_polygon(
                vec![Pos2::new(x - 5.0, ruler_top), Pos2::new(x + 5.0, ruler_top), Pos2::new(x, ruler_top + 6.0)],
                Color32::WHITE,
                Stroke::NONE,
            ));
        }
    }

    // Input.
    let edit = input.edit_tier.and_then(|k| input.tiers.get(k).map(|t| (k, t.segments.unwrap_or(&[]))));
    let in_tier = |y: f32, k: usize| y >= tier_top(k) && y <= tier_top(k) + TIER_H;
    let drag_id = response.id.with("boundary_drag");
    let select_id = response.id.with("select_anchor");
    let hover = response.hover_pos();
    let grab = |pos: Pos2| -> Option<(usize, Edge, f32)> {
        let (k, segs) = edit?;
        if !in_tier(pos.y, k) {
            return None;
        }
        boundary_near(&view, left, width, axis, segs, pos.x)
    };
    if let Some(pos) = hover {
        if grab(pos).is_some() {
            ui.ctx().set_cursor_icon(egui::CursorIcon::ResizeHorizontal);
        }
    }
    let dragging: Option<BoundaryDrag> = ui.data(|d| d.get_temp(drag_id));
    let shift = ui.input(|i| i.modifiers.shift);
    if response.drag_started_by(egui::PointerButton::Primary) {
        let origin = ui.input(|i| i.pointer.press_origin()).or(hover);
        if let Some((segment, edge, _)) = origin.and_then(grab) {
            let to = match edge {
                Edge::Start => edit.map_or(0, |(_, s)| s[segment].start),
                Edge::End => edit.map_or(0, |(_, s)| s[segment].end + 1),
            };
            ui.data_mut(|d| d.insert_temp(drag_id, BoundaryDrag { segment, edge, to }));
        } else if shift {
            if let Some(p) = origin {
                let t = view.time_at(p.x, left, width).clamp(0.0, duration);
                ui.data_mut(|d| d.insert_temp(select_id, t));
            }
        }
    }
    let dragging = dragging.or_else(|| ui.data(|d| d.get_temp(drag_id)));
    let select_anchor: Option<f64> = ui.data(|d| d.get_temp(select_id));
    if let (Some(mut drag), Some((_, segs))) = (dragging, edit) {
        if let Some(pos) = response.interact_pointer_pos() {
            let (min, max) = boundary_range(segs, drag.segment, drag.edge, axis.len());
            drag.to = boundary_frame(axis, view.time_at(pos.x, left, width)).clamp(min, max.max(min));
            ui.data_mut(|d| d.insert_temp(drag_id, drag));
        }
        let x = view.x_of(axis.frame_start(drag.to), left, width);
        let top = tier_top(input.edit_tier.unwrap_or(0));
        painter.line_segment(
            [Pos2::new(x, top - 3.0), Pos2::new(x, top + TIER_H + 3.0)],
            Stroke::new(3.0, Color32::YELLOW),
        );
        if response.drag_stopped() {
            ui.data_mut(|d| d.remove::<BoundaryDrag>(drag_id));
            let unchanged = match drag.edge {
                Edge::Start => segs.get(drag.segment).is_some_and(|s| s.start == drag.to),
                Edge::End => segs.get(drag.segment).is_some_and(|s| s.end + 1 == drag.to),
            };
            if !unchanged {
                commands.push(Command::Edit(LabelEdit::MoveBoundary {
                    segment: drag.segment,
                    edge: drag.edge,
                    to: drag.to,
                }));
            }
        }
    } else if let Some(anchor) = select_anchor {
        if let Some(pos) = response.interact_pointer_pos() {
            let t = view.time_at(pos.x, left, width).clamp(0.0, duration);
            commands.push(Command::Select(Some((anchor.min(t), anchor.max(t)))));
        }
        if response.drag_stopped() {
            ui.data_mut(|d| d.remove::<f64>(select_id));
        }
    } else if let Some(pos) = response.interact_pointer_pos() {
        // Click or drag scrubs.
        let primary = ui.input(|i| i.pointer.primary_down() || i.pointer.primary_released());
        if primary && (response.clicked() || response.dragged_by(egui::PointerButton::Primary)) {
            commands.push(Command::Seek(view.time_at(pos.x, left, width).clamp(0.0, duration)));
        }
    }
    // Ctrl+scroll zooms about the pointer; scroll or a secondary/middle drag pans.
    if response.dragged_by(egui::PointerButton::Secondary) || response.dragged_by(egui::PointerButton::Middle) {
        let dx = response.drag_delta().x;
        commands.push(Command::SetView(view.panned(-(dx as f64) / width as f64 * view.span)));
    }
    if response.hovered() {
        let (zoom, scroll, pointer) = ui.input(|i| (i.zoom_delta(), i.smooth_scroll_delta(), i.pointer.hover_pos()));
        if zoom != 1.0 {
            let anchor = pointer.map_or(view.start + view.span / 2.0, |p| view.time_at(p.x, left, width));
            commands.push(Command::SetView(view.zoomed(zoom as f64, anchor)));
        } else {
            // Vertical wheels pan too: most mice have no horizontal wheel.
            let d = if scroll.x != 0.0 { scroll.x } else { scroll.y };
            if d != 0.0 {
                commands.push(Command::SetView(view.panned(-(d as f64) / width as f64 * view.span)));
            }
        }
    }

    // The right-click menu: what was under the pointer when it opened.
    let menu_id = response.id.with("menu_target");
    if response.secondary_clicked() {
        if let Some(pos) = response.interact_pointer_pos() {
            let tier = (0..input.tiers.len()).find(|&k| in_tier(pos.y, k));
            let frame = axis.frame_at(view.time_at(pos.x, left, width).clamp(0.0, duration));
            ui.data_mut(|d| d.insert_temp(menu_id, (tier, frame)));
        }
    }
    response.context_menu(|ui| {
        let (tier, frame): (Option<usize>, usize) = ui.data(|d| d.get_temp(menu_id)).unwrap_or((None, input.frame));
        segment_menu(ui, input, tier, frame, commands);
    });
}

/// The label edits offered for the segment under the right-click.
fn segment_menu(
    ui: &mut egui::Ui,
    input: &TimelineInput<'_>,
    tier: Option<usize>,
    frame: usize,
    commands: &mut Vec<Command>,
) {
    let mut push = |ui: &mut egui::Ui, c: Command| {
        commands.push(c);
        ui.close();
    };
    let editing = tier.is_some() && tier == input.edit_tier;
    if editing {
        let segs = input.edit_tier.and_then(|k| input.tiers[k].segments).unwrap_or(&[]);
        if let Some(k) = segment_at(segs, frame) {
            let seg = &segs[k];
            ui.label(format!("{} (frames {}-{})", seg.label, seg.start, seg.end));
            ui.menu_button("Relabel as", |ui| {
                for name in input.inventory.names() {
                    if ui.button(name).clicked() {
                        push(ui, Command::Edit(LabelEdit::Relabel { segment: k, label: name.to_string() }));
                    }
                }
            });
            let split_ok = input.frame > seg.start && input.frame <= seg.end;
            if ui.add_enabled(split_ok, egui::Button::new("Split at the playhead")).clicked() {
                push(ui, Command::Edit(LabelEdit::Split { segment: k, at: input.frame }));
            }
            if ui.add_enabled(k > 0, egui::Button::new("Merge with the previous segment")).clicked() {
                push(ui, Command::Edit(LabelEdit::MergeWithNext { segment: k - 1, keep: Edge::End }));
            }
            if ui.add_enabled(k + 1 < segs.len(), egui::Button::new("Merge with the next segment")).clicked() {
                push(ui, Command::Edit(LabelEdit::MergeWithNext { segment: k, keep: Edge::Start }));
            }
            if ui.button("Delete").clicked() {
                push(ui, Command::Edit(LabelEdit::Delete { segment: k }));
            }
        }
        if let Some((a, b)) = input.selection {
            let (start, end) = (input.axis.frame_at(a), input.axis.frame_at(b));
            ui.menu_button(format!("Insert over the selection (frames {start}-{end})"), |ui| {
                for name in input.inventory.names() {
                    if ui.button(name).clicked() {
                        push(ui, Command::Edit(LabelEdit::Insert { start, end, label: name.to_string() }));
                    }
                }
            });
        } else {
            ui.add_enabled(false, egui::Button::new("Insert: Shift-drag to select a span first"));
        }
        ui.separator();
    }
    if ui.button("Accept the hypothesis as reference").clicked() {
        push(ui, Command::AcceptHypothesis);
    }
    if ui.button("Align the transcription (newest models)").clicked() {
        push(ui, Command::AlignTranscription);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn axis(n: usize) -> TimeAxis {
        let ts: Vec<f64> = (0..n).map(|i| 5.0 + i as f64 * 0.01).collect();
        TimeAxis::new(&ts, 0.01)
    }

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
    fn runs_cover_columns_once_and_merge_neighbours() {
        let a = axis(1000); // 10 s
        let segs = vec![Segment::new("SIL", 0, 99), Segment::new("PoI", 100, 899), Segment::new("RLS", 900, 999)];
        let v = TimeView::fit(a.duration());
        let runs = column_runs(&v, 0.0, 100.0, &a, &segs);
        assert_eq!(runs.len(), 3);
        assert_eq!((runs[0].x0, runs[0].x1, runs[0].segment), (0.0, 10.0, 0));
        assert_eq!((runs[1].x0, runs[1].x1, runs[1].segment), (10.0, 90.0, 1));
        assert_eq!((runs[2].x0, runs[2].x1), (90.0, 100.0));
    }

    #[test]
    fn an_hour_of_tiny_segments_draws_at_most_one_run_per_column() {
        let n = 360_000; // one hour at 100 Hz
        let a = axis(n);
        let segs: Vec<Segment> =
            (0..n / 3).map(|k| Segment::new(if k % 2 == 0 { "PoI" } else { "RLS" }, 3 * k, 3 * k + 2)).collect();
        let runs = column_runs(&TimeView::fit(a.duration()), 0.0, 800.0, &a, &segs);
        assert!(runs.len() <= 800);
        assert!(runs.windows(2).all(|w| w[0].x1 <= w[1].x0));
        // Zoomed in to one second, segments are wide again and merge into runs.
        let runs = column_runs(&TimeView { start: 100.0, span: 1.0 }, 0.0, 800.0, &a, &segs);
        assert!(runs.len() >= 30 && runs.len() <= 40, "{}", runs.len());
    }
}
