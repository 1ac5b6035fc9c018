//! Initial compatible mesh of two real outlines (~500 boundary points each), plus a printed
//! table of Steiner counts and smallest angles for a few real pairs at 100–400 points.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use glam::{DVec2, dvec2};
use shapemorph::mesh::{CompatibleMesh, Region, initial_mesh, initial_mesh_with_stats};

fn area2(r: &[DVec2]) -> f64 {
    (0..r.len())
        .map(|i| r[i].perp_dot(r[(i + 1) % r.len()]))
        .sum()
}

fn resample(ring: &[DVec2], n: usize) -> Vec<DVec2> {
    let m = ring.len();
    let lens: Vec<f64> = (0..m)
        .map(|k| (ring[(k + 1) % m] - ring[k]).length())
        .collect();
    let total: f64 = lens.iter().sum();
    let (mut seg, mut acc) = (0usize, 0.0);
    (0..n)
        .map(|k| {
            let goal = total * k as f64 / n as f64;
            while seg + 1 < m && acc + lens[seg] < goal {
                acc += lens[seg];
                seg += 1;
            }
            let t = if lens[seg] > 0.0 {
                ((goal - acc) / lens[seg]).clamp(0.0, 1.0)
            } else {
                0.0
            };
            ring[seg].lerp(ring[(seg + 1) % m], t)
        })
        .collect()
}

fn centroid(r: &[DVec2]) -> DVec2 {
    r.iter().copied().sum::<DVec2>() / r.len() as f64
}

fn load(name: &str, outer_n: usize, hole_n: usize) -> Region {
    let path = format!(
        "{}/src/mesh/testdata/{name}.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).expect("fixture")).expect("json");
    let mut rings: Vec<Vec<DVec2>> = v["rings"]
        .as_array()
        .expect("rings")
        .iter()
        .map(|r| {
            let mut ring: Vec<DVec2> = r
                .as_array()
                .expect("ring")
                .iter()
                .map(|p| dvec2(p[0].as_f64().expect("x"), p[1].as_f64().expect("y")))
                .collect();
            ring.dedup();
            ring
        })
        .collect();
    rings.sort_by(|a, b| area2(b).abs().total_cmp(&area2(a).abs()));
    let mut outer = rings.remove(0);
    let (mut lo, mut hi) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
    for p in &outer {
        lo = lo.min(*p);
        hi = hi.max(*p);
    }
    let s = 1.0 / (hi - lo).max_element();
    outer.iter_mut().for_each(|p| *p = (*p - lo) * s);
    if area2(&outer) < 0.0 {
        outer.reverse();
    }
    let mut holes: Vec<Vec<DVec2>> = rings
        .into_iter()
        .map(|mut h| {
            h.iter_mut().for_each(|p| *p = (*p - lo) * s);
            if area2(&h) > 0.0 {
                h.reverse();
            }
            h
        })
        .collect();
    holes.sort_by(|a, b| {
        let (ca, cb) = (centroid(a), centroid(b));
        cb.y.total_cmp(&ca.y).then(ca.x.total_cmp(&cb.x))
    });
    Region {
        outer: resample(&outer, outer_n),
        holes: holes.iter().map(|h| resample(h, hole_n)).collect(),
    }
}

fn align(ring: &[DVec2], like: &[DVec2]) -> Vec<DVec2> {
    let (c, cl) = (centroid(ring), centroid(like));
    let want = (like[0] - cl).to_angle();
    let diff = |p: DVec2| {
        let d = ((p - c).to_angle() - want).rem_euclid(std::f64::consts::TAU);
        d.min(std::f64::consts::TAU - d)
    };
    let k = (0..ring.len())
        .min_by(|&a, &b| diff(ring[a]).total_cmp(&diff(ring[b])))
        .unwrap_or(0);
    let mut out = ring[k..].to_vec();
    out.extend_from_slice(&ring[..k]);
    out
}

fn pair(a: &str, b: &str, outer_n: usize, hole_n: usize) -> (Region, Region) {
    let ra = load(a, outer_n, hole_n);
    let mut rb = load(b, outer_n, hole_n);
    rb.outer = align(&rb.outer, &ra.outer);
    for (h, l) in rb.holes.iter_mut().zip(&ra.holes) {
        *h = align(h, l);
    }
    (ra, rb)
}

/// Share of triangles whose smallest angle, in either shape, is under `deg` degrees.
fn share_below(m: &CompatibleMesh, deg: f64) -> f64 {
    let bad = m
        .triangles
        .iter()
        .filter(|t| {
            [&m.source, &m.target].iter().any(|pos| {
                (0..3).any(|k| {
                    let (a, b, c) = (pos[t[k]], pos[t[(k + 1) % 3]], pos[t[(k + 2) % 3]]);
                    (b - a).angle_to(c - a).abs().to_degrees() < deg
                })
            })
        })
        .count();
    bad as f64 / m.triangles.len().max(1) as f64
}

/// Smallest angle (degrees) over all triangles in one geometry.
fn min_angle(pos: &[DVec2], m: &CompatibleMesh) -> f64 {
    let mut best = 180.0f64;
    for t in &m.triangles {
        for k in 0..3 {
            let (a, b, c) = (pos[t[k]], pos[t[(k + 1) % 3]], pos[t[(k + 2) % 3]]);
            let ang = (b - a).angle_to(c - a).abs().to_degrees();
            best = best.min(ang);
        }
    }
    best
}

fn report() {
    println!(
        "pair                      ring pts  steiner  triangles  crossings  min angle src/tgt (deg)"
    );
    for (a, b, outer_n, hole_n) in [
        ("glyph-O", "glyph-D", 100, 50),
        ("glyph-B", "glyph-8", 200, 100),
        ("glyph-A", "glyph-R", 200, 100),
        ("icon-heart", "icon-star", 100, 0),
        ("icon-heart", "icon-star", 400, 0),
        ("glyph-C", "icon-moon", 200, 0),
        ("glyph-e", "glyph-O", 300, 100),
        ("glyph-B", "glyph-8", 300, 100),
    ] {
        let (s, t) = pair(a, b, outer_n, hole_n);
        match initial_mesh_with_stats(&s, &t) {
            Ok((m, st)) => println!(
                "{:<25} {:>8} {:>8} {:>10} {:>10}  {:.2e} / {:.2e}  {:>5.1}% {:>5.1}%",
                format!("{a} <-> {b}"),
                m.boundary,
                m.source.len() - m.boundary,
                m.triangles.len(),
                st.crossings,
                min_angle(&m.source, &m),
                min_angle(&m.target, &m),
                100.0 * share_below(&m, 1.0),
                100.0 * share_below(&m, 5.0)
            ),
            Err(e) => println!("{a} <-> {b}: error {e}"),
        }
    }
}

/// One-shot timings at larger sizes (no statistics; a scaling check).
fn scaling() {
    for (a, b, outer_n, hole_n) in [
        ("icon-heart", "icon-star", 1000, 0),
        ("icon-heart", "icon-star", 2000, 0),
        ("glyph-B", "glyph-8", 1000, 500),
        ("glyph-e", "glyph-O", 1000, 400),
    ] {
        let (s, t) = pair(a, b, outer_n, hole_n);
        let t0 = std::time::Instant::now();
        let r = initial_mesh(&s, &t);
        let dt = t0.elapsed();
        match r {
            Ok(m) => println!(
                "scaling {a} <-> {b}: {} ring points, {} Steiner, {} triangles in {:.1} ms",
                m.boundary,
                m.source.len() - m.boundary,
                m.triangles.len(),
                dt.as_secs_f64() * 1e3
            ),
            Err(e) => println!("scaling {a} <-> {b}: error {e}"),
        }
    }
}

fn bench(c: &mut Criterion) {
    if std::env::var("ONLY_2000").is_ok() {
        let (s, t) = pair("glyph-B", "glyph-8", 1000, 500);
        for _ in 0..20 {
            black_box(initial_mesh(&s, &t).expect("mesh"));
        }
        return;
    }
    report();
    scaling();
    for (a, b, outer_n, hole_n) in [
        ("icon-heart", "icon-star", 500, 0),
        ("glyph-B", "glyph-8", 300, 100),
        ("glyph-A", "glyph-R", 350, 150),
        ("glyph-C", "icon-moon", 500, 0),
        ("glyph-e", "glyph-O", 350, 150),
    ] {
        let (s, t) = pair(a, b, outer_n, hole_n);
        let m = initial_mesh(&s, &t).expect("mesh");
        println!(
            "bench {a} <-> {b}: {} ring points, {} Steiner, {} triangles",
            m.boundary,
            m.source.len() - m.boundary,
            m.triangles.len()
        );
        c.bench_function(&format!("initial_mesh {a}-{b} {}", m.boundary), |bch| {
            bch.iter(|| initial_mesh(black_box(&s), black_box(&t)).expect("mesh"))
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
