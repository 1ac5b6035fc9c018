//! One interpolation frame (local maps + right-hand side + two back-substitutions), `polar` +
//! `frobenius`, on bars of about 16,000 and 250,000 vertices: alone, and amortised over 16
//! frames computed in parallel (as `interpolate` does). The factorisation is done once,
//! outside the timing, and timed separately.

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use rayon::prelude::*;
use shapemorph::input::builtin::bent_bar;
use shapemorph::method::interpolate::{InterpolateOptions, Interpolator};

fn frames(c: &mut Criterion) {
    let mut group = c.benchmark_group("interpolate_frame");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(5))
        .warm_up_time(Duration::from_secs(1));
    // 280 × 56 cells: 16,017 vertices; 1120 × 224: 252,105 vertices.
    for cells in [280u32, 1120] {
        let pair = bent_bar(cells, 300.0).expect("bar");
        let n = pair.vertex_count() as u64;
        let options = InterpolateOptions::default();
        group.bench_with_input(BenchmarkId::new("factor", n), &n, |b, _| {
            b.iter(|| black_box(Interpolator::new(&pair, &options).expect("valid")));
        });
        let interpolator = Interpolator::new(&pair, &options).expect("valid");
        group.throughput(Throughput::Elements(1));
        group.bench_with_input(BenchmarkId::new("one", n), &n, |b, _| {
            b.iter(|| black_box(interpolator.frame(black_box(0.37))));
        });
        group.throughput(Throughput::Elements(16));
        group.bench_with_input(BenchmarkId::new("sixteen_parallel", n), &n, |b, _| {
            b.iter(|| {
                let frames: Vec<_> = (0..16)
                    .into_par_iter()
                    .map(|k| interpolator.frame(k as f64 / 15.0))
                    .collect();
                black_box(frames)
            });
        });
    }
    group.finish();
}

criterion_group!(benches, frames);
criterion_main!(benches);
