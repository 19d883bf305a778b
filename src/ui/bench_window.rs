//! `grasplab bench app --window`: the same scrub of the one-hour
//! demonstration as the headless benchmark (`cli::bench_app`), in the real
//! window (eframe, glow, the 3D hand drawn by three-d), under a desktop or
//! Xvfb. Two figures per zoom level: the UI work of a frame (the app's
//! `ui`, which also prepares the hand's scene) and the interval between
//! frames (that work plus tessellation, painting and the 3D hand on the GPU,
//! with vsync off so the interval is the work and not the display's rate).

use std::sync::{Arc, Mutex};
use std::time::Instant;

use anyhow::{anyhow, Context as _, Result};

use crate::app::time::{TimeAxis, TimeView};
use crate::app::{LoadedSession, TimeCommand};
use crate::ui::GraspApp;

/// The zoom levels scrubbed: the whole hour, 10 min, 1 min, 10 s, 1 s.
pub const ZOOM_SPANS: [f64; 5] = [3600.0, 600.0, 60.0, 10.0, 1.0];

/// Median, 95th percentile and maximum (zeros for none).
pub fn percentiles(v: &[f64]) -> [f64; 3] {
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => [0.0; 3],
        n => [v[n / 2], v[((n as f64 * 0.95).ceil() as usize).clamp(1, n) - 1], v[n - 1]],
    }
}

/// One zoom level's figures in the real window.
#[derive(Debug, Clone, serde::Serialize)]
pub struct WindowZoom {
    /// The visible span in seconds.
    pub span_s: f64,
    /// Frames measured.
    pub frames: usize,
    /// UI work per frame, ms: median, 95th percentile, maximum.
    pub ui_ms: [f64; 3],
    /// Interval between frames, ms: median, 95th percentile, maximum.
    pub interval_ms: [f64; 3],
}

/// What the real-window benchmark measured.
#[derive(Debug, Clone, serde::Serialize)]
pub struct WindowReport {
    /// Window size in points.
    pub window: [f32; 2],
    /// Frames of the demonstration.
    pub demo_frames: usize,
    /// Opening it in the running app to the end of its first frame, ms.
    pub open_ms: f64,
    /// Per zoom level.
    pub zooms: Vec<WindowZoom>,
}

/// The scrub: per zoom level, `n` views panning over the hour.
struct Plan {
    axis: TimeAxis,
    n: usize,
}

struct WindowBench {
    app: GraspApp,
    loaded: Option<LoadedSession>,
    plan: Option<Plan>,
    step: usize,
    last: Option<Instant>,
    open_ms: f64,
    ui: Vec<Vec<f64>>,
    intervals: Vec<Vec<f64>>,
    out: Arc<Mutex<Option<WindowReport>>>,
    size: [f32; 2],
    frames: usize,
    done: bool,
}

impl eframe::App for WindowBench {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        if let Some(loaded) = self.loaded.take() {
            // Opening: the session into the running app, then its first frame.
            let t = Instant::now();
            let demo = &loaded.session.demonstrations[0];
            let axis = TimeAxis::new(&demo.timestamps, loaded.session.profile.frame_rate_hz.recip());
            self.app.open_loaded(loaded);
            self.app.frame_ui(ui);
            self.open_ms = t.elapsed().as_secs_f64() * 1e3;
            self.plan = Some(Plan { axis, n: self.frames });
            self.ui = vec![Vec::new(); ZOOM_SPANS.len()];
            self.intervals = vec![Vec::new(); ZOOM_SPANS.len()];
            ctx.request_repaint();
            return;
        }
        let Some(plan) = &self.plan else {
            self.app.frame_ui(ui);
            return;
        };
        let n = plan.n;
        let level = self.step / n;
        if level >= ZOOM_SPANS.len() {
            if !self.done {
                self.done = true;
                *self.out.lock().unwrap_or_else(|e| e.into_inner()) = Some(self.report(plan));
                ctx.send_viewport_cmd(egui::ViewportCommand::Close);
            }
            self.app.frame_ui(ui);
            return;
        }
        let i = self.step % n;
        let duration = plan.axis.duration();
        let span = ZOOM_SPANS[level].min(duration);
        let frac = i as f64 / (n - 1) as f64;
        let view = TimeView { start: (duration - span) * frac, span };
        self.app.apply(TimeCommand::SetView(view));
        self.app.apply(TimeCommand::Seek(view.start + span * frac));
        let now = Instant::now();
        // The first frame of a level follows the previous level's last: its
        // interval belongs to neither.
        if let (Some(last), true) = (self.last, i > 0) {
            self.intervals[level].push((now - last).as_secs_f64() * 1e3);
        }
        self.app.frame_ui(ui);
        self.ui[level].push(now.elapsed().as_secs_f64() * 1e3);
        self.last = Some(now);
        self.step += 1;
        ctx.request_repaint();
    }
}

impl WindowBench {
    fn report(&self, plan: &Plan) -> WindowReport {
        let duration = plan.axis.duration();
        WindowReport {
            window: self.size,
            demo_frames: plan.axis.len(),
            open_ms: self.open_ms,
            zooms: ZOOM_SPANS
                .iter()
                .enumerate()
                .map(|(k, &span)| WindowZoom {
                    span_s: span.min(duration),
                    frames: self.ui[k].len(),
                    ui_ms: percentiles(&self.ui[k]),
                    interval_ms: percentiles(&self.intervals[k]),
                })
                .collect(),
        }
    }
}

/// Scrubs the first demonstration of `session` in a real window of `size`
/// points, `frames` frames per zoom level, and returns what it measured.
pub fn measure(session: crate::data::Session, size: [f32; 2], frames: usize) -> Result<WindowReport> {
    if session.demonstrations.is_empty() {
        return Err(anyhow!("the session has no demonstration to scrub"));
    }
    let loaded = LoadedSession::from_session(std::path::PathBuf::from("<in memory>"), session);
    let out: Arc<Mutex<Option<WindowReport>>> = Arc::new(Mutex::new(None));
    let mut options = crate::ui::native_options(size);
    options.glow_options.vsync = false;
    let result = Arc::clone(&out);
    let frames = frames.max(2);
    eframe::run_native(
        "grasplab bench",
        options,
        Box::new(move |cc| {
            let mut app = GraspApp::new(cc, None);
            let profile = loaded.session.profile.clone();
            let plotted = ["index_mpj", "thumb_mpj", "tac_index_tip", "tac_thumb_tip"];
            app.channels_mut().set_chosen(plotted.iter().filter_map(|n| profile.index_of(n)).collect());
            Ok(Box::new(WindowBench {
                app,
                loaded: Some(loaded),
                plan: None,
                step: 0,
                last: None,
                open_ms: 0.0,
                ui: Vec::new(),
                intervals: Vec::new(),
                out: result,
                size,
                frames,
                done: false,
            }))
        }),
    )
    .map_err(|e| anyhow!("the benchmark window: {e} (is there a display? try xvfb-run)"))?;
    let report = out.lock().unwrap_or_else(|e| e.into_inner()).take();
    report.context("the window closed before the scrub ended")
}

/// The report as text.
pub fn render(r: &WindowReport) -> String {
    let mut s = format!(
        "real window {:.0}x{:.0}, {} frames: opened in {:.0} ms to its first frame\n\
         span        frames  UI work median/p95/max ms      frame interval median/p95/max ms\n",
        r.window[0], r.window[1], r.demo_frames, r.open_ms
    );
    for z in &r.zooms {
        s.push_str(&format!(
            "{:>8.0} s  {:>6}  {:>6.2} {:>6.2} {:>6.2}            {:>6.2} {:>6.2} {:>6.2}\n",
            z.span_s,
            z.frames,
            z.ui_ms[0],
            z.ui_ms[1],
            z.ui_ms[2],
            z.interval_ms[0],
            z.interval_ms[1],
            z.interval_ms[2]
        ));
    }
    s
}
