//! The occupancy grid every process uses (the `map` topic's cells with their geometry), the
//! conversions between cells and metres, and the built-in map `paper`. Reading map files is
//! map-server's.

use crate::messages::{GridHeader, Pose2D};

/// Occupancy of a free cell.
pub const FREE: i8 = 0;
/// Occupancy of an occupied cell.
pub const OCCUPIED: i8 = 100;
/// Occupancy of an unknown cell.
pub const UNKNOWN: i8 = -1;

/// The offsets (columns, rows) of a cell's 8 neighbours: the 4 that share a side, then the 4
/// that share a corner.
pub const NEIGHBOURS_8: [(i64, i64); 8] = [
    (1, 0),
    (-1, 0),
    (0, 1),
    (0, -1),
    (1, 1),
    (1, -1),
    (-1, 1),
    (-1, -1),
];

/// Where a grid lies in the map frame and how big its cells are.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridInfo {
    /// Cells per row.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Cell edge [m/cell].
    pub resolution: f64,
    /// The pose of cell (0, 0)'s lower-left corner in the map frame (ROS convention).
    pub origin: Pose2D,
}

impl GridInfo {
    /// Number of cells.
    pub fn len(&self) -> usize {
        self.width * self.height
    }

    /// True for a grid without cells (never produced by the loaders).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Index of cell (column, row) in the row-major cell array.
    #[inline]
    pub fn index(&self, col: usize, row: usize) -> usize {
        row * self.width + col
    }

    /// The centre of cell (column, row) in the map frame \[m\].
    pub fn cell_center(&self, col: usize, row: usize) -> (f64, f64) {
        self.grid_to_world(
            (col as f64 + 0.5) * self.resolution,
            (row as f64 + 0.5) * self.resolution,
        )
    }

    /// A point in the grid's own frame (metres from the origin corner, along its axes) to the
    /// map frame.
    pub fn grid_to_world(&self, gx: f64, gy: f64) -> (f64, f64) {
        let (s, c) = self.origin.yaw.sin_cos();
        (
            self.origin.x + c * gx - s * gy,
            self.origin.y + s * gx + c * gy,
        )
    }

    /// A point in the map frame to the grid's own frame (metres from the origin corner).
    pub fn world_to_grid(&self, x: f64, y: f64) -> (f64, f64) {
        let (s, c) = self.origin.yaw.sin_cos();
        let (dx, dy) = (x - self.origin.x, y - self.origin.y);
        (c * dx + s * dy, -s * dx + c * dy)
    }

    /// The cell containing map-frame point (x, y), or `None` outside the grid.
    pub fn world_to_cell(&self, x: f64, y: f64) -> Option<(usize, usize)> {
        let (gx, gy) = self.world_to_grid(x, y);
        let col = (gx / self.resolution).floor();
        let row = (gy / self.resolution).floor();
        if col >= 0.0 && row >= 0.0 && (col as usize) < self.width && (row as usize) < self.height {
            Some((col as usize, row as usize))
        } else {
            None
        }
    }
}

impl GridInfo {
    /// Calls `visit(col, row)` for every cell of the grid the segment from map-frame point
    /// `from` to `to` passes through, in order from `from`'s cell (an exact grid traversal,
    /// Amanatides and Woo 1987); cells outside the grid are skipped, and the walk stops when
    /// `visit` returns false.
    pub fn walk_segment(
        &self,
        from: (f64, f64),
        to: (f64, f64),
        mut visit: impl FnMut(usize, usize) -> bool,
    ) {
        let inv = 1.0 / self.resolution;
        let (gx0, gy0) = self.world_to_grid(from.0, from.1);
        let (gx1, gy1) = self.world_to_grid(to.0, to.1);
        let (px, py) = (gx0 * inv, gy0 * inv);
        let (dx, dy) = (gx1 * inv - px, gy1 * inv - py);
        let (mut c, mut r) = (px.floor() as i64, py.floor() as i64);
        let (end_c, end_r) = ((gx1 * inv).floor() as i64, (gy1 * inv).floor() as i64);
        let step_c = if dx > 0.0 { 1 } else { -1 };
        let step_r = if dy > 0.0 { 1 } else { -1 };
        // parameter t in [0, 1] along the segment at which the next column / row line is hit
        let next_line = |p: f64, d: f64, cell: i64| {
            if d > 0.0 {
                ((cell + 1) as f64 - p) / d
            } else if d < 0.0 {
                (cell as f64 - p) / d
            } else {
                f64::INFINITY
            }
        };
        let (mut t_c, mut t_r) = (next_line(px, dx, c), next_line(py, dy, r));
        let (dt_c, dt_r) = (
            if dx != 0.0 {
                1.0 / dx.abs()
            } else {
                f64::INFINITY
            },
            if dy != 0.0 {
                1.0 / dy.abs()
            } else {
                f64::INFINITY
            },
        );
        let cells = (end_c - c).abs() + (end_r - r).abs();
        for _ in 0..=cells {
            let inside =
                c >= 0 && r >= 0 && (c as usize) < self.width && (r as usize) < self.height;
            if inside && !visit(c as usize, r as usize) {
                return;
            }
            if (c, r) == (end_c, end_r) {
                return;
            }
            if t_c < t_r {
                c += step_c;
                t_c += dt_c;
            } else {
                r += step_r;
                t_r += dt_r;
            }
        }
    }
}

/// An occupancy grid as ROS `nav_msgs/OccupancyGrid`: row-major cells, row 0 at the origin,
/// values -1 unknown, 0 free .. 100 occupied.
#[derive(Debug, Clone, PartialEq)]
pub struct OccupancyGrid {
    /// Geometry.
    pub info: GridInfo,
    /// `info.width * info.height` occupancy values.
    pub cells: Vec<i8>,
}

/// How many cells of each kind a grid has (as `map-server --check` prints them).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct CellCounts {
    /// Cells with value 100.
    pub occupied: usize,
    /// Cells with value 0.
    pub free: usize,
    /// Cells with value -1.
    pub unknown: usize,
}

impl OccupancyGrid {
    /// The value of cell (column, row).
    #[inline]
    pub fn get(&self, col: usize, row: usize) -> i8 {
        self.cells[self.info.index(col, row)]
    }

    /// Counts cells that are exactly occupied (100), free (0) and unknown (-1); values in
    /// between (scale mode) count as none of them.
    pub fn counts(&self) -> CellCounts {
        count_cells(&self.cells)
    }

    /// A stable 64-bit identity of the map (FNV-1a over geometry and cells): equal maps get
    /// equal ids across processes and restarts.
    pub fn map_id(&self) -> u64 {
        map_id(&self.info, &self.cells)
    }

    /// The wire header for this grid, with the given sequence number and stamp.
    pub fn header(&self, seq: u64, stamp_ns: u64) -> GridHeader {
        GridHeader {
            seq,
            stamp_ns,
            map_id: self.map_id(),
            resolution: self.info.resolution,
            origin: self.info.origin,
            width: self.info.width as u32,
            height: self.info.height as u32,
        }
    }

    /// Builds a grid from a received (already validated) header and its cells.
    pub fn from_wire(header: &GridHeader, cells: &[i8]) -> Self {
        OccupancyGrid {
            info: GridInfo {
                width: header.width as usize,
                height: header.height as usize,
                resolution: header.resolution,
                origin: header.origin,
            },
            cells: cells.to_vec(),
        }
    }
}

/// See [`OccupancyGrid::counts`]; usable on cells that are not (yet) an `OccupancyGrid`.
pub fn count_cells(cells: &[i8]) -> CellCounts {
    let mut counts = CellCounts::default();
    for &c in cells {
        match c {
            OCCUPIED => counts.occupied += 1,
            FREE => counts.free += 1,
            UNKNOWN => counts.unknown += 1,
            _ => {}
        }
    }
    counts
}

/// See [`OccupancyGrid::map_id`].
pub fn map_id(info: &GridInfo, cells: &[i8]) -> u64 {
    const OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
    const PRIME: u64 = 0x0000_0100_0000_01b3;
    let mut h = OFFSET;
    let mut feed = |bytes: &[u8]| {
        for &b in bytes {
            h ^= b as u64;
            h = h.wrapping_mul(PRIME);
        }
    };
    feed(&(info.width as u64).to_le_bytes());
    feed(&(info.height as u64).to_le_bytes());
    feed(&info.resolution.to_le_bytes());
    feed(&info.origin.x.to_le_bytes());
    feed(&info.origin.y.to_le_bytes());
    feed(&info.origin.yaw.to_le_bytes());
    // SAFETY: i8 and u8 have the same size and alignment.
    feed(unsafe { core::slice::from_raw_parts(cells.as_ptr().cast::<u8>(), cells.len()) });
    h
}

/// The built-in map `paper`: the reconstruction of the paper's Fig. 1, 32 x 24 cells of 1 m,
/// cell (i, j) centred at (i, j) m, start (3, 3), goal (28, 20). Drawn as the map image
/// shows it (top row first): `#` occupied, `.` free.
pub const PAPER: &str = "
    ################################
    #............###...............#
    #............###...............#
    #............###..........##...#
    #............###..........##...#
    #............###...............#
    #..##........###...............#
    #..##........###....######.....#
    #..##........###.........#.....#
    #............###.........#.....#
    #.....###....###.........#.....#
    #.....###................#.....#
    #.....###................#.....#
    #.....###...........######.....#
    #.....###....###...............#
    #.....###....###...............#
    #.....###....###...........###.#
    #............###...........###.#
    #............###.##........###.#
    #........##..###.##............#
    #........##..###.##............#
    #........##..###.##............#
    #............###...............#
    ################################
";

/// The built-in map `paper` ([`PAPER`]) as a grid: the map every crate's tests, benchmarks and
/// the paper's scenarios use, with no map file to read.
pub fn paper() -> OccupancyGrid {
    OccupancyGrid::from_text(PAPER, 1.0, Pose2D::new(-0.5, -0.5, 0.0))
        .expect("the built-in drawing is a rectangle of known symbols")
}

impl OccupancyGrid {
    /// A grid drawn as text, top row first (as a map image shows it): `#` occupied, `.` free,
    /// `?` unknown; blank lines and indentation are ignored. For built-in maps and tests.
    pub fn from_text(text: &str, resolution: f64, origin: Pose2D) -> Result<Self, String> {
        let rows: Vec<&str> = text
            .lines()
            .map(str::trim)
            .filter(|l| !l.is_empty())
            .collect();
        let width = rows.first().map_or(0, |r| r.len());
        if width == 0 {
            return Err("an empty drawing".into());
        }
        let info = GridInfo {
            width,
            height: rows.len(),
            resolution,
            origin,
        };
        let mut cells = vec![UNKNOWN; info.len()];
        // row 0 of the grid is the bottom line of the drawing
        for (row, line) in rows.iter().rev().enumerate() {
            if line.len() != width {
                return Err(format!(
                    "line {} has {} cells, the first {width}",
                    rows.len() - row,
                    line.len()
                ));
            }
            for (col, symbol) in line.chars().enumerate() {
                cells[info.index(col, row)] = match symbol {
                    '#' => OCCUPIED,
                    '.' => FREE,
                    '?' => UNKNOWN,
                    other => return Err(format!("unknown cell symbol {other:?}")),
                };
            }
        }
        Ok(OccupancyGrid { info, cells })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn info(yaw: f64) -> GridInfo {
        GridInfo {
            width: 4,
            height: 3,
            resolution: 0.5,
            origin: Pose2D::new(1.0, 2.0, yaw),
        }
    }

    #[test]
    fn cell_centres_and_back() {
        let i = info(0.0);
        assert_eq!(i.cell_center(0, 0), (1.25, 2.25));
        assert_eq!(i.world_to_cell(1.25, 2.25), Some((0, 0)));
        assert_eq!(i.world_to_cell(2.99, 3.49), Some((3, 2)));
        assert_eq!(i.world_to_cell(3.0, 2.0), None);
        assert_eq!(i.world_to_cell(0.99, 2.0), None);
    }

    #[test]
    fn rotated_origin_round_trips() {
        let i = info(1.0);
        for (c, r) in [(0, 0), (3, 2), (1, 2)] {
            let (x, y) = i.cell_center(c, r);
            assert_eq!(i.world_to_cell(x, y), Some((c, r)));
        }
        // yaw 90 deg: the grid's +x axis points along the map's +y
        let i = info(core::f64::consts::FRAC_PI_2);
        let (x, y) = i.cell_center(0, 0);
        assert!((x - 0.75).abs() < 1e-12 && (y - 2.25).abs() < 1e-12);
    }

    #[test]
    fn map_id_changes_with_cells() {
        let g = OccupancyGrid {
            info: info(0.0),
            cells: vec![0; 12],
        };
        let mut h = g.clone();
        h.cells[5] = 100;
        assert_ne!(g.map_id(), h.map_id());
        assert_eq!(g.map_id(), g.clone().map_id());
    }

    #[test]
    fn a_segment_walks_every_cell_it_crosses_in_order() {
        let info = GridInfo {
            width: 10,
            height: 10,
            resolution: 0.5,
            origin: Pose2D::new(-1.0, -1.0, 0.0),
        };
        let walk = |from, to| {
            let mut cells = Vec::new();
            info.walk_segment(from, to, |c, r| {
                cells.push((c, r));
                true
            });
            cells
        };
        // along a row
        assert_eq!(
            walk((-0.9, -0.9), (0.4, -0.9)),
            vec![(0, 0), (1, 0), (2, 0)]
        );
        // a diagonal crosses each column and row line once: steps of one cell each
        let d = walk((-0.9, -0.8), (1.1, 1.15));
        assert_eq!(d.first(), Some(&(0, 0)));
        assert_eq!(d.last(), Some(&(4, 4)));
        assert!(d.windows(2).all(|w| {
            let (a, b) = (w[0], w[1]);
            a.0.abs_diff(b.0) + a.1.abs_diff(b.1) == 1
        }));
        assert_eq!(d.len(), 9);
        // backwards, and clipped to the grid
        assert_eq!(
            walk((0.4, -0.9), (-5.0, -0.9)),
            vec![(2, 0), (1, 0), (0, 0)]
        );
        // stops when told
        let mut n = 0;
        info.walk_segment((-0.9, -0.9), (3.9, -0.9), |_, _| {
            n += 1;
            n < 3
        });
        assert_eq!(n, 3);
    }
}
