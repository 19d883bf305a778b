//! The reducer without a window: commands in, state and effects out. Sessions
//! are simulated in memory, or the bundled sample read in place (never
//! edited) or copied into a temporary folder when a test edits it (edits
//! write a recovery file into the session's folder).

use std::fs;
use std::path::PathBuf;

use super::recovery;
use super::time::TimeView;
use super::*;
use crate::model::label_edit::LabelEdit;
use crate::model::Segment;

fn sample_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("sessions/sample")
}

/// The app on a fresh copy of the sample, saved into a temporary folder
/// (which lives as long as the guard).
fn on_copy() -> (AppState, tempfile::TempDir) {
    let dir = tempfile::tempdir().expect("scratch dir");
    let sample = crate::data::Session::load(&sample_dir()).expect("the sample loads");
    sample.save(dir.path()).expect("a copy saves");
    let mut state = AppState::default();
    assert_eq!(state.open(dir.path()), Vec::new());
    (state, dir)
}

/// The app on a small simulated session held in memory only (for commands that write nothing).
fn on_simulated() -> AppState {
    let session = crate::sim::simulate_session(&crate::sim::CorpusConfig::small(7), "sim").expect("simulates");
    let mut state = AppState::default();
    assert_eq!(state.open_loaded(LoadedSession::from_session(PathBuf::from("<memory>"), session)), Vec::new());
    state
}

fn reference(state: &AppState) -> Vec<Segment> {
    state.shown_demo().and_then(|d| d.reference.clone()).expect("the sample has references")
}

/// Moves the playhead into the middle of the second reference segment.
fn into_second_segment(state: &mut AppState) -> usize {
    let r = reference(state);
    let frame = (r[1].start + r[1].end) / 2;
    state.apply(TimeCommand::JumpStart);
    state.apply(TimeCommand::StepFrames(frame as i64));
    assert_eq!(state.view.frame(), frame);
    frame
}

#[test]
fn seeking_and_stepping_stay_inside_the_recording() {
    let mut s = on_simulated();
    let axis = s.view.axis().clone();
    let last = axis.len() - 1;
    assert_eq!(s.apply(TimeCommand::Seek(1.0)), Vec::new());
    assert_eq!(s.view.frame(), axis.frame_at(1.0));
    s.apply(TimeCommand::Seek(-5.0));
    assert_eq!(s.view.frame(), 0);
    s.apply(TimeCommand::Seek(1e9));
    assert_eq!(s.view.frame(), last);
    s.apply(TimeCommand::JumpStart);
    s.apply(TimeCommand::StepFrames(10));
    assert_eq!(s.view.frame(), 10);
    s.apply(TimeCommand::StepFrames(-100));
    assert_eq!(s.view.frame(), 0);
    s.apply(TimeCommand::JumpEnd);
    assert_eq!(s.view.frame(), last);
}

#[test]
fn segment_steps_walk_the_reference() {
    // The sample read in place: nothing here edits it.
    let mut s = AppState::default();
    assert_eq!(s.open(&sample_dir()), Vec::new());
    let r = reference(&s);
    s.apply(TimeCommand::NextSegment);
    assert_eq!(s.view.frame(), r[1].start);
    s.apply(TimeCommand::NextSegment);
    assert_eq!(s.view.frame(), r[2].start);
    s.apply(TimeCommand::StepFrames(3));
    s.apply(TimeCommand::PrevSegment);
    assert_eq!(s.view.frame(), r[2].start, "to the start of the segment under the playhead");
    s.apply(TimeCommand::PrevSegment);
    assert_eq!(s.view.frame(), r[1].start);
}

#[test]
fn the_view_is_clamped_and_zoom_to_fit_shows_everything() {
    let mut s = on_simulated();
    let duration = s.view.axis().duration();
    s.apply(TimeCommand::SetView(TimeView { start: -3.0, span: 2.0 }));
    assert_eq!(s.view.time_view(), TimeView { start: 0.0, span: 2.0 });
    s.apply(TimeCommand::SetView(TimeView { start: duration, span: 1e9 }));
    assert_eq!(s.view.time_view(), TimeView { start: 0.0, span: duration });
    s.apply(TimeCommand::SetView(TimeView { start: 1.0, span: 0.5 }));
    s.apply(TimeCommand::ZoomToFit);
    assert_eq!(s.view.time_view(), TimeView::fit(duration));
}

#[test]
fn playing_asks_for_repaints_and_advances_with_the_clock() {
    let mut s = on_simulated();
    assert_eq!(s.apply(TimeCommand::TogglePlay), vec![Effect::Repaint]);
    assert!(s.view.playback().playing);
    assert_eq!(s.tick(0.1), vec![Effect::Repaint]);
    assert_eq!(s.view.frame(), s.view.axis().frame_at(0.1));
    s.apply(TimeCommand::SetSpeed(100.0));
    assert_eq!(s.view.playback().speed, 4.0, "clamped to 4x");
    assert_eq!(s.apply(TimeCommand::TogglePlay), Vec::new());
    let paused = s.view.frame();
    assert_eq!(s.tick(0.1), Vec::new());
    assert_eq!(s.view.frame(), paused);
    assert_eq!(s.settings().speed, 4.0, "the speed is saved with the settings");
}

#[test]
fn loop_playback_needs_a_selection_and_stays_inside_it() {
    let mut s = on_simulated();
    assert_eq!(s.apply(TimeCommand::ToggleLoop), Vec::new());
    assert!(!s.view.playback().playing);
    assert!(s.view.status().is_some_and(|m| m.text.contains("Shift-drag")));
    s.apply(TimeCommand::Select(Some((1.2, 1.0))));
    assert_eq!(s.view.selection(), None, "an empty or reversed span selects nothing");
    s.apply(TimeCommand::Select(Some((1.0, 1.2))));
    assert_eq!(s.view.selection(), Some((1.0, 1.2)));
    assert_eq!(s.apply(TimeCommand::ToggleLoop), vec![Effect::Repaint]);
    for _ in 0..50 {
        s.tick(0.02);
        let t = s.view.playback().time;
        assert!((1.0..=1.2).contains(&t), "time {t} left the loop");
    }
    s.apply(TimeCommand::Select(None));
    assert_eq!(s.view.playback().loop_range, None, "clearing the selection ends the loop");
}

#[test]
fn selecting_a_demonstration_shows_it_from_its_start() {
    let mut s = on_simulated();
    s.apply(TimeCommand::Seek(2.0));
    s.apply(TimeCommand::Select(Some((1.0, 2.0))));
    s.apply(ViewCommand::SelectDemo(1));
    assert_eq!(s.view.selected(), 1);
    assert_eq!((s.view.frame(), s.view.selection()), (0, None));
    let d = &s.session().expect("open").session.demonstrations[1];
    assert_eq!(s.view.axis().len(), d.frame_count());
    assert_eq!(s.view.time_view(), TimeView::fit(s.view.axis().duration()));
    s.apply(ViewCommand::SelectDemo(999));
    assert_eq!(s.view.selected(), 1, "an index the session does not have changes nothing");
    s.apply(ViewCommand::ToggleHelp);
    assert!(s.view.help_shown());
}

#[test]
fn edit_undo_redo_restores_the_exact_reference_and_the_recovery_file_follows() {
    let (mut s, dir) = on_copy();
    let original = reference(&s);
    let frame = into_second_segment(&mut s);
    s.apply(EditCommand::RelabelAtCursor("Tpd".into()));
    s.apply(EditCommand::SplitAtCursor);
    let edited = reference(&s);
    assert_eq!(edited.len(), original.len() + 1);
    assert_eq!((edited[1].label.as_str(), edited[1].end + 1, edited[2].start), ("Tpd", frame, frame));
    assert!(s.document.is_dirty());
    // The recovery file was written after the edits and holds them.
    let offer = recovery::read(dir.path()).expect("reads").expect("written after an edit");
    assert_eq!(offer.edits.len(), 2, "{:?}", offer.edits);
    assert_eq!(s.document.history().undo_name().map(|n| n.contains("split")), Some(true));

    s.apply(EditCommand::Undo);
    s.apply(EditCommand::Undo);
    assert_eq!(reference(&s), original, "two undos restore the tier exactly");
    assert!(!s.document.is_dirty());
    assert!(!recovery::path_for(dir.path()).exists(), "nothing unsaved, no recovery file");
    s.apply(EditCommand::Undo);
    assert_eq!(s.view.status().map(|m| m.text.as_str()), Some("Nothing to undo"));

    s.apply(EditCommand::Redo);
    s.apply(EditCommand::Redo);
    assert_eq!(reference(&s), edited, "two redos restore the edits exactly");
    assert!(s.document.is_dirty() && recovery::path_for(dir.path()).is_file());
}

#[test]
fn a_refused_edit_changes_nothing_and_says_why() {
    let (mut s, _dir) = on_copy();
    let before = reference(&s);
    s.apply(EditCommand::Label(LabelEdit::Delete { segment: 999 }));
    assert_eq!(reference(&s), before);
    assert!(s.view.status().is_some_and(|m| m.error && m.text.starts_with("Not changed")));
    let effects = s.apply(EditCommand::ReplaceReference { demo: "no-such-demo".into(), segments: Vec::new() });
    assert!(matches!(&effects[..], [Effect::ShowError { title: "The change was not made", .. }]), "{effects:?}");
    assert!(!s.document.is_dirty());
}

#[test]
fn saving_writes_the_session_and_removes_the_recovery_file() {
    let (mut s, dir) = on_copy();
    s.apply(EditCommand::AcceptHypothesis);
    let accepted = reference(&s);
    assert!(recovery::path_for(dir.path()).is_file());
    assert_eq!(s.apply(FileCommand::Save), Vec::new());
    assert!(!s.document.is_dirty());
    assert!(!recovery::path_for(dir.path()).exists());
    assert!(s.view.status().is_some_and(|m| m.text.starts_with("Saved to")));
    let reread = crate::data::Session::load(dir.path()).expect("the saved session loads");
    assert_eq!(reread.demonstrations[0].reference.as_ref(), Some(&accepted));

    // Save as: the session lives in the new folder from now on.
    let other = tempfile::tempdir().expect("scratch dir");
    s.apply(EditCommand::Undo);
    assert_eq!(s.apply(FileCommand::SaveAs(other.path().to_path_buf())), Vec::new());
    assert_eq!(s.session().map(|l| l.dir.as_path()), Some(other.path()));
    let moved = crate::data::Session::load(other.path()).expect("saved there");
    assert_ne!(moved.demonstrations[0].reference.as_ref(), Some(&accepted), "the undo was saved");
}

#[test]
fn dialogs_are_effects_for_the_shell() {
    let mut none = AppState::default();
    let start = default_session_dir();
    assert_eq!(
        none.apply(FileCommand::OpenSessionDialog),
        vec![Effect::AskFolder(FolderPurpose::OpenSession { start })]
    );
    let effects = none.apply(FileCommand::ShowImportDialog);
    assert!(matches!(&effects[..], [Effect::ShowError { title: "Cannot import", .. }]), "{effects:?}");
    assert_eq!(none.apply(FileCommand::SaveAsDialog), Vec::new(), "nothing to save");

    let mut s = AppState::default();
    assert_eq!(s.open(&sample_dir()), Vec::new());
    let dir = s.session().map(|l| l.dir.clone()).expect("open");
    assert_eq!(
        s.apply(FileCommand::OpenSessionDialog),
        vec![Effect::AskFolder(FolderPurpose::OpenSession { start: dir.clone() })]
    );
    let parent = dir.parent().expect("a parent").to_path_buf();
    assert_eq!(s.apply(FileCommand::SaveAsDialog), vec![Effect::AskFolder(FolderPurpose::SaveAs { start: parent })]);
    assert_eq!(s.apply(FileCommand::ImportTiersDialog), vec![Effect::AskFile(FilePurpose::ImportTiers)]);
    assert_eq!(s.apply(FileCommand::ShowImportDialog), vec![Effect::Show(Window::ImportCsv)]);
    assert_eq!(s.apply(FileCommand::ShowExportDialog), vec![Effect::Show(Window::ExportTiers)]);
    assert_eq!(s.apply(FileCommand::ShowRecordDialog), vec![Effect::Show(Window::Record)]);
    let effects = s.apply(FileCommand::OpenTierFile(PathBuf::from("/no/such/file.TextGrid")));
    assert!(matches!(&effects[..], [Effect::ShowError { title: "Could not read the tiers", .. }]), "{effects:?}");
}

#[test]
fn closing_or_opening_with_unsaved_changes_asks_first() {
    let (mut s, dir) = on_copy();
    assert_eq!(s.apply(FileCommand::RequestClose), vec![Effect::Close], "nothing unsaved: close at once");
    assert!(s.document.close_allowed());

    let (mut s, _dir2) = on_copy();
    s.apply(EditCommand::AcceptHypothesis);
    assert_eq!(s.apply(FileCommand::RequestClose), vec![Effect::CancelClose]);
    assert_eq!(s.document.pending(), Some(&Pending::Close));
    assert_eq!(s.apply(FileCommand::Resolve(Resolution::Cancel)), Vec::new());
    assert!(s.document.pending().is_none() && s.document.is_dirty() && !s.document.close_allowed());

    // Opening another session waits for the answer too; Discard drops the edits and opens it.
    assert_eq!(s.apply(FileCommand::OpenSession(dir.path().to_path_buf())), Vec::new());
    assert_eq!(s.document.pending(), Some(&Pending::Open(dir.path().to_path_buf())));
    assert_eq!(s.apply(FileCommand::Resolve(Resolution::Discard)), Vec::new());
    assert_eq!(s.session().map(|l| l.dir.as_path()), Some(dir.path()));
    assert!(!s.document.is_dirty());

    assert_eq!(s.apply(FileCommand::Quit), vec![Effect::Close]);
    assert!(s.document.quit_requested());
}

#[test]
fn a_session_that_cannot_be_read_is_an_error_effect() {
    let dir = tempfile::tempdir().expect("scratch dir");
    fs::write(dir.path().join("session.json"), "{ not json").expect("write");
    let mut s = AppState::default();
    let effects = s.open(dir.path());
    assert!(matches!(&effects[..], [Effect::ShowError { title: "Could not open the session", .. }]), "{effects:?}");
    assert!(s.session().is_none());
}

#[test]
fn the_inspector_jumps_to_errors_and_filters_them() {
    // The sample read in place: nothing here edits it.
    let mut s = AppState::default();
    assert_eq!(s.open(&sample_dir()), Vec::new());
    let (first, second, cell) = {
        let errs = errors::all_errors(s.session().expect("open"));
        assert!(errs.len() > 1, "the sample's hypotheses make errors");
        ((errs[0].demo, errs[0].start_frame()), (errs[1].demo, errs[1].start_frame()), errs[0].cell())
    };
    s.apply(InspectCommand::PrevError);
    assert_eq!(s.view.status().map(|m| m.text.as_str()), Some("No more errors that way"));
    s.apply(InspectCommand::ShowError(0));
    assert_eq!((s.view.selected(), s.view.frame()), first);
    assert_eq!(s.view.inspector().current, Some(0));
    assert!(s.view.highlight().is_some());
    s.apply(InspectCommand::NextError);
    assert_eq!((s.view.selected(), s.view.frame()), second);
    assert_eq!(s.view.inspector().current, Some(1));
    s.apply(InspectCommand::Filter(Some(cell.clone())));
    assert_eq!(s.view.inspector().filter.as_ref(), Some(&cell));
    s.apply(InspectCommand::ToggleWindow);
    assert!(s.view.inspector().open);
}

#[test]
fn training_needs_a_session_and_its_window_is_the_views() {
    let mut s = AppState::default();
    let request = training_run::RunRequest {
        name: "t".into(),
        spec: crate::pipeline::TrainSpec::thesis(),
        sweep: Vec::new(),
        train_ids: Vec::new(),
        test_ids: Vec::new(),
    };
    s.apply(TrainingCommand::Start(Box::new(request)));
    assert_eq!(s.training.message(), Some("open a session first"));
    assert!(s.training.active().is_none());
    s.apply(TrainingCommand::ToggleWindow);
    assert!(s.view.training_shown());
}

/// Another process's change to the session in `dir`: loads it, lets `change`
/// edit it and saves it (as `grasplab train` or `import csv` would).
fn change_outside(dir: &std::path::Path, change: impl FnOnce(&mut crate::data::Session)) {
    let mut other = crate::data::Session::load(dir).expect("the other process reads the session");
    change(&mut other);
    other.save(dir).expect("the other process saves");
}

#[test]
fn an_outside_change_is_merged_under_unsaved_edits_and_a_save_keeps_both() {
    let (mut s, dir) = on_copy();
    let frame = into_second_segment(&mut s);
    s.apply(EditCommand::RelabelAtCursor("Tpd".into()));
    let edited = reference(&s);
    let shown = s.shown_demo().map(|d| d.id.clone()).expect("a demonstration is shown");
    // A terminal trains a model set and relabels another demonstration meanwhile.
    let other_demo = s.session().map(|l| l.session.demonstrations[3].id.clone()).expect("open");
    change_outside(dir.path(), |o| {
        let mut set = o.model_sets[0].clone();
        set.name = "fromcli".into();
        o.model_sets.push(set);
        let d = o.demonstrations.iter_mut().find(|d| d.id == other_demo).expect("there");
        if let Some(r) = d.reference.as_mut() {
            r[1].label = "PoD".into();
        }
    });
    assert_eq!(s.check_outside_now(), vec![Effect::Repaint]);
    let status = s.view.status().map(|m| m.text.clone()).unwrap_or_default();
    assert!(status.contains("model set \"fromcli\" added"), "{status}");
    assert!(status.contains("labels of 1 demonstration changed"), "{status}");
    assert!(status.contains("unsaved edits are kept"), "{status}");
    let l = s.session().expect("open");
    assert!(l.session.model_sets.iter().any(|m| m.name == "fromcli"), "the new model set is shown");
    assert_eq!(s.shown_demo().map(|d| d.id.clone()), Some(shown), "the same demonstration stays shown");
    assert_eq!(s.view.frame(), frame, "with its playhead");
    assert_eq!(reference(&s), edited, "the unsaved edit is kept");
    assert!(s.document.is_dirty());
    let offer = recovery::read(dir.path()).expect("reads").expect("the edit is still in the recovery file");
    assert_eq!(offer.change().patches.len(), 1, "only the app's own edit is unsaved");
    // One undo still takes the app's edit back (the slot was not touched outside).
    assert_eq!(s.document.history().undo_len(), 1);

    assert_eq!(s.apply(FileCommand::Save), Vec::new());
    let disk = crate::data::Session::load(dir.path()).expect("loads");
    assert!(disk.model_sets.iter().any(|m| m.name == "fromcli"), "the app's save kept the outside model set");
    assert_eq!(disk.demonstrations[0].reference.as_ref(), Some(&edited), "and wrote the app's edit");
    let o = disk.demonstration(&other_demo).and_then(|d| d.reference.as_ref()).expect("labelled");
    assert_eq!(o[1].label, "PoD", "and kept the other process's relabel");
    // The app's own save is not taken for an outside change.
    assert_eq!(s.check_outside_now(), Vec::new());
}

#[test]
fn a_slot_both_sides_changed_keeps_the_apps_value_and_says_so() {
    let (mut s, dir) = on_copy();
    into_second_segment(&mut s);
    s.apply(EditCommand::RelabelAtCursor("Tpd".into()));
    let edited = reference(&s);
    let shown = s.shown_demo().map(|d| d.id.clone()).expect("shown");
    change_outside(dir.path(), |o| {
        let d = o.demonstrations.iter_mut().find(|d| d.id == shown).expect("there");
        if let Some(r) = d.reference.as_mut() {
            r[1].label = "PoD".into();
        }
    });
    assert_eq!(s.check_outside_now(), vec![Effect::Repaint]);
    let status = s.view.status().map(|m| m.text.clone()).unwrap_or_default();
    assert!(status.contains("yours replace the other process's for the reference labels of"), "{status}");
    assert!(status.contains("1 step of undo"), "{status}");
    assert_eq!(reference(&s), edited);
    assert_eq!(s.document.history().undo_len(), 0, "undoing would put back the other process's labels");
    assert!(s.document.is_dirty(), "the app's value differs from the disk's");
}

#[test]
fn a_session_without_outside_changes_is_left_alone() {
    let (mut s, _dir) = on_copy();
    assert!(s.document.is_watching());
    assert_eq!(s.check_outside_now(), Vec::new());
    assert_eq!(s.tick(0.0), Vec::new());
    // A session in memory only has no database to watch.
    let mut m = on_simulated();
    assert!(!m.document.is_watching());
    assert_eq!(m.check_outside_now(), Vec::new());
}

#[test]
fn adapting_to_a_user_runs_in_the_background_and_adopting_it_is_undoable() {
    let (mut s, _dir) = on_copy();
    let session = s.session().map(|l| l.session.clone()).expect("open");
    let base = session.model_sets[0].name.clone();
    let user = session.users[1].id.clone();
    let of = |ids: &[String]| -> Vec<String> {
        ids.iter().filter(|id| session.demonstration(id).is_some_and(|d| d.user == user)).cloned().collect()
    };
    let request = training_run::AdaptRequest {
        name: "adapted".into(),
        base: base.clone(),
        user: user.clone(),
        adapt_ids: of(&session.split.train),
        test_ids: of(&session.split.test),
        options: crate::pipeline::adapt::AdaptOptions::default(),
        curve: Vec::new(),
    };
    s.apply(TrainingCommand::Adapt(Box::new(request.clone())));
    assert!(s.training.active().is_some(), "{:?}", s.training.message());
    s.wait_training();
    assert_eq!(s.training.message(), Some("adapted finished"));
    let run = &s.training.runs()[0];
    let a = run.result.adaptation.as_ref().expect("an adaptation");
    assert_eq!((a.base.as_str(), a.user.as_str()), (base.as_str(), user.as_str()));
    s.apply(TrainingCommand::Adopt(0));
    let l = s.session().expect("open");
    let stored = l.session.model_sets.iter().find(|m| m.name == "adapted").expect("adopted");
    assert_eq!(stored.config["adapted"]["user"], serde_json::json!(user));
    assert_eq!(crate::pipeline::adapt::adapted_set_for(&l.session, &base, &user), Some("adapted"));
    // Undo puts the hypotheses back; the run stays kept until its keep is undone too.
    s.apply(EditCommand::Undo);
    assert!(s.session().expect("open").session.model_sets.iter().any(|m| m.name == "adapted"));
    assert_eq!(s.training.runs().len(), 1);
    s.apply(EditCommand::Undo);
    assert!(s.session().expect("open").session.model_sets.iter().all(|m| m.name != "adapted"));
    assert!(s.training.runs().is_empty(), "an undone keep takes the run out of the list");
    // A request naming another user's demonstration is refused with a message, nothing runs.
    let other = session.demonstrations.iter().find(|d| d.user != user).expect("other").id.clone();
    s.apply(TrainingCommand::Adapt(Box::new(training_run::AdaptRequest { adapt_ids: vec![other], ..request })));
    assert!(s.training.active().is_none());
    assert!(s.training.message().is_some_and(|m| m.contains("not of the user")), "{:?}", s.training.message());
}

/// "Curve: 1, 3, 5, 10" from the form: one run per count the user has,
/// plotted as one series against the unadapted accuracy.
#[test]
fn an_adaptation_curve_from_the_form_gives_one_plotted_point_per_count() {
    let (mut s, _dir) = on_copy();
    let session = s.session().map(|l| l.session.clone()).expect("open");
    let user = session.users[1].id.clone();
    let form = crate::ui::training::AdaptForm { user: Some(user.clone()), ..Default::default() };
    let request = form.curve_request(&session, "curve").expect("a curve");
    let available = crate::pipeline::adapt::first_training_demos(&session, &user, usize::MAX).len();
    let want: Vec<usize> = crate::ui::training::CURVE_COUNTS.into_iter().filter(|&n| n <= available).collect();
    assert!(!want.is_empty());
    assert_eq!(request.curve, want);
    let base = request.base.clone();
    s.apply(TrainingCommand::Adapt(Box::new(request)));
    s.wait_training();
    assert_eq!(s.training.runs().len(), want.len(), "{:?}", s.training.message());
    let (series, before) = crate::ui::training::adaptation_series(s.training.runs(), &user, &base);
    assert!(before.is_some());
    assert_eq!(series.len(), 1, "{series:?}");
    let (name, pts) = series.iter().next().expect("a series");
    assert_eq!(name, "both (bias) supervised");
    assert_eq!(pts.iter().map(|p| p[0] as usize).collect::<Vec<_>>(), want);
    // Another user's view of the same runs is empty.
    let (other, none) = crate::ui::training::adaptation_series(s.training.runs(), "nobody", &base);
    assert!(other.is_empty() && none.is_none());
    // The kept runs ("curve-User2-1", ...) are read back by a fresh list; one
    // named like them ("run-1-User2-1") moves the next name past them, so a
    // new run never replaces a kept one.
    let l = s.session().expect("open");
    let mut fresh = crate::app::training_jobs::TrainingJobs::default();
    fresh.sync(Some((&l.session, &l.dir)));
    assert_eq!(fresh.runs().len(), want.len());
    assert_eq!(fresh.next_name(), "run-1");
    let mut renamed = l.session.clone();
    for m in renamed.model_sets.iter_mut().filter(|m| m.name.starts_with("curve-")) {
        m.name = m.name.replace("curve-", "run-7-");
    }
    let mut fresh = crate::app::training_jobs::TrainingJobs::default();
    fresh.sync(Some((&renamed, &l.dir)));
    assert_eq!(fresh.next_name(), "run-8");
}

#[test]
fn progressive_mode_adapts_after_each_accepted_demonstration_of_the_user() {
    let (mut s, _dir) = on_copy();
    let session = s.session().map(|l| l.session.clone()).expect("open");
    let shown = s.shown_demo().cloned().expect("a demonstration is shown");
    assert!(shown.hypothesis.is_some(), "the sample's demonstrations have hypotheses");
    let test_ids: Vec<String> = session
        .split
        .test
        .iter()
        .filter(|id| session.demonstration(id).is_some_and(|d| d.user == shown.user))
        .cloned()
        .collect();
    let template = training_run::AdaptRequest {
        name: String::new(),
        base: session.model_sets[0].name.clone(),
        user: shown.user.clone(),
        adapt_ids: Vec::new(),
        test_ids: test_ids.clone(),
        options: crate::pipeline::adapt::AdaptOptions::default(),
        curve: Vec::new(),
    };
    s.apply(TrainingCommand::Progressive(Some(Box::new(template))));
    assert!(s.training.active().is_none(), "nothing runs before a demonstration is accepted");
    s.apply(EditCommand::AcceptHypothesis);
    assert!(s.training.active().is_some(), "{:?}", s.training.message());
    s.wait_training();
    let name = format!("progressive-{}-1", shown.user);
    assert_eq!(s.training.message(), Some(format!("{name} finished").as_str()));
    let run = &s.training.runs()[0].result;
    assert_eq!(run.models.name, name);
    assert_eq!(run.adaptation.as_ref().map(|a| a.summary.demos.clone()), Some(vec![shown.id.clone()]));
    assert!(run.test_ids.iter().all(|id| id != &shown.id));
    assert_eq!(s.training.progressive().map(|p| p.accepted.len()), Some(1));
    // Accepting the same demonstration again asks for nothing new; turning it off stops it.
    s.apply(EditCommand::AcceptHypothesis);
    assert!(s.training.active().is_none());
    s.apply(TrainingCommand::Progressive(None));
    assert!(s.training.progressive().is_none());
}
