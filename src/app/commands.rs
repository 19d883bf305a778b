//! Everything the UI can change, as commands split by concern (as Rerun's
//! viewer splits its time-control commands from the rest): panels push them
//! while they draw, and [`super::AppState::apply`] applies them at the end of
//! the frame, so no panel mutates state that another panel is still reading.
//!
//! Each concern is its own enum; `From` impls turn any of them into a
//! [`Command`], so a call site writes `TimeCommand::TogglePlay.into()`.

use std::path::PathBuf;

use super::errors::ConfusionCell;
use super::time::TimeView;
use super::training_run::{AdaptRequest, RunRequest};
use crate::ingest::{DemoImport, TierFormat};
use crate::model::label_edit::LabelEdit;
use crate::model::Segment;

/// The playhead, playback and the timeline's window.
#[derive(Debug, Clone, PartialEq)]
pub enum TimeCommand {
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
    /// Select a span of time (seconds) or clear the selection.
    Select(Option<(f64, f64)>),
    /// Loop playback inside the selection, or stop looping.
    ToggleLoop,
}

/// What is shown.
#[derive(Debug, Clone, PartialEq)]
pub enum ViewCommand {
    /// Show the demonstration at this index of the session.
    SelectDemo(usize),
    /// Show or hide the shortcut window.
    ToggleHelp,
    /// Show a kept training run's hypotheses as a tier below the reference
    /// (by the run's name), or no run tier.
    ShowRun(Option<String>),
    /// Hide a timeline tier (by its name), or show it again.
    ToggleTier(String),
}

/// Label correction and the other changes of the session's data: each
/// becomes one undoable change.
#[derive(Debug, Clone, PartialEq)]
pub enum EditCommand {
    /// Apply an edit to the reference tier of the shown demonstration.
    Label(LabelEdit),
    /// Relabel the reference segment under the playhead.
    RelabelAtCursor(String),
    /// Split the reference segment under the playhead at the playhead.
    SplitAtCursor,
    /// Merge the reference segment under the playhead with the next (true) or previous one.
    MergeAtCursor {
        /// With the next segment; otherwise with the previous one.
        next: bool,
    },
    /// Delete the reference segment under the playhead.
    DeleteAtCursor,
    /// Make the hypothesis the reference of the shown demonstration.
    AcceptHypothesis,
    /// Forced-align the shown demonstration's transcription with the session's
    /// newest model set and make the result its reference.
    AlignTranscription,
    /// Add demonstrations (and new users) read by the import dialog to the open session.
    ImportDemos(DemoImport),
    /// Replace a demonstration's reference labels.
    ReplaceReference {
        /// The demonstration's id.
        demo: String,
        /// The new reference.
        segments: Vec<Segment>,
    },
    /// Undo the last change.
    Undo,
    /// Redo the last undone change.
    Redo,
    /// Apply the edits of the recovery file that was found.
    RestoreRecovery,
    /// Throw the recovery file's edits away.
    DiscardRecovery,
}

/// The File menu, and closing the window.
#[derive(Debug, Clone, PartialEq)]
pub enum FileCommand {
    /// Ask for a session folder and open it.
    OpenSessionDialog,
    /// Open the session in this folder.
    OpenSession(PathBuf),
    /// Save the session where it was opened from.
    Save,
    /// Ask for a folder and save the session there.
    SaveAsDialog,
    /// Save the session into this folder and keep working there.
    SaveAs(PathBuf),
    /// Drop the recent sessions whose folder no longer holds a session.
    ForgetMissingRecent,
    /// Show the CSV import dialog.
    ShowImportDialog,
    /// Show the Record window (live capture over LSL).
    ShowRecordDialog,
    /// Ask for a tier file (EAF, TextGrid, HTK label) and read it.
    ImportTiersDialog,
    /// Read a tier file for the shown demonstration and show its tiers.
    OpenTierFile(PathBuf),
    /// Show the tier export dialog.
    ShowExportDialog,
    /// Write the reference and hypothesis tiers of the shown demonstration
    /// (into the file `dest`) or of every one (into the folder `dest`).
    ExportTiers {
        /// The file format.
        format: TierFormat,
        /// Every demonstration, else the shown one.
        all: bool,
        /// The file or folder.
        dest: PathBuf,
    },
    /// Close the app (the settings are saved on the way out).
    Quit,
    /// The window is being closed (asks first when there are unsaved changes).
    RequestClose,
    /// The answer to "save the changes first?".
    Resolve(Resolution),
}

/// The training window's runs.
#[derive(Debug, Clone, PartialEq)]
pub enum TrainingCommand {
    /// Open or close the training window.
    ToggleWindow,
    /// Start a training run (or sweep) in the background on the open session.
    Start(Box<RunRequest>),
    /// Adapt a model set of the open session to one user in the background
    /// ("Adapt to this user"); the result is a finished run to adopt.
    Adapt(Box<AdaptRequest>),
    /// Turn progressive adaptation on (with the model set, user, options and
    /// test demonstrations of the request) or off: each of the user's
    /// demonstrations accepted as reference then starts a new adaptation.
    Progressive(Option<Box<AdaptRequest>>),
    /// Ask the run under way to stop.
    Cancel,
    /// Use a finished run's models (by its index among the finished runs):
    /// its model set and test-split hypotheses go into the session in memory
    /// and the session is re-scored.
    Adopt(usize),
}

/// The error inspector and the jumps between errors.
#[derive(Debug, Clone, PartialEq)]
pub enum InspectCommand {
    /// Show or hide the error inspector.
    ToggleWindow,
    /// Jump to an error of the inspector's list (its index in [`super::errors::all_errors`]).
    ShowError(usize),
    /// Jump to the next error after the playhead (in this or a later demonstration).
    NextError,
    /// Jump to the previous error.
    PrevError,
    /// Filter the inspector to one confusion cell, or clear the filter.
    Filter(Option<ConfusionCell>),
}

/// The answer to the unsaved-changes question.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Resolution {
    /// Save, then go on.
    Save,
    /// Go on without saving (the edits are dropped).
    Discard,
    /// Do not go on.
    Cancel,
}

/// Declares [`Command`] with one variant per concern, each with its doc
/// comment, and a `From` for each concern's command, so the list of concerns
/// is written once.
macro_rules! commands_by_concern {
    ($($(#[doc = $doc:expr])* $variant:ident($ty:ty)),* $(,)?) => {
        /// One change requested by the UI.
        #[derive(Debug, Clone, PartialEq)]
        pub enum Command {
            $($(#[doc = $doc])* $variant($ty),)*
        }

        $(impl From<$ty> for Command {
            fn from(c: $ty) -> Self {
                Command::$variant(c)
            }
        })*
    };
}

commands_by_concern!(
    /// The playhead, playback, the visible window and the selected span.
    Time(TimeCommand),
    /// Which demonstration and which helper windows are shown.
    View(ViewCommand),
    /// Changes to the open session's data (each one undoable) and undo itself.
    Edit(EditCommand),
    /// Opening, saving, importing, exporting and closing.
    File(FileCommand),
    /// The training runs.
    Training(TrainingCommand),
    /// The error inspector.
    Inspect(InspectCommand),
);
