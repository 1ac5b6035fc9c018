//! The dimension a morph lives in, as a type: [`Plane`] or [`Space`].
//!
//! The methods, records and renderers are written once over a `D: Dim` and instantiated for
//! both; what truly differs by dimension (signed area against signed volume, 2×2 against 3×3
//! maps, an angle against a rotation vector) is reached through the associated types and
//! functions here, or through a layer's own extension trait implemented in its `plane.rs` and
//! `space.rs` files. The dimension is chosen per input at run time, so it is a type parameter
//! rather than a cargo feature (docs/ARCHITECTURE.md, "2D and 3D once").

use std::f64::consts::TAU;
use std::fmt::Debug;
use std::ops::Mul;

use glam::{DMat2, DMat3, DVec2, DVec3};

use crate::math::geometry::centroid;
use crate::math::map3::{IDENTITY_ANGLE, rotation_exp, rotation_log};
use crate::math::parallel::sum_chunks;
use crate::math::point::Point;
use crate::math::procrustes::{plane_angle, space_rotation};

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
    type Map: Copy + Debug + PartialEq + Send + Sync + Mul<Self::Point, Output = Self::Point>;
    /// A rotation's coordinates: an angle in radians (plane) or a rotation vector (space).
    type Rotation: Copy + Debug + PartialEq + Send + Sync;
    /// The element the maps live on: a triangle (plane) or a tetrahedron (space).
    type Element: Copy + Debug + PartialEq + Eq + Send + Sync + AsRef<[usize]>;
    /// 2 or 3.
    const DIM: usize = <Self::Point as Point>::DIM;
    /// "2D" or "3D", as the summaries print it.
    const NAME: &'static str;

    /// The proper rotation R maximising Σ q̃ᵢ·R x̃ᵢ over the sets centred on `cx` and `cq`
    /// (Kabsch, summed in a fixed order): [`plane_angle`] or [`space_rotation`].
    fn best_rotation(
        x: &[Self::Point],
        q: &[Self::Point],
        cx: Self::Point,
        cq: Self::Point,
    ) -> Self::Map;

    /// The proper rigid motion minimising Σ ‖R(xᵢ − mean x) + mean q − qᵢ‖² (conventions §3).
    ///
    /// `x` and `q` must have the same length. Degenerate inputs (all points equal) give the
    /// identity rotation in the plane.
    fn fit_rigid(x: &[Self::Point], q: &[Self::Point]) -> RigidMotion<Self> {
        debug_assert_eq!(x.len(), q.len());
        let (cx, cq) = (centroid(x), centroid(q));
        RigidMotion {
            rotation: Self::best_rotation(x, q, cx, cq),
            from: cx,
            to: cq,
        }
    }

    /// The Procrustes distance d(X, Q) = min over proper rotations R and translations u of
    /// sqrt(mean ‖R xᵢ + u − qᵢ‖²) (conventions §4), computed from the fitted residuals (not
    /// from the cancellation-prone closed form), so it is accurate down to rounding of the
    /// coordinates.
    fn procrustes_distance(x: &[Self::Point], q: &[Self::Point]) -> f64 {
        if x.is_empty() {
            return 0.0;
        }
        let fit = Self::fit_rigid(x, q);
        let sum = sum_chunks(x.len(), |range| {
            range.fold(0.0, |s, i| s + (fit.apply(x[i]) - q[i]).length_squared())
        });
        (sum / x.len() as f64).sqrt()
    }

    /// The fraction `s` of a proper rotation taken `turns` extra full turns the same way:
    /// R(s·(φ + 2π·turns)) in the plane, φ ∈ (−π, π] the rotation's angle (the short way);
    /// exp(s·(θ + 2π·turns)·u) in space, θu the rotation's principal rotation vector (θ ∈ [0, π],
    /// [`crate::math::map3::rotation_log`]). `s` = 0 gives the identity, `s` = 1 with no turns
    /// `rotation` to rounding, and a negative `turns` turns the other way about the same axis
    /// (conventions §4, ending where the target is).
    ///
    /// In space the axis of a rotation within [`crate::math::map3::IDENTITY_ANGLE`] of the
    /// identity is rounding noise; its turns are then taken about z. A half-turn (φ = π, θ = π)
    /// goes the way the rotation's rounding says.
    fn rotation_power(rotation: Self::Map, s: f64, turns: i32) -> Self::Map;

    /// `points` moved by the proper rigid motion that best matches `x` onto `q` (Kabsch).
    fn align_onto(
        x: &[Self::Point],
        q: &[Self::Point],
        points: &[Self::Point],
    ) -> Vec<Self::Point> {
        Self::fit_rigid(x, q).apply_all(points)
    }
}

/// A rigid motion p ↦ R(p − from) + to, R a proper rotation, in the plane or in space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidMotion<D: Dim> {
    /// The rotation R (det R = +1).
    pub rotation: D::Map,
    /// The point that is rotated about (and moved to `to`).
    pub from: D::Point,
    /// Where `from` ends up.
    pub to: D::Point,
}

impl<D: Dim> RigidMotion<D> {
    /// Applies the motion to one point.
    pub fn apply(&self, p: D::Point) -> D::Point {
        self.rotation * (p - self.from) + self.to
    }

    /// Applies the motion to every point.
    pub fn apply_all(&self, points: &[D::Point]) -> Vec<D::Point> {
        points.iter().map(|&p| self.apply(p)).collect()
    }
}

impl RigidMotion<Plane> {
    /// The plane motion p ↦ R(angle)(p − from) + to, R built by [`crate::math::map2::rotation`].
    pub fn from_angle(angle: f64, from: DVec2, to: DVec2) -> Self {
        RigidMotion {
            rotation: crate::math::map2::rotation(angle),
            from,
            to,
        }
    }

    /// The rotation's angle in radians, in (−π, π].
    pub fn angle(&self) -> f64 {
        self.rotation.x_axis.y.atan2(self.rotation.x_axis.x)
    }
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

    fn best_rotation(x: &[DVec2], q: &[DVec2], cx: DVec2, cq: DVec2) -> DMat2 {
        crate::math::map2::rotation(plane_angle(x, q, cx, cq))
    }

    fn rotation_power(rotation: DMat2, s: f64, turns: i32) -> DMat2 {
        let phi = rotation.x_axis.y.atan2(rotation.x_axis.x);
        crate::math::map2::rotation(s * (phi + TAU * f64::from(turns)))
    }
}

impl Dim for Space {
    type Point = DVec3;
    type Map = DMat3;
    type Rotation = DVec3;
    type Element = Tet;
    const NAME: &'static str = "3D";

    fn best_rotation(x: &[DVec3], q: &[DVec3], cx: DVec3, cq: DVec3) -> DMat3 {
        space_rotation(x, q, cx, cq)
    }

    fn rotation_power(rotation: DMat3, s: f64, turns: i32) -> DMat3 {
        let w = rotation_log(rotation);
        if turns == 0 {
            return rotation_exp(w * s);
        }
        let theta = w.length();
        let axis = if theta < IDENTITY_ANGLE {
            DVec3::Z
        } else {
            w / theta
        };
        rotation_exp(axis * (s * (theta + TAU * f64::from(turns))))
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

    /// The largest entry of the difference of two maps given as columns.
    fn gap3(a: DMat3, b: DMat3) -> f64 {
        (a - b)
            .to_cols_array()
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()))
    }

    /// In the plane the power is the rotation by s·(φ + 2π·turns), φ taken the short way.
    #[test]
    fn plane_rotation_power_takes_the_short_way_and_the_turns() {
        let deg = std::f64::consts::PI / 180.0;
        // (the rotation's angle, its short-way angle φ ∈ (−π, π])
        for (angle, phi) in [(100.0, 100.0), (270.0, -90.0), (-200.0, 160.0), (0.0, 0.0)] {
            let r = DMat2::from_angle(angle * deg);
            for s in [0.0, 0.25, 0.5, 1.0] {
                for turns in [-1, 0, 1, 2] {
                    let want = DMat2::from_angle(s * (phi * deg + TAU * f64::from(turns)));
                    let got = Plane::rotation_power(r, s, turns);
                    let gap = (got - want)
                        .to_cols_array()
                        .iter()
                        .fold(0.0f64, |m, v| m.max(v.abs()));
                    assert!(gap < 1e-13, "{angle}° s {s} turns {turns}: {gap}");
                }
            }
            assert_eq!(Plane::rotation_power(r, 0.0, 3), DMat2::IDENTITY);
        }
    }

    /// In space the power turns by the fraction of the angle (plus turns) about the same axis.
    #[test]
    fn space_rotation_power_turns_about_the_rotation_axis() {
        let axis = DVec3::new(1.0, 2.0, 2.0) / 3.0;
        for angle in [0.3, 2.0, 3.1] {
            let r = DMat3::from_axis_angle(axis, angle);
            for s in [0.0, 0.3, 0.5, 1.0] {
                for turns in [-1, 0, 1] {
                    let want = DMat3::from_axis_angle(axis, s * (angle + TAU * f64::from(turns)));
                    let got = Space::rotation_power(r, s, turns);
                    assert!(gap3(got, want) < 1e-12, "{angle} s {s} turns {turns}");
                }
            }
        }
        // An angle beyond π is the short way round about the opposite axis.
        let r = DMat3::from_axis_angle(axis, 4.0);
        let half = Space::rotation_power(r, 0.5, 0);
        assert!(gap3(half, DMat3::from_axis_angle(-axis, 0.5 * (TAU - 4.0))) < 1e-12);
        // The identity's turns are about z.
        let quarter = Space::rotation_power(DMat3::IDENTITY, 0.25, 1);
        assert!(gap3(quarter, DMat3::from_rotation_z(TAU / 4.0)) < 1e-14);
        assert!(
            gap3(
                Space::rotation_power(DMat3::IDENTITY, 0.7, 0),
                DMat3::IDENTITY
            ) < 1e-15
        );
    }
}
