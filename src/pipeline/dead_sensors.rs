//! Sensors dead for one user, left out of that user's recognition.
//!
//! A sensor can die for one user only: a pad's cable loose on the glove they
//! wore, a session recorded with a broken channel. The model set learnt from
//! users whose sensor worked; for this user it reads its rest value in every
//! frame, which the models take as evidence ("the pinkie never touched"), and
//! grasps that differ by that sensor are confused. On recordings from outside
//! grasplab's simulator (`tools/outside_glove.py`: a user whose pinkie FSR
//! reads 0), leave-one-user-out gave that user 64.6 % (bottle, which the
//! pinkie touches, taken for can, which it does not, 9 times in 9) against
//! 81.2 % with the sensor working.
//!
//! So at recognition a sensor that did not move in any of a user's recordings
//! in the session (at least two; [`crate::data::dead_sensors`]'s test of
//! "did not move") is treated as missing for that user: its feature
//! dimensions are integrated out of every Gaussian ([`ModelSet::marginal`];
//! with diagonal covariances that is leaving them out), as missing-feature
//! speech recognisers do. One recording is not enough to tell a dead sensor
//! from one that was not touched in it.

use std::collections::BTreeMap;

use crate::data::dead_sensors::{dead_sensors, DeadSensor};
use crate::data::features::channel_feature_dims;
use crate::data::{Demonstration, FeatureConfig, SensorMask, Session};
use crate::model::{ModelSet, ObsMatrix};

use super::TrainedModels;

/// A user needs this many recordings before a sensor is called dead for them.
pub const MIN_RECORDINGS: usize = 2;

/// The sensors dead for one user and what recognition keeps.
#[derive(Debug, Clone, PartialEq)]
pub struct DeadForUser {
    /// The channels (profile indices) that never moved in the user's recordings.
    pub channels: Vec<usize>,
    /// The user's recordings examined.
    pub recordings: usize,
    /// The feature dimensions kept (the others are integrated out).
    pub keep: Vec<usize>,
}

/// Per user of `demos`, the sensors the model set uses that are dead in all
/// of that user's recordings in the session (users without any are left
/// out). Nothing with a feature transform: its outputs mix every sensor.
pub fn dead_for_users(
    session: &Session,
    tm: &TrainedModels,
    demos: &[&Demonstration],
) -> BTreeMap<String, DeadForUser> {
    let mut users: Vec<&str> = demos.iter().map(|d| d.user.as_str()).collect();
    users.sort_unstable();
    users.dedup();
    users.into_iter().filter_map(|u| dead_for_user(session, tm, u).map(|d| (u.to_string(), d))).collect()
}

/// [`dead_for_users`] for one user.
pub fn dead_for_user(session: &Session, tm: &TrainedModels, user: &str) -> Option<DeadForUser> {
    if tm.spec.transform.as_ref().is_some_and(|t| t.fitted.is_some()) {
        return None;
    }
    let mask = tm.spec.mask.as_ref().unwrap_or(&session.mask);
    dead_under(session, &tm.spec.features, mask, tm.models.dim(), user)
}

/// The sensors that did not move in any of `user`'s recordings in the
/// session, and how many recordings were examined; `None` below
/// [`MIN_RECORDINGS`]. Every channel, used by a model set or not.
pub fn never_moved(session: &Session, user: &str) -> Option<(Vec<DeadSensor>, usize)> {
    let theirs: Vec<&Demonstration> = session.demonstrations.iter().filter(|o| o.user == user).collect();
    let examined = theirs.iter().filter(|o| o.raw.len() >= 2).count();
    if examined < MIN_RECORDINGS {
        return None;
    }
    let never = dead_sensors(&session.profile, &theirs).into_iter().filter(|s| s.stuck_in == s.of).collect();
    Some((never, examined))
}

/// [`dead_for_user`] for features `features` of dimension `dim` under `mask`.
fn dead_under(
    session: &Session,
    features: &FeatureConfig,
    mask: &SensorMask,
    dim: usize,
    user: &str,
) -> Option<DeadForUser> {
    let (never, examined) = never_moved(session, user)?;
    let dead: Vec<(usize, Vec<usize>)> = never
        .into_iter()
        .filter_map(|s| session.profile.channels.iter().position(|c| c.name == s.channel))
        .map(|c| (c, channel_feature_dims(features, &session.profile, mask, c)))
        .filter(|(_, dims)| !dims.is_empty())
        .collect();
    if dead.is_empty() {
        return None;
    }
    let gone: Vec<usize> = dead.iter().flat_map(|(_, dims)| dims.iter().copied()).collect();
    let keep: Vec<usize> = (0..dim).filter(|k| !gone.contains(k)).collect();
    if keep.is_empty() {
        return None;
    }
    Some(DeadForUser { channels: dead.into_iter().map(|(c, _)| c).collect(), recordings: examined, keep })
}

/// Per user of `demos` with dead sensors, the feature dimensions kept and
/// the model set over them ([`ModelSet::marginal`]).
pub fn marginal_models(
    session: &Session,
    tm: &TrainedModels,
    demos: &[&Demonstration],
) -> BTreeMap<String, (Vec<usize>, ModelSet)> {
    dead_for_users(session, tm, demos)
        .into_iter()
        .map(|(u, d)| {
            let m = tm.models.marginal(&d.keep);
            (u, (d.keep, m))
        })
        .collect()
}

/// The models and observations to decode `user`'s recording with: the
/// marginal set and the kept dimensions where [`marginal_models`] has the
/// user, else `models` and `obs` as they are.
pub fn for_user<'a>(
    marginal: &'a BTreeMap<String, (Vec<usize>, ModelSet)>,
    models: &'a ModelSet,
    user: &str,
    obs: ObsMatrix,
) -> (&'a ModelSet, ObsMatrix) {
    match marginal.get(user) {
        Some((keep, m)) => (m, obs.select_dims(keep)),
        None => (models, obs),
    }
}

/// One line per user with dead sensors, for the command line and the app.
pub fn notes(session: &Session, dead: &BTreeMap<String, DeadForUser>) -> Vec<String> {
    dead.iter().map(|(u, d)| note(session, u, d)).collect()
}

/// The line of [`notes`] for one user.
pub fn note(session: &Session, user: &str, d: &DeadForUser) -> String {
    let names: Vec<&str> =
        d.channels.iter().filter_map(|&c| session.profile.channels.get(c)).map(|c| c.name.as_str()).collect();
    format!(
        "user {user}: {} did not move in any of their {} recordings (dead for them?): recognised without it \
         (its features integrated out of the models); `grasplab mask` leaves it out for everyone",
        names.join(", "),
        d.recordings
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::features::feature_names;
    use crate::data::FeatureSet;
    use crate::sim::{simulate_session, CorpusConfig};

    /// A pad that reads one value in every recording of one user is dead for
    /// that user only; its feature dimension is what recognition leaves out.
    #[test]
    fn a_pad_constant_in_all_of_one_users_recordings_is_dead_for_that_user() {
        let mut s =
            simulate_session(&CorpusConfig { demos_per_user: 3, ..CorpusConfig::small(3) }, "dead").expect("simulates");
        let features = FeatureSet::AngTac.config();
        // A pad the session's own mask leaves in.
        let pad = s.profile.pad_channels().into_iter().find(|&p| !s.mask.masks_index(&s.profile, p)).expect("a pad");
        let (u1, u2) = (s.users[0].id.clone(), s.users[1].id.clone());
        for d in s.demonstrations.iter_mut().filter(|d| d.user == u2) {
            let n = d.raw.channels;
            for f in 0..d.raw.len() {
                d.raw.data[f * n + pad] = 0.0;
            }
        }
        let mask = s.mask.clone();
        let names = feature_names(&features, &s.profile, &mask);
        let dim = names.len();
        assert!(dead_under(&s, &features, &mask, dim, &u1).is_none());
        let dead = dead_under(&s, &features, &mask, dim, &u2).expect("dead for the second user");
        assert_eq!(dead.channels, [pad]);
        assert_eq!(dead.recordings, 3);
        let gone: Vec<&String> =
            names.iter().enumerate().filter(|(k, _)| !dead.keep.contains(k)).map(|(_, n)| n).collect();
        assert_eq!(gone, [&s.profile.channels[pad].name]);
        assert_eq!(dead.keep.len(), dim - 1);
        // One recording cannot tell a dead pad from one never touched.
        let first = s.demonstrations.iter().find(|d| d.user == u2).map(|d| d.id.clone()).expect("a recording");
        s.demonstrations.retain(|d| d.user != u2 || d.id == first);
        assert!(s.demonstrations.iter().filter(|d| d.user == u2).count() < MIN_RECORDINGS);
        assert!(dead_under(&s, &features, &mask, dim, &u2).is_none());
    }
}
