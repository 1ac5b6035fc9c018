//! Compatible triangulation of two corresponding outlines, and midpoint refinement.
//!
//! A morph needs one triangulation that is valid in both the source outline P and the target
//! outline Q (vertex i of P corresponds to vertex i of Q). Without Steiner points such a
//! triangulation may not exist; when it does, it is found by dynamic programming over the
//! diagonals that lie inside both polygons, in O(n³) time (Aronov, Seidel and Souvaine,
//! "On compatible triangulations of simple polygons", Computational Geometry 3, 1993).
//!
//! Among all compatible triangulations [`compatible_triangulation`] returns one that maximises
//! the smallest triangle angle over both shapes, because thin triangles make the morph's
//! per-triangle maps ill-conditioned. The DP value of the sub-polygon i..j is the best
//! achievable minimum angle of a triangulation of it; values combine with `min`, and ties go
//! to the lowest apex index, so the output is deterministic.
//!
//! [`refine`] then subdivides the shared triangulation (every triangle into four through its
//! edge midpoints) so that the mesh has interior vertices for the simulation to move.
//!
//! All predicates run on a copy of each polygon translated and scaled into [-1, 1]², so the
//! tolerances are relative to the polygon's size and huge coordinates cannot overflow.

use std::collections::HashMap;

use glam::DVec2;

use crate::math::geometry::{cross, point_segment_distance};
use crate::mesh::pair::{Side, Triangle};
use crate::mesh::topology::unique_edges;

/// Tolerance on |sin| of an angle: directions closer than this are treated as collinear.
const ANGLE_EPS: f64 = 1e-10;
/// Distance tolerance in normalised coordinates (the polygon spans [-1, 1]²).
const LENGTH_EPS: f64 = 1e-9;
/// Smallest triangle (and polygon) area accepted, in normalised coordinates.
const AREA_EPS: f64 = 1e-10;

/// Why two outlines could not be triangulated compatibly.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TriangulateError {
    /// Fewer than three vertices.
    #[error("an outline needs at least 3 vertices to be triangulated, got {count}")]
    TooFewPoints {
        /// The number of vertices given.
        count: usize,
    },
    /// Source and target outlines have different vertex counts.
    #[error("source outline has {source_count} vertices but target outline has {target_count}")]
    CountMismatch {
        /// Vertices in the source.
        source_count: usize,
        /// Vertices in the target.
        target_count: usize,
    },
    /// A coordinate is NaN or infinite.
    #[error("{side} vertex {vertex} has a non-finite coordinate")]
    NonFinite {
        /// Source or target.
        side: Side,
        /// The vertex index.
        vertex: usize,
    },
    /// An outline's signed area is not positive.
    #[error(
        "the {side} outline is not counter-clockwise (its signed area is not positive); list the vertices of both outlines counter-clockwise"
    )]
    NotCounterClockwise {
        /// The outline at fault.
        side: Side,
    },
    /// No triangulation without extra vertices is valid in both outlines.
    #[error(
        "no triangulation of these {vertices} vertices is valid in both the source and the target outline; add more corresponding points along the outlines, or give a pair file with a mesh"
    )]
    NoCompatibleTriangulation {
        /// The number of outline vertices.
        vertices: usize,
    },
}

/// A triangulation of the polygons `p` and `q` valid in both, maximising the smallest angle.
pub fn compatible_triangulation(
    p: &[DVec2],
    q: &[DVec2],
) -> Result<Vec<Triangle>, TriangulateError> {
    let n = p.len();
    if q.len() != n {
        return Err(TriangulateError::CountMismatch {
            source_count: n,
            target_count: q.len(),
        });
    }
    if n < 3 {
        return Err(TriangulateError::TooFewPoints { count: n });
    }
    let a = Outline::new(p, Side::Source)?;
    let b = Outline::new(q, Side::Target)?;

    // ok[i * n + j] (i < j): the chord (i, j) is a polygon edge or a diagonal inside both.
    let mut ok = vec![false; n * n];
    for i in 0..n {
        for j in i + 1..n {
            ok[i * n + j] = if j == i + 1 || (i == 0 && j == n - 1) {
                true
            } else {
                a.diagonal_inside(i, j) && b.diagonal_inside(i, j)
            };
        }
    }

    // best[i * n + j]: the largest min-angle of a triangulation of the sub-polygon i, i+1, ..., j
    // closed by the chord (i, j); None when it has none. apex[i * n + j]: the k achieving it.
    let mut best: Vec<Option<f64>> = vec![None; n * n];
    let mut apex = vec![usize::MAX; n * n];
    for i in 0..n - 1 {
        best[i * n + i + 1] = Some(f64::INFINITY);
    }
    for len in 2..n {
        for i in 0..n - len {
            let j = i + len;
            if !ok[i * n + j] {
                continue;
            }
            let mut chosen: Option<(f64, usize)> = None;
            for k in i + 1..j {
                let (Some(left), Some(right)) = (best[i * n + k], best[k * n + j]) else {
                    continue;
                };
                if !(a.positive(i, k, j) && b.positive(i, k, j)) {
                    continue;
                }
                let angle = a.min_angle(i, k, j).min(b.min_angle(i, k, j));
                let value = left.min(right).min(angle);
                if chosen.is_none_or(|(v, _)| value > v) {
                    chosen = Some((value, k));
                }
            }
            if let Some((value, k)) = chosen {
                best[i * n + j] = Some(value);
                apex[i * n + j] = k;
            }
        }
    }
    if best[n - 1].is_none() {
        return Err(TriangulateError::NoCompatibleTriangulation { vertices: n });
    }

    let mut triangles = Vec::with_capacity(n - 2);
    let mut stack = vec![(0, n - 1)];
    while let Some((i, j)) = stack.pop() {
        if j <= i + 1 {
            continue;
        }
        let k = apex[i * n + j];
        triangles.push([i, k, j]);
        stack.push((k, j));
        stack.push((i, k));
    }
    Ok(triangles)
}

/// Splits every triangle into four through its edge midpoints, `times` times, in both shapes
/// ([`refine_shapes`] of the two).
pub fn refine(
    source: &[DVec2],
    target: &[DVec2],
    triangles: &[Triangle],
    times: u32,
) -> (Vec<DVec2>, Vec<DVec2>, Vec<Triangle>) {
    let (mut shapes, tris) = refine_shapes(&[source, target], triangles, times);
    let q = shapes.pop().unwrap_or_default();
    let p = shapes.pop().unwrap_or_default();
    (p, q, tris)
}

/// What each triangle carries (e.g. its fill colours) after [`refine_shapes`] of the same
/// `times`: triangle k splits into the four triangles `4k..4k + 4` at every step, so each
/// value is repeated `4^times` times in place.
pub fn refine_per_triangle<T: Clone>(values: &[T], times: u32) -> Vec<T> {
    let copies = 4usize.saturating_pow(times);
    values
        .iter()
        .flat_map(|v| std::iter::repeat_n(v.clone(), copies))
        .collect()
}

/// Splits every triangle into four through its edge midpoints, `times` times, in every one of
/// `shapes` (position lists of one length).
///
/// Existing vertices keep their indices; each step appends one vertex per unique edge in the
/// sorted order of [`unique_edges`]. Triangles keep their orientation.
pub fn refine_shapes(
    shapes: &[&[DVec2]],
    triangles: &[Triangle],
    times: u32,
) -> (Vec<Vec<DVec2>>, Vec<Triangle>) {
    let mut points: Vec<Vec<DVec2>> = shapes.iter().map(|p| p.to_vec()).collect();
    let mut tris = triangles.to_vec();
    for _ in 0..times {
        let edges = unique_edges(&tris);
        let first = points.first().map_or(0, Vec::len);
        let mut mid = HashMap::with_capacity(edges.len());
        for (k, &[u, v]) in edges.iter().enumerate() {
            mid.insert([u, v], first + k);
        }
        for p in &mut points {
            p.reserve(edges.len());
            for &[u, v] in &edges {
                p.push(0.5 * (p[u] + p[v]));
            }
        }
        let m = |u: usize, v: usize| mid[&[u.min(v), u.max(v)]];
        tris = tris
            .iter()
            .flat_map(|&[a, b, c]| {
                let (ab, bc, ca) = (m(a, b), m(b, c), m(c, a));
                [[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]
            })
            .collect();
    }
    (points, tris)
}

/// The smallest interior angle (radians) over all `triangles`; +∞ when there are none.
pub fn min_angle(points: &[DVec2], triangles: &[Triangle]) -> f64 {
    triangles
        .iter()
        .map(|&[a, b, c]| corner_min(points[a], points[b], points[c]))
        .fold(f64::INFINITY, f64::min)
}

/// The smallest of the three angles of triangle (a, b, c).
fn corner_min(a: DVec2, b: DVec2, c: DVec2) -> f64 {
    let angle = |o: DVec2, u: DVec2, v: DVec2| {
        let (u, v) = (u - o, v - o);
        cross(u, v).abs().atan2(u.dot(v))
    };
    angle(a, b, c).min(angle(b, c, a)).min(angle(c, a, b))
}

/// One polygon, normalised into [-1, 1]², with the predicates the DP needs.
struct Outline {
    v: Vec<DVec2>,
}

impl Outline {
    /// Checks finiteness and counter-clockwise orientation, and normalises the coordinates.
    fn new(points: &[DVec2], side: Side) -> Result<Outline, TriangulateError> {
        if let Some(vertex) = points.iter().position(|p| !p.is_finite()) {
            return Err(TriangulateError::NonFinite { side, vertex });
        }
        let lo = points.iter().copied().fold(DVec2::INFINITY, DVec2::min);
        let hi = points.iter().copied().fold(DVec2::NEG_INFINITY, DVec2::max);
        // Halved before subtracting so that extents near f64::MAX cannot overflow.
        let half_centre = 0.25 * lo + 0.25 * hi;
        let half_extent = (0.5 * hi - 0.5 * lo).max_element();
        if half_extent.is_nan() || half_extent <= 0.0 {
            return Err(TriangulateError::NotCounterClockwise { side });
        }
        let v: Vec<DVec2> = points
            .iter()
            .map(|&p| (0.5 * p - half_centre) / half_extent)
            .collect();
        let n = v.len();
        let area: f64 = (0..n).map(|i| cross(v[i], v[(i + 1) % n])).sum::<f64>() * 0.5;
        if area.is_nan() || area <= AREA_EPS {
            return Err(TriangulateError::NotCounterClockwise { side });
        }
        Ok(Outline { v })
    }

    /// Triangle (i, j, k) is counter-clockwise with a non-negligible area.
    fn positive(&self, i: usize, j: usize, k: usize) -> bool {
        0.5 * cross(self.v[j] - self.v[i], self.v[k] - self.v[i]) > AREA_EPS
    }

    /// The smallest angle of triangle (i, j, k).
    fn min_angle(&self, i: usize, j: usize, k: usize) -> f64 {
        corner_min(self.v[i], self.v[j], self.v[k])
    }

    /// The chord (i, j) between non-adjacent vertices lies inside the polygon: it starts into
    /// the interior cone at both ends and touches no edge not incident to i or j (which also
    /// excludes passing through another vertex).
    fn diagonal_inside(&self, i: usize, j: usize) -> bool {
        let n = self.v.len();
        if !(self.in_cone(i, j) && self.in_cone(j, i)) {
            return false;
        }
        let (s, t) = (self.v[i], self.v[j]);
        (0..n).all(|e| {
            let f = (e + 1) % n;
            e == i || e == j || f == i || f == j || !segments_touch(s, t, self.v[e], self.v[f])
        })
    }

    /// The direction from vertex i to vertex j is strictly inside the interior angle at i.
    fn in_cone(&self, i: usize, j: usize) -> bool {
        let n = self.v.len();
        let o = self.v[i];
        let next = self.v[(i + 1) % n] - o;
        let prev = self.v[(i + n - 1) % n] - o;
        let d = self.v[j] - o;
        // Strictly left of / right of, with a tolerance on the sine of the angle between them.
        let left = |a: DVec2, b: DVec2| cross(a, b) > ANGLE_EPS * a.length() * b.length();
        if d.length() <= LENGTH_EPS {
            return false;
        }
        if cross(next, prev) >= 0.0 {
            // Convex (or straight) corner: the interior is the sweep from `next` to `prev`.
            left(next, d) && left(d, prev)
        } else {
            // Reflex corner: anywhere except the closed exterior sweep from `prev` to `next`.
            left(d, prev) || left(next, d)
        }
    }
}

/// Segments (a, b) and (c, d) cross or come within [`LENGTH_EPS`] of each other.
fn segments_touch(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> bool {
    let o1 = cross(b - a, c - a);
    let o2 = cross(b - a, d - a);
    let o3 = cross(d - c, a - c);
    let o4 = cross(d - c, b - c);
    if o1 * o2 < 0.0 && o3 * o4 < 0.0 {
        return true;
    }
    point_segment_distance(c, a, b) <= LENGTH_EPS
        || point_segment_distance(d, a, b) <= LENGTH_EPS
        || point_segment_distance(a, c, d) <= LENGTH_EPS
        || point_segment_distance(b, c, d) <= LENGTH_EPS
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::geometry::signed_area;
    use crate::mesh::pair::Pair;
    use proptest::prelude::*;
    use std::f64::consts::TAU;

    fn shoelace(v: &[DVec2]) -> f64 {
        let n = v.len();
        (0..n).map(|i| cross(v[i], v[(i + 1) % n])).sum::<f64>() * 0.5
    }

    /// Checks that `tris` is a triangulation of both outlines without extra vertices.
    fn assert_compatible(p: &[DVec2], q: &[DVec2], tris: &[Triangle]) {
        let n = p.len();
        assert_eq!(tris.len(), n - 2);
        for shape in [p, q] {
            let mut sum = 0.0;
            for &t in tris {
                let area = signed_area(shape[t[0]], shape[t[1]], shape[t[2]]);
                assert!(area > 0.0, "triangle {t:?} has area {area}");
                sum += area;
            }
            let total = shoelace(shape);
            assert!(
                (sum - total).abs() <= 1e-9 * total.abs(),
                "{sum} vs {total}"
            );
        }
        // Every polygon edge belongs to exactly one triangle; every diagonal to exactly two.
        let mut count: HashMap<[usize; 2], usize> = HashMap::new();
        for &[a, b, c] in tris {
            for (u, v) in [(a, b), (b, c), (c, a)] {
                *count.entry([u.min(v), u.max(v)]).or_default() += 1;
            }
        }
        for i in 0..n {
            let j = (i + 1) % n;
            assert_eq!(count.get(&[i.min(j), i.max(j)]), Some(&1), "edge {i}-{j}");
        }
        for (e, c) in count {
            let boundary = e[1] == e[0] + 1 || (e[0] == 0 && e[1] == n - 1);
            assert!(boundary || c == 2, "diagonal {e:?} used {c} times");
        }
    }

    /// Angles sorted in [0, 2π) from positive gaps, and radii, as a star-shaped polygon.
    fn star(gaps: &[f64], radii: &[f64]) -> Vec<DVec2> {
        let total: f64 = gaps.iter().sum();
        let mut angle = 0.0f64;
        gaps.iter()
            .zip(radii)
            .map(|(g, r)| {
                let p = *r * DVec2::new(angle.cos(), angle.sin());
                angle += TAU * g / total;
                p
            })
            .collect()
    }

    fn star_pair() -> impl Strategy<Value = (Vec<DVec2>, Vec<DVec2>)> {
        (5usize..40).prop_flat_map(|n| {
            (
                prop::collection::vec(0.2f64..1.0, n),
                prop::collection::vec(0.3f64..1.0, n),
                prop::collection::vec(0.3f64..1.0, n),
            )
                .prop_map(|(gaps, rp, rq)| (star(&gaps, &rp), star(&gaps, &rq)))
        })
    }

    /// A comb with `teeth` teeth of width 1 and height 3 standing on a base of height 1.
    fn comb(teeth: usize) -> Vec<DVec2> {
        let m = teeth as f64;
        let mut v = vec![DVec2::new(0.0, 0.0), DVec2::new(2.0 * m - 1.0, 0.0)];
        for t in (0..teeth).rev() {
            let x = 2.0 * t as f64;
            v.push(DVec2::new(x + 1.0, 3.0));
            v.push(DVec2::new(x, 3.0));
            if t > 0 {
                v.push(DVec2::new(x, 1.0));
                v.push(DVec2::new(x - 1.0, 1.0));
            }
        }
        v
    }

    fn l_shape() -> Vec<DVec2> {
        [
            (0.0, 0.0),
            (2.0, 0.0),
            (2.0, 1.0),
            (1.0, 1.0),
            (1.0, 2.0),
            (0.0, 2.0),
        ]
        .map(|(x, y)| DVec2::new(x, y))
        .to_vec()
    }

    fn u_shape() -> Vec<DVec2> {
        [
            (0.0, 0.0),
            (3.0, 0.0),
            (3.0, 3.0),
            (2.0, 3.0),
            (2.0, 1.0),
            (1.0, 1.0),
            (1.0, 3.0),
            (0.0, 3.0),
        ]
        .map(|(x, y)| DVec2::new(x, y))
        .to_vec()
    }

    fn fan(n: usize) -> Vec<Triangle> {
        (1..n - 1).map(|k| [0, k, k + 1]).collect()
    }

    #[test]
    fn triangle_and_square() {
        let tri = vec![DVec2::ZERO, DVec2::X, DVec2::Y];
        assert_eq!(compatible_triangulation(&tri, &tri), Ok(vec![[0, 1, 2]]));
        let sq = vec![DVec2::ZERO, DVec2::X, DVec2::ONE, DVec2::Y];
        let t = compatible_triangulation(&sq, &sq).expect("a square triangulates");
        assert_compatible(&sq, &sq, &t);
    }

    #[test]
    fn fixed_non_convex_outlines() {
        for p in [l_shape(), u_shape(), comb(2), comb(5)] {
            let q: Vec<DVec2> = p
                .iter()
                .map(|v| DVec2::new(1.5 * v.x + 0.4 * v.y, 0.7 * v.y - 0.2 * v.x))
                .collect();
            let t = compatible_triangulation(&p, &q).expect("an affine image is compatible");
            assert_compatible(&p, &q, &t);
        }
    }

    #[test]
    fn impossible_quadrilateral() {
        // P: a dart with its notch at vertex 0, so only the diagonal 0-2 is inside.
        let p = [(0.0, 0.0), (1.0, -1.0), (0.0, 2.0), (-1.0, -1.0)].map(|(x, y)| DVec2::new(x, y));
        // Q: the same dart with its notch at vertex 1, so only 1-3 is inside.
        let q = [(-1.0, -1.0), (0.0, 0.0), (1.0, -1.0), (0.0, 2.0)].map(|(x, y)| DVec2::new(x, y));
        assert!(compatible_triangulation(&p, &p).is_ok());
        assert!(compatible_triangulation(&q, &q).is_ok());
        let err = compatible_triangulation(&p, &q).expect_err("no diagonal is valid in both");
        assert_eq!(
            err,
            TriangulateError::NoCompatibleTriangulation { vertices: 4 }
        );
        assert!(err.to_string().contains("more corresponding points"));
    }

    #[test]
    fn input_errors() {
        let sq = vec![DVec2::ZERO, DVec2::X, DVec2::ONE, DVec2::Y];
        let cw: Vec<DVec2> = sq.iter().rev().copied().collect();
        assert_eq!(
            compatible_triangulation(&sq[..2], &sq[..2]),
            Err(TriangulateError::TooFewPoints { count: 2 })
        );
        assert_eq!(
            compatible_triangulation(&sq, &cw),
            Err(TriangulateError::NotCounterClockwise { side: Side::Target })
        );
        assert_eq!(
            compatible_triangulation(&cw, &sq),
            Err(TriangulateError::NotCounterClockwise { side: Side::Source })
        );
        assert!(matches!(
            compatible_triangulation(&sq, &sq[..3]),
            Err(TriangulateError::CountMismatch { .. })
        ));
    }

    #[test]
    fn refine_counts_and_pair() {
        let p = u_shape();
        let q: Vec<DVec2> = p
            .iter()
            .map(|v| DVec2::new(v.x + 0.3 * v.y, 1.2 * v.y))
            .collect();
        let t = compatible_triangulation(&p, &q).expect("compatible");
        check_refine(&p, &q, &t);
    }

    /// Each refined triangle's value is that of the coarse triangle its centroid lies in
    /// (found by a point-in-triangle test, in both shapes), over two refinement steps.
    #[test]
    fn refine_keeps_what_each_triangle_carries() {
        let p = u_shape();
        let q: Vec<DVec2> = p
            .iter()
            .map(|v| DVec2::new(v.x - 0.2 * v.y, 0.8 * v.y + 0.1 * v.x))
            .collect();
        let t = compatible_triangulation(&p, &q).expect("compatible");
        let values: Vec<usize> = (0..t.len()).map(|k| 1000 + 7 * k).collect();
        for times in 0..=2 {
            let (p1, q1, t1) = refine(&p, &q, &t, times);
            let carried = refine_per_triangle(&values, times);
            assert_eq!(carried.len(), t1.len());
            for (shape, fine) in [(&p, &p1), (&q, &q1)] {
                for (x, &value) in t1.iter().zip(&carried) {
                    let c = (fine[x[0]] + fine[x[1]] + fine[x[2]]) / 3.0;
                    let inside = |tri: &Triangle| {
                        let [a, b, d] = tri.map(|i| shape[i]);
                        let s = [
                            cross(b - a, c - a),
                            cross(d - b, c - b),
                            cross(a - d, c - d),
                        ];
                        s.iter().all(|&v| v > 0.0)
                    };
                    let owner = t.iter().position(inside).expect("inside some triangle");
                    assert_eq!(value, values[owner]);
                }
            }
        }
    }

    fn check_refine(p: &[DVec2], q: &[DVec2], t: &[Triangle]) {
        let (p1, q1, t1) = refine(p, q, t, 1);
        assert_eq!(p1.len(), p.len() + unique_edges(t).len());
        assert_eq!(q1.len(), p1.len());
        assert_eq!(t1.len(), 4 * t.len());
        assert_eq!(&p1[..p.len()], p);
        for (shape, fine, tris) in [(p, &p1, t), (q, &q1, t)] {
            let before: f64 = tris
                .iter()
                .map(|x| crate::math::geometry::triangle_area(shape, *x))
                .sum();
            let after: f64 = t1
                .iter()
                .map(|x| crate::math::geometry::triangle_area(fine, *x))
                .sum();
            assert!((before - after).abs() <= 1e-9 * before.abs());
            for x in &t1 {
                assert!(crate::math::geometry::triangle_area(fine, *x) > 0.0);
            }
        }
        let (p2, q2, t2) = refine(p, q, t, 2);
        assert_eq!(t2.len(), 16 * t.len());
        assert_eq!(
            refine(&p1, &q1, &t1, 1),
            (p2.clone(), q2.clone(), t2.clone())
        );
        assert_eq!(p2.len(), p1.len() + unique_edges(&t1).len());
        Pair::new(None, p1, q1, t1).expect("Pair accepts one refinement");
        Pair::new(None, p2, q2, t2).expect("Pair accepts two refinements");
        assert_eq!(refine(p, q, t, 0), (p.to_vec(), q.to_vec(), t.to_vec()));
    }

    fn garbage_point() -> impl Strategy<Value = DVec2> {
        let coord = prop_oneof![
            20 => (-3i32..3).prop_map(f64::from),
            20 => -10.0f64..10.0,
            1 => Just(1e300),
            1 => Just(-1e300),
            1 => Just(f64::MAX),
            1 => Just(f64::MIN_POSITIVE),
            1 => Just(f64::NAN),
            1 => Just(f64::NEG_INFINITY),
        ];
        (coord.clone(), coord).prop_map(|(x, y)| DVec2::new(x, y))
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]

        /// Star-shaped pairs (same angles, independent radii): any result is a valid
        /// compatible triangulation.
        #[test]
        fn star_pairs((p, q) in star_pair()) {
            if let Ok(t) = compatible_triangulation(&p, &q) {
                assert_compatible(&p, &q, &t);
            }
        }

        /// Convex pairs always succeed, and beat (or tie) the fan from vertex 0.
        #[test]
        fn convex_pairs(gaps in prop::collection::vec(0.2f64..1.0, 3..40),
                        gq in prop::collection::vec(0.2f64..1.0, 40),
                        sx in 0.3f64..3.0, shear in -1.0f64..1.0) {
            let n = gaps.len();
            let p = star(&gaps, &vec![1.0; n]);
            let q: Vec<DVec2> = star(&gq[..n], &vec![1.0; n])
                .iter().map(|v| DVec2::new(sx * v.x + shear * v.y, v.y)).collect();
            let t = compatible_triangulation(&p, &q).expect("convex pairs are compatible");
            assert_compatible(&p, &q, &t);
            let ours = min_angle(&p, &t).min(min_angle(&q, &t));
            let f = fan(n);
            let theirs = min_angle(&p, &f).min(min_angle(&q, &f));
            prop_assert!(ours >= theirs - 1e-12, "{} < fan {}", ours, theirs);
        }

        /// Non-convex outlines and a perturbed, sheared copy: any result is valid; an
        /// unperturbed affine copy always succeeds.
        #[test]
        fn outline_pairs(which in 0usize..5, noise in prop::collection::vec((-0.15f64..0.15, -0.15f64..0.15), 30),
                         shear in -0.5f64..0.5) {
            let p = match which { 0 => l_shape(), 1 => u_shape(), k => comb(k) };
            let affine = |v: DVec2| DVec2::new(v.x + shear * v.y, v.y);
            let q: Vec<DVec2> = p.iter().copied().map(affine).collect();
            let t = compatible_triangulation(&p, &q).expect("an affine copy is compatible");
            assert_compatible(&p, &q, &t);
            let q: Vec<DVec2> = p.iter().zip(&noise)
                .map(|(v, (dx, dy))| affine(*v + DVec2::new(*dx, *dy))).collect();
            if let Ok(t) = compatible_triangulation(&p, &q) {
                assert_compatible(&p, &q, &t);
            }
        }

        /// Refinement of compatible triangulations of star pairs.
        #[test]
        fn refine_star_pairs((p, q) in star_pair()) {
            if let Ok(t) = compatible_triangulation(&p, &q) {
                check_refine(&p, &q, &t);
            }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(512))]

        /// Random garbage never panics; an Ok result has n − 2 triangles over valid indices.
        #[test]
        fn garbage_does_not_panic(p in prop::collection::vec(garbage_point(), 0..30),
                                  q in prop::collection::vec(garbage_point(), 0..30),
                                  same in any::<bool>()) {
            let q: Vec<DVec2> = if same {
                p.clone()
            } else {
                p.iter().zip(q.iter().cycle()).map(|(_, b)| *b).collect()
            };
            let start = std::time::Instant::now();
            if let Ok(t) = compatible_triangulation(&p, &q) {
                prop_assert_eq!(t.len(), p.len() - 2);
                prop_assert!(t.iter().flatten().all(|&i| i < p.len()));
            }
            prop_assert!(start.elapsed().as_secs_f64() < 5.0);
        }
    }
}
