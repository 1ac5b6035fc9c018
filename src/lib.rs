//! shapemorph: morph one 2D shape into another.
pub mod align;
pub mod animation;
pub mod builtin;
pub mod demo;
pub mod energy;
pub mod error;
pub mod frames;
pub mod geometry;
pub mod map2;
pub mod output;
pub mod pair;
pub mod parallel;
pub mod procrustes;
pub mod render;
pub mod simulate;
pub mod stepper;
pub mod topology;
pub mod trajectory;

pub use error::{Error, Result};
pub use pair::{Pair, PairError, Triangle};
