//! The shape-matching pre-pass (conventions §3): remove the best rigid motion between P and Q before
//! a method runs, so the morph neither drifts nor spins for no reason. One version for both
//! dimensions: the fit is [`Dim::fit_rigid`] of the pair's point type.

use crate::math::dim::{Dim, RigidMotion};
use crate::math::point::Point;
use crate::mesh::pair::Pair;

/// The proper rigid motion R(· − mean P) + mean Q that best matches P onto Q (Kabsch).
pub fn alignment<P: Point>(pair: &Pair<P>) -> RigidMotion<P::Dim> {
    P::Dim::fit_rigid(pair.source(), pair.target())
}

/// P' = R(P − t_p) + t_q: the source moved onto the target by [`alignment`].
pub fn aligned_source<P: Point>(pair: &Pair<P>) -> Vec<P> {
    alignment(pair).apply_all(pair.source())
}

/// The pair with its source replaced by P' (a rigid motion keeps every triangle valid), in the
/// plane or in space.
pub fn align<P: Point>(pair: &Pair<P>) -> Pair<P> {
    // A proper rigid motion preserves areas and orientation, so validation cannot fail; fall
    // back to the unaligned pair rather than panic should rounding ever disagree.
    pair.with_source(aligned_source(pair))
        .unwrap_or_else(|_| pair.clone())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::dim::Plane;
    use crate::math::geometry::rms_distance;
    use crate::math::procrustes::procrustes_distance;
    use glam::{DMat3, DVec2, DVec3};

    #[test]
    fn aligned_source_is_the_closest_rigid_image() {
        let source = vec![
            DVec2::new(0.0, 0.0),
            DVec2::new(2.0, 0.0),
            DVec2::new(0.0, 1.0),
            DVec2::new(2.0, 1.5),
        ];
        let motion = RigidMotion::<Plane>::from_angle(2.0, DVec2::ZERO, DVec2::new(5.0, 5.0));
        let mut target = motion.apply_all(&source);
        target[3] += DVec2::new(0.3, -0.2);
        let pair = Pair::new(
            None,
            source.clone(),
            target.clone(),
            vec![[0, 1, 2], [1, 3, 2]],
        )
        .expect("valid");
        let p1 = aligned_source(&pair);
        // P' is a rigid image of P ...
        assert!(procrustes_distance(&p1, &source) < 1e-12);
        // ... whose plain RMS distance to Q equals the Procrustes distance d(P, Q) (the minimum).
        let rms = rms_distance(&p1, &target);
        assert!((rms - procrustes_distance(&source, &target)).abs() < 1e-12);
        // and any other rotation about the centroids does worse
        for da in [-0.1, 0.05, 0.2] {
            let fit = alignment(&pair);
            let other =
                RigidMotion::from_angle(fit.angle() + da, fit.from, fit.to).apply_all(&source);
            assert!(rms_distance(&other, &target) > rms);
        }
    }

    /// In space the same function aligns a bent tube's pose onto the other: the aligned source
    /// is a rigid image of the source.
    #[test]
    fn a_mesh_pair_aligns_in_space() {
        let source = vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z];
        let r = DMat3::from_axis_angle(DVec3::new(0.0, 0.6, 0.8), 1.2);
        let target: Vec<DVec3> = source.iter().map(|&p| r * p + DVec3::splat(2.0)).collect();
        let faces = vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
        let pair = Pair::new(None, source.clone(), target.clone(), faces).expect("valid");
        let aligned = align(&pair);
        assert!(procrustes_distance(aligned.source(), &source) < 1e-12);
        assert!(rms_distance(aligned.source(), &target) < 1e-12);
    }
}
