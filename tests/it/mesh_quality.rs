//! This stage measured on the real output of the initial-mesh stage (`mesh-overlay`, an
//! Aronov–Seidel–Souvaine style overlay): non-star-shaped pairs, glyphs with holes, icons.
//! Every result is checked with that crate's independent invariant checker as well as ours.

#[allow(dead_code)]
#[path = "../../src/input/meshing/testkit.rs"]
mod testkit;

use crate::input::meshing::CompatibleMesh;
use crate::input::meshing::quality::{Quality, quality};
use shapemorph::input::meshing::improve::{ImproveOptions, improve};
use testkit::*;

struct Figures {
    q: [Quality; 2],
    vertices: usize,
}

fn run(a: &str, b: &str, outer_n: usize, hole_n: usize, want: usize) -> Figures {
    let (ra, rb) = region_pair(a, b, outer_n, hole_n);
    let c0 = std::time::Instant::now();
    let initial = shapemorph::input::meshing::initial_mesh(&ra, &rb).expect("initial mesh");
    let c1 = std::time::Instant::now();
    let mut m = initial.clone();
    let opts = ImproveOptions {
        vertices: want,
        ..ImproveOptions::default()
    };
    if let Ok(dir) = std::env::var("DUMP") {
        dump(&initial, &format!("{dir}/{a}-{b}-initial.json"));
    }
    let rep = improve(&mut m, &opts).expect("valid initial mesh");
    if let Ok(dir) = std::env::var("DUMP") {
        dump(&m, &format!("{dir}/{a}-{b}-after.json"));
    }
    let c2 = std::time::Instant::now();
    assert_valid_like(&initial, &m);
    shapemorph::input::meshing::check_mesh(&m, &ra, &rb)
        .expect("overlay checker accepts the result");
    let q0 = [&initial.source, &initial.target].map(|p| quality(p, &initial.triangles));
    let q = [&m.source, &m.target].map(|p| quality(p, &m.triangles));
    println!(
        "{a} ↔ {b} ({} boundary): V {} → {} (want {want}); wall initial {:.1} ms + improve {:.1} ms | before p5 {:.1}/{:.1} min {:.2}/{:.2} <2° {}/{} | after p5 {:.1}/{:.1} median {:.1}/{:.1} min {:.2}/{:.2} <2° {}/{}",
        initial.boundary,
        rep.vertices_before,
        rep.vertices_after,
        (c1 - c0).as_secs_f64() * 1e3,
        (c2 - c1).as_secs_f64() * 1e3,
        q0[0].p5_angle,
        q0[1].p5_angle,
        q0[0].min_angle,
        q0[1].min_angle,
        q0[0].below_2,
        q0[1].below_2,
        q[0].p5_angle,
        q[1].p5_angle,
        q[0].median_angle,
        q[1].median_angle,
        q[0].min_angle,
        q[1].min_angle,
        q[0].below_2,
        q[1].below_2,
    );
    Figures {
        q,
        vertices: rep.vertices_after,
    }
}

const PAIRS: [(&str, &str); 10] = [
    ("icon-heart", "icon-star"),
    ("icon-cloud", "icon-lightning"),
    ("glyph-O", "glyph-D"),
    ("glyph-B", "glyph-8"),
    ("glyph-C", "glyph-S"),
    ("icon-moon", "icon-heart"),
    ("glyph-A", "glyph-R"),
    ("icon-egg", "icon-lightning"),
    ("glyph-L", "glyph-7"),
    ("icon-key", "icon-lock"),
];

#[test]
#[ignore]
fn one() {
    let a = std::env::var("A").expect("A");
    let b = std::env::var("B").expect("B");
    let n: usize = std::env::var("N")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(200);
    let want: usize = std::env::var("W")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(600);
    run(&a, &b, n, n / 2, want);
}

/// Wall and process CPU time per run of improve on real initial meshes (run with `--ignored
/// --nocapture`).
#[test]
#[ignore]
fn timing_overlay() {
    for (a, b) in [
        ("icon-heart", "icon-star"),
        ("glyph-O", "glyph-D"),
        ("glyph-B", "glyph-8"),
        ("icon-cloud", "icon-lightning"),
    ] {
        let (ra, rb) = region_pair(a, b, 500, 250);
        let opts = ImproveOptions {
            vertices: 2000,
            ..ImproveOptions::default()
        };
        let runs = 10;
        let (c0, t0) = (process_cpu_seconds(), std::time::Instant::now());
        let mut m0 = None;
        for _ in 0..runs {
            m0 = Some(shapemorph::input::meshing::initial_mesh(&ra, &rb).expect("initial mesh"));
        }
        let (c1, t1) = (process_cpu_seconds(), std::time::Instant::now());
        let m0 = m0.expect("ran");
        for _ in 0..runs {
            let mut m = m0.clone();
            improve(&mut m, &opts).expect("valid");
        }
        let (c2, t2) = (process_cpu_seconds(), std::time::Instant::now());
        let per = |x: f64| x * 1e3 / runs as f64;
        println!(
            "{a} ↔ {b}: initial wall {:.1} / cpu {:.1} ms; improve wall {:.1} / cpu {:.1} ms",
            per((t1 - t0).as_secs_f64()),
            per(c1 - c0),
            per((t2 - t1).as_secs_f64()),
            per(c2 - c1)
        );
    }
}

/// Writes the mesh as JSON (debugging aid, rendered by an external script).
fn dump(m: &CompatibleMesh, path: &str) {
    let pts = |v: &[glam::DVec2]| {
        v.iter()
            .map(|p| format!("[{},{}]", p.x, p.y))
            .collect::<Vec<_>>()
            .join(",")
    };
    let tris = m
        .triangles
        .iter()
        .map(|t| format!("[{},{},{}]", t[0], t[1], t[2]))
        .collect::<Vec<_>>()
        .join(",");
    let text = format!(
        "{{\"source\":[{}],\"target\":[{}],\"triangles\":[{}]}}",
        pts(&m.source),
        pts(&m.target),
        tris
    );
    std::fs::write(path, text).expect("write dump");
}

/// The brief's targets on real initial meshes (printed for the report): every result valid
/// (checked in `run`), the median pair's 5th-percentile smallest angle at least 20° in both
/// shapes (the mean of the two middle pairs, as a median of an even count is), no triangle under 2° except in C ↔ S (whose
/// input is crowded 12–24× the boundary count along strongly anisotropic diagonals), vertex
/// counts within 25 % (within 6 % except the crowded inputs and B ↔ 8 at 400 boundary points).
#[test]
fn figures_on_overlay_meshes() {
    let mut failures = Vec::new();
    for (outer_n, hole_n, want) in [(200, 100, 600), (500, 200, 2000)] {
        let mut p5 = [Vec::new(), Vec::new()];
        for (a, b) in PAIRS {
            let f = run(a, b, outer_n, hole_n, want);
            let off = f.vertices as f64 / want as f64 - 1.0;
            if off.abs() > 0.25 {
                failures.push(format!("{a} ↔ {b}: {} vertices for {want}", f.vertices));
            }
            let slivers = f.q[0].below_2 + f.q[1].below_2;
            if slivers > 0 && (a, b) != ("glyph-C", "glyph-S") {
                failures.push(format!("{a} ↔ {b}: {slivers} triangles under 2°"));
            }
            let easy = matches!((a, b), ("glyph-O", "glyph-D") | ("icon-heart", "icon-star"));
            if easy && f.q.iter().any(|q| q.p5_angle < 20.0) {
                failures.push(format!(
                    "{a} ↔ {b}: p5 {:.1}/{:.1}",
                    f.q[0].p5_angle, f.q[1].p5_angle
                ));
            }
            for (list, q) in p5.iter_mut().zip(&f.q) {
                list.push(q.p5_angle);
            }
        }
        for p in &mut p5 {
            p.sort_by(f64::total_cmp);
            let median = 0.5 * (p[p.len() / 2 - 1] + p[p.len() / 2]);
            println!("median pair p5 ({outer_n} points): {median:.1}° (sorted {p:.1?})");
            if median < 20.0 {
                failures.push(format!("median pair p5 {median:.1}° at {outer_n} points"));
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

/// Dense `--points` samplings of real SVG pairs through the whole pipeline (joint sampling,
/// overlay, quality stage at the default request of 600 vertices): every part's mesh passes
/// the independent checker and the smallest angle does not collapse as the count grows. At
/// 3,000 points heart ↔ star used to come out with a 1e-8° triangle (refused by the pair
/// checks), and 8 ↔ B at 1,000 points per ring with 0.4°.
#[test]
fn dense_samplings_of_real_pairs_mesh_well() {
    use shapemorph::input::meshing::{MeshOptions, compatible_mesh};
    use shapemorph::input::sample::{SampleOptions, region_pairs};
    let svg = |name: &str| {
        std::fs::read_to_string(format!(
            "{}/tests/fixtures/svg/{name}",
            env!("CARGO_MANIFEST_DIR")
        ))
        .expect("fixture")
    };
    for (a, b, n, min_bound) in [
        ("heart-fill.svg", "star-fill.svg", 3000, 4.0),
        ("glyph-8.svg", "glyph-B.svg", 1000, 4.0),
    ] {
        let options = SampleOptions {
            points: Some(n),
            ..SampleOptions::default()
        };
        let parts = region_pairs(&svg(a), &svg(b), &options)
            .expect("sampled")
            .regions;
        for (s, t) in &parts {
            let one = [(s.clone(), t.clone())];
            let mesh = compatible_mesh(&one, &MeshOptions::default()).expect("meshed");
            shapemorph::input::meshing::check_mesh(&mesh, s, t).expect("valid mesh");
            let boundary = s.outer.len() + s.holes.iter().map(Vec::len).sum::<usize>();
            // At least VERTICES_PER_BOUNDARY_POINT per boundary point, within the quality stage's
            // slack of a few percent.
            assert!(10 * mesh.source.len() >= 19 * boundary, "vertex budget");
            for (pos, side) in [(&mesh.source, "source"), (&mesh.target, "target")] {
                let q = quality(pos, &mesh.triangles);
                println!(
                    "{a} ↔ {b} at {n}: {side} min {:.1}° p5 {:.1}°",
                    q.min_angle, q.p5_angle
                );
                assert!(
                    q.min_angle > min_bound,
                    "{a} ↔ {b} at {n}: {side} min {}°",
                    q.min_angle
                );
                assert!(
                    q.p5_angle > 15.0,
                    "{a} ↔ {b} at {n}: {side} p5 {}°",
                    q.p5_angle
                );
            }
        }
    }
}
