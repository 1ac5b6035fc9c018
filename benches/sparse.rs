//! Sparse Cholesky of grid Laplacians (+ a tiny diagonal shift) of about 16,000 and 250,000
//! unknowns: the one-off factorisation, and the per-frame solve of two right-hand sides (the x
//! and y coordinates), against two single solves and against the per-call scratch allocation.

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use shapemorph::math::sparse::{SparseCholesky, grid_laplacian};

/// Grid sides: 127² = 16,129 and 500² = 250,000 unknowns.
const SIDES: [usize; 2] = [127, 500];
/// Small enough to leave the Laplacian nearly singular, large enough to make it definite.
const SHIFT: f64 = 1e-6;

/// A smooth-ish deterministic right-hand side.
fn rhs(n: usize, phase: f64) -> Vec<f64> {
    (0..n).map(|i| (i as f64 * 0.01 + phase).sin()).collect()
}

fn factor(c: &mut Criterion) {
    let mut group = c.benchmark_group("sparse_factor");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(10));
    for side in SIDES {
        let n = side * side;
        let triplets = grid_laplacian(side, side, SHIFT);
        group.bench_with_input(BenchmarkId::from_parameter(n), &triplets, |b, t| {
            b.iter(|| SparseCholesky::factor(n, black_box(t)).expect("SPD"))
        });
    }
    group.finish();
}

fn solve(c: &mut Criterion) {
    let mut group = c.benchmark_group("sparse_solve");
    group
        .sample_size(20)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(5));
    for side in SIDES {
        let n = side * side;
        let factor = SparseCholesky::factor(n, &grid_laplacian(side, side, SHIFT)).expect("SPD");
        let (bx, by) = (rhs(n, 0.0), rhs(n, 1.0));
        let (mut x, mut y) = (bx.clone(), by.clone());
        group.bench_function(BenchmarkId::new("solve2", n), |b| {
            b.iter(|| {
                x.copy_from_slice(&bx);
                y.copy_from_slice(&by);
                factor.solve2_in_place(black_box(&mut x), black_box(&mut y));
            })
        });
        group.bench_function(BenchmarkId::new("solve_x2", n), |b| {
            b.iter(|| {
                x.copy_from_slice(&bx);
                y.copy_from_slice(&by);
                factor.solve_in_place(black_box(&mut x));
                factor.solve_in_place(black_box(&mut y));
            })
        });
        // What solve2 allocates per call (its n×2 permuted block), for scale.
        group.bench_function(BenchmarkId::new("alloc_2n", n), |b| {
            b.iter(|| black_box(vec![0.0_f64; 2 * n]))
        });
    }
    group.finish();
}

criterion_group!(benches, factor, solve);
criterion_main!(benches);
