//! The viewer: a zeronav run watched live in Foxglove, recorded as MCAP, and replayed.
//!
//! - [`convert`]: zeronav messages as Foxglove's well-known schemas (pure).
//! - [`recording`]: zeronav's own messages in a recording, byte for byte (pure).
//! - [`live`]: goals sent by Foxglove clients.
//! - [`node`]: the sampling loop that feeds both to the Foxglove SDK's sinks.
//! - [`replay`]: a recording's zeronav messages read back and republished into a namespace.
//! - [`check`]: the local planner rerun on a recording's inputs, its commands compared.
//!
//! Design decision: this crate alone links the Foxglove SDK (and its tokio runtime); the
//! stack's processes know nothing of it, and the launcher starts it as a program.
#![deny(missing_docs)]

pub mod check;
pub mod convert;
pub mod live;
pub mod node;
pub mod recording;
pub mod replay;
