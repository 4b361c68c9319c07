//! The open list of the search: f-buckets over one span of f, each sorted once when reached.

use super::sort_network::sort_bucket;
use std::collections::BinaryHeap;

/// The open list: a ring of f-buckets; only the current bucket is kept in order.
///
/// With a consistent heuristic A* pops f in non-decreasing order, and every open entry's f
/// lies within `span` (the most one step can raise f: (a + c) * longest move + b * longest
/// move) of the smallest one. So entries are dropped into buckets of width `span / BUCKETS`
/// in O(1). The bucket being expanded is sorted once when it is reached, and entries pushed
/// into it meanwhile go to a small heap; a pop takes the larger of the two ends. Sorting a
/// bucket once costs less than popping it through a heap.
///
/// An entry is one `u64`: f's position inside its bucket in 32-bit fixed point (high half,
/// inverted so the max-heap pops the smallest f), then the cell index. Inside a bucket that
/// resolves f to `span / BUCKETS / 2^32` (2e-11 m for the traditional search on a 1 m grid),
/// so the order is A*'s up to that: a found path may be longer than the shortest by that per
/// step, far below the 1e-4 the MovingAI lengths are checked to.
#[derive(Debug, Clone)]
pub(super) struct OpenList {
    /// f -> bucket number in the high 32 bits and position within it in the low 32.
    scale: f64,
    current: u64,
    ring: Vec<Vec<u64>>,
    heap: BinaryHeap<u64>,
    /// The current bucket as it was when reached, sorted: pops take its end.
    sorted: Vec<u64>,
}

/// Buckets across one span of f: few enough that a search through corridors does not cross
/// an empty bucket per expansion (`docs/global-planner.md`).
pub(super) const BUCKETS: usize = 32;
/// Ring size: a power of two above `BUCKETS + 1`, so a slot is a mask, not a division.
const RING: usize = 64;

impl OpenList {
    pub(super) fn new() -> Self {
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
    pub(super) fn reset(&mut self, span: f64, f0: f64) {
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
    pub(super) fn push(&mut self, f: f64, index: usize) {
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
    /// move to the next bucket (and its sort) kept out of it.
    #[inline(always)]
    pub(super) fn pop(&mut self) -> Option<usize> {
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

    /// The cell most likely to pop next (the sorted bucket's end), if any: a hint only.
    #[inline(always)]
    pub(super) fn likely_next(&self) -> Option<usize> {
        self.sorted.last().map(|&key| key as u32 as usize)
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
/// costs four instructions beside the conversion on x86-64. The two agree while `x` fits an
/// i64: for a key, f below 2^26 spans (67 million steps), which its 31-bit bucket number needs
/// anyway.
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

#[cfg(test)]
mod tests {
    use super::*;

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
}
