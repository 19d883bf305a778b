//! A tier file read for one demonstration (issue 5), through the same
//! functions as `grasplab import tiers` ([`crate::ingest::tiers`]): its
//! tiers, and which one would replace the demonstration's reference. The
//! tier import window (`ui::tier_files`) shows it and pushes
//! [`super::EditCommand::ReplaceReference`].

use std::path::{Path, PathBuf};

use anyhow::{bail, Result};

use crate::data::{Demonstration, Session};
use crate::formats::Tier;
use crate::ingest::tiers::{fit_reference, format_of, read_tier_file, TierChoice};
use crate::model::Segment;

/// The tiers of one file, read with one demonstration's clock.
#[derive(Debug, Clone, PartialEq)]
pub struct TierFile {
    /// The file.
    pub path: PathBuf,
    /// The demonstration whose reference it would replace.
    pub demo: String,
    /// The file's tiers.
    pub tiers: Vec<Tier>,
    /// The tier chosen.
    pub chosen: usize,
}

impl TierFile {
    /// Reads the tiers of `path` for demonstration `d`, choosing the one
    /// named `reference` when there is one.
    pub fn read(session: &Session, d: &Demonstration, path: &Path) -> Result<Self> {
        let format = format_of(path, None)?;
        let tiers = read_tier_file(session, d, path, format)?;
        if tiers.is_empty() {
            bail!("{}: holds no tier", path.display());
        }
        let chosen = tiers.iter().position(|t| t.name == TierChoice::Reference.name()).unwrap_or(0);
        Ok(Self { path: path.to_path_buf(), demo: d.id.clone(), tiers, chosen })
    }

    /// The chosen tier's segments, checked as `d`'s reference (cut at the
    /// recording's end, with a note saying so, where the tier runs past it).
    pub fn checked(&self, session: &Session, d: &Demonstration) -> Result<(Vec<Segment>, Vec<String>)> {
        let tier = self.tiers.get(self.chosen).ok_or_else(|| anyhow::anyhow!("choose a tier"))?;
        fit_reference(session, d, tier, &self.path.display().to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ingest::tiers::{export_tiers, TierFormat};

    fn sample() -> Session {
        Session::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("sessions/sample")).expect("sample loads")
    }

    #[test]
    fn export_writes_reference_and_hypothesis_and_reads_back() {
        let s = sample();
        let dir = tempfile::tempdir().expect("tempdir");
        let demos: Vec<&Demonstration> = s.demonstrations.iter().take(2).collect();
        let r = export_tiers(&s, &demos, TierFormat::Eaf, dir.path(), true).expect("exports");
        assert_eq!(r.written.len(), 2);
        assert!(r.skipped.is_empty());
        let d = demos[0];
        let back = TierFile::read(&s, d, &r.written[0]).expect("reads");
        let names: Vec<&str> = back.tiers.iter().map(|t| t.name.as_str()).collect();
        assert_eq!(names, ["reference", "hypothesis"]);
        assert_eq!(back.tiers[back.chosen].name, "reference");
        let (segments, note) = back.checked(&s, d).expect("valid");
        assert_eq!(Some(&segments), d.reference.as_ref());
        assert!(note.is_empty(), "{note:?}");

        let lab = export_tiers(&s, &demos[..1], TierFormat::Lab, &dir.path().join("one.lab"), false).expect("lab");
        let files: Vec<String> =
            lab.written.iter().map(|p| p.file_name().unwrap_or_default().to_string_lossy().into()).collect();
        assert_eq!(files, ["one.lab", "one.rec"]);
        assert!(export_tiers(&s, &demos, TierFormat::Lab, &dir.path().join("x.lab"), false).is_err());

        // A label sheet: the same tiers, chosen and checked the same way;
        // one written for another demonstration names no row of this one.
        let sheets = export_tiers(&s, &demos, TierFormat::Sheet, &dir.path().join("sheets"), true).expect("sheets");
        let back = TierFile::read(&s, d, &sheets.written[0]).expect("reads the sheet");
        let names: Vec<&str> = back.tiers.iter().map(|t| t.name.as_str()).collect();
        assert_eq!(names, ["hypothesis", "reference"]);
        assert_eq!(back.tiers[back.chosen].name, "reference");
        assert_eq!(Some(&back.checked(&s, d).expect("valid").0), d.reference.as_ref());
        let e = TierFile::read(&s, d, &sheets.written[1]).expect_err("another recording's sheet");
        assert!(format!("{e:#}").contains("no row names demonstration"), "{e:#}");
    }

    #[test]
    fn a_tier_with_unknown_labels_is_refused() {
        let s = sample();
        let d = &s.demonstrations[0];
        let dir = tempfile::tempdir().expect("tempdir");
        let mut bad = d.reference.clone().expect("reference");
        bad[0].label = "NoSuchGrasp".into();
        let path = dir.path().join("bad.TextGrid");
        let clock = crate::ingest::tiers::clock_of(d, &s.profile).expect("clock");
        crate::formats::textgrid::write_textgrid_file(&path, &[Tier::new("reference", bad)], &clock).expect("writes");
        let dialog = TierFile::read(&s, d, &path).expect("reads");
        let e = dialog.checked(&s, d).expect_err("unknown label");
        assert!(format!("{e:#}").contains("\"NoSuchGrasp\""), "{e:#}");
    }

    /// An annotation tool's tier ends with its video, often after the glove
    /// stream stopped: it is cut at the last frame, and the note says so.
    #[test]
    fn a_tier_past_the_recordings_end_is_cut_and_a_grasp_after_it_refused() {
        let s = sample();
        let d = &s.demonstrations[0];
        let n = d.frame_count();
        let dir = tempfile::tempdir().expect("tempdir");
        let clock = crate::ingest::tiers::clock_of(d, &s.profile).expect("clock");
        let reference = d.reference.clone().expect("reference");
        let mut long = reference.clone();
        long.last_mut().expect("a segment").end = n + 40;
        long.push(Segment::new("SIL", n + 41, n + 90));
        let path = dir.path().join("long.TextGrid");
        crate::formats::textgrid::write_textgrid_file(&path, &[Tier::new("reference", long)], &clock).expect("writes");
        let (segments, note) = TierFile::read(&s, d, &path).expect("reads").checked(&s, d).expect("cut");
        assert_eq!(segments, reference);
        assert_eq!(note.len(), 1, "{note:?}");
        assert!(note[0].contains("past the recording's last frame") && note[0].contains("1 segment(s)"), "{note:?}");

        let mut after = reference.clone();
        after.last_mut().expect("a segment").end = n + 40;
        after.push(Segment::new("PoS", n + 41, n + 90));
        let path = dir.path().join("other.TextGrid");
        crate::formats::textgrid::write_textgrid_file(&path, &[Tier::new("reference", after)], &clock).expect("writes");
        let e = TierFile::read(&s, d, &path).expect("reads").checked(&s, d).expect_err("a grasp after the end");
        assert!(format!("{e:#}").contains("another recording"), "{e:#}");
    }

    /// A video annotation stays valid where the glove stream paused: an
    /// interval inside a gap of the recording is left out, with a note.
    #[test]
    fn an_interval_inside_a_gap_is_left_out_with_a_note() {
        let mut s = sample();
        let k = 100;
        for t in s.demonstrations[0].timestamps.iter_mut().skip(k + 1) {
            *t += 2.0;
        }
        let d = &s.demonstrations[0];
        let (gap_start, after, end) = (d.timestamps[k], d.timestamps[k + 1], d.timestamps[d.frame_count() - 1]);
        let intervals = [
            (0.0, gap_start, "SIL"),
            (gap_start, gap_start + 0.1, "GARBAGE"),
            (gap_start + 0.1, gap_start + 0.9, "PoS"),
            (gap_start + 0.9, after, "GARBAGE"),
            (after, end, "SIL"),
        ];
        let mut text = format!(
            "File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n\nxmin = 0\nxmax = {end}\ntiers? <exists>\nsize = 1\n\
             item []:\n    item [1]:\n        class = \"IntervalTier\"\n        name = \"reference\"\n        xmin = 0\n\
             xmax = {end}\n        intervals: size = {}\n",
            intervals.len()
        );
        for (i, (a, b, l)) in intervals.iter().enumerate() {
            text += &format!("        intervals [{}]:\n xmin = {a}\n xmax = {b}\n text = \"{l}\"\n", i + 1);
        }
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("gap.TextGrid");
        std::fs::write(&path, text).expect("writes");
        let (segments, notes) = TierFile::read(&s, d, &path).expect("reads").checked(&s, d).expect("fits");
        let labels: Vec<&str> = segments.iter().map(|x| x.label.as_str()).collect();
        assert!(!labels.contains(&"PoS"), "{labels:?}");
        assert_eq!(notes.len(), 1, "{notes:?}");
        assert!(notes[0].contains("\"PoS\"") && notes[0].contains("no recorded frame"), "{notes:?}");
    }
}
