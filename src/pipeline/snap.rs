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

use crate::data::contacts::{Contact, ContactDetector, ContactParams};
use crate::data::{Demonstration, Session};
use crate::model::{ClassRole, Segment};

use super::TrainSpec;

/// A contact onset this long before a recognised grasp's start still moves it.
pub const MAX_LATE_S: f64 = 0.3;

/// The segments with each grasp's start moved to a contact onset near it;
/// returns how many moved. Unchanged where the glove has no usable pads.
pub fn snap_grasp_starts(session: &Session, spec: &TrainSpec, demo: &Demonstration, segments: &mut [Segment]) -> usize {
    let mask = spec.mask.as_ref().unwrap_or(&session.mask);
    if session.profile.pad_channels().iter().all(|&c| mask.masks_index(&session.profile, c)) {
        return 0;
    }
    let params = ContactParams::default();
    let detector = ContactDetector::new(&session.profile, mask, &session.inventory, &params);
    let Ok(contacts) = detector.contacts(&demo.raw, &demo.timestamps) else {
        return 0;
    };
    snap(segments, &contacts, &demo.timestamps, |l| session.inventory.role_of(l) == Some(ClassRole::Grasp))
}

/// [`snap_grasp_starts`] on given contacts (frames aligned with `timestamps`).
pub fn snap(
    segments: &mut [Segment],
    contacts: &[Contact],
    timestamps: &[f64],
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
            .filter(|&f| f >= start || timestamps.get(f).is_some_and(|&t| t_start - t <= MAX_LATE_S))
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
        assert_eq!(snap(&mut s, &[contact(115, 190)], &ts, grasp), 1);
        assert_eq!((s[0].end, s[1].start), (114, 115));
        // Late by 20 frames (0.2 s): moved back.
        let mut s = vec![seg("GARBAGE", 0, 99), seg("PoS", 100, 199)];
        snap(&mut s, &[contact(80, 190)], &ts, grasp);
        assert_eq!(s[1].start, 80);
        // Late by 0.5 s: too far, and an onset that would empty the segment before: kept.
        let mut s = vec![seg("GARBAGE", 0, 99), seg("PoS", 100, 199)];
        assert_eq!(snap(&mut s, &[contact(50, 190)], &ts, grasp), 0);
        let mut s = vec![seg("GARBAGE", 90, 99), seg("PoS", 100, 199)];
        assert_eq!(snap(&mut s, &[contact(90, 190)], &ts, grasp), 0);
        // Not a grasp: untouched.
        let mut s = vec![seg("GARBAGE", 0, 99), seg("RLS", 100, 199)];
        assert_eq!(snap(&mut s, &[contact(120, 190)], &ts, grasp), 0);
    }
}
