//! An independent check of a [`CompatibleMesh`] against the regions it claims to mesh: the
//! invariants every stage must keep (used by the tests, and handy for later stages).

use std::collections::BTreeMap;

use thiserror::Error;

use crate::input::meshing::geom::{clearly_positive, orient, ring_area2};
use crate::input::meshing::{CompatibleMesh, CompatibleShapes, Region};
use crate::mesh::pair::Side;

/// A broken invariant of a compatible mesh.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum MeshDefect {
    /// An N-shape mesh has a different number of position sets than regions (or none).
    #[error("{positions} position sets for {regions} regions")]
    ShapeCount {
        /// Position sets in the mesh.
        positions: usize,
        /// Regions given.
        regions: usize,
    },
    /// A defect of an N-shape mesh in shape `shape` (checked as the target against shape 0).
    #[error("shape {shape} against shape 0: {defect}")]
    InShape {
        /// The shape.
        shape: usize,
        /// The defect, shape 0 as source and shape `shape` as target.
        defect: Box<MeshDefect>,
    },
    /// Source and target vertex lists differ in length, or `boundary` is wrong.
    #[error(
        "vertex lists: {source_len} source, {target_len} target, boundary {boundary}, rings have {ring_points}"
    )]
    VertexCount {
        /// Source positions.
        source_len: usize,
        /// Target positions.
        target_len: usize,
        /// The mesh's boundary count.
        boundary: usize,
        /// Ring points of the regions.
        ring_points: usize,
    },
    /// A boundary vertex is not at its ring point.
    #[error("boundary vertex {vertex} is not at its {shape} ring point")]
    BoundaryMoved {
        /// The vertex.
        vertex: usize,
        /// The shape.
        shape: Side,
    },
    /// A triangle names a vertex out of range or twice.
    #[error("triangle {triangle} has a bad vertex index")]
    BadIndex {
        /// The triangle.
        triangle: usize,
    },
    /// A triangle is not strictly counter-clockwise by a clear margin (twice its area must
    /// exceed 1e-10 times its longest edge squared, so no `f64` evaluation can call it flat).
    #[error(
        "triangle {triangle} is not clearly positive in the {shape} (twice its area: {area2:e})"
    )]
    Inverted {
        /// The triangle.
        triangle: usize,
        /// The shape.
        shape: Side,
        /// Twice its signed area there.
        area2: f64,
    },
    /// An edge is used by the wrong number of triangles (ring segments once, others twice,
    /// in opposite directions).
    #[error("edge {a}-{b} is used {forward} times forward and {backward} times backward")]
    EdgeUse {
        /// One end.
        a: usize,
        /// The other end.
        b: usize,
        /// Triangles with the edge `a → b`.
        forward: usize,
        /// Triangles with `b → a`.
        backward: usize,
    },
    /// The triangles' areas do not add up to the shape's area.
    #[error("{shape} area: triangles sum to {got}, the region has {want}")]
    Area {
        /// The shape.
        shape: Side,
        /// Twice the triangles' total area.
        got: f64,
        /// Twice the region's area.
        want: f64,
    },
}

/// Checks that `mesh` is a valid compatible mesh of `source` and `target`: boundary vertices
/// at the ring points in order, every triangle clearly positive in both shapes, each ring
/// segment in exactly one triangle (running with the ring), every other edge in exactly two
/// (opposite directions), and the areas adding up to each region's area (relative 1e-9).
pub fn check_mesh(
    mesh: &CompatibleMesh,
    source: &Region,
    target: &Region,
) -> Result<(), MeshDefect> {
    let rings: Vec<(&[glam::DVec2], &[glam::DVec2])> =
        std::iter::once((&source.outer, &target.outer))
            .chain(source.holes.iter().zip(&target.holes))
            .map(|(a, b)| (a.as_slice(), b.as_slice()))
            .collect();
    let ring_points: usize = rings.iter().map(|r| r.0.len()).sum();
    let nv = mesh.source.len();
    if mesh.target.len() != nv || mesh.boundary != ring_points || nv < ring_points {
        return Err(MeshDefect::VertexCount {
            source_len: nv,
            target_len: mesh.target.len(),
            boundary: mesh.boundary,
            ring_points,
        });
    }
    let mut seg: BTreeMap<(usize, usize), ()> = BTreeMap::new();
    let mut v = 0;
    for (rs, rt) in &rings {
        let n = rs.len();
        for k in 0..n {
            if mesh.source[v + k] != rs[k] {
                return Err(MeshDefect::BoundaryMoved {
                    vertex: v + k,
                    shape: Side::Source,
                });
            }
            if mesh.target[v + k] != rt[k] {
                return Err(MeshDefect::BoundaryMoved {
                    vertex: v + k,
                    shape: Side::Target,
                });
            }
            seg.insert((v + k, v + (k + 1) % n), ());
        }
        v += n;
    }
    let mut use_count: BTreeMap<(usize, usize), usize> = BTreeMap::new();
    let (mut sum_s, mut sum_t) = (0.0, 0.0);
    for (i, t) in mesh.triangles.iter().enumerate() {
        if t.iter().any(|&x| x >= nv) || t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
            return Err(MeshDefect::BadIndex { triangle: i });
        }
        for (shape, pos, sum) in [
            (Side::Source, &mesh.source, &mut sum_s),
            (Side::Target, &mesh.target, &mut sum_t),
        ] {
            let a = orient(pos[t[0]], pos[t[1]], pos[t[2]]);
            if !clearly_positive(pos[t[0]], pos[t[1]], pos[t[2]]) {
                return Err(MeshDefect::Inverted {
                    triangle: i,
                    shape,
                    area2: a,
                });
            }
            *sum += a;
        }
        for k in 0..3 {
            *use_count.entry((t[k], t[(k + 1) % 3])).or_default() += 1;
        }
    }
    let count = |a: usize, b: usize| use_count.get(&(a, b)).copied().unwrap_or(0);
    for (&(a, b), _) in use_count.iter() {
        let (f, r) = (count(a, b), count(b, a));
        let ok = if seg.contains_key(&(a, b)) {
            f == 1 && r == 0
        } else {
            f == 1 && r == 1
        };
        if !ok {
            return Err(MeshDefect::EdgeUse {
                a,
                b,
                forward: f,
                backward: r,
            });
        }
    }
    for &(a, b) in seg.keys() {
        if count(a, b) != 1 {
            return Err(MeshDefect::EdgeUse {
                a,
                b,
                forward: count(a, b),
                backward: count(b, a),
            });
        }
    }
    for (shape, region, got) in [(Side::Source, source, sum_s), (Side::Target, target, sum_t)] {
        let want =
            ring_area2(&region.outer) + region.holes.iter().map(|h| ring_area2(h)).sum::<f64>();
        let scale = ring_area2(&region.outer).abs();
        if (got - want).abs() > 1e-9 * scale {
            return Err(MeshDefect::Area { shape, got, want });
        }
    }
    Ok(())
}

/// Checks that `mesh` is a valid compatible mesh of the N `regions`: [`check_mesh`] of shape
/// 0 against every shape `k` (and of shape 0 against itself), a defect wrapped in
/// [`MeshDefect::InShape`] naming `k` (the defect's "target").
pub fn check_shapes(mesh: &CompatibleShapes, regions: &[&Region]) -> Result<(), MeshDefect> {
    if mesh.positions.len() != regions.len() || regions.is_empty() {
        return Err(MeshDefect::ShapeCount {
            positions: mesh.positions.len(),
            regions: regions.len(),
        });
    }
    for k in 0..regions.len() {
        let pair = CompatibleMesh {
            source: mesh.positions[0].clone(),
            target: mesh.positions[k].clone(),
            triangles: mesh.triangles.clone(),
            boundary: mesh.boundary,
        };
        check_mesh(&pair, regions[0], regions[k]).map_err(|e| MeshDefect::InShape {
            shape: k,
            defect: Box::new(e),
        })?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::dvec2;

    fn square() -> (Region, CompatibleMesh) {
        let ring = vec![
            dvec2(0.0, 0.0),
            dvec2(1.0, 0.0),
            dvec2(1.0, 1.0),
            dvec2(0.0, 1.0),
        ];
        let mut src = ring.clone();
        src.push(dvec2(0.5, 0.5));
        let tris = vec![[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]];
        let region = Region {
            outer: ring,
            holes: vec![],
        };
        (
            region,
            CompatibleMesh {
                source: src.clone(),
                target: src,
                triangles: tris,
                boundary: 4,
            },
        )
    }

    #[test]
    fn accepts_a_good_mesh_and_names_each_defect() {
        let (r, m) = square();
        assert_eq!(check_mesh(&m, &r, &r), Ok(()));
        let mut bad = m.clone();
        bad.target[4] = dvec2(1.5, 0.5);
        assert!(matches!(
            check_mesh(&bad, &r, &r),
            Err(MeshDefect::Inverted {
                triangle: 1,
                shape: Side::Target,
                ..
            })
        ));
        let mut missing = m.clone();
        missing.triangles.pop();
        assert!(matches!(
            check_mesh(&missing, &r, &r),
            Err(MeshDefect::EdgeUse { .. })
        ));
        let mut moved = m.clone();
        moved.source[2] = dvec2(1.0, 1.1);
        assert_eq!(
            check_mesh(&moved, &r, &r),
            Err(MeshDefect::BoundaryMoved {
                vertex: 2,
                shape: Side::Source
            })
        );
        let mut dup = m.clone();
        dup.triangles.push([0, 1, 4]);
        assert!(matches!(
            check_mesh(&dup, &r, &r),
            Err(MeshDefect::EdgeUse { a: 0, b: 1, .. })
        ));
        let mut count = m;
        count.boundary = 5;
        assert!(matches!(
            check_mesh(&count, &r, &r),
            Err(MeshDefect::VertexCount { .. })
        ));
    }
}
