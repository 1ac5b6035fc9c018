//! The render layer: pictures in memory — the plane and space renderers, distortion colours,
//! energy plots, labels, GIF encoding and vector (SVG) pictures.

pub mod animation;
pub mod distortion;
pub mod label;
pub mod plane;
pub mod plot;
pub mod scene;
pub mod space;
pub mod vector;
