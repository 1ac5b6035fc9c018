//! Cutting holes open: each hole is joined to the outer ring (or to a hole joined before it)
//! by a bridge, so that the region becomes one weakly simple boundary cycle that visits the
//! bridge twice (its points duplicated), as in Babikov, Souvaine & Wenger (1997). The same
//! bridge must be valid in *both* shapes, since both are cut into the same cycle.
//!
//! A bridge is straight in both shapes where some corresponding pair of points allows it
//! (short ones preferred). Where none does, it is kept straight in the shape where it is valid
//! and routed in the other as a polyline strictly inside the region, through the midpoints of
//! the edges that a path in a constrained Delaunay triangulation (spade) crosses; the straight
//! one gets the same number of points, at the same arc-length fractions. If neither shape has
//! a straight bridge among the candidates, both are routed and their corner lists merged.

use std::collections::{BTreeSet, VecDeque};

use glam::DVec2;
use spade::{ConstrainedDelaunayTriangulation, Point2, Triangulation};

use crate::input::meshing::Region;
use crate::input::meshing::error::MeshError;
use crate::input::meshing::geom::{
    CLEARANCE, dist_to_segment, in_cone, point_in_ring, segments_meet,
};

/// Nearest partners (per hole point, per shape) considered as bridge candidates.
const NEAREST: usize = 6;

/// The region pair as one boundary cycle.
pub(crate) struct Cycle {
    /// Cycle positions in the source.
    pub(crate) p: Vec<DVec2>,
    /// Cycle positions in the target.
    pub(crate) q: Vec<DVec2>,
    /// Output vertex of each cycle position (bridge copies share one).
    pub(crate) vertex: Vec<usize>,
    /// Number of ring points (output vertices `0..boundary`).
    pub(crate) boundary: usize,
    /// Interior points of routed bridges (output vertices `boundary..`), source positions.
    pub(crate) extra_p: Vec<DVec2>,
    /// The same points' target positions.
    pub(crate) extra_q: Vec<DVec2>,
    /// How many bridges had to be routed (not straight in both shapes).
    pub(crate) routed: usize,
}

/// One shape's rings as a flat point list with ring bookkeeping.
struct Flat {
    pts: Vec<DVec2>,
    /// Start of each ring in `pts` (and the total at the end).
    start: Vec<usize>,
}

impl Flat {
    fn new(region: &Region) -> Self {
        let mut pts = Vec::new();
        let mut start = vec![0];
        for r in std::iter::once(&region.outer).chain(region.holes.iter()) {
            pts.extend_from_slice(r);
            start.push(pts.len());
        }
        Flat { pts, start }
    }
    fn ring_of(&self, v: usize) -> usize {
        self.start.partition_point(|&s| s <= v) - 1
    }
    fn prev(&self, v: usize) -> usize {
        let r = self.ring_of(v);
        if v == self.start[r] {
            self.start[r + 1] - 1
        } else {
            v - 1
        }
    }
    fn next(&self, v: usize) -> usize {
        let r = self.ring_of(v);
        if v + 1 == self.start[r + 1] {
            self.start[r]
        } else {
            v + 1
        }
    }
    fn ring(&self, r: usize) -> &[DVec2] {
        &self.pts[self.start[r]..self.start[r + 1]]
    }
    fn diameter(&self) -> f64 {
        let (mut lo, mut hi) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
        for p in &self.pts {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
        (hi - lo).length().max(f64::MIN_POSITIVE)
    }
}

/// Whether the straight segment `u`–`h` is a valid bridge in shape `f`, given the bridges so
/// far (as polylines in this shape).
fn straight_ok(f: &Flat, polys: &[Vec<DVec2>], u: usize, h: usize) -> bool {
    let (pu, ph) = (f.pts[u], f.pts[h]);
    let cone = |v: usize, d: DVec2| {
        let p = f.pts[v];
        in_cone(f.pts[f.prev(v)] - p, f.pts[f.next(v)] - p, d)
    };
    if !cone(u, ph - pu) || !cone(h, pu - ph) {
        return false;
    }
    let clear = CLEARANCE * (ph - pu).length();
    let (lo, hi) = (pu.min(ph) - clear, pu.max(ph) + clear);
    for a in 0..f.pts.len() {
        let b = f.next(a);
        let (pa, pb) = (f.pts[a], f.pts[b]);
        if pa.max(pb).cmplt(lo).any() || pa.min(pb).cmpgt(hi).any() {
            continue;
        }
        if a != u && a != h && dist_to_segment(pu, ph, pa) <= clear {
            return false;
        }
        if a == u || b == u || a == h || b == h {
            continue;
        }
        if segments_meet(pu, ph, pa, pb) {
            return false;
        }
    }
    polys.iter().all(|poly| {
        poly.windows(2).all(|w| !segments_meet(pu, ph, w[0], w[1]))
            && poly.iter().all(|&x| dist_to_segment(pu, ph, x) > clear)
    })
}

/// Routes a polyline from `u` to `h` strictly inside shape `f` (avoiding the bridges so far):
/// through the midpoints of the edges crossed by a shortest dual path of a constrained
/// Delaunay triangulation. Returns the polyline's interior corners.
fn route(f: &Flat, polys: &[Vec<DVec2>], u: usize, h: usize) -> Result<Vec<DVec2>, MeshError> {
    let err = |what: &str| MeshError::Degenerate {
        what: format!("bridge routing: {what}"),
    };
    let mut pts: Vec<Point2<f64>> = f.pts.iter().map(|p| Point2::new(p.x, p.y)).collect();
    let mut edges: Vec<[usize; 2]> = (0..f.pts.len()).map(|a| [a, f.next(a)]).collect();
    for poly in polys {
        // Ends are ring points (found by position), interior points are new.
        let find = |p: DVec2| f.pts.iter().position(|&x| x == p);
        let (Some(a), Some(b)) = (find(poly[0]), find(poly[poly.len() - 1])) else {
            return Err(err("bridge end not on a ring"));
        };
        let mut last = a;
        for p in &poly[1..poly.len() - 1] {
            pts.push(Point2::new(p.x, p.y));
            edges.push([last, pts.len() - 1]);
            last = pts.len() - 1;
        }
        edges.push([last, b]);
    }
    let nv = pts.len();
    let constraint: BTreeSet<(usize, usize)> = edges
        .iter()
        .map(|e| (e[0].min(e[1]), e[0].max(e[1])))
        .collect();
    let mut conflict = false;
    let cdt: ConstrainedDelaunayTriangulation<Point2<f64>> =
        ConstrainedDelaunayTriangulation::try_bulk_load_cdt(pts, edges, |_| conflict = true)
            .map_err(|e| err(&format!("{e:?}")))?;
    if conflict || cdt.num_vertices() != nv {
        return Err(err("constraints conflict"));
    }
    let pos: Vec<DVec2> = cdt
        .vertices()
        .map(|v| DVec2::new(v.position().x, v.position().y))
        .collect();
    let holes: Vec<&[DVec2]> = (1..f.start.len() - 1).map(|r| f.ring(r)).collect();
    let mut tris: Vec<[usize; 3]> = Vec::new();
    for face in cdt.inner_faces() {
        let [a, b, c] = face.vertices().map(|v| v.fix().index());
        let m = (pos[a] + pos[b] + pos[c]) / 3.0;
        if point_in_ring(m, f.ring(0)) && !holes.iter().any(|h| point_in_ring(m, h)) {
            tris.push([a, b, c]);
        }
    }
    // Dual graph over non-constraint edges.
    let mut half: Vec<(usize, usize, usize)> = Vec::with_capacity(tris.len() * 3);
    for (t, tri) in tris.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (tri[k], tri[(k + 1) % 3]);
            if !constraint.contains(&(a.min(b), a.max(b))) {
                half.push((a.min(b), a.max(b), t));
            }
        }
    }
    half.sort_unstable();
    let mut adj: Vec<Vec<(usize, (usize, usize))>> = vec![Vec::new(); tris.len()];
    for w in half.windows(2) {
        if (w[0].0, w[0].1) == (w[1].0, w[1].1) {
            adj[w[0].2].push((w[1].2, (w[0].0, w[0].1)));
            adj[w[1].2].push((w[0].2, (w[0].0, w[0].1)));
        }
    }
    let mut from = vec![usize::MAX; tris.len()];
    let mut queue = VecDeque::new();
    for (t, tri) in tris.iter().enumerate() {
        if tri.contains(&u) {
            from[t] = t;
            queue.push_back(t);
        }
    }
    let mut goal = None;
    while let Some(t) = queue.pop_front() {
        if tris[t].contains(&h) {
            goal = Some(t);
            break;
        }
        for &(s, _) in &adj[t] {
            if from[s] == usize::MAX {
                from[s] = t;
                queue.push_back(s);
            }
        }
    }
    let Some(mut t) = goal else {
        return Err(err("no path inside the shape"));
    };
    let mut mids = Vec::new();
    while from[t] != t {
        let p = from[t];
        let Some(&(_, (a, b))) = adj[t].iter().find(|x| x.0 == p) else {
            return Err(err("broken path"));
        };
        mids.push((pos[a] + pos[b]) * 0.5);
        t = p;
    }
    mids.reverse();
    let short = shortcut(f, polys, u, h, &mids);
    // Keep the straightened route only if it is still a simple polyline.
    let mut line = vec![f.pts[u]];
    line.extend_from_slice(&short);
    line.push(f.pts[h]);
    let segs = line.len() - 1;
    let simple = (0..segs)
        .all(|a| (a + 2..segs).all(|b| !segments_meet(line[a], line[a + 1], line[b], line[b + 1])));
    Ok(if simple { short } else { mids })
}

/// Whether the segment `a`–`b` (points inside the region, or ring points `u`/`h` at the ends
/// where given) crosses nothing and keeps [`CLEARANCE`] from all boundary and bridge points.
fn segment_free(
    f: &Flat,
    polys: &[Vec<DVec2>],
    a: DVec2,
    b: DVec2,
    ends: [Option<usize>; 2],
) -> bool {
    let clear = CLEARANCE * (b - a).length();
    let (lo, hi) = (a.min(b) - clear, a.max(b) + clear);
    for x in 0..f.pts.len() {
        let y = f.next(x);
        let (px, py) = (f.pts[x], f.pts[y]);
        if px.max(py).cmplt(lo).any() || px.min(py).cmpgt(hi).any() {
            continue;
        }
        let is_end = |v: usize| ends.contains(&Some(v));
        if !is_end(x) && dist_to_segment(a, b, px) <= clear {
            return false;
        }
        if is_end(x) || is_end(y) {
            continue;
        }
        if segments_meet(a, b, px, py) {
            return false;
        }
    }
    polys.iter().all(|poly| {
        poly.windows(2).all(|w| !segments_meet(a, b, w[0], w[1]))
            && poly.iter().all(|&x| dist_to_segment(a, b, x) > clear)
    })
}

/// Straightens a routed polyline `u, mids.., h`: from each kept corner, jumps to the farthest
/// later corner that a free straight segment reaches (scanning forward until one fails).
fn shortcut(f: &Flat, polys: &[Vec<DVec2>], u: usize, h: usize, mids: &[DVec2]) -> Vec<DVec2> {
    let mut pts = vec![f.pts[u]];
    pts.extend_from_slice(mids);
    pts.push(f.pts[h]);
    let last = pts.len() - 1;
    let cone_ok = |v: usize, d: DVec2| {
        let p = f.pts[v];
        in_cone(f.pts[f.prev(v)] - p, f.pts[f.next(v)] - p, d)
    };
    // `kept`: the straightened polyline so far (ending at corner `i`); a new segment must
    // not meet it except at its last point.
    let ok = |i: usize, j: usize, kept: &[DVec2]| {
        let ends = [
            if i == 0 { Some(u) } else { None },
            if j == last { Some(h) } else { None },
        ];
        let (a, b) = (pts[i], pts[j]);
        let clear = CLEARANCE * (b - a).length();
        let k = kept.len();
        (i != 0 || cone_ok(u, b - a))
            && (j != last || cone_ok(h, a - b))
            && segment_free(f, polys, a, b, ends)
            && (k < 2
                || kept[..k - 1]
                    .windows(2)
                    .all(|w| !segments_meet(a, b, w[0], w[1])))
            && kept[..k.saturating_sub(1)]
                .iter()
                .all(|&x| dist_to_segment(a, b, x) > clear)
    };
    let mut out = Vec::new();
    let mut kept = vec![pts[0]];
    let mut i = 0;
    while i < last {
        let mut j = i + 1;
        while j < last && ok(i, j + 1, &kept) {
            j += 1;
        }
        kept.push(pts[j]);
        if j < last {
            out.push(pts[j]);
        }
        i = j;
    }
    out
}

/// Cumulative arc-length fractions of the interior corners of polyline `u, inner.., h`.
fn fractions(u: DVec2, inner: &[DVec2], h: DVec2) -> Vec<f64> {
    let mut pts = vec![u];
    pts.extend_from_slice(inner);
    pts.push(h);
    let mut acc = vec![0.0];
    for w in pts.windows(2) {
        let l = acc[acc.len() - 1] + (w[1] - w[0]).length();
        acc.push(l);
    }
    let total = acc[acc.len() - 1].max(f64::MIN_POSITIVE);
    acc[1..acc.len() - 1].iter().map(|l| l / total).collect()
}

/// The point at arc-length fraction `t` of polyline `u, inner.., h`.
fn at_fraction(u: DVec2, inner: &[DVec2], h: DVec2, t: f64) -> DVec2 {
    let mut pts = vec![u];
    pts.extend_from_slice(inner);
    pts.push(h);
    let lens: Vec<f64> = pts.windows(2).map(|w| (w[1] - w[0]).length()).collect();
    let total: f64 = lens.iter().sum();
    let mut goal = t * total;
    for (k, l) in lens.iter().enumerate() {
        if goal <= *l || k + 1 == lens.len() {
            let s = if *l > 0.0 {
                (goal / l).clamp(0.0, 1.0)
            } else {
                0.0
            };
            return pts[k].lerp(pts[k + 1], s);
        }
        goal -= l;
    }
    h
}

/// Merges polylines from `u` to `h`, one per shape (`(u, h, interior corners)`), into one list
/// of corresponding points per shape: each shape keeps its own corners, and every other shape
/// gets a point at the same arc-length fraction of its own polyline.
fn merge_routes_n(routes: &[(DVec2, DVec2, &[DVec2])]) -> Vec<Vec<DVec2>> {
    let mut all: Vec<(f64, usize, usize)> = Vec::new();
    for (who, &(u, h, inner)) in routes.iter().enumerate() {
        all.extend(
            fractions(u, inner, h)
                .into_iter()
                .enumerate()
                .map(|(k, t)| (t, who, k)),
        );
    }
    all.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let mut out: Vec<Vec<DVec2>> = vec![Vec::new(); routes.len()];
    let mut last = -1.0;
    for (t, who, k) in all {
        if t <= last || t <= 0.0 || t >= 1.0 {
            continue;
        }
        last = t;
        for (s, &(u, h, inner)) in routes.iter().enumerate() {
            out[s].push(if s == who {
                inner[k]
            } else {
                at_fraction(u, inner, h, t)
            });
        }
    }
    out
}

/// Merges two polylines from `u` to `h` (interior corners `ip` in the source, `iq` in the
/// target) into one list of corresponding points: each shape keeps its own corners, and the
/// other's are placed at the same arc-length fractions.
#[cfg(test)]
fn merge_routes(
    (pu, ph, ip): (DVec2, DVec2, &[DVec2]),
    (qu, qh, iq): (DVec2, DVec2, &[DVec2]),
) -> (Vec<DVec2>, Vec<DVec2>) {
    let mut m = merge_routes_n(&[(pu, ph, ip), (qu, qh, iq)]);
    let oq = m.pop().unwrap_or_default();
    let op = m.pop().unwrap_or_default();
    (op, oq)
}

/// Picks the bridges and lays the region pair out as one boundary cycle.
pub(crate) fn build_cycle(source: &Region, target: &Region) -> Result<Cycle, MeshError> {
    let mut c = build_cycle_n(&[source, target])?;
    let (q, p) = (
        c.pos.pop().unwrap_or_default(),
        c.pos.pop().unwrap_or_default(),
    );
    let (extra_q, extra_p) = (
        c.extra.pop().unwrap_or_default(),
        c.extra.pop().unwrap_or_default(),
    );
    Ok(Cycle {
        p,
        q,
        vertex: c.vertex,
        boundary: c.boundary,
        extra_p,
        extra_q,
        routed: c.routed,
    })
}

/// N corresponding regions as one boundary cycle (the N-shape form of [`Cycle`]).
pub(crate) struct CycleN {
    /// Cycle positions, per shape.
    pub(crate) pos: Vec<Vec<DVec2>>,
    /// Output vertex of each cycle position (bridge copies share one).
    pub(crate) vertex: Vec<usize>,
    /// Number of ring points (output vertices `0..boundary`).
    pub(crate) boundary: usize,
    /// Interior points of routed bridges (output vertices `boundary..`), per shape.
    pub(crate) extra: Vec<Vec<DVec2>>,
    /// How many bridges had to be routed (not straight in every shape).
    pub(crate) routed: usize,
}

/// A bridge from `u` to `h` (on hole ring `hole`) with its interior points in every shape.
struct BridgeN {
    u: usize,
    h: usize,
    hole: usize,
    inner: Vec<Vec<DVec2>>,
}

/// Picks the bridges and lays N corresponding regions (validated, at least one) out as one
/// boundary cycle. A bridge is straight in every shape where some candidate allows that;
/// otherwise the candidate straight in the most shapes (earlier shapes first on ties) is kept
/// straight there and routed in the others, the routes merged by arc-length fraction.
pub(crate) fn build_cycle_n(regions: &[&Region]) -> Result<CycleN, MeshError> {
    let Some(first) = regions.first() else {
        return Err(MeshError::NoParts);
    };
    let flats: Vec<Flat> = regions.iter().map(|r| Flat::new(r)).collect();
    let ns = flats.len();
    let f0 = &flats[0];
    let boundary = f0.pts.len();
    let nh = first.holes.len();
    let diam: Vec<f64> = flats.iter().map(Flat::diameter).collect();
    let mut used = vec![false; boundary];
    let mut connected: Vec<usize> = (f0.start[0]..f0.start[1]).collect();
    let mut bridges: Vec<BridgeN> = Vec::with_capacity(nh);
    let mut polys: Vec<Vec<Vec<DVec2>>> = vec![Vec::new(); ns];
    let mut routed = 0usize;
    for hole in 1..=nh {
        let hv: Vec<usize> = (f0.start[hole]..f0.start[hole + 1]).collect();
        // At most ~64 evenly spread hole points seed the candidates (each with its nearest
        // partners in every shape), so the search stays near-linear.
        let stride = hv.len().div_ceil(64);
        let free: Vec<usize> = connected.iter().copied().filter(|&u| !used[u]).collect();
        let mut cand: Vec<(f64, usize, usize)> = Vec::new();
        let mut dist: Vec<(f64, usize)> = Vec::with_capacity(free.len());
        for &h in hv.iter().step_by(stride) {
            for (f, &d) in flats.iter().zip(&diam) {
                dist.clear();
                dist.extend(
                    free.iter()
                        .map(|&u| ((f.pts[u] - f.pts[h]).length() / d, u)),
                );
                let k = NEAREST.min(dist.len());
                if k < dist.len() {
                    dist.select_nth_unstable_by(k, |a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                }
                for &(_, u) in &dist[..k] {
                    let mut s = (flats[0].pts[u] - flats[0].pts[h]).length() / diam[0];
                    for (g, &dg) in flats.iter().zip(&diam).skip(1) {
                        s += (g.pts[u] - g.pts[h]).length() / dg;
                    }
                    cand.push((s, u, h));
                }
            }
        }
        cand.sort_by(|a, b| a.0.total_cmp(&b.0).then((a.1, a.2).cmp(&(b.1, b.2))));
        cand.dedup_by(|a, b| (a.1, a.2) == (b.1, b.2));
        // The first candidate straight in every shape; else the one straight in the most.
        let mut best: Option<(Vec<bool>, usize, usize)> = None;
        for &(_, u, h) in &cand {
            let ok: Vec<bool> = (0..ns)
                .map(|s| straight_ok(&flats[s], &polys[s], u, h))
                .collect();
            let key = |ok: &[bool]| (ok.iter().filter(|&&x| x).count(), ok.to_vec());
            if best.as_ref().is_none_or(|b| key(&ok) > key(&b.0)) {
                let all = ok.iter().all(|&x| x);
                best = Some((ok, u, h));
                if all {
                    break;
                }
            }
        }
        let Some((ok, u, h)) = best else {
            return Err(MeshError::Degenerate {
                what: "no bridge candidate".into(),
            });
        };
        let inner: Vec<Vec<DVec2>> = if ok.iter().all(|&x| x) {
            vec![Vec::new(); ns]
        } else {
            routed += 1;
            let mut rs = Vec::with_capacity(ns);
            for s in 0..ns {
                rs.push(if ok[s] {
                    Vec::new()
                } else {
                    route(&flats[s], &polys[s], u, h)?
                });
            }
            let routes: Vec<(DVec2, DVec2, &[DVec2])> = (0..ns)
                .map(|s| (flats[s].pts[u], flats[s].pts[h], rs[s].as_slice()))
                .collect();
            merge_routes_n(&routes)
        };
        used[u] = true;
        used[h] = true;
        for s in 0..ns {
            let mut pp = vec![flats[s].pts[u]];
            pp.extend_from_slice(&inner[s]);
            pp.push(flats[s].pts[h]);
            polys[s].push(pp);
        }
        connected.extend(hv);
        bridges.push(BridgeN { u, h, hole, inner });
    }
    // Lay out the cycle: walk the outer ring; at a bridge end, go along the bridge, round the
    // hole (recursively), and back.
    let mut cyc = CycleN {
        pos: vec![Vec::with_capacity(boundary + 2 * nh); ns],
        vertex: Vec::with_capacity(boundary + 2 * nh),
        boundary,
        extra: vec![Vec::new(); ns],
        routed,
    };
    let mut extra_id: Vec<usize> = Vec::with_capacity(nh);
    for b in &bridges {
        extra_id.push(boundary + cyc.extra[0].len());
        for s in 0..ns {
            cyc.extra[s].extend_from_slice(&b.inner[s]);
        }
    }
    let mut bridge_at = vec![usize::MAX; boundary];
    for (k, b) in bridges.iter().enumerate() {
        bridge_at[b.u] = k;
    }
    fn push(cyc: &mut CycleN, flats: &[Flat], v: usize) {
        for (s, f) in flats.iter().enumerate() {
            cyc.pos[s].push(f.pts[v]);
        }
        cyc.vertex.push(v);
    }
    fn visit(
        ring_start: usize,
        ring_end: usize,
        first: usize,
        ctx: (&[Flat], &[BridgeN], &[usize], &[usize]),
        cyc: &mut CycleN,
    ) {
        let (flats, bridges, bridge_at, extra_id) = ctx;
        let len = ring_end - ring_start;
        for k in 0..len {
            let v = ring_start + (first - ring_start + k) % len;
            push(cyc, flats, v);
            let bi = bridge_at[v];
            if bi == usize::MAX {
                continue;
            }
            let b = &bridges[bi];
            let m = b.inner[0].len();
            let along = |cyc: &mut CycleN, s_idx: usize| {
                for (s, inner) in b.inner.iter().enumerate() {
                    cyc.pos[s].push(inner[s_idx]);
                }
                cyc.vertex.push(extra_id[bi] + s_idx);
            };
            for s in 0..m {
                along(cyc, s);
            }
            visit(
                flats[0].start[b.hole],
                flats[0].start[b.hole + 1],
                b.h,
                ctx,
                cyc,
            );
            push(cyc, flats, b.h);
            for s in (0..m).rev() {
                along(cyc, s);
            }
            push(cyc, flats, v);
        }
    }
    visit(
        f0.start[0],
        f0.start[1],
        0,
        (&flats, &bridges, &bridge_at, &extra_id),
        &mut cyc,
    );
    Ok(cyc)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::dvec2;

    #[test]
    fn merged_routes_keep_each_shapes_corners_at_matching_fractions() {
        let (u, h) = (dvec2(0.0, 0.0), dvec2(4.0, 0.0));
        // Source straight; target bends through (1, 1) and (3, 1).
        let (qu, qh) = (dvec2(0.0, 0.0), dvec2(4.0, 0.0));
        let iq = [dvec2(1.0, 1.0), dvec2(3.0, 1.0)];
        let (op, oq) = merge_routes((u, h, &[]), (qu, qh, &iq));
        assert_eq!(oq, iq.to_vec());
        // Target arc length: sqrt2 + 2 + sqrt2; corners at fractions sqrt2/L and (sqrt2+2)/L.
        let l = 2.0 + 2.0 * 2f64.sqrt();
        assert!((op[0].x - 4.0 * 2f64.sqrt() / l).abs() < 1e-12 && op[0].y == 0.0);
        assert!((op[1].x - 4.0 * (2f64.sqrt() + 2.0) / l).abs() < 1e-12);
    }

    #[test]
    fn routed_polyline_is_inside_and_simple() {
        // A square with a square hole; route from outer corner 0 to the hole's far corner.
        let outer = vec![
            dvec2(0.0, 0.0),
            dvec2(4.0, 0.0),
            dvec2(4.0, 4.0),
            dvec2(0.0, 4.0),
        ];
        let hole = vec![
            dvec2(1.0, 1.0),
            dvec2(1.0, 3.0),
            dvec2(3.0, 3.0),
            dvec2(3.0, 1.0),
        ];
        let f = Flat::new(&Region {
            outer: outer.clone(),
            holes: vec![hole.clone()],
        });
        // Vertex 6 is the hole corner (3, 3), hidden from (0, 0) by the hole.
        let mids = route(&f, &[], 0, 6).unwrap();
        let mut line = vec![f.pts[0]];
        line.extend_from_slice(&mids);
        line.push(f.pts[6]);
        assert!(line.len() >= 3, "a straight segment would cross the hole");
        for w in line.windows(2) {
            let m = (w[0] + w[1]) * 0.5;
            assert!(point_in_ring(m, &outer) && !point_in_ring(m, &hole));
            for k in 0..4 {
                let (a, b) = (hole[k], hole[(k + 1) % 4]);
                let touches_end = w[1] == f.pts[6] && (a == f.pts[6] || b == f.pts[6]);
                assert!(touches_end || !segments_meet(w[0], w[1], a, b));
            }
        }
    }
}
