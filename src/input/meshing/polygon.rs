//! Triangulating one polygon on its own, using only its boundary points: ear clipping
//! (Meisters 1975) followed by Lawson's (1977) edge flips towards the constrained Delaunay
//! triangulation, which gives fatter triangles and so fewer, thicker overlay cells later.
//!
//! The polygon is a cycle of vertex indices into a point array. It may be *weakly* simple:
//! a hole cut open by a bridge visits the bridge's points twice, at equal positions. Ear tests
//! therefore ignore points that coincide with a corner of the candidate ear.

use std::collections::HashMap;

use glam::DVec2;

use crate::input::meshing::error::MeshError;
use crate::input::meshing::geom::{clearly_positive, orient, quality};
use crate::input::meshing::overlay::FastHash;

/// Relative tolerance of the first ear-clipping pass (near-touching points block an ear).
const EAR_SIN: f64 = 1e-9;

/// Whether `p` lies in the closed triangle `abc` (counter-clockwise), or within a relative
/// `tol` of it (so that points on or near the closing side always block an ear).
#[inline]
fn in_triangle(a: DVec2, b: DVec2, c: DVec2, p: DVec2, tol: f64) -> bool {
    let side = |u: DVec2, v: DVec2| orient(u, v, p) >= -tol * (v - u).length() * (p - u).length();
    side(a, b) && side(b, c) && side(c, a)
}

/// A candidate ear in the queue of [`ear_clip`]: best (fattest) first, ties by position.
#[derive(Clone, Copy, PartialEq)]
struct Ear {
    quality: f64,
    tip: usize,
    stamp: u32,
}

impl Eq for Ear {}
impl PartialOrd for Ear {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Ear {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.quality
            .total_cmp(&other.quality)
            .then(other.tip.cmp(&self.tip))
            .then(self.stamp.cmp(&other.stamp))
    }
}

/// Triangulates the polygon `poly` (indices into `pts`, counter-clockwise, weakly simple) by
/// ear clipping. Triangles are counter-clockwise index triples.
///
/// The fattest ear (mean-ratio quality) is clipped first, not the next one along the
/// polygon. On a densely sampled outline, long runs of (nearly) collinear points are common
/// (straight edges, and the chords of a flattened curve sampled many times); clipping in walk
/// order there builds long fans of ever thinner ears and ends with ears whose orientation is
/// decided by rounding. Best-first clipping takes the fat ears at the ends of such runs and
/// works inwards, so the triangulation has no sliver it could avoid.
pub(crate) fn ear_clip(pts: &[DVec2], poly: &[u32]) -> Result<Vec<[u32; 3]>, MeshError> {
    let n = poly.len();
    let mut out = Vec::with_capacity(n.saturating_sub(2));
    if n < 3 {
        return Ok(out);
    }
    let mut prev: Vec<usize> = (0..n).map(|i| (i + n - 1) % n).collect();
    let mut next: Vec<usize> = (0..n).map(|i| (i + 1) % n).collect();
    let p = |i: usize| pts[poly[i] as usize];
    // First pass: ears must be clearly positive and nothing may be near them; the second
    // pass (only if the first gets stuck) accepts any positive ear with exact tests.
    let convex = |a: DVec2, b: DVec2, c: DVec2, sin: f64| {
        if sin > 0.0 {
            clearly_positive(a, b, c)
        } else {
            orient(a, b, c) > 0.0
        }
    };
    let mut reflex: Vec<bool> = (0..n)
        .map(|i| !convex(p(prev[i]), p(i), p(next[i]), EAR_SIN))
        .collect();
    let mut alive = vec![true; n];
    // Reflex vertices in a uniform grid (a vertex never turns reflex once convex, so the grid
    // is built once; entries that died or turned convex are skipped).
    let (mut lo, mut hi) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
    for &v in poly {
        lo = lo.min(pts[v as usize]);
        hi = hi.max(pts[v as usize]);
    }
    let g = ((n as f64).sqrt() as usize / 2).clamp(1, 256);
    let ext = (hi - lo).max(DVec2::splat(f64::MIN_POSITIVE));
    let cell = |p: DVec2| -> (usize, usize) {
        let t = (p - lo) / ext * g as f64;
        (
            (t.x.max(0.0) as usize).min(g - 1),
            (t.y.max(0.0) as usize).min(g - 1),
        )
    };
    let mut grid: Vec<Vec<u32>> = vec![Vec::new(); g * g];
    for (k, _) in reflex.iter().enumerate().filter(|x| *x.1) {
        let (x, y) = cell(p(k));
        grid[y * g + x].push(k as u32);
    }
    // Whether no (reflex) vertex lies in or near the ear at `ear`.
    let empty = |alive: &[bool], reflex: &[bool], ia: usize, ear: usize, ic: usize, sin: f64| {
        let (a, b, c) = (p(ia), p(ear), p(ic));
        let margin = DVec2::splat(1e-6 * ext.max_element());
        let (c0, c1) = (
            cell(a.min(b).min(c) - margin),
            cell(a.max(b).max(c) + margin),
        );
        for y in c0.1..=c1.1 {
            for x in c0.0..=c1.0 {
                for &k in &grid[y * g + x] {
                    let k = k as usize;
                    if !alive[k] || !reflex[k] || k == ia || k == ear || k == ic {
                        continue;
                    }
                    let x = p(k);
                    if x != a && x != b && x != c && in_triangle(a, b, c, x, sin) {
                        return false;
                    }
                }
            }
        }
        true
    };
    let mut stamp = vec![0u32; n];
    let mut heap: std::collections::BinaryHeap<Ear> = std::collections::BinaryHeap::new();
    let mut blocked: Vec<usize> = Vec::new();
    let candidate = |prev: &[usize], next: &[usize], stamp: &[u32], i: usize, sin: f64| {
        let (a, b, c) = (p(prev[i]), p(i), p(next[i]));
        convex(a, b, c, sin).then(|| Ear {
            quality: quality(a, b, c),
            tip: i,
            stamp: stamp[i],
        })
    };
    let mut sin = EAR_SIN;
    heap.extend((0..n).filter_map(|i| candidate(&prev, &next, &stamp, i, sin)));
    let mut remaining = n;
    // Whether an ear was clipped since the blocked candidates were set aside (a clip can
    // remove the vertex that blocked them).
    let mut clipped = false;
    while remaining > 3 {
        let Some(top) = heap.pop() else {
            if clipped && !blocked.is_empty() {
                clipped = false;
                for i in std::mem::take(&mut blocked) {
                    if alive[i] {
                        heap.extend(candidate(&prev, &next, &stamp, i, sin));
                    }
                }
                continue;
            }
            if sin > 0.0 {
                sin = 0.0;
                blocked.clear();
                clipped = false;
                heap.extend(
                    (0..n)
                        .filter(|&i| alive[i])
                        .filter_map(|i| candidate(&prev, &next, &stamp, i, sin)),
                );
                continue;
            }
            return Err(MeshError::Degenerate {
                what: format!("ear clipping found no ear among {remaining} remaining vertices"),
            });
        };
        let ear = top.tip;
        if !alive[ear] || top.stamp != stamp[ear] {
            continue;
        }
        let (ia, ic) = (prev[ear], next[ear]);
        if !empty(&alive, &reflex, ia, ear, ic, sin) {
            blocked.push(ear);
            continue;
        }
        out.push([poly[ia], poly[ear], poly[ic]]);
        alive[ear] = false;
        next[ia] = ic;
        prev[ic] = ia;
        remaining -= 1;
        clipped = true;
        reflex[ia] = !convex(p(prev[ia]), p(ia), p(ic), EAR_SIN);
        reflex[ic] = !convex(p(ia), p(ic), p(next[ic]), EAR_SIN);
        for v in [ia, ic] {
            stamp[v] = stamp[v].wrapping_add(1);
            heap.extend(candidate(&prev, &next, &stamp, v, sin));
        }
    }
    let i = (0..n).find(|&i| alive[i]).unwrap_or(0);
    let (a, b, c) = (prev[i], i, next[i]);
    if orient(p(a), p(b), p(c)) <= 0.0 {
        return Err(MeshError::Degenerate {
            what: "last ear is flat".into(),
        });
    }
    out.push([poly[a], poly[b], poly[c]]);
    Ok(out)
}

/// Incircle test with a relative tolerance: positive when `d` is clearly inside the
/// circumcircle of counter-clockwise `abc`.
fn incircle_clear(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> bool {
    let (ad, bd, cd) = (a - d, b - d, c - d);
    let (al, bl, cl) = (
        ad.length_squared(),
        bd.length_squared(),
        cd.length_squared(),
    );
    let t1 = al * bd.perp_dot(cd);
    let t2 = bl * cd.perp_dot(ad);
    let t3 = cl * ad.perp_dot(bd);
    let det = t1 + t2 + t3;
    det > 1e-9 * (t1.abs() + t2.abs() + t3.abs())
}

/// Directed edge `(u, v)` → the triangle that has it (counter-clockwise), for edge flips.
pub(crate) type EdgeMap = HashMap<(u32, u32), u32, FastHash>;

/// The directed-edge map of `tris` (lookups only; its order never reaches a result).
pub(crate) fn edge_map(tris: &[[u32; 3]]) -> EdgeMap {
    let mut edge: EdgeMap = HashMap::with_capacity_and_hasher(tris.len() * 3, FastHash);
    for (t, tri) in tris.iter().enumerate() {
        for k in 0..3 {
            edge.insert((tri[k], tri[(k + 1) % 3]), t as u32);
        }
    }
    edge
}

/// The vertex of `tri` other than `u` and `v`.
pub(crate) fn third(tri: &[u32; 3], u: u32, v: u32) -> u32 {
    tri.iter().copied().find(|&w| w != u && w != v).unwrap_or(u)
}

/// Flips edge `uv` shared by triangles `t1` = (u, v, a) and `t2` = (v, u, b) into `ab`:
/// `t1` becomes (u, b, a), `t2` becomes (v, a, b), and `edge` follows.
pub(crate) fn flip_edge(
    tris: &mut [[u32; 3]],
    edge: &mut EdgeMap,
    [t1, t2]: [u32; 2],
    [u, v, a, b]: [u32; 4],
) {
    tris[t1 as usize] = [u, b, a];
    tris[t2 as usize] = [v, a, b];
    edge.remove(&(u, v));
    edge.remove(&(v, u));
    for (x, y, t) in [
        (u, b, t1),
        (b, a, t1),
        (a, u, t1),
        (v, a, t2),
        (a, b, t2),
        (b, v, t2),
    ] {
        edge.insert((x, y), t);
    }
}

/// Lawson flips towards the (constrained) Delaunay triangulation of `tris` in the geometry
/// `pts`. Boundary edges (one triangle) never flip, nor edge `(u, v)` into `(a, b)` unless
/// `allow(u, v, a, b)`. A flip is made only when both new triangles are clearly positive.
pub(crate) fn delaunay_flips(
    pts: &[DVec2],
    tris: &mut [[u32; 3]],
    mut allow: impl FnMut(u32, u32, u32, u32) -> bool,
) {
    let mut edge = edge_map(tris);
    let mut stack: Vec<(u32, u32)> = Vec::with_capacity(tris.len() * 3);
    for tri in tris.iter() {
        for k in 0..3 {
            let (u, v) = (tri[k], tri[(k + 1) % 3]);
            if u < v {
                stack.push((u, v));
            }
        }
    }
    let mut budget = 50 * tris.len() + 100;
    while let Some((u, v)) = stack.pop() {
        let (Some(&t1), Some(&t2)) = (edge.get(&(u, v)), edge.get(&(v, u))) else {
            continue;
        };
        let a = third(&tris[t1 as usize], u, v);
        let b = third(&tris[t2 as usize], u, v);
        let (pu, pv, pa, pb) = (
            pts[u as usize],
            pts[v as usize],
            pts[a as usize],
            pts[b as usize],
        );
        if !incircle_clear(pu, pv, pa, pb) {
            continue;
        }
        // New triangles (u, b, a) and (v, a, b); flip only if it does not worsen the worse one
        // by orientation (both must be clearly positive).
        if quality(pu, pb, pa) <= 1e-9 || quality(pv, pa, pb) <= 1e-9 {
            continue;
        }
        if budget == 0 {
            break;
        }
        if !allow(u, v, a, b) {
            continue;
        }
        budget -= 1;
        flip_edge(tris, &mut edge, [t1, t2], [u, v, a, b]);
        for (x, y) in [(u, b), (b, v), (v, a), (a, u)] {
            stack.push((x.min(y), x.max(y)));
        }
    }
}

/// Triangulates one simple polygon (counter-clockwise, no holes) using only its points:
/// ear clipping, then Delaunay flips. Returns counter-clockwise index triples.
pub fn triangulate_polygon(ring: &[DVec2]) -> Result<Vec<[usize; 3]>, MeshError> {
    let poly: Vec<u32> = (0..ring.len() as u32).collect();
    let mut tris = ear_clip(ring, &poly)?;
    delaunay_flips(ring, &mut tris, |_, _, _, _| true);
    Ok(tris
        .iter()
        .map(|t| [t[0] as usize, t[1] as usize, t[2] as usize])
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::dvec2;

    fn check(ring: &[DVec2], tris: &[[usize; 3]]) {
        let n = ring.len();
        assert_eq!(tris.len(), n - 2);
        let mut area = 0.0;
        let mut edges: HashMap<(usize, usize), usize> = HashMap::new();
        for t in tris {
            let o = orient(ring[t[0]], ring[t[1]], ring[t[2]]);
            assert!(o > 0.0, "triangle {t:?} not positive: {o}");
            area += o;
            for k in 0..3 {
                *edges.entry((t[k], t[(k + 1) % 3])).or_default() += 1;
            }
        }
        let want: f64 = crate::input::meshing::geom::ring_area2(ring);
        assert!((area - want).abs() <= 1e-9 * want.abs());
        for i in 0..n {
            assert_eq!(edges.get(&(i, (i + 1) % n)), Some(&1), "boundary edge {i}");
            assert_eq!(edges.get(&((i + 1) % n, i)), None);
        }
        for (&(u, v), &c) in &edges {
            assert_eq!(c, 1);
            let boundary = (u + 1) % n == v;
            assert!(
                boundary || edges.contains_key(&(v, u)),
                "edge {u}-{v} unmatched"
            );
        }
    }

    #[test]
    fn comb_and_spiral_triangulate() {
        // A comb with 6 teeth.
        let mut comb = vec![dvec2(0.0, 0.0), dvec2(12.0, 0.0)];
        for k in (0..6).rev() {
            let x = 2.0 * k as f64;
            comb.extend([
                dvec2(x + 2.0, 5.0),
                dvec2(x + 1.5, 5.0),
                dvec2(x + 1.5, 1.0),
                dvec2(x + 1.0, 1.0),
            ]);
        }
        comb.pop();
        comb.pop();
        comb.push(dvec2(0.0, 5.0));
        assert!(crate::input::meshing::geom::ring_area2(&comb) > 0.0);
        check(&comb, &triangulate_polygon(&comb).unwrap());
        let spiral = crate::input::meshing::testkit::spiral(40, 2.5);
        check(&spiral, &triangulate_polygon(&spiral).unwrap());
    }

    #[test]
    fn collinear_points_are_never_ear_tips() {
        // A square with many collinear points on every side.
        let mut ring = Vec::new();
        for k in 0..10 {
            ring.push(dvec2(k as f64 / 10.0, 0.0));
        }
        for k in 0..10 {
            ring.push(dvec2(1.0, k as f64 / 10.0));
        }
        for k in 0..10 {
            ring.push(dvec2(1.0 - k as f64 / 10.0, 1.0));
        }
        for k in 0..10 {
            ring.push(dvec2(0.0, 1.0 - k as f64 / 10.0));
        }
        check(&ring, &triangulate_polygon(&ring).unwrap());
    }

    #[test]
    fn flips_make_a_convex_polygon_delaunay() {
        // Points on an ellipse: after flips no interior edge is illegal.
        let ring: Vec<DVec2> = (0..30)
            .map(|k| {
                let a = k as f64 / 30.0 * std::f64::consts::TAU;
                dvec2(3.0 * a.cos(), a.sin())
            })
            .collect();
        let tris = triangulate_polygon(&ring).unwrap();
        check(&ring, &tris);
        for t in &tris {
            for s in &tris {
                for &d in s {
                    if !t.contains(&d) {
                        assert!(!incircle_clear(ring[t[0]], ring[t[1]], ring[t[2]], ring[d]));
                    }
                }
            }
        }
    }

    /// Sine of the smallest angle of each triangle, the least over `tris`.
    fn least_sine(ring: &[DVec2], tris: &[[usize; 3]]) -> f64 {
        tris.iter()
            .map(|t| {
                let (a, b, c) = (ring[t[0]], ring[t[1]], ring[t[2]]);
                let mut l = [(b - a).length(), (c - b).length(), (a - c).length()];
                l.sort_by(f64::total_cmp);
                orient(a, b, c) / (l[1] * l[2])
            })
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn long_collinear_runs_give_no_slivers() {
        // A right triangle and a notched rectangle with hundreds of evenly spaced points on
        // every straight side, as a dense --points sampling of a straight-edged icon gives.
        let side = |a: DVec2, b: DVec2, k: usize| -> Vec<DVec2> {
            (0..k).map(|i| a.lerp(b, i as f64 / k as f64)).collect()
        };
        let tri: Vec<DVec2> = [
            side(dvec2(0.0, 0.0), dvec2(3.0, 0.0), 300),
            side(dvec2(3.0, 0.0), dvec2(0.0, 2.0), 360),
            side(dvec2(0.0, 2.0), dvec2(0.0, 0.0), 200),
        ]
        .concat();
        let notched: Vec<DVec2> = [
            side(dvec2(0.0, 0.0), dvec2(1.0, 0.5), 150),
            side(dvec2(1.0, 0.5), dvec2(2.0, 0.0), 150),
            side(dvec2(2.0, 0.0), dvec2(2.0, 3.0), 400),
            side(dvec2(2.0, 3.0), dvec2(0.0, 3.0), 300),
            side(dvec2(0.0, 3.0), dvec2(0.0, 0.0), 400),
        ]
        .concat();
        for ring in [tri, notched] {
            let poly: Vec<u32> = (0..ring.len() as u32).collect();
            let ears: Vec<[usize; 3]> = ear_clip(&ring, &poly)
                .unwrap()
                .iter()
                .map(|t| t.map(|v| v as usize))
                .collect();
            check(&ring, &ears);
            let s = least_sine(&ring, &ears);
            // The thinnest unavoidable triangle spans one boundary step seen from across the
            // shape (about 1/400 of its size here); rounding-decided ears would be ~1e-10.
            assert!(s > 1e-4, "ear clipping made a sliver: sine {s:e}");
            let tris = triangulate_polygon(&ring).unwrap();
            check(&ring, &tris);
            assert!(least_sine(&ring, &tris) >= s * 0.999);
        }
    }
}
