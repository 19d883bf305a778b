//! A live recording for the app's Record window, without egui: the
//! recorder of `grasplab record` ([`crate::ingest::live::record`]) in a
//! background thread, its events sent to the UI thread, which polls them
//! every frame. When it ends, the recording comes back as a [`DemoImport`]
//! for the app's command path (`EditCommand::ImportDemos`: one undoable
//! change, the new demonstration shown for correction).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::sync::Arc;

use crate::app::time::TimeAxis;
use crate::data::timing::{GapParams, GapReport};
use crate::data::{Demonstration, RawFrames, Session};
use crate::ingest::live::{self, ChannelMap, LiveEvent, RecordConfig};
use crate::ingest::lsl::Lsl;
use crate::ingest::{DemoImport, SplitJoin};
use crate::model::Segment;
use crate::pipeline::online::OnlineModels;

/// What a recording asks for.
#[derive(Debug, Clone, Default)]
pub struct RecordRequest {
    /// The stream's name; empty: the only `Glove` stream (or the only stream).
    pub stream: String,
    /// Who performs.
    pub user: String,
    /// The grasps prompted.
    pub labels: Vec<String>,
    /// Seconds to look for the stream.
    pub wait_s: f64,
    /// Decide segments once the paths within this log score agree
    /// (`grasplab record --margin`); `None`: the exact decision.
    pub margin: Option<f64>,
}

enum Msg {
    Started(String),
    Event(LiveEvent),
    Done(Result<DemoImport, String>),
}

/// The times and latency of a segment decided online (the segment itself
/// is in [`LiveRecording::tier`], at the same index).
#[derive(Debug, Clone, PartialEq)]
pub struct LiveSegment {
    /// Start in recording seconds.
    pub start_s: f64,
    /// End in recording seconds.
    pub end_s: f64,
    /// From its last sample to its decision.
    pub latency_s: f64,
}

/// A recording under way (or just ended).
pub struct LiveRecording {
    stop: Arc<AtomicBool>,
    rx: mpsc::Receiver<Msg>,
    /// What the recorder said (stream found, gaps, clock jumps, the end).
    pub messages: Vec<String>,
    /// Per segment of [`Self::tier`]: its times and latency.
    pub segments: Vec<LiveSegment>,
    /// Frames so far.
    pub frames: usize,
    /// Recording time of the last frame.
    pub at_s: f64,
    /// Whether the recorder thread has ended.
    pub finished: bool,
    /// The recording so far, for the live views (hand, pads, channel
    /// plots): every sample that arrived, not yet in the session.
    pub live: Demonstration,
    /// The live recording's time axis, grown with it.
    pub axis: TimeAxis,
    /// The online hypothesis so far, as a tier.
    pub tier: Vec<Segment>,
    /// What is being recorded, as the live views' caption says it.
    pub request: RecordRequest,
}

/// Seconds of recording the live buffers hold before they grow.
const RESERVED_S: f64 = 600.0;

/// The id of a live recording while it is made, unique per recording in
/// this process (the views cache by id; the saved one gets `USER_live_N`).
fn live_id() -> String {
    static RECORDINGS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    format!("(recording {})", RECORDINGS.fetch_add(1, Ordering::Relaxed) + 1)
}

impl LiveRecording {
    /// Starts recording `req` into a copy of `session` in a background thread.
    pub fn start(session: &Session, req: RecordRequest) -> Self {
        let (tx, rx) = mpsc::channel();
        let stop = Arc::new(AtomicBool::new(false));
        let session = session.clone();
        let flag = stop.clone();
        let profile = &session.profile;
        // Room for ten minutes at the profile's rate, reserved (not touched)
        // up front: a chunk that made the samples' buffer of megabytes grow
        // by copying took the UI thread 5-15 ms (timed in `poll`).
        let room = (RESERVED_S * profile.frame_rate_hz).max(0.0) as usize;
        let channels = profile.channel_count();
        let live = Demonstration {
            id: live_id(),
            user: req.user.clone(),
            timestamps: Vec::with_capacity(room),
            raw: RawFrames { channels, data: Vec::with_capacity(room * channels) },
            profile: profile.name.clone(),
            transcription: req.labels.clone(),
            reference: None,
            truth: None,
            hypothesis: None,
        };
        let axis = TimeAxis::new(&[], profile.frame_rate_hz.recip());
        let request = req.clone();
        std::thread::spawn(move || {
            let out = run(&session, &req, &flag, &tx).map_err(|e| format!("{e:#}"));
            let _ = tx.send(Msg::Done(out));
        });
        Self {
            stop,
            rx,
            messages: Vec::new(),
            segments: Vec::new(),
            frames: 0,
            at_s: 0.0,
            finished: false,
            live,
            axis,
            tier: Vec::new(),
            request,
        }
    }

    /// Whether the recorder is still running (the live views show it).
    pub fn is_live(&self) -> bool {
        !self.finished
    }

    /// Asks the recorder to stop (it then ends and hands the recording back).
    pub fn stop(&self) {
        self.stop.store(true, Ordering::Relaxed);
    }

    /// Takes what the recorder sent; returns the recording once, when it ended.
    pub fn poll(&mut self) -> Option<Result<DemoImport, String>> {
        let mut done = None;
        while let Ok(m) = self.rx.try_recv() {
            match m {
                Msg::Started(s) => self.messages.push(s),
                Msg::Event(LiveEvent::Segment { segment, start_s, end_s, latency_s }) => {
                    self.tier.push(segment);
                    self.segments.push(LiveSegment { start_s, end_s, latency_s })
                }
                Msg::Event(LiveEvent::Samples { timestamps, data }) => {
                    self.axis.extend(&timestamps);
                    self.live.timestamps.extend_from_slice(&timestamps);
                    self.live.raw.data.extend_from_slice(&data);
                }
                Msg::Event(LiveEvent::Progress { frames, at_s }) => {
                    self.frames = frames;
                    self.at_s = at_s;
                }
                Msg::Event(LiveEvent::Gap { at_s, missing_s }) => {
                    self.messages.push(format!("gap at {at_s:.2} s: {missing_s:.3} s missing"))
                }
                Msg::Event(LiveEvent::ClockJump { at_s, by_s, what }) => {
                    self.messages.push(format!("clock jump at {at_s:.2} s ({what}, {by_s:+.3} s); samples kept"))
                }
                Msg::Event(LiveEvent::RecognitionStopped(m)) => self.messages.push(format!("recognition stopped: {m}")),
                Msg::Done(r) => {
                    self.finished = true;
                    done = Some(r);
                }
            }
        }
        done
    }

    /// The median latency of the segments decided so far (seconds).
    pub fn median_latency(&self) -> Option<f64> {
        let mut v: Vec<f64> = self.segments.iter().map(|s| s.latency_s).collect();
        if v.is_empty() {
            return None;
        }
        v.sort_by(f64::total_cmp);
        Some(v[v.len() / 2])
    }
}

/// A stream seen on the network, as the Record window lists it.
#[derive(Debug, Clone, PartialEq)]
pub struct StreamSummary {
    /// The stream's name (what `RecordRequest::stream` takes).
    pub name: String,
    /// Its content type (`Glove` for glove drivers and `grasplab stream`).
    pub kind: String,
    /// Channels per sample.
    pub channels: usize,
    /// Nominal rate in Hz (0: irregular).
    pub rate_hz: f64,
    /// The device's source id, when it gives one.
    pub source_id: String,
}

/// A look for streams in a background thread: liblsl's resolve waits its
/// whole time, which the UI thread must not.
pub struct StreamSearch {
    rx: mpsc::Receiver<Result<Vec<StreamSummary>, String>>,
    /// What the search found, once it ended.
    pub result: Option<Result<Vec<StreamSummary>, String>>,
}

impl StreamSearch {
    /// Looks for every stream for `wait_s` seconds.
    pub fn start(wait_s: f64) -> Self {
        let (tx, rx) = mpsc::channel();
        std::thread::spawn(move || {
            let found = Lsl::load().and_then(|lsl| lsl.resolve(None, wait_s)).map_err(|e| e.to_string()).map(|all| {
                all.iter()
                    .map(|i| StreamSummary {
                        name: i.name(),
                        kind: i.kind(),
                        channels: i.channel_count(),
                        rate_hz: i.nominal_rate(),
                        source_id: i.source_id(),
                    })
                    .collect()
            });
            let _ = tx.send(found);
        });
        Self { rx, result: None }
    }

    /// Whether the search has ended (its result is then in `result`).
    pub fn poll(&mut self) -> bool {
        if self.result.is_none() {
            if let Ok(r) = self.rx.try_recv() {
                self.result = Some(r);
            }
        }
        self.result.is_some()
    }
}

/// A label set drawn as `grasplab record` draws it: the `k` grasps `user`
/// has recorded least (ties at random), from the grasps the session's
/// transcriptions show (every grasp class of the session when none do).
pub fn drawn_labels(session: &Session, user: &str, k: usize, seed: u64) -> Result<Vec<String>, String> {
    use rand::SeedableRng;
    let shown = crate::pipeline::task::TrainedClasses::from_labels(
        &session.inventory,
        session.demonstrations.iter().flat_map(|d| d.transcription.iter()),
    )
    .grasps;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    live::label_set(session, user, &[], &shown, k, &mut rng).map_err(|e| e.to_string())
}

fn run(
    session: &Session,
    req: &RecordRequest,
    stop: &AtomicBool,
    tx: &mpsc::Sender<Msg>,
) -> anyhow::Result<DemoImport> {
    let lsl = Lsl::load()?;
    let found = if req.stream.trim().is_empty() {
        let all = lsl.resolve(None, req.wait_s)?;
        let gloves: Vec<usize> = (0..all.len()).filter(|&i| all[i].kind() == live::STREAM_TYPE).collect();
        let pick = if gloves.len() == 1 { gloves[0] } else { 0 };
        if all.is_empty() || (gloves.len() != 1 && all.len() != 1) {
            anyhow::bail!("{} streams are visible: type the stream's name", all.len());
        }
        all.into_iter().nth(pick)
    } else {
        lsl.resolve(Some(("name", req.stream.trim())), req.wait_s)?.into_iter().next()
    };
    let info = found
        .ok_or_else(|| anyhow::anyhow!("no LSL stream named {:?} appeared within {} s", req.stream, req.wait_s))?;
    let inlet = info.inlet(360)?;
    let full = inlet.full_info(5.0)?;
    let map = ChannelMap::new(&session.profile, &full.name(), full.channel_count(), &live::stream_channels(&full))?;
    let _ = tx.send(Msg::Started(map.note.clone()));
    let rate = full.nominal_rate();
    let period = if rate > 0.0 { 1.0 / rate } else { 1.0 / session.profile.frame_rate_hz };
    let models = OnlineModels::newest(session, &req.user)?;
    match &models {
        Some(m) => {
            let _ = tx.send(Msg::Started(format!("recognising online with {:?}", m.tm.name)));
        }
        None => {
            let _ = tx.send(Msg::Started("no model set: recording without recognition".into()));
        }
    }
    let models = match req.margin {
        Some(g) => models.map(|m| m.with_margin(g)),
        None => models,
    };
    let recognizer = match &models {
        Some(m) => Some(m.recognizer(period)?),
        None => None,
    };
    inlet.open(5.0)?;
    let cfg = RecordConfig { seconds: None, idle_timeout_s: 3.0, period };
    let mut on_event = |e: &LiveEvent| {
        let _ = tx.send(Msg::Event(e.clone()));
    };
    let cap = live::record(&lsl, &inlet, &map, recognizer, &cfg, stop, &mut on_event)?;
    if cap.timestamps.is_empty() {
        anyhow::bail!("no sample arrived: nothing recorded");
    }
    let id = live::new_id(session, &req.user);
    let demo =
        live::to_demonstration(session, &cap, &id, &req.user, &req.labels, models.as_ref().map(|m| m.tm.name.as_str()));
    let new_users = live::new_users(session, &req.user);
    let gaps = GapReport::of(&demo.timestamps, &GapParams::default());
    let notes = vec![format!("{id}: {} frames, {:.2} s, {}", demo.frame_count(), demo.duration(), gaps.summary())];
    Ok(DemoImport {
        demos: vec![demo],
        splits: vec![SplitJoin::None],
        gaps: vec![gaps],
        new_users,
        notes,
        warnings: Vec::new(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::DeviceProfile;

    /// The drawn set has the asked size, only grasps, and favours the grasps
    /// the user has recorded least.
    #[test]
    fn a_drawn_label_set_takes_the_grasps_the_user_has_least() {
        let s = crate::sim::simulate_session(
            &crate::sim::CorpusConfig {
                users: 1,
                demos_per_user: 6,
                train_per_user: 3,
                ..crate::sim::CorpusConfig::thesis(2)
            },
            "d",
        )
        .expect("simulate");
        let user = s.users[0].id.clone();
        let set = drawn_labels(&s, &user, 3, 7).expect("drawn");
        assert_eq!(set.len(), 3);
        let count = |g: &str| {
            s.demonstrations
                .iter()
                .filter(|d| d.user == user)
                .flat_map(|d| &d.transcription)
                .filter(|l| *l == g)
                .count()
        };
        let shown = crate::pipeline::task::TrainedClasses::from_labels(
            &s.inventory,
            s.demonstrations.iter().flat_map(|d| d.transcription.iter()),
        )
        .grasps;
        let most_in_set = set.iter().map(|g| count(g)).max().expect("three");
        let fewer_left_out = shown.iter().filter(|g| !set.contains(g)).any(|g| count(g) < most_in_set);
        assert!(!fewer_left_out, "{set:?} leaves out a grasp recorded less often");
        for g in &set {
            assert!(shown.contains(g), "{g} is not a grasp the session shows");
        }
    }

    /// "Find streams" lists an outlet with its name, type, channels and
    /// rate (needs liblsl; skipped without it unless GRASPLAB_REQUIRE_LSL).
    #[test]
    fn a_search_lists_a_published_stream() {
        let lsl = match Lsl::load() {
            Ok(l) => l,
            Err(e) => {
                assert!(std::env::var_os("GRASPLAB_REQUIRE_LSL").is_none(), "liblsl is required here: {e}");
                eprintln!("skipped: {e}");
                return;
            }
        };
        let profile = crate::data::DeviceProfile::cyberglove18_tactile16();
        let name = format!("grasplab-search-test-{}", std::process::id());
        let outlet =
            live::publish(&lsl, &profile, &name, 100.0, "search-test").expect("publish").outlet().expect("outlet");
        let mut search = StreamSearch::start(1.5);
        let t0 = std::time::Instant::now();
        while !search.poll() {
            assert!(t0.elapsed().as_secs() < 30, "the search never ended");
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
        let found = search.result.clone().expect("ended").expect("searched");
        let ours = found.iter().find(|s| s.name == name).unwrap_or_else(|| panic!("{name} not in {found:?}"));
        assert_eq!((ours.kind.as_str(), ours.channels), (live::STREAM_TYPE, profile.channel_count()));
        assert_eq!((ours.rate_hz, ours.source_id.as_str()), (100.0, "search-test"));
        drop(outlet);
    }

    #[test]
    fn a_stream_that_is_not_there_ends_the_recording_with_a_message() {
        let s = Session::new("t", DeviceProfile::cyberglove18_tactile16());
        let req = RecordRequest {
            stream: "no-such-stream-for-the-app".into(),
            user: "U".into(),
            wait_s: 0.3,
            ..Default::default()
        };
        let mut rec = LiveRecording::start(&s, req);
        let t0 = std::time::Instant::now();
        let out = loop {
            if let Some(r) = rec.poll() {
                break r;
            }
            assert!(t0.elapsed().as_secs() < 30, "the recorder never ended");
            std::thread::sleep(std::time::Duration::from_millis(20));
        };
        // With liblsl: no such stream; without: liblsl not found. Never a panic.
        let e = out.err().unwrap_or_default();
        assert!(e.contains("no LSL stream named") || e.contains("liblsl"), "{e}");
        assert!(rec.finished);
    }
}
