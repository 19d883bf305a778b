//! The error inspector (issue 4 item 9): every insertion, deletion and
//! substitution of the stored hypotheses in one table, counted per model set
//! as the browser counts them ([`crate::app::errors`]); a
//! click jumps to it with its span highlighted in both tiers; a click on a
//! confusion-matrix cell filters the table to that pair of labels.

use super::confusion::confusion_heatmap;
use super::palette::kind_color;
use super::windows::{AppWindow, WindowContext};
use crate::app::errors::{all_errors, tallies, InspectorState, Located};
use crate::app::{Command, InspectCommand, LoadedSession};
use crate::model::score::ErrorKind;

/// The text of an error's row (tests find rows by it).
pub fn row_label(loaded: &LoadedSession, e: &Located<'_>) -> String {
    let d = &loaded.session.demonstrations[e.demo];
    let t0 = d.timestamps.first().copied().unwrap_or(0.0);
    let t = d.timestamps.get(e.start_frame()).map_or(0.0, |t| t - t0);
    let or_dash = |l: &Option<String>| l.clone().unwrap_or_else(|| "-".into());
    let (r, h) = (or_dash(&e.record.reference), or_dash(&e.record.hypothesis));
    format!("{}  {}  {r} -> {h}  {t:.2} s", e.record.kind.name(), d.id)
}

/// The inspector's window, open while the view says so.
#[derive(Debug, Default)]
pub struct InspectorWindow;

impl AppWindow for InspectorWindow {
    fn show(&mut self, ctx: &egui::Context, app: &WindowContext<'_>, commands: &mut Vec<Command>) {
        let state = app.state.view.inspector();
        if let (true, Some(l)) = (state.open, app.state.session()) {
            inspector_window(ctx, l, state, commands);
        }
    }
}

fn inspector_window(ctx: &egui::Context, loaded: &LoadedSession, state: &InspectorState, commands: &mut Vec<Command>) {
    let mut open = state.open;
    egui::Window::new("Errors").open(&mut open).default_size([460.0, 420.0]).show(ctx, |ui| {
        let errors = all_errors(loaded);
        let (mut s, mut d, mut i) = (0, 0, 0);
        for e in &errors {
            match e.record.kind {
                ErrorKind::Substitution => s += 1,
                ErrorKind::Deletion => d += 1,
                ErrorKind::Insertion => i += 1,
            }
        }
        for t in tallies(loaded) {
            ui.label(t.describe());
        }
        ui.label(format!("{} errors listed: {s} substitutions, {d} deletions, {i} insertions", errors.len()));
        ui.horizontal(|ui| match &state.filter {
            Some(cell) => {
                ui.label(format!("Showing {} only", cell.describe()));
                if ui.button("Show all").clicked() {
                    commands.push(InspectCommand::Filter(None).into());
                }
            }
            None => {
                ui.weak("Click a cell of the confusion matrix to filter.");
            }
        });
        ui.separator();
        for (name, confusion) in &loaded.confusion {
            egui::CollapsingHeader::new(format!("Confusion matrix ({name})")).default_open(true).show(ui, |ui| {
                ui.push_id(name, |ui| {
                    if let Some(cell) = confusion_heatmap(ui, confusion, state.filter.as_ref()) {
                        commands.push(InspectCommand::Filter(Some(cell)).into());
                    }
                });
            });
        }
        ui.separator();
        let shown: Vec<(usize, &Located<'_>)> =
            errors.iter().enumerate().filter(|(_, e)| state.filter.as_ref().is_none_or(|f| e.cell() == *f)).collect();
        if shown.is_empty() {
            ui.label("No errors to show.");
            return;
        }
        let row_h = ui.text_style_height(&egui::TextStyle::Body) + 4.0;
        egui::ScrollArea::vertical().auto_shrink([false, false]).show_rows(ui, row_h, shown.len(), |ui, rows| {
            for (index, e) in &shown[rows] {
                ui.horizontal(|ui| {
                    let (rect, _) = ui.allocate_exact_size(egui::vec2(10.0, 10.0), egui::Sense::hover());
                    ui.painter().rect_filled(rect, 2.0, kind_color(e.record.kind));
                    let selected = state.current == Some(*index);
                    if ui.selectable_label(selected, row_label(loaded, e)).clicked() {
                        commands.push(InspectCommand::ShowError(*index).into());
                    }
                });
            }
        });
    });
    if open != state.open {
        commands.push(InspectCommand::ToggleWindow.into());
    }
}
