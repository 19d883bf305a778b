//! `grasplab experiment`: the thesis's experiments, printed as tables.

use super::progress::counter;
use crate::experiment::thesis::{markdown, run_all, ThesisConfig};
use anyhow::{bail, Result};

/// Which experiment.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Which {
    /// Tables 5.1-5.3, TacMax, the garbage model, emitting states 3-11 and passes 1-12.
    Thesis,
    /// Adapting the multi-user system to a new user (issue 14): 0-10
    /// demonstrations, MAP and MLLR, supervised and unsupervised.
    Adaptation,
    /// The default recipe on simulated gloves that are not the thesis's
    /// (fingertip force sensors with baselines, gaps, one file per grasp, no
    /// release, no contact sensors), beside a linear classifier (issue 17).
    Gloves,
}

/// `grasplab experiment`.
#[derive(Debug, Clone, clap::Args)]
pub struct ExperimentArgs {
    /// The experiment to run.
    #[arg(value_enum)]
    pub which: Which,
    /// Seed of the simulated corpus.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// A small corpus and short sweeps (seconds instead of a minute), for smoke tests.
    #[arg(long)]
    pub quick: bool,
    /// Print JSON instead of Markdown.
    #[arg(long)]
    pub json: bool,
    /// Adaptation: adapt to each user in turn, not only User4.
    #[arg(long)]
    pub all_users: bool,
    /// Adaptation: full MLLR matrices instead of one block per feature block.
    #[arg(long)]
    pub mllr_full: bool,
    /// Adaptation: the unsupervised confidence threshold, nats per frame.
    #[arg(long, allow_hyphen_values = true)]
    pub confidence: Option<f64>,
    /// Adaptation: test demonstrations per user (default: the thesis corpus's
    /// 28, 84 grasps, so one grasp is 1.2 points). More make each cell's
    /// accuracy less noisy; the corpus then differs (training and test
    /// demonstrations are recorded alternately).
    #[arg(long)]
    pub test_demos: Option<usize>,
    /// Adaptation: MAP's prior weight tau, in frames (default 20, HTK's).
    #[arg(long)]
    pub tau: Option<f64>,
    /// Adaptation: train every system with grasplab's default recipe (what
    /// `grasplab train` does without options: features from the glove,
    /// per-user normalisation, the shape search) instead of the thesis's.
    #[arg(long)]
    pub default_recipe: bool,
}

/// Runs `experiment`.
pub fn run(a: &ExperimentArgs) -> Result<()> {
    match a.which {
        Which::Adaptation => return adaptation(a),
        Which::Gloves => return gloves(a),
        Which::Thesis => {}
    }
    let cfg = if a.quick { ThesisConfig::quick(a.seed) } else { ThesisConfig::thesis(a.seed) };
    let runs = cfg.corpus.users * 4 + cfg.max_iterations + 4 + cfg.state_sweep.len().saturating_sub(1);
    with_progress(runs as u64, "training runs", a.json, |tick| run_all(&cfg, tick), markdown)
}

/// Runs an experiment under a progress bar of `steps` ticks, then prints its
/// report as JSON or Markdown.
fn with_progress<R: serde::Serialize>(
    steps: u64,
    what: &str,
    json: bool,
    run: impl FnOnce(&(dyn Fn(&str) + Sync)) -> Result<R>,
    markdown: impl FnOnce(&R) -> String,
) -> Result<()> {
    let bar = counter(steps, what);
    let tick = |step: &str| {
        bar.set_message(step.to_string());
        bar.inc(1);
    };
    let report = run(&tick)?;
    bar.finish_and_clear();
    if json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print!("{}", markdown(&report));
    }
    Ok(())
}

/// Runs `experiment adaptation`.
fn adaptation(a: &ExperimentArgs) -> Result<()> {
    use crate::experiment::adaptation::{markdown, run, AdaptationConfig};
    let mut cfg = if a.quick { AdaptationConfig::quick(a.seed) } else { AdaptationConfig::thesis(a.seed, a.all_users) };
    if a.mllr_full {
        cfg.mllr = crate::pipeline::adapt::MllrShape::Full;
    }
    if let Some(c) = a.confidence {
        super::checks::finite("--confidence", c)?;
        cfg.confidence = c;
    }
    if a.all_users {
        cfg.targets = (0..cfg.corpus.users).collect();
    }
    if let Some(t) = a.tau {
        super::checks::non_negative("--tau", t)?;
        cfg.tau = t;
    }
    cfg.default_recipe = a.default_recipe;
    if let Some(n) = a.test_demos {
        if n == 0 {
            bail!("--test-demos must be at least 1: the accuracy is measured on the test demonstrations");
        }
        cfg.corpus.demos_per_user = cfg.corpus.train_per_user + n;
    }
    with_progress(1 + 3 * cfg.targets.len() as u64, "training runs and users", a.json, |tick| run(&cfg, tick), markdown)
}

/// Runs `experiment gloves`.
fn gloves(a: &ExperimentArgs) -> Result<()> {
    use crate::experiment::gloves::{markdown, run, scenarios, training_runs};
    let sc = scenarios(a.seed, a.quick);
    with_progress(training_runs(&sc) as u64, "training runs", a.json, |tick| run(&sc, tick), markdown)
}
