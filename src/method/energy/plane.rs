//! The energy in the plane, fused: every term and the gradient in a few passes over the
//! vertices and a fixed partition of the edges and triangles (conventions §4). Triangles are
//! expected oriented so that every target triangle has positive signed area.
//!
//! Every sum runs in an order fixed by the mesh alone (fixed vertex chunks, fixed element
//! partitions), so the energy and its gradient have the same bits whatever the thread count.

use std::ops::Range;

use glam::{DMat2, DVec2};
use rayon::prelude::*;

use crate::math::dim::{Plane, Triangle};
use crate::math::parallel::{CHUNK, chunks_mut_map, sum_chunks_from};
use crate::record::terms::Terms;
use crate::record::trajectory::Inversions;

use super::weights::Weights;
use super::{AreaTerm, CentroidTerm, EdgeTerm, Evaluation, Moments, ShapeTerm};

/// A contiguous share of the edges and triangles, with a scatter buffer covering the vertex
/// window its elements touch. Partitions are fixed by the mesh alone, and each scatters its
/// elements in order, so the gradient does not depend on how threads are scheduled.
#[derive(Clone, Debug)]
pub(super) struct Partition {
    edges: Range<usize>,
    triangles: Range<usize>,
    /// The first vertex of the window.
    lo: usize,
    /// Gradient contributions to vertices lo..lo + buffer.len().
    buffer: Vec<DVec2>,
}

/// The whole energy of conventions §4 for one target in the plane (behind [`super::Energy`]).
///
/// [`PlaneEnergy::evaluate`] computes every term and the gradient in a few fused passes (vertex
/// sums; centroid residuals; edges and triangles scattered per partition; one final
/// per-vertex pass), because at 50,000 vertices the cost is memory traffic, not arithmetic.
/// Each term's own file holds its per-element formula and a plain reference implementation.
#[derive(Clone, Debug)]
pub struct PlaneEnergy {
    weights: Weights,
    shape: ShapeTerm<Plane>,
    edge: EdgeTerm<Plane>,
    area: AreaTerm<Plane>,
    centroid: CentroidTerm<Plane>,
    target_spread: f64,
    pub(super) partitions: Vec<Partition>,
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

impl PlaneEnergy {
    /// Builds the energy for a normalised target and triangles oriented positively on it.
    pub fn new(target: &[DVec2], triangles: &[Triangle], weights: Weights) -> PlaneEnergy {
        let shape = ShapeTerm::<Plane>::new(target);
        let edge = EdgeTerm::<Plane>::new(target, triangles);
        let area = AreaTerm::<Plane>::new(target, triangles);
        let centroid = CentroidTerm::<Plane>::new(target);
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
        PlaneEnergy {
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
    /// run's start); [`Evaluation<Plane>::min_ratio`] is the smallest. The ratio is taken inside the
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
    pub fn inversions(&self, x: &[DVec2], eval: &Evaluation<Plane>) -> Inversions {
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

    /// The largest α ≤ `cap` such that no triangle inverts anywhere on the segment X − α'D,
    /// 0 ≤ α' ≤ α (`dir` = D): none oriented as on the target at X loses that orientation,
    /// none already inverted inverts further ([`crate::math::roots::first_loss`]); a minimum
    /// over every element (each searched only below the smallest α found before it in its
    /// fixed chunk), so the same whatever the thread count; `cap` when none would invert.
    pub fn flip_free_step(&self, x: &[DVec2], dir: &[DVec2], cap: f64) -> f64 {
        crate::math::parallel::min_chunks(self.area.len(), cap, |k, below| {
            self.area.first_inversion(k, x, dir, below)
        })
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
    /// [`evaluate`]: PlaneEnergy::evaluate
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
    /// trial point, then [`evaluate`](PlaneEnergy::evaluate).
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
