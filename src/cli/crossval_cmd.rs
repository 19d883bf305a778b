//! `grasplab crossval`: leave-users-out evaluation, since a new user is the
//! normal case for a trained recogniser.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{bail, Result};

use super::session_cmds::{spec_from, TrainOptions};
use crate::data::{Demonstration, Session};
use crate::model::score::Counts;
use crate::model::train::Control;
use crate::model::Segment;
use crate::pipeline;
use crate::pipeline::baseline::{linear_on_segments, LinearResult, Posture};

/// `grasplab crossval`.
///
/// For each user in turn: trains on every demonstration of the other users
/// (both splits), recognises every demonstration of that user, and scores
/// them; then the pooled result. Nothing is stored in the session. Prints one
/// line per fold (`User3: Acc 91.7% [H=..] grasp start median .. ms`) and an
/// `all:` line, each followed by the yardstick: a linear classifier of the
/// same grasps with their true segments given (held posture, and with the
/// closing motion; see `pipeline::baseline`), where the demonstrations have
/// time-aligned labels.
#[derive(Debug, Clone, clap::Args)]
pub struct CrossvalArgs {
    /// The session folder.
    #[arg(long, value_name = "DIR")]
    pub session: PathBuf,
    /// Hold out only these users (default: each user in turn).
    #[arg(long = "user", value_name = "U")]
    pub users: Vec<String>,
    /// How to train each fold.
    #[command(flatten)]
    pub opts: TrainOptions,
}

/// Runs `crossval`.
pub fn run(a: &CrossvalArgs) -> Result<()> {
    let session = Session::load(&a.session)?;
    let all_users: Vec<String> = session.users.iter().map(|u| u.id.clone()).collect();
    let held: Vec<String> = if a.users.is_empty() { all_users.clone() } else { a.users.clone() };
    if let Some(u) = held.iter().find(|u| !all_users.contains(u)) {
        bail!("the session has no user {u:?} (users: {})", all_users.join(", "));
    }
    if all_users.len() < 2 {
        bail!("leave-users-out needs at least two users; the session has {}", all_users.len());
    }
    let start = Instant::now();
    let mut pooled_demos: Vec<&Demonstration> = Vec::new();
    let mut pooled_hyps: Vec<Vec<Segment>> = Vec::new();
    let mut pooled_linear = [LinearResult { correct: 0, total: 0 }, LinearResult { correct: 0, total: 0 }];
    for u in &held {
        let train: Vec<&Demonstration> = session.demonstrations.iter().filter(|d| &d.user != u).collect();
        let test: Vec<&Demonstration> = session.demonstrations.iter().filter(|d| &d.user == u).collect();
        if test.is_empty() || train.is_empty() {
            println!("{u}: skipped ({} training, {} test demonstrations)", train.len(), test.len());
            continue;
        }
        let spec = spec_from(&a.opts, &session, &train)?;
        let (tm, _) = pipeline::train(&session, &train, &spec, "crossval", &Control::default())?;
        for note in
            pipeline::dead_sensors::notes(&session, &pipeline::dead_sensors::dead_for_users(&session, &tm, &test))
        {
            eprintln!("note: {note}");
        }
        let hyps: Vec<Vec<Segment>> =
            pipeline::recognize(&session, &tm, &test)?.into_iter().map(|d| d.segments).collect();
        let ev = pipeline::score(&session, &test, &hyps);
        println!("{u}: {} ({} training demonstrations of other users)", line(&ev.counts, &ev), train.len());
        println!("  {}", baseline_line(&session, &train, &test, &mut pooled_linear));
        pooled_demos.extend(test);
        pooled_hyps.extend(hyps);
    }
    let ev = pipeline::score(&session, &pooled_demos, &pooled_hyps);
    println!("all: {}", line(&ev.counts, &ev));
    if pooled_linear.iter().any(|r| r.total > 0) {
        let [held, closing] = &pooled_linear;
        println!(
            "  linear classifier on the true grasp segments, all folds: held posture {:.1}% ({} of {}), \
             with the closing motion {:.1}% ({} of {})",
            held.accuracy(),
            held.correct,
            held.total,
            closing.accuracy(),
            closing.correct,
            closing.total
        );
    }
    println!("{} folds in {:.1} s", held.len(), start.elapsed().as_secs_f64());
    Ok(())
}

/// The fold's linear baseline (see [`pipeline::baseline`]), added to `pooled`.
fn baseline_line(
    session: &Session,
    train: &[&Demonstration],
    test: &[&Demonstration],
    pooled: &mut [LinearResult; 2],
) -> String {
    let mut parts = Vec::new();
    for (k, what) in [Posture::Held, Posture::HeldAndClosing].into_iter().enumerate() {
        match linear_on_segments(session, train, test, what) {
            Ok(r) => {
                pooled[k].correct += r.correct;
                pooled[k].total += r.total;
                parts.push(format!("{:.1}% ({} of {})", r.accuracy(), r.correct, r.total));
            }
            Err(e) => return format!("linear classifier: not computed ({e:#})"),
        }
    }
    format!(
        "linear classifier on the true grasp segments: held posture {}, with the closing motion {}",
        parts[0], parts[1]
    )
}

fn line(c: &Counts, ev: &crate::model::score::Evaluation) -> String {
    let b = &ev.grasp_boundaries;
    let timing = if b.count > 0 {
        format!("; grasp start median {:.0} ms, end median {:.0} ms", b.start_median_ms, b.end_median_ms)
    } else {
        String::new()
    };
    format!("Acc {:.1}% [H={}, S={}, D={}, I={}, N={}]{timing}", c.acc(), c.h, c.s, c.d, c.i, c.n)
}
