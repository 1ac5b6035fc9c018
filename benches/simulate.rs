//! One simulator iteration (energy + gradient + step + Procrustes distance) on a bar of about
//! 50,000 vertices, for each stepper; and the per-vertex cost at several sizes.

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
        for kind in [StepperKind::Gd, StepperKind::Adaptive] {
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
                        let start = Instant::now();
                        for _ in 0..iters {
                            black_box(sim.step());
                        }
                        elapsed = start.elapsed();
                    });
                    elapsed
                });
            });
        }
    }
    group.finish();
}

criterion_group!(benches, iteration);
criterion_main!(benches);
