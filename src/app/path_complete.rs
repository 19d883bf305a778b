//! Completion of a typed path, for the path field that every file choice
//! offers beside (or instead of) the native dialog: the entries of the typed
//! prefix's folder whose names start with its last part, as a shell's Tab
//! completion lists them.

use std::path::{Path, PathBuf};

/// What kind of entries a path field accepts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PathKind {
    /// Folders only (a session folder, an export folder).
    Folder,
    /// Files with one of these extensions (case-insensitive; empty: any),
    /// and the folders on the way to them.
    File(&'static [&'static str]),
    /// A file as [`PathKind::File`], or a folder taken whole (the CSV files of a folder).
    FileOrFolder(&'static [&'static str]),
    /// A folder to write into, made if it does not exist (its parent must).
    NewFolder,
    /// A file to write (replaced if it exists; its folder must exist), with
    /// these extensions listed.
    NewFile(&'static [&'static str]),
}

/// One entry of the typed prefix's folder.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Candidate {
    /// The path as it would be typed: the typed folder part and the entry's
    /// name, with a trailing `/` for a folder.
    pub text: String,
    /// The entry's name alone.
    pub name: String,
    /// Whether it is a folder.
    pub is_dir: bool,
}

/// The completions of a typed path.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Completion {
    /// The matching entries, folders and files sorted by name.
    pub candidates: Vec<Candidate>,
    /// The typed text extended by the longest prefix every candidate
    /// shares (what Tab puts in the field); the typed text when none match.
    pub common: String,
}

/// The most entries listed (a folder of thousands of recordings stays usable).
pub const MAX_CANDIDATES: usize = 200;

/// Expands a leading `~` to the home folder; other text is unchanged.
pub fn expand_home(typed: &str) -> PathBuf {
    match (typed.strip_prefix('~'), std::env::var_os("HOME")) {
        (Some(rest), Some(home)) if rest.is_empty() || rest.starts_with('/') => {
            PathBuf::from(home).join(rest.trim_start_matches('/'))
        }
        _ => PathBuf::from(typed),
    }
}

fn extension_matches(path: &Path, exts: &[&str]) -> bool {
    exts.is_empty()
        || path.extension().and_then(|e| e.to_str()).is_some_and(|e| exts.iter().any(|x| x.eq_ignore_ascii_case(e)))
}

/// Lists what `typed` can complete to: the entries of its folder part
/// (the current folder when it has none) whose names start with its last
/// part, filtered by `kind`. Hidden entries show only when the last part
/// starts with a dot. A folder that cannot be read completes to nothing.
pub fn complete(typed: &str, kind: PathKind) -> Completion {
    let (dir_text, prefix) = match typed.rfind('/') {
        Some(k) => (&typed[..=k], &typed[k + 1..]),
        None => ("", typed),
    };
    let dir = if dir_text.is_empty() { PathBuf::from(".") } else { expand_home(dir_text) };
    let mut candidates = Vec::new();
    if let Ok(entries) = std::fs::read_dir(&dir) {
        for entry in entries.flatten() {
            let Ok(name) = entry.file_name().into_string() else { continue };
            if !name.starts_with(prefix) || (name.starts_with('.') && !prefix.starts_with('.')) {
                continue;
            }
            // Follow links: a link to a session folder is a folder here.
            let is_dir = entry.path().is_dir();
            let wanted = match kind {
                PathKind::Folder | PathKind::NewFolder => is_dir,
                PathKind::File(exts) | PathKind::FileOrFolder(exts) | PathKind::NewFile(exts) => {
                    is_dir || extension_matches(&entry.path(), exts)
                }
            };
            if wanted {
                let text = format!("{dir_text}{name}{}", if is_dir { "/" } else { "" });
                candidates.push(Candidate { text, name, is_dir });
            }
        }
    }
    candidates.sort_by(|a, b| a.name.cmp(&b.name));
    candidates.truncate(MAX_CANDIDATES);
    let common = match candidates.split_first() {
        None => typed.to_string(),
        Some((first, rest)) => {
            let mut common = first.text.as_str();
            for c in rest {
                let shared =
                    common.chars().zip(c.text.chars()).take_while(|(a, b)| a == b).map(|(a, _)| a.len_utf8()).sum();
                common = &common[..shared];
            }
            if common.len() < typed.len() {
                typed.to_string()
            } else {
                common.to_string()
            }
        }
    };
    Completion { candidates, common }
}

/// The files a typed path stands for under `kind`: a file as it is, a
/// folder (for [`PathKind::FileOrFolder`]) as its files of the wanted
/// extensions, sorted. An error says what is wrong with the path.
pub fn resolve(typed: &str, kind: PathKind) -> Result<Vec<PathBuf>, String> {
    let text = typed.trim();
    if text.is_empty() {
        return Err("type a path first".into());
    }
    // Without a trailing slash or `.` parts, so a folder is named one way.
    let path: PathBuf = expand_home(text).components().collect();
    match kind {
        PathKind::Folder => {
            if path.is_dir() {
                Ok(vec![path])
            } else if path.exists() {
                Err(format!("{} is not a folder", path.display()))
            } else {
                Err(format!("{}: no such folder", path.display()))
            }
        }
        PathKind::File(_) if path.is_dir() => Err(format!("{} is a folder: choose a file in it", path.display())),
        PathKind::File(_) => {
            if path.is_file() {
                Ok(vec![path])
            } else {
                Err(format!("{}: no such file", path.display()))
            }
        }
        PathKind::FileOrFolder(exts) if path.is_dir() => {
            let mut files: Vec<PathBuf> = std::fs::read_dir(&path)
                .map_err(|e| format!("{}: {e}", path.display()))?
                .flatten()
                .map(|e| e.path())
                .filter(|p| p.is_file() && extension_matches(p, exts))
                .collect();
            files.sort();
            if files.is_empty() {
                Err(format!("{} holds no {} files", path.display(), exts.join("/")))
            } else {
                Ok(files)
            }
        }
        PathKind::FileOrFolder(_) => {
            if path.is_file() {
                Ok(vec![path])
            } else {
                Err(format!("{}: no such file or folder", path.display()))
            }
        }
        PathKind::NewFolder | PathKind::NewFile(_) => {
            let folder = matches!(kind, PathKind::NewFolder);
            if folder && path.is_file() {
                return Err(format!("{} is a file, not a folder", path.display()));
            }
            if !folder && (path.is_dir() || text.ends_with('/')) {
                return Err(format!("{} is a folder: type a file name in it", path.display()));
            }
            let parent = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
            if parent.is_dir() {
                Ok(vec![path])
            } else {
                Err(format!("{}: no such folder to write into", parent.display()))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tree() -> tempfile::TempDir {
        let dir = tempfile::tempdir().expect("tempdir");
        for d in ["sess-a", "sess-b", "other", ".hidden"] {
            std::fs::create_dir(dir.path().join(d)).expect("mkdir");
        }
        for f in ["sess-notes.txt", "take1.csv", "take2.CSV", "map.json"] {
            std::fs::write(dir.path().join(f), "x").expect("write");
        }
        dir
    }

    #[test]
    fn completes_the_entries_of_the_typed_folder() {
        let dir = tree();
        let base = format!("{}/", dir.path().display());
        let c = complete(&format!("{base}se"), PathKind::Folder);
        let names: Vec<&str> = c.candidates.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(names, ["sess-a", "sess-b"]);
        assert_eq!(c.candidates[0].text, format!("{base}sess-a/"));
        // Tab extends to what both share.
        assert_eq!(c.common, format!("{base}sess-"));
        // Files of the wanted kinds (and folders) for a file field.
        let c = complete(&base, PathKind::File(&["csv"]));
        let names: Vec<&str> = c.candidates.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(names, ["other", "sess-a", "sess-b", "take1.csv", "take2.CSV"]);
        // One match completes whole, a folder with its slash.
        assert_eq!(complete(&format!("{base}oth"), PathKind::Folder).common, format!("{base}other/"));
        // Hidden entries only when asked for.
        assert_eq!(complete(&format!("{base}."), PathKind::Folder).candidates.len(), 1);
        // Nothing matches: the text stays.
        let none = complete(&format!("{base}zz"), PathKind::Folder);
        assert!(none.candidates.is_empty());
        assert_eq!(none.common, format!("{base}zz"));
        assert!(complete("/no/such/folder/x", PathKind::Folder).candidates.is_empty());
    }

    #[test]
    fn resolves_files_and_folders_or_says_why_not() {
        let dir = tree();
        let p = |s: &str| format!("{}/{s}", dir.path().display());
        assert_eq!(resolve(&p("sess-a"), PathKind::Folder), Ok(vec![dir.path().join("sess-a")]));
        assert!(resolve(&p("map.json"), PathKind::Folder).unwrap_err().contains("is not a folder"));
        assert!(resolve(&p("nope"), PathKind::Folder).unwrap_err().contains("no such folder"));
        assert_eq!(resolve(&p("map.json"), PathKind::File(&["json"])), Ok(vec![dir.path().join("map.json")]));
        assert!(resolve(&p("other"), PathKind::File(&[])).unwrap_err().contains("is a folder"));
        let csv = resolve(&p(""), PathKind::FileOrFolder(&["csv"])).expect("the folder's CSV files");
        assert_eq!(csv, [dir.path().join("take1.csv"), dir.path().join("take2.CSV")]);
        assert!(resolve(&p("other"), PathKind::FileOrFolder(&["csv"])).unwrap_err().contains("holds no csv"));
        assert!(resolve("  ", PathKind::Folder).is_err());
        // Places to write: the folder above must exist.
        assert_eq!(resolve(&p("new-sess"), PathKind::NewFolder), Ok(vec![dir.path().join("new-sess")]));
        assert!(resolve(&p("map.json"), PathKind::NewFolder).unwrap_err().contains("is a file"));
        assert_eq!(resolve(&p("out.eaf"), PathKind::NewFile(&["eaf"])), Ok(vec![dir.path().join("out.eaf")]));
        assert!(resolve(&p("other"), PathKind::NewFile(&[])).unwrap_err().contains("is a folder"));
        assert!(resolve(&p("gone/out.eaf"), PathKind::NewFile(&[])).unwrap_err().contains("no such folder"));
    }
}
