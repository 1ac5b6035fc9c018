//! The shape-matching pre-pass (conventions §3): remove the best rigid motion between P and Q before
//! a method runs, so the morph neither drifts nor spins for no reason.

use glam::DVec2;

use crate::math::procrustes::{RigidMotion, fit_rigid, fit_rigid3};
use crate::mesh::pair::{Pair, Pair3};

/// The proper rigid motion R(· − mean P) + mean Q that best matches P onto Q (Kabsch).
pub fn alignment(pair: &Pair) -> RigidMotion {
    fit_rigid(pair.source(), pair.target())
}

/// P' = R(P − t_p) + t_q: the source moved onto the target by [`alignment`].
pub fn aligned_source(pair: &Pair) -> Vec<DVec2> {
    alignment(pair).apply_all(pair.source())
}

/// The pair with its source replaced by P' (a rigid motion keeps every triangle valid).
pub fn align(pair: &Pair) -> Pair {
    // A proper rigid motion preserves areas and orientation, so validation cannot fail; fall
    // back to the unaligned pair rather than panic should rounding ever disagree.
    pair.with_source(aligned_source(pair))
        .unwrap_or_else(|_| pair.clone())
}

/// The mesh pair with its source replaced by P' = R(P − mean P) + mean Q, R the best proper
/// rotation of the mesh's vertices onto the target's (3D Kabsch): conventions §3 in space.
pub fn align3(pair: &Pair3) -> Pair3 {
    let aligned = fit_rigid3(pair.source(), pair.target()).apply_all(pair.source());
    // A proper rigid motion keeps every face valid; keep the pair should rounding disagree.
    pair.with_source(aligned).unwrap_or_else(|_| pair.clone())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::geometry::rms_distance;
    use crate::math::procrustes::procrustes_distance;

    #[test]
    fn aligned_source_is_the_closest_rigid_image() {
        let source = vec![
            DVec2::new(0.0, 0.0),
            DVec2::new(2.0, 0.0),
            DVec2::new(0.0, 1.0),
            DVec2::new(2.0, 1.5),
        ];
        let motion = RigidMotion {
            angle: 2.0,
            from: DVec2::ZERO,
            to: DVec2::new(5.0, 5.0),
        };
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
            let other = RigidMotion {
                angle: alignment(&pair).angle + da,
                ..alignment(&pair)
            }
            .apply_all(&source);
            assert!(rms_distance(&other, &target) > rms);
        }
    }
}
