//! Training runs in a background thread: train on one split, recognise the
//! other, score, and report progress on the way. No UI here, so the runner can
//! be driven (and tested) without a window: [`TrainingRun::start`] returns a
//! handle, [`TrainingRun::poll`] drains what the thread reported, and
//! [`TrainingRun::cancel`] stops it through the engine's [`Control`].
//!
//! A run is one or more steps: one system, or a sweep over the number of
//! emitting states (thesis 5.2.2), trained and tested one after another in the
//! same thread. Nothing here touches the session: results are kept until the
//! user adopts one ([`adopt`]).

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, Sender, TryRecvError};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Instant;

use thiserror::Error;

use crate::data::{Demonstration, Hypothesis, ModelSetRecord, RecognitionResult, Session};
use crate::experiment::report;
use crate::model::score::{Counts, Evaluation};
use crate::model::train::{Control, Progress};
use crate::model::{Segment, Topology, TopologyConfig};
use crate::pipeline::adapt::{AdaptOptions, AdaptSummary};
use crate::pipeline::{self, TrainSpec, TrainedModels};

/// What to run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunRequest {
    /// The model set's name (a sweep appends `-s<states>` per step).
    pub name: String,
    /// The training configuration.
    pub spec: TrainSpec,
    /// Emitting states of the grasp, RLS and GARBAGE models, one step each;
    /// empty for a single run with `spec` as it is.
    pub sweep: Vec<usize>,
    /// The demonstrations to train on.
    pub train_ids: Vec<String>,
    /// The demonstrations to recognise and score.
    pub test_ids: Vec<String>,
}

/// An adaptation to run in the background ("Adapt to this user"): adapt a
/// model set of the session to one user from some of that user's
/// demonstrations, then recognise the user's test demonstrations with the
/// set before and after.
#[derive(Debug, Clone, PartialEq)]
pub struct AdaptRequest {
    /// The adapted set's name.
    pub name: String,
    /// The session's model set to adapt.
    pub base: String,
    /// The user.
    pub user: String,
    /// The demonstrations to adapt from (all the user's).
    pub adapt_ids: Vec<String>,
    /// The demonstrations to score before and after (the user's test split).
    pub test_ids: Vec<String>,
    /// Method, τ, supervision.
    pub options: AdaptOptions,
    /// An adaptation curve: one adaptation per count, each from the first
    /// that many of `adapt_ids`, named `<name>-<count>` (empty: one
    /// adaptation from all of them, named `name`).
    pub curve: Vec<usize>,
}

impl AdaptRequest {
    /// The adaptations the request runs: (the adapted set's name, how many of
    /// `adapt_ids` it adapts from).
    pub fn steps(&self) -> Vec<(String, usize)> {
        if self.curve.is_empty() {
            return vec![(self.name.clone(), self.adapt_ids.len())];
        }
        self.curve.iter().map(|&n| (format!("{}-{n}", self.name), n.min(self.adapt_ids.len()))).collect()
    }
}

/// What an adaptation run adds to its [`RunResult`].
#[derive(Debug, Clone, PartialEq)]
pub struct AdaptationOutcome {
    /// The set adapted from.
    pub base: String,
    /// The user.
    pub user: String,
    /// The test demonstrations scored with the set before adaptation.
    pub before: Evaluation,
    /// What the adaptation did (likelihoods, frames, rejected segments).
    pub summary: AdaptSummary,
}

/// A request that cannot run, found before the thread starts.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum RunError {
    /// Nothing to train on.
    #[error("no demonstrations to train on: the chosen split (and users) is empty")]
    NoTrainingData,
    /// Nothing to test on.
    #[error("no demonstrations to test on: the other split (for the chosen users) is empty")]
    NoTestData,
    /// An id the session does not have.
    #[error("the session has no demonstration {0:?}")]
    UnknownDemo(String),
    /// A count that must be at least one.
    #[error("{0} must be at least 1")]
    Zero(&'static str),
    /// No demonstration to adapt from.
    #[error("no demonstrations of the user to adapt from: choose at least one")]
    NoAdaptationData,
    /// A model set the session does not have.
    #[error("the session has no model set {0:?} to adapt")]
    UnknownModelSet(String),
    /// A demonstration of another user.
    #[error("demonstration {0} is not of the user being adapted to")]
    OtherUser(String),
    /// The operating system would not start a thread.
    #[error("could not start the training thread: {0}")]
    Spawn(String),
}

/// What the thread is doing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// Not started yet.
    Starting,
    /// Flat start or bootstrap, then embedded Baum-Welch.
    Training,
    /// Choosing the insertion penalty on the training split.
    TuningPenalty,
    /// Recognising and scoring the test split.
    Recognising,
    /// Adapting a model set to a user.
    Adapting,
}

impl Stage {
    /// In words, for the progress bar.
    pub fn describe(self) -> &'static str {
        match self {
            Stage::Starting => "starting",
            Stage::Training => "training",
            Stage::TuningPenalty => "choosing the insertion penalty on the training split",
            Stage::Recognising => "recognising the test split",
            Stage::Adapting => "adapting to the user",
        }
    }
}

/// How a run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum RunEnd {
    /// Every step finished.
    Finished,
    /// The user cancelled; the steps finished before are kept.
    Cancelled,
    /// An error stopped it (in words); the steps finished before are kept.
    Failed(String),
}

/// One trained and tested system.
#[derive(Debug, Clone, PartialEq)]
pub struct RunResult {
    /// The models with their spec (the insertion penalty chosen) and report.
    pub models: TrainedModels,
    /// Emitting states of the grasp models (the sweep's x axis).
    pub states: usize,
    /// The demonstrations it was trained on.
    pub train_ids: Vec<String>,
    /// The demonstrations recognised, in order.
    pub test_ids: Vec<String>,
    /// One hypothesis per test demonstration.
    pub hypotheses: Vec<Vec<Segment>>,
    /// The test split scored as the thesis did (grasps only).
    pub evaluation: Evaluation,
    /// The same counts per user.
    pub per_user: BTreeMap<String, Counts>,
    /// Seconds spent training (penalty tuning included).
    pub train_seconds: f64,
    /// Seconds for the whole step.
    pub seconds: f64,
    /// Set for an adaptation run: the set it adapted, the user, the score
    /// before; `models` is then the adapted set (`train_seconds` the
    /// adaptation's time).
    pub adaptation: Option<Box<AdaptationOutcome>>,
}

/// What the handle knows so far.
#[derive(Debug, Clone, PartialEq)]
pub struct RunStatus {
    /// Steps in the run (1, or the sweep's length).
    pub steps: usize,
    /// The step under way, from 0.
    pub step: usize,
    /// What it is doing.
    pub stage: Stage,
    /// The engine's last progress report in this step.
    pub progress: Option<Progress>,
    /// (pass, log-likelihood per frame) of the passes finished in this step.
    /// The engine reports a pass's total when the next one starts; it is
    /// divided by the step's training frames (exact unless a demonstration
    /// was skipped), and the finished step's report replaces these values.
    pub live_log_likelihood: Vec<[f64; 2]>,
    /// How it ended, once it has.
    pub end: Option<RunEnd>,
}

impl RunStatus {
    /// The whole run's completion, 0 to 1, for a progress bar.
    pub fn fraction(&self) -> f32 {
        if self.end.is_some() {
            return 1.0;
        }
        // Within a step, training takes most of the time on the thesis corpus.
        let within = match (self.stage, self.progress) {
            (Stage::Starting, _) | (Stage::Training, None) => 0.0,
            (Stage::Training, Some(p)) => {
                let pass = (p.iteration.saturating_sub(1) as f32 + p.done as f32 / p.total.max(1) as f32)
                    / p.iterations.max(1) as f32;
                0.8 * pass.min(1.0)
            }
            (Stage::TuningPenalty, _) => 0.8,
            (Stage::Recognising, _) => 0.9,
            (Stage::Adapting, _) => 0.5,
        };
        ((self.step as f32 + within) / self.steps.max(1) as f32).clamp(0.0, 1.0)
    }
}

enum Event {
    Stage(usize, Stage),
    Progress(usize, Progress),
    StepDone(Box<RunResult>),
    Ended(RunEnd),
}

/// A run in its thread.
pub struct TrainingRun {
    name: String,
    status: RunStatus,
    results: Vec<RunResult>,
    events: Receiver<Event>,
    cancel: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
    train_frames: usize,
}

impl TrainingRun {
    /// Checks the request and starts its thread. The session is shared, not
    /// copied: the caller clones it into the `Arc` once, so later edits in the
    /// app do not change what this run sees.
    pub fn start(session: Arc<Session>, request: RunRequest) -> Result<Self, RunError> {
        validate(&session, &request)?;
        let train_frames =
            request.train_ids.iter().filter_map(|id| session.demonstration(id)).map(|d| d.frame_count()).sum();
        let steps = request.sweep.len().max(1);
        let name = request.name.clone();
        Self::spawn(session, name, steps, train_frames, move |s, tx, flag| run_steps(s, &request, tx, flag))
    }

    /// Checks an adaptation request and starts its thread (one step per
    /// adaptation: adapt, then score the user's test demonstrations; the
    /// base set is scored once, before the first).
    pub fn start_adaptation(session: Arc<Session>, request: AdaptRequest) -> Result<Self, RunError> {
        validate_adaptation(&session, &request)?;
        let name = request.name.clone();
        let steps = request.steps().len();
        Self::spawn(session, name, steps, 0, move |s, tx, flag| run_adaptation(s, &request, tx, flag))
    }

    fn spawn(
        session: Arc<Session>,
        name: String,
        steps: usize,
        train_frames: usize,
        job: impl FnOnce(&Session, &Sender<Event>, &AtomicBool) -> anyhow::Result<bool> + Send + 'static,
    ) -> Result<Self, RunError> {
        let (tx, rx) = mpsc::channel();
        let cancel = Arc::new(AtomicBool::new(false));
        let flag = Arc::clone(&cancel);
        let thread = std::thread::Builder::new()
            .name(format!("training {name}"))
            .spawn(move || {
                let end = match job(&session, &tx, &flag) {
                    Ok(true) => RunEnd::Cancelled,
                    Ok(false) => RunEnd::Finished,
                    Err(e) => RunEnd::Failed(format!("{e:#}")),
                };
                let _ = tx.send(Event::Ended(end));
            })
            .map_err(|e| RunError::Spawn(e.to_string()))?;
        Ok(Self {
            name,
            status: RunStatus {
                steps,
                step: 0,
                stage: Stage::Starting,
                progress: None,
                live_log_likelihood: Vec::new(),
                end: None,
            },
            results: Vec::new(),
            events: rx,
            cancel,
            thread: Some(thread),
            train_frames,
        })
    }

    /// The run's name (its model set's, or the sweep's prefix).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Takes in everything the thread reported since the last call.
    pub fn poll(&mut self) -> &RunStatus {
        loop {
            match self.events.try_recv() {
                Ok(e) => self.take(e),
                Err(TryRecvError::Empty) => break,
                Err(TryRecvError::Disconnected) => {
                    if self.status.end.is_none() {
                        // The thread ended without saying how: it panicked.
                        let why = self.join_panic().unwrap_or_else(|| "it stopped without a result".into());
                        self.status.end = Some(RunEnd::Failed(format!("the training thread failed: {why}")));
                    }
                    break;
                }
            }
        }
        &self.status
    }

    /// Blocks until the run ends (for tests and scripts; the app polls).
    pub fn wait(&mut self) -> &RunStatus {
        while self.status.end.is_none() {
            match self.events.recv() {
                Ok(e) => self.take(e),
                Err(_) => {
                    self.poll();
                    break;
                }
            }
        }
        &self.status
    }

    /// The status as of the last poll.
    pub fn status(&self) -> &RunStatus {
        &self.status
    }

    /// Whether the run has ended (as of the last poll).
    pub fn is_done(&self) -> bool {
        self.status.end.is_some()
    }

    /// Asks the thread to stop; the engine checks between demonstrations, and
    /// the runner between stages.
    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::Relaxed);
    }

    /// The finished steps' results received so far, handed over once.
    pub fn take_results(&mut self) -> Vec<RunResult> {
        std::mem::take(&mut self.results)
    }

    fn take(&mut self, e: Event) {
        match e {
            Event::Stage(step, stage) => {
                if step != self.status.step {
                    self.status.live_log_likelihood.clear();
                    self.status.progress = None;
                }
                self.status.step = step;
                self.status.stage = stage;
            }
            Event::Progress(step, p) => {
                self.status.step = step;
                self.status.progress = Some(p);
                let live = &mut self.status.live_log_likelihood;
                // A pass's total arrives with every report of the next pass: keep it once.
                if let Some(ll) = p.last_log_likelihood {
                    let per_frame = ll / self.train_frames.max(1) as f64;
                    if live.last().is_none_or(|last| last[1] != per_frame) {
                        live.push([(live.len() + 1) as f64, per_frame]);
                    }
                }
            }
            Event::StepDone(r) => {
                self.status.live_log_likelihood =
                    r.models.report.iterations.iter().map(|it| [it.iteration as f64, it.avg_per_frame()]).collect();
                self.results.push(*r);
            }
            Event::Ended(end) => {
                self.status.end = Some(end);
                if let Some(t) = self.thread.take() {
                    let _ = t.join();
                }
            }
        }
    }

    fn join_panic(&mut self) -> Option<String> {
        let payload = self.thread.take()?.join().err()?;
        Some(
            payload
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| payload.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "a panic".into()),
        )
    }
}

impl Drop for TrainingRun {
    /// A run dropped unfinished (the app closing) is told to stop; its thread
    /// ends at the next check and nobody waits for it.
    fn drop(&mut self) {
        self.cancel();
    }
}

fn validate(session: &Session, r: &RunRequest) -> Result<(), RunError> {
    if r.train_ids.is_empty() {
        return Err(RunError::NoTrainingData);
    }
    if r.test_ids.is_empty() {
        return Err(RunError::NoTestData);
    }
    if let Some(id) = r.train_ids.iter().chain(&r.test_ids).find(|id| session.demonstration(id).is_none()) {
        return Err(RunError::UnknownDemo(id.clone()));
    }
    let t = &r.spec.topologies;
    let groups = [&t.grasp, &t.release, &t.garbage, &t.silence];
    if groups.iter().any(|g| g.emitting_states() == 0) || r.sweep.contains(&0) {
        return Err(RunError::Zero("every model's number of emitting states"));
    }
    if r.spec.iterations == 0 {
        return Err(RunError::Zero("the number of training iterations"));
    }
    if r.spec.mixtures == 0 {
        return Err(RunError::Zero("the number of mixture components"));
    }
    Ok(())
}

/// The same kind of topology with `n` emitting states (a given matrix stays).
pub fn with_emitting_states(t: &Topology, n: usize) -> Topology {
    match t {
        Topology::LeftToRight { skip, .. } => Topology::LeftToRight { states: n, skip: *skip },
        Topology::Ergodic { .. } => Topology::Ergodic { states: n },
        Topology::Matrix(m) => Topology::Matrix(m.clone()),
    }
}

/// The steps of a request: (model set name, spec). A sweep changes the grasp,
/// RLS and GARBAGE models' states, as the thesis did (5.2.2); SIL keeps its own.
pub fn steps(r: &RunRequest) -> Vec<(String, TrainSpec)> {
    if r.sweep.is_empty() {
        return vec![(r.name.clone(), r.spec.clone())];
    }
    r.sweep
        .iter()
        .map(|&n| {
            let mut spec = r.spec.clone();
            // The sweep fixes the states: no shape search over them.
            spec.shapes = None;
            let t = &r.spec.topologies;
            spec.topologies = TopologyConfig {
                grasp: with_emitting_states(&t.grasp, n),
                release: with_emitting_states(&t.release, n),
                garbage: with_emitting_states(&t.garbage, n),
                ..t.clone()
            };
            (format!("{}-s{n}", r.name), spec)
        })
        .collect()
}

/// Runs every step; `Ok(true)` when cancelled.
fn run_steps(session: &Session, r: &RunRequest, tx: &Sender<Event>, cancel: &AtomicBool) -> anyhow::Result<bool> {
    let train = pipeline::demos(session, &r.train_ids)?;
    let test = pipeline::demos(session, &r.test_ids)?;
    let cancelled = || cancel.load(Ordering::Relaxed);
    for (k, (name, spec)) in steps(r).into_iter().enumerate() {
        if cancelled() {
            return Ok(true);
        }
        let start = Instant::now();
        let _ = tx.send(Event::Stage(k, Stage::Training));
        let progress = |p: Progress| {
            let _ = tx.send(Event::Progress(k, p));
        };
        let control = Control { progress: Some(&progress), cancel: Some(cancel) };
        // The penalty is tuned here rather than inside `pipeline::train`, so
        // the progress bar can say so and a cancel is seen before it starts.
        let untuned = TrainSpec { tune_penalty: false, ..spec.clone() };
        let (mut tm, was_cancelled) = pipeline::train(session, &train, &untuned, &name, &control)?;
        if was_cancelled || cancelled() {
            return Ok(true);
        }
        tm.spec.tune_penalty = spec.tune_penalty;
        if spec.tune_penalty {
            let _ = tx.send(Event::Stage(k, Stage::TuningPenalty));
            let (p, acc) = pipeline::tune_insertion_penalty(session, &tm, &train)?;
            tm.spec.decode.insertion_penalty = p;
            tm.report
                .notes
                .push(format!("insertion penalty {p} chosen on the training split (grasp accuracy {acc:.1}% there)"));
            if cancelled() {
                return Ok(true);
            }
        }
        let train_seconds = start.elapsed().as_secs_f64();
        let _ = tx.send(Event::Stage(k, Stage::Recognising));
        let Scored { hypotheses, evaluation, per_user } = scored(session, &tm, &test)?;
        let states = spec.topologies.grasp.emitting_states();
        let result = RunResult {
            models: tm,
            states,
            train_ids: r.train_ids.clone(),
            test_ids: r.test_ids.clone(),
            hypotheses,
            evaluation,
            per_user,
            train_seconds,
            seconds: start.elapsed().as_secs_f64(),
            adaptation: None,
        };
        let _ = tx.send(Event::StepDone(Box::new(result)));
    }
    Ok(false)
}

/// A model set's hypotheses of the test demonstrations and their scores.
struct Scored {
    hypotheses: Vec<Vec<Segment>>,
    evaluation: Evaluation,
    per_user: BTreeMap<String, Counts>,
}

/// Recognises `test` with `tm` and scores it, overall and per user (what
/// every step of a training or adaptation run reports).
fn scored(session: &Session, tm: &TrainedModels, test: &[&Demonstration]) -> anyhow::Result<Scored> {
    let hypotheses: Vec<Vec<Segment>> =
        pipeline::recognize(session, tm, test)?.into_iter().map(|d| d.segments).collect();
    let evaluation = pipeline::score(session, test, &hypotheses);
    let per_user = report::per_user_counts(&evaluation, test);
    Ok(Scored { hypotheses, evaluation, per_user })
}

fn validate_adaptation(session: &Session, r: &AdaptRequest) -> Result<(), RunError> {
    if !session.model_sets.iter().any(|m| m.name == r.base) {
        return Err(RunError::UnknownModelSet(r.base.clone()));
    }
    if r.adapt_ids.is_empty() || r.curve.contains(&0) {
        return Err(RunError::NoAdaptationData);
    }
    if r.test_ids.is_empty() {
        return Err(RunError::NoTestData);
    }
    for id in r.adapt_ids.iter().chain(&r.test_ids) {
        match session.demonstration(id) {
            None => return Err(RunError::UnknownDemo(id.clone())),
            Some(d) if d.user != r.user => return Err(RunError::OtherUser(id.clone())),
            Some(_) => {}
        }
    }
    Ok(())
}

/// Scores the user's test demonstrations with the base set, then for each
/// step adapts it and scores them again; `Ok(true)` when cancelled.
fn run_adaptation(
    session: &Session,
    r: &AdaptRequest,
    tx: &Sender<Event>,
    cancel: &AtomicBool,
) -> anyhow::Result<bool> {
    let base = TrainedModels::from_session(session, &r.base)?;
    let all = pipeline::demos(session, &r.adapt_ids)?;
    let test = pipeline::demos(session, &r.test_ids)?;
    let _ = tx.send(Event::Stage(0, Stage::Recognising));
    let before = pipeline::adapt::evaluate_on(session, &base, &test)?;
    for (step, (name, n)) in r.steps().into_iter().enumerate() {
        let start = Instant::now();
        if cancel.load(Ordering::Relaxed) {
            return Ok(true);
        }
        let _ = tx.send(Event::Stage(step, Stage::Adapting));
        let t = Instant::now();
        let adapted = pipeline::adapt::adapt_to_user(session, &base, &r.user, &all[..n], &r.options, &name)?;
        let train_seconds = t.elapsed().as_secs_f64();
        if cancel.load(Ordering::Relaxed) {
            return Ok(true);
        }
        let _ = tx.send(Event::Stage(step, Stage::Recognising));
        let Scored { hypotheses, evaluation, per_user } = scored(session, &adapted.models, &test)?;
        let states = adapted.models.spec.topologies.grasp.emitting_states();
        let result = RunResult {
            models: adapted.models,
            states,
            train_ids: r.adapt_ids[..n].to_vec(),
            test_ids: r.test_ids.clone(),
            hypotheses,
            evaluation,
            per_user,
            train_seconds,
            seconds: start.elapsed().as_secs_f64(),
            adaptation: Some(Box::new(AdaptationOutcome {
                base: r.base.clone(),
                user: r.user.clone(),
                before: before.clone(),
                summary: adapted.summary,
            })),
        };
        let _ = tx.send(Event::StepDone(Box::new(result)));
    }
    Ok(false)
}

/// Puts a run's models (`record`, its model set as kept, see
/// [`super::training_jobs::kept_record`]) and its test-split hypotheses into
/// the session (in memory; saving is the app's business): the model set
/// replaces one of the same name, and each test demonstration's hypothesis
/// and stored result become this run's. The one place a run changes the
/// demonstrations' hypotheses.
pub fn adopt(session: &mut Session, run: &RunResult, record: ModelSetRecord) -> anyhow::Result<()> {
    let name = run.models.name.clone();
    session.model_sets.retain(|m| m.name != name);
    session.model_sets.push(record);
    session.results.retain(|r| !(r.model_set == name && run.test_ids.contains(&r.demo)));
    for (id, segments) in run.test_ids.iter().zip(&run.hypotheses) {
        session.results.push(RecognitionResult {
            model_set: name.clone(),
            demo: id.clone(),
            segments: segments.clone(),
        });
        if let Some(d) = session.demonstrations.iter_mut().find(|d| &d.id == id) {
            d.hypothesis = Some(Hypothesis { model_set: name.clone(), segments: segments.clone() });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pipeline::TrainSpec;

    fn sample() -> Arc<Session> {
        Arc::new(Session::load(&crate::app::default_session_dir()).expect("the bundled sample loads"))
    }

    fn small(session: &Session, iterations: usize) -> RunRequest {
        let mut spec = TrainSpec::thesis();
        spec.topologies = TopologyConfig::with_states(3);
        spec.iterations = iterations;
        spec.tune_penalty = false;
        RunRequest {
            name: "t".into(),
            spec,
            sweep: Vec::new(),
            train_ids: session.split.train.clone(),
            test_ids: session.split.test.clone(),
        }
    }

    #[test]
    fn a_small_run_trains_recognises_and_scores_the_test_split() {
        let s = sample();
        let mut run = TrainingRun::start(Arc::clone(&s), small(&s, 3)).expect("starts");
        assert_eq!(run.wait().end, Some(RunEnd::Finished));
        let results = run.take_results();
        assert_eq!(results.len(), 1);
        let r = &results[0];
        assert_eq!(r.test_ids, s.split.test);
        assert_eq!(r.hypotheses.len(), s.split.test.len());
        // Every test demonstration has three grasps (the thesis's task).
        assert_eq!(r.evaluation.counts.n, 3 * s.split.test.len());
        let per_user_n: usize = r.per_user.values().map(|c| c.n).sum();
        assert_eq!(per_user_n, r.evaluation.counts.n);
        assert_eq!(r.per_user.len(), 4);
        // Baum-Welch never lowers the likelihood of the training data.
        let ll: Vec<f64> = r.models.report.iterations.iter().map(|i| i.log_likelihood).collect();
        assert_eq!(ll.len(), 3);
        assert!(ll.windows(2).all(|w| w[1] >= w[0] - 1e-6 * w[0].abs()), "{ll:?}");
        assert_eq!(run.status().live_log_likelihood.len(), 3, "the finished step's curve is the report's");
    }

    #[test]
    fn a_sweep_runs_one_step_per_state_count() {
        let s = sample();
        let mut req = small(&s, 2);
        req.sweep = vec![2, 4];
        let mut run = TrainingRun::start(Arc::clone(&s), req).expect("starts");
        assert_eq!(run.wait().end, Some(RunEnd::Finished));
        let results = run.take_results();
        let got: Vec<(usize, &str)> = results.iter().map(|r| (r.states, r.models.name.as_str())).collect();
        assert_eq!(got, vec![(2, "t-s2"), (4, "t-s4")]);
        for r in &results {
            assert_eq!(r.models.models.models[0].num_emitting(), r.states);
            // SIL keeps its own size.
            let sil = r.models.models.models.iter().find(|m| m.name == "SIL").expect("SIL");
            assert_eq!(sil.num_emitting(), 3);
        }
    }

    #[test]
    fn a_cancelled_run_ends_cancelled_without_results() {
        let s = sample();
        let mut run = TrainingRun::start(Arc::clone(&s), small(&s, 500)).expect("starts");
        run.cancel();
        assert_eq!(run.wait().end, Some(RunEnd::Cancelled));
        assert!(run.take_results().is_empty());
    }

    #[test]
    fn bad_requests_are_refused_before_a_thread_starts() {
        let s = sample();
        let mut r = small(&s, 2);
        r.train_ids.clear();
        assert_eq!(TrainingRun::start(Arc::clone(&s), r).err(), Some(RunError::NoTrainingData));
        let mut r = small(&s, 2);
        r.test_ids.push("nope".into());
        assert_eq!(TrainingRun::start(Arc::clone(&s), r).err(), Some(RunError::UnknownDemo("nope".into())));
        let mut r = small(&s, 2);
        r.sweep = vec![3, 0];
        assert!(matches!(TrainingRun::start(Arc::clone(&s), r), Err(RunError::Zero(_))));
    }

    #[test]
    fn an_engine_error_ends_the_run_as_failed() {
        let s = sample();
        // 400 emitting states cannot fit in a few-second grasp: no example aligns.
        let mut r = small(&s, 2);
        r.spec.topologies = TopologyConfig::with_states(400);
        let mut run = TrainingRun::start(Arc::clone(&s), r).expect("starts");
        match run.wait().end.clone() {
            Some(RunEnd::Failed(why)) => assert!(why.contains("emitting states"), "{why}"),
            other => panic!("expected a failure, got {other:?}"),
        }
    }

    /// A request adapting the sample's first model set to its first user's
    /// training demonstrations, scored on that user's test split.
    fn first_users_request(s: &Session, name: &str, curve: Vec<usize>) -> AdaptRequest {
        let base = s.model_sets.first().expect("the sample has a model set").name.clone();
        let user = s.demonstrations[0].user.clone();
        let of = |ids: &[String]| -> Vec<String> {
            ids.iter().filter(|id| s.demonstration(id).is_some_and(|d| d.user == user)).cloned().collect()
        };
        let (adapt_ids, test_ids) = (of(&s.split.train), of(&s.split.test));
        AdaptRequest { name: name.into(), base, user, adapt_ids, test_ids, options: AdaptOptions::default(), curve }
    }

    #[test]
    fn an_adaptation_run_scores_the_user_before_and_after() {
        let s = sample();
        let req = first_users_request(&s, "a", Vec::new());
        let (base, user) = (req.base.clone(), req.user.clone());
        let mut run = TrainingRun::start_adaptation(Arc::clone(&s), req.clone()).expect("starts");
        assert_eq!(run.wait().end, Some(RunEnd::Finished));
        let r = run.take_results().pop().expect("one result");
        let a = r.adaptation.as_ref().expect("an adaptation outcome");
        assert_eq!((a.base.as_str(), a.user.as_str()), (base.as_str(), user.as_str()));
        assert_eq!(a.before.counts.n, r.evaluation.counts.n);
        assert!(a.summary.log_likelihood_per_frame_after > a.summary.log_likelihood_per_frame_before);
        assert_eq!(r.models.spec.adapted.as_ref().map(|x| x.user.as_str()), Some(user.as_str()));
        assert_eq!(r.per_user.keys().collect::<Vec<_>>(), vec![&user]);
        // Refused before a thread starts: another user's demonstration, none, an unknown set.
        let other = s.demonstrations.iter().find(|d| d.user != user).expect("another user").id.clone();
        let bad = AdaptRequest { adapt_ids: vec![other.clone()], ..req.clone() };
        assert_eq!(TrainingRun::start_adaptation(Arc::clone(&s), bad).err(), Some(RunError::OtherUser(other)));
        let none = AdaptRequest { adapt_ids: Vec::new(), ..req.clone() };
        assert_eq!(TrainingRun::start_adaptation(Arc::clone(&s), none).err(), Some(RunError::NoAdaptationData));
        let unknown = AdaptRequest { base: "nope".into(), ..req.clone() };
        assert_eq!(
            TrainingRun::start_adaptation(Arc::clone(&s), unknown).err(),
            Some(RunError::UnknownModelSet("nope".into()))
        );
        let zero = AdaptRequest { curve: vec![0, 1], ..req };
        assert_eq!(TrainingRun::start_adaptation(Arc::clone(&s), zero).err(), Some(RunError::NoAdaptationData));
    }

    /// A curve adapts once per count, from the first that many
    /// demonstrations, each scored against the same unadapted score.
    #[test]
    fn an_adaptation_curve_adapts_once_per_count() {
        let s = sample();
        let req = first_users_request(&s, "c", vec![1, 2]);
        let adapt_ids = req.adapt_ids.clone();
        assert!(adapt_ids.len() >= 2, "{adapt_ids:?}");
        let mut run = TrainingRun::start_adaptation(Arc::clone(&s), req).expect("starts");
        assert_eq!(run.wait().end, Some(RunEnd::Finished));
        let results = run.take_results();
        assert_eq!(results.len(), 2);
        for (r, n) in results.iter().zip([1, 2]) {
            assert_eq!(r.models.name, format!("c-{n}"));
            assert_eq!(r.train_ids, adapt_ids[..n].to_vec());
            let a = r.adaptation.as_ref().expect("an adaptation");
            assert_eq!(a.summary.demos.len(), n);
            assert_eq!(a.before, results[0].adaptation.as_ref().expect("first").before);
        }
    }

    #[test]
    fn adopting_a_run_stores_its_models_and_test_hypotheses() {
        let s = sample();
        let mut run = TrainingRun::start(Arc::clone(&s), small(&s, 2)).expect("starts");
        run.wait();
        let r = run.take_results().pop().expect("one result");
        let mut session = (*s).clone();
        adopt(&mut session, &r, r.models.to_record().expect("record")).expect("adopts");
        assert!(session.model_sets.iter().any(|m| m.name == "t"));
        assert_eq!(session.model_sets.len(), s.model_sets.len() + 1);
        for (id, h) in r.test_ids.iter().zip(&r.hypotheses) {
            let d = session.demonstration(id).expect("demo");
            assert_eq!(d.hypothesis.as_ref().map(|x| (x.model_set.as_str(), &x.segments)), Some(("t", h)));
        }
        // Adopting again replaces rather than duplicates.
        adopt(&mut session, &r, r.models.to_record().expect("record")).expect("adopts again");
        assert_eq!(session.model_sets.iter().filter(|m| m.name == "t").count(), 1);
        assert_eq!(session.results.iter().filter(|x| x.model_set == "t").count(), r.test_ids.len());
    }
}
