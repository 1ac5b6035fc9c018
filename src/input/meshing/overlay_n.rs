//! The guaranteed-valid initial compatible mesh of N shapes: the overlay of all N shapes' own
//! triangulations in one common domain.
//!
//! The N regions are cut into one boundary cycle of corresponding points (holes bridged in
//! every shape, [`crate::input::meshing::bridge`]); each shape's cycle is triangulated on its
//! own (`T_0`, then every `T_k` keeping the diagonals of `T_0` it can), and each `T_k` is
//! flipped towards fewer crossings with all the others. The common domain `D` is a strictly
//! convex polygon with the cycle's points at integer coordinates: there every `T_k` is a
//! straight triangulation, and the map `φ_k` from `D` to shape `k`, affine on each `T_k`
//! triangle, is a homeomorphism. The arrangement of all N triangulations' diagonals in `D`
//! is built exactly (each crossing a rational point; its order along a diagonal compared in
//! `i128`), so its cells are convex polygons of `D`, each inside one triangle of every `T_k`;
//! `φ_k` is affine on a cell, so the cell is convex in every shape. Every crossing gets the
//! position `φ_k(x)` in shape `k` (exact barycentric coordinates, rounded once), and each
//! cell is fanned so that its triangles are clearly positive in all N shapes (or around a
//! new vertex at its vertex mean, which every `φ_k` maps to the image's mean).
//!
//! For two shapes the pair overlay ([`crate::input::meshing::initial_mesh`]) is used instead
//! (it places crossings by rank, which spaces them better); this module serves N ≥ 3.

use std::collections::HashMap;

use glam::DVec2;

use crate::input::meshing::bridge::build_cycle_n;
use crate::input::meshing::error::MeshError;
use crate::input::meshing::geom::clearly_positive;
use crate::input::meshing::overlay::{
    CycleTri, FastHash, OverlayOptions, ROUNDS, crossings_with, fan_cell_in, output_vertex,
    reduce_crossings_n, triangulate_cycle, triangulate_like,
};
use crate::input::meshing::polygon::delaunay_flips;
use crate::input::meshing::validate::validate_pair;
use crate::input::meshing::{CompatibleShapes, MAX_STEINER_VERTICES, Region};

/// Each shape's own triangulation of the cycle, flipped towards fewer crossings with all
/// the others, then fattened where that costs no crossings.
fn triangulations(pts: &[Vec<DVec2>], opts: &OverlayOptions) -> Result<Vec<CycleTri>, MeshError> {
    let n = pts[0].len();
    let first = triangulate_cycle(&pts[0])?;
    let mut ts = Vec::with_capacity(pts.len());
    for p in &pts[1..] {
        ts.push(triangulate_like(p, &first)?);
    }
    ts.insert(0, first);
    let rounds = if opts.reduce_crossings { ROUNDS } else { 0 };
    for _ in 0..rounds {
        let mut any = false;
        for k in 0..ts.len() {
            let mut tris = ts[k].tris.clone();
            let others: Vec<&CycleTri> =
                (0..ts.len()).filter(|&o| o != k).map(|o| &ts[o]).collect();
            if reduce_crossings_n(&pts[k], &mut tris, &others, opts.min_flip_quality) {
                any = true;
                ts[k] = CycleTri::new(n, tris);
            }
        }
        if !any {
            break;
        }
    }
    for k in 0..ts.len() {
        let mut tris = ts[k].tris.clone();
        let others: Vec<&CycleTri> = (0..ts.len()).filter(|&o| o != k).map(|o| &ts[o]).collect();
        delaunay_flips(&pts[k], &mut tris, |u, v, a, b| {
            let now = crossings_with(&others, u.min(v), u.max(v), usize::MAX);
            crossings_with(&others, a.min(b), a.max(b), now + 1) <= now
        });
        ts[k] = CycleTri::new(n, tris);
    }
    Ok(ts)
}

/// Radius of the common domain's circle: coordinates stay below 2^29, so every cross product
/// of coordinate differences is below 2^61 and every product of two below 2^122 (`i128`).
const DOMAIN_RADIUS: f64 = (1u64 << 28) as f64;

/// Twice the signed area of integer triangle `abc`, exactly.
fn orient_i(a: [i64; 2], b: [i64; 2], c: [i64; 2]) -> i128 {
    let (ux, uy) = ((b[0] - a[0]) as i128, (b[1] - a[1]) as i128);
    let (vx, vy) = ((c[0] - a[0]) as i128, (c[1] - a[1]) as i128);
    ux * vy - uy * vx
}

/// The common domain: the cycle's `n` points on a circle at integer coordinates, at angles
/// mixing equal steps with the shapes' mean arc length (`uniform` = equal steps only), or
/// `None` if rounding left them not strictly convex.
fn domain(pts: &[Vec<DVec2>], uniform: bool) -> Option<Vec<[i64; 2]>> {
    let n = pts[0].len();
    let mut frac = vec![0.0; n];
    if !uniform {
        for p in pts {
            let len: Vec<f64> = (0..n).map(|i| (p[(i + 1) % n] - p[i]).length()).collect();
            let total: f64 = len.iter().sum::<f64>().max(f64::MIN_POSITIVE);
            let mut acc = 0.0;
            for i in 0..n {
                frac[i] += acc / total / pts.len() as f64;
                acc += len[i];
            }
        }
    }
    let d: Vec<[i64; 2]> = (0..n)
        .map(|i| {
            let f = if uniform {
                i as f64 / n as f64
            } else {
                0.5 * (i as f64 / n as f64) + 0.5 * frac[i]
            };
            let a = std::f64::consts::TAU * f;
            [
                (DOMAIN_RADIUS * a.cos()).round() as i64,
                (DOMAIN_RADIUS * a.sin()).round() as i64,
            ]
        })
        .collect();
    (0..n)
        .all(|i| orient_i(d[i], d[(i + 1) % n], d[(i + 2) % n]) > 0)
        .then_some(d)
}

/// A crossing on a chord: the other chord, and the parameter `num / den` (`den > 0`) along
/// this chord from its smaller end.
#[derive(Clone, Copy)]
struct Hit {
    other: u32,
    num: i128,
    den: i128,
}

/// Parameter along chord `a → b` where it meets chord `c → e` (they cross properly).
fn param(a: [i64; 2], b: [i64; 2], c: [i64; 2], e: [i64; 2]) -> (i128, i128) {
    let cr = |u: [i64; 2], v: [i64; 2]| u[0] as i128 * v[1] as i128 - u[1] as i128 * v[0] as i128;
    let sub = |u: [i64; 2], v: [i64; 2]| [u[0] - v[0], u[1] - v[1]];
    let (num, den) = (cr(sub(c, a), sub(e, c)), cr(sub(b, a), sub(e, c)));
    if den < 0 { (-num, -den) } else { (num, den) }
}

/// Union-find root with path halving.
fn find(p: &mut [u32], mut x: u32) -> u32 {
    while p[x as usize] != x {
        p[x as usize] = p[p[x as usize] as usize];
        x = p[x as usize];
    }
    x
}

/// The overlay of N triangulations of one cycle, triangulated: ids `< n` are cycle
/// positions, ids `n + s` Steiner points with positions `steiner[k][s]` in shape `k`.
pub(crate) struct CycleMeshN {
    pub(crate) steiner: Vec<Vec<DVec2>>,
    pub(crate) tris: Vec<[u32; 3]>,
    /// Crossings of the triangulations (distinct points).
    pub(crate) crossings: usize,
}

/// Builds the overlay of `ts` (triangulation `k` in geometry `pts[k]`) in the common domain
/// `d` (see the module docs).
fn overlay_n(pts: &[Vec<DVec2>], ts: &[CycleTri], d: &[[i64; 2]]) -> Result<CycleMeshN, MeshError> {
    let degenerate = |what: &str| MeshError::Degenerate {
        what: format!("N-shape overlay: {what}"),
    };
    let ns = ts.len();
    let n = d.len();
    // Chords: every diagonal of every triangulation, once, with its owners.
    let mut chords: Vec<(u32, u32)> = ts.iter().flat_map(|t| t.diagonals()).collect();
    chords.sort_unstable();
    chords.dedup();
    let id: HashMap<(u32, u32), u32, FastHash> = chords
        .iter()
        .enumerate()
        .map(|(k, &e)| (e, k as u32))
        .collect();
    let nc = chords.len();
    let mut member = vec![false; nc * ns];
    for (k, t) in ts.iter().enumerate() {
        for e in t.diagonals() {
            member[id[&e] as usize * ns + k] = true;
        }
    }
    let chord_of = |x: u32, y: u32| id.get(&(x.min(y), x.max(y))).copied();
    // Crossings along each chord, sorted by exact parameter (CSR).
    let mut start = vec![0u32; nc + 1];
    let mut hits: Vec<Hit> = Vec::new();
    let mut crossed: Vec<u32> = Vec::new();
    for (c, &(i, j)) in chords.iter().enumerate() {
        crossed.clear();
        let mut bad = false;
        for (k, t) in ts.iter().enumerate() {
            if member[c * ns + k] {
                continue;
            }
            t.walk(
                i,
                j,
                |_, x, y| {
                    match chord_of(x, y) {
                        Some(e) => crossed.push(e),
                        None => bad = true,
                    }
                    true
                },
                |_| {},
            );
        }
        if bad {
            return Err(degenerate("a walk crossed a non-diagonal"));
        }
        crossed.sort_unstable();
        crossed.dedup();
        let from = hits.len();
        for &e in &crossed {
            let (a, b) = chords[e as usize];
            let (num, den) = param(d[i as usize], d[j as usize], d[a as usize], d[b as usize]);
            if den == 0 || num <= 0 || num >= den {
                return Err(degenerate("crossing chords that do not cross"));
            }
            hits.push(Hit { other: e, num, den });
        }
        hits[from..].sort_by(|x, y| {
            (x.num * y.den)
                .cmp(&(y.num * x.den))
                .then(x.other.cmp(&y.other))
        });
        if hits.len() > 2 * MAX_STEINER_VERTICES {
            return Err(MeshError::TooComplex {
                limit: MAX_STEINER_VERTICES,
            });
        }
        start[c + 1] = hits.len() as u32;
    }
    // Vertices: the two slots of a crossing are one point, and so are equal parameters along
    // one chord (three or more chords through one point).
    let total = hits.len();
    let mut parent: Vec<u32> = (0..total as u32).collect();
    let mut first_slot: HashMap<(u32, u32), u32, FastHash> =
        HashMap::with_capacity_and_hasher(total / 2 + 1, FastHash);
    for c in 0..nc {
        let (lo, hi) = (start[c] as usize, start[c + 1] as usize);
        for s in lo..hi {
            let e = hits[s].other;
            let key = ((c as u32).min(e), (c as u32).max(e));
            match first_slot.get(&key) {
                Some(&o) => {
                    let (ra, rb) = (find(&mut parent, s as u32), find(&mut parent, o));
                    parent[ra.max(rb) as usize] = ra.min(rb);
                }
                None => {
                    first_slot.insert(key, s as u32);
                }
            }
            if s > lo && hits[s].num * hits[s - 1].den == hits[s - 1].num * hits[s].den {
                let (ra, rb) = (find(&mut parent, s as u32), find(&mut parent, s as u32 - 1));
                parent[ra.max(rb) as usize] = ra.min(rb);
            }
        }
    }
    let mut vid = vec![u32::MAX; total];
    let mut root_id = vec![u32::MAX; total];
    let mut nv = 0u32;
    for (s, v) in vid.iter_mut().enumerate() {
        let r = find(&mut parent, s as u32) as usize;
        if root_id[r] == u32::MAX {
            root_id[r] = n as u32 + nv;
            nv += 1;
        }
        *v = root_id[r];
    }
    let nv = nv as usize;
    // Positions of the crossings in every shape: φ_k through the T_k triangle that holds it.
    let mut cross_pos: Vec<Vec<DVec2>> = vec![vec![DVec2::NAN; nv]; ns];
    let mut seq: Vec<(u32, u32)> = Vec::new();
    for (c, &(i, j)) in chords.iter().enumerate() {
        let (lo, hi) = (start[c] as usize, start[c + 1] as usize);
        if lo == hi {
            continue;
        }
        let (da, db) = (d[i as usize], d[j as usize]);
        for (k, t) in ts.iter().enumerate() {
            let p = &pts[k];
            if member[c * ns + k] {
                for s in lo..hi {
                    let x = &mut cross_pos[k][vid[s] as usize - n];
                    if x.is_nan() {
                        let tt = hits[s].num as f64 / hits[s].den as f64;
                        *x = p[i as usize].lerp(p[j as usize], tt);
                    }
                }
                continue;
            }
            seq.clear();
            let mut end = u32::MAX;
            t.walk(
                i,
                j,
                |tri, x, y| {
                    seq.push((tri, chord_of(x, y).unwrap_or(u32::MAX)));
                    true
                },
                |tri| end = tri,
            );
            if end == u32::MAX {
                return Err(degenerate("a walk did not reach its chord's end"));
            }
            seq.push((end, u32::MAX));
            let mut r = 0usize;
            let mut s = lo;
            while s < hi {
                let mut e = s + 1;
                while e < hi && hits[e].num * hits[s].den == hits[s].num * hits[e].den {
                    e += 1;
                }
                if hits[s..e].iter().any(|h| member[h.other as usize * ns + k]) {
                    r += 1;
                }
                if r >= seq.len() {
                    return Err(degenerate("crossings out of step with a walk"));
                }
                let x = &mut cross_pos[k][vid[s] as usize - n];
                if x.is_nan() {
                    let tri = t.tris[seq[r].0 as usize];
                    let (num, den) = (hits[s].num, hits[s].den);
                    let corner = |u: u32| d[u as usize];
                    let whole = orient_i(corner(tri[0]), corner(tri[1]), corner(tri[2]));
                    if whole <= 0 {
                        return Err(degenerate("a triangle is not positive in the domain"));
                    }
                    let mut q = DVec2::ZERO;
                    for m in 0..3 {
                        let (b, c2) = (corner(tri[(m + 1) % 3]), corner(tri[(m + 2) % 3]));
                        let (oa, ob) = (orient_i(da, b, c2), orient_i(db, b, c2));
                        let lam = (den * oa + num * (ob - oa)) as f64 / (den as f64 * whole as f64);
                        q += lam * p[tri[m] as usize];
                    }
                    *x = q;
                }
                s = e;
            }
        }
    }
    if cross_pos.iter().flatten().any(|p| !p.is_finite()) {
        return Err(degenerate("a crossing got no position"));
    }
    // The planar graph: chord pieces and cycle edges as half-edge pairs.
    let mut he_from: Vec<u32> = Vec::new();
    let mut he_to: Vec<u32> = Vec::new();
    let mut he_dir: Vec<[i64; 2]> = Vec::new();
    let mut add = |a: u32, b: u32, dir: [i64; 2]| {
        he_from.extend([a, b]);
        he_to.extend([b, a]);
        he_dir.extend([dir, [-dir[0], -dir[1]]]);
    };
    for i in 0..n {
        let j = (i + 1) % n;
        let (a, b) = (d[i], d[j]);
        add(i as u32, j as u32, [b[0] - a[0], b[1] - a[1]]);
    }
    for (c, &(i, j)) in chords.iter().enumerate() {
        let (a, b) = (d[i as usize], d[j as usize]);
        let dir = [b[0] - a[0], b[1] - a[1]];
        let mut prev = i;
        let mut s = start[c] as usize;
        while s < start[c + 1] as usize {
            if vid[s] != prev {
                add(prev, vid[s], dir);
                prev = vid[s];
            }
            s += 1;
        }
        add(prev, j, dir);
    }
    let nvert = n + nv;
    let mut out_start = vec![0u32; nvert + 1];
    for &f in &he_from {
        out_start[f as usize + 1] += 1;
    }
    for v in 0..nvert {
        out_start[v + 1] += out_start[v];
    }
    let mut fill = out_start.clone();
    let mut out = vec![0u32; he_from.len()];
    for (h, &f) in he_from.iter().enumerate() {
        out[fill[f as usize] as usize] = h as u32;
        fill[f as usize] += 1;
    }
    let half = |v: [i64; 2]| u8::from(!(v[1] > 0 || (v[1] == 0 && v[0] > 0)));
    let mut slot = vec![0u32; he_from.len()];
    for v in 0..nvert {
        let list = &mut out[out_start[v] as usize..out_start[v + 1] as usize];
        list.sort_by(|&x, &y| {
            let (a, b) = (he_dir[x as usize], he_dir[y as usize]);
            half(a).cmp(&half(b)).then_with(|| {
                let cr = a[0] as i128 * b[1] as i128 - a[1] as i128 * b[0] as i128;
                0.cmp(&cr)
            })
        });
        for (k, &h) in list.iter().enumerate() {
            slot[h as usize] = k as u32;
        }
    }
    let next = |h: u32| -> u32 {
        let tw = h ^ 1;
        let v = he_to[h as usize] as usize;
        let (lo, hi) = (out_start[v], out_start[v + 1]);
        let deg = hi - lo;
        out[(lo + (slot[tw as usize] + deg - 1) % deg) as usize]
    };
    // Faces: the outer one (left of the cycle edges run backwards) first, then the cells.
    let mut seen = vec![false; he_from.len()];
    let mut h = 1u32;
    while !seen[h as usize] {
        seen[h as usize] = true;
        h = next(h);
    }
    let mut mesh = CycleMeshN {
        steiner: cross_pos,
        tris: Vec::with_capacity(2 * nvert),
        crossings: nv,
    };
    let mut cell: Vec<u32> = Vec::new();
    for h0 in 0..he_from.len() as u32 {
        if seen[h0 as usize] {
            continue;
        }
        cell.clear();
        let mut h = h0;
        while !seen[h as usize] {
            seen[h as usize] = true;
            cell.push(he_from[h as usize]);
            h = next(h);
            if cell.len() > he_from.len() {
                return Err(degenerate("a face does not close"));
            }
        }
        if h != h0 {
            return Err(degenerate("a face does not close"));
        }
        fan_cell_n(pts, &cell, &mut mesh)?;
    }
    Ok(mesh)
}

/// Triangulates one convex cell (ids counter-clockwise) so that every triangle is clearly
/// positive in every shape (see [`fan_cell_in`]).
fn fan_cell_n(pts: &[Vec<DVec2>], cell: &[u32], out: &mut CycleMeshN) -> Result<(), MeshError> {
    let n = pts[0].len();
    if cell.len() < 3 {
        return Err(MeshError::Degenerate {
            what: "N-shape overlay: a cell with fewer than 3 corners".into(),
        });
    }
    let geo: Vec<Vec<DVec2>> = (0..pts.len())
        .map(|s| {
            cell.iter()
                .map(|&id| {
                    if (id as usize) < n {
                        pts[s][id as usize]
                    } else {
                        out.steiner[s][id as usize - n]
                    }
                })
                .collect()
        })
        .collect();
    let corners: Vec<&[DVec2]> = geo.iter().map(Vec::as_slice).collect();
    let centre = (n + out.steiner[0].len()) as u32;
    if let Some(c) = fan_cell_in(&corners, cell, centre, &mut out.tris)? {
        for (st, p) in out.steiner.iter_mut().zip(c) {
            st.push(p);
        }
    }
    Ok(())
}

/// How the N-shape overlay went (for diagnostics and measurements).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct OverlayStatsN {
    /// Points on the boundary cycle (ring points plus bridge copies).
    pub cycle_points: usize,
    /// Distinct crossing points of the N triangulations in the common domain.
    pub crossings: usize,
    /// Bridges (one per hole) that could not be straight in every shape and were routed.
    pub routed_bridges: usize,
}

/// Builds one triangulation of N corresponding regions that is valid in all of them (see the
/// module docs): vertices `0..boundary` are the ring points in the given order (the first
/// region's numbering, shared by all), the rest Steiner vertices with a position in each
/// shape. Every triangle is clearly counter-clockwise in every shape, every ring segment in
/// exactly one triangle, every other edge in two. Defects of region `k` are reported as
/// [`MeshError::InShapes`] against region 0.
pub fn initial_meshes(
    regions: &[&Region],
    opts: &OverlayOptions,
) -> Result<(CompatibleShapes, OverlayStatsN), MeshError> {
    if regions.is_empty() {
        return Err(MeshError::NoParts);
    }
    for (k, r) in regions.iter().enumerate() {
        validate_pair(regions[0], r).map_err(|e| MeshError::InShapes {
            shape: k,
            defect: Box::new(e),
        })?;
    }
    let cycle = build_cycle_n(regions)?;
    let ts = triangulations(&cycle.pos, opts)?;
    let mut last = None;
    for uniform in [false, true] {
        let Some(d) = domain(&cycle.pos, uniform) else {
            continue;
        };
        match overlay_n(&cycle.pos, &ts, &d).and_then(|cm| assemble(regions, &cycle, cm)) {
            Ok(x) => return Ok(x),
            Err(e) => last = Some(e),
        }
    }
    Err(last.unwrap_or(MeshError::Degenerate {
        what: "N-shape overlay: no strictly convex common domain".into(),
    }))
}

/// Renumbers the cycle mesh to output vertices and checks every triangle in every shape.
fn assemble(
    regions: &[&Region],
    cycle: &crate::input::meshing::bridge::CycleN,
    cm: CycleMeshN,
) -> Result<(CompatibleShapes, OverlayStatsN), MeshError> {
    let n = cycle.pos[0].len();
    let boundary = cycle.boundary;
    let extra = cycle.extra[0].len();
    let positions: Vec<Vec<DVec2>> = regions
        .iter()
        .enumerate()
        .map(|(k, r)| {
            let mut v: Vec<DVec2> = Vec::with_capacity(boundary + extra + cm.steiner[k].len());
            v.extend(r.outer.iter().chain(r.holes.iter().flatten()));
            v.extend(&cycle.extra[k]);
            v.extend(&cm.steiner[k]);
            v
        })
        .collect();
    let map = |id: u32| output_vertex(&cycle.vertex, boundary + extra, id);
    let triangles: Vec<[usize; 3]> = cm.tris.iter().map(|t| t.map(map)).collect();
    for t in &triangles {
        for p in &positions {
            if !clearly_positive(p[t[0]], p[t[1]], p[t[2]]) {
                return Err(MeshError::Degenerate {
                    what: format!("triangle {t:?} is not positive"),
                });
            }
        }
    }
    Ok((
        CompatibleShapes {
            positions,
            triangles,
            boundary,
        },
        OverlayStatsN {
            cycle_points: n,
            crossings: cm.crossings,
            routed_bridges: cycle.routed,
        },
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::input::meshing::Ring;
    use crate::input::meshing::testkit::*;
    use glam::dvec2;

    fn holed(outer: Ring, hole_at: DVec2, rng: &mut Rng, m: usize) -> Region {
        let mut h: Ring = random_star(rng, m, 0.6)
            .into_iter()
            .map(|p| hole_at + 0.15 * p)
            .collect();
        h.reverse();
        Region {
            outer: outer
                .into_iter()
                .map(|p| p * 0.5 + p.normalize() * 0.5)
                .collect(),
            holes: vec![h],
        }
    }

    /// A random non-star polygon: a star with some points pulled in past the centre line,
    /// a comb and a spiral, resampled to `n` points.
    fn non_star(rng: &mut Rng, n: usize, kind: usize) -> Ring {
        match kind % 3 {
            0 => {
                let c = comb(2 + rng.below(3));
                let s: Ring = resample(&c, n);
                s.into_iter()
                    .map(|p| p * 0.2 + dvec2(rng.unit() * 0.1, 0.0))
                    .collect()
            }
            1 => spiral(n + n % 2, 0.8 + rng.unit())[..n].to_vec(),
            _ => {
                // A "C": the ring of a star with a notch that reaches past the centre.
                let r: Vec<f64> = (0..n)
                    .map(|k| {
                        if k % 7 == 0 {
                            0.1
                        } else {
                            0.6 + 0.4 * rng.unit()
                        }
                    })
                    .collect();
                let j: Vec<f64> = (0..n).map(|_| rng.unit() - 0.5).collect();
                star(&r, &j)
            }
        }
    }

    #[test]
    fn random_star_triples_and_quadruples_are_valid_in_every_shape() {
        for seed in 0..12u64 {
            let mut rng = Rng(seed);
            let n = 8 + rng.below(50);
            let ns = 3 + (seed as usize % 2);
            let regions: Vec<Region> = (0..ns)
                .map(|_| {
                    let mut r = random_star(&mut rng, n, 0.15);
                    let k = rng.below(n);
                    r.rotate_left(k);
                    simple(r)
                })
                .collect();
            let refs: Vec<&Region> = regions.iter().collect();
            let (m, st) = initial_meshes(&refs, &OverlayOptions::default())
                .unwrap_or_else(|e| panic!("seed {seed}: {e}"));
            check_n(&m, &refs);
            assert!(st.cycle_points == n);
        }
    }

    #[test]
    fn random_regions_with_a_hole_in_three_and_four_shapes() {
        for seed in 0..10u64 {
            let mut rng = Rng(100 + seed);
            let (n, m) = (10 + rng.below(30), 4 + rng.below(10));
            let ns = 3 + (seed as usize % 2);
            let regions: Vec<Region> = (0..ns)
                .map(|_| {
                    let mut o = random_star(&mut rng, n, 0.5);
                    o.rotate_left(rng.below(n));
                    let at = dvec2(rng.unit() - 0.5, rng.unit() - 0.5) * 0.4;
                    let mut r = holed(o, at, &mut rng, m);
                    r.holes[0].rotate_left(rng.below(m));
                    r
                })
                .collect();
            let refs: Vec<&Region> = regions.iter().collect();
            let (mesh, _) = initial_meshes(&refs, &OverlayOptions::default())
                .unwrap_or_else(|e| panic!("seed {seed}: {e}"));
            check_n(&mesh, &refs);
        }
    }

    #[test]
    fn non_star_shapes_mix_with_stars() {
        for seed in 0..9u64 {
            let mut rng = Rng(200 + seed);
            let n = 30 + 2 * rng.below(15);
            let mut regions = vec![
                simple(non_star(&mut rng, n, seed as usize)),
                simple(random_star(&mut rng, n, 0.2)),
                simple(non_star(&mut rng, n, seed as usize + 1)),
            ];
            if seed % 2 == 1 {
                regions.push(simple(non_star(&mut rng, n, seed as usize + 2)));
            }
            for r in regions.iter_mut().skip(1) {
                r.outer.rotate_left(rng.below(n));
            }
            let refs: Vec<&Region> = regions.iter().collect();
            let (m, _) = initial_meshes(&refs, &OverlayOptions::default())
                .unwrap_or_else(|e| panic!("seed {seed}: {e}"));
            check_n(&m, &refs);
        }
    }

    #[test]
    fn glyph_triples_with_holes() {
        for names in [
            ["glyph-O", "glyph-D", "glyph-e"],
            ["glyph-B", "glyph-8", "glyph-B"],
        ] {
            let a = fixture_region(names[0], 150, 60);
            let mut rest: Vec<Region> = names[1..]
                .iter()
                .map(|nm| {
                    let mut r = fixture_region(nm, 150, 60);
                    r.outer = align_start(&r.outer, &a.outer);
                    for (h, l) in r.holes.iter_mut().zip(&a.holes) {
                        *h = align_start(h, l);
                    }
                    r
                })
                .collect();
            // The same glyph a second time, turned: its own ring shifted by a third.
            if names[2] == names[0] {
                rest[1].outer.rotate_left(50);
            }
            let mut regions = vec![a];
            regions.append(&mut rest);
            let refs: Vec<&Region> = regions.iter().collect();
            let (m, st) = initial_meshes(&refs, &OverlayOptions::default()).expect("meshes");
            check_n(&m, &refs);
            eprintln!("{names:?}: {} vertices, {st:?}", m.positions[0].len());
        }
    }

    #[test]
    fn a_defect_names_its_shape() {
        let a = simple(circle(12, dvec2(0.0, 0.0), 1.0, 0.0));
        let mut cw = circle(12, dvec2(0.0, 0.0), 1.0, 0.0);
        cw.reverse();
        let b = simple(cw);
        let e = initial_meshes(&[&a, &a, &b], &OverlayOptions::default()).expect_err("clockwise");
        assert!(matches!(e, MeshError::InShapes { shape: 2, .. }), "{e}");
        let short = simple(circle(10, dvec2(0.0, 0.0), 1.0, 0.0));
        let e = initial_meshes(&[&a, &short, &a], &OverlayOptions::default()).expect_err("count");
        assert!(matches!(e, MeshError::InShapes { shape: 1, .. }), "{e}");
    }
}
