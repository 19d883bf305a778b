//! Every keyboard shortcut, in one table: the app consumes them from it at the
//! start of a frame, and the Help window prints the same table.

use egui::{Key, KeyboardShortcut, Modifiers};

use super::commands::Command;
use crate::model::ClassInventory;

/// One shortcut: its keys, what it does, and the words the Help window shows.
pub struct Shortcut {
    /// The keys.
    pub keys: KeyboardShortcut,
    /// The command it pushes.
    pub command: Command,
    /// What it does, for the Help window.
    pub description: &'static str,
}

const fn sc(modifiers: Modifiers, key: Key) -> KeyboardShortcut {
    KeyboardShortcut::new(modifiers, key)
}

/// The keys that relabel, in the order of the class inventory: 1-9 and 0,
/// then the same with Shift.
const CLASS_KEYS: [Key; 10] =
    [Key::Num1, Key::Num2, Key::Num3, Key::Num4, Key::Num5, Key::Num6, Key::Num7, Key::Num8, Key::Num9, Key::Num0];

/// The table for a session with these classes: [`table`] and one relabel key per class.
pub fn table_for(inventory: &ClassInventory) -> Vec<Shortcut> {
    let names: Vec<&str> = inventory.names().collect();
    let mut out = Vec::new();
    // Shifted first (see `table`).
    for (shift, chunk) in [(true, names.iter().skip(10).take(10)), (false, names.iter().skip(0).take(10))] {
        for (key, name) in CLASS_KEYS.iter().zip(chunk) {
            let m = if shift { Modifiers::SHIFT } else { Modifiers::NONE };
            out.push(Shortcut {
                keys: sc(m, *key),
                command: Command::RelabelAtCursor((*name).to_string()),
                description: Box::leak(
                    format!("Relabel the reference segment at the playhead as {name}").into_boxed_str(),
                ),
            });
        }
    }
    let mut t = table();
    t.extend(out);
    t
}

/// The table. Shifted variants come before plain ones: egui matches a plain
/// shortcut even while Shift is held, so the first match must be the specific one.
pub fn table() -> Vec<Shortcut> {
    vec![
        Shortcut {
            keys: sc(Modifiers::COMMAND.plus(Modifiers::SHIFT), Key::Z),
            command: Command::Redo,
            description: "Redo",
        },
        Shortcut { keys: sc(Modifiers::COMMAND, Key::Y), command: Command::Redo, description: "Redo" },
        Shortcut { keys: sc(Modifiers::COMMAND, Key::Z), command: Command::Undo, description: "Undo the last change" },
        Shortcut {
            keys: sc(Modifiers::COMMAND.plus(Modifiers::SHIFT), Key::S),
            command: Command::SaveAsDialog,
            description: "Save the session into another folder",
        },
        Shortcut { keys: sc(Modifiers::COMMAND, Key::S), command: Command::Save, description: "Save the session" },
        Shortcut {
            keys: sc(Modifiers::NONE, Key::S),
            command: Command::SplitAtCursor,
            description: "Split the reference segment at the playhead",
        },
        Shortcut {
            keys: sc(Modifiers::SHIFT, Key::M),
            command: Command::MergeAtCursor { next: false },
            description: "Merge the reference segment at the playhead with the previous one",
        },
        Shortcut {
            keys: sc(Modifiers::NONE, Key::M),
            command: Command::MergeAtCursor { next: true },
            description: "Merge the reference segment at the playhead with the next one",
        },
        Shortcut {
            keys: sc(Modifiers::NONE, Key::Delete),
            command: Command::DeleteAtCursor,
            description: "Delete the reference segment at the playhead",
        },
        Shortcut {
            keys: sc(Modifiers::SHIFT, Key::N),
            command: Command::PrevError,
            description: "Previous recognition error",
        },
        Shortcut {
            keys: sc(Modifiers::NONE, Key::N),
            command: Command::NextError,
            description: "Next recognition error",
        },
        Shortcut {
            keys: sc(Modifiers::NONE, Key::E),
            command: Command::ToggleInspector,
            description: "Show / hide the error inspector",
        },
        Shortcut {
            keys: sc(Modifiers::NONE, Key::L),
            command: Command::ToggleLoop,
            description: "Loop playback inside the selection (Shift-drag on the timeline selects)",
        },
        Shortcut {
            keys: sc(Modifiers::NONE, Key::Escape),
            command: Command::Select(None),
            description: "Clear the selection",
        },
        Shortcut { keys: sc(Modifiers::NONE, Key::Space), command: Command::TogglePlay, description: "Play / pause" },
        Shortcut {
            keys: sc(Modifiers::SHIFT, Key::ArrowRight),
            command: Command::StepFrames(10),
            description: "Ten frames forward",
        },
        Shortcut {
            keys: sc(Modifiers::SHIFT, Key::ArrowLeft),
            command: Command::StepFrames(-10),
            description: "Ten frames back",
        },
        Shortcut {
            keys: sc(Modifiers::NONE, Key::ArrowRight),
            command: Command::StepFrames(1),
            description: "One frame forward",
        },
        Shortcut {
            keys: sc(Modifiers::NONE, Key::ArrowLeft),
            command: Command::StepFrames(-1),
            description: "One frame back",
        },
        Shortcut {
            keys: sc(Modifiers::NONE, Key::PageDown),
            command: Command::NextSegment,
            description: "Start of the next reference segment",
        },
        Shortcut {
            keys: sc(Modifiers::NONE, Key::PageUp),
            command: Command::PrevSegment,
            description: "Start of this (or the previous) reference segment",
        },
        Shortcut { keys: sc(Modifiers::NONE, Key::Home), command: Command::JumpStart, description: "First frame" },
        Shortcut { keys: sc(Modifiers::NONE, Key::End), command: Command::JumpEnd, description: "Last frame" },
        Shortcut {
            keys: sc(Modifiers::NONE, Key::Plus),
            command: Command::ScaleSpeed(2.0),
            description: "Play twice as fast",
        },
        Shortcut {
            keys: sc(Modifiers::NONE, Key::Equals),
            command: Command::ScaleSpeed(2.0),
            description: "Play twice as fast",
        },
        Shortcut {
            keys: sc(Modifiers::NONE, Key::Minus),
            command: Command::ScaleSpeed(0.5),
            description: "Play half as fast",
        },
        Shortcut {
            keys: sc(Modifiers::NONE, Key::F),
            command: Command::ZoomToFit,
            description: "Timeline: zoom to fit",
        },
        Shortcut {
            keys: sc(Modifiers::COMMAND, Key::O),
            command: Command::OpenSessionDialog,
            description: "Open a session folder",
        },
        Shortcut { keys: sc(Modifiers::COMMAND, Key::Q), command: Command::Quit, description: "Quit" },
        Shortcut {
            keys: sc(Modifiers::NONE, Key::F1),
            command: Command::ToggleHelp,
            description: "Show / hide this window",
        },
    ]
}

/// Mouse gestures, for the Help window (they are handled by the panels).
pub const MOUSE: [(&str, &str); 9] = [
    ("Click / drag on the timeline", "Move the current frame"),
    ("Drag a boundary of the reference tier", "Move it (a shared boundary moves both neighbours)"),
    ("Right-click a segment", "Relabel, split, merge, insert, delete; accept the hypothesis; align"),
    ("Shift + drag on the timeline", "Select a span (to insert a segment or loop)"),
    ("Ctrl + scroll on the timeline", "Zoom the timeline about the pointer"),
    ("Scroll, or right-drag, on the timeline", "Pan the timeline"),
    ("Drag in the 3D view", "Orbit the hand"),
    ("Scroll in the 3D view", "Zoom the hand"),
    ("Hover a pad", "Its name and value"),
];

/// Consumes the shortcuts pressed this frame, returning their commands in table order.
/// While a text field has the keyboard, only shortcuts with Ctrl/Cmd or a function
/// key apply, so typing a digit or an S into a field never edits labels.
pub fn consume(ctx: &egui::Context, table: &[Shortcut]) -> Vec<Command> {
    let typing = ctx.egui_wants_keyboard_input();
    ctx.input_mut(|i| {
        table
            .iter()
            .filter(|s| !typing || s.keys.modifiers.command || matches!(s.keys.logical_key, Key::F1))
            .filter(|s| i.consume_shortcut(&s.keys))
            .map(|s| s.command.clone())
            .collect()
    })
}

/// The Help window: the shortcut table and the mouse gestures.
pub fn help_window(ctx: &egui::Context, open: &mut bool, table: &[Shortcut]) {
    egui::Window::new("Help: shortcuts").open(open).resizable(false).show(ctx, |ui| {
        egui::Grid::new("shortcut_grid").striped(true).show(ui, |ui| {
            for s in table {
                ui.monospace(ctx.format_shortcut(&s.keys));
                ui.label(s.description);
                ui.end_row();
            }
            for (gesture, what) in MOUSE {
                ui.monospace(gesture);
                ui.label(what);
                ui.end_row();
            }
        });
    });
}
