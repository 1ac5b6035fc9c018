//! The plane's side of keys and blends: 2×2 edge matrices, the equilateral triangle, angles
//! unwrapped by 2π, and the interpolator's angle walk.

use std::f64::consts::TAU;

use glam::{DMat2, DVec2};

use super::BlendDim;
use crate::math::dim::{Plane, Triangle};
use crate::math::map2::{polar, sym_apply};
use crate::method::interpolate::{Interpolator, consistent_angles};

impl BlendDim for Plane {
    const NO_ROTATION: f64 = 0.0;

    fn extend(_: &Interpolator<Plane>, pose: &[DVec2], _: &[Triangle]) -> Vec<DVec2> {
        pose.to_vec()
    }

    fn edge_matrix(t: &Triangle, v: &[DVec2]) -> DMat2 {
        DMat2::from_cols(v[t[1]] - v[t[0]], v[t[2]] - v[t[0]])
    }

    fn inverse(m: DMat2) -> DMat2 {
        m.inverse()
    }

    fn determinant(m: DMat2) -> f64 {
        m.determinant()
    }

    /// Corners (0, 0), (1, 0), (1/2, ±√3/2).
    fn regular(positive: bool) -> DMat2 {
        let h = 0.75f64.sqrt();
        DMat2::from_cols(
            DVec2::new(1.0, 0.0),
            DVec2::new(0.5, if positive { h } else { -h }),
        )
    }

    fn polar(m: DMat2) -> (f64, DMat2) {
        polar(m)
    }

    fn log_stretch(s: DMat2) -> DMat2 {
        sym_apply(s, |l| l.max(f64::MIN_POSITIVE).ln())
    }

    fn exp_symmetric(l: DMat2) -> DMat2 {
        sym_apply(l, f64::exp)
    }

    fn nearest(theta: f64, reference: f64) -> f64 {
        theta + TAU * ((reference - theta) / TAU).round()
    }

    /// atan2(Σ sin θ_i, Σ cos θ_i).
    fn mean_rotation(angles: &[f64]) -> f64 {
        let (s, c) = angles.iter().fold((0.0, 0.0), |(s, c), a| {
            let (sa, ca) = a.sin_cos();
            (s + sa, c + ca)
        });
        s.atan2(c)
    }

    fn relative(theta: f64, base: f64) -> f64 {
        Self::nearest(theta - base, 0.0)
    }

    fn after(relative: f64, base: f64) -> f64 {
        base + relative
    }

    fn walk(interpolator: &Interpolator<Plane>, angles: &[f64]) -> Vec<f64> {
        consistent_angles(angles, interpolator.elements(), 0)
    }
}
