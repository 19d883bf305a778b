//! The Help window: every shortcut of the table in use ([`super::shortcuts`])
//! grouped by task (playback, navigation, editing, labels, windows and
//! files) and the mouse gestures, with a search field; it scrolls when it is
//! taller than the window.

use super::shortcuts::{Shortcut, GROUPS, MOUSE};
use super::windows::{AppWindow, WindowContext};
use crate::app::{Command, ViewCommand};

/// The Help window. Its open flag is the view's (F1 toggles it); closing it
/// pushes the toggle. It keeps only the search text.
#[derive(Debug, Default)]
pub struct HelpWindow {
    /// What the search field holds: rows whose keys or description contain
    /// it (ignoring case) are shown.
    pub search: String,
}

/// Whether a row matches the search text (empty: every row).
pub fn matches(search: &str, keys: &str, what: &str) -> bool {
    let s = search.trim().to_lowercase();
    s.is_empty() || keys.to_lowercase().contains(&s) || what.to_lowercase().contains(&s)
}

/// The rows of one group that match, as (keys, description).
pub fn group_rows<'a>(ctx: &egui::Context, table: &'a [Shortcut], group: &str, search: &str) -> Vec<(String, &'a str)> {
    table
        .iter()
        .filter(|s| s.group() == group)
        .map(|s| (ctx.format_shortcut(&s.keys), s.description))
        .filter(|(k, d)| matches(search, k, d))
        .collect()
}

impl AppWindow for HelpWindow {
    fn show(&mut self, ctx: &egui::Context, app: &WindowContext<'_>, commands: &mut Vec<Command>) {
        let shown = app.state.view.help_shown();
        let mut open = shown;
        // Never taller than the window: the list scrolls instead.
        let max_height = (ctx.content_rect().height() - 80.0).max(120.0);
        egui::Window::new("Help: shortcuts").open(&mut open).resizable(true).max_height(max_height).show(ctx, |ui| {
            ui.horizontal(|ui| {
                let l = ui.label("Search:");
                ui.add(egui::TextEdit::singleline(&mut self.search).hint_text("a key or a word").desired_width(200.0))
                    .labelled_by(l.id);
            });
            ui.separator();
            egui::ScrollArea::vertical().max_height(max_height - 60.0).show(ui, |ui| {
                let mut any = false;
                for group in GROUPS {
                    let rows = group_rows(ctx, app.shortcuts, group, &self.search);
                    if rows.is_empty() {
                        continue;
                    }
                    any = true;
                    ui.strong(group);
                    egui::Grid::new(("shortcut_grid", group)).striped(true).num_columns(2).show(ui, |ui| {
                        for (keys, what) in rows {
                            ui.monospace(keys);
                            ui.label(what);
                            ui.end_row();
                        }
                    });
                    ui.add_space(6.0);
                }
                let mouse: Vec<&(&str, &str)> = MOUSE.iter().filter(|(g, w)| matches(&self.search, g, w)).collect();
                if !mouse.is_empty() {
                    any = true;
                    ui.strong("Mouse");
                    egui::Grid::new("mouse_grid").striped(true).num_columns(2).show(ui, |ui| {
                        for (gesture, what) in mouse {
                            ui.monospace(*gesture);
                            ui.label(*what);
                            ui.end_row();
                        }
                    });
                }
                if !any {
                    ui.label(format!("Nothing matches {:?}.", self.search));
                }
            });
        });
        if open != shown {
            commands.push(ViewCommand::ToggleHelp.into());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ui::shortcuts::table;

    #[test]
    fn every_shortcut_is_in_one_group_in_a_fixed_order_and_search_filters() {
        let ctx = egui::Context::default();
        let t = table();
        let all: usize = GROUPS.iter().map(|g| group_rows(&ctx, &t, g, "").len()).sum();
        assert_eq!(all, t.len(), "every shortcut is listed once");
        for g in GROUPS {
            assert!(!group_rows(&ctx, &t, g, "").is_empty() || g == "Labels", "group {g} is empty");
        }
        let undo = group_rows(&ctx, &t, "Editing", "undo");
        assert!(!undo.is_empty() && undo.iter().all(|(_, d)| d.to_lowercase().contains("undo")), "{undo:?}");
        assert!(group_rows(&ctx, &t, "Playback", "undo").is_empty());
        assert!(matches("SPACE", "Space", "Play / pause"));
        assert!(!matches("zzz", "Space", "Play / pause"));
    }
}
