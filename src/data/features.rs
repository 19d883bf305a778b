//! The feature pipeline: raw frames -> calibrated values -> observation matrix.
//!
//! Blocks (thesis 4.4.1):
//! - **Ang**: the calibrated angles of the profile's used angle channels (16
//!   for the CyberGlove; wrist pitch/yaw excluded), minus masked channels.
//! - **AngDiff**: HTK-style regression deltas of the Ang block over a window Θ:
//!   `d_t = Σ_{θ=1..Θ} θ (c_{t+θ} − c_{t−θ}) / (2 Σ θ²)`, edge frames replicated.
//!   Deltas are per *frame as recorded* (degrees per frame), not per second; see
//!   [`super::demonstration`] for why skipped frames are left as they are.
//!   They are computed within each run of frames between gaps
//!   ([`super::timing::contiguous_runs`]), edges replicated at a gap as at the
//!   ends, so a gap is missing time, not a ramp.
//! - **Tac**: the normalised (0..1) unmasked tactile pads.
//! - **TacMax**: the maximum over the unmasked pads of the frame (0 when all are masked).
//!
//! The thesis's four configurations are [`FeatureSet`] presets. Its "Tac"
//! column includes the tactile maximum (table 5.1 caption), so `Tac` = Tac + TacMax.

use serde::{Deserialize, Serialize};

use crate::model::ObsMatrix;

use super::calibration::Calibration;
use super::demonstration::Demonstration;
use super::error::{DataError, DataResult};
use super::profile::{DeviceProfile, SensorMask};

/// One block of features.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum FeatureBlock {
    /// Calibrated joint angles.
    Ang,
    /// Regression deltas of the joint angles.
    AngDiff,
    /// Tactile pad values.
    Tac,
    /// The maximum tactile value of the frame.
    TacMax,
}

/// The thesis's feature configurations (tables 5.1 and 5.2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum FeatureSet {
    /// Joint angles only.
    Ang,
    /// Tactile pads and their maximum.
    Tac,
    /// Angles, pads and the maximum.
    AngTac,
    /// Angles, their deltas, pads and the maximum.
    AngAngDiffTac,
    /// Angles and their deltas: for gloves without tactile sensors (not a
    /// thesis preset).
    AngAngDiff,
}

impl FeatureSet {
    /// The thesis's four presets.
    pub const ALL: [FeatureSet; 4] = [FeatureSet::Ang, FeatureSet::Tac, FeatureSet::AngTac, FeatureSet::AngAngDiffTac];

    /// The blocks of the preset.
    pub fn blocks(self) -> Vec<FeatureBlock> {
        use FeatureBlock::*;
        match self {
            FeatureSet::Ang => vec![Ang],
            FeatureSet::Tac => vec![Tac, TacMax],
            FeatureSet::AngTac => vec![Ang, Tac, TacMax],
            FeatureSet::AngAngDiffTac => vec![Ang, AngDiff, Tac, TacMax],
            FeatureSet::AngAngDiff => vec![Ang, AngDiff],
        }
    }

    /// The pipeline configuration of the preset with the default delta window.
    pub fn config(self) -> FeatureConfig {
        FeatureConfig { blocks: self.blocks(), delta_window: DEFAULT_DELTA_WINDOW, pad_baseline: false }
    }

    /// The name used in tables ("Ang+Tac"...).
    pub fn label(self) -> &'static str {
        match self {
            FeatureSet::Ang => "Ang",
            FeatureSet::Tac => "Tac",
            FeatureSet::AngTac => "Ang+Tac",
            FeatureSet::AngAngDiffTac => "Ang+AngDiff+Tac",
            FeatureSet::AngAngDiff => "Ang+AngDiff",
        }
    }
}

/// HTK's default DELTAWINDOW is 2 frames.
pub const DEFAULT_DELTA_WINDOW: usize = 2;

/// Which blocks to compute, in output order, and the delta window Θ.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct FeatureConfig {
    /// The blocks, concatenated in this order.
    pub blocks: Vec<FeatureBlock>,
    /// Θ of the regression deltas (at least 1).
    pub delta_window: usize,
    /// Contact readings relative to each pad's rest level in the recording
    /// (estimated from its quiet part, as contact detection does): `(x - b) /
    /// (1 - b)`, at least 0. A pad pressed by the glove itself rests at 10-30 %
    /// of its range, differently per user and per donning; without this a
    /// new user's resting pads read as light contacts. The thesis's features
    /// (and model sets stored without this field) use the readings as they are.
    #[serde(default)]
    pub pad_baseline: bool,
}

/// An observation matrix with a name per dimension.
#[derive(Debug, Clone, PartialEq)]
pub struct Features {
    /// The feature vectors.
    pub obs: ObsMatrix,
    /// One name per dimension ("index_mpj", "d_index_mpj", "tac_thumb_tip", "tac_max").
    pub names: Vec<String>,
}

/// The names of the dimensions a configuration produces, without computing them.
pub fn feature_names(config: &FeatureConfig, profile: &DeviceProfile, mask: &SensorMask) -> Vec<String> {
    let ang = unmasked(profile.used_angle_channels(), profile, mask);
    let pads = unmasked(profile.pad_channels(), profile, mask);
    let mut names = Vec::new();
    for b in &config.blocks {
        match b {
            FeatureBlock::Ang => names.extend(ang.iter().map(|&i| profile.channels[i].name.clone())),
            FeatureBlock::AngDiff => names.extend(ang.iter().map(|&i| format!("d_{}", profile.channels[i].name))),
            FeatureBlock::Tac => names.extend(pads.iter().map(|&i| profile.channels[i].name.clone())),
            FeatureBlock::TacMax => names.push("tac_max".into()),
        }
    }
    names
}

/// The feature dimensions that channel `channel` feeds under `config` (its
/// angle and that angle's delta, or its pad), in [`feature_names`]' layout;
/// empty for a channel the features do not use. TacMax is not counted: it is
/// the maximum over the pads, taken relative to each pad's rest level, so a
/// sensor stuck at one reading adds nothing to it.
pub fn channel_feature_dims(
    config: &FeatureConfig,
    profile: &DeviceProfile,
    mask: &SensorMask,
    channel: usize,
) -> Vec<usize> {
    let ang = unmasked(profile.used_angle_channels(), profile, mask);
    let pads = unmasked(profile.pad_channels(), profile, mask);
    let mut at = 0;
    let mut dims = Vec::new();
    for b in &config.blocks {
        let block: &[usize] = match b {
            FeatureBlock::Ang | FeatureBlock::AngDiff => &ang,
            FeatureBlock::Tac => &pads,
            FeatureBlock::TacMax => {
                at += 1;
                continue;
            }
        };
        if let Some(k) = block.iter().position(|&i| i == channel) {
            dims.push(at + k);
        }
        at += block.len();
    }
    dims
}

fn unmasked(indices: Vec<usize>, profile: &DeviceProfile, mask: &SensorMask) -> Vec<usize> {
    indices.into_iter().filter(|&i| !mask.masks_index(profile, i)).collect()
}

/// Computes the features of a demonstration. Refuses NaN/inf in the raw data
/// (naming frame and channel), shape mismatches, and empty configurations.
pub fn extract(
    demo: &Demonstration,
    profile: &DeviceProfile,
    calibration: &Calibration,
    mask: &SensorMask,
    config: &FeatureConfig,
) -> DataResult<Features> {
    let place = || format!("features of demonstration {:?}", demo.id);
    if config.blocks.is_empty() {
        return Err(DataError::invalid(place(), "the feature configuration has no blocks"));
    }
    if config.delta_window == 0 && config.blocks.contains(&FeatureBlock::AngDiff) {
        return Err(DataError::invalid(place(), "the AngDiff window must be at least 1 frame"));
    }
    demo.validate(Some(profile.channel_count()))?;
    calibration.check(profile)?;
    let frames = demo.raw.len();
    if frames == 0 {
        return Err(DataError::invalid(place(), "the demonstration has no frames"));
    }
    let nc = demo.raw.channels;
    if let Some(i) = demo.raw.data.iter().position(|v| !v.is_finite()) {
        return Err(DataError::NonFinite {
            place: format!("demonstration {:?}", demo.id),
            frame: i / nc,
            channel: profile.channels[i % nc].name.clone(),
            value: demo.raw.data[i],
        });
    }
    let ang = unmasked(profile.used_angle_channels(), profile, mask);
    let pads = unmasked(profile.pad_channels(), profile, mask);
    let calibrated = |t: usize, c: usize| calibration.value(profile, c, demo.raw.data[t * nc + c]).unwrap_or(0.0);

    // Angles for all frames first: deltas need the neighbours.
    let angles: Vec<f64> =
        (0..frames).flat_map(|t| ang.iter().map(move |&c| (t, c))).map(|(t, c)| calibrated(t, c)).collect();
    let deltas = if config.blocks.contains(&FeatureBlock::AngDiff) {
        // Within each run between gaps: a delta across a gap would be a ramp
        // between two postures the stream never showed.
        let mut d = Vec::with_capacity(angles.len());
        for run in super::timing::contiguous_runs(&demo.timestamps) {
            let n = ang.len();
            d.extend(regression_deltas(&angles[run.start * n..run.end * n], n, config.delta_window));
        }
        d
    } else {
        Vec::new()
    };
    // Per pad: its rest level in this recording, subtracted when asked for.
    let rests: Vec<Option<f64>> = if config.pad_baseline {
        pads.iter()
            .map(|&c| {
                let v: Vec<f64> = (0..frames).map(|t| calibrated(t, c)).collect();
                super::contacts::recording_rest_level(&v, &demo.timestamps)
                    .map(|l| l.baseline)
                    .filter(|b| b.is_finite() && *b < 0.95)
            })
            .collect()
    } else {
        vec![None; pads.len()]
    };
    let tac = |t: usize, k: usize, c: usize| {
        let x = calibrated(t, c);
        match rests[k] {
            Some(b) => ((x - b) / (1.0 - b)).max(0.0),
            None => x,
        }
    };
    let names = feature_names(config, profile, mask);
    let dim = names.len();
    if dim == 0 {
        return Err(DataError::invalid(place(), "every channel of the configuration is masked"));
    }
    let mut data = Vec::with_capacity(dim * frames);
    for t in 0..frames {
        let a = &angles[t * ang.len()..(t + 1) * ang.len()];
        for b in &config.blocks {
            match b {
                FeatureBlock::Ang => data.extend_from_slice(a),
                FeatureBlock::AngDiff => data.extend_from_slice(&deltas[t * ang.len()..(t + 1) * ang.len()]),
                FeatureBlock::Tac => data.extend(pads.iter().enumerate().map(|(k, &c)| tac(t, k, c))),
                FeatureBlock::TacMax => {
                    data.push(pads.iter().enumerate().map(|(k, &c)| tac(t, k, c)).fold(0.0, f64::max))
                }
            }
        }
    }
    let obs = ObsMatrix::from_flat(dim, data).ok_or_else(|| DataError::invalid(place(), "feature shape mismatch"))?;
    if let Some((frame, d)) = obs.first_non_finite() {
        return Err(DataError::NonFinite {
            place: place(),
            frame,
            channel: names[d].clone(),
            value: obs.frame(frame)[d],
        });
    }
    Ok(Features { obs, names })
}

/// HTK regression deltas of a frame-major matrix with `dim` columns, window
/// `theta`, replicating the first and last frames beyond the edges.
pub fn regression_deltas(values: &[f64], dim: usize, theta: usize) -> Vec<f64> {
    if dim == 0 || theta == 0 {
        return vec![0.0; values.len()];
    }
    let frames = values.len() / dim;
    if frames == 0 {
        return Vec::new();
    }
    let denom: f64 = 2.0 * (1..=theta).map(|k| (k * k) as f64).sum::<f64>();
    let at = |t: isize, d: usize| values[(t.clamp(0, frames as isize - 1) as usize) * dim + d];
    let mut out = vec![0.0; frames * dim];
    for t in 0..frames as isize {
        for d in 0..dim {
            let num: f64 = (1..=theta as isize).map(|k| k as f64 * (at(t + k, d) - at(t - k, d))).sum();
            out[t as usize * dim + d] = num / denom;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deltas_of_a_ramp_are_its_slope_away_from_the_edges() {
        let vals: Vec<f64> = (0..20).map(|t| 3.0 + 0.5 * t as f64).collect();
        for theta in 1..=3 {
            let d = regression_deltas(&vals, 1, theta);
            for (t, v) in d.iter().enumerate().take(20 - theta).skip(theta) {
                assert!((v - 0.5).abs() < 1e-12, "theta {theta} t {t}: {v}");
            }
            // Replicated edges shrink the slope but keep its sign.
            assert!(d[0] > 0.0 && d[0] < 0.5);
        }
    }

    #[test]
    fn preset_dimensions_follow_the_mask() {
        let p = DeviceProfile::cyberglove18_tactile16();
        let none = SensorMask::none();
        let dims: Vec<usize> = FeatureSet::ALL.iter().map(|s| feature_names(&s.config(), &p, &none).len()).collect();
        assert_eq!(dims, vec![16, 17, 33, 49]);
        let thesis = SensorMask::thesis();
        let dims: Vec<usize> = FeatureSet::ALL.iter().map(|s| feature_names(&s.config(), &p, &thesis).len()).collect();
        assert_eq!(dims, vec![16, 9, 25, 41]);
    }
}
