//! The distance-from-centroid term (conventions §4): E_centroid = (1/n) Σᵢ (‖xᵢ − mean(X)‖ − rᵢ)²,
//! rᵢ = ‖q̃ᵢ‖ the target's distances from its centroid.
//!
//! Gradient: with dᵢ = xᵢ − mean(X) and gᵢ = (2/n)(‖dᵢ‖ − rᵢ) dᵢ/‖dᵢ‖ (0 when dᵢ = 0),
//! ∂E/∂xⱼ = gⱼ − (1/n) Σᵢ gᵢ (the second part from the mean's dependence on every xⱼ).
//!
//! A vertex at the centroid (‖dᵢ‖ = 0, e.g. the middle of a straight bar) with rᵢ > 0 sits on
//! a cone point of the term, where dᵢ/‖dᵢ‖ would be rounding noise: below
//! [`CentroidTerm::AT_CENTROID`] (normalised units) its direction is taken as 0, a member of
//! the generalised gradient, so the result is reproducible and the same in every evaluation.

use glam::DVec2;

use crate::math::geometry::centroid;

/// E_centroid for one target.
#[derive(Clone, Debug)]
pub struct CentroidTerm {
    /// rᵢ.
    pub(super) radii: Vec<f64>,
}

impl CentroidTerm {
    /// Distances from the centroid below this count as at the centroid.
    pub const AT_CENTROID: f64 = 1e-9;

    /// Records rᵢ for the target.
    pub fn new(target: &[DVec2]) -> CentroidTerm {
        let c = centroid(target);
        CentroidTerm {
            radii: target.iter().map(|q| (*q - c).length()).collect(),
        }
    }

    /// Vertex `i`'s squared residual (‖d‖ − rᵢ)² and its unscaled direction (‖d‖ − rᵢ) d/‖d‖,
    /// for d = xᵢ − mean(X).
    #[inline(always)]
    pub fn element(&self, i: usize, d: DVec2) -> (f64, DVec2) {
        let len = d.length();
        let res = len - self.radii[i];
        let dir = if len > Self::AT_CENTROID {
            d * (res / len)
        } else {
            DVec2::ZERO
        };
        (res * res, dir)
    }

    /// E_centroid(X).
    pub fn value(&self, x: &[DVec2]) -> f64 {
        let c = centroid(x);
        let sum: f64 = x
            .iter()
            .enumerate()
            .map(|(i, p)| self.element(i, *p - c).0)
            .sum();
        sum / x.len() as f64
    }

    /// ∇E_centroid(X) (the reference implementation).
    pub fn gradient(&self, x: &[DVec2]) -> Vec<DVec2> {
        let n = x.len() as f64;
        let c = centroid(x);
        let g: Vec<DVec2> = x
            .iter()
            .enumerate()
            .map(|(i, p)| self.element(i, *p - c).1 * (2.0 / n))
            .collect();
        let mean = g.iter().copied().sum::<DVec2>() / n;
        g.iter().map(|gi| *gi - mean).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::method::energy::testing::{gradient_error, mesh};

    #[test]
    fn gradient_matches_finite_differences() {
        let (target, x, _) = mesh();
        let term = CentroidTerm::new(&target);
        let grad = term.gradient(&x);
        assert!(gradient_error(&x, &grad, |y| term.value(y)) < 1e-6);
    }

    #[test]
    fn uniform_scaling_gives_a_known_value() {
        let (target, _, _) = mesh();
        let term = CentroidTerm::new(&target);
        // Scaling about the centroid by 1.5 makes every residual 0.5 rᵢ; the target is
        // normalised (mean rᵢ² = 1), so E = 0.25.
        let c = centroid(&target);
        let x: Vec<DVec2> = target.iter().map(|q| c + (*q - c) * 1.5).collect();
        assert!((term.value(&x) - 0.25).abs() < 1e-12);
    }
}
