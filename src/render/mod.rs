//! The render layer: pictures in memory — the plane and space renderers, distortion colours,
//! energy plots, labels, GIF encoding, vector (SVG) pictures and the HTML viewer's page.

pub mod animation;
pub mod distortion;
pub mod html;
pub mod label;
pub mod plane;
pub mod plot;
pub mod scene;
pub mod space;
pub mod vector;
