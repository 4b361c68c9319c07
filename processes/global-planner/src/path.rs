//! Paths in the map frame and their metrics (Tables I and II of the paper).

use shared_types::geometry::angle_diff;

/// A point in the map frame \[m\].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Point {
    /// x \[m\].
    pub x: f64,
    /// y \[m\].
    pub y: f64,
}

impl Point {
    /// A point from its coordinates.
    pub const fn new(x: f64, y: f64) -> Self {
        Self { x, y }
    }

    /// Euclidean distance to `other` \[m\].
    pub fn distance(&self, other: &Point) -> f64 {
        (self.x - other.x).hypot(self.y - other.y)
    }
}

/// What Tables I and II report of a path.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PathMetrics {
    /// Number of points, start and goal included.
    pub points: usize,
    /// Interior points where the heading changes.
    pub turning_points: usize,
    /// Sum of the absolute heading changes at the interior points \[deg\].
    pub turning_angle_deg: f64,
    /// Sum of the segment lengths \[m\].
    pub length_m: f64,
}

/// Heading changes below this are straight on \[rad\] (rounding of collinear cell centres).
const STRAIGHT: f64 = 1e-9;

/// The metrics of a path.
pub fn metrics(path: &[Point]) -> PathMetrics {
    let length_m = path.windows(2).map(|w| w[0].distance(&w[1])).sum();
    let mut turning_points = 0;
    let mut turning = 0.0;
    for w in path.windows(3) {
        let a = (w[1].y - w[0].y).atan2(w[1].x - w[0].x);
        let b = (w[2].y - w[1].y).atan2(w[2].x - w[1].x);
        let change = angle_diff(b, a).abs();
        if change > STRAIGHT {
            turning_points += 1;
            turning += change;
        }
    }
    PathMetrics {
        points: path.len(),
        turning_points,
        turning_angle_deg: turning.to_degrees(),
        length_m,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_l_shaped_path() {
        let p = [
            Point::new(0.0, 0.0),
            Point::new(1.0, 0.0),
            Point::new(2.0, 0.0),
            Point::new(2.0, 1.0),
        ];
        let m = metrics(&p);
        assert_eq!(m.points, 4);
        assert_eq!(m.turning_points, 1);
        assert!((m.turning_angle_deg - 90.0).abs() < 1e-9);
        assert!((m.length_m - 3.0).abs() < 1e-12);
    }
}
