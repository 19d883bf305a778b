//! Grasp starts placed where the hand touched the object: after decoding, a
//! recognised grasp whose start lies near a contact onset (found by the same
//! detection as `import csv --contacts`, baselines from the recording) starts
//! there instead.
//!
//! Why: the moment of grasping is the contact. The posture models place a
//! grasp's start where the closing hand already looks like the grasp, which
//! on the simulated thesis corpus with per-user normalisation was a median
//! 130 ms early. A start is moved only to an onset inside the recognised
//! grasp or at most [`MAX_LATE_S`] before it, and never so far that the
//! segment before it would vanish; grasps no contact sensor sees keep theirs.
//! On a glove without contact sensors the onsets are those of the hand's
//! holds ([`crate::data::motion`]): the closing hand coming to rest.

use crate::data::contacts::{Contact, ContactDetector, ContactParams};
use crate::data::motion::{self, MotionParams};
use crate::data::{Demonstration, Session};
use crate::model::{ClassRole, Segment};

use super::TrainSpec;

/// A contact onset this long before a recognised grasp's start still moves it.
pub const MAX_LATE_S: f64 = 0.3;
/// A hold's onset this long before a recognised grasp's start still moves it:
/// flat-start grasps on a glove without contact sensors start up to a second
/// after the hand came to rest (a median 0.69 s on the simulated bend-sensor
/// glove), and a hold is found with less certainty than a contact, so it
/// moves a start only back into the segment before, never past that.
pub const MAX_LATE_HOLD_S: f64 = 1.0;

/// The segments with each grasp's start moved to a contact onset near it;
/// returns how many moved. Without usable pads, the holds' onsets.
pub fn snap_grasp_starts(session: &Session, spec: &TrainSpec, demo: &Demonstration, segments: &mut [Segment]) -> usize {
    let mask = spec.mask.as_ref().unwrap_or(&session.mask);
    let is_grasp = |l: &str| session.inventory.role_of(l) == Some(ClassRole::Grasp);
    if session.profile.pad_channels().iter().all(|&c| mask.masks_index(&session.profile, c)) {
        // No contact sensors: the onsets of the hand's holds (the closing
        // hand comes to rest on the object). A flat start's grasps begin
        // with the closing motion, 0.6-0.7 s before that on the simulated
        // bend-sensor glove.
        let Ok(holds) = motion::holds(&demo.raw, &demo.timestamps, &session.profile, mask, &MotionParams::default())
        else {
            return 0;
        };
        let onsets: Vec<Contact> = holds
            .iter()
            .map(|h| Contact {
                first: h.first,
                last: h.last,
                start_s: h.start_s,
                end_s: h.end_s,
                strength: h.strength,
                pads: Vec::new(),
            })
            .collect();
        return snap(segments, &onsets, &demo.timestamps, MAX_LATE_HOLD_S, is_grasp);
    }
    let params = ContactParams::default();
    let detector = ContactDetector::new(&session.profile, mask, &session.inventory, &params);
    let Ok(contacts) = detector.contacts(&demo.raw, &demo.timestamps) else {
        return 0;
    };
    snap(segments, &contacts, &demo.timestamps, MAX_LATE_S, is_grasp)
}

/// [`snap_grasp_starts`] on given contacts (frames aligned with `timestamps`),
/// moving starts back by at most `max_late_s`.
pub fn snap(
    segments: &mut [Segment],
    contacts: &[Contact],
    timestamps: &[f64],
    max_late_s: f64,
    is_grasp: impl Fn(&str) -> bool,
) -> usize {
    let mut moved = 0;
    for i in 1..segments.len() {
        if !is_grasp(&segments[i].label) {
            continue;
        }
        let (start, end) = (segments[i].start, segments[i].end);
        let (Some(&t_start), prev_start) = (timestamps.get(start), segments[i - 1].start) else { continue };
        // Onsets inside the grasp, or a little before it.
        let best = contacts
            .iter()
            .map(|c| c.first)
            .filter(|&f| f > prev_start && f <= end)
            .filter(|&f| f >= start || timestamps.get(f).is_some_and(|&t| t_start - t <= max_late_s))
            .min_by_key(|&f| f.abs_diff(start));
        if let Some(f) = best.filter(|&f| f != start) {
            segments[i].start = f;
            segments[i - 1].end = f - 1;
            moved += 1;
        }
    }
    moved
}

#[cfg(test)]
mod tests {
    use super::*;

    fn seg(label: &str, start: usize, end: usize) -> Segment {
        Segment { label: label.into(), start, end, score: 0.0 }
    }

    fn contact(first: usize, last: usize) -> Contact {
        Contact { first, last, start_s: first as f64 * 0.01, end_s: last as f64 * 0.01, strength: 1.0, pads: vec![] }
    }

    #[test]
    fn starts_move_to_the_nearest_onset_inside_or_just_before_and_nothing_vanishes() {
        let ts: Vec<f64> = (0..400).map(|t| t as f64 * 0.01).collect();
        let grasp = |l: &str| l == "PoS";
        // Early by 15 frames: the onset inside the grasp.
        let mut s = vec![seg("GARBAGE", 0, 99), seg("PoS", 100, 199), seg("RLS", 200, 249)];
        assert_eq!(snap(&mut s, &[contact(115, 190)], &ts, MAX_LATE_S, grasp), 1);
        assert_eq!((s[0].end, s[1].start), (114, 115));
        // Late by 20 frames (0.2 s): moved back.
        let mut s = vec![seg("GARBAGE", 0, 99), seg("PoS", 100, 199)];
        snap(&mut s, &[contact(80, 190)], &ts, MAX_LATE_S, grasp);
        assert_eq!(s[1].start, 80);
        // Late by 0.5 s: too far, and an onset that would empty the segment before: kept.
        let mut s = vec![seg("GARBAGE", 0, 99), seg("PoS", 100, 199)];
        assert_eq!(snap(&mut s, &[contact(50, 190)], &ts, MAX_LATE_S, grasp), 0);
        let mut s = vec![seg("GARBAGE", 90, 99), seg("PoS", 100, 199)];
        assert_eq!(snap(&mut s, &[contact(90, 190)], &ts, MAX_LATE_S, grasp), 0);
        // Not a grasp: untouched.
        let mut s = vec![seg("GARBAGE", 0, 99), seg("RLS", 100, 199)];
        assert_eq!(snap(&mut s, &[contact(120, 190)], &ts, MAX_LATE_S, grasp), 0);
    }
}
