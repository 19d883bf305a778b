//! `grasplab bench`: the engine's speed and memory, printed as figures.
//!
//! Decoding is measured on the thesis's network (14 grasp models, RLS,
//! GARBAGE and SIL, 9 emitting states each, one Gaussian per state) over
//! 33-dimensional features (Ang + Tac + TacMax); training as one embedded
//! Baum-Welch iteration over a thesis-size training set (112 demonstrations,
//! about 150,000 frames). The data are drawn from random true models with the
//! thesis's label structure, so the figures depend only on the engine.

use super::MemoryProbe;
use crate::model::decode::{DecodeConfig, Decoder};
use crate::model::network::{LinkWeights, Network};
use crate::model::sample::SyntheticTask;
use crate::model::train::{embedded_iteration, flat_start, Control, Example, ReestConfig, TranscriptionPrep};
use crate::model::{ClassInventory, Grammar, Topology, TopologyConfig};
use anyhow::{Context, Result};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use std::time::Instant;

/// Settings of a benchmark run.
#[derive(Debug, Clone, clap::Args)]
pub struct BenchArgs {
    /// Frames to decode per repetition.
    #[arg(long, default_value_t = 200_000)]
    pub frames: usize,
    /// Training demonstrations.
    #[arg(long, default_value_t = 112)]
    pub demos: usize,
    /// Repetitions; the median is reported.
    #[arg(long, default_value_t = 5)]
    pub repeat: usize,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
    /// Another benchmark instead of the engine's.
    #[command(subcommand)]
    pub case: Option<BenchCase>,
}

/// The benchmarks besides the engine's.
#[derive(Debug, Clone, clap::Subcommand)]
pub enum BenchCase {
    /// The desktop app on a one-hour demonstration: open time, UI work per frame.
    App(super::bench_app::BenchAppArgs),
    /// Adaptation time from 5 demonstrations of a new user (MAP, MLLR, both; supervised and unsupervised).
    Adapt(super::adapt_cmd::BenchAdaptArgs),
    /// Simulate a corpus ten times the thesis's and train on it, printing time and peak memory.
    Load(super::bench_load::BenchLoadArgs),
    /// `htk recognize` on one long parameter file, streamed: time and peak memory.
    Htk(super::bench_htk::BenchHtkArgs),
    /// Live capture over LSL at 100 Hz with online recognition: segment latency and samples lost.
    Live(super::bench_live::BenchLiveArgs),
}

/// The figures a run prints.
#[derive(Debug, Clone, Serialize)]
pub struct BenchReport {
    /// Decoding: frames per repetition.
    pub decode_frames: usize,
    /// Decoding: median seconds.
    pub decode_seconds_median: f64,
    /// Decoding: frames per second (one core).
    pub decode_frames_per_second: f64,
    /// Decoding: times faster than real time at 100 Hz.
    pub decode_real_time_factor: f64,
    /// Decoding: peak bytes allocated while decoding, per frame decoded (the
    /// observations themselves excluded).
    pub decode_bytes_per_frame: f64,
    /// Training: demonstrations.
    pub train_demos: usize,
    /// Training: frames.
    pub train_frames: usize,
    /// Training: median seconds of one embedded iteration.
    pub train_iteration_seconds_median: f64,
    /// Training: worker threads.
    pub train_threads: usize,
    /// Training: peak bytes allocated during an iteration, per training frame.
    pub train_bytes_per_frame: f64,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The thesis topology for the benchmark: 9 emitting states for every model,
/// silence included.
fn thesis_topology() -> TopologyConfig {
    let mut t = TopologyConfig::with_states(9);
    t.silence = Topology::LeftToRight { states: 9, skip: false };
    t
}

/// Runs the benchmark and prints it.
pub fn run(args: &BenchArgs, mem: &dyn MemoryProbe) -> Result<()> {
    match &args.case {
        Some(BenchCase::App(a)) => return super::bench_app::run(a),
        Some(BenchCase::Adapt(a)) => return super::adapt_cmd::bench(a),
        Some(BenchCase::Load(a)) => {
            return super::bench_load::run(&super::bench_load::BenchCommand::Load(a.clone()), mem)
        }
        Some(BenchCase::Htk(a)) => return super::bench_htk::run(a, mem),
        Some(BenchCase::Live(a)) => return super::bench_live::run(a),
        None => {}
    }
    let report = measure(args, mem)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print!("{}", render(&report));
    }
    Ok(())
}

/// Measures decoding and training.
pub fn measure(args: &BenchArgs, mem: &dyn MemoryProbe) -> Result<BenchReport> {
    let inv = ClassInventory::kamakura();
    let topo = thesis_topology();
    let dim = 33;
    let mut rng = ChaCha8Rng::seed_from_u64(2002);
    // Mean state duration of about 15 frames: 9-state models take ~1.3 s, and
    // a demonstration of three grasps ~1,340 frames, as in the thesis's
    // 150,000 frames over 112 demonstrations.
    let task = SyntheticTask::new(&inv, dim, 9, 0.933, 1.0, args.demos.max(1), &mut rng);
    let models = {
        let mut t = task.truth.clone();
        // The true models use 3-state silence; rebuild with the benchmark topology.
        let init = t.models[0].states[0].components[0].clone();
        let sil_idx = t.index_of("SIL").context("no SIL model")?;
        t.models[sil_idx] = crate::model::Hmm::new("SIL", &topo.silence, &init);
        t
    };
    let names: Vec<&str> = models.models.iter().map(|m| m.name.as_str()).collect();
    let grammar = Grammar::thesis(&names)?;
    let net = Network::compile(&grammar, &models, LinkWeights::Flat)?;

    // Decoding: stream the demonstrations' frames, cycling, through one decoder.
    let frames: Vec<&[f64]> = task.demos.iter().flat_map(|(o, _, _)| o.frames()).collect();
    let n = args.frames.max(1);
    let mut times = Vec::new();
    let mut peak_per_frame = 0.0f64;
    for _ in 0..args.repeat.max(1) {
        mem.reset_peak();
        let base = mem.current();
        let start = Instant::now();
        let mut dec = Decoder::new(&models, &net, DecodeConfig::default())?;
        let mut emitted = 0usize;
        for k in 0..n {
            dec.push(frames[k % frames.len()])?;
            emitted += dec.take_ready().len();
        }
        let (rest, _) = dec.finish()?;
        std::hint::black_box((emitted, rest));
        times.push(start.elapsed().as_secs_f64());
        let per = mem.peak().saturating_sub(base) as f64 / n as f64;
        peak_per_frame = peak_per_frame.max(per);
    }
    let dsec = median(times);

    // Training: one embedded iteration from a flat start.
    let ex: Vec<Example<'_>> =
        task.demos.iter().map(|(obs, _, words)| Example { id: "", obs, labels: words, segments: None }).collect();
    let train_frames: usize = ex.iter().map(|e| e.obs.len()).sum();
    let set = flat_start(&inv, &topo, &ex, 0.01)?;
    let prep = TranscriptionPrep::default();
    let trans: Vec<Vec<String>> = ex.iter().map(|e| prep.apply(e.labels, &inv)).collect();
    // Start from a trained-looking model so the occupancies are realistic.
    let (set, _) = embedded_iteration(&set, &ex, &trans, &ReestConfig::default(), 1, &Control::default(), &|_| {})?;
    let mut ttimes = Vec::new();
    let mut tpeak = 0.0f64;
    for _ in 0..args.repeat.clamp(1, 3) {
        mem.reset_peak();
        let base = mem.current();
        let start = Instant::now();
        let out = embedded_iteration(&set, &ex, &trans, &ReestConfig::default(), 1, &Control::default(), &|_| {})?;
        ttimes.push(start.elapsed().as_secs_f64());
        std::hint::black_box(out);
        tpeak = tpeak.max(mem.peak().saturating_sub(base) as f64 / train_frames.max(1) as f64);
    }
    Ok(BenchReport {
        decode_frames: n,
        decode_seconds_median: dsec,
        decode_frames_per_second: n as f64 / dsec,
        decode_real_time_factor: n as f64 / dsec / 100.0,
        decode_bytes_per_frame: peak_per_frame,
        train_demos: ex.len(),
        train_frames,
        train_iteration_seconds_median: median(ttimes),
        train_threads: rayon::current_num_threads(),
        train_bytes_per_frame: tpeak,
    })
}

/// The report as text.
pub fn render(r: &BenchReport) -> String {
    format!(
        "decoding: thesis network (14 grasps + RLS + GARBAGE + SIL, 9 emitting states each), 33 features, 1 Gaussian per state\n\
         \x20 {} frames, median {:.3} s: {:.0} frames/s on one core, {:.0}x real time at 100 Hz\n\
         \x20 memory: {:.1} bytes per frame decoded (peak allocation above the start, observations excluded)\n\
         embedded Baum-Welch: {} demonstrations, {} frames, {} threads\n\
         \x20 one iteration, median {:.3} s\n\
         \x20 memory: {:.0} bytes per training frame (peak allocation during the iteration)\n",
        r.decode_frames,
        r.decode_seconds_median,
        r.decode_frames_per_second,
        r.decode_real_time_factor,
        r.decode_bytes_per_frame,
        r.train_demos,
        r.train_frames,
        r.train_threads,
        r.train_iteration_seconds_median,
        r.train_bytes_per_frame,
    )
}
