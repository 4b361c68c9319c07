//! Sorting networks for the open list's small buckets: Batcher's odd-even merge sort for 4,
//! 8, 16 and 32 entries, as straight-line code.

/// Sorts a bucket of open-list entries. Small buckets (a corridor search averages a few
/// entries) go through a sorting network: a fixed sequence of compare-exchanges with no
/// data-dependent branch, where `sort_unstable`'s insertion sort for short slices branches on
/// every comparison.
pub(super) fn sort_bucket(bucket: &mut Vec<u64>) {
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
/// a table of pairs, which the compiler does not unroll.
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

#[cfg(test)]
mod tests {
    use super::*;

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
}
