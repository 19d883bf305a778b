//! The training runs of the app (issue 4 item 8): the one under way in the
//! background ([`TrainingRun`]) and the finished ones kept side by side, and
//! the training commands: start a run on a snapshot of the open session,
//! cancel it, adopt a finished run's models as one undoable change.
//!
//! A finished run is kept with the session it was trained on (issue 12 item
//! 10): its model set goes into the session's model sets, its test-split
//! hypotheses into the results, one undoable change ("keep run-3") through
//! the document like every edit, so saving, the recovery file, undo and the
//! merge of other processes' changes treat it as they treat model sets. Its
//! model set's report carries what the window shows besides ([`KeptRun`],
//! under [`KEPT_RUN_KEY`]); the demonstrations' hypotheses stay the adopted
//! ones until the run is adopted. Opening the session lists its kept runs
//! again ([`TrainingJobs::sync`]), scored against the reference as it is then.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::commands::TrainingCommand;
use super::document::Document;
use super::edit;
use super::history::{self, Change};
use super::training_run::{self, AdaptRequest, RunEnd, RunRequest, RunResult, TrainingRun};
use super::view::View;
use crate::data::{ModelSetRecord, RecognitionResult, Session};
use crate::model::score::Evaluation;
use crate::pipeline::adapt::AdaptSummary;
use crate::pipeline::TrainedModels;

/// The key of a kept run's facts in its model set's report.
pub const KEPT_RUN_KEY: &str = "app_run";

/// What a kept run's model set records besides its models (in its report,
/// under [`KEPT_RUN_KEY`]): the rest of the [`RunResult`] but the scores,
/// which are made again from the results and the reference.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct KeptRun {
    /// Emitting states of the grasp models.
    pub states: usize,
    /// The demonstrations it was trained on.
    pub train_ids: Vec<String>,
    /// The demonstrations recognised, in order.
    pub test_ids: Vec<String>,
    /// Seconds spent training.
    pub train_seconds: f64,
    /// Seconds for the whole step.
    pub seconds: f64,
    /// The sweep it belongs to, if any.
    pub sweep: Option<String>,
    /// For an adaptation run: the set adapted, the user, the score before, what it did.
    pub adaptation: Option<KeptAdaptation>,
}

/// An adaptation run's facts.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct KeptAdaptation {
    /// The set adapted from.
    pub base: String,
    /// The user.
    pub user: String,
    /// The test demonstrations scored with the set before adaptation.
    pub before: Evaluation,
    /// What the adaptation did.
    pub summary: AdaptSummary,
}

/// The model set record of a run, with its [`KeptRun`] facts in the report.
pub fn kept_record(run: &RunResult, sweep: Option<&str>) -> anyhow::Result<ModelSetRecord> {
    let mut record = run.models.to_record()?;
    let kept = KeptRun {
        states: run.states,
        train_ids: run.train_ids.clone(),
        test_ids: run.test_ids.clone(),
        train_seconds: run.train_seconds,
        seconds: run.seconds,
        sweep: sweep.map(str::to_string),
        adaptation: run.adaptation.as_ref().map(|a| KeptAdaptation {
            base: a.base.clone(),
            user: a.user.clone(),
            before: a.before.clone(),
            summary: a.summary.clone(),
        }),
    };
    if let serde_json::Value::Object(map) = &mut record.report {
        map.insert(KEPT_RUN_KEY.to_string(), serde_json::to_value(&kept)?);
    }
    Ok(record)
}

/// The kept-run facts of a model set, when it is a kept run.
pub fn kept_facts(record: &ModelSetRecord) -> Option<KeptRun> {
    serde_json::from_value(record.report.get(KEPT_RUN_KEY)?.clone()).ok()
}

/// A kept run read back from its session: its models, its hypotheses from
/// the results, scored against the session's reference as it is now.
pub fn read_kept(session: &Session, record: &ModelSetRecord) -> anyhow::Result<FinishedRun> {
    let kept = kept_facts(record).ok_or_else(|| anyhow::anyhow!("model set {:?} is not a kept run", record.name))?;
    let models = TrainedModels::from_record(record)?;
    let mut test = Vec::new();
    let mut hypotheses = Vec::new();
    for id in &kept.test_ids {
        let demo = session
            .demonstration(id)
            .ok_or_else(|| anyhow::anyhow!("run {:?}: the session has no demonstration {id:?}", record.name))?;
        let result = session
            .results
            .iter()
            .find(|r| r.model_set == record.name && &r.demo == id)
            .ok_or_else(|| anyhow::anyhow!("run {:?}: no result for {id:?}", record.name))?;
        test.push(demo);
        hypotheses.push(result.segments.clone());
    }
    let evaluation = crate::pipeline::score(session, &test, &hypotheses);
    let per_user = crate::experiment::report::per_user_counts(&evaluation, &test);
    let adaptation = kept.adaptation.map(|a| {
        Box::new(training_run::AdaptationOutcome { base: a.base, user: a.user, before: a.before, summary: a.summary })
    });
    let result = RunResult {
        models,
        states: kept.states,
        train_ids: kept.train_ids,
        test_ids: kept.test_ids,
        hypotheses,
        evaluation,
        per_user,
        train_seconds: kept.train_seconds,
        seconds: kept.seconds,
        adaptation,
    };
    Ok(FinishedRun { result, sweep: kept.sweep, session_dir: PathBuf::new() })
}

/// `session` with `run` kept: its model set (replacing one of the same name)
/// and its results; the demonstrations' hypotheses are not touched.
pub fn keep(session: &mut Session, run: &RunResult, sweep: Option<&str>) -> anyhow::Result<()> {
    let record = kept_record(run, sweep)?;
    let name = record.name.clone();
    session.model_sets.retain(|m| m.name != name);
    session.model_sets.push(record);
    session.results.retain(|r| r.model_set != name);
    for (id, segments) in run.test_ids.iter().zip(&run.hypotheses) {
        session.results.push(RecognitionResult {
            model_set: name.clone(),
            demo: id.clone(),
            segments: segments.clone(),
        });
    }
    Ok(())
}

/// A finished step kept for comparison.
#[derive(Debug, Clone, PartialEq)]
pub struct FinishedRun {
    /// The result.
    pub result: RunResult,
    /// The sweep it belongs to (the sweep's name), if any.
    pub sweep: Option<String>,
    /// The session folder it was trained on (a run adopts only into that one).
    pub session_dir: PathBuf,
}

impl FinishedRun {
    /// Its name (the model set's).
    pub fn name(&self) -> &str {
        &self.result.models.name
    }
}

/// Progressive adaptation (thesis 6.3): after each of the user's
/// demonstrations accepted as reference, the model set is adapted again from
/// every demonstration accepted so far; each adaptation is a finished run to
/// compare and adopt.
#[derive(Debug, Clone, PartialEq)]
pub struct Progressive {
    /// The model set, user, options and test demonstrations (its `adapt_ids`
    /// are not used).
    pub template: AdaptRequest,
    /// The user's demonstrations accepted since progressive mode was turned on.
    pub accepted: Vec<String>,
    /// An accepted demonstration waits for the run under way to end.
    pub pending: bool,
}

/// The runs: the one under way and the finished ones.
#[derive(Default)]
pub struct TrainingJobs {
    active: Option<(TrainingRun, PathBuf)>,
    runs: Vec<FinishedRun>,
    message: Option<String>,
    started: usize,
    progressive: Option<Progressive>,
}

impl TrainingJobs {
    /// The run under way.
    pub fn active(&self) -> Option<&TrainingRun> {
        self.active.as_ref().map(|(r, _)| r)
    }

    /// The finished runs, oldest first.
    pub fn runs(&self) -> &[FinishedRun] {
        &self.runs
    }

    /// Why the last run stopped, or what went wrong (shown in the window).
    pub fn message(&self) -> Option<&str> {
        self.message.as_deref()
    }

    /// Sets the window's message.
    pub fn set_message(&mut self, m: impl Into<String>) {
        self.message = Some(m.into());
    }

    /// The name the next run gets (past every run kept in the open session).
    pub fn next_name(&self) -> String {
        format!("run-{}", self.started + 1)
    }

    /// Lists the runs kept in the open session (`dir`): those no longer in it
    /// (an undone keep, another process) go, those not listed yet (just
    /// opened, a redone keep) are read back. Runs trained on another session
    /// stay as they are. Cheap when nothing changed (names compared).
    pub fn sync(&mut self, loaded: Option<(&Session, &Path)>) {
        let Some((session, dir)) = loaded else { return };
        let kept: Vec<&ModelSetRecord> =
            session.model_sets.iter().filter(|m| m.report.get(KEPT_RUN_KEY).is_some()).collect();
        let listed: Vec<&str> = self.runs.iter().filter(|r| r.session_dir == dir).map(|r| r.name()).collect();
        let names: Vec<&str> = kept.iter().map(|m| m.name.as_str()).collect();
        if listed == names {
            return;
        }
        let mut others = Vec::new();
        let mut here = Vec::new();
        for r in std::mem::take(&mut self.runs) {
            if r.session_dir == dir {
                here.push(r);
            } else {
                others.push(r);
            }
        }
        for record in kept {
            // Past every kept "run-N" (also "run-N-User4" of an adaptation and
            // "run-N-User4-5" of a curve), so a new run never takes a kept
            // run's name: keeping it would replace the kept one.
            if let Some(n) = run_number(&record.name) {
                self.started = self.started.max(n);
            }
            if let Some(k) = here.iter().position(|r| r.name() == record.name) {
                others.push(here.swap_remove(k));
                continue;
            }
            match read_kept(session, record) {
                Ok(mut run) => {
                    run.session_dir = dir.to_path_buf();
                    others.push(run);
                }
                Err(e) => self.message = Some(format!("a kept run could not be read: {e:#}")),
            }
        }
        self.runs = others;
    }

    /// Starts a run (one at a time: a second start while one runs is refused
    /// with a message).
    pub fn start(&mut self, session: Arc<Session>, dir: &Path, request: RunRequest) {
        self.start_with(dir, || TrainingRun::start(session, request));
    }

    /// Starts an adaptation ("Adapt to this user"), one run at a time like
    /// training.
    pub fn start_adaptation(&mut self, session: Arc<Session>, dir: &Path, request: AdaptRequest) {
        self.start_with(dir, || TrainingRun::start_adaptation(session, request));
    }

    fn start_with(&mut self, dir: &Path, start: impl FnOnce() -> Result<TrainingRun, training_run::RunError>) {
        if self.active.is_some() {
            self.message = Some("a run is already under way: cancel it or wait for it".into());
            return;
        }
        match start() {
            Ok(run) => {
                self.started += 1;
                self.message = None;
                self.active = Some((run, dir.to_path_buf()));
            }
            Err(e) => self.message = Some(format!("not started: {e}")),
        }
    }

    /// Progressive adaptation, when on.
    pub fn progressive(&self) -> Option<&Progressive> {
        self.progressive.as_ref()
    }

    /// Notes that a demonstration was accepted as reference: in progressive
    /// mode, one of the user's demonstrations asks for a new adaptation.
    pub fn accepted(&mut self, demo: &str, user: &str) {
        if let Some(p) = &mut self.progressive {
            if p.template.user == user && !p.accepted.iter().any(|d| d == demo) {
                p.accepted.push(demo.to_string());
                p.pending = true;
            }
        }
    }

    /// Asks the run under way to stop.
    pub fn cancel(&self) {
        if let Some((r, _)) = &self.active {
            r.cancel();
        }
    }

    /// Takes in the background thread's news; called once a frame. Returns
    /// the runs that finished now (to keep in their session).
    pub fn poll(&mut self) -> Vec<FinishedRun> {
        let Some((run, dir)) = &mut self.active else { return Vec::new() };
        run.poll();
        let sweep = (run.status().steps > 1).then(|| run.name().to_string());
        let mut finished = Vec::new();
        for result in run.take_results() {
            let r = FinishedRun { result, sweep: sweep.clone(), session_dir: dir.clone() };
            self.runs.push(r.clone());
            finished.push(r);
        }
        let Some(end) = run.status().end.clone() else { return finished };
        let name = run.name().to_string();
        let kept = self.runs.iter().filter(|r| sweep.is_some() && r.sweep == sweep).count();
        let kept = if kept > 0 { format!(" ({kept} finished steps are kept below)") } else { String::new() };
        self.message = Some(match end {
            RunEnd::Finished => format!("{name} finished"),
            RunEnd::Cancelled => format!("{name} was cancelled; the session's models are unchanged{kept}"),
            RunEnd::Failed(why) => format!("{name} failed: {why}; the session's models are unchanged{kept}"),
        });
        self.active = None;
        finished
    }

    /// Blocks until the run under way ends (tests; the app polls); returns
    /// the runs that finished, as [`Self::poll`].
    pub fn wait(&mut self) -> Vec<FinishedRun> {
        let mut finished = Vec::new();
        if let Some((run, _)) = &mut self.active {
            run.wait();
            // Steps may have come in while waiting: take them all.
            finished = self.poll();
        }
        finished.extend(self.poll());
        finished
    }
}

/// Applies a training command.
pub fn apply(doc: &mut Document, view: &mut View, jobs: &mut TrainingJobs, command: TrainingCommand) {
    match command {
        TrainingCommand::ToggleWindow => view.training_shown = !view.training_shown,
        TrainingCommand::Start(request) => match doc.loaded() {
            // A snapshot: later edits in the app do not change what the run trains on.
            Some(l) => jobs.start(Arc::new(l.session.clone()), &l.dir, *request),
            None => jobs.set_message("open a session first"),
        },
        TrainingCommand::Adapt(request) => match doc.loaded() {
            Some(l) => jobs.start_adaptation(Arc::new(l.session.clone()), &l.dir, *request),
            None => jobs.set_message("open a session first"),
        },
        TrainingCommand::Progressive(template) => {
            jobs.progressive = template.map(|t| Progressive { template: *t, accepted: Vec::new(), pending: false });
            jobs.set_message(match &jobs.progressive {
                Some(p) => format!(
                    "progressive adaptation of {} to {}: accept demonstrations of {} as reference to adapt",
                    p.template.base, p.template.user, p.template.user
                ),
                None => "progressive adaptation is off".to_string(),
            });
        }
        TrainingCommand::Cancel => jobs.cancel(),
        TrainingCommand::Adopt(index) => adopt(doc, view, jobs, index),
    }
}

/// Starts the adaptation an accepted demonstration asked for in progressive
/// mode, once no run is under way: from every accepted demonstration, scored
/// on the user's test demonstrations not among them.
pub fn start_progressive(doc: &Document, jobs: &mut TrainingJobs) {
    let Some(p) = &jobs.progressive else { return };
    if !p.pending || jobs.active.is_some() {
        return;
    }
    let Some(l) = doc.loaded() else { return };
    let t = &p.template;
    let request = AdaptRequest {
        name: format!("progressive-{}-{}", t.user, p.accepted.len()),
        adapt_ids: p.accepted.clone(),
        test_ids: t.test_ids.iter().filter(|id| !p.accepted.contains(id)).cloned().collect(),
        ..t.clone()
    };
    if let Some(p) = &mut jobs.progressive {
        p.pending = false;
    }
    jobs.start_adaptation(Arc::new(l.session.clone()), &l.dir, request);
}

/// Keeps runs that just finished in the open session they were trained on,
/// as one undoable change each (runs of another session stay listed only).
/// N of a run's name "run-N" or "run-N-<suffix>".
fn run_number(name: &str) -> Option<usize> {
    let rest = name.strip_prefix("run-")?;
    let digits = rest.split('-').next()?;
    digits.parse().ok()
}

pub fn keep_finished(doc: &mut Document, view: &mut View, jobs: &mut TrainingJobs, finished: Vec<FinishedRun>) {
    for run in finished {
        let Some(l) = doc.loaded() else { return };
        if run.session_dir != l.dir {
            continue;
        }
        let mut session = l.session.clone();
        let name = run.name().to_string();
        match keep(&mut session, &run.result, run.sweep.as_deref()) {
            Ok(()) => {
                let patches = history::diff(&l.session, &session);
                edit::commit(doc, view, Change { what: format!("keep {name}"), patches });
            }
            Err(e) => jobs.set_message(format!("{name} could not be kept in the session: {e:#}")),
        }
    }
}

/// Adopts finished run `index`: the one place a run changes the session
/// (see [`training_run::adopt`]), as one undoable change of the model sets
/// and every hypothesis it replaced; the session is re-scored so the
/// browser's error counts follow. On failure it stays as it was.
fn adopt(doc: &mut Document, view: &mut View, jobs: &mut TrainingJobs, index: usize) {
    let Some(run) = jobs.runs().get(index) else { return };
    let Some(l) = doc.loaded() else { return };
    let name = run.name().to_string();
    if run.session_dir != l.dir {
        let m = format!("{name} was trained on {}, not on the open session", run.session_dir.display());
        jobs.set_message(m);
        return;
    }
    let mut session = l.session.clone();
    let adopted = kept_record(&run.result, run.sweep.as_deref())
        .and_then(|record| training_run::adopt(&mut session, &run.result, record));
    match adopted {
        Ok(()) => {
            let patches = history::diff(&l.session, &session);
            edit::commit(doc, view, Change { what: format!("adopt the models of {name}"), patches });
            jobs.set_message(format!(
                "adopted {name}: its models and test-split hypotheses are in the session (not saved yet)"
            ));
        }
        Err(e) => jobs.set_message(format!("could not adopt {name}: {e:#}")),
    }
}
