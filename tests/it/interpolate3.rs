//! The 3D affine-map interpolation (issue 6, item 3): endpoints, rigid motions and the branch of
//! the rotation, orientation of the bent tube, constraints, bad input, determinism.

use glam::{DMat3, DVec3};
use shapemorph::input::builtin::{TUBE_RINGS, TUBE_SIDES, bent_tube, space_example};
use shapemorph::math::geometry::{centroid, rms_radius};
use shapemorph::mesh::tetrise::{TetMode, Tetrisation, signed_volume};
use shapemorph::method::interpolate::{
    Constraint, ErrorKind, Interp, InterpolateOptions, Interpolator, interpolate,
};
use shapemorph::{Error, Pair3, PairError, Triangle};

const INTERPS: [Interp; 3] = [Interp::Linear, Interp::Polar, Interp::Exp];
const ERRORS: [ErrorKind; 2] = [ErrorKind::Frobenius, ErrorKind::Symmetric];
const MODES: [TetMode; 2] = [TetMode::Face, TetMode::Edge];

fn options(interp: Interp, error: ErrorKind, tets: TetMode) -> InterpolateOptions {
    InterpolateOptions {
        interp,
        error,
        tets,
        frames: 5,
        ..InterpolateOptions::default()
    }
}

/// max_i ‖a_i − b_i‖ relative to the RMS radius of `b`.
fn relative_gap(a: &[DVec3], b: &[DVec3]) -> f64 {
    assert_eq!(a.len(), b.len());
    let worst = a
        .iter()
        .zip(b)
        .map(|(x, y)| (*x - *y).length())
        .fold(0.0, f64::max);
    worst / rms_radius(b)
}

/// A regular octahedron's surface, faces oriented outward.
fn octahedron() -> (Vec<DVec3>, Vec<Triangle>) {
    let points = [
        DVec3::X,
        -DVec3::X,
        DVec3::Y,
        -DVec3::Y,
        DVec3::Z,
        -DVec3::Z,
    ];
    let mut faces = Vec::new();
    for x in [0, 1] {
        for y in [2, 3] {
            for z in [4, 5] {
                let [a, b, c] = [points[x], points[y], points[z]];
                let outward = (b - a).cross(c - a).dot(a + b + c) > 0.0;
                faces.push(if outward { [x, y, z] } else { [x, z, y] });
            }
        }
    }
    // Stretched a little so that no symmetry hides a wrong map.
    let points = points
        .iter()
        .map(|p| *p * DVec3::new(1.3, 0.8, 1.1) + DVec3::new(0.2, -0.1, 0.4))
        .collect();
    (points, faces)
}

/// The oblique axis of the rigid-motion test (a·z > 0).
fn axis() -> DVec3 {
    DVec3::new(1.0, -2.0, 2.0).normalize()
}

/// The octahedron and its image turned by `degrees` about [`axis`] through its centroid and
/// moved by a translation.
fn rigid_pair(degrees: f64) -> Pair3 {
    let (p, faces) = octahedron();
    let c = centroid(&p);
    let r = DMat3::from_axis_angle(axis(), degrees.to_radians());
    let shift = DVec3::new(0.7, 1.5, -0.4);
    let q = p.iter().map(|x| r * (*x - c) + c + shift).collect();
    Pair3::new(Some("rigid".into()), p, q, faces).expect("valid")
}

#[test]
fn endpoints_are_exact_for_every_method_and_tetrisation() {
    let tube = bent_tube(6, 6, 120.0).expect("tube");
    let (p, faces) = octahedron();
    let q: Vec<DVec3> = p
        .iter()
        .map(|x| DVec3::new(x.x * 1.4 + 0.3 * x.y, x.y * 0.7, x.z + 0.2 * x.x * x.x))
        .collect();
    let blob = Pair3::new(None, p, q, faces).expect("valid");
    for pair in [&tube, &blob] {
        for interp in INTERPS {
            for error in ERRORS {
                for tets in MODES {
                    for constraint in [Constraint::Centroid, Constraint::Pin(3)] {
                        let opts = InterpolateOptions {
                            constraint,
                            frames: 3,
                            ..options(interp, error, tets)
                        };
                        let run = interpolate(pair, &opts).expect("interpolates");
                        let frames = &run.trajectory.frames;
                        let what = format!("{interp} {error} {tets} {constraint:?}");
                        assert_eq!(frames.len(), 3);
                        assert_eq!(frames[0].vertices.len(), pair.vertex_count());
                        let first = relative_gap(&frames[0].vertices, pair.source());
                        let last = relative_gap(&frames[2].vertices, pair.target());
                        assert!(first < 1e-9, "{what}: V(0) off by {first:e}");
                        assert!(last < 1e-9, "{what}: V(1) off by {last:e}");
                        assert_eq!(frames[1].t, Some(0.5));
                        assert_eq!(run.factorizations, 1);
                        assert!(run.trajectory.summary.procrustes < 1e-9, "{what}");
                    }
                }
            }
        }
    }
}

/// Checks every frame of a run on [`rigid_pair`] against the rigid motion turned by
/// t·`degrees` about [`axis`] about the moving centroid.
fn assert_rigid_frames(pair: &Pair3, opts: &InterpolateOptions, degrees: f64) {
    let run = interpolate(pair, opts).expect("interpolates");
    let (p, q) = (pair.source(), pair.target());
    let (cp, cq) = (centroid(p), centroid(q));
    for frame in &run.trajectory.frames {
        let t = frame.t.expect("interpolation frames have t");
        let r = DMat3::from_axis_angle(axis(), t * degrees.to_radians());
        let centre = cp * (1.0 - t) + cq * t;
        let expected: Vec<DVec3> = p.iter().map(|x| r * (*x - cp) + centre).collect();
        let gap = relative_gap(&frame.vertices, &expected);
        assert!(
            gap < 1e-9,
            "{} {} {} turns {}: frame t = {t} is off the {degrees}° motion by {gap:e}",
            opts.interp,
            opts.error,
            opts.tets,
            opts.turns
        );
    }
    assert!(run.trajectory.summary.min_area_ratio > 1.0 - 1e-9);
}

#[test]
fn a_rigid_turn_of_200_degrees_is_the_short_way_by_default_and_the_long_way_with_a_turn() {
    // 200° about a is also 160° about −a; the principal log (every tetrahedron agreeing, the
    // walk keeps it) takes the short way, and one turn (counter-clockwise about the axis that
    // points up, a) gives the t·200° about a.
    let pair = rigid_pair(200.0);
    for interp in [Interp::Polar, Interp::Exp] {
        for error in ERRORS {
            for tets in MODES {
                let opts = InterpolateOptions {
                    frames: 7,
                    ..options(interp, error, tets)
                };
                assert_rigid_frames(&pair, &opts, -160.0);
                assert_rigid_frames(
                    &pair,
                    &InterpolateOptions {
                        turns: 1,
                        ..opts.clone()
                    },
                    200.0,
                );
                assert_rigid_frames(
                    &pair,
                    &InterpolateOptions {
                        turns: -1,
                        ..opts.clone()
                    },
                    -520.0,
                );
            }
        }
    }
    // The rotation vectors the run uses are those of the motion.
    let interpolator = Interpolator::new(
        &pair,
        &InterpolateOptions {
            turns: 1,
            ..InterpolateOptions::default()
        },
    )
    .expect("valid");
    for w in interpolator.rotations() {
        assert!((w - axis() * 200f64.to_radians()).length() < 1e-12, "{w}");
    }
}

/// Every tetrahedron's signed volume in every frame over its source volume, from the solved
/// frames with their ghosts (computed here with the tetrisation's own volume function).
fn min_volume_ratio(pair: &Pair3, opts: &InterpolateOptions) -> f64 {
    let interpolator = Interpolator::new(pair, opts).expect("valid");
    let tets = interpolator.tetrisation().tets();
    let source = interpolator.source_extended();
    (0..opts.frames)
        .map(|k| {
            let frame = interpolator.frame_extended(k as f64 / (opts.frames - 1) as f64);
            tets.iter()
                .map(|&tet| signed_volume(&frame, tet) / signed_volume(source, tet))
                .fold(f64::INFINITY, f64::min)
        })
        .fold(f64::INFINITY, f64::min)
}

/// The direction (degrees about z, from +x) of the tube's axis at its last ring, in a frame.
fn last_ring_heading(vertices: &[DVec3], rings: usize, sides: usize) -> f64 {
    let ring = &vertices[(rings - 1) * sides..rings * sides];
    let c = centroid(ring);
    let axis = (ring[0] - c).cross(ring[sides / 4] - c).normalize();
    axis.y.atan2(axis.x).to_degrees()
}

/// a − b wrapped into (−180°, 180°].
fn angle_gap(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(360.0);
    if d > 180.0 { d - 360.0 } else { d }
}

#[test]
fn the_270_degree_tube_keeps_every_tetrahedron_positive_under_exp() {
    let pair = space_example("tube-bend-270").expect("built in");
    let (rings, sides) = (TUBE_RINGS, TUBE_SIDES);
    for tets in MODES {
        let opts = InterpolateOptions {
            frames: 11,
            ..options(Interp::Exp, ErrorKind::Frobenius, tets)
        };
        let ratio = min_volume_ratio(&pair, &opts);
        assert!(ratio > 0.0, "{tets}: a tetrahedron inverts (ratio {ratio})");
        let run = interpolate(&pair, &opts).expect("interpolates");
        assert_eq!(run.trajectory.summary.min_area_ratio, ratio);
        // The tube's end turns steadily the long way, t·270° (within the bend's slack).
        for frame in &run.trajectory.frames {
            let t = frame.t.expect("t");
            let heading = last_ring_heading(&frame.vertices, rings, sides);
            assert!(
                angle_gap(heading, 270.0 * t).abs() < 2.0,
                "{tets} t = {t}: {heading}°"
            );
        }
        // Without the walk the tetrahedra turned beyond 180° go the other way round: the
        // end swings the short way (−90° at t = 1) and is a quarter turn or more off midway.
        let unwalked = interpolate(
            &pair,
            &InterpolateOptions {
                consistent_rotations: false,
                ..opts
            },
        )
        .expect("interpolates");
        let middle = &unwalked.trajectory.frames[5];
        let heading = last_ring_heading(&middle.vertices, rings, sides);
        assert!(angle_gap(heading, 135.0).abs() > 90.0, "{tets}: {heading}°");
    }
}

#[test]
fn constraints_hold_exactly_in_every_frame() {
    let pair = bent_tube(8, 6, 200.0).expect("tube");
    let (p, q) = (pair.source(), pair.target());
    for error in ERRORS {
        for tets in MODES {
            let base = options(Interp::Exp, error, tets);
            let run = interpolate(&pair, &base).expect("centroid");
            for frame in &run.trajectory.frames {
                let t = frame.t.expect("t");
                let path = centroid(p) * (1.0 - t) + centroid(q) * t;
                assert!((centroid(&frame.vertices) - path).length() < 1e-12);
            }
            let pinned = InterpolateOptions {
                constraint: Constraint::Pin(17),
                area_weights: true,
                ..base
            };
            let run = interpolate(&pair, &pinned).expect("pin");
            for frame in &run.trajectory.frames {
                let t = frame.t.expect("t");
                let path = p[17] * (1.0 - t) + q[17] * t;
                assert!((frame.vertices[17] - path).length() < 1e-12);
            }
        }
    }
}

#[test]
fn an_inverted_target_tetrahedron_is_refused_by_polar_and_exp_but_not_by_linear() {
    // Two faces folded exactly flat onto each other in the source (vertex 3 on vertex 0),
    // unfolded in the target. Their normals cancel, so the edge ghost falls back to face 0's
    // normal, below face 1: face 1's edge tetrahedron is negative in the source only.
    let faces = vec![[0, 1, 2], [2, 1, 3]];
    let base = [DVec3::new(0.5, -1.0, 0.0), DVec3::ZERO, DVec3::X];
    let source = [&base[..], &[base[0]]].concat();
    let target = [&base[..], &[DVec3::new(0.5, 1.0, 0.2)]].concat();
    let pair = Pair3::new(Some("fold".into()), source, target, faces.clone()).expect("valid");
    // The premise, checked on the tetrisation itself.
    let tetrisation = Tetrisation::new(&faces, 4, TetMode::Edge);
    let (src, dst) = (
        tetrisation.extend(pair.source(), &faces),
        tetrisation.extend(pair.target(), &faces),
    );
    let signs: Vec<bool> = tetrisation
        .tets()
        .iter()
        .map(|&t| signed_volume(&src, t) * signed_volume(&dst, t) > 0.0)
        .collect();
    assert_eq!(signs, [true, false]);
    for interp in [Interp::Polar, Interp::Exp] {
        let err = interpolate(&pair, &options(interp, ErrorKind::Frobenius, TetMode::Edge))
            .expect_err("inverted");
        assert!(err.is_bad_input());
        match &err {
            Error::Pair {
                name,
                defect: PairError::OppositeOrientation { triangles, method },
            } => {
                assert_eq!(name, "fold");
                assert_eq!(triangles, &[1]);
                assert_eq!(method, interp.name());
            }
            other => panic!("unexpected error {other}"),
        }
    }
    let opts = options(Interp::Linear, ErrorKind::Frobenius, TetMode::Edge);
    let linear = interpolate(&pair, &opts).expect("linear follows an inversion");
    let s = &linear.trajectory.summary;
    assert!(s.min_area_ratio < 0.0);
    // Face 1's tetrahedron, the only one of opposite signs, is inverted from some frame on
    // (the last frame at least); 3D does not measure crossings.
    assert_eq!(s.flips.most_elements, 1, "{:?}", s.flips);
    assert!(s.flips.frames >= 1);
    assert_eq!(s.flips.worst_ratio, s.min_area_ratio);
    assert_eq!(s.crossing_frames, None);
    // Face tetrahedra are built from each face alone: positive in both poses.
    let opts = options(Interp::Polar, ErrorKind::Frobenius, TetMode::Face);
    assert!(interpolate(&pair, &opts).is_ok());
}

#[test]
fn bad_options_are_bad_input() {
    let pair = rigid_pair(30.0);
    for opts in [
        InterpolateOptions {
            frames: 1,
            ..InterpolateOptions::default()
        },
        InterpolateOptions {
            constraint: Constraint::Pin(6),
            ..InterpolateOptions::default()
        },
    ] {
        let err = interpolate(&pair, &opts).expect_err("refused");
        assert!(err.is_bad_input(), "{err}");
    }
}

#[test]
fn runs_are_deterministic_and_independent_of_the_thread_count() {
    let pair = bent_tube(10, 8, 270.0).expect("tube");
    for error in ERRORS {
        let opts = InterpolateOptions {
            frames: 6,
            tets: TetMode::Edge,
            error,
            ..InterpolateOptions::default()
        };
        let a = interpolate(&pair, &opts).expect("runs").trajectory;
        let b = interpolate(&pair, &opts).expect("runs").trajectory;
        assert_eq!(a.to_json(), b.to_json());
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .expect("a pool");
        let c = pool
            .install(|| interpolate(&pair, &opts))
            .expect("runs")
            .trajectory;
        assert_eq!(a.to_json(), c.to_json());
        assert_eq!(a.params["tets"], "edge");
        assert_eq!(a.params["error"], error.name());
    }
}

#[test]
fn alignment_removes_a_rigid_motion_entirely() {
    // Aligned, a rigidly moved mesh morphs from P' = Q to Q: every frame is the target.
    let pair = rigid_pair(200.0);
    for tets in MODES {
        let opts = InterpolateOptions {
            align: true,
            ..options(Interp::Exp, ErrorKind::Frobenius, tets)
        };
        let run = interpolate(&pair, &opts).expect("interpolates");
        for frame in &run.trajectory.frames {
            let gap = relative_gap(&frame.vertices, pair.target());
            assert!(gap < 1e-9, "{tets} t = {:?}: {gap:e}", frame.t);
        }
        assert_eq!(run.trajectory.params["align"], true);
    }
}
