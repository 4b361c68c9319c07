//! The search's per-cell storage: one 8-byte [`Cell`] per padded cell (its state word and the
//! moves the static map leaves open from it), and access to the search arrays without bounds
//! checks inside the search loop.

/// A state word of a blocked cell.
pub(super) const BLOCKED: u32 = u32::MAX;
/// The low bits of a state word: the move that reached the cell.
pub(super) const MOVE_BITS: u32 = 5;
/// Mask of [`MOVE_BITS`].
pub(super) const MOVE_MASK: u32 = (1 << MOVE_BITS) - 1;

/// A cell's search state and, beside it, the moves the static map leaves open from it: a
/// cell is tested as a neighbour before it is expanded, so its open moves are then in cache.
#[derive(Debug, Clone, Copy)]
#[repr(C, align(8))]
pub(super) struct Cell {
    /// `BLOCKED`, or the search's stamp in the high bits and the move that reached the cell
    /// in the low [`MOVE_BITS`].
    pub(super) word: u32,
    /// Bit k set when move k is open from the cell on the static map: its target and every
    /// cell its segment must find free are traversable. Blocked cells have none.
    pub(super) free_moves: u32,
}

/// `a[i]` without the bounds check, for the search loop.
///
/// # Safety
/// `i < a.len()`. Checked in debug builds.
#[inline(always)]
pub(super) unsafe fn at<T: Copy>(a: &[T], i: usize) -> T {
    debug_assert!(i < a.len());
    // SAFETY: the caller promises i < a.len().
    unsafe { *a.get_unchecked(i) }
}

/// `a[i] = v` without the bounds check.
///
/// # Safety
/// `i < a.len()`. Checked in debug builds.
#[inline(always)]
pub(super) unsafe fn set<T>(a: &mut [T], i: usize, v: T) {
    debug_assert!(i < a.len());
    // SAFETY: the caller promises i < a.len().
    unsafe { *a.get_unchecked_mut(i) = v }
}

/// Sets a cell's state word without the bounds check.
///
/// # Safety
/// `i < a.len()`. Checked in debug builds.
#[inline(always)]
pub(super) unsafe fn set_word(a: &mut [Cell], i: usize, word: u32) {
    debug_assert!(i < a.len());
    // SAFETY: the caller promises i < a.len().
    unsafe { a.get_unchecked_mut(i).word = word }
}

/// Asks the CPU to bring the cache line of `a[i]` into L1; a hint, so any index will do.
#[inline(always)]
pub(super) fn prefetch<T>(a: &[T], i: usize) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        // SAFETY: a prefetch never faults, whatever the address (SSE is x86-64 baseline), and
        // `wrapping_add` computes the address without dereferencing it.
        unsafe { _mm_prefetch::<_MM_HINT_T0>(a.as_ptr().wrapping_add(i) as *const i8) }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (a, i);
}
