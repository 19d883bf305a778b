//! `grasplab bench app`: the desktop app on a one-hour demonstration (issue 4,
//! item 12): how long it takes to open, and how much UI work each frame costs
//! while scrubbing at several zoom levels.
//!
//! The demonstration is simulated in memory: the simulator's demonstrations of
//! 14 grasps each, played back to back until the hour is full (360,000 frames
//! at 100 Hz), with the simulator's ground truth as the reference and a
//! perturbed copy of it as the hypothesis (boundaries moved, some grasps
//! substituted, some inserted), so the timeline has thousands of segments per
//! tier and the scoring has errors to locate.
//!
//! The app runs headless ([`Headless`]): the real UI code on synthetic input,
//! no window and no GPU (so no 3D hand, as under kittest). "UI work" is one
//! [`Headless::frame`], the code the window runs per frame, including the
//! commands applied at its end; tessellation into triangles is timed
//! separately and printed beside it. Painting on the GPU is not included.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{bail, Context as _, Result};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::app::time::{TimeAxis, TimeView};
use crate::app::{LoadedSession, TimeCommand};
use crate::data::{Demonstration, Hypothesis, RawFrames, Session, Split};
use crate::model::Segment;
use crate::sim::corpus::{simulate_corpus, CorpusConfig};
use crate::sim::postures::GRASPS;
use crate::ui::bench_window::percentiles;
use crate::ui::headless::{Headless, TimelineProbe};

/// Settings of `grasplab bench app`.
#[derive(Debug, Clone, clap::Args)]
pub struct BenchAppArgs {
    /// Length of the simulated demonstration in seconds (at 100 Hz).
    #[arg(long, default_value_t = 3600.0)]
    pub seconds: f64,
    /// Frames drawn per zoom level while scrubbing; medians and p95 are over them.
    #[arg(long, default_value_t = 120)]
    pub frames: usize,
    /// Window width in points.
    #[arg(long, default_value_t = 1280.0)]
    pub width: f32,
    /// Window height in points.
    #[arg(long, default_value_t = 860.0)]
    pub height: f32,
    /// Seed of the simulated demonstration.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
    /// Scrub while a training run of the simulated thesis corpus (224
    /// demonstrations, the thesis system) runs in the background, as the
    /// training window runs it (issue 6: the app stays responsive meanwhile).
    #[arg(long)]
    pub with_training: bool,
    /// Scrub while the Record window records a live LSL stream: an outlet in
    /// this process replays the demonstration at its recorded pace, and the
    /// window's recorder (with online recognition when the session has a
    /// model set) takes it in (issue 15: the app stays under 16 ms per frame
    /// while recording). Needs liblsl.
    #[arg(long)]
    pub with_recording: bool,
    /// Open this session folder instead of simulating one demonstration: the
    /// open time is then reading it (every demonstration's frames) and
    /// scoring it, to the first frame drawn; the scrub is over its first
    /// demonstration.
    #[arg(long, value_name = "DIR")]
    pub session: Option<PathBuf>,
    /// Scrub in the real window (eframe, glow, the 3D hand) instead of
    /// headless: needs a display (a desktop, or `xvfb-run`); prints the UI
    /// work and the interval between frames per zoom level.
    #[arg(long)]
    pub window: bool,
}

pub use crate::ui::bench_window::ZOOM_SPANS;

/// The figures of one zoom level.
#[derive(Debug, Clone, Serialize)]
pub struct ZoomFigures {
    /// The visible span in seconds.
    pub span_s: f64,
    /// Frames measured.
    pub frames: usize,
    /// UI work per frame (`run_ui` over the app), wall-clock milliseconds:
    /// median, 95th percentile, maximum.
    pub ui_ms: [f64; 3],
    /// The same in CPU time of the thread (blind to preemption by other
    /// processes; zeros where the platform has no thread clock).
    pub ui_cpu_ms: [f64; 3],
    /// Tessellation of that frame's shapes, milliseconds: median, 95th percentile, maximum.
    pub tessellate_ms: [f64; 3],
    /// Shapes the whole app emitted per frame: median and maximum.
    pub app_shapes: [usize; 2],
    /// Triangle vertices after tessellation: median.
    pub vertices_median: usize,
    /// Shapes the timeline alone emits for the same view, window-wide: maximum over the frames.
    pub timeline_shapes_max: usize,
    /// Points of the longest series plotted (one per pixel column at most): maximum over the frames.
    pub plot_points_max: usize,
    /// The pixel columns of the plots.
    pub plot_columns: usize,
    /// Frames that overlapped a machine stall ([`super::stall_watch`]): the
    /// machine, not the app, took their time.
    pub stalled_frames: usize,
    /// UI work per frame over the frames outside machine stalls, wall-clock
    /// milliseconds: median, 95th percentile, maximum.
    pub ui_ms_outside_stalls: [f64; 3],
}

/// What `grasplab bench app` prints.
#[derive(Debug, Clone, Serialize)]
pub struct BenchAppReport {
    /// Demonstrations in the session opened.
    pub session: usize,
    /// Frames of the demonstration.
    pub demo_frames: usize,
    /// Reference segments.
    pub reference_segments: usize,
    /// Hypothesis segments.
    pub hypothesis_segments: usize,
    /// Window size in points (1 pixel per point).
    pub window: [f32; 2],
    /// Channels plotted under the timeline.
    pub plotted_channels: Vec<String>,
    /// `LoadedSession::from_session` (scoring, calibrations), milliseconds.
    pub load_ms: f64,
    /// Selecting the demonstration (`GraspApp::open_loaded`), milliseconds.
    pub select_ms: f64,
    /// The first UI frame showing it (channel envelopes built here), milliseconds.
    pub first_frame_ms: f64,
    /// The sum: from the session in memory to its first frame, milliseconds.
    pub open_ms: f64,
    /// Per zoom level.
    pub zooms: Vec<ZoomFigures>,
    /// Worker threads available (the machine's load is not measured: say it).
    pub threads: usize,
    /// With `--with-training`: what trained in the background, and whether it
    /// was still running when the last frame was measured.
    pub background_training: Option<String>,
    /// With `--with-recording`: what the Record window recorded meanwhile.
    #[serde(default)]
    pub background_recording: Option<String>,
    /// Machine stalls seen while scrubbing (a sleeping thread woken over
    /// 10 ms late), and the longest in milliseconds.
    pub stalls: (usize, f64),
}

/// Runs the benchmark and prints it.
pub fn run(args: &BenchAppArgs) -> Result<()> {
    if args.window {
        let session = match &args.session {
            Some(dir) => crate::data::Session::load(dir)?,
            None => long_session(args.seconds, args.seed)?,
        };
        let size = [args.width.max(200.0), args.height.max(200.0)];
        let report = crate::ui::bench_window::measure(session, size, args.frames)?;
        if args.json {
            println!("{}", serde_json::to_string_pretty(&report)?);
        } else {
            print!("{}", crate::ui::bench_window::render(&report));
        }
        return Ok(());
    }
    let report = measure(args)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print!("{}", render(&report));
    }
    Ok(())
}

/// Simulates a session holding one demonstration of `seconds` at 100 Hz (see
/// the module documentation), reference and hypothesis included.
pub fn long_session(seconds: f64, seed: u64) -> Result<Session> {
    let target = (seconds.max(1.0) * 100.0).round() as usize;
    // A demonstration of 14 grasps lasts about a minute; simulate a few more
    // than needed so that the hour is always full.
    let demos = target / 5_000 + 2;
    let config = CorpusConfig {
        users: 1,
        demos_per_user: demos,
        grasps_per_demo: GRASPS.len(),
        train_per_user: demos,
        loose_user: None,
        careful_user: None,
        ..CorpusConfig::thesis(seed)
    };
    let corpus = simulate_corpus(&config).context("simulating the long demonstration")?;
    let period = config.frame_period;
    let channels = corpus.profile.channel_count();
    let mut timestamps: Vec<f64> = Vec::with_capacity(target);
    let mut data: Vec<f64> = Vec::with_capacity(target * channels);
    let mut truth: Vec<Segment> = Vec::new();
    let mut user = String::new();
    for d in &corpus.demonstrations {
        if timestamps.len() >= target {
            break;
        }
        let (offset_frames, offset_t) = (timestamps.len(), timestamps.last().map_or(0.0, |t| t + period));
        user.clone_from(&d.user);
        let take = d.frame_count().min(target - offset_frames);
        timestamps.extend(d.timestamps[..take].iter().map(|t| t + offset_t));
        data.extend_from_slice(&d.raw.data[..take * channels]);
        for s in d.truth.iter().flatten().filter(|s| s.start < take) {
            let mut s = s.clone();
            s.start += offset_frames;
            s.end = (s.end + offset_frames).min(offset_frames + take - 1);
            // Runs of one label across a demonstration boundary join.
            match truth.last_mut() {
                Some(last) if last.label == s.label && last.end + 1 == s.start => last.end = s.end,
                _ => truth.push(s),
            }
        }
    }
    anyhow::ensure!(timestamps.len() == target, "the simulator gave {} frames, not {target}", timestamps.len());
    let raw = RawFrames::new(channels, data).context("raw frames of the long demonstration")?;
    let transcription = truth
        .iter()
        .filter(|s| s.label == "RLS" || GRASPS.contains(&s.label.as_str()))
        .map(|s| s.label.clone())
        .collect();
    let hypothesis = perturbed(&truth, target, seed);
    let id = format!("hour_{:.0}s", seconds);
    let demo = Demonstration {
        id: id.clone(),
        user,
        timestamps,
        raw,
        profile: corpus.profile.name.clone(),
        transcription,
        reference: Some(truth.clone()),
        truth: Some(truth),
        hypothesis: Some(Hypothesis { model_set: "simulated-errors".into(), segments: hypothesis }),
    };
    let mut session = corpus.to_session("one-hour benchmark");
    session.demonstrations = vec![demo];
    session.split = Split { train: Vec::new(), test: vec![id] };
    session.label_sets.clear();
    Ok(session)
}

/// A recogniser's plausible output: every boundary moved by up to ±6 frames,
/// 5 % of the grasps substituted, and a short grasp inserted into 4 % of the
/// GARBAGE segments longer than 60 frames.
fn perturbed(truth: &[Segment], frames: usize, seed: u64) -> Vec<Segment> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5EED_0F_E7707);
    let mut out: Vec<Segment> = Vec::with_capacity(truth.len() + truth.len() / 20);
    for s in truth {
        let mut label = s.label.clone();
        if GRASPS.contains(&label.as_str()) && rng.random_bool(0.05) {
            label = GRASPS[rng.random_range(0..GRASPS.len())].to_string();
        }
        if label == "GARBAGE" && s.end - s.start > 60 && rng.random_bool(0.04) {
            let mid = s.start + (s.end - s.start) / 2;
            let g = GRASPS[rng.random_range(0..GRASPS.len())];
            out.push(Segment::new("GARBAGE", s.start, mid - 11));
            out.push(Segment::new(g, mid - 10, mid + 10));
            out.push(Segment::new("GARBAGE", mid + 11, s.end));
            continue;
        }
        out.push(Segment::new(label, s.start, s.end));
    }
    // Move each boundary, keeping every segment at least one frame long.
    for k in 1..out.len() {
        let shift: i64 = rng.random_range(-6..=6);
        let lo = out[k - 1].start as i64 + 1;
        let hi = out[k].end as i64;
        let b = (out[k].start as i64 + shift).clamp(lo, hi) as usize;
        out[k - 1].end = b - 1;
        out[k].start = b;
    }
    if let Some(last) = out.last_mut() {
        last.end = frames - 1;
    }
    out
}

fn ms(since: Instant) -> f64 {
    since.elapsed().as_secs_f64() * 1e3
}

/// The CPU time this thread has used, in milliseconds: on a machine shared with
/// other work the wall clock of a 1 ms frame includes whole time slices given
/// to other processes; this does not.
#[cfg(unix)]
fn thread_cpu_ms() -> Option<f64> {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: clock_gettime only writes the timespec we pass, which lives on this stack frame.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    (rc == 0).then(|| ts.tv_sec as f64 * 1e3 + ts.tv_nsec as f64 / 1e6)
}

#[cfg(not(unix))]
fn thread_cpu_ms() -> Option<f64> {
    None
}

/// Builds the hour, opens it in a headless app and scrubs it.
pub fn measure(args: &BenchAppArgs) -> Result<BenchAppReport> {
    let (session, dir) = match &args.session {
        // Read below, inside the timing: only its profile is needed first.
        Some(dir) => (crate::data::Session::new("", crate::data::DeviceProfile::cyberglove18_tactile16()), Some(dir)),
        None => (long_session(args.seconds, args.seed)?, None),
    };
    let size = [args.width.max(200.0), args.height.max(200.0)];
    let mut headless = Headless::new(size[0], size[1]);
    // The app is already running when a session is opened: its first frames
    // (font atlas, styles) are not part of opening.
    for _ in 0..2 {
        headless.frame();
    }
    let t = Instant::now();
    let loaded = match dir {
        Some(dir) => LoadedSession::open(dir)?,
        None => LoadedSession::from_session(PathBuf::from("<in memory>"), session),
    };
    let load_ms = ms(t);
    let profile = loaded.session.profile.clone();
    let plotted = ["index_mpj", "thumb_mpj", "tac_index_tip", "tac_thumb_tip"];
    headless.app_mut().channels_mut().set_chosen(plotted.iter().filter_map(|n| profile.index_of(n)).collect());
    let t = Instant::now();
    headless.app_mut().open_loaded(loaded);
    let select_ms = ms(t);
    let t = Instant::now();
    let first = headless.frame();
    let first_frame_ms = ms(t);
    let _ = first.tessellate();

    let loaded = headless.app().session().context("the session did not open")?;
    let demo = loaded.session.demonstrations.first().context("no demonstration")?;
    let axis = TimeAxis::new(&demo.timestamps, profile.frame_rate_hz.recip());
    let duration = axis.duration();
    let probe = TimelineProbe::default();
    let mut zooms = Vec::new();
    let n = args.frames.max(2);
    // The background run starts after opening, so only the scrub is measured under it.
    let mut background = match args.with_training {
        true => Some(start_background_training(args.seed)?),
        false => None,
    };
    let live = match args.with_recording {
        true => Some(start_background_recording(&mut headless)?),
        false => None,
    };
    let watch = super::stall_watch::StallWatch::start();
    for &span in &ZOOM_SPANS {
        zooms.push(scrub(&mut headless, &probe, &axis, span.min(duration), n, size[0], &watch)?);
    }
    let seen = watch.stalls();
    drop(watch);
    let longest = seen.iter().map(|(a, b)| (*b - *a).as_secs_f64() * 1000.0).fold(0.0, f64::max);
    let background_recording = match live {
        Some(live) => Some(finish_background_recording(&mut headless, live)?),
        None => None,
    };
    let background_training = background.as_mut().map(|(run, what)| {
        let running = run.poll().end.is_none();
        run.cancel();
        run.wait();
        format!("{what}; still running at the last frame: {}", if running { "yes" } else { "no (finished early)" })
    });
    let loaded = headless.app().session().context("the session closed")?;
    let demo = &loaded.session.demonstrations[0];
    Ok(BenchAppReport {
        session: loaded.session.demonstrations.len(),
        demo_frames: demo.frame_count(),
        reference_segments: demo.reference.as_ref().map_or(0, Vec::len),
        hypothesis_segments: demo.hypothesis.as_ref().map_or(0, |h| h.segments.len()),
        window: size,
        plotted_channels: plotted.iter().map(|s| s.to_string()).collect(),
        load_ms,
        select_ms,
        first_frame_ms,
        open_ms: load_ms + select_ms + first_frame_ms,
        zooms,
        threads: rayon::current_num_threads(),
        background_training,
        background_recording,
        stalls: (seen.len(), longest),
    })
}

/// One zoom level: `n` frames while the view pans from the start of the
/// hour to its end and the playhead moves across it (a scrub that visits
/// the whole hour).
fn scrub(
    headless: &mut Headless,
    probe: &TimelineProbe,
    axis: &TimeAxis,
    span: f64,
    n: usize,
    width: f32,
    watch: &super::stall_watch::StallWatch,
) -> Result<ZoomFigures> {
    let duration = axis.duration();
    let (mut ui_t, mut ui_cpu, mut tess_t, mut shapes, mut verts) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let (mut timeline_max, mut points_max, mut plot_columns) = (0usize, 0usize, 0usize);
    let mut spans = Vec::with_capacity(n);
    for i in 0..n {
        let frac = i as f64 / (n - 1) as f64;
        let view = TimeView { start: (duration - span) * frac, span };
        headless.app_mut().apply(TimeCommand::SetView(view));
        headless.app_mut().apply(TimeCommand::Seek(view.start + span * frac));
        let (t, cpu) = (Instant::now(), thread_cpu_ms());
        let out = headless.frame();
        let end = Instant::now();
        ui_t.push((end - t).as_secs_f64() * 1000.0);
        spans.push((t, end));
        ui_cpu.push(cpu.zip(thread_cpu_ms()).map_or(0.0, |(a, b)| b - a));
        shapes.push(out.len());
        let t = Instant::now();
        let triangles = out.tessellate();
        tess_t.push(ms(t));
        verts.push(triangles.vertices());
        let app = headless.app();
        let loaded = app.session().context("the session closed")?;
        let demo = &loaded.session.demonstrations[0];
        timeline_max = timeline_max.max(probe.shape_count(loaded, demo, axis, app.view(), app.frame(), width));
        let (points, columns) = headless.app_mut().channels_mut().last_points();
        points_max = points_max.max(points);
        plot_columns = plot_columns.max(columns);
    }
    shapes.sort_unstable();
    verts.sort_unstable();
    // A stall is noted when the sleeper wakes, after the frame it fell in.
    std::thread::sleep(super::stall_watch::STALL * 2);
    let stalls = watch.stalls();
    let outside: Vec<f64> = ui_t
        .iter()
        .zip(&spans)
        .filter(|(_, &(a, b))| !super::stall_watch::StallWatch::overlaps(&stalls, a, b))
        .map(|(t, _)| *t)
        .collect();
    Ok(ZoomFigures {
        stalled_frames: n - outside.len(),
        ui_ms_outside_stalls: percentiles(&outside),
        span_s: span,
        frames: n,
        ui_ms: percentiles(&ui_t),
        ui_cpu_ms: percentiles(&ui_cpu),
        tessellate_ms: percentiles(&tess_t),
        app_shapes: [shapes[shapes.len() / 2], shapes[shapes.len() - 1]],
        vertices_median: verts[verts.len() / 2],
        timeline_shapes_max: timeline_max,
        plot_points_max: points_max,
        plot_columns,
    })
}

/// The outlet side of `--with-recording`: its thread and stop flag.
struct LiveReplay {
    stop: std::sync::Arc<std::sync::atomic::AtomicBool>,
    thread: std::thread::JoinHandle<Result<u64, String>>,
}

/// Publishes the open demonstration as an LSL stream replayed (looped) at
/// its recorded pace, and starts the Record window's recorder on it; waits
/// until the first samples have arrived, so every scrub frame is measured
/// while recording.
fn start_background_recording(headless: &mut Headless) -> Result<LiveReplay> {
    use crate::ingest::live;
    use std::sync::atomic::{AtomicBool, Ordering};
    let lsl = crate::ingest::lsl::Lsl::load().context("--with-recording needs liblsl")?;
    let loaded = headless.app().session().context("no session is open")?;
    let session = loaded.session.clone();
    let demo = session.demonstrations.first().context("no demonstration to stream")?.clone();
    let name = format!("grasplab-bench-app-{}", std::process::id());
    let info = live::publish(&lsl, &session.profile, &name, session.profile.frame_rate_hz, "bench-app")?;
    let outlet = info.outlet()?;
    let stop = std::sync::Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    let thread =
        std::thread::spawn(move || live::replay(&lsl, &outlet, &demo, 1.0, true, &flag).map_err(|e| e.to_string()));
    let user = session.users.first().map_or_else(|| "bench".to_string(), |u| u.id.clone());
    let req =
        crate::app::live_record::RecordRequest { stream: name, user, labels: Vec::new(), wait_s: 10.0, margin: None };
    let window = headless.app_mut().record_window_mut();
    window.open = true;
    window.start(&session, req);
    let t = Instant::now();
    loop {
        headless.frame();
        let rec = headless.app_mut().record_window_mut().recording().map(|r| (r.frames, r.finished));
        match rec {
            Some((frames, _)) if frames > 0 => break,
            Some((_, true)) | None => {
                stop.store(true, Ordering::Relaxed);
                bail!("the Record window's recorder ended before a sample arrived");
            }
            _ if t.elapsed().as_secs() > 20 => {
                stop.store(true, Ordering::Relaxed);
                bail!("no sample reached the Record window within 20 s");
            }
            _ => std::thread::sleep(std::time::Duration::from_millis(20)),
        }
    }
    Ok(LiveReplay { stop, thread })
}

/// Stops the recorder and the outlet; says what was recorded while scrubbing.
fn finish_background_recording(headless: &mut Headless, live: LiveReplay) -> Result<String> {
    let (frames, segments, latency) = {
        let r = headless.app_mut().record_window_mut().recording().context("the recording is gone")?;
        (r.frames, r.segments.len(), r.median_latency())
    };
    headless.app_mut().record_window_mut().stop();
    live.stop.store(true, std::sync::atomic::Ordering::Relaxed);
    let pushed = live.thread.join().map_err(|_| anyhow::anyhow!("the outlet thread panicked"))?;
    let pushed = pushed.map_err(|e| anyhow::anyhow!("the outlet failed: {e}"))?;
    Ok(format!(
        "the Record window recorded {frames} frames of a live LSL stream ({pushed} sent) meanwhile, {segments} \
         segments decided online{}",
        latency.map_or(String::new(), |l| format!(", latency median {:.0} ms", l * 1000.0))
    ))
}

/// Starts the training window's runner on the simulated thesis corpus with
/// the thesis system; returns it and what it trains.
fn start_background_training(seed: u64) -> Result<(crate::app::training_run::TrainingRun, String)> {
    use crate::app::training_run::{RunRequest, TrainingRun};
    let session = crate::sim::corpus::simulate_session(&CorpusConfig::thesis(seed), "thesis")?;
    let request = RunRequest {
        name: "background".into(),
        spec: crate::pipeline::TrainSpec::thesis(),
        sweep: Vec::new(),
        train_ids: session.split.train.clone(),
        test_ids: session.split.test.clone(),
    };
    let what = format!(
        "a training run of the thesis corpus ({} train, {} test demonstrations) in the background",
        request.train_ids.len(),
        request.test_ids.len()
    );
    let run = TrainingRun::start(std::sync::Arc::new(session), request)?;
    Ok((run, what))
}

/// The report as text.
pub fn render(r: &BenchAppReport) -> String {
    let mut s = format!(
        "app: {} demonstration{}, the first of {} frames ({:.0} s at 100 Hz), {} reference and {} hypothesis \
         segments\n\
         \x20 window {}x{} px, headless (no GPU, no 3D hand); plots of {}\n\
         open: {:.0} ms (scoring and setup {:.0} ms, select {:.1} ms, first frame {:.1} ms)\n\
         scrubbing, {} frames per zoom level; UI = run_ui over the app, tessellation separate (ms: median / p95 / max)\n\
         \x20 {:>8}  {:>22}  {:>22}  {:>22}  {:>13}  {:>9}  {:>20}  {:>16}\n",
        r.session,
        if r.session == 1 { "" } else { "s" },
        r.demo_frames,
        r.demo_frames as f64 / 100.0,
        r.reference_segments,
        r.hypothesis_segments,
        r.window[0],
        r.window[1],
        r.plotted_channels.join(", "),
        r.open_ms,
        r.load_ms,
        r.select_ms,
        r.first_frame_ms,
        r.zooms.first().map_or(0, |z| z.frames),
        "span",
        "UI ms (wall)",
        "UI ms (thread CPU)",
        "tessellate ms",
        "app shapes",
        "vertices",
        "timeline shapes / px",
        "plot points / px",
    );
    for z in &r.zooms {
        let span = if z.span_s >= 60.0 { format!("{:.0} min", z.span_s / 60.0) } else { format!("{:.0} s", z.span_s) };
        s += &format!(
            "  {:>8}  {:>6.2} / {:>6.2} / {:>6.2}  {:>6.2} / {:>6.2} / {:>6.2}  {:>6.2} / {:>6.2} / {:>6.2}  {:>6} / {:>5}  {:>9}  {:>12} / {:>4}  {:>9} / {:>4}\n",
            span,
            z.ui_ms[0],
            z.ui_ms[1],
            z.ui_ms[2],
            z.ui_cpu_ms[0],
            z.ui_cpu_ms[1],
            z.ui_cpu_ms[2],
            z.tessellate_ms[0],
            z.tessellate_ms[1],
            z.tessellate_ms[2],
            z.app_shapes[0],
            z.app_shapes[1],
            z.vertices_median,
            z.timeline_shapes_max,
            r.window[0],
            z.plot_points_max,
            z.plot_columns,
        );
    }
    let stalled: Vec<String> = r
        .zooms
        .iter()
        .filter(|z| z.stalled_frames > 0)
        .map(|z| {
            format!(
                "{:.0} s: {} frame(s), max {:.2} ms without them",
                z.span_s, z.stalled_frames, z.ui_ms_outside_stalls[2]
            )
        })
        .collect();
    s += &format!(
        "machine stalls (a sleeping thread woken over 10 ms late: the machine, not the app, was not running): {}{}\n",
        r.stalls.0,
        if r.stalls.0 > 0 {
            format!(", longest {:.1} ms; frames overlapping one per zoom level: {}", r.stalls.1, stalled.join("; "))
        } else {
            String::new()
        }
    );
    if let Some(b) = &r.background_recording {
        s += &format!("while recording: {b}\n");
    }
    if let Some(b) = &r.background_training {
        s += &format!("while scrubbing: {b}\n");
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_hours_timeline_emits_shapes_bounded_by_its_width_at_every_zoom() {
        let session = long_session(3600.0, 3).expect("the simulator builds the hour");
        let loaded = LoadedSession::from_session(PathBuf::from("<test>"), session);
        let demo = &loaded.session.demonstrations[0];
        assert_eq!(demo.frame_count(), 360_000);
        let hyp = demo.hypothesis.as_ref().map_or(0, |h| h.segments.len());
        let refs = demo.reference.as_ref().map_or(0, Vec::len);
        // Far more segments per tier than pixel columns: one shape per segment would break the bound.
        assert!(hyp > 3_000 && refs > 3_000, "{hyp} hypothesis, {refs} reference segments");
        let axis = TimeAxis::new(&demo.timestamps, 0.01);
        let probe = TimelineProbe::default();
        for width in [320.0f32, 1280.0, 2560.0] {
            let columns = width as usize;
            for span in ZOOM_SPANS {
                for frac in [0.0, 0.37, 1.0] {
                    let view = TimeView { start: (axis.duration() - span) * frac, span };
                    let frame = axis.frame_at(view.start + span / 2.0);
                    let shapes = probe.shape_count(&loaded, demo, &axis, view, frame, width);
                    // Two tiers of at most one rectangle per column, plus the labels
                    // that fit (each wider than 14 px), the ruler and the frame bar.
                    assert!(
                        // Two tiers and the error strip: at most one box per column each.
                        shapes <= 3 * columns + columns / 4 + 20,
                        "{shapes} shapes for {columns} columns at a {span} s view"
                    );
                    if span == 3600.0 {
                        assert!(shapes > columns / 2, "the hour view is dense: {shapes} shapes, {columns} columns");
                    }
                }
            }
        }
    }

    /// A minute at 100 Hz in a 1000x800 window, `frames` per zoom level,
    /// headless, nothing in the background.
    fn small_args(frames: usize) -> BenchAppArgs {
        BenchAppArgs {
            seconds: 60.0,
            frames,
            width: 1000.0,
            height: 800.0,
            seed: 2,
            json: false,
            with_training: false,
            with_recording: false,
            session: None,
            window: false,
        }
    }

    /// With a live stream recorded by the Record window meanwhile (needs
    /// liblsl; skipped without it unless GRASPLAB_REQUIRE_LSL): every frame
    /// is drawn while recording, and the report says how much arrived.
    #[test]
    fn the_benchmark_scrubs_while_the_record_window_records() {
        if let Err(e) = crate::ingest::lsl::Lsl::load() {
            assert!(std::env::var_os("GRASPLAB_REQUIRE_LSL").is_none(), "liblsl is required here: {e}");
            eprintln!("skipped: {e}");
            return;
        }
        let args = BenchAppArgs { seconds: 30.0, with_recording: true, ..small_args(3) };
        let r = measure(&args).expect("the benchmark runs while recording");
        let b = r.background_recording.as_deref().expect("says what was recorded");
        assert!(b.contains("the Record window recorded") && !b.contains("recorded 0 frames"), "{b}");
        assert!(render(&r).contains("while recording:"));
    }

    #[test]
    fn a_session_folder_is_opened_and_timed_to_its_first_frame() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("sessions/sample");
        let args = BenchAppArgs { session: Some(dir.clone()), ..small_args(2) };
        let r = measure(&args).expect("the benchmark opens the sample");
        let sample = crate::data::Session::load(&dir).expect("the sample loads");
        assert_eq!(r.session, sample.demonstrations.len());
        assert_eq!(r.demo_frames, sample.demonstrations[0].frame_count());
        assert!(r.open_ms >= r.load_ms && r.load_ms > 0.0);
        assert!(!crate::data::store::has_database(&dir), "opening the sample wrote into it");
    }

    #[test]
    fn the_benchmark_runs_headless_and_plots_at_most_a_point_per_column() {
        let args = small_args(3);
        let r = measure(&args).expect("the benchmark runs");
        assert_eq!(r.session, 1);
        assert_eq!(r.demo_frames, 6_000);
        assert_eq!(r.zooms.len(), ZOOM_SPANS.len());
        assert!(r.hypothesis_segments > 0 && r.reference_segments > 0);
        for z in &r.zooms {
            assert!(z.plot_columns > 100 && z.plot_columns < 1000, "{}", z.plot_columns);
            assert!(z.plot_points_max > 0 && z.plot_points_max <= z.plot_columns, "{z:?}");
            assert!(z.app_shapes[0] > 0 && z.ui_ms[0] > 0.0);
            // Frames outside machine stalls are a subset: never slower at the top.
            assert!(z.stalled_frames <= z.frames && z.ui_ms_outside_stalls[2] <= z.ui_ms[2], "{z:?}");
        }
        let text = render(&r);
        assert!(text.contains("open:") && text.contains("1 min"), "{text}");
        assert!(text.contains("machine stalls (a sleeping thread woken over 10 ms late"), "{text}");
    }
}
