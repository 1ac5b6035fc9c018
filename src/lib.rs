//! shapemorph: morph one 2D shape into another.
pub mod animation;
pub mod error;
pub mod geometry;
pub mod pair;
pub mod render;

pub use error::{Error, Result};
pub use pair::{Pair, PairError, Triangle};
