//! Tetrisation (Kaji 2016): a surface triangle has no unique 3×3 affine map, so each is made
//! into tetrahedra with extra "ghost" vertices, whose maps are unique.
//!
//! * [`TetMode::Face`]: one ghost per face f = (p₀, p₁, p₂),
//!   c_f = centroid(f) + n / √‖n‖ with n = (p₁ − p₀) × (p₂ − p₀) — an offset of √(2·area)
//!   along the face normal — and one tetrahedron (p₀, p₁, p₂, c_f) per face.
//! * [`TetMode::Edge`]: one ghost per interior edge e = {a, b} shared by exactly two faces f and
//!   g, h_e = midpoint(e) + ‖b − a‖ · normalize(n̂_f + n̂_g) (unit face normals), and two
//!   tetrahedra per edge, (f's vertices in f's order, h_e) and (g's, h_e), so the ghost couples
//!   the neighbouring faces. A face none of whose edges is interior (on a boundary strip, or at
//!   a non-manifold edge shared by three or more faces, which gets no edge ghost) keeps its
//!   face tetrahedron, so every face is in at least one tetrahedron.
//!
//! The ghosts are placed on each pose from that pose alone, so on a coherently oriented mesh
//! the tetrahedra are positively oriented in the source and in the target by construction (det [p₁−p₀, p₂−p₀, c−p₀] =
//! ‖n‖^{3/2} > 0 for a face ghost; n_f · (h_e − p₀) = ‖e‖ ‖n_f‖ √((1 + n̂_f·n̂_g)/2) > 0 for
//! an edge ghost unless the two faces fold flat onto each other, where n̂_f alone is used).
//! The sign of an edge tetrahedron is that of 1 + n̂_f·n̂_g ≥ 0 whatever the faces' winding, so
//! it is non-negative even on a mesh whose faces disagree in orientation.
//! Ghost vertices are numbered after the mesh's own n vertices, face ghosts and edge ghosts in
//! the order of their faces and edges; the methods treat them as unknowns like real vertices.

use std::collections::BTreeMap;
use std::fmt;
use std::str::FromStr;

use glam::DVec3;

use crate::mesh::pair::Triangle;

pub use crate::math::dim::Tet;

/// Which ghost vertices tetrisation adds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum TetMode {
    /// One ghost per face, one tetrahedron per face (faces are independent).
    #[default]
    Face,
    /// One ghost per interior edge, two tetrahedra per edge (neighbouring faces coupled).
    Edge,
}

impl TetMode {
    /// The mode's name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            TetMode::Face => "face",
            TetMode::Edge => "edge",
        }
    }
}

impl fmt::Display for TetMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for TetMode {
    type Err = String;
    fn from_str(s: &str) -> Result<TetMode, String> {
        match s {
            "face" => Ok(TetMode::Face),
            "edge" => Ok(TetMode::Edge),
            _ => Err(format!("'{s}' is not a tetrisation (face or edge)")),
        }
    }
}

/// Where one ghost vertex goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ghost {
    /// Above face `k`'s centroid.
    Face(usize),
    /// Above the midpoint of edge {a, b}, shared by faces f and g.
    Edge {
        /// The edge's smaller vertex.
        a: usize,
        /// The edge's larger vertex.
        b: usize,
        /// The two faces sharing it.
        faces: [usize; 2],
    },
}

/// The tetrahedra of a triangle mesh and the ghost vertices they need (topology only: the
/// same for source, target and every frame).
#[derive(Clone, Debug, PartialEq)]
pub struct Tetrisation {
    mode: TetMode,
    vertex_count: usize,
    ghosts: Vec<Ghost>,
    tets: Vec<Tet>,
}

impl Tetrisation {
    /// Tetrises the faces `triangles` of a mesh with `vertex_count` vertices.
    pub fn new(triangles: &[Triangle], vertex_count: usize, mode: TetMode) -> Tetrisation {
        let mut ghosts = Vec::new();
        let mut tets = Vec::new();
        let ghost_tet = |t: Triangle, ghost: usize| [t[0], t[1], t[2], vertex_count + ghost];
        let mut covered = vec![false; triangles.len()];
        if mode == TetMode::Edge {
            let mut edges: BTreeMap<(usize, usize), Vec<usize>> = BTreeMap::new();
            for (k, t) in triangles.iter().enumerate() {
                for e in 0..3 {
                    let (a, b) = (t[e], t[(e + 1) % 3]);
                    edges.entry((a.min(b), a.max(b))).or_default().push(k);
                }
            }
            for ((a, b), faces) in edges {
                if let [f, g] = faces[..] {
                    let ghost = ghosts.len();
                    ghosts.push(Ghost::Edge {
                        a,
                        b,
                        faces: [f, g],
                    });
                    tets.push(ghost_tet(triangles[f], ghost));
                    tets.push(ghost_tet(triangles[g], ghost));
                    covered[f] = true;
                    covered[g] = true;
                }
            }
        }
        for (k, &t) in triangles.iter().enumerate() {
            if !covered[k] {
                let ghost = ghosts.len();
                ghosts.push(Ghost::Face(k));
                tets.push(ghost_tet(t, ghost));
            }
        }
        Tetrisation {
            mode,
            vertex_count,
            ghosts,
            tets,
        }
    }

    /// The mode this tetrisation was made with.
    pub fn mode(&self) -> TetMode {
        self.mode
    }

    /// The number n of the mesh's own vertices.
    pub fn vertex_count(&self) -> usize {
        self.vertex_count
    }

    /// The ghost vertices, numbered from n.
    pub fn ghosts(&self) -> &[Ghost] {
        &self.ghosts
    }

    /// The number of vertices with the ghosts: n + ghosts.
    pub fn total_count(&self) -> usize {
        self.vertex_count + self.ghosts.len()
    }

    /// The tetrahedra, positively oriented on any pose extended by [`Tetrisation::extend`].
    pub fn tets(&self) -> &[Tet] {
        &self.tets
    }

    /// The unique edges of the tetrahedra (the mesh's own edges and each ghost's edges to the
    /// corners of its tetrahedra), sorted.
    pub fn edges(&self) -> Vec<[usize; 2]> {
        let faces: Vec<Triangle> = self
            .tets
            .iter()
            .flat_map(|&[a, b, c, d]| [[a, b, c], [a, b, d], [a, c, d], [b, c, d]])
            .collect();
        crate::mesh::topology::unique_edges(&faces)
    }

    /// The ghost positions for one pose of the mesh (`points` has the n mesh vertices).
    pub fn ghost_positions(&self, points: &[DVec3], triangles: &[Triangle]) -> Vec<DVec3> {
        let normal = |k: usize| {
            let [p0, p1, p2] = triangles[k].map(|i| points[i]);
            (p1 - p0).cross(p2 - p0)
        };
        self.ghosts
            .iter()
            .map(|ghost| match *ghost {
                Ghost::Face(k) => {
                    let [p0, p1, p2] = triangles[k].map(|i| points[i]);
                    let n = normal(k);
                    (p0 + p1 + p2) / 3.0 + n / n.length().sqrt()
                }
                Ghost::Edge {
                    a,
                    b,
                    faces: [f, g],
                } => {
                    let (nf, ng) = (normal(f).normalize(), normal(g).normalize());
                    let up = (nf + ng).try_normalize().unwrap_or(nf);
                    (points[a] + points[b]) * 0.5 + up * (points[b] - points[a]).length()
                }
            })
            .collect()
    }

    /// The pose with its ghosts appended: the extended vertex list the tetrahedra index.
    pub fn extend(&self, points: &[DVec3], triangles: &[Triangle]) -> Vec<DVec3> {
        let mut all = points[..self.vertex_count].to_vec();
        all.extend(self.ghost_positions(points, triangles));
        all
    }
}

/// The edge matrix E = [v₁ − v₀, v₂ − v₀, v₃ − v₀] of tetrahedron `t` (columns are edges).
pub fn edge_matrix(points: &[DVec3], t: Tet) -> glam::DMat3 {
    let v0 = points[t[0]];
    glam::DMat3::from_cols(points[t[1]] - v0, points[t[2]] - v0, points[t[3]] - v0)
}

/// The signed volume det(E) / 6 of tetrahedron `t`.
pub fn signed_volume(points: &[DVec3], t: Tet) -> f64 {
    edge_matrix(points, t).determinant() / 6.0
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The surface of a unit tetrahedron, faces oriented outward.
    fn tetrahedron() -> (Vec<DVec3>, Vec<Triangle>) {
        let p = vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z];
        (p, vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    }

    #[test]
    fn face_ghosts_sit_root_two_areas_above_the_centroid() {
        let (p, t) = tetrahedron();
        let tets = Tetrisation::new(&t, 4, TetMode::Face);
        assert_eq!(tets.tets().len(), 4);
        assert_eq!(tets.total_count(), 8);
        let all = tets.extend(&p, &t);
        for (k, &tet) in tets.tets().iter().enumerate() {
            let [a, b, c] = t[k].map(|i| p[i]);
            let area = 0.5 * (b - a).cross(c - a).length();
            let offset = all[tet[3]] - (a + b + c) / 3.0;
            assert!((offset.length() - (2.0 * area).sqrt()).abs() < 1e-12);
            // Perpendicular to the face, on the side of its normal: positive volume.
            assert!(offset.dot(b - a).abs() < 1e-12 && offset.dot(c - a).abs() < 1e-12);
            assert!(signed_volume(&all, tet) > 0.0);
        }
    }

    #[test]
    fn edge_ghosts_couple_the_two_faces_of_every_interior_edge() {
        let (p, t) = tetrahedron();
        let tets = Tetrisation::new(&t, 4, TetMode::Edge);
        // A closed tetrahedron has 6 edges, all interior: 6 ghosts, 12 tetrahedra.
        assert_eq!(tets.ghosts().len(), 6);
        assert_eq!(tets.tets().len(), 12);
        let all = tets.extend(&p, &t);
        assert!(
            tets.tets()
                .iter()
                .all(|&tet| signed_volume(&all, tet) > 0.0)
        );
        for (g, ghost) in tets.ghosts().iter().enumerate() {
            let Ghost::Edge { a, b, .. } = *ghost else {
                panic!("an edge ghost expected");
            };
            let h = all[4 + g];
            let mid = (p[a] + p[b]) * 0.5;
            assert!(((h - mid).length() - (p[b] - p[a]).length()).abs() < 1e-12);
            assert!((h - mid).dot(p[b] - p[a]).abs() < 1e-12);
        }
    }

    #[test]
    fn faces_without_interior_edges_keep_their_face_tetrahedron() {
        // Two triangles sharing one edge, plus a lone triangle.
        let p = vec![
            DVec3::ZERO,
            DVec3::X,
            DVec3::Y,
            DVec3::new(1.0, 1.0, 0.3),
            DVec3::new(5.0, 0.0, 0.0),
            DVec3::new(6.0, 0.0, 0.0),
            DVec3::new(5.0, 1.0, 0.0),
        ];
        let t = vec![[0, 1, 2], [1, 3, 2], [4, 5, 6]];
        let tets = Tetrisation::new(&t, 7, TetMode::Edge);
        assert_eq!(
            tets.ghosts(),
            &[
                Ghost::Edge {
                    a: 1,
                    b: 2,
                    faces: [0, 1]
                },
                Ghost::Face(2)
            ]
        );
        let all = tets.extend(&p, &t);
        assert!(
            tets.tets()
                .iter()
                .all(|&tet| signed_volume(&all, tet) > 0.0)
        );
    }

    #[test]
    fn modes_parse_and_print() {
        for mode in [TetMode::Face, TetMode::Edge] {
            assert_eq!(mode.name().parse::<TetMode>(), Ok(mode));
        }
        assert!("vertex".parse::<TetMode>().is_err());
    }
}
