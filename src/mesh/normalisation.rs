//! The normalisation of conventions §4: X̂ = (X − mean Q) / s with s the RMS radius of the
//! target Q, in the plane or in space. Both methods work in these units (weights and step sizes
//! then mean the same at any input scale) and map their frames back.

use glam::DVec2;

use crate::math::geometry::{centroid, rms_radius};
use crate::math::point::Point;

/// The map between input units and normalised units: X̂ = (X − center) / scale, in the plane
/// or in space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Normalisation<P = DVec2> {
    /// mean(Q).
    pub center: P,
    /// s, the RMS radius of Q.
    pub scale: f64,
}

impl<P: Point> Normalisation<P> {
    /// The normalisation of conventions §4 for target `q`.
    pub fn of(q: &[P]) -> Normalisation<P> {
        Normalisation {
            center: centroid(q),
            scale: rms_radius(q),
        }
    }

    /// Input units to normalised.
    pub fn forward(&self, points: &[P]) -> Vec<P> {
        let mut out = Vec::with_capacity(points.len());
        self.forward_into(points, &mut out);
        out
    }

    /// [`forward`](Self::forward) into `out` (cleared first), reusing its allocation.
    pub fn forward_into(&self, points: &[P], out: &mut Vec<P>) {
        out.clear();
        out.extend(points.iter().map(|p| (*p - self.center) / self.scale));
    }

    /// Normalised to input units.
    pub fn inverse(&self, points: &[P]) -> Vec<P> {
        points
            .iter()
            .map(|p| *p * self.scale + self.center)
            .collect()
    }
}
