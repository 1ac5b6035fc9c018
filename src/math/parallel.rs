//! Deterministic parallel loops.
//!
//! Floating-point sums depend on their order. Every sum here is split into fixed chunks of
//! [`CHUNK`] items whose partial sums are added in chunk order, so the result has the same bits
//! whether one thread or many did the work, and whatever the machine's core count.

use std::ops::{Add, Range};

use rayon::prelude::*;

/// Items per chunk. Inputs no longer than this run on the calling thread.
pub const CHUNK: usize = 4096;

/// `Σ f(range)` over the fixed chunks of `0..len`, partials added in chunk order.
///
/// `T::default()` must be the additive zero (not so for glam's matrices, whose default is the
/// identity: sum those through [`sum_chunks_from`]).
pub fn sum_chunks<T, F>(len: usize, f: F) -> T
where
    T: Send + Default + Add<Output = T>,
    F: Fn(Range<usize>) -> T + Sync,
{
    sum_chunks_from(T::default(), len, f)
}

/// [`sum_chunks`] with an explicit zero.
pub fn sum_chunks_from<T, F>(zero: T, len: usize, f: F) -> T
where
    T: Send + Add<Output = T>,
    F: Fn(Range<usize>) -> T + Sync,
{
    let chunks = len.div_ceil(CHUNK);
    let range = |c: usize| c * CHUNK..((c + 1) * CHUNK).min(len);
    if chunks <= 1 {
        return (0..chunks).map(range).map(&f).fold(zero, |a, b| a + b);
    }
    let partials: Vec<T> = (0..chunks).into_par_iter().map(range).map(&f).collect();
    partials.into_iter().fold(zero, |a, b| a + b)
}

/// Calls `f(first_index, chunk)` on the fixed chunks of `out` (of [`CHUNK`] items each),
/// in parallel when there is more than one chunk.
pub fn for_chunks_mut<T, F>(out: &mut [T], f: F)
where
    T: Send,
    F: Fn(usize, &mut [T]) + Sync,
{
    if out.len() <= CHUNK {
        f(0, out);
        return;
    }
    out.par_chunks_mut(CHUNK)
        .enumerate()
        .for_each(|(c, chunk)| f(c * CHUNK, chunk));
}

/// Calls `f(first_index, chunk)` on the fixed chunks of `out` (in parallel when there is more
/// than one) and returns the results in chunk order.
pub fn chunks_mut_map<T, R, F>(out: &mut [T], f: F) -> Vec<R>
where
    T: Send,
    R: Send,
    F: Fn(usize, &mut [T]) -> R + Sync,
{
    if out.len() <= CHUNK {
        return vec![f(0, out)];
    }
    out.par_chunks_mut(CHUNK)
        .enumerate()
        .map(|(c, chunk)| f(c * CHUNK, chunk))
        .collect()
}

/// min(`cap`, min over i in 0..`len` of `f(i, c)` where it is `Some`), over the fixed chunks
/// in parallel. Within a chunk the items are visited in order and `c` is the smallest value
/// found so far in that chunk (`cap` at its start), so `f` may stop looking beyond it (a root
/// search with a shorter interval); the chunks are fixed, so the result has the same bits on
/// any thread count.
pub fn min_chunks<F>(len: usize, cap: f64, f: F) -> f64
where
    F: Fn(usize, f64) -> Option<f64> + Sync,
{
    let chunks = len.div_ceil(CHUNK);
    (0..chunks)
        .into_par_iter()
        .map(|c| {
            (c * CHUNK..((c + 1) * CHUNK).min(len)).fold(cap, |m, i| match f(i, m) {
                Some(v) if v < m => v,
                _ => m,
            })
        })
        .reduce(|| cap, f64::min)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chunked_sum_matches_sequential_chunk_order() {
        let len = 3 * CHUNK + 17;
        let value = |i: usize| 1.0 / (1.0 + i as f64);
        let got = sum_chunks(len, |r| r.map(value).sum::<f64>());
        let mut want = 0.0;
        for c in 0..len.div_ceil(CHUNK) {
            want += (c * CHUNK..((c + 1) * CHUNK).min(len))
                .map(value)
                .sum::<f64>();
        }
        assert_eq!(got.to_bits(), want.to_bits());
    }
}
