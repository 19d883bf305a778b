//! The desktop app (eframe, glow renderer): the Qt tool of thesis 4.4/5.2.1
//! rebuilt. [`GraspApp`] is a thin shell over [`crate::app::AppState`] (the
//! app's state and its reducer, no egui there): it holds the panels' own
//! drawing state and the list of [`windows`], lets every panel read the
//! state and push [`Command`]s while it draws, applies them at the end of
//! the frame, and carries out the [`Effect`]s they return (native dialogs,
//! closing the window, error windows).
//!
//! One module per panel or window:
//! - [`top_bar`] (with the [`file_menu`]), [`browser`]: users and
//!   demonstrations, train/test tags, error counts;
//! - [`tactile`]: the pad heatmap; [`hand_view`]: the 3D hand, both over the
//!   [`scene`] cache of the users' hands;
//! - [`timeline`]: the coloured reference and hypothesis tiers, the ruler, the
//!   playhead, with the [`playback`] bar; [`channels`]: plots of chosen
//!   channels under the timeline, on its time axis; [`live_view`]: the same
//!   panels fed by a recording under way (the [`record`] window's);
//! - windows: [`dialogs`] (the recovery offer, the unsaved-changes question,
//!   errors), [`inspector`] (recognition errors, over the [`confusion`]
//!   matrix), [`training`], [`help`] (the [`shortcuts`], every key in one
//!   table), [`import_dialog`] and [`tier_files`];
//! - [`palette`]: the colours; [`settings`]: eframe's storage of the settings;
//!   [`headless`]: the app driven without a window (`grasplab bench app`).

pub mod browser;
pub mod channels;
pub mod confusion;
pub mod dialogs;
pub mod file_menu;
pub mod hand_view;
pub mod bench_window;
pub mod headless;
pub mod help;
pub mod import_dialog;
pub mod inspector;
pub mod live_view;
pub mod palette;
pub mod path_prompt;
pub mod playback;
pub mod scene;
pub mod settings;
pub mod shortcuts;
pub mod tactile;
pub mod tier_files;
pub mod timeline;
pub mod top_bar;
pub mod training;
pub mod record;
pub mod windows;

use std::collections::VecDeque;
use std::path::{Path, PathBuf};

use crate::app::errors::InspectorState;
use crate::app::playback::Playback;
use crate::app::recovery::Recovery;
use crate::app::time::TimeView;
use crate::app::{
    AppState, Command, Effect, FileCommand, LoadedSession, Pending, Settings, Status, TrainingJobs, Window,
};
use dialogs::{ErrorWindow, Questions};
use file_menu::{file_menu_entries, MenuEntry};
use hand_view::HandView;
use help::HelpWindow;
use import_dialog::ImportDialog;
use inspector::InspectorWindow;
use path_prompt::{NativeDialogs, PathAnswer, PathPrompt, PathRequest};
use scene::SceneCache;
use shortcuts::ShortcutTable;
use tier_files::{ExportDialog, TierImportDialog, TierImportWindow};
use training::TrainingPanel;
use windows::{AppWindow, WindowContext};

/// The height the tactile pads and the 3D hand keep before the channel
/// plots show (the plots go first in a small window, the timeline last).
pub const CENTRAL_MIN_HEIGHT: f32 = 140.0;

/// The window size the app opens with.
pub const INITIAL_SIZE: [f32; 2] = [1280.0, 860.0];

/// Opens the app window and runs until it is closed: on `session_dir` when
/// given, else on the last session if it still loads, else on the bundled sample.
pub fn run_app(session_dir: Option<PathBuf>) -> anyhow::Result<()> {
    run_app_with(session_dir, StartOptions::default())
}

/// A window the app can open at the start (`grasplab app --show ...`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum StartWindow {
    /// Help: the shortcuts (F1).
    Help,
    /// The error inspector.
    Errors,
    /// The training window.
    Training,
    /// The Record window (File > Record from LSL).
    Record,
}

/// How the app starts besides its session: where the playhead is, the
/// window's size, the windows open.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StartOptions {
    /// The playhead's time in seconds.
    pub at: Option<f64>,
    /// The window's inner size in points.
    pub size: Option<[f32; 2]>,
    /// Windows open at the start.
    pub show: Vec<StartWindow>,
}

/// The native options of the app's window (glow, a depth buffer for the 3D hand).
pub fn native_options(size: [f32; 2]) -> eframe::NativeOptions {
    eframe::NativeOptions {
        renderer: eframe::Renderer::Glow,
        depth_buffer: 24,
        viewport: egui::ViewportBuilder::default().with_inner_size(size).with_title("grasplab"),
        ..Default::default()
    }
}

/// [`run_app`] with start options.
pub fn run_app_with(session_dir: Option<PathBuf>, start: StartOptions) -> anyhow::Result<()> {
    let options = native_options(start.size.unwrap_or(INITIAL_SIZE));
    eframe::run_native(
        "grasplab",
        options,
        Box::new(move |cc| {
            let mut app = GraspApp::start(cc, session_dir.as_deref());
            app.apply_start(&start);
            Ok(Box::new(app))
        }),
    )
    .map_err(|e| anyhow::anyhow!("the app window: {e}"))
}

/// The app's windows, drawn over the panels in this order.
pub struct Windows {
    /// The recovery offer and the unsaved-changes question.
    pub questions: Questions,
    /// The error inspector.
    pub inspector: InspectorWindow,
    /// The training window.
    pub training: TrainingPanel,
    /// The shortcuts.
    pub help: HelpWindow,
    /// The last error.
    pub error: ErrorWindow,
    /// The CSV import dialog.
    pub import: ImportDialog,
    /// The tier export dialog.
    pub export: ExportDialog,
    /// The tier import dialog.
    pub tier_import: TierImportWindow,
    /// The Record window.
    pub record: record::RecordWindow,
    /// The path window (typed path or native dialog), drawn over the others.
    pub path: PathPrompt,
}

impl Windows {
    fn new(native: NativeDialogs) -> Self {
        Self {
            questions: Questions,
            inspector: InspectorWindow::default(),
            training: TrainingPanel::default(),
            help: HelpWindow::default(),
            error: ErrorWindow::default(),
            import: ImportDialog::default(),
            export: ExportDialog::default(),
            tier_import: TierImportWindow::default(),
            record: record::RecordWindow::default(),
            path: PathPrompt::new(native),
        }
    }

    /// Every window, in drawing order.
    fn list(&mut self) -> [&mut dyn AppWindow; 9] {
        [
            &mut self.questions,
            &mut self.inspector,
            &mut self.training,
            &mut self.help,
            &mut self.error,
            &mut self.import,
            &mut self.export,
            &mut self.tier_import,
            &mut self.record,
        ]
    }
}

/// The app: its state, the panels' drawing state and the windows.
pub struct GraspApp {
    state: AppState,
    /// The context of the window, for the effects that talk to it.
    ctx: egui::Context,
    browser: browser::BrowserState,
    channels: channels::ChannelPanel,
    hand: HandView,
    scene: SceneCache,
    menu: Vec<MenuEntry>,
    shortcuts: ShortcutTable,
    windows: Windows,
    /// The timeline panel's height in the last frame (the room the other
    /// bottom panel leaves it).
    timeline_height: Option<f32>,
}

impl GraspApp {
    /// The app on eframe's context, opening `session_dir` if given (a session
    /// that cannot be read shows an error window; the app carries on without it).
    /// The settings come from eframe's storage.
    pub fn new(cc: &eframe::CreationContext<'_>, session_dir: Option<&Path>) -> Self {
        Self::with_settings(cc, settings::from_storage(cc.storage), session_dir)
    }

    /// The app as the binary starts it: on `explicit` when given, else on
    /// the last session if it still loads, else on the bundled sample.
    pub fn start(cc: &eframe::CreationContext<'_>, explicit: Option<&Path>) -> Self {
        let mut app = Self::new(cc, None);
        app.open_at_start(explicit);
        app
    }

    /// The app without eframe or a GL context (benchmarks, tests): everything
    /// but the 3D scene, as under kittest. Drive it with [`Self::frame_ui`].
    pub fn headless(ctx: &egui::Context, session_dir: Option<&Path>) -> Self {
        Self::with_hand(ctx, HandView::new(None), NativeDialogs::detect(false), Settings::default(), session_dir)
    }

    /// As [`GraspApp::new`] with these settings (recent sessions, speed).
    pub fn with_settings(cc: &eframe::CreationContext<'_>, settings: Settings, session_dir: Option<&Path>) -> Self {
        // Native dialogs only from the real (glow) window: kittest has no GL
        // context, and a GTK dialog would block it.
        let native = NativeDialogs::detect(cc.gl.is_some());
        Self::with_hand(&cc.egui_ctx, HandView::new(cc.gl.clone()), native, settings, session_dir)
    }

    fn with_hand(
        ctx: &egui::Context,
        hand: HandView,
        native: NativeDialogs,
        settings: Settings,
        session_dir: Option<&Path>,
    ) -> Self {
        ctx.set_visuals(egui::Visuals::dark());
        let mut app = Self {
            state: AppState::new(settings),
            ctx: ctx.clone(),
            browser: browser::BrowserState::default(),
            channels: channels::ChannelPanel::default(),
            hand,
            scene: SceneCache::default(),
            menu: file_menu_entries(),
            shortcuts: ShortcutTable::default(),
            windows: Windows::new(native),
            timeline_height: None,
        };
        if let Some(dir) = session_dir {
            let effects = app.state.open(dir);
            app.carry_out(effects);
        }
        app
    }

    /// Applies one command now (as the end of a frame does) and carries out its effects.
    pub fn apply(&mut self, command: impl Into<Command>) {
        let effects = self.state.apply(command);
        self.carry_out(effects);
    }

    /// Carries out effects; a dialog's answer is applied in turn.
    fn carry_out(&mut self, effects: Vec<Effect>) {
        let mut queue = VecDeque::from(effects);
        while let Some(effect) = queue.pop_front() {
            if let Some(next) = self.effect(effect) {
                queue.extend(self.state.apply(next));
            }
        }
    }

    /// Carries out one effect; returns the command a dialog's answer becomes.
    fn effect(&mut self, effect: Effect) -> Option<Command> {
        match effect {
            Effect::AskFolder(purpose) => self.windows.path.ask(PathRequest::Folder(purpose)),
            Effect::AskFile(purpose) => self.windows.path.ask(PathRequest::File(purpose)),
            Effect::Close => self.ctx.send_viewport_cmd(egui::ViewportCommand::Close),
            Effect::CancelClose => self.ctx.send_viewport_cmd(egui::ViewportCommand::CancelClose),
            Effect::Repaint => self.ctx.request_repaint(),
            Effect::ShowError { title, text } => self.windows.error.show_error(title, text),
            Effect::Show(Window::ImportCsv) => self.windows.import.show(self.state.session().map(|l| &l.session)),
            Effect::Show(Window::ExportTiers) => self.windows.export.open = true,
            Effect::Show(Window::Record) => self.windows.record.open = true,
            Effect::Show(Window::TierImport(file)) => {
                self.windows.tier_import.dialog = Some(TierImportDialog::new(file));
            }
        }
        None
    }

    /// Shows a session just read (or built in memory by a benchmark): a fresh
    /// history, its first demonstration, and the offer of any edits left in
    /// its recovery file.
    pub fn open_loaded(&mut self, l: LoadedSession) {
        let effects = self.state.open_loaded(l);
        self.carry_out(effects);
    }

    /// Opens the session to start with (see [`GraspApp::start`]).
    pub fn open_at_start(&mut self, explicit: Option<&Path>) {
        let effects = self.state.open_at_start(explicit);
        self.carry_out(effects);
    }

    /// Applies `grasplab app`'s start options: the playhead, the windows open.
    pub fn apply_start(&mut self, start: &StartOptions) {
        if let Some(t) = start.at {
            self.apply(crate::app::TimeCommand::Seek(t));
        }
        for w in &start.show {
            match w {
                StartWindow::Help => self.apply(crate::app::ViewCommand::ToggleHelp),
                StartWindow::Errors => self.apply(crate::app::InspectCommand::ToggleWindow),
                StartWindow::Training => self.apply(crate::app::TrainingCommand::ToggleWindow),
                StartWindow::Record => self.windows.record.open = true,
            }
        }
    }

    /// One frame of the whole UI: what [`eframe::App::ui`] runs, callable
    /// without eframe (benchmarks drive it on a bare [`egui::Context`]).
    pub fn frame_ui(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        self.ctx = ctx.clone();
        let loaded = self.state.session();
        self.shortcuts.update(loaded.map(|l| &l.session.inventory));
        self.scene.update(loaded.map_or(&[][..], |l| &l.session.users));
        // Shortcuts first, so a focused button never eats Space or the arrows.
        // While typing only Ctrl shortcuts apply (see `shortcuts::consume`):
        // Space, digits and the arrows belong to the text field then.
        let mut commands = shortcuts::consume(&ctx, self.shortcuts.entries());
        let effects = self.state.tick(ctx.input(|i| i.stable_dt) as f64);
        self.carry_out(effects);
        if self.state.document.is_watching() {
            // Wake up while idle to notice another process's changes.
            ctx.request_repaint_after(crate::app::outside::POLL_INTERVAL);
        }

        egui::Panel::top("top_bar").show(ui, |ui| top_bar::top_bar_ui(ui, &self.state, &self.menu, &mut commands));
        egui::Panel::bottom("status_bar").show(ui, |ui| top_bar::status_bar_ui(ui, &self.state));
        self.panels_ui(ui, &mut commands);
        let cx = WindowContext { state: &self.state, shortcuts: self.shortcuts.entries() };
        for window in self.windows.list() {
            window.show(&ctx, &cx, &mut commands);
        }
        self.path_window(&ctx, &mut commands);
        // Closing asks first when there are unsaved changes (the reducer decides).
        if ctx.input(|i| i.viewport().close_requested()) && !self.state.document.close_allowed() {
            commands.push(FileCommand::RequestClose.into());
        }
        for c in commands {
            self.apply(c);
        }
    }

    /// The path window: opened by the windows that asked for a path this
    /// frame, its answer handed to whoever asked.
    fn path_window(&mut self, ctx: &egui::Context, commands: &mut Vec<Command>) {
        let w = &mut self.windows;
        if let Some(r) = w.import.asked.take().or_else(|| w.export.asked.take()) {
            w.path.ask(r);
        }
        w.path.ui(ctx);
        match w.path.take_answer() {
            Some(PathAnswer::Command(c)) => {
                if matches!(c, Command::File(FileCommand::ExportTiers { .. })) {
                    w.export.open = false;
                }
                commands.push(c);
            }
            Some(PathAnswer::Mapping(p)) => w.import.set_mapping(p),
            Some(PathAnswer::CsvFiles(f)) => w.import.set_files(f),
            None => {}
        }
    }

    /// The panels: the browser on the left, the channel plots and the
    /// timeline at the bottom, the heatmap and the 3D hand in the middle.
    fn panels_ui(&mut self, ui: &mut egui::Ui, commands: &mut Vec<Command>) {
        let Some(loaded) = self.state.session() else {
            egui::CentralPanel::default().show(ui, |ui| {
                ui.centered_and_justified(|ui| {
                    if ui.button("No session open: Open session…").clicked() {
                        commands.push(FileCommand::OpenSessionDialog.into());
                    }
                });
            });
            return;
        };
        let view = &self.state.view;
        let width = ui.available_width();
        let browser = egui::Panel::left("browser").resizable(true).default_size(250f32.min(width * 0.3));
        browser.max_size((width * 0.5).max(120.0)).show(ui, |ui| {
            browser::browser_ui(ui, loaded, view.selected(), &mut self.browser, commands);
        });
        // While the Record window records, the main panels show the stream.
        if let Some(rec) = self.windows.record.live() {
            let panels = live_view::LivePanels {
                channels: &mut self.channels,
                hand: &mut self.hand,
                scene: &self.scene,
                timeline_height: &mut self.timeline_height,
            };
            live_view::live_panels_ui(ui, loaded, rec, panels);
            return;
        }
        let Some(demo) = view.demo(loaded) else {
            egui::CentralPanel::default().show(ui, |ui| {
                ui.label("This session has no demonstrations.");
            });
            return;
        };
        let frame = view.frame();
        // The timeline is the last thing to shrink: the plots get what is
        // left after it and the central panel's minimum (none at all when
        // not even their picker row fits).
        let timeline_height = self.timeline_height.unwrap_or(220.0);
        let spare = ui.available_height() - timeline_height - CENTRAL_MIN_HEIGHT;
        if let Some(max_plots) = channels::plots_fitting(spare) {
            // Added before the timeline's panel so that it sits below it.
            egui::Panel::bottom("channels").resizable(false).show(ui, |ui| {
                self.channels.ui(ui, loaded, demo, view.axis(), view.time_view(), frame, max_plots, commands);
            });
        } else {
            self.channels.left_out();
        }
        let shown = egui::Panel::bottom("timeline").resizable(false).show(ui, |ui| {
            timeline::timeline_panel(ui, &self.state, demo, commands);
        });
        self.timeline_height = Some(shown.response.rect.height());
        let (hand, scene) = (&mut self.hand, &self.scene);
        egui::CentralPanel::default().show(ui, |ui| {
            ui.columns(2, |cols| {
                tactile::tactile_ui(&mut cols[0], loaded, scene, demo, frame);
                hand.ui(&mut cols[1], loaded, scene, demo, frame);
            });
        });
    }
}

/// What the tests and the benchmark read.
impl GraspApp {
    /// The app's state.
    pub fn state(&self) -> &AppState {
        &self.state
    }

    /// The open session, if any.
    pub fn session(&self) -> Option<&LoadedSession> {
        self.state.session()
    }

    /// The index of the demonstration shown.
    pub fn selected(&self) -> usize {
        self.state.view.selected()
    }

    /// The id of the demonstration shown.
    pub fn selected_id(&self) -> Option<&str> {
        self.state.selected_id()
    }

    /// The frame under the playhead.
    pub fn frame(&self) -> usize {
        self.state.view.frame()
    }

    /// The playback state.
    pub fn playback(&self) -> &Playback {
        self.state.view.playback()
    }

    /// The timeline's visible window.
    pub fn view(&self) -> TimeView {
        self.state.view.time_view()
    }

    /// The selected span (seconds), if any.
    pub fn selection(&self) -> Option<(f64, f64)> {
        self.state.view.selection()
    }

    /// The error inspector's state.
    pub fn inspector(&self) -> &InspectorState {
        self.state.view.inspector()
    }

    /// The highlighted error span: demonstration id and frames.
    pub fn highlight(&self) -> Option<(&str, (usize, usize))> {
        self.state.view.highlight()
    }

    /// The status line.
    pub fn status(&self) -> Option<&Status> {
        self.state.view.status()
    }

    /// Whether the session has changes that are not saved.
    pub fn is_dirty(&self) -> bool {
        self.state.document.is_dirty()
    }

    /// What Ctrl+Z would undo.
    pub fn undo_name(&self) -> Option<&str> {
        self.state.document.history().undo_name()
    }

    /// The recovery offer, if one is shown.
    pub fn recovery_offer(&self) -> Option<&Recovery> {
        self.state.document.recovery_offer()
    }

    /// The question shown while something waits on unsaved changes.
    pub fn pending(&self) -> Option<&Pending> {
        self.state.document.pending()
    }

    /// Whether Quit was chosen (the window has been told to close).
    pub fn quit_requested(&self) -> bool {
        self.state.document.quit_requested()
    }

    /// The settings as they would be saved now.
    pub fn settings(&self) -> Settings {
        self.state.settings()
    }

    /// The message of the error window, if one is shown.
    pub fn error(&self) -> Option<&str> {
        self.windows.error.message()
    }

    /// Whether the 3D scene exists (only with the glow renderer).
    pub fn has_3d(&self) -> bool {
        self.hand.scene.is_some()
    }

    /// The training runs.
    pub fn jobs(&self) -> &TrainingJobs {
        &self.state.training
    }

    /// The training window's form and choices.
    pub fn training(&self) -> &TrainingPanel {
        &self.windows.training
    }

    /// The training window's state, to change (tests set up its form here).
    pub fn training_mut(&mut self) -> &mut TrainingPanel {
        &mut self.windows.training
    }

    /// The channel plots' panel state.
    pub fn channels(&self) -> &channels::ChannelPanel {
        &self.channels
    }

    /// The Record window (`bench app --with-recording` starts a recording in it).
    pub fn record_window_mut(&mut self) -> &mut record::RecordWindow {
        &mut self.windows.record
    }

    /// The channel plots' panel state (which channels are shown).
    pub fn channels_mut(&mut self) -> &mut channels::ChannelPanel {
        &mut self.channels
    }

    /// The import dialog (tests set its files as the rfd dialogs would).
    pub fn import_dialog_mut(&mut self) -> &mut ImportDialog {
        &mut self.windows.import
    }

    /// The import dialog.
    pub fn import_dialog(&self) -> &ImportDialog {
        &self.windows.import
    }

    /// The path window (what it asks, its text and error).
    pub fn path_prompt(&self) -> &PathPrompt {
        &self.windows.path
    }

    /// The tier import dialog, while it is shown.
    pub fn tier_import_dialog(&self) -> Option<&TierImportDialog> {
        self.windows.tier_import.dialog.as_ref()
    }
}

impl eframe::App for GraspApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.frame_ui(ui);
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        settings::to_storage(&self.state.settings(), storage);
    }
}
