//! `grasplab info`: what a session holds, without opening files by hand
//! (project issue 16, item 4): users, demonstrations (split, length, labels
//! present), model sets (configuration, training) and recognition runs.
//! Reads the database's index only (no frames, no models), so it is quick
//! whatever the recordings' length; a JSON-only folder is read whole. Writes
//! nothing.

use crate::data::store::{self, DemoSummary, ModelSetSummary, SessionIndex, Store};
use crate::data::Session;
use anyhow::{Context, Result};
use serde_json::Value;
use std::fmt::Write as _;
use std::path::PathBuf;

/// `grasplab info`.
#[derive(Debug, Clone, clap::Args)]
pub struct InfoArgs {
    /// The session folder.
    #[arg(long, value_name = "DIR")]
    pub session: PathBuf,
    /// Print JSON (the whole index) instead of text.
    #[arg(long)]
    pub json: bool,
    /// Leave out the table of demonstrations (counts only).
    #[arg(long)]
    pub brief: bool,
}

/// Where the index came from.
fn read_index(dir: &std::path::Path) -> Result<(SessionIndex, String)> {
    match Store::open_existing(dir)? {
        Some(s) => Ok((
            s.load_index()?,
            format!("database {}{}", s.path().display(), if s.is_read_only() { " (read-only)" } else { "" }),
        )),
        None => {
            let s = Session::load(dir).with_context(|| format!("{} holds no readable session", dir.display()))?;
            Ok((SessionIndex::of(&s), format!("JSON folder {} (no database yet)", dir.display())))
        }
    }
}

/// Runs `info`.
pub fn run(a: &InfoArgs) -> Result<()> {
    if !store::holds_session(&a.session) {
        anyhow::bail!(
            "{} holds no session (neither {} nor {})",
            a.session.display(),
            store::DB_FILE,
            crate::data::session::SESSION_FILE
        );
    }
    let (index, source) = read_index(&a.session)?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&index)?);
    } else {
        print!("{}", render(&index, &source, a.brief));
    }
    Ok(())
}

/// The index as text.
pub fn render(ix: &SessionIndex, source: &str, brief: bool) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "session {:?}: {source}", ix.name);
    if !ix.description.is_empty() {
        let _ = writeln!(out, "  {}", ix.description);
    }
    let masked: Vec<&str> = ix.mask.names().collect();
    let _ = writeln!(
        out,
        "profile {:?}: {} channels at {} Hz; {} masked{}",
        ix.profile.name,
        ix.profile.channel_count(),
        ix.profile.frame_rate_hz,
        masked.len(),
        if masked.is_empty() { String::new() } else { format!(" ({})", masked.join(", ")) }
    );
    let _ = writeln!(out, "users ({}):", ix.users.len());
    for u in &ix.users {
        let demos = ix.demonstrations.iter().filter(|d| d.user == u.id).count();
        let mut notes = vec![format!("{demos} demonstrations")];
        notes.push(if u.calibration.is_some() { "calibrated".into() } else { "nominal calibration".into() });
        if let Some(h) = u.hand_scale {
            notes.push(format!("hand scale {h}"));
        }
        if !u.description.is_empty() {
            notes.push(u.description.clone());
        }
        let _ = writeln!(out, "  {}: {}", u.id, notes.join(", "));
    }
    let frames: usize = ix.demonstrations.iter().map(|d| d.frames).sum();
    let secs: f64 = ix.demonstrations.iter().map(|d| d.duration_s).sum();
    let count = |p: Option<&str>| ix.demonstrations.iter().filter(|d| d.split == p).count();
    let _ = writeln!(
        out,
        "demonstrations ({}; {} train, {} test, {} in neither; {frames} frames, {secs:.0} s):",
        ix.demonstrations.len(),
        count(Some("train")),
        count(Some("test")),
        count(None)
    );
    let with = |f: fn(&DemoSummary) -> bool| ix.demonstrations.iter().filter(|d| f(d)).count();
    let _ = writeln!(
        out,
        "  with reference labels {}, ground truth {}, a hypothesis {}",
        with(|d| d.has_reference),
        with(|d| d.has_truth),
        with(|d| d.hypothesis_from.is_some())
    );
    if !brief && !ix.demonstrations.is_empty() {
        let w = ix.demonstrations.iter().map(|d| d.id.len()).max().unwrap_or(2).max(2);
        let uw = ix.demonstrations.iter().map(|d| d.user.len()).max().unwrap_or(4).max(4);
        let _ = writeln!(out, "  {:<w$}  {:<uw$}  split  {:>8}  {:>9}  labels", "id", "user", "frames", "seconds");
        for d in &ix.demonstrations {
            let mut labels = vec![format!("transcription ({})", d.transcription.len())];
            if d.has_reference {
                labels.push("reference".into());
            }
            if d.has_truth {
                labels.push("truth".into());
            }
            if let Some(m) = &d.hypothesis_from {
                labels.push(format!("hypothesis ({m})"));
            }
            let _ = writeln!(
                out,
                "  {:<w$}  {:<uw$}  {:<5}  {:>8}  {:>9.2}  {}",
                d.id,
                d.user,
                d.split.unwrap_or("-"),
                d.frames,
                d.duration_s,
                labels.join(", ")
            );
        }
    }
    let _ = writeln!(out, "model sets ({}):", ix.model_sets.len());
    for m in &ix.model_sets {
        let _ = writeln!(out, "  {}: {}", m.name, config_summary(m));
    }
    let _ = writeln!(out, "recognition runs ({}):", ix.recognition_runs.len());
    for r in &ix.recognition_runs {
        let _ = writeln!(
            out,
            "  {}: {} demonstrations ({} train, {} test, {} in neither)",
            r.model_set,
            r.demonstrations,
            r.train,
            r.test,
            r.demonstrations - r.train - r.test
        );
    }
    out
}

/// One line about a model set from its stored configuration and report
/// (a field missing from an older or foreign record is left out).
pub fn config_summary(m: &ModelSetSummary) -> String {
    let c = &m.config;
    let mut parts = Vec::new();
    if let Some(blocks) = c.pointer("/features/blocks").and_then(Value::as_array) {
        parts.push(blocks.iter().filter_map(Value::as_str).collect::<Vec<_>>().join("+"));
    }
    let topo = |group: &str| -> Option<String> {
        let t = c.pointer(&format!("/topologies/{group}"))?;
        let states = t.get("states")?.as_u64()?;
        let kind = match t.get("kind").and_then(Value::as_str) {
            Some("ergodic") => " ergodic",
            Some("left_to_right") if t.get("skip").and_then(Value::as_bool) == Some(true) => " with skips",
            _ => "",
        };
        Some(format!("{group} {states}{kind}"))
    };
    let groups: Vec<String> = ["grasp", "release", "garbage", "silence"].iter().filter_map(|g| topo(g)).collect();
    if !groups.is_empty() {
        parts.push(format!("states: {}", groups.join(", ")));
    }
    if let Some(k) = c.get("mixtures").and_then(Value::as_u64) {
        parts.push(format!("{k} mixture{}", if k == 1 { "" } else { "s" }));
    }
    // Per-model shapes (chosen on held-out data, or given): "states x components".
    let overrides = c.pointer("/topologies/overrides").and_then(Value::as_object);
    let mixtures = c.get("mixture_overrides").and_then(Value::as_object);
    let mut by_shape: std::collections::BTreeMap<String, Vec<&str>> = std::collections::BTreeMap::new();
    for name in overrides.into_iter().flat_map(|o| o.keys()).chain(mixtures.into_iter().flat_map(|m| m.keys())) {
        let states = overrides.and_then(|o| o.get(name)).and_then(|t| t.get("states")).and_then(Value::as_u64);
        let mix = mixtures.and_then(|m| m.get(name)).and_then(Value::as_u64);
        let shape = format!(
            "{} x {}",
            states.map_or("-".to_string(), |n| n.to_string()),
            mix.map_or("-".to_string(), |n| n.to_string())
        );
        let names = by_shape.entry(shape).or_default();
        if !names.contains(&name.as_str()) {
            names.push(name);
        }
    }
    if !by_shape.is_empty() {
        let list: Vec<String> = by_shape.iter().map(|(sh, names)| format!("{sh} for {}", names.join(" "))).collect();
        parts.push(format!("per model (states x components): {}", list.join(", ")));
    }
    if let Some(n) = c.get("iterations").and_then(Value::as_u64) {
        parts.push(format!("{n} passes"));
    }
    if let Some(i) = c.get("init").and_then(Value::as_str) {
        parts.push(format!("{i} start"));
    }
    if let Some(p) = c.pointer("/decode/insertion_penalty").and_then(Value::as_f64) {
        let tuned = c.get("tune_penalty").and_then(Value::as_bool) == Some(true);
        parts.push(format!("penalty {p}{}", if tuned { " (tuned)" } else { "" }));
    }
    if c.get("mask").is_some_and(|m| !m.is_null()) {
        parts.push("own sensor mask".into());
    }
    if let Some(a) = c.get("adapted").filter(|a| !a.is_null()) {
        let field = |k: &str| a.get(k).and_then(Value::as_str).unwrap_or("?").to_string();
        let demos = a.get("demos").and_then(Value::as_array).map_or(0, Vec::len);
        let how =
            if a.get("unsupervised").and_then(Value::as_bool) == Some(true) { "unsupervised" } else { "supervised" };
        let method = match a.get("mllr").and_then(Value::as_str) {
            Some(shape) => format!("{} ({shape})", field("method")),
            None => field("method"),
        };
        parts.push(format!(
            "adapted from {:?} for {} ({method}, {how}, {demos} demonstrations)",
            field("base"),
            field("user"),
        ));
    }
    if let Some(last) = m.report.get("iterations").and_then(Value::as_array).and_then(|v| v.last()) {
        let ll = last.get("log_likelihood").and_then(Value::as_f64);
        let frames = last.get("frames").and_then(Value::as_f64);
        let examples = last.get("examples").and_then(Value::as_u64);
        if let (Some(ll), Some(f), Some(e)) = (ll, frames, examples) {
            parts.push(format!(
                "trained on {e} demonstrations ({f} frames), last pass {:.4} per frame",
                ll / f.max(1.0)
            ));
        }
    }
    if parts.is_empty() {
        "no readable configuration".into()
    } else {
        parts.join("; ")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    #[test]
    fn the_sample_is_described_without_writing_anything() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("sessions/sample");
        let (ix, source) = read_index(&dir).unwrap();
        assert!(source.starts_with("JSON folder"), "{source}");
        assert!(!store::has_database(&dir), "info wrote a database into the repository's sample");
        let text = render(&ix, &source, false);
        assert!(text.contains("users (4):"), "{text}");
        assert!(text.contains("demonstrations (16; 8 train, 8 test, 0 in neither"), "{text}");
        assert!(
            text.contains("thesis-ang-tac: Ang+Tac+TacMax; states: grasp 9, release 9, garbage 9 ergodic, silence 3"),
            "{text}"
        );
        assert!(text.contains("penalty -800 (tuned)"), "{text}");
        assert!(text.contains("thesis-ang-tac: 16 demonstrations (8 train, 8 test, 0 in neither)"), "{text}");
        assert!(text.contains("u1_d000"), "{text}");
        assert!(!render(&ix, &source, true).contains("u1_d000"));
    }

    #[test]
    fn shapes_chosen_per_model_are_listed_by_shape() {
        let config = serde_json::json!({
            "mixtures": 1,
            "topologies": {
                "grasp": {"kind": "left_to_right", "states": 9, "skip": false},
                "overrides": {
                    "PoS": {"kind": "left_to_right", "states": 5, "skip": false},
                    "TVII": {"kind": "left_to_right", "states": 5, "skip": false}
                }
            },
            "mixture_overrides": {"PoS": 1, "TVII": 2}
        });
        let m = ModelSetSummary { name: "auto".into(), config, report: Value::Null };
        let line = config_summary(&m);
        assert!(line.contains("per model (states x components): 5 x 1 for PoS, 5 x 2 for TVII"), "{line}");
    }
}
