//! Simulated glove layouts: the thesis's CyberGlove with 16 tactile pads, and
//! a glove with two bend sensors per finger and a force sensor on each
//! fingertip, built from the existing profile types.

use crate::data::profile::Unit;
use crate::data::{ChannelDef, ChannelKind, DeviceProfile, Dof, Place};

use super::geometry::{PadSensing, FSR402_FULL_SCALE_N};

/// Which glove the simulator records with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum GloveLayout {
    /// The thesis's 18-sensor CyberGlove over 16 capacitive pads (34 channels).
    #[default]
    Thesis,
    /// Two bend sensors per digit (thumb MPJ and IJ; finger MPJ and PIJ) and a
    /// force-sensing resistor on each fingertip: 15 channels.
    BendTip,
    /// The same two bend sensors per digit and no contact sensor at all (a
    /// glove that records hand angles only): 10 channels.
    Bend,
}

/// Bend-sensor resolution of the two-per-finger glove: 12 bits, as 5DT
/// documents for its Data Glove Ultra (sensor resolution 12-bit A/D).
const BEND_RANGE: [f64; 2] = [0.0, 4095.0];
/// Degrees per count: the 12-bit range spans a finger joint's motion (about
/// 120 deg) three times over, leaving room for the fit's offset.
const BEND_GAIN: f64 = 0.09;
/// The raw count at 0 deg (a quarter of the range).
const BEND_ZERO: f64 = 1024.0;
/// Fingertip FSR through a 10-bit A/D converter (an Arduino-class board, the
/// usual home-made glove's).
const TIP_RANGE: [f64; 2] = [0.0, 1023.0];

impl GloveLayout {
    /// The device profile of the layout.
    pub fn profile(self) -> DeviceProfile {
        match self {
            GloveLayout::Thesis => DeviceProfile::cyberglove18_tactile16(),
            GloveLayout::BendTip => bend_tip_profile(true),
            GloveLayout::Bend => bend_tip_profile(false),
        }
    }

    /// How its pads turn force into readings.
    pub fn sensing(self) -> PadSensing {
        match self {
            GloveLayout::Thesis => PadSensing::pps(),
            // The bend-only glove has no pads; its sensing is never asked for.
            GloveLayout::BendTip | GloveLayout::Bend => PadSensing::Force { full_scale_n: FSR402_FULL_SCALE_N },
        }
    }
}

/// The two-bend-sensors-per-digit glove, with a fingertip FSR per digit when `tips`.
fn bend_tip_profile(tips: bool) -> DeviceProfile {
    // Thumb-index circle pose angles as in the CyberGlove profile (thesis 4.3.1).
    let joints: [(Dof, &str, f64); 10] = [
        (Dof::ThumbMpj, "thumb_mpj", 20.0),
        (Dof::ThumbIj, "thumb_ij", 25.0),
        (Dof::IndexMpj, "index_mpj", 35.0),
        (Dof::IndexPij, "index_pij", 50.0),
        (Dof::MiddleMpj, "middle_mpj", 0.0),
        (Dof::MiddlePij, "middle_pij", 0.0),
        (Dof::RingMpj, "ring_mpj", 0.0),
        (Dof::RingPij, "ring_pij", 0.0),
        (Dof::PinkieMpj, "pinkie_mpj", 0.0),
        (Dof::PinkiePij, "pinkie_pij", 0.0),
    ];
    let mut channels: Vec<ChannelDef> = joints
        .iter()
        .map(|&(dof, name, circle)| ChannelDef {
            name: name.into(),
            kind: ChannelKind::JointFlexion,
            unit: Unit::Deg,
            raw_unit: Unit::Counts,
            rest_deg: 0.0,
            invert: false,
            raw_range: BEND_RANGE,
            nominal_gain: BEND_GAIN,
            nominal_zero: BEND_ZERO,
            circle_pose_deg: circle,
            used: true,
            place: Place::Joint { dof },
        })
        .collect();
    let tip_names: &[&str] =
        if tips { &["thumb_tip", "index_tip", "middle_tip", "ring_tip", "pinkie_tip"] } else { &[] };
    for &tip in tip_names {
        channels.push(ChannelDef {
            name: format!("fsr_{tip}"),
            kind: ChannelKind::TactilePad,
            unit: Unit::Fraction,
            raw_unit: Unit::Counts,
            rest_deg: 0.0,
            invert: false,
            raw_range: TIP_RANGE,
            nominal_gain: 0.0,
            nominal_zero: 0.0,
            circle_pose_deg: 0.0,
            used: true,
            place: Place::Pad { anchor: tip.into() },
        });
    }
    let (name, description) = if tips {
        (
            "sim_bend10_fsr5",
            "Simulated glove: two bend sensors per digit (12-bit) and a force-sensing resistor on each fingertip \
             (Interlink FSR 402 class, 0.2-20 N, 10-bit A/D).",
        )
    } else {
        ("sim_bend10", "Simulated glove: two bend sensors per digit (12-bit), no contact sensors.")
    };
    DeviceProfile { name: name.into(), description: description.into(), frame_rate_hz: 100.0, channels }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bend_tip_profile_is_valid_and_has_fifteen_channels() {
        let p = GloveLayout::BendTip.profile();
        assert_eq!(p.validate(), Ok(()));
        assert_eq!(p.channel_count(), 15);
        assert_eq!(p.pad_channels().len(), 5);
        assert_eq!(p.used_angle_channels().len(), 10);
        assert!(p.channel_of_pad("index_tip").is_some());
    }

    #[test]
    fn the_bend_only_profile_has_ten_angle_channels_and_no_pads() {
        let p = GloveLayout::Bend.profile();
        assert_eq!(p.validate(), Ok(()));
        assert_eq!(p.channel_count(), 10);
        assert!(p.pad_channels().is_empty());
        assert_eq!(p.used_angle_channels().len(), 10);
    }
}
