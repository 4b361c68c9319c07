//! Conversions between ROS 2 messages and zeronav's, as the ROS conventions say: REP-103 for
//! frames and yaw, REP-105 for map -> odom -> base_link, REP-117 for laser readings. Pure
//! functions: every refusal says which field and why.

use crate::ros_msgs::{self, LaserScan, Odometry, Quaternion};
use shared_types::messages::{Pose2D, Twist2D};

/// Why a ROS message is refused (never forwarded).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Refusal {
    /// A field that must be finite is not.
    #[error("{field} is {value}, not a finite number")]
    NotFinite { field: &'static str, value: f64 },
    /// The orientation is not a rotation.
    #[error("{field} ({x}, {y}, {z}, {w}) is not a unit quaternion")]
    NotAQuaternion {
        field: &'static str,
        x: f64,
        y: f64,
        z: f64,
        w: f64,
    },
    /// The scan's beam count disagrees with its angles.
    #[error(
        "{count} ranges, but angle_min {angle_min}, angle_max {angle_max} and angle_increment \
         {angle_increment} make {expected} beams"
    )]
    BeamCount {
        count: usize,
        expected: f64,
        angle_min: f32,
        angle_max: f32,
        angle_increment: f32,
    },
    /// A scan field out of its range.
    #[error("{field} {value}: {why}")]
    ScanField {
        field: &'static str,
        value: f32,
        why: &'static str,
    },
}

fn finite(field: &'static str, value: f64) -> Result<f64, Refusal> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(Refusal::NotFinite { field, value })
    }
}

/// How far a quaternion's norm may be from 1 and still be read as a rotation (ROS drivers
/// publish single-precision quaternions, normalised to about 1e-7).
const QUATERNION_NORM_TOLERANCE: f64 = 1e-3;

/// The yaw of an orientation about z (REP-103: counter-clockwise from x), for a rotation
/// given as a unit quaternion; `None` when it is not one.
pub fn yaw_of(q: &Quaternion) -> Option<f64> {
    let norm = (q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w).sqrt();
    if !norm.is_finite() || (norm - 1.0).abs() > QUATERNION_NORM_TOLERANCE {
        return None;
    }
    let (x, y, z, w) = (q.x / norm, q.y / norm, q.z / norm, q.w / norm);
    Some((2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z)))
}

/// The rotation by `yaw` about z.
pub fn quaternion_of_yaw(yaw: f64) -> Quaternion {
    let (s, c) = (0.5 * yaw).sin_cos();
    Quaternion {
        x: 0.0,
        y: 0.0,
        z: s,
        w: c,
    }
}

pub use shared_types::geometry::compose;

/// An angle in (-pi, pi].
pub fn wrap(a: f64) -> f64 {
    let w = a.rem_euclid(std::f64::consts::TAU);
    if w > std::f64::consts::PI {
        w - std::f64::consts::TAU
    } else {
        w
    }
}

/// Where a unicycle at `pose` moving with the body-frame `twist` is `dt` seconds later
/// (earlier for a negative `dt`): the exact arc, as eq. 4 integrates it.
pub fn advance(pose: Pose2D, twist: Twist2D, dt: f64) -> Pose2D {
    let dyaw = twist.w * dt;
    // the chord of the arc, in the frame of `pose`
    let (dx, dy) = if dyaw.abs() < 1e-9 {
        (twist.v_x * dt, twist.v_y * dt)
    } else {
        let r = twist.v_x / twist.w;
        let ry = twist.v_y / twist.w;
        (
            r * dyaw.sin() - ry * (1.0 - dyaw.cos()),
            r * (1.0 - dyaw.cos()) + ry * dyaw.sin(),
        )
    };
    compose(pose, Pose2D::new(dx, dy, dyaw))
}

/// A ROS odometry message in the map frame: its pose (in the odometry's frame) composed with
/// the map -> odom transform, and its twist (base_link frame, so unchanged).
pub fn odometry_in_map(odom: &Odometry, map_to_odom: Pose2D) -> Result<(Pose2D, Twist2D), Refusal> {
    let p = &odom.pose.pose;
    let x = finite("pose.position.x", p.position.x)?;
    let y = finite("pose.position.y", p.position.y)?;
    let q = p.orientation;
    let yaw = yaw_of(&q).ok_or(Refusal::NotAQuaternion {
        field: "pose.orientation",
        x: q.x,
        y: q.y,
        z: q.z,
        w: q.w,
    })?;
    let t = &odom.twist.twist;
    let twist = Twist2D {
        v_x: finite("twist.linear.x", t.linear.x)?,
        v_y: finite("twist.linear.y", t.linear.y)?,
        w: finite("twist.angular.z", t.angular.z)?,
    };
    Ok((compose(map_to_odom, Pose2D::new(x, y, yaw)), twist))
}

/// The map -> odom transform in one of `/tf`'s transforms, with its stamp \[ns\]: `None`
/// when it is another frame's (a robot's `/tf` carries odom -> base_link and the rest too).
/// Frame names compare without a leading `/` (tf2 drops it).
pub fn map_to_odom_of(
    t: &ros_msgs::TransformStamped,
    map_frame: &str,
    odom_frame: &str,
) -> Option<Result<(i64, Pose2D), Refusal>> {
    let bare = |f: &str| f.trim_start_matches('/').to_string();
    if bare(&t.header.frame_id) != bare(map_frame) || bare(&t.child_frame_id) != bare(odom_frame) {
        return None;
    }
    Some((|| {
        let v = &t.transform.translation;
        let x = finite("transform.translation.x", v.x)?;
        let y = finite("transform.translation.y", v.y)?;
        let q = t.transform.rotation;
        let yaw = yaw_of(&q).ok_or(Refusal::NotAQuaternion {
            field: "transform.rotation",
            x: q.x,
            y: q.y,
            z: q.z,
            w: q.w,
        })?;
        Ok((t.header.stamp.to_nanos(), Pose2D::new(x, y, yaw)))
    })())
}

/// A scan as zeronav's contract has it: the laser at the robot's centre, uniform beams,
/// every range finite or `+inf` for no return.
#[derive(Debug, Clone, PartialEq)]
pub struct CentredScan {
    /// Angle of beam 0 in base_link \[rad\].
    pub angle_min: f32,
    /// Angle between beams \[rad\] (negative for a laser that scans clockwise).
    pub angle_increment: f32,
    /// Nearest reading kept, from the centre \[m\].
    pub range_min: f32,
    /// Farthest reading kept, from the centre \[m\].
    pub range_max: f32,
    /// The ranges from the centre \[m\].
    pub ranges: Vec<f32>,
    /// Readings that were NaN (REP-117: invalid), dropped.
    pub invalid: usize,
    /// Readings outside `[range_min, range_max]`, +inf and -inf among them (REP-117: no
    /// return), dropped.
    pub no_return: usize,
}

/// The beam count a scan's angles make: `(angle_max - angle_min) / angle_increment + 1`.
fn beams_of_angles(scan: &LaserScan) -> f64 {
    (f64::from(scan.angle_max) - f64::from(scan.angle_min)) / f64::from(scan.angle_increment) + 1.0
}

/// How far a scan's beam count may be from what its angles make: drivers compute
/// `angle_max` in single precision, so the last beam may be a fraction of an increment off.
const BEAM_COUNT_TOLERANCE: f64 = 0.5;

/// Checks a ROS laser scan: finite angles, a non-zero increment, `0 <= range_min < range_max`,
/// and as many ranges as its angles make.
pub fn check_scan(scan: &LaserScan) -> Result<(), Refusal> {
    for (field, value) in [
        ("angle_min", scan.angle_min),
        ("angle_max", scan.angle_max),
        ("angle_increment", scan.angle_increment),
        ("range_min", scan.range_min),
        ("range_max", scan.range_max),
    ] {
        finite(field, f64::from(value))?;
    }
    if scan.angle_increment == 0.0 {
        return Err(Refusal::ScanField {
            field: "angle_increment",
            value: 0.0,
            why: "must not be 0",
        });
    }
    if !(scan.range_min >= 0.0 && scan.range_min < scan.range_max) {
        return Err(Refusal::ScanField {
            field: "range_min",
            value: scan.range_min,
            why: "must be >= 0 and below range_max",
        });
    }
    let expected = beams_of_angles(scan);
    if scan.ranges.is_empty()
        || (scan.ranges.len() as f64 - expected).abs() > BEAM_COUNT_TOLERANCE
        || scan.ranges.len() > shared_types::validate::limits::MAX_SCAN_BEAMS
    {
        return Err(Refusal::BeamCount {
            count: scan.ranges.len(),
            expected,
            angle_min: scan.angle_min,
            angle_max: scan.angle_max,
            angle_increment: scan.angle_increment,
        });
    }
    Ok(())
}

/// A ROS laser scan, taken by a laser mounted at `laser` in base_link, as the robot's centre
/// would have seen it (REP-117 readings: NaN invalid, outside `[range_min, range_max]` no
/// return; both become `+inf`).
///
/// With the laser at the centre the beams are the laser's, turned by its yaw. Off the centre,
/// each reading's point is re-expressed from the centre and lands in the nearest of as many
/// uniform beams as the laser has (the nearest point when two land in one); beams no point
/// lands in have no return.
pub fn centre_scan(scan: &LaserScan, laser: Pose2D) -> Result<CentredScan, Refusal> {
    check_scan(scan)?;
    let (mut invalid, mut no_return) = (0, 0);
    let readings: Vec<Option<f32>> = scan
        .ranges
        .iter()
        .map(|&r| {
            if r.is_nan() {
                invalid += 1;
                None
            } else if r < scan.range_min || r > scan.range_max {
                no_return += 1;
                None
            } else {
                Some(r)
            }
        })
        .collect();
    let angle_min = (f64::from(scan.angle_min) + laser.yaw) as f32;
    let increment = scan.angle_increment;
    let count = readings.len();
    let mut out = CentredScan {
        angle_min,
        angle_increment: increment,
        range_min: scan.range_min,
        range_max: scan.range_max,
        ranges: vec![f32::INFINITY; count],
        invalid,
        no_return,
    };
    let offset = laser.x.hypot(laser.y);
    if offset == 0.0 {
        for (out, r) in out.ranges.iter_mut().zip(&readings) {
            if let Some(r) = r {
                *out = *r;
            }
        }
        return Ok(out);
    }
    // off the centre: from the centre, readings range from range_min - offset (at best 0)
    // to range_max + offset
    out.range_min = (f64::from(scan.range_min) - offset).max(0.0) as f32;
    out.range_max = (f64::from(scan.range_max) + offset) as f32;
    let span = f64::from(increment) * count as f64;
    let full_circle = (span.abs() - std::f64::consts::TAU).abs() < f64::from(increment.abs());
    for (i, r) in readings.iter().enumerate() {
        let Some(r) = r else { continue };
        let beam = f64::from(scan.angle_min) + i as f64 * f64::from(increment);
        let point = compose(
            laser,
            Pose2D::new(f64::from(*r) * beam.cos(), f64::from(*r) * beam.sin(), 0.0),
        );
        let range = point.x.hypot(point.y) as f32;
        let angle = point.y.atan2(point.x);
        // the nearest output beam: its angle from angle_min in the scan's direction, in
        // [0, 2 pi), in increments; just short of a full turn is beam 0 again
        let step = f64::from(increment.abs());
        let from_min = ((angle - f64::from(angle_min)) * f64::from(increment.signum()))
            .rem_euclid(std::f64::consts::TAU);
        let mut k = (from_min / step).round();
        if from_min > std::f64::consts::TAU - 0.5 * step {
            k = 0.0;
        }
        if full_circle {
            k = k.rem_euclid(count as f64);
        }
        if k >= count as f64 {
            continue; // seen from the centre, outside the scan's field of view
        }
        let slot = &mut out.ranges[k as usize];
        *slot = slot.min(range);
    }
    Ok(out)
}

/// The ROS pose of a zeronav one (z = 0).
pub fn ros_pose(p: Pose2D) -> ros_msgs::Pose {
    ros_msgs::Pose {
        position: ros_msgs::Vector3 {
            x: p.x,
            y: p.y,
            z: 0.0,
        },
        orientation: quaternion_of_yaw(p.yaw),
    }
}

/// The ROS twist of a zeronav command.
pub fn ros_twist(t: Twist2D) -> ros_msgs::Twist {
    ros_msgs::Twist {
        linear: ros_msgs::Vector3 {
            x: t.v_x,
            y: t.v_y,
            z: 0.0,
        },
        angular: ros_msgs::Vector3 {
            x: 0.0,
            y: 0.0,
            z: t.w,
        },
    }
}

/// A zeronav occupancy value (-1 unknown, 0..=100) as ROS has it: the same scale, so only
/// out-of-range values need mapping (to unknown).
pub fn ros_occupancy(cell: i8) -> i8 {
    if (0..=100).contains(&cell) {
        cell
    } else {
        -1
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ros_msgs::{Header, PoseWithCovariance, Twist, TwistWithCovariance, Vector3};
    use std::f64::consts::{PI, TAU};

    fn transform(parent: &str, child: &str, x: f64, q: Quaternion) -> ros_msgs::TransformStamped {
        ros_msgs::TransformStamped {
            header: Header {
                stamp: ros_msgs::Time::from_nanos(1_500_000_000),
                frame_id: parent.into(),
            },
            child_frame_id: child.into(),
            transform: ros_msgs::Transform {
                translation: Vector3 { x, y: -1.0, z: 0.0 },
                rotation: q,
            },
        }
    }

    #[test]
    fn map_to_odom_is_read_from_its_own_transform_only_and_checked() {
        let q = quaternion_of_yaw(0.5);
        let (stamp, t) = map_to_odom_of(&transform("map", "odom", 2.0, q), "map", "odom")
            .unwrap()
            .unwrap();
        assert_eq!(stamp, 1_500_000_000);
        assert!((t.x - 2.0).abs() < 1e-12 && (t.y + 1.0).abs() < 1e-12);
        assert!((t.yaw - 0.5).abs() < 1e-12);
        // tf2's leading slash is the same frame
        assert!(map_to_odom_of(&transform("/map", "odom", 2.0, q), "map", "odom").is_some());
        // another frame's transform is none of the bridge's business
        assert!(map_to_odom_of(&transform("odom", "base_link", 2.0, q), "map", "odom").is_none());
        assert!(matches!(
            map_to_odom_of(&transform("map", "odom", f64::NAN, q), "map", "odom"),
            Some(Err(Refusal::NotFinite {
                field: "transform.translation.x",
                ..
            }))
        ));
        let not_a_rotation = Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 0.0,
        };
        assert!(matches!(
            map_to_odom_of(
                &transform("map", "odom", 2.0, not_a_rotation),
                "map",
                "odom"
            ),
            Some(Err(Refusal::NotAQuaternion {
                field: "transform.rotation",
                ..
            }))
        ));
    }

    fn odometry(x: f64, y: f64, q: Quaternion, v: f64, w: f64) -> Odometry {
        Odometry {
            header: Header::default(),
            child_frame_id: "base_link".into(),
            pose: PoseWithCovariance {
                pose: ros_msgs::Pose {
                    position: Vector3 { x, y, z: 0.0 },
                    orientation: q,
                },
                covariance: [[0.0; 6]; 6],
            },
            twist: TwistWithCovariance {
                twist: Twist {
                    linear: Vector3 {
                        x: v,
                        y: 0.0,
                        z: 0.0,
                    },
                    angular: Vector3 {
                        x: 0.0,
                        y: 0.0,
                        z: w,
                    },
                },
                covariance: [[0.0; 6]; 6],
            },
        }
    }

    /// A 360-degree (or narrower) scan of `count` beams from `angle_min`, every range `r`.
    fn scan(count: usize, angle_min: f32, fov: f32, r: impl Fn(usize) -> f32) -> LaserScan {
        let increment = fov / count as f32;
        LaserScan {
            angle_min,
            angle_max: angle_min + increment * (count - 1) as f32,
            angle_increment: increment,
            range_min: 0.1,
            range_max: 20.0,
            ranges: (0..count).map(r).collect(),
            ..LaserScan::default()
        }
    }

    fn close(a: f64, b: f64, tol: f64) -> bool {
        wrap(a - b).abs() <= tol
    }

    #[test]
    fn quaternions_all_around_the_circle_give_their_yaw() {
        for k in -36..=36 {
            let yaw = f64::from(k) * 10f64.to_radians();
            let q = quaternion_of_yaw(yaw);
            assert!(close(yaw_of(&q).unwrap(), yaw, 1e-12), "{yaw}");
            // the same rotation with the opposite sign, and single-precision rounding
            let neg = Quaternion {
                x: -q.x,
                y: -q.y,
                z: -q.z,
                w: -q.w,
            };
            assert!(close(yaw_of(&neg).unwrap(), yaw, 1e-12), "-q at {yaw}");
            let f32q = Quaternion {
                x: 0.0,
                y: 0.0,
                z: f64::from(q.z as f32),
                w: f64::from(q.w as f32),
            };
            assert!(close(yaw_of(&f32q).unwrap(), yaw, 1e-6), "f32 at {yaw}");
        }
        // a robot tilted 5 degrees about x (a ramp) still has its heading
        let (yaw, roll) = (1.0f64, 5f64.to_radians());
        let (cy, sy, cr, sr) = (
            (yaw / 2.0).cos(),
            (yaw / 2.0).sin(),
            (roll / 2.0).cos(),
            (roll / 2.0).sin(),
        );
        let tilted = Quaternion {
            x: cy * sr,
            y: sy * sr,
            z: sy * cr,
            w: cy * cr,
        };
        assert!(close(yaw_of(&tilted).unwrap(), yaw, 1e-9));
        for bad in [
            Quaternion {
                x: 0.0,
                y: 0.0,
                z: 0.0,
                w: 0.0,
            },
            Quaternion {
                x: f64::NAN,
                y: 0.0,
                z: 0.0,
                w: 1.0,
            },
            Quaternion {
                x: 0.0,
                y: 0.0,
                z: 0.5,
                w: 0.5,
            },
        ] {
            assert_eq!(yaw_of(&bad), None, "{bad:?}");
        }
    }

    #[test]
    fn odometry_in_an_odom_frame_offset_from_the_map_lands_where_the_robot_is() {
        // odom's origin at (1, -2) on the map, turned 90 degrees: odometry (3, 1) facing +x
        // is the map's (0, 1) facing +y
        let map_to_odom = Pose2D::new(1.0, -2.0, PI / 2.0);
        let o = odometry(3.0, 1.0, quaternion_of_yaw(0.0), 0.5, 0.1);
        let (pose, twist) = odometry_in_map(&o, map_to_odom).unwrap();
        assert!(
            (pose.x - 0.0).abs() < 1e-12 && (pose.y - 1.0).abs() < 1e-12,
            "{pose:?}"
        );
        assert!(close(pose.yaw, PI / 2.0, 1e-12));
        // the twist is in base_link: no frame change
        assert_eq!((twist.v_x, twist.w), (0.5, 0.1));
        // a zero offset is the identity
        let (same, _) = odometry_in_map(&o, Pose2D::new(0.0, 0.0, 0.0)).unwrap();
        assert_eq!((same.x, same.y), (3.0, 1.0));
    }

    #[test]
    fn odometry_that_is_not_a_pose_is_refused_with_the_field() {
        let nan = odometry(f64::NAN, 0.0, Quaternion::IDENTITY, 0.0, 0.0);
        let e = odometry_in_map(&nan, Pose2D::default()).unwrap_err();
        assert!(e.to_string().contains("pose.position.x"), "{e}");
        let zero_q = odometry(
            1.0,
            0.0,
            Quaternion {
                x: 0.0,
                y: 0.0,
                z: 0.0,
                w: 0.0,
            },
            0.0,
            0.0,
        );
        assert!(matches!(
            odometry_in_map(&zero_q, Pose2D::default()),
            Err(Refusal::NotAQuaternion { .. })
        ));
        let inf_w = odometry(1.0, 0.0, Quaternion::IDENTITY, 0.0, f64::INFINITY);
        let e = odometry_in_map(&inf_w, Pose2D::default()).unwrap_err();
        assert!(e.to_string().contains("twist.angular.z"), "{e}");
    }

    #[test]
    fn readings_follow_rep_117_nan_invalid_and_out_of_range_no_return() {
        let values = [
            f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            0.05,
            25.0,
            0.1,
            20.0,
            3.5,
        ];
        let s = scan(values.len(), 0.0, std::f32::consts::PI, |i| values[i]);
        let c = centre_scan(&s, Pose2D::default()).unwrap();
        let inf = f32::INFINITY;
        assert_eq!(c.ranges, [inf, inf, inf, inf, inf, 0.1, 20.0, 3.5]);
        assert_eq!((c.invalid, c.no_return), (1, 4));
        assert!(c.ranges.iter().all(|r| !r.is_nan() && *r >= 0.0));
    }

    #[test]
    fn scans_of_any_beam_count_keep_their_beams_and_angles() {
        for (count, fov) in [
            (180, PI as f32),
            (360, TAU as f32),
            (1081, 270f32.to_radians()),
        ] {
            let angle_min = -fov / 2.0;
            let s = scan(count, angle_min, fov, |i| 1.0 + i as f32 * 0.001);
            let c = centre_scan(&s, Pose2D::default()).unwrap();
            assert_eq!(c.ranges.len(), count);
            assert_eq!(c.ranges, s.ranges);
            assert_eq!(
                (c.angle_min, c.angle_increment),
                (angle_min, s.angle_increment)
            );
            // a laser mounted turned by 90 degrees: the same beams, turned
            let turned = centre_scan(&s, Pose2D::new(0.0, 0.0, PI / 2.0)).unwrap();
            assert!((f64::from(turned.angle_min) - (f64::from(angle_min) + PI / 2.0)).abs() < 1e-6);
            assert_eq!(turned.ranges, s.ranges);
        }
    }

    #[test]
    fn a_beam_count_that_disagrees_with_the_angles_is_refused() {
        let mut s = scan(360, 0.0, TAU as f32, |_| 1.0);
        s.ranges.truncate(300);
        let e = centre_scan(&s, Pose2D::default()).unwrap_err();
        assert!(matches!(e, Refusal::BeamCount { count: 300, .. }), "{e}");
        let mut s = scan(360, 0.0, TAU as f32, |_| 1.0);
        s.angle_increment = 0.0;
        assert!(centre_scan(&s, Pose2D::default()).is_err());
        let mut s = scan(360, 0.0, TAU as f32, |_| 1.0);
        s.range_min = 30.0;
        assert!(centre_scan(&s, Pose2D::default()).is_err());
    }

    #[test]
    fn a_laser_mounted_forward_is_reprojected_to_the_centre() {
        // a wall at x = 2 in base_link, seen by a 1081-beam laser 0.1 m forward: from the
        // laser, beam angle a meets the wall at (2 - 0.1) / cos a
        let fov = 270f32.to_radians();
        let count = 1081;
        let s = scan(count, -fov / 2.0, fov, |i| {
            let a = f64::from(-fov / 2.0) + i as f64 * f64::from(fov / count as f32);
            if a.cos() > 0.3 {
                (1.9 / a.cos()) as f32
            } else {
                f32::INFINITY
            }
        });
        let c = centre_scan(&s, Pose2D::new(0.1, 0.0, 0.0)).unwrap();
        assert_eq!(c.ranges.len(), count);
        let mut checked = 0;
        for (i, &r) in c.ranges.iter().enumerate() {
            if !r.is_finite() {
                continue;
            }
            // every point is on the wall, seen from the centre
            let a = f64::from(c.angle_min) + i as f64 * f64::from(c.angle_increment);
            let x = f64::from(r) * a.cos();
            // the beam's angle is the nearest of the grid: off by at most half an increment
            let slack = f64::from(r) * f64::from(c.angle_increment) * 0.5 * a.sin().abs() + 1e-4;
            assert!((x - 2.0).abs() <= slack, "beam {i}: x {x}, r {r}");
            checked += 1;
        }
        // the laser sees the wall over +-72.5 degrees (581 beams); from the centre the same
        // points span +-71.6 degrees
        assert!(checked > 550, "{checked} beams saw the wall");
        // straight ahead the range is the laser's plus its offset
        let ahead = c.ranges[count / 2];
        assert!((ahead - 2.0).abs() < 1e-5, "{ahead}");
        assert!(c.range_max >= s.range_max + 0.1 - 1e-6);
    }

    #[test]
    fn advancing_an_arc_and_back_returns_to_the_start() {
        let p = Pose2D::new(1.0, 2.0, 0.3);
        let t = Twist2D {
            v_x: 0.8,
            v_y: 0.0,
            w: 0.4,
        };
        let there = advance(p, t, 0.5);
        let back = advance(there, t, -0.5);
        assert!((back.x - p.x).abs() < 1e-12 && (back.y - p.y).abs() < 1e-12);
        // a straight line
        let s = advance(
            Pose2D::new(0.0, 0.0, 0.0),
            Twist2D {
                v_x: 1.0,
                v_y: 0.0,
                w: 0.0,
            },
            2.0,
        );
        assert!((s.x - 2.0).abs() < 1e-12 && s.y.abs() < 1e-12);
        // a half circle of radius 1: v = 1, w = 1 for pi seconds ends at (0, 2) facing back
        let h = advance(
            Pose2D::new(0.0, 0.0, 0.0),
            Twist2D {
                v_x: 1.0,
                v_y: 0.0,
                w: 1.0,
            },
            PI,
        );
        assert!(
            h.x.abs() < 1e-9 && (h.y - 2.0).abs() < 1e-9 && close(h.yaw, PI, 1e-9),
            "{h:?}"
        );
    }
}
