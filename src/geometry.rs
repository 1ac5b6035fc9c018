//! Small geometric helpers on point sets: centroids and spreads (in any dimension), signed
//! areas and bounding boxes (in the plane).

use glam::DVec2;

use crate::point::Point;

/// The mean of the points (the origin for an empty slice).
pub fn centroid<P: Point>(points: &[P]) -> P {
    if points.is_empty() {
        return P::ZERO;
    }
    let sum = points.iter().fold(P::ZERO, |a, &p| a + p);
    sum / points.len() as f64
}

/// Root-mean-square distance of the points from their centroid: the SPEC's scale `s`.
pub fn rms_radius<P: Point>(points: &[P]) -> f64 {
    if points.is_empty() {
        return 0.0;
    }
    let c = centroid(points);
    let sum: f64 = points.iter().map(|p| (*p - c).length_squared()).sum();
    (sum / points.len() as f64).sqrt()
}

/// sqrt(mean ‖aᵢ − bᵢ‖²): the plain RMS distance between two point lists of one length.
pub fn rms_distance(a: &[DVec2], b: &[DVec2]) -> f64 {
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

/// Signed area of triangle `t` of the vertex list `points`.
#[inline]
pub fn triangle_area(points: &[DVec2], t: [usize; 3]) -> f64 {
    signed_area(points[t[0]], points[t[1]], points[t[2]])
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
}
