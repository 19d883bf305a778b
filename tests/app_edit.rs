//! Label correction in the app, driven through egui_kittest: dragging a
//! boundary, relabelling, splitting, merging and deleting at the playhead, undo
//! and redo, saving, the unsaved-changes question, the recovery file, and the
//! error inspector. Every test works on a copy of the bundled sample, since
//! edits write a recovery file into the session folder.

mod app_common;

use app_common::{copy_sample, harness_on};
use egui::{Key, Modifiers, Pos2};
use egui_kittest::kittest::Queryable;
use egui_kittest::Harness;
use grasplab::app::{recovery, EditCommand, FileCommand, Resolution, TimeCommand};
use grasplab::data::Session;
use grasplab::model::Segment;
use grasplab::ui::GraspApp;

fn reference(h: &Harness<'_, GraspApp>) -> Vec<Segment> {
    let app = h.state();
    let l = app.session().expect("open");
    l.session.demonstrations[app.selected()].reference.clone().expect("the sample has references")
}

/// Where the boundary before frame `frame` is on the reference tier.
fn boundary_pos(h: &Harness<'_, GraspApp>, frame: usize) -> Pos2 {
    let r = h.get_by_label("Timeline").rect();
    let app = h.state();
    let d = &app.session().expect("open").session.demonstrations[app.selected()];
    let t = d.timestamps[frame] - d.timestamps[0];
    let (left, width) = (r.left() + 76.0, r.width() - 76.0);
    let x = app.view().x_of(t, left, width);
    // The reference is the second tier: 22 px tiers with a 14 px strip between them.
    Pos2::new(x, r.top() + 22.0 + 14.0 + 11.0)
}

fn drag(h: &mut Harness<'_, GraspApp>, from: Pos2, to: Pos2) {
    h.hover_at(from);
    h.run();
    h.drag_at(from);
    h.run();
    for k in 1..=5 {
        let t = k as f32 / 5.0;
        h.hover_at(Pos2::new(from.x + (to.x - from.x) * t, from.y));
        h.run();
    }
    h.drop_at(to);
    h.run();
}

#[test]
fn dragging_a_shared_boundary_moves_both_neighbours_and_undo_restores_it() {
    let dir = copy_sample("drag");
    let mut h = harness_on(dir.path());
    let before = reference(&h);
    let b = before[0].end + 1; // the boundary between the first two segments
    let from = boundary_pos(&h, b);
    let to = Pos2::new(from.x + 40.0, from.y);
    drag(&mut h, from, to);
    let after = reference(&h);
    assert!(after[0].end > before[0].end, "the boundary moved right: {:?} -> {:?}", before[0], after[0]);
    assert_eq!(after[0].end + 1, after[1].start, "still shared");
    assert_eq!(after[1].end, before[1].end);
    assert_eq!(after.len(), before.len());
    assert!(h.state().is_dirty());
    assert!(recovery::path_for(dir.path()).is_file(), "the edit went to the recovery file");

    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run();
    assert_eq!(reference(&h), before, "undone");
    assert!(!h.state().is_dirty());
    assert!(!recovery::path_for(dir.path()).exists(), "nothing unsaved, no recovery file");

    h.key_press_modifiers(Modifiers::COMMAND | Modifiers::SHIFT, Key::Z);
    h.run();
    assert_eq!(reference(&h), after, "redone");
}

#[test]
fn relabel_split_merge_and_delete_at_the_playhead_are_undoable() {
    let dir = copy_sample("keys");
    let mut h = harness_on(dir.path());
    let original = reference(&h);
    // Into the middle of the second reference segment.
    h.key_press(Key::PageDown);
    h.run();
    for _ in 0..5 {
        h.key_press(Key::ArrowRight);
    }
    h.run();
    let frame = h.state().frame();
    assert!(frame > original[1].start && frame <= original[1].end, "frame {frame} in {:?}", original[1]);

    let first_class = h.state().session().expect("open").session.inventory.names().next().unwrap_or("").to_string();
    h.key_press(Key::Num1);
    h.run();
    assert_eq!(reference(&h)[1].label, first_class, "key 1 relabels as the first class");

    h.key_press(Key::S);
    h.run();
    let split = reference(&h);
    assert_eq!(split.len(), original.len() + 1);
    assert_eq!((split[1].end + 1, split[2].start), (frame, frame));

    h.key_press(Key::M);
    h.run();
    assert_eq!(reference(&h).len(), original.len(), "merged back");

    h.key_press(Key::Delete);
    h.run();
    let deleted = reference(&h);
    assert_eq!(deleted.len(), original.len() - 1);
    assert_eq!(deleted[0].start, original[0].start);

    for _ in 0..4 {
        h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
        h.run();
    }
    assert_eq!(reference(&h), original, "four undos restore the tier");
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run();
    assert_eq!(h.state().status().map(|s| s.text.as_str()), Some("Nothing to undo"));
}

#[test]
fn the_context_menu_relabels_the_segment_under_the_pointer() {
    let dir = copy_sample("menu");
    let mut h = harness_on(dir.path());
    let before = reference(&h);
    let mid = (before[1].start + before[1].end) / 2;
    let p = boundary_pos(&h, mid);
    h.hover_at(p);
    h.run();
    h.event(egui::Event::PointerButton {
        pos: p,
        button: egui::PointerButton::Secondary,
        pressed: true,
        modifiers: Modifiers::NONE,
    });
    h.event(egui::Event::PointerButton {
        pos: p,
        button: egui::PointerButton::Secondary,
        pressed: false,
        modifiers: Modifiers::NONE,
    });
    h.run();
    h.get_by_label("Relabel as").hover();
    h.run();
    h.get_by_label("GARBAGE").click();
    h.run();
    let after = reference(&h);
    assert_eq!(after[1].label, "GARBAGE");
    assert_eq!(h.state().undo_name().map(|s| s.contains("relabel")), Some(true));
}

#[test]
fn accepting_the_hypothesis_replaces_the_reference_and_saving_keeps_it() {
    let dir = copy_sample("accept");
    let mut h = harness_on(dir.path());
    let hyp = {
        let app = h.state();
        app.session().expect("open").session.demonstrations[0].hypothesis.clone().expect("a hypothesis").segments
    };
    h.state_mut().apply(EditCommand::AcceptHypothesis);
    h.run();
    assert_eq!(reference(&h), hyp);
    let counts = h.state().session().and_then(|l| l.counts[0]).expect("scored");
    assert_eq!(counts.s + counts.d + counts.i, 0, "the hypothesis scores perfectly against itself");

    h.key_press_modifiers(Modifiers::COMMAND, Key::S);
    h.run();
    assert!(!h.state().is_dirty());
    assert!(!recovery::path_for(dir.path()).exists());
    let reread = Session::load(dir.path()).expect("saved session loads");
    assert_eq!(reread.demonstrations[0].reference.as_ref(), Some(&hyp));
}

#[test]
fn closing_with_unsaved_changes_asks_first() {
    let dir = copy_sample("close");
    let mut h = harness_on(dir.path());
    h.state_mut().apply(EditCommand::AcceptHypothesis);
    h.run();
    h.state_mut().apply(FileCommand::RequestClose);
    h.run();
    assert!(h.state().pending().is_some());
    h.get_by_label_contains("unsaved changes. Save them before closing?");
    h.get_by_label("Cancel").click();
    h.run();
    assert!(h.state().pending().is_none());
    assert!(h.state().is_dirty(), "cancel keeps the edits");

    // Opening another session asks too; Save saves and then opens it.
    let other = copy_sample("close_other");
    h.state_mut().apply(FileCommand::OpenSession(other.path().to_path_buf()));
    h.run();
    assert!(h.state().pending().is_some());
    h.state_mut().apply(FileCommand::Resolve(Resolution::Save));
    h.run();
    assert_eq!(h.state().session().map(|l| l.dir.clone()), Some(other.path().to_path_buf()));
    let saved = Session::load(dir.path()).expect("loads");
    assert_eq!(
        saved.demonstrations[0].reference,
        saved.demonstrations[0].hypothesis.as_ref().map(|x| x.segments.clone())
    );
}

#[test]
fn edits_left_in_a_recovery_file_are_offered_back() {
    let dir = copy_sample("recover");
    let edited = {
        let mut h = harness_on(dir.path());
        h.state_mut().apply(EditCommand::AcceptHypothesis);
        h.run();
        reference(&h)
        // Dropped without saving, as if the process had died.
    };
    let mut h = harness_on(dir.path());
    assert_ne!(reference(&h), edited, "the file on disk is unchanged");
    assert!(h.state().recovery_offer().is_some());
    h.get_by_label("Restore the edits").click();
    h.run();
    assert_eq!(reference(&h), edited);
    assert!(h.state().is_dirty());
    // Restoring is itself undoable.
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run();
    assert_ne!(reference(&h), edited);
}

#[test]
fn the_error_inspector_lists_errors_and_jumps_to_them() {
    let dir = copy_sample("inspector");
    let mut h = harness_on(dir.path());
    h.key_press(Key::E);
    h.run();
    assert!(h.state().inspector().open);
    let (rows, first) = {
        let l = h.state().session().expect("open");
        let errs = grasplab::app::errors::all_errors(l);
        assert!(!errs.is_empty(), "the sample's hypotheses make errors");
        let first = errs[0];
        (
            errs.iter().map(|e| grasplab::ui::inspector::row_label(l, e)).collect::<Vec<_>>(),
            (first.demo, first.start_frame()),
        )
    };
    h.get_by_label(&rows[0]).click();
    h.run();
    assert_eq!((h.state().selected(), h.state().frame()), first);
    assert!(h.state().highlight().is_some());

    // N walks forward through the same list.
    h.key_press(Key::N);
    h.run();
    assert_eq!(h.state().inspector().current, Some(1).filter(|_| rows.len() > 1).or(Some(0)));

    // A confusion cell filters the table.
    let cell = {
        let l = h.state().session().expect("open");
        grasplab::app::errors::all_errors(l)[0].cell()
    };
    h.get_by_label_contains(&cell.describe()).click();
    h.run();
    assert_eq!(h.state().inspector().filter.as_ref(), Some(&cell));
    h.get_by_label_contains(&format!("Showing {} only", cell.describe()));
}

#[test]
fn loop_playback_stays_inside_the_selection() {
    let dir = copy_sample("loop");
    let mut h = harness_on(dir.path());
    h.state_mut().apply(TimeCommand::Select(Some((1.0, 1.2))));
    h.state_mut().apply(TimeCommand::ToggleLoop);
    assert!(h.state().playback().playing);
    for _ in 0..40 {
        h.step();
        let t = h.state().playback().time;
        assert!((1.0..=1.2).contains(&t), "time {t} left the loop");
    }
}

#[test]
fn error_counts_agree_across_browser_errors_window_and_n() {
    // Two model sets' hypotheses side by side, as after adopting a run on
    // the test split: the training split keeps the older set's.
    let dir = copy_sample("counts");
    let mut s = Session::load(dir.path()).expect("the copy loads");
    let train = s.split.train.clone();
    for d in &mut s.demonstrations {
        if let (true, Some(h)) = (train.contains(&d.id), &mut d.hypothesis) {
            h.model_set = "older".into();
        }
    }
    s.save(dir.path()).expect("saves");
    let mut h = harness_on(dir.path());
    let (tallies, all, marks, rows) = {
        let l = h.state().session().expect("open");
        let tallies = grasplab::app::errors::tallies(l);
        let all = grasplab::app::errors::all_errors(l).len();
        let n = l.session.demonstrations.len();
        let marks: usize = (0..n).map(|k| grasplab::app::errors::marks_of(l, k).len()).sum();
        let rows: usize = l.counts.iter().flatten().map(|c| c.s + c.d + c.i).sum();
        (tallies, all, marks, rows)
    };
    assert_eq!(tallies.len(), 2, "one count per model set, never summed: {tallies:?}");
    assert!(tallies.iter().any(|t| t.model_set == "older" && t.train == t.demos));
    let counted: usize = tallies.iter().map(|t| t.errors()).sum();
    assert!(counted > 0);
    // The browser's rows, its per-set lines, the list and the timeline marks: one set.
    assert_eq!((rows, all, marks), (counted, counted, counted));
    for t in &tallies {
        h.get_by_label(&t.describe());
    }
    // The Errors window shows the same lines (so each is there twice now).
    h.key_press(Key::E);
    h.run();
    for t in &tallies {
        assert_eq!(h.get_all_by_label(&t.describe()).count(), 2, "{}", t.describe());
    }
    h.get_by_label_contains(&format!("{counted} errors listed"));
    // N from the first frame of the first demonstration visits every marked error once.
    h.state_mut().apply(grasplab::app::ViewCommand::SelectDemo(0));
    h.state_mut().apply(TimeCommand::Seek(0.0));
    h.run();
    let mut visited = Vec::new();
    for _ in 0..counted + 5 {
        let before = h.state().inspector().current;
        h.key_press(Key::N);
        h.run();
        let now = h.state().inspector().current;
        if now == before {
            break;
        }
        visited.push(now);
    }
    // Every one, in the list's order (errors starting at one frame too).
    let expected: Vec<Option<usize>> = (0..counted).map(Some).collect();
    assert_eq!(visited, expected, "N stops at every marked error");
}
