//! The edge-length term (conventions §4): E_edge = (1/|𝓔|) Σₑ ((‖x_a − x_b‖ − ℓₑ) / ℓₑ)², over the
//! unique edges 𝓔 of the triangles, ℓₑ the target length.
//!
//! Gradient: ∂E/∂x_a = (2/|𝓔|) (‖d‖ − ℓ)/ℓ² · d/‖d‖ with d = x_a − x_b, and −that for x_b
//! (taken as 0 for a zero-length edge, where the term is not differentiable).
//!
//! In space the same formula runs over the unique edges 𝓔 of the tetrahedra: the mesh's own
//! edges and the edges from each ghost to the corners of its tetrahedra. The ghost edges hold
//! each ghost where its tetrahedron wants it (the volume term alone would let it slide
//! parallel to its face).

use std::marker::PhantomData;

use glam::{DVec2, DVec3};

use crate::math::dim::Triangle;
use crate::math::dim::{Dim, Plane, Space};
use crate::mesh::topology::unique_edges;

/// E_edge for one target.
#[derive(Clone, Debug)]
pub struct EdgeTerm<D: Dim = Plane> {
    /// The unique edges (a, b).
    pub(super) edges: Vec<[u32; 2]>,
    /// 1/ℓₑ.
    inv_lengths: Vec<f64>,
    /// The dimension (plane or space).
    dim: PhantomData<D>,
}

impl EdgeTerm<Plane> {
    /// Collects the unique edges and their target lengths.
    pub fn new(target: &[DVec2], triangles: &[Triangle]) -> EdgeTerm<Plane> {
        let edges: Vec<[u32; 2]> = unique_edges(triangles)
            .into_iter()
            .map(|[a, b]| [a as u32, b as u32])
            .collect();
        let inv_lengths = edges
            .iter()
            .map(|&[a, b]| 1.0 / (target[a as usize] - target[b as usize]).length())
            .collect();
        EdgeTerm {
            edges,
            inv_lengths,
            dim: PhantomData,
        }
    }

    /// The number of edges |𝓔|.
    pub fn len(&self) -> usize {
        self.edges.len()
    }

    /// True when there are no edges.
    pub fn is_empty(&self) -> bool {
        self.edges.is_empty()
    }

    /// Edge `e`'s vertices, its squared relative error and ∂(error²)/∂x_a (x_b gets minus it).
    #[inline(always)]
    pub fn element(&self, e: usize, x: &[DVec2]) -> (usize, usize, f64, DVec2) {
        let [a, b] = self.edges[e];
        let (a, b) = (a as usize, b as usize);
        let inv = self.inv_lengths[e];
        let d = x[a] - x[b];
        let len = d.length();
        let rel = len * inv - 1.0;
        let g = if len > 0.0 {
            d * (2.0 * rel * inv / len)
        } else {
            DVec2::ZERO
        };
        (a, b, rel * rel, g)
    }

    /// E_edge(X).
    pub fn value(&self, x: &[DVec2]) -> f64 {
        super::element_mean(self.len(), |e| self.element(e, x).2)
    }

    /// ∇E_edge(X) (the reference implementation).
    pub fn gradient(&self, x: &[DVec2]) -> Vec<DVec2> {
        super::element_mean_gradient(x.len(), self.len(), |e| {
            let (a, b, _, g) = self.element(e, x);
            ([a, b], [g, -g])
        })
    }
}

impl EdgeTerm<Space> {
    /// Records the edges `edges` (pairs of indices into the extended target) and their target
    /// lengths (expected > 0).
    pub fn new(target: &[DVec3], edges: &[[usize; 2]]) -> EdgeTerm<Space> {
        EdgeTerm {
            edges: edges.iter().map(|e| e.map(|i| i as u32)).collect(),
            inv_lengths: edges
                .iter()
                .map(|&[a, b]| 1.0 / (target[a] - target[b]).length())
                .collect(),
            dim: PhantomData,
        }
    }

    /// The number of edges |𝓔|.
    pub fn len(&self) -> usize {
        self.edges.len()
    }

    /// True when there are no edges.
    pub fn is_empty(&self) -> bool {
        self.edges.is_empty()
    }

    /// Edge `e`'s vertices, its squared relative error and ∂(error²)/∂x_a (x_b gets minus it).
    #[inline(always)]
    pub fn element(&self, e: usize, x: &[DVec3]) -> ([usize; 2], f64, DVec3) {
        let [a, b] = self.edges[e].map(|i| i as usize);
        let inv = self.inv_lengths[e];
        let d = x[a] - x[b];
        let len = d.length();
        let rel = len * inv - 1.0;
        let g = if len > 0.0 {
            d * (2.0 * rel * inv / len)
        } else {
            DVec3::ZERO
        };
        ([a, b], rel * rel, g)
    }

    /// E_edge(X).
    pub fn value(&self, x: &[DVec3]) -> f64 {
        super::element_mean(self.len(), |e| self.element(e, x).1)
    }

    /// ∇E_edge(X) (the reference implementation).
    pub fn gradient(&self, x: &[DVec3]) -> Vec<DVec3> {
        super::element_mean_gradient(x.len(), self.len(), |e| {
            let (ab, _, g) = self.element(e, x);
            (ab, [g, -g])
        })
    }
}

#[cfg(test)]
mod plane_tests {
    use super::*;
    use crate::method::energy::testing::{gradient_error, mesh};

    #[test]
    fn gradient_matches_finite_differences() {
        let (target, x, triangles) = mesh();
        let term = EdgeTerm::<Plane>::new(&target, &triangles);
        let grad = term.gradient(&x);
        assert!(gradient_error(&x, &grad, |y| term.value(y)) < 1e-6);
    }

    #[test]
    fn value_of_a_uniform_stretch_is_known() {
        let (target, _, triangles) = mesh();
        let term = EdgeTerm::<Plane>::new(&target, &triangles);
        // Every edge 30% longer: each relative error is 0.3.
        let x: Vec<DVec2> = target.iter().map(|q| *q * 1.3).collect();
        assert!((term.value(&x) - 0.09).abs() < 1e-12);
        // a 3×4 vertex grid has 3·3 + 2·4 + 6 diagonals = 23 edges
        assert_eq!(term.len(), 23);
    }
}

#[cfg(test)]
mod space_tests {
    use super::*;
    use crate::method::energy::testing::{gradient_error, mesh3 as mesh};

    #[test]
    fn gradient_matches_finite_differences() {
        let m = mesh();
        let term = EdgeTerm::<Space>::new(&m.target, &m.edges);
        let grad = term.gradient(&m.x);
        let err = gradient_error(&m.x, &grad, |y| term.value(y));
        assert!(err < 1e-6, "{err}");
    }

    #[test]
    fn value_of_a_uniform_stretch_is_known() {
        let m = mesh();
        let term = EdgeTerm::<Space>::new(&m.target, &m.edges);
        // Every edge 30% longer: each relative error is 0.3.
        let x: Vec<DVec3> = m.target.iter().map(|q| *q * 1.3).collect();
        assert!((term.value(&x) - 0.09).abs() < 1e-12);
    }
}
