//! Painted shapes read from whole SVG files: parts with holes and colours, as dense polylines
//! that record their path nodes and corners.
//!
//! A morph needs the shape a browser would paint. This module reads it:
//!
//! * the text is parsed with `usvg`, which resolves styles, `<use>`, and converts rectangles,
//!   circles, ellipses and elliptical arcs (`A`) to cubic Béziers; every visible fill and
//!   stroke of every rendered element is a *layer*, in painter's order (submodule `paint`: strokes
//!   become the outlines tiny-skia's stroker fills for them; unpainted, transparent and hidden
//!   elements give no layer; usvg without its `text` feature drops text);
//! * each element's absolute transform is applied, then its Béziers are flattened into a dense
//!   polyline (tolerance [`DENSE_TOLERANCE`] × the diagonal of the element's control-point box,
//!   at most 1024 segments a curve), and y is flipped (SVG's y points down, ours up);
//! * every subpath is closed as a browser fills it: an open subpath gets its implicit closing
//!   segment; subpaths with fewer than 3 distinct points or no area fill nothing and are dropped;
//! * when no rings cross or touch and nothing is clipped, the rings are nested by containment;
//!   each face of the nesting takes the colour of the last layer that fills it by its own fill
//!   rule (`nonzero` or `evenodd`), and a ring is a boundary where the colours on its two sides
//!   differ: the outer ring of a part of the colour inside, a hole of the part outside. Rings
//!   with the same colour on both sides (a shape drawn over another) are dropped, so a colour's
//!   parts are the union of its elements;
//! * otherwise the painted region is found by boolean operations (submodule `boolean`): every layer
//!   resolved by its rule and cut to its clip paths, each minus what is painted after it, the
//!   pieces of one colour united.
//!
//! The result is a [`Shape`]: parts, each an outer ring (counter-clockwise) with its holes
//! (clockwise) and its colour, in document order. Every [`Contour`] keeps its path nodes (segment end points,
//! numbered in drawing order from the subpath's start, for `--start`) and its corners: nodes
//! where the polyline turns by more than the corner angle (default [`DEFAULT_CORNER_ANGLE`]°;
//! the smooth joins of real fonts and icons turn by well under 5°, their corners by 45° or more),
//! measured at the scale [`CORNER_SCALE`] so that sub-tolerance steps make no corners.
//!
//! `usvg` stores coordinates and transforms as `f32`, so read coordinates carry `f32` rounding
//! (relative error about 1e-7); everything after parsing is `f64`. Work is bounded: at most
//! [`MAX_DENSE_POINTS`] flattened points and [`MAX_RINGS`] rings per file.
//!
//! Nothing outside the document is ever opened ([`usvg_options`]): `<image>` elements are
//! ignored whatever their `href` (a file path, a URL or a data URL) — an image paints pixels,
//! not an outline — and there is no resources folder and no font loading (usvg's `text`
//! feature is off, so text is dropped).

use glam::DVec2;
use usvg::tiny_skia_path::{PathSegment, Point, Transform};

use crate::math::geometry::{point_in_polygon, polygon_area, segments_meet};
use crate::mesh::colour::Colour;

mod boolean;
mod paint;

/// Old default point count of an outline resampled by arc length ([`resample`]).
pub const DEFAULT_POINTS: usize = 48;

/// Flattening tolerance of the old outline reader, as a fraction of the path's control box.
pub const FLATTEN_TOLERANCE: f64 = 1e-3;

/// Dense flattening tolerance, as a fraction of the diagonal of an element's control box: ten
/// times finer than the default sampling tolerance, so samples are placed on the true curve.
pub const DENSE_TOLERANCE: f64 = 1e-4;

/// Default corner angle in degrees: a path node where the tangent turns by more is a corner.
pub const DEFAULT_CORNER_ANGLE: f64 = 30.0;

/// Features smaller than this fraction of the shape's bounding-box diagonal make no corners:
/// the turn at a node is measured between chords to the points this far away along the ring,
/// and of corners nearer each other than this only the sharpest stays (real files have steps of
/// 0.001 units that would otherwise give pairs of corners a hair apart).
pub const CORNER_SCALE: f64 = 1e-3;

/// Most flattened points read from one file (bounds the work on adversarial input).
pub const MAX_DENSE_POINTS: usize = 200_000;

/// Most rings (filled subpaths) read from one file.
pub const MAX_RINGS: usize = 1000;

/// Most line segments one Bézier is split into (bounds the work on adversarial input).
const MAX_SEGMENTS_PER_CURVE: usize = 1024;

/// Why a shape could not be read from SVG text.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SvgError {
    /// The text is not an SVG document usvg accepts (its message).
    #[error("malformed SVG: {0}")]
    Malformed(String),
    /// A path's data reaches a coordinate or arc radius beyond [`MAX_PATH_COORDINATE`] (or a
    /// non-finite one), checked before the document is converted.
    #[error(
        "path {path}: a coordinate or arc radius of {value:e} is beyond ±{:e} (an arc that large would take unbounded work to convert)",
        MAX_PATH_COORDINATE
    )]
    PathTooLarge {
        /// The path, as `'id'` or `#k (no id)` (k counts elements with path data).
        path: String,
        /// The first value out of range.
        value: f64,
    },
    /// The document paints nothing: no element has a visible fill or stroke with some area.
    #[error("nothing is painted: {why}")]
    NothingPainted {
        /// What the elements are instead (hidden, unpainted, transparent, without area).
        why: String,
    },
    /// No path has the requested id.
    #[error("no path with id '{id}'; path ids found: {}", list_ids(.found))]
    UnknownId {
        /// The id that was asked for.
        id: String,
        /// The non-empty ids of all paths, in document order.
        found: Vec<String>,
    },
    /// The element requested by id paints nothing.
    #[error("path {path} is not painted: it is {why}")]
    NotPainted {
        /// The path, as `'id'`.
        path: String,
        /// Why (hidden, no fill or stroke, or fully transparent).
        why: String,
    },
    /// The element requested by id encloses no area, or has non-finite coordinates.
    #[error("path {path} is degenerate (no subpath with 3 distinct points and some area)")]
    Degenerate {
        /// The path, as `'id'` or `#k (no id)`.
        path: String,
    },
    /// A coordinate is not finite after the transforms.
    #[error("path {path} has a non-finite coordinate after its transform")]
    NonFinite {
        /// The path, as `'id'` or `#k (no id)`.
        path: String,
    },
    /// The file flattens to too many points or rings.
    #[error("the file is too complex: {what} (the limit is {limit})")]
    TooComplex {
        /// What exceeded the limit.
        what: String,
        /// The limit.
        limit: usize,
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

/// One closed ring of a shape: a dense polyline (closing point not repeated) with its path nodes
/// and corners.
#[derive(Clone, Debug, PartialEq)]
pub struct Contour {
    /// The flattened points (y up); the first is the subpath's starting point.
    pub points: Vec<DVec2>,
    /// Indices into `points` of the path nodes (segment end points), in drawing order from the
    /// subpath's start: node 0 is always point 0. On an outline made by a union, the path nodes
    /// it kept and the points where outlines crossed, from its node first in the document.
    pub nodes: Vec<usize>,
    /// Indices into `points` of the nodes that are corners, ascending.
    pub corners: Vec<usize>,
}

/// One connected filled part: an outer contour (counter-clockwise) and its holes (clockwise).
#[derive(Clone, Debug, PartialEq)]
pub struct Part {
    /// The outer boundary, counter-clockwise (y up).
    pub outer: Contour,
    /// The holes, each clockwise, in document order.
    pub holes: Vec<Contour>,
    /// The colour the part is painted with (its element's fill or stroke colour, opacities
    /// multiplied in); `None` for a pattern fill, whose colour is not one.
    pub colour: Option<Colour>,
}

/// A filled plane shape: its parts in document order.
#[derive(Clone, Debug, PartialEq)]
pub struct Shape {
    /// The parts (at least one).
    pub parts: Vec<Part>,
}

impl Shape {
    /// Every contour, part by part (outer ring, then its holes).
    pub fn contours(&self) -> impl Iterator<Item = &Contour> {
        self.parts
            .iter()
            .flat_map(|p| std::iter::once(&p.outer).chain(&p.holes))
    }

    /// The bounding-box diagonal of the whole shape.
    pub fn diagonal(&self) -> f64 {
        let b = self
            .contours()
            .flat_map(|c| &c.points)
            .fold(crate::math::geometry::Bounds::EMPTY, |b, p| b.with(*p));
        if b.is_empty() { 0.0 } else { b.size().length() }
    }
}

/// One ring of a layer in final coordinates, before nesting.
struct RawRing {
    /// Index of its layer in painter's order.
    layer: usize,
    /// Dense points, closing point not repeated.
    points: Vec<DVec2>,
    /// Path nodes (indices into `points`, ascending).
    nodes: Vec<usize>,
}

/// The usvg options every SVG is parsed with: `<image>` hrefs are never resolved (neither a
/// file path, which usvg would otherwise open and read whole, nor a data URL), and relative
/// paths have no resources folder to be resolved against.
pub fn usvg_options() -> usvg::Options<'static> {
    usvg::Options {
        resources_dir: None,
        image_href_resolver: usvg::ImageHrefResolver {
            resolve_data: Box::new(|_, _, _| None),
            resolve_string: Box::new(|_, _| None),
        },
        ..usvg::Options::default()
    }
}

/// The largest magnitude a path's coordinates (tracked through relative commands) and arc
/// radii may reach, in its own units. The SVG library flattens each arc into a number of cubic
/// pieces that grows with its radius (as (radius / 0.1)^(1/6) per turn: about 500 at this
/// bound, but 10⁵⁰ at a radius of 10³⁰⁰ or endless at infinity), so a few bytes of path data
/// could otherwise take unbounded time and memory; no real drawing comes near this.
pub const MAX_PATH_COORDINATE: f64 = 1e15;

/// Whether `v` is finite and within ±[`MAX_PATH_COORDINATE`].
fn within_bound(v: f64) -> bool {
    v.is_finite() && v.abs() <= MAX_PATH_COORDINATE
}

/// Refuses path data (`d` of any element), and circle, ellipse and rect radii and sizes, with a
/// coordinate or radius beyond [`MAX_PATH_COORDINATE`], following the current point through relative commands as the SVG
/// path grammar does; data that does not parse is left to the SVG library to judge.
fn check_path_data(xml: &usvg::roxmltree::Document) -> Result<(), SvgError> {
    use svgtypes::PathSegment as S;
    // Basic shapes are turned into arcs of their radii too (in f32, so bounded, but a radius
    // of 3e38 still costs hundreds of MB): the same bound on their radii and sizes.
    for node in xml.descendants().filter(|n| n.is_element()) {
        if !matches!(node.tag_name().name(), "circle" | "ellipse" | "rect") {
            continue;
        }
        for name in ["r", "rx", "ry", "width", "height"] {
            let Some(value) = node
                .attribute(name)
                .and_then(|v| v.parse::<svgtypes::Length>().ok())
            else {
                continue;
            };
            if !within_bound(value.number) {
                let path = match node.attribute("id") {
                    Some(id) if !id.is_empty() => format!("'{id}'"),
                    _ => format!("<{}> (no id)", node.tag_name().name()),
                };
                return Err(SvgError::PathTooLarge {
                    path,
                    value: value.number,
                });
            }
        }
    }
    let with_d = xml.descendants().filter(|n| n.has_attribute("d"));
    for (k, node) in with_d.enumerate() {
        let d = node.attribute("d").unwrap_or_default();
        let (mut x, mut y, mut start) = (0.0f64, 0.0f64, (0.0f64, 0.0f64));
        for segment in svgtypes::PathParser::from(d) {
            let Ok(segment) = segment else { break };
            let to = |abs: bool, (cx, cy): (f64, f64), (tx, ty): (f64, f64)| {
                if abs { (tx, ty) } else { (cx + tx, cy + ty) }
            };
            let mut radii = (0.0, 0.0);
            (x, y) = match segment {
                S::MoveTo { abs, x: tx, y: ty } => {
                    let p = to(abs, (x, y), (tx, ty));
                    start = p;
                    p
                }
                S::LineTo { abs, x: tx, y: ty }
                | S::SmoothQuadratic { abs, x: tx, y: ty }
                | S::CurveTo {
                    abs, x: tx, y: ty, ..
                }
                | S::SmoothCurveTo {
                    abs, x: tx, y: ty, ..
                }
                | S::Quadratic {
                    abs, x: tx, y: ty, ..
                } => to(abs, (x, y), (tx, ty)),
                S::HorizontalLineTo { abs, x: tx } => (if abs { tx } else { x + tx }, y),
                S::VerticalLineTo { abs, y: ty } => (x, if abs { ty } else { y + ty }),
                S::EllipticalArc {
                    abs,
                    rx,
                    ry,
                    x: tx,
                    y: ty,
                    ..
                } => {
                    radii = (rx, ry);
                    to(abs, (x, y), (tx, ty))
                }
                S::ClosePath { .. } => start,
            };
            let worst = [x, y, radii.0, radii.1]
                .into_iter()
                .find(|&v| !within_bound(v));
            if let Some(value) = worst {
                let path = match node.attribute("id") {
                    Some(id) if !id.is_empty() => format!("'{id}'"),
                    _ => format!("#{k} (no id)"),
                };
                return Err(SvgError::PathTooLarge { path, value });
            }
        }
    }
    Ok(())
}

/// The document as usvg reads it: parsed (DTDs allowed), its path data checked against
/// [`MAX_PATH_COORDINATE`] before conversion, then converted (one XML parse).
fn parse_tree(text: &str) -> Result<usvg::Tree, SvgError> {
    let xml = usvg::roxmltree::Document::parse_with_options(
        text,
        usvg::roxmltree::ParsingOptions {
            allow_dtd: true,
            ..Default::default()
        },
    )
    .map_err(|e| SvgError::Malformed(e.to_string()))?;
    check_path_data(&xml)?;
    usvg::Tree::from_xmltree(&xml, &usvg_options()).map_err(|e| SvgError::Malformed(e.to_string()))
}

/// The canvas of an SVG document, `[0, 0, width, height]`: the region its drawing is seen in,
/// in the coordinates [`read_shape`] gives its points (the root `viewBox` and every transform
/// flattened, as the SVG library does; y down here, so a shape point `(x, y)` is the canvas
/// point `(x, −y)`). For the common icon, whose `width` and `height` equal its `viewBox` size
/// (or are missing), these are the file's own user units.
pub fn canvas(text: &str) -> Result<[f64; 4], SvgError> {
    let tree = parse_tree(text)?;
    let size = tree.size();
    Ok([0.0, 0.0, f64::from(size.width()), f64::from(size.height())])
}

/// Reads the painted shape of an SVG document (see the module docs), in y-up coordinates.
///
/// With `path_id = None` everything the document paints is read; with `Some(id)` only the
/// element with that id (its fill and its stroke, all of its subpaths). `corner_angle` is in
/// degrees.
pub fn read_shape(text: &str, path_id: Option<&str>, corner_angle: f64) -> Result<Shape, SvgError> {
    let tree = parse_tree(text)?;
    let paint::Scene {
        elements,
        mut layers,
        clips,
    } = paint::collect(&tree)?;

    match path_id {
        Some(id) => {
            let Some(k) = elements.iter().position(|e| e.id == id) else {
                return Err(SvgError::UnknownId {
                    id: id.to_string(),
                    found: elements
                        .iter()
                        .filter(|e| !e.id.is_empty())
                        .map(|e| e.id.clone())
                        .collect(),
                });
            };
            if let Some(why) = elements[k].unpainted {
                return Err(SvgError::NotPainted {
                    path: elements[k].label.clone(),
                    why: why.describe().to_string(),
                });
            }
            layers.retain(|l| l.element == k);
        }
        // A layer painted again exactly (same rings, rule, colour and clips) adds nothing.
        None => {
            let mut kept: Vec<paint::Layer> = Vec::with_capacity(layers.len());
            for l in layers {
                let again = kept.iter().any(|q| {
                    q.evenodd == l.evenodd
                        && q.colour == l.colour
                        && q.clips == l.clips
                        && q.subpaths == l.subpaths
                });
                if !again {
                    kept.push(l);
                }
            }
            layers = kept;
        }
    }

    // The rings that fill something: 3 points or more, some area.
    let mut ring_count = 0usize;
    for l in &mut layers {
        if l.subpaths.iter().flat_map(|s| &s.0).any(|q| !q.is_finite()) {
            return Err(SvgError::NonFinite {
                path: elements[l.element].label.clone(),
            });
        }
        l.subpaths.retain(|(points, _)| has_area(points));
        ring_count += l.subpaths.len();
    }
    let used: std::collections::BTreeSet<usize> = layers
        .iter()
        .flat_map(|l| l.clips.iter().copied())
        .collect();
    for &c in &used {
        for (subpaths, _) in &clips[c].paths {
            if subpaths.iter().flat_map(|s| &s.0).any(|q| !q.is_finite()) {
                return Err(SvgError::NonFinite {
                    path: "of a clip path".into(),
                });
            }
            ring_count += subpaths.len();
        }
    }
    if ring_count > MAX_RINGS {
        return Err(SvgError::TooComplex {
            what: format!("{ring_count} filled subpaths"),
            limit: MAX_RINGS,
        });
    }
    let layered: std::collections::BTreeSet<usize> = layers
        .iter()
        .filter(|l| !l.subpaths.is_empty())
        .map(|l| l.element)
        .collect();
    layers.retain(|l| !l.subpaths.is_empty());
    if layers.is_empty() {
        return Err(match path_id {
            Some(id) => SvgError::Degenerate {
                path: format!("'{id}'"),
            },
            None => SvgError::NothingPainted {
                why: paint::summary(&elements, &layered),
            },
        });
    }

    // Rings that neither cross nor touch, without clips: nesting by containment, as exact as
    // the flattening. Else boolean operations.
    if layers.iter().all(|l| l.clips.is_empty()) {
        let rings: Vec<RawRing> = layers
            .iter()
            .enumerate()
            .flat_map(|(k, l)| {
                l.subpaths.iter().map(move |(points, nodes)| RawRing {
                    layer: k,
                    points: points.clone(),
                    nodes: nodes.clone(),
                })
            })
            .collect();
        let polys: Vec<&[DVec2]> = rings.iter().map(|r| r.points.as_slice()).collect();
        if first_crossing(&polys).is_none() {
            return Ok(assemble(rings, &layers, corner_angle));
        }
    }
    let parts = boolean::paint(&layers, &clips, corner_angle);
    let points: usize = parts
        .iter()
        .flat_map(|p| std::iter::once(&p.outer).chain(&p.holes))
        .map(|c| c.points.len())
        .sum();
    if points > MAX_DENSE_POINTS {
        return Err(SvgError::TooComplex {
            what: format!("{points} points in the painted outlines"),
            limit: MAX_DENSE_POINTS,
        });
    }
    if parts.is_empty() {
        return Err(SvgError::NothingPainted {
            why: "everything painted is clipped away or thinner than the flattening tolerance"
                .into(),
        });
    }
    Ok(Shape { parts })
}

/// Whether a closed ring can fill anything: 3 points or more, not all on one line (up to
/// 10⁻¹² of its box's diagonal squared). A ring crossing itself may have a signed area of
/// zero (the inside of a stroked square's outline, whose loops wind both ways) and still
/// fill, so the test is on the triangles fanned from its first point, not on its area.
fn has_area(points: &[DVec2]) -> bool {
    if points.len() < 3 {
        return false;
    }
    let d = crate::math::geometry::Bounds::of(points).size().length();
    let p0 = points[0];
    let fan: f64 = points
        .windows(2)
        .map(|w| (w[0] - p0).perp_dot(w[1] - p0).abs())
        .sum();
    0.5 * fan > 1e-12 * d * d
}

/// Nests the (non-crossing) rings of `layers` and builds the parts: each face of the nesting
/// takes the colour of the last layer that fills it by its own rule (painter's order), a ring
/// is a boundary where the colours on its two sides differ, and a boundary is the outer ring
/// of a part of the colour inside it and a hole of the part of the colour outside it.
fn assemble(rings: Vec<RawRing>, layers: &[paint::Layer], corner_angle: f64) -> Shape {
    let n = rings.len();
    let bounds = rings
        .iter()
        .flat_map(|r| &r.points)
        .fold(crate::math::geometry::Bounds::EMPTY, |b, p| b.with(*p));
    let scale = CORNER_SCALE * bounds.size().length();
    let areas: Vec<f64> = rings.iter().map(|r| polygon_area(&r.points)).collect();
    // parent[i]: the smallest ring containing ring i.
    let mut parent: Vec<Option<usize>> = vec![None; n];
    for i in 0..n {
        let q = rings[i].points[0];
        for j in 0..n {
            if i == j || areas[j].abs() <= areas[i].abs() {
                continue;
            }
            if point_in_polygon(q, &rings[j].points)
                && parent[i].is_none_or(|p| areas[j].abs() < areas[p].abs())
            {
                parent[i] = Some(j);
            }
        }
    }
    // The face inside ring i (outside its children) is painted by the last layer filling it.
    let face: Vec<Option<Option<Colour>>> = (0..n)
        .map(|i| {
            let mut winding: std::collections::BTreeMap<usize, i64> = Default::default();
            let mut r = Some(i);
            while let Some(k) = r {
                *winding.entry(rings[k].layer).or_default() += if areas[k] > 0.0 { 1 } else { -1 };
                r = parent[k];
            }
            winding
                .iter()
                .rev()
                .find(|&(&l, &w)| {
                    if layers.get(l).is_some_and(|l| l.evenodd) {
                        w % 2 != 0
                    } else {
                        w != 0
                    }
                })
                .map(|(&l, _)| layers.get(l).and_then(|l| l.colour))
        })
        .collect();
    let outside = |i: usize| parent[i].and_then(|p| face[p]);
    let kept: Vec<bool> = (0..n).map(|i| face[i] != outside(i)).collect();
    // Holes belong to their nearest kept ancestor (an outer ring, see the module docs).
    let mut part_of: Vec<Option<usize>> = vec![None; n];
    let mut parts: Vec<(usize, Option<Colour>, Vec<usize>)> = Vec::new();
    for i in 0..n {
        if let (true, Some(colour)) = (kept[i], face[i]) {
            part_of[i] = Some(parts.len());
            parts.push((i, colour, Vec::new()));
        }
    }
    for i in 0..n {
        if kept[i] && outside(i).is_some() {
            let mut r = parent[i];
            while let Some(k) = r {
                if kept[k] {
                    break;
                }
                r = parent[k];
            }
            if let Some(part) = r.and_then(|k| part_of[k]) {
                parts[part].2.push(i);
            }
        }
    }
    let take = |i: usize, ccw: bool| {
        let r = &rings[i];
        contour(r.points.clone(), r.nodes.clone(), ccw, corner_angle, scale)
    };
    Shape {
        parts: parts
            .into_iter()
            .map(|(outer, colour, holes)| Part {
                outer: take(outer, true),
                holes: holes.into_iter().map(|h| take(h, false)).collect(),
                colour,
            })
            .collect(),
    }
}

/// A contour oriented as asked (point 0 kept first), with its corners found.
/// `scale` is the size below which features do not make corners ([`CORNER_SCALE`] × the
/// shape's diagonal).
fn contour(
    mut points: Vec<DVec2>,
    mut nodes: Vec<usize>,
    ccw: bool,
    corner_angle: f64,
    scale: f64,
) -> Contour {
    let n = points.len();
    if (polygon_area(&points) > 0.0) != ccw && n > 1 {
        points[1..].reverse();
        for k in nodes.iter_mut() {
            *k = (n - *k) % n;
        }
    }
    let limit = corner_angle.to_radians();
    // The turn at node i between chords to the points at least `scale` away along the ring
    // (at most half-way round): a turn made of features smaller than that is not a corner.
    let turn = |i: usize| {
        let reach = |step: usize| {
            let mut k = i;
            for _ in 0..n / 2 {
                k = (k + step) % n;
                if (points[k] - points[i]).length() >= scale {
                    break;
                }
            }
            points[k]
        };
        let (a, b, c) = (reach(n - 1), points[i], reach(1));
        let (u, v) = (b - a, c - b);
        u.perp_dot(v).atan2(u.dot(v)).abs()
    };
    let mut sharp: Vec<(usize, f64)> = nodes
        .iter()
        .map(|&i| (i, turn(i)))
        .filter(|&(_, t)| t > limit)
        .collect();
    sharp.sort_by_key(|x| x.0);
    sharp.dedup_by_key(|x| x.0);
    // Of corners nearer each other than `scale`, the sharper one stays (ties: the first).
    let mut corners: Vec<usize> = Vec::new();
    let mut order: Vec<(usize, f64)> = sharp.clone();
    order.sort_by(|x, y| y.1.total_cmp(&x.1).then(x.0.cmp(&y.0)));
    for (i, _) in order {
        if corners
            .iter()
            .all(|&k| (points[k] - points[i]).length() >= scale)
        {
            corners.push(i);
        }
    }
    corners.sort_unstable();
    Contour {
        points,
        nodes,
        corners,
    }
}

/// All pairs of touching segments among closed rings, as `((ring, segment), (ring, segment))`
/// with the first smaller, sorted; segments adjacent in one ring (sharing a point) are skipped.
/// Segment `k` of a ring runs from point `k` to point `k + 1` (mod its length). A sweep over x
/// keeps the work near O(s log s) for s segments on ordinary input; at most `limit` pairs.
pub fn touching_segments(
    rings: &[&[DVec2]],
    limit: usize,
) -> Vec<((usize, usize), (usize, usize))> {
    let mut segs: Vec<(f64, f64, usize, usize)> = Vec::new();
    for (r, ring) in rings.iter().enumerate() {
        let n = ring.len();
        for k in 0..n {
            let (a, b) = (ring[k], ring[(k + 1) % n]);
            segs.push((a.x.min(b.x), a.x.max(b.x), r, k));
        }
    }
    segs.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.2.cmp(&y.2)).then(x.3.cmp(&y.3)));
    let seg = |r: usize, k: usize| {
        let ring = rings[r];
        (ring[k], ring[(k + 1) % ring.len()])
    };
    let mut found = Vec::new();
    let mut active: Vec<(f64, f64, usize, usize)> = Vec::new();
    for &s in &segs {
        active.retain(|t| t.1 >= s.0);
        let (a, b) = seg(s.2, s.3);
        let (ylo, yhi) = (a.y.min(b.y), a.y.max(b.y));
        for t in &active {
            let (c, d) = seg(t.2, t.3);
            if c.y.max(d.y) < ylo || c.y.min(d.y) > yhi {
                continue;
            }
            if t.2 == s.2 {
                let n = rings[s.2].len();
                if (t.3 + 1) % n == s.3 || (s.3 + 1) % n == t.3 {
                    continue;
                }
            }
            if segments_meet(a, b, c, d) {
                let (p, q) = ((s.2, s.3), (t.2, t.3));
                found.push(if p < q { (p, q) } else { (q, p) });
                if found.len() >= limit {
                    found.sort_unstable();
                    return found;
                }
            }
        }
        active.push(s);
    }
    found.sort_unstable();
    found
}

/// The first pair of rings (by index) that cross or touch, with a point near the contact.
fn first_crossing(rings: &[&[DVec2]]) -> Option<(usize, usize, DVec2)> {
    let pairs = touching_segments(rings, usize::MAX);
    let ((r, k), (s, _)) = *pairs.first()?;
    Some((r, s, rings[r][k]))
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

/// Flattens a path into its subpaths (only those with at least one drawing segment), each
/// closed (closing point dropped when it repeats the first) with its node indices.
fn flatten_path(data: &usvg::tiny_skia_path::Path, t: Transform) -> Vec<(Vec<DVec2>, Vec<usize>)> {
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
    let tol = DENSE_TOLERANCE * (hi - lo).length();

    let mut subpaths = Vec::new();
    let mut current: Vec<DVec2> = Vec::new();
    let mut nodes: Vec<usize> = Vec::new();
    let finish = move |current: &mut Vec<DVec2>, nodes: &mut Vec<usize>, out: &mut Vec<_>| {
        let mut pts = std::mem::take(current);
        let mut ns = std::mem::take(nodes);
        if pts.len() >= 2 {
            if pts.first() == pts.last() {
                pts.pop();
                let n = pts.len();
                for k in ns.iter_mut() {
                    *k %= n.max(1);
                }
                ns.sort_unstable();
                ns.dedup();
            }
            let (pts, ns) = remove_spikes(pts, ns, tol, 0.0);
            if pts.len() >= 2 {
                out.push((pts, ns));
            }
        }
    };
    let push = |current: &mut Vec<DVec2>, p: DVec2| {
        if current.last() != Some(&p) {
            current.push(p);
        }
    };
    let node = |current: &[DVec2], nodes: &mut Vec<usize>| {
        let k = current.len().saturating_sub(1);
        if nodes.last() != Some(&k) {
            nodes.push(k);
        }
    };
    for s in &segs {
        match *s {
            Seg::Move(p) => {
                finish(&mut current, &mut nodes, &mut subpaths);
                current.push(p);
                nodes.push(0);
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
            Seg::Close => {}
        }
        if !matches!(s, Seg::Move(_) | Seg::Close) {
            node(&current, &mut nodes);
        }
    }
    finish(&mut current, &mut nodes, &mut subpaths);
    subpaths
}

/// Drops spikes: points where a closed polyline turns back along itself (turn of 180° up to
/// a sine of [`SPIKE_SINE`], as `L a L b L a` draws, or a fold whose triangle with its two
/// neighbours is at most `width` wide: twice its area over its longer leg), and points within
/// `eps` (the flattening tolerance) of the point before them (or, for the last point, of the
/// first: a file rounded to 3 decimals may end 0.001 away from its start), until none is left.
/// A browser fills nothing of a spike, and the outline would touch itself there (a fold a
/// hair wide makes triangles no solver can use); a near-repeated point would make a spurious
/// corner. A removed node moves to the point before it.
pub(super) fn remove_spikes(
    mut pts: Vec<DVec2>,
    mut nodes: Vec<usize>,
    eps: f64,
    width: f64,
) -> (Vec<DVec2>, Vec<usize>) {
    loop {
        let n = pts.len();
        if n < 3 {
            return (pts, nodes);
        }
        let bad = |i: usize| {
            let (a, b, c) = (pts[(i + n - 1) % n], pts[i], pts[(i + 1) % n]);
            let (u, v) = (b - a, c - b);
            let near = (i > 0 && u.length() <= eps) || (i == n - 1 && v.length() <= eps);
            u == DVec2::ZERO
                || near
                || (u.dot(v) < 0.0
                    && u.perp_dot(v).abs()
                        <= (SPIKE_SINE * u.length() * v.length())
                            .max(width * u.length().max(v.length())))
        };
        // Of two neighbours both bad, only the first goes in this pass: the second is judged
        // again against its new neighbour (a spike followed by near points would otherwise
        // take the points that end it along with it).
        let mut keep: Vec<bool> = vec![true; n];
        for i in 0..n {
            let before = if i == 0 { n - 1 } else { i - 1 };
            let first_gone = i == n - 1 && !keep[0];
            if bad(i) && keep[before] && !first_gone {
                keep[i] = false;
            }
        }
        if keep.iter().all(|&k| k) {
            return (pts, nodes);
        }
        // New index of each old point: the last kept point at or before it.
        let mut new_index = vec![0usize; n];
        let mut next = 0usize;
        for i in 0..n {
            if keep[i] {
                new_index[i] = next;
                next += 1;
            } else {
                new_index[i] = next.saturating_sub(1);
            }
        }
        pts = (0..n).filter(|&i| keep[i]).map(|i| pts[i]).collect();
        nodes = nodes.iter().map(|&k| new_index[k]).collect();
        nodes.sort_unstable();
        nodes.dedup();
        if nodes.first() != Some(&0) {
            nodes.insert(0, 0);
        }
    }
}

/// Largest sine of the turn at a point counted as a spike ([`remove_spikes`]): f32 coordinates
/// retracing a segment agree to about 1e-7.
const SPIKE_SINE: f64 = 1e-5;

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

    /// The outer ring of the only part, as the old single-outline reader gave it.
    fn read_outline(text: &str, id: Option<&str>) -> Result<Vec<DVec2>, SvgError> {
        let s = read_shape(text, id, DEFAULT_CORNER_ANGLE)?;
        Ok(s.parts[0].outer.points.clone())
    }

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
    fn huge_arcs_are_refused_before_conversion() {
        let svg = |d: &str| {
            format!(
                r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 10 10"><path id="p" d="{d}"/></svg>"#
            )
        };
        // Without the check these never return: the arc becomes ~1e50 (or endless) cubics.
        for (d, value) in [
            ("M0 0 A1e300 1e300 0 1 1 1 0 Z", 1e300),
            ("M0 0 A5 1e200 0 1 1 1 0 Z", 1e200),
            ("M0 0 L1e300 0 A1 1 0 1 1 0 1 Z", 1e300),
        ] {
            match read_shape(&svg(d), None, 30.0) {
                Err(SvgError::PathTooLarge { path, value: v }) => {
                    assert_eq!(path, "'p'");
                    assert_eq!(v, value, "{d}");
                }
                other => panic!("{d}: {:?}", other.map(|_| ())),
            }
        }
        // Relative steps add up: ten steps of 2e14 reach 2e15.
        let far = format!("M0 0 {} a1 1 0 1 1 1 0 z", "l2e14 0 ".repeat(10));
        assert!(matches!(
            read_shape(&svg(&far), None, 30.0),
            Err(SvgError::PathTooLarge { .. })
        ));
        // A number too large for f64 does not parse: the path is dropped, not looped on.
        assert!(read_shape(&svg("M0 0 A1e309 5 0 1 1 1 0 Z"), None, 30.0).is_err());
        // Basic shapes' radii too.
        let circle = r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 10 10"><circle cx="5" cy="5" r="3e38"/></svg>"#;
        assert!(matches!(
            read_shape(circle, None, 30.0),
            Err(SvgError::PathTooLarge { value, .. }) if value == 3e38
        ));
        // Ordinary arcs, large and small, are read.
        let ok = "M0 0 A5 5 0 1 1 10 0 A5 5 0 1 1 0 0 Z";
        assert!(read_shape(&svg(ok), None, 30.0).is_ok());
    }

    #[allow(unsafe_code, reason = "a test fixture: the C call that makes a FIFO")]
    #[test]
    fn images_are_never_opened() {
        use std::os::unix::ffi::OsStrExt;
        let dir = tempfile::tempdir().expect("temp dir");
        let fifo = dir.path().join("fifo");
        let c = std::ffi::CString::new(fifo.as_os_str().as_bytes()).expect("no NUL");
        // SAFETY: `c` is a valid NUL-terminated path.
        assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0, "mkfifo");
        // A one-pixel PNG as a data URL, and a nested SVG with a path, which would add a part
        // if it were resolved.
        let png = "data:image/png;base64,iVBORw0KGgoAAAANSUhEUgAAAAEAAAABCAYAAAAfFcSJAAAADUlEQVR42mNk+M9QDwADhgGAWjR9awAAAABJRU5ErkJggg==";
        let nested = "data:image/svg+xml;utf8,%3Csvg xmlns='http://www.w3.org/2000/svg' width='10' height='10'%3E%3Cpath d='M0 0H10V10Z'/%3E%3C/svg%3E";
        let square = r#"<path d="M 10 10 L 60 10 L 60 60 L 10 60 Z"/>"#;
        let plain = read_shape(&svg(square), None, DEFAULT_CORNER_ANGLE).expect("square");
        for href in [
            "/dev/zero",
            fifo.to_str().expect("UTF-8 temp path"),
            "fifo",
            "/etc/passwd",
            png,
            nested,
        ] {
            let start = std::time::Instant::now();
            let text = svg(&format!(
                r#"{square}<image x="100" y="100" width="50" height="50" href="{href}"/>
                   <image x="100" y="0" width="50" height="50" xlink:href="{href}" xmlns:xlink="http://www.w3.org/1999/xlink"/>"#
            ));
            let shape = read_shape(&text, None, DEFAULT_CORNER_ANGLE).expect("the square");
            assert!(
                start.elapsed() < std::time::Duration::from_secs(2),
                "{href}"
            );
            assert_eq!(shape.parts.len(), 1, "{href}");
            assert_eq!(shape.parts[0].outer.points, plain.parts[0].outer.points);
        }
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
        let mut expected: Vec<DVec2> = local
            .iter()
            .map(|&(x, y)| {
                let q = g_t(g_r(g_s(p_t(p_r(p_s(DVec2::new(x, y)))))));
                DVec2::new(q.x, -q.y)
            })
            .collect();
        // Outer rings come out counter-clockwise, from the same first point.
        orient_ccw(&mut expected);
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
        let expected = [(40.0, -38.5), (46.0, -44.5), (60.0, -42.5), (60.0, -38.5)];
        assert_eq!(got.len(), 4);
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
        let tol = DENSE_TOLERANCE * diag;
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

    fn is_simple(poly: &[DVec2]) -> bool {
        let n = poly.len();
        for i in 0..n {
            for j in i + 1..n {
                let adjacent = j == i + 1 || (i == 0 && j == n - 1);
                if adjacent {
                    continue;
                }
                if segments_meet(poly[i], poly[(i + 1) % n], poly[j], poly[(j + 1) % n]) {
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
        ("star", include_str!("../../examples/svg/star.svg")),
        ("blob", include_str!("../../examples/svg/blob.svg")),
        ("letter", include_str!("../../examples/svg/letter.svg")),
        ("hand", include_str!("../../examples/svg/hand.svg")),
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

    fn shape(body: &str) -> Result<Shape, SvgError> {
        read_shape(&svg(body), None, DEFAULT_CORNER_ANGLE)
    }

    /// Counts of (parts, holes per part).
    fn layout(s: &Shape) -> Vec<usize> {
        s.parts.iter().map(|p| p.holes.len()).collect()
    }

    /// Invariants of every shape read: outer rings CCW, holes CW and inside their outer ring,
    /// finite points, node 0 at point 0, corners among the nodes, no ring touching another
    /// of its colour.
    fn check_invariants(s: &Shape) {
        assert!(!s.parts.is_empty());
        let mut all: Vec<(Option<Colour>, &[DVec2])> = Vec::new();
        for p in &s.parts {
            assert!(polygon_area(&p.outer.points) > 0.0);
            for h in &p.holes {
                assert!(polygon_area(&h.points) < 0.0);
                assert!(point_in_polygon(h.points[0], &p.outer.points));
            }
            for c in std::iter::once(&p.outer).chain(&p.holes) {
                assert!(c.points.len() >= 3 && c.points.iter().all(|q| q.is_finite()));
                assert_eq!(c.nodes.first(), Some(&0));
                assert!(c.corners.iter().all(|k| c.nodes.contains(k)));
                all.push((p.colour, &c.points));
            }
        }
        // Rings of one colour never touch (parts of different colours may share edges).
        for (colour, _) in &all {
            let same: Vec<&[DVec2]> = all
                .iter()
                .filter(|(c, _)| c == colour)
                .map(|x| x.1)
                .collect();
            assert!(touching_segments(&same, 1).is_empty());
        }
    }

    #[test]
    fn an_open_subpath_is_closed_as_a_browser_fills_it() {
        let s = shape(r#"<path d="M 0 0 L 10 0 L 10 10"/>"#).expect("filled");
        check_invariants(&s);
        let ring = &s.parts[0].outer.points;
        assert_eq!(ring.len(), 3);
        assert!((polygon_area(ring) - 50.0).abs() < 1e-9);
        // The same path with Z reads the same.
        assert_eq!(shape(r#"<path d="M 0 0 L 10 0 L 10 10 Z"/>"#), Ok(s));
    }

    const OUTER_CW: &str = "M 0 0 L 90 0 L 90 90 L 0 90 Z";
    const INNER_CW: &str = "M 30 30 L 60 30 L 60 60 L 30 60 Z";
    const INNER_CCW: &str = "M 30 30 L 30 60 L 60 60 L 60 30 Z";

    #[test]
    fn holes_by_nonzero_and_by_evenodd() {
        // nonzero: an inner ring drawn the other way is a hole, the same way is filled over.
        let hole = shape(&format!(r#"<path d="{OUTER_CW} {INNER_CCW}"/>"#)).expect("hole");
        check_invariants(&hole);
        assert_eq!(layout(&hole), vec![1]);
        let hole_area = polygon_area(&hole.parts[0].holes[0].points);
        assert!((hole_area + 900.0).abs() < 1e-9, "{hole_area}");
        let full = shape(&format!(r#"<path d="{OUTER_CW} {INNER_CW}"/>"#)).expect("full");
        assert_eq!(layout(&full), vec![0]);
        // evenodd: a hole either way.
        for inner in [INNER_CW, INNER_CCW] {
            let s = shape(&format!(
                r#"<path fill-rule="evenodd" d="{OUTER_CW} {inner}"/>"#
            ))
            .expect("evenodd");
            check_invariants(&s);
            assert_eq!(layout(&s), vec![1]);
        }
        // An island inside the hole is a second part; a separate element inside a filled area
        // adds nothing (the union).
        let island = "M 40 40 L 50 40 L 50 50 L 40 50 Z";
        let s = shape(&format!(
            r#"<path fill-rule="evenodd" d="{OUTER_CW} {INNER_CW} {island}"/>"#
        ))
        .expect("island");
        check_invariants(&s);
        assert_eq!(layout(&s), vec![1, 0]);
        let s = shape(&format!(r#"<path d="{OUTER_CW}"/><path d="{INNER_CW}"/>"#)).expect("union");
        assert_eq!(layout(&s), vec![0]);
        // A second element filling the first's hole exactly touches it all along: the union
        // is the whole square, without a hole.
        let s = shape(&format!(
            r#"<path fill-rule="evenodd" d="{OUTER_CW} {INNER_CW}"/><path d="{INNER_CW}"/>"#
        ))
        .expect("hole filled");
        check_invariants(&s);
        assert_eq!(layout(&s), vec![0]);
        assert!((polygon_area(&s.parts[0].outer.points) - 8100.0).abs() < 1e-6);
        // Filling it with a smaller square leaves a ring-shaped hole: two parts, one hole.
        let s = shape(&format!(
            r#"<path fill-rule="evenodd" d="{OUTER_CW} {INNER_CW}"/><path d="M 35 35 L 55 35 L 55 55 L 35 55 Z"/>"#
        ))
        .expect("island element");
        check_invariants(&s);
        assert_eq!(layout(&s), vec![1, 0]);
    }

    #[test]
    fn every_painted_element_is_read_and_unpainted_ones_skipped() {
        let body = r#"<path id="a" d="M 0 0 L 10 0 L 10 10 L 0 10 Z"/>
            <g transform="translate(50 0)"><rect id="b" width="10" height="10"/></g>
            <circle id="c" cx="150" cy="50" r="10" fill="none" stroke="black"/>
            <path id="d" d="M 100 100 L 110 100 L 110 110 Z" style="display:none"/>
            <path id="e" d="M 100 150 L 110 150 L 110 160 Z" fill="none"/>"#;
        let s = shape(body).expect("three parts");
        check_invariants(&s);
        // The stroked circle is a ring: an outer ring and a hole.
        assert_eq!(layout(&s), vec![0, 0, 1]);
        // Document order; y flipped.
        assert_eq!(s.parts[0].outer.points[0], DVec2::new(0.0, 0.0));
        assert!(
            s.parts[1]
                .outer
                .points
                .iter()
                .all(|p| p.x >= 50.0 && p.y <= 0.0)
        );
        // The ring of the stroke: radii 10.5 and 9.5 (stroke width 1).
        let ring = &s.parts[2];
        let area = polygon_area(&ring.outer.points) + polygon_area(&ring.holes[0].points);
        let exact = std::f64::consts::PI * (10.5f64.powi(2) - 9.5f64.powi(2));
        assert!((area - exact).abs() < 1e-3 * exact, "{area} {exact}");
        // Unpainted or hidden only: nothing.
        let e = shape(r#"<path d="M 0 0 L 9 0 L 9 9 Z" fill="none"/><path d="M 0 0 L 9 0 L 9 9 Z" visibility="hidden"/>"#)
            .expect_err("nothing");
        assert_eq!(
            e.to_string(),
            "nothing is painted: of 2 elements, 1 hidden (visibility), 1 without fill or stroke"
        );
        let text = svg(body);
        assert_eq!(
            read_shape(&text, Some("e"), 30.0),
            Err(SvgError::NotPainted {
                path: "'e'".into(),
                why: "without fill or stroke".into()
            })
        );
        // An element drawn twice exactly counts once.
        let twice = format!(r#"<path d="{OUTER_CW}"/><path d="{OUTER_CW}"/>"#);
        assert_eq!(layout(&shape(&twice).expect("twice")), vec![0]);
    }

    #[test]
    fn what_is_not_painted_is_not_read() {
        let icon = r#"<path id="icon" d="M 20 20 L 80 20 L 50 80 Z"/>"#;
        let alone = shape(icon).expect("icon");
        let hidden = [
            r#"<rect width="200" height="200" fill="transparent"/>"#,
            r#"<rect width="200" height="200" opacity="0"/>"#,
            r#"<rect width="200" height="200" fill-opacity="0"/>"#,
            r#"<rect width="200" height="200" fill="none" stroke="red" stroke-opacity="0"/>"#,
            r#"<rect width="200" height="200" fill="none" stroke="red" stroke-width="0"/>"#,
            r#"<rect width="200" height="200" display="none"/>"#,
            r#"<rect width="200" height="200" visibility="hidden"/>"#,
            r#"<g opacity="0"><rect width="200" height="200"/></g>"#,
            r#"<defs><rect id="unused" width="200" height="200"/></defs>"#,
            r#"<clipPath id="k"><rect width="200" height="200"/></clipPath>"#,
            r#"<mask id="m"><rect width="200" height="200" fill="white"/></mask>"#,
            r#"<path d="M 0 0 L 200 0"/>"#,
            r#"<path d="M 0 0 L 200 0 L 100 0 Z"/>"#,
        ];
        for h in hidden {
            for body in [format!("{h}{icon}"), format!("{icon}{h}")] {
                let s = shape(&body).unwrap_or_else(|e| panic!("{h}: {e}"));
                assert_eq!(s, alone, "{h}");
            }
            assert!(
                matches!(shape(h), Err(SvgError::NothingPainted { .. })),
                "{h}: {:?}",
                shape(h)
            );
        }
    }

    #[test]
    fn path_id_reads_one_element_with_all_its_subpaths() {
        let body = format!(
            r#"<path id="sq" d="M 200 0 L 210 0 L 210 10 Z"/><path id="ring" fill-rule="evenodd" d="{OUTER_CW} {INNER_CW} M 100 0 L 120 0 L 120 20 Z"/>"#
        );
        let s = read_shape(&svg(&body), Some("ring"), 30.0).expect("ring");
        check_invariants(&s);
        assert_eq!(layout(&s), vec![1, 0]);
        assert_eq!(layout(&shape(&body).expect("all")), vec![0, 1, 0]);
    }

    #[test]
    fn crossing_and_touching_elements_are_united() {
        // Two overlapping squares: one outline of 8 points, 6 corners of the squares and the
        // 2 crossing points, all nodes and all corners; area 36 + 36 − 9.
        let s = shape(r#"<path id="a" d="M 0 0 L 6 0 L 6 6 L 0 6 Z"/><rect x="3" y="3" width="6" height="6"/>"#)
            .expect("overlap");
        check_invariants(&s);
        assert_eq!(layout(&s), vec![0]);
        let c = &s.parts[0].outer;
        // The crossing points are new, found on the boolean grid (within 10⁻⁷ here).
        assert!((polygon_area(&c.points) - 63.0).abs() < 1e-6);
        assert_eq!(c.points.len(), 8);
        assert_eq!(c.nodes, (0..8).collect::<Vec<_>>());
        assert_eq!(c.corners, (0..8).collect::<Vec<_>>());
        // It starts at the first element's first point.
        assert_eq!(c.points[0], DVec2::new(0.0, 0.0));
        for p in [(3.0, -6.0), (6.0, -3.0)] {
            let near = |q: &DVec2| (*q - DVec2::new(p.0, p.1)).length() < 1e-6;
            assert!(c.points.iter().any(near), "{p:?} {:?}", c.points);
        }
        // A triangle whose tip touches a square's edge from outside: the point it touches on
        // the straight edge is kept, so both rings are moved off it and do not touch.
        let s = shape(r#"<rect width="10" height="10"/><path d="M 5 10 L 8 15 L 2 15 Z"/>"#)
            .expect("tip on an edge");
        check_invariants(&s);
        let area: f64 = s.parts.iter().map(|p| polygon_area(&p.outer.points)).sum();
        assert!((area - 115.0).abs() < 1e-4, "{area}");
        // Side by side along an edge: one rectangle.
        let s = shape(r#"<rect width="5" height="5"/><rect x="5" width="5" height="5"/>"#)
            .expect("side by side");
        check_invariants(&s);
        assert_eq!(layout(&s), vec![0]);
        assert!((polygon_area(&s.parts[0].outer.points) - 50.0).abs() < 1e-6);
        // A figure eight (nonzero) fills both of its loops: area 2 × 25, less the slivers at
        // the point where they touch, which each loop is moved off by 10⁻⁷ of the diagonal.
        let s = shape(r#"<path id="e" d="M 0 0 L 10 10 L 10 0 L 0 10 Z"/>"#).expect("bow tie");
        let area: f64 = s.parts.iter().map(|p| polygon_area(&p.outer.points)).sum();
        assert!((area - 50.0).abs() < 1e-4, "{area}");
        assert_eq!(s.parts.len(), 2);
        check_invariants(&s);
    }

    #[test]
    fn zero_width_spikes_are_dropped() {
        // L 14 8 then straight back: a browser fills nothing there.
        let s = shape(r#"<path d="M 0 0 L 10 0 L 10 5 L 14 8 L 10 5 L 10 10 L 0 10 Z"/>"#)
            .expect("spike dropped");
        check_invariants(&s);
        assert_eq!(s.parts[0].outer.points.len(), 5);
    }

    #[test]
    fn corners_are_the_sharp_nodes() {
        // A square: 4 corners at its 4 points; a circle: none; a rounded rectangle: none (its
        // straight sides meet its arcs tangentially); a drop: one.
        let sq = shape(r#"<rect x="10" y="10" width="50" height="50"/>"#).expect("square");
        let c = &sq.parts[0].outer;
        assert_eq!(c.points.len(), 4);
        assert_eq!(c.corners, vec![0, 1, 2, 3]);
        let circle = shape(r#"<circle cx="50" cy="50" r="40"/>"#).expect("circle");
        assert!(circle.parts[0].outer.corners.is_empty());
        assert!(circle.parts[0].outer.nodes.len() >= 4);
        let rounded = shape(r#"<rect x="10" y="10" width="80" height="50" rx="10"/>"#).expect("rr");
        assert!(rounded.parts[0].outer.corners.is_empty());
        let drop = shape(r#"<path d="M 50 10 L 80 60 A 30 30 0 1 1 20 60 Z"/>"#).expect("drop");
        // The apex turns by 118°, the line–arc joins by 31° (the lines are not tangent).
        let c = &drop.parts[0].outer;
        assert_eq!(c.corners.len(), 3, "{:?}", c.corners);
        let text = svg(r#"<path d="M 50 10 L 80 60 A 30 30 0 1 1 20 60 Z"/>"#);
        let c = read_shape(&text, None, 45.0).expect("drop").parts[0]
            .outer
            .clone();
        assert_eq!(c.corners, vec![0]);
        assert_eq!(c.points[0], DVec2::new(50.0, -10.0));
        // The angle decides: at 100° the square's 90° turns are not corners.
        let s = read_shape(&svg(r#"<rect width="5" height="5"/>"#), None, 100.0).expect("sq");
        assert!(s.parts[0].outer.corners.is_empty());
    }

    #[test]
    fn errors() {
        assert!(matches!(
            read_shape("<svg", None, 30.0),
            Err(SvgError::Malformed(_))
        ));
        assert!(matches!(
            read_shape("not svg at all", None, 30.0),
            Err(SvgError::Malformed(_))
        ));
        assert!(matches!(shape(""), Err(SvgError::NothingPainted { .. })));
        let two =
            svg(r#"<path id="a" d="M 0 0 L 1 0 L 1 1 Z"/><path id="b" d="M 5 0 L 9 0 L 9 9 Z"/>"#);
        let e = read_shape(&two, Some("zzz"), 30.0).expect_err("unknown id");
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
        let flat = svg(r#"<path id="f" d="M 0 0 L 10 0 Z"/>"#);
        assert_eq!(
            read_shape(&flat, Some("f"), 30.0),
            Err(SvgError::Degenerate { path: "'f'".into() })
        );
        assert_eq!(
            read_shape(&flat, None, 30.0).map_err(|e| e.to_string()),
            Err("nothing is painted: of 1 element, 1 without area".to_string())
        );
    }

    #[test]
    fn strokes_and_unions_keep_the_limits() {
        // Half a million dashes are refused before dashing.
        let e = shape(r#"<path d="M 0 0 H 100000" stroke="black" stroke-dasharray="0.1"/>"#)
            .expect_err("dashes");
        assert!(
            matches!(&e, SvgError::TooComplex { limit, .. } if *limit == MAX_RINGS),
            "{e}"
        );
        // 600 stroked circles give 1,200 rings (outer and inner outline each).
        let circles: String = (0..600)
            .map(|k| format!(r#"<circle cx="{}" cy="{}" r="0.3" fill="none" stroke="black" stroke-width="0.1"/>"#, k % 30, k / 30))
            .collect();
        let e = shape(&circles).expect_err("rings");
        assert!(
            matches!(&e, SvgError::TooComplex { limit, .. } if *limit == MAX_RINGS),
            "{e}"
        );
    }

    /// A valid SVG with curves, an arc, a hole, two elements and transforms, for fuzzing.
    const SEED: &str = r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 100 100"><g transform="rotate(10 50 50)"><path id="s" fill-rule="evenodd" transform="scale(0.9)" d="M 10 50 C 10 10 90 10 90 50 Q 90 90 50 90 A 40 40 0 0 1 10 50 Z M 40 40 L 60 40 L 50 60 Z"/></g><rect x="80" y="80" width="15" height="10" rx="3"/></svg>"#;

    #[test]
    fn seed_parses() {
        let s = read_shape(SEED, None, 30.0).expect("seed");
        check_invariants(&s);
        assert_eq!(layout(&s), vec![1, 0]);
        assert_eq!(
            layout(&read_shape(SEED, Some("s"), 30.0).expect("s")),
            vec![1]
        );
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(400))]

        #[test]
        fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
            let text = String::from_utf8_lossy(&bytes);
            let _ = read_shape(&text, None, 30.0);
            let _ = read_shape(&text, Some("s"), 30.0);
        }

        #[test]
        fn mutated_svg_never_panics(
            edits in proptest::collection::vec((any::<u16>(), 0u8..3, any::<u8>()), 1..8)
        ) {
            // Printable-ish replacement bytes hit the path grammar more often.
            let bytes = crate::mesh::pair::testing::mutate_bytes(
                SEED.as_bytes(),
                &edits,
                b" -.0123456789eEMmLlCcQqAaZz<>/\"=gp",
            );
            let text = String::from_utf8_lossy(&bytes);
            for id in [None, Some("s")] {
                if let Ok(s) = read_shape(&text, id, 30.0) {
                    check_invariants(&s);
                }
            }
        }
    }
}
