//! The default recipe: choices a new user should not have to make by hand,
//! taken from the data and printed with their reason.
//!
//! - **Features follow the glove**: angles, their deltas, the pads and their
//!   maximum (Ang+AngDiff+Tac) where the profile has unmasked tactile or
//!   pressure channels; angles and their deltas where it has none (a constant
//!   TacMax would only add a dead dimension). The deltas tell a held posture
//!   from a hand passing through it: on the simulated thesis corpus they took
//!   the default recipe from 94.9 % to 97.3 %, and one fingertip glove's
//!   recordings of one grasp each from 91.1 % to 95.6 %.
//! - **Initialisation follows the labels**: where training demonstrations
//!   have time-aligned reference labels (hand-corrected, or from contacts at
//!   import), models start from them (HInit, HRest) and are then refined by
//!   embedded Baum-Welch; where they have none but the glove has pressure
//!   sensors, segments are made from the contacts in memory for the same
//!   start; only otherwise do they start flat. On a real glove the flat start
//!   placed grasp starts a median 2.2 s from the truth, starting from contact
//!   labels 20 ms.
//!
//! The simulator's ground truth is never used here: a real recording has none.

use crate::data::contacts::{reference_with_report, ContactParams};
use crate::data::{Demonstration, FeatureSet, SensorMask, Session};
use crate::model::Segment;

use super::{InitMode, TrainSpec};

/// The feature preset for a glove: Ang+AngDiff+Tac with unmasked pad
/// channels, else Ang+AngDiff. Returns the preset and why.
pub fn features_for(session: &Session, mask: &SensorMask) -> (FeatureSet, String) {
    let profile = &session.profile;
    let pads = profile.pad_channels().into_iter().filter(|&i| !mask.masks_index(profile, i)).count();
    let angles = profile.used_angle_channels().into_iter().filter(|&i| !mask.masks_index(profile, i)).count();
    if pads > 0 && angles > 0 {
        (
            FeatureSet::AngAngDiffTac,
            format!("features Ang+AngDiff+Tac: {angles} angle and {pads} tactile channels in the profile"),
        )
    } else if pads > 0 {
        (FeatureSet::Tac, format!("features Tac: {pads} tactile channels and no angle channel in the profile"))
    } else {
        (
            FeatureSet::AngAngDiff,
            format!("features Ang+AngDiff: {angles} angle channels and no tactile channel in the profile"),
        )
    }
}

/// `grasplab train`'s recipe without options, for a feature preset (usually
/// [`features_for`]'s) and the mask to store with the models: initialisation
/// from the data ([`resolve_start`]), GARBAGE's states set apart by k-means,
/// states and mixtures chosen on held-out training demonstrations
/// ([`super::shape`]), the grammar built from the trained classes, the
/// insertion penalty tuned on the whole training split.
pub fn default_spec(features: FeatureSet, mask: SensorMask) -> TrainSpec {
    let mut spec = TrainSpec::with_features(features);
    // Contact readings relative to each pad's rest level in the recording:
    // rest readings differ per user and per donning.
    spec.features.pad_baseline = true;
    spec.grammar = String::new();
    spec.init = InitMode::Auto;
    spec.shapes = Some(super::shape::ShapeSearch::default());
    // A flat start sets GARBAGE's states apart (k-means of its aligned frames
    // after 4 passes), which HCompV and HERest leave identical.
    spec.symmetry = crate::model::train::SymmetryBreak::default();
    // Choosing the penalty on the whole training split: on 32 demonstrations
    // the choice swung between -400 and -800 with the subset.
    spec.tuning_demos = usize::MAX;
    // Hands differ by a constant offset per joint: each user's mean posture
    // is moved onto the training users' mean (fitted at training).
    spec.user_norm = Some(super::user_norm::UserNorm::default());
    // Grasp starts where the contact sensors say the hand touched the object.
    spec.snap_to_contacts = true;
    // The mask travels with the model set, so a later change of the
    // session's mask does not change what these models read.
    spec.mask = Some(mask);
    spec
}

/// [`default_spec`] with the features [`features_for`] chooses for the
/// session's glove under `mask`; returns the spec and why those features.
pub fn default_spec_for(session: &Session, mask: SensorMask) -> (TrainSpec, String) {
    let (features, why) = features_for(session, &mask);
    (default_spec(features, mask), why)
}

/// Where the time-aligned segments of a bootstrap come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LabelSource {
    /// No segments: a flat start.
    None,
    /// The demonstrations' reference labels (the simulator's ground truth
    /// where there is none: only when asked for with `InitMode::Bootstrap`).
    ReferenceOrTruth,
    /// The reference labels only.
    Reference,
    /// Segments made from the tactile contacts, or the reference labels
    /// where a demonstration has them.
    Contacts,
    /// Segments of a forced alignment (HVite -a) with models trained first:
    /// made when the labels above miss some models (see
    /// `pipeline::realigned_start`).
    Realigned,
}

/// How a training run starts: the resolved mode, the segments per training
/// demonstration, and a line saying what was chosen and why.
#[derive(Debug, Clone)]
pub struct Start {
    /// Flat or bootstrap.
    pub mode: InitMode,
    /// Where the segments come from.
    pub source: LabelSource,
    /// Segments per training demonstration, for [`LabelSource::Contacts`]
    /// and [`LabelSource::Realigned`].
    pub made: Vec<Option<Vec<Segment>>>,
    /// What was chosen and why.
    pub note: String,
    /// Notes for the training report (what a realignment did).
    pub notes: Vec<String>,
}

impl Start {
    /// The segments of training demonstration `k` for the bootstrap.
    pub fn segments<'a>(&'a self, k: usize, d: &'a Demonstration) -> Option<&'a [Segment]> {
        match self.source {
            LabelSource::None => None,
            LabelSource::ReferenceOrTruth => super::aligned_segments(d),
            LabelSource::Reference => d.reference.as_deref(),
            LabelSource::Contacts | LabelSource::Realigned => self.made.get(k).and_then(|s| s.as_deref()),
        }
    }
}

/// Reference labels on at least this share of the training demonstrations
/// are used alone; with fewer, the others get segments from their contacts.
const MIN_LABELLED_SHARE: f64 = 0.5;

/// A bootstrap from labels of mixed origin needs segments for at least this
/// share of the training demonstrations (and two of them): the rest take part
/// in the embedded passes, and models the labels miss (a grasp no contact
/// sensor sees) start from a flat-start training (`pipeline::realigned_start`).
/// On the simulated fingertip glove with a gappy driver, contacts labelled 12
/// of 30 training recordings (the adduction grasp touches no fingertip): at
/// the old rule (half) the whole set started flat.
const MIN_MIXED_SHARE: f64 = 0.25;

/// Resolves the spec's initialisation for these training demonstrations.
pub fn resolve_start(session: &Session, train: &[&Demonstration], spec: &TrainSpec) -> Start {
    let n = train.len().max(1);
    let flat = |note: String| Start {
        mode: InitMode::Flat,
        source: LabelSource::None,
        made: Vec::new(),
        note,
        notes: Vec::new(),
    };
    match spec.init {
        InitMode::Flat => flat("flat start from transcriptions".into()),
        InitMode::Bootstrap => Start {
            mode: InitMode::Bootstrap,
            source: LabelSource::ReferenceOrTruth,
            made: Vec::new(),
            note: "bootstrap from the time-aligned labels (HInit, HRest), then embedded Baum-Welch".into(),
            notes: Vec::new(),
        },
        InitMode::Auto => {
            let with_ref = train.iter().filter(|d| d.reference.is_some()).count();
            if with_ref as f64 / n as f64 >= MIN_LABELLED_SHARE {
                return Start {
                    mode: InitMode::Bootstrap,
                    source: LabelSource::Reference,
                    made: Vec::new(),
                    note: format!(
                        "bootstrap from the reference labels of {with_ref} of {} training demonstrations \
                         (HInit, HRest), then embedded Baum-Welch",
                        train.len()
                    ),
                    notes: Vec::new(),
                };
            }
            let mask = spec.mask.as_ref().unwrap_or(&session.mask);
            let params = ContactParams::default();
            let mut why_not: std::collections::BTreeMap<String, usize> = std::collections::BTreeMap::new();
            let has_pads = !session.profile.pad_channels().is_empty();
            // Per demonstration: its reference labels; else its contacts.
            // The hand's holds ([`crate::data::motion`]) could label grasps
            // on a glove without contact sensors, or those the contacts
            // missed, but measured they did worse than the flat start and
            // the realignment: on the bend-sensor glove's new users 85.0 %
            // against 91.7 % (holds cover the still posture only, and the
            // closing motion is what tells grasps apart across hands), on
            // the thesis corpus 85.4 % against 94.9 %. They place grasp
            // starts after recognition instead ([`super::snap`]).
            let made: Vec<Option<Vec<Segment>>> = train
                .iter()
                .map(|d| {
                    if let Some(r) = &d.reference {
                        return Some(r.clone());
                    }
                    if !has_pads {
                        return None;
                    }
                    let labels = reference_with_report(
                        &d.raw,
                        &d.timestamps,
                        &d.transcription,
                        &session.profile,
                        mask,
                        &session.inventory,
                        &params,
                    )
                    .segments
                    .map_err(|e| e.to_string());
                    match labels {
                        Ok(s) => Some(s),
                        Err(e) => {
                            *why_not.entry(e).or_default() += 1;
                            None
                        }
                    }
                })
                .collect();
            let labelled = made.iter().filter(|s| s.is_some()).count() - with_ref;
            let reasons = if why_not.is_empty() {
                String::new()
            } else {
                let mut v: Vec<(String, usize)> = why_not.into_iter().collect();
                v.sort_by(|a, b| b.1.cmp(&a.1));
                let shown: Vec<String> = v.iter().take(3).map(|(w, n)| format!("{n}x {w}")).collect();
                format!(" (not labelled: {})", shown.join("; "))
            };
            let total = labelled + with_ref;
            if total >= 2 && total as f64 / n as f64 >= MIN_MIXED_SHARE {
                let refs = if with_ref == 0 {
                    "no reference labels".to_string()
                } else {
                    format!("and the reference labels of {with_ref}")
                };
                Start {
                    mode: InitMode::Bootstrap,
                    source: LabelSource::Contacts,
                    made,
                    note: format!(
                        "bootstrap from segments made from the tactile contacts of {labelled} of {} training \
                         demonstrations{reasons} ({refs}; HInit, HRest), then embedded Baum-Welch",
                        train.len()
                    ),
                    notes: Vec::new(),
                }
            } else if !has_pads {
                flat(format!(
                    "flat start from transcriptions: {with_ref} of {} training demonstrations have reference labels \
                     and the glove has no tactile channels to make them from",
                    train.len()
                ))
            } else {
                flat(format!(
                    "flat start from transcriptions: {with_ref} of {} training demonstrations have reference labels \
                     and contacts labelled only {labelled}{reasons}",
                    train.len()
                ))
            }
        }
    }
}
