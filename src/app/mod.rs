//! The desktop app's state without the GUI toolkit (the floor under `ui`,
//! which draws it): what the Qt tool of thesis 4.4/5.2.1 knew, as plain data
//! and one reducer, so that it is tested without a window.
//!
//! - [`AppState`] holds a [`Document`] (the open session, its undo
//!   [`history`], the [`recovery`] file, the dirty flag, the question before
//!   leaving), a [`View`] (the demonstration shown, its [`time`] axis and
//!   window, the [`playback`] head, the selection, the error highlight and
//!   the [`errors`] inspector's filter) and the [`training_jobs`] (over the
//!   background [`training_run`]);
//! - [`commands`]: everything the UI can change, split by concern (time,
//!   view, edit, file, training, inspect); [`AppState::apply`] is the reducer,
//!   which returns [`effects`] (ask for a folder, close the window, show an
//!   error) for the shell to carry out and never opens a dialog itself;
//! - [`edit`], [`file`], [`inspect`]: the reducers of those concerns;
//!   [`loaded`]: a session with its scores; [`tier_file`]: a tier file read
//!   for import; [`settings`]: what persists between runs; [`path_complete`]:
//!   the typed-path field's completion.
//!
//! Nothing here names the GUI toolkit; `render` and `ui` import this floor,
//! never the other way round.

pub mod commands;
pub mod document;
pub mod edit;
pub mod effects;
pub mod errors;
pub mod file;
pub mod history;
pub mod inspect;
pub mod live_record;
pub mod loaded;
pub mod outside;
pub mod path_complete;
pub mod playback;
pub mod recovery;
pub mod settings;
pub mod tier_file;
pub mod time;
pub mod training_jobs;
pub mod training_run;
pub mod view;

#[cfg(test)]
mod tests;

use std::path::Path;

pub use commands::{
    Command, EditCommand, FileCommand, InspectCommand, Resolution, TimeCommand, TrainingCommand, ViewCommand,
};
pub use document::{Document, Pending};
pub use effects::{Effect, FilePurpose, FolderPurpose, Window};
pub use loaded::LoadedSession;
pub use settings::{default_session_dir, Settings};
pub use training_jobs::TrainingJobs;
pub use view::{Status, View};

use crate::data::Demonstration;
use file::Files;

/// Everything the app holds but its panels' own drawing state.
#[derive(Default)]
pub struct AppState {
    /// The open session and its changes.
    pub document: Document,
    /// What is shown.
    pub view: View,
    /// The training runs.
    pub training: TrainingJobs,
    /// What persists between runs (the speed is the playhead's, see [`Self::settings`]).
    settings: Settings,
}

impl AppState {
    /// The state at start, with the stored settings and no session.
    pub fn new(settings: Settings) -> Self {
        let mut state = Self { settings, ..Self::default() };
        state.view.playback.set_speed(state.settings.speed);
        state
    }

    /// The reducer: applies one command and returns what the shell must do.
    pub fn apply(&mut self, command: impl Into<Command>) -> Vec<Effect> {
        let effects = self.apply_command(command.into());
        self.sync_runs();
        effects
    }

    /// The training window lists the runs kept in the session as it is now
    /// (after an undo, a redo, an opened session, another process's change).
    fn sync_runs(&mut self) {
        self.training.sync(self.document.loaded().map(|l| (&l.session, l.dir.as_path())));
    }

    fn apply_command(&mut self, command: Command) -> Vec<Effect> {
        let (doc, view) = (&mut self.document, &mut self.view);
        match command {
            Command::Time(c) => view.apply_time(c, doc.loaded()),
            Command::View(c) => {
                view.apply_view(c, doc.loaded());
                Vec::new()
            }
            Command::Edit(c) => {
                // Accepting a hypothesis may start a progressive adaptation.
                let accepting = matches!(c, EditCommand::AcceptHypothesis)
                    .then(|| doc.loaded().and_then(|l| view.demo(l)))
                    .flatten()
                    .filter(|d| d.hypothesis.is_some())
                    .map(|d| (d.id.clone(), d.user.clone()));
                let effects = edit::apply(doc, view, c);
                if let Some((id, user)) = accepting {
                    self.training.accepted(&id, &user);
                    training_jobs::start_progressive(&self.document, &mut self.training);
                }
                effects
            }
            Command::File(c) => self.files().apply(c),
            Command::Training(c) => {
                training_jobs::apply(doc, view, &mut self.training, c);
                Vec::new()
            }
            Command::Inspect(c) => {
                inspect::apply(view, doc.loaded(), c);
                Vec::new()
            }
        }
    }

    /// Once a frame: takes in the training thread's news and other
    /// processes' changes to the session, and advances playback by `dt`
    /// seconds; asks for a repaint while playing.
    pub fn tick(&mut self, dt: f64) -> Vec<Effect> {
        let finished = self.training.poll();
        training_jobs::keep_finished(&mut self.document, &mut self.view, &mut self.training, finished);
        training_jobs::start_progressive(&self.document, &mut self.training);
        let mut effects = self.merge_outside(|doc| doc.poll_outside(false));
        self.sync_runs();
        if self.view.advance(dt) {
            effects.push(Effect::Repaint);
        }
        effects
    }

    /// Checks for an outside change now, waits for its read and merges it
    /// (see [`Document::check_outside_now`]); [`Self::tick`] does the same
    /// without blocking.
    pub fn check_outside_now(&mut self) -> Vec<Effect> {
        self.merge_outside(Document::check_outside_now)
    }

    fn merge_outside(&mut self, take: impl FnOnce(&mut Document) -> Option<(String, bool)>) -> Vec<Effect> {
        let shown = self.document.loaded().and_then(|l| self.view.demo(l)).map(|d| d.id.clone());
        let Some((text, error)) = take(&mut self.document) else { return Vec::new() };
        if let Some(l) = self.document.loaded() {
            self.view.follow(l, shown.as_deref());
        }
        self.view.set_status(text, error);
        vec![Effect::Repaint]
    }

    fn files(&mut self) -> Files<'_> {
        Files { doc: &mut self.document, view: &mut self.view, settings: &mut self.settings }
    }

    /// Opens the session in `dir` (see [`file::Files::open`]).
    pub fn open(&mut self, dir: &Path) -> Vec<Effect> {
        let effects = self.files().open(dir);
        self.sync_runs();
        effects
    }

    /// Shows a session just read or built in memory (see [`file::Files::open_loaded`]).
    pub fn open_loaded(&mut self, l: LoadedSession) -> Vec<Effect> {
        let effects = self.files().open_loaded(l);
        self.sync_runs();
        effects
    }

    /// Blocks until the training run under way ends and keeps its results
    /// in the session, as [`Self::tick`] does once a frame (tests).
    pub fn wait_training(&mut self) {
        let finished = self.training.wait();
        training_jobs::keep_finished(&mut self.document, &mut self.view, &mut self.training, finished);
        self.sync_runs();
    }

    /// Opens the session to start with: `explicit` when given, else the last
    /// session if it still loads, else the bundled sample.
    pub fn open_at_start(&mut self, explicit: Option<&Path>) -> Vec<Effect> {
        if let Some(dir) = explicit {
            return self.open(dir);
        }
        if let Some(last) = self.settings.last_session.clone() {
            match LoadedSession::open(&last) {
                Ok(l) => return self.open_loaded(l),
                // Not an error window: the app opens the sample instead, as promised.
                Err(e) => self.view.set_status(format!("the last session no longer opens ({e:#})"), false),
            }
        }
        self.open(&default_session_dir())
    }

    /// The open session, if any.
    pub fn session(&self) -> Option<&LoadedSession> {
        self.document.loaded()
    }

    /// The demonstration shown.
    pub fn shown_demo(&self) -> Option<&Demonstration> {
        self.view.demo(self.document.loaded()?)
    }

    /// The id of the demonstration shown.
    pub fn selected_id(&self) -> Option<&str> {
        self.shown_demo().map(|d| d.id.as_str())
    }

    /// The recent sessions, newest first.
    pub fn recent_sessions(&self) -> &[std::path::PathBuf] {
        &self.settings.recent
    }

    /// The settings as they would be saved now (with the playback speed).
    pub fn settings(&self) -> Settings {
        Settings { speed: self.view.playback.speed, ..self.settings.clone() }
    }
}
