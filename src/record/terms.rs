//! The energy of one iterate as named values: [`Terms`], each weighted term and their total.
//!
//! It sits in the record layer because trajectories (a frame's `energy`), the energy log and the
//! plots carry it; the method layer fills it in (`crate::method::energy`).

use serde::{Deserialize, Serialize};

/// The energy's value split by term, each already multiplied by its weight (so they sum to
/// `total`), in normalised units. In files, a non-finite value (a diverged run's) is written
/// as `"NaN"`, `"inf"` or `"-inf"` ([`crate::record::trajectory::lenient`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Terms {
    /// E, the weighted sum.
    #[serde(with = "crate::record::trajectory::lenient")]
    pub total: f64,
    /// w_shape E_shape.
    #[serde(with = "crate::record::trajectory::lenient")]
    pub shape: f64,
    /// w_edge E_edge.
    #[serde(with = "crate::record::trajectory::lenient")]
    pub edge: f64,
    /// w_area E_area.
    #[serde(with = "crate::record::trajectory::lenient")]
    pub area: f64,
    /// w_centroid E_centroid.
    #[serde(with = "crate::record::trajectory::lenient")]
    pub centroid: f64,
    /// w_volume E_volume, the signed tetrahedron-volume term of the energy in space; `None` in
    /// the plane, and then left out of files, so 2D outputs are unchanged.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        with = "crate::record::trajectory::lenient::option"
    )]
    pub volume: Option<f64>,
}
