//! The math of 2×2 linear maps: rotations, polar decomposition, symmetric square roots.
//!
//! Matrices are glam's `DMat2` (column-major: `m.x_axis` is the first column). conventions §2 writes
//! a map's entries as a₀₀ a₀₁ / a₁₀ a₁₁ (row, column).

use glam::{DMat2, DVec2};

/// The rotation by `theta` radians (counter-clockwise).
pub fn rotation(theta: f64) -> DMat2 {
    let (s, c) = theta.sin_cos();
    DMat2::from_cols(DVec2::new(c, s), DVec2::new(-s, c))
}

/// Polar decomposition A = R(θ) S in closed form (conventions §2):
/// θ = atan2(a₁₀ − a₀₁, a₀₀ + a₁₁), S = R(θ)ᵀ A, symmetrised.
///
/// S is positive definite when det A > 0; for det A ≤ 0 it is the symmetric factor of the
/// nearest-rotation decomposition and has a non-positive eigenvalue.
pub fn polar(a: DMat2) -> (f64, DMat2) {
    let (a00, a10) = (a.x_axis.x, a.x_axis.y);
    let (a01, a11) = (a.y_axis.x, a.y_axis.y);
    let theta = (a10 - a01).atan2(a00 + a11);
    let s = rotation(theta).transpose() * a;
    (theta, symmetrise(s))
}

/// (M + Mᵀ) / 2.
pub fn symmetrise(m: DMat2) -> DMat2 {
    let off = 0.5 * (m.y_axis.x + m.x_axis.y);
    DMat2::from_cols(DVec2::new(m.x_axis.x, off), DVec2::new(off, m.y_axis.y))
}

/// Eigen-decomposition of a symmetric 2×2 matrix: eigenvalues (λ₁ ≥ λ₂) and the unit
/// eigenvector of λ₁ (the other is its perpendicular).
pub fn sym_eigen(m: DMat2) -> (DVec2, DVec2) {
    let (a, b, d) = (m.x_axis.x, m.x_axis.y, m.y_axis.y);
    let mean = 0.5 * (a + d);
    let radius = (0.25 * (a - d) * (a - d) + b * b).sqrt();
    // The eigenvector angle φ satisfies tan 2φ = 2b / (a − d).
    let phi = 0.5 * (2.0 * b).atan2(a - d);
    (
        DVec2::new(mean + radius, mean - radius),
        DVec2::new(phi.cos(), phi.sin()),
    )
}

/// f(M) for a symmetric M, through its eigen-decomposition: V diag(f(λ)) Vᵀ.
pub fn sym_apply(m: DMat2, f: impl Fn(f64) -> f64) -> DMat2 {
    let (lambda, v) = sym_eigen(m);
    let w = v.perp();
    let (f1, f2) = (f(lambda.x), f(lambda.y));
    let outer = |u: DVec2| DMat2::from_cols(u * u.x, u * u.y);
    outer(v) * f1 + outer(w) * f2
}

/// The symmetric part S(M) = (MᵀM)^½ of the polar decomposition (conventions §2).
pub fn stretch(m: DMat2) -> DMat2 {
    sym_apply(m.transpose() * m, |l| l.max(0.0).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: DMat2, b: DMat2, tol: f64) -> bool {
        (a - b).to_cols_array().iter().all(|e| e.abs() < tol)
    }

    #[test]
    fn polar_recomposes_and_s_is_spd() {
        let a = DMat2::from_cols(DVec2::new(0.3, 1.7), DVec2::new(-2.1, 0.4));
        let (theta, s) = polar(a);
        assert!(close(rotation(theta) * s, a, 1e-12));
        assert_eq!(s.x_axis.y, s.y_axis.x);
        let (lambda, _) = sym_eigen(s);
        assert!(lambda.y > 0.0, "det A > 0 gives a positive definite S");
        // S equals the rotation-invariant stretch (AᵀA)^½.
        assert!(close(s, stretch(a), 1e-12));
    }

    #[test]
    fn polar_of_a_rotation_recovers_its_angle() {
        for deg in [-170.0f64, -90.0, 0.0, 45.0, 179.0] {
            let (theta, s) = polar(rotation(deg.to_radians()) * 2.5);
            assert!((theta - deg.to_radians()).abs() < 1e-12);
            assert!(close(s, DMat2::IDENTITY * 2.5, 1e-12));
        }
    }

    #[test]
    fn sym_apply_squares_back() {
        let m = DMat2::from_cols(DVec2::new(2.0, 0.5), DVec2::new(0.5, 1.0));
        let root = sym_apply(m, f64::sqrt);
        assert!(close(root * root, m, 1e-12));
        let (lambda, v) = sym_eigen(m);
        assert!(((m * v) - v * lambda.x).length() < 1e-12);
        assert!((lambda.x + lambda.y - 3.0).abs() < 1e-12);
    }
}
