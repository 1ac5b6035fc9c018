//! Tests of keys and blends against independent computations: today's pair interpolation, the
//! key shapes themselves, closed-form splines, finite-difference velocities and permutations.

use glam::{DVec2, DVec3};

use super::*;
use crate::input::builtin::{find, key_set};
use crate::math::dim::{Plane, Space};
use crate::math::point::Point;
use crate::mesh::shapes::{AnyShapes, Shapes};
use crate::method::interpolate::{Interp, InterpolateOptions, Interpolator, interpolate};

/// max_i |a_i − b_i| over every coordinate.
fn distance<P: Point>(a: &[P], b: &[P]) -> f64 {
    a.iter()
        .zip(b)
        .flat_map(|(p, q)| (0..P::DIM).map(move |c| (p[c] - q[c]).abs()))
        .fold(0.0, f64::max)
}

fn plane_keys(name: &str) -> Shapes<DVec2> {
    match key_set(name) {
        Some(AnyShapes::Plane(s)) => s,
        other => panic!("{name}: {other:?}"),
    }
}

fn space_keys(name: &str) -> Shapes<DVec3> {
    match key_set(name) {
        Some(AnyShapes::Space(s)) => s,
        other => panic!("{name}: {other:?}"),
    }
}

#[test]
fn the_spline_is_a_line_with_two_keys_and_exact_on_quadratics() {
    let line = Spline::new(vec![0.0, 1.0]);
    let values = [0.3f64, 2.5];
    let m = line.tangents(&values);
    for t in [-0.5, 0.0, 0.1, 0.5, 0.77, 1.0, 1.4] {
        assert_eq!(line.value(&values, &m, t), 0.3 + (2.5 - 0.3) * t);
    }
    // Catmull–Rom tangents for non-uniform times are the derivative of any quadratic.
    let times = vec![0.0, 0.3, 1.0, 1.7, 2.0];
    let q = |t: f64| 1.0 - 2.0 * t + 3.0 * t * t;
    let spline = Spline::new(times.clone());
    let values: Vec<f64> = times.iter().map(|&t| q(t)).collect();
    let m = spline.tangents(&values);
    for j in 1..times.len() - 1 {
        assert!(
            (m[j] - (-2.0 + 6.0 * times[j])).abs() < 1e-12,
            "{j}: {}",
            m[j]
        );
    }
    for (j, &t) in times.iter().enumerate() {
        assert!((spline.value(&values, &m, t) - values[j]).abs() < 1e-12);
    }
}

#[test]
fn two_keys_reproduce_pair_interpolation() {
    for interp in [Interp::Polar, Interp::Exp, Interp::Linear] {
        let pair = find("bar-bend-180")
            .and_then(|e| e.pair2())
            .expect("built-in");
        let options = InterpolateOptions {
            interp,
            frames: 7,
            ..InterpolateOptions::default()
        };
        let shapes = Shapes::new(
            None,
            pair.triangles(),
            vec![
                (None, pair.source().to_vec()),
                (None, pair.target().to_vec()),
            ],
        )
        .expect("valid");
        let ours = interpolate_keys(&shapes, &options, &KeyTimes::Even).expect("keys");
        let theirs = interpolate(&pair, &options).expect("pair");
        let mut worst = 0.0f64;
        for (a, b) in ours.trajectory.frames.iter().zip(&theirs.trajectory.frames) {
            assert_eq!(a.t, b.t);
            let d = distance(&a.vertices, &b.vertices);
            assert!(d < 1e-9, "{interp}: frame {} off by {d:e}", a.index);
            worst = worst.max(d);
        }
        eprintln!("{interp}: two keys against the pair, worst {worst:.3e}");
    }
    let pair = find("tube-bend-90")
        .and_then(|e| e.pair3())
        .expect("built-in");
    let options = InterpolateOptions {
        frames: 5,
        ..InterpolateOptions::default()
    };
    let shapes = Shapes::new(
        None,
        pair.triangles(),
        vec![
            (None, pair.source().to_vec()),
            (None, pair.target().to_vec()),
        ],
    )
    .expect("valid");
    let ours = interpolate_keys(&shapes, &options, &KeyTimes::Even).expect("keys");
    let theirs = interpolate(&pair, &options).expect("pair");
    for (a, b) in ours.trajectory.frames.iter().zip(&theirs.trajectory.frames) {
        let d = distance(&a.vertices, &b.vertices);
        assert!(d < 1e-9, "3D frame {} off by {d:e}", a.index);
    }
}

/// The largest vertex speed jump |v(t + ε) − v(t − ε)| at time t of `frame`, by one-sided
/// differences, and the largest speed there.
fn velocity_jump<P: Point>(frame: impl Fn(f64) -> Vec<P>, t: f64, eps: f64) -> (f64, f64) {
    let (before, at, after) = (frame(t - eps), frame(t), frame(t + eps));
    let mut jump = 0.0f64;
    let mut speed = 0.0f64;
    for ((b, a), f) in before.iter().zip(&at).zip(&after) {
        let (vb, va) = ((*a - *b) / eps, (*f - *a) / eps);
        jump = jump.max((va - vb).dot(va - vb).sqrt());
        speed = speed.max(va.dot(va).sqrt());
    }
    (jump, speed)
}

#[test]
fn keyframes_pass_every_key_at_its_time_without_a_velocity_jump() {
    let shapes = plane_keys("bar-keys");
    let times = KeyTimes::Given(vec![0.0, 0.35, 1.0]);
    for interp in [Interp::Polar, Interp::Exp] {
        let options = InterpolateOptions {
            interp,
            ..InterpolateOptions::default()
        };
        let keys = Keys::<Plane>::new(&shapes, &options, &times).expect("keys");
        for (j, &t) in keys.key_times().iter().enumerate() {
            let d = distance(&keys.frame(t), shapes.shape(j));
            assert!(d < 1e-9, "{interp}: key {j} missed by {d:e}");
        }
        // C¹: the one-sided velocities at the inner key agree to O(ε) (the bound: 1% of the
        // largest speed at ε = 1e-5).
        let eps = 1e-5;
        let (jump, speed) = velocity_jump(|t| keys.frame(t), 0.35, eps);
        assert!(
            jump < 1e-2 * speed,
            "{interp}: jump {jump:e}, speed {speed:e}"
        );
        // A naive join of the pair morphs 0 → 1 (over [0, 0.35]) and 1 → 2 (over [0.35, 1])
        // jumps at the join.
        let first =
            Interpolator::<Plane>::new(&shapes.pair(0, 1).expect("pair"), &options).expect("first");
        let second = Interpolator::<Plane>::new(&shapes.pair(1, 2).expect("pair"), &options)
            .expect("second");
        let naive = |t: f64| {
            if t <= 0.35 {
                first.frame(t / 0.35)
            } else {
                second.frame((t - 0.35) / 0.65)
            }
        };
        let (naive_jump, naive_speed) = velocity_jump(naive, 0.35, eps);
        assert!(
            naive_jump > 0.2 * naive_speed,
            "{interp}: the naive join should jump: {naive_jump:e} vs {naive_speed:e}"
        );
        assert!(naive_jump > 20.0 * jump);
        eprintln!(
            "{interp}: spline jump {jump:.3e} (speed {speed:.3e}), naive join {naive_jump:.3e} (speed {naive_speed:.3e})"
        );
    }
}

#[test]
fn a_pose_sequence_of_the_built_in_tube_passes_its_keys_smoothly() {
    let shapes = space_keys("tube-keys");
    let options = InterpolateOptions {
        frames: 9,
        ..InterpolateOptions::default()
    };
    let keys = Keys::<Space>::new(&shapes, &options, &KeyTimes::Even).expect("keys");
    for (j, &t) in keys.key_times().iter().enumerate() {
        let d = distance(&keys.frame(t), shapes.shape(j));
        assert!(d < 1e-8, "key {j} missed by {d:e}");
    }
    let (jump, speed) = velocity_jump(|t| keys.frame(t), 0.5, 1e-5);
    assert!(jump < 1e-2 * speed, "jump {jump:e}, speed {speed:e}");
    let run = interpolate_keys(&shapes, &options, &KeyTimes::Even).expect("run");
    assert!(
        run.trajectory.summary.min_area_ratio > 0.0,
        "no tetrahedron inverts"
    );
    assert_eq!(run.trajectory.frames.len(), 9);
    assert!(distance(&run.trajectory.frames[8].vertices, shapes.shape(2)) < 1e-8);
}

#[test]
fn bad_key_times_and_the_symmetric_error_are_refused() {
    let shapes = plane_keys("bar-keys");
    let options = InterpolateOptions::default();
    for (times, says) in [
        (vec![0.0, 1.0], "2 times given for 3 keys"),
        (vec![0.0, 0.5, 0.5], "increase strictly"),
        (vec![0.0, f64::NAN, 1.0], "not a finite number"),
    ] {
        let e = Keys::<Plane>::new(&shapes, &options, &KeyTimes::Given(times))
            .expect_err("refused")
            .to_string();
        assert!(e.contains("key_times") && e.contains(says), "{e}");
    }
    let symmetric = InterpolateOptions {
        error: crate::method::interpolate::ErrorKind::Symmetric,
        ..options
    };
    assert!(Keys::<Plane>::new(&shapes, &symmetric, &KeyTimes::Even).is_err());
}

#[test]
fn a_blend_with_one_weight_one_returns_that_shape() {
    let shapes = plane_keys("bar-four");
    let blend = Blend::<Plane>::new(&shapes, &InterpolateOptions::default()).expect("blend");
    for i in 0..4 {
        let mut w = vec![0.0; 4];
        w[i] = 1.0;
        let d = distance(&blend.blend(&w).expect("blend"), shapes.shape(i));
        assert!(d < 1e-9, "shape {i} off by {d:e}");
    }
    let shapes = space_keys("tube-keys");
    let blend = Blend::<Space>::new(&shapes, &InterpolateOptions::default()).expect("blend");
    for i in 0..3 {
        let mut w = vec![0.0; 3];
        w[i] = 1.0;
        let d = distance(&blend.blend(&w).expect("blend"), shapes.shape(i));
        assert!(d < 1e-9, "3D shape {i} off by {d:e}");
    }
}

#[test]
fn weights_summing_to_one_over_identical_shapes_return_the_shape() {
    let bar = plane_keys("bar-keys");
    let shape = bar.shape(1).to_vec();
    let same = Shapes::new(
        None,
        bar.triangles(),
        vec![
            (None, shape.clone()),
            (None, shape.clone()),
            (None, shape.clone()),
        ],
    )
    .expect("valid");
    let blend = Blend::<Plane>::new(&same, &InterpolateOptions::default()).expect("blend");
    for w in [
        [0.2, 0.5, 0.3],
        [1.5, -0.7, 0.2],
        [1.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0],
    ] {
        let d = distance(&blend.blend(&w).expect("blend"), &shape);
        assert!(d < 1e-9, "{w:?}: off by {d:e}");
    }
    assert!(
        blend.blend(&[0.5, 0.5, 0.5]).is_err(),
        "weights must sum to 1"
    );
    assert!(blend.blend(&[0.5, 0.5]).is_err(), "one weight per shape");
}

#[test]
fn permuting_the_inputs_with_their_weights_gives_the_same_blend() {
    let shapes = plane_keys("bar-four");
    let weights = [0.4, 0.3, 0.2, 0.1];
    let options = InterpolateOptions::default();
    let reference = Blend::<Plane>::new(&shapes, &options)
        .and_then(|b| b.blend(&weights))
        .expect("blend");
    // The blend is not one of the inputs, nor their vertex average.
    for k in 0..4 {
        assert!(distance(&reference, shapes.shape(k)) > 0.1);
    }
    for order in [[1, 0, 2, 3], [3, 2, 1, 0], [2, 3, 0, 1], [1, 3, 0, 2]] {
        let permuted = shapes.permuted(&order);
        let w: Vec<f64> = order.iter().map(|&k| weights[k]).collect();
        let blend = Blend::<Plane>::new(&permuted, &options).expect("blend");
        let d = distance(&blend.blend(&w).expect("blend"), &reference);
        assert!(d < 1e-9, "{order:?}: off by {d:e}");
    }
    let shapes = space_keys("tube-keys");
    let weights = [0.5, 0.7, -0.2];
    let reference = Blend::<Space>::new(&shapes, &options)
        .and_then(|b| b.blend(&weights))
        .expect("blend");
    for order in [[1, 0, 2], [2, 1, 0], [1, 2, 0]] {
        let permuted = shapes.permuted(&order);
        let w: Vec<f64> = order.iter().map(|&k| weights[k]).collect();
        let blend = Blend::<Space>::new(&permuted, &options).expect("blend");
        let d = distance(&blend.blend(&w).expect("blend"), &reference);
        assert!(d < 1e-9, "3D {order:?}: off by {d:e}");
    }
}

#[test]
fn a_half_blend_of_two_bends_is_the_middle_bend() {
    // Bends by 90° one way and the other: their even blend is (close to) the straight bar,
    // with no triangle inverted, although the vertex average would be the same here; the
    // even blend of straight and 180° is a bend near 90°.
    let shapes = plane_keys("bar-four");
    let blend = Blend::<Plane>::new(&shapes, &InterpolateOptions::default()).expect("blend");
    let middle = blend.blend(&[0.0, 0.5, 0.5, 0.0]).expect("blend");
    let d = distance(&middle, shapes.shape(0));
    assert!(d < 0.05, "±90° half blend off the straight bar by {d}");
    let quarter = blend.blend(&[0.5, 0.0, 0.0, 0.5]).expect("blend");
    let d = distance(&quarter, shapes.shape(1));
    assert!(d < 0.5, "straight/180° half blend off the 90° bend by {d}");
}

#[test]
fn a_half_blend_of_a_mesh_and_its_turned_copy_is_the_half_turn() {
    // A ring-meshed disk has triangles facing every way, so measured against the regular
    // element their rotations fill (−π, π]: the consistency walk must not mix representatives
    // across the shapes (it did, and real SVG blends came out crumpled). Blending the disk
    // with itself turned by 60° about its centre must give it turned by 30°, in closed form.
    let pair = crate::input::builtin::example("disk-twist").expect("a pair");
    let disk = pair.source().to_vec();
    let centre = disk.iter().fold(DVec2::ZERO, |s, p| s + *p) / disk.len() as f64;
    let turn = |p: &DVec2, degrees: f64| {
        centre + DVec2::from_angle(degrees.to_radians()).rotate(*p - centre)
    };
    let turned: Vec<DVec2> = disk.iter().map(|p| turn(p, 60.0)).collect();
    let shapes = Shapes::new(
        None,
        pair.triangles(),
        vec![(None, disk.clone()), (None, turned)],
    )
    .expect("shapes");
    for consistent_rotations in [true, false] {
        let options = InterpolateOptions {
            consistent_rotations,
            ..InterpolateOptions::default()
        };
        let blend = Blend::<Plane>::new(&shapes, &options).expect("blend");
        let half = blend.blend(&[0.5, 0.5]).expect("blend");
        let expected: Vec<DVec2> = disk.iter().map(|p| turn(p, 30.0)).collect();
        let d = distance(&half, &expected);
        assert!(d < 1e-9, "consistency {consistent_rotations}: off by {d:e}");
    }
    // In space: a tube pose and its copy turned by 60° about a slanted axis. Rotation vectors
    // measured against the regular element blend linearly, which is near but not exactly the
    // half turn when the axes differ (conventions §7); what the walk must not do is change
    // the blend where every relative turn is below π: with and without it, the same shape.
    let tube = space_keys("tube-keys");
    let axis = DVec3::new(1.0, 2.0, 0.5).normalize();
    let rotation = glam::DQuat::from_axis_angle(axis, 60f64.to_radians());
    let pose = tube.shape(1).to_vec();
    let turned: Vec<DVec3> = pose.iter().map(|p| rotation * *p).collect();
    let shapes =
        Shapes::new(None, tube.triangles(), vec![(None, pose), (None, turned)]).expect("shapes");
    let half = |consistent_rotations: bool| {
        let options = InterpolateOptions {
            consistent_rotations,
            ..InterpolateOptions::default()
        };
        let blend = Blend::<Space>::new(&shapes, &options).expect("blend");
        blend.blend(&[0.5, 0.5]).expect("blend")
    };
    let d = distance(&half(true), &half(false));
    assert!(d < 1e-9, "3D: the walk moved the blend by {d:e}");
}
