//! The method layer: the simulator with its energy terms and steppers, and the affine-map
//! interpolation.

pub mod energy;
pub mod interpolate;
pub mod simulate;
pub mod stepper;

/// The old 3D energy names.
#[doc(hidden)]
pub mod energy3 {
    // SHIM(issue12): every name here is the one-dimension-generic item of `energy`.
    use crate::math::dim::Space;
    pub use crate::method::energy::VolumeTerm;
    pub use crate::method::energy::weights::Weights as Weights3;
    /// SHIM(issue12).
    pub type Energy3 = crate::method::energy::Energy<Space>;
    /// SHIM(issue12).
    pub type Evaluation3 = crate::method::energy::Evaluation<Space>;
    /// SHIM(issue12).
    pub type Moments3 = crate::method::energy::Moments<Space>;
    /// SHIM(issue12).
    pub type ShapeTerm3 = crate::method::energy::ShapeTerm<Space>;
    /// SHIM(issue12).
    pub type EdgeTerm3 = crate::method::energy::EdgeTerm<Space>;
    /// SHIM(issue12).
    pub type AreaTerm3 = crate::method::energy::AreaTerm<Space>;
    /// SHIM(issue12).
    pub type CentroidTerm3 = crate::method::energy::CentroidTerm<Space>;
}

/// The old 3D simulator names.
#[doc(hidden)]
pub mod simulate3 {
    // SHIM(issue12): every name here is the one-dimension-generic item of `simulate`.
    use crate::math::dim::Space;
    pub use crate::method::simulate::min_volume_ratio;
    pub use crate::method::simulate::options::SimulateOptions as SimulateOptions3;
    /// SHIM(issue12).
    pub type Simulation3 = crate::method::simulate::Simulation<Space>;
    /// SHIM(issue12).
    pub type Run3 = crate::method::simulate::Run<Space>;
    /// SHIM(issue12).
    pub type Iterate3<'a> = crate::method::simulate::Iterate<'a, Space>;
    /// SHIM(issue12).
    pub type Normalisation3 = crate::mesh::normalisation::Normalisation<glam::DVec3>;

    /// SHIM(issue12): `simulate` infers the dimension from the pair.
    pub fn simulate3(
        pair: &crate::mesh::pair::Pair3,
        options: &SimulateOptions3,
        observe: impl FnMut(&Iterate3<'_>) + Send,
    ) -> crate::error::Result<Run3> {
        crate::method::simulate::simulate(pair, options, observe)
    }
}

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
