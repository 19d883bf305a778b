//! The task a model set recognises: the classes it was trained on and the
//! grammar built from them.
//!
//! A grammar names models; a model no training demonstration showed keeps its
//! flat-start parameters and, in a network, wins wherever the trained models
//! fit badly (on a real glove one untrained Kamakura model took 49 of 60 grasps
//! of a fold). So the default grammar is built from the classes the training
//! transcriptions actually use, and a grammar given by the user must not name
//! an untrained model.

use std::collections::BTreeSet;

use anyhow::{bail, Result};

use crate::model::{ClassInventory, ClassRole, Grammar};

/// The classes of an inventory that a set of prepared training transcriptions
/// uses, by role.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct TrainedClasses {
    /// Grasp classes, in inventory order.
    pub grasps: Vec<String>,
    /// Release classes, in inventory order (empty for tasks without a release).
    pub releases: Vec<String>,
    /// Garbage classes used.
    pub garbage: Vec<String>,
    /// Silence classes used.
    pub silence: Vec<String>,
    /// Whether garbage occurs between a grasp and its release in the
    /// transcriptions (a manipulation while holding). Only then does the
    /// grammar allow it there: an untrained garbage-in-the-hold path let a
    /// grasp's "release" swallow the rest and the next grasp (on a simulated
    /// fingertip glove, 3 of 48 grasps).
    pub garbage_in_hold: bool,
    /// Whether silence follows a grasp (directly or after garbage) in a
    /// transcription without a release. Only then may a recording end on
    /// silence after its last grasp: a hand holding an object until the
    /// recording stops is as still as a hand at rest, and an untrained
    /// grasp-then-silence path took the holds of a bend-sensor glove's
    /// per-grasp recordings (grasp starts a median 0.5 s early).
    pub silence_after_grasp: bool,
    /// Whether every training transcription holds exactly one grasp: the
    /// recordings are one file per grasp. Only then does the network hold one
    /// grasp per recording; otherwise it allows any number. Set by
    /// [`Self::from_transcriptions`] (a flat label list does not know where
    /// one recording ends). On a bend-sensor glove recorded reach-and-hold,
    /// one file per grasp, the any-number network let the reach's opening
    /// hand be taken for a short extra grasp before the real one.
    pub one_grasp_each: bool,
    /// Whether garbage directly follows a grasp in a transcription. Without a
    /// release and with one grasp per recording, only then may garbage follow
    /// the grasp in the network (otherwise it stands for the next reach).
    pub garbage_after_grasp: bool,
}

impl TrainedClasses {
    /// The classes of `inv` that occur in `labels` (every label of every
    /// prepared transcription), each role in inventory order.
    pub fn from_labels<'a>(inv: &ClassInventory, labels: impl IntoIterator<Item = &'a String>) -> Self {
        let seq: Vec<&str> = labels.into_iter().map(String::as_str).collect();
        let used: BTreeSet<&str> = seq.iter().copied().collect();
        let role = |l: &str| inv.role_of(l);
        let garbage_in_hold = seq.windows(3).any(|w| {
            role(w[0]) == Some(ClassRole::Grasp)
                && role(w[1]) == Some(ClassRole::Garbage)
                && role(w[2]) == Some(ClassRole::Release)
        });
        let silence_after_grasp =
            seq.windows(2).any(|w| role(w[0]) == Some(ClassRole::Grasp) && role(w[1]) == Some(ClassRole::Silence))
                || seq.windows(3).any(|w| {
                    role(w[0]) == Some(ClassRole::Grasp)
                        && role(w[1]) == Some(ClassRole::Garbage)
                        && role(w[2]) == Some(ClassRole::Silence)
                });
        let of = |role: ClassRole| -> Vec<String> {
            inv.classes
                .iter()
                .filter(|c| c.role == role && used.contains(c.name.as_str()))
                .map(|c| c.name.clone())
                .collect()
        };
        Self {
            grasps: of(ClassRole::Grasp),
            releases: of(ClassRole::Release),
            garbage: of(ClassRole::Garbage),
            silence: of(ClassRole::Silence),
            garbage_in_hold,
            silence_after_grasp,
            one_grasp_each: false,
            garbage_after_grasp: seq
                .windows(2)
                .any(|w| role(w[0]) == Some(ClassRole::Grasp) && role(w[1]) == Some(ClassRole::Garbage)),
        }
    }

    /// [`Self::from_labels`] over whole transcriptions: the classes of all of
    /// them, and what follows a grasp read within each (the end of one
    /// recording is not followed by the start of the next).
    pub fn from_transcriptions(inv: &ClassInventory, transcriptions: &[Vec<String>]) -> Self {
        let mut t = Self::from_labels(inv, transcriptions.iter().flatten());
        let each: Vec<Self> = transcriptions.iter().map(|tr| Self::from_labels(inv, tr)).collect();
        t.garbage_in_hold = each.iter().any(|e| e.garbage_in_hold);
        t.silence_after_grasp = each.iter().any(|e| e.silence_after_grasp);
        t.garbage_after_grasp = each.iter().any(|e| e.garbage_after_grasp);
        t.one_grasp_each = !transcriptions.is_empty()
            && transcriptions
                .iter()
                .all(|tr| tr.iter().filter(|l| inv.role_of(l) == Some(ClassRole::Grasp)).count() == 1);
        t
    }

    /// Keeps only the grasps named in `classes` (all of which must be trained).
    pub fn restrict(&mut self, classes: &[String]) -> Result<()> {
        let untrained: Vec<&str> = classes.iter().filter(|c| !self.grasps.contains(c)).map(String::as_str).collect();
        if !untrained.is_empty() {
            bail!(
                "classes {} are not grasps the models were trained on (trained: {})",
                untrained.join(", "),
                self.grasps.join(", ")
            );
        }
        self.grasps.retain(|g| classes.contains(g));
        Ok(())
    }

    /// Every model these classes name.
    pub fn models(&self) -> BTreeSet<String> {
        self.grasps.iter().chain(&self.releases).chain(&self.garbage).chain(&self.silence).cloned().collect()
    }

    /// The task grammar over these classes, in the thesis's notation (4.4.3):
    /// any number of grasps, each optionally preceded by garbage or silence and
    /// followed by optional garbage, a release when the task has one, and
    /// optional garbage or silence. Garbage between a grasp and its release
    /// only when the transcriptions have it there ([`Self::garbage_in_hold`]);
    /// exactly one grasp when every transcription has one
    /// ([`Self::one_grasp_each`]); with every Kamakura class trained, garbage
    /// in the hold and several grasps per recording this is the thesis's
    /// grammar.
    pub fn grammar(&self) -> Result<String> {
        if self.grasps.is_empty() {
            bail!("no grasp class occurs in the training transcriptions, so there is nothing to recognise");
        }
        let alt = |names: &[String]| names.join(" | ");
        let mut filler: Vec<String> = self.garbage.clone();
        filler.extend(self.silence.iter().cloned());
        let opt = |names: &[String]| if names.is_empty() { String::new() } else { format!("[{}] ", alt(names)) };
        let release = if self.releases.is_empty() {
            String::new()
        } else if self.releases.len() == 1 {
            format!("{} ", self.releases[0])
        } else {
            format!("({}) ", alt(&self.releases))
        };
        // Garbage in the hold only where the transcriptions have it (and
        // after a grasp without a release, as the next reach, where there is
        // a next grasp or the transcriptions have garbage there).
        let reach_after = self.releases.is_empty() && (!self.one_grasp_each || self.garbage_after_grasp);
        let hold = if self.garbage_in_hold || reach_after { opt(&self.garbage) } else { String::new() };
        // After a grasp without a release, silence only where the
        // transcriptions have it (the garbage of `hold` is the next reach).
        let after = if self.releases.is_empty() && !self.silence_after_grasp { String::new() } else { opt(&filler) };
        let body = format!("{}GRASP {}{}{}", opt(&filler), hold, release, after);
        let times = if self.one_grasp_each { "" } else { "*" };
        Ok(format!("GRASP = ({})\n({}){times}\n", alt(&self.grasps), body.trim_end()))
    }
}

/// Checks that a grammar given by the user parses over the inventory and names
/// only trained models; returns it unchanged.
pub fn check_grammar(text: &str, file: &str, inv: &ClassInventory, trained: &TrainedClasses) -> Result<String> {
    let classes: Vec<&str> = inv.classes.iter().map(|c| c.name.as_str()).collect();
    let g = Grammar::parse(text, &classes).map_err(|e| anyhow::anyhow!("{file}: {e}"))?;
    let models = trained.models();
    let untrained: Vec<String> = g.main.models().into_iter().filter(|m| !models.contains(m)).collect();
    if !untrained.is_empty() {
        bail!(
            "{file}: the grammar names {} that no training demonstration shows; untrained models would win by chance \
             (trained: {})",
            untrained.join(", "),
            models.into_iter().collect::<Vec<_>>().join(", ")
        );
    }
    Ok(text.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::grammar::THESIS_GRAMMAR;

    fn labels(ls: &[&str]) -> Vec<String> {
        ls.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn all_kamakura_classes_give_the_thesis_language() {
        let inv = ClassInventory::kamakura();
        let mut all: Vec<String> = inv.classes.iter().map(|c| c.name.clone()).collect();
        all.extend(["SIL", "PoS", "GARBAGE", "RLS"].map(String::from));
        let t = TrainedClasses::from_labels(&inv, &all);
        let text = t.grammar().expect("grammar");
        let names: Vec<&str> = inv.classes.iter().map(|c| c.name.as_str()).collect();
        let ours = Grammar::parse(&text, &names).expect("parses");
        let thesis = Grammar::parse(THESIS_GRAMMAR, &names).expect("parses");
        assert_eq!(ours.main.models(), thesis.main.models());
        assert!(text.contains("RLS"), "{text}");
        assert!(text.contains("GRASP [GARBAGE] RLS"), "{text}");
    }

    #[test]
    fn garbage_stays_out_of_the_hold_unless_the_transcriptions_put_it_there() {
        let inv = ClassInventory::kamakura();
        let used = labels(&["SIL", "GARBAGE", "PoS", "RLS", "GARBAGE", "Tip", "RLS", "SIL"]);
        let t = TrainedClasses::from_labels(&inv, &used);
        assert!(!t.garbage_in_hold);
        let text = t.grammar().expect("grammar");
        assert!(text.contains("GRASP RLS"), "{text}");
        let held = TrainedClasses::from_labels(&inv, &labels(&["SIL", "PoS", "GARBAGE", "RLS", "SIL"]));
        assert!(held.garbage_in_hold);
        assert!(held.grammar().expect("grammar").contains("GRASP [GARBAGE] RLS"));
    }

    #[test]
    fn untrained_grasps_and_a_missing_release_stay_out() {
        let inv = ClassInventory::kamakura();
        let used = labels(&["SIL", "GARBAGE", "PoS", "GARBAGE", "Tip", "SIL"]);
        let t = TrainedClasses::from_labels(&inv, &used);
        assert_eq!(t.grasps, labels(&["PoS", "Tip"]));
        assert!(t.releases.is_empty());
        let text = t.grammar().expect("grammar");
        assert!(!text.contains("RLS") && !text.contains("PoH"), "{text}");
        let names: Vec<&str> = inv.classes.iter().map(|c| c.name.as_str()).collect();
        let g = Grammar::parse(&text, &names).expect("parses");
        let models: BTreeSet<String> = g.main.models().into_iter().collect();
        assert_eq!(models, t.models());
    }

    #[test]
    fn a_task_without_release_ends_on_silence_only_where_its_transcriptions_do() {
        let inv = ClassInventory::kamakura();
        // One file per grasp: the hold runs to the end of the recording. Read
        // flat, "Tip" would seem followed by the next file's "SIL".
        let per_grasp = vec![labels(&["SIL", "GARBAGE", "Tip"]), labels(&["SIL", "GARBAGE", "PoS"])];
        let t = TrainedClasses::from_transcriptions(&inv, &per_grasp);
        assert!(!t.silence_after_grasp);
        assert!(TrainedClasses::from_labels(&inv, per_grasp.iter().flatten()).silence_after_grasp);
        let text = t.grammar().expect("grammar");
        assert!(text.contains("[GARBAGE | SIL] GRASP)\n"), "{text}");
        let ended = TrainedClasses::from_transcriptions(&inv, &[labels(&["SIL", "GARBAGE", "Tip", "GARBAGE", "SIL"])]);
        assert!(ended.silence_after_grasp);
        assert!(ended.grammar().expect("grammar").contains("GRASP [GARBAGE] [GARBAGE | SIL]"));
    }

    /// One recording per grasp: the network holds exactly one, so the
    /// opening hand of a reach is not a grasp of its own before the real one.
    #[test]
    fn one_grasp_per_recording_gives_a_network_of_one_grasp() {
        let inv = ClassInventory::kamakura();
        let names: Vec<&str> = inv.classes.iter().map(|c| c.name.as_str()).collect();
        let each = vec![labels(&["SIL", "GARBAGE", "PoS", "RLS", "SIL"]), labels(&["SIL", "Tip", "RLS", "SIL"])];
        let t = TrainedClasses::from_transcriptions(&inv, &each);
        assert!(t.one_grasp_each);
        let text = t.grammar().expect("grammar");
        assert!(!text.contains('*'), "{text}");
        let g = Grammar::parse(&text, &names).expect("parses");
        assert_eq!(g.main.models().into_iter().collect::<BTreeSet<_>>(), t.models());
        // A recording with two grasps keeps the loop.
        let task = vec![labels(&["SIL", "PoS", "RLS", "GARBAGE", "Tip", "RLS", "SIL"]), each[1].clone()];
        let many = TrainedClasses::from_transcriptions(&inv, &task);
        assert!(!many.one_grasp_each);
        assert!(many.grammar().expect("grammar").contains(")*"));
        // Garbage after the grasp of a reach-and-hold stays where the
        // transcriptions have it.
        let held_then_moved = vec![labels(&["SIL", "PoS", "GARBAGE"]), labels(&["SIL", "Tip"])];
        let t = TrainedClasses::from_transcriptions(&inv, &held_then_moved);
        assert!(t.grammar().expect("grammar").contains("GRASP [GARBAGE])"));
    }

    #[test]
    fn a_user_grammar_naming_an_untrained_model_is_refused() {
        let inv = ClassInventory::kamakura();
        let t = TrainedClasses::from_labels(&inv, &labels(&["SIL", "PoS", "RLS", "SIL"]));
        let e = check_grammar("(SIL PoS RLS PoH RLS SIL)", "task.gram", &inv, &t).expect_err("PoH untrained");
        assert!(format!("{e:#}").contains("task.gram") && format!("{e:#}").contains("PoH"), "{e:#}");
        assert!(check_grammar("(SIL PoS RLS SIL)", "task.gram", &inv, &t).is_ok());
        let mut r = t.clone();
        assert!(r.restrict(&labels(&["PoH"])).is_err());
    }
}
