//! Small geometric predicates shared by the meshing modules (plain `f64`; the callers keep
//! clear of near-degenerate configurations by relative tolerances where it matters).

use glam::DVec2;

/// Twice the signed area of triangle `abc` (positive when counter-clockwise).
#[inline]
pub(crate) fn orient(a: DVec2, b: DVec2, c: DVec2) -> f64 {
    (b - a).perp_dot(c - a)
}

/// Relative area below which a triangle is not trusted as positive: twice its area must
/// exceed this times its longest edge squared (a sine of about 1e-10 at the smallest angle),
/// so that every way of evaluating its orientation in `f64` agrees that it is positive.
pub(crate) const FLAT: f64 = 1e-10;

/// Whether triangle `abc` is counter-clockwise by a clear margin (see [`FLAT`]).
#[inline]
pub(crate) fn clearly_positive(a: DVec2, b: DVec2, c: DVec2) -> bool {
    let l = (b - a)
        .length_squared()
        .max((c - b).length_squared())
        .max((a - c).length_squared());
    orient(a, b, c) > FLAT * l && orient(b, c, a) > 0.0 && orient(c, a, b) > 0.0
}

/// Twice the signed (shoelace) area of a closed ring.
pub(crate) fn ring_area2(ring: &[DVec2]) -> f64 {
    let n = ring.len();
    (0..n).map(|i| ring[i].perp_dot(ring[(i + 1) % n])).sum()
}

/// Whether the closed segments `ab` and `cd` share at least one point: a bounding-box
/// rejection first (cheap, and the common case in the mesher's searches), then the exact test
/// [`crate::math::geometry::segments_meet`].
pub(crate) fn segments_meet(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> bool {
    if a.x.max(b.x) < c.x.min(d.x)
        || c.x.max(d.x) < a.x.min(b.x)
        || a.y.max(b.y) < c.y.min(d.y)
        || c.y.max(d.y) < a.y.min(b.y)
    {
        return false;
    }
    crate::math::geometry::segments_meet(a, b, c, d)
}

/// Relative clearance a diagonal or bridge must keep from every other boundary point: its
/// distance to the segment must exceed this times the segment's length.
pub(crate) const CLEARANCE: f64 = 1e-8;

/// Distance from `p` to the closed segment `ab`.
pub(crate) fn dist_to_segment(a: DVec2, b: DVec2, p: DVec2) -> f64 {
    let d = b - a;
    let l = d.length_squared();
    let t = if l > 0.0 {
        ((p - a).dot(d) / l).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + t * d)).length()
}

/// Even-odd point-in-polygon test (points exactly on the boundary may go either way).
pub(crate) fn point_in_ring(p: DVec2, ring: &[DVec2]) -> bool {
    let n = ring.len();
    let mut inside = false;
    let mut j = n - 1;
    for i in 0..n {
        let (a, b) = (ring[i], ring[j]);
        if (a.y > p.y) != (b.y > p.y) {
            let x = a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x);
            if p.x < x {
                inside = !inside;
            }
        }
        j = i;
    }
    inside
}

/// Whether direction `d` from a boundary vertex points strictly into the interior, where the
/// vertex has previous neighbour at offset `to_prev` and next neighbour at offset `to_next`
/// (interior on the left of the boundary). "Strictly" means by an angle whose sine exceeds
/// `1e-9`, so that directions along a (nearly) straight boundary never count as inside.
pub(crate) fn in_cone(to_prev: DVec2, to_next: DVec2, d: DVec2) -> bool {
    const SIN: f64 = 1e-9;
    let e1 = to_next;
    let e2 = to_prev;
    let left = |a: DVec2, b: DVec2| a.perp_dot(b) > SIN * a.length() * b.length();
    let turn = e1.perp_dot(e2);
    if left(e1, e2) {
        left(e1, d) && left(d, e2)
    } else if turn < 0.0 && !left(e2, e1) {
        // Nearly straight, bending slightly right: treat as straight.
        left(e1, d) && left(d, e2)
    } else if turn < 0.0 {
        left(e1, d) || left(d, e2)
    } else if e1.dot(e2) < 0.0 {
        left(e1, d) && left(d, e2)
    } else {
        // A spike (the two edges fold onto each other): every other direction is inside.
        left(e1, d) || left(d, e1)
    }
}

/// Mean-ratio quality of a triangle: 1 for equilateral, towards 0 for slivers, negative when
/// the triangle is inverted.
pub(crate) fn quality(a: DVec2, b: DVec2, c: DVec2) -> f64 {
    let s = (b - a).length_squared() + (c - b).length_squared() + (a - c).length_squared();
    if s <= 0.0 {
        return -1.0;
    }
    2.0 * 3f64.sqrt() * orient(a, b, c) / s
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::dvec2;

    #[test]
    fn segments_meet_cases() {
        let o = dvec2(0.0, 0.0);
        assert!(segments_meet(
            o,
            dvec2(2.0, 2.0),
            dvec2(0.0, 2.0),
            dvec2(2.0, 0.0)
        ));
        assert!(!segments_meet(
            o,
            dvec2(1.0, 1.0),
            dvec2(0.0, 2.0),
            dvec2(0.9, 1.2)
        ));
        // Touching at an end point, and collinear overlap.
        assert!(segments_meet(
            o,
            dvec2(2.0, 0.0),
            dvec2(1.0, 0.0),
            dvec2(1.0, 5.0)
        ));
        assert!(segments_meet(
            o,
            dvec2(2.0, 0.0),
            dvec2(1.0, 0.0),
            dvec2(3.0, 0.0)
        ));
        assert!(!segments_meet(
            o,
            dvec2(1.0, 0.0),
            dvec2(2.0, 0.0),
            dvec2(3.0, 0.0)
        ));
    }

    #[test]
    fn cone_convex_and_reflex() {
        // Convex corner of a CCW square at the origin: prev (0,1), next (1,0).
        let (p, n) = (dvec2(0.0, 1.0), dvec2(1.0, 0.0));
        assert!(in_cone(p, n, dvec2(1.0, 1.0)));
        assert!(!in_cone(p, n, dvec2(-1.0, 1.0)));
        assert!(!in_cone(p, n, dvec2(1.0, 0.0)));
        // Reflex: swap them; the interior is everything but the quarter.
        assert!(!in_cone(n, p, dvec2(1.0, 1.0)));
        assert!(in_cone(n, p, dvec2(-1.0, 1.0)));
        // Straight: prev (-1,0), next (1,0): interior is above.
        assert!(in_cone(dvec2(-1.0, 0.0), n, dvec2(0.0, 1.0)));
        assert!(!in_cone(dvec2(-1.0, 0.0), n, dvec2(0.0, -1.0)));
    }

    #[test]
    fn area_and_inside() {
        let sq = [
            dvec2(0.0, 0.0),
            dvec2(2.0, 0.0),
            dvec2(2.0, 2.0),
            dvec2(0.0, 2.0),
        ];
        assert_eq!(ring_area2(&sq), 8.0);
        assert!(point_in_ring(dvec2(1.0, 1.0), &sq));
        assert!(!point_in_ring(dvec2(3.0, 1.0), &sq));
        assert!((quality(sq[0], sq[1], dvec2(1.0, 3f64.sqrt())) - 1.0).abs() < 1e-12);
    }
}
