//! What applying a command asks of the shell: the reducer
//! ([`super::AppState::apply`]) never opens a dialog or talks to the window
//! system; it returns [`Effect`]s, and the UI carries them out (and turns a
//! dialog's answer into the command that does the work, which is what tests
//! push directly, since native dialogs cannot run there).

use std::path::PathBuf;

use super::tier_file::TierFile;

/// One thing for the shell to do after a command.
#[derive(Debug, Clone, PartialEq)]
pub enum Effect {
    /// Ask for a folder; the answer becomes a command (see [`FolderPurpose`]).
    AskFolder(FolderPurpose),
    /// Ask for a file; the answer becomes a command (see [`FilePurpose`]).
    AskFile(FilePurpose),
    /// Close the window (the user agreed, or nothing was unsaved).
    Close,
    /// Keep the window open: a close was requested, and a question is asked first.
    CancelClose,
    /// Draw another frame soon (playback started).
    Repaint,
    /// Show an error window.
    ShowError {
        /// Its title.
        title: &'static str,
        /// The message.
        text: String,
    },
    /// Show one of the File menu's windows.
    Show(Window),
}

/// What a folder is asked for.
#[derive(Debug, Clone, PartialEq)]
pub enum FolderPurpose {
    /// A session to open ([`super::FileCommand::OpenSession`]).
    OpenSession {
        /// Where the dialog starts.
        start: PathBuf,
    },
    /// Where to save the session ([`super::FileCommand::SaveAs`]).
    SaveAs {
        /// Where the dialog starts.
        start: PathBuf,
    },
}

/// What a file is asked for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FilePurpose {
    /// A tier file whose tier replaces the shown demonstration's reference
    /// ([`super::FileCommand::OpenTierFile`]).
    ImportTiers,
}

/// A File-menu window to show.
#[derive(Debug, Clone, PartialEq)]
pub enum Window {
    /// The CSV import dialog.
    ImportCsv,
    /// The tier export dialog.
    ExportTiers,
    /// The Record window (live capture over LSL).
    Record,
    /// The tiers of a file just read, to choose the new reference from.
    TierImport(TierFile),
}
