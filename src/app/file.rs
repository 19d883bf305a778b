//! The file commands: opening a session (asking first when the open one has
//! unsaved changes), saving, the recent sessions, tier import and export,
//! the import dialog, quitting and closing. Dialogs are effects: the shell
//! asks for the folder or file and pushes the command that does the work.

use std::path::Path;

use super::commands::{FileCommand, Resolution};
use super::document::{Document, Pending};
use super::effects::{Effect, FilePurpose, FolderPurpose, Window};
use super::loaded::LoadedSession;
use super::settings::{default_session_dir, Settings};
use super::tier_file::TierFile;
use super::view::View;
use crate::data::Demonstration;
use crate::ingest::TierFormat;

/// What the file commands change: the document, the view (a new session is
/// shown from its start; the status line) and the recent sessions.
pub struct Files<'a> {
    /// The open session.
    pub doc: &'a mut Document,
    /// What is shown.
    pub view: &'a mut View,
    /// The recent sessions.
    pub settings: &'a mut Settings,
}

fn error(title: &'static str, text: impl Into<String>) -> Vec<Effect> {
    vec![Effect::ShowError { title, text: text.into() }]
}

impl Files<'_> {
    /// Applies a file command.
    pub fn apply(&mut self, command: FileCommand) -> Vec<Effect> {
        match command {
            FileCommand::OpenSessionDialog => {
                let start = self.doc.loaded().map(|l| l.dir.clone()).unwrap_or_else(default_session_dir);
                vec![Effect::AskFolder(FolderPurpose::OpenSession { start })]
            }
            FileCommand::OpenSession(dir) => self.request(Pending::Open(dir)),
            FileCommand::Save => self.save().err().unwrap_or_default(),
            FileCommand::SaveAsDialog => match self.doc.loaded() {
                Some(l) => {
                    let start = l.dir.parent().unwrap_or(&l.dir).to_path_buf();
                    vec![Effect::AskFolder(FolderPurpose::SaveAs { start })]
                }
                None => Vec::new(),
            },
            FileCommand::SaveAs(dir) => self.save_to(&dir).err().unwrap_or_default(),
            FileCommand::ForgetMissingRecent => {
                self.settings.forget_missing();
                Vec::new()
            }
            FileCommand::ShowImportDialog => match self.doc.loaded() {
                Some(_) => vec![Effect::Show(Window::ImportCsv)],
                None => error("Cannot import", "Open a session to import into first."),
            },
            FileCommand::ShowRecordDialog => match self.doc.loaded() {
                Some(_) => vec![Effect::Show(Window::Record)],
                None => error("Cannot record", "Open a session to record into first."),
            },
            FileCommand::ShowExportDialog => match self.doc.loaded() {
                Some(_) => vec![Effect::Show(Window::ExportTiers)],
                None => error("Cannot export", "Open a session first."),
            },
            FileCommand::ImportTiersDialog => match self.shown() {
                Some(_) => vec![Effect::AskFile(FilePurpose::ImportTiers)],
                None => error("Cannot import tiers", "Open a session with a demonstration first."),
            },
            FileCommand::OpenTierFile(path) => self.open_tier_file(&path),
            FileCommand::ExportTiers { format, all, dest } => self.export_tiers(format, all, &dest),
            FileCommand::Quit => {
                self.doc.quit = true;
                vec![Effect::Close]
            }
            FileCommand::RequestClose => self.request(Pending::Close),
            FileCommand::Resolve(r) => self.resolve(r),
        }
    }

    /// The shown demonstration.
    fn shown(&self) -> Option<&Demonstration> {
        self.doc.loaded().and_then(|l| self.view.demo(l))
    }

    /// Opens the session in `dir`; one that cannot be read is an error
    /// window, and the app carries on as it was.
    pub fn open(&mut self, dir: &Path) -> Vec<Effect> {
        match LoadedSession::open(dir) {
            Ok(l) => self.open_loaded(l),
            Err(e) => error("Could not open the session", format!("{e:#}")),
        }
    }

    /// Shows a session just read (or built in memory): a fresh history, its
    /// first demonstration, and the offer of any edits left in its recovery file.
    pub fn open_loaded(&mut self, l: LoadedSession) -> Vec<Effect> {
        let dir = l.dir.clone();
        let recovery = self.doc.replace(l);
        if let Some(l) = self.doc.loaded() {
            self.view.show_session(l);
        }
        self.settings.remember(&dir);
        match recovery {
            Ok(()) => Vec::new(),
            Err(e) => error("Could not read the recovery file", e),
        }
    }

    /// Opening another session or closing: asks first when there are unsaved changes.
    fn request(&mut self, what: Pending) -> Vec<Effect> {
        if !self.doc.is_dirty() {
            return self.go_on(what);
        }
        let keep_open = what == Pending::Close;
        self.doc.pending = Some(what);
        if keep_open {
            vec![Effect::CancelClose]
        } else {
            Vec::new()
        }
    }

    fn go_on(&mut self, what: Pending) -> Vec<Effect> {
        match what {
            Pending::Close => {
                self.doc.close_allowed = true;
                vec![Effect::Close]
            }
            Pending::Open(dir) => self.open(&dir),
        }
    }

    /// The answer to "save the changes first?".
    fn resolve(&mut self, r: Resolution) -> Vec<Effect> {
        let Some(what) = self.doc.pending.take() else { return Vec::new() };
        match r {
            Resolution::Cancel => Vec::new(),
            Resolution::Save => match self.save() {
                Ok(()) => self.go_on(what),
                Err(effects) => effects,
            },
            Resolution::Discard => {
                self.doc.discard_changes();
                self.go_on(what)
            }
        }
    }

    /// Saves where the session was opened from.
    fn save(&mut self) -> Result<(), Vec<Effect>> {
        match self.doc.loaded().map(|l| l.dir.clone()) {
            Some(dir) => self.save_to(&dir),
            None => Err(Vec::new()),
        }
    }

    /// Saves into `dir`; a failure is an error window.
    fn save_to(&mut self, dir: &Path) -> Result<(), Vec<Effect>> {
        match self.doc.save_to(dir) {
            Ok(()) => {
                self.view.set_status(format!("Saved to {}", dir.display()), false);
                Ok(())
            }
            Err(text) => Err(error("Could not save the session", text)),
        }
    }

    fn open_tier_file(&mut self, path: &Path) -> Vec<Effect> {
        let read = match self.doc.loaded() {
            Some(l) => match self.view.demo(l) {
                Some(d) => TierFile::read(&l.session, d, path).map_err(|e| format!("{e:#}")),
                None => Err("the session has no demonstration to import tiers for".into()),
            },
            None => Err("no session is open".into()),
        };
        match read {
            Ok(file) => vec![Effect::Show(Window::TierImport(file))],
            Err(e) => error("Could not read the tiers", e),
        }
    }

    fn export_tiers(&mut self, format: TierFormat, all: bool, dest: &Path) -> Vec<Effect> {
        let Some(l) = self.doc.loaded() else { return Vec::new() };
        let demos: Vec<&Demonstration> =
            if all { l.session.demonstrations.iter().collect() } else { self.view.demo(l).into_iter().collect() };
        match crate::ingest::export_tiers(&l.session, &demos, format, dest, all) {
            Ok(r) => {
                let mut msg = format!("exported {} files to {}", r.written.len(), dest.display());
                if !r.skipped.is_empty() {
                    msg.push_str(&format!(" ({} without labels skipped)", r.skipped.len()));
                }
                self.view.set_status(msg, false);
                Vec::new()
            }
            Err(e) => error("Export failed", format!("{e:#}")),
        }
    }
}
