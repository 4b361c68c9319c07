//! The local planner of zeronav: the paper's adaptive DWA fused with the global path, pure
//! (no IPC, no clock: time comes in as an argument).
//!
//! - [`config`]: [`LocalPlannerConfig`] with the defaults of Tables III and IV.
//! - [`obstacles`]: the static map's distance field and the scan's bucketed points.
//! - [`tracks`]: scan points the map does not explain, cut into objects and tracked from scan
//!   to scan, each with its own velocity.
//! - [`recovery`]: what a blocked robot tries, in order: wait, clear and replan, back up, spin.
//! - [`yielding`]: getting out of the way of a moving obstacle that would reach the robot
//!   where it stands, and waiting there until it has passed.
//! - [`tick`]: one tick as the process runs it: scan in, cycle, recoveries, command.
//! - [`planner_loop`]: the planner from tick to tick: which map, which plans, the newest scan.
//! - [`dwa`]: the window, the motion model (eq. 4), the evaluation (eq. 5, 6), the adaptive
//!   weights (Sec. III.A), sub-target tracking (Sec. IV) and the progress checker.
//!
//! Design decision: obstacles that are not on the map (moving ones, unknown ones) reach the
//! planner only through the laser scan, as on a real robot; the static map is a distance field
//! computed once per map, so a clearance query costs a few lookups whatever the map's size.
//!
//! ```
//! use local_planner::{LocalPlanner, LocalPlannerConfig, RobotState};
//! let grid = shared_types::grid::paper();
//! let mut planner = LocalPlanner::new(LocalPlannerConfig::default())?;
//! planner.set_map(&grid);
//! planner.set_path(&[(3.0, 3.0), (9.0, 6.0), (12.0, 10.0)]);
//! let d = planner.step(RobotState { x: 3.0, y: 3.0, ..RobotState::default() }, 0.0);
//! assert!(d.twist.v_x >= 0.0);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]

pub mod bench;
pub mod config;
pub mod dwa;
pub mod obstacles;
pub mod planner_loop;
pub mod recovery;
pub mod tick;
pub mod tracks;
pub mod yielding;

pub use config::{LocalPlannerConfig, ParameterError, RobotLimits, Variant};
pub use dwa::body::Body;
pub use dwa::{Decision, LocalPlanner, RobotState, RolloutView, Rollouts};
pub use planner_loop::PlannerLoop;
pub use recovery::{Recoveries, RecoveryConfig, RecoveryState, RecoveryUpdate};
pub use tick::{tick, Behaviours, TickInput, TickOutcome, TickScan, TickTimes};
pub use yielding::{YieldConfig, YieldStart, YieldUpdate, Yielding};
