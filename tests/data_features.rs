//! The feature pipeline on a hand-made demonstration: dimensions, calibration,
//! deltas of a ramp and refusal of non-finite input.

use grasplab::data::{
    extract, Calibration, DataError, Demonstration, DeviceProfile, FeatureBlock, FeatureConfig, FeatureSet, RawFrames,
    SensorMask,
};

/// A demonstration whose index MPJ rises by 2 counts per frame and whose
/// thumb-tip pad is at half range.
fn ramp_demo(profile: &DeviceProfile, frames: usize) -> Demonstration {
    let n = profile.channel_count();
    let imp = profile.index_of("index_mpj").expect("channel");
    let tip = profile.index_of("tac_thumb_tip").expect("channel");
    let mut data = vec![40.0; frames * n];
    for t in 0..frames {
        data[t * n + imp] = 40.0 + 2.0 * t as f64;
        data[t * n + tip] = 2047.5;
    }
    Demonstration {
        id: "ramp".into(),
        user: "u".into(),
        timestamps: (0..frames).map(|t| t as f64 * 0.01).collect(),
        raw: RawFrames::new(n, data).expect("shape"),
        profile: profile.name.clone(),
        transcription: vec![],
        reference: None,
        truth: None,
        hypothesis: None,
    }
}

#[test]
fn presets_have_the_documented_dimensions_and_values() {
    let p = DeviceProfile::cyberglove18_tactile16();
    let cal = Calibration::nominal(&p);
    let demo = ramp_demo(&p, 12);
    for (set, dim_all, dim_thesis) in [
        (FeatureSet::Ang, 16, 16),
        (FeatureSet::Tac, 17, 9),
        (FeatureSet::AngTac, 33, 25),
        (FeatureSet::AngAngDiffTac, 49, 41),
    ] {
        let f = extract(&demo, &p, &cal, &SensorMask::none(), &set.config()).expect("features");
        assert_eq!(f.obs.dim(), dim_all, "{set:?}");
        assert_eq!(f.names.len(), dim_all);
        assert_eq!(f.obs.len(), 12);
        let f = extract(&demo, &p, &cal, &SensorMask::thesis(), &set.config()).expect("features");
        assert_eq!(f.obs.dim(), dim_thesis, "{set:?} with the thesis mask");
    }
    let f = extract(&demo, &p, &cal, &SensorMask::none(), &FeatureSet::AngAngDiffTac.config()).expect("features");
    let col = |name: &str| f.names.iter().position(|n| n == name).expect("feature name");
    let (ang, d, tac, max) = (col("index_mpj"), col("d_index_mpj"), col("tac_thumb_tip"), col("tac_max"));
    // Nominal: 0.5 deg per count, zero at 40 counts; the ramp is 1 deg per frame.
    assert!((f.obs.frame(5)[ang] - 5.0).abs() < 1e-12);
    assert!((f.obs.frame(5)[d] - 1.0).abs() < 1e-12, "AngDiff of the ramp is its slope");
    assert!((f.obs.frame(5)[tac] - 0.5).abs() < 1e-3);
    assert!((f.obs.frame(5)[max] - f.obs.frame(5)[tac]).abs() < 1e-12);
    // Wrist channels are never features.
    assert!(!f.names.iter().any(|n| n.contains("wrist")));
}

#[test]
fn non_finite_raw_values_are_refused_with_their_place() {
    let p = DeviceProfile::cyberglove18_tactile16();
    let mut demo = ramp_demo(&p, 6);
    let c = p.index_of("ring_pij").expect("channel");
    demo.raw.data[4 * p.channel_count() + c] = f64::INFINITY;
    match extract(&demo, &p, &Calibration::nominal(&p), &SensorMask::none(), &FeatureSet::Ang.config()) {
        Err(DataError::NonFinite { frame, channel, .. }) => {
            assert_eq!(frame, 4);
            assert_eq!(channel, "ring_pij");
        }
        other => panic!("expected a non-finite error, got {other:?}"),
    }
}

#[test]
fn custom_configurations_follow_block_order_and_window() {
    let p = DeviceProfile::cyberglove18_tactile16();
    let demo = ramp_demo(&p, 10);
    let cfg = FeatureConfig {
        blocks: vec![FeatureBlock::TacMax, FeatureBlock::AngDiff],
        delta_window: 3,
        pad_baseline: false,
    };
    let f =
        extract(&demo, &p, &Calibration::nominal(&p), &SensorMask::from_names(["index_mpj"]), &cfg).expect("features");
    assert_eq!(f.names[0], "tac_max");
    assert_eq!(f.obs.dim(), 1 + 15);
    assert!(!f.names.iter().any(|n| n == "d_index_mpj"));
    let empty = FeatureConfig { blocks: vec![], delta_window: 2, pad_baseline: false };
    assert!(extract(&demo, &p, &Calibration::nominal(&p), &SensorMask::none(), &empty).is_err());
}

#[test]
fn contact_features_can_be_relative_to_each_pads_rest_level() {
    let p = DeviceProfile::cyberglove18_tactile16();
    let cal = Calibration::nominal(&p);
    let n = p.channel_count();
    let tip = p.index_of("tac_thumb_tip").expect("channel");
    let range = p.channels[tip].raw_range;
    let at = |f: f64| range[0] + f * (range[1] - range[0]);
    // The pad rests at 20 % of its range (pressed by the glove itself) and is
    // pressed to 60 % for the last quarter of the recording.
    let frames = 400;
    let mut demo = ramp_demo(&p, frames);
    let mut data = demo.raw.data.clone();
    for t in 0..frames {
        data[t * n + tip] = at(if t >= 300 { 0.6 } else { 0.2 });
    }
    demo.raw = RawFrames::new(n, data).expect("shape");
    let names_of = |cfg: &FeatureConfig| {
        let f = extract(&demo, &p, &cal, &SensorMask::none(), cfg).expect("features");
        let k = f.names.iter().position(|x| x == "tac_thumb_tip").expect("dimension");
        (f.obs.frame(10)[k], f.obs.frame(350)[k])
    };
    let as_is = FeatureSet::AngTac.config();
    let (rest, pressed) = names_of(&as_is);
    assert!((rest - 0.2).abs() < 1e-6 && (pressed - 0.6).abs() < 1e-6, "{rest} {pressed}");
    let relative = FeatureConfig { pad_baseline: true, ..as_is };
    let (rest, pressed) = names_of(&relative);
    assert!(rest.abs() < 1e-6, "at rest: {rest}");
    assert!((pressed - 0.5).abs() < 1e-6, "(0.6 - 0.2) / (1 - 0.2) = 0.5, got {pressed}");
}
