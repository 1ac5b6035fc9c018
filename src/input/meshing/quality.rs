//! Triangle quality figures of a triangulation in one shape: the smallest angle of every
//! triangle, and the minimum, 5th percentile and median of those over the mesh.
//!
//! The smallest angle is the measure that matters for a morph: a triangle with a tiny angle
//! has an ill-conditioned affine map (Surazhsky and Gotsman 2004 use the same max-min angle
//! criterion for compatible triangulations). Angles are computed with `atan2(|cross|, dot)`,
//! which stays accurate for nearly degenerate triangles, where `acos` of a cosine does not.

use glam::DVec2;

/// Angle, in degrees, under which a triangle counts as a sliver in [`Quality::below_2`].
pub const SLIVER_ANGLE: f64 = 2.0;

/// Quality figures of one triangulation in one shape (all angles in degrees).
///
/// The per-triangle measure is the triangle's smallest angle (0 for a triangle that is not
/// positively oriented). Percentiles use the nearest-rank rule: with the `n` smallest angles
/// sorted ascending, the `p`-th percentile is the value at (0-based) index `ceil(p·n/100) − 1`,
/// clamped to `0..n`; so `p5_angle` is a value that at least 5 % of the triangles do not exceed,
/// and `median_angle` is the lower median. An empty triangulation has every angle figure 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quality {
    /// Number of triangles measured.
    pub triangles: usize,
    /// Smallest angle anywhere in the mesh.
    pub min_angle: f64,
    /// 5th percentile (nearest rank) of the triangles' smallest angles.
    pub p5_angle: f64,
    /// Median (lower, nearest rank) of the triangles' smallest angles.
    pub median_angle: f64,
    /// Mean of the triangles' smallest angles.
    pub mean_angle: f64,
    /// Largest angle anywhere in the mesh.
    pub max_angle: f64,
    /// Triangles with an angle under [`SLIVER_ANGLE`] (2°), inverted ones included.
    pub below_2: usize,
    /// Triangles that are not positively oriented (zero or negative signed area).
    pub inverted: usize,
}

/// The three interior angles of triangle `abc`, in degrees, at `a`, `b` and `c`.
///
/// The angles do not depend on the orientation; a degenerate corner (coincident points)
/// gets angle 0.
pub fn triangle_angles(a: DVec2, b: DVec2, c: DVec2) -> [f64; 3] {
    let corner = |p: DVec2, q: DVec2, r: DVec2| {
        let u = q - p;
        let v = r - p;
        u.perp_dot(v).abs().atan2(u.dot(v)).to_degrees()
    };
    [corner(a, b, c), corner(b, c, a), corner(c, a, b)]
}

/// Twice the signed area of triangle `abc` (positive when counter-clockwise).
pub fn signed_area2(a: DVec2, b: DVec2, c: DVec2) -> f64 {
    (b - a).perp_dot(c - a)
}

/// The smallest angle of triangle `abc` in degrees, or 0 when it is not counter-clockwise.
pub fn smallest_angle(a: DVec2, b: DVec2, c: DVec2) -> f64 {
    if signed_area2(a, b, c) <= 0.0 {
        return 0.0;
    }
    let [x, y, z] = triangle_angles(a, b, c);
    x.min(y).min(z)
}

/// Nearest-rank `p`-th percentile (0 < p ≤ 100) of values already sorted ascending; 0 if empty.
pub fn percentile_sorted(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return 0.0;
    }
    let rank = (p / 100.0 * sorted.len() as f64).ceil() as usize;
    sorted[rank.clamp(1, sorted.len()) - 1]
}

/// Quality figures of `triangles` over `points` (see [`Quality`] for the definitions).
///
/// Panics if a triangle indexes outside `points`.
pub fn quality(points: &[DVec2], triangles: &[[usize; 3]]) -> Quality {
    let mut smallest = Vec::with_capacity(triangles.len());
    let mut max_angle: f64 = 0.0;
    let mut below_2 = 0;
    let mut inverted = 0;
    for &[i, j, k] in triangles {
        let (a, b, c) = (points[i], points[j], points[k]);
        let angles = triangle_angles(a, b, c);
        let positive = signed_area2(a, b, c) > 0.0;
        let min = if positive {
            angles[0].min(angles[1]).min(angles[2])
        } else {
            inverted += 1;
            0.0
        };
        max_angle = max_angle.max(angles[0]).max(angles[1]).max(angles[2]);
        if min < SLIVER_ANGLE {
            below_2 += 1;
        }
        smallest.push(min);
    }
    smallest.sort_by(f64::total_cmp);
    let mean_angle = if smallest.is_empty() {
        0.0
    } else {
        smallest.iter().sum::<f64>() / smallest.len() as f64
    };
    Quality {
        triangles: triangles.len(),
        min_angle: smallest.first().copied().unwrap_or(0.0),
        p5_angle: percentile_sorted(&smallest, 5.0),
        median_angle: percentile_sorted(&smallest, 50.0),
        mean_angle,
        max_angle,
        below_2,
        inverted,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-9
    }

    #[test]
    fn equilateral_has_sixty_degrees_everywhere() {
        let h = 3f64.sqrt() / 2.0;
        let pts = [DVec2::ZERO, DVec2::new(1.0, 0.0), DVec2::new(0.5, h)];
        for a in triangle_angles(pts[0], pts[1], pts[2]) {
            assert!(close(a, 60.0), "{a}");
        }
        let q = quality(&pts, &[[0, 1, 2]]);
        assert!(close(q.min_angle, 60.0) && close(q.p5_angle, 60.0));
        assert!(close(q.max_angle, 60.0));
        assert_eq!((q.below_2, q.inverted), (0, 0));
    }

    #[test]
    fn right_isosceles_has_forty_five_and_ninety() {
        let pts = [DVec2::ZERO, DVec2::new(2.0, 0.0), DVec2::new(0.0, 2.0)];
        let a = triangle_angles(pts[0], pts[1], pts[2]);
        assert!(
            close(a[0], 90.0) && close(a[1], 45.0) && close(a[2], 45.0),
            "{a:?}"
        );
        assert!(close(smallest_angle(pts[0], pts[1], pts[2]), 45.0));
        let q = quality(&pts, &[[0, 1, 2]]);
        assert!(close(q.min_angle, 45.0) && close(q.max_angle, 90.0));
    }

    #[test]
    fn clockwise_triangle_counts_as_inverted_with_angle_zero() {
        let pts = [DVec2::ZERO, DVec2::new(0.0, 1.0), DVec2::new(1.0, 0.0)];
        assert_eq!(smallest_angle(pts[0], pts[1], pts[2]), 0.0);
        let q = quality(&pts, &[[0, 1, 2]]);
        assert_eq!((q.inverted, q.below_2), (1, 1));
        assert_eq!(q.min_angle, 0.0);
    }

    #[test]
    fn thin_triangle_angle_matches_closed_form() {
        // Apex angle of an isosceles triangle with base 2·e and height 1 is 2·atan(e).
        let e = 1e-3;
        let pts = [
            DVec2::new(-e, 0.0),
            DVec2::new(e, 0.0),
            DVec2::new(0.0, 1.0),
        ];
        let expect = (2.0 * e.atan()).to_degrees();
        assert!((smallest_angle(pts[0], pts[1], pts[2]) - expect).abs() < 1e-12);
        assert_eq!(quality(&pts, &[[0, 1, 2]]).below_2, 1);
    }

    #[test]
    fn nearest_rank_percentile_on_a_known_list() {
        let v: Vec<f64> = (1..=20).map(f64::from).collect();
        // n = 20: p5 → rank ceil(1.0) = 1 → 1; median → rank 10 → 10; p100 → 20.
        assert_eq!(percentile_sorted(&v, 5.0), 1.0);
        assert_eq!(percentile_sorted(&v, 50.0), 10.0);
        assert_eq!(percentile_sorted(&v, 100.0), 20.0);
        // n = 21: p5 → rank ceil(1.05) = 2; median → rank 11.
        let w: Vec<f64> = (1..=21).map(f64::from).collect();
        assert_eq!(percentile_sorted(&w, 5.0), 2.0);
        assert_eq!(percentile_sorted(&w, 50.0), 11.0);
        assert_eq!(percentile_sorted(&[], 5.0), 0.0);
    }

    #[test]
    fn quality_percentiles_over_a_mixed_mesh() {
        // Twenty triangles: one with smallest angle 45°, nineteen equilateral.
        let h = 3f64.sqrt() / 2.0;
        let mut pts = Vec::new();
        let mut tris = Vec::new();
        for i in 0..19 {
            let o = DVec2::new(3.0 * i as f64, 0.0);
            let b = pts.len();
            pts.extend([o, o + DVec2::new(1.0, 0.0), o + DVec2::new(0.5, h)]);
            tris.push([b, b + 1, b + 2]);
        }
        let b = pts.len();
        pts.extend([
            DVec2::new(0.0, 5.0),
            DVec2::new(1.0, 5.0),
            DVec2::new(0.0, 6.0),
        ]);
        tris.push([b, b + 1, b + 2]);
        let q = quality(&pts, &tris);
        assert_eq!(q.triangles, 20);
        assert!(close(q.min_angle, 45.0) && close(q.p5_angle, 45.0));
        assert!(close(q.median_angle, 60.0));
        assert!(close(q.mean_angle, (19.0 * 60.0 + 45.0) / 20.0));
    }
}
