//! Speed of `morph prepare` on real SVG pairs at the default 600 vertices: pairs whose parts
//! and holes match one to one against pairs with a change of topology (a part cut in two, a
//! hole that closes into a point), read, matched, sampled and meshed the same way.

use std::hint::black_box;
use std::path::{Path, PathBuf};

use criterion::{Criterion, criterion_group, criterion_main};
use shapemorph::input::prepare::{PrepareOptions, pair_from_svgs};

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/svg")
        .join(name)
}

fn bench(c: &mut Criterion) {
    let options = PrepareOptions::default();
    for (name, a, b) in [
        // One part each, no holes.
        (
            "matched L-C",
            "glyph-noto-sans-L.svg",
            "glyph-noto-sans-C.svg",
        ),
        // One part with one hole each: similar shapes, whose overlay has few crossings.
        ("matched O-D", "glyph-O.svg", "glyph-D.svg"),
        // One part with one hole each, dissimilar: the hole moves from the middle to the top,
        // and the overlay of the two triangulations has as many crossings as O-C's.
        ("matched O-e", "glyph-noto-sans-O.svg", "glyph-e.svg"),
        // 2 → 1 parts: the L is cut in two for the i's stem and dot.
        (
            "parts i-L",
            "glyph-noto-sans-lower-i.svg",
            "glyph-noto-sans-L.svg",
        ),
        // 1 → 0 holes: the O's hole closes into a point inside the C.
        (
            "holes O-C",
            "glyph-noto-sans-O.svg",
            "glyph-noto-sans-C.svg",
        ),
        // 1 → 2 parts and 1 → 0 holes at once: the disc is cut for the two bars, its check
        // closes into a point.
        (
            "parts and holes check-pause",
            "material-check-circle.svg",
            "heroicons-solid-pause.svg",
        ),
    ] {
        let (a, b) = (fixture(a), fixture(b));
        c.bench_function(&format!("prepare {name}"), |bch| {
            bch.iter(|| pair_from_svgs(black_box(&a), black_box(&b), &options).expect("a pair"))
        });
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = bench
}
criterion_main!(benches);
