//! Getting data in and out of a session, for every front end: CSV recordings
//! through a mapping ([`csv`], with a labels [`manifest`]), per-user rest
//! calibration ([`calibrate`]), label tiers ([`tiers`]), HTK files
//! ([`htk_export`]), XDF recordings ([`xdf`]) and live LSL streams ([`live`], [`lsl`]). The command line and the app both call these; nothing here
//! knows about clap or egui, and messages name what is wrong, not a flag.

pub mod calibrate;
pub mod csv;
pub mod htk_export;
pub mod live;
pub mod lsl;
pub mod manifest;
pub mod tiers;
pub mod xdf;

pub use csv::{
    prepare_csv_import, prepare_csv_import_with, prepare_manifest_import, CsvImportOptions, DemoImport, ImportSettings,
    SplitJoin,
};
pub use manifest::Manifest;
pub use tiers::{export_tiers, ExportReport, TierChoice, TierFormat};

use std::path::Path;

/// A path as shown in messages.
pub(crate) fn show(p: &Path) -> String {
    p.display().to_string()
}
