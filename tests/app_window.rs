//! The real window (eframe + glow + three-d) under Xvfb: the binary opens the
//! sample, writes a PNG of its second frame (the `screenshot` feature) and
//! exits. The picture must show the 3D hand (the 3D view is not just its
//! background) and the four segment colours of the thesis's bar.
//!
//! Needs `xvfb-run` and Mesa (see `.ci/run`); without `xvfb-run` the test says
//! so and passes, unless GRASPLAB_REQUIRE_XVFB is set (CI sets it).

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use grasplab::render::hand3d::{BACKGROUND, OBJECT_COLOR};
use grasplab::ui::palette::{GARBAGE_COLOR, GRASP_COLOR, RELEASE_COLOR, SILENCE_COLOR};

fn have(cmd: &str) -> bool {
    Command::new("sh")
        .arg("-c")
        .arg(format!("command -v {cmd}"))
        .stdout(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

struct Image {
    w: usize,
    h: usize,
    rgba: Vec<u8>,
}

impl Image {
    fn load(path: &Path) -> Image {
        let file = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let mut reader = png::Decoder::new(std::io::BufReader::new(file)).read_info().expect("a PNG");
        let mut buf = vec![0; reader.output_buffer_size().expect("size")];
        let info = reader.next_frame(&mut buf).expect("a frame");
        assert_eq!(info.color_type, png::ColorType::Rgba, "eframe writes RGBA");
        buf.truncate(info.buffer_size());
        Image { w: info.width as usize, h: info.height as usize, rgba: buf }
    }

    fn px(&self, x: usize, y: usize) -> [u8; 3] {
        let i = 4 * (y * self.w + x);
        [self.rgba[i], self.rgba[i + 1], self.rgba[i + 2]]
    }

    fn count(&self, c: egui::Color32) -> usize {
        self.rgba.chunks_exact(4).filter(|p| p[0] == c.r() && p[1] == c.g() && p[2] == c.b()).count()
    }
}

/// Runs the app under Xvfb with `args` (after the binary) until it writes its
/// screenshot `name.png` and exits; `None` when Xvfb is not there (and not required).
fn shoot(name: &str, args: &[&str]) -> Option<Image> {
    if !have("xvfb-run") {
        assert!(std::env::var_os("GRASPLAB_REQUIRE_XVFB").is_none(), "xvfb-run is required here");
        eprintln!("skipped: xvfb-run is not installed (see .ci/run)");
        return None;
    }
    let shot: PathBuf = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("{name}.png"));
    let _ = std::fs::remove_file(&shot);
    // Fresh persisted settings: no last session, so the start opens the sample,
    // and the developer's own settings are neither read nor overwritten.
    let data_home = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("{name}_data"));
    let _ = std::fs::remove_dir_all(&data_home);
    let mut child = Command::new("xvfb-run")
        .args(["-a", "-s", "-screen 0 1280x900x24", env!("CARGO_BIN_EXE_grasplab")])
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env("EFRAME_SCREENSHOT_TO", &shot)
        .env("XDG_DATA_HOME", &data_home)
        .env("LIBGL_ALWAYS_SOFTWARE", "1")
        .stdin(Stdio::null())
        .spawn()
        .expect("xvfb-run starts");
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().expect("wait") {
            break s;
        }
        if start.elapsed() > Duration::from_secs(120) {
            let _ = child.kill();
            panic!("the app did not write its screenshot within 120 s");
        }
        std::thread::sleep(Duration::from_millis(100));
    };
    assert!(status.success(), "the app exited with {status}");
    eprintln!("screenshot: {}", shot.display());
    Some(Image::load(&shot))
}

/// The bounding box of the 3D view's background colour.
fn view_3d(img: &Image) -> (usize, usize, usize, usize) {
    let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0, 0);
    for y in 0..img.h {
        for x in 0..img.w {
            if img.px(x, y) == [BACKGROUND.r(), BACKGROUND.g(), BACKGROUND.b()] {
                (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x), y1.max(y));
            }
        }
    }
    assert!(x1 > x0 + 100 && y1 > y0 + 100, "the 3D view's background is on screen ({x0},{y0})-({x1},{y1})");
    (x0, y0, x1, y1)
}

/// Pixels of the 3D view lit in the grasped object's hue (blue over red and green).
fn object_pixels(img: &Image) -> usize {
    let (x0, y0, x1, y1) = view_3d(img);
    let (r0, g0, b0) = (OBJECT_COLOR.r() as i32, OBJECT_COLOR.g() as i32, OBJECT_COLOR.b() as i32);
    let mut n = 0;
    for y in y0..=y1 {
        for x in x0..=x1 {
            let [r, g, b] = img.px(x, y).map(i32::from);
            // Lit or shaded, the object keeps its hue: b > g > r by its own margins.
            if b > 60 && b - r > (b0 - r0) / 3 && b - g > (b0 - g0) / 3 && g > r {
                n += 1;
            }
        }
    }
    n
}

#[test]
fn the_real_window_at_a_power_grasp_with_help_and_in_a_small_window() {
    let Some(first) = shoot("window_first", &["app", "sessions/sample"]) else { return };
    // The sample's first demonstration holds a power grasp (PoS) at 6.3 s:
    // the grasped object is drawn in the hand.
    let grasp = shoot("window_grasp", &["app", "sessions/sample", "--at", "6.3"]).expect("shot");
    let (rest_obj, grasp_obj) = (object_pixels(&first), object_pixels(&grasp));
    eprintln!("object-coloured pixels: {rest_obj} at rest, {grasp_obj} at the power grasp");
    assert!(grasp_obj > 400 && grasp_obj > 4 * rest_obj, "the object shows in the hand: {rest_obj} -> {grasp_obj}");
    // Help over the first view: a large part of the window changes.
    let help = shoot("window_help", &["app", "sessions/sample", "--show", "help"]).expect("shot");
    assert_eq!((help.w, help.h), (first.w, first.h));
    let changed = help.rgba.chunks_exact(4).zip(first.rgba.chunks_exact(4)).filter(|(a, b)| a != b).count();
    eprintln!("Help changes {changed} of {} pixels", help.w * help.h);
    assert!(changed * 10 > help.w * help.h, "the Help window covers part of the window");
    // 1024 x 700: the window is that size and still shows the hand and every segment colour.
    let small = shoot("window_1024x700", &["app", "sessions/sample", "--size", "1024x700"]).expect("shot");
    assert_eq!((small.w, small.h), (1024, 700));
    view_3d(&small);
    for (name, c) in
        [("silence", SILENCE_COLOR), ("grasp", GRASP_COLOR), ("release", RELEASE_COLOR), ("garbage", GARBAGE_COLOR)]
    {
        let n = small.count(c);
        assert!(n > 100, "at 1024x700 the {name} colour {c:?} appears ({n} pixels)");
    }
}

#[test]
fn the_real_window_shows_the_hand_and_the_four_segment_colours() {
    let Some(img) = shoot("app_window", &[]) else { return };
    assert!(img.w >= 800 && img.h >= 600, "{}x{}", img.w, img.h);
    let (x0, y0, x1, y1) = view_3d(&img);
    let (mut drawn, mut skin) = (0usize, 0usize);
    for y in y0..=y1 {
        for x in x0..=x1 {
            let p = img.px(x, y);
            if p != [BACKGROUND.r(), BACKGROUND.g(), BACKGROUND.b()] {
                drawn += 1;
                // Lit bone colour: warm, r > g > b.
                if p[0] > 90 && p[0] > p[1] && p[1] > p[2] && p[0] - p[2] > 30 {
                    skin += 1;
                }
            }
        }
    }
    let area = (x1 - x0 + 1) * (y1 - y0 + 1);
    eprintln!("3D view ({x0},{y0})-({x1},{y1}): {drawn} of {area} pixels drawn, {skin} bone-coloured");
    assert!(drawn * 100 > area * 3, "the 3D view is more than its background");
    assert!(skin > 500, "the bones are drawn");

    for (name, c) in
        [("silence", SILENCE_COLOR), ("grasp", GRASP_COLOR), ("release", RELEASE_COLOR), ("garbage", GARBAGE_COLOR)]
    {
        let n = img.count(c);
        assert!(n > 100, "{name} colour {c:?} appears ({n} pixels)");
    }
}
