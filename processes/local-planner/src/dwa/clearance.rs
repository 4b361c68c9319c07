//! How far a point is from what the robot must not touch: the static map and the scan's
//! mapped points (through a per-cycle memo along rollouts), and the tracked objects the map
//! does not have, each moved by its velocity for the look-ahead time.

use super::LocalPlanner;

/// Rollout points within this many memo cells of the robot get exact clearances (see
/// `LocalPlannerConfig::clearance_memo_cell`).
const MEMO_EXACT_CELLS: f64 = 3.0;

/// A memo of the static clearance (map and mapped scan points: what does not move) on a fine
/// grid around the robot, valid for one cycle. Rollouts of one cycle fan out from one pose and
/// cross the same ground again and again, so most points are answered by a lookup.
#[derive(Debug, Clone, Default)]
pub(crate) struct ClearanceMemo {
    /// The robot's position this cycle: points near it are not memoised.
    robot: (f64, f64),
    /// The exact static clearance at the robot's position, once computed.
    at_robot: Option<f64>,
    origin: (f64, f64),
    cell: f64,
    inv_cell: f64,
    side: usize,
    generation: u32,
    /// Generation in which each cell was filled.
    stamp: Vec<u32>,
    value: Vec<f32>,
}

impl ClearanceMemo {
    /// Starts a cycle: a window of `2 * reach` around `centre` with cells of `cell` \[m\].
    pub(crate) fn begin(&mut self, centre: (f64, f64), reach: f64, cell: f64) {
        self.cell = cell;
        self.inv_cell = 1.0 / cell;
        self.side = ((2.0 * reach * self.inv_cell).ceil() as usize).max(1);
        self.robot = centre;
        self.at_robot = None;
        self.origin = (centre.0 - reach, centre.1 - reach);
        let n = self.side * self.side;
        if self.stamp.len() < n {
            self.stamp.resize(n, 0);
            self.value.resize(n, 0.0);
        }
        self.generation = self.generation.wrapping_add(1);
        if self.generation == 0 {
            self.stamp.fill(0);
            self.generation = 1;
        }
    }

    /// The memo cell of (x, y) and its centre, when inside the window.
    #[inline]
    fn cell_of(&self, x: f64, y: f64) -> Option<(usize, (f64, f64))> {
        let cx = ((x - self.origin.0) * self.inv_cell).floor();
        let cy = ((y - self.origin.1) * self.inv_cell).floor();
        if cx < 0.0 || cy < 0.0 || cx >= self.side as f64 || cy >= self.side as f64 {
            return None;
        }
        let centre = (
            self.origin.0 + (cx + 0.5) * self.cell,
            self.origin.1 + (cy + 0.5) * self.cell,
        );
        Some((cy as usize * self.side + cx as usize, centre))
    }
}

impl LocalPlanner {
    /// Clearance of a point: the nearer of the static map and the scan, capped at `dist_cap`.
    /// The scan is only searched within the static clearance: nothing farther can be nearer.
    pub fn clearance(&self, x: f64, y: f64) -> f64 {
        self.clearance_at(x, y, 0.0)
    }

    /// Clearance of a point `tau` seconds ahead: unmapped obstacles moved by their velocity.
    pub fn clearance_at(&self, x: f64, y: f64, tau: f64) -> f64 {
        self.moving_clearance(x, y, tau, self.static_clearance(x, y))
    }

    /// The nearer of the map and the mapped scan points, capped at `dist_cap`.
    pub(super) fn static_clearance(&self, x: f64, y: f64) -> f64 {
        let cap = self.config.dist_cap;
        let map = self
            .field
            .as_ref()
            .map_or(cap, |f| f.clearance(x, y))
            .min(cap);
        self.scan.clearance(x, y, map)
    }

    /// `nearer` or the tracked objects, each moved by its velocity for `tau`, when nearer.
    /// The distance from (x, y) to what the laser sees that the map does not have, now
    /// (infinite when nothing is).
    pub(super) fn unmapped_clearance(&self, x: f64, y: f64) -> f64 {
        self.moving_clearance(x, y, 0.0, f64::INFINITY)
    }

    fn moving_clearance(&self, x: f64, y: f64, tau: f64, nearer: f64) -> f64 {
        self.tracker.clearance(x, y, tau, nearer)
    }

    /// [`Self::clearance_at`] for rollouts: the static part through this cycle's memo (a lower
    /// bound within half a memo cell's diagonal), the moving part exact.
    pub(super) fn rollout_clearance(&self, x: f64, y: f64, tau: f64) -> f64 {
        self.rollout_clearance_below(x, y, tau, f64::INFINITY)
    }

    /// [`Self::rollout_clearance`] where only a value below `below` matters (a rollout's least
    /// clearance so far): exact below it, `below` itself otherwise, so tracked objects farther
    /// than that are skipped whole.
    pub(super) fn rollout_clearance_below(&self, x: f64, y: f64, tau: f64, below: f64) -> f64 {
        let memo_cell = self.config.clearance_memo_cell;
        if memo_cell <= 0.0 {
            return self.moving_clearance(x, y, tau, self.static_clearance(x, y).min(below));
        }
        let mut memo = self.memo.borrow_mut();
        let near = MEMO_EXACT_CELLS * memo_cell;
        let (rx, ry) = memo.robot;
        let d2 = (x - rx) * (x - rx) + (y - ry) * (y - ry);
        if d2 < near * near {
            // every rollout starts at the robot (and one that stands still stays there)
            let static_ = if d2 == 0.0 {
                *memo
                    .at_robot
                    .get_or_insert_with(|| self.static_clearance(x, y))
            } else {
                self.static_clearance(x, y)
            };
            return self.moving_clearance(x, y, tau, static_.min(below));
        }
        let static_ = match memo.cell_of(x, y) {
            Some((i, centre)) => {
                if memo.stamp[i] != memo.generation {
                    memo.stamp[i] = memo.generation;
                    memo.value[i] = self.static_clearance(centre.0, centre.1) as f32;
                }
                (memo.value[i] as f64 - memo_cell * std::f64::consts::FRAC_1_SQRT_2).max(0.0)
            }
            None => self.static_clearance(x, y),
        };
        self.moving_clearance(x, y, tau, static_.min(below))
    }
}
