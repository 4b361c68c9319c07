//! Poses and velocities on the plane, the parts of most payloads.

use iceoryx2::prelude::ZeroCopySend;

/// A pose on the plane: position \[m\] and heading \[rad\], in the frame its message names.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("zeronav::v10::Pose2D")]
pub struct Pose2D {
    /// x \[m\].
    pub x: f64,
    /// y \[m\].
    pub y: f64,
    /// Heading \[rad\], counter-clockwise from +x.
    pub yaw: f64,
}

impl Pose2D {
    /// A pose from its parts.
    pub const fn new(x: f64, y: f64, yaw: f64) -> Self {
        Self { x, y, yaw }
    }
}

/// A velocity in the robot's body frame: v_x forward [m/s], v_y left [m/s], w yaw rate [rad/s].
///
/// A differential-drive base always has `v_y = 0`.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("zeronav::v10::Twist2D")]
pub struct Twist2D {
    /// Forward speed [m/s].
    pub v_x: f64,
    /// Sideways speed [m/s], positive to the left (holonomic bases only).
    pub v_y: f64,
    /// Yaw rate [rad/s], positive counter-clockwise.
    pub w: f64,
}

impl Twist2D {
    /// The zero twist: stand still.
    pub const ZERO: Twist2D = Twist2D {
        v_x: 0.0,
        v_y: 0.0,
        w: 0.0,
    };
}

super::layout!(Pose2D, size = 24, x @ 0, y @ 8, yaw @ 16);
super::layout!(Twist2D, size = 24, v_x @ 0, v_y @ 8, w @ 16);
