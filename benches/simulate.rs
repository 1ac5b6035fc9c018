//! One simulator iteration (energy + gradient + step + Procrustes distance) on a bar of about
//! 50,000 vertices, for each stepper; the per-vertex cost at several sizes; the `lbfgs`
//! iteration against its parts (one gradient, one stiffness solve); and whole `lbfgs` runs to
//! convergence at 2,121 and 50,601 vertices.

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use shapemorph::input::builtin::bent_bar;
use shapemorph::math::dim::Plane;
use shapemorph::method::simulate::Simulation;
use shapemorph::method::simulate::options::SimulateOptions;
use shapemorph::method::stepper::StepperKind;

fn iteration(c: &mut Criterion) {
    let mut group = c.benchmark_group("simulate_iteration");
    group
        .sample_size(20)
        .measurement_time(Duration::from_secs(4))
        .warm_up_time(Duration::from_secs(1));
    for cells in [100u32, 250, 500] {
        let pair = bent_bar(cells, 180.0).expect("bar");
        let n = pair.vertex_count() as u64;
        group.throughput(Throughput::Elements(n));
        for kind in [StepperKind::Gd, StepperKind::Adaptive, StepperKind::Lbfgs] {
            // A fixed step small enough for gd to stay stable at every size benched.
            let options = SimulateOptions {
                stepper: kind,
                step: 1e-3,
                max_iters: SimulateOptions::MAX_MAX_ITERS,
                tol: 0.0,
                ..Default::default()
            };
            let mut sim = Simulation::<Plane>::new(&pair, &options).expect("valid options");
            // Steps run on a pool thread, as `simulate` runs them.
            group.bench_with_input(BenchmarkId::new(kind.name(), n), &n, |b, _| {
                b.iter_custom(|iters| {
                    let mut elapsed = Duration::ZERO;
                    rayon::scope(|_| {
                        for _ in 0..iters {
                            // `lbfgs` reaches a stationary point within a few hundred
                            // iterations; start again (untimed) rather than time no-ops.
                            if sim.stop().is_some() {
                                sim = Simulation::<Plane>::new(&pair, &options)
                                    .expect("valid options");
                            }
                            let start = Instant::now();
                            black_box(sim.step());
                            elapsed += start.elapsed();
                        }
                    });
                    elapsed
                });
            });
        }
    }
    group.finish();
}

/// The parts of an `lbfgs` iteration at 50,601 vertices: one energy-and-gradient evaluation and
/// one solve with the factorised stiffness (all coordinates in one pass).
fn parts(c: &mut Criterion) {
    use glam::DVec2;
    use shapemorph::method::energy::{Energy, Weights, stiffness};
    use shapemorph::method::simulate::oriented_on;
    let mut group = c.benchmark_group("lbfgs_parts");
    group
        .sample_size(20)
        .measurement_time(Duration::from_secs(4))
        .warm_up_time(Duration::from_secs(1));
    let pair = bent_bar(500, 180.0).expect("bar");
    let n = pair.vertex_count();
    let scale = pair
        .target()
        .iter()
        .map(|p| p.length_squared())
        .sum::<f64>()
        / n as f64;
    let target: Vec<DVec2> = pair.target().iter().map(|p| *p / scale.sqrt()).collect();
    let triangles = oriented_on(&target, pair.triangles());
    let mut energy = Energy::<Plane>::new(&target, &triangles, Weights::default());
    let x: Vec<DVec2> = pair.source().iter().map(|p| *p / scale.sqrt()).collect();
    let mut grad = vec![DVec2::ZERO; n];
    group.bench_function(BenchmarkId::new("gradient", n), |b| {
        b.iter(|| rayon::scope(|_| black_box(energy.evaluate(&x, Some(&mut grad)))))
    });
    let k = stiffness::plane(&target, &triangles, Weights::default())
        .expect("definite")
        .expect("a stiffness");
    let mut v = grad.clone();
    let mut scratch = Vec::new();
    group.bench_function(BenchmarkId::new("stiffness_solve", n), |b| {
        b.iter(|| {
            v.copy_from_slice(&grad);
            k.solve(&mut v, &mut scratch);
            black_box(&v);
        })
    });
    group.bench_function(BenchmarkId::new("stiffness_factor", n), |b| {
        b.iter(|| black_box(stiffness::plane(&target, &triangles, Weights::default())))
    });
    group.finish();
}

/// Whole runs of the default stepper to convergence (default options: 60 frames, placement).
fn converge(c: &mut Criterion) {
    let mut group = c.benchmark_group("simulate_converge");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(8))
        .warm_up_time(Duration::from_secs(1));
    for cells in [100u32, 500] {
        let pair = bent_bar(cells, 180.0).expect("bar");
        let n = pair.vertex_count();
        group.bench_function(BenchmarkId::new("lbfgs_bar_180", n), |b| {
            b.iter(|| {
                let run = shapemorph::simulate(&pair, &SimulateOptions::default(), |_| {})
                    .expect("a run");
                assert!(run.trajectory.summary.converged);
                black_box(run)
            })
        });
    }
    group.finish();
}

criterion_group!(benches, iteration, parts, converge);
criterion_main!(benches);
