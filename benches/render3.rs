//! One 512×512 frame of a mesh in space: a bent tube of `2 · (rings − 1) · sides` faces
//! (12,500 and 50,000), shaded and sorted back to front, with and without the
//! wireframe; plus the per-run cost of fitting the view.

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use shapemorph::input::builtin::bent_tube;
use shapemorph::render::plane::Style;
use shapemorph::render::space::{Camera, Shading, View, render_frame};

const SIZE: u32 = 512;

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("render3");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(4));
    // (rings, sides): 2 · (rings − 1) · sides faces
    for (rings, sides) in [(126, 50), (251, 100)] {
        let pair = bent_tube(rings, sides, 270.0).expect("a valid tube");
        let faces = pair.triangles().len();
        let frames = [pair.source(), pair.target()];
        let view = View::fit(&Camera::default(), &frames, &[], SIZE, SIZE, 0.05);
        for wireframe in [false, true] {
            let style = Style {
                wireframe,
                ..Style::default()
            };
            let id = format!("{faces}-faces{}", if wireframe { "-wire" } else { "" });
            group.bench_function(BenchmarkId::new("frame", id), |b| {
                b.iter(|| {
                    render_frame(
                        black_box(pair.target()),
                        pair.triangles(),
                        None,
                        None,
                        &view,
                        &style,
                        &Shading::default(),
                    )
                })
            });
        }
        group.bench_function(BenchmarkId::new("fit-view", faces), |b| {
            b.iter(|| {
                View::fit(
                    &Camera::default(),
                    black_box(&frames),
                    &[],
                    SIZE,
                    SIZE,
                    0.05,
                )
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
