//! The record layer: what a method produces (the trajectory of frames and its summary) and how
//! frames are chosen from the iterates.

pub mod frames;
pub mod trajectory;
