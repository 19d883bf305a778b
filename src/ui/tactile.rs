//! The tactile panel: the heatmap of the current frame's 16 pads.

use super::scene::SceneCache;
use crate::app::LoadedSession;
use crate::data::Demonstration;
use crate::render::heatmap::heatmap_ui;

/// Draws the current frame's pad values.
pub fn tactile_ui(ui: &mut egui::Ui, loaded: &LoadedSession, scene: &SceneCache, demo: &Demonstration, frame: usize) {
    // The colour legend (gradient, ticks, masked) is drawn beside the pads.
    ui.strong("Tactile");
    let readings = loaded.pads_at(demo, frame, scene.skeleton());
    // The user's own hand, at the scale shared by all users (see render::user_hand).
    heatmap_ui(ui, &scene.hand(&demo.user).layout, &readings);
}
