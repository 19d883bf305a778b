//! `grasplab stream` and `grasplab record`: live capture over the Lab
//! Streaming Layer (liblsl loaded at run time, see `ingest::lsl`).

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::{anyhow, bail, Context, Result};
use rand::SeedableRng;

use crate::data::store::{preflight, SplitPart, Store};
use crate::data::timing::{median_period, GapParams, GapReport};
use crate::data::Session;
use crate::ingest::live::{self, ChannelMap, EndReason, LiveEvent, RecordConfig};
use crate::ingest::lsl::{Lsl, StreamInfo};
use crate::model::decode::Decoded;
use crate::pipeline::online::OnlineModels;
use crate::pipeline::{self, TrainedModels};

/// Set by Ctrl+C: the loops stop and keep what they have.
static STOP: AtomicBool = AtomicBool::new(false);

#[cfg(unix)]
extern "C" fn on_interrupt(_: libc::c_int) {
    STOP.store(true, Ordering::Relaxed);
}

/// Ctrl+C ends streaming or recording cleanly (a recording is then saved).
fn stop_on_interrupt() {
    #[cfg(unix)]
    // SAFETY: the handler only stores to an atomic, which is async-signal-safe.
    unsafe {
        libc::signal(libc::SIGINT, on_interrupt as extern "C" fn(libc::c_int) as libc::sighandler_t);
    }
}

/// `grasplab stream`: an LSL outlet replaying a demonstration, with the
/// device profile's channel labels, units and kinds in the stream's
/// description, as a glove driver would publish them.
#[derive(Debug, Clone, clap::Args)]
pub struct StreamArgs {
    /// The session folder.
    #[arg(long, value_name = "DIR")]
    pub session: PathBuf,
    /// The demonstration to replay.
    #[arg(long, value_name = "ID")]
    pub demo: String,
    /// Playback speed: 1 is the recorded pace, 10 ten times faster (stamps
    /// and nominal rate scale with it).
    #[arg(long, default_value_t = 1.0, value_name = "X")]
    pub rate: f64,
    /// Replay again and again until Ctrl+C.
    #[arg(long = "loop")]
    pub looped: bool,
    /// The stream's name (default: `grasplab ID`).
    #[arg(long)]
    pub name: Option<String>,
    /// Start at once instead of waiting for a consumer.
    #[arg(long)]
    pub no_wait: bool,
}

/// `grasplab record`: records a glove stream into a session as a new
/// demonstration, prompting a label set and recognising online with the
/// session's newest model set (each segment printed as soon as it is
/// final, with its latency). Ends after --seconds, on Ctrl+C, or when the
/// stream stops; what arrived is saved in every case.
#[derive(Debug, Clone, clap::Args)]
pub struct RecordArgs {
    /// The session folder (its device profile must fit the stream).
    #[arg(long, value_name = "DIR")]
    pub session: PathBuf,
    /// Who performs (a user the session does not know is added).
    #[arg(long, value_name = "U")]
    pub user: String,
    /// Record the stream of this name.
    #[arg(long, value_name = "NAME", conflicts_with = "kind")]
    pub stream: Option<String>,
    /// Record the stream of this LSL content type (default: the only stream
    /// of type Glove, or the only stream).
    #[arg(long = "type", value_name = "TYPE")]
    pub kind: Option<String>,
    /// The grasps to perform, in order (repeat or comma-separate). Default:
    /// --grasps of them drawn balanced over the user's recordings.
    #[arg(long = "label", value_name = "G", value_delimiter = ',')]
    pub labels: Vec<String>,
    /// How many grasps a drawn label set has (the thesis: 3).
    #[arg(long, default_value_t = 3)]
    pub grasps: usize,
    /// Seed of the label-set draw (default: from the clock).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Stop after this much recording time (seconds).
    #[arg(long, value_name = "S")]
    pub seconds: Option<f64>,
    /// Recognise with this model set (default: the session's newest).
    #[arg(long)]
    pub models: Option<String>,
    /// Prune paths more than this below the best (log score), as
    /// `recognize --beam` (which then gives the same hypothesis): segments
    /// are decided sooner.
    #[arg(long)]
    pub beam: Option<f64>,
    /// Force a decision when a frame has waited this long (ms): bounded
    /// latency, but the hypothesis may then differ from `recognize`'s.
    #[arg(long, value_name = "MS")]
    pub max_latency_ms: Option<f64>,
    /// Decide a segment once every path within this log score of the best
    /// agrees on it (paths further down that disagree are dropped): sooner
    /// than the exact decision, which waits for every path; a margin too
    /// small makes the hypothesis differ from `recognize`'s (`grasplab bench
    /// live --offline --margin M` measures both).
    #[arg(long)]
    pub margin: Option<f64>,
    /// Record without recognising.
    #[arg(long)]
    pub no_recognition: bool,
    /// The new demonstration's id (default: USER_live_N).
    #[arg(long)]
    pub id: Option<String>,
    /// Seconds to look for the stream.
    #[arg(long, default_value_t = 10.0)]
    pub wait: f64,
    /// End the recording when no sample came for this many seconds.
    #[arg(long, default_value_t = 3.0)]
    pub idle_timeout: f64,
    /// Print segments only, not the progress line.
    #[arg(long)]
    pub quiet: bool,
    /// The split part the recording joins.
    #[arg(long, value_enum, default_value = "none")]
    pub split: super::import_export::SplitArg,
}

fn load_lsl() -> Result<Lsl> {
    let lsl = Lsl::load()?;
    Ok(lsl)
}

/// Runs `stream`.
pub fn stream(a: &StreamArgs) -> Result<()> {
    super::checks::positive("--rate", a.rate)?;
    let session = Session::load(&a.session)?;
    let demo =
        session.demonstration(&a.demo).ok_or_else(|| anyhow!("the session has no demonstration {:?}", a.demo))?;
    if demo.frame_count() == 0 {
        bail!("{} has no frames to stream", demo.id);
    }
    let lsl = load_lsl()?;
    let period = median_period(&demo.timestamps).unwrap_or(1.0 / session.profile.frame_rate_hz);
    let rate = a.rate / period;
    let name = a.name.clone().unwrap_or_else(|| format!("grasplab {}", demo.id));
    let info = live::publish(&lsl, &session.profile, &name, rate, &format!("grasplab-{}-{}", session.name, demo.id))?;
    let outlet = info.outlet()?;
    println!(
        "streaming {} as {name:?} (type {}, {} channels, {:.1} Hz, {}x the recorded pace) with liblsl {} ({})",
        demo.id,
        live::STREAM_TYPE,
        session.profile.channel_count(),
        rate,
        a.rate,
        lsl.library_version(),
        lsl.path().display()
    );
    stop_on_interrupt();
    if !a.no_wait {
        println!("waiting for a consumer (grasplab record --stream {name:?} ...); Ctrl+C stops");
        while !outlet.wait_for_consumers(0.5) {
            if STOP.load(Ordering::Relaxed) {
                return Ok(());
            }
        }
    }
    let start = lsl.local_clock();
    let sent = live::replay(&lsl, &outlet, demo, a.rate, a.looped, &STOP)?;
    // Samples go out with push-through, but a consumer still needs a moment
    // to take the last ones before the outlet closes.
    std::thread::sleep(std::time::Duration::from_millis(500));
    println!("sent {sent} samples in {:.2} s", lsl.local_clock() - start - 0.5);
    Ok(())
}

/// Finds the stream to record.
fn find_stream(lsl: &Lsl, a: &RecordArgs) -> Result<StreamInfo> {
    let by = match (&a.stream, &a.kind) {
        (Some(n), _) => Some(("name", n.as_str())),
        (None, Some(t)) => Some(("type", t.as_str())),
        (None, None) => None,
    };
    if let Some((prop, value)) = by {
        let mut found = lsl.resolve(Some((prop, value)), a.wait)?;
        if found.is_empty() {
            bail!("no LSL stream with {prop} {value:?} appeared within {} s", a.wait);
        }
        if found.len() > 1 {
            eprintln!("warning: {} streams have {prop} {value:?}; recording the first", found.len());
        }
        return Ok(found.remove(0));
    }
    let all = lsl.resolve(None, a.wait.min(2.0))?;
    let gloves: Vec<usize> = (0..all.len()).filter(|&i| all[i].kind() == live::STREAM_TYPE).collect();
    let pick = if gloves.len() == 1 {
        Some(gloves[0])
    } else if all.len() == 1 {
        Some(0)
    } else {
        None
    };
    match pick {
        Some(i) => Ok(all.into_iter().nth(i).ok_or_else(|| anyhow!("the stream went away"))?),
        None if all.is_empty() => {
            bail!("no LSL stream is visible (start one, e.g. grasplab stream --session DIR --demo ID)")
        }
        None => {
            let names: Vec<String> = all.iter().map(|s| format!("{:?} (type {})", s.name(), s.kind())).collect();
            bail!(
                "{} streams are visible; choose one with --stream NAME or --type TYPE: {}",
                all.len(),
                names.join(", ")
            )
        }
    }
}

/// Runs `record`.
pub fn record(a: &RecordArgs) -> Result<()> {
    if let Some(s) = a.seconds {
        super::checks::positive("--seconds", s)?;
    }
    super::checks::positive("--idle-timeout", a.idle_timeout)?;
    if a.user.trim().is_empty() {
        bail!("--user must name someone");
    }
    let mut session = Session::load(&a.session)?;
    let id = match &a.id {
        Some(id) => {
            if session.demonstration(id).is_some() {
                bail!("the session already has a demonstration {id:?}");
            }
            id.clone()
        }
        None => live::new_id(&session, &a.user),
    };
    preflight::check_writable(&a.session, 1 << 20)?;
    let lsl = load_lsl()?;
    let info = find_stream(&lsl, a)?;
    let inlet = info.inlet(360)?;
    let full = inlet.full_info(5.0).context("reading the stream's description")?;
    let meta = live::stream_channels(&full);
    let map = ChannelMap::new(&session.profile, &full.name(), full.channel_count(), &meta)?;
    let rate = full.nominal_rate();
    let period = if rate > 0.0 { 1.0 / rate } else { 1.0 / session.profile.frame_rate_hz };
    println!(
        "stream {:?} (type {}, {} channels, {:.1} Hz) with liblsl {} ({})",
        full.name(),
        full.kind(),
        full.channel_count(),
        rate,
        lsl.library_version(),
        lsl.path().display()
    );
    println!("{}", map.note);
    if let Some(b) = a.beam {
        super::checks::positive("--beam", b)?;
    }
    if let Some(ms) = a.max_latency_ms {
        super::checks::positive("--max-latency-ms", ms)?;
    }
    if let Some(m) = a.margin {
        super::checks::positive("--margin", m)?;
    }
    let models: Option<OnlineModels> = if a.no_recognition {
        None
    } else {
        match &a.models {
            Some(n) => Some(OnlineModels::new(&session, TrainedModels::from_session(&session, n)?, &a.user)?),
            None => OnlineModels::newest(&session, &a.user)?,
        }
    };
    let models = models.map(|m| {
        let m = match a.beam {
            Some(b) => m.with_beam(b),
            None => m,
        };
        let m = match a.margin {
            Some(g) => m.with_margin(g),
            None => m,
        };
        match a.max_latency_ms {
            Some(ms) => m.bounded((ms / 1000.0 / period).round().max(1.0) as usize),
            None => m,
        }
    });
    let trained: Vec<String> = match &models {
        // Drawn from the grasps the session's recordings show (those the
        // models can have learnt), not from every class of the taxonomy.
        Some(_) => {
            crate::pipeline::task::TrainedClasses::from_labels(
                &session.inventory,
                session.demonstrations.iter().flat_map(|d| d.transcription.iter()),
            )
            .grasps
        }
        None => Vec::new(),
    };
    let seed = a.seed.unwrap_or_else(|| {
        std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_nanos() as u64)
    });
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let grasps = live::label_set(&session, &a.user, &a.labels, &trained, a.grasps, &mut rng)?;
    println!(
        "perform: {} (each followed by a release){}",
        grasps.join(", "),
        if a.labels.is_empty() { " [drawn: the grasps this user has recorded least]" } else { "" }
    );
    match &models {
        Some(m) => {
            println!(
                "recognising online with model set {:?} (features wait {} frames for their deltas)",
                m.tm.name,
                m.lookahead()
            );
            for n in &m.notes {
                println!("note: {n}");
            }
        }
        None if a.no_recognition => {}
        None => println!("note: the session has no model set: recording without recognition"),
    }
    let recognizer = match &models {
        Some(m) => Some(m.recognizer(period)?),
        None => None,
    };
    inlet.open(5.0)?;
    stop_on_interrupt();
    println!("recording{}; Ctrl+C stops and saves", a.seconds.map_or(String::new(), |s| format!(" {s} s")));
    let cfg = RecordConfig { seconds: a.seconds, idle_timeout_s: a.idle_timeout, period };
    let quiet = a.quiet;
    let mut on_event = |e: &LiveEvent| match e {
        LiveEvent::Segment { segment, start_s, end_s, latency_s } => {
            println!(
                "segment {start_s:8.2} {end_s:8.2} s  {:<8} final {:.0} ms after its end",
                segment.label,
                latency_s * 1000.0
            );
        }
        LiveEvent::Gap { at_s, missing_s } => println!("gap at {at_s:.3} s: {missing_s:.3} s missing"),
        LiveEvent::ClockJump { at_s, by_s, what } => {
            println!("clock jump at {at_s:.3} s ({what}, {by_s:+.3} s); the samples are kept")
        }
        LiveEvent::RecognitionStopped(m) => println!("recognition stopped: {m}; recording goes on"),
        LiveEvent::Samples { .. } => {}
        LiveEvent::Progress { frames, at_s } => {
            if !quiet {
                eprint!("\r{frames} frames, {at_s:.1} s   ");
            }
        }
    };
    let cap = live::record(&lsl, &inlet, &map, recognizer, &cfg, &STOP, &mut on_event)?;
    if !quiet {
        eprintln!();
    }
    match &cap.end {
        EndReason::Duration => {}
        EndReason::Stopped => println!("stopped: what was recorded is kept"),
        EndReason::Lost => println!(
            "the stream stopped after {:.2} s of recording: what was recorded so far is kept",
            cap.timestamps.last().copied().unwrap_or(0.0)
        ),
        EndReason::Idle(s) => println!("no sample for {s} s: the recording ends, what was recorded is kept"),
    }
    if cap.timestamps.is_empty() {
        bail!("no sample arrived: nothing to save");
    }
    let demo =
        live::to_demonstration(&session, &cap, &id, &a.user, &grasps, models.as_ref().map(|m| m.tm.name.as_str()));
    let report = GapReport::of(&demo.timestamps, &GapParams::default());
    println!(
        "recorded {id}: {} frames, {:.2} s, {}, {} clock jump{}",
        demo.frame_count(),
        demo.duration(),
        report.summary(),
        cap.clock_jumps,
        if cap.clock_jumps == 1 { "" } else { "s" }
    );
    let nominal = 1.0 / session.profile.frame_rate_hz;
    if models.is_some() && cap.recognition_error.is_none() {
        let online = Decoded { segments: cap.segments.clone(), score: 0.0 };
        println!("online: {}", super::session_cmds::hyp_text(&online, &demo.timestamps, nominal));
        // The segments decided only at the end waited for the end, not for
        // the decoder: they are left out of the figure.
        let mut l = cap.latencies[..cap.latencies.len() - cap.decided_at_end].to_vec();
        if l.is_empty() {
            println!("latency: every segment was decided at the end ({})", cap.decided_at_end);
        } else {
            l.sort_by(f64::total_cmp);
            println!(
                "latency: median {:.0} ms, max {:.0} ms over {} segments decided while recording ({} more at the end)",
                1000.0 * l[l.len() / 2],
                1000.0 * l[l.len() - 1],
                l.len(),
                cap.decided_at_end
            );
        }
    }
    let new_users = live::new_users(&session, &a.user);
    let split = match a.split {
        super::import_export::SplitArg::Train => vec![Some(SplitPart::Train)],
        super::import_export::SplitArg::Test => vec![Some(SplitPart::Test)],
        super::import_export::SplitArg::None => Vec::new(),
    };
    Store::open(&a.session)?
        .add_demonstrations(std::slice::from_ref(&demo), &new_users, &split)
        .with_context(|| format!("saving {id} into {}", a.session.display()))?;
    println!("saved {id} into {}", a.session.display());
    if let (Some(m), None) = (&models, &cap.recognition_error) {
        session.users.extend(new_users);
        session.demonstrations.push(demo);
        let Some(d) = session.demonstrations.last() else { return Ok(()) };
        match pipeline::recognize(&session, &m.tm, &[d]) {
            Ok(offline) => {
                // Labels and boundaries; scores differ where the features
                // do (pad rest levels from the first seconds).
                let key = |s: &[crate::model::Segment]| -> Vec<(String, usize, usize)> {
                    s.iter().map(|g| (g.label.clone(), g.start, g.end)).collect()
                };
                let same = offline.first().map(|o| key(&o.segments) == key(&cap.segments)).unwrap_or(false);
                if same {
                    println!("recognize on the saved recording gives the same segments");
                } else if let Some(o) = offline.first() {
                    println!(
                        "recognize on the saved recording: {} (differs: see the notes above)",
                        super::session_cmds::hyp_text(o, &d.timestamps, nominal)
                    );
                }
            }
            Err(e) => println!("recognize on the saved recording failed: {e:#}"),
        }
    }
    Ok(())
}
