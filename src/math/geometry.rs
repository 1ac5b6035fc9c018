//! Small geometric helpers on point sets: centroids and spreads (in any dimension), signed
//! areas, bounding boxes and the exact plane predicates (segment meeting, even-odd
//! point-in-polygon) that the outline, SVG and crossing checks share.

use glam::DVec2;

use crate::math::point::Point;

/// The mean of the points (the origin for an empty slice).
pub fn centroid<P: Point>(points: &[P]) -> P {
    if points.is_empty() {
        return P::ZERO;
    }
    let sum = points.iter().fold(P::ZERO, |a, &p| a + p);
    sum / points.len() as f64
}

/// Root-mean-square distance of the points from their centroid: the scale `s` of conventions §4.
pub fn rms_radius<P: Point>(points: &[P]) -> f64 {
    if points.is_empty() {
        return 0.0;
    }
    let c = centroid(points);
    let sum: f64 = points.iter().map(|p| (*p - c).length_squared()).sum();
    (sum / points.len() as f64).sqrt()
}

/// sqrt(mean ‖aᵢ − bᵢ‖²): the plain RMS distance between two point lists of one length.
pub fn rms_distance<P: Point>(a: &[P], b: &[P]) -> f64 {
    if a.is_empty() {
        return 0.0;
    }
    let sum: f64 = a
        .iter()
        .zip(b)
        .map(|(p, q)| (*p - *q).length_squared())
        .sum();
    (sum / a.len() as f64).sqrt()
}

/// Signed area of a closed polygon (shoelace, relative to its first point for precision far
/// from the origin): positive when counter-clockwise (y up), 0 for fewer than 3 points.
pub fn polygon_area(points: &[DVec2]) -> f64 {
    let n = points.len();
    if n < 3 {
        return 0.0;
    }
    let o = points[0];
    let twice: f64 = (1..n - 1)
        .map(|i| cross(points[i] - o, points[i + 1] - o))
        .sum();
    0.5 * twice
}

/// The area centroid and signed area of a polygon (its first point when the area is zero).
pub fn polygon_centroid(points: &[DVec2]) -> (DVec2, f64) {
    let n = points.len();
    let Some(&o) = points.first() else {
        return (DVec2::ZERO, 0.0);
    };
    let (mut sum, mut twice) = (DVec2::ZERO, 0.0);
    for i in 0..n {
        let (p, q) = (points[i] - o, points[(i + 1) % n] - o);
        let c = p.perp_dot(q);
        twice += c;
        sum += (p + q) * c;
    }
    if twice == 0.0 {
        return (o, 0.0);
    }
    (o + sum / (3.0 * twice), 0.5 * twice)
}

/// Distance from point `p` to the segment from `a` to `b`.
pub fn point_segment_distance(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let ab = b - a;
    let len2 = ab.length_squared();
    let t = if len2 > 0.0 {
        ((p - a).dot(ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a + t * ab - p).length()
}

/// The z component of the cross product `a × b`.
#[inline]
pub fn cross(a: DVec2, b: DVec2) -> f64 {
    a.x * b.y - a.y * b.x
}

/// Signed area of the triangle (a, b, c): positive when counter-clockwise (y up).
#[inline]
pub fn signed_area(a: DVec2, b: DVec2, c: DVec2) -> f64 {
    0.5 * cross(b - a, c - a)
}

/// True when `r`, collinear with `p` and `q`, lies within their bounding box.
#[inline]
fn within(p: DVec2, q: DVec2, r: DVec2) -> bool {
    r.x >= p.x.min(q.x) && r.x <= p.x.max(q.x) && r.y >= p.y.min(q.y) && r.y <= p.y.max(q.y)
}

/// True when the closed segments ab and cd meet (crossing, touching or overlapping), decided
/// exactly on the `f64` orientations (no tolerance).
pub fn segments_meet(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> bool {
    let orient = |p: DVec2, q: DVec2, r: DVec2| cross(q - p, r - p);
    let (d1, d2) = (orient(c, d, a), orient(c, d, b));
    let (d3, d4) = (orient(a, b, c), orient(a, b, d));
    let opposite = |u: f64, v: f64| (u > 0.0 && v < 0.0) || (u < 0.0 && v > 0.0);
    if opposite(d1, d2) && opposite(d3, d4) {
        return true;
    }
    (d1 == 0.0 && within(c, d, a))
        || (d2 == 0.0 && within(c, d, b))
        || (d3 == 0.0 && within(a, b, c))
        || (d4 == 0.0 && within(a, b, d))
}

/// Even-odd point-in-polygon test (points on the boundary count either way).
pub fn point_in_polygon(q: DVec2, poly: &[DVec2]) -> bool {
    let n = poly.len();
    let mut inside = false;
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        if (a.y > q.y) != (b.y > q.y) {
            let x = a.x + (q.y - a.y) / (b.y - a.y) * (b.x - a.x);
            if q.x < x {
                inside = !inside;
            }
        }
    }
    inside
}

/// Signed area of triangle `t` of the vertex list `points`.
#[inline]
pub fn triangle_area(points: &[DVec2], t: [usize; 3]) -> f64 {
    <DVec2 as Point>::triangle_area(points, t)
}

/// An axis-aligned bounding box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds {
    /// The smallest x and y.
    pub min: DVec2,
    /// The largest x and y.
    pub max: DVec2,
}

impl Bounds {
    /// The empty box, which any point enlarges.
    pub const EMPTY: Bounds = Bounds {
        min: DVec2::splat(f64::INFINITY),
        max: DVec2::splat(f64::NEG_INFINITY),
    };

    /// The box of a point set ([`Bounds::EMPTY`] for none).
    pub fn of(points: &[DVec2]) -> Bounds {
        points.iter().fold(Bounds::EMPTY, |b, p| b.with(*p))
    }

    /// This box grown to hold `p`.
    pub fn with(self, p: DVec2) -> Bounds {
        Bounds {
            min: self.min.min(p),
            max: self.max.max(p),
        }
    }

    /// The smallest box holding both.
    pub fn union(self, other: Bounds) -> Bounds {
        Bounds {
            min: self.min.min(other.min),
            max: self.max.max(other.max),
        }
    }

    /// True when no point was added.
    pub fn is_empty(&self) -> bool {
        !(self.min.x <= self.max.x && self.min.y <= self.max.y)
    }

    /// Width and height.
    pub fn size(&self) -> DVec2 {
        self.max - self.min
    }

    /// The centre point.
    pub fn center(&self) -> DVec2 {
        0.5 * (self.min + self.max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_square_spread_and_area() {
        let sq = [
            DVec2::new(0.0, 0.0),
            DVec2::new(2.0, 0.0),
            DVec2::new(2.0, 2.0),
            DVec2::new(0.0, 2.0),
        ];
        assert_eq!(centroid(&sq), DVec2::new(1.0, 1.0));
        // every corner is sqrt(2) from the centre
        assert!((rms_radius(&sq) - 2f64.sqrt()).abs() < 1e-15);
        assert_eq!(signed_area(sq[0], sq[1], sq[2]), 2.0);
        assert_eq!(signed_area(sq[0], sq[2], sq[1]), -2.0);
        let b = Bounds::of(&sq);
        assert_eq!(b.size(), DVec2::new(2.0, 2.0));
        assert!(Bounds::EMPTY.is_empty() && !b.is_empty());
    }

    #[test]
    fn segments_meet_when_crossing_touching_or_overlapping() {
        let v = DVec2::new;
        // Proper crossing, and a miss.
        assert!(segments_meet(
            v(0.0, 0.0),
            v(2.0, 2.0),
            v(0.0, 2.0),
            v(2.0, 0.0)
        ));
        assert!(!segments_meet(
            v(0.0, 0.0),
            v(1.0, 0.0),
            v(0.0, 1.0),
            v(1.0, 1.0)
        ));
        // An end point on the other segment, and a shared end point.
        assert!(segments_meet(
            v(0.0, 0.0),
            v(2.0, 0.0),
            v(1.0, 0.0),
            v(1.0, 1.0)
        ));
        assert!(segments_meet(
            v(0.0, 0.0),
            v(1.0, 0.0),
            v(1.0, 0.0),
            v(1.0, 1.0)
        ));
        // Collinear: overlapping meets, disjoint does not.
        assert!(segments_meet(
            v(0.0, 0.0),
            v(2.0, 0.0),
            v(1.0, 0.0),
            v(3.0, 0.0)
        ));
        assert!(!segments_meet(
            v(0.0, 0.0),
            v(1.0, 0.0),
            v(2.0, 0.0),
            v(3.0, 0.0)
        ));
    }

    #[test]
    fn point_in_polygon_by_even_odd() {
        let v = DVec2::new;
        let sq = [v(0.0, 0.0), v(2.0, 0.0), v(2.0, 2.0), v(0.0, 2.0)];
        assert!(point_in_polygon(v(1.0, 1.0), &sq));
        assert!(!point_in_polygon(v(3.0, 1.0), &sq));
        assert!(!point_in_polygon(v(1.0, -0.5), &sq));
        // The same square traversed clockwise gives the same answers.
        let cw: Vec<DVec2> = sq.iter().rev().copied().collect();
        assert!(point_in_polygon(v(1.0, 1.0), &cw));
        assert!(!point_in_polygon(v(-1.0, 1.0), &cw));
    }
}
