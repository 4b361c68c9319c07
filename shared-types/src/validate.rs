//! Validation of every received message: nothing that came through shared memory is trusted.
//!
//! A message is checked for finite numbers, enum values in range, header sizes matching slice
//! lengths, and the [`limits`] below. Limits that depend on a robot (speed,
//! acceleration) are checked by the receiver that knows them ([`TwistLimits`]).

use crate::messages::*;

/// Bounds that hold for every deployment, whatever the robot.
pub mod limits {
    /// Largest grid accepted, in cells (16384 x 16384): bounds the memory a bad header can claim.
    pub const MAX_GRID_CELLS: usize = 1 << 28;
    /// Largest grid resolution [m/cell].
    pub const MAX_RESOLUTION: f64 = 1000.0;
    /// Largest coordinate accepted anywhere \[m\]: a kilometre-scale map is plenty for a mobile
    /// robot, and it keeps arithmetic on positions far from overflow.
    pub const MAX_COORDINATE: f64 = 1.0e6;
    /// Most beams in one scan.
    pub const MAX_SCAN_BEAMS: usize = 1 << 16;
    /// Most points in one plan.
    pub const MAX_PLAN_POINTS: usize = 1 << 20;
    /// Most tracked obstacles in one `obstacles` message.
    pub const MAX_OBSTACLES: usize = 1 << 12;
    /// Fastest obstacle velocity accepted [m/s].
    pub const MAX_OBSTACLE_SPEED: f64 = 100.0;
}

/// Why a received message was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum InvalidMessage {
    /// A number is NaN or infinite where a finite one is required.
    #[error("{field} must be finite, got {value}")]
    NonFinite {
        /// The field's name, as in the contract.
        field: &'static str,
        /// What was received.
        value: f64,
    },
    /// A number lies outside its allowed range.
    #[error("{field} must be within [{min}, {max}], got {value}")]
    OutOfRange {
        /// The field's name.
        field: &'static str,
        /// What was received.
        value: f64,
        /// Smallest allowed value.
        min: f64,
        /// Largest allowed value.
        max: f64,
    },
    /// A header's size field disagrees with the slice that came with it.
    #[error("{field} says {header} but the message carries {slice}")]
    LengthMismatch {
        /// The header field.
        field: &'static str,
        /// The header's value.
        header: usize,
        /// The slice's actual length.
        slice: usize,
    },
    /// An enum field holds a value the contract does not define.
    #[error("{field} has no meaning for value {value}")]
    BadEnum {
        /// The field's name.
        field: &'static str,
        /// What was received.
        value: u32,
    },
    /// Two stamps of one message are in the wrong order.
    #[error("{later} ({later_ns} ns) must not be before {earlier} ({earlier_ns} ns)")]
    OutOfOrder {
        /// The stamp that must come first.
        earlier: &'static str,
        /// Its value.
        earlier_ns: u64,
        /// The stamp that must not precede it.
        later: &'static str,
        /// Its value.
        later_ns: u64,
    },
    /// A grid cell holds a value outside -1..=100.
    #[error("cell {index} must be -1 (unknown) or 0..=100, got {value}")]
    BadCell {
        /// Index of the first bad cell.
        index: usize,
        /// Its value.
        value: i8,
    },
}

fn finite(field: &'static str, value: f64) -> Result<(), InvalidMessage> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(InvalidMessage::NonFinite { field, value })
    }
}

fn within(field: &'static str, value: f64, min: f64, max: f64) -> Result<(), InvalidMessage> {
    finite(field, value)?;
    if (min..=max).contains(&value) {
        Ok(())
    } else {
        Err(InvalidMessage::OutOfRange {
            field,
            value,
            min,
            max,
        })
    }
}

fn length(field: &'static str, header: usize, slice: usize) -> Result<(), InvalidMessage> {
    if header == slice {
        Ok(())
    } else {
        Err(InvalidMessage::LengthMismatch {
            field,
            header,
            slice,
        })
    }
}

fn pose(prefix: [&'static str; 3], p: &Pose2D) -> Result<(), InvalidMessage> {
    let m = limits::MAX_COORDINATE;
    within(prefix[0], p.x, -m, m)?;
    within(prefix[1], p.y, -m, m)?;
    finite(prefix[2], p.yaw)
}

fn twist(prefix: [&'static str; 3], t: &Twist2D) -> Result<(), InvalidMessage> {
    finite(prefix[0], t.v_x)?;
    finite(prefix[1], t.v_y)?;
    finite(prefix[2], t.w)
}

/// A fixed-size message that can check itself.
pub trait Validate {
    /// `Ok` when every field is within the contract.
    fn validate(&self) -> Result<(), InvalidMessage>;
}

impl Validate for Goal {
    fn validate(&self) -> Result<(), InvalidMessage> {
        pose(["pose.x", "pose.y", "pose.yaw"], &self.pose)?;
        if self.use_yaw > 1 {
            return Err(InvalidMessage::BadEnum {
                field: "use_yaw",
                value: self.use_yaw,
            });
        }
        Ok(())
    }
}

impl Validate for ParameterSet {
    fn validate(&self) -> Result<(), InvalidMessage> {
        finite("value", self.value)?;
        match self.name() {
            Some(n) if !n.is_empty() => Ok(()),
            _ => Err(InvalidMessage::OutOfRange {
                field: "name (UTF-8, not empty)",
                value: 0.0,
                min: 1.0,
                max: PARAMETER_NAME_LEN as f64,
            }),
        }
    }
}

impl Validate for Odometry {
    fn validate(&self) -> Result<(), InvalidMessage> {
        pose(["pose.x", "pose.y", "pose.yaw"], &self.pose)?;
        twist(["twist.v_x", "twist.v_y", "twist.w"], &self.twist)
    }
}

/// A covariance is finite, its diagonal >= 0 and it is symmetric (within rounding).
fn covariance(c: &[f64; 9]) -> Result<(), InvalidMessage> {
    const NAMES: [&str; 9] = [
        "covariance[0]",
        "covariance[1]",
        "covariance[2]",
        "covariance[3]",
        "covariance[4]",
        "covariance[5]",
        "covariance[6]",
        "covariance[7]",
        "covariance[8]",
    ];
    for (name, &v) in NAMES.iter().zip(c) {
        finite(name, v)?;
    }
    for i in [0, 4, 8] {
        within(NAMES[i], c[i], 0.0, f64::MAX)?;
    }
    for (i, j) in [(1, 3), (2, 6), (5, 7)] {
        let tolerance = 1e-9 * (c[i].abs() + c[j].abs()).max(1.0);
        if (c[i] - c[j]).abs() > tolerance {
            return Err(InvalidMessage::OutOfRange {
                field: NAMES[j],
                value: c[j],
                min: c[i] - tolerance,
                max: c[i] + tolerance,
            });
        }
    }
    Ok(())
}

impl Validate for PoseEstimate {
    fn validate(&self) -> Result<(), InvalidMessage> {
        pose(
            ["map_to_odom.x", "map_to_odom.y", "map_to_odom.yaw"],
            &self.map_to_odom,
        )?;
        pose(["pose.x", "pose.y", "pose.yaw"], &self.pose)?;
        covariance(&self.covariance)?;
        if LocalizationState::from_wire(self.state).is_none() {
            return Err(InvalidMessage::BadEnum {
                field: "state",
                value: self.state,
            });
        }
        Ok(())
    }
}

impl Validate for InitialPose {
    fn validate(&self) -> Result<(), InvalidMessage> {
        pose(["pose.x", "pose.y", "pose.yaw"], &self.pose)?;
        covariance(&self.covariance)
    }
}

/// Checks a `particles` header against its poses: the count, and every pose within the
/// coordinate limit.
pub fn validate_particles(
    header: &ParticlesHeader,
    poses: &[Pose2D],
) -> Result<(), InvalidMessage> {
    length("count", header.count as usize, poses.len())?;
    for p in poses {
        pose(["particles[i].x", "particles[i].y", "particles[i].yaw"], p)?;
    }
    Ok(())
}

impl Validate for CmdVel {
    fn validate(&self) -> Result<(), InvalidMessage> {
        twist(["twist.v_x", "twist.v_y", "twist.w"], &self.twist)?;
        for (field, value) in [
            ("weights.alpha", self.weights.alpha),
            ("weights.beta", self.weights.beta),
            ("weights.gamma", self.weights.gamma),
            ("weights.smooth", self.weights.smooth),
        ] {
            finite(field, value as f64)?;
        }
        if PlannerState::from_wire(self.state).is_none() {
            return Err(InvalidMessage::BadEnum {
                field: "state",
                value: self.state,
            });
        }
        Ok(())
    }
}

impl Validate for CmdReceipt {
    fn validate(&self) -> Result<(), InvalidMessage> {
        let stamps = [
            ("odom_stamp_ns", self.odom_stamp_ns),
            ("receive_stamp_ns", self.receive_stamp_ns),
            ("send_stamp_ns", self.send_stamp_ns),
            ("base_receive_stamp_ns", self.base_receive_stamp_ns),
        ];
        for w in stamps.windows(2) {
            let ((earlier, earlier_ns), (later, later_ns)) = (w[0], w[1]);
            if later_ns < earlier_ns {
                return Err(InvalidMessage::OutOfOrder {
                    earlier,
                    earlier_ns,
                    later,
                    later_ns,
                });
            }
        }
        Ok(())
    }
}

impl Validate for Status {
    fn validate(&self) -> Result<(), InvalidMessage> {
        if ProcessKind::from_wire(self.process).is_none() {
            return Err(InvalidMessage::BadEnum {
                field: "process",
                value: self.process,
            });
        }
        if StatusEvent::from_wire(self.event).is_none() {
            return Err(InvalidMessage::BadEnum {
                field: "event",
                value: self.event,
            });
        }
        // NaN is allowed in `value` only as "no value"; infinities are not.
        if self.value.is_infinite() {
            return Err(InvalidMessage::NonFinite {
                field: "value",
                value: self.value,
            });
        }
        Ok(())
    }
}

impl Validate for SimTruth {
    fn validate(&self) -> Result<(), InvalidMessage> {
        pose(["pose.x", "pose.y", "pose.yaw"], &self.pose)?;
        twist(["twist.v_x", "twist.v_y", "twist.w"], &self.twist)?;
        if self.obstacle_count as usize > TRUTH_OBSTACLES {
            return Err(InvalidMessage::OutOfRange {
                field: "obstacle_count",
                value: self.obstacle_count as f64,
                min: 0.0,
                max: TRUTH_OBSTACLES as f64,
            });
        }
        finite("driven_m", self.driven_m)?;
        Ok(())
    }
}

impl Validate for PlannedTick {
    fn validate(&self) -> Result<(), InvalidMessage> {
        // a digest is any 64 bits, and so is a seq: nothing to refuse
        Ok(())
    }
}

/// Checks a grid header against its cells: sizes, geometry, and every cell's value.
pub fn validate_grid(header: &GridHeader, cells: &[i8]) -> Result<(), InvalidMessage> {
    let count = header.width as usize * header.height as usize;
    if header.width == 0 || header.height == 0 || count > limits::MAX_GRID_CELLS {
        return Err(InvalidMessage::OutOfRange {
            field: "width * height",
            value: count as f64,
            min: 1.0,
            max: limits::MAX_GRID_CELLS as f64,
        });
    }
    length("width * height", count, cells.len())?;
    within(
        "resolution",
        header.resolution,
        f64::MIN_POSITIVE,
        limits::MAX_RESOLUTION,
    )?;
    pose(["origin.x", "origin.y", "origin.yaw"], &header.origin)?;
    // a branch-free pass over blocks (vectorised), then the first bad cell of a bad block
    const BLOCK: usize = 4096;
    let bad = |c: i8| !(-1..=100).contains(&c);
    for (b, block) in cells.chunks(BLOCK).enumerate() {
        if block.iter().fold(false, |any, &c| any | bad(c)) {
            let index = b * BLOCK + block.iter().position(|&c| bad(c)).expect("a bad cell");
            return Err(InvalidMessage::BadCell {
                index,
                value: cells[index],
            });
        }
    }
    Ok(())
}

/// Checks a scan header against its ranges. Each range is finite and >= 0, or `+inf` (nothing
/// hit); NaN and negative ranges are refused.
pub fn validate_scan(header: &ScanHeader, ranges: &[f32]) -> Result<(), InvalidMessage> {
    length("count", header.count as usize, ranges.len())?;
    if ranges.len() > limits::MAX_SCAN_BEAMS {
        return Err(InvalidMessage::OutOfRange {
            field: "count",
            value: ranges.len() as f64,
            min: 0.0,
            max: limits::MAX_SCAN_BEAMS as f64,
        });
    }
    pose(["pose.x", "pose.y", "pose.yaw"], &header.pose)?;
    finite("angle_min", header.angle_min as f64)?;
    finite("angle_increment", header.angle_increment as f64)?;
    within("range_min", header.range_min as f64, 0.0, f32::MAX as f64)?;
    within(
        "range_max",
        header.range_max as f64,
        header.range_min as f64,
        f32::MAX as f64,
    )?;
    for &r in ranges {
        if r.is_nan() || r < 0.0 {
            return Err(InvalidMessage::OutOfRange {
                field: "ranges[i]",
                value: r as f64,
                min: 0.0,
                max: f64::INFINITY,
            });
        }
    }
    Ok(())
}

/// Checks a plan header against its points.
pub fn validate_plan(header: &PlanHeader, poses: &[Pose2D]) -> Result<(), InvalidMessage> {
    length("count", header.count as usize, poses.len())?;
    plan_points(header, poses)
}

/// Checks a `raw_plan` message: as a plan, but the slice holds the `raw_count` points of the
/// search before optimisation.
pub fn validate_raw_plan(header: &PlanHeader, poses: &[Pose2D]) -> Result<(), InvalidMessage> {
    length("raw_count", header.raw_count as usize, poses.len())?;
    plan_points(header, poses)
}

/// What a plan and a raw plan share: the point limit, the status, finite lengths and poses.
fn plan_points(header: &PlanHeader, poses: &[Pose2D]) -> Result<(), InvalidMessage> {
    if poses.len() > limits::MAX_PLAN_POINTS {
        return Err(InvalidMessage::OutOfRange {
            field: "count",
            value: poses.len() as f64,
            min: 0.0,
            max: limits::MAX_PLAN_POINTS as f64,
        });
    }
    let status = PlanStatus::from_wire(header.status).ok_or(InvalidMessage::BadEnum {
        field: "status",
        value: header.status,
    })?;
    if status == PlanStatus::Valid && poses.is_empty() {
        return Err(InvalidMessage::LengthMismatch {
            field: "count (a valid plan has at least one point)",
            header: 1,
            slice: 0,
        });
    }
    finite("length_m", header.length_m)?;
    finite("raw_length_m", header.raw_length_m)?;
    for p in poses {
        pose(["poses[i].x", "poses[i].y", "poses[i].yaw"], p)?;
    }
    Ok(())
}

/// Checks a `trajectories` message: the count, a finite pose, positive times, finite
/// velocities and scores, a chosen index within the slice (or none).
pub fn validate_trajectories(
    header: &TrajectoriesHeader,
    rollouts: &[Rollout],
) -> Result<(), InvalidMessage> {
    length("count", header.count as usize, rollouts.len())?;
    pose(["pose.x", "pose.y", "pose.yaw"], &header.pose)?;
    for (field, value) in [
        ("predict_time", header.predict_time),
        ("sim_step", header.sim_step),
    ] {
        within(field, value, f64::MIN_POSITIVE, 60.0)?;
    }
    if header.chosen != u32::MAX && header.chosen as usize >= rollouts.len() {
        return Err(InvalidMessage::OutOfRange {
            field: "chosen",
            value: header.chosen as f64,
            min: 0.0,
            max: rollouts.len() as f64,
        });
    }
    for r in rollouts {
        finite("rollouts[i].v", r.v)?;
        finite("rollouts[i].w", r.w)?;
        finite("rollouts[i].score", r.score)?;
    }
    Ok(())
}

/// Checks an `obstacles` header against its obstacles: the count, finite positions within
/// the coordinate limit, finite velocities, a radius and a tracked time >= 0.
pub fn validate_obstacles(
    header: &ObstaclesHeader,
    obstacles: &[TrackedObstacle],
) -> Result<(), InvalidMessage> {
    length("count", header.count as usize, obstacles.len())?;
    if obstacles.len() > limits::MAX_OBSTACLES {
        return Err(InvalidMessage::OutOfRange {
            field: "count",
            value: obstacles.len() as f64,
            min: 0.0,
            max: limits::MAX_OBSTACLES as f64,
        });
    }
    let (m, v) = (limits::MAX_COORDINATE, limits::MAX_OBSTACLE_SPEED);
    for o in obstacles {
        within("obstacles[i].x", o.x, -m, m)?;
        within("obstacles[i].y", o.y, -m, m)?;
        within("obstacles[i].v_x", o.v_x, -v, v)?;
        within("obstacles[i].v_y", o.v_y, -v, v)?;
        within("obstacles[i].radius", o.radius, 0.0, m)?;
        within("obstacles[i].tracked_s", o.tracked_s, 0.0, f64::MAX)?;
    }
    Ok(())
}

/// The velocity and acceleration limits a base enforces on commands (Table III by default).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TwistLimits {
    /// Largest |v_x| accepted [m/s].
    pub max_v_x: f64,
    /// Largest |v_y| accepted [m/s] (0 for a differential drive).
    pub max_v_y: f64,
    /// Largest |w| accepted [rad/s].
    pub max_w: f64,
}

impl TwistLimits {
    /// `Ok` when the twist is finite and within the limits (with a small tolerance for
    /// rounding, 1e-9).
    pub fn check(&self, t: &Twist2D) -> Result<(), InvalidMessage> {
        const EPS: f64 = 1e-9;
        within("twist.v_x", t.v_x, -self.max_v_x - EPS, self.max_v_x + EPS)?;
        within("twist.v_y", t.v_y, -self.max_v_y - EPS, self.max_v_y + EPS)?;
        within("twist.w", t.w, -self.max_w - EPS, self.max_w + EPS)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(w: u32, h: u32) -> GridHeader {
        GridHeader {
            width: w,
            height: h,
            resolution: 0.05,
            ..GridHeader::default()
        }
    }

    #[test]
    fn grid_header_must_match_cells() {
        assert!(validate_grid(&grid(3, 2), &[0; 6]).is_ok());
        assert_eq!(
            validate_grid(&grid(3, 2), &[0; 5]),
            Err(InvalidMessage::LengthMismatch {
                field: "width * height",
                header: 6,
                slice: 5
            })
        );
        assert!(validate_grid(&grid(0, 2), &[]).is_err());
    }

    #[test]
    fn grid_rejects_bad_resolution_origin_and_cells() {
        let mut h = grid(2, 1);
        h.resolution = -0.05;
        assert!(validate_grid(&h, &[0, 0]).is_err());
        h.resolution = f64::NAN;
        assert!(validate_grid(&h, &[0, 0]).is_err());
        let mut h = grid(2, 1);
        h.origin.yaw = f64::INFINITY;
        assert!(validate_grid(&h, &[0, 0]).is_err());
        let err = validate_grid(&grid(2, 1), &[0, 101]).unwrap_err();
        assert_eq!(
            err,
            InvalidMessage::BadCell {
                index: 1,
                value: 101
            }
        );
        assert!(validate_grid(&grid(2, 1), &[-1, 100]).is_ok());
    }

    #[test]
    fn scan_ranges_allow_inf_but_not_nan_or_negative() {
        let h = ScanHeader {
            count: 3,
            angle_increment: 0.1,
            range_min: 0.05,
            range_max: 30.0,
            ..ScanHeader::default()
        };
        assert!(validate_scan(&h, &[1.0, f32::INFINITY, 0.0]).is_ok());
        assert!(validate_scan(&h, &[1.0, f32::NAN, 0.0]).is_err());
        assert!(validate_scan(&h, &[1.0, -1.0, 0.0]).is_err());
        assert!(validate_scan(&h, &[1.0, 2.0]).is_err());
        let mut bad = h;
        bad.range_max = 0.01; // below range_min
        assert!(validate_scan(&bad, &[1.0, 1.0, 1.0]).is_err());
    }

    #[test]
    fn cmd_vel_nan_and_limits() {
        let mut c = CmdVel::default();
        assert!(c.validate().is_ok());
        c.twist.w = f64::NAN;
        let msg = c.validate().unwrap_err().to_string();
        assert_eq!(msg, "twist.w must be finite, got NaN");
        let limits = TwistLimits {
            max_v_x: 1.0,
            max_v_y: 0.0,
            max_w: 0.35,
        };
        let ok = Twist2D {
            v_x: 1.0,
            v_y: 0.0,
            w: -0.35,
        };
        assert!(limits.check(&ok).is_ok());
        let fast = Twist2D { v_x: 1.5, ..ok };
        assert!(limits.check(&fast).is_err());
        let sideways = Twist2D { v_y: 0.1, ..ok };
        assert!(limits.check(&sideways).is_err());
        c.twist = Twist2D::ZERO;
        c.state = 17;
        assert!(c.validate().is_err());
    }

    #[test]
    fn a_receipt_with_its_stamps_out_of_order_is_refused() {
        let ok = CmdReceipt {
            odom_seq: 7,
            odom_stamp_ns: 100,
            receive_stamp_ns: 110,
            send_stamp_ns: 150,
            base_receive_stamp_ns: 160,
        };
        assert!(ok.validate().is_ok());
        let early = CmdReceipt {
            base_receive_stamp_ns: 140,
            ..ok
        };
        assert_eq!(
            early.validate().unwrap_err().to_string(),
            "base_receive_stamp_ns (140 ns) must not be before send_stamp_ns (150 ns)"
        );
        let unset = CmdReceipt {
            base_receive_stamp_ns: 0,
            ..ok
        };
        assert!(unset.validate().is_err());
    }

    #[test]
    fn obstacles_count_and_values() {
        let ok = TrackedObstacle {
            x: 1.0,
            y: 2.0,
            radius: 0.3,
            tracked_s: 1.5,
            ..TrackedObstacle::default()
        };
        let header = |count| ObstaclesHeader {
            count,
            ..ObstaclesHeader::default()
        };
        assert!(validate_obstacles(&header(1), &[ok]).is_ok());
        assert!(validate_obstacles(&header(2), &[ok]).is_err());
        for bad in [
            TrackedObstacle { x: f64::NAN, ..ok },
            TrackedObstacle {
                v_y: f64::INFINITY,
                ..ok
            },
            TrackedObstacle { radius: -0.1, ..ok },
            TrackedObstacle {
                tracked_s: -1.0,
                ..ok
            },
        ] {
            assert!(validate_obstacles(&header(1), &[bad]).is_err(), "{bad:?}");
        }
    }

    #[test]
    fn plan_status_and_count() {
        let h = PlanHeader {
            count: 2,
            ..PlanHeader::default()
        };
        assert!(validate_plan(&h, &[Pose2D::default(); 2]).is_ok());
        assert!(validate_plan(&h, &[Pose2D::default(); 1]).is_err());
        let empty_valid = PlanHeader::default();
        assert!(validate_plan(&empty_valid, &[]).is_err());
        let no_path = PlanHeader {
            status: PlanStatus::NoPath as u32,
            ..PlanHeader::default()
        };
        assert!(validate_plan(&no_path, &[]).is_ok());
        let bad = PlanHeader {
            status: 9,
            ..PlanHeader::default()
        };
        assert!(validate_plan(&bad, &[]).is_err());
    }

    #[test]
    fn goal_outside_coordinate_limit_is_refused() {
        let g = Goal {
            pose: Pose2D::new(2.0e6, 0.0, 0.0),
            ..Goal::default()
        };
        assert!(g.validate().is_err());
        let g = Goal {
            pose: Pose2D::new(1.0, 2.0, 0.0),
            ..Goal::default()
        };
        assert!(g.validate().is_ok());
    }
}
