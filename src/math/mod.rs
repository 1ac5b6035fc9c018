//! The math layer: points, 2×2 and 3×3 maps, rotations, rigid fits, the sparse solve and
//! deterministic parallel sums. It imports nothing else of the crate.

pub mod dim;
pub mod geometry;
pub mod map2;
pub mod map3;
pub mod parallel;
pub(crate) mod point;
pub mod procrustes;
pub mod roots;
pub mod sparse;
