//! N SVG shapes matched through the first (the hub): one list of regions, each with a version in
//! every file, so that keys and blends of files of different topology share one mesh.
//!
//! Every file k ≥ 1 is matched against the first file's regions as a pair is
//! ([`crate::input::partner`]): a region meets a part of file k, a piece of one (the part is
//! cut, [`crate::input::cut`]), or a point there; a part of file k that several regions meet is
//! cut for them; a part of file k with no partner makes a new region, a point in every other
//! file. When one region meets several parts of file k, the region itself is cut, in the first
//! file and in every file matched before k (each version cut by the same wants, or, where a
//! version cannot be cut, its other pieces grow out of points), so that the regions always tile
//! every file. Holes go the same way per region: file k's holes are matched to the first file's
//! holes of the region; an unmatched hole of the first file closes into a point in file k, and
//! an unmatched hole of file k is a new hole, closing into a point in every other file (placed,
//! in the first file, where the file-k hole maps to through the outer rings' correspondence).
//!
//! Each pair (first file, file k) is then sampled jointly ([`crate::input::sample`]): every pair
//! has the same regions and rings in the same order, and the first file's samplings are merged
//! by the caller ([`crate::input::prepare::shapes_from_svgs`]).

use glam::DVec2;

use crate::input::correspond::{Placement, assign_partial};
use crate::input::cut::{Want, cut};
use crate::input::meshing::Region;
use crate::input::partner::{Unit, match_parts};
use crate::input::sample::{
    Clusters, HoleEnd, RingPair, SampleOptions, Sampled, ShapeError, UnitRings, cost_matrix,
    map_inside, part_costs, part_feature, place_hole, placement, point_copy, sample_units,
};
use crate::input::svg::{Contour, Part, Shape};
use crate::mesh::pair::Side;

/// What a region is in one file.
#[derive(Clone, Debug)]
enum Version {
    /// A whole part of the file.
    Whole(Part),
    /// A piece cut from a part of the file.
    Piece(Part),
    /// A scaled copy standing for a point: of the region's first-file version, or, for a region
    /// that is a point in the first file, of the one part it is elsewhere.
    Point(Part),
}

impl Version {
    /// The part (whole, piece or copy).
    fn part(&self) -> &Part {
        match self {
            Version::Whole(p) | Version::Piece(p) | Version::Point(p) => p,
        }
    }

    /// Whether it stands for a point.
    fn is_point(&self) -> bool {
        matches!(self, Version::Point(_))
    }
}

/// A region: its version in every file matched so far, in file order (never empty: a region is
/// made with its first file's version).
#[derive(Clone, Debug)]
struct HubRegion {
    versions: Vec<Version>,
}

impl HubRegion {
    /// The first file's version.
    fn first(&self) -> &Version {
        &self.versions[0]
    }
}

/// Why N shapes could not be matched: file `file`'s defect (or, for a defect of no one file,
/// the file whose pair with the first was being sampled).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{error}")]
pub struct SetError {
    /// The file at fault (index into the shapes given).
    pub file: usize,
    /// What is wrong.
    #[source]
    pub error: ShapeError,
}

/// The matched regions of N shapes.
#[derive(Clone, Debug, PartialEq)]
pub struct RegionSets {
    /// `shapes[k]`: file k's regions, region by region and ring by ring in one order for every
    /// file, point i of a ring corresponding to point i of that ring in every file.
    pub shapes: Vec<Vec<Region>>,
    /// `colours[r][k]`: the fill colour of region r's part in file k (`None` where it is a
    /// point there, or the file gives none).
    pub colours: Vec<Vec<Option<crate::mesh::colour::Colour>>>,
    /// True when every part and hole met exactly one partner in every file.
    pub one_to_one: bool,
}

/// Matches N ≥ 2 shapes (already read and fitted to the first) through the first and samples
/// each pair with it (see the module docs).
pub fn region_sets(shapes: &[Shape], options: &SampleOptions) -> Result<RegionSets, SetError> {
    let n = shapes.len();
    let at = |file: usize| move |error: ShapeError| SetError { file, error };
    options.validate().map_err(at(0))?;
    let placements: Vec<Placement> = shapes.iter().map(placement).collect();
    let mut regions: Vec<HubRegion> = shapes[0]
        .parts
        .iter()
        .map(|p| HubRegion {
            versions: vec![Version::Whole(p.clone())],
        })
        .collect();
    let mut one_to_one = true;
    for k in 1..n {
        match_file(
            &mut regions,
            shapes,
            &placements,
            options,
            k,
            &mut one_to_one,
        );
    }
    let holes = hole_slots(&regions, shapes, &placements, options, &mut one_to_one)?;
    let mut pairs = Vec::with_capacity(n - 1);
    for k in 1..n {
        let mut clusters = Clusters::default();
        let units: Vec<UnitRings> = regions
            .iter()
            .zip(&holes)
            .map(|(r, slots)| {
                let (v0, vk) = (r.first(), &r.versions[k]);
                UnitRings {
                    outer: [v0.part().outer.clone(), vk.part().outer.clone()],
                    fixed: v0.is_point() || vk.is_point(),
                    holes: slots.iter().map(|s| [s[0].clone(), s[k].clone()]).collect(),
                    cluster: [cluster_of(&mut clusters, v0), cluster_of(&mut clusters, vk)],
                }
            })
            .collect();
        let sampled = sample_units(
            &units,
            [&shapes[0], &shapes[k]],
            [&placements[0], &placements[k]],
            options,
        )
        .map_err(|e| {
            let file = if e.side() == Some(Side::Source) { 0 } else { k };
            SetError { file, error: e }
        })?;
        pairs.push(sampled);
    }
    let colours = regions
        .iter()
        .map(|r| {
            r.versions
                .iter()
                .map(|v| match v {
                    Version::Whole(p) | Version::Piece(p) => p.colour,
                    Version::Point(_) => None,
                })
                .collect()
        })
        .collect();
    Ok(RegionSets {
        shapes: merge(&pairs, n),
        colours,
        one_to_one,
    })
}

/// Samples of different pairs whose points lie closer than this (as a fraction of the ring's
/// perimeter) in any one file are one sample: far below the sampling tolerance, far above the
/// solvers' degenerate-triangle threshold.
const CLUSTER: f64 = 1e-4;

/// The N shapes from the N − 1 pairs sampled with the first, ring by ring ([`merge_ring`]).
fn merge(pairs: &[Sampled], n: usize) -> Vec<Vec<Region>> {
    let mut shapes: Vec<Vec<Region>> = vec![Vec::new(); n];
    let Some(first) = pairs.first() else {
        return shapes;
    };
    for r in 0..first.rings.len() {
        let count = first.rings[r].len();
        let mut merged: Vec<Vec<Vec<DVec2>>> = vec![Vec::with_capacity(count); n];
        for i in 0..count {
            let rings: Vec<&RingPair> = pairs.iter().map(|p| &p.rings[r][i]).collect();
            for (k, ring) in merge_ring(&rings).into_iter().enumerate() {
                merged[k].push(ring);
            }
        }
        for (k, mut rings) in merged.into_iter().enumerate() {
            let outer = rings.remove(0);
            shapes[k].push(Region {
                outer,
                holes: rings,
            });
        }
    }
    shapes
}

/// One ring of every file from its N − 1 ring pairs with the first file (`rings[j]`: with file
/// j + 1). The samples are the union of every pair's, by where they lie on the first file's
/// ring (one arc-length parameter for all pairs); samples of different pairs that would lie
/// within [`CLUSTER`] of each other in any file are one sample, at which each file keeps its own
/// sample where it has one (so its corners), the first file the one most pairs share. Every
/// other point of a file is the image, under its own pair's correspondence, of the first file's
/// point: on its own outline.
fn merge_ring(rings: &[&RingPair]) -> Vec<Vec<DVec2>> {
    let pairs = rings.len();
    let point = |f: usize, u: f64| -> DVec2 {
        if f == 0 {
            rings[0].at(u).0
        } else {
            rings[f - 1].at(u).1
        }
    };
    // Each file's perimeter, from its own sampled ring.
    let perimeter = |f: usize| -> f64 {
        let j = f.saturating_sub(1);
        let us = rings[j].params();
        (0..us.len())
            .map(|s| (point(f, us[(s + 1) % us.len()]) - point(f, us[s])).length())
            .sum()
    };
    let eps: Vec<f64> = (0..=pairs).map(|f| CLUSTER * perimeter(f)).collect();
    let close = |u: f64, v: f64| (0..=pairs).any(|f| (point(f, u) - point(f, v)).length() < eps[f]);
    let mut all: Vec<(f64, usize)> = rings
        .iter()
        .enumerate()
        .flat_map(|(j, rp)| rp.params().iter().map(move |&u| (u, j)))
        .collect();
    all.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
    // Clusters of samples: the first sample's fraction, and each pair's own sample in it.
    let mut clusters: Vec<(f64, Vec<Option<f64>>)> = Vec::new();
    for (u, j) in all {
        if let Some((first, own)) = clusters.last_mut()
            && own[j].is_none_or(|x| x == u)
            && (own.iter().flatten().any(|&x| x == u) || close(*first, u))
        {
            own[j] = Some(u);
            continue;
        }
        let mut own = vec![None; pairs];
        own[j] = Some(u);
        clusters.push((u, own));
    }
    // The ring is closed: the last cluster may join the first.
    if clusters.len() > 1 {
        let last = clusters.len() - 1;
        let joins = {
            let (a, b) = (&clusters[0], &clusters[last]);
            a.1.iter()
                .zip(&b.1)
                .all(|(x, y)| x.is_none() || y.is_none())
                && close(a.0, b.0)
        };
        if joins && let Some((_, own)) = clusters.pop() {
            for (j, u) in own.into_iter().enumerate() {
                if let Some(u) = u {
                    clusters[0].1[j] = Some(u);
                }
            }
        }
    }
    let mut out: Vec<Vec<DVec2>> = vec![Vec::with_capacity(clusters.len()); pairs + 1];
    for (first, own) in &clusters {
        // The first file's sample: the fraction most pairs share (a corner of the first file
        // is every pair's sample), the earliest pair's among equals.
        let count = |u: f64| own.iter().flatten().filter(|&&x| x == u).count();
        let shared = own
            .iter()
            .flatten()
            .copied()
            .fold(None, |best: Option<f64>, u| match best {
                Some(b) if count(b) >= count(u) => Some(b),
                _ => Some(u),
            })
            .unwrap_or(*first);
        out[0].push(point(0, shared));
        for j in 0..pairs {
            out[j + 1].push(point(j + 1, own[j].unwrap_or(shared)));
        }
    }
    out
}

/// The cluster of a region's version in one pair ([`Clusters`]).
fn cluster_of(clusters: &mut Clusters, v: &Version) -> usize {
    match v {
        Version::Whole(p) => clusters.whole(p),
        Version::Piece(_) | Version::Point(_) => clusters.own(),
    }
}

/// What a piece of `part` should be near and as large as: the partner's centroid and area.
fn want(part: &Part) -> Want {
    let (centre, area) = part_feature(part);
    Want { centre, area }
}

/// Matches file `k`'s parts against the regions that are real in the first file, giving every
/// region its version in file `k` (cutting regions or file `k`'s parts, adding regions for its
/// parts without a partner).
fn match_file(
    regions: &mut Vec<HubRegion>,
    shapes: &[Shape],
    placements: &[Placement],
    options: &SampleOptions,
    k: usize,
    one_to_one: &mut bool,
) {
    let real: Vec<usize> = (0..regions.len())
        .filter(|&r| !regions[r].first().is_point())
        .collect();
    let hub = Shape {
        parts: real
            .iter()
            .map(|&r| regions[r].first().part().clone())
            .collect(),
    };
    let target = &shapes[k];
    let size = target.diagonal();
    let costs = part_costs(&hub, target, &placements[0], &placements[k]);
    // Each region's version in file k, as the units give it.
    let mut now: Vec<Option<Version>> = vec![None; regions.len()];
    let mut grown: Vec<usize> = Vec::new(); // file k's parts that grow out of points
    let mut cuts: Vec<(usize, Vec<usize>)> = Vec::new(); // (region, file k's parts), done last
    for unit in match_parts(&costs) {
        *one_to_one &= matches!(unit, Unit::Pair { .. });
        match unit {
            Unit::Pair { source, target: j } => {
                now[real[source]] = Some(Version::Whole(target.parts[j].clone()));
            }
            Unit::Point {
                side: Side::Source,
                part,
            } => {
                let r = real[part];
                now[r] = Some(Version::Point(point_copy(regions[r].first().part(), size)));
            }
            Unit::Point {
                side: Side::Target,
                part,
            } => grown.push(part),
            Unit::Split {
                side: Side::Target,
                part,
                partners,
            } => {
                let whole = &target.parts[part];
                let wants: Vec<Want> = partners
                    .iter()
                    .map(|&i| want(regions[real[i]].first().part()))
                    .collect();
                let pieces = cut(whole, &wants);
                for (m, &i) in partners.iter().enumerate() {
                    let r = real[i];
                    now[r] = Some(match &pieces {
                        Some(pieces) => Version::Piece(pieces[m].clone()),
                        None if m == 0 => Version::Whole(whole.clone()),
                        // No cut serves it: the region shrinks into a point instead.
                        None => Version::Point(point_copy(regions[r].first().part(), size)),
                    });
                }
            }
            Unit::Split {
                side: Side::Source,
                part,
                partners,
            } => cuts.push((real[part], partners)),
        }
    }
    // Regions cut for several parts of file k are replaced by their pieces (from the last
    // region back, so that the indices of the others stay valid).
    cuts.sort_by_key(|c| std::cmp::Reverse(c.0));
    for (r, partners) in cuts {
        let wants: Vec<Want> = partners.iter().map(|&j| want(&target.parts[j])).collect();
        let Some(pieces) = cut(regions[r].first().part(), &wants) else {
            // The region cannot be cut: it meets its first partner whole, and the others grow
            // out of points.
            now[r] = Some(Version::Whole(target.parts[partners[0]].clone()));
            grown.extend(&partners[1..]);
            continue;
        };
        let old = &regions[r];
        let piece_wants: Vec<Want> = pieces.iter().map(want).collect();
        let (v0, a0) = (old.first().part(), part_feature(old.first().part()).1);
        // Each earlier file's version, cut for the first file's pieces as they lie in it: each
        // piece's centroid mapped through the outer rings' correspondence, its area in
        // proportion.
        let earlier: Vec<Vec<Version>> =
            old.versions[1..]
                .iter()
                .enumerate()
                .map(|(i, v)| match v {
                    Version::Point(_) => pieces
                        .iter()
                        .map(|p| Version::Point(point_copy(p, shapes[i + 1].diagonal())))
                        .collect(),
                    Version::Whole(p) | Version::Piece(p) => {
                        let j = i + 1;
                        let centres: Vec<DVec2> = piece_wants.iter().map(|w| w.centre).collect();
                        let mapped = map_inside(
                            &centres,
                            [&v0.outer, &p.outer],
                            [&shapes[0], &shapes[j]],
                            [&placements[0], &placements[j]],
                            options,
                        )
                        .unwrap_or_else(|_| vec![None; centres.len()]);
                        let ratio = part_feature(p).1 / a0.max(f64::MIN_POSITIVE);
                        let wants: Vec<Want> = piece_wants
                            .iter()
                            .zip(mapped)
                            .map(|(w, m)| Want {
                                centre: m.unwrap_or(w.centre),
                                area: w.area * ratio,
                            })
                            .collect();
                        match cut(p, &wants) {
                            Some(ps) => ps.into_iter().map(Version::Piece).collect(),
                            None => std::iter::once(v.clone())
                                .chain(pieces[1..].iter().map(|p| {
                                    Version::Point(point_copy(p, shapes[i + 1].diagonal()))
                                }))
                                .collect(),
                        }
                    }
                })
                .collect();
        let made: Vec<HubRegion> = pieces
            .iter()
            .enumerate()
            .map(|(m, piece)| {
                let versions = std::iter::once(Version::Piece(piece.clone()))
                    .chain(earlier.iter().map(|vs| vs[m].clone()))
                    .chain(std::iter::once(Version::Whole(
                        target.parts[partners[m]].clone(),
                    )))
                    .collect();
                HubRegion { versions }
            })
            .collect();
        let count = made.len();
        regions.splice(r..=r, made);
        now.splice(r..=r, std::iter::repeat_n(None, count));
    }
    // Every region not yet in file k: as the units said; a region that is a point in the first
    // file stays that same point.
    for (region, v) in regions.iter_mut().zip(now) {
        if region.versions.len() == k {
            let first = region.first();
            let v = v.unwrap_or_else(|| match first {
                Version::Point(_) => first.clone(),
                _ => Version::Point(point_copy(first.part(), size)),
            });
            region.versions.push(v);
        }
    }
    grown.sort_unstable();
    for j in grown {
        let part = &target.parts[j];
        // The same point in every other file (the files are in one frame).
        let mut versions = vec![Version::Point(point_copy(part, shapes[0].diagonal())); k];
        versions.push(Version::Whole(part.clone()));
        regions.push(HubRegion { versions });
    }
}

/// The hole ring slots of every region: `slots[r][s][k]` is slot s of region r in file k (see
/// the module docs), every file with the same slots in the same order.
fn hole_slots(
    regions: &[HubRegion],
    shapes: &[Shape],
    placements: &[Placement],
    options: &SampleOptions,
    one_to_one: &mut bool,
) -> Result<Vec<Vec<Vec<HoleEnd>>>, SetError> {
    let n = shapes.len();
    let copy = |c: &Contour| HoleEnd::Ring {
        contour: c.clone(),
        copy: true,
    };
    let mut all = Vec::with_capacity(regions.len());
    for region in regions {
        let first = region.first();
        let p0 = first.part();
        if first.is_point() {
            // A point in the first file: every version is the one part or a copy of it.
            let slots = (0..p0.holes.len())
                .map(|h| {
                    region
                        .versions
                        .iter()
                        .map(|v| {
                            let c = &v.part().holes[h];
                            if v.is_point() {
                                copy(c)
                            } else {
                                HoleEnd::ring(c)
                            }
                        })
                        .collect()
                })
                .collect();
            all.push(slots);
            continue;
        }
        let mut slots: Vec<Vec<HoleEnd>> = p0
            .holes
            .iter()
            .map(|h| {
                let mut s = vec![HoleEnd::Close; n];
                s[0] = HoleEnd::ring(h);
                s
            })
            .collect();
        let mut placed0: Vec<Vec<DVec2>> = Vec::new();
        for k in 1..n {
            let v = &region.versions[k];
            let pk = v.part();
            if v.is_point() {
                // A copy of the first file's version: its holes in order.
                for (h, c) in pk.holes.iter().enumerate() {
                    slots[h][k] = copy(c);
                }
                continue;
            }
            let hole_of = assign_partial(
                &cost_matrix(
                    &p0.holes.iter().collect::<Vec<_>>(),
                    &pk.holes.iter().collect::<Vec<_>>(),
                    &placements[0],
                    &placements[k],
                ),
                pk.holes.len(),
            );
            *one_to_one &= p0.holes.len() == pk.holes.len();
            let mut matched = vec![false; pk.holes.len()];
            for (h, g) in hole_of.iter().enumerate() {
                if let Some(g) = *g {
                    matched[g] = true;
                    slots[h][k] = HoleEnd::ring(&pk.holes[g]);
                }
            }
            for (g, hole) in pk.holes.iter().enumerate() {
                if matched[g] {
                    continue;
                }
                // A new hole: it closes into a point in the first file where it maps to.
                let tiny = place_hole(
                    hole,
                    [&p0.outer, &pk.outer],
                    p0,
                    &placed0,
                    [&shapes[0], &shapes[k]],
                    [&placements[0], &placements[k]],
                    options,
                )
                .map_err(|error| SetError { file: k, error })?;
                placed0.push(tiny.points.clone());
                let mut s = vec![HoleEnd::Close; n];
                s[0] = copy(&tiny);
                s[k] = HoleEnd::ring(hole);
                slots.push(s);
            }
        }
        all.push(slots);
    }
    Ok(all)
}
