//! The session commands added for real gloves, end to end through the binary:
//! `mask`, `classes`, `crossval`, `evaluate --reference`, and arguments
//! refused before any work.

mod cli_common;
use cli_common::{grasplab, quick_train, s, snapshot};

use grasplab::data::Session;

/// A small simulated session (2 users x 4 demonstrations).
fn small() -> tempfile::TempDir {
    let dir = tempfile::tempdir().expect("temp dir");
    let r = grasplab(&["simulate", "--out", &s(dir.path()), "--users", "2", "--demos", "4", "--train", "2", "--force"]);
    assert!(r.ok, "{}", r.stderr);
    dir
}

#[test]
fn mask_proposes_a_dead_sensor_and_model_sets_keep_their_mask() {
    let dir = small();
    let path = dir.path();
    let mut session = Session::load(path).expect("loads");
    let c = session.profile.channels.iter().position(|c| c.name == "ring_pij").expect("channel");
    for d in &mut session.demonstrations {
        for f in 0..d.raw.len() {
            d.raw.data[f * d.raw.channels + c] = 42.0;
        }
    }
    session.save(path).expect("saves");
    let r = grasplab(quick_train(&s(path), "m"));
    assert!(r.ok, "{}", r.stderr);
    let r = grasplab(&["mask", "--session", &s(path)]);
    assert!(r.ok && r.stdout.contains("dead? ring_pij: constant in all 8 recordings (not masked)"), "{}", r.stdout);
    let r = grasplab(&["mask", "--session", &s(path), "--auto"]);
    assert!(r.ok && r.stdout.contains("mask now:") && r.stdout.contains("ring_pij"), "{}", r.stdout);
    let loaded = Session::load(path).expect("loads");
    assert!(loaded.mask.contains("ring_pij"));
    // The model set trained before still recognises with the mask it was trained with.
    let r = grasplab(&["recognize", "--session", &s(path), "--models", "m", "--dry-run"]);
    assert!(r.ok, "{}", r.stderr);
    let r = grasplab(&["mask", "--session", &s(path), "--add", "no_such_channel"]);
    assert!(!r.ok && r.stderr.contains("not a channel"), "{}", r.stderr);
}

/// A sensor dead for one user only (a loose cable on the glove they wore) is
/// reported by `mask` and left out of that user's recognition, with a note.
#[test]
fn a_sensor_dead_for_one_user_is_reported_and_left_out_of_their_recognition() {
    // Three users, so that one user's recordings are under half of the session's.
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path();
    let r = grasplab(&["simulate", "--out", &s(path), "--users", "3", "--demos", "4", "--train", "2", "--force"]);
    assert!(r.ok, "{}", r.stderr);
    let mut session = Session::load(path).expect("loads");
    let c = session.profile.channels.iter().position(|c| c.name == "middle_pij").expect("channel");
    let user = session.users[1].id.clone();
    for d in session.demonstrations.iter_mut().filter(|d| d.user == user) {
        for f in 0..d.raw.len() {
            d.raw.data[f * d.raw.channels + c] = 42.0;
        }
    }
    session.save(path).expect("saves");
    let r = grasplab(&["mask", "--session", &s(path)]);
    let line = format!("dead for {user}? middle_pij: constant in all 4 of their recordings");
    assert!(r.ok && r.stdout.contains(&line) && !r.stdout.contains("dead? middle_pij"), "{}", r.stdout);
    let r = grasplab(quick_train(&s(path), "m"));
    assert!(r.ok, "{}", r.stderr);
    let r = grasplab(&["recognize", "--session", &s(path), "--models", "m", "--dry-run"]);
    let note = format!("note: user {user}: middle_pij did not move in any of their 4 recordings");
    assert!(r.ok && r.stderr.contains(&note), "{}", r.stderr);
    assert_eq!(r.stderr.matches("did not move").count(), 1, "{}", r.stderr);
}

#[test]
fn classes_switch_taxonomies_and_refuse_what_the_data_uses() {
    let dir = small();
    let path = s(dir.path());
    let r = grasplab(&["classes", "--session", &path]);
    assert!(r.ok && r.stdout.contains("PoS") && r.stdout.contains("grasp"), "{}", r.stdout);
    let before = snapshot(dir.path());
    // The simulated transcriptions use Kamakura's classes.
    let r = grasplab(&["classes", "--session", &path, "--taxonomy", "feix"]);
    assert!(!r.ok && r.stderr.contains("nothing changed"), "{}", r.stderr);
    assert_eq!(snapshot(dir.path()), before);
    let r = grasplab(&["classes", "--session", &path, "--add", "cup"]);
    assert!(r.ok && r.stdout.contains("cup"), "{}", r.stderr);
    let r = grasplab(&["classes", "--session", &path, "--add", "my cup"]);
    assert!(!r.ok && r.stderr.contains("cannot be a class label"), "{}", r.stderr);
}

#[test]
fn crossval_and_evaluate_against_other_tiers() {
    let dir = small();
    let path = s(dir.path());
    let r = grasplab(&["crossval", "--session", &path, "--states", "3", "--iterations", "1", "--penalty", "0"]);
    assert!(r.ok, "{}", r.stderr);
    assert!(r.stdout.lines().any(|l| l.starts_with("all: Acc ")), "{}", r.stdout);
    assert_eq!(r.stdout.lines().filter(|l| l.contains("training demonstrations of other users")).count(), 2);

    let r = grasplab(quick_train(&path, "m"));
    assert!(r.ok, "{}", r.stderr);
    let r = grasplab(&["recognize", "--session", &path, "--models", "m"]);
    assert!(r.ok, "{}", r.stderr);
    let truth = grasplab(&["evaluate", "--session", &path, "--models", "m", "--reference", "truth"]);
    let default = grasplab(&["evaluate", "--session", &path, "--models", "m"]);
    assert!(truth.ok && default.ok, "{}", truth.stderr);
    // Without reference labels the default reference is the simulator's truth.
    assert_eq!(truth.stdout, default.stdout);
    let untimed = grasplab(&["evaluate", "--session", &path, "--models", "m", "--reference", "transcription"]);
    assert!(untimed.ok && untimed.stdout.contains("boundaries: none measured"), "{}", untimed.stdout);

    // A tier file for one demonstration, written by `export tiers`.
    let session = Session::load(dir.path()).expect("loads");
    let id = session.split.test[0].clone();
    let eaf = dir.path().join("t.eaf");
    let r = grasplab(&["export", "tiers", "--session", &path, "--demo", &id, "--format", "eaf", "--out", &s(&eaf)]);
    assert!(r.ok, "{}", r.stderr);
    // One demonstration scored against the truth tier of a file.
    let evaluate_one = |file: &std::path::Path| {
        grasplab(&[
            "evaluate",
            "--session",
            &path,
            "--models",
            "m",
            "--demo",
            &id,
            "--reference",
            &s(file),
            "--tier",
            "truth",
        ])
    };
    let file = evaluate_one(&eaf);
    let one = grasplab(&["evaluate", "--session", &path, "--models", "m", "--demo", &id, "--reference", "truth"]);
    assert!(file.ok, "{}", file.stderr);
    assert_eq!(file.stdout, one.stdout);
    let r = grasplab(&["evaluate", "--session", &path, "--models", "m", "--reference", &s(&eaf)]);
    assert!(!r.ok && r.stderr.contains("--demo"), "{}", r.stderr);

    // A label sheet of every test recording, as a lab's spreadsheet holds
    // them: grasp and release intervals only, in seconds, recordings named
    // by their files.
    let mut sheet = String::from("file,label,start,end\n");
    for id in &session.split.test {
        let d = session.demonstration(id).expect("test demonstration");
        let clock = grasplab::formats::FrameClock::from_timestamps(d.timestamps.clone()).expect("a clock");
        for seg in d.truth.as_deref().expect("truth").iter().filter(|x| x.label != "SIL" && x.label != "GARBAGE") {
            let (a, b) = clock.segment_times(seg);
            sheet.push_str(&format!("recordings/{id}.csv,{},{a:.6},{b:.6}\n", seg.label));
        }
    }
    let sheet_path = dir.path().join("labels.csv");
    std::fs::write(&sheet_path, sheet).expect("writes the sheet");
    let r = grasplab(&["evaluate", "--session", &path, "--models", "m", "--reference", &s(&sheet_path)]);
    assert!(r.ok, "{}", r.stderr);
    assert_eq!(r.stdout, truth.stdout, "the sheet scores as the truth tier does");
    // A demonstration the sheet does not name: refused, naming what it holds.
    let r = grasplab(&["recognize", "--session", &path, "--models", "m", "--split", "all"]);
    assert!(r.ok, "{}", r.stderr);
    let r =
        grasplab(&["evaluate", "--session", &path, "--models", "m", "--split", "all", "--reference", &s(&sheet_path)]);
    assert!(!r.ok && r.stderr.contains("no row names demonstration") && r.stderr.contains(".csv"), "{}", r.stderr);
    // One demonstration's tiers written as a sheet by `export tiers`.
    let one_sheet = dir.path().join("one.csv");
    let r = grasplab(&[
        "export",
        "tiers",
        "--session",
        &path,
        "--demo",
        &id,
        "--format",
        "sheet",
        "--tier",
        "truth",
        "--out",
        &s(&one_sheet),
    ]);
    assert!(r.ok, "{}", r.stderr);
    let r = evaluate_one(&one_sheet);
    assert!(r.ok, "{}", r.stderr);
    assert_eq!(r.stdout, one.stdout);
}

#[test]
fn bad_arguments_are_refused_before_any_work() {
    let dir = small();
    let path = s(dir.path());
    let before = snapshot(dir.path());
    for (args, says) in [
        (vec!["train", "--session", &path, "--penalty", "nan"], "--penalty NaN: must be a finite number"),
        (vec!["train", "--session", &path, "--beam=-5"], "--beam -5: must be a finite number above zero"),
        (vec!["train", "--session", &path, "--name", ""], "a model-set name"),
        (vec!["evaluate", "--session", &path, "--models", "Tuned"], "no model set \"Tuned\" (it has: none)"),
    ] {
        let r = grasplab(&args);
        assert!(!r.ok && r.stderr.contains(says), "{args:?}: {}", r.stderr);
    }
    assert_eq!(snapshot(dir.path()), before);
    let notes = tempfile::tempdir().expect("temp dir");
    std::fs::write(notes.path().join("notes.txt"), "mine").expect("writes");
    let r = grasplab(&["sample", "--out", &s(notes.path())]);
    assert!(!r.ok && r.stderr.contains("holds no session"), "{}", r.stderr);
    assert!(notes.path().join("notes.txt").is_file());
    // A cause is said once.
    let r = grasplab(&["evaluate", "--session", &s(&notes.path().join("none"))]);
    assert_eq!(r.stderr.matches("No such file or directory").count(), 1, "{}", r.stderr);
}

#[test]
fn simulate_other_gloves_with_the_artefacts_of_real_ones() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = s(&dir.path().join("bend"));
    let r = grasplab(&[
        "simulate",
        "--out",
        &out,
        "--users",
        "2",
        "--demos",
        "2",
        "--train",
        "1",
        "--glove",
        "bend",
        "--classes",
        "PoS,tip",
        "--grasps",
        "2",
        "--real-glove",
        "--gaps",
        "--per-grasp-files",
        "--no-release",
    ]);
    assert!(r.ok, "{}", r.stderr);
    let session = Session::load(std::path::Path::new(&out)).expect("loads");
    assert!(session.profile.pad_channels().is_empty());
    assert_eq!(session.profile.used_angle_channels().len(), 10);
    // One file per grasp, without a release, of the two classes asked for.
    assert_eq!(session.demonstrations.len(), 2 * 2 * 2);
    for d in &session.demonstrations {
        assert!(
            d.transcription.len() == 1 && ["PoS", "Tip"].contains(&d.transcription[0].as_str()),
            "{:?}",
            d.transcription
        );
    }
    let r = grasplab(&["simulate", "--out", &s(&dir.path().join("x")), "--classes", "Mug"]);
    assert!(!r.ok && r.stderr.contains("no grasp \"Mug\"") && r.stderr.contains("PoS"), "{}", r.stderr);
}
