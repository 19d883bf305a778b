//! A session opened in the app, with what the panels derive from it once:
//! per-demonstration error counts, the located errors and the confusion
//! matrix, and per user the calibration. What is drawn from it (the hand
//! skeleton, the heatmap layout) is the UI's own cache (`ui::scene`).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::Context as _;

use crate::data::{Calibration, Demonstration, Session};
use crate::model::score::{Confusion, Counts, ErrorRecord};
use crate::pipeline;
use crate::sim::hand::{HandPose, HandSkeleton};

/// Train or test, as the session's split says.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SplitTag {
    /// In the training split.
    Train,
    /// In the test split.
    Test,
    /// In neither.
    None,
}

/// A pad's state in one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct PadReading {
    /// Calibrated value 0..1 (none: the profile has no channel for this pad).
    pub value: Option<f32>,
    /// Whether the session masks the pad as faulty.
    pub masked: bool,
}

/// An open session.
pub struct LoadedSession {
    /// Where it was read from.
    pub dir: PathBuf,
    /// The session.
    pub session: Session,
    /// Hypothesis-vs-reference counts per demonstration (none without a hypothesis).
    pub counts: Vec<Option<Counts>>,
    /// The located errors per demonstration id.
    pub errors: BTreeMap<String, Vec<ErrorRecord>>,
    /// Per model set, the confusion matrix of the demonstrations whose stored
    /// hypothesis is that set's (the same set of errors the browser counts,
    /// the Errors window lists and N visits: see [`super::errors`]).
    pub confusion: BTreeMap<String, Confusion>,
    calibrations: BTreeMap<String, Calibration>,
}

impl LoadedSession {
    /// Reads a session folder and scores its stored hypotheses.
    pub fn open(dir: &Path) -> anyhow::Result<Self> {
        let session = Session::load(dir).with_context(|| format!("opening the session in {}", dir.display()))?;
        Ok(Self::from_session(dir.to_path_buf(), session))
    }

    /// Wraps a session already in memory.
    pub fn from_session(dir: PathBuf, session: Session) -> Self {
        let scored: Vec<(&Demonstration, Vec<crate::model::Segment>)> = session
            .demonstrations
            .iter()
            .filter_map(|d| d.hypothesis.as_ref().map(|h| (d, h.segments.clone())))
            .collect();
        let demos: Vec<&Demonstration> = scored.iter().map(|(d, _)| *d).collect();
        let hyps: Vec<Vec<crate::model::Segment>> = scored.into_iter().map(|(_, h)| h).collect();
        let eval = pipeline::score(&session, &demos, &hyps);
        let counts = session.demonstrations.iter().map(|d| eval.per_utterance.get(&d.id).copied()).collect();
        let mut errors: BTreeMap<String, Vec<ErrorRecord>> = BTreeMap::new();
        for e in eval.errors {
            errors.entry(e.utterance.clone()).or_default().push(e);
        }
        let calibrations = session.users.iter().map(|u| (u.id.clone(), session.calibration_for(&u.id))).collect();
        let confusion = confusions(&session);
        Self { dir, session, counts, errors, confusion, calibrations }
    }

    /// Re-scores the named demonstrations after their labels changed.
    pub fn rescore(&mut self, ids: &[&str]) {
        for id in ids {
            let Some(k) = self.session.demonstrations.iter().position(|d| d.id == *id) else { continue };
            let d = &self.session.demonstrations[k];
            self.errors.remove(*id);
            match &d.hypothesis {
                Some(h) => {
                    let eval = pipeline::score(&self.session, &[d], std::slice::from_ref(&h.segments));
                    self.counts[k] = eval.per_utterance.get(*id).copied();
                    if !eval.errors.is_empty() {
                        self.errors.insert(id.to_string(), eval.errors);
                    }
                }
                None => self.counts[k] = None,
            }
        }
        self.confusion = confusions(&self.session);
    }

    /// Recomputes everything derived from the session (after demonstrations
    /// were added or removed).
    pub fn rebuild(&mut self) {
        let profile = self.session.profile.clone();
        let session = std::mem::replace(&mut self.session, Session::new("", profile));
        *self = Self::from_session(std::mem::take(&mut self.dir), session);
    }

    /// The demonstration's split tag.
    pub fn split_tag(&self, id: &str) -> SplitTag {
        if self.session.split.train.iter().any(|x| x == id) {
            SplitTag::Train
        } else if self.session.split.test.iter().any(|x| x == id) {
            SplitTag::Test
        } else {
            SplitTag::None
        }
    }

    fn calibration(&self, user: &str) -> Calibration {
        self.calibrations.get(user).cloned().unwrap_or_else(|| self.session.calibration_for(user))
    }

    /// The calibrated joint angles (degrees) of one frame as a hand pose.
    pub fn pose_at(&self, demo: &Demonstration, frame: usize) -> HandPose {
        let profile = &self.session.profile;
        let cal = self.calibration(&demo.user);
        let mut pose = HandPose::flat();
        if let Some(raw) = demo.raw.frame(frame) {
            for dof in crate::data::Dof::ALL {
                let value = profile
                    .channel_of_dof(dof)
                    .and_then(|c| raw.get(c).and_then(|&r| cal.value(profile, c, r)))
                    .filter(|v| v.is_finite());
                if let Some(v) = value {
                    pose.set(dof, v);
                }
            }
        }
        pose
    }

    /// The calibrated values of profile channel `channel` over the whole
    /// demonstration, one per frame (NaN where a reading is missing or not
    /// finite), for the channel plots.
    pub fn channel_values(&self, demo: &Demonstration, channel: usize) -> Vec<f32> {
        self.channel_values_from(demo, channel, 0)
    }

    /// [`Self::channel_values`] of frames `from..` (a live recording's new frames).
    pub fn channel_values_from(&self, demo: &Demonstration, channel: usize, from: usize) -> Vec<f32> {
        let profile = &self.session.profile;
        let cal = self.calibration(&demo.user);
        (from..demo.raw.len())
            .map(|f| {
                demo.raw
                    .get(f, channel)
                    .and_then(|r| cal.value(profile, channel, r))
                    .filter(|v| v.is_finite())
                    .map_or(f32::NAN, |v| v as f32)
            })
            .collect()
    }

    /// The calibrated pad values of one frame, in the order of `skeleton`'s
    /// pads (every user's hand has the reference hand's pads, in its order).
    pub fn pads_at(&self, demo: &Demonstration, frame: usize, skeleton: &HandSkeleton) -> Vec<PadReading> {
        let profile = &self.session.profile;
        let cal = self.calibration(&demo.user);
        let raw = demo.raw.frame(frame);
        skeleton
            .pads
            .iter()
            .map(|anchor| {
                let channel = profile.channel_of_pad(&anchor.name);
                let value = channel
                    .and_then(|c| raw.and_then(|r| r.get(c)).and_then(|&x| cal.value(profile, c, x)))
                    .map(|v| v as f32);
                let masked = channel.is_some_and(|c| self.session.mask.masks_index(profile, c));
                PadReading { value, masked }
            })
            .collect()
    }
}

/// Per model set, the confusion matrix of the demonstrations whose stored
/// hypothesis is that set's.
fn confusions(session: &Session) -> BTreeMap<String, Confusion> {
    let mut by_set: BTreeMap<&str, (Vec<&Demonstration>, Vec<Vec<crate::model::Segment>>)> = BTreeMap::new();
    for d in &session.demonstrations {
        if let Some(h) = &d.hypothesis {
            let entry = by_set.entry(h.model_set.as_str()).or_default();
            entry.0.push(d);
            entry.1.push(h.segments.clone());
        }
    }
    by_set
        .into_iter()
        .map(|(name, (demos, hyps))| (name.to_string(), pipeline::score(session, &demos, &hyps).confusion))
        .collect()
}
