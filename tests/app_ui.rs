//! The app driven through AccessKit with egui_kittest (no GL: the 3D view is
//! absent here, everything else is real): opening the sample, playback and
//! stepping, selecting a demonstration in the browser.

mod app_common;

use app_common::{harness_on, sample};
use egui::Key;
use egui_kittest::kittest::Queryable;
use egui_kittest::Harness;
use grasplab::ui::{browser, GraspApp};

/// The app on the bundled sample, read in place: these tests do not edit it.
fn harness() -> Harness<'static, GraspApp> {
    harness_on(&sample())
}

#[test]
fn opens_the_sample_on_its_first_demonstration() {
    let h = harness();
    let app = h.state();
    assert!(app.error().is_none(), "{:?}", app.error());
    let loaded = app.session().expect("the sample opens");
    assert_eq!(loaded.session.demonstrations.len(), 16);
    assert_eq!(app.selected(), 0);
    assert_eq!(app.frame(), 0);
    assert!(!app.has_3d(), "kittest has no GL context");
    // The browser lists every demonstration with its tag and error count.
    for k in 0..16 {
        h.get_by_label(&browser::row_label(loaded, k));
    }
    // The hypothesis is printed above the bar.
    let id = app.selected_id().unwrap_or_default().to_string();
    h.get_by_label_contains("hypothesis (thesis-ang-tac):");
    h.get_by_label_contains(&format!("{id} ("));
}

#[test]
fn play_pause_and_stepping_move_the_frame() {
    let mut h = harness();
    h.key_press(Key::Space);
    h.run_steps(4);
    assert!(h.state().playback().playing);
    let played = h.state().frame();
    assert!(played > 0, "playing advanced to frame {played}");
    h.key_press(Key::Space);
    h.run_steps(2);
    assert!(!h.state().playback().playing);
    let paused = h.state().frame();
    h.run_steps(3);
    assert_eq!(h.state().frame(), paused, "paused playback stays put");

    h.key_press(Key::ArrowRight);
    h.run();
    assert_eq!(h.state().frame(), paused + 1);
    h.key_press(Key::ArrowLeft);
    h.key_press(Key::ArrowLeft);
    h.run();
    assert_eq!(h.state().frame(), paused - 1);
    h.key_press(Key::End);
    h.run();
    let last = h.state().session().map(|l| l.session.demonstrations[0].frame_count() - 1);
    assert_eq!(Some(h.state().frame()), last);
    h.key_press(Key::Home);
    h.run();
    assert_eq!(h.state().frame(), 0);

    // The buttons do the same as the keys.
    h.get_by_label("Forward").click();
    h.run();
    assert_eq!(h.state().frame(), 1);
    h.get_by_label("Play").click();
    h.run_steps(3);
    assert!(h.state().playback().playing);
    h.get_by_label("Pause").click();
    h.run_steps(1);
    assert!(!h.state().playback().playing);
}

#[test]
fn next_segment_goes_to_the_next_reference_boundary() {
    let mut h = harness();
    let first_boundary = h
        .state()
        .session()
        .and_then(|l| l.session.demonstrations[0].reference.as_ref().map(|r| r[1].start))
        .expect("the sample has references");
    h.key_press(Key::PageDown);
    h.run();
    assert_eq!(h.state().frame(), first_boundary);
    h.key_press(Key::PageUp);
    h.run();
    assert_eq!(h.state().frame(), 0);
}

#[test]
fn clicking_a_demonstration_in_the_browser_selects_it() {
    let mut h = harness();
    let (label, id) = {
        let loaded = h.state().session().expect("sample");
        (browser::row_label(loaded, 5), loaded.session.demonstrations[5].id.clone())
    };
    h.key_press(Key::End);
    h.run();
    h.get_by_label(&label).click();
    h.run();
    assert_eq!(h.state().selected(), 5);
    assert_eq!(h.state().selected_id(), Some(id.as_str()));
    assert_eq!(h.state().frame(), 0, "a new demonstration starts at its first frame");
}

#[test]
fn the_help_window_lists_the_shortcuts() {
    let mut h = harness();
    h.key_press(Key::F1);
    h.run();
    h.get_by_label("Play / pause");
    h.get_by_label("Start of the next reference segment");
}

#[test]
fn every_help_entry_is_reachable_by_searching_for_it() {
    let mut h = harness();
    h.key_press(Key::F1);
    h.run();
    let table = grasplab::ui::shortcuts::table();
    assert!(!table.is_empty());
    for s in &table {
        let field = h.get_by_role_and_label(egui::accesskit::Role::TextInput, "Search:");
        field.set_text_value_accesskit(s.description);
        h.run();
        assert!(
            h.query_all_by_label(s.description).next().is_some(),
            "{:?} is not found by searching for it in Help",
            s.description
        );
    }
}

#[test]
fn an_unreadable_session_shows_an_error_and_the_app_carries_on() {
    let dir = tempfile::tempdir().expect("tempdir");
    std::fs::write(dir.path().join("session.json"), "{ not json").expect("write");
    let path = dir.path().to_path_buf();
    let mut h =
        Harness::builder().with_size(egui::vec2(1000.0, 700.0)).build_eframe(move |cc| GraspApp::new(cc, Some(&path)));
    h.run();
    assert!(h.state().error().is_some());
    assert!(h.state().session().is_none());
    h.get_by_label("OK").click();
    h.run();
    assert!(h.state().error().is_none());
    h.get_by_label("No session open: Open session…");
}

/// The app at `w` x `h` on the sample, after a few frames (the panels settle
/// on the timeline's measured height).
fn harness_sized(w: f32, h: f32) -> Harness<'static, GraspApp> {
    let path = sample();
    let mut harness =
        Harness::builder().with_size(egui::vec2(w, h)).build_eframe(move |cc| GraspApp::new(cc, Some(&path)));
    for _ in 0..4 {
        harness.run();
    }
    harness
}

#[test]
fn in_a_small_window_the_plots_go_before_the_timeline() {
    // At the usual size both show.
    let big = harness_sized(1280.0, 860.0);
    assert_eq!(big.state().channels().plots_drawn(), 2, "both plots at the usual size");
    for (w, h) in [(500.0, 350.0), (640.0, 480.0)] {
        let small = harness_sized(w, h);
        let t = small.get_by_label("Timeline").rect();
        assert!(t.width() > 100.0 && t.height() > 40.0, "{w}x{h}: the timeline is drawn: {t:?}");
        assert!(t.top() >= 0.0 && t.bottom() <= h, "{w}x{h}: inside the window: {t:?}");
        // Its playback buttons too.
        let play = small.get_by_label("Play").rect();
        assert!(play.bottom() <= h, "{w}x{h}: {play:?}");
    }
    // At 500x350 no plot fits beside the timeline and the pads' minimum.
    let small = harness_sized(500.0, 350.0);
    assert_eq!(small.state().channels().plots_drawn(), 0);
}

#[test]
fn the_timeline_reads_well_header_tooltips_legend_go_to_and_tier_toggles() {
    let copy = app_common::copy_sample("readability");
    let mut h = harness_on(copy.path());
    let header = |h: &Harness<'static, GraspApp>| {
        let l = h.state().session().expect("open");
        let d = &l.session.demonstrations[h.state().selected()];
        let labels: Vec<String> =
            d.reference.as_ref().expect("the sample has reference labels").iter().map(|s| s.label.clone()).collect();
        format!("{} ({}): reference  {}", d.id, d.user, labels.join(" "))
    };
    // The header shows the reference tier, and follows a relabel.
    h.get_by_label(&header(&h));
    h.state_mut().apply(grasplab::app::EditCommand::RelabelAtCursor("Tip".into()));
    h.run();
    assert!(header(&h).contains("reference  Tip"), "{}", header(&h));
    h.get_by_label(&header(&h));

    // The legend names the colours; a checkbox per tier.
    for text in ["silence", "grasp", "release", "garbage", "insertion", "deletion", "substitution"] {
        h.get_by_label(text);
    }
    // A segment's tooltip: its tier, label, start, end, duration and score.
    let t = h.get_by_label("Timeline").rect();
    let axis_x = |h: &Harness<'static, GraspApp>, sec: f64| {
        let v = h.state().view();
        let left = t.left() + grasplab::ui::timeline::MARGIN;
        left + ((sec - v.start) / v.span) as f32 * (t.right() - left)
    };
    let (seg_label, t0): (String, f64) = {
        let l = h.state().session().expect("open");
        let d = &l.session.demonstrations[h.state().selected()];
        let s = &d.reference.as_ref().expect("reference")[1];
        (s.label.clone(), d.timestamps[s.start] - d.timestamps[0])
    };
    // The reference tier is the second, 22 + 14 points below the top.
    let x = axis_x(&h, t0 + 0.05);
    h.hover_at(egui::pos2(x, t.top() + 36.0 + 11.0));
    h.run();
    h.run();
    h.get_by_label_contains(&format!("reference: {seg_label}\n{t0:.2} s to "));
    h.get_by_label_contains(" s), frames ");
    // Over the names' column: the tier's whole name and what it is for.
    h.hover_at(egui::pos2(t.left() + 10.0, t.top() + 36.0 + 11.0));
    h.run();
    h.run();
    h.get_by_label_contains("reference (the tier you edit");

    // The sample is simulated: its ground truth is a tier too.
    let has_truth = h.state().session().expect("open").session.demonstrations[h.state().selected()].truth.is_some();
    assert!(has_truth, "the sample keeps the simulator's truth");
    h.get_by_role_and_label(egui::accesskit::Role::CheckBox, "truth");
    // Hiding the hypothesis tier: one tier less, and back.
    let tall = h.get_by_label("Timeline").rect().height();
    h.get_by_role_and_label(egui::accesskit::Role::CheckBox, "hypothesis").click();
    h.run();
    assert!(h.state().state().view.tier_hidden("hypothesis"));
    assert!(h.get_by_label("Timeline").rect().height() < tall - 20.0);
    h.get_by_role_and_label(egui::accesskit::Role::CheckBox, "hypothesis").click();
    h.run();
    assert_eq!(h.get_by_label("Timeline").rect().height(), tall);

    // Go to a time: typed seconds (or m:ss) and Enter move the playhead.
    h.get_by_label(grasplab::ui::playback::GO_TO_TIME).click();
    h.run();
    h.get_by_label(grasplab::ui::playback::GO_TO_TIME).type_text("2.5");
    h.run();
    h.key_press(Key::Enter);
    h.run();
    assert!((h.state().playback().time - 2.5).abs() < 0.02, "{}", h.state().playback().time);

    // The control bar is one line at 1280 px (nothing wraps under Start).
    let start = h.get_by_label("Start").rect();
    for other in ["End", "Forward"] {
        assert!((h.get_by_label(other).rect().top() - start.top()).abs() < 1.0, "{other} wrapped");
    }
    let readout = h.get_by_label_contains(" s / ").rect();
    assert!((readout.center().y - start.center().y).abs() < 4.0, "the readout wrapped: {readout:?} vs {start:?}");

    // Messages go to the status bar at the bottom, not the menu bar.
    h.state_mut().apply(grasplab::app::FileCommand::Save);
    h.run();
    let status = h.get_by_label_contains("Saved to").rect();
    assert!(status.top() > t.bottom(), "the status is below the timeline: {status:?}");
}
