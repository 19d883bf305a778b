//! Hand corrections of a tier of time-aligned labels (thesis 4.4: the Qt tool's
//! label editing), as pure functions from one segment list to the next.
//!
//! A tier is a list of [`Segment`]s in time order that do not overlap; gaps
//! are allowed (an imported tier may not cover every frame). Every edit keeps
//! that invariant, keeps every segment at least one frame long and inside the
//! recording, or refuses with an [`EditError`] and changes nothing. The app
//! turns each edit into an undoable change; the functions here know nothing of
//! undo, files or the GUI.

use serde::{Deserialize, Serialize};

use super::Segment;

/// Which edge of a segment.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Edge {
    /// The first frame.
    Start,
    /// The frame after the last.
    End,
}

/// One correction of a tier.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "op", rename_all = "snake_case")]
pub enum LabelEdit {
    /// Moves an edge of a segment so that the boundary falls before frame
    /// `to`. A neighbour sharing the boundary moves with it.
    MoveBoundary {
        /// The segment whose edge moves.
        segment: usize,
        /// Which edge.
        edge: Edge,
        /// The first frame after the boundary's new place.
        to: usize,
    },
    /// Gives a segment another label.
    Relabel {
        /// The segment.
        segment: usize,
        /// The new label.
        label: String,
    },
    /// Cuts a segment in two before frame `at`; both halves keep the label.
    Split {
        /// The segment.
        segment: usize,
        /// The first frame of the second half.
        at: usize,
    },
    /// Joins a segment with the next one; the joined segment takes the label
    /// of `keep`.
    MergeWithNext {
        /// The first of the two segments.
        segment: usize,
        /// Whose label the merged segment takes.
        keep: Edge,
    },
    /// Puts a new segment over frames `start..=end`; the segments there are
    /// cut back or removed.
    Insert {
        /// The first frame.
        start: usize,
        /// The last frame (inclusive).
        end: usize,
        /// Its label.
        label: String,
    },
    /// Removes a segment. Neighbours that touch it take its frames (split in
    /// the middle when both do); otherwise a gap is left.
    Delete {
        /// The segment.
        segment: usize,
    },
    /// Replaces the whole tier (accepting the hypothesis, a forced alignment,
    /// an imported tier).
    Replace {
        /// The new segments.
        segments: Vec<Segment>,
    },
}

/// Why an edit was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EditError {
    /// The segment index is past the end of the tier.
    #[error("there is no segment {index} (the tier has {len})")]
    NoSegment {
        /// The index asked for.
        index: usize,
        /// Segments in the tier.
        len: usize,
    },
    /// A segment or its neighbour would lose its last frame.
    #[error("the boundary cannot move to frame {to}: a segment would become empty (allowed {min}..={max})")]
    BoundaryOutOfRange {
        /// Where it was asked to go.
        to: usize,
        /// The earliest place allowed.
        min: usize,
        /// The latest place allowed.
        max: usize,
    },
    /// A split point outside the segment's interior.
    #[error(
        "frame {at} is not inside segment {segment} (frames {start}..={end}); a split needs a frame after its start"
    )]
    SplitOutside {
        /// The segment.
        segment: usize,
        /// The split point.
        at: usize,
        /// Its first frame.
        start: usize,
        /// Its last frame.
        end: usize,
    },
    /// Merging the last segment, which has no next one.
    #[error("segment {0} is the last one: there is nothing after it to merge with")]
    NothingToMerge(usize),
    /// An empty label.
    #[error("a label cannot be empty")]
    EmptyLabel,
    /// Frames outside the recording, or an end before a start.
    #[error("frames {start}..={end} are not a span inside the recording's {frames} frames")]
    BadSpan {
        /// First frame.
        start: usize,
        /// Last frame.
        end: usize,
        /// Frames in the recording.
        frames: usize,
    },
    /// A replacement tier that is out of order or overlaps.
    #[error("the new tier is not a list of ordered, non-overlapping segments inside the recording: {0}")]
    BadTier(String),
}

impl LabelEdit {
    /// The tier after the edit, for a recording of `frames` frames. The input is
    /// never changed; on error nothing is.
    pub fn apply(&self, tier: &[Segment], frames: usize) -> Result<Vec<Segment>, EditError> {
        let get = |k: usize| tier.get(k).ok_or(EditError::NoSegment { index: k, len: tier.len() });
        let mut out = tier.to_vec();
        match self {
            LabelEdit::MoveBoundary { segment, edge, to } => {
                let k = *segment;
                get(k)?;
                let to = *to;
                let (min, max) = boundary_range(tier, k, *edge, frames);
                if to < min || to > max {
                    return Err(EditError::BoundaryOutOfRange { to, min, max });
                }
                let (joined, neighbour) = match edge {
                    Edge::Start => (k > 0 && tier[k - 1].end + 1 == tier[k].start, k.wrapping_sub(1)),
                    Edge::End => (k + 1 < tier.len() && tier[k].end + 1 == tier[k + 1].start, k + 1),
                };
                match edge {
                    Edge::Start => out[k].start = to,
                    Edge::End => out[k].end = to - 1,
                }
                out[k].score = 0.0;
                if joined {
                    match edge {
                        Edge::Start => out[neighbour].end = to - 1,
                        Edge::End => out[neighbour].start = to,
                    }
                    out[neighbour].score = 0.0;
                }
            }
            LabelEdit::Relabel { segment, label } => {
                get(*segment)?;
                if label.trim().is_empty() {
                    return Err(EditError::EmptyLabel);
                }
                out[*segment].label = label.clone();
                out[*segment].score = 0.0;
            }
            LabelEdit::Split { segment, at } => {
                let seg = get(*segment)?;
                if *at <= seg.start || *at > seg.end {
                    return Err(EditError::SplitOutside { segment: *segment, at: *at, start: seg.start, end: seg.end });
                }
                let second = Segment::new(seg.label.clone(), *at, seg.end);
                out[*segment].end = at - 1;
                out[*segment].score = 0.0;
                out.insert(segment + 1, second);
            }
            LabelEdit::MergeWithNext { segment, keep } => {
                let first = get(*segment)?;
                let Some(next) = tier.get(segment + 1) else {
                    return Err(EditError::NothingToMerge(*segment));
                };
                let label = match keep {
                    Edge::Start => first.label.clone(),
                    Edge::End => next.label.clone(),
                };
                out[*segment] = Segment::new(label, first.start, next.end);
                out.remove(segment + 1);
            }
            LabelEdit::Insert { start, end, label } => {
                if label.trim().is_empty() {
                    return Err(EditError::EmptyLabel);
                }
                if start > end || *end >= frames {
                    return Err(EditError::BadSpan { start: *start, end: *end, frames });
                }
                out = carve(tier, *start, *end);
                let at = out.partition_point(|s| s.start < *start);
                out.insert(at, Segment::new(label.clone(), *start, *end));
            }
            LabelEdit::Delete { segment } => {
                let seg = get(*segment)?;
                let k = *segment;
                let prev_joined = k > 0 && tier[k - 1].end + 1 == seg.start;
                let next_joined = k + 1 < tier.len() && seg.end + 1 == tier[k + 1].start;
                match (prev_joined, next_joined) {
                    (true, true) => {
                        // Split in the middle; an odd frame goes to the earlier neighbour.
                        let mid = seg.start + seg.len().div_ceil(2);
                        out[k - 1].end = mid - 1;
                        out[k + 1].start = mid;
                        out[k - 1].score = 0.0;
                        out[k + 1].score = 0.0;
                    }
                    (true, false) => {
                        out[k - 1].end = seg.end;
                        out[k - 1].score = 0.0;
                    }
                    (false, true) => {
                        out[k + 1].start = seg.start;
                        out[k + 1].score = 0.0;
                    }
                    (false, false) => {}
                }
                out.remove(k);
            }
            LabelEdit::Replace { segments } => {
                check_tier(segments, frames).map_err(EditError::BadTier)?;
                out = segments.clone();
            }
        }
        debug_assert!(check_tier(&out, frames.max(tier.last().map_or(0, |s| s.end + 1))).is_ok());
        Ok(out)
    }

    /// A short description for the undo menu and the recovery offer.
    pub fn describe(&self, tier: &[Segment]) -> String {
        let name = |k: usize| tier.get(k).map_or_else(|| format!("#{k}"), |s| s.label.clone());
        match self {
            LabelEdit::MoveBoundary { segment, edge, to } => {
                let side = if *edge == Edge::Start { "start" } else { "end" };
                format!("move the {side} of {} to frame {to}", name(*segment))
            }
            LabelEdit::Relabel { segment, label } => format!("relabel {} as {label}", name(*segment)),
            LabelEdit::Split { segment, at } => format!("split {} at frame {at}", name(*segment)),
            LabelEdit::MergeWithNext { segment, .. } => {
                format!("merge {} with {}", name(*segment), name(segment + 1))
            }
            LabelEdit::Insert { start, end, label } => format!("insert {label} over frames {start}-{end}"),
            LabelEdit::Delete { segment } => format!("delete {}", name(*segment)),
            LabelEdit::Replace { segments } => format!("replace the tier ({} segments)", segments.len()),
        }
    }
}

/// Where the boundary at `edge` of segment `segment` may move to (the first
/// frame after it): no segment may become empty, and an edge beside a gap
/// stays inside the gap. A neighbour sharing the boundary moves with it.
pub fn boundary_range(tier: &[Segment], segment: usize, edge: Edge, frames: usize) -> (usize, usize) {
    let k = segment;
    let Some(seg) = tier.get(k) else { return (0, 0) };
    match edge {
        Edge::Start => {
            let min = match k.checked_sub(1).map(|p| &tier[p]) {
                Some(prev) if prev.end + 1 == seg.start => prev.start + 1,
                Some(prev) => prev.end + 1,
                None => 0,
            };
            (min, seg.end)
        }
        Edge::End => {
            let max = match tier.get(k + 1) {
                Some(next) if seg.end + 1 == next.start => next.end,
                Some(next) => next.start,
                None => frames.max(seg.end + 1),
            };
            (seg.start + 1, max)
        }
    }
}

/// `tier` with frames `start..=end` cut out of every segment there.
fn carve(tier: &[Segment], start: usize, end: usize) -> Vec<Segment> {
    let mut out = Vec::with_capacity(tier.len() + 1);
    for s in tier {
        if s.end < start || s.start > end {
            out.push(s.clone());
            continue;
        }
        if s.start < start {
            out.push(Segment::new(s.label.clone(), s.start, start - 1));
        }
        if s.end > end {
            out.push(Segment::new(s.label.clone(), end + 1, s.end));
        }
    }
    out
}

/// Checks that `tier` is ordered, non-overlapping, and inside `frames` frames.
pub fn check_tier(tier: &[Segment], frames: usize) -> Result<(), String> {
    for (k, s) in tier.iter().enumerate() {
        if s.start > s.end {
            return Err(format!("segment {k} ({}) ends at frame {} before it starts at {}", s.label, s.end, s.start));
        }
        if s.end >= frames {
            return Err(format!(
                "segment {k} ({}) ends at frame {}, past the last frame {}",
                s.label,
                s.end,
                frames.saturating_sub(1)
            ));
        }
        if k > 0 && tier[k - 1].end >= s.start {
            return Err(format!("segment {k} ({}) starts at frame {}, inside the segment before it", s.label, s.start));
        }
    }
    Ok(())
}

/// The index of the segment covering frame `f`, if any.
pub fn segment_at(tier: &[Segment], f: usize) -> Option<usize> {
    let k = tier.partition_point(|s| s.end < f);
    tier.get(k).filter(|s| s.start <= f).map(|_| k)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn tier() -> Vec<Segment> {
        vec![
            Segment::new("SIL", 0, 9),
            Segment::new("PoI", 10, 29),
            Segment::new("RLS", 30, 39),
            Segment::new("SIL", 40, 49),
        ]
    }

    fn spans(t: &[Segment]) -> Vec<(&str, usize, usize)> {
        t.iter().map(|s| (s.label.as_str(), s.start, s.end)).collect()
    }

    #[test]
    fn a_shared_boundary_moves_both_neighbours() {
        let t = tier();
        let e = LabelEdit::MoveBoundary { segment: 1, edge: Edge::End, to: 25 };
        let out = e.apply(&t, 50).expect("inside the range");
        assert_eq!(spans(&out), vec![("SIL", 0, 9), ("PoI", 10, 24), ("RLS", 25, 39), ("SIL", 40, 49)]);
        // The same boundary seen as the start of the next segment.
        let out2 = LabelEdit::MoveBoundary { segment: 2, edge: Edge::Start, to: 25 }.apply(&t, 50).expect("same");
        assert_eq!(out, out2);
        // Neither neighbour may become empty.
        assert_eq!(
            LabelEdit::MoveBoundary { segment: 1, edge: Edge::End, to: 40 }.apply(&t, 50),
            Err(EditError::BoundaryOutOfRange { to: 40, min: 11, max: 39 })
        );
        assert!(LabelEdit::MoveBoundary { segment: 1, edge: Edge::End, to: 10 }.apply(&t, 50).is_err());
    }

    #[test]
    fn an_edge_beside_a_gap_moves_alone_within_the_gap() {
        let t = vec![Segment::new("PoI", 10, 19), Segment::new("RLS", 30, 39)];
        let out = LabelEdit::MoveBoundary { segment: 0, edge: Edge::End, to: 25 }.apply(&t, 50).expect("into the gap");
        assert_eq!(spans(&out), vec![("PoI", 10, 24), ("RLS", 30, 39)]);
        assert!(LabelEdit::MoveBoundary { segment: 0, edge: Edge::End, to: 31 }.apply(&t, 50).is_err());
        let out = LabelEdit::MoveBoundary { segment: 0, edge: Edge::Start, to: 0 }.apply(&t, 50).expect("to frame 0");
        assert_eq!(out[0].start, 0);
        let out = LabelEdit::MoveBoundary { segment: 1, edge: Edge::End, to: 50 }.apply(&t, 50).expect("to the end");
        assert_eq!(out[1].end, 49);
        assert!(LabelEdit::MoveBoundary { segment: 1, edge: Edge::End, to: 51 }.apply(&t, 50).is_err());
    }

    #[test]
    fn relabel_split_merge_insert_delete() {
        let t = tier();
        let out = LabelEdit::Relabel { segment: 1, label: "Tpd".into() }.apply(&t, 50).expect("relabel");
        assert_eq!(out[1].label, "Tpd");
        assert_eq!(LabelEdit::Relabel { segment: 1, label: " ".into() }.apply(&t, 50), Err(EditError::EmptyLabel));
        assert!(matches!(
            LabelEdit::Relabel { segment: 9, label: "Tpd".into() }.apply(&t, 50),
            Err(EditError::NoSegment { index: 9, len: 4 })
        ));

        let out = LabelEdit::Split { segment: 1, at: 20 }.apply(&t, 50).expect("split");
        assert_eq!(spans(&out)[1..3], [("PoI", 10, 19), ("PoI", 20, 29)]);
        assert!(LabelEdit::Split { segment: 1, at: 10 }.apply(&t, 50).is_err(), "an empty first half");
        assert!(LabelEdit::Split { segment: 1, at: 30 }.apply(&t, 50).is_err(), "outside");

        let merged = LabelEdit::MergeWithNext { segment: 1, keep: Edge::End }.apply(&t, 50).expect("merge");
        assert_eq!(spans(&merged), vec![("SIL", 0, 9), ("RLS", 10, 39), ("SIL", 40, 49)]);
        assert_eq!(
            LabelEdit::MergeWithNext { segment: 3, keep: Edge::Start }.apply(&t, 50),
            Err(EditError::NothingToMerge(3))
        );

        let ins = LabelEdit::Insert { start: 5, end: 14, label: "GARBAGE".into() }.apply(&t, 50).expect("insert");
        assert_eq!(spans(&ins)[..3], [("SIL", 0, 4), ("GARBAGE", 5, 14), ("PoI", 15, 29)]);
        let inside = LabelEdit::Insert { start: 15, end: 19, label: "Add".into() }.apply(&t, 50).expect("inside one");
        assert_eq!(spans(&inside)[1..4], [("PoI", 10, 14), ("Add", 15, 19), ("PoI", 20, 29)]);
        assert!(LabelEdit::Insert { start: 45, end: 50, label: "Add".into() }.apply(&t, 50).is_err());

        let del = LabelEdit::Delete { segment: 2 }.apply(&t, 50).expect("delete");
        assert_eq!(spans(&del), vec![("SIL", 0, 9), ("PoI", 10, 34), ("SIL", 35, 49)]);
        let first = LabelEdit::Delete { segment: 0 }.apply(&t, 50).expect("delete the first");
        assert_eq!(spans(&first)[0], ("PoI", 0, 29));
        let lone = LabelEdit::Delete { segment: 0 }.apply(&[Segment::new("PoI", 3, 4)], 50).expect("lone");
        assert!(lone.is_empty());
    }

    #[test]
    fn replace_refuses_overlapping_tiers() {
        let bad = vec![Segment::new("PoI", 0, 10), Segment::new("RLS", 10, 20)];
        assert!(matches!(LabelEdit::Replace { segments: bad }.apply(&tier(), 50), Err(EditError::BadTier(_))));
        let past = vec![Segment::new("PoI", 0, 50)];
        assert!(LabelEdit::Replace { segments: past }.apply(&tier(), 50).is_err());
        assert_eq!(segment_at(&tier(), 30), Some(2));
        assert_eq!(segment_at(&[Segment::new("PoI", 10, 19)], 5), None);
    }

    fn arb_edit() -> impl Strategy<Value = LabelEdit> {
        let label = prop::sample::select(vec!["SIL", "PoI", "RLS", "GARBAGE"]).prop_map(String::from);
        prop_oneof![
            (0usize..8, any::<bool>(), 0usize..120).prop_map(|(segment, s, to)| LabelEdit::MoveBoundary {
                segment,
                edge: if s { Edge::Start } else { Edge::End },
                to
            }),
            (0usize..8, label.clone()).prop_map(|(segment, label)| LabelEdit::Relabel { segment, label }),
            (0usize..8, 0usize..120).prop_map(|(segment, at)| LabelEdit::Split { segment, at }),
            (0usize..8, any::<bool>()).prop_map(|(segment, s)| LabelEdit::MergeWithNext {
                segment,
                keep: if s { Edge::Start } else { Edge::End }
            }),
            (0usize..120, 0usize..20, label).prop_map(|(start, len, label)| LabelEdit::Insert {
                start,
                end: start + len,
                label
            }),
            (0usize..8).prop_map(|segment| LabelEdit::Delete { segment }),
        ]
    }

    proptest! {
        /// Any sequence of edits keeps the tier valid, and a refused edit is a no-op.
        #[test]
        fn edits_keep_the_tier_valid(edits in prop::collection::vec(arb_edit(), 0..40)) {
            let frames = 100;
            let mut t = tier();
            for e in edits {
                match e.apply(&t, frames) {
                    Ok(next) => {
                        prop_assert!(check_tier(&next, frames).is_ok(), "{:?} gave {:?}", e, next);
                        t = next;
                    }
                    Err(_) => prop_assert!(check_tier(&t, frames).is_ok()),
                }
            }
        }
    }
}
