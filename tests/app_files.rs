//! The app's File menu, import dialog, tier import/export and settings,
//! driven through AccessKit with egui_kittest. rfd's native dialogs cannot
//! run here: the tests set what a dialog would pick (the import dialog's
//! files) or push the command the dialog's answer becomes.

mod app_common;

use std::path::{Path, PathBuf};

use app_common::sample;
use egui::{Key, Modifiers};
use egui_kittest::kittest::Queryable;
use egui_kittest::Harness;
use grasplab::app::settings::{absolute, Settings};
use grasplab::app::{Command, FileCommand, TimeCommand};
use grasplab::data::Session;
use grasplab::ui::file_menu::{entry_labels, file_menu_entries, recent_label, FORGET_MISSING, OPEN_RECENT};
use grasplab::ui::path_prompt::PATH_FIELD;
use grasplab::ui::settings::MemoryStorage;
use grasplab::ui::GraspApp;

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/import").join(name)
}

fn harness_with(settings: Settings, dir: Option<PathBuf>) -> Harness<'static, GraspApp> {
    let mut h = Harness::builder()
        .with_size(egui::vec2(1280.0, 860.0))
        .build_eframe(move |cc| GraspApp::with_settings(cc, settings, dir.as_deref()));
    h.run();
    h
}

fn harness() -> Harness<'static, GraspApp> {
    harness_with(Settings::default(), Some(sample()))
}

/// A small session of its own (two demonstrations of the sample) in a temp folder.
fn small_session() -> tempfile::TempDir {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut s = Session::load(&sample()).expect("sample");
    s.demonstrations.truncate(2);
    let keep: Vec<String> = s.demonstrations.iter().map(|d| d.id.clone()).collect();
    s.split.train.retain(|id| keep.contains(id));
    s.split.test.retain(|id| keep.contains(id));
    s.name = "small".into();
    s.save(dir.path()).expect("saves");
    dir
}

fn apply(h: &mut Harness<'static, GraspApp>, c: impl Into<Command>) {
    h.state_mut().apply(c);
    h.run();
}

#[test]
fn the_file_menu_has_its_entries() {
    let mut h = harness();
    h.get_by_label("File").click();
    h.run();
    let labels = entry_labels(&file_menu_entries());
    for label in ["Open session…", OPEN_RECENT, "Import CSV…", "Export tiers…", "Quit"] {
        assert!(labels.contains(&label), "{label}");
    }
    // (By "contains": an entry's accessible name includes its shortcut; "Save"
    // is also in "Save as…" and in the top bar's Save button.)
    for label in &labels {
        assert!(h.query_all_by_label_contains(label).next().is_some(), "{label}");
    }
    // The recent list holds the sample, opened at start.
    h.get_by_label_contains(OPEN_RECENT).hover();
    h.run();
    // (As a button: the top bar shows the same path as a label.)
    h.get_by_role_and_label(egui::accesskit::Role::Button, &recent_label(&absolute(&sample())));
    // Import CSV… opens the dialog.
    h.get_by_label_contains("Import CSV…").click();
    h.run();
    assert!(h.state().import_dialog().open);
    h.get_by_label("Choose mapping…");
}

#[test]
fn opening_a_recent_session_and_forgetting_missing_ones() {
    let small = small_session();
    let mut h = harness();
    apply(&mut h, FileCommand::OpenSession(small.path().to_path_buf()));
    assert_eq!(h.state().session().map(|l| l.session.name.as_str()), Some("small"));
    let recent = h.state().settings().recent;
    assert_eq!(recent, vec![absolute(small.path()), absolute(&sample())]);

    // What the recent submenu's entry pushes.
    apply(&mut h, FileCommand::OpenSession(recent[1].clone()));
    let s = h.state();
    assert_eq!(s.session().map(|l| l.session.demonstrations.len()), Some(16));
    assert_eq!(s.selected(), 0, "opens on its first demonstration");
    assert_eq!(s.settings().recent[0], absolute(&sample()));
    assert_eq!(s.settings().last_session, Some(absolute(&sample())));

    // A folder that is gone is shown as missing, then forgotten.
    let gone = absolute(small.path());
    drop(small);
    assert!(recent_label(&gone).ends_with("(missing)"));
    h.get_by_label("File").click();
    h.run();
    h.get_by_label_contains(OPEN_RECENT).hover();
    h.run();
    h.get_by_label(&recent_label(&gone));
    h.get_by_label(FORGET_MISSING).click();
    h.run();
    assert_eq!(h.state().settings().recent, vec![absolute(&sample())]);
}

#[test]
fn the_import_dialog_previews_a_csv_and_imports_it() {
    // A copy: the import is an edit, and edits write a recovery file into the session folder.
    let copy = app_common::copy_sample("import_dialog");
    let mut h = harness_with(Settings::default(), Some(copy.path().to_path_buf()));
    apply(&mut h, FileCommand::ShowImportDialog);
    {
        let d = h.state_mut().import_dialog_mut();
        d.set_mapping(fixture("header.json"));
        d.set_files(vec![fixture("header.csv")]);
        d.user = "NewUser".into();
        d.labels = "PoS".into();
    }
    h.run();
    // The preview: the mapped channels and their transformed values.
    h.get_by_label_contains("(3 frames)");
    // (The channel plots under the timeline may show the same names.)
    for channel in ["index_mpj", "index_pij", "tac_index_tip", "tac_thumb_tip"] {
        assert!(h.query_all_by_label(channel).next().is_some(), "{channel}");
    }
    h.get_by_label("4000"); // 4095 - 95 on the inverted pad, row 3
    h.get_by_label("(new user)");

    h.get_by_label("Import").click();
    h.run();
    let app = h.state();
    assert!(app.error().is_none(), "{:?}", app.error());
    let s = &app.session().expect("session").session;
    assert_eq!(s.demonstrations.len(), 17);
    let d = s.demonstration("header").expect("imported as its file name");
    assert_eq!(d.user, "NewUser");
    assert_eq!(d.frame_count(), 3);
    assert_eq!(d.transcription, ["PoS", "RLS"]);
    assert!(s.user("NewUser").is_some(), "the new user is added");
    assert_eq!(app.selected_id(), Some("header"), "the imported demonstration is shown");
    assert!(!app.import_dialog().open);
    assert!(app.status().is_some_and(|m| m.text.contains("import 1 demonstration")), "{:?}", app.status());
}

#[test]
fn a_malformed_csv_shows_its_place_and_changes_nothing() {
    let mut h = harness();
    let before = h.state().session().expect("sample").session.clone();
    apply(&mut h, FileCommand::ShowImportDialog);
    {
        let d = h.state_mut().import_dialog_mut();
        d.set_mapping(fixture("irregular.json"));
        d.set_files(vec![fixture("bad_cell.csv")]);
    }
    h.run();
    h.get_by_label_contains("bad_cell.csv:4: column mpj: \"oops\" is not a number");

    // The first file reads, the second does not: Import refuses both.
    {
        let d = h.state_mut().import_dialog_mut();
        d.set_files(vec![fixture("irregular.csv"), fixture("bad_cell.csv")]);
    }
    h.run();
    h.get_by_label_contains("(5 frames)");
    h.get_by_label("Import").click();
    h.run();
    let app = h.state();
    assert!(app.import_dialog().open, "the dialog stays open with the error");
    let e = app.import_dialog().error.clone().unwrap_or_default();
    assert!(e.contains("bad_cell.csv:4: column mpj"), "{e}");
    h.get_by_label_contains("bad_cell.csv:4: column mpj");
    assert_eq!(app.session().map(|l| &l.session), Some(&before), "the session is unchanged");
}

#[test]
fn tiers_export_and_import_through_commands() {
    let copy = app_common::copy_sample("tiers");
    let dir = tempfile::tempdir().expect("tempdir");
    let mut h = harness_with(Settings::default(), Some(copy.path().to_path_buf()));
    let out = dir.path().join("one.eaf");
    apply(
        &mut h,
        FileCommand::ExportTiers { format: grasplab::ingest::TierFormat::Eaf, all: false, dest: out.clone() },
    );
    assert!(out.is_file(), "{:?}", h.state().error());
    apply(
        &mut h,
        FileCommand::ExportTiers {
            format: grasplab::ingest::TierFormat::Textgrid,
            all: true,
            dest: dir.path().join("all"),
        },
    );
    assert_eq!(std::fs::read_dir(dir.path().join("all")).map(|d| d.count()).unwrap_or(0), 16);

    // A TextGrid whose reference tier is the demonstration's hypothesis.
    let (demo, hyp, clock) = {
        let l = h.state().session().expect("sample");
        let d = &l.session.demonstrations[0];
        let hyp = d.hypothesis.as_ref().expect("hypothesis").segments.clone();
        let clock = grasplab::ingest::tiers::clock_of(d, &l.session.profile).expect("clock");
        (d.id.clone(), hyp, clock)
    };
    let tg = dir.path().join("fixed.TextGrid");
    let tiers = [grasplab::formats::Tier::new("reference", hyp.clone())];
    grasplab::formats::textgrid::write_textgrid_file(&tg, &tiers, &clock).expect("writes");
    apply(&mut h, FileCommand::OpenTierFile(tg));
    assert!(h.state().tier_import_dialog().is_some(), "{:?}", h.state().error());
    h.get_by_label_contains("reference (5 segments)");
    h.get_by_label("Replace the reference").click();
    h.run();
    let app = h.state();
    let l = app.session().expect("session");
    let d = l.session.demonstration(&demo).expect("demo");
    let got: Vec<(&str, usize, usize)> =
        d.reference.iter().flatten().map(|s| (s.label.as_str(), s.start, s.end)).collect();
    let want: Vec<(&str, usize, usize)> = hyp.iter().map(|s| (s.label.as_str(), s.start, s.end)).collect();
    assert_eq!(got, want);
    assert_eq!(l.counts[0].map(|c| c.s + c.d + c.i), Some(0), "the hypothesis now matches its reference");
    assert!(app.tier_import_dialog().is_none());
}

#[test]
fn settings_round_trip_and_the_start_falls_back_to_the_sample() {
    let small = small_session();
    let mut h = harness();
    apply(&mut h, TimeCommand::SetSpeed(2.0));
    apply(&mut h, FileCommand::OpenSession(small.path().to_path_buf()));
    let saved = h.state().settings();
    assert_eq!(saved.speed, 2.0);
    assert_eq!(saved.last_session, Some(absolute(small.path())));

    // Through eframe's storage, as the app saves itself on the way out.
    let mut storage = MemoryStorage::default();
    eframe::App::save(h.state_mut(), &mut storage);
    let restored = grasplab::ui::settings::from_storage(Some(&storage));
    assert_eq!(restored, saved);
    assert!(storage.0.get(grasplab::ui::settings::SETTINGS_KEY).is_some_and(|v| v.contains("\"speed\":2")));

    // A start without a folder opens the last session, at the saved speed.
    let mut h2 = harness_with(restored.clone(), None);
    h2.state_mut().open_at_start(None);
    h2.run();
    assert_eq!(h2.state().session().map(|l| l.session.name.as_str()), Some("small"));
    assert_eq!(h2.state().playback().speed, 2.0);

    // When it no longer loads, the bundled sample opens instead.
    drop(small);
    let mut h3 = harness_with(restored, None);
    h3.state_mut().open_at_start(None);
    h3.run();
    assert_eq!(h3.state().session().map(|l| l.session.name.as_str()), Some("sample"));
    assert!(h3.state().error().is_none());
    assert!(h3.state().status().is_some_and(|m| m.text.contains("no longer opens")));
}

#[test]
fn quit_closes_and_the_hand_view_shows_the_users_hand_size() {
    let mut h = harness();
    // The sample's User1 has a measured hand scale of 1.09.
    h.get_by_label_contains("User1: hand size x1.09");
    apply(&mut h, FileCommand::Quit);
    assert!(h.state().quit_requested());
}

/// Selects what the path field holds and types `text` over it.
fn type_path(h: &mut Harness<'static, GraspApp>, text: &str) {
    assert!(h.get_by_label(PATH_FIELD).is_focused(), "the path field has the focus");
    h.key_press_modifiers(Modifiers::COMMAND, Key::A);
    h.get_by_label(PATH_FIELD).type_text(text);
    h.run();
}

#[test]
fn a_typed_path_opens_a_session_with_completion() {
    let small = small_session();
    let mut h = harness();
    h.key_press_modifiers(Modifiers::COMMAND, Key::O);
    h.run();
    assert!(h.state().path_prompt().request().is_some(), "Ctrl+O asks for a path");
    // kittest has no GL window: no native dialog opens, and the window says so.
    let error = h.state().path_prompt().error().expect("an error line").to_string();
    assert!(error.contains("No file dialog can open here"), "{error}");
    h.get_by_label_contains("No file dialog can open here");

    // A folder that is not a session: the window stays, saying why.
    type_path(&mut h, &format!("{}/no-such-folder", small.path().display()));
    h.key_press(Key::Enter);
    h.run();
    assert!(h.state().path_prompt().error().expect("error").contains("no such folder"));
    assert!(h.state().path_prompt().request().is_some());

    // The folder's name typed in part: the completion lists it, Tab completes it.
    let parent = small.path().parent().expect("parent");
    let name = small.path().file_name().expect("name").to_string_lossy().to_string();
    type_path(&mut h, &format!("{}/{}", parent.display(), &name[..name.len() - 2]));
    h.get_by_label(&format!("{name}/"));
    h.key_press(Key::Tab);
    h.run();
    assert_eq!(h.state().path_prompt().text(), Some(format!("{}/{name}/", parent.display()).as_str()));
    h.key_press(Key::Enter);
    h.run();
    assert!(h.state().path_prompt().request().is_none(), "the window closes: {:?}", h.state().path_prompt().error());
    let opened = std::fs::canonicalize(&h.state().session().expect("open").dir).expect("dir");
    assert_eq!(opened, std::fs::canonicalize(small.path()).expect("small"));
    assert_eq!(h.state().session().expect("open").session.demonstrations.len(), 2);
}

#[test]
fn typed_paths_export_and_import_tiers_and_choose_import_files() {
    let out = tempfile::tempdir().expect("tempdir");
    let mut h = harness();
    let demo = h.state().selected_id().expect("a demo").to_string();
    apply(&mut h, FileCommand::ShowExportDialog);
    h.get_by_label("Export…").click();
    h.run();
    let start = h.state().path_prompt().text().expect("the path window").to_string();
    assert!(start.ends_with(&format!("{demo}.eaf")), "the file name is offered: {start}");
    let file = out.path().join("typed.eaf");
    type_path(&mut h, &file.display().to_string());
    h.key_press(Key::Enter);
    h.run();
    assert!(file.is_file(), "the tiers were exported to the typed path");
    assert!(!h.state().import_dialog().open && h.state().path_prompt().request().is_none());

    // Import tiers: the typed prefix completes to the one file there.
    apply(&mut h, FileCommand::ImportTiersDialog);
    type_path(&mut h, &format!("{}/ty", out.path().display()));
    h.key_press(Key::Tab);
    h.run();
    assert_eq!(h.state().path_prompt().text(), Some(file.display().to_string().as_str()));
    h.key_press(Key::Enter);
    h.run();
    let dialog = h.state().tier_import_dialog().expect("the tiers of the typed file are offered");
    assert_eq!(dialog.file.path, file);

    // The CSV import's mapping and files.
    h.get_by_label("Cancel").click();
    h.run();
    apply(&mut h, FileCommand::ShowImportDialog);
    h.get_by_label("Choose mapping…").click();
    h.run();
    type_path(&mut h, &fixture("header.json").display().to_string());
    h.key_press(Key::Enter);
    h.run();
    assert_eq!(h.state().import_dialog().mapping.as_deref(), Some(fixture("header.json").as_path()));
    h.get_by_label("Choose CSV files…").click();
    h.run();
    // A folder stands for its CSV files.
    type_path(&mut h, &fixture("").display().to_string());
    h.key_press(Key::Enter);
    h.run();
    let files = &h.state().import_dialog().files;
    assert!(files.len() > 3 && files.iter().all(|f| f.extension().is_some_and(|e| e == "csv")), "{files:?}");
    assert!(files.contains(&fixture("header.csv")));
}

#[test]
fn the_record_window_opens_from_the_file_menu_and_says_why_nothing_was_recorded() {
    let dir = small_session();
    let mut h = harness_with(Settings::default(), Some(dir.path().to_path_buf()));
    h.get_by_label("File").click();
    h.run();
    h.get_by_label_contains("Record from LSL…").click();
    h.run();
    h.get_by_role_and_label(egui::accesskit::Role::TextInput, "Stream").click();
    h.run();
    h.get_by_role_and_label(egui::accesskit::Role::TextInput, "Stream").type_text("no-such-stream-for-the-window");
    h.run();
    h.get_by_role_and_label(egui::accesskit::Role::TextInput, "User").click();
    h.run();
    h.get_by_role_and_label(egui::accesskit::Role::TextInput, "User").type_text("Tester");
    h.run();
    h.get_by_label("Start recording").click();
    h.run();
    assert!(h.query_by_label_contains("Name the user first").is_none(), "the user was typed");
    // The recorder runs in a thread: frames go on until it has answered.
    let t0 = std::time::Instant::now();
    while h.query_by_label_contains("Not recorded:").is_none() {
        assert!(t0.elapsed().as_secs() < 30, "the Record window never said why nothing was recorded");
        std::thread::sleep(std::time::Duration::from_millis(50));
        h.step();
    }
    // Without liblsl it says so; with it, that no such stream appeared. Nothing was added.
    assert!(
        h.query_by_label_contains("no LSL stream named").is_some() || h.query_by_label_contains("liblsl").is_some()
    );
    assert_eq!(h.state().state().session().map(|l| l.session.demonstrations.len()), Some(2));
}

#[test]
fn a_recording_from_a_live_stream_joins_the_session_and_is_shown() {
    if grasplab::ingest::lsl::Lsl::load().is_err() {
        assert!(std::env::var_os("GRASPLAB_REQUIRE_LSL").is_none(), "GRASPLAB_REQUIRE_LSL is set but liblsl is absent");
        eprintln!("skipped: liblsl not found (pip install pylsl==1.18.6)");
        return;
    }
    let dir = small_session();
    let first = Session::load(dir.path()).expect("loads").demonstrations[0].clone();
    let name = format!("grasplab-app-test-{}", std::process::id());
    let mut outlet = std::process::Command::new(env!("CARGO_BIN_EXE_grasplab"))
        .args(["stream", "--session"])
        .arg(dir.path())
        .args(["--demo", &first.id, "--rate", "10", "--name", &name])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("grasplab stream starts");
    let mut h = harness_with(Settings::default(), Some(dir.path().to_path_buf()));
    apply(&mut h, FileCommand::ShowRecordDialog);
    for (field, text) in [("Stream", name.as_str()), ("User", "Live"), ("Grasps", "PoS, Tip")] {
        h.get_by_role_and_label(egui::accesskit::Role::TextInput, field).click();
        h.run();
        h.get_by_role_and_label(egui::accesskit::Role::TextInput, field).type_text(text);
        h.run();
    }
    h.get_by_label("Start recording").click();
    let t0 = std::time::Instant::now();
    // While it records, the main panels show the stream: the live tier
    // with the prompt, the samples so far.
    let mut live_frames = 0;
    // The outlet plays the demonstration at 10x and closes: the recording ends by itself.
    while h.query_by_label_contains("Recorded:").is_none() {
        assert!(h.query_by_label_contains("Not recorded:").is_none(), "the recording failed");
        assert!(t0.elapsed().as_secs() < 60, "the recording never ended");
        std::thread::sleep(std::time::Duration::from_millis(50));
        h.step();
        if h.query_by_label_contains("Prompted grasps: PoS  Tip").is_some() {
            let live = h.state_mut().record_window_mut().live().map(|r| (r.live.frame_count(), r.axis.len()));
            if let Some((frames, axis)) = live {
                assert_eq!(frames, axis, "the time axis grows with the samples");
                live_frames = live_frames.max(frames);
            }
        }
    }
    assert!(live_frames > 0, "the main panels never showed the recording under way");
    h.run();
    let _ = outlet.wait();
    let state = h.state().state();
    let l = state.session().expect("a session");
    let added = l.session.demonstrations.last().expect("a demonstration");
    assert_eq!(l.session.demonstrations.len(), 3);
    assert_eq!(added.id, "Live_live_1");
    assert_eq!(added.raw, first.raw, "every sample, as sent");
    assert_eq!(added.transcription, ["PoS", "RLS", "Tip", "RLS"]);
    // With a model set, the online hypothesis comes with it, to accept or correct.
    if let Some(set) = l.session.model_sets.last() {
        assert_eq!(added.hypothesis.as_ref().map(|h| h.model_set.as_str()), Some(set.name.as_str()));
    }
    // Shown for correction, as an unsaved (undoable) change.
    assert_eq!(state.view.demo(l).map(|d| d.id.as_str()), Some("Live_live_1"));
}
