//! Affine-map interpolation of triangle meshes in space (conventions §2 lifted to 3D; Kaji 2016).
//!
//! A surface triangle has no unique 3×3 map, so the mesh is first tetrised
//! ([`Tetrisation`], `--tets face|edge`): ghost vertices are added, placed on the source P and
//! on the target Q each from its own pose, and every tetrahedron k = (v₀, v₁, v₂, v₃) gets the
//! edge matrix E_X = [x₁ − x₀, x₂ − x₀, x₃ − x₀]. Then, as in 2D ([`crate::method::interpolate`]):
//!
//! * A_k = E_Q E_P⁻¹ and B_k(V) = E_V E_P⁻¹ = Σ_c v_c g_cᵀ (g₁, g₂, g₃ the rows of E_P⁻¹,
//!   g₀ = −(g₁ + g₂ + g₃)); A_k = R_k S_k by the polar decomposition ([`map3::polar`],
//!   det R = +1), R_k = exp(\[ω_k\]×) with the rotation vector ω_k = θ_k u_k.
//! * A_k(t) ([`Interp`]): linear (1 − t)I + tA; polar R(t)((1 − t)I + tS); exp R(t) S^t, with
//!   R(t) = exp(t·\[ω_k\]×) and S^t through S's Jacobi eigen-decomposition ([`map3::sym_eigen`]).
//! * **Rotation consistency** ([`consistent_rotation_vectors`]): the principal log has
//!   θ ∈ [0, π], so two neighbouring tetrahedra turned by 179° and 181° about z get vectors
//!   179°·z and 179°·(−z). Breadth-first over neighbouring tetrahedra ([`tet_neighbours`]:
//!   tetrahedra sharing at least two vertices, i.e. an edge — face tetrahedra of faces sharing
//!   a mesh edge, and in edge mode also the tetrahedra of one face or of one edge ghost; three
//!   shared vertices would leave face tetrahedra without neighbours), from the lowest-indexed
//!   unvisited tetrahedron of each component, neighbours in increasing index, each newly
//!   reached ω_j is replaced by the member of its class u_j(θ_j + 2πk) nearest to the ω of the
//!   tetrahedron it was reached from ([`map3::nearest_rotation_vector`]).
//! * **Turns** ([`add_turns`]): `turns = K` adds 2πK along each tetrahedron's own axis, the
//!   axis oriented into the half-space of its component's reference axis d_c = Σ_k ω_k
//!   (tetrahedra in index order, after the walk) taken with a positive z component (else
//!   positive y, else positive x; +z when the sum vanishes). For rotations about ±z this is
//!   2D's θ + 2πK (counter-clockwise seen from +z). A rigid motion is ambiguous: a turn by 200°
//!   about a equals one by 160° about −a, and the principal log (which the walk keeps, every
//!   tetrahedron agreeing) takes the short way, 160° about −a; `turns = 1` with a·z > 0 gives
//!   200° about a.
//! * GE(V) = Σ_k w_k E(A_k(t), B_k(V)) + constraint, w_k = 1 or |vol_k(P)| / mean ([`ErrorKind`]):
//!   `frobenius` is quadratic, with the normal matrix K = Σ_k w_k G_k G_kᵀ over all n + ghost
//!   unknowns, the same for x, y and z and every t, factorised once ([`SparseCholesky`]); a
//!   frame is three back-substitutions. `symmetric` runs local–global iterations from the
//!   Frobenius solution (fit each tetrahedron's rotation by the polar decomposition of B_k,
//!   solve with targets R_fit S_k(t), keep the best iterate until the energy stops falling),
//!   then turns each component rigidly (3D Kabsch, about its real vertices' centroid) onto the
//!   Frobenius solution of the same t.
//! * [`Constraint`]: `centroid` — the mean of each component's **real** (mesh) vertices follows
//!   (1 − t) mean(P_c) + t mean(Q_c) exactly (ghosts are internal and do not count); `pin i` —
//!   real vertex i follows (1 − t) p_i + t q_i exactly.
//!
//! V(0) = P and V(1) = Q to rounding for every method: B_k(P̂) = I and B_k(Q̂) = A_k, the
//! ghosts of Q̂ being those the solve then reproduces. Frames hold the n real vertices only.
//!
//! The summary's `min_area_ratio` is, in 3D, the minimum over frames and tetrahedra of the
//! **signed volume** ratio vol_k(frame) / vol_k(P), with the frame's solved ghost positions: it
//! goes negative when a tetrahedron inverts (an unsigned face-area ratio could not show it).
//! Tetrahedra built from each pose are positively oriented in both (see [`crate::mesh::tetrise`]:
//! an edge tetrahedron's volume has the sign of n̂_f·(n̂_f + n̂_g) = 1 + n̂_f·n̂_g ≥ 0), except
//! where a pose folds two faces exactly flat onto each other and the edge ghost falls back to
//! one face's normal. Should a tetrahedron so be inverted between the poses (det A_k ≤ 0),
//! `polar`/`exp` refuse the pair naming its faces (`linear` follows it); a degenerate or
//! non-finite source tetrahedron is an input error naming its face.

use std::collections::VecDeque;
use std::f64::consts::TAU;

use glam::{DMat3, DVec3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::math::geometry::{centroid, rms_radius};
use crate::math::map3::{
    self, frobenius_squared, kabsch, nearest_rotation_vector, oriented_axis, outer, polar,
    rotation_exp, rotation_log, stretch, sym_apply_eigen, sym_eigen,
};
use crate::math::procrustes::procrustes_distance3;
use crate::math::sparse::SparseCholesky;
use crate::mesh::align::align3;
use crate::mesh::pair::{Pair3, PairError, Side, Triangle};
use crate::mesh::tetrise::{Ghost, Tet, TetMode, Tetrisation, edge_matrix, signed_volume};
use crate::mesh::topology::vertex_components;
use crate::method::interpolate::{
    Constraint, ErrorKind, Interp, InterpolateOptions, component_means, descend_while_falling,
    follow_centroid_paths, free_unknowns, normal_matrix,
};
use crate::record::trajectory::{Flips, Frame, Inversions, Summary, Trajectory3};

/// A source tetrahedron with |det E_P| below this fraction of s³ (s = the source's RMS
/// radius) is degenerate — the volume counterpart of [`crate::mesh::pair::DEGENERATE_AREA_RATIO`]
/// (a face tetrahedron's volume grows as area^{3/2}: 1e-12^{3/2} = 1e-18).
pub const DEGENERATE_VOLUME_RATIO: f64 = 1e-18;

/// Everything that defines a 3D interpolation run (the 2D options plus the tetrisation).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InterpolateOptions3 {
    /// The local interpolation function.
    pub interp: Interp,
    /// The local error function.
    pub error: ErrorKind,
    /// The constraint (a pinned vertex must be a real mesh vertex).
    pub constraint: Constraint,
    /// Weight each tetrahedron by its source volume over the mean volume (otherwise w_k = 1).
    pub area_weights: bool,
    /// Full turns added along every tetrahedron's rotation axis (see [`add_turns`]).
    pub turns: i32,
    /// Make rotation vectors consistent across neighbouring tetrahedra. Off only to show what
    /// the walk is for.
    pub consistent_rotations: bool,
    /// Run the rigid alignment pre-pass first (conventions §3, 3D Kabsch).
    pub align: bool,
    /// The number of frames F (≥ 2), at t = f / (F − 1).
    pub frames: usize,
    /// Which ghost vertices the tetrisation adds.
    pub tets: TetMode,
}

impl InterpolateOptions3 {
    /// Default number of frames (as in 2D).
    pub const DEFAULT_FRAMES: usize = InterpolateOptions::DEFAULT_FRAMES;
    /// Local-global iterations of the `symmetric` error stop at this count at the latest.
    pub const MAX_SYMMETRIC_ITERATIONS: usize = InterpolateOptions::MAX_SYMMETRIC_ITERATIONS;
    /// … or when an iteration lowers the energy by less than this fraction.
    pub const SYMMETRIC_TOLERANCE: f64 = InterpolateOptions::SYMMETRIC_TOLERANCE;

    /// Checks the values; errors name the CLI flag.
    pub fn validate(&self, vertex_count: usize) -> Result<()> {
        InterpolateOptions {
            frames: self.frames,
            constraint: self.constraint,
            ..InterpolateOptions::default()
        }
        .validate(vertex_count)
    }
}

impl Default for InterpolateOptions3 {
    fn default() -> Self {
        let base = InterpolateOptions::default();
        InterpolateOptions3 {
            interp: base.interp,
            error: base.error,
            constraint: base.constraint,
            area_weights: base.area_weights,
            turns: base.turns,
            consistent_rotations: base.consistent_rotations,
            align: base.align,
            frames: Self::DEFAULT_FRAMES,
            tets: TetMode::default(),
        }
    }
}

/// For each tetrahedron, the tetrahedra sharing at least two of its vertices (an edge), in
/// increasing index order.
pub fn tet_neighbours(tets: &[Tet]) -> Vec<Vec<usize>> {
    crate::mesh::topology::edge_neighbours(tets)
}

/// Rotation vectors made consistent (the walk of the module docs): breadth-first over
/// `neighbours` from the lowest-indexed unvisited tetrahedron, neighbours in the order given
/// (increasing), each newly reached vector replaced by its class member nearest to the vector
/// of the tetrahedron it was reached from.
pub fn consistent_rotation_vectors(vectors: &[DVec3], neighbours: &[Vec<usize>]) -> Vec<DVec3> {
    let mut out = vectors.to_vec();
    let mut seen = vec![false; vectors.len()];
    let mut queue = VecDeque::new();
    for start in 0..vectors.len() {
        if seen[start] {
            continue;
        }
        seen[start] = true;
        queue.push_back(start);
        while let Some(k) = queue.pop_front() {
            for &j in &neighbours[k] {
                if !seen[j] {
                    seen[j] = true;
                    out[j] = nearest_rotation_vector(out[j], out[k]);
                    queue.push_back(j);
                }
            }
        }
    }
    out
}

/// The reference axis of a set of rotation vectors: their sum (in order) normalised and
/// oriented to a positive z component (else positive y, else positive x); +z for a zero sum.
pub fn reference_axis<'a>(vectors: impl IntoIterator<Item = &'a DVec3>) -> DVec3 {
    let sum = vectors.into_iter().fold(DVec3::ZERO, |s, w| s + *w);
    let Some(d) = sum.try_normalize() else {
        return DVec3::Z;
    };
    let key = [d.z, d.y, d.x];
    match key.iter().find(|c| **c != 0.0) {
        Some(c) if *c < 0.0 => -d,
        _ => d,
    }
}

/// Adds `turns` full turns to every rotation vector: ω_k + 2π·turns·a_k with a_k the axis of
/// ω_k oriented into the half-space of its component's [`reference_axis`] (the reference axis
/// itself for a zero rotation); `component[k]` is tetrahedron k's component.
pub fn add_turns(vectors: &[DVec3], component: &[usize], turns: i32) -> Vec<DVec3> {
    if turns == 0 {
        return vectors.to_vec();
    }
    let count = component.iter().copied().max().map_or(0, |m| m + 1);
    let axes: Vec<DVec3> = (0..count)
        .map(|c| {
            reference_axis(
                vectors
                    .iter()
                    .zip(component)
                    .filter(|(_, k)| **k == c)
                    .map(|(w, _)| w),
            )
        })
        .collect();
    let shift = TAU * f64::from(turns);
    vectors
        .iter()
        .zip(component)
        .map(|(&w, &c)| w + oriented_axis(w, axes[c]) * shift)
        .collect()
}

/// One tetrahedron's precomputed data.
#[derive(Clone, Copy, Debug)]
struct Local {
    /// The gradient vectors g₀ … g₃ of the corners (B = Σ_c v_c g_cᵀ).
    g: [DVec3; 4],
    /// w_k.
    weight: f64,
    /// A_k.
    a: DMat3,
    /// ω_k, made consistent (and turned).
    omega: DVec3,
    /// S_k of A_k = R S.
    s: DMat3,
    /// S_k's eigenvalues (clamped positive for powers) and eigenvectors.
    s_eigen: (DVec3, DMat3),
}

impl Local {
    /// A_k(t) for the interpolation function.
    fn at(&self, interp: Interp, t: f64) -> DMat3 {
        match interp {
            Interp::Linear => DMat3::IDENTITY * (1.0 - t) + self.a * t,
            Interp::Polar => {
                rotation_exp(self.omega * t) * (DMat3::IDENTITY * (1.0 - t) + self.s * t)
            }
            Interp::Exp => rotation_exp(self.omega * t) * self.s_power(t),
        }
    }

    /// S_k(t), the symmetric part of A_k(t) (for the `symmetric` error).
    fn stretch_at(&self, interp: Interp, t: f64) -> DMat3 {
        match interp {
            Interp::Linear => stretch(self.at(interp, t)),
            Interp::Polar => DMat3::IDENTITY * (1.0 - t) + self.s * t,
            Interp::Exp => self.s_power(t),
        }
    }

    /// S^t = V diag(λ^t) Vᵀ.
    fn s_power(&self, t: f64) -> DMat3 {
        let (lambda, v) = self.s_eigen;
        sym_apply_eigen(lambda, v, |l| l.powf(t))
    }

    /// B_k(V).
    fn b(&self, tet: &Tet, v: &[DVec3]) -> DMat3 {
        (0..4).fold(DMat3::ZERO, |m, c| m + outer(v[tet[c]], self.g[c]))
    }
}

/// The face of the mesh a tetrahedron stands on (its first three vertices).
fn face_of(tetrisation: &Tetrisation, triangles: &[Triangle], tet: &Tet) -> usize {
    let base = [tet[0], tet[1], tet[2]];
    match tetrisation.ghosts()[tet[3] - tetrisation.vertex_count()] {
        Ghost::Face(k) => k,
        Ghost::Edge { faces: [f, g], .. } => {
            if triangles[f] == base {
                f
            } else {
                g
            }
        }
    }
}

/// A mesh pair prepared for 3D interpolation: tetrahedra, local maps, rotation vectors and
/// the factorised normal matrix.
#[derive(Debug)]
pub struct Interpolator3 {
    options: InterpolateOptions3,
    tetrisation: Tetrisation,
    /// P̂ and Q̂: the poses with their ghosts (P aligned first if asked).
    source: Vec<DVec3>,
    target: Vec<DVec3>,
    locals: Vec<Local>,
    /// vol_k(P̂), signed.
    source_volumes: Vec<f64>,
    /// Each extended vertex's component, and each component's extended vertices.
    component: Vec<usize>,
    members: Vec<Vec<usize>>,
    /// mean(P_c) and mean(Q_c) over each component's real vertices, and their count.
    component_means: Vec<(DVec3, DVec3, usize)>,
    /// For each extended vertex, its index among the free unknowns (usize::MAX for an anchor).
    free_index: Vec<usize>,
    /// K's column at the pinned vertex, restricted to free unknowns: (free index, K_ip).
    pin_column: Vec<(usize, f64)>,
    factor: SparseCholesky,
    factorizations: usize,
}

impl Interpolator3 {
    /// Tetrises and validates the pair for the options, and factorises K.
    pub fn new(pair: &Pair3, options: &InterpolateOptions3) -> Result<Interpolator3> {
        options.validate(pair.vertex_count())?;
        let pair = if options.align {
            align3(pair)
        } else {
            pair.clone()
        };
        let name = || pair.name_or("<unnamed>").to_owned();
        let triangles = pair.triangles();
        let n = pair.vertex_count();
        let tetrisation = Tetrisation::new(triangles, n, options.tets);
        let source = tetrisation.extend(pair.source(), triangles);
        let target = tetrisation.extend(pair.target(), triangles);
        let tets = tetrisation.tets();

        // Local maps; degenerate sources and inverted targets named by their faces.
        let scale = rms_radius(pair.source());
        let mut raw = Vec::with_capacity(tets.len());
        let mut flipped = Vec::new();
        for tet in tets {
            let ep = edge_matrix(&source, *tet);
            let det = ep.determinant();
            if !det.is_finite() || det.abs() <= DEGENERATE_VOLUME_RATIO * scale.powi(3) {
                return Err(Error::Pair {
                    name: name(),
                    defect: PairError::Degenerate {
                        side: Side::Source,
                        triangle: face_of(&tetrisation, triangles, tet),
                    },
                });
            }
            let inv = ep.inverse();
            let a = edge_matrix(&target, *tet) * inv;
            if !(inv.is_finite() && a.is_finite()) {
                return Err(Error::Pair {
                    name: name(),
                    defect: PairError::Degenerate {
                        side: Side::Target,
                        triangle: face_of(&tetrisation, triangles, tet),
                    },
                });
            }
            if a.determinant() <= 0.0 {
                flipped.push(face_of(&tetrisation, triangles, tet));
            }
            let (g1, g2, g3) = (inv.row(0), inv.row(1), inv.row(2));
            raw.push((a, [-(g1 + g2 + g3), g1, g2, g3], det / 6.0));
        }
        if !flipped.is_empty() && options.interp != Interp::Linear {
            flipped.sort_unstable();
            flipped.dedup();
            return Err(Error::Pair {
                name: name(),
                defect: PairError::OppositeOrientation {
                    triangles: flipped,
                    method: options.interp.name().to_owned(),
                },
            });
        }

        // Components of the extended vertices: a ghost joins the component of its face.
        let real_component = vertex_components(n, triangles);
        let mut component = real_component.clone();
        component.extend(tetrisation.ghosts().iter().map(|ghost| match *ghost {
            Ghost::Face(k) => real_component[triangles[k][0]],
            Ghost::Edge { a, .. } => real_component[a],
        }));
        let count = real_component.iter().copied().max().map_or(0, |m| m + 1);
        let tet_component: Vec<usize> = tets.iter().map(|t| component[t[0]]).collect();

        // Rotation vectors: principal logs, the walk, the turns.
        let polars: Vec<(DMat3, DMat3)> = raw.iter().map(|(a, _, _)| polar(*a)).collect();
        let principal: Vec<DVec3> = polars.iter().map(|(r, _)| rotation_log(*r)).collect();
        let walked = if options.consistent_rotations {
            consistent_rotation_vectors(&principal, &tet_neighbours(tets))
        } else {
            principal
        };
        let omegas = add_turns(&walked, &tet_component, options.turns);

        let mean_volume = raw.iter().map(|r| r.2.abs()).sum::<f64>() / raw.len() as f64;
        let locals: Vec<Local> = raw
            .iter()
            .zip(&polars)
            .zip(&omegas)
            .map(|((&(a, g, volume), &(_, s)), &omega)| {
                let (lambda, v) = sym_eigen(s);
                Local {
                    g,
                    weight: if options.area_weights {
                        volume.abs() / mean_volume
                    } else {
                        1.0
                    },
                    a,
                    omega,
                    s,
                    // S is positive definite for det A > 0; rounding must not make a power NaN.
                    s_eigen: (lambda.max(DVec3::splat(f64::MIN_POSITIVE)), v),
                }
            })
            .collect();
        let source_volumes = raw.iter().map(|r| r.2).collect();

        let total = tetrisation.total_count();
        let mut members = vec![Vec::new(); count];
        for (v, &c) in component.iter().enumerate() {
            members[c].push(v);
        }
        let pin = match options.constraint {
            Constraint::Pin(i) => Some(i),
            Constraint::Centroid => None,
        };
        let component_means = component_means(&source[..n], &target[..n], &component, count);
        // One anchor per component: its lowest real vertex, or the pinned one.
        let free_index = free_unknowns(total, n, &component, count, pin);
        let (factor, pin_column) =
            normal_matrix(tets, &free_index, pin, |k| (locals[k].weight, locals[k].g))?;
        Ok(Interpolator3 {
            options: options.clone(),
            tetrisation,
            source,
            target,
            locals,
            source_volumes,
            component,
            members,
            component_means,
            free_index,
            pin_column,
            factor,
            factorizations: 1,
        })
    }

    /// How many times K was factorised (once per interpolator, whatever the frame count).
    pub fn factorizations(&self) -> usize {
        self.factorizations
    }

    /// The tetrisation used.
    pub fn tetrisation(&self) -> &Tetrisation {
        &self.tetrisation
    }

    /// The rotation vector ω_k of every tetrahedron, after the walk and the turns.
    pub fn rotation_vectors(&self) -> Vec<DVec3> {
        self.locals.iter().map(|l| l.omega).collect()
    }

    /// The source the frames start from, with its ghosts (P̂, or P̂' after alignment).
    pub fn source_extended(&self) -> &[DVec3] {
        &self.source
    }

    /// The source's real vertices (P, or P' after alignment).
    pub fn source(&self) -> &[DVec3] {
        &self.source[..self.tetrisation.vertex_count()]
    }

    /// The frame at time t: the n real vertices.
    pub fn frame(&self, t: f64) -> Vec<DVec3> {
        let mut v = self.frame_extended(t);
        v.truncate(self.tetrisation.vertex_count());
        v
    }

    /// The frame at time t with its solved ghost vertices (n + ghosts).
    pub fn frame_extended(&self, t: f64) -> Vec<DVec3> {
        let interp = self.options.interp;
        let targets: Vec<DMat3> = self.locals.iter().map(|l| l.at(interp, t)).collect();
        let frobenius = self.solve(&targets, t);
        match self.options.error {
            ErrorKind::Frobenius => frobenius,
            ErrorKind::Symmetric => self.symmetric(t, frobenius),
        }
    }

    /// min over tetrahedra of vol_k(frame) / vol_k(P̂), for an extended frame.
    pub fn min_volume_ratio(&self, extended: &[DVec3]) -> f64 {
        self.volume_inversions(extended).min_ratio
    }

    /// The tetrahedra's signed volume ratios vol_k(frame) / vol_k(P̂) of an extended frame:
    /// the smallest and how many are ≤ 0.
    pub fn volume_inversions(&self, extended: &[DVec3]) -> Inversions {
        Inversions::of(
            self.tetrisation
                .tets()
                .iter()
                .zip(&self.source_volumes)
                .map(|(&tet, v0)| signed_volume(extended, tet) / v0),
        )
    }

    /// Minimises Σ w_k ‖A'_k − B_k(V)‖² for per-tetrahedron targets A'_k, then applies the
    /// constraint at time t.
    fn solve(&self, targets: &[DMat3], t: f64) -> Vec<DVec3> {
        let free = self.factor.dim();
        let mut columns = [vec![0.0; free], vec![0.0; free], vec![0.0; free]];
        for ((tet, local), a) in self
            .tetrisation
            .tets()
            .iter()
            .zip(&self.locals)
            .zip(targets)
        {
            let rows = [a.row(0), a.row(1), a.row(2)];
            for (&vertex, g) in tet.iter().zip(&local.g) {
                let f = self.free_index[vertex];
                if f != usize::MAX {
                    for (column, row) in columns.iter_mut().zip(&rows) {
                        column[f] += local.weight * g.dot(*row);
                    }
                }
            }
        }
        let pinned = match self.options.constraint {
            Constraint::Pin(i) => Some((i, self.source[i] * (1.0 - t) + self.target[i] * t)),
            Constraint::Centroid => None,
        };
        if let Some((_, p)) = pinned {
            for &(f, k) in &self.pin_column {
                for (column, c) in columns.iter_mut().zip(p.to_array()) {
                    column[f] -= k * c;
                }
            }
        }
        let [bx, by, bz] = &mut columns;
        self.factor
            .solve_many_in_place(&mut [bx.as_mut_slice(), by, bz]);
        let mut v: Vec<DVec3> = self
            .free_index
            .iter()
            .map(|&f| {
                if f == usize::MAX {
                    DVec3::ZERO
                } else {
                    DVec3::new(bx[f], by[f], bz[f])
                }
            })
            .collect();
        if let Some((i, p)) = pinned {
            v[i] = p;
        }
        self.place_components(&mut v, t);
        v
    }

    /// The component holding the pinned vertex, if any.
    fn pinned_component(&self) -> Option<usize> {
        match self.options.constraint {
            Constraint::Pin(i) => Some(self.component[i]),
            Constraint::Centroid => None,
        }
    }

    /// Translates every component without a pinned vertex so that the centroid of its real
    /// vertices is on its path.
    fn place_components(&self, v: &mut [DVec3], t: f64) {
        let n = self.tetrisation.vertex_count();
        let pinned = self.pinned_component();
        follow_centroid_paths(v, n, &self.component, &self.component_means, pinned, t);
    }

    /// E_R(V) = Σ w_k ‖S_k − S(B_k(V))‖² for the stretches S_k.
    fn symmetric_energy(&self, stretches: &[DMat3], v: &[DVec3]) -> f64 {
        self.tetrisation
            .tets()
            .iter()
            .zip(&self.locals)
            .zip(stretches)
            .map(|((tet, l), s)| l.weight * frobenius_squared(*s - stretch(l.b(tet, v))))
            .sum()
    }

    /// The local-global minimisation of the symmetric-part error from the Frobenius solution,
    /// turned rigidly onto it at the end.
    fn symmetric(&self, t: f64, frobenius: Vec<DVec3>) -> Vec<DVec3> {
        let interp = self.options.interp;
        let tets = self.tetrisation.tets();
        let stretches: Vec<DMat3> = self
            .locals
            .iter()
            .map(|l| l.stretch_at(interp, t))
            .collect();
        let mut best = descend_while_falling(
            frobenius.clone(),
            |v| self.symmetric_energy(&stretches, v),
            |v| {
                // Local step: each tetrahedron's current rotation (B_k = R S(B_k)), so that the
                // target R S_k is off from B_k by S_k − S(B_k), the term being minimised.
                let targets: Vec<DMat3> = tets
                    .iter()
                    .zip(&self.locals)
                    .zip(&stretches)
                    .map(|((tet, l), s)| map3::rotation(l.b(tet, v)) * *s)
                    .collect();
                self.solve(&targets, t)
            },
        );
        self.turn_onto(&mut best, &frobenius);
        best
    }

    /// Turns each component of `v` rigidly onto `reference` by least squares over its real
    /// vertices (Kabsch): about its real centroid, which lands on the reference's, or, for the
    /// pinned component, about the pinned vertex, which stays on its path.
    fn turn_onto(&self, v: &mut [DVec3], reference: &[DVec3]) {
        let n = self.tetrisation.vertex_count();
        let pin = match self.options.constraint {
            Constraint::Pin(i) => Some(i),
            Constraint::Centroid => None,
        };
        for (c, members) in self.members.iter().enumerate() {
            let real: Vec<usize> = members.iter().copied().filter(|&i| i < n).collect();
            let xs: Vec<DVec3> = real.iter().map(|&i| v[i]).collect();
            let rs: Vec<DVec3> = real.iter().map(|&i| reference[i]).collect();
            let (from, to) = match pin.filter(|&i| self.component[i] == c) {
                Some(i) => (v[i], v[i]),
                None => (centroid(&xs), centroid(&rs)),
            };
            let r = kabsch(&xs, &rs, from, to);
            for &i in members {
                v[i] = r * (v[i] - from) + to;
            }
        }
    }
}

/// A finished 3D interpolation: the trajectory and how many factorisations it took.
#[derive(Clone, Debug)]
pub struct InterpolationRun3 {
    /// The frames (real vertices) and summary; `summary.min_area_ratio` is the minimum signed
    /// volume ratio over frames and tetrahedra (see the module docs).
    pub trajectory: Trajectory3,
    /// Factorisations of K done for the run (1).
    pub factorizations: usize,
}

/// Interpolates every frame (in parallel) and returns the trajectory.
pub fn interpolate3(pair: &Pair3, options: &InterpolateOptions3) -> Result<InterpolationRun3> {
    let interpolator = Interpolator3::new(pair, options)?;
    let f = options.frames;
    let n = pair.vertex_count();
    // collect() keeps the frames in index order, whatever thread computed each.
    let computed: Vec<(Frame<DVec3>, Inversions)> = (0..f)
        .into_par_iter()
        .map(|k| {
            let t = k as f64 / (f - 1) as f64;
            let mut vertices = interpolator.frame_extended(t);
            let ratio = interpolator.volume_inversions(&vertices);
            vertices.truncate(n);
            let frame = Frame {
                index: k,
                t: Some(t),
                iteration: None,
                energy: None,
                vertices,
            };
            (frame, ratio)
        })
        .collect();
    let flips = Flips::of(computed.iter().map(|(_, r)| *r));
    let frames: Vec<Frame<DVec3>> = computed.into_iter().map(|(frame, _)| frame).collect();
    let last = frames
        .last()
        .map(|fr| fr.vertices.as_slice())
        .unwrap_or(&[]);
    // The Procrustes distance in normalised units: divided by Q's RMS radius about its centroid.
    let (centre, scale) = (centroid(pair.target()), rms_radius(pair.target()));
    let normalise =
        |x: &[DVec3]| -> Vec<DVec3> { x.iter().map(|p| (*p - centre) / scale).collect() };
    let procrustes = procrustes_distance3(&normalise(last), &normalise(pair.target()));
    let trajectory = Trajectory3 {
        command: "interpolate".to_owned(),
        params: serde_json::to_value(options).unwrap_or_default(),
        triangles: pair.triangles().to_vec(),
        target: pair.target().to_vec(),
        frames,
        summary: Summary {
            converged: true,
            iterations: f,
            procrustes,
            min_area_ratio: flips.worst_ratio,
            flips,
            crossing_frames: None,
            stop: "done".to_owned(),
        },
    };
    Ok(InterpolationRun3 {
        trajectory,
        factorizations: interpolator.factorizations(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn face_tetrahedra_neighbour_across_mesh_edges_and_edge_tetrahedra_within_a_face() {
        // Two faces sharing the edge 1–2, plus a face touching them at vertex 3 only.
        let tris: Vec<Triangle> = vec![[0, 1, 2], [1, 3, 2], [3, 4, 5]];
        let face = Tetrisation::new(&tris, 6, TetMode::Face);
        assert_eq!(tet_neighbours(face.tets()), vec![vec![1], vec![0], vec![]]);
        let edge = Tetrisation::new(&tris, 6, TetMode::Edge);
        // Edge mode: the interior edge 1–2 gets a ghost and two tets (faces 0 and 1); the lone
        // face keeps its face tet.
        assert_eq!(edge.tets().len(), 3);
        assert_eq!(tet_neighbours(edge.tets()), vec![vec![1], vec![0], vec![]]);
    }

    #[test]
    fn the_walk_unwraps_a_turn_past_half_a_revolution() {
        // A chain of rotations about z by 0°, 90°, 170°, 190°, 260°, 350°, seen principal.
        let degrees = [0.0f64, 90.0, 170.0, 190.0, 260.0, 350.0];
        let principal: Vec<DVec3> = degrees
            .iter()
            .map(|d| rotation_log(DMat3::from_rotation_z(d.to_radians())))
            .collect();
        assert!(principal[3].z < 0.0, "190° is seen as 170° about −z");
        let chain: Vec<Vec<usize>> = (0..6)
            .map(|k: usize| {
                [k.wrapping_sub(1), k + 1]
                    .into_iter()
                    .filter(|&j| j < 6)
                    .collect()
            })
            .collect();
        let walked = consistent_rotation_vectors(&principal, &chain);
        for (w, d) in walked.iter().zip(degrees) {
            assert!(
                (*w - DVec3::Z * d.to_radians()).length() < 1e-12,
                "{w} vs {d}°"
            );
        }
        // One turn more, counter-clockwise about +z.
        let turned = add_turns(&walked, &[0; 6], 1);
        for (w, d) in turned.iter().zip(degrees) {
            assert!((*w - DVec3::Z * (d + 360.0).to_radians()).length() < 1e-12);
        }
    }

    #[test]
    fn reference_axis_is_oriented_up() {
        assert_eq!(reference_axis(&[DVec3::new(0.0, 0.0, -2.0)]), DVec3::Z);
        assert_eq!(reference_axis(&[DVec3::new(0.0, -3.0, 0.0)]), DVec3::Y);
        assert_eq!(reference_axis(&[DVec3::X, -DVec3::X]), DVec3::Z);
    }

    #[test]
    fn options_serialise_with_the_tetrisation() {
        let options = InterpolateOptions3 {
            tets: TetMode::Edge,
            ..InterpolateOptions3::default()
        };
        let value = serde_json::to_value(&options).expect("serialises");
        assert_eq!(value["tets"], "edge");
        assert_eq!(value["interp"], "polar");
        let back: InterpolateOptions3 = serde_json::from_value(value).expect("reads back");
        assert_eq!(back, options);
        assert!(
            InterpolateOptions3 {
                frames: 1,
                ..options
            }
            .validate(3)
            .is_err()
        );
    }
}
