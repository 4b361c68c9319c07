//! What the search sees of a map: which cells are obstacles, which are traversable after
//! inflation, and each cell's safety cost s(n) (eq. 3).
//!
//! The arrays are padded with a 2-cell border of blocked cells, so the 24-direction expansion
//! needs no bounds checks: every neighbour of an interior cell is a valid index.

use crate::config::GlobalPlannerConfig;
use map_server::{GridInfo, OccupancyGrid};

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
    /// Not traversable: obstacles, inflated cells and the border; padded.
    pub blocked: Vec<bool>,
    /// s(n): the fraction of cells in the safety window that are obstacles (0..1); padded.
    pub safety: Vec<f32>,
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
        inflate(
            &info,
            &obstacle,
            config.inflation_radius_m,
            stride,
            &mut blocked,
        );
        let safety = safety_cost(&info, &obstacle, config.safety_window_m, stride);
        Costmap {
            info,
            stride,
            obstacle,
            blocked,
            safety,
        }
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

/// Blocks every cell whose centre is closer than `radius` \[m\] to an obstacle cell's square.
fn inflate(info: &GridInfo, obstacle: &[bool], radius: f64, stride: usize, blocked: &mut [bool]) {
    if radius <= 0.0 {
        return;
    }
    let (w, h) = (info.width as isize, info.height as isize);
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
    for row in 0..h {
        for col in 0..w {
            if !obstacle[(row * w + col) as usize] {
                continue;
            }
            // Obstacles whose four neighbours are all obstacles spread nothing new.
            let interior = col > 0
                && row > 0
                && col < w - 1
                && row < h - 1
                && obstacle[(row * w + col - 1) as usize]
                && obstacle[(row * w + col + 1) as usize]
                && obstacle[((row - 1) * w + col) as usize]
                && obstacle[((row + 1) * w + col) as usize];
            if interior {
                continue;
            }
            for &(dc, dr) in &offsets {
                let (c, rr) = (col + dc, row + dr);
                if c >= 0 && rr >= 0 && c < w && rr < h {
                    blocked[(rr as usize + PAD) * stride + c as usize + PAD] = true;
                }
            }
        }
    }
}

/// s(n) for every cell (eq. 3): obstacles in the square window of `window_m` radius around
/// the cell, excluding the cell itself, as a fraction of the window's cells. Cells outside
/// the map count as obstacles (a wall). A summed-area table makes it O(cells).
fn safety_cost(info: &GridInfo, obstacle: &[bool], window_m: f64, stride: usize) -> Vec<f32> {
    let (w, h) = (info.width, info.height);
    let mut safety = vec![0.0f32; stride * (h + 2 * PAD)];
    let k = (window_m / info.resolution).round() as usize;
    if k == 0 {
        return safety;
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
    let window_cells = (side * side - 1) as f32;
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
            safety[(row + PAD) * stride + col + PAD] = count as f32 / window_cells;
        }
    }
    safety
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
            inflation_radius_m: 0.5,
            ..GlobalPlannerConfig::default()
        };
        let cm = Costmap::new(&g, &cfg);
        // orthogonal neighbour centres are exactly 0.5 from the square: not closer, not blocked
        assert!(!cm.blocked[cm.index(3, 2)]);
        cfg.inflation_radius_m = 0.51;
        let cm = Costmap::new(&g, &cfg);
        assert!(cm.blocked[cm.index(3, 2)]);
        // diagonal centre is sqrt(0.5) = 0.707 away
        assert!(!cm.blocked[cm.index(3, 3)]);
        cfg.inflation_radius_m = 0.71;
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
