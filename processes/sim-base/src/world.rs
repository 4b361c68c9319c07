//! The simulated world: the static map plus a scenario's extra obstacles, static ones the
//! planner's map does not show and moving ones (circles or axis-aligned boxes with a start and
//! a velocity, or waypoints at a speed).

use serde::{Deserialize, Serialize};
use shared_types::config::{self, ConfigError};
use shared_types::footprint::Footprint;
use shared_types::grid::OccupancyGrid;
use shared_types::messages::Pose2D;

/// An obstacle's shape kind, as a scenario names it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ShapeKind {
    /// A disc (`radius`).
    Circle,
    /// An axis-aligned box (`size`).
    Box,
}

/// An obstacle's geometry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// A disc of `radius` \[m\].
    Circle {
        /// Radius \[m\].
        radius: f64,
    },
    /// An axis-aligned box of `size` = [width, height] \[m\].
    Box {
        /// Full width and height \[m\].
        size: [f64; 2],
    },
}

/// An obstacle of a scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleSpec {
    /// `circle` (with `radius`) or `box` (with `size`).
    pub shape: ShapeKind,
    /// Circle radius \[m\].
    #[serde(default)]
    pub radius: f64,
    /// Box width and height \[m\].
    #[serde(default)]
    pub size: [f64; 2],
    /// Centre at time 0 \[m\].
    pub start: [f64; 2],
    /// Constant velocity [m/s]; absent with no waypoints: the obstacle is static.
    #[serde(default)]
    pub velocity: Option<[f64; 2]>,
    /// Points visited in turn after `start`, at `speed`; it stops at the last.
    #[serde(default)]
    pub waypoints: Vec<[f64; 2]>,
    /// Speed along the waypoints [m/s].
    #[serde(default)]
    pub speed: f64,
    /// Seconds before it starts moving. Default 0.
    #[serde(default)]
    pub delay: f64,
    /// Simulated second at which it is taken away (it is gone from then on: nothing sees or
    /// touches it). Default: never.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub until: Option<f64>,
}

impl ObstacleSpec {
    /// A static or moving circle.
    pub fn circle(radius: f64, start: [f64; 2], velocity: Option<[f64; 2]>) -> Self {
        ObstacleSpec {
            shape: ShapeKind::Circle,
            radius,
            size: [0.0, 0.0],
            start,
            velocity,
            waypoints: Vec::new(),
            speed: 0.0,
            delay: 0.0,
            until: None,
        }
    }

    /// True when it is in the world at simulated time `t` \[s\] (not yet taken away).
    pub fn present(&self, t: f64) -> bool {
        self.until.is_none_or(|u| t < u)
    }

    /// Its geometry.
    pub fn geometry(&self) -> Shape {
        match self.shape {
            ShapeKind::Circle => Shape::Circle {
                radius: self.radius,
            },
            ShapeKind::Box => Shape::Box { size: self.size },
        }
    }

    /// True when it ever moves.
    pub fn moves(&self) -> bool {
        self.velocity.is_some_and(|v| v != [0.0, 0.0])
            || (!self.waypoints.is_empty() && self.speed > 0.0)
    }

    /// Checks the numbers; the error names the field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        match self.geometry() {
            Shape::Circle { radius } => config::positive(&[("radius", radius)])?,
            Shape::Box { size } if !(finite(&size) && size.iter().all(|&s| s > 0.0)) => {
                return Err(ConfigError::out_of_range(
                    "size",
                    "two numbers > 0",
                    format!("{size:?}"),
                ))
            }
            Shape::Box { .. } => {}
        }
        let points = std::iter::once(("start", &self.start))
            .chain(self.waypoints.iter().map(|w| ("waypoints", w)))
            .chain(self.velocity.iter().map(|v| ("velocity", v)));
        for (field, p) in points {
            if !finite(p) {
                return Err(ConfigError::out_of_range(field, "finite", format!("{p:?}")));
            }
        }
        config::non_negative(&[("speed", self.speed), ("delay", self.delay)])?;
        if let Some(until) = self.until {
            config::non_negative(&[("until", until)])?;
        }
        if !self.waypoints.is_empty() && self.speed <= 0.0 {
            return Err(ConfigError::invalid("speed", "waypoints need a speed > 0"));
        }
        Ok(())
    }

    /// Velocity at simulated time `t` \[m/s\]: how it moved over the last millisecond before
    /// `t` (its paths are straight segments, so this is the segment's).
    pub fn velocity(&self, t: f64) -> (f64, f64) {
        const H: f64 = 1e-3;
        let (a, b) = (self.position(t - H), self.position(t));
        ((b.0 - a.0) / H, (b.1 - a.1) / H)
    }

    /// Centre at simulated time `t` \[s\].
    pub fn position(&self, t: f64) -> (f64, f64) {
        let t = (t - self.delay).max(0.0);
        let (x0, y0) = (self.start[0], self.start[1]);
        if let Some([vx, vy]) = self.velocity {
            return (x0 + vx * t, y0 + vy * t);
        }
        if self.waypoints.is_empty() || self.speed <= 0.0 {
            return (x0, y0);
        }
        let mut travel = self.speed * t;
        let mut from = (x0, y0);
        for w in &self.waypoints {
            let to = (w[0], w[1]);
            let len = (to.0 - from.0).hypot(to.1 - from.1);
            if travel <= len {
                let f = if len > 0.0 { travel / len } else { 0.0 };
                return (from.0 + (to.0 - from.0) * f, from.1 + (to.1 - from.1) * f);
            }
            travel -= len;
            from = to;
        }
        from
    }
}

/// The world: map plus obstacles.
#[derive(Debug, Clone)]
pub struct World {
    /// The static map (the planner's map is the same file).
    pub grid: OccupancyGrid,
    /// The scenario's obstacles.
    pub obstacles: Vec<ObstacleSpec>,
}

impl World {
    /// Cells with this occupancy or more (and unknown cells) are solid.
    pub const OCCUPIED: i8 = 65;

    /// True when cell (col, row) is solid; outside the map is solid.
    pub fn solid(&self, col: i64, row: i64) -> bool {
        let info = &self.grid.info;
        if col < 0 || row < 0 || col >= info.width as i64 || row >= info.height as i64 {
            return true;
        }
        let c = self.grid.cells[row as usize * info.width + col as usize];
        !(0..Self::OCCUPIED).contains(&c)
    }

    /// Distance from point (x, y) to the nearest solid cell's square within `reach` \[m\]
    /// (`reach` when none is nearer); 0 inside one.
    pub fn grid_clearance(&self, x: f64, y: f64, reach: f64) -> f64 {
        self.nearest_solid(x, y, reach).0
    }

    /// [`World::grid_clearance`], and the offset from (x, y) to the nearest point of that
    /// square (zero when none is within `reach`, or inside one) \[m\].
    pub fn nearest_solid(&self, x: f64, y: f64, reach: f64) -> (f64, (f64, f64)) {
        let info = &self.grid.info;
        let res = info.resolution;
        let (gx, gy) = info.world_to_grid(x, y);
        let (px, py) = (gx / res, gy / res);
        let k = (reach / res).ceil() as i64 + 1;
        let (c0, r0) = (px.floor() as i64, py.floor() as i64);
        let mut best = (reach / res, (0.0, 0.0));
        for r in r0 - k..=r0 + k {
            for c in c0 - k..=c0 + k {
                if !self.solid(c, r) {
                    continue;
                }
                // toward the square: positive when it lies that way
                let dx = (c as f64 - px).max(0.0) - (px - (c as f64 + 1.0)).max(0.0);
                let dy = (r as f64 - py).max(0.0) - (py - (r as f64 + 1.0)).max(0.0);
                let d = dx.hypot(dy);
                if d < best.0 {
                    best = (d, (dx, dy));
                }
            }
        }
        // grid axes to the map's (the grid may be rotated by its origin's yaw)
        let (s, co) = info.origin.yaw.sin_cos();
        let (dx, dy) = best.1;
        (
            best.0 * res,
            ((dx * co - dy * s) * res, (dx * s + dy * co) * res),
        )
    }

    /// The offset from (x, y) to obstacle `o`'s nearest surface point at time `t` (its centre
    /// from inside it) \[m\].
    pub fn toward_obstacle(&self, o: &ObstacleSpec, t: f64, x: f64, y: f64) -> (f64, f64) {
        let (cx, cy) = o.position(t);
        match o.geometry() {
            Shape::Circle { .. } => (cx - x, cy - y),
            Shape::Box { size } => {
                let (hx, hy) = (size[0] / 2.0, size[1] / 2.0);
                let (qx, qy) = ((x - cx).clamp(-hx, hx), (y - cy).clamp(-hy, hy));
                let (ox, oy) = (cx + qx - x, cy + qy - y);
                if ox == 0.0 && oy == 0.0 {
                    (cx - x, cy - y)
                } else {
                    (ox, oy)
                }
            }
        }
    }

    /// The signed gap from the robot's `footprint` at `pose` to the nearest solid cell within
    /// `reach` of its centre (`reach` less the radius when none is that near) \[m\], and the
    /// offset from the robot's centre to that cell's point nearest the robot (zero when none
    /// is within `reach`). A round robot's gap is its centre's clearance less its radius; a
    /// polygon's is exact (parry2d), over the cells that can be nearer than its centre's
    /// nearest one.
    pub fn footprint_gap(
        &self,
        footprint: &Footprint,
        pose: Pose2D,
        reach: f64,
    ) -> (f64, (f64, f64)) {
        let (centre, toward) = self.nearest_solid(pose.x, pose.y, reach);
        if !footprint.is_polygon() {
            return (centre - footprint.inscribed_radius(), toward);
        }
        let info = &self.grid.info;
        let res = info.resolution;
        let circumscribed = footprint.circumscribed_radius();
        // the body is no farther from a cell than its centre is, so the nearest cell to the
        // body lies within the centre's clearance plus the circumscribed radius
        let window = centre.min(reach) + circumscribed;
        let (gx, gy) = info.world_to_grid(pose.x, pose.y);
        let (px, py) = (gx / res, gy / res);
        let k = (window / res).ceil() as i64 + 1;
        let (c0, r0) = (px.floor() as i64, py.floor() as i64);
        let (s, co) = info.origin.yaw.sin_cos();
        let mut best = (reach - footprint.inscribed_radius(), (0.0, 0.0));
        let mut nearest_cell = None;
        for r in r0 - k..=r0 + k {
            for c in c0 - k..=c0 + k {
                if !self.solid(c, r) {
                    continue;
                }
                // the cell's centre in the map frame
                let (u, v) = ((c as f64 + 0.5) * res, (r as f64 + 0.5) * res);
                let cell = (
                    info.origin.x + u * co - v * s,
                    info.origin.y + u * s + v * co,
                );
                // nothing of the body is nearer than the centre less the circumscribed radius
                let lower = (cell.0 - pose.x).hypot(cell.1 - pose.y)
                    - circumscribed
                    - res * std::f64::consts::FRAC_1_SQRT_2;
                if lower >= best.0 {
                    continue;
                }
                let gap = footprint.gap_to_square(pose, cell, res, info.origin.yaw);
                if gap < best.0 {
                    best.0 = gap;
                    nearest_cell = Some(cell);
                }
            }
        }
        if let Some(cell) = nearest_cell {
            let p = footprint.nearest_point_of_square(pose, cell, res, info.origin.yaw);
            best.1 = (p.0 - pose.x, p.1 - pose.y);
        }
        best
    }

    /// The signed gap from the robot's `footprint` at `pose` to obstacle `o` at time `t` \[m\]
    /// (a round robot's: the centre's distance less its radius, as [`World::obstacle_distance`]
    /// measures it).
    pub fn footprint_obstacle_gap(
        &self,
        o: &ObstacleSpec,
        t: f64,
        footprint: &Footprint,
        pose: Pose2D,
    ) -> f64 {
        if !footprint.is_polygon() {
            return self.obstacle_distance(o, t, pose.x, pose.y) - footprint.inscribed_radius();
        }
        let centre = o.position(t);
        match o.geometry() {
            Shape::Circle { radius } => footprint.gap_to_disc(pose, centre, radius),
            Shape::Box { size } => footprint.gap_to_box(pose, centre, size),
        }
    }

    /// The offset from the robot's centre to obstacle `o`'s point nearest the robot's
    /// `footprint` at `pose` at time `t` \[m\] ([`World::toward_obstacle`] for a round robot).
    pub fn toward_obstacle_from(
        &self,
        o: &ObstacleSpec,
        t: f64,
        footprint: &Footprint,
        pose: Pose2D,
    ) -> (f64, f64) {
        if !footprint.is_polygon() {
            return self.toward_obstacle(o, t, pose.x, pose.y);
        }
        let centre = o.position(t);
        let p = match o.geometry() {
            Shape::Circle { radius } => footprint.nearest_point_of_disc(pose, centre, radius),
            Shape::Box { size } => footprint.nearest_point_of_box(pose, centre, size),
        };
        (p.0 - pose.x, p.1 - pose.y)
    }

    /// Distance from (x, y) to obstacle `o`'s surface at time `t` (0 inside).
    pub fn obstacle_distance(&self, o: &ObstacleSpec, t: f64, x: f64, y: f64) -> f64 {
        let (cx, cy) = o.position(t);
        match o.geometry() {
            Shape::Circle { radius } => ((x - cx).hypot(y - cy) - radius).max(0.0),
            Shape::Box { size } => {
                let dx = ((x - cx).abs() - size[0] / 2.0).max(0.0);
                let dy = ((y - cy).abs() - size[1] / 2.0).max(0.0);
                dx.hypot(dy)
            }
        }
    }
}
