//! The inspector's commands: jumping to an error (its demonstration, its
//! first frame, its span highlighted and in view), to the next or previous
//! one from the playhead, and filtering the list to a confusion cell.

use super::commands::InspectCommand;
use super::errors::{all_errors, Located};
use super::loaded::LoadedSession;
use super::time::TimeView;
use super::view::View;

/// Applies an inspector command to the view.
pub fn apply(view: &mut View, loaded: Option<&LoadedSession>, command: InspectCommand) {
    match command {
        InspectCommand::ToggleWindow => view.inspector.open = !view.inspector.open,
        InspectCommand::Filter(f) => view.inspector.filter = f,
        InspectCommand::ShowError(k) => {
            if let Some(l) = loaded {
                show_error(view, l, k);
            }
        }
        InspectCommand::NextError | InspectCommand::PrevError => {
            let forward = command == InspectCommand::NextError;
            match loaded.and_then(|l| neighbour_error(view, l, forward).map(|k| (l, k))) {
                Some((l, k)) => show_error(view, l, k),
                None => view.set_status("No more errors that way", false),
            }
        }
    }
}

/// Jumps to error `index` of the inspector's list: its demonstration, its
/// first frame, its span highlighted and in view.
fn show_error(view: &mut View, loaded: &LoadedSession, index: usize) {
    let Some(e) = all_errors(loaded).get(index).copied() else { return };
    let (demo, start, span) = (e.demo, e.start_frame(), e.span());
    if demo != view.selected {
        view.select(loaded, demo);
    }
    view.playback.playing = false;
    view.playback.seek_frame(start as i64, &view.axis);
    view.inspector.current = Some(index);
    let id = loaded.session.demonstrations[demo].id.clone();
    view.highlight = span.map(|s| (id, s));
    if let Some((a, b)) = span {
        let (t0, t1) = (view.axis.frame_start(a), view.axis.frame_end(b));
        if t0 < view.time_view.start || t1 > view.time_view.end() {
            // Centre the span, keeping the zoom unless the span does not fit.
            let span_s = view.time_view.span.max((t1 - t0) * 1.5);
            let centred = TimeView { start: (t0 + t1) / 2.0 - span_s / 2.0, span: span_s };
            view.time_view = centred.clamped(view.axis.duration());
        }
    }
}

/// The index (in the inspector's list) of the next or previous error from
/// the playhead. On the error last jumped to, the list is stepped from it, so
/// errors that start at one frame are each visited; elsewhere the next one
/// starts at or after the playhead (an error at the very first frame too),
/// the previous one before it.
fn neighbour_error(view: &View, loaded: &LoadedSession, forward: bool) -> Option<usize> {
    let errors = all_errors(loaded);
    let here = (view.selected, view.frame());
    let key = |e: &Located<'_>| (e.demo, e.start_frame());
    if let Some(k) = view.inspector.current.filter(|&k| errors.get(k).is_some_and(|e| key(e) == here)) {
        return if forward { (k + 1 < errors.len()).then_some(k + 1) } else { k.checked_sub(1) };
    }
    if forward {
        errors.iter().position(|e| key(e) >= here)
    } else {
        errors.iter().rposition(|e| key(e) < here)
    }
}
