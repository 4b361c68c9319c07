//! Many runs of one launch file on generated scenarios: random start/goal pairs on a map, and
//! boxes parked on their global paths, run in lockstep through the real processes a few at a
//! time. What `lab experiment robustness` reports, and what the tests hold the stack to.

use global_planner::{Planner, Point};
use launch::launch_file::{Clock, LaunchFile};
use launch::run::{self, Overrides};
use local_planner::obstacles::DistanceField;
use serde_json::Value;
use shared_types::grid::OccupancyGrid;
use sim_base::ObstacleSpec;
use std::path::Path;

/// A small deterministic generator (SplitMix64): the same seed gives the same scenarios on
/// every machine.
#[derive(Debug, Clone)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// A generator started at `seed`.
    pub fn new(seed: u64) -> Self {
        SplitMix64(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A uniform number in `[lo, hi)`.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// One generated scenario: where the robot starts and where it goes, and what is parked.
#[derive(Debug, Clone, PartialEq)]
pub struct Trial {
    /// A name for the run's folder and the table.
    pub name: String,
    /// Start pose [x, y, yaw] [m, m, rad].
    pub start: [f64; 3],
    /// Goal [x, y] \[m\].
    pub goal: [f64; 2],
    /// Obstacles not on the map (for a parked box, one).
    pub obstacles: Vec<ObstacleSpec>,
}

/// What generating scenarios on a map needs to know of the robot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Clearances {
    /// The least clearance of a start or a goal from the map's obstacles \[m\].
    pub endpoint: f64,
    /// The least distance from a parked box's centre to the start and to the goal \[m\].
    pub box_to_endpoint: f64,
}

impl Clearances {
    /// For a global planner that inflates obstacles by `inflation` and a box of side
    /// `box_size`: the endpoints a little outside the inflation, and a box no nearer to them
    /// than its half diagonal, the inflation and half a metre.
    pub fn for_robot(inflation: f64, box_size: f64) -> Self {
        Clearances {
            endpoint: inflation + 0.05,
            box_to_endpoint: box_size * std::f64::consts::FRAC_1_SQRT_2 + inflation + 0.5,
        }
    }
}

/// `grid` with the cells a square box of side `size` at `centre` touches occupied.
pub fn grid_with_box(grid: &OccupancyGrid, centre: (f64, f64), size: f64) -> OccupancyGrid {
    let mut out = grid.clone();
    let info = grid.info;
    let half = (size + info.resolution) / 2.0;
    for r in 0..info.height {
        for c in 0..info.width {
            let (x, y) = info.cell_center(c, r);
            if (x - centre.0).abs() < half && (y - centre.1).abs() < half {
                out.cells[info.index(c, r)] = shared_types::grid::OCCUPIED;
            }
        }
    }
    out
}

/// True when a box of side `size` parked at `centre` leaves a way from `trial`'s start to its
/// goal (so the robot can go around it, on either side or another way), and stands clear of
/// both.
pub fn box_leaves_a_way(
    lf: &LaunchFile,
    grid: &OccupancyGrid,
    trial: &Trial,
    centre: (f64, f64),
    size: f64,
    clear: &Clearances,
) -> bool {
    let near = |p: [f64; 2]| (p[0] - centre.0).hypot(p[1] - centre.1) < clear.box_to_endpoint;
    if near([trial.start[0], trial.start[1]]) || near(trial.goal) {
        return false;
    }
    let with_box = grid_with_box(grid, centre, size);
    global_path(lf, &with_box, [trial.start[0], trial.start[1]], trial.goal).is_some()
}

/// The global path `lf`'s planner finds from `start` to `goal` on `grid`, if any.
pub fn global_path(
    lf: &LaunchFile,
    grid: &OccupancyGrid,
    start: [f64; 2],
    goal: [f64; 2],
) -> Option<Vec<Point>> {
    let mut planner = Planner::new(grid, lf.global_planner.clone()).ok()?;
    let plan = planner
        .plan(Point::new(start[0], start[1]), Point::new(goal[0], goal[1]))
        .ok()?;
    Some(plan.path)
}

/// Random points tried for one free start or goal before a map counts as having no room.
const FREE_POINT_TRIES: usize = 100_000;

/// `n` random start/goal pairs on `grid`: both at least `clear.endpoint` from obstacles, at
/// least `min_distance` apart, the goal reachable by `lf`'s global planner; any start yaw.
pub fn random_pairs(
    lf: &LaunchFile,
    grid: &OccupancyGrid,
    n: usize,
    seed: u64,
    clear: &Clearances,
    min_distance: f64,
) -> Vec<Trial> {
    let field = DistanceField::new(grid, lf.local_planner.occupied_threshold);
    let info = grid.info;
    let (w, h) = (
        info.width as f64 * info.resolution,
        info.height as f64 * info.resolution,
    );
    let mut rng = SplitMix64::new(seed);
    // a map with (almost) no room for the robot gives no pairs rather than no answer
    let free_point = |rng: &mut SplitMix64| {
        (0..FREE_POINT_TRIES).find_map(|_| {
            let (gx, gy) = (rng.uniform(0.0, w), rng.uniform(0.0, h));
            let (x, y) = info.grid_to_world(gx, gy);
            (field.clearance(x, y) >= clear.endpoint).then_some([x, y])
        })
    };
    let mut out = Vec::new();
    let mut attempts = 0;
    while out.len() < n && attempts < 100 * n.max(1) {
        attempts += 1;
        let (Some(s), Some(g)) = (free_point(&mut rng), free_point(&mut rng)) else {
            break;
        };
        let yaw = rng.uniform(-std::f64::consts::PI, std::f64::consts::PI);
        if (s[0] - g[0]).hypot(s[1] - g[1]) < min_distance || global_path(lf, grid, s, g).is_none()
        {
            continue;
        }
        out.push(Trial {
            name: format!("pair{:02}", out.len()),
            start: [s[0], s[1], yaw],
            goal: g,
            obstacles: Vec::new(),
        });
    }
    out
}

/// The point `s` metres along `path`, and the path's direction there.
fn along(path: &[Point], s: f64) -> Option<((f64, f64), f64)> {
    let mut left = s;
    for w in path.windows(2) {
        let len = w[0].distance(&w[1]);
        if left <= len && len > 0.0 {
            let f = left / len;
            let p = (
                w[0].x + f * (w[1].x - w[0].x),
                w[0].y + f * (w[1].y - w[0].y),
            );
            return Some((p, (w[1].y - w[0].y).atan2(w[1].x - w[0].x)));
        }
        left -= len;
    }
    None
}

/// A square box of side `size` \[m\] parked at `centre`.
pub fn parked_box(centre: (f64, f64), size: f64) -> ObstacleSpec {
    ObstacleSpec {
        shape: sim_base::ShapeKind::Box,
        size: [size, size],
        ..ObstacleSpec::circle(size / 2.0, [centre.0, centre.1], None)
    }
}

/// Where boxes of side `size` can be parked on `trial`'s global `path`: every `spacing`
/// metres along it, where the box leaves a way around ([`box_leaves_a_way`]).
pub fn placements_along(
    lf: &LaunchFile,
    grid: &OccupancyGrid,
    trial: &Trial,
    path: &[Point],
    spacing: f64,
    size: f64,
    clear: &Clearances,
) -> Vec<(f64, f64)> {
    let length: f64 = path.windows(2).map(|w| w[0].distance(&w[1])).sum();
    let mut out = Vec::new();
    let mut s = spacing;
    while s < length {
        if let Some((p, _)) = along(path, s) {
            if box_leaves_a_way(lf, grid, trial, p, size, clear) {
                out.push(p);
            }
        }
        s += spacing;
    }
    out
}

/// `trial` with a box of side `size` parked on its global path: at the first point that leaves
/// a way around, searched from the middle of the path outwards (between a third and two thirds
/// of its length); `None` when there is no such point.
pub fn with_box_on_path(
    lf: &LaunchFile,
    grid: &OccupancyGrid,
    trial: &Trial,
    size: f64,
    clear: &Clearances,
) -> Option<Trial> {
    let path = global_path(lf, grid, [trial.start[0], trial.start[1]], trial.goal)?;
    let length: f64 = path.windows(2).map(|w| w[0].distance(&w[1])).sum();
    let step = length / 60.0;
    for k in 0..=10 {
        for sign in [1.0, -1.0] {
            let s = length / 2.0 + sign * k as f64 * step;
            let Some((p, _)) = along(&path, s) else {
                continue;
            };
            if box_leaves_a_way(lf, grid, trial, p, size, clear) {
                return Some(Trial {
                    name: format!("{}-box", trial.name),
                    obstacles: vec![parked_box(p, size)],
                    ..trial.clone()
                });
            }
        }
    }
    None
}

/// How one trial ended.
#[derive(Debug, Clone)]
pub struct TrialResult {
    /// The trial.
    pub trial: Trial,
    /// Its report.json.
    pub report: Value,
}

impl TrialResult {
    /// The outcome's name (`reached`, `blocked`, ...).
    pub fn outcome(&self) -> &str {
        self.report["outcome"].as_str().unwrap_or("?")
    }
}

/// Runs `trials` of `lf` in lockstep, `parallel` at a time, each in `out/<name>`.
pub fn run_all(
    lf: &LaunchFile,
    trials: &[Trial],
    out: &Path,
    parallel: usize,
) -> anyhow::Result<Vec<TrialResult>> {
    let drives: Vec<(LaunchFile, Trial)> = trials.iter().map(|t| (lf.clone(), t.clone())).collect();
    run_each(&drives, out, parallel)
}

/// Runs each trial with its own launch file (a map of its own) in lockstep, `parallel` at a
/// time, each in `out/<name>`.
pub fn run_each(
    drives: &[(LaunchFile, Trial)],
    out: &Path,
    parallel: usize,
) -> anyhow::Result<Vec<TrialResult>> {
    let mut results: Vec<Option<anyhow::Result<TrialResult>>> =
        (0..drives.len()).map(|_| None).collect();
    let next = std::sync::atomic::AtomicUsize::new(0);
    let slots = std::sync::Mutex::new(&mut results);
    std::thread::scope(|scope| {
        for _ in 0..parallel.max(1) {
            scope.spawn(|| loop {
                let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                let Some((lf, trial)) = drives.get(i) else {
                    break;
                };
                let r = run_one(lf, trial, &out.join(&trial.name));
                slots.lock().expect("no thread panics holding it")[i] = Some(r);
            });
        }
    });
    results
        .into_iter()
        .map(|r| r.expect("every trial ran"))
        .collect()
}

fn run_one(lf: &LaunchFile, trial: &Trial, dir: &Path) -> anyhow::Result<TrialResult> {
    let mut f = lf.clone();
    f.name = trial.name.clone();
    f.clock = Clock::Lockstep;
    f.namespace.clear();
    f.scenario.start = trial.start;
    f.scenario.goal = trial.goal;
    f.scenario.obstacles = trial.obstacles.clone();
    f.origin = format!("{} (trial {})", lf.origin, trial.name);
    let overrides = Overrides {
        quiet: true,
        ..Overrides::default()
    };
    let result = run::run_launch_file(&f, &overrides, dir)?;
    Ok(TrialResult {
        trial: trial.clone(),
        report: result.report,
    })
}
