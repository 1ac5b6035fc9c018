//! The shape-matching term (Müller et al. 2005; conventions §4):
//! A(X) = (Σᵢ x̃ᵢ q̃ᵢᵀ) M⁻¹ with M = Σᵢ q̃ᵢ q̃ᵢᵀ, the best affine map from Q̃ to X̃, and
//! E_shape = ‖AᵀA − I‖²_F (= ‖S² − I‖²_F for A = RS).
//!
//! Gradient: with G = AᵀA − I (symmetric), ∂E/∂A = 4AG, and since Σ q̃ᵢ = 0,
//! ∂E/∂xᵢ = 4AG M⁻¹ q̃ᵢ = C q̃ᵢ (the centring of X drops out).
//!
//! In space (Müller et al. 2005; conventions §4 in space):
//! A(X) = (Σᵢ x̃ᵢ q̃ᵢᵀ) M⁻¹ with M = Σᵢ q̃ᵢ q̃ᵢᵀ (3×3), the best affine map from Q̂'s centred
//! points onto X̃, and E_shape = ‖AᵀA − I‖²_F.
//!
//! The sums run over every unknown, the mesh's vertices and tetrisation's ghosts alike: the
//! ghosts stand off the surface, so M is invertible even for a flat mesh.
//!
//! Gradient: with G = AᵀA − I (symmetric), ∂E/∂A = 4AG, and since Σ q̃ᵢ = 0,
//! ∂E/∂xᵢ = 4AG M⁻¹ q̃ᵢ = C q̃ᵢ (the centring of X drops out).

use glam::{DMat2, DMat3, DVec2, DVec3};

use crate::math::dim::{Dim, Plane, Space};
use crate::math::map3::frobenius_squared;

/// E_shape for one target.
#[derive(Clone, Debug)]
pub struct ShapeTerm<D: Dim = Plane> {
    /// q̃ᵢ, the target minus its centroid.
    pub(super) centred: Vec<D::Point>,
    /// M⁻¹.
    m_inv: D::Map,
}

/// x qᵀ as a 2×2 matrix (the 3×3 one is [`crate::math::map3::outer`]).
#[inline]
pub(super) fn outer(x: DVec2, q: DVec2) -> DMat2 {
    DMat2::from_cols(x * q.x, x * q.y)
}

impl ShapeTerm<Plane> {
    /// Prepares q̃ and M⁻¹ (M is invertible for any target with a non-degenerate triangle).
    pub fn new(target: &[DVec2]) -> ShapeTerm<Plane> {
        let c = crate::math::geometry::centroid(target);
        let centred: Vec<DVec2> = target.iter().map(|q| *q - c).collect();
        let m = centred.iter().fold(DMat2::ZERO, |m, q| m + outer(*q, *q));
        ShapeTerm {
            centred,
            m_inv: m.inverse(),
        }
    }

    /// A(X) from the cross-moment Σᵢ xᵢ q̃ᵢᵀ.
    pub fn fit_from(&self, cross: DMat2) -> DMat2 {
        cross * self.m_inv
    }

    /// A(X), the best-fit affine map of Q̃ onto X̃ (a plain sequential sum).
    pub fn fit(&self, x: &[DVec2]) -> DMat2 {
        let cross = x
            .iter()
            .zip(&self.centred)
            .fold(DMat2::ZERO, |m, (x, q)| m + outer(*x, *q));
        self.fit_from(cross)
    }

    /// E_shape for the fitted map A, and the matrix C = 4AG M⁻¹ with ∂E/∂xᵢ = C q̃ᵢ.
    pub fn value_and_coefficient(&self, a: DMat2) -> (f64, DMat2) {
        let g = a.transpose() * a - DMat2::IDENTITY;
        let value = g.to_cols_array().iter().map(|e| e * e).sum();
        (value, a * g * self.m_inv * 4.0)
    }

    /// E_shape(X).
    pub fn value(&self, x: &[DVec2]) -> f64 {
        self.value_and_coefficient(self.fit(x)).0
    }

    /// ∇E_shape(X), one entry per vertex (the reference implementation).
    pub fn gradient(&self, x: &[DVec2]) -> Vec<DVec2> {
        let (_, c) = self.value_and_coefficient(self.fit(x));
        self.centred.iter().map(|q| c * *q).collect()
    }
}

impl ShapeTerm<Space> {
    /// Prepares q̃ and M⁻¹ for the extended target (mesh vertices and ghosts).
    pub fn new(target: &[DVec3]) -> ShapeTerm<Space> {
        let c = crate::math::geometry::centroid(target);
        let centred: Vec<DVec3> = target.iter().map(|q| *q - c).collect();
        let m = centred
            .iter()
            .fold(DMat3::ZERO, |m, q| m + crate::math::map3::outer(*q, *q));
        ShapeTerm {
            centred,
            m_inv: m.inverse(),
        }
    }

    /// A(X) from the cross-moment Σᵢ xᵢ q̃ᵢᵀ.
    pub fn fit_from(&self, cross: DMat3) -> DMat3 {
        cross * self.m_inv
    }

    /// A(X), the best-fit affine map of Q̃ onto X̃ (a plain sequential sum).
    pub fn fit(&self, x: &[DVec3]) -> DMat3 {
        let cross = x.iter().zip(&self.centred).fold(DMat3::ZERO, |m, (x, q)| {
            m + crate::math::map3::outer(*x, *q)
        });
        self.fit_from(cross)
    }

    /// E_shape for the fitted map A, and the matrix C = 4AG M⁻¹ with ∂E/∂xᵢ = C q̃ᵢ.
    pub fn value_and_coefficient(&self, a: DMat3) -> (f64, DMat3) {
        let g = a.transpose() * a - DMat3::IDENTITY;
        (frobenius_squared(g), a * g * self.m_inv * 4.0)
    }

    /// E_shape(X).
    pub fn value(&self, x: &[DVec3]) -> f64 {
        self.value_and_coefficient(self.fit(x)).0
    }

    /// ∇E_shape(X), one entry per unknown (the reference implementation).
    pub fn gradient(&self, x: &[DVec3]) -> Vec<DVec3> {
        let (_, c) = self.value_and_coefficient(self.fit(x));
        self.centred.iter().map(|q| c * *q).collect()
    }
}

#[cfg(test)]
mod plane_tests {
    use super::*;
    use crate::method::energy::testing::{gradient_error, mesh};

    #[test]
    fn gradient_matches_finite_differences() {
        let (target, x, _) = mesh();
        let term = ShapeTerm::<Plane>::new(&target);
        let grad = term.gradient(&x);
        assert!(gradient_error(&x, &grad, |y| term.value(y)) < 1e-6);
    }

    #[test]
    fn fit_recovers_an_affine_map_and_energy_is_its_distortion() {
        let (target, _, _) = mesh();
        let term = ShapeTerm::<Plane>::new(&target);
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
        // Any rotation has zero energy.
        let r = crate::math::map2::rotation(1.0);
        let y: Vec<DVec2> = target.iter().map(|q| r * *q).collect();
        assert!(term.value(&y) < 1e-24);
    }
}

#[cfg(test)]
mod space_tests {
    use super::*;
    use crate::method::energy::testing::{gradient_error, mesh3 as mesh};

    #[test]
    fn gradient_matches_finite_differences() {
        let m = mesh();
        let term = ShapeTerm::<Space>::new(&m.target);
        let grad = term.gradient(&m.x);
        let err = gradient_error(&m.x, &grad, |y| term.value(y));
        assert!(err < 1e-6, "{err}");
    }

    #[test]
    fn fit_recovers_an_affine_map_and_rotations_cost_nothing() {
        let m = mesh();
        let term = ShapeTerm::<Space>::new(&m.target);
        let l = DMat3::from_cols(
            DVec3::new(1.5, 0.2, -0.1),
            DVec3::new(-0.3, 0.7, 0.2),
            DVec3::new(0.1, 0.4, 1.2),
        );
        let x: Vec<DVec3> = m
            .target
            .iter()
            .map(|q| l * *q + DVec3::new(4.0, 1.0, -2.0))
            .collect();
        let a = term.fit(&x);
        assert!(frobenius_squared(a - l) < 1e-24);
        let want = frobenius_squared(l.transpose() * l - DMat3::IDENTITY);
        assert!((term.value(&x) - want).abs() < 1e-12);
        let r = DMat3::from_axis_angle(DVec3::new(1.0, -2.0, 0.5).normalize(), 2.5);
        let y: Vec<DVec3> = m.target.iter().map(|q| r * *q).collect();
        assert!(term.value(&y) < 1e-24);
    }
}
