//! The 3D hand panel: the hand (capsules, a palm) posed by the current
//! frame's calibrated angles, pads coloured by their values; drag to orbit,
//! scroll to zoom (gently), double-click or "Reset view" for the palm-side view.

use std::sync::{Arc, Mutex};

use std::hash::{Hash, Hasher};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::scene::SceneCache;
use crate::app::LoadedSession;
use crate::data::Demonstration;
use crate::model::label_edit::segment_at;
use crate::model::labels::ClassRole;
use crate::render::hand3d::{paint_callback, HandFrame, HandScene, OrbitCamera, BACKGROUND, WHEEL_ZOOM_PER_POINT};
use crate::render::heatmap::heat_color;
use crate::sim::hand::HandSkeleton;
use crate::sim::objects::{object_for_grasp, Shape};
use crate::sim::postures::posture;

/// The grasp under the playhead and the object drawn for it (by
/// demonstration and segment start, so it stays the same while the grasp lasts).
type HeldObject = Option<((String, usize), Option<(Shape, nalgebra::Isometry3<f64>)>)>;

/// The panel's own state: the GPU scene (none without a GL renderer, e.g. in
/// kittest) and the camera.
pub struct HandView {
    /// The three-d scene on egui's GL context.
    pub scene: Option<Arc<Mutex<HandScene>>>,
    /// Why there is no scene, when there is none.
    pub unavailable: Option<String>,
    /// The orbit camera.
    pub camera: OrbitCamera,
    held: HeldObject,
}

impl HandView {
    /// A view on egui's glow context, if the app has one.
    pub fn new(gl: Option<Arc<three_d::context::Context>>) -> Self {
        let (scene, unavailable) = match gl {
            Some(gl) => match HandScene::new(gl) {
                Ok(s) => (Some(Arc::new(Mutex::new(s))), None),
                Err(e) => (None, Some(format!("3D view unavailable: {e:#}"))),
            },
            None => (None, Some("3D view unavailable: the app runs without the OpenGL (glow) renderer".into())),
        };
        Self { scene, unavailable, camera: OrbitCamera::default(), held: None }
    }

    /// The object of the grasp under the playhead (by the ground truth, else
    /// the reference labels), drawn from the simulator's catalogue for that
    /// grasp and placed for the user's hand in the grasp's target posture;
    /// the same object while the segment lasts.
    fn held_object(
        &mut self,
        loaded: &LoadedSession,
        skeleton: &HandSkeleton,
        demo: &Demonstration,
        frame: usize,
    ) -> Option<(Shape, nalgebra::Isometry3<f64>)> {
        let tier = demo.truth.as_deref().or(demo.reference.as_deref())?;
        let seg = &tier[segment_at(tier, frame)?];
        if loaded.session.inventory.role_of(&seg.label) != Some(ClassRole::Grasp) {
            return None;
        }
        let key = (demo.id.clone(), seg.start);
        if self.held.as_ref().map(|(k, _)| k) != Some(&key) {
            let mut hasher = std::collections::hash_map::DefaultHasher::new();
            key.hash(&mut hasher);
            let mut rng = ChaCha8Rng::seed_from_u64(hasher.finish());
            let target = posture(&seg.label).map(|p| p.pose).unwrap_or_default();
            let object = object_for_grasp(&seg.label, skeleton, &target, &mut rng).map(|o| (o.shape, o.frame));
            self.held = Some((key, object));
        }
        self.held.as_ref().and_then(|(_, o)| *o)
    }

    /// Draws the hand of `frame`.
    pub fn ui(
        &mut self,
        ui: &mut egui::Ui,
        loaded: &LoadedSession,
        hands: &SceneCache,
        demo: &Demonstration,
        frame: usize,
    ) {
        let user_hand = hands.hand(&demo.user);
        ui.horizontal(|ui| {
            ui.strong("Hand");
            ui.label(format!("{}: {}", demo.user, user_hand.caption()));
            if ui.small_button("Reset view").on_hover_text("The palm-side view (or double-click the hand)").clicked() {
                self.camera = OrbitCamera::default();
            }
        });
        let size = ui.available_size().max(egui::vec2(60.0, 60.0));
        let (rect, response) = ui.allocate_exact_size(size, egui::Sense::click_and_drag());
        ui.painter().rect_filled(rect, egui::CornerRadius::same(2), BACKGROUND);
        if response.double_clicked() {
            self.camera = OrbitCamera::default();
        }
        if response.dragged() {
            let d = response.drag_delta();
            self.camera = self.camera.dragged(d.x, d.y);
        }
        if response.hovered() {
            let (zoom, scroll) = ui.input(|i| (i.zoom_delta(), i.smooth_scroll_delta().y));
            let factor = if zoom != 1.0 { zoom } else { (scroll * WHEEL_ZOOM_PER_POINT).exp() };
            if factor != 1.0 {
                self.camera = self.camera.zoomed(factor);
            }
        }
        let object =
            if self.scene.is_some() { self.held_object(loaded, &user_hand.skeleton, demo, frame) } else { None };
        match &self.scene {
            Some(scene) => {
                let geometry = user_hand.skeleton.forward_kinematics(&loaded.pose_at(demo, frame));
                let colors: Vec<egui::Color32> = loaded
                    .pads_at(demo, frame, hands.skeleton())
                    .iter()
                    .map(|r| r.value.map_or(egui::Color32::from_gray(60), |v| heat_color(v, r.masked)))
                    .collect();
                let mut hand = HandFrame::from_geometry(&geometry, &colors);
                hand.object = object;
                ui.painter().add(paint_callback(rect, scene.clone(), hand, self.camera));
            }
            None => {
                let text = self.unavailable.as_deref().unwrap_or("3D view unavailable");
                ui.painter().text(
                    rect.center(),
                    egui::Align2::CENTER_CENTER,
                    text,
                    egui::FontId::proportional(13.0),
                    egui::Color32::GRAY,
                );
            }
        }
    }
}
