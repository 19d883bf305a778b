//! The session browser: users and their demonstrations, each with its
//! train/test tag and how many recognition errors its hypothesis makes.

use crate::app::errors::tallies;
use crate::app::loaded::SplitTag;
use crate::app::{Command, LoadedSession, ViewCommand};

/// The text of a demonstration's row (tests find rows by it).
pub fn row_label(loaded: &LoadedSession, index: usize) -> String {
    let demo = &loaded.session.demonstrations[index];
    let tag = match loaded.split_tag(&demo.id) {
        SplitTag::Train => "train",
        SplitTag::Test => "test",
        SplitTag::None => "-",
    };
    let errors = match loaded.counts.get(index).copied().flatten() {
        Some(c) => match c.s + c.d + c.i {
            1 => "1 error".to_string(),
            n => format!("{n} errors"),
        },
        None => "no hypothesis".to_string(),
    };
    format!("{}  {tag}  {errors}", demo.id)
}

/// How the browser orders demonstrations within a user.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SortBy {
    /// As recorded.
    #[default]
    Recorded,
    /// Most recognition errors first.
    Errors,
    /// By id.
    Id,
}

/// Which demonstrations the browser lists, and in which order (its own view
/// state: it changes nothing in the session).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct BrowserState {
    /// Only ids or users containing this text (case-insensitive).
    pub text: String,
    /// Only this split (none: all).
    pub split: Option<SplitTag>,
    /// Only demonstrations whose hypothesis makes errors.
    pub with_errors: bool,
    /// The order.
    pub sort: SortBy,
}

impl BrowserState {
    /// The indices of `user`'s demonstrations this state lists, in its order.
    pub fn rows(&self, loaded: &LoadedSession, user: &str) -> Vec<usize> {
        let needle = self.text.trim().to_lowercase();
        let errors = |k: usize| loaded.counts.get(k).copied().flatten().map_or(0, |c| c.s + c.d + c.i);
        let mut rows: Vec<usize> = loaded
            .session
            .demonstrations
            .iter()
            .enumerate()
            .filter(|(_, d)| d.user == user)
            .filter(|(_, d)| {
                needle.is_empty() || d.id.to_lowercase().contains(&needle) || d.user.to_lowercase().contains(&needle)
            })
            .filter(|(_, d)| self.split.is_none_or(|t| loaded.split_tag(&d.id) == t))
            .filter(|(k, _)| !self.with_errors || errors(*k) > 0)
            .map(|(k, _)| k)
            .collect();
        match self.sort {
            SortBy::Recorded => {}
            SortBy::Errors => rows.sort_by_key(|&k| std::cmp::Reverse(errors(k))),
            SortBy::Id => {
                rows.sort_by(|&a, &b| loaded.session.demonstrations[a].id.cmp(&loaded.session.demonstrations[b].id))
            }
        }
        rows
    }
}

/// Draws the browser; a click pushes [`ViewCommand::SelectDemo`]. The filter and
/// sort controls edit `state` directly (view state, not session data).
pub fn browser_ui(
    ui: &mut egui::Ui,
    loaded: &LoadedSession,
    selected: usize,
    state: &mut BrowserState,
    commands: &mut Vec<Command>,
) {
    let s = &loaded.session;
    ui.heading(&s.name);
    ui.label(format!("{} demonstrations, {} users", s.demonstrations.len(), s.users.len()));
    // The stored hypotheses' errors per model set (never summed across
    // sets): the same set the Errors window lists and N visits.
    for t in tallies(loaded) {
        ui.label(t.describe());
    }
    ui.separator();
    filter_ui(ui, state);
    ui.separator();
    // Users in the session's order; demonstrations of unknown users after them.
    let mut users: Vec<&str> = s.users.iter().map(|u| u.id.as_str()).collect();
    for d in &s.demonstrations {
        if !users.contains(&d.user.as_str()) {
            users.push(&d.user);
        }
    }
    egui::ScrollArea::vertical().show(ui, |ui| {
        for user in users {
            egui::CollapsingHeader::new(user).default_open(true).show(ui, |ui| {
                for k in state.rows(loaded, user) {
                    demo_row(ui, loaded, k, k == selected, commands);
                }
            });
        }
    });
}

/// The filter text, the split and "with errors" choices, the order.
fn filter_ui(ui: &mut egui::Ui, state: &mut BrowserState) {
    ui.horizontal(|ui| {
        ui.label("Filter");
        ui.add(egui::TextEdit::singleline(&mut state.text).hint_text("id or user").desired_width(120.0));
    });
    ui.horizontal(|ui| {
        egui::ComboBox::new("browser_split", "split")
            .selected_text(match state.split {
                None => "all",
                Some(SplitTag::Train) => "train",
                Some(SplitTag::Test) => "test",
                Some(SplitTag::None) => "neither",
            })
            .show_ui(ui, |ui| {
                ui.selectable_value(&mut state.split, None, "all");
                ui.selectable_value(&mut state.split, Some(SplitTag::Train), "train");
                ui.selectable_value(&mut state.split, Some(SplitTag::Test), "test");
                ui.selectable_value(&mut state.split, Some(SplitTag::None), "neither");
            });
        ui.checkbox(&mut state.with_errors, "with errors");
    });
    ui.horizontal(|ui| {
        ui.label("Sort");
        ui.selectable_value(&mut state.sort, SortBy::Recorded, "recorded");
        ui.selectable_value(&mut state.sort, SortBy::Errors, "errors");
        ui.selectable_value(&mut state.sort, SortBy::Id, "id");
    });
}

/// One demonstration's row, its transcription and hypothesis on hover.
fn demo_row(ui: &mut egui::Ui, loaded: &LoadedSession, k: usize, selected: bool, commands: &mut Vec<Command>) {
    let d = &loaded.session.demonstrations[k];
    let r = ui.selectable_label(selected, row_label(loaded, k));
    let r = r.on_hover_ui(|ui| {
        ui.label(format!("transcription: {}", d.transcription.join(" ")));
        if let Some(h) = &d.hypothesis {
            let labels: Vec<&str> = h.segments.iter().map(|x| x.label.as_str()).collect();
            ui.label(format!("hypothesis ({}): {}", h.model_set, labels.join(" ")));
        }
        ui.label(format!("{} frames, {:.2} s", d.frame_count(), d.duration()));
    });
    if r.clicked() {
        commands.push(ViewCommand::SelectDemo(k).into());
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    #[test]
    fn filters_and_sorts_the_sample() {
        let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("sessions/sample");
        let loaded = LoadedSession::open(&dir).expect("the sample opens");
        let user = loaded.session.demonstrations[0].user.clone();
        let all = BrowserState::default().rows(&loaded, &user);
        assert_eq!(all.len(), 4);
        let test = BrowserState { split: Some(SplitTag::Test), ..Default::default() }.rows(&loaded, &user);
        assert!(test.iter().all(|&k| loaded.split_tag(&loaded.session.demonstrations[k].id) == SplitTag::Test));
        assert_eq!(test.len(), 2);
        let text = BrowserState { text: "D001".into(), ..Default::default() }.rows(&loaded, &user);
        assert_eq!(text.len(), 1, "ids match case-insensitively");
        let errs = |k: usize| loaded.counts[k].map_or(0, |c| c.s + c.d + c.i);
        let by_errors = BrowserState { sort: SortBy::Errors, ..Default::default() }.rows(&loaded, &user);
        assert!(by_errors.windows(2).all(|w| errs(w[0]) >= errs(w[1])));
        let with = BrowserState { with_errors: true, ..Default::default() }.rows(&loaded, &user);
        assert!(with.iter().all(|&k| errs(k) > 0));
    }
}
