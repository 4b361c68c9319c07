//! The moves of each search: the 8 neighbours of the traditional search, and the 24 of the
//! improved one (the outer ring of the 5 x 5 block, Fig. 2/3), each with the cells it must
//! find free.

use crate::config::Algorithm;

/// One move: the cell offset, its length in cells, and the cells that must be free besides
/// the target (offsets from the source).
#[derive(Debug, Clone)]
pub(super) struct Move {
    pub(super) dc: i32,
    pub(super) dr: i32,
    pub(super) length: f64,
    /// Cells the segment touches between source and target.
    pub(super) through: Vec<(i32, i32)>,
}

/// The cells (other than the endpoints) whose squares lie within `clearance` cells of the
/// segment between the centres of (0, 0) and (dc, dr): with 0, the cells it touches, corners
/// included. Cells are unit squares centred on integer points.
pub(super) fn cells_within(dc: i32, dr: i32, clearance: f64) -> Vec<(i32, i32)> {
    // a hair of tolerance: a segment through a corner point touches that cell
    const EPS: f64 = 1e-12;
    let pad = clearance.ceil() as i32;
    let mut out = Vec::new();
    for c in dc.min(0) - pad..=dc.max(0) + pad {
        for r in dr.min(0) - pad..=dr.max(0) + pad {
            if (c, r) == (0, 0) || (c, r) == (dc, dr) {
                continue;
            }
            let d = crate::optimize::segment_square_distance(
                (0.0, 0.0),
                (dc as f64, dr as f64),
                c as f64 - 0.5,
                r as f64 - 0.5,
            );
            if d <= clearance + EPS {
                out.push((c, r));
            }
        }
    }
    out
}

/// How many cells the dominance test checks per move of the traditional and the improved
/// move set. A fixed count per set keeps that test free of a loop.
pub(super) const VIAS_TRADITIONAL: usize = 2;
/// See [`VIAS_TRADITIONAL`].
pub(super) const VIAS_IMPROVED: usize = 4;

/// How many cells the dominance test checks per move of a set of `moves` moves.
pub(super) const fn vias(moves: usize) -> usize {
    if moves == 8 {
        VIAS_TRADITIONAL
    } else {
        VIAS_IMPROVED
    }
}

/// How far (in cells, per axis) a move of `algorithm` reaches.
pub(super) fn reach(algorithm: Algorithm) -> i32 {
    match algorithm {
        Algorithm::Traditional => 1,
        Algorithm::Improved => 2,
    }
}

/// The moves of `algorithm`; the long ones (the improved search's outer ring) keep
/// `long_clearance` cells from every blocked cell's square, see
/// [`Search::new`](super::Search::new).
pub(super) fn moves(algorithm: Algorithm, long_clearance: f64) -> Vec<Move> {
    let reach = reach(algorithm);
    let mut out = Vec::new();
    for dr in -reach..=reach {
        for dc in -reach..=reach {
            if (dc, dr) == (0, 0) {
                continue;
            }
            let long = i32::abs(dc).max(i32::abs(dr)) == 2;
            out.push(Move {
                dc,
                dr,
                length: ((dc * dc + dr * dr) as f64).sqrt(),
                through: cells_within(dc, dr, if long { long_clearance } else { 0.0 }),
            });
        }
    }
    out
}

/// A move resolved to padded-index offsets for one costmap stride.
#[derive(Debug, Clone, Copy)]
pub(super) struct IndexedMove {
    pub(super) offset: isize,
    /// The offset as (column, row), so a neighbour's coordinates need no division.
    pub(super) dc: f64,
    pub(super) dr: f64,
    pub(super) length_m: f64,
    /// Cells (offsets from the source) one orthogonal step from the target, other than the
    /// source: see the search's dominance test. Two for every 8-connected move, two to four
    /// for the improved search's; padded with repeats of the first to [`VIAS_IMPROVED`].
    pub(super) via: [isize; VIAS_IMPROVED],
}

impl IndexedMove {
    /// `m` for a costmap of row length `stride` and resolution `res`, in a search of `count`
    /// moves reaching `reach` cells.
    pub(super) fn new(m: &Move, stride: isize, reach: i32, count: usize, res: f64) -> Self {
        let index_offset = |(c, r): (i32, i32)| r as isize * stride + c as isize;
        let mut via = [0isize; VIAS_IMPROVED];
        let mut via_len = 0;
        for (ec, er) in [(1, 0), (-1, 0), (0, 1), (0, -1)] {
            let (vc, vr) = (m.dc - ec, m.dr - er);
            if (vc, vr) != (0, 0) && vc.abs().max(vr.abs()) <= reach {
                via[via_len] = index_offset((vc, vr));
                via_len += 1;
            }
        }
        assert!(via_len >= 1 && via_len <= vias(count));
        // a repeated test gives the same answer
        for k in via_len..VIAS_IMPROVED {
            via[k] = via[0];
        }
        IndexedMove {
            via,
            offset: index_offset((m.dc, m.dr)),
            dc: m.dc as f64,
            dr: m.dr as f64,
            length_m: m.length * res,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segment_rule_matches_paper_notes() {
        // (0,0) -> (2,1) crosses (1,0) and (1,1)
        assert_eq!(cells_within(2, 1, 0.0), vec![(1, 0), (1, 1)]);
        assert_eq!(cells_within(2, 0, 0.0), vec![(1, 0)]);
        // the long diagonal touches the corner cells too, as a short diagonal does
        let mut d = cells_within(2, 2, 0.0);
        d.sort();
        assert_eq!(d, vec![(0, 1), (1, 0), (1, 1), (1, 2), (2, 1)]);
        // no corner cutting for the 8-neighbour diagonal
        let mut d = cells_within(1, 1, 0.0);
        d.sort();
        assert_eq!(d, vec![(0, 1), (1, 0)]);
        assert!(cells_within(1, 0, 0.0).is_empty());
    }

    #[test]
    fn with_inflation_a_long_step_keeps_clear_of_the_corner_it_passes() {
        // (0,0) -> (2,1) passes cell (0,1)'s corner (0.5, 0.5) at 0.22 cells: a robot kept
        // 0.3 cells from obstacles may not take it past an obstacle there
        let d = crate::optimize::segment_square_distance((0.0, 0.0), (2.0, 1.0), -0.5, 0.5);
        assert!((d - 0.5 / 5f64.sqrt()).abs() < 1e-12);
        assert!(!cells_within(2, 1, 0.2).contains(&(0, 1)));
        assert!(cells_within(2, 1, 0.3).contains(&(0, 1)));
        // the 8-connected moves are left as they are, whatever the clearance
        let m = moves(Algorithm::Improved, 0.7);
        let straight = m.iter().find(|m| (m.dc, m.dr) == (1, 0)).unwrap();
        assert!(straight.through.is_empty());
    }

    #[test]
    fn move_sets() {
        assert_eq!(moves(Algorithm::Traditional, 0.0).len(), 8);
        let m = moves(Algorithm::Improved, 0.0);
        assert_eq!(m.len(), 24);
        let mut lengths: Vec<f64> = m.iter().map(|m| m.length).collect();
        lengths.sort_by(f64::total_cmp);
        lengths.dedup();
        let expected = [1.0, 2f64.sqrt(), 2.0, 5f64.sqrt(), 8f64.sqrt()];
        assert_eq!(lengths.len(), expected.len());
        for (a, b) in lengths.iter().zip(expected) {
            assert!((a - b).abs() < 1e-12);
        }
    }
}
