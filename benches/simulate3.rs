//! One 3D simulator iteration (energy + gradient + step + Procrustes distance) on bent tubes of
//! about 50,000 faces (25,000 vertices, plus one ghost per face) and two smaller sizes, for the
//! `gd` and `adaptive` steppers.

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use shapemorph::input::builtin::bent_tube;
use shapemorph::math::dim::Space;
use shapemorph::method::simulate::Simulation;
use shapemorph::method::simulate::options::SimulateOptions;
use shapemorph::method::stepper::StepperKind;

fn iteration(c: &mut Criterion) {
    let mut group = c.benchmark_group("simulate3_iteration");
    group
        .sample_size(15)
        .measurement_time(Duration::from_secs(4))
        .warm_up_time(Duration::from_secs(1));
    // rings × sides vertices, 2 (rings − 1) sides faces: ~3,100, ~12,500 and ~50,000 faces.
    for (rings, sides) in [(40usize, 40usize), (80, 80), (160, 160)] {
        let pair = bent_tube(rings, sides, 90.0).expect("tube");
        let n = pair.vertex_count() as u64;
        group.throughput(Throughput::Elements(n));
        for kind in [StepperKind::Gd, StepperKind::Adaptive] {
            // A fixed step small enough for gd to stay stable at every size benched.
            let options = SimulateOptions {
                stepper: kind,
                step: 1e-4,
                max_iters: SimulateOptions::MAX_MAX_ITERS,
                tol: 0.0,
                ..Default::default()
            };
            let mut sim = Simulation::<Space>::new(&pair, &options).expect("valid options");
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
