//! The `grasplab` command line (clap): one module per subcommand.

pub mod bench;
pub mod bench_app;
pub mod experiment_cmd;
pub mod htk;
pub mod import_export;
pub mod progress;
pub mod sample_cmd;
pub mod session_cmds;

use anyhow::Result;
use clap::{Parser, Subcommand};

/// Measures memory for benchmarks and load reports; the binary implements it
/// with its global allocator.
pub trait MemoryProbe {
    /// Bytes allocated now.
    fn current(&self) -> usize;
    /// The most bytes allocated at once since the last reset.
    fn peak(&self) -> usize;
    /// Starts a new peak measurement.
    fn reset_peak(&self);
}

/// A probe that measures nothing (for library callers without an allocator hook).
pub struct NoProbe;

impl MemoryProbe for NoProbe {
    fn current(&self) -> usize {
        0
    }
    fn peak(&self) -> usize {
        0
    }
    fn reset_peak(&self) {}
}

/// Continuous grasp recognition from data-glove and tactile recordings.
#[derive(Debug, Parser)]
#[command(name = "grasplab", version, about, long_about = None)]
pub struct Cli {
    /// What to do; without a subcommand the desktop app opens.
    #[command(subcommand)]
    pub command: Option<Command>,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Simulate a corpus of glove demonstrations into a new session.
    Simulate(session_cmds::SimulateArgs),
    /// Train a model set on a session's training split.
    Train(session_cmds::TrainArgs),
    /// Recognise demonstrations with a trained model set.
    Recognize(session_cmds::RecognizeArgs),
    /// Forced-align transcriptions to get time boundaries.
    Align(session_cmds::AlignArgs),
    /// Score stored hypotheses against the reference labels.
    Evaluate(session_cmds::EvaluateArgs),
    /// Regenerate the bundled sample session.
    Sample(sample_cmd::SampleArgs),
    /// Run the thesis's experiments and print their tables.
    Experiment(experiment_cmd::ExperimentArgs),
    /// Measure the engine's decoding and training speed and memory.
    Bench(bench::BenchArgs),
    /// HTK-compatible tools: init, train, recognize, align, results, export.
    Htk(htk::HtkArgs),
    /// Import CSV recordings or label tiers into a session.
    Import(import_export::ImportArgs),
    /// Export a demonstration's label tiers (EAF, TextGrid, HTK label file).
    Export(import_export::ExportArgs),
}

/// Runs a parsed command line.
pub fn run(cli: Cli, mem: &dyn MemoryProbe) -> Result<()> {
    match cli.command {
        Some(Command::Simulate(a)) => session_cmds::simulate(&a),
        Some(Command::Train(a)) => session_cmds::train(&a),
        Some(Command::Recognize(a)) => session_cmds::recognize(&a),
        Some(Command::Align(a)) => session_cmds::align(&a),
        Some(Command::Evaluate(a)) => session_cmds::evaluate(&a),
        Some(Command::Sample(a)) => sample_cmd::run(&a),
        Some(Command::Experiment(a)) => experiment_cmd::run(&a),
        Some(Command::Bench(a)) => bench::run(&a, mem),
        Some(Command::Htk(a)) => htk::run(&a),
        Some(Command::Import(a)) => import_export::run_import(&a),
        Some(Command::Export(a)) => import_export::run_export(&a),
        None => crate::ui::run_app(crate::ui::default_session_dir()),
    }
}
