//! The desktop app (eframe, glow renderer): the Qt tool of thesis 4.4/5.2.1
//! rebuilt. One module per panel; panels only read state and push
//! [`Command`]s, which [`GraspApp`] applies at the end of the frame.
//!
//! - [`browser`]: users and demonstrations, train/test tags, error counts;
//! - [`tactile`]: the pad heatmap; [`hand_view`]: the 3D hand;
//! - [`timeline`]: the coloured reference and hypothesis tiers, the ruler, the playhead;
//! - [`channels`]: plots of chosen channels under the timeline, on its time axis;
//! - [`playback`]: play/pause, speed, stepping; [`shortcuts`]: every key in one table;
//! - [`editing`], [`history`], [`recovery`]: label correction with undo, redo and
//!   a recovery file; [`inspector`]: the table of recognition errors;
//! - [`file_menu`]: the File menu; [`import_dialog`], [`tier_files`]: CSV and tier
//!   import, tier export; [`settings`]: what persists between runs;
//! - [`training`]: the training window, over [`training_run`] (the background
//!   runner) and [`confusion`] (the clickable confusion matrix).

pub mod browser;
pub mod channels;
pub mod commands;
pub mod confusion;
pub mod editing;
pub mod file_menu;
pub mod hand_view;
pub mod history;
pub mod import_dialog;
pub mod inspector;
pub mod loaded;
pub mod playback;
pub mod recovery;
pub mod settings;
pub mod shortcuts;
pub mod tactile;
pub mod tier_files;
pub mod timeline;
pub mod training;
pub mod training_run;

use std::path::{Path, PathBuf};
use std::sync::Arc;

pub use commands::{Command, Resolution};
use editing::{Pending, Status};
use hand_view::HandView;
use history::History;
use inspector::InspectorState;
use loaded::LoadedSession;
use playback::Playback;
use shortcuts::Shortcut;
use timeline::{TimeAxis, TimeView};

/// The window size the app opens with.
pub const INITIAL_SIZE: [f32; 2] = [1280.0, 860.0];

/// The bundled session: `sessions/sample` under the working directory (as with
/// `cargo run`), else the one in the source tree this binary was built from.
pub fn default_session_dir() -> PathBuf {
    let local = PathBuf::from("sessions/sample");
    if local.join("session.json").is_file() {
        local
    } else {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("sessions/sample")
    }
}

/// Opens the app window and runs until it is closed: on `session_dir` when
/// given, else on the last session if it still loads, else on the bundled sample.
pub fn run_app(session_dir: Option<PathBuf>) -> anyhow::Result<()> {
    let options = eframe::NativeOptions {
        renderer: eframe::Renderer::Glow,
        depth_buffer: 24,
        viewport: egui::ViewportBuilder::default().with_inner_size(INITIAL_SIZE).with_title("grasplab"),
        ..Default::default()
    };
    eframe::run_native(
        "grasplab",
        options,
        Box::new(move |cc| Ok(Box::new(GraspApp::start(cc, session_dir.as_deref())))),
    )
    .map_err(|e| anyhow::anyhow!("the app window: {e}"))
}

/// The app.
pub struct GraspApp {
    loaded: Option<LoadedSession>,
    selected: usize,
    axis: TimeAxis,
    playback: Playback,
    view: TimeView,
    hand: HandView,
    channels: channels::ChannelPanel,
    shortcuts: Vec<Shortcut>,
    show_help: bool,
    error: Option<String>,
    commands: Vec<Command>,
    /// Undo/redo of the open session's changes.
    history: History,
    /// Whether the session differs from what was saved (see `is_dirty`).
    dirty: bool,
    /// What was done since the last save, for the recovery file.
    edits: Vec<String>,
    /// Edits found in a recovery file, offered back.
    recovery_offer: Option<recovery::Recovery>,
    /// Why the recovery file could not be written, if it could not.
    recovery_problem: Option<String>,
    /// What waits for the answer to "save the changes first?".
    pending: Option<Pending>,
    /// Set once the user agreed to close.
    allow_close: bool,
    /// The last thing done, or why it was refused.
    status: Option<Status>,
    inspector: InspectorState,
    /// The span the inspector jumped to: demonstration id and frames.
    highlight: Option<(String, (usize, usize))>,
    /// The selected span in seconds.
    selection: Option<(f64, f64)>,
    /// The context of the last frame (to close the window after a question).
    ctx: Option<egui::Context>,
    /// The browser's filter and order.
    browser: browser::BrowserState,
    files: file_menu::FileState,
    training: training::TrainingPanel,
}

impl GraspApp {
    /// The app on eframe's context, opening `session_dir` if given (a session
    /// that cannot be read shows an error window; the app carries on without it).
    /// The settings come from eframe's storage.
    pub fn new(cc: &eframe::CreationContext<'_>, session_dir: Option<&Path>) -> Self {
        Self::with_settings(cc, settings::Settings::from_storage(cc.storage), session_dir)
    }

    /// The app without eframe or a GL context (benchmarks, tests): everything
    /// but the 3D scene, as under kittest. Drive it with [`Self::frame_ui`].
    pub fn headless(ctx: &egui::Context, session_dir: Option<&Path>) -> Self {
        Self::with_hand(ctx, HandView::new(None), settings::Settings::default(), session_dir)
    }

    /// As [`GraspApp::new`] with these settings (recent sessions, speed).
    pub fn with_settings(
        cc: &eframe::CreationContext<'_>,
        settings: settings::Settings,
        session_dir: Option<&Path>,
    ) -> Self {
        Self::with_hand(&cc.egui_ctx, HandView::new(cc.gl.clone()), settings, session_dir)
    }

    fn with_hand(
        ctx: &egui::Context,
        hand: HandView,
        settings: settings::Settings,
        session_dir: Option<&Path>,
    ) -> Self {
        ctx.set_visuals(egui::Visuals::dark());
        let mut app = Self {
            loaded: None,
            selected: 0,
            axis: TimeAxis::new(&[], 0.01),
            playback: Playback::default(),
            view: TimeView::fit(1.0),
            hand,
            channels: channels::ChannelPanel::default(),
            shortcuts: shortcuts::table(),
            show_help: false,
            error: None,
            commands: Vec::new(),
            history: History::new(),
            dirty: false,
            edits: Vec::new(),
            recovery_offer: None,
            recovery_problem: None,
            pending: None,
            allow_close: false,
            status: None,
            inspector: InspectorState::default(),
            highlight: None,
            selection: None,
            ctx: Some(ctx.clone()),
            browser: browser::BrowserState::default(),
            files: file_menu::FileState::new(settings),
            training: training::TrainingPanel::default(),
        };
        app.playback.set_speed(app.files.settings.speed);
        if let Some(dir) = session_dir {
            app.open(dir);
        }
        app
    }

    /// The open session, if any.
    pub fn session(&self) -> Option<&LoadedSession> {
        self.loaded.as_ref()
    }

    /// The index of the demonstration shown.
    pub fn selected(&self) -> usize {
        self.selected
    }

    /// The id of the demonstration shown.
    pub fn selected_id(&self) -> Option<&str> {
        self.loaded.as_ref().and_then(|l| l.session.demonstrations.get(self.selected)).map(|d| d.id.as_str())
    }

    /// The frame under the playhead.
    pub fn frame(&self) -> usize {
        self.playback.frame(&self.axis)
    }

    /// The playback state.
    pub fn playback(&self) -> &Playback {
        &self.playback
    }

    /// The timeline's visible window.
    pub fn view(&self) -> TimeView {
        self.view
    }

    /// The message of the error window, if one is shown.
    pub fn error(&self) -> Option<&str> {
        self.error.as_deref()
    }

    /// Whether the 3D scene exists (only with the glow renderer).
    pub fn has_3d(&self) -> bool {
        self.hand.scene.is_some()
    }

    /// The selected span (seconds), if any.
    pub fn selection(&self) -> Option<(f64, f64)> {
        self.selection
    }

    /// The error inspector's state.
    pub fn inspector(&self) -> &InspectorState {
        &self.inspector
    }

    /// The highlighted error span: demonstration id and frames.
    pub fn highlight(&self) -> Option<(&str, (usize, usize))> {
        self.highlight.as_ref().map(|(d, s)| (d.as_str(), *s))
    }

    /// The status line.
    pub fn status(&self) -> Option<&Status> {
        self.status.as_ref()
    }

    /// The training window's state.
    pub fn training(&self) -> &training::TrainingPanel {
        &self.training
    }

    /// The training window's state, to change (tests set up its form here).
    pub fn training_mut(&mut self) -> &mut training::TrainingPanel {
        &mut self.training
    }

    /// Starts a run on a snapshot of the open session: later edits in the
    /// app do not change what the run trains on.
    fn start_training(&mut self, request: training_run::RunRequest) {
        let Some(l) = &self.loaded else {
            self.training.jobs.set_message("open a session first");
            return;
        };
        self.training.jobs.start(Arc::new(l.session.clone()), &l.dir, request);
    }

    /// Adopts finished run `index`: the one place a run changes the session
    /// (see [`training_run::adopt`]). The session is re-scored so the
    /// browser's error counts follow; on failure it stays as it was.
    fn adopt_run(&mut self, index: usize) {
        let Some(run) = self.training.jobs.runs().get(index) else { return };
        let Some(l) = &self.loaded else { return };
        if run.session_dir != l.dir {
            let m = format!("{} was trained on {}, not on the open session", run.name(), run.session_dir.display());
            self.training.jobs.set_message(m);
            return;
        }
        let mut session = l.session.clone();
        let name = run.name().to_string();
        match training_run::adopt(&mut session, &run.result) {
            Ok(()) => {
                // One undoable change: the model sets and every hypothesis it replaced.
                let patches = history::diff(&l.session, &session);
                self.commit(history::Change { what: format!("adopt the models of {name}"), patches });
                self.training.jobs.set_message(format!(
                    "adopted {name}: its models and test-split hypotheses are in the session (not saved yet)"
                ));
            }
            Err(e) => self.training.jobs.set_message(format!("could not adopt {name}: {e:#}")),
        }
    }

    fn open(&mut self, dir: &Path) {
        match LoadedSession::open(dir) {
            Ok(l) => self.open_loaded(l),
            Err(e) => {
                self.error = Some(format!("{e:#}"));
                self.files.error_title = "Could not open the session";
            }
        }
    }

    /// Shows a session just read (or built in memory by a benchmark): a fresh history, its first demonstration,
    /// and the offer of any edits left in its recovery file.
    pub fn open_loaded(&mut self, l: LoadedSession) {
        let dir = l.dir.clone();
        self.shortcuts = shortcuts::table_for(&l.session.inventory);
        self.loaded = Some(l);
        self.history = History::new();
        self.dirty = false;
        self.edits.clear();
        self.recovery_offer = None;
        self.pending = None;
        self.highlight = None;
        self.inspector.current = None;
        self.inspector.filter = None;
        self.select(0);
        self.check_recovery();
        self.files.settings.remember(&dir);
    }

    /// The channel plots' panel state (which channels are shown).
    pub fn channels_mut(&mut self) -> &mut channels::ChannelPanel {
        &mut self.channels
    }

    fn select(&mut self, index: usize) {
        let Some(l) = &self.loaded else { return };
        let Some(d) = l.session.demonstrations.get(index) else { return };
        self.selected = index;
        self.axis = TimeAxis::new(&d.timestamps, l.session.profile.frame_rate_hz.recip());
        self.playback = Playback { speed: self.playback.speed, ..Playback::default() };
        self.view = TimeView::fit(self.axis.duration());
        self.selection = None;
    }

    /// Jumps to error `index` of the inspector's list: its demonstration, its
    /// first frame, its span highlighted and in view.
    fn show_error(&mut self, index: usize) {
        let Some(l) = &self.loaded else { return };
        let Some(e) = inspector::all_errors(l).get(index).copied() else { return };
        let (demo, start, span) = (e.demo, e.start_frame(), e.span());
        let id = l.session.demonstrations[demo].id.clone();
        if demo != self.selected {
            self.select(demo);
        }
        self.playback.playing = false;
        self.playback.seek_frame(start as i64, &self.axis);
        self.inspector.current = Some(index);
        self.highlight = span.map(|s| (id, s));
        if let Some((a, b)) = span {
            let (t0, t1) = (self.axis.frame_start(a), self.axis.frame_end(b));
            if t0 < self.view.start || t1 > self.view.end() {
                // Centre the span, keeping the zoom unless the span does not fit.
                let span_s = self.view.span.max((t1 - t0) * 1.5);
                let view = TimeView { start: (t0 + t1) / 2.0 - span_s / 2.0, span: span_s };
                self.view = view.clamped(self.axis.duration());
            }
        }
    }

    /// The index (in the inspector's list) of the next or previous error from the playhead.
    fn neighbour_error(&self, forward: bool) -> Option<usize> {
        let l = self.loaded.as_ref()?;
        let errors = inspector::all_errors(l);
        let here = (self.selected, self.frame());
        let key = |e: &inspector::Located<'_>| (e.demo, e.start_frame());
        if forward {
            errors.iter().position(|e| key(e) > here)
        } else {
            errors.iter().rposition(|e| key(e) < here)
        }
    }

    /// The reference segments of the shown demonstration (for segment steps).
    fn reference_segments(&self) -> Option<&[crate::model::Segment]> {
        let d = self.loaded.as_ref()?.session.demonstrations.get(self.selected)?;
        d.reference.as_deref().or(d.hypothesis.as_ref().map(|h| h.segments.as_slice()))
    }

    /// Applies one command.
    pub fn apply(&mut self, command: Command) {
        let frame = self.frame() as i64;
        match command {
            Command::SelectDemo(k) => self.select(k),
            Command::Seek(t) => {
                self.playback.time = t.clamp(0.0, self.axis.frame_start(self.axis.len().saturating_sub(1)));
            }
            Command::StepFrames(n) => {
                self.playback.playing = false;
                self.playback.seek_frame(frame + n, &self.axis);
            }
            Command::TogglePlay => {
                let at_end = self.frame() + 1 >= self.axis.len();
                if !self.playback.playing && at_end {
                    self.playback.time = 0.0; // play again from the start
                }
                self.playback.playing = !self.playback.playing && self.axis.len() > 1;
            }
            Command::SetSpeed(s) => self.playback.set_speed(s),
            Command::ScaleSpeed(f) => self.playback.set_speed(self.playback.speed * f),
            Command::JumpStart => self.playback.seek_frame(0, &self.axis),
            Command::JumpEnd => self.playback.seek_frame(i64::MAX, &self.axis),
            Command::NextSegment | Command::PrevSegment => {
                let target = self.reference_segments().and_then(|segs| {
                    if command == Command::NextSegment {
                        playback::next_segment_start(segs, frame as usize)
                    } else {
                        playback::prev_segment_start(segs, frame as usize)
                    }
                });
                if let Some(f) = target {
                    self.playback.seek_frame(f as i64, &self.axis);
                }
            }
            Command::SetView(v) => self.view = v.clamped(self.axis.duration()),
            Command::ZoomToFit => self.view = TimeView::fit(self.axis.duration()),
            Command::ToggleHelp => self.show_help = !self.show_help,
            Command::OpenSessionDialog => {
                let start = self.loaded.as_ref().map(|l| l.dir.clone()).unwrap_or_else(default_session_dir);
                if let Some(dir) = rfd::FileDialog::new()
                    .set_title("Open a grasplab session folder")
                    .set_directory(start)
                    .pick_folder()
                {
                    self.apply(Command::OpenSession(dir));
                }
            }
            Command::OpenSession(dir) => self.request(Pending::Open(dir), None),
            Command::DismissError => self.error = None,
            Command::Edit(e) => self.edit_reference(e),
            Command::RelabelAtCursor(label) => self.relabel_at_cursor(label),
            Command::SplitAtCursor => self.split_at_cursor(),
            Command::MergeAtCursor { next } => self.merge_at_cursor(next),
            Command::DeleteAtCursor => self.delete_at_cursor(),
            Command::AcceptHypothesis => self.accept_hypothesis(),
            Command::AlignTranscription => self.align_transcription(),
            Command::Undo => self.undo(),
            Command::Redo => self.redo(),
            Command::Save => {
                self.save_session();
            }
            Command::SaveAsDialog => self.save_as_dialog(),
            Command::SaveAs(dir) => {
                self.save_to(&dir);
            }
            Command::RestoreRecovery => self.restore_recovery(),
            Command::DiscardRecovery => self.discard_recovery(),
            Command::RequestClose => {
                let ctx = self.ctx.clone();
                self.request(Pending::Close, ctx.as_ref());
            }
            Command::Resolve(r) => {
                let ctx = self.ctx.clone();
                self.resolve(r, ctx.as_ref());
            }
            Command::ToggleInspector => self.inspector.open = !self.inspector.open,
            Command::ShowError(k) => self.show_error(k),
            Command::NextError | Command::PrevError => match self.neighbour_error(command == Command::NextError) {
                Some(k) => self.show_error(k),
                None => self.set_status("No more errors that way", false),
            },
            Command::FilterErrors(f) => self.inspector.filter = f,
            Command::Select(sel) => {
                self.selection = sel.filter(|(a, b)| b > a);
                if self.selection.is_none() {
                    self.playback.loop_range = None;
                }
            }
            Command::ToggleLoop => {
                if self.playback.loop_range.is_some() {
                    self.playback.loop_range = None;
                } else if let Some((a, b)) = self.selection {
                    self.playback.loop_range = Some((a, b));
                    self.playback.time = a;
                    self.playback.playing = true;
                } else {
                    self.set_status("Shift-drag on the timeline to select the span to loop", false);
                }
            }
            Command::ToggleTraining => self.training.open = !self.training.open,
            Command::StartTraining(request) => self.start_training(*request),
            Command::CancelTraining => self.training.jobs.cancel(),
            Command::AdoptRun(index) => self.adopt_run(index),
            c @ (Command::ImportDemos(_) | Command::ReplaceReference { .. }) => self.edit_session(c),
            c @ (Command::ForgetMissingRecent
            | Command::ShowImportDialog
            | Command::ImportTiersDialog
            | Command::OpenTierFile(_)
            | Command::ShowExportDialog
            | Command::ExportTiers { .. }
            | Command::Quit) => self.apply_file_command(c),
        }
    }

    /// The commands that change the open session's data: demonstrations
    /// imported from CSV, a reference replaced from a tier file. Each is
    /// applied to a copy that must validate, so a failed one changes
    /// nothing; the difference then goes through the undo history as one
    /// change (so it is undoable, autosaved to the recovery file, and the
    /// session is re-derived).
    fn edit_session(&mut self, command: Command) {
        let Some(l) = &self.loaded else { return };
        let mut session = l.session.clone();
        let mut select = None;
        let outcome = match command {
            Command::ImportDemos(import) => {
                let n = import.demos.len();
                select = Some(session.demonstrations.len());
                import.apply_to(&mut session);
                Ok(format!("import {n} demonstration(s)"))
            }
            Command::ReplaceReference { demo, segments } => {
                match session.demonstrations.iter().position(|d| d.id == demo) {
                    Some(i) => {
                        // The shown demonstration stays shown, at the same frame.
                        session.demonstrations[i].reference = Some(segments);
                        Ok(format!("replace the reference labels of {demo} from a tier file"))
                    }
                    None => Err(format!("the session has no demonstration {demo:?}")),
                }
            }
            _ => return,
        };
        match outcome.and_then(|msg| session.validate().map(|()| msg).map_err(|e| e.to_string())) {
            Ok(msg) => {
                let patches = match &self.loaded {
                    Some(l) => history::diff(&l.session, &session),
                    None => return,
                };
                self.commit(history::Change { what: msg, patches });
                if let Some(i) = select {
                    self.select(i);
                }
            }
            Err(e) => {
                self.error = Some(e);
                self.files.error_title = "The change was not made";
            }
        }
    }

    fn top_bar(&self, ui: &mut egui::Ui, commands: &mut Vec<Command>) {
        let dirty = self.is_dirty();
        let has = self.loaded.is_some();
        egui::MenuBar::new().ui(ui, |ui| {
            ui.strong("grasplab");
            file_menu::file_menu_ui(ui, &self.files.entries, &self.files.settings.recent, commands);
            if ui.add_enabled(has && dirty, egui::Button::new("Save")).on_hover_text("Ctrl+S").clicked() {
                commands.push(Command::Save);
            }
            ui.separator();
            let undo = self.history.undo_name().map(|w| format!("Undo {w}"));
            if ui
                .add_enabled(undo.is_some(), egui::Button::new("Undo"))
                .on_hover_text(undo.unwrap_or_default())
                .clicked()
            {
                commands.push(Command::Undo);
            }
            let redo = self.history.redo_name().map(|w| format!("Redo {w}"));
            if ui
                .add_enabled(redo.is_some(), egui::Button::new("Redo"))
                .on_hover_text(redo.unwrap_or_default())
                .clicked()
            {
                commands.push(Command::Redo);
            }
            if ui.add_enabled(has, egui::Button::new("Errors…")).on_hover_text("E: the error inspector").clicked() {
                commands.push(Command::ToggleInspector);
            }
            if ui.button("Train…").on_hover_text("Training runs: train, test and compare systems").clicked() {
                commands.push(Command::ToggleTraining);
            }
            if ui.button("Help").on_hover_text("F1: the shortcuts").clicked() {
                commands.push(Command::ToggleHelp);
            }
            if let Some(l) = &self.loaded {
                ui.separator();
                let mark = if dirty { " (unsaved changes)" } else { "" };
                ui.label(format!("{}{mark}", l.dir.display()));
            }
            if let Some(p) = &self.recovery_problem {
                ui.colored_label(ui.visuals().warn_fg_color, p);
            }
            if let Some(s) = &self.status {
                ui.separator();
                let color = if s.error { ui.visuals().warn_fg_color } else { ui.visuals().weak_text_color() };
                ui.colored_label(color, &s.text);
            }
        });
    }

    /// The recovery offer and the unsaved-changes question.
    fn dialogs(&self, ctx: &egui::Context, commands: &mut Vec<Command>) {
        if let Some(r) = &self.recovery_offer {
            egui::Window::new("Unsaved edits found").collapsible(false).resizable(false).show(ctx, |ui| {
                ui.label(format!(
                    "This session has {} unsaved change(s) from an earlier run that did not save or quit normally:",
                    r.patches.len()
                ));
                for e in r.edits.iter().rev().take(8) {
                    ui.monospace(e);
                }
                if r.edits.len() > 8 {
                    ui.label(format!("... and {} more", r.edits.len() - 8));
                }
                ui.horizontal(|ui| {
                    if ui.button("Restore the edits").clicked() {
                        commands.push(Command::RestoreRecovery);
                    }
                    if ui.button("Discard them").clicked() {
                        commands.push(Command::DiscardRecovery);
                    }
                });
            });
        }
        if let Some(p) = &self.pending {
            let what = match p {
                Pending::Close => "closing".to_string(),
                Pending::Open(d) => format!("opening {}", d.display()),
            };
            egui::Window::new("Save the changes?").collapsible(false).resizable(false).show(ctx, |ui| {
                ui.label(format!("The session has unsaved changes. Save them before {what}?"));
                ui.horizontal(|ui| {
                    if ui.button("Save").clicked() {
                        commands.push(Command::Resolve(Resolution::Save));
                    }
                    if ui.button("Discard the changes").clicked() {
                        commands.push(Command::Resolve(Resolution::Discard));
                    }
                    if ui.button("Cancel").clicked() {
                        commands.push(Command::Resolve(Resolution::Cancel));
                    }
                });
            });
        }
    }

    fn main_ui(&mut self, ui: &mut egui::Ui, commands: &mut Vec<Command>) {
        let frame = self.frame();
        let Some(loaded) = &self.loaded else {
            egui::CentralPanel::default().show(ui, |ui| {
                ui.centered_and_justified(|ui| {
                    if ui.button("No session open: Open session…").clicked() {
                        commands.push(Command::OpenSessionDialog);
                    }
                });
            });
            return;
        };
        egui::Panel::left("browser").resizable(true).default_size(250.0).show(ui, |ui| {
            browser::browser_ui(ui, loaded, self.selected, &mut self.browser, commands);
        });
        let Some(demo) = loaded.session.demonstrations.get(self.selected) else {
            egui::CentralPanel::default().show(ui, |ui| {
                ui.label("This session has no demonstrations.");
            });
            return;
        };
        // Added before the timeline's panel so that it sits below it.
        let view = self.view;
        egui::Panel::bottom("channels").resizable(false).show(ui, |ui| {
            self.channels.ui(ui, loaded, demo, &self.axis, view, frame, commands);
        });
        egui::Panel::bottom("timeline").resizable(false).show(ui, |ui| {
            ui.add_space(4.0);
            // One line each, cut at the panel's edge: an hour's transcription
            // wrapped would be hundreds of lines and tens of thousands of glyphs.
            let reference = format!("{} ({}): reference  {}", demo.id, demo.user, demo.transcription.join(" "));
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
            let tiers = vec![
                timeline::Tier {
                    name: "hypothesis",
                    segments: demo.hypothesis.as_ref().map(|h| h.segments.as_slice()),
                },
                timeline::Tier { name: "reference", segments: demo.reference.as_deref() },
            ];
            let errors = inspector::marks_of(loaded, self.selected);
            let highlight = self.highlight.as_ref().filter(|(d, _)| *d == demo.id).map(|(_, s)| *s);
            let input = timeline::TimelineInput {
                axis: &self.axis,
                inventory: &loaded.session.inventory,
                tiers,
                edit_tier: Some(1),
                errors,
                highlight,
                selection: self.selection,
                frame,
                view: self.view,
            };
            timeline::timeline_ui(ui, &input, commands);
            playback::controls_ui(ui, &self.playback, &self.axis, commands);
            ui.add_space(4.0);
        });
        let hand = &mut self.hand;
        egui::CentralPanel::default().show(ui, |ui| {
            ui.columns(2, |cols| {
                tactile::tactile_ui(&mut cols[0], loaded, demo, frame);
                hand.ui(&mut cols[1], loaded, demo, frame);
            });
        });
    }
}

impl GraspApp {
    /// One frame of the whole UI: what [`eframe::App::ui`] runs, callable
    /// without eframe (benchmarks drive it on a bare [`egui::Context`]).
    pub fn frame_ui(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        self.ctx = Some(ctx.clone());
        // Shortcuts first, so a focused button never eats Space or the arrows.
        let mut commands = std::mem::take(&mut self.commands);
        // While typing only Ctrl shortcuts apply (see `shortcuts::consume`):
        // Space, digits and the arrows belong to the text field then.
        commands.extend(shortcuts::consume(&ctx, &self.shortcuts));
        self.training.jobs.poll();

        let dt = ctx.input(|i| i.stable_dt) as f64;
        self.playback.advance(dt, &self.axis);
        if self.playback.playing {
            let t = self.playback.time;
            self.view = self.view.following(t).clamped(self.axis.duration());
            ctx.request_repaint();
        }

        egui::Panel::top("top_bar").show(ui, |ui| self.top_bar(ui, &mut commands));
        self.main_ui(ui, &mut commands);

        self.dialogs(&ctx, &mut commands);
        if self.inspector.open {
            if let Some(l) = &self.loaded {
                inspector::inspector_window(&ctx, l, &self.inspector, &mut commands);
            }
        }
        // Closing with unsaved changes asks first.
        if ctx.input(|i| i.viewport().close_requested()) && !self.allow_close && self.is_dirty() {
            ctx.send_viewport_cmd(egui::ViewportCommand::CancelClose);
            commands.push(Command::RequestClose);
        }
        training::training_window(&ctx, &mut self.training, self.loaded.as_ref(), &mut commands);

        let mut open = self.show_help;
        shortcuts::help_window(&ctx, &mut open, &self.shortcuts);
        if open != self.show_help {
            commands.push(Command::ToggleHelp);
        }
        if let Some(message) = &self.error {
            egui::Window::new(self.files.error_title).collapsible(false).resizable(false).show(&ctx, |ui| {
                ui.label(message);
                if ui.button("OK").clicked() {
                    commands.push(Command::DismissError);
                }
            });
        }

        self.files_ui(&ctx, &mut commands);

        for c in commands {
            self.apply(c);
        }
        if std::mem::take(&mut self.files.quit) {
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
            self.files.quitting = true;
        }
    }
}

impl eframe::App for GraspApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.frame_ui(ui);
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        self.settings().to_storage(storage);
    }
}
