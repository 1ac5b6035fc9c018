//! The 3D simulator end to end: the bent tubes reach their target with every term and stall
//! with the shape term alone (the 3D version of the report's figure 1), every stepper reports
//! the same figures, runs are deterministic and independent of scale and position.

use glam::DVec3;
use nalgebra::{Matrix3, Vector3};
use shapemorph::input::builtin::{bent_tube, space_example};
use shapemorph::math::dim::Space;
use shapemorph::mesh::pair::Pair3;
use shapemorph::mesh::tetrise::TetMode;
use shapemorph::method::energy::weights::Weights;
use shapemorph::method::simulate::options::SimulateOptions;
use shapemorph::method::simulate::{Run, Simulation, Stop, simulate};
use shapemorph::method::stepper::StepperKind;
use shapemorph::write::output::energy_csv;

fn run(pair: &Pair3, options: &SimulateOptions) -> Run<Space> {
    simulate(pair, options, |_| {}).expect("valid options")
}

fn last(run: &Run<Space>) -> &[DVec3] {
    &run.trajectory.frames.last().expect("frames").vertices
}

fn mean(v: &[DVec3]) -> DVec3 {
    v.iter().fold(DVec3::ZERO, |s, p| s + *p) / v.len() as f64
}

/// The Procrustes distance in conventions §4's normalised units (divided by the RMS radius of `q`),
/// written out here with nalgebra's SVD: R = V diag(1, 1, ±1) Uᵀ for H = Σ x̃ q̃ᵀ = U Σ Vᵀ.
fn procrustes(x: &[DVec3], q: &[DVec3]) -> f64 {
    let (cx, cq) = (mean(x), mean(q));
    let s = (q.iter().map(|p| (*p - cq).length_squared()).sum::<f64>() / q.len() as f64).sqrt();
    let v3 = |p: DVec3| Vector3::new(p.x, p.y, p.z);
    let h: Matrix3<f64> = x
        .iter()
        .zip(q)
        .map(|(a, b)| v3(*a - cx) * v3(*b - cq).transpose())
        .sum();
    let svd = h.svd(true, true);
    let (u, v) = (svd.u.expect("u"), svd.v_t.expect("v").transpose());
    let d = (v * u.transpose()).determinant().signum();
    let r = v * Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, d)) * u.transpose();
    let sum: f64 = x
        .iter()
        .zip(q)
        .map(|(a, b)| (r * v3(*a - cx) - v3(*b - cq)).norm_squared())
        .sum();
    (sum / x.len() as f64).sqrt() / s
}

#[test]
fn tube_reaches_the_target_with_all_terms_and_stalls_with_the_shape_term_alone() {
    let pair = space_example("tube-bend-90").expect("built-in");
    let all = run(
        &pair,
        &SimulateOptions {
            end: shapemorph::method::simulate::End::Relaxed,
            ..SimulateOptions::default()
        },
    );
    let s = &all.trajectory.summary;
    assert!(s.converged, "{s:?}");
    let d = procrustes(last(&all), pair.target());
    assert!(
        d < 1e-3 && (d - s.procrustes).abs() < 1e-9,
        "{d} vs {}",
        s.procrustes
    );
    assert!(s.min_area_ratio > 0.0, "a tetrahedron inverted: {s:?}");

    let alone = run(
        &pair,
        &SimulateOptions {
            weights: Weights::SHAPE_ONLY,
            max_iters: 3000,
            ..Default::default()
        },
    );
    let s = &alone.trajectory.summary;
    assert!(!s.converged);
    assert!(matches!(alone.stop, Stop::Stalled | Stop::IterationLimit));
    // The shape term only ever moves X by an affine map of Q̃: the straight tube stays far.
    let d_alone = procrustes(last(&alone), pair.target());
    let d_start = procrustes(pair.source(), pair.target());
    assert!(
        d_alone > 0.5 * d_start && d_alone > 0.1,
        "{d_alone} vs start {d_start}"
    );
}

#[test]
fn the_270_degree_tube_reaches_its_target_without_inverting() {
    let pair = space_example("tube-bend-270").expect("built-in");
    let r = run(&pair, &SimulateOptions::default());
    let s = &r.trajectory.summary;
    assert!(s.converged, "{s:?}");
    assert!(procrustes(last(&r), pair.target()) < 1e-3);
    assert!(s.min_area_ratio > 0.0, "{s:?}");
}

#[test]
fn face_tetrisation_reaches_the_target_too() {
    let pair = bent_tube(9, 8, 120.0).expect("tube");
    let r = run(
        &pair,
        &SimulateOptions {
            tets: TetMode::Face,
            ..Default::default()
        },
    );
    assert!(r.trajectory.summary.converged, "{:?}", r.trajectory.summary);
    assert!(procrustes(last(&r), pair.target()) < 1e-3);
    assert_eq!(r.trajectory.params["tets"], "face");
}

/// conventions §6: the defaults reach the target on every built-in example, the 3D ones too.
#[test]
fn defaults_reach_the_target_on_every_built_in_3d_example() {
    for name in shapemorph::input::builtin::ALL
        .iter()
        .filter(|e| e.dimension() == 3)
        .map(|e| e.name)
    {
        let pair = shapemorph::input::builtin::space_example(name).expect("built in");
        let r = run(&pair, &SimulateOptions::default());
        let summary = &r.trajectory.summary;
        assert!(summary.converged, "{name}: {summary:?}");
        assert!(
            summary.min_area_ratio > 0.0,
            "{name}: a tetrahedron inverted"
        );
        assert!(procrustes(last(&r), pair.target()) < 1e-3, "{name}");
        // The default stepper ends on Q as placed (not a rigid image of it), flip-free.
        let off = last(&r)
            .iter()
            .zip(pair.target())
            .map(|(a, b)| (*a - *b).length())
            .fold(0.0, f64::max);
        assert!(off < 1e-6, "{name}: the last frame is {off} from Q");
        assert_eq!(summary.flips.frames, 0, "{name}: {:?}", summary.flips);
        assert!(summary.iterations < 400, "{name}: {summary:?}");
    }
}

#[test]
fn every_stepper_reports_the_same_figures() {
    // Fixed-step descent is slow on a tube (its stable step is small): the fixed-step runs stop
    // at the iteration limit, short of the target but well on the way, and report alike.
    let pair = bent_tube(9, 8, 90.0).expect("tube");
    let start = procrustes(pair.source(), pair.target());
    for (stepper, step) in [
        (StepperKind::Adaptive, SimulateOptions::DEFAULT_STEP),
        (StepperKind::Gd, 0.1),
        (StepperKind::Momentum, 0.01),
    ] {
        let options = SimulateOptions {
            stepper,
            step,
            max_iters: 3000,
            frames: 12,
            end: shapemorph::method::simulate::End::Relaxed,
            ..Default::default()
        };
        let r = run(&pair, &options);
        let t = &r.trajectory;
        let s = &t.summary;
        if stepper == StepperKind::Adaptive {
            assert!(s.converged, "{s:?}");
        } else {
            assert_eq!(
                (r.stop, s.iterations),
                (Stop::IterationLimit, 3000),
                "{stepper}"
            );
            assert!(s.procrustes < 0.5 * start, "{stepper}: {s:?} from {start}");
        }
        assert!(s.min_area_ratio > 0.0, "{stepper}: {s:?}");
        assert_eq!(t.frames.len(), 12, "{stepper}");
        // Frame 0 is the source bit for bit, the last frame the last iterate.
        assert_eq!(t.frames[0].vertices, pair.source());
        assert_eq!(t.frames[0].iteration, Some(0));
        assert_eq!(t.frames[11].iteration, Some(s.iterations));
        assert!(t.frames.windows(2).all(|w| w[0].iteration < w[1].iteration));
        for f in &t.frames {
            assert_eq!(
                f.vertices.len(),
                pair.vertex_count(),
                "ghosts are not in frames"
            );
            let e = f.energy.expect("energy");
            let v = e.volume.expect("3D frames have a volume term");
            assert!(
                (e.shape + e.edge + e.area + v + e.centroid - e.total).abs() <= 1e-12 * e.total
            );
        }
        let d = procrustes(last(&r), pair.target());
        assert!(
            (d - s.procrustes).abs() < 1e-9,
            "{stepper}: {d} vs {}",
            s.procrustes
        );
        // One log row per iteration, the last one the summary's.
        assert_eq!(r.log.len(), s.iterations + 1);
        let end = r.log.last().expect("rows");
        assert_eq!(
            (end.iteration, end.procrustes),
            (s.iterations, s.procrustes)
        );
        // energy.csv has the volume column.
        let csv = energy_csv(&r.log);
        let mut lines = csv.lines();
        assert_eq!(
            lines.next(),
            Some("iteration,total,shape,edge,area,volume,centroid,procrustes")
        );
        let first: Vec<f64> = lines
            .next()
            .expect("a row")
            .split(',')
            .map(|c| c.parse().expect("a number"))
            .collect();
        let terms = r.log[0].terms;
        assert_eq!(first[5], terms.volume.expect("volume"));
        assert!((first[2] + first[3] + first[4] + first[5] + first[6] - first[1]).abs() < 1e-12);
    }
}

#[test]
fn runs_are_deterministic() {
    let pair = bent_tube(9, 8, 150.0).expect("tube");
    let options = SimulateOptions::default();
    let (a, b) = (run(&pair, &options), run(&pair, &options));
    assert_eq!(a.trajectory.to_json(), b.trajectory.to_json());
    assert_eq!(a.log, b.log);
}

#[test]
fn thread_count_does_not_change_the_result() {
    // Big enough (2,220 vertices and 4,320 ghosts) that the passes split into parallel chunks.
    let pair = bent_tube(37, 60, 90.0).expect("tube");
    let options = SimulateOptions {
        max_iters: 40,
        ..Default::default()
    };
    let many = run(&pair, &options);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("pool");
    let one = pool.install(|| run(&pair, &options));
    assert_eq!(many.trajectory.to_json(), one.trajectory.to_json());
    assert_eq!(many.log, one.log);
}

#[test]
fn input_scale_and_position_do_not_matter() {
    let pair = bent_tube(9, 8, 90.0).expect("tube");
    let base = run(&pair, &SimulateOptions::default());
    let moved = |p: &[DVec3]| -> Vec<DVec3> {
        p.iter()
            .map(|v| *v * 25.0 + DVec3::new(100.0, -40.0, 7.0))
            .collect()
    };
    let big = Pair3::new(
        None,
        moved(pair.source()),
        moved(pair.target()),
        pair.triangles().to_vec(),
    )
    .expect("valid");
    let scaled = run(&big, &SimulateOptions::default());
    let (a, b) = (&base.trajectory.summary, &scaled.trajectory.summary);
    assert!(a.converged && b.converged);
    assert!((a.iterations as i64 - b.iterations as i64).abs() <= a.iterations as i64 / 20 + 2);
    assert!(procrustes(last(&scaled), big.target()) < 1e-3);
}

#[test]
fn alignment_starts_from_the_best_rigid_image() {
    let pair = bent_tube(9, 8, 90.0).expect("tube");
    let r = glam::DMat3::from_axis_angle(DVec3::new(0.3, -1.0, 0.6).normalize(), 2.4);
    let turned: Vec<DVec3> = pair
        .source()
        .iter()
        .map(|p| r * *p + DVec3::new(5.0, 1.0, -3.0))
        .collect();
    let pair = pair.with_source(turned).expect("valid");
    let aligned = run(
        &pair,
        &SimulateOptions {
            align: true,
            ..Default::default()
        },
    );
    let f0 = &aligned.trajectory.frames[0].vertices;
    // Frame 0 is a rigid image of the source ...
    assert!(procrustes(f0, pair.source()) < 1e-9);
    // ... whose plain RMS distance to Q is the Procrustes distance d(P, Q) (the minimum).
    let rms = (f0
        .iter()
        .zip(pair.target())
        .map(|(a, b)| (*a - *b).length_squared())
        .sum::<f64>()
        / f0.len() as f64)
        .sqrt();
    let s = (pair
        .target()
        .iter()
        .map(|p| (*p - mean(pair.target())).length_squared())
        .sum::<f64>()
        / f0.len() as f64)
        .sqrt();
    assert!((rms / s - procrustes(pair.source(), pair.target())).abs() < 1e-9);
    assert!(aligned.trajectory.summary.converged);
}

#[test]
fn bad_options_name_their_field() {
    let pair = bent_tube(4, 5, 90.0).expect("tube");
    let cases = [
        (
            SimulateOptions {
                weights: Weights {
                    volume: -1.0,
                    ..Default::default()
                },
                ..Default::default()
            },
            "option `weights.volume`:",
        ),
        (
            SimulateOptions {
                weights: Weights {
                    shape: 0.0,
                    edge: 0.0,
                    area: 0.0,
                    volume: 0.0,
                    centroid: 0.0,
                },
                ..Default::default()
            },
            "option `weights.shape`:",
        ),
        (
            SimulateOptions {
                step: f64::NAN,
                ..Default::default()
            },
            "option `step`:",
        ),
        (
            SimulateOptions {
                frames: 1,
                ..Default::default()
            },
            "option `frames`:",
        ),
    ];
    for (options, flag) in cases {
        let err = simulate(&pair, &options, |_| {}).expect_err("bad options");
        assert!(err.is_bad_input(), "{err}");
        assert!(err.to_string().contains(flag), "{err} should name {flag}");
    }
    // The volume term alone is a valid (if odd) energy.
    let only_volume = SimulateOptions {
        weights: Weights {
            shape: 0.0,
            edge: 0.0,
            area: 0.0,
            volume: 1.0,
            centroid: 0.0,
        },
        max_iters: 5,
        ..Default::default()
    };
    assert!(simulate(&pair, &only_volume, |_| {}).is_ok());
}

/// `summary.min_area_ratio` and `summary.flips` come from every iterate: driven step by step
/// here, each iterate's extended state measured against the extended start with the signed
/// volumes written out again. With default weights (the volume term's pass) and with the shape
/// term alone (no volume term: the separate pass), on the 270° tube.
#[test]
fn the_volume_ratio_is_the_minimum_over_every_iterate() {
    let pair = space_example("tube-bend-270").expect("built in");
    let volume = |v: &[DVec3], t: [usize; 4]| {
        (v[t[1]] - v[t[0]]).dot((v[t[2]] - v[t[0]]).cross(v[t[3]] - v[t[0]]))
    };
    let shape_only = Weights {
        shape: 1.0,
        edge: 0.0,
        area: 0.0,
        volume: 0.0,
        centroid: 0.0,
    };
    for (weights, step) in [(Weights::default(), 0.05), (shape_only, 1.0)] {
        let options = SimulateOptions {
            weights,
            stepper: StepperKind::Gd,
            step,
            max_iters: 150,
            frames: 5,
            ..SimulateOptions::default()
        };
        let mut sim = Simulation::<Space>::new(&pair, &options).expect("valid");
        let tets = sim.tetrisation().tets().to_vec();
        let start = sim.tetrisation().extend(pair.source(), pair.triangles());
        let measure = |v: &[DVec3]| {
            tets.iter()
                .map(|&t| volume(v, t) / volume(&start, t))
                .fold(f64::INFINITY, f64::min)
        };
        let mut worst = (0, measure(&start));
        while sim.stop().is_none() {
            sim.step();
            let r = measure(&sim.extended_vertices());
            if r < worst.1 {
                worst = (sim.current().iteration, r);
            }
        }
        let s = run(&pair, &options).trajectory.summary;
        assert!(
            (s.min_area_ratio - worst.1).abs() < 1e-9,
            "{} vs {worst:?}",
            s.min_area_ratio
        );
        assert_eq!(s.flips.worst_at, worst.0);
        assert!(worst.1 > 0.0);
        assert_eq!((s.flips.frames, s.flips.most_elements), (0, 0));
        assert_eq!(s.crossing_frames, None);
    }
}
