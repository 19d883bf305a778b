//! The desktop app (eframe, glow renderer): the Qt tool of thesis 4.4/5.2.1
//! rebuilt. One module per panel; panels only read state and push
//! [`Command`]s, which [`GraspApp`] applies at the end of the frame.
//!
//! - [`browser`]: users and demonstrations, train/test tags, error counts;
//! - [`tactile`]: the pad heatmap; [`hand_view`]: the 3D hand;
//! - [`timeline`]: the coloured reference and hypothesis tiers, the ruler, the playhead;
//! - [`playback`]: play/pause, speed, stepping; [`shortcuts`]: every key in one table;
//! - [`file_menu`]: the File menu; [`import_dialog`], [`tier_files`]: CSV and tier
//!   import, tier export; [`settings`]: what persists between runs.

pub mod browser;
pub mod commands;
pub mod file_menu;
pub mod hand_view;
pub mod import_dialog;
pub mod loaded;
pub mod playback;
pub mod settings;
pub mod shortcuts;
pub mod tactile;
pub mod tier_files;
pub mod timeline;

use std::path::{Path, PathBuf};

pub use commands::Command;
use hand_view::HandView;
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
    shortcuts: Vec<Shortcut>,
    show_help: bool,
    error: Option<String>,
    commands: Vec<Command>,
    files: file_menu::FileState,
}

impl GraspApp {
    /// The app on eframe's context, opening `session_dir` if given (a session
    /// that cannot be read shows an error window; the app carries on without it).
    /// The settings come from eframe's storage.
    pub fn new(cc: &eframe::CreationContext<'_>, session_dir: Option<&Path>) -> Self {
        Self::with_settings(cc, settings::Settings::from_storage(cc.storage), session_dir)
    }

    /// As [`GraspApp::new`] with these settings (recent sessions, speed).
    pub fn with_settings(
        cc: &eframe::CreationContext<'_>,
        settings: settings::Settings,
        session_dir: Option<&Path>,
    ) -> Self {
        cc.egui_ctx.set_visuals(egui::Visuals::dark());
        let mut app = Self {
            loaded: None,
            selected: 0,
            axis: TimeAxis::new(&[], 0.01),
            playback: Playback::default(),
            view: TimeView::fit(1.0),
            hand: HandView::new(cc.gl.clone()),
            shortcuts: shortcuts::table(),
            show_help: false,
            error: None,
            commands: Vec::new(),
            files: file_menu::FileState::new(settings),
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

    fn open(&mut self, dir: &Path) {
        match LoadedSession::open(dir) {
            Ok(l) => {
                self.loaded = Some(l);
                self.select(0);
                self.files.settings.remember(dir);
            }
            Err(e) => {
                self.error = Some(format!("{e:#}"));
                self.files.error_title = "Could not open the session";
            }
        }
    }

    fn select(&mut self, index: usize) {
        let Some(l) = &self.loaded else { return };
        let Some(d) = l.session.demonstrations.get(index) else { return };
        self.selected = index;
        self.axis = TimeAxis::new(&d.timestamps, l.session.profile.frame_rate_hz.recip());
        self.playback = Playback { speed: self.playback.speed, ..Playback::default() };
        self.view = TimeView::fit(self.axis.duration());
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
            Command::OpenSession(dir) => self.open(&dir),
            Command::DismissError => self.error = None,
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
    /// nothing; the session is then re-derived (scores, hands). In memory
    /// only: saving is the File menu's Save.
    fn edit_session(&mut self, command: Command) {
        let Some(l) = &self.loaded else { return };
        let dir = l.dir.clone();
        let mut session = l.session.clone();
        let mut select = None;
        let outcome = match command {
            Command::ImportDemos(import) => {
                let n = import.demos.len();
                select = Some(session.demonstrations.len());
                import.apply_to(&mut session);
                Ok(format!("imported {n} demonstrations (not saved yet)"))
            }
            Command::ReplaceReference { demo, segments } => {
                match session.demonstrations.iter().position(|d| d.id == demo) {
                    Some(i) => {
                        // The shown demonstration stays shown, at the same frame.
                        session.demonstrations[i].reference = Some(segments);
                        Ok(format!("replaced the reference labels of {demo} (not saved yet)"))
                    }
                    None => Err(format!("the session has no demonstration {demo:?}")),
                }
            }
            _ => return,
        };
        match outcome.and_then(|msg| session.validate().map(|()| msg).map_err(|e| e.to_string())) {
            Ok(msg) => {
                self.loaded = Some(LoadedSession::from_session(dir, session));
                if let Some(i) = select {
                    self.select(i);
                }
                self.files.status = Some(msg);
            }
            Err(e) => {
                self.error = Some(e);
                self.files.error_title = "The change was not made";
            }
        }
    }

    fn top_bar(&self, ui: &mut egui::Ui, commands: &mut Vec<Command>) {
        egui::MenuBar::new().ui(ui, |ui| {
            ui.strong("grasplab");
            file_menu::file_menu_ui(ui, &self.files.entries, &self.files.settings.recent, commands);
            if ui.button("Help").on_hover_text("F1: the shortcuts").clicked() {
                commands.push(Command::ToggleHelp);
            }
            if let Some(l) = &self.loaded {
                ui.separator();
                ui.label(l.dir.display().to_string());
            }
            if let Some(status) = &self.files.status {
                ui.separator();
                ui.weak(status);
            }
        });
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
            browser::browser_ui(ui, loaded, self.selected, commands);
        });
        let Some(demo) = loaded.session.demonstrations.get(self.selected) else {
            egui::CentralPanel::default().show(ui, |ui| {
                ui.label("This session has no demonstrations.");
            });
            return;
        };
        egui::Panel::bottom("timeline").resizable(false).show(ui, |ui| {
            ui.add_space(4.0);
            ui.label(format!("{} ({}): reference  {}", demo.id, demo.user, demo.transcription.join(" ")));
            // The hypothesis printed just above the bar, as in the thesis's figures.
            match &demo.hypothesis {
                Some(h) => {
                    let labels: Vec<&str> = h.segments.iter().map(|s| s.label.as_str()).collect();
                    ui.monospace(format!("hypothesis ({}): {}", h.model_set, labels.join(" ")));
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
            let input = timeline::TimelineInput {
                axis: &self.axis,
                inventory: &loaded.session.inventory,
                tiers,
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

impl eframe::App for GraspApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        // Shortcuts first, so a focused button never eats Space or the arrows.
        let mut commands = std::mem::take(&mut self.commands);
        commands.extend(shortcuts::consume(&ctx, &self.shortcuts));

        let dt = ctx.input(|i| i.stable_dt) as f64;
        self.playback.advance(dt, &self.axis);
        if self.playback.playing {
            let t = self.playback.time;
            self.view = self.view.following(t).clamped(self.axis.duration());
            ctx.request_repaint();
        }

        egui::Panel::top("top_bar").show(ui, |ui| self.top_bar(ui, &mut commands));
        self.main_ui(ui, &mut commands);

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

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        self.settings().to_storage(storage);
    }
}
