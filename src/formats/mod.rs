//! File formats shared with the field: HTK parameter files, label files and
//! MLFs, HTK model definitions (MMF), SLF word networks, ELAN EAF and Praat TextGrid tiers;
//! CSV recordings through a column mapping ([`csv_import`]); timed label sheets (CSV/TSV,
//! [`label_sheet`]); XDF files of LSL streams ([`xdf`]).
//!
//! HTK's semantics (the HTK Book) are the reference; the code is grasplab's
//! own. Every reader comes as `read_*_str`/`read_*_bytes` (with a name for the
//! input, used in errors) and `read_*_file`; every reader reports the file,
//! the position and the reason in a [`FormatError`], never panics, and never
//! sizes a buffer from a count in the file before checking it against the
//! input.

pub mod csv_import;
pub mod eaf;
pub mod error;
pub mod htk_label;
pub mod htk_param;
pub mod label_sheet;
pub mod mmf;
pub mod slf;
pub mod textgrid;
pub mod tiers;
pub mod xdf;

pub use csv_import::{CsvImportError, CsvMapping, Recording};
pub use error::{FormatError, Result};
pub use htk_label::{Label, Mlf, MlfEntry};
pub use htk_param::{BaseKind, HtkParams, ParmKind};
pub use mmf::{GlobalOptions, Mmf};
pub use tiers::{FrameClock, Tier};
