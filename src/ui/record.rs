//! The Record window (File > Record from LSL…): choose a stream, a user and
//! a label set, Start and Stop; while recording it shows the frames, the
//! hypothesis tier growing as segments become final, and their latency.
//! When the recording ends it joins the session through the command path
//! (one undoable change) and is shown, ready for correction.
//!
//! The recorder runs in [`crate::app::live_record`]; this window only draws
//! its state and pushes the import.

use super::windows::{AppWindow, WindowContext};
use crate::app::live_record::{drawn_labels, LiveRecording, RecordRequest, StreamSearch};
use crate::app::{Command, EditCommand};

/// The Record window.
pub struct RecordWindow {
    /// Whether it is shown.
    pub open: bool,
    stream: String,
    user: String,
    labels: String,
    recording: Option<LiveRecording>,
    search: Option<StreamSearch>,
    status: String,
    /// Whether segments are decided with a margin (sooner, not exact).
    sooner: bool,
    margin: f64,
}

impl Default for RecordWindow {
    fn default() -> Self {
        Self {
            open: false,
            stream: String::new(),
            user: String::new(),
            labels: String::new(),
            recording: None,
            search: None,
            status: String::new(),
            sooner: false,
            margin: DEFAULT_MARGIN,
        }
    }
}

/// The margin "Decide sooner" starts with: on the thesis network it halved
/// the median latency and left the hypothesis identical to the exact
/// decoder's over 10 minutes (`grasplab bench live --offline --margin 1000`).
/// It is a log score: a model set with other features may need another.
pub const DEFAULT_MARGIN: f64 = 1000.0;

/// Seconds "Find streams" listens for streams.
const SEARCH_S: f64 = 2.0;

/// Width of the form's text fields, in points: a stream name or three
/// grasp names stay readable.
const FIELD_WIDTH: f32 = 240.0;

/// Height of the form's text fields (one line of the body font).
const FIELD_HEIGHT: f32 = 20.0;

/// Grasps in a drawn label set (the thesis prompted three, 5.1).
const DRAWN_GRASPS: usize = 3;

impl RecordWindow {
    fn ui(&mut self, ui: &mut egui::Ui, app: &WindowContext<'_>) {
        let session = app.state.session().map(|l| &l.session);
        // An empty user field records as the user of the demonstration
        // shown, the likeliest to record next (the hint says so).
        let shown_user = app.state.session().and_then(|l| app.state.view.demo(l)).map(|d| d.user.clone());
        let recording = self.recording.as_ref().is_some_and(|r| !r.finished);
        let searching = self.search.as_mut().is_some_and(|s| !s.poll());
        ui.add_enabled_ui(!recording, |ui| {
            egui::Grid::new("record-form").num_columns(3).show(ui, |ui| {
                let l = ui.label("Stream");
                let stream =
                    egui::TextEdit::singleline(&mut self.stream).hint_text("name (empty: the only Glove stream)");
                ui.add_sized([FIELD_WIDTH, FIELD_HEIGHT], stream).labelled_by(l.id);
                let find = ui.add_enabled(!searching, egui::Button::new("Find streams"));
                if find.on_hover_text("list the LSL streams on the network").clicked() {
                    self.search = Some(StreamSearch::start(SEARCH_S));
                }
                ui.end_row();
                let l = ui.label("User");
                let hint = shown_user.as_deref().unwrap_or("who performs");
                let user = egui::TextEdit::singleline(&mut self.user).hint_text(hint);
                ui.add_sized([FIELD_WIDTH, FIELD_HEIGHT], user).labelled_by(l.id);
                ui.end_row();
                let l = ui.label("Grasps");
                let labels = egui::TextEdit::singleline(&mut self.labels).hint_text("PoS, Lat, Tip");
                ui.add_sized([FIELD_WIDTH, FIELD_HEIGHT], labels).labelled_by(l.id);
                let hint = "the grasps this user has recorded least, as grasplab record draws them";
                if ui.button("Draw").on_hover_text(hint).clicked() {
                    match session {
                        None => self.status = "Open a session first: the set is drawn from its grasps.".into(),
                        Some(s) => {
                            // A new draw each click; ties between grasps fall at random.
                            let seed = std::time::SystemTime::now()
                                .duration_since(std::time::UNIX_EPOCH)
                                .map_or(0, |d| d.as_nanos() as u64);
                            match drawn_labels(s, self.user.trim(), DRAWN_GRASPS, seed) {
                                Ok(set) => self.labels = set.join(", "),
                                Err(e) => self.status = format!("No label set: {e}"),
                            }
                        }
                    }
                }
                ui.end_row();
                ui.label("Decisions");
                ui.horizontal(|ui| {
                    let hint = "decide a segment once the paths within this log score of the best agree, not when \
                                every path does: sooner, but the hypothesis may then differ from Recognize's";
                    let check = ui.checkbox(&mut self.sooner, "Decide sooner, margin").on_hover_text(hint);
                    let margin = egui::DragValue::new(&mut self.margin).range(1.0..=1e6).speed(10.0);
                    ui.add_enabled(self.sooner, margin).labelled_by(check.id);
                });
                ui.end_row();
            });
        });
        if searching {
            ui.label(format!("Looking for streams ({SEARCH_S:.0} s)…"));
        } else if let Some(found) = self.search.as_ref().and_then(|s| s.result.as_ref()) {
            match found {
                Ok(list) if list.is_empty() => {
                    ui.label("No LSL stream is visible. Start the glove's driver, or `grasplab stream`.");
                }
                Ok(list) => {
                    ui.label("Streams (click one to record it):");
                    for st in list {
                        // Rounded: a replay's rate is the recorded one times a float factor.
                        let rate = if st.rate_hz > 0.0 {
                            format!("{} Hz", (st.rate_hz * 1000.0).round() / 1000.0)
                        } else {
                            "irregular".into()
                        };
                        let text = format!("{}  ({}, {} channels, {rate})", st.name, st.kind, st.channels);
                        if ui.add_enabled(!recording, egui::Button::selectable(self.stream == st.name, text)).clicked()
                        {
                            self.stream = st.name.clone();
                        }
                    }
                }
                Err(e) => {
                    ui.label(format!("Could not look for streams: {e}"));
                }
            }
        }
        ui.horizontal(|ui| {
            if recording {
                if ui.button("Stop recording").clicked() {
                    if let Some(r) = &self.recording {
                        r.stop();
                    }
                }
            } else if ui.button("Start recording").clicked() {
                match session {
                    None => self.status = "Open a session to record into first.".into(),
                    Some(_) if self.user.trim().is_empty() && shown_user.is_none() => {
                        self.status = "Name the user first.".into()
                    }
                    Some(s) => {
                        let user = match self.user.trim() {
                            "" => shown_user.clone().unwrap_or_default(),
                            typed => typed.to_string(),
                        };
                        let labels =
                            self.labels.split([',', ' ']).filter(|l| !l.is_empty()).map(str::to_string).collect();
                        let req = RecordRequest {
                            stream: self.stream.clone(),
                            user,
                            labels,
                            wait_s: 5.0,
                            margin: self.sooner.then_some(self.margin),
                        };
                        self.start(s, req);
                    }
                }
            }
        });
        if let Some(r) = &self.recording {
            ui.label(format!("{} frames, {:.1} s", r.frames, r.at_s));
            if let Some(m) = r.median_latency() {
                ui.label(format!("latency: median {:.0} ms over {} segments", m * 1000.0, r.segments.len()));
            }
            for m in &r.messages {
                ui.label(m);
            }
            egui::ScrollArea::vertical().max_height(200.0).stick_to_bottom(true).show(ui, |ui| {
                for (seg, s) in r.tier.iter().zip(&r.segments) {
                    ui.label(format!(
                        "{:7.2}-{:7.2} s  {}  ({:.0} ms)",
                        s.start_s,
                        s.end_s,
                        seg.label,
                        s.latency_s * 1000.0
                    ));
                }
            });
        }
        if !self.status.is_empty() {
            ui.label(&self.status);
        }
    }
}

impl RecordWindow {
    /// Starts recording `req` into `session` (the Start button's action;
    /// `grasplab bench app --with-recording` calls it too).
    pub fn start(&mut self, session: &crate::data::Session, req: RecordRequest) {
        self.recording = Some(LiveRecording::start(session, req));
        self.status = "Looking for the stream…".into();
    }

    /// The recording under way or just ended.
    pub fn recording(&self) -> Option<&LiveRecording> {
        self.recording.as_ref()
    }

    /// The recording while it is under way (the main panels draw it).
    pub fn live(&self) -> Option<&LiveRecording> {
        self.recording.as_ref().filter(|r| r.is_live())
    }

    /// Asks the recording under way to stop.
    pub fn stop(&self) {
        if let Some(r) = &self.recording {
            r.stop();
        }
    }

    /// Takes the recorder's news, also while the window is closed; a
    /// finished recording joins the session through the command path.
    fn poll(&mut self, commands: &mut Vec<Command>) {
        let Some(r) = &mut self.recording else { return };
        let done = r.poll();
        if r.is_live() && r.frames > 0 {
            self.status = "Recording: the main panels show the stream live.".into();
        }
        if let Some(done) = done {
            match done {
                Ok(import) => {
                    self.status = format!("Recorded: {}", import.notes.join("; "));
                    commands.push(EditCommand::ImportDemos(import).into());
                }
                Err(e) => self.status = format!("Not recorded: {e}"),
            }
        }
    }
}

impl AppWindow for RecordWindow {
    fn show(&mut self, ctx: &egui::Context, app: &WindowContext<'_>, commands: &mut Vec<Command>) {
        self.poll(commands);
        let searching = self.search.as_ref().is_some_and(|s| s.result.is_none());
        if searching || self.recording.as_ref().is_some_and(|r| !r.finished) {
            ctx.request_repaint_after(std::time::Duration::from_millis(50));
        }
        let mut open = self.open;
        // Wide enough for the form's fields and a stream's description.
        let window = egui::Window::new("Record from LSL").open(&mut open).default_width(FIELD_WIDTH + 220.0);
        window.show(ctx, |ui| self.ui(ui, app));
        // A recording goes on (and is kept) when the window is closed.
        self.open = open;
    }
}
