//! The header of the `map` topic.

use super::Pose2D;
use iceoryx2::prelude::ZeroCopySend;

/// Header of the `map` topic; the cells follow as an `[i8]` slice of `width * height` values.
///
/// Cells are row-major, row 0 at the origin (the bottom of a PGM image), values -1 unknown,
/// 0 free .. 100 occupied, as ROS `nav_msgs/OccupancyGrid`. Cell (c, r) is the square whose
/// lower-left corner is `origin + (c, r) * resolution` (rotated by the origin's yaw).
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("zeronav::v10::GridHeader")]
pub struct GridHeader {
    /// Increments when the map changes; a restarted map-server serving the same file starts at
    /// the same `map_id` (see below), so subscribers can tell "same map again" from "new map".
    pub seq: u64,
    /// When this map was published [ns, monotonic].
    pub stamp_ns: u64,
    /// A hash of the cells and geometry: equal for equal maps, across restarts.
    pub map_id: u64,
    /// Cell edge [m/cell], > 0.
    pub resolution: f64,
    /// The pose of cell (0, 0)'s lower-left corner in the map frame.
    pub origin: Pose2D,
    /// Cells per row (> 0).
    pub width: u32,
    /// Rows (> 0).
    pub height: u32,
}

super::layout!(GridHeader, size = 64);
