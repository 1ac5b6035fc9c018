//! Speed of compatible meshing on two ~500-point outlines improved to 2000 vertices: the
//! real initial mesh of the overlay stage (heart ↔ star, O ↔ D with a hole), the whole
//! pipeline (overlay + improve), and a deliberately poor synthetic input (a fan from one
//! Steiner vertex refined by random valid splits into ~3400 vertices with thin triangles).

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

/// The library's mesh module under the path the shared test kit expects (`crate::input::meshing`).
mod input {
    pub mod meshing {
        pub use shapemorph::input::meshing::*;
    }
}
#[allow(dead_code)]
#[path = "../src/input/meshing/testkit.rs"]
mod testkit;

use shapemorph::input::meshing::improve::{ImproveOptions, improve};
use testkit::*;

fn initial(a: &str, b: &str, n: usize, steps: usize) -> input::meshing::CompatibleMesh {
    let ra = resample(&outer_ccw(a), n);
    let rb = resample(&outer_ccw(b), n);
    let ca = kernel_point(&ra).expect("star-shaped");
    let cb = kernel_point(&rb).expect("star-shaped");
    let mut m = star_fan(&ra, ca, &rb, cb);
    refine_random(&mut m, &mut Rng(n as u64 * 7919 + steps as u64), steps);
    m
}

fn overlay_mesh(
    a: &str,
    b: &str,
    n: usize,
) -> (
    input::meshing::Region,
    input::meshing::Region,
    input::meshing::CompatibleMesh,
) {
    let (ra, rb) = region_pair(a, b, n, n / 2);
    let m = shapemorph::input::meshing::initial_mesh(&ra, &rb).expect("initial mesh");
    (ra, rb, m)
}

fn bench(c: &mut Criterion) {
    let opts = ImproveOptions {
        vertices: 2000,
        ..ImproveOptions::default()
    };
    for (a, b) in [("icon-heart", "icon-star"), ("glyph-O", "glyph-D")] {
        let (ra, rb, m0) = overlay_mesh(a, b, 500);
        c.bench_function(&format!("improve overlay {a}-{b} 500 → 2000"), |bch| {
            bch.iter(|| {
                let mut m = m0.clone();
                improve(&mut m, black_box(&opts)).expect("valid");
                m
            })
        });
        c.bench_function(&format!("pipeline {a}-{b} 500 → 2000"), |bch| {
            bch.iter(|| {
                let mut m =
                    shapemorph::input::meshing::initial_mesh(black_box(&ra), black_box(&rb))
                        .expect("initial");
                improve(&mut m, &opts).expect("valid");
                m
            })
        });
    }
    // The guaranteed stage alone, on easy and on hard (crossing-rich) pairs.
    for (a, b) in [("glyph-e", "glyph-O"), ("glyph-C", "icon-moon")] {
        let (ra, rb) = region_pair(a, b, 500, 250);
        c.bench_function(&format!("initial {a}-{b} 500"), |bch| {
            bch.iter(|| shapemorph::input::meshing::initial_mesh(black_box(&ra), black_box(&rb)))
        });
    }
    let m0 = initial("icon-heart", "icon-star", 500, 3000);
    c.bench_function("improve fan heart-star 500 → 2000", |b| {
        b.iter(|| {
            let mut m = m0.clone();
            improve(&mut m, black_box(&opts)).expect("valid");
            m
        })
    });
    let m1 = initial("icon-egg", "icon-lightning", 200, 400);
    let opts = ImproveOptions::default();
    c.bench_function("improve fan egg-lightning 200 → 600", |b| {
        b.iter(|| {
            let mut m = m1.clone();
            improve(&mut m, black_box(&opts)).expect("valid");
            m
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
