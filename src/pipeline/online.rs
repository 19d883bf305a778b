//! Recognition while the hand moves: frames in, final segments out as soon
//! as the streaming decoder has decided them.
//!
//! The path is [`super::recognize`]'s, frame by frame: the model set's
//! features ([`crate::data::stream_features`], equal to the batch features
//! bit for bit), its per-user normalisation and feature transform, and the
//! streaming Viterbi decoder ([`crate::model::decode::Decoder`], whose output
//! equals the batch decoder's). So for a model set whose features need only
//! the past, the online hypothesis of a recording is exactly what
//! `grasplab recognize` gives on the saved recording.
//!
//! Where the batch path looks at the whole recording, the online path cannot,
//! and says so in [`OnlineModels::notes`]:
//! - pads' rest levels (`pad_baseline`, the default recipe): estimated from
//!   the first [`WARMUP_S`] seconds; recognition starts then (the frames of
//!   those seconds are decoded at once, so only the first segment waits);
//! - a new user's normalisation offset: from their recordings already in the
//!   session, without the one being made;
//! - grasp starts moved to the contact onset (`snap_to_contacts`): not done
//!   online (the decoder's start is printed); `recognize` does it afterwards;
//! - what is a gap: a step over [`crate::data::timing::GAP_FACTOR`] of the
//!   stream's nominal period, not of the recording's median. A gap is decoded
//!   as missing time as `recognize` does
//!   ([`crate::model::decode::decode_with_missing`]), and each final segment
//!   is mapped onto the observed frames; a segment inside a pause only is
//!   dropped, but its neighbours are not merged when they share a label (the
//!   batch decoder merges them; online the first was already given out).
//!
//! Latency: a segment is final when every surviving path agrees on it, which
//! is some frames after it ended (the decoder looks for agreement every 8
//! frames), plus Θ frames of lookahead when the features hold deltas.

use anyhow::{Context, Result};

use crate::data::contacts::recording_rest_level;
use crate::data::stream_features::StreamingFeatures;
use crate::data::timing::missing_in_step;
use crate::data::{Calibration, DeviceProfile, FeatureBlock, SensorMask, Session};
use crate::model::decode::{observed_span, DecodeConfig, Decoder};
use crate::model::network::Network;
use crate::model::{ModelSet, Segment};

use super::{network, TrainSpec, TrainedModels, MAX_MISSING_S};

/// Seconds of recording from which the pads' rest levels are estimated,
/// for model sets with pad baselines.
pub const WARMUP_S: f64 = 3.0;

/// A model set ready for one user's live recognition.
pub struct OnlineModels {
    /// The models.
    pub tm: TrainedModels,
    /// Where sensors are dead in all of the user's recordings
    /// ([`super::dead_sensors`]): the feature dimensions decoded and the
    /// models over them; `None`: `tm`'s models on every dimension.
    marginal: Option<(Vec<usize>, ModelSet)>,
    net: Network,
    spec: TrainSpec,
    offset: Option<Vec<f64>>,
    profile: DeviceProfile,
    calibration: Calibration,
    mask: SensorMask,
    /// What differs from the batch recognition of the saved recording.
    pub notes: Vec<String>,
}

impl OnlineModels {
    /// The models `tm` for `user` in `session` (calibration, normalisation
    /// offset and mask as `recognize` would take them).
    pub fn new(session: &Session, tm: TrainedModels, user: &str) -> Result<Self> {
        let net = network(&tm)?;
        let spec = tm.spec.clone();
        let mut notes = Vec::new();
        let offset = match spec.user_norm.as_ref().filter(|n| n.is_fitted()) {
            Some(norm) => {
                if !norm.offsets.contains_key(user) {
                    let n = session.demonstrations.iter().filter(|d| d.user == user).count();
                    notes.push(format!(
                        "{user} is not a training user of {:?}: the hand-angle offset comes from their {n} \
                         recording{} already in the session (recognize on the saved recording also counts it)",
                        tm.name,
                        if n == 1 { "" } else { "s" }
                    ));
                }
                Some(norm.offset_for(session, user, &spec)?)
            }
            None => None,
        };
        if spec.features.pad_baseline && !session.profile.pad_channels().is_empty() {
            notes.push(format!(
                "pads' rest levels from the first {WARMUP_S:.0} s (recognize uses the whole recording's quiet part)"
            ));
        }
        if spec.snap_to_contacts {
            notes.push(
                "grasp starts are the decoder's (recognize moves them to the contact onset afterwards)".to_string(),
            );
        }
        let mask = spec.mask.clone().unwrap_or_else(|| session.mask.clone());
        let marginal = super::dead_sensors::dead_for_user(session, &tm, user).map(|d| {
            notes.push(super::dead_sensors::note(session, user, &d));
            let m = tm.models.marginal(&d.keep);
            (d.keep, m)
        });
        Ok(Self {
            marginal,
            net,
            offset,
            profile: session.profile.clone(),
            calibration: session.calibration_for(user),
            mask,
            spec,
            tm,
            notes,
        })
    }

    /// Bounds the decision latency to `frames` (the decoder then commits to
    /// the best path so far when a frame waits longer: the hypothesis may
    /// differ from `recognize`'s, which never forces).
    pub fn bounded(mut self, frames: usize) -> Self {
        self.spec.decode.max_latency = Some(frames.max(1));
        self.notes
            .push(format!("decisions forced after {frames} frames: the online hypothesis may differ from recognize's"));
        self
    }

    /// Prunes paths more than `beam` below the frame's best (as `recognize
    /// --beam`, which then gives the same hypothesis): segments are decided
    /// sooner, as fewer paths survive to disagree.
    pub fn with_beam(mut self, beam: f64) -> Self {
        self.spec.decode.beam = Some(beam);
        self.tm.spec.decode.beam = Some(beam);
        self
    }

    /// Decides a segment once every path within `margin` (log score) of the
    /// best agrees on it ([`DecodeConfig::decision_margin`]); paths further
    /// down that disagree are dropped.
    pub fn with_margin(mut self, margin: f64) -> Self {
        self.spec.decode.decision_margin = Some(margin);
        self.notes.push(format!(
            "segments decided once the paths within {margin} of the best agree: the online hypothesis may differ \
             from recognize's"
        ));
        self
    }

    /// The session's newest model set for `user`; `None` when it has none.
    pub fn newest(session: &Session, user: &str) -> Result<Option<Self>> {
        match session.model_sets.last() {
            Some(r) => Ok(Some(Self::new(session, TrainedModels::from_record(r)?, user)?)),
            None => Ok(None),
        }
    }

    /// Frames of lookahead the features need (Θ with deltas).
    pub fn lookahead(&self) -> usize {
        if self.spec.features.blocks.contains(&FeatureBlock::AngDiff) {
            self.spec.features.delta_window
        } else {
            0
        }
    }

    /// A recogniser for one recording whose frames come every `period` seconds.
    pub fn recognizer(&self, period: f64) -> Result<OnlineRecognizer<'_>> {
        let decoder =
            // The spec's latency bound, when one is set ([`Self::bounded`]),
            // forces decisions; without one the output equals the batch decoder's.
            Decoder::new(
                self.marginal.as_ref().map_or(&self.tm.models, |(_, m)| m),
                &self.net,
                DecodeConfig { ..self.spec.decode.clone() },
            )?;
        let warming = self.spec.features.pad_baseline && !self.profile.pad_channels().is_empty();
        let features = if warming { None } else { Some(self.features(None, period)?) };
        Ok(OnlineRecognizer {
            m: self,
            features,
            warm: Vec::new(),
            period,
            decoder,
            frames: 0,
            last_ts: None,
            missing: std::collections::VecDeque::new(),
            at: Vec::new(),
            decoded: 0,
        })
    }

    fn features(&self, rests: Option<Vec<Option<f64>>>, period: f64) -> Result<StreamingFeatures> {
        Ok(StreamingFeatures::new(&self.profile, &self.calibration, &self.mask, &self.spec.features, rests, period)?)
    }

    /// The pads' rest levels in the first frames, as the batch pipeline
    /// estimates them from a whole recording.
    fn rests(&self, warm: &[(f64, Vec<f64>)]) -> Vec<Option<f64>> {
        let ts: Vec<f64> = warm.iter().map(|(t, _)| *t).collect();
        self.profile
            .pad_channels()
            .into_iter()
            .filter(|&c| !self.mask.masks_index(&self.profile, c))
            .map(|c| {
                let v: Vec<f64> =
                    warm.iter().map(|(_, f)| self.calibration.value(&self.profile, c, f[c]).unwrap_or(0.0)).collect();
                recording_rest_level(&v, &ts).map(|l| l.baseline).filter(|b| b.is_finite() && *b < 0.95)
            })
            .collect()
    }
}

/// One recording's live recognition.
pub struct OnlineRecognizer<'m> {
    m: &'m OnlineModels,
    features: Option<StreamingFeatures>,
    /// Frames held while the pads' rest levels are being estimated.
    warm: Vec<(f64, Vec<f64>)>,
    period: f64,
    decoder: Decoder<'m>,
    frames: usize,
    /// The last raw frame's time.
    last_ts: Option<f64>,
    /// Per raw frame not yet decoded, the frames of missing time before it.
    missing: std::collections::VecDeque<usize>,
    /// The position of each decoded observed frame in the decoder's frames
    /// (observed and missing).
    at: Vec<usize>,
    /// Frames given to the decoder, observed and missing.
    decoded: usize,
}

impl OnlineRecognizer<'_> {
    /// Takes one raw frame (profile channel order, recording time `ts`) and
    /// returns the segments that became final.
    pub fn push(&mut self, ts: f64, raw: &[f64]) -> Result<Vec<Segment>> {
        let gap = self.last_ts.map_or(0, |last| missing_in_step(ts - last, self.period, MAX_MISSING_S));
        self.missing.push_back(gap);
        self.last_ts = Some(ts);
        let feats = match &mut self.features {
            Some(f) => f.push(ts, raw)?,
            None => {
                self.warm.push((ts, raw.to_vec()));
                let t0 = self.warm.first().map_or(ts, |w| w.0);
                if ts - t0 < WARMUP_S {
                    return Ok(Vec::new());
                }
                self.start_after_warmup()?
            }
        };
        self.decode(feats)
    }

    fn start_after_warmup(&mut self) -> Result<Vec<Vec<f64>>> {
        let rests = self.m.rests(&self.warm);
        let mut f = self.m.features(Some(rests), self.period)?;
        let mut out = Vec::new();
        for (t, raw) in std::mem::take(&mut self.warm) {
            out.extend(f.push(t, &raw)?);
        }
        self.features = Some(f);
        Ok(out)
    }

    fn decode(&mut self, feats: Vec<Vec<f64>>) -> Result<Vec<Segment>> {
        for mut x in feats {
            if let (Some(norm), Some(offset)) = (self.m.spec.user_norm.as_ref(), &self.m.offset) {
                for (&k, o) in norm.dims.iter().zip(offset) {
                    if let Some(v) = x.get_mut(k) {
                        *v -= o;
                    }
                }
            }
            if let Some(t) = self.m.spec.transform.as_ref().and_then(|t| t.fitted.as_ref()) {
                let mut y = vec![0.0; t.output_dim()];
                t.apply_frame(&x, &mut y);
                x = y;
            }
            if let Some((keep, _)) = &self.m.marginal {
                x = keep.iter().filter_map(|&k| x.get(k).copied()).collect();
            }
            for _ in 0..self.missing.pop_front().unwrap_or(0) {
                self.decoder
                    .push_missing()
                    .with_context(|| format!("recognising a pause before frame {}", self.frames))?;
                self.decoded += 1;
            }
            self.decoder.push(&x).with_context(|| format!("recognising frame {}", self.frames))?;
            self.at.push(self.decoded);
            self.decoded += 1;
            self.frames += 1;
        }
        Ok(observed(&self.decoder.take_ready(), &self.at))
    }

    /// Frames decoded so far.
    pub fn frames_decoded(&self) -> usize {
        self.frames
    }

    /// Ends the recording: the segments not yet final.
    pub fn finish(mut self) -> Result<Vec<Segment>> {
        let rest = match &mut self.features {
            Some(f) => f.finish(),
            None if self.warm.is_empty() => Vec::new(),
            None => {
                let mut v = self.start_after_warmup()?;
                if let Some(f) = &mut self.features {
                    v.extend(f.finish());
                }
                v
            }
        };
        let mut out = self.decode(rest)?;
        let (segs, _) = self.decoder.finish().context("ending the recognition")?;
        out.extend(observed(&segs, &self.at));
        Ok(out)
    }
}

/// Final segments on the observed frames, whose positions among the
/// decoder's frames `at` holds (a segment inside a pause only is dropped).
fn observed(segs: &[Segment], at: &[usize]) -> Vec<Segment> {
    segs.iter().filter_map(|s| observed_span(s, at)).collect()
}
