//! One 3D interpolation frame (local maps + right-hand sides + three back-substitutions),
//! `polar` + `frobenius`, on the 270° bent tube: the built-in `tube-bend-270` (576 faces) and about 3,000, 12,000 and
//! 50,000 faces, for
//! face and edge tetrisation: alone, and amortised over 16 frames computed in parallel (as
//! `interpolate` does in space). The factorisation (tetrisation, local maps, the walk and the sparse
//! Cholesky of K, i.e. `Interpolator::new`) is timed separately.

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use rayon::prelude::*;
use shapemorph::input::builtin::bent_tube;
use shapemorph::mesh::tetrise::TetMode;
use shapemorph::method::interpolate::{InterpolateOptions, Interpolator};

fn frames(c: &mut Criterion) {
    let mut group = c.benchmark_group("interpolate3_frame");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(4))
        .warm_up_time(Duration::from_secs(1));
    // rings × sides vertices, 2 (rings − 1) sides faces: 576, 3,024, 12,400 and 49,800 faces.
    for (rings, sides) in [(25usize, 12usize), (64, 24), (125, 50), (250, 100)] {
        let pair = bent_tube(rings, sides, 270.0).expect("tube");
        let faces = pair.triangles().len();
        for tets in [TetMode::Face, TetMode::Edge] {
            let options = InterpolateOptions {
                tets,
                ..InterpolateOptions::default()
            };
            let id = |what: &str| BenchmarkId::new(format!("{what}_{tets}"), faces);
            group.throughput(Throughput::Elements(1));
            group.bench_function(id("factor"), |b| {
                b.iter(|| black_box(Interpolator::new(&pair, &options).expect("valid")));
            });
            let interpolator = Interpolator::new(&pair, &options).expect("valid");
            group.bench_function(id("one"), |b| {
                b.iter(|| black_box(interpolator.frame(black_box(0.37))));
            });
            group.throughput(Throughput::Elements(16));
            group.bench_function(id("sixteen_parallel"), |b| {
                b.iter(|| {
                    let frames: Vec<_> = (0..16)
                        .into_par_iter()
                        .map(|k| interpolator.frame(k as f64 / 15.0))
                        .collect();
                    black_box(frames)
                });
            });
        }
    }
    group.finish();
}

criterion_group!(benches, frames);
criterion_main!(benches);
