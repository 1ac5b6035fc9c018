//! The record layer: what a method produces (the trajectory of frames and its summary) and how
//! frames are chosen from the iterates (or interpolated between them) and placed on the target;
//! the energy terms as named values and the energy log's row; the fill colours a run carries.

pub mod colours;
pub mod frames;
pub mod log;
pub mod placement;
pub(crate) mod terms;
pub mod trajectory;
