//! The 3D hand, drawn with three-d on egui's own glow context.
//!
//! [`HandFrame`] (pure, tested) turns a posed [`HandGeometry`] from
//! `HandSkeleton::forward_kinematics` into a hand with volume: a capsule per
//! phalanx and metacarpal (a cylinder with a sphere at each joint, thinner
//! towards the tips), a palm slab between the metacarpals, the thumb web, and
//! heat-coloured pads on the surface, so the picture and the simulator agree
//! on where every fingertip is. [`HandScene`] owns the GPU meshes (and a
//! floor and axes under the wrist); [`paint_callback`] renders it inside an
//! egui rectangle through an `egui_glow::CallbackFn`.

use std::sync::{Arc, Mutex};

use egui::Color32;
use three_d::{
    degrees, vec3, AmbientLight, Axes, Camera, ClearState, Context, CpuMaterial, CpuMesh, Cull, DirectionalLight, Gm,
    Indices, InnerSpace, InstancedMesh, Instances, Mat4, Mesh, PhysicalMaterial, Positions, Quat, RenderTarget,
    ScissorBox, Srgba, Vec3, Viewport,
};

use nalgebra::Isometry3;

use crate::sim::hand::HandGeometry;
use crate::sim::objects::Shape;

/// Capsule radii of a finger's segments, millimetres: metacarpal, proximal,
/// middle, distal phalanx (a hand about 19 cm long).
const FINGER_RADII: [f32; 4] = [8.5, 9.0, 8.0, 7.0];
/// The thumb's: metacarpal (TMJ to MPJ), proximal, distal phalanx.
const THUMB_RADII: [f32; 3] = [11.0, 10.0, 8.5];
/// Radius of the capsules from the wrist to each metacarpal's base.
const WRIST_RADIUS: f32 = 10.0;
/// Half the palm slab's thickness.
pub const PALM_HALF_THICKNESS: f32 = 8.0;
/// The colour of the skin.
pub const BONE_COLOR: Color32 = Color32::from_rgb(226, 196, 168);
/// The background of the 3D view (the screenshot test looks for it).
pub const BACKGROUND: Color32 = Color32::from_rgb(22, 26, 34);
/// The floor under the wrist.
const FLOOR_COLOR: Color32 = Color32::from_rgb(58, 64, 78);

/// What to draw for one frame: plain data, built without any GL.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct HandFrame {
    /// Capsule bodies as (from, to, radius) in millimetres.
    pub bones: Vec<([f32; 3], [f32; 3], f32)>,
    /// Capsule ends and joints: centre and radius.
    pub joints: Vec<([f32; 3], f32)>,
    /// The palm's surface: triangles (three corners each), palmar side then dorsal.
    pub palm: Vec<[[f32; 3]; 3]>,
    /// Pads: centre, radius, colour.
    pub pads: Vec<([f32; 3], f32, Color32)>,
    /// The grasped object, when known: its solid and where it sits in the hand frame.
    pub object: Option<(Shape, Isometry3<f64>)>,
}

/// The colour of a grasped object.
pub const OBJECT_COLOR: Color32 = Color32::from_rgb(96, 150, 200);

/// The matrix that takes three-d's unit mesh for `shape` (sphere of radius
/// 1, cylinder from x = 0 to 1 of radius 1, cube from -1 to 1) to the
/// object in the hand frame.
pub fn object_matrix(shape: &Shape, frame: &Isometry3<f64>) -> Mat4 {
    let m = frame.to_homogeneous();
    let iso = Mat4::new(
        m[(0, 0)] as f32,
        m[(1, 0)] as f32,
        m[(2, 0)] as f32,
        0.0,
        m[(0, 1)] as f32,
        m[(1, 1)] as f32,
        m[(2, 1)] as f32,
        0.0,
        m[(0, 2)] as f32,
        m[(1, 2)] as f32,
        m[(2, 2)] as f32,
        0.0,
        m[(0, 3)] as f32,
        m[(1, 3)] as f32,
        m[(2, 3)] as f32,
        1.0,
    );
    let local = match *shape {
        Shape::Sphere { radius } => Mat4::from_scale(radius as f32),
        Shape::Cylinder { radius, half_length } => {
            // The mesh's x (0..1) becomes the object's z (-h..h), its y and z the object's x and y.
            let (r, h) = (radius as f32, half_length as f32);
            Mat4::new(0.0, 0.0, 2.0 * h, 0.0, r, 0.0, 0.0, 0.0, 0.0, r, 0.0, 0.0, 0.0, 0.0, -h, 1.0)
        }
        Shape::Cuboid { half } => Mat4::from_nonuniform_scale(half[0] as f32, half[1] as f32, half[2] as f32),
    };
    iso * local
}

fn sub(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn cross(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

fn dot(a: [f32; 3], b: [f32; 3]) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn offset(a: [f32; 3], n: [f32; 3], t: f32) -> [f32; 3] {
    [a[0] + n[0] * t, a[1] + n[1] * t, a[2] + n[2] * t]
}

/// The triangle's normal (not normalised), from its winding.
pub fn triangle_normal(t: &[[f32; 3]; 3]) -> [f32; 3] {
    cross(sub(t[1], t[0]), sub(t[2], t[0]))
}

impl HandFrame {
    /// The drawing of a posed hand; `pad_colors` follow `geometry.pads`.
    pub fn from_geometry(geometry: &HandGeometry, pad_colors: &[Color32]) -> Self {
        let p = |q: &nalgebra::Point3<f64>| [q.x as f32, q.y as f32, q.z as f32];
        let mut frame = HandFrame::default();
        let wrist = [0.0f32, 0.0, 0.0];
        // Per finger (thumb apart): metacarpal base and MPJ, for the palm.
        let mut rays: Vec<([f32; 3], [f32; 3])> = Vec::new();
        let mut thumb: Vec<[f32; 3]> = Vec::new();
        for digit in &geometry.fingers {
            let joints: Vec<[f32; 3]> = digit.joints.iter().map(p).collect();
            let is_thumb = digit.name == "thumb";
            let radii: &[f32] = if is_thumb { &THUMB_RADII } else { &FINGER_RADII };
            if let Some(&first) = joints.first() {
                frame.bones.push((wrist, first, if is_thumb { THUMB_RADII[0] } else { WRIST_RADIUS }));
                frame.joints.push((first, if is_thumb { THUMB_RADII[0] } else { WRIST_RADIUS }));
            }
            for (k, w) in joints.windows(2).enumerate() {
                let r = radii.get(k).copied().unwrap_or(7.0);
                frame.bones.push((w[0], w[1], r));
                // The far end's cap: the next segment's radius where there is one.
                let cap = radii.get(k + 1).copied().unwrap_or(r).max(r * 0.9);
                frame.joints.push((w[1], cap));
            }
            if is_thumb {
                thumb = joints;
            } else if let (Some(&base), Some(&mpj)) = (joints.first(), joints.get(1)) {
                rays.push((base, mpj));
            }
        }
        frame.joints.push((wrist, WRIST_RADIUS));
        // The knuckle line, a capsule too.
        for w in rays.windows(2) {
            frame.bones.push((w[0].1, w[1].1, FINGER_RADII[0]));
        }
        frame.palm = palm_triangles(wrist, &rays, &thumb);
        for (k, pad) in geometry.pads.iter().enumerate() {
            let color = pad_colors.get(k).copied().unwrap_or(Color32::GRAY);
            // On the skin: lifted off the bone along the pad's normal by about a capsule radius.
            let c = pad.position + pad.normal * 4.0;
            frame.pads.push((p(&c), (pad.radius as f32 * 0.6).max(3.5), color));
        }
        frame
    }

    /// The centre of the hand's bounding box (where the camera looks).
    pub fn center(&self) -> [f32; 3] {
        let mut lo = [f32::MAX; 3];
        let mut hi = [f32::MIN; 3];
        for q in self.joints.iter().map(|j| &j.0) {
            for k in 0..3 {
                lo[k] = lo[k].min(q[k]);
                hi[k] = hi[k].max(q[k]);
            }
        }
        if lo[0] > hi[0] {
            return [0.0, 90.0, 0.0];
        }
        [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0, (lo[2] + hi[2]) / 2.0]
    }

    /// The lowest point of the hand along y (the floor goes under it).
    pub fn lowest_y(&self) -> f32 {
        self.joints.iter().map(|(c, r)| c[1] - r).fold(f32::INFINITY, f32::min).min(0.0)
    }
}

/// The palm slab: the wrist fan and the quads between neighbouring
/// metacarpals, and the thumb web, offset palmar (+normal) and dorsal, each
/// triangle wound to face outwards.
fn palm_triangles(wrist: [f32; 3], rays: &[([f32; 3], [f32; 3])], thumb: &[[f32; 3]]) -> Vec<[[f32; 3]; 3]> {
    let (Some(first), Some(last)) = (rays.first(), rays.last()) else { return Vec::new() };
    let mid = rays[rays.len() / 2].1;
    // The palm's normal: across the knuckles (radial to ulnar) times along the palm, pointing palmar (+z).
    let mut n = cross(sub(mid, wrist), sub(first.1, last.1));
    if n[2] < 0.0 {
        n = [-n[0], -n[1], -n[2]];
    }
    let len = dot(n, n).sqrt();
    if len < 1e-6 {
        return Vec::new();
    }
    let n = [n[0] / len, n[1] / len, n[2] / len];
    let mut flat: Vec<[[f32; 3]; 3]> = Vec::new();
    for w in rays.windows(2) {
        let ((b0, m0), (b1, m1)) = (w[0], w[1]);
        flat.push([wrist, b0, b1]);
        flat.push([b0, m0, m1]);
        flat.push([b0, m1, b1]);
    }
    if let (Some(&tmj), Some(&tmp)) = (thumb.first(), thumb.get(1)) {
        // The thenar eminence and the web to the index.
        flat.push([wrist, tmj, first.0]);
        flat.push([tmj, tmp, first.0]);
        flat.push([tmp, first.1, first.0]);
    }
    let mut out = Vec::with_capacity(flat.len() * 2);
    for side in [1.0f32, -1.0] {
        for t in &flat {
            let mut tri = t.map(|c| offset(c, n, side * PALM_HALF_THICKNESS));
            if dot(triangle_normal(&tri), n) * side < 0.0 {
                tri.swap(1, 2);
            }
            out.push(tri);
        }
    }
    out
}

/// An orbiting camera: angles in radians, distance in millimetres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrbitCamera {
    /// Rotation about the hand's long (y) axis; 0 looks at the palm.
    pub yaw: f32,
    /// Elevation above the palm plane.
    pub pitch: f32,
    /// Distance from the target.
    pub distance: f32,
}

impl Default for OrbitCamera {
    fn default() -> Self {
        // The palm side, a little from the radial side and above: the pads
        // and the grasp face the viewer (an oblique view tangles a power grasp).
        Self { yaw: 0.2, pitch: 0.2, distance: 440.0 }
    }
}

/// How much one point of wheel scrolling zooms (the factor is e^(points x this)).
pub const WHEEL_ZOOM_PER_POINT: f32 = 0.0012;

impl OrbitCamera {
    /// Turned by a mouse drag of `dx, dy` points.
    pub fn dragged(&self, dx: f32, dy: f32) -> Self {
        let limit = std::f32::consts::FRAC_PI_2 - 0.05;
        Self {
            yaw: self.yaw - dx * 0.01,
            pitch: (self.pitch + dy * 0.01).clamp(-limit, limit),
            distance: self.distance,
        }
    }

    /// Zoomed by `factor` (> 1 comes closer).
    pub fn zoomed(&self, factor: f32) -> Self {
        let f = if factor.is_finite() && factor > 0.0 { factor } else { 1.0 };
        Self { distance: (self.distance / f).clamp(120.0, 2000.0), ..*self }
    }

    /// The eye position around `target`.
    pub fn eye(&self, target: [f32; 3]) -> [f32; 3] {
        let (cp, sp) = (self.pitch.cos(), self.pitch.sin());
        [
            target[0] + self.distance * cp * self.yaw.sin(),
            target[1] + self.distance * sp,
            target[2] + self.distance * cp * self.yaw.cos(),
        ]
    }
}

fn srgba(c: Color32) -> Srgba {
    Srgba::new(c.r(), c.g(), c.b(), 255)
}

fn v(a: [f32; 3]) -> Vec3 {
    vec3(a[0], a[1], a[2])
}

/// A unit cylinder along +x (three-d's) placed from `a` to `b` with radius `r`.
fn cylinder_between(a: [f32; 3], b: [f32; 3], r: f32) -> Mat4 {
    let (a, b) = (v(a), v(b));
    let d = b - a;
    let len = d.magnitude().max(1e-3);
    let rot = Quat::from_arc(vec3(1.0, 0.0, 0.0), d / len, Some(vec3(0.0, 0.0, 1.0)));
    Mat4::from_translation(a) * Mat4::from(rot) * Mat4::from_nonuniform_scale(len, r, r)
}

fn sphere_at(c: [f32; 3], r: f32) -> Mat4 {
    Mat4::from_translation(v(c)) * Mat4::from_scale(r)
}

/// The GPU side of the hand: instanced capsules, joints and pads, the palm
/// mesh (made again each frame from the pose), a floor and axes.
pub struct HandScene {
    context: Context,
    bones: Gm<InstancedMesh, PhysicalMaterial>,
    joints: Gm<InstancedMesh, PhysicalMaterial>,
    pads: Gm<InstancedMesh, PhysicalMaterial>,
    palm: Gm<Mesh, PhysicalMaterial>,
    floor: Gm<Mesh, PhysicalMaterial>,
    axes: Axes,
    /// The grasped object's meshes: sphere, cylinder, cube.
    solids: [Gm<Mesh, PhysicalMaterial>; 3],
}

fn palm_mesh(triangles: &[[[f32; 3]; 3]]) -> CpuMesh {
    let positions: Vec<Vec3> = triangles.iter().flat_map(|t| t.iter().map(|&c| v(c))).collect();
    let indices: Vec<u32> = (0..positions.len() as u32).collect();
    let mut mesh =
        CpuMesh { positions: Positions::F32(positions), indices: Indices::U32(indices), ..Default::default() };
    mesh.compute_normals();
    mesh
}

impl HandScene {
    /// Creates the meshes on egui's glow context.
    pub fn new(gl: Arc<three_d::context::Context>) -> anyhow::Result<Self> {
        let context = Context::from_gl_context(gl).map_err(|e| anyhow::anyhow!("three-d on egui's GL context: {e}"))?;
        let material = |albedo: Srgba| {
            let mut m = PhysicalMaterial::new_opaque(
                &context,
                &CpuMaterial { albedo, roughness: 0.75, metallic: 0.0, ..Default::default() },
            );
            // The palm's two faces are wound outwards; draw both sides anyway.
            m.render_states.cull = Cull::None;
            m
        };
        let empty = Instances { transformations: vec![Mat4::from_scale(0.0)], ..Default::default() };
        let bones = Gm::new(InstancedMesh::new(&context, &empty, &CpuMesh::cylinder(24)), material(Srgba::WHITE));
        let joints = Gm::new(InstancedMesh::new(&context, &empty, &CpuMesh::sphere(16)), material(Srgba::WHITE));
        let pads = Gm::new(InstancedMesh::new(&context, &empty, &CpuMesh::sphere(14)), material(Srgba::WHITE));
        let nothing = [[[0.0f32; 3]; 3]];
        let palm = Gm::new(Mesh::new(&context, &palm_mesh(&nothing)), material(srgba(BONE_COLOR)));
        let floor = Gm::new(Mesh::new(&context, &CpuMesh::square()), material(srgba(FLOOR_COLOR)));
        let axes = Axes::new(&context, 1.5, 40.0);
        let solid = |mesh: CpuMesh| Gm::new(Mesh::new(&context, &mesh), material(srgba(OBJECT_COLOR)));
        let solids = [solid(CpuMesh::sphere(24)), solid(CpuMesh::cylinder(32)), solid(CpuMesh::cube())];
        Ok(Self { context, bones, joints, pads, palm, floor, axes, solids })
    }

    /// Renders `frame` into egui's viewport and clip rectangle (both in pixels, y up).
    pub fn render(&mut self, viewport: Viewport, scissor: ScissorBox, frame: &HandFrame, camera: &OrbitCamera) {
        let bone_color = srgba(BONE_COLOR);
        let set = |mesh: &mut Gm<InstancedMesh, PhysicalMaterial>, tf: Vec<Mat4>, colors: Vec<Srgba>| {
            if !tf.is_empty() {
                mesh.geometry.set_instances(&Instances {
                    transformations: tf,
                    colors: Some(colors),
                    ..Default::default()
                });
            }
        };
        set(
            &mut self.bones,
            frame.bones.iter().map(|&(a, b, r)| cylinder_between(a, b, r)).collect(),
            vec![bone_color; frame.bones.len()],
        );
        set(
            &mut self.joints,
            frame.joints.iter().map(|&(c, r)| sphere_at(c, r)).collect(),
            vec![bone_color; frame.joints.len()],
        );
        set(
            &mut self.pads,
            frame.pads.iter().map(|&(c, r, _)| sphere_at(c, r)).collect(),
            frame.pads.iter().map(|&(_, _, col)| srgba(col)).collect(),
        );
        if !frame.palm.is_empty() {
            self.palm.geometry = Mesh::new(&self.context, &palm_mesh(&frame.palm));
        }
        // The floor: a square of 40 cm in the x-z plane, under the lowest point.
        let floor_y = frame.lowest_y() - 15.0;
        self.floor.set_transformation(
            Mat4::from_translation(vec3(0.0, floor_y, 0.0))
                * Mat4::from_angle_x(degrees(-90.0))
                * Mat4::from_scale(200.0),
        );
        self.axes.set_transformation(Mat4::from_translation(vec3(0.0, floor_y + 1.0, 0.0)));

        let target = frame.center();
        let eye = camera.eye(target);
        let cam =
            Camera::new_perspective(viewport, v(eye), v(target), vec3(0.0, 1.0, 0.0), degrees(35.0), 10.0, 5000.0);
        let ambient = AmbientLight::new(&self.context, 0.45, Srgba::WHITE);
        let key_dir = v(target) - v(eye);
        let key = DirectionalLight::new(
            &self.context,
            2.2,
            Srgba::WHITE,
            key_dir + vec3(0.0, -0.3 * key_dir.magnitude(), 0.0),
        );
        let fill = DirectionalLight::new(&self.context, 0.6, Srgba::WHITE, vec3(0.3, 0.5, 1.0));
        let target_rt = RenderTarget::screen(&self.context, viewport.width, viewport.height);
        // Depth only: clearing colour here would wipe what egui already painted.
        let mut objects: Vec<&dyn three_d::Object> =
            vec![&self.bones, &self.joints, &self.pads, &self.palm, &self.floor, &self.axes];
        if let Some((shape, frame_iso)) = &frame.object {
            let k = match shape {
                Shape::Sphere { .. } => 0,
                Shape::Cylinder { .. } => 1,
                Shape::Cuboid { .. } => 2,
            };
            self.solids[k].set_transformation(object_matrix(shape, frame_iso));
            objects.push(&self.solids[k]);
        }
        target_rt.clear_partially(scissor, ClearState::depth(1.0)).render_partially(
            scissor,
            &cam,
            objects,
            &[&ambient, &key, &fill],
        );
    }
}

/// The egui paint callback that draws `frame` with `scene` inside `rect`.
pub fn paint_callback(
    rect: egui::Rect,
    scene: Arc<Mutex<HandScene>>,
    frame: HandFrame,
    camera: OrbitCamera,
) -> egui::PaintCallback {
    let callback = egui_glow::CallbackFn::new(move |info, _painter| {
        let vp = info.viewport_in_pixels();
        let clip = info.clip_rect_in_pixels();
        let viewport = Viewport {
            x: vp.left_px,
            y: vp.from_bottom_px,
            width: vp.width_px.max(1) as u32,
            height: vp.height_px.max(1) as u32,
        };
        // Scissor to viewport ∩ clip, so nothing outside this panel is touched.
        let x0 = vp.left_px.max(clip.left_px);
        let y0 = vp.from_bottom_px.max(clip.from_bottom_px);
        let x1 = (vp.left_px + vp.width_px).min(clip.left_px + clip.width_px);
        let y1 = (vp.from_bottom_px + vp.height_px).min(clip.from_bottom_px + clip.height_px);
        if x1 <= x0 || y1 <= y0 {
            return;
        }
        let scissor = ScissorBox { x: x0, y: y0, width: (x1 - x0) as u32, height: (y1 - y0) as u32 };
        // A poisoned lock means an earlier frame panicked mid-draw; the meshes are still usable.
        let mut scene = scene.lock().unwrap_or_else(|p| p.into_inner());
        scene.render(viewport, scissor, &frame, &camera);
    });
    egui::PaintCallback { rect, callback: Arc::new(callback) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::hand::{HandPose, HandSkeleton};

    #[test]
    fn the_frame_draws_every_digit_and_pad_where_the_kinematics_put_them() {
        let sk = HandSkeleton::load_default();
        let g = sk.forward_kinematics(&HandPose::flat());
        let colors = vec![Color32::RED; g.pads.len()];
        let f = HandFrame::from_geometry(&g, &colors);
        assert_eq!(f.pads.len(), sk.pads.len());
        // Every digit: wrist-to-first capsule plus one per joint pair; 3 knuckle links.
        let expected: usize = g.fingers.iter().map(|d| d.joints.len()).sum::<usize>() + 3;
        assert_eq!(f.bones.len(), expected);
        // The index tip pad sits within a few millimetres of the index fingertip.
        let tip = g.finger("index").and_then(|d| d.joints.last()).unwrap();
        let k = g.pads.iter().position(|p| p.name == "index_tip").unwrap();
        let c = f.pads[k].0;
        let d = ((c[0] as f64 - tip.x).powi(2) + (c[1] as f64 - tip.y).powi(2) + (c[2] as f64 - tip.z).powi(2)).sqrt();
        assert!(d < 20.0, "index pad {d} mm from the tip");
        let c = f.center();
        assert!(c[1] > 40.0 && c[1] < 150.0, "{c:?}");
    }

    #[test]
    fn the_hand_has_volume_fingers_taper_and_the_palm_is_a_slab() {
        let sk = HandSkeleton::load_default();
        let g = sk.forward_kinematics(&HandPose::flat());
        let f = HandFrame::from_geometry(&g, &[]);
        // Capsules: every body has a radius of several millimetres, thinner towards the tip.
        assert!(f.bones.iter().all(|b| b.2 >= 6.5), "{:?}", f.bones);
        let index: Vec<f32> = f.bones.iter().skip(5).take(4).map(|b| b.2).collect();
        assert!(index.windows(2).skip(1).all(|w| w[1] < w[0]), "the index tapers: {index:?}");
        // Every capsule's two ends have a sphere.
        for (a, b, _) in &f.bones {
            for end in [a, b] {
                assert!(f.joints.iter().any(|(c, _)| c == end), "a capsule end without a cap: {end:?}");
            }
        }
        // The palm: triangles on both faces (9 between the four metacarpals,
        // 3 of the thumb's web, each side); between the metacarpals the
        // palmar ones face +z (palmar), the dorsal ones -z.
        assert_eq!(f.palm.len(), 2 * 12, "{} triangles", f.palm.len());
        let half = f.palm.len() / 2;
        assert!(f.palm[..9].iter().all(|t| triangle_normal(t)[2] > 0.0), "{:?}", &f.palm[..9]);
        assert!(f.palm[half..half + 9].iter().all(|t| triangle_normal(t)[2] < 0.0));
        let z = |t: &[[f32; 3]; 3]| t.iter().map(|c| c[2]).sum::<f32>() / 3.0;
        assert!(z(&f.palm[0]) - z(&f.palm[half]) > PALM_HALF_THICKNESS, "the slab has thickness");
        // The floor goes under everything.
        assert!(f.lowest_y() < 0.0);
    }

    #[test]
    fn object_matrices_put_the_unit_meshes_where_the_solids_are() {
        let frame = Isometry3::translation(10.0, 60.0, 20.0);
        let p = |m: Mat4, q: [f32; 3]| {
            let r = m * three_d::vec4(q[0], q[1], q[2], 1.0);
            [r.x, r.y, r.z]
        };
        // A cylinder along its z: the mesh's x = 0 and 1 go to z = -h and +h, radius r across.
        let cyl = object_matrix(&Shape::Cylinder { radius: 15.0, half_length: 60.0 }, &frame);
        assert_eq!(p(cyl, [0.0, 0.0, 0.0]), [10.0, 60.0, -40.0]);
        assert_eq!(p(cyl, [1.0, 1.0, 0.0]), [25.0, 60.0, 80.0]);
        let cube = object_matrix(&Shape::Cuboid { half: [40.0, 25.0, 5.0] }, &frame);
        assert_eq!(p(cube, [1.0, -1.0, 1.0]), [50.0, 35.0, 25.0]);
        let ball = object_matrix(&Shape::Sphere { radius: 30.0 }, &frame);
        assert_eq!(p(ball, [0.0, 1.0, 0.0]), [10.0, 90.0, 20.0]);
    }

    #[test]
    fn the_default_camera_looks_at_the_palm_and_the_wheel_zooms_gently() {
        // +z is palmar: the eye is on the palm side, not far round.
        let cam = OrbitCamera::default();
        let e = cam.eye([0.0, 0.0, 0.0]);
        assert!(e[2] > 0.9 * cam.distance, "{e:?}");
        // A typical wheel notch (50 points) zooms by under 10 %.
        let notch = (50.0 * WHEEL_ZOOM_PER_POINT).exp();
        assert!(notch > 1.0 && notch < 1.1, "{notch}");
    }

    #[test]
    fn orbit_camera_keeps_its_distance_and_clamps_pitch() {
        let cam = OrbitCamera::default();
        let e = cam.eye([0.0, 0.0, 0.0]);
        let d = (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).sqrt();
        assert!((d - cam.distance).abs() < 1e-2);
        assert!(cam.dragged(0.0, 1e6).pitch < std::f32::consts::FRAC_PI_2);
        assert_eq!(cam.zoomed(1e9).distance, 120.0);
        assert_eq!(cam.zoomed(f32::NAN), cam);
    }
}
