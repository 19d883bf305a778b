//! The thesis experiments as code: configurations in, tables out, over the
//! shared [`crate::pipeline`].

pub mod adaptation;
pub mod gloves;
pub mod report;
pub mod thesis;
