//! The main panels while the Record window records (issue 15's "live 3D
//! hand, pads and channel plots; the hypothesis tier growing as segments
//! become final"): the same tactile heatmap, 3D hand, channel plots and
//! timeline as for a saved demonstration, fed with the samples as they
//! arrive. The views follow the newest sample; the timeline shows the last
//! [`LIVE_SPAN_S`] seconds and one tier, the online hypothesis, which grows
//! only by final segments (the undecided tail stays empty). Nothing here
//! edits: seeks and edits from the live panels are dropped, and the recording
//! opens for correction, as a demonstration of the session, when it stops.

use super::channels::{self, ChannelPanel};
use super::hand_view::HandView;
use super::scene::SceneCache;
use super::tactile;
use super::timeline::{timeline_ui, Tier, TimelineInput};
use super::CENTRAL_MIN_HEIGHT;
use crate::app::live_record::LiveRecording;
use crate::app::time::TimeView;
use crate::app::LoadedSession;

/// Seconds of the live recording the timeline and the plots show.
pub const LIVE_SPAN_S: f64 = 20.0;

/// The name of the live hypothesis tier.
pub const LIVE_TIER: &str = "online";

/// The colour of the recording mark.
const RECORDING_COLOR: egui::Color32 = egui::Color32::from_rgb(230, 40, 40);

/// The time window shown for a recording `duration` seconds long: its last
/// [`LIVE_SPAN_S`] seconds, the newest sample at the right edge once the
/// recording is longer than that.
pub fn live_window(duration: f64) -> TimeView {
    TimeView { start: (duration - LIVE_SPAN_S).max(0.0), span: LIVE_SPAN_S }
}

/// The panels the live views need, borrowed from the app for one frame.
pub struct LivePanels<'a> {
    /// The channel plots (the channels picked stay picked).
    pub channels: &'a mut ChannelPanel,
    /// The 3D hand (its camera stays).
    pub hand: &'a mut HandView,
    /// The users' hands.
    pub scene: &'a SceneCache,
    /// The height the timeline took last frame.
    pub timeline_height: &'a mut Option<f32>,
}

/// Draws the live recording `rec` in the main panels (right of the browser).
pub fn live_panels_ui(ui: &mut egui::Ui, loaded: &LoadedSession, rec: &LiveRecording, p: LivePanels<'_>) {
    let demo = &rec.live;
    let frame = demo.frame_count().saturating_sub(1);
    let view = live_window(rec.axis.duration());
    // Seeking or zooming a recording under way has no meaning: the views
    // follow the stream.
    let mut dropped = Vec::new();
    let timeline_height = p.timeline_height.unwrap_or(200.0);
    let spare = ui.available_height() - timeline_height - CENTRAL_MIN_HEIGHT;
    if demo.frame_count() > 0 {
        if let Some(max_plots) = channels::plots_fitting(spare) {
            egui::Panel::bottom("channels").resizable(false).show(ui, |ui| {
                p.channels.ui(ui, loaded, demo, &rec.axis, view, frame, max_plots, &mut dropped);
            });
        } else {
            p.channels.left_out();
        }
    }
    let shown = egui::Panel::bottom("timeline").resizable(false).show(ui, |ui| {
        live_timeline_ui(ui, loaded, rec, view, frame);
    });
    *p.timeline_height = Some(shown.response.rect.height());
    egui::CentralPanel::default().show(ui, |ui| {
        if demo.frame_count() == 0 {
            ui.centered_and_justified(|ui| {
                ui.label("Waiting for the stream's first samples…");
            });
            return;
        }
        ui.columns(2, |cols| {
            tactile::tactile_ui(&mut cols[0], loaded, p.scene, demo, frame);
            p.hand.ui(&mut cols[1], loaded, p.scene, demo, frame);
        });
    });
}

/// What is recorded and the online hypothesis as a tier.
fn live_timeline_ui(ui: &mut egui::Ui, loaded: &LoadedSession, rec: &LiveRecording, view: TimeView, frame: usize) {
    ui.add_space(4.0);
    ui.horizontal(|ui| {
        // A painted dot: the UI font has no record glyph.
        let (dot, _) = ui.allocate_exact_size(egui::vec2(12.0, 12.0), egui::Sense::hover());
        ui.painter().circle_filled(dot.center(), 5.0, RECORDING_COLOR);
        ui.colored_label(RECORDING_COLOR, egui::RichText::new("Recording").strong());
        let stream = if rec.request.stream.is_empty() { "the glove stream" } else { rec.request.stream.as_str() };
        ui.label(format!("{} from {stream}: {} frames, {:.1} s", rec.request.user, rec.frames, rec.at_s));
        if let Some(m) = rec.median_latency() {
            ui.label(format!("· latency median {:.0} ms over {} segments", m * 1000.0, rec.segments.len()));
        }
    });
    let prompt = if rec.request.labels.is_empty() { "(none given)".to_string() } else { rec.request.labels.join("  ") };
    ui.label(egui::RichText::new(format!("Prompted grasps: {prompt}")).strong());
    let labels: Vec<&str> = rec.tier.iter().map(|s| s.label.as_str()).collect();
    let text = format!("online hypothesis (final segments): {}", labels.join(" "));
    ui.add(egui::Label::new(egui::RichText::new(text).monospace()).truncate());
    let input = TimelineInput {
        axis: &rec.axis,
        inventory: &loaded.session.inventory,
        tiers: vec![Tier { name: LIVE_TIER, segments: Some(&rec.tier) }],
        edit_tier: None,
        errors: Vec::new(),
        highlight: None,
        selection: None,
        frame,
        view,
    };
    let mut dropped = Vec::new();
    timeline_ui(ui, &input, &mut dropped);
    ui.weak("The views follow the stream. Stop in the Record window: the recording then opens for correction.");
    ui.add_space(4.0);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_live_window_ends_at_the_newest_sample_once_the_recording_is_long_enough() {
        assert_eq!(live_window(5.0), TimeView { start: 0.0, span: LIVE_SPAN_S });
        let w = live_window(65.0);
        assert!((w.end() - 65.0).abs() < 1e-9 && (w.start - 45.0).abs() < 1e-9, "{w:?}");
    }
}
