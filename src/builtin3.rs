//! The built-in 3D example pairs: two poses of one triangle mesh, the target being the source
//! passed through a known smooth, orientation-preserving map.
//!
//! As in [`crate::builtin`], every example is built from scratch on each call, identical between
//! calls, with faces oriented outward (counter-clockwise seen from outside) in both poses; this
//! module's tests check that, so [`example3`] builds with `expect`.

use std::f64::consts::PI;

use glam::DVec3;

use crate::builtin::Example;
use crate::pair::{Pair3, Triangle};

/// Every built-in 3D example, simplest first.
pub const EXAMPLES3: &[Example] = &[
    Example {
        name: "tube-bend-90",
        description: "an open tube (length 4, radius 0.3; 24×12 quads) bent by 90°, its axis keeping its length",
    },
    Example {
        name: "tube-bend-270",
        description: "the tube bent by 270° into three quarters of a ring",
    },
];

/// The names of [`EXAMPLES3`], in order.
pub fn names3() -> impl Iterator<Item = &'static str> {
    EXAMPLES3.iter().map(|e| e.name)
}

/// Builds the built-in 3D pair called `name`, or `None` if there is none.
pub fn example3(name: &str) -> Option<Pair3> {
    let pair = match name {
        "tube-bend-90" => bent_tube(TUBE_RINGS, TUBE_SIDES, 90.0),
        "tube-bend-270" => bent_tube(TUBE_RINGS, TUBE_SIDES, 270.0),
        _ => return None,
    };
    Some(pair.expect("the built-in 3D examples are valid (checked by builtin3's tests)"))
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
pub fn bent_tube(rings: usize, sides: usize, degrees: f64) -> Result<Pair3, crate::PairError> {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::centroid;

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
        for name in names3() {
            let pair = example3(name).expect("listed examples exist");
            assert_eq!(pair.name(), Some(name));
            assert!(outward(pair.source(), pair.triangles(), |m| DVec3::new(
                m.x, 0.0, 0.0
            )));
        }
        assert!(example3("nothing").is_none());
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
