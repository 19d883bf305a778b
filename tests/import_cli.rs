//! The import/export commands end to end: `import csv`, `import tiers`,
//! `export tiers`, `htk export` (project issue 5, items 3, 4, 6 and 7).

mod cli_common;
mod csv_common;
use cli_common::{asset, grasplab, s, snapshot};
use csv_common::to_csv;

use grasplab::data::contacts::{reference_with_report, ContactParams};
use grasplab::data::{Demonstration, Session};
use grasplab::formats::htk_label::read_mlf_file;
use grasplab::formats::htk_param::read_param_file;
use grasplab::formats::mmf::read_mmf_file;
use grasplab::model::ClassInventory;
use grasplab::sim::{simulate_session, CorpusConfig};
use std::fmt::Write as _;
use std::path::Path;

/// A small simulated session saved in `dir`.
fn session_in(dir: &Path, seed: u64) -> Session {
    let session = simulate_session(&CorpusConfig::small(seed), "sim").expect("simulates");
    session.save(dir).expect("saves");
    session
}

/// `import csv --mapping <the shipped MAPPING> --session DIR --user USER`,
/// then `rest`.
fn import_csv(mapping: &str, dir: &Path, user: &str, rest: &[&str]) -> Vec<String> {
    let mut args: Vec<String> = ["import", "csv", "--mapping"].map(String::from).to_vec();
    args.push(s(&asset(&format!("mappings/{mapping}.json"))));
    args.extend(["--session".into(), s(dir), "--user".into(), user.into()]);
    args.extend(rest.iter().map(|a| a.to_string()));
    args
}

fn grasps_of(d: &Demonstration) -> Vec<String> {
    d.transcription.iter().filter(|l| *l != "RLS").cloned().collect()
}

#[test]
fn import_csv_adds_demonstrations_with_labels_and_contact_references() {
    let tmp = tempfile::tempdir().expect("temp dir");
    let dir = tmp.path().join("sess");
    let session = session_in(&dir, 5);
    let inv = ClassInventory::kamakura();
    // A demonstration whose contacts match its grasps.
    let d = session
        .demonstrations
        .iter()
        .find(|d| {
            reference_with_report(
                &d.raw,
                &d.timestamps,
                &d.transcription,
                &session.profile,
                &session.mask,
                &inv,
                &ContactParams::default(),
            )
            .segments
            .is_ok()
        })
        .expect("one demonstration has matching contacts");
    let csv = tmp.path().join("rec one.csv");
    std::fs::write(&csv, to_csv(d, &session.profile)).expect("written");
    let mut args = import_csv("cyberglove18_tactile16", &dir, "NewUser", &["--contacts", "--split", "test"]);
    for g in grasps_of(d) {
        args.extend(["--label".into(), g]);
    }
    args.push(s(&csv));
    let r = grasplab(&args);
    assert!(r.ok, "{}", r.stderr);
    assert!(r.stdout.contains("rec_one: reference from contacts:"), "{}", r.stdout);
    let after = Session::load(&dir).expect("loads");
    let new = after.demonstration("rec_one").expect("imported under its file name");
    assert_eq!(new.raw, d.raw);
    assert_eq!(new.timestamps, d.timestamps);
    assert_eq!(new.transcription, d.transcription);
    assert_eq!(new.user, "NewUser");
    assert!(after.user("NewUser").is_some());
    assert!(after.split.test.contains(&"rec_one".to_string()));
    // The reference is the detector's, and its grasps start where the truth's do.
    let reference = new.reference.as_ref().expect("reference from contacts");
    let truth = d.truth.as_ref().expect("truth");
    let starts = |segs: &[grasplab::model::Segment]| -> Vec<(String, usize)> {
        segs.iter()
            .filter(|x| inv.role_of(&x.label) == Some(grasplab::model::ClassRole::Grasp))
            .map(|x| (x.label.clone(), x.start))
            .collect()
    };
    for ((a, sa), (b, sb)) in starts(reference).into_iter().zip(starts(truth)) {
        assert_eq!(a, b);
        assert!(sa.abs_diff(sb) <= 3, "{a}: {sa} vs {sb}");
    }
    // Importing the same file again is refused: the id exists.
    let r = grasplab(&args);
    assert!(!r.ok && r.stderr.contains("already has a demonstration \"rec_one\""), "{}", r.stderr);
}

#[test]
fn a_bad_file_leaves_the_session_byte_identical() {
    let tmp = tempfile::tempdir().expect("temp dir");
    let dir = tmp.path().join("sess");
    let session = session_in(&dir, 6);
    let good = tmp.path().join("good.csv");
    std::fs::write(&good, to_csv(&session.demonstrations[0], &session.profile)).expect("written");
    // Line 4 (the third data row) goes back to 5 ms, before line 3's 10 ms.
    let mut lines: Vec<String> =
        to_csv(&session.demonstrations[1], &session.profile).lines().map(str::to_string).collect();
    let (_, rest) = lines[3].split_once(',').expect("a row");
    lines[3] = format!("0.005,{rest}");
    let text = lines.join("\n") + "\n";
    let bad = tmp.path().join("bad.csv");
    std::fs::write(&bad, text).expect("written");
    let before = snapshot(&dir);
    let r = grasplab(import_csv("cyberglove18_tactile16", &dir, "User1", &["--label", "PoS", &s(&good), &s(&bad)]));
    assert!(!r.ok);
    assert!(r.stderr.contains("bad.csv:4: column time: time goes backwards"), "{}", r.stderr);
    assert_eq!(snapshot(&dir), before, "the session changed");
    // A non-numeric cell: same.
    let mut lines: Vec<String> =
        to_csv(&session.demonstrations[1], &session.profile).lines().map(str::to_string).collect();
    lines[5] = lines[5].replacen(',', ",x1", 1);
    std::fs::write(&bad, lines.join("\n") + "\n").expect("written");
    let r = grasplab(import_csv("cyberglove18_tactile16", &dir, "User1", &[&s(&good), &s(&bad)]));
    assert!(!r.ok);
    assert!(r.stderr.contains("bad.csv:6: column thumb_tmj: \"x1"), "{}", r.stderr);
    assert_eq!(snapshot(&dir), before, "the session changed");
}

#[test]
fn new_session_for_the_22_sensor_glove() {
    let tmp = tempfile::tempdir().expect("temp dir");
    let dir = tmp.path().join("glove22");
    let csv = tmp.path().join("take1.csv");
    let mut text = String::new();
    for k in 0..50 {
        write!(text, "{}", 1000 + k * 11).expect("string");
        for c in 0..22 {
            write!(text, ",{}", 40 + (k + c) % 30).expect("string");
        }
        text.push('\n');
    }
    std::fs::write(&csv, text).expect("written");
    let r = grasplab(import_csv("cyberglove22", &dir, "U", &[&s(&csv)]));
    assert!(!r.ok && r.stderr.contains("holds no session"), "{}", r.stderr);
    let r = grasplab(import_csv("cyberglove22", &dir, "U", &["--new-session", "--label", "PoS", &s(&csv)]));
    assert!(r.ok, "{}", r.stderr);
    let sess = Session::load(&dir).expect("loads");
    assert_eq!(sess.profile.name, "cyberglove22");
    let d = sess.demonstration("take1").expect("imported");
    assert_eq!(d.raw.channels, 22);
    assert_eq!(d.frame_count(), 50);
    assert!((d.timestamps[1] - 0.011).abs() < 1e-12);
    assert_eq!(d.transcription, vec!["PoS".to_string(), "RLS".to_string()]);
    // --contacts with a glove without pads: a warning, no labels, still imported.
    let csv2 = tmp.path().join("take2.csv");
    std::fs::copy(&csv, &csv2).expect("copied");
    let r = grasplab(import_csv(
        "cyberglove22",
        &dir,
        "U",
        &["--contacts", "--label", "PoS", "--resample", "100", &s(&csv2)],
    ));
    assert!(r.ok, "{}", r.stderr);
    assert!(r.stderr.contains("warning:") && r.stderr.contains("no unmasked tactile pad"), "{}", r.stderr);
    let sess = Session::load(&dir).expect("loads");
    let d2 = sess.demonstration("take2").expect("imported");
    assert!(d2.reference.is_none());
    // 49 * 11 ms = 0.539 s at 100 Hz: frames 0..=53.
    assert_eq!(d2.frame_count(), 54);
}

#[test]
fn htk_export_loads_back_with_the_format_readers() {
    let tmp = tempfile::tempdir().expect("temp dir");
    let dir = tmp.path().join("sess");
    let session = session_in(&dir, 7);
    let r = grasplab(&["train", "--session", &s(&dir), "--iterations", "1", "--states", "3"]);
    assert!(r.ok, "{}", r.stderr);
    let r = grasplab(&["recognize", "--session", &s(&dir)]);
    assert!(r.ok, "{}", r.stderr);
    let out = tmp.path().join("htk");
    let r = grasplab(&["htk", "export", "--session", &s(&dir), "--out", &s(&out), "--models", "models"]);
    assert!(r.ok, "{}", r.stderr);
    let names = std::fs::read_to_string(out.join("features.txt")).expect("feature names");
    let dim = names.lines().count();
    assert!(dim > 16, "{names}");
    for d in &session.demonstrations {
        let p = read_param_file(out.join(format!("data/{}.htk", d.id))).expect("parameter file");
        assert_eq!(p.obs.dim(), dim);
        assert_eq!(p.obs.len(), d.frame_count());
        assert_eq!(p.period, 100_000);
    }
    let scp = std::fs::read_to_string(out.join("files.scp")).expect("script");
    assert_eq!(scp.lines().count(), session.demonstrations.len());
    let words = read_mlf_file(out.join("words.mlf")).expect("words");
    assert_eq!(words.entries.len(), session.demonstrations.len());
    let truth = read_mlf_file(out.join("truth.mlf")).expect("truth");
    assert_eq!(truth.entries.len(), session.demonstrations.len());
    for d in &session.demonstrations {
        let w = words.find(&format!("{}.htk", d.id)).expect("entry");
        assert_eq!(grasplab::formats::htk_label::transcription(&w.labels), d.transcription);
        let t = truth.find(&format!("{}.htk", d.id)).expect("entry");
        assert_eq!(t.labels.len(), d.truth.as_ref().map_or(0, Vec::len));
        assert!(t.labels.iter().all(|l| l.start.is_some() && l.end.is_some()));
    }
    let hyp = read_mlf_file(out.join("hyp.mlf")).expect("hypotheses");
    assert_eq!(hyp.entries.len(), session.split.test.len());
    // No demonstration has reference labels: the test split is scored against the truth.
    let reference = read_mlf_file(out.join("reference.mlf")).expect("reference");
    assert_eq!(reference.entries.len(), session.split.test.len());
    let mmf = read_mmf_file(out.join("models.mmf"), &ClassInventory::kamakura()).expect("models");
    assert_eq!(mmf.set.dim(), dim);
    assert_eq!(mmf.set.models.len(), ClassInventory::kamakura().classes.len());
    // The export is what `htk recognize` and `htk train` take.
    let files: Vec<String> = scp.lines().map(|l| s(&out.join(l))).collect();
    let r = grasplab(
        &[
            vec![
                "htk".to_string(),
                "train".into(),
                "--mmf".into(),
                s(&out.join("models.mmf")),
                "--mlf".into(),
                s(&out.join("words.mlf")),
                "--out".into(),
                s(&out.join("retrained.mmf")),
            ],
            files,
        ]
        .concat(),
    );
    assert!(r.ok, "{}", r.stderr);
    // Without a model set: Ang+Tac features, no MMF.
    let out2 = tmp.path().join("htk2");
    let r = grasplab(&["htk", "export", "--session", &s(&dir), "--out", &s(&out2), "--features", "ang"]);
    assert!(r.ok, "{}", r.stderr);
    let p = read_param_file(out2.join(format!("data/{}.htk", session.demonstrations[0].id))).expect("parameter file");
    assert_eq!(p.obs.dim(), 16);
    assert!(!out2.join("models.mmf").exists());
}

#[test]
fn tiers_round_trip_through_the_cli() {
    let tmp = tempfile::tempdir().expect("temp dir");
    let dir = tmp.path().join("sess");
    let session = session_in(&dir, 8);
    let d = &session.demonstrations[0];
    let truth = d.truth.clone().expect("truth");
    for (format, file) in [("eaf", "t.eaf"), ("textgrid", "t.TextGrid")] {
        let path = tmp.path().join(file);
        let r = grasplab(&[
            "export",
            "tiers",
            "--session",
            &s(&dir),
            "--demo",
            &d.id,
            "--format",
            format,
            "--out",
            &s(&path),
        ]);
        assert!(r.ok, "{}", r.stderr);
        let r = grasplab(&["import", "tiers", "--session", &s(&dir), "--demo", &d.id, "--tier", "truth", &s(&path)]);
        assert!(r.ok, "{}", r.stderr);
        let after = Session::load(&dir).expect("loads");
        let got = after.demonstration(&d.id).and_then(|d| d.reference.clone()).expect("reference set");
        let strip =
            |v: &[grasplab::model::Segment]| v.iter().map(|x| (x.label.clone(), x.start, x.end)).collect::<Vec<_>>();
        assert_eq!(strip(&got), strip(&truth), "{format}");
        // Unknown tier names are refused, naming the ones there are.
        let r = grasplab(&["import", "tiers", "--session", &s(&dir), "--demo", &d.id, "--tier", "nope", &s(&path)]);
        assert!(!r.ok && r.stderr.contains("no tier \"nope\"") && r.stderr.contains("truth"), "{}", r.stderr);
    }
    // The reference (now the truth) through an HTK label file.
    let lab = tmp.path().join("r.lab");
    let r =
        grasplab(&["export", "tiers", "--session", &s(&dir), "--demo", &d.id, "--format", "lab", "--out", &s(&lab)]);
    assert!(r.ok, "{}", r.stderr);
    let r = grasplab(&["import", "tiers", "--session", &s(&dir), "--demo", &d.id, &s(&lab)]);
    assert!(r.ok, "{}", r.stderr);
    let after = Session::load(&dir).expect("loads");
    let got = after.demonstration(&d.id).and_then(|d| d.reference.clone()).expect("reference");
    assert_eq!(
        got.iter().map(|x| (x.start, x.end)).collect::<Vec<_>>(),
        truth.iter().map(|x| (x.start, x.end)).collect::<Vec<_>>()
    );
    // A tier running past a demonstration's last frame (an annotation of
    // the video, the glove stream stopped first) is cut there, with a note.
    let last_start = |segs: &[grasplab::model::Segment]| {
        segs.iter().filter(|x| x.label != "SIL" && x.label != "GARBAGE").map(|x| x.start).max().unwrap_or(0)
    };
    let tail = session
        .demonstrations
        .iter()
        .find(|o| o.frame_count() < d.frame_count() && o.frame_count() > last_start(&truth) + 1)
        .expect("a demonstration a little shorter");
    let r = grasplab(&["import", "tiers", "--session", &s(&dir), "--demo", &tail.id, &s(&lab)]);
    assert!(r.ok && r.stderr.contains("past the recording's last frame") && r.stderr.contains("r.lab"), "{}", r.stderr);
    // One in which a grasp starts after the last frame is refused.
    let text = std::fs::read_to_string(&lab).expect("reads the label file");
    let end: u64 =
        text.lines().last().and_then(|l| l.split_whitespace().nth(1)).and_then(|t| t.parse().ok()).expect("an end");
    let grasp = truth.iter().find(|x| x.label != "SIL" && x.label != "GARBAGE").expect("a grasp");
    let after = tmp.path().join("after.lab");
    std::fs::write(&after, format!("{text}{} {} {}\n", end + 5_000_000, end + 15_000_000, grasp.label))
        .expect("writes");
    let r = grasplab(&["import", "tiers", "--session", &s(&dir), "--demo", &d.id, &s(&after)]);
    assert!(!r.ok && r.stderr.contains("another recording") && r.stderr.contains("after.lab"), "{}", r.stderr);
}

#[test]
fn a_label_sheet_sets_the_references_of_every_recording_it_names() {
    let tmp = tempfile::tempdir().expect("temp dir");
    let dir = tmp.path().join("sess");
    let session = session_in(&dir, 9);
    let grasp_like = |x: &&grasplab::model::Segment| x.label != "SIL" && x.label != "GARBAGE";
    // Tab-separated, times in milliseconds, two recordings by id and one by file.
    let mut sheet = String::from("Recording\tAnnotation\tOnset (ms)\tOffset (ms)\n");
    let named: Vec<&Demonstration> = session.demonstrations.iter().take(3).collect();
    for (k, d) in named.iter().enumerate() {
        let clock = grasplab::formats::FrameClock::from_timestamps(d.timestamps.clone()).expect("a clock");
        let rec = if k == 0 { format!("C:\\lab\\{}.csv", d.id) } else { d.id.clone() };
        for seg in d.truth.as_deref().expect("truth").iter().filter(grasp_like) {
            let (a, b) = clock.segment_times(seg);
            sheet.push_str(&format!("{rec}\t{}\t{:.3}\t{:.3}\n", seg.label, a * 1000.0, b * 1000.0));
        }
    }
    let path = tmp.path().join("labels.tsv");
    std::fs::write(&path, &sheet).expect("writes");
    // A row naming a recording the session does not have: nothing is written.
    let bad = tmp.path().join("bad.tsv");
    std::fs::write(&bad, format!("{sheet}nobody_d9\tPoS\t0\t100\n")).expect("writes");
    let before = snapshot(&dir);
    let r = grasplab(&["import", "tiers", "--session", &s(&dir), &s(&bad)]);
    assert!(!r.ok && r.stderr.contains("nobody_d9") && r.stderr.contains("nothing was imported"), "{}", r.stderr);
    // A bad label in the last recording: nothing is written either.
    let wrong = tmp.path().join("wrong.tsv");
    std::fs::write(&wrong, format!("{sheet}{}\tmug\t0\t100\n", named[2].id)).expect("writes");
    let r = grasplab(&["import", "tiers", "--session", &s(&dir), &s(&wrong)]);
    assert!(!r.ok && r.stderr.contains("\"mug\"") && r.stderr.contains("nothing was imported"), "{}", r.stderr);
    assert_eq!(snapshot(&dir), before);
    let r = grasplab(&["import", "tiers", "--session", &s(&dir), &s(&path)]);
    assert!(r.ok && r.stdout.contains("3 demonstrations labelled"), "{}\n{}", r.stdout, r.stderr);
    let after = Session::load(&dir).expect("loads");
    for d in &named {
        let got = after.demonstration(&d.id).and_then(|x| x.reference.clone()).expect("reference set");
        let want: Vec<_> = d
            .truth
            .as_deref()
            .expect("truth")
            .iter()
            .filter(grasp_like)
            .map(|x| (x.label.clone(), x.start, x.end))
            .collect();
        assert_eq!(got.iter().map(|x| (x.label.clone(), x.start, x.end)).collect::<Vec<_>>(), want, "{}", d.id);
    }
    assert!(after.demonstrations.iter().skip(3).all(|d| d.reference.is_none()));
    // A sheet without a recording column (ELAN's export of one document)
    // labels the one recording named with --demo.
    let one = tmp.path().join("elan.txt");
    std::fs::write(&one, "Tier\tBegin Time - ss.msec\tEnd Time - ss.msec\tAnnotation\ngrasps\t0.5\t1.0\tPoS\n")
        .expect("writes");
    let r = grasplab(&["import", "tiers", "--session", &s(&dir), &s(&one)]);
    assert!(!r.ok && r.stderr.contains("no recording column") && r.stderr.contains("--demo"), "{}", r.stderr);
    let last = &session.demonstrations[session.demonstrations.len() - 1];
    let r = grasplab(&["import", "tiers", "--session", &s(&dir), "--demo", &last.id, "--tier", "grasps", &s(&one)]);
    assert!(r.ok, "{}", r.stderr);
    let got = Session::load(&dir).expect("loads").demonstration(&last.id).and_then(|x| x.reference.clone());
    assert_eq!(got.map(|g| g.len()), Some(1));
    // Without a sheet, the demonstration must be named.
    let r = grasplab(&["import", "tiers", "--session", &s(&dir), &s(&tmp.path().join("x.lab"))]);
    assert!(!r.ok && r.stderr.contains("--demo"), "{}", r.stderr);
}

/// A logger that stamps each packet of three samples when it arrives writes
/// one time for the three: the import spreads them, says so, and the
/// contacts still label the grasps where the truth has them.
#[test]
fn packet_stamped_rows_get_times_of_their_own() {
    let tmp = tempfile::tempdir().expect("temp dir");
    let dir = tmp.path().join("sess");
    let session = session_in(&dir, 5);
    let d = &session.demonstrations[0];
    let mut batched = d.clone();
    let n = batched.timestamps.len();
    for i in 0..n {
        let last = (i - i % 3 + 2).min(n - 1);
        batched.timestamps[i] = d.timestamps[last];
    }
    let csv = tmp.path().join("packets.csv");
    std::fs::write(&csv, to_csv(&batched, &session.profile)).expect("written");
    let mut args = import_csv("cyberglove18_tactile16", &dir, "NewUser", &[]);
    for g in grasps_of(d) {
        args.extend(["--label".into(), g]);
    }
    args.push(s(&csv));
    let r = grasplab(&args);
    assert!(r.ok, "{}", r.stderr);
    assert!(r.stdout.contains("shared a timestamp") && r.stdout.contains("spread 10.00 ms apart"), "{}", r.stdout);
    assert!(r.stdout.contains("median period 10.00 ms"), "{}", r.stdout);
    let after = Session::load(&dir).expect("loads");
    let new = after.demonstration("packets").expect("imported");
    assert!(new.timestamps.windows(2).all(|w| w[1] > w[0]));
    // Every frame is back at its own time, counted from the first sample,
    // except in a packet with a skipped frame (the simulated capture skips
    // one now and then), which the stamps cannot show: there within a period.
    let mut exact = 0;
    for (i, (a, b)) in new.timestamps.iter().zip(&d.timestamps).enumerate() {
        assert!((a - b).abs() < 0.0101, "frame {i}: {a} vs {b}");
        exact += usize::from((a - b).abs() < 1e-6);
    }
    assert!(exact * 100 >= new.timestamps.len() * 95, "{exact} of {} frames at their time", new.timestamps.len());
}
