//! The local planner from tick to tick, as its process runs it: the planner and its
//! recoveries, and what they remember of the inputs (which map, the plans of which goal, the
//! newest scan's stamp). The process and `viewer check` (a recording's inputs replayed) drive
//! this one type, so a replay decides as the process did.

use crate::tick::{tick, TickInput, TickOutcome, TickScan};
use crate::{LocalPlanner, LocalPlannerConfig, ParameterError, Recoveries, RobotState};
use shared_types::config::ConfigError;
use shared_types::geometry::ScanGeometry;
use shared_types::grid::OccupancyGrid;
use shared_types::messages::{GridHeader, Odometry, PlanHeader, PlanStatus, Pose2D, ScanHeader};

/// The local planner between ticks.
#[derive(Debug)]
pub struct PlannerLoop {
    /// The DWA planner.
    pub planner: LocalPlanner,
    /// What it tries when blocked.
    pub recoveries: Recoveries,
    stale_ns: u64,
    map_id: Option<u64>,
    plan_goal_seq: Option<u64>,
    plan_seq: u64,
    plans_received: u64,
    scan_stamp_ns: Option<u64>,
    last_sim_s: f64,
}

impl PlannerLoop {
    /// A loop with `config`, before any input.
    pub fn new(config: LocalPlannerConfig) -> Result<Self, ConfigError> {
        let stale_ns = (config.stale_timeout * 1e9) as u64;
        let recoveries = Recoveries::new(config.recovery.clone());
        Ok(Self {
            planner: LocalPlanner::new(config)?,
            recoveries,
            stale_ns,
            map_id: None,
            plan_goal_seq: None,
            plan_seq: 0,
            plans_received: 0,
            scan_stamp_ns: None,
            last_sim_s: 0.0,
        })
    }

    /// Takes a map in; only a map with a new `map_id` is loaded (its distance field is
    /// computed). Returns whether it was.
    pub fn take_map(&mut self, header: &GridHeader, cells: &[i8]) -> bool {
        if self.map_id == Some(header.map_id) {
            return false;
        }
        self.planner
            .set_map(&OccupancyGrid::from_wire(header, cells));
        self.map_id = Some(header.map_id);
        true
    }

    /// Takes a plan in: its path is followed (none: standing still); a plan for another goal
    /// ends what the recoveries were doing.
    pub fn take_plan(&mut self, header: &PlanHeader, poses: &[Pose2D]) {
        if header.status == PlanStatus::Valid as u32 {
            let points: Vec<(f64, f64)> = poses.iter().map(|q| (q.x, q.y)).collect();
            self.planner.set_path(&points);
        } else {
            self.planner.set_path(&[]);
        }
        if self.plan_goal_seq != Some(header.goal_seq) {
            self.recoveries.reset();
        }
        self.plan_goal_seq = Some(header.goal_seq);
        self.plan_seq = header.seq;
        self.plans_received += 1;
    }

    /// Takes in a scan that came without odometry (no tick): kept, at the last tick's time,
    /// for when the odometry comes.
    pub fn take_scan_between_ticks(&mut self, header: &ScanHeader, ranges: &[f32]) {
        self.planner
            .set_scan(&ScanGeometry::from_header(header), ranges, self.last_sim_s);
        self.scan_stamp_ns = Some(header.stamp_ns);
    }

    /// One tick for `odom`, received at `received_ns` (monotonic), with the scan that came
    /// since the last tick, if one did. The command is zero (state `stale`) when the odometry
    /// was older than the staleness timeout when it came, or the newest scan is that much
    /// older than it.
    pub fn tick(
        &mut self,
        odom: &Odometry,
        received_ns: u64,
        scan: Option<(&ScanHeader, &[f32])>,
    ) -> TickOutcome {
        self.last_sim_s = odom.sim_time_ns as f64 * 1e-9;
        if let Some((h, _)) = scan {
            self.scan_stamp_ns = Some(h.stamp_ns);
        }
        let stale = received_ns.saturating_sub(odom.stamp_ns) > self.stale_ns
            || self
                .scan_stamp_ns
                .is_none_or(|s| odom.stamp_ns.saturating_sub(s) > self.stale_ns);
        let geometry = scan.map(|(h, _)| ScanGeometry::from_header(h));
        let robot = RobotState {
            x: odom.pose.x,
            y: odom.pose.y,
            yaw: odom.pose.yaw,
            v: odom.twist.v_x,
            vy: odom.twist.v_y,
            w: odom.twist.w,
        };
        // the scan of a tick is taken with its odometry: the base's clock, which the obstacle
        // velocity estimate needs (the wall clock runs faster when time-scaled)
        let input = TickInput {
            robot,
            now: self.last_sim_s,
            scan: scan
                .zip(geometry.as_ref())
                .map(|((_, ranges), g)| TickScan {
                    geometry: g,
                    ranges,
                }),
            stale,
            plans: self.plans_received,
        };
        tick(&mut self.planner, &mut self.recoveries, input, None)
    }

    /// Changes one numeric parameter for the next ticks, checked as a launch file's value is
    /// ([`LocalPlannerConfig::with_live_parameter`]); nothing changes on error.
    pub fn set_parameter(&mut self, name: &str, value: f64) -> Result<(), ParameterError> {
        let changed = self.planner.config().with_live_parameter(name, value)?;
        self.stale_ns = (changed.stale_timeout * 1e9) as u64;
        self.planner.reconfigure(changed)?;
        Ok(())
    }

    /// The goal `seq` of the last plan taken in.
    pub fn plan_goal_seq(&self) -> Option<u64> {
        self.plan_goal_seq
    }

    /// The `seq` of the last plan taken in (0 before the first).
    pub fn plan_seq(&self) -> u64 {
        self.plan_seq
    }

    /// The stamp of the newest scan taken in [ns, monotonic].
    pub fn scan_stamp_ns(&self) -> Option<u64> {
        self.scan_stamp_ns
    }

    /// The base's time of the last tick [s].
    pub fn last_sim_s(&self) -> f64 {
        self.last_sim_s
    }
}
