//! The math of 3×3 linear maps: the signed singular value decomposition, the polar
//! decomposition A = R S with a proper rotation R, and the best rotation between two point sets
//! (Kabsch) — the 3D counterparts of [`crate::map2`].
//!
//! The SVD comes from nalgebra (Golub–Kahan, deterministic); everything else works on glam's
//! `DMat3`, the type the rest of the crate uses.

use glam::{DMat3, DVec3};
use nalgebra::Matrix3;

/// A 3×3 map as nalgebra's matrix (row `i`, column `j` = `a.col(j)[i]`).
fn to_nalgebra(a: DMat3) -> Matrix3<f64> {
    Matrix3::from_fn(|i, j| a.col(j)[i])
}

/// The nalgebra matrix back as a glam `DMat3`.
fn from_nalgebra(m: &Matrix3<f64>) -> DMat3 {
    DMat3::from_cols(
        DVec3::new(m[(0, 0)], m[(1, 0)], m[(2, 0)]),
        DVec3::new(m[(0, 1)], m[(1, 1)], m[(2, 1)]),
        DVec3::new(m[(0, 2)], m[(1, 2)], m[(2, 2)]),
    )
}

/// The signed SVD A = U diag(σ) Vᵀ with U and V proper rotations (det = +1) and
/// σ₀ ≥ σ₁ ≥ |σ₂|: the last singular value carries the sign of det A.
pub fn signed_svd(a: DMat3) -> (DMat3, DVec3, DMat3) {
    let svd = to_nalgebra(a).svd(true, true);
    let (Some(u), Some(v_t)) = (svd.u, svd.v_t) else {
        // nalgebra computes U and Vᵀ whenever they are asked for.
        return (DMat3::IDENTITY, DVec3::ZERO, DMat3::IDENTITY);
    };
    let mut u = from_nalgebra(&u);
    let mut v = from_nalgebra(&v_t).transpose();
    let s = svd.singular_values;
    let mut sigma = [s[0], s[1], s[2]];
    // Sort descending, permuting U's and V's columns alike.
    let mut order = [0usize, 1, 2];
    order.sort_by(|&i, &j| sigma[j].total_cmp(&sigma[i]));
    let (u0, v0, s0) = (u, v, sigma);
    for (k, &i) in order.iter().enumerate() {
        *u.col_mut(k) = u0.col(i);
        *v.col_mut(k) = v0.col(i);
        sigma[k] = s0[i];
    }
    if u.determinant() < 0.0 {
        *u.col_mut(2) = -u.col(2);
        sigma[2] = -sigma[2];
    }
    if v.determinant() < 0.0 {
        *v.col_mut(2) = -v.col(2);
        sigma[2] = -sigma[2];
    }
    (u, DVec3::from_array(sigma), v)
}

/// The polar decomposition A = R S: R = U Vᵀ a proper rotation, S = V diag(σ) Vᵀ symmetric
/// (positive definite when det A > 0), from the signed SVD.
pub fn polar(a: DMat3) -> (DMat3, DMat3) {
    let (u, sigma, v) = signed_svd(a);
    let r = u * v.transpose();
    let s = v * DMat3::from_diagonal(sigma) * v.transpose();
    (r, symmetrise(s))
}

/// The proper rotation nearest to `a` in the Frobenius norm: the R of [`polar`]. With
/// H = Σᵢ qᵢ pᵢᵀ it is the rotation minimising Σᵢ ‖R pᵢ − qᵢ‖² (Kabsch).
pub fn rotation(a: DMat3) -> DMat3 {
    polar(a).0
}

/// (M + Mᵀ) / 2.
pub fn symmetrise(m: DMat3) -> DMat3 {
    (m + m.transpose()) * 0.5
}

/// ‖M‖²_F, the sum of squared entries.
pub fn frobenius_squared(m: DMat3) -> f64 {
    m.x_axis.length_squared() + m.y_axis.length_squared() + m.z_axis.length_squared()
}

/// The outer product a bᵀ.
pub fn outer(a: DVec3, b: DVec3) -> DMat3 {
    DMat3::from_cols(a * b.x, a * b.y, a * b.z)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: DMat3, b: DMat3, tol: f64) -> bool {
        frobenius_squared(a - b).sqrt() <= tol
    }

    fn sample() -> DMat3 {
        DMat3::from_cols(
            DVec3::new(1.3, -0.2, 0.4),
            DVec3::new(0.5, 0.9, -0.7),
            DVec3::new(-0.1, 0.3, 1.6),
        )
    }

    #[test]
    fn signed_svd_reconstructs_with_proper_factors() {
        for a in [
            sample(),
            -sample(),
            DMat3::from_diagonal(DVec3::new(1.0, 3.0, -2.0)),
        ] {
            let (u, s, v) = signed_svd(a);
            assert!((u.determinant() - 1.0).abs() < 1e-12);
            assert!((v.determinant() - 1.0).abs() < 1e-12);
            assert!(s.x >= s.y && s.y >= s.z.abs());
            assert_eq!(s.z < 0.0, a.determinant() < 0.0);
            assert!(close(u * DMat3::from_diagonal(s) * v.transpose(), a, 1e-12));
        }
    }

    #[test]
    fn polar_factors_are_a_rotation_and_a_positive_stretch() {
        let a = sample();
        let (r, s) = polar(a);
        assert!(close(r * s, a, 1e-12));
        assert!(close(r.transpose() * r, DMat3::IDENTITY, 1e-12));
        assert!((r.determinant() - 1.0).abs() < 1e-12);
        assert!(close(s, s.transpose(), 1e-15));
        // S² = AᵀA, and S is positive definite for det A > 0.
        assert!(close(s * s, a.transpose() * a, 1e-12));
        let (_, sigma, _) = signed_svd(s);
        assert!(sigma.min_element() > 0.0);
    }

    #[test]
    fn kabsch_recovers_a_known_rotation() {
        let truth = DMat3::from_axis_angle(DVec3::new(1.0, 2.0, -0.5).normalize(), 2.2);
        let points = [
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(0.0, 2.0, 0.5),
            DVec3::new(-0.3, 0.4, 1.0),
            DVec3::new(0.2, -1.0, -0.7),
        ];
        let h = points
            .iter()
            .fold(DMat3::ZERO, |h, &p| h + outer(truth * p, p));
        assert!(close(rotation(h), truth, 1e-12));
    }
}
