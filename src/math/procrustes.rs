//! Shape matching of point sets (Kabsch in the plane and in space) and the Procrustes distance.
//!
//! The best rotation taking centred points x̃ onto centred q̃ maximises Σ q̃ᵢ·R x̃ᵢ; in 2D it is
//! the angle atan2(Σ x̃ᵢ × q̃ᵢ, Σ x̃ᵢ · q̃ᵢ) (a proper rotation, never a reflection); in 3D it is
//! the rotation factor of the polar decomposition of H = Σ q̃ᵢ x̃ᵢᵀ (signed SVD, so det R = +1).

use glam::{DMat3, DVec2, DVec3};

use crate::math::geometry::{centroid, cross};
use crate::math::map2::rotation;
use crate::math::map3::outer;
use crate::math::parallel::{sum_chunks, sum_chunks_from};

/// A rigid motion p ↦ R(angle)(p − from) + to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidMotion {
    /// The rotation angle in radians.
    pub angle: f64,
    /// The point that is rotated about (and moved to `to`).
    pub from: DVec2,
    /// Where `from` ends up.
    pub to: DVec2,
}

impl RigidMotion {
    /// Applies the motion to one point.
    pub fn apply(&self, p: DVec2) -> DVec2 {
        rotation(self.angle) * (p - self.from) + self.to
    }

    /// Applies the motion to every point.
    pub fn apply_all(&self, points: &[DVec2]) -> Vec<DVec2> {
        let r = rotation(self.angle);
        points
            .iter()
            .map(|&p| r * (p - self.from) + self.to)
            .collect()
    }
}

/// Sums Σ x̃·q̃ and Σ x̃ × q̃ of the centred sets, in a fixed order.
fn correlation(x: &[DVec2], q: &[DVec2], cx: DVec2, cq: DVec2) -> DVec2 {
    sum_chunks(x.len(), |r| {
        r.map(|i| {
            let (a, b) = (x[i] - cx, q[i] - cq);
            DVec2::new(a.dot(b), cross(a, b))
        })
        .fold(DVec2::ZERO, |s, v| s + v)
    })
}

/// The proper rigid motion minimising Σ ‖R(xᵢ − mean x) + mean q − qᵢ‖² (conventions §3).
///
/// `x` and `q` must have the same length. Degenerate inputs (all points equal) give angle 0.
pub fn fit_rigid(x: &[DVec2], q: &[DVec2]) -> RigidMotion {
    debug_assert_eq!(x.len(), q.len());
    let (cx, cq) = (centroid(x), centroid(q));
    let c = correlation(x, q, cx, cq);
    RigidMotion {
        angle: c.y.atan2(c.x),
        from: cx,
        to: cq,
    }
}

/// The Procrustes distance d(X, Q) = min over proper rotations R and translations u of
/// sqrt(mean ‖R xᵢ + u − qᵢ‖²) (conventions §4), computed from the fitted residuals (not from the
/// cancellation-prone closed form), so it is accurate down to rounding of the coordinates.
pub fn procrustes_distance(x: &[DVec2], q: &[DVec2]) -> f64 {
    if x.is_empty() {
        return 0.0;
    }
    let fit = fit_rigid(x, q);
    let r = rotation(fit.angle);
    let sum = sum_chunks(x.len(), |range| {
        range
            .map(|i| (r * (x[i] - fit.from) + fit.to - q[i]).length_squared())
            .sum::<f64>()
    });
    (sum / x.len() as f64).sqrt()
}

/// A rigid motion of space p ↦ R(p − from) + to, R a proper rotation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidMotion3 {
    /// The rotation R (det R = +1).
    pub rotation: DMat3,
    /// The point that is rotated about (and moved to `to`).
    pub from: DVec3,
    /// Where `from` ends up.
    pub to: DVec3,
}

impl RigidMotion3 {
    /// Applies the motion to one point.
    pub fn apply(&self, p: DVec3) -> DVec3 {
        self.rotation * (p - self.from) + self.to
    }

    /// Applies the motion to every point.
    pub fn apply_all(&self, points: &[DVec3]) -> Vec<DVec3> {
        points.iter().map(|&p| self.apply(p)).collect()
    }
}

/// The proper rigid motion of space minimising Σ ‖R(xᵢ − mean x) + mean q − qᵢ‖² (3D Kabsch:
/// R is the rotation of the polar decomposition of H = Σ q̃ᵢ x̃ᵢᵀ, [`crate::math::map3::rotation`]),
/// with H summed in a fixed order. `x` and `q` must have the same length.
pub fn fit_rigid3(x: &[DVec3], q: &[DVec3]) -> RigidMotion3 {
    debug_assert_eq!(x.len(), q.len());
    let (cx, cq) = (centroid(x), centroid(q));
    let h = sum_chunks_from(DMat3::ZERO, x.len(), |r| {
        r.fold(DMat3::ZERO, |h, i| h + outer(q[i] - cq, x[i] - cx))
    });
    RigidMotion3 {
        rotation: crate::math::map3::rotation(h),
        from: cx,
        to: cq,
    }
}

/// The Procrustes distance of point sets in space: min over proper rotations R and translations
/// u of sqrt(mean ‖R xᵢ + u − qᵢ‖²), from the fitted residuals (accurate to rounding).
pub fn procrustes_distance3(x: &[DVec3], q: &[DVec3]) -> f64 {
    if x.is_empty() {
        return 0.0;
    }
    let fit = fit_rigid3(x, q);
    let sum = sum_chunks(x.len(), |range| {
        range.fold(0.0, |s, i| s + (fit.apply(x[i]) - q[i]).length_squared())
    });
    (sum / x.len() as f64).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn shape() -> Vec<DVec2> {
        (0..7)
            .map(|i| {
                let a = i as f64;
                DVec2::new(a.cos() * (1.0 + 0.3 * a), (1.7 * a).sin())
            })
            .collect()
    }

    #[test]
    fn recovers_a_known_motion() {
        let q = shape();
        let m = RigidMotion {
            angle: 2.3,
            from: DVec2::new(0.5, -1.0),
            to: DVec2::new(10.0, 3.0),
        };
        let x = m.apply_all(&q);
        let back = fit_rigid(&x, &q);
        let restored = back.apply_all(&x);
        for (a, b) in restored.iter().zip(&q) {
            assert!((*a - *b).length() < 1e-12);
        }
        assert!(procrustes_distance(&x, &q) < 1e-12);
    }

    #[test]
    fn distance_of_a_reflection_is_positive() {
        let q = shape();
        let mirrored: Vec<DVec2> = q.iter().map(|p| DVec2::new(-p.x, p.y)).collect();
        assert!(procrustes_distance(&mirrored, &q) > 0.1);
    }

    fn shape3() -> Vec<DVec3> {
        (0..9)
            .map(|i| {
                let a = i as f64;
                DVec3::new(
                    a.cos() * (1.0 + 0.3 * a),
                    (1.7 * a).sin(),
                    (0.6 * a).cos() - 0.2 * a,
                )
            })
            .collect()
    }

    #[test]
    fn kabsch_in_space_recovers_a_known_motion() {
        let q = shape3();
        let m = RigidMotion3 {
            rotation: DMat3::from_axis_angle(DVec3::new(1.0, -2.0, 0.7).normalize(), 2.9),
            from: DVec3::new(0.5, -1.0, 2.0),
            to: DVec3::new(10.0, 3.0, -4.0),
        };
        let x = m.apply_all(&q);
        let back = fit_rigid3(&x, &q);
        for (a, b) in back.apply_all(&x).iter().zip(&q) {
            assert!((*a - *b).length() < 1e-12);
        }
        assert!((back.rotation.determinant() - 1.0).abs() < 1e-12);
        assert!(procrustes_distance3(&x, &q) < 1e-12);
    }

    #[test]
    fn distance_in_space_of_a_reflection_is_positive_and_matches_a_search() {
        let q = shape3();
        let mirrored: Vec<DVec3> = q.iter().map(|p| DVec3::new(-p.x, p.y, p.z)).collect();
        let d = procrustes_distance3(&mirrored, &q);
        assert!(d > 0.1);
        // No rotation about the centroids found by a coarse search does better.
        let (cx, cq) = (centroid(&mirrored), centroid(&q));
        for k in 0..200 {
            let t = k as f64;
            let axis = DVec3::new(t.sin(), (1.3 * t).cos(), 0.5).normalize();
            let r = DMat3::from_axis_angle(axis, 0.1 * t);
            let rms = (mirrored
                .iter()
                .zip(&q)
                .map(|(x, y)| (r * (*x - cx) + cq - *y).length_squared())
                .sum::<f64>()
                / q.len() as f64)
                .sqrt();
            assert!(rms >= d - 1e-12);
        }
    }

    proptest! {
        /// d(X, Q) is invariant under rotating and translating X.
        #[test]
        fn distance_is_rigid_invariant(angle in -7.0f64..7.0, tx in -50.0f64..50.0, ty in -50.0f64..50.0,
                                       noise in 0.0f64..0.5) {
            let q = shape();
            let x: Vec<DVec2> = q.iter().enumerate()
                .map(|(i, p)| *p + DVec2::new(noise * (i as f64).sin(), noise * (3.0 * i as f64).cos()))
                .collect();
            let moved = RigidMotion { angle, from: DVec2::ZERO, to: DVec2::new(tx, ty) }.apply_all(&x);
            let (d0, d1) = (procrustes_distance(&x, &q), procrustes_distance(&moved, &q));
            prop_assert!((d0 - d1).abs() < 1e-9, "{} vs {}", d0, d1);
        }
    }
}
