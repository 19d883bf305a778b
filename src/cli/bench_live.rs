//! `grasplab bench live`: live capture end to end in one process, over LSL
//! itself (liblsl's outlet and inlet on this machine): a sender thread
//! streams demonstrations back to back at 100 Hz in real time; the recorder
//! takes them with `ingest::live::record` and recognises online with the
//! thesis's network. Prints the online segment latency (a segment's last
//! sample stamp to its decision) as median, 90th percentile and maximum over
//! the segments decided while streaming, and the samples lost (sent less
//! recorded) over the whole stream.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use anyhow::{anyhow, bail, Context, Result};

use crate::data::Session;
use crate::ingest::live::{self, ChannelMap, RecordConfig};
use crate::ingest::lsl::Lsl;
use crate::model::train::Control;
use crate::model::TopologyConfig;
use crate::pipeline::online::OnlineModels;
use crate::pipeline::{self, TrainSpec, TrainedModels};
use crate::sim::{simulate_session, CorpusConfig};

/// `grasplab bench live`.
#[derive(Debug, Clone, clap::Args)]
pub struct BenchLiveArgs {
    /// Minutes to stream (the target: 0 samples lost over 10).
    #[arg(long, default_value_t = 1.0)]
    pub minutes: f64,
    /// The sampling rate of the stream, Hz.
    #[arg(long, default_value_t = 100.0)]
    pub rate: f64,
    /// A session whose newest model set (or --models) recognises and whose
    /// demonstrations are streamed; default: a simulated thesis corpus of 2
    /// users and the thesis's system trained on it (9 emitting states, all
    /// 14 grasps, RLS, GARBAGE, SIL, flat start, 8 passes).
    #[arg(long, value_name = "DIR")]
    pub session: Option<PathBuf>,
    /// The model set of --session.
    #[arg(long)]
    pub models: Option<String>,
    /// Prune paths more than this below the best (log score), as
    /// `recognize --beam`: a segment is final once every surviving path
    /// agrees on it, so pruning decides sooner.
    #[arg(long)]
    pub beam: Option<f64>,
    /// Force a decision when a frame has waited this long (ms): bounds the
    /// latency, at the price of hypotheses that may differ from the batch
    /// decoder's (the agreement is printed).
    #[arg(long, value_name = "MS")]
    pub max_latency_ms: Option<f64>,
    /// Decide a segment once every path within this log score of the best
    /// agrees on it (paths further down that disagree are dropped).
    #[arg(long)]
    pub margin: Option<f64>,
    /// Push the frames into the online recogniser as fast as it takes them,
    /// without LSL: the decision latency in stream frames (times the period),
    /// without transport, in seconds rather than minutes of wall time.
    #[arg(long)]
    pub offline: bool,
    /// Print each segment as it is decided.
    #[arg(long)]
    pub segments: bool,
}

fn median_p90_max(mut v: Vec<f64>) -> Option<(f64, f64, f64)> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    Some((v[n / 2], v[((n as f64 * 0.9) as usize).min(n - 1)], v[n - 1]))
}

/// Runs the benchmark and prints its figures.
pub fn run(a: &BenchLiveArgs) -> Result<()> {
    super::checks::positive("--minutes", a.minutes)?;
    super::checks::positive("--rate", a.rate)?;
    // `--offline` needs no liblsl.
    let lsl = if a.offline { None } else { Some(Lsl::load()?) };
    let start = Instant::now();
    let (session, tm) = match &a.session {
        Some(dir) => {
            let s = Session::load(dir)?;
            let tm = match &a.models {
                Some(n) => TrainedModels::from_session(&s, n)?,
                None => {
                    let r = s.model_sets.last().ok_or_else(|| anyhow!("{} has no model set", dir.display()))?;
                    TrainedModels::from_record(r)?
                }
            };
            (s, tm)
        }
        None => {
            let cfg = CorpusConfig { users: 4, demos_per_user: 20, train_per_user: 16, ..CorpusConfig::thesis(7) };
            let s = simulate_session(&cfg, "bench-live")?;
            let mut spec = TrainSpec::thesis();
            spec.topologies = TopologyConfig::with_states(9);
            spec.tuning_demos = 8;
            let train = s.train_demos();
            let (tm, _) = pipeline::train(&s, &train, &spec, "thesis", &Control::default())?;
            (s, tm)
        }
    };
    let demos: Vec<_> = {
        let t = session.test_demos();
        if t.is_empty() {
            session.demonstrations.iter().collect()
        } else {
            t
        }
    };
    let Some(first) = demos.first() else { bail!("the session has no demonstrations to stream") };
    let user = first.user.clone();
    let frames: Vec<Vec<f64>> = demos.iter().flat_map(|d| d.raw.frames().map(<[f64]>::to_vec)).collect();
    if frames.is_empty() {
        bail!("the session's demonstrations have no frames to stream");
    }
    println!(
        "models {:?}: {} models, {} grasp classes in the network; set up in {:.1} s",
        tm.name,
        tm.models.models.len(),
        tm.models
            .models
            .iter()
            .filter(|m| session.inventory.role_of(&m.name) == Some(crate::model::ClassRole::Grasp))
            .count(),
        start.elapsed().as_secs_f64()
    );
    // Whole demonstrations, as many as fill the time: a recording that
    // stops mid-grasp may leave no path to the network's end under a beam.
    let want = (a.minutes * 60.0 * a.rate).round() as u64;
    let mut total = 0u64;
    while total < want {
        for d in &demos {
            total += d.frame_count() as u64;
            if total >= want {
                break;
            }
        }
    }
    let mut tm = tm;
    if let Some(b) = a.beam {
        super::checks::positive("--beam", b)?;
        tm.spec.decode.beam = Some(b);
    }
    let mut models = OnlineModels::new(&session, tm, &user)?;
    if let Some(ms) = a.max_latency_ms {
        super::checks::positive("--max-latency-ms", ms)?;
        models = models.bounded((ms / 1000.0 * a.rate).round().max(1.0) as usize);
    }
    if let Some(m) = a.margin {
        super::checks::positive("--margin", m)?;
        models = models.with_margin(m);
    }
    let period = 1.0 / a.rate;
    let Some(lsl) = lsl else {
        return offline(&session, &models, &frames, total, period, &user, a.segments);
    };
    let name = format!("grasplab-bench-{}", std::process::id());
    let info = live::publish(&lsl, &session.profile, &name, a.rate, &name)?;
    let stop = AtomicBool::new(false);
    let (sent, cap) = std::thread::scope(|scope| -> Result<(u64, live::Capture)> {
        let sender = scope.spawn(|| -> Result<u64> {
            let outlet = info.outlet()?;
            if !outlet.wait_for_consumers(10.0) {
                bail!("the recorder did not connect within 10 s");
            }
            // A moment for the inlet's subscription to settle.
            std::thread::sleep(std::time::Duration::from_millis(200));
            let t0 = lsl.local_clock();
            for k in 0..total {
                let at = t0 + k as f64 * period;
                let ahead = at - lsl.local_clock();
                if ahead > 0.0005 {
                    std::thread::sleep(std::time::Duration::from_secs_f64(ahead));
                }
                outlet.push(&frames[(k as usize) % frames.len()], at)?;
            }
            std::thread::sleep(std::time::Duration::from_millis(500));
            Ok(total)
        });
        let found = lsl.resolve(Some(("name", &name)), 10.0)?;
        let info = found.into_iter().next().ok_or_else(|| anyhow!("the benchmark's own stream was not found"))?;
        let inlet = info.inlet(360)?;
        let full = inlet.full_info(5.0)?;
        let map = ChannelMap::new(&session.profile, &name, full.channel_count(), &live::stream_channels(&full))?;
        inlet.open(5.0)?;
        let recognizer = models.recognizer(period)?;
        // Ends when the sender stops: the stream goes quiet for a second.
        let cfg = RecordConfig { seconds: None, idle_timeout_s: 1.0, period };
        let show = a.segments;
        let mut on_event = |e: &live::LiveEvent| {
            if let (true, live::LiveEvent::Segment { segment, start_s, end_s, latency_s }) = (show, e) {
                println!(
                    "  {start_s:8.2} {end_s:8.2} s  {:<8} decided {:.0} ms after its end",
                    segment.label,
                    latency_s * 1000.0
                );
            }
        };
        let cap = live::record(&lsl, &inlet, &map, Some(recognizer), &cfg, &stop, &mut on_event);
        stop.store(true, Ordering::Relaxed);
        let sent = sender.join().map_err(|_| anyhow!("the sender thread failed"))??;
        Ok((sent, cap.context("recording")?))
    })?;
    let got = cap.timestamps.len() as u64;
    println!(
        "streamed {sent} samples ({:.1} min at {} Hz, {} channels), recorded {got}: {} lost, {} gaps, {} clock jumps",
        sent as f64 / a.rate / 60.0,
        a.rate,
        session.profile.channel_count(),
        sent.saturating_sub(got),
        cap.gaps,
        cap.clock_jumps
    );
    if let Some(e) = &cap.recognition_error {
        println!("recognition stopped: {e}");
    }
    let live_n = cap.latencies.len().saturating_sub(cap.decided_at_end);
    match median_p90_max(cap.latencies[..live_n].to_vec()) {
        Some((m, p, x)) => println!(
            "online segment latency: median {:.0} ms, 90% {:.0} ms, max {:.0} ms over {live_n} segments decided while \
             streaming ({} more at the end); features wait {} frames",
            m * 1000.0,
            p * 1000.0,
            x * 1000.0,
            cap.decided_at_end,
            models.lookahead()
        ),
        None => println!("no segment was decided while streaming ({} at the end)", cap.decided_at_end),
    }
    if cap.recognition_error.is_none() && !cap.timestamps.is_empty() {
        compare_with_batch(&session, &models, &cap, &user)?;
    }
    Ok(())
}

/// Prints how the online hypothesis of `cap` compares with the batch
/// decoder's (recognize's path) on the same recording.
fn compare_with_batch(session: &Session, models: &OnlineModels, cap: &live::Capture, user: &str) -> Result<()> {
    let mut s = session.clone();
    let d = live::to_demonstration(&s, cap, "bench-live-recording", user, &[], None);
    s.demonstrations.push(d);
    let demo = s.demonstrations.last().ok_or_else(|| anyhow!("no recording"))?;
    let batch = pipeline::recognize(&s, &models.tm, &[demo])?;
    let per_frame = |segs: &[crate::model::Segment]| -> Vec<String> {
        let mut v = vec![String::new(); cap.timestamps.len()];
        for seg in segs {
            for f in v.iter_mut().take(seg.end + 1).skip(seg.start) {
                f.clone_from(&seg.label);
            }
        }
        v
    };
    if let Some(b) = batch.first() {
        let (on, off) = (per_frame(&cap.segments), per_frame(&b.segments));
        let same = on.iter().zip(&off).filter(|(x, y)| x == y).count();
        println!(
            "online vs the batch decoder on the same recording: {} and {} segments, {:.1} % of frames with the same label{}",
            cap.segments.len(),
            b.segments.len(),
            100.0 * same as f64 / on.len().max(1) as f64,
            if cap.segments == b.segments { " (identical)" } else { "" }
        );
    }
    Ok(())
}

/// `bench live --offline`: the frames pushed straight into the recogniser;
/// latency in frames of the stream (a segment's last frame to the frame
/// after which it was decided), times the period.
fn offline(
    session: &Session,
    models: &OnlineModels,
    frames: &[Vec<f64>],
    total: u64,
    period: f64,
    user: &str,
    show: bool,
) -> Result<()> {
    let start = Instant::now();
    let mut r = models.recognizer(period)?;
    let mut cap = live::Capture::default();
    for k in 0..total as usize {
        let f = &frames[k % frames.len()];
        let t = k as f64 * period;
        cap.timestamps.push(t);
        cap.data.extend_from_slice(f);
        for s in r.push(t, f)? {
            let lat = (k - s.end.min(k)) as f64 * period;
            if show {
                println!(
                    "  {:8.2} {:8.2} s  {:<8} decided {:.0} ms after its end",
                    s.start as f64 * period,
                    (s.end + 1) as f64 * period,
                    s.label,
                    lat * 1000.0
                );
            }
            cap.latencies.push(lat);
            cap.segments.push(s);
        }
    }
    let rest = r.finish()?;
    cap.decided_at_end = rest.len();
    cap.segments.extend(rest);
    println!(
        "pushed {total} frames ({:.1} min of stream at {:.0} Hz) in {:.1} s, without LSL",
        total as f64 * period / 60.0,
        1.0 / period,
        start.elapsed().as_secs_f64()
    );
    match median_p90_max(cap.latencies.clone()) {
        Some((m, p, x)) => println!(
            "decision latency (stream time, no transport): median {:.0} ms, 90% {:.0} ms, max {:.0} ms over {} segments ({} more at the end); features wait {} frames",
            m * 1000.0,
            p * 1000.0,
            x * 1000.0,
            cap.latencies.len(),
            cap.decided_at_end,
            models.lookahead()
        ),
        None => println!("no segment was decided before the end ({} at the end)", cap.decided_at_end),
    }
    compare_with_batch(session, models, &cap, user)
}
