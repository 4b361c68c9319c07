//! zeronav's lab: experiments and benchmarks on the launcher's runner
//! ([`launch::run::run_launch_file`]) and on the planners' libraries. Each experiment builds
//! its launch files in memory and runs them through the real processes.
//!
//! - [`experiment`]: `lab experiment paper` (Tables I, II, V, Fig. 8, Fig. 10) and
//!   `robustness` (boxes parked on the path, random pairs on ROS maps).
//! - [`sweep`] and [`sweep_stack`]: `lab experiment sweep`, the paper's claims over many maps,
//!   with intervals; [`boxplot`]: its box plots.
//! - [`trials`]: many lockstep runs of one launch file (random pairs, parked boxes), in parallel.
//! - [`clutter`]: `lab experiment clutter`, BARN-style cluttered fields and BARN's metric.
//! - [`encounters`]: `lab experiment encounters`, people who never yield met in aisles.
//! - [`bench`]: `lab bench latency`, the control loop's round trip side by side with other
//!   transports and middlewares; [`host`]: what the machine itself does to a thread.
//! - [`planner`]: `lab plan`, `scen` and `compare`, the global planner on map files.
#![deny(missing_docs)]

pub mod bench;
pub mod boxplot;
pub mod clutter;
pub mod encounters;
pub mod experiment;
pub mod host;
pub mod planner;
pub mod sweep;
pub mod sweep_stack;
pub mod trials;
