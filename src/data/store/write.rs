//! Every write of the store: the three-way save of a whole session and the
//! single changes. Each runs inside one transaction given by
//! [`Store::write`]; nothing here commits.

use std::collections::{HashMap, HashSet};
use std::hash::Hash as StdHash;
use std::path::Path;

use rusqlite::{params, OptionalExtension, Transaction};

use super::blobs::{self, Encoding, Hash, CHUNK_FRAMES};
use super::snapshot::{self, Encoded, EncodedDemo, Snapshot, FIELDS};
use super::{db_error, read, SplitPart, Store};
use crate::data::demonstration::check_segments;
use crate::data::error::{DataError, DataResult};
use crate::data::profile::DeviceProfile;
use crate::data::session::{check_demo_for_saving, ModelSetRecord, RecognitionResult, Session, Split, UserRecord};
use crate::data::{Demonstration, SensorMask};
use crate::model::Segment;

use super::schema::{PART_TEST, PART_TRAIN};

type Tx<'a> = Transaction<'a>;

/// Maps a SQLite error of `action` on `path`.
fn sql<T>(path: &Path, action: &str, r: rusqlite::Result<T>) -> DataResult<T> {
    r.map_err(|e| db_error(path, action, e))
}

/// The first (and only) session row's insert, for a new database.
pub(super) fn insert_session_row(tx: &Tx<'_>, path: &Path, enc: &Encoded<'_>) -> DataResult<()> {
    let f = &enc.fields;
    sql(
        path,
        "writing the session row",
        tx.execute(
            "INSERT INTO session (id, name, description, profile, inventory, label_sets, mask) \
             VALUES (1, ?1, ?2, ?3, ?4, ?5, ?6)",
            params![f[0], f[1], f[2], f[3], f[4], f[5]],
        ),
    )?;
    Ok(())
}

/// Writes what `enc` holds that differs from `base` onto the database as it
/// is now: changed parts are written, parts `base` has and `enc` lacks are
/// deleted, parts neither mentions (another process's) are left alone. Then
/// every table's order is made that of `enc`, with other rows after it.
pub(super) fn merge(tx: &Tx<'_>, path: &Path, enc: &Encoded<'_>, base: &Snapshot) -> DataResult<()> {
    for (i, col) in FIELDS.iter().enumerate() {
        if base.fields[i] != Some(enc.field_hashes[i]) {
            // The column names come from FIELDS, not from input.
            sql(
                path,
                "writing the session row",
                tx.execute(&format!("UPDATE session SET {col} = ?1 WHERE id = 1"), params![enc.fields[i]]),
            )?;
        }
    }
    // Users first (demonstrations name them), removed users last.
    for (id, text, h) in &enc.users {
        if base.users.get(id) != Some(h) {
            sql(
                path,
                "writing a user",
                tx.execute(
                    "INSERT INTO users (id, position, record) VALUES (?1, -1, ?2) \
                     ON CONFLICT(id) DO UPDATE SET record = excluded.record",
                    params![id, text],
                ),
            )?;
        }
    }
    let enc_demos: HashSet<&str> = enc.demos.iter().map(|d| d.demo.id.as_str()).collect();
    for id in base.demos.keys().filter(|id| !enc_demos.contains(id.as_str())) {
        // Its frames and split entry go with it (ON DELETE CASCADE).
        sql(path, "removing a demonstration", tx.execute("DELETE FROM demonstrations WHERE id = ?1", params![id]))?;
    }
    for d in &enc.demos {
        write_demo(tx, path, d, base.demos.get(&d.demo.id))?;
    }
    let enc_users: HashSet<&str> = enc.users.iter().map(|(id, _, _)| id.as_str()).collect();
    for id in base.users.keys().filter(|id| !enc_users.contains(id.as_str())) {
        tx.execute("DELETE FROM users WHERE id = ?1", params![id]).map_err(|e| {
            if e.sqlite_error_code() == Some(rusqlite::ErrorCode::ConstraintViolation) {
                DataError::invalid(
                    path.display().to_string(),
                    format!("user {id:?} was removed here, but the database still has demonstrations of theirs (added by another process?)"),
                )
            } else {
                db_error(path, "removing a user", e)
            }
        })?;
    }
    let enc_split: HashMap<&str, i64> = enc.split.iter().map(|(d, p)| (d.as_str(), *p)).collect();
    for id in base.split.keys().filter(|id| !enc_split.contains_key(id.as_str())) {
        sql(path, "writing the split", tx.execute("DELETE FROM split WHERE demo = ?1", params![id]))?;
    }
    for (id, part) in &enc.split {
        if base.split.get(id) != Some(part) {
            sql(
                path,
                "writing the split",
                tx.execute(
                    "INSERT INTO split (demo, part, position) VALUES (?1, ?2, -1) \
                     ON CONFLICT(demo) DO UPDATE SET part = excluded.part",
                    params![id, part],
                ),
            )?;
        }
    }
    let enc_sets: HashSet<&str> = enc.model_sets.iter().map(|m| m.name.as_str()).collect();
    for name in base.model_sets.keys().filter(|n| !enc_sets.contains(n.as_str())) {
        sql(path, "removing a model set", tx.execute("DELETE FROM model_sets WHERE name = ?1", params![name]))?;
    }
    for m in &enc.model_sets {
        if base.model_sets.get(&m.name) != Some(&m.hash) {
            upsert_model_set(tx, path, &m.name, &m.config, &m.report, &m.models, &m.hash)?;
        }
    }
    let enc_results: HashSet<(&str, &str)> = enc.results.iter().map(|(m, d, _, _)| (m.as_str(), d.as_str())).collect();
    for (m, d) in base.results.keys().filter(|(m, d)| !enc_results.contains(&(m.as_str(), d.as_str()))) {
        sql(
            path,
            "removing a result",
            tx.execute("DELETE FROM results WHERE model_set = ?1 AND demo = ?2", params![m, d]),
        )?;
    }
    for (m, d, text, h) in &enc.results {
        if base.results.get(&(m.clone(), d.clone())) != Some(h) {
            sql(
                path,
                "writing a result",
                tx.execute(
                    "INSERT INTO results (model_set, demo, position, segments) VALUES (?1, ?2, -1, ?3) \
                     ON CONFLICT(model_set, demo) DO UPDATE SET segments = excluded.segments",
                    params![m, d, text],
                ),
            )?;
        }
    }
    reorder_table(tx, path, "users", enc.users.iter().map(|(id, _, _)| id.clone()))?;
    reorder_table(tx, path, "demonstrations", enc.demos.iter().map(|d| d.demo.id.clone()))?;
    reorder_table(tx, path, "model_sets", enc.model_sets.iter().map(|m| m.name.clone()))?;
    reorder_results(tx, path, enc.results.iter().map(|(m, d, _, _)| (m.clone(), d.clone())))?;
    reorder_split(tx, path, &enc.split)?;
    Ok(())
}

fn upsert_model_set(
    tx: &Tx<'_>,
    path: &Path,
    name: &str,
    config: &str,
    report: &str,
    models: &str,
    hash: &Hash,
) -> DataResult<()> {
    sql(
        path,
        "writing a model set",
        tx.execute(
            "INSERT INTO model_sets (name, position, config, report, models, hash) \
             VALUES (?1, (SELECT COALESCE(MAX(position), -1) + 1 FROM model_sets), ?2, ?3, ?4, ?5) \
             ON CONFLICT(name) DO UPDATE SET config = excluded.config, report = excluded.report, \
             models = excluded.models, hash = excluded.hash",
            params![name, config, report, models, &hash[..]],
        ),
    )?;
    Ok(())
}

/// Writes one demonstration's changed columns (all of them when the
/// database lacks it), its frames only when their hash differs from the stored one.
fn write_demo(tx: &Tx<'_>, path: &Path, d: &EncodedDemo<'_>, base: Option<&snapshot::DemoHashes>) -> DataResult<()> {
    let h = &d.hashes;
    if base == Some(h) {
        return Ok(());
    }
    let id = &d.demo.id;
    let stored: Option<Vec<u8>> = sql(
        path,
        "reading a demonstration's hash",
        tx.query_row("SELECT frames_hash FROM demonstrations WHERE id = ?1", params![id], |r| r.get(0)).optional(),
    )?;
    let Some(stored) = stored else {
        return insert_demo(tx, path, d, -1);
    };
    // Column by column against the base: a column this session did not change
    // keeps what another process may have written meanwhile.
    let changed = |f: fn(&snapshot::DemoHashes) -> Hash| base.is_none_or(|b| f(b) != f(h));
    if changed(|x| x.meta) {
        sql(
            path,
            "writing a demonstration",
            tx.execute(
                "UPDATE demonstrations SET user = ?2, profile = ?3, transcription = ?4 WHERE id = ?1",
                params![id, d.demo.user, d.demo.profile, d.transcription],
            ),
        )?;
    }
    for (col, text, f) in [
        ("reference", &d.reference, (|x: &snapshot::DemoHashes| x.reference) as fn(&snapshot::DemoHashes) -> Hash),
        ("truth", &d.truth, |x| x.truth),
        ("hypothesis", &d.hypothesis, |x| x.hypothesis),
    ] {
        if changed(f) {
            sql(
                path,
                "writing a demonstration's labels",
                tx.execute(&format!("UPDATE demonstrations SET {col} = ?2 WHERE id = ?1"), params![id, text]),
            )?;
        }
    }
    if changed(|x| x.frames) && blobs::hash_from_blob(&stored) != Some(h.frames) {
        write_frames(tx, path, d.demo, &h.frames)?;
    }
    Ok(())
}

/// Inserts a demonstration's row and frames.
fn insert_demo(tx: &Tx<'_>, path: &Path, d: &EncodedDemo<'_>, position: i64) -> DataResult<()> {
    let demo = d.demo;
    sql(
        path,
        "writing a demonstration",
        tx.execute(
            "INSERT INTO demonstrations (id, position, user, profile, frames, channels, duration_s, transcription, \
             reference, truth, hypothesis, frames_hash) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12)",
            params![
                demo.id,
                position,
                demo.user,
                demo.profile,
                demo.frame_count() as i64,
                demo.raw.channels as i64,
                demo.duration(),
                d.transcription,
                d.reference,
                d.truth,
                d.hypothesis,
                &d.hashes.frames[..],
            ],
        ),
    )
    .map_err(|e| match e {
        DataError::Database { reason, .. } if reason.contains("FOREIGN KEY") => DataError::invalid(
            path.display().to_string(),
            format!("demonstration {:?} names user {:?}, whom the session does not have", demo.id, demo.user),
        ),
        other => other,
    })?;
    insert_chunks(tx, path, demo)
}

/// Replaces a stored demonstration's frames.
fn write_frames(tx: &Tx<'_>, path: &Path, demo: &Demonstration, hash: &Hash) -> DataResult<()> {
    sql(
        path,
        "writing a demonstration's frames",
        tx.execute(
            "UPDATE demonstrations SET frames = ?2, channels = ?3, duration_s = ?4, frames_hash = ?5 WHERE id = ?1",
            params![demo.id, demo.frame_count() as i64, demo.raw.channels as i64, demo.duration(), &hash[..]],
        ),
    )?;
    sql(path, "replacing frames", tx.execute("DELETE FROM frame_chunks WHERE demo = ?1", params![demo.id]))?;
    insert_chunks(tx, path, demo)
}

/// Writes the frames in chunks of [`CHUNK_FRAMES`], each encoded on its own
/// (memory: one chunk's bytes at a time).
fn insert_chunks(tx: &Tx<'_>, path: &Path, demo: &Demonstration) -> DataResult<()> {
    let nc = demo.raw.channels;
    let n = demo.frame_count();
    let mut stmt = sql(
        path,
        "writing frames",
        tx.prepare_cached(
            "INSERT INTO frame_chunks (demo, chunk, frames, encoding, raw, timestamps) VALUES (?1, ?2, ?3, ?4, ?5, ?6)",
        ),
    )?;
    for (k, start) in (0..n).step_by(CHUNK_FRAMES).enumerate() {
        let end = (start + CHUNK_FRAMES).min(n);
        let raw = &demo.raw.data[start * nc..end * nc];
        let enc = blobs::encoding_for(raw);
        let raw_bytes = blobs::encode(raw, enc);
        let ts_bytes = blobs::encode(&demo.timestamps[start..end], Encoding::F64Le);
        sql(
            path,
            "writing frames",
            stmt.execute(params![demo.id, k as i64, (end - start) as i64, enc.name(), raw_bytes, ts_bytes]),
        )?;
    }
    Ok(())
}

/// The new positions of rows: first the keys in `desired` order, then the
/// other rows in their present order. Returns (rowid, new position) for
/// every row whose position changes.
pub(super) fn reorder<K: Eq + StdHash + Clone>(
    mut rows: Vec<(i64, i64, K)>,
    desired: impl IntoIterator<Item = K>,
) -> Vec<(i64, i64)> {
    rows.sort_by_key(|&(rowid, pos, _)| (pos, rowid));
    let by_key: HashMap<K, (i64, i64)> = rows.iter().map(|(r, p, k)| (k.clone(), (*r, *p))).collect();
    let mut placed = HashSet::new();
    let mut order: Vec<(i64, i64)> = Vec::with_capacity(rows.len());
    for k in desired {
        if let Some(&(r, p)) = by_key.get(&k) {
            if placed.insert(r) {
                order.push((r, p));
            }
        }
    }
    for (r, p, _) in &rows {
        if placed.insert(*r) {
            order.push((*r, *p));
        }
    }
    order.into_iter().enumerate().filter(|&(i, (_, p))| p != i as i64).map(|(i, (r, _))| (r, i as i64)).collect()
}

fn apply_positions(tx: &Tx<'_>, path: &Path, table: &str, moves: &[(i64, i64)]) -> DataResult<()> {
    if moves.is_empty() {
        return Ok(());
    }
    let mut stmt =
        sql(path, "ordering rows", tx.prepare_cached(&format!("UPDATE {table} SET position = ?2 WHERE rowid = ?1")))?;
    for (r, p) in moves {
        sql(path, "ordering rows", stmt.execute(params![r, p]))?;
    }
    Ok(())
}

fn reorder_table(tx: &Tx<'_>, path: &Path, table: &str, desired: impl Iterator<Item = String>) -> DataResult<()> {
    let key = if table == "model_sets" { "name" } else { "id" };
    let mut stmt = sql(path, "ordering rows", tx.prepare(&format!("SELECT rowid, position, {key} FROM {table}")))?;
    let rows = sql(
        path,
        "ordering rows",
        stmt.query_map([], |r| Ok((r.get::<_, i64>(0)?, r.get::<_, i64>(1)?, r.get::<_, String>(2)?)))
            .and_then(|it| it.collect::<Result<Vec<_>, _>>()),
    )?;
    apply_positions(tx, path, table, &reorder(rows, desired))
}

fn reorder_results(tx: &Tx<'_>, path: &Path, desired: impl Iterator<Item = (String, String)>) -> DataResult<()> {
    let mut stmt = sql(path, "ordering rows", tx.prepare("SELECT rowid, position, model_set, demo FROM results"))?;
    let rows = sql(
        path,
        "ordering rows",
        stmt.query_map([], |r| Ok((r.get::<_, i64>(0)?, r.get::<_, i64>(1)?, (r.get::<_, String>(2)?, r.get(3)?))))
            .and_then(|it| it.collect::<Result<Vec<_>, _>>()),
    )?;
    apply_positions(tx, path, "results", &reorder(rows, desired))
}

/// The split's order: this session's training entries, other training
/// entries, this session's test entries, other test entries (the loader
/// orders by part, then position).
fn reorder_split(tx: &Tx<'_>, path: &Path, desired: &[(String, i64)]) -> DataResult<()> {
    let mut stmt = sql(path, "ordering the split", tx.prepare("SELECT rowid, position, demo, part FROM split"))?;
    let mut rows: Vec<(i64, i64, String, i64)> = sql(
        path,
        "ordering the split",
        stmt.query_map([], |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?, r.get(3)?)))
            .and_then(|it| it.collect::<Result<Vec<_>, _>>()),
    )?;
    rows.sort_by_key(|(r, p, _, _)| (*p, *r));
    let mine: HashSet<&str> = desired.iter().map(|(d, _)| d.as_str()).collect();
    let mut order: Vec<String> = Vec::with_capacity(rows.len());
    for part in [PART_TRAIN, PART_TEST] {
        order.extend(desired.iter().filter(|(_, p)| *p == part).map(|(d, _)| d.clone()));
        order.extend(
            rows.iter().filter(|(_, _, d, p)| *p == part && !mine.contains(d.as_str())).map(|(_, _, d, _)| d.clone()),
        );
    }
    let keyed = rows.into_iter().map(|(r, p, d, _)| (r, p, d)).collect();
    apply_positions(tx, path, "split", &reorder(keyed, order))
}

/// [`Store::save_session`].
pub(super) fn save_session(store: &Store, session: &Session) -> DataResult<()> {
    let enc = snapshot::encode_session(session)?;
    save_encoded(store, &enc, session.base_for(store.dir()).as_deref())
}

/// Saves an encoded session onto `store`: a merge from `base`, or with no
/// base a replacement (the base is then what the database holds, read in the
/// same transaction).
pub(crate) fn save_encoded(store: &Store, enc: &Encoded<'_>, base: Option<&Snapshot>) -> DataResult<()> {
    let path = store.path();
    store.write("saving the session", |tx| match base {
        Some(b) => merge(tx, path, enc, b),
        None => {
            let now = read::read_snapshot(tx, path)?;
            merge(tx, path, enc, &now)
        }
    })
}

/// [`Store::put_model_set`]: on failure the record is written to a recovery
/// file, named in the error.
pub(super) fn put_model_set(store: &Store, record: &ModelSetRecord) -> DataResult<()> {
    let path = store.path();
    let result = (|| {
        if record.name.trim().is_empty() {
            return Err(DataError::invalid(path.display().to_string(), "a model set needs a non-empty name"));
        }
        let place = format!("model set {:?}", record.name);
        let js = |v: &serde_json::Value| {
            serde_json::to_string(v).map_err(|e| DataError::invalid(&place, format!("cannot be written as JSON: {e}")))
        };
        let (config, report, models) = (js(&record.config)?, js(&record.report)?, js(&record.models)?);
        let hash = snapshot::model_set_hash(&config, &report, &models);
        store.write("storing a model set", |tx| {
            upsert_model_set(tx, path, &record.name, &config, &report, &models, &hash)
        })
    })();
    result.map_err(|e| DataError::SaveFailed {
        dir: store.dir().to_path_buf(),
        source: Box::new(e),
        recovered: super::recover_model_sets(store.dir(), &[record]),
    })
}

/// [`Store::remove_model_set`].
pub(super) fn remove_model_set(store: &Store, name: &str) -> DataResult<bool> {
    let path = store.path();
    store.write("removing a model set", |tx| {
        Ok(sql(path, "removing a model set", tx.execute("DELETE FROM model_sets WHERE name = ?1", params![name]))? > 0)
    })
}

/// The stored frame count of a demonstration, or an error naming it.
fn frames_of(tx: &Tx<'_>, path: &Path, demo: &str) -> DataResult<usize> {
    let n: Option<i64> = sql(
        path,
        "reading a demonstration",
        tx.query_row("SELECT frames FROM demonstrations WHERE id = ?1", params![demo], |r| r.get(0)).optional(),
    )?;
    n.map(|n| n.max(0) as usize).ok_or_else(|| {
        DataError::invalid(path.display().to_string(), format!("the session has no demonstration {demo:?}"))
    })
}

/// [`Store::put_results`].
pub(super) fn put_results(store: &Store, model_set: &str, results: &[RecognitionResult]) -> DataResult<()> {
    let path = store.path();
    let place = path.display().to_string();
    let mut texts = Vec::with_capacity(results.len());
    for r in results {
        if r.model_set != model_set {
            return Err(DataError::invalid(
                &place,
                format!("a result of {:?} on {:?} was given as one of {model_set:?}", r.model_set, r.demo),
            ));
        }
        let seg = serde_json::to_string(&r.segments)
            .map_err(|e| DataError::invalid(&place, format!("result on {:?}: {e}", r.demo)))?;
        let hyp = serde_json::to_string(&crate::data::Hypothesis {
            model_set: model_set.into(),
            segments: r.segments.clone(),
        })
        .map_err(|e| DataError::invalid(&place, format!("result on {:?}: {e}", r.demo)))?;
        texts.push((seg, hyp));
    }
    store.write("storing recognition results", |tx| {
        let mut upsert = sql(
            path,
            "writing a result",
            tx.prepare_cached(
                "INSERT INTO results (model_set, demo, position, segments) \
                 VALUES (?1, ?2, (SELECT COALESCE(MAX(position), -1) + 1 FROM results), ?3) \
                 ON CONFLICT(model_set, demo) DO UPDATE SET segments = excluded.segments",
            ),
        )?;
        for (r, (seg, hyp)) in results.iter().zip(&texts) {
            let frames = frames_of(tx, path, &r.demo)?;
            check_segments(&r.segments, frames)
                .map_err(|e| DataError::invalid(&place, format!("the result of {model_set:?} on {:?}: {e}", r.demo)))?;
            sql(path, "writing a result", upsert.execute(params![model_set, r.demo, seg]))?;
            sql(
                path,
                "writing a hypothesis",
                tx.execute("UPDATE demonstrations SET hypothesis = ?2 WHERE id = ?1", params![r.demo, hyp]),
            )?;
        }
        Ok(())
    })
}

/// The stored profile.
fn profile_of(tx: &Tx<'_>, path: &Path) -> DataResult<DeviceProfile> {
    let text: String =
        sql(path, "reading the profile", tx.query_row("SELECT profile FROM session WHERE id = 1", [], |r| r.get(0)))?;
    serde_json::from_str(&text).map_err(|e| read::column_error(path, "the session", "profile", &e))
}

/// [`Store::add_demonstrations`].
pub(super) fn add_demonstrations(
    store: &Store,
    demos: &[Demonstration],
    new_users: &[UserRecord],
    splits: &[Option<SplitPart>],
) -> DataResult<()> {
    let path = store.path();
    let place = path.display().to_string();
    if !splits.is_empty() && splits.len() != demos.len() {
        return Err(DataError::invalid(
            &place,
            format!("{} split entries for {} demonstrations (give none or one each)", splits.len(), demos.len()),
        ));
    }
    let mut ids = HashSet::new();
    for d in demos {
        check_demo_for_saving(d)?;
        if !ids.insert(d.id.as_str()) {
            return Err(DataError::invalid(&place, format!("demonstration {:?} is given twice", d.id)));
        }
    }
    let encoded = demos.iter().map(snapshot::encode_demo).collect::<DataResult<Vec<_>>>()?;
    let users = new_users
        .iter()
        .map(|u| serde_json::to_string(u).map(|t| (u, t)))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| DataError::invalid(&place, format!("a user cannot be written as JSON: {e}")))?;
    store.write("adding demonstrations", |tx| {
        let profile = profile_of(tx, path)?;
        for (u, text) in &users {
            if let Some(c) = &u.calibration {
                c.check(&profile)?;
            }
            // A user already present (another import added them) is kept as is.
            sql(
                path,
                "adding a user",
                tx.execute(
                    "INSERT INTO users (id, position, record) \
                     VALUES (?1, (SELECT COALESCE(MAX(position), -1) + 1 FROM users), ?2) ON CONFLICT(id) DO NOTHING",
                    params![u.id, text],
                ),
            )?;
        }
        for (k, d) in encoded.iter().enumerate() {
            let demo = d.demo;
            if demo.profile != profile.name {
                return Err(DataError::invalid(
                    &place,
                    format!(
                        "demonstration {:?} uses profile {:?}, the session's is {:?}",
                        demo.id, demo.profile, profile.name
                    ),
                ));
            }
            demo.validate(Some(profile.channel_count()))?;
            let exists: Option<i64> = sql(
                path,
                "reading demonstrations",
                tx.query_row("SELECT 1 FROM demonstrations WHERE id = ?1", params![demo.id], |r| r.get(0)).optional(),
            )?;
            if exists.is_some() {
                return Err(DataError::invalid(
                    &place,
                    format!("the session already has a demonstration {:?}; nothing was added", demo.id),
                ));
            }
            let pos: i64 = sql(
                path,
                "reading demonstrations",
                tx.query_row("SELECT COALESCE(MAX(position), -1) + 1 FROM demonstrations", [], |r| r.get(0)),
            )?;
            insert_demo(tx, path, d, pos)?;
            if let Some(part) = splits.get(k).copied().flatten() {
                let part = if part == SplitPart::Train { PART_TRAIN } else { PART_TEST };
                sql(
                    path,
                    "writing the split",
                    tx.execute(
                        "INSERT INTO split (demo, part, position) \
                         VALUES (?1, ?2, (SELECT COALESCE(MAX(position), -1) + 1 FROM split WHERE part = ?2))",
                        params![demo.id, part],
                    ),
                )?;
            }
        }
        Ok(())
    })
}

/// [`Store::put_demonstration`].
pub(super) fn put_demonstration(store: &Store, demo: &Demonstration) -> DataResult<()> {
    let path = store.path();
    check_demo_for_saving(demo)?;
    let d = snapshot::encode_demo(demo)?;
    store.write("writing a demonstration", |tx| {
        let profile = profile_of(tx, path)?;
        demo.validate(Some(profile.channel_count()))?;
        frames_of(tx, path, &demo.id)?;
        // No base: every column is compared with the stored one by writing it.
        write_demo(tx, path, &d, None)
    })
}

/// [`Store::set_reference`].
pub(super) fn set_reference(store: &Store, demo: &str, segments: Option<&[Segment]>) -> DataResult<()> {
    set_references(store, &[(demo, segments)])
}

/// [`Store::set_references`]: every demonstration's reference in one
/// transaction, so a failure on one leaves all of them as they were.
pub(super) fn set_references(store: &Store, refs: &[(&str, Option<&[Segment]>)]) -> DataResult<()> {
    let path = store.path();
    let place = path.display().to_string();
    let texts = refs
        .iter()
        .map(|(demo, segments)| {
            segments
                .map(|s| serde_json::to_string(s))
                .transpose()
                .map_err(|e| DataError::invalid(&place, format!("the reference of {demo:?}: {e}")))
        })
        .collect::<DataResult<Vec<_>>>()?;
    store.write("writing reference labels", |tx| {
        for ((demo, segments), text) in refs.iter().zip(&texts) {
            let frames = frames_of(tx, path, demo)?;
            if let Some(s) = segments {
                check_segments(s, frames)
                    .map_err(|e| DataError::invalid(&place, format!("the reference of {demo:?}: {e}")))?;
            }
            sql(
                path,
                "writing reference labels",
                tx.execute("UPDATE demonstrations SET reference = ?2 WHERE id = ?1", params![demo, text]),
            )?;
        }
        Ok(())
    })
}

/// [`Store::set_mask`].
pub(super) fn set_mask(store: &Store, mask: &SensorMask) -> DataResult<()> {
    let path = store.path();
    let text = serde_json::to_string(mask)
        .map_err(|e| DataError::invalid(path.display().to_string(), format!("the sensor mask: {e}")))?;
    store.write("writing the sensor mask", |tx| {
        let profile = profile_of(tx, path)?;
        let unknown = mask.unknown_names(&profile);
        if !unknown.is_empty() {
            return Err(DataError::invalid(
                path.display().to_string(),
                format!("the sensor mask names unknown channels {unknown:?}"),
            ));
        }
        sql(path, "writing the sensor mask", tx.execute("UPDATE session SET mask = ?1 WHERE id = 1", params![text]))?;
        Ok(())
    })
}

/// [`Store::set_split`].
pub(super) fn set_split(store: &Store, split: &Split) -> DataResult<()> {
    let path = store.path();
    let place = path.display().to_string();
    let train: HashSet<&str> = split.train.iter().map(String::as_str).collect();
    if let Some(id) = split.test.iter().find(|id| train.contains(id.as_str())) {
        return Err(DataError::invalid(
            &place,
            format!("demonstration {id:?} is in both the training and the test set"),
        ));
    }
    store.write("writing the split", |tx| {
        sql(path, "writing the split", tx.execute("DELETE FROM split", []))?;
        for (part, ids) in [(PART_TRAIN, &split.train), (PART_TEST, &split.test)] {
            for (k, id) in ids.iter().enumerate() {
                frames_of(tx, path, id)
                    .map_err(|_| DataError::invalid(&place, format!("the split names unknown demonstration {id:?}")))?;
                sql(
                    path,
                    "writing the split",
                    tx.execute(
                        "INSERT INTO split (demo, part, position) VALUES (?1, ?2, ?3)",
                        params![id, part, k as i64],
                    ),
                )?;
            }
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reorder_puts_the_desired_keys_first_and_the_others_after_in_their_order() {
        // rows: (rowid, position, key)
        let rows = vec![(1, 0, "a"), (2, 1, "b"), (3, 2, "x"), (4, -1, "c")];
        // Desired a, c, b: x was added by someone else and goes last.
        let moves = reorder(rows.clone(), ["a", "c", "b"]);
        let mut pos: HashMap<i64, i64> = rows.iter().map(|(r, p, _)| (*r, *p)).collect();
        for (r, p) in &moves {
            pos.insert(*r, *p);
        }
        assert_eq!((pos[&1], pos[&4], pos[&2], pos[&3]), (0, 1, 2, 3));
        // Already in order: nothing moves. Unknown desired keys are ignored.
        assert!(reorder(vec![(1, 0, "a"), (2, 1, "b")], ["a", "zz", "b"]).is_empty());
    }
}
