//! Two SVG shapes sampled jointly into matched regions whose end frames are the input shapes.
//!
//! [`region_pairs`] reads both files whole ([`crate::input::svg::read_shape`]), matches the source's
//! parts to the target's and the holes of matched parts ([`crate::input::correspond::assign`], by
//! position and size after normalising each whole shape by its boundary centroid and RMS
//! radius), chooses each matched ring pair's cyclic correspondence, then samples each pair of
//! rings *jointly*:
//!
//! * **Correspondence.** Both rings are given a provisional uniform arc-length parametrisation
//!   ([`PROVISIONAL_SAMPLES`] points from their starting points). By default
//!   ([`MatchMode::Placed`]) the start offset is the one that best matches the shapes as placed
//!   ([`crate::input::correspond::placed_shift`]: no rotation, so upright shapes stay upright);
//!   [`MatchMode::Rotation`] keeps the rotation-invariant Procrustes match. `start = (I, J)` fixes
//!   it instead for the first ring pair: path node I of the source's first part's outer ring
//!   corresponds to path node J of the outer ring of the target part matched to it (0-based, in
//!   drawing order from the subpath's start). The correspondence is then a monotone
//!   piecewise-linear map between arc-length fractions; a corner of one ring within
//!   [`CORNER_SNAP`] of the perimeter of a corner of the other is pinned onto it.
//! * **Samples.** Every corner of either ring is a sample (in its own ring, and its image in the
//!   other), so both end frames keep their corners. The rest is added by splitting, at the middle
//!   of its parameter range, the interval whose chord strays furthest from the dense curve in
//!   either ring (relative to that ring's tolerance), until every chord is within tolerance:
//!   `tolerance` × the bounding-box diagonal of the whole shape (default [`DEFAULT_TOLERANCE`],
//!   i.e. 0.1 %), measured against the dense flattening, which is ten times finer. With
//!   `points = Some(N)` splitting stops at exactly N samples on *every* ring (outer rings and
//!   holes alike), worst interval first.
//! * **Validity.** A sampled ring must be simple and must not touch the other rings of its shape:
//!   intervals whose chords touch are split until none do (the samples converge to the dense
//!   rings, which do not touch). With a fixed N this cannot add points, so it is an error.
//!
//! Work is bounded: at most [`MAX_POINTS`] samples per shape, checked before sampling when N is
//! given and during refinement otherwise.

use std::collections::BinaryHeap;

use glam::DVec2;

use crate::input::correspond::{
    MatchMode, Placement, assign_partial, best_correspondence, placed_shift,
};
use crate::input::cut::{Want, cut};
use crate::input::fit::{Fit, Similarity};
use crate::input::meshing::Region;
use crate::input::partner::{PartCosts, Unit, match_parts};
use crate::input::svg::{Contour, Part, Shape, SvgError, read_shape, touching_segments};
use crate::math::geometry::{Bounds, point_in_polygon, polygon_area, polygon_centroid};
use crate::mesh::pair::Side;

/// Default sampling tolerance, as a fraction of the bounding-box diagonal of the whole shape.
pub const DEFAULT_TOLERANCE: f64 = 1e-3;
/// The smallest tolerance accepted.
pub const MIN_TOLERANCE: f64 = 1e-5;
/// Default corner angle in degrees ([`crate::input::svg::DEFAULT_CORNER_ANGLE`]).
pub const DEFAULT_CORNER_ANGLE: f64 = crate::input::svg::DEFAULT_CORNER_ANGLE;
/// Default correspondence: as placed.
pub const DEFAULT_MATCH: MatchMode = MatchMode::Placed;
/// Default start: chosen by the match.
pub const DEFAULT_START: Option<(usize, usize)> = None;
/// Default point count: from the tolerance.
pub const DEFAULT_POINTS: Option<usize> = None;
/// Most samples per shape (all rings together).
pub const MAX_POINTS: usize = 5000;
/// Points of the provisional uniform parametrisation used to choose the correspondence.
pub const PROVISIONAL_SAMPLES: usize = 256;
/// Corners of the two rings this close (fraction of the perimeter) are made to correspond.
pub const CORNER_SNAP: f64 = 0.02;
/// Compulsory samples (corners, start) closer than this (fraction of the perimeter) are one.
const COMPULSORY_GAP: f64 = 1e-6;
/// Rounds of splitting to remove touching chords before giving up.
const REPAIR_ROUNDS: usize = 40;
/// Fewest samples of a ring sampled by the tolerance: a part within the tolerance of a
/// segment (a dot or hairline beside a large part) is still a triangle, not two points.
const MIN_RING_SAMPLES: usize = 3;
/// Least share of its ring's area a sampled ring must enclose (a triangle inscribed in a
/// circle has 0.41 of it).
const MIN_AREA_KEPT: f64 = 0.125;

/// How two SVG shapes are read, matched and sampled.
#[derive(Clone, Debug, PartialEq)]
pub struct SampleOptions {
    /// Largest distance of a sampled chord from the curve, as a fraction of the shape's
    /// bounding-box diagonal.
    pub tolerance: f64,
    /// A path node where the tangent turns by more than this (degrees) is a corner.
    pub corner_angle: f64,
    /// How each ring pair's cyclic correspondence is chosen.
    pub match_mode: MatchMode,
    /// Source path node I ↔ target path node J on the first ring pair (see the module docs).
    pub start: Option<(usize, usize)>,
    /// Exactly this many samples on every ring, instead of the tolerance's count.
    pub points: Option<usize>,
    /// Read only the element with this id, in both files.
    pub path_id: Option<String>,
    /// How the target is brought to the source's size ([`Fit`]).
    pub fit: Fit,
}

impl Default for SampleOptions {
    fn default() -> Self {
        SampleOptions {
            tolerance: DEFAULT_TOLERANCE,
            corner_angle: DEFAULT_CORNER_ANGLE,
            match_mode: DEFAULT_MATCH,
            start: DEFAULT_START,
            points: DEFAULT_POINTS,
            path_id: None,
            fit: Fit::ViewBox,
        }
    }
}

/// Why two SVG shapes could not be made into matched regions.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ShapeError {
    /// One file could not be read.
    #[error("{error}")]
    Read {
        /// The file at fault.
        side: Side,
        /// What is wrong with it.
        error: SvgError,
    },
    /// `start` names a path node that does not exist.
    #[error("`start`: the {side}'s first outline has {count} path nodes (0..{count}), not {index}")]
    StartOutOfRange {
        /// The file.
        side: Side,
        /// The node asked for.
        index: usize,
        /// How many nodes there are.
        count: usize,
    },
    /// `points` is too small for the corners of a ring pair.
    #[error(
        "`points` {points} is too few: ring pair {ring} has {needed} corners and start points that must be samples"
    )]
    TooFewPoints {
        /// The point count asked for.
        points: usize,
        /// The ring pair (numbered over all parts: outer ring, then holes).
        ring: usize,
        /// The samples needed at least.
        needed: usize,
    },
    /// More samples than [`MAX_POINTS`] would be needed.
    #[error(
        "the shapes need more than {limit} points in all ({what}); use a larger `tolerance` or a smaller `points`"
    )]
    TooManyPoints {
        /// What asked for them.
        what: String,
        /// The limit.
        limit: usize,
    },
    /// With a fixed count, a sampled ring crosses itself or another ring.
    #[error(
        "with `points` {points} the sampled {side} outline crosses itself or another outline; use more points or leave `points` out"
    )]
    NotSimple {
        /// The file.
        side: Side,
        /// The point count asked for.
        points: usize,
    },
    /// Refining the samples did not keep a sampled outline from crossing itself or another.
    #[error(
        "the sampled {side} outline still crosses itself or another outline after {rounds} rounds of refinement; a smaller `tolerance` may help"
    )]
    Tangled {
        /// The file.
        side: Side,
        /// The rounds tried.
        rounds: usize,
    },
    /// An option is out of range.
    #[error("`{flag}`: {message}")]
    Option {
        /// The option's field name in [`SampleOptions`], e.g. `points`.
        flag: &'static str,
        /// What is wrong.
        message: String,
    },
}

impl ShapeError {
    /// The file at fault, when it is one file's defect.
    pub fn side(&self) -> Option<Side> {
        match self {
            ShapeError::Read { side, .. }
            | ShapeError::StartOutOfRange { side, .. }
            | ShapeError::NotSimple { side, .. }
            | ShapeError::Tangled { side, .. } => Some(*side),
            _ => None,
        }
    }
}

impl SampleOptions {
    /// Checks the values; errors name the option's field (`tolerance`, `points`).
    pub fn validate(&self) -> Result<(), ShapeError> {
        if !(self.tolerance >= MIN_TOLERANCE && self.tolerance <= 0.1) {
            return Err(ShapeError::Option {
                flag: "tolerance",
                message: format!("{} is outside {MIN_TOLERANCE}..=0.1", self.tolerance),
            });
        }
        if !(self.corner_angle > 0.0 && self.corner_angle < 180.0) {
            return Err(ShapeError::Option {
                flag: "corner_angle",
                message: format!("{} is outside (0, 180) degrees", self.corner_angle),
            });
        }
        if let Some(n) = self.points
            && !(3..=MAX_POINTS).contains(&n)
        {
            return Err(ShapeError::Option {
                flag: "points",
                message: format!("{n} is outside 3..={MAX_POINTS}"),
            });
        }
        Ok(())
    }
}

/// Matched regions, each with the parts of the two files it comes from.
#[derive(Clone, Debug, PartialEq)]
pub struct Matched {
    /// The region pairs: ring r ↔ ring r (outer, then holes), point i ↔ point i, equal counts,
    /// outer rings counter-clockwise and holes clockwise in both.
    pub regions: Vec<(Region, Region)>,
    /// For each region pair, where it comes from.
    pub origins: Vec<Origin>,
    /// True when every part and every hole met exactly one partner (no cut, no point): the
    /// two files have one topology.
    pub one_to_one: bool,
    /// For each region pair, the fill colour of its part in the source and in the target
    /// (`None` for a point, which takes its part's colour, or where the file gives none).
    pub colours: Vec<[Option<crate::mesh::colour::Colour>; 2]>,
}

/// Where one matched region pair comes from: a part of each file, or a point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Origin {
    /// The source file's part (document order); `None` when the region grows out of a point
    /// in the source.
    pub source: Option<usize>,
    /// The target file's part; `None` when the region shrinks into a point in the target.
    pub target: Option<usize>,
    /// Whether the region is one of several pieces cut from one part.
    pub piece: bool,
}

/// Reads two SVG texts and returns their matched regions (see the module docs): every part
/// and hole of either file is in exactly one region pair, whole, as a piece of a cut part, or
/// as a point it grows out of.
pub fn region_pairs(
    source_svg: &str,
    target_svg: &str,
    options: &SampleOptions,
) -> Result<Matched, ShapeError> {
    options.validate()?;
    let read = |text: &str, side: Side| {
        read_shape(text, options.path_id.as_deref(), options.corner_angle)
            .map_err(|error| ShapeError::Read { side, error })
    };
    let a = read(source_svg, Side::Source)?;
    let mut b = read(target_svg, Side::Target)?;
    fit_onto(&mut b, &a, [source_svg, target_svg], options.fit)?;
    shape_pairs(&a, &b, options)
}

/// Brings `shape` (read from `texts[1]`) to the size of `onto` (read from `texts[0]`) as `fit`
/// asks ([`Fit`]); the files' canvases are read from their texts.
pub fn fit_onto(
    shape: &mut Shape,
    onto: &Shape,
    texts: [&str; 2],
    fit: Fit,
) -> Result<(), ShapeError> {
    let similarity = match fit {
        Fit::None => Similarity::IDENTITY,
        Fit::Bbox => Similarity::fitting(&bounds(shape), &bounds(onto)),
        Fit::ViewBox => {
            let canvas = |text: &str, side| {
                crate::input::svg::canvas(text)
                    .map(|[x, y, w, h]| Bounds {
                        min: DVec2::new(x, -(y + h)),
                        max: DVec2::new(x + w, -y),
                    })
                    .map_err(|error| ShapeError::Read { side, error })
            };
            Similarity::fitting(
                &canvas(texts[1], Side::Target)?,
                &canvas(texts[0], Side::Source)?,
            )
        }
    };
    if similarity != Similarity::IDENTITY {
        for part in shape.parts.iter_mut() {
            for ring in std::iter::once(&mut part.outer).chain(part.holes.iter_mut()) {
                for p in ring.points.iter_mut() {
                    *p = similarity.apply(*p);
                }
            }
        }
    }
    Ok(())
}

/// The bounding box of a whole shape.
fn bounds(shape: &Shape) -> Bounds {
    shape
        .contours()
        .fold(Bounds::EMPTY, |b, c| b.union(Bounds::of(&c.points)))
}

/// A scaled copy this small stands for a point: a part's copy is this fraction of the part's
/// size, or of the whole shape's diagonal for a part smaller than the shape
/// (`point_factor`), far below a pixel at common drawing sizes, yet its triangles far above
/// the pair's degenerate-triangle threshold (a copy a thousandth of a small dot would have
/// triangles below it); a closing hole's copy is this fraction of the hole's size.
pub const POINT_SCALE: f64 = 1e-3;

/// The factor that scales a ring of bounding-box diagonal `diagonal` to the point it stands
/// for in a shape of diagonal `size`: [`POINT_SCALE`] of the larger of the two, never more than
/// the ring itself.
pub(crate) fn point_factor(diagonal: f64, size: f64) -> f64 {
    if diagonal.is_nan() || diagonal <= 0.0 {
        return POINT_SCALE;
    }
    (POINT_SCALE * size.max(diagonal) / diagonal).min(1.0)
}

/// One region pair before sampling: the two parts, and whether their rings correspond
/// point for point as they are (a part and its scaled copy).
struct UnitParts {
    a: Part,
    b: Part,
    fixed: bool,
    origin: Origin,
    /// The touching-check cluster of each side (see [`repair`]).
    cluster: [usize; 2],
}

/// [`region_pairs`] on shapes already read (and already fitted).
pub fn shape_pairs(
    source: &Shape,
    target: &Shape,
    options: &SampleOptions,
) -> Result<Matched, ShapeError> {
    options.validate()?;
    let (pa, pb) = (placement(source), placement(target));
    let costs = part_costs(source, target, &pa, &pb);
    let mut units: Vec<UnitParts> = Vec::new();
    let mut clusters = Clusters::default();
    let mut points: Vec<(Side, usize)> = Vec::new();
    let mut one_to_one = true;
    for unit in match_parts(&costs) {
        one_to_one &= matches!(unit, Unit::Pair { .. });
        match unit {
            Unit::Pair {
                source: i,
                target: j,
            } => units.push(UnitParts {
                a: source.parts[i].clone(),
                b: target.parts[j].clone(),
                fixed: false,
                origin: Origin {
                    source: Some(i),
                    target: Some(j),
                    piece: false,
                },
                cluster: [
                    clusters.whole(&source.parts[i]),
                    clusters.whole(&target.parts[j]),
                ],
            }),
            Unit::Split {
                side,
                part,
                partners,
            } => {
                let (whole, others) = match side {
                    Side::Source => (&source.parts[part], target),
                    Side::Target => (&target.parts[part], source),
                };
                // The files are in one frame (`fit`), so a piece is wanted where its partner is.
                let wants: Vec<Want> = partners
                    .iter()
                    .map(|&k| {
                        let (centre, area) = part_feature(&others.parts[k]);
                        Want { centre, area }
                    })
                    .collect();
                let pieces = cut(whole, &wants);
                for (k, &other) in partners.iter().enumerate() {
                    let piece = match &pieces {
                        Some(pieces) => pieces[k].clone(),
                        None if k == 0 => whole.clone(),
                        None => {
                            points.push((other_side(side), other));
                            continue;
                        }
                    };
                    let cut_cluster = if pieces.is_some() {
                        clusters.own()
                    } else {
                        clusters.whole(whole)
                    };
                    let other_part = others.parts[other].clone();
                    let whole_other = clusters.whole(&other_part);
                    let (a, b, sa, sb, cl) = match side {
                        Side::Source => {
                            (piece, other_part, part, other, [cut_cluster, whole_other])
                        }
                        Side::Target => {
                            (other_part, piece, other, part, [whole_other, cut_cluster])
                        }
                    };
                    units.push(UnitParts {
                        a,
                        b,
                        fixed: false,
                        origin: Origin {
                            source: Some(sa),
                            target: Some(sb),
                            piece: pieces.is_some(),
                        },
                        cluster: cl,
                    });
                }
            }
            Unit::Point { side, part } => points.push((side, part)),
        }
    }
    for (side, part) in points {
        let p = match side {
            Side::Source => &source.parts[part],
            Side::Target => &target.parts[part],
        };
        let size = match side {
            Side::Source => target.diagonal(),
            Side::Target => source.diagonal(),
        };
        let tiny = point_copy(p, size);
        let own = clusters.own();
        let (a, b, origin, cl) = match side {
            Side::Source => (
                p.clone(),
                tiny,
                Origin {
                    source: Some(part),
                    target: None,
                    piece: false,
                },
                [clusters.whole(p), own],
            ),
            Side::Target => (
                tiny,
                p.clone(),
                Origin {
                    source: None,
                    target: Some(part),
                    piece: false,
                },
                [own, clusters.whole(p)],
            ),
        };
        units.push(UnitParts {
            a,
            b,
            fixed: true,
            origin,
            cluster: cl,
        });
    }
    let rings: Vec<UnitRings> = units
        .iter()
        .map(|unit| {
            if unit.fixed {
                return UnitRings::fixed(&unit.a, &unit.b, unit.cluster);
            }
            let hole_of = assign_partial(
                &cost_matrix(
                    &unit.a.holes.iter().collect::<Vec<_>>(),
                    &unit.b.holes.iter().collect::<Vec<_>>(),
                    &pa,
                    &pb,
                ),
                unit.b.holes.len(),
            );
            one_to_one &= unit.a.holes.len() == unit.b.holes.len();
            let mut holes: Vec<[HoleEnd; 2]> = Vec::new();
            let mut matched_b = vec![false; unit.b.holes.len()];
            for (h, hole) in unit.a.holes.iter().enumerate() {
                let other = match hole_of[h] {
                    Some(g) => {
                        matched_b[g] = true;
                        HoleEnd::ring(&unit.b.holes[g])
                    }
                    None => HoleEnd::Close,
                };
                holes.push([HoleEnd::ring(hole), other]);
            }
            for (g, hole) in unit.b.holes.iter().enumerate() {
                if !matched_b[g] {
                    holes.push([HoleEnd::Close, HoleEnd::ring(hole)]);
                }
            }
            UnitRings {
                outer: [unit.a.outer.clone(), unit.b.outer.clone()],
                fixed: false,
                holes,
                cluster: unit.cluster,
            }
        })
        .collect();
    let regions = sample_units(&rings, [source, target], [&pa, &pb], options)?.regions;
    let colours = units
        .iter()
        .map(|u| {
            let colour = |part: Option<usize>, shape: &Shape| {
                part.and_then(|k| shape.parts.get(k)).and_then(|p| p.colour)
            };
            [
                colour(u.origin.source, source),
                colour(u.origin.target, target),
            ]
        })
        .collect();
    Ok(Matched {
        regions,
        origins: units.iter().map(|u| u.origin).collect(),
        one_to_one,
        colours,
    })
}

/// The touching-check clusters of the region pairs' sides ([`repair`]): whole parts of one
/// colour are one cluster and must keep apart, while parts of different colours may abut (what
/// is visible of an element ends where a later one covers it); every piece of a cut part and
/// every point is a cluster of its own.
#[derive(Default)]
pub(crate) struct Clusters {
    colours: Vec<Option<crate::mesh::colour::Colour>>,
    next: usize,
}

impl Clusters {
    /// The cluster of a whole part: its colour's.
    pub(crate) fn whole(&mut self, part: &Part) -> usize {
        let k = self
            .colours
            .iter()
            .position(|c| *c == part.colour)
            .unwrap_or_else(|| {
                self.colours.push(part.colour);
                self.colours.len() - 1
            });
        usize::MAX - k
    }

    /// A cluster of its own (a piece or a point).
    pub(crate) fn own(&mut self) -> usize {
        self.next += 1;
        self.next
    }
}

/// One end of a hole ring pair: a ring of that side's part, or a hole that side does not have,
/// which closes into a point there ([`closing_hole`]).
#[derive(Clone, Debug)]
pub(crate) enum HoleEnd {
    /// A hole ring; `copy` when it is a scaled copy standing for a point (it corresponds to its
    /// partner point for point).
    Ring {
        /// The ring.
        contour: Contour,
        /// Whether it is a scaled copy.
        copy: bool,
    },
    /// No hole here: it is placed where the partner hole maps to.
    Close,
}

impl HoleEnd {
    /// A hole of the file as drawn.
    pub(crate) fn ring(contour: &Contour) -> HoleEnd {
        HoleEnd::Ring {
            contour: contour.clone(),
            copy: false,
        }
    }
}

/// One region pair ready for sampling: its outer rings, whether they correspond point for point
/// as they are (a part and its scaled copy), its hole ring pairs in order, and the
/// touching-check cluster of each side ([`repair`]).
#[derive(Clone, Debug)]
pub(crate) struct UnitRings {
    pub(crate) outer: [Contour; 2],
    pub(crate) fixed: bool,
    pub(crate) holes: Vec<[HoleEnd; 2]>,
    pub(crate) cluster: [usize; 2],
}

impl UnitRings {
    /// A part and its scaled copy (or two copies of one part): rings paired as they are.
    pub(crate) fn fixed(a: &Part, b: &Part, cluster: [usize; 2]) -> UnitRings {
        let copy = |c: &Contour| HoleEnd::Ring {
            contour: c.clone(),
            copy: true,
        };
        UnitRings {
            outer: [a.outer.clone(), b.outer.clone()],
            fixed: true,
            holes: a
                .holes
                .iter()
                .zip(&b.holes)
                .map(|(h, g)| [copy(h), copy(g)])
                .collect(),
            cluster,
        }
    }
}

/// Samples region pairs jointly (see the module docs): per unit its outer ring pair, then its
/// hole pairs, a missing hole placed as it comes; then refinement to tolerance (or `points`) and
/// the touching repair. `shapes` and `placements` are the two whole shapes (for tolerances and
/// correspondences).
pub(crate) fn sample_units(
    units: &[UnitRings],
    shapes: [&Shape; 2],
    placements: [&Placement; 2],
    options: &SampleOptions,
) -> Result<Sampled, ShapeError> {
    let (tol_a, tol_b) = (
        options.tolerance * shapes[0].diagonal(),
        options.tolerance * shapes[1].diagonal(),
    );
    let (pa, pb) = (placements[0], placements[1]);
    let floor = (crate::input::svg::DENSE_TOLERANCE / options.tolerance).min(1.0);
    // Ring pairs, unit by unit: outer ring then holes.
    let mut rings: Vec<RingPair> = Vec::new();
    let mut clusters: Vec<[usize; 2]> = Vec::new();
    let mut groups: Vec<usize> = Vec::new(); // rings per unit
    for unit in units {
        let start = if rings.is_empty() && !unit.fixed {
            options.start
        } else {
            None
        };
        let ring_pair = |ca: &Contour, cb: &Contour, fixed: bool, start| {
            let mut rp = if fixed {
                RingPair::fixed(ca, cb, tol_a, tol_b)
            } else {
                RingPair::new(ca, cb, pa, pb, options.match_mode, start, tol_a, tol_b)?
            };
            rp.floor = floor;
            Ok::<RingPair, ShapeError>(rp)
        };
        let outer = ring_pair(&unit.outer[0], &unit.outer[1], unit.fixed, start)?;
        // Each side's part as obstacles for the holes closing into it: its outer ring and every
        // hole ring it has.
        let side_part = |s: usize| Part {
            outer: unit.outer[s].clone(),
            holes: unit
                .holes
                .iter()
                .filter_map(|h| match &h[s] {
                    HoleEnd::Ring { contour, .. } => Some(contour.clone()),
                    HoleEnd::Close => None,
                })
                .collect(),
            colour: None,
        };
        let sides = [side_part(0), side_part(1)];
        let mut placed: [Vec<Vec<DVec2>>; 2] = [Vec::new(), Vec::new()];
        let mut pairs = Vec::new();
        for hole in &unit.holes {
            let rp = match hole {
                [
                    HoleEnd::Ring {
                        contour: h,
                        copy: ch,
                    },
                    HoleEnd::Ring {
                        contour: g,
                        copy: cg,
                    },
                ] => ring_pair(h, g, unit.fixed || *ch || *cg, None)?,
                [HoleEnd::Ring { contour: h, copy }, HoleEnd::Close] => {
                    let tiny = closing_hole(h, *copy, &outer, Side::Source, &sides[1], &placed[1]);
                    placed[1].push(tiny.points.clone());
                    ring_pair(h, &tiny, true, None)?
                }
                [HoleEnd::Close, HoleEnd::Ring { contour: g, copy }] => {
                    let tiny = closing_hole(g, *copy, &outer, Side::Target, &sides[0], &placed[0]);
                    placed[0].push(tiny.points.clone());
                    ring_pair(&tiny, g, true, None)?
                }
                [HoleEnd::Close, HoleEnd::Close] => continue,
            };
            pairs.push(rp);
        }
        groups.push(1 + pairs.len());
        rings.push(outer);
        rings.extend(pairs);
        clusters.extend(std::iter::repeat_n(
            unit.cluster,
            *groups.last().unwrap_or(&0),
        ));
    }
    if let Some(n) = options.points
        && n.saturating_mul(rings.len()) > MAX_POINTS
    {
        return Err(ShapeError::TooManyPoints {
            what: format!("`points` {n} on each of {} rings", rings.len()),
            limit: MAX_POINTS,
        });
    }
    if let Some(n) = options.points {
        for (r, rp) in rings.iter().enumerate() {
            if rp.us.len() > n {
                return Err(ShapeError::TooFewPoints {
                    points: n,
                    ring: r,
                    needed: rp.us.len(),
                });
            }
        }
    }
    let mut total: usize = rings.iter().map(|r| r.us.len()).sum();
    for rp in rings.iter_mut() {
        let before = rp.us.len();
        rp.refine(options.points, MAX_POINTS.saturating_sub(total - before))?;
        total += rp.us.len() - before;
    }
    repair(&mut rings, &clusters, options.points)?;
    let mut regions = Vec::with_capacity(groups.len());
    let mut grouped = Vec::with_capacity(groups.len());
    let mut rings = rings.into_iter();
    for g in groups {
        let slice: Vec<RingPair> = rings.by_ref().take(g).collect();
        let (sa, sb): (Vec<_>, Vec<_>) = slice.iter().map(|rp| rp.sampled()).unzip();
        let region = |mut v: Vec<Vec<DVec2>>| {
            let outer = v.remove(0);
            Region { outer, holes: v }
        };
        regions.push((region(sa), region(sb)));
        grouped.push(slice);
    }
    Ok(Sampled {
        regions,
        rings: grouped,
    })
}

/// Jointly sampled region pairs, with their ring pairs' correspondences.
pub(crate) struct Sampled {
    /// The region pairs.
    pub(crate) regions: Vec<(Region, Region)>,
    /// `rings[r][i]`: ring pair i (outer, then holes) of region r, whose samples are the
    /// region pair's points.
    pub(crate) rings: Vec<Vec<RingPair>>,
}

/// The other side.
fn other_side(side: Side) -> Side {
    match side {
        Side::Source => Side::Target,
        Side::Target => Side::Source,
    }
}

/// A part's area centroid and area (outer ring less holes).
pub(crate) fn part_feature(part: &Part) -> (DVec2, f64) {
    let (mut sum, mut area) = (DVec2::ZERO, 0.0);
    for ring in std::iter::once(&part.outer).chain(&part.holes) {
        let (c, a) = polygon_centroid(&ring.points);
        sum += c * a;
        area += a;
    }
    if area > 0.0 {
        (sum / area, area)
    } else {
        (polygon_centroid(&part.outer.points).0, area.abs())
    }
}

/// The costs of [`match_parts`] in each shape's normalised frame (see [`crate::input::partner`]).
pub(crate) fn part_costs(a: &Shape, b: &Shape, pa: &Placement, pb: &Placement) -> PartCosts {
    let pair = cost_matrix(
        &a.parts.iter().map(|p| &p.outer).collect::<Vec<_>>(),
        &b.parts.iter().map(|p| &p.outer).collect::<Vec<_>>(),
        pa,
        pb,
    );
    // Squared distance, in the other shape's normalised units, from a part's centroid (mapped
    // into that shape) to each of its parts: zero inside.
    let share = |from: &Shape, pf: &Placement, onto: &Shape, po: &Placement| -> Vec<Vec<f64>> {
        from.parts
            .iter()
            .map(|p| {
                let c = po.centre + pf.apply(part_feature(p).0) * po.scale;
                onto.parts
                    .iter()
                    .map(|q| {
                        if point_in_polygon(c, &q.outer.points) {
                            return 0.0;
                        }
                        let d = ring_distance(c, &q.outer.points) / po.scale;
                        d * d
                    })
                    .collect()
            })
            .collect()
    };
    let grow = |s: &Shape, p: &Placement| -> Vec<f64> {
        s.parts
            .iter()
            .map(|q| part_feature(q).1 / (p.scale * p.scale))
            .collect()
    };
    PartCosts {
        pair,
        share_source: share(a, pa, b, pb),
        share_target: share(b, pb, a, pa),
        grow_source: grow(a, pa),
        grow_target: grow(b, pb),
    }
}

/// Distance from `q` to a closed polyline.
fn ring_distance(q: DVec2, ring: &[DVec2]) -> f64 {
    let n = ring.len();
    (0..n)
        .map(|i| crate::math::geometry::point_segment_distance(q, ring[i], ring[(i + 1) % n]))
        .fold(f64::INFINITY, f64::min)
}

/// Most ring segments [`interior_point`] measures clearance against (longer rings are thinned).
const CLEARANCE_SEGMENTS: usize = 600;

/// A point well inside a region (outer ring first, then holes and other obstacles), with its
/// clearance: the distance to the nearest ring ([`interior_points`]' best).
fn interior_point(rings: &[&[DVec2]]) -> (DVec2, f64) {
    let candidates = interior_points(rings);
    candidates
        .iter()
        .copied()
        .fold(None, |best: Option<(DVec2, f64)>, c| match best {
            Some(b) if b.1 >= c.1 => Some(b),
            _ => Some(c),
        })
        .unwrap_or_else(|| {
            // No grid point inside (a hair-thin part): a point just inside the first edge.
            let outer = rings.first().copied().unwrap_or(&[]);
            match outer {
                [p, q, ..] => (0.5 * (*p + *q) + (*q - *p).perp() * 1e-6, 0.0),
                _ => (outer.first().copied().unwrap_or(DVec2::ZERO), 0.0),
            }
        })
}

/// Points inside a region (outer ring first, then holes and other obstacles) with their
/// clearances: a 16 × 16 grid over the outer ring's box, refined three times around the point of
/// largest clearance (an approximate pole of inaccessibility), in a fixed order.
fn interior_points(rings: &[&[DVec2]]) -> Vec<(DVec2, f64)> {
    let total: usize = rings.iter().map(|r| r.len()).sum();
    let step = total.div_ceil(CLEARANCE_SEGMENTS).max(1);
    let thinned: Vec<Vec<DVec2>> = rings
        .iter()
        .map(|r| r.iter().step_by(step).copied().collect())
        .collect();
    let inside = |q: DVec2| {
        rings.first().is_some_and(|o| point_in_polygon(q, o))
            && rings[1..].iter().all(|h| !point_in_polygon(q, h))
    };
    let clearance = |q: DVec2| {
        thinned
            .iter()
            .filter(|r| r.len() >= 2)
            .map(|r| ring_distance(q, r))
            .fold(f64::INFINITY, f64::min)
    };
    let b = Bounds::of(rings.first().copied().unwrap_or(&[]));
    let mut found: Vec<(DVec2, f64)> = Vec::new();
    if b.is_empty() {
        return found;
    }
    let consider = |q: DVec2, found: &mut Vec<(DVec2, f64)>| {
        if inside(q) {
            found.push((q, clearance(q)));
        }
    };
    let n = 16;
    let size = b.size();
    for i in 0..n {
        for j in 0..n {
            let f = DVec2::new((i as f64 + 0.5) / n as f64, (j as f64 + 0.5) / n as f64);
            consider(b.min + f * size, &mut found);
        }
    }
    let mut cell = size / n as f64;
    for _ in 0..3 {
        let Some(&(centre, _)) =
            found
                .iter()
                .fold(None, |best: Option<&(DVec2, f64)>, c| match best {
                    Some(b) if b.1 >= c.1 => Some(b),
                    _ => Some(c),
                })
        else {
            break;
        };
        for i in -2..=2 {
            for j in -2..=2 {
                consider(
                    centre + DVec2::new(i as f64, j as f64) * cell * 0.5,
                    &mut found,
                );
            }
        }
        cell *= 0.5;
    }
    found
}

/// The point a part grows out of in a shape of diagonal `size`, as its copy scaled by
/// [`point_factor`] about its most interior point: its own place, since the files are in one
/// frame (`fit`).
pub(crate) fn point_copy(part: &Part, size: f64) -> Part {
    let rings: Vec<&[DVec2]> = std::iter::once(part.outer.points.as_slice())
        .chain(part.holes.iter().map(|h| h.points.as_slice()))
        .collect();
    let (z, _) = interior_point(&rings);
    let diagonal = Bounds::of(&part.outer.points).size().length();
    scaled_part(part, z, point_factor(diagonal, size), z)
}

/// `part` scaled by `factor` about `centre`, then moved so `centre` lands on `at`; nodes and
/// corners kept.
fn scaled_part(part: &Part, centre: DVec2, factor: f64, at: DVec2) -> Part {
    let scale = |c: &Contour| Contour {
        points: c
            .points
            .iter()
            .map(|&p| at + (p - centre) * factor)
            .collect(),
        nodes: c.nodes.clone(),
        corners: c.corners.clone(),
    };
    Part {
        outer: scale(&part.outer),
        holes: part.holes.iter().map(scale).collect(),
        colour: part.colour,
    }
}

/// The correspondence of two outer rings (of `shapes[0]` and `shapes[1]`) as sampling makes it.
fn outer_pair(
    outers: [&Contour; 2],
    shapes: [&Shape; 2],
    placements: [&Placement; 2],
    options: &SampleOptions,
) -> Result<RingPair, ShapeError> {
    RingPair::new(
        outers[0],
        outers[1],
        placements[0],
        placements[1],
        options.match_mode,
        None,
        options.tolerance * shapes[0].diagonal(),
        options.tolerance * shapes[1].diagonal(),
    )
}

/// The images of `points` (inside the ring `outers[0]` of `shapes[0]`) inside the ring
/// `outers[1]` of `shapes[1]`, through the rings' correspondence as sampling makes it (mean
/// value coordinates, as [`closing_hole`] maps a hole's centre); `None` where not finite.
pub(crate) fn map_inside(
    points: &[DVec2],
    outers: [&Contour; 2],
    shapes: [&Shape; 2],
    placements: [&Placement; 2],
    options: &SampleOptions,
) -> Result<Vec<Option<DVec2>>, ShapeError> {
    let outer = outer_pair(outers, shapes, placements, options)?;
    Ok(points
        .iter()
        .map(|&p| outer.map_inside(p, Side::Source))
        .collect())
}

/// [`closing_hole`] for a hole of `shapes[1]`'s part whose outer ring is `outers[1]`, closing into
/// the part of `shapes[0]` with outer ring `outers[0]` (`other`, with its holes, and the copies
/// `placed` there before): the outer rings' correspondence is made as sampling makes it.
#[allow(clippy::too_many_arguments)]
pub(crate) fn place_hole(
    hole: &Contour,
    outers: [&Contour; 2],
    other: &Part,
    placed: &[Vec<DVec2>],
    shapes: [&Shape; 2],
    placements: [&Placement; 2],
    options: &SampleOptions,
) -> Result<Contour, ShapeError> {
    let outer = outer_pair(outers, shapes, placements, options)?;
    Ok(closing_hole(
        hole,
        false,
        &outer,
        Side::Target,
        other,
        placed,
    ))
}

/// The point a hole of one side with no partner closes into on the other side, as a tiny copy
/// of the hole: its centre mapped through the outer rings' correspondence (mean value
/// coordinates, Floater 2003, over the provisional samples), or, when that lands outside the
/// other region or too near its rings (or earlier tiny holes `placed`), the other region's most
/// interior point. `hole_side` is the side the hole is on; a hole that is already a scaled copy
/// (`copy`) is moved, not scaled again.
fn closing_hole(
    hole: &Contour,
    copy: bool,
    outer: &RingPair,
    hole_side: Side,
    other: &Part,
    placed: &[Vec<DVec2>],
) -> Contour {
    let (centre, _) = polygon_centroid(&hole.points);
    let mapped = outer.map_inside(centre, hole_side);
    let mut obstacles: Vec<&[DVec2]> = std::iter::once(other.outer.points.as_slice())
        .chain(other.holes.iter().map(|h| h.points.as_slice()))
        .collect();
    obstacles.extend(placed.iter().map(|p| p.as_slice()));
    let inside = |q: DVec2| {
        point_in_polygon(q, obstacles[0]) && obstacles[1..].iter().all(|h| !point_in_polygon(q, h))
    };
    let clearance = |q: DVec2| {
        obstacles
            .iter()
            .map(|r| ring_distance(q, r))
            .fold(f64::INFINITY, f64::min)
    };
    let candidates = interior_points(&obstacles);
    let room = candidates.iter().map(|c| c.1).fold(0.0, f64::max);
    let (at, free) = match mapped {
        Some(q) if inside(q) && clearance(q) >= 0.25 * room => (q, clearance(q)),
        // The candidates' clearances are measured against thinned rings: measure the chosen
        // point's against the full ones.
        // Outside the other region (in one of its holes, say): the roomy point nearest to it.
        _ => {
            let near = mapped.unwrap_or_else(|| polygon_centroid(obstacles[0]).0);
            candidates
                .iter()
                .filter(|c| c.1 >= 0.5 * room)
                .fold(None, |best: Option<(f64, DVec2, f64)>, &(p, c)| {
                    let d = (p - near).length_squared();
                    match best {
                        Some(b) if b.0 <= d => Some(b),
                        _ => Some((d, p, c)),
                    }
                })
                .map_or_else(|| interior_point(&obstacles), |(_, p, _)| (p, clearance(p)))
        }
    };
    let radius = hole
        .points
        .iter()
        .map(|p| (*p - centre).length())
        .fold(0.0, f64::max);
    // A hole closes to a thousandth of its own size: scaled up to the shape's as a part's
    // point is, the hole's triangles turn over in real pairs (O → C).
    let mut factor = if copy { 1.0 } else { POINT_SCALE };
    if radius * factor > 0.5 * free && radius > 0.0 {
        factor = 0.5 * free / radius;
    }
    Contour {
        points: hole
            .points
            .iter()
            .map(|&p| at + (p - centre) * factor)
            .collect(),
        nodes: hole.nodes.clone(),
        corners: hole.corners.clone(),
    }
}

/// Splits touching chords until no sampled ring touches itself or another ring of its shape in
/// the same cluster. `clusters[r]` holds ring pair r's cluster on each side: the whole parts of
/// one colour are one cluster and must keep apart (parts of different colours may abut); each
/// piece of a cut part, and each part's scaled copy standing for a point, is a cluster of its
/// own, since pieces share their chords and a point may lie on another part.
fn repair(
    rings: &mut [RingPair],
    clusters: &[[usize; 2]],
    points: Option<usize>,
) -> Result<(), ShapeError> {
    let mut last = Side::Source;
    // Each dense ring's area, per side: fixed while only the samples change.
    let whole: Vec<[f64; 2]> = rings
        .iter()
        .map(|rp| [polygon_area(&rp.a.points), polygon_area(&rp.b.points)])
        .collect();
    for _ in 0..REPAIR_ROUNDS {
        let mut marks: Vec<(usize, usize)> = Vec::new();
        for (s, side) in [Side::Source, Side::Target].into_iter().enumerate() {
            let sampled: Vec<Vec<DVec2>> = rings
                .iter()
                .map(|rp| {
                    let (a, b) = rp.sampled();
                    if side == Side::Source { a } else { b }
                })
                .collect();
            // A ring sampled so coarsely that it turns the other way, or encloses less than
            // [`MIN_AREA_KEPT`] of its part (three samples on one edge of a sliver), is split
            // everywhere.
            for (r, ring) in sampled.iter().enumerate() {
                let whole = whole[r][s];
                let kept = polygon_area(ring) * whole.signum();
                let enough = kept.partial_cmp(&(MIN_AREA_KEPT * whole.abs()));
                if enough != Some(std::cmp::Ordering::Greater) {
                    if let Some(n) = points {
                        return Err(ShapeError::NotSimple { side, points: n });
                    }
                    last = side;
                    marks.extend((0..ring.len()).map(|i| (r, i)));
                }
            }
            let mut ids: Vec<usize> = clusters.iter().map(|c| c[s]).collect();
            ids.sort_unstable();
            ids.dedup();
            for id in ids {
                let members: Vec<usize> =
                    (0..rings.len()).filter(|&r| clusters[r][s] == id).collect();
                let refs: Vec<&[DVec2]> = members.iter().map(|&r| sampled[r].as_slice()).collect();
                let hits = touching_segments(&refs, 10_000);
                if !hits.is_empty() {
                    if let Some(n) = points {
                        return Err(ShapeError::NotSimple { side, points: n });
                    }
                    last = side;
                    for ((p, i), (q, j)) in hits {
                        marks.push((members[p], i));
                        marks.push((members[q], j));
                    }
                }
            }
        }
        if marks.is_empty() {
            return Ok(());
        }
        marks.sort_unstable();
        marks.dedup();
        let extra = marks.len();
        let total: usize = rings.iter().map(|r| r.us.len()).sum();
        if total + extra > MAX_POINTS {
            return Err(ShapeError::TooManyPoints {
                what: "keeping the sampled outlines from crossing".into(),
                limit: MAX_POINTS,
            });
        }
        for (r, k) in marks.into_iter().rev() {
            rings[r].split(k);
        }
    }
    Err(ShapeError::Tangled {
        side: last,
        rounds: REPAIR_ROUNDS,
    })
}

/// Normalised position and size cost of matching contours `a[i]` to `b[j]`.
pub(crate) fn cost_matrix(
    a: &[&Contour],
    b: &[&Contour],
    pa: &Placement,
    pb: &Placement,
) -> Vec<Vec<f64>> {
    let feature = |c: &Contour, p: &Placement| {
        let (centre, area) = polygon_centroid(&c.points);
        (p.apply(centre), area.abs().sqrt() / p.scale)
    };
    let fb: Vec<_> = b.iter().map(|c| feature(c, pb)).collect();
    a.iter()
        .map(|c| {
            let (ca, sa) = feature(c, pa);
            fb.iter()
                .map(|&(cb, sb)| (ca - cb).length_squared() + (sa - sb).powi(2))
                .collect()
        })
        .collect()
}

/// A shape's normalisation: the length-weighted centroid and RMS radius of all its boundaries.
pub fn placement(shape: &Shape) -> Placement {
    let (mut w, mut c) = (0.0, DVec2::ZERO);
    let edges = || {
        shape.contours().flat_map(|k| {
            let n = k.points.len();
            (0..n).map(move |i| (k.points[i], k.points[(i + 1) % n]))
        })
    };
    for (p, q) in edges() {
        let l = (q - p).length();
        w += l;
        c += 0.5 * (p + q) * l;
    }
    if w <= 0.0 {
        return Placement {
            centre: DVec2::ZERO,
            scale: 1.0,
        };
    }
    c /= w;
    let mut m = 0.0;
    for (p, q) in edges() {
        m += (0.5 * (p + q) - c).length_squared() * (q - p).length();
    }
    let scale = (m / w).sqrt();
    Placement {
        centre: c,
        scale: if scale > 0.0 && scale.is_finite() {
            scale
        } else {
            1.0
        },
    }
}

/// A closed polyline parametrised by arc length.
struct ArcLength {
    points: Vec<DVec2>,
    /// `cum[i]`: arc length from point 0 to point i (`cum[n]` = the perimeter).
    cum: Vec<f64>,
}

impl ArcLength {
    fn new(points: &[DVec2]) -> Self {
        let n = points.len();
        let mut cum = Vec::with_capacity(n + 1);
        cum.push(0.0);
        for i in 0..n {
            let l = (points[(i + 1) % n] - points[i]).length();
            cum.push(cum[i] + l);
        }
        ArcLength {
            points: points.to_vec(),
            cum,
        }
    }

    fn total(&self) -> f64 {
        self.cum.last().copied().unwrap_or(0.0)
    }

    /// Arc-length fraction of point i.
    fn fraction(&self, i: usize) -> f64 {
        self.cum[i] / self.total()
    }

    /// The point at arc-length fraction `f` (any real; wraps).
    fn at(&self, f: f64) -> DVec2 {
        let n = self.points.len();
        let s = (f.rem_euclid(1.0) * self.total()).clamp(0.0, self.total());
        let i = self.cum[..n].partition_point(|&c| c <= s).clamp(1, n) - 1;
        let l = self.cum[i + 1] - self.cum[i];
        let t = if l > 0.0 {
            ((s - self.cum[i]) / l).clamp(0.0, 1.0)
        } else {
            0.0
        };
        self.points[i].lerp(self.points[(i + 1) % n], t)
    }

    /// Largest distance of the points strictly between fractions `f0 < f1` from chord ab.
    fn deviation(&self, f0: f64, f1: f64, a: DVec2, b: DVec2) -> f64 {
        let n = self.points.len();
        let total = self.total();
        let s0 = f0.rem_euclid(1.0) * total;
        let s1 = s0 + (f1 - f0) * total;
        let mut i = self.cum[..n].partition_point(|&c| c <= s0);
        let mut base = 0.0;
        let mut worst: f64 = 0.0;
        for _ in 0..n {
            if i >= n {
                i -= n;
                base += total;
            }
            let s = self.cum[i] + base;
            if s >= s1 {
                break;
            }
            worst = worst.max(crate::math::geometry::point_segment_distance(
                self.points[i],
                a,
                b,
            ));
            i += 1;
        }
        worst
    }
}

/// A monotone piecewise-linear map from the source ring's arc-length fraction u ∈ [0, 1] to
/// the target's (v, unwrapped: v(1) = v(0) + 1).
struct Warp {
    knots: Vec<(f64, f64)>,
}

impl Warp {
    fn eval(&self, u: f64) -> f64 {
        let turns = u.floor();
        let u = u - turns;
        turns + self.eval_unit(u)
    }

    /// [`Warp::eval`] for u in [0, 1].
    fn eval_unit(&self, u: f64) -> f64 {
        let k = &self.knots;
        let i = k.partition_point(|&(x, _)| x <= u).clamp(1, k.len() - 1);
        let ((u0, v0), (u1, v1)) = (k[i - 1], k[i]);
        if u1 > u0 {
            v0 + (v1 - v0) * (u - u0) / (u1 - u0)
        } else {
            v0
        }
    }

    /// The u with eval(u) = v, for v in [v(0), v(0) + 1].
    fn inverse(&self, v: f64) -> f64 {
        let k = &self.knots;
        let i = k.partition_point(|&(_, y)| y <= v).clamp(1, k.len() - 1);
        let ((u0, v0), (u1, v1)) = (k[i - 1], k[i]);
        if v1 > v0 {
            u0 + (u1 - u0) * (v - v0) / (v1 - v0)
        } else {
            u0
        }
    }

    /// Pins u ↦ v when that keeps the map strictly increasing (with a margin).
    fn pin(&mut self, u: f64, v: f64) -> bool {
        let m = 1e-9;
        let last = self.knots.len() - 1;
        if u <= m {
            // At the starting point: move the ends (u = 0 and u = 1) together.
            let v0 = self.knots[0].1;
            let v = if v > v0 + 0.5 { v - 1.0 } else { v };
            let (next, before_end) = (self.knots[1].1, self.knots[last - 1].1);
            let inner = last > 1;
            if (!inner || (v < next - m && v + 1.0 > before_end + m)) && (v - v0).abs() < 0.5 {
                self.knots[0].1 = v;
                self.knots[last].1 = v + 1.0;
                return true;
            }
            return false;
        }
        let i = self.knots.partition_point(|&(x, _)| x < u);
        if i == 0 || i >= self.knots.len() {
            return false;
        }
        let ((u0, v0), (u1, v1)) = (self.knots[i - 1], self.knots[i]);
        if u > u0 + m && u < u1 - m && v > v0 + m && v < v1 - m {
            self.knots.insert(i, (u, v));
            true
        } else {
            false
        }
    }
}

/// One matched pair of rings being sampled.
pub(crate) struct RingPair {
    a: ArcLength,
    b: ArcLength,
    warp: Warp,
    tol_a: f64,
    tol_b: f64,
    /// Errors (in tolerances) at or below this count as zero: the dense rings are only
    /// within [`crate::input::svg::DENSE_TOLERANCE`] of the true curves, so smaller deviations
    /// carry no information (see [`RingPair::error`]).
    floor: f64,
    /// The samples' source fractions, ascending in [0, 1).
    us: Vec<f64>,
}

/// An interval of a ring pair in the refinement queue, worst first.
struct Item {
    err: f64,
    u0: f64,
    u1: f64,
}

impl PartialEq for Item {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == std::cmp::Ordering::Equal
    }
}
impl Eq for Item {}
impl PartialOrd for Item {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Item {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.err
            .total_cmp(&other.err)
            .then((self.u1 - self.u0).total_cmp(&(other.u1 - other.u0)))
            .then(other.u0.total_cmp(&self.u0))
    }
}

impl RingPair {
    /// The correspondence and the compulsory samples (corners, start) of two rings.
    #[allow(clippy::too_many_arguments)]
    fn new(
        ca: &Contour,
        cb: &Contour,
        pa: &Placement,
        pb: &Placement,
        mode: MatchMode,
        start: Option<(usize, usize)>,
        tol_a: f64,
        tol_b: f64,
    ) -> Result<Self, ShapeError> {
        let (a, b) = (ArcLength::new(&ca.points), ArcLength::new(&cb.points));
        // The compulsory samples: corners of both, and the start nodes; u = 0 (the source's
        // starting point) only when there is nothing else.
        let mut us = Vec::new();
        let offset = match start {
            Some((i, j)) => {
                let node = |c: &Contour, k: usize, side| {
                    c.nodes.get(k).copied().ok_or(ShapeError::StartOutOfRange {
                        side,
                        index: k,
                        count: c.nodes.len(),
                    })
                };
                let ui = a.fraction(node(ca, i, Side::Source)?);
                let vj = b.fraction(node(cb, j, Side::Target)?);
                us.push(ui);
                vj - ui
            }
            None => {
                let m = PROVISIONAL_SAMPLES;
                let sa: Vec<DVec2> = (0..m).map(|i| a.at(i as f64 / m as f64)).collect();
                let sb: Vec<DVec2> = (0..m).map(|i| b.at(i as f64 / m as f64)).collect();
                let k = match mode {
                    MatchMode::Placed => placed_shift(&sa, &sb, pa, pb),
                    MatchMode::Rotation => best_correspondence(&sa, &sb, false).shift,
                };
                k as f64 / m as f64
            }
        };
        let mut warp = Warp {
            knots: vec![(0.0, offset), (1.0, offset + 1.0)],
        };
        // Pin close corner pairs, closest first.
        let fa: Vec<f64> = ca.corners.iter().map(|&i| a.fraction(i)).collect();
        let fb: Vec<f64> = cb.corners.iter().map(|&i| b.fraction(i)).collect();
        let lift = |v: f64| offset + (v - offset).rem_euclid(1.0);
        let mut close: Vec<(f64, usize, usize)> = Vec::new();
        for (i, &u) in fa.iter().enumerate() {
            let v = warp.eval(u);
            for (j, &w) in fb.iter().enumerate() {
                let w = lift(w);
                let d = (w - v).abs().min(1.0 - (w - v).abs());
                if d < CORNER_SNAP {
                    close.push((d, i, j));
                }
            }
        }
        close.sort_by(|x, y| x.0.total_cmp(&y.0).then((x.1, x.2).cmp(&(y.1, y.2))));
        let (mut used_a, mut used_b) = (vec![false; fa.len()], vec![false; fb.len()]);
        for (_, i, j) in close {
            let base = warp.knots[0].1;
            let v = base + (fb[j] - base).rem_euclid(1.0);
            if !used_a[i] && !used_b[j] && warp.pin(fa[i], v) {
                used_a[i] = true;
                used_b[j] = true;
            }
        }
        us.extend(fa.iter().copied());
        let base = warp.knots[0].1;
        us.extend(fb.iter().map(|&w| {
            warp.inverse(base + (w - base).rem_euclid(1.0))
                .rem_euclid(1.0)
        }));
        if us.is_empty() {
            us.push(0.0);
        }
        let mut rp = RingPair {
            a,
            b,
            warp,
            tol_a,
            tol_b,
            floor: 0.0,
            us,
        };
        // Corners of the two rings that nearly meet are one sample: a few 1e-9 apart make a
        // sliver no solver can use.
        rp.normalise_within(COMPULSORY_GAP);
        Ok(rp)
    }

    /// Two rings that correspond point for point as they are (a ring and its scaled copy): the
    /// identity correspondence, every corner a sample.
    fn fixed(ca: &Contour, cb: &Contour, tol_a: f64, tol_b: f64) -> Self {
        let (a, b) = (ArcLength::new(&ca.points), ArcLength::new(&cb.points));
        let mut us: Vec<f64> = ca.corners.iter().map(|&i| a.fraction(i)).collect();
        if us.is_empty() {
            us.push(0.0);
        }
        let mut rp = RingPair {
            a,
            b,
            warp: Warp {
                knots: vec![(0.0, 0.0), (1.0, 1.0)],
            },
            tol_a,
            tol_b,
            floor: 0.0,
            us,
        };
        rp.normalise();
        rp
    }

    /// The image in the other ring's region of a point `p` inside the region of the ring on
    /// `side`: mean value coordinates (Floater 2003) of `p` over [`PROVISIONAL_SAMPLES`] points of
    /// that ring, applied to their partners on the other. `None` when they are not finite.
    fn map_inside(&self, p: DVec2, side: Side) -> Option<DVec2> {
        let m = PROVISIONAL_SAMPLES;
        let pairs: Vec<(DVec2, DVec2)> = (0..m)
            .map(|i| {
                let u = i as f64 / m as f64;
                (self.a.at(u), self.b.at(self.warp.eval(u)))
            })
            .collect();
        let (from, onto): (Vec<DVec2>, Vec<DVec2>) = match side {
            Side::Source => pairs.into_iter().unzip(),
            Side::Target => pairs.into_iter().map(|(x, y)| (y, x)).unzip(),
        };
        let d: Vec<DVec2> = from.iter().map(|&q| q - p).collect();
        let r: Vec<f64> = d.iter().map(|v| v.length()).collect();
        if let Some(k) = r.iter().position(|&x| x == 0.0) {
            return Some(onto[k]);
        }
        // tan(α/2) of the signed angle at p from vertex i to i + 1.
        let half_tan = |i: usize| {
            let j = (i + 1) % m;
            let (cross, dot) = (d[i].perp_dot(d[j]), d[i].dot(d[j]));
            cross / (r[i] * r[j] + dot)
        };
        let (mut sum, mut weight) = (DVec2::ZERO, 0.0);
        for i in 0..m {
            let w = (half_tan((i + m - 1) % m) + half_tan(i)) / r[i];
            sum += onto[i] * w;
            weight += w;
        }
        let q = sum / weight;
        q.is_finite().then_some(q)
    }

    /// Sorts the fractions into [0, 1) and drops near-duplicates (closer than 1e-12).
    fn normalise(&mut self) {
        self.normalise_within(1e-12);
    }

    /// [`RingPair::normalise`], dropping samples closer than `gap` (of the perimeter) to the one
    /// before.
    fn normalise_within(&mut self, gap: f64) {
        for u in self.us.iter_mut() {
            *u = u.rem_euclid(1.0);
            if *u >= 1.0 {
                *u = 0.0;
            }
        }
        self.us.sort_by(f64::total_cmp);
        self.us.dedup_by(|x, y| (*x - *y).abs() < gap);
        let first = self.us.first().copied().unwrap_or(0.0);
        if self.us.len() > 1 && self.us.last().is_some_and(|&u| first + 1.0 - u < gap) {
            self.us.pop();
        }
    }

    /// Error of the interval [u0, u1]: its chords' largest deviation, in tolerances; zero when
    /// that is within the dense rings' own accuracy ([`RingPair::floor`]).
    ///
    /// Without that floor a fixed `points` count far above what the tolerance needs keeps
    /// splitting the intervals around the dense rings' vertices (whose chord deviation
    /// halves with every split but never vanishes) and around rounding noise on straight
    /// runs, down to spacings of 1e-9 of the outline next to spacings a million times longer;
    /// with it, the count beyond the tolerance's goes to the longest intervals (the queue's
    /// tie-break), so dense samplings are near-uniform.
    fn error(&self, u0: f64, u1: f64) -> f64 {
        let (v0, v1) = (self.warp.eval(u0), self.warp.eval(u1));
        let ea = self.a.deviation(u0, u1, self.a.at(u0), self.a.at(u1)) / self.tol_a;
        let eb = self.b.deviation(v0, v1, self.b.at(v0), self.b.at(v1)) / self.tol_b;
        let e = ea.max(eb);
        if e.is_finite() && e > self.floor {
            e
        } else {
            0.0
        }
    }

    /// Adds samples: worst interval first, to `count` samples or until within tolerance.
    fn refine(&mut self, count: Option<usize>, budget: usize) -> Result<(), ShapeError> {
        let n = self.us.len();
        let mut heap: BinaryHeap<Item> = (0..n)
            .map(|k| {
                let (u0, u1) = (
                    self.us[k],
                    if k + 1 < n {
                        self.us[k + 1]
                    } else {
                        self.us[0] + 1.0
                    },
                );
                Item {
                    err: self.error(u0, u1),
                    u0,
                    u1,
                }
            })
            .collect();
        loop {
            let len = self.us.len();
            match count {
                Some(c) if len >= c => break,
                None if len >= MIN_RING_SAMPLES && heap.peek().is_none_or(|t| t.err <= 1.0) => {
                    break;
                }
                _ => {}
            }
            if count.is_none() && len >= budget {
                return Err(ShapeError::TooManyPoints {
                    what: "the tolerance".into(),
                    limit: MAX_POINTS,
                });
            }
            let Some(top) = heap.pop() else { break };
            let mid = 0.5 * (top.u0 + top.u1);
            if !(mid > top.u0 && mid < top.u1) {
                heap.push(Item { err: 0.0, ..top });
                if heap.iter().all(|t| t.u1 - t.u0 <= 1e-12) {
                    break;
                }
                continue;
            }
            self.us.push(mid);
            for (u0, u1) in [(top.u0, mid), (mid, top.u1)] {
                heap.push(Item {
                    err: self.error(u0, u1),
                    u0,
                    u1,
                });
            }
        }
        self.normalise();
        Ok(())
    }

    /// Splits interval k (from sample k to the next) at its middle.
    fn split(&mut self, k: usize) {
        let n = self.us.len();
        if k < n {
            let u1 = if k + 1 < n {
                self.us[k + 1]
            } else {
                self.us[0] + 1.0
            };
            self.us.push(0.5 * (self.us[k] + u1));
            self.normalise();
        }
    }

    /// The sampled rings of both shapes.
    /// The samples' source fractions, ascending in `[0, 1)`.
    pub(crate) fn params(&self) -> &[f64] {
        &self.us
    }

    /// The point at source fraction `u` on each ring: on the source's dense ring, and its
    /// image under the correspondence on the target's.
    pub(crate) fn at(&self, u: f64) -> (DVec2, DVec2) {
        (self.a.at(u), self.b.at(self.warp.eval(u)))
    }

    fn sampled(&self) -> (Vec<DVec2>, Vec<DVec2>) {
        self.us
            .iter()
            .map(|&u| (self.a.at(u), self.b.at(self.warp.eval(u))))
            .unzip()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::dim::{Dim, Plane};
    use crate::math::geometry::{point_segment_distance, polygon_area};

    fn svg(body: &str) -> String {
        format!(r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 200 200">{body}</svg>"#)
    }

    const SQUARE: &str = r#"<rect x="20" y="20" width="100" height="100"/>"#;
    const CIRCLE: &str = r#"<circle cx="100" cy="100" r="60"/>"#;
    const STAR: &str = include_str!("../../examples/svg/star.svg");
    const BLOB: &str = include_str!("../../examples/svg/blob.svg");
    const HEART: &str = include_str!("../../tests/fixtures/svg/heart-fill.svg");
    const CLOUD: &str = include_str!("../../tests/fixtures/svg/cloud-fill.svg");
    const MOON: &str = include_str!("../../tests/fixtures/svg/moon-fill.svg");

    fn pairs(a: &str, b: &str, o: &SampleOptions) -> Vec<(Region, Region)> {
        region_pairs(a, b, o)
            .unwrap_or_else(|e| panic!("{e}"))
            .regions
    }

    fn rings(r: &Region) -> Vec<&Vec<DVec2>> {
        std::iter::once(&r.outer).chain(&r.holes).collect()
    }

    /// Distance from q to a closed polyline.
    fn dist_to_ring(q: DVec2, ring: &[DVec2]) -> f64 {
        let n = ring.len();
        (0..n)
            .map(|i| point_segment_distance(q, ring[i], ring[(i + 1) % n]))
            .fold(f64::INFINITY, f64::min)
    }

    /// Every sample lies on the dense curve, and every dense point is within `tol` of the
    /// sampled polygon (a Hausdorff bound, checked from both sides independently).
    fn check_close(shape: &Shape, regions: &[Region], tol: f64) {
        let dense: Vec<&Contour> = shape.contours().collect();
        let sampled: Vec<&Vec<DVec2>> = regions.iter().flat_map(rings).collect();
        assert_eq!(dense.len(), sampled.len());
        let mut worst: f64 = 0.0;
        for s in &sampled {
            for q in s.iter() {
                let d = dense
                    .iter()
                    .map(|c| dist_to_ring(*q, &c.points))
                    .fold(f64::INFINITY, f64::min);
                assert!(
                    d < 1e-9 * shape.diagonal(),
                    "sample {q} off the curve by {d}"
                );
            }
        }
        for c in &dense {
            for q in &c.points {
                let d = sampled
                    .iter()
                    .map(|s| dist_to_ring(*q, s))
                    .fold(f64::INFINITY, f64::min);
                worst = worst.max(d);
            }
        }
        assert!(
            worst <= tol * (1.0 + 1e-9),
            "dense point {worst} > {tol} from the samples"
        );
    }

    fn check_valid(regions: &[Region]) {
        let all: Vec<&[DVec2]> = regions
            .iter()
            .flat_map(|r| {
                rings(r)
                    .into_iter()
                    .map(|v| v.as_slice())
                    .collect::<Vec<_>>()
            })
            .collect();
        assert!(touching_segments(&all, 1).is_empty(), "sampled rings touch");
        for r in regions {
            assert!(polygon_area(&r.outer) > 0.0);
            assert!(r.holes.iter().all(|h| polygon_area(h) < 0.0));
        }
    }

    #[test]
    fn a_square_keeps_its_corners_against_a_circle() {
        let (a, b) = (svg(SQUARE), svg(CIRCLE));
        let o = SampleOptions::default();
        let p = pairs(&a, &b, &o);
        assert_eq!(p.len(), 1);
        let (s, t) = &p[0];
        assert_eq!(s.outer.len(), t.outer.len());
        for corner in [
            (20.0, -20.0),
            (120.0, -20.0),
            (120.0, -120.0),
            (20.0, -120.0),
        ] {
            let c = DVec2::new(corner.0, corner.1);
            assert!(s.outer.contains(&c), "corner {c} is not a sample");
        }
        let (sa, sb) = (
            read_shape(&a, None, 30.0).expect("a"),
            read_shape(&b, None, 30.0).expect("b"),
        );
        check_close(&sa, std::slice::from_ref(s), o.tolerance * sa.diagonal());
        check_close(&sb, std::slice::from_ref(t), o.tolerance * sb.diagonal());
        check_valid(std::slice::from_ref(s));
        check_valid(std::slice::from_ref(t));
        // The circle needs many points, which the square's sides share.
        assert!(s.outer.len() > 40, "{}", s.outer.len());
        // Alone against itself, a square is its four corners.
        let q = pairs(&a, &a, &o);
        assert_eq!(q[0].0.outer.len(), 4);
    }

    #[test]
    fn star_tips_are_kept_with_a_fixed_count() {
        let star = read_shape(STAR, None, 30.0).expect("star");
        let corners: Vec<DVec2> = star.parts[0]
            .outer
            .corners
            .iter()
            .map(|&i| star.parts[0].outer.points[i])
            .collect();
        assert_eq!(corners.len(), 10);
        for n in [40, 64] {
            let o = SampleOptions {
                points: Some(n),
                ..SampleOptions::default()
            };
            let p = pairs(STAR, BLOB, &o);
            let (s, t) = &p[0];
            assert_eq!((s.outer.len(), t.outer.len()), (n, n));
            for c in &corners {
                assert!(s.outer.contains(c), "tip {c} lost at {n} points");
            }
            check_valid(std::slice::from_ref(s));
            check_valid(std::slice::from_ref(t));
        }
        let few = SampleOptions {
            points: Some(8),
            ..SampleOptions::default()
        };
        let e = region_pairs(STAR, BLOB, &few).expect_err("too few");
        assert!(
            matches!(e, ShapeError::TooFewPoints { points: 8, .. }),
            "{e}"
        );
    }

    /// The turn (degrees) of the rigid fit from the source samples to the target samples.
    fn turn(s: &[DVec2], t: &[DVec2]) -> f64 {
        Plane::fit_rigid(s, t).angle().to_degrees()
    }

    #[test]
    fn upright_shapes_stay_upright() {
        let o = SampleOptions::default();
        let p = pairs(HEART, CLOUD, &o);
        let (s, t) = &p[0];
        // The heart's topmost sample maps into the cloud's upper half; no turn.
        let top = (0..s.outer.len())
            .max_by(|&i, &j| s.outer[i].y.total_cmp(&s.outer[j].y))
            .expect("points");
        let b = crate::math::geometry::Bounds::of(&t.outer);
        assert!(
            t.outer[top].y > b.center().y,
            "{} below {}",
            t.outer[top].y,
            b.center().y
        );
        assert!(
            turn(&s.outer, &t.outer).abs() < 45.0,
            "{}",
            turn(&s.outer, &t.outer)
        );
        // Moon → heart as placed: no turn either.
        let p = pairs(MOON, HEART, &o);
        assert!(turn(&p[0].0.outer, &p[0].1.outer).abs() < 45.0);
    }

    #[test]
    fn the_rotation_option_finds_a_rotated_match() {
        // The moon against itself turned by 100° about (8, 8): with rotation allowed each
        // sample maps to its own image; as placed it does not.
        let turned = MOON.replace("<path ", r#"<path transform="rotate(100 8 8)" "#);
        let o = SampleOptions {
            match_mode: MatchMode::Rotation,
            ..SampleOptions::default()
        };
        let p = pairs(MOON, &turned, &o);
        let (s, t) = &p[0];
        let r = crate::math::map2::rotation(-100f64.to_radians()); // y up: SVG's +100° is −100°
        let c = DVec2::new(8.0, -8.0);
        let worst = s
            .outer
            .iter()
            .zip(&t.outer)
            .map(|(a, b)| (r * (*a - c) + c - *b).length())
            .fold(0.0, f64::max);
        // Within the provisional parametrisation's step (perimeter / 256 ≈ 0.2).
        assert!(worst < 0.25, "{worst}");
        assert!((turn(&s.outer, &t.outer) + 100.0).abs() < 2.0);
        let placed = pairs(MOON, &turned, &SampleOptions::default());
        assert!((turn(&placed[0].0.outer, &placed[0].1.outer) + 100.0).abs() > 20.0);
    }

    #[test]
    fn start_fixes_the_first_correspondence() {
        let (a, b) = (
            svg(SQUARE),
            svg(r#"<path d="M 20 20 L 150 40 L 60 150 Z"/>"#),
        );
        for (i, j) in [(0, 0), (2, 1), (3, 2)] {
            let o = SampleOptions {
                start: Some((i, j)),
                ..SampleOptions::default()
            };
            let p = pairs(&a, &b, &o);
            let (s, t) = &p[0];
            let sa = read_shape(&a, None, 30.0).expect("a");
            let sb = read_shape(&b, None, 30.0).expect("b");
            let ni = sa.parts[0].outer.points[sa.parts[0].outer.nodes[i]];
            let nj = sb.parts[0].outer.points[sb.parts[0].outer.nodes[j]];
            let k = s
                .outer
                .iter()
                .position(|q| *q == ni)
                .expect("node I is a sample");
            assert!(
                (t.outer[k] - nj).length() < 1e-9,
                "{i},{j}: {} vs {nj}",
                t.outer[k]
            );
        }
        let o = SampleOptions {
            start: Some((0, 3)),
            ..SampleOptions::default()
        };
        let e = region_pairs(&a, &b, &o).expect_err("no node 3");
        assert_eq!(
            e,
            ShapeError::StartOutOfRange {
                side: Side::Target,
                index: 3,
                count: 3
            }
        );
    }

    #[test]
    fn parts_and_holes_are_matched_by_place() {
        // Two parts listed in opposite orders, the left one with a hole: matched by position.
        let left = "M 10 10 L 80 10 L 80 80 L 10 80 Z M 30 30 L 30 60 L 60 60 L 60 30 Z";
        let right = "M 110 10 L 190 10 L 150 90 Z";
        let a = svg(&format!(r#"<path d="{left}"/><path d="{right}"/>"#));
        let b = svg(
            r#"<path d="M 120 20 L 180 20 L 180 80 L 120 80 Z"/><circle cx="45" cy="45" r="35"/><circle cx="45" cy="45" r="12"/>"#,
        );
        // The inner circle is filled in the same colour: the union has no hole, so the left
        // part's hole closes into a point inside the disc.
        let p = pairs(&a, &b, &SampleOptions::default());
        let (s0, t0) = &p[0];
        assert_eq!((s0.holes.len(), t0.holes.len()), (1, 1));
        let disc = polygon_area(&t0.outer);
        assert!(polygon_area(&t0.holes[0]).abs() < 1e-5 * disc);
        assert!(point_in_polygon(
            polygon_centroid(&t0.holes[0]).0,
            &t0.outer
        ));
        let b = svg(
            r#"<path d="M 120 20 L 180 20 L 180 80 L 120 80 Z"/><path fill-rule="evenodd" d="M 45 10 A 35 35 0 1 1 45 80 A 35 35 0 1 1 45 10 Z M 40 40 L 55 40 L 55 55 Z"/>"#,
        );
        let p = pairs(&a, &b, &SampleOptions::default());
        assert_eq!(p.len(), 2);
        let (s0, t0) = &p[0];
        assert_eq!((s0.holes.len(), t0.holes.len()), (1, 1));
        assert!(
            t0.outer.iter().all(|q| q.x < 100.0),
            "the left part maps to the left"
        );
        let (s1, t1) = &p[1];
        assert!(s1.outer.iter().all(|q| q.x > 100.0) && t1.outer.iter().all(|q| q.x > 100.0));
        for (s, t) in &p {
            for (x, y) in rings(s).iter().zip(rings(t)) {
                assert_eq!(x.len(), y.len());
            }
            check_valid(std::slice::from_ref(s));
        }
        // Part counts differ: both parts of the source share the one square, cut in two.
        let m = region_pairs(&a, &svg(SQUARE), &SampleOptions::default()).expect("parts");
        assert_eq!(m.regions.len(), 2);
        assert!(m.origins.iter().all(|o| o.piece && o.target == Some(0)));
        let pieces: f64 = m.regions.iter().map(|(_, t)| polygon_area(&t.outer)).sum();
        assert!((pieces - 100.0 * 100.0).abs() < 1e-6, "{pieces}");
        // With --points, exactly N on every ring.
        let o = SampleOptions {
            points: Some(30),
            ..SampleOptions::default()
        };
        for (s, t) in pairs(&a, &b, &o) {
            for (x, y) in rings(&s).iter().zip(rings(&t)) {
                assert_eq!((x.len(), y.len()), (30, 30));
            }
        }
    }

    #[test]
    fn limits_are_checked_first() {
        let o = SampleOptions {
            points: Some(3000),
            ..SampleOptions::default()
        };
        let two = svg(r#"<rect width="5" height="5"/><rect x="10" width="5" height="5"/>"#);
        assert!(matches!(
            region_pairs(&two, &two, &o),
            Err(ShapeError::TooManyPoints { .. })
        ));
        for (tolerance, points) in [(0.0, None), (f64::NAN, None), (0.5, None), (1e-3, Some(2))] {
            let o = SampleOptions {
                tolerance,
                points,
                ..SampleOptions::default()
            };
            assert!(matches!(
                region_pairs(&two, &two, &o),
                Err(ShapeError::Option { .. })
            ));
        }
        // A finer tolerance needs more points, each still on the curve.
        let fine = SampleOptions {
            tolerance: 1e-4,
            ..SampleOptions::default()
        };
        let n_fine = pairs(HEART, CLOUD, &fine)[0].0.outer.len();
        let n = pairs(HEART, CLOUD, &SampleOptions::default())[0]
            .0
            .outer
            .len();
        assert!(n_fine > 2 * n, "{n_fine} vs {n}");
        let e = region_pairs(&svg("<g/>"), &two, &SampleOptions::default()).expect_err("empty");
        assert_eq!(e.side(), Some(Side::Source));
    }

    #[test]
    fn a_part_within_the_tolerance_of_a_segment_is_still_a_ring() {
        // The house icon with one '.' lost: a spike 6,646 units long makes the tolerance (1e-3
        // of the diagonal) 6.6, and the 1 x 3 chimney, within it of its own two far corners,
        // sampled to two points, which enclose nothing.
        let house = include_str!("../../tests/fixtures/svg/house-fill.svg");
        let spiked = house.replacen("l6.646 6.647", "l6646 6.647", 1);
        assert_ne!(spiked, house);
        let p = pairs(&spiked, house, &SampleOptions::default());
        assert!(p.len() >= 2);
        for (s, t) in &p {
            assert!(s.outer.len() >= 3 && t.outer.len() >= 3);
            check_valid(std::slice::from_ref(s));
            check_valid(std::slice::from_ref(t));
        }
    }

    #[test]
    fn tolerance_holds_on_glyphs_with_holes() {
        let b = include_str!("../../tests/fixtures/svg/glyph-B.svg");
        let e8 = include_str!("../../tests/fixtures/svg/glyph-8.svg");
        // As drawn, so the samples can be checked against the shapes read.
        let o = SampleOptions {
            fit: Fit::None,
            ..SampleOptions::default()
        };
        let p = pairs(b, e8, &o);
        let (s, t): (Vec<Region>, Vec<Region>) = p.into_iter().unzip();
        let (sa, sb) = (
            read_shape(b, None, 30.0).expect("B"),
            read_shape(e8, None, 30.0).expect("8"),
        );
        check_close(&sa, &s, o.tolerance * sa.diagonal());
        check_close(&sb, &t, o.tolerance * sb.diagonal());
        check_valid(&s);
        check_valid(&t);
    }

    proptest::proptest! {
            #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]

            /// Random star-shaped polygons (sharp and curved) against a glyph with a hole removed
            /// and a circle: valid matched rings or a named error, never a panic.
            #[test]
            fn random_outlines_sample_to_valid_rings(
                radii in proptest::collection::vec(0.2f64..1.0, 3..24),
                curved in proptest::prelude::any::<bool>(),
                points in proptest::option::of(12usize..80),
                rotation in proptest::prelude::any::<bool>(),
            ) {
                let n = radii.len();
                let at = |k: usize| {
                    let a = std::f64::consts::TAU * k as f64 / n as f64;
                    (100.0 + 80.0 * radii[k % n] * a.cos(), 100.0 + 80.0 * radii[k % n] * a.sin())
                };
                let mut d = format!("M {:.3} {:.3}", at(0).0, at(0).1);
                for k in 1..=n {
                    let (x, y) = at(k);
                    if curved {
                        let (px, py) = at(k - 1);
                        d += &format!(" Q {:.3} {:.3} {x:.3} {y:.3}", 0.5 * (px + x) + 5.0, 0.5 * (py + y));
                    } else {
                        d += &format!(" L {x:.3} {y:.3}");
                    }
                }
                let a = svg(&format!(r#"<path d="{d}"/>"#));
                let o = SampleOptions {
                    points,
                    match_mode: if rotation { MatchMode::Rotation } else { MatchMode::Placed },
                    ..SampleOptions::default()
                };
                for b in [svg(CIRCLE), HEART.to_string()] {
                    match region_pairs(&a, &b, &o).map(|m| m.regions) {
                        Ok(p) => {
                            // A curved outline crossing itself may pinch off a loop the fill
                            // rule leaves filled: a second part, matched to a point.
                            proptest::prop_assert!(!p.is_empty());
                            for (s, t) in &p {
                                proptest::prop_assert_eq!(s.outer.len(), t.outer.len());
                                if let Some(n) = points {
                                    proptest::prop_assert_eq!(s.outer.len(), n);
                                }
                                check_valid(std::slice::from_ref(s));
                                check_valid(std::slice::from_ref(t));
                            }
                        }
                        Err(e) => {
                            // Self-crossing random polygons (curved ones may) and too few points.
                            let named = matches!(
                                &e,
                                ShapeError::TooFewPoints { .. }
                                    | ShapeError::NotSimple { .. }
                                    | ShapeError::Tangled { .. }
                            );
                            proptest::prop_assert!(named, "{}", e);
                        }
                    }
                }
            }

            /// Mutated real icons (lock: a hole; house: two paths) never panic in the whole
            /// pipeline, and what comes out is valid.
            #[test]
            fn mutated_icons_never_panic(
                edits in proptest::collection::vec((proptest::prelude::any::<u16>(), 0u8..3, proptest::prelude::any::<u8>()), 1..6),
                which in 0usize..2,
            ) {
                let seeds = [
                    include_str!("../../tests/fixtures/svg/lock-fill.svg"),
                    include_str!("../../tests/fixtures/svg/house-fill.svg"),
                ];
                let bytes = crate::mesh::pair::testing::mutate_bytes(
                    seeds[which].as_bytes(),
                    &edits,
                    b" -.0123456789eEMmLlCcQqAaZzHhVvSsTt<>/\"=",
                );
                let text = String::from_utf8_lossy(&bytes);
                if let Ok(p) = region_pairs(&text, seeds[which], &SampleOptions::default())
                    .map(|m| m.regions)
                {
                    for (s, t) in &p {
                        check_valid(std::slice::from_ref(s));
                        check_valid(std::slice::from_ref(t));
                    }
                }
            }
    }

    /// Spacing of consecutive samples along every ring: (shortest, longest).
    fn spacing(regions: &[Region]) -> (f64, f64) {
        let mut out = (f64::INFINITY, 0.0f64);
        for r in regions {
            for ring in rings(r) {
                let n = ring.len();
                for i in 0..n {
                    let l = (ring[(i + 1) % n] - ring[i]).length();
                    out = (out.0.min(l), out.1.max(l));
                }
            }
        }
        out
    }

    #[test]
    fn dense_point_counts_are_spread_evenly() {
        // 5,000 points per outline is far beyond what the tolerance needs on an icon: the
        // extra points go to the longest intervals, so no two consecutive samples end up a
        // hair apart (they were 1e-8 of the outline apart next to chords of 0.6 when the
        // rounding noise of straight runs still ordered the splits).
        let star = include_str!("../../tests/fixtures/svg/star-fill.svg");
        for n in [2000, 5000] {
            let o = SampleOptions {
                points: Some(n),
                ..SampleOptions::default()
            };
            let parts = pairs(HEART, star, &o);
            let (sa, sb): (Vec<Region>, Vec<Region>) = parts.into_iter().unzip();
            for side in [&sa, &sb] {
                assert_eq!(side[0].outer.len(), n);
                let (lo, hi) = spacing(side);
                assert!(hi < 4.0 * lo, "{n} points: spacing {lo} .. {hi}");
            }
        }
        // The tolerance's own count is unchanged by the floor: every chord within tolerance.
        let shape = read_shape(HEART, None, DEFAULT_CORNER_ANGLE).expect("heart");
        let o = SampleOptions::default();
        let parts = pairs(HEART, star, &o);
        let sa: Vec<Region> = parts.into_iter().map(|p| p.0).collect();
        check_close(&shape, &sa, o.tolerance * shape.diagonal());
    }
}
