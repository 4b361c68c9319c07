//! Grid A*: the traditional 8-connected search (eq. 1, 2) and the improved 24-direction search
//! with the safety cost (eq. 3, Fig. 2/3).
//!
//! Both run on one engine: flat arrays indexed by padded cell, a binary heap with lazy
//! deletion, generation stamps instead of clearing arrays between searches, and no hashing.
//! A step's cost is `(a + c * s(target)) * length` [m]; the priority adds `b * h(n)`, with
//! h the Euclidean distance to the goal (eq. 2). PAPER-NOTES: s is weighted by the step length
//! and normalised by the window size so the cost does not depend on the grid's resolution; on
//! the paper's 1 m grid a unit step costs the paper's count / 8.
//!
//! Moves: the 8 neighbours, a diagonal only when both orthogonal cells beside it are free (no
//! corner cutting, as the MovingAI benchmarks). The improved search adds the outer ring of the
//! 5 x 5 block (16 moves of length 2, sqrt 5, 2 sqrt 2); each is taken only when every cell the
//! straight segment between the two centres touches (corners included) is free. That rule
//! implies the paper's unlocking rule ("1" unlocks "1^1", "2" unlocks "2^1..2^3") and keeps the
//! improved path never longer than the traditional one when c = 0.

use crate::config::Algorithm;
use crate::costmap::Costmap;
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// One move: the cell offset, its length in cells, and the cells that must be free besides
/// the target (offsets from the source).
#[derive(Debug, Clone)]
struct Move {
    dc: i32,
    dr: i32,
    length: f64,
    /// Cells the segment touches between source and target.
    through: Vec<(i32, i32)>,
}

/// The cells (other than the endpoints) that the segment between the centres of (0, 0) and
/// (dc, dr) touches, corners included. Cells are unit squares centred on integer points; a
/// cell is touched when the closed segment meets the closed square.
fn cells_touched(dc: i32, dr: i32) -> Vec<(i32, i32)> {
    let mut out = Vec::new();
    let (x1, y1) = (dc as f64, dr as f64);
    for c in dc.min(0)..=dc.max(0) {
        for r in dr.min(0)..=dr.max(0) {
            if (c, r) == (0, 0) || (c, r) == (dc, dr) {
                continue;
            }
            if segment_touches_square(0.0, 0.0, x1, y1, c as f64, r as f64) {
                out.push((c, r));
            }
        }
    }
    out
}

/// Whether the closed segment (x0, y0)-(x1, y1) meets the closed unit square centred at (cx, cy).
fn segment_touches_square(x0: f64, y0: f64, x1: f64, y1: f64, cx: f64, cy: f64) -> bool {
    // Liang-Barsky clipping against [cx-0.5, cx+0.5] x [cy-0.5, cy+0.5], closed bounds.
    let (dx, dy) = (x1 - x0, y1 - y0);
    let mut t0 = 0.0f64;
    let mut t1 = 1.0f64;
    for (p, q) in [
        (-dx, x0 - (cx - 0.5)),
        (dx, (cx + 0.5) - x0),
        (-dy, y0 - (cy - 0.5)),
        (dy, (cy + 0.5) - y0),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return false;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
        }
    }
    t0 <= t1 + 1e-12
}

fn moves(algorithm: Algorithm) -> Vec<Move> {
    let reach = match algorithm {
        Algorithm::Traditional => 1,
        Algorithm::Improved => 2,
    };
    let mut out = Vec::new();
    for dr in -reach..=reach {
        for dc in -reach..=reach {
            if (dc, dr) == (0, 0) {
                continue;
            }
            out.push(Move {
                dc,
                dr,
                length: ((dc * dc + dr * dr) as f64).sqrt(),
                through: cells_touched(dc, dr),
            });
        }
    }
    out
}

/// A move resolved to padded-index offsets for one costmap stride.
#[derive(Debug, Clone)]
struct IndexedMove {
    offset: isize,
    length_m: f64,
    through: Vec<isize>,
}

/// An entry of the open list; ordered so the heap pops the smallest f, ties going to the
/// larger cost so far (deeper nodes first: fewer expansions on open ground).
#[derive(Debug, Clone, Copy)]
struct Open {
    f: f64,
    cost: f64,
    index: u32,
}

impl PartialEq for Open {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for Open {}
impl PartialOrd for Open {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Open {
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .f
            .total_cmp(&self.f)
            .then(self.cost.total_cmp(&other.cost))
    }
}

/// Weights of eq. 3 for one search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Weights {
    /// a: path length.
    pub length: f64,
    /// b: heuristic.
    pub heuristic: f64,
    /// c: safety cost.
    pub safety: f64,
}

/// What one search found.
#[derive(Debug, Clone, PartialEq)]
pub struct SearchResult {
    /// Cells from start to goal (column, row), both included.
    pub cells: Vec<(usize, usize)>,
    /// Nodes taken off the open list.
    pub expansions: u64,
}

/// Why a search found nothing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SearchFailure {
    /// The open list ran empty: the goal is unreachable.
    NoPath,
    /// The expansion limit was reached.
    IterationLimit,
}

/// The A* engine with memory reused between searches.
#[derive(Debug, Clone)]
pub struct Search {
    moves: Vec<IndexedMove>,
    stride: usize,
    generation: u32,
    seen: Vec<u32>,
    closed: Vec<u32>,
    cost: Vec<f64>,
    parent: Vec<u32>,
    heap: BinaryHeap<Open>,
    /// Nodes taken off the open list by the last search.
    pub expansions: u64,
}

impl Search {
    /// An engine for `algorithm` on costmaps shaped like `costmap`.
    pub fn new(algorithm: Algorithm, costmap: &Costmap) -> Self {
        let stride = costmap.stride as isize;
        let res = costmap.info.resolution;
        let moves = moves(algorithm)
            .into_iter()
            .map(|m| IndexedMove {
                offset: m.dr as isize * stride + m.dc as isize,
                length_m: m.length * res,
                through: m
                    .through
                    .iter()
                    .map(|&(c, r)| r as isize * stride + c as isize)
                    .collect(),
            })
            .collect();
        let n = costmap.blocked.len();
        Search {
            moves,
            stride: costmap.stride,
            generation: 0,
            seen: vec![0; n],
            closed: vec![0; n],
            cost: vec![0.0; n],
            parent: vec![0; n],
            heap: BinaryHeap::new(),
            expansions: 0,
        }
    }

    fn next_generation(&mut self) {
        self.generation = self.generation.wrapping_add(1);
        if self.generation == 0 {
            // After 2^32 searches the stamps wrap: clear once.
            self.seen.fill(0);
            self.closed.fill(0);
            self.generation = 1;
        }
    }

    /// Searches from `start` to `goal` (padded indices of traversable cells).
    pub fn run(
        &mut self,
        costmap: &Costmap,
        start: usize,
        goal: usize,
        weights: Weights,
        max_expansions: u64,
    ) -> Result<SearchResult, SearchFailure> {
        debug_assert_eq!(costmap.stride, self.stride);
        self.next_generation();
        self.heap.clear();
        self.expansions = 0;
        let generation = self.generation;
        let res = costmap.info.resolution;
        let stride = self.stride;
        let (gc, gr) = ((goal % stride) as f64, (goal / stride) as f64);
        // eq. 2, scaled by b
        let h = |i: usize| -> f64 {
            let (c, r) = ((i % stride) as f64, (i / stride) as f64);
            weights.heuristic * res * ((gc - c).powi(2) + (gr - r).powi(2)).sqrt()
        };
        self.seen[start] = generation;
        self.cost[start] = 0.0;
        self.parent[start] = start as u32;
        self.heap.push(Open {
            f: h(start),
            cost: 0.0,
            index: start as u32,
        });
        let blocked = &costmap.blocked;
        let safety = &costmap.safety;
        while let Some(Open { cost, index, .. }) = self.heap.pop() {
            let i = index as usize;
            if self.closed[i] == generation || cost > self.cost[i] {
                continue; // a stale duplicate
            }
            self.closed[i] = generation;
            self.expansions += 1;
            if i == goal {
                return Ok(SearchResult {
                    cells: self.trace(costmap, start, goal),
                    expansions: self.expansions,
                });
            }
            if self.expansions >= max_expansions {
                return Err(SearchFailure::IterationLimit);
            }
            'moves: for m in &self.moves {
                let j = (i as isize + m.offset) as usize;
                if blocked[j] || self.closed[j] == generation {
                    continue;
                }
                for &t in &m.through {
                    if blocked[(i as isize + t) as usize] {
                        continue 'moves;
                    }
                }
                // eq. 3 without the heuristic: a * g + c * s, accumulated along the path
                let step = (weights.length + weights.safety * safety[j] as f64) * m.length_m;
                let new_cost = cost + step;
                if self.seen[j] != generation || new_cost < self.cost[j] {
                    self.seen[j] = generation;
                    self.cost[j] = new_cost;
                    self.parent[j] = i as u32;
                    self.heap.push(Open {
                        f: new_cost + h(j),
                        cost: new_cost,
                        index: j as u32,
                    });
                }
            }
        }
        Err(SearchFailure::NoPath)
    }

    fn trace(&self, costmap: &Costmap, start: usize, goal: usize) -> Vec<(usize, usize)> {
        let mut cells = vec![costmap.cell(goal)];
        let mut i = goal;
        while i != start {
            i = self.parent[i] as usize;
            cells.push(costmap.cell(i));
        }
        cells.reverse();
        cells
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segment_rule_matches_paper_notes() {
        // (0,0) -> (2,1) crosses (1,0) and (1,1)
        assert_eq!(cells_touched(2, 1), vec![(1, 0), (1, 1)]);
        assert_eq!(cells_touched(2, 0), vec![(1, 0)]);
        // the long diagonal touches the corner cells too, as a short diagonal does
        let mut d = cells_touched(2, 2);
        d.sort();
        assert_eq!(d, vec![(0, 1), (1, 0), (1, 1), (1, 2), (2, 1)]);
        // no corner cutting for the 8-neighbour diagonal
        let mut d = cells_touched(1, 1);
        d.sort();
        assert_eq!(d, vec![(0, 1), (1, 0)]);
        assert!(cells_touched(1, 0).is_empty());
    }

    #[test]
    fn move_sets() {
        assert_eq!(moves(Algorithm::Traditional).len(), 8);
        let m = moves(Algorithm::Improved);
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
