//! The energy's constant stiffness matrix K: the `lbfgs` stepper's initial Hessian
//! (conventions §4; Liu, Bouaziz & Kavan 2017), built from the target mesh once and factorised
//! once by sparse Cholesky, so each iteration pays one back-substitution for it.
//!
//! K is isotropic, K = K̄ ⊗ I (one n×n matrix K̄ for every coordinate), and so does not depend
//! on how the shape is turned: the same K serves every iterate, however far it has rotated
//! from the target. Each term adds its rest-state curvature, made isotropic:
//!
//! * an edge term c((‖x_a − x_b‖ − ℓ)/ℓ)² adds the spring 2c/ℓ² · (e_a − e_b)(e_a − e_b)ᵀ (the
//!   projective-dynamics matrix of the edge constraint);
//! * a simplex term c(μ(X) − 1)², μ the element's area or volume ratio, adds (2c/d) · Gₖ, with
//!   Gₖ = ∇φ·∇φᵀ of the element's barycentric coordinates φ on the target (a cotangent
//!   Laplacian over the element's measure); its trace equals the trace of the term's rank-one
//!   rest Hessian 2c ∇μ∇μᵀ, spread evenly over the d coordinates;
//! * the centroid term c(‖x_i − mean X‖ − r_i)² adds 2c on the diagonal (its projection onto
//!   translation-free vectors is the term's projective-dynamics matrix; the energy and its
//!   gradient are translation-free, and K̄'s constant vector is an eigenvector, so the
//!   difference never reaches a step).
//!
//! The shape term is a global low-rank coupling (its fit A spans every vertex) and is left to
//! the stepper's memory. A ridge of [`RIDGE`] × the mean diagonal keeps K definite when every
//! translation-fixing term has weight 0.

use glam::{DMat2, DMat3, DVec2, DVec3};

use crate::math::dim::Triangle;
use crate::math::point::Point;
use crate::math::sparse::{Analysis, FlatFactor, SparseCholesky, SparseError};
use crate::mesh::tetrise::Tetrisation;
use crate::mesh::topology::unique_edges;

use super::weights::Weights;

/// The ridge added to K̄'s diagonal, relative to its mean diagonal.
pub const RIDGE: f64 = 1e-9;

/// K̄'s lower-triangle pattern in compressed columns: each column holds its diagonal, then its
/// rows below in increasing order. Known from the mesh alone, so the factorisation's symbolic
/// analysis can run while the terms add their values.
#[derive(Clone, Debug, Default)]
pub struct StiffnessPattern {
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
}

impl StiffnessPattern {
    /// The pattern of `n` unknowns coupled by `pairs` (either order, repeats allowed): a
    /// counting sort by column, then a sort of each column's few rows.
    pub fn from_pairs(n: usize, pairs: impl Iterator<Item = [usize; 2]> + Clone) -> Self {
        let lower = |[a, b]: [usize; 2]| (a.max(b), a.min(b));
        let mut start = vec![0usize; n + 1];
        for (_, col) in pairs.clone().map(lower).filter(|(r, c)| r != c) {
            start[col + 1] += 1;
        }
        for j in 0..n {
            start[j + 1] += start[j];
        }
        let mut next = start.clone();
        let mut rows = vec![0usize; start[n]];
        for (row, col) in pairs.map(lower).filter(|(r, c)| r != c) {
            rows[next[col]] = row;
            next[col] += 1;
        }
        let mut col_ptr = Vec::with_capacity(n + 1);
        let mut row_idx = Vec::with_capacity(n + rows.len());
        col_ptr.push(0);
        for j in 0..n {
            let column = &mut rows[start[j]..start[j + 1]];
            column.sort_unstable();
            row_idx.push(j);
            let mut last = j;
            for &i in column.iter() {
                if i != last {
                    row_idx.push(i);
                    last = i;
                }
            }
            col_ptr.push(row_idx.len());
        }
        StiffnessPattern { col_ptr, row_idx }
    }

    /// The number of unknowns.
    pub fn dim(&self) -> usize {
        self.col_ptr.len().saturating_sub(1)
    }

    /// The slot of entry (`row`, `col`), row ≥ col.
    ///
    /// # Panics
    /// If the entry is not in the pattern (a caller's bug: the pattern is built from the same
    /// elements as the values).
    #[inline]
    fn slot(&self, row: usize, col: usize) -> usize {
        let lo = self.col_ptr[col];
        let column = &self.row_idx[lo..self.col_ptr[col + 1]];
        match column.binary_search(&row) {
            Ok(k) => lo + k,
            Err(_) => panic!("entry ({row}, {col}) is not in the stiffness pattern"),
        }
    }
}

/// The values of K̄ on its pattern as the terms add them: each entry summed in the order the
/// terms add to it, the diagonal apart until [`factor`](Self::factor) adds the ridge.
#[derive(Clone, Debug)]
pub struct StiffnessBuilder<'p> {
    pattern: &'p StiffnessPattern,
    values: Vec<f64>,
    diagonal: Vec<f64>,
}

impl<'p> StiffnessBuilder<'p> {
    /// K̄ = 0 on `pattern`.
    pub fn new(pattern: &'p StiffnessPattern) -> StiffnessBuilder<'p> {
        StiffnessBuilder {
            pattern,
            values: vec![0.0; pattern.row_idx.len()],
            diagonal: vec![0.0; pattern.dim()],
        }
    }

    /// Adds the spring c (e_a − e_b)(e_a − e_b)ᵀ.
    pub fn spring(&mut self, a: usize, b: usize, c: f64) {
        self.diagonal[a] += c;
        self.diagonal[b] += c;
        self.off_diagonal(a, b, -c);
    }

    /// Adds `value` at (a, b) and (b, a), a ≠ b: one entry of the lower triangle.
    fn off_diagonal(&mut self, a: usize, b: usize, value: f64) {
        let (row, col) = if a > b { (a, b) } else { (b, a) };
        let slot = self.pattern.slot(row, col);
        self.values[slot] += value;
    }

    /// Adds c on every diagonal entry.
    pub fn diagonal(&mut self, c: f64) {
        self.diagonal.iter_mut().for_each(|d| *d += c);
    }

    /// Adds c · ∇φ·∇φᵀ for the simplex `v` (a triangle or a tetrahedron) on `target`: the
    /// block of its barycentric gradients, whose lower-right k×k part is the inverse Gram matrix
    /// of its edges from v₀ and whose first row and column make every row sum to zero.
    pub fn simplex<P: Point, const K: usize>(&mut self, v: [usize; K], target: &[P], c: f64) {
        let Some(block) = barycentric_gram::<P, K>(v, target) else {
            return;
        };
        for a in 0..K {
            self.diagonal[v[a]] += c * block[a][a];
            for b in a + 1..K {
                // The block is symmetric: (a, b) and (b, a) are one entry of each triangle.
                self.off_diagonal(v[a], v[b], c * block[a][b]);
            }
        }
    }

    /// K̄'s mean diagonal entry before the ridge; NaN or ≤ 0 when no term added anything.
    fn mean_diagonal(&self) -> f64 {
        self.diagonal.iter().sum::<f64>() / self.diagonal.len().max(1) as f64
    }

    /// The values in the pattern's order with `ridge` added to the diagonal.
    fn into_values(mut self, ridge: f64) -> Vec<f64> {
        let col_ptr = &self.pattern.col_ptr;
        for (j, d) in self.diagonal.iter().enumerate() {
            // Each column's first entry is its diagonal.
            self.values[col_ptr[j]] = d + ridge;
        }
        self.values
    }

    /// Factorises K̄ (with the ridge) on `analysis`, the symbolic analysis of the pattern,
    /// running `beside` during the numeric factorisation; `None` when no term added anything
    /// (K̄ = 0: the shape term alone, whose curvature is left to the stepper's memory).
    pub fn factor<R: Send>(
        self,
        analysis: Analysis,
        beside: impl FnOnce() -> R + Send,
    ) -> (Result<Option<Stiffness>, SparseError>, R) {
        let mean = self.mean_diagonal();
        if mean.is_nan() || mean <= 0.0 {
            return (Ok(None), beside());
        }
        let ridge = RIDGE * mean;
        let (flat, r) = analysis.factor_flat_beside(self.into_values(ridge), beside);
        let stiffness = flat.map(|flat| {
            Some(Stiffness {
                flat,
                mean_diagonal: mean + ridge,
            })
        });
        (stiffness, r)
    }
}

/// K̄ on `pattern`: its symbolic analysis beside the terms' assembly (`assemble`), then the
/// numeric factorisation with `beside` (the caller's other work) running beside it.
fn build<R: Send>(
    pattern: &StiffnessPattern,
    assemble: impl FnOnce(&mut StiffnessBuilder<'_>) + Send,
    beside: impl FnOnce() -> R + Send,
) -> (Result<Option<Stiffness>, SparseError>, R) {
    let (analysis, builder) = rayon::join(
        || {
            SparseCholesky::analyse_lower(
                pattern.dim(),
                pattern.col_ptr.clone(),
                pattern.row_idx.clone(),
            )
        },
        || {
            let mut b = StiffnessBuilder::new(pattern);
            assemble(&mut b);
            b
        },
    );
    match analysis {
        Ok(analysis) => builder.factor(analysis, beside),
        Err(e) => (Err(e), beside()),
    }
}

/// Adds every edge's spring 2c/ℓₑ² with c = `weight` / |𝓔| (the edge term's curvature).
fn springs<P: Point>(b: &mut StiffnessBuilder, target: &[P], edges: &[[usize; 2]], weight: f64) {
    if weight == 0.0 || edges.is_empty() {
        return;
    }
    let c = weight / edges.len() as f64;
    for &[i, j] in edges {
        let l2 = (target[i] - target[j]).length_squared();
        if l2 > 0.0 {
            b.spring(i, j, 2.0 * c / l2);
        }
    }
}

/// Adds every simplex's block (2c/d) Gₖ with c = `weight` / (the number of simplices).
fn simplices<P: Point, const K: usize>(
    b: &mut StiffnessBuilder,
    target: &[P],
    elements: &[[usize; K]],
    weight: f64,
) {
    if weight == 0.0 || elements.is_empty() {
        return;
    }
    let c = weight / elements.len() as f64;
    for &v in elements {
        b.simplex::<P, K>(v, target, 2.0 * c / P::DIM as f64);
    }
}

/// K̄ of the plane's energy on the normalised target `target` with (positively oriented)
/// `triangles`.
pub fn plane(
    target: &[DVec2],
    triangles: &[Triangle],
    weights: Weights,
) -> Result<Option<Stiffness>, SparseError> {
    plane_beside(target, triangles, weights, || ()).0
}

/// [`plane`], running `beside` on the other core while K̄ is factorised.
pub fn plane_beside<R: Send>(
    target: &[DVec2],
    triangles: &[Triangle],
    weights: Weights,
    beside: impl FnOnce() -> R + Send,
) -> (Result<Option<Stiffness>, SparseError>, R) {
    let n = target.len();
    // Springs and triangles couple the same pairs: the mesh's edges, read off the triangles
    // (the pattern removes repeats), so that the edge list the springs need is made beside
    // the pattern's analysis rather than before it.
    let coupled = if weights.edge != 0.0 || weights.area != 0.0 {
        triangles
    } else {
        &[]
    };
    let sides = coupled
        .iter()
        .flat_map(|&[a, b, c]| [[a, b], [b, c], [c, a]]);
    let pattern = StiffnessPattern::from_pairs(n, sides);
    build(
        &pattern,
        |b| {
            springs(b, target, &unique_edges(triangles), weights.edge);
            simplices::<DVec2, 3>(b, target, triangles, weights.area);
            if n > 0 {
                b.diagonal(2.0 * weights.centroid / n as f64);
            }
        },
        beside,
    )
}

/// K̄ of the energy in space on the normalised extended target `target` (mesh vertices, then
/// ghosts) with the mesh's `faces` and their tetrisation.
pub fn space(
    target: &[DVec3],
    faces: &[Triangle],
    tets: &Tetrisation,
    weights: Weights,
) -> Result<Option<Stiffness>, SparseError> {
    space_beside(target, faces, tets, weights, || ()).0
}

/// [`space`], running `beside` on the other core while K̄ is factorised.
pub fn space_beside<R: Send>(
    target: &[DVec3],
    faces: &[Triangle],
    tets: &Tetrisation,
    weights: Weights,
    beside: impl FnOnce() -> R + Send,
) -> (Result<Option<Stiffness>, SparseError>, R) {
    let edges = tets.edges();
    let active = |w: f64, pairs: &[[usize; 2]]| if w != 0.0 { pairs.len() } else { 0 };
    let face_pairs: Vec<[usize; 2]> = faces
        .iter()
        .flat_map(|&[a, b, c]| [[a, b], [b, c], [c, a]])
        .collect();
    let tet_pairs: Vec<[usize; 2]> = tets
        .tets()
        .iter()
        .flat_map(|&[a, b, c, d]| [[a, b], [a, c], [a, d], [b, c], [b, d], [c, d]])
        .collect();
    let coupled = edges[..active(weights.edge, &edges)]
        .iter()
        .chain(&face_pairs[..active(weights.area, &face_pairs)])
        .chain(&tet_pairs[..active(weights.volume, &tet_pairs)])
        .copied();
    let pattern = StiffnessPattern::from_pairs(target.len(), coupled);
    build(
        &pattern,
        |b| {
            springs(b, target, &edges, weights.edge);
            simplices::<DVec3, 3>(b, target, faces, weights.area);
            simplices::<DVec3, 4>(b, target, tets.tets(), weights.volume);
            let n = tets.vertex_count();
            if n > 0 {
                b.diagonal(2.0 * weights.centroid / n as f64);
            }
        },
        beside,
    )
}

/// ∇φ_a · ∇φ_b for the barycentric coordinates φ of simplex `v` on `target` (K = 3: a
/// triangle in the plane or in space; K = 4: a tetrahedron), or `None` for a degenerate one.
#[allow(clippy::needless_range_loop)] // matrix entries by row and column read best indexed
fn barycentric_gram<P: Point, const K: usize>(
    v: [usize; K],
    target: &[P],
) -> Option<[[f64; K]; K]> {
    let edges: Vec<P> = (1..K).map(|a| target[v[a]] - target[v[0]]).collect();
    let gram = |a: usize, b: usize| edges[a].dot(edges[b]);
    let mut inner = [[0.0; 4]; 4];
    match K {
        3 => {
            let g = DMat2::from_cols_array(&[gram(0, 0), gram(0, 1), gram(1, 0), gram(1, 1)]);
            let det = g.determinant();
            if det.is_nan() || det == 0.0 {
                return None;
            }
            let inv = g.inverse();
            for a in 0..2 {
                for b in 0..2 {
                    inner[a][b] = inv.col(b)[a];
                }
            }
        }
        4 => {
            let g = DMat3::from_cols_array(&[
                gram(0, 0),
                gram(0, 1),
                gram(0, 2),
                gram(1, 0),
                gram(1, 1),
                gram(1, 2),
                gram(2, 0),
                gram(2, 1),
                gram(2, 2),
            ]);
            let det = g.determinant();
            if det.is_nan() || det == 0.0 {
                return None;
            }
            let inv = g.inverse();
            for a in 0..3 {
                for b in 0..3 {
                    inner[a][b] = inv.col(b)[a];
                }
            }
        }
        _ => return None,
    }
    let k = K - 1;
    let mut block = [[0.0; K]; K];
    for a in 0..k {
        for b in 0..k {
            block[a + 1][b + 1] = inner[a][b];
        }
    }
    for a in 1..K {
        let row: f64 = (1..K).map(|b| block[a][b]).sum();
        block[a][0] = -row;
        block[0][a] = -row;
    }
    block[0][0] = (1..K).map(|a| -block[a][0]).sum();
    block
        .iter()
        .flatten()
        .all(|x| x.is_finite())
        .then_some(block)
}

/// K̄ factorised: solves K r = v for the stepper, one coordinate at a time.
#[derive(Debug)]
pub struct Stiffness {
    flat: FlatFactor,
    mean_diagonal: f64,
}

impl Stiffness {
    /// The number of unknowns.
    pub fn len(&self) -> usize {
        self.flat.dim()
    }

    /// True for an empty matrix.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// K̄'s mean diagonal entry (ridge included): its scale.
    pub fn mean_diagonal(&self) -> f64 {
        self.mean_diagonal
    }

    /// Overwrites `v` with K⁻¹v: each coordinate's column solved on its own (in parallel, each
    /// solve sequential and so bit-identical whatever the thread count).
    pub fn solve<P: Point>(&self, v: &mut [P], scratch: &mut Vec<P>) {
        self.flat.solve_points(v, scratch);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{DVec2, DVec3};

    #[test]
    fn a_pattern_holds_each_pair_once_below_its_diagonal() {
        // Pairs in either order, repeated, with a self-pair (skipped): columns list their
        // diagonal, then their rows below in increasing order, each once.
        let pairs = [[2, 0], [0, 2], [1, 3], [3, 0], [1, 1], [0, 1], [3, 1]];
        let p = StiffnessPattern::from_pairs(4, pairs.iter().copied());
        assert_eq!(p.col_ptr, vec![0, 4, 6, 7, 8]);
        assert_eq!(p.row_idx, vec![0, 1, 2, 3, 1, 3, 2, 3]);
        assert_eq!(p.dim(), 4);
        assert_eq!(p.slot(3, 1), 5);
        // The factor of the builder's matrix solves K r = v for K assembled densely here.
        let q = [DVec2::ZERO, DVec2::X, DVec2::Y, DVec2::ONE];
        let k = build(
            &p,
            |b| {
                b.spring(2, 0, 1.5);
                b.simplex::<DVec2, 3>([0, 1, 3], &q, 0.5);
                b.diagonal(0.25);
            },
            || (),
        )
        .0
        .expect("definite")
        .expect("a stiffness");
        let g = barycentric_gram::<DVec2, 3>([0, 1, 3], &q).expect("a triangle");
        let mut dense = [[0.0; 4]; 4];
        for (a, b, c) in [(0, 0, 1.5), (2, 2, 1.5), (0, 2, -1.5), (2, 0, -1.5)] {
            dense[a][b] += c;
        }
        for (a, &va) in [0, 1, 3].iter().enumerate() {
            for (b, &vb) in [0, 1, 3].iter().enumerate() {
                dense[va][vb] += 0.5 * g[a][b];
            }
        }
        let ridge = RIDGE * k.mean_diagonal() / (1.0 + RIDGE);
        for (i, row) in dense.iter_mut().enumerate() {
            row[i] += 0.25 + ridge;
        }
        let v: Vec<DVec2> = (0..4).map(|i| DVec2::new(i as f64 - 1.0, 0.5)).collect();
        let mut r = v.clone();
        k.solve(&mut r, &mut Vec::new());
        for i in 0..4 {
            let kr: DVec2 = (0..4).map(|j| r[j] * dense[i][j]).sum();
            assert!((kr - v[i]).length() < 1e-5, "{i}: {kr} vs {}", v[i]);
        }
        assert_eq!(k.len(), 4);
    }

    #[test]
    fn a_simplex_block_is_its_barycentric_gradients() {
        // The right triangle (0,0), (2,0), (0,1): ∇φ₁ = (1/2, 0), ∇φ₂ = (0, 1), ∇φ₀ = (−1/2, −1).
        let q = [DVec2::ZERO, DVec2::new(2.0, 0.0), DVec2::new(0.0, 1.0)];
        let g = barycentric_gram::<DVec2, 3>([0, 1, 2], &q).expect("a triangle");
        let grads = [
            DVec2::new(-0.5, -1.0),
            DVec2::new(0.5, 0.0),
            DVec2::new(0.0, 1.0),
        ];
        for a in 0..3 {
            for b in 0..3 {
                assert!((g[a][b] - grads[a].dot(grads[b])).abs() < 1e-15, "{a}{b}");
            }
        }
        // A tetrahedron: the barycentric gradients of the unit corner tetrahedron.
        let t = [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z];
        let g = barycentric_gram::<DVec3, 4>([0, 1, 2, 3], &t).expect("a tetrahedron");
        let grads = [DVec3::splat(-1.0), DVec3::X, DVec3::Y, DVec3::Z];
        for a in 0..4 {
            for b in 0..4 {
                assert!((g[a][b] - grads[a].dot(grads[b])).abs() < 1e-15, "{a}{b}");
            }
        }
        // A triangle in space: the gradients lie in its plane.
        let s = [
            DVec3::ZERO,
            DVec3::new(2.0, 0.0, 0.0),
            DVec3::new(0.0, 0.0, 1.0),
        ];
        let g = barycentric_gram::<DVec3, 3>([0, 1, 2], &s).expect("a face");
        assert!((g[1][1] - 0.25).abs() < 1e-15 && (g[2][2] - 1.0).abs() < 1e-15);
        assert!(barycentric_gram::<DVec2, 3>([0, 1, 2], &[DVec2::ZERO; 3]).is_none());
    }

    #[test]
    fn solving_inverts_the_matrix_per_coordinate() {
        // A chain of springs plus a diagonal: K̄ is tridiagonal; K r = v checked by multiplying.
        let n = 50;
        let pattern = StiffnessPattern::from_pairs(n, (0..n - 1).map(|i| [i + 1, i]));
        let k = build(
            &pattern,
            |b| {
                for i in 0..n - 1 {
                    b.spring(i, i + 1, 1.0 + i as f64 * 0.1);
                }
                b.diagonal(0.01);
            },
            || (),
        )
        .0
        .expect("definite")
        .expect("not empty");
        let v: Vec<DVec2> = (0..n)
            .map(|i| DVec2::new((i as f64).sin(), (i as f64 * 0.3).cos()))
            .collect();
        let mut r = v.clone();
        k.solve(&mut r, &mut Vec::new());
        let ridge = RIDGE * k.mean_diagonal() / (1.0 + RIDGE);
        for i in 0..n {
            let c = |j: usize| 1.0 + j as f64 * 0.1;
            let mut kr = r[i] * (0.01 + ridge);
            if i > 0 {
                kr += (r[i] - r[i - 1]) * c(i - 1);
            }
            if i + 1 < n {
                kr += (r[i] - r[i + 1]) * c(i);
            }
            // The factor is stored in f32 (a preconditioner needs no more): 1e-6 relative.
            assert!((kr - v[i]).length() < 1e-5, "{i}: {kr} vs {}", v[i]);
        }
    }

    #[test]
    fn rows_sum_to_the_diagonal_part() {
        // Springs and simplices leave constants in K̄'s null space: K̄ 1 = (diagonal + ridge) 1.
        let q = [
            DVec2::ZERO,
            DVec2::new(1.0, 0.1),
            DVec2::new(0.2, 1.0),
            DVec2::new(1.3, 1.2),
        ];
        let pairs = [[0, 1], [1, 2], [2, 0], [1, 3], [3, 2], [0, 3]];
        let pattern = StiffnessPattern::from_pairs(4, pairs.iter().copied());
        let mut b = StiffnessBuilder::new(&pattern);
        b.simplex::<DVec2, 3>([0, 1, 2], &q, 0.7);
        b.simplex::<DVec2, 3>([1, 3, 2], &q, 1.3);
        b.spring(0, 3, 2.0);
        let mut sums = b.diagonal.clone();
        for j in 0..4 {
            for k in pattern.col_ptr[j] + 1..pattern.col_ptr[j + 1] {
                sums[pattern.row_idx[k]] += b.values[k];
                sums[j] += b.values[k];
            }
        }
        assert!(sums.iter().all(|s| s.abs() < 1e-12), "{sums:?}");
    }
}
