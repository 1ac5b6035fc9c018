//! The simulator's energy E = w_shape E_shape + w_edge E_edge + w_area E_area +
//! w_centroid E_centroid (conventions §4), each term with its value and analytic gradient.
//!
//! Every term is evaluated on normalised shapes (input divided by s, the RMS radius of Q), so
//! weights and step sizes mean the same at any input scale. Triangles are expected oriented so
//! that every target triangle has positive signed area.
//!
//! Every sum runs in an order fixed by the mesh alone (fixed vertex chunks, fixed element
//! partitions), so the energy and its gradient have the same bits whatever the thread count.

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

use std::ops::Range;

use glam::DMat2;
use rayon::prelude::*;

use crate::math::parallel::{CHUNK, chunks_mut_map, sum_chunks_from};
use crate::math::point::Point;
use crate::mesh::pair::Triangle;
use crate::method::stepper::Objective;
use crate::record::trajectory::Inversions;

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

    /// The weights with their names, in the order of the terms.
    pub fn named(&self) -> [(&'static str, f64); 4] {
        [
            ("shape", self.shape),
            ("edge", self.edge),
            ("area", self.area),
            ("centroid", self.centroid),
        ]
    }

    /// These weights with every term but the `k`-th (in the order of [`Weights::named`]) set to 0:
    /// the energy of one term alone, to blame a term.
    pub fn only(&self, k: usize) -> Weights {
        let w = self.named()[k.min(3)].1;
        let mut only = Weights {
            shape: 0.0,
            edge: 0.0,
            area: 0.0,
            centroid: 0.0,
        };
        match k {
            0 => only.shape = w,
            1 => only.edge = w,
            2 => only.area = w,
            _ => only.centroid = w,
        }
        only
    }

    /// The smallest non-zero weight (the floor of the energy scale in the stall test of
    /// [`crate::method::simulate::STALL_GRADIENT`]); 0 when every weight is 0.
    pub fn smallest(&self) -> f64 {
        smallest_weight(&self.named())
    }

    /// The names of the terms with a non-zero weight, joined by `+`.
    pub fn describe(&self) -> String {
        let names = self.named();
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

/// The smallest non-zero weight of `named` (0 when there is none).
pub(crate) fn smallest_weight(named: &[(&'static str, f64)]) -> f64 {
    let m = named
        .iter()
        .map(|&(_, w)| w)
        .filter(|&w| w > 0.0)
        .fold(f64::INFINITY, f64::min);
    if m.is_finite() { m } else { 0.0 }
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

#[doc(hidden)]
pub use crate::record::terms::Terms; // SHIM(issue12)

/// Sums over the vertices taken in the fused pass, from which the shape fit, the centroid and
/// the Procrustes distance follow without another pass. Offsets are taken from x₀ (the first
/// vertex) so the sums stay small whatever the shape's position.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Moments {
    /// The number of vertices n.
    pub n: usize,
    /// mean(X).
    pub mean: DVec2,
    /// Σᵢ (xᵢ − x₀) q̃ᵢᵀ (equal to Σᵢ x̃ᵢ q̃ᵢᵀ, as Σ q̃ᵢ = 0).
    pub cross: DMat2,
    /// Σᵢ ‖xᵢ − mean(X)‖².
    pub spread: f64,
    /// Σᵢ ‖q̃ᵢ‖² of the target.
    pub target_spread: f64,
}

impl Moments {
    /// The Procrustes distance from the moments, by the closed form
    /// d² = (Σ‖x̃‖² + Σ‖q̃‖² − 2 sqrt((Σ x̃·q̃)² + (Σ x̃ × q̃)²)) / n. It loses accuracy to
    /// cancellation below d ≈ 1e-7; use [`crate::math::procrustes::procrustes_distance`] there.
    pub fn procrustes_estimate(&self) -> f64 {
        let c = self.cross;
        let dot = c.x_axis.x + c.y_axis.y;
        let cross = c.y_axis.x - c.x_axis.y;
        let d2 = (self.spread + self.target_spread - 2.0 * dot.hypot(cross)) / self.n as f64;
        d2.max(0.0).sqrt()
    }
}

/// One evaluation of the energy at X.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Evaluation {
    /// E(X) by term.
    pub terms: Terms,
    /// The vertex sums of the pass.
    pub moments: Moments,
    /// ‖∇E(X)‖² (0 when the gradient was not asked for).
    pub gradient_norm_squared: f64,
    /// The largest |component| of ∇E(X) (0 when the gradient was not asked for).
    pub gradient_max: f64,
    /// The smallest ratio of a triangle's signed area at X to its area on the watched reference
    /// ([`Energy::watch_inversions`]); ∞ when nothing is watched. [`Energy::inversions`] counts
    /// the inverted triangles when it is ≤ 0.
    pub min_ratio: f64,
}

/// A contiguous share of the edges and triangles, with a scatter buffer covering the vertex
/// window its elements touch. Partitions are fixed by the mesh alone, and each scatters its
/// elements in order, so the gradient does not depend on how threads are scheduled.
#[derive(Clone, Debug)]
struct Partition {
    edges: Range<usize>,
    triangles: Range<usize>,
    /// The first vertex of the window.
    lo: usize,
    /// Gradient contributions to vertices lo..lo + buffer.len().
    buffer: Vec<DVec2>,
}

/// The whole energy of conventions §4 for one target.
///
/// [`Energy::evaluate`] computes every term and the gradient in a few fused passes (vertex
/// sums; centroid residuals; edges and triangles scattered per partition; one final
/// per-vertex pass), because at 50,000 vertices the cost is memory traffic, not arithmetic.
/// Each term's own file holds its per-element formula and a plain reference implementation.
#[derive(Clone, Debug)]
pub struct Energy {
    weights: Weights,
    shape: ShapeTerm,
    edge: EdgeTerm,
    area: AreaTerm,
    centroid: CentroidTerm,
    target_spread: f64,
    partitions: Vec<Partition>,
    /// For each vertex chunk, the partitions whose window meets it, in partition order.
    chunk_partitions: Vec<Vec<usize>>,
    /// 1 / (2 aₖ(reference)) per triangle of the area term, when inversions are watched (else
    /// empty).
    reference: Vec<f64>,
}

/// Elements per partition (at least): fewer would cost more in handing work to threads than
/// they save.
const PARTITION_SIZE: usize = 4 * CHUNK;

/// The most partitions the edges and triangles are split into.
const MAX_PARTITIONS: usize = 16;

/// The sums of pass 2: Σ residual² and Σ residual direction.
#[derive(Clone, Copy, Default)]
struct ValueAndDirection(f64, DVec2);

impl std::ops::Add for ValueAndDirection {
    type Output = ValueAndDirection;
    fn add(self, o: ValueAndDirection) -> ValueAndDirection {
        ValueAndDirection(self.0 + o.0, self.1 + o.1)
    }
}

/// The sums of pass 1.
#[derive(Clone, Copy)]
struct VertexSums {
    offset: DVec2,
    cross: DMat2,
    square: f64,
}

impl VertexSums {
    const ZERO: VertexSums = VertexSums {
        offset: DVec2::ZERO,
        cross: DMat2::ZERO,
        square: 0.0,
    };

    /// The sums over one chunk of vertices, offsets taken from `origin`.
    #[inline(always)]
    fn over(x: &[DVec2], q: &[DVec2], origin: DVec2) -> VertexSums {
        let (mut offset, mut square) = (DVec2::ZERO, 0.0);
        let (mut c0, mut c1) = (DVec2::ZERO, DVec2::ZERO);
        for (xi, qi) in x.iter().zip(q) {
            let d = *xi - origin;
            offset += d;
            c0 += d * qi.x;
            c1 += d * qi.y;
            square += d.length_squared();
        }
        VertexSums {
            offset,
            cross: DMat2::from_cols(c0, c1),
            square,
        }
    }
}

impl std::ops::Add for VertexSums {
    type Output = VertexSums;
    fn add(self, o: VertexSums) -> VertexSums {
        VertexSums {
            offset: self.offset + o.offset,
            cross: self.cross + o.cross,
            square: self.square + o.square,
        }
    }
}

impl Energy {
    /// Builds the energy for a normalised target and triangles oriented positively on it.
    pub fn new(target: &[DVec2], triangles: &[Triangle], weights: Weights) -> Energy {
        let shape = ShapeTerm::new(target);
        let edge = EdgeTerm::new(target, triangles);
        let area = AreaTerm::new(target, triangles);
        let centroid = CentroidTerm::new(target);
        let target_spread = shape.centred.iter().map(|q| q.length_squared()).sum();
        let count = edge
            .len()
            .max(area.len())
            .div_ceil(PARTITION_SIZE)
            .clamp(1, MAX_PARTITIONS);
        let share = |len: usize, p: usize| len * p / count..len * (p + 1) / count;
        let mut partitions: Vec<Partition> = (0..count)
            .map(|p| {
                let edges = share(edge.len(), p);
                let tris = share(area.len(), p);
                let (lo, hi) = edge.edges[edges.clone()]
                    .iter()
                    .flatten()
                    .chain(area.triangles[tris.clone()].iter().flatten())
                    .map(|&v| v as usize)
                    .fold((usize::MAX, 0), |(lo, hi), v| (lo.min(v), hi.max(v + 1)));
                let lo = lo.min(hi);
                Partition {
                    edges,
                    triangles: tris,
                    lo,
                    buffer: vec![DVec2::ZERO; hi - lo],
                }
            })
            .collect();
        partitions.retain(|p| !p.buffer.is_empty());
        let chunk_partitions = (0..target.len().div_ceil(CHUNK))
            .map(|c| {
                let (a, b) = (c * CHUNK, ((c + 1) * CHUNK).min(target.len()));
                (0..partitions.len())
                    .filter(|&p| {
                        partitions[p].lo < b && a < partitions[p].lo + partitions[p].buffer.len()
                    })
                    .collect()
            })
            .collect();
        Energy {
            weights,
            shape,
            edge,
            area,
            centroid,
            target_spread,
            partitions,
            chunk_partitions,
            reference: Vec::new(),
        }
    }

    /// From now on, every evaluation also measures each triangle's signed area at X relative
    /// to its signed area on `reference` (a state with X's vertices, normalised like X: the
    /// run's start); [`Evaluation::min_ratio`] is the smallest. The ratio is taken inside the
    /// triangle pass the area term already makes (a separate lightweight pass when
    /// `w_area` = 0): a load, a multiply and a comparison per triangle.
    pub fn watch_inversions(&mut self, reference: &[DVec2]) {
        self.reference = (0..self.area.len())
            .map(|k| 1.0 / self.area.doubled_area(k, reference))
            .collect();
    }

    /// The inverted triangles of X (ratio to the watched reference ≤ 0), given its evaluation:
    /// counted by a pass over the triangles only when `eval.min_ratio` ≤ 0 — the rare states
    /// with a flip — so the evaluation's pass carries just a minimum.
    pub fn inversions(&self, x: &[DVec2], eval: &Evaluation) -> Inversions {
        let count = if eval.min_ratio <= 0.0 {
            self.reference
                .iter()
                .enumerate()
                .filter(|&(k, r)| self.area.doubled_area(k, x) * r <= 0.0)
                .count()
        } else {
            0
        };
        Inversions {
            min_ratio: eval.min_ratio,
            count,
        }
    }

    /// The weights in use.
    pub fn weights(&self) -> Weights {
        self.weights
    }

    /// E(X) by term, without the gradient.
    pub fn value(&mut self, x: &[DVec2]) -> Terms {
        self.evaluate(x, None).terms
    }

    /// E(X) by term, writing ∇E(X) into `grad` (overwritten; same length as `x`).
    pub fn value_and_gradient(&mut self, x: &[DVec2], grad: &mut [DVec2]) -> Terms {
        self.evaluate(x, Some(grad)).terms
    }

    /// The energy at X, its vertex moments and (when `grad` is given) its gradient. Terms of
    /// weight 0 are skipped and reported as 0.
    pub fn evaluate(&mut self, x: &[DVec2], grad: Option<&mut [DVec2]>) -> Evaluation {
        let origin = x.first().copied().unwrap_or(DVec2::ZERO);
        let q = &self.shape.centred;
        let sums = sum_chunks_from(VertexSums::ZERO, x.len(), |r| {
            VertexSums::over(&x[r.clone()], &q[r], origin)
        });
        self.finish(x, sums, grad)
    }

    /// Takes the gradient step X ← X − δ∇E in place and evaluates the energy and gradient at
    /// the new X, the step fused into the first pass. `grad` holds ∇E(X) on entry and
    /// ∇E(X − δ∇E) on return; the result has the same bits as stepping, then [`evaluate`].
    ///
    /// [`evaluate`]: Energy::evaluate
    pub fn step_and_evaluate(
        &mut self,
        x: &mut [DVec2],
        grad: &mut [DVec2],
        delta: f64,
    ) -> Evaluation {
        let origin = match (x.first(), grad.first()) {
            (Some(p), Some(g)) => *p - delta * *g,
            _ => DVec2::ZERO,
        };
        let q = &self.shape.centred;
        let g: &[DVec2] = grad;
        let partials = chunks_mut_map(x, |first, chunk| {
            for (p, gi) in chunk.iter_mut().zip(&g[first..]) {
                *p -= delta * *gi;
            }
            VertexSums::over(chunk, &q[first..first + chunk.len()], origin)
        });
        let sums = partials.into_iter().fold(VertexSums::ZERO, |a, b| a + b);
        self.finish(x, sums, Some(grad))
    }

    /// Evaluates the energy and gradient at the trial point `trial` = `base` − δ `grad`
    /// (written into `trial`), the step fused into the first pass; the same bits as writing the
    /// trial point, then [`evaluate`](Energy::evaluate).
    pub fn evaluate_trial(
        &mut self,
        base: &[DVec2],
        grad: &[DVec2],
        delta: f64,
        trial: &mut [DVec2],
        trial_grad: &mut [DVec2],
    ) -> Evaluation {
        let origin = match (base.first(), grad.first()) {
            (Some(p), Some(g)) => *p - delta * *g,
            _ => DVec2::ZERO,
        };
        let q = &self.shape.centred;
        let partials = chunks_mut_map(trial, |first, chunk| {
            let end = first + chunk.len();
            for ((t, p), gi) in chunk
                .iter_mut()
                .zip(&base[first..end])
                .zip(&grad[first..end])
            {
                *t = *p - delta * *gi;
            }
            VertexSums::over(chunk, &q[first..end], origin)
        });
        let sums = partials.into_iter().fold(VertexSums::ZERO, |a, b| a + b);
        self.finish(trial, sums, Some(trial_grad))
    }

    /// Passes 2–4 of an evaluation, given the vertex sums of pass 1.
    fn finish(&mut self, x: &[DVec2], sums: VertexSums, grad: Option<&mut [DVec2]>) -> Evaluation {
        let n = x.len();
        let nf = n as f64;
        let w = self.weights;
        let q = &self.shape.centred;
        let origin = x.first().copied().unwrap_or(DVec2::ZERO);
        let shift = sums.offset / nf;
        let mean = origin + shift;
        let moments = Moments {
            n,
            mean,
            cross: sums.cross,
            spread: (sums.square - nf * shift.length_squared()).max(0.0),
            target_spread: self.target_spread,
        };
        let (shape_value, shape_coefficient) = if w.shape != 0.0 {
            let (v, c) = self
                .shape
                .value_and_coefficient(self.shape.fit_from(sums.cross));
            (v, c * w.shape)
        } else {
            (0.0, DMat2::ZERO)
        };

        // Pass 2: the centroid residuals and their mean direction.
        let centroid = &self.centroid;
        let residuals = || {
            if w.centroid == 0.0 {
                return (0.0, DVec2::ZERO);
            }
            let s = sum_chunks_from(ValueAndDirection::default(), n, |r| {
                r.fold(ValueAndDirection::default(), |s, i| {
                    let (v, g) = centroid.element(i, x[i] - mean);
                    s + ValueAndDirection(v, g)
                })
            });
            (s.0, s.1 / nf)
        };

        // Pass 3: edges and triangles, scattered into each partition's window; run beside
        // pass 2.
        let want = grad.is_some();
        let (edge, area) = (&self.edge, &self.area);
        let edge_scale = if edge.is_empty() {
            0.0
        } else {
            w.edge / edge.len() as f64
        };
        let area_scale = if area.is_empty() {
            0.0
        } else {
            w.area / area.len() as f64
        };
        let reference = &self.reference;
        let watch = !reference.is_empty();
        let scatter = |part: &mut Partition| -> (f64, f64, f64) {
            let lo = part.lo;
            let buf = &mut part.buffer;
            if want {
                buf.fill(DVec2::ZERO);
            }
            let mut edge_sum = 0.0;
            if w.edge != 0.0 {
                for e in part.edges.clone() {
                    let (a, b, v, g) = edge.element(e, x);
                    edge_sum += v;
                    if want {
                        buf[a - lo] += g * edge_scale;
                        buf[b - lo] -= g * edge_scale;
                    }
                }
            }
            let mut area_sum = 0.0;
            // The smallest ratio (NaN ratios never win the comparison).
            let mut min_ratio = f64::INFINITY;
            if w.area != 0.0 && watch {
                let refs = &reference[part.triangles.clone()];
                for (k, &rk) in part.triangles.clone().zip(refs) {
                    let (t, v, g, doubled) = area.element_with_area(k, x);
                    area_sum += v;
                    let r = doubled * rk;
                    min_ratio = if r < min_ratio { r } else { min_ratio };
                    if want {
                        for c in 0..3 {
                            buf[t[c] - lo] += g[c] * area_scale;
                        }
                    }
                }
            } else if w.area != 0.0 {
                for k in part.triangles.clone() {
                    let (t, v, g) = area.element(k, x);
                    area_sum += v;
                    if want {
                        for c in 0..3 {
                            buf[t[c] - lo] += g[c] * area_scale;
                        }
                    }
                }
            } else if watch {
                let refs = &reference[part.triangles.clone()];
                for (k, &rk) in part.triangles.clone().zip(refs) {
                    let r = area.doubled_area(k, x) * rk;
                    min_ratio = if r < min_ratio { r } else { min_ratio };
                }
            }
            (edge_sum, area_sum, min_ratio)
        };
        let partitions = &mut self.partitions;
        let mut scatter_all = || -> Vec<(f64, f64, f64)> {
            if partitions.len() > 1 {
                partitions.par_iter_mut().map(scatter).collect()
            } else {
                partitions.iter_mut().map(scatter).collect()
            }
        };
        let ((centroid_sum, mean_dir), partials) = if n > CHUNK {
            rayon::join(residuals, scatter_all)
        } else {
            (residuals(), scatter_all())
        };
        let (edge_sum, area_sum, min_ratio) = partials
            .iter()
            .fold((0.0, 0.0, f64::INFINITY), |(a, b, m), (c, d, r)| {
                (a + c, b + d, m.min(*r))
            });

        let terms = terms(
            w.shape * shape_value,
            if edge.is_empty() {
                0.0
            } else {
                w.edge * edge_sum / edge.len() as f64
            },
            if area.is_empty() {
                0.0
            } else {
                w.area * area_sum / area.len() as f64
            },
            w.centroid * centroid_sum / nf,
        );
        let Some(grad) = grad else {
            return Evaluation {
                terms,
                moments,
                gradient_norm_squared: 0.0,
                gradient_max: 0.0,
                min_ratio,
            };
        };

        // Pass 4: per vertex, shape + centroid + the partitions' scattered contributions.
        let centroid_scale = 2.0 * w.centroid / nf;
        let (partitions, chunk_partitions) = (&self.partitions, &self.chunk_partitions);
        let norms: Vec<(f64, f64)> = chunks_mut_map(grad, |first, chunk| {
            let qs = &q[first..first + chunk.len()];
            if w.centroid != 0.0 {
                let xs = &x[first..first + chunk.len()];
                for (k, ((out, qi), xi)) in chunk.iter_mut().zip(qs).zip(xs).enumerate() {
                    let dir = centroid.element(first + k, *xi - mean).1;
                    *out = shape_coefficient * *qi + (dir - mean_dir) * centroid_scale;
                }
            } else {
                for (out, qi) in chunk.iter_mut().zip(qs) {
                    *out = shape_coefficient * *qi;
                }
            }
            // Each overlapping partition's window adds one contiguous slice.
            let end = first + chunk.len();
            for &p in &chunk_partitions[first / CHUNK] {
                let part = &partitions[p];
                let (a, b) = (part.lo.max(first), (part.lo + part.buffer.len()).min(end));
                if a < b {
                    let window = &part.buffer[a - part.lo..b - part.lo];
                    for (out, c) in chunk[a - first..b - first].iter_mut().zip(window) {
                        *out += *c;
                    }
                }
            }
            chunk.iter().fold((0.0f64, 0.0f64), |(sq, max), g| {
                (sq + g.length_squared(), max.max(g.x.abs()).max(g.y.abs()))
            })
        });
        let (gradient_norm_squared, gradient_max) = norms
            .iter()
            .fold((0.0, 0.0f64), |(s, m), (a, b)| (s + a, m.max(*b)));
        Evaluation {
            terms,
            moments,
            gradient_norm_squared,
            gradient_max,
            min_ratio,
        }
    }
}

fn terms(shape: f64, edge: f64, area: f64, centroid: f64) -> Terms {
    Terms {
        total: shape + edge + area + centroid,
        shape,
        edge,
        area,
        centroid,
        volume: None,
    }
}

impl Objective<DVec2> for Energy {
    type Evaluation = Evaluation;

    fn total(eval: &Evaluation) -> f64 {
        eval.terms.total
    }

    fn gradient_norm_squared(eval: &Evaluation) -> f64 {
        eval.gradient_norm_squared
    }

    fn evaluate_with_gradient(&mut self, x: &[DVec2], grad: &mut [DVec2]) -> Evaluation {
        self.evaluate(x, Some(grad))
    }

    fn step_and_evaluate(&mut self, x: &mut [DVec2], grad: &mut [DVec2], delta: f64) -> Evaluation {
        Energy::step_and_evaluate(self, x, grad, delta)
    }

    fn evaluate_trial(
        &mut self,
        base: &[DVec2],
        grad: &[DVec2],
        delta: f64,
        trial: &mut [DVec2],
        trial_grad: &mut [DVec2],
    ) -> Evaluation {
        Energy::evaluate_trial(self, base, grad, delta, trial, trial_grad)
    }
}

/// The reference value of a term that is the mean of its elements' values:
/// (1/len) Σₖ valueₖ, summed in element order.
pub fn element_mean(len: usize, value: impl Fn(usize) -> f64) -> f64 {
    let sum: f64 = (0..len).map(value).sum();
    sum / len as f64
}

/// The reference gradient of such a term: each element's gradient at its N vertices, scaled by
/// 1/len and added onto those vertices in element order (`n` vertices in all).
pub fn element_mean_gradient<P: Point, const N: usize>(
    n: usize,
    len: usize,
    element: impl Fn(usize) -> ([usize; N], [P; N]),
) -> Vec<P> {
    let mut grad = vec![P::ZERO; n];
    let scale = 1.0 / len as f64;
    for k in 0..len {
        let (vertices, g) = element(k);
        for c in 0..N {
            grad[vertices[c]] += g[c] * scale;
        }
    }
    grad
}

/// Test helpers shared by the terms' gradient checks.
#[cfg(test)]
pub(crate) mod testing {
    use super::Point;
    use glam::DVec2;

    use crate::mesh::pair::Triangle;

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
        let c = crate::math::geometry::centroid(&target);
        let s = crate::math::geometry::rms_radius(&target);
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

    /// Largest error between an analytic gradient and central differences of `f`, relative to
    /// the gradient's largest component (in the plane or in space).
    pub fn gradient_error<P: Point>(x: &[P], grad: &[P], mut f: impl FnMut(&[P]) -> f64) -> f64 {
        let h = 1e-6;
        let scale = grad
            .iter()
            .map(|g| g.max_abs())
            .fold(0.0, f64::max)
            .max(1e-12);
        let mut worst: f64 = 0.0;
        let mut y = x.to_vec();
        for i in 0..x.len() {
            for axis in 0..P::DIM {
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

    /// Weights that tell the terms apart.
    const UNEVEN: Weights = Weights {
        shape: 0.7,
        edge: 2.0,
        area: 1.5,
        centroid: 0.3,
    };

    #[test]
    fn total_gradient_matches_finite_differences_and_terms_sum() {
        let (target, x, triangles) = mesh();
        let weights = UNEVEN;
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
        let m = crate::math::procrustes::RigidMotion {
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
    fn fused_evaluation_matches_the_reference_terms() {
        let (target, x, triangles) = mesh();
        let weights = UNEVEN;
        let mut energy = Energy::new(&target, &triangles, weights);
        let mut grad = vec![DVec2::ZERO; x.len()];
        let e = energy.evaluate(&x, Some(&mut grad));
        let s = ShapeTerm::new(&target);
        let ed = EdgeTerm::new(&target, &triangles);
        let a = AreaTerm::new(&target, &triangles);
        let c = CentroidTerm::new(&target);
        let close = |u: f64, v: f64| (u - v).abs() <= 1e-13 * v.abs().max(1.0);
        assert!(close(e.terms.shape, 0.7 * s.value(&x)));
        assert!(close(e.terms.edge, 2.0 * ed.value(&x)));
        assert!(close(e.terms.area, 1.5 * a.value(&x)));
        assert!(close(e.terms.centroid, 0.3 * c.value(&x)));
        let (gs, ge, ga, gc) = (
            s.gradient(&x),
            ed.gradient(&x),
            a.gradient(&x),
            c.gradient(&x),
        );
        for i in 0..x.len() {
            let want = gs[i] * 0.7 + ge[i] * 2.0 + ga[i] * 1.5 + gc[i] * 0.3;
            assert!((grad[i] - want).length() < 1e-13, "vertex {i}");
        }
        let sq: f64 = grad.iter().map(|g| g.length_squared()).sum();
        assert!(close(e.gradient_norm_squared, sq));
        // the moments give the Procrustes distance and the centroid
        let d = crate::math::procrustes::procrustes_distance(&x, &target);
        assert!((e.moments.procrustes_estimate() - d).abs() < 1e-12);
        assert!((e.moments.mean - crate::math::geometry::centroid(&x)).length() < 1e-15);
    }

    #[test]
    fn large_meshes_split_into_partitions_with_the_same_result() {
        // A bar of 200 × 40 cells: 24,000+ edges, so several partitions run in parallel.
        let pair = crate::input::builtin::bent_bar(200, 180.0).expect("bar");
        let norm = crate::method::simulate::Normalisation::of(pair.target());
        let q = norm.forward(pair.target());
        let x = norm.forward(pair.source());
        let tris = crate::method::simulate::oriented_on(&q, pair.triangles());
        let mut energy = Energy::new(&q, &tris, Weights::default());
        assert!(energy.partitions.len() > 1);
        let mut grad = vec![DVec2::ZERO; x.len()];
        let e = energy.evaluate(&x, Some(&mut grad));
        let parts = [
            ShapeTerm::new(&q).gradient(&x),
            EdgeTerm::new(&q, &tris).gradient(&x),
            AreaTerm::new(&q, &tris).gradient(&x),
            CentroidTerm::new(&q).gradient(&x),
        ];
        let scale = grad.iter().map(|g| g.length()).fold(0.0, f64::max);
        for i in 0..x.len() {
            let want = parts[0][i] + parts[1][i] + parts[2][i] + parts[3][i];
            assert!(
                (grad[i] - want).length() <= 1e-12 * scale,
                "vertex {i}: {} vs {want}",
                grad[i]
            );
        }
        // The same bits with one thread.
        let mut again = vec![DVec2::ZERO; x.len()];
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .expect("pool");
        let e1 = pool.install(|| energy.evaluate(&x, Some(&mut again)));
        assert_eq!(e, e1);
        assert_eq!(grad, again);
    }
}
