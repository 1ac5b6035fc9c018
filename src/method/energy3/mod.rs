//! The simulator's energy in space (conventions §4 for triangle meshes made into tetrahedra, Kaji
//! 2016): E = w_shape E_shape + w_edge E_edge + w_area E_area + w_volume E_volume +
//! w_centroid E_centroid, each term with its value and analytic gradient in its own file.
//!
//! The unknowns X are the mesh's n vertices followed by tetrisation's ghost vertices
//! ([`crate::mesh::tetrise`]); every term compares X with the extended target Q̂ (Q with its own
//! ghosts). All of it is evaluated on normalised shapes (input divided by s, the RMS radius of
//! Q's mesh vertices), so weights and step sizes mean what they mean in 2D.
//!
//! * shape — over every unknown, ghosts included ([`ShapeTerm3`]);
//! * edge — over the tetrahedra's unique edges: the mesh's and each ghost's ([`EdgeTerm3`]);
//! * area — unsigned face areas of the mesh ([`AreaTerm3`]);
//! * volume — signed tetrahedron volumes, so the surface cannot invert ([`VolumeTerm`]);
//! * centroid — the mesh's own vertices only ([`CentroidTerm3`]).
//!
//! [`Energy3::evaluate`] fuses the terms into four passes: vertex sums; centroid residuals;
//! per-element values and gradient contributions, each element writing its own slots; and a
//! per-vertex gather that adds every slot of a vertex in a fixed order (a precomputed
//! incidence list). Every sum is over fixed chunks folded in order ([`crate::math::parallel`]), so
//! the energy and gradient have the same bits whatever the thread count.

mod area;
mod centroid;
mod edge;
mod shape;
mod volume;

pub use area::AreaTerm3;
pub use centroid::CentroidTerm3;
pub use edge::EdgeTerm3;
pub use shape::ShapeTerm3;
pub use volume::VolumeTerm;

use glam::{DMat3, DVec3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::math::parallel::{CHUNK, chunks_mut_map, sum_chunks_from};
use crate::mesh::pair::Triangle;
use crate::mesh::tetrise::Tetrisation;
use crate::mesh::topology::unique_edges;
use crate::method::energy::Terms;
use crate::method::stepper::Objective;
use crate::record::trajectory::Inversions;

/// The weights of the five 3D terms; every weight is ≥ 0.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Weights3 {
    /// Weight of the shape-matching term ‖AᵀA − I‖².
    pub shape: f64,
    /// Weight of the relative edge-length term.
    pub edge: f64,
    /// Weight of the relative (unsigned) face-area term.
    pub area: f64,
    /// Weight of the relative signed tetrahedron-volume term.
    pub volume: f64,
    /// Weight of the distance-from-centroid term.
    pub centroid: f64,
}

impl Weights3 {
    /// Default weight of the shape term (as in 2D).
    pub const DEFAULT_SHAPE: f64 = 1.0;
    /// Default weight of the edge term (as in 2D).
    pub const DEFAULT_EDGE: f64 = 1.0;
    /// Default weight of the area term (as in 2D).
    pub const DEFAULT_AREA: f64 = 1.0;
    /// Default weight of the volume term: like the others, a relative error squared.
    pub const DEFAULT_VOLUME: f64 = 1.0;
    /// Default weight of the centroid term (as in 2D).
    pub const DEFAULT_CENTROID: f64 = 1.0;

    /// The shape term alone: the report's original algorithm (figure 1, top row).
    pub const SHAPE_ONLY: Weights3 = Weights3 {
        shape: 1.0,
        edge: 0.0,
        area: 0.0,
        volume: 0.0,
        centroid: 0.0,
    };

    /// The weights with their names, in the order of the terms.
    pub fn named(&self) -> [(&'static str, f64); 5] {
        [
            ("shape", self.shape),
            ("edge", self.edge),
            ("area", self.area),
            ("volume", self.volume),
            ("centroid", self.centroid),
        ]
    }

    /// These weights with every term but the `k`-th (in the order of [`Weights3::named`]) set to 0:
    /// the energy of one term alone, to blame a term.
    pub fn only(&self, k: usize) -> Weights3 {
        let w = self.named()[k.min(4)].1;
        let mut only = Weights3 {
            shape: 0.0,
            edge: 0.0,
            area: 0.0,
            volume: 0.0,
            centroid: 0.0,
        };
        match k {
            0 => only.shape = w,
            1 => only.edge = w,
            2 => only.area = w,
            3 => only.volume = w,
            _ => only.centroid = w,
        }
        only
    }

    /// The smallest non-zero weight (the floor of the energy scale in the stall test of
    /// [`crate::method::simulate::STALL_GRADIENT`]); 0 when every weight is 0.
    pub fn smallest(&self) -> f64 {
        crate::method::energy::smallest_weight(&self.named())
    }

    /// The names of the terms with a non-zero weight, joined by `+`.
    pub fn describe(&self) -> String {
        let used: Vec<&str> = self
            .named()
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

impl Default for Weights3 {
    fn default() -> Self {
        Weights3 {
            shape: Self::DEFAULT_SHAPE,
            edge: Self::DEFAULT_EDGE,
            area: Self::DEFAULT_AREA,
            volume: Self::DEFAULT_VOLUME,
            centroid: Self::DEFAULT_CENTROID,
        }
    }
}

/// Sums over the mesh's own vertices taken in the fused pass, from which the centroid and the
/// Procrustes distance follow without another pass (offsets from x₀, to keep them small).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Moments3 {
    /// The number of mesh vertices n.
    pub n: usize,
    /// mean(X) over the mesh vertices.
    pub mean: DVec3,
    /// H = Σᵢ (xᵢ − x₀) q̃ᵢᵀ over the mesh vertices, q̃ᵢ = qᵢ − mean(Q) (equal to Σ x̃ᵢ q̃ᵢᵀ).
    pub cross: DMat3,
    /// Σᵢ ‖xᵢ − mean(X)‖² over the mesh vertices.
    pub spread: f64,
    /// Σᵢ ‖q̃ᵢ‖² of the target's mesh vertices.
    pub target_spread: f64,
}

impl Moments3 {
    /// The Procrustes distance of the mesh vertices from the moments, by the closed form
    /// d² = (Σ‖x̃‖² + Σ‖q̃‖² − 2 (σ₀ + σ₁ + σ₂)) / n with σ the signed singular values of H
    /// (the best proper rotation's tr(R H)). It loses accuracy to cancellation below
    /// d ≈ 1e-7; use [`crate::math::procrustes::procrustes_distance3`] there.
    pub fn procrustes_estimate(&self) -> f64 {
        let (_, sigma, _) = crate::math::map3::signed_svd(self.cross);
        let d2 = (self.spread + self.target_spread - 2.0 * (sigma.x + sigma.y + sigma.z))
            / self.n as f64;
        d2.max(0.0).sqrt()
    }
}

/// One evaluation of the 3D energy at X.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Evaluation3 {
    /// E(X) by term (`volume` is always `Some`).
    pub terms: Terms,
    /// The mesh-vertex sums of the pass.
    pub moments: Moments3,
    /// ‖∇E(X)‖² (0 when the gradient was not asked for).
    pub gradient_norm_squared: f64,
    /// The largest |component| of ∇E(X) (0 when the gradient was not asked for).
    pub gradient_max: f64,
    /// The smallest ratio of a tetrahedron's signed volume at X to its volume on the watched
    /// reference ([`Energy3::watch_inversions`]); ∞ when nothing is watched.
    /// [`Energy3::inversions`] counts the inverted tetrahedra when it is ≤ 0.
    pub min_ratio: f64,
}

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

/// The whole 3D energy for one extended target.
#[derive(Clone, Debug)]
pub struct Energy3 {
    weights: Weights3,
    shape: ShapeTerm3,
    edge: EdgeTerm3,
    area: AreaTerm3,
    volume: VolumeTerm,
    centroid: CentroidTerm3,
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

impl Energy3 {
    /// Builds the energy for the normalised extended target `target` (Q̂: the mesh's vertices,
    /// then its ghosts as placed by `tets`), the mesh's `faces` and its tetrisation.
    pub fn new(
        target: &[DVec3],
        faces: &[Triangle],
        tets: &Tetrisation,
        weights: Weights3,
    ) -> Energy3 {
        let n = tets.vertex_count();
        let mesh = &target[..n];
        let mean = crate::math::geometry::centroid(mesh);
        let mesh_centred: Vec<DVec3> = mesh.iter().map(|q| *q - mean).collect();
        let target_spread = mesh_centred.iter().map(|q| q.length_squared()).sum();
        let tet_faces: Vec<Triangle> = tets
            .tets()
            .iter()
            .flat_map(|&[a, b, c, d]| [[a, b, c], [a, b, d], [a, c, d], [b, c, d]])
            .collect();
        let edge = EdgeTerm3::new(target, &unique_edges(&tet_faces));
        let area = AreaTerm3::new(mesh, faces);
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
            &mut area.faces.iter().flatten().copied(),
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
        Energy3 {
            weights,
            shape: ShapeTerm3::new(target),
            slots: vec![DVec3::ZERO; slot as usize],
            edge,
            area,
            volume,
            centroid: CentroidTerm3::new(mesh),
            mesh_centred,
            target_spread,
            starts,
            incidence,
            reference: Vec::new(),
        }
    }

    /// From now on, every evaluation also measures each tetrahedron's signed volume at X
    /// relative to its signed volume on `reference` (an extended state normalised like X: the
    /// run's start with its ghosts); [`Evaluation3::min_ratio`] is the smallest. Taken inside
    /// the volume term's pass (a separate lightweight pass when `w_volume` = 0).
    pub fn watch_inversions(&mut self, reference: &[DVec3]) {
        self.reference = (0..self.volume.len())
            .map(|t| 1.0 / self.volume.six_volume(t, reference))
            .collect();
    }

    /// The inverted tetrahedra of X (ratio to the watched reference ≤ 0), given its
    /// evaluation: counted by a pass only when `eval.min_ratio` ≤ 0.
    pub fn inversions(&self, x: &[DVec3], eval: &Evaluation3) -> Inversions {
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

    /// The weights in use.
    pub fn weights(&self) -> Weights3 {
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
    pub fn evaluate(&mut self, x: &[DVec3], grad: Option<&mut [DVec3]>) -> Evaluation3 {
        let origin = x.first().copied().unwrap_or(DVec3::ZERO);
        let (q, qm) = (&self.shape.centred, &self.mesh_centred);
        let sums = sum_chunks_from(VertexSums::ZERO, x.len(), |r| {
            VertexSums::over(r.start, &x[r.clone()], &q[r], qm, origin)
        });
        self.finish(x, sums, grad)
    }

    /// Takes the gradient step X ← X − δ∇E in place and evaluates the energy and gradient at
    /// the new X, the step fused into the first pass; the same bits as stepping, then
    /// [`evaluate`](Energy3::evaluate).
    pub fn step_and_evaluate(
        &mut self,
        x: &mut [DVec3],
        grad: &mut [DVec3],
        delta: f64,
    ) -> Evaluation3 {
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
    /// [`evaluate`](Energy3::evaluate).
    pub fn evaluate_trial(
        &mut self,
        base: &[DVec3],
        grad: &[DVec3],
        delta: f64,
        trial: &mut [DVec3],
        trial_grad: &mut [DVec3],
    ) -> Evaluation3 {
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
    fn finish(&mut self, x: &[DVec3], sums: VertexSums, grad: Option<&mut [DVec3]>) -> Evaluation3 {
        let n = self.centroid.len();
        let nf = n as f64;
        let w = self.weights;
        let origin = x.first().copied().unwrap_or(DVec3::ZERO);
        let shift = sums.offset / nf;
        let mean = origin + shift;
        let moments = Moments3 {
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
            return Evaluation3 {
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
        Evaluation3 {
            terms,
            moments,
            gradient_norm_squared,
            gradient_max,
            min_ratio,
        }
    }
}

impl Objective<DVec3> for Energy3 {
    type Evaluation = Evaluation3;

    fn total(eval: &Evaluation3) -> f64 {
        eval.terms.total
    }

    fn gradient_norm_squared(eval: &Evaluation3) -> f64 {
        eval.gradient_norm_squared
    }

    fn evaluate_with_gradient(&mut self, x: &[DVec3], grad: &mut [DVec3]) -> Evaluation3 {
        self.evaluate(x, Some(grad))
    }

    fn step_and_evaluate(
        &mut self,
        x: &mut [DVec3],
        grad: &mut [DVec3],
        delta: f64,
    ) -> Evaluation3 {
        Energy3::step_and_evaluate(self, x, grad, delta)
    }

    fn evaluate_trial(
        &mut self,
        base: &[DVec3],
        grad: &[DVec3],
        delta: f64,
        trial: &mut [DVec3],
        trial_grad: &mut [DVec3],
    ) -> Evaluation3 {
        Energy3::evaluate_trial(self, base, grad, delta, trial, trial_grad)
    }
}

/// Test helpers shared by the 3D terms' gradient checks.
#[cfg(test)]
pub(crate) mod testing {
    pub use crate::method::energy::testing::gradient_error;
    use glam::DVec3;

    use crate::mesh::pair::Triangle;
    use crate::mesh::tetrise::{Tet, TetMode, Tetrisation};

    /// A small tetrised mesh: extended target, a deformed extended state, and its parts.
    pub struct Mesh3 {
        /// The number of mesh vertices.
        pub real: usize,
        /// Q̂, normalised, with ghosts.
        pub target: Vec<DVec3>,
        /// An irregular deformation of Q̂ to evaluate at.
        pub x: Vec<DVec3>,
        pub faces: Vec<Triangle>,
        pub tets: Vec<Tet>,
        pub tetrisation: Tetrisation,
        /// The unique edges of the tetrahedra.
        pub edges: Vec<[usize; 2]>,
    }

    /// A short bent tube (4 rings of 5), tetrised by `mode`, and a deformed copy.
    pub fn mesh_with(mode: TetMode) -> Mesh3 {
        let pair = crate::input::builtin3::bent_tube(4, 5, 70.0).expect("tube");
        let q = pair.target();
        let c = crate::math::geometry::centroid(q);
        let s = crate::math::geometry::rms_radius(q);
        let q: Vec<DVec3> = q.iter().map(|p| (*p - c) / s).collect();
        let faces = pair.triangles().to_vec();
        let tetrisation = Tetrisation::new(&faces, q.len(), mode);
        let target = tetrisation.extend(&q, &faces);
        let x = target
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let t = i as f64;
                DVec3::new(
                    1.2 * p.x + 0.2 * p.y + 0.05 * t.sin(),
                    0.9 * p.y - 0.1 * p.z + 0.04 * (2.0 * t).cos(),
                    1.1 * p.z + 0.1 * p.x + 0.03 * (3.0 * t).sin(),
                )
            })
            .collect();
        let tet_faces: Vec<Triangle> = tetrisation
            .tets()
            .iter()
            .flat_map(|&[a, b, c, d]| [[a, b, c], [a, b, d], [a, c, d], [b, c, d]])
            .collect();
        Mesh3 {
            real: q.len(),
            target,
            x,
            tets: tetrisation.tets().to_vec(),
            faces,
            edges: crate::mesh::topology::unique_edges(&tet_faces),
            tetrisation,
        }
    }

    /// [`mesh_with`] the default (face) tetrisation.
    pub fn mesh() -> Mesh3 {
        mesh_with(TetMode::Face)
    }
}

#[cfg(test)]
mod tests {
    use super::testing::*;
    use super::*;
    use crate::mesh::tetrise::TetMode;

    /// Weights that tell the terms apart.
    const UNEVEN: Weights3 = Weights3 {
        shape: 0.7,
        edge: 2.0,
        area: 1.5,
        volume: 0.8,
        centroid: 0.3,
    };

    #[test]
    fn total_gradient_matches_finite_differences_in_both_modes() {
        for mode in [TetMode::Face, TetMode::Edge] {
            let m = mesh_with(mode);
            let mut energy = Energy3::new(&m.target, &m.faces, &m.tetrisation, UNEVEN);
            let mut grad = vec![DVec3::ZERO; m.x.len()];
            let t = energy.value_and_gradient(&m.x, &mut grad);
            assert_eq!(t, energy.value(&m.x));
            let v = t.volume.expect("3D terms have a volume");
            assert!((t.shape + t.edge + t.area + v + t.centroid - t.total).abs() < 1e-15);
            assert!(t.shape > 0.0 && t.edge > 0.0 && t.area > 0.0 && v > 0.0 && t.centroid > 0.0);
            let err = gradient_error(&m.x, &grad, |y| energy.value(y).total);
            assert!(err < 1e-6, "{mode}: relative gradient error {err}");
        }
    }

    #[test]
    fn fused_evaluation_matches_the_reference_terms() {
        let m = mesh();
        let mut energy = Energy3::new(&m.target, &m.faces, &m.tetrisation, UNEVEN);
        let mut grad = vec![DVec3::ZERO; m.x.len()];
        let e = energy.evaluate(&m.x, Some(&mut grad));
        let s = ShapeTerm3::new(&m.target);
        let ed = EdgeTerm3::new(&m.target, &m.edges);
        let a = AreaTerm3::new(&m.target[..m.real], &m.faces);
        let v = VolumeTerm::new(&m.target, &m.tets);
        let c = CentroidTerm3::new(&m.target[..m.real]);
        let close = |u: f64, w: f64| (u - w).abs() <= 1e-13 * w.abs().max(1.0);
        assert!(close(e.terms.shape, 0.7 * s.value(&m.x)));
        assert!(close(e.terms.edge, 2.0 * ed.value(&m.x)));
        assert!(close(e.terms.area, 1.5 * a.value(&m.x)));
        assert!(close(
            e.terms.volume.unwrap_or(f64::NAN),
            0.8 * v.value(&m.x)
        ));
        assert!(close(e.terms.centroid, 0.3 * c.value(&m.x)));
        let parts = [
            s.gradient(&m.x),
            ed.gradient(&m.x),
            a.gradient(&m.x),
            v.gradient(&m.x),
            c.gradient(&m.x),
        ];
        for i in 0..m.x.len() {
            let want = parts[0][i] * 0.7
                + parts[1][i] * 2.0
                + parts[2][i] * 1.5
                + parts[3][i] * 0.8
                + parts[4][i] * 0.3;
            assert!((grad[i] - want).length() < 1e-13, "unknown {i}");
        }
        let sq: f64 = grad.iter().map(|g| g.length_squared()).sum();
        assert!(close(e.gradient_norm_squared, sq));
        // The moments give the Procrustes distance and centroid of the mesh vertices.
        let (x, q) = (&m.x[..m.real], &m.target[..m.real]);
        let d = crate::math::procrustes::procrustes_distance3(x, q);
        assert!((e.moments.procrustes_estimate() - d).abs() < 1e-12);
        assert!((e.moments.mean - crate::math::geometry::centroid(x)).length() < 1e-15);
    }

    #[test]
    fn energy_and_gradient_vanish_on_rigid_motions_of_the_target() {
        let m = mesh_with(TetMode::Edge);
        let mut energy = Energy3::new(&m.target, &m.faces, &m.tetrisation, Weights3::default());
        let r = DMat3::from_axis_angle(DVec3::new(1.0, 0.5, -0.3).normalize(), 2.0);
        let x: Vec<DVec3> = m
            .target
            .iter()
            .map(|q| r * *q + DVec3::new(3.0, -1.0, 2.0))
            .collect();
        let mut grad = vec![DVec3::ZERO; x.len()];
        let t = energy.value_and_gradient(&x, &mut grad);
        assert!(t.total < 1e-24, "{t:?}");
        assert!(grad.iter().all(|g| g.length() < 1e-12));
    }

    #[test]
    fn zero_weights_skip_their_terms() {
        let m = mesh();
        let mut energy = Energy3::new(&m.target, &m.faces, &m.tetrisation, Weights3::SHAPE_ONLY);
        let mut grad = vec![DVec3::ZERO; m.x.len()];
        let t = energy.value_and_gradient(&m.x, &mut grad);
        assert_eq!(
            (t.edge, t.area, t.volume, t.centroid),
            (0.0, 0.0, Some(0.0), 0.0)
        );
        let want = ShapeTerm3::new(&m.target).gradient(&m.x);
        assert!(
            grad.iter()
                .zip(&want)
                .all(|(g, w)| (*g - *w).length() < 1e-14)
        );
    }

    #[test]
    fn large_meshes_give_the_same_bits_on_one_thread() {
        // 60 × 60 quads: 7,200 faces and ghosts, so every pass splits into chunks.
        let pair = crate::input::builtin3::bent_tube(61, 60, 120.0).expect("tube");
        let tets = Tetrisation::new(pair.triangles(), pair.vertex_count(), TetMode::Face);
        let q = tets.extend(pair.target(), pair.triangles());
        let x = tets.extend(pair.source(), pair.triangles());
        let mut energy = Energy3::new(&q, pair.triangles(), &tets, Weights3::default());
        assert!(x.len() > 2 * CHUNK);
        let mut grad = vec![DVec3::ZERO; x.len()];
        let e = energy.evaluate(&x, Some(&mut grad));
        let reference = [
            ShapeTerm3::new(&q).gradient(&x),
            EdgeTerm3::new(&q, &energy.edges()).gradient(&x),
            AreaTerm3::new(&q[..pair.vertex_count()], pair.triangles()).gradient(&x),
            VolumeTerm::new(&q, tets.tets()).gradient(&x),
            CentroidTerm3::new(&q[..pair.vertex_count()]).gradient(&x),
        ];
        let scale = grad.iter().map(|g| g.length()).fold(0.0, f64::max);
        for i in 0..x.len() {
            let want: DVec3 = reference.iter().map(|r| r[i]).sum();
            assert!((grad[i] - want).length() <= 1e-12 * scale, "unknown {i}");
        }
        let mut again = vec![DVec3::ZERO; x.len()];
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .expect("pool");
        let e1 = pool.install(|| energy.evaluate(&x, Some(&mut again)));
        assert_eq!(e, e1);
        assert_eq!(grad, again);
    }
}
