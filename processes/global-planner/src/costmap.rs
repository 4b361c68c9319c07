//! What the search sees of a map: which cells are obstacles, which are traversable after
//! inflation by the robot's inscribed radius, each cell's inflation cost beyond it, and each
//! cell's safety cost s(n) (eq. 3).
//!
//! The arrays are padded with a 2-cell border of blocked cells, so the 24-direction expansion
//! needs no bounds checks: every neighbour of an interior cell is a valid index.

use crate::config::GlobalPlannerConfig;
use shared_types::grid::{GridInfo, OccupancyGrid};

/// Width of the blocked border around the grid, in cells (the longest step is 2 cells).
pub const PAD: usize = 2;

/// Traversability and safety cost of a grid, prepared once per map and configuration.
#[derive(Debug, Clone)]
pub struct Costmap {
    /// The map's geometry (unpadded).
    pub info: GridInfo,
    /// Padded width (`info.width + 2 * PAD`).
    pub stride: usize,
    /// Obstacle cells (occupied, or unknown when so configured), unpadded, row-major.
    pub obstacle: Vec<bool>,
    /// Not traversable: obstacles, cells within the lethal radius and the border; padded.
    pub blocked: Vec<bool>,
    /// The inflation cost (0..1): exp(-cost_scaling_factor (d - lethal radius)) for a cell
    /// whose centre is d from the nearest obstacle square, out to the inflation radius, and 0
    /// beyond it; padded.
    pub inflation_cost: Vec<f32>,
    /// s(n): the fraction of cells in the safety window that are obstacles (0..1); padded.
    pub safety: Vec<f32>,
    /// The obstacles each cell's safety window counts (s(n) times the window's cells); padded.
    safety_count: Vec<u32>,
    /// The window's half side in cells, and its cells other than the centre.
    safety_window: (usize, f32),
    /// The cells an obstacle added later ([`Costmap::add_obstacles`]: the obstacle layer's
    /// marks) blocks, and those it gives an inflation cost, with the cost.
    mark_inflation: Vec<(isize, isize)>,
    mark_cost_band: Vec<(isize, isize, f32)>,
}

impl Costmap {
    /// Prepares the costmap of `grid` under `config`.
    pub fn new(grid: &OccupancyGrid, config: &GlobalPlannerConfig) -> Self {
        let info = grid.info;
        let (w, h) = (info.width, info.height);
        let obstacle: Vec<bool> = grid
            .cells
            .iter()
            .map(|&c| {
                if c < 0 {
                    config.unknown_is_occupied
                } else {
                    c >= config.occupied_threshold
                }
            })
            .collect();
        let stride = w + 2 * PAD;
        let mut blocked = vec![true; stride * (h + 2 * PAD)];
        for row in 0..h {
            for col in 0..w {
                blocked[(row + PAD) * stride + col + PAD] = obstacle[row * w + col];
            }
        }
        let inflation = inflation_offsets(&info, config.lethal_radius_m);
        inflate(&info, &obstacle, &inflation, stride, &mut blocked);
        let cost_band = cost_band_offsets(&info, config, config.lethal_radius_m);
        let mark_lethal = config
            .lethal_radius_m
            .max(config.obstacle_layer.lethal_radius_m);
        let mark_inflation = inflation_offsets(&info, mark_lethal);
        let mark_cost_band = cost_band_offsets(&info, config, mark_lethal);
        let mut inflation_cost = vec![0.0; blocked.len()];
        spread_cost(
            &info,
            &obstacle,
            &cost_band,
            stride,
            &blocked,
            &mut inflation_cost,
        );
        let k = (config.safety_window_m / info.resolution).round() as usize;
        let window_cells = ((2 * k + 1) * (2 * k + 1) - 1) as f32;
        let safety_count = safety_counts(&info, &obstacle, k, stride);
        let safety = safety_count
            .iter()
            .map(|&n| if k == 0 { 0.0 } else { n as f32 / window_cells })
            .collect();
        Costmap {
            info,
            stride,
            obstacle,
            blocked,
            inflation_cost,
            safety,
            safety_count,
            safety_window: (k, window_cells),
            mark_inflation,
            mark_cost_band,
        }
    }

    /// Adds obstacles at `cells` (column, row), the obstacle layer's marks: they block and
    /// inflate by the marks' lethal radius (`obstacle_layer.lethal_radius_m` where larger than
    /// the map's), and count in the safety windows, exactly as they would in a costmap made
    /// with them inflated so. Returns the padded indices
    /// of the cells that became blocked. Far cheaper than a new costmap for a few cells (the
    /// obstacle layer's marks on a large map).
    pub fn add_obstacles(&mut self, cells: &[(usize, usize)]) -> Vec<usize> {
        let (w, h) = (self.info.width as isize, self.info.height as isize);
        let (k, window_cells) = (self.safety_window.0 as isize, self.safety_window.1);
        let mut newly = Vec::new();
        for &(col, row) in cells {
            if col >= w as usize || row >= h as usize || self.obstacle[row * w as usize + col] {
                continue;
            }
            self.obstacle[row * w as usize + col] = true;
            let (col, row) = (col as isize, row as isize);
            let pad = |c: isize, r: isize| (r as usize + PAD) * self.stride + c as usize + PAD;
            for (dc, dr) in std::iter::once(&(0, 0)).chain(&self.mark_inflation) {
                let (c, r) = (col + dc, row + dr);
                if c >= 0 && r >= 0 && c < w && r < h && !self.blocked[pad(c, r)] {
                    self.blocked[pad(c, r)] = true;
                    newly.push(pad(c, r));
                }
            }
            for &(dc, dr, cost) in &self.mark_cost_band {
                let (c, r) = (col + dc, row + dr);
                if c >= 0 && r >= 0 && c < w && r < h && !self.blocked[pad(c, r)] {
                    let i = pad(c, r);
                    self.inflation_cost[i] = self.inflation_cost[i].max(cost);
                }
            }
            if k == 0 {
                continue;
            }
            // every window that holds the cell, other than its own
            for r in (row - k).max(0)..=(row + k).min(h - 1) {
                for c in (col - k).max(0)..=(col + k).min(w - 1) {
                    if (c, r) != (col, row) {
                        let i = pad(c, r);
                        self.safety_count[i] += 1;
                        self.safety[i] = self.safety_count[i] as f32 / window_cells;
                    }
                }
            }
        }
        for &i in &newly {
            self.inflation_cost[i] = 0.0;
        }
        newly
    }

    /// Padded index of cell (column, row).
    #[inline]
    pub fn index(&self, col: usize, row: usize) -> usize {
        (row + PAD) * self.stride + col + PAD
    }

    /// Cell (column, row) of a padded index (which must be inside the grid).
    #[inline]
    pub fn cell(&self, index: usize) -> (usize, usize) {
        (index % self.stride - PAD, index / self.stride - PAD)
    }

    /// True when cell (column, row) is an obstacle (before inflation).
    #[inline]
    pub fn is_obstacle(&self, col: usize, row: usize) -> bool {
        self.obstacle[row * self.info.width + col]
    }
}

/// The offsets (column, row) of the cells whose centres are closer than `radius` \[m\] to an
/// obstacle cell's square (none for no radius).
fn inflation_offsets(info: &GridInfo, radius: f64) -> Vec<(isize, isize)> {
    if radius <= 0.0 {
        return Vec::new();
    }
    // Distance from a cell centre to the square of a cell (dc, dr) away, in cells:
    // each axis contributes max(|d| - 0.5, 0).
    let r = radius / info.resolution;
    let k = (r + 0.5).ceil() as isize;
    let mut offsets = Vec::new();
    for dr in -k..=k {
        for dc in -k..=k {
            let ex = (dc.abs() as f64 - 0.5).max(0.0);
            let ey = (dr.abs() as f64 - 0.5).max(0.0);
            if ex * ex + ey * ey < r * r {
                offsets.push((dc, dr));
            }
        }
    }
    offsets
}

/// The offsets (column, row) of the cells whose centres are at least `lethal` and less than
/// the inflation radius from an obstacle cell's square, each with its inflation cost (none
/// without an inflation radius beyond `lethal`).
fn cost_band_offsets(
    info: &GridInfo,
    config: &GlobalPlannerConfig,
    lethal: f64,
) -> Vec<(isize, isize, f32)> {
    let reach = config.inflation_radius_m;
    if reach <= lethal {
        return Vec::new();
    }
    let res = info.resolution;
    let k = (reach / res + 0.5).ceil() as isize;
    let mut offsets = Vec::new();
    for dr in -k..=k {
        for dc in -k..=k {
            let ex = (dc.abs() as f64 - 0.5).max(0.0);
            let ey = (dr.abs() as f64 - 0.5).max(0.0);
            let d = (ex * ex + ey * ey).sqrt() * res;
            if d >= lethal && d < reach {
                let cost = (-config.cost_scaling_factor * (d - lethal)).exp();
                offsets.push((dc, dr, cost as f32));
            }
        }
    }
    offsets
}

/// Gives every traversable cell the largest cost that an obstacle's band (`offsets`) lends
/// it (blocked cells keep 0: the search never enters them).
fn spread_cost(
    info: &GridInfo,
    obstacle: &[bool],
    offsets: &[(isize, isize, f32)],
    stride: usize,
    blocked: &[bool],
    cost: &mut [f32],
) {
    if offsets.is_empty() {
        return;
    }
    let (w, h) = (info.width as isize, info.height as isize);
    for (col, row) in boundary_obstacles(info, obstacle) {
        for &(dc, dr, c) in offsets {
            let (cc, rr) = (col + dc, row + dr);
            if cc >= 0 && rr >= 0 && cc < w && rr < h {
                let i = (rr as usize + PAD) * stride + cc as usize + PAD;
                if !blocked[i] {
                    cost[i] = cost[i].max(c);
                }
            }
        }
    }
}

/// The obstacle cells (column, row) with a free cell on some side: only they spread
/// inflation, as the nearest obstacle square to any free cell is one of theirs.
fn boundary_obstacles<'a>(
    info: &GridInfo,
    obstacle: &'a [bool],
) -> impl Iterator<Item = (isize, isize)> + 'a {
    let (w, h) = (info.width as isize, info.height as isize);
    (0..h)
        .flat_map(move |row| (0..w).map(move |col| (col, row)))
        .filter(move |&(col, row)| {
            obstacle[(row * w + col) as usize] && !is_interior(obstacle, w, h, col, row)
        })
}

/// True when the obstacle at (col, row) has obstacles on all four sides.
fn is_interior(obstacle: &[bool], w: isize, h: isize, col: isize, row: isize) -> bool {
    col > 0
        && row > 0
        && col < w - 1
        && row < h - 1
        && obstacle[(row * w + col - 1) as usize]
        && obstacle[(row * w + col + 1) as usize]
        && obstacle[((row - 1) * w + col) as usize]
        && obstacle[((row + 1) * w + col) as usize]
}

/// Blocks the cells at `offsets` from every obstacle.
fn inflate(
    info: &GridInfo,
    obstacle: &[bool],
    offsets: &[(isize, isize)],
    stride: usize,
    blocked: &mut [bool],
) {
    if offsets.is_empty() {
        return;
    }
    let (w, h) = (info.width as isize, info.height as isize);
    for (col, row) in boundary_obstacles(info, obstacle) {
        for &(dc, dr) in offsets {
            let (c, rr) = (col + dc, row + dr);
            if c >= 0 && rr >= 0 && c < w && rr < h {
                blocked[(rr as usize + PAD) * stride + c as usize + PAD] = true;
            }
        }
    }
}

/// The count behind s(n) for every cell (eq. 3): obstacles in the square window of `k` cells
/// around the cell, excluding the cell itself (s(n) is the count over the window's cells).
/// Cells outside the map count as obstacles (a wall). A summed-area table makes it O(cells).
fn safety_counts(info: &GridInfo, obstacle: &[bool], k: usize, stride: usize) -> Vec<u32> {
    let (w, h) = (info.width, info.height);
    let mut counts = vec![0u32; stride * (h + 2 * PAD)];
    if k == 0 {
        return counts;
    }
    // sat[(r) * (w + 1) + c] = obstacles in rows < r, columns < c.
    let mut sat = vec![0u32; (w + 1) * (h + 1)];
    for row in 0..h {
        let mut run = 0;
        for col in 0..w {
            run += obstacle[row * w + col] as u32;
            sat[(row + 1) * (w + 1) + col + 1] = sat[row * (w + 1) + col + 1] + run;
        }
    }
    let side = 2 * k + 1;
    for row in 0..h {
        for col in 0..w {
            let (c0, c1) = (col.saturating_sub(k), (col + k + 1).min(w));
            let (r0, r1) = (row.saturating_sub(k), (row + k + 1).min(h));
            let inside = sat[r1 * (w + 1) + c1] + sat[r0 * (w + 1) + c0]
                - sat[r0 * (w + 1) + c1]
                - sat[r1 * (w + 1) + c0];
            let window_inside = ((c1 - c0) * (r1 - r0)) as u32;
            let outside = side as u32 * side as u32 - window_inside;
            let own = obstacle[row * w + col] as u32;
            let count = inside + outside - own;
            counts[(row + PAD) * stride + col + PAD] = count;
        }
    }
    counts
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tests::grid;

    #[test]
    fn safety_counts_neighbours_and_the_outside() {
        let g = grid(&["....", ".#..", "...."]);
        let cm = Costmap::new(&g, &GlobalPlannerConfig::default());
        // cell (2, 1) right of the obstacle: 1 of 8
        assert_eq!(cm.safety[cm.index(2, 1)], 1.0 / 8.0);
        // corner (3, 2): outside cells count as walls: 5 outside, 0 obstacles inside
        assert_eq!(cm.safety[cm.index(3, 2)], 5.0 / 8.0);
    }

    #[test]
    fn inflation_uses_distance_to_the_square() {
        let g = grid(&[".....", ".....", "..#..", ".....", "....."]);
        let mut cfg = GlobalPlannerConfig {
            lethal_radius_m: 0.5,
            ..GlobalPlannerConfig::default()
        };
        let cm = Costmap::new(&g, &cfg);
        // orthogonal neighbour centres are exactly 0.5 from the square: not closer, not blocked
        assert!(!cm.blocked[cm.index(3, 2)]);
        cfg.lethal_radius_m = 0.51;
        let cm = Costmap::new(&g, &cfg);
        assert!(cm.blocked[cm.index(3, 2)]);
        // diagonal centre is sqrt(0.5) = 0.707 away
        assert!(!cm.blocked[cm.index(3, 3)]);
        cfg.lethal_radius_m = 0.71;
        assert!(Costmap::new(&g, &cfg).blocked[cm.index(3, 3)]);
    }

    #[test]
    fn unknown_cells_follow_the_config() {
        let mut g = grid(&["..."]);
        g.cells[1] = -1;
        let cm = Costmap::new(&g, &GlobalPlannerConfig::default());
        assert!(cm.blocked[cm.index(1, 0)]);
        let cfg = GlobalPlannerConfig {
            unknown_is_occupied: false,
            ..GlobalPlannerConfig::default()
        };
        assert!(!Costmap::new(&g, &cfg).blocked[cm.index(1, 0)]);
    }
}
