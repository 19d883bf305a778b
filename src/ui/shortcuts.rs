//! Every keyboard shortcut, in one table: the app consumes them from it at the
//! start of a frame, and the Help window prints the same table.

use egui::{Key, KeyboardShortcut, Modifiers};

use super::commands::Command;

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

/// The table. Shifted variants come before plain ones: egui matches a plain
/// shortcut even while Shift is held, so the first match must be the specific one.
pub fn table() -> Vec<Shortcut> {
    vec![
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
pub const MOUSE: [(&str, &str); 6] = [
    ("Click / drag on the timeline", "Move the current frame"),
    ("Ctrl + scroll on the timeline", "Zoom the timeline about the pointer"),
    ("Scroll, or right-drag, on the timeline", "Pan the timeline"),
    ("Drag in the 3D view", "Orbit the hand"),
    ("Scroll in the 3D view", "Zoom the hand"),
    ("Hover a pad", "Its name and value"),
];

/// Consumes the shortcuts pressed this frame, returning their commands in table order.
pub fn consume(ctx: &egui::Context, table: &[Shortcut]) -> Vec<Command> {
    ctx.input_mut(|i| table.iter().filter(|s| i.consume_shortcut(&s.keys)).map(|s| s.command.clone()).collect())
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
