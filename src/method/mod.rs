//! The method layer: the simulator with its energy terms and steppers, and the affine-map
//! interpolation.

pub mod energy;
pub mod energy3;
pub mod interpolate;
pub mod interpolate3;
pub mod simulate;
pub mod simulate3;
pub mod stepper;
