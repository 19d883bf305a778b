//! The training window (issue 4 item 8): choose a system, train it in the
//! background with a progress bar and a live log-likelihood plot, recognise
//! the test split, and compare runs side by side: accuracy per user as in the
//! thesis's tables, the confusion matrix, boundary errors, and accuracy
//! against the number of states for a sweep.
//!
//! The form and what is shown (which run, which confusion cell) are this
//! window's own state and change as the user edits them; starting, cancelling
//! and adopting a run go through [`Command`]s like every other change to the app.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;

use egui_plot::{Legend, Line, Plot, Points};

use super::confusion::confusion_heatmap;
use super::windows::{AppWindow, WindowContext};
use crate::app::errors::ConfusionCell;
use crate::app::training_jobs::{FinishedRun, TrainingJobs};
use crate::app::training_run::{AdaptRequest, RunRequest, RunResult, Stage};
use crate::app::{Command, LoadedSession, TrainingCommand, ViewCommand};
use crate::data::{FeatureSet, SensorMask, Session};
use crate::model::adapt::Method;
use crate::model::score::Counts;
use crate::model::{Topology, TopologyConfig};
use crate::pipeline::adapt::{self as adaptation, AdaptOptions, MllrShape, Supervision};
use crate::pipeline::{InitMode, TrainSpec};

/// A model group's topology, as the form offers it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TopologyKind {
    /// Each state loops and goes to the next (the thesis's grasp models).
    LeftToRight,
    /// Left-to-right, and a state may be skipped.
    WithSkips,
    /// Every state to every state (the thesis's GARBAGE model).
    Ergodic,
}

impl TopologyKind {
    const ALL: [TopologyKind; 3] = [TopologyKind::LeftToRight, TopologyKind::WithSkips, TopologyKind::Ergodic];

    fn label(self) -> &'static str {
        match self {
            TopologyKind::LeftToRight => "left-to-right",
            TopologyKind::WithSkips => "with skips",
            TopologyKind::Ergodic => "ergodic",
        }
    }

    fn topology(self, states: usize) -> Topology {
        match self {
            TopologyKind::LeftToRight => Topology::LeftToRight { states, skip: false },
            TopologyKind::WithSkips => Topology::LeftToRight { states, skip: true },
            TopologyKind::Ergodic => Topology::Ergodic { states },
        }
    }
}

/// The states and topology of one model group.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GroupForm {
    /// Emitting states.
    pub states: usize,
    /// Topology.
    pub topology: TopologyKind,
}

/// Where GARBAGE goes in the training transcriptions (thesis 5.1, 5.3.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GarbageInsertion {
    /// Clean labels: no GARBAGE.
    None,
    /// Between a release and the next grasp (the thesis).
    BetweenPairs,
    /// Also before the first grasp and after the last release (grasplab's default).
    PairsAndEnds,
}

/// Which split is trained on; the other is recognised and scored.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TrainOn {
    /// Train on the training split, test on the test split.
    TrainSplit,
    /// The other way round.
    TestSplit,
}

/// The system to train, as edited in the window.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainingForm {
    /// Feature preset.
    pub features: FeatureSet,
    /// The sensor mask; `None` uses the session's.
    pub mask: Option<SensorMask>,
    /// Grasp models.
    pub grasp: GroupForm,
    /// The release model (RLS).
    pub release: GroupForm,
    /// The garbage model.
    pub garbage: GroupForm,
    /// The silence model.
    pub silence: GroupForm,
    /// Gaussian components per state.
    pub mixtures: usize,
    /// Embedded Baum-Welch passes.
    pub iterations: usize,
    /// GARBAGE insertion.
    pub garbage_insertion: GarbageInsertion,
    /// The split to train on.
    pub train_on: TrainOn,
    /// Users left out of training and testing.
    pub excluded_users: BTreeSet<String>,
    /// Flat start from transcriptions, or bootstrap from time-aligned labels.
    pub init: InitMode,
    /// Choose the insertion penalty on the training split.
    pub tune_penalty: bool,
    /// The penalty when it is not tuned.
    pub penalty: f64,
    /// The sweep's state counts, as typed ("3, 5, 7, 9").
    pub sweep: String,
    /// Train with grasplab's default recipe (as `grasplab train` without
    /// options) or with the settings of this form.
    pub recipe: Recipe,
}

/// Which training configuration the form asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Recipe {
    /// `grasplab train`'s defaults, chosen from the data ([`pipeline::recipe::default_spec`]).
    Default,
    /// The form's own settings (the thesis's system unless changed).
    Custom,
}

impl Default for TrainingForm {
    /// The thesis's system, as `grasplab train` defaults to.
    fn default() -> Self {
        let lr = |states| GroupForm { states, topology: TopologyKind::LeftToRight };
        Self {
            features: FeatureSet::AngTac,
            mask: None,
            grasp: lr(9),
            release: lr(9),
            garbage: GroupForm { states: 9, topology: TopologyKind::Ergodic },
            silence: lr(3),
            mixtures: 1,
            iterations: 8,
            garbage_insertion: GarbageInsertion::PairsAndEnds,
            train_on: TrainOn::TrainSplit,
            excluded_users: BTreeSet::new(),
            init: InitMode::Flat,
            tune_penalty: true,
            penalty: 0.0,
            sweep: "3, 5, 7, 9".into(),
            recipe: Recipe::Default,
        }
    }
}

impl TrainingForm {
    /// The training configuration the form asks for on `session`: the
    /// default recipe for its glove (features from its channels, the form's
    /// mask or the session's), or the form's own settings.
    pub fn spec_for(&self, session: &Session) -> TrainSpec {
        match self.recipe {
            Recipe::Custom => self.spec(),
            Recipe::Default => {
                let mask = self.mask.clone().unwrap_or_else(|| session.mask.clone());
                let (mut spec, _) = crate::pipeline::recipe::default_spec_for(session, mask);
                spec.prep.garbage_between_pairs = self.garbage_insertion != GarbageInsertion::None;
                spec.prep.garbage_at_ends = self.garbage_insertion == GarbageInsertion::PairsAndEnds;
                spec
            }
        }
    }

    /// The training configuration of the form's own settings.
    pub fn spec(&self) -> TrainSpec {
        let mut spec = TrainSpec::with_features(self.features);
        spec.mask = self.mask.clone();
        spec.topologies = TopologyConfig {
            grasp: self.grasp.topology.topology(self.grasp.states),
            release: self.release.topology.topology(self.release.states),
            garbage: self.garbage.topology.topology(self.garbage.states),
            silence: self.silence.topology.topology(self.silence.states),
            overrides: BTreeMap::new(),
        };
        spec.mixtures = self.mixtures;
        spec.iterations = self.iterations;
        spec.prep.garbage_between_pairs = self.garbage_insertion != GarbageInsertion::None;
        spec.prep.garbage_at_ends = self.garbage_insertion == GarbageInsertion::PairsAndEnds;
        spec.init = self.init;
        spec.tune_penalty = self.tune_penalty;
        if !self.tune_penalty {
            spec.decode.insertion_penalty = self.penalty;
        }
        spec
    }

    /// The sweep's state counts.
    pub fn sweep_states(&self) -> Result<Vec<usize>, String> {
        let states: Vec<usize> = self
            .sweep
            .split([',', ' ', ';'])
            .filter(|t| !t.is_empty())
            .map(|t| t.parse::<usize>().ok().filter(|&n| n > 0).ok_or_else(|| t.to_string()))
            .collect::<Result<_, _>>()
            .map_err(|t| {
                format!("the sweep's state counts must be whole numbers from 1, as in \"3, 5, 7, 9\"; {t:?} is not")
            })?;
        if states.is_empty() {
            return Err("list the state counts to sweep, as in \"3, 5, 7, 9\"".into());
        }
        Ok(states)
    }

    /// The run this form asks for on a session: one system, or (with `sweep`)
    /// one per state count.
    pub fn request(&self, session: &Session, name: &str, sweep: bool) -> Result<RunRequest, String> {
        let (train, test) = match self.train_on {
            TrainOn::TrainSplit => (&session.split.train, &session.split.test),
            TrainOn::TestSplit => (&session.split.test, &session.split.train),
        };
        let keep = |ids: &Vec<String>| -> Vec<String> {
            ids.iter()
                .filter(|id| session.demonstration(id).is_some_and(|d| !self.excluded_users.contains(&d.user)))
                .cloned()
                .collect()
        };
        Ok(RunRequest {
            name: name.to_string(),
            spec: self.spec_for(session),
            sweep: if sweep { self.sweep_states()? } else { Vec::new() },
            train_ids: keep(train),
            test_ids: keep(test),
        })
    }
}

/// The "Adapt to this user" form.
#[derive(Debug, Clone, PartialEq)]
pub struct AdaptForm {
    /// The user (`None`: the first user of the session).
    pub user: Option<String>,
    /// The model set to adapt (`None`: the newest one not adapted itself).
    pub base: Option<String>,
    /// Adapt from the user's first this many training demonstrations.
    pub count: usize,
    /// MAP, MLLR or both.
    pub method: Method,
    /// The shape of MLLR's transform.
    pub mllr: MllrShape,
    /// MAP's τ.
    pub tau: f64,
    /// From the recognition results instead of the transcriptions.
    pub unsupervised: bool,
    /// The unsupervised confidence threshold, nats per frame.
    pub confidence: f64,
}

impl Default for AdaptForm {
    fn default() -> Self {
        Self {
            user: None,
            base: None,
            count: 5,
            method: AdaptOptions::default().method,
            mllr: AdaptOptions::default().mllr,
            tau: 20.0,
            unsupervised: false,
            confidence: adaptation::DEFAULT_CONFIDENCE,
        }
    }
}

impl AdaptForm {
    /// The user the form means on `session`.
    pub fn user_in(&self, session: &Session) -> Option<String> {
        self.user.clone().or_else(|| session.users.first().map(|u| u.id.clone()))
    }

    /// The model set the form means on `session`.
    pub fn base_in(&self, session: &Session) -> Option<String> {
        self.base.clone().or_else(|| {
            let trained = session.model_sets.iter().rev().find(|m| m.config.get("adapted").is_none_or(|a| a.is_null()));
            trained.map(|m| m.name.clone())
        })
    }

    /// The adaptation the form asks for: the user's first `count` training
    /// demonstrations, scored on the user's test split.
    pub fn request(&self, session: &Session, name: &str) -> Result<AdaptRequest, String> {
        let user = self.user_in(session).ok_or("the session has no users")?;
        let base = self.base_in(session).ok_or("the session has no model set to adapt: train one first")?;
        let adapt_ids: Vec<String> =
            adaptation::first_training_demos(session, &user, self.count).iter().map(|d| d.id.clone()).collect();
        if adapt_ids.is_empty() {
            return Err(format!("{user} has no training demonstrations to adapt from"));
        }
        let test_ids: Vec<String> = session
            .split
            .test
            .iter()
            .filter(|id| session.demonstration(id).is_some_and(|d| d.user == user))
            .cloned()
            .collect();
        Ok(AdaptRequest {
            name: format!("{name}-{user}"),
            base,
            user,
            adapt_ids,
            test_ids,
            options: AdaptOptions {
                method: self.method,
                mllr: self.mllr,
                tau: self.tau,
                supervision: if self.unsupervised {
                    Supervision::Unsupervised { confidence: self.confidence }
                } else {
                    Supervision::Supervised
                },
                ..AdaptOptions::default()
            },
            curve: Vec::new(),
        })
    }

    /// An adaptation curve with the form's method: one adaptation from the
    /// user's first 1, 3, 5 and 10 training demonstrations (those the user
    /// has), each scored on the user's test split (the experiment of thesis
    /// 6.3 on this session).
    pub fn curve_request(&self, session: &Session, name: &str) -> Result<AdaptRequest, String> {
        let user = self.user_in(session).ok_or("the session has no users")?;
        let available = adaptation::first_training_demos(session, &user, usize::MAX).len();
        let curve: Vec<usize> = CURVE_COUNTS.iter().copied().filter(|&n| n <= available).collect();
        let most =
            curve.last().copied().ok_or_else(|| format!("{user} has no training demonstrations to adapt from"))?;
        let form = AdaptForm { count: most, ..self.clone() };
        let r = form.request(session, name)?;
        Ok(AdaptRequest { curve, ..r })
    }
}

/// The adaptation counts of a curve ("Curve" in "Adapt to this user").
pub const CURVE_COUNTS: [usize; 4] = [1, 3, 5, 10];

/// The window's own state (its open flag is the view's, the runs are the
/// app's [`TrainingJobs`]).
#[derive(Default)]
pub struct TrainingPanel {
    /// The system to train next.
    pub form: TrainingForm,
    /// The adaptation to run next.
    pub adapt: AdaptForm,
    /// The run whose confusion matrix is shown (by name; the newest when none).
    shown: Option<String>,
    cell: Option<ConfusionCell>,
    form_error: Option<String>,
}

/// The text of an accuracy cell: HResults' Acc and Corr.
pub fn accuracy_cell(c: &Counts) -> String {
    format!("Acc {:.1}%  Corr {:.1}%", c.acc(), c.corr())
}

/// A run's system in a few words ("Ang+Tac, 9 states, flat"; for an
/// adaptation, what was adapted to whom and how).
pub fn describe(r: &RunResult) -> String {
    if let Some(a) = &r.adaptation {
        let s = &a.summary;
        return format!(
            "{} adapted to {} by {}, {} from {} demonstrations ({} of {} frames used)",
            a.base,
            a.user,
            adaptation::method_label(s.method, s.mllr).to_uppercase(),
            if s.steps.is_empty() { "supervised" } else { "unsupervised" },
            s.demos.len(),
            s.frames_used,
            s.frames
        );
    }
    let spec = &r.models.spec;
    let features = FeatureSet::ALL
        .into_iter()
        .find(|f| f.blocks() == spec.features.blocks)
        .map_or("custom features".to_string(), |f| f.label().to_string());
    let init = match spec.init {
        InitMode::Flat => "flat",
        InitMode::Bootstrap => "bootstrap",
        InitMode::Auto => "from the labels where there are any",
    };
    let mix = if spec.mixtures > 1 { format!(", {} mixtures", spec.mixtures) } else { String::new() };
    format!("{features}, {} states{mix}, {} passes, {init}", r.states, spec.iterations)
}

/// The accuracy table as Markdown, laid out like the thesis's tables 5.1-5.3:
/// a row per user and an overall row, a column per run.
pub fn accuracy_markdown(runs: &[&RunResult]) -> String {
    let mut s = String::new();
    let _ = write!(s, "| |");
    for r in runs {
        let _ = write!(s, " {} ({}) |", r.models.name, describe(r));
    }
    let _ = writeln!(s);
    let _ = writeln!(s, "|---|{}", "---|".repeat(runs.len()));
    for u in users_of(runs) {
        let _ = write!(s, "| {u} |");
        for r in runs {
            let _ = write!(s, " {} |", r.per_user.get(&u).map_or("-".to_string(), accuracy_cell));
        }
        let _ = writeln!(s);
    }
    let _ = write!(s, "| all users |");
    for r in runs {
        let c = r.evaluation.counts;
        let _ = write!(s, " {} [H={}, S={}, D={}, I={}, N={}] |", accuracy_cell(&c), c.h, c.s, c.d, c.i, c.n);
    }
    let _ = writeln!(s);
    s
}

fn users_of(runs: &[&RunResult]) -> Vec<String> {
    let users: BTreeSet<&String> = runs.iter().flat_map(|r| r.per_user.keys()).collect();
    users.into_iter().cloned().collect()
}

impl AppWindow for TrainingPanel {
    fn show(&mut self, ctx: &egui::Context, app: &WindowContext<'_>, commands: &mut Vec<Command>) {
        let (shown, jobs) = (app.state.view.training_shown(), &app.state.training);
        let mut open = shown;
        egui::Window::new("Training runs").open(&mut open).default_size([940.0, 720.0]).vscroll(true).show(ctx, |ui| {
            let Some(loaded) = app.state.session() else {
                ui.label("Open a session to train on it.");
                return;
            };
            egui::CollapsingHeader::new("System to train").default_open(true).show(ui, |ui| {
                settings_ui(ui, &mut self.form, &loaded.session);
            });
            egui::CollapsingHeader::new("Adapt to this user").default_open(false).show(ui, |ui| {
                adapt_ui(ui, self, jobs, loaded, commands);
            });
            ui.separator();
            controls_ui(ui, self, jobs, loaded, commands);
            ui.separator();
            results_ui(ui, self, jobs, loaded, commands);
        });
        if open != shown {
            commands.push(TrainingCommand::ToggleWindow.into());
        }
        if jobs.active().is_some() {
            // The thread does not know about the UI: look for news ten times a second.
            ctx.request_repaint_after(std::time::Duration::from_millis(100));
        }
    }
}

fn number(ui: &mut egui::Ui, label: &str, value: &mut usize, range: std::ops::RangeInclusive<usize>) {
    let l = ui.label(label);
    ui.add(egui::DragValue::new(value).range(range)).labelled_by(l.id);
}

fn settings_ui(ui: &mut egui::Ui, form: &mut TrainingForm, session: &Session) {
    ui.horizontal(|ui| {
        ui.label("Recipe:");
        ui.radio_value(&mut form.recipe, Recipe::Default, "grasplab's default (chosen from the data)").on_hover_text(
            "As `grasplab train` without options: features from the glove's channels, models started from \
                 the labels or contacts, hand angles normalised per user, states and mixtures chosen on held-out \
                 training demonstrations, the grammar of the trained classes, the penalty tuned.",
        );
        ui.radio_value(&mut form.recipe, Recipe::Custom, "these settings");
    });
    if form.recipe == Recipe::Default {
        let mask = form.mask.clone().unwrap_or_else(|| session.mask.clone());
        let (_, why) = crate::pipeline::recipe::features_for(session, &mask);
        ui.label(format!("{why}; the other choices are made from the training data and listed in the report."));
    }
    let custom = form.recipe == Recipe::Custom;
    ui.add_enabled_ui(custom, |ui| custom_settings_ui(ui, form));
    ui.horizontal(|ui| {
        ui.label("GARBAGE:");
        ui.selectable_value(&mut form.garbage_insertion, GarbageInsertion::None, "none (clean labels)");
        ui.selectable_value(&mut form.garbage_insertion, GarbageInsertion::BetweenPairs, "between pairs");
        ui.selectable_value(
            &mut form.garbage_insertion,
            GarbageInsertion::PairsAndEnds,
            "between pairs and at the ends",
        );
    });
    common_settings_ui(ui, form, session);
}

/// The settings only the custom recipe reads.
fn custom_settings_ui(ui: &mut egui::Ui, form: &mut TrainingForm) {
    ui.horizontal(|ui| {
        ui.label("Features:");
        for f in FeatureSet::ALL {
            ui.selectable_value(&mut form.features, f, f.label());
        }
    });
    groups_ui(ui, form);
    ui.horizontal(|ui| {
        number(ui, "Mixture components", &mut form.mixtures, 1..=16);
        number(ui, "Iterations", &mut form.iterations, 1..=1000);
    });
    ui.horizontal(|ui| {
        ui.label("Start:");
        ui.selectable_value(&mut form.init, InitMode::Auto, "from the labels where there are any");
        ui.selectable_value(&mut form.init, InitMode::Flat, "flat, from transcriptions");
        ui.selectable_value(&mut form.init, InitMode::Bootstrap, "from the time-aligned labels");
    });
    ui.horizontal(|ui| {
        ui.checkbox(&mut form.tune_penalty, "Choose the insertion penalty on the training split");
        if !form.tune_penalty {
            let l = ui.label("Insertion penalty");
            ui.add(egui::DragValue::new(&mut form.penalty).range(-5000.0..=0.0).speed(10.0)).labelled_by(l.id);
        }
    });
}

/// The settings both recipes read: the data to train on.
fn common_settings_ui(ui: &mut egui::Ui, form: &mut TrainingForm, session: &Session) {
    ui.horizontal(|ui| {
        ui.label("Train on:");
        ui.selectable_value(&mut form.train_on, TrainOn::TrainSplit, "the training split (test on the test split)");
        ui.selectable_value(&mut form.train_on, TrainOn::TestSplit, "the test split (test on the training split)");
    });
    ui.horizontal(|ui| {
        ui.label("Users:");
        for u in &session.users {
            let mut on = !form.excluded_users.contains(&u.id);
            if ui.checkbox(&mut on, &u.id).changed() {
                if on {
                    form.excluded_users.remove(&u.id);
                } else {
                    form.excluded_users.insert(u.id.clone());
                }
            }
        }
    });
    mask_ui(ui, form, session);
}

/// States and topology per model group.
fn groups_ui(ui: &mut egui::Ui, form: &mut TrainingForm) {
    egui::Grid::new("groups").num_columns(3).striped(true).show(ui, |ui| {
        ui.strong("model group");
        ui.strong("emitting states");
        ui.strong("topology");
        ui.end_row();
        let groups: [(&str, &mut GroupForm); 4] = [
            ("Grasps", &mut form.grasp),
            ("RLS", &mut form.release),
            ("GARBAGE", &mut form.garbage),
            ("SIL", &mut form.silence),
        ];
        for (name, g) in groups {
            let l = ui.label(name);
            ui.add(egui::DragValue::new(&mut g.states).range(1..=40)).labelled_by(l.id);
            ui.horizontal(|ui| {
                for k in TopologyKind::ALL {
                    ui.selectable_value(&mut g.topology, k, k.label());
                }
            });
            ui.end_row();
        }
    });
}

fn mask_ui(ui: &mut egui::Ui, form: &mut TrainingForm, session: &Session) {
    let mask = form.mask.clone().unwrap_or_else(|| session.mask.clone());
    let title = format!(
        "Sensor mask: {} masked{}",
        mask.len(),
        if form.mask.is_none() { " (the session's)" } else { " (edited)" }
    );
    egui::CollapsingHeader::new(title).id_salt("mask").show(ui, |ui| {
        let p = &session.profile;
        let channels: Vec<&str> =
            p.used_angle_channels().into_iter().chain(p.pad_channels()).map(|i| p.channels[i].name.as_str()).collect();
        let mut edited = mask.clone();
        egui::Grid::new("mask_grid").num_columns(4).show(ui, |ui| {
            for (k, name) in channels.iter().enumerate() {
                let mut masked = edited.contains(name);
                if ui.checkbox(&mut masked, *name).changed() {
                    if masked {
                        edited.insert(*name);
                    } else {
                        edited.remove(name);
                    }
                }
                if k % 4 == 3 {
                    ui.end_row();
                }
            }
        });
        if edited != mask {
            form.mask = Some(edited);
        }
        if form.mask.is_some() && ui.button("Use the session's mask").clicked() {
            form.mask = None;
        }
    });
}

/// "Adapt to this user": the user, the model set, how many of the user's
/// training demonstrations, the method; the run goes in the background like
/// a training run and shows the user's test accuracy before and after.
fn adapt_ui(
    ui: &mut egui::Ui,
    panel: &mut TrainingPanel,
    jobs: &TrainingJobs,
    loaded: &LoadedSession,
    commands: &mut Vec<Command>,
) {
    let session = &loaded.session;
    let form = &mut panel.adapt;
    let user = form.user_in(session).unwrap_or_default();
    let base = form.base_in(session).unwrap_or_default();
    ui.horizontal(|ui| {
        egui::ComboBox::from_label("user").selected_text(&user).show_ui(ui, |ui| {
            for u in &session.users {
                if ui.selectable_label(u.id == user, &u.id).clicked() {
                    form.user = Some(u.id.clone());
                }
            }
        });
        egui::ComboBox::from_label("model set to adapt").selected_text(&base).show_ui(ui, |ui| {
            for m in &session.model_sets {
                if ui.selectable_label(m.name == base, &m.name).clicked() {
                    form.base = Some(m.name.clone());
                }
            }
        });
    });
    if session.model_sets.iter().any(|m| m.name == base && adaptation::record_normalises_users(m)) {
        ui.label(adaptation::normalised_base_note(&base));
    }
    let available = adaptation::first_training_demos(session, &user, usize::MAX).len();
    ui.horizontal(|ui| {
        let l = ui.label("demonstrations");
        ui.add(egui::DragValue::new(&mut form.count).range(1..=available.max(1))).labelled_by(l.id);
        ui.label(format!("(the first of {user}'s {available} training demonstrations)"));
    });
    ui.horizontal(|ui| {
        ui.label("method");
        for (m, name) in [(Method::Map, "MAP"), (Method::Mllr, "MLLR"), (Method::Both, "MLLR then MAP")] {
            ui.radio_value(&mut form.method, m, name);
        }
        let l = ui.label("tau");
        ui.add(egui::DragValue::new(&mut form.tau).range(0.0..=1000.0)).labelled_by(l.id);
    });
    if form.method != Method::Map {
        ui.horizontal(|ui| {
            ui.label("MLLR transform");
            for shape in [MllrShape::Bias, MllrShape::PerBlock, MllrShape::Full, MllrShape::Diagonal] {
                ui.radio_value(&mut form.mllr, shape, shape.name());
            }
        });
    }
    ui.horizontal(|ui| {
        let text = "unsupervised (from the recognition results)";
        if ui.checkbox(&mut form.unsupervised, text).changed() {
            // The method follows, as on the command line: an unsupervised MAP
            // lets recognition errors move single models.
            let d = AdaptOptions::for_supervision(if form.unsupervised {
                Supervision::Unsupervised { confidence: form.confidence }
            } else {
                Supervision::Supervised
            });
            form.method = d.method;
            form.mllr = d.mllr;
        }
        if form.unsupervised {
            let l = ui.label("confidence (nats per frame)");
            ui.add(egui::DragValue::new(&mut form.confidence).speed(0.5)).labelled_by(l.id);
        }
    });
    let running = jobs.active().is_some();
    ui.horizontal(|ui| {
        if ui.add_enabled(!running, egui::Button::new("Adapt")).clicked() {
            match panel.adapt.request(session, &jobs.next_name()) {
                Ok(r) => {
                    panel.form_error = None;
                    commands.push(TrainingCommand::Adapt(Box::new(r)).into());
                }
                Err(e) => panel.form_error = Some(e),
            }
        }
        let hint = "adapt from the first 1, 3, 5 and 10 of the user's training demonstrations and plot the \
                    accuracy on the user's test demonstrations";
        if ui.add_enabled(!running, egui::Button::new("Curve: 1, 3, 5, 10")).on_hover_text(hint).clicked() {
            match panel.adapt.curve_request(session, &jobs.next_name()) {
                Ok(r) => {
                    panel.form_error = None;
                    commands.push(TrainingCommand::Adapt(Box::new(r)).into());
                }
                Err(e) => panel.form_error = Some(e),
            }
        }
    });
    let mut progressive = jobs.progressive().is_some();
    let text = "progressive: adapt again after each of this user's demonstrations accepted as reference";
    if ui.checkbox(&mut progressive, text).changed() {
        let template = if progressive {
            let mut f = panel.adapt.clone();
            f.count = usize::MAX;
            match f.request(session, "progressive") {
                Ok(r) => Some(Box::new(r)),
                Err(e) => {
                    panel.form_error = Some(e);
                    None
                }
            }
        } else {
            None
        };
        if template.is_some() || !progressive {
            commands.push(TrainingCommand::Progressive(template).into());
        }
    }
    if let Some(p) = jobs.progressive() {
        ui.label(format!("{} accepted so far: {}", p.template.user, p.accepted.join(", ")));
    }
    let adapted: Vec<&FinishedRun> = jobs.runs().iter().rev().filter(|r| r.result.adaptation.is_some()).collect();
    if !adapted.is_empty() {
        // Newest first, a few lines high: a curve adds four runs at a time.
        egui::ScrollArea::vertical().id_salt("adaptation-runs").max_height(110.0).show(ui, |ui| {
            for r in adapted {
                let Some(a) = &r.result.adaptation else { continue };
                ui.label(format!(
                    "{}: {}'s test demonstrations {} before, {} after; log-likelihood per frame of the adaptation \
                     data {:.3} before, {:.3} after",
                    r.name(),
                    a.user,
                    accuracy_cell(&a.before.counts),
                    accuracy_cell(&r.result.evaluation.counts),
                    a.summary.log_likelihood_per_frame_before,
                    a.summary.log_likelihood_per_frame_after
                ));
            }
        });
    }
    // The user and set as chosen now (the combo boxes above may have changed them this frame).
    if let (Some(user), Some(base)) = (panel.adapt.user_in(session), panel.adapt.base_in(session)) {
        adaptation_plot(ui, jobs.runs(), &user, &base);
    }
}

fn controls_ui(
    ui: &mut egui::Ui,
    panel: &mut TrainingPanel,
    jobs: &TrainingJobs,
    loaded: &LoadedSession,
    commands: &mut Vec<Command>,
) {
    let running = jobs.active().is_some();
    ui.horizontal(|ui| {
        let name = jobs.next_name();
        let mut start = |sweep: bool, panel: &mut TrainingPanel| match panel.form.request(&loaded.session, &name, sweep)
        {
            Ok(r) => {
                panel.form_error = None;
                commands.push(TrainingCommand::Start(Box::new(r)).into());
            }
            Err(e) => panel.form_error = Some(e),
        };
        if ui.add_enabled(!running, egui::Button::new("Start training")).clicked() {
            start(false, panel);
        }
        if ui.add_enabled(!running, egui::Button::new("Start sweep")).clicked() {
            start(true, panel);
        }
        let l = ui.label("over states");
        ui.add(egui::TextEdit::singleline(&mut panel.form.sweep).desired_width(90.0)).labelled_by(l.id);
        if ui.add_enabled(running, egui::Button::new("Cancel")).clicked() {
            commands.push(TrainingCommand::Cancel.into());
        }
    });
    if let Some(e) = &panel.form_error {
        ui.colored_label(ui.visuals().error_fg_color, e);
    }
    if let Some(run) = jobs.active() {
        let s = run.status();
        let mut text = format!("{}: ", run.name());
        if s.steps > 1 {
            let _ = write!(text, "step {} of {}, ", s.step + 1, s.steps);
        }
        text.push_str(s.stage.describe());
        if let (Stage::Training, Some(p)) = (s.stage, s.progress) {
            let _ = write!(text, ", pass {} of {}, {}/{} demonstrations", p.iteration, p.iterations, p.done, p.total);
        }
        ui.add(egui::ProgressBar::new(s.fraction()).text(text));
    }
    if let Some(m) = jobs.message() {
        ui.label(m);
    }
    likelihood_plot(ui, jobs);
}

/// How the training window's plots are moved.
const PLOT_HINT: &str = "Drag to pan, drag with the right button to zoom into a box; the mouse wheel scrolls the \
                         window. Reset view shows all the data again.";

/// A plot inside the scrolling training window: the wheel scrolls the
/// window, not the plot (it would pan the plot off its data), dragging pans
/// and a right-drag box zooms; `reset` shows all the data again.
fn in_scrolling_panel(plot: Plot<'_>, reset: bool) -> Plot<'_> {
    let plot = plot.allow_scroll(false).allow_zoom(false).allow_drag(true).allow_boxed_zoom(true);
    if reset {
        plot.reset()
    } else {
        plot
    }
}

fn likelihood_plot(ui: &mut egui::Ui, jobs: &TrainingJobs) {
    let live = jobs.active().map(|r| (r.name(), r.status().live_log_likelihood.clone()));
    if jobs.runs().is_empty() && live.as_ref().is_none_or(|(_, l)| l.is_empty()) {
        return;
    }
    let reset = ui
        .horizontal(|ui| {
            ui.label("Log-likelihood per frame of the training data, per pass");
            ui.small_button("Reset view").on_hover_text(PLOT_HINT).clicked()
        })
        .inner;
    in_scrolling_panel(Plot::new("log_likelihood"), reset)
        .height(170.0)
        .legend(Legend::default())
        .x_axis_label("pass")
        .y_axis_label("log-likelihood per frame")
        .show(ui, |plot| {
            for r in jobs.runs() {
                let pts: Vec<[f64; 2]> = r
                    .result
                    .models
                    .report
                    .iterations
                    .iter()
                    .map(|it| [it.iteration as f64, it.avg_per_frame()])
                    .collect();
                plot.line(Line::new(r.name().to_string(), pts));
            }
            if let Some((name, pts)) = live {
                plot.line(Line::new(format!("{name} (running)"), pts.clone()));
                plot.points(Points::new(format!("{name} (running)"), pts).radius(3.0));
            }
        });
}

fn results_ui(
    ui: &mut egui::Ui,
    panel: &mut TrainingPanel,
    jobs: &TrainingJobs,
    loaded: &LoadedSession,
    commands: &mut Vec<Command>,
) {
    let Some(newest) = jobs.runs().last() else {
        ui.label("No finished runs yet.");
        return;
    };
    let runs: Vec<&RunResult> = jobs.runs().iter().map(|r| &r.result).collect();
    let shown = panel.shown.clone().filter(|s| runs.iter().any(|r| r.models.name == *s));
    let shown = shown.unwrap_or_else(|| newest.name().to_string());
    ui.horizontal(|ui| {
        ui.heading("Accuracy on the test split");
        if ui.button("Copy as Markdown").clicked() {
            ui.ctx().copy_text(accuracy_markdown(&runs));
        }
    });
    egui::ScrollArea::horizontal().id_salt("accuracy_scroll").show(ui, |ui| {
        egui::Grid::new("accuracy").striped(true).show(ui, |ui| {
            accuracy_rows(ui, &runs);
            run_buttons(ui, panel, &runs, &shown, commands);
        });
    });
    sweep_plot(ui, jobs.runs());
    let Some(run) = jobs.runs().iter().find(|r| r.name() == shown) else { return };
    ui.separator();
    ui.heading(format!("{shown}: confusion matrix of the test split"));
    ui.label("Click a cell to list its errors.");
    if let Some(c) = confusion_heatmap(ui, &run.result.evaluation.confusion, panel.cell.as_ref()) {
        panel.cell = if panel.cell.as_ref() == Some(&c) { None } else { Some(c) };
    }
    if let Some(cell) = &panel.cell {
        cell_errors_ui(ui, run, cell, loaded, commands);
    }
}

/// The accuracy table's rows, a column per run: the thesis's per-user
/// accuracies, the overall counts, boundary errors, the penalty and the time.
fn accuracy_rows(ui: &mut egui::Ui, runs: &[&RunResult]) {
    ui.label("");
    for r in runs {
        ui.vertical(|ui| {
            ui.strong(&r.models.name);
            ui.small(describe(r));
        });
    }
    ui.end_row();
    for u in users_of(runs) {
        ui.label(&u);
        for r in runs {
            ui.label(r.per_user.get(&u).map_or("-".to_string(), accuracy_cell));
        }
        ui.end_row();
    }
    ui.strong("all users");
    for r in runs {
        let c = r.evaluation.counts;
        ui.vertical(|ui| {
            ui.strong(accuracy_cell(&c));
            ui.small(format!("H={} S={} D={} I={} N={}", c.h, c.s, c.d, c.i, c.n));
        });
    }
    ui.end_row();
    let row = |ui: &mut egui::Ui, title: &str, cell: &dyn Fn(&RunResult) -> String| {
        ui.label(title);
        for r in runs {
            ui.label(cell(r));
        }
        ui.end_row();
    };
    row(ui, "grasp start / end error (median)", &|r| {
        let g = &r.evaluation.grasp_boundaries;
        format!("{:.0} / {:.0} ms", g.start_median_ms, g.end_median_ms)
    });
    row(ui, "release start / end error (median)", &|r| {
        let b = &r.evaluation.release_boundaries;
        format!("{:.0} / {:.0} ms", b.start_median_ms, b.end_median_ms)
    });
    row(ui, "before adaptation", &|r| {
        r.adaptation.as_ref().map_or("-".to_string(), |a| format!("{} ({})", accuracy_cell(&a.before.counts), a.base))
    });
    row(ui, "insertion penalty", &|r| {
        let tuned = if r.models.spec.tune_penalty { " (tuned)" } else { "" };
        format!("{}{tuned}", r.models.spec.decode.insertion_penalty)
    });
    row(ui, "time", &|r| format!("{:.1} s training, {:.1} s in all", r.train_seconds, r.seconds));
}

/// The last row: show a run's confusion matrix, or adopt its models.
fn run_buttons(
    ui: &mut egui::Ui,
    panel: &mut TrainingPanel,
    runs: &[&RunResult],
    shown: &str,
    commands: &mut Vec<Command>,
) {
    ui.label("");
    for (k, r) in runs.iter().enumerate() {
        let n = &r.models.name;
        ui.horizontal(|ui| {
            let show = ui.selectable_label(n == shown, format!("Show {n}"));
            if show.on_hover_text(SHOW_HELP).clicked() {
                panel.shown = Some(n.clone());
                panel.cell = None;
                commands.push(ViewCommand::ShowRun(Some(n.clone())).into());
            }
            if ui.button(format!("Adopt {n}")).on_hover_text(ADOPT_HELP).clicked() {
                commands.push(TrainingCommand::Adopt(k).into());
            }
        });
    }
    ui.end_row();
}

const SHOW_HELP: &str =
    "Show this run's confusion matrix here and its hypotheses as a tier below the reference in the timeline";

const ADOPT_HELP: &str = "Use this run's models: store the model set and its test-split hypotheses in the session (in memory) and re-score the browser's error counts";

fn cell_errors_ui(
    ui: &mut egui::Ui,
    run: &FinishedRun,
    cell: &ConfusionCell,
    loaded: &LoadedSession,
    commands: &mut Vec<Command>,
) {
    let errors: Vec<_> = run.result.evaluation.errors.iter().filter(|e| cell.matches(e)).collect();
    ui.strong(format!("{}: {} errors", cell.describe(), errors.len()));
    let frame_s = loaded.session.profile.frame_rate_hz.recip();
    for e in errors {
        let kind = e.kind.name();
        let span = e
            .hypothesis_span
            .or(e.reference_span)
            .map_or(String::new(), |(a, b)| format!(" at {:.2}-{:.2} s", a as f64 * frame_s, (b + 1) as f64 * frame_s));
        let index = loaded.session.demonstrations.iter().position(|d| d.id == e.utterance);
        let text = format!("{} {kind}{span}", e.utterance);
        // Only the session the run was trained on has these demonstrations.
        match index.filter(|_| run.session_dir == loaded.dir) {
            Some(k) => {
                if ui.link(text).on_hover_text("Show this demonstration").clicked() {
                    commands.push(ViewCommand::SelectDemo(k).into());
                }
            }
            None => {
                ui.label(text);
            }
        }
    }
}

/// The series of the adaptation plot: per method and supervision, the
/// accuracy on `user`'s test demonstrations after adapting `base` from N
/// demonstrations, sorted by N; and the unadapted accuracy (the newest
/// run's "before").
pub fn adaptation_series(
    runs: &[FinishedRun],
    user: &str,
    base: &str,
) -> (BTreeMap<String, Vec<[f64; 2]>>, Option<f64>) {
    let mut series: BTreeMap<String, Vec<[f64; 2]>> = BTreeMap::new();
    let mut before = None;
    for r in runs {
        let Some(a) = &r.result.adaptation else { continue };
        if a.user != user || a.base != base {
            continue;
        }
        let s = &a.summary;
        let name = format!(
            "{} {}",
            adaptation::method_label(s.method, s.mllr),
            if s.steps.is_empty() { "supervised" } else { "unsupervised" }
        );
        let pts = series.entry(name).or_default();
        let x = s.demos.len() as f64;
        // A later run with as many demonstrations replaces the earlier point.
        pts.retain(|p| p[0] != x);
        pts.push([x, r.result.evaluation.counts.acc()]);
        before = Some(a.before.counts.acc());
    }
    for pts in series.values_mut() {
        pts.sort_by(|a, b| a[0].total_cmp(&b[0]));
    }
    (series, before)
}

/// Accuracy against adaptation demonstrations for the form's user and set.
fn adaptation_plot(ui: &mut egui::Ui, runs: &[FinishedRun], user: &str, base: &str) {
    let (series, before) = adaptation_series(runs, user, base);
    let Some(before) = before else { return };
    let reset = ui
        .horizontal(|ui| {
            ui.label(egui::RichText::new(format!("{user}'s test accuracy after adapting {base:?}")).strong());
            ui.small_button("Reset view").on_hover_text(PLOT_HINT).clicked()
        })
        .inner;
    let most = series.values().flatten().map(|p| p[0]).fold(1.0, f64::max);
    let (low, high) = series.values().flatten().fold((before, before), |(l, h), p| (l.min(p[1]), h.max(p[1])));
    in_scrolling_panel(Plot::new("adaptation"), reset)
        .height(180.0)
        .legend(Legend::default())
        .x_axis_label("adaptation demonstrations")
        .y_axis_label("accuracy (%)")
        .include_x(0.0)
        // Empty room right of the last count, where the legend sits.
        .include_x(most * 1.4 + 0.5)
        // A tick per demonstration: the counts are small whole numbers.
        .x_grid_spacer(egui_plot::uniform_grid_spacer(|_| [1.0, 5.0, 10.0]))
        // Room above and below the points, so none sits on the frame.
        .include_y(low - 3.0)
        .include_y(high + 3.0)
        .show(ui, |plot| {
            let dashed = egui_plot::LineStyle::dashed_loose();
            plot.line(Line::new("unadapted", vec![[0.0, before], [most, before]]).style(dashed));
            for (k, (name, pts)) in series.into_iter().enumerate() {
                // The same colour for a series' line and its points.
                let color = super::channels::series_color(k);
                let mut line = vec![[0.0, before]];
                line.extend(pts.iter().copied());
                plot.line(Line::new(name.clone(), line).color(color));
                plot.points(Points::new(name, pts).radius(4.0).color(color));
            }
        });
}

fn sweep_plot(ui: &mut egui::Ui, runs: &[FinishedRun]) {
    let mut sweeps: BTreeMap<&str, Vec<[f64; 2]>> = BTreeMap::new();
    for r in runs {
        if let Some(s) = &r.sweep {
            sweeps.entry(s).or_default().push([r.result.states as f64, r.result.evaluation.counts.acc()]);
        }
    }
    if sweeps.is_empty() {
        return;
    }
    ui.separator();
    let reset = ui
        .horizontal(|ui| {
            ui.heading("Accuracy against emitting states");
            ui.small_button("Reset view").on_hover_text(PLOT_HINT).clicked()
        })
        .inner;
    in_scrolling_panel(Plot::new("sweep"), reset)
        .height(200.0)
        .legend(Legend::default())
        .x_axis_label("emitting states (grasps, RLS, GARBAGE)")
        .y_axis_label("accuracy (%)")
        .show(ui, |plot| {
            for (name, pts) in sweeps {
                plot.line(Line::new(name.to_string(), pts.clone()));
                plot.points(Points::new(name.to_string(), pts).radius(4.0));
            }
        });
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;
    use std::sync::Arc;

    fn sample() -> Session {
        Session::load(&crate::app::default_session_dir()).expect("the bundled sample loads")
    }

    #[test]
    fn the_default_form_is_the_thesis_system() {
        let spec = TrainingForm::default().spec();
        assert_eq!(spec, TrainSpec::thesis());
    }

    #[test]
    fn the_form_trains_with_the_default_recipe_unless_asked_for_its_settings() {
        let session = sample();
        let form = TrainingForm::default();
        let (default, _) = crate::pipeline::recipe::default_spec_for(&session, session.mask.clone());
        assert_eq!(form.spec_for(&session), default);
        let request = form.request(&session, "m", false).expect("request");
        assert_eq!(request.spec, default);
        let custom = TrainingForm { recipe: Recipe::Custom, ..TrainingForm::default() };
        assert_eq!(custom.spec_for(&session), TrainSpec::thesis());
    }

    #[test]
    fn the_form_maps_every_choice_into_the_spec() {
        let form = TrainingForm {
            features: FeatureSet::Ang,
            grasp: GroupForm { states: 5, topology: TopologyKind::WithSkips },
            garbage: GroupForm { states: 4, topology: TopologyKind::LeftToRight },
            mixtures: 2,
            iterations: 3,
            garbage_insertion: GarbageInsertion::None,
            init: InitMode::Bootstrap,
            tune_penalty: false,
            penalty: -300.0,
            ..TrainingForm::default()
        };
        let spec = form.spec();
        assert_eq!(spec.features, FeatureSet::Ang.config());
        assert_eq!(spec.topologies.grasp, Topology::LeftToRight { states: 5, skip: true });
        assert_eq!(spec.topologies.garbage, Topology::LeftToRight { states: 4, skip: false });
        assert_eq!(spec.topologies.release, Topology::LeftToRight { states: 9, skip: false });
        assert_eq!((spec.mixtures, spec.iterations), (2, 3));
        assert!(!spec.prep.garbage_between_pairs && !spec.prep.garbage_at_ends);
        assert_eq!(spec.init, InitMode::Bootstrap);
        assert!(!spec.tune_penalty);
        assert_eq!(spec.decode.insertion_penalty, -300.0);
    }

    #[test]
    fn requests_pick_the_split_and_the_users() {
        let s = sample();
        let mut form = TrainingForm { train_on: TrainOn::TestSplit, ..TrainingForm::default() };
        form.excluded_users.insert("User1".into());
        let r = form.request(&s, "x", false).expect("a request");
        assert_eq!(r.train_ids.len(), s.split.test.len() - 2);
        assert!(r.train_ids.iter().all(|id| s.split.test.contains(id) && !id.starts_with("u1_")));
        assert!(r.test_ids.iter().all(|id| s.split.train.contains(id) && !id.starts_with("u1_")));
        assert!(r.sweep.is_empty());
        let r = form.request(&s, "x", true).expect("a sweep");
        assert_eq!(r.sweep, vec![3, 5, 7, 9]);
    }

    #[test]
    fn a_bad_sweep_list_is_an_error_not_a_panic() {
        let form = TrainingForm { sweep: "3, five".into(), ..TrainingForm::default() };
        let e = form.sweep_states().expect_err("refused");
        assert!(e.contains("\"five\""), "{e}");
        assert!(TrainingForm { sweep: " ".into(), ..TrainingForm::default() }.sweep_states().is_err());
        assert!(TrainingForm { sweep: "0".into(), ..TrainingForm::default() }.sweep_states().is_err());
        assert_eq!(TrainingForm { sweep: "2;4 6".into(), ..TrainingForm::default() }.sweep_states(), Ok(vec![2, 4, 6]));
    }

    #[test]
    fn the_markdown_table_has_a_row_per_user_and_a_column_per_run() {
        let s = Arc::new(sample());
        let mut jobs = TrainingJobs::default();
        let form = TrainingForm {
            grasp: GroupForm { states: 3, topology: TopologyKind::LeftToRight },
            iterations: 2,
            tune_penalty: false,
            recipe: Recipe::Custom,
            ..TrainingForm::default()
        };
        for _ in 0..2 {
            let req = form.request(&s, &jobs.next_name(), false).expect("request");
            jobs.start(Arc::clone(&s), Path::new("x"), req);
            jobs.wait();
        }
        assert_eq!(jobs.message(), Some("run-2 finished"));
        let runs: Vec<&RunResult> = jobs.runs().iter().map(|r| &r.result).collect();
        let md = accuracy_markdown(&runs);
        let lines: Vec<&str> = md.lines().collect();
        // Header, rule, four users, the overall row.
        assert_eq!(lines.len(), 7, "{md}");
        assert!(lines[0].contains("run-1 (Ang+Tac, 3 states, 2 passes, flat)") && lines[0].contains("run-2"));
        assert!(lines[2].starts_with("| User1 | Acc "));
        assert!(lines[6].starts_with("| all users | Acc ") && lines[6].contains("N=24]"), "{}", lines[6]);
        assert_eq!(lines[6].matches("N=24").count(), 2);
    }
}
