//! `grasplab import xdf` on a file written by an independent writer
//! (tests/fixtures/xdf/write_xdf.py: the XDF 1.0 specification with Python's
//! standard library only): three interleaved streams, the glove's channels
//! in another order than the profile's, stamps left out and deduced from
//! the rate, clock offsets that stretch time by 1 %.

mod cli_common;

use cli_common::{grasplab, s};
use grasplab::data::Session;
use std::path::{Path, PathBuf};
use std::process::Command;

fn writer() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/xdf/write_xdf.py")
}

/// Writes the XDF of demonstration `id`; `None` (with a printed reason) without python3.
fn write_xdf(dir: &Path, session: &Session, id: &str) -> Option<PathBuf> {
    let demo = session.demonstration(id).expect("a demonstration");
    let chans: Vec<serde_json::Value> = session
        .profile
        .channels
        .iter()
        .map(|c| serde_json::json!({"label": c.name, "unit": "counts", "type": "glove"}))
        .collect();
    let samples: Vec<Vec<f64>> = demo.raw.frames().map(<[f64]>::to_vec).collect();
    let input = dir.join("in.json");
    let v = serde_json::json!({"channels": chans, "rate": session.profile.frame_rate_hz, "samples": samples});
    std::fs::write(&input, serde_json::to_vec(&v).expect("json")).expect("written");
    let out = dir.join("take 1.xdf");
    match Command::new("python3").arg(writer()).arg(&input).arg(&out).status() {
        Ok(st) if st.success() => Some(out),
        Ok(st) => panic!("the XDF writer failed: {st}"),
        Err(e) => {
            eprintln!("skipped: python3 does not run ({e})");
            None
        }
    }
}

#[test]
fn an_xdf_file_imports_its_glove_stream_through_the_profile_with_clock_offsets() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let dir = tmp.path().join("s");
    let r = grasplab(["simulate", "--out", &s(&dir), "--users", "1", "--demos", "2", "--train", "1"]);
    assert!(r.ok, "{}", r.stderr);
    let session = Session::load(&dir).expect("loads");
    let Some(xdf) = write_xdf(tmp.path(), &session, "u1_d000") else { return };
    let sent = session.demonstration("u1_d000").expect("a demonstration").clone();

    let r = grasplab(["import", "xdf", &s(&xdf), "--session", &s(&dir), "--user", "Anna", "--label", "PoS,Lat,Tip"]);
    assert!(r.ok, "{}\n{}", r.stdout, r.stderr);
    assert!(r.stdout.contains("by label (in another order)"), "{}", r.stdout);
    assert!(r.stdout.contains("skipped: stream \"markers\" holds text"), "{}", r.stdout);
    assert!(r.stdout.contains("skipped: stream \"eeg\" has 3 channels"), "{}", r.stdout);
    assert!(r.stdout.contains("2 clock offsets applied"), "{}", r.stdout);
    assert!(r.stdout.contains("imported 1 demonstrations"), "{}", r.stdout);

    let after = Session::load(&dir).expect("loads");
    let got = after.demonstration("take_1").expect("the file's name, made safe, is the id");
    assert_eq!(got.user, "Anna");
    assert!(after.user("Anna").is_some());
    assert_eq!(got.transcription, ["PoS", "RLS", "Lat", "RLS", "Tip", "RLS"]);
    // The samples, back in the profile's order, bit for bit.
    assert_eq!(got.raw, sent.raw);
    // Stamps 100 + k/rate with offsets 0 at 100 s and 0.1 at 110 s: time
    // runs 1 % faster up to 110 s, then the offset holds.
    let rate = session.profile.frame_rate_hz;
    for k in [0usize, 1, 10, 11, 500, 999, got.frame_count() - 1] {
        let t = k as f64 / rate;
        let want = if t <= 10.0 { t * 1.01 } else { t + 0.1 };
        assert!((got.timestamps[k] - want).abs() < 1e-6, "frame {k}: {} vs {want}", got.timestamps[k]);
    }

    // Asked for by name, a stream that does not fit is an error, and nothing is added.
    let r = grasplab(["import", "xdf", &s(&xdf), "--session", &s(&dir), "--user", "Anna", "--stream", "eeg"]);
    assert!(!r.ok);
    assert!(r.stderr.contains("\"eeg\" has 3 channels"), "{}", r.stderr);
    // The same file again: the id is taken.
    let r = grasplab(["import", "xdf", &s(&xdf), "--session", &s(&dir), "--user", "Anna"]);
    assert!(!r.ok && r.stderr.contains("already has a demonstration \"take_1\""), "{}", r.stderr);
    // A damaged file names itself and the byte.
    let bytes = std::fs::read(&xdf).expect("read");
    let cut = tmp.path().join("cut.xdf");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).expect("written");
    let r = grasplab(["import", "xdf", &s(&cut), "--session", &s(&dir), "--user", "Anna", "--id", "x"]);
    assert!(!r.ok);
    assert!(r.stderr.contains("cut.xdf") && r.stderr.contains("byte"), "{}", r.stderr);
    assert_eq!(Session::load(&dir).expect("loads").demonstrations.len(), 3);
}
