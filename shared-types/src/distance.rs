//! The nearest obstacle cell of every cell of an occupancy grid: an exact Euclidean distance
//! transform with feature (Felzenszwalb and Huttenlocher 2012), linear in cells, on which the
//! local planner's clearance stands.

use crate::grid::GridInfo;

/// No obstacle cell anywhere on the grid.
pub const NO_CELL: u32 = u32::MAX;

/// For every cell of `obstacle` (row-major, `info`'s width and height), the index of the
/// nearest obstacle cell by centre distance (itself for an obstacle cell); [`NO_CELL`] when
/// the grid has none.
pub fn nearest_obstacles(info: &GridInfo, obstacle: &[bool]) -> Vec<u32> {
    const NONE: u32 = NO_CELL;
    let (w, h) = (info.width, info.height);
    assert_eq!(obstacle.len(), w * h, "one flag a cell");
    // Pass 1, per column: the nearest obstacle row (exact in 1D, two sweeps).
    let mut near_row = vec![NONE; w * h];
    for c in 0..w {
        let mut last = NONE;
        for r in 0..h {
            if obstacle[r * w + c] {
                last = r as u32;
            }
            near_row[r * w + c] = last;
        }
        let mut next = NONE;
        for r in (0..h).rev() {
            if obstacle[r * w + c] {
                next = r as u32;
            }
            let here = near_row[r * w + c];
            let better = match (here, next) {
                (NONE, n) => n,
                (p, NONE) => p,
                (p, n) => {
                    if (r as i64 - p as i64).abs() <= (n as i64 - r as i64).abs() {
                        p
                    } else {
                        n
                    }
                }
            };
            near_row[r * w + c] = better;
        }
    }
    // Pass 2, per row: lower envelope of parabolas f(q) + (x - q)^2 over columns q.
    let mut nearest = vec![NONE; w * h];
    let mut v = vec![0usize; w];
    let mut z = vec![0f64; w + 1];
    let mut f = vec![0f64; w];
    for r in 0..h {
        let mut sites = 0usize;
        for q in 0..w {
            let nr = near_row[r * w + q];
            f[q] = if nr == NONE {
                f64::INFINITY
            } else {
                ((nr as f64) - r as f64).powi(2)
            };
        }
        // build the envelope of the finite parabolas
        for q in 0..w {
            if f[q].is_infinite() {
                continue;
            }
            loop {
                if sites == 0 {
                    v[0] = q;
                    z[0] = f64::NEG_INFINITY;
                    z[1] = f64::INFINITY;
                    sites = 1;
                    break;
                }
                let p = v[sites - 1];
                let s = ((f[q] + (q * q) as f64) - (f[p] + (p * p) as f64))
                    / (2.0 * (q as f64 - p as f64));
                if s <= z[sites - 1] {
                    sites -= 1;
                    continue;
                }
                v[sites] = q;
                z[sites] = s;
                z[sites + 1] = f64::INFINITY;
                sites += 1;
                break;
            }
        }
        if sites == 0 {
            continue;
        }
        let mut k = 0;
        for x in 0..w {
            while z[k + 1] < x as f64 {
                k += 1;
            }
            let q = v[k];
            nearest[r * w + x] = (near_row[r * w + q] as usize * w + q) as u32;
        }
    }
    nearest
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_cell_s_nearest_obstacle_is_the_nearest_by_brute_force() {
        let grid = crate::grid::paper();
        let info = grid.info;
        let obstacle: Vec<bool> = grid.cells.iter().map(|&c| c >= 65).collect();
        let nearest = nearest_obstacles(&info, &obstacle);
        let w = info.width;
        let sites: Vec<usize> = (0..obstacle.len()).filter(|&i| obstacle[i]).collect();
        let dist = |i: usize, s: usize| {
            ((s % w) as f64 - (i % w) as f64).hypot((s / w) as f64 - (i / w) as f64)
        };
        for (i, &n) in nearest.iter().enumerate() {
            let exact = sites
                .iter()
                .map(|&s| dist(i, s))
                .fold(f64::INFINITY, f64::min);
            assert!((dist(i, n as usize) - exact).abs() < 1e-9, "cell {i}");
        }
        // a grid without obstacles has no nearest anywhere
        let none = nearest_obstacles(&info, &vec![false; obstacle.len()]);
        assert!(none.iter().all(|&n| n == NO_CELL));
    }
}
