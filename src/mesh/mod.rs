//! Compatible meshing: one triangulation, with interior Steiner vertices, that is valid in two
//! shapes whose boundaries correspond point by point.
//!
//! (Interface shared by the meshing work; the real module docs come with the code.)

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
