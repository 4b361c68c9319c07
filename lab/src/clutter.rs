//! Cluttered fields made the way the BARN benchmark makes them (Perille et al., "Benchmarking
//! Metric Ground Navigation", SSRR 2020), and `lab experiment clutter`, which drives the stack
//! through them in lockstep and scores each run with BARN's metric.
//!
//! A field is a 30 x 30 grid of 0.15 m cells grown by a cellular automaton: each cell starts
//! occupied with the fill rate, the rows along both sides are walls, and each smoothing pass
//! fills a cell with more than four occupied neighbours and empties one with fewer than two
//! (neighbours beyond the side walls count as occupied). The robot crosses the field along its
//! columns: it starts `lead_in_m` before it and its goal lies `goal_ahead_m` ahead of the
//! start, in a corridor walled on both sides, so the only way is through. A field is kept only
//! when the global planner finds a path through it for the robot. BARN's 300 worlds are 25 per
//! fill rate (0.15, 0.20, 0.25, 0.30) and smoothing count (2, 3, 4); `worlds` cycles through
//! the same twelve settings.

use crate::trials::{self, SplitMix64, Trial};
use anyhow::Context;
use global_planner::{GlobalPlannerConfig, Planner, Point};
use launch::launch_file::LaunchFile;
use local_planner::obstacles::DistanceField;
use serde_json::{json, Value};
use shared_types::grid::{GridInfo, OccupancyGrid, FREE, OCCUPIED};
use std::path::Path;

/// How fields are made and where the robot drives across them.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldSpec {
    /// Cells along each side of the field (BARN: 30).
    pub cells: usize,
    /// Side of a field cell \[m\] (BARN: 0.15).
    pub cell_m: f64,
    /// The map's resolution \[m\]; a field cell is a whole number of map cells.
    pub resolution: f64,
    /// Where the robot starts, before the field \[m\] (BARN: 2).
    pub lead_in_m: f64,
    /// How far ahead of the start the goal lies \[m\] (BARN: 10).
    pub goal_ahead_m: f64,
    /// The fill rates and smoothing counts the worlds cycle through (BARN's twelve).
    pub settings: Vec<(f64, u32)>,
}

impl Default for FieldSpec {
    fn default() -> Self {
        let settings = [0.15, 0.20, 0.25, 0.30]
            .into_iter()
            .flat_map(|fill| (2..=4).map(move |smoothing| (fill, smoothing)))
            .collect();
        FieldSpec {
            cells: 30,
            cell_m: 0.15,
            resolution: 0.05,
            lead_in_m: 2.0,
            goal_ahead_m: 10.0,
            settings,
        }
    }
}

/// One cluttered world: its field, the map made of it, and the drive across it.
#[derive(Debug, Clone)]
pub struct World {
    /// Its number in the sequence (the seed's draw), from 0.
    pub index: usize,
    /// The fill rate and the smoothing passes it was grown with.
    pub fill_rate: f64,
    /// Smoothing passes.
    pub smoothing: u32,
    /// The occupancy grid: the corridor with the field in it.
    pub grid: OccupancyGrid,
    /// Start pose [x, y, yaw] (facing the goal).
    pub start: [f64; 3],
    /// Goal [x, y].
    pub goal: [f64; 2],
    /// The global planner's path length for the robot \[m\].
    pub path_length_m: f64,
    /// The least clearance of that path from the field's obstacles \[m\].
    pub path_clearance_m: f64,
    /// No path exists with obstacles inflated as lethal by the whole inflation radius (the
    /// robot's radius and every margin): a world a planner without the inflation cost refuses.
    pub closed_to_full_inflation: bool,
    /// How hard the world is: the mean over the path's points of the robot's radius over the
    /// point's clearance (1 when touching), times the path's tortuosity (its length over the
    /// straight line). Two of BARN's five difficulty measures, combined.
    pub difficulty: f64,
}

/// A field of `spec.cells` squared cells (row-major, row 0 along one side wall), true where
/// occupied, grown from `rng` with `fill_rate` and `smoothing` passes.
pub fn grow_field(
    spec: &FieldSpec,
    fill_rate: f64,
    smoothing: u32,
    rng: &mut SplitMix64,
) -> Vec<bool> {
    let n = spec.cells;
    let side_wall = |r: usize| r == 0 || r == n - 1;
    let mut field: Vec<bool> = (0..n * n)
        .map(|i| side_wall(i / n) || rng.uniform(0.0, 1.0) < fill_rate)
        .collect();
    for _ in 0..smoothing {
        let neighbours = |field: &[bool], r: usize, c: usize| -> u32 {
            let mut count = 0;
            for dr in -1i64..=1 {
                for dc in -1i64..=1 {
                    if (dr, dc) == (0, 0) {
                        continue;
                    }
                    let (rr, cc) = (r as i64 + dr, c as i64 + dc);
                    if rr < 0 || rr >= n as i64 {
                        count += 1; // beyond a side wall
                    } else if cc >= 0 && cc < n as i64 {
                        count += field[rr as usize * n + cc as usize] as u32;
                    }
                }
            }
            count
        };
        let next: Vec<bool> = (0..n * n)
            .map(|i| match neighbours(&field, i / n, i % n) {
                k if k > 4 => true,
                k if k < 2 => false,
                _ => field[i],
            })
            .collect();
        field = next;
    }
    field
}

/// Makes sure a robot `kernel` field cells wide can cross `field` from its first column to its
/// last, as BARN's generator does: in the robot's configuration space (the cells whose
/// `kernel` x `kernel` window is free), if the largest region touching the first column and
/// the largest touching the last are apart, the rightmost cell of the first is joined to the
/// leftmost cell of the second by a straight run along the rows and then along the columns,
/// every window on the way cleared. Returns how many field cells it cleared.
pub fn connect_across(spec: &FieldSpec, field: &mut [bool], kernel: usize) -> usize {
    let n = spec.cells;
    let m = n + 1 - kernel; // configuration-space side
    let window_free = |field: &[bool], r: usize, c: usize| {
        (r..r + kernel).all(|rr| (c..c + kernel).all(|cc| !field[rr * n + cc]))
    };
    let cspace: Vec<bool> = (0..m * m)
        .map(|i| window_free(field, i / m, i % m))
        .collect();
    // the largest 4-connected free region with a cell in column `col`
    let largest_touching = |col: usize| -> Vec<bool> {
        let mut best: Vec<bool> = vec![false; m * m];
        let mut best_size = 0;
        for r in 0..m {
            if !cspace[r * m + col] || best[r * m + col] {
                continue;
            }
            let mut region = vec![false; m * m];
            let mut stack = vec![(r, col)];
            region[r * m + col] = true;
            let mut size = 0;
            while let Some((rr, cc)) = stack.pop() {
                size += 1;
                let near = [
                    (rr.wrapping_sub(1), cc),
                    (rr + 1, cc),
                    (rr, cc.wrapping_sub(1)),
                    (rr, cc + 1),
                ];
                for (nr, nc) in near {
                    if nr < m && nc < m && cspace[nr * m + nc] && !region[nr * m + nc] {
                        region[nr * m + nc] = true;
                        stack.push((nr, nc));
                    }
                }
            }
            if size > best_size {
                (best, best_size) = (region, size);
            }
        }
        best
    };
    let (left, right) = (largest_touching(0), largest_touching(m - 1));
    let left_cells = || (0..m * m).filter(|&i| left[i]);
    let right_cells = || (0..m * m).filter(|&i| right[i]);
    if left_cells().any(|i| right[i]) {
        return 0;
    }
    // from the middle row when a side has no free cell at all
    let a = left_cells()
        .max_by_key(|&i| i % m)
        .map_or((m / 2, 0), |i| (i / m, i % m));
    let b = right_cells()
        .min_by_key(|&i| i % m)
        .map_or((m / 2, m - 1), |i| (i / m, i % m));
    let mut cleared = 0;
    let mut clear_window = |field: &mut [bool], r: usize, c: usize| {
        for rr in r..r + kernel {
            for cc in c..c + kernel {
                // the side walls stay
                if rr > 0 && rr < n - 1 && field[rr * n + cc] {
                    field[rr * n + cc] = false;
                    cleared += 1;
                }
            }
        }
    };
    let (lo, hi) = (a.1.min(b.1), a.1.max(b.1));
    for c in lo..=hi {
        clear_window(field, a.0, c);
    }
    let (lo, hi) = (a.0.min(b.0), a.0.max(b.0));
    for r in lo..=hi {
        clear_window(field, r, b.1);
    }
    cleared
}

/// The map of `field`: a corridor as wide as the field, walled along both sides and at both
/// ends, the field `lead_in_m` after the start; and the start and the goal, on its centre line.
pub fn corridor_map(spec: &FieldSpec, field: &[bool]) -> (OccupancyGrid, [f64; 3], [f64; 2]) {
    let n = spec.cells;
    let k = (spec.cell_m / spec.resolution).round() as usize;
    let res = spec.resolution;
    let field_m = n as f64 * spec.cell_m;
    // the start half a metre from the back wall; the map ends a metre past the goal
    let start_x = 0.5;
    let field_x = start_x + spec.lead_in_m;
    let goal_x = start_x + spec.goal_ahead_m;
    let width = ((goal_x + 1.0) / res).ceil() as usize;
    let height = n * k;
    let field_col = (field_x / res).round() as usize;
    let mut cells = vec![FREE; width * height];
    for row in 0..height {
        for col in 0..width {
            let (fr, in_field) = (row / k, (field_col..field_col + n * k).contains(&col));
            let occupied = if in_field {
                field[fr * n + (col - field_col) / k]
            } else {
                // the side walls (the field's first and last rows) and the end walls
                fr == 0 || fr == n - 1 || col < k || col >= width - k
            };
            if occupied {
                cells[row * width + col] = OCCUPIED;
            }
        }
    }
    let info = GridInfo {
        width,
        height,
        resolution: res,
        origin: Default::default(),
    };
    let y = field_m / 2.0;
    (
        OccupancyGrid { info, cells },
        [start_x, y, 0.0],
        [goal_x, y],
    )
}

/// Up to `count` worlds from `seed`, each field joined across for the robot
/// ([`connect_across`], its kernel the robot's diameter plus the lethal margin in field
/// cells) and kept when `planner`'s configuration (the robot's) finds a path through it, each
/// with its difficulty for a robot of `radius` \[m\]; worlds without a path are drawn again, at
/// most `count * 20` draws in all.
pub fn worlds(
    spec: &FieldSpec,
    planner: &GlobalPlannerConfig,
    radius: f64,
    count: usize,
    seed: u64,
) -> anyhow::Result<Vec<World>> {
    let mut rng = SplitMix64::new(seed);
    let kernel = ((2.0 * planner.lethal_radius_m.max(radius)) / spec.cell_m).ceil() as usize;
    let kernel = kernel.clamp(1, spec.cells - 2);
    let mut out = Vec::new();
    for draw in 0..count * 20 {
        if out.len() == count {
            break;
        }
        let (fill_rate, smoothing) = spec.settings[out.len() % spec.settings.len()];
        let mut field = grow_field(spec, fill_rate, smoothing, &mut rng);
        connect_across(spec, &mut field, kernel);
        let (grid, start, goal) = corridor_map(spec, &field);
        let mut p = Planner::new(&grid, planner.clone())?;
        let Ok(plan) = p.plan(Point::new(start[0], start[1]), Point::new(goal[0], goal[1])) else {
            continue;
        };
        let m = plan.metrics();
        let full = GlobalPlannerConfig {
            lethal_radius_m: planner.keep_off_m(),
            ..planner.clone()
        };
        let closed_to_full_inflation = Planner::new(&grid, full)?
            .plan(Point::new(start[0], start[1]), Point::new(goal[0], goal[1]))
            .is_err();
        let field_of = DistanceField::new(&grid, planner.occupied_threshold);
        let clearances: Vec<f64> = densified(&plan.path, spec.resolution)
            .iter()
            .map(|q| field_of.clearance(q.x, q.y))
            .collect();
        let inverse = clearances.iter().map(|&d| radius / d.max(1e-3));
        let mean_inverse = inverse.sum::<f64>() / clearances.len().max(1) as f64;
        let straight = (goal[0] - start[0]).hypot(goal[1] - start[1]);
        out.push(World {
            index: draw,
            fill_rate,
            smoothing,
            grid,
            start,
            goal,
            path_length_m: m.length_m,
            path_clearance_m: clearances.iter().copied().fold(f64::INFINITY, f64::min),
            closed_to_full_inflation,
            difficulty: mean_inverse * m.length_m / straight,
        });
    }
    Ok(out)
}

/// Points along `path` no more than `step` apart.
fn densified(path: &[Point], step: f64) -> Vec<Point> {
    let mut out = Vec::new();
    for w in path.windows(2) {
        let n = (w[0].distance(&w[1]) / step).ceil().max(1.0) as usize;
        out.extend((0..n).map(|i| {
            let f = i as f64 / n as f64;
            Point::new(
                w[0].x + f * (w[1].x - w[0].x),
                w[0].y + f * (w[1].y - w[0].y),
            )
        }));
    }
    out.extend(path.last().copied());
    out
}

/// BARN's score of one run: success times the optimal time over the run's time clipped to
/// between two and eight optimal times, where the optimal time is the path length at
/// `reference_speed` (BARN: 2 m/s). 0 for a run that failed.
pub fn barn_metric(success: bool, time_s: f64, path_length_m: f64, reference_speed: f64) -> f64 {
    if !success {
        return 0.0;
    }
    let optimal = path_length_m / reference_speed;
    optimal / time_s.clamp(2.0 * optimal, 8.0 * optimal)
}

/// A robot the experiment drives through the worlds, with a Jackal's speed.
#[derive(Debug, Clone, PartialEq)]
pub struct ClutterRobot {
    /// A name for folders and tables.
    pub name: String,
    /// Its `[robot]` table (footprint and hardware limits); the local planner drives at them.
    pub robot: launch::launch_file::RobotSpec,
}

impl ClutterRobot {
    /// A Jackal-sized rectangle, 0.42 x 0.33 m about its centre, with a Jackal's limits (as
    /// [`ClutterRobot::jackal_circle`]).
    pub fn jackal_rectangle() -> Self {
        let circle = Self::jackal_circle();
        ClutterRobot {
            name: "rectangle-0.42x0.33".into(),
            robot: launch::launch_file::RobotSpec {
                radius: None,
                footprint: vec![
                    [0.21, 0.165],
                    [-0.21, 0.165],
                    [-0.21, -0.165],
                    [0.21, -0.165],
                ],
                ..circle.robot
            },
        }
    }

    /// The robots `--robot` names: `rectangle`, `circle`, or both (`None`), rectangle first.
    pub fn named(name: Option<&str>) -> anyhow::Result<Vec<Self>> {
        match name {
            None => Ok(vec![Self::jackal_rectangle(), Self::jackal_circle()]),
            Some("rectangle") => Ok(vec![Self::jackal_rectangle()]),
            Some("circle") => Ok(vec![Self::jackal_circle()]),
            Some(other) => anyhow::bail!(
                "--robot {other:?}: the clutter robots are `rectangle` (0.42 x 0.33 m) and \
                 `circle` (0.27 m)"
            ),
        }
    }

    /// The circumscribed circle of a 0.42 x 0.33 m base (0.27 m) with a Jackal's limits:
    /// 2 m/s, 2 rad/s, 2 m/s^2 and 4 rad/s^2.
    pub fn jackal_circle() -> Self {
        ClutterRobot {
            name: "circle-0.27".into(),
            robot: launch::launch_file::RobotSpec {
                radius: Some(0.27),
                max_v: 2.0,
                max_w: 2.0,
                acc_v: 2.0,
                acc_w: 4.0,
                ..Default::default()
            },
        }
    }

    /// `base` driving this robot: its `[robot]`, and the local planner at its limits.
    pub fn launch_file(&self, base: &LaunchFile) -> anyhow::Result<LaunchFile> {
        let mut lf = base.clone();
        lf.robot = self.robot.clone();
        let (r, lp) = (&lf.robot, &mut lf.local_planner);
        (lp.max_v, lp.max_w, lp.acc_v, lp.acc_w) = (r.max_v, r.max_w, r.acc_v, r.acc_w);
        lf.apply_robot();
        lf.validate()?;
        Ok(lf)
    }
}

/// How one drive through one world ended.
#[derive(Debug, Clone)]
pub struct ClutterRun {
    /// The robot's name.
    pub robot: String,
    /// The world (its map dropped).
    pub world: World,
    /// The run's report.json.
    pub report: Value,
    /// BARN's metric of the run.
    pub metric: f64,
}

impl ClutterRun {
    /// Reached with no collision.
    pub fn success(&self) -> bool {
        succeeded(&self.report)
    }
}

/// BARN's success: a run whose `report` says it reached the goal and touched nothing.
fn succeeded(report: &Value) -> bool {
    report["outcome"] == "reached" && report["collisions"].as_u64() == Some(0)
}

/// Simulated time a drive through a world may take (BARN: 100 s).
pub const TIME_LIMIT_S: f64 = 100.0;

/// BARN's reference speed for the optimal time \[m/s\].
pub const REFERENCE_SPEED: f64 = 2.0;

/// `lab experiment clutter`: `count` worlds from `seed` for each of `robots` (the worlds each
/// robot's planner finds a way through), driven with `base` in lockstep, two at a time; the
/// maps in `out/<robot>/`, `clutter.json`, `clutter_metric.svg`.
pub fn experiment(
    base: &LaunchFile,
    robots: &[ClutterRobot],
    count: usize,
    seed: u64,
    out: &Path,
) -> anyhow::Result<Vec<ClutterRun>> {
    let spec = FieldSpec::default();
    let parallel = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(2);
    let mut runs = Vec::new();
    for robot in robots {
        let mut lf = robot.launch_file(base)?;
        lf.time_limit_s = TIME_LIMIT_S;
        let dir = out.join(&robot.name);
        std::fs::create_dir_all(&dir).with_context(|| dir.display().to_string())?;
        let worlds = worlds(&spec, &lf.global_planner, robot.robot.radius(), count, seed)?;
        let mut drives = Vec::new();
        for w in &worlds {
            let name = format!("world{:03}", w.index);
            let yaml = dir.join(format!("{name}.yaml"));
            map_server::ros::save(&w.grid, &yaml).with_context(|| yaml.display().to_string())?;
            let mut world_lf = lf.clone();
            world_lf.map = std::fs::canonicalize(&yaml)?.to_string_lossy().into_owned();
            let trial = Trial {
                name,
                start: w.start,
                goal: w.goal,
                obstacles: Vec::new(),
            };
            drives.push((world_lf, trial));
        }
        let results = trials::run_each(&drives, &dir, parallel)?;
        for (w, r) in worlds.into_iter().zip(results) {
            let success = succeeded(&r.report);
            let time = r.report["sim_time_s"].as_f64().unwrap_or(f64::INFINITY);
            let metric = barn_metric(success, time, w.path_length_m, REFERENCE_SPEED);
            let world = World {
                grid: OccupancyGrid {
                    info: w.grid.info,
                    cells: Vec::new(),
                },
                ..w
            };
            runs.push(ClutterRun {
                robot: robot.name.clone(),
                world,
                report: r.report,
                metric,
            });
        }
    }
    std::fs::write(
        out.join("clutter.json"),
        serde_json::to_string_pretty(&clutter_json(&runs))? + "\n",
    )?;
    let groups: Vec<(String, Vec<f64>)> = robots
        .iter()
        .map(|r| {
            let m = runs.iter().filter(|c| c.robot == r.name).map(|c| c.metric);
            (r.name.clone(), m.collect())
        })
        .collect();
    let svg = crate::boxplot::render("BARN metric per world (higher is better)", &groups, 0.0);
    std::fs::write(out.join("clutter_metric.svg"), svg)?;
    Ok(runs)
}

/// `clutter.json`: every run with its world and how it ended.
pub fn clutter_json(runs: &[ClutterRun]) -> Value {
    let runs: Vec<Value> = runs
        .iter()
        .map(|c| {
            let w = &c.world;
            json!({
                "robot": c.robot,
                "world": w.index,
                "fill_rate": w.fill_rate,
                "smoothing": w.smoothing,
                "difficulty": w.difficulty,
                "path_length_m": w.path_length_m,
                "path_clearance_m": w.path_clearance_m,
                "closed_to_full_inflation": w.closed_to_full_inflation,
                "outcome": c.report["outcome"],
                "reason": c.report["reason"],
                "collisions": c.report["collisions"],
                "sim_time_s": c.report["sim_time_s"],
                "metric": c.metric,
            })
        })
        .collect();
    json!({ "runs": runs })
}

/// The table `lab experiment clutter` prints: per robot, success, collisions, timeouts and
/// the mean metric, the worlds ordered by difficulty in fifths, and every run that failed.
pub fn clutter_table(runs: &[ClutterRun]) -> String {
    let mut s = String::new();
    let mut robots: Vec<&str> = runs.iter().map(|c| c.robot.as_str()).collect();
    robots.dedup();
    for robot in robots {
        let mut mine: Vec<&ClutterRun> = runs.iter().filter(|c| c.robot == robot).collect();
        let n = mine.len().max(1) as f64;
        let count = |f: &dyn Fn(&ClutterRun) -> bool| mine.iter().filter(|c| f(c)).count();
        let success = count(&|c| c.success());
        let collided = count(&|c| c.report["collisions"].as_u64().unwrap_or(0) > 0);
        let timeouts = count(&|c| c.report["outcome"] == "timeout");
        let mean = mine.iter().map(|c| c.metric).sum::<f64>() / n;
        let closed = count(&|c| c.world.closed_to_full_inflation);
        let closed_ok = count(&|c| c.world.closed_to_full_inflation && c.success());
        s += &format!(
            "{robot}: {} worlds, success {success} ({:.1} %), collisions {collided}, \
             timeouts {timeouts}, mean BARN metric {mean:.3}\n    {closed} worlds have no \
             way through for a planner inflating by the radius and every margin as lethal; \
             {closed_ok} of them crossed\n",
            mine.len(),
            100.0 * success as f64 / n
        );
        mine.sort_by(|a, b| a.world.difficulty.total_cmp(&b.world.difficulty));
        let fifth = mine.len().div_ceil(5).max(1);
        for (k, chunk) in mine.chunks(fifth).enumerate() {
            let ok = chunk.iter().filter(|c| c.success()).count();
            let metric = chunk.iter().map(|c| c.metric).sum::<f64>() / chunk.len() as f64;
            s += &format!(
                "    difficulty {:.2}-{:.2} (fifth {}): success {ok}/{}, mean metric {metric:.3}\n",
                chunk[0].world.difficulty,
                chunk[chunk.len() - 1].world.difficulty,
                k + 1,
                chunk.len()
            );
        }
        for c in mine.iter().filter(|c| !c.success()) {
            s += &format!(
                "    world{:03} (fill {:.2}, smoothing {}, difficulty {:.2}): {} {}\n",
                c.world.index,
                c.world.fill_rate,
                c.world.smoothing,
                c.world.difficulty,
                c.report["outcome"].as_str().unwrap_or("?"),
                c.report["reason"].as_str().unwrap_or("")
            );
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_automaton_fills_crowded_cells_empties_lonely_ones_and_keeps_the_side_walls() {
        let spec = FieldSpec::default();
        let mut rng = SplitMix64::new(7);
        let raw = grow_field(&spec, 0.25, 0, &mut rng);
        let n = spec.cells;
        assert!((0..n).all(|c| raw[c] && raw[(n - 1) * n + c]), "side walls");
        let inner = raw[n..(n - 1) * n].iter().filter(|&&o| o).count() as f64;
        let share = inner / ((n - 2) * n) as f64;
        assert!((0.18..0.32).contains(&share), "fill {share}");
        // smoothing: every interior cell follows the rule from the grid before it
        let mut rng = SplitMix64::new(7);
        let once = grow_field(&spec, 0.25, 1, &mut rng);
        for r in 1..n - 1 {
            for c in 1..n - 1 {
                let k = (-1i64..=1)
                    .flat_map(|dr| (-1i64..=1).map(move |dc| (dr, dc)))
                    .filter(|&d| d != (0, 0))
                    .filter(|&(dr, dc)| {
                        raw[(r as i64 + dr) as usize * n + (c as i64 + dc) as usize]
                    })
                    .count();
                let expected = if k > 4 {
                    true
                } else if k < 2 {
                    false
                } else {
                    raw[r * n + c]
                };
                assert_eq!(once[r * n + c], expected, "cell ({r}, {c}) with {k}");
            }
        }
    }

    #[test]
    fn the_corridor_holds_the_field_and_leaves_no_way_around_it() {
        let spec = FieldSpec::default();
        // an empty field but for a wall across it with one gap of two cells (0.3 m)
        let n = spec.cells;
        let mut field = vec![false; n * n];
        for r in 0..n {
            field[r * n + 15] = !(14..16).contains(&r);
        }
        for c in 0..n {
            field[c] = true;
            field[(n - 1) * n + c] = true;
        }
        let (grid, start, goal) = corridor_map(&spec, &field);
        assert_eq!(grid.info.height, 90);
        assert_eq!((goal[0] - start[0], start[1]), (10.0, 2.25));
        // the gap is 0.3 m, its cell centres 0.125 m from a side: a lethal radius of 0.1 m
        // passes, one of 0.2 m does not
        let plan = |lethal: f64| {
            let config = GlobalPlannerConfig {
                lethal_radius_m: lethal,
                ..GlobalPlannerConfig::default()
            };
            Planner::new(&grid, config)
                .unwrap()
                .plan(Point::new(start[0], start[1]), Point::new(goal[0], goal[1]))
        };
        assert!(plan(0.1).is_ok());
        assert!(plan(0.2).is_err(), "a way around the field");
    }

    #[test]
    fn the_worlds_are_a_function_of_the_seed_and_all_have_a_path() {
        let spec = FieldSpec::default();
        let config = GlobalPlannerConfig {
            lethal_radius_m: 0.3,
            inflation_radius_m: 0.42,
            ..GlobalPlannerConfig::default()
        };
        let a = worlds(&spec, &config, 0.27, 6, 3).unwrap();
        let b = worlds(&spec, &config, 0.27, 6, 3).unwrap();
        assert_eq!(a.len(), 6);
        for (x, y) in a.iter().zip(&b) {
            assert_eq!(x.grid.cells, y.grid.cells);
            assert_eq!(x.index, y.index);
            assert!(x.path_length_m >= 10.0 - 1e-9);
            assert!(x.difficulty.is_finite() && x.difficulty > 0.0);
        }
        // the twelve settings in turn
        assert_eq!((a[0].fill_rate, a[0].smoothing), (0.15, 2));
        assert_eq!((a[4].fill_rate, a[4].smoothing), (0.20, 3));
    }

    #[test]
    fn a_field_closed_across_is_joined_by_a_run_as_wide_as_the_robot() {
        let spec = FieldSpec::default();
        let n = spec.cells;
        // a wall across the middle column, no gap
        let mut field: Vec<bool> = (0..n * n)
            .map(|i| i / n == 0 || i / n == n - 1 || i % n == 15)
            .collect();
        let cleared = connect_across(&spec, &mut field, 4);
        assert!(cleared > 0);
        assert!(
            field[n..(n - 1) * n].iter().any(|&o| o),
            "the rest of the wall stays"
        );
        let (grid, start, goal) = corridor_map(&spec, &field);
        // 4 cells (0.6 m) cleared: a lethal radius of 0.27 m passes
        let config = GlobalPlannerConfig {
            lethal_radius_m: 0.27,
            ..GlobalPlannerConfig::default()
        };
        let plan = Planner::new(&grid, config)
            .unwrap()
            .plan(Point::new(start[0], start[1]), Point::new(goal[0], goal[1]));
        assert!(plan.is_ok(), "{plan:?}");
        // an open field is left as it is
        let mut open: Vec<bool> = (0..n * n).map(|i| i / n == 0 || i / n == n - 1).collect();
        assert_eq!(connect_across(&spec, &mut open, 4), 0);
    }

    #[test]
    fn barn_s_metric_rewards_speed_between_two_and_eight_optimal_times() {
        // 10 m at 2 m/s: 5 s optimal
        assert_eq!(barn_metric(true, 8.0, 10.0, 2.0), 0.5);
        assert_eq!(barn_metric(true, 20.0, 10.0, 2.0), 0.25);
        assert_eq!(barn_metric(true, 100.0, 10.0, 2.0), 0.125);
        assert_eq!(barn_metric(false, 8.0, 10.0, 2.0), 0.0);
    }
}
