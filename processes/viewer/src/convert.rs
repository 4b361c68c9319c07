//! zeronav messages as Foxglove's well-known schemas (and two JSON views that Foxglove plots).
//!
//! Pure functions: a message in, a Foxglove message out. Every pose is in the `map` frame
//! (REP-105: zeronav's odometry is the robot's pose in the map), and every stamp is turned
//! from `CLOCK_MONOTONIC` into Unix time with one [`Clock`] per process, so Foxglove shows the
//! time of day a run happened.

use foxglove::messages::{
    line_primitive, log, packed_element_field::NumericType, ArrowPrimitive, Color,
    CylinderPrimitive, FrameTransform, FrameTransforms, Grid, LaserScan, LinePrimitive, Log,
    PackedElementField, Point3, Pose, PoseInFrame, PosesInFrame, Quaternion, SceneEntity,
    SceneUpdate, Timestamp, Vector2, Vector3,
};
use schemars::JsonSchema;
use serde::Serialize;
use shared_types::messages::*;

/// The fixed frame of the map, the goal, the plans, the obstacles and the particles (REP-105).
pub const MAP_FRAME: &str = "map";
/// The odometry's frame: the odometry's and the scan's poses (REP-105).
pub const ODOM_FRAME: &str = "odom";
/// The robot's body frame (REP-105).
pub const BASE_FRAME: &str = "base_link";

/// Turns monotonic stamps into Unix time: the offset between the two clocks, read once.
#[derive(Debug, Clone, Copy)]
pub struct Clock {
    unix_minus_monotonic_ns: i128,
}

impl Clock {
    /// The offset as it is now.
    pub fn now() -> Self {
        let unix = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos() as i128);
        Self {
            unix_minus_monotonic_ns: unix - shared_types::clock::monotonic_ns() as i128,
        }
    }

    /// A clock that leaves stamps as they are (for tests and replays of recorded times).
    pub fn identity() -> Self {
        Self {
            unix_minus_monotonic_ns: 0,
        }
    }

    /// A monotonic stamp as Unix nanoseconds (0 stays 0: "no stamp").
    pub fn unix_ns(&self, stamp_ns: u64) -> u64 {
        if stamp_ns == 0 {
            return 0;
        }
        (stamp_ns as i128 + self.unix_minus_monotonic_ns).clamp(0, u64::MAX as i128) as u64
    }

    /// A monotonic stamp as a Foxglove timestamp.
    pub fn timestamp(&self, stamp_ns: u64) -> Timestamp {
        let ns = self.unix_ns(stamp_ns);
        Timestamp::new((ns / 1_000_000_000) as u32, (ns % 1_000_000_000) as u32)
    }
}

/// The rotation about z by `yaw` \[rad\] as a quaternion.
pub fn yaw_quaternion(yaw: f64) -> Quaternion {
    let half = 0.5 * yaw;
    Quaternion {
        x: 0.0,
        y: 0.0,
        z: half.sin(),
        w: half.cos(),
    }
}

/// A planar pose as a Foxglove pose (z = 0).
pub fn pose(p: &Pose2D) -> Pose {
    Pose {
        position: Some(Vector3 {
            x: p.x,
            y: p.y,
            z: 0.0,
        }),
        orientation: Some(yaw_quaternion(p.yaw)),
    }
}

/// The occupancy grid as `foxglove.Grid`: one `int8` field `occupancy` with ROS's values
/// (-1 unknown, 0 free .. 100 occupied), which Foxglove's map colour mode draws as RViz does.
pub fn grid(clock: &Clock, header: &GridHeader, cells: &[i8]) -> Grid {
    Grid {
        timestamp: Some(clock.timestamp(header.stamp_ns)),
        frame_id: MAP_FRAME.into(),
        pose: Some(pose(&header.origin)),
        column_count: header.width,
        cell_size: Some(Vector2 {
            x: header.resolution,
            y: header.resolution,
        }),
        row_stride: header.width,
        cell_stride: 1,
        fields: vec![PackedElementField {
            name: "occupancy".into(),
            offset: 0,
            r#type: NumericType::Int8 as i32,
        }],
        data: cells.iter().map(|&c| c as u8).collect::<Vec<u8>>().into(),
    }
}

/// The scan as `foxglove.LaserScan`, placed at the pose it was taken from (in the odometry
/// frame, as the base stamps it, so it is drawn where the robot was whatever the latest
/// odom -> base_link; map -> odom puts it on the map).
pub fn laser_scan(clock: &Clock, header: &ScanHeader, ranges: &[f32]) -> LaserScan {
    let last = ranges.len().saturating_sub(1) as f64;
    LaserScan {
        timestamp: Some(clock.timestamp(header.stamp_ns)),
        frame_id: ODOM_FRAME.into(),
        pose: Some(pose(&header.pose)),
        start_angle: header.angle_min as f64,
        end_angle: header.angle_min as f64 + header.angle_increment as f64 * last,
        ranges: ranges.iter().map(|&r| r as f64).collect(),
        intensities: Vec::new(),
    }
}

/// A stamped pose in the map frame (the goal).
pub fn pose_in_map(clock: &Clock, stamp_ns: u64, p: &Pose2D) -> PoseInFrame {
    PoseInFrame {
        timestamp: Some(clock.timestamp(stamp_ns)),
        frame_id: MAP_FRAME.into(),
        pose: Some(pose(p)),
    }
}

/// The odometry's pose, in its frame.
pub fn odometry(clock: &Clock, odom: &Odometry) -> PoseInFrame {
    PoseInFrame {
        timestamp: Some(clock.timestamp(odom.stamp_ns)),
        frame_id: ODOM_FRAME.into(),
        pose: Some(pose(&odom.pose)),
    }
}

/// `parent` -> `child` at `stamp_ns`, the transform `t`.
fn transform(
    clock: &Clock,
    stamp_ns: u64,
    parent: &str,
    child: &str,
    t: &Pose2D,
) -> FrameTransforms {
    FrameTransforms {
        transforms: vec![FrameTransform {
            timestamp: Some(clock.timestamp(stamp_ns)),
            parent_frame_id: parent.into(),
            child_frame_id: child.into(),
            translation: Some(Vector3 {
                x: t.x,
                y: t.y,
                z: 0.0,
            }),
            rotation: Some(yaw_quaternion(t.yaw)),
        }],
    }
}

/// The `odom` -> `base_link` transform of an odometry message.
pub fn base_transform(clock: &Clock, odom: &Odometry) -> FrameTransforms {
    transform(clock, odom.stamp_ns, ODOM_FRAME, BASE_FRAME, &odom.pose)
}

/// The `map` -> `odom` transform of an estimate; of `None`, the identity at `stamp_ns` (the
/// odometry taken as the map, until an estimate says otherwise).
pub fn odometry_on_map(clock: &Clock, stamp_ns: u64, e: Option<&PoseEstimate>) -> FrameTransforms {
    let (stamp_ns, map_to_odom) = e.map_or((stamp_ns, Pose2D::default()), |e| {
        (e.stamp_ns, e.map_to_odom)
    });
    transform(clock, stamp_ns, MAP_FRAME, ODOM_FRAME, &map_to_odom)
}

/// The localizer's particles as poses on the map.
pub fn particles(clock: &Clock, header: &ParticlesHeader, poses: &[Pose2D]) -> PosesInFrame {
    PosesInFrame {
        timestamp: Some(clock.timestamp(header.stamp_ns)),
        frame_id: MAP_FRAME.into(),
        poses: poses.iter().map(pose).collect(),
    }
}

/// A path as `foxglove.PosesInFrame`.
pub fn path(clock: &Clock, header: &PlanHeader, poses: &[Pose2D]) -> PosesInFrame {
    PosesInFrame {
        timestamp: Some(clock.timestamp(header.stamp_ns)),
        frame_id: MAP_FRAME.into(),
        poses: poses.iter().map(pose).collect(),
    }
}

/// The tracked moving obstacles as a scene: a cylinder of each one's radius and an arrow of
/// its velocity (1 s of travel). Every update replaces the whole scene.
pub fn obstacles(
    clock: &Clock,
    header: &ObstaclesHeader,
    tracked: &[TrackedObstacle],
) -> SceneUpdate {
    let colour = Color {
        r: 0.9,
        g: 0.3,
        b: 0.1,
        a: 0.8,
    };
    let entities = tracked
        .iter()
        .enumerate()
        .map(|(i, o)| {
            let at = Pose2D::new(o.x, o.y, o.v_y.atan2(o.v_x));
            let speed = o.v_x.hypot(o.v_y);
            SceneEntity {
                timestamp: Some(clock.timestamp(header.stamp_ns)),
                frame_id: MAP_FRAME.into(),
                id: format!("obstacle-{i}"),
                cylinders: vec![CylinderPrimitive {
                    pose: Some(pose(&Pose2D::new(o.x, o.y, 0.0))),
                    size: Some(Vector3 {
                        x: 2.0 * o.radius,
                        y: 2.0 * o.radius,
                        z: 0.1,
                    }),
                    bottom_scale: 1.0,
                    top_scale: 1.0,
                    color: Some(colour),
                }],
                arrows: (speed > 0.0)
                    .then(|| ArrowPrimitive {
                        pose: Some(pose(&at)),
                        shaft_length: speed,
                        shaft_diameter: 0.04,
                        head_length: 0.1,
                        head_diameter: 0.1,
                        color: Some(colour),
                    })
                    .into_iter()
                    .collect(),
                metadata: vec![foxglove::messages::KeyValuePair {
                    key: "speed_m_s".into(),
                    value: format!("{speed:.3}"),
                }],
                ..Default::default()
            }
        })
        .collect();
    SceneUpdate {
        deletions: vec![foxglove::messages::SceneEntityDeletion {
            timestamp: Some(clock.timestamp(header.stamp_ns)),
            r#type: foxglove::messages::scene_entity_deletion::Type::All as i32,
            id: String::new(),
        }],
        entities,
    }
}

/// The local planner's rollouts of one cycle as a scene: each a line from where the robot
/// was, as the motion model runs it (eq. 4), coloured by its score from red (worst admissible)
/// to green (best); inadmissible ones faint grey; the chosen one thick and blue.
pub fn trajectories(
    clock: &Clock,
    header: &TrajectoriesHeader,
    rollouts: &[Rollout],
) -> SceneUpdate {
    let steps = (header.predict_time / header.sim_step).round().max(1.0) as usize;
    let (lo, hi) = rollouts
        .iter()
        .filter(|r| r.admissible == 1)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), r| {
            (lo.min(r.score), hi.max(r.score))
        });
    let line = |(i, r): (usize, &Rollout)| {
        let twist = Twist2D {
            v_x: r.v,
            v_y: 0.0,
            w: r.w,
        };
        let mut at = header.pose;
        let mut points = vec![point(&at)];
        for _ in 0..steps {
            at = local_planner::dwa::motion_step(at, twist, header.sim_step);
            points.push(point(&at));
        }
        let (color, thickness) = if header.chosen as usize == i {
            (rgba(0.1, 0.4, 1.0, 1.0), 0.06)
        } else if r.admissible == 1 {
            let t = if hi > lo {
                (r.score - lo) / (hi - lo)
            } else {
                1.0
            };
            (rgba(1.0 - t, t, 0.0, 0.8), 0.02)
        } else {
            (rgba(0.5, 0.5, 0.5, 0.25), 0.01)
        };
        LinePrimitive {
            r#type: line_primitive::Type::LineStrip as i32,
            pose: Some(pose(&Pose2D::new(0.0, 0.0, 0.0))),
            thickness,
            scale_invariant: false,
            points,
            color: Some(color),
            colors: Vec::new(),
            indices: Vec::new(),
        }
    };
    SceneUpdate {
        deletions: Vec::new(),
        entities: vec![SceneEntity {
            timestamp: Some(clock.timestamp(header.stamp_ns)),
            frame_id: MAP_FRAME.into(),
            id: "rollouts".into(),
            lines: rollouts.iter().enumerate().map(line).collect(),
            ..Default::default()
        }],
    }
}

/// The robot's footprint as a scene: its outline (base_link, as
/// [`shared_types::footprint::Footprint::outline`] gives it at the origin) drawn in the
/// base_link frame and locked to it, so it moves with the robot between updates.
pub fn footprint(clock: &Clock, stamp_ns: u64, outline: &[(f64, f64)]) -> SceneUpdate {
    let points = outline
        .iter()
        .map(|&(x, y)| point(&Pose2D::new(x, y, 0.0)))
        .collect();
    SceneUpdate {
        deletions: Vec::new(),
        entities: vec![SceneEntity {
            timestamp: Some(clock.timestamp(stamp_ns)),
            frame_id: BASE_FRAME.into(),
            id: "footprint".into(),
            frame_locked: true,
            lines: vec![LinePrimitive {
                r#type: line_primitive::Type::LineLoop as i32,
                pose: Some(pose(&Pose2D::new(0.0, 0.0, 0.0))),
                thickness: 0.03,
                scale_invariant: false,
                points,
                color: Some(rgba(0.1, 0.1, 0.1, 0.9)),
                colors: Vec::new(),
                indices: Vec::new(),
            }],
            ..Default::default()
        }],
    }
}

/// A point of a line, just above the grid so it is not hidden by it.
fn point(p: &Pose2D) -> Point3 {
    Point3 {
        x: p.x,
        y: p.y,
        z: 0.02,
    }
}

fn rgba(r: f64, g: f64, b: f64, a: f64) -> Color {
    Color { r, g, b, a }
}

/// A status event as `foxglove.Log`: faults as errors, refusals and blockages as warnings.
pub fn status_log(clock: &Clock, status: &Status) -> Log {
    let event = StatusEvent::from_wire(status.event);
    let process = ProcessKind::from_wire(status.process).map_or("unknown", ProcessKind::name);
    let refused = event == Some(StatusEvent::Parameter) && status.code != 0;
    let level = match event {
        _ if refused => log::Level::Warning,
        Some(StatusEvent::Error | StatusEvent::GaveUp) => log::Level::Error,
        Some(
            StatusEvent::Rejected
            | StatusEvent::NoPath
            | StatusEvent::Blocked
            | StatusEvent::Recovery,
        ) => log::Level::Warning,
        _ => log::Level::Info,
    };
    let event = event.map_or("unknown", StatusEvent::name);
    let text = status.text();
    Log {
        timestamp: Some(clock.timestamp(status.stamp_ns)),
        level: level as i32,
        message: if text.is_empty() {
            event.to_string()
        } else {
            format!("{event}: {text}")
        },
        name: process.into(),
        file: String::new(),
        line: 0,
    }
}

/// `/cmd_vel` as Foxglove plots it: the twist, the DWA weights it was chosen with (eq. 5, 6)
/// and the local planner's state.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct CommandView {
    /// The odometry message this command answers.
    pub odom_seq: u64,
    /// Forward velocity \[m/s\].
    pub v_x: f64,
    /// Yaw rate \[rad/s\].
    pub w: f64,
    /// Heading weight.
    pub alpha: f32,
    /// Clearance weight.
    pub beta: f32,
    /// Velocity weight.
    pub gamma: f32,
    /// Smoothing weight.
    pub smooth: f32,
    /// The local planner's state (`tracking`, `blocked`, ...).
    pub state: String,
    /// Index of the plan point the local planner steers for.
    pub sub_target: u32,
    /// The plan it follows.
    pub plan_seq: u64,
}

impl CommandView {
    /// The view of a command.
    pub fn of(cmd: &CmdVel) -> Self {
        Self {
            odom_seq: cmd.odom_seq,
            v_x: cmd.twist.v_x,
            w: cmd.twist.w,
            alpha: cmd.weights.alpha,
            beta: cmd.weights.beta,
            gamma: cmd.weights.gamma,
            smooth: cmd.weights.smooth,
            state: PlannerState::from_wire(cmd.state)
                .map_or("unknown", PlannerState::name)
                .into(),
            sub_target: cmd.sub_target,
            plan_seq: cmd.plan_seq,
        }
    }
}

/// `/latency`: one tick's control-loop latency and where it went \[µs\]. `loop_us` and
/// `cmd_delivery_us` need the base's receipt; without one they are absent.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct LatencyView {
    /// The odometry message the tick began with.
    pub odom_seq: u64,
    /// From the odometry's stamp to the base's receipt of the command.
    pub loop_us: Option<f64>,
    /// From the odometry's stamp to the local planner's receipt of it.
    pub odom_delivery_us: f64,
    /// The local planner's work, from receipt to sending the command.
    pub compute_us: f64,
    /// From sending the command to the base's receipt of it.
    pub cmd_delivery_us: Option<f64>,
}

impl LatencyView {
    fn us(from: u64, to: u64) -> f64 {
        to.saturating_sub(from) as f64 / 1e3
    }

    /// The latency of a command as the base acknowledged it.
    pub fn of_receipt(r: &CmdReceipt) -> Self {
        Self {
            odom_seq: r.odom_seq,
            loop_us: Some(Self::us(r.odom_stamp_ns, r.base_receive_stamp_ns)),
            odom_delivery_us: Self::us(r.odom_stamp_ns, r.receive_stamp_ns),
            compute_us: Self::us(r.receive_stamp_ns, r.send_stamp_ns),
            cmd_delivery_us: Some(Self::us(r.send_stamp_ns, r.base_receive_stamp_ns)),
        }
    }

    /// What a command alone tells (for a base that sends no receipts).
    pub fn of_command(c: &CmdVel) -> Self {
        Self {
            odom_seq: c.odom_seq,
            loop_us: None,
            odom_delivery_us: Self::us(c.odom_stamp_ns, c.receive_stamp_ns),
            compute_us: Self::us(c.receive_stamp_ns, c.send_stamp_ns),
            cmd_delivery_us: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_quarter_turn_is_the_quaternion_about_z() {
        let q = yaw_quaternion(std::f64::consts::FRAC_PI_2);
        assert!((q.z - 0.5f64.sqrt()).abs() < 1e-12 && (q.w - 0.5f64.sqrt()).abs() < 1e-12);
        assert_eq!((q.x, q.y), (0.0, 0.0));
    }

    #[test]
    fn the_grid_keeps_rows_cells_and_ros_values() {
        let header = GridHeader {
            resolution: 0.5,
            origin: Pose2D::new(-1.0, 2.0, 0.0),
            width: 3,
            height: 2,
            ..Default::default()
        };
        let cells = [-1i8, 0, 100, 0, 0, 50];
        let g = grid(&Clock::identity(), &header, &cells);
        assert_eq!((g.column_count, g.row_stride, g.cell_stride), (3, 3, 1));
        assert_eq!(g.data.len(), 6);
        assert_eq!(g.data[0] as i8, -1);
        assert_eq!(g.data[2] as i8, 100);
        assert_eq!(g.pose.unwrap().position.unwrap().x, -1.0);
        assert_eq!(g.fields[0].r#type, NumericType::Int8 as i32);
    }

    #[test]
    fn the_scan_spans_its_beams() {
        let header = ScanHeader {
            angle_min: -1.0,
            angle_increment: 0.5,
            count: 5,
            ..Default::default()
        };
        let s = laser_scan(
            &Clock::identity(),
            &header,
            &[1.0, 2.0, f32::INFINITY, 3.0, 4.0],
        );
        assert_eq!((s.start_angle, s.end_angle), (-1.0, 1.0));
        assert_eq!(s.ranges.len(), 5);
        assert!(s.ranges[2].is_infinite());
    }

    #[test]
    fn a_receipt_splits_the_loop_into_its_three_parts() {
        let r = CmdReceipt {
            odom_seq: 7,
            odom_stamp_ns: 1_000,
            receive_stamp_ns: 21_000,
            send_stamp_ns: 91_000,
            base_receive_stamp_ns: 101_000,
        };
        let v = LatencyView::of_receipt(&r);
        assert_eq!(v.loop_us, Some(100.0));
        let parts = v.odom_delivery_us + v.compute_us + v.cmd_delivery_us.unwrap();
        assert_eq!(parts, 100.0);
    }

    #[test]
    fn rollouts_are_drawn_from_the_robot_the_chosen_one_apart() {
        let header = TrajectoriesHeader {
            pose: Pose2D::new(1.0, 2.0, 0.0),
            predict_time: 2.0,
            sim_step: 0.1,
            count: 3,
            chosen: 1,
            ..Default::default()
        };
        let r = |v, score, admissible| Rollout {
            v,
            w: 0.0,
            score,
            admissible,
            _reserved: 0,
        };
        let scene = trajectories(
            &Clock::identity(),
            &header,
            &[r(0.5, 0.2, 1), r(1.0, 0.9, 1), r(0.2, 0.0, 0)],
        );
        let lines = &scene.entities[0].lines;
        assert_eq!(lines.len(), 3);
        assert_eq!(lines[1].points.len(), 21);
        // 1 m/s straight ahead for 2 s
        let end = lines[1].points.last().unwrap();
        assert!((end.x - 3.0).abs() < 1e-9 && (end.y - 2.0).abs() < 1e-9);
        assert!(lines[1].thickness > lines[0].thickness);
        assert!(lines[2].color.unwrap().a < lines[0].color.unwrap().a);
    }

    #[test]
    fn the_footprint_is_a_loop_locked_to_the_base() {
        let outline = [(0.2, 0.1), (-0.2, 0.1), (-0.2, -0.1), (0.2, -0.1)];
        let scene = footprint(&Clock::identity(), 5, &outline);
        let e = &scene.entities[0];
        assert_eq!((e.frame_id.as_str(), e.frame_locked), (BASE_FRAME, true));
        let line = &e.lines[0];
        assert_eq!(line.r#type, line_primitive::Type::LineLoop as i32);
        assert_eq!(line.points.len(), 4);
        assert_eq!((line.points[1].x, line.points[1].y), (-0.2, 0.1));
    }

    #[test]
    fn monotonic_zero_stays_unstamped() {
        assert_eq!(Clock::now().unix_ns(0), 0);
        assert!(Clock::now().unix_ns(1) > 1_700_000_000_000_000_000);
    }
}
