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
use crate::math::sparse::{FlatFactor, SparseCholesky, SparseError};
use crate::mesh::tetrise::Tetrisation;
use crate::mesh::topology::unique_edges;

use super::weights::Weights;

/// The ridge added to K̄'s diagonal, relative to its mean diagonal.
pub const RIDGE: f64 = 1e-9;

/// The entries of K̄ as the terms add them: the off-diagonal ones of its lower triangle as
/// (row, column, value) with row > column (duplicates summed when factorising), and the
/// diagonal.
#[derive(Clone, Debug, Default)]
pub struct StiffnessBuilder {
    n: usize,
    lower: Vec<(u32, u32, f64)>,
    diagonal: Vec<f64>,
}

impl StiffnessBuilder {
    /// An empty K̄ for `n` unknowns.
    pub fn new(n: usize) -> StiffnessBuilder {
        StiffnessBuilder {
            n,
            lower: Vec::new(),
            diagonal: vec![0.0; n],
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
        self.lower.push((row as u32, col as u32, value));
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

    /// Factorises K̄ (with the ridge); `None` when no term added anything (K̄ = 0: the shape
    /// term alone, whose curvature is left to the stepper's memory).
    pub fn factor(self) -> Result<Option<Stiffness>, SparseError> {
        let mean = self.diagonal.iter().sum::<f64>() / self.n.max(1) as f64;
        if mean.is_nan() || mean <= 0.0 {
            return Ok(None);
        }
        let ridge = RIDGE * mean;
        let (col_ptr, row_idx, values) = self.compressed(ridge);
        let factor = SparseCholesky::factor_lower(self.n, col_ptr, row_idx, values)?;
        Ok(Some(Stiffness {
            flat: factor.flat(),
            mean_diagonal: mean + ridge,
        }))
    }
}

impl StiffnessBuilder {
    /// K̄'s lower triangle in compressed columns, `ridge` added to the diagonal: each column
    /// holds its diagonal, then its rows in increasing order, duplicates summed in the order
    /// the terms added them (a counting sort by column, then a sort of each short column).
    fn compressed(&self, ridge: f64) -> (Vec<usize>, Vec<usize>, Vec<f64>) {
        let n = self.n;
        let mut start = vec![0usize; n + 1];
        for &(_, col, _) in &self.lower {
            start[col as usize + 1] += 1;
        }
        for j in 0..n {
            start[j + 1] += start[j];
        }
        // Entries grouped by column, in the order added (stable).
        let mut grouped = vec![(0u32, 0.0f64); self.lower.len()];
        let mut next = start.clone();
        for &(row, col, value) in &self.lower {
            let slot = &mut next[col as usize];
            grouped[*slot] = (row, value);
            *slot += 1;
        }
        let mut col_ptr = Vec::with_capacity(n + 1);
        let mut row_idx = Vec::with_capacity(n + self.lower.len() / 2);
        let mut values = Vec::with_capacity(n + self.lower.len() / 2);
        col_ptr.push(0);
        for j in 0..n {
            row_idx.push(j);
            values.push(self.diagonal[j] + ridge);
            let column = &mut grouped[start[j]..start[j + 1]];
            // Stable: equal rows keep the order they were added in, so the sums are fixed.
            column.sort_by_key(|&(row, _)| row);
            for &(row, value) in column.iter() {
                let row = row as usize;
                if row_idx.last() == Some(&row) {
                    if let Some(last) = values.last_mut() {
                        *last += value;
                    }
                } else {
                    row_idx.push(row);
                    values.push(value);
                }
            }
            col_ptr.push(row_idx.len());
        }
        (col_ptr, row_idx, values)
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
    let n = target.len();
    let mut b = StiffnessBuilder::new(n);
    springs(&mut b, target, &unique_edges(triangles), weights.edge);
    simplices::<DVec2, 3>(&mut b, target, triangles, weights.area);
    if n > 0 {
        b.diagonal(2.0 * weights.centroid / n as f64);
    }
    b.factor()
}

/// K̄ of the energy in space on the normalised extended target `target` (mesh vertices, then
/// ghosts) with the mesh's `faces` and their tetrisation.
pub fn space(
    target: &[DVec3],
    faces: &[Triangle],
    tets: &Tetrisation,
    weights: Weights,
) -> Result<Option<Stiffness>, SparseError> {
    let mut b = StiffnessBuilder::new(target.len());
    springs(&mut b, target, &tets.edges(), weights.edge);
    simplices::<DVec3, 3>(&mut b, target, faces, weights.area);
    simplices::<DVec3, 4>(&mut b, target, tets.tets(), weights.volume);
    let n = tets.vertex_count();
    if n > 0 {
        b.diagonal(2.0 * weights.centroid / n as f64);
    }
    b.factor()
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
        let mut b = StiffnessBuilder::new(n);
        for i in 0..n - 1 {
            b.spring(i, i + 1, 1.0 + i as f64 * 0.1);
        }
        b.diagonal(0.01);
        let k = b.factor().expect("definite").expect("not empty");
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
        let mut b = StiffnessBuilder::new(4);
        b.simplex::<DVec2, 3>([0, 1, 2], &q, 0.7);
        b.simplex::<DVec2, 3>([1, 3, 2], &q, 1.3);
        b.spring(0, 3, 2.0);
        let mut sums = b.diagonal.clone();
        for &(i, j, v) in &b.lower {
            sums[i as usize] += v;
            sums[j as usize] += v;
        }
        assert!(sums.iter().all(|s| s.abs() < 1e-12), "{sums:?}");
    }
}
