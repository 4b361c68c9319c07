//! The global planner of zeronav: grid A* as in the paper's Sec. II, pure (no IPC).
//!
//! - [`config`]: [`GlobalPlannerConfig`], every parameter with its default.
//! - [`costmap`]: what the search sees of a map: obstacles, inflation, the safety cost s(n).
//! - [`astar`]: the search engine, traditional (8 directions) or improved (24 directions).
//! - [`obstacle_layer`]: what the laser sees that the map does not have, marked and cleared.
//! - [`optimize`]: path-point optimisation (collinear removal, line-of-sight pruning).
//! - [`path`]: points and the metrics of Tables I and II.
//!
//! A [`Planner`] ties them together for one map: it prepares the costmap once and reuses the
//! search's memory for every plan. Design decision: the safety cost is accumulated along the
//! path (a sum over its steps) rather than added once per node, so the search stays a
//! consistent best-first search and is optimal for a * length + c * safety when b <= a.
//!
//! ```
//! use global_planner::{GlobalPlannerConfig, Planner, Point};
//! let grid = shared_types::grid::paper();
//! let mut planner = Planner::new(&grid, GlobalPlannerConfig::traditional())?;
//! let plan = planner.plan(Point::new(3.0, 3.0), Point::new(28.0, 20.0))?;
//! assert!((plan.raw_metrics().length_m - 34.971).abs() < 1e-3);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]

pub mod astar;
pub mod config;
pub mod costmap;
pub mod obstacle_layer;
pub mod optimize;
pub mod path;

pub use config::{Algorithm, GlobalPlannerConfig};
pub use obstacle_layer::{Exclusion, ObstacleLayer, ObstacleLayerConfig};
pub use path::{metrics, PathMetrics, Point};

use astar::{Search, SearchFailure, Weights};
use costmap::Costmap;
use shared_types::grid::OccupancyGrid;

/// Why no plan came back (Nav2's planner error kinds).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PlanError {
    /// A configuration value is out of range.
    #[error("invalid global planner configuration: {0}")]
    InvalidConfig(shared_types::config::ConfigError),
    /// The start lies outside the map.
    #[error("start ({x}, {y}) is outside the map")]
    StartOutsideMap {
        /// x \[m\].
        x: f64,
        /// y \[m\].
        y: f64,
    },
    /// The goal lies outside the map.
    #[error("goal ({x}, {y}) is outside the map")]
    GoalOutsideMap {
        /// x \[m\].
        x: f64,
        /// y \[m\].
        y: f64,
    },
    /// The start cell is an obstacle or within the inflation radius of one.
    #[error("start ({x}, {y}) is in an obstacle (or within the inflation radius of one)")]
    StartOccupied {
        /// x \[m\].
        x: f64,
        /// y \[m\].
        y: f64,
    },
    /// The goal cell is an obstacle or within the inflation radius of one.
    #[error("goal ({x}, {y}) is in an obstacle (or within the inflation radius of one)")]
    GoalOccupied {
        /// x \[m\].
        x: f64,
        /// y \[m\].
        y: f64,
    },
    /// No path connects start and goal.
    #[error("no path from start to goal ({expansions} cells searched)")]
    NoPath {
        /// Cells expanded before the open list ran empty.
        expansions: u64,
    },
    /// The search hit `max_expansions`.
    #[error("search gave up after {expansions} expansions (max_expansions)")]
    IterationLimit {
        /// The limit that was reached.
        expansions: u64,
    },
}

impl PlanError {
    /// True for the failures that mean "unreachable", not "bad input".
    pub fn is_unreachable(&self) -> bool {
        matches!(self, Self::NoPath { .. } | Self::IterationLimit { .. })
    }
}

/// A plan: the search's path and, when optimisation is on, the optimised one.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// The search's path through cell centres, start cell first, goal cell last.
    pub raw: Vec<Point>,
    /// The path to follow: `raw` after optimisation (or `raw` itself when it is off).
    pub path: Vec<Point>,
    /// Cells expanded by the search.
    pub expansions: u64,
}

impl Plan {
    /// Metrics of the search's path.
    pub fn raw_metrics(&self) -> PathMetrics {
        metrics(&self.raw)
    }

    /// Metrics of the path to follow.
    pub fn metrics(&self) -> PathMetrics {
        metrics(&self.path)
    }
}

/// Plans on one map with one configuration, reusing its memory between plans.
#[derive(Debug, Clone)]
pub struct Planner {
    config: GlobalPlannerConfig,
    costmap: Costmap,
    search: Search,
}

impl Planner {
    /// Prepares planning on `grid` (costmap, safety cost, search memory).
    pub fn new(grid: &OccupancyGrid, config: GlobalPlannerConfig) -> Result<Self, PlanError> {
        config.validate().map_err(PlanError::InvalidConfig)?;
        let costmap = Costmap::new(grid, &config);
        let search = Search::new(config.algorithm, &costmap, config.lethal_radius_m);
        Ok(Planner {
            config,
            costmap,
            search,
        })
    }

    /// This planner with obstacles added at `cells` (column, row): the same as a planner made
    /// on the grid with those cells occupied, prepared in time proportional to the cells
    /// rather than to the map (the obstacle layer's marks replan on large maps at 1 Hz).
    pub fn with_obstacles(&self, cells: &[(usize, usize)]) -> Planner {
        let mut planner = self.clone();
        let newly = planner.costmap.add_obstacles(cells);
        planner.search.block(&planner.costmap, &newly);
        planner
    }

    /// The configuration in use.
    pub fn config(&self) -> &GlobalPlannerConfig {
        &self.config
    }

    /// The costmap the search runs on.
    pub fn costmap(&self) -> &Costmap {
        &self.costmap
    }

    /// True when the cell containing (x, y) is inside the map and traversable.
    pub fn is_free(&self, x: f64, y: f64) -> bool {
        self.costmap
            .info
            .world_to_cell(x, y)
            .is_some_and(|(c, r)| !self.costmap.blocked[self.costmap.index(c, r)])
    }

    /// The centre of the traversable cell nearest to `p` within `max_m` \[m\], if any.
    pub fn nearest_free(&self, p: Point, max_m: f64) -> Option<Point> {
        let info = self.costmap.info;
        let (gx, gy) = info.world_to_grid(p.x, p.y);
        let (cx, cy) = (
            (gx / info.resolution).floor() as i64,
            (gy / info.resolution).floor() as i64,
        );
        let k = (max_m / info.resolution).ceil() as i64;
        let (w, h) = (info.width as i64, info.height as i64);
        let mut best: Option<(f64, Point)> = None;
        // the window clipped to the map: a point far outside costs no more than the map
        for r in (cy - k).max(0)..=(cy + k).min(h - 1) {
            for c in (cx - k).max(0)..=(cx + k).min(w - 1) {
                let (c, r) = (c as usize, r as usize);
                if self.costmap.blocked[self.costmap.index(c, r)] {
                    continue;
                }
                let (x, y) = info.cell_center(c, r);
                let q = Point::new(x, y);
                let d = q.distance(&p);
                if d <= max_m && best.is_none_or(|(bd, _)| d < bd) {
                    best = Some((d, q));
                }
            }
        }
        best.map(|(_, q)| q)
    }

    /// Plans from `start` to `goal` (map frame, metres).
    pub fn plan(&mut self, start: Point, goal: Point) -> Result<Plan, PlanError> {
        let info = self.costmap.info;
        let s = info
            .world_to_cell(start.x, start.y)
            .ok_or(PlanError::StartOutsideMap {
                x: start.x,
                y: start.y,
            })?;
        let g = info
            .world_to_cell(goal.x, goal.y)
            .ok_or(PlanError::GoalOutsideMap {
                x: goal.x,
                y: goal.y,
            })?;
        if self.costmap.blocked[self.costmap.index(s.0, s.1)] {
            return Err(PlanError::StartOccupied {
                x: start.x,
                y: start.y,
            });
        }
        if self.costmap.blocked[self.costmap.index(g.0, g.1)] {
            return Err(PlanError::GoalOccupied {
                x: goal.x,
                y: goal.y,
            });
        }
        self.plan_cells(s, g)
    }

    /// Plans between two cells (column, row), which must be traversable.
    pub fn plan_cells(
        &mut self,
        start: (usize, usize),
        goal: (usize, usize),
    ) -> Result<Plan, PlanError> {
        let cm = &self.costmap;
        let weights = Weights {
            length: self.config.length_weight,
            heuristic: self.config.heuristic_weight,
            // The traditional search is eq. 1: no safety term.
            safety: match self.config.algorithm {
                Algorithm::Traditional => 0.0,
                Algorithm::Improved => self.config.safety_weight,
            },
            inflation: self.config.inflation_weight,
        };
        let result = self
            .search
            .run(
                cm,
                cm.index(start.0, start.1),
                cm.index(goal.0, goal.1),
                weights,
                self.config.max_expansions,
            )
            .map_err(|f| match f {
                SearchFailure::NoPath => PlanError::NoPath {
                    expansions: self.search.expansions,
                },
                SearchFailure::IterationLimit => PlanError::IterationLimit {
                    expansions: self.search.expansions,
                },
            })?;
        let raw: Vec<Point> = result
            .cells
            .iter()
            .map(|&(c, r)| {
                let (x, y) = cm.info.cell_center(c, r);
                Point::new(x, y)
            })
            .collect();
        let path = if self.config.optimize {
            // Shortcuts must also respect the inflation: a robot with a body follows them.
            // Nor may they cut through the inflation band the search paid to stay out of.
            let threshold = self
                .config
                .safety_threshold_m
                .max(self.config.lethal_radius_m)
                .max(self.config.inflation_radius_m);
            let key = optimize::remove_collinear(&raw);
            optimize::prune_line_of_sight(&key, cm, threshold)
        } else {
            raw.clone()
        };
        Ok(Plan {
            raw,
            path,
            expansions: result.expansions,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use shared_types::grid::GridInfo;
    use shared_types::messages::Pose2D;

    /// A grid drawn as text, top row first; `#` is occupied.
    pub(crate) fn grid(rows: &[&str]) -> OccupancyGrid {
        let h = rows.len();
        let w = rows[0].len();
        let mut cells = vec![0i8; w * h];
        for (i, r) in rows.iter().enumerate() {
            for (c, ch) in r.bytes().enumerate() {
                cells[(h - 1 - i) * w + c] = if ch == b'#' { 100 } else { 0 };
            }
        }
        OccupancyGrid {
            info: GridInfo {
                width: w,
                height: h,
                resolution: 1.0,
                origin: Pose2D::default(),
            },
            cells,
        }
    }

    fn centre(c: usize, r: usize) -> Point {
        Point::new(c as f64 + 0.5, r as f64 + 0.5)
    }

    /// `grid` with each cell split into `k` x `k` cells of the same value.
    fn upsampled(grid: &OccupancyGrid, k: usize) -> OccupancyGrid {
        let mut info = grid.info;
        info.width *= k;
        info.height *= k;
        info.resolution /= k as f64;
        let cells = (0..info.height)
            .flat_map(|r| (0..info.width).map(move |c| grid.get(c / k, r / k)))
            .collect();
        OccupancyGrid { info, cells }
    }

    #[test]
    fn obstacles_added_to_a_planner_are_as_if_they_were_on_the_map() {
        // the paper's 1 m cells, and the same map in 5 cm cells (an inflation many cells wide)
        let coarse = shared_types::grid::paper();
        let fine = upsampled(&coarse, 20);
        for (map, grid, start, goal) in [
            (
                "paper",
                coarse,
                Point::new(3.0, 3.0),
                Point::new(28.0, 20.0),
            ),
            (
                "paper at 5 cm",
                fine,
                Point::new(3.0, 3.0),
                Point::new(28.0, 20.0),
            ),
        ] {
            let (w, h) = (grid.info.width, grid.info.height);
            // a box a third of the way in, a few scattered cells (some twice, some on the
            // edges, some on obstacles already)
            let (bc, br) = (w / 3, h / 3);
            let mut cells: Vec<(usize, usize)> = (bc..bc + w / 10)
                .flat_map(|c| (br..br + h / 10).map(move |r| (c, r)))
                .collect();
            cells.extend([
                (0, 0),
                (w - 1, h / 2),
                (w / 2, h - 1),
                (w / 2, h / 2),
                (w / 2, h / 2),
            ]);
            let mut marked = grid.clone();
            for &(c, r) in &cells {
                marked.cells[r * w + c] = shared_types::grid::OCCUPIED;
            }
            for algorithm in [Algorithm::Traditional, Algorithm::Improved] {
                let config = GlobalPlannerConfig {
                    algorithm,
                    lethal_radius_m: 0.2,
                    inflation_radius_m: 0.6,
                    ..GlobalPlannerConfig::default()
                };
                let base = Planner::new(&grid, config.clone()).unwrap();
                let mut fresh = Planner::new(&marked, config).unwrap();
                let mut added = base.with_obstacles(&cells);
                assert_eq!(added.costmap.blocked, fresh.costmap.blocked, "{map}");
                assert_eq!(added.costmap.obstacle, fresh.costmap.obstacle, "{map}");
                assert_eq!(added.costmap.safety, fresh.costmap.safety, "{map}");
                let cost = (&added.costmap.inflation_cost, &fresh.costmap.inflation_cost);
                assert!(cost.0 == cost.1, "{map}: the inflation costs differ");
                assert_eq!(
                    added.search.free_moves(),
                    fresh.search.free_moves(),
                    "{map}"
                );
                assert_eq!(
                    added.plan(start, goal).unwrap().path,
                    fresh.plan(start, goal).unwrap().path,
                    "{map}"
                );
            }
        }
    }

    #[test]
    fn tiny_map_traditional_and_improved() {
        let g = grid(&[
            "......", //
            ".####.", //
            "......", //
        ]);
        let mut t = Planner::new(&g, GlobalPlannerConfig::traditional()).unwrap();
        let p = t.plan(centre(0, 0), centre(5, 2)).unwrap();
        // around the wall: 5 along the bottom... optimal 8-connected length
        let opt = 3.0 + 2.0 * 2f64.sqrt(); // (0,0)->(5,0) diagonal up twice at the end is blocked by no-corner-cutting
        assert!(p.raw_metrics().length_m <= 5.0 + 2.0 + 1e-9);
        assert!(p.raw_metrics().length_m >= opt - 1e-9);
        let mut i = Planner::new(
            &g,
            GlobalPlannerConfig {
                safety_weight: 0.0,
                optimize: false,
                ..GlobalPlannerConfig::default()
            },
        )
        .unwrap();
        let q = i.plan(centre(0, 0), centre(5, 2)).unwrap();
        assert!(q.raw_metrics().length_m <= p.raw_metrics().length_m + 1e-9);
    }

    #[test]
    fn no_corner_cutting() {
        let g = grid(&[
            ".#", //
            "#.", //
        ]);
        let mut t = Planner::new(&g, GlobalPlannerConfig::traditional()).unwrap();
        assert!(matches!(
            t.plan(centre(0, 1), centre(1, 0)),
            Err(PlanError::NoPath { .. })
        ));
    }

    #[test]
    fn errors_for_bad_start_and_goal() {
        let g = grid(&["..#"]);
        let mut t = Planner::new(&g, GlobalPlannerConfig::traditional()).unwrap();
        assert!(matches!(
            t.plan(Point::new(-1.0, 0.5), centre(0, 0)),
            Err(PlanError::StartOutsideMap { .. })
        ));
        assert!(matches!(
            t.plan(centre(0, 0), Point::new(9.0, 0.5)),
            Err(PlanError::GoalOutsideMap { .. })
        ));
        assert!(matches!(
            t.plan(centre(2, 0), centre(0, 0)),
            Err(PlanError::StartOccupied { .. })
        ));
        assert!(matches!(
            t.plan(centre(0, 0), centre(2, 0)),
            Err(PlanError::GoalOccupied { .. })
        ));
    }

    #[test]
    fn iteration_limit_is_reported() {
        let g = grid(&["..........", ".........."]);
        let cfg = GlobalPlannerConfig {
            max_expansions: 3,
            ..GlobalPlannerConfig::traditional()
        };
        let mut t = Planner::new(&g, cfg).unwrap();
        assert_eq!(
            t.plan(centre(0, 0), centre(9, 1)),
            Err(PlanError::IterationLimit { expansions: 3 })
        );
    }

    #[test]
    fn optimised_path_is_shorter_and_has_fewer_points() {
        let g = grid(&[
            "..........", //
            "..........", //
            "....##....", //
            "..........", //
            "..........", //
        ]);
        let mut p = Planner::new(&g, GlobalPlannerConfig::default()).unwrap();
        let plan = p.plan(centre(0, 0), centre(9, 4)).unwrap();
        let (raw, opt) = (plan.raw_metrics(), plan.metrics());
        assert!(opt.points < raw.points, "{raw:?} {opt:?}");
        assert!(opt.length_m <= raw.length_m + 1e-9);
        // every optimised segment keeps its clearance, or is a straight run of the raw path
        let key = optimize::remove_collinear(&plan.raw);
        let mut c = optimize::Clearance::new(p.costmap());
        for w in plan.path.windows(2) {
            assert!(
                c.segment_clear(w[0], w[1], 0.5) || key.windows(2).any(|k| k == w),
                "{w:?}"
            );
        }
    }

    #[test]
    fn inflation_keeps_the_body_off_the_walls() {
        let g = grid(&[
            "..........", //
            "..........", //
            "....##....", //
            "..........", //
            "..........", //
        ]);
        // distance from a cell centre to the nearest obstacle square
        let clearance = |p: &Point| -> f64 {
            let mut best = f64::INFINITY;
            for r in 0..g.info.height {
                for c in 0..g.info.width {
                    if g.get(c, r) == 100 {
                        let (cx, cy) = g.info.cell_center(c, r);
                        let dx = ((p.x - cx).abs() - 0.5).max(0.0);
                        let dy = ((p.y - cy).abs() - 0.5).max(0.0);
                        best = best.min(dx.hypot(dy));
                    }
                }
            }
            best
        };
        let closest = |inflation: f64| {
            let config = GlobalPlannerConfig {
                lethal_radius_m: inflation,
                optimize: false,
                ..GlobalPlannerConfig::default()
            };
            let plan = Planner::new(&g, config)
                .unwrap()
                .plan(centre(0, 2), centre(9, 2))
                .unwrap();
            plan.raw.iter().map(clearance).fold(f64::INFINITY, f64::min)
        };
        assert!(closest(0.0) < 0.6);
        assert!(closest(0.6) >= 0.6);
    }

    /// A 6 x 4 m room in 5 cm cells, split by a wall across its middle (x = 3 m) with an
    /// opening of `narrow` \[m\] near its bottom and, when given, one of `wide` near its top.
    fn walled_room(narrow: f64, wide: Option<f64>) -> OccupancyGrid {
        let res = 0.05;
        let (w, h) = (120, 80);
        let open = |y: f64| {
            (0.5..0.5 + narrow).contains(&y) || wide.is_some_and(|d| (3.0..3.0 + d).contains(&y))
        };
        let cells = (0..h)
            .flat_map(|r| {
                (0..w).map(move |c| {
                    let y = (r as f64 + 0.5) * res;
                    let wall = (58..62).contains(&c) && !open(y);
                    if wall {
                        shared_types::grid::OCCUPIED
                    } else {
                        0
                    }
                })
            })
            .collect();
        let info = GridInfo {
            width: w,
            height: h,
            resolution: res,
            origin: Pose2D::default(),
        };
        OccupancyGrid { info, cells }
    }

    /// The paper's robot (radius 0.2 m) with the launch file's margins: lethal at its radius,
    /// the inflation cost out to radius + safety margin + path margin (0.35 m).
    fn robot_planner(grid: &OccupancyGrid, lethal: f64) -> Planner {
        let config = GlobalPlannerConfig {
            lethal_radius_m: lethal,
            inflation_radius_m: 0.35,
            ..GlobalPlannerConfig::default()
        };
        Planner::new(grid, config).unwrap()
    }

    #[test]
    fn a_gap_the_robot_fits_through_is_planned_though_it_is_narrower_than_the_inflation() {
        // 0.5 m: the robot's 0.4 m fits; twice the old lethal inflation (0.7 m) does not
        let room = walled_room(0.5, None);
        let (start, goal) = (Point::new(1.0, 1.0), Point::new(5.0, 1.0));
        let plan = robot_planner(&room, 0.2).plan(start, goal).unwrap();
        let through = plan.raw.iter().find(|p| (p.x - 3.0).abs() < 0.05).unwrap();
        assert!((0.5..1.0).contains(&through.y), "{through:?}");
        // inflated as lethal all the way out, it is refused
        let refused = robot_planner(&room, 0.35).plan(start, goal);
        assert!(
            matches!(refused, Err(PlanError::NoPath { .. })),
            "{refused:?}"
        );
        // too narrow for the robot's body: no plan either
        let closed = walled_room(0.35, None);
        let refused = robot_planner(&closed, 0.2).plan(start, goal);
        assert!(
            matches!(refused, Err(PlanError::NoPath { .. })),
            "{refused:?}"
        );
    }

    #[test]
    fn the_inflation_cost_keeps_the_path_off_obstacles_where_it_can_and_prefers_a_wide_way() {
        let room = walled_room(0.5, Some(1.0));
        // the narrow opening is on the straight line, the wide one 2.5 m up the wall
        let (start, goal) = (Point::new(1.0, 1.5), Point::new(5.0, 1.5));
        let mut planner = robot_planner(&room, 0.2);
        let plan = planner.plan(start, goal).unwrap();
        let through = plan.raw.iter().find(|p| (p.x - 3.0).abs() < 0.05).unwrap();
        assert!(
            through.y > 3.0,
            "the wide way, not the tight one: {through:?}"
        );
        // no cost, the shorter tight way
        let mut uncosted = Planner::new(
            &room,
            GlobalPlannerConfig {
                lethal_radius_m: 0.2,
                ..GlobalPlannerConfig::default()
            },
        )
        .unwrap();
        let plan = uncosted.plan(start, goal).unwrap();
        let through = plan.raw.iter().find(|p| (p.x - 3.0).abs() < 0.05).unwrap();
        assert!(through.y < 1.0, "{through:?}");
        // in the open room, the costed path keeps out of the band everywhere
        let plan = planner
            .plan(Point::new(0.5, 3.5), Point::new(2.5, 0.5))
            .unwrap();
        let cm = planner.costmap();
        for p in &plan.raw {
            let (c, r) = cm.info.world_to_cell(p.x, p.y).unwrap();
            assert_eq!(cm.inflation_cost[cm.index(c, r)], 0.0, "{p:?}");
        }
    }

    #[test]
    fn the_obstacle_layer_s_marks_keep_the_whole_inflation_radius_the_map_s_obstacles_less() {
        let room = walled_room(0.5, None);
        let mut config = GlobalPlannerConfig {
            lethal_radius_m: 0.2,
            inflation_radius_m: 0.35,
            ..GlobalPlannerConfig::default()
        };
        config.obstacle_layer.lethal_radius_m = 0.35;
        let planner = Planner::new(&room, config).unwrap();
        // a mark in the open left half, at cell (20, 60)
        let marked = planner.with_obstacles(&[(20, 60)]);
        let cm = marked.costmap();
        // 0.275 m from the mark's square: blocked; the same distance from the wall is not
        assert!(cm.blocked[cm.index(26, 60)]);
        assert!(!cm.blocked[cm.index(52, 40)]);
        assert!(cm.inflation_cost[cm.index(52, 40)] > 0.0);
        // beyond the inflation radius of the mark: free and costless
        assert!(!cm.blocked[cm.index(28, 60)]);
        assert_eq!(cm.inflation_cost[cm.index(28, 60)], 0.0);
    }

    #[test]
    fn the_inflation_cost_falls_from_the_lethal_radius_to_the_inflation_radius() {
        let room = walled_room(0.5, None);
        let planner = robot_planner(&room, 0.2);
        let cm = planner.costmap();
        // along a row in the open part of the wall (y = 2 m): the wall's squares end at x = 2.9
        let row = 40;
        let cost = |col: usize| cm.inflation_cost[cm.index(col, row)];
        let blocked = |col: usize| cm.blocked[cm.index(col, row)];
        // centre 0.175 m from the wall: lethal
        assert!(blocked(54));
        // 0.225 m: the band's first cell, exp(-10 * 0.025)
        assert!(!blocked(53));
        assert!((cost(53) - (-0.25f32).exp()).abs() < 1e-5, "{}", cost(53));
        // 0.325 m: still in the band, cheaper
        assert!(cost(51) > 0.0 && cost(51) < cost(52) && cost(52) < cost(53));
        // 0.375 m: beyond the inflation radius
        assert_eq!(cost(50), 0.0);
    }
}
