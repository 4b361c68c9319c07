//! How far a point is from what the robot must not touch: the static map and the scan's
//! mapped points (through a per-cycle memo along rollouts), and the tracked objects the map
//! does not have, each moved by its velocity for the look-ahead time.

use super::LocalPlanner;

/// Rollout points within this many memo cells of where a covering disc of the robot starts
/// get exact clearances (see `LocalPlannerConfig::clearance_memo_cell`).
const MEMO_EXACT_CELLS: f64 = 3.0;

/// A memo of the static clearance (map and mapped scan points: what does not move) on a fine
/// grid around the robot, valid for one cycle. Rollouts of one cycle fan out from one pose and
/// cross the same ground again and again, so most points are answered by a lookup.
#[derive(Debug, Clone, Default)]
pub(crate) struct ClearanceMemo {
    /// Where each of the robot's covering discs is this cycle (a round robot's one: the
    /// robot's position): points near them are not memoised.
    starts: Vec<(f64, f64)>,
    /// The exact static clearance at each start, once computed.
    at_start: Vec<Option<f64>>,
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
    /// Starts a cycle: a window of `2 * reach` around `centre` with cells of `cell` \[m\],
    /// the robot's discs at `starts` (its centre alone for a round robot).
    pub(crate) fn begin(
        &mut self,
        centre: (f64, f64),
        starts: impl Iterator<Item = (f64, f64)>,
        reach: f64,
        cell: f64,
    ) {
        self.cell = cell;
        self.inv_cell = 1.0 / cell;
        self.side = ((2.0 * reach * self.inv_cell).ceil() as usize).max(1);
        self.starts.clear();
        self.starts.extend(starts);
        self.at_start.clear();
        self.at_start.resize(self.starts.len(), None);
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
        let (fx, fy) = (
            (x - self.origin.0) * self.inv_cell,
            (y - self.origin.1) * self.inv_cell,
        );
        // outside the window (and NaN) first: then truncation is the floor, without libm
        if !(fx >= 0.0 && fy >= 0.0 && fx < self.side as f64 && fy < self.side as f64) {
            return None;
        }
        let (cx, cy) = ((fx as usize) as f64, (fy as usize) as f64);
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

    pub(super) fn moving_clearance(&self, x: f64, y: f64, tau: f64, nearer: f64) -> f64 {
        self.tracker.clearance(x, y, tau, nearer)
    }

    /// [`Self::clearance_at`] for rollouts, at the centre (x, y) of the robot's covering disc
    /// `disc` (its index in the body), with this cycle's memo (`clearance_memo_cell` > 0):
    /// the static part through the memo (a lower bound within half a memo cell's diagonal;
    /// exact near where that disc starts the cycle), the moving part exact. Only a value below
    /// `below` matters (a rollout's least clearance so far): exact below it, `below` itself
    /// otherwise, so tracked objects farther than that are skipped whole.
    #[inline]
    pub(super) fn disc_clearance_in(
        &self,
        memo: &mut ClearanceMemo,
        disc: usize,
        x: f64,
        y: f64,
        tau: f64,
        below: f64,
    ) -> f64 {
        let memo_cell = self.config.clearance_memo_cell;
        let near = MEMO_EXACT_CELLS * memo_cell;
        let (sx, sy) = memo.starts[disc];
        let d2 = (x - sx) * (x - sx) + (y - sy) * (y - sy);
        if d2 < near * near {
            // every rollout starts there (and one that stands still stays there)
            let static_ = if d2 == 0.0 {
                *memo.at_start[disc].get_or_insert_with(|| self.static_clearance(x, y))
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
