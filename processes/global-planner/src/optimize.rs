//! Path-point optimisation (Sec. II.E): drop collinear points, then prune by line of sight.
//!
//! (i) Every point collinear with its neighbours is dropped; the key turning points remain.
//! (ii) From b1, b1-b3, b1-b4, ... are tried while the segment keeps a clearance above the
//! safety threshold from every obstacle cell's square; the last safe b_i becomes the next
//! point and the pruning repeats from it. A segment of the original path is always kept, so
//! the result never gets longer (triangle inequality) and never leaves the searched corridor
//! by more than the threshold allows.

use crate::costmap::Costmap;
use crate::path::Point;

/// Cross products below this (in m^2) count as collinear.
const COLLINEAR: f64 = 1e-9;

/// Step (i): the key turning points of `path` (start and goal kept).
pub fn remove_collinear(path: &[Point]) -> Vec<Point> {
    if path.len() < 3 {
        return path.to_vec();
    }
    let mut out = vec![path[0]];
    for i in 1..path.len() - 1 {
        let (a, b, c) = (out[out.len() - 1], path[i], path[i + 1]);
        let cross = (b.x - a.x) * (c.y - b.y) - (b.y - a.y) * (c.x - b.x);
        if cross.abs() > COLLINEAR {
            out.push(b);
        }
    }
    out.push(path[path.len() - 1]);
    out
}

/// Step (ii): line-of-sight pruning keeping more than `threshold_m` clearance.
pub fn prune_line_of_sight(points: &[Point], costmap: &Costmap, threshold_m: f64) -> Vec<Point> {
    if points.len() < 3 {
        return points.to_vec();
    }
    let mut checker = Clearance::new(costmap);
    let mut out = vec![points[0]];
    let mut from = 0;
    while from < points.len() - 1 {
        let mut next = from + 1; // the original segment is always acceptable
        for candidate in from + 2..points.len() {
            if checker.segment_clear(points[from], points[candidate], threshold_m) {
                next = candidate;
            } else {
                break;
            }
        }
        out.push(points[next]);
        from = next;
    }
    out
}

/// Exact clearance between segments and obstacle cell squares, visiting only the cells near
/// the segment (each at most once per query).
pub struct Clearance<'a> {
    costmap: &'a Costmap,
    stamp: Vec<u32>,
    generation: u32,
}

impl<'a> Clearance<'a> {
    /// A checker for `costmap`.
    pub fn new(costmap: &'a Costmap) -> Self {
        Clearance {
            costmap,
            stamp: vec![0; costmap.info.len()],
            generation: 0,
        }
    }

    /// True when every obstacle square (cells outside the map count as obstacles) is farther
    /// than `threshold_m` from the segment a-b.
    pub fn segment_clear(&mut self, a: Point, b: Point, threshold_m: f64) -> bool {
        self.generation = self.generation.wrapping_add(1).max(1);
        let info = &self.costmap.info;
        let res = info.resolution;
        // Work in cell units of the grid's own frame: cell (c, r) is [c, c+1] x [r, r+1].
        let to_cells = |p: Point| {
            let (gx, gy) = info.world_to_grid(p.x, p.y);
            (gx / res, gy / res)
        };
        let (p0, p1) = (to_cells(a), to_cells(b));
        let t = threshold_m / res;
        let reach = (t + 1.5).ceil() as i64;
        let len = (p1.0 - p0.0).hypot(p1.1 - p0.1);
        let samples = (len / 0.5).ceil().max(1.0) as usize;
        let (w, h) = (info.width as i64, info.height as i64);
        for s in 0..=samples {
            let f = s as f64 / samples as f64;
            let (x, y) = (p0.0 + (p1.0 - p0.0) * f, p0.1 + (p1.1 - p0.1) * f);
            let (cx, cy) = (x.floor() as i64, y.floor() as i64);
            for r in cy - reach..=cy + reach {
                for c in cx - reach..=cx + reach {
                    let inside = c >= 0 && r >= 0 && c < w && r < h;
                    if inside {
                        let k = (r * w + c) as usize;
                        if self.stamp[k] == self.generation {
                            continue;
                        }
                        self.stamp[k] = self.generation;
                        if !self.costmap.obstacle[k] {
                            continue;
                        }
                    }
                    let d = segment_square_distance(p0, p1, c as f64, r as f64);
                    if d <= t {
                        return false;
                    }
                }
            }
        }
        true
    }
}

/// Distance between the segment p0-p1 and the square [c, c+1] x [r, r+1] (0 when they meet).
pub fn segment_square_distance(p0: (f64, f64), p1: (f64, f64), c: f64, r: f64) -> f64 {
    let (lo, hi) = ((c, r), (c + 1.0, r + 1.0));
    if segment_meets_box(p0, p1, lo, hi) {
        return 0.0;
    }
    let point_box = |p: (f64, f64)| {
        let dx = (lo.0 - p.0).max(0.0).max(p.0 - hi.0);
        let dy = (lo.1 - p.1).max(0.0).max(p.1 - hi.1);
        dx.hypot(dy)
    };
    let point_segment = |q: (f64, f64)| {
        let (dx, dy) = (p1.0 - p0.0, p1.1 - p0.1);
        let l2 = dx * dx + dy * dy;
        let u = if l2 == 0.0 {
            0.0
        } else {
            (((q.0 - p0.0) * dx + (q.1 - p0.1) * dy) / l2).clamp(0.0, 1.0)
        };
        (p0.0 + u * dx - q.0).hypot(p0.1 + u * dy - q.1)
    };
    [
        point_box(p0),
        point_box(p1),
        point_segment(lo),
        point_segment(hi),
        point_segment((lo.0, hi.1)),
        point_segment((hi.0, lo.1)),
    ]
    .into_iter()
    .fold(f64::INFINITY, f64::min)
}

/// Whether the closed segment p0-p1 meets the closed box [lo, hi] (Liang-Barsky clipping).
pub fn segment_meets_box(p0: (f64, f64), p1: (f64, f64), lo: (f64, f64), hi: (f64, f64)) -> bool {
    let (dx, dy) = (p1.0 - p0.0, p1.1 - p0.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-dx, p0.0 - lo.0),
        (dx, hi.0 - p0.0),
        (-dy, p0.1 - lo.1),
        (dy, hi.1 - p0.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return false;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
        }
    }
    t0 <= t1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn collinear_points_go() {
        let p: Vec<Point> = [(0.0, 0.0), (1.0, 0.0), (2.0, 0.0), (3.0, 1.0), (4.0, 2.0)]
            .iter()
            .map(|&(x, y)| Point::new(x, y))
            .collect();
        let k = remove_collinear(&p);
        assert_eq!(k, vec![p[0], p[2], p[4]]);
    }

    #[test]
    fn segment_square_distances() {
        // square [2,3]x[0,1]; horizontal segment at y = 2 from x 0..5: distance 1
        assert!((segment_square_distance((0.0, 2.0), (5.0, 2.0), 2.0, 0.0) - 1.0).abs() < 1e-12);
        // crossing
        assert_eq!(
            segment_square_distance((0.0, 0.5), (5.0, 0.5), 2.0, 0.0),
            0.0
        );
        // diagonal corner: segment ends at (1,2), corner (2,1) at sqrt 2
        let d = segment_square_distance((0.0, 3.0), (1.0, 2.0), 2.0, 0.0);
        assert!((d - 2f64.sqrt()).abs() < 1e-12);
    }
}
