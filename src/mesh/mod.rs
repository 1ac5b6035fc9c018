//! The mesh layer: the validated pair of shapes on one connectivity, its topology, the
//! tetrisation of surfaces, rigid alignment and frame crossings. No file reading.

pub mod align;
pub mod crossing;
pub mod normalisation;
pub mod pair;
pub mod tetrise;
pub mod topology;
