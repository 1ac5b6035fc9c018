//! The painted region of layers that cross or touch, by polygon boolean operations (the
//! `i_overlay` crate: exact integer arithmetic on a fine grid, robust on touching and
//! collinear edges).
//!
//! Every layer is first resolved by its own fill rule and cut to its clip regions; then, in
//! painter's order, what is visible of a layer is the layer minus everything painted after it;
//! the visible pieces of one colour are united into that colour's parts.
//!
//! Points are put on an integer grid of 2²⁹ steps across the half-width of the drawing (a step
//! is about 2·10⁻⁹ of its size); a vertex of a result that is a point of the input gets that
//! point's exact coordinates back, a new vertex (where two outlines cross) is taken off the
//! grid. A result vertex is a *node* when it is a node of its input path or a new crossing
//! point, and each ring starts at its node that comes first in the document.

use std::collections::{HashMap, HashSet};

use glam::DVec2;
use i_overlay::core::fill_rule::FillRule;
use i_overlay::core::overlay::{IntOverlayOptions, Overlay};
use i_overlay::core::overlay_rule::OverlayRule;
use i_overlay::core::solver::Solver;
use i_overlay::i_float::int::point::IntPoint;

use super::paint::{ClipRegion, Layer, Subpaths};
use super::{CORNER_SCALE, Contour, DENSE_TOLERANCE, Part, contour, remove_spikes};
use crate::math::geometry::{Bounds, polygon_area};
use crate::mesh::colour::Colour;

/// A painted region on the grid: shapes of an outer contour and its holes.
type Region = Vec<Vec<Vec<IntPoint<i32>>>>;

/// How far a point where two outlines of one colour touch is moved off it, as a fraction of
/// the drawing's diagonal: a thousandth of the flattening tolerance, far below what can be
/// seen, and enough for the outlines not to touch.
const PINCH_NUDGE: f64 = 1e-7;

/// Half the grid's span in steps.
const GRID_HALF: f64 = (1u32 << 24) as f64;

/// The map between the plane and the integer grid.
struct Grid {
    /// The centre of the drawing.
    centre: DVec2,
    /// Grid steps per unit.
    scale: f64,
}

impl Grid {
    /// The grid over `bounds`.
    fn over(bounds: Bounds) -> Grid {
        let centre = (bounds.min + bounds.max) * 0.5;
        let half = (bounds.max - bounds.min).max_element() * 0.5;
        let scale = if half > 0.0 && half.is_finite() {
            GRID_HALF / half
        } else {
            1.0
        };
        Grid { centre, scale }
    }

    /// The grid point nearest `p`.
    fn to_int(&self, p: DVec2) -> IntPoint<i32> {
        let q = ((p - self.centre) * self.scale).round();
        IntPoint::new(q.x as i32, q.y as i32)
    }

    /// The plane point of grid point `q`.
    fn to_float(&self, q: IntPoint<i32>) -> DVec2 {
        DVec2::new(f64::from(q.x), f64::from(q.y)) / self.scale + self.centre
    }
}

/// What a grid point was in the input.
#[derive(Clone, Copy)]
struct Origin {
    /// The input point's exact coordinates.
    point: DVec2,
    /// Whether it is a path node.
    node: bool,
    /// Its place in the document (layer, subpath and point order).
    rank: usize,
}

/// The input points by grid point (the first input point wins a grid point).
struct Origins {
    grid: Grid,
    by_point: HashMap<IntPoint<i32>, Origin>,
    next: usize,
}

impl Origins {
    /// Puts `subpaths` on the grid, recording their points; consecutive repeats are dropped.
    fn contours(&mut self, subpaths: &Subpaths) -> Vec<Vec<IntPoint<i32>>> {
        let mut out = Vec::with_capacity(subpaths.len());
        for (points, nodes) in subpaths {
            let mut c: Vec<IntPoint<i32>> = Vec::with_capacity(points.len());
            let mut is_node = vec![false; points.len()];
            for &k in nodes {
                if let Some(n) = is_node.get_mut(k) {
                    *n = true;
                }
            }
            for (k, &p) in points.iter().enumerate() {
                let q = self.grid.to_int(p);
                let rank = self.next;
                self.next += 1;
                self.by_point.entry(q).or_insert(Origin {
                    point: p,
                    node: is_node[k],
                    rank,
                });
                if c.last() != Some(&q) {
                    c.push(q);
                }
            }
            while c.len() > 1 && c.first() == c.last() {
                c.pop();
            }
            if c.len() >= 3 {
                out.push(c);
            }
        }
        out
    }
}

/// The overlay's options: output points on a straight run are kept, since a point where an
/// outline touches another one's edge (or its own) is one of them; dropped, the touch would
/// not be seen as a pinch ([`parts`]) and the rings would touch.
fn options() -> IntOverlayOptions<u64> {
    IntOverlayOptions::keep_output_points()
}

/// `subject` resolved by its fill rule.
fn resolve(subject: &[Vec<IntPoint<i32>>], evenodd: bool) -> Region {
    let rule = if evenodd {
        FillRule::EvenOdd
    } else {
        FillRule::NonZero
    };
    Overlay::from_subj_custom(subject, options(), Solver::default())
        .overlay(OverlayRule::Subject, rule)
}

/// `rule` applied to two resolved regions.
fn combine(a: &Region, b: &Region, rule: OverlayRule) -> Region {
    Overlay::from_subj_and_clip_custom(a, b, options(), Solver::default())
        .overlay(rule, FillRule::NonZero)
}

/// The union of resolved regions.
fn union(regions: Vec<Region>) -> Region {
    let mut regions = regions;
    if regions.len() == 1 {
        return regions.pop().unwrap_or_default();
    }
    let all: Region = regions.into_iter().flatten().collect();
    Overlay::from_subj_custom(&all, options(), Solver::default())
        .overlay(OverlayRule::Subject, FillRule::NonZero)
}

/// The visible parts of `layers` (each with its rings in `subpaths`), one colour each, in
/// the order of the document point each starts at; `clips` are the scene's clip regions.
/// `corner_angle` is in degrees.
pub(super) fn paint(layers: &[Layer], clips: &[ClipRegion], corner_angle: f64) -> Vec<Part> {
    let bounds = layers
        .iter()
        .flat_map(|l| &l.subpaths)
        .chain(clips.iter().flat_map(|c| c.paths.iter().flat_map(|p| &p.0)))
        .flat_map(|s| &s.0)
        .fold(Bounds::EMPTY, |b, p| b.with(*p));
    let mut origins = Origins {
        grid: Grid::over(bounds),
        by_point: HashMap::new(),
        next: 0,
    };
    let regions: Vec<Region> = layers
        .iter()
        .map(|l| resolve(&origins.contours(&l.subpaths), l.evenodd))
        .collect();
    let mut clip_regions: Vec<Option<Region>> = (0..clips.len()).map(|_| None).collect();
    // Runs of consecutive layers of one colour, each cut to its clips.
    let mut runs: Vec<(Option<Colour>, Vec<Region>)> = Vec::new();
    for (l, region) in layers.iter().zip(regions) {
        let mut region = region;
        for &c in &l.clips {
            let Some(slot) = clip_regions.get_mut(c) else {
                continue;
            };
            let clip = slot.get_or_insert_with(|| {
                union(
                    clips[c]
                        .paths
                        .iter()
                        .map(|(s, evenodd)| resolve(&origins.contours(s), *evenodd))
                        .collect(),
                )
            });
            region = combine(&region, clip, OverlayRule::Intersect);
        }
        match runs.last_mut() {
            Some((colour, run)) if *colour == l.colour => run.push(region),
            _ => runs.push((l.colour, vec![region])),
        }
    }
    // Painter's order: each run minus what is painted after it.
    let mut visible: Vec<(Option<Colour>, Region)> = Vec::new();
    let mut covered: Region = Vec::new();
    for (k, (colour, run)) in runs.into_iter().enumerate().rev() {
        let region = union(run);
        let seen = if covered.is_empty() {
            region.clone()
        } else {
            combine(&region, &covered, OverlayRule::Difference)
        };
        if k > 0 {
            covered = if covered.is_empty() {
                region
            } else {
                combine(&covered, &region, OverlayRule::Union)
            };
        }
        visible.push((colour, seen));
    }
    visible.reverse();
    // The visible pieces of each colour united.
    let mut colours: Vec<Option<Colour>> = Vec::new();
    for (c, _) in &visible {
        if !colours.contains(c) {
            colours.push(*c);
        }
    }
    let mut shapes: Vec<(Option<Colour>, Region)> = Vec::new();
    for c in colours {
        let pieces: Vec<Region> = visible
            .iter()
            .filter(|(v, _)| *v == c)
            .map(|(_, r)| r.clone())
            .collect();
        shapes.push((c, union(pieces)));
    }
    parts(&shapes, &origins, bounds, corner_angle)
}

/// One result ring off the grid: points, nodes, and the rank of its earliest point.
struct Ring {
    points: Vec<DVec2>,
    nodes: Vec<usize>,
    rank: usize,
}

/// A ring of a result off the grid, started at its first node in document order; `None` for
/// a sliver narrower than `min_width` (twice its area over its perimeter) or with fewer than
/// three points.
fn ring(
    c: &[IntPoint<i32>],
    origins: &Origins,
    min_width: f64,
    pinches: &HashSet<IntPoint<i32>>,
    nudge: f64,
) -> Option<Ring> {
    let found: Vec<Option<&Origin>> = c.iter().map(|q| origins.by_point.get(q)).collect();
    let n = c.len();
    if n < 3 {
        return None;
    }
    // The start: the original node earliest in the document; else the earliest point.
    let start = (0..n)
        .filter(|&i| found[i].is_some_and(|o| o.node))
        .min_by_key(|&i| found[i].map_or(usize::MAX, |o| o.rank))
        .or_else(|| (0..n).min_by_key(|&i| found[i].map_or(usize::MAX, |o| o.rank)))
        .unwrap_or(0);
    let mut points = Vec::with_capacity(n);
    let mut nodes = Vec::new();
    let mut rank = usize::MAX;
    for j in 0..n {
        let i = (start + j) % n;
        match found[i] {
            Some(o) => {
                points.push(o.point);
                rank = rank.min(o.rank);
                if o.node || j == 0 {
                    nodes.push(j);
                }
            }
            None => {
                points.push(origins.grid.to_float(c[i]));
                nodes.push(j);
            }
        }
    }
    // Where outlines of one colour touch at a point, each is moved off it by `nudge` into
    // its own filled side (to the left of a result ring: outer rings run counter-clockwise,
    // holes clockwise), so that no two rings of a part or of one colour touch.
    let moved: Vec<DVec2> = (0..n)
        .map(|j| {
            let i = (start + j) % n;
            if !pinches.contains(&c[i]) {
                return points[j];
            }
            let (a, p, b) = (points[(j + n - 1) % n], points[j], points[(j + 1) % n]);
            let left = |d: DVec2| d.perp().normalize_or_zero();
            let d = (left(p - a) + left(b - p)).normalize_or(left(p - a));
            p + d * nudge
        })
        .collect();
    // Rounding onto the grid and back can fold an outline back on itself over a hair's width
    // (an edge retraced 1e-4 of its length off itself); such a fold fills nothing visible.
    let (points, nodes) = remove_spikes(moved, nodes, 0.0, min_width);
    let n = points.len();
    if n < 3 {
        return None;
    }
    let area = polygon_area(&points).abs();
    let perimeter: f64 = (0..n)
        .map(|i| (points[(i + 1) % n] - points[i]).length())
        .sum();
    // NaN (a ring of non-finite points) is a sliver too.
    if (2.0 * area).partial_cmp(&(min_width * perimeter)) != Some(std::cmp::Ordering::Greater) {
        return None;
    }
    Some(Ring {
        points,
        nodes,
        rank,
    })
}

/// The parts of the coloured results, earliest in the document first.
fn parts(
    shapes: &[(Option<Colour>, Region)],
    origins: &Origins,
    bounds: Bounds,
    corner_angle: f64,
) -> Vec<Part> {
    let diagonal = if bounds.is_empty() {
        0.0
    } else {
        bounds.size().length()
    };
    let min_width = DENSE_TOLERANCE * diagonal;
    let nudge = PINCH_NUDGE * diagonal;
    let mut found: Vec<(usize, Option<Colour>, Ring, Vec<Ring>)> = Vec::new();
    for (colour, region) in shapes {
        // Grid points where rings of this colour touch (met more than once).
        let mut seen: HashMap<IntPoint<i32>, usize> = HashMap::new();
        for c in region.iter().flatten() {
            for q in c {
                *seen.entry(*q).or_default() += 1;
            }
        }
        let pinches: HashSet<IntPoint<i32>> = seen
            .into_iter()
            .filter(|&(_, k)| k > 1)
            .map(|(q, _)| q)
            .collect();
        for shape in region {
            let Some((outer, holes)) = shape.split_first() else {
                continue;
            };
            let Some(outer) = ring(outer, origins, min_width, &pinches, nudge) else {
                continue;
            };
            let mut holes: Vec<Ring> = holes
                .iter()
                .filter_map(|h| ring(h, origins, min_width, &pinches, nudge))
                .collect();
            holes.sort_by_key(|h| h.rank);
            found.push((outer.rank, *colour, outer, holes));
        }
    }
    found.sort_by_key(|f| f.0);
    let result = found
        .iter()
        .flat_map(|f| std::iter::once(&f.2).chain(&f.3))
        .flat_map(|r| &r.points)
        .fold(Bounds::EMPTY, |b, p| b.with(*p));
    let scale = CORNER_SCALE
        * if result.is_empty() {
            0.0
        } else {
            result.size().length()
        };
    let take =
        |r: Ring, ccw: bool| -> Contour { contour(r.points, r.nodes, ccw, corner_angle, scale) };
    found
        .into_iter()
        .map(|(_, colour, outer, holes)| Part {
            outer: take(outer, true),
            holes: holes.into_iter().map(|h| take(h, false)).collect(),
            colour,
        })
        .collect()
}
