//! `grasplab adapt` and `recognize`/`evaluate --adapted` through the binary,
//! on a small simulated session: a model set trained on User1 adapted to
//! User2, and bad input refused with nothing saved.

mod cli_common;
use cli_common::{grasplab, quick_train, s, snapshot};

use grasplab::data::{FeatureSet, Session};
use grasplab::pipeline::TrainedModels;

/// 2 users x 8 demonstrations (4 train), a model set "m" trained on User1 only.
fn trained() -> tempfile::TempDir {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = s(dir.path());
    let r = grasplab(["simulate", "--out", &path, "--users", "2", "--demos", "8", "--train", "4", "--force"]);
    assert!(r.ok, "{}", r.stderr);
    let mut args = quick_train(&path, "m");
    args.extend(["--user", "User1"]);
    let r = grasplab(args);
    assert!(r.ok, "{}", r.stderr);
    dir
}

#[test]
fn adapt_stores_a_set_for_the_user_and_recognize_uses_it() {
    let dir = trained();
    let path = s(dir.path());
    let r =
        grasplab(["adapt", "--session", &path, "--models", "m", "--user", "User2", "--demos", "2", "--name", "m-u2"]);
    assert!(r.ok, "{}", r.stderr);
    assert!(r.stdout.contains("log-likelihood per frame on the adaptation data: before"), "{}", r.stdout);
    assert!(r.stdout.contains("saved model set \"m-u2\" (adapted from \"m\" for User2)"), "{}", r.stdout);
    let session = Session::load(dir.path()).expect("loads");
    let tm = TrainedModels::from_session(&session, "m-u2").expect("stored");
    let a = tm.spec.adapted.expect("records the adaptation");
    assert_eq!((a.user.as_str(), a.base.as_str(), a.demos.len(), a.unsupervised), ("User2", "m", 2, false));
    assert!(TrainedModels::from_session(&session, "m").expect("base").spec.adapted.is_none());
    let r = grasplab(["info", "--session", &path]);
    assert!(
        r.stdout.contains("adapted from \"m\" for User2 (both (bias), supervised, 2 demonstrations)"),
        "{}",
        r.stdout
    );
    // The same name again is refused without --replace.
    let again = ["adapt", "--session", &path, "--models", "m", "--user", "User2", "--demos", "1", "--name", "m-u2"];
    let r = grasplab(again);
    assert!(!r.ok && r.stderr.contains("--replace"), "{}", r.stderr);
    let mut replace = again.to_vec();
    replace.push("--replace");
    assert!(grasplab(replace).ok);

    let r = grasplab(["recognize", "--session", &path, "--models", "m", "--adapted"]);
    assert!(r.ok, "{}", r.stderr);
    assert!(r.stdout.contains("User2: \"m-u2\" (adapted from \"m\")"), "{}", r.stdout);
    assert!(r.stdout.contains("User1: \"m\" (no set adapted from it for this user)"), "{}", r.stdout);
    let session = Session::load(dir.path()).expect("loads");
    for id in &session.split.test {
        let d = session.demonstration(id).expect("demo");
        let want = if d.user == "User2" { "m-u2" } else { "m" };
        assert!(session.results.iter().any(|r| &r.demo == id && r.model_set == want), "{id}");
    }
    let r = grasplab(["evaluate", "--session", &path, "--models", "m", "--adapted"]);
    assert!(r.ok && r.stdout.contains("grasps: Acc") && r.stdout.contains("User2: \"m-u2\""), "{}", r.stdout);
    // Without --adapted the base set's hypotheses are missing for User2's demonstrations.
    let r = grasplab(["evaluate", "--session", &path, "--models", "m"]);
    assert!(!r.ok && r.stderr.contains("has no hypothesis from \"m\""), "{}", r.stderr);
}

#[test]
fn unsupervised_adaptation_reports_rejected_segments() {
    let dir = trained();
    let path = s(dir.path());
    let r = grasplab([
        "adapt",
        "--session",
        &path,
        "--models",
        "m",
        "--user",
        "User2",
        "--demos",
        "2",
        "--unsupervised",
        "--confidence",
        "0",
        "--name",
        "un",
    ]);
    assert!(r.ok, "{}", r.stderr);
    assert!(r.stdout.contains("segments recognised") && r.stdout.contains("rejected by confidence"), "{}", r.stdout);
    let session = Session::load(dir.path()).expect("loads");
    let a = TrainedModels::from_session(&session, "un").expect("stored").spec.adapted.expect("recorded");
    assert!(a.unsupervised && a.confidence == Some(0.0));
    // Unsupervised, the default is one offset per joint angle shared by all
    // models (MLLR of the bias), said in the output and stored.
    assert!(r.stdout.contains("method: mllr (bias)"), "{}", r.stdout);
    assert_eq!(a.method, grasplab::model::adapt::Method::Mllr);
    assert_eq!(a.mllr, Some(grasplab::pipeline::adapt::MllrShape::Bias));
    let r = grasplab(["info", "--session", &path]);
    assert!(r.stdout.contains("(mllr (bias), unsupervised, 2 demonstrations)"), "{}", r.stdout);
    // Asked for, MAP still runs unsupervised; and another shape by name.
    let mut args = vec!["adapt", "--session", &path, "--models", "m", "--user", "User2", "--demos", "2"];
    args.extend(["--unsupervised", "--confidence", "0", "--method", "map", "--name", "un-map"]);
    let r = grasplab(args);
    assert!(r.ok && r.stdout.contains("method: map\n"), "{} {}", r.stdout, r.stderr);
    let mut args = vec!["adapt", "--session", &path, "--models", "m", "--user", "User2", "--demos", "2"];
    args.extend(["--method", "mllr", "--mllr", "diagonal", "--name", "diag"]);
    let r = grasplab(args);
    assert!(r.ok && r.stdout.contains("method: mllr (diagonal)"), "{} {}", r.stdout, r.stderr);
    // --confidence needs --unsupervised.
    let r =
        grasplab(["adapt", "--session", &path, "--user", "User2", "--models", "m", "--confidence", "1", "--name", "x"]);
    assert!(!r.ok, "{}", r.stdout);
}

#[test]
fn bad_input_is_refused_and_nothing_is_saved() {
    let dir = trained();
    let path = s(dir.path());
    let before = snapshot(dir.path());
    let session = Session::load(dir.path()).expect("loads");
    let u1 = session.demonstrations.iter().find(|d| d.user == "User1").expect("demo").id.clone();
    let run = |extra: &[&str]| {
        let mut args = vec!["adapt", "--session", &path];
        args.extend(extra);
        grasplab(args)
    };
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["--models", "m", "--user", "User2", "--demo", &u1, "--name", "x"], "is of user User1, not User2"),
        (vec!["--models", "m", "--user", "Nobody", "--name", "x"], "no user \"Nobody\" (it has: User1, User2)"),
        (vec!["--models", "nope", "--user", "User2", "--name", "x"], "no model set \"nope\" (it has: m)"),
        (vec!["--models", "m", "--user", "User2", "--demos", "0", "--name", "x"], "at least one demonstration"),
        (vec!["--models", "m", "--user", "User2", "--name", "m"], "give the adapted set another name"),
        (vec!["--models", "m", "--user", "User2", "--tau", "nan", "--name", "x"], "--tau NaN"),
        (vec!["--models", "m", "--user", "User2", "--demo", "no_such", "--name", "x"], "no demonstration \"no_such\""),
    ];
    for (args, want) in cases {
        let r = run(&args);
        assert!(!r.ok && r.stderr.contains(want), "{args:?}: {}", r.stderr);
    }
    assert_eq!(snapshot(dir.path()), before, "a refused adaptation changed the session");
    // A model set whose features the session gives with another dimension.
    let mut session = Session::load(dir.path()).expect("loads");
    let rec = session.model_sets.iter_mut().find(|m| m.name == "m").expect("m");
    rec.config["features"] = serde_json::to_value(FeatureSet::Ang.config()).expect("json");
    session.save(dir.path()).expect("saves");
    let before = snapshot(dir.path());
    let r = run(&["--models", "m", "--user", "User2", "--name", "x"]);
    assert!(!r.ok && r.stderr.contains("features per frame"), "{}", r.stderr);
    assert_eq!(snapshot(dir.path()), before);
}
