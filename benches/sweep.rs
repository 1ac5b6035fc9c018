//! A 24-run sweep of the 180° bar against one run of it (issue 5: about 24/cores times one
//! run, not more), and the same sweep on one thread, so the parallel speed-up reads directly.
//!
//! The grid varies only what keeps every run about as long as the default run (adaptive
//! stepper; steps 0.03..0.06 × area weights 0.5, 1, 2 × edge weights 1, 2 = 24 runs), so
//! 24 × one run is the fair sequential cost.

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use shapemorph::input::builtin;
use shapemorph::method::simulate::options::SimulateOptions;
use shapemorph::method::simulate::simulate;
use shapemorph::workflow::sweep::{Axes, Grid, Param, Shard, Shared, run_grid};

fn sweep(c: &mut Criterion) {
    let pair = builtin::example("bar-bend-180").expect("a built-in pair");
    let axes = Axes {
        step: Param::Step.parse("0.03,0.04,0.05,0.06").expect("a list"),
        w_area: Param::WArea.parse("0.5,1,2").expect("a list"),
        w_edge: Param::WEdge.parse("1,2").expect("a list"),
        ..Axes::default()
    };
    let grid = Grid::new(axes, Shared::default()).expect("a valid grid");
    assert_eq!(grid.len(), 24);
    let mut group = c.benchmark_group("sweep_bar_bend_180");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(6))
        .warm_up_time(Duration::from_secs(1));
    group.bench_function("one_run", |b| {
        b.iter(|| black_box(simulate(&pair, &SimulateOptions::default(), |_| {}).expect("runs")))
    });
    for jobs in [1, 2] {
        group.bench_function(format!("24_runs_jobs_{jobs}"), |b| {
            b.iter(|| {
                black_box(run_grid(&pair, &grid, Shard::WHOLE, jobs, &|_, _| {}).expect("runs"))
            })
        });
    }
    group.finish();
}

criterion_group!(benches, sweep);
criterion_main!(benches);
