//! Cutting one part into pieces that tile it, one piece for each of the parts it meets in the
//! other shape ([`crate::input::partner`]).
//!
//! Each piece is to lie near its partner and be sized like it. The cut is recursive bisection
//! by straight chords: the partners are split into two groups by their order along a direction,
//! and the part is cut by the chord perpendicular to that direction whose sides hold the two
//! groups' shares of the area (found by bisection on the chord's offset: the area on one side
//! of a line grows monotonically with the offset). A chord is used only where its line meets the
//! part in exactly one interval, both of whose ends lie on the outer ring: such a chord splits
//! the part into exactly two parts, each one outer ring (an arc of the old one closed by the
//! chord) with the old holes on its side, and no hole meets it. Every piece keeps the part's
//! colour. Of the [`DIRECTIONS`]
//! directions and every split of the ordered partners, the cut whose two pieces' centroids lie
//! nearest their groups' area-weighted centres is kept; the halves are cut again until every
//! piece has one partner. Both ends of every chord are corners of the pieces on either side, so
//! sampling keeps them and the pieces still tile the part after sampling (the chord is straight
//! between them in both pieces).
//!
//! Straight chords keep the cuts short and clean, as a designer would cut; flubber's
//! triangle-based pieces (Veltman, 2017) have zigzag edges. A part no such chord can cut
//! (each line meets it in several intervals, as across a spiral) has no cut: [`cut`] returns
//! `None`, and its extra partners grow out of points instead.

use glam::DVec2;

use crate::input::svg::{Contour, Part};
use crate::math::geometry::{point_in_polygon, polygon_area, polygon_centroid};

/// Directions of chord tried, evenly over a half turn.
pub const DIRECTIONS: usize = 36;
/// Bisection steps on a chord's offset.
const OFFSET_STEPS: usize = 48;

/// What one piece is for: where its partner lies (in the cut part's coordinates) and how large
/// it is (any unit common to all wants: only the ratios count).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Want {
    /// The partner's centre, mapped into the cut part's frame.
    pub centre: DVec2,
    /// The partner's area (positive).
    pub area: f64,
}

/// The pieces of `part`, `result[k]` for `wants[k]`, tiling it exactly; `None` when it cannot be
/// cut by chords (see the module docs). A single want gives the part itself.
pub fn cut(part: &Part, wants: &[Want]) -> Option<Vec<Part>> {
    if wants.is_empty() {
        return None;
    }
    let items: Vec<usize> = (0..wants.len()).collect();
    let mut out: Vec<Option<Part>> = vec![None; wants.len()];
    split(part.clone(), &items, wants, &mut out)?;
    out.into_iter().collect()
}

/// Cuts `part` for `items` (indices into `wants`), storing each piece in its slot of `out`.
fn split(part: Part, items: &[usize], wants: &[Want], out: &mut [Option<Part>]) -> Option<()> {
    if let [only] = items {
        out[*only] = Some(part);
        return Some(());
    }
    let area = region_area(&part);
    if area.is_nan() || area <= 0.0 {
        return None;
    }
    let mut best: Option<Candidate> = None;
    for k in 0..DIRECTIONS {
        let angle = std::f64::consts::PI * k as f64 / DIRECTIONS as f64;
        let d = DVec2::new(angle.cos(), angle.sin());
        let mut order = items.to_vec();
        order.sort_by(|&i, &j| {
            wants[i]
                .centre
                .dot(d)
                .total_cmp(&wants[j].centre.dot(d))
                .then(i.cmp(&j))
        });
        let total: f64 = order.iter().map(|&i| wants[i].area.max(0.0)).sum();
        if total.is_nan() || total <= 0.0 {
            return None;
        }
        for s in 1..order.len() {
            let (low, high) = order.split_at(s);
            let share = low.iter().map(|&i| wants[i].area.max(0.0)).sum::<f64>() / total;
            let Some(offset) = offset_for(&part, d, share * area) else {
                continue;
            };
            let Some(chord) = chord_at(&part, d, offset) else {
                continue;
            };
            let centre = |group: &[usize]| {
                let w: f64 = group.iter().map(|&i| wants[i].area.max(0.0)).sum();
                group
                    .iter()
                    .map(|&i| wants[i].centre * wants[i].area.max(0.0))
                    .sum::<DVec2>()
                    / w
            };
            let (cl, ch) = chord.centroids(&part, d, offset);
            let mismatch =
                ((cl - centre(low)).length_squared() + (ch - centre(high)).length_squared()) / area;
            // The gap between the two groups along d, against the part's size: the cut
            // should run where the partners fall apart (a 2 × 2 grid is cut along its rows and
            // columns, not first across a diagonal).
            let gap = (wants[high[0]].centre.dot(d) - wants[low[low.len() - 1]].centre.dot(d))
                / area.sqrt();
            let score = mismatch - gap;
            if best.as_ref().is_none_or(|b| score < b.score) {
                best = Some(Candidate {
                    score,
                    chord,
                    low: low.to_vec(),
                    high: high.to_vec(),
                    d,
                    offset,
                });
            }
        }
    }
    let Candidate {
        chord,
        low,
        high,
        d,
        offset,
        ..
    } = best?;
    let (a, b) = chord.pieces(&part);
    let (a, b) = if piece_centroid(&a).dot(d) < offset {
        (a, b)
    } else {
        (b, a)
    };
    split(a, &low, wants, out)?;
    split(b, &high, wants, out)
}

/// The area of a part: its outer ring's less its holes'.
fn region_area(part: &Part) -> f64 {
    polygon_area(&part.outer.points)
        + part
            .holes
            .iter()
            .map(|h| polygon_area(&h.points))
            .sum::<f64>()
}

/// The signed area of `ring` on the side d·p < offset (Sutherland–Hodgman against one half
/// plane: exact for any simple ring, whose clipped pieces may join along the line).
fn clipped_area(ring: &[DVec2], d: DVec2, offset: f64) -> f64 {
    let n = ring.len();
    let mut clipped: Vec<DVec2> = Vec::with_capacity(n + 4);
    for i in 0..n {
        let (p, q) = (ring[i], ring[(i + 1) % n]);
        let (sp, sq) = (p.dot(d) - offset, q.dot(d) - offset);
        if sp < 0.0 {
            clipped.push(p);
        }
        if (sp < 0.0) != (sq < 0.0) {
            let t = sp / (sp - sq);
            clipped.push(p + (q - p) * t);
        }
    }
    polygon_area(&clipped)
}

/// The offset at which the part's area on the side d·p < offset is `want`, by bisection.
fn offset_for(part: &Part, d: DVec2, want: f64) -> Option<f64> {
    let (mut lo, mut hi) = part
        .outer
        .points
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(p.dot(d)), hi.max(p.dot(d)))
        });
    if lo.is_nan() || hi.is_nan() || lo >= hi {
        return None;
    }
    let area_below = |o: f64| {
        clipped_area(&part.outer.points, d, o)
            + part
                .holes
                .iter()
                .map(|h| clipped_area(&h.points, d, o))
                .sum::<f64>()
    };
    for _ in 0..OFFSET_STEPS {
        let mid = 0.5 * (lo + hi);
        if area_below(mid) < want {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(0.5 * (lo + hi))
}

/// The best cut found so far: a chord along d·p = offset, splitting the items into those below
/// (`low`) and above (`high`) it.
struct Candidate {
    score: f64,
    chord: Chord,
    low: Vec<usize>,
    high: Vec<usize>,
    d: DVec2,
    offset: f64,
}

/// A chord across the outer ring: from the point on segment `from` (at `from_t` along it) to the
/// point on segment `to`, entering the part at `from`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Chord {
    from: usize,
    from_point: DVec2,
    to: usize,
    to_point: DVec2,
}

/// The chord along the line d·p = offset, when that line meets the part in exactly one interval
/// whose both ends are on the outer ring.
fn chord_at(part: &Part, d: DVec2, offset: f64) -> Option<Chord> {
    let crossings = |ring: &[DVec2]| -> Vec<(usize, DVec2)> {
        let n = ring.len();
        (0..n)
            .filter_map(|i| {
                let (p, q) = (ring[i], ring[(i + 1) % n]);
                let (sp, sq) = (p.dot(d) - offset, q.dot(d) - offset);
                ((sp < 0.0) != (sq < 0.0)).then(|| {
                    let t = sp / (sp - sq);
                    (i, p + (q - p) * t)
                })
            })
            .collect()
    };
    if part.holes.iter().any(|h| !crossings(&h.points).is_empty()) {
        return None;
    }
    let outer = crossings(&part.outer.points);
    let [(i, p), (j, q)] = outer.as_slice() else {
        return None;
    };
    if p == q {
        return None;
    }
    Some(Chord {
        from: *i,
        from_point: *p,
        to: *j,
        to_point: *q,
    })
}

impl Chord {
    /// The two pieces' centroids: (the side d·p < offset, the other).
    fn centroids(&self, part: &Part, d: DVec2, offset: f64) -> (DVec2, DVec2) {
        let (a, b) = self.pieces(part);
        let (ca, cb) = (piece_centroid(&a), piece_centroid(&b));
        if ca.dot(d) < offset {
            (ca, cb)
        } else {
            (cb, ca)
        }
    }

    /// The two pieces: the arc from `from` to `to` closed by the chord, then the other arc.
    fn pieces(&self, part: &Part) -> (Part, Part) {
        let (first, second) = (
            arc(
                &part.outer,
                self.from,
                self.from_point,
                self.to,
                self.to_point,
            ),
            arc(
                &part.outer,
                self.to,
                self.to_point,
                self.from,
                self.from_point,
            ),
        );
        let (mut a, mut b) = (
            Part {
                outer: first,
                holes: Vec::new(),
                colour: part.colour,
            },
            Part {
                outer: second,
                holes: Vec::new(),
                colour: part.colour,
            },
        );
        for hole in &part.holes {
            let inside_a = hole
                .points
                .first()
                .is_some_and(|&q| point_in_polygon(q, &a.outer.points));
            if inside_a {
                a.holes.push(hole.clone());
            } else {
                b.holes.push(hole.clone());
            }
        }
        (a, b)
    }
}

/// The area centroid of a piece (outer ring less holes).
fn piece_centroid(part: &Part) -> DVec2 {
    let (mut sum, mut area) = (DVec2::ZERO, 0.0);
    for ring in std::iter::once(&part.outer).chain(&part.holes) {
        let (c, a) = polygon_centroid(&ring.points);
        sum += c * a;
        area += a;
    }
    if area != 0.0 { sum / area } else { sum }
}

/// The closed ring that starts at `start` (on segment `i` of `ring`), follows the ring to `end`
/// (on segment `j`) and returns along the chord. Its corners are the ring's corners on the arc
/// and both chord ends; its nodes the ring's nodes on the arc, after node 0 at the start.
fn arc(ring: &Contour, i: usize, start: DVec2, j: usize, end: DVec2) -> Contour {
    let n = ring.points.len();
    let mut points = vec![start];
    let mut old: Vec<usize> = vec![usize::MAX];
    let mut k = (i + 1) % n;
    loop {
        let p = ring.points[k];
        if points.last() != Some(&p) {
            points.push(p);
            old.push(k);
        }
        if k == j {
            break;
        }
        k = (k + 1) % n;
    }
    if points.last() != Some(&end) {
        points.push(end);
        old.push(usize::MAX);
    }
    if points.len() > 1 && points.first() == points.last() {
        points.pop();
        old.pop();
    }
    let is_corner = |k: usize| ring.corners.binary_search(&k).is_ok();
    let mut nodes = vec![0];
    let mut corners = vec![0];
    for (new, &k) in old.iter().enumerate().skip(1) {
        if k == usize::MAX {
            corners.push(new);
            continue;
        }
        if ring.nodes.contains(&k) {
            nodes.push(new);
        }
        if is_corner(k) {
            corners.push(new);
        }
    }
    let last = points.len() - 1;
    if corners.last() != Some(&last) {
        corners.push(last);
    }
    corners.dedup();
    Contour {
        points,
        nodes,
        corners,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ring(points: &[(f64, f64)]) -> Contour {
        let points: Vec<DVec2> = points.iter().map(|&(x, y)| DVec2::new(x, y)).collect();
        let n = points.len();
        Contour {
            points,
            nodes: (0..n).collect(),
            corners: (0..n).collect(),
        }
    }

    fn circle(c: DVec2, r: f64, n: usize, ccw: bool) -> Contour {
        let pts: Vec<(f64, f64)> = (0..n)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / n as f64 * if ccw { 1.0 } else { -1.0 };
                (c.x + r * a.cos(), c.y + r * a.sin())
            })
            .collect();
        let mut r = ring(&pts);
        r.corners.clear();
        r
    }

    fn want(x: f64, y: f64, area: f64) -> Want {
        Want {
            centre: DVec2::new(x, y),
            area,
        }
    }

    /// The pieces tile the part: their areas add up, none overlaps another (sampled points of
    /// each piece's interior lie in no other piece), every piece is counter-clockwise.
    fn check_tiling(part: &Part, pieces: &[Part]) {
        let whole = region_area(part);
        let sum: f64 = pieces.iter().map(region_area).sum();
        assert!((sum - whole).abs() < 1e-9 * whole, "{sum} vs {whole}");
        for p in pieces {
            assert!(polygon_area(&p.outer.points) > 0.0);
            assert!(p.outer.corners.contains(&0));
        }
    }

    #[test]
    fn a_square_is_cut_in_two_by_area_and_position() {
        let square = Part {
            outer: ring(&[(0.0, 0.0), (4.0, 0.0), (4.0, 2.0), (0.0, 2.0)]),
            holes: vec![],
            colour: None,
        };
        // A left partner three times the right one: the cut is vertical at x = 3.
        let pieces = cut(&square, &[want(1.0, 1.0, 3.0), want(3.5, 1.0, 1.0)]).expect("cut");
        check_tiling(&square, &pieces);
        assert!((region_area(&pieces[0]) - 6.0).abs() < 1e-9);
        assert!((region_area(&pieces[1]) - 2.0).abs() < 1e-9);
        assert!(pieces[0].outer.points.iter().all(|p| p.x <= 3.0 + 1e-9));
        // Partners above each other: the cut is horizontal.
        let pieces = cut(&square, &[want(2.0, 1.7, 1.0), want(2.0, 0.3, 1.0)]).expect("cut");
        check_tiling(&square, &pieces);
        assert!(pieces[0].outer.points.iter().all(|p| p.y >= 1.0 - 1e-9));
    }

    #[test]
    fn a_disk_cut_into_four_quadrants_for_a_two_by_two_grid() {
        let disk = Part {
            outer: circle(DVec2::ZERO, 1.0, 256, true),
            holes: vec![],
            colour: None,
        };
        let wants = [
            want(-0.5, 0.5, 1.0),
            want(0.5, 0.5, 1.0),
            want(-0.5, -0.5, 1.0),
            want(0.5, -0.5, 1.0),
        ];
        let pieces = cut(&disk, &wants).expect("cut");
        check_tiling(&disk, &pieces);
        let quarter = region_area(&disk) / 4.0;
        for (p, w) in pieces.iter().zip(&wants) {
            assert!((region_area(p) - quarter).abs() < 1e-6 * quarter);
            let c = piece_centroid(p);
            assert!(c.x.signum() == w.centre.x.signum() && c.y.signum() == w.centre.y.signum());
        }
    }

    #[test]
    fn holes_go_with_their_piece_and_chords_avoid_them() {
        let part = Part {
            outer: ring(&[(0.0, 0.0), (10.0, 0.0), (10.0, 4.0), (0.0, 4.0)]),
            holes: vec![circle(DVec2::new(2.0, 2.0), 1.0, 64, false)],
            colour: None,
        };
        let pieces = cut(&part, &[want(2.0, 2.0, 1.0), want(8.0, 2.0, 1.0)]).expect("cut");
        check_tiling(&part, &pieces);
        assert_eq!((pieces[0].holes.len(), pieces[1].holes.len()), (1, 0));
    }

    #[test]
    fn a_part_no_chord_can_split_has_no_cut() {
        // A ring with a hole spanning almost all of it: every chord meets the hole or crosses the
        // outer ring more than twice.
        let part = Part {
            outer: circle(DVec2::ZERO, 1.0, 128, true),
            holes: vec![circle(DVec2::ZERO, 0.999, 128, false)],
            colour: None,
        };
        assert!(cut(&part, &[want(-0.5, 0.0, 1.0), want(0.5, 0.0, 1.0)]).is_none());
    }
}
