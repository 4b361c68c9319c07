//! The launcher of zeronav and its tools: it runs, supervises, replays and reports. The
//! experiments and benchmarks are the lab's (`lab/`), on [`run::run_launch_file`].
//!
//! - [`launch_file`]: what a launch file says (processes, map, scenario, clock, parameters).
//! - [`run`]: `launch run`: start, supervise, stop, report.
//! - [`preflight`]: a scenario the planners would refuse, refused before anything starts.
//! - [`rerun`]: a lockstep recording's whole run again, its digest compared.
//! - [`netns`]: a network namespace with only loopback, for whatever starts DDS or Zenoh.
//! - [`sched`]: CPUs and real-time priorities for the processes.
//! - [`stats`]: latency histograms and their summaries.
//! - [`svg`]: the picture of a run.
//! - [`json`]: every message of the contract as one JSON object, the form `topic echo --json`
//!   prints and the launcher's reports reuse.
//!
//! Design decision: the launcher plans the reference path and draws the map with the same
//! libraries the processes use, so the report's picture and the run cannot disagree about the
//! map.
#![deny(missing_docs)]

pub mod json;
pub mod launch_file;
pub mod netns;
pub mod preflight;
pub mod rerun;
pub mod run;
pub mod sched;
pub mod stats;
pub mod svg;
