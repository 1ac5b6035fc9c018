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
//!
//! In space the term, E_centroid = (1/n) Σᵢ (‖xᵢ − mean(X)‖ − rᵢ)² over the
//! mesh's own n vertices (ghosts excluded: they are an artefact of tetrisation, and the mesh's
//! centroid is the one a viewer sees), rᵢ = ‖qᵢ − mean(Q)‖.
//!
//! Gradient: with dᵢ = xᵢ − mean(X) and gᵢ = (2/n)(‖dᵢ‖ − rᵢ) dᵢ/‖dᵢ‖ (0 when ‖dᵢ‖ is below
//! `CentroidTerm::<Space>::AT_CENTROID`, a member of the generalised gradient at the cone point),
//! ∂E/∂xⱼ = gⱼ − (1/n) Σᵢ gᵢ for the mesh's vertices, 0 for the ghosts.

use std::marker::PhantomData;

use glam::{DVec2, DVec3};

use crate::math::dim::{Dim, Plane, Space};
use crate::math::geometry::centroid;

/// E_centroid for one target.
#[derive(Clone, Debug)]
pub struct CentroidTerm<D: Dim = Plane> {
    /// rᵢ.
    pub(super) radii: Vec<f64>,
    /// The dimension (plane or space).
    dim: PhantomData<D>,
}

impl CentroidTerm<Plane> {
    /// Distances from the centroid below this count as at the centroid.
    pub const AT_CENTROID: f64 = 1e-9;

    /// Records rᵢ for the target.
    pub fn new(target: &[DVec2]) -> CentroidTerm<Plane> {
        let c = centroid(target);
        CentroidTerm {
            radii: target.iter().map(|q| (*q - c).length()).collect(),
            dim: PhantomData,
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

impl CentroidTerm<Space> {
    /// Distances from the centroid below this count as at the centroid.
    pub const AT_CENTROID: f64 = 1e-9;

    /// Records rᵢ for the target's mesh vertices (`target` without ghosts).
    pub fn new(target: &[DVec3]) -> CentroidTerm<Space> {
        let c = centroid(target);
        CentroidTerm {
            radii: target.iter().map(|q| (*q - c).length()).collect(),
            dim: PhantomData,
        }
    }

    /// The number n of mesh vertices.
    pub fn len(&self) -> usize {
        self.radii.len()
    }

    /// True when there are no vertices.
    pub fn is_empty(&self) -> bool {
        self.radii.is_empty()
    }

    /// Vertex `i`'s squared residual (‖d‖ − rᵢ)² and its unscaled direction (‖d‖ − rᵢ) d/‖d‖,
    /// for d = xᵢ − mean(X).
    #[inline(always)]
    pub fn element(&self, i: usize, d: DVec3) -> (f64, DVec3) {
        let len = d.length();
        let res = len - self.radii[i];
        let dir = if len > Self::AT_CENTROID {
            d * (res / len)
        } else {
            DVec3::ZERO
        };
        (res * res, dir)
    }

    /// E_centroid(X); `x` may hold ghosts after the n mesh vertices (ignored).
    pub fn value(&self, x: &[DVec3]) -> f64 {
        let x = &x[..self.len()];
        let c = centroid(x);
        let sum = (0..x.len()).fold(0.0, |s, i| s + self.element(i, x[i] - c).0);
        sum / x.len() as f64
    }

    /// ∇E_centroid(X), one entry per entry of `x` (0 for the ghosts; the reference
    /// implementation).
    pub fn gradient(&self, x: &[DVec3]) -> Vec<DVec3> {
        let n = self.len();
        let nf = n as f64;
        let c = centroid(&x[..n]);
        let mut g: Vec<DVec3> = (0..x.len())
            .map(|i| {
                if i < n {
                    self.element(i, x[i] - c).1 * (2.0 / nf)
                } else {
                    DVec3::ZERO
                }
            })
            .collect();
        let mean = g[..n].iter().copied().sum::<DVec3>() / nf;
        for gi in &mut g[..n] {
            *gi -= mean;
        }
        g
    }
}

#[cfg(test)]
mod plane_tests {
    use super::*;
    use crate::method::energy::testing::{gradient_error, mesh};

    #[test]
    fn gradient_matches_finite_differences() {
        let (target, x, _) = mesh();
        let term = CentroidTerm::<Plane>::new(&target);
        let grad = term.gradient(&x);
        assert!(gradient_error(&x, &grad, |y| term.value(y)) < 1e-6);
    }

    #[test]
    fn uniform_scaling_gives_a_known_value() {
        let (target, _, _) = mesh();
        let term = CentroidTerm::<Plane>::new(&target);
        // Scaling about the centroid by 1.5 makes every residual 0.5 rᵢ; the target is
        // normalised (mean rᵢ² = 1), so E = 0.25.
        let c = centroid(&target);
        let x: Vec<DVec2> = target.iter().map(|q| c + (*q - c) * 1.5).collect();
        assert!((term.value(&x) - 0.25).abs() < 1e-12);
    }
}

#[cfg(test)]
mod space_tests {
    use super::*;
    use crate::method::energy::testing::{gradient_error, mesh3 as mesh};

    #[test]
    fn gradient_matches_finite_differences() {
        let m = mesh();
        let term = CentroidTerm::<Space>::new(&m.target[..m.real]);
        let grad = term.gradient(&m.x);
        assert!(grad[m.real..].iter().all(|g| *g == DVec3::ZERO));
        let err = gradient_error(&m.x, &grad, |y| term.value(y));
        assert!(err < 1e-6, "{err}");
    }

    #[test]
    fn uniform_scaling_gives_a_known_value() {
        let m = mesh();
        let real = &m.target[..m.real];
        let term = CentroidTerm::<Space>::new(real);
        // Scaling about the centroid by 1.5 makes every residual 0.5 rᵢ: E = 0.25 mean rᵢ².
        let c = centroid(real);
        let mean_r2 = real.iter().map(|q| (*q - c).length_squared()).sum::<f64>() / m.real as f64;
        let x: Vec<DVec3> = real.iter().map(|q| c + (*q - c) * 1.5).collect();
        assert!((term.value(&x) - 0.25 * mean_r2).abs() < 1e-12);
    }
}
