//! The app's small modal windows: the offer of edits found in a recovery
//! file, the unsaved-changes question, and the error window.

use super::windows::{AppWindow, WindowContext};
use crate::app::recovery::Recovery;
use crate::app::{Command, EditCommand, FileCommand, Pending, Resolution};

/// The recovery offer and the unsaved-changes question, shown while the
/// document has them.
#[derive(Debug, Default)]
pub struct Questions;

impl AppWindow for Questions {
    fn show(&mut self, ctx: &egui::Context, app: &WindowContext<'_>, commands: &mut Vec<Command>) {
        let doc = &app.state.document;
        if let Some(r) = doc.recovery_offer() {
            recovery_offer(ctx, r, commands);
        }
        if let Some(p) = doc.pending() {
            save_question(ctx, p, commands);
        }
    }
}

fn recovery_offer(ctx: &egui::Context, r: &Recovery, commands: &mut Vec<Command>) {
    egui::Window::new("Unsaved edits found").collapsible(false).resizable(false).show(ctx, |ui| {
        ui.label(format!(
            "This session has {} unsaved edit(s) from an earlier run that did not save or quit normally:",
            // The edits listed below, not the patches they merge into.
            r.edits.len()
        ));
        for e in r.edits.iter().rev().take(8) {
            ui.monospace(e);
        }
        if r.edits.len() > 8 {
            ui.label(format!("... and {} more", r.edits.len() - 8));
        }
        ui.horizontal(|ui| {
            if ui.button("Restore the edits").clicked() {
                commands.push(EditCommand::RestoreRecovery.into());
            }
            if ui.button("Discard them").clicked() {
                commands.push(EditCommand::DiscardRecovery.into());
            }
        });
    });
}

fn save_question(ctx: &egui::Context, p: &Pending, commands: &mut Vec<Command>) {
    let what = match p {
        Pending::Close => "closing".to_string(),
        Pending::Open(d) => format!("opening {}", d.display()),
    };
    egui::Window::new("Save the changes?").collapsible(false).resizable(false).show(ctx, |ui| {
        ui.label(format!("The session has unsaved changes. Save them before {what}?"));
        ui.horizontal(|ui| {
            for (label, answer) in [
                ("Save", Resolution::Save),
                ("Discard the changes", Resolution::Discard),
                ("Cancel", Resolution::Cancel),
            ] {
                if ui.button(label).clicked() {
                    commands.push(FileCommand::Resolve(answer).into());
                }
            }
        });
    });
}

/// The error window: what the last failed action said, until OK.
#[derive(Debug, Default)]
pub struct ErrorWindow {
    shown: Option<(&'static str, String)>,
}

impl ErrorWindow {
    /// Shows an error (replacing one already shown).
    pub fn show_error(&mut self, title: &'static str, text: String) {
        self.shown = Some((title, text));
    }

    /// The message shown, if any.
    pub fn message(&self) -> Option<&str> {
        self.shown.as_ref().map(|(_, m)| m.as_str())
    }
}

impl AppWindow for ErrorWindow {
    fn show(&mut self, ctx: &egui::Context, _app: &WindowContext<'_>, _commands: &mut Vec<Command>) {
        let Some((title, message)) = &self.shown else { return };
        let mut dismissed = false;
        egui::Window::new(*title).collapsible(false).resizable(false).show(ctx, |ui| {
            ui.label(message);
            dismissed = ui.button("OK").clicked();
        });
        if dismissed {
            self.shown = None;
        }
    }
}
