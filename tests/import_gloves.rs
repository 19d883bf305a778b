//! Any glove's data in (project issue 17, items 1, 3, 4b and 5), end to end
//! through the binary: every shipped profile and mapping imports a file in its
//! vendor's layout (`tests/fixtures/gloves/`, written by hand, not simulated),
//! gaps are reported with the right numbers, `--resample` leaves long gaps
//! absent, a labels manifest imports per-grasp files joined with `--concat`,
//! `grasplab calibrate` stores a rest posture, and every bad input is refused
//! with its file and place, leaving the session byte for byte as it was.

mod cli_common;
use cli_common::{asset, fixture_in, grasplab, s, snapshot, Run};

use grasplab::data::{Calibration, DeviceProfile, Session};
use grasplab::formats::csv_import::CsvMapping;
use std::path::{Path, PathBuf};

fn glove(name: &str) -> PathBuf {
    fixture_in("gloves", name)
}

/// `import csv --new-session` of one file; returns the loaded session.
fn import_new(dir: &Path, mapping: &str, file: &Path, extra: &[&str]) -> (Session, String) {
    let mut args = vec!["--user", "U1"];
    args.extend_from_slice(extra);
    let file = s(file);
    args.push(&file);
    let r = new_session(&asset(&format!("mappings/{mapping}.json")), dir, &args);
    assert!(r.ok, "{mapping}: {}", r.stderr);
    (Session::load(dir).expect("loads"), r.stdout)
}

/// `import csv --new-session --mapping MAPPING --session DIR`, then `rest`.
fn new_session(mapping: &Path, dir: &Path, rest: &[&str]) -> Run {
    let (mapping, dir) = (s(mapping), s(dir));
    let mut args = vec!["import", "csv", "--new-session", "--mapping", &mapping, "--session", &dir];
    args.extend_from_slice(rest);
    grasplab(&args)
}

/// `calibrate --session DIR --user USER`, then `rest`.
fn calibrate(dir: &Path, user: &str, rest: &[&str]) -> Run {
    let dir = s(dir);
    let mut args = vec!["calibrate", "--session", &dir, "--user", user];
    args.extend_from_slice(rest);
    grasplab(&args)
}

/// The calibrated value of channel `name` at frame `t` of the session's only
/// demonstration, with the user's (nominal) calibration.
fn value(session: &Session, name: &str, t: usize) -> f64 {
    let d = &session.demonstrations[0];
    let c = session.profile.index_of(name).unwrap_or_else(|| panic!("no channel {name}"));
    let cal = session.calibration_for(&d.user);
    cal.value(&session.profile, c, d.raw.get(t, c).expect("frame")).expect("value")
}

#[test]
fn every_shipped_profile_validates_says_where_its_layout_comes_from_and_fits_its_mapping() {
    let mut profiles = 0;
    for e in std::fs::read_dir(asset("profiles")).expect("profiles folder") {
        let path = e.expect("entry").path();
        let p = DeviceProfile::load(&path).unwrap_or_else(|e| panic!("{e}"));
        assert!(p.warnings().is_empty(), "{}: {:?}", path.display(), p.warnings());
        let d = p.description.to_lowercase();
        assert!(d.contains("layout") || d.contains("thesis"), "{}: say where the layout comes from", path.display());
        profiles += 1;
    }
    assert!(profiles >= 7, "{profiles} profiles");
    for e in std::fs::read_dir(asset("mappings")).expect("mappings folder") {
        let path = e.expect("entry").path();
        let m = CsvMapping::load(&path).unwrap_or_else(|e| panic!("{e}"));
        let p = match m.profile_path(&path) {
            Some(pp) => DeviceProfile::load(&pp).unwrap_or_else(|e| panic!("{e}")),
            None => DeviceProfile::cyberglove18_tactile16(),
        };
        m.check(&p).unwrap_or_else(|e| panic!("{e}"));
        assert!(!m.description.is_empty(), "{}", path.display());
    }
}

#[test]
fn old_profiles_and_sessions_keep_loading() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for f in ["cyberglove18_tactile16.json", "cyberglove22.json"] {
        let p = DeviceProfile::load(&root.join("tests/fuzz_corpus/profile").join(f)).expect("old profile loads");
        assert!(p.channel_count() >= 22);
    }
    // The old 22-sensor profile drew each DIJ at its PIJ: allowed, with a note.
    let old = DeviceProfile::load(&root.join("tests/fuzz_corpus/profile/cyberglove22.json")).expect("loads");
    let w = old.warnings();
    assert_eq!(w.len(), 4, "{w:?}");
    assert!(w[0].contains("\"index_pij\", \"index_dij\" all drive DOF index_pij"), "{w:?}");
    let sample = Session::load(&root.join("sessions/sample")).expect("the sample session loads");
    assert_eq!(sample.profile, DeviceProfile::cyberglove18_tactile16());
}

#[test]
fn manus_angles_import_in_degrees_with_per_finger_abduction_and_distal_joints() {
    let tmp = tempfile::tempdir().expect("temp dir");
    let dir = tmp.path().join("manus");
    let (session, out) = import_new(&dir, "manus_ergonomics", &glove("manus_ergonomics.csv"), &[]);
    assert!(out.contains("manus_ergonomics: 24 frames, 0.96 s, median period 41.67 ms, no gaps"), "{out}");
    assert_eq!(session.profile.name, "manus_ergonomics");
    // Degrees as exported, the last row is the grip.
    assert!((value(&session, "index_mcp_flex", 23) - 63.9535).abs() < 1e-9);
    assert!((value(&session, "pinkie_dip_flex", 0) - 1.72668).abs() < 1e-9);
    assert!((value(&session, "pinkie_mcp_spread", 0) + 17.7503).abs() < 1e-9);
    let p = &session.profile;
    assert_eq!(p.used_angle_channels().len(), 20);
    assert!(p.pad_channels().is_empty());
}

#[test]
fn cyberglove_5dt_stretchsense_and_xist_files_import_through_their_mappings() {
    let tmp = tempfile::tempdir().expect("temp dir");
    let (s18, out) = import_new(&tmp.path().join("cg18"), "cyberglove18", &glove("cyberglove18.csv"), &[]);
    assert!(out.contains("cyberglove18: 30 frames, 0.29 s, median period 10.00 ms, no gaps"), "{out}");
    // 8-bit counts at 0.5 deg per count from the nominal zero of 40 counts.
    assert!((value(&s18, "index_mpj", 29) - 75.0).abs() < 1e-9);

    let (s5, out) =
        import_new(&tmp.path().join("5dt"), "5dt_data_glove_14_ultra", &glove("5dt_data_glove_14_ultra.csv"), &[]);
    assert!(out.contains("5dt_data_glove_14_ultra: 30 frames, 0.48 s, median period 17.00 ms, no gaps"), "{out}");
    assert_eq!(s5.profile.used_angle_channels().len(), 14);
    let raw = s5.demonstrations[0].raw.get(0, 0).expect("thumb near");
    assert!((value(&s5, "thumb_near", 0) - raw * 90.0 / 4095.0).abs() < 1e-3);

    let (ss, out) =
        import_new(&tmp.path().join("ss"), "stretchsense_mocap_pro", &glove("stretchsense_mocap_pro.csv"), &[]);
    assert!(out.contains("stretchsense_mocap_pro: 30 frames"), "{out}");
    assert!((value(&ss, "index_stretch", 29) - 281.5).abs() < 1e-9);

    let (sx, out) = import_new(&tmp.path().join("xist"), "xist_dataglove", &glove("u1_mug.csv"), &[]);
    assert!(out.contains("u1_mug: 36 frames"), "{out}");
    // Fingertip force sensors are contact channels at the tip anchors, normalised by their range.
    let p = &sx.profile;
    assert_eq!(p.pad_channels().len(), 5);
    assert_eq!(p.channel_of_pad("index_tip"), p.index_of("pressure_index"));
    let f0 = value(&sx, "pressure_index", 0);
    assert!((f0 - 16.0 / 1023.0).abs() < 1e-9, "{f0}");
}

#[test]
fn an_inverted_pressure_sensor_in_radians_glove_normalises_and_converts() {
    let tmp = tempfile::tempdir().expect("temp dir");
    let profile = tmp.path().join("fsr_glove.json");
    std::fs::write(
        &profile,
        r#"{"name": "fsr_glove", "description": "test glove: layout made up for this test", "frame_rate_hz": 50,
        "channels": [
          {"name": "index_flex", "kind": "joint_flexion", "unit": "deg", "raw_unit": "rad", "raw_range": [-2, 1],
           "invert": true, "place": {"type": "joint", "dof": "index_mpj"}},
          {"name": "index_tip", "kind": "pressure", "unit": "fraction", "raw_range": [999, 0],
           "place": {"type": "pad", "anchor": "index_tip"}},
          {"name": "imu_roll", "kind": "imu_orientation", "unit": "deg", "raw_unit": "rad", "raw_range": [-4, 4],
           "place": {"type": "back_of_hand"}},
          {"name": "battery", "kind": "other", "unit": "percent", "raw_unit": "percent", "raw_range": [0, 100], "used": false,
           "place": {"type": "none"}}]}"#,
    )
    .expect("written");
    let mapping = tmp.path().join("fsr_glove_map.json");
    std::fs::write(
        &mapping,
        r#"{"profile": "fsr_glove", "profile_file": "fsr_glove.json", "time": {"column": "t", "unit": "ms"},
        "columns": [{"columns": {"mcp_a": 1, "mcp_b": -1}, "channel": "index_flex"},
                    {"column": "fsr", "channel": "index_tip"},
                    {"column": "roll_deg", "channel": "imu_roll", "unit": "deg"},
                    {"column": "bat", "channel": "battery", "unit": "percent"}]}"#,
    )
    .expect("written");
    let csv = tmp.path().join("take1.csv");
    std::fs::write(
        &csv,
        "t,mcp_a,mcp_b,fsr,roll_deg,bat\n0,0.1,0.1,999,90,80\n20,-0.5,1.0707963,0,45,80\n40,0,0.5,749.25,0,79\n",
    )
    .expect("written");
    let dir = tmp.path().join("sess");
    let r = new_session(&mapping, &dir, &["--user", "U1", &s(&csv)]);
    assert!(r.ok, "{}", r.stderr);
    let session = Session::load(&dir).expect("loads");
    // a - b = -1.5708 rad of a flexion-negative sensor: +90 degrees of flexion.
    assert!((value(&session, "index_flex", 1) - 90.0).abs() < 1e-4);
    assert!(value(&session, "index_flex", 0).abs() < 1e-9);
    // 999 = no contact, 0 = full pressure.
    assert_eq!(value(&session, "index_tip", 0), 0.0);
    assert_eq!(value(&session, "index_tip", 1), 1.0);
    assert!((value(&session, "index_tip", 2) - 0.25).abs() < 1e-12);
    // The mapping's column in degrees into a channel read in radians, calibrated back to degrees.
    assert!((value(&session, "imu_roll", 1) - 45.0).abs() < 1e-9);
    assert!((value(&session, "battery", 2) - 79.0).abs() < 1e-9);
    assert_eq!(session.profile.pad_channels(), vec![1]);
    assert_eq!(session.profile.used_angle_channels(), vec![0]);
    // The nominal calibration is what the session uses without a user calibration.
    assert_eq!(session.calibration_for("U1"), Calibration::nominal(&session.profile));
}

#[test]
fn gaps_are_reported_and_resampling_leaves_long_gaps_absent() {
    let tmp = tempfile::tempdir().expect("temp dir");
    let file = glove("cyberglove22_pauses.csv");
    // 10 ms frames (one skipped at 0.5 s, not a gap), pauses 1.0-1.6 s and 2.6-3.4 s.
    let (session, out) = import_new(&tmp.path().join("a"), "cyberglove22", &file, &[]);
    assert!(
        out.contains(
            "cyberglove22_pauses: 262 frames, 4.00 s, median period 10.00 ms, \
             2 gaps, 1.38 s missing (34.5 % of 4.00 s), longest 0.79 s at 2.60 s"
        ),
        "{out}"
    );
    let report = grasplab::data::GapReport::of(&session.demonstrations[0].timestamps, &Default::default());
    assert_eq!(report.count(), 2);
    assert_eq!(report.gaps[0].before, 99);
    // Resampled to 100 Hz: the skipped frame is interpolated, the pauses stay empty.
    let (session, out) = import_new(&tmp.path().join("b"), "cyberglove22", &file, &["--resample", "100"]);
    assert!(out.contains("263 frames"), "{out}");
    assert!(out.contains("resampled to 100 Hz (138 frames left out in steps longer than 100 ms)"), "{out}");
    let ts = &session.demonstrations[0].timestamps;
    assert!(!ts.iter().any(|&t| t > 1.0 + 1e-9 && t < 1.6 - 1e-9), "a frame inside the first pause");
    assert!(out.contains("2 gaps, 1.38 s missing"), "{out}");
    // A limit above the pauses interpolates across them (the old behaviour).
    let (session, out) =
        import_new(&tmp.path().join("c"), "cyberglove22", &file, &["--resample", "100", "--max-gap-ms", "1000"]);
    assert_eq!(session.demonstrations[0].frame_count(), 401);
    assert!(out.contains("no gaps"), "{out}");
    // A stricter gap factor counts the skipped frame too.
    let (_, out) = import_new(&tmp.path().join("d"), "cyberglove22", &file, &["--gap-factor", "1.5"]);
    assert!(out.contains("3 gaps, 1.39 s missing"), "{out}");
}

/// Copies the X-IST per-grasp files next to a manifest in `dir`.
fn manifest_dir(dir: &Path, manifest_name: &str, manifest: &str) -> PathBuf {
    std::fs::create_dir_all(dir.join("rec")).expect("dir");
    for f in ["u1_mug.csv", "u1_pen.csv", "u2_mug.csv"] {
        std::fs::copy(glove(f), dir.join("rec").join(f)).expect("copied");
    }
    let m = dir.join(manifest_name);
    std::fs::write(&m, manifest).expect("written");
    m
}

#[test]
fn a_manifest_imports_per_grasp_files_joined_into_demonstrations() {
    let tmp = tempfile::tempdir().expect("temp dir");
    let m = manifest_dir(
        tmp.path(),
        "labels.csv",
        "file,user,transcription,split,group\n\
         rec/u1_mug.csv,U1,PoS,train,u1_task\n\
         rec/u1_pen.csv,U1,Tip,train,u1_task\n\
         rec/u2_mug.csv,U2,PoS,test,\n",
    );
    let dir = tmp.path().join("sess");
    let r = new_session(&asset("mappings/xist_dataglove.json"), &dir, &["--manifest", &s(&m), "--concat"]);
    assert!(r.ok, "{}", r.stderr);
    assert!(r.stdout.contains("imported 2 demonstrations"), "{}", r.stdout);
    let session = Session::load(&dir).expect("loads");
    let task = session.demonstration("u1_task").expect("joined demonstration");
    assert_eq!(task.user, "U1");
    assert_eq!(task.transcription, ["PoS", "RLS", "Tip", "RLS"]);
    assert_eq!(task.frame_count(), 72);
    // The second file starts 1 s after the first one's last frame: a gap of the time axis.
    let last_of_first = task.timestamps[35];
    assert!((task.timestamps[36] - last_of_first - 1.0).abs() < 1e-9);
    assert!(r.stdout.contains("u1_task: 72 frames") && r.stdout.contains("1 gap,"), "{}", r.stdout);
    assert!(r.stdout.contains("joined 2 files"), "{}", r.stdout);
    let u2 = session.demonstration("u2_mug").expect("single file");
    assert_eq!(u2.user, "U2");
    assert_eq!(session.split.train, ["u1_task"]);
    assert_eq!(session.split.test, ["u2_mug"]);
    assert!(session.user("U2").is_some());

    // The same manifest as JSON, without --concat and without the release class.
    let tmp2 = tempfile::tempdir().expect("temp dir");
    let m = manifest_dir(
        tmp2.path(),
        "labels.json",
        r#"[{"file": "rec/u1_mug.csv", "user": "U1", "transcription": ["PoS"], "split": "train", "demo": "mug"},
            {"file": "rec/u1_pen.csv", "user": "U1", "transcription": "Tip"}]"#,
    );
    let dir = tmp2.path().join("sess");
    let r = new_session(
        &asset("mappings/xist_dataglove.json"),
        &dir,
        &["--manifest", &s(&m), "--no-release", "--split", "test"],
    );
    assert!(r.ok, "{}", r.stderr);
    let session = Session::load(&dir).expect("loads");
    assert_eq!(session.demonstration("mug").expect("named").transcription, ["PoS"]);
    assert_eq!(session.demonstration("u1_pen").expect("from the file name").transcription, ["Tip"]);
    assert_eq!(session.split.train, ["mug"]);
    assert_eq!(session.split.test, ["u1_pen"]);
}

#[test]
fn calibrate_stores_a_rest_posture_from_a_file_or_from_demo_frames() {
    let tmp = tempfile::tempdir().expect("temp dir");
    let dir = tmp.path().join("manus");
    let (session, _) = import_new(&dir, "manus_ergonomics", &glove("manus_ergonomics.csv"), &[]);
    // The first 7 frames of the recording are the open hand at rest.
    let r = calibrate(&dir, "U1", &["--from-demo", "manus_ergonomics", "--frames", "0-6"]);
    assert!(r.ok, "{}", r.stderr);
    assert!(r.stdout.contains("rest posture of \"U1\""), "{}", r.stdout);
    let after = Session::load(&dir).expect("loads");
    assert!(value(&after, "index_mcp_flex", 0).abs() < 1e-9);
    let grip = value(&after, "index_mcp_flex", 23);
    assert!((grip - (63.9535 - 5.6618)).abs() < 1e-6, "{grip}");
    assert_eq!(after.demonstrations, session.demonstrations);
    // A rest file for a new user.
    let rest = tmp.path().join("rest_u2.csv");
    let text = std::fs::read_to_string(glove("manus_ergonomics.csv")).expect("read");
    let rest_rows: Vec<&str> = text.lines().take(5).collect();
    std::fs::write(&rest, rest_rows.join("\n") + "\n").expect("written");
    let r =
        calibrate(&dir, "U2", &["--rest-file", &s(&rest), "--mapping", &s(&asset("mappings/manus_ergonomics.json"))]);
    assert!(r.ok, "{}", r.stderr);
    let after = Session::load(&dir).expect("loads");
    let cal = after.user("U2").and_then(|u| u.calibration.clone()).expect("stored");
    assert_eq!(cal.rest.as_ref().map(Vec::len), Some(20));
    // Frames past the end: refused, nothing written.
    let before = snapshot(&dir);
    let r = calibrate(&dir, "U1", &["--from-demo", "manus_ergonomics", "--frames", "10-99"]);
    assert!(!r.ok);
    assert!(r.stderr.contains("frames 10-99 go past its last frame 23"), "{}", r.stderr);
    assert_eq!(snapshot(&dir), before);
}

#[test]
fn bad_input_names_its_file_and_place_and_changes_nothing() {
    let tmp = tempfile::tempdir().expect("temp dir");
    let dir = tmp.path().join("sess");
    import_new(&dir, "xist_dataglove", &glove("u1_mug.csv"), &[]);
    let before = snapshot(&dir);
    let xist = s(&asset("mappings/xist_dataglove.json"));
    let sess = s(&dir);
    let run = |args: &[&str]| {
        let mut all = vec!["import", "csv", "--session", &sess];
        all.extend_from_slice(args);
        let r = grasplab(&all);
        assert!(!r.ok, "{args:?} should fail");
        assert_eq!(snapshot(&dir), before, "{args:?} changed the session");
        r.stderr
    };
    // A mapping for another glove.
    let e = run(&[
        "--mapping",
        &s(&asset("mappings/manus_ergonomics.json")),
        "--user",
        "U1",
        &s(&glove("manus_ergonomics.csv")),
    ]);
    assert!(e.contains("the mapping is for profile \"manus_ergonomics\", the session's is \"xist_dataglove\""), "{e}");
    // Manifests: a missing file, an unknown column, a label the session does not know.
    let m =
        manifest_dir(tmp.path(), "m1.csv", "file,user,transcription\nrec/u1_pen.csv,U1,Tip\nrec/nothing.csv,U1,PoS\n");
    let e = run(&["--mapping", &xist, "--manifest", &s(&m)]);
    assert!(e.contains(&format!("{}:3: file \"rec/nothing.csv\" does not exist", m.display())), "{e}");
    let m = manifest_dir(tmp.path(), "m2.csv", "file,person,transcription\nrec/u1_pen.csv,U1,Tip\n");
    let e = run(&["--mapping", &xist, "--manifest", &s(&m)]);
    assert!(e.contains(&format!("{}:1: unknown column \"person\"", m.display())), "{e}");
    let m =
        manifest_dir(tmp.path(), "m3.csv", "file,user,transcription\nrec/u1_pen.csv,U1,Tip\nrec/u2_mug.csv,U2,Mug\n");
    let e = run(&["--mapping", &xist, "--manifest", &s(&m)]);
    assert!(e.contains(&format!("{}:3: label \"Mug\" is not a grasp of the session", m.display())), "{e}");
    let m =
        manifest_dir(tmp.path(), "m4.json", r#"[{"file": "rec/u1_pen.csv", "user": "U1", "transcriptions": "Tip"}]"#);
    let e = run(&["--mapping", &xist, "--manifest", &s(&m)]);
    assert!(e.contains(&format!("{}:1:", m.display())) && e.contains("unknown field `transcriptions`"), "{e}");
    // A group of two users.
    let m = manifest_dir(
        tmp.path(),
        "m5.csv",
        "file,user,transcription,group\nrec/u1_pen.csv,U1,Tip,g\nrec/u2_mug.csv,U2,PoS,g\n",
    );
    let e = run(&["--mapping", &xist, "--manifest", &s(&m), "--concat"]);
    assert!(e.contains(&format!("{}:3: group \"g\" is by user \"U1\"", m.display())), "{e}");
    // A recording in which no time passes.
    let frozen = tmp.path().join("frozen.csv");
    let row = std::fs::read_to_string(glove("u1_pen.csv")).expect("read").lines().next().expect("row").to_string();
    std::fs::write(&frozen, format!("{row}\n{row}\n{row}\n")).expect("written");
    let e = run(&["--mapping", &xist, "--user", "U1", &s(&frozen)]);
    assert!(e.contains(&format!("{}: no time passes in the recording (3 rows", frozen.display())), "{e}");
    // A bad cell in the second file of a manifest: the first is not imported either.
    let bad = tmp.path().join("rec/bad.csv");
    let mut text = std::fs::read_to_string(glove("u1_pen.csv")).expect("read");
    text = text.replacen(",120,", ",12O,", 1);
    std::fs::create_dir_all(tmp.path().join("rec")).expect("dir");
    std::fs::write(&bad, text).expect("written");
    let m = manifest_dir(tmp.path(), "m6.csv", "file,user,transcription\nrec/u1_pen.csv,U1,Tip\nrec/bad.csv,U1,Tip\n");
    let e = run(&["--mapping", &xist, "--manifest", &s(&m)]);
    assert!(e.contains(&format!("{}:1: column #1: \"12O\" is not a number", bad.display())), "{e}");
    // A profile naming an unknown DOF, for a new session: nothing is created.
    let profile = tmp.path().join("typo_profile.json");
    std::fs::write(
        &profile,
        "{\"name\": \"typo\", \"frame_rate_hz\": 60, \"channels\": [\n  {\"name\": \"a\", \"kind\": \"joint_flexion\", \
         \"unit\": \"deg\", \"raw_range\": [0, 1], \"nominal_gain\": 1,\n   \"place\": {\"type\": \"joint\", \"dof\": \
         \"index_dip\"}}]}\n",
    )
    .expect("written");
    let map = tmp.path().join("typo_map.json");
    std::fs::write(
        &map,
        r#"{"profile": "typo", "profile_file": "typo_profile.json", "header": false,
        "time": {"column": 0, "unit": "s"}, "columns": [{"column": 1, "channel": "a"}]}"#,
    )
    .expect("written");
    let new_dir = tmp.path().join("never");
    let r = new_session(&map, &new_dir, &["--user", "U1", &s(&glove("u1_pen.csv"))]);
    assert!(!r.ok);
    assert!(r.stderr.contains(&format!("{}:3:", profile.display())), "{}", r.stderr);
    assert!(r.stderr.contains("index_dip") && r.stderr.contains("index_dij"), "{}", r.stderr);
    assert!(!new_dir.join("session.json").exists());
}
