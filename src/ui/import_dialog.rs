//! The import dialog (issue 5): what `grasplab import csv --mapping MAP
//! --session DIR --user U [--label L] FILES...` does, in a window, with a
//! preview of the first rows of the first file as parsed through the mapping.
//!
//! The dialog only reads files; Import pushes [`EditCommand::ImportDemos`] with
//! demonstrations already read and checked ([`prepare_csv_import`], the same
//! function as the CLI), and the app adds them to the in-memory session in
//! one place. A failed import shows its error (file and line) here and
//! changes nothing.

use std::path::{Path, PathBuf};

use crate::data::contacts::ContactParams;
use crate::data::Session;
use crate::formats::csv_import::{read_csv_file, CsvMapping};
use crate::ingest::{prepare_csv_import, CsvImportOptions, DemoImport, SplitJoin};

use super::path_prompt::PathRequest;
use super::windows::{AppWindow, WindowContext};
use crate::app::{Command, EditCommand};

/// How many rows the preview shows.
pub const PREVIEW_ROWS: usize = 8;

/// The first rows of a file as the mapping reads them.
#[derive(Debug, Clone, PartialEq)]
pub struct Preview {
    /// The file shown.
    pub file: String,
    /// The channels the mapping feeds, in mapping order.
    pub channels: Vec<String>,
    /// Per row: the time in seconds from the first row, then the raw value
    /// of each channel after the mapping's transform.
    pub rows: Vec<(f64, Vec<f64>)>,
    /// How many frames the whole file has.
    pub frames: usize,
}

/// Reads `file` through the mapping in `mapping_path` for `session`'s
/// profile and keeps its first `rows` rows. The whole file is read, so an
/// error anywhere in it (with its line) shows before Import.
pub fn preview_csv(session: &Session, mapping_path: &Path, file: &Path, rows: usize) -> anyhow::Result<Preview> {
    let mapping = CsvMapping::load(mapping_path)?;
    let rec = read_csv_file(file, &mapping, &session.profile)?;
    let channels: Vec<String> = mapping.columns.iter().map(|c| c.channel.clone()).collect();
    // `read_csv_file` checked every channel against the profile.
    let indices: Vec<usize> = channels.iter().filter_map(|c| session.profile.index_of(c)).collect();
    let rows = (0..rec.len().min(rows))
        .map(|f| {
            let values = indices.iter().map(|&c| rec.raw.get(f, c).unwrap_or(f64::NAN)).collect();
            (rec.timestamps[f], values)
        })
        .collect();
    Ok(Preview { file: file.display().to_string(), channels, rows, frames: rec.len() })
}

/// Grasp names from free text: separated by spaces or commas.
pub fn parse_labels(text: &str) -> Vec<String> {
    text.split(|c: char| c.is_whitespace() || c == ',').filter(|s| !s.is_empty()).map(str::to_string).collect()
}

/// The dialog's state.
#[derive(Debug, Clone)]
pub struct ImportDialog {
    /// Whether the window is shown.
    pub open: bool,
    /// The mapping file.
    pub mapping: Option<PathBuf>,
    /// The CSV files, one demonstration each.
    pub files: Vec<PathBuf>,
    /// The user (an existing id or a new one).
    pub user: String,
    /// The grasps performed, in order, as typed.
    pub labels: String,
    /// Whether to make reference labels from the tactile contacts.
    pub contacts: bool,
    /// Interpolate non-finite cells (with a warning) instead of refusing the file.
    pub interpolate: bool,
    /// The contact detector's settings (from the mapping when it has them).
    pub contact_params: ContactParams,
    /// Which split the demonstrations join.
    pub split: SplitJoin,
    /// The preview of the first file, or why it cannot be read.
    pub preview: Option<Result<Preview, String>>,
    /// Why the last Import failed.
    pub error: Option<String>,
    /// A path asked for (the shell opens the path window on it).
    pub asked: Option<PathRequest>,
    stale: bool,
}

impl Default for ImportDialog {
    fn default() -> Self {
        Self {
            open: false,
            mapping: None,
            files: Vec::new(),
            user: String::new(),
            labels: String::new(),
            contacts: false,
            interpolate: false,
            contact_params: ContactParams::default(),
            split: SplitJoin::None,
            preview: None,
            error: None,
            asked: None,
            stale: false,
        }
    }
}

impl ImportDialog {
    /// Shows the window (keeping what was chosen last time).
    pub fn show(&mut self, session: Option<&Session>) {
        self.open = true;
        self.error = None;
        if self.user.is_empty() {
            if let Some(u) = session.and_then(|s| s.users.first()) {
                self.user = u.id.clone();
            }
        }
        self.stale = true;
    }

    /// Sets the mapping file (the preview is read again at the next frame);
    /// takes the mapping's contact settings when it has them.
    pub fn set_mapping(&mut self, path: PathBuf) {
        if let Ok(Some(c)) = CsvMapping::load(&path).map(|m| m.contacts) {
            self.contact_params = c;
        }
        self.mapping = Some(path);
        self.stale = true;
    }

    /// Sets the CSV files.
    pub fn set_files(&mut self, files: Vec<PathBuf>) {
        self.files = files;
        self.stale = true;
    }

    /// Reads the preview again if the mapping or the files changed.
    pub fn refresh(&mut self, session: &Session) {
        if !self.stale {
            return;
        }
        self.stale = false;
        self.error = None;
        self.preview = match (&self.mapping, self.files.first()) {
            (Some(m), Some(f)) => Some(preview_csv(session, m, f, PREVIEW_ROWS).map_err(|e| format!("{e:#}"))),
            _ => None,
        };
    }

    /// The options as the CLI would take them.
    pub fn options(&self) -> CsvImportOptions {
        CsvImportOptions {
            user: self.user.trim().to_string(),
            labels: parse_labels(&self.labels),
            resample: None,
            contacts: self.contacts.then(|| self.contact_params.clone()),
            split: self.split,
            interpolate_non_finite: self.interpolate,
        }
    }

    /// Reads and checks every file for `session` (nothing changes on error).
    pub fn prepare(&self, session: &Session) -> anyhow::Result<DemoImport> {
        let mapping_path = self.mapping.as_ref().ok_or_else(|| anyhow::anyhow!("choose a mapping file"))?;
        if self.files.is_empty() {
            anyhow::bail!("choose at least one CSV file");
        }
        let mapping = CsvMapping::load(mapping_path)?;
        prepare_csv_import(session, &mapping, &self.files, &self.options())
    }

    /// Draws the window; Import pushes [`EditCommand::ImportDemos`].
    pub fn ui(&mut self, ctx: &egui::Context, session: Option<&Session>, commands: &mut Vec<Command>) {
        if !self.open {
            return;
        }
        let Some(session) = session else {
            self.open = false;
            return;
        };
        self.refresh(session);
        let mut open = true;
        egui::Window::new("Import CSV recordings").open(&mut open).default_width(640.0).show(ctx, |ui| {
            self.inputs_ui(ui, session);
            ui.separator();
            self.preview_ui(ui);
            ui.separator();
            if let Some(e) = &self.error {
                ui.colored_label(ui.visuals().error_fg_color, e);
            }
            ui.horizontal(|ui| {
                let ready = self.mapping.is_some() && !self.files.is_empty() && !self.user.trim().is_empty();
                if ui.add_enabled(ready, egui::Button::new("Import")).clicked() {
                    match self.prepare(session) {
                        Ok(import) => {
                            commands.push(EditCommand::ImportDemos(import).into());
                            self.open = false;
                        }
                        Err(e) => self.error = Some(format!("{e:#}")),
                    }
                }
                if ui.button("Cancel").clicked() {
                    self.open = false;
                }
            });
        });
        if !open {
            self.open = false;
        }
    }

    fn inputs_ui(&mut self, ui: &mut egui::Ui, session: &Session) {
        egui::Grid::new("import_inputs").num_columns(2).show(ui, |ui| {
            self.file_rows(ui);
            self.demo_rows(ui, session);
        });
        ui.checkbox(&mut self.contacts, "Reference labels from the tactile contacts");
        ui.checkbox(&mut self.interpolate, "Interpolate missing (non-finite) values, with a warning");
        if self.contacts {
            ui.horizontal(|ui| {
                let p = &mut self.contact_params;
                for (name, value, speed) in [
                    ("on", &mut p.on, 0.005),
                    ("off", &mut p.off, 0.005),
                    ("min contact ms", &mut p.min_contact_ms, 5.0),
                ] {
                    let l = ui.label(name);
                    ui.add(egui::DragValue::new(value).speed(speed)).labelled_by(l.id);
                }
            });
        }
    }

    /// The mapping file and the CSV files, each with its native picker.
    fn file_rows(&mut self, ui: &mut egui::Ui) {
        ui.label("Mapping file");
        ui.horizontal(|ui| {
            if ui.button("Choose mapping…").clicked() {
                // The path window answers through `set_mapping`.
                self.asked = Some(PathRequest::Mapping);
            }
            ui.label(self.mapping.as_ref().map_or("none".to_string(), |p| p.display().to_string()));
        });
        ui.end_row();

        ui.label("CSV files");
        ui.horizontal(|ui| {
            if ui.button("Choose CSV files…").clicked() {
                // The path window answers through `set_files`.
                self.asked = Some(PathRequest::CsvFiles);
            }
            ui.label(match self.files.len() {
                0 => "none".to_string(),
                1 => self.files[0].display().to_string(),
                n => format!("{n} files: {} …", self.files[0].display()),
            });
        });
        ui.end_row();
    }

    /// What the demonstrations are: their user, the grasps performed, the split they join.
    fn demo_rows(&mut self, ui: &mut egui::Ui, session: &Session) {
        let user_label = ui.label("User (existing or new)");
        ui.horizontal(|ui| {
            ui.add(egui::TextEdit::singleline(&mut self.user).desired_width(120.0)).labelled_by(user_label.id);
            egui::ComboBox::from_id_salt("import_user")
                .selected_text("existing users")
                .show_ui(ui, |ui| {
                    for u in &session.users {
                        ui.selectable_value(&mut self.user, u.id.clone(), &u.id);
                    }
                })
                .response
                .labelled_by(user_label.id);
            if !self.user.trim().is_empty() && session.user(self.user.trim()).is_none() {
                ui.weak("(new user)");
            }
        });
        ui.end_row();

        let labels_label = ui.label("Grasps performed");
        ui.add(egui::TextEdit::singleline(&mut self.labels).hint_text("e.g. PoS Tip Lat").desired_width(300.0))
            .labelled_by(labels_label.id)
            .on_hover_text("In order; each is followed by RLS in the transcription");
        ui.end_row();

        let split_label = ui.label("Split to join");
        egui::ComboBox::from_id_salt("import_split")
            .selected_text(split_name(self.split))
            .show_ui(ui, |ui| {
                for s in [SplitJoin::None, SplitJoin::Train, SplitJoin::Test] {
                    ui.selectable_value(&mut self.split, s, split_name(s));
                }
            })
            .response
            .labelled_by(split_label.id);
        ui.end_row();
    }

    fn preview_ui(&self, ui: &mut egui::Ui) {
        match &self.preview {
            None => {
                ui.weak("Choose a mapping file and CSV files to see a preview.");
            }
            Some(Err(e)) => {
                ui.colored_label(ui.visuals().error_fg_color, format!("Cannot read: {e}"));
            }
            Some(Ok(p)) => {
                ui.label(format!("Preview of {} ({} frames)", p.file, p.frames));
                egui::ScrollArea::both().max_height(220.0).show(ui, |ui| {
                    egui::Grid::new("import_preview").striped(true).show(ui, |ui| {
                        ui.strong("time s");
                        for c in &p.channels {
                            ui.strong(c);
                        }
                        ui.end_row();
                        for (t, values) in &p.rows {
                            ui.monospace(format!("{t:.3}"));
                            for v in values {
                                ui.monospace(format!("{v}"));
                            }
                            ui.end_row();
                        }
                    });
                });
            }
        }
    }
}

impl AppWindow for ImportDialog {
    fn show(&mut self, ctx: &egui::Context, app: &WindowContext<'_>, commands: &mut Vec<Command>) {
        self.ui(ctx, app.state.session().map(|l| &l.session), commands);
    }
}

fn split_name(s: SplitJoin) -> &'static str {
    match s {
        SplitJoin::None => "neither",
        SplitJoin::Train => "training",
        SplitJoin::Test => "test",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::DeviceProfile;

    fn fixture(name: &str) -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/import").join(name)
    }

    #[test]
    fn preview_shows_transformed_values_of_the_mapped_channels() {
        let s = Session::new("t", DeviceProfile::cyberglove18_tactile16());
        let p = preview_csv(&s, &fixture("header.json"), &fixture("header.csv"), 2).expect("reads");
        assert_eq!(p.channels, ["index_mpj", "index_pij", "tac_index_tip", "tac_thumb_tip"]);
        assert_eq!(p.frames, 3);
        assert_eq!(p.rows.len(), 2);
        // IndexPIJ 11 * 2 + 1; the inverted pad 4095 - 4000.
        assert_eq!(p.rows[1], (0.01, vec![101.0, 23.0, 95.0, 50.0]));
    }

    #[test]
    fn preview_errors_name_file_and_line() {
        let s = Session::new("t", DeviceProfile::cyberglove18_tactile16());
        let e = preview_csv(&s, &fixture("irregular.json"), &fixture("bad_cell.csv"), 8).expect_err("bad cell");
        assert!(format!("{e:#}").contains("bad_cell.csv:4: column mpj"), "{e:#}");
    }

    #[test]
    fn labels_split_on_spaces_and_commas() {
        assert_eq!(parse_labels(" PoS, Tip  Lat,"), ["PoS", "Tip", "Lat"]);
        assert!(parse_labels("  ").is_empty());
    }
}
