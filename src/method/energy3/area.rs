//! The 3D face-area term: E_area = (1/m) Σₖ ((aₖ(X) − aₖ(Q)) / aₖ(Q))², over the mesh's m faces,
//! with UNSIGNED areas aₖ = ½‖nₖ‖, nₖ = (x_j − x_i) × (x_l − x_i): a face in space has no
//! orientation of its own (the signed volume term guards against inversion instead).
//!
//! Gradient: with n̂ = n/‖n‖, u = x_j − x_i, v = x_l − x_i:
//! ∂a/∂x_j = ½ v × n̂, ∂a/∂x_l = ½ n̂ × u, ∂a/∂x_i = −(∂a/∂x_j + ∂a/∂x_l) (0 for a
//! zero-area face, where a is not differentiable); each scaled by (2/m)(aₖ − aₖ(Q))/aₖ(Q)².

use glam::DVec3;

use crate::math::point::Point;
use crate::mesh::pair::Triangle;

/// E_area for one target.
#[derive(Clone, Debug)]
pub struct AreaTerm3 {
    /// The faces (i, j, l).
    pub(super) faces: Vec<[u32; 3]>,
    /// 1/aₖ(Q).
    inv_areas: Vec<f64>,
}

impl AreaTerm3 {
    /// Records the target's face areas (expected > 0: the pair rejects degenerate faces).
    pub fn new(target: &[DVec3], faces: &[Triangle]) -> AreaTerm3 {
        AreaTerm3 {
            faces: faces.iter().map(|t| t.map(|i| i as u32)).collect(),
            inv_areas: faces
                .iter()
                .map(|&t| 1.0 / DVec3::triangle_area(target, t))
                .collect(),
        }
    }

    /// The number of faces m.
    pub fn len(&self) -> usize {
        self.faces.len()
    }

    /// True when there are no faces.
    pub fn is_empty(&self) -> bool {
        self.faces.is_empty()
    }

    /// Face `k`'s vertices, its squared relative error and that error²'s gradient with respect
    /// to each of its three vertices.
    #[inline(always)]
    pub fn element(&self, k: usize, x: &[DVec3]) -> ([usize; 3], f64, [DVec3; 3]) {
        let t = self.faces[k].map(|i| i as usize);
        let inv = self.inv_areas[k];
        let (u, v) = (x[t[1]] - x[t[0]], x[t[2]] - x[t[0]]);
        let n = u.cross(v);
        let len = n.length();
        let rel = 0.5 * len * inv - 1.0;
        if len == 0.0 {
            return (t, rel * rel, [DVec3::ZERO; 3]);
        }
        // d(rel²)/da = 2 rel / a₀, times da/dx (whose ½ cancels the 2), over ‖n‖ for n̂.
        let nc = n * (rel * inv / len);
        let gj = v.cross(nc);
        let gl = nc.cross(u);
        (t, rel * rel, [-(gj + gl), gj, gl])
    }

    /// E_area(X).
    pub fn value(&self, x: &[DVec3]) -> f64 {
        crate::method::energy::element_mean(self.len(), |k| self.element(k, x).1)
    }

    /// ∇E_area(X) (the reference implementation).
    pub fn gradient(&self, x: &[DVec3]) -> Vec<DVec3> {
        crate::method::energy::element_mean_gradient(x.len(), self.len(), |k| {
            let (t, _, g) = self.element(k, x);
            (t, g)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::method::energy3::testing::{gradient_error, mesh};

    #[test]
    fn gradient_matches_finite_differences() {
        let m = mesh();
        let term = AreaTerm3::new(&m.target, &m.faces);
        let grad = term.gradient(&m.x);
        let err = gradient_error(&m.x, &grad, |y| term.value(y));
        assert!(err < 1e-6, "{err}");
    }

    #[test]
    fn areas_are_unsigned_and_scale_quadratically() {
        let m = mesh();
        let term = AreaTerm3::new(&m.target, &m.faces);
        // A mirror image keeps every unsigned area; doubling quadruples them (error 3, squared 9).
        let mirrored: Vec<DVec3> = m
            .target
            .iter()
            .map(|q| *q * DVec3::new(-1.0, 1.0, 1.0))
            .collect();
        assert!(term.value(&mirrored) < 1e-24);
        let doubled: Vec<DVec3> = m.target.iter().map(|q| *q * 2.0).collect();
        assert!((term.value(&doubled) - 9.0).abs() < 1e-12);
    }
}
