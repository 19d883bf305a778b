//! The Record window (File > Record from LSL…): choose a stream, a user and
//! a label set, Start and Stop; while recording it shows the frames, the
//! hypothesis tier growing as segments become final, and their latency.
//! When the recording ends it joins the session through the command path
//! (one undoable change) and is shown, ready for correction.
//!
//! The recorder runs in [`crate::app::live_record`]; this window only draws
//! its state and pushes the import.

use super::windows::{AppWindow, WindowContext};
use crate::app::live_record::{LiveRecording, RecordRequest};
use crate::app::{Command, EditCommand};

/// The Record window.
#[derive(Default)]
pub struct RecordWindow {
    /// Whether it is shown.
    pub open: bool,
    stream: String,
    user: String,
    labels: String,
    recording: Option<LiveRecording>,
    status: String,
}

impl RecordWindow {
    fn ui(&mut self, ui: &mut egui::Ui, app: &WindowContext<'_>) {
        let session = app.state.session().map(|l| &l.session);
        let recording = self.recording.as_ref().is_some_and(|r| !r.finished);
        ui.add_enabled_ui(!recording, |ui| {
            egui::Grid::new("record-form").num_columns(2).show(ui, |ui| {
                let l = ui.label("Stream");
                ui.add(egui::TextEdit::singleline(&mut self.stream).hint_text("name (empty: the only Glove stream)"))
                    .labelled_by(l.id);
                ui.end_row();
                let l = ui.label("User");
                ui.text_edit_singleline(&mut self.user).labelled_by(l.id);
                ui.end_row();
                let l = ui.label("Grasps");
                ui.add(egui::TextEdit::singleline(&mut self.labels).hint_text("PoS, Lat, Tip")).labelled_by(l.id);
                ui.end_row();
            });
        });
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
                    Some(_) if self.user.trim().is_empty() => self.status = "Name the user first.".into(),
                    Some(s) => {
                        let labels =
                            self.labels.split([',', ' ']).filter(|l| !l.is_empty()).map(str::to_string).collect();
                        let req = RecordRequest {
                            stream: self.stream.clone(),
                            user: self.user.trim().to_string(),
                            labels,
                            wait_s: 5.0,
                        };
                        self.recording = Some(LiveRecording::start(s, req));
                        self.status = "Looking for the stream…".into();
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
                for s in &r.segments {
                    ui.label(format!(
                        "{:7.2}-{:7.2} s  {}  ({:.0} ms)",
                        s.start_s,
                        s.end_s,
                        s.segment.label,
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
    /// Takes the recorder's news, also while the window is closed; a
    /// finished recording joins the session through the command path.
    fn poll(&mut self, commands: &mut Vec<Command>) {
        let Some(r) = &mut self.recording else { return };
        if let Some(done) = r.poll() {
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
        if self.recording.as_ref().is_some_and(|r| !r.finished) {
            ctx.request_repaint_after(std::time::Duration::from_millis(50));
        }
        let mut open = self.open;
        egui::Window::new("Record from LSL").open(&mut open).show(ctx, |ui| self.ui(ui, app));
        // A recording goes on (and is kept) when the window is closed.
        self.open = open;
    }
}
