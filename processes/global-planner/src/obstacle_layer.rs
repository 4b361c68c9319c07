//! The obstacle layer: what the laser sees that the static map does not have, marked on a
//! grid of the map's geometry, as Nav2's ObstacleLayer does. Each scan marks the cell of every
//! return the map does not explain, and clears every cell a beam passes through on its way
//! (raytracing), so an obstacle that leaves is forgotten once the laser sees through where it
//! was. The global planner plans on the static map with the marked cells added, inflated
//! like the static ones.
//!
//! What moves is not marked: returns near an obstacle the local planner tracks as moving, or
//! has not tracked long enough to tell, are left out (`Exclusion`). So a person walking across
//! the robot's way is avoided by the local planner and never planned around, while a box that
//! stays is marked once it has stood still for `settle_s`.

use crate::path::Point;
use serde::{Deserialize, Serialize};
use shared_types::config::{self, ConfigError};
use shared_types::geometry::ScanGeometry;
use shared_types::grid::{GridInfo, OccupancyGrid};

/// How far beyond a return its mark lies, in cells.
const NUDGE: f64 = 0.1;

/// The obstacle layer's parameters (`[global_planner.obstacle_layer]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ObstacleLayerConfig {
    /// The layer on; off, the global planner plans on the static map alone. Default true.
    pub enabled: bool,
    /// Returns farther than this are not marked \[m\]. Default 5.
    pub obstacle_range_m: f64,
    /// Beams clear the cells they pass through up to their return, or up to this when they
    /// have none \[m\]. Default 6.
    pub raytrace_range_m: f64,
    /// A return this close to an obstacle of the static map is the map's, not marked \[m\].
    /// Default 0.1.
    pub explained_m: f64,
    /// A cell is marked once returns fall in it in this many updates in a row: one return
    /// off the map is as often a scan put a few centimetres wrong on it (the pose on the map
    /// is an estimate) as an obstacle. Default 2.
    pub mark_after_updates: u32,
    /// Tracked obstacles faster than this move: their returns are not marked [m/s].
    /// Default 0.2.
    pub moving_speed: f64,
    /// A tracked obstacle is marked only once it has been tracked this long standing still
    /// \[s\]. Default 1.
    pub settle_s: f64,
    /// Returns within a moving or unsettled obstacle's radius plus this are not marked \[m\].
    /// Default 0.2.
    pub track_margin_m: f64,
    /// The least time between two replans on what the layer sees \[s of the robot's time\].
    /// Default 1.
    pub replan_period_s: f64,
    /// Once marked cells clear, a new plan is taken only when it is this much shorter than the
    /// rest of the current one (a share: 0.1 = 10 %). Default 0.1.
    pub shorter_by: f64,
    /// The current path counts as blocked when a marked cell comes closer to it than this
    /// \[m\]: the robot's radius plus the local planner's safety margin, which a launch file
    /// sets from its robot. Default 0.3.
    pub blocking_clearance_m: f64,
    /// Marked cells are inflated as lethal by this, when it is larger than the planner's own
    /// lethal radius \[m\]: what the laser sees and the map does not have may move or be
    /// misplaced, so a path keeps from it the clearance the local planner keeps at speed (a
    /// launch file sets the robot's radius plus the full margin and `path_margin`), while it
    /// may pass the map's own obstacles as close as the robot fits. Default 0.
    pub lethal_radius_m: f64,
}

impl Default for ObstacleLayerConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            obstacle_range_m: 5.0,
            raytrace_range_m: 6.0,
            explained_m: 0.1,
            mark_after_updates: 2,
            moving_speed: 0.2,
            settle_s: 1.0,
            track_margin_m: 0.2,
            replan_period_s: 1.0,
            shorter_by: 0.1,
            blocking_clearance_m: 0.3,
            lethal_radius_m: 0.0,
        }
    }
}

impl ObstacleLayerConfig {
    /// Checks every value; the error names the field and the value.
    pub fn validate(&self) -> Result<(), ConfigError> {
        config::non_negative(&[
            ("obstacle_range_m", self.obstacle_range_m),
            ("raytrace_range_m", self.raytrace_range_m),
            ("explained_m", self.explained_m),
            ("moving_speed", self.moving_speed),
            ("settle_s", self.settle_s),
            ("track_margin_m", self.track_margin_m),
            ("replan_period_s", self.replan_period_s),
            ("shorter_by", self.shorter_by),
            ("blocking_clearance_m", self.blocking_clearance_m),
            ("lethal_radius_m", self.lethal_radius_m),
        ])
    }
}

/// A disc whose returns are not marked (a moving or unsettled tracked obstacle) \[m\].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Exclusion {
    /// Centre x.
    pub x: f64,
    /// Centre y.
    pub y: f64,
    /// Radius.
    pub radius: f64,
}

/// What one update or clearing changed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct LayerChange {
    /// Cells newly marked.
    pub marked: usize,
    /// Marked cells cleared.
    pub cleared: usize,
}

impl LayerChange {
    /// True when nothing changed.
    pub fn is_empty(&self) -> bool {
        self.marked == 0 && self.cleared == 0
    }
}

/// The marked cells of one map.
#[derive(Debug, Clone)]
pub struct ObstacleLayer {
    info: GridInfo,
    config: ObstacleLayerConfig,
    /// Cells the static map has as obstacles.
    on_map: Vec<bool>,
    marked: Vec<bool>,
    count: usize,
    /// Cells returns fell in but not yet marked, and in how many updates in a row.
    candidates: std::collections::HashMap<usize, u32>,
}

impl ObstacleLayer {
    /// An empty layer over `grid`, whose obstacles are its cells of at least
    /// `occupied_threshold`, and its unknown cells when `unknown_is_occupied`.
    pub fn new(
        grid: &OccupancyGrid,
        occupied_threshold: i8,
        unknown_is_occupied: bool,
        config: ObstacleLayerConfig,
    ) -> Self {
        let on_map = grid
            .cells
            .iter()
            .map(|&c| {
                if c < 0 {
                    unknown_is_occupied
                } else {
                    c >= occupied_threshold
                }
            })
            .collect();
        ObstacleLayer {
            info: grid.info,
            config,
            on_map,
            marked: vec![false; grid.info.len()],
            count: 0,
            candidates: std::collections::HashMap::new(),
        }
    }

    /// The configuration.
    pub fn config(&self) -> &ObstacleLayerConfig {
        &self.config
    }

    /// Marked cells.
    pub fn count(&self) -> usize {
        self.count
    }

    /// True when cell (col, row) is marked.
    pub fn is_marked(&self, col: usize, row: usize) -> bool {
        self.marked[self.info.index(col, row)]
    }

    /// The marked cells' centres in the map frame \[m\].
    pub fn marked_points(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        let w = self.info.width;
        self.marked
            .iter()
            .enumerate()
            .filter(|(_, &m)| m)
            .map(move |(i, _)| self.info.cell_center(i % w, i / w))
    }

    /// One scan: every beam clears the cells it passes through (up to a cell before its
    /// return, or up to `raytrace_range_m`), then every return within `obstacle_range_m` that the map does not
    /// explain and no `exclusions` disc covers marks its cell. Readings that are not returns
    /// (NaN, out of range) neither mark nor clear; +inf clears up to the range.
    pub fn update(
        &mut self,
        scan: &ScanGeometry,
        ranges: &[f32],
        exclusions: &[Exclusion],
    ) -> LayerChange {
        let mut change = LayerChange::default();
        let origin = (scan.pose.x, scan.pose.y);
        let mut hits = Vec::new();
        for (i, &r) in ranges.iter().enumerate() {
            let r = r as f64;
            let hit = scan.is_return(r);
            if !(hit || r == f64::INFINITY) {
                continue;
            }
            let reach = if hit {
                r.min(self.config.raytrace_range_m)
            } else {
                self.config.raytrace_range_m
            };
            let end = scan.point(i, reach);
            let end_cell = self.info.world_to_cell(end.0, end.1);
            let (info, marked, count) = (&self.info, &mut self.marked, &mut self.count);
            info.walk_segment(origin, end, |c, row| {
                // The cell the beam ends in is where it hit, and its neighbours are not
                // cleared either: a surface along a cell boundary puts its returns in the cells
                // on both sides by turns, and each would clear the other.
                if let (true, Some((ec, er))) = (hit, end_cell) {
                    if c.abs_diff(ec) <= 1 && row.abs_diff(er) <= 1 {
                        return false;
                    }
                }
                let k = info.index(c, row);
                if marked[k] {
                    marked[k] = false;
                    *count -= 1;
                    change.cleared += 1;
                }
                true
            });
            if hit && r <= self.config.obstacle_range_m {
                // a hair beyond the return, into what it hit: a surface on a cell boundary
                // then marks the cell behind the boundary every time, not either side by turns
                hits.push(scan.point(i, r + NUDGE * self.info.resolution));
            }
        }
        let mut hit_now = std::collections::BTreeSet::new();
        for p in hits {
            if exclusions
                .iter()
                .any(|e| (p.0 - e.x).hypot(p.1 - e.y) <= e.radius)
            {
                continue;
            }
            let Some((c, r)) = self.info.world_to_cell(p.0, p.1) else {
                continue;
            };
            let k = self.info.index(c, r);
            if self.marked[k] || self.on_map[k] || self.explained(p) {
                continue;
            }
            hit_now.insert(k);
        }
        // a cell is marked once hit in `mark_after_updates` updates in a row
        let before = std::mem::take(&mut self.candidates);
        for k in hit_now {
            let times = before.get(&k).copied().unwrap_or(0) + 1;
            if times >= self.config.mark_after_updates.max(1) {
                self.marked[k] = true;
                self.count += 1;
                change.marked += 1;
            } else {
                self.candidates.insert(k, times);
            }
        }
        change
    }

    /// True when `p` lies within `explained_m` of an obstacle cell of the static map.
    fn explained(&self, p: (f64, f64)) -> bool {
        let info = &self.info;
        let res = info.resolution;
        let (gx, gy) = info.world_to_grid(p.0, p.1);
        let reach = self.config.explained_m;
        let k = (reach / res).ceil() as i64 + 1;
        let (pc, pr) = ((gx / res).floor() as i64, (gy / res).floor() as i64);
        for r in pr - k..=pr + k {
            for c in pc - k..=pc + k {
                if c < 0 || r < 0 || c >= info.width as i64 || r >= info.height as i64 {
                    continue;
                }
                if !self.on_map[info.index(c as usize, r as usize)] {
                    continue;
                }
                // distance from p to the cell's square, in the grid's frame
                let dx = (c as f64 * res - gx)
                    .max(gx - (c + 1) as f64 * res)
                    .max(0.0);
                let dy = (r as f64 * res - gy)
                    .max(gy - (r + 1) as f64 * res)
                    .max(0.0);
                if dx.hypot(dy) <= reach {
                    return true;
                }
            }
        }
        false
    }

    /// Forgets the marked cells whose centres lie within `radius` of (x, y) \[m\].
    pub fn clear_around(&mut self, x: f64, y: f64, radius: f64) -> LayerChange {
        let mut cleared = 0;
        let w = self.info.width;
        for i in 0..self.marked.len() {
            if !self.marked[i] {
                continue;
            }
            let (cx, cy) = self.info.cell_center(i % w, i / w);
            if (cx - x).hypot(cy - y) <= radius {
                self.marked[i] = false;
                cleared += 1;
            }
        }
        self.count -= cleared;
        LayerChange { marked: 0, cleared }
    }

    /// The marked cells, (column, row): what [`crate::Planner::with_obstacles`] adds to the
    /// static map's planner.
    pub fn marked_cells(&self) -> Vec<(usize, usize)> {
        let w = self.info.width;
        self.marked
            .iter()
            .enumerate()
            .filter(|(_, &m)| m)
            .map(|(i, _)| (i % w, i / w))
            .collect()
    }

    /// The first marked cell (its centre) whose square comes closer than
    /// `blocking_clearance_m` to `path`, walking the path from its start; `None` when the path
    /// keeps clear of them all.
    pub fn blocks(&self, path: &[Point]) -> Option<(f64, f64)> {
        if self.count == 0 {
            return None;
        }
        let info = &self.info;
        let res = info.resolution;
        // in cell units, as `segment_square_distance` measures
        let cells = |p: &Point| {
            let (gx, gy) = info.world_to_grid(p.x, p.y);
            (gx / res, gy / res)
        };
        let clearance = self.config.blocking_clearance_m / res;
        let w = info.width;
        let marked: Vec<usize> = (0..self.marked.len()).filter(|&i| self.marked[i]).collect();
        for seg in path.windows(2) {
            let (a, b) = (cells(&seg[0]), cells(&seg[1]));
            for &i in &marked {
                let (c, r) = ((i % w) as f64, (i / w) as f64);
                if crate::optimize::segment_square_distance(a, b, c, r) < clearance {
                    return Some(info.cell_center(i % w, i / w));
                }
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use shared_types::grid::{FREE, OCCUPIED};
    use shared_types::messages::Pose2D;

    /// A 10 m x 10 m map of 0.1 m cells with a wall along x = 8 m.
    fn grid() -> OccupancyGrid {
        let (w, h) = (100, 100);
        let mut cells = vec![FREE; w * h];
        for r in 0..h {
            cells[r * w + 80] = OCCUPIED;
        }
        OccupancyGrid {
            info: GridInfo {
                width: w,
                height: h,
                resolution: 0.1,
                origin: Pose2D::default(),
            },
            cells,
        }
    }

    /// A layer that marks on the first update (its other behaviours apart from the
    /// persistence, which [`a_return_off_the_map_in_one_update_only_is_not_marked`] tests).
    fn layer() -> ObstacleLayer {
        let config = ObstacleLayerConfig {
            mark_after_updates: 1,
            ..ObstacleLayerConfig::default()
        };
        ObstacleLayer::new(&grid(), 65, true, config)
    }

    #[test]
    fn a_return_off_the_map_in_one_update_only_is_not_marked() {
        let mut l = ObstacleLayer::new(&grid(), 65, true, ObstacleLayerConfig::default());
        let (g, r) = scan((5.0, 5.0), Some(((6.0, 5.0), 0.3)));
        let (empty, clear) = scan((5.0, 5.0), None);
        // seen once, then gone (a scan put wrong on the map): nothing marked
        assert_eq!(l.update(&g, &r, &[]).marked, 0);
        assert_eq!(l.update(&empty, &clear, &[]).marked, 0);
        assert_eq!(l.update(&g, &r, &[]).marked, 0);
        // seen in two updates in a row: marked
        let change = l.update(&g, &r, &[]);
        assert!(change.marked > 0 && l.count() == change.marked);
    }

    /// Beams 1 deg apart from `at`, hitting the disc at `disc` (centre, radius) or the wall.
    fn scan(at: (f64, f64), disc: Option<((f64, f64), f64)>) -> (ScanGeometry, Vec<f32>) {
        let geometry = ScanGeometry {
            pose: Pose2D::new(at.0, at.1, 0.0),
            angle_min: 0.0,
            angle_increment: 1f64.to_radians(),
            range_min: 0.05,
            range_max: 30.0,
        };
        let ranges = (0..360)
            .map(|i| {
                let a = (i as f64).to_radians();
                let (dx, dy) = (a.cos(), a.sin());
                let mut best = f64::INFINITY;
                if dx > 1e-9 {
                    best = (8.0 - at.0) / dx; // the wall's face
                }
                if let Some(((cx, cy), r)) = disc {
                    let (ox, oy) = (at.0 - cx, at.1 - cy);
                    let b = ox * dx + oy * dy;
                    let d = b * b - (ox * ox + oy * oy - r * r);
                    if d >= 0.0 && -b - d.sqrt() > 0.0 {
                        best = best.min(-b - d.sqrt());
                    }
                }
                best as f32
            })
            .collect();
        (geometry, ranges)
    }

    #[test]
    fn what_the_map_does_not_have_is_marked_and_the_map_itself_never() {
        let mut l = layer();
        let (g, r) = scan((5.0, 5.0), Some(((6.0, 5.0), 0.3)));
        let change = l.update(&g, &r, &[]);
        assert!(change.marked > 0 && l.count() == change.marked);
        // every marked cell lies on the disc's near face, none on the wall
        for (x, y) in l.marked_points() {
            let d = (x - 6.0).hypot(y - 5.0);
            assert!((0.2..=0.4).contains(&d), "({x}, {y}) is {d} from the disc");
        }
        // the wall's returns are the map's: a scan without the disc marks nothing
        let mut clean = layer();
        assert_eq!(
            clean
                .update(&scan((5.0, 5.0), None).0, &scan((5.0, 5.0), None).1, &[])
                .marked,
            0
        );
    }

    #[test]
    fn an_obstacle_that_leaves_is_cleared_by_the_beams_that_now_pass() {
        let mut l = layer();
        let (g, r) = scan((5.0, 5.0), Some(((6.0, 5.0), 0.3)));
        l.update(&g, &r, &[]);
        let n = l.count();
        let (g, r) = scan((5.0, 5.0), None);
        let change = l.update(&g, &r, &[]);
        assert_eq!((change.cleared, l.count()), (n, 0));
    }

    #[test]
    fn cells_in_the_shadow_of_an_obstacle_stay_marked() {
        let mut l = layer();
        let (g, r) = scan((5.0, 5.0), Some(((6.0, 5.0), 0.3)));
        l.update(&g, &r, &[]);
        let n = l.count();
        // a second obstacle between the laser and the first hides it: its cells are not
        // seen through, so they stay
        let (g, r) = scan((5.0, 5.0), Some(((5.6, 5.0), 0.1)));
        l.update(&g, &r, &[]);
        let first = l
            .marked_points()
            .filter(|&(x, y)| (x - 6.0).hypot(y - 5.0) < 0.45)
            .count();
        assert!(first >= n / 3, "{first} of {n} left");
    }

    #[test]
    fn returns_near_a_moving_or_unsettled_obstacle_are_not_marked() {
        let mut l = layer();
        let (g, r) = scan((5.0, 5.0), Some(((6.0, 5.0), 0.3)));
        let exclusion = Exclusion {
            x: 6.0,
            y: 5.0,
            radius: 0.5,
        };
        assert_eq!(l.update(&g, &r, &[exclusion]).marked, 0);
    }

    #[test]
    fn far_returns_are_not_marked_and_clearing_around_forgets() {
        let mut l = layer();
        let (g, r) = scan((0.5, 5.0), Some(((6.0, 5.0), 0.3)));
        // 5.2 m away: beyond the obstacle range
        assert_eq!(l.update(&g, &r, &[]).marked, 0);
        let (g, r) = scan((5.0, 5.0), Some(((6.0, 5.0), 0.3)));
        l.update(&g, &r, &[]);
        assert!(l.count() > 0);
        let n = l.count();
        assert_eq!(l.clear_around(6.0, 5.0, 0.5).cleared, n);
        assert_eq!(l.count(), 0);
    }

    #[test]
    fn the_layer_blocks_a_path_through_what_it_marked_and_the_planner_goes_around() {
        let mut l = layer();
        let (g, r) = scan((3.0, 5.0), Some(((5.0, 5.0), 0.3)));
        l.update(&g, &r, &[]);
        let straight = [Point::new(2.0, 5.0), Point::new(7.0, 5.0)];
        let at = l.blocks(&straight).expect("blocked");
        assert!((at.0 - 4.7).abs() < 0.2, "{at:?}");
        // a path that passes 0.31 m beside the marked cells keeps the clearance; 0.25 m does not
        let passing = |y: f64| [Point::new(2.0, y), Point::new(7.0, y)];
        assert_eq!(l.blocks(&passing(8.0)), None);
        let top = l
            .marked_points()
            .map(|p| p.1)
            .fold(f64::NEG_INFINITY, f64::max)
            + 0.05;
        assert_eq!(l.blocks(&passing(top + 0.31)), None);
        assert!(l.blocks(&passing(top + 0.25)).is_some());
        // planned with the marked cells, the path keeps the inflation from them
        let config = crate::GlobalPlannerConfig {
            lethal_radius_m: 0.35,
            ..crate::GlobalPlannerConfig::default()
        };
        let plan = crate::Planner::new(&grid(), config)
            .unwrap()
            .with_obstacles(&l.marked_cells())
            .plan(Point::new(2.0, 5.0), Point::new(7.0, 5.0))
            .unwrap();
        assert_eq!(l.blocks(&plan.path), None, "{:?}", plan.path);
    }
}
