//! The feature pipeline frame by frame, for live recognition: the same
//! values [`super::extract`] computes for a whole recording, as soon as each
//! can be known.
//!
//! Ang, Tac and TacMax of a frame depend on that frame only, so they are
//! ready when it arrives. AngDiff (HTK regression deltas over Θ frames, edges
//! replicated at the ends of each run between gaps) needs the Θ frames after
//! it: a frame's features come out Θ frames late (20 ms at 100 Hz with HTK's
//! Θ = 2), or when its run ends (at a gap, or at the end of the recording).
//! The delta of each frame is computed by [`super::features::regression_deltas`]
//! on the frames around it, which gives the batch value bit for bit.
//!
//! Two things the batch pipeline takes from the whole recording are given
//! here up front instead: the pads' rest levels (`pad_baseline`; the caller
//! estimates them, e.g. from the first seconds) and the period that decides
//! what is a gap (the batch uses the recording's median period; here the
//! stream's nominal one).

use std::collections::VecDeque;

use super::calibration::Calibration;
use super::error::{DataError, DataResult};
use super::features::{feature_names, regression_deltas, FeatureBlock, FeatureConfig};
use super::profile::{DeviceProfile, SensorMask};
use super::timing::GAP_FACTOR;

/// One frame's per-frame values, waiting for its deltas.
struct Pending {
    angles: Vec<f64>,
    tac: Vec<f64>,
}

/// Features of a live stream, frame by frame.
pub struct StreamingFeatures {
    profile: DeviceProfile,
    calibration: Calibration,
    config: FeatureConfig,
    ang: Vec<usize>,
    pads: Vec<usize>,
    rests: Vec<Option<f64>>,
    dim: usize,
    names: Vec<String>,
    /// Θ when the blocks hold AngDiff, else 0 (nothing to wait for).
    theta: usize,
    /// A step longer than this starts a new run.
    gap_s: f64,
    /// Frames of the current run from the first one a delta still needs.
    window: VecDeque<Pending>,
    /// Run-relative index of `window[0]`.
    window_start: usize,
    /// Frames in the current run so far.
    run_len: usize,
    /// Run-relative index of the next frame to put out.
    next_out: usize,
    frames_in: usize,
    last_ts: Option<f64>,
}

impl StreamingFeatures {
    /// A pipeline for frames in `profile`'s channel order. `rests`: per
    /// unmasked pad, in profile order, its rest level (used when the
    /// configuration asks for pad baselines; `None` for a pad without one).
    /// `period`: the stream's nominal frame period in seconds.
    pub fn new(
        profile: &DeviceProfile,
        calibration: &Calibration,
        mask: &SensorMask,
        config: &FeatureConfig,
        rests: Option<Vec<Option<f64>>>,
        period: f64,
    ) -> DataResult<Self> {
        let place = "live features";
        if config.blocks.is_empty() {
            return Err(DataError::invalid(place, "the feature configuration has no blocks"));
        }
        if config.delta_window == 0 && config.blocks.contains(&FeatureBlock::AngDiff) {
            return Err(DataError::invalid(place, "the AngDiff window must be at least 1 frame"));
        }
        calibration.check(profile)?;
        let unmasked =
            |v: Vec<usize>| -> Vec<usize> { v.into_iter().filter(|&i| !mask.masks_index(profile, i)).collect() };
        let ang = unmasked(profile.used_angle_channels());
        let pads = unmasked(profile.pad_channels());
        let names = feature_names(config, profile, mask);
        if names.is_empty() {
            return Err(DataError::invalid(place, "every channel of the configuration is masked"));
        }
        let rests = match rests {
            Some(r) if config.pad_baseline => {
                if r.len() != pads.len() {
                    return Err(DataError::invalid(
                        place,
                        format!("{} pad rest levels for {} unmasked pads", r.len(), pads.len()),
                    ));
                }
                r
            }
            _ => vec![None; pads.len()],
        };
        let theta = if config.blocks.contains(&FeatureBlock::AngDiff) { config.delta_window } else { 0 };
        Ok(Self {
            profile: profile.clone(),
            calibration: calibration.clone(),
            config: config.clone(),
            ang,
            pads,
            rests,
            dim: names.len(),
            names,
            theta,
            gap_s: if period.is_finite() && period > 0.0 { GAP_FACTOR * period } else { f64::INFINITY },
            window: VecDeque::new(),
            window_start: 0,
            run_len: 0,
            next_out: 0,
            frames_in: 0,
            last_ts: None,
        })
    }

    /// Feature dimensions.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Frames a feature vector waits for after its frame arrived (Θ with
    /// AngDiff, else 0).
    pub fn lookahead(&self) -> usize {
        self.theta
    }

    /// The dimensions' names.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Takes one raw frame (recording time `ts` in seconds) and returns the
    /// feature vectors that are now complete, oldest first.
    pub fn push(&mut self, ts: f64, raw: &[f64]) -> DataResult<Vec<Vec<f64>>> {
        let nc = self.profile.channel_count();
        if raw.len() != nc {
            return Err(DataError::invalid(
                "live features",
                format!("frame {} has {} values, the profile {} channels", self.frames_in, raw.len(), nc),
            ));
        }
        if let Some(c) = raw.iter().position(|v| !v.is_finite()) {
            return Err(DataError::NonFinite {
                place: "the live stream".into(),
                frame: self.frames_in,
                channel: self.profile.channels[c].name.clone(),
                value: raw[c],
            });
        }
        let mut out = Vec::new();
        if let Some(last) = self.last_ts {
            if ts - last > self.gap_s {
                self.end_run(&mut out);
            }
        }
        self.last_ts = Some(ts);
        self.frames_in += 1;
        let cal = |c: usize| self.calibration.value(&self.profile, c, raw[c]).unwrap_or(0.0);
        let angles: Vec<f64> = self.ang.iter().map(|&c| cal(c)).collect();
        let tac: Vec<f64> = self
            .pads
            .iter()
            .zip(&self.rests)
            .map(|(&c, rest)| {
                let x = cal(c);
                match rest {
                    Some(b) => ((x - b) / (1.0 - b)).max(0.0),
                    None => x,
                }
            })
            .collect();
        self.window.push_back(Pending { angles, tac });
        self.run_len += 1;
        // Frames whose last needed neighbour has arrived.
        while self.next_out + self.theta < self.run_len {
            out.push(self.emit(self.next_out, self.next_out + self.theta));
            self.next_out += 1;
        }
        self.trim();
        Ok(out)
    }

    /// Ends the stream: the last frames' features (their deltas replicate
    /// the last frame, as at the end of a recording).
    pub fn finish(&mut self) -> Vec<Vec<f64>> {
        let mut out = Vec::new();
        self.end_run(&mut out);
        out
    }

    fn end_run(&mut self, out: &mut Vec<Vec<f64>>) {
        while self.next_out < self.run_len {
            let hi = (self.next_out + self.theta).min(self.run_len - 1);
            out.push(self.emit(self.next_out, hi));
            self.next_out += 1;
        }
        self.window.clear();
        self.window_start = 0;
        self.run_len = 0;
        self.next_out = 0;
    }

    /// Drops frames no delta needs any more.
    fn trim(&mut self) {
        let keep_from = self.next_out.saturating_sub(self.theta);
        while self.window_start < keep_from && !self.window.is_empty() {
            self.window.pop_front();
            self.window_start += 1;
        }
    }

    /// The features of run frame `c`, its deltas over run frames up to `hi`.
    fn emit(&self, c: usize, hi: usize) -> Vec<f64> {
        let at = |k: usize| &self.window[k - self.window_start];
        let frame = at(c);
        let deltas = if self.theta > 0 {
            // The run's frames around `c`, cut at the run's start and at
            // `hi`: regression_deltas replicates the slice's edges, which
            // are the run's edges wherever the slice is cut short.
            let lo = c.saturating_sub(self.theta);
            let n = self.ang.len();
            let slice: Vec<f64> = (lo..=hi).flat_map(|k| at(k).angles.iter().copied()).collect();
            let d = regression_deltas(&slice, n, self.config.delta_window);
            d[(c - lo) * n..(c - lo + 1) * n].to_vec()
        } else {
            Vec::new()
        };
        let mut v = Vec::with_capacity(self.dim);
        for b in &self.config.blocks {
            match b {
                FeatureBlock::Ang => v.extend_from_slice(&frame.angles),
                FeatureBlock::AngDiff => v.extend_from_slice(&deltas),
                FeatureBlock::Tac => v.extend_from_slice(&frame.tac),
                FeatureBlock::TacMax => v.push(frame.tac.iter().copied().fold(0.0, f64::max)),
            }
        }
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::{extract, Demonstration, FeatureSet, RawFrames};

    fn demo(profile: &DeviceProfile, frames: usize, gap_at: Option<usize>) -> Demonstration {
        let nc = profile.channel_count();
        let mut ts = Vec::new();
        let mut t = 0.0;
        for k in 0..frames {
            if Some(k) == gap_at {
                t += 0.5;
            }
            ts.push(t);
            t += 0.01;
        }
        let data: Vec<f64> = (0..frames * nc).map(|i| ((i * 7919) % 1000) as f64 * 0.37 + (i / nc) as f64).collect();
        Demonstration {
            id: "d".into(),
            user: "u".into(),
            timestamps: ts,
            raw: RawFrames::new(nc, data).unwrap_or_default(),
            profile: profile.name.clone(),
            transcription: Vec::new(),
            reference: None,
            truth: None,
            hypothesis: None,
        }
    }

    #[test]
    fn frame_by_frame_equals_the_batch_pipeline_bit_for_bit() {
        let p = DeviceProfile::cyberglove18_tactile16();
        let cal = Calibration::nominal(&p);
        let mask = SensorMask::thesis();
        for set in [FeatureSet::AngTac, FeatureSet::AngAngDiffTac, FeatureSet::AngAngDiff] {
            for gap in [None, Some(17)] {
                for frames in [1, 2, 3, 40] {
                    let d = demo(&p, frames, gap.filter(|&g| g < frames));
                    let mut cfg = set.config();
                    if frames == 40 {
                        cfg.delta_window = 3;
                    }
                    let batch = extract(&d, &p, &cal, &mask, &cfg).map(|f| f.obs);
                    let Ok(batch) = batch else { panic!("{batch:?}") };
                    let mut s =
                        StreamingFeatures::new(&p, &cal, &mask, &cfg, None, 0.01).unwrap_or_else(|e| panic!("{e}"));
                    let mut got = Vec::new();
                    for (t, f) in d.timestamps.iter().zip(d.raw.frames()) {
                        got.extend(s.push(*t, f).unwrap_or_else(|e| panic!("{e}")));
                    }
                    got.extend(s.finish());
                    assert_eq!(got.len(), frames, "{set:?} {gap:?}");
                    for (t, g) in got.iter().enumerate() {
                        assert_eq!(g.as_slice(), batch.frame(t), "{set:?} gap {gap:?} frames {frames} t {t}");
                    }
                }
            }
        }
    }

    #[test]
    fn a_frame_of_the_wrong_width_or_a_nan_is_refused() {
        let p = DeviceProfile::cyberglove18_tactile16();
        let cal = Calibration::nominal(&p);
        let mut s = StreamingFeatures::new(&p, &cal, &SensorMask::none(), &FeatureSet::AngTac.config(), None, 0.01)
            .unwrap_or_else(|e| panic!("{e}"));
        assert!(s.push(0.0, &[0.0; 3]).is_err());
        let mut f = vec![0.0; p.channel_count()];
        f[2] = f64::NAN;
        assert!(s.push(0.0, &f).is_err());
    }
}
