//! Grasp holds found from the hand's motion: where a glove has no contact
//! sensors, recognised grasp starts move to the onset of a hold
//! (`pipeline::snap`). (Labelling grasps from holds for the bootstrap was
//! measured and left out: see `pipeline::recipe::resolve_start`.)
//!
//! A grasp's hold is the hand standing still in a posture away from its rest
//! posture: the fingers close on the object (motion), stay (the hold), and
//! open again (the release, motion). A pause at rest is still too, but in the
//! rest posture; that tells the two apart. Every threshold is relative to
//! the recording itself (its own speeds and distances), so a glove's units,
//! gains and noise level do not matter:
//! - speed: the unmasked angle channels (in degrees, through each channel's
//!   gain) averaged over [`MotionParams::smooth_s`] around each frame, and the
//!   Euclidean change of that average across the window per second;
//! - still: speed below [`MotionParams::still_fraction`] of the recording's
//!   90th-percentile speed;
//! - away: distance of the averaged posture from the rest posture (the median of the first
//!   [`MotionParams::rest_s`]) above [`MotionParams::away_fraction`] of the
//!   95th-percentile distance;
//! - a hold: a run of still and away frames of at least
//!   [`MotionParams::min_hold_s`], runs closer than [`MotionParams::merge_s`]
//!   joined.

use super::demonstration::RawFrames;
use super::profile::{DeviceProfile, SensorMask, Unit};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// The settings of hold detection (see the module documentation).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MotionParams {
    /// Width of the moving average of the posture, seconds.
    pub smooth_s: f64,
    /// Still: speed below this fraction of the 90th-percentile speed.
    pub still_fraction: f64,
    /// Away from rest: distance above this fraction of the 95th-percentile
    /// distance (an adduction grip is close to the rest posture: 20 deg of
    /// the farthest grasp's 120 deg on the simulated bend-sensor glove).
    pub away_fraction: f64,
    /// The shortest hold, seconds.
    pub min_hold_s: f64,
    /// Holds closer than this are one, seconds.
    pub merge_s: f64,
    /// The rest posture is the median of the recording's first this many seconds.
    pub rest_s: f64,
}

impl Default for MotionParams {
    /// A hand holding an object moves at a few percent of its reaching
    /// speed (tremor, the glove's noise); 15 % leaves room for both. A
    /// grasp is held for a second or more in the thesis's protocol (5.1);
    /// 0.3 s keeps short ones. A hold's posture is at least an eighth of the
    /// way to the farthest posture of the recording.
    fn default() -> Self {
        Self { smooth_s: 0.15, still_fraction: 0.15, away_fraction: 0.12, min_hold_s: 0.3, merge_s: 0.2, rest_s: 0.3 }
    }
}

/// Why no holds could be found or matched.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum MotionError {
    /// Fewer than three frames, or timestamps that do not fit the frames.
    #[error("the recording is too short or its timestamps do not fit its frames")]
    TooShort,
    /// The profile has no unmasked angle channel.
    #[error("no unmasked angle channels to follow the hand's motion")]
    NoAngles,
    /// The hand never moved.
    #[error("the hand does not move in this recording")]
    NoMotion,
}

/// A hold found, in frames (inclusive) and recorded seconds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Hold {
    /// Its first frame.
    pub first: usize,
    /// Its last frame.
    pub last: usize,
    /// Timestamp of the first frame.
    pub start_s: f64,
    /// Timestamp of the last frame.
    pub end_s: f64,
    /// Its duration times its mean distance from rest (degrees x seconds):
    /// how clearly it is a hold.
    pub strength: f64,
}

/// The `q`-quantile of the finite values (nearest rank); `None` when there are none.
fn quantile(values: &[f64], q: f64) -> Option<f64> {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let k = ((v.len() - 1) as f64 * q).round() as usize;
    v.get(k).copied()
}

/// The unmasked angle channels of a recording in degrees, frame by frame.
fn postures(raw: &RawFrames, profile: &DeviceProfile, mask: &SensorMask) -> Vec<Vec<f64>> {
    let channels: Vec<(usize, f64)> = profile
        .used_angle_channels()
        .into_iter()
        .filter(|&c| !mask.masks_index(profile, c))
        .filter_map(|c| {
            let def = &profile.channels[c];
            let to_deg = if def.unit == Unit::Rad { def.unit.factor_to(Unit::Deg)? } else { 1.0 };
            Some((c, def.nominal_gain_per_raw()? * to_deg))
        })
        .collect();
    (0..raw.len()).map(|t| channels.iter().map(|&(c, g)| raw.get(t, c).map_or(f64::NAN, |r| r * g)).collect()).collect()
}

/// The holds of a recording (see the module documentation), in time order.
pub fn holds(
    raw: &RawFrames,
    timestamps: &[f64],
    profile: &DeviceProfile,
    mask: &SensorMask,
    p: &MotionParams,
) -> Result<Vec<Hold>, MotionError> {
    let n = raw.len();
    if n < 3 || timestamps.len() != n {
        return Err(MotionError::TooShort);
    }
    let x = postures(raw, profile, mask);
    let dims = x.first().map_or(0, Vec::len);
    if dims == 0 {
        return Err(MotionError::NoAngles);
    }
    // The posture averaged over smooth_s around each frame (in recorded
    // time), then the speed as the change of that average across the window
    // per second: a frame-to-frame speed would be mostly the sensors' noise
    // (0.1 deg of noise on 10 channels at 100 Hz reads as 45 deg/s). A window
    // across a gap divides by the recorded time it spans, so a hand still
    // through a driver's pause stays still.
    let half = 0.5 * p.smooth_s;
    let mut lo_of = vec![0usize; n];
    let mut hi_of = vec![0usize; n];
    let (mut lo, mut hi) = (0usize, 0usize);
    for t in 0..n {
        while hi + 1 < n && timestamps[hi + 1] <= timestamps[t] + half {
            hi += 1;
        }
        hi = hi.max(t);
        while timestamps[lo] < timestamps[t] - half {
            lo += 1;
        }
        lo_of[t] = lo;
        hi_of[t] = hi;
    }
    // Prefix sums per channel (non-finite readings count as missing).
    let mut sums = vec![vec![0.0; dims]; n + 1];
    let mut counts = vec![vec![0usize; dims]; n + 1];
    for t in 0..n {
        for c in 0..dims {
            let v = x[t][c];
            sums[t + 1][c] = sums[t][c] + if v.is_finite() { v } else { 0.0 };
            counts[t + 1][c] = counts[t][c] + usize::from(v.is_finite());
        }
    }
    let mean = |a: usize, b: usize| -> Vec<f64> {
        (0..dims)
            .map(|c| {
                let k = counts[b + 1][c] - counts[a][c];
                if k == 0 {
                    f64::NAN
                } else {
                    (sums[b + 1][c] - sums[a][c]) / k as f64
                }
            })
            .collect()
    };
    let smoothed: Vec<Vec<f64>> = (0..n).map(|t| mean(lo_of[t], hi_of[t])).collect();
    let smooth: Vec<f64> = (0..n)
        .map(|t| {
            let (a, b) = (lo_of[t], hi_of[t]);
            let dt = timestamps[b] - timestamps[a];
            if dt <= 0.0 {
                return f64::NAN;
            }
            let d2: f64 =
                smoothed[b].iter().zip(&smoothed[a]).map(|(u, v)| (u - v) * (u - v)).filter(|v| v.is_finite()).sum();
            d2.sqrt() / dt
        })
        .collect();
    let fast = quantile(&smooth, 0.9).filter(|v| *v > 0.0).ok_or(MotionError::NoMotion)?;
    // The rest posture: per channel, the median of the first rest_s.
    let rest_end = timestamps.iter().position(|&t| t > timestamps[0] + p.rest_s).unwrap_or(n).max(1);
    let rest: Vec<f64> = (0..dims)
        .map(|c| quantile(&x[..rest_end].iter().map(|f| f[c]).collect::<Vec<_>>(), 0.5).unwrap_or(0.0))
        .collect();
    let dist: Vec<f64> = smoothed
        .iter()
        .map(|f| f.iter().zip(&rest).map(|(a, b)| (a - b) * (a - b)).filter(|v| v.is_finite()).sum::<f64>().sqrt())
        .collect();
    let far = quantile(&dist, 0.95).filter(|v| *v > 0.0).ok_or(MotionError::NoMotion)?;
    let held: Vec<bool> =
        (0..n).map(|t| smooth[t] < p.still_fraction * fast && dist[t] > p.away_fraction * far).collect();
    // Runs of held frames, joined across short breaks.
    let mut runs: Vec<(usize, usize)> = Vec::new();
    let mut t = 0;
    while t < n {
        if !held[t] {
            t += 1;
            continue;
        }
        let s = t;
        while t < n && held[t] {
            t += 1;
        }
        match runs.last_mut() {
            Some(last) if timestamps[s] - timestamps[last.1] <= p.merge_s => last.1 = t - 1,
            _ => runs.push((s, t - 1)),
        }
    }
    Ok(runs
        .into_iter()
        .filter(|&(s, e)| timestamps[e] - timestamps[s] >= p.min_hold_s)
        .map(|(s, e)| {
            let mean = dist[s..=e].iter().sum::<f64>() / (e - s + 1) as f64;
            Hold {
                first: s,
                last: e,
                start_s: timestamps[s],
                end_s: timestamps[e],
                strength: (timestamps[e] - timestamps[s]) * mean,
            }
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A one-channel glove (degrees) whose hand rests, closes to 60 deg and
    /// holds for 1 s, opens, rests, closes to 40 deg and holds, opens.
    fn recording() -> (RawFrames, Vec<f64>, DeviceProfile) {
        let profile = DeviceProfile::cyberglove18_tactile16();
        let ch = profile.channel_count();
        let c = profile.used_angle_channels()[0];
        let gain = profile.channels[c].nominal_gain_per_raw().unwrap_or(1.0);
        let mut data = Vec::new();
        let mut ts = Vec::new();
        let shape = |t: f64| -> f64 {
            let ramp = |a: f64, b: f64, t: f64| ((t - a) / (b - a)).clamp(0.0, 1.0);
            60.0 * (ramp(0.5, 1.0, t) - ramp(2.0, 2.5, t)) + 40.0 * (ramp(3.5, 4.0, t) - ramp(5.0, 5.5, t))
        };
        for k in 0..700 {
            let t = k as f64 * 0.01;
            let mut frame = vec![0.0; ch];
            frame[c] = shape(t) / gain;
            data.extend(frame);
            ts.push(t);
        }
        (RawFrames::new(ch, data).unwrap_or_else(|| RawFrames { channels: ch, data: Vec::new() }), ts, profile)
    }

    #[test]
    fn finds_the_two_holds_and_not_the_rests() {
        let (raw, ts, profile) = recording();
        let h = holds(&raw, &ts, &profile, &SensorMask::none(), &MotionParams::default()).expect("holds");
        assert_eq!(h.len(), 2, "{h:?}");
        // Each hold starts within a smoothing window of the end of its
        // closing ramp (1.0 s and 4.0 s) and ends near the opening's start.
        assert!((h[0].start_s - 1.0).abs() <= 0.1 && (h[0].end_s - 2.0).abs() <= 0.1, "{:?}", h[0]);
        assert!((h[1].start_s - 4.0).abs() <= 0.1 && (h[1].end_s - 5.0).abs() <= 0.1, "{:?}", h[1]);
    }

    #[test]
    fn a_still_hand_through_a_gap_stays_one_hold() {
        let (raw, ts, profile) = recording();
        // Drop 1.2-1.7 s, as a pausing driver would.
        let keep: Vec<usize> = (0..ts.len()).filter(|&k| !(120..170).contains(&k)).collect();
        let ch = raw.channels;
        let data: Vec<f64> = keep.iter().flat_map(|&k| raw.data[k * ch..(k + 1) * ch].to_vec()).collect();
        let ts2: Vec<f64> = keep.iter().map(|&k| ts[k]).collect();
        let raw2 = RawFrames::new(ch, data).expect("frames");
        let h = holds(&raw2, &ts2, &profile, &SensorMask::none(), &MotionParams::default()).expect("holds");
        assert_eq!(h.len(), 2, "{h:?}");
        assert!(h[0].start_s < 1.2 && h[0].end_s > 1.7, "{:?}", h[0]);
    }

    #[test]
    fn a_hand_that_never_moves_is_refused_with_a_reason() {
        let (raw, ts, profile) = recording();
        let still = RawFrames::new(raw.channels, vec![0.0; raw.data.len()]).expect("frames");
        let e = holds(&still, &ts, &profile, &SensorMask::none(), &MotionParams::default());
        assert_eq!(e, Err(MotionError::NoMotion));
    }
}
