//! The thesis's experiments (chapter 5), run on a simulated corpus and printed
//! beside the published figures.
//!
//! Every figure is computed here from our own runs: the corpus is simulated
//! (4 users x 56 demonstrations, 28/28 split per user), the models trained
//! from transcriptions with a flat start, the test splits recognised with the
//! thesis grammar, and accuracy scored over grasps as HResults does.

use crate::data::{Demonstration, FeatureBlock, FeatureSet, Session};
use crate::model::score::Evaluation;
use crate::model::train::Control;
use crate::model::{Segment, TopologyConfig};
use crate::pipeline::{self, TrainSpec, TrainedModels};
use crate::sim::{simulate_session, CorpusConfig};
use anyhow::Result;
use rayon::prelude::*;
use serde::Serialize;
use std::fmt::Write;
use std::time::Instant;

/// Thesis table 5.1: single-user accuracy per feature set (Ang, Tac, Ang+Tac, Ang+AngDiff+Tac).
pub const PUBLISHED_5_1: [[f64; 4]; 4] =
    [[84.5, 76.8, 92.2, 88.7], [86.9, 82.1, 88.7, 85.1], [81.5, 67.8, 85.7, 95.2], [81.5, 57.1, 76.8, 79.2]];
/// Thesis table 5.2: multi-user accuracy (Ang, Tac, Ang+Tac).
pub const PUBLISHED_5_2: [f64; 3] = [88.8, 64.1, 90.9];
/// Thesis table 5.3: the multi-user Ang+Tac model on each user's test set.
pub const PUBLISHED_5_3: [f64; 4] = [91.1, 89.9, 90.5, 92.2];

/// What to run.
#[derive(Debug, Clone)]
pub struct ThesisConfig {
    /// The corpus.
    pub corpus: CorpusConfig,
    /// Embedded passes (thesis: 8).
    pub iterations: usize,
    /// Emitting states of grasp, RLS and GARBAGE models (thesis: 9).
    pub states: usize,
    /// The range of the states sweep.
    pub state_sweep: Vec<usize>,
    /// The last pass of the iterations sweep.
    pub max_iterations: usize,
}

impl ThesisConfig {
    /// The thesis's setup.
    pub fn thesis(seed: u64) -> Self {
        Self {
            corpus: CorpusConfig::thesis(seed),
            iterations: 8,
            states: 9,
            state_sweep: (5..=11).collect(),
            max_iterations: 12,
        }
    }

    /// A small version for tests: 4 users x 8 demonstrations, few sweeps.
    pub fn quick(seed: u64) -> Self {
        Self {
            corpus: CorpusConfig { demos_per_user: 8, train_per_user: 4, ..CorpusConfig::thesis(seed) },
            iterations: 4,
            states: 5,
            state_sweep: vec![3, 5],
            max_iterations: 4,
        }
    }
}

/// Accuracy with the boundary error of matched grasps.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Score {
    /// Accuracy in percent.
    pub accuracy: f64,
    /// Median |start offset| of matched grasps, ms.
    pub grasp_start_median_ms: f64,
    /// Median |end offset| of matched grasps, ms.
    pub grasp_end_median_ms: f64,
    /// Insertions.
    pub insertions: usize,
    /// Deletions.
    pub deletions: usize,
    /// Substitutions.
    pub substitutions: usize,
    /// Grasps in the reference.
    pub n: usize,
    /// The insertion penalty the system decoded with (chosen on its training split).
    pub penalty: f64,
}

impl Score {
    fn of(ev: &Evaluation, penalty: f64) -> Self {
        Self {
            penalty,
            accuracy: ev.counts.acc(),
            grasp_start_median_ms: ev.grasp_boundaries.start_median_ms,
            grasp_end_median_ms: ev.grasp_boundaries.end_median_ms,
            insertions: ev.counts.i,
            deletions: ev.counts.d,
            substitutions: ev.counts.s,
            n: ev.counts.n,
        }
    }
}

/// Everything the experiments print.
#[derive(Debug, Clone, Serialize)]
pub struct ThesisReport {
    /// Users in table order.
    pub users: Vec<String>,
    /// Table 5.1: per user, per feature set.
    pub table_5_1: Vec<[Score; 4]>,
    /// Table 5.2: Ang, Tac, Ang+Tac.
    pub table_5_2: [Score; 3],
    /// Table 5.3: the multi-user Ang+Tac model per user.
    pub table_5_3: Vec<Score>,
    /// Ang+Tac with and without TacMax.
    pub tacmax: [Score; 2],
    /// Ang+Tac with and without the garbage model inserted in training.
    pub garbage: [Score; 2],
    /// grasplab's default recipe (`grasplab train` without options: features
    /// from the glove, bootstrap from labels made from the contacts, the
    /// grammar of the trained classes) beside the thesis system.
    pub recipe: Score,
    /// (emitting states, score).
    pub states: Vec<(usize, Score)>,
    /// (passes, score).
    pub iterations: Vec<(usize, Score)>,
    /// Demonstrations and frames of the corpus.
    pub demonstrations: usize,
    /// Frames of the corpus.
    pub frames: usize,
    /// Wall-clock seconds of the whole run.
    pub seconds: f64,
    /// Worker threads.
    pub threads: usize,
}

fn by_ids<'a>(s: &'a Session, ids: &[String], user: Option<&str>) -> Vec<&'a Demonstration> {
    ids.iter().filter_map(|id| s.demonstration(id)).filter(|d| user.is_none_or(|u| d.user == u)).collect()
}

fn spec(features: FeatureSet, cfg: &ThesisConfig) -> TrainSpec {
    let mut s = TrainSpec::with_features(features);
    s.iterations = cfg.iterations;
    s.topologies = TopologyConfig::with_states(cfg.states);
    s
}

/// `grasplab train`'s defaults on this corpus: features and initialisation
/// from the data ([`pipeline::recipe`]), GARBAGE's states set apart, each
/// model's shape chosen on held-out data ([`pipeline::shape`]), the grammar
/// built from the trained classes, the session's mask stored with the models.
fn recipe_spec(session: &Session, cfg: &ThesisConfig) -> TrainSpec {
    let (mut s, _) = pipeline::recipe::default_spec_for(session, session.mask.clone());
    s.iterations = cfg.iterations;
    s.topologies = TopologyConfig::with_states(cfg.states);
    // The thesis experiments tune the penalty on 32 training demonstrations
    // per candidate, like every other row of the tables.
    s.tuning_demos = pipeline::TUNING_DEMOS;
    s
}

/// Trains on `train`, recognises `test`, scores; returns the hypotheses too.
fn run(
    s: &Session,
    train: &[&Demonstration],
    test: &[&Demonstration],
    spec: &TrainSpec,
) -> Result<(Evaluation, Vec<Vec<Segment>>, TrainedModels)> {
    let (tm, _) = pipeline::train(s, train, spec, "experiment", &Control::default())?;
    let hyps: Vec<Vec<Segment>> = pipeline::recognize(s, &tm, test)?.into_iter().map(|d| d.segments).collect();
    Ok((pipeline::score(s, test, &hyps), hyps, tm))
}

/// Runs every experiment. `tick` is called after each training run.
pub fn run_all(cfg: &ThesisConfig, tick: &(dyn Fn(&str) + Sync)) -> Result<ThesisReport> {
    let start = Instant::now();
    let session = simulate_session(&cfg.corpus, "thesis")?;
    let users: Vec<String> = session.users.iter().map(|u| u.id.clone()).collect();
    let train_all = by_ids(&session, &session.split.train, None);
    let test_all = by_ids(&session, &session.split.test, None);

    // Table 5.1: every user and feature set, in parallel.
    let jobs: Vec<(usize, usize)> = (0..users.len()).flat_map(|u| (0..4).map(move |f| (u, f))).collect();
    let single: Vec<((usize, usize), Score)> = jobs
        .par_iter()
        .map(|&(u, f)| {
            let tr = by_ids(&session, &session.split.train, Some(&users[u]));
            let te = by_ids(&session, &session.split.test, Some(&users[u]));
            let (ev, _, tm) = run(&session, &tr, &te, &spec(FeatureSet::ALL[f], cfg))?;
            tick(&format!("table 5.1 {} {}", users[u], FeatureSet::ALL[f].label()));
            Ok(((u, f), Score::of(&ev, tm.spec.decode.insertion_penalty)))
        })
        .collect::<Result<_>>()?;
    let mut table_5_1 = vec![[Score::of(&Evaluation::default(), 0.0); 4]; users.len()];
    for ((u, f), sc) in single {
        table_5_1[u][f] = sc;
    }

    // The iterations sweep trains Ang+Tac pass by pass; its pass at the
    // thesis's iteration count is the Ang+Tac system of tables 5.2 and 5.3.
    let base = spec(FeatureSet::AngTac, cfg);
    let mut iterations = Vec::new();
    let mut main_hyps: Option<(Evaluation, Vec<Vec<Segment>>, f64)> = None;
    {
        let mut one = base.clone();
        one.iterations = 1;
        let (mut tm, _) = pipeline::train(&session, &train_all, &one, "iterations", &Control::default())?;
        let obs: Vec<_> =
            train_all.par_iter().map(|d| pipeline::features_of(&session, d, &base)).collect::<Result<Vec<_>>>()?;
        let ex: Vec<_> = train_all
            .iter()
            .zip(&obs)
            .map(|(d, o)| crate::model::train::Example { id: &d.id, obs: o, labels: &d.transcription, segments: None })
            .collect();
        for k in 1..=cfg.max_iterations {
            if k > 1 {
                let out = crate::model::train::train_embedded(
                    &tm.models,
                    &ex,
                    &base.prep,
                    &base.reest,
                    1,
                    &Control::default(),
                )?;
                tm.models = out.models().clone();
                // The penalty belongs to the models: choose it again for each pass.
                tm.spec.decode.insertion_penalty = pipeline::tune_insertion_penalty(&session, &tm, &train_all)?.0;
            }
            let hyps: Vec<Vec<Segment>> =
                pipeline::recognize(&session, &tm, &test_all)?.into_iter().map(|d| d.segments).collect();
            let ev = pipeline::score(&session, &test_all, &hyps);
            iterations.push((k, Score::of(&ev, tm.spec.decode.insertion_penalty)));
            if k == cfg.iterations {
                main_hyps = Some((ev, hyps, tm.spec.decode.insertion_penalty));
            }
            tick(&format!("iterations {k}"));
        }
    }
    let (main_ev, main_h, main_p) = match main_hyps {
        Some(m) => m,
        None => {
            let (ev, h, tm) = run(&session, &train_all, &test_all, &base)?;
            (ev, h, tm.spec.decode.insertion_penalty)
        }
    };

    // Table 5.2 (Ang, Tac) and the TacMax and garbage variants.
    let mut no_tacmax = base.clone();
    no_tacmax.features.blocks.retain(|b| *b != FeatureBlock::TacMax);
    let mut no_garbage = base.clone();
    no_garbage.prep.garbage_between_pairs = false;
    no_garbage.prep.garbage_at_ends = false;
    let variants =
        [spec(FeatureSet::Ang, cfg), spec(FeatureSet::Tac, cfg), no_tacmax, no_garbage, recipe_spec(&session, cfg)];
    let var_scores: Vec<Score> = variants
        .par_iter()
        .enumerate()
        .map(|(i, sp)| {
            let (ev, _, tm) = run(&session, &train_all, &test_all, sp)?;
            tick(&format!("variant {}", ["Ang", "Tac", "no TacMax", "no garbage", "default recipe"][i]));
            Ok(Score::of(&ev, tm.spec.decode.insertion_penalty))
        })
        .collect::<Result<_>>()?;
    let main = Score::of(&main_ev, main_p);

    // Table 5.3: the multi-user Ang+Tac system on each user's test set.
    let table_5_3 = users
        .iter()
        .map(|u| {
            let (d, h): (Vec<&Demonstration>, Vec<Vec<Segment>>) =
                test_all.iter().zip(&main_h).filter(|(d, _)| &d.user == u).map(|(d, h)| (*d, h.clone())).unzip();
            Score::of(&pipeline::score(&session, &d, &h), main_p)
        })
        .collect();

    // Emitting states.
    let states: Vec<(usize, Score)> = cfg
        .state_sweep
        .par_iter()
        .map(|&n| {
            if n == cfg.states {
                return Ok((n, main));
            }
            let mut sp = base.clone();
            sp.topologies = TopologyConfig::with_states(n);
            let (ev, _, tm) = run(&session, &train_all, &test_all, &sp)?;
            tick(&format!("{n} states"));
            Ok((n, Score::of(&ev, tm.spec.decode.insertion_penalty)))
        })
        .collect::<Result<_>>()?;

    Ok(ThesisReport {
        users,
        table_5_1,
        table_5_2: [var_scores[0], var_scores[1], main],
        table_5_3,
        tacmax: [main, var_scores[2]],
        garbage: [main, var_scores[3]],
        recipe: var_scores[4],
        states,
        iterations,
        demonstrations: session.demonstrations.len(),
        frames: session.demonstrations.iter().map(|d| d.frame_count()).sum(),
        seconds: start.elapsed().as_secs_f64(),
        threads: rayon::current_num_threads(),
    })
}

fn pct(v: f64) -> String {
    format!("{v:.1}%")
}

/// The report as Markdown.
pub fn markdown(r: &ThesisReport) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# The thesis experiments on a simulated corpus\n");
    let _ = writeln!(
        s,
        "{} demonstrations ({} frames) from {} simulated users, half of each user's for training and half for testing; flat start, embedded Baum-Welch, the insertion penalty chosen on each system's training split, Viterbi over the thesis grammar; accuracy over grasps (HResults). Each cell: ours / thesis.\n",
        r.demonstrations,
        r.frames,
        r.users.len()
    );
    let _ = writeln!(s, "## Table 5.1: single-user systems\n");
    let _ = writeln!(s, "| | Ang | Tac | Ang+Tac | Ang+AngDiff+Tac |\n|---|---|---|---|---|");
    for (u, row) in r.table_5_1.iter().enumerate() {
        let _ = write!(s, "| {} ", r.users[u]);
        for (f, sc) in row.iter().enumerate() {
            let publ = PUBLISHED_5_1.get(u).map_or("-".to_string(), |p| pct(p[f]));
            let _ = write!(s, "| {} / {} ", pct(sc.accuracy), publ);
        }
        let _ = writeln!(s, "|");
    }
    let _ = writeln!(s, "\n## Table 5.2: the multi-user system\n");
    let _ = writeln!(s, "| | Ang | Tac | Ang+Tac |\n|---|---|---|---|");
    let _ = writeln!(
        s,
        "| Users 1-{} | {} / {} | {} / {} | {} / {} |",
        r.users.len(),
        pct(r.table_5_2[0].accuracy),
        pct(PUBLISHED_5_2[0]),
        pct(r.table_5_2[1].accuracy),
        pct(PUBLISHED_5_2[1]),
        pct(r.table_5_2[2].accuracy),
        pct(PUBLISHED_5_2[2])
    );
    let _ = writeln!(s, "\n## Table 5.3: the multi-user Ang+Tac system on each user's test set\n");
    let _ = write!(s, "|");
    for u in &r.users {
        let _ = write!(s, " | {u}");
    }
    let _ = writeln!(s, " |\n|---{}|", "|---".repeat(r.users.len()));
    let _ = write!(s, "| Users 1-{}, Ang+Tac", r.users.len());
    for (i, sc) in r.table_5_3.iter().enumerate() {
        let publ = PUBLISHED_5_3.get(i).map_or("-".to_string(), |p| pct(*p));
        let _ = write!(s, " | {} / {}", pct(sc.accuracy), publ);
    }
    let _ = writeln!(s, " |");
    let detail = |s: &mut String, name: &str, sc: &Score| {
        let _ = writeln!(
            s,
            "| {name} | {} | {} | {} | {} | {} | {:.0} ms | {:.0} ms |",
            pct(sc.accuracy),
            sc.penalty,
            sc.substitutions,
            sc.deletions,
            sc.insertions,
            sc.grasp_start_median_ms,
            sc.grasp_end_median_ms
        );
    };
    let head = "| system | accuracy | insertion penalty | S | D | I | grasp start error (median) | grasp end error (median) |\n|---|---|---|---|---|---|---|---|";
    let _ = writeln!(s, "\n## The tactile maximum (thesis 5.3.2: it places grasp and release bounds better)\n\n{head}");
    detail(&mut s, "Ang+Tac with TacMax", &r.tacmax[0]);
    detail(&mut s, "Ang+Tac without TacMax", &r.tacmax[1]);
    let _ = writeln!(
        s,
        "\n## The garbage model (thesis 5.3.3: without it, grasp and release segments grow long)\n\n{head}"
    );
    detail(&mut s, "GARBAGE inserted in training", &r.garbage[0]);
    detail(&mut s, "clean labels (no GARBAGE)", &r.garbage[1]);
    let _ = writeln!(
        s,
        "\n## grasplab's default recipe beside the thesis system (`grasplab train` without options: features from the glove's channels, models bootstrapped from labels made from the tactile contacts, GARBAGE's states set apart, the shape chosen on held-out training demonstrations, the grammar of the trained classes)\n\n{head}"
    );
    detail(&mut s, "thesis system (flat start, thesis grammar)", &r.garbage[0]);
    detail(&mut s, "default recipe", &r.recipe);
    let _ = writeln!(s, "\n## Emitting states (thesis 5.2.2: 9 states gave the best results, tried 5 to 11)\n\n| emitting states | accuracy | insertion penalty | I | grasp start error |\n|---|---|---|---|---|");
    for (n, sc) in &r.states {
        let _ = writeln!(
            s,
            "| {n} | {} | {} | {} | {:.0} ms |",
            pct(sc.accuracy),
            sc.penalty,
            sc.insertions,
            sc.grasp_start_median_ms
        );
    }
    let _ = writeln!(
        s,
        "\n## Training iterations (thesis 5.2.2: stable after 8)\n\n| passes | accuracy | insertion penalty | I |\n|---|---|---|---|"
    );
    for (k, sc) in &r.iterations {
        let _ = writeln!(s, "| {k} | {} | {} | {} |", pct(sc.accuracy), sc.penalty, sc.insertions);
    }
    let _ = writeln!(s, "\nRan in {:.1} s on {} threads.", r.seconds, r.threads);
    s
}
