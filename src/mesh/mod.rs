//! The mesh layer: the validated pair of shapes on one connectivity, its topology, the
//! tetrisation of surfaces, rigid alignment and frame crossings. No file reading.

pub(crate) mod align;
pub mod boundary;
pub mod colour;
pub(crate) mod crossing;
pub(crate) mod normalisation;
pub mod pair;
pub mod shapes;
pub mod tetrise;
pub mod topology;
