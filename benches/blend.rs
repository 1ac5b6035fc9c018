//! A blend frame against an interpolation frame on the same ~16k-vertex bar (issue 15): the
//! blend costs the per-triangle blend of N shapes on top of the same global solve.

use criterion::{Criterion, criterion_group, criterion_main};
use shapemorph::input::builtin::bent_bar;
use shapemorph::math::dim::Plane;
use shapemorph::mesh::shapes::Shapes;
use shapemorph::method::blend::Blend;
use shapemorph::method::interpolate::{InterpolateOptions, Interpolator};

fn frames(c: &mut Criterion) {
    // 285 cells along, 57 across: 286 × 58 = 16,588 vertices.
    let pairs: Vec<_> = [90.0, 180.0, 270.0]
        .iter()
        .map(|&d| bent_bar(285, d).expect("valid bar"))
        .collect();
    let first = &pairs[0];
    println!("vertices: {}", first.vertex_count());
    let options = InterpolateOptions::default();
    let interpolator = Interpolator::<Plane>::new(first, &options).expect("interpolator");
    c.bench_function("interpolate frame 16k (polar)", |b| {
        b.iter(|| interpolator.frame(0.37))
    });
    let exp = InterpolateOptions {
        interp: shapemorph::method::interpolate::Interp::Exp,
        ..options.clone()
    };
    let interpolator = Interpolator::<Plane>::new(first, &exp).expect("interpolator");
    c.bench_function("interpolate frame 16k (exp)", |b| {
        b.iter(|| interpolator.frame(0.37))
    });
    let mut poses = vec![(None, first.source().to_vec())];
    poses.extend(pairs.iter().map(|p| (None, p.target().to_vec())));
    let shapes = Shapes::new(None, first.triangles(), poses).expect("shapes");
    let blend = Blend::<Plane>::new(&shapes, &options).expect("blend");
    let weights = [0.4, 0.3, 0.2, 0.1];
    c.bench_function("blend frame 16k (4 shapes)", |b| {
        b.iter(|| blend.blend(&weights).expect("blend"))
    });
    // The per-triangle blend alone: the frame's cost on top of the global solve.
    c.bench_function("blend element maps 16k (4 shapes)", |b| {
        b.iter(|| blend.element_maps(&weights).expect("blend"))
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10);
    targets = frames
}
criterion_main!(benches);
