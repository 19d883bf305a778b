//! The view half of the app's state: which demonstration is shown, its time
//! axis, the playhead, the timeline's window, the selected span, the
//! highlighted error, what the inspector shows, which helper windows are
//! open and the status line. None of it is saved with the session. The time
//! and view commands are applied here.

use super::commands::{TimeCommand, ViewCommand};
use super::effects::Effect;
use super::errors::InspectorState;
use super::loaded::LoadedSession;
use super::playback::{next_segment_start, prev_segment_start, Playback};
use super::time::{TimeAxis, TimeView};
use crate::data::Demonstration;
use crate::model::Segment;

/// A line for the status bar: the last thing done, or why it was refused.
#[derive(Debug, Clone, PartialEq)]
pub struct Status {
    /// The words.
    pub text: String,
    /// Whether it reports a failure.
    pub error: bool,
}

/// What is shown, and where.
#[derive(Debug, Clone, PartialEq)]
pub struct View {
    pub(super) selected: usize,
    pub(super) axis: TimeAxis,
    pub(super) playback: Playback,
    pub(super) time_view: TimeView,
    /// The selected span in seconds.
    pub(super) selection: Option<(f64, f64)>,
    /// The span the inspector jumped to: demonstration id and frames.
    pub(super) highlight: Option<(String, (usize, usize))>,
    pub(super) inspector: InspectorState,
    pub(super) help_shown: bool,
    pub(super) training_shown: bool,
    pub(super) status: Option<Status>,
    /// The training run whose hypotheses the timeline shows as a tier.
    pub(super) shown_run: Option<String>,
    /// The timeline tiers hidden (by name).
    pub(super) hidden_tiers: Vec<String>,
}

impl Default for View {
    fn default() -> Self {
        Self {
            selected: 0,
            axis: TimeAxis::new(&[], 0.01),
            playback: Playback::default(),
            time_view: TimeView::fit(1.0),
            selection: None,
            highlight: None,
            inspector: InspectorState::default(),
            help_shown: false,
            training_shown: false,
            status: None,
            shown_run: None,
            hidden_tiers: Vec::new(),
        }
    }
}

impl View {
    /// Whether the timeline tier of this name is hidden.
    pub fn tier_hidden(&self, name: &str) -> bool {
        self.hidden_tiers.iter().any(|t| t == name)
    }

    /// The training run shown as a tier in the timeline, if any.
    pub fn shown_run(&self) -> Option<&str> {
        self.shown_run.as_deref()
    }

    /// The index of the demonstration shown.
    pub fn selected(&self) -> usize {
        self.selected
    }

    /// The shown demonstration's time axis.
    pub fn axis(&self) -> &TimeAxis {
        &self.axis
    }

    /// The playhead.
    pub fn playback(&self) -> &Playback {
        &self.playback
    }

    /// The frame under the playhead.
    pub fn frame(&self) -> usize {
        self.playback.frame(&self.axis)
    }

    /// The timeline's visible window.
    pub fn time_view(&self) -> TimeView {
        self.time_view
    }

    /// The selected span (seconds), if any.
    pub fn selection(&self) -> Option<(f64, f64)> {
        self.selection
    }

    /// The highlighted error span: demonstration id and frames.
    pub fn highlight(&self) -> Option<(&str, (usize, usize))> {
        self.highlight.as_ref().map(|(d, s)| (d.as_str(), *s))
    }

    /// What the error inspector shows.
    pub fn inspector(&self) -> &InspectorState {
        &self.inspector
    }

    /// Whether the shortcut window is shown.
    pub fn help_shown(&self) -> bool {
        self.help_shown
    }

    /// Whether the training window is shown.
    pub fn training_shown(&self) -> bool {
        self.training_shown
    }

    /// The status line.
    pub fn status(&self) -> Option<&Status> {
        self.status.as_ref()
    }

    /// The shown demonstration of `loaded`.
    pub fn demo<'a>(&self, loaded: &'a LoadedSession) -> Option<&'a Demonstration> {
        loaded.session.demonstrations.get(self.selected)
    }

    pub(super) fn set_status(&mut self, text: impl Into<String>, error: bool) {
        self.status = Some(Status { text: text.into(), error });
    }

    /// Shows demonstration `index` from its first frame, the whole of it in
    /// view (the speed stays); an index the session does not have changes nothing.
    pub(super) fn select(&mut self, loaded: &LoadedSession, index: usize) {
        let Some(d) = loaded.session.demonstrations.get(index) else { return };
        self.selected = index;
        self.axis = TimeAxis::new(&d.timestamps, loaded.session.profile.frame_rate_hz.recip());
        self.playback = Playback { speed: self.playback.speed, ..Playback::default() };
        self.time_view = TimeView::fit(self.axis.duration());
        self.selection = None;
    }

    /// A session was opened: its first demonstration, nothing highlighted or filtered.
    pub(super) fn show_session(&mut self, loaded: &LoadedSession) {
        self.highlight = None;
        self.inspector.current = None;
        self.inspector.filter = None;
        self.select(loaded, 0);
    }

    /// After a change: the shown demonstration may have been removed by an undone import.
    pub(super) fn keep_in_range(&mut self, loaded: &LoadedSession) {
        let n = loaded.session.demonstrations.len();
        if self.selected >= n && n > 0 {
            self.select(loaded, n - 1);
        }
    }

    /// After the session was replaced under the view (an outside change
    /// merged): the demonstration shown stays shown where it still exists,
    /// with its playhead; otherwise the nearest index is.
    pub(super) fn follow(&mut self, loaded: &LoadedSession, shown: Option<&str>) {
        let n = loaded.session.demonstrations.len();
        match shown.and_then(|id| loaded.session.demonstrations.iter().position(|d| d.id == id)) {
            Some(k) => self.selected = k,
            None if n > 0 => self.select(loaded, self.selected.min(n - 1)),
            None => {}
        }
    }

    /// Advances playback by `dt` seconds of wall-clock time, the timeline
    /// following the playhead; returns whether playback runs.
    pub(super) fn advance(&mut self, dt: f64) -> bool {
        self.playback.advance(dt, &self.axis);
        if self.playback.playing {
            self.time_view = self.time_view.following(self.playback.time).clamped(self.axis.duration());
        }
        self.playback.playing
    }

    /// Applies a view command.
    pub(super) fn apply_view(&mut self, command: ViewCommand, loaded: Option<&LoadedSession>) {
        match command {
            ViewCommand::SelectDemo(k) => {
                if let Some(l) = loaded {
                    self.select(l, k);
                }
            }
            ViewCommand::ToggleHelp => self.help_shown = !self.help_shown,
            ViewCommand::ShowRun(name) => self.shown_run = name,
            ViewCommand::ToggleTier(name) => match self.hidden_tiers.iter().position(|t| *t == name) {
                Some(k) => {
                    self.hidden_tiers.remove(k);
                }
                None => self.hidden_tiers.push(name),
            },
        }
    }

    /// Applies a time command; starting playback asks for a repaint.
    pub(super) fn apply_time(&mut self, command: TimeCommand, loaded: Option<&LoadedSession>) -> Vec<Effect> {
        let frame = self.frame() as i64;
        let was_playing = self.playback.playing;
        match command {
            TimeCommand::Seek(t) => {
                self.playback.time = t.clamp(0.0, self.axis.frame_start(self.axis.len().saturating_sub(1)));
            }
            TimeCommand::StepFrames(n) => {
                self.playback.playing = false;
                self.playback.seek_frame(frame + n, &self.axis);
            }
            TimeCommand::TogglePlay => self.toggle_play(),
            TimeCommand::SetSpeed(s) => self.playback.set_speed(s),
            TimeCommand::ScaleSpeed(f) => self.playback.set_speed(self.playback.speed * f),
            TimeCommand::JumpStart => self.playback.seek_frame(0, &self.axis),
            TimeCommand::JumpEnd => self.playback.seek_frame(i64::MAX, &self.axis),
            TimeCommand::NextSegment => self.step_segment(loaded, true),
            TimeCommand::PrevSegment => self.step_segment(loaded, false),
            TimeCommand::SetView(v) => self.time_view = v.clamped(self.axis.duration()),
            TimeCommand::ZoomToFit => self.time_view = TimeView::fit(self.axis.duration()),
            TimeCommand::Select(sel) => {
                self.selection = sel.filter(|(a, b)| b > a);
                if self.selection.is_none() {
                    self.playback.loop_range = None;
                }
            }
            TimeCommand::ToggleLoop => self.toggle_loop(),
        }
        if self.playback.playing && !was_playing {
            vec![Effect::Repaint]
        } else {
            Vec::new()
        }
    }

    fn toggle_play(&mut self) {
        let at_end = self.frame() + 1 >= self.axis.len();
        if !self.playback.playing && at_end {
            self.playback.time = 0.0; // play again from the start
        }
        self.playback.playing = !self.playback.playing && self.axis.len() > 1;
    }

    fn toggle_loop(&mut self) {
        if self.playback.loop_range.is_some() {
            self.playback.loop_range = None;
        } else if let Some((a, b)) = self.selection {
            self.playback.loop_range = Some((a, b));
            self.playback.time = a;
            self.playback.playing = true;
        } else {
            self.set_status("Shift-drag on the timeline to select the span to loop", false);
        }
    }

    /// To the start of the next (or this or the previous) segment of the
    /// shown demonstration's reference, or of its hypothesis when it has none.
    fn step_segment(&mut self, loaded: Option<&LoadedSession>, forward: bool) {
        let frame = self.frame();
        let Some(segs) = loaded.and_then(|l| self.demo(l)).and_then(segments_of) else { return };
        let target = if forward { next_segment_start(segs, frame) } else { prev_segment_start(segs, frame) };
        if let Some(f) = target {
            self.playback.seek_frame(f as i64, &self.axis);
        }
    }
}

/// The tier segment steps walk: the reference, else the hypothesis.
fn segments_of(d: &Demonstration) -> Option<&[Segment]> {
    d.reference.as_deref().or(d.hypothesis.as_ref().map(|h| h.segments.as_slice()))
}
