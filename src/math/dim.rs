//! The dimension a morph lives in, as a type: [`Plane`] or [`Space`].
//!
//! The methods, records and renderers are written once over a `D: Dim` and instantiated for
//! both; what truly differs by dimension (signed area against signed volume, 2×2 against 3×3
//! maps, an angle against a rotation vector) is reached through the associated types and
//! functions here, or through a layer's own extension trait implemented in its `plane.rs` and
//! `space.rs` files. The dimension is chosen per input at run time, so it is a type parameter
//! rather than a cargo feature (docs/ARCHITECTURE.md, "2D and 3D once").

use std::fmt::Debug;

use glam::{DMat2, DMat3, DVec2, DVec3};

use crate::math::point::Point;
use crate::math::procrustes::{fit_rigid, fit_rigid3, procrustes_distance, procrustes_distance3};

/// A triangle as three 0-based vertex indices (counter-clockwise in the plane).
pub type Triangle = [usize; 3];

/// A tetrahedron as four 0-based indices into the extended vertex list (mesh vertices, then
/// ghosts), positively oriented: det [v₁ − v₀, v₂ − v₀, v₃ − v₀] > 0.
pub type Tet = [usize; 4];

/// The plane or space: the point, map, rotation and element types of a dimension.
pub trait Dim: Copy + Debug + Default + PartialEq + Eq + Send + Sync + 'static {
    /// A point or vector: `DVec2` or `DVec3`.
    type Point: Point;
    /// A linear map: `DMat2` or `DMat3`.
    type Map: Copy + Debug + PartialEq + Send + Sync;
    /// A rotation's coordinates: an angle in radians (plane) or a rotation vector (space).
    type Rotation: Copy + Debug + PartialEq + Send + Sync;
    /// The element the maps live on: a triangle (plane) or a tetrahedron (space).
    type Element: Copy + Debug + PartialEq + Eq + Send + Sync + AsRef<[usize]>;
    /// 2 or 3.
    const DIM: usize = <Self::Point as Point>::DIM;
    /// "2D" or "3D", as the summaries print it.
    const NAME: &'static str;

    /// The Procrustes distance of `x` to `q` over proper rotations and translations:
    /// sqrt(mean ‖R xᵢ + u − qᵢ‖²), from the fitted residuals.
    fn procrustes_distance(x: &[Self::Point], q: &[Self::Point]) -> f64;

    /// `points` moved by the proper rigid motion that best matches `x` onto `q` (Kabsch).
    fn align_onto(x: &[Self::Point], q: &[Self::Point], points: &[Self::Point])
    -> Vec<Self::Point>;
}

/// The plane: points `DVec2`, maps `DMat2`, rotations by an angle, triangles.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Plane;

/// Space: points `DVec3`, maps `DMat3`, rotation vectors, tetrahedra of a tetrised mesh.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Space;

impl Dim for Plane {
    type Point = DVec2;
    type Map = DMat2;
    type Rotation = f64;
    type Element = Triangle;
    const NAME: &'static str = "2D";

    fn procrustes_distance(x: &[DVec2], q: &[DVec2]) -> f64 {
        procrustes_distance(x, q)
    }

    fn align_onto(x: &[DVec2], q: &[DVec2], points: &[DVec2]) -> Vec<DVec2> {
        fit_rigid(x, q).apply_all(points)
    }
}

impl Dim for Space {
    type Point = DVec3;
    type Map = DMat3;
    type Rotation = DVec3;
    type Element = Tet;
    const NAME: &'static str = "3D";

    fn procrustes_distance(x: &[DVec3], q: &[DVec3]) -> f64 {
        procrustes_distance3(x, q)
    }

    fn align_onto(x: &[DVec3], q: &[DVec3], points: &[DVec3]) -> Vec<DVec3> {
        fit_rigid3(x, q).apply_all(points)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Both dimensions measure a rigidly moved copy at distance 0 and align it back.
    #[test]
    fn a_rigid_copy_is_at_distance_zero_in_both_dimensions() {
        let q2 = [DVec2::ZERO, DVec2::X, DVec2::new(0.3, 2.0)];
        let r = DMat2::from_angle(1.1);
        let x2: Vec<DVec2> = q2.iter().map(|&p| r * p + DVec2::new(4.0, -1.0)).collect();
        assert!(Plane::procrustes_distance(&x2, &q2) < 1e-12);
        let back = Plane::align_onto(&x2, &q2, &x2);
        assert!(
            back.iter()
                .zip(&q2)
                .all(|(a, b)| (*a - *b).length() < 1e-12)
        );

        let q3 = [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::new(0.2, 0.3, 1.5)];
        let r3 = DMat3::from_axis_angle(DVec3::new(1.0, 2.0, 2.0) / 3.0, 0.7);
        let x3: Vec<DVec3> = q3.iter().map(|&p| r3 * p + DVec3::Z).collect();
        assert!(Space::procrustes_distance(&x3, &q3) < 1e-12);
        let back = Space::align_onto(&x3, &q3, &x3);
        assert!(
            back.iter()
                .zip(&q3)
                .all(|(a, b)| (*a - *b).length() < 1e-12)
        );
        assert_eq!((Plane::DIM, Space::DIM), (2, 3));
    }
}
