//! The menu bar along the top: the File menu, Save, Undo and Redo (named by
//! what they would undo), the Errors, Train and Help windows, the session's
//! folder with its unsaved mark; and the status bar along the bottom (what
//! the last action said, a recovery-file problem).

use super::file_menu::{file_menu_ui, MenuEntry};
use crate::app::{AppState, Command, EditCommand, FileCommand, InspectCommand, TrainingCommand, ViewCommand};

/// Draws the bar.
pub fn top_bar_ui(ui: &mut egui::Ui, state: &AppState, entries: &[MenuEntry], commands: &mut Vec<Command>) {
    let doc = &state.document;
    let (dirty, has) = (doc.is_dirty(), doc.loaded().is_some());
    egui::MenuBar::new().ui(ui, |ui| {
        ui.strong("grasplab");
        file_menu_ui(ui, entries, state.recent_sessions(), commands);
        if ui.add_enabled(has && dirty, egui::Button::new("Save")).on_hover_text("Ctrl+S").clicked() {
            commands.push(FileCommand::Save.into());
        }
        ui.separator();
        let history = doc.history();
        for (name, what, command) in
            [("Undo", history.undo_name(), EditCommand::Undo), ("Redo", history.redo_name(), EditCommand::Redo)]
        {
            let hover = what.map(|w| format!("{name} {w}")).unwrap_or_default();
            if ui.add_enabled(what.is_some(), egui::Button::new(name)).on_hover_text(hover).clicked() {
                commands.push(command.into());
            }
        }
        if ui.add_enabled(has, egui::Button::new("Errors…")).on_hover_text("E: the error inspector").clicked() {
            commands.push(InspectCommand::ToggleWindow.into());
        }
        if ui.button("Train…").on_hover_text("Training runs: train, test and compare systems").clicked() {
            commands.push(TrainingCommand::ToggleWindow.into());
        }
        if ui.button("Help").on_hover_text("F1: the shortcuts").clicked() {
            commands.push(ViewCommand::ToggleHelp.into());
        }
        status_ui(ui, state);
    });
}

/// The session's folder, marked when unsaved.
fn status_ui(ui: &mut egui::Ui, state: &AppState) {
    let doc = &state.document;
    if let Some(l) = doc.loaded() {
        ui.separator();
        let mark = if doc.is_dirty() { " (unsaved changes)" } else { "" };
        ui.label(format!("{}{mark}", l.dir.display()));
    }
}

/// The status bar: a recovery-file problem and the last action's message
/// (kept out of the menu bar, where it pushed the menus around).
pub fn status_bar_ui(ui: &mut egui::Ui, state: &AppState) {
    let doc = &state.document;
    ui.horizontal(|ui| {
        ui.weak("Status:");
        if doc.recovery_problem().is_none() && state.view.status().is_none() {
            ui.weak("ready");
        }
        status_messages(ui, state);
    });
}

fn status_messages(ui: &mut egui::Ui, state: &AppState) {
    let doc = &state.document;
    if let Some(p) = doc.recovery_problem() {
        ui.colored_label(ui.visuals().warn_fg_color, p);
    }
    if let Some(s) = state.view.status() {
        ui.separator();
        let color = if s.error { ui.visuals().warn_fg_color } else { ui.visuals().text_color() };
        ui.colored_label(color, &s.text);
    }
}
