//! The timeline: the thesis's coloured segmentation bar (5.2.1), one tier for
//! the hypothesis (with its label sequence printed above it) and one for the
//! reference, a ruler in seconds and the current frame as a thin white bar.
//!
//! Times come from [`crate::app::time`] ([`TimeAxis`], [`TimeView`]); here
//! [`column_runs`] turns segments into at most one rectangle per pixel column,
//! so a one-hour recording draws as fast as a ten-second one. Everything the
//! user does pushes [`Command`]s: seek, pan and zoom, boundary drags and the
//! right-click menu's label edits.

use egui::{Color32, CornerRadius, Painter, Pos2, Rect, Response, Sense, Stroke, Vec2};

use super::palette::{kind_color, role_color};
use super::playback::{controls_ui, view_controls_ui};
use crate::app::errors::{marks_of, ErrorMark};
use crate::app::time::{format_time, TimeAxis, TimeView};
use crate::app::{AppState, Command, EditCommand, TimeCommand, ViewCommand};
use crate::data::Demonstration;
use crate::model::label_edit::{boundary_range, segment_at, Edge, LabelEdit};
use crate::model::labels::{ClassInventory, ClassRole};
use crate::model::score::ErrorKind;
use crate::model::Segment;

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

/// One tier to draw.
pub struct Tier<'a> {
    /// Its name in the left margin.
    pub name: &'a str,
    /// Its segments (none: the tier says so).
    pub segments: Option<&'a [Segment]>,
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

impl TimelineInput<'_> {
    /// The edited tier's index and segments (an edited tier without labels has none).
    fn edited(&self) -> Option<(usize, &[Segment])> {
        self.edit_tier.and_then(|k| self.tiers.get(k).map(|t| (k, t.segments.unwrap_or(&[]))))
    }
}

/// The width of the tier names' column: the bars, the ruler and the channel
/// plots' data area (`ui::channels`) all start this far from the panel's
/// left edge, so that one time is at one x in all of them.
pub const MARGIN: f32 = 76.0;
const TIER_H: f32 = 22.0;
/// The strip between tiers where error markers go.
const GAP: f32 = 14.0;
const RULER_H: f32 = 20.0;
/// How close (pixels) the pointer must be to a boundary to grab it.
const GRAB_PX: f32 = 5.0;

/// Where things are on screen: the whole widget, the bars right of the tier
/// names, and the time window shown across the bars.
#[derive(Debug, Clone, Copy)]
struct Layout {
    rect: Rect,
    bars: Rect,
    view: TimeView,
    tiers: usize,
}

impl Layout {
    fn new(rect: Rect, view: TimeView, tiers: usize) -> Self {
        let bars = Rect::from_min_max(Pos2::new(rect.left() + MARGIN, rect.top()), rect.max);
        Self { rect, bars, view, tiers }
    }

    /// The widget's height for `tiers` tiers.
    fn height(tiers: usize) -> f32 {
        let n = tiers as f32;
        n * TIER_H + (n - 1.0).max(0.0) * GAP + 4.0 + RULER_H
    }

    fn left(&self) -> f32 {
        self.bars.left()
    }

    fn width(&self) -> f32 {
        self.bars.width().max(1.0)
    }

    fn x_of(&self, t: f64) -> f32 {
        self.view.x_of(t, self.left(), self.width())
    }

    fn time_at(&self, x: f32) -> f64 {
        self.view.time_at(x, self.left(), self.width())
    }

    /// The time under `x`, inside a recording of `duration`.
    fn time_in(&self, x: f32, duration: f64) -> f64 {
        self.time_at(x).clamp(0.0, duration)
    }

    fn tier_top(&self, k: usize) -> f32 {
        self.rect.top() + k as f32 * (TIER_H + GAP)
    }

    fn tier_bar(&self, k: usize) -> Rect {
        let top = self.tier_top(k);
        Rect::from_min_max(Pos2::new(self.left(), top), Pos2::new(self.bars.right(), top + TIER_H))
    }

    fn in_tier(&self, y: f32, k: usize) -> bool {
        y >= self.tier_top(k) && y <= self.tier_top(k) + TIER_H
    }

    fn tiers_bottom(&self) -> f32 {
        self.tier_top(self.tiers.saturating_sub(1)) + TIER_H
    }

    fn ruler_top(&self) -> f32 {
        self.rect.bottom() - RULER_H
    }

    /// The x extent of frames `a..=b`.
    fn span_x(&self, axis: &TimeAxis, (a, b): (usize, usize)) -> (f32, f32) {
        (self.x_of(axis.frame_start(a)), self.x_of(axis.frame_end(b)))
    }
}

/// A boundary being dragged: which segment edge, and the frame it would move to.
#[derive(Debug, Clone, Copy, PartialEq)]
struct BoundaryDrag {
    segment: usize,
    edge: Edge,
    to: usize,
}

/// The segment edge within [`GRAB_PX`] of `x`, if any: (segment, edge, x of the edge).
fn boundary_near(layout: &Layout, axis: &TimeAxis, segments: &[Segment], x: f32) -> Option<(usize, Edge, f32)> {
    let t = layout.time_at(x);
    // Only the segments around the pointer: O(log n) however long the recording.
    let k = segments.partition_point(|s| axis.frame_end(s.end) < t);
    let mut best: Option<(usize, Edge, f32)> = None;
    for (j, s) in segments.iter().enumerate().take(k + 2).skip(k.saturating_sub(1)) {
        for (edge, tb) in [(Edge::Start, axis.frame_start(s.start)), (Edge::End, axis.frame_end(s.end))] {
            let bx = layout.x_of(tb);
            let d = (bx - x).abs();
            if d <= GRAB_PX && best.is_none_or(|(_, _, b)| d < (b - x).abs()) {
                best = Some((j, edge, bx));
            }
        }
    }
    best
}

/// The edited tier's boundary under `pos`, if the pointer is on that tier.
fn grab(layout: &Layout, input: &TimelineInput<'_>, pos: Pos2) -> Option<(usize, Edge, f32)> {
    let (k, segs) = input.edited()?;
    if !layout.in_tier(pos.y, k) {
        return None;
    }
    boundary_near(layout, input.axis, segs, pos.x)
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

/// The bottom panel's content for the shown demonstration: its reference
/// transcription and hypothesis as text, the timeline, the playback bar.
pub fn timeline_panel(ui: &mut egui::Ui, state: &AppState, demo: &Demonstration, commands: &mut Vec<Command>) {
    let Some(loaded) = state.session() else { return };
    let view = &state.view;
    ui.add_space(4.0);
    // One line each, cut at the panel's edge: an hour's transcription
    // wrapped would be hundreds of lines and tens of thousands of glyphs.
    // The reference tier's labels as they are now (after a relabel too); the
    // transcription only when the demonstration has no reference labels.
    let reference = match &demo.reference {
        Some(r) => {
            let labels: Vec<&str> = r.iter().map(|s| s.label.as_str()).collect();
            format!("{} ({}): reference  {}", demo.id, demo.user, labels.join(" "))
        }
        None => {
            format!("{} ({}): no reference labels; transcription  {}", demo.id, demo.user, demo.transcription.join(" "))
        }
    };
    ui.add(egui::Label::new(reference).truncate());
    // The hypothesis printed just above the bar, as in the thesis's figures.
    match &demo.hypothesis {
        Some(h) => {
            let labels: Vec<&str> = h.segments.iter().map(|s| s.label.as_str()).collect();
            let text = format!("hypothesis ({}): {}", h.model_set, labels.join(" "));
            ui.add(egui::Label::new(egui::RichText::new(text).monospace()).truncate());
        }
        None => {
            ui.monospace("hypothesis: none stored");
        }
    }
    let mut tiers = vec![
        Tier { name: "hypothesis", segments: demo.hypothesis.as_ref().map(|h| h.segments.as_slice()) },
        Tier { name: "reference", segments: demo.reference.as_deref() },
    ];
    // The simulator's ground truth, when the session has it (a simulated
    // session): what the reference and the hypothesis are checked against.
    if let Some(truth) = demo.truth.as_deref() {
        tiers.push(Tier { name: "truth", segments: Some(truth) });
    }
    // A training run shown from the training window, below the reference:
    // its hypothesis of this demonstration ("(none)" when it did not
    // recognise it, e.g. a training demonstration).
    if let Some(run) = view.shown_run() {
        let result = loaded.session.results.iter().find(|r| r.model_set == run && r.demo == demo.id);
        tiers.push(Tier { name: run, segments: result.map(|r| r.segments.as_slice()) });
    }
    let names: Vec<String> = tiers.iter().map(|t| t.name.to_string()).collect();
    legend_ui(ui, &names, view, commands);
    tiers.retain(|t| !view.tier_hidden(t.name));
    // The error markers go between the hypothesis and the reference: only
    // when both are shown, one above the other.
    let marks = tiers.len() >= 2 && tiers[0].name == "hypothesis" && tiers[1].name == "reference";
    let edit_tier = tiers.iter().position(|t| t.name == "reference");
    let input = TimelineInput {
        axis: view.axis(),
        inventory: &loaded.session.inventory,
        tiers,
        edit_tier,
        errors: if marks { marks_of(loaded, view.selected()) } else { Vec::new() },
        highlight: view.highlight().filter(|(d, _)| *d == demo.id).map(|(_, s)| s),
        selection: view.selection(),
        frame: view.frame(),
        view: view.time_view(),
    };
    timeline_ui(ui, &input, commands);
    if let Some(run) = view.shown_run() {
        ui.horizontal(|ui| {
            ui.weak(format!("Bottom tier: the hypotheses of training run {run}"));
            if ui.small_button("Hide the run tier").clicked() {
                commands.push(ViewCommand::ShowRun(None).into());
            }
        });
    }
    controls_ui(ui, view.playback(), view.axis(), commands);
    ui.add_space(4.0);
}

/// The tiers' colour legend (the thesis's role colours and the error
/// markers'), a checkbox per tier to show or hide it, the go-to-time field
/// and "Zoom to fit".
fn legend_ui(ui: &mut egui::Ui, tiers: &[String], view: &crate::app::View, commands: &mut Vec<Command>) {
    ui.horizontal_wrapped(|ui| {
        ui.spacing_mut().item_spacing.x = 4.0;
        let swatch = |ui: &mut egui::Ui, color: Color32, text: &str| {
            let (r, _) = ui.allocate_exact_size(Vec2::new(12.0, 12.0), Sense::hover());
            ui.painter().rect(
                r,
                CornerRadius::same(2),
                color,
                Stroke::new(1.0, Color32::from_gray(120)),
                egui::StrokeKind::Inside,
            );
            ui.small(text);
        };
        for (role, text) in [
            (ClassRole::Silence, "silence"),
            (ClassRole::Grasp, "grasp"),
            (ClassRole::Release, "release"),
            (ClassRole::Garbage, "garbage"),
        ] {
            swatch(ui, role_color(Some(role)), text);
        }
        ui.separator();
        for kind in [ErrorKind::Insertion, ErrorKind::Deletion, ErrorKind::Substitution] {
            swatch(ui, kind_color(kind), kind.name());
        }
        ui.separator();
        ui.small("tiers:");
        for name in tiers {
            let mut shown = !view.tier_hidden(name);
            if ui.checkbox(&mut shown, name.as_str()).on_hover_text(format!("Show or hide the {name} tier")).changed() {
                commands.push(ViewCommand::ToggleTier(name.clone()).into());
            }
        }
        ui.separator();
        view_controls_ui(ui, view.axis(), commands);
    });
}

/// Where the timeline's bars were last drawn (left and right x), for the
/// channel plots to put their data area under them.
pub fn bars_x(ctx: &egui::Context) -> Option<(f32, f32)> {
    ctx.data(|d| d.get_temp(bars_id()))
}

fn bars_id() -> egui::Id {
    egui::Id::unique("timeline bars x")
}

/// Draws the tiers and the ruler and pushes the commands of the user's input:
/// seek, pan and zoom; dragging a boundary of the edited tier; Shift-drag to
/// select; the right-click menu of label edits.
pub fn timeline_ui(ui: &mut egui::Ui, input: &TimelineInput<'_>, commands: &mut Vec<Command>) {
    let size = Vec2::new(ui.available_width(), Layout::height(input.tiers.len()));
    let (rect, response) = ui.allocate_exact_size(size, Sense::click_and_drag());
    response.widget_info(|| egui::WidgetInfo::labeled(egui::Role::Slider, true, "Timeline"));
    let layout = Layout::new(rect, input.view, input.tiers.len());
    // The channel plots put their data area under the bars (one time-to-x
    // mapping for both): they read where the bars were drawn.
    ui.ctx().data_mut(|d| d.insert_temp(bars_id(), (layout.bars.left(), layout.bars.right())));
    let painter = ui.painter_at(rect);
    // The selection goes under the tiers' outlines.
    draw_tiers(ui, &painter, &layout, input);
    draw_error_marks(&painter, &layout, input);
    draw_selection_and_highlight(&painter, &layout, input);
    draw_ruler(ui, &painter, &layout, input.axis);
    draw_playhead(&painter, &layout, input);
    pointer_input(ui, &response, &painter, &layout, input, commands);
    pan_and_zoom(ui, &response, &layout, commands);
    context_menu(ui, &response, &layout, input, commands);
    if let Some(text) = response.hover_pos().and_then(|p| hover_text(&layout, input, p)) {
        response.on_hover_text_at_pointer(text);
    }
}

/// Each tier: its name, its segments in their roles' colours (labelled
/// where they fit), its outline.
fn draw_tiers(ui: &egui::Ui, painter: &Painter, layout: &Layout, input: &TimelineInput<'_>) {
    let text_color = ui.visuals().text_color();
    let font = egui::FontId::proportional(12.0);
    for (k, tier) in input.tiers.iter().enumerate() {
        let bar = layout.tier_bar(k);
        // The edited tier's name is strong; a long name is cut with an
        // ellipsis to the names' column (its tooltip has it whole).
        let color = if input.edit_tier == Some(k) { ui.visuals().strong_text_color() } else { text_color };
        let name = fit_name(ui, tier.name, &font, MARGIN - 6.0);
        let name_at = Pos2::new(layout.rect.left() + 2.0, bar.center().y);
        painter.text(name_at, egui::Align2::LEFT_CENTER, name, font.clone(), color);
        painter.rect_filled(bar, CornerRadius::ZERO, ui.visuals().extreme_bg_color);
        let Some(segments) = tier.segments else {
            let at = bar.left_center() + Vec2::new(6.0, 0.0);
            painter.text(at, egui::Align2::LEFT_CENTER, "(none)", font.clone(), Color32::GRAY);
            continue;
        };
        for run in column_runs(&layout.view, layout.left(), layout.width(), input.axis, segments) {
            let seg = &segments[run.segment];
            let r = Rect::from_min_max(Pos2::new(run.x0, bar.top()), Pos2::new(run.x1, bar.bottom()));
            painter.rect_filled(r, CornerRadius::ZERO, role_color(input.inventory.role_of(&seg.label)));
            // The label where it fits: measured once per run, never per frame.
            if run.x1 - run.x0 > 8.0 * seg.label.len() as f32 + 6.0 {
                painter.text(r.center(), egui::Align2::CENTER_CENTER, &seg.label, font.clone(), Color32::WHITE);
            }
        }
        let outline = Stroke::new(1.0, Color32::from_gray(90));
        painter.rect_stroke(bar, CornerRadius::ZERO, outline, egui::StrokeKind::Inside);
    }
}

/// `name` as it fits in `width` points: whole, or cut with an ellipsis.
fn fit_name(ui: &egui::Ui, name: &str, font: &egui::FontId, width: f32) -> String {
    let fits = |t: &str| {
        ui.ctx().fonts_mut(|f| f.layout_no_wrap(t.to_string(), font.clone(), Color32::WHITE).size().x) <= width
    };
    if fits(name) {
        return name.to_string();
    }
    let chars: Vec<char> = name.chars().collect();
    (1..chars.len())
        .rev()
        .map(|n| format!("{}…", chars[..n].iter().collect::<String>()))
        .find(|t| fits(t))
        .unwrap_or_else(|| "…".to_string())
}

/// What the pointer is over, in words: a tier's name (whole), or a
/// segment's label, start, end, duration and score.
fn hover_text(layout: &Layout, input: &TimelineInput<'_>, pos: Pos2) -> Option<String> {
    let k = (0..input.tiers.len()).find(|&k| layout.in_tier(pos.y, k))?;
    let tier = &input.tiers[k];
    let edit = if input.edit_tier == Some(k) {
        " (the tier you edit: drag its boundaries, right-click a segment)"
    } else {
        ""
    };
    if pos.x < layout.left() {
        return Some(format!("{}{edit}", tier.name));
    }
    let segments = tier.segments?;
    let frame = input.axis.frame_at(layout.time_at(pos.x));
    let seg = &segments[segment_at(segments, frame)?];
    let (t0, t1) = (input.axis.frame_start(seg.start), input.axis.frame_end(seg.end));
    let score = if seg.score == 0.0 { "not scored".to_string() } else { format!("log-likelihood {:.1}", seg.score) };
    Some(format!(
        "{}: {}\n{t0:.2} s to {t1:.2} s ({:.2} s), frames {} to {}\n{score}",
        tier.name,
        seg.label,
        t1 - t0,
        seg.start,
        seg.end
    ))
}

/// Error markers in the strip under the first tier: one box per error,
/// never narrower than 3 px so a one-frame insertion still shows. Zoomed
/// out, a marker that starts inside the one drawn before it is skipped, so
/// an hour of errors draws at most one box per pixel column.
fn draw_error_marks(painter: &Painter, layout: &Layout, input: &TimelineInput<'_>) {
    if input.tiers.len() < 2 {
        return;
    }
    let (left, right) = (layout.left(), layout.bars.right());
    let strip_top = layout.tier_top(0) + TIER_H + 2.0;
    let mut drawn_to = f32::NEG_INFINITY;
    for e in &input.errors {
        let (x0, x1) = layout.span_x(input.axis, e.span);
        if x1 < left || x0 > right || x0.max(left) < drawn_to {
            continue;
        }
        let (x0, x1) = (x0.max(left), x1.min(right).max(x0.max(left) + 3.0));
        drawn_to = x1.max(x0 + 1.0);
        let r = Rect::from_min_max(Pos2::new(x0, strip_top), Pos2::new(x1, strip_top + GAP - 4.0));
        // A dark outline: neighbouring markers of one kind stay apart.
        let outline = Stroke::new(1.0, Color32::from_gray(15));
        painter.rect(r, CornerRadius::same(2), kind_color(e.kind), outline, egui::StrokeKind::Inside);
        if x1 - x0 > 10.0 {
            let letter = match e.kind {
                ErrorKind::Substitution => "S",
                ErrorKind::Deletion => "D",
                ErrorKind::Insertion => "I",
            };
            let font = egui::FontId::monospace(9.0);
            painter.text(r.center(), egui::Align2::CENTER_CENTER, letter, font, Color32::BLACK);
        }
    }
}

/// The selected span, shaded, and the inspector's error span, outlined.
fn draw_selection_and_highlight(painter: &Painter, layout: &Layout, input: &TimelineInput<'_>) {
    let (top, bottom) = (layout.rect.top(), layout.tiers_bottom());
    if let Some((a, b)) = input.selection {
        let (x0, x1) = (layout.x_of(a.min(b)), layout.x_of(a.max(b)));
        let r =
            Rect::from_min_max(Pos2::new(x0.max(layout.left()), top), Pos2::new(x1.min(layout.bars.right()), bottom));
        painter.rect_filled(r, CornerRadius::ZERO, Color32::from_white_alpha(40));
    }
    if let Some(span) = input.highlight {
        let (x0, x1) = layout.span_x(input.axis, span);
        let r = Rect::from_min_max(Pos2::new(x0, top), Pos2::new(x1.max(x0 + 2.0), bottom));
        let stroke = Stroke::new(2.0, Color32::from_rgb(255, 255, 120));
        painter.rect_stroke(r, CornerRadius::ZERO, stroke, egui::StrokeKind::Outside);
    }
}

/// The ruler: round ticks at least 70 px apart, labelled in seconds or minutes.
fn draw_ruler(ui: &egui::Ui, painter: &Painter, layout: &Layout, axis: &TimeAxis) {
    let text_color = ui.visuals().text_color();
    let font = egui::FontId::proportional(12.0);
    let ruler_top = layout.ruler_top();
    let step = layout.view.tick_step(layout.width(), 70.0);
    for t in layout.view.ticks(step) {
        if t > axis.duration() + 1e-9 {
            break;
        }
        let x = layout.x_of(t);
        painter.line_segment([Pos2::new(x, ruler_top), Pos2::new(x, ruler_top + 5.0)], Stroke::new(1.0, text_color));
        let at = Pos2::new(x + 2.0, ruler_top + 4.0);
        painter.text(at, egui::Align2::LEFT_TOP, format_time(t, step), font.clone(), text_color);
    }
}

/// The current frame: a thin white bar over every tier, as in the thesis,
/// with a small handle above the bars so it shows even on the left edge.
fn draw_playhead(painter: &Painter, layout: &Layout, input: &TimelineInput<'_>) {
    if input.axis.is_empty() {
        return;
    }
    let x = layout.x_of(input.axis.frame_start(input.frame));
    if x < layout.left() - 1.0 || x > layout.bars.right() + 1.0 {
        return;
    }
    let (x, top, ruler_top) = (x.max(layout.left() + 1.0), layout.rect.top(), layout.ruler_top());
    painter.line_segment([Pos2::new(x, top), Pos2::new(x, ruler_top)], Stroke::new(2.0, Color32::WHITE));
    painter.add(egui::Shape::convex_polygon(
        vec![Pos2::new(x - 5.0, ruler_top), Pos2::new(x + 5.0, ruler_top), Pos2::new(x, ruler_top + 6.0)],
        Color32::WHITE,
        Stroke::NONE,
    ));
}

/// The primary button: dragging a boundary of the edited tier, Shift-drag
/// to select a span, click or drag elsewhere to scrub. What is being dragged
/// is kept in egui's memory between frames.
fn pointer_input(
    ui: &egui::Ui,
    response: &Response,
    painter: &Painter,
    layout: &Layout,
    input: &TimelineInput<'_>,
    commands: &mut Vec<Command>,
) {
    let (drag_id, select_id) = (response.id.with("boundary_drag"), response.id.with("select_anchor"));
    if response.hover_pos().and_then(|p| grab(layout, input, p)).is_some() {
        ui.ctx().set_cursor_icon(egui::CursorIcon::ResizeHorizontal);
    }
    let dragging: Option<BoundaryDrag> = ui.data(|d| d.get_temp(drag_id));
    if response.drag_started_by(egui::PointerButton::Primary) {
        start_drag(ui, response, layout, input, (drag_id, select_id));
    }
    let dragging = dragging.or_else(|| ui.data(|d| d.get_temp(drag_id)));
    let select_anchor: Option<f64> = ui.data(|d| d.get_temp(select_id));
    let duration = input.axis.duration();
    if let (Some(drag), Some((k, segs))) = (dragging, input.edited()) {
        drag_boundary(ui, response, painter, layout, input.axis, (k, segs), drag, drag_id, commands);
    } else if let Some(anchor) = select_anchor {
        if let Some(pos) = response.interact_pointer_pos() {
            let t = layout.time_in(pos.x, duration);
            commands.push(TimeCommand::Select(Some((anchor.min(t), anchor.max(t)))).into());
        }
        if response.drag_stopped() {
            ui.data_mut(|d| d.remove::<f64>(select_id));
        }
    } else if let Some(pos) = response.interact_pointer_pos() {
        // Click or drag scrubs.
        let primary = ui.input(|i| i.pointer.primary_down() || i.pointer.primary_released());
        if primary && (response.clicked() || response.dragged_by(egui::PointerButton::Primary)) {
            commands.push(TimeCommand::Seek(layout.time_in(pos.x, duration)).into());
        }
    }
}

/// A primary drag starts: on a boundary of the edited tier it grabs the
/// boundary; with Shift it anchors a selection.
fn start_drag(
    ui: &egui::Ui,
    response: &Response,
    layout: &Layout,
    input: &TimelineInput<'_>,
    (drag_id, select_id): (egui::Id, egui::Id),
) {
    let origin = ui.input(|i| i.pointer.press_origin()).or(response.hover_pos());
    let edit = input.edited();
    if let Some((segment, edge, _)) = origin.and_then(|p| grab(layout, input, p)) {
        let to = match edge {
            Edge::Start => edit.map_or(0, |(_, s)| s[segment].start),
            Edge::End => edit.map_or(0, |(_, s)| s[segment].end + 1),
        };
        ui.data_mut(|d| d.insert_temp(drag_id, BoundaryDrag { segment, edge, to }));
    } else if ui.input(|i| i.modifiers.shift) {
        if let Some(p) = origin {
            let t = layout.time_in(p.x, input.axis.duration());
            ui.data_mut(|d| d.insert_temp(select_id, t));
        }
    }
}

/// A boundary follows the pointer (inside the frames it may move to), drawn
/// as a yellow line; when the drag ends the move is pushed as a label edit.
#[allow(clippy::too_many_arguments)]
fn drag_boundary(
    ui: &egui::Ui,
    response: &Response,
    painter: &Painter,
    layout: &Layout,
    axis: &TimeAxis,
    (tier, segs): (usize, &[Segment]),
    mut drag: BoundaryDrag,
    drag_id: egui::Id,
    commands: &mut Vec<Command>,
) {
    if let Some(pos) = response.interact_pointer_pos() {
        let (min, max) = boundary_range(segs, drag.segment, drag.edge, axis.len());
        drag.to = boundary_frame(axis, layout.time_at(pos.x)).clamp(min, max.max(min));
        ui.data_mut(|d| d.insert_temp(drag_id, drag));
    }
    let x = layout.x_of(axis.frame_start(drag.to));
    let top = layout.tier_top(tier);
    painter
        .line_segment([Pos2::new(x, top - 3.0), Pos2::new(x, top + TIER_H + 3.0)], Stroke::new(3.0, Color32::YELLOW));
    if !response.drag_stopped() {
        return;
    }
    ui.data_mut(|d| d.remove::<BoundaryDrag>(drag_id));
    let unchanged = match drag.edge {
        Edge::Start => segs.get(drag.segment).is_some_and(|s| s.start == drag.to),
        Edge::End => segs.get(drag.segment).is_some_and(|s| s.end + 1 == drag.to),
    };
    if !unchanged {
        let edit = LabelEdit::MoveBoundary { segment: drag.segment, edge: drag.edge, to: drag.to };
        commands.push(EditCommand::Label(edit).into());
    }
}

/// Ctrl+scroll zooms about the pointer; scroll or a secondary/middle drag pans.
fn pan_and_zoom(ui: &egui::Ui, response: &Response, layout: &Layout, commands: &mut Vec<Command>) {
    let (view, width) = (layout.view, layout.width());
    if response.dragged_by(egui::PointerButton::Secondary) || response.dragged_by(egui::PointerButton::Middle) {
        let dx = response.drag_delta().x;
        commands.push(TimeCommand::SetView(view.panned(-(dx as f64) / width as f64 * view.span)).into());
    }
    if !response.hovered() {
        return;
    }
    let (zoom, scroll, pointer) = ui.input(|i| (i.zoom_delta(), i.smooth_scroll_delta(), i.pointer.hover_pos()));
    if zoom != 1.0 {
        let anchor = pointer.map_or(view.start + view.span / 2.0, |p| layout.time_at(p.x));
        commands.push(TimeCommand::SetView(view.zoomed(zoom as f64, anchor)).into());
    } else {
        // Vertical wheels pan too: most mice have no horizontal wheel.
        let d = if scroll.x != 0.0 { scroll.x } else { scroll.y };
        if d != 0.0 {
            commands.push(TimeCommand::SetView(view.panned(-(d as f64) / width as f64 * view.span)).into());
        }
    }
}

/// The right-click menu, about what was under the pointer when it opened.
fn context_menu(
    ui: &egui::Ui,
    response: &Response,
    layout: &Layout,
    input: &TimelineInput<'_>,
    commands: &mut Vec<Command>,
) {
    let menu_id = response.id.with("menu_target");
    if response.secondary_clicked() {
        if let Some(pos) = response.interact_pointer_pos() {
            let tier = (0..input.tiers.len()).find(|&k| layout.in_tier(pos.y, k));
            let frame = input.axis.frame_at(layout.time_in(pos.x, input.axis.duration()));
            ui.data_mut(|d| d.insert_temp(menu_id, (tier, frame)));
        }
    }
    response.context_menu(|ui| {
        let (tier, frame): (Option<usize>, usize) = ui.data(|d| d.get_temp(menu_id)).unwrap_or((None, input.frame));
        let mut push = |ui: &mut egui::Ui, c: Command| {
            commands.push(c);
            ui.close();
        };
        if tier.is_some() && tier == input.edit_tier {
            segment_menu(ui, input, frame, &mut push);
            insert_menu(ui, input, &mut push);
            ui.separator();
        }
        if ui.button("Accept the hypothesis as reference").clicked() {
            push(ui, EditCommand::AcceptHypothesis.into());
        }
        if ui.button("Align the transcription (newest models)").clicked() {
            push(ui, EditCommand::AlignTranscription.into());
        }
    });
}

/// The label edits offered for the edited tier's segment at `frame`.
fn segment_menu(
    ui: &mut egui::Ui,
    input: &TimelineInput<'_>,
    frame: usize,
    push: &mut impl FnMut(&mut egui::Ui, Command),
) {
    let segs = input.edited().map_or(&[][..], |(_, s)| s);
    let Some(k) = segment_at(segs, frame) else { return };
    let seg = &segs[k];
    let mut edit = |ui: &mut egui::Ui, e: LabelEdit| push(ui, EditCommand::Label(e).into());
    ui.label(format!("{} (frames {}-{})", seg.label, seg.start, seg.end));
    ui.menu_button("Relabel as", |ui| {
        for name in input.inventory.names() {
            if ui.button(name).clicked() {
                edit(ui, LabelEdit::Relabel { segment: k, label: name.to_string() });
            }
        }
    });
    let split_ok = input.frame > seg.start && input.frame <= seg.end;
    if ui.add_enabled(split_ok, egui::Button::new("Split at the playhead")).clicked() {
        edit(ui, LabelEdit::Split { segment: k, at: input.frame });
    }
    if ui.add_enabled(k > 0, egui::Button::new("Merge with the previous segment")).clicked() {
        edit(ui, LabelEdit::MergeWithNext { segment: k - 1, keep: Edge::End });
    }
    if ui.add_enabled(k + 1 < segs.len(), egui::Button::new("Merge with the next segment")).clicked() {
        edit(ui, LabelEdit::MergeWithNext { segment: k, keep: Edge::Start });
    }
    if ui.button("Delete").clicked() {
        edit(ui, LabelEdit::Delete { segment: k });
    }
}

/// A new segment over the selection, in any class.
fn insert_menu(ui: &mut egui::Ui, input: &TimelineInput<'_>, push: &mut impl FnMut(&mut egui::Ui, Command)) {
    let Some((a, b)) = input.selection else {
        ui.add_enabled(false, egui::Button::new("Insert: Shift-drag to select a span first"));
        return;
    };
    let (start, end) = (input.axis.frame_at(a), input.axis.frame_at(b));
    ui.menu_button(format!("Insert over the selection (frames {start}-{end})"), |ui| {
        for name in input.inventory.names() {
            if ui.button(name).clicked() {
                push(ui, EditCommand::Label(LabelEdit::Insert { start, end, label: name.to_string() }).into());
            }
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    fn axis(n: usize) -> TimeAxis {
        let ts: Vec<f64> = (0..n).map(|i| 5.0 + i as f64 * 0.01).collect();
        TimeAxis::new(&ts, 0.01)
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
