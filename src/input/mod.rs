//! The input layer: every way a pair comes in (pair files, outlines, SVG, OBJ, the built-in
//! examples) and the compatible meshing that turns two outlines into one pair.

pub mod builtin;
pub mod correspond;
pub mod cut;
pub mod fit;
pub mod hub;
pub mod meshing;
pub mod obj;
pub mod outline;
pub mod pair_file;
pub mod partner;
pub mod prepare;
pub mod read;
pub mod sample;
pub mod shapes_file;
pub mod svg;
pub mod trajectory_file;
pub mod triangulate;
