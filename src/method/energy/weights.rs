//! The term weights of the energy, in the plane and in space: one [`Weights`] with a field per
//! term of the registry ([`super::TERMS`]). The volume weight is used in space only; in the
//! plane it is ignored (and left out of the plane's files, so 2D outputs are unchanged).

use serde::{Deserialize, Serialize};

use crate::math::dim::Dim;

use super::{TERMS, TermInfo};

/// The weights of the terms; every weight is ≥ 0. Fields in the registry's order.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Weights {
    /// Weight of the shape-matching term ‖AᵀA − I‖².
    pub shape: f64,
    /// Weight of the relative edge-length term.
    pub edge: f64,
    /// Weight of the relative area term (signed in the plane, unsigned face areas in space).
    pub area: f64,
    /// Weight of the relative signed tetrahedron-volume term (space only; ignored in the
    /// plane).
    pub volume: f64,
    /// Weight of the distance-from-centroid term.
    pub centroid: f64,
}

impl Weights {
    /// Default weight of the shape term.
    pub const DEFAULT_SHAPE: f64 = 1.0;
    /// Default weight of the edge term.
    pub const DEFAULT_EDGE: f64 = 1.0;
    /// Default weight of the area term.
    pub const DEFAULT_AREA: f64 = 1.0;
    /// Default weight of the volume term: like the others, a relative error squared.
    pub const DEFAULT_VOLUME: f64 = 1.0;
    /// Default weight of the centroid term.
    pub const DEFAULT_CENTROID: f64 = 1.0;

    /// Every weight 0 (the start of [`Weights::only`]).
    pub const ZERO: Weights = Weights {
        shape: 0.0,
        edge: 0.0,
        area: 0.0,
        volume: 0.0,
        centroid: 0.0,
    };

    /// The shape term alone: the report's original algorithm (figure 1, top row).
    pub const SHAPE_ONLY: Weights = Weights {
        shape: 1.0,
        ..Weights::ZERO
    };

    /// The terms of dimension `D`, in the registry's order.
    pub fn terms<D: Dim>() -> impl Iterator<Item = &'static TermInfo> {
        TERMS.iter().filter(|t| t.applies_in(D::DIM))
    }

    /// The weights of dimension `D`'s terms with their names, in the order of the terms.
    pub fn named<D: Dim>(&self) -> Vec<(&'static str, f64)> {
        Self::terms::<D>()
            .map(|t| (t.name, (t.weight)(self)))
            .collect()
    }

    /// These weights with every term but the `k`-th of [`Weights::named`] set to 0: the
    /// energy of one term alone, to blame a term.
    pub fn only<D: Dim>(&self, k: usize) -> Weights {
        let mut only = Weights::ZERO;
        if let Some(t) = Self::terms::<D>().nth(k) {
            *(t.weight_mut)(&mut only) = (t.weight)(self);
        }
        only
    }

    /// The smallest non-zero weight of dimension `D`'s terms (the floor of the energy scale in
    /// the stall test of [`crate::method::simulate::STALL_GRADIENT`]); 0 when there is none.
    pub fn smallest<D: Dim>(&self) -> f64 {
        let m = self
            .named::<D>()
            .iter()
            .map(|&(_, w)| w)
            .filter(|&w| w > 0.0)
            .fold(f64::INFINITY, f64::min);
        if m.is_finite() { m } else { 0.0 }
    }

    /// The names of dimension `D`'s terms with a non-zero weight, joined by `+`.
    pub fn describe<D: Dim>(&self) -> String {
        let used: Vec<&str> = self
            .named::<D>()
            .iter()
            .filter(|(_, w)| *w != 0.0)
            .map(|(n, _)| *n)
            .collect();
        if used.is_empty() {
            "none".to_owned()
        } else {
            used.join("+")
        }
    }
}

impl Default for Weights {
    fn default() -> Self {
        Weights {
            shape: Self::DEFAULT_SHAPE,
            edge: Self::DEFAULT_EDGE,
            area: Self::DEFAULT_AREA,
            volume: Self::DEFAULT_VOLUME,
            centroid: Self::DEFAULT_CENTROID,
        }
    }
}

/// The plane's view of [`Weights`] as written to files: the volume weight left out, so 2D
/// `trajectory.json` and `sweep.json` keep their bytes.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlaneWeights {
    /// [`Weights::shape`].
    pub shape: f64,
    /// [`Weights::edge`].
    pub edge: f64,
    /// [`Weights::area`].
    pub area: f64,
    /// [`Weights::centroid`].
    pub centroid: f64,
}

impl Default for PlaneWeights {
    fn default() -> Self {
        Weights::default().into()
    }
}

impl From<Weights> for PlaneWeights {
    fn from(w: Weights) -> Self {
        PlaneWeights {
            shape: w.shape,
            edge: w.edge,
            area: w.area,
            centroid: w.centroid,
        }
    }
}

impl From<PlaneWeights> for Weights {
    /// The plane's weights, the volume weight at its default.
    fn from(w: PlaneWeights) -> Self {
        Weights {
            shape: w.shape,
            edge: w.edge,
            area: w.area,
            volume: Weights::DEFAULT_VOLUME,
            centroid: w.centroid,
        }
    }
}
