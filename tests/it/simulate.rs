//! Library-level tests of the simulator (conventions §4): the report's finding, convergence on every
//! built-in pair, monotone descent, frame selection, determinism, alignment, resolution, the
//! energy log and option checking. Every expected value is recomputed here from the frames
//! (see `common`), never copied from an earlier run of the code under test.

use crate::common;

use common::{area, close, mean, min_ratio, normalise, procrustes_normalised, rms_distance};
use glam::DVec2;
use shapemorph::input::builtin;
use shapemorph::math::dim::Plane;
use shapemorph::math::procrustes::procrustes_distance;
use shapemorph::method::energy::Energy;
use shapemorph::method::energy::weights::Weights;
use shapemorph::method::simulate::options::SimulateOptions;
use shapemorph::method::simulate::{End, Run, Simulation, Stop, oriented_on, simulate};
use shapemorph::method::stepper::StepperKind;
use shapemorph::record::frames::FrameSpacing;
use shapemorph::{Error, Pair};

fn example(name: &str) -> Pair {
    builtin::example(name).unwrap_or_else(|| panic!("built-in example {name}"))
}

fn run(pair: &Pair, options: &SimulateOptions) -> Run {
    simulate(pair, options, |_| {}).expect("the run starts")
}

/// The options of the legacy frame semantics: the `adaptive` stepper (many iterates), frames
/// picked from the iterates, the last frame the last iterate (`end` relaxed).
fn legacy(options: SimulateOptions) -> SimulateOptions {
    SimulateOptions {
        stepper: StepperKind::Adaptive,
        end: End::Relaxed,
        ..options
    }
}

fn last_vertices(run: &Run) -> &[DVec2] {
    &run.trajectory.frames.last().expect("a frame").vertices
}

/// Every iterate of a run driven step by step through the stepping API, measured here from
/// its vertices in input units: (iteration, smallest area ratio to the start, triangles with
/// a ratio ≤ 0). Iteration 0 is the source itself.
fn every_iterate(pair: &Pair, options: &SimulateOptions) -> Vec<(usize, f64, usize)> {
    let mut sim = Simulation::<Plane>::new(pair, options).expect("valid options");
    let measure = |iteration: usize, v: &[DVec2]| {
        let ratios: Vec<f64> = pair
            .triangles()
            .iter()
            .map(|&t| area(v, t) / area(pair.source(), t))
            .collect();
        (
            iteration,
            ratios.iter().copied().fold(f64::INFINITY, f64::min),
            ratios.iter().filter(|&&r| r <= 0.0).count(),
        )
    };
    let mut states = vec![measure(0, pair.source())];
    while sim.stop().is_none() {
        sim.step();
        states.push(measure(sim.current().iteration, &sim.vertices()));
    }
    states
}

/// The report's finding (figure 1): on the U-bend the shape term alone stops far from the
/// target, while all four terms reach it without flipping a triangle.
#[test]
fn shape_term_alone_stalls_on_the_u_bend_but_all_terms_reach_it() {
    let pair = example("bar-bend-180");

    let alone = run(
        &pair,
        &SimulateOptions {
            weights: Weights::SHAPE_ONLY,
            ..SimulateOptions::default()
        },
    );
    let d_alone = procrustes_normalised(last_vertices(&alone), pair.target());
    assert!(d_alone > 0.1, "shape term alone got to {d_alone}");
    assert!(!alone.trajectory.summary.converged);
    assert_ne!(alone.stop, Stop::Converged);

    let all = run(&pair, &SimulateOptions::default());
    let d_all = procrustes_normalised(last_vertices(&all), pair.target());
    assert!(d_all < 1e-3, "all terms got to {d_all}");
    assert_eq!(all.stop, Stop::Converged);
    assert!(all.trajectory.summary.converged);
    let ratio = min_ratio(pair.source(), last_vertices(&all), pair.triangles());
    assert!(ratio > 0.0, "a triangle of the last frame flipped: {ratio}");
}

/// conventions §6: the defaults reach the target on every built-in example, flipping nothing; the
/// summary's figures agree with ones recomputed from the frames.
#[test]
fn defaults_reach_the_target_on_every_builtin() {
    let options = SimulateOptions::default();
    for name in builtin::ALL
        .iter()
        .filter(|e| e.dimension() == 2)
        .map(|e| e.name)
    {
        let pair = example(name);
        let r = run(&pair, &options);
        let s = &r.trajectory.summary;
        assert_eq!(r.stop, Stop::Converged, "{name}: {s:?}");
        assert!(s.converged, "{name}");
        assert_eq!(s.stop, "converged", "{name}");
        assert!(s.procrustes < options.tol, "{name}: {s:?}");
        // The morph ends on Q as placed, not on a rigid image of it.
        let scale = common::rms_radius(pair.target());
        let off = last_vertices(&r)
            .iter()
            .zip(pair.target())
            .map(|(a, b)| (*a - *b).length())
            .fold(0.0, f64::max);
        assert!(
            off <= 1e-6 * scale,
            "{name}: the last frame is {off} from Q"
        );
        // No iterate flipped a triangle (the line search stops short of every inversion).
        assert_eq!(s.flips.frames, 0, "{name}: {:?}", s.flips);
        let last = min_ratio(pair.source(), last_vertices(&r), pair.triangles());
        assert!(
            last > 0.0,
            "{name}: a triangle of the last frame flipped ({last})"
        );
        // summary.min_area_ratio is the minimum over every iterate and triangle: at most the
        // minimum over the kept frames, and equal to the one recomputed iterate by iterate.
        let over_frames = r
            .trajectory
            .frames
            .iter()
            .map(|f| min_ratio(pair.source(), &f.vertices, pair.triangles()))
            .fold(f64::INFINITY, f64::min);
        assert!(
            s.min_area_ratio <= over_frames + 1e-12,
            "{name}: min_area_ratio {} vs {over_frames} over the kept frames",
            s.min_area_ratio
        );
        let states = every_iterate(&pair, &options);
        assert_eq!(states.len(), s.iterations + 1, "{name}");
        let (at, worst, _) = states
            .iter()
            .copied()
            .fold((0, f64::INFINITY, 0), |a, b| if b.1 < a.1 { b } else { a });
        assert!(
            close(worst, s.min_area_ratio, 1e-12),
            "{name}: min_area_ratio {} vs {worst} over every iterate",
            s.min_area_ratio
        );
        assert_eq!(s.flips.worst_ratio, s.min_area_ratio, "{name}");
        assert_eq!(s.flips.worst_at, at, "{name}");
        // A clean run still reports its flips and crossings, as zeros.
        assert!(states.iter().all(|st| st.2 == 0), "{name}");
        assert_eq!((s.flips.frames, s.flips.most_elements), (0, 0), "{name}");
        assert_eq!(s.crossing_frames, Some(0), "{name}");
        assert!(!s.flipped(), "{name}");
    }
}

/// A run whose early iterates flip triangles that later recover: the disk squashed with a
/// large momentum step. The flips are reported from every iterate — the same whether the run
/// is cut at 100 or 200 iterations, and even when the kept frames miss them.
#[test]
fn transient_flips_are_reported_from_every_iterate() {
    let pair = example("disk-squash");
    let options = |max_iters: usize| SimulateOptions {
        stepper: StepperKind::Momentum,
        step: 0.12,
        momentum: 0.9,
        max_iters,
        frames: 4,
        spacing: FrameSpacing::Iterations,
        ..SimulateOptions::default()
    };
    let mut reports = Vec::new();
    for max_iters in [100, 200] {
        let states = every_iterate(&pair, &options(max_iters));
        let flipped: Vec<_> = states.iter().filter(|s| s.2 > 0).collect();
        // Checked here, independently: an early iterate is inverted, the last ones are not.
        let first = flipped.first().expect("an iterate flips").0;
        assert!(first < 50, "first flip at iteration {first}");
        assert!(
            states.iter().rev().take(20).all(|s| s.1 > 0.0),
            "the end is clean"
        );
        let r = run(&pair, &options(max_iters));
        let s = &r.trajectory.summary;
        // The kept frames are clean: a measure over them alone would say nothing flipped.
        for f in &r.trajectory.frames {
            assert!(min_ratio(pair.source(), &f.vertices, pair.triangles()) > 0.0);
        }
        assert_eq!(s.flips.frames, flipped.len(), "{max_iters}");
        assert_eq!(
            s.flips.most_elements,
            flipped.iter().map(|s| s.2).max().unwrap_or(0)
        );
        let (at, worst, _) = states
            .iter()
            .copied()
            .fold((0, f64::INFINITY, 0), |a, b| if b.1 < a.1 { b } else { a });
        assert!(worst < 0.0);
        assert!(
            close(s.min_area_ratio, worst, 1e-9),
            "{} vs {worst}",
            s.min_area_ratio
        );
        assert_eq!(s.flips.worst_at, at);
        assert!(s.flipped());
        reports.push(s.flips);
    }
    assert_eq!(
        reports[0], reports[1],
        "100 and 200 iterations report alike"
    );
}

/// Gradient descent with a small fixed step never raises the energy, step by step, driven
/// through the stepping API; and it does make progress.
#[test]
fn small_gd_steps_never_raise_the_energy() {
    for name in ["bar-bend-180", "disk-twist", "figure-arm"] {
        let pair = example(name);
        let options = SimulateOptions {
            stepper: StepperKind::Gd,
            step: 0.02,
            max_iters: 400,
            ..SimulateOptions::default()
        };
        let mut sim = Simulation::<Plane>::new(&pair, &options).expect("valid options");
        let start = sim.current().terms.total;
        assert_eq!(sim.current().iteration, 0);
        let mut stop = None;
        for i in 1..=options.max_iters {
            let before = sim.current().terms.total;
            stop = sim.step();
            let now = sim.current();
            assert_eq!(now.iteration, i, "{name}");
            assert!(
                now.terms.total <= before,
                "{name}: energy rose at iteration {i}: {before} -> {}",
                now.terms.total
            );
            if stop.is_some() {
                break;
            }
        }
        let stop = stop.expect("the iteration limit ends the run");
        assert!(!matches!(stop, Stop::Diverged { .. }), "{name}: {stop:?}");
        let (end_iteration, end_terms) = (sim.current().iteration, sim.current().terms);
        assert!(
            end_terms.total < 0.9 * start,
            "{name}: {start} -> {}",
            end_terms.total
        );
        // Once over, stepping does nothing.
        assert_eq!(sim.step(), Some(stop));
        assert_eq!(sim.current().iteration, end_iteration);
        assert_eq!(sim.current().terms, end_terms);
    }
}

/// Frames: the first is iteration 0 and is the source itself, the last is the final iterate,
/// iterations strictly increase, and the requested count is kept.
#[test]
fn frames_start_at_the_source_and_end_at_the_last_iterate() {
    let pair = example("bar-bend-90");
    for frames in [2, 5, 12, 60] {
        let r = run(
            &pair,
            &legacy(SimulateOptions {
                frames,
                ..SimulateOptions::default()
            }),
        );
        let fs = &r.trajectory.frames;
        let n = r.trajectory.summary.iterations;
        assert!(n > 60, "the run is long enough to choose from ({n})");
        assert_eq!(fs.len(), frames);
        assert_eq!(fs[0].iteration, Some(0));
        // (To rounding here; bit-for-bit in `frame_zero_is_the_source_bit_for_bit`.)
        let off = fs[0]
            .vertices
            .iter()
            .zip(pair.source())
            .map(|(a, b)| (*a - *b).length())
            .fold(0.0, f64::max);
        assert!(off < 1e-12, "frame 0 is {off} from the source");
        assert_eq!(fs[frames - 1].iteration, Some(n));
        for (k, f) in fs.iter().enumerate() {
            assert_eq!(f.index, k);
            assert!(f.t.is_none());
        }
        let its: Vec<usize> = fs.iter().map(|f| f.iteration.expect("iteration")).collect();
        assert!(its.windows(2).all(|w| w[0] < w[1]), "{its:?}");
        // The last frame is where the run ended.
        let d = procrustes_normalised(&fs[frames - 1].vertices, pair.target());
        assert!((d - r.trajectory.summary.procrustes).abs() < 1e-9);
    }
}

/// Frame 0 is the source to the bit (conventions §1: V(0) = P, not ≈ P), also on inputs whose
/// coordinates do not survive the round trip (p − c) / s · s + c through normalised units.
#[test]
fn frame_zero_is_the_source_bit_for_bit() {
    for name in builtin::ALL
        .iter()
        .filter(|e| e.dimension() == 2)
        .map(|e| e.name)
    {
        let pair = example(name);
        let r = run(
            &pair,
            &SimulateOptions {
                max_iters: 3,
                frames: 2,
                ..SimulateOptions::default()
            },
        );
        let f0 = &r.trajectory.frames[0].vertices;
        let differ: Vec<usize> = (0..f0.len())
            .filter(|&i| f0[i] != pair.source()[i])
            .collect();
        let worst = differ
            .iter()
            .map(|&i| (f0[i] - pair.source()[i]).abs().max_element())
            .fold(0.0, f64::max);
        assert!(worst < 1e-12, "{name}: frame 0 is {worst} from the source");
        assert!(
            differ.is_empty(),
            "{name}: {} of {} vertices of frame 0 differ from P (by up to {worst:e}), e.g. \
             vertex {}: {:?} vs {:?}",
            differ.len(),
            f0.len(),
            differ[0],
            f0[differ[0]],
            pair.source()[differ[0]]
        );
    }
}

/// `FrameSpacing::Iterations` puts the frames at near-evenly spaced iterations.
#[test]
fn iteration_spacing_is_even() {
    let pair = example("bar-bend-180");
    let frames = 12;
    let r = run(
        &pair,
        &legacy(SimulateOptions {
            frames,
            spacing: FrameSpacing::Iterations,
            ..SimulateOptions::default()
        }),
    );
    let n = r.trajectory.summary.iterations as f64;
    let gap = n / (frames - 1) as f64;
    assert!(gap > 20.0, "the run is long enough to test spacing ({n})");
    for (k, f) in r.trajectory.frames.iter().enumerate() {
        let it = f.iteration.expect("iteration") as f64;
        let ideal = k as f64 * gap;
        assert!(
            (it - ideal).abs() <= 0.25 * gap + 1.0,
            "frame {k} at iteration {it}, ideal {ideal:.1} (gap {gap:.1})"
        );
    }
}

/// The default spacing is even along the path's cumulative RMS vertex displacement (constant
/// apparent speed), measured here from the iterates the observer sees.
#[test]
fn displacement_spacing_is_even() {
    let pair = example("bar-bend-180");
    let frames = 10;
    let mut key = Vec::new();
    let mut seen = Vec::new();
    let mut previous: Option<Vec<DVec2>> = None;
    let r = simulate(
        &pair,
        &legacy(SimulateOptions {
            frames,
            ..SimulateOptions::default()
        }),
        |it| {
            seen.push(it.iteration);
            let x = it.normalised.to_vec();
            let step = previous.as_ref().map_or(0.0, |p| rms_distance(p, &x));
            key.push(key.last().copied().unwrap_or(0.0) + step);
            previous = Some(x);
        },
    )
    .expect("the run starts");
    let n = r.trajectory.summary.iterations;
    // The observer sees every iterate once, in order, the first included.
    assert_eq!(seen, (0..=n).collect::<Vec<_>>());
    let span = key[n];
    let gap = span / (frames - 1) as f64;
    // Descent slows down: evenly spaced iterations would not be evenly spaced here.
    let mid = key[n / 2];
    assert!(
        mid > 0.6 * span,
        "the path is front-loaded ({mid} of {span})"
    );
    for (k, f) in r.trajectory.frames.iter().enumerate() {
        let at = key[f.iteration.expect("iteration")];
        let ideal = k as f64 * gap;
        assert!(
            (at - ideal).abs() <= 0.25 * gap + 1e-9,
            "frame {k} at displacement {at}, ideal {ideal} (gap {gap})"
        );
    }
}

/// Two identical runs give identical trajectories.
#[test]
fn runs_are_deterministic() {
    let pair = example("bar-bend-180");
    let options = SimulateOptions {
        frames: 20,
        ..SimulateOptions::default()
    };
    let a = run(&pair, &options);
    let b = run(&pair, &options);
    assert_eq!(a.trajectory.to_json(), b.trajectory.to_json());
    assert_eq!(a.log, b.log);
}

/// The thread count does not change a single bit, on a mesh large enough (8,241 vertices,
/// 16,000 triangles) for the chunked parallel passes to split.
#[test]
fn thread_count_does_not_change_the_result() {
    let pair = builtin::bent_bar(200, 90.0).expect("a valid bar");
    assert!(pair.vertex_count() > 2 * shapemorph::math::parallel::CHUNK);
    // The default stepper, still on its way at iteration 20.
    let options = SimulateOptions {
        max_iters: 20,
        tol: 0.0,
        frames: 8,
        ..SimulateOptions::default()
    };
    let in_pool = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("a thread pool");
        pool.install(|| {
            assert_eq!(rayon::current_num_threads(), threads);
            run(&pair, &options)
        })
    };
    let default = run(&pair, &options);
    assert_eq!(default.trajectory.summary.iterations, 20);
    let json = default.trajectory.to_json();
    for threads in [1, 3] {
        let other = in_pool(threads);
        assert!(
            other.trajectory.to_json() == json,
            "{threads} thread(s) differ from the default pool"
        );
        assert_eq!(other.log, default.log, "{threads} thread(s)");
    }
}

/// conventions §3: with `align`, frame 0 is a proper rigid image of P whose plain RMS distance to Q
/// is the minimum over rigid motions, i.e. the Procrustes distance d(P, Q).
#[test]
fn alignment_starts_from_the_best_rigid_image() {
    for name in ["bar-bend-90", "figure-arm", "disk-squash"] {
        let pair = example(name);
        let (p, q) = (pair.source(), pair.target());
        let options = SimulateOptions {
            align: true,
            max_iters: 5,
            frames: 2,
            ..SimulateOptions::default()
        };
        let r = run(&pair, &options);
        let f0 = &r.trajectory.frames[0].vertices;
        assert!(procrustes_distance(f0, p) < 1e-9, "{name}: not rigid");
        for &t in pair.triangles() {
            assert!(close(area(f0, t), area(p, t), 1e-9), "{name}: area changed");
        }
        assert!((mean(f0) - mean(q)).length() < 1e-9, "{name}: centroid");
        let best = rms_distance(f0, q);
        let d = procrustes_distance(p, q);
        assert!((best - d).abs() < 1e-9, "{name}: {best} vs d(P, Q) = {d}");
        // Any other rigid motion of frame 0 is farther from Q.
        for angle in [-0.05, -1e-3, 1e-3, 0.05] {
            let turn = DVec2::from_angle(angle);
            let c = mean(f0);
            let other: Vec<DVec2> = f0.iter().map(|v| c + turn.rotate(*v - c)).collect();
            assert!(rms_distance(&other, q) > best, "{name}: turned by {angle}");
        }
        let shifted: Vec<DVec2> = f0.iter().map(|v| *v + DVec2::new(0.01, -0.01)).collect();
        assert!(rms_distance(&shifted, q) > best, "{name}: shifted");
        // Without alignment the run starts from P itself, which is farther.
        assert!(
            rms_distance(p, q) > best + 1e-6,
            "{name}: P already aligned"
        );
    }
}

/// A fixed `gd` step that converges on the coarse bar diverges on a finer one (the stable
/// step depends on the mesh), while the default adaptive stepper converges on the fine bar.
#[test]
fn fixed_step_diverges_on_a_fine_mesh_where_adaptive_converges() {
    let coarse = builtin::bent_bar(20, 90.0).expect("a valid bar");
    let fine = builtin::bent_bar(60, 90.0).expect("a valid bar");
    let gd = SimulateOptions {
        stepper: StepperKind::Gd,
        step: 0.36,
        ..SimulateOptions::default()
    };
    let on_coarse = run(&coarse, &gd);
    assert_eq!(on_coarse.stop, Stop::Converged);
    assert!(procrustes_normalised(last_vertices(&on_coarse), coarse.target()) < gd.tol);

    let on_fine = run(&fine, &gd);
    match on_fine.stop {
        Stop::Diverged { iteration, step } => {
            assert_eq!(step, 0.36);
            assert_eq!(iteration, on_fine.trajectory.summary.iterations);
        }
        other => panic!("gd with step 0.36 on the fine bar: {other:?}"),
    }
    assert_eq!(on_fine.trajectory.summary.stop, "diverged");
    assert!(!on_fine.trajectory.summary.converged);

    let adaptive = run(&fine, &SimulateOptions::default());
    assert_eq!(adaptive.stop, Stop::Converged);
    let d = procrustes_normalised(last_vertices(&adaptive), fine.target());
    assert!(d < 1e-3, "{d}");
    assert!(min_ratio(fine.source(), last_vertices(&adaptive), fine.triangles()) > 0.0);
}

/// The energy log has a row per iteration with `log_every: 1`, and the multiples of N plus
/// the last iteration otherwise; its rows agree with the frames and the summary.
#[test]
fn energy_log_rows() {
    let pair = example("bar-bend-90");
    let every = |log_every: usize| {
        run(
            &pair,
            &legacy(SimulateOptions {
                log_every,
                frames: 12,
                ..SimulateOptions::default()
            }),
        )
    };
    let full = every(1);
    let n = full.trajectory.summary.iterations;
    let its: Vec<usize> = full.log.iter().map(|r| r.iteration).collect();
    assert_eq!(its, (0..=n).collect::<Vec<_>>());
    for row in &full.log {
        let t = row.terms;
        assert!(close(
            t.shape + t.edge + t.area + t.centroid,
            t.total,
            1e-12
        ));
    }
    for f in &full.trajectory.frames {
        let it = f.iteration.expect("iteration");
        assert_eq!(Some(full.log[it].terms), f.energy, "iteration {it}");
    }
    let last = full.log.last().expect("a row");
    assert_eq!(last.procrustes, full.trajectory.summary.procrustes);
    assert!(full.log.windows(2).all(|w| w[1].procrustes.is_finite()));

    assert_ne!(n % 10, 0, "pick a run whose end is not a multiple of 10");
    for log_every in [10, n, n + 5] {
        let r = every(log_every);
        assert_eq!(r.trajectory.summary.iterations, n);
        let want: Vec<usize> = (0..=n).filter(|i| i % log_every == 0 || *i == n).collect();
        let got: Vec<usize> = r.log.iter().map(|r| r.iteration).collect();
        assert_eq!(got, want, "log_every {log_every}");
        for row in &r.log {
            assert_eq!(*row, full.log[row.iteration], "log_every {log_every}");
        }
    }
}

/// Each frame's energy terms equal conventions §4's formulas evaluated here on the frame (normalised
/// by Q's RMS radius), for the default weights and for uneven ones.
#[test]
fn frame_energies_follow_the_spec_formulas() {
    let pair = example("bar-bend-180");
    let q = normalise(pair.target(), pair.target());
    for w in [[1.0, 1.0, 1.0, 1.0], [0.5, 2.0, 3.0, 0.25]] {
        let options = SimulateOptions {
            weights: Weights {
                shape: w[0],
                edge: w[1],
                area: w[2],
                volume: 0.0,
                centroid: w[3],
            },
            frames: 8,
            ..SimulateOptions::default()
        };
        let r = run(&pair, &options);
        for f in &r.trajectory.frames {
            let x = normalise(&f.vertices, pair.target());
            let want = common::spec_energy(&x, &q, pair.triangles(), w);
            let e = f.energy.expect("simulation frames carry energy");
            let got = [e.total, e.shape, e.edge, e.area, e.centroid];
            for (term, (g, w)) in ["total", "shape", "edge", "area", "centroid"]
                .iter()
                .zip(got.iter().zip(want))
            {
                assert!(
                    (g - w).abs() <= 1e-9 * want[0].max(1e-3),
                    "iteration {:?}: {term} {g} vs {w}",
                    f.iteration
                );
            }
        }
    }
}

/// The library's analytic gradient matches central differences of the energy written out
/// from conventions §4 (here, not the library's), at a deformed state away from the target.
#[test]
fn energy_gradient_matches_finite_differences() {
    for name in ["bar-bend-180", "disk-twist"] {
        let pair = example(name);
        let q = normalise(pair.target(), pair.target());
        let triangles = oriented_on(&q, pair.triangles());
        let w = [1.0, 2.0, 0.5, 1.5];
        let weights = Weights {
            shape: w[0],
            edge: w[1],
            area: w[2],
            volume: 0.0,
            centroid: w[3],
        };
        let mut energy = Energy::<Plane>::new(&q, &triangles, weights);
        // The source, normalised, with a deterministic wobble so no term is at a kink.
        let x: Vec<DVec2> = normalise(pair.source(), pair.target())
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let a = i as f64;
                *p + 0.02 * DVec2::new((1.3 * a).sin(), (0.7 * a).cos())
            })
            .collect();
        let mut grad = vec![DVec2::ZERO; x.len()];
        let terms = energy.value_and_gradient(&x, &mut grad);
        let reference = common::spec_energy(&x, &q, &triangles, w);
        assert!(close(terms.total, reference[0], 1e-10), "{name}");
        let scale = grad
            .iter()
            .map(|g| g.abs().max_element())
            .fold(0.0, f64::max);
        assert!(scale > 1e-3, "{name}: a gradient to check");
        let h = 1e-6;
        let mut probe = x.clone();
        for i in 0..x.len() {
            for axis in 0..2 {
                let mut at = |d: f64| {
                    probe[i] = x[i];
                    probe[i][axis] += d;
                    let e = common::spec_energy(&probe, &q, &triangles, w)[0];
                    probe[i] = x[i];
                    e
                };
                let fd = (at(h) - at(-h)) / (2.0 * h);
                let g = grad[i][axis];
                assert!(
                    (g - fd).abs() <= 1e-6 * scale,
                    "{name}: vertex {i} axis {axis}: analytic {g} vs finite difference {fd}"
                );
            }
        }
    }
}

/// conventions §4: energies are evaluated on shapes divided by Q's RMS radius, so scaling and moving
/// the whole pair changes nothing but the units: the same iterations, the same Procrustes
/// distances, and frames that are the scaled frames.
#[test]
fn input_scale_and_position_do_not_matter() {
    let pair = example("figure-arm");
    let options = SimulateOptions {
        frames: 10,
        ..SimulateOptions::default()
    };
    let base = run(&pair, &options);
    for (scale, shift) in [
        (1000.0, DVec2::new(500.0, -300.0)),
        (1e-3, DVec2::new(-2.0, 7.0)),
    ] {
        let map = |v: &[DVec2]| v.iter().map(|p| *p * scale + shift).collect::<Vec<_>>();
        let moved = Pair::new(
            None,
            map(pair.source()),
            map(pair.target()),
            pair.triangles().to_vec(),
        )
        .expect("a scaled pair is valid");
        let r = run(&moved, &options);
        let (a, b) = (&base.trajectory.summary, &r.trajectory.summary);
        assert_eq!(r.stop, Stop::Converged, "scale {scale}");
        assert_eq!(b.iterations, a.iterations, "scale {scale}");
        assert!((a.procrustes - b.procrustes).abs() < 1e-6, "scale {scale}");
        assert_eq!(r.trajectory.frames.len(), base.trajectory.frames.len());
        for (f, g) in base.trajectory.frames.iter().zip(&r.trajectory.frames) {
            assert_eq!(f.iteration, g.iteration);
            let want = map(&f.vertices);
            let err = want
                .iter()
                .zip(&g.vertices)
                .map(|(p, q)| (*p - *q).length())
                .fold(0.0, f64::max);
            assert!(
                err < 1e-9 * scale,
                "scale {scale}: frame {} off by {err}",
                f.index
            );
        }
    }
}

/// conventions §4: triangles are re-oriented so that each is positive on Q, so listing every
/// triangle clockwise instead gives the same run.
#[test]
fn triangle_winding_does_not_matter() {
    let pair = example("disk-twist");
    let flipped = Pair::new(
        pair.name().map(str::to_owned),
        pair.source().to_vec(),
        pair.target().to_vec(),
        pair.triangles()
            .iter()
            .map(|t| [t[0], t[2], t[1]])
            .collect(),
    )
    .expect("valid");
    let options = SimulateOptions {
        frames: 8,
        ..SimulateOptions::default()
    };
    let (a, b) = (run(&pair, &options), run(&flipped, &options));
    assert_eq!(b.stop, Stop::Converged);
    assert_eq!(
        a.trajectory.summary.iterations,
        b.trajectory.summary.iterations
    );
    for (f, g) in a.trajectory.frames.iter().zip(&b.trajectory.frames) {
        assert_eq!(f.iteration, g.iteration);
        let err = common::rms_distance(&f.vertices, &g.vertices);
        assert!(err < 1e-12, "frame {}: {err}", f.index);
    }
    // Ratios are against the source as listed, so they stay positive.
    assert!(b.trajectory.summary.min_area_ratio > 0.0);
    assert!(close(
        a.trajectory.summary.min_area_ratio,
        b.trajectory.summary.min_area_ratio,
        1e-12
    ));
}

/// The momentum stepper also reaches the target and reports the same figures.
#[test]
fn momentum_reaches_the_target() {
    let pair = example("bar-bend-90");
    let r = run(
        &pair,
        &SimulateOptions {
            stepper: StepperKind::Momentum,
            step: 0.01,
            momentum: 0.9,
            frames: 6,
            end: End::Relaxed,
            ..SimulateOptions::default()
        },
    );
    assert_eq!(r.stop, Stop::Converged);
    let d = procrustes_normalised(last_vertices(&r), pair.target());
    assert!(
        d < 1e-3 && (d - r.trajectory.summary.procrustes).abs() < 1e-9,
        "{d}"
    );
    assert_eq!(r.log.len(), r.trajectory.summary.iterations + 1);
}

/// Invalid options are refused with `Error::Option` naming the option field.
#[test]
fn bad_options_name_their_flag() {
    let pair = example("bar-bend-90");
    let base = SimulateOptions::default();
    let weights = |f: fn(&mut Weights)| {
        let mut o = base.clone();
        f(&mut o.weights);
        o
    };
    let cases: Vec<(SimulateOptions, &str)> = vec![
        (weights(|w| w.shape = -1.0), "weights.shape"),
        (weights(|w| w.edge = -0.5), "weights.edge"),
        (weights(|w| w.area = -1e-9), "weights.area"),
        (weights(|w| w.centroid = -2.0), "weights.centroid"),
        (weights(|w| w.edge = f64::NAN), "weights.edge"),
        (weights(|w| w.area = f64::INFINITY), "weights.area"),
        (
            SimulateOptions {
                frames: 0,
                ..base.clone()
            },
            "frames",
        ),
        (
            SimulateOptions {
                frames: 1,
                ..base.clone()
            },
            "frames",
        ),
        (
            SimulateOptions {
                step: 0.0,
                ..base.clone()
            },
            "step",
        ),
        (
            SimulateOptions {
                step: -0.1,
                ..base.clone()
            },
            "step",
        ),
        (
            SimulateOptions {
                step: f64::NAN,
                ..base.clone()
            },
            "step",
        ),
        (
            SimulateOptions {
                momentum: 1.0,
                ..base.clone()
            },
            "momentum",
        ),
        (
            SimulateOptions {
                momentum: 1.5,
                ..base.clone()
            },
            "momentum",
        ),
        (
            SimulateOptions {
                momentum: -0.1,
                ..base.clone()
            },
            "momentum",
        ),
        (
            SimulateOptions {
                tol: -1.0,
                ..base.clone()
            },
            "tol",
        ),
        (
            SimulateOptions {
                log_every: 0,
                ..base.clone()
            },
            "log_every",
        ),
    ];
    for (options, flag) in cases {
        let what = format!("{options:?}");
        match simulate(&pair, &options, |_| panic!("no iterate for bad options")) {
            Err(Error::Option { option, reason }) => {
                assert_eq!(option, flag, "{what}");
                assert!(!reason.is_empty());
            }
            Err(other) => panic!("{flag}: wrong error {other}"),
            Ok(_) => panic!("{flag}: accepted {what}"),
        }
        assert!(
            matches!(Simulation::<Plane>::new(&pair, &options), Err(Error::Option { option, .. }) if option == flag),
            "Simulation::new, {flag}"
        );
    }
    // The boundary values themselves are fine.
    let ok = SimulateOptions {
        momentum: 0.0,
        frames: 2,
        tol: 0.0,
        max_iters: 1,
        weights: Weights::SHAPE_ONLY,
        ..base
    };
    assert!(simulate(&pair, &ok, |_| {}).is_ok());
}

/// The energy-term registry agrees with what a run writes and what a sweep varies: every term
/// of a dimension has its `energy.csv` column holding its value (and no other term has one),
/// its weight is checked under its option field, it is a key of a frame's energy in
/// `trajectory.json`, and every plane weight is a sweep axis with the registry's column and
/// default.
#[test]
fn the_term_registry_matches_the_files_the_checks_and_the_sweep() {
    use shapemorph::math::dim::{Dim, Space};
    use shapemorph::method::energy::TERMS;
    use shapemorph::record::log::LogRow;
    use shapemorph::workflow::sweep::Param;
    use shapemorph::write::output::energy_csv;

    /// The columns of `energy.csv` and its rows parsed back.
    fn csv(log: &[LogRow]) -> (Vec<String>, Vec<Vec<f64>>) {
        let text = energy_csv(log);
        let mut lines = text.lines();
        let header = lines.next().expect("a header");
        let rows = lines
            .map(|l| l.split(',').map(|v| v.parse().expect("a number")).collect())
            .collect();
        (header.split(',').map(str::to_owned).collect(), rows)
    }

    fn check<D: Dim>(log: &[LogRow], json: &str, options: &SimulateOptions) {
        let (header, rows) = csv(log);
        assert_eq!(rows.len(), log.len());
        for t in TERMS {
            let at = header.iter().position(|c| c == t.column);
            if !t.applies_in(D::DIM) {
                assert_eq!(
                    at,
                    None,
                    "{}: {} is not a {} term",
                    t.name,
                    t.column,
                    D::NAME
                );
                continue;
            }
            let at = at.unwrap_or_else(|| panic!("{} has no column in {header:?}", t.name));
            for (row, r) in rows.iter().zip(log) {
                let want = (t.value)(&r.terms).expect("a value where the term applies");
                assert_eq!(row[at], want, "{} at iteration {}", t.name, r.iteration);
            }
            assert!(
                json.contains(&format!("\"{}\":", t.name)),
                "{}: not in trajectory.json",
                t.name
            );
            // A bad weight is refused under the registry's field.
            let mut bad = options.clone();
            *(t.weight_mut)(&mut bad.weights) = -1.0;
            match bad.validate_in::<D>() {
                Err(Error::Option { option, .. }) => assert_eq!(option, t.field),
                other => panic!("{}: {other:?}", t.name),
            }
        }
        // The columns are the iteration, the total, the terms in the registry's order and the
        // Procrustes distance.
        let terms: Vec<&str> = TERMS
            .iter()
            .filter(|t| t.applies_in(D::DIM))
            .map(|t| t.column)
            .collect();
        let mut want = vec!["iteration", "total"];
        want.extend(terms);
        want.push("procrustes");
        assert_eq!(header, want);
    }

    let options = SimulateOptions {
        max_iters: 20,
        frames: 3,
        ..SimulateOptions::default()
    };
    let plane = simulate(&example("bar-bend-90"), &options, |_| {}).expect("a run");
    check::<Plane>(&plane.log, &plane.trajectory.to_json(), &options);
    let tube = shapemorph::input::builtin::space_example("tube-bend-90").expect("built in");
    let space = simulate(&tube, &options, |_| {}).expect("a run");
    check::<Space>(&space.log, &space.trajectory.to_json(), &options);

    // Every plane weight is a sweep axis named by the registry.
    for t in TERMS.iter().filter(|t| t.applies_in(2)) {
        let p = Param::ALL
            .into_iter()
            .find(|p| p.term().is_some_and(|pt| pt.name == t.name))
            .unwrap_or_else(|| panic!("{} is not a sweep axis", t.name));
        assert_eq!(
            (p.column(), p.short(), p.field()),
            (t.sweep_column, t.sweep_short, t.field)
        );
        assert_eq!(p.default_value(), (t.weight)(&Weights::default()));
        assert_eq!(p.default_value(), t.default);
    }
}

/// The default stepper's iteration count does not grow with the resolution (issue 13): the
/// 180° and 300° bars at 105, 369 and 2,121 vertices converge within 40 iterations each, the
/// largest count at most 1.5 times the smallest.
#[test]
fn lbfgs_converges_in_a_flat_number_of_iterations() {
    for degrees in [180.0, 300.0] {
        let counts: Vec<usize> = [20, 40, 100]
            .iter()
            .map(|&cells| {
                let pair = builtin::bent_bar(cells, degrees).expect("a bar");
                let r = run(&pair, &SimulateOptions::default());
                let s = &r.trajectory.summary;
                assert_eq!(r.stop, Stop::Converged, "{cells} cells, {degrees}°: {s:?}");
                assert_eq!(
                    s.flips.frames, 0,
                    "{cells} cells, {degrees}°: {:?}",
                    s.flips
                );
                s.iterations
            })
            .collect();
        let (lo, hi) = (
            *counts.iter().min().expect("counts"),
            *counts.iter().max().expect("counts"),
        );
        assert!(hi <= 40, "{degrees}°: {counts:?}");
        assert!(hi as f64 <= 1.5 * lo as f64, "{degrees}°: {counts:?}");
    }
}

/// A pure rotation (square-rotate-150: Q is P turned by 150°) is already converged at the
/// start; ending on the target turns it rigidly, frame k by 150°·k/(F − 1), every frame
/// congruent to P.
#[test]
fn a_pure_rotation_turns_rigidly() {
    let pair = example("square-rotate-150");
    let frames = 7;
    let r = run(
        &pair,
        &SimulateOptions {
            frames,
            ..SimulateOptions::default()
        },
    );
    assert_eq!(r.trajectory.summary.iterations, 0);
    let fs = &r.trajectory.frames;
    assert_eq!(fs.len(), frames);
    let p = pair.source();
    let cp = mean(p);
    for (k, f) in fs.iter().enumerate() {
        let v = &f.vertices;
        // Congruent: every distance from the centroid and between neighbours is kept.
        let cv = mean(v);
        for (a, b) in v.iter().zip(p) {
            assert!(
                ((*a - cv).length() - (*b - cp).length()).abs() < 1e-9,
                "frame {k}"
            );
        }
        // Turned by the fraction of 150°: the angle of vertex 0 about the centroid.
        let angle = |x: DVec2| x.y.atan2(x.x);
        let mut turned = angle(v[0] - cv) - angle(p[0] - cp);
        turned = (turned + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
            - std::f64::consts::PI;
        let want = 150f64.to_radians() * k as f64 / (frames - 1) as f64;
        let want =
            (want + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
        assert!(
            (turned - want).abs() < 1e-9,
            "frame {k}: {turned} vs {want}"
        );
    }
    for (a, b) in fs[frames - 1].vertices.iter().zip(pair.target()) {
        assert!((*a - *b).length() < 1e-9, "the last frame is Q");
    }
    // --end relaxed keeps the old behaviour: every frame is P.
    let relaxed = run(
        &pair,
        &SimulateOptions {
            frames,
            end: End::Relaxed,
            ..SimulateOptions::default()
        },
    );
    assert!(relaxed.trajectory.frames.iter().all(|f| f.vertices == p));
}

/// A run whose energy freezes short of the target (a huge area weight drowns the other terms in
/// the energy's rounding) is reported as stalled by the stall window within 200 iterations of
/// the freeze, with the reason in the summary.
#[test]
fn a_frozen_run_is_stalled_within_its_window() {
    let pair = example("bar-bend-90");
    let options = SimulateOptions {
        weights: Weights {
            area: 1e16,
            ..Weights::default()
        },
        ..SimulateOptions::default()
    };
    let r = run(&pair, &options);
    assert_eq!(r.stop, Stop::Stalled, "{:?}", r.trajectory.summary);
    let reason = r.trajectory.summary.reason.as_deref().expect("a reason");
    assert!(reason.contains("energy stopped changing"), "{reason}");
    // The freeze: the first iteration from which the energy falls by less than 1e-10 of itself
    // over the rest of the run.
    let last = r.log.last().expect("rows").terms.total;
    let frozen_at = r
        .log
        .iter()
        .find(|row| row.terms.total - last <= 1e-10 * last)
        .expect("a row")
        .iteration;
    let stopped = r.trajectory.summary.iterations;
    assert!(
        stopped - frozen_at <= shapemorph::method::simulate::STALL_WINDOW + 1,
        "froze at {frozen_at}, stalled at {stopped}"
    );
    assert!(r.trajectory.summary.procrustes > options.tol);
}

/// With the default stepper, consecutive frames are evenly spaced along the path: each lies on
/// the segment between two iterates, at an RMS distance from the previous frame of at most the
/// spacing (exactly it within one segment).
#[test]
fn lbfgs_frames_move_evenly_along_the_path() {
    let pair = example("bar-bend-180");
    let frames = 40;
    let mut key = vec![0.0];
    let mut previous: Option<Vec<DVec2>> = None;
    let r = simulate(
        &pair,
        &SimulateOptions {
            frames,
            end: End::Relaxed,
            ..SimulateOptions::default()
        },
        |it| {
            let x = it.normalised.to_vec();
            if let Some(p) = &previous {
                let step = rms_distance(p, &x);
                key.push(key.last().copied().unwrap_or(0.0) + step);
            }
            previous = Some(x);
        },
    )
    .expect("the run starts");
    assert!(
        r.trajectory.summary.iterations < frames,
        "fewer iterates than frames"
    );
    let fs = &r.trajectory.frames;
    assert_eq!(fs.len(), frames);
    let gap = key.last().copied().unwrap_or(0.0) / (frames - 1) as f64;
    let normalised: Vec<Vec<DVec2>> = fs
        .iter()
        .map(|f| normalise(&f.vertices, pair.target()))
        .collect();
    let mut exact = 0;
    for w in normalised.windows(2) {
        let d = rms_distance(&w[0], &w[1]);
        assert!(d <= gap * (1.0 + 1e-9), "{d} vs {gap}");
        exact += usize::from((d - gap).abs() < 1e-9 * gap.max(1e-12));
    }
    assert!(
        exact >= (frames - 1) / 2,
        "{exact} of {} gaps exact",
        frames - 1
    );
    // Every frame is a flip-free state.
    for f in fs {
        assert!(min_ratio(pair.source(), &f.vertices, pair.triangles()) > 0.0);
    }
}

/// Real glyphs (DejaVu Sans L and 7, tests/fixtures/svg): one descent is blocked by a triangle
/// that collapses on the way (the 7's stroke turns the L's foot over), and says so; chasing the
/// polar interpolation in 4 stages reaches the 7 without inverting anything, and ends on it.
#[test]
fn chasing_the_interpolated_path_passes_where_one_descent_is_blocked() {
    let dir = common::fresh_dir("simulate-chase");
    let fixtures = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/svg");
    let (l, seven) = (fixtures.join("glyph-L.svg"), fixtures.join("glyph-7.svg"));
    let summary = |extra: &[&str]| -> serde_json::Value {
        let mut args = vec![
            "simulate",
            "--source",
            l.to_str().expect("utf-8"),
            "--target",
            seven.to_str().expect("utf-8"),
            "--no-write",
        ];
        args.extend_from_slice(extra);
        let o = common::morph(&dir, &args);
        assert_eq!(
            o.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        serde_json::from_slice(&o.stdout).expect("a JSON summary")
    };
    let one = summary(&[]);
    assert_eq!(one["stop"], "stalled", "{one}");
    let reason = one["reason"].as_str().expect("a reason");
    assert!(reason.contains("turn an element over"), "{reason}");
    assert_eq!(one["flips"]["frames"], 0, "{one}");
    let chased = summary(&["--chase", "4"]);
    assert_eq!(chased["stop"], "converged", "{chased}");
    assert_eq!(chased["flips"]["frames"], 0, "{chased}");
    assert!(chased["min_area_ratio"].as_f64().expect("a ratio") > 0.0);
    common::remove_dir(&dir);
}

/// The library's chase on a built-in pair: the frames are evenly spaced along the joined path,
/// the run ends on Q, and the stages' logs join into one increasing log.
#[test]
fn a_chased_run_is_one_path_ending_on_the_target() {
    let pair = example("bar-bend-300");
    let options = SimulateOptions {
        frames: 20,
        chase: Some(shapemorph::method::simulate::Chase {
            stages: 3,
            interp: shapemorph::method::interpolate::Interp::Polar,
        }),
        ..SimulateOptions::default()
    };
    let mut seen = Vec::new();
    let r = simulate(&pair, &options, |it| seen.push(it.iteration)).expect("a run");
    assert_eq!(r.stop, Stop::Converged);
    let s = &r.trajectory.summary;
    assert_eq!(s.flips.frames, 0);
    assert_eq!(r.trajectory.frames.len(), 20);
    // Every iterate once, in order, over all stages; the log likewise.
    assert_eq!(seen, (0..=s.iterations).collect::<Vec<_>>());
    let logged: Vec<usize> = r.log.iter().map(|row| row.iteration).collect();
    assert_eq!(logged, (0..=s.iterations).collect::<Vec<_>>());
    for (a, b) in r.trajectory.frames[19].vertices.iter().zip(pair.target()) {
        assert!((*a - *b).length() < 1e-9);
    }
    for (a, b) in r.trajectory.frames[0].vertices.iter().zip(pair.source()) {
        assert!((*a - *b).length() < 1e-12);
    }
    // Zero stages are refused, naming the option.
    let bad = SimulateOptions {
        chase: Some(shapemorph::method::simulate::Chase {
            stages: 0,
            interp: shapemorph::method::interpolate::Interp::Polar,
        }),
        ..SimulateOptions::default()
    };
    let e = simulate(&pair, &bad, |_| {}).expect_err("refused");
    assert!(e.to_string().contains("`chase`"), "{e}");
}
