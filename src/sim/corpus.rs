//! Whole simulated corpora: users, label sets, demonstrations with
//! frame-exact ground truth, and the train/test split (thesis 5.1).
//!
//! # A demonstration
//! SIL (hand at rest) → for each of its grasps: reach with preshaping and
//! involuntary finger motion, then closing until contact (both GARBAGE) →
//! the grasp, from contact onset, held with small manipulation → RLS, from the
//! start of contact loss while the hand opens until it is open → SIL or
//! GARBAGE (moving on) → ... → SIL. Joint trajectories between key postures
//! follow the minimum-jerk profile `10τ³ − 15τ⁴ + 6τ⁵` (Flash & Hogan), the
//! usual model of smooth human point-to-point motion.
//!
//! # Labels
//! `truth` holds the frame-exact SIL / GARBAGE / grasp / RLS segments. The
//! `transcription` holds only the grasp-RLS pairs, as the thesis's label sets
//! did: SIL and GARBAGE are left out because the users were only told which
//! grasps to do, and training inserts GARBAGE itself (5.1).
//!
//! # Determinism
//! Every demonstration draws from its own ChaCha8 stream seeded from (corpus
//! seed, user, demonstration index), so demonstrations are generated in
//! parallel and the result is bit-identical for a seed.
//!
//! # Parameters
//! Every constant below says where it comes from; none is tuned to make a
//! recognition accuracy come out.

use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use crate::data::{
    Calibration, CalibrationPoses, DataResult, Demonstration, DeviceProfile, Dof, LabelSet, Place, RawFrames,
    SensorMask, Session, Split, UserRecord,
};
use crate::model::{ClassInventory, Segment};

use super::artefacts::{
    apply_signal_artefacts, draw_pad_baselines, draw_posture_offset, draw_stuck_channels, drop_gaps,
    end_without_release, split_per_grasp, GloveArtefacts,
};
use super::contacts::contact_pattern;
use super::geometry::{execute_grasp, PadSensing};
use super::gloves::GloveLayout;
use super::hand::{HandPose, HandSkeleton};
use super::objects::object_for_grasp;
use super::postures::{circle_pose, posture, GRASPS};
use super::users::{gauss, UserModel};

pub use super::events::{ContactEvent, GARBAGE, RLS, SIL};

/// Glove noise (raw counts, 1σ) before 8-bit quantisation: the CyberGlove's
/// resolution is about half a degree, i.e. one count; electrical noise is
/// below that.
pub const GLOVE_NOISE_COUNTS: f64 = 0.6;
/// Physiological tremor (deg, 1σ amplitude) at 8-12 Hz: visible in the glove
/// even when the hand is still, so SIL is not perfectly flat.
pub const TREMOR_DEG: f64 = 0.25;
/// Tactile noise (raw counts, 1σ): 0.1 % of the 12-bit full scale, the PPS
/// sensors' non-repeatability (4.3.3).
pub const TACTILE_NOISE_COUNTS: f64 = 4.0;
/// Mean unloaded reading of a pad (raw counts): capacitive sensors read a
/// small offset with no pressure; 1.5 % of full scale, ±0.4 % per pad.
pub const TACTILE_BASELINE_COUNTS: (f64, f64) = (60.0, 15.0);
/// Time for a pad's reading to rise from first touch to full pressure (s):
/// the compliant layer compresses within a few frames.
pub const CONTACT_RISE_S: f64 = 0.06;
/// Fraction of the full reading present in the first frame of contact.
pub const CONTACT_ONSET_FRACTION: f64 = 0.4;
/// Per-frame probability that a degraded pad's cable fault switches on, at
/// full degradation (5.1: bent cable fixations produce erroneous data).
pub const FAULT_ON_PER_FRAME: f64 = 0.03;
/// Per-frame probability that a fault switches off (faults last ~100 ms).
pub const FAULT_OFF_PER_FRAME: f64 = 0.1;

/// The sensitivity of the thesis's PPS pads, 0.06 psi of their 60 psi full
/// scale (4.3.3): a pad reading less than this fraction is not "in contact"
/// in [`ContactEvent::pads`] (its force still adds to the reading).
pub const PAD_SENSITIVITY_FRACTION: f64 = 0.06 / 60.0;

/// The user's grip force over the slip force is `1 + SAFETY_PER_GRIP × grip`:
/// 1.34-1.46 for a normal grip (0.85-1.15), 1.18 for the loose gripper (0.45).
/// Westling & Johansson (1984) report safety margins of 10-40 % of the grip
/// force, grip forces 1.1-1.7 times the slip force.
pub const SAFETY_PER_GRIP: f64 = 0.4;

/// Where the pads' contacts come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ContactModel {
    /// Per-grasp tables of pad probabilities and pressures ([`super::contacts`]);
    /// the simulator's original model, kept so that older corpora and
    /// sessions can be regenerated exactly. The default: with geometric
    /// contacts, light grasps load the pads too little for the existing
    /// test `sim_corpus::grasp_segments_start_at_contact_onset` (40 counts
    /// above rest within two frames of contact).
    #[default]
    Table,
    /// The hand closes on an object of the grasp's kind by forward kinematics
    /// and the pads' readings follow from their distance to its surface and
    /// a compliant contact ([`super::geometry`], [`super::objects`]).
    Geometry,
}

/// What to simulate.
#[derive(Debug, Clone, PartialEq)]
pub struct CorpusConfig {
    /// The seed.
    pub seed: u64,
    /// Number of users (thesis: 4).
    pub users: usize,
    /// Demonstrations per user (thesis: 56).
    pub demos_per_user: usize,
    /// Grasps per demonstration (thesis: 3).
    pub grasps_per_demo: usize,
    /// Training demonstrations per user; the rest test (thesis: 28).
    pub train_per_user: usize,
    /// Nominal frame period in seconds (thesis: 10 ms).
    pub frame_period: f64,
    /// Probability that a frame is skipped (the next timestamp jumps by two
    /// periods): "occasionally a 10 ms frame was skipped" (4.3.4); 1 %.
    pub skip_probability: f64,
    /// Whether the thesis's fragile pads degrade as recording goes on (5.1).
    pub degradation: bool,
    /// The user (0-based) who grips loosely like the thesis's User4.
    pub loose_user: Option<usize>,
    /// The user (0-based) who keeps a constant speed like the thesis's User3.
    pub careful_user: Option<usize>,
    /// Where the pads' contacts come from.
    pub contact_model: ContactModel,
    /// Artefacts of real gloves (none by default).
    pub artefacts: GloveArtefacts,
    /// The glove recorded with.
    pub glove: GloveLayout,
    /// The grasp classes the label sets draw from (thesis: all 14 of
    /// Kamakura's); a task with a few objects uses a few of them.
    pub classes: Vec<&'static str>,
}

impl CorpusConfig {
    /// The thesis's setup: 4 users × 56 demonstrations of 3 grasps, 28/28 split.
    pub fn thesis(seed: u64) -> Self {
        Self {
            seed,
            users: 4,
            demos_per_user: 56,
            grasps_per_demo: 3,
            train_per_user: 28,
            frame_period: 0.01,
            skip_probability: 0.01,
            degradation: true,
            loose_user: Some(3),
            careful_user: Some(2),
            contact_model: ContactModel::default(),
            artefacts: GloveArtefacts::none(),
            glove: GloveLayout::Thesis,
            classes: GRASPS.to_vec(),
        }
    }

    /// The thesis's setup with contacts from geometry instead of tables.
    pub fn thesis_geometric(seed: u64) -> Self {
        Self { contact_model: ContactModel::Geometry, ..Self::thesis(seed) }
    }

    /// A small corpus for tests: 2 users × 4 demonstrations, 2/2 split.
    pub fn small(seed: u64) -> Self {
        Self {
            users: 2,
            demos_per_user: 4,
            train_per_user: 2,
            loose_user: Some(1),
            careful_user: None,
            ..Self::thesis(seed)
        }
    }
}

/// A simulated user with their calibration session.
#[derive(Debug, Clone, PartialEq)]
pub struct SimUser {
    /// The user's parameters.
    pub model: UserModel,
    /// The two calibration poses as the glove read them.
    pub poses: CalibrationPoses,
    /// The calibration computed from them.
    pub calibration: Calibration,
}

/// A simulated corpus.
#[derive(Debug, Clone, PartialEq)]
pub struct Corpus {
    /// The device.
    pub profile: DeviceProfile,
    /// The users.
    pub users: Vec<SimUser>,
    /// All demonstrations, user by user in recording order.
    pub demonstrations: Vec<Demonstration>,
    /// Per demonstration (same order), the contacts of its grasps.
    pub contacts: Vec<Vec<ContactEvent>>,
    /// The train/test split.
    pub split: Split,
    /// One train and one test label set per user.
    pub label_sets: Vec<LabelSet>,
    /// The pads that degraded (the thesis's mask) or none.
    pub mask: SensorMask,
    /// The channels stuck at a constant in every recording (artefacts), by name.
    pub stuck_channels: Vec<String>,
}

impl Corpus {
    /// A session holding the corpus: users with calibrations, demonstrations,
    /// label sets, split and the degraded pads as the sensor mask.
    pub fn to_session(&self, name: &str) -> Session {
        let mut s = Session::new(name, self.profile.clone());
        s.description = "simulated corpus".into();
        s.inventory = ClassInventory::kamakura();
        s.users = self
            .users
            .iter()
            .map(|u| UserRecord {
                id: u.model.id.clone(),
                description: u.model.description.clone(),
                calibration: Some(u.calibration.clone()),
                calibration_poses: Some(u.poses.clone()),
                hand_scale: Some(u.model.hand_scale),
            })
            .collect();
        s.demonstrations = self.demonstrations.clone();
        s.label_sets = self.label_sets.clone();
        s.split = self.split.clone();
        s.mask = self.mask.clone();
        s
    }
}

/// Mixes seed, user and demonstration index into one stream seed (SplitMix64).
fn stream_seed(seed: u64, a: u64, b: u64) -> u64 {
    let mut z = seed ^ a.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ b.wrapping_mul(0xD1B5_4A32_D192_ED03);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Stream tags so that user, label and demo streams never coincide.
const TAG_USER: u64 = 1 << 40;
const TAG_LABELS: u64 = 2 << 40;
const TAG_SESSION: u64 = 3 << 40;
const TAG_ARTEFACTS: u64 = 4 << 40;

/// Simulates a corpus.
pub fn simulate_corpus(config: &CorpusConfig) -> DataResult<Corpus> {
    let profile = config.glove.profile();
    let sensing = config.glove.sensing();
    let reference_hand = HandSkeleton::load_default();
    let art = &config.artefacts;
    let degradation = Degradation::new(config, &profile);
    let mut users = Vec::with_capacity(config.users);
    let mut label_sets = Vec::new();
    let mut plans: Vec<(usize, usize, Vec<&'static str>, bool)> = Vec::new();
    for u in 0..config.users {
        let mut rng = ChaCha8Rng::seed_from_u64(stream_seed(config.seed, TAG_USER + u as u64, 0));
        let mut model =
            UserModel::generate(u, &profile, config.loose_user == Some(u), config.careful_user == Some(u), &mut rng);
        // Artefacts draw from their own streams, so a corpus without them is
        // the one it always was.
        let mut arng = ChaCha8Rng::seed_from_u64(stream_seed(config.seed, TAG_ARTEFACTS + 1 + u as u64, u64::MAX));
        if let Some(range) = art.user_joint_offset_deg {
            model.posture_offset_deg = draw_posture_offset(&mut arng, range);
        }
        if let Some(range) = art.pad_baseline {
            model.pad_baseline_counts = Some(draw_pad_baselines(&mut arng, &profile, range));
        }
        let poses = calibration_poses(&profile, &model, &mut rng);
        let calibration = Calibration::from_poses(&profile, &poses.flat, &poses.circle)?;
        let mut lrng = ChaCha8Rng::seed_from_u64(stream_seed(config.seed, TAG_LABELS + u as u64, 0));
        let n_train = config.train_per_user.min(config.demos_per_user);
        let train = plan_label_set_of(&mut lrng, &config.classes, n_train, config.grasps_per_demo);
        let test =
            plan_label_set_of(&mut lrng, &config.classes, config.demos_per_user - n_train, config.grasps_per_demo);
        // Record train and test demonstrations alternately, so both sets see
        // the same sensor degradation and the same fatigue.
        let (mut ti, mut si) = (train.iter(), test.iter());
        let mut k = 0;
        loop {
            let mut any = false;
            for (it, is_train) in [(&mut ti, true), (&mut si, false)] {
                if let Some(seq) = it.next() {
                    plans.push((u, k, seq.clone(), is_train));
                    k += 1;
                    any = true;
                }
            }
            if !any {
                break;
            }
        }
        let to_labels = |set: &[Vec<&str>]| set.iter().map(|s| transcription_of(s)).collect::<Vec<_>>();
        label_sets.push(LabelSet {
            name: format!("{} train", model.id),
            user: model.id.clone(),
            sequences: to_labels(&train),
        });
        label_sets.push(LabelSet {
            name: format!("{} test", model.id),
            user: model.id.clone(),
            sequences: to_labels(&test),
        });
        users.push(SimUser { model, poses, calibration });
    }
    let hands: Vec<HandSkeleton> = users.iter().map(|u| reference_hand.scaled(u.model.hand_scale)).collect();
    let stuck = if art.stuck_channels > 0 {
        let mut rng = ChaCha8Rng::seed_from_u64(stream_seed(config.seed, TAG_ARTEFACTS, 0));
        draw_stuck_channels(&mut rng, &profile, art.stuck_channels)
    } else {
        Vec::new()
    };
    let generated: Vec<Vec<(Demonstration, Vec<ContactEvent>)>> = plans
        .par_iter()
        .map(|(u, k, seq, _)| {
            let mut rng = ChaCha8Rng::seed_from_u64(stream_seed(config.seed, *u as u64, *k as u64));
            let global = u * config.demos_per_user + k;
            let env = DemoEnv { config, profile: &profile, hand: &hands[*u], sensing };
            let (mut d, ev) =
                simulate_demonstration(&env, &users[*u].model, *k, seq, degradation.level(global), &mut rng);
            if art.is_none() {
                return vec![(d, ev)];
            }
            let mut arng =
                ChaCha8Rng::seed_from_u64(stream_seed(config.seed, TAG_ARTEFACTS + 1 + *u as u64, *k as u64));
            apply_signal_artefacts(&mut d, &profile, art, &stuck, &mut arng);
            let pieces = if art.per_grasp_files { split_per_grasp(&d, &ev) } else { vec![(d, ev)] };
            pieces
                .into_iter()
                .map(|(mut d, mut ev)| {
                    if art.no_release {
                        end_without_release(&mut d, &mut ev, &mut arng);
                    }
                    if let Some(g) = &art.gaps {
                        drop_gaps(&mut d, &mut ev, g, &mut arng);
                    }
                    (d, ev)
                })
                .collect()
        })
        .collect();
    let mut split = Split::default();
    let mut demonstrations = Vec::new();
    let mut contacts = Vec::new();
    for ((u, _, _, is_train), pieces) in plans.iter().zip(generated) {
        for (d, ev) in pieces {
            if *is_train {
                split.train.push(d.id.clone());
            } else {
                split.test.push(d.id.clone());
            }
            if art.restructures() {
                // The label sets hold what the recordings now are.
                if let Some(set) = label_sets.get_mut(2 * u + usize::from(!*is_train)) {
                    set.sequences.push(d.transcription.clone());
                }
            }
            demonstrations.push(d);
            contacts.push(ev);
        }
    }
    if art.restructures() {
        // Drop the planned sequences (the first half of each set, pushed before).
        for (i, set) in label_sets.iter_mut().enumerate() {
            let (u, test) = (i / 2, i % 2 == 1);
            let planned = plans.iter().filter(|(pu, _, _, tr)| *pu == u && *tr != test).count();
            set.sequences.drain(..planned.min(set.sequences.len()));
        }
    }
    let mask = if config.degradation { SensorMask::thesis() } else { SensorMask::none() };
    let stuck_channels = stuck.iter().map(|&c| profile.channels[c].name.clone()).collect();
    Ok(Corpus { profile, users, demonstrations, contacts, split, label_sets, mask, stuck_channels })
}

/// What every demonstration of a corpus shares.
struct DemoEnv<'a> {
    config: &'a CorpusConfig,
    profile: &'a DeviceProfile,
    /// The user's hand (the reference skeleton at their scale).
    hand: &'a HandSkeleton,
    sensing: PadSensing,
}

/// Builds a session straight from a configuration.
pub fn simulate_session(config: &CorpusConfig, name: &str) -> DataResult<Session> {
    Ok(simulate_corpus(config)?.to_session(name))
}

fn transcription_of(grasps: &[&str]) -> Vec<String> {
    grasps.iter().flat_map(|g| [g.to_string(), RLS.to_string()]).collect()
}

/// Label sequences for `n` demonstrations of `k` grasps (thesis 5.1): class
/// counts as equal as possible (within one), no grasp twice in a
/// demonstration, and no two demonstrations with the same sequence when the
/// set is large enough to avoid it.
pub fn plan_label_set<R: Rng>(rng: &mut R, n: usize, k: usize) -> Vec<Vec<&'static str>> {
    plan_label_set_of(rng, &GRASPS, n, k)
}

/// [`plan_label_set`] over the given classes (all of them when empty).
pub fn plan_label_set_of<R: Rng>(rng: &mut R, classes: &[&'static str], n: usize, k: usize) -> Vec<Vec<&'static str>> {
    let classes: &[&'static str] = if classes.is_empty() { &GRASPS } else { classes };
    let k = k.min(classes.len());
    let mut tokens: Vec<&'static str> = Vec::with_capacity(n * k);
    while tokens.len() < n * k {
        let mut cycle = classes.to_vec();
        cycle.shuffle(rng);
        tokens.extend(cycle.into_iter().take(n * k - tokens.len()));
    }
    tokens.shuffle(rng);
    let mut demos: Vec<Vec<&'static str>> = tokens.chunks(k.max(1)).map(<[_]>::to_vec).collect();
    let bad = |demos: &[Vec<&str>], i: usize| {
        let d = &demos[i];
        let dup = (0..d.len()).any(|a| (a + 1..d.len()).any(|b| d[a] == d[b]));
        dup || demos.iter().enumerate().any(|(j, e)| j != i && e == d)
    };
    // Swap tokens between demonstrations until every one is fine; the swap
    // keeps the class counts. Bounded, so a tiny set that cannot avoid a
    // repeated sequence still terminates.
    for _ in 0..20_000 {
        let Some(i) = (0..demos.len()).find(|&i| bad(&demos, i)) else {
            break;
        };
        let j = rng.random_range(0..demos.len());
        let (a, b) = (rng.random_range(0..k), rng.random_range(0..k));
        if i == j {
            continue;
        }
        let (x, y) = (demos[i][a], demos[j][b]);
        // Every swap is kept: a random walk over arrangements with equal class
        // counts, which reaches a valid one quickly for the thesis's sizes.
        demos[i][a] = y;
        demos[j][b] = x;
    }
    demos
}

/// The two calibration poses as read by this user's glove: each held for half
/// a second (50 frames) and averaged; the user's execution of the pose is off
/// by a little (2 deg for the flat hand, 4 deg for the circle, which is
/// harder to reproduce).
fn calibration_poses<R: Rng>(profile: &DeviceProfile, user: &UserModel, rng: &mut R) -> CalibrationPoses {
    let read = |pose: &HandPose, sd: f64, rng: &mut R| -> Vec<f64> {
        let mut p = *pose;
        for a in p.angles.iter_mut() {
            *a += gauss(rng, 0.0, sd);
        }
        let mut sum = vec![0.0; profile.channel_count()];
        for _ in 0..50 {
            let frame = glove_and_pad_frame(
                profile,
                user,
                &p,
                &[0.0; 2],
                &vec![0.0; profile.channel_count()],
                &vec![60.0; profile.channel_count()],
                rng,
            );
            for (s, v) in sum.iter_mut().zip(frame) {
                *s += v;
            }
        }
        sum.into_iter().map(|s| s / 50.0).collect()
    };
    let flat = read(&HandPose::flat(), 2.0, rng);
    let circle = read(&circle_pose(profile), 4.0, rng);
    CalibrationPoses { flat, circle }
}

/// One raw frame: glove channels from the pose (and wrist angles), pads from
/// pressures (normalised 0..1 per profile channel, 0 elsewhere).
fn glove_and_pad_frame<R: Rng>(
    profile: &DeviceProfile,
    user: &UserModel,
    pose: &HandPose,
    wrist: &[f64; 2],
    pressure: &[f64],
    baseline: &[f64],
    rng: &mut R,
) -> Vec<f64> {
    profile
        .channels
        .iter()
        .enumerate()
        .map(|(c, ch)| {
            let [lo, hi] = ch.raw_range;
            let v = match &ch.place {
                Place::Joint { dof } => user.raw_of_angle(c, pose.get(*dof)) + gauss(rng, 0.0, GLOVE_NOISE_COUNTS),
                Place::Wrist { axis } => {
                    let deg = if axis == "pitch" { wrist[0] } else { wrist[1] };
                    user.raw_of_angle(c, deg) + gauss(rng, 0.0, GLOVE_NOISE_COUNTS)
                }
                Place::Pad { .. } => {
                    let b = baseline.get(c).copied().unwrap_or(lo);
                    b + (hi - b) * pressure.get(c).copied().unwrap_or(0.0) + gauss(rng, 0.0, TACTILE_NOISE_COUNTS)
                }
                // Places the simulated glove has no sensor for (IMU, none...) read their rest value.
                _ => ch.rest_raw(),
            };
            v.round().clamp(lo, hi)
        })
        .collect()
}

/// The session-wide degradation of the fragile pads (5.1): each starts
/// failing at some point of the recording and gets worse linearly.
struct Degradation {
    /// (profile channel, onset as a fraction of the session, ramp length as a fraction).
    pads: Vec<(usize, f64, f64)>,
    total: usize,
}

impl Degradation {
    fn new(config: &CorpusConfig, profile: &DeviceProfile) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(stream_seed(config.seed, TAG_SESSION, 0));
        let pads = if config.degradation {
            SensorMask::thesis()
                .names()
                .filter_map(|n| profile.index_of(n))
                .map(|c| (c, rng.random_range(0.05..0.5), rng.random_range(0.2..0.5)))
                .collect()
        } else {
            Vec::new()
        };
        Self { pads, total: (config.users * config.demos_per_user).max(1) }
    }

    /// (channel, level 0..1) for the demonstration at `global` recording position.
    fn level(&self, global: usize) -> Vec<(usize, f64)> {
        let x = global as f64 / self.total as f64;
        self.pads
            .iter()
            .map(|&(c, onset, ramp)| (c, ((x - onset) / ramp).clamp(0.0, 1.0)))
            .filter(|(_, l)| *l > 0.0)
            .collect()
    }
}

/// Smooth zero-mean involuntary motion, windowed so it starts and ends at 0.
#[derive(Clone)]
struct Wiggle {
    /// Per degree of freedom: (amplitude deg, frequency Hz, phase).
    terms: Vec<[(f64, f64, f64); 2]>,
}

impl Wiggle {
    fn none() -> Self {
        Self { terms: Vec::new() }
    }

    fn new<R: Rng>(rng: &mut R, amplitude: f64, freq: (f64, f64)) -> Self {
        let terms = (0..16)
            .map(|_| {
                let mut t = [(0.0, 0.0, 0.0); 2];
                for x in &mut t {
                    *x = (
                        gauss(rng, 0.0, amplitude),
                        rng.random_range(freq.0..freq.1),
                        rng.random_range(0.0..std::f64::consts::TAU),
                    );
                }
                t
            })
            .collect();
        Self { terms }
    }

    fn at(&self, dof: usize, t: f64, tau: f64) -> f64 {
        let Some(terms) = self.terms.get(dof) else {
            return 0.0;
        };
        let window = (std::f64::consts::PI * tau).sin().powi(2);
        window * terms.iter().map(|(a, f, p)| a * (std::f64::consts::TAU * f * t + p).sin()).sum::<f64>()
    }
}

/// One phase of the script.
struct Phase {
    label: &'static str,
    t0: f64,
    t1: f64,
    from: HandPose,
    to: HandPose,
    wiggle: Wiggle,
}

/// A grasp's contact: pads (profile channel, full pressure), onset and the
/// start and duration of the contact loss.
struct Contact {
    grasp: &'static str,
    pads: Vec<(usize, f64)>,
    object: Option<String>,
    onset: f64,
    loss_start: f64,
    loss_duration: f64,
    /// Pressure modulation during the hold (manipulation): frequency, phase.
    modulation: (f64, f64),
}

fn min_jerk(tau: f64) -> f64 {
    let t = tau.clamp(0.0, 1.0);
    t * t * t * (10.0 - 15.0 * t + 6.0 * t * t)
}

fn clamp_pose(mut p: HandPose) -> HandPose {
    for (i, a) in p.angles.iter_mut().enumerate() {
        let (lo, hi) = match Dof::ALL[i] {
            Dof::IndexMiddleAbduction | Dof::MiddleRingAbduction | Dof::RingPinkieAbduction => (-15.0, 30.0),
            Dof::PalmArch => (0.0, 40.0),
            _ => (-15.0, 110.0),
        };
        *a = a.clamp(lo, hi);
    }
    p
}

/// Simulates one demonstration of `grasps` by `user` (recording index `k`).
fn simulate_demonstration<R: Rng>(
    env: &DemoEnv<'_>,
    user: &UserModel,
    k: usize,
    grasps: &[&'static str],
    degraded: Vec<(usize, f64)>,
    rng: &mut R,
) -> (Demonstration, Vec<ContactEvent>) {
    // Movement durations: nominal ranges of self-paced reach-to-grasp
    // movements, divided by the user's speed and jittered per movement.
    let dur = |rng: &mut R, lo: f64, hi: f64| {
        rng.random_range(lo..hi) / user.speed * gauss(rng, 0.0, user.speed_jitter).exp()
    };
    let (config, profile) = (env.config, env.profile);
    let geometric = config.contact_model == ContactModel::Geometry;
    // The user's habitual posture offsets (artefacts; none by default).
    let offset = |p: HandPose| {
        if user.posture_offset_deg.iter().all(|a| *a == 0.0) {
            return p;
        }
        let mut q = p;
        for (a, o) in q.angles.iter_mut().zip(user.posture_offset_deg) {
            *a += o;
        }
        clamp_pose(q)
    };
    let rest = offset(posture("REST").map(|p| p.pose).unwrap_or_default());
    let open = offset(posture("OPEN").map(|p| p.pose).unwrap_or_default());
    let styled = |rng: &mut R, base: &HandPose, sd: f64| {
        let mut p = *base;
        for a in p.angles.iter_mut() {
            *a += gauss(rng, 0.0, sd);
        }
        clamp_pose(p)
    };
    let mut phases: Vec<Phase> = Vec::new();
    let mut contacts: Vec<Contact> = Vec::new();
    let mut t = 0.0;
    let mut current = styled(rng, &rest, 2.0);
    let push = |phases: &mut Vec<Phase>, t: &mut f64, label, d: f64, from: HandPose, to: HandPose, wiggle| {
        phases.push(Phase { label, t0: *t, t1: *t + d, from, to, wiggle });
        *t += d;
    };
    // Rest before the first reach: 0.4-1.0 s.
    let d = rng.random_range(0.4..1.0);
    push(&mut phases, &mut t, SIL, d, current, current, Wiggle::none());
    for (gi, &g) in grasps.iter().enumerate() {
        let Some(target_def) = posture(g) else {
            continue;
        };
        let mut target = offset(target_def.pose);
        if !geometric {
            // The object's size, as a coherent change of every finger flexion;
            // geometric contacts have real objects of drawn sizes instead.
            let size = gauss(rng, 0.0, target_def.size_spread_deg);
            for &dof in Dof::FINGER_FLEXIONS {
                target.set(dof, target.get(dof) + size);
            }
        }
        let target = styled(rng, &target, user.style_noise_deg);
        // Preshape: the hand opens 30-60 % of the way from the grasp towards
        // the open hand before closing on the object.
        let mut preshape = clamp_pose(target.lerp(&open, rng.random_range(0.3..0.6)));
        // What the hand holds: the target posture (tables), or the posture in
        // which the closing hand met the object (geometry).
        let mut held = target;
        let mut geometric_pads: Option<(Vec<(usize, f64)>, String)> = None;
        if geometric {
            if let Some(object) = object_for_grasp(g, env.hand, &target, rng) {
                let safety = 1.0 + SAFETY_PER_GRIP * user.grip;
                let exec = execute_grasp(g, env.hand, &preshape, &target, &open, object, safety);
                held = clamp_pose(exec.closure.pose);
                preshape = clamp_pose(exec.closure.preshape);
                let mut pads: Vec<(usize, f64)> = Vec::new();
                for pf in &exec.squeeze.pads {
                    let Some(ch) = profile.channel_of_pad(&pf.pad) else {
                        continue;
                    };
                    let v = env.sensing.fraction(pf.force_n, pf.radius_mm);
                    if v > 0.0 {
                        pads.push((ch, v));
                    }
                }
                geometric_pads = Some((pads, exec.object.describe()));
            }
        }
        let d = dur(rng, 0.5, 1.0);
        let w = Wiggle::new(rng, user.fidget_deg, (0.5, 2.0));
        push(&mut phases, &mut t, GARBAGE, d, current, preshape, w);
        let d = dur(rng, 0.25, 0.45);
        push(&mut phases, &mut t, GARBAGE, d, preshape, held, Wiggle::none());
        // Hold 1.0-2.2 s with small manipulation (1.5 deg at 0.3-1.2 Hz).
        let onset = t;
        let hold = rng.random_range(1.0..2.2);
        let w = Wiggle::new(rng, 1.5, (0.3, 1.2));
        push(&mut phases, &mut t, g, hold, held, held, w);
        // Release: opening 50-90 % towards the open hand in 0.3-0.55 s; the
        // pads lose contact over the first 50-100 ms of it.
        let released = clamp_pose(held.lerp(&open, rng.random_range(0.5..0.9)));
        let loss_start = t;
        let d = dur(rng, 0.3, 0.55);
        let loss_duration = rng.random_range(0.05..0.1_f64).min(0.8 * d);
        push(&mut phases, &mut t, RLS, d, held, released, Wiggle::none());
        let (pads, object) = match geometric_pads {
            Some((pads, object)) => (pads, Some(object)),
            None => (draw_contact_pads(g, profile, user, rng), None),
        };
        contacts.push(Contact {
            grasp: g,
            pads,
            object,
            onset,
            loss_start,
            loss_duration,
            modulation: (rng.random_range(0.3..1.2), rng.random_range(0.0..std::f64::consts::TAU)),
        });
        current = released;
        let last = gi + 1 == grasps.len();
        // Moving on: half the time the hand stays still (SIL), half the time it
        // moves and fidgets on its way (GARBAGE), drifting back towards rest.
        if rng.random_bool(0.5) || last {
            let next = clamp_pose(current.lerp(&rest, rng.random_range(0.3..0.8)));
            let d = dur(rng, 0.4, 0.9);
            let w = Wiggle::new(rng, user.fidget_deg, (0.5, 2.0));
            push(&mut phases, &mut t, GARBAGE, d, current, next, w);
            current = next;
        }
        if last || rng.random_bool(0.5) {
            let d = rng.random_range(0.3..0.8);
            push(&mut phases, &mut t, SIL, d, current, current, Wiggle::none());
        }
    }
    let end = t;

    // Timestamps at the nominal period with occasional skipped frames,
    // counted in whole periods so that they carry no accumulated rounding
    // (and stay short in the session's JSON files), rounded to a microsecond
    // as a recording clock would give them.
    let mut times = Vec::new();
    let mut tick: u64 = 0;
    loop {
        let now = (tick as f64 * config.frame_period * 1e6).round() / 1e6;
        if now >= end {
            break;
        }
        times.push(now);
        tick += if rng.random_bool(config.skip_probability.clamp(0.0, 1.0)) { 2 } else { 1 };
    }
    // Demo-wide tremor and wrist motion.
    let tremor: Vec<(f64, f64)> =
        (0..16).map(|_| (rng.random_range(8.0..12.0), rng.random_range(0.0..std::f64::consts::TAU))).collect();
    let wrist: Vec<(f64, f64, f64)> = (0..2)
        .map(|_| (gauss(rng, 0.0, 8.0), rng.random_range(0.1..0.4), rng.random_range(0.0..std::f64::consts::TAU)))
        .collect();
    let mut baseline: Vec<f64> = profile
        .channels
        .iter()
        .map(|_| {
            TACTILE_BASELINE_COUNTS.0
                + gauss(rng, 0.0, TACTILE_BASELINE_COUNTS.1).abs().min(3.0 * TACTILE_BASELINE_COUNTS.1)
        })
        .collect();
    if let Some(b) = &user.pad_baseline_counts {
        for &c in &profile.pad_channels() {
            if let Some(v) = b.get(c) {
                baseline[c] = *v;
            }
        }
    }
    let mut fault_on = vec![false; profile.channel_count()];
    let mut fault_value = vec![0.0; profile.channel_count()];

    let n = profile.channel_count();
    let mut data = Vec::with_capacity(times.len() * n);
    let mut labels: Vec<&'static str> = Vec::with_capacity(times.len());
    let mut onsets: Vec<Option<usize>> = vec![None; contacts.len()];
    let mut phase_i = 0;
    for (f, &tt) in times.iter().enumerate() {
        while phase_i + 1 < phases.len() && tt >= phases[phase_i].t1 {
            phase_i += 1;
        }
        let ph = &phases[phase_i];
        let tau = if ph.t1 > ph.t0 { (tt - ph.t0) / (ph.t1 - ph.t0) } else { 1.0 };
        let mut pose = ph.from.lerp(&ph.to, min_jerk(tau));
        for (i, a) in pose.angles.iter_mut().enumerate() {
            let (fr, phs) = tremor[i];
            *a += ph.wiggle.at(i, tt - ph.t0, tau) + TREMOR_DEG * (std::f64::consts::TAU * fr * tt + phs).sin();
        }
        labels.push(ph.label);
        let wr = [
            wrist[0].0 * (std::f64::consts::TAU * wrist[0].1 * tt + wrist[0].2).sin(),
            wrist[1].0 * (std::f64::consts::TAU * wrist[1].1 * tt + wrist[1].2).sin(),
        ];
        let mut pressure = vec![0.0; n];
        for (ci, c) in contacts.iter().enumerate() {
            let level = if tt < c.onset {
                0.0
            } else if tt < c.loss_start {
                let rise = (CONTACT_ONSET_FRACTION + (1.0 - CONTACT_ONSET_FRACTION) * (tt - c.onset) / CONTACT_RISE_S)
                    .min(1.0);
                rise * (1.0 + 0.12 * (std::f64::consts::TAU * c.modulation.0 * (tt - c.onset) + c.modulation.1).sin())
            } else if tt < c.loss_start + c.loss_duration {
                1.0 - (tt - c.loss_start) / c.loss_duration
            } else {
                0.0
            };
            if level > 0.0 && !c.pads.is_empty() && onsets[ci].is_none() {
                onsets[ci] = Some(f);
            }
            for &(pc, p) in &c.pads {
                pressure[pc] = (pressure[pc] + level * p).min(1.0);
            }
        }
        // Cable faults of degraded pads replace the reading with erroneous values.
        for &(pc, lvl) in &degraded {
            if fault_on[pc] {
                if rng.random_bool(FAULT_OFF_PER_FRAME) {
                    fault_on[pc] = false;
                }
            } else if rng.random_bool((FAULT_ON_PER_FRAME * lvl).clamp(0.0, 1.0)) {
                fault_on[pc] = true;
                fault_value[pc] = rng.random_range(0.1..0.9) * lvl;
            }
            if fault_on[pc] {
                pressure[pc] = fault_value[pc] * rng.random_range(0.7..1.0);
            }
        }
        data.extend(glove_and_pad_frame(profile, user, &pose, &wr, &pressure, &baseline, rng));
    }
    let truth = segments_of(&labels);
    let id = format!("u{}_d{k:03}", user.id.trim_start_matches("User"));
    let demo = Demonstration {
        id,
        user: user.id.clone(),
        timestamps: times,
        raw: RawFrames { channels: n, data },
        profile: profile.name.clone(),
        transcription: transcription_of(grasps),
        reference: None,
        truth: Some(truth),
        hypothesis: None,
    };
    let events = contacts
        .iter()
        .zip(onsets)
        .map(|(c, onset_frame)| ContactEvent {
            grasp: c.grasp.to_string(),
            onset_frame,
            pads: c
                .pads
                .iter()
                .filter(|&&(_, p)| p >= PAD_SENSITIVITY_FRACTION)
                .map(|&(pc, _)| profile.channels[pc].name.clone())
                .collect(),
            object: c.object.clone(),
        })
        .collect();
    (demo, events)
}

/// Which pads touch in one execution of `grasp`, with their full readings.
fn draw_contact_pads<R: Rng>(grasp: &str, profile: &DeviceProfile, user: &UserModel, rng: &mut R) -> Vec<(usize, f64)> {
    let Some(pattern) = contact_pattern(grasp) else {
        return Vec::new();
    };
    let inner_instead = rng.random_bool(pattern.thumb_inner_instead_of_tip.clamp(0.0, 1.0));
    let mut out = Vec::new();
    for pc in &pattern.pads {
        let pad = if inner_instead && pc.pad == "thumb_tip" { "thumb_inner" } else { pc.pad };
        let p = (pc.probability * (1.0 - user.contact_miss)).clamp(0.0, 1.0);
        if !rng.random_bool(p) {
            continue;
        }
        let Some(ch) = profile.channel_of_pad(pad) else {
            continue;
        };
        // Pressure varies with object weight and grip: ±25 % (log-normal).
        let pressure = (pc.pressure * user.grip * gauss(rng, 0.0, 0.25).exp()).clamp(0.03, 1.0);
        if let Some(e) = out.iter_mut().find(|(c, _): &&mut (usize, f64)| *c == ch) {
            e.1 = f64::max(e.1, pressure);
        } else {
            out.push((ch, pressure));
        }
    }
    out
}

/// Runs of equal labels as segments.
fn segments_of(labels: &[&str]) -> Vec<Segment> {
    let mut out: Vec<Segment> = Vec::new();
    for (f, l) in labels.iter().enumerate() {
        match out.last_mut() {
            Some(s) if s.label == *l => s.end = f,
            _ => out.push(Segment::new(*l, f, f)),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn label_sets_are_balanced_without_repeats() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let set = plan_label_set(&mut rng, 28, 3);
        assert_eq!(set.len(), 28);
        for g in GRASPS {
            assert_eq!(set.iter().flatten().filter(|x| **x == g).count(), 6, "{g}");
        }
        for (i, d) in set.iter().enumerate() {
            assert!(d[0] != d[1] && d[1] != d[2] && d[0] != d[2], "{d:?}");
            assert!(!set.iter().skip(i + 1).any(|e| e == d));
        }
    }

    #[test]
    fn min_jerk_is_smooth_at_both_ends() {
        assert_eq!(min_jerk(0.0), 0.0);
        assert_eq!(min_jerk(1.0), 1.0);
        assert!((min_jerk(0.5) - 0.5).abs() < 1e-12);
        assert!(min_jerk(0.01) < 1e-4);
    }
}
