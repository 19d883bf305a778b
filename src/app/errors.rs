//! The recognition errors the app shows (issue 4 item 9): every insertion,
//! deletion and substitution of the demonstrations' stored hypotheses in one
//! list ([`all_errors`]), the markers of one demonstration for the timeline
//! ([`marks_of`]), the counts per model set ([`tallies`]), the
//! confusion-matrix cell an error is counted in ([`ConfusionCell`]) and what
//! the inspector shows ([`InspectorState`]).
//!
//! One set of errors everywhere (issue 12 item 3): those of every
//! demonstration's stored hypothesis, train and test alike, which is what
//! the timeline marks. The browser's counts, the Errors window's list and
//! counts and N / Shift+N all read it; counts are never summed across model
//! sets (after adopting a run on the test split, the training split still
//! shows the older set's hypotheses): each [`ErrorTally`] names its set.

use std::collections::BTreeMap;

use super::loaded::{LoadedSession, SplitTag};
use crate::model::score::{Counts, ErrorKind, ErrorRecord};

/// One cell of the confusion matrix: a reference and a hypothesis label,
/// `None` standing for "no label" (the deletion column has no hypothesis,
/// the insertion row no reference).
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct ConfusionCell {
    /// The reference label (`None`: the insertion row).
    pub reference: Option<String>,
    /// The hypothesis label (`None`: the deletion column).
    pub hypothesis: Option<String>,
}

impl ConfusionCell {
    /// Whether an error is counted in this cell. Diagonal cells (hits) match no error.
    pub fn matches(&self, e: &ErrorRecord) -> bool {
        e.reference == self.reference && e.hypothesis == self.hypothesis
    }

    /// The cell in words, as its accessible label ("PoI recognised as Lat").
    pub fn describe(&self) -> String {
        match (&self.reference, &self.hypothesis) {
            (Some(r), Some(h)) => format!("{r} recognised as {h}"),
            (Some(r), None) => format!("{r} deleted"),
            (None, Some(h)) => format!("{h} inserted"),
            (None, None) => "nothing".into(),
        }
    }
}

/// What the error inspector shows.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct InspectorState {
    /// Whether its window is open.
    pub open: bool,
    /// Only the errors of this confusion cell.
    pub filter: Option<ConfusionCell>,
    /// The error last jumped to (index into [`all_errors`]).
    pub current: Option<usize>,
}

/// One error with the demonstration it belongs to.
#[derive(Debug, Clone, Copy)]
pub struct Located<'a> {
    /// The demonstration's index in the session.
    pub demo: usize,
    /// The error.
    pub record: &'a ErrorRecord,
}

impl Located<'_> {
    /// The first frame the error concerns.
    pub fn start_frame(&self) -> usize {
        match (self.record.reference_span, self.record.hypothesis_span) {
            (Some(r), Some(h)) => r.0.min(h.0),
            (Some(s), None) | (None, Some(s)) => s.0,
            (None, None) => 0,
        }
    }

    /// The frames the error spans in either tier.
    pub fn span(&self) -> Option<(usize, usize)> {
        match (self.record.reference_span, self.record.hypothesis_span) {
            (Some(r), Some(h)) => Some((r.0.min(h.0), r.1.max(h.1))),
            (Some(s), None) | (None, Some(s)) => Some(s),
            (None, None) => None,
        }
    }

    /// The confusion cell the error is counted in.
    pub fn cell(&self) -> ConfusionCell {
        ConfusionCell { reference: self.record.reference.clone(), hypothesis: self.record.hypothesis.clone() }
    }
}

/// The errors of one model set's stored hypotheses, as the browser and the
/// Errors window show them.
#[derive(Debug, Clone, PartialEq)]
pub struct ErrorTally {
    /// The model set.
    pub model_set: String,
    /// Demonstrations whose stored hypothesis is this set's.
    pub demos: usize,
    /// Of which in the training split.
    pub train: usize,
    /// Of which in the test split.
    pub test: usize,
    /// The counts summed over them (grasps only, as the thesis scored).
    pub counts: Counts,
}

impl ErrorTally {
    /// Substitutions, deletions and insertions.
    pub fn errors(&self) -> usize {
        self.counts.s + self.counts.d + self.counts.i
    }

    /// The tally in words, with its model set ("models: 5 grasp errors in 48
    /// (Acc 89.6%), 16 demonstrations: 8 train, 8 test").
    pub fn describe(&self) -> String {
        let c = &self.counts;
        let other = self.demos - self.train - self.test;
        let mut split = format!("{} train, {} test", self.train, self.test);
        if other > 0 {
            split.push_str(&format!(", {other} in neither"));
        }
        format!(
            "{}: {} grasp error{} in {} (Acc {:.1}%), {} demonstration{}: {split}",
            self.model_set,
            self.errors(),
            if self.errors() == 1 { "" } else { "s" },
            c.n,
            c.acc(),
            self.demos,
            if self.demos == 1 { "" } else { "s" },
        )
    }
}

/// The counts per model set over every demonstration with a stored
/// hypothesis, the sets in the order the session first shows them.
pub fn tallies(loaded: &LoadedSession) -> Vec<ErrorTally> {
    let mut order: Vec<String> = Vec::new();
    let mut by_set: BTreeMap<String, ErrorTally> = BTreeMap::new();
    for (k, d) in loaded.session.demonstrations.iter().enumerate() {
        let (Some(h), Some(c)) = (&d.hypothesis, loaded.counts.get(k).copied().flatten()) else { continue };
        let t = by_set.entry(h.model_set.clone()).or_insert_with(|| {
            order.push(h.model_set.clone());
            ErrorTally { model_set: h.model_set.clone(), demos: 0, train: 0, test: 0, counts: Counts::default() }
        });
        t.demos += 1;
        match loaded.split_tag(&d.id) {
            SplitTag::Train => t.train += 1,
            SplitTag::Test => t.test += 1,
            SplitTag::None => {}
        }
        let sum = &mut t.counts;
        (sum.h, sum.s, sum.d, sum.i, sum.n) = (sum.h + c.h, sum.s + c.s, sum.d + c.d, sum.i + c.i, sum.n + c.n);
    }
    order.into_iter().filter_map(|name| by_set.remove(&name)).collect()
}

/// Every error of the demonstrations' stored hypotheses (every one the
/// timeline marks), in session order, then time order.
pub fn all_errors(loaded: &LoadedSession) -> Vec<Located<'_>> {
    let mut out = Vec::new();
    for (k, d) in loaded.session.demonstrations.iter().enumerate() {
        if let Some(errs) = loaded.errors.get(&d.id) {
            let mut here: Vec<Located<'_>> = errs.iter().map(|record| Located { demo: k, record }).collect();
            here.sort_by_key(|e| e.start_frame());
            out.extend(here);
        }
    }
    out
}

/// An error marker between the timeline's tiers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ErrorMark {
    /// Its kind.
    pub kind: ErrorKind,
    /// The frames it spans in either tier.
    pub span: (usize, usize),
}

/// The error markers of demonstration `demo` for the timeline, in time order.
pub fn marks_of(loaded: &LoadedSession, demo: usize) -> Vec<ErrorMark> {
    let Some(d) = loaded.session.demonstrations.get(demo) else { return Vec::new() };
    let mut marks: Vec<ErrorMark> = loaded
        .errors
        .get(&d.id)
        .into_iter()
        .flatten()
        .filter_map(|record| {
            let span = Located { demo, record }.span()?;
            Some(ErrorMark { kind: record.kind, span })
        })
        .collect();
    marks.sort_by_key(|e| e.span.0);
    marks
}

#[cfg(test)]
mod tests {
    use super::*;

    fn error(r: Option<&str>, h: Option<&str>) -> ErrorRecord {
        ErrorRecord {
            kind: ErrorKind::Substitution,
            utterance: "d".into(),
            reference: r.map(Into::into),
            hypothesis: h.map(Into::into),
            reference_span: None,
            hypothesis_span: None,
        }
    }

    #[test]
    fn a_cell_matches_the_errors_it_counts() {
        let sub = ConfusionCell { reference: Some("PoI".into()), hypothesis: Some("Lat".into()) };
        let del = ConfusionCell { reference: Some("PoI".into()), hypothesis: None };
        let ins = ConfusionCell { reference: None, hypothesis: Some("Add".into()) };
        assert!(sub.matches(&error(Some("PoI"), Some("Lat"))));
        assert!(!sub.matches(&error(Some("PoI"), None)));
        assert!(del.matches(&error(Some("PoI"), None)));
        assert!(ins.matches(&error(None, Some("Add"))));
        assert!(!ins.matches(&error(Some("Add"), Some("Add"))));
        assert_eq!(sub.describe(), "PoI recognised as Lat");
        assert_eq!(del.describe(), "PoI deleted");
        assert_eq!(ins.describe(), "Add inserted");
    }

    #[test]
    fn spans_cover_both_tiers_and_marks_come_in_time_order() {
        let mut e = error(Some("PoI"), Some("Lat"));
        e.reference_span = Some((10, 40));
        e.hypothesis_span = Some((5, 30));
        let l = Located { demo: 0, record: &e };
        assert_eq!((l.start_frame(), l.span()), (5, Some((5, 40))));
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("sessions/sample");
        let loaded = LoadedSession::open(&dir).expect("the sample opens");
        let all = all_errors(&loaded);
        assert!(!all.is_empty(), "the sample's hypotheses make errors");
        // One set: the list is every timeline's marks, and the tallies count it.
        let marks: usize = (0..loaded.session.demonstrations.len()).map(|k| marks_of(&loaded, k).len()).sum();
        assert_eq!(all.len(), marks);
        assert_eq!(tallies(&loaded).iter().map(ErrorTally::errors).sum::<usize>(), all.len());
        let marks = marks_of(&loaded, all[0].demo);
        assert!(!marks.is_empty() && marks.windows(2).all(|w| w[0].span.0 <= w[1].span.0));
        assert!(marks_of(&loaded, usize::MAX).is_empty());
    }
}
