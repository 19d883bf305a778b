//! Each user's own hand: the reference skeleton scaled by the hand size in
//! their [`UserRecord`], with the heatmap layout of that hand.
//!
//! All layouts of a session share one bounding box (the union of every
//! user's), so the heatmap draws every hand at the same millimetres per
//! pixel and a small hand looks smaller than a big one; with each layout fit
//! to its own box, scaling would vanish on screen.

use std::collections::BTreeMap;

use crate::data::UserRecord;
use crate::sim::hand::HandSkeleton;

use super::heatmap::PalmarLayout;

/// The hand scales the app accepts; outside them (a typo such as 109 for
/// 1.09) the reference hand is drawn instead of a giant or a dot.
pub const SCALE_RANGE: std::ops::RangeInclusive<f64> = 0.5..=2.0;

/// The scale a user's hand is drawn at: their `hand_scale` when it is a
/// plausible one, else 1.
pub fn effective_scale(hand_scale: Option<f64>) -> f64 {
    hand_scale.filter(|k| k.is_finite() && SCALE_RANGE.contains(k)).unwrap_or(1.0)
}

/// One user's hand.
#[derive(Debug, Clone)]
pub struct UserHand {
    /// The scale applied to the reference skeleton.
    pub scale: f64,
    /// Whether the scale was measured (the session gives one) rather than the default 1.
    pub measured: bool,
    /// The scaled skeleton (pads in the reference's order).
    pub skeleton: HandSkeleton,
    /// Its heatmap layout, in the session's shared bounds.
    pub layout: PalmarLayout,
}

impl UserHand {
    /// A short text for the panels: "hand size x1.09" or "hand size x1.00 (not measured)".
    pub fn caption(&self) -> String {
        if self.measured {
            format!("hand size x{:.2}", self.scale)
        } else {
            format!("hand size x{:.2} (not measured)", self.scale)
        }
    }
}

/// The hands of a session's users, and the reference hand for
/// demonstrations of users the session does not list.
#[derive(Debug, Clone)]
pub struct UserHands {
    /// The unscaled hand.
    pub reference: UserHand,
    /// Per user id.
    pub users: BTreeMap<String, UserHand>,
}

impl UserHands {
    /// Scales `reference` for every user.
    pub fn new(reference: &HandSkeleton, users: &[UserRecord]) -> Self {
        let make = |hand_scale: Option<f64>| {
            let scale = effective_scale(hand_scale);
            let skeleton = if scale == 1.0 { reference.clone() } else { reference.scaled(scale) };
            let layout = PalmarLayout::from_skeleton(&skeleton);
            // An implausible scale counts as not measured: it is not what is drawn.
            let measured = hand_scale.is_some_and(|k| k == scale);
            UserHand { scale, measured, skeleton, layout }
        };
        let mut hands =
            Self { reference: make(None), users: users.iter().map(|u| (u.id.clone(), make(u.hand_scale))).collect() };
        let mut bounds = hands.reference.layout.bounds;
        for h in hands.users.values() {
            let b = h.layout.bounds;
            bounds = [bounds[0].min(b[0]), bounds[1].min(b[1]), bounds[2].max(b[2]), bounds[3].max(b[3])];
        }
        hands.reference.layout.bounds = bounds;
        for h in hands.users.values_mut() {
            h.layout.bounds = bounds;
        }
        hands
    }

    /// The hand of `user`: theirs, or the reference hand for an unknown user.
    pub fn get(&self, user: &str) -> &UserHand {
        self.users.get(user).unwrap_or(&self.reference)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn user(id: &str, hand_scale: Option<f64>) -> UserRecord {
        UserRecord { id: id.into(), description: String::new(), calibration: None, calibration_poses: None, hand_scale }
    }

    #[test]
    fn implausible_scales_fall_back_to_one() {
        assert_eq!(effective_scale(None), 1.0);
        assert_eq!(effective_scale(Some(1.09)), 1.09);
        for bad in [0.0, -1.0, 109.0, f64::NAN, f64::INFINITY] {
            assert_eq!(effective_scale(Some(bad)), 1.0, "{bad}");
        }
    }

    #[test]
    fn each_user_gets_a_scaled_hand_in_shared_bounds() {
        let reference = HandSkeleton::load_default();
        let hands = UserHands::new(&reference, &[user("big", Some(1.1)), user("small", Some(0.9)), user("x", None)]);
        let (big, small, x) = (hands.get("big"), hands.get("small"), hands.get("x"));
        assert!(big.measured && small.measured && !x.measured);
        assert_eq!(x.caption(), "hand size x1.00 (not measured)");
        assert_eq!(big.caption(), "hand size x1.10");
        // Bone lengths scale with the user.
        let l = |h: &UserHand| h.skeleton.fingers[1].phalanges[0];
        assert!((l(big) / l(x) - 1.1).abs() < 1e-12);
        assert!((l(small) / l(x) - 0.9).abs() < 1e-12);
        // Pads sit at scaled places, and every layout shares the biggest box,
        // so the small hand is drawn smaller.
        let tip = |h: &UserHand| h.layout.pads.iter().find(|p| p.name == "middle_tip").map(|p| p.center[1]);
        let (tb, tx) = (tip(big).expect("pad"), tip(x).expect("pad"));
        assert!((tb / tx - 1.1).abs() < 1e-4, "{tb} {tx}");
        assert_eq!(big.layout.bounds, small.layout.bounds);
        assert_eq!(hands.reference.layout.bounds, big.layout.bounds);
        // An unknown user gets the reference hand.
        assert_eq!(hands.get("nobody").scale, 1.0);
    }
}
