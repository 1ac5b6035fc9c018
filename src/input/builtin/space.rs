//! The built-in examples in space: two poses of one triangle mesh, the target being the source
//! passed through a known smooth, orientation-preserving map (listed in the registry of
//! [`crate::input::builtin`]).
//!
//! As in the plane, every example is built from scratch on each call, identical between
//! calls, with faces oriented outward (counter-clockwise seen from outside) in both poses; this
//! module's tests check that, so the registry builds them with `expect`.

use std::f64::consts::PI;

use glam::DVec3;

use crate::mesh::pair::{Pair3, PairError, Triangle};

/// `tube-bend-90`.
pub(super) fn tube_bend_90() -> Result<Pair3, PairError> {
    bent_tube(TUBE_RINGS, TUBE_SIDES, 90.0)
}

/// `tube-bend-270`.
pub(super) fn tube_bend_270() -> Result<Pair3, PairError> {
    bent_tube(TUBE_RINGS, TUBE_SIDES, 270.0)
}

/// `box-twist-90`.
pub(super) fn box_twist_90() -> Result<Pair3, PairError> {
    twisted_box(BOX_CELLS, 90.0)
}

/// `arm-raise-90`.
pub(super) fn arm_raise_90() -> Result<Pair3, PairError> {
    raised_arm(90.0)
}

/// Rings of vertices along the built-in tubes.
pub const TUBE_RINGS: usize = 25;
/// Vertices around each ring of the built-in tubes.
pub const TUBE_SIDES: usize = 12;
/// Length of the built-in tubes' axis.
pub const TUBE_LENGTH: f64 = 4.0;
/// Radius of the built-in tubes.
pub const TUBE_RADIUS: f64 = 0.3;

/// An open tube along x (`rings` rings of `sides` vertices, length [`TUBE_LENGTH`], radius
/// [`TUBE_RADIUS`]) as source; as target the same tube bent in the xy-plane by `degrees` about
/// a circle whose arc keeps the axis's length, every ring staying perpendicular to the axis.
pub fn bent_tube(rings: usize, sides: usize, degrees: f64) -> Result<Pair3, PairError> {
    let angle = degrees.to_radians();
    let mut source = Vec::with_capacity(rings * sides);
    let mut target = Vec::with_capacity(rings * sides);
    for i in 0..rings {
        let s = TUBE_LENGTH * i as f64 / (rings - 1) as f64;
        // The bent axis: an arc of radius ρ = L / angle from the origin, turning towards +y.
        let (centre, tangent) = if angle.abs() < 1e-12 {
            (DVec3::new(s, 0.0, 0.0), DVec3::X)
        } else {
            let rho = TUBE_LENGTH / angle;
            let a = s / rho;
            (
                DVec3::new(rho * a.sin(), rho * (1.0 - a.cos()), 0.0),
                DVec3::new(a.cos(), a.sin(), 0.0),
            )
        };
        let normal = DVec3::Z.cross(tangent);
        for j in 0..sides {
            let phi = 2.0 * PI * j as f64 / sides as f64;
            let (c, sn) = (TUBE_RADIUS * phi.cos(), TUBE_RADIUS * phi.sin());
            source.push(DVec3::new(s, c, sn));
            target.push(centre + normal * c + DVec3::Z * sn);
        }
    }
    Pair3::new(
        Some(format!("tube-bend-{degrees}")),
        source,
        target,
        tube_faces(rings, sides),
    )
}

/// The faces of a tube of `rings` × `sides` vertices (ring-major), two per quad, oriented
/// outward.
pub fn tube_faces(rings: usize, sides: usize) -> Vec<Triangle> {
    let v = |i: usize, j: usize| i * sides + j % sides;
    let mut faces = Vec::with_capacity(2 * (rings - 1) * sides);
    for i in 0..rings - 1 {
        for j in 0..sides {
            let (a, b, c, d) = (v(i, j), v(i + 1, j), v(i + 1, j + 1), v(i, j + 1));
            faces.push([a, d, c]);
            faces.push([a, c, b]);
        }
    }
    faces
}

/// Cells of the built-in twisted box along x, y and z.
pub const BOX_CELLS: [usize; 3] = [16, 4, 4];
/// Length of the twisted box along x (its cross-section is 1 × 1, centred on the x axis).
pub const BOX_LENGTH: f64 = 4.0;

/// The closed surface of the union of the filled voxels of a `cells[0] × cells[1] × cells[2]`
/// grid (voxel (i, j, k) spans `origin + size · [i, i+1] × [j, j+1] × [k, k+1]`): one
/// outward-facing quad, as two triangles, wherever a filled voxel meets an empty one or the
/// grid's edge. Vertices are the lattice points the faces use, numbered in order of first
/// use; voxels are visited x fastest, then y, then z, and their sides −x, +x, −y, +y, −z, +z.
/// The surface is closed; it is a manifold when no two filled voxels touch along an edge or
/// corner only.
pub fn voxel_surface(
    cells: [usize; 3],
    size: DVec3,
    origin: DVec3,
    filled: impl Fn([usize; 3]) -> bool,
) -> (Vec<DVec3>, Vec<Triangle>) {
    let mut index = std::collections::HashMap::new();
    let mut points = Vec::new();
    let mut faces = Vec::new();
    let is_filled = |c: [isize; 3]| {
        (0..3).all(|a| c[a] >= 0 && (c[a] as usize) < cells[a]) && filled(c.map(|x| x as usize))
    };
    for k in 0..cells[2] {
        for j in 0..cells[1] {
            for i in 0..cells[0] {
                let voxel = [i, j, k];
                if !filled(voxel) {
                    continue;
                }
                for axis in 0..3 {
                    // (u, v) follow `axis` cyclically, so e_u × e_v = e_axis.
                    let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
                    for positive in [false, true] {
                        let mut next = voxel.map(|x| x as isize);
                        next[axis] += if positive { 1 } else { -1 };
                        if is_filled(next) {
                            continue;
                        }
                        let corner = |du: usize, dv: usize| {
                            let mut c = voxel;
                            c[axis] += usize::from(positive);
                            c[u] += du;
                            c[v] += dv;
                            c
                        };
                        let quad =
                            [corner(0, 0), corner(1, 0), corner(1, 1), corner(0, 1)].map(|c| {
                                *index.entry(c).or_insert_with(|| {
                                    let at = DVec3::new(c[0] as f64, c[1] as f64, c[2] as f64);
                                    points.push(origin + size * at);
                                    points.len() - 1
                                })
                            });
                        // Counter-clockwise about +e_axis; reversed on the negative side.
                        if positive {
                            faces.push([quad[0], quad[1], quad[2]]);
                            faces.push([quad[0], quad[2], quad[3]]);
                        } else {
                            faces.push([quad[0], quad[2], quad[1]]);
                            faces.push([quad[0], quad[3], quad[2]]);
                        }
                    }
                }
            }
        }
    }
    (points, faces)
}

/// A closed box, [`BOX_LENGTH`] along x and 1 × 1 across (centred on the x axis), of `cells`
/// voxels, as source; as target the same box twisted about the x axis by `degrees` · x / L
/// at each x (the end at x = 0 stays, the end at x = L turns by `degrees`; every cross-section
/// turns rigidly, so the volume is kept).
pub fn twisted_box(cells: [usize; 3], degrees: f64) -> Result<Pair3, PairError> {
    let size = DVec3::new(
        BOX_LENGTH / cells[0] as f64,
        1.0 / cells[1] as f64,
        1.0 / cells[2] as f64,
    );
    let (source, faces) = voxel_surface(cells, size, DVec3::new(0.0, -0.5, -0.5), |_| true);
    let target = source
        .iter()
        .map(|&p| {
            let turn = glam::DQuat::from_rotation_x(degrees.to_radians() * p.x / BOX_LENGTH);
            turn * p
        })
        .collect();
    Pair3::new(Some(format!("box-twist-{degrees}")), source, target, faces)
}

/// Edge of the voxels the built-in arm is made of.
const ARM_VOXEL: f64 = 0.25;
/// Where the arm's elbow starts along x.
pub const ARM_ELBOW: f64 = 2.0;
/// Length of the arm's elbow (the bent part) along the arm.
pub const ARM_ELBOW_LENGTH: f64 = 0.75;
/// Height (y) of the arm's axis.
pub const ARM_AXIS_Y: f64 = 0.75;

/// A block (x in 0..1.5, y in 0..1.5, z in 0..1) with an arm (y in 0.5..1, z in 0.25..0.75)
/// reaching out along +x to x = 4, one closed surface of 0.25-voxels, as source; as target
/// the arm bent up (towards +y) by `degrees` at an elbow: up to x = [`ARM_ELBOW`] nothing
/// moves, the next [`ARM_ELBOW_LENGTH`] of the arm follows a circular arc (of radius
/// length / angle, each cross-section staying perpendicular to the arc, as the bent tube),
/// and the forearm beyond turns rigidly with the arc's end.
pub fn raised_arm(degrees: f64) -> Result<Pair3, PairError> {
    // Voxel (i, j, k) of a 16 × 6 × 4 grid spans [i, i+1] · 0.25 and so on.
    let block = |[i, j, _]: [usize; 3]| i < 6 && j < 6;
    let arm = |[_, j, k]: [usize; 3]| (2..4).contains(&j) && (1..3).contains(&k);
    let (source, faces) = voxel_surface([16, 6, 4], DVec3::splat(ARM_VOXEL), DVec3::ZERO, |c| {
        block(c) || arm(c)
    });
    let angle = degrees.to_radians();
    let target = source
        .iter()
        .map(|&p| {
            let s = p.x - ARM_ELBOW;
            if s <= 0.0 || angle.abs() < 1e-12 {
                return p;
            }
            // The arc of the axis: radius ρ about (ARM_ELBOW, ARM_AXIS_Y + ρ), turning to +y.
            let rho = ARM_ELBOW_LENGTH / angle;
            let a = s.min(ARM_ELBOW_LENGTH) / rho;
            let centre = DVec3::new(
                ARM_ELBOW + rho * a.sin(),
                ARM_AXIS_Y + rho * (1.0 - a.cos()),
                p.z,
            );
            let (tangent, normal) = (
                DVec3::new(a.cos(), a.sin(), 0.0),
                DVec3::new(-a.sin(), a.cos(), 0.0),
            );
            let beyond = (s - ARM_ELBOW_LENGTH).max(0.0);
            centre + tangent * beyond + normal * (p.y - ARM_AXIS_Y)
        })
        .collect();
    Pair3::new(Some(format!("arm-raise-{degrees}")), source, target, faces)
}

/// The tube of the `tube-bend-*` examples straight and then bent by each of `degrees` (a
/// negative angle bends towards −y), as (triangles, poses): the built-in key set `tube-keys`.
pub(super) fn tube_poses(degrees: &[f64]) -> Result<(Vec<Triangle>, Vec<Vec<DVec3>>), PairError> {
    let straight = bent_tube(TUBE_RINGS, TUBE_SIDES, 0.0)?;
    let mut poses = vec![straight.source().to_vec()];
    for &d in degrees {
        poses.push(bent_tube(TUBE_RINGS, TUBE_SIDES, d)?.target().to_vec());
    }
    Ok((straight.triangles().to_vec(), poses))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::input::builtin::{ALL, find};

    fn space_example(name: &str) -> Option<Pair3> {
        find(name)?.pair3()
    }
    use crate::math::geometry::centroid;

    /// The signed volume enclosed by a closed surface (positive when its faces are wound
    /// outward): Σ a · (b × c) / 6.
    fn volume(points: &[DVec3], faces: &[Triangle]) -> f64 {
        faces
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| points[i]);
                a.dot(b.cross(c)) / 6.0
            })
            .sum()
    }

    /// Every directed edge is used exactly once and its reverse exactly once: the surface is
    /// closed, a manifold along every edge, and consistently wound.
    fn closed_and_consistent(faces: &[Triangle]) -> bool {
        let mut directed: Vec<[usize; 2]> = faces
            .iter()
            .flat_map(|t| [[t[0], t[1]], [t[1], t[2]], [t[2], t[0]]])
            .collect();
        directed.sort_unstable();
        let unique = directed.windows(2).all(|w| w[0] != w[1]);
        unique
            && directed
                .iter()
                .all(|&[a, b]| directed.binary_search(&[b, a]).is_ok())
    }

    #[test]
    fn the_twisted_box_is_closed_outward_and_keeps_its_volume() {
        let pair = space_example("box-twist-90").expect("built");
        assert_eq!(pair.name(), Some("box-twist-90"));
        assert!(closed_and_consistent(pair.triangles()));
        // the box's surface lattice: all points of the 17×5×5 grid but the interior 15×3×3
        assert_eq!(pair.source().len(), 17 * 5 * 5 - 15 * 3 * 3);
        assert_eq!(pair.triangles().len(), 4 * (16 * 4 * 2 + 4 * 4));
        assert!((volume(pair.source(), pair.triangles()) - 4.0).abs() < 1e-12);
        // The twist turns each cross-section rigidly; the flat faces between sections are
        // chords of the twisted surface, so the volume is kept only approximately.
        let v = volume(pair.target(), pair.triangles());
        assert!(v > 0.0 && (v - 4.0).abs() < 0.02 * 4.0, "{v}");
        let quarter = glam::DQuat::from_rotation_x(std::f64::consts::FRAC_PI_2);
        for (p, q) in pair.source().iter().zip(pair.target()) {
            if p.x == 0.0 {
                assert_eq!(p, q);
            }
            if p.x == BOX_LENGTH {
                assert!((quarter * *p - *q).length() < 1e-12);
            }
            // each vertex keeps its x and its distance from the axis
            assert!((p.x - q.x).abs() < 1e-12);
            assert!((p.y.hypot(p.z) - q.y.hypot(q.z)).abs() < 1e-12);
        }
    }

    #[test]
    fn the_arm_bends_at_the_elbow_and_the_rest_stays() {
        let pair = space_example("arm-raise-90").expect("built");
        assert!(closed_and_consistent(pair.triangles()));
        let (p, q) = (pair.source(), pair.target());
        // block 1.5 × 1.5 × 1 plus arm 2.5 × 0.5 × 0.5
        let v0 = volume(p, pair.triangles());
        assert!((v0 - (1.5 * 1.5 + 2.5 * 0.25)).abs() < 1e-12, "{v0}");
        let v1 = volume(q, pair.triangles());
        assert!(v1 > 0.0 && (v1 - v0).abs() < 0.02 * v0, "{v1}");
        // up to the elbow nothing moves
        for (a, b) in p.iter().zip(q) {
            if a.x <= ARM_ELBOW {
                assert_eq!(a, b);
            }
        }
        // the forearm moves rigidly: distances between its vertices are kept, and its tip
        // (x = 4 in the source) now points up
        let forearm: Vec<usize> = (0..p.len())
            .filter(|&i| p[i].x >= ARM_ELBOW + ARM_ELBOW_LENGTH)
            .collect();
        assert!(forearm.len() > 8);
        for &i in &forearm {
            for &j in &forearm {
                let (d0, d1) = ((p[i] - p[j]).length(), (q[i] - q[j]).length());
                assert!((d0 - d1).abs() < 1e-12);
            }
        }
        let tip: Vec<DVec3> = (0..p.len())
            .filter(|&i| p[i].x == 4.0)
            .map(|i| q[i])
            .collect();
        let base: Vec<DVec3> = forearm
            .iter()
            .filter(|&&i| p[i].x == ARM_ELBOW + ARM_ELBOW_LENGTH)
            .map(|&i| q[i])
            .collect();
        let up = (centroid(&tip) - centroid(&base)).normalize();
        assert!((up - DVec3::Y).length() < 1e-12, "{up}");
    }

    /// Every face's normal points away from the axis point nearest to it, in both poses.
    fn outward(points: &[DVec3], faces: &[Triangle], axis: impl Fn(DVec3) -> DVec3) -> bool {
        faces.iter().all(|t| {
            let [a, b, c] = t.map(|i| points[i]);
            let n = (b - a).cross(c - a);
            let m = (a + b + c) / 3.0;
            n.dot(m - axis(m)) > 0.0
        })
    }

    #[test]
    fn every_example_builds_with_outward_faces() {
        for name in ALL.iter().filter(|e| e.dimension() == 3).map(|e| e.name) {
            let pair = space_example(name).expect("listed examples exist");
            assert_eq!(pair.name(), Some(name));
            if name.starts_with("tube-") {
                // (the closed examples are checked by their enclosed volume below)
                assert!(outward(pair.source(), pair.triangles(), |m| DVec3::new(
                    m.x, 0.0, 0.0
                )));
            } else {
                assert!(closed_and_consistent(pair.triangles()), "{name}");
                assert!(volume(pair.source(), pair.triangles()) > 0.0, "{name}");
                assert!(volume(pair.target(), pair.triangles()) > 0.0, "{name}");
            }
        }
        assert!(space_example("nothing").is_none());
    }

    #[test]
    fn the_bent_tube_keeps_its_axis_length_and_radius() {
        for degrees in [90.0, 270.0] {
            let pair = bent_tube(TUBE_RINGS, TUBE_SIDES, degrees).expect("valid");
            let q = pair.target();
            let ring = |i: usize| &q[i * TUBE_SIDES..(i + 1) * TUBE_SIDES];
            let centres: Vec<DVec3> = (0..TUBE_RINGS).map(|i| centroid(ring(i))).collect();
            // Every ring keeps its radius about its centre.
            for (i, c) in centres.iter().enumerate() {
                for p in ring(i) {
                    assert!(((*p - *c).length() - TUBE_RADIUS).abs() < 1e-12);
                }
            }
            // The centres lie on a circle of radius L/θ, and the last ring has turned by θ.
            let rho = TUBE_LENGTH / f64::to_radians(degrees);
            let hub = DVec3::new(0.0, rho, 0.0);
            assert!(
                centres
                    .iter()
                    .all(|c| ((*c - hub).length() - rho).abs() < 1e-12)
            );
            let last = ring(TUBE_RINGS - 1);
            let along =
                (last[0] - centres[TUBE_RINGS - 1]).cross(last[3] - centres[TUBE_RINGS - 1]);
            let turned = along.normalize();
            let expected = DVec3::new(
                f64::to_radians(degrees).cos(),
                f64::to_radians(degrees).sin(),
                0.0,
            );
            assert!((turned - expected).length() < 1e-12);
            // The bend keeps the faces outward about the bent axis.
            assert!(outward(q, pair.triangles(), |m| {
                let d = DVec3::new(m.x, m.y, 0.0) - hub;
                hub + d.normalize() * rho
            }));
        }
    }
}
