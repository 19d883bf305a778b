//! The playback control bar: start, segment and frame steps, play/pause,
//! speed; zoom to fit and go to a time; pushed as [`TimeCommand`]s; the playhead itself is
//! [`crate::app::playback::Playback`].

use crate::app::playback::{Playback, SPEED_RANGE};
use crate::app::time::{parse_time, TimeAxis};

/// The go-to-time field's label (its accessible name).
pub const GO_TO_TIME: &str = "Go to";
use crate::app::{Command, TimeCommand};

/// The control bar.
pub fn controls_ui(ui: &mut egui::Ui, playback: &Playback, axis: &TimeAxis, commands: &mut Vec<Command>) {
    // Plain words: egui's default fonts have no media-control glyphs.
    ui.horizontal_wrapped(|ui| {
        // Short words and a short slider: the bar fits one line at 1280 px.
        ui.spacing_mut().slider_width = 72.0;
        if ui.button("Start").on_hover_text("First frame (Home)").clicked() {
            commands.push(TimeCommand::JumpStart.into());
        }
        if ui.button("Prev seg").on_hover_text("Start of this or the previous segment (Page Up)").clicked() {
            commands.push(TimeCommand::PrevSegment.into());
        }
        if ui.button("Back").on_hover_text("One frame back (←)").clicked() {
            commands.push(TimeCommand::StepFrames(-1).into());
        }
        let play = if playback.playing { "Pause" } else { "Play" };
        if ui.button(play).on_hover_text("Play / pause (Space)").clicked() {
            commands.push(TimeCommand::TogglePlay.into());
        }
        if ui.button("Forward").on_hover_text("One frame forward (→)").clicked() {
            commands.push(TimeCommand::StepFrames(1).into());
        }
        if ui.button("Next seg").on_hover_text("Start of the next segment (Page Down)").clicked() {
            commands.push(TimeCommand::NextSegment.into());
        }
        if ui.button("End").on_hover_text("Last frame (End)").clicked() {
            commands.push(TimeCommand::JumpEnd.into());
        }
        ui.separator();
        let mut speed = playback.speed;
        let slider = egui::Slider::new(&mut speed, SPEED_RANGE).logarithmic(true).suffix("x").text("Speed");
        if ui.add(slider).changed() {
            commands.push(TimeCommand::SetSpeed(speed).into());
        }
        ui.separator();
        let frame = playback.frame(axis);
        // Padded to the widest value, so the readout does not reflow while playing.
        let last = axis.len().saturating_sub(1);
        let (fw, tw) = (last.to_string().len(), format!("{:.2}", axis.duration()).len());
        ui.monospace(format!(
            "frame {frame:>fw$} / {last}   {:>tw$.2} s / {:.2} s",
            axis.frame_start(frame),
            axis.duration()
        ));
    });
}

/// "Zoom to fit" and the go-to-time field (in the timeline's legend row,
/// so the control bar fits one line at 1280 px).
pub fn view_controls_ui(ui: &mut egui::Ui, axis: &TimeAxis, commands: &mut Vec<Command>) {
    go_to_time(ui, axis, commands);
    if ui.button("Zoom to fit").on_hover_text("Show the whole recording (F)").clicked() {
        commands.push(TimeCommand::ZoomToFit.into());
    }
}

/// The go-to-time field: a time in seconds (or m:ss) and Enter moves the
/// playhead there; a time it cannot read turns the field red.
fn go_to_time(ui: &mut egui::Ui, axis: &TimeAxis, commands: &mut Vec<Command>) {
    let id = ui.make_persistent_id("go_to_time");
    let mut text: String = ui.data(|d| d.get_temp(id)).unwrap_or_default();
    let bad = !text.trim().is_empty() && parse_time(&text).is_none();
    let label = ui.label(GO_TO_TIME);
    let mut edit = egui::TextEdit::singleline(&mut text).desired_width(64.0).hint_text("s or m:ss");
    if bad {
        edit = edit.text_color(ui.visuals().error_fg_color);
    }
    let response =
        ui.add(edit).labelled_by(label.id).on_hover_text("Move the playhead to a time: seconds or m:ss, then Enter");
    if response.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter)) {
        if let Some(t) = parse_time(&text) {
            commands.push(TimeCommand::Seek(t.min(axis.duration())).into());
            text.clear();
        }
    }
    ui.data_mut(|d| d.insert_temp(id, text));
}
