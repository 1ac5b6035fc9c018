//! The distance-from-centroid term (SPEC §4): E_centroid = (1/n) Σᵢ (‖xᵢ − mean(X)‖ − rᵢ)²,
//! rᵢ = ‖q̃ᵢ‖ the target's distances from its centroid.
//!
//! Gradient: with dᵢ = xᵢ − mean(X) and gᵢ = (2/n)(‖dᵢ‖ − rᵢ) dᵢ/‖dᵢ‖ (0 when dᵢ = 0),
//! ∂E/∂xⱼ = gⱼ − (1/n) Σᵢ gᵢ (the second part from the mean's dependence on every xⱼ).

use glam::DVec2;

use crate::geometry::centroid;
use crate::parallel::{for_chunks_mut, sum_chunks};

/// E_centroid for one target.
#[derive(Clone, Debug)]
pub struct CentroidTerm {
    radii: Vec<f64>,
}

/// A pair of partial sums (value, Σ gᵢ) that adds componentwise.
#[derive(Clone, Copy, Default)]
struct Partial(f64, DVec2);

impl std::ops::Add for Partial {
    type Output = Partial;
    fn add(self, o: Partial) -> Partial {
        Partial(self.0 + o.0, self.1 + o.1)
    }
}

impl CentroidTerm {
    /// Records rᵢ for the target.
    pub fn new(target: &[DVec2]) -> CentroidTerm {
        let c = centroid(target);
        CentroidTerm {
            radii: target.iter().map(|q| (*q - c).length()).collect(),
        }
    }

    /// The unscaled per-vertex residual direction (‖d‖ − r) d/‖d‖ and residual².
    #[inline]
    fn residual(d: DVec2, r: f64) -> (f64, DVec2) {
        let len = d.length();
        let res = len - r;
        let dir = if len > 0.0 {
            d * (res / len)
        } else {
            DVec2::ZERO
        };
        (res * res, dir)
    }

    /// E_centroid(X).
    pub fn value(&self, x: &[DVec2]) -> f64 {
        let c = centroid_fixed(x);
        let sum = sum_chunks(x.len(), |r| {
            r.map(|i| Self::residual(x[i] - c, self.radii[i]).0)
                .sum::<f64>()
        });
        sum / x.len() as f64
    }

    /// Adds `weight · ∇E_centroid(X)` to `out` and returns E_centroid(X).
    pub fn add_gradient(&self, x: &[DVec2], weight: f64, out: &mut [DVec2]) -> f64 {
        let n = x.len() as f64;
        let c = centroid_fixed(x);
        let radii = &self.radii;
        let total = sum_chunks(x.len(), |r| {
            r.fold(Partial::default(), |p, i| {
                let (v, g) = Self::residual(x[i] - c, radii[i]);
                p + Partial(v, g)
            })
        });
        let mean_g = total.1 / n;
        let scale = 2.0 * weight / n;
        for_chunks_mut(out, |first, chunk| {
            for (k, o) in chunk.iter_mut().enumerate() {
                let i = first + k;
                *o += (Self::residual(x[i] - c, radii[i]).1 - mean_g) * scale;
            }
        });
        total.0 / n
    }
}

/// mean(X) summed in the fixed chunk order.
fn centroid_fixed(x: &[DVec2]) -> DVec2 {
    sum_chunks(x.len(), |r| r.fold(DVec2::ZERO, |s, i| s + x[i])) / x.len() as f64
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::energy::testing::{gradient_error, mesh};

    #[test]
    fn gradient_matches_finite_differences() {
        let (target, x, _) = mesh();
        let term = CentroidTerm::new(&target);
        let mut grad = vec![DVec2::ZERO; x.len()];
        let value = term.add_gradient(&x, 1.0, &mut grad);
        assert!((value - term.value(&x)).abs() < 1e-15);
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
