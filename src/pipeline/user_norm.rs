//! Per-user mean normalisation of the hand angles: each user's mean posture
//! over their recordings is moved onto the training users' mean, as HTK
//! normalises cepstral means per speaker (HCompV `-c` with a speaker mask
//! `-k`, HTKBook 5.4 "Cepstral Mean Normalisation").
//!
//! Why: hands differ. The thesis saw "different user hand shapes, which cause
//! a constant bias in the input features" (6.3); a real no-pad glove had
//! users 20-30 degrees apart per joint, and on the simulated bend-sensor glove
//! with such users leave-users-out accuracy fell from 79.2 % (alike hands) to
//! 15.8 %. A constant offset per user and joint is what a mean removes. Only
//! the hand angles (the `Ang` block) are shifted: their deltas have no offset
//! and contact readings are relative to their baselines already.
//!
//! A user's mean from few recordings also holds their grasp mix, so the
//! offset is shrunk towards none by `T / (T + SHRINK_S)` where `T` is the
//! recorded time it was estimated from.

use std::collections::BTreeMap;

use anyhow::Result;
use serde::{Deserialize, Serialize};

use crate::data::{extract, Demonstration, FeatureBlock, Session};
use crate::model::ObsMatrix;

use super::TrainSpec;

/// An offset estimated from this many seconds of recording counts half.
pub const SHRINK_S: f64 = 10.0;

/// The normalisation a model set was trained with: empty until fitted at
/// training ([`UserNorm::fit`]).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct UserNorm {
    /// The feature dimensions shifted (the hand angles').
    pub dims: Vec<usize>,
    /// The training users' mean over those dimensions (each user counts once).
    pub target: Vec<f64>,
    /// Per training user, the offset subtracted from their frames.
    pub offsets: BTreeMap<String, Vec<f64>>,
}

/// A user's frame sum over the normalised dimensions and the time it covers.
struct UserStats {
    sum: Vec<f64>,
    frames: usize,
    seconds: f64,
}

impl UserNorm {
    /// Whether it has been fitted (a spec asks for normalisation with an empty one).
    pub fn is_fitted(&self) -> bool {
        !self.target.is_empty()
    }

    /// Fits the normalisation on training demonstrations: each user's mean
    /// over their frames, the mean of those means, and per user the
    /// (shrunk) difference. `spec` gives the features.
    pub fn fit(session: &Session, train: &[&Demonstration], spec: &TrainSpec) -> Result<Self> {
        let dims = angle_dims(session, spec);
        let mut stats: BTreeMap<String, UserStats> = BTreeMap::new();
        for d in train {
            let obs = unnormalised(session, d, spec)?;
            let s = stats.entry(d.user.clone()).or_insert_with(|| UserStats {
                sum: vec![0.0; dims.len()],
                frames: 0,
                seconds: 0.0,
            });
            add(s, &obs, &dims, d);
        }
        let means: BTreeMap<&String, Vec<f64>> =
            stats.iter().filter(|(_, s)| s.frames > 0).map(|(u, s)| (u, mean(s))).collect();
        let mut target = vec![0.0; dims.len()];
        for m in means.values() {
            for (t, v) in target.iter_mut().zip(m) {
                *t += v / means.len() as f64;
            }
        }
        let offsets = means.iter().map(|(u, m)| ((*u).clone(), shrunk(m, &target, stats[*u].seconds))).collect();
        Ok(Self { dims, target, offsets })
    }

    /// The offset of `user`: the training one, or estimated from every
    /// demonstration of that user in the session (a user the models never
    /// saw: no labels needed, only their recordings).
    pub fn offset_for(&self, session: &Session, user: &str, spec: &TrainSpec) -> Result<Vec<f64>> {
        if let Some(o) = self.offsets.get(user) {
            return Ok(o.clone());
        }
        let mut s = UserStats { sum: vec![0.0; self.dims.len()], frames: 0, seconds: 0.0 };
        for d in session.demonstrations.iter().filter(|d| d.user == user) {
            let obs = unnormalised(session, d, spec)?;
            add(&mut s, &obs, &self.dims, d);
        }
        if s.frames == 0 {
            return Ok(vec![0.0; self.dims.len()]);
        }
        Ok(shrunk(&mean(&s), &self.target, s.seconds))
    }

    /// Shifts the normalised dimensions of every frame by `-offset`.
    pub fn apply(&self, obs: &mut ObsMatrix, offset: &[f64]) {
        let dim = obs.dim();
        if self.dims.iter().any(|&k| k >= dim) {
            return;
        }
        for t in 0..obs.len() {
            let f = obs.frame_mut(t);
            for (&k, o) in self.dims.iter().zip(offset) {
                f[k] -= o;
            }
        }
    }

    /// Adds the offsets of the users of `demos` that it has none for, so that
    /// recognising many demonstrations of a new user estimates their offset once.
    pub fn complete_for(&self, session: &Session, demos: &[&Demonstration], spec: &TrainSpec) -> Result<Self> {
        let mut out = self.clone();
        for d in demos {
            if !out.offsets.contains_key(&d.user) {
                let o = self.offset_for(session, &d.user, spec)?;
                out.offsets.insert(d.user.clone(), o);
            }
        }
        Ok(out)
    }

    /// One line for a training report: what was normalised and by how much.
    pub fn note(&self) -> String {
        let largest = self.offsets.values().flatten().fold(0.0_f64, |m, v| m.max(v.abs()));
        let users = match self.offsets.len() {
            1 => "the training user's mean".to_string(),
            n => format!("the {n} training users' mean"),
        };
        format!(
            "hand angles normalised per user: each user's mean posture moved onto {users} (offsets up to \
             {largest:.1} deg; a new user's offset is estimated from their recordings)"
        )
    }
}

/// A spec that recognises `demos` with the offsets of their users filled in
/// (see [`UserNorm::complete_for`]); the spec itself when it normalises nothing.
pub fn spec_for(session: &Session, spec: &TrainSpec, demos: &[&Demonstration]) -> Result<TrainSpec> {
    let mut out = spec.clone();
    if let Some(n) = spec.user_norm.as_ref().filter(|n| n.is_fitted()) {
        out.user_norm = Some(n.complete_for(session, demos, spec)?);
    }
    Ok(out)
}

/// The dimensions of the `Ang` block in the spec's feature vectors.
fn angle_dims(session: &Session, spec: &TrainSpec) -> Vec<usize> {
    let profile = &session.profile;
    let mask = spec.mask.as_ref().unwrap_or(&session.mask);
    let angles = profile.used_angle_channels().into_iter().filter(|&i| !mask.masks_index(profile, i)).count();
    let pads = profile.pad_channels().into_iter().filter(|&i| !mask.masks_index(profile, i)).count();
    let mut at = 0;
    let mut dims = Vec::new();
    for b in &spec.features.blocks {
        let size = match b {
            FeatureBlock::Ang | FeatureBlock::AngDiff => angles,
            FeatureBlock::Tac => pads,
            FeatureBlock::TacMax => 1,
        };
        if *b == FeatureBlock::Ang {
            dims.extend(at..at + size);
        }
        at += size;
    }
    dims
}

/// The features without the normalisation.
fn unnormalised(session: &Session, demo: &Demonstration, spec: &TrainSpec) -> Result<ObsMatrix> {
    let mask = spec.mask.as_ref().unwrap_or(&session.mask);
    let cal = session.calibration_for(&demo.user);
    Ok(extract(demo, &session.profile, &cal, mask, &spec.features)?.obs)
}

fn add(s: &mut UserStats, obs: &ObsMatrix, dims: &[usize], d: &Demonstration) {
    for f in obs.frames() {
        for (acc, &k) in s.sum.iter_mut().zip(dims) {
            *acc += f.get(k).copied().unwrap_or(0.0);
        }
    }
    s.frames += obs.len();
    s.seconds += d.duration().max(0.0);
}

fn mean(s: &UserStats) -> Vec<f64> {
    s.sum.iter().map(|v| v / s.frames.max(1) as f64).collect()
}

fn shrunk(mean: &[f64], target: &[f64], seconds: f64) -> Vec<f64> {
    let w = seconds / (seconds + SHRINK_S);
    mean.iter().zip(target).map(|(m, t)| (m - t) * w).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::FeatureSet;
    use crate::sim::{simulate_session, CorpusConfig, GloveArtefacts};

    fn session() -> Session {
        let art = GloveArtefacts { user_joint_offset_deg: Some((20.0, 30.0)), ..GloveArtefacts::none() };
        simulate_session(
            &CorpusConfig { demos_per_user: 6, train_per_user: 6, artefacts: art, ..CorpusConfig::small(7) },
            "norm",
        )
        .expect("simulates")
    }

    #[test]
    fn users_twenty_degrees_apart_end_up_within_a_few_degrees() {
        let s = session();
        let mut spec = TrainSpec::with_features(FeatureSet::AngTac);
        let all: Vec<&Demonstration> = s.demonstrations.iter().collect();
        let norm = UserNorm::fit(&s, &all, &spec).expect("fits");
        assert_eq!(norm.offsets.len(), 2);
        // Only the angles: 16 of the Ang+Tac vector's dimensions.
        assert_eq!(norm.dims, (0..16).collect::<Vec<_>>());
        let raw_gap = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
        let users: Vec<String> = norm.offsets.keys().cloned().collect();
        let means = |spec: &TrainSpec, u: &str| -> Vec<f64> {
            let mut sum = vec![0.0; 16];
            let mut n = 0;
            for d in s.demonstrations.iter().filter(|d| d.user == u) {
                let o = super::super::features_of(&s, d, spec).expect("features");
                for f in o.frames() {
                    for k in 0..16 {
                        sum[k] += f[k];
                    }
                }
                n += o.len();
            }
            sum.iter().map(|v| v / n as f64).collect()
        };
        let before = raw_gap(&means(&spec, &users[0]), &means(&spec, &users[1]));
        spec.user_norm = Some(norm);
        let after = raw_gap(&means(&spec, &users[0]), &means(&spec, &users[1]));
        assert!(before > 20.0, "the users differ by {before:.1} deg before");
        assert!(after < 0.25 * before, "{after:.1} deg after, {before:.1} before");
    }

    #[test]
    fn a_user_the_models_never_saw_gets_an_offset_from_their_recordings() {
        let s = session();
        let spec = TrainSpec::with_features(FeatureSet::Ang);
        let (u1, u2) = (&s.users[0].id, &s.users[1].id);
        let first: Vec<&Demonstration> = s.demonstrations.iter().filter(|d| &d.user == u1).collect();
        let norm = UserNorm::fit(&s, &first, &spec).expect("fits");
        // One training user: their own offset is none.
        assert!(norm.offsets[u1].iter().all(|v| v.abs() < 1e-9));
        let other = norm.offset_for(&s, u2, &spec).expect("offset");
        assert!(other.iter().any(|v| v.abs() > 10.0), "{other:?}");
        // Nobody: no offset.
        assert!(norm.offset_for(&s, "nobody", &spec).expect("offset").iter().all(|v| *v == 0.0));
        let demos: Vec<&Demonstration> = s.demonstrations.iter().collect();
        assert_eq!(norm.complete_for(&s, &demos, &spec).expect("completes").offsets[u2], other);
    }
}
