//! The shape-matching term (Müller et al. 2005; SPEC §4):
//! A(X) = (Σᵢ x̃ᵢ q̃ᵢᵀ) M⁻¹ with M = Σᵢ q̃ᵢ q̃ᵢᵀ, the best affine map from Q̃ to X̃, and
//! E_shape = ‖AᵀA − I‖²_F (= ‖S² − I‖²_F for A = RS).
//!
//! Gradient: with G = AᵀA − I (symmetric), ∂E/∂A = 4AG, and since Σ q̃ᵢ = 0,
//! ∂E/∂xᵢ = 4AG M⁻¹ q̃ᵢ (the centring of X drops out).

use glam::{DMat2, DVec2};

use crate::parallel::{for_chunks_mut, sum_chunks_from};

/// E_shape for one target.
#[derive(Clone, Debug)]
pub struct ShapeTerm {
    /// q̃ᵢ, the target minus its centroid.
    centred: Vec<DVec2>,
    /// M⁻¹.
    m_inv: DMat2,
}

impl ShapeTerm {
    /// Prepares q̃ and M⁻¹ (M is invertible for any target with a non-degenerate triangle).
    pub fn new(target: &[DVec2]) -> ShapeTerm {
        let c = crate::geometry::centroid(target);
        let centred: Vec<DVec2> = target.iter().map(|q| *q - c).collect();
        let m = centred
            .iter()
            .fold(DMat2::ZERO, |m, q| m + DMat2::from_cols(*q * q.x, *q * q.y));
        ShapeTerm {
            centred,
            m_inv: m.inverse(),
        }
    }

    /// A(X), the best-fit affine map of Q̃ onto X̃.
    pub fn fit(&self, x: &[DVec2]) -> DMat2 {
        let q = &self.centred;
        let cross = sum_chunks_from(DMat2::ZERO, x.len(), |r| {
            r.fold(DMat2::ZERO, |m, i| {
                m + DMat2::from_cols(x[i] * q[i].x, x[i] * q[i].y)
            })
        });
        cross * self.m_inv
    }

    /// E_shape(X).
    pub fn value(&self, x: &[DVec2]) -> f64 {
        let a = self.fit(x);
        let g = a.transpose() * a - DMat2::IDENTITY;
        frobenius_squared(g)
    }

    /// Adds `weight · ∇E_shape(X)` to `out` and returns E_shape(X).
    pub fn add_gradient(&self, x: &[DVec2], weight: f64, out: &mut [DVec2]) -> f64 {
        let a = self.fit(x);
        let g = a.transpose() * a - DMat2::IDENTITY;
        let c = (a * g * self.m_inv) * (4.0 * weight);
        let q = &self.centred;
        for_chunks_mut(out, |first, chunk| {
            for (k, o) in chunk.iter_mut().enumerate() {
                *o += c * q[first + k];
            }
        });
        frobenius_squared(g)
    }
}

/// ‖M‖²_F.
fn frobenius_squared(m: DMat2) -> f64 {
    m.to_cols_array().iter().map(|e| e * e).sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::energy::testing::{gradient_error, mesh};

    #[test]
    fn gradient_matches_finite_differences() {
        let (target, x, _) = mesh();
        let term = ShapeTerm::new(&target);
        let mut grad = vec![DVec2::ZERO; x.len()];
        let value = term.add_gradient(&x, 1.0, &mut grad);
        assert_eq!(value, term.value(&x));
        assert!(gradient_error(&x, &grad, |y| term.value(y)) < 1e-6);
    }

    #[test]
    fn fit_recovers_an_affine_map_and_energy_is_its_distortion() {
        let (target, _, _) = mesh();
        let term = ShapeTerm::new(&target);
        let l = DMat2::from_cols(DVec2::new(1.5, 0.2), DVec2::new(-0.3, 0.7));
        let x: Vec<DVec2> = target
            .iter()
            .map(|q| l * *q + DVec2::new(4.0, 1.0))
            .collect();
        let a = term.fit(&x);
        assert!((a - l).to_cols_array().iter().all(|e| e.abs() < 1e-12));
        let g = l.transpose() * l - DMat2::IDENTITY;
        let want: f64 = g.to_cols_array().iter().map(|e| e * e).sum();
        assert!((term.value(&x) - want).abs() < 1e-12);
        // Any rotation, even of a different shape with the same fit, has zero energy.
        let r = crate::map2::rotation(1.0);
        let y: Vec<DVec2> = target.iter().map(|q| r * *q).collect();
        assert!(term.value(&y) < 1e-24);
    }
}
