//! The affine-map interpolation family (conventions §2, §3): endpoints, rigid motions, rotation
//! consistency, the symmetric-part error, constraints, alignment, and one factorisation.

use glam::DVec2;
use shapemorph::input::builtin;
use shapemorph::math::geometry::{centroid, rms_distance, rms_radius, triangle_area};
use shapemorph::math::map2::{rotation, stretch};
use shapemorph::math::procrustes::procrustes_distance;
use shapemorph::method::interpolate::{
    Constraint, ErrorKind, Interp, InterpolateOptions, Interpolator, interpolate,
};
use shapemorph::{Dim, Plane, RigidMotion};
use shapemorph::{Error, Pair, PairError};

const INTERPS: [Interp; 3] = [Interp::Linear, Interp::Polar, Interp::Exp];
const ERRORS: [ErrorKind; 2] = [ErrorKind::Frobenius, ErrorKind::Symmetric];

fn options(interp: Interp, error: ErrorKind, constraint: Constraint) -> InterpolateOptions {
    InterpolateOptions {
        interp,
        error,
        constraint,
        frames: 5,
        ..InterpolateOptions::default()
    }
}

/// Smallest signed-area ratio of a frame against the source.
fn min_ratio(source: &[DVec2], frame: &[DVec2], pair: &Pair) -> f64 {
    pair.triangles()
        .iter()
        .map(|&t| triangle_area(frame, t) / triangle_area(source, t))
        .fold(f64::INFINITY, f64::min)
}

/// The 300° bar turned so its triangles' rotations run from about 0° to 300°: beyond 180° a
/// bare atan2 wraps them to negative angles.
fn bar_300_from_zero() -> Pair {
    let bar = builtin::example("bar-bend-300").expect("bar");
    let motion = RigidMotion::<Plane>::from_angle(
        150f64.to_radians(),
        centroid(bar.target()),
        centroid(bar.target()),
    );
    Pair::new(
        Some("bar-300-from-zero".into()),
        bar.source().to_vec(),
        motion.apply_all(bar.target()),
        bar.triangles().to_vec(),
    )
    .expect("valid")
}

#[test]
fn endpoints_are_exact_for_every_method() {
    for name in ["bar-bend-90", "disk-squash", "figure-arm"] {
        let pair = builtin::example(name).expect("example");
        let size = rms_radius(pair.target());
        for interp in INTERPS {
            for error in ERRORS {
                for constraint in [Constraint::Centroid, Constraint::Pin(7)] {
                    let run = interpolate(&pair, &options(interp, error, constraint)).expect("run");
                    let frames = &run.trajectory.frames;
                    let first = rms_distance(&frames[0].vertices, pair.source());
                    let last = rms_distance(&frames[frames.len() - 1].vertices, pair.target());
                    assert!(
                        first < 1e-9 * size && last < 1e-9 * size,
                        "{name} {interp} {error} {constraint:?}: V(0) off by {first:e}, V(1) by {last:e}"
                    );
                    assert_eq!(frames[0].t, Some(0.0));
                    assert_eq!(frames[frames.len() - 1].t, Some(1.0));
                }
            }
        }
    }
}

#[test]
fn a_rigid_motion_interpolates_as_rigid_frames() {
    let p = builtin::example("disk-squash")
        .expect("disk")
        .source()
        .to_vec();
    let turn = 250f64.to_radians();
    let motion =
        RigidMotion::<Plane>::from_angle(turn, centroid(&p), centroid(&p) + DVec2::new(3.0, -2.0));
    let q = motion.apply_all(&p);
    let tris = builtin::example("disk-squash")
        .expect("disk")
        .triangles()
        .to_vec();
    let pair = Pair::new(None, p.clone(), q.clone(), tris).expect("valid");
    // atan2 gives θ = 250° − 360° = −110°; one extra turn makes it +250°.
    for (turns, angle) in [(0, turn - std::f64::consts::TAU), (1, turn)] {
        for interp in [Interp::Polar, Interp::Exp] {
            for error in ERRORS {
                let opts = InterpolateOptions {
                    turns,
                    frames: 7,
                    ..options(interp, error, Constraint::Centroid)
                };
                let run = interpolate(&pair, &opts).expect("run");
                for f in &run.trajectory.frames {
                    let t = f.t.expect("t");
                    let v = &f.vertices;
                    assert!(
                        procrustes_distance(v, &p) < 1e-9,
                        "{interp} {error} t={t}: not rigid"
                    );
                    // The frame is P turned by t·angle about its centroid, moved along the path.
                    let want = RigidMotion::<Plane>::from_angle(
                        t * angle,
                        centroid(&p),
                        centroid(&p) * (1.0 - t) + centroid(&q) * t,
                    )
                    .apply_all(&p);
                    assert!(
                        rms_distance(v, &want) < 1e-9,
                        "{interp} {error} turns {turns} t={t}: off by {}",
                        rms_distance(v, &want)
                    );
                }
            }
        }
    }
}

#[test]
fn bent_bar_stays_positive_under_polar_and_exp_and_linear_collapses() {
    let pair = bar_300_from_zero();
    let source = pair.source();
    for interp in [Interp::Polar, Interp::Exp] {
        let run = interpolate(
            &pair,
            &InterpolateOptions {
                frames: 21,
                ..options(interp, ErrorKind::Frobenius, Constraint::Centroid)
            },
        )
        .expect("run");
        for f in &run.trajectory.frames {
            let r = min_ratio(source, &f.vertices, &pair);
            assert!(
                r > 0.0,
                "{interp}: a triangle flips at t = {:?} (ratio {r})",
                f.t
            );
        }
        assert!(run.trajectory.summary.min_area_ratio > 0.0);
    }
    let linear = interpolate(
        &pair,
        &options(Interp::Linear, ErrorKind::Frobenius, Constraint::Centroid),
    )
    .expect("run");
    let middle = &linear.trajectory.frames[2];
    assert_eq!(middle.t, Some(0.5));
    // (I + R(θ))/2 has determinant (1 + cos θ)/2: near θ = 180° linear blending collapses
    // triangles to (numerically) nothing, while polar and exp keep them at their target size.
    assert!(
        min_ratio(source, &middle.vertices, &pair) < 1e-3,
        "linear blending should collapse triangles at t = 0.5"
    );
}

#[test]
fn the_consistency_walk_makes_the_far_end_turn_the_long_way() {
    let pair = bar_300_from_zero();
    let with = Interpolator::new(
        &pair,
        &options(Interp::Polar, ErrorKind::Frobenius, Constraint::Centroid),
    )
    .expect("with walk");
    let without = Interpolator::new(
        &pair,
        &InterpolateOptions {
            consistent_rotations: false,
            ..options(Interp::Polar, ErrorKind::Frobenius, Constraint::Centroid)
        },
    )
    .expect("without walk");
    // The last cell's triangles are turned by about 290° (300° at the bar's end, less on its
    // inner side): the walk keeps that, atan2 alone gives about −70°.
    let k = pair.triangles().len() - 1;
    assert!(
        (with.rotations()[k].to_degrees() - 290.0).abs() < 15.0,
        "{}",
        with.rotations()[k].to_degrees()
    );
    assert!(
        (without.rotations()[k].to_degrees() + 70.0).abs() < 15.0,
        "{}",
        without.rotations()[k].to_degrees()
    );
    // Neighbouring triangles agree to within 90° with the walk, not without it.
    let neighbours = shapemorph::mesh::topology::triangle_neighbours(pair.triangles());
    let spread = |a: &[f64]| {
        neighbours
            .iter()
            .enumerate()
            .flat_map(|(k, list)| list.iter().map(move |&j| (a[k] - a[j]).abs()))
            .fold(0.0, f64::max)
    };
    assert!(spread(&with.rotations()) < std::f64::consts::FRAC_PI_2);
    assert!(spread(&without.rotations()) > std::f64::consts::PI);
    // Without the walk the morph tears: triangles flip mid-way.
    let torn = without.frame(0.5);
    assert!(min_ratio(pair.source(), &torn, &pair) < 0.0);
    assert!(min_ratio(pair.source(), &with.frame(0.5), &pair) > 0.0);
}

/// Σ_k ‖S(A_k(t)) − S(B_k(V))‖², recomputed from scratch.
fn symmetric_error(
    pair: &Pair,
    interp: Interp,
    interpolator: &Interpolator,
    t: f64,
    v: &[DVec2],
) -> f64 {
    let (p, q) = (pair.source(), pair.target());
    pair.triangles()
        .iter()
        .zip(interpolator.rotations())
        .map(|(tr, theta)| {
            let e = |x: &[DVec2]| glam::DMat2::from_cols(x[tr[1]] - x[tr[0]], x[tr[2]] - x[tr[0]]);
            let inv = e(p).inverse();
            let a = e(q) * inv;
            let s = rotation(theta).transpose() * a;
            let at = match interp {
                Interp::Linear => glam::DMat2::IDENTITY * (1.0 - t) + a * t,
                Interp::Polar => rotation(t * theta) * (glam::DMat2::IDENTITY * (1.0 - t) + s * t),
                Interp::Exp => {
                    rotation(t * theta)
                        * shapemorph::math::map2::sym_apply(
                            shapemorph::math::map2::symmetrise(s),
                            |l| l.powf(t),
                        )
                }
            };
            let d = stretch(at) - stretch(e(v) * inv);
            d.to_cols_array().iter().map(|x| x * x).sum::<f64>()
        })
        .sum()
}

#[test]
fn symmetric_error_never_exceeds_frobenius_and_factorises_once() {
    let pair = builtin::example("figure-arm").expect("figure");
    // Linear blending is met exactly by V = (1 − t)P + tQ, so only polar and exp leave the
    // symmetric iterations something to improve; all three must never do worse.
    for interp in INTERPS {
        let frob = Interpolator::new(
            &pair,
            &options(interp, ErrorKind::Frobenius, Constraint::Centroid),
        )
        .expect("frob");
        let sym = Interpolator::new(
            &pair,
            &options(interp, ErrorKind::Symmetric, Constraint::Centroid),
        )
        .expect("sym");
        let mut improved = false;
        for k in 0..=8 {
            let t = k as f64 / 8.0;
            let (vf, vs) = (frob.frame(t), sym.frame(t));
            let (ef, es) = (
                symmetric_error(&pair, interp, &frob, t, &vf),
                symmetric_error(&pair, interp, &sym, t, &vs),
            );
            assert!(
                es <= ef * (1.0 + 1e-12) + 1e-15,
                "{interp} t={t}: symmetric {es} > frobenius {ef}"
            );
            improved |= es < 0.99 * ef;
            // The symmetric frame keeps the centroid on its path and does not spin away.
            let path = centroid(pair.source()) * (1.0 - t) + centroid(pair.target()) * t;
            assert!((centroid(&vs) - path).length() < 1e-9);
            assert!(Plane::fit_rigid(&vs, &vf).angle().abs() < 1e-6);
        }
        assert!(
            improved || interp == Interp::Linear,
            "{interp}: the local-global iterations should lower the error somewhere"
        );
        assert_eq!(sym.factorizations(), 1);
    }
    let run = interpolate(
        &pair,
        &InterpolateOptions {
            frames: 9,
            ..options(Interp::Exp, ErrorKind::Symmetric, Constraint::Centroid)
        },
    )
    .expect("run");
    assert_eq!(
        run.factorizations, 1,
        "one factorisation for all frames and iterations"
    );
}

#[test]
fn a_pinned_vertex_follows_its_straight_path() {
    let pair = builtin::example("bar-bend-180").expect("bar");
    let i = 42;
    for error in ERRORS {
        for interp in INTERPS {
            let run = interpolate(
                &pair,
                &InterpolateOptions {
                    frames: 6,
                    ..options(interp, error, Constraint::Pin(i))
                },
            )
            .expect("run");
            for f in &run.trajectory.frames {
                let t = f.t.expect("t");
                let want = pair.source()[i] * (1.0 - t) + pair.target()[i] * t;
                assert!(
                    (f.vertices[i] - want).length() < 1e-12,
                    "{interp} {error} t={t}"
                );
            }
        }
    }
    // A pin that does not exist is an option error.
    let bad = interpolate(
        &pair,
        &options(Interp::Polar, ErrorKind::Frobenius, Constraint::Pin(10_000)),
    );
    assert!(matches!(
        bad,
        Err(Error::Option {
            option: "constraint",
            ..
        })
    ));
}

#[test]
fn centroid_follows_its_path() {
    let pair = builtin::example("disk-twist").expect("disk");
    let run = interpolate(
        &pair,
        &options(Interp::Exp, ErrorKind::Frobenius, Constraint::Centroid),
    )
    .expect("run");
    for f in &run.trajectory.frames {
        let t = f.t.expect("t");
        let path = centroid(pair.source()) * (1.0 - t) + centroid(pair.target()) * t;
        assert!((centroid(&f.vertices) - path).length() < 1e-12);
    }
}

#[test]
fn alignment_starts_from_the_closest_rigid_image() {
    let pair = builtin::example("figure-arm").expect("figure");
    let moved = RigidMotion::<Plane>::from_angle(2.0, DVec2::ZERO, DVec2::new(30.0, -4.0))
        .apply_all(pair.source());
    let pair = Pair::new(
        None,
        moved,
        pair.target().to_vec(),
        pair.triangles().to_vec(),
    )
    .expect("valid");
    let run = interpolate(
        &pair,
        &InterpolateOptions {
            align: true,
            ..options(Interp::Polar, ErrorKind::Frobenius, Constraint::Centroid)
        },
    )
    .expect("run");
    let first = &run.trajectory.frames[0].vertices;
    assert!(
        procrustes_distance(first, pair.source()) < 1e-9,
        "frame 0 is a rigid image of P"
    );
    let best = procrustes_distance(pair.source(), pair.target());
    assert!(
        (rms_distance(first, pair.target()) - best).abs() < 1e-9,
        "and the closest one to Q"
    );
    let last = &run.trajectory.frames[run.trajectory.frames.len() - 1].vertices;
    assert!(rms_distance(last, pair.target()) < 1e-9);
}

#[test]
fn opposite_orientation_is_refused_for_polar_and_exp_only() {
    // Mirror one corner so that one target triangle turns over.
    let base = builtin::example("bar-bend-90").expect("bar");
    let mut target = base.source().to_vec();
    let far = target.len() - 1;
    // Move the last vertex across its triangle's opposite edge.
    target[far] += DVec2::new(-0.9, -0.9);
    let pair = Pair::new(
        None,
        base.source().to_vec(),
        target,
        base.triangles().to_vec(),
    )
    .expect("still valid");
    let flipped: Vec<usize> = pair
        .triangles()
        .iter()
        .enumerate()
        .filter(|(_, t)| {
            triangle_area(pair.target(), **t) * triangle_area(pair.source(), **t) <= 0.0
        })
        .map(|(k, _)| k)
        .collect();
    assert!(!flipped.is_empty(), "the test pair must flip a triangle");
    for interp in [Interp::Polar, Interp::Exp] {
        match interpolate(
            &pair,
            &options(interp, ErrorKind::Frobenius, Constraint::Centroid),
        ) {
            Err(Error::Pair {
                defect: PairError::OppositeOrientation { triangles, .. },
                ..
            }) => assert_eq!(triangles, flipped),
            other => panic!("{interp}: expected the flipped triangles to be named, got {other:?}"),
        }
    }
    assert!(
        interpolate(
            &pair,
            &options(Interp::Linear, ErrorKind::Frobenius, Constraint::Centroid)
        )
        .is_ok()
    );
}

#[test]
fn disconnected_pieces_each_follow_their_own_centroid_path() {
    // Two copies of a small square mesh, far apart, each morphing differently.
    let sq = builtin::example("square-rotate-150").expect("square");
    let n = sq.vertex_count();
    let shift = DVec2::new(10.0, 0.0);
    let source: Vec<DVec2> = sq
        .source()
        .iter()
        .copied()
        .chain(sq.source().iter().map(|p| *p + shift))
        .collect();
    let target: Vec<DVec2> = sq
        .target()
        .iter()
        .copied()
        .chain(
            sq.source()
                .iter()
                .map(|p| DVec2::new(p.x * 1.5, p.y * 0.7) + shift * 2.0),
        )
        .collect();
    let triangles: Vec<[usize; 3]> = sq
        .triangles()
        .iter()
        .copied()
        .chain(sq.triangles().iter().map(|t| t.map(|i| i + n)))
        .collect();
    let pair = Pair::new(None, source, target, triangles).expect("valid");
    for error in ERRORS {
        let run =
            interpolate(&pair, &options(Interp::Polar, error, Constraint::Centroid)).expect("run");
        for f in &run.trajectory.frames {
            let t = f.t.expect("t");
            for piece in [0..n, n..2 * n] {
                let path = centroid(&pair.source()[piece.clone()]) * (1.0 - t)
                    + centroid(&pair.target()[piece.clone()]) * t;
                assert!(
                    (centroid(&f.vertices[piece]) - path).length() < 1e-9,
                    "{error} t={t}"
                );
            }
        }
    }
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let pair = builtin::bent_bar(60, 200.0).expect("bar");
    let opts = InterpolateOptions {
        frames: 8,
        ..options(Interp::Exp, ErrorKind::Symmetric, Constraint::Centroid)
    };
    let a = interpolate(&pair, &opts).expect("run").trajectory.to_json();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("pool");
    let b = pool
        .install(|| interpolate(&pair, &opts))
        .expect("run")
        .trajectory
        .to_json();
    assert_eq!(a, b);
}

/// Twice the signed area of triangle `t` of `v`, written out here.
fn doubled_area(v: &[DVec2], t: [usize; 3]) -> f64 {
    let (a, b, c) = (v[t[0]], v[t[1]], v[t[2]]);
    (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x)
}

/// Linear blending inverts triangles of the 300° bar (turned so its rotations run from 0° to
/// 300°); the summary's counts are those of every frame, recomputed here. Polar and exp flip
/// nothing and report zeros.
#[test]
fn linear_blending_of_the_300_degree_bar_reports_every_frames_flips() {
    let pair = bar_300_from_zero();
    for interp in INTERPS {
        let run = interpolate(
            &pair,
            &InterpolateOptions {
                frames: 60,
                ..options(interp, ErrorKind::Frobenius, Constraint::Centroid)
            },
        )
        .expect("run");
        let s = &run.trajectory.summary;
        let per_frame: Vec<(f64, usize)> = run
            .trajectory
            .frames
            .iter()
            .map(|f| {
                let ratios: Vec<f64> = pair
                    .triangles()
                    .iter()
                    .map(|&t| doubled_area(&f.vertices, t) / doubled_area(pair.source(), t))
                    .collect();
                (
                    ratios.iter().copied().fold(f64::INFINITY, f64::min),
                    ratios.iter().filter(|&&r| r <= 0.0).count(),
                )
            })
            .collect();
        let frames = per_frame.iter().filter(|f| f.1 > 0).count();
        let most = per_frame.iter().map(|f| f.1).max().unwrap_or(0);
        let (at, worst) = per_frame
            .iter()
            .enumerate()
            .fold(
                (0, f64::INFINITY),
                |a, (k, f)| if f.0 < a.1 { (k, f.0) } else { a },
            );
        assert_eq!(s.flips.frames, frames, "{interp}");
        assert_eq!(s.flips.most_elements, most, "{interp}");
        assert_eq!(s.flips.worst_at, at, "{interp}");
        assert!((s.min_area_ratio - worst).abs() < 1e-12, "{interp}");
        assert_eq!(s.flips.worst_ratio, s.min_area_ratio);
        if interp == Interp::Linear {
            assert!(
                frames > 10 && most > 0 && worst < 0.0,
                "{interp}: {:?}",
                s.flips
            );
            assert!(s.flipped());
        } else {
            assert_eq!((frames, most), (0, 0), "{interp}");
            assert!(!s.flipped(), "{interp}: {s:?}");
        }
    }
}

/// Two unit squares (separate pieces, B half a unit higher) swap places along x: every
/// triangle only translates, so nothing inverts, but mid-morph the outlines pass through each
/// other — the frames where the squares' x-ranges overlap, counted here from the frames.
#[test]
fn squares_passing_through_each_other_count_as_crossing_frames() {
    let square = |x: f64, y: f64| {
        [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)].map(|(u, v)| DVec2::new(x + u, y + v))
    };
    let source: Vec<DVec2> = square(0.0, 0.0)
        .into_iter()
        .chain(square(3.0, 0.5))
        .collect();
    let target: Vec<DVec2> = square(3.0, 0.0)
        .into_iter()
        .chain(square(0.0, 0.5))
        .collect();
    let triangles = vec![[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7]];
    let pair = Pair::new(None, source, target, triangles).expect("valid");
    let run = interpolate(
        &pair,
        &InterpolateOptions {
            frames: 11,
            ..options(Interp::Polar, ErrorKind::Frobenius, Constraint::Centroid)
        },
    )
    .expect("run");
    let s = &run.trajectory.summary;
    let overlapping = run
        .trajectory
        .frames
        .iter()
        .filter(|f| (f.vertices[4].x - f.vertices[0].x).abs() < 1.0)
        .count();
    // t = 0.4, 0.5, 0.6 (the gap 3 − 6t is ±1.2 at t = 0.3 and 0.7).
    assert_eq!(overlapping, 3);
    assert_eq!(s.crossing_frames, Some(overlapping));
    assert_eq!(s.flips.frames, 0);
    assert!(s.min_area_ratio > 1.0 - 1e-9);
    assert!(s.flipped(), "a crossing outline counts as flipped");
}
