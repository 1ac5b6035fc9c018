//! The whole meshing of a pair of shapes: every part through the guaranteed overlay and the
//! quality stage, the parts' meshes joined into one.
//!
//! A shape of several parts (an icon of two blobs, a glyph like `i`) is meshed part by part:
//! part k of the source with part k of the target, each with its own holes. The wanted vertex
//! count is shared out by area (the mean of the part's share of the source's and of the
//! target's area), and every part gets at least [`VERTICES_PER_BOUNDARY_POINT`] times its
//! boundary count: boundary points never move and boundary edges are never split, so a part
//! with fewer interior vertices than boundary points is meshed with fans from a few interior
//! vertices to long runs of boundary points, whose angles shrink as the sampling gets denser
//! (a heart ↔ star sampled with 2,000 points per outline into 600 vertices had a smallest
//! angle of 0.04°). The joined mesh numbers every
//! part's boundary first, part after part and ring after ring, then the Steiner vertices, so
//! the outlines of the end frames are exactly the input rings in their given order.

use crate::input::meshing::improve::{ImproveOptions, improve, improve_shapes};
use crate::input::meshing::{
    CompatibleMesh, CompatibleShapes, MeshError, OverlayOptions, Region, initial_mesh_with,
    initial_meshes,
};

/// Options of [`compatible_mesh`]: the overlay's and the quality stage's.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MeshOptions {
    /// How the guaranteed initial mesh is built.
    pub overlay: OverlayOptions,
    /// How it is improved; `improve.vertices` is the wanted total over all parts.
    pub improve: ImproveOptions,
}

/// Least vertex count of a part's mesh per boundary point (all its rings): the wanted count
/// is raised to this multiple of the boundary where it is smaller, so that the quality stage
/// has interior vertices to grade from the boundary's spacing to the interior's (see the
/// module docs).
pub const VERTICES_PER_BOUNDARY_POINT: usize = 2;

/// Boundary points of a region (all its rings).
fn boundary_len(region: &Region) -> usize {
    region.outer.len() + region.holes.iter().map(Vec::len).sum::<usize>()
}

/// The error of part `part` of `parts`: named when there are several.
fn in_part(parts: usize, part: usize) -> impl Fn(MeshError) -> MeshError {
    move |e| {
        if parts == 1 {
            e
        } else {
            MeshError::InPart {
                part,
                defect: Box::new(e),
            }
        }
    }
}

/// The quality stage's options for a part holding `share` of the shapes' area, with
/// `boundary` ring points: its share of the wanted vertices, at least a few per ring point.
fn part_improve(options: &MeshOptions, share: f64, boundary: usize) -> ImproveOptions {
    let wanted = (options.improve.vertices as f64 * share).round() as usize;
    ImproveOptions {
        vertices: wanted.max(VERTICES_PER_BOUNDARY_POINT.saturating_mul(boundary)),
        ..options.improve.clone()
    }
}

/// One compatible mesh of corresponding parts, valid in both shapes, improved to the wanted
/// density (see the module docs). Errors name the part when there are several.
pub fn compatible_mesh(
    parts: &[(Region, Region)],
    options: &MeshOptions,
) -> Result<CompatibleMesh, MeshError> {
    if parts.is_empty() {
        return Err(MeshError::NoParts);
    }
    let total = |side: usize| -> f64 {
        parts
            .iter()
            .map(|p| (if side == 0 { &p.0 } else { &p.1 }).area().abs())
            .sum()
    };
    let (total_s, total_t) = (total(0), total(1));
    let mut meshes = Vec::with_capacity(parts.len());
    for (k, (source, target)) in parts.iter().enumerate() {
        let blame = in_part(parts.len(), k);
        let (mut mesh, _) = initial_mesh_with(source, target, &options.overlay).map_err(&blame)?;
        let share = 0.5 * (source.area().abs() / total_s + target.area().abs() / total_t);
        let improve_options = part_improve(options, share, boundary_len(source));
        improve(&mut mesh, &improve_options).map_err(|e| blame(MeshError::Improve(e)))?;
        meshes.push(mesh);
    }
    Ok(join(meshes))
}

/// One compatible mesh of N corresponding shapes, valid in all of them, improved to the
/// wanted density: `shapes[k]` holds the parts of shape `k` (every shape the same number of
/// parts, part `p` of each corresponding ring by ring and point by point). Each part goes
/// through [`initial_meshes`] and [`improve_shapes`] (the vertex count shared out by the
/// mean area share over the shapes); the parts are joined as in [`compatible_mesh`]. Two
/// shapes go through [`compatible_mesh`] itself, so their mesh is exactly the pair's.
pub fn compatible_meshes(
    shapes: &[Vec<Region>],
    options: &MeshOptions,
) -> Result<CompatibleShapes, MeshError> {
    let Some(first) = shapes.first() else {
        return Err(MeshError::NoParts);
    };
    for (k, s) in shapes.iter().enumerate() {
        if s.len() != first.len() {
            return Err(MeshError::PartCountMismatch {
                shape: k,
                parts: s.len(),
                expected: first.len(),
            });
        }
    }
    if first.is_empty() {
        return Err(MeshError::NoParts);
    }
    if shapes.len() == 2 {
        let pairs: Vec<(Region, Region)> = shapes[0]
            .iter()
            .cloned()
            .zip(shapes[1].iter().cloned())
            .collect();
        let m = compatible_mesh(&pairs, options)?;
        return Ok(CompatibleShapes {
            positions: vec![m.source, m.target],
            triangles: m.triangles,
            boundary: m.boundary,
        });
    }
    let totals: Vec<f64> = shapes
        .iter()
        .map(|s| s.iter().map(|r| r.area().abs()).sum())
        .collect();
    let parts = first.len();
    let mut meshes = Vec::with_capacity(parts);
    for p in 0..parts {
        let blame = in_part(parts, p);
        let regions: Vec<&Region> = shapes.iter().map(|s| &s[p]).collect();
        let (mut mesh, _) = initial_meshes(&regions, &options.overlay).map_err(&blame)?;
        let share = regions
            .iter()
            .zip(&totals)
            .map(|(r, t)| r.area().abs() / t)
            .sum::<f64>()
            / regions.len() as f64;
        let improve_options = part_improve(options, share, boundary_len(regions[0]));
        improve_shapes(&mut mesh, &improve_options).map_err(|e| blame(MeshError::Improve(e)))?;
        meshes.push(mesh);
    }
    Ok(join_n(meshes))
}

/// Joins N-shape meshes of disjoint parts: all boundaries first (part order), then all
/// Steiner vertices (part order).
fn join_n(meshes: Vec<CompatibleShapes>) -> CompatibleShapes {
    let ns = meshes.first().map_or(0, |m| m.positions.len());
    let boundary: usize = meshes.iter().map(|m| m.boundary).sum();
    let mut offsets = Vec::with_capacity(meshes.len());
    let (mut next_boundary, mut next_steiner) = (0, boundary);
    for m in &meshes {
        offsets.push((next_boundary, next_steiner));
        next_boundary += m.boundary;
        next_steiner += m.positions[0].len() - m.boundary;
    }
    let mut out = CompatibleShapes {
        positions: vec![vec![glam::DVec2::ZERO; next_steiner]; ns],
        triangles: Vec::new(),
        boundary,
    };
    for (m, &(b0, s0)) in meshes.iter().zip(&offsets) {
        let index = |v: usize| {
            if v < m.boundary {
                b0 + v
            } else {
                s0 + v - m.boundary
            }
        };
        for (o, p) in out.positions.iter_mut().zip(&m.positions) {
            for (v, &x) in p.iter().enumerate() {
                o[index(v)] = x;
            }
        }
        out.triangles
            .extend(m.triangles.iter().map(|t| t.map(index)));
    }
    out
}

/// Joins meshes of disjoint parts: all boundaries first (part order), then all Steiner
/// vertices (part order); [`join_n`] with the source and target as its two shapes.
fn join(meshes: Vec<CompatibleMesh>) -> CompatibleMesh {
    let shapes = meshes
        .into_iter()
        .map(|m| CompatibleShapes {
            positions: vec![m.source, m.target],
            triangles: m.triangles,
            boundary: m.boundary,
        })
        .collect();
    let mut joined = join_n(shapes);
    let target = joined.positions.pop().unwrap_or_default();
    let source = joined.positions.pop().unwrap_or_default();
    CompatibleMesh {
        source,
        target,
        triangles: joined.triangles,
        boundary: joined.boundary,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::input::meshing::quality::quality;
    use crate::input::meshing::testkit::{Rng, check_n, circle, random_star, region_pair, simple};
    use crate::input::meshing::{check_mesh, check_shapes};
    use glam::dvec2;

    #[test]
    fn parts_are_joined_boundaries_first_and_each_part_stays_valid() {
        let a = simple(circle(40, dvec2(0.0, 0.0), 1.0, 0.0));
        let b = simple(circle(24, dvec2(5.0, 0.0), 0.5, 0.3));
        let a2 = simple(circle(40, dvec2(0.0, 1.0), 2.0, 0.1));
        let b2 = simple(circle(24, dvec2(7.0, 1.0), 0.4, 0.0));
        let (glyph_s, glyph_t) = region_pair("glyph-O", "glyph-D", 80, 40);
        let parts = vec![
            (a.clone(), a2.clone()),
            (b.clone(), b2.clone()),
            (glyph_s, glyph_t),
        ];
        let options = MeshOptions {
            improve: ImproveOptions {
                vertices: 600,
                ..ImproveOptions::default()
            },
            ..MeshOptions::default()
        };
        let mesh = compatible_mesh(&parts, &options).expect("meshes");
        // Boundaries first, in part order, bit for bit.
        let rings: Vec<glam::DVec2> = parts
            .iter()
            .flat_map(|(s, _)| s.outer.iter().chain(s.holes.iter().flatten()).copied())
            .collect();
        assert_eq!(mesh.boundary, rings.len());
        assert_eq!(&mesh.source[..mesh.boundary], &rings[..]);
        // The triangles cover every part exactly: the areas add up in both shapes.
        for (pos, side) in [(&mesh.source, 0), (&mesh.target, 1)] {
            let covered: f64 = mesh
                .triangles
                .iter()
                .map(|t| 0.5 * (pos[t[1]] - pos[t[0]]).perp_dot(pos[t[2]] - pos[t[0]]))
                .sum();
            let want: f64 = parts
                .iter()
                .map(|p| (if side == 0 { &p.0 } else { &p.1 }).area())
                .sum();
            assert!((covered - want).abs() < 1e-9 * want, "{covered} vs {want}");
        }
        // The whole is valid as one mesh of all parts: every triangle positive in both.
        for t in &mesh.triangles {
            for pos in [&mesh.source, &mesh.target] {
                assert!((pos[t[1]] - pos[t[0]]).perp_dot(pos[t[2]] - pos[t[0]]) > 0.0);
            }
        }
        // More area gets more vertices: the vertex count is near the wanted total.
        assert!(
            mesh.source.len() > 400 && mesh.source.len() < 800,
            "{}",
            mesh.source.len()
        );
        // A part on its own checks out with the independent checker.
        let single = compatible_mesh(&parts[2..], &options).expect("one part");
        check_mesh(&single, &parts[2].0, &parts[2].1).expect("valid");
    }

    #[test]
    fn a_defect_names_its_part() {
        let a = simple(circle(20, dvec2(0.0, 0.0), 1.0, 0.0));
        let mut bad = circle(20, dvec2(0.0, 0.0), 1.0, 0.0);
        bad.reverse();
        let parts = vec![(a.clone(), a.clone()), (a, simple(bad))];
        let e = compatible_mesh(&parts, &MeshOptions::default()).expect_err("clockwise");
        assert!(matches!(e, MeshError::InPart { part: 1, .. }), "{e}");
        assert!(e.to_string().starts_with("part 1: "), "{e}");
        assert_eq!(
            compatible_mesh(&[], &MeshOptions::default()),
            Err(MeshError::NoParts)
        );
    }

    fn n_regions(seed: u64, ns: usize, hole: bool) -> Vec<Region> {
        let mut rng = Rng(seed);
        let (n, m) = (12 + rng.below(40), 5 + rng.below(8));
        (0..ns)
            .map(|_| {
                let mut o = random_star(&mut rng, n, 0.5);
                o.rotate_left(rng.below(n));
                let mut holes = Vec::new();
                if hole {
                    let at = dvec2(rng.unit() - 0.5, rng.unit() - 0.5) * 0.3;
                    let mut h: Vec<glam::DVec2> = random_star(&mut rng, m, 0.6)
                        .into_iter()
                        .map(|p| at + 0.12 * p)
                        .collect();
                    h.reverse();
                    h.rotate_left(rng.below(m));
                    holes.push(h);
                }
                Region { outer: o, holes }
            })
            .collect()
    }

    #[test]
    fn n_shapes_are_improved_and_stay_valid_in_all() {
        let options = MeshOptions {
            improve: ImproveOptions {
                vertices: 300,
                ..ImproveOptions::default()
            },
            ..MeshOptions::default()
        };
        for seed in 0..6u64 {
            let ns = 3 + (seed as usize % 2);
            let regions = n_regions(seed, ns, seed % 3 != 0);
            let refs: Vec<&Region> = regions.iter().collect();
            let shapes: Vec<Vec<Region>> = regions.iter().map(|r| vec![r.clone()]).collect();
            let m = compatible_meshes(&shapes, &options).expect("meshes");
            check_n(&m, &refs);
            check_shapes(&m, &refs).expect("valid");
            // The quality stage works: the worst angle over all shapes is far better than the
            // raw overlay's.
            let (raw, _) = initial_meshes(&refs, &options.overlay).expect("overlay");
            let worst = |m: &CompatibleShapes| {
                m.positions
                    .iter()
                    .map(|p| quality(p, &m.triangles).min_angle)
                    .fold(f64::INFINITY, f64::min)
            };
            assert!(worst(&m) > worst(&raw), "{} vs {}", worst(&m), worst(&raw));
            assert!(m.positions[0].len() > 150, "{}", m.positions[0].len());
        }
    }

    #[test]
    fn two_shapes_give_exactly_the_pair_mesh_and_parts_must_agree() {
        let (s, t) = region_pair("glyph-O", "glyph-D", 80, 40);
        let pair = compatible_mesh(&[(s.clone(), t.clone())], &MeshOptions::default()).unwrap();
        let n = compatible_meshes(&[vec![s.clone()], vec![t.clone()]], &MeshOptions::default())
            .unwrap();
        assert_eq!(n.positions, vec![pair.source, pair.target]);
        assert_eq!(n.triangles, pair.triangles);
        let e = compatible_meshes(
            &[vec![s.clone()], vec![t.clone()], vec![s.clone(), t]],
            &MeshOptions::default(),
        )
        .expect_err("parts");
        assert_eq!(
            e,
            MeshError::PartCountMismatch {
                shape: 2,
                parts: 2,
                expected: 1
            }
        );
    }

    #[test]
    fn n_shapes_of_several_parts_join_boundaries_first() {
        let a = simple(circle(30, dvec2(0.0, 0.0), 1.0, 0.0));
        let b = simple(circle(20, dvec2(4.0, 0.0), 0.5, 0.3));
        let mk = |k: f64| {
            vec![
                simple(circle(30, dvec2(0.0, k), 1.0 + 0.2 * k, 0.1 * k)),
                simple(circle(20, dvec2(4.0 + k, 0.0), 0.5, 0.2 * k)),
            ]
        };
        let shapes = vec![vec![a, b], mk(1.0), mk(2.0)];
        let m = compatible_meshes(&shapes, &MeshOptions::default()).expect("meshes");
        assert_eq!(m.boundary, 50);
        for (k, s) in shapes.iter().enumerate() {
            let ring: Vec<glam::DVec2> = s.iter().flat_map(|r| r.outer.clone()).collect();
            assert_eq!(&m.positions[k][..50], &ring[..]);
            let want: f64 = s.iter().map(Region::area).sum();
            let got: f64 = m
                .triangles
                .iter()
                .map(|t| {
                    let p = &m.positions[k];
                    0.5 * (p[t[1]] - p[t[0]]).perp_dot(p[t[2]] - p[t[0]])
                })
                .sum();
            assert!((got - want).abs() < 1e-9 * want);
        }
    }
}
