//! What the app remembers between runs: the last session, the recent
//! sessions and the playback speed, as JSON. Where they are kept is the
//! shell's business (`ui::settings` stores them with the window's own); a
//! value that cannot be read (an older or newer layout) gives the defaults
//! instead of an error.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::data::session::SESSION_FILE;

/// How many recent sessions the File menu lists.
pub const MAX_RECENT: usize = 10;

/// The persisted settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Settings {
    /// The session open when the app last closed (opened at the next start
    /// when it still loads).
    pub last_session: Option<PathBuf>,
    /// Recently opened session folders, newest first, at most [`MAX_RECENT`].
    pub recent: Vec<PathBuf>,
    /// The playback speed.
    pub speed: f32,
}

impl Default for Settings {
    fn default() -> Self {
        Self { last_session: None, recent: Vec::new(), speed: 1.0 }
    }
}

impl Settings {
    /// The settings as JSON.
    pub fn to_json(&self) -> String {
        // serde_json refuses paths that are not UTF-8: drop those entries
        // rather than lose every setting.
        serde_json::to_string(self).unwrap_or_else(|_| {
            let utf8 = |p: &PathBuf| p.to_str().is_some();
            let clean = Settings {
                last_session: self.last_session.clone().filter(utf8),
                recent: self.recent.iter().filter(|p| utf8(p)).cloned().collect(),
                speed: self.speed,
            };
            serde_json::to_string(&clean).unwrap_or_default()
        })
    }

    /// Settings from JSON; missing fields take their defaults.
    pub fn from_json(text: &str) -> Result<Self, serde_json::Error> {
        let mut s: Settings = serde_json::from_str(text)?;
        if !(s.speed.is_finite() && s.speed > 0.0) {
            s.speed = 1.0;
        }
        s.recent.truncate(MAX_RECENT);
        Ok(s)
    }

    /// Records that the session in `dir` was opened: it becomes the last
    /// session and the first recent one (once, however it was spelled).
    pub fn remember(&mut self, dir: &Path) {
        let dir = absolute(dir);
        self.recent.retain(|p| absolute(p) != dir);
        self.recent.insert(0, dir.clone());
        self.recent.truncate(MAX_RECENT);
        self.last_session = Some(dir);
    }

    /// Drops the recent sessions whose folder no longer holds a session.
    pub fn forget_missing(&mut self) {
        self.recent.retain(|p| is_session_dir(p));
    }
}

/// The bundled session: `sessions/sample` under the working directory (as with
/// `cargo run`), else the one in the source tree this binary was built from.
pub fn default_session_dir() -> PathBuf {
    let local = PathBuf::from("sessions/sample");
    if local.join(SESSION_FILE).is_file() {
        local
    } else {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("sessions/sample")
    }
}

/// Whether `dir` holds a session (its index file exists).
pub fn is_session_dir(dir: &Path) -> bool {
    // A session is its SQLite store, or the older JSON layout.
    dir.join(crate::data::store::DB_FILE).is_file() || dir.join(SESSION_FILE).is_file()
}

/// `dir` as an absolute, normalised path when it exists (so that
/// `sessions/sample` opened from the source tree is found from anywhere);
/// as given otherwise.
pub fn absolute(dir: &Path) -> PathBuf {
    std::fs::canonicalize(dir).unwrap_or_else(|_| dir.to_path_buf())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_round_trip_and_defaults() {
        let s = Settings { last_session: Some("/a".into()), recent: vec!["/a".into(), "/b".into()], speed: 2.0 };
        assert_eq!(Settings::from_json(&s.to_json()).expect("parses"), s);
        // Missing fields and bad speeds give defaults; junk is an error.
        assert_eq!(Settings::from_json("{}").expect("parses"), Settings::default());
        assert_eq!(Settings::from_json(r#"{"speed": -3}"#).expect("parses").speed, 1.0);
        assert!(Settings::from_json("not json").is_err());
    }

    #[test]
    fn remember_moves_to_the_front_once_and_caps_the_list() {
        let mut s = Settings::default();
        for k in 0..12 {
            s.remember(Path::new(&format!("/no/such/{k}")));
        }
        assert_eq!(s.recent.len(), MAX_RECENT);
        assert_eq!(s.recent[0], PathBuf::from("/no/such/11"));
        s.remember(Path::new("/no/such/5"));
        assert_eq!(s.recent[0], PathBuf::from("/no/such/5"));
        assert_eq!(s.recent.iter().filter(|p| p.ends_with("5")).count(), 1);
        assert_eq!(s.last_session, Some(PathBuf::from("/no/such/5")));
        s.forget_missing();
        assert!(s.recent.is_empty(), "none of these folders exists");
    }
}
