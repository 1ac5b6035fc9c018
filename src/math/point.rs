//! The one trait that lets 2D and 3D share code: a point (or vector) of the plane or of space.
//!
//! Pairs, trajectories, frame selection, steppers and the generic geometry helpers are written
//! once over [`Point`]; the math that differs by dimension (2×2 or 3×3 maps, rendering) lives in
//! its own modules. `DVec2` and `DVec3` implement it.

use std::fmt::Debug;
use std::ops::{Add, AddAssign, Div, Index, IndexMut, Mul, Neg, Sub, SubAssign};

use glam::{DVec2, DVec3};
use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::math::dim::{Dim, Plane, Space, Triangle};

/// A point of the plane (`DVec2`) or of space (`DVec3`), in `f64`.
pub trait Point:
    Copy
    + Debug
    + PartialEq
    + Send
    + Sync
    + Serialize
    + DeserializeOwned
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + Index<usize, Output = f64>
    + IndexMut<usize>
    + 'static
{
    /// The dimension this point lives in ([`Plane`] or [`Space`]), so that code generic over
    /// the point type reaches the dimension's maps and rigid fits (`P::Dim::fit_rigid`).
    type Dim: Dim<Point = Self>;
    /// The number of coordinates: 2 or 3.
    const DIM: usize;
    /// The origin.
    const ZERO: Self;
    /// The dot product.
    fn dot(self, other: Self) -> f64;
    /// The squared length.
    fn length_squared(self) -> f64 {
        self.dot(self)
    }
    /// True when every coordinate is finite.
    fn is_finite(self) -> bool;
    /// The largest coordinate magnitude.
    fn max_abs(self) -> f64;
    /// The coordinates, x first.
    fn coords(self) -> Vec<f64>;
    /// The area of triangle `t` of `points`: signed (counter-clockwise positive) in the plane,
    /// unsigned in space, where a triangle has no orientation of its own.
    fn triangle_area(points: &[Self], t: Triangle) -> f64;
}

impl Point for DVec2 {
    type Dim = Plane;
    const DIM: usize = 2;
    const ZERO: Self = DVec2::ZERO;
    fn dot(self, other: Self) -> f64 {
        DVec2::dot(self, other)
    }
    fn is_finite(self) -> bool {
        DVec2::is_finite(self)
    }
    fn max_abs(self) -> f64 {
        self.abs().max_element()
    }
    fn coords(self) -> Vec<f64> {
        self.to_array().to_vec()
    }
    fn triangle_area(points: &[Self], t: Triangle) -> f64 {
        // The formula of `geometry::signed_area`, written here so that the point type does not
        // depend on the geometry helpers (which depend on it).
        let [a, b, c] = t.map(|i| points[i]);
        let (u, v) = (b - a, c - a);
        0.5 * (u.x * v.y - u.y * v.x)
    }
}

impl Point for DVec3 {
    type Dim = Space;
    const DIM: usize = 3;
    const ZERO: Self = DVec3::ZERO;
    fn dot(self, other: Self) -> f64 {
        DVec3::dot(self, other)
    }
    fn is_finite(self) -> bool {
        DVec3::is_finite(self)
    }
    fn max_abs(self) -> f64 {
        self.abs().max_element()
    }
    fn coords(self) -> Vec<f64> {
        self.to_array().to_vec()
    }
    fn triangle_area(points: &[Self], t: Triangle) -> f64 {
        let [a, b, c] = t.map(|i| points[i]);
        0.5 * (b - a).cross(c - a).length()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn areas_in_the_plane_are_signed_and_in_space_unsigned() {
        let plane = [DVec2::ZERO, DVec2::new(2.0, 0.0), DVec2::new(0.0, 3.0)];
        assert_eq!(DVec2::triangle_area(&plane, [0, 1, 2]), 3.0);
        assert_eq!(DVec2::triangle_area(&plane, [0, 2, 1]), -3.0);
        let space = plane.map(|p| DVec3::new(p.x, 0.0, p.y));
        assert_eq!(DVec3::triangle_area(&space, [0, 1, 2]), 3.0);
        assert_eq!(DVec3::triangle_area(&space, [0, 2, 1]), 3.0);
    }
}
