//! The method layer: the simulator with its energy terms and steppers, and the affine-map
//! interpolation.

pub mod energy;
pub mod energy3;
pub mod interpolate;
pub mod simulate;
pub mod simulate3;
pub mod stepper;

/// The 3D interpolation's old names, now [`interpolate`] over [`crate::math::dim::Space`].
#[doc(hidden)]
pub mod interpolate3 {
    // SHIM(issue12): the whole module; callers move to `method::interpolate`.
    use crate::error::Result;
    use crate::math::dim::Space;
    use crate::mesh::pair::Pair3;

    pub use super::interpolate::{
        DEGENERATE_VOLUME_RATIO, add_turns, consistent_rotation_vectors, reference_axis,
        tet_neighbours,
    };

    /// SHIM(issue12): the options are one type for both dimensions.
    pub type InterpolateOptions3 = super::interpolate::InterpolateOptions;
    /// SHIM(issue12).
    pub type Interpolator3 = super::interpolate::Interpolator<Space>;
    /// SHIM(issue12).
    pub type InterpolationRun3 = super::interpolate::InterpolationRun<Space>;

    /// SHIM(issue12): `interpolate` over a 3D pair.
    pub fn interpolate3(pair: &Pair3, options: &InterpolateOptions3) -> Result<InterpolationRun3> {
        super::interpolate::interpolate(pair, options)
    }
}
