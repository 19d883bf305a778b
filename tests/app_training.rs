//! The training window driven through AccessKit (issue 4 items 8 and 10):
//! a small run on the bundled sample trains in the background, its results
//! show, a run can be adopted, cancelled, or refused, and a sweep plots
//! accuracy against states. Runs are awaited by stepping the harness until
//! the app reports the run done, within a generous step bound; nothing here
//! asserts on time.

mod app_common;

use std::time::{Duration, Instant};

use egui::Role;
use egui_kittest::kittest::Queryable;
use egui_kittest::Harness;
use grasplab::app::{EditCommand, FileCommand, TrainingCommand, ViewCommand};
use grasplab::ui::training::accuracy_cell;
use grasplab::ui::{browser, GraspApp};

/// Steps allowed for a run to end; each step sleeps 10 ms, so this is over a
/// minute of wall time, far more than a small run needs even on a busy machine.
const MAX_STEPS: usize = 8000;

/// The app on a copy of the sample (adopting a run is an edit, and edits
/// write a recovery file into the session folder); keep the folder alive.
fn harness() -> (Harness<'static, GraspApp>, tempfile::TempDir) {
    let copy = app_common::copy_sample("training");
    let dir = copy.path().to_path_buf();
    let mut h =
        Harness::builder().with_size(egui::vec2(1400.0, 1000.0)).build_eframe(move |cc| GraspApp::new(cc, Some(&dir)));
    h.run();
    h.get_by_label("Train…").click();
    h.run();
    (h, copy)
}

/// [`harness`] with the form's own settings chosen instead of the default recipe.
fn custom_harness() -> (Harness<'static, GraspApp>, tempfile::TempDir) {
    let (mut h, copy) = harness();
    h.get_by_label("these settings").click();
    h.run();
    (h, copy)
}

fn model_set_names(h: &Harness<'_, GraspApp>) -> Vec<String> {
    h.state().session().map(|l| l.session.model_sets.iter().map(|m| m.name.clone()).collect()).unwrap_or_default()
}

/// Whether none of `ids` shows `run`'s hypothesis (the run is not adopted).
fn not_adopted(h: &Harness<'_, GraspApp>, run: &str, ids: &[String]) -> bool {
    let loaded = h.state().session().expect("open");
    ids.iter().all(|id| {
        let d = loaded.session.demonstration(id).expect("test demo");
        d.hypothesis.as_ref().is_none_or(|x| x.model_set != run)
    })
}

/// Sets a labelled number field the way assistive technology does.
fn set_number(h: &mut Harness<'_, GraspApp>, label: &str, value: f64) {
    h.get_by_role_and_label(Role::SpinButton, label).set_value_accesskit(value);
    h.run();
}

/// Steps until the run under way has ended; returns the steps taken.
fn wait_for_run(h: &mut Harness<'_, GraspApp>) -> usize {
    for step in 1..=MAX_STEPS {
        h.step();
        if h.state().jobs().active().is_none() {
            h.run();
            return step;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    panic!("the run did not end within {MAX_STEPS} steps");
}

#[test]
fn a_small_run_trains_in_the_background_and_shows_its_results() {
    let (mut h, _copy) = custom_harness();
    let before = model_set_names(&h);
    // A small system: 3 states, 3 passes (penalty tuning stays on: on 8
    // training demonstrations it takes a fraction of a second).
    for group in ["Grasps", "RLS", "GARBAGE"] {
        set_number(&mut h, group, 3.0);
    }
    set_number(&mut h, "Iterations", 3.0);
    h.get_by_label("Start training").click();
    h.run();
    assert!(h.state().jobs().active().is_some(), "{:?}", h.state().jobs().message());
    let t = Instant::now();
    let steps = wait_for_run(&mut h);
    eprintln!("the small run ended after {steps} steps, {:.2} s", t.elapsed().as_secs_f64());

    let jobs = &h.state().jobs();
    assert_eq!(jobs.message(), Some("run-1 finished"));
    h.get_by_label("run-1 finished");
    assert_eq!(jobs.runs().len(), 1);
    let run = jobs.runs()[0].result.clone();
    // The form's choices reached the engine.
    assert_eq!(run.models.spec.iterations, 3);
    assert_eq!(run.states, 3);
    assert_eq!(run.models.report.iterations.len(), 3);
    assert!(run.models.spec.tune_penalty);
    // The test split was recognised: 8 demonstrations of 3 grasps each.
    assert_eq!(run.test_ids.len(), 8);
    assert_eq!(run.evaluation.counts.n, 24);
    // The thesis-style table: a row per user and the overall row.
    h.get_by_label("all users");
    h.get_by_label(&accuracy_cell(&run.evaluation.counts));
    assert_eq!(run.per_user.len(), 4);
    for c in run.per_user.values() {
        assert!(!h.get_all_by_label(&accuracy_cell(c)).collect::<Vec<_>>().is_empty());
    }
    h.get_by_label_contains("grasp start / end error");
    // The confusion matrix: click a cell and its errors are listed.
    let conf = &run.evaluation.confusion;
    let (r, c) = (0..conf.labels.len())
        .flat_map(|r| (0..conf.labels.len()).map(move |c| (r, c)))
        .find(|&(r, c)| conf.counts[r][c] > 0)
        .expect("some grasp was recognised");
    let cell = format!("{} recognised as {}: {}", conf.labels[r], conf.labels[c], conf.counts[r][c]);
    // Lower in the window's scroll area than the harness shows: click through AccessKit.
    h.get_by_label(&cell).click_accesskit();
    h.run();
    let (rl, hl) = (Some(conf.labels[r].clone()), Some(conf.labels[c].clone()));
    let errors = run.evaluation.errors.iter().filter(|e| e.reference == rl && e.hypothesis == hl).count();
    assert_eq!(errors, if r == c { 0 } else { conf.counts[r][c] });
    h.get_by_label(&format!("{} recognised as {}: {errors} errors", conf.labels[r], conf.labels[c]));
    // The run is kept with the session (its model set beside the others),
    // but the demonstrations' hypotheses stay the adopted ones until it is adopted.
    let mut expected = before.clone();
    expected.push("run-1".into());
    assert_eq!(model_set_names(&h), expected);
    assert!(not_adopted(&h, "run-1", &run.test_ids));

    h.get_by_label("Adopt run-1").click_accesskit();
    h.run();
    assert_eq!(model_set_names(&h), expected);
    let loaded = h.state().session().expect("still open");
    for id in &run.test_ids {
        let d = loaded.session.demonstration(id).expect("test demo");
        assert_eq!(d.hypothesis.as_ref().map(|x| x.model_set.as_str()), Some("run-1"));
    }
    // The browser's error counts are the run's for the test demonstrations.
    for (k, d) in loaded.session.demonstrations.iter().enumerate() {
        if let Some(c) = run.evaluation.per_utterance.get(&d.id) {
            assert_eq!(loaded.counts[k], Some(*c), "{}", d.id);
        }
        h.get_by_label(&browser::row_label(loaded, k));
    }
    h.get_by_label_contains("adopted run-1");
}

#[test]
fn a_cancelled_run_leaves_the_models_untouched_and_says_so() {
    let (mut h, _copy) = custom_harness();
    let before = model_set_names(&h);
    h.state_mut().training_mut().form.iterations = 400;
    h.get_by_label("Start training").click();
    h.run();
    // Cancel once training is under way (the engine reports progress).
    let mut started = false;
    for _ in 0..MAX_STEPS {
        h.step();
        if h.state().jobs().active().is_some_and(|r| r.status().progress.is_some()) {
            started = true;
            break;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    assert!(started, "the run never reported progress");
    h.get_by_label_contains("run-1: training, pass");
    h.get_by_label("Cancel").click();
    wait_for_run(&mut h);
    let jobs = &h.state().jobs();
    assert!(jobs.runs().is_empty());
    let m = jobs.message().expect("a message").to_string();
    assert!(m.contains("cancelled") && m.contains("unchanged"), "{m}");
    h.get_by_label(&m);
    assert_eq!(model_set_names(&h), before);
}

#[test]
fn a_run_without_training_data_is_refused_in_the_window() {
    let (mut h, _copy) = custom_harness();
    let before = model_set_names(&h);
    for u in ["User1", "User2", "User3", "User4"] {
        h.get_by_role_and_label(Role::CheckBox, u).click();
        h.run();
    }
    h.get_by_label("Start training").click();
    h.run();
    assert!(h.state().jobs().active().is_none());
    h.get_by_label_contains("not started: no demonstrations to train on");
    assert_eq!(model_set_names(&h), before);
}

#[test]
fn a_sweep_plots_accuracy_against_states() {
    let (mut h, _copy) = custom_harness();
    set_number(&mut h, "Iterations", 2.0);
    h.get_by_role_and_label(Role::TextInput, "over states").set_text_value_accesskit("2, 4");
    h.run();
    h.get_by_label("Start sweep").click();
    h.run();
    wait_for_run(&mut h);
    let jobs = &h.state().jobs();
    assert_eq!(jobs.message(), Some("run-1 finished"));
    let got: Vec<(usize, String)> = jobs.runs().iter().map(|r| (r.result.states, r.name().to_string())).collect();
    assert_eq!(got, vec![(2, "run-1-s2".to_string()), (4, "run-1-s4".to_string())]);
    assert!(jobs.runs().iter().all(|r| r.sweep.as_deref() == Some("run-1")));
    h.get_by_label("Accuracy against emitting states");
    // Both systems side by side in the table.
    h.get_by_label("Adopt run-1-s2");
    h.get_by_label("Adopt run-1-s4");
}

#[test]
fn adapting_to_a_user_shows_the_accuracy_before_and_after_and_adopts() {
    let (mut h, _copy) = custom_harness();
    let before = model_set_names(&h);
    h.get_by_label("Adapt to this user").click_accesskit();
    h.run();
    set_number(&mut h, "demonstrations", 1.0);
    h.get_by_label("Adapt").click_accesskit();
    h.run();
    assert!(h.state().jobs().active().is_some(), "{:?}", h.state().jobs().message());
    wait_for_run(&mut h);
    let jobs = h.state().jobs();
    assert_eq!(jobs.message(), Some("run-1-User1 finished"));
    let run = jobs.runs()[0].result.clone();
    let a = run.adaptation.as_ref().expect("an adaptation run");
    assert_eq!((a.user.as_str(), a.summary.demos.len()), ("User1", 1));
    assert_eq!(run.per_user.keys().collect::<Vec<_>>(), vec!["User1"]);
    // The section says before and after; the table has the before row.
    h.get_by_label_contains(&format!("User1's test demonstrations {} before", accuracy_cell(&a.before.counts)));
    h.get_by_label("before adaptation");
    let mut expected = before.clone();
    expected.push("run-1-User1".into());
    assert_eq!(model_set_names(&h), expected, "the run is kept with the session");
    assert!(not_adopted(&h, "run-1-User1", &run.test_ids), "no hypothesis changes until adopted");
    h.get_by_label("Adopt run-1-User1").click_accesskit();
    h.run();
    assert_eq!(model_set_names(&h), expected);
    assert!(!not_adopted(&h, "run-1-User1", &run.test_ids));
}

#[test]
fn runs_are_kept_with_the_session_and_shown_as_a_tier() {
    let (mut h, copy) = custom_harness();
    for group in ["Grasps", "RLS", "GARBAGE"] {
        set_number(&mut h, group, 3.0);
    }
    set_number(&mut h, "Iterations", 2.0);
    h.get_by_label("Start training").click();
    h.run();
    wait_for_run(&mut h);
    let run = h.state().jobs().runs()[0].result.clone();
    assert!(h.state().is_dirty(), "keeping the run is a change of the session");
    assert_eq!(h.state().undo_name(), Some("keep run-1"));

    // Undo takes it out of the session and the window; redo brings it back.
    h.state_mut().apply(EditCommand::Undo);
    h.run();
    assert!(h.state().jobs().runs().is_empty() && !model_set_names(&h).contains(&"run-1".to_string()));
    h.state_mut().apply(EditCommand::Redo);
    h.run();
    assert_eq!(h.state().jobs().runs().len(), 1);

    // "Show run-1": its hypotheses as a tier below the reference (one more tier).
    let one_test_demo = run.test_ids[0].clone();
    let k = h.state().session().expect("open").session.demonstrations.iter().position(|d| d.id == one_test_demo);
    h.state_mut().apply(ViewCommand::SelectDemo(k.expect("the test demonstration")));
    h.run();
    let before = h.get_by_label("Timeline").rect().height();
    h.get_by_label("Show run-1").click_accesskit();
    h.run();
    assert_eq!(h.state().state().view.shown_run(), Some("run-1"));
    let after = h.get_by_label("Timeline").rect().height();
    assert!(after > before + 20.0, "a third tier: {before} -> {after}");
    h.get_by_label("Bottom tier: the hypotheses of training run run-1");

    // Saved and opened again (a restart): the run is listed with its scores.
    h.state_mut().apply(FileCommand::Save);
    h.run();
    assert!(!h.state().is_dirty());
    drop(h);
    let dir = copy.path().to_path_buf();
    let mut again =
        Harness::builder().with_size(egui::vec2(1400.0, 1000.0)).build_eframe(move |cc| GraspApp::new(cc, Some(&dir)));
    again.run();
    let runs = again.state().jobs().runs().to_vec();
    assert_eq!(runs.len(), 1, "the kept run is listed after a restart");
    let r = &runs[0].result;
    assert_eq!((r.models.name.as_str(), r.states), ("run-1", 3));
    assert_eq!(r.hypotheses, run.hypotheses);
    assert_eq!(r.test_ids, run.test_ids);
    assert_eq!(r.evaluation.counts, run.evaluation.counts);
    assert_eq!(r.per_user, run.per_user);
    assert_eq!(again.state().jobs().next_name(), "run-2", "a new run does not take the kept run's name");
    // It can be adopted from there.
    again.state_mut().apply(TrainingCommand::Adopt(0));
    again.run();
    assert!(!not_adopted(&again, "run-1", &r.test_ids));
}

#[test]
fn the_window_trains_with_the_default_recipe_unless_asked_otherwise() {
    let (mut h, _copy) = harness();
    h.get_by_label("Start training").click();
    h.run();
    assert!(h.state().jobs().active().is_some(), "{:?}", h.state().jobs().message());
    wait_for_run(&mut h);
    let run = h.state().jobs().runs()[0].result.clone();
    let spec = &run.models.spec;
    // `grasplab train`'s defaults: started from the data, angles normalised per user.
    assert_eq!(spec.init, grasplab::pipeline::InitMode::Auto);
    assert!(spec.user_norm.as_ref().is_some_and(|n| n.is_fitted()));
    assert!(spec.features.pad_baseline);
    assert!(run.models.report.notes.iter().any(|n| n.contains("normalised per user")), "{:?}", run.models.report.notes);
}
