//! The likelihood field of a map (Probabilistic Robotics, 6.4): how likely a laser return is
//! to end at a point, from the point's distance to the nearest obstacle. Each cell's nearest
//! occupied cell is found once per map, so that weighing a beam is one look-up.

use crate::config::LocalizerConfig;
use shared_types::grid::{GridInfo, OccupancyGrid, NEIGHBOURS_8};
use shared_types::messages::Pose2D;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// Cells at or above this occupancy are obstacles a beam can end on.
const OCCUPIED_AT: i8 = 65;
/// Distances are kept in tenths of a millimetre to order the propagation exactly.
const DISTANCE_UNIT_M: f64 = 1e-4;

/// For each cell its nearest occupied cell, so that a beam end point's distance to the
/// nearest obstacle surface is one look-up and a few operations; and where the free cells
/// are.
#[derive(Debug, Clone)]
pub struct LikelihoodField {
    info: GridInfo,
    /// The map's origin and the sine and cosine of its yaw (per look-up they would cost a
    /// `sin_cos`).
    origin: (f64, f64, f64, f64),
    /// The nearest occupied cell of each cell (index), `NONE` beyond the likelihood's reach.
    nearest: Vec<u32>,
    /// The nearest cell that is not occupied, of each cell (index), `NONE` beyond the
    /// likelihood's reach: where an obstacle's surface is, seen from inside it.
    surface: Vec<u32>,
    /// `laser_likelihood_max_dist` \[m\].
    max_dist: f64,
    /// `z_hit`, `2 sigma_hit^2` \[m^2\] and `z_rand`.
    z_hit: f64,
    two_sigma2: f64,
    z_rand: f64,
    /// The cells a robot can stand in (free), for particles drawn anywhere on the map.
    free: Vec<u32>,
    /// Whether each cell is free.
    is_free: Vec<bool>,
    /// The log-likelihood of a return ending at each point of a lattice over the map
    /// ([`LATTICE_M`] or the map's cells when finer), for the `range_max` it was made for:
    /// weighing a beam is then one look-up, with no exponential or logarithm.
    table: LogTable,
}

/// The lattice the log-likelihoods are tabulated on, at most this fine \[m\].
pub const LATTICE_M: f64 = 0.05;

/// No occupied cell within reach.
const NONE: u32 = u32::MAX;

/// [`LikelihoodField`]'s table of log-likelihoods. Invariant: `log` and `occupied` hold
/// `width x height` entries, both at least 1 (look-ups rely on it).
#[derive(Debug, Clone)]
struct LogTable {
    /// The scan's range_max it was made for \[m\] (its uniform part depends on it).
    range_max: f64,
    /// Lattice points per metre, and the lattice's size with its border.
    per_step: f64,
    width: usize,
    height: usize,
    /// `ln(z_hit * gaussian(d) + z_rand / range_max)` at each lattice point, row-major,
    /// inside a border of its value far from every obstacle (off the map).
    log: Vec<f32>,
    /// Whether each lattice point is in an occupied cell of the map (the border is not).
    occupied: Vec<bool>,
}

impl LogTable {
    /// The table before [`LikelihoodField::prepare`]: one entry, NaN, made for no range_max.
    fn unprepared() -> Self {
        LogTable {
            range_max: f64::NAN,
            per_step: 1.0,
            width: 1,
            height: 1,
            log: vec![f32::NAN],
            occupied: vec![false],
        }
    }
}

impl LikelihoodField {
    /// The field of `grid` with the sensor model of `config`.
    pub fn new(grid: &OccupancyGrid, config: &LocalizerConfig) -> Self {
        let is_free: Vec<bool> = grid.cells.iter().map(|&c| c == 0).collect();
        let free = (0..is_free.len() as u32)
            .filter(|&i| is_free[i as usize])
            .collect();
        let (sin, cos) = grid.info.origin.yaw.sin_cos();
        LikelihoodField {
            info: grid.info,
            origin: (grid.info.origin.x, grid.info.origin.y, sin, cos),
            nearest: nearest_site(grid, config.laser_likelihood_max_dist, |c| c >= OCCUPIED_AT),
            surface: nearest_site(grid, config.laser_likelihood_max_dist, |c| c < OCCUPIED_AT),
            max_dist: config.laser_likelihood_max_dist,
            z_hit: config.z_hit,
            two_sigma2: 2.0 * config.sigma_hit * config.sigma_hit,
            z_rand: config.z_rand,
            free,
            is_free,
            table: LogTable::unprepared(),
        }
    }

    /// Tabulates the log-likelihoods for scans of `range_max` (once; again only when a scan
    /// of another range_max comes).
    pub fn prepare(&mut self, range_max: f64) {
        if self.is_prepared_for(range_max) {
            return;
        }
        let info = self.info;
        let step = LATTICE_M.min(info.resolution);
        let width = (info.width as f64 * info.resolution / step).round() as usize;
        let height = (info.height as f64 * info.resolution / step).round() as usize;
        let z_rand = self.z_rand / range_max;
        let log_of = |d: f64| (self.gaussian(d) + z_rand).ln() as f32;
        let far = log_of(self.max_dist);
        // a border of `far` all round: a clamped look-up off the map lands on it
        let (bordered_w, bordered_h) = (width + 2, height + 2);
        let mut log = Vec::with_capacity(bordered_w * bordered_h);
        let mut occupied = Vec::with_capacity(bordered_w * bordered_h);
        for r in 0..bordered_h {
            for c in 0..bordered_w {
                if c == 0 || r == 0 || c == bordered_w - 1 || r == bordered_h - 1 {
                    log.push(far);
                    occupied.push(false);
                    continue;
                }
                let (gx, gy) = ((c as f64 - 0.5) * step, (r as f64 - 0.5) * step);
                let (x, y) = info.grid_to_world(gx, gy);
                log.push(log_of(self.obstacle_distance(x, y)));
                occupied.push(self.is_occupied(x, y));
            }
        }
        self.table = LogTable {
            range_max,
            per_step: 1.0 / step,
            width: bordered_w,
            height: bordered_h,
            log,
            occupied,
        };
    }

    /// A map-frame pose in the table's lattice frame: its position in lattice steps from the
    /// table's corner (one step of border beyond the map's origin) along the map's axes, its
    /// yaw relative to the map's. Weighing a particle's beams there costs a multiply-add per
    /// coordinate and no map transform per beam.
    #[inline]
    pub fn to_lattice(&self, pose: Pose2D) -> Pose2D {
        let t = &self.table;
        let (gx, gy) = self.to_grid(pose.x, pose.y);
        Pose2D::new(
            gx * t.per_step + 1.0,
            gy * t.per_step + 1.0,
            pose.yaw - self.info.origin.yaw,
        )
    }

    /// Lattice steps per metre.
    pub fn lattice_per_m(&self) -> f64 {
        self.table.per_step
    }

    /// The table entry of lattice-frame (c, r): its lattice point's, or one of the border's
    /// off the map (NaN included). Branch-free, so that a loop over many end points
    /// vectorises all but the look-up ([`Self::log_at`]).
    #[inline(always)]
    pub fn lattice_index(&self, c: f32, r: f32) -> u32 {
        let t = &self.table;
        // `max` first: it takes 0 for a NaN, so the clamped value is always in range
        let c = c.max(0.0).min((t.width - 1) as f32);
        let r = r.max(0.0).min((t.height - 1) as f32);
        // SAFETY: both are in [0, side - 1], which an i32 holds (a table's sides are far
        // below 2^24); the truncation is then the floor
        let (c, r) = unsafe { (c.to_int_unchecked::<i32>(), r.to_int_unchecked::<i32>()) };
        (r * t.width as i32 + c) as u32
    }

    /// The tabulated log-likelihood at `index`, which [`Self::lattice_index`] gave.
    #[inline(always)]
    pub fn log_at(&self, index: u32) -> f32 {
        let log = &self.table.log;
        debug_assert!((index as usize) < log.len());
        // SAFETY: `lattice_index` clamps to c < width and r < height, and the table holds
        // width x height entries (`LogTable`'s invariant, kept by every constructor)
        unsafe { *log.get_unchecked(index as usize) }
    }

    /// Whether the lattice point at `index` ([`Self::lattice_index`]) is in an occupied cell
    /// of the map: [`Self::is_occupied`] at the lattice's resolution, for a particle's pose.
    #[inline(always)]
    pub fn occupied_at(&self, index: u32) -> bool {
        self.table.occupied[index as usize]
    }

    /// Whether the table is made for scans of `range_max` ([`Self::prepare`]).
    pub fn is_prepared_for(&self, range_max: f64) -> bool {
        self.table.range_max == range_max
    }

    /// The grid's geometry.
    pub fn info(&self) -> &GridInfo {
        &self.info
    }

    /// The Gaussian part of the likelihood of a return ending at map-frame (x, y): `z_hit`
    /// times a Gaussian of its distance to the nearest obstacle's surface, that distance at
    /// most `laser_likelihood_max_dist` (Probabilistic Robotics, Table 6.3).
    #[inline]
    pub fn hit(&self, x: f64, y: f64) -> f64 {
        let d = self.obstacle_distance(x, y);
        self.gaussian(d)
    }

    /// The likelihood field model's Gaussian part at distance `d` from an obstacle: `z_hit`
    /// times a Gaussian of standard deviation `sigma_hit` (Probabilistic Robotics, Table 6.3).
    fn gaussian(&self, d: f64) -> f64 {
        self.z_hit * (-d * d / self.two_sigma2).exp()
    }

    /// Distance from map-frame (x, y) to the nearest obstacle surface \[m\]: outside
    /// obstacles to the nearest occupied cell, inside one to the nearest cell that is not (a
    /// return that ends deep inside a wall is as far off as one that ends short of it); at
    /// most `laser_likelihood_max_dist` (also off the map).
    pub fn obstacle_distance(&self, x: f64, y: f64) -> f64 {
        let info = &self.info;
        let (gx, gy) = self.to_grid(x, y);
        let (px, py) = (gx / info.resolution, gy / info.resolution);
        // written so that a NaN is off the map too
        let on_map = px >= 0.0 && py >= 0.0 && px < info.width as f64 && py < info.height as f64;
        if !on_map {
            return self.max_dist;
        }
        // truncation is the floor of what is not negative
        let cell = info.index(px as usize, py as usize);
        let mut site = self.nearest[cell];
        if site == cell as u32 {
            site = self.surface[cell];
        }
        if site == NONE {
            return self.max_dist;
        }
        let (sc, sr) = (
            (site as usize % info.width) as f64,
            (site as usize / info.width) as f64,
        );
        // to the site's square [sc, sc + 1] x [sr, sr + 1], in cells
        let dx = (sc - px).max(0.0).max(px - (sc + 1.0));
        let dy = (sr - py).max(0.0).max(py - (sr + 1.0));
        ((dx * dx + dy * dy).sqrt() * info.resolution).min(self.max_dist)
    }

    /// Map-frame (x, y) in the grid's own frame (metres from its origin, along its axes).
    #[inline]
    fn to_grid(&self, x: f64, y: f64) -> (f64, f64) {
        let (ox, oy, sin, cos) = self.origin;
        let (dx, dy) = (x - ox, y - oy);
        (cos * dx + sin * dy, -sin * dx + cos * dy)
    }

    /// The free cells (indices), where a robot may stand.
    pub fn free_cells(&self) -> &[u32] {
        &self.free
    }

    /// Whether map-frame (x, y) is in a free cell.
    pub fn is_free(&self, x: f64, y: f64) -> bool {
        self.info
            .world_to_cell(x, y)
            .is_some_and(|(c, r)| self.is_free[self.info.index(c, r)])
    }

    /// Whether map-frame (x, y) is in an occupied cell of the map: where no robot stands.
    #[inline]
    pub fn is_occupied(&self, x: f64, y: f64) -> bool {
        self.info.world_to_cell(x, y).is_some_and(|(c, r)| {
            let i = self.info.index(c, r);
            self.nearest[i] == i as u32
        })
    }

    /// `Ok` when map-frame (x, y) is in a free cell; else the centre of the free cell nearest
    /// to it (`None` when the map has no free cell).
    pub fn check_free(&self, x: f64, y: f64) -> Result<(), Option<(f64, f64)>> {
        if self.is_free(x, y) {
            return Ok(());
        }
        let info = &self.info;
        let centre = |cell: u32| {
            let (c, r) = (cell as usize % info.width, cell as usize / info.width);
            info.grid_to_world(c as f64 + 0.5, r as f64 + 0.5)
        };
        Err(self.free.iter().map(|&cell| centre(cell)).min_by(|a, b| {
            let da = (a.0 - x).hypot(a.1 - y);
            let db = (b.0 - x).hypot(b.1 - y);
            da.total_cmp(&db)
        }))
    }
}

/// For every cell, its nearest site (a cell whose occupancy `is_site`, by centre distance)
/// within `cap` \[m\] of it, else `NONE`: a multi-source propagation of each cell's nearest
/// site over the 8 neighbours in order of distance (exact but for rare ties, within a
/// fraction of a cell).
fn nearest_site(grid: &OccupancyGrid, cap: f64, is_site: impl Fn(i8) -> bool) -> Vec<u32> {
    let info = grid.info;
    let (w, h) = (info.width, info.height);
    let mut nearest: Vec<u32> = vec![NONE; w * h];
    let mut best: Vec<f64> = vec![f64::INFINITY; w * h];
    let mut queue = BinaryHeap::new();
    for (i, &c) in grid.cells.iter().enumerate() {
        if is_site(c) {
            nearest[i] = i as u32;
            best[i] = 0.0;
            queue.push(Reverse((0u64, i as u32)));
        }
    }
    let cap_cells = cap / info.resolution;
    while let Some(Reverse((d, i))) = queue.pop() {
        let i = i as usize;
        if (d as f64) * DISTANCE_UNIT_M > best[i] + DISTANCE_UNIT_M {
            continue; // a stale entry
        }
        let site = nearest[i] as usize;
        let (sc, sr) = ((site % w) as f64, (site / w) as f64);
        let (c, r) = (i % w, i / w);
        for (dc, dr) in NEIGHBOURS_8 {
            let (nc, nr) = (c as i64 + dc, r as i64 + dr);
            if nc < 0 || nr < 0 || nc >= w as i64 || nr >= h as i64 {
                continue;
            }
            let n = nr as usize * w + nc as usize;
            let to_site = (nc as f64 - sc).hypot(nr as f64 - sr);
            if to_site < best[n] && to_site <= cap_cells + 1.0 {
                best[n] = to_site;
                nearest[n] = site as u32;
                queue.push(Reverse(((to_site / DISTANCE_UNIT_M) as u64, n as u32)));
            }
        }
    }
    nearest
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distances_match_brute_force_on_the_paper_map() {
        let grid = shared_types::grid::paper();
        let nearest = nearest_site(&grid, 100.0, |c| c >= OCCUPIED_AT);
        let info = grid.info;
        let w = info.width;
        let d: Vec<f64> = (0..nearest.len())
            .map(|i| {
                let s = nearest[i] as usize;
                ((s % w) as f64 - (i % w) as f64).hypot((s / w) as f64 - (i / w) as f64)
            })
            .collect();
        let occupied: Vec<(usize, usize)> = (0..info.height)
            .flat_map(|r| (0..info.width).map(move |c| (c, r)))
            .filter(|&(c, r)| grid.get(c, r) >= OCCUPIED_AT)
            .collect();
        for r in 0..info.height {
            for c in 0..info.width {
                let exact = occupied
                    .iter()
                    .map(|&(oc, or)| (oc as f64 - c as f64).hypot(or as f64 - r as f64))
                    .fold(f64::INFINITY, f64::min);
                let got = d[info.index(c, r)];
                assert!(
                    (got - exact).abs() < 0.1,
                    "cell ({c}, {r}): {got} vs {exact}"
                );
            }
        }
    }

    #[test]
    fn the_field_peaks_on_walls_and_falls_to_its_floor_away_from_them() {
        let grid = OccupancyGrid::from_text(
            "
            ##########
            #........#
            #........#
            #........#
            ##########
            ",
            0.5,
            Pose2D::new(0.0, 0.0, 0.0),
        )
        .unwrap();
        let config = LocalizerConfig::default();
        let f = LikelihoodField::new(&grid, &config);
        let on_wall = f.hit(2.25, 0.5);
        let near = f.hit(0.75, 0.75);
        let middle = f.hit(2.25, 1.25);
        assert!((on_wall - config.z_hit).abs() < 1e-12);
        assert!(on_wall > near && near > middle, "{on_wall} {near} {middle}");
        // inside a wall, the distance is to its surface: 0.2 m deep in the bottom wall, and
        // from the corner cell's centre to the free cell diagonally inside
        assert!((f.obstacle_distance(2.25, 0.3) - 0.2).abs() < 1e-12);
        assert!((f.obstacle_distance(0.25, 0.25) - 0.125f64.sqrt()).abs() < 1e-12);
        assert!(f.is_occupied(0.25, 0.25) && !f.is_occupied(2.25, 1.25));
        // 0.25 m from the wall's surface (the wall cells end at y = 0.5)
        assert!((f.obstacle_distance(2.25, 0.75) - 0.25).abs() < 1e-12);
        assert_eq!(
            f.obstacle_distance(-3.0, 1.0),
            config.laser_likelihood_max_dist
        );
        assert_eq!(f.free_cells().len(), 8 * 3);
        assert!(f.is_free(2.25, 1.25) && !f.is_free(0.25, 0.25));
    }
}
