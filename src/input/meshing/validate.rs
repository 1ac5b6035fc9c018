//! Input validation: the two regions must correspond ring by ring and point by point, and
//! each must be a proper polygon with holes (no ring crossing or touching itself or another,
//! outer counter-clockwise, holes clockwise, strictly inside the outer ring and outside each
//! other). Cheap checks (counts, limits, finiteness) run first; the crossing test uses a
//! uniform grid so it stays near-linear for well-spread segments.

use glam::DVec2;

use crate::input::meshing::error::{MeshError, RingId};
use crate::input::meshing::geom::{orient, point_in_ring, ring_area2, segments_meet};
use crate::input::meshing::{MAX_BOUNDARY_POINTS, Region};
use crate::mesh::pair::Side;

fn ring_id(r: usize) -> RingId {
    if r == 0 {
        RingId::Outer
    } else {
        RingId::Hole(r - 1)
    }
}

/// The rings of a region, outer first.
pub(crate) fn rings(region: &Region) -> Vec<&[DVec2]> {
    std::iter::once(region.outer.as_slice())
        .chain(region.holes.iter().map(|h| h.as_slice()))
        .collect()
}

/// Checks that `source` and `target` are a valid corresponding pair.
pub(crate) fn validate_pair(source: &Region, target: &Region) -> Result<(), MeshError> {
    if source.holes.len() != target.holes.len() {
        return Err(MeshError::HoleCountMismatch {
            source_holes: source.holes.len(),
            target_holes: target.holes.len(),
        });
    }
    let (rs, rt) = (rings(source), rings(target));
    for (r, (a, b)) in rs.iter().zip(&rt).enumerate() {
        if a.len() != b.len() {
            return Err(MeshError::PointCountMismatch {
                ring: ring_id(r),
                source_points: a.len(),
                target_points: b.len(),
            });
        }
    }
    let total: usize = rs.iter().map(|r| r.len()).sum();
    if total > MAX_BOUNDARY_POINTS {
        return Err(MeshError::TooManyPoints {
            points: total,
            limit: MAX_BOUNDARY_POINTS,
        });
    }
    for (shape, rr) in [(Side::Source, &rs), (Side::Target, &rt)] {
        validate_shape(shape, rr)?;
    }
    Ok(())
}

/// Checks one shape's rings (outer first).
fn validate_shape(shape: Side, rings: &[&[DVec2]]) -> Result<(), MeshError> {
    for (r, ring) in rings.iter().enumerate() {
        if ring.len() < 3 {
            return Err(MeshError::TooFewPoints {
                shape,
                ring: ring_id(r),
                points: ring.len(),
            });
        }
        if let Some(point) = ring.iter().position(|p| !p.is_finite()) {
            return Err(MeshError::NonFinite {
                shape,
                ring: ring_id(r),
                point,
            });
        }
    }
    for (r, ring) in rings.iter().enumerate() {
        let n = ring.len();
        if let Some(segment) = (0..n).find(|&i| ring[i] == ring[(i + 1) % n]) {
            return Err(MeshError::ZeroLengthSegment {
                shape,
                ring: ring_id(r),
                segment,
            });
        }
    }
    if let Some((ra, sa, rb, sb)) = find_crossing(rings) {
        return Err(MeshError::Crossing {
            shape,
            ring_a: ring_id(ra),
            segment_a: sa,
            ring_b: ring_id(rb),
            segment_b: sb,
        });
    }
    for (r, ring) in rings.iter().enumerate() {
        let a = ring_area2(ring);
        if (r == 0 && a <= 0.0) || (r > 0 && a >= 0.0) {
            return Err(MeshError::WrongOrientation {
                shape,
                ring: ring_id(r),
            });
        }
    }
    // No ring meets another, so one point of each hole decides containment.
    for (h, hole) in rings.iter().enumerate().skip(1) {
        if !point_in_ring(hole[0], rings[0]) {
            return Err(MeshError::HoleOutside { shape, hole: h - 1 });
        }
        for (o, other) in rings.iter().enumerate().skip(1) {
            if o != h && point_in_ring(hole[0], other) {
                return Err(MeshError::NestedHoles {
                    shape,
                    inner: h - 1,
                    outer: o - 1,
                });
            }
        }
    }
    Ok(())
}

/// Whether segments `i` and `j` of one ring of `n` points are neighbours that fold back onto
/// each other (or, for non-neighbours, simply meet).
fn pair_bad(ring_a: &[DVec2], i: usize, ring_b: &[DVec2], j: usize, same: bool) -> bool {
    let (a0, a1) = (ring_a[i], ring_a[(i + 1) % ring_a.len()]);
    let (b0, b1) = (ring_b[j], ring_b[(j + 1) % ring_b.len()]);
    if same {
        let n = ring_a.len();
        let (next, prev) = ((i + 1) % n == j, (j + 1) % n == i);
        if next && prev {
            // A two-segment ring cannot occur (n >= 3); treat like neighbours.
            return false;
        }
        if next {
            // a0 -> a1 = b0 -> b1: bad only if b1 folds back onto segment a.
            return orient(a0, a1, b1) == 0.0 && (a1 - a0).dot(b1 - b0) < 0.0;
        }
        if prev {
            return orient(b0, b1, a1) == 0.0 && (b1 - b0).dot(a1 - a0) < 0.0;
        }
    }
    segments_meet(a0, a1, b0, b1)
}

/// Finds two segments of the rings that meet (other than neighbours at their shared point).
/// Returns (ring, segment, ring, segment) with the first pair in grid order.
pub(crate) fn find_crossing(rings: &[&[DVec2]]) -> Option<(usize, usize, usize, usize)> {
    let total: usize = rings.iter().map(|r| r.len()).sum();
    let (mut lo, mut hi) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
    for p in rings.iter().flat_map(|r| r.iter()) {
        lo = lo.min(*p);
        hi = hi.max(*p);
    }
    let g = ((total as f64).sqrt().ceil() as usize).clamp(1, 512);
    let ext = (hi - lo).max(DVec2::splat(f64::MIN_POSITIVE));
    let cell = |p: DVec2| -> (usize, usize) {
        let t = (p - lo) / ext * g as f64;
        ((t.x as usize).min(g - 1), (t.y as usize).min(g - 1))
    };
    let mut buckets: Vec<Vec<(u32, u32)>> = vec![Vec::new(); g * g];
    for (r, ring) in rings.iter().enumerate() {
        let n = ring.len();
        for i in 0..n {
            let (a, b) = (ring[i], ring[(i + 1) % n]);
            let (c0, c1) = (cell(a.min(b)), cell(a.max(b)));
            for y in c0.1..=c1.1 {
                for x in c0.0..=c1.0 {
                    buckets[y * g + x].push((r as u32, i as u32));
                }
            }
        }
    }
    let mut best: Option<(usize, usize, usize, usize)> = None;
    for bucket in &buckets {
        for (k, &(ra, sa)) in bucket.iter().enumerate() {
            for &(rb, sb) in &bucket[k + 1..] {
                let (ra, sa, rb, sb) = (ra as usize, sa as usize, rb as usize, sb as usize);
                let key = if (ra, sa) < (rb, sb) {
                    (ra, sa, rb, sb)
                } else {
                    (rb, sb, ra, sa)
                };
                if best.is_some_and(|b| b <= key) {
                    continue;
                }
                if pair_bad(rings[ra], sa, rings[rb], sb, ra == rb) {
                    best = Some(key);
                }
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::dvec2;

    fn brute(rings: &[&[DVec2]]) -> Option<(usize, usize, usize, usize)> {
        let mut segs = Vec::new();
        for (r, ring) in rings.iter().enumerate() {
            for i in 0..ring.len() {
                segs.push((r, i));
            }
        }
        for (k, &(ra, sa)) in segs.iter().enumerate() {
            for &(rb, sb) in &segs[k + 1..] {
                if pair_bad(rings[ra], sa, rings[rb], sb, ra == rb) {
                    return Some((ra, sa, rb, sb));
                }
            }
        }
        None
    }

    #[test]
    fn bowtie_is_found() {
        let r = [
            dvec2(0.0, 0.0),
            dvec2(1.0, 1.0),
            dvec2(1.0, 0.0),
            dvec2(0.0, 1.0),
        ];
        assert_eq!(find_crossing(&[&r]), Some((0, 0, 0, 2)));
        assert_eq!(brute(&[&r]), Some((0, 0, 0, 2)));
    }

    #[test]
    fn grid_agrees_with_brute_force_on_random_rings() {
        // A deterministic LCG: random 8-gons, some simple, some not.
        let mut s: u64 = 12345;
        let mut rnd = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let (mut simple, mut crossing) = (0, 0);
        for _ in 0..300 {
            let r: Vec<DVec2> = (0..8).map(|_| dvec2(rnd(), rnd())).collect();
            let h: Vec<DVec2> = (0..4)
                .map(|_| dvec2(rnd() * 0.3 + 0.3, rnd() * 0.3 + 0.3))
                .collect();
            let rings: [&[DVec2]; 2] = [&r, &h];
            let (g, b) = (find_crossing(&rings), brute(&rings));
            assert_eq!(g.is_some(), b.is_some());
            if let Some(k) = g {
                assert!(pair_bad(rings[k.0], k.1, rings[k.2], k.3, k.0 == k.2));
                crossing += 1;
            } else {
                simple += 1;
            }
        }
        assert!(simple > 0 && crossing > 0);
    }

    #[test]
    fn fold_back_is_a_crossing() {
        let r = [
            dvec2(0.0, 0.0),
            dvec2(2.0, 0.0),
            dvec2(1.0, 0.0),
            dvec2(1.0, 1.0),
        ];
        assert!(find_crossing(&[&r]).is_some());
    }

    use crate::input::meshing::{MeshError as E, RingId, initial_mesh};
    use crate::mesh::pair::Side;

    fn sq(c: DVec2, r: f64) -> Vec<DVec2> {
        vec![
            c + dvec2(-r, -r),
            c + dvec2(r, -r),
            c + dvec2(r, r),
            c + dvec2(-r, r),
        ]
    }
    fn cw(mut v: Vec<DVec2>) -> Vec<DVec2> {
        v.reverse();
        v
    }
    fn region(outer: Vec<DVec2>, holes: Vec<Vec<DVec2>>) -> Region {
        Region { outer, holes }
    }

    #[test]
    fn bad_inputs_name_their_defect() {
        let o = dvec2(0.0, 0.0);
        let good = region(sq(o, 2.0), vec![cw(sq(o, 0.5))]);
        let plain = region(sq(o, 2.0), vec![]);
        assert_eq!(
            initial_mesh(&good, &plain),
            Err(E::HoleCountMismatch {
                source_holes: 1,
                target_holes: 0
            })
        );
        let mut five = good.clone();
        five.holes[0].insert(1, dvec2(0.0, -0.5));
        assert_eq!(
            initial_mesh(&good, &five),
            Err(E::PointCountMismatch {
                ring: RingId::Hole(0),
                source_points: 4,
                target_points: 5
            })
        );
        let bowtie = region(
            vec![o, dvec2(1.0, 1.0), dvec2(1.0, 0.0), dvec2(0.0, 1.0)],
            vec![],
        );
        let quad = region(sq(o, 1.0), vec![]);
        assert_eq!(
            initial_mesh(&quad, &bowtie),
            Err(E::Crossing {
                shape: Side::Target,
                ring_a: RingId::Outer,
                segment_a: 0,
                ring_b: RingId::Outer,
                segment_b: 2
            })
        );
        // A hole poking through the outer ring.
        let poke = region(sq(o, 2.0), vec![cw(sq(dvec2(2.0, 0.0), 0.5))]);
        assert!(matches!(
            initial_mesh(&poke, &good),
            Err(E::Crossing {
                shape: Side::Source,
                ring_a: RingId::Outer,
                ring_b: RingId::Hole(0),
                ..
            })
        ));
        let outside = region(sq(o, 2.0), vec![cw(sq(dvec2(5.0, 0.0), 0.5))]);
        assert_eq!(
            initial_mesh(&good, &outside),
            Err(E::HoleOutside {
                shape: Side::Target,
                hole: 0
            })
        );
        let cw_outer = region(cw(sq(o, 2.0)), vec![cw(sq(o, 0.5))]);
        assert_eq!(
            initial_mesh(&cw_outer, &good),
            Err(E::WrongOrientation {
                shape: Side::Source,
                ring: RingId::Outer
            })
        );
        let ccw_hole = region(sq(o, 2.0), vec![sq(o, 0.5)]);
        assert_eq!(
            initial_mesh(&good, &ccw_hole),
            Err(E::WrongOrientation {
                shape: Side::Target,
                ring: RingId::Hole(0)
            })
        );
        let nested = region(sq(o, 3.0), vec![cw(sq(o, 2.0)), cw(sq(o, 0.5))]);
        let two = region(
            sq(o, 3.0),
            vec![cw(sq(dvec2(-1.5, 0.0), 0.5)), cw(sq(dvec2(1.5, 0.0), 0.5))],
        );
        assert_eq!(
            initial_mesh(&two, &nested),
            Err(E::NestedHoles {
                shape: Side::Target,
                inner: 1,
                outer: 0
            })
        );
        let tiny = region(vec![o, dvec2(1.0, 0.0)], vec![]);
        assert_eq!(
            initial_mesh(&tiny, &tiny),
            Err(E::TooFewPoints {
                shape: Side::Source,
                ring: RingId::Outer,
                points: 2
            })
        );
        let mut nan = quad.clone();
        nan.outer[2].y = f64::NAN;
        assert_eq!(
            initial_mesh(&quad, &nan),
            Err(E::NonFinite {
                shape: Side::Target,
                ring: RingId::Outer,
                point: 2
            })
        );
        let mut dup = quad.clone();
        dup.outer.insert(2, dup.outer[1]);
        let mut five_q = quad.clone();
        five_q.outer.insert(2, dvec2(1.0, 0.0));
        assert_eq!(
            initial_mesh(&dup, &five_q),
            Err(E::ZeroLengthSegment {
                shape: Side::Source,
                ring: RingId::Outer,
                segment: 1
            })
        );
        let big: Vec<DVec2> = (0..MAX_BOUNDARY_POINTS + 1)
            .map(|k| {
                let a = k as f64 / (MAX_BOUNDARY_POINTS + 1) as f64 * std::f64::consts::TAU;
                dvec2(a.cos(), a.sin())
            })
            .collect();
        let big = region(big, vec![]);
        assert_eq!(
            initial_mesh(&big, &big),
            Err(E::TooManyPoints {
                points: MAX_BOUNDARY_POINTS + 1,
                limit: MAX_BOUNDARY_POINTS
            })
        );
        // And the messages say what is wrong.
        let msg = initial_mesh(&quad, &bowtie).unwrap_err().to_string();
        assert_eq!(
            msg,
            "target boundary crosses itself: outer ring segment 0 meets outer ring segment 2"
        );
    }
}
