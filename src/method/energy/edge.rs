//! The edge-length term (conventions §4): E_edge = (1/|𝓔|) Σₑ ((‖x_a − x_b‖ − ℓₑ) / ℓₑ)², over the
//! unique edges 𝓔 of the triangles, ℓₑ the target length.
//!
//! Gradient: ∂E/∂x_a = (2/|𝓔|) (‖d‖ − ℓ)/ℓ² · d/‖d‖ with d = x_a − x_b, and −that for x_b
//! (taken as 0 for a zero-length edge, where the term is not differentiable).

use glam::DVec2;

use crate::mesh::pair::Triangle;
use crate::mesh::topology::unique_edges;

/// E_edge for one target.
#[derive(Clone, Debug)]
pub struct EdgeTerm {
    /// The unique edges (a, b).
    pub(super) edges: Vec<[u32; 2]>,
    /// 1/ℓₑ.
    inv_lengths: Vec<f64>,
}

impl EdgeTerm {
    /// Collects the unique edges and their target lengths.
    pub fn new(target: &[DVec2], triangles: &[Triangle]) -> EdgeTerm {
        let edges: Vec<[u32; 2]> = unique_edges(triangles)
            .into_iter()
            .map(|[a, b]| [a as u32, b as u32])
            .collect();
        let inv_lengths = edges
            .iter()
            .map(|&[a, b]| 1.0 / (target[a as usize] - target[b as usize]).length())
            .collect();
        EdgeTerm { edges, inv_lengths }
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
        crate::method::energy::element_mean(self.len(), |e| self.element(e, x).2)
    }

    /// ∇E_edge(X) (the reference implementation).
    pub fn gradient(&self, x: &[DVec2]) -> Vec<DVec2> {
        crate::method::energy::element_mean_gradient(x.len(), self.len(), |e| {
            let (a, b, _, g) = self.element(e, x);
            ([a, b], [g, -g])
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::method::energy::testing::{gradient_error, mesh};

    #[test]
    fn gradient_matches_finite_differences() {
        let (target, x, triangles) = mesh();
        let term = EdgeTerm::new(&target, &triangles);
        let grad = term.gradient(&x);
        assert!(gradient_error(&x, &grad, |y| term.value(y)) < 1e-6);
    }

    #[test]
    fn value_of_a_uniform_stretch_is_known() {
        let (target, _, triangles) = mesh();
        let term = EdgeTerm::new(&target, &triangles);
        // Every edge 30% longer: each relative error is 0.3.
        let x: Vec<DVec2> = target.iter().map(|q| *q * 1.3).collect();
        assert!((term.value(&x) - 0.09).abs() < 1e-12);
        // a 3×4 vertex grid has 3·3 + 2·4 + 6 diagonals = 23 edges
        assert_eq!(term.len(), 23);
    }
}
