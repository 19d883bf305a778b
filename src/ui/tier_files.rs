//! The tier windows (issue 5), over the same functions as `grasplab export
//! tiers` and `grasplab import tiers` ([`crate::ingest::tiers`]):
//!
//! - [`ExportDialog`]: the reference and the hypothesis of the current or of
//!   every demonstration; Export asks where (the [`super::path_prompt`]
//!   window), whose answer is [`crate::app::FileCommand::ExportTiers`];
//! - [`TierImportDialog`]: pick a tier of a file read by the app
//!   ([`TierFile`]); its button pushes [`EditCommand::ReplaceReference`].

use super::path_prompt::PathRequest;
use super::windows::{AppWindow, WindowContext};
use crate::app::tier_file::TierFile;
use crate::app::{Command, EditCommand};
use crate::data::Session;
use crate::ingest::tiers::{TierFormat, EXPORT_FORMATS};

/// The export window's choices.
#[derive(Debug, Clone)]
pub struct ExportDialog {
    /// Whether the window is shown.
    pub open: bool,
    /// The format.
    pub format: TierFormat,
    /// Every demonstration (else the current one).
    pub all: bool,
    /// Where to export, asked for (the shell opens the path window on it).
    pub asked: Option<PathRequest>,
}

impl Default for ExportDialog {
    fn default() -> Self {
        Self { open: false, format: TierFormat::Eaf, all: false, asked: None }
    }
}

impl ExportDialog {
    /// Draws the window; Export asks where (the path window), whose answer
    /// is [`crate::app::FileCommand::ExportTiers`].
    pub fn ui(&mut self, ctx: &egui::Context, current: Option<&str>) {
        if !self.open {
            return;
        }
        let mut open = true;
        egui::Window::new("Export tiers").open(&mut open).collapsible(false).show(ctx, |ui| {
            ui.label("The reference and the hypothesis, as separate tiers.");
            for (f, name, _) in EXPORT_FORMATS {
                ui.radio_value(&mut self.format, f, name);
            }
            ui.separator();
            ui.radio_value(&mut self.all, false, format!("This demonstration ({})", current.unwrap_or("none")));
            ui.radio_value(&mut self.all, true, "Every demonstration (into a folder)");
            if ui.button("Export…").clicked() {
                let ext = crate::ingest::tiers::extension(self.format);
                let suggested = format!("{}.{ext}", current.unwrap_or("tiers"));
                self.asked = Some(PathRequest::ExportTiers { format: self.format, all: self.all, suggested });
            }
        });
        if !open {
            self.open = false;
        }
    }
}

/// The tier import window: the tiers of one file and which one replaces
/// the demonstration's reference.
#[derive(Debug, Clone)]
pub struct TierImportDialog {
    /// The file as read.
    pub file: TierFile,
    /// Why the chosen tier cannot be the reference.
    pub error: Option<String>,
}

impl TierImportDialog {
    /// The window over a file just read.
    pub fn new(file: TierFile) -> Self {
        Self { file, error: None }
    }

    /// Draws the window; returns false once it is closed.
    pub fn ui(&mut self, ctx: &egui::Context, session: &Session, commands: &mut Vec<Command>) -> bool {
        let mut open = true;
        let mut done = false;
        egui::Window::new("Import tiers").open(&mut open).collapsible(false).show(ctx, |ui| {
            let file = &mut self.file;
            // Plain ASCII: egui's default fonts have no arrow glyph.
            ui.label(format!("{}: its tier replaces the reference labels of {}", file.path.display(), file.demo));
            for (k, t) in file.tiers.iter().enumerate() {
                let labels: Vec<&str> = t.segments.iter().take(12).map(|s| s.label.as_str()).collect();
                let text = format!("{} ({} segments): {}", t.name, t.segments.len(), labels.join(" "));
                ui.radio_value(&mut file.chosen, k, text);
            }
            if let Some(e) = &self.error {
                ui.colored_label(ui.visuals().error_fg_color, e);
            }
            // Said before the click: a tier longer than the recording is cut.
            if let Some(Ok((_, notes))) = session.demonstration(&file.demo).map(|d| file.checked(session, d)) {
                for note in notes {
                    ui.colored_label(ui.visuals().warn_fg_color, note);
                }
            }
            ui.horizontal(|ui| {
                if ui.button("Replace the reference").clicked() {
                    let file = &self.file;
                    match session.demonstration(&file.demo).map(|d| file.checked(session, d)) {
                        Some(Ok((segments, _))) => {
                            commands.push(EditCommand::ReplaceReference { demo: file.demo.clone(), segments }.into());
                            done = true;
                        }
                        Some(Err(e)) => self.error = Some(format!("{e:#}")),
                        None => self.error = Some(format!("the session has no demonstration {:?}", file.demo)),
                    }
                }
                if ui.button("Cancel").clicked() {
                    done = true;
                }
            });
        });
        open && !done
    }
}

/// The tier import window's place in the app's list of windows: shown while
/// a file's tiers are offered.
#[derive(Debug, Clone, Default)]
pub struct TierImportWindow {
    /// The dialog, while it is shown.
    pub dialog: Option<TierImportDialog>,
}

impl AppWindow for TierImportWindow {
    fn show(&mut self, ctx: &egui::Context, app: &WindowContext<'_>, commands: &mut Vec<Command>) {
        let Some(dialog) = &mut self.dialog else { return };
        let open = match app.state.session() {
            Some(l) => dialog.ui(ctx, &l.session, commands),
            None => false,
        };
        if !open {
            self.dialog = None;
        }
    }
}

impl AppWindow for ExportDialog {
    fn show(&mut self, ctx: &egui::Context, app: &WindowContext<'_>, _commands: &mut Vec<Command>) {
        self.ui(ctx, app.state.selected_id());
    }
}
