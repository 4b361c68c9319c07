//! One tick of the local planner as its process runs it, between a received odometry and the
//! command sent for it: the tick's scan taken in, one DWA cycle, the recoveries consulted, the
//! command chosen. The process and the tick benchmark run this same function.

use crate::dwa::{Decision, LocalPlanner, RobotState};
use crate::recovery::{Recoveries, RecoveryUpdate};
use crate::yielding::{YieldUpdate, Yielding};
use shared_types::geometry::ScanGeometry;
use shared_types::messages::{PlannerState, Twist2D};
use std::time::Instant;

/// A scan that came with the tick's odometry.
#[derive(Debug, Clone, Copy)]
pub struct TickScan<'a> {
    /// Where and how it was taken.
    pub geometry: &'a ScanGeometry,
    /// The ranges \[m\].
    pub ranges: &'a [f32],
}

/// What a tick starts from.
#[derive(Debug, Clone, Copy)]
pub struct TickInput<'a> {
    /// The robot as the odometry has it.
    pub robot: RobotState,
    /// The base's time of the odometry \[s\].
    pub now: f64,
    /// The scan of the tick, when one came.
    pub scan: Option<TickScan<'a>>,
    /// Odometry or scan too old to act on: the command is zero.
    pub stale: bool,
    /// Plans received so far (a new one ends a recovery's wait for a replan).
    pub plans: u64,
}

/// What one tick decided.
#[derive(Debug, Clone)]
pub struct TickOutcome {
    /// The DWA cycle's decision.
    pub decision: Decision,
    /// What the recoveries did.
    pub recovery: RecoveryUpdate,
    /// What yielding did.
    pub yielding: YieldUpdate,
    /// The command to send.
    pub twist: Twist2D,
    /// The state it is sent with.
    pub state: PlannerState,
}

/// Where a tick's time went, for the benchmark \[s\].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TickTimes {
    /// Taking the scan in ([`LocalPlanner::set_scan`]).
    pub scan_ingest: f64,
    /// The DWA cycle ([`LocalPlanner::step`]).
    pub cycle: f64,
    /// The whole tick.
    pub tick: f64,
}

/// The behaviours a tick consults after its DWA cycle, in order: yielding to a moving obstacle
/// comes before the recoveries of a blocked robot.
#[derive(Debug, Clone, Default)]
pub struct Behaviours {
    /// Getting out of a moving obstacle's way.
    pub yielding: Yielding,
    /// What a blocked robot tries.
    pub recoveries: Recoveries,
}

impl Behaviours {
    /// Both with the parameters of `config`.
    pub fn new(config: &crate::LocalPlannerConfig) -> Self {
        Behaviours {
            yielding: Yielding::new(config.yielding.clone()),
            recoveries: Recoveries::new(config.recovery.clone()),
        }
    }
}

/// Runs one tick: takes the scan in when one came, runs the cycle, consults the behaviours,
/// and chooses the command: zero when the inputs are stale, yielding's while the robot yields,
/// the recovery's while one runs, else the cycle's. With `times`, records where the time
/// went.
pub fn tick(
    planner: &mut LocalPlanner,
    behaviours: &mut Behaviours,
    input: TickInput,
    times: Option<&mut TickTimes>,
) -> TickOutcome {
    let TickInput {
        robot,
        now,
        scan,
        stale,
        plans,
    } = input;
    let started = times.as_ref().map(|_| Instant::now());
    if let Some(s) = scan {
        planner.set_scan(s.geometry, s.ranges, now);
    }
    let scanned = started.map(|_| Instant::now());
    let decision = planner.step(robot, now);
    let stepped = started.map(|_| Instant::now());
    let yielding = behaviours.yielding.update(planner, &decision, robot, now);
    // while the robot yields it is not blocked: the recoveries wait
    let recovery = if yielding.twist.is_some() {
        RecoveryUpdate::default()
    } else {
        behaviours
            .recoveries
            .update(planner, &decision, robot, now, plans)
    };
    let (twist, state) = if stale {
        (Twist2D::ZERO, PlannerState::Stale)
    } else if let Some(twist) = yielding.twist {
        (twist, PlannerState::Yielding)
    } else if let Some(twist) = recovery.twist {
        (twist, PlannerState::Blocked)
    } else {
        (decision.twist, decision.state)
    };
    if let (Some(t), Some(started), Some(scanned), Some(stepped)) =
        (times, started, scanned, stepped)
    {
        *t = TickTimes {
            scan_ingest: (scanned - started).as_secs_f64(),
            cycle: (stepped - scanned).as_secs_f64(),
            tick: started.elapsed().as_secs_f64(),
        };
    }
    TickOutcome {
        decision,
        recovery,
        yielding,
        twist,
        state,
    }
}
