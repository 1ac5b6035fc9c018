//! Compatible meshing: one triangulation, with interior Steiner vertices, that is valid in two
//! shapes whose boundaries correspond point by point.
//!
//! [`initial_mesh`] builds such a mesh for *every* valid corresponding pair of regions (with
//! holes), including pairs that have no compatible triangulation without Steiner points: it
//! cuts the holes open with bridges (module `bridge`, after Babikov, Souvaine & Wenger
//! 1997), triangulates each shape on its own with only its boundary points (ear clipping and
//! Delaunay flips), flips both towards fewer crossings, and overlays the two triangulations
//! combinatorially (Aronov, Seidel & Souvaine 1993): each crossing becomes a Steiner vertex,
//! each overlay cell is convex in both shapes and is fanned. Triangle quality is raw; a later
//! stage improves it. [`check_mesh`] checks the invariants independently.
//!
//! Guarantee (for inputs within [`MAX_BOUNDARY_POINTS`] and [`MAX_STEINER_VERTICES`]): every
//! triangle is counter-clockwise in both shapes by a clear margin (twice its area exceeds
//! `1e-10` times its longest edge squared), each ring segment is in exactly one triangle and
//! every other edge in exactly two, and the areas add up to each region's area. Where
//! floating point cannot deliver that (input points collinear to within about `1e-10`
//! relative, beyond what the tolerances absorb), [`MeshError::Degenerate`] is returned, never
//! an invalid mesh.
//!
//! For N shapes at once, [`initial_meshes`] overlays all N shapes' own triangulations in an
//! exact common domain and [`compatible_meshes`] improves the result in all N together
//! ([`improve::improve_shapes`]); [`check_shapes`] checks it (docs/meshing.md §4.4).

use glam::DVec2;

/// A closed ring of points, the closing point not repeated.
pub type Ring = Vec<DVec2>;

/// One connected part of a plane shape: its outer boundary and its holes (y up).
///
/// The outer ring runs counter-clockwise (positive shoelace area), every hole clockwise.
#[derive(Clone, Debug, PartialEq)]
pub struct Region {
    /// The outer boundary, counter-clockwise.
    pub outer: Ring,
    /// The holes, each clockwise, each strictly inside `outer` and outside the others.
    pub holes: Vec<Ring>,
}

impl Region {
    /// Its area: the outer ring's less the holes' (holes run clockwise, so their signed areas
    /// are negative).
    pub fn area(&self) -> f64 {
        crate::math::geometry::polygon_area(&self.outer)
            + self
                .holes
                .iter()
                .map(|h| crate::math::geometry::polygon_area(h))
                .sum::<f64>()
    }
}

/// One triangulation shared by two shapes, valid (every triangle positively oriented, so no
/// overlap) in both.
///
/// Vertex numbering: vertices `0..boundary` are the boundary points, ring after ring in the
/// order the rings were given (outer ring, then hole 0, hole 1, ...), each ring in its own
/// point order; so the end frames' outlines are exactly the input rings. Vertices
/// `boundary..` are Steiner vertices, which have a position in each shape of their own.
#[derive(Clone, Debug, PartialEq)]
pub struct CompatibleMesh {
    /// Positions in the source shape.
    pub source: Vec<DVec2>,
    /// Positions in the target shape (same length).
    pub target: Vec<DVec2>,
    /// Shared triangles, each counter-clockwise in both shapes.
    pub triangles: Vec<[usize; 3]>,
    /// How many of the first vertices are boundary points (fixed; never moved or removed).
    pub boundary: usize,
}

/// One triangulation shared by N shapes, valid (every triangle positively oriented) in all.
///
/// Numbered as [`CompatibleMesh`]: boundary points first (ring after ring, in the given
/// order), then Steiner vertices, which have a position in every shape.
#[derive(Clone, Debug, PartialEq)]
pub struct CompatibleShapes {
    /// Positions per shape, each of the same length.
    pub positions: Vec<Vec<DVec2>>,
    /// Shared triangles, each counter-clockwise in every shape.
    pub triangles: Vec<[usize; 3]>,
    /// How many of the first vertices are boundary points (fixed; never moved or removed).
    pub boundary: usize,
}

mod bridge;
mod check;
mod compatible;
mod error;
mod geom;
pub mod improve;
mod overlay;
mod overlay_n;
mod polygon;
pub mod quality;
#[cfg(test)]
#[allow(dead_code)]
pub(crate) mod testkit;
mod topology;
mod validate;

pub use check::{MeshDefect, check_mesh, check_shapes};
pub use compatible::{
    MeshOptions, VERTICES_PER_BOUNDARY_POINT, compatible_mesh, compatible_meshes,
};
pub use error::{MeshError, RingId};
pub use overlay::{
    OverlayOptions, OverlayStats, initial_mesh, initial_mesh_with, initial_mesh_with_stats,
};
pub use overlay_n::{OverlayStatsN, initial_meshes};
pub use polygon::triangulate_polygon;

/// Most boundary points (all rings of one region together) that [`initial_mesh`] accepts;
/// checked before any heavy work. The overlay can need `O(n²)` Steiner points for very
/// dissimilar shapes, so this keeps the worst case bounded (20,000 covers detailed outlines
/// many times over; real pairs at 400–2,000 points need a few hundred to a few thousand).
pub const MAX_BOUNDARY_POINTS: usize = 20_000;

/// Most Steiner points (crossings of the two shapes' own triangulations) that
/// [`initial_mesh`] will create before giving up with [`MeshError::TooComplex`].
pub const MAX_STEINER_VERTICES: usize = 2_000_000;
