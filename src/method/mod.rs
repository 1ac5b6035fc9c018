//! The method layer: the simulator with its energy terms and steppers, and the affine-map
//! interpolation.

pub mod blend;
pub mod energy;
pub mod interpolate;
pub mod simulate;
pub mod stepper;
