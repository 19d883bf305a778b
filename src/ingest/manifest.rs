//! A labels manifest for `import csv --manifest`: one sheet naming, per
//! recording file, who performed it, the grasps performed in order, its split,
//! and optionally its demonstration id and a group key (files of one group
//! are joined into one demonstration with `--concat`).
//!
//! # CSV form (a header row is required; columns in any order)
//! ```text
//! file,user,transcription,split,demo,group
//! u1/mug_1.csv,U1,PoS,train,,u1_task1
//! u1/pen_1.csv,U1,Tip,train,,u1_task1
//! u2/mug_1.csv,U2,PoS Lat,test,u2_mug,
//! ```
//! # JSON form (a list of objects; `transcription` a string or a list)
//! ```json
//! [{"file": "u1/mug_1.csv", "user": "U1", "transcription": ["PoS"], "split": "train", "group": "u1_task1"}]
//! ```
//! - `file` (required): the recording, relative to the manifest's folder.
//! - `user`: the user who performed it (required unless `--user` is given).
//! - `transcription` (required column; a cell may be empty): the grasps in
//!   order, separated by spaces, commas or semicolons; each must be a grasp
//!   class of the session. The release class is appended to each grasp as
//!   `--label` does (not with `--no-release`).
//! - `split`: `train`, `test` or `none` (empty: the `--split` default).
//! - `demo`: the demonstration id (default: the file name without extension,
//!   or the group key when joined).
//! - `group`: a key; with `--concat` the files of a group become one
//!   demonstration, in manifest order (same user, split and id required).
//!
//! Any other column, a missing required column, a file that does not exist or
//! a label the session does not know is an error naming the manifest, the
//! line (JSON: the entry) and the reason; nothing is imported.

use std::path::{Path, PathBuf};

use anyhow::{anyhow, bail, Result};
use serde::Deserialize;

use crate::data::Session;
use crate::model::ClassRole;

use super::csv::SplitJoin;
use super::show;

/// The manifest's columns, in the order the documentation lists them.
pub const MANIFEST_COLUMNS: [&str; 6] = ["file", "user", "transcription", "split", "demo", "group"];

/// One line (CSV) or entry (JSON) of a manifest.
#[derive(Debug, Clone, PartialEq)]
pub struct ManifestEntry {
    /// Where it is, for errors: `manifest.csv:4` or `manifest.json: entry 3`.
    pub origin: String,
    /// The recording, resolved against the manifest's folder.
    pub file: PathBuf,
    /// The file as written in the manifest.
    pub file_text: String,
    /// The user, if the manifest gives one.
    pub user: Option<String>,
    /// The grasps, in order.
    pub grasps: Vec<String>,
    /// The split, if the manifest gives one.
    pub split: Option<SplitJoin>,
    /// The demonstration id, if given.
    pub demo: Option<String>,
    /// The group key, if given.
    pub group: Option<String>,
}

/// A labels manifest, read and checked against a session.
#[derive(Debug, Clone, PartialEq)]
pub struct Manifest {
    /// The manifest file.
    pub path: PathBuf,
    /// Its entries, in order.
    pub entries: Vec<ManifestEntry>,
}

/// A JSON entry as written.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct JsonEntry {
    file: String,
    #[serde(default)]
    user: Option<String>,
    transcription: Transcription,
    #[serde(default)]
    split: Option<String>,
    #[serde(default)]
    demo: Option<String>,
    #[serde(default)]
    group: Option<String>,
}

#[derive(Deserialize)]
#[serde(untagged)]
enum Transcription {
    Text(String),
    List(Vec<String>),
}

/// The labels of a transcription cell.
fn split_labels(text: &str) -> Vec<String> {
    text.split(|c: char| c.is_whitespace() || c == ',' || c == ';')
        .filter(|s| !s.is_empty())
        .map(str::to_string)
        .collect()
}

fn split_of(text: &str, origin: &str) -> Result<Option<SplitJoin>> {
    Ok(match text.trim().to_ascii_lowercase().as_str() {
        "" => None,
        "train" => Some(SplitJoin::Train),
        "test" => Some(SplitJoin::Test),
        "none" => Some(SplitJoin::None),
        other => bail!("{origin}: split {other:?} must be train, test or none (or empty)"),
    })
}

fn non_empty(text: Option<&str>) -> Option<String> {
    text.map(str::trim).filter(|s| !s.is_empty()).map(str::to_string)
}

impl Manifest {
    /// Reads a manifest (JSON when the file ends in `.json` or starts with
    /// `[`, CSV otherwise) and checks it against `session`: files exist,
    /// labels are grasps of the session, splits are known.
    pub fn load(path: &Path, session: &Session) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| anyhow!("{}: {e}", show(path)))?;
        let is_json =
            path.extension().is_some_and(|e| e.eq_ignore_ascii_case("json")) || text.trim_start().starts_with('[');
        let entries = if is_json { parse_json(path, &text)? } else { parse_csv(path, &text)? };
        let m = Manifest { path: path.to_path_buf(), entries };
        m.check(session)?;
        Ok(m)
    }

    /// Checks files exist and every label is a grasp of the session.
    pub fn check(&self, session: &Session) -> Result<()> {
        let inv = &session.inventory;
        for e in &self.entries {
            if !e.file.is_file() {
                bail!("{}: file {:?} does not exist (looked for {})", e.origin, e.file_text, show(&e.file));
            }
            for g in &e.grasps {
                if inv.role_of(g) != Some(ClassRole::Grasp) {
                    let same_but_case =
                        inv.names_with_role(ClassRole::Grasp).into_iter().find(|c| c.eq_ignore_ascii_case(g) && c != g);
                    let hint = if inv.role_of(g).is_some() {
                        " (list the grasps only: the release class is added after each)".to_string()
                    } else if let Some(c) = same_but_case {
                        format!(" (labels are case-sensitive: the session has {c:?})")
                    } else {
                        String::new()
                    };
                    bail!(
                        "{}: label {g:?} is not a grasp of the session{hint} (its grasps are: {})",
                        e.origin,
                        inv.names_with_role(ClassRole::Grasp).join(", ")
                    );
                }
            }
        }
        Ok(())
    }
}

/// A manifest's file cell relative to its folder. A manifest written on
/// Windows separates folders with `\`; where the cell as written names no
/// file but the same path with `/` does, that one is meant.
fn resolve(folder: &Path, cell: &str) -> std::path::PathBuf {
    let literal = folder.join(cell);
    if literal.exists() || !cell.contains('\\') {
        return literal;
    }
    let slashed = folder.join(cell.replace('\\', "/"));
    if slashed.exists() {
        slashed
    } else {
        literal
    }
}

fn parse_csv(path: &Path, text: &str) -> Result<Vec<ManifestEntry>> {
    let name = show(path);
    let folder = path.parent().unwrap_or(Path::new(""));
    let mut rdr =
        csv::ReaderBuilder::new().has_headers(true).flexible(true).trim(csv::Trim::All).from_reader(text.as_bytes());
    let headers = rdr.headers().map_err(|e| anyhow!("{name}:1: {e}"))?.clone();
    let mut col = std::collections::BTreeMap::new();
    for (i, h) in headers.iter().enumerate() {
        let key = h.to_ascii_lowercase();
        if !MANIFEST_COLUMNS.contains(&key.as_str()) {
            bail!("{name}:1: unknown column {h:?} (the columns are: {})", MANIFEST_COLUMNS.join(", "));
        }
        if col.insert(key, i).is_some() {
            bail!("{name}:1: column {h:?} appears twice");
        }
    }
    for required in ["file", "transcription"] {
        if !col.contains_key(required) {
            bail!(
                "{name}:1: no {required:?} column (the header has: {})",
                headers.iter().collect::<Vec<_>>().join(", ")
            );
        }
    }
    let mut out = Vec::new();
    for record in rdr.records() {
        let record = record.map_err(|e| {
            let line = e.position().map_or(0, |p| p.line());
            anyhow!("{name}:{line}: {e}")
        })?;
        let line = record.position().map_or(0, |p| p.line());
        if record.iter().all(str::is_empty) {
            continue;
        }
        let origin = format!("{name}:{line}");
        let get = |key: &str| col.get(key).and_then(|&i| record.get(i));
        let file_text = non_empty(get("file")).ok_or_else(|| anyhow!("{origin}: the file cell is empty"))?;
        out.push(ManifestEntry {
            file: resolve(folder, &file_text),
            file_text,
            user: non_empty(get("user")),
            grasps: split_labels(get("transcription").unwrap_or("")),
            split: split_of(get("split").unwrap_or(""), &origin)?,
            demo: non_empty(get("demo")),
            group: non_empty(get("group")),
            origin,
        });
    }
    Ok(out)
}

fn parse_json(path: &Path, text: &str) -> Result<Vec<ManifestEntry>> {
    let name = show(path);
    let folder = path.parent().unwrap_or(Path::new(""));
    let raw: Vec<JsonEntry> = serde_json::from_str(text).map_err(|e| {
        let msg = e.to_string();
        let reason = msg.rsplit_once(" at line ").map_or(msg.as_str(), |(m, _)| m).to_string();
        anyhow!(
            "{name}:{}:{}: {reason} (a manifest is a list of objects with {})",
            e.line(),
            e.column(),
            MANIFEST_COLUMNS.join(", ")
        )
    })?;
    let mut out = Vec::with_capacity(raw.len());
    for (k, e) in raw.into_iter().enumerate() {
        let origin = format!("{name}: entry {}", k + 1);
        let file_text = e.file.trim().to_string();
        if file_text.is_empty() {
            bail!("{origin}: the file is empty");
        }
        let grasps = match e.transcription {
            Transcription::Text(t) => split_labels(&t),
            Transcription::List(l) => l.into_iter().map(|s| s.trim().to_string()).filter(|s| !s.is_empty()).collect(),
        };
        out.push(ManifestEntry {
            file: resolve(folder, &file_text),
            file_text,
            user: non_empty(e.user.as_deref()),
            grasps,
            split: split_of(e.split.as_deref().unwrap_or(""), &origin)?,
            demo: non_empty(e.demo.as_deref()),
            group: non_empty(e.group.as_deref()),
            origin,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::DeviceProfile;

    fn session() -> Session {
        Session::new("s", DeviceProfile::cyberglove18_tactile16())
    }

    #[test]
    fn csv_and_json_manifests_read_the_same_entries() {
        let tmp = match tempfile::tempdir() {
            Ok(t) => t,
            Err(e) => panic!("{e}"),
        };
        for f in ["a.csv", "b.csv"] {
            std::fs::write(tmp.path().join(f), "t\n0\n").unwrap_or_else(|e| panic!("{e}"));
        }
        let csv = tmp.path().join("m.csv");
        std::fs::write(
            &csv,
            "File,user,transcription,split,group\na.csv,U1,PoS Tip,train,g\nb.csv,U1,\"Lat,Add\",,g\n",
        )
        .unwrap_or_else(|e| panic!("{e}"));
        let json = tmp.path().join("m.json");
        std::fs::write(
            &json,
            r#"[{"file": "a.csv", "user": "U1", "transcription": "PoS Tip", "split": "train", "group": "g"},
               {"file": "b.csv", "user": "U1", "transcription": ["Lat", "Add"], "group": "g"}]"#,
        )
        .unwrap_or_else(|e| panic!("{e}"));
        let s = session();
        let a = Manifest::load(&csv, &s).unwrap_or_else(|e| panic!("{e:#}"));
        let b = Manifest::load(&json, &s).unwrap_or_else(|e| panic!("{e:#}"));
        assert_eq!(a.entries.len(), 2);
        assert_eq!(a.entries[0].origin, format!("{}:2", csv.display()));
        assert_eq!(b.entries[1].origin, format!("{}: entry 2", json.display()));
        for (x, y) in a.entries.iter().zip(&b.entries) {
            assert_eq!(
                (&x.file, &x.user, &x.grasps, x.split, &x.group),
                (&y.file, &y.user, &y.grasps, y.split, &y.group)
            );
        }
        assert_eq!(a.entries[1].grasps, vec!["Lat".to_string(), "Add".to_string()]);
        assert_eq!(a.entries[1].split, None);
    }

    #[test]
    fn bad_manifests_name_the_file_and_line() {
        let tmp = match tempfile::tempdir() {
            Ok(t) => t,
            Err(e) => panic!("{e}"),
        };
        std::fs::write(tmp.path().join("a.csv"), "t\n0\n").unwrap_or_else(|e| panic!("{e}"));
        let s = session();
        let m = tmp.path().join("m.csv");
        let err = |text: &str| {
            std::fs::write(&m, text).unwrap_or_else(|e| panic!("{e}"));
            Manifest::load(&m, &s).err().map(|e| format!("{e:#}")).unwrap_or_default()
        };
        let name = m.display().to_string();
        let e = err("file,user,transcription\na.csv,U1,PoS\nmissing.csv,U1,PoS\n");
        assert!(e.starts_with(&format!("{name}:3: file \"missing.csv\" does not exist")), "{e}");
        let e = err("file,usr,transcription\na.csv,U1,PoS\n");
        assert!(e.starts_with(&format!("{name}:1: unknown column \"usr\"")) && e.contains("user"), "{e}");
        let e = err("file,user,transcription\na.csv,U1,PoS Mug\n");
        assert!(e.starts_with(&format!("{name}:2: label \"Mug\" is not a grasp")), "{e}");
        let e = err("file,user,transcription\na.csv,U1,PoS RLS\n");
        assert!(e.contains("list the grasps only"), "{e}");
        let e = err("file,user,transcription\na.csv,U1,pos\n");
        assert!(e.contains("labels are case-sensitive: the session has \"PoS\""), "{e}");
        // Folders written with Windows' separator.
        std::fs::create_dir_all(tmp.path().join("rec")).unwrap_or_else(|e| panic!("{e}"));
        std::fs::write(tmp.path().join("rec/b.csv"), "t\n0\n").unwrap_or_else(|e| panic!("{e}"));
        std::fs::write(&m, "file,user,transcription\nrec\\b.csv,U1,PoS\n").unwrap_or_else(|e| panic!("{e}"));
        let ok = Manifest::load(&m, &s).unwrap_or_else(|e| panic!("{e:#}"));
        assert_eq!(ok.entries[0].file, tmp.path().join("rec/b.csv"));
        let e = err("file,user\na.csv,U1\n");
        assert!(e.starts_with(&format!("{name}:1: no \"transcription\" column")), "{e}");
        let e = err("file,user,transcription,split\na.csv,U1,PoS,validation\n");
        assert!(e.starts_with(&format!("{name}:2: split \"validation\"")), "{e}");
    }
}
