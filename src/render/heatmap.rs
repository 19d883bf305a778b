//! The tactile heatmap: the 16 pads on a palmar outline of the hand, coloured
//! by the viridis map (dark violet when off, through blue and green, to yellow
//! at maximum: lightness rises evenly, so a middle value never looks grey or
//! off, as the thesis's blue-to-orange blend in RGB did), with a gradient
//! legend and ticks beside it; masked pads in a pink that is on no part of the
//! map and stands out from the dark background (thesis 5.2.1 drew them darker).
//!
//! The layout comes from the same [`HandSkeleton`] as the simulator and the 3D
//! view, posed flat and seen from the palm, so every pad sits where its anchor is.

use egui::{Color32, Pos2, Rect, Sense, Stroke, Vec2};

use crate::app::loaded::PadReading;
use crate::sim::hand::{HandPose, HandSkeleton};

/// The colour of a masked (faulty, left out of recognition) pad: on no part
/// of the map, and far from the background and the skin.
pub const MASKED_COLOR: Color32 = Color32::from_rgb(226, 82, 170);
/// The colour of a pad the session's profile has no channel for.
pub const NO_CHANNEL_COLOR: Color32 = Color32::from_gray(40);

/// A pad's colour for a calibrated value in 0..1 (viridis; outside 0..1 and
/// non-finite values are clamped, NaN as off); masked pads are [`MASKED_COLOR`].
pub fn heat_color(value: f32, masked: bool) -> Color32 {
    if masked {
        return MASKED_COLOR;
    }
    let v = if value.is_finite() { value.clamp(0.0, 1.0) } else { 0.0 };
    let c = colorous::VIRIDIS.eval_continuous(f64::from(v));
    Color32::from_rgb(c.r, c.g, c.b)
}

/// The legend's tick values.
pub const LEGEND_TICKS: [f32; 5] = [0.0, 0.25, 0.5, 0.75, 1.0];
/// The width the legend takes at the right of the heatmap.
pub const LEGEND_WIDTH: f32 = 64.0;

/// Draws the colour legend into `rect`: the gradient as a vertical bar
/// (0 at the bottom), ticks with their values, and swatches for masked
/// pads and pads without a channel below it.
pub fn draw_legend(painter: &egui::Painter, rect: Rect, text: Color32) {
    let font = egui::FontId::proportional(10.0);
    let swatches = 2.0 * 16.0;
    let bar = Rect::from_min_max(
        Pos2::new(rect.left() + 4.0, rect.top() + 14.0),
        Pos2::new(rect.left() + 16.0, (rect.bottom() - swatches - 10.0).max(rect.top() + 40.0)),
    );
    painter.text(Pos2::new(rect.left() + 2.0, rect.top()), egui::Align2::LEFT_TOP, "pressure", font.clone(), text);
    // The gradient as thin horizontal bands.
    let steps = (bar.height() as usize).clamp(2, 256);
    for k in 0..steps {
        let (t0, t1) = (k as f32 / steps as f32, (k + 1) as f32 / steps as f32);
        let band = Rect::from_min_max(
            Pos2::new(bar.left(), bar.bottom() - t1 * bar.height()),
            Pos2::new(bar.right(), bar.bottom() - t0 * bar.height() + 0.5),
        );
        painter.rect_filled(band, 0.0, heat_color((t0 + t1) / 2.0, false));
    }
    painter.rect_stroke(bar, 0.0, Stroke::new(1.0, Color32::from_gray(110)), egui::StrokeKind::Outside);
    for t in LEGEND_TICKS {
        let y = bar.bottom() - t * bar.height();
        painter.line_segment([Pos2::new(bar.right(), y), Pos2::new(bar.right() + 4.0, y)], Stroke::new(1.0, text));
        painter.text(Pos2::new(bar.right() + 6.0, y), egui::Align2::LEFT_CENTER, format!("{t}"), font.clone(), text);
    }
    for (k, (fill, label)) in [(MASKED_COLOR, "masked"), (NO_CHANNEL_COLOR, "none")].into_iter().enumerate() {
        let c = Pos2::new(bar.center().x, bar.bottom() + 14.0 + 16.0 * k as f32);
        painter.circle(c, 6.0, fill, Stroke::new(1.0, Color32::from_gray(110)));
        painter.text(Pos2::new(c.x + 10.0, c.y), egui::Align2::LEFT_CENTER, label, font.clone(), text);
    }
}

/// One pad of the 2D layout, in millimetres seen from the palm (x radial to the right, y distal up).
#[derive(Debug, Clone, PartialEq)]
pub struct PadSpot {
    /// The pad anchor name.
    pub name: String,
    /// Centre.
    pub center: [f32; 2],
    /// Drawn radius.
    pub radius: f32,
}

/// The palmar outline and where each pad is drawn on it.
#[derive(Debug, Clone, PartialEq)]
pub struct PalmarLayout {
    /// Each digit's joints, proximal to distal (thumb first).
    pub digits: Vec<Vec<[f32; 2]>>,
    /// The palm's outline polygon.
    pub palm: Vec<[f32; 2]>,
    /// The pads in skeleton order.
    pub pads: Vec<PadSpot>,
    /// Bounding box `[min_x, min_y, max_x, max_y]`.
    pub bounds: [f32; 4],
}

impl PalmarLayout {
    /// The layout of a skeleton in its flat pose.
    pub fn from_skeleton(skeleton: &HandSkeleton) -> Self {
        let g = skeleton.forward_kinematics(&HandPose::flat());
        let p2 = |p: &nalgebra::Point3<f64>| [p.x as f32, p.y as f32];
        let digits: Vec<Vec<[f32; 2]>> = g.fingers.iter().map(|f| f.joints.iter().map(p2).collect()).collect();
        // Palm: wrist corners, the finger bases and MPJs, the thumb's TMJ.
        let mut palm = Vec::new();
        let fingers: Vec<&crate::sim::hand::FingerGeometry> = g.fingers.iter().filter(|f| f.name != "thumb").collect();
        if let (Some(first), Some(last)) = (fingers.first(), fingers.last()) {
            let (fb, lb) = (p2(&first.joints[0]), p2(&last.joints[0]));
            palm.push([fb[0] + 14.0, 0.0]);
            if let Some(thumb) = g.finger("thumb") {
                palm.push(p2(&thumb.joints[0]));
            }
            for f in &fingers {
                palm.push(p2(&f.joints[1]));
            }
            palm.push([lb[0] - 6.0, lb[1] + 10.0]);
            palm.push([lb[0] - 2.0, 0.0]);
        }
        let pads = g
            .pads
            .iter()
            .map(|p| {
                // Side pads face sideways: push them out along their normal so the
                // palmar view shows them beside, not under, the tip pads.
                let side = p.normal.x.abs() > 0.5;
                let push = if side { p.radius * 0.9 } else { 0.0 };
                PadSpot {
                    name: p.name.clone(),
                    center: [(p.position.x + p.normal.x * push) as f32, (p.position.y + p.normal.y * push) as f32],
                    radius: (p.radius as f32 * if side { 0.75 } else { 0.8 }).max(3.0),
                }
            })
            .collect::<Vec<_>>();
        let mut bounds = [f32::MAX, f32::MAX, f32::MIN, f32::MIN];
        let mut grow = |p: [f32; 2], r: f32| {
            bounds[0] = bounds[0].min(p[0] - r);
            bounds[1] = bounds[1].min(p[1] - r);
            bounds[2] = bounds[2].max(p[0] + r);
            bounds[3] = bounds[3].max(p[1] + r);
        };
        digits.iter().flatten().for_each(|&p| grow(p, 8.0));
        palm.iter().for_each(|&p| grow(p, 0.0));
        pads.iter().for_each(|p| grow(p.center, p.radius));
        if bounds[0] > bounds[2] {
            bounds = [-50.0, 0.0, 50.0, 180.0];
        }
        Self { digits, palm, pads, bounds }
    }
}

/// Maps layout millimetres into a screen rectangle, keeping the aspect ratio.
fn fit_transform(bounds: [f32; 4], rect: Rect) -> impl Fn([f32; 2]) -> Pos2 + Copy {
    let (w, h) = ((bounds[2] - bounds[0]).max(1.0), (bounds[3] - bounds[1]).max(1.0));
    let scale = ((rect.width() - 16.0) / w).min((rect.height() - 16.0) / h).max(0.01);
    let cx = rect.center().x - (bounds[0] + w / 2.0) * scale;
    let cy = rect.center().y + (bounds[1] + h / 2.0) * scale;
    move |p: [f32; 2]| Pos2::new(cx + p[0] * scale, cy - p[1] * scale)
}

/// Draws the heatmap into all of `ui`'s available space, with its legend at
/// the right; `readings` follow the layout's pads. Hovering a pad shows its
/// name and value.
pub fn heatmap_ui(ui: &mut egui::Ui, layout: &PalmarLayout, readings: &[PadReading]) {
    let size = ui.available_size().max(Vec2::splat(60.0));
    let (whole, response) = ui.allocate_exact_size(size, Sense::hover());
    let legend_w = if whole.width() > 3.0 * LEGEND_WIDTH { LEGEND_WIDTH } else { 0.0 };
    let rect = Rect::from_min_max(whole.min, Pos2::new(whole.right() - legend_w, whole.bottom()));
    if legend_w > 0.0 {
        let legend = Rect::from_min_max(Pos2::new(rect.right(), whole.top()), whole.max);
        draw_legend(&ui.painter_at(legend), legend, ui.visuals().text_color());
    }
    let painter = ui.painter_at(rect);
    let to_screen = fit_transform(layout.bounds, rect);
    let scale = (to_screen([1.0, 0.0]).x - to_screen([0.0, 0.0]).x).abs();
    let skin = Color32::from_gray(70);

    let palm: Vec<Pos2> = layout.palm.iter().map(|&p| to_screen(p)).collect();
    if palm.len() >= 3 {
        painter.add(egui::Shape::convex_polygon(palm, skin, Stroke::new(1.0, Color32::from_gray(110))));
    }
    for digit in &layout.digits {
        let pts: Vec<Pos2> = digit.iter().map(|&p| to_screen(p)).collect();
        painter.add(egui::Shape::line(pts.clone(), Stroke::new(14.0 * scale, skin)));
        for p in pts {
            painter.circle_filled(p, 7.0 * scale, skin);
        }
    }

    let hover = response.hover_pos();
    let mut hovered: Option<usize> = None;
    for (k, pad) in layout.pads.iter().enumerate() {
        let reading = readings.get(k).cloned().unwrap_or(PadReading { value: None, masked: false });
        let c = to_screen(pad.center);
        let r = pad.radius * scale;
        let fill = match reading.value {
            Some(v) => heat_color(v as f32, reading.masked),
            None => NO_CHANNEL_COLOR,
        };
        painter.circle(c, r, fill, Stroke::new(1.0, Color32::from_gray(20)));
        if reading.masked {
            // A cross as well: "left out" reads without the legend.
            let d = r * 0.5;
            let st = Stroke::new((r * 0.15).clamp(1.0, 3.0), Color32::from_gray(30));
            painter.line_segment([c + Vec2::new(-d, -d), c + Vec2::new(d, d)], st);
            painter.line_segment([c + Vec2::new(-d, d), c + Vec2::new(d, -d)], st);
        }
        if hover.is_some_and(|h| h.distance(c) <= r) {
            hovered = Some(k);
        }
    }
    if let Some(k) = hovered {
        let pad = &layout.pads[k];
        let reading = readings.get(k);
        let value = match reading.and_then(|r| r.value) {
            Some(v) => format!("{v:.3}"),
            None => "no channel".to_string(),
        };
        let masked = if reading.is_some_and(|r| r.masked) { " (masked: left out of recognition)" } else { "" };
        response.on_hover_text_at_pointer(format!("{}: {value}{masked}", pad.name));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Oklab L, a, b of an sRGB colour (Björn Ottosson's matrices).
    fn oklab(c: Color32) -> [f32; 3] {
        let lin = |u: u8| {
            let x = f32::from(u) / 255.0;
            if x <= 0.04045 {
                x / 12.92
            } else {
                ((x + 0.055) / 1.055).powf(2.4)
            }
        };
        let (r, g, b) = (lin(c.r()), lin(c.g()), lin(c.b()));
        let l = (0.412_221_46 * r + 0.536_332_55 * g + 0.051_445_995 * b).cbrt();
        let m = (0.211_903_5 * r + 0.680_699_5 * g + 0.107_396_96 * b).cbrt();
        let s = (0.088_302_46 * r + 0.281_718_85 * g + 0.629_978_7 * b).cbrt();
        [
            0.210_454_26 * l + 0.793_617_8 * m - 0.004_072_047 * s,
            1.977_998_5 * l - 2.428_592_2 * m + 0.450_593_7 * s,
            0.025_904_037 * l + 0.782_771_77 * m - 0.808_675_77 * s,
        ]
    }

    fn chroma(c: Color32) -> f32 {
        let [_, a, b] = oklab(c);
        a.hypot(b)
    }

    fn distance(x: Color32, y: Color32) -> f32 {
        let (p, q) = (oklab(x), oklab(y));
        ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()
    }

    #[test]
    fn the_map_rises_in_lightness_and_its_middle_is_not_grey() {
        let map: Vec<Color32> = (0..=20).map(|k| heat_color(k as f32 / 20.0, false)).collect();
        let light: Vec<f32> = map.iter().map(|&c| oklab(c)[0]).collect();
        for w in light.windows(2) {
            assert!(w[1] > w[0], "lightness rises: {light:?}");
        }
        // The whole range of lightness is used: off is dark, maximum bright.
        assert!(light[0] < 0.35 && light[20] > 0.9, "{light:?}");
        // Every value has colour (the old RGB blend's 0.42 was nearly grey).
        let old_blend_042 = Color32::from_rgb(125, 104, 124);
        assert!(chroma(old_blend_042) < 0.04, "{}", chroma(old_blend_042));
        assert!(map.iter().all(|&c| chroma(c) > 0.07) && chroma(heat_color(0.42, false)) > 0.07);
        // Neighbouring tenths are told apart.
        for k in 0..10 {
            let (a, b) = (heat_color(k as f32 / 10.0, false), heat_color((k + 1) as f32 / 10.0, false));
            assert!(distance(a, b) > 0.05, "{k}: {a:?} {b:?}");
        }
        assert_eq!(heat_color(f32::NAN, false), map[0]);
        assert_eq!(heat_color(7.0, false), map[20]);
    }

    #[test]
    fn masked_pads_stand_out_from_the_map_and_the_background() {
        let masked = heat_color(0.5, true);
        assert_eq!(masked, MASKED_COLOR);
        let background = egui::Visuals::dark().panel_fill;
        assert!(distance(masked, background) > 0.4, "{}", distance(masked, background));
        for k in 0..=20 {
            let c = heat_color(k as f32 / 20.0, false);
            assert!(distance(masked, c) > 0.15, "{k}: {c:?} {}", distance(masked, c));
        }
    }

    #[test]
    fn layout_has_every_pad_of_the_skeleton_inside_its_bounds() {
        let sk = HandSkeleton::load_default();
        let l = PalmarLayout::from_skeleton(&sk);
        assert_eq!(l.pads.len(), sk.pads.len());
        assert_eq!(l.digits.len(), 5);
        for p in &l.pads {
            assert!(p.center[0] >= l.bounds[0] && p.center[0] <= l.bounds[2], "{}", p.name);
            assert!(p.center[1] >= l.bounds[1] && p.center[1] <= l.bounds[3], "{}", p.name);
        }
        // Seen from the palm, the thumb (radial, +x) is right of the pinkie.
        let tip = |n: &str| l.pads.iter().find(|p| p.name == n).map(|p| p.center);
        assert!(tip("thumb_tip").unwrap()[0] > tip("pinkie_tip").unwrap()[0]);
    }
}
