//! `grasplab adapt`: adapts a trained model set to one user from that user's
//! demonstrations and stores the result in the session (see
//! [`crate::pipeline::adapt`]).

use crate::data::Session;
use crate::model::adapt::Method;
use crate::pipeline::adapt::{self, AdaptOptions, MllrShape, Supervision};
use crate::pipeline::TrainedModels;
use anyhow::{bail, Result};
use std::path::PathBuf;
use std::time::Instant;

/// The adaptation methods on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum MethodChoice {
    /// MAP of the means (HERest -u pm); suits 1-3 demonstrations.
    Map,
    /// MLLR mean transforms with a regression-class tree (HERest -u a); needs
    /// about 1000 frames of occupancy per transform (a demonstration or more).
    Mllr,
    /// MLLR, then MAP with the MLLR-adapted models as the prior (MAP only
    /// when the data are too few for MLLR).
    Both,
}

/// The MLLR transform shapes on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ShapeChoice {
    /// One block per feature block (angles, deltas, pads, their maximum).
    PerBlock,
    /// A full matrix.
    Full,
    /// A gain and an offset per feature, one global transform.
    Diagonal,
    /// An offset per joint angle, one global transform.
    Bias,
}

impl From<ShapeChoice> for MllrShape {
    fn from(c: ShapeChoice) -> Self {
        match c {
            ShapeChoice::PerBlock => MllrShape::PerBlock,
            ShapeChoice::Full => MllrShape::Full,
            ShapeChoice::Diagonal => MllrShape::Diagonal,
            ShapeChoice::Bias => MllrShape::Bias,
        }
    }
}

impl From<MethodChoice> for Method {
    fn from(c: MethodChoice) -> Self {
        match c {
            MethodChoice::Map => Method::Map,
            MethodChoice::Mllr => Method::Mllr,
            MethodChoice::Both => Method::Both,
        }
    }
}

/// `grasplab adapt`.
#[derive(Debug, Clone, clap::Args)]
pub struct AdaptArgs {
    /// The session folder.
    #[arg(long)]
    pub session: PathBuf,
    /// The trained model set to adapt.
    #[arg(long, default_value = "models")]
    pub models: String,
    /// The user to adapt to.
    #[arg(long)]
    pub user: String,
    /// Adapt from the user's first N training demonstrations (default: all of
    /// the user's training split).
    #[arg(long, value_name = "N", conflicts_with = "demo")]
    pub demos: Option<usize>,
    /// Adapt from these demonstrations (repeat the flag); all must be the user's.
    #[arg(long, value_name = "ID")]
    pub demo: Vec<String>,
    /// The adaptation method (default: supervised, both with `--mllr bias`:
    /// one offset of the joint angles shared by every model, then MAP;
    /// unsupervised, mllr with `--mllr bias`, which does not let recognition
    /// errors teach single models the wrong thing).
    #[arg(long, value_enum)]
    pub method: Option<MethodChoice>,
    /// MAP's prior weight tau in frames (HTK's default 20): larger keeps the
    /// models nearer the trained set.
    #[arg(long, default_value_t = 20.0)]
    pub tau: f64,
    /// Use the recognition results instead of the transcriptions, one
    /// demonstration after another, each recognised with the set adapted so far.
    #[arg(long)]
    pub unsupervised: bool,
    /// Unsupervised: keep a recognised segment only when its model explains it
    /// by at least this many nats per frame more than any other model.
    #[arg(long, value_name = "X", requires = "unsupervised", allow_hyphen_values = true)]
    pub confidence: Option<f64>,
    /// The shape of MLLR's transform: bias (an offset per joint angle shared
    /// by every model; the default), per-block (one matrix block per feature
    /// block, a regression tree), full, or diagonal (a gain and an offset per
    /// feature, global).
    #[arg(long, value_enum, value_name = "SHAPE")]
    pub mllr: Option<ShapeChoice>,
    /// The same as `--mllr full` (kept for older scripts).
    #[arg(long, hide = true, conflicts_with = "mllr")]
    pub mllr_full: bool,
    /// The name of the adapted model set (stored in the session).
    #[arg(long)]
    pub name: String,
    /// Replace a model set of the same name (otherwise refused).
    #[arg(long)]
    pub replace: bool,
}

/// Runs `adapt`. Nothing is saved unless the adaptation succeeds.
pub fn run(a: &AdaptArgs) -> Result<()> {
    super::checks::model_set_name(&a.name)?;
    if a.name == a.models {
        bail!("--name {:?} is the model set being adapted: give the adapted set another name", a.name);
    }
    super::checks::non_negative("--tau", a.tau)?;
    if let Some(c) = a.confidence {
        super::checks::finite("--confidence", c)?;
    }
    if a.demos == Some(0) {
        bail!("--demos 0: adapting needs at least one demonstration");
    }
    let mut session = Session::load(&a.session)?;
    if !a.replace && session.model_sets.iter().any(|m| m.name == a.name) {
        bail!("the session already has a model set {:?}; choose another --name or add --replace", a.name);
    }
    let base = TrainedModels::from_session(&session, &a.models)?;
    adapt::check_user(&session, &a.user)?;
    let demos = if a.demo.is_empty() {
        let all = adapt::first_training_demos(&session, &a.user, usize::MAX);
        if all.is_empty() {
            bail!(
                "user {} has no demonstrations in the training split to adapt from; name some with --demo ID",
                a.user
            );
        }
        let n = a.demos.unwrap_or(all.len());
        if n > all.len() {
            eprintln!("note: user {} has {} training demonstrations, not {n}: using them all", a.user, all.len());
        }
        all.into_iter().take(n).collect()
    } else {
        adapt::user_demos(&session, &a.user, &a.demo)?
    };
    let supervision = if a.unsupervised {
        Supervision::Unsupervised { confidence: a.confidence.unwrap_or(adapt::DEFAULT_CONFIDENCE) }
    } else {
        Supervision::Supervised
    };
    let defaults = AdaptOptions::for_supervision(supervision);
    let opts = AdaptOptions {
        method: a.method.map_or(defaults.method, Method::from),
        tau: a.tau,
        mllr: match (a.mllr, a.mllr_full) {
            (Some(s), _) => s.into(),
            (None, true) => MllrShape::Full,
            (None, false) => defaults.mllr,
        },
        ..defaults
    };
    let classes = session.inventory.classes.len() as u64 + 3;
    crate::data::store::preflight::check_writable(
        &a.session,
        crate::data::store::preflight::model_set_bytes(classes, 9, base.models.dim() as u64, 2),
    )?;
    let frames: usize = demos.iter().map(|d| d.frame_count()).sum();
    eprintln!(
        "adapting {:?} to {} by {} ({}) from {} demonstrations ({frames} frames)",
        a.models,
        a.user,
        adapt::method_label(opts.method, opts.mllr),
        if a.unsupervised { "unsupervised" } else { "supervised" },
        demos.len()
    );
    if base.spec.user_norm.as_ref().is_some_and(|n| n.is_fitted()) {
        eprintln!("note: {}", adapt::normalised_base_note(&a.models));
    }
    let start = Instant::now();
    let result = adapt::adapt_to_user(&session, &base, &a.user, &demos, &opts, &a.name)?;
    let secs = start.elapsed().as_secs_f64();
    print!("{}", summary_text(&result.summary));
    println!("adapted in {secs:.2} s");
    session.model_sets.retain(|m| m.name != a.name);
    session.model_sets.push(result.models.to_record()?);
    session.save(&a.session)?;
    println!("saved model set {:?} (adapted from {:?} for {}) in {}", a.name, a.models, a.user, a.session.display());
    Ok(())
}

/// The lines `adapt` prints about an adaptation.
pub fn summary_text(s: &adapt::AdaptSummary) -> String {
    let mut out = String::new();
    out.push_str(&format!("demonstrations: {}\n", s.demos.join(", ")));
    for st in &s.steps {
        out.push_str(&format!(
            "  {}: {} segments recognised, {} rejected by confidence, {} frames kept\n",
            st.demo, st.segments, st.rejected, st.frames_kept
        ));
    }
    for n in &s.notes {
        out.push_str(&format!("note: {n}\n"));
    }
    out.push_str(&format!(
        "method: {}{}\n",
        adapt::method_label(s.method, s.mllr),
        if s.method != s.requested {
            format!(" (asked: {})", adapt::method_label(s.requested, s.mllr))
        } else {
            String::new()
        }
    ));
    out.push_str(&format!(
        "log-likelihood per frame on the adaptation data: before {:.4}, after {:.4} ({:+.4}){}\n",
        s.log_likelihood_per_frame_before,
        s.log_likelihood_per_frame_after,
        s.log_likelihood_per_frame_after - s.log_likelihood_per_frame_before,
        // Unsupervised, the figures cover every frame aligned with the
        // hypotheses, while the adaptation fits the confident frames only.
        if s.steps.is_empty() { "" } else { " (every frame, with the hypotheses' labels)" }
    ));
    out.push_str(&format!(
        "frames used: {} of {}; Gaussians changed: {} of {}",
        s.frames_used, s.frames, s.engine.gaussians_changed, s.engine.gaussians
    ));
    if !s.steps.is_empty() {
        out.push_str(&format!("; segments rejected by confidence: {} of {}", s.segments_rejected, s.segments));
    }
    out.push('\n');
    out
}

/// `grasplab bench adapt`.
#[derive(Debug, Clone, clap::Args)]
pub struct BenchAdaptArgs {
    /// Seed of the simulated thesis corpus.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Adaptation demonstrations.
    #[arg(long, default_value_t = 5)]
    pub demos: usize,
    /// Repetitions; the median is reported.
    #[arg(long, default_value_t = 5)]
    pub repeat: usize,
}

/// Runs `bench adapt`: trains the thesis system on users 1-3 of the
/// simulated thesis corpus, then times adapting it to User4 from the first
/// demonstrations of User4's training split.
pub fn bench(a: &BenchAdaptArgs) -> Result<()> {
    use crate::model::train::Control;
    use crate::pipeline::TrainSpec;
    if a.demos == 0 || a.repeat == 0 {
        bail!("--demos and --repeat must be at least 1");
    }
    let session = crate::sim::simulate_session(&crate::sim::CorpusConfig::thesis(a.seed), "bench")?;
    let train: Vec<_> =
        session.split.train.iter().filter_map(|id| session.demonstration(id)).filter(|d| d.user != "User4").collect();
    let t = Instant::now();
    let (base, _) = crate::pipeline::train(&session, &train, &TrainSpec::thesis(), "base", &Control::default())?;
    eprintln!("trained the base set on {} demonstrations in {:.1} s", train.len(), t.elapsed().as_secs_f64());
    let demos = adapt::first_training_demos(&session, "User4", a.demos);
    let frames: usize = demos.iter().map(|d| d.frame_count()).sum();
    println!(
        "adapting to User4 from {} demonstrations ({frames} frames), median of {} runs on {} threads:",
        demos.len(),
        a.repeat,
        rayon::current_num_threads()
    );
    let shapes = [
        (Method::Map, MllrShape::PerBlock),
        (Method::Mllr, MllrShape::PerBlock),
        (Method::Mllr, MllrShape::Bias),
        (Method::Both, MllrShape::PerBlock),
        (Method::Both, MllrShape::Bias),
    ];
    for (method, mllr) in shapes {
        for unsupervised in [false, true] {
            let opts = AdaptOptions {
                method,
                tau: 20.0,
                supervision: if unsupervised {
                    Supervision::Unsupervised { confidence: adapt::DEFAULT_CONFIDENCE }
                } else {
                    Supervision::Supervised
                },
                mllr,
            };
            let mut times = Vec::with_capacity(a.repeat);
            for _ in 0..a.repeat {
                let t = Instant::now();
                adapt::adapt_to_user(&session, &base, "User4", &demos, &opts, "adapted")?;
                times.push(t.elapsed().as_secs_f64());
            }
            times.sort_by(f64::total_cmp);
            println!(
                "  {:<16} {:<12} {:.3} s",
                adapt::method_label(method, mllr),
                if unsupervised { "unsupervised" } else { "supervised" },
                times[times.len() / 2]
            );
        }
    }
    Ok(())
}
