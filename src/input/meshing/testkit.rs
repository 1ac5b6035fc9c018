//! Test inputs for the meshing stages: real fixture rings, arc-length resampling, and valid
//! compatible meshes built without the overlay stage (fans of star-shaped pairs, refined by
//! random valid subdivisions into many thin triangles), plus a full validity check.

use std::collections::BTreeMap;

use glam::{DVec2, dvec2};

use crate::input::meshing::{CompatibleMesh, Region, Ring};

/// Directory of the fixture rings (`{"file":..., "rings": [[[x, y], ...], ...]}`, real icons and
/// glyphs; licences beside them).
pub const RINGS_DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/src/input/meshing/testdata");

/// The rings of fixture `name` (file stem, e.g. `icon-heart`, `glyph-O`), repeated points and
/// a repeated closing point dropped.
pub fn load_rings(name: &str) -> Vec<Ring> {
    let path = format!("{RINGS_DIR}/{name}.json");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let json: serde_json::Value = serde_json::from_str(&text).expect("fixture is JSON");
    json["rings"]
        .as_array()
        .expect("rings array")
        .iter()
        .map(|ring| {
            let mut ring: Ring = ring
                .as_array()
                .expect("ring array")
                .iter()
                .map(|p| DVec2::new(p[0].as_f64().expect("x"), p[1].as_f64().expect("y")))
                .collect();
            ring.dedup();
            while ring.len() > 1 && ring[0] == ring[ring.len() - 1] {
                ring.pop();
            }
            ring
        })
        .collect()
}

/// Shoelace area (positive when counter-clockwise).
pub fn ring_area(r: &[DVec2]) -> f64 {
    let n = r.len();
    (0..n).map(|i| r[i].perp_dot(r[(i + 1) % n])).sum::<f64>() * 0.5
}

/// The ring with the largest |area| of fixture `name`, counter-clockwise.
pub fn outer_ccw(name: &str) -> Ring {
    let rings = load_rings(name);
    let mut r = rings
        .into_iter()
        .max_by(|a, b| ring_area(a).abs().total_cmp(&ring_area(b).abs()))
        .expect("a ring");
    if ring_area(&r) < 0.0 {
        r.reverse();
    }
    r
}

/// Whether `p` is inside the ring (even-odd rule).
pub fn point_in_ring(p: DVec2, ring: &[DVec2]) -> bool {
    let n = ring.len();
    let mut inside = false;
    for i in 0..n {
        let (a, b) = (ring[i], ring[(i + 1) % n]);
        if (a.y > p.y) != (b.y > p.y) && p.x < a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x) {
            inside = !inside;
        }
    }
    inside
}

fn centroid(r: &[DVec2]) -> DVec2 {
    r.iter().copied().sum::<DVec2>() / r.len() as f64
}

/// Fixture `name` as a region in its own coordinates: the largest ring as the outer boundary
/// (counter-clockwise, resampled to `outer_n` points), the rings inside it as holes
/// (clockwise, `hole_n` points each, sorted top to bottom, then left to right).
pub fn fixture_region(name: &str, outer_n: usize, hole_n: usize) -> Region {
    let mut rings = load_rings(name);
    rings.sort_by(|a, b| ring_area(b).abs().total_cmp(&ring_area(a).abs()));
    let mut outer = rings.remove(0);
    if ring_area(&outer) < 0.0 {
        outer.reverse();
    }
    let mut holes: Vec<Ring> = rings
        .into_iter()
        .filter(|h| point_in_ring(h[0], &outer))
        .map(|mut h| {
            if ring_area(&h) > 0.0 {
                h.reverse();
            }
            resample(&h, hole_n)
        })
        .collect();
    holes.sort_by(|a, b| {
        let (ca, cb) = (centroid(a), centroid(b));
        cb.y.total_cmp(&ca.y).then(ca.x.total_cmp(&cb.x))
    });
    Region {
        outer: resample(&outer, outer_n),
        holes,
    }
}

/// `ring` rotated to start at the point whose angle about its centroid is nearest to that of
/// `like[0]` about `like`'s centroid (a crude correspondence of start points).
pub fn align_start(ring: &[DVec2], like: &[DVec2]) -> Ring {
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

/// Two fixtures as corresponding regions (same counts, start points aligned by angle).
pub fn region_pair(a: &str, b: &str, outer_n: usize, hole_n: usize) -> (Region, Region) {
    let ra = fixture_region(a, outer_n, hole_n);
    let mut rb = fixture_region(b, outer_n, hole_n);
    assert_eq!(
        ra.holes.len(),
        rb.holes.len(),
        "{a} and {b} differ in holes"
    );
    rb.outer = align_start(&rb.outer, &ra.outer);
    for (h, l) in rb.holes.iter_mut().zip(&ra.holes) {
        *h = align_start(h, l);
    }
    (ra, rb)
}

/// `n` points at equal arc length along the closed ring, starting at its first point.
pub fn resample(ring: &[DVec2], n: usize) -> Ring {
    let m = ring.len();
    let mut cum = vec![0.0];
    for i in 0..m {
        let l = (ring[(i + 1) % m] - ring[i]).length();
        cum.push(cum[i] + l);
    }
    let total = cum[m];
    let mut out = Vec::with_capacity(n);
    let mut seg = 0;
    for k in 0..n {
        let s = total * k as f64 / n as f64;
        while seg + 1 < m && cum[seg + 1] <= s {
            seg += 1;
        }
        let l = cum[seg + 1] - cum[seg];
        let f = if l > 0.0 { (s - cum[seg]) / l } else { 0.0 };
        out.push(ring[seg].lerp(ring[(seg + 1) % m], f));
    }
    out
}

/// Smallest twice-area of the fan triangles `(c, p_i, p_{i+1})`: positive iff `c` sees the
/// whole ring (strictly inside its kernel).
pub fn fan_margin(ring: &[DVec2], c: DVec2) -> f64 {
    let n = ring.len();
    (0..n)
        .map(|i| (ring[i] - c).perp_dot(ring[(i + 1) % n] - c))
        .fold(f64::INFINITY, f64::min)
}

/// A point deep in the ring's kernel (grid search, then refinement), if it is star-shaped.
pub fn kernel_point(ring: &[DVec2]) -> Option<DVec2> {
    let (mut lo, mut hi) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
    for p in ring {
        lo = lo.min(*p);
        hi = hi.max(*p);
    }
    let mut best = (f64::NEG_INFINITY, DVec2::ZERO);
    let mut step = (hi - lo) / 40.0;
    let mut center = 0.5 * (lo + hi);
    let mut half = 20;
    for _ in 0..4 {
        for j in -half..=half {
            for i in -half..=half {
                let c = center + DVec2::new(i as f64 * step.x, j as f64 * step.y);
                let m = fan_margin(ring, c);
                if m > best.0 {
                    best = (m, c);
                }
            }
        }
        center = best.1;
        step /= 8.0;
        half = 8;
    }
    (best.0 > 0.0).then_some(best.1)
}

/// CPU time of the calling thread in seconds (Linux `/proc/thread-self/schedstat`), so that
/// timings are not inflated by other load on the machine; NaN where unavailable.
pub fn thread_cpu_seconds() -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<f64>().ok())
        .map_or(f64::NAN, |ns| ns * 1e-9)
}

/// CPU time of the whole process (all threads) in seconds, from `/proc/self/stat` (clock
/// ticks, so only meaningful over many milliseconds); NaN where unavailable.
pub fn process_cpu_seconds() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else {
        return f64::NAN;
    };
    // Fields after the parenthesised command name: state is field 3, utime 14, stime 15.
    let Some(rest) = stat.rsplit(')').next() else {
        return f64::NAN;
    };
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let tick = |i: usize| fields.get(i).and_then(|f| f.parse::<f64>().ok());
    match (tick(11), tick(12)) {
        (Some(u), Some(s)) => (u + s) / 100.0,
        _ => f64::NAN,
    }
}

/// Deterministic generator (SplitMix64).
pub struct Rng(pub u64);

impl Rng {
    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in 0..n.
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
}

/// The fan of two star-shaped rings of equal length from one Steiner vertex at each ring's
/// kernel point `ca`, `cb`: valid in both shapes.
pub fn star_fan(a: &[DVec2], ca: DVec2, b: &[DVec2], cb: DVec2) -> CompatibleMesh {
    assert_eq!(a.len(), b.len());
    let n = a.len();
    let mut source = a.to_vec();
    let mut target = b.to_vec();
    source.push(ca);
    target.push(cb);
    let triangles = (0..n).map(|i| [n, i, (i + 1) % n]).collect();
    CompatibleMesh {
        source,
        target,
        triangles,
        boundary: n,
    }
}

/// A random star-shaped polygon around the origin with `n` vertices (radii in `[r0, 1]`).
pub fn random_star(rng: &mut Rng, n: usize, r0: f64) -> Ring {
    let mut angles: Vec<f64> = (0..n)
        .map(|i| (i as f64 + 0.8 * (rng.unit() - 0.5)) / n as f64 * std::f64::consts::TAU)
        .collect();
    angles.sort_by(f64::total_cmp);
    angles
        .iter()
        .map(|&t| {
            let r = r0 + (1.0 - r0) * rng.unit();
            DVec2::new(t.cos(), t.sin()) * r
        })
        .collect()
}

/// Applies `steps` random valid refinements to `mesh`: a triangle split 1→3 at a random
/// interior point (own barycentric weights in each shape, so thin triangles appear) or an
/// interior edge split at a random fraction (the same in both shapes). Every step is checked.
pub fn refine_random(mesh: &mut CompatibleMesh, rng: &mut Rng, steps: usize) {
    for _ in 0..steps {
        let t = rng.below(mesh.triangles.len());
        let [a, b, c] = mesh.triangles[t];
        if rng.unit() < 0.5 {
            let mut pts = [DVec2::ZERO; 2];
            for (s, pos) in [&mesh.source, &mesh.target].into_iter().enumerate() {
                let (u, v) = (0.02 + 0.96 * rng.unit(), 0.02 + 0.96 * rng.unit());
                let (u, v) = if u + v > 1.0 {
                    (1.0 - u, 1.0 - v)
                } else {
                    (u, v)
                };
                pts[s] = pos[a] + u * (pos[b] - pos[a]) + v * (pos[c] - pos[a]);
            }
            let m = mesh.source.len();
            let new = [[a, b, m], [b, c, m], [c, a, m]];
            if new.iter().all(|t| positive(mesh, t, &pts, m)) {
                mesh.source.push(pts[0]);
                mesh.target.push(pts[1]);
                mesh.triangles[t] = new[0];
                mesh.triangles.push(new[1]);
                mesh.triangles.push(new[2]);
            }
        } else {
            // Split edge a-b of t with the triangle across it, if any.
            let other = mesh
                .triangles
                .iter()
                .position(|x| (0..3).any(|i| x[i] == b && x[(i + 1) % 3] == a));
            let Some(o) = other else { continue };
            let x = mesh.triangles[o];
            let i = (0..3).find(|&i| x[i] == b).expect("b in other");
            let d = x[(i + 2) % 3];
            let f = 0.1 + 0.8 * rng.unit();
            let pts = [
                mesh.source[a].lerp(mesh.source[b], f),
                mesh.target[a].lerp(mesh.target[b], f),
            ];
            let m = mesh.source.len();
            let new = [[a, m, c], [m, b, c], [b, m, d], [m, a, d]];
            if new.iter().all(|t| positive(mesh, t, &pts, m)) {
                mesh.source.push(pts[0]);
                mesh.target.push(pts[1]);
                mesh.triangles[t] = new[0];
                mesh.triangles.push(new[1]);
                mesh.triangles[o] = new[2];
                mesh.triangles.push(new[3]);
            }
        }
    }
}

fn positive(mesh: &CompatibleMesh, t: &[usize; 3], new: &[DVec2; 2], m: usize) -> bool {
    [&mesh.source, &mesh.target]
        .into_iter()
        .enumerate()
        .all(|(s, pos)| {
            let p = |i: usize| if i == m { new[s] } else { pos[i] };
            (p(t[1]) - p(t[0])).perp_dot(p(t[2]) - p(t[0])) > 0.0
        })
}

/// Sum of the triangle areas in one shape.
pub fn mesh_area(pos: &[DVec2], tris: &[[usize; 3]]) -> f64 {
    tris.iter()
        .map(|t| 0.5 * (pos[t[1]] - pos[t[0]]).perp_dot(pos[t[2]] - pos[t[0]]))
        .sum()
}

/// Asserts that `after` is a valid compatible mesh with the boundary of `before`: every
/// triangle positive in both, each boundary edge of `before` in exactly one triangle (same
/// direction), every other edge in exactly two (opposite directions), boundary positions
/// bit-identical, areas unchanged to rounding, indices compact.
pub fn assert_valid_like(before: &CompatibleMesh, after: &CompatibleMesh) {
    assert_eq!(after.source.len(), after.target.len());
    assert_eq!(after.boundary, before.boundary);
    let b = before.boundary;
    assert_eq!(
        &after.source[..b],
        &before.source[..b],
        "source boundary moved"
    );
    assert_eq!(
        &after.target[..b],
        &before.target[..b],
        "target boundary moved"
    );
    for (k, t) in after.triangles.iter().enumerate() {
        for pos in [&after.source, &after.target] {
            let a2 = (pos[t[1]] - pos[t[0]]).perp_dot(pos[t[2]] - pos[t[0]]);
            assert!(a2 > 0.0, "triangle {k} {t:?} not positive ({a2:e})");
        }
    }
    let directed = |m: &CompatibleMesh| {
        let mut e: BTreeMap<(usize, usize), usize> = BTreeMap::new();
        for t in &m.triangles {
            for i in 0..3 {
                *e.entry((t[i], t[(i + 1) % 3])).or_default() += 1;
            }
        }
        e
    };
    let boundary_edges = |e: &BTreeMap<(usize, usize), usize>| {
        e.keys()
            .filter(|&&(x, y)| !e.contains_key(&(y, x)))
            .copied()
            .collect::<Vec<_>>()
    };
    let eb = directed(before);
    let ea = directed(after);
    assert!(ea.values().all(|&c| c == 1), "a directed edge used twice");
    assert_eq!(
        boundary_edges(&ea),
        boundary_edges(&eb),
        "boundary edges changed"
    );
    // Compact: every Steiner vertex is used.
    let mut used = vec![false; after.source.len()];
    for t in &after.triangles {
        for &v in t {
            used[v] = true;
        }
    }
    assert!(used[b..].iter().all(|&u| u), "an unused Steiner vertex");
    for (pb, pa) in [
        (&before.source, &after.source),
        (&before.target, &after.target),
    ] {
        let (x, y) = (
            mesh_area(pb, &before.triangles),
            mesh_area(pa, &after.triangles),
        );
        assert!((x - y).abs() <= 1e-9 * x.abs(), "area {x} became {y}");
    }
}

/// A counter-clockwise spiral strip of `n` points (`n` even) winding `turns` times.
pub fn spiral(n: usize, turns: f64) -> Vec<DVec2> {
    let m = n / 2;
    let pitch = 1.0;
    let width = 0.5;
    let curve = |k: usize, extra: f64| {
        let th = turns * std::f64::consts::TAU * k as f64 / (m - 1) as f64;
        let r = 1.0 + pitch * th / std::f64::consts::TAU + extra;
        dvec2(r * th.cos(), r * th.sin())
    };
    let mut ring: Vec<DVec2> = (0..m).map(|k| curve(k, width)).collect();
    ring.extend((0..m).rev().map(|k| curve(k, 0.0)));
    ring
}

/// A counter-clockwise comb: a bar with `teeth` teeth pointing up, `4 * teeth + 2` points.
pub fn comb(teeth: usize) -> Vec<DVec2> {
    let w = 1.0;
    let mut ring = vec![dvec2(0.0, 0.0), dvec2(2.0 * w * teeth as f64, 0.0)];
    for k in (0..teeth).rev() {
        let x = 2.0 * w * k as f64;
        ring.push(dvec2(x + 2.0 * w, 6.0));
        ring.push(dvec2(x + 1.2 * w, 6.0));
        if k > 0 {
            ring.push(dvec2(x + 1.2 * w, 1.0));
            ring.push(dvec2(x, 1.0));
        }
    }
    ring.push(dvec2(0.0, 6.0));
    ring
}

/// A counter-clockwise polygon star-shaped about the origin: `radii[k]` at angle
/// `2π(k + s·jitter[k])/n`, jitter in [-1, 1]. The spread s is 0.45, and 0.24 for a triangle,
/// so that no two consecutive angles are half a turn apart (the origin stays inside).
pub fn star(radii: &[f64], jitter: &[f64]) -> Vec<DVec2> {
    let n = radii.len();
    let spread = if n == 3 { 0.24 } else { 0.45 };
    (0..n)
        .map(|k| {
            let a = std::f64::consts::TAU * (k as f64 + spread * jitter[k]) / n as f64;
            radii[k] * dvec2(a.cos(), a.sin())
        })
        .collect()
}

/// A regular `n`-gon of radius `r` centred at `c`, counter-clockwise, starting at angle `a0`.
pub fn circle(n: usize, c: DVec2, r: f64, a0: f64) -> Vec<DVec2> {
    (0..n)
        .map(|k| {
            let a = a0 + std::f64::consts::TAU * k as f64 / n as f64;
            c + r * dvec2(a.cos(), a.sin())
        })
        .collect()
}

/// A region without holes.
pub fn simple(ring: Vec<DVec2>) -> Region {
    Region {
        outer: ring,
        holes: Vec::new(),
    }
}

/// An independent check of an N-shape mesh: boundary points at the ring points, every
/// triangle positive (signed area, with a margin) in every shape, each ring segment in
/// exactly one triangle and every other edge in two, the areas adding up to each region's.
pub fn check_n(m: &crate::input::meshing::CompatibleShapes, regions: &[&Region]) {
    assert_eq!(m.positions.len(), regions.len());
    let nv = m.positions[0].len();
    let mut segs = BTreeMap::new();
    for (k, r) in regions.iter().enumerate() {
        assert_eq!(m.positions[k].len(), nv);
        let mut v = 0;
        for ring in std::iter::once(&r.outer).chain(&r.holes) {
            for (i, p) in ring.iter().enumerate() {
                assert_eq!(m.positions[k][v + i], *p, "shape {k} boundary {}", v + i);
                if k == 0 {
                    segs.insert((v + i, v + (i + 1) % ring.len()), ());
                }
            }
            v += ring.len();
        }
        assert_eq!(v, m.boundary);
    }
    let mut uses: BTreeMap<(usize, usize), usize> = BTreeMap::new();
    let mut area = vec![0.0; regions.len()];
    for t in &m.triangles {
        for (k, p) in m.positions.iter().enumerate() {
            let (a, b, c) = (p[t[0]], p[t[1]], p[t[2]]);
            let a2 = (b - a).perp_dot(c - a);
            let longest = (b - a)
                .length_squared()
                .max((c - b).length_squared())
                .max((a - c).length_squared());
            assert!(a2 > 1e-12 * longest, "triangle {t:?} in shape {k}: {a2}");
            area[k] += 0.5 * a2;
        }
        for e in 0..3 {
            *uses.entry((t[e], t[(e + 1) % 3])).or_default() += 1;
        }
    }
    for (&(a, b), &f) in &uses {
        let back = uses.get(&(b, a)).copied().unwrap_or(0);
        if segs.contains_key(&(a, b)) {
            assert_eq!((f, back), (1, 0), "ring segment {a}-{b}");
        } else {
            assert_eq!((f, back), (1, 1), "edge {a}-{b}");
        }
    }
    assert!(segs.keys().all(|s| uses.contains_key(s)));
    for (k, r) in regions.iter().enumerate() {
        let want = r.area();
        assert!((area[k] - want).abs() < 1e-9 * want.abs(), "area {k}");
    }
}

#[cfg(test)]
mod tests {
    // Unused where a bench includes this file by path (its tests are not collected there).
    #[allow(unused_imports)]
    use super::*;

    #[test]
    fn resample_spaces_points_evenly_on_a_square() {
        let sq = [
            dvec2(0.0, 0.0),
            dvec2(1.0, 0.0),
            dvec2(1.0, 1.0),
            dvec2(0.0, 1.0),
        ];
        let r = resample(&sq, 8);
        for k in 0..8 {
            assert!(((r[(k + 1) % 8] - r[k]).length() - 0.5).abs() < 1e-12);
        }
        assert!(ring_area(&spiral(80, 2.0)) > 0.0 && ring_area(&comb(5)) > 0.0);
    }

    #[test]
    fn fixtures_load_as_oriented_regions() {
        let (a, b) = region_pair("glyph-B", "glyph-8", 120, 60);
        assert_eq!((a.holes.len(), b.holes.len()), (2, 2));
        assert!(ring_area(&a.outer) > 0.0 && a.holes.iter().all(|h| ring_area(h) < 0.0));
        assert!(b.holes.iter().all(|h| h.len() == 60));
    }
}
