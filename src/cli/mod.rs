//! The `grasplab` command line (clap): one module per subcommand.

pub mod adapt_cmd;
pub mod bench;
pub mod bench_app;
pub mod bench_htk;
pub mod bench_live;
pub mod bench_load;
pub mod calibrate_cmd;
pub mod checks;
pub mod classes_cmd;
pub mod crossval_cmd;
pub mod experiment_cmd;
pub mod htk;
pub mod import_export;
pub mod info_cmd;
pub mod live_cmd;
pub mod mask_cmd;
pub mod progress;
pub mod sample_cmd;
pub mod session_cmds;
pub mod stall_watch;

use anyhow::Result;
use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;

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
#[command(name = "grasplab", version, about, long_about = None, args_conflicts_with_subcommands = true)]
pub struct Cli {
    /// What to do; without a subcommand the desktop app opens.
    #[command(subcommand)]
    pub command: Option<Command>,
    /// The app: a session folder to open (`grasplab DIR`, the same as `grasplab app DIR`).
    #[arg(value_name = "DIR")]
    pub session: Option<PathBuf>,
}

/// `grasplab app`.
#[derive(Debug, Clone, Args)]
pub struct AppArgs {
    /// The session folder to open; without it the last session (if it still
    /// loads), else the bundled sample.
    #[arg(value_name = "DIR")]
    pub session: Option<PathBuf>,
    /// Start with the playhead at this time (seconds) of the first demonstration.
    #[arg(long, value_name = "SECONDS")]
    pub at: Option<f64>,
    /// The window's size in points, e.g. `1024x700`.
    #[arg(long, value_name = "WxH", value_parser = parse_size)]
    pub size: Option<[f32; 2]>,
    /// Windows to open at the start.
    #[arg(long, value_enum, value_delimiter = ',')]
    pub show: Vec<crate::ui::StartWindow>,
}

/// `WxH` in points, each between 200 and 10000.
fn parse_size(s: &str) -> Result<[f32; 2], String> {
    let bad = || format!("{s:?} is not a window size WxH such as 1024x700 (each 200 to 10000)");
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    let w: f32 = w.trim().parse().map_err(|_| bad())?;
    let h: f32 = h.trim().parse().map_err(|_| bad())?;
    if !(200.0..=10000.0).contains(&w) || !(200.0..=10000.0).contains(&h) {
        return Err(bad());
    }
    Ok([w, h])
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Open the desktop app (also what no subcommand does).
    App(AppArgs),
    /// Simulate a corpus of glove demonstrations into a new session.
    Simulate(session_cmds::SimulateArgs),
    /// Train a model set on a session's training split.
    Train(session_cmds::TrainArgs),
    /// Recognise demonstrations with a trained model set.
    Recognize(session_cmds::RecognizeArgs),
    /// Adapt a trained model set to one user from that user's demonstrations (MAP, MLLR).
    Adapt(adapt_cmd::AdaptArgs),
    /// Forced-align transcriptions to get time boundaries.
    Align(session_cmds::AlignArgs),
    /// Score stored hypotheses against the reference labels.
    Evaluate(session_cmds::EvaluateArgs),
    /// Leave-users-out evaluation: train on the other users, test on each.
    Crossval(crossval_cmd::CrossvalArgs),
    /// Show or change the session's classes (a taxonomy or your own labels).
    Classes(classes_cmd::ClassesArgs),
    /// Show or change the sensor mask; propose dead sensors.
    Mask(mask_cmd::MaskArgs),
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
    /// Store a user's rest posture (zero offsets) as their calibration.
    Calibrate(calibrate_cmd::CalibrateArgs),
    /// Export a demonstration's label tiers (EAF, TextGrid, HTK label file) or a session as JSON.
    Export(import_export::ExportArgs),
    /// Show what a session holds: users, demonstrations, model sets, recognition runs.
    Info(info_cmd::InfoArgs),
    /// Publish a demonstration as a live glove stream (Lab Streaming Layer).
    Stream(live_cmd::StreamArgs),
    /// Record a live glove stream (LSL) into a session, recognising online.
    Record(live_cmd::RecordArgs),
}

/// Runs a parsed command line.
pub fn run(cli: Cli, mem: &dyn MemoryProbe) -> Result<()> {
    match cli.command {
        Some(Command::Simulate(a)) => session_cmds::simulate(&a),
        Some(Command::Train(a)) => session_cmds::train(&a),
        Some(Command::Recognize(a)) => session_cmds::recognize(&a),
        Some(Command::Adapt(a)) => adapt_cmd::run(&a),
        Some(Command::Align(a)) => session_cmds::align(&a),
        Some(Command::Evaluate(a)) => session_cmds::evaluate(&a),
        Some(Command::Mask(a)) => mask_cmd::run(&a),
        Some(Command::Classes(a)) => classes_cmd::run(&a),
        Some(Command::Crossval(a)) => crossval_cmd::run(&a),
        Some(Command::Sample(a)) => sample_cmd::run(&a),
        Some(Command::Experiment(a)) => experiment_cmd::run(&a),
        Some(Command::Bench(a)) => bench::run(&a, mem),
        Some(Command::Htk(a)) => htk::run(&a),
        Some(Command::Import(a)) => import_export::run_import(&a),
        Some(Command::Calibrate(a)) => calibrate_cmd::run(&a),
        Some(Command::Export(a)) => import_export::run_export(&a),
        Some(Command::Info(a)) => info_cmd::run(&a),
        Some(Command::Stream(a)) => live_cmd::stream(&a),
        Some(Command::Record(a)) => live_cmd::record(&a),
        Some(Command::App(a)) => {
            if let Some(t) = a.at {
                checks::finite("--at", t)?;
            }
            let start = crate::ui::StartOptions { at: a.at, size: a.size, show: a.show };
            crate::ui::run_app_with(a.session, start)
        }
        None => crate::ui::run_app(cli.session),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(args: &[&str]) -> Cli {
        Cli::try_parse_from(args).unwrap_or_else(|e| panic!("{args:?}: {e}"))
    }

    #[test]
    fn a_folder_opens_the_app_on_it_with_or_without_the_app_subcommand() {
        let c = parse(&["grasplab", "some/session"]);
        assert!(c.command.is_none());
        assert_eq!(c.session, Some(PathBuf::from("some/session")));
        match parse(&["grasplab", "app", "other"]).command {
            Some(Command::App(a)) => assert_eq!(a.session, Some(PathBuf::from("other"))),
            other => panic!("{other:?}"),
        }
        let c = parse(&["grasplab"]);
        assert!(c.command.is_none() && c.session.is_none());
        // Subcommands still win over the folder argument.
        assert!(matches!(parse(&["grasplab", "sample"]).command, Some(Command::Sample(_))));
    }
}
