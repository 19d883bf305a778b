//! The File menu. Its entries are a list ([`file_menu_entries`]) of labels
//! and the [`Command`]s they push, so adding one (Save, Save As…) is one more
//! line there; the Help window and the tests read the same list.
//!
//! Entries that need a path push a `…Dialog` command; applying it returns an
//! "ask for a folder/file" effect, the shell opens the path window
//! ([`super::path_prompt`]: a typed path with completion, or the native
//! dialog) and its answer is the command that does the work.

use std::path::PathBuf;

use crate::app::settings::is_session_dir;
use crate::app::{Command, FileCommand};

/// The label of the recent-sessions submenu.
pub const OPEN_RECENT: &str = "Open recent";
/// The label of the entry that drops recent sessions that are gone.
pub const FORGET_MISSING: &str = "Forget missing sessions";

/// One line of the File menu.
#[derive(Debug, Clone, PartialEq)]
pub enum MenuEntry {
    /// A button that pushes a command.
    Action {
        /// The text.
        label: &'static str,
        /// The shortcut, shown beside the text.
        shortcut: Option<&'static str>,
        /// What it does.
        command: Command,
    },
    /// The "Open recent" submenu.
    Recent,
    /// A separator line.
    Separator,
}

fn action(label: &'static str, shortcut: Option<&'static str>, command: Command) -> MenuEntry {
    MenuEntry::Action { label, shortcut, command }
}

/// The File menu, top to bottom.
pub fn file_menu_entries() -> Vec<MenuEntry> {
    vec![
        action("Open session…", Some("Ctrl+O"), FileCommand::OpenSessionDialog.into()),
        MenuEntry::Recent,
        action("Save", Some("Ctrl+S"), FileCommand::Save.into()),
        action("Save as…", Some("Ctrl+Shift+S"), FileCommand::SaveAsDialog.into()),
        MenuEntry::Separator,
        action("Import CSV…", None, FileCommand::ShowImportDialog.into()),
        action("Import tiers (EAF/TextGrid/HTK label/label sheet)…", None, FileCommand::ImportTiersDialog.into()),
        action("Export tiers…", None, FileCommand::ShowExportDialog.into()),
        action("Record from LSL…", None, FileCommand::ShowRecordDialog.into()),
        MenuEntry::Separator,
        action("Quit", Some("Ctrl+Q"), FileCommand::Quit.into()),
    ]
}

/// The labels of the File menu's entries (the submenu by its title).
pub fn entry_labels(entries: &[MenuEntry]) -> Vec<&'static str> {
    entries
        .iter()
        .filter_map(|e| match e {
            MenuEntry::Action { label, .. } => Some(*label),
            MenuEntry::Recent => Some(OPEN_RECENT),
            MenuEntry::Separator => None,
        })
        .collect()
}

/// The text of a recent session's entry: its folder, marked when it no
/// longer holds a session.
pub fn recent_label(dir: &std::path::Path) -> String {
    if is_session_dir(dir) {
        dir.display().to_string()
    } else {
        format!("{} (missing)", dir.display())
    }
}

/// Draws the File menu into a menu bar.
pub fn file_menu_ui(ui: &mut egui::Ui, entries: &[MenuEntry], recent: &[PathBuf], commands: &mut Vec<Command>) {
    ui.menu_button("File", |ui| {
        for entry in entries {
            match entry {
                MenuEntry::Action { label, shortcut, command } => {
                    let mut button = egui::Button::new(*label);
                    if let Some(s) = shortcut {
                        button = button.shortcut_text(*s);
                    }
                    if ui.add(button).clicked() {
                        commands.push(command.clone());
                        ui.close();
                    }
                }
                MenuEntry::Recent => recent_ui(ui, recent, commands),
                MenuEntry::Separator => {
                    ui.separator();
                }
            }
        }
    });
}

fn recent_ui(ui: &mut egui::Ui, recent: &[PathBuf], commands: &mut Vec<Command>) {
    ui.menu_button(OPEN_RECENT, |ui| {
        if recent.is_empty() {
            ui.add_enabled(false, egui::Button::new("No recent sessions"));
            return;
        }
        let mut missing = false;
        for dir in recent {
            // A folder that is gone is listed greyed out, so the list does
            // not silently change under the user; "Forget" drops them.
            let present = is_session_dir(dir);
            missing |= !present;
            if ui.add_enabled(present, egui::Button::new(recent_label(dir))).clicked() {
                commands.push(FileCommand::OpenSession(dir.clone()).into());
                ui.close();
            }
        }
        if missing {
            ui.separator();
            if ui.button(FORGET_MISSING).clicked() {
                commands.push(FileCommand::ForgetMissingRecent.into());
                ui.close();
            }
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_menu_lists_every_file_action_once() {
        let labels = entry_labels(&file_menu_entries());
        assert_eq!(
            labels,
            [
                "Open session…",
                OPEN_RECENT,
                "Save",
                "Save as…",
                "Import CSV…",
                "Import tiers (EAF/TextGrid/HTK label/label sheet)…",
                "Export tiers…",
                "Record from LSL…",
                "Quit"
            ]
        );
    }

    #[test]
    fn missing_recent_folders_are_marked() {
        let sample = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("sessions/sample");
        assert!(!recent_label(&sample).ends_with("(missing)"));
        assert!(recent_label(std::path::Path::new("/no/such/session")).ends_with("(missing)"));
    }
}
