//! The edge-length term (SPEC §4): E_edge = (1/|𝓔|) Σₑ ((‖x_a − x_b‖ − ℓₑ) / ℓₑ)², over the
//! unique edges 𝓔 of the triangles, ℓₑ the target length.
//!
//! Gradient: ∂E/∂x_a = (2/|𝓔|) (‖d‖ − ℓ)/ℓ² · d/‖d‖ with d = x_a − x_b, and −that for x_b
//! (taken as 0 for a zero-length edge, where the term is not differentiable).

use glam::DVec2;

use super::Incidence;
use crate::pair::Triangle;
use crate::parallel::sum_element_chunks;
use crate::topology::unique_edges;

/// E_edge for one target.
#[derive(Clone, Debug)]
pub struct EdgeTerm {
    edges: Vec<[usize; 2]>,
    lengths: Vec<f64>,
    incidence: Incidence,
    slots: Vec<DVec2>,
}

impl EdgeTerm {
    /// Collects the unique edges and their target lengths.
    pub fn new(target: &[DVec2], triangles: &[Triangle]) -> EdgeTerm {
        let edges = unique_edges(triangles);
        let lengths = edges
            .iter()
            .map(|&[a, b]| (target[a] - target[b]).length())
            .collect();
        let owners: Vec<usize> = edges.iter().flatten().copied().collect();
        EdgeTerm {
            incidence: Incidence::new(target.len(), &owners),
            slots: vec![DVec2::ZERO; 2 * edges.len()],
            edges,
            lengths,
        }
    }

    /// E_edge(X).
    pub fn value(&self, x: &[DVec2]) -> f64 {
        let sum = crate::parallel::sum_chunks(self.edges.len(), |r| {
            r.map(|e| {
                let [a, b] = self.edges[e];
                let rel = ((x[a] - x[b]).length() - self.lengths[e]) / self.lengths[e];
                rel * rel
            })
            .sum::<f64>()
        });
        sum / self.edges.len() as f64
    }

    /// Adds `weight · ∇E_edge(X)` to `out` and returns E_edge(X).
    pub fn add_gradient(&mut self, x: &[DVec2], weight: f64, out: &mut [DVec2]) -> f64 {
        let (edges, lengths) = (&self.edges, &self.lengths);
        let sum = sum_element_chunks(edges.len(), 2, &mut self.slots, |range, slots| {
            let mut sum = 0.0;
            for (k, e) in range.enumerate() {
                let [a, b] = edges[e];
                let d = x[a] - x[b];
                let len = d.length();
                let l = lengths[e];
                let rel = (len - l) / l;
                sum += rel * rel;
                let g = if len > 0.0 {
                    d * (2.0 * rel / (l * len))
                } else {
                    DVec2::ZERO
                };
                slots[2 * k] = g;
                slots[2 * k + 1] = -g;
            }
            sum
        });
        let scale = 1.0 / edges.len() as f64;
        self.incidence.gather(&self.slots, weight * scale, out);
        sum / self.edges.len() as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::energy::testing::{gradient_error, mesh};

    #[test]
    fn gradient_matches_finite_differences() {
        let (target, x, triangles) = mesh();
        let mut term = EdgeTerm::new(&target, &triangles);
        let mut grad = vec![DVec2::ZERO; x.len()];
        let value = term.add_gradient(&x, 1.0, &mut grad);
        assert!((value - term.value(&x)).abs() < 1e-15);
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
        assert_eq!(unique_edges(&triangles).len(), 23);
    }
}
