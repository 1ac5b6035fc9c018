//! Errors of compatible meshing: every defect of the input is named precisely (which shape,
//! which ring, which segment), so a caller can report it or repair it.

use thiserror::Error;

use crate::mesh::pair::Side;

/// Names a ring of a region: the outer ring or hole `h`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum RingId {
    /// The outer boundary.
    Outer,
    /// Hole number `h` (0-based, in the order given).
    Hole(usize),
}

impl std::fmt::Display for RingId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RingId::Outer => f.write_str("outer ring"),
            RingId::Hole(h) => write!(f, "hole {h}"),
        }
    }
}

/// Why a compatible mesh could not be built.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum MeshError {
    /// The two regions have different numbers of holes.
    #[error("hole count mismatch: source has {source_holes} holes, target has {target_holes}")]
    HoleCountMismatch {
        /// Holes of the source region.
        source_holes: usize,
        /// Holes of the target region.
        target_holes: usize,
    },
    /// Corresponding rings have different numbers of points.
    #[error(
        "point count mismatch on the {ring}: source has {source_points}, target has {target_points}"
    )]
    PointCountMismatch {
        /// The ring whose counts differ.
        ring: RingId,
        /// Its point count in the source.
        source_points: usize,
        /// Its point count in the target.
        target_points: usize,
    },
    /// A ring has fewer than three points.
    #[error("{shape} {ring} has {points} points; a ring needs at least 3")]
    TooFewPoints {
        /// The shape.
        shape: Side,
        /// The ring.
        ring: RingId,
        /// Its point count.
        points: usize,
    },
    /// The regions together have more boundary points than this module accepts.
    #[error("{points} boundary points per shape exceed the limit of {limit}")]
    TooManyPoints {
        /// Boundary points of one shape (all rings).
        points: usize,
        /// The limit, [`MAX_BOUNDARY_POINTS`](crate::input::meshing::MAX_BOUNDARY_POINTS).
        limit: usize,
    },
    /// A coordinate is NaN or infinite.
    #[error("{shape} {ring} point {point} has a non-finite coordinate")]
    NonFinite {
        /// The shape.
        shape: Side,
        /// The ring.
        ring: RingId,
        /// The point index within the ring.
        point: usize,
    },
    /// Two consecutive points of a ring coincide (a segment of zero length).
    #[error(
        "{shape} {ring} segment {segment} has zero length (points {segment} and the next coincide)"
    )]
    ZeroLengthSegment {
        /// The shape.
        shape: Side,
        /// The ring.
        ring: RingId,
        /// The segment index (from point `segment` to the next).
        segment: usize,
    },
    /// Two segments of the boundary touch or cross (a ring crossing itself or another ring).
    #[error(
        "{shape} boundary crosses itself: {ring_a} segment {segment_a} meets {ring_b} segment {segment_b}"
    )]
    Crossing {
        /// The shape.
        shape: Side,
        /// The ring of the first segment.
        ring_a: RingId,
        /// The first segment (from its point `segment_a` to the next).
        segment_a: usize,
        /// The ring of the second segment.
        ring_b: RingId,
        /// The second segment.
        segment_b: usize,
    },
    /// A ring runs the wrong way round (outer must be counter-clockwise, holes clockwise).
    #[error(
        "{shape} {ring} is oriented the wrong way (outer must be counter-clockwise, holes clockwise)"
    )]
    WrongOrientation {
        /// The shape.
        shape: Side,
        /// The ring.
        ring: RingId,
    },
    /// A hole is not inside the outer ring.
    #[error("{shape} hole {hole} is not inside the outer ring")]
    HoleOutside {
        /// The shape.
        shape: Side,
        /// The hole.
        hole: usize,
    },
    /// A hole lies inside another hole.
    #[error("{shape} hole {inner} lies inside hole {outer}")]
    NestedHoles {
        /// The shape.
        shape: Side,
        /// The hole inside.
        inner: usize,
        /// The hole around it.
        outer: usize,
    },
    /// The overlay would need more Steiner vertices than this module accepts.
    #[error(
        "the overlay needs more than {limit} Steiner vertices (the shapes are too dissimilar for their point count)"
    )]
    TooComplex {
        /// The limit, [`MAX_STEINER_VERTICES`](crate::input::meshing::MAX_STEINER_VERTICES).
        limit: usize,
    },
    /// Floating-point rounding left a triangle that is not strictly positive; the input is
    /// valid but too close to degenerate (e.g. nearly collinear points at the scale of 1e-12).
    #[error("numerically degenerate input: {what}")]
    Degenerate {
        /// What failed.
        what: String,
    },
    /// No parts were given.
    #[error("no parts to mesh")]
    NoParts,
    /// A defect of one part of a shape of several parts.
    #[error("part {part}: {defect}")]
    InPart {
        /// The part, 0-based in the given order.
        part: usize,
        /// What is wrong with it.
        defect: Box<MeshError>,
    },
    /// A defect of shape `shape` of N, found checking it against shape 0 (which the defect
    /// calls the source; shape `shape` is the target).
    #[error("shape {shape} (checked against shape 0 as source, itself as target): {defect}")]
    InShapes {
        /// The shape, 0-based in the given order.
        shape: usize,
        /// What is wrong with it.
        defect: Box<MeshError>,
    },
    /// The shapes of an N-shape meshing have different numbers of parts.
    #[error("shape {shape} has {parts} parts but shape 0 has {expected}")]
    PartCountMismatch {
        /// The shape, 0-based.
        shape: usize,
        /// Its part count.
        parts: usize,
        /// Shape 0's part count.
        expected: usize,
    },
    /// The quality stage refused the initial mesh (a bug: the overlay's output is valid).
    #[error("the quality stage refused the initial mesh: {0}")]
    Improve(#[from] crate::input::meshing::improve::ImproveError),
}
