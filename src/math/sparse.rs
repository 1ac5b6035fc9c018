//! Sparse Cholesky factorisation, computed once and solved many times.
//!
//! The affine-map interpolation (Alexa et al. 2000; Kaji et al. 2012) solves, for every frame, a
//! least-squares problem whose normal matrix K is the same n×n symmetric positive-definite
//! matrix (a weighted Laplacian of the triangle mesh with the pinned vertices removed) for the x
//! and y coordinates and for every frame. [`SparseCholesky`] factorises K = Pᵀ L Lᵀ P (L lower
//! triangular, P a fill-reducing AMD permutation) once; each frame is then two pairs of
//! triangular solves, one for x and one for y ([`SparseCholesky::solve2_in_place`]).
//!
//! Frames are computed in parallel with rayon, so everything here runs sequentially (faer's
//! `Par::Seq`, for the factorisation as well as the solves): a solve never spawns work, is safe to
//! call from many threads at once on a shared `&SparseCholesky`, and gives bit-identical results
//! for identical input. (The one exception, [`Analysis::factor_flat_beside`], runs the layout
//! of its [`FlatFactor`] and the caller's work beside faer's sequential numeric factorisation.) faer's high-level `Llt` type uses the global parallelism setting, which
//! is why this module drives faer's lower-level `sparse::linalg::cholesky` API directly.
//!
//! Singular matrices (for instance a mesh component in which no vertex is pinned: the Laplacian
//! then has the constant vector in its null space) are rejected by [`SparseCholesky::factor`]
//! with [`SparseError::NotPositiveDefinite`]: faer reports a pivot that comes out ≤ 0, and a pivot
//! that rounding leaves barely positive (as often happens) is caught by a threshold
//! relative to the diagonal that scales with n ([`SparseCholesky::factor`] documents it). Callers
//! must make K definite, e.g. by pinning at least one vertex in every connected component of the
//! mesh (removing its unknowns), rather than rely on this check to find a missing pin.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::{LltError, LltRegularization};
use faer::linalg::matmul::matmul_with_conj;
use faer::linalg::triangular_solve::{
    solve_lower_triangular_in_place_with_conj, solve_upper_triangular_in_place_with_conj,
};
use faer::reborrow::{Reborrow, ReborrowMut};
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, SymbolicCholesky, SymbolicCholeskyRaw, SymmetricOrdering,
    factorize_symbolic_cholesky, simplicial::SimplicialLltRef, supernodal::SupernodalLltRef,
};
use faer::sparse::{SparseColMat, SparseColMatRef, Triplet};
use faer::{Accum, Conj, MatMut, MatRef, Par, Side};

mod flat;

pub use flat::{FlatFactor, FlatLayout};

/// A pivot L_jj² below `PIVOT_NOISE_FACTOR · n · ε · K_jj` counts as zero ("numerically singular").
///
/// Factorising an exactly singular matrix leaves, in place of a zero pivot, a rounding residue
/// that grows with n: about 0.1 · n · ε · K_jj for the singular grid Laplacians and randomly
/// coupled Laplacians of the tests (e.g. 7e-12 · K_jj at n = 250,000), sometimes negative (then
/// faer reports it), often positive. The factor 100 leaves a margin of ~1000 above that residue.
/// Definite matrices are far above it: a pinned grid Laplacian's smallest ratio is ~0.05, and
/// for a grid Laplacian + s·I it is about n · s / 4, so s ≳ 1e-13 is accepted at any n.
const PIVOT_NOISE_FACTOR: f64 = 100.0;

/// Off-diagonal pairs K_ij, K_ji may differ by this fraction of the largest triplet magnitude.
const SYMMETRY_TOLERANCE: f64 = 1e-10;

/// A symmetric positive-definite sparse matrix factorised once by sparse Cholesky (LLᵀ with a
/// fill-reducing ordering), then solved many times.
#[derive(Debug)]
pub struct SparseCholesky {
    /// Fill-reducing permutation, elimination structure and simplicial/supernodal layout.
    symbolic: SymbolicCholesky<usize>,
    /// Numerical values of L, laid out as `symbolic` says.
    values: Vec<f64>,
    /// Dimension n.
    n: usize,
}

/// Why a matrix could not be factorised.
#[derive(Debug, thiserror::Error)]
pub enum SparseError {
    /// The matrix is not positive definite (e.g. singular: a mesh component with no fixed vertex).
    #[error(
        "matrix is not positive definite (singular or indefinite; is a mesh component missing a fixed vertex?)"
    )]
    NotPositiveDefinite,
    /// A triplet index is out of range, or other construction failure.
    #[error("invalid sparse matrix: {0}")]
    Invalid(String),
}

/// A lower-triangle pattern analysed for factorisation ([`SparseCholesky::analyse_lower`]):
/// factorise any values on it with [`Analysis::factor`] or [`Analysis::factor_flat`].
#[derive(Debug)]
pub struct Analysis {
    n: usize,
    pattern: faer::sparse::SymbolicSparseColMat<usize>,
    symbolic: SymbolicCholesky<usize>,
}

impl Analysis {
    /// The number of stored entries of the pattern: the length the values must have.
    pub fn len(&self) -> usize {
        self.pattern.row_idx().len()
    }

    /// True for an empty pattern.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The diagonal of the matrix with this pattern and `values`, after checking that there is
    /// one finite value per entry.
    fn check_values(&self, values: &[f64]) -> Result<Vec<f64>, SparseError> {
        if values.len() != self.len() {
            return Err(SparseError::Invalid(format!(
                "lower triangle: {} values for {} entries",
                values.len(),
                self.len()
            )));
        }
        let (col_ptr, row_idx) = (self.pattern.col_ptr(), self.pattern.row_idx());
        let mut diag = vec![0.0; self.n];
        for (j, d) in diag.iter_mut().enumerate() {
            let range = col_ptr[j]..col_ptr[j + 1];
            for (&i, &v) in row_idx[range.clone()].iter().zip(&values[range]) {
                if !v.is_finite() {
                    return Err(SparseError::Invalid(format!(
                        "entry ({i}, {j}) has the non-finite value {v}"
                    )));
                }
                if i == j {
                    *d = v;
                }
            }
        }
        Ok(diag)
    }

    /// Factorises the matrix with this pattern and `values` (one per entry, in the pattern's
    /// order), as [`SparseCholesky::factor_lower`] does.
    ///
    /// Errors: [`SparseError::Invalid`] for a wrong number of values or a non-finite one;
    /// [`SparseError::NotPositiveDefinite`] as for [`SparseCholesky::factor`].
    pub fn factor(self, values: Vec<f64>) -> Result<SparseCholesky, SparseError> {
        self.factor_with(values, |_| ()).0
    }

    /// [`factor`](Self::factor) straight into a [`FlatFactor`] (the same one as
    /// [`SparseCholesky::flat`] of it): the flat layout, which needs only the analysis, is
    /// built beside the numeric factorisation.
    ///
    /// Errors: as for [`factor`](Self::factor).
    pub fn factor_flat(self, values: Vec<f64>) -> Result<FlatFactor, SparseError> {
        self.factor_flat_beside(values, || ()).0
    }

    /// [`factor_flat`](Self::factor_flat), running `beside` on the other core during the
    /// numeric factorisation (after the flat layout): a caller's work that does not need the
    /// factor. `beside` runs whatever the outcome.
    pub fn factor_flat_beside<R: Send>(
        self,
        values: Vec<f64>,
        beside: impl FnOnce() -> R + Send,
    ) -> (Result<FlatFactor, SparseError>, R) {
        let n = self.n;
        let (factor, ((layout, diagonal), r)) =
            self.factor_with(values, |symbolic| (flat_layout(symbolic, n), beside()));
        (factor.map(|f| f.fill(layout, &diagonal)), r)
    }

    /// The numeric factorisation with `beside` run on the other core meanwhile (it gets the
    /// analysis; it runs whatever the outcome), and the singularity check.
    fn factor_with<R: Send>(
        self,
        values: Vec<f64>,
        beside: impl FnOnce(&SymbolicCholesky<usize>) -> R + Send,
    ) -> (Result<SparseCholesky, SparseError>, R) {
        let diag = match self.check_values(&values) {
            Ok(diag) => diag,
            Err(e) => return (Err(e), beside(&self.symbolic)),
        };
        let matrix = SparseColMatRef::new(self.pattern.rb(), &values);
        let symbolic = &self.symbolic;
        let (l, r) = rayon::join(
            || SparseCholesky::factor_numeric(symbolic, matrix),
            || beside(symbolic),
        );
        let factor = l.and_then(|l| {
            let factor = SparseCholesky {
                symbolic: self.symbolic,
                values: l,
                n: self.n,
            };
            factor.check_pivots(&diag)?;
            Ok(factor)
        });
        (factor, r)
    }
}

impl SparseCholesky {
    /// Factorises the n×n matrix given by (row, col, value) triplets; duplicates are summed.
    ///
    /// Give either the full symmetric matrix (both (i, j) and (j, i) for every off-diagonal
    /// entry — the simplest for callers) or only its lower triangle (row ≥ col). If any entry
    /// above the diagonal is present the input is taken to be full, and must then be symmetric
    /// (after summing duplicates) to within 1e-10 of the largest triplet magnitude; only the lower
    /// triangle is used for the factorisation.
    ///
    /// Errors: [`SparseError::Invalid`] for an index ≥ n, a non-finite value, asymmetric full
    /// input (this includes giving only the upper triangle) or a faer failure such as running
    /// out of memory; [`SparseError::NotPositiveDefinite`] if a pivot L_jj² comes out ≤ 0 (faer's
    /// check), or below 100 · n · ε · K_jj (numerically singular: the rounding residue an exactly
    /// singular matrix leaves instead of a zero pivot, which faer alone often misses — in the
    /// tests, for every supernodal factor). A grid Laplacian + s·I passes for s ≳ 1e-13, any n.
    ///
    /// Runs sequentially and deterministically: the same input gives the same factor, bit for bit.
    pub fn factor(
        n: usize,
        triplets: &[(usize, usize, f64)],
    ) -> Result<SparseCholesky, SparseError> {
        let mut has_upper = false;
        let mut scale = 0.0_f64;
        let mut diag = vec![0.0; n];
        for (k, &(i, j, v)) in triplets.iter().enumerate() {
            if i >= n || j >= n {
                return Err(SparseError::Invalid(format!(
                    "triplet {k} at ({i}, {j}) is out of range for a {n}×{n} matrix"
                )));
            }
            if !v.is_finite() {
                return Err(SparseError::Invalid(format!(
                    "triplet {k} at ({i}, {j}) has the non-finite value {v}"
                )));
            }
            has_upper |= i < j;
            scale = scale.max(v.abs());
            if i == j {
                diag[i] += v;
            }
        }
        let entries: Vec<Triplet<usize, usize, f64>> = triplets
            .iter()
            .map(|&(row, col, val)| Triplet::new(row, col, val))
            .collect();
        let matrix = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &entries)
            .map_err(|e| SparseError::Invalid(format!("{e:?}")))?;
        drop(entries);
        if has_upper {
            check_symmetric(&matrix, SYMMETRY_TOLERANCE * scale)?;
        }
        Self::factor_matrix(n, &matrix, &diag)
    }

    /// Factorises the n×n symmetric matrix whose lower triangle (row ≥ col) is given in
    /// compressed columns: column j's entries are `row_idx[col_ptr[j]..col_ptr[j + 1]]` (strictly
    /// increasing, each ≥ j and < n) with `values` alongside. The same factor as
    /// [`factor`](Self::factor) on the same matrix, without sorting triplets: for callers that
    /// assemble the matrix themselves (the stepper's stiffness).
    ///
    /// Errors: [`SparseError::Invalid`] for a malformed structure or a non-finite value;
    /// [`SparseError::NotPositiveDefinite`] as for [`factor`](Self::factor).
    pub fn factor_lower(
        n: usize,
        col_ptr: Vec<usize>,
        row_idx: Vec<usize>,
        values: Vec<f64>,
    ) -> Result<SparseCholesky, SparseError> {
        Self::analyse_lower(n, col_ptr, row_idx)?.factor(values)
    }

    /// The symbolic half of [`factor_lower`](Self::factor_lower): the fill-reducing ordering
    /// and the layout of L for the lower-triangle pattern `col_ptr`, `row_idx` (as there), which
    /// needs no values, so a caller can compute it while it assembles them.
    ///
    /// Errors: [`SparseError::Invalid`] for a malformed structure.
    pub fn analyse_lower(
        n: usize,
        col_ptr: Vec<usize>,
        row_idx: Vec<usize>,
    ) -> Result<Analysis, SparseError> {
        let invalid = |what: String| Err(SparseError::Invalid(what));
        if col_ptr.len() != n + 1
            || col_ptr.first() != Some(&0)
            || col_ptr.last() != Some(&row_idx.len())
        {
            return invalid(format!(
                "lower triangle: {} column pointers and {} rows for a {n}×{n} matrix",
                col_ptr.len(),
                row_idx.len(),
            ));
        }
        for j in 0..n {
            let (lo, hi) = (col_ptr[j], col_ptr[j + 1]);
            if lo > hi {
                return invalid(format!("lower triangle: column {j} ends before it starts"));
            }
            let mut previous = None;
            for &i in &row_idx[lo..hi] {
                if i < j || i >= n || previous.is_some_and(|p| i <= p) {
                    return invalid(format!(
                        "lower triangle: row {i} in column {j} is out of order or range"
                    ));
                }
                previous = Some(i);
            }
        }
        let pattern = faer::sparse::SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx);
        let symbolic = analyse(pattern.rb())?;
        Ok(Analysis {
            n,
            pattern,
            symbolic,
        })
    }

    /// The symbolic and numeric factorisations of `matrix` (its lower triangle is read) and
    /// the singularity check against its diagonal `diag`.
    fn factor_matrix(
        n: usize,
        matrix: &SparseColMat<usize, f64>,
        diag: &[f64],
    ) -> Result<SparseCholesky, SparseError> {
        let symbolic = analyse(matrix.symbolic())?;
        let values = Self::factor_numeric(&symbolic, matrix.as_ref())?;
        let factor = SparseCholesky {
            symbolic,
            values,
            n,
        };
        factor.check_pivots(diag)?;
        Ok(factor)
    }

    /// The numeric factorisation of `matrix` (its lower triangle is read) on its `symbolic`
    /// analysis: L's values.
    fn factor_numeric(
        symbolic: &SymbolicCholesky<usize>,
        matrix: SparseColMatRef<'_, usize, f64>,
    ) -> Result<Vec<f64>, SparseError> {
        let mut values = vec![0.0; symbolic.len_val()];
        let par = Par::Seq;
        let mut buffer = MemBuffer::try_new(
            symbolic.factorize_numeric_llt_scratch::<f64>(par, Default::default()),
        )
        .map_err(|e| SparseError::Invalid(format!("workspace allocation failed: {e:?}")))?;
        symbolic
            .factorize_numeric_llt(
                &mut values,
                matrix,
                Side::Lower,
                LltRegularization::default(),
                par,
                MemStack::new(&mut buffer),
                Default::default(),
            )
            // faer's only numeric failure: a pivot ≤ 0 (or NaN).
            .map_err(|LltError::NonPositivePivot { .. }| SparseError::NotPositiveDefinite)?;
        Ok(values)
    }

    /// Refuses a factor with a pivot below the rounding residue of a singular matrix
    /// ([`PIVOT_NOISE_FACTOR`]), against the matrix's diagonal `diag`.
    fn check_pivots(&self, diag: &[f64]) -> Result<(), SparseError> {
        if self.min_pivot_ratio(diag) < PIVOT_NOISE_FACTOR * self.n as f64 * f64::EPSILON {
            return Err(SparseError::NotPositiveDefinite);
        }
        Ok(())
    }

    /// n.
    pub fn dim(&self) -> usize {
        self.n
    }

    /// Solves K x = b in place (b overwritten by x), sequentially (no threads), deterministic.
    ///
    /// # Panics
    /// If `b.len() != self.dim()`.
    pub fn solve_in_place(&self, b: &mut [f64]) {
        self.solve_columns(&mut [b]);
    }

    /// Solves two right-hand sides at once (the x and y columns), in place.
    ///
    /// The results are bit-identical to two [`solve_in_place`](Self::solve_in_place) calls.
    ///
    /// # Panics
    /// If `bx.len()` or `by.len()` differs from `self.dim()`.
    pub fn solve2_in_place(&self, bx: &mut [f64], by: &mut [f64]) {
        self.solve_columns(&mut [bx, by]);
    }

    /// Solves k right-hand sides at once (e.g. the x, y and z columns of a 3D frame), each
    /// overwritten by its solution.
    ///
    /// The results are bit-identical to one [`solve_in_place`](Self::solve_in_place) call per
    /// column, whatever k (so 2D and 3D solves round alike).
    ///
    /// # Panics
    /// If a column's length differs from `self.dim()`.
    pub fn solve_many_in_place(&self, columns: &mut [&mut [f64]]) {
        self.solve_columns(columns);
    }

    /// Solves K X = B for the columns of B, each overwritten by its solution.
    fn solve_columns(&self, columns: &mut [&mut [f64]]) {
        let n = self.n;
        let k = columns.len();
        for (c, column) in columns.iter().enumerate() {
            assert_eq!(
                column.len(),
                n,
                "right-hand side {c} has length {} for a {n}×{n} factor",
                column.len()
            );
        }
        // Permute into one column-major n×k block: x[i] = b[fwd[i]].
        let mut x = vec![0.0; n * k];
        let perm = self.symbolic.perm();
        let fwd = perm.map(|p| p.arrays().0);
        for (column, block) in columns.iter().zip(x.chunks_exact_mut(n.max(1))) {
            gather(block, column, fwd);
        }
        if n > 0 {
            match self.symbolic.raw() {
                SymbolicCholeskyRaw::Simplicial(symbolic) => {
                    // faer's simplicial solve does the same scalar operations on every column,
                    // whatever their number, so one call for all k columns is exact.
                    let mut buffer = MemBuffer::new(symbolic.solve_in_place_scratch::<f64>(k));
                    SimplicialLltRef::new(symbolic, &self.values).solve_in_place_with_conj(
                        Conj::No,
                        MatMut::from_column_major_slice_mut(&mut x, n, k),
                        Par::Seq,
                        MemStack::new(&mut buffer),
                    );
                }
                SymbolicCholeskyRaw::Supernodal(symbolic) => {
                    supernodal_solve(SupernodalLltRef::new(symbolic, &self.values), &mut x, n);
                }
            }
        }
        // Undo the permutation: b[i] = x[inv[i]].
        let inv = perm.map(|p| p.arrays().1);
        for (column, block) in columns.iter_mut().zip(x.chunks_exact(n.max(1))) {
            gather(column, block, inv);
        }
    }

    /// The factor copied into plain compressed columns ([`FlatFactor`]), for solves whose right
    /// sides are point lists.
    pub fn flat(&self) -> FlatFactor {
        let (layout, diagonal) = flat_layout(&self.symbolic, self.n);
        self.fill(layout, &diagonal)
    }

    /// The flat factor of `layout` (from [`flat_layout`] of this factor's analysis, with
    /// column j's diagonal at `diagonal[j]` of the values), its values rounded to f32.
    fn fill(&self, layout: FlatLayout, diagonal: &[u32]) -> FlatFactor {
        let values = &self.values;
        layout.fill(
            |t| values[t as usize] as f32,
            |j| 1.0 / values[diagonal[j] as usize],
        )
    }

    /// The smallest pivot L_jj² relative to the matching diagonal entry K_jj (`diag`, unpermuted).
    fn min_pivot_ratio(&self, diag: &[f64]) -> f64 {
        let fwd = self.symbolic.perm().map(|p| p.arrays().0);
        let original = |j: usize| fwd.map_or(j, |f| f[j]);
        let mut min = f64::INFINITY;
        let mut visit = |j: usize, l_jj: f64| {
            let d = diag[original(j)];
            // A non-positive diagonal entry cannot belong to a positive-definite matrix.
            let ratio = if d > 0.0 { l_jj * l_jj / d } else { 0.0 };
            min = min.min(ratio);
        };
        match self.symbolic.raw() {
            SymbolicCholeskyRaw::Simplicial(symbolic) => {
                // Each column of L stores its diagonal entry among its rows (first, in faer).
                let col_ptr = symbolic.col_ptr();
                let row_idx = symbolic.row_idx();
                for j in 0..self.n {
                    let range = col_ptr[j]..col_ptr[j + 1];
                    let l_jj = row_idx[range.clone()]
                        .iter()
                        .position(|&i| i == j)
                        .map_or(0.0, |p| self.values[range.start + p]);
                    visit(j, l_jj);
                }
            }
            SymbolicCholeskyRaw::Supernodal(symbolic) => {
                let l = SupernodalLltRef::new(symbolic, &self.values);
                for s in 0..symbolic.n_supernodes() {
                    let node = l.supernode(s);
                    let block = node.val();
                    for c in 0..block.ncols() {
                        visit(node.start() + c, block[(c, c)]);
                    }
                }
            }
        }
        min
    }

    /// Whether faer chose its supernodal (rather than simplicial) layout; tests cover both.
    #[cfg(test)]
    fn is_supernodal(&self) -> bool {
        matches!(self.symbolic.raw(), SymbolicCholeskyRaw::Supernodal(_))
    }
}

/// The AMD ordering and symbolic factorisation of the lower triangle with `pattern`; refuses a
/// factor of more than 2³² entries (the flat factor indexes them in `u32`).
fn analyse(
    pattern: faer::sparse::SymbolicSparseColMatRef<'_, usize>,
) -> Result<SymbolicCholesky<usize>, SparseError> {
    let symbolic = factorize_symbolic_cholesky(
        pattern,
        Side::Lower,
        SymmetricOrdering::Amd,
        CholeskySymbolicParams::default(),
    )
    .map_err(|e| SparseError::Invalid(format!("symbolic factorisation failed: {e:?}")))?;
    if symbolic.len_val() > u32::MAX as usize {
        return Err(SparseError::Invalid(format!(
            "the factor would hold {} entries, more than 2³²",
            symbolic.len_val()
        )));
    }
    Ok(symbolic)
}

/// The [`FlatLayout`] of the factor that `symbolic` describes, from the analysis alone: each
/// strictly lower entry tagged with the index of its value in the factor's values; and, per
/// column, the index of its diagonal value.
fn flat_layout(symbolic: &SymbolicCholesky<usize>, n: usize) -> (FlatLayout, Vec<u32>) {
    let mut col_ptr = Vec::with_capacity(n + 1);
    // An upper bound: the supernodal layout also stores each block's upper triangle.
    let mut rows: Vec<u32> = Vec::with_capacity(symbolic.len_val());
    let mut tags: Vec<u32> = Vec::with_capacity(symbolic.len_val());
    let mut diagonal: Vec<u32> = Vec::with_capacity(n);
    col_ptr.push(0usize);
    // Every index fits in u32: the analysis refuses larger factors.
    match symbolic.raw() {
        SymbolicCholeskyRaw::Simplicial(symbolic) => {
            let ptr = symbolic.col_ptr();
            let idx = symbolic.row_idx();
            for j in 0..n {
                // Each column's diagonal comes first.
                diagonal.push(ptr[j] as u32);
                let below = ptr[j] + 1..ptr[j + 1];
                for (k, &i) in below.clone().zip(&idx[below]) {
                    rows.push(i as u32);
                    tags.push(k as u32);
                }
                col_ptr.push(rows.len());
            }
        }
        SymbolicCholeskyRaw::Supernodal(symbolic) => {
            let (begin, end) = (symbolic.supernode_begin(), symbolic.supernode_end());
            let val_ptr = symbolic.col_ptr_for_val();
            for s in 0..symbolic.n_supernodes() {
                // Supernode s: columns begin[s]..end[s], stored column-major with `height`
                // rows (its own columns, then its pattern below them).
                let (start, size) = (begin[s], end[s] - begin[s]);
                let pattern = symbolic.supernode(s).pattern();
                let height = size + pattern.len();
                for c in 0..size {
                    let base = val_ptr[s] + c * height;
                    diagonal.push((base + c) as u32);
                    for r in c + 1..size {
                        rows.push((start + r) as u32);
                        tags.push((base + r) as u32);
                    }
                    for (k, &i) in pattern.iter().enumerate() {
                        rows.push(i as u32);
                        tags.push((base + size + k) as u32);
                    }
                    col_ptr.push(rows.len());
                }
            }
        }
    }
    let fwd: Vec<usize> = symbolic
        .perm()
        .map(|p| p.arrays().0.to_vec())
        .unwrap_or_else(|| (0..n).collect());
    (
        FlatLayout::from_columns(&col_ptr, &rows, &tags, &fwd),
        diagonal,
    )
}

/// Solves L Lᵀ x = b for each length-`n` column of `x` (already permuted), in place.
///
/// dst[i] = src[index[i]], or a plain copy without a permutation.
fn gather(dst: &mut [f64], src: &[f64], index: Option<&[usize]>) {
    match index {
        Some(index) => {
            for (d, &i) in dst.iter_mut().zip(index) {
                *d = src[i];
            }
        }
        None => dst.copy_from_slice(src),
    }
}

/// This is faer's supernodal solve with the column loop moved inside the supernode loop. faer's own
/// solve of an n×2 block rounds differently from its solve of each column alone (in the tests,
/// about two thirds of the entries differed in the last bits: its dense kernels treat 1 and 2
/// right-hand sides differently). Here every column goes through exactly faer's single-column
/// kernel calls (`Par::Seq`), so `solve2_in_place` equals two `solve_in_place` calls bit for bit,
/// while each supernode's block of L is still read for both columns while it is in cache.
fn supernodal_solve(l: SupernodalLltRef<'_, usize, f64>, x: &mut [f64], n: usize) {
    let par = Par::Seq;
    let supernodes = l.symbolic().n_supernodes();
    let longest = (0..supernodes)
        .map(|s| l.supernode(s).pattern().len())
        .max()
        .unwrap_or(0);
    let mut scratch = vec![0.0; longest];
    // Forward: L y = b, supernodes in order.
    for s in 0..supernodes {
        let node = l.supernode(s);
        let (start, pattern) = (node.start(), node.pattern());
        let size = node.val().ncols();
        let (top, bottom) = node.val().split_at_row(size);
        let tmp = &mut scratch[..pattern.len()];
        for column in x.chunks_exact_mut(n) {
            let mut x_top =
                MatMut::from_column_major_slice_mut(&mut column[start..start + size], size, 1);
            solve_lower_triangular_in_place_with_conj(top, Conj::No, x_top.rb_mut(), par);
            let len = tmp.len();
            matmul_with_conj(
                MatMut::from_column_major_slice_mut(&mut *tmp, len, 1),
                Accum::Replace,
                bottom,
                Conj::No,
                x_top.rb(),
                Conj::No,
                1.0,
                par,
            );
            for (&i, &t) in pattern.iter().zip(tmp.iter()) {
                column[i] -= t;
            }
        }
    }
    // Backward: Lᵀ x = y, supernodes in reverse.
    for s in (0..supernodes).rev() {
        let node = l.supernode(s);
        let (start, pattern) = (node.start(), node.pattern());
        let size = node.val().ncols();
        let (top, bottom) = node.val().split_at_row(size);
        let tmp = &mut scratch[..pattern.len()];
        for column in x.chunks_exact_mut(n) {
            for (t, &i) in tmp.iter_mut().zip(pattern) {
                *t = column[i];
            }
            let len = tmp.len();
            let mut x_top =
                MatMut::from_column_major_slice_mut(&mut column[start..start + size], size, 1);
            matmul_with_conj(
                x_top.rb_mut(),
                Accum::Add,
                bottom.transpose(),
                Conj::Yes,
                MatRef::from_column_major_slice(&*tmp, len, 1),
                Conj::No,
                -1.0,
                par,
            );
            solve_upper_triangular_in_place_with_conj(top.transpose(), Conj::Yes, x_top, par);
        }
    }
}

/// Checks that `matrix` (duplicates already summed) equals its transpose to within `tolerance`.
fn check_symmetric(matrix: &SparseColMat<usize, f64>, tolerance: f64) -> Result<(), SparseError> {
    let m = matrix.as_ref();
    let symbolic = m.symbolic();
    let n = m.ncols();
    // Entry (i, j), zero if absent; rows are sorted within each column.
    let get = |i: usize, j: usize| -> f64 {
        let rows = symbolic.row_idx_of_col_raw(j);
        rows.binary_search(&i).map_or(0.0, |p| m.val_of_col(j)[p])
    };
    for j in 0..n {
        for (&i, &v) in symbolic.row_idx_of_col_raw(j).iter().zip(m.val_of_col(j)) {
            if i != j {
                let w = get(j, i);
                if (v - w).abs() > tolerance {
                    return Err(SparseError::Invalid(format!(
                        "matrix is not symmetric: ({i}, {j}) = {v} but ({j}, {i}) = {w} \
                         (give both triangles, or only the lower one)"
                    )));
                }
            }
        }
    }
    Ok(())
}

/// The n×n graph-Laplacian-like matrix of a 2D grid (for tests and benches): 4-neighbour
/// Laplacian plus `shift` on the diagonal.
///
/// Vertex (x, y) is unknown `y * w + x`; the triplets are the full symmetric matrix, one diagonal
/// triplet per vertex (degree + `shift`) and −1 at (i, j) and (j, i) for every grid edge.
pub fn grid_laplacian(w: usize, h: usize, shift: f64) -> Vec<(usize, usize, f64)> {
    let id = |x: usize, y: usize| y * w + x;
    let mut triplets = Vec::with_capacity(5 * w * h);
    for y in 0..h {
        for x in 0..w {
            let i = id(x, y);
            let degree = usize::from(x > 0)
                + usize::from(x + 1 < w)
                + usize::from(y > 0)
                + usize::from(y + 1 < h);
            triplets.push((i, i, degree as f64 + shift));
            if x + 1 < w {
                triplets.push((i, id(x + 1, y), -1.0));
                triplets.push((id(x + 1, y), i, -1.0));
            }
            if y + 1 < h {
                triplets.push((i, id(x, y + 1), -1.0));
                triplets.push((id(x, y + 1), i, -1.0));
            }
        }
    }
    triplets
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small deterministic generator (64-bit LCG, top bits).
    struct Lcg(u64);

    impl Lcg {
        fn next_u64(&mut self) -> u64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            self.0 >> 11
        }
        /// Uniform in [0, 1).
        fn unit(&mut self) -> f64 {
            self.next_u64() as f64 / (1u64 << 53) as f64
        }
        fn below(&mut self, n: usize) -> usize {
            (self.next_u64() % n as u64) as usize
        }
    }

    /// A w×h grid Laplacian + `shift`, plus `extra` random weighted couplings (each a
    /// positive-semi-definite edge term, so the sum stays positive definite).
    fn spd(
        w: usize,
        h: usize,
        shift: f64,
        extra: usize,
        seed: u64,
    ) -> (usize, Vec<(usize, usize, f64)>) {
        let n = w * h;
        let mut triplets = grid_laplacian(w, h, shift);
        let mut rng = Lcg(seed);
        for _ in 0..extra {
            let a = rng.below(n);
            let b = rng.below(n);
            if a == b {
                continue;
            }
            let weight = 0.1 + rng.unit();
            triplets.extend([
                (a, a, weight),
                (b, b, weight),
                (a, b, -weight),
                (b, a, -weight),
            ]);
        }
        (n, triplets)
    }

    fn rhs(n: usize, seed: u64) -> Vec<f64> {
        let mut rng = Lcg(seed);
        (0..n).map(|_| 2.0 * rng.unit() - 1.0).collect()
    }

    /// K x from the triplets, independently of faer.
    fn matvec(n: usize, triplets: &[(usize, usize, f64)], x: &[f64]) -> Vec<f64> {
        let mut y = vec![0.0; n];
        for &(i, j, v) in triplets {
            y[i] += v * x[j];
        }
        y
    }

    fn norm_inf(v: &[f64]) -> f64 {
        v.iter().fold(0.0, |m, x| m.max(x.abs()))
    }

    fn relative_residual(n: usize, triplets: &[(usize, usize, f64)], x: &[f64], b: &[f64]) -> f64 {
        let kx = matvec(n, triplets, x);
        let r: Vec<f64> = kx.iter().zip(b).map(|(a, b)| a - b).collect();
        norm_inf(&r) / norm_inf(b)
    }

    fn bits(v: &[f64]) -> Vec<u64> {
        v.iter().map(|x| x.to_bits()).collect()
    }

    /// Asserts bit-identical vectors, reporting the first difference rather than both vectors.
    fn assert_same_bits(a: &[f64], b: &[f64], what: &str) {
        assert_eq!(a.len(), b.len(), "{what}: lengths");
        let differing = a
            .iter()
            .zip(b)
            .filter(|(x, y)| x.to_bits() != y.to_bits())
            .count();
        if let Some(i) = a
            .iter()
            .zip(b)
            .position(|(x, y)| x.to_bits() != y.to_bits())
        {
            panic!(
                "{what}: {differing} of {} entries differ, first at {i}: {:e} vs {:e}",
                a.len(),
                a[i],
                b[i]
            );
        }
    }

    /// Dense Cholesky solve of the matrix given by the triplets (row-major n×n).
    fn dense_solve(n: usize, triplets: &[(usize, usize, f64)], b: &[f64]) -> Vec<f64> {
        let mut a = vec![0.0; n * n];
        for &(i, j, v) in triplets {
            a[i * n + j] += v;
        }
        // In place: the lower triangle becomes L.
        for j in 0..n {
            let d = a[j * n + j] - (0..j).map(|k| a[j * n + k] * a[j * n + k]).sum::<f64>();
            assert!(d > 0.0, "dense Cholesky: pivot {j} is {d}");
            let l_jj = d.sqrt();
            a[j * n + j] = l_jj;
            for i in j + 1..n {
                let s = a[i * n + j] - (0..j).map(|k| a[i * n + k] * a[j * n + k]).sum::<f64>();
                a[i * n + j] = s / l_jj;
            }
        }
        let mut y = b.to_vec();
        for i in 0..n {
            let s: f64 = (0..i).map(|k| a[i * n + k] * y[k]).sum();
            y[i] = (y[i] - s) / a[i * n + i];
        }
        for i in (0..n).rev() {
            let s: f64 = (i + 1..n).map(|k| a[k * n + i] * y[k]).sum();
            y[i] = (y[i] - s) / a[i * n + i];
        }
        y
    }

    #[test]
    fn residual_is_tiny_on_both_layouts() {
        // A small matrix gets faer's simplicial layout, a larger one its supernodal layout.
        for (w, h, extra, supernodal) in [(13, 11, 60, false), (70, 60, 2000, true)] {
            let (n, triplets) = spd(w, h, 1e-3, extra, 7);
            let factor = SparseCholesky::factor(n, &triplets).expect("SPD");
            assert_eq!(factor.dim(), n);
            assert_eq!(factor.is_supernodal(), supernodal, "{w}×{h}");
            let b = rhs(n, 11);
            let mut x = b.clone();
            factor.solve_in_place(&mut x);
            let residual = relative_residual(n, &triplets, &x, &b);
            assert!(residual < 1e-12, "{w}×{h}: residual {residual:e}");
        }
    }

    /// The lower triangle of the triplets' matrix in compressed columns, built independently
    /// of `factor_lower` (dense accumulation, then a scan).
    fn lower_csc(n: usize, triplets: &[(usize, usize, f64)]) -> (Vec<usize>, Vec<usize>, Vec<f64>) {
        let mut dense = vec![0.0; n * n];
        for &(i, j, v) in triplets {
            if i >= j {
                dense[j * n + i] += v;
            }
        }
        let (mut ptr, mut rows, mut vals) = (vec![0], Vec::new(), Vec::new());
        for j in 0..n {
            for i in j..n {
                if dense[j * n + i] != 0.0 || i == j {
                    rows.push(i);
                    vals.push(dense[j * n + i]);
                }
            }
            ptr.push(rows.len());
        }
        (ptr, rows, vals)
    }

    #[test]
    fn a_lower_triangle_in_columns_factors_like_triplets() {
        let (n, triplets) = spd(9, 8, 1e-2, 40, 17);
        let (ptr, rows, vals) = lower_csc(n, &triplets);
        let factor =
            SparseCholesky::factor_lower(n, ptr.clone(), rows.clone(), vals.clone()).expect("SPD");
        let b = rhs(n, 18);
        let mut x = b.clone();
        factor.solve_in_place(&mut x);
        assert!(relative_residual(n, &triplets, &x, &b) < 1e-12);
        // Malformed structures are refused, not factorised.
        let mut unsorted = rows.clone();
        unsorted.swap(1, 2);
        assert!(matches!(
            SparseCholesky::factor_lower(n, ptr.clone(), unsorted, vals.clone()),
            Err(SparseError::Invalid(_))
        ));
        let mut upper = rows.clone();
        upper[ptr[1]] = 0;
        assert!(matches!(
            SparseCholesky::factor_lower(n, ptr.clone(), upper, vals.clone()),
            Err(SparseError::Invalid(_))
        ));
        let mut nan = vals.clone();
        nan[0] = f64::NAN;
        assert!(matches!(
            SparseCholesky::factor_lower(n, ptr.clone(), rows.clone(), nan),
            Err(SparseError::Invalid(_))
        ));
        assert!(matches!(
            SparseCholesky::factor_lower(n + 1, ptr, rows, vals),
            Err(SparseError::Invalid(_))
        ));
        // A singular matrix is caught as by `factor`.
        let (ptr, rows, vals) = lower_csc(20, &grid_laplacian(5, 4, 0.0));
        assert!(matches!(
            SparseCholesky::factor_lower(20, ptr, rows, vals),
            Err(SparseError::NotPositiveDefinite)
        ));
    }

    #[test]
    fn matches_dense_cholesky() {
        let (n, triplets) = spd(7, 7, 0.1, 30, 3);
        assert_eq!(n, 49);
        let factor = SparseCholesky::factor(n, &triplets).expect("SPD");
        let b = rhs(n, 5);
        let mut x = b.clone();
        factor.solve_in_place(&mut x);
        let expected = dense_solve(n, &triplets, &b);
        let diff: Vec<f64> = x.iter().zip(&expected).map(|(a, b)| a - b).collect();
        let relative = norm_inf(&diff) / norm_inf(&expected);
        assert!(relative < 1e-12, "sparse vs dense: {relative:e}");
    }

    #[test]
    fn solve2_equals_two_solves_bit_for_bit() {
        for (w, h) in [(13, 11), (70, 60)] {
            let (n, triplets) = spd(w, h, 1e-3, 500, 9);
            let factor = SparseCholesky::factor(n, &triplets).expect("SPD");
            let (bx, by) = (rhs(n, 1), rhs(n, 2));
            let (mut x1, mut y1) = (bx.clone(), by.clone());
            factor.solve_in_place(&mut x1);
            factor.solve_in_place(&mut y1);
            let (mut x2, mut y2) = (bx.clone(), by.clone());
            factor.solve2_in_place(&mut x2, &mut y2);
            assert_same_bits(&x1, &x2, &format!("{w}×{h} x"));
            assert_same_bits(&y1, &y2, &format!("{w}×{h} y"));
        }
    }

    #[test]
    fn solve_many_equals_single_solves_bit_for_bit() {
        // Both layouts, k = 0..4 right-hand sides.
        for (w, h, supernodal) in [(13, 11, false), (70, 60, true)] {
            let (n, triplets) = spd(w, h, 1e-3, 500, 12);
            let factor = SparseCholesky::factor(n, &triplets).expect("SPD");
            assert_eq!(factor.is_supernodal(), supernodal);
            for k in 0..5 {
                let rhs: Vec<Vec<f64>> = (0..k).map(|c| rhs(n, 40 + c as u64)).collect();
                let mut many = rhs.clone();
                let mut views: Vec<&mut [f64]> = many.iter_mut().map(Vec::as_mut_slice).collect();
                factor.solve_many_in_place(&mut views);
                for (c, (b, x)) in rhs.iter().zip(&many).enumerate() {
                    let mut one = b.clone();
                    factor.solve_in_place(&mut one);
                    assert_same_bits(x, &one, &format!("column {c} of {k} ({w}×{h})"));
                }
            }
        }
    }

    #[test]
    fn lower_triangle_alone_gives_the_same_factor() {
        let (n, triplets) = spd(20, 15, 1e-2, 100, 4);
        let lower: Vec<_> = triplets
            .iter()
            .copied()
            .filter(|&(i, j, _)| i >= j)
            .collect();
        let full = SparseCholesky::factor(n, &triplets).expect("full");
        let half = SparseCholesky::factor(n, &lower).expect("lower");
        let b = rhs(n, 8);
        let (mut x_full, mut x_half) = (b.clone(), b.clone());
        full.solve_in_place(&mut x_full);
        half.solve_in_place(&mut x_half);
        let diff: Vec<f64> = x_full.iter().zip(&x_half).map(|(a, b)| a - b).collect();
        assert!(norm_inf(&diff) <= 1e-12 * norm_inf(&x_full));
    }

    #[test]
    fn factorisation_is_deterministic() {
        let (n, triplets) = spd(70, 60, 1e-3, 2000, 12);
        let b = rhs(n, 13);
        let solve = || {
            let factor = SparseCholesky::factor(n, &triplets).expect("SPD");
            let mut x = b.clone();
            factor.solve_in_place(&mut x);
            bits(&x)
        };
        assert!(solve() == solve(), "two factorisations differ");
    }

    #[test]
    fn singular_laplacian_is_not_positive_definite() {
        // Pure Laplacians (constant null space), at a few sizes (all simplicial). faer itself
        // meets a negative last pivot for 2×1, 13×11 and 30×30; for 5×4 the last pivot comes
        // out positive (≈ 4e-16 · K_jj) and only the relative threshold catches it.
        for (w, h) in [(2, 1), (5, 4), (13, 11), (30, 30)] {
            let result = SparseCholesky::factor(w * h, &grid_laplacian(w, h, 0.0));
            assert!(
                matches!(result, Err(SparseError::NotPositiveDefinite)),
                "{w}×{h}: {result:?}"
            );
        }
        // Randomly coupled Laplacians without shift (supernodal): positive last pivots of
        // ≈ 1e-14..3e-14 · K_jj here (≈ 2e-12 for a 300×300 grid, 7e-12 for 500×500).
        for seed in [1, 2, 3] {
            let (n, triplets) = spd(70, 60, 0.0, 2000, seed);
            let result = SparseCholesky::factor(n, &triplets);
            assert!(
                matches!(result, Err(SparseError::NotPositiveDefinite)),
                "{result:?}"
            );
        }
        // Two components, only one of them pinned (shifted): still singular.
        let mut triplets = grid_laplacian(10, 10, 1e-3);
        triplets.extend(
            grid_laplacian(10, 10, 0.0)
                .into_iter()
                .map(|(i, j, v)| (i + 100, j + 100, v)),
        );
        let result = SparseCholesky::factor(200, &triplets);
        assert!(
            matches!(result, Err(SparseError::NotPositiveDefinite)),
            "{result:?}"
        );
        // Indefinite, and a zero diagonal entry.
        let result = SparseCholesky::factor(2, &[(0, 0, 1.0), (1, 1, -1.0)]);
        assert!(
            matches!(result, Err(SparseError::NotPositiveDefinite)),
            "{result:?}"
        );
        let result = SparseCholesky::factor(2, &[(0, 0, 1.0)]);
        assert!(
            matches!(result, Err(SparseError::NotPositiveDefinite)),
            "{result:?}"
        );
    }

    #[test]
    fn singularity_threshold_sits_between_shifts() {
        // Laplacian + s·I: the smallest pivot ratio is about n·s/4 against a threshold of
        // 100·n·ε, so s = 1e-12 passes and s = 1e-14 does not.
        let (w, h) = (40, 40);
        assert!(SparseCholesky::factor(w * h, &grid_laplacian(w, h, 1e-12)).is_ok());
        let result = SparseCholesky::factor(w * h, &grid_laplacian(w, h, 1e-14));
        assert!(
            matches!(result, Err(SparseError::NotPositiveDefinite)),
            "{result:?}"
        );
    }

    #[test]
    fn single_solve_matches_faer_bit_for_bit() {
        use faer::sparse::linalg::cholesky::LltRef;
        // The supernodal solve is this module's own loop over faer's dense kernels; the simplicial
        // one is faer's. Both must agree exactly with faer's single-column solve.
        for (w, h, supernodal) in [(13, 11, false), (70, 60, true)] {
            let (n, triplets) = spd(w, h, 1e-3, 2000, 31);
            let factor = SparseCholesky::factor(n, &triplets).expect("SPD");
            assert_eq!(factor.is_supernodal(), supernodal);
            let b = rhs(n, 32);
            let mut ours = b.clone();
            factor.solve_in_place(&mut ours);
            let mut theirs = b.clone();
            let mut buffer =
                MemBuffer::new(factor.symbolic.solve_in_place_scratch::<f64>(1, Par::Seq));
            LltRef::new(&factor.symbolic, &factor.values).solve_in_place_with_conj(
                Conj::No,
                MatMut::from_column_major_slice_mut(&mut theirs, n, 1),
                Par::Seq,
                MemStack::new(&mut buffer),
            );
            assert_same_bits(&ours, &theirs, &format!("{w}×{h}"));
        }
    }

    #[test]
    fn small_shift_is_still_definite() {
        // The bench's shift: pivots stay far above the singularity threshold, and the solve is
        // still accurate (the condition number is ~8e6).
        let (w, h) = (60, 60);
        let triplets = grid_laplacian(w, h, 1e-6);
        let factor = SparseCholesky::factor(w * h, &triplets).expect("SPD");
        let b = rhs(w * h, 3);
        let mut x = b.clone();
        factor.solve_in_place(&mut x);
        let residual = relative_residual(w * h, &triplets, &x, &b);
        assert!(residual < 1e-10, "residual {residual:e}");
    }

    #[test]
    fn invalid_input_is_rejected() {
        let result = SparseCholesky::factor(3, &[(0, 0, 1.0), (3, 0, 1.0)]);
        assert!(matches!(result, Err(SparseError::Invalid(_))), "{result:?}");
        let result = SparseCholesky::factor(3, &[(0, 5, 1.0)]);
        assert!(matches!(result, Err(SparseError::Invalid(_))), "{result:?}");
        let result = SparseCholesky::factor(1, &[(0, 0, f64::NAN)]);
        assert!(matches!(result, Err(SparseError::Invalid(_))), "{result:?}");
        // Asymmetric full input, and upper-triangle-only input.
        let result =
            SparseCholesky::factor(2, &[(0, 0, 2.0), (1, 1, 2.0), (0, 1, -1.0), (1, 0, -0.5)]);
        assert!(matches!(result, Err(SparseError::Invalid(_))), "{result:?}");
        let result = SparseCholesky::factor(2, &[(0, 0, 2.0), (1, 1, 2.0), (0, 1, -1.0)]);
        assert!(matches!(result, Err(SparseError::Invalid(_))), "{result:?}");
    }

    #[test]
    fn tiny_dimensions() {
        let empty = SparseCholesky::factor(0, &[]).expect("0×0");
        assert_eq!(empty.dim(), 0);
        empty.solve2_in_place(&mut [], &mut []);
        let one = SparseCholesky::factor(1, &[(0, 0, 3.0), (0, 0, 1.0)]).expect("1×1");
        let mut b = [2.0];
        one.solve_in_place(&mut b);
        assert_eq!(b, [0.5]);
    }

    #[test]
    #[should_panic(expected = "length")]
    fn wrong_rhs_length_panics() {
        let factor = SparseCholesky::factor(2, &grid_laplacian(2, 1, 1.0)).expect("SPD");
        factor.solve_in_place(&mut [1.0]);
    }

    #[test]
    fn concurrent_solves_are_identical() {
        fn shareable<T: Send + Sync>() {}
        shareable::<SparseCholesky>();
        let (n, triplets) = spd(40, 40, 1e-3, 500, 21);
        let factor = SparseCholesky::factor(n, &triplets).expect("SPD");
        let (bx, by) = (rhs(n, 22), rhs(n, 23));
        let (mut x0, mut y0) = (bx.clone(), by.clone());
        factor.solve2_in_place(&mut x0, &mut y0);
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(4)
            .build()
            .expect("thread pool");
        // All four threads start together (barrier), then each solves a few times.
        let barrier = std::sync::Barrier::new(4);
        let results: Vec<Vec<(Vec<u64>, Vec<u64>)>> = pool.broadcast(|_| {
            barrier.wait();
            (0..4)
                .map(|_| {
                    let (mut x, mut y) = (bx.clone(), by.clone());
                    factor.solve2_in_place(&mut x, &mut y);
                    (bits(&x), bits(&y))
                })
                .collect()
        });
        assert_eq!(results.len(), 4);
        let results: Vec<_> = results.into_iter().flatten().collect();
        for (x, y) in &results {
            assert!(
                *x == bits(&x0) && *y == bits(&y0),
                "a concurrent solve differs"
            );
        }
    }
}
