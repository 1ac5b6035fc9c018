//! Space's side of keys and blends: 3×3 edge matrices of the tetrisation's tetrahedra (ghosts
//! placed on each pose), the regular tetrahedron, rotation vectors unwrapped to the nearest
//! representative, and the interpolator's rotation-vector walk.

use glam::{DMat3, DVec3};

use super::BlendDim;
use crate::math::dim::{Space, Triangle};
use crate::math::map3::{
    nearest_rotation_vector, polar, rotation, rotation_exp, rotation_log, sym_apply_eigen,
    sym_eigen,
};
use crate::mesh::tetrise::Tet;
use crate::method::interpolate::{Interpolator, consistent_rotation_vectors, tet_neighbours};

impl BlendDim for Space {
    const NO_ROTATION: DVec3 = DVec3::ZERO;

    fn extend(
        interpolator: &Interpolator<Space>,
        pose: &[DVec3],
        triangles: &[Triangle],
    ) -> Vec<DVec3> {
        interpolator.tetrisation().extend(pose, triangles)
    }

    fn edge_matrix(t: &Tet, v: &[DVec3]) -> DMat3 {
        DMat3::from_cols(v[t[1]] - v[t[0]], v[t[2]] - v[t[0]], v[t[3]] - v[t[0]])
    }

    fn inverse(m: DMat3) -> DMat3 {
        m.inverse()
    }

    fn determinant(m: DMat3) -> f64 {
        m.determinant()
    }

    /// Corners (1, 1, 1), (1, −1, −1), (−1, 1, −1), (−1, −1, 1) scaled to unit edges, z
    /// mirrored when needed for the sign.
    fn regular(positive: bool) -> DMat3 {
        let k = 1.0 / 8.0f64.sqrt();
        let m = DMat3::from_cols(
            DVec3::new(0.0, -2.0, -2.0) * k,
            DVec3::new(-2.0, 0.0, -2.0) * k,
            DVec3::new(-2.0, -2.0, 0.0) * k,
        );
        if (m.determinant() > 0.0) == positive {
            m
        } else {
            DMat3::from_diagonal(DVec3::new(1.0, 1.0, -1.0)) * m
        }
    }

    fn polar(m: DMat3) -> (DVec3, DMat3) {
        let (r, s) = polar(m);
        (rotation_log(r), s)
    }

    fn log_stretch(s: DMat3) -> DMat3 {
        let (lambda, v) = sym_eigen(s);
        sym_apply_eigen(lambda, v, |l| l.max(f64::MIN_POSITIVE).ln())
    }

    fn exp_symmetric(l: DMat3) -> DMat3 {
        let (lambda, v) = sym_eigen(l);
        sym_apply_eigen(lambda, v, f64::exp)
    }

    fn nearest(omega: DVec3, reference: DVec3) -> DVec3 {
        nearest_rotation_vector(omega, reference)
    }

    /// log of the rotation nearest to Σ exp(\[ω_i\]×).
    fn mean_rotation(vectors: &[DVec3]) -> DVec3 {
        let sum = vectors
            .iter()
            .fold(DMat3::ZERO, |s, w| s + rotation_exp(*w));
        rotation_log(rotation(sum))
    }

    fn relative(omega: DVec3, base: DVec3) -> DVec3 {
        rotation_log(rotation_exp(omega) * rotation_exp(base).transpose())
    }

    fn after(relative: DVec3, base: DVec3) -> DVec3 {
        base + relative
    }

    fn walk(interpolator: &Interpolator<Space>, vectors: &[DVec3]) -> Vec<DVec3> {
        consistent_rotation_vectors(vectors, &tet_neighbours(interpolator.elements()))
    }
}
