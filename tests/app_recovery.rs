//! Issue 6: edits survive the process being killed. A child process (this
//! test binary, running the ignored `child_edits_then_waits`) opens a copy of
//! the sample in the app, edits labels through the keyboard and then waits;
//! the parent kills it with SIGKILL, opens the same folder again, and finds
//! the edits offered back.

mod app_common;

use std::path::PathBuf;
use std::process::Command as Process;
use std::time::{Duration, Instant};

use app_common::{copy_sample, harness_on};
use egui::Key;
use egui_kittest::kittest::Queryable;
use grasplab::model::Segment;

const SESSION_VAR: &str = "GRASPLAB_RECOVERY_CHILD_SESSION";

fn reference0(h: &egui_kittest::Harness<'_, grasplab::ui::GraspApp>) -> Option<Vec<Segment>> {
    h.state().session().and_then(|l| l.session.demonstrations[0].reference.clone())
}

#[test]
fn edits_survive_sigkill_and_are_offered_back() {
    let dir = copy_sample("sigkill");
    let ready = dir.path().join("child-ready.json");
    let exe = std::env::current_exe().expect("the test binary");
    let mut child = Process::new(exe)
        .args(["--exact", "child_edits_then_waits", "--ignored", "--nocapture", "--test-threads=1"])
        .env(SESSION_VAR, dir.path())
        .spawn()
        .expect("start the child");
    let deadline = Instant::now() + Duration::from_secs(180);
    while !ready.exists() {
        if let Some(status) = child.try_wait().expect("poll the child") {
            panic!("the child exited before editing: {status}");
        }
        assert!(Instant::now() < deadline, "the child did not get ready");
        std::thread::sleep(Duration::from_millis(100));
    }
    // SIGKILL: no destructor, no exit handler runs in the child.
    child.kill().expect("kill the child");
    let status = child.wait().expect("reap the child");
    #[cfg(unix)]
    {
        use std::os::unix::process::ExitStatusExt;
        assert_eq!(status.signal(), Some(9), "killed by SIGKILL: {status}");
    }
    let expected: Vec<Segment> =
        serde_json::from_str(&std::fs::read_to_string(&ready).expect("the child's tier")).expect("json");

    let mut h = harness_on(dir.path());
    assert_ne!(reference0(&h).as_ref(), Some(&expected), "the session files were not touched");
    let offer = h.state().recovery_offer().expect("the edits are offered back");
    assert_eq!(offer.edits.len(), 2, "{:?}", offer.edits);
    h.get_by_label("Restore the edits").click();
    h.run();
    assert_eq!(reference0(&h), Some(expected));
    assert!(h.state().is_dirty(), "restored edits are unsaved until saved");
}

/// The child's half: edits, says so, and waits to be killed.
#[test]
#[ignore = "run as a child process by edits_survive_sigkill_and_are_offered_back"]
fn child_edits_then_waits() {
    let Some(dir) = std::env::var_os(SESSION_VAR).map(PathBuf::from) else { return };
    let mut h = harness_on(&dir);
    // Two edits through the keyboard: to the second segment, relabel it (key
    // 1), then split it at the playhead (S).
    h.key_press(Key::PageDown);
    h.run();
    for _ in 0..5 {
        h.key_press(Key::ArrowRight);
    }
    h.run();
    h.key_press(Key::Num1);
    h.run();
    h.key_press(Key::S);
    h.run();
    let tier = reference0(&h).expect("a reference");
    let tmp = dir.join("child-ready.json.tmp");
    std::fs::write(&tmp, serde_json::to_string(&tier).expect("json")).expect("write");
    std::fs::rename(&tmp, dir.join("child-ready.json")).expect("rename");
    // Bounded, in case the parent died: the parent kills us long before.
    std::thread::sleep(Duration::from_secs(600));
}
