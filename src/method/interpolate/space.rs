//! Space's side of the interpolation: triangle meshes tetrised, 3×3 local maps, rotation
//! vectors made consistent by a walk, and the rigid turn of the `symmetric` error (conventions
//! §2 lifted to 3D; Kaji 2016).
//!
//! A surface triangle has no unique 3×3 map, so the mesh is first tetrised
//! ([`Tetrisation`], option `tets` face or edge): ghost vertices are added, placed on the source P and
//! on the target Q each from its own pose, and every tetrahedron k = (v₀, v₁, v₂, v₃) gets the
//! edge matrix E_X = [x₁ − x₀, x₂ − x₀, x₃ − x₀]. Then, as in the plane ([`super`]):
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
//! * GE(V) = Σ_k w_k E(A_k(t), B_k(V)) + constraint, w_k = 1 or |vol_k(P)| / mean ([`ErrorKind`](super::ErrorKind)):
//!   `frobenius` is quadratic, with the normal matrix K = Σ_k w_k G_k G_kᵀ over all n + ghost
//!   unknowns, the same for x, y and z and every t, factorised once ([`SparseCholesky`](crate::math::sparse::SparseCholesky)); a
//!   frame is three back-substitutions. `symmetric` runs local–global iterations from the
//!   Frobenius solution (fit each tetrahedron's rotation by the polar decomposition of B_k,
//!   solve with targets R_fit S_k(t), keep the best iterate until the energy stops falling),
//!   then turns each component rigidly (3D Kabsch, about its real vertices' centroid) onto the
//!   Frobenius solution of the same t.
//! * [`Constraint`](super::Constraint): `centroid` — the mean of each component's **real** (mesh) vertices follows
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

use super::{InterpolateDim, InterpolateOptions, Interpolator, Local, assemble};
use crate::error::{Error, Result};
use crate::math::dim::Space;
use crate::math::geometry::{centroid, rms_radius};
use crate::math::map3::{
    self, frobenius_squared, kabsch, nearest_rotation_vector, oriented_axis, outer, polar,
    rotation_exp, rotation_log, stretch, sym_apply_eigen, sym_eigen,
};
use crate::mesh::align::align;
use crate::mesh::pair::{Pair3, PairError, Side, Triangle};
use crate::mesh::tetrise::{Ghost, Tet, Tetrisation, edge_matrix, signed_volume};
use crate::mesh::topology::vertex_components;
use crate::record::trajectory::{Frame, Inversions};

use super::Interp;

/// A source tetrahedron with |det E_P| below this fraction of s³ (s = the source's RMS
/// radius) is degenerate — the volume counterpart of [`crate::mesh::pair::DEGENERATE_AREA_RATIO`]
/// (a face tetrahedron's volume grows as area^{3/2}: 1e-12^{3/2} = 1e-18).
pub const DEGENERATE_VOLUME_RATIO: f64 = 1e-18;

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

/// What space keeps beside the shared interpolation data: the tetrisation, the source
/// tetrahedra's signed volumes and each component's extended vertices.
#[derive(Debug)]
pub struct Tetrised {
    tetrisation: Tetrisation,
    /// vol_k(P̂), signed.
    source_volumes: Vec<f64>,
    /// Each component's extended vertices.
    members: Vec<Vec<usize>>,
}

impl InterpolateDim for Space {
    type Gradients = [DVec3; 4];
    /// S's eigenvalues (clamped positive for powers) and eigenvectors.
    type Eigen = (DVec3, DMat3);
    type Shape = Tetrised;

    const IDENTITY: DMat3 = DMat3::IDENTITY;

    /// Tetrises the pair; degenerate sources and inverted targets are named by their faces.
    fn interpolator(pair: &Pair3, options: &InterpolateOptions) -> Result<Interpolator<Space>> {
        let pair = if options.align {
            align(pair)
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
        let locals: Vec<Local<Space>> = raw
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
                    rotation: omega,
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
        debug_assert_eq!(total, source.len());
        let elements = tets.to_vec();
        assemble(
            options,
            source,
            target,
            n,
            elements,
            locals,
            component,
            Tetrised {
                tetrisation,
                source_volumes,
                members,
            },
        )
    }

    fn rotation_at(omega: DVec3, t: f64) -> DMat3 {
        rotation_exp(omega * t)
    }

    /// S^t = V diag(λ^t) Vᵀ.
    fn stretch_power(&(lambda, v): &(DVec3, DMat3), t: f64) -> DMat3 {
        sym_apply_eigen(lambda, v, |l| l.powf(t))
    }

    fn stretch(m: DMat3) -> DMat3 {
        stretch(m)
    }

    fn rotation_of(m: DMat3) -> DMat3 {
        map3::rotation(m)
    }

    fn squared_norm(m: DMat3) -> f64 {
        frobenius_squared(m)
    }

    fn row(m: &DMat3, i: usize) -> DVec3 {
        m.row(i)
    }

    fn deformation(g: &[DVec3; 4], tet: &Tet, v: &[DVec3]) -> DMat3 {
        (0..4).fold(DMat3::ZERO, |m, c| m + outer(v[tet[c]], g[c]))
    }

    /// Least squares over each component's real vertices (Kabsch): about its real centroid,
    /// which lands on the reference's, or, for the pinned component, about the pinned vertex,
    /// which stays on its path.
    fn turn_onto(interpolator: &Interpolator<Space>, v: &mut [DVec3], reference: &[DVec3]) {
        let this = interpolator;
        let n = this.real;
        let pin = this.options.pin();
        for (c, members) in this.shape.members.iter().enumerate() {
            let real: Vec<usize> = members.iter().copied().filter(|&i| i < n).collect();
            let xs: Vec<DVec3> = real.iter().map(|&i| v[i]).collect();
            let rs: Vec<DVec3> = real.iter().map(|&i| reference[i]).collect();
            let (from, to) = match pin.filter(|&i| this.component[i] == c) {
                Some(i) => (v[i], v[i]),
                None => (centroid(&xs), centroid(&rs)),
            };
            let r = kabsch(&xs, &rs, from, to);
            for &i in members {
                v[i] = r * (v[i] - from) + to;
            }
        }
    }

    /// The tetrahedra's signed volume ratios, with the frame's solved ghosts.
    fn inversions(interpolator: &Interpolator<Space>, extended: &[DVec3]) -> Inversions {
        interpolator.volume_inversions(extended)
    }

    fn crossing_frames(_pair: &Pair3, _frames: &[Frame<DVec3>]) -> Option<usize> {
        None
    }

    fn params(options: &InterpolateOptions) -> serde_json::Value {
        serde_json::to_value(options).unwrap_or_default()
    }
}

impl Interpolator<Space> {
    /// The tetrisation used.
    pub fn tetrisation(&self) -> &Tetrisation {
        &self.shape.tetrisation
    }

    /// min over tetrahedra of vol_k(frame) / vol_k(P̂), for an extended frame.
    pub fn min_volume_ratio(&self, extended: &[DVec3]) -> f64 {
        self.volume_inversions(extended).min_ratio
    }

    /// The tetrahedra's signed volume ratios vol_k(frame) / vol_k(P̂) of an extended frame:
    /// the smallest and how many are ≤ 0.
    pub fn volume_inversions(&self, extended: &[DVec3]) -> Inversions {
        Inversions::of(
            self.shape
                .tetrisation
                .tets()
                .iter()
                .zip(&self.shape.source_volumes)
                .map(|(&tet, v0)| signed_volume(extended, tet) / v0),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::tetrise::TetMode;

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
        let options = InterpolateOptions {
            tets: TetMode::Edge,
            ..InterpolateOptions::default()
        };
        let value = serde_json::to_value(&options).expect("serialises");
        assert_eq!(value["tets"], "edge");
        assert_eq!(value["interp"], "polar");
        let back: InterpolateOptions = serde_json::from_value(value).expect("reads back");
        assert_eq!(back, options);
        assert!(
            InterpolateOptions {
                frames: 1,
                ..options
            }
            .validate(3)
            .is_err()
        );
    }
}
