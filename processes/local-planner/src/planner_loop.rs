//! The local planner from tick to tick, as its process runs it: the planner and its
//! recoveries, and what they remember of the inputs (which map, the plans of which goal, the
//! newest scan's stamp). The process and `viewer check` (a recording's inputs replayed) drive
//! this one type, so a replay decides as the process did.

use crate::tick::{tick, Behaviours, TickInput, TickOutcome, TickScan};
use crate::{
    Decision, LocalPlanner, LocalPlannerConfig, ParameterError, RecoveryUpdate, RobotState,
};
use shared_types::config::ConfigError;
use shared_types::frames::{Correction, MapFrame};
use shared_types::geometry::{angle_diff, ScanGeometry};
use shared_types::grid::OccupancyGrid;
use shared_types::messages::{
    GridHeader, Odometry, PlanHeader, PlanStatus, PlannerState, Pose2D, PoseEstimate, ScanHeader,
    Twist2D,
};

/// The local planner between ticks.
#[derive(Debug)]
pub struct PlannerLoop {
    /// The DWA planner.
    pub planner: LocalPlanner,
    /// What it does when blocked, or in a moving obstacle's way.
    pub behaviours: Behaviours,
    stale_ns: u64,
    /// Whether the odometry's age when it came counts (not under the lockstep clock, where the
    /// base waits for the answer and the age is the machine's load, not the robot's).
    judge_delivery: bool,
    map_id: Option<u64>,
    plan_goal_seq: Option<u64>,
    plan_seq: u64,
    plans_received: u64,
    /// The plan being followed: (seq, goal_seq, stamp_ns) of its message.
    plan_message: Option<(u64, u64, u64)>,
    scan_stamp_ns: Option<u64>,
    last_sim_s: f64,
    /// Odometry poses on the map, by the newest localization.
    map_frame: MapFrame,
    /// While the localization is lost: the odometry's heading last tick and how far the
    /// relocalization turn has turned \[rad\].
    relocalizing: Option<(f64, f64)>,
    /// The last command sent.
    last_command: Option<Twist2D>,
}

impl PlannerLoop {
    /// A loop with `config`, before any input.
    pub fn new(config: LocalPlannerConfig) -> Result<Self, ConfigError> {
        let stale_ns = (config.stale_timeout * 1e9) as u64;
        let behaviours = Behaviours::new(&config);
        Ok(Self {
            planner: LocalPlanner::new(config)?,
            behaviours,
            stale_ns,
            judge_delivery: true,
            map_id: None,
            plan_goal_seq: None,
            plan_seq: 0,
            plans_received: 0,
            plan_message: None,
            scan_stamp_ns: None,
            last_sim_s: 0.0,
            map_frame: MapFrame::new(),
            relocalizing: None,
            last_command: None,
        })
    }

    /// Under the lockstep clock: the odometry's age when it came is not judged (the command
    /// then depends on the run's inputs alone).
    pub fn lockstep(&mut self) {
        self.judge_delivery = false;
    }

    /// Takes the newest localization in; `odom` is the newest odometry pose, at which the
    /// correction is measured. Every later odometry and scan pose is put on the map with it.
    pub fn take_localization(&mut self, estimate: &PoseEstimate, odom: Pose2D) -> Correction {
        self.map_frame.take(estimate, odom)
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
    /// ends what the recoveries were doing. The plan being followed, delivered again (a
    /// history topic hands its latest message to each subscriber that joins, and a tunnel
    /// joins late), changes nothing: following it anew would send the robot back to its
    /// first sub-target. Returns whether the plan was new.
    pub fn take_plan(&mut self, header: &PlanHeader, poses: &[Pose2D]) -> bool {
        let message = (header.seq, header.goal_seq, header.stamp_ns);
        if self.plan_message == Some(message) {
            return false;
        }
        self.plan_message = Some(message);
        if header.status == PlanStatus::Valid as u32 {
            let points: Vec<(f64, f64)> = poses.iter().map(|q| (q.x, q.y)).collect();
            self.planner.set_path(&points);
        } else {
            self.planner.set_path(&[]);
        }
        if self.plan_goal_seq != Some(header.goal_seq) {
            self.behaviours.recoveries.reset();
        }
        self.plan_goal_seq = Some(header.goal_seq);
        self.plan_seq = header.seq;
        self.plans_received += 1;
        true
    }

    /// Takes in a scan that came without odometry (no tick): kept, at the last tick's time,
    /// for when the odometry comes.
    pub fn take_scan_between_ticks(&mut self, header: &ScanHeader, ranges: &[f32]) {
        if !self.map_frame.may_drive() {
            return;
        }
        let header = self.map_frame.scan(header);
        self.planner
            .set_scan(&ScanGeometry::from_header(&header), ranges, self.last_sim_s);
        self.scan_stamp_ns = Some(header.stamp_ns);
    }

    /// One tick for `odom`, received at `received_ns` (monotonic), with the scan that came
    /// since the last tick, if one did; both are put on the map by the newest localization.
    /// The command is zero (state `stale`) when the odometry was older than the staleness
    /// timeout when it came, or the newest scan is that much older than it; a turn in place
    /// (state `lost`) while the localization is lost.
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
        let stale = (self.judge_delivery
            && received_ns.saturating_sub(odom.stamp_ns) > self.stale_ns)
            || self
                .scan_stamp_ns
                .is_none_or(|s| odom.stamp_ns.saturating_sub(s) > self.stale_ns);
        if !stale && !self.map_frame.may_drive() {
            return self.relocalize(odom.pose.yaw);
        }
        self.relocalizing = None;
        let odom = &self.map_frame.odometry(odom);
        let scan_on_map = scan.map(|(h, r)| (self.map_frame.scan(h), r));
        let scan = scan_on_map.as_ref().map(|(h, r)| (h, *r));
        let geometry = scan.map(|(h, _)| ScanGeometry::from_header(h));
        let (v, w) = self.current_velocity(odom.twist);
        let robot = RobotState {
            x: odom.pose.x,
            y: odom.pose.y,
            yaw: odom.pose.yaw,
            v,
            vy: odom.twist.v_y,
            w,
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
        let outcome = tick(&mut self.planner, &mut self.behaviours, input, None);
        self.last_command = Some(outcome.twist);
        outcome
    }

    /// The speed and yaw rate the dynamic window is centred on: the last command's while the
    /// odometry agrees with it (`command_agreement`), else the odometry's.
    fn current_velocity(&self, measured: Twist2D) -> (f64, f64) {
        let c = self.planner.config();
        let (v, w) = (measured.v_x, measured.w);
        let Some(last) = self.last_command.filter(|_| c.command_agreement > 0.0) else {
            return (v, w);
        };
        let agrees = |measured: f64, commanded: f64, acc: f64| {
            (measured - commanded).abs()
                <= c.command_agreement * commanded.abs() + acc * c.control_period
        };
        if agrees(v, last.v_x, c.acc_v) && agrees(w, last.w, c.acc_w) {
            (last.v_x, last.w)
        } else {
            (v, w)
        }
    }

    /// A tick while the localization is lost: the robot turns in place so the localizer
    /// sees the room from every side, at most `recovery.relocalize_rad`, then stands and
    /// gives up (the scans and the plan are not used: where they lie on the map is unknown).
    fn relocalize(&mut self, odom_yaw: f64) -> TickOutcome {
        let (last_yaw, turned) = self.relocalizing.unwrap_or((odom_yaw, 0.0));
        let turned = turned + angle_diff(odom_yaw, last_yaw).abs();
        let limit = self.planner.config().recovery.relocalize_rad;
        let gave_up =
            turned >= limit && self.relocalizing.is_some_and(|(_, before)| before < limit);
        self.relocalizing = Some((odom_yaw, turned));
        let twist = if turned < limit {
            Twist2D {
                w: self.planner.config().max_w,
                ..Twist2D::ZERO
            }
        } else {
            Twist2D::ZERO
        };
        self.last_command = Some(twist);
        TickOutcome {
            decision: Decision {
                twist,
                weights: Default::default(),
                state: PlannerState::Lost,
                sub_target: 0,
                admissible: 0,
                samples: 0,
                threatened: false,
            },
            recovery: RecoveryUpdate {
                twist: Some(twist),
                started: None,
                gave_up: gave_up.then(|| {
                    format!(
                        "localization lost: a turn in place of {:.0} deg did not find the robot \
                         on the map",
                        limit.to_degrees()
                    )
                }),
            },
            yielding: Default::default(),
            twist,
            state: PlannerState::Lost,
        }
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

    /// The map frame the odometry is put on.
    pub fn map_frame(&self) -> &MapFrame {
        &self.map_frame
    }

    /// The base's time of the last tick [s].
    pub fn last_sim_s(&self) -> f64 {
        self.last_sim_s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan(seq: u64, stamp_ns: u64) -> PlanHeader {
        PlanHeader {
            seq,
            stamp_ns,
            goal_seq: 1,
            length_m: 10.0,
            raw_length_m: 10.0,
            status: PlanStatus::Valid as u32,
            count: 2,
            raw_count: 2,
            _reserved: 0,
        }
    }

    #[test]
    fn the_plan_being_followed_delivered_again_changes_nothing() {
        let mut l = PlannerLoop::new(LocalPlannerConfig::default()).unwrap();
        let poses = [Pose2D::new(0.0, 0.0, 0.0), Pose2D::new(10.0, 0.0, 0.0)];
        assert!(l.take_plan(&plan(1, 100), &poses));
        assert!(
            !l.take_plan(&plan(1, 100), &poses),
            "the same message again"
        );
        assert_eq!(l.plans_received, 1);
        // a new plan (or the same seq from a restarted planner) is followed from its start
        assert!(l.take_plan(&plan(1, 200), &poses));
        assert!(l.take_plan(&plan(2, 300), &poses));
        assert_eq!(l.plans_received, 3);
    }
}
