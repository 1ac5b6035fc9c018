//! [`FlatFactor`]: a Cholesky factor L laid out for solves whose right sides are point lists
//! (every coordinate of a mesh's points at once), split in two halves that solve in parallel.
//!
//! A column of L has entries only in rows that are its ancestors in the elimination tree
//! (parent(j) = the first row below the diagonal of column j), so two subtrees that share no
//! node never read each other's unknowns. [`FlatLayout::from_columns`] walks the tree down
//! from its roots, moving the heaviest subtree's root into a *top* set until the remaining
//! subtrees split into two bins of near-equal work (entries of L), and renumbers the unknowns
//! bin 0, bin 1, top — each group in its old order, which keeps every node after its
//! descendants, so the renumbered L is the factor of the same matrix in the new order. The
//! layout needs only L's structure, so it is built while the numbers are computed, and
//! [`FlatLayout::fill`] then puts them in.
//!
//! So the bins share nothing but the top, and need no locks:
//! * forward, L y = b, by columns (each solved unknown is subtracted from the rows below it):
//!   the bins in parallel, each keeping its subtractions from the top's rows in a buffer of
//!   its own, then the top's right side less bin 0's buffer less bin 1's, then the top;
//! * backward, Lᵀ x = y, by columns (each unknown gathers the ones above it): the top, then
//!   the bins in parallel (a bin's columns read their own unknowns and the top's).
//!
//! Every unknown is computed by the same operations in the same order whichever thread runs
//! its bin, so a solve has the same bits whatever the thread count.

use std::ops::Range;

use crate::math::point::Point;

/// Entries of L below which a factor is not split: two threads cost more than they save.
pub const SPLIT_ENTRIES: usize = 1 << 16;

/// The most subtree roots moved into the top set while looking for a balanced split.
const MAX_TOP_STEPS: usize = 1 << 13;

/// Some entries of one column of L: their rows and values.
type Entries<'a> = (&'a [u32], &'a [f32]);

/// A Cholesky factor L with its fill-reducing permutation in compressed columns, split for a
/// two-way parallel solve (see the module's overview). Deterministic.
#[derive(Clone, Debug)]
pub struct FlatFactor {
    /// Column k's strictly lower entries (rows > k) are `rows[col_ptr[k]..col_ptr[k + 1]]`:
    /// first those in k's own group (bin or top), up to `col_mid[k]`, then a bin column's
    /// rows in the top. Each row is numbered within the group it lies in, so every index
    /// reads the slice of its own group directly.
    col_ptr: Vec<usize>,
    col_mid: Vec<usize>,
    rows: Vec<u32>,
    values: Vec<f32>,
    /// 1/L_jj per unknown.
    inv_diagonal: Vec<f64>,
    /// Position k of the solve holds unknown fwd[k].
    fwd: Vec<usize>,
    /// The two bins' positions, then the top's: `bins[0]`, `bins[1]`, `top` tile 0..n.
    bins: [Range<usize>; 2],
    top: Range<usize>,
}

/// A [`FlatFactor`]'s structure without its values: the split, the renumbering and every
/// entry's rows, each entry carrying a `u32` tag that [`fill`](Self::fill) turns into its value
/// (the index of the value in the factorisation's own storage). Built from L's structure
/// alone, so it can be computed while the numeric factorisation runs.
#[derive(Clone, Debug)]
pub struct FlatLayout {
    col_ptr: Vec<usize>,
    col_mid: Vec<usize>,
    rows: Vec<u32>,
    /// Each entry's tag, in the new order.
    tags: Vec<u32>,
    /// Position k holds the input's column `order[k]`.
    order: Vec<usize>,
    fwd: Vec<usize>,
    bins: [Range<usize>; 2],
    top: Range<usize>,
}

impl FlatLayout {
    /// The layout of L in compressed columns: column j's strictly lower entries are
    /// `rows[col_ptr[j]..col_ptr[j + 1]]` (each row > j) with `tags`, and position j holds
    /// unknown `fwd[j]`.
    ///
    /// # Panics
    /// If the lengths disagree or a row is not below its column (a caller's bug: the input is
    /// a factor's own structure).
    pub fn from_columns(col_ptr: &[usize], rows: &[u32], tags: &[u32], fwd: &[usize]) -> Self {
        let n = fwd.len();
        assert!(col_ptr.len() == n + 1 && rows.len() == tags.len());
        let parent: Vec<Option<usize>> = (0..n)
            .map(|j| {
                let below = &rows[col_ptr[j]..col_ptr[j + 1]];
                let first = below.iter().min().map(|&i| i as usize);
                assert!(first.is_none_or(|i| i > j), "row above the diagonal");
                first
            })
            .collect();
        let weight: Vec<usize> = (0..n).map(|j| col_ptr[j + 1] - col_ptr[j] + 1).collect();
        let group = if rows.len() < SPLIT_ENTRIES {
            vec![0u8; n]
        } else {
            split(&parent, &weight)
        };
        // New positions: bin 0, bin 1, top, each in its old order.
        let mut order: Vec<usize> = Vec::with_capacity(n);
        let mut ends = [0usize; 3];
        for (g, end) in ends.iter_mut().enumerate() {
            order.extend((0..n).filter(|&j| group[j] as usize == g));
            *end = order.len();
        }
        let mut new_of = vec![0u32; n];
        for (k, &j) in order.iter().enumerate() {
            new_of[j] = k as u32;
        }
        let start = [0, ends[0], ends[1]];
        // Columns in the new numbering, each in its old row order: its own group's rows, then
        // (for a bin column) the top's, each numbered within its group.
        let mut new_col_ptr = Vec::with_capacity(n + 1);
        let mut col_mid = Vec::with_capacity(n);
        let mut new_rows = Vec::with_capacity(rows.len());
        let mut new_tags = Vec::with_capacity(rows.len());
        let mut outside: Vec<(u32, u32)> = Vec::new();
        new_col_ptr.push(0);
        for &j in &order {
            let own = group[j];
            outside.clear();
            let range = col_ptr[j]..col_ptr[j + 1];
            for (&i, &tag) in rows[range.clone()].iter().zip(&tags[range]) {
                let g = group[i as usize];
                let local = new_of[i as usize] - start[g as usize] as u32;
                if g == own {
                    new_rows.push(local);
                    new_tags.push(tag);
                } else {
                    outside.push((local, tag));
                }
            }
            col_mid.push(new_rows.len());
            new_rows.extend(outside.iter().map(|&(i, _)| i));
            new_tags.extend(outside.iter().map(|&(_, t)| t));
            new_col_ptr.push(new_rows.len());
        }
        FlatLayout {
            col_ptr: new_col_ptr,
            col_mid,
            rows: new_rows,
            tags: new_tags,
            fwd: order.iter().map(|&j| fwd[j]).collect(),
            order,
            bins: [0..ends[0], ends[0]..ends[1]],
            top: ends[1]..ends[2],
        }
    }

    /// The factor with each entry's value `value(tag)` and input column j's 1/L_jj
    /// `inv_diagonal(j)`; the entries are filled in two halves side by side.
    pub fn fill(
        self,
        value: impl Fn(u32) -> f32 + Sync,
        inv_diagonal: impl Fn(usize) -> f64,
    ) -> FlatFactor {
        let mut values = vec![0.0f32; self.tags.len()];
        let half = self.tags.len() / 2;
        let (low, high) = values.split_at_mut(half);
        let (tags_low, tags_high) = self.tags.split_at(half);
        let fill = |out: &mut [f32], tags: &[u32]| {
            for (v, &t) in out.iter_mut().zip(tags) {
                *v = value(t);
            }
        };
        rayon::join(|| fill(low, tags_low), || fill(high, tags_high));
        FlatFactor {
            inv_diagonal: self.order.iter().map(|&j| inv_diagonal(j)).collect(),
            col_ptr: self.col_ptr,
            col_mid: self.col_mid,
            rows: self.rows,
            values,
            fwd: self.fwd,
            bins: self.bins,
            top: self.top,
        }
    }
}

impl FlatFactor {
    /// Builds the factor from L in compressed columns: column j's strictly lower entries are
    /// `rows[col_ptr[j]..col_ptr[j + 1]]` (each row > j) with `values`, its diagonal
    /// 1/`inv_diagonal[j]`, and position j holds unknown `fwd[j]`.
    ///
    /// # Panics
    /// If the lengths disagree or a row is not below its column (a caller's bug: the input is
    /// a factor's own structure).
    pub fn from_columns(
        col_ptr: &[usize],
        rows: &[u32],
        values: &[f32],
        inv_diagonal: &[f64],
        fwd: &[usize],
    ) -> FlatFactor {
        assert!(inv_diagonal.len() == fwd.len() && rows.len() == values.len());
        let tags: Vec<u32> = (0..rows.len() as u32).collect();
        FlatLayout::from_columns(col_ptr, rows, &tags, fwd)
            .fill(|t| values[t as usize], |j| inv_diagonal[j])
    }

    /// Column k's entries in its own group and in the top, as (rows, values) each.
    #[inline(always)]
    fn column(&self, k: usize) -> (Entries<'_>, Entries<'_>) {
        let (lo, mid, hi) = (self.col_ptr[k], self.col_mid[k], self.col_ptr[k + 1]);
        (
            (&self.rows[lo..mid], &self.values[lo..mid]),
            (&self.rows[mid..hi], &self.values[mid..hi]),
        )
    }

    /// The number of unknowns n.
    pub fn dim(&self) -> usize {
        self.fwd.len()
    }

    /// The number of stored entries of L (strictly lower ones).
    pub fn len(&self) -> usize {
        self.values.len()
    }

    /// True for a factor without off-diagonal entries.
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// The sizes of the two parallel bins and of the top set, in unknowns.
    pub fn split_sizes(&self) -> [usize; 3] {
        [self.bins[0].len(), self.bins[1].len(), self.top.len()]
    }

    /// Solves K x = v for every coordinate of the points `v` at once (overwritten by x).
    ///
    /// # Panics
    /// If `v` has not one point per unknown.
    pub fn solve_points<P: Point>(&self, v: &mut [P], scratch: &mut Vec<P>) {
        let n = self.fwd.len();
        assert_eq!(v.len(), n, "{} points for {n} unknowns", v.len());
        let [b0, b1] = &self.bins;
        let top = self.top.clone();
        // y (n positions), then bin 0's and bin 1's subtractions from the top's rows.
        scratch.clear();
        scratch.extend(self.fwd.iter().map(|&i| v[i]));
        scratch.resize(n + 2 * top.len(), P::ZERO);
        let (y, spill) = scratch.split_at_mut(n);
        let (spill0, spill1) = spill.split_at_mut(top.len());
        let (low, high) = y.split_at_mut(top.start);
        let (y0, y1) = low.split_at_mut(b1.start);
        rayon::join(
            || self.forward(y0, b0.start, spill0),
            || self.forward(y1, b1.start, spill1),
        );
        for ((yk, s0), s1) in high.iter_mut().zip(&*spill0).zip(&*spill1) {
            *yk = *yk - *s0 - *s1;
        }
        self.forward(high, top.start, &mut []);
        self.backward(high, top.start, &[]);
        let high: &[P] = high;
        rayon::join(
            || self.backward(y0, b0.start, high),
            || self.backward(y1, b1.start, high),
        );
        for (k, &i) in self.fwd.iter().enumerate() {
            v[i] = y[k];
        }
    }

    /// The forward solve of one group, whose positions `first..` `y` holds: each unknown is
    /// subtracted from the group's rows below it and summed into `spill` for the top's rows
    /// (a bin; the top has no rows outside itself).
    fn forward<P: Point>(&self, y: &mut [P], first: usize, spill: &mut [P]) {
        for k in 0..y.len() {
            let yk = y[k] * self.inv_diagonal[first + k];
            y[k] = yk;
            let ((rows, values), (top_rows, top_values)) = self.column(first + k);
            for (&i, &l) in rows.iter().zip(values) {
                y[i as usize] -= yk * f64::from(l);
            }
            for (&i, &l) in top_rows.iter().zip(top_values) {
                spill[i as usize] += yk * f64::from(l);
            }
        }
    }

    /// The backward solve of one group, whose positions `first..` `y` holds, last first: each
    /// unknown gathers the group's solved unknowns above it, then the top's (`high`, solved
    /// first; empty for the top itself).
    fn backward<P: Point>(&self, y: &mut [P], first: usize, high: &[P]) {
        for k in (0..y.len()).rev() {
            let ((rows, values), (top_rows, top_values)) = self.column(first + k);
            let mut s = y[k];
            for (&i, &l) in rows.iter().zip(values) {
                s -= y[i as usize] * f64::from(l);
            }
            for (&i, &l) in top_rows.iter().zip(top_values) {
                s -= high[i as usize] * f64::from(l);
            }
            y[k] = s * self.inv_diagonal[first + k];
        }
    }
}

/// A split being weighed: (estimated time, roots moved into the top, each candidate's bin).
type Split = (usize, usize, Vec<(usize, u8)>);

/// Groups the unknowns of the elimination forest `parent` (weights `weight`) into bin 0, bin 1
/// and the top set (2): the split of least estimated time top + max(bin 0, bin 1) found by
/// moving the heaviest candidate subtree's root into the top, from the roots down.
fn split(parent: &[Option<usize>], weight: &[usize]) -> Vec<u8> {
    let n = parent.len();
    let mut subtree = weight.to_vec();
    let mut candidates = Vec::new();
    // Children lists in compressed form: node p's are child[first[p]..first[p + 1]].
    let mut first = vec![0usize; n + 1];
    for (j, &up) in parent.iter().enumerate() {
        match up {
            Some(p) => {
                subtree[p] += subtree[j];
                first[p + 1] += 1;
            }
            None => candidates.push(j),
        }
    }
    for p in 0..n {
        first[p + 1] += first[p];
    }
    let mut child = vec![0usize; first[n]];
    let mut next = first.clone();
    for (j, &up) in parent.iter().enumerate() {
        if let Some(p) = up {
            child[next[p]] = j;
            next[p] += 1;
        }
    }
    let children = |p: usize| &child[first[p]..first[p + 1]];
    let total: usize = weight.iter().sum();
    let mut top: Vec<usize> = Vec::new();
    let mut top_weight = 0usize;
    // The best split yet: its estimated time, how many roots it moved, its candidates' bins.
    let mut best: Option<Split> = None;
    for _ in 0..=MAX_TOP_STEPS {
        // Heaviest first, ties by index: longest-processing-time onto the lighter bin.
        candidates.sort_unstable_by_key(|&c| (std::cmp::Reverse(subtree[c]), c));
        let mut load = [0usize; 2];
        let assigned: Vec<(usize, u8)> = candidates
            .iter()
            .map(|&c| {
                let b = usize::from(load[1] < load[0]);
                load[b] += subtree[c];
                (c, b as u8)
            })
            .collect();
        let time = top_weight + load[0].max(load[1]);
        if best.as_ref().is_none_or(|(t, _, _)| time < *t) {
            best = Some((time, top.len(), assigned));
        }
        let Some(&heaviest) = candidates.first() else {
            break;
        };
        // Any later split takes at least top + (total − top)/2, which only grows: stop once
        // that reaches the best time found.
        if (total + top_weight).div_ceil(2) >= best.as_ref().map_or(usize::MAX, |b| b.0) {
            break;
        }
        candidates.remove(0);
        top.push(heaviest);
        top_weight += weight[heaviest];
        candidates.extend(children(heaviest).iter().copied());
    }
    let mut group = vec![2u8; n];
    let Some((_, moved, assigned)) = best else {
        return vec![0; n];
    };
    // Every node below a candidate root takes its bin; the moved roots stay in the top.
    let mut stack: Vec<(usize, u8)> = assigned;
    while let Some((j, b)) = stack.pop() {
        group[j] = b;
        stack.extend(children(j).iter().map(|&c| (c, b)));
    }
    debug_assert!(top[..moved].iter().all(|&j| group[j] == 2));
    group
}

#[cfg(test)]
mod tests {
    use glam::DVec2;

    use super::*;
    use crate::math::sparse::{SparseCholesky, grid_laplacian};

    /// A w×h grid Laplacian + 0.01 I, factorised, and a right side of points.
    fn grid(w: usize, h: usize) -> (SparseCholesky, Vec<DVec2>) {
        let n = w * h;
        let factor = SparseCholesky::factor(n, &grid_laplacian(w, h, 0.01)).expect("SPD");
        let b = (0..n)
            .map(|i| DVec2::new((i as f64 * 0.37).sin(), (i as f64 * 0.11).cos() + 0.5))
            .collect();
        (factor, b)
    }

    /// The solve of each coordinate by faer in f64.
    fn reference(factor: &SparseCholesky, b: &[DVec2]) -> Vec<DVec2> {
        let mut x: Vec<f64> = b.iter().map(|p| p.x).collect();
        let mut y: Vec<f64> = b.iter().map(|p| p.y).collect();
        factor.solve2_in_place(&mut x, &mut y);
        x.into_iter()
            .zip(y)
            .map(|(x, y)| DVec2::new(x, y))
            .collect()
    }

    fn relative_error(a: &[DVec2], b: &[DVec2]) -> f64 {
        let scale = b.iter().fold(0.0f64, |m, p| m.max(p.abs().max_element()));
        a.iter()
            .zip(b)
            .fold(0.0f64, |m, (p, q)| m.max((*p - *q).abs().max_element()))
            / scale
    }

    #[test]
    fn a_large_factor_splits_and_solves_like_faer() {
        let (factor, b) = grid(300, 90);
        let flat = factor.flat();
        let [a, c, top] = flat.split_sizes();
        assert_eq!(a + c + top, flat.dim());
        // Two bins of comparable work under a small top (the grid's separators).
        assert!(a > 0 && c > 0, "{a} {c} {top}");
        assert!(top < flat.dim() / 10, "top {top} of {}", flat.dim());
        let (lo, hi) = (a.min(c) as f64, a.max(c) as f64);
        assert!(hi < 1.5 * lo, "bins {a} and {c}");
        // A bin's columns reach only their own bin and the top (the tree property the parallel
        // passes rely on): every row is numbered within the group it was filed under.
        for k in 0..flat.dim() {
            let ((own, _), (top_rows, _)) = flat.column(k);
            let size = if k < a {
                a
            } else if k < a + c {
                c
            } else {
                top
            };
            assert!(own.iter().all(|&i| (i as usize) < size), "column {k}");
            assert!(top_rows.iter().all(|&i| (i as usize) < top), "column {k}");
            assert!(k < a + c || top_rows.is_empty(), "top column {k}");
        }
        let mut x = b.clone();
        flat.solve_points(&mut x, &mut Vec::new());
        // L is stored in f32: agreement to f32's precision times the conditioning.
        let error = relative_error(&x, &reference(&factor, &b));
        assert!(error < 1e-4, "{error:e}");
    }

    /// The lower triangle of the triplets (duplicate-free) in compressed columns, sorted.
    fn lower_columns(
        n: usize,
        triplets: &[(usize, usize, f64)],
    ) -> (Vec<usize>, Vec<usize>, Vec<f64>) {
        let mut lower: Vec<(usize, usize, f64)> = triplets
            .iter()
            .copied()
            .filter(|&(i, j, _)| i >= j)
            .collect();
        lower.sort_by_key(|&(i, j, _)| (j, i));
        let mut col_ptr = vec![0usize; n + 1];
        for &(_, j, _) in &lower {
            col_ptr[j + 1] += 1;
        }
        for j in 0..n {
            col_ptr[j + 1] += col_ptr[j];
        }
        let rows = lower.iter().map(|&(i, _, _)| i).collect();
        let values = lower.iter().map(|&(_, _, v)| v).collect();
        (col_ptr, rows, values)
    }

    #[test]
    fn factorising_straight_into_the_flat_factor_gives_the_same_factor() {
        // The layout built beside the numeric factorisation, from the analysis alone, holds
        // the same entries as the flat copy of the finished factor: the solves agree bit for
        // bit, for a supernodal (large) and a simplicial (small) factor.
        for (w, h) in [(300, 90), (6, 5)] {
            let n = w * h;
            let (col_ptr, rows, values) = lower_columns(n, &grid_laplacian(w, h, 0.01));
            let analysis =
                SparseCholesky::analyse_lower(n, col_ptr.clone(), rows.clone()).expect("valid");
            let direct = analysis.factor_flat(values.clone()).expect("SPD");
            let copied = SparseCholesky::factor_lower(n, col_ptr, rows, values)
                .expect("SPD")
                .flat();
            assert_eq!(direct.len(), copied.len());
            assert_eq!(direct.split_sizes(), copied.split_sizes());
            let b: Vec<DVec2> = (0..n)
                .map(|i| DVec2::new((i as f64 * 0.37).sin(), (i as f64 * 0.11).cos()))
                .collect();
            let (mut x, mut y) = (b.clone(), b);
            direct.solve_points(&mut x, &mut Vec::new());
            copied.solve_points(&mut y, &mut Vec::new());
            let bits = |v: &[DVec2]| -> Vec<[u64; 2]> {
                v.iter().map(|p| [p.x.to_bits(), p.y.to_bits()]).collect()
            };
            assert!(bits(&x) == bits(&y), "{w}×{h}");
        }
        // A singular matrix (a grid Laplacian alone) is refused as by `factor`.
        let (w, h) = (5, 4);
        let (col_ptr, rows, values) = lower_columns(w * h, &grid_laplacian(w, h, 0.0));
        let analysis = SparseCholesky::analyse_lower(w * h, col_ptr, rows).expect("valid");
        assert!(matches!(
            analysis.factor_flat(values),
            Err(crate::math::sparse::SparseError::NotPositiveDefinite)
        ));
    }

    #[test]
    fn a_small_factor_is_one_bin_and_solves_like_faer() {
        let (factor, b) = grid(20, 15);
        let flat = factor.flat();
        assert_eq!(flat.split_sizes(), [300, 0, 0]);
        let mut x = b.clone();
        flat.solve_points(&mut x, &mut Vec::new());
        let error = relative_error(&x, &reference(&factor, &b));
        assert!(error < 1e-4, "{error:e}");
    }

    #[test]
    fn the_solve_has_the_same_bits_on_one_thread_and_on_four() {
        let (factor, b) = grid(300, 90);
        let flat = factor.flat();
        let solve = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("a pool");
            pool.install(|| {
                let mut x = b.clone();
                flat.solve_points(&mut x, &mut Vec::new());
                x
            })
        };
        let bits = |v: Vec<DVec2>| -> Vec<[u64; 2]> {
            v.iter().map(|p| [p.x.to_bits(), p.y.to_bits()]).collect()
        };
        assert!(bits(solve(1)) == bits(solve(4)));
    }

    #[test]
    fn a_forest_splits_its_trees_between_the_bins() {
        // Two chains of four and one of two: the chains go whole into the bins, no top.
        let parent = [
            Some(1),
            Some(2),
            Some(3),
            None,
            Some(5),
            Some(6),
            Some(7),
            None,
        ]
        .into_iter()
        .chain([Some(9), None])
        .collect::<Vec<_>>();
        let group = split(&parent, &[1; 10]);
        assert!(group.iter().all(|&g| g < 2), "{group:?}");
        assert!(group[..4].iter().all(|&g| g == group[0]));
        assert!(group[4..8].iter().all(|&g| g == group[4]));
        assert_ne!(group[0], group[4]);
        // One chain: nothing runs beside anything, so it stays whole in bin 0, no top.
        let chain: Vec<Option<usize>> = (0..6).map(|j| (j < 5).then_some(j + 1)).collect();
        assert_eq!(split(&chain, &[1; 6]), vec![0; 6]);
        // A root over two equal chains: the root alone goes to the top.
        let fork = [Some(1), Some(4), Some(3), Some(4), None];
        assert_eq!(split(&fork, &[1; 5]), vec![0, 0, 1, 1, 2]);
    }
}
