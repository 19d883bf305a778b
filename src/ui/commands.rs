//! Everything the UI can change, as commands: panels push them while they draw,
//! and [`super::GraspApp`] applies them at the end of the frame (as Rerun's
//! viewer does with its time-control commands), so no panel mutates state that
//! another panel is still reading.

use std::path::PathBuf;

use super::timeline::TimeView;
use super::training_run::RunRequest;

/// One change requested by the UI.
#[derive(Debug, Clone, PartialEq)]
pub enum Command {
    /// Show the demonstration at this index of the session.
    SelectDemo(usize),
    /// Move the playhead to a time (seconds from the first frame).
    Seek(f64),
    /// Move the playhead by whole frames (negative: back).
    StepFrames(i64),
    /// Start or stop playback.
    TogglePlay,
    /// Set the playback speed (clamped to 0.1x-4x).
    SetSpeed(f32),
    /// Double or halve the speed.
    ScaleSpeed(f32),
    /// To the first frame.
    JumpStart,
    /// To the last frame.
    JumpEnd,
    /// To the start of the next reference segment.
    NextSegment,
    /// To the start of the previous reference segment (or of the current one).
    PrevSegment,
    /// Show this window of time in the timeline.
    SetView(TimeView),
    /// Show the whole recording in the timeline.
    ZoomToFit,
    /// Show or hide the shortcut window.
    ToggleHelp,
    /// Ask for a session folder and open it.
    OpenSessionDialog,
    /// Open the session in this folder.
    OpenSession(PathBuf),
    /// Close the error window.
    DismissError,
    /// Open or close the training window.
    ToggleTraining,
    /// Start a training run (or sweep) in the background on the open session.
    StartTraining(Box<RunRequest>),
    /// Ask the run under way to stop.
    CancelTraining,
    /// Use a finished run's models (by its index among the finished runs):
    /// its model set and test-split hypotheses go into the session in memory
    /// and the session is re-scored.
    AdoptRun(usize),
}
