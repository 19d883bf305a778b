//! `grasplab experiment adaptation` (issue 14, thesis 6.3): how far a few
//! demonstrations of a new user bring a multi-user system that never saw
//! them, beside the systems trained with that user's data.
//!
//! On the simulated thesis corpus: for each target user, the thesis system
//! ([`TrainSpec::thesis`]) is trained on the other users' training splits;
//! it is adapted with the first 1, 3, 5, 10 demonstrations of the target's
//! training split, supervised (transcriptions) and unsupervised (its own
//! confident recognition results), by MAP and by MLLR; every system is scored
//! on the target's test split. Beside it: the target's single-user system and
//! the multi-user system trained on every user's training split.

use crate::data::{Demonstration, Session};
use crate::model::adapt::Method;
use crate::model::train::Control;
use crate::model::TopologyConfig;
use crate::pipeline::adapt::{self, AdaptOptions, MllrShape, Supervision};
use crate::pipeline::{self, TrainSpec, TrainedModels};
use crate::sim::{simulate_session, CorpusConfig};
use anyhow::Result;
use rayon::prelude::*;
use serde::Serialize;
use std::fmt::Write;
use std::time::Instant;

/// What to run.
#[derive(Debug, Clone)]
pub struct AdaptationConfig {
    /// The corpus.
    pub corpus: CorpusConfig,
    /// Target users by index (0-based); the thesis's User4 is 3.
    pub targets: Vec<usize>,
    /// Adaptation demonstrations to try (0 is the unadapted system).
    pub counts: Vec<usize>,
    /// MAP's τ.
    pub tau: f64,
    /// The unsupervised confidence threshold, nats per frame.
    pub confidence: f64,
    /// The training configuration of every system.
    pub spec: TrainSpec,
    /// The shape of MLLR's transform.
    pub mllr: MllrShape,
    /// Train every system with grasplab's default recipe (chosen from the
    /// simulated session: features, per-user normalisation, the shape search)
    /// instead of `spec`.
    pub default_recipe: bool,
}

impl AdaptationConfig {
    /// The thesis corpus, User4 as the target (`all_users`: each user in turn).
    pub fn thesis(seed: u64, all_users: bool) -> Self {
        let corpus = CorpusConfig::thesis(seed);
        let targets = if all_users { (0..corpus.users).collect() } else { vec![corpus.users.saturating_sub(1)] };
        Self {
            corpus,
            targets,
            counts: vec![0, 1, 3, 5, 10],
            tau: 20.0,
            confidence: adapt::DEFAULT_CONFIDENCE,
            spec: TrainSpec::thesis(),
            mllr: MllrShape::PerBlock,
            default_recipe: false,
        }
    }

    /// A small version for tests: 4 users x 8 demonstrations, 5 states, 3 passes.
    pub fn quick(seed: u64) -> Self {
        let mut spec = TrainSpec::thesis();
        spec.topologies = TopologyConfig::with_states(5);
        spec.iterations = 3;
        spec.tuning_demos = 8;
        Self {
            corpus: CorpusConfig { demos_per_user: 8, train_per_user: 4, ..CorpusConfig::thesis(seed) },
            counts: vec![0, 1, 3],
            ..Self::thesis(seed, false)
        }
        .with_spec(spec)
    }

    fn with_spec(self, spec: TrainSpec) -> Self {
        Self { spec, ..self }
    }
}

/// One adapted system's result.
#[derive(Debug, Clone, Serialize)]
pub struct Cell {
    /// Adaptation demonstrations.
    pub demos: usize,
    /// MAP or MLLR.
    pub method: Method,
    /// MLLR's shape (per-block for MAP, which has none).
    pub shape: MllrShape,
    /// Unsupervised.
    pub unsupervised: bool,
    /// Accuracy on the target's test split, percent; `None` when the
    /// adaptation was refused (the reason is in `error`).
    pub accuracy: Option<f64>,
    /// Why it was refused.
    pub error: Option<String>,
    /// Frames used of the frames given.
    pub frames_used: usize,
    /// Frames given.
    pub frames: usize,
    /// Segments rejected by confidence (unsupervised).
    pub segments_rejected: usize,
    /// Seconds the adaptation took (recognition of the test split excluded).
    pub seconds: f64,
}

/// The results for one target user.
#[derive(Debug, Clone, Serialize)]
pub struct UserResult {
    /// Grasps in the user's test split.
    pub test_grasps: usize,
    /// The user.
    pub user: String,
    /// The multi-user system trained without the user.
    pub without: f64,
    /// The user's single-user system (all of the user's training split).
    pub single: f64,
    /// The multi-user system trained with the user's training split.
    pub with: f64,
    /// Every adapted system.
    pub cells: Vec<Cell>,
}

impl UserResult {
    /// The share of the gap between the system without the user and the best
    /// system with the user's data that `acc` closes (1 = all of it).
    pub fn gap_closed(&self, acc: f64) -> f64 {
        let best = self.single.max(self.with);
        if best <= self.without {
            f64::NAN
        } else {
            (acc - self.without) / (best - self.without)
        }
    }

    /// The accuracy of one cell.
    pub fn accuracy(&self, demos: usize, column: &Column) -> Option<f64> {
        if demos == 0 {
            return Some(self.without);
        }
        self.cell(demos, column).and_then(|c| c.accuracy)
    }

    /// The adapted system of one column from `demos` demonstrations.
    pub fn cell(&self, demos: usize, column: &Column) -> Option<&Cell> {
        self.cells.iter().find(|c| c.demos == demos && c.column() == *column)
    }
}

impl Cell {
    /// The table column the cell belongs to.
    pub fn column(&self) -> Column {
        Column { method: self.method, shape: self.shape, unsupervised: self.unsupervised }
    }
}

/// Everything the experiment prints.
#[derive(Debug, Clone, Serialize)]
pub struct AdaptationReport {
    /// Per target user.
    pub users: Vec<UserResult>,
    /// The counts tried.
    pub counts: Vec<usize>,
    /// τ.
    pub tau: f64,
    /// Confidence threshold.
    pub confidence: f64,
    /// The shape of MLLR's transform in the MLLR columns.
    pub mllr: MllrShape,
    /// Wall-clock seconds of the whole run.
    pub seconds: f64,
    /// Worker threads.
    pub threads: usize,
    /// Whether the systems were trained with the default recipe (else the
    /// thesis's configuration).
    pub default_recipe: bool,
}

fn by_ids<'a>(s: &'a Session, ids: &[String], keep: impl Fn(&str) -> bool) -> Vec<&'a Demonstration> {
    ids.iter().filter_map(|id| s.demonstration(id)).filter(|d| keep(&d.user)).collect()
}

fn accuracy(s: &Session, tm: &TrainedModels, test: &[&Demonstration]) -> Result<f64> {
    Ok(adapt::evaluate_on(s, tm, test)?.counts.acc())
}

/// One column of the table: a method, MLLR's shape and the supervision.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Column {
    /// MAP or MLLR.
    pub method: Method,
    /// MLLR's shape.
    pub shape: MllrShape,
    /// Unsupervised.
    pub unsupervised: bool,
}

impl Column {
    /// The column's heading ("MLLR (bias) unsupervised").
    pub fn heading(&self) -> String {
        let m = match self.method {
            Method::Map => "MAP".to_string(),
            Method::Mllr => format!("MLLR ({})", self.shape.name()),
            Method::Both => format!("MLLR ({}) + MAP", self.shape.name()),
        };
        format!("{m} {}", if self.unsupervised { "unsupervised" } else { "supervised" })
    }

    /// The column's short name ("mllr-bias unsup").
    pub fn short(&self) -> String {
        let m = match self.method {
            Method::Map => "map".to_string(),
            Method::Mllr => format!("mllr-{}", self.shape.name()),
            Method::Both => format!("both-{}", self.shape.name()),
        };
        format!("{m} {}", if self.unsupervised { "unsup" } else { "sup" })
    }
}

/// The table's columns: MAP, MLLR of the configured shape, MLLR of the bias
/// (the unsupervised default) and the bias then MAP (the supervised
/// default), each supervised and unsupervised.
pub fn columns(mllr: MllrShape) -> Vec<Column> {
    let mut shapes = vec![(Method::Map, MllrShape::PerBlock), (Method::Mllr, mllr)];
    if mllr != MllrShape::Bias {
        shapes.push((Method::Mllr, MllrShape::Bias));
    }
    // The supervised default: the offset, then MAP.
    shapes.push((Method::Both, MllrShape::Bias));
    shapes
        .into_iter()
        .flat_map(|(method, shape)| [false, true].map(|unsupervised| Column { method, shape, unsupervised }))
        .collect()
}

/// Runs the experiment. `tick` is called after each training run and each user.
pub fn run(cfg: &AdaptationConfig, tick: &(dyn Fn(&str) + Sync)) -> Result<AdaptationReport> {
    let start = Instant::now();
    let session = simulate_session(&cfg.corpus, "adaptation")?;
    let users: Vec<String> = session.users.iter().map(|u| u.id.clone()).collect();
    let spec = if cfg.default_recipe {
        pipeline::recipe::default_spec_for(&session, session.mask.clone()).0
    } else {
        cfg.spec.clone()
    };
    let train = |demos: &[&Demonstration], name: &str| -> Result<TrainedModels> {
        let (tm, _) = pipeline::train(&session, demos, &spec, name, &Control::default())?;
        tick(&format!("trained {name}"));
        Ok(tm)
    };
    let all_train = by_ids(&session, &session.split.train, |_| true);
    let with = train(&all_train, "multi-user")?;
    let targets: Vec<&String> = cfg.targets.iter().filter_map(|&u| users.get(u)).collect();
    let results: Vec<UserResult> = targets
        .par_iter()
        .map(|user| -> Result<UserResult> {
            let others = by_ids(&session, &session.split.train, |u| u != user.as_str());
            let own = by_ids(&session, &session.split.train, |u| u == user.as_str());
            let test = by_ids(&session, &session.split.test, |u| u == user.as_str());
            let without = train(&others, &format!("without {user}"))?;
            let single = train(&own, &format!("single {user}"))?;
            let mut cells = Vec::new();
            for &n in cfg.counts.iter().filter(|&&n| n > 0) {
                let demos = adapt::first_training_demos(&session, user, n);
                for col in columns(cfg.mllr) {
                    let Column { method, shape, unsupervised } = col;
                    let opts = AdaptOptions {
                        method,
                        tau: cfg.tau,
                        supervision: if unsupervised {
                            Supervision::Unsupervised { confidence: cfg.confidence }
                        } else {
                            Supervision::Supervised
                        },
                        mllr: shape,
                    };
                    let t = Instant::now();
                    let result = adapt::adapt_to_user(&session, &without, user, &demos, &opts, "adapted");
                    let seconds = t.elapsed().as_secs_f64();
                    let frames = demos.iter().map(|d| d.frame_count()).sum();
                    cells.push(match result {
                        Ok(a) => Cell {
                            demos: n,
                            method,
                            shape,
                            unsupervised,
                            accuracy: Some(accuracy(&session, &a.models, &test)?),
                            error: None,
                            frames_used: a.summary.frames_used,
                            frames,
                            segments_rejected: a.summary.segments_rejected,
                            seconds,
                        },
                        Err(e) => Cell {
                            demos: n,
                            method,
                            shape,
                            unsupervised,
                            accuracy: None,
                            error: Some(format!("{e:#}")),
                            frames_used: 0,
                            frames,
                            segments_rejected: 0,
                            seconds,
                        },
                    });
                }
            }
            let r = UserResult {
                test_grasps: test
                    .iter()
                    .flat_map(|d| d.transcription.iter())
                    .filter(|l| session.inventory.role_of(l) == Some(crate::model::ClassRole::Grasp))
                    .count(),
                user: user.to_string(),
                without: accuracy(&session, &without, &test)?,
                single: accuracy(&session, &single, &test)?,
                with: accuracy(&session, &with, &test)?,
                cells,
            };
            tick(&format!("adapted to {user}"));
            Ok(r)
        })
        .collect::<Result<_>>()?;
    Ok(AdaptationReport {
        users: results,
        counts: cfg.counts.clone(),
        tau: cfg.tau,
        confidence: cfg.confidence,
        mllr: cfg.mllr,
        seconds: start.elapsed().as_secs_f64(),
        threads: rayon::current_num_threads(),
        default_recipe: cfg.default_recipe,
    })
}

fn pct(v: Option<f64>) -> String {
    v.map_or_else(|| "refused".to_string(), |a| format!("{a:.1}"))
}

/// The report as Markdown tables.
pub fn markdown(r: &AdaptationReport) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "## Adapting the multi-user system to a new user ({}; MAP tau {}, unsupervised confidence {} nats/frame, MLLR {})\n",
        if r.default_recipe { "grasplab's default recipe" } else { "the thesis's system" },
        r.tau,
        r.confidence,
        r.mllr.name()
    );
    for u in &r.users {
        let _ = writeln!(s, "### {} (grasp accuracy % on {}'s test split, {} grasps)\n", u.user, u.user, u.test_grasps);
        let _ = writeln!(
            s,
            "multi-user without {}: {:.1}; single-user {}: {:.1}; multi-user with {}'s training data: {:.1}\n",
            u.user, u.without, u.user, u.single, u.user, u.with
        );
        let cols = columns(r.mllr);
        let heads: Vec<String> = cols.iter().map(Column::heading).collect();
        let _ = writeln!(s, "| demonstrations | {} |", heads.join(" | "));
        let _ = writeln!(s, "|---:|{}", "---:|".repeat(cols.len()));
        for &n in &r.counts {
            let cells: Vec<String> = cols.iter().map(|c| pct(u.accuracy(n, c))).collect();
            let _ = writeln!(s, "| {n} | {} |", cells.join(" | "));
        }
        let _ = writeln!(s);
        if r.counts.contains(&5) {
            let closed: Vec<String> = cols
                .iter()
                .map(|c| match u.accuracy(5, c) {
                    Some(a) => format!("{} {:.0} %", c.short(), 100.0 * u.gap_closed(a)),
                    None => format!("{} refused", c.short()),
                })
                .collect();
            let _ = writeln!(s, "gap closed with 5 demonstrations: {}", closed.join(", "));
            let times: Vec<String> = cols
                .iter()
                .filter_map(|col| u.cell(5, col).map(|c| format!("{} {:.3} s", col.short(), c.seconds)))
                .collect();
            let _ = writeln!(s, "adaptation time from 5 demonstrations: {}", times.join(", "));
        }
        let worst: Vec<String> = cols
            .iter()
            .filter(|c| c.unsupervised)
            .filter_map(|c| {
                let w = r
                    .counts
                    .iter()
                    .filter(|&&n| n > 0)
                    .filter_map(|&n| u.accuracy(n, c))
                    .map(|a| a - u.without)
                    .fold(f64::INFINITY, f64::min);
                w.is_finite().then(|| format!("{} {w:+.1}", c.short()))
            })
            .collect();
        if !worst.is_empty() {
            let _ = writeln!(s, "unsupervised, worst change from the unadapted system (points): {}", worst.join(", "));
        }
        let refused: Vec<String> = u
            .cells
            .iter()
            .filter_map(|c| c.error.as_ref().map(|e| format!("{} {} demos: {e}", c.column().short(), c.demos)))
            .collect();
        for e in refused {
            let _ = writeln!(s, "refused: {e}");
        }
        let _ = writeln!(s);
    }
    let _ = writeln!(s, "ran in {:.1} s on {} threads", r.seconds, r.threads);
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Where unsupervised adaptation loses (run by hand): User4, the thesis
    /// system without User4, 5 demonstrations, MAP, each recognised with the
    /// unadapted set; segments kept: all, margin >= 20, or only the correct
    /// ones (an oracle from the simulator's truth).
    #[test]
    #[ignore]
    fn unsupervised_with_an_oracle_filter() {
        use crate::model::adapt::{adapt as engine, AdaptConfig, AdaptExample, MapConfig};
        use crate::model::train::{Example, TranscriptionPrep};
        let cfg = AdaptationConfig::thesis(1, false);
        let s = simulate_session(&cfg.corpus, "a").expect("simulate");
        let others = by_ids(&s, &s.split.train, |u| u != "User4");
        let test = by_ids(&s, &s.split.test, |u| u == "User4");
        let (base, _) = pipeline::train(&s, &others, &cfg.spec, "b", &Control::default()).expect("train");
        let net = pipeline::network(&base).expect("net");
        let demos = adapt::first_training_demos(&s, "User4", 5);
        let obs: Vec<_> = demos.iter().map(|d| pipeline::features_of(&s, d, &base.spec).expect("f")).collect();
        let hyps: Vec<_> = obs
            .iter()
            .map(|o| crate::model::decode::decode(&base.models, &net, o, &base.spec.decode).expect("d").segments)
            .collect();
        let labels: Vec<Vec<String>> = hyps.iter().map(|h| h.iter().map(|x| x.label.clone()).collect()).collect();
        println!("unadapted: {:.1}", accuracy(&s, &base, &test).expect("acc"));
        for filter in ["all", "margin 20", "oracle", "oracle grasps only"] {
            let weights: Vec<Vec<f64>> = demos
                .iter()
                .zip(&obs)
                .zip(&hyps)
                .map(|((d, o), h)| {
                    let truth = pipeline::aligned_segments(d).expect("truth");
                    let margins = adapt::segment_margins(&base.models, o, h);
                    let mut w = vec![0.0; o.len()];
                    for (seg, m) in h.iter().zip(margins) {
                        let mid = (seg.start + seg.end) / 2;
                        let t = truth.iter().find(|t| t.start <= mid && mid <= t.end).map(|t| t.label.as_str());
                        let right = t == Some(seg.label.as_str());
                        let grasp = s.inventory.role_of(&seg.label) == Some(crate::model::ClassRole::Grasp);
                        let keep = match filter {
                            "all" => true,
                            "margin 20" => m >= 20.0,
                            "oracle" => right,
                            _ => right && grasp,
                        };
                        if keep {
                            w[seg.start..=seg.end].iter_mut().for_each(|x| *x = 1.0);
                        }
                    }
                    w
                })
                .collect();
            let ex: Vec<AdaptExample<'_>> = demos
                .iter()
                .zip(&obs)
                .zip(labels.iter().zip(&weights))
                .map(|((d, o), (l, w))| AdaptExample {
                    example: Example { id: &d.id, obs: o, labels: l, segments: None },
                    frame_weights: Some(w),
                })
                .collect();
            let c = AdaptConfig { method: Method::Map, map: MapConfig::default(), ..AdaptConfig::default() };
            let a = engine(&base.models, &ex, &TranscriptionPrep::none(), &c).expect("adapts");
            let tm = TrainedModels { models: a.models, ..base.clone() };
            let kept: f64 = weights.iter().flatten().sum();
            println!("{filter}: {kept} frames kept, accuracy {:.1}", accuracy(&s, &tm, &test).expect("acc"));
        }
    }

    #[test]
    fn the_quick_experiment_fills_every_cell_and_prints_the_table() {
        let r = run(&AdaptationConfig::quick(2), &|_| {}).expect("runs");
        assert_eq!(r.users.len(), 1);
        let u = &r.users[0];
        assert_eq!(u.user, "User4");
        // The quick corpus: 4 test demonstrations of 3 grasps each.
        assert_eq!(u.test_grasps, 12);
        // Counts 1 and 3, eight columns each (MAP, MLLR per block, MLLR of the
        // bias, the bias then MAP).
        assert_eq!(u.cells.len(), 16);
        for c in &u.cells {
            assert!(c.accuracy.is_some() || c.error.is_some());
            assert!(c.frames_used <= c.frames);
        }
        let text = markdown(&r);
        assert!(text.contains("| 3 |") && text.contains("MAP unsupervised"), "{text}");
        assert!(text.contains("User4's test split, 12 grasps"), "{text}");
        assert!(text.contains("MLLR (bias) unsupervised") && text.contains("mllr-bias unsup"), "{text}");
        assert!(text.contains("the thesis's system"), "{text}");
    }

    /// `--default-recipe`: every system is what `grasplab train` makes without
    /// options (here with per-user normalisation), and the table says so.
    #[test]
    fn the_quick_experiment_runs_on_the_default_recipe() {
        let cfg = AdaptationConfig { counts: vec![0, 1], default_recipe: true, ..AdaptationConfig::quick(3) };
        let r = run(&cfg, &|_| {}).expect("runs");
        assert!(r.default_recipe);
        assert_eq!(r.users[0].cells.len(), 8);
        assert!(r.users[0].without > 0.0);
        assert!(markdown(&r).contains("grasplab's default recipe"));
    }
}
