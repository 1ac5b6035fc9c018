//! The math of 3×3 linear maps: the signed singular value decomposition, the polar
//! decomposition A = R S with a proper rotation R, and the best rotation between two point sets
//! (Kabsch) — the 3D counterparts of [`crate::math::map2`].
//!
//! The SVD comes from nalgebra (Golub–Kahan, deterministic); everything else works on glam's
//! `DMat3`, the type the rest of the crate uses.
//!
//! Rotations are also handled as **rotation vectors** ω = θ·u (unit axis u, angle θ):
//! [`rotation_exp`] is Rodrigues' formula, [`rotation_log`] the principal logarithm
//! (θ ∈ [0, π]), robust near θ = 0 and θ = π. One rotation is represented by the whole class
//! {u(θ + 2πk) : k ∈ ℤ} (and, for the identity, by 2πk·û for every unit û);
//! [`nearest_rotation_vector`] picks the member of a class nearest to a reference vector, the
//! 3D form of conventions §2's "θ + 2πm nearest the neighbour's θ". Symmetric matrices have a
//! Jacobi eigen-decomposition ([`sym_eigen`]) for functions such as S^t ([`sym_apply`]).

use std::f64::consts::TAU;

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

/// The symmetric part S(M) = (MᵀM)^½ = V diag(|σ|) Vᵀ (conventions §2), positive semi-definite
/// whatever the sign of det M.
pub fn stretch(m: DMat3) -> DMat3 {
    let (_, sigma, v) = signed_svd(m);
    symmetrise(v * DMat3::from_diagonal(sigma.abs()) * v.transpose())
}

/// Below this angle (radians) a rotation counts as the identity when choosing its rotation
/// vector: its axis, computed from entries of size sin θ, is then rounding noise.
pub const IDENTITY_ANGLE: f64 = 1e-10;

/// The cross-product matrix \[ω\]×, with \[ω\]× x = ω × x.
pub fn cross_matrix(w: DVec3) -> DMat3 {
    DMat3::from_cols(
        DVec3::new(0.0, w.z, -w.y),
        DVec3::new(-w.z, 0.0, w.x),
        DVec3::new(w.y, -w.x, 0.0),
    )
}

/// exp(\[ω\]×): the rotation by θ = ‖ω‖ about ω / θ (Rodrigues:
/// I + (sin θ / θ)\[ω\]× + ((1 − cos θ) / θ²)\[ω\]×²), exact to rounding at any θ, including
/// θ ≈ 0 (Taylor coefficients) and θ ≥ 2π.
pub fn rotation_exp(w: DVec3) -> DMat3 {
    let theta2 = w.length_squared();
    let theta = theta2.sqrt();
    let (a, b) = if theta < 1e-4 {
        // sin θ / θ and (1 − cos θ) / θ² to O(θ⁶), below rounding for θ < 1e-4.
        (
            1.0 - theta2 / 6.0 * (1.0 - theta2 / 20.0),
            0.5 - theta2 / 24.0 * (1.0 - theta2 / 30.0),
        )
    } else {
        let s = theta.sin();
        // 1 − cos θ = 2 sin²(θ/2) keeps its precision where cos θ ≈ 1.
        let h = (0.5 * theta).sin();
        (s / theta, 2.0 * h * h / theta2)
    };
    let k = cross_matrix(w);
    DMat3::IDENTITY + k * a + (k * k) * b
}

/// The principal logarithm of a proper rotation R as a rotation vector ω = θu, θ ∈ [0, π]
/// (so ‖ω‖ ≤ π, and `rotation_exp(rotation_log(R)) = R` to rounding).
///
/// θ = atan2(‖v‖, (tr R − 1)/2) with v = (R₂₁ − R₁₂, R₀₂ − R₂₀, R₁₀ − R₀₁)/2 = sin θ·u. For
/// θ ≤ π/2 the axis comes from v (ω = v·θ/sin θ, which tends to v as θ → 0); beyond, where
/// sin θ loses precision, from the symmetric part (R + Rᵀ)/2 − cos θ·I = (1 − cos θ)uuᵀ, its
/// largest column normalised and signed to agree with v. At θ = π both ±πu are the principal
/// value; the one with u·v ≥ 0 (or the column's own sign if v = 0) is returned.
pub fn rotation_log(r: DMat3) -> DVec3 {
    let at = |i: usize, j: usize| r.col(j)[i];
    let v = DVec3::new(
        at(2, 1) - at(1, 2),
        at(0, 2) - at(2, 0),
        at(1, 0) - at(0, 1),
    ) * 0.5;
    let c = 0.5 * (r.x_axis.x + r.y_axis.y + r.z_axis.z - 1.0);
    let s = v.length();
    let theta = s.atan2(c);
    if c >= 0.0 {
        // θ ≤ π/2: sin θ ≥ θ·2/π, well conditioned.
        let scale = if s < 1e-8 {
            1.0 + s * s / 6.0
        } else {
            theta / s
        };
        return v * scale;
    }
    let sym = symmetrise(r) - DMat3::IDENTITY * c;
    let diag = [sym.x_axis.x, sym.y_axis.y, sym.z_axis.z];
    let j = (0..3).fold(0, |best, i| if diag[i] > diag[best] { i } else { best });
    let mut u = sym.col(j).normalize();
    if u.dot(v) < 0.0 {
        u = -u;
    }
    u * theta
}

/// The member of ω's class — the rotation vectors u(θ + 2πk), k ∈ ℤ, of the rotation
/// exp(ω), with ω = θu — nearest to `reference` (a tie, exactly halfway, rounds away from zero).
///
/// The class lies on the line through 0 along u, so the nearest member has
/// k = round((u·reference − θ) / 2π). A rotation of angle below [`IDENTITY_ANGLE`] is taken as
/// the identity, whose class is {2πk·û} for every unit û: its member nearest to the
/// reference is ω + 2πk·r̂ with r̂ = reference / ‖reference‖ and k = round(‖reference‖ / 2π)
/// (ω itself when the reference is within π of 0).
pub fn nearest_rotation_vector(w: DVec3, reference: DVec3) -> DVec3 {
    let theta = w.length();
    if theta < IDENTITY_ANGLE {
        let r = reference.length();
        let k = (r / TAU).round();
        return if k == 0.0 {
            w
        } else {
            w + reference * (TAU * k / r)
        };
    }
    let u = w / theta;
    let k = ((u.dot(reference) - theta) / TAU).round();
    u * (theta + TAU * k)
}

/// The axis of a rotation vector oriented into the half-space of `direction`: ±ω/‖ω‖ with a
/// non-negative dot product with `direction` (`direction` itself, normalised, for ω ≈ 0).
pub fn oriented_axis(w: DVec3, direction: DVec3) -> DVec3 {
    let theta = w.length();
    if theta < IDENTITY_ANGLE {
        return direction.normalize_or(DVec3::Z);
    }
    let u = w / theta;
    if u.dot(direction) < 0.0 { -u } else { u }
}

/// The eigen-decomposition of a symmetric 3×3 matrix by cyclic Jacobi rotations:
/// eigenvalues λ₀ ≥ λ₁ ≥ λ₂ and a proper rotation V whose columns are the matching unit
/// eigenvectors (M = V diag(λ) Vᵀ). Deterministic: a fixed sweep order, at most
/// [`JACOBI_SWEEPS`] sweeps, stopping once the off-diagonal part is below rounding.
pub fn sym_eigen(m: DMat3) -> (DVec3, DMat3) {
    let mut a = symmetrise(m).to_cols_array_2d(); // a[col][row], symmetric
    let mut v = DMat3::IDENTITY.to_cols_array_2d();
    let scale = frobenius_squared(m).sqrt();
    for _ in 0..JACOBI_SWEEPS {
        let off = a[1][0] * a[1][0] + a[2][0] * a[2][0] + a[2][1] * a[2][1];
        if off.sqrt() <= 1e-3 * f64::EPSILON * scale {
            break;
        }
        for (p, q) in [(0usize, 1usize), (0, 2), (1, 2)] {
            let apq = a[q][p];
            if apq.abs() <= 1e-3 * f64::EPSILON * scale {
                // Below rounding of the matrix: dropping it changes nothing measurable.
                a[q][p] = 0.0;
                a[p][q] = 0.0;
                continue;
            }
            // The rotation in the (p, q) plane that zeroes a_pq (Golub & Van Loan 8.4).
            let tau = (a[q][q] - a[p][p]) / (2.0 * apq);
            let t = tau.signum() / (tau.abs() + (1.0 + tau * tau).sqrt());
            let c = 1.0 / (1.0 + t * t).sqrt();
            let s = t * c;
            // A ← Jᵀ A J, V ← V J with J = identity but J_pp = J_qq = c, J_pq = s, J_qp = −s.
            // (Arrays are column-major: m[j][i] is row i of column j.)
            rotate_columns(&mut a, p, q, c, s);
            for column in &mut a {
                let (x, y) = (column[p], column[q]);
                column[p] = c * x - s * y;
                column[q] = s * x + c * y;
            }
            rotate_columns(&mut v, p, q, c, s);
        }
    }
    let v = DMat3::from_cols_array_2d(&v);
    let lambda = [a[0][0], a[1][1], a[2][2]];
    let mut order = [0usize, 1, 2];
    order.sort_by(|&i, &j| lambda[j].total_cmp(&lambda[i]));
    let mut vectors = DMat3::from_cols(v.col(order[0]), v.col(order[1]), v.col(order[2]));
    if vectors.determinant() < 0.0 {
        vectors.z_axis = -vectors.z_axis;
    }
    (
        DVec3::new(lambda[order[0]], lambda[order[1]], lambda[order[2]]),
        vectors,
    )
}

/// M ← M J for the Jacobi rotation J in the (p, q) plane: columns p and q mixed.
fn rotate_columns(m: &mut [[f64; 3]; 3], p: usize, q: usize, c: f64, s: f64) {
    let (mp, mq) = (m[p], m[q]);
    m[p] = std::array::from_fn(|k| c * mp[k] - s * mq[k]);
    m[q] = std::array::from_fn(|k| s * mp[k] + c * mq[k]);
}

/// The most Jacobi sweeps [`sym_eigen`] makes (it converges quadratically: 5–6 suffice).
pub const JACOBI_SWEEPS: usize = 32;

/// f(M) = V diag(f(λ)) Vᵀ for a symmetric M with eigen-decomposition (λ, V).
pub fn sym_apply_eigen(lambda: DVec3, v: DMat3, f: impl Fn(f64) -> f64) -> DMat3 {
    let d = DVec3::new(f(lambda.x), f(lambda.y), f(lambda.z));
    symmetrise(v * DMat3::from_diagonal(d) * v.transpose())
}

/// f(M) for a symmetric M, through its Jacobi eigen-decomposition (e.g. S^t).
pub fn sym_apply(m: DMat3, f: impl Fn(f64) -> f64) -> DMat3 {
    let (lambda, v) = sym_eigen(m);
    sym_apply_eigen(lambda, v, f)
}

/// The proper rotation R minimising Σᵢ ‖R(xᵢ − c_x) − (yᵢ − c_y)‖² for centres `cx` and `cy`
/// (Kabsch: R = [`rotation`] of H = Σᵢ (yᵢ − c_y)(xᵢ − c_x)ᵀ, summed in index order).
pub fn kabsch(x: &[DVec3], y: &[DVec3], cx: DVec3, cy: DVec3) -> DMat3 {
    let h = x
        .iter()
        .zip(y)
        .fold(DMat3::ZERO, |h, (&a, &b)| h + outer(b - cy, a - cx));
    rotation(h)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, PI};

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

    /// A fixed sequence of pseudo-random numbers in [−1, 1) (xorshift; tests only).
    fn numbers(seed: u64) -> impl FnMut() -> f64 {
        let mut state = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
        move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        }
    }

    fn random_axis(next: &mut impl FnMut() -> f64) -> DVec3 {
        loop {
            let v = DVec3::new(next(), next(), next());
            if v.length() > 0.1 {
                return v.normalize();
            }
        }
    }

    #[test]
    fn rotation_exp_matches_glam_axis_angle() {
        let mut next = numbers(1);
        for angle in [0.0, 1e-9, 1e-5, 0.3, 1.5, 3.0, PI, 4.0, 7.5, -2.0] {
            let u = random_axis(&mut next);
            let got = rotation_exp(u * angle);
            assert!(
                close(got, DMat3::from_axis_angle(u, angle), 1e-14),
                "{angle}"
            );
            assert!(close(got.transpose() * got, DMat3::IDENTITY, 1e-14));
        }
        assert_eq!(rotation_exp(DVec3::ZERO), DMat3::IDENTITY);
    }

    #[test]
    fn rotation_log_inverts_exp_on_the_principal_range() {
        let mut next = numbers(2);
        let angles = [
            0.0,
            1e-13,
            1e-7,
            0.01,
            1.0,
            FRAC_PI_2,
            2.0,
            3.0,
            PI - 1e-7,
            PI - 1e-12,
        ];
        for &angle in &angles {
            for _ in 0..5 {
                let u = random_axis(&mut next);
                let r = DMat3::from_axis_angle(u, angle);
                let w = rotation_log(r);
                // The principal vector is θu itself (θ < π).
                assert!(
                    (w - u * angle).length() < 1e-12,
                    "θ = {angle}: {w} vs {}",
                    u * angle
                );
                assert!(close(rotation_exp(w), r, 1e-14));
            }
        }
        // At θ = π both ±πu are principal; either reproduces R.
        for _ in 0..5 {
            let u = random_axis(&mut next);
            let r = DMat3::from_axis_angle(u, PI);
            let w = rotation_log(r);
            assert!((w.length() - PI).abs() < 1e-12);
            assert!(w.normalize().cross(u).length() < 1e-12);
            assert!(close(rotation_exp(w), r, 1e-14));
        }
        // Beyond π the principal value is the same rotation the short way: 2π − θ about −u.
        let u = DVec3::new(1.0, 2.0, 2.0) / 3.0;
        let w = rotation_log(DMat3::from_axis_angle(u, 200f64.to_radians()));
        assert!((w - (-u) * 160f64.to_radians()).length() < 1e-12);
    }

    #[test]
    fn nearest_rotation_vector_is_the_closest_class_member() {
        let mut next = numbers(3);
        for _ in 0..200 {
            let u = random_axis(&mut next);
            let theta = (next() + 1.0) * 0.5 * PI;
            let w = u * theta;
            let reference = DVec3::new(next(), next(), next()) * 12.0;
            let got = nearest_rotation_vector(w, reference);
            // Brute force over the class u(θ + 2πk).
            let best = (-10..=10)
                .map(|k| u * (theta + TAU * f64::from(k)))
                .min_by(|a, b| {
                    (*a - reference)
                        .length()
                        .total_cmp(&(*b - reference).length())
                })
                .expect("non-empty");
            assert!((got - best).length() < 1e-12, "{got} vs {best}");
            assert!(close(rotation_exp(got), rotation_exp(w), 1e-13));
        }
        // 179° about z next to 181° about z (seen as 179° about −z) joins it.
        let near = nearest_rotation_vector(-DVec3::Z * 179f64.to_radians(), DVec3::Z * PI);
        assert!((near - DVec3::Z * 181f64.to_radians()).length() < 1e-12);
        // The identity takes the full turn nearest the reference, along the reference.
        let r = DVec3::new(0.0, 3.0, 4.0);
        let full = nearest_rotation_vector(DVec3::ZERO, r * 1.3);
        assert!((full - r * (TAU / 5.0)).length() < 1e-14);
        assert_eq!(nearest_rotation_vector(DVec3::ZERO, r * 0.5), DVec3::ZERO);
    }

    #[test]
    fn oriented_axis_points_into_the_given_half_space() {
        let w = DVec3::new(0.0, 0.0, -2.0);
        assert_eq!(oriented_axis(w, DVec3::new(0.1, 0.0, 1.0)), DVec3::Z);
        assert_eq!(oriented_axis(w, DVec3::new(0.1, 0.0, -1.0)), -DVec3::Z);
        assert_eq!(oriented_axis(DVec3::ZERO, DVec3::X * 3.0), DVec3::X);
    }

    #[test]
    fn jacobi_eigen_reconstructs_and_agrees_with_nalgebra() {
        let mut next = numbers(4);
        let mut cases: Vec<DMat3> = (0..50)
            .map(|_| {
                let m = DMat3::from_cols(
                    DVec3::new(next(), next(), next()),
                    DVec3::new(next(), next(), next()),
                    DVec3::new(next(), next(), next()),
                ) * 3.0;
                symmetrise(m)
            })
            .collect();
        // Repeated eigenvalues, a diagonal matrix, zero.
        let q = DMat3::from_axis_angle(DVec3::new(1.0, -2.0, 0.5).normalize(), 0.8);
        cases.push(q * DMat3::from_diagonal(DVec3::new(2.0, 2.0, 0.5)) * q.transpose());
        cases.push(DMat3::from_diagonal(DVec3::new(-1.0, 5.0, 2.0)));
        cases.push(DMat3::ZERO);
        for m in cases {
            let (lambda, v) = sym_eigen(m);
            assert!(lambda.x >= lambda.y && lambda.y >= lambda.z);
            assert!(close(v.transpose() * v, DMat3::IDENTITY, 1e-13));
            assert!((v.determinant() - 1.0).abs() < 1e-13);
            let rebuilt = v * DMat3::from_diagonal(lambda) * v.transpose();
            assert!(close(
                rebuilt,
                m,
                1e-13 * (1.0 + frobenius_squared(m).sqrt())
            ));
            let mut theirs: Vec<f64> = to_nalgebra(m)
                .symmetric_eigenvalues()
                .iter()
                .copied()
                .collect();
            theirs.sort_by(|a, b| b.total_cmp(a));
            for (a, b) in lambda.to_array().iter().zip(&theirs) {
                assert!((a - b).abs() < 1e-12, "{lambda} vs {theirs:?}");
            }
        }
    }

    #[test]
    fn sym_apply_powers_and_stretch() {
        let s = symmetrise(sample().transpose() * sample());
        let root = sym_apply(s, f64::sqrt);
        assert!(close(root * root, s, 1e-12));
        let third = sym_apply(s, |l| l.powf(1.0 / 3.0));
        assert!(close(third * third * third, s, 1e-12));
        assert!(close(sym_apply(s, |l| l), s, 1e-13));
        // S(M) = (MᵀM)^½ for either sign of det M; for det M > 0 it is polar's S.
        for m in [sample(), -sample()] {
            assert!(close(
                stretch(m),
                sym_apply(m.transpose() * m, f64::sqrt),
                1e-12
            ));
        }
        assert!(close(stretch(sample()), polar(sample()).1, 1e-12));
    }

    #[test]
    fn kabsch_about_centres_recovers_a_rigid_motion() {
        let truth = DMat3::from_axis_angle(DVec3::new(-1.0, 0.5, 2.0).normalize(), 2.9);
        let x = [
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(0.0, 2.0, 0.5),
            DVec3::new(-0.3, 0.4, 1.0),
            DVec3::new(0.2, -1.0, -0.7),
        ];
        let (cx, cy) = (DVec3::new(0.1, 0.2, 0.3), DVec3::new(5.0, -1.0, 2.0));
        let y = x.map(|p| truth * (p - cx) + cy);
        assert!(close(kabsch(&x, &y, cx, cy), truth, 1e-12));
    }
}
