//! The guaranteed-valid initial compatible mesh, after Aronov, Seidel & Souvaine (1993),
//! done combinatorially.
//!
//! Both shapes are reduced to one (weakly simple) boundary cycle of `N` corresponding points
//! (holes are cut open by bridges, see [`crate::input::meshing::bridge`]). Each shape is triangulated on
//! its own (`T_P`, `T_Q`), sharing as many diagonals as possible. Placed on a convex
//! `N`-gon, the two triangulations overlay into convex cells; everything about that overlay
//! is combinatorial: two diagonals cross iff their end points interleave on the cycle, and the
//! order of the crossings along a diagonal is the order in which a walk through the other
//! triangulation meets them. So no intersection arithmetic is done at all: a crossing point is
//! put on its `T_P` diagonal (in `P`) and on its `T_Q` diagonal (in `Q`) by its rank along
//! each, and every cell is then a strictly convex polygon in both shapes (inside one `T_P`
//! triangle in `P`, one `T_Q` triangle in `Q`), which a fan triangulates validly in both.
//!
//! The number of crossings is `O(N²)` in the worst case (and Aronov et al. show `Ω(N²)`
//! Steiner points can be necessary); it is capped by [`MAX_STEINER_VERTICES`].

use std::collections::{BTreeSet, HashMap};

use glam::DVec2;

use crate::input::meshing::bridge::{Cycle, build_cycle};
use crate::input::meshing::error::MeshError;
use crate::input::meshing::geom::{
    CLEARANCE, clearly_positive, dist_to_segment, in_cone, quality, segments_meet,
};
use crate::input::meshing::polygon::{delaunay_flips, ear_clip, edge_map, flip_edge, third};
use crate::input::meshing::validate::validate_pair;
use crate::input::meshing::{CompatibleMesh, MAX_STEINER_VERTICES, Region};

/// A fast deterministic hasher for small integer keys (multiplicative, FxHash-like); the
/// maps it serves are only looked up, never iterated.
#[derive(Clone, Copy, Default)]
pub(crate) struct FastHash;

/// The hasher state of [`FastHash`].
#[derive(Default)]
pub(crate) struct FastHasher(u64);

impl std::hash::Hasher for FastHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(b as u64);
        }
    }
    fn write_u32(&mut self, x: u32) {
        self.write_u64(x as u64);
    }
    fn write_u64(&mut self, x: u64) {
        self.0 = (self.0.rotate_left(5) ^ x).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
}

impl std::hash::BuildHasher for FastHash {
    type Hasher = FastHasher;
    fn build_hasher(&self) -> FastHasher {
        FastHasher(0)
    }
}

/// A triangulation of the cycle `0..n` (positions on the cycle), with its adjacency.
pub(crate) struct CycleTri {
    /// Counter-clockwise triangles.
    pub(crate) tris: Vec<[u32; 3]>,
    /// Directed edge `(u, v)` → the triangle that has it.
    pub(crate) edge: HashMap<(u32, u32), u32, FastHash>,
    /// Triangles around each vertex (CSR: `inc[start[v]..start[v + 1]]`).
    start: Vec<u32>,
    inc: Vec<u32>,
    n: u32,
}

impl CycleTri {
    pub(crate) fn new(n: usize, tris: Vec<[u32; 3]>) -> Self {
        let mut edge = HashMap::with_capacity_and_hasher(tris.len() * 3, FastHash);
        let mut count = vec![0u32; n + 1];
        for (t, tri) in tris.iter().enumerate() {
            for k in 0..3 {
                edge.insert((tri[k], tri[(k + 1) % 3]), t as u32);
                count[tri[k] as usize + 1] += 1;
            }
        }
        for v in 0..n {
            count[v + 1] += count[v];
        }
        let start = count.clone();
        let mut fill = count;
        let mut inc = vec![0u32; tris.len() * 3];
        for (t, tri) in tris.iter().enumerate() {
            for &v in tri {
                inc[fill[v as usize] as usize] = t as u32;
                fill[v as usize] += 1;
            }
        }
        CycleTri {
            tris,
            edge,
            start,
            inc,
            n: n as u32,
        }
    }

    pub(crate) fn is_boundary(&self, u: u32, v: u32) -> bool {
        (u + 1) % self.n == v || (v + 1) % self.n == u
    }

    /// The interior edges (diagonals), each once as `(min, max)`, in sorted order.
    pub(crate) fn diagonals(&self) -> Vec<(u32, u32)> {
        let mut d: Vec<(u32, u32)> = self
            .tris
            .iter()
            .flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
            .filter(|&(u, v)| u < v && !self.is_boundary(u, v))
            .collect();
        d.sort_unstable();
        d
    }

    /// How many diagonals of this triangulation the chord `(i, j)` crosses, counting at most
    /// to `cap` (returns `cap` when there are at least that many).
    pub(crate) fn count(&self, i: u32, j: u32, cap: usize) -> usize {
        let mut k = 0usize;
        self.walk(
            i,
            j,
            |_, _, _| {
                k += 1;
                k < cap
            },
            |_| {},
        );
        k.min(cap)
    }

    /// Walks the chord `i → j` of the convex picture through this triangulation, calling
    /// `cross(triangle, x, y)` for each edge `(x, y)` it crosses (in order from `i`, with
    /// the triangle it leaves) and `last(triangle)` with the triangle it ends in. Returns
    /// `false` without calling anything if `(i, j)` is an edge of the triangulation. Stops
    /// early (without `last`) when `cross` returns `false`.
    pub(crate) fn walk(
        &self,
        i: u32,
        j: u32,
        mut cross: impl FnMut(u32, u32, u32) -> bool,
        mut last: impl FnMut(u32),
    ) -> bool {
        let n = self.n;
        let off = |x: u32| (x + n - i) % n;
        let oj = off(j);
        let mut cur = None;
        for &t in &self.inc[self.start[i as usize] as usize..self.start[i as usize + 1] as usize] {
            let tri = self.tris[t as usize];
            let k = tri.iter().position(|&v| v == i).unwrap_or(0);
            let (a, b) = (tri[(k + 1) % 3], tri[(k + 2) % 3]);
            if a == j || b == j {
                return false;
            }
            if off(a) < oj && oj < off(b) {
                cur = Some((t, a, b));
                break;
            }
        }
        let Some((mut t, mut x, mut y)) = cur else {
            return false;
        };
        loop {
            if !cross(t, x, y) {
                return true;
            }
            let Some(&t2) = self.edge.get(&(y, x)) else {
                return true;
            };
            let tri = self.tris[t2 as usize];
            let c = tri.iter().copied().find(|&w| w != x && w != y).unwrap_or(j);
            t = t2;
            if c == j {
                last(t);
                return true;
            }
            if off(c) < oj {
                x = c;
            } else {
                y = c;
            }
        }
    }
}

/// Whether the chord `(u, v)` of the cycle is a diagonal strictly inside the (weakly simple)
/// polygon `pts`, with [`CLEARANCE`] from every other boundary point. Copies of `u` and `v`
/// (bridge ends) are passed by: the cone tests at `u` and `v` already decide those.
fn segment_clear(pts: &[DVec2], grid: &mut EdgeGrid, u: u32, v: u32) -> bool {
    let n = pts.len() as u32;
    let (pu, pv) = (pts[u as usize], pts[v as usize]);
    if pu == pv {
        return false;
    }
    let cone = |w: u32, d: DVec2| {
        let p = pts[w as usize];
        in_cone(
            pts[((w + n - 1) % n) as usize] - p,
            pts[((w + 1) % n) as usize] - p,
            d,
        )
    };
    if !cone(u, pv - pu) || !cone(v, pu - pv) {
        return false;
    }
    let clear = CLEARANCE * (pv - pu).length();
    let (lo, hi) = (pu.min(pv) - clear, pu.max(pv) + clear);
    !grid.any_edge(lo, hi, |x| {
        let (a, b) = (pts[x as usize], pts[((x + 1) % n) as usize]);
        if a.max(b).cmplt(lo).any() || a.min(b).cmpgt(hi).any() {
            return false;
        }
        // Each point is checked as the start of its edge, and also as the end (an edge's end
        // may be the only one in range); both are cheap.
        for p in [a, b] {
            if p != pu && p != pv && dist_to_segment(pu, pv, p) <= clear {
                return true;
            }
        }
        if a == pu || a == pv || b == pu || b == pv {
            return false;
        }
        segments_meet(pu, pv, a, b)
    })
}

/// Cycle edges (edge `x` runs from point `x` to `x + 1`) bucketed in a uniform grid by
/// bounding box, for segment queries.
struct EdgeGrid {
    lo: DVec2,
    scale: DVec2,
    g: usize,
    cells: Vec<Vec<u32>>,
    stamp: Vec<u32>,
    round: u32,
}

impl EdgeGrid {
    fn new(pts: &[DVec2]) -> Self {
        let n = pts.len();
        let (mut lo, mut hi) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
        for p in pts {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
        let g = ((n as f64).sqrt() as usize).clamp(1, 256);
        let scale = g as f64 / (hi - lo).max(DVec2::splat(f64::MIN_POSITIVE));
        let mut grid = EdgeGrid {
            lo,
            scale,
            g,
            cells: vec![Vec::new(); g * g],
            stamp: vec![0; n],
            round: 0,
        };
        for x in 0..n {
            let (a, b) = (pts[x], pts[(x + 1) % n]);
            let (c0, c1) = (grid.cell(a.min(b)), grid.cell(a.max(b)));
            for y in c0.1..=c1.1 {
                for cx in c0.0..=c1.0 {
                    grid.cells[y * g + cx].push(x as u32);
                }
            }
        }
        grid
    }

    fn cell(&self, p: DVec2) -> (usize, usize) {
        let t = (p - self.lo) * self.scale;
        (
            (t.x.max(0.0) as usize).min(self.g - 1),
            (t.y.max(0.0) as usize).min(self.g - 1),
        )
    }

    /// Whether `hit` holds for some edge whose cells meet the box `lo..hi` (each edge once).
    fn any_edge(&mut self, lo: DVec2, hi: DVec2, mut hit: impl FnMut(u32) -> bool) -> bool {
        self.round = self.round.wrapping_add(1);
        if self.round == 0 {
            self.stamp.iter_mut().for_each(|s| *s = u32::MAX);
            self.round = 1;
        }
        let (c0, c1) = (self.cell(lo), self.cell(hi));
        for y in c0.1..=c1.1 {
            for x in c0.0..=c1.0 {
                for &e in &self.cells[y * self.g + x] {
                    if self.stamp[e as usize] == self.round {
                        continue;
                    }
                    self.stamp[e as usize] = self.round;
                    if hit(e) {
                        return true;
                    }
                }
            }
        }
        false
    }
}

/// Ear clipping plus Delaunay flips of the whole cycle in geometry `pts`.
pub(crate) fn triangulate_cycle(pts: &[DVec2]) -> Result<CycleTri, MeshError> {
    let poly: Vec<u32> = (0..pts.len() as u32).collect();
    let mut tris = ear_clip(pts, &poly)?;
    delaunay_flips(pts, &mut tris, |_, _, _, _| true);
    Ok(CycleTri::new(pts.len(), tris))
}

/// Triangulates the cycle in geometry `pts`, keeping every diagonal of `other` that is also a
/// valid diagonal here (so the two triangulations share them and their overlay is smaller).
pub(crate) fn triangulate_like(pts: &[DVec2], other: &CycleTri) -> Result<CycleTri, MeshError> {
    let n = pts.len();
    let mut grid = EdgeGrid::new(pts);
    let keep: BTreeSet<(u32, u32)> = other
        .diagonals()
        .into_iter()
        .filter(|&(u, v)| segment_clear(pts, &mut grid, u, v))
        .collect();
    // Union the triangles of `other` across the diagonals not kept.
    let nt = other.tris.len();
    let mut parent: Vec<u32> = (0..nt as u32).collect();
    fn find(p: &mut [u32], mut x: u32) -> u32 {
        while p[x as usize] != x {
            p[x as usize] = p[p[x as usize] as usize];
            x = p[x as usize];
        }
        x
    }
    for (t, tri) in other.tris.iter().enumerate() {
        for k in 0..3 {
            let (u, v) = (tri[k], tri[(k + 1) % 3]);
            if u < v
                && !other.is_boundary(u, v)
                && !keep.contains(&(u, v))
                && let Some(&s) = other.edge.get(&(v, u))
            {
                let (a, b) = (find(&mut parent, t as u32), find(&mut parent, s));
                parent[a.max(b) as usize] = a.min(b);
            }
        }
    }
    let mut groups: Vec<(u32, u32)> = Vec::with_capacity(nt * 3);
    for (t, tri) in other.tris.iter().enumerate() {
        let g = find(&mut parent, t as u32);
        groups.extend(tri.iter().map(|&v| (g, v)));
    }
    groups.sort_unstable();
    groups.dedup();
    let mut tris = Vec::with_capacity(n - 2);
    let mut k = 0;
    while k < groups.len() {
        let g = groups[k].0;
        let mut e = k;
        while e < groups.len() && groups[e].0 == g {
            e += 1;
        }
        let poly: Vec<u32> = groups[k..e].iter().map(|x| x.1).collect();
        tris.extend(ear_clip(pts, &poly)?);
        k = e;
    }
    delaunay_flips(pts, &mut tris, |u, v, _, _| {
        !keep.contains(&(u.min(v), u.max(v)))
    });
    Ok(CycleTri::new(n, tris))
}

/// Flips diagonals of `tris` (a triangulation of the cycle in geometry `pts`) wherever the
/// flipped diagonal crosses fewer diagonals of `other`, and the flip is valid in `pts`
/// (both new triangles clearly positive). Each flip lowers the crossing count, so this ends.
/// Returns whether anything changed.
fn reduce_crossings(
    pts: &[DVec2],
    tris: &mut [[u32; 3]],
    other: &CycleTri,
    min_quality: f64,
) -> bool {
    reduce_crossings_n(pts, tris, &[other], min_quality)
}

/// Crossings of the chord `(i, j)` with the diagonals of all `others`, counting to `cap`.
pub(crate) fn crossings_with(others: &[&CycleTri], i: u32, j: u32, cap: usize) -> usize {
    let mut k = 0usize;
    for o in others {
        if k >= cap {
            break;
        }
        k += o.count(i, j, cap - k);
    }
    k.min(cap)
}

/// Flips diagonals of `tris` (a triangulation of the cycle in geometry `pts`) wherever the
/// flipped diagonal crosses fewer diagonals of all `others` together and the flip is valid
/// in `pts`. Each flip lowers the total, so this ends. Returns whether anything changed.
pub(crate) fn reduce_crossings_n(
    pts: &[DVec2],
    tris: &mut [[u32; 3]],
    others: &[&CycleTri],
    min_quality: f64,
) -> bool {
    let n = pts.len() as u32;
    let boundary = |u: u32, v: u32| (u + 1) % n == v || (v + 1) % n == u;
    let mut edge = edge_map(tris);
    let mut stack: Vec<(u32, u32)> = Vec::with_capacity(tris.len() * 3);
    for tri in tris.iter() {
        for k in 0..3 {
            let (u, v) = (tri[k], tri[(k + 1) % 3]);
            if u < v && !boundary(u, v) {
                stack.push((u, v));
            }
        }
    }
    stack.reverse();
    let mut changed = false;
    while let Some((u, v)) = stack.pop() {
        let (Some(&t1), Some(&t2)) = (edge.get(&(u, v)), edge.get(&(v, u))) else {
            continue;
        };
        let now = crossings_with(others, u, v, usize::MAX);
        if now == 0 {
            continue;
        }
        let a = third(&tris[t1 as usize], u, v);
        let b = third(&tris[t2 as usize], u, v);
        let (pu, pv, pa, pb) = (
            pts[u as usize],
            pts[v as usize],
            pts[a as usize],
            pts[b as usize],
        );
        if !clearly_positive(pu, pb, pa) || !clearly_positive(pv, pa, pb) {
            continue;
        }
        // Never make a triangle much worse than it was (thin triangles give thin cells).
        let q_old = quality(pu, pv, pa).min(quality(pv, pu, pb));
        if quality(pu, pb, pa).min(quality(pv, pa, pb)) < q_old.min(min_quality) {
            continue;
        }
        if crossings_with(others, a.min(b), a.max(b), now) >= now {
            continue;
        }
        changed = true;
        flip_edge(tris, &mut edge, [t1, t2], [u, v, a, b]);
        for (x, y) in [(u, b), (b, v), (v, a), (a, u)] {
            if !boundary(x, y) {
                stack.push((x.min(y), x.max(y)));
            }
        }
    }
    changed
}

/// Options of [`initial_mesh_with`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OverlayOptions {
    /// Flip both shapes' triangulations towards fewer crossings before the overlay (default
    /// `true`). Far fewer Steiner vertices (often none), but thinner triangles; without it
    /// each shape keeps a Delaunay-like triangulation and the overlay is larger.
    pub reduce_crossings: bool,
    /// Worst triangle quality (mean ratio, 1 = equilateral) a crossing-reducing flip may
    /// create, unless the triangles it replaces were already worse (default `1e-4`).
    pub min_flip_quality: f64,
}

impl Default for OverlayOptions {
    fn default() -> Self {
        OverlayOptions {
            reduce_crossings: true,
            min_flip_quality: 1e-4,
        }
    }
}

/// Rounds of alternating crossing reduction.
pub(crate) const ROUNDS: usize = 4;

/// Alternately flips each triangulation towards fewer crossings with the other.
fn reduce_both(
    p: &[DVec2],
    q: &[DVec2],
    tp: CycleTri,
    tq: CycleTri,
    opts: &OverlayOptions,
) -> (CycleTri, CycleTri) {
    let n = p.len();
    let (mut tp, mut tq) = (tp, tq);
    let rounds = if opts.reduce_crossings { ROUNDS } else { 0 };
    for _ in 0..rounds {
        let mut tris = tp.tris.clone();
        let a = reduce_crossings(p, &mut tris, &tq, opts.min_flip_quality);
        if a {
            tp = CycleTri::new(n, tris);
        }
        let mut tris = tq.tris.clone();
        let b = reduce_crossings(q, &mut tris, &tp, opts.min_flip_quality);
        if b {
            tq = CycleTri::new(n, tris);
        }
        if !a && !b {
            break;
        }
    }
    // Then fatten triangles where that costs no crossings.
    let mut tris = tp.tris.clone();
    delaunay_flips(p, &mut tris, |u, v, a, b| {
        let now = tq.count(u.min(v), u.max(v), usize::MAX);
        tq.count(a.min(b), a.max(b), now + 1) <= now
    });
    let tp = CycleTri::new(n, tris);
    let mut tris = tq.tris.clone();
    delaunay_flips(q, &mut tris, |u, v, a, b| {
        let now = tp.count(u.min(v), u.max(v), usize::MAX);
        tp.count(a.min(b), a.max(b), now + 1) <= now
    });
    let tq = CycleTri::new(n, tris);
    (tp, tq)
}

/// How many crossings the overlay of `ta` and `tb` has (stops counting past `cap`).
fn count_crossings(ta: &CycleTri, tb: &CycleTri, cap: usize) -> usize {
    let mut k = 0usize;
    for (i, j) in ta.diagonals() {
        tb.walk(
            i,
            j,
            |_, _, _| {
                k += 1;
                true
            },
            |_| {},
        );
        if k > cap {
            break;
        }
    }
    k
}

/// The overlay of two triangulations of one cycle, triangulated: ids `< n` are cycle
/// positions, ids `n + s` are Steiner points `s` with positions `steiner_a[s]`, `steiner_b[s]`.
pub(crate) struct CycleMesh {
    pub(crate) steiner_a: Vec<DVec2>,
    pub(crate) steiner_b: Vec<DVec2>,
    pub(crate) tris: Vec<[u32; 3]>,
}

/// Builds the overlay of `ta` (a triangulation in geometry `a`) and `tb` (in `b`).
fn overlay(a: &[DVec2], b: &[DVec2], ta: &CycleTri, tb: &CycleTri) -> Result<CycleMesh, MeshError> {
    let n = a.len();
    let da = ta.diagonals();
    let db = tb.diagonals();
    let id_b: HashMap<(u32, u32), u32, FastHash> =
        db.iter().enumerate().map(|(k, &e)| (e, k as u32)).collect();
    let id_a: HashMap<(u32, u32), u32, FastHash> =
        da.iter().enumerate().map(|(k, &e)| (e, k as u32)).collect();
    // Crossings along each A-diagonal, in order from its smaller end (CSR).
    let mut a_start = Vec::with_capacity(da.len() + 1);
    let mut a_cross: Vec<u32> = Vec::new(); // crossing c → B-diagonal
    a_start.push(0u32);
    for &(i, j) in &da {
        ta_walk_b(tb, i, j, &id_b, &mut a_cross);
        if a_cross.len() > MAX_STEINER_VERTICES {
            return Err(MeshError::TooComplex {
                limit: MAX_STEINER_VERTICES,
            });
        }
        a_start.push(a_cross.len() as u32);
    }
    let k_total = a_cross.len();
    let mut a_of = vec![0u32; k_total]; // crossing → A-diagonal
    for e in 0..da.len() {
        for c in a_start[e]..a_start[e + 1] {
            a_of[c as usize] = e as u32;
        }
    }
    // For each B-diagonal, its crossings (unordered) to find ids by A-diagonal.
    let mut b_count = vec![0u32; db.len() + 1];
    for &f in &a_cross {
        b_count[f as usize + 1] += 1;
    }
    for f in 0..db.len() {
        b_count[f + 1] += b_count[f];
    }
    let b_start = b_count.clone();
    let mut fill = b_count;
    let mut b_list = vec![0u32; k_total];
    for (c, &f) in a_cross.iter().enumerate() {
        b_list[fill[f as usize] as usize] = c as u32;
        fill[f as usize] += 1;
    }
    // Positions: in A by rank along the A-diagonal.
    let mut pa = vec![DVec2::ZERO; k_total];
    for (e, &(i, j)) in da.iter().enumerate() {
        let (s, t) = (a_start[e] as usize, a_start[e + 1] as usize);
        let m = (t - s) as f64;
        for (r, x) in pa[s..t].iter_mut().enumerate() {
            *x = a[i as usize].lerp(a[j as usize], (r as f64 + 1.0) / (m + 1.0));
        }
    }
    // Walk every B-diagonal through T_A: order along it, B positions, and the chord pieces
    // (which T_A triangle, between which points).
    let mut pb = vec![DVec2::ZERO; k_total];
    let mut mark = vec![u32::MAX; da.len()];
    let mut chords: Vec<(u32, u32, u32)> = Vec::with_capacity(k_total + db.len());
    let mut seq: Vec<(u32, u32)> = Vec::new(); // (triangle left, crossing)
    for (f, &(k, l)) in db.iter().enumerate() {
        let list = &b_list[b_start[f] as usize..b_start[f + 1] as usize];
        if list.is_empty() {
            continue;
        }
        for &c in list {
            mark[a_of[c as usize] as usize] = c;
        }
        seq.clear();
        let mut end_tri = u32::MAX;
        let mut bad = false;
        ta.walk(
            k,
            l,
            |t, x, y| {
                let e = id_a.get(&(x.min(y), x.max(y))).copied().unwrap_or(u32::MAX);
                let c = if e == u32::MAX {
                    u32::MAX
                } else {
                    mark[e as usize]
                };
                if c == u32::MAX {
                    bad = true;
                }
                seq.push((t, c));
                true
            },
            |t| end_tri = t,
        );
        for &c in list {
            mark[a_of[c as usize] as usize] = u32::MAX;
        }
        if bad || seq.len() != list.len() || end_tri == u32::MAX {
            return Err(MeshError::Degenerate {
                what: "inconsistent overlay walk".into(),
            });
        }
        let m = seq.len() as f64;
        for (r, &(_, c)) in seq.iter().enumerate() {
            pb[c as usize] = b[k as usize].lerp(b[l as usize], (r as f64 + 1.0) / (m + 1.0));
        }
        let nn = n as u32;
        let mut prev = k;
        for &(t, c) in seq.iter() {
            chords.push((t, prev, nn + c));
            prev = nn + c;
        }
        chords.push((end_tri, prev, l));
    }
    // Cells, triangle by triangle of T_A.
    chords.sort_unstable();
    let mut out = CycleMesh {
        steiner_a: pa,
        steiner_b: pb,
        tris: Vec::with_capacity(2 * k_total + n),
    };
    let mut loc = vec![u32::MAX; n + k_total];
    let mut ch = 0usize;
    let mut boundary: Vec<u32> = Vec::new();
    let mut local: Vec<(u32, u32)> = Vec::new();
    let mut nxt: Vec<u32> = Vec::new();
    let mut cell: Vec<u32> = Vec::new();
    for (t, tri) in ta.tris.iter().enumerate() {
        boundary.clear();
        for s in 0..3 {
            let (u, v) = (tri[s], tri[(s + 1) % 3]);
            boundary.push(u);
            if let Some(&e) = id_a.get(&(u.min(v), u.max(v))) {
                let range = a_start[e as usize]..a_start[e as usize + 1];
                if u < v {
                    boundary.extend(range.map(|c| n as u32 + c));
                } else {
                    boundary.extend(range.rev().map(|c| n as u32 + c));
                }
            }
        }
        local.clear();
        while ch < chords.len() && chords[ch].0 == t as u32 {
            local.push((chords[ch].1, chords[ch].2));
            ch += 1;
        }
        if local.is_empty() {
            out.tris.push(*tri);
            continue;
        }
        for (q, &p) in boundary.iter().enumerate() {
            loc[p as usize] = q as u32;
        }
        let mb = boundary.len() as u32;
        for c in local.iter_mut() {
            let (x, y) = (loc[c.0 as usize], loc[c.1 as usize]);
            if x == u32::MAX || y == u32::MAX || x == y {
                return Err(MeshError::Degenerate {
                    what: "chord end not on its cell".into(),
                });
            }
            *c = (x.min(y), x.max(y));
        }
        local.sort_unstable_by_key(|&(x, y)| (y - x, x));
        nxt.clear();
        nxt.extend((0..mb).map(|q| (q + 1) % mb));
        for &(x, y) in local.iter() {
            cell.clear();
            let mut q = x;
            while q != y {
                cell.push(boundary[q as usize]);
                q = nxt[q as usize];
            }
            cell.push(boundary[y as usize]);
            nxt[x as usize] = y;
            fan_cell(a, b, &cell, &mut out)?;
        }
        cell.clear();
        let mut q = 0u32;
        loop {
            cell.push(boundary[q as usize]);
            q = nxt[q as usize];
            if q == 0 {
                break;
            }
        }
        fan_cell(a, b, &cell, &mut out)?;
        for &p in boundary.iter() {
            loc[p as usize] = u32::MAX;
        }
    }
    Ok(out)
}

/// Appends the B-diagonals crossed by the A-diagonal `(i, j)`, in order from `i`.
fn ta_walk_b(
    tb: &CycleTri,
    i: u32,
    j: u32,
    id_b: &HashMap<(u32, u32), u32, FastHash>,
    out: &mut Vec<u32>,
) {
    tb.walk(
        i,
        j,
        |_, x, y| {
            out.push(id_b.get(&(x.min(y), x.max(y))).copied().unwrap_or(0));
            true
        },
        |_| {},
    );
}

/// Triangulates one convex cell (ids in counter-clockwise order) so that every triangle is
/// positive in both geometries (see [`fan_cell_in`]).
fn fan_cell(a: &[DVec2], b: &[DVec2], cell: &[u32], out: &mut CycleMesh) -> Result<(), MeshError> {
    let n = a.len();
    let pos = |g: &[DVec2], s: &[DVec2], id: u32| -> DVec2 {
        if (id as usize) < n {
            g[id as usize]
        } else {
            s[id as usize - n]
        }
    };
    if cell.len() < 3 {
        return Err(MeshError::Degenerate {
            what: "cell with fewer than 3 corners".into(),
        });
    }
    let pa: Vec<DVec2> = cell.iter().map(|&id| pos(a, &out.steiner_a, id)).collect();
    let pb: Vec<DVec2> = cell.iter().map(|&id| pos(b, &out.steiner_b, id)).collect();
    let centre = (n + out.steiner_a.len()) as u32;
    if let Some(c) = fan_cell_in(&[&pa, &pb], cell, centre, &mut out.tris)? {
        out.steiner_a.push(c[0]);
        out.steiner_b.push(c[1]);
    }
    Ok(())
}

/// Triangulates one convex cell (ids `cell` counter-clockwise, at least 3; its corners
/// `corners[g]` in each shape g) into `tris` so that every triangle is clearly positive in
/// every shape: the fan from the apex with the best worst triangle, or, if no apex works, a
/// fan around a new Steiner point with id `centre` at the vertex mean of each shape, whose
/// positions it returns (for the caller to record).
pub(crate) fn fan_cell_in(
    corners: &[&[DVec2]],
    cell: &[u32],
    centre: u32,
    tris: &mut Vec<[u32; 3]>,
) -> Result<Option<Vec<DVec2>>, MeshError> {
    let k = cell.len();
    let best = best_fan_apex(corners);
    if best.0 > 0.0 {
        let s = best.1;
        for t in 1..k - 1 {
            tris.push([cell[s], cell[(s + t) % k], cell[(s + t + 1) % k]]);
        }
        return Ok(None);
    }
    let centres: Vec<DVec2> = corners
        .iter()
        .map(|g| g.iter().copied().sum::<DVec2>() / k as f64)
        .collect();
    for t in 0..k {
        let u = (t + 1) % k;
        if corners
            .iter()
            .zip(&centres)
            .any(|(g, &c)| !clearly_positive(c, g[t], g[u]))
        {
            return Err(MeshError::Degenerate {
                what: format!("a {k}-corner overlay cell is flat in one shape"),
            });
        }
    }
    for t in 0..k {
        tris.push([centre, cell[t], cell[(t + 1) % k]]);
    }
    Ok(Some(centres))
}

/// Which of the two triangulation orders the overlay used, and its size (for diagnostics).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct OverlayStats {
    /// Points on the boundary cycle (ring points plus bridge copies).
    pub cycle_points: usize,
    /// Crossings of the two triangulations (Steiner points on diagonals).
    pub crossings: usize,
    /// Whether the source was triangulated first (the target then follows it).
    pub source_first: bool,
    /// Bridges (one per hole) that could not be straight in both shapes and were routed.
    pub routed_bridges: usize,
}

/// The compatible triangulation of one cycle given in two geometries.
pub(crate) fn compatible_cycle(
    p: &[DVec2],
    q: &[DVec2],
    opts: &OverlayOptions,
) -> Result<(CycleMesh, OverlayStats), MeshError> {
    let tp = triangulate_cycle(p)?;
    let tq_like = triangulate_like(q, &tp)?;
    let (tp, tq_like) = reduce_both(p, q, tp, tq_like, opts);
    let k1 = count_crossings(&tp, &tq_like, MAX_STEINER_VERTICES);
    // The symmetric choice (target first) only if the first left crossings to save.
    let (ta, tb, source_first, k) = if k1 == 0 {
        (tp, tq_like, true, 0)
    } else {
        let tq = triangulate_cycle(q)?;
        let tp_like = triangulate_like(p, &tq)?;
        let (tp_like, tq) = reduce_both(p, q, tp_like, tq, opts);
        let k2 = count_crossings(&tp_like, &tq, k1);
        if k2 < k1 {
            (tp_like, tq, false, k2)
        } else {
            (tp, tq_like, true, k1)
        }
    };
    let mesh = overlay(p, q, &ta, &tb)?;
    Ok((
        mesh,
        OverlayStats {
            cycle_points: p.len(),
            crossings: k,
            source_first,
            routed_bridges: 0,
        },
    ))
}

/// Builds a compatible triangulation of `source` and `target` that is valid in both.
///
/// The regions must correspond ring by ring and point by point (see [`Region`]). The result
/// has every triangle strictly counter-clockwise in both shapes, every ring segment in exactly
/// one triangle and every other edge in exactly two; vertices `0..boundary` are the ring
/// points in the given order, the rest are Steiner vertices. This holds for every valid input
/// pair within the limits [`MAX_BOUNDARY_POINTS`](crate::input::meshing::MAX_BOUNDARY_POINTS) and
/// [`MAX_STEINER_VERTICES`]; triangle quality is poor by design (a later stage improves it).
pub fn initial_mesh(source: &Region, target: &Region) -> Result<CompatibleMesh, MeshError> {
    initial_mesh_with(source, target, &OverlayOptions::default()).map(|x| x.0)
}

/// [`initial_mesh`], also returning how the overlay went.
pub fn initial_mesh_with_stats(
    source: &Region,
    target: &Region,
) -> Result<(CompatibleMesh, OverlayStats), MeshError> {
    initial_mesh_with(source, target, &OverlayOptions::default())
}

/// [`initial_mesh`] with explicit [`OverlayOptions`], also returning how the overlay went. The
/// guarantee is the same for every choice of options.
pub fn initial_mesh_with(
    source: &Region,
    target: &Region,
    opts: &OverlayOptions,
) -> Result<(CompatibleMesh, OverlayStats), MeshError> {
    validate_pair(source, target)?;
    let cycle: Cycle = build_cycle(source, target)?;
    let (cm, mut stats) = compatible_cycle(&cycle.p, &cycle.q, opts)?;
    stats.routed_bridges = cycle.routed;
    let boundary = cycle.boundary;
    let extra = cycle.extra_p.len();
    let mut src: Vec<DVec2> = Vec::with_capacity(boundary + extra + cm.steiner_a.len());
    let mut tgt: Vec<DVec2> = Vec::with_capacity(src.capacity());
    src.extend(source.outer.iter().chain(source.holes.iter().flatten()));
    tgt.extend(target.outer.iter().chain(target.holes.iter().flatten()));
    src.extend(&cycle.extra_p);
    tgt.extend(&cycle.extra_q);
    src.extend(&cm.steiner_a);
    tgt.extend(&cm.steiner_b);
    let map = |id: u32| output_vertex(&cycle.vertex, boundary + extra, id);
    let triangles: Vec<[usize; 3]> = cm
        .tris
        .iter()
        .map(|t| [map(t[0]), map(t[1]), map(t[2])])
        .collect();
    for t in &triangles {
        if !clearly_positive(src[t[0]], src[t[1]], src[t[2]])
            || !clearly_positive(tgt[t[0]], tgt[t[1]], tgt[t[2]])
        {
            return Err(MeshError::Degenerate {
                what: format!("triangle {t:?} is not positive"),
            });
        }
    }
    Ok((
        CompatibleMesh {
            source: src,
            target: tgt,
            triangles,
            boundary,
        },
        stats,
    ))
}

/// The output vertex of overlay id `id`: a cycle position's (`vertex`, one per position;
/// bridge copies share one), or for a Steiner point (ids from `vertex.len()` on) its slot
/// after the `base` ring and bridge points.
pub(crate) fn output_vertex(vertex: &[usize], base: usize, id: u32) -> usize {
    let n = vertex.len();
    if (id as usize) < n {
        vertex[id as usize]
    } else {
        base + id as usize - n
    }
}

/// The corner of a convex cell (its corners `cells[g]` in each shape g, all of one length k ≥ 3)
/// whose fan is best in every shape: (the worst quality of its triangles over all shapes, −1
/// when one is not clearly positive; the corner). A worst of at most 0 means no corner works.
fn best_fan_apex(cells: &[&[DVec2]]) -> (f64, usize) {
    let k = cells.first().map_or(0, |c| c.len());
    let mut best = (f64::NEG_INFINITY, 0usize);
    for s in 0..k {
        let mut worst = f64::INFINITY;
        for t in 1..k - 1 {
            let (u, v) = ((s + t) % k, (s + t + 1) % k);
            for g in cells {
                let q = if clearly_positive(g[s], g[u], g[v]) {
                    quality(g[s], g[u], g[v])
                } else {
                    -1.0
                };
                worst = worst.min(q);
            }
            if worst <= best.0 {
                break;
            }
        }
        if worst > best.0 {
            best = (worst, s);
        }
        if k == 3 {
            break;
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::input::meshing::check_mesh;
    use crate::input::meshing::geom::orient;
    use crate::input::meshing::testkit::*;
    use glam::dvec2;

    /// Every triangulation of the `n`-gon (index triples), by recursion on the edge `(i, j)`.
    fn all_triangulations(i: usize, j: usize) -> Vec<Vec<[usize; 3]>> {
        if j < i + 2 {
            return vec![Vec::new()];
        }
        let mut out = Vec::new();
        for k in i + 1..j {
            for l in all_triangulations(i, k) {
                for r in all_triangulations(k, j) {
                    let mut t = l.clone();
                    t.extend(r);
                    t.push([i, k, j]);
                    out.push(t);
                }
            }
        }
        out
    }

    fn steiner_free_exists(p: &[DVec2], q: &[DVec2]) -> bool {
        all_triangulations(0, p.len() - 1).iter().any(|tris| {
            tris.iter().all(|t| {
                orient(p[t[0]], p[t[1]], p[t[2]]) > 0.0 && orient(q[t[0]], q[t[1]], q[t[2]]) > 0.0
            })
        })
    }

    fn mesh_ok(s: &Region, t: &Region) -> (CompatibleMesh, OverlayStats) {
        let (m, st) =
            initial_mesh_with_stats(s, t).unwrap_or_else(|e| panic!("initial_mesh failed: {e}"));
        check_mesh(&m, s, t).unwrap_or_else(|e| panic!("invalid mesh: {e}"));
        (m, st)
    }

    #[test]
    fn darts_have_no_steiner_free_triangulation_but_mesh() {
        // P: reflex at 0 (only diagonal 0-2 inside); Q: reflex at 1 (only 1-3 inside).
        let (top, bl, notch, br) = (
            dvec2(0.0, 1.0),
            dvec2(-1.0, -1.0),
            dvec2(0.0, 0.3),
            dvec2(1.0, -1.0),
        );
        let p = vec![notch, br, top, bl];
        let q = vec![bl, notch, br, top];
        assert!(ring_area2_ok(&p) && ring_area2_ok(&q));
        assert!(!steiner_free_exists(&p, &q));
        let (m, st) = mesh_ok(&simple(p), &simple(q));
        assert!(m.source.len() > 4 && st.crossings == 1);
    }

    fn ring_area2_ok(r: &[DVec2]) -> bool {
        crate::input::meshing::geom::ring_area2(r) > 0.0
    }

    /// The mirror image of a ring, re-oriented counter-clockwise: point `k` is the mirror of
    /// point `n - 1 - k`, so the correspondence still runs the same way round.
    fn mirror(ring: &[DVec2]) -> Vec<DVec2> {
        ring.iter().rev().map(|p| dvec2(-p.x, p.y)).collect()
    }

    #[test]
    fn convex_target_needs_no_steiner_points() {
        // Every triangulation of P is valid in a strictly convex Q, so the overlay is empty.
        let s = spiral(120, 2.0);
        for shift in [0, 7, 60] {
            let mut c = circle(120, dvec2(0.0, 0.0), 2.0, 0.0);
            c.rotate_left(shift);
            let (m, st) = mesh_ok(&simple(s.clone()), &simple(c));
            assert_eq!((st.crossings, m.source.len()), (0, 120));
        }
    }

    #[test]
    fn spiral_against_its_mirror_and_a_comb() {
        let s = spiral(120, 2.0);
        // The mirrored spiral with the mirrored correspondence admits the same ladder
        // triangulation: no crossings.
        let (_, st) = mesh_ok(&simple(s.clone()), &simple(mirror(&s)));
        assert_eq!(st.crossings, 0);
        // Turned a quarter of the way round, it does not.
        let mut m = mirror(&s);
        m.rotate_left(30);
        let (mesh, st) = mesh_ok(&simple(s.clone()), &simple(m));
        assert!(st.crossings > 0 && mesh.source.len() > 120);
        let c = resample(&comb(6), 120);
        let (_, st) = mesh_ok(&simple(s), &simple(c));
        assert!(st.crossings > 0);
    }

    #[test]
    fn holes_square_ring_against_round_ring() {
        let sq = |n: usize, r: f64| -> Vec<DVec2> {
            resample(&[dvec2(-r, -r), dvec2(r, -r), dvec2(r, r), dvec2(-r, r)], n)
        };
        let hole = |mut r: Vec<DVec2>| {
            r.reverse();
            r
        };
        let square = Region {
            outer: sq(64, 2.0),
            holes: vec![hole(sq(32, 1.0))],
        };
        let round = Region {
            outer: circle(64, dvec2(0.0, 0.0), 2.0, -0.75 * std::f64::consts::PI),
            holes: vec![hole(circle(
                32,
                dvec2(0.3, 0.2),
                0.8,
                -0.75 * std::f64::consts::PI,
            ))],
        };
        let (m, _) = mesh_ok(&square, &round);
        assert_eq!(m.boundary, 96);
    }

    #[test]
    fn hole_turned_half_way_forces_a_routed_bridge() {
        // Same square and round hole, but the target's hole points are turned by half a turn:
        // no point sees a circle point and its antipode, so no straight bridge is valid in
        // both shapes and one must be routed.
        let outer = resample(
            &[
                dvec2(-2.0, -2.0),
                dvec2(2.0, -2.0),
                dvec2(2.0, 2.0),
                dvec2(-2.0, 2.0),
            ],
            40,
        );
        let mut h = circle(24, dvec2(0.0, 0.0), 1.0, 0.0);
        h.reverse();
        let mut h2 = h.clone();
        h2.rotate_left(12);
        let s = Region {
            outer: outer.clone(),
            holes: vec![h],
        };
        let t = Region {
            outer,
            holes: vec![h2],
        };
        let (m, st) = mesh_ok(&s, &t);
        assert_eq!(st.routed_bridges, 1);
        // The routed bridge's interior points are the first Steiner vertices; they lie on the
        // straight bridge in one shape and off it in the other.
        assert!(m.source.len() > m.boundary);
    }

    #[test]
    fn two_holes_placed_differently() {
        let outer = resample(
            &[
                dvec2(0.0, 0.0),
                dvec2(6.0, 0.0),
                dvec2(6.0, 4.0),
                dvec2(0.0, 4.0),
            ],
            60,
        );
        let cw = |c: DVec2, r: f64, n: usize, a0: f64| {
            let mut x = circle(n, c, r, a0);
            x.reverse();
            x
        };
        let s = Region {
            outer: outer.clone(),
            holes: vec![
                cw(dvec2(1.5, 2.0), 0.8, 20, 0.0),
                cw(dvec2(4.5, 2.0), 0.8, 24, 0.0),
            ],
        };
        // Target: the holes swapped over, one above the other, and the second turned round.
        let t = Region {
            outer,
            holes: vec![
                cw(dvec2(4.0, 3.0), 0.6, 20, 1.0),
                cw(dvec2(2.0, 1.2), 0.7, 24, 3.0),
            ],
        };
        let (_, st) = mesh_ok(&s, &t);
        eprintln!("two holes: {st:?}");
    }

    #[test]
    fn output_is_deterministic_and_numbered_as_the_interface_says() {
        let (s, t) = region_pair("glyph-e", "glyph-O", 150, 60);
        let (m1, _) = mesh_ok(&s, &t);
        let (m2, _) = mesh_ok(&s, &t);
        assert_eq!(m1, m2);
        assert_eq!(m1.boundary, 210);
        assert_eq!(&m1.source[..150], &s.outer[..]);
        assert_eq!(&m1.target[150..210], &t.holes[0][..]);
    }

    #[test]
    fn without_crossing_reduction_still_valid_with_more_steiner_points() {
        let (s, t) = region_pair("icon-heart", "icon-star", 150, 0);
        let off = OverlayOptions {
            reduce_crossings: false,
            ..OverlayOptions::default()
        };
        let (m_off, st_off) = initial_mesh_with(&s, &t, &off).unwrap();
        check_mesh(&m_off, &s, &t).unwrap();
        let (_, st_on) = mesh_ok(&s, &t);
        assert!(
            st_on.crossings < st_off.crossings,
            "{st_on:?} vs {st_off:?}"
        );
    }

    #[test]
    fn cell_without_a_valid_apex_gets_a_centroid_fan() {
        // In A a regular decagon; in B a star-shaped decagon (found by search) in which no
        // corner sees all others, while the vertex mean does.
        let radii = [1.0, 0.849, 1.0, 0.245, 1.0, 0.222, 1.0, 0.286, 1.0, 0.546];
        let a = circle(10, dvec2(0.0, 0.0), 1.0, 0.0);
        let b: Vec<DVec2> = (0..10)
            .map(|k| {
                let t = std::f64::consts::TAU * k as f64 / 10.0;
                radii[k] * dvec2(t.cos(), t.sin())
            })
            .collect();
        let apex_ok = (0..10)
            .any(|s| (1..9).all(|t| orient(b[s], b[(s + t) % 10], b[(s + t + 1) % 10]) > 0.0));
        assert!(!apex_ok);
        let cell: Vec<u32> = (0..10).collect();
        let mut out = CycleMesh {
            steiner_a: vec![],
            steiner_b: vec![],
            tris: vec![],
        };
        fan_cell(&a, &b, &cell, &mut out).unwrap();
        assert_eq!((out.tris.len(), out.steiner_a.len()), (10, 1));
        let mean = b.iter().copied().sum::<DVec2>() / 10.0;
        assert!((out.steiner_b[0] - mean).length() < 1e-12 && out.steiner_a[0].length() < 1e-12);
        for t in &out.tris {
            for (g, st) in [(&a, &out.steiner_a), (&b, &out.steiner_b)] {
                let p = |i: u32| {
                    if i < 10 {
                        g[i as usize]
                    } else {
                        st[i as usize - 10]
                    }
                };
                assert!(clearly_positive(p(t[0]), p(t[1]), p(t[2])));
            }
        }
    }

    #[test]
    fn glyph_and_icon_pairs() {
        for (a, b) in [
            ("glyph-O", "glyph-D"),
            ("glyph-B", "glyph-8"),
            ("glyph-A", "glyph-R"),
            ("icon-heart", "icon-star"),
            ("glyph-C", "icon-moon"),
            ("glyph-e", "glyph-O"),
        ] {
            let (s, t) = region_pair(a, b, 200, 100);
            let (m, st) = mesh_ok(&s, &t);
            eprintln!(
                "{a} <-> {b}: {} vertices ({} Steiner), {} triangles, {} crossings",
                m.source.len(),
                m.source.len() - m.boundary,
                m.triangles.len(),
                st.crossings
            );
        }
    }

    use proptest::prelude::*;

    fn stars(n: std::ops::Range<usize>) -> impl Strategy<Value = (Vec<DVec2>, Vec<DVec2>, usize)> {
        n.prop_flat_map(|n| {
            (
                prop::collection::vec(0.15f64..1.0, n),
                prop::collection::vec(-1.0f64..1.0, n),
                prop::collection::vec(0.15f64..1.0, n),
                prop::collection::vec(-1.0f64..1.0, n),
                0..n,
            )
        })
        .prop_map(|(r1, j1, r2, j2, shift)| (star(&r1, &j1), star(&r2, &j2), shift))
    }

    fn shifted(mut r: Vec<DVec2>, k: usize) -> Vec<DVec2> {
        let n = r.len();
        r.rotate_left(k % n);
        r
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        #[test]
        fn random_star_pairs_mesh((a, b, shift) in stars(3..60)) {
            mesh_ok(&simple(a), &simple(shifted(b, shift)));
        }

        #[test]
        fn random_regions_with_holes(
            (a, b, shift) in stars(8..40),
            (h1, h2, hshift) in stars(3..16),
            c1 in (-0.25f64..0.25, -0.25f64..0.25),
            c2 in (-0.25f64..0.25, -0.25f64..0.25),
            two in any::<bool>(),
        ) {
            // Outer rings: stars with radii at least 0.7; holes: small stars (radius <= 0.12)
            // inside the disc of radius 0.45, so they stay inside and apart.
            let grow = |r: Vec<DVec2>| -> Vec<DVec2> { r.into_iter().map(|p| p * 0.6 + p.normalize() * 0.6).collect() };
            let hole = |r: &[DVec2], c: DVec2, k: usize| -> Vec<DVec2> {
                let mut h: Vec<DVec2> = r.iter().map(|&p| c + p * 0.12).collect();
                // Holes run clockwise, whichever way the generated star ran.
                let twice_area: f64 = (0..h.len())
                    .map(|i| h[i].perp_dot(h[(i + 1) % h.len()]))
                    .sum();
                if twice_area > 0.0 {
                    h.reverse();
                }
                shifted(h, k)
            };
            let (o1, o2) = (grow(a), shifted(grow(b), shift));
            let (d1, d2) = (dvec2(c1.0, c1.1), dvec2(c2.0, c2.1));
            let mut s = Region { outer: o1, holes: vec![hole(&h1, d1, 0)] };
            let mut t = Region { outer: o2, holes: vec![hole(&h2, d2, hshift)] };
            if two {
                let far = |d: DVec2| if d.x > 0.0 { dvec2(-0.33, -d.y) } else { dvec2(0.33, -d.y) };
                s.holes.push(hole(&h2, far(d1), 0));
                t.holes.push(hole(&h1, far(d2), hshift));
            }
            mesh_ok(&s, &t);
        }

        #[test]
        fn star_against_its_mirror((a, _, shift) in stars(3..60)) {
            mesh_ok(&simple(a.clone()), &simple(shifted(mirror(&a), shift)));
        }

        #[test]
        fn spiral_against_star(half in 10usize..50, turns in 0.3f64..2.5, (_, b, shift) in stars(20..21)) {
            // At least 12 points per turn keep the sampled spiral simple.
            let s = spiral(2 * half, turns.min(half as f64 / 12.0));
            let radii: Vec<f64> = (0..2 * half).map(|k| b[k % b.len()].length()).collect();
            let jit: Vec<f64> = (0..2 * half).map(|k| (k as f64 * 0.7).sin()).collect();
            let t = star(&radii, &jit);
            mesh_ok(&simple(s.clone()), &simple(shifted(t, shift)));
            mesh_ok(&simple(s.clone()), &simple(shifted(mirror(&s), shift)));
        }

        #[test]
        fn comb_against_blob_and_mirror(
            teeth in 2usize..9,
            shift in 0usize..40,
            r in prop::collection::vec(0.15f64..1.0, 38),
            j in prop::collection::vec(-1.0f64..1.0, 38),
        ) {
            let c = comb(teeth);
            let n = c.len();
            let blob = star(&r[..n], &j[..n]);
            mesh_ok(&simple(c.clone()), &simple(shifted(blob, shift)));
            mesh_ok(&simple(c.clone()), &simple(shifted(mirror(&c), shift)));
            let s = spiral(n + n % 2, 1.5);
            if s.len() == n {
                mesh_ok(&simple(c), &simple(shifted(s, shift)));
            }
        }
    }
}
