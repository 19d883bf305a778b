//! The session store: one SQLite database per session folder,
//! `<session>/session.sqlite`.
//!
//! Why SQLite: it is the embedded database with the longest record of not
//! losing data under crashes and concurrent processes (atomic transactions
//! that survive `kill -9` and power loss, a write-ahead log so readers never
//! block the writer, tested far beyond anything a project like this could),
//! it is one file that any `sqlite3` shell can open, and `rusqlite`'s
//! `bundled` feature compiles it into grasplab, so nothing is installed.
//!
//! # How changes are written
//! Every change is one transaction, begun `IMMEDIATE` (it takes the write
//! lock at once, so two writers queue instead of failing at commit): a
//! training result ([`Store::put_model_set`]), a recognition run
//! ([`Store::put_results`]), an import ([`Store::add_demonstrations`]), a
//! relabel ([`Store::set_reference`]), a save of a whole session
//! ([`Store::save_session`]). Another process that wants the lock waits (the
//! busy timeout, 10 s, `GRASPLAB_BUSY_TIMEOUT_MS` to change it) and then
//! retries, up to 3 times; only then does it fail, having changed nothing.
//! The database is in WAL mode with `synchronous = FULL`: a commit is on disk
//! when it returns, a killed process leaves the last committed state, and
//! readers see a consistent state while a writer works.
//!
//! # Only what changed is written
//! The single-change calls write their rows and nothing else. A whole-session
//! save compares the session with what it was when it was loaded (the
//! [`snapshot::Snapshot`] of content hashes the loaded [`Session`] carries)
//! and writes only the parts whose hash differs, onto what the database holds
//! now: a model set trained by another process meanwhile, or a demonstration
//! imported meanwhile, is kept. A session not loaded from this folder (a new
//! one, or "save as") replaces what the folder holds, still writing only the
//! demonstrations whose content differs from the stored ones.
//!
//! # JSON folders
//! A folder with `session.json` and `demos/*.json` and no database loads as
//! before and nothing is written by loading it. The first change saved into
//! it creates `session.sqlite` beside the JSON files, which are left as they
//! were (and are no longer read: the database wins). A new database is built
//! under a temporary name and linked into place only when complete, so a
//! crash while migrating leaves the folder as it was.

pub mod blobs;
pub mod index;
pub mod preflight;
mod read;
mod session_io;
pub mod schema;
pub(crate) mod snapshot;
mod write;

use std::fs;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use rusqlite::{Connection, ErrorCode, OpenFlags, TransactionBehavior};

use super::error::{DataError, DataResult};
use super::session::{ModelSetRecord, RecognitionResult, Session, Split, UserRecord, SESSION_FILE};
use super::{Demonstration, SensorMask};
use crate::model::Segment;

pub use index::{DemoSummary, ModelSetSummary, RecognitionRun, SessionIndex};
pub use preflight::{check_writable, recover_model_sets, SpaceCheck};
pub use schema::STORE_SCHEMA_VERSION;
pub(crate) use write::save_encoded;

/// The database file inside a session folder.
pub const DB_FILE: &str = "session.sqlite";

/// How long a writer waits for another process's transaction, per attempt.
const DEFAULT_BUSY_TIMEOUT: Duration = Duration::from_secs(10);
/// Attempts at a write before giving up.
const ATTEMPTS: usize = 3;

/// The database file of a session folder.
pub fn db_path(dir: &Path) -> PathBuf {
    dir.join(DB_FILE)
}

/// True when the folder has a session database.
pub fn has_database(dir: &Path) -> bool {
    db_path(dir).is_file()
}

/// True when the folder holds a session in either format.
pub fn holds_session(dir: &Path) -> bool {
    has_database(dir) || dir.join(SESSION_FILE).is_file()
}

/// Which split new demonstrations join.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SplitPart {
    /// The training split.
    Train,
    /// The test split.
    Test,
}

/// The busy timeout: `GRASPLAB_BUSY_TIMEOUT_MS` when set, else 10 s.
fn busy_timeout() -> Duration {
    std::env::var("GRASPLAB_BUSY_TIMEOUT_MS")
        .ok()
        .and_then(|v| v.trim().parse::<u64>().ok())
        .map_or(DEFAULT_BUSY_TIMEOUT, Duration::from_millis)
}

/// An open session database.
pub struct Store {
    dir: PathBuf,
    path: PathBuf,
    conn: Connection,
    read_only: bool,
}

impl std::fmt::Debug for Store {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Store").field("path", &self.path).field("read_only", &self.read_only).finish()
    }
}

/// A SQLite error as a [`DataError`] about `path`, with a hint for the
/// errors people can do something about.
pub(crate) fn db_error(path: &Path, action: &str, e: rusqlite::Error) -> DataError {
    let code = e.sqlite_error_code();
    if matches!(code, Some(ErrorCode::DatabaseBusy | ErrorCode::DatabaseLocked)) {
        return DataError::Busy { path: path.to_path_buf(), action: action.into(), waited_s: 0.0, attempts: 1 };
    }
    let hint = match code {
        Some(ErrorCode::DiskFull) => " (the disk is full: free some space; the transaction was rolled back)",
        Some(ErrorCode::ReadOnly | ErrorCode::PermissionDenied) => {
            " (the session folder or its database file is read-only)"
        }
        Some(ErrorCode::DatabaseCorrupt | ErrorCode::NotADatabase) => {
            " (the file is damaged or not a session database)"
        }
        Some(ErrorCode::CannotOpen) => " (check that the folder exists and can be written)",
        _ => "",
    };
    DataError::Database { path: path.to_path_buf(), action: action.into(), reason: format!("{e}{hint}") }
}

fn is_busy(e: &DataError) -> bool {
    matches!(e, DataError::Busy { .. })
}

/// Opens a connection with the store's settings.
fn connect(path: &Path, flags: OpenFlags) -> DataResult<Connection> {
    let conn = Connection::open_with_flags(path, flags).map_err(|e| db_error(path, "opening", e))?;
    conn.busy_timeout(busy_timeout()).map_err(|e| db_error(path, "setting the busy timeout", e))?;
    // Foreign keys are per connection; synchronous FULL makes every commit
    // durable when it returns; the log is cut back to 64 MB after a big import.
    conn.execute_batch("PRAGMA foreign_keys = ON; PRAGMA synchronous = FULL; PRAGMA journal_size_limit = 67108864;")
        .map_err(|e| db_error(path, "configuring", e))?;
    Ok(conn)
}

fn rw_flags() -> OpenFlags {
    OpenFlags::SQLITE_OPEN_READ_WRITE | OpenFlags::SQLITE_OPEN_URI | OpenFlags::SQLITE_OPEN_NO_MUTEX
}

/// The schema version stored in a database (None when the file has no meta table).
fn stored_version(conn: &Connection, path: &Path) -> DataResult<Option<u64>> {
    let has_meta: i64 = conn
        .query_row("SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name = 'meta'", [], |r| r.get(0))
        .map_err(|e| db_error(path, "reading the schema", e))?;
    if has_meta == 0 {
        return Ok(None);
    }
    let v: Option<String> = conn
        .query_row("SELECT value FROM meta WHERE key = 'schema_version'", [], |r| r.get(0))
        .map(Some)
        .or_else(|e| if matches!(e, rusqlite::Error::QueryReturnedNoRows) { Ok(None) } else { Err(e) })
        .map_err(|e| db_error(path, "reading the schema version", e))?;
    match v {
        None => Ok(None),
        Some(v) => v.trim().parse::<u64>().map(Some).map_err(|_| {
            DataError::invalid(path.display().to_string(), format!("schema_version must be an integer, got {v:?}"))
        }),
    }
}

impl Store {
    /// Opens the session database of `dir` for reading and writing. A folder
    /// with only the JSON format is migrated first: a new database is made
    /// from its files (which are left untouched). Fails when the folder holds
    /// no session.
    pub fn open(dir: &Path) -> DataResult<Self> {
        if let Some(store) = Self::open_existing(dir)? {
            return Ok(store);
        }
        if !dir.join(SESSION_FILE).is_file() {
            return Err(DataError::invalid(
                dir.display().to_string(),
                format!("holds no session (neither {DB_FILE} nor {SESSION_FILE})"),
            ));
        }
        let session = Session::load_json(dir)?;
        let enc = snapshot::encode_session(&session)?;
        match Self::create_encoded(dir, &enc)? {
            Some(store) => Ok(store),
            // Another process migrated it at the same moment: use theirs.
            None => Self::open_existing(dir)?.ok_or_else(|| {
                DataError::invalid(dir.display().to_string(), format!("{DB_FILE} vanished while opening it"))
            }),
        }
    }

    /// Opens the database of `dir` if it has one; writes nothing. In a folder
    /// that cannot be written (a read-only mount) the database is opened
    /// read-only, and writes then fail with a message saying so.
    pub fn open_existing(dir: &Path) -> DataResult<Option<Self>> {
        let path = db_path(dir);
        if !path.is_file() {
            return Ok(None);
        }
        let attempt = connect(&path, rw_flags()).and_then(|conn| {
            let v = stored_version(&conn, &path)?;
            Ok((conn, v))
        });
        let (conn, read_only) = match attempt {
            Ok((conn, v)) => {
                check_version(&path, v)?;
                (conn, false)
            }
            Err(DataError::Database { .. }) if !preflight::dir_writable(dir) => {
                // WAL mode needs its -shm file beside the database; in a folder
                // nobody can write, nobody can change the database either, so
                // it is read as immutable, unless a log of committed changes
                // is waiting there (it would be ignored).
                let wal = dir.join(format!("{DB_FILE}-wal"));
                if wal.metadata().map(|m| m.len() > 0).unwrap_or(false) {
                    return Err(DataError::Database {
                        path: path.clone(),
                        action: "opening read-only".into(),
                        reason: format!(
                            "{} holds changes not yet merged into the database, and the folder cannot be written; \
                             make it writable once so they can be read",
                            wal.display()
                        ),
                    });
                }
                let uri = format!("file:{}?immutable=1", uri_path(&path));
                let conn = connect(
                    Path::new(&uri),
                    OpenFlags::SQLITE_OPEN_READ_ONLY | OpenFlags::SQLITE_OPEN_URI | OpenFlags::SQLITE_OPEN_NO_MUTEX,
                )?;
                check_version(&path, stored_version(&conn, &path)?)?;
                (conn, true)
            }
            Err(e) => return Err(e),
        };
        Ok(Some(Self { dir: dir.to_path_buf(), path, conn, read_only }))
    }

    /// Makes a new database in `dir` (created if missing) holding `session`.
    /// Fails if the folder already has one.
    pub fn create(dir: &Path, session: &Session) -> DataResult<Self> {
        session.validate()?;
        let enc = snapshot::encode_session(session)?;
        Self::create_encoded(dir, &enc)?.ok_or_else(|| {
            DataError::invalid(db_path(dir).display().to_string(), "a session database already exists here")
        })
    }

    /// Builds a database of an (already validated) encoded session under a
    /// temporary name and links it into place; `None` when a database
    /// appeared there first.
    pub(crate) fn create_encoded(dir: &Path, enc: &snapshot::Encoded<'_>) -> DataResult<Option<Self>> {
        fs::create_dir_all(dir).map_err(|e| DataError::io(dir, "creating", e))?;
        preflight::remove_stale_builds(dir);
        let path = db_path(dir);
        let tmp = preflight::build_path(dir);
        let result = (|| -> DataResult<()> {
            let conn = connect(&tmp, rw_flags() | OpenFlags::SQLITE_OPEN_CREATE)?;
            conn.query_row("PRAGMA journal_mode = WAL", [], |r| r.get::<_, String>(0))
                .map_err(|e| db_error(&tmp, "choosing WAL mode", e))?;
            let tx = rusqlite::Transaction::new_unchecked(&conn, TransactionBehavior::Immediate)
                .map_err(|e| db_error(&tmp, "starting the new database", e))?;
            tx.execute_batch(schema::CREATE).map_err(|e| db_error(&tmp, "creating the tables", e))?;
            tx.execute(
                "INSERT INTO meta (key, value) VALUES ('schema_version', ?1), ('created_by', ?2)",
                rusqlite::params![STORE_SCHEMA_VERSION.to_string(), format!("grasplab {}", env!("CARGO_PKG_VERSION"))],
            )
            .map_err(|e| db_error(&tmp, "writing the schema version", e))?;
            write::insert_session_row(&tx, &tmp, enc)?;
            write::merge(&tx, &tmp, enc, &snapshot::Snapshot::default())?;
            tx.commit().map_err(|e| db_error(&tmp, "committing the new database", e))?;
            // Closing checkpoints the log into the file and removes it.
            conn.close().map_err(|(_, e)| db_error(&tmp, "closing the new database", e))?;
            Ok(())
        })();
        if let Err(e) = result {
            preflight::remove_build(&tmp);
            return Err(e);
        }
        // A hard link never replaces an existing file: of two processes
        // migrating one folder at once, one wins and the other uses its database.
        let linked = match fs::hard_link(&tmp, &path) {
            Ok(()) => true,
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => false,
            Err(_) if !path.exists() => {
                // File systems without hard links: a rename (a tiny window
                // in which a second creator could replace the first).
                fs::rename(&tmp, &path).map_err(|e| DataError::io(&path, "moving the new database into place", e))?;
                true
            }
            Err(_) => false,
        };
        preflight::remove_build(&tmp);
        preflight::sync_dir(dir);
        if !linked {
            return Ok(None);
        }
        Ok(Self::open_existing(dir)?)
    }

    /// The database file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The session folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// True when the database was opened read-only (its folder cannot be written).
    pub fn is_read_only(&self) -> bool {
        self.read_only
    }

    /// SQLite's `data_version`: it changes whenever another connection (another
    /// process, or another `Store` in this one) commits a change, so a program
    /// holding a session open can poll it cheaply to notice outside changes.
    pub fn data_version(&self) -> DataResult<i64> {
        self.conn
            .query_row("PRAGMA data_version", [], |r| r.get(0))
            .map_err(|e| db_error(&self.path, "reading data_version", e))
    }

    /// Runs `f` in one `IMMEDIATE` transaction, retrying when another process
    /// holds the write lock past the busy timeout. `f` runs again from the
    /// start on a retry (the failed attempt was rolled back).
    pub(crate) fn write<T>(
        &self,
        action: &str,
        mut f: impl FnMut(&rusqlite::Transaction<'_>) -> DataResult<T>,
    ) -> DataResult<T> {
        if self.read_only {
            return Err(DataError::Database {
                path: self.path.clone(),
                action: action.into(),
                reason: "the session folder cannot be written (opened read-only); nothing was changed".into(),
            });
        }
        let start = Instant::now();
        let mut attempt = 0;
        loop {
            attempt += 1;
            let result = (|| {
                let tx = rusqlite::Transaction::new_unchecked(&self.conn, TransactionBehavior::Immediate)
                    .map_err(|e| db_error(&self.path, action, e))?;
                let v = f(&tx)?;
                tx.commit().map_err(|e| db_error(&self.path, action, e))?;
                Ok(v)
            })();
            match result {
                Err(e) if is_busy(&e) && attempt < ATTEMPTS => {
                    // A little jitter so that queued writers do not retry in step.
                    let jitter = (std::process::id() as u64 * 7919 + attempt as u64 * 104_729) % 200;
                    std::thread::sleep(Duration::from_millis(50 + jitter));
                }
                Err(e) if is_busy(&e) => {
                    return Err(DataError::Busy {
                        path: self.path.clone(),
                        action: action.into(),
                        waited_s: start.elapsed().as_secs_f64(),
                        attempts: attempt,
                    })
                }
                other => return other,
            }
        }
    }

    /// Reads the whole session: index, every demonstration with its frames,
    /// model sets and results. The session remembers what it loaded, so that
    /// [`Session::save`] into this folder writes only what changed since.
    pub fn load_session(&self) -> DataResult<Session> {
        read::load_session(self, true)
    }

    /// Reads the session with every demonstration's frames left empty
    /// (timestamps and raw data of length 0; everything else as stored), for
    /// checks such as an import's "is this id new": cheap however long the
    /// recordings are. Such a session cannot be saved ([`Session::save`]
    /// refuses it): write through the store's own calls instead.
    pub fn load_session_without_frames(&self) -> DataResult<Session> {
        read::load_session(self, false)
    }

    /// Reads one demonstration with its frames.
    pub fn load_demonstration(&self, id: &str) -> DataResult<Demonstration> {
        read::load_demonstration(self, id)
    }

    /// The session's contents without frames, models or segments: users,
    /// demonstrations (length, split, which labels they have), model sets
    /// (configuration and report) and recognition runs.
    pub fn load_index(&self) -> DataResult<SessionIndex> {
        read::load_index(self)
    }

    /// Saves a whole session in one transaction (what [`Session::save`] does
    /// for a folder with a database). If `session` was loaded from this
    /// folder, only the parts it changed since are written (a three-way
    /// merge: parts another process changed meanwhile stay as that process
    /// wrote them); otherwise the database is made to hold exactly `session`,
    /// writing only the demonstrations whose content differs.
    pub fn save_session(&self, session: &Session) -> DataResult<()> {
        write::save_session(self, session)
    }

    /// Adds or replaces one model set (by name) in its own transaction.
    pub fn put_model_set(&self, record: &ModelSetRecord) -> DataResult<()> {
        write::put_model_set(self, record)
    }

    /// Removes a model set (its results stay, as in a session in memory);
    /// false when there was none of that name.
    pub fn remove_model_set(&self, name: &str) -> DataResult<bool> {
        write::remove_model_set(self, name)
    }

    /// Stores a recognition run of `model_set`: each result replaces that model
    /// set's earlier result on the same demonstration, and becomes the
    /// demonstration's latest hypothesis, all in one transaction.
    pub fn put_results(&self, model_set: &str, results: &[RecognitionResult]) -> DataResult<()> {
        write::put_results(self, model_set, results)
    }

    /// Adds new demonstrations (ids must be new) and the users they need that
    /// the session does not have yet (users it already has are kept as they
    /// are), each demonstration to the split part given beside it (`splits`
    /// is empty for none, or has one entry per demonstration), in one
    /// transaction.
    pub fn add_demonstrations(
        &self,
        demos: &[Demonstration],
        new_users: &[UserRecord],
        splits: &[Option<SplitPart>],
    ) -> DataResult<()> {
        write::add_demonstrations(self, demos, new_users, splits)
    }

    /// Replaces an existing demonstration (frames only when they changed).
    pub fn put_demonstration(&self, demo: &Demonstration) -> DataResult<()> {
        write::put_demonstration(self, demo)
    }

    /// Sets (or with `None` clears) a demonstration's reference labels.
    pub fn set_reference(&self, demo: &str, segments: Option<&[Segment]>) -> DataResult<()> {
        write::set_reference(self, demo, segments)
    }

    /// Sets (or clears) the reference labels of several demonstrations in
    /// one transaction: all of them are written, or none.
    pub fn set_references(&self, refs: &[(&str, Option<&[Segment]>)]) -> DataResult<()> {
        write::set_references(self, refs)
    }

    /// Replaces the sensor mask.
    pub fn set_mask(&self, mask: &SensorMask) -> DataResult<()> {
        write::set_mask(self, mask)
    }

    /// Replaces the train/test split.
    pub fn set_split(&self, split: &Split) -> DataResult<()> {
        write::set_split(self, split)
    }
}

fn check_version(path: &Path, v: Option<u64>) -> DataResult<()> {
    match v {
        None => Err(DataError::invalid(
            path.display().to_string(),
            "is not a grasplab session database (no schema version)",
        )),
        Some(v) if v > STORE_SCHEMA_VERSION => {
            Err(DataError::NewerSchema { path: path.to_path_buf(), found: v, supported: STORE_SCHEMA_VERSION })
        }
        Some(_) => Ok(()),
    }
}

/// A path for a `file:` URI (percent-encoding what URIs reserve).
fn uri_path(path: &Path) -> String {
    let abs = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    let mut out = String::new();
    for b in abs.as_os_str().as_encoded_bytes() {
        match b {
            b'?' | b'#' | b'%' | b' ' | 0x80.. | ..0x20 => out.push_str(&format!("%{b:02X}")),
            _ => out.push(*b as char),
        }
    }
    out
}
