//! `grasplab experiment gloves`: the default recipe (`grasplab train` without
//! options) on simulated gloves that are not the thesis's, with the artefacts
//! of real recordings (issue 17): fingertip force sensors with rest readings
//! of 10-30 % of their range, a stuck channel, drift, a driver that drops a
//! third of the time in pauses, users whose postures differ by 20-30 degrees
//! per joint, one file per grasp, no release, no contact sensors at all.
//!
//! Each scenario is simulated, stripped of everything a real recording does
//! not have (the reference labels; the simulator's ground truth is kept only
//! to score against, and the default recipe never reads it), trained with
//! the default recipe and scored against the ground truth in recorded time.
//! Beside each, the yardstick of [`pipeline::baseline`]: a linear classifier
//! of the same grasps with their true segments given.

use std::fmt::Write;
use std::time::Instant;

use anyhow::Result;
use serde::Serialize;

use crate::data::Demonstration;
use crate::model::score::Evaluation;
use crate::model::train::Control;
use crate::model::Segment;
use crate::pipeline::{self, baseline};
use crate::sim::{simulate_session, CorpusConfig, GloveArtefacts, GloveLayout};

/// How a scenario is tested.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Protocol {
    /// Train on every user's training split, test on the test split.
    Split,
    /// Each user in turn is held out: train on the others' demonstrations
    /// (both splits), test on all of theirs; the folds pooled.
    LeaveUsersOut,
}

/// One simulated glove and task.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// A short name for the table.
    pub name: &'static str,
    /// What the scenario holds, for the report.
    pub what: &'static str,
    /// The corpus.
    pub corpus: CorpusConfig,
    /// How it is tested.
    pub protocol: Protocol,
}

/// The objects of the few-object tasks: a mug held in a power grasp, a pen
/// in a tip pinch, a key in a lateral pinch, a ball in a spherical grip and a
/// card held flat between the fingers (adduction).
const THREE: [&str; 3] = ["PoS", "Tip", "Lat"];
const FIVE: [&str; 5] = ["PoS", "Tip", "Lat", "PoD", "Add"];

/// The scenarios, full size (`quick`: a handful of demonstrations each, for
/// smoke tests).
pub fn scenarios(seed: u64, quick: bool) -> Vec<Scenario> {
    let size = |users: usize, demos: usize, train: usize| {
        if quick {
            (2, 6, 3)
        } else {
            (users, demos, train)
        }
    };
    let corpus = |glove, classes: &[&'static str], grasps, art: GloveArtefacts, (users, demos, train)| {
        CorpusConfig {
            users,
            demos_per_user: demos,
            train_per_user: train,
            grasps_per_demo: grasps,
            // The thesis's pad degradation belongs to its glove.
            degradation: false,
            loose_user: None,
            careful_user: None,
            glove,
            classes: classes.to_vec(),
            artefacts: art,
            ..CorpusConfig::thesis(seed)
        }
    };
    let without_gaps = GloveArtefacts { gaps: None, ..GloveArtefacts::real_glove() };
    vec![
        Scenario {
            name: "fingertip FSR, 3 objects",
            what: "two bend sensors per digit and a force sensor per fingertip; rest readings 10-30 % of range, \
                   one stuck channel, drift, users 20-30 deg apart; 2 users, 3 objects, 2 grasps per recording",
            corpus: corpus(GloveLayout::BendTip, &THREE, 2, without_gaps.clone(), size(2, 24, 12)),
            protocol: Protocol::Split,
        },
        Scenario {
            name: "fingertip FSR, 5 objects, gaps",
            what: "the same glove behind a driver that pauses 0.3-1 s every 1-2 s; 3 users, 5 objects, \
                   3 grasps per recording",
            corpus: corpus(GloveLayout::BendTip, &FIVE, 3, GloveArtefacts::real_glove(), size(3, 20, 10)),
            protocol: Protocol::Split,
        },
        Scenario {
            name: "fingertip FSR, one file per grasp",
            what: "the same glove, one recording per grasp (reach, grasp, release), 3 users, 5 objects",
            corpus: corpus(
                GloveLayout::BendTip,
                &FIVE,
                3,
                GloveArtefacts { per_grasp_files: true, ..without_gaps.clone() },
                size(3, 10, 5),
            ),
            protocol: Protocol::Split,
        },
        Scenario {
            name: "fingertip FSR, new users",
            what: "the fingertip glove, one file per grasp, users 20-30 deg apart; 4 users, 5 objects, each user \
                   held out in turn",
            corpus: corpus(
                GloveLayout::BendTip,
                &FIVE,
                3,
                GloveArtefacts { per_grasp_files: true, ..without_gaps.clone() },
                size(4, 10, 5),
            ),
            protocol: Protocol::LeaveUsersOut,
        },
        Scenario {
            name: "bend only, no release, new users",
            what: "two bend sensors per digit and no contact sensor; reach and hold until the recording ends \
                   (one file per grasp, no release), users 20-30 deg apart; 4 users, 5 objects, each user \
                   held out in turn",
            corpus: corpus(
                GloveLayout::Bend,
                &FIVE,
                3,
                GloveArtefacts { per_grasp_files: true, no_release: true, stuck_channels: 0, ..without_gaps.clone() },
                size(4, 10, 5),
            ),
            protocol: Protocol::LeaveUsersOut,
        },
        Scenario {
            name: "bend only, no release, new users, alike hands",
            what: "the scenario above with users whose postures do not differ by more than the simulator's \
                   own user models: what the 20-30 deg offsets cost",
            corpus: corpus(
                GloveLayout::Bend,
                &FIVE,
                3,
                GloveArtefacts {
                    per_grasp_files: true,
                    no_release: true,
                    stuck_channels: 0,
                    user_joint_offset_deg: None,
                    ..without_gaps.clone()
                },
                size(4, 10, 5),
            ),
            protocol: Protocol::LeaveUsersOut,
        },
    ]
}

/// One scenario's result.
#[derive(Debug, Clone, Serialize)]
pub struct ScenarioResult {
    /// The scenario's name.
    pub name: String,
    /// What it holds.
    pub what: String,
    /// How it was tested.
    pub protocol: Protocol,
    /// Demonstrations (recordings) in the session.
    pub demonstrations: usize,
    /// Share of the recording time missing in gaps, percent.
    pub missing_percent: f64,
    /// Grasp accuracy, percent.
    pub accuracy: f64,
    /// Hits, substitutions, deletions, insertions, grasps.
    pub counts: [usize; 5],
    /// Median |start offset| of matched grasps, ms of recorded time.
    pub grasp_start_median_ms: f64,
    /// Median |end offset| of matched grasps (the release), ms of recorded time.
    pub grasp_end_median_ms: f64,
    /// The linear classifier with the true segments given: held posture, and
    /// with the closing motion (percent; `None` where it could not be fitted).
    pub linear: [Option<f64>; 2],
    /// Whether the hand angles were normalised per user (the default) or not.
    pub user_norm: bool,
    /// What the recipe chose (the first fold's notes for leave-users-out).
    pub choices: Vec<String>,
    /// Wall-clock seconds.
    pub seconds: f64,
}

/// Everything `experiment gloves` prints.
#[derive(Debug, Clone, Serialize)]
pub struct GlovesReport {
    /// One row per scenario.
    pub scenarios: Vec<ScenarioResult>,
    /// Wall-clock seconds of the whole run.
    pub seconds: f64,
}

/// Runs every scenario; `tick` is called after each training run.
pub fn run(scenarios: &[Scenario], tick: &(dyn Fn(&str) + Sync)) -> Result<GlovesReport> {
    let start = Instant::now();
    let results = scenarios
        .iter()
        .flat_map(|s| [true, false].map(|norm| (s, norm)))
        .map(|(s, norm)| run_one(s, norm, tick))
        .collect::<Result<Vec<_>>>()?;
    Ok(GlovesReport { scenarios: results, seconds: start.elapsed().as_secs_f64() })
}

/// The training runs [`run`] makes (for a progress bar).
pub fn training_runs(scenarios: &[Scenario]) -> usize {
    scenarios
        .iter()
        .map(|s| match s.protocol {
            Protocol::Split => 2,
            Protocol::LeaveUsersOut => 2 * s.corpus.users,
        })
        .sum()
}

fn run_one(sc: &Scenario, user_norm: bool, tick: &(dyn Fn(&str) + Sync)) -> Result<ScenarioResult> {
    let start = Instant::now();
    let mut session = simulate_session(&sc.corpus, sc.name)?;
    // What a real recording has: no reference labels, the classes the task
    // uses, the glove's own mask (none).
    for d in &mut session.demonstrations {
        d.reference = None;
    }
    let folds: Vec<(Vec<&Demonstration>, Vec<&Demonstration>)> = match sc.protocol {
        Protocol::Split => {
            let pick = |ids: &[String]| ids.iter().filter_map(|id| session.demonstration(id)).collect::<Vec<_>>();
            vec![(pick(&session.split.train), pick(&session.split.test))]
        }
        Protocol::LeaveUsersOut => session
            .users
            .iter()
            .map(|u| {
                let (test, train): (Vec<&Demonstration>, Vec<&Demonstration>) =
                    session.demonstrations.iter().partition(|d| d.user == u.id);
                (train, test)
            })
            .collect(),
    };
    let mut demos: Vec<&Demonstration> = Vec::new();
    let mut hyps: Vec<Vec<Segment>> = Vec::new();
    let mut linear = [(0usize, 0usize); 2];
    let mut linear_ok = [true; 2];
    let mut choices = Vec::new();
    for (k, (train, test)) in folds.iter().enumerate() {
        let (mut spec, why) = pipeline::recipe::default_spec_for(&session, session.mask.clone());
        if !user_norm {
            spec.user_norm = None;
        }
        let (tm, _) = pipeline::train(&session, train, &spec, "gloves", &Control::default())?;
        tick(&format!("{} fold {}", sc.name, k + 1));
        if k == 0 {
            choices.push(why);
            choices.push(tm.report.init.clone());
            choices.extend(tm.report.notes.iter().cloned());
        }
        hyps.extend(pipeline::recognize(&session, &tm, test)?.into_iter().map(|d| d.segments));
        demos.extend(test.iter().copied());
        for (j, what) in [baseline::Posture::Held, baseline::Posture::HeldAndClosing].into_iter().enumerate() {
            match baseline::linear_on_segments(&session, train, test, what) {
                Ok(r) => {
                    linear[j].0 += r.correct;
                    linear[j].1 += r.total;
                }
                Err(_) => linear_ok[j] = false,
            }
        }
    }
    let ev: Evaluation = pipeline::score(&session, &demos, &hyps);
    let c = &ev.counts;
    // Gaps as `import csv` reports them (steps over three median periods).
    let gap_params = crate::data::timing::GapParams::default();
    let frames: f64 = session.demonstrations.iter().map(Demonstration::duration).sum();
    let missing: f64 = session
        .demonstrations
        .iter()
        .map(|d| crate::data::timing::GapReport::of(&d.timestamps, &gap_params).missing_s)
        .sum::<f64>()
        + 0.0;
    Ok(ScenarioResult {
        name: sc.name.to_string(),
        what: sc.what.to_string(),
        protocol: sc.protocol,
        user_norm,
        demonstrations: session.demonstrations.len(),
        missing_percent: if frames > 0.0 { 100.0 * missing / frames } else { 0.0 },
        accuracy: c.acc(),
        counts: [c.h, c.s, c.d, c.i, c.n],
        grasp_start_median_ms: ev.grasp_boundaries.start_median_ms,
        grasp_end_median_ms: ev.grasp_boundaries.end_median_ms,
        linear: [0, 1]
            .map(|j| (linear_ok[j] && linear[j].1 > 0).then(|| 100.0 * linear[j].0 as f64 / linear[j].1 as f64)),
        choices,
        seconds: start.elapsed().as_secs_f64(),
    })
}

/// The report as Markdown.
pub fn markdown(r: &GlovesReport) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "## The default recipe on simulated gloves that are not the thesis's\n\n\
         `grasplab train` without options on each session (no reference labels: models start from the \
         contacts where the glove has contact sensors), scored against the simulator's ground truth in \
         recorded time. Linear: a linear classifier of the same grasps with the true segments given (held \
         posture / with the closing motion).\n"
    );
    let _ = writeln!(
        s,
        "| scenario | test | recordings | missing | per-user norm | Acc | H/S/D/I of N | start median | end median | linear held | linear closing |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|");
    let pct = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.1} %"));
    for x in &r.scenarios {
        let [h, sub, d, i, n] = x.counts;
        let _ = writeln!(
            s,
            "| {} | {} | {} | {:.0} % | {} | {:.1} % | {h}/{sub}/{d}/{i} of {n} | {:.0} ms | {:.0} ms | {} | {} |",
            x.name,
            match x.protocol {
                Protocol::Split => "test split",
                Protocol::LeaveUsersOut => "users held out",
            },
            x.demonstrations,
            x.missing_percent,
            if x.user_norm { "yes (default)" } else { "no" },
            x.accuracy,
            x.grasp_start_median_ms,
            x.grasp_end_median_ms,
            pct(x.linear[0]),
            pct(x.linear[1]),
        );
    }
    for x in r.scenarios.iter().filter(|x| x.user_norm) {
        let _ = writeln!(s, "\n### {}\n\n{} ({:.1} s)\n", x.name, x.what, x.seconds);
        for c in &x.choices {
            let _ = writeln!(s, "- {c}");
        }
    }
    let _ = writeln!(s, "\n{} scenarios in {:.1} s", r.scenarios.len(), r.seconds);
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quick_scenarios_train_and_score_every_glove() {
        let sc = scenarios(3, true);
        let r = run(&sc, &|_| {}).expect("runs");
        assert_eq!(r.scenarios.len(), 2 * sc.len());
        for x in &r.scenarios {
            let [h, s, d, _, n] = x.counts;
            assert!(n > 0, "{}: no grasps scored", x.name);
            assert_eq!(h + s + d, n, "{}", x.name);
            assert!(!x.choices.is_empty(), "{}", x.name);
        }
        // The bend-only glove has no contact sensors: angles and their deltas.
        let bend = r.scenarios.iter().find(|x| x.name.starts_with("bend")).expect("bend scenario");
        assert!(bend.choices[0].contains("Ang+AngDiff"), "{:?}", bend.choices);
        // The gappy driver drops a share of the time.
        let gaps = r.scenarios.iter().find(|x| x.name.contains("gaps")).expect("gap scenario");
        assert!(gaps.missing_percent > 10.0, "{}", gaps.missing_percent);
        assert!(markdown(&r).contains("| fingertip FSR, 3 objects |"));
    }
}
