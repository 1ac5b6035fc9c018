//! Pairs from two Wavefront OBJ meshes with the same faces: in the plane ([`obj_pair`], z is
//! ignored) or in space ([`obj_pair3`], x, y, z: two poses of a 3D mesh).
//!
//! The source and target are two OBJ files with the same faces in the same order; vertex `i`
//! of one corresponds to vertex `i` of the other. [`tobj`] parses and triangulates them
//! (quads and polygons become triangle fans; points and lines are ignored; materials are not
//! loaded), [`obj_pair`] / [`obj_pair3`] compare the two face lists and then build the
//! [`Pair`] / [`Pair3`] with [`Pair::new`], which checks indices, degenerate faces, unused
//! vertices and non-finite coordinates. In the plane an edge shared by more than two faces
//! (a folded, overlapping triangulation) is refused; in space it is allowed — open and
//! non-manifold meshes are valid surfaces, and tetrisation gives a face shared along such an
//! edge its own face tetrahedron instead of an edge ghost ([`crate::tetrise`]).
//!
//! Numbering: tobj numbers vertices in order of first use by the faces (and a `v` line no
//! face uses is dropped), so vertex and face numbers in messages are 0-based in that order,
//! which equals the file's `v` order minus one whenever the faces first use the vertices in
//! file order. Correspondence is therefore defined by the faces, not by the order of `v`
//! lines. Coordinates are read as `f32` (tobj's default precision) and widened to `f64`.
//!
//! A file whose faces fall into several objects or groups (`o`, `g`) is refused with
//! [`ObjError::SeveralObjects`] rather than concatenated: tobj numbers each object's vertices
//! separately, so concatenating would silently split vertices the objects share.

use std::io::BufReader;

use glam::{DVec2, DVec3};

use crate::pair::{Pair, Pair3, PairError, Side, Triangle};
use crate::point::Point;

/// What can be wrong with an OBJ pair.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ObjError {
    /// tobj could not parse the text (its message).
    #[error("not a valid OBJ file: {0}")]
    Malformed(String),
    /// The mesh has no faces.
    #[error("the mesh has no faces")]
    NoFaces,
    /// The faces fall into several objects or groups.
    #[error(
        "the mesh has faces in {count} objects or groups; merge them into one (remove the o/g lines)"
    )]
    SeveralObjects {
        /// Objects or groups holding faces.
        count: usize,
    },
    /// A defect of one file, naming which.
    #[error("{side} mesh: {defect}")]
    In {
        /// Source or target.
        side: Side,
        /// What is wrong with that mesh.
        defect: Box<ObjError>,
    },
    /// The meshes have different numbers of (triangulated) faces.
    #[error("the source has {source_faces} faces but the target has {target_faces}")]
    FaceCountMismatch {
        /// Faces in the source.
        source_faces: usize,
        /// Faces in the target.
        target_faces: usize,
    },
    /// A face differs between the meshes.
    #[error("face {face} is {source_face:?} in the source but {target_face:?} in the target")]
    DifferentFaces {
        /// The face's position in the triangulated list.
        face: usize,
        /// Its vertices in the source.
        source_face: Triangle,
        /// Its vertices in the target.
        target_face: Triangle,
    },
    /// The meshes have different numbers of vertices.
    #[error("the source has {source_count} vertices but the target has {target_count}")]
    VertexCountMismatch {
        /// Vertices in the source.
        source_count: usize,
        /// Vertices in the target.
        target_count: usize,
    },
    /// An edge belongs to more than two faces.
    #[error("edge {}–{} belongs to {faces} faces", edge[0], edge[1])]
    NonManifoldEdge {
        /// The edge's two vertices, smaller first.
        edge: [usize; 2],
        /// How many faces contain it.
        faces: usize,
    },
    /// The pair built from the meshes is invalid.
    #[error(transparent)]
    Pair(#[from] PairError),
}

/// Reads an OBJ mesh: the positions' x, y and the triangulated faces (0-based).
pub fn read_obj(text: &str) -> Result<(Vec<DVec2>, Vec<Triangle>), ObjError> {
    read_mesh(text, |p| DVec2::new(p[0], p[1]))
}

/// Reads an OBJ mesh in space: the positions' x, y, z and the triangulated faces (0-based).
pub fn read_obj3(text: &str) -> Result<(Vec<DVec3>, Vec<Triangle>), ObjError> {
    read_mesh(text, DVec3::from_array)
}

/// Reads an OBJ mesh, each position (x, y, z, widened to f64) made a point by `point`.
fn read_mesh<P>(
    text: &str,
    point: impl Fn([f64; 3]) -> P,
) -> Result<(Vec<P>, Vec<Triangle>), ObjError> {
    // The update keeps this compiling if tobj's optional `merging`/`reordering` fields appear.
    #[allow(clippy::needless_update)]
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ignore_points: true,
        ignore_lines: true,
        ..Default::default()
    };
    let mut reader = BufReader::new(text.as_bytes());
    let (models, _) = tobj::load_obj_buf(&mut reader, &options, |_| {
        Err(tobj::LoadError::OpenFileFailed)
    })
    .map_err(|e| ObjError::Malformed(e.to_string()))?;
    let mut meshes = models.iter().filter(|m| !m.mesh.indices.is_empty());
    let mesh = match (meshes.next(), meshes.next()) {
        (None, _) => return Err(ObjError::NoFaces),
        (Some(m), None) => &m.mesh,
        (Some(_), Some(_)) => {
            let count = models.iter().filter(|m| !m.mesh.indices.is_empty()).count();
            return Err(ObjError::SeveralObjects { count });
        }
    };
    let points = mesh
        .positions
        .chunks_exact(3)
        .map(|p| point([p[0], p[1], p[2]].map(f64::from)))
        .collect();
    let faces = mesh
        .indices
        .chunks_exact(3)
        .map(|t| [t[0] as usize, t[1] as usize, t[2] as usize])
        .collect();
    Ok((points, faces))
}

/// Builds a pair from source and target OBJ texts with identical faces.
pub fn obj_pair(
    source_text: &str,
    target_text: &str,
    name: Option<String>,
) -> Result<Pair, ObjError> {
    let (source, target, faces) = compare(source_text, target_text, read_obj)?;
    check_manifold(&faces)?;
    Ok(Pair::new(name, source, target, faces)?)
}

/// Builds a 3D pair (two poses of a mesh) from source and target OBJ texts with identical
/// faces; edges shared by more than two faces are allowed (see the module docs).
pub fn obj_pair3(
    source_text: &str,
    target_text: &str,
    name: Option<String>,
) -> Result<Pair3, ObjError> {
    let (source, target, faces) = compare(source_text, target_text, read_obj3)?;
    Ok(Pair3::new(name, source, target, faces)?)
}

/// The two meshes' points and their common faces, or the first difference between them.
#[allow(clippy::type_complexity)]
fn compare<P: Point>(
    source_text: &str,
    target_text: &str,
    read_obj: fn(&str) -> Result<(Vec<P>, Vec<Triangle>), ObjError>,
) -> Result<(Vec<P>, Vec<P>, Vec<Triangle>), ObjError> {
    let read = |side: Side, text: &str| {
        read_obj(text).map_err(|defect| ObjError::In {
            side,
            defect: Box::new(defect),
        })
    };
    let (source, source_faces) = read(Side::Source, source_text)?;
    let (target, target_faces) = read(Side::Target, target_text)?;
    if source_faces.len() != target_faces.len() {
        return Err(ObjError::FaceCountMismatch {
            source_faces: source_faces.len(),
            target_faces: target_faces.len(),
        });
    }
    if let Some(face) = (0..source_faces.len()).find(|&k| source_faces[k] != target_faces[k]) {
        return Err(ObjError::DifferentFaces {
            face,
            source_face: source_faces[face],
            target_face: target_faces[face],
        });
    }
    if source.len() != target.len() {
        return Err(ObjError::VertexCountMismatch {
            source_count: source.len(),
            target_count: target.len(),
        });
    }
    Ok((source, target, source_faces))
}

/// Refuses an edge shared by more than two faces (the smallest such edge).
fn check_manifold(faces: &[Triangle]) -> Result<(), ObjError> {
    let mut edges: Vec<[usize; 2]> = faces
        .iter()
        .flat_map(|t| [[t[0], t[1]], [t[1], t[2]], [t[2], t[0]]])
        .filter(|e| e[0] != e[1]) // a repeated vertex is Pair::new's to report
        .map(|e| [e[0].min(e[1]), e[0].max(e[1])])
        .collect();
    edges.sort_unstable();
    match edges.chunk_by(|a, b| a == b).find(|run| run.len() > 2) {
        Some(run) => Err(ObjError::NonManifoldEdge {
            edge: run[0],
            faces: run.len(),
        }),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    const SQUARE: &str = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 3 4\n";
    const WIDE: &str = "v 0 0 5\nv 2 0 5\nv 2 1 5\nv 0 1 5\nf 1 2 3\nf 1 3 4\n";

    #[test]
    fn two_triangle_square() {
        let pair = obj_pair(SQUARE, WIDE, Some("sq".into())).expect("valid");
        assert_eq!(pair.name(), Some("sq"));
        assert_eq!(pair.triangles(), &[[0, 1, 2], [0, 2, 3]]);
        assert_eq!(pair.source()[2], DVec2::new(1.0, 1.0));
        assert_eq!(pair.target()[1], DVec2::new(2.0, 0.0));
    }

    #[test]
    fn two_poses_in_space_keep_z() {
        let pair = obj_pair3(SQUARE, WIDE, Some("sq".into())).expect("valid");
        assert_eq!(pair.triangles(), &[[0, 1, 2], [0, 2, 3]]);
        assert_eq!(pair.source()[2], DVec3::new(1.0, 1.0, 0.0));
        assert_eq!(pair.target()[1], DVec3::new(2.0, 0.0, 5.0));
        // The 2D reader of the same files drops z.
        assert_eq!(
            obj_pair(SQUARE, WIDE, None).expect("valid").target()[1],
            DVec2::new(2.0, 0.0)
        );
    }

    #[test]
    fn a_tetrahedron_surface_reads_as_a_closed_mesh() {
        let tet = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
        let moved = "v 0 0 1\nv 1 0 1\nv 0 1 1\nv 0 0 3\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
        let pair = obj_pair3(tet, moved, None).expect("valid");
        assert_eq!(pair.vertex_count(), 4);
        assert_eq!(pair.target()[3], DVec3::new(0.0, 0.0, 3.0));
        assert_eq!(pair.triangles().len(), 4);
    }

    #[test]
    fn space_pairs_name_the_same_defects() {
        let other = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 4 3\n";
        assert_eq!(
            obj_pair3(SQUARE, other, None),
            Err(ObjError::DifferentFaces {
                face: 1,
                source_face: [0, 2, 3],
                target_face: [0, 3, 2]
            })
        );
        assert_eq!(
            obj_pair3(SQUARE, "v 0 0 0\nv 1 0 0\n", None),
            Err(ObjError::In {
                side: Side::Target,
                defect: Box::new(ObjError::NoFaces)
            })
        );
        // Collinear in space: degenerate. A face standing upright (zero area in the plane
        // only) is fine in space.
        let line = "v 0 0 0\nv 1 1 1\nv 2 2 2\nf 1 2 3\n";
        let upright = "v 0 0 0\nv 1 0 0\nv 0 0 1\nf 1 2 3\n";
        assert_eq!(
            obj_pair3(line, upright, None),
            Err(ObjError::Pair(PairError::Degenerate {
                side: Side::Source,
                triangle: 0
            }))
        );
        assert!(obj_pair3(upright, upright, None).is_ok());
        assert!(obj_pair(upright, upright, None).is_err());
        let nan = "v 0 0 nan\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
        assert!(obj_pair3(nan, upright, None).is_err());
        // Three faces on one edge: refused in the plane, a valid surface in space.
        let fan = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nv 0 -1 0\nf 1 2 3\nf 2 1 4\nf 1 2 5\n";
        assert!(matches!(
            obj_pair(fan, fan, None),
            Err(ObjError::NonManifoldEdge { .. })
        ));
        assert!(obj_pair3(fan, fan, None).is_ok());
    }

    #[test]
    fn quads_are_triangulated() {
        let (points, faces) =
            read_obj("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n").expect("valid");
        assert_eq!(points.len(), 4);
        assert_eq!(faces, vec![[0, 1, 2], [0, 2, 3]]);
    }

    #[test]
    fn names_each_defect() {
        let other = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 4 3\n";
        assert_eq!(
            obj_pair(SQUARE, other, None),
            Err(ObjError::DifferentFaces {
                face: 1,
                source_face: [0, 2, 3],
                target_face: [0, 3, 2]
            })
        );
        assert_eq!(
            obj_pair(SQUARE, "v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 3\n", None),
            Err(ObjError::FaceCountMismatch {
                source_faces: 2,
                target_faces: 1
            })
        );
        assert_eq!(
            obj_pair("v 0 0 0\nv 1 0 0\n", SQUARE, None),
            Err(ObjError::In {
                side: Side::Source,
                defect: Box::new(ObjError::NoFaces)
            })
        );
        let fan = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nv 0 -1 0\nf 1 2 3\nf 2 1 4\nf 1 2 5\n";
        let err = obj_pair(fan, fan, None);
        assert_eq!(
            err,
            Err(ObjError::NonManifoldEdge {
                edge: [0, 1],
                faces: 3
            })
        );
        assert_eq!(
            err.map(|_| ()).unwrap_err().to_string(),
            "edge 0–1 belongs to 3 faces"
        );
        let out = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99\n";
        assert!(matches!(
            obj_pair(out, out, None),
            Err(ObjError::In { side: Side::Source, ref defect }) if matches!(**defect, ObjError::Malformed(_))
        ));
        let flat = "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n";
        let ok = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
        assert_eq!(
            obj_pair(flat, ok, None),
            Err(ObjError::Pair(PairError::Degenerate {
                side: Side::Source,
                triangle: 0
            }))
        );
        assert!(matches!(
            obj_pair(ok, "v 0 zero 0\nf 1 2 3\n", None),
            Err(ObjError::In { side: Side::Target, ref defect }) if matches!(**defect, ObjError::Malformed(_))
        ));
        let two = "v 0 0 0\nv 1 0 0\nv 0 1 0\no a\nf 1 2 3\no b\nf 1 3 2\n";
        assert_eq!(read_obj(two), Err(ObjError::SeveralObjects { count: 2 }));
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(512))]

        #[test]
        fn random_text_never_panics(text in "[vfog0-9 ./#\\-\n]{0,200}") {
            let _ = read_obj(&text);
            let _ = obj_pair(&text, SQUARE, None);
            let _ = obj_pair3(&text, SQUARE, None);
        }

        #[test]
        fn mutated_obj_never_panics(
            edits in proptest::collection::vec((0usize..64, any::<char>()), 1..6)
        ) {
            let text = crate::pair::testing::mutate(SQUARE, &edits);
            let _ = obj_pair(&text, SQUARE, None);
            let _ = obj_pair(SQUARE, &text, None);
            let _ = obj_pair3(&text, SQUARE, None);
        }
    }
}
