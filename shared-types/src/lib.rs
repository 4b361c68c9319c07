//! The message contract of zeronav and the one IPC layer every process uses.
//!
//! - [`messages`]: the `#[repr(C)]` payloads (grid, goal, odometry, scan, plan, cmd_vel,
//!   status), each with an explicit iceoryx2 type name, so a base in C, C++ or Python can
//!   declare the same layout and connect.
//! - [`contract`]: the contract's version, and what a process built for another one is told.
//! - [`digest`]: a digest of what a run computed, the same on every machine.
//! - [`topics`]: which payload travels on which topic, with its quality of service, declared
//!   once; service names are `zeronav/<namespace>/<topic>`.
//! - [`validate`]: the checks every received message passes before anyone reads it.
//! - [`ipc`]: typed publishers and subscribers over iceoryx2, paired with event notification
//!   so a process sleeps until data arrives.
//! - [`clock`]: the system-wide monotonic clock the stamps come from.
//! - [`geometry`]: angle arithmetic and where a scan's beams go.
//! - [`frames`]: the map frame from the odometry frame, by the newest map -> odom transform.
//! - [`grid`]: the occupancy grid every process uses, and the built-in map `paper`.
//! - [`config`]: the checks and the loading every component's configuration shares.
//! - [`cli`]: what every binary does alike (logging, exit codes, reporting refusals).
//! - [`random`]: seeded random numbers, the same on every machine.
//! - [`stats`]: quantiles of measured samples.
//! - [`ticks`]: recorded ticks of a run (odometry and scans), replayed by the benchmarks.
//! - [`ping`]: the round trip the benchmark's other-middleware cases (DDS, Zenoh) measure.
//!
//! Design decision: nothing else in the tree calls iceoryx2. The process libraries are pure
//! (no IPC), their binaries wire them to this crate, and a change of transport stays here.
//!
//! ```no_run
//! use shared_types::ipc::Node;
//! use shared_types::messages::Goal;
//! use shared_types::topics::GoalTopic;
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let node = Node::new("my-run", "goal-sender")?;
//! let goals = node.publisher::<GoalTopic>()?;
//! let mut goal = Goal::default();
//! goal.pose.x = 28.0;
//! goal.pose.y = 20.0;
//! goals.send(goal)?;
//! # Ok(())
//! # }
//! ```
#![deny(missing_docs)]

pub mod cli;
pub mod clock;
pub mod config;
pub mod contract;
pub mod digest;
pub mod distance;
pub mod footprint;
pub mod frames;
pub mod geometry;
pub mod grid;
pub mod ipc;
pub mod messages;
pub mod ping;
pub mod random;
pub mod stats;
pub mod ticks;
pub mod topics;
pub mod validate;

pub use contract::CONTRACT_VERSION;
pub use ipc::{IpcError, Node};
pub use messages::*;
pub use validate::{InvalidMessage, TwistLimits, Validate};
