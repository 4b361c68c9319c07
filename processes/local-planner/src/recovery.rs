//! Recovery behaviours of a blocked robot, tried in a fixed order like Nav2's default
//! behaviour tree: wait (what blocks may move away), clear the global planner's obstacle layer
//! around the robot and replan, back up a short way when nothing is behind, turn in place
//! toward free space. Each is bounded; after the last, the robot gives up and says why.
//!
//! [`Recoveries::update`] runs after each DWA cycle: it passes the cycle's command through
//! while the robot drives, and overrides it while a recovery runs. A recovery starts once the
//! robot has been blocked for `patience_s`, and ends early when the DWA finds a velocity that
//! drives; if the robot is blocked again before it has come `freed_after_m` closer to the goal
//! along its paths since the recoveries began, the next one starts. While something the laser sees moves, none starts
//! and none commands: standing still or backing up does not escape what comes at the robot,
//! and the DWA, which sees where it goes, steers away from it.

use crate::dwa::{Decision, LocalPlanner, RobotState};
use serde::{Deserialize, Serialize};
use shared_types::config::{self, ConfigError};
use shared_types::messages::{PlannerState, RecoveryKind, Twist2D};

/// The recoveries' parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RecoveryConfig {
    /// Recoveries on; off, a blocked robot brakes and asks for a new plan, nothing more.
    /// Default true.
    pub enabled: bool,
    /// A recovery starts once the robot has been blocked this long without a break \[s\]: a
    /// robot in a tight place is blocked for a cycle or two now and then, and brakes through
    /// it. Default 1.
    pub patience_s: f64,
    /// Wait: how long to stand still \[s\]. Default 3.
    pub wait_s: f64,
    /// Clear and replan: the radius around the robot within which the global planner forgets
    /// the obstacles it marked \[m\]. Default 2.
    pub clear_radius_m: f64,
    /// Clear and replan: how long to stand still waiting for the new plan \[s\]. Default 2.
    pub replan_wait_s: f64,
    /// Back up: how far \[m\]. Default 0.3.
    pub backup_m: f64,
    /// Back up: how fast [m/s]. Default 0.1.
    pub backup_speed: f64,
    /// Spin: the most it turns \[rad\]. Default 2 pi.
    pub spin_rad: f64,
    /// A robot that came this much closer to the goal along its paths since the recoveries
    /// began counts as freed: a later blockage starts again with the first recovery. Summed
    /// along each path it follows (a new plan's different length is no progress) \[m\].
    /// Default 1.
    pub freed_after_m: f64,
    /// The most recoveries for one goal; blocked again after them, the robot gives up. Robot
    /// and obstacle can play the same round for ever otherwise: cleared, the way looks open,
    /// the robot drives up to the obstacle, the laser marks it again. Default 6 (Nav2's
    /// `number_of_retries`).
    pub max_recoveries: usize,
    /// Relocalization: the most the robot turns in place while its localization is lost,
    /// before it stands and gives up \[rad\]. Default 2 pi.
    pub relocalize_rad: f64,
}

impl Default for RecoveryConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            patience_s: 1.0,
            wait_s: 3.0,
            clear_radius_m: 2.0,
            replan_wait_s: 2.0,
            backup_m: 0.3,
            backup_speed: 0.1,
            spin_rad: std::f64::consts::TAU,
            freed_after_m: 1.0,
            max_recoveries: 6,
            relocalize_rad: std::f64::consts::TAU,
        }
    }
}

impl RecoveryConfig {
    /// Checks every value; the error names the field and the value.
    pub fn validate(&self) -> Result<(), ConfigError> {
        config::non_negative(&[
            ("patience_s", self.patience_s),
            ("wait_s", self.wait_s),
            ("clear_radius_m", self.clear_radius_m),
            ("replan_wait_s", self.replan_wait_s),
            ("backup_m", self.backup_m),
            ("spin_rad", self.spin_rad),
            ("relocalize_rad", self.relocalize_rad),
        ])?;
        config::positive(&[
            ("backup_speed", self.backup_speed),
            ("freed_after_m", self.freed_after_m),
        ])
    }
}

/// What a recovery asks of the rest of the stack this cycle.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RecoveryUpdate {
    /// The command to send instead of the DWA's; `None`: the DWA's stands.
    pub twist: Option<Twist2D>,
    /// A recovery began this cycle (announce it; for `ClearAndReplan`, the global planner
    /// acts on it).
    pub started: Option<RecoveryKind>,
    /// Every recovery was tried: why the robot gives up (announce it once).
    pub gave_up: Option<String>,
}

/// Where a running recovery is.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Stage {
    /// Recovery `RecoveryKind::ALL[k]` runs since `since` \[s\].
    Running {
        k: usize,
        since: f64,
        from: (f64, f64, f64),
        plans: u64,
    },
    /// The DWA drives again since `since` \[s\]; blocked for `patience_s` in total, or not
    /// freed within the progress checker's time, recovery `next` starts. `blocked_s`: how long
    /// it was blocked since it resumed \[s\].
    Resumed {
        next: usize,
        since: f64,
        blocked_s: f64,
    },
    /// All were tried.
    GaveUp,
}

/// The recoveries of one blockage, from the first time the robot was blocked until it is
/// freed.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Episode {
    /// How much closer to the goal the robot came since it was first blocked, summed along
    /// each path \[m\].
    progress: f64,
    /// The distance to go last cycle, and the plan it was measured on.
    to_go: (f64, u64),
    stage: Stage,
    /// The spin's direction (+1 counter-clockwise) and how far it turned \[rad\].
    spin: (f64, f64),
}

/// The recovery state machine of one local planner.
#[derive(Debug, Clone, Default)]
pub struct Recoveries {
    config: RecoveryConfig,
    episode: Option<Episode>,
    /// What the recoveries tried so far in this episode, for the reason given up with.
    tried: Vec<String>,
    /// How many recoveries of each kind ran for this goal.
    ran: [usize; RecoveryKind::ALL.len()],
    /// Since when the DWA has been blocked without a break \[s\].
    blocked_since: Option<f64>,
    /// The time of the last cycle \[s\].
    last_now: Option<f64>,
}

/// The recoveries' progress, for logs and tests.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RecoveryState {
    /// Not blocked, or driving again after a recovery.
    Idle,
    /// This recovery runs.
    Running(RecoveryKind),
    /// Every recovery was tried; the robot stands still until [`Recoveries::reset`].
    GaveUp,
}

impl Recoveries {
    /// Recoveries with `config` (validated by [`crate::LocalPlannerConfig::validate`]).
    pub fn new(config: RecoveryConfig) -> Self {
        Recoveries {
            config,
            episode: None,
            tried: Vec::new(),
            ran: [0; RecoveryKind::ALL.len()],
            blocked_since: None,
            last_now: None,
        }
    }

    /// Where the recoveries are.
    pub fn state(&self) -> RecoveryState {
        match self.episode.map(|e| e.stage) {
            Some(Stage::Running { k, .. }) => RecoveryState::Running(RecoveryKind::ALL[k]),
            Some(Stage::GaveUp) => RecoveryState::GaveUp,
            _ => RecoveryState::Idle,
        }
    }

    /// Forgets the current blockage and the recoveries run (a plan for a new goal).
    pub fn reset(&mut self) {
        self.freed();
        self.ran = [0; RecoveryKind::ALL.len()];
    }

    /// Forgets the current blockage (the robot is freed).
    fn freed(&mut self) {
        self.episode = None;
        self.tried.clear();
        self.blocked_since = None;
    }

    /// After the cycle `decision` of `planner` at `robot` and time `now` \[s\]; `plans` counts
    /// the plans received so far (a new one ends the wait for a replan).
    pub fn update(
        &mut self,
        planner: &LocalPlanner,
        decision: &Decision,
        robot: RobotState,
        now: f64,
        plans: u64,
    ) -> RecoveryUpdate {
        if !self.config.enabled || decision.state == PlannerState::GoalReached {
            self.reset();
            return RecoveryUpdate::default();
        }
        // a cycle's length, bounded: a pause of the clock is not time spent blocked
        let cycle = self.last_now.map_or(0.0, |t| (now - t).clamp(0.0, 0.5));
        self.last_now = Some(now);
        if decision.state == PlannerState::Blocked {
            // blocked with velocities to choose from: the progress checker found no progress
            // for its whole time, which is patience enough
            let since = if decision.admissible > 0 {
                now - self.config.patience_s
            } else {
                now
            };
            self.blocked_since.get_or_insert(since);
        } else {
            self.blocked_since = None;
        }
        if planner.sees_moving() && !matches!(self.state(), RecoveryState::GaveUp) {
            return RecoveryUpdate::default();
        }
        // blocked for long enough to try something
        let blocked = self
            .blocked_since
            .is_some_and(|t| now - t >= self.config.patience_s);
        let Some(mut episode) = self.episode else {
            if !blocked {
                return RecoveryUpdate::default();
            }
            let episode = Episode {
                progress: 0.0,
                to_go: (planner.distance_to_go(robot), plans),
                stage: Stage::Resumed {
                    next: 0,
                    since: now,
                    blocked_s: 0.0,
                },
                spin: (1.0, 0.0),
            };
            return self.start(episode, 0, planner, robot, now, plans);
        };
        let to_go = planner.distance_to_go(robot);
        if episode.to_go.1 == plans {
            episode.progress += episode.to_go.0 - to_go;
        }
        episode.to_go = (to_go, plans);
        self.episode = Some(episode);
        if episode.progress >= self.config.freed_after_m {
            self.freed();
            return RecoveryUpdate::default();
        }
        // the DWA found a velocity that drives (it is no longer blocked)
        let drives = decision.admissible > 0 && decision.twist.v_x.abs() > 0.0;
        match episode.stage {
            Stage::GaveUp => stand(),
            Stage::Resumed {
                next,
                since,
                blocked_s,
            } => {
                let blocked_s = blocked_s
                    + if decision.state == PlannerState::Blocked {
                        cycle
                    } else {
                        0.0
                    };
                let not_freed = now - since >= planner.config().progress_time;
                if blocked || blocked_s >= self.config.patience_s || not_freed {
                    self.start(episode, next, planner, robot, now, plans)
                } else {
                    episode.stage = Stage::Resumed {
                        next,
                        since,
                        blocked_s,
                    };
                    self.episode = Some(episode);
                    RecoveryUpdate::default()
                }
            }
            Stage::Running {
                k,
                since,
                from,
                plans: plans_then,
            } => {
                let c = &self.config;
                let kind = RecoveryKind::ALL[k];
                let replanned = plans > plans_then;
                let done = match kind {
                    RecoveryKind::Wait => now - since >= c.wait_s || drives,
                    RecoveryKind::ClearAndReplan => now - since >= c.replan_wait_s || replanned,
                    RecoveryKind::BackUp => {
                        let back = (robot.x - from.0).hypot(robot.y - from.1);
                        back >= c.backup_m
                            || now - since >= 2.0 * c.backup_m / c.backup_speed
                            || !planner.clear_behind(robot, c.backup_m - back)
                    }
                    RecoveryKind::Spin => {
                        // `from` carries the last cycle's heading
                        episode.spin.1 +=
                            shared_types::geometry::angle_diff(robot.yaw, from.2).abs();
                        episode.stage = Stage::Running {
                            k,
                            since,
                            from: (from.0, from.1, robot.yaw),
                            plans: plans_then,
                        };
                        episode.spin.1 >= c.spin_rad
                            || (drives && episode.spin.1 > 0.1)
                            || !planner.turn_is_free(robot.pose())
                    }
                };
                if !done {
                    self.episode = Some(episode);
                    return self.command(&episode, planner);
                }
                episode.stage = Stage::Resumed {
                    next: k + 1,
                    since: now,
                    blocked_s: 0.0,
                };
                self.episode = Some(episode);
                // a new plan gets its chance; a robot still blocked goes on at once
                if blocked && !(kind == RecoveryKind::ClearAndReplan && replanned) {
                    self.start(episode, k + 1, planner, robot, now, plans)
                } else {
                    RecoveryUpdate::default()
                }
            }
        }
    }

    /// Starts recovery `k` (gives up past the last, or once the goal's recoveries are spent).
    fn start(
        &mut self,
        mut episode: Episode,
        k: usize,
        planner: &LocalPlanner,
        robot: RobotState,
        now: f64,
        plans: u64,
    ) -> RecoveryUpdate {
        let spent = self.ran.iter().sum::<usize>() >= self.config.max_recoveries;
        if k >= RecoveryKind::ALL.len() || spent {
            episode.stage = Stage::GaveUp;
            self.episode = Some(episode);
            let after = if spent {
                let kinds: Vec<String> = RecoveryKind::ALL
                    .iter()
                    .zip(self.ran)
                    .filter(|(_, n)| *n > 0)
                    .map(|(kind, n)| format!("{n} {}", kind.name()))
                    .collect();
                format!(
                    "the goal's {} recoveries ({})",
                    self.config.max_recoveries,
                    kinds.join(", ")
                )
            } else {
                self.tried.join(", ")
            };
            let reason = format!(
                "blocked at ({:.2}, {:.2}) after {after}: {}",
                robot.x,
                robot.y,
                planner.what_blocks(robot)
            );
            return RecoveryUpdate {
                twist: Some(Twist2D::ZERO),
                started: None,
                gave_up: Some(reason),
            };
        }
        let kind = RecoveryKind::ALL[k];
        if kind == RecoveryKind::BackUp && !planner.clear_behind(robot, self.config.backup_m) {
            // nothing to back into: on to the next
            self.tried
                .push(format!("{} (not: no room behind)", kind.name()));
            return self.start(episode, k + 1, planner, robot, now, plans);
        }
        if kind == RecoveryKind::Spin && !planner.turn_is_free(robot.pose()) {
            // a polygon's corners would sweep into what is near
            self.tried
                .push(format!("{} (not: no room to turn)", kind.name()));
            return self.start(episode, k + 1, planner, robot, now, plans);
        }
        if kind == RecoveryKind::Spin {
            episode.spin = (planner.freer_side(robot), 0.0);
        }
        episode.stage = Stage::Running {
            k,
            since: now,
            from: (robot.x, robot.y, robot.yaw),
            plans,
        };
        self.tried.push(kind.name().to_string());
        self.ran[k] += 1;
        self.episode = Some(episode);
        let mut update = self.command(&episode, planner);
        update.started = Some(kind);
        update
    }

    /// The command of the recovery that runs in `episode`.
    fn command(&self, episode: &Episode, planner: &LocalPlanner) -> RecoveryUpdate {
        let twist = match episode.stage {
            Stage::Running { k, .. } => match RecoveryKind::ALL[k] {
                RecoveryKind::Wait | RecoveryKind::ClearAndReplan => Twist2D::ZERO,
                RecoveryKind::BackUp => Twist2D {
                    v_x: -self.config.backup_speed,
                    v_y: 0.0,
                    w: 0.0,
                },
                RecoveryKind::Spin => Twist2D {
                    v_x: 0.0,
                    v_y: 0.0,
                    w: episode.spin.0 * planner.config().max_w,
                },
            },
            _ => Twist2D::ZERO,
        };
        RecoveryUpdate {
            twist: Some(twist),
            ..RecoveryUpdate::default()
        }
    }
}

/// Stand still.
fn stand() -> RecoveryUpdate {
    RecoveryUpdate {
        twist: Some(Twist2D::ZERO),
        ..RecoveryUpdate::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::LocalPlannerConfig;
    use shared_types::messages::DwaWeights;

    /// A planner in an empty 20 m x 10 m room (0.1 m cells, walls around), with a wall
    /// across x = `wall_x` when given.
    fn planner(wall_x: Option<f64>) -> LocalPlanner {
        let (w, h) = (200, 100);
        let mut cells = vec![shared_types::grid::FREE; w * h];
        for r in 0..h {
            for c in 0..w {
                let across = wall_x.is_some_and(|x| c == (x * 10.0) as usize);
                if r == 0 || c == 0 || r == h - 1 || c == w - 1 || across {
                    cells[r * w + c] = shared_types::grid::OCCUPIED;
                }
            }
        }
        let grid = shared_types::grid::OccupancyGrid {
            info: shared_types::grid::GridInfo {
                width: w,
                height: h,
                resolution: 0.1,
                origin: Default::default(),
            },
            cells,
        };
        let mut lp = LocalPlanner::new(LocalPlannerConfig::default()).unwrap();
        lp.set_map(&grid);
        lp.set_path(&[(2.0, 5.0), (18.0, 5.0)]);
        lp
    }

    fn decision(state: PlannerState, v: f64) -> Decision {
        Decision {
            twist: Twist2D {
                v_x: v,
                v_y: 0.0,
                w: 0.0,
            },
            weights: DwaWeights::default(),
            state,
            sub_target: 1,
            admissible: usize::from(v > 0.0),
            samples: 18,
            threatened: false,
        }
    }

    const DT: f64 = 0.1;

    #[test]
    fn a_robot_that_stays_blocked_tries_each_recovery_in_turn_then_gives_up_saying_why() {
        let lp = planner(None);
        let mut rec = Recoveries::new(RecoveryConfig::default());
        let mut robot = RobotState {
            x: 5.0,
            y: 5.0,
            ..RobotState::default()
        };
        let blocked = decision(PlannerState::Blocked, 0.0);
        let mut started = Vec::new();
        let mut gave_up = None;
        let mut t = 0.0;
        while t < 60.0 && gave_up.is_none() {
            let u = rec.update(&lp, &blocked, robot, t, 1);
            started.extend(u.started.map(|k| (k, t)));
            gave_up = u.gave_up;
            // the base follows the override (before the first, the DWA's braking: zero here)
            let cmd = u.twist.unwrap_or(blocked.twist);
            let pose = crate::dwa::motion_step(robot.pose(), cmd, DT);
            robot = RobotState {
                x: pose.x,
                y: pose.y,
                yaw: pose.yaw,
                v: cmd.v_x,
                vy: 0.0,
                w: cmd.w,
            };
            t += DT;
        }
        let kinds: Vec<RecoveryKind> = started.iter().map(|s| s.0).collect();
        assert_eq!(kinds, RecoveryKind::ALL.to_vec(), "{started:?}");
        let c = RecoveryConfig::default();
        // the first once blocked for the patience, then each bounded: the wait, the replan's
        // wait, the back-up, a full turn
        assert!(
            (started[0].1 - c.patience_s).abs() < 1.5 * DT,
            "{started:?}"
        );
        assert!(
            (started[1].1 - started[0].1 - c.wait_s).abs() < 2.0 * DT,
            "{started:?}"
        );
        assert!((started[2].1 - started[1].1 - c.replan_wait_s).abs() < 2.0 * DT);
        assert!(started[3].1 - started[2].1 <= 2.0 * c.backup_m / c.backup_speed + DT);
        assert!(robot.x < 5.0 - c.backup_m + 0.05, "backed up: {robot:?}");
        let reason = gave_up.expect("gave up");
        assert!(
            reason.contains("wait, clear_and_replan, back_up, spin"),
            "{reason}"
        );
        assert!(reason.contains("the map's obstacles"), "{reason}");
        assert_eq!(rec.state(), RecoveryState::GaveUp);
        // and stays still
        let u = rec.update(&lp, &blocked, robot, t, 1);
        assert_eq!(u.twist, Some(Twist2D::ZERO));
        assert!(u.gave_up.is_none(), "said once");
    }

    #[test]
    fn a_robot_that_can_drive_again_resumes_and_is_freed_once_it_came_closer_to_the_goal() {
        let lp = planner(None);
        let mut rec = Recoveries::new(RecoveryConfig::default());
        let robot = RobotState {
            x: 5.0,
            y: 5.0,
            ..RobotState::default()
        };
        let blocked = decision(PlannerState::Blocked, 0.0);
        // blocked for a moment: the DWA brakes through it, nothing starts
        let u = rec.update(&lp, &blocked, robot, 0.0, 1);
        assert_eq!(u, RecoveryUpdate::default());
        let u = rec.update(&lp, &blocked, robot, 1.0, 1);
        assert_eq!(u.started, Some(RecoveryKind::Wait));
        // what blocked moved away: the DWA drives, the recovery lets it
        let u = rec.update(&lp, &decision(PlannerState::Tracking, 0.3), robot, 1.5, 1);
        assert_eq!(u.twist, None);
        assert_eq!(rec.state(), RecoveryState::Idle);
        // blocked again close by: the next recovery, not the wait again
        rec.update(&lp, &blocked, robot, 2.0, 1);
        let u = rec.update(&lp, &blocked, robot, 3.0, 1);
        assert_eq!(u.started, Some(RecoveryKind::ClearAndReplan));
        // a new plan ends that recovery, and gets its chance although the robot is blocked
        let u = rec.update(&lp, &blocked, robot, 3.5, 2);
        assert_eq!((u.twist, u.started), (None, None));
        // freed: a robot 1.5 m further along the path starts from the first recovery again
        let far = RobotState { x: 6.5, ..robot };
        rec.update(&lp, &decision(PlannerState::Tracking, 0.5), far, 5.0, 2);
        rec.update(&lp, &blocked, far, 6.0, 2);
        let u = rec.update(&lp, &blocked, far, 7.0, 2);
        assert_eq!(u.started, Some(RecoveryKind::Wait));
    }

    #[test]
    fn blocked_every_other_cycle_in_front_of_the_blockage_counts_as_blocked() {
        let lp = planner(None);
        let mut rec = Recoveries::new(RecoveryConfig::default());
        let robot = RobotState {
            x: 5.0,
            y: 5.0,
            ..RobotState::default()
        };
        let blocked = decision(PlannerState::Blocked, 0.0);
        let drives = decision(PlannerState::Tracking, 0.1);
        let mut started = Vec::new();
        let mut t = 0.0;
        // blocked long enough for the first recovery; it ends as the DWA drives
        while t < 1.15 {
            started.extend(rec.update(&lp, &blocked, robot, t, 1).started);
            t += DT;
        }
        assert_eq!(started, vec![RecoveryKind::Wait]);
        rec.update(&lp, &drives, robot, t, 1);
        assert_eq!(rec.state(), RecoveryState::Idle);
        // then a cycle driving, a cycle blocked, never blocked for the patience without a
        // break, and never freed: the next recovery starts once blocked for it in total
        let mut at = None;
        for k in 0..60 {
            t += DT;
            let d = if k % 2 == 0 { &blocked } else { &drives };
            if let Some(kind) = rec.update(&lp, d, robot, t, 1).started {
                at = Some((kind, k));
                break;
            }
        }
        let (kind, k) = at.expect("a recovery started");
        assert_eq!(kind, RecoveryKind::ClearAndReplan);
        // ten blocked cycles of 0.1 s in twenty
        assert!((18..=22).contains(&k), "after {k} cycles");
    }

    #[test]
    fn a_robot_not_freed_within_the_progress_time_after_a_recovery_gets_the_next() {
        let lp = planner(None);
        let mut rec = Recoveries::new(RecoveryConfig::default());
        let robot = RobotState {
            x: 5.0,
            y: 5.0,
            ..RobotState::default()
        };
        let blocked = decision(PlannerState::Blocked, 0.0);
        rec.update(&lp, &blocked, robot, 0.0, 1);
        assert_eq!(
            rec.update(&lp, &blocked, robot, 1.0, 1).started,
            Some(RecoveryKind::Wait)
        );
        // the DWA drives, back and forth across the path along the face of what blocks it,
        // up to 1.5 m from where it was blocked, never closer to the goal
        let drives = decision(PlannerState::Tracking, 0.2);
        let mut t = 1.0;
        let mut at = None;
        while t < 30.0 && at.is_none() {
            t += DT;
            let along = RobotState {
                y: 5.0 + 1.5 * (t / 3.0).sin(),
                ..robot
            };
            at = rec
                .update(&lp, &drives, along, t, 1)
                .started
                .map(|k| (k, t));
        }
        let (kind, t) = at.expect("a recovery started");
        assert_eq!(kind, RecoveryKind::ClearAndReplan);
        let progress_time = lp.config().progress_time;
        assert!(
            t >= 1.0 + progress_time && t <= 1.0 + progress_time + 2.0 * DT,
            "{t}"
        );
    }

    #[test]
    fn a_goal_gets_so_many_recoveries_even_when_the_robot_is_freed_in_between() {
        let lp = planner(None);
        let mut rec = Recoveries::new(RecoveryConfig {
            max_recoveries: 3,
            ..RecoveryConfig::default()
        });
        let blocked = decision(PlannerState::Blocked, 0.0);
        let drives = decision(PlannerState::Tracking, 0.5);
        // blocked at x, a recovery, freed by driving 1.5 m on, blocked again there (the round
        // of a way cleared and marked again)
        let mut started = Vec::new();
        let mut gave_up = None;
        let mut t = 0.0;
        for round in 0..4 {
            let robot = RobotState {
                x: 3.0 + 1.5 * round as f64,
                y: 5.0,
                ..RobotState::default()
            };
            for _ in 0..15 {
                let u = rec.update(&lp, &blocked, robot, t, 1);
                started.extend(u.started);
                gave_up = gave_up.or(u.gave_up);
                t += DT;
            }
            rec.update(&lp, &drives, robot, t, 1);
            t += DT;
        }
        assert_eq!(started, vec![RecoveryKind::Wait; 3]);
        let reason = gave_up.expect("gave up");
        assert!(
            reason.contains("the goal's 3 recoveries (3 wait)"),
            "{reason}"
        );
        // a new goal: recoveries again
        rec.reset();
        let robot = RobotState {
            x: 12.0,
            y: 5.0,
            ..RobotState::default()
        };
        rec.update(&lp, &blocked, robot, t, 2);
        let u = rec.update(&lp, &blocked, robot, t + 1.0, 2);
        assert_eq!(u.started, Some(RecoveryKind::Wait));
    }

    #[test]
    fn with_a_wall_right_behind_the_back_up_is_skipped() {
        // the wall's face at x = 4.1, the robot 0.35 m in front of it, facing away
        let lp = planner(Some(4.0));
        let robot = RobotState {
            x: 4.45,
            y: 5.0,
            ..RobotState::default()
        };
        assert!(!lp.clear_behind(robot, 0.3));
        assert!(lp.clear_behind(RobotState { x: 6.0, ..robot }, 0.3));
        let mut rec = Recoveries::new(RecoveryConfig {
            patience_s: 0.0,
            wait_s: 0.0,
            replan_wait_s: 0.0,
            ..RecoveryConfig::default()
        });
        let blocked = decision(PlannerState::Blocked, 0.0);
        let mut kinds = Vec::new();
        for k in 0..5 {
            kinds.extend(rec.update(&lp, &blocked, robot, k as f64 * DT, 1).started);
        }
        assert_eq!(
            kinds,
            vec![
                RecoveryKind::Wait,
                RecoveryKind::ClearAndReplan,
                RecoveryKind::Spin
            ]
        );
    }

    #[test]
    fn off_the_recoveries_leave_the_dwa_alone() {
        let lp = planner(None);
        let mut rec = Recoveries::new(RecoveryConfig {
            enabled: false,
            ..RecoveryConfig::default()
        });
        let u = rec.update(
            &lp,
            &decision(PlannerState::Blocked, 0.0),
            RobotState::default(),
            0.0,
            1,
        );
        assert_eq!(u, RecoveryUpdate::default());
    }
}
