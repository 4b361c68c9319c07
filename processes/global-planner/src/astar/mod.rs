//! Grid A*: the traditional 8-connected search (eq. 1, 2) and the improved 24-direction search
//! with the safety cost (eq. 3, Fig. 2/3).
//!
//! Both run on one engine: flat arrays indexed by padded cell, a bucketed open list with
//! lazy deletion, generation stamps instead of clearing arrays between searches, and no hashing.
//! Which moves the static map allows from each cell is worked out once per map (a bit per
//! move, kept beside the cell's state word), so a neighbour costs one bit test and one load of
//! its state word. Parents are not stored: a cell's state word records the move that reached
//! it. An entry that could only go stale (its cell is reached more cheaply through an open
//! neighbour) is never pushed. `docs/global-planner.md` says why each of these, and what was
//! measured.
//!
//! A step's cost is `(a + c * s(target)) * length` \[m\]; the priority adds `b * h(n)`, with
//! h the Euclidean distance to the goal (eq. 2). s is weighted by the step length and
//! normalised by the window size so the cost does not depend on the grid's resolution (on the
//! paper's 1 m grid a unit step costs the paper's count / 8: `docs/paper-notes.md`).
//!
//! Moves: the 8 neighbours, a diagonal only when both orthogonal cells beside it are free (no
//! corner cutting, as the MovingAI benchmarks). The improved search adds the outer ring of the
//! 5 x 5 block (16 moves of length 2, sqrt 5, 2 sqrt 2); each is taken only when every cell the
//! straight segment between the two centres touches (corners included) is free. That rule
//! implies the paper's unlocking rule ("1" unlocks "1^1", "2" unlocks "2^1..2^3") and keeps the
//! improved path never longer than the traditional one when c = 0. With an inflation radius,
//! a long step also keeps it (up to half a cell diagonal) from obstacle squares: see
//! [`Search::new`].
//!
//! - [`moves`]: the move sets and the cells each move must find free.
//! - [`open_list`]: the bucketed open list.
//! - [`sort_network`]: the sorting networks its buckets are sorted with.
//! - [`cells`]: the per-cell state and unchecked access for the search loop.

pub mod cells;
pub mod moves;
pub mod open_list;
pub mod sort_network;

use crate::config::Algorithm;
use crate::costmap::Costmap;
use cells::{at, prefetch, set, set_word, Cell, BLOCKED, MOVE_BITS, MOVE_MASK};
use moves::{moves, reach, vias, IndexedMove};
use open_list::OpenList;

/// Weights of eq. 3 for one search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Weights {
    /// a: path length.
    pub length: f64,
    /// b: heuristic.
    pub heuristic: f64,
    /// c: safety cost.
    pub safety: f64,
    /// The inflation cost's weight (the costmap's band beyond the lethal radius).
    pub inflation: f64,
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

/// True when the target of move `m` from cell `i`, reached at `new_cost`, is already reached
/// more cheaply through a cell seen by this search that is one orthogonal step (costing
/// `unit_step`) from the target.
///
/// Such an entry could only go stale: with a consistent heuristic that cell pops first and
/// relaxes the target below `new_cost`, before this entry could pop. Not pushing it leaves the
/// search's result and its expansions unchanged and saves a push and a stale pop. It is the
/// common case on open ground: a diagonal neighbour that an open orthogonal neighbour reaches
/// for less.
///
/// # Safety
/// `i` is a traversable cell of the padded arrays `state` and `cost` (its move offsets, and
/// so `m.via`, stay inside them).
#[inline]
unsafe fn dominated<const VIAS: usize>(
    m: &IndexedMove,
    i: usize,
    new_cost: f64,
    unit_step: f64,
    state: &[Cell],
    cost: &[f64],
    seen: u32,
) -> bool {
    m.via[..VIAS].iter().any(|&v| {
        let c = (i as isize + v) as usize;
        // SAFETY: c is within `reach` cells of the traversable cell i (the caller's promise),
        // inside the padded arrays.
        let sc = unsafe { at(state, c) }.word;
        // seen or closed by this search (blocked cells are never either)
        sc != BLOCKED && sc & !MOVE_MASK >= seen && {
            // SAFETY: c is in bounds, as above.
            let cc = unsafe { at(cost, c) };
            cc + unit_step < new_cost
        }
    })
}

/// The A* engine with memory reused between searches.
///
/// The state of each cell is one 8-byte [`Cell`] (blocked, or when this search saw or closed
/// it and by which move; and the moves open from it), so the hot test of a neighbour touches
/// an array that stays in cache; the cost array is touched only for cells that are relaxed.
#[derive(Debug, Clone)]
pub struct Search {
    moves: Vec<IndexedMove>,
    /// Per move: the padded-index offsets of its target and of the cells it must find free.
    needs: Vec<Vec<isize>>,
    /// The farthest any of them lies from the source, in cells along an axis.
    needs_reach: usize,
    stride: usize,
    generation: u32,
    /// Per padded cell.
    state: Vec<Cell>,
    cost: Vec<f64>,
    open: OpenList,
    /// Skip entries that could only go stale (see [`dominated`]); off only to test that
    /// skipping them changes nothing.
    prune_dominated: bool,
    /// Nodes taken off the open list by the last search.
    pub expansions: u64,
}

/// The mask of the moves open from padded cell `i` of `blocked`: bit k set when move k's
/// target and every cell it must find free (`needs[k]`, offsets) are traversable; none from a
/// blocked cell.
fn free_moves(blocked: &[bool], i: usize, needs: &[Vec<isize>]) -> u32 {
    if blocked[i] {
        return 0;
    }
    let open = |t: isize| !blocked[(i as isize + t) as usize];
    needs.iter().enumerate().fold(0u32, |mask, (k, need)| {
        mask | (need.iter().all(|&t| open(t)) as u32) << k
    })
}

impl Search {
    /// An engine for `algorithm` on `costmap` (its blocked cells are copied in), for a robot
    /// kept `inflation_m` from obstacles.
    ///
    /// A step between two cells whose centres are free of the inflation keeps that clearance
    /// only to within half a cell diagonal, and a long step (2, 1) passes a corner that no
    /// 8-connected step comes near: on a coarse grid it may skim an obstacle closer than the
    /// robot's radius. So a long step also needs the cells within min(inflation, half a cell
    /// diagonal) of its segment free (with no inflation: the cells it touches,
    /// `docs/paper-notes.md`).
    pub fn new(algorithm: Algorithm, costmap: &Costmap, inflation_m: f64) -> Self {
        let stride = costmap.stride as isize;
        let res = costmap.info.resolution;
        let long_clearance = (inflation_m / res).clamp(0.0, std::f64::consts::FRAC_1_SQRT_2);
        let moves = moves(algorithm, long_clearance);
        // a move's index fits the state word's move bits and the free-move mask
        assert!(moves.len() <= (MOVE_MASK as usize).min(32));
        let indexed: Vec<IndexedMove> = moves
            .iter()
            .map(|m| IndexedMove::new(m, stride, reach(algorithm), moves.len(), res))
            .collect();
        let index_offset = |(c, r): (i32, i32)| r as isize * stride + c as isize;
        let needs: Vec<Vec<isize>> = moves
            .iter()
            .map(|m| {
                std::iter::once(index_offset((m.dc, m.dr)))
                    .chain(m.through.iter().map(|&c| index_offset(c)))
                    .collect()
            })
            .collect();
        let needs_reach = moves
            .iter()
            .flat_map(|m| m.through.iter().copied().chain([(m.dc, m.dr)]))
            .map(|(c, r)| c.unsigned_abs().max(r.unsigned_abs()) as usize)
            .max()
            .unwrap_or(0);
        // Which moves the static map leaves open, once, so the search tests one bit per move
        // instead of the target and the cells its segment touches. The 2-cell blocked border
        // keeps every offset of a traversable cell inside the array.
        let blocked = &costmap.blocked;
        let state = (0..blocked.len())
            .map(|i| Cell {
                word: if blocked[i] { BLOCKED } else { 0 },
                free_moves: free_moves(blocked, i, &needs),
            })
            .collect();
        Search {
            moves: indexed,
            needs,
            needs_reach,
            stride: costmap.stride,
            generation: 0,
            state,
            cost: vec![0.0; costmap.blocked.len()],
            open: OpenList::new(),
            prune_dominated: true,
            expansions: 0,
        }
    }

    /// Takes the cells at `newly` (padded indices) as blocked in `costmap`, which already
    /// has them blocked: they and every move that needed them close, as in an engine made on
    /// that costmap.
    pub fn block(&mut self, costmap: &Costmap, newly: &[usize]) {
        let (stride, rows) = (self.stride, costmap.blocked.len() / self.stride);
        let reach = self.needs_reach;
        let mut near = Vec::new();
        for &b in newly {
            self.state[b] = Cell {
                word: BLOCKED,
                free_moves: 0,
            };
            let (col, row) = (b % stride, b / stride);
            for r in row.saturating_sub(reach)..=(row + reach).min(rows - 1) {
                for c in col.saturating_sub(reach)..=(col + reach).min(stride - 1) {
                    near.push(r * stride + c);
                }
            }
        }
        near.sort_unstable();
        near.dedup();
        for i in near {
            self.state[i].free_moves = free_moves(&costmap.blocked, i, &self.needs);
        }
    }

    /// The open moves of every padded cell, for tests.
    #[cfg(test)]
    pub(crate) fn free_moves(&self) -> Vec<u32> {
        self.state.iter().map(|c| c.free_moves).collect()
    }

    fn next_generation(&mut self) {
        self.generation += 1;
        // stamps are 2 * generation (+1 when closed) shifted by MOVE_BITS and must stay
        // below BLOCKED
        if (2 * self.generation + 1) >= (BLOCKED >> MOVE_BITS) {
            for s in &mut self.state {
                if s.word != BLOCKED {
                    s.word = 0;
                }
            }
            self.generation = 1;
        }
    }

    /// Searches from `start` to `goal` (padded indices of traversable cells of the costmap
    /// this engine was made for; anything else panics).
    pub fn run(
        &mut self,
        costmap: &Costmap,
        start: usize,
        goal: usize,
        weights: Weights,
        max_expansions: u64,
    ) -> Result<SearchResult, SearchFailure> {
        debug_assert_eq!(costmap.stride, self.stride);
        assert_eq!(
            costmap.blocked.len(),
            self.state.len(),
            "costmap of another shape"
        );
        // the search loop's unchecked indexing relies on it (see `expand`)
        for cell in [start, goal] {
            assert!(
                self.state.get(cell).is_some_and(|s| s.word != BLOCKED),
                "start and goal must be traversable cells of the costmap"
            );
        }
        self.next_generation();
        self.expansions = 0;
        let found = match (
            weights.safety == 0.0 && weights.inflation == 0.0,
            self.moves.len(),
        ) {
            (true, 8) => {
                self.expand::<false, 8, { vias(8) }>(costmap, start, goal, weights, max_expansions)
            }
            (false, 8) => {
                self.expand::<true, 8, { vias(8) }>(costmap, start, goal, weights, max_expansions)
            }
            (true, _) => self.expand::<false, 24, { vias(24) }>(
                costmap,
                start,
                goal,
                weights,
                max_expansions,
            ),
            (false, _) => {
                self.expand::<true, 24, { vias(24) }>(costmap, start, goal, weights, max_expansions)
            }
        };
        found.map(|()| SearchResult {
            cells: self.trace(costmap, start, goal),
            expansions: self.expansions,
        })
    }

    /// The search loop; `CELL_COST` compiles the safety and inflation terms in or out.
    fn expand<const CELL_COST: bool, const MOVES: usize, const VIAS: usize>(
        &mut self,
        costmap: &Costmap,
        start: usize,
        goal: usize,
        weights: Weights,
        max_expansions: u64,
    ) -> Result<(), SearchFailure> {
        const { assert!(MOVES == 8 || MOVES == 24) };
        let moves: &[IndexedMove; MOVES] = self.moves[..].try_into().expect("8 or 24 moves");
        let seen = (2 * self.generation) << MOVE_BITS;
        let closed = (2 * self.generation + 1) << MOVE_BITS;
        // how many rows a move spans either way
        let reach = reach(if MOVES == 8 {
            Algorithm::Traditional
        } else {
            Algorithm::Improved
        }) as usize;
        let res = costmap.info.resolution;
        let stride = self.stride;
        let (gc, gr) = ((goal % stride) as f64, (goal / stride) as f64);
        let hw = weights.heuristic * res;
        // eq. 2, scaled by b, of the cell at (column, row)
        let h_at =
            |c: f64, r: f64| -> f64 { hw * ((gc - c) * (gc - c) + (gr - r) * (gr - r)).sqrt() };
        let h = |i: usize| -> f64 { h_at((i % stride) as f64, (i / stride) as f64) };
        let safety = &costmap.safety[..];
        let inflation = &costmap.inflation_cost[..];
        let state = &mut self.state[..];
        let cost = &mut self.cost[..];
        state[start].word = seen;
        cost[start] = 0.0;
        // dominated entries are skipped only where the heuristic is consistent (b <= a), which
        // is what makes them stale
        let prune = self.prune_dominated && weights.heuristic <= weights.length;
        let longest = self.moves.iter().map(|m| m.length_m).fold(0.0, f64::max);
        let span =
            (weights.length + weights.safety + weights.inflation + weights.heuristic) * longest;
        self.open.reset(span, h(start));
        self.open.push(h(start), start);
        // counted here, not in the field: the compiler cannot keep a field in a register
        // across the open list's stores
        let mut expansions = 0;
        // The invariant every unchecked access below rests on: the open list holds only the
        // start, checked traversable by `run`, and targets of moves open from a traversable
        // cell, which are traversable (`Cell::free_moves`). So a popped `i` is a traversable
        // cell, and every index the loop touches is `i` or within `reach` rows and columns of
        // it: inside `state`, `cost`, `safety` and `inflation` (one entry per padded cell each), whose
        // blocked border is `costmap::PAD` >= `reach` cells wide.
        while let Some(i) = self.open.pop() {
            // SAFETY: i is traversable (the invariant above), so in bounds.
            let word = unsafe { at(state, i) }.word;
            if word & !MOVE_MASK == closed {
                // A stale duplicate: with a consistent heuristic the better entry of the same
                // node always pops first and closes it.
                continue;
            }
            // SAFETY: i is in bounds, as above.
            unsafe { set_word(state, i, closed | (word & MOVE_MASK)) };
            expansions += 1;
            if i == goal {
                self.expansions = expansions;
                return Ok(());
            }
            if expansions >= max_expansions {
                self.expansions = expansions;
                return Err(SearchFailure::IterationLimit);
            }
            // The rows around the cell likely to pop next, so its neighbours' state and cost
            // are in cache by then.
            if let Some(next) = self.open.likely_next() {
                for dr in [-1, 0, 1, -2, 2].into_iter().take(2 * reach + 1) {
                    let row = (next as isize + dr * stride as isize) as usize;
                    prefetch(state, row);
                    prefetch(cost, row);
                }
            }
            // SAFETY: i is in bounds, as above.
            let (here, open_moves) = unsafe { (at(cost, i), at(state, i).free_moves) };
            // one division per expansion; the neighbours' coordinates are offsets from these
            let (ci, ri) = ((i % stride) as f64, (i / stride) as f64);
            // The body is written out once per move (a loop over the moves is not unrolled),
            // so each move's tests get their own branches, which the predictor learns per
            // direction.
            macro_rules! relax {
                ($($k:literal)*) => {$(
                    'neighbour: {
                        const K: usize = $k;
                        if open_moves & (1 << K) == 0 {
                            break 'neighbour;
                        }
                        let m = &moves[K];
                        let j = (i as isize + m.offset) as usize;
                        // SAFETY: move K is open from i, so j is a traversable cell.
                        let sj = unsafe { at(state, j) }.word;
                        if sj & !MOVE_MASK == closed {
                            break 'neighbour;
                        }
                        // eq. 3 without the heuristic: a * g + c * s, accumulated along the
                        // path, with the inflation cost beside s; the weight per metre into
                        // cell j
                        let weight = if CELL_COST {
                            // SAFETY: j is traversable, so in bounds.
                            let (s, inflated) = unsafe { (at(safety, j), at(inflation, j)) };
                            weights.length
                                + weights.safety * s as f64
                                + weights.inflation * inflated as f64
                        } else {
                            weights.length
                        };
                        let new_cost = here + weight * m.length_m;
                        // SAFETY: j is in bounds, and i is traversable, which `dominated`
                        // asks for.
                        let improves = unsafe {
                            (sj & !MOVE_MASK != seen || new_cost < at(cost, j))
                                && !(prune
                                    && dominated::<VIAS>(
                                        m, i, new_cost, weight * res, state, cost, seen,
                                    ))
                        };
                        if improves {
                            // SAFETY: j is in bounds.
                            unsafe {
                                set_word(state, j, seen | K as u32);
                                set(cost, j, new_cost);
                            }
                            let f = new_cost + h_at(ci + m.dc, ri + m.dr);
                            self.open.push(f, j);
                        }
                    }
                )*};
            }
            relax!(0 1 2 3 4 5 6 7);
            if MOVES == 24 {
                relax!(8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23);
            }
        }
        self.expansions = expansions;
        Err(SearchFailure::NoPath)
    }

    fn trace(&self, costmap: &Costmap, start: usize, goal: usize) -> Vec<(usize, usize)> {
        let mut cells = vec![costmap.cell(goal)];
        let mut i = goal;
        while i != start {
            let m = &self.moves[(self.state[i].word & MOVE_MASK) as usize];
            i = (i as isize - m.offset) as usize;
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
    fn skipping_dominated_entries_changes_no_result() {
        // a deterministic scatter of obstacles, 30 % of the cells
        let (w, h) = (60, 40);
        let mut seed = 12345u64;
        let rows: Vec<String> = (0..h)
            .map(|_| {
                (0..w)
                    .map(|_| {
                        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1);
                        if (seed >> 33) % 10 < 3 {
                            '#'
                        } else {
                            '.'
                        }
                    })
                    .collect()
            })
            .collect();
        let rows: Vec<&str> = rows.iter().map(String::as_str).collect();
        let grid = crate::tests::grid(&rows);
        for (algorithm, safety, inflation) in [
            (Algorithm::Traditional, 0.0, 0.0),
            (Algorithm::Improved, 0.0, 0.0),
            (Algorithm::Improved, 2.0, 0.0),
            (Algorithm::Improved, 2.0, 0.3),
        ] {
            let config = crate::GlobalPlannerConfig {
                lethal_radius_m: inflation,
                ..crate::GlobalPlannerConfig::default()
            };
            let cm = Costmap::new(&grid, &config);
            let mut pruned = Search::new(algorithm, &cm, inflation);
            let mut full = Search::new(algorithm, &cm, inflation);
            full.prune_dominated = false;
            let free: Vec<usize> = (0..cm.blocked.len()).filter(|&i| !cm.blocked[i]).collect();
            let weights = Weights {
                length: 1.0,
                heuristic: 1.0,
                safety,
                inflation: 0.0,
            };
            let mut found = 0;
            for n in 0..150 {
                let (start, goal) = (
                    free[(n * 37) % free.len()],
                    free[(n * 101 + 7) % free.len()],
                );
                let a = pruned.run(&cm, start, goal, weights, u64::MAX);
                let b = full.run(&cm, start, goal, weights, u64::MAX);
                assert_eq!(a, b, "{algorithm:?} c = {safety} from {start} to {goal}");
                found += a.is_ok() as usize;
            }
            assert!(
                found > 50,
                "{algorithm:?}: only {found} of 150 problems solvable"
            );
        }
    }
}
