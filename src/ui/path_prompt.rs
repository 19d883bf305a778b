//! The path window every file choice goes through (issue 12, item 1): a
//! typed-path field with completion (the entries of the typed prefix's
//! folder, Tab extends to what they share, [`crate::app::path_complete`])
//! beside a "Browse…" button for the native dialog (rfd's GTK backend).
//!
//! The native dialog runs in a thread of its own, so the app keeps drawing
//! while it is open; where no dialog can open (no display, or no GL window
//! such as under kittest) the window says so and the field is the way in.
//! What the window answers is a [`Command`] (open, save as, import or export
//! tiers) or, for the CSV import dialog, the files it chose.

use std::path::PathBuf;
use std::sync::mpsc::{channel, Receiver, TryRecvError};

use crate::app::path_complete::{complete, expand_home, resolve, Completion, PathKind};
use crate::app::settings::is_session_dir;
use crate::app::{Command, FileCommand, FilePurpose, FolderPurpose};
use crate::ingest::tiers::TierFormat;

/// The accessible label of the path field.
pub const PATH_FIELD: &str = "Path";

/// Whether native dialogs can open, and why not.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum NativeDialogs {
    /// rfd's GTK dialog can open.
    Available,
    /// It cannot; the reason is shown in the window.
    Unavailable(String),
}

impl NativeDialogs {
    /// Native dialogs for a window with (`gl`) or without a GL context: only
    /// the real window opens them, and only with a display to open them on.
    pub fn detect(real_window: bool) -> Self {
        let set = |v: &str| std::env::var_os(v).is_some_and(|x| !x.is_empty());
        if !real_window {
            Self::Unavailable("native file dialogs open only in the app's own window".into())
        } else if cfg!(target_os = "linux") && !set("DISPLAY") && !set("WAYLAND_DISPLAY") {
            Self::Unavailable("neither DISPLAY nor WAYLAND_DISPLAY is set, so GTK has no display".into())
        } else {
            Self::Available
        }
    }
}

/// What a path is asked for.
#[derive(Debug, Clone, PartialEq)]
pub enum PathRequest {
    /// A folder for a file command (open a session, save as).
    Folder(FolderPurpose),
    /// A file for a file command (import tiers).
    File(FilePurpose),
    /// Where to export tiers: a file for the shown demonstration, a folder for all.
    ExportTiers {
        /// The format.
        format: TierFormat,
        /// Every demonstration (into a folder).
        all: bool,
        /// The file name offered.
        suggested: String,
    },
    /// The CSV import's mapping file.
    Mapping,
    /// The CSV import's recordings (a file or a folder of them).
    CsvFiles,
}

const TIER_EXTS: &[&str] = &["eaf", "TextGrid", "lab", "rec", "csv", "tsv", "txt"];
const CSV_EXTS: &[&str] = &["csv", "txt", "tsv"];
const JSON_EXTS: &[&str] = &["json"];

impl PathRequest {
    /// The window's title.
    pub fn title(&self) -> &'static str {
        match self {
            Self::Folder(FolderPurpose::OpenSession { .. }) => "Open a session folder",
            Self::Folder(FolderPurpose::SaveAs { .. }) => "Save the session into a folder",
            Self::File(FilePurpose::ImportTiers) => "Import tiers from a file",
            Self::ExportTiers { all: false, .. } => "Export the tiers into a file",
            Self::ExportTiers { all: true, .. } => "Export the tiers into a folder",
            Self::Mapping => "Choose the mapping file",
            Self::CsvFiles => "Choose the CSV files (a file or a folder of them)",
        }
    }

    /// What the path must be.
    pub fn kind(&self) -> PathKind {
        match self {
            Self::Folder(FolderPurpose::OpenSession { .. }) => PathKind::Folder,
            Self::Folder(FolderPurpose::SaveAs { .. }) | Self::ExportTiers { all: true, .. } => PathKind::NewFolder,
            Self::File(FilePurpose::ImportTiers) => PathKind::File(TIER_EXTS),
            Self::ExportTiers { all: false, .. } => PathKind::NewFile(TIER_EXTS),
            Self::Mapping => PathKind::File(JSON_EXTS),
            Self::CsvFiles => PathKind::FileOrFolder(CSV_EXTS),
        }
    }

    /// The text the field starts with.
    pub fn start_text(&self) -> String {
        let cwd = || std::env::current_dir().map(|d| d.display().to_string()).unwrap_or_default();
        let dir = match self {
            Self::Folder(FolderPurpose::OpenSession { start } | FolderPurpose::SaveAs { start }) => {
                start.display().to_string()
            }
            _ => cwd(),
        };
        let dir = if dir.ends_with('/') || dir.is_empty() { dir } else { format!("{dir}/") };
        match self {
            Self::ExportTiers { all: false, suggested, .. } => format!("{dir}{suggested}"),
            _ => dir,
        }
    }

    /// The answer for the chosen paths, or why they do not fit.
    pub fn answer(&self, paths: Vec<PathBuf>) -> Result<PathAnswer, String> {
        let first = paths.first().cloned().ok_or("nothing was chosen")?;
        Ok(match self {
            Self::Folder(FolderPurpose::OpenSession { .. }) => {
                if !is_session_dir(&first) {
                    return Err(format!("{} holds no grasplab session", first.display()));
                }
                PathAnswer::Command(FileCommand::OpenSession(first).into())
            }
            Self::Folder(FolderPurpose::SaveAs { .. }) => PathAnswer::Command(FileCommand::SaveAs(first).into()),
            Self::File(FilePurpose::ImportTiers) => PathAnswer::Command(FileCommand::OpenTierFile(first).into()),
            Self::ExportTiers { format, all, .. } => {
                PathAnswer::Command(FileCommand::ExportTiers { format: *format, all: *all, dest: first }.into())
            }
            Self::Mapping => PathAnswer::Mapping(first),
            Self::CsvFiles => PathAnswer::CsvFiles(paths),
        })
    }

    /// Opens the native dialog for this request (blocking: run it off the UI thread).
    fn native(&self, start: PathBuf) -> Option<Vec<PathBuf>> {
        let dialog = rfd::FileDialog::new().set_title(self.title()).set_directory(start);
        match self {
            Self::Folder(_) | Self::ExportTiers { all: true, .. } => dialog.pick_folder().map(|p| vec![p]),
            Self::File(_) => dialog
                .add_filter("tiers", &["eaf", "TextGrid", "textgrid", "lab", "rec", "csv", "tsv", "txt"])
                .pick_file()
                .map(|p| vec![p]),
            Self::ExportTiers { all: false, suggested, format } => {
                let ext = crate::ingest::tiers::extension(*format);
                dialog.set_file_name(suggested).add_filter(ext, &[ext]).save_file().map(|p| vec![p])
            }
            Self::Mapping => dialog.add_filter("mapping", JSON_EXTS).pick_file().map(|p| vec![p]),
            Self::CsvFiles => dialog.add_filter("CSV", CSV_EXTS).pick_files(),
        }
    }
}

/// What the path window answers.
#[derive(Debug, Clone, PartialEq)]
pub enum PathAnswer {
    /// A command to apply.
    Command(Command),
    /// The import dialog's mapping file.
    Mapping(PathBuf),
    /// The import dialog's CSV files.
    CsvFiles(Vec<PathBuf>),
}

/// One open request: the field, its completion, the native dialog if open.
struct Prompt {
    request: PathRequest,
    text: String,
    /// The completion of `text` (recomputed when it changes).
    completion: Completion,
    completed_for: Option<String>,
    error: Option<String>,
    native: Option<Receiver<Option<Vec<PathBuf>>>>,
    focus: bool,
}

/// The path window's state: at most one request at a time (a new one replaces it).
pub struct PathPrompt {
    native: NativeDialogs,
    prompt: Option<Prompt>,
    answer: Option<PathAnswer>,
}

impl PathPrompt {
    /// The window, opening native dialogs as `native` says.
    pub fn new(native: NativeDialogs) -> Self {
        Self { native, prompt: None, answer: None }
    }

    /// Whether native dialogs can open.
    pub fn native_dialogs(&self) -> &NativeDialogs {
        &self.native
    }

    /// Asks for a path: shows the window, and opens the native dialog at
    /// once when one can open.
    pub fn ask(&mut self, request: PathRequest) {
        let text = request.start_text();
        let mut prompt = Prompt {
            request,
            text,
            completion: Completion::default(),
            completed_for: None,
            error: None,
            native: None,
            focus: true,
        };
        match &self.native {
            NativeDialogs::Available => prompt.open_native(),
            NativeDialogs::Unavailable(why) => {
                prompt.error = Some(format!("No file dialog can open here ({why}): type the path."));
            }
        }
        self.prompt = Some(prompt);
    }

    /// What is asked for, while the window is shown.
    pub fn request(&self) -> Option<&PathRequest> {
        self.prompt.as_ref().map(|p| &p.request)
    }

    /// The field's text, while the window is shown.
    pub fn text(&self) -> Option<&str> {
        self.prompt.as_ref().map(|p| p.text.as_str())
    }

    /// The window's error line, if any.
    pub fn error(&self) -> Option<&str> {
        self.prompt.as_ref().and_then(|p| p.error.as_deref())
    }

    /// The answer given since the last call, if any.
    pub fn take_answer(&mut self) -> Option<PathAnswer> {
        self.answer.take()
    }

    /// Draws the window (while a request is open) and collects its answer.
    pub fn ui(&mut self, ctx: &egui::Context) {
        let Some(prompt) = &mut self.prompt else { return };
        let mut open = true;
        let mut outcome = Outcome::Stay;
        if let Some(rx) = &prompt.native {
            match rx.try_recv() {
                Ok(Some(paths)) => outcome = prompt.submit(paths),
                // Cancelled: the field stays for a typed path.
                Ok(None) | Err(TryRecvError::Disconnected) => prompt.native = None,
                Err(TryRecvError::Empty) => ctx.request_repaint_after(std::time::Duration::from_millis(100)),
            }
        }
        egui::Window::new(prompt.request.title()).open(&mut open).collapsible(false).default_width(560.0).show(
            ctx,
            |ui| {
                if matches!(outcome, Outcome::Stay) {
                    outcome = prompt.ui(ui, &self.native);
                }
            },
        );
        match outcome {
            Outcome::Answer(a) => {
                self.answer = Some(a);
                self.prompt = None;
            }
            Outcome::Cancel => self.prompt = None,
            Outcome::Stay if !open => self.prompt = None,
            Outcome::Stay => {}
        }
    }
}

enum Outcome {
    Stay,
    Cancel,
    Answer(PathAnswer),
}

impl Prompt {
    fn open_native(&mut self) {
        let (tx, rx) = channel();
        let request = self.request.clone();
        let start = expand_home(&self.text);
        let start = if start.is_dir() { start } else { start.parent().map(PathBuf::from).unwrap_or_default() };
        let spawned = std::thread::Builder::new().name("file dialog".into()).spawn(move || {
            // The receiver may be gone (the path was typed meanwhile): nothing to do then.
            let _ = tx.send(request.native(start));
        });
        match spawned {
            Ok(_) => self.native = Some(rx),
            Err(e) => self.error = Some(format!("The file dialog could not start ({e}): type the path.")),
        }
    }

    /// Checks chosen paths; an answer, or the error shown in the window.
    fn submit(&mut self, paths: Vec<PathBuf>) -> Outcome {
        match self.request.answer(paths) {
            Ok(a) => Outcome::Answer(a),
            Err(e) => {
                self.error = Some(e);
                Outcome::Stay
            }
        }
    }

    fn submit_typed(&mut self) -> Outcome {
        match resolve(&self.text, self.request.kind()) {
            Ok(paths) => self.submit(paths),
            Err(e) => {
                self.error = Some(e);
                Outcome::Stay
            }
        }
    }

    fn ui(&mut self, ui: &mut egui::Ui, native: &NativeDialogs) -> Outcome {
        let mut outcome = Outcome::Stay;
        let field_id = ui.make_persistent_id("path_field");
        // Tab completes (taken before the field sees it, which would move the focus).
        let tab = ui.memory(|m| m.has_focus(field_id))
            && ui.input_mut(|i| i.consume_key(egui::Modifiers::NONE, egui::Key::Tab));
        if self.completed_for.as_deref() != Some(self.text.as_str()) {
            self.completion = complete(&self.text, self.request.kind());
            self.completed_for = Some(self.text.clone());
        }
        if tab && self.completion.common != self.text {
            self.text = self.completion.common.clone();
            set_cursor_at_end(ui, field_id, &self.text);
        }
        let label = ui.label(PATH_FIELD);
        let response = ui.add(
            egui::TextEdit::singleline(&mut self.text)
                .id(field_id)
                // Tab stays in the field: it completes.
                .lock_focus(true)
                .desired_width(f32::INFINITY)
                .hint_text("type a path; Tab completes"),
        );
        let response = response.labelled_by(label.id);
        if self.focus {
            response.request_focus();
            set_cursor_at_end(ui, field_id, &self.text);
            self.focus = false;
        }
        if response.changed() {
            self.error = None;
        }
        if response.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter)) {
            outcome = self.submit_typed();
            response.request_focus();
        }
        // The completions: a click puts one in the field (a folder to go on into).
        let shown = &self.completion.candidates;
        if !shown.is_empty() {
            ui.weak(match shown.len() {
                1 => "1 match (Tab completes it):".to_string(),
                n => format!("{n} matches (Tab completes what they share):"),
            });
            let mut pick = None;
            egui::ScrollArea::vertical().max_height(160.0).id_salt("path_completions").show(ui, |ui| {
                for c in shown {
                    let text = if c.is_dir { format!("{}/", c.name) } else { c.name.clone() };
                    if ui.selectable_label(false, text).clicked() {
                        pick = Some(c.text.clone());
                    }
                }
            });
            if let Some(p) = pick {
                self.text = p;
                self.error = None;
                self.focus = true;
            }
        }
        if let Some(e) = &self.error {
            ui.colored_label(ui.visuals().error_fg_color, e);
        }
        ui.horizontal(|ui| {
            let verb = match self.request {
                PathRequest::Folder(FolderPurpose::OpenSession { .. }) | PathRequest::File(_) => "Open",
                PathRequest::Folder(FolderPurpose::SaveAs { .. }) => "Save",
                PathRequest::ExportTiers { .. } => "Export",
                PathRequest::Mapping | PathRequest::CsvFiles => "Choose",
            };
            if ui.button(verb).clicked() {
                outcome = self.submit_typed();
            }
            if ui.button("Cancel").clicked() {
                outcome = Outcome::Cancel;
            }
            if self.native.is_some() {
                ui.spinner();
                ui.weak("a file dialog is open");
            } else if ui.button("Browse…").clicked() {
                match native {
                    NativeDialogs::Available => self.open_native(),
                    NativeDialogs::Unavailable(why) => {
                        self.error = Some(format!("No file dialog can open here ({why}): type the path."));
                    }
                }
            }
        });
        if ui.input(|i| i.key_pressed(egui::Key::Escape)) {
            outcome = Outcome::Cancel;
        }
        outcome
    }
}

fn set_cursor_at_end(ui: &egui::Ui, id: egui::Id, text: &str) {
    if let Some(mut state) = egui::TextEdit::load_state(ui.ctx(), id) {
        let end = egui::text::CCursor::new(text.chars().count());
        state.cursor.set_char_range(Some(egui::text::CCursorRange::one(end)));
        state.store(ui.ctx(), id);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn requests_check_what_they_are_given() {
        let open = PathRequest::Folder(FolderPurpose::OpenSession { start: PathBuf::from("/tmp") });
        let sample = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("sessions/sample");
        assert_eq!(open.answer(vec![sample.clone()]), Ok(PathAnswer::Command(FileCommand::OpenSession(sample).into())));
        let not_a_session = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("src");
        assert!(open.answer(vec![not_a_session]).unwrap_err().contains("holds no grasplab session"));
        assert_eq!(open.start_text(), "/tmp/");
        let export = PathRequest::ExportTiers { format: TierFormat::Eaf, all: false, suggested: "d1.eaf".into() };
        assert!(export.start_text().ends_with("/d1.eaf"));
        let csv = vec![PathBuf::from("a.csv"), PathBuf::from("b.csv")];
        assert_eq!(PathRequest::CsvFiles.answer(csv.clone()), Ok(PathAnswer::CsvFiles(csv)));
        assert!(PathRequest::Mapping.answer(Vec::new()).is_err());
    }

    #[test]
    fn only_the_real_window_opens_native_dialogs() {
        assert!(matches!(NativeDialogs::detect(false), NativeDialogs::Unavailable(_)));
    }
}
