//! What the local planner avoids: the static map through a distance field computed once per
//! map, and the latest laser scan's points through a bucket grid rebuilt per scan. A clearance
//! query looks at a handful of cells and buckets, never at every obstacle.

use shared_types::geometry::ScanGeometry;
use shared_types::grid::{GridInfo, OccupancyGrid};

const NONE: u32 = shared_types::distance::NO_CELL;

/// floor() as an integer without a libm call (the hot path of every clearance query).
#[inline]
fn floor_i64(v: f64) -> i64 {
    let t = v as i64;
    t - (v < t as f64) as i64
}

/// For every cell, the nearest obstacle cell (by centre distance,
/// [`shared_types::distance`]), and the clearance queries on it.
#[derive(Debug, Clone)]
pub struct DistanceField {
    info: GridInfo,
    exact_within: f64,
    obstacle: Vec<bool>,
    nearest: Vec<u32>,
}

impl DistanceField {
    /// Builds the field; cells >= `occupied_threshold` or unknown (-1) are obstacles.
    pub fn new(grid: &OccupancyGrid, occupied_threshold: i8) -> Self {
        let info = grid.info;
        let obstacle: Vec<bool> = grid
            .cells
            .iter()
            .map(|&c| c < 0 || c >= occupied_threshold)
            .collect();
        let nearest = shared_types::distance::nearest_obstacles(&info, &obstacle);
        DistanceField {
            info,
            exact_within: 1.0,
            obstacle,
            nearest,
        }
    }

    /// The grid's geometry.
    pub fn info(&self) -> &GridInfo {
        &self.info
    }

    /// Distance from map-frame point (x, y) to the nearest obstacle cell's square \[m\]; 0 inside
    /// an obstacle or outside the map (unknown). Exact up to the feature transform's choice:
    /// the nearest obstacles of the point's cell and its 8 neighbours are all measured.
    pub fn clearance(&self, x: f64, y: f64) -> f64 {
        let info = &self.info;
        let (gx, gy) = info.world_to_grid(x, y);
        let inv = 1.0 / info.resolution;
        let (px, py) = (gx * inv, gy * inv);
        let (c, r) = (floor_i64(px), floor_i64(py));
        let (w, h) = (info.width as i64, info.height as i64);
        if c < 0 || r < 0 || c >= w || r >= h {
            return 0.0;
        }
        if self.obstacle[(r * w + c) as usize] {
            return 0.0;
        }
        // squared distance from (px, py) to the square of cell (cc, rr), in cells
        let square2 = |cc: i64, rr: i64| {
            let dx = (cc as f64 - px).max(0.0).max(px - (cc as f64 + 1.0));
            let dy = (rr as f64 - py).max(0.0).max(py - (rr as f64 + 1.0));
            dx * dx + dy * dy
        };
        let mut best2 = f64::INFINITY;
        for dr in -1..=1 {
            for dc in -1..=1 {
                let (cc, rr) = (c + dc, r + dr);
                if cc < 0 || rr < 0 || cc >= w || rr >= h {
                    continue;
                }
                let n = self.nearest[(rr * w + cc) as usize];
                if n != NONE {
                    best2 = best2.min(square2(n as i64 % w, n as i64 / w));
                }
            }
        }
        // The map's edge counts as unknown beyond it.
        let edge = px.min(py).min(w as f64 - px).min(h as f64 - py);
        let mut best = best2.sqrt().min(edge);
        // Near obstacles, where admissibility is decided, make it exact: the nearest square's
        // centre lies within best + sqrt(2)/2 cells, so every obstacle cell in that window is
        // measured. Farther away the feature transform's answer (an upper bound within a
        // fraction of a cell) is all the score needs.
        if best * info.resolution <= self.exact_within {
            let k = (best + std::f64::consts::FRAC_1_SQRT_2).ceil() as i64;
            let mut exact2 = best * best;
            for rr in (r - k).max(0)..=(r + k).min(h - 1) {
                for cc in (c - k).max(0)..=(c + k).min(w - 1) {
                    if self.obstacle[(rr * w + cc) as usize] {
                        exact2 = exact2.min(square2(cc, rr));
                    }
                }
            }
            best = exact2.sqrt();
        }
        best * info.resolution
    }

    /// Whether (x, y) is within `d` \[m\] of an obstacle, of unknown space or of the map's edge:
    /// `clearance(x, y) <= d` for any `d` up to the exact range, at the cost of the cells
    /// within `d` only.
    pub fn is_within(&self, x: f64, y: f64, d: f64) -> bool {
        let info = &self.info;
        let (gx, gy) = info.world_to_grid(x, y);
        let inv = 1.0 / info.resolution;
        let (px, py, dc) = (gx * inv, gy * inv, d * inv);
        let (c, r) = (floor_i64(px), floor_i64(py));
        let (w, h) = (info.width as i64, info.height as i64);
        if c < 0 || r < 0 || c >= w || r >= h {
            return true;
        }
        if px.min(py).min(w as f64 - px).min(h as f64 - py) <= dc {
            return true;
        }
        let square2 = |cc: i64, rr: i64| {
            let dx = (cc as f64 - px).max(0.0).max(px - (cc as f64 + 1.0));
            let dy = (rr as f64 - py).max(0.0).max(py - (rr as f64 + 1.0));
            dx * dx + dy * dy
        };
        let (c0, c1) = (floor_i64(px - dc).max(0), floor_i64(px + dc).min(w - 1));
        let (r0, r1) = (floor_i64(py - dc).max(0), floor_i64(py + dc).min(h - 1));
        (r0..=r1).any(|rr| {
            (c0..=c1).any(|cc| self.obstacle[(rr * w + cc) as usize] && square2(cc, rr) <= dc * dc)
        })
    }

    /// Clearances up to this are computed exactly \[m\] (default: 1 m).
    pub fn set_exact_within(&mut self, metres: f64) {
        self.exact_within = metres;
    }
}

/// The latest scan's points in the map frame, bucketed around the robot.
#[derive(Debug, Clone, Default)]
pub struct ScanObstacles {
    origin: (f64, f64),
    bucket: f64,
    side: usize,
    /// CSR layout: points of bucket b are `points[start[b]..start[b + 1]]`.
    start: Vec<u32>,
    points: Vec<(f64, f64)>,
    scratch: Vec<(usize, (f64, f64))>,
    incoming: Vec<(f64, f64)>,
}

impl ScanObstacles {
    /// Replaces the points with the returns of `ranges` (beams as `geometry` says). Points
    /// beyond `reach` of the robot are dropped (no trajectory gets near them). No allocation
    /// once the buffers have grown.
    pub fn update(&mut self, geometry: &ScanGeometry, ranges: &[f32], reach: f64, bucket: f64) {
        let mut points = std::mem::take(&mut self.incoming);
        Self::returns(geometry, ranges, reach, bucket, &mut points);
        let pose = geometry.pose;
        self.set_points((pose.x, pose.y), &points, reach, bucket);
        self.incoming = points;
    }

    /// The returns of `ranges` in the map frame, in beam order, that [`Self::update`] with
    /// `reach` and `bucket` would keep, into `out` (cleared first).
    pub fn returns(
        geometry: &ScanGeometry,
        ranges: &[f32],
        reach: f64,
        bucket: f64,
        out: &mut Vec<(f64, f64)>,
    ) {
        out.clear();
        // the square `set_points` buckets: `side` buckets from `centre - reach`
        let side = ((2.0 * reach / bucket).ceil()).max(1.0);
        let origin = (geometry.pose.x - reach, geometry.pose.y - reach);
        // floor((v - o) / bucket) in 0..side, without the floor
        let inside = |v: f64, o: f64| {
            let b = (v - o) / bucket;
            (0.0..side).contains(&b)
        };
        for (i, &r) in ranges.iter().enumerate() {
            let r = r as f64;
            if geometry.is_return(r) && r <= reach * 1.5 {
                let p = geometry.point(i, r);
                if inside(p.0, origin.0) && inside(p.1, origin.1) {
                    out.push(p);
                }
            }
        }
    }

    /// Replaces the points with `points` (map frame), bucketed around `centre`; points beyond
    /// `reach` are dropped.
    pub fn set_points(
        &mut self,
        centre: (f64, f64),
        points: &[(f64, f64)],
        reach: f64,
        bucket: f64,
    ) {
        self.bucket = bucket;
        self.side = ((2.0 * reach / bucket).ceil() as usize).max(1);
        self.origin = (centre.0 - reach, centre.1 - reach);
        self.scratch.clear();
        for &p in points {
            if let Some(b) = self.bucket_of(p) {
                self.scratch.push((b, p));
            }
        }
        let n = self.side * self.side;
        self.start.clear();
        self.start.resize(n + 1, 0);
        for &(b, _) in &self.scratch {
            self.start[b + 1] += 1;
        }
        for b in 0..n {
            self.start[b + 1] += self.start[b];
        }
        self.points.clear();
        self.points.resize(self.scratch.len(), (0.0, 0.0));
        // fill using a running cursor per bucket (reuse `start` shifted by one)
        let mut cursor: u32;
        for &(b, p) in &self.scratch {
            cursor = self.start[b];
            self.points[cursor as usize] = p;
            self.start[b] += 1;
        }
        // `start[b]` now holds the end of bucket b; shift back
        for b in (1..=n).rev() {
            self.start[b] = self.start[b - 1];
        }
        self.start[0] = 0;
    }

    fn bucket_of(&self, p: (f64, f64)) -> Option<usize> {
        let bx = ((p.0 - self.origin.0) / self.bucket).floor();
        let by = ((p.1 - self.origin.1) / self.bucket).floor();
        if bx < 0.0 || by < 0.0 || bx >= self.side as f64 || by >= self.side as f64 {
            return None;
        }
        Some(by as usize * self.side + bx as usize)
    }

    /// The points kept, in bucket order.
    pub fn points(&self) -> &[(f64, f64)] {
        &self.points
    }

    /// Number of points kept.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// True when no point was kept.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Distance from (x, y) to the nearest scan point, or `cap` when none is closer.
    pub fn clearance(&self, x: f64, y: f64, cap: f64) -> f64 {
        if self.points.is_empty() || cap <= 0.0 {
            return cap.max(0.0);
        }
        let inv = 1.0 / self.bucket;
        let k = (cap * inv).ceil() as i64;
        let bx = floor_i64((x - self.origin.0) * inv);
        let by = floor_i64((y - self.origin.1) * inv);
        let side = self.side as i64;
        let mut best2 = cap * cap;
        for yy in (by - k).max(0)..=(by + k).min(side - 1) {
            for xx in (bx - k).max(0)..=(bx + k).min(side - 1) {
                let b = (yy * side + xx) as usize;
                for &(px, py) in &self.points[self.start[b] as usize..self.start[b + 1] as usize] {
                    let d2 = (px - x) * (px - x) + (py - y) * (py - y);
                    if d2 < best2 {
                        best2 = d2;
                    }
                }
            }
        }
        best2.sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use shared_types::messages::Pose2D;

    fn grid(w: usize, h: usize, occupied: &[(usize, usize)]) -> OccupancyGrid {
        let mut cells = vec![0i8; w * h];
        for &(c, r) in occupied {
            cells[r * w + c] = 100;
        }
        OccupancyGrid {
            info: GridInfo {
                width: w,
                height: h,
                resolution: 0.5,
                origin: Pose2D::default(),
            },
            cells,
        }
    }

    /// Brute force: distance to every obstacle square and to the map edge.
    fn brute(g: &OccupancyGrid, x: f64, y: f64) -> f64 {
        let res = g.info.resolution;
        let mut best = x
            .min(y)
            .min(g.info.width as f64 * res - x)
            .min(g.info.height as f64 * res - y);
        for r in 0..g.info.height {
            for c in 0..g.info.width {
                if g.get(c, r) == 100 {
                    let (x0, y0) = (c as f64 * res, r as f64 * res);
                    let dx = (x0 - x).max(0.0).max(x - (x0 + res));
                    let dy = (y0 - y).max(0.0).max(y - (y0 + res));
                    best = best.min(dx.hypot(dy));
                }
            }
        }
        best
    }

    #[test]
    fn distance_field_matches_brute_force() {
        let occupied: Vec<(usize, usize)> =
            (0..40).map(|i| ((i * 7) % 23, (i * 11) % 17)).collect();
        let g = grid(23, 17, &occupied);
        let field = DistanceField::new(&g, 65);
        let mut worst: f64 = 0.0;
        for i in 0..2000 {
            let x = 0.3 + (i as f64 * 0.618_034) % 11.0;
            let y = 0.3 + (i as f64 * 0.414_214) % 8.0;
            let a = field.clearance(x, y);
            let b = brute(&g, x, y);
            worst = worst.max((a - b).abs());
            assert!(
                a >= b - 1e-9,
                "field never underestimates less than brute force"
            );
        }
        // exact within 1 m; beyond, the feature transform may be a fraction of a cell high
        assert!(worst < 0.05, "worst error {worst}");
        for i in 0..2000 {
            let x = 0.3 + (i as f64 * 0.618_034) % 11.0;
            let y = 0.3 + (i as f64 * 0.414_214) % 8.0;
            let b = brute(&g, x, y);
            if b <= 1.0 {
                assert!(
                    (field.clearance(x, y) - b).abs() < 1e-9,
                    "not exact near obstacles"
                );
            }
        }
    }

    #[test]
    fn within_a_distance_is_the_clearance_compared_without_the_search() {
        let occupied: Vec<(usize, usize)> =
            (0..40).map(|i| ((i * 7) % 23, (i * 11) % 17)).collect();
        let g = grid(23, 17, &occupied);
        let field = DistanceField::new(&g, 65);
        let mut near = 0;
        for i in 0..20_000 {
            // beyond the map's sides too
            let x = -0.5 + (i as f64 * 0.618_034) % 12.5;
            let y = -0.5 + (i as f64 * 0.414_214) % 9.5;
            for d in [0.05, 0.1, 0.3, 0.6] {
                let c = field.clearance(x, y);
                if (c - d).abs() < 1e-9 {
                    continue;
                }
                assert_eq!(
                    field.is_within(x, y, d),
                    c <= d,
                    "({x}, {y}) d {d}: clearance {c}"
                );
                near += usize::from(c <= d);
            }
        }
        assert!(near > 10_000, "the points must test both answers: {near}");
    }

    #[test]
    fn scan_points_in_buckets() {
        let mut s = ScanObstacles::default();
        // four beams: +x at 1 m, +y at 2 m, -x nothing, -y at 0.5 m
        let ranges = [1.0, 2.0, f32::INFINITY, 0.5];
        let geometry = ScanGeometry {
            angle_increment: std::f64::consts::FRAC_PI_2,
            range_min: 0.05,
            range_max: 30.0,
            ..ScanGeometry::default()
        };
        s.update(&geometry, &ranges, 4.0, 0.5);
        assert_eq!(s.len(), 3);
        assert!((s.clearance(0.0, 0.0, 3.0) - 0.5).abs() < 1e-9);
        assert!((s.clearance(1.0, 0.5, 3.0) - 0.5).abs() < 1e-9);
        assert_eq!(s.clearance(-3.0, 3.0, 1.0), 1.0);
    }
}
