//! Morphs through several key shapes and weighted blends of N shapes with one connectivity
//! (docs/conventions.md §7), written once over the dimension like the interpolator
//! ([`crate::method::interpolate`]).
//!
//! * [`Keys`] (`keys.rs`): a keyframe sequence through K ≥ 2 shapes. Every key is described
//!   relative to key 0 by the interpolator's local maps A_k = R_k S_k (conventions §2), in the
//!   coordinates of the chosen [`Interp`](crate::method::interpolate::Interp): rotation
//!   angle / vector with S (polar), with log S (exp), or A itself (linear). The rotations are
//!   made consistent along the sequence (each key's walk continued from the previous key's). A
//!   C¹ cubic Hermite spline ([`Spline`]: Catmull–Rom tangents for non-uniform key times,
//!   one-sided at the ends) runs through the keys in those coordinates, and each frame is the
//!   interpolator's global solve of the spline's maps, placed on the spline through the keys'
//!   centroids. With two keys the spline is the straight line and a run is today's pair
//!   interpolation.
//! * [`Blend`] (`weights.rs`): a weighted blend of N shapes. Each shape's element frame is
//!   measured against a fixed regular element (no input is the base of the blend): its
//!   rotation and log-stretch are blended with the weights, then solved for with the
//!   interpolator's normal matrix, so permuting the inputs with their weights gives the same
//!   shape.
//!
//! What differs between the plane and space (edge matrices, the regular element, the symmetric
//! log and exp, the rotation walk) is [`BlendDim`], implemented in `plane.rs` and `space.rs`.

use std::ops::{Add, Mul, Sub};

use crate::math::dim::Triangle;
use crate::method::interpolate::{InterpolateDim, Interpolator};

mod keys;
mod plane;
mod space;
mod weights;

#[cfg(test)]
mod tests;

pub use keys::{KeyTimes, Keys, interpolate_keys};
pub use weights::{Blend, blend_centroids};

/// What keys and blends need of a dimension beyond [`InterpolateDim`]. Implemented for
/// `Plane` and `Space` in this module's `plane.rs` and `space.rs`.
pub trait BlendDim:
    InterpolateDim<
    Rotation: Copy
                  + Send
                  + Sync
                  + Add<Output = Self::Rotation>
                  + Sub<Output = Self::Rotation>
                  + Mul<f64, Output = Self::Rotation>,
>
{
    /// The zero rotation (angle 0, vector 0).
    const NO_ROTATION: Self::Rotation;

    /// A pose with the ghost vertices the interpolator's elements need (space's tetrisation
    /// placed on that pose; the plane has none).
    fn extend(
        interpolator: &Interpolator<Self>,
        pose: &[Self::Point],
        triangles: &[Triangle],
    ) -> Vec<Self::Point>;
    /// The edge matrix E_X of an element in the (extended) vertices `v`.
    fn edge_matrix(element: &Self::Element, v: &[Self::Point]) -> Self::Map;
    /// M⁻¹.
    fn inverse(m: Self::Map) -> Self::Map;
    /// det M.
    fn determinant(m: Self::Map) -> f64;
    /// The edge matrix of a regular element (equilateral triangle, regular tetrahedron) with
    /// unit edges, of positive determinant or, when `positive` is false, its mirror image.
    fn regular(positive: bool) -> Self::Map;
    /// The principal rotation (angle in (−π, π], vector of length ≤ π) and stretch of M = R S.
    fn polar(m: Self::Map) -> (Self::Rotation, Self::Map);
    /// log S of a symmetric positive definite S.
    fn log_stretch(s: Self::Map) -> Self::Map;
    /// exp L of a symmetric L.
    fn exp_symmetric(l: Self::Map) -> Self::Map;
    /// The representative of `rotation`'s class (the same rotation) nearest to `reference`.
    fn nearest(rotation: Self::Rotation, reference: Self::Rotation) -> Self::Rotation;
    /// A rotation every order of `rotations` gives alike: the chordal mean (the rotation of
    /// Σ R_i), principal.
    fn mean_rotation(rotations: &[Self::Rotation]) -> Self::Rotation;
    /// The principal rotation taking `base` to `rotation` (θ − θ_b wrapped in the plane,
    /// log(R Rᵦᵀ) in space).
    fn relative(rotation: Self::Rotation, base: Self::Rotation) -> Self::Rotation;
    /// A representative of `relative` applied after `base`, used only as a reference for
    /// [`BlendDim::nearest`]: θ_b + φ in the plane (exact), ω_b + ρ in space (exact when the
    /// axes agree, near enough to pick a representative otherwise).
    fn after(relative: Self::Rotation, base: Self::Rotation) -> Self::Rotation;
    /// The interpolator's consistency walk over `rotations` (one per element): each
    /// component's lowest-indexed element keeps its value, the others are unwrapped from
    /// their neighbours (conventions §2).
    fn walk(interpolator: &Interpolator<Self>, rotations: &[Self::Rotation])
    -> Vec<Self::Rotation>;
}

/// A C¹ cubic Hermite spline through values at increasing key times t_0 < … < t_{K−1}
/// (docs/conventions.md §7): inner tangents are the Catmull–Rom tangents for non-uniform
/// times, m_j = (h_{j−1} d_j + h_j d_{j−1}) / (h_{j−1} + h_j) with h_j = t_{j+1} − t_j and the
/// secants d_j = (p_{j+1} − p_j) / h_j (exact on quadratics), and the end tangents are the
/// end secants, so that with two keys the curve is the straight line p_0 + s (p_1 − p_0).
/// Outside [t_0, t_{K−1}] the end segments' cubics continue.
#[derive(Clone, Debug, PartialEq)]
pub struct Spline {
    times: Vec<f64>,
}

/// Where a time falls: segment j, the fraction s along it and its length h.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Place {
    j: usize,
    s: f64,
    h: f64,
    /// The Hermite weights of (m_j − d) and (m_{j+1} − d), times h.
    h10: f64,
    h11: f64,
}

impl Spline {
    /// A spline over `times` (at least two, finite and strictly increasing: checked by the
    /// caller, [`KeyTimes::resolve`]).
    pub fn new(times: Vec<f64>) -> Spline {
        Spline { times }
    }

    /// The key times.
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// The segment of time `t` and its Hermite weights.
    pub(crate) fn place(&self, t: f64) -> Place {
        let k = self.times.len();
        let j = self.times[1..k - 1]
            .iter()
            .take_while(|&&tj| tj <= t)
            .count();
        let h = self.times[j + 1] - self.times[j];
        let s = (t - self.times[j]) / h;
        Place {
            j,
            s,
            h,
            h10: h * (s * s * s - 2.0 * s * s + s),
            h11: h * (s * s * s - s * s),
        }
    }

    /// The tangent dp/dt at every key of `values` (one value per key).
    pub fn tangents<T>(&self, values: &[T]) -> Vec<T>
    where
        T: Copy + Add<Output = T> + Sub<Output = T> + Mul<f64, Output = T>,
    {
        let k = values.len();
        let h: Vec<f64> = self.times.windows(2).map(|w| w[1] - w[0]).collect();
        let d: Vec<T> = (0..k - 1)
            .map(|j| (values[j + 1] - values[j]) * (1.0 / h[j]))
            .collect();
        (0..k)
            .map(|j| {
                if j == 0 {
                    d[0]
                } else if j == k - 1 {
                    d[k - 2]
                } else {
                    (d[j] * h[j - 1] + d[j - 1] * h[j]) * (1.0 / (h[j - 1] + h[j]))
                }
            })
            .collect()
    }

    /// The value at `place` from the keys' `values` and `tangents`:
    /// p_j + s (p_{j+1} − p_j) + h [h₁₀(s) (m_j − d) + h₁₁(s) (m_{j+1} − d)], the Hermite
    /// cubic written so that equal tangents and secant leave exactly the straight line.
    pub(crate) fn at<T>(place: &Place, values: &[T], tangents: &[T]) -> T
    where
        T: Copy + Add<Output = T> + Sub<Output = T> + Mul<f64, Output = T>,
    {
        let j = place.j;
        let delta = values[j + 1] - values[j];
        let d = delta * (1.0 / place.h);
        values[j]
            + delta * place.s
            + (tangents[j] - d) * place.h10
            + (tangents[j + 1] - d) * place.h11
    }

    /// The value at time `t` (for one series; see [`Spline::tangents`]).
    pub fn value<T>(&self, values: &[T], tangents: &[T], t: f64) -> T
    where
        T: Copy + Add<Output = T> + Sub<Output = T> + Mul<f64, Output = T>,
    {
        Spline::at(&self.place(t), values, tangents)
    }
}
