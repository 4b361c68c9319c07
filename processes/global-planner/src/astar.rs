//! Grid A*: the traditional 8-connected search (eq. 1, 2) and the improved 24-direction search
//! with the safety cost (eq. 3, Fig. 2/3).
//!
//! Both run on one engine: flat arrays indexed by padded cell, a bucketed open list with
//! lazy deletion, generation stamps instead of clearing arrays between searches, and no hashing.
//! Which moves the static map allows from each cell is worked out once per map (a bit per
//! move, kept beside the cell's state word), so a neighbour costs one bit test and one load of
//! its state word.
//! Parents are not stored: a cell's state word records the move that reached it. An entry that
//! could only go stale (its cell is reached more cheaply through an open neighbour) is never
//! pushed: on open ground that was a third of all pushes.
//! A step's cost is `(a + c * s(target)) * length` \[m\]; the priority adds `b * h(n)`, with
//! h the Euclidean distance to the goal (eq. 2). PAPER-NOTES: s is weighted by the step length
//! and normalised by the window size so the cost does not depend on the grid's resolution; on
//! the paper's 1 m grid a unit step costs the paper's count / 8.
//!
//! Moves: the 8 neighbours, a diagonal only when both orthogonal cells beside it are free (no
//! corner cutting, as the MovingAI benchmarks). The improved search adds the outer ring of the
//! 5 x 5 block (16 moves of length 2, sqrt 5, 2 sqrt 2); each is taken only when every cell the
//! straight segment between the two centres touches (corners included) is free. That rule
//! implies the paper's unlocking rule ("1" unlocks "1^1", "2" unlocks "2^1..2^3") and keeps the
//! improved path never longer than the traditional one when c = 0. With an inflation radius,
//! a long step also keeps it (up to half a cell diagonal) from obstacle squares: see
//! [`Search::new`].

use crate::config::Algorithm;
use crate::costmap::Costmap;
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

/// The cells (other than the endpoints) whose squares lie within `clearance` cells of the
/// segment between the centres of (0, 0) and (dc, dr): with 0, the cells it touches, corners
/// included. Cells are unit squares centred on integer points.
fn cells_within(dc: i32, dr: i32, clearance: f64) -> Vec<(i32, i32)> {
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

/// How many cells [`dominated`] tests per move of a set of `moves` moves.
const fn vias(moves: usize) -> usize {
    if moves == 8 {
        VIAS_TRADITIONAL
    } else {
        VIAS_IMPROVED
    }
}

/// How far (in cells, per axis) a move of `algorithm` reaches.
fn reach(algorithm: Algorithm) -> i32 {
    match algorithm {
        Algorithm::Traditional => 1,
        Algorithm::Improved => 2,
    }
}

/// The moves of `algorithm`; the long ones (the improved search's outer ring) keep
/// `long_clearance` cells from every blocked cell's square, see [`Search::new`].
fn moves(algorithm: Algorithm, long_clearance: f64) -> Vec<Move> {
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
struct IndexedMove {
    offset: isize,
    /// The offset as (column, row), so a neighbour's coordinates need no division.
    dc: f64,
    dr: f64,
    length_m: f64,
    /// Cells (offsets from the source) one orthogonal step from the target, other than the
    /// source: see [`dominated`]. Two for every 8-connected move, two to four for the
    /// improved search's; padded with repeats of the first to [`VIAS_IMPROVED`].
    via: [isize; VIAS_IMPROVED],
}

/// How many cells [`dominated`] tests per move of the traditional and the improved move set.
/// A fixed count per set keeps that test free of a loop (5 % of the improved search).
const VIAS_TRADITIONAL: usize = 2;
const VIAS_IMPROVED: usize = 4;

/// The open list: a ring of f-buckets; only the current bucket is kept in order.
///
/// With a consistent heuristic A* pops f in non-decreasing order, and every open entry's f
/// lies within `span` (the most one step can raise f: (a + c) * longest move + b * longest
/// move) of the smallest one. So entries are dropped into buckets of width `span / BUCKETS`
/// in O(1). The bucket being expanded is sorted once when it is reached, and entries pushed
/// into it meanwhile go to a small heap; a pop takes the larger of the two ends. Sorting a
/// bucket once costs less than popping it through a heap (8-11 % of the search, measured side
/// by side).
///
/// An entry is one `u64`: f's position inside its bucket in 32-bit fixed point (high half,
/// inverted so the max-heap pops the smallest f), then the cell index. Inside a bucket that
/// resolves f to `span / BUCKETS / 2^32` (2e-11 m for the traditional search on a 1 m grid),
/// so the order is A*'s up to that: a found path may be longer than the shortest by that per
/// step, far below the 1e-4 the MovingAI lengths are checked to. Against the 128-bit entry
/// it replaced (f's own bits, then the cost for ties), traditional A* ran 3 % faster with the
/// same expansions to 0.1 %.
#[derive(Debug, Clone)]
struct OpenList {
    /// f -> bucket number in the high 32 bits and position within it in the low 32.
    scale: f64,
    current: u64,
    ring: Vec<Vec<u64>>,
    heap: BinaryHeap<u64>,
    /// The current bucket as it was when reached, sorted: pops take its end.
    sorted: Vec<u64>,
}

/// Buckets across one span of f. With 256, a search through corridors (den602d) crossed about
/// one bucket per expansion, half of them empty; 32 was 13 % (den602d) and 9 % (Berlin)
/// faster, measured side by side; 16 and 64 were as fast or slower.
const BUCKETS: usize = 32;
/// Ring size: a power of two above `BUCKETS + 1`, so a slot is a mask, not a division.
const RING: usize = 64;

impl OpenList {
    fn new() -> Self {
        OpenList {
            scale: 1.0,
            current: 0,
            ring: vec![Vec::new(); RING],
            heap: BinaryHeap::new(),
            sorted: Vec::new(),
        }
    }

    /// Empties the list for a search whose f can rise by at most `span` per step, starting at
    /// `f0`.
    fn reset(&mut self, span: f64, f0: f64) {
        for b in &mut self.ring {
            b.clear();
        }
        self.heap.clear();
        self.sorted.clear();
        // widen a little: rounding can make a step raise f by an ulp more than the bound
        let width = (span * (1.0 + 1e-9)).max(f64::MIN_POSITIVE) / BUCKETS as f64;
        self.scale = (1u64 << 32) as f64 / width;
        self.current = self.position(f0) >> 32;
    }

    /// f in fixed point: the bucket number in the high 32 bits, the position within it in the
    /// low 32.
    #[inline(always)]
    fn position(&self, f: f64) -> u64 {
        truncate(f * self.scale) as u64
    }

    /// Adds cell `index` with priority `f`.
    #[inline]
    fn push(&mut self, f: f64, index: usize) {
        // Rounding may put f an ulp below the bucket being expanded: it then sorts first.
        let q = self.position(f).max(self.current << 32);
        let b = q >> 32;
        let key = ((!(q as u32) as u64) << 32) | index as u64;
        if b <= self.current {
            self.heap.push(key);
        } else {
            debug_assert!(b - self.current < RING as u64, "f {f} beyond the span");
            let slot = b as usize & (RING - 1);
            self.ring[slot].push(key);
        }
    }

    /// Takes the cell index with the smallest f. Inlined into the search loop, with the rare
    /// move to the next bucket (and its sort) kept out of it: as fast as or faster than
    /// leaving both to the compiler, measured side by side.
    #[inline(always)]
    fn pop(&mut self) -> Option<usize> {
        loop {
            let key = match self.heap.peek() {
                // the common case: nothing was pushed into the bucket being expanded
                None => self.sorted.pop(),
                Some(top) => {
                    if self.sorted.last().is_some_and(|last| last > top) {
                        self.sorted.pop()
                    } else {
                        self.heap.pop()
                    }
                }
            };
            if let Some(key) = key {
                return Some(key as u32 as usize);
            }
            if !self.next_bucket() {
                return None;
            }
        }
    }

    /// Moves on to the next bucket of f that holds entries: sorted once, it is popped from
    /// its end. False when the list is empty: every entry lies within `BUCKETS + 1` buckets
    /// of the current one, so a whole ring of empty buckets means there is none (no count of
    /// entries to keep up on every push and pop).
    #[inline(never)]
    fn next_bucket(&mut self) -> bool {
        for _ in 0..RING {
            self.current += 1;
            let slot = self.current as usize & (RING - 1);
            if self.ring[slot].is_empty() {
                continue;
            }
            let mut bucket = std::mem::take(&mut self.ring[slot]);
            sort_bucket(&mut bucket);
            // the emptied vector keeps its capacity for the slot's next round
            self.ring[slot] = std::mem::replace(&mut self.sorted, bucket);
            return true;
        }
        false
    }
}

/// `x as i64` without Rust's saturation (a NaN to 0, out of range to the nearest bound), which
/// costs four instructions beside the conversion on x86-64. With the 17-32 network of
/// [`sort_bucket`], traditional A* ran 2.6 % faster on den602d, measured side by side (each
/// alone about 1 %, within the measurement's noise). The two agree while `x` fits an i64: for
/// a key, f below 2^26 spans (67 million steps), which its 31-bit bucket number needs anyway.
#[inline(always)]
fn truncate(x: f64) -> i64 {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_mm_cvttsd_si64, _mm_set_sd};
        // SAFETY: SSE2 is part of the x86-64 baseline.
        unsafe { _mm_cvttsd_si64(_mm_set_sd(x)) }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        x as i64
    }
}

/// Sorts a bucket of open-list entries. Small buckets (a corridor search such as den602d's
/// averages 8 entries) go through a sorting network: a fixed sequence of compare-exchanges
/// with no data-dependent branch, where `sort_unstable`'s insertion sort for short slices
/// branches on every comparison. Traditional A* on den602d ran 4-7 % faster, measured side by
/// side. A third of den602d's entries are in buckets of 17-32, which get a network too: with
/// [`truncate`], 2.6 % faster.
fn sort_bucket(bucket: &mut Vec<u64>) {
    match bucket.len() {
        0..=1 => {}
        2..=4 => padded_sort(bucket, sort_4),
        5..=8 => padded_sort(bucket, sort_8),
        9..=16 => padded_sort(bucket, sort_16),
        17..=32 => padded_sort(bucket, sort_32),
        _ => bucket.sort_unstable(),
    }
}

/// Sorts `v` (at most `N` entries) with the network `sort` for `N` inputs: it is padded
/// with `u64::MAX` (no entry: a cell index is below `u32::MAX`), which sorts last and is cut
/// off again.
#[inline(always)]
fn padded_sort<const N: usize>(v: &mut Vec<u64>, sort: fn(&mut [u64; N])) {
    let n = v.len();
    debug_assert!(n <= N);
    v.resize(N, u64::MAX);
    sort((&mut v[..N]).try_into().expect("padded to N"));
    v.truncate(n);
}

/// A sorting network as straight-line code: each pair (i, j), i < j, is a compare-exchange
/// leaving x\[i\] <= x\[j\] (two conditional moves, no branch). Written out, not a loop over
/// a table of pairs: the compiler did not unroll that, and it gained half as much.
macro_rules! sorting_network {
    ($name:ident, $n:literal, [$(($i:literal, $j:literal)),* $(,)?]) => {
        #[inline(always)]
        fn $name(x: &mut [u64; $n]) {
            $(
                let (a, b) = (x[$i], x[$j]);
                x[$i] = a.min(b);
                x[$j] = a.max(b);
            )*
        }
    };
}

// Batcher's odd-even merge sort networks, a line per stage (checked on every 0/1 input in
// the tests).
#[rustfmt::skip]
sorting_network!(sort_4, 4, [
    (0, 1), (2, 3),
    (0, 2), (1, 3),
    (1, 2),
]);
#[rustfmt::skip]
sorting_network!(sort_8, 8, [
    (0, 1), (2, 3), (4, 5), (6, 7),
    (0, 2), (1, 3), (4, 6), (5, 7),
    (1, 2), (5, 6),
    (0, 4), (1, 5), (2, 6), (3, 7),
    (2, 4), (3, 5),
    (1, 2), (3, 4), (5, 6),
]);
#[rustfmt::skip]
sorting_network!(sort_16, 16, [
    (0, 1), (2, 3), (4, 5), (6, 7), (8, 9), (10, 11), (12, 13), (14, 15),
    (0, 2), (1, 3), (4, 6), (5, 7), (8, 10), (9, 11), (12, 14), (13, 15),
    (1, 2), (5, 6), (9, 10), (13, 14),
    (0, 4), (1, 5), (2, 6), (3, 7), (8, 12), (9, 13), (10, 14), (11, 15),
    (2, 4), (3, 5), (10, 12), (11, 13),
    (1, 2), (3, 4), (5, 6), (9, 10), (11, 12), (13, 14),
    (0, 8), (1, 9), (2, 10), (3, 11), (4, 12), (5, 13), (6, 14), (7, 15),
    (4, 8), (5, 9), (6, 10), (7, 11),
    (2, 4), (3, 5), (6, 8), (7, 9), (10, 12), (11, 13),
    (1, 2), (3, 4), (5, 6), (7, 8), (9, 10), (11, 12), (13, 14),
]);

/// Sorts 32 entries: each half by [`sort_16`], then Batcher's odd-even merge of the halves.
#[inline(always)]
fn sort_32(x: &mut [u64; 32]) {
    let (low, high) = x.split_at_mut(16);
    sort_16(low.try_into().expect("16 entries"));
    sort_16(high.try_into().expect("16 entries"));
    merge_16_16(x);
}

// Batcher's odd-even merge of two sorted runs of 16 (checked on every pair of sorted runs of
// 0s and 1s in the tests: a network merges every pair of sorted runs if it merges those).
#[rustfmt::skip]
sorting_network!(merge_16_16, 32, [
    (0, 16), (8, 24), (8, 16), (4, 20), (12, 28), (12, 20), (4, 8), (12, 16),
    (20, 24), (2, 18), (10, 26), (10, 18), (6, 22), (14, 30), (14, 22), (6, 10),
    (14, 18), (22, 26), (2, 4), (6, 8), (10, 12), (14, 16), (18, 20), (22, 24),
    (26, 28), (1, 17), (9, 25), (9, 17), (5, 21), (13, 29), (13, 21), (5, 9),
    (13, 17), (21, 25), (3, 19), (11, 27), (11, 19), (7, 23), (15, 31), (15, 23),
    (7, 11), (15, 19), (23, 27), (3, 5), (7, 9), (11, 13), (15, 17), (19, 21),
    (23, 25), (27, 29), (1, 2), (3, 4), (5, 6), (7, 8), (9, 10), (11, 12),
    (13, 14), (15, 16), (17, 18), (19, 20), (21, 22), (23, 24), (25, 26), (27, 28),
    (29, 30),
]);

/// Per-cell search state word: `BLOCKED`, or the search's stamp in the high bits and the move
/// that reached the cell in the low 5 bits.
const BLOCKED: u32 = u32::MAX;
const MOVE_BITS: u32 = 5;
const MOVE_MASK: u32 = (1 << MOVE_BITS) - 1;

/// True when the target of move `m` from cell `i`, reached at `new_cost`, is already reached
/// more cheaply through a cell seen by this search that is one orthogonal step (costing
/// `unit_step`) from the target.
///
/// Such an entry could only go stale: with a consistent heuristic that cell pops first and
/// relaxes the target below `new_cost`, before this entry could pop. Not pushing it leaves the
/// search's result and its expansions unchanged and saves a push and a stale pop. It is the
/// common case on open ground: a diagonal neighbour that an open orthogonal neighbour reaches
/// for less.
#[inline]
fn dominated<const VIAS: usize>(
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
        let sc = at(state, c).word;
        // seen or closed by this search (blocked cells are never either)
        sc != BLOCKED && sc & !MOVE_MASK >= seen && at(cost, c) + unit_step < new_cost
    })
}

/// `a[i]` without the bounds check, for the search loop only.
///
/// Every index the loop reads or writes is a traversable cell, or one within two rows and two
/// columns of one: it pops only the start (checked traversable by [`Search::run`]) and targets
/// of moves the static map leaves open ([`Cell::free_moves`]), and the costmap's blocked
/// border is two cells wide ([`crate::costmap::PAD`]). So every index is inside the padded
/// arrays. Checked in debug builds; unchecked, the search ran 4 % (traditional) and 10 %
/// (improved) faster, measured side by side.
#[inline(always)]
fn at<T: Copy>(a: &[T], i: usize) -> T {
    debug_assert!(i < a.len());
    // SAFETY: i < a.len(), see above.
    unsafe { *a.get_unchecked(i) }
}

/// Asks the CPU to bring the cache line of `a[i]` into L1; a hint, so any index will do.
#[inline(always)]
fn prefetch<T>(a: &[T], i: usize) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        // SAFETY: a prefetch never faults, whatever the address (SSE is x86-64 baseline).
        unsafe { _mm_prefetch::<_MM_HINT_T0>(a.as_ptr().wrapping_add(i) as *const i8) }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (a, i);
}

/// `a[i] = v` without the bounds check, under the invariant of [`at`].
#[inline(always)]
fn set<T>(a: &mut [T], i: usize, v: T) {
    debug_assert!(i < a.len());
    // SAFETY: i < a.len(), see [`at`].
    unsafe { *a.get_unchecked_mut(i) = v }
}

/// A cell's search state and, beside it, the moves the static map leaves open from it: a
/// cell is tested as a neighbour before it is expanded, so its open moves are then in cache
/// (in their own array they were not: 3 % of traditional A* on den602d, 5 % of improved,
/// measured side by side). The cost went in too, as a 16-byte cell: no faster.
#[derive(Debug, Clone, Copy)]
#[repr(C, align(8))]
struct Cell {
    /// `BLOCKED`, or the search's stamp and the move that reached the cell.
    word: u32,
    /// Bit k set when move k is open from the cell on the static map: its target and every
    /// cell its segment must find free are traversable. Blocked cells have none.
    free_moves: u32,
}

/// Sets a cell's state word without the bounds check, under the invariant of [`at`].
#[inline(always)]
fn set_word(a: &mut [Cell], i: usize, word: u32) {
    debug_assert!(i < a.len());
    // SAFETY: i < a.len(), see [`at`].
    unsafe { a.get_unchecked_mut(i).word = word }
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
///
/// The state of each cell is one 8-byte [`Cell`] (blocked, or when this search saw or closed
/// it and by which move; and the moves open from it), so the hot test of a neighbour touches
/// an array that stays in cache; the cost array is touched only for cells that are relaxed.
#[derive(Debug, Clone)]
pub struct Search {
    moves: Vec<IndexedMove>,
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

impl Search {
    /// An engine for `algorithm` on `costmap` (its blocked cells are copied in), for a robot
    /// kept `inflation_m` from obstacles.
    ///
    /// A step between two cells whose centres are free of the inflation keeps that clearance
    /// only to within half a cell diagonal, and a long step (2, 1) passes a corner that no
    /// 8-connected step comes near: on a coarse grid it may skim an obstacle closer than the
    /// robot's radius. So a long step also needs the cells within min(inflation, half a cell
    /// diagonal) of its segment free (with no inflation: the cells it touches, PAPER-NOTES).
    pub fn new(algorithm: Algorithm, costmap: &Costmap, inflation_m: f64) -> Self {
        let stride = costmap.stride as isize;
        let res = costmap.info.resolution;
        let long_clearance = (inflation_m / res).clamp(0.0, std::f64::consts::FRAC_1_SQRT_2);
        let moves = moves(algorithm, long_clearance);
        // a move's index fits the state word's move bits and the free-move mask
        assert!(moves.len() <= (MOVE_MASK as usize).min(32));
        let index_offset = |(c, r): (i32, i32)| r as isize * stride + c as isize;
        let indexed: Vec<IndexedMove> = moves
            .iter()
            .map(|m| {
                let mut via = [0isize; VIAS_IMPROVED];
                let mut via_len = 0;
                for (ec, er) in [(1, 0), (-1, 0), (0, 1), (0, -1)] {
                    let (vc, vr) = (m.dc - ec, m.dr - er);
                    if (vc, vr) != (0, 0) && vc.abs().max(vr.abs()) <= reach(algorithm) {
                        via[via_len] = index_offset((vc, vr));
                        via_len += 1;
                    }
                }
                assert!(via_len >= 1 && via_len <= vias(moves.len()));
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
            })
            .collect();
        // Which moves the static map leaves open, once, so the search tests one bit per move
        // instead of the target and the cells its segment touches. The 2-cell blocked border
        // keeps every offset of a traversable cell inside the array.
        let blocked = &costmap.blocked;
        let free_moves: Vec<u32> = (0..blocked.len())
            .map(|i| {
                if blocked[i] {
                    return 0;
                }
                let open = |t: isize| !blocked[(i as isize + t) as usize];
                moves.iter().enumerate().fold(0u32, |mask, (k, m)| {
                    let target = index_offset((m.dc, m.dr));
                    let clear = open(target) && m.through.iter().all(|&c| open(index_offset(c)));
                    mask | (clear as u32) << k
                })
            })
            .collect();
        let state = blocked
            .iter()
            .zip(free_moves)
            .map(|(&b, free_moves)| Cell {
                word: if b { BLOCKED } else { 0 },
                free_moves,
            })
            .collect();
        Search {
            moves: indexed,
            stride: costmap.stride,
            generation: 0,
            state,
            cost: vec![0.0; costmap.blocked.len()],
            open: OpenList::new(),
            prune_dominated: true,
            expansions: 0,
        }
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
    /// this engine was made for).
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
        // the search loop's unchecked indexing relies on it (see `at`)
        for cell in [start, goal] {
            assert!(
                self.state.get(cell).is_some_and(|s| s.word != BLOCKED),
                "start and goal must be traversable cells of the costmap"
            );
        }
        self.next_generation();
        self.expansions = 0;
        let found = match (weights.safety == 0.0, self.moves.len()) {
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

    /// The search loop; `SAFETY` compiles the safety term in or out.
    fn expand<const SAFETY: bool, const MOVES: usize, const VIAS: usize>(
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
        let state = &mut self.state[..];
        let cost = &mut self.cost[..];
        state[start].word = seen;
        cost[start] = 0.0;
        // dominated entries are skipped only where the heuristic is consistent (b <= a), which
        // is what makes them stale
        let prune = self.prune_dominated && weights.heuristic <= weights.length;
        let longest = self.moves.iter().map(|m| m.length_m).fold(0.0, f64::max);
        let span = (weights.length + weights.safety + weights.heuristic) * longest;
        self.open.reset(span, h(start));
        self.open.push(h(start), start);
        // counted here, not in the field: the compiler cannot keep a field in a register
        // across the open list's stores
        let mut expansions = 0;
        while let Some(i) = self.open.pop() {
            if at(state, i).word & !MOVE_MASK == closed {
                // A stale duplicate: with a consistent heuristic the better entry of the same
                // node always pops first and closes it.
                continue;
            }
            set_word(state, i, closed | (at(state, i).word & MOVE_MASK));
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
            // are in cache by then: traditional A* 2-4 % faster on den602d and 6 % on Berlin,
            // improved 1 %, measured side by side.
            if let Some(&next) = self.open.sorted.last() {
                let next = next as u32 as usize;
                for dr in [-1, 0, 1, -2, 2].into_iter().take(2 * reach + 1) {
                    let row = (next as isize + dr * stride as isize) as usize;
                    prefetch(state, row);
                    prefetch(cost, row);
                }
            }
            let here = at(cost, i);
            // one division per expansion; the neighbours' coordinates are offsets from these
            let (ci, ri) = ((i % stride) as f64, (i / stride) as f64);
            let open_moves = at(state, i).free_moves;
            // The body is written out once per move (a loop over the moves was not unrolled),
            // so each move's tests get their own branches, which the predictor learns per
            // direction: traditional A* ran 4 % faster on den602d and 4 % on Berlin, improved
            // 5 %, measured side by side.
            macro_rules! relax {
                ($($k:literal)*) => {$(
                    'neighbour: {
                        const K: usize = $k;
                        if open_moves & (1 << K) == 0 {
                            break 'neighbour;
                        }
                        let m = &moves[K];
                        let j = (i as isize + m.offset) as usize;
                        let sj = at(state, j).word;
                        if sj & !MOVE_MASK == closed {
                            break 'neighbour;
                        }
                        // eq. 3 without the heuristic: a * g + c * s, accumulated along the
                        // path; the weight per metre into cell j
                        let weight = if SAFETY {
                            weights.length + weights.safety * at(safety, j) as f64
                        } else {
                            weights.length
                        };
                        let new_cost = here + weight * m.length_m;
                        if (sj & !MOVE_MASK != seen || new_cost < at(cost, j))
                            && !(prune
                                && dominated::<VIAS>(
                                    m, i, new_cost, weight * res, state, cost, seen,
                                ))
                        {
                            set_word(state, j, seen | K as u32);
                            set(cost, j, new_cost);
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
                inflation_radius_m: inflation,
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

    #[test]
    fn the_open_list_pops_in_order_of_f_as_a_star_pushes() {
        // A* pushes f at least the last popped and within one span of it; entries landing in
        // the bucket being expanded and ties to a hair must still come out in order.
        let span = 2.0 * std::f64::consts::SQRT_2;
        let mut open = OpenList::new();
        open.reset(span, 10.0);
        // f is resolved to this within a bucket: A*'s order up to it
        let resolution = span / BUCKETS as f64 / (1u64 << 32) as f64;
        let mut f_of = vec![10.0];
        open.push(10.0, 0);
        let mut seed = 7u64;
        let mut last = 0.0;
        let mut popped = 0;
        while let Some(i) = open.pop() {
            let f = f_of[i];
            assert!(f >= last - resolution, "popped f {f} after {last}");
            last = f;
            popped += 1;
            for _ in 0..(if f_of.len() < 20_000 { 3 } else { 0 }) {
                seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1);
                let u = (seed >> 11) as f64 / (1u64 << 53) as f64;
                // a third land within 1e-9 of f, in the current bucket
                let g = if seed.is_multiple_of(3) {
                    f + u * 1e-9
                } else {
                    f + u * span
                };
                f_of.push(g);
                open.push(g, f_of.len() - 1);
            }
        }
        assert_eq!(popped, f_of.len());
    }

    #[test]
    fn the_sorting_networks_sort_every_input() {
        // 0-1 principle: a network that sorts every input of 0s and 1s sorts every input
        fn all_binary<const N: usize>(sort: fn(&mut [u64; N])) {
            for bits in 0u32..1 << N {
                let mut x: [u64; N] = std::array::from_fn(|k| u64::from(bits >> k & 1));
                sort(&mut x);
                assert!(x.is_sorted(), "{N} inputs, {bits:b}: {x:?}");
            }
        }
        all_binary(sort_4);
        all_binary(sort_8);
        all_binary(sort_16);
        // sort_32 is two sort_16 and a merge: that merges every pair of sorted 0/1 runs
        for low_ones in 0..=16 {
            for high_ones in 0..=16 {
                let mut x: [u64; 32] = std::array::from_fn(|k| {
                    let (ones, at) = if k < 16 {
                        (low_ones, k)
                    } else {
                        (high_ones, k - 16)
                    };
                    u64::from(at >= 16 - ones)
                });
                merge_16_16(&mut x);
                assert!(x.is_sorted(), "{low_ones} and {high_ones} ones: {x:?}");
            }
        }
        // and a bucket of any size comes out as `sort_unstable` leaves it, duplicates included
        let mut seed = 99u64;
        for n in 0..40 {
            for _ in 0..50 {
                let bucket: Vec<u64> = (0..n)
                    .map(|_| {
                        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1);
                        seed >> 60 << 40 | seed >> 58
                    })
                    .collect();
                let (mut ours, mut std) = (bucket.clone(), bucket);
                sort_bucket(&mut ours);
                std.sort_unstable();
                assert_eq!(ours, std);
            }
        }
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
