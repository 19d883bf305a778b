//! XDF recordings (LabRecorder's files of LSL streams) into a session: each
//! glove stream becomes a demonstration, its channels matched to the
//! session's device profile by label as a live stream's are
//! ([`super::live::ChannelMap`]), its timestamps put on the recording
//! computer's clock with the file's clock offsets and made relative to the
//! first sample. Streams that are not the glove (markers, EEG, another
//! channel count) are skipped with a note, unless asked for by name.

use std::path::Path;

use anyhow::{bail, Result};

use super::live::{self, ChannelMap};
use crate::data::timing::median_period;
use crate::data::{Demonstration, Session, UserRecord};
use crate::formats::xdf::{read_xdf_file, ChannelFormat, XdfStream};

/// What to import.
#[derive(Debug, Clone, Default)]
pub struct XdfImportOptions {
    /// Who performed.
    pub user: String,
    /// The grasps performed (each followed by the release class).
    pub labels: Vec<String>,
    /// Import these streams (by name); empty: every stream that fits the profile.
    pub streams: Vec<String>,
    /// The id of the demonstration (one stream only); default: the file's
    /// name, with `_STREAM` when there are several.
    pub id: Option<String>,
}

/// Demonstrations read from an XDF file, checked and ready to add.
#[derive(Debug, Clone)]
pub struct XdfImport {
    /// The new demonstrations.
    pub demos: Vec<Demonstration>,
    /// Users the session does not have yet.
    pub new_users: Vec<UserRecord>,
    /// What was done and skipped, for people.
    pub notes: Vec<String>,
}

fn safe(s: &str) -> String {
    s.chars().map(|c| if c.is_ascii_alphanumeric() || "_-.".contains(c) { c } else { '_' }).collect()
}

/// Reads `path` and makes its glove streams demonstrations of `session`.
pub fn prepare_xdf_import(session: &Session, path: &Path, opts: &XdfImportOptions) -> Result<XdfImport> {
    let file = read_xdf_file(path)?;
    let show = path.display().to_string();
    for want in &opts.streams {
        if !file.streams.iter().any(|s| &s.name == want) {
            let names: Vec<String> = file.streams.iter().map(|s| format!("{:?}", s.name)).collect();
            bail!("{show} has no stream {want:?} (it has {})", names.join(", "));
        }
    }
    if !opts.labels.is_empty() {
        let mut rng = rand::rng();
        live::label_set(session, &opts.user, &opts.labels, &[], 0, &mut rng)?;
    }
    let mut notes = Vec::new();
    let mut chosen: Vec<(&XdfStream, ChannelMap)> = Vec::new();
    for s in &file.streams {
        let named = opts.streams.contains(&s.name);
        if !opts.streams.is_empty() && !named {
            continue;
        }
        let fits = if s.format == ChannelFormat::String {
            Err(format!("stream {:?} holds text (markers), not glove readings", s.name))
        } else if s.sample_count() == 0 {
            Err(format!("stream {:?} has no samples", s.name))
        } else {
            ChannelMap::new(&session.profile, &s.name, s.channel_count, &s.channels).map_err(|e| e.to_string())
        };
        match fits {
            Ok(map) => {
                notes.push(map.note.clone());
                chosen.push((s, map));
            }
            Err(why) if named => bail!("{show}: {why}"),
            Err(why) => notes.push(format!("skipped: {why}")),
        }
    }
    if chosen.is_empty() {
        bail!(
            "{show}: no stream fits the session's device profile {:?} ({} channels){}",
            session.profile.name,
            session.profile.channel_count(),
            if notes.is_empty() { String::new() } else { format!("; {}", notes.join("; ")) }
        );
    }
    if opts.id.is_some() && chosen.len() > 1 {
        bail!("--id names one demonstration, but {} streams fit; choose one with --stream", chosen.len());
    }
    let stem = safe(&path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "xdf".into()));
    let mut demos = Vec::new();
    for (s, map) in &chosen {
        let id = match &opts.id {
            Some(id) => id.clone(),
            None if chosen.len() == 1 => stem.clone(),
            None => format!("{stem}_{}", safe(&s.name)),
        };
        if session.demonstration(&id).is_some() || demos.iter().any(|d: &Demonstration| d.id == id) {
            bail!("the session already has a demonstration {id:?} (give another with --id)");
        }
        let synced = s.synced_timestamps();
        let period = if s.nominal_rate > 0.0 {
            1.0 / s.nominal_rate
        } else {
            median_period(&synced).unwrap_or(1.0 / session.profile.frame_rate_hz)
        };
        // Stamps relative to the first; a step backwards (a clock reset in
        // the sender) is re-based one period after the previous stamp, as a
        // live recording does, so time keeps rising and no sample is lost.
        let t0 = synced[0];
        let (mut ts, mut shift, mut back) = (Vec::with_capacity(synced.len()), 0.0, 0usize);
        for &t in &synced {
            let mut r = t - t0 + shift;
            if let Some(&last) = ts.last() {
                if r < last {
                    shift += last + period - r;
                    r = last + period;
                    back += 1;
                }
            }
            ts.push(r);
        }
        let nc = s.channel_count;
        let mut data = Vec::with_capacity(s.sample_count() * map.index.len());
        for k in 0..s.sample_count() {
            let sample = &s.values[k * nc..(k + 1) * nc];
            data.extend(map.index.iter().map(|&i| sample[i]));
        }
        if let Some(i) = data.iter().position(|v| !v.is_finite()) {
            let ch = &session.profile.channels[i % map.index.len()].name;
            bail!(
                "{show}: stream {:?} has a value that is not a number at sample {} ({ch})",
                s.name,
                i / map.index.len()
            );
        }
        let cap = live::Capture { timestamps: ts, data, ..live::Capture::default() };
        let d = live::to_demonstration(session, &cap, &id, &opts.user, &opts.labels, None);
        let offsets = s.clock_offsets.len();
        notes.push(format!(
            "{id}: stream {:?}, {} samples, {:.2} s, {offsets} clock offset{} applied{}",
            s.name,
            d.frame_count(),
            d.duration(),
            if offsets == 1 { "" } else { "s" },
            if back > 0 { format!(", {back} backward steps re-based") } else { String::new() }
        ));
        d.validate(Some(session.profile.channel_count()))?;
        demos.push(d);
    }
    let new_users = if session.user(&opts.user).is_none() {
        vec![UserRecord {
            id: opts.user.clone(),
            description: format!("imported from {show}"),
            calibration: None,
            calibration_poses: None,
            hand_scale: None,
        }]
    } else {
        Vec::new()
    };
    Ok(XdfImport { demos, new_users, notes })
}
