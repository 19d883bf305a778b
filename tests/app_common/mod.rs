//! Shared by the app's kittest tests: a scratch copy of the bundled sample
//! session (edits write a recovery file into the session folder, which must
//! never be the repository's) and a harness opened on a folder.

#![allow(dead_code)]

use std::fs;
use std::path::{Path, PathBuf};

use egui_kittest::Harness;
use grasplab::ui::GraspApp;

/// The bundled sample session.
pub fn sample() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("sessions/sample")
}

/// A fresh copy of the sample in a temporary folder (removed when dropped).
pub fn copy_sample(name: &str) -> tempfile::TempDir {
    let dir = tempfile::Builder::new().prefix(&format!("grasplab_{name}_")).tempdir().expect("scratch dir");
    copy_dir(&sample(), dir.path());
    dir
}

fn copy_dir(from: &Path, to: &Path) {
    fs::create_dir_all(to).expect("create");
    for entry in fs::read_dir(from).expect("read the sample") {
        let entry = entry.expect("entry");
        let target = to.join(entry.file_name());
        if entry.file_type().expect("type").is_dir() {
            copy_dir(&entry.path(), &target);
        } else {
            fs::copy(entry.path(), &target).expect("copy");
        }
    }
}

/// The app at its usual size on the session in `dir`, after its first frames.
pub fn harness_on(dir: &Path) -> Harness<'static, GraspApp> {
    let dir = dir.to_path_buf();
    let mut h =
        Harness::builder().with_size(egui::vec2(1280.0, 860.0)).build_eframe(move |cc| GraspApp::new(cc, Some(&dir)));
    h.run();
    h
}
