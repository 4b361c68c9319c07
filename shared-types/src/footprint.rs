//! The robot's footprint in base_link (REP-103: x forward, y left): a circle, or a simple
//! polygon (convex or concave) around the origin, and what the planners and the simulated
//! base need of it:
//! - the inscribed radius (the origin to the nearest edge: lethal for any heading) and the
//!   circumscribed one (the farthest vertex: what a turn in place sweeps), as Nav2's costmap
//!   computes them;
//! - a cover by a few discs ([`Footprint::discs`]), so that a clearance query on a distance
//!   field answers for the whole polygon at a pose with a handful of point lookups;
//! - exact signed gaps from the footprint at a pose to a map cell, a disc or an axis-aligned
//!   box (parry2d: the polygon as a compound of convex parts), for the simulated base's
//!   collisions and clearance.

use crate::config::ConfigError;
use crate::messages::Pose2D;
use parry2d::math::{Isometry, Point, Real, Vector};
use parry2d::query;
use parry2d::shape::{Ball, Compound, ConvexPolygon, Cuboid, Shape, SharedShape};

/// The most discs a cover uses.
pub const MAX_DISCS: usize = 8;

/// A disc of a footprint's cover, in base_link \[m\].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Disc {
    /// Centre x (forward).
    pub x: f64,
    /// Centre y (left).
    pub y: f64,
    /// Radius.
    pub radius: f64,
}

/// The robot's footprint.
#[derive(Clone)]
pub struct Footprint {
    /// The polygon's vertices in order (empty for a circle).
    vertices: Vec<[f64; 2]>,
    /// The circle's radius, or the polygon's inscribed radius.
    inscribed: f64,
    circumscribed: f64,
    /// The polygon as convex parts (`None` for a circle).
    shape: Option<SharedShape>,
}

impl std::fmt::Debug for Footprint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Footprint")
            .field("vertices", &self.vertices)
            .field("inscribed", &self.inscribed)
            .field("circumscribed", &self.circumscribed)
            .finish()
    }
}

impl PartialEq for Footprint {
    fn eq(&self, other: &Self) -> bool {
        self.vertices == other.vertices && self.inscribed == other.inscribed
    }
}

impl Footprint {
    /// A round robot of `radius` \[m\] (finite, >= 0).
    pub fn circle(radius: f64) -> Result<Self, ConfigError> {
        crate::config::non_negative(&[("radius", radius)])?;
        Ok(Footprint {
            vertices: Vec::new(),
            inscribed: radius,
            circumscribed: radius,
            shape: None,
        })
    }

    /// A polygon robot: `vertices` in base_link, in either winding; it must be simple (no
    /// edge crossing another), have an area, and hold the origin (the point the robot turns
    /// about) strictly inside. Errors name `field` (e.g. `robot.footprint`).
    pub fn polygon(field: &str, vertices: &[[f64; 2]]) -> Result<Self, ConfigError> {
        let bad = |reason: String| ConfigError::invalid(field, reason);
        if vertices.len() < 3 {
            return Err(bad(format!(
                "a polygon needs at least 3 vertices, got {}",
                vertices.len()
            )));
        }
        if let Some(i) = vertices
            .iter()
            .position(|v| !(v[0].is_finite() && v[1].is_finite()))
        {
            return Err(bad(format!("vertex {i} {:?} is not finite", vertices[i])));
        }
        let n = vertices.len();
        let edge = |i: usize| (vertices[i], vertices[(i + 1) % n]);
        for i in 0..n {
            let (a, b) = edge(i);
            if a == b {
                return Err(bad(format!(
                    "vertices {i} and {} are the same",
                    (i + 1) % n
                )));
            }
            for j in i + 2..n {
                // adjacent edges share a vertex (the last and the first too)
                if i == 0 && j == n - 1 {
                    continue;
                }
                let (c, d) = edge(j);
                if segments_cross(a, b, c, d) {
                    return Err(bad(format!(
                        "edges {i} and {j} cross: not a simple polygon"
                    )));
                }
            }
        }
        let area = signed_area(vertices);
        if area.abs() < 1e-9 {
            return Err(bad("the polygon has no area".to_string()));
        }
        // counter-clockwise for parry
        let mut ccw: Vec<[f64; 2]> = vertices.to_vec();
        if area < 0.0 {
            ccw.reverse();
        }
        if !contains(&ccw, [0.0, 0.0]) {
            return Err(bad(
                "the origin (base_link, the point the robot turns about) is not inside the polygon"
                    .to_string(),
            ));
        }
        let inscribed = (0..n)
            .map(|i| point_segment_distance([0.0, 0.0], edge(i).0, edge(i).1))
            .fold(f64::INFINITY, f64::min);
        if inscribed <= 1e-6 {
            return Err(bad("the origin lies on the polygon's edge".to_string()));
        }
        let circumscribed = vertices
            .iter()
            .map(|v| v[0].hypot(v[1]))
            .fold(0.0, f64::max);
        let shape = convex_parts(&ccw).ok_or_else(|| {
            bad("the polygon could not be cut into convex parts (is it simple?)".to_string())
        })?;
        Ok(Footprint {
            vertices: vertices.to_vec(),
            inscribed,
            circumscribed,
            shape: Some(shape),
        })
    }

    /// The footprint a `[robot]` table describes: its polygon when it has one, else the circle
    /// of `radius`.
    pub fn from_spec(field: &str, radius: f64, polygon: &[[f64; 2]]) -> Result<Self, ConfigError> {
        if polygon.is_empty() {
            Footprint::circle(radius)
        } else {
            Footprint::polygon(field, polygon)
        }
    }

    /// True for a polygon.
    pub fn is_polygon(&self) -> bool {
        self.shape.is_some()
    }

    /// The polygon's vertices as given (empty for a circle).
    pub fn vertices(&self) -> &[[f64; 2]] {
        &self.vertices
    }

    /// The distance from the origin to the footprint's edge \[m\]: nothing nearer the robot's
    /// centre than this can be outside it, whatever its heading.
    pub fn inscribed_radius(&self) -> f64 {
        self.inscribed
    }

    /// The farthest point of the footprint from the origin \[m\]: a turn in place sweeps the
    /// disc of this radius.
    pub fn circumscribed_radius(&self) -> f64 {
        self.circumscribed
    }

    /// Discs whose union covers the footprint, reaching at most `tolerance` \[m\] beyond its
    /// sides where [`MAX_DISCS`] allow it: one disc for a circle; for a polygon, equal slabs
    /// along its longer axis, each covered by the disc about the slab's middle that reaches
    /// its farthest corner. A clearance at each centre less its radius is then a clearance of
    /// the whole footprint (a lower bound, within `tolerance` of the exact one at the sides).
    pub fn discs(&self, tolerance: f64) -> Vec<Disc> {
        if self.vertices.is_empty() {
            return vec![Disc {
                x: 0.0,
                y: 0.0,
                radius: self.inscribed,
            }];
        }
        let (lo, hi) = bounds(&self.vertices);
        // along the longer axis u, across it v
        let along_x = hi[0] - lo[0] >= hi[1] - lo[1];
        let (u, v) = if along_x { (0, 1) } else { (1, 0) };
        let half_across = (hi[v] - lo[v]) / 2.0;
        let mid_across = (hi[v] + lo[v]) / 2.0;
        let mut best = Vec::new();
        for n in 1..=MAX_DISCS {
            let width = (hi[u] - lo[u]) / n as f64;
            let discs: Vec<Disc> = (0..n)
                .map(|i| {
                    let (a, b) = (lo[u] + i as f64 * width, lo[u] + (i + 1) as f64 * width);
                    let mut centre = [0.0; 2];
                    centre[u] = (a + b) / 2.0;
                    centre[v] = mid_across;
                    let radius = slab_reach(&self.vertices, u, (a, b), centre);
                    Disc {
                        x: centre[0],
                        y: centre[1],
                        radius,
                    }
                })
                .collect();
            let reach = discs.iter().map(|d| d.radius).fold(0.0, f64::max);
            best = discs;
            if reach - half_across <= tolerance {
                break;
            }
        }
        best
    }

    /// The footprint's outline at `pose` in the map frame, counter-clockwise (a circle as a
    /// 32-gon), for drawings.
    pub fn outline(&self, pose: Pose2D) -> Vec<(f64, f64)> {
        const CIRCLE_SIDES: usize = 32;
        let local: Vec<[f64; 2]> = if self.vertices.is_empty() {
            (0..CIRCLE_SIDES)
                .map(|i| {
                    let a = std::f64::consts::TAU * i as f64 / CIRCLE_SIDES as f64;
                    [self.inscribed * a.cos(), self.inscribed * a.sin()]
                })
                .collect()
        } else {
            self.vertices.clone()
        };
        let (s, c) = pose.yaw.sin_cos();
        local
            .iter()
            .map(|p| (pose.x + c * p[0] - s * p[1], pose.y + s * p[0] + c * p[1]))
            .collect()
    }

    /// The signed gap from the footprint at `pose` to the square cell of side `side` centred
    /// at `centre` and turned by `yaw` (a grid's cells turn with its origin) \[m\]: the
    /// distance between them, negative by the depth when they overlap.
    pub fn gap_to_square(&self, pose: Pose2D, centre: (f64, f64), side: f64, yaw: f64) -> f64 {
        let half = (side / 2.0) as Real;
        self.gap_to(pose, &Cuboid::new(Vector::new(half, half)), centre, yaw)
    }

    /// The signed gap from the footprint at `pose` to the disc of `radius` at `centre` \[m\].
    pub fn gap_to_disc(&self, pose: Pose2D, centre: (f64, f64), radius: f64) -> f64 {
        match self.shape {
            None => (pose.x - centre.0).hypot(pose.y - centre.1) - radius - self.inscribed,
            Some(_) => self.gap_to(pose, &Ball::new(radius as Real), centre, 0.0),
        }
    }

    /// The signed gap from the footprint at `pose` to the axis-aligned box of `size` (width,
    /// height) at `centre` \[m\].
    pub fn gap_to_box(&self, pose: Pose2D, centre: (f64, f64), size: [f64; 2]) -> f64 {
        let half = Vector::new((size[0] / 2.0) as Real, (size[1] / 2.0) as Real);
        self.gap_to(pose, &Cuboid::new(half), centre, 0.0)
    }

    /// The point of the shape at `centre` (turned by `yaw`) nearest the footprint at `pose`,
    /// in the map frame: where the robot touches it, for saying which way it was moving.
    pub fn nearest_point_of_square(
        &self,
        pose: Pose2D,
        centre: (f64, f64),
        side: f64,
        yaw: f64,
    ) -> (f64, f64) {
        let half = (side / 2.0) as Real;
        self.nearest_point_of(pose, &Cuboid::new(Vector::new(half, half)), centre, yaw)
    }

    /// [`Footprint::nearest_point_of_square`] for a disc.
    pub fn nearest_point_of_disc(
        &self,
        pose: Pose2D,
        centre: (f64, f64),
        radius: f64,
    ) -> (f64, f64) {
        self.nearest_point_of(pose, &Ball::new(radius as Real), centre, 0.0)
    }

    /// [`Footprint::nearest_point_of_square`] for an axis-aligned box.
    pub fn nearest_point_of_box(
        &self,
        pose: Pose2D,
        centre: (f64, f64),
        size: [f64; 2],
    ) -> (f64, f64) {
        let half = Vector::new((size[0] / 2.0) as Real, (size[1] / 2.0) as Real);
        self.nearest_point_of(pose, &Cuboid::new(half), centre, 0.0)
    }

    /// The body as parry sees it, and where the other shape is relative to the pose (parry
    /// works in f32: relative coordinates keep map-sized offsets out of its precision).
    fn relative(
        &self,
        pose: Pose2D,
        centre: (f64, f64),
        yaw: f64,
    ) -> (SharedShape, Isometry<Real>) {
        let body = self
            .shape
            .clone()
            .unwrap_or_else(|| SharedShape::ball(self.inscribed as Real));
        let (s, c) = pose.yaw.sin_cos();
        let (dx, dy) = (centre.0 - pose.x, centre.1 - pose.y);
        let local = (c * dx + s * dy, -s * dx + c * dy);
        let at = Isometry::new(
            Vector::new(local.0 as Real, local.1 as Real),
            (yaw - pose.yaw) as Real,
        );
        (body, at)
    }

    fn gap_to(&self, pose: Pose2D, other: &dyn Shape, centre: (f64, f64), yaw: f64) -> f64 {
        let (body, at) = self.relative(pose, centre, yaw);
        let identity = Isometry::identity();
        // contact() gives the signed distance when within `prediction`; beyond, distance()
        match query::contact(&identity, body.as_ref(), &at, other, 0.0) {
            Ok(Some(contact)) => contact.dist as f64,
            _ => query::distance(&identity, body.as_ref(), &at, other)
                .map(|d| d as f64)
                .unwrap_or(f64::INFINITY),
        }
    }

    fn nearest_point_of(
        &self,
        pose: Pose2D,
        other: &dyn Shape,
        centre: (f64, f64),
        yaw: f64,
    ) -> (f64, f64) {
        let (body, at) = self.relative(pose, centre, yaw);
        let identity = Isometry::identity();
        let local = match query::closest_points(&identity, body.as_ref(), &at, other, Real::MAX) {
            Ok(query::ClosestPoints::WithinMargin(_, p)) => (p.x as f64, p.y as f64),
            // overlapping: the other shape's centre
            _ => (at.translation.x as f64, at.translation.y as f64),
        };
        let (s, c) = pose.yaw.sin_cos();
        (
            pose.x + c * local.0 - s * local.1,
            pose.y + s * local.0 + c * local.1,
        )
    }
}

/// The polygon (counter-clockwise) as a compound of convex parts: ear clipping, then
/// Hertel-Mehlhorn's merge of the triangles.
fn convex_parts(ccw: &[[f64; 2]]) -> Option<SharedShape> {
    let points: Vec<Point<Real>> = ccw
        .iter()
        .map(|v| Point::new(v[0] as Real, v[1] as Real))
        .collect();
    if let Some(convex) = ConvexPolygon::from_convex_polyline(points.clone()) {
        if is_convex(ccw) {
            return Some(SharedShape::new(convex));
        }
    }
    let mesh = parry2d::shape::TriMesh::from_polygon(points.clone())?;
    let parts = parry2d::transformation::hertel_mehlhorn(&points, mesh.indices());
    let shapes: Option<Vec<(Isometry<Real>, SharedShape)>> = parts
        .into_iter()
        .map(|part| {
            ConvexPolygon::from_convex_polyline(part)
                .map(|p| (Isometry::identity(), SharedShape::new(p)))
        })
        .collect();
    let shapes = shapes?;
    if shapes.is_empty() {
        return None;
    }
    Some(SharedShape::new(Compound::new(shapes)))
}

/// The polygon's signed area (positive counter-clockwise).
fn signed_area(p: &[[f64; 2]]) -> f64 {
    let n = p.len();
    (0..n)
        .map(|i| {
            let (a, b) = (p[i], p[(i + 1) % n]);
            a[0] * b[1] - b[0] * a[1]
        })
        .sum::<f64>()
        / 2.0
}

/// True when every turn of the counter-clockwise polygon is a left turn (or straight).
fn is_convex(ccw: &[[f64; 2]]) -> bool {
    let n = ccw.len();
    (0..n).all(|i| {
        let (a, b, c) = (ccw[i], ccw[(i + 1) % n], ccw[(i + 2) % n]);
        cross(sub(b, a), sub(c, b)) >= -1e-12
    })
}

fn sub(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] - b[0], a[1] - b[1]]
}

fn cross(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

/// True when segments ab and cd share a point.
fn segments_cross(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> bool {
    let side = |p: [f64; 2], q: [f64; 2], r: [f64; 2]| cross(sub(q, p), sub(r, p));
    let (d1, d2) = (side(c, d, a), side(c, d, b));
    let (d3, d4) = (side(a, b, c), side(a, b, d));
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    let on = |p: [f64; 2], q: [f64; 2], r: [f64; 2], s: f64| {
        s == 0.0
            && r[0] >= p[0].min(q[0])
            && r[0] <= p[0].max(q[0])
            && r[1] >= p[1].min(q[1])
            && r[1] <= p[1].max(q[1])
    };
    on(c, d, a, d1) || on(c, d, b, d2) || on(a, b, c, d3) || on(a, b, d, d4)
}

/// Point in polygon by the crossing rule.
fn contains(p: &[[f64; 2]], q: [f64; 2]) -> bool {
    let n = p.len();
    let mut inside = false;
    for i in 0..n {
        let (a, b) = (p[i], p[(i + 1) % n]);
        if (a[1] > q[1]) != (b[1] > q[1]) {
            let x = a[0] + (q[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]);
            if q[0] < x {
                inside = !inside;
            }
        }
    }
    inside
}

fn point_segment_distance(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let ab = sub(b, a);
    let len2 = ab[0] * ab[0] + ab[1] * ab[1];
    let t = if len2 > 0.0 {
        ((p[0] - a[0]) * ab[0] + (p[1] - a[1]) * ab[1]) / len2
    } else {
        0.0
    }
    .clamp(0.0, 1.0);
    (p[0] - a[0] - t * ab[0]).hypot(p[1] - a[1] - t * ab[1])
}

fn bounds(p: &[[f64; 2]]) -> ([f64; 2], [f64; 2]) {
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    for v in p {
        for k in 0..2 {
            lo[k] = lo[k].min(v[k]);
            hi[k] = hi[k].max(v[k]);
        }
    }
    (lo, hi)
}

/// The farthest point from `centre` of the polygon's part with coordinate `u` in `slab`: a
/// vertex in the slab, or where an edge crosses one of its two lines.
fn slab_reach(p: &[[f64; 2]], u: usize, slab: (f64, f64), centre: [f64; 2]) -> f64 {
    let dist = |q: [f64; 2]| (q[0] - centre[0]).hypot(q[1] - centre[1]);
    let n = p.len();
    let mut reach: f64 = 0.0;
    for i in 0..n {
        let (a, b) = (p[i], p[(i + 1) % n]);
        if a[u] >= slab.0 && a[u] <= slab.1 {
            reach = reach.max(dist(a));
        }
        for line in [slab.0, slab.1] {
            if (a[u] - line) * (b[u] - line) < 0.0 {
                let t = (line - a[u]) / (b[u] - a[u]);
                reach = reach.max(dist([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]));
            }
        }
    }
    reach
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The Jackal-sized rectangle of the clutter experiment, 0.42 x 0.33 m.
    fn rectangle() -> Footprint {
        Footprint::polygon(
            "robot.footprint",
            &[
                [0.21, 0.165],
                [-0.21, 0.165],
                [-0.21, -0.165],
                [0.21, -0.165],
            ],
        )
        .unwrap()
    }

    #[test]
    fn radii_of_a_rectangle_and_a_circle() {
        let r = rectangle();
        assert!((r.inscribed_radius() - 0.165).abs() < 1e-12);
        assert!((r.circumscribed_radius() - 0.21f64.hypot(0.165)).abs() < 1e-12);
        let c = Footprint::circle(0.2).unwrap();
        assert_eq!((c.inscribed_radius(), c.circumscribed_radius()), (0.2, 0.2));
        assert_eq!(
            c.discs(0.01),
            vec![Disc {
                x: 0.0,
                y: 0.0,
                radius: 0.2
            }]
        );
    }

    #[test]
    fn bad_polygons_are_refused_naming_the_field() {
        let err = |v: &[[f64; 2]]| {
            Footprint::polygon("robot.footprint", v)
                .unwrap_err()
                .to_string()
        };
        assert!(err(&[[0.1, 0.0], [0.0, 0.1]]).contains("at least 3"));
        assert!(err(&[[1.0, 1.0], [2.0, 1.0], [2.0, 2.0]]).contains("origin"));
        // a bow tie
        let bow = err(&[[0.2, 0.2], [-0.2, -0.2], [-0.2, 0.2], [0.2, -0.2]]);
        assert!(
            bow.contains("cross") && bow.contains("robot.footprint"),
            "{bow}"
        );
        assert!(err(&[[0.2, 0.0], [f64::NAN, 0.1], [-0.1, -0.1]]).contains("finite"));
        assert!(err(&[[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]).contains("area"));
    }

    #[test]
    fn the_discs_cover_the_polygon_and_stay_near_its_sides() {
        let r = rectangle();
        let discs = r.discs(0.01);
        assert!(discs.len() > 1 && discs.len() <= MAX_DISCS);
        let reach = discs.iter().map(|d| d.radius).fold(0.0, f64::max);
        assert!(reach - 0.165 <= 0.01, "reach {reach}");
        // every point of the rectangle is in some disc
        for i in 0..=42 {
            for j in 0..=33 {
                let (x, y) = (-0.21 + 0.01 * i as f64, -0.165 + 0.01 * j as f64);
                assert!(
                    discs
                        .iter()
                        .any(|d| (x - d.x).hypot(y - d.y) <= d.radius + 1e-9),
                    "({x}, {y}) uncovered"
                );
            }
        }
    }

    #[test]
    fn gaps_are_exact_for_a_rectangle_turned_or_not() {
        let r = rectangle();
        let pose = Pose2D::new(10.0, 5.0, 0.0);
        // a 0.1 m cell 0.3 m ahead of the front edge's middle
        let ahead = r.gap_to_square(pose, (10.0 + 0.21 + 0.3 + 0.05, 5.0), 0.1, 0.0);
        assert!((ahead - 0.3).abs() < 1e-5, "{ahead}");
        // beside: 0.165 + 0.2 from the centre line
        let side = r.gap_to_disc(pose, (10.0, 5.0 + 0.165 + 0.2 + 0.05), 0.05);
        assert!((side - 0.2).abs() < 1e-5, "{side}");
        // turned a quarter: the cell ahead now faces the side
        let turned = Pose2D::new(10.0, 5.0, std::f64::consts::FRAC_PI_2);
        let now = r.gap_to_square(turned, (10.0 + 0.21 + 0.3 + 0.05, 5.0), 0.1, 0.0);
        assert!((now - (0.21 + 0.3 - 0.165)).abs() < 1e-5, "{now}");
        // overlapping: negative by the depth
        let inside = r.gap_to_box(pose, (10.0 + 0.2, 5.0), [0.1, 0.1]);
        assert!(inside < -0.05, "{inside}");
        let near = r.nearest_point_of_square(pose, (10.0 + 0.21 + 0.3 + 0.05, 5.0), 0.1, 0.0);
        assert!(
            (near.0 - 10.51).abs() < 1e-5 && (near.1 - 5.0).abs() < 1e-5,
            "{near:?}"
        );
    }

    #[test]
    fn a_concave_footprint_leaves_its_notch_free() {
        // a U open forward: the notch between the arms is not the robot's
        let u = Footprint::polygon(
            "f",
            &[
                [0.3, 0.2],
                [-0.2, 0.2],
                [-0.2, -0.2],
                [0.3, -0.2],
                [0.3, -0.1],
                [0.1, -0.1],
                [0.1, 0.1],
                [0.3, 0.1],
            ],
        )
        .unwrap();
        let pose = Pose2D::new(0.0, 0.0, 0.0);
        let in_notch = u.gap_to_disc(pose, (0.25, 0.0), 0.02);
        assert!((in_notch - 0.08).abs() < 1e-5, "{in_notch}");
        assert!(u.gap_to_disc(pose, (0.25, 0.15), 0.02) < 0.0);
        assert!((u.inscribed_radius() - 0.1).abs() < 1e-12);
    }

    #[test]
    fn a_circle_gap_is_its_centre_distance_less_the_radii() {
        let c = Footprint::circle(0.2).unwrap();
        let gap = c.gap_to_disc(Pose2D::new(0.0, 0.0, 1.0), (1.0, 0.0), 0.3);
        assert!((gap - 0.5).abs() < 1e-12);
        let square = c.gap_to_square(Pose2D::new(0.0, 0.0, 0.0), (1.05, 0.0), 0.1, 0.0);
        assert!((square - 0.8).abs() < 1e-5, "{square}");
    }
}
