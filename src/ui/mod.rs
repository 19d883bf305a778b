//! The desktop app (eframe, glow renderer): the Qt tool of thesis 4.4/5.2.1
//! rebuilt. One module per panel; panels only read state and push
//! [`Command`]s, which [`GraspApp`] applies at the end of the frame.
//!
//! - [`browser`]: users and demonstrations, train/test tags, error counts;
//! - [`tactile`]: the pad heatmap; [`hand_view`]: the 3D hand;
//! - [`timeline`]: the coloured reference and hypothesis tiers, the ruler, the playhead;
//! - [`channels`]: plots of chosen channels under the timeline, on its time axis;
//! - [`playback`]: play/pause, speed, stepping; [`shortcuts`]: every key in one table.

pub mod browser;
pub mod channels;
pub mod commands;
pub mod hand_view;
pub mod loaded;
pub mod playback;
pub mod shortcuts;
pub mod tactile;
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

/// Opens the app window on `session_dir` and runs until it is closed.
pub fn run_app(session_dir: PathBuf) -> anyhow::Result<()> {
    let options = eframe::NativeOptions {
        renderer: eframe::Renderer::Glow,
        depth_buffer: 24,
        viewport: egui::ViewportBuilder::default().with_inner_size(INITIAL_SIZE).with_title("grasplab"),
        ..Default::default()
    };
    eframe::run_native("grasplab", options, Box::new(move |cc| Ok(Box::new(GraspApp::new(cc, Some(&session_dir))))))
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
}

impl GraspApp {
    /// The app on eframe's context, opening `session_dir` if given (a session
    /// that cannot be read shows an error window; the app carries on without it).
    pub fn new(cc: &eframe::CreationContext<'_>, session_dir: Option<&Path>) -> Self {
        Self::with_hand(&cc.egui_ctx, HandView::new(cc.gl.clone()), session_dir)
    }

    /// The app without eframe or a GL context (benchmarks, tests): everything
    /// but the 3D scene, as under kittest. Drive it with [`Self::frame_ui`].
    pub fn headless(ctx: &egui::Context, session_dir: Option<&Path>) -> Self {
        Self::with_hand(ctx, HandView::new(None), session_dir)
    }

    fn with_hand(ctx: &egui::Context, hand: HandView, session_dir: Option<&Path>) -> Self {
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
        };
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
            Ok(l) => self.open_loaded(l),
            Err(e) => self.error = Some(format!("{e:#}")),
        }
    }

    /// Shows a session already loaded (e.g. built in memory by a benchmark),
    /// on its first demonstration, as opening it from disk would.
    pub fn open_loaded(&mut self, loaded: LoadedSession) {
        self.loaded = Some(loaded);
        self.select(0);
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
        }
    }

    fn top_bar(&self, ui: &mut egui::Ui, commands: &mut Vec<Command>) {
        ui.horizontal(|ui| {
            ui.strong("grasplab");
            if ui.button("Open session…").on_hover_text("Ctrl+O").clicked() {
                commands.push(Command::OpenSessionDialog);
            }
            if ui.button("Help").on_hover_text("F1: the shortcuts").clicked() {
                commands.push(Command::ToggleHelp);
            }
            if let Some(l) = &self.loaded {
                ui.separator();
                ui.label(l.dir.display().to_string());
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

impl GraspApp {
    /// One frame of the whole UI: what [`eframe::App::ui`] runs, callable
    /// without eframe (benchmarks drive it on a bare [`egui::Context`]).
    pub fn frame_ui(&mut self, ui: &mut egui::Ui) {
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
            egui::Window::new("Could not open the session").collapsible(false).resizable(false).show(&ctx, |ui| {
                ui.label(message);
                if ui.button("OK").clicked() {
                    commands.push(Command::DismissError);
                }
            });
        }

        for c in commands {
            self.apply(c);
        }
    }
}

impl eframe::App for GraspApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.frame_ui(ui);
    }
}
