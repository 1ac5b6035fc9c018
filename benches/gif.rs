//! Rendering and GIF encoding of a 60-frame, 512×512 trajectory of a bar sheared and bent
//! progressively (the case: NeuQuant took 11 s; the target is well under a second).

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use glam::DVec2;
use shapemorph::Triangle;
use shapemorph::mesh::topology::boundary_edges;
use shapemorph::render::animation::encode_gif;
use shapemorph::render::plane::{Overlay, Style, Viewport, render_frames};

const FRAMES: usize = 60;
const SIZE: u32 = 512;
const COLS: usize = 20;
const ROWS: usize = 4;

/// A `COLS × ROWS` grid of unit squares, two triangles each.
fn bar() -> (Vec<DVec2>, Vec<Triangle>) {
    let id = |i: usize, j: usize| j * (COLS + 1) + i;
    let vertices = (0..=ROWS)
        .flat_map(|j| (0..=COLS).map(move |i| DVec2::new(i as f64, j as f64)))
        .collect();
    let triangles = (0..ROWS)
        .flat_map(|j| {
            (0..COLS).flat_map(move |i| {
                [
                    [id(i, j), id(i + 1, j), id(i + 1, j + 1)],
                    [id(i, j), id(i + 1, j + 1), id(i, j + 1)],
                ]
            })
        })
        .collect();
    (vertices, triangles)
}

/// Frame `k`: shear x by y and bend y by x, both growing with `k`.
fn frame(rest: &[DVec2], k: usize) -> Vec<DVec2> {
    let t = k as f64 / (FRAMES - 1) as f64;
    rest.iter()
        .map(|p| {
            let u = p.x / COLS as f64;
            DVec2::new(
                p.x + 3.0 * t * p.y,
                p.y + 6.0 * t * (std::f64::consts::PI * u).sin(),
            )
        })
        .collect()
}

fn benches(c: &mut Criterion) {
    let (rest, triangles) = bar();
    let frames: Vec<Vec<DVec2>> = (0..FRAMES).map(|k| frame(&rest, k)).collect();
    let refs: Vec<&[DVec2]> = frames.iter().map(Vec::as_slice).collect();
    let style = Style::default();
    let target = &frames[FRAMES - 1];
    let outline = boundary_edges(&triangles);
    let overlay = Overlay {
        vertices: target,
        edges: &outline,
    };
    let viewport = Viewport::for_frames(&refs, &[], SIZE, SIZE, style.margin);

    let mut group = c.benchmark_group("gif_60x512");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3));
    group.bench_function("render_frames", |b| {
        b.iter(|| {
            render_frames(
                black_box(&refs),
                &triangles,
                Some(&overlay),
                &viewport,
                &style,
            )
        })
    });
    let pixmaps = render_frames(&refs, &triangles, Some(&overlay), &viewport, &style);
    // the size beside the time: delta frames (docs/formats.md) trade neither for the other
    let bytes = encode_gif(&pixmaps, 4, true).expect("encodes");
    eprintln!("gif_60x512: {} bytes", bytes.len());
    group.bench_function("encode_gif", |b| {
        b.iter(|| encode_gif(black_box(&pixmaps), 4, true).expect("encodes"))
    });
    group.finish();
}

criterion_group!(gif, benches);
criterion_main!(gif);
