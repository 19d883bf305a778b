//! Arguments refused early, with the reason, before any work starts.

use std::path::Path;

use anyhow::{bail, Result};

use crate::data::holds_session;

/// A model-set name: not empty, not path-like, printable, at most 64 characters.
pub fn model_set_name(name: &str) -> Result<()> {
    let bad = name.trim().is_empty()
        || name.len() > 64
        || name.starts_with('.')
        || name.chars().any(|c| c == '/' || c == '\\' || c.is_control());
    if bad {
        bail!(
            "--name {name:?}: a model-set name must be 1-64 printable characters, without '/' or '\\' and not \
             starting with '.'"
        );
    }
    Ok(())
}

/// A number that must be finite.
pub fn finite(flag: &str, v: f64) -> Result<()> {
    if !v.is_finite() {
        bail!("{flag} {v}: must be a finite number");
    }
    Ok(())
}

/// A number that must be finite and not negative.
pub fn non_negative(flag: &str, v: f64) -> Result<()> {
    if !(v.is_finite() && v >= 0.0) {
        bail!("{flag} {v}: must be a finite number >= 0");
    }
    Ok(())
}

/// A number that must be finite and above zero.
pub fn positive(flag: &str, v: f64) -> Result<()> {
    if !(v.is_finite() && v > 0.0) {
        bail!("{flag} {v}: must be a finite number above zero");
    }
    Ok(())
}

/// A folder a command is about to fill: missing, empty, or a session already
/// (allowed when `replace_session`, else only with `force`). A folder holding
/// anything else is refused unless `force`, so that a mistyped path never
/// replaces a folder of notes.
pub fn output_folder(flag: &str, dir: &Path, replace_session: bool, force: bool) -> Result<()> {
    if !dir.exists() {
        return Ok(());
    }
    if !dir.is_dir() {
        bail!("{flag} {}: exists and is not a folder", dir.display());
    }
    let mut entries = std::fs::read_dir(dir).map_err(|e| anyhow::anyhow!("{flag} {}: {e}", dir.display()))?;
    if entries.next().is_none() {
        return Ok(());
    }
    let is_session = holds_session(dir);
    if force || (is_session && replace_session) {
        return Ok(());
    }
    if is_session {
        bail!("{flag} {} already holds a session (use --force to replace it)", dir.display());
    }
    bail!("{flag} {} is not empty and holds no session; choose another folder or use --force", dir.display())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_numbers_are_checked() {
        assert!(model_set_name("thesis-1").is_ok());
        for bad in ["", " ", "../x", "a/b", ".hidden", "a\nb"] {
            assert!(model_set_name(bad).is_err(), "{bad:?}");
        }
        assert!(finite("--penalty", f64::NAN).is_err());
        assert!(finite("--penalty", -800.0).is_ok());
        assert!(positive("--beam", -5.0).is_err());
        assert!(positive("--beam", f64::INFINITY).is_err());
    }

    #[test]
    fn a_folder_of_notes_is_refused() {
        let dir = tempfile::tempdir().expect("tempdir");
        assert!(output_folder("--out", &dir.path().join("new"), false, false).is_ok());
        assert!(output_folder("--out", dir.path(), false, false).is_ok());
        std::fs::write(dir.path().join("notes.txt"), "mine").expect("writes");
        let e = output_folder("--out", dir.path(), true, false).expect_err("not empty");
        assert!(e.to_string().contains("--force"), "{e}");
        assert!(output_folder("--out", dir.path(), false, true).is_ok());
    }
}
