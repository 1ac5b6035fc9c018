//! The record layer: what a method produces (the trajectory of frames and its summary) and how
//! frames are chosen from the iterates; the energy terms as named values and the energy log's row.

pub mod frames;
pub mod log;
pub(crate) mod terms;
pub mod trajectory;
