//! The launcher of zeronav and its tools.
//!
//! - [`json`]: every message of the contract as one JSON object, the form `topic echo --json`
//!   prints and the launcher's reports reuse.
#![deny(missing_docs)]

pub mod bench;
pub mod experiment;
pub mod host;
pub mod json;
pub mod launch_file;
pub mod run;
pub mod sched;
pub mod stats;
pub mod svg;
