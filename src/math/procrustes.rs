//! Shape matching of point sets (Kabsch in the plane and in space) and the Procrustes distance.
//!
//! The best rotation taking centred points x̃ onto centred q̃ maximises Σ q̃ᵢ·R x̃ᵢ; in 2D it is
//! the angle atan2(Σ x̃ᵢ × q̃ᵢ, Σ x̃ᵢ · q̃ᵢ) (a proper rotation, never a reflection); in 3D it is
//! the rotation factor of the polar decomposition of H = Σ q̃ᵢ x̃ᵢᵀ (signed SVD, so det R = +1).
//! These two are the only per-dimension parts; the fit, the motion and the distance are written
//! once over [`Dim`] ([`Dim::fit_rigid`], [`RigidMotion`](crate::math::dim::RigidMotion),
//! [`Dim::procrustes_distance`]).

use glam::{DMat3, DVec2, DVec3};

use crate::math::dim::Dim;
use crate::math::geometry::cross;

use crate::math::map3::outer;
use crate::math::parallel::{sum_chunks, sum_chunks_from};
use crate::math::point::Point;

/// The angle of the best rotation of the plane taking `x` − `cx` onto `q` − `cq`:
/// atan2(Σ x̃ × q̃, Σ x̃ · q̃), the sums taken in a fixed order (0 for degenerate sets).
pub fn plane_angle(x: &[DVec2], q: &[DVec2], cx: DVec2, cq: DVec2) -> f64 {
    let c = sum_chunks(x.len(), |r| {
        r.map(|i| {
            let (a, b) = (x[i] - cx, q[i] - cq);
            DVec2::new(a.dot(b), cross(a, b))
        })
        .fold(DVec2::ZERO, |s, v| s + v)
    });
    c.y.atan2(c.x)
}

/// The best proper rotation of space taking `x` − `cx` onto `q` − `cq`: the rotation of the
/// polar decomposition of H = Σ q̃ᵢ x̃ᵢᵀ ([`crate::math::map3::rotation`]), H summed in a fixed
/// order.
pub fn space_rotation(x: &[DVec3], q: &[DVec3], cx: DVec3, cq: DVec3) -> DMat3 {
    let h = sum_chunks_from(DMat3::ZERO, x.len(), |r| {
        r.fold(DMat3::ZERO, |h, i| h + outer(q[i] - cq, x[i] - cx))
    });
    crate::math::map3::rotation(h)
}

/// The Procrustes distance of `x` to `q` in their own dimension: [`Dim::procrustes_distance`].
pub fn procrustes_distance<P: Point>(x: &[P], q: &[P]) -> f64 {
    P::Dim::procrustes_distance(x, q)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::dim::{Plane, RigidMotion, Space};
    use crate::math::geometry::centroid;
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
        let m = RigidMotion::from_angle(2.3, DVec2::new(0.5, -1.0), DVec2::new(10.0, 3.0));
        assert!((m.angle() - 2.3).abs() < 1e-15);
        let x = m.apply_all(&q);
        let back = Plane::fit_rigid(&x, &q);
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
        let m = RigidMotion::<Space> {
            rotation: DMat3::from_axis_angle(DVec3::new(1.0, -2.0, 0.7).normalize(), 2.9),
            from: DVec3::new(0.5, -1.0, 2.0),
            to: DVec3::new(10.0, 3.0, -4.0),
        };
        let x = m.apply_all(&q);
        let back = Space::fit_rigid(&x, &q);
        for (a, b) in back.apply_all(&x).iter().zip(&q) {
            assert!((*a - *b).length() < 1e-12);
        }
        assert!((back.rotation.determinant() - 1.0).abs() < 1e-12);
        assert!(procrustes_distance(&x, &q) < 1e-12);
    }

    #[test]
    fn distance_in_space_of_a_reflection_is_positive_and_matches_a_search() {
        let q = shape3();
        let mirrored: Vec<DVec3> = q.iter().map(|p| DVec3::new(-p.x, p.y, p.z)).collect();
        let d = procrustes_distance(&mirrored, &q);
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
            let moved = RigidMotion::from_angle(angle, DVec2::ZERO, DVec2::new(tx, ty)).apply_all(&x);
            let (d0, d1) = (procrustes_distance(&x, &q), procrustes_distance(&moved, &q));
            prop_assert!((d0 - d1).abs() < 1e-9, "{} vs {}", d0, d1);
        }
    }
}
