//! The launcher of zeronav and its tools.
//!
//! - [`launch_file`]: what a launch file says (processes, map, scenario, clock, parameters).
//! - [`run`]: `launch run`: start, supervise, stop, report.
//! - [`experiment`]: `launch experiment paper`, the paper's tables through the real processes.
//! - [`sweep`]: `launch experiment sweep`, the paper's claims over many maps, with intervals.
//! - [`bench`]: `launch bench latency`, the control loop's round trip side by side.
//! - [`netns`]: a network namespace with only loopback, for whatever starts DDS or Zenoh.
//! - [`host`]: what the machine itself does to a thread (stalls, timer lateness).
//! - [`sched`]: CPUs and real-time priorities for the processes.
//! - [`stats`]: latency histograms and their summaries.
//! - [`svg`]: the picture of a run; [`boxplot`]: box plots of the sweep's ratios.
//! - [`json`]: every message of the contract as one JSON object, the form `topic echo --json`
//!   prints and the launcher's reports reuse.
//!
//! Design decision: the launcher plans the reference path and draws the map with the same
//! libraries the processes use, so the report's picture and the run cannot disagree about the
//! map.
#![deny(missing_docs)]

pub mod bench;
pub mod boxplot;
pub mod experiment;
pub mod host;
pub mod json;
pub mod launch_file;
pub mod netns;
pub mod preflight;
pub mod run;
pub mod sched;
pub mod stats;
pub mod svg;
pub mod sweep;
pub mod sweep_stack;
pub mod trials;
