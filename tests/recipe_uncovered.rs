//! The default recipe on a glove whose contact sensors miss a class: the
//! adduction grip holds a card between two fingers and touches no fingertip
//! sensor, so contacts never label it. That class takes its segments from a
//! forced alignment with flat-start models trained on every training
//! demonstration (`pipeline::realigned_start`), the others keep theirs from
//! the contacts, and the class is recognised.

use grasplab::model::train::Control;
use grasplab::pipeline;
use grasplab::sim::{simulate_session, CorpusConfig, GloveArtefacts, GloveLayout};

#[test]
fn a_class_no_contact_sees_is_aligned_with_flat_start_models_and_recognised() {
    let cfg = CorpusConfig {
        users: 3,
        demos_per_user: 10,
        train_per_user: 6,
        grasps_per_demo: 3,
        degradation: false,
        loose_user: None,
        careful_user: None,
        glove: GloveLayout::BendTip,
        // Three of five objects per recording: four in ten recordings have
        // no Add and are labelled by their contacts.
        classes: vec!["PoS", "Tip", "Lat", "PoD", "Add"],
        artefacts: GloveArtefacts { gaps: None, ..GloveArtefacts::real_glove() },
        ..CorpusConfig::thesis(21)
    };
    let mut s = simulate_session(&cfg, "uncovered").expect("simulates");
    // As after `import csv` without labels: the models start from the contacts.
    for d in &mut s.demonstrations {
        d.reference = None;
    }
    let train = s.train_demos();
    let (spec, _) = pipeline::recipe::default_spec_for(&s, s.mask.clone());
    let (tm, cancelled) = pipeline::train(&s, &train, &spec, "recipe", &Control::default()).expect("trains");
    assert!(!cancelled);
    let note = tm
        .report
        .notes
        .iter()
        .find(|n| n.starts_with("labelled segments for few of the occurrences of"))
        .unwrap_or_else(|| panic!("no alignment note in {:#?}", tm.report.notes));
    assert!(note.contains("Add (0 of"), "{note}");
    assert!(note.contains("forced alignment with flat-start models"), "{note}");
    let test = s.test_demos();
    let decoded = pipeline::recognize(&s, &tm, &test).expect("recognises");
    let hyps: Vec<Vec<_>> = decoded.into_iter().map(|d| d.segments).collect();
    let found = hyps.iter().flatten().filter(|seg| seg.label == "Add").count();
    let ev = pipeline::score(&s, &test, &hyps);
    assert!(found > 0, "Add never recognised: {:?}", ev.counts);
    assert!(ev.counts.acc() > 60.0, "accuracy {:.1} %", ev.counts.acc());
}
