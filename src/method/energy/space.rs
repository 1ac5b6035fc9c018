//! The energy in space, fused (conventions §4 for triangle meshes made into tetrahedra, Kaji
//! 2016): the unknowns X are the mesh's n vertices followed by tetrisation's ghost vertices
//! ([`crate::mesh::tetrise`]), and every term compares X with the extended target Q̂.
//!
//! [`SpaceEnergy::evaluate`] fuses the terms into four passes: vertex sums; centroid residuals;
//! per-element values and gradient contributions, each element writing its own slots; and a
//! per-vertex gather that adds every slot of a vertex in a fixed order (a precomputed
//! incidence list). Every sum is over fixed chunks folded in order ([`crate::math::parallel`]),
//! so the energy and gradient have the same bits whatever the thread count.

use glam::{DMat3, DVec3};
use rayon::prelude::*;

use crate::math::dim::{Space, Triangle};
use crate::math::parallel::{CHUNK, chunks_mut_map, sum_chunks_from};
use crate::mesh::tetrise::Tetrisation;
use crate::record::terms::Terms;
use crate::record::trajectory::Inversions;

use super::weights::Weights;
use super::{AreaTerm, CentroidTerm, EdgeTerm, Evaluation, Moments, ShapeTerm, VolumeTerm};

/// The sums of pass 1.
#[derive(Clone, Copy)]
struct VertexSums {
    /// Σ (xᵢ − x₀) q̂ᵢᵀ over every unknown (for the shape fit).
    all_cross: DMat3,
    /// Σ (xᵢ − x₀) over the mesh vertices.
    offset: DVec3,
    /// Σ (xᵢ − x₀) q̃ᵢᵀ over the mesh vertices (for the Procrustes estimate).
    cross: DMat3,
    /// Σ ‖xᵢ − x₀‖² over the mesh vertices.
    square: f64,
}

impl VertexSums {
    const ZERO: VertexSums = VertexSums {
        all_cross: DMat3::ZERO,
        offset: DVec3::ZERO,
        cross: DMat3::ZERO,
        square: 0.0,
    };

    /// The sums over the unknowns `first..first + x.len()`, offsets from `origin`; `q` holds
    /// q̂ for the same range and `q_mesh` the mesh's centred target (all of it).
    #[inline(always)]
    fn over(first: usize, x: &[DVec3], q: &[DVec3], q_mesh: &[DVec3], origin: DVec3) -> VertexSums {
        let [mut a0, mut a1, mut a2] = [DVec3::ZERO; 3];
        for (xi, qi) in x.iter().zip(q) {
            let d = *xi - origin;
            a0 += d * qi.x;
            a1 += d * qi.y;
            a2 += d * qi.z;
        }
        let mesh = q_mesh.len().saturating_sub(first).min(x.len());
        let (mut offset, mut square) = (DVec3::ZERO, 0.0);
        let [mut c0, mut c1, mut c2] = [DVec3::ZERO; 3];
        for (xi, qi) in x[..mesh].iter().zip(&q_mesh[first.min(q_mesh.len())..]) {
            let d = *xi - origin;
            offset += d;
            c0 += d * qi.x;
            c1 += d * qi.y;
            c2 += d * qi.z;
            square += d.length_squared();
        }
        VertexSums {
            all_cross: DMat3::from_cols(a0, a1, a2),
            offset,
            cross: DMat3::from_cols(c0, c1, c2),
            square,
        }
    }
}

impl std::ops::Add for VertexSums {
    type Output = VertexSums;
    fn add(self, o: VertexSums) -> VertexSums {
        VertexSums {
            all_cross: self.all_cross + o.all_cross,
            offset: self.offset + o.offset,
            cross: self.cross + o.cross,
            square: self.square + o.square,
        }
    }
}

/// The sums of pass 2: Σ residual² and Σ residual direction.
#[derive(Clone, Copy, Default)]
struct ValueAndDirection(f64, DVec3);

impl std::ops::Add for ValueAndDirection {
    type Output = ValueAndDirection;
    fn add(self, o: ValueAndDirection) -> ValueAndDirection {
        ValueAndDirection(self.0 + o.0, self.1 + o.1)
    }
}

/// The whole energy in space for one extended target (behind [`super::Energy`]).
#[derive(Clone, Debug)]
pub struct SpaceEnergy {
    weights: Weights,
    shape: ShapeTerm<Space>,
    edge: EdgeTerm<Space>,
    area: AreaTerm<Space>,
    volume: VolumeTerm,
    centroid: CentroidTerm<Space>,
    /// qᵢ − mean(Q) over the mesh vertices.
    mesh_centred: Vec<DVec3>,
    target_spread: f64,
    /// Per-element gradient contributions: 2 per edge, then 3 per face, then 4 per tetrahedron,
    /// each already weighted.
    slots: Vec<DVec3>,
    /// For unknown i, its slots are `incidence[starts[i]..starts[i + 1]]`, in increasing order
    /// (only slots of terms with a non-zero weight).
    starts: Vec<u32>,
    incidence: Vec<u32>,
    /// 1 / (6 vₜ(reference)) per tetrahedron, when inversions are watched (else empty).
    reference: Vec<f64>,
}

/// The volume pass's sums: Σ values, and the smallest ratio seen (NaN ratios never win).
#[derive(Clone, Copy)]
struct SumAndMin(f64, f64);

impl Default for SumAndMin {
    fn default() -> Self {
        SumAndMin(0.0, f64::INFINITY)
    }
}

impl std::ops::Add for SumAndMin {
    type Output = SumAndMin;
    #[inline(always)]
    fn add(self, o: SumAndMin) -> SumAndMin {
        SumAndMin(self.0 + o.0, if o.1 < self.1 { o.1 } else { self.1 })
    }
}

/// ∑ of `f(element, slots)` over `count` elements of `corners` slots each, in fixed chunks of
/// [`CHUNK`] elements folded in order; `slots` is `None` when no gradient is wanted.
fn element_sum<T: Copy + Default + Send + std::ops::Add<Output = T>>(
    slots: &mut [DVec3],
    corners: usize,
    count: usize,
    want: bool,
    f: impl Fn(usize, Option<&mut [DVec3]>) -> T + Sync,
) -> T {
    let chunk = |c: usize, out: Option<&mut [DVec3]>| -> T {
        let range = c * CHUNK..((c + 1) * CHUNK).min(count);
        match out {
            Some(out) => range
                .zip(out.chunks_exact_mut(corners))
                .fold(T::default(), |s, (e, o)| s + f(e, Some(o))),
            None => range.fold(T::default(), |s, e| s + f(e, None)),
        }
    };
    let chunks = count.div_ceil(CHUNK);
    let partials: Vec<T> = if want {
        let slots = &mut slots[..count * corners];
        if chunks <= 1 {
            vec![chunk(0, Some(slots))]
        } else {
            slots
                .par_chunks_mut(CHUNK * corners)
                .enumerate()
                .map(|(c, out)| chunk(c, Some(out)))
                .collect()
        }
    } else if chunks <= 1 {
        vec![chunk(0, None)]
    } else {
        (0..chunks)
            .into_par_iter()
            .map(|c| chunk(c, None))
            .collect()
    };
    partials.into_iter().fold(T::default(), |a, b| a + b)
}

impl SpaceEnergy {
    /// Builds the energy for the normalised extended target `target` (Q̂: the mesh's vertices,
    /// then its ghosts as placed by `tets`), the mesh's `faces` and its tetrisation.
    pub fn new(
        target: &[DVec3],
        faces: &[Triangle],
        tets: &Tetrisation,
        weights: Weights,
    ) -> SpaceEnergy {
        let n = tets.vertex_count();
        let mesh = &target[..n];
        let mean = crate::math::geometry::centroid(mesh);
        let mesh_centred: Vec<DVec3> = mesh.iter().map(|q| *q - mean).collect();
        let target_spread = mesh_centred.iter().map(|q| q.length_squared()).sum();
        let edge = EdgeTerm::<Space>::new(target, &tets.edges());
        let area = AreaTerm::<Space>::new(mesh, faces);
        let volume = VolumeTerm::new(target, tets.tets());
        // The vertex of every slot, in slot order; slots of unweighted terms are left out.
        let mut owners: Vec<(u32, u32)> = Vec::new();
        let mut slot = 0u32;
        let mut add = |used: bool, vertices: &mut dyn Iterator<Item = u32>| {
            for v in vertices {
                if used {
                    owners.push((v, slot));
                }
                slot += 1;
            }
        };
        add(
            weights.edge != 0.0,
            &mut edge.edges.iter().flatten().copied(),
        );
        add(
            weights.area != 0.0,
            &mut area.triangles.iter().flatten().copied(),
        );
        add(
            weights.volume != 0.0,
            &mut volume.tets.iter().flatten().copied(),
        );
        let total = target.len();
        let mut starts = vec![0u32; total + 1];
        for &(v, _) in &owners {
            starts[v as usize + 1] += 1;
        }
        for i in 0..total {
            starts[i + 1] += starts[i];
        }
        let mut fill = starts.clone();
        let mut incidence = vec![0u32; owners.len()];
        for &(v, s) in &owners {
            incidence[fill[v as usize] as usize] = s;
            fill[v as usize] += 1;
        }
        SpaceEnergy {
            weights,
            shape: ShapeTerm::<Space>::new(target),
            slots: vec![DVec3::ZERO; slot as usize],
            edge,
            area,
            volume,
            centroid: CentroidTerm::<Space>::new(mesh),
            mesh_centred,
            target_spread,
            starts,
            incidence,
            reference: Vec::new(),
        }
    }

    /// From now on, every evaluation also measures each tetrahedron's signed volume at X
    /// relative to its signed volume on `reference` (an extended state normalised like X: the
    /// run's start with its ghosts); [`Evaluation<Space>::min_ratio`] is the smallest. Taken inside
    /// the volume term's pass (a separate lightweight pass when `w_volume` = 0).
    pub fn watch_inversions(&mut self, reference: &[DVec3]) {
        self.reference = (0..self.volume.len())
            .map(|t| 1.0 / self.volume.six_volume(t, reference))
            .collect();
    }

    /// The inverted tetrahedra of X (ratio to the watched reference ≤ 0), given its
    /// evaluation: counted by a pass only when `eval.min_ratio` ≤ 0.
    pub fn inversions(&self, x: &[DVec3], eval: &Evaluation<Space>) -> Inversions {
        let count = if eval.min_ratio <= 0.0 {
            self.reference
                .iter()
                .enumerate()
                .filter(|&(t, r)| self.volume.six_volume(t, x) * r <= 0.0)
                .count()
        } else {
            0
        };
        Inversions {
            min_ratio: eval.min_ratio,
            count,
        }
    }

    /// The largest α ≤ `cap` such that no tetrahedron inverts anywhere on the segment X − α'D,
    /// 0 ≤ α' ≤ α (`dir` = D): none oriented as on the target at X loses that orientation,
    /// none already inverted inverts further ([`crate::math::roots::first_loss`]); a minimum
    /// over every element (each searched only below the smallest α found before it in its
    /// fixed chunk), so the same whatever the thread count; `cap` when none would invert.
    pub fn flip_free_step(&self, x: &[DVec3], dir: &[DVec3], cap: f64) -> f64 {
        crate::math::parallel::min_chunks(self.volume.len(), cap, |k, below| {
            self.volume.first_inversion(k, x, dir, below)
        })
    }

    /// The weights in use.
    pub fn weights(&self) -> Weights {
        self.weights
    }

    /// The number of unknowns (mesh vertices and ghosts).
    pub fn len(&self) -> usize {
        self.shape.centred.len()
    }

    /// True when there are no unknowns.
    pub fn is_empty(&self) -> bool {
        self.shape.centred.is_empty()
    }

    /// The edges of the edge term (mesh edges and ghost edges), as pairs of unknowns.
    pub fn edges(&self) -> Vec<[usize; 2]> {
        self.edge
            .edges
            .iter()
            .map(|e| e.map(|i| i as usize))
            .collect()
    }

    /// E(X) by term, without the gradient.
    pub fn value(&mut self, x: &[DVec3]) -> Terms {
        self.evaluate(x, None).terms
    }

    /// E(X) by term, writing ∇E(X) into `grad` (overwritten; same length as `x`).
    pub fn value_and_gradient(&mut self, x: &[DVec3], grad: &mut [DVec3]) -> Terms {
        self.evaluate(x, Some(grad)).terms
    }

    /// The energy at X, its mesh-vertex moments and (when `grad` is given) its gradient. Terms
    /// of weight 0 are skipped and reported as 0.
    pub fn evaluate(&mut self, x: &[DVec3], grad: Option<&mut [DVec3]>) -> Evaluation<Space> {
        let origin = x.first().copied().unwrap_or(DVec3::ZERO);
        let (q, qm) = (&self.shape.centred, &self.mesh_centred);
        let sums = sum_chunks_from(VertexSums::ZERO, x.len(), |r| {
            VertexSums::over(r.start, &x[r.clone()], &q[r], qm, origin)
        });
        self.finish(x, sums, grad)
    }

    /// Takes the gradient step X ← X − δ∇E in place and evaluates the energy and gradient at
    /// the new X, the step fused into the first pass; the same bits as stepping, then
    /// [`evaluate`](SpaceEnergy::evaluate).
    pub fn step_and_evaluate(
        &mut self,
        x: &mut [DVec3],
        grad: &mut [DVec3],
        delta: f64,
    ) -> Evaluation<Space> {
        let origin = match (x.first(), grad.first()) {
            (Some(p), Some(g)) => *p - *g * delta,
            _ => DVec3::ZERO,
        };
        let (q, qm) = (&self.shape.centred, &self.mesh_centred);
        let g: &[DVec3] = grad;
        let partials = chunks_mut_map(x, |first, chunk| {
            for (p, gi) in chunk.iter_mut().zip(&g[first..]) {
                *p -= *gi * delta;
            }
            VertexSums::over(first, chunk, &q[first..first + chunk.len()], qm, origin)
        });
        let sums = partials.into_iter().fold(VertexSums::ZERO, |a, b| a + b);
        self.finish(x, sums, Some(grad))
    }

    /// Evaluates the energy and gradient at `trial` = `base` − δ `grad` (written into `trial`),
    /// the step fused into the first pass; the same bits as writing the trial point, then
    /// [`evaluate`](SpaceEnergy::evaluate).
    pub fn evaluate_trial(
        &mut self,
        base: &[DVec3],
        grad: &[DVec3],
        delta: f64,
        trial: &mut [DVec3],
        trial_grad: &mut [DVec3],
    ) -> Evaluation<Space> {
        let origin = match (base.first(), grad.first()) {
            (Some(p), Some(g)) => *p - *g * delta,
            _ => DVec3::ZERO,
        };
        let (q, qm) = (&self.shape.centred, &self.mesh_centred);
        let partials = chunks_mut_map(trial, |first, chunk| {
            let end = first + chunk.len();
            for ((t, p), gi) in chunk
                .iter_mut()
                .zip(&base[first..end])
                .zip(&grad[first..end])
            {
                *t = *p - *gi * delta;
            }
            VertexSums::over(first, chunk, &q[first..end], qm, origin)
        });
        let sums = partials.into_iter().fold(VertexSums::ZERO, |a, b| a + b);
        self.finish(trial, sums, Some(trial_grad))
    }

    /// Passes 2–4 of an evaluation, given the vertex sums of pass 1.
    fn finish(
        &mut self,
        x: &[DVec3],
        sums: VertexSums,
        grad: Option<&mut [DVec3]>,
    ) -> Evaluation<Space> {
        let n = self.centroid.len();
        let nf = n as f64;
        let w = self.weights;
        let origin = x.first().copied().unwrap_or(DVec3::ZERO);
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
                .value_and_coefficient(self.shape.fit_from(sums.all_cross));
            (v, c * w.shape)
        } else {
            (0.0, DMat3::ZERO)
        };

        // Pass 2: the centroid residuals of the mesh vertices and their mean direction.
        let centroid = &self.centroid;
        let residuals = || {
            if w.centroid == 0.0 {
                return (0.0, DVec3::ZERO);
            }
            let s = sum_chunks_from(ValueAndDirection::default(), n, |r| {
                r.fold(ValueAndDirection::default(), |s, i| {
                    let (v, g) = centroid.element(i, x[i] - mean);
                    s + ValueAndDirection(v, g)
                })
            });
            (s.0, s.1 / nf)
        };

        // Pass 3: every element's value, and its weighted gradient into its own slots.
        let want = grad.is_some();
        let (edge, area, volume) = (&self.edge, &self.area, &self.volume);
        let scale = |weight: f64, count: usize| {
            if count == 0 {
                0.0
            } else {
                weight / count as f64
            }
        };
        let (se, sa, sv) = (
            scale(w.edge, edge.len()),
            scale(w.area, area.len()),
            scale(w.volume, volume.len()),
        );
        let slots = &mut self.slots;
        let reference = &self.reference;
        let watch = !reference.is_empty();
        let mut elements = || {
            let (edge_slots, rest) = slots.split_at_mut(2 * edge.len());
            let (face_slots, tet_slots) = rest.split_at_mut(3 * area.len());
            let edge_sum = if w.edge == 0.0 {
                0.0
            } else {
                element_sum(edge_slots, 2, edge.len(), want, |e, out| {
                    let (_, v, g) = edge.element(e, x);
                    if let Some(out) = out {
                        out[0] = g * se;
                        out[1] = -(g * se);
                    }
                    v
                })
            };
            let area_sum = if w.area == 0.0 {
                0.0
            } else {
                element_sum(face_slots, 3, area.len(), want, |k, out| {
                    let (_, v, g) = area.element(k, x);
                    if let Some(out) = out {
                        for c in 0..3 {
                            out[c] = g[c] * sa;
                        }
                    }
                    v
                })
            };
            let SumAndMin(volume_sum, min_ratio) = if w.volume == 0.0 {
                if watch {
                    element_sum(tet_slots, 4, volume.len(), false, |t, _| {
                        SumAndMin(0.0, volume.six_volume(t, x) * reference[t])
                    })
                } else {
                    SumAndMin::default()
                }
            } else {
                element_sum(tet_slots, 4, volume.len(), want, |t, out| {
                    let (_, v, g, det) = volume.element_with_volume(t, x);
                    if let Some(out) = out {
                        for c in 0..4 {
                            out[c] = g[c] * sv;
                        }
                    }
                    let ratio = if watch {
                        det * reference[t]
                    } else {
                        f64::INFINITY
                    };
                    SumAndMin(v, ratio)
                })
            };
            (edge_sum, area_sum, volume_sum, min_ratio)
        };
        let ((centroid_sum, mean_dir), (edge_sum, area_sum, volume_sum, min_ratio)) =
            if x.len() > CHUNK {
                rayon::join(residuals, elements)
            } else {
                (residuals(), elements())
            };
        let shape = w.shape * shape_value;
        let edge_term = se * edge_sum;
        let area_term = sa * area_sum;
        let volume_term = sv * volume_sum;
        let centroid_term = w.centroid * centroid_sum / nf;
        let terms = Terms {
            total: shape + edge_term + area_term + volume_term + centroid_term,
            shape,
            edge: edge_term,
            area: area_term,
            volume: Some(volume_term),
            centroid: centroid_term,
        };
        let Some(grad) = grad else {
            return Evaluation {
                terms,
                moments,
                gradient_norm_squared: 0.0,
                gradient_max: 0.0,
                min_ratio,
            };
        };

        // Pass 4: per unknown, shape + centroid + its slots in their fixed order.
        let centroid_scale = 2.0 * w.centroid / nf;
        let (q, slots, starts, incidence) = (
            &self.shape.centred,
            &self.slots,
            &self.starts,
            &self.incidence,
        );
        let norms: Vec<(f64, f64)> = chunks_mut_map(grad, |first, chunk| {
            let mut sq = 0.0;
            let mut max = 0.0f64;
            for (k, out) in chunk.iter_mut().enumerate() {
                let i = first + k;
                let mut g = shape_coefficient * q[i];
                if i < n && w.centroid != 0.0 {
                    let dir = centroid.element(i, x[i] - mean).1;
                    g += (dir - mean_dir) * centroid_scale;
                }
                for &s in &incidence[starts[i] as usize..starts[i + 1] as usize] {
                    g += slots[s as usize];
                }
                *out = g;
                sq += g.length_squared();
                max = max.max(g.abs().max_element());
            }
            (sq, max)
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
