//! The simulator's energy E = w_shape E_shape + w_edge E_edge + w_area E_area +
//! w_centroid E_centroid (SPEC §4), each term with its value and analytic gradient.
//!
//! Every term is evaluated on normalised shapes (input divided by s, the RMS radius of Q), so
//! weights and step sizes mean the same at any input scale. Triangles are expected oriented so
//! that every target triangle has positive signed area.
//!
//! Terms that sum over edges or triangles write each element's gradient into its own slots and
//! then gather them per vertex in a fixed order ([`Incidence`]): the gradient has the same bits
//! whatever the thread count.

mod area;
mod centroid;
mod edge;
mod shape;

pub use area::AreaTerm;
pub use centroid::CentroidTerm;
pub use edge::EdgeTerm;
pub use shape::ShapeTerm;

use glam::DVec2;
use serde::{Deserialize, Serialize};

use crate::pair::Triangle;
use crate::parallel::for_chunks_mut;

/// The weights of the four terms; every weight is ≥ 0.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Weights {
    /// Weight of the shape-matching term ‖AᵀA − I‖².
    pub shape: f64,
    /// Weight of the relative edge-length term.
    pub edge: f64,
    /// Weight of the relative signed-area term.
    pub area: f64,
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
    /// Default weight of the centroid term.
    pub const DEFAULT_CENTROID: f64 = 1.0;

    /// The shape term alone: the report's original algorithm (figure 1, top row).
    pub const SHAPE_ONLY: Weights = Weights {
        shape: 1.0,
        edge: 0.0,
        area: 0.0,
        centroid: 0.0,
    };

    /// The names of the terms with a non-zero weight, joined by `+`.
    pub fn describe(&self) -> String {
        let names = [
            ("shape", self.shape),
            ("edge", self.edge),
            ("area", self.area),
            ("centroid", self.centroid),
        ];
        let used: Vec<&str> = names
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
            centroid: Self::DEFAULT_CENTROID,
        }
    }
}

/// The energy's value split by term, each already multiplied by its weight (so they sum to
/// `total`), in normalised units.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Terms {
    /// E, the weighted sum.
    pub total: f64,
    /// w_shape E_shape.
    pub shape: f64,
    /// w_edge E_edge.
    pub edge: f64,
    /// w_area E_area.
    pub area: f64,
    /// w_centroid E_centroid.
    pub centroid: f64,
}

/// The whole energy of SPEC §4 for one target.
#[derive(Clone, Debug)]
pub struct Energy {
    weights: Weights,
    shape: ShapeTerm,
    edge: EdgeTerm,
    area: AreaTerm,
    centroid: CentroidTerm,
}

impl Energy {
    /// Builds the energy for a normalised target and triangles oriented positively on it.
    pub fn new(target: &[DVec2], triangles: &[Triangle], weights: Weights) -> Energy {
        Energy {
            weights,
            shape: ShapeTerm::new(target),
            edge: EdgeTerm::new(target, triangles),
            area: AreaTerm::new(target, triangles),
            centroid: CentroidTerm::new(target),
        }
    }

    /// The weights in use.
    pub fn weights(&self) -> Weights {
        self.weights
    }

    /// E(X) by term, without the gradient. Terms of weight 0 are not evaluated (reported 0).
    pub fn value(&self, x: &[DVec2]) -> Terms {
        let w = self.weights;
        let shape = if w.shape != 0.0 {
            w.shape * self.shape.value(x)
        } else {
            0.0
        };
        let edge = if w.edge != 0.0 {
            w.edge * self.edge.value(x)
        } else {
            0.0
        };
        let area = if w.area != 0.0 {
            w.area * self.area.value(x)
        } else {
            0.0
        };
        let centroid = if w.centroid != 0.0 {
            w.centroid * self.centroid.value(x)
        } else {
            0.0
        };
        terms(shape, edge, area, centroid)
    }

    /// E(X) by term, writing ∇E(X) into `grad` (overwritten; same length as `x`).
    pub fn value_and_gradient(&mut self, x: &[DVec2], grad: &mut [DVec2]) -> Terms {
        grad.fill(DVec2::ZERO);
        let w = self.weights;
        let mut shape = 0.0;
        let mut edge = 0.0;
        let mut area = 0.0;
        let mut centroid = 0.0;
        if w.shape != 0.0 {
            shape = w.shape * self.shape.add_gradient(x, w.shape, grad);
        }
        if w.edge != 0.0 {
            edge = w.edge * self.edge.add_gradient(x, w.edge, grad);
        }
        if w.area != 0.0 {
            area = w.area * self.area.add_gradient(x, w.area, grad);
        }
        if w.centroid != 0.0 {
            centroid = w.centroid * self.centroid.add_gradient(x, w.centroid, grad);
        }
        terms(shape, edge, area, centroid)
    }
}

fn terms(shape: f64, edge: f64, area: f64, centroid: f64) -> Terms {
    Terms {
        total: shape + edge + area + centroid,
        shape,
        edge,
        area,
        centroid,
    }
}

/// For each vertex, the slots of a flat per-element gradient buffer that belong to it, in a
/// fixed order: the gather step of the scatter-free gradient sums.
#[derive(Clone, Debug)]
pub(crate) struct Incidence {
    offsets: Vec<u32>,
    slots: Vec<u32>,
}

impl Incidence {
    /// `owners[s]` is the vertex that slot `s` belongs to.
    pub(crate) fn new(vertex_count: usize, owners: &[usize]) -> Incidence {
        let mut offsets = vec![0u32; vertex_count + 1];
        for &v in owners {
            offsets[v + 1] += 1;
        }
        for v in 0..vertex_count {
            offsets[v + 1] += offsets[v];
        }
        let mut fill = offsets.clone();
        let mut slots = vec![0u32; owners.len()];
        for (s, &v) in owners.iter().enumerate() {
            slots[fill[v] as usize] = s as u32;
            fill[v] += 1;
        }
        Incidence { offsets, slots }
    }

    /// out[v] += weight · Σ contributions[s] over the slots s of v.
    pub(crate) fn gather(&self, contributions: &[DVec2], weight: f64, out: &mut [DVec2]) {
        for_chunks_mut(out, |first, chunk| {
            for (k, g) in chunk.iter_mut().enumerate() {
                let v = first + k;
                let (a, b) = (self.offsets[v] as usize, self.offsets[v + 1] as usize);
                let sum = self.slots[a..b]
                    .iter()
                    .fold(DVec2::ZERO, |s, &slot| s + contributions[slot as usize]);
                *g += weight * sum;
            }
        });
    }
}

/// Test helpers shared by the terms' gradient checks.
#[cfg(test)]
pub(crate) mod testing {
    use glam::DVec2;

    use crate::pair::Triangle;

    /// A small irregular mesh (a 3×2 grid, jittered) and a deformed copy to evaluate at.
    pub fn mesh() -> (Vec<DVec2>, Vec<DVec2>, Vec<Triangle>) {
        let mut target = Vec::new();
        for j in 0..3 {
            for i in 0..4 {
                let (x, y) = (i as f64, j as f64);
                target.push(DVec2::new(
                    x + 0.1 * (y * 1.3).sin(),
                    y + 0.15 * (x * 0.7).cos(),
                ));
            }
        }
        let mut triangles = Vec::new();
        for j in 0..2 {
            for i in 0..3 {
                let v = j * 4 + i;
                triangles.push([v, v + 1, v + 5]);
                triangles.push([v, v + 5, v + 4]);
            }
        }
        let c = crate::geometry::centroid(&target);
        let s = crate::geometry::rms_radius(&target);
        let target: Vec<DVec2> = target.iter().map(|p| (*p - c) / s).collect();
        let x = target
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let t = i as f64;
                DVec2::new(
                    1.3 * p.x + 0.2 * p.y + 0.05 * t.sin(),
                    0.8 * p.y - 0.1 * p.x + 0.04 * (2.0 * t).cos(),
                )
            })
            .collect();
        (target, x, triangles)
    }

    /// Largest relative error between an analytic gradient and central differences of `f`.
    pub fn gradient_error(x: &[DVec2], grad: &[DVec2], f: impl Fn(&[DVec2]) -> f64) -> f64 {
        let h = 1e-6;
        let scale = grad
            .iter()
            .map(|g| g.abs().max_element())
            .fold(0.0, f64::max)
            .max(1e-12);
        let mut worst: f64 = 0.0;
        let mut y = x.to_vec();
        for i in 0..x.len() {
            for axis in 0..2 {
                let orig = y[i][axis];
                y[i][axis] = orig + h;
                let plus = f(&y);
                y[i][axis] = orig - h;
                let minus = f(&y);
                y[i][axis] = orig;
                let fd = (plus - minus) / (2.0 * h);
                worst = worst.max((fd - grad[i][axis]).abs() / scale);
            }
        }
        worst
    }
}

#[cfg(test)]
mod tests {
    use super::testing::*;
    use super::*;

    #[test]
    fn total_gradient_matches_finite_differences_and_terms_sum() {
        let (target, x, triangles) = mesh();
        let weights = Weights {
            shape: 0.7,
            edge: 2.0,
            area: 1.5,
            centroid: 0.3,
        };
        let mut energy = Energy::new(&target, &triangles, weights);
        let mut grad = vec![DVec2::ZERO; x.len()];
        let t = energy.value_and_gradient(&x, &mut grad);
        assert_eq!(t, energy.value(&x));
        assert!((t.shape + t.edge + t.area + t.centroid - t.total).abs() < 1e-15);
        assert!(t.shape > 0.0 && t.edge > 0.0 && t.area > 0.0 && t.centroid > 0.0);
        let err = gradient_error(&x, &grad, |y| energy.value(y).total);
        assert!(err < 1e-6, "relative gradient error {err}");
    }

    #[test]
    fn energy_vanishes_on_rigid_motions_of_the_target() {
        let (target, _, triangles) = mesh();
        let mut energy = Energy::new(&target, &triangles, Weights::default());
        let m = crate::procrustes::RigidMotion {
            angle: 2.0,
            from: DVec2::ZERO,
            to: DVec2::new(3.0, -1.0),
        };
        let x = m.apply_all(&target);
        let mut grad = vec![DVec2::ZERO; x.len()];
        let t = energy.value_and_gradient(&x, &mut grad);
        assert!(t.total < 1e-24, "{t:?}");
        assert!(grad.iter().all(|g| g.length() < 1e-12));
    }

    #[test]
    fn incidence_gathers_each_slot_into_its_owner() {
        let inc = Incidence::new(3, &[2, 0, 2, 1]);
        let contributions = [DVec2::X, DVec2::Y, DVec2::splat(2.0), DVec2::splat(5.0)];
        let mut out = vec![DVec2::ZERO; 3];
        inc.gather(&contributions, 2.0, &mut out);
        assert_eq!(
            out,
            vec![
                DVec2::new(0.0, 2.0),
                DVec2::splat(10.0),
                DVec2::new(6.0, 4.0)
            ]
        );
    }
}
