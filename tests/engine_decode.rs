//! Decoder tests on the thesis network with data drawn from known models:
//! streaming equals batch, a latency bound holds, a wide beam changes nothing.

use grasplab::model::decode::{decode, DecodeConfig, Decoder};
use grasplab::model::network::{LinkWeights, Network};
use grasplab::model::sample::SyntheticTask;
use grasplab::model::{ClassInventory, Grammar, Segment};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn task() -> SyntheticTask {
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    SyntheticTask::new(&ClassInventory::kamakura(), 8, 5, 0.85, 1.2, 12, &mut rng)
}

fn net(t: &SyntheticTask) -> Network {
    let names: Vec<&str> = t.truth.models.iter().map(|m| m.name.as_str()).collect();
    Network::compile(&Grammar::thesis(&names).unwrap(), &t.truth, LinkWeights::Flat).unwrap()
}

/// Streams `frames` and records, for every emitted segment, how many frames
/// after its end it came out.
fn stream(
    t: &SyntheticTask,
    n: &Network,
    cfg: DecodeConfig,
    obs: &grasplab::model::ObsMatrix,
) -> (Vec<Segment>, Vec<usize>) {
    let mut d = Decoder::new(&t.truth, n, cfg).unwrap();
    let (mut out, mut lag) = (Vec::new(), Vec::new());
    for (k, x) in obs.frames().enumerate() {
        d.push(x).unwrap();
        for s in d.take_ready() {
            lag.push(k - s.end);
            out.push(s);
        }
    }
    let (rest, _) = d.finish().unwrap();
    out.extend(rest);
    (out, lag)
}

#[test]
fn streaming_equals_batch_on_the_thesis_network() {
    let t = task();
    let n = net(&t);
    let mut early = 0;
    let mut total = 0;
    for (obs, _, _) in &t.demos {
        let batch = decode(&t.truth, &n, obs, &DecodeConfig::default()).unwrap();
        let (streamed, lag) = stream(&t, &n, DecodeConfig::default(), obs);
        assert_eq!(streamed, batch.segments);
        early += lag.len();
        total += batch.segments.len();
    }
    // Most segments are certain long before the recording ends.
    assert!(early * 2 > total, "{early} of {total} segments were emitted before the end");
}

#[test]
fn a_latency_bound_is_kept_and_the_output_still_tiles_the_frames() {
    let t = task();
    let n = net(&t);
    let bound = 30;
    for (obs, _, _) in &t.demos {
        let (segs, lag) = stream(&t, &n, DecodeConfig { max_latency: Some(bound), ..Default::default() }, obs);
        // The best path's oldest segment is forced out once it ended `bound`
        // frames ago, and the check runs every few frames.
        assert!(lag.iter().all(|&l| l <= bound + 8), "lags {lag:?}");
        assert_eq!(segs.first().map(|s| s.start), Some(0));
        assert_eq!(segs.last().map(|s| s.end), Some(obs.len() - 1));
        for w in segs.windows(2) {
            assert_eq!(w[0].end + 1, w[1].start);
        }
    }
}

/// A margin wider than any score gap keeps every path: the exact result,
/// decided when the exact decoder decides. A narrow one decides sooner and
/// still tiles the frames.
#[test]
fn a_decision_margin_decides_sooner_and_a_wide_one_changes_nothing() {
    let t = task();
    let n = net(&t);
    let (mut exact_lag, mut narrow_lag) = (Vec::new(), Vec::new());
    for (obs, _, _) in &t.demos {
        let exact = stream(&t, &n, DecodeConfig::default(), obs);
        let wide = stream(&t, &n, DecodeConfig { decision_margin: Some(1e12), ..Default::default() }, obs);
        assert_eq!(wide, exact);
        let (segs, lag) = stream(&t, &n, DecodeConfig { decision_margin: Some(1.0), ..Default::default() }, obs);
        assert_eq!(segs.first().map(|s| s.start), Some(0));
        assert_eq!(segs.last().map(|s| s.end), Some(obs.len() - 1));
        for w in segs.windows(2) {
            assert_eq!(w[0].end + 1, w[1].start);
        }
        exact_lag.extend(exact.1);
        narrow_lag.extend(lag);
    }
    let mean = |v: &[usize]| v.iter().sum::<usize>() as f64 / v.len().max(1) as f64;
    assert!(
        mean(&narrow_lag) < mean(&exact_lag),
        "a narrow margin waited {:.1} frames on average, the exact decoder {:.1}",
        mean(&narrow_lag),
        mean(&exact_lag)
    );
}

#[test]
fn a_wide_beam_gives_the_unpruned_result() {
    let t = task();
    let n = net(&t);
    for (obs, _, _) in t.demos.iter().take(4) {
        let full = decode(&t.truth, &n, obs, &DecodeConfig::default()).unwrap();
        let beam = decode(&t.truth, &n, obs, &DecodeConfig { beam: Some(1e6), ..Default::default() }).unwrap();
        assert_eq!(full, beam);
    }
}

#[test]
fn the_true_models_recognise_their_own_data() {
    let t = task();
    let n = net(&t);
    for (obs, truth, _) in &t.demos {
        let d = decode(&t.truth, &n, obs, &DecodeConfig::default()).unwrap();
        let hyp: Vec<&str> =
            d.segments.iter().map(|s| s.label.as_str()).filter(|l| *l != "GARBAGE" && *l != "SIL").collect();
        let want: Vec<&str> =
            truth.iter().map(|s| s.label.as_str()).filter(|l| *l != "GARBAGE" && *l != "SIL").collect();
        assert_eq!(hyp, want);
    }
}
