//! The default recipe (issue 17): the network holds only trained classes,
//! tasks without a release train and recognise without RLS, features and the
//! initialisation follow the glove and the labels, and boundary errors are
//! recorded time.

use std::collections::BTreeSet;

use grasplab::data::{DeviceProfile, FeatureSet, Session};
use grasplab::model::score::{evaluate, ScoreConfig, Utterance};
use grasplab::model::train::Control;
use grasplab::model::{ClassRole, Segment};
use grasplab::pipeline::recipe::{features_for, resolve_start, LabelSource};
use grasplab::pipeline::{self, InitMode, TrainSpec};
use grasplab::sim::{simulate_session, CorpusConfig};

fn small_spec() -> TrainSpec {
    let mut spec = TrainSpec::thesis();
    spec.topologies = grasplab::model::TopologyConfig::with_states(3);
    spec.iterations = 2;
    spec.tune_penalty = false;
    spec.grammar = String::new();
    spec
}

fn session() -> Session {
    simulate_session(&CorpusConfig { demos_per_user: 6, train_per_user: 3, ..CorpusConfig::small(11) }, "recipe")
        .expect("simulates")
}

#[test]
fn untrained_grasps_never_enter_the_network() {
    let s = session();
    let train: Vec<_> = s.split.train.iter().filter_map(|id| s.demonstration(id)).collect();
    let test: Vec<_> = s.split.test.iter().filter_map(|id| s.demonstration(id)).collect();
    let trained: BTreeSet<String> = train
        .iter()
        .flat_map(|d| d.transcription.iter())
        .filter(|l| s.inventory.role_of(l) == Some(ClassRole::Grasp))
        .cloned()
        .collect();
    assert!(trained.len() < 14, "the small corpus should not show every grasp: {trained:?}");
    let (tm, _) = pipeline::train(&s, &train, &small_spec(), "t", &Control::default()).expect("trains");
    assert!(!tm.spec.grammar.is_empty());
    assert!(tm.report.notes.iter().any(|n| n.contains("recognition network built from")), "{:?}", tm.report.notes);
    for h in pipeline::recognize(&s, &tm, &test).expect("recognises") {
        for seg in &h.segments {
            let grasp = s.inventory.role_of(&seg.label) == Some(ClassRole::Grasp);
            assert!(!grasp || trained.contains(&seg.label), "untrained {} recognised", seg.label);
        }
    }
    // A subset of the trained classes, and a class that was never trained.
    let mut spec = small_spec();
    let one = trained.iter().next().cloned().expect("a class");
    spec.classes = Some(vec![one.clone()]);
    let (tm, _) = pipeline::train(&s, &train, &spec, "one", &Control::default()).expect("trains");
    let grasps_in_grammar: Vec<&str> = tm
        .spec
        .grammar
        .lines()
        .next()
        .unwrap_or_default()
        .split(['(', ')', '|', ' '])
        .filter(|w| !w.is_empty())
        .collect();
    assert_eq!(grasps_in_grammar, ["GRASP", "=", &one]);
    spec.classes = Some(vec!["NotAGrasp".into()]);
    assert!(pipeline::train(&s, &train, &spec, "bad", &Control::default()).is_err());
}

#[test]
fn a_task_without_release_trains_and_recognises_without_rls() {
    let mut s = session();
    for d in &mut s.demonstrations {
        d.transcription.retain(|l| l != "RLS");
        if let Some(t) = &mut d.truth {
            for seg in t.iter_mut() {
                if seg.label == "RLS" {
                    seg.label = "GARBAGE".into();
                }
            }
        }
    }
    let train: Vec<_> = s.split.train.iter().filter_map(|id| s.demonstration(id)).collect();
    let test: Vec<_> = s.split.test.iter().filter_map(|id| s.demonstration(id)).collect();
    let (tm, _) = pipeline::train(&s, &train, &small_spec(), "norls", &Control::default()).expect("trains");
    assert!(!tm.spec.grammar.contains("RLS"), "{}", tm.spec.grammar);
    for h in pipeline::recognize(&s, &tm, &test).expect("recognises") {
        assert!(h.segments.iter().all(|seg| seg.label != "RLS"));
        assert!(h.segments.iter().any(|seg| s.inventory.role_of(&seg.label) == Some(ClassRole::Grasp)));
    }
}

#[test]
fn features_and_initialisation_follow_the_glove_and_the_labels() {
    let mut s = session();
    assert_eq!(features_for(&s, &s.mask).0, FeatureSet::AngAngDiffTac);
    let no_pads = Session::new(
        "bare",
        DeviceProfile::load(
            &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/profiles/cyberglove22.json"),
        )
        .expect("profile"),
    );
    let (f, why) = features_for(&no_pads, &no_pads.mask);
    assert_eq!(f, FeatureSet::AngAngDiff, "{why}");

    let mut spec = small_spec();
    spec.init = InitMode::Auto;
    let train_ids = s.split.train.clone();
    {
        let train: Vec<_> = train_ids.iter().filter_map(|id| s.demonstration(id)).collect();
        let start = resolve_start(&s, &train, &spec);
        // No reference labels: contacts or a flat start, never the simulator's truth.
        assert_ne!(start.source, LabelSource::ReferenceOrTruth);
        assert_ne!(start.source, LabelSource::Reference);
    }
    for d in &mut s.demonstrations {
        d.reference = d.truth.clone();
    }
    let train: Vec<_> = train_ids.iter().filter_map(|id| s.demonstration(id)).collect();
    let start = resolve_start(&s, &train, &spec);
    assert_eq!((start.mode, start.source), (InitMode::Bootstrap, LabelSource::Reference));
    assert!(start.note.contains("reference labels"), "{}", start.note);
    let (tm, _) = pipeline::train(&s, &train, &spec, "boot", &Control::default()).expect("trains");
    assert!(tm.report.init.contains("bootstrap"), "{}", tm.report.init);
    spec.init = InitMode::Flat;
    assert_eq!(resolve_start(&s, &train, &spec).mode, InitMode::Flat);
}

#[test]
fn boundary_errors_are_recorded_time_across_a_gap() {
    let inv = grasplab::model::ClassInventory::kamakura();
    // 10 ms frames with a 500 ms gap after frame 9: the hypothesis starts
    // one frame late, which is 510 ms of recorded time, not 10 ms.
    let times: Vec<f64> =
        (0..30).map(|k| if k < 10 { k as f64 * 0.01 } else { 0.6 + (k - 10) as f64 * 0.01 }).collect();
    let r = vec![Segment::new("SIL", 0, 8), Segment::new("PoS", 9, 29)];
    let h = vec![Segment::new("SIL", 0, 9), Segment::new("PoS", 10, 29)];
    let u = [Utterance { id: "g", reference: &r, hypothesis: &h, timed: true, times: Some(&times) }];
    let ev = evaluate(&u, &ScoreConfig::grasps_only(&inv), &inv);
    assert!((ev.grasp_boundaries.start_median_ms - 510.0).abs() < 1e-6, "{:?}", ev.grasp_boundaries);
    let u = [Utterance { times: None, ..u[0] }];
    let ev = evaluate(&u, &ScoreConfig::grasps_only(&inv), &inv);
    assert!((ev.grasp_boundaries.start_median_ms - 10.0).abs() < 1e-6);
}

#[test]
fn recordings_with_gaps_are_recognised_in_their_observed_frames() {
    use grasplab::sim::{GloveArtefacts, StreamGaps};
    let cfg = CorpusConfig {
        demos_per_user: 4,
        train_per_user: 2,
        degradation: false,
        artefacts: GloveArtefacts { gaps: Some(StreamGaps::flaky_driver()), ..GloveArtefacts::none() },
        ..CorpusConfig::small(23)
    };
    let s = simulate_session(&cfg, "gaps").expect("simulates");
    let train: Vec<_> = s.split.train.iter().filter_map(|id| s.demonstration(id)).collect();
    let test: Vec<_> = s.split.test.iter().filter_map(|id| s.demonstration(id)).collect();
    let missing: usize = test
        .iter()
        .map(|d| grasplab::data::timing::missing_frames(&d.timestamps, pipeline::MAX_MISSING_S).iter().sum::<usize>())
        .sum();
    assert!(missing > 100, "the driver's pauses miss time: {missing} frames");
    let (tm, _) = pipeline::train(&s, &train, &small_spec(), "t", &Control::default()).expect("trains");
    for (d, h) in test.iter().zip(pipeline::recognize(&s, &tm, &test).expect("recognises")) {
        // The segments tile the recorded frames, not the frames with the pauses filled in.
        grasplab::data::demonstration::check_segments(&h.segments, d.frame_count())
            .unwrap_or_else(|e| panic!("{}: {e}", d.id));
        // Live recognition at the recording's own period decodes the pauses
        // as missing time too: its segments, with neighbours of one label
        // joined (the batch decoder joins them across a dropped segment),
        // are recognize's.
        let online = pipeline::online::OnlineModels::new(&s, tm.clone(), &d.user).expect("online models");
        let period = grasplab::data::timing::median_period(&d.timestamps).expect("a period");
        let mut r = online.recognizer(period).expect("a recogniser");
        let mut live: Vec<Segment> = Vec::new();
        for (t, f) in d.timestamps.iter().zip(d.raw.frames()) {
            live.extend(r.push(*t, f).expect("pushes"));
        }
        live.extend(r.finish().expect("finishes"));
        let joined = |v: &[Segment]| {
            let mut out: Vec<(String, usize, usize)> = Vec::new();
            for x in v {
                match out.last_mut() {
                    Some(prev) if prev.0 == x.label => prev.2 = x.end,
                    _ => out.push((x.label.clone(), x.start, x.end)),
                }
            }
            out
        };
        assert_eq!(joined(&live), joined(&h.segments), "{}", d.id);
    }
}
