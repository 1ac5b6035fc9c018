//! Closed outlines read from SVG text, resampled to a fixed number of points.
//!
//! A morph needs a source and a target polygon with corresponding vertices. Drawing programs
//! export shapes as SVG paths, so this module turns one SVG path into a closed polyline:
//!
//! * the text is parsed with `usvg`, which resolves styles, `<use>`, and converts rectangles,
//!   circles, ellipses and elliptical arcs (`A`) to cubic Béziers;
//! * the chosen path's absolute transform (its own `transform=` and all its ancestors') is
//!   applied, then its quadratic and cubic Béziers are flattened into a polyline with a
//!   tolerance of [`FLATTEN_TOLERANCE`] × the diagonal of the path's control-point box;
//! * SVG's y axis points down, ours points up: every point is mapped (x, y) ↦ (x, −y) so the
//!   shape is upright (this also swaps clockwise and counter-clockwise, see [`orient_ccw`]).
//!
//! `usvg` stores coordinates and transforms as `f32`, so read coordinates carry `f32` rounding
//! (relative error about 1e-7); everything after parsing is `f64`.
//!
//! Only outlines without holes are supported: a path with several subpaths is an error
//! ([`SvgError::MultipleSubpaths`]). [`resample`] then spaces a fixed number of points evenly by
//! arc length, and [`crate::correspond`] finds the best point-to-point correspondence.

use glam::DVec2;
use usvg::tiny_skia_path::{PathSegment, Point, Transform};

use crate::geometry::polygon_area;

/// Default number of points an outline is resampled to: enough for the example shapes to look
/// smooth, few enough that their compatible triangulations (which have no interior points
/// before refinement) keep angles of a few degrees (star → blob: 3.4° at 48 points, 1.2° at 96).
pub const DEFAULT_POINTS: usize = 48;

/// Flattening tolerance as a fraction of the diagonal of the path's (transformed) control box.
pub const FLATTEN_TOLERANCE: f64 = 1e-3;

/// Most line segments one Bézier is split into (bounds the work on adversarial input).
const MAX_SEGMENTS_PER_CURVE: usize = 1024;

/// Why an outline could not be read from SVG text.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SvgError {
    /// The text is not an SVG document usvg accepts (its message).
    #[error("malformed SVG: {0}")]
    Malformed(String),
    /// No path in the document has a closed subpath.
    #[error("no closed path found (an outline must be a path whose subpath ends with 'Z')")]
    NoClosedPath,
    /// No path has the requested id.
    #[error("no path with id '{id}'; path ids found: {}", list_ids(.found))]
    UnknownId {
        /// The id that was asked for.
        id: String,
        /// The non-empty ids of all paths, in document order.
        found: Vec<String>,
    },
    /// The selected path has more than one subpath (holes or several pieces).
    #[error(
        "found {count} subpaths in path {path}; holes and multiple paths are not supported yet"
    )]
    MultipleSubpaths {
        /// The path, as `'id'` or `#k (no id)` (k-th path in document order, from 1).
        path: String,
        /// How many subpaths it has.
        count: usize,
    },
    /// The path requested by id has no closing `Z` (and does not end at its start).
    #[error("path {path} is not closed (its subpath must end with 'Z')")]
    NotClosed {
        /// The path, as `'id'`.
        path: String,
    },
    /// The selected path has fewer than 3 distinct points or non-finite coordinates.
    #[error("path {path} is degenerate (fewer than 3 distinct points or non-finite coordinates)")]
    Degenerate {
        /// The path, as `'id'` or `#k (no id)`.
        path: String,
    },
}

/// Formats the found ids for [`SvgError::UnknownId`].
fn list_ids(found: &[String]) -> String {
    if found.is_empty() {
        "none".to_string()
    } else {
        found
            .iter()
            .map(|s| format!("'{s}'"))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// One path of the document, flattened to subpaths in final (y-up) coordinates.
struct FlatPath {
    /// The path's id (empty when it has none).
    id: String,
    /// `'id'` or `#k (no id)`.
    label: String,
    /// The subpaths: points (without a repeated closing point) and whether closed.
    subpaths: Vec<(Vec<DVec2>, bool)>,
}

/// Reads the closed outline of one path of an SVG document, in y-up coordinates.
///
/// With `path_id = None` the first path in document order with a closed subpath is taken; with
/// `Some(id)` the path with that id. The absolute transform is applied, Béziers are flattened
/// (tolerance [`FLATTEN_TOLERANCE`] × the path's size), y is flipped (y ↦ −y), consecutive
/// duplicate points are dropped and the closing point is not repeated. The orientation is the
/// drawing's (after the flip); use [`orient_ccw`] to normalise it. A subpath counts as closed
/// when it ends with `Z` or its last point equals its first.
pub fn read_outline(text: &str, path_id: Option<&str>) -> Result<Vec<DVec2>, SvgError> {
    let tree = usvg::Tree::from_str(text, &usvg::Options::default())
        .map_err(|e| SvgError::Malformed(e.to_string()))?;
    let mut paths = Vec::new();
    collect_paths(tree.root(), &mut paths);

    let chosen = match path_id {
        Some(id) => {
            let Some(p) = paths.iter().find(|p| p.id == id) else {
                return Err(SvgError::UnknownId {
                    id: id.to_string(),
                    found: paths
                        .iter()
                        .filter(|p| !p.id.is_empty())
                        .map(|p| p.id.clone())
                        .collect(),
                });
            };
            if p.subpaths.iter().all(|(_, closed)| !closed) {
                return Err(SvgError::NotClosed {
                    path: p.label.clone(),
                });
            }
            p
        }
        None => paths
            .iter()
            .find(|p| p.subpaths.iter().any(|(_, closed)| *closed))
            .ok_or(SvgError::NoClosedPath)?,
    };

    if chosen.subpaths.len() > 1 {
        return Err(SvgError::MultipleSubpaths {
            path: chosen.label.clone(),
            count: chosen.subpaths.len(),
        });
    }
    let outline = chosen
        .subpaths
        .first()
        .map(|(pts, _)| pts.clone())
        .unwrap_or_default();
    if outline.len() < 3 || outline.iter().any(|p| !p.is_finite()) {
        return Err(SvgError::Degenerate {
            path: chosen.label.clone(),
        });
    }
    Ok(outline)
}

/// Appends every path under `group` (document order, depth first) to `out`.
fn collect_paths(group: &usvg::Group, out: &mut Vec<FlatPath>) {
    for node in group.children() {
        match node {
            usvg::Node::Group(g) => collect_paths(g, out),
            usvg::Node::Path(p) => {
                let index = out.len() + 1;
                let id = p.id().to_string();
                let label = if id.is_empty() {
                    format!("#{index} (no id)")
                } else {
                    format!("'{id}'")
                };
                let subpaths = flatten_path(p.data(), p.abs_transform());
                out.push(FlatPath {
                    id,
                    label,
                    subpaths,
                });
            }
            _ => {}
        }
    }
}

/// Maps a usvg point through the transform (in f64) and flips y.
fn map_point(t: &Transform, p: Point) -> DVec2 {
    let (x, y) = (f64::from(p.x), f64::from(p.y));
    let tx = f64::from(t.sx) * x + f64::from(t.kx) * y + f64::from(t.tx);
    let ty = f64::from(t.ky) * x + f64::from(t.sy) * y + f64::from(t.ty);
    DVec2::new(tx, -ty)
}

/// One segment of a path in final coordinates.
enum Seg {
    Move(DVec2),
    Line(DVec2),
    Quad(DVec2, DVec2),
    Cubic(DVec2, DVec2, DVec2),
    Close,
}

/// Flattens a path into its subpaths (only those with at least one drawing segment).
fn flatten_path(data: &usvg::tiny_skia_path::Path, t: Transform) -> Vec<(Vec<DVec2>, bool)> {
    let segs: Vec<Seg> = data
        .segments()
        .map(|s| match s {
            PathSegment::MoveTo(p) => Seg::Move(map_point(&t, p)),
            PathSegment::LineTo(p) => Seg::Line(map_point(&t, p)),
            PathSegment::QuadTo(a, b) => Seg::Quad(map_point(&t, a), map_point(&t, b)),
            PathSegment::CubicTo(a, b, c) => {
                Seg::Cubic(map_point(&t, a), map_point(&t, b), map_point(&t, c))
            }
            PathSegment::Close => Seg::Close,
        })
        .collect();

    // Tolerance from the box of all control points (after the transform).
    let mut lo = DVec2::splat(f64::INFINITY);
    let mut hi = DVec2::splat(f64::NEG_INFINITY);
    for s in &segs {
        let pts: &[DVec2] = match s {
            Seg::Move(p) | Seg::Line(p) => std::slice::from_ref(p),
            Seg::Quad(a, b) => &[*a, *b],
            Seg::Cubic(a, b, c) => &[*a, *b, *c],
            Seg::Close => &[],
        };
        for p in pts {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
    }
    let tol = FLATTEN_TOLERANCE * (hi - lo).length();

    let mut subpaths = Vec::new();
    let mut current: Vec<DVec2> = Vec::new();
    let mut closed = false;
    let mut finish = |current: &mut Vec<DVec2>, closed: bool| {
        if current.len() >= 2 {
            let mut pts = std::mem::take(current);
            let ends_at_start = pts.first() == pts.last();
            if ends_at_start {
                pts.pop();
            }
            subpaths.push((pts, closed || ends_at_start));
        }
        current.clear();
    };
    let push = |current: &mut Vec<DVec2>, p: DVec2| {
        if current.last() != Some(&p) {
            current.push(p);
        }
    };
    for s in &segs {
        match *s {
            Seg::Move(p) => {
                finish(&mut current, closed);
                closed = false;
                current.push(p);
            }
            Seg::Line(p) => push(&mut current, p),
            Seg::Quad(c, p) => {
                let p0 = current.last().copied().unwrap_or(c);
                let n = segment_count(2.0 * (p0 - 2.0 * c + p).length(), tol);
                for i in 1..=n {
                    let u = i as f64 / n as f64;
                    let v = 1.0 - u;
                    push(&mut current, v * v * p0 + 2.0 * u * v * c + u * u * p);
                }
            }
            Seg::Cubic(c1, c2, p) => {
                let p0 = current.last().copied().unwrap_or(c1);
                let dd = (p0 - 2.0 * c1 + c2)
                    .length()
                    .max((c1 - 2.0 * c2 + p).length());
                let n = segment_count(6.0 * dd, tol);
                for i in 1..=n {
                    let u = i as f64 / n as f64;
                    let v = 1.0 - u;
                    let q = v * v * v * p0 + 3.0 * u * v * v * c1 + 3.0 * u * u * v * c2;
                    push(&mut current, q + u * u * u * p);
                }
            }
            Seg::Close => closed = true,
        }
    }
    finish(&mut current, closed);
    subpaths
}

/// Segments needed so uniform subdivision of a curve with ‖B''‖ ≤ `max_second` deviates from
/// it by at most `tol` (chord error ≤ max‖B''‖ / (8 n²)).
fn segment_count(max_second: f64, tol: f64) -> usize {
    if tol.is_nan() || tol <= 0.0 || !max_second.is_finite() || max_second <= 0.0 {
        return 1;
    }
    let n = (max_second / (8.0 * tol)).sqrt().ceil();
    if n.is_finite() {
        (n as usize).clamp(1, MAX_SEGMENTS_PER_CURVE)
    } else {
        MAX_SEGMENTS_PER_CURVE
    }
}

/// `count` points evenly spaced by arc length along the closed outline, from `outline[0]` on.
///
/// The direction is the outline's. An empty outline or `count == 0` gives no points; an outline
/// of zero length gives `count` copies of its first point.
pub fn resample(outline: &[DVec2], count: usize) -> Vec<DVec2> {
    let n = outline.len();
    if n == 0 || count == 0 {
        return Vec::new();
    }
    let seg_len: Vec<f64> = (0..n)
        .map(|i| (outline[(i + 1) % n] - outline[i]).length())
        .collect();
    let perimeter: f64 = seg_len.iter().sum();
    if perimeter.is_nan() || perimeter <= 0.0 || !perimeter.is_finite() {
        return vec![outline[0]; count];
    }
    let mut out = Vec::with_capacity(count);
    let mut seg = 0;
    let mut start = 0.0; // arc length at the start of segment `seg`
    for j in 0..count {
        let s = perimeter * j as f64 / count as f64;
        while seg + 1 < n && start + seg_len[seg] <= s {
            start += seg_len[seg];
            seg += 1;
        }
        let (a, b) = (outline[seg], outline[(seg + 1) % n]);
        let u = if seg_len[seg] > 0.0 {
            ((s - start) / seg_len[seg]).clamp(0.0, 1.0)
        } else {
            0.0
        };
        out.push(a + (b - a) * u);
    }
    out
}

/// Makes the outline counter-clockwise (y up), keeping `outline[0]` first when it reverses.
pub fn orient_ccw(outline: &mut [DVec2]) {
    if polygon_area(outline) < 0.0 && outline.len() > 1 {
        outline[1..].reverse();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn svg(body: &str) -> String {
        format!(
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="200" height="200" viewBox="0 0 200 200">{body}</svg>"#
        )
    }

    /// The affine map of an SVG transform list, in f64: (linear part columns, translation).
    fn affine(a: f64, b: f64, c: f64, d: f64, e: f64, f: f64) -> impl Fn(DVec2) -> DVec2 {
        move |p| DVec2::new(a * p.x + c * p.y + e, b * p.x + d * p.y + f)
    }

    #[test]
    fn transforms_on_group_and_path_are_applied() {
        let text = svg(r#"<g transform="translate(30 40) rotate(30) scale(2 0.5)">
                 <path id="p" transform="translate(5 -3) rotate(-75) scale(1.5)"
                       d="M 0 0 L 10 0 L 10 8 L 3 12 Z"/>
               </g>"#);
        let got = read_outline(&text, None).expect("outline");
        let deg = std::f64::consts::PI / 180.0;
        let (s1, c1) = (30.0 * deg).sin_cos();
        let (s2, c2) = (-75.0 * deg).sin_cos();
        let g_t = affine(1.0, 0.0, 0.0, 1.0, 30.0, 40.0);
        let g_r = affine(c1, s1, -s1, c1, 0.0, 0.0);
        let g_s = affine(2.0, 0.0, 0.0, 0.5, 0.0, 0.0);
        let p_t = affine(1.0, 0.0, 0.0, 1.0, 5.0, -3.0);
        let p_r = affine(c2, s2, -s2, c2, 0.0, 0.0);
        let p_s = affine(1.5, 0.0, 0.0, 1.5, 0.0, 0.0);
        let local = [(0.0, 0.0), (10.0, 0.0), (10.0, 8.0), (3.0, 12.0)];
        let expected: Vec<DVec2> = local
            .iter()
            .map(|&(x, y)| {
                let q = g_t(g_r(g_s(p_t(p_r(p_s(DVec2::new(x, y)))))));
                DVec2::new(q.x, -q.y)
            })
            .collect();
        assert_eq!(got.len(), expected.len());
        // usvg keeps coordinates and transforms in f32: agreement to f32 rounding.
        for (g, e) in got.iter().zip(&expected) {
            assert!((*g - *e).length() < 1e-4, "{g} vs {e}");
        }
        // Without rotation the f32 values are exact: integers and halves.
        let text = svg(r#"<g transform="translate(30 40) scale(2 0.5)">
                 <path transform="translate(5 -3)" d="M 0 0 L 10 0 L 10 8 L 3 12 Z"/>
               </g>"#);
        let got = read_outline(&text, None).expect("outline");
        let expected = [(40.0, -38.5), (60.0, -38.5), (60.0, -42.5), (46.0, -44.5)];
        for (g, &(x, y)) in got.iter().zip(&expected) {
            assert!((*g - DVec2::new(x, y)).length() < 1e-9, "{g}");
        }
    }

    fn quad(p: [DVec2; 3], t: f64) -> DVec2 {
        let s = 1.0 - t;
        s * s * p[0] + 2.0 * s * t * p[1] + t * t * p[2]
    }

    fn cubic(p: [DVec2; 4], t: f64) -> DVec2 {
        let s = 1.0 - t;
        s * s * s * p[0] + 3.0 * s * s * t * p[1] + 3.0 * s * t * t * p[2] + t * t * t * p[3]
    }

    /// Distance from `q` to a parametric curve, by dense sampling plus golden refinement.
    fn dist_to_curve(q: DVec2, f: impl Fn(f64) -> DVec2) -> f64 {
        let m = 2000;
        let (mut best_t, mut best) = (0.0, f64::INFINITY);
        for i in 0..=m {
            let t = i as f64 / m as f64;
            let d = (f(t) - q).length();
            if d < best {
                (best_t, best) = (t, d);
            }
        }
        let (mut a, mut b) = (
            (best_t - 1.0 / m as f64).max(0.0),
            (best_t + 1.0 / m as f64).min(1.0),
        );
        for _ in 0..100 {
            let m1 = a + (b - a) * 0.382;
            let m2 = a + (b - a) * 0.618;
            if (f(m1) - q).length() < (f(m2) - q).length() {
                b = m2;
            } else {
                a = m1;
            }
        }
        best.min((f(0.5 * (a + b)) - q).length())
    }

    #[test]
    fn flattened_beziers_lie_on_the_curves() {
        // One cubic and one quadratic closed by a line; y flipped by hand below.
        let text = svg(r#"<path d="M 10 100 C 40 10 120 10 150 100 Q 80 190 10 100 Z"/>"#);
        let got = read_outline(&text, None).expect("outline");
        let v = |x: f64, y: f64| DVec2::new(x, -y);
        let c = [
            v(10.0, 100.0),
            v(40.0, 10.0),
            v(120.0, 10.0),
            v(150.0, 100.0),
        ];
        let q = [v(150.0, 100.0), v(80.0, 190.0), v(10.0, 100.0)];
        let diag = (DVec2::new(140.0, 180.0)).length();
        let tol = FLATTEN_TOLERANCE * diag;
        assert!(got.len() > 10);
        assert_eq!(got[0], c[0]);
        assert_ne!(got.last(), got.first(), "closing point must not repeat");
        for p in &got {
            let d = dist_to_curve(*p, |t| cubic(c, t)).min(dist_to_curve(*p, |t| quad(q, t)));
            assert!(d < 1e-5, "vertex {p} off the curves by {d}");
        }
        // Chords stay within the tolerance: test each edge midpoint (closing edge included).
        for i in 0..got.len() {
            let m = 0.5 * (got[i] + got[(i + 1) % got.len()]);
            let d = dist_to_curve(m, |t| cubic(c, t)).min(dist_to_curve(m, |t| quad(q, t)));
            assert!(d <= tol * 1.0001, "chord midpoint {m} off by {d} > {tol}");
        }
    }

    #[test]
    fn arcs_and_circles_lie_on_the_circle() {
        for body in [
            r#"<path d="M 150 100 A 50 50 0 1 1 50 100 A 50 50 0 1 1 150 100 Z"/>"#,
            r#"<circle cx="100" cy="100" r="50"/>"#,
        ] {
            let got = read_outline(&svg(body), None).expect("outline");
            let centre = DVec2::new(100.0, -100.0);
            assert!(got.len() >= 16);
            let tol = FLATTEN_TOLERANCE * (100.0f64 * 2.0f64.sqrt());
            for i in 0..got.len() {
                // usvg's cubic approximation of the arc is within ~3e-4 r of the circle.
                let r = (got[i] - centre).length();
                assert!((r - 50.0).abs() < 50.0 * 5e-4, "vertex radius {r}");
                let m = 0.5 * (got[i] + got[(i + 1) % got.len()]);
                let rm = (m - centre).length();
                assert!((rm - 50.0).abs() < tol + 50.0 * 5e-4, "chord radius {rm}");
            }
            assert!(polygon_area(&got).abs() > 0.99 * std::f64::consts::PI * 2500.0);
        }
    }

    #[test]
    fn resample_square_evenly() {
        let sq = vec![
            DVec2::new(0.0, 0.0),
            DVec2::new(3.0, 0.0),
            DVec2::new(3.0, 3.0),
            DVec2::new(0.0, 3.0),
        ];
        for count in [4, 7, 64, 101] {
            let r = resample(&sq, count);
            assert_eq!(r.len(), count);
            assert_eq!(r[0], sq[0]);
            let perimeter = 12.0;
            // Arc-length position of a point on the square's boundary.
            let pos = |p: DVec2| {
                if p.y.abs() < 1e-12 {
                    p.x
                } else if (p.x - 3.0).abs() < 1e-12 {
                    3.0 + p.y
                } else if (p.y - 3.0).abs() < 1e-12 {
                    6.0 + (3.0 - p.x)
                } else {
                    9.0 + (3.0 - p.y)
                }
            };
            for (j, &p) in r.iter().enumerate() {
                let expected = perimeter * j as f64 / count as f64;
                assert!((pos(p) - expected).abs() < 1e-9 * perimeter, "{count} {j}");
                // Consecutive gaps (closing gap included) equal perimeter / count.
                let next = if j + 1 < count {
                    pos(r[j + 1])
                } else {
                    perimeter
                };
                let gap = next - pos(p);
                assert!((gap - perimeter / count as f64).abs() < 1e-9 * perimeter);
            }
        }
        assert!(resample(&sq, 0).is_empty());
        assert!(resample(&[], 5).is_empty());
    }

    #[test]
    fn orientation() {
        let mut sq = vec![
            DVec2::new(0.0, 0.0),
            DVec2::new(0.0, 1.0),
            DVec2::new(1.0, 1.0),
            DVec2::new(1.0, 0.0),
        ];
        assert_eq!(polygon_area(&sq), -1.0);
        orient_ccw(&mut sq);
        assert_eq!(polygon_area(&sq), 1.0);
        assert_eq!(sq[0], DVec2::ZERO);
        orient_ccw(&mut sq);
        assert_eq!(polygon_area(&sq), 1.0);
    }

    /// True when two segments ab and cd intersect (touching counts).
    fn segments_intersect(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> bool {
        use crate::geometry::cross;
        let o = |p: DVec2, q: DVec2, r: DVec2| cross(q - p, r - p);
        let on = |p: DVec2, q: DVec2, r: DVec2| {
            r.x >= p.x.min(q.x) && r.x <= p.x.max(q.x) && r.y >= p.y.min(q.y) && r.y <= p.y.max(q.y)
        };
        let (d1, d2, d3, d4) = (o(c, d, a), o(c, d, b), o(a, b, c), o(a, b, d));
        if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
            && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
        {
            return true;
        }
        (d1 == 0.0 && on(c, d, a))
            || (d2 == 0.0 && on(c, d, b))
            || (d3 == 0.0 && on(a, b, c))
            || (d4 == 0.0 && on(a, b, d))
    }

    fn is_simple(poly: &[DVec2]) -> bool {
        let n = poly.len();
        for i in 0..n {
            for j in i + 1..n {
                let adjacent = j == i + 1 || (i == 0 && j == n - 1);
                if adjacent {
                    continue;
                }
                if segments_intersect(poly[i], poly[(i + 1) % n], poly[j], poly[(j + 1) % n]) {
                    return false;
                }
            }
        }
        true
    }

    #[test]
    fn simple_check_detects_a_bow_tie() {
        let bow = [
            DVec2::new(0.0, 0.0),
            DVec2::new(1.0, 1.0),
            DVec2::new(1.0, 0.0),
            DVec2::new(0.0, 1.0),
        ];
        assert!(!is_simple(&bow));
    }

    const EXAMPLES: [(&str, &str); 4] = [
        ("star", include_str!("../examples/svg/star.svg")),
        ("blob", include_str!("../examples/svg/blob.svg")),
        ("letter", include_str!("../examples/svg/letter.svg")),
        ("hand", include_str!("../examples/svg/hand.svg")),
    ];

    #[test]
    fn example_svgs_are_simple_outlines() {
        for (name, text) in EXAMPLES {
            let mut outline = read_outline(text, None).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert!(outline.len() >= 3, "{name}");
            assert!(
                is_simple(&outline),
                "{name} flattened outline self-intersects"
            );
            orient_ccw(&mut outline);
            assert!(polygon_area(&outline) > 0.0);
            let r = resample(&outline, DEFAULT_POINTS);
            assert_eq!(r.len(), DEFAULT_POINTS);
            assert!(is_simple(&r), "{name} resampled outline self-intersects");
            assert!(polygon_area(&r) > 0.0, "{name}");
        }
    }

    #[test]
    fn errors() {
        assert!(matches!(
            read_outline("<svg", None),
            Err(SvgError::Malformed(_))
        ));
        assert!(matches!(
            read_outline("not svg at all", None),
            Err(SvgError::Malformed(_))
        ));
        let open = svg(r#"<path id="open" d="M 0 0 L 10 0 L 10 10"/>"#);
        assert_eq!(read_outline(&open, None), Err(SvgError::NoClosedPath));
        assert_eq!(read_outline(&svg(""), None), Err(SvgError::NoClosedPath));
        assert_eq!(
            read_outline(&open, Some("open")),
            Err(SvgError::NotClosed {
                path: "'open'".into()
            })
        );
        let two =
            svg(r#"<path id="a" d="M 0 0 L 1 0 L 1 1 Z"/><path id="b" d="M 0 0 L 9 0 L 9 9 Z"/>"#);
        let e = read_outline(&two, Some("zzz")).expect_err("unknown id");
        assert_eq!(
            e,
            SvgError::UnknownId {
                id: "zzz".into(),
                found: vec!["a".into(), "b".into()]
            }
        );
        assert_eq!(
            e.to_string(),
            "no path with id 'zzz'; path ids found: 'a', 'b'"
        );
        assert_eq!(read_outline(&two, Some("b")).expect("b").len(), 3);
        let holes =
            svg(r#"<path id="ring" d="M 0 0 L 90 0 L 90 90 L 0 90 Z M 30 30 L 60 30 L 60 60 Z"/>"#);
        let e = read_outline(&holes, None).expect_err("holes");
        assert_eq!(
            e,
            SvgError::MultipleSubpaths {
                path: "'ring'".into(),
                count: 2
            }
        );
        assert_eq!(
            e.to_string(),
            "found 2 subpaths in path 'ring'; holes and multiple paths are not supported yet"
        );
        let flat = svg(r#"<path id="f" d="M 0 0 L 10 0 Z"/>"#);
        assert!(matches!(
            read_outline(&flat, None),
            Err(SvgError::Degenerate { .. }) | Err(SvgError::NoClosedPath)
        ));
    }

    /// A valid SVG with curves, an arc and transforms, for mutation fuzzing.
    const SEED: &str = r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 100 100"><g transform="rotate(10 50 50)"><path id="s" transform="scale(0.9)" d="M 10 50 C 10 10 90 10 90 50 Q 90 90 50 90 A 40 40 0 0 1 10 50 Z"/></g></svg>"#;

    #[test]
    fn seed_parses() {
        assert!(read_outline(SEED, Some("s")).is_ok());
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(400))]

        #[test]
        fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
            let text = String::from_utf8_lossy(&bytes);
            let _ = read_outline(&text, None);
            let _ = read_outline(&text, Some("s"));
        }

        #[test]
        fn mutated_svg_never_panics(
            edits in proptest::collection::vec((any::<u16>(), 0u8..3, any::<u8>()), 1..8)
        ) {
            let mut bytes = SEED.as_bytes().to_vec();
            for (pos, kind, byte) in edits {
                let i = usize::from(pos) % (bytes.len() + 1);
                // Printable-ish replacement bytes hit the path grammar more often.
                let b = b" -.0123456789eEMmLlCcQqAaZz<>/\"=gp"[usize::from(byte) % 34];
                match kind {
                    0 => bytes.insert(i, b),
                    1 if i < bytes.len() => { bytes.remove(i); }
                    _ if i < bytes.len() => bytes[i] = b,
                    _ => {}
                }
            }
            let text = String::from_utf8_lossy(&bytes);
            if let Ok(outline) = read_outline(&text, None) {
                prop_assert!(outline.len() >= 3);
                prop_assert!(outline.iter().all(|p| p.is_finite()));
                let r = resample(&outline, DEFAULT_POINTS);
                prop_assert_eq!(r.len(), DEFAULT_POINTS);
            }
        }
    }
}
