//! Live capture over LSL with an independent peer: a pylsl outlet
//! (tests/fixtures/lsl/outlet.py) streams a recording, `grasplab record`
//! captures it; the recorded samples must equal those sent and the online
//! hypothesis `grasplab recognize` on the saved demonstration. Also
//! grasplab's own outlet (`grasplab stream`) into `grasplab record`, and the
//! bad inputs: another channel count, a stream that stops, a clock jump.
//!
//! They need python3 with pylsl (its wheel ships liblsl, which grasplab
//! loads). `.ci/run` installs it; elsewhere they skip with the reason,
//! unless GRASPLAB_REQUIRE_LSL is set.

mod cli_common;

use cli_common::{grasplab, s};
use grasplab::data::{Demonstration, Session};
use grasplab::model::train::Control;
use grasplab::model::TopologyConfig;
use grasplab::pipeline::{self, TrainSpec};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

/// Whether pylsl can be imported; prints why not.
fn pylsl_present() -> bool {
    let ok = Command::new("python3")
        .args(["-c", "import pylsl; pylsl.library_version()"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .map(|s| s.success())
        .unwrap_or(false);
    if !ok {
        assert!(
            std::env::var_os("GRASPLAB_REQUIRE_LSL").is_none(),
            "GRASPLAB_REQUIRE_LSL is set but python3 cannot import pylsl"
        );
        eprintln!("skipped: python3 cannot import pylsl (pip install pylsl==1.18.6; .ci/run does)");
    }
    ok
}

fn peer_script() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/lsl/outlet.py")
}

/// A simulated session with a model set of the thesis's system (features
/// that need only the past), small and quick.
fn session_with_models(dir: &Path) -> Session {
    let r = grasplab(["simulate", "--out", &s(dir), "--users", "1", "--demos", "6", "--train", "4"]);
    assert!(r.ok, "{}", r.stderr);
    let mut session = Session::load(dir).expect("the simulated session loads");
    let mut spec = TrainSpec::thesis();
    spec.topologies = TopologyConfig::with_states(3);
    spec.iterations = 2;
    spec.tune_penalty = false;
    spec.decode.insertion_penalty = -50.0;
    let train: Vec<&Demonstration> = session.train_demos();
    let (tm, _) = pipeline::train(&session, &train, &spec, "live", &Control { progress: None, cancel: None })
        .expect("training runs");
    session.model_sets.push(tm.to_record().expect("a record"));
    session.save(dir).expect("saved");
    Session::load(dir).expect("reloads")
}

/// Writes a demonstration for the peer (channels as labelled by the profile).
fn write_peer_input(session: &Session, demo: &Demonstration, path: &Path, channels: Option<usize>) {
    let n = channels.unwrap_or(session.profile.channel_count());
    let chans: Vec<serde_json::Value> = (0..n)
        .map(|c| {
            let name = session.profile.channels.get(c).map_or_else(|| format!("extra{c}"), |ch| ch.name.clone());
            serde_json::json!({"label": name, "unit": "counts", "type": "glove"})
        })
        .collect();
    let samples: Vec<Vec<f64>> =
        demo.raw.frames().map(|f| (0..n).map(|c| f.get(c).copied().unwrap_or(0.5)).collect()).collect();
    let v = serde_json::json!({
        "channels": chans,
        "rate": session.profile.frame_rate_hz,
        "timestamps": demo.timestamps,
        "samples": samples,
    });
    std::fs::write(path, serde_json::to_vec(&v).expect("json")).expect("written");
}

fn start_peer(input: &Path, name: &str, extra: &[&str]) -> Child {
    Command::new("python3")
        .arg(peer_script())
        .arg(input)
        .args(["--name", name, "--speed", "10"])
        .args(extra)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("python3 starts")
}

fn finish_peer(child: Child) -> String {
    let out = child.wait_with_output().expect("the peer ends");
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(out.status.success(), "peer: {text} {}", String::from_utf8_lossy(&out.stderr));
    text
}

fn unique(tag: &str) -> String {
    format!("grasplab-test-{tag}-{}", std::process::id())
}

fn saved(dir: &Path, id: &str) -> Demonstration {
    let session = Session::load(dir).expect("the session loads");
    session.demonstration(id).cloned().unwrap_or_else(|| panic!("no {id} saved"))
}

/// The line `recognize` prints for a demonstration, without its id.
fn recognized(dir: &Path, id: &str) -> String {
    let r = grasplab(["recognize", "--session", &s(dir), "--models", "live", "--split", "all", "--dry-run"]);
    assert!(r.ok, "{}", r.stderr);
    let prefix = format!("{id}: ");
    r.stdout
        .lines()
        .find_map(|l| l.strip_prefix(&prefix))
        .unwrap_or_else(|| panic!("recognize printed no line for {id}: {}", r.stdout))
        .to_string()
}

fn online_line(stdout: &str) -> String {
    stdout
        .lines()
        .find_map(|l| l.strip_prefix("online: "))
        .unwrap_or_else(|| panic!("record printed no online hypothesis: {stdout}"))
        .to_string()
}

#[test]
fn a_pylsl_outlet_is_recorded_sample_for_sample_and_online_equals_offline() {
    if !pylsl_present() {
        return;
    }
    let tmp = tempfile::tempdir().expect("tempdir");
    let dir = tmp.path().join("s");
    let session = session_with_models(&dir);
    let sent = session.demonstration("u1_d004").expect("a demonstration").clone();
    let input = tmp.path().join("peer.json");
    write_peer_input(&session, &sent, &input, None);
    let name = unique("equal");
    let peer = start_peer(&input, &name, &[]);
    let r = grasplab([
        "record",
        "--session",
        &s(&dir),
        "--user",
        "User1",
        "--stream",
        &name,
        "--label",
        "PoS,Lat,Tip",
        "--quiet",
        "--id",
        "live1",
    ]);
    let peer_out = finish_peer(peer);
    assert!(r.ok, "{}\n{}", r.stdout, r.stderr);
    assert!(peer_out.contains(&format!("sent {}", sent.frame_count())), "{peer_out}");
    assert!(r.stdout.contains("matched to the profile"), "{}", r.stdout);
    assert!(r.stdout.contains("perform: PoS, Lat, Tip"), "{}", r.stdout);
    assert!(r.stdout.contains("segment "), "no segment printed live: {}", r.stdout);
    assert!(r.stdout.contains("saved live1"), "{}", r.stdout);
    let got = saved(&dir, "live1");
    // Exactly the samples sent, in order, as doubles bit for bit.
    assert_eq!(got.frame_count(), sent.frame_count());
    assert_eq!(got.raw, sent.raw);
    assert_eq!(got.transcription, ["PoS", "RLS", "Lat", "RLS", "Tip", "RLS"]);
    assert_eq!(got.user, "User1");
    // Stamps relative to the first sample, at ten times the pace (within
    // 0.1 ms: liblsl's clock-offset estimate, re-measured every second, may
    // move by microseconds even on one machine).
    let t0 = sent.timestamps[0];
    for (a, b) in got.timestamps.iter().zip(&sent.timestamps) {
        assert!((a - (b - t0) / 10.0).abs() < 1e-4, "{a} vs {}", (b - t0) / 10.0);
    }
    // The online hypothesis is what recognize gives on the saved recording,
    // and is saved with it (to accept as the reference or correct).
    assert!(r.stdout.contains("recognize on the saved recording gives the same segments"), "{}", r.stdout);
    assert_eq!(got.hypothesis.as_ref().map(|h| h.model_set.as_str()), Some("live"));
    assert_eq!(online_line(&r.stdout), recognized(&dir, "live1"));
}

#[test]
fn grasplab_stream_is_recorded_by_grasplab_record() {
    if !pylsl_present() {
        return;
    }
    let tmp = tempfile::tempdir().expect("tempdir");
    let dir = tmp.path().join("s");
    let session = session_with_models(&dir);
    let sent = session.demonstration("u1_d001").expect("a demonstration").clone();
    let name = unique("own");
    let mut outlet = Command::new(env!("CARGO_BIN_EXE_grasplab"))
        .args(["stream", "--session", &s(&dir), "--demo", "u1_d001", "--rate", "10", "--name", &name])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("grasplab stream starts");
    let r = grasplab(["record", "--session", &s(&dir), "--user", "User9", "--stream", &name, "--quiet", "--seed", "1"]);
    let status = outlet.wait().expect("stream ends");
    assert!(status.success());
    assert!(r.ok, "{}\n{}", r.stdout, r.stderr);
    let id = "User9_live_1";
    let got = saved(&dir, id);
    assert_eq!(got.raw, sent.raw);
    // A drawn, balanced label set: three different grasps.
    let grasps: Vec<&String> = got.transcription.iter().step_by(2).collect();
    assert_eq!(grasps.len(), 3, "{:?}", got.transcription);
    assert!(grasps[0] != grasps[1] && grasps[1] != grasps[2] && grasps[0] != grasps[2]);
    // The new user joined the session.
    assert!(Session::load(&dir).expect("loads").user("User9").is_some());
    assert_eq!(online_line(&r.stdout), recognized(&dir, id));
}

#[test]
fn another_channel_count_is_refused_with_a_clear_message() {
    if !pylsl_present() {
        return;
    }
    let tmp = tempfile::tempdir().expect("tempdir");
    let dir = tmp.path().join("s");
    let session = session_with_models(&dir);
    let demo = session.demonstration("u1_d000").expect("a demonstration").clone();
    let input = tmp.path().join("peer.json");
    write_peer_input(&session, &demo, &input, Some(20));
    let name = unique("count");
    let mut peer = start_peer(&input, &name, &["--wait", "5"]);
    let r = grasplab(["record", "--session", &s(&dir), "--user", "User1", "--stream", &name, "--quiet"]);
    let _ = peer.kill();
    let _ = peer.wait();
    assert!(!r.ok);
    assert!(r.stderr.contains("has 20 channels") && r.stderr.contains("34"), "{}", r.stderr);
    assert!(Session::load(&dir).expect("loads").demonstrations.len() == 6, "nothing may be saved");
}

#[test]
fn a_stream_that_stops_keeps_what_came_and_a_clock_jump_is_reported_and_kept() {
    if !pylsl_present() {
        return;
    }
    let tmp = tempfile::tempdir().expect("tempdir");
    let dir = tmp.path().join("s");
    let session = session_with_models(&dir);
    let demo = session.demonstration("u1_d002").expect("a demonstration").clone();
    let input = tmp.path().join("peer.json");
    write_peer_input(&session, &demo, &input, None);

    let name = unique("stops");
    let peer = start_peer(&input, &name, &["--stop-after", "400"]);
    let r = grasplab(["record", "--session", &s(&dir), "--user", "User1", "--stream", &name, "--quiet", "--id", "cut"]);
    finish_peer(peer);
    assert!(r.ok, "{}\n{}", r.stdout, r.stderr);
    assert!(r.stdout.contains("the stream stopped after"), "{}", r.stdout);
    let got = saved(&dir, "cut");
    assert_eq!(got.frame_count(), 400);
    assert_eq!(got.raw.data[..], demo.raw.data[..400 * demo.raw.channels]);

    let name = unique("jump");
    let peer = start_peer(&input, &name, &["--jump-at", "300", "--jump-by", "-0.5"]);
    let r =
        grasplab(["record", "--session", &s(&dir), "--user", "User1", "--stream", &name, "--quiet", "--id", "jump"]);
    finish_peer(peer);
    assert!(r.ok, "{}\n{}", r.stdout, r.stderr);
    assert!(r.stdout.contains("clock jump at"), "{}", r.stdout);
    assert!(r.stdout.contains("1 clock jump"), "{}", r.stdout);
    let got = saved(&dir, "jump");
    assert_eq!(got.raw, demo.raw, "every sample is kept");
    assert!(got.timestamps.windows(2).all(|w| w[1] >= w[0]), "time keeps rising");
}

#[test]
fn without_a_stream_record_says_so() {
    if !pylsl_present() {
        return;
    }
    let tmp = tempfile::tempdir().expect("tempdir");
    let dir = tmp.path().join("s");
    session_with_models(&dir);
    let r = grasplab([
        "record",
        "--session",
        &s(&dir),
        "--user",
        "User1",
        "--stream",
        "no-such-stream-here",
        "--wait",
        "0.5",
    ]);
    assert!(!r.ok);
    assert!(r.stderr.contains("no LSL stream with name"), "{}", r.stderr);
}

#[test]
fn a_missing_liblsl_names_what_was_tried() {
    // No pylsl needed: the library is looked for at a path that is not there.
    let tmp = tempfile::tempdir().expect("tempdir");
    let dir = tmp.path().join("s");
    let r = grasplab(["simulate", "--out", &s(&dir), "--users", "1", "--demos", "2", "--train", "1"]);
    assert!(r.ok, "{}", r.stderr);
    let out = Command::new(env!("CARGO_BIN_EXE_grasplab"))
        .args(["stream", "--session", &s(&dir), "--demo", "u1_d000", "--rate", "1000", "--no-wait"])
        .env("GRASPLAB_LIBLSL", tmp.path().join("nothing/liblsl.so"))
        .env("PATH", "/nonexistent")
        .env("HOME", tmp.path())
        .output()
        .expect("runs");
    let err = String::from_utf8_lossy(&out.stderr);
    if out.status.success() {
        // liblsl is installed system-wide here: nothing to check.
        return;
    }
    assert!(err.contains("liblsl") && err.contains("GRASPLAB_LIBLSL") && err.contains("nothing/liblsl.so"), "{err}");
    assert!(err.contains("pylsl"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn bench_live_streams_a_few_seconds_without_losing_a_sample() {
    if !pylsl_present() {
        return;
    }
    let r = grasplab(["bench", "live", "--minutes", "0.05"]);
    assert!(r.ok, "{}\n{}", r.stdout, r.stderr);
    assert!(r.stdout.contains(": 0 lost, 0 gaps, 0 clock jumps"), "{}", r.stdout);
    assert!(
        r.stdout.contains("online segment latency: median") || r.stdout.contains("no segment was decided"),
        "{}",
        r.stdout
    );
    assert!(r.stdout.contains("(identical)"), "without a latency bound online equals batch: {}", r.stdout);
}

/// `bench live --offline` needs no liblsl: the decision latency in stream
/// time, and the online hypothesis against the batch decoder's; a margin
/// wider than any score gap changes nothing.
#[test]
fn bench_live_offline_times_decisions_without_lsl() {
    for extra in [&[][..], &["--margin", "1e12"][..]] {
        let mut args = vec!["bench", "live", "--offline", "--minutes", "0.3"];
        args.extend_from_slice(extra);
        let r = grasplab(args);
        assert!(r.ok, "{}\n{}", r.stdout, r.stderr);
        assert!(r.stdout.contains("decision latency (stream time, no transport): median"), "{}", r.stdout);
        assert!(r.stdout.contains("(identical)"), "{extra:?}: {}", r.stdout);
    }
}
