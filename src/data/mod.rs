//! The data layer: demonstrations, device profiles, calibration, features and
//! sessions on disk.
//!
//! Data flows one way: a source (the simulator, an importer) produces
//! [`Demonstration`]s of raw channels with timestamps; a per-user
//! [`Calibration`] maps raw readings to degrees and pad values to 0..1; the
//! [`features`] pipeline turns them into a [`crate::model::ObsMatrix`] for the
//! engine; a [`Session`] keeps it all in a folder.

pub mod atomic;
pub mod calibration;
pub mod contacts;
pub mod dead_sensors;
pub mod demonstration;
pub mod dof;
pub mod error;
pub mod features;
pub mod link;
pub mod motion;
pub mod profile;
pub mod repair;
pub mod session;
pub mod store;
pub mod stream_features;
pub mod taxonomies;
pub mod timing;

pub use calibration::{Calibration, ChannelCalibration};
pub use contacts::{ContactError, ContactParams};
pub use demonstration::{Demonstration, Hypothesis, RawFrames};
pub use dof::{Digit, Dof};
pub use error::{DataError, DataResult};
pub use features::{extract, FeatureBlock, FeatureConfig, FeatureSet, Features};
pub use profile::{pad_anchor_names, ChannelDef, ChannelKind, DeviceProfile, Place, SensorMask, Unit};
pub use repair::{interpolate_non_finite, RepairError, RepairedRun};
pub use session::{
    CalibrationPoses, LabelSet, ModelSetRecord, RecognitionResult, Session, Split, UserRecord, SCHEMA_VERSION,
};
pub use store::{holds_session, SessionIndex, SplitPart, Store};
pub use timing::{gaps, Gap, GapParams, GapReport};
