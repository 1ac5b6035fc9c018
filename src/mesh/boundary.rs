//! The outline of a plane mesh: its boundary edges chained into closed loops and grouped into
//! parts (an outer loop with its holes), found once on the source and then drawn at any frame.
//!
//! Vector outputs (SVG frames, `paths.json`, the animated SVG, the HTML viewer) draw a frame as
//! its outline filled with the non-zero rule rather than as its triangles: one short path per
//! part that a browser or a script can restyle and animate. Every loop is oriented with the mesh
//! to its left in the source (outer loops counter-clockwise, holes clockwise, whatever the
//! winding of the input's triangles), so the non-zero fill of the loops is the union of the
//! triangles for as long as the mesh does not fold over itself.

use glam::DVec2;

use crate::math::geometry::polygon_area;
use crate::mesh::pair::Triangle;
use crate::mesh::topology::vertex_components;

/// One connected piece of a plane mesh's outline: its outer loop first, then its holes.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct BoundaryPart {
    /// Closed loops of vertex indices (the last vertex joins the first): the outer loop
    /// (counter-clockwise in the source), then the holes (clockwise), each hole in order of its
    /// smallest vertex.
    pub loops: Vec<Vec<usize>>,
}

/// The outline of a plane mesh: one [`BoundaryPart`] per connected component that has a
/// boundary, in order of the components' smallest vertex.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Boundary {
    /// The parts, each an outer loop with its holes.
    pub parts: Vec<BoundaryPart>,
}

impl Boundary {
    /// The outline of `triangles`, oriented and grouped on `source` (the positions the
    /// triangles are valid in: a pair's source shape).
    ///
    /// Boundary edges (those of exactly one triangle) are directed so that their triangle lies
    /// to the left in `source`, then chained: at a vertex where the outline touches itself
    /// (two loops meeting at one vertex), the loop goes on along the outgoing edge to the
    /// smallest vertex. How such loops are split does not change their non-zero fill, which
    /// counts edges, not loops. In each part the loop enclosing the largest area in `source`
    /// is the outer loop.
    pub fn of(source: &[DVec2], triangles: &[Triangle]) -> Boundary {
        // Every triangle edge, undirected, with the directed form that has its triangle on the
        // left; an edge of exactly one triangle is a boundary edge.
        let mut edges: Vec<([usize; 2], [usize; 2])> = Vec::with_capacity(3 * triangles.len());
        for t in triangles {
            let [a, b, c] = *t;
            let positive = match (source.get(a), source.get(b), source.get(c)) {
                (Some(&pa), Some(&pb), Some(&pc)) => (pb - pa).perp_dot(pc - pa) >= 0.0,
                _ => true,
            };
            for [u, v] in [[a, b], [b, c], [c, a]] {
                let directed = if positive { [u, v] } else { [v, u] };
                edges.push(([u.min(v), u.max(v)], directed));
            }
        }
        edges.sort_unstable();
        let mut outgoing: Vec<[usize; 2]> = edges
            .chunk_by(|x, y| x.0 == y.0)
            .filter(|run| run.len() == 1)
            .map(|run| run[0].1)
            .collect();
        // Directed edges sorted by (from, to): the outgoing edges of a vertex are one run.
        outgoing.sort_unstable();
        let mut used = vec![false; outgoing.len()];
        let first_from = |v: usize| outgoing.partition_point(|e| e[0] < v);
        let mut loops: Vec<Vec<usize>> = Vec::new();
        for start in 0..outgoing.len() {
            if used[start] {
                continue;
            }
            used[start] = true;
            let origin = outgoing[start][0];
            let mut ring = vec![origin];
            let mut at = outgoing[start][1];
            while at != origin {
                ring.push(at);
                // The first unused edge leaving `at`; an open chain (an inconsistent mesh)
                // ends the loop where it stops.
                let mut k = first_from(at);
                while k < outgoing.len() && outgoing[k][0] == at && used[k] {
                    k += 1;
                }
                if k == outgoing.len() || outgoing[k][0] != at {
                    break;
                }
                used[k] = true;
                at = outgoing[k][1];
            }
            if ring.len() >= 3 {
                loops.push(ring);
            }
        }
        let component = vertex_components(source.len(), triangles);
        let area = |ring: &[usize]| {
            let points: Vec<DVec2> = ring
                .iter()
                .map(|&i| source.get(i).copied().unwrap_or(DVec2::ZERO))
                .collect();
            polygon_area(&points)
        };
        let mut by_part: Vec<(usize, f64, Vec<usize>)> = loops
            .into_iter()
            .map(|ring| {
                let part = component.get(ring[0]).copied().unwrap_or(usize::MAX);
                (part, area(&ring), ring)
            })
            .collect();
        // Per part: the largest enclosed area first (the outer loop), then holes by their
        // smallest vertex (each loop starts at its smallest vertex, see above).
        by_part.sort_by(|a, b| {
            a.0.cmp(&b.0)
                .then(b.1.abs().total_cmp(&a.1.abs()))
                .then(a.2[0].cmp(&b.2[0]))
        });
        let mut parts: Vec<BoundaryPart> = Vec::new();
        let mut last = None;
        for (i, (part, _, ring)) in by_part.into_iter().enumerate() {
            if last != Some(part) || i == 0 {
                parts.push(BoundaryPart { loops: Vec::new() });
                last = Some(part);
            }
            if let Some(p) = parts.last_mut() {
                p.loops.push(ring);
            }
        }
        // Holes after the outer loop in order of their smallest vertex.
        for p in &mut parts {
            if p.loops.len() > 2 {
                p.loops[1..].sort_by_key(|l| l[0]);
            }
        }
        Boundary { parts }
    }

    /// Every loop of every part, in order.
    pub fn loops(&self) -> impl Iterator<Item = &[usize]> {
        self.parts
            .iter()
            .flat_map(|p| p.loops.iter().map(Vec::as_slice))
    }

    /// How many vertices all loops hold together.
    pub fn len(&self) -> usize {
        self.loops().map(<[usize]>::len).sum()
    }

    /// True when the mesh has no boundary (no triangles).
    pub fn is_empty(&self) -> bool {
        self.parts.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A square ring: outer square 0..4 (side 3), inner square 4..8 (side 1), 8 triangles.
    fn ring() -> (Vec<DVec2>, Vec<Triangle>) {
        let v = [
            (0.0, 0.0),
            (3.0, 0.0),
            (3.0, 3.0),
            (0.0, 3.0),
            (1.0, 1.0),
            (2.0, 1.0),
            (2.0, 2.0),
            (1.0, 2.0),
        ]
        .map(|(x, y)| DVec2::new(x, y))
        .to_vec();
        let mut t = Vec::new();
        for i in 0..4 {
            let j = (i + 1) % 4;
            t.push([i, j, 4 + j]);
            t.push([i, 4 + j, 4 + i]);
        }
        (v, t)
    }

    /// Signed area of a loop at `points`.
    fn area(points: &[DVec2], ring: &[usize]) -> f64 {
        polygon_area(&ring.iter().map(|&i| points[i]).collect::<Vec<_>>())
    }

    #[test]
    fn a_ring_has_an_outer_loop_and_a_hole_with_opposite_windings() {
        let (v, t) = ring();
        let b = Boundary::of(&v, &t);
        assert_eq!(b.parts.len(), 1);
        let loops = &b.parts[0].loops;
        assert_eq!(loops.len(), 2);
        // Independent check: the enclosed areas are the squares' (9 and 1), outer ccw.
        assert!((area(&v, &loops[0]) - 9.0).abs() < 1e-12);
        assert!((area(&v, &loops[1]) + 1.0).abs() < 1e-12);
        assert_eq!(b.len(), 8);
        // The signed areas of the loops sum to the mesh's area whatever the winding of the
        // input triangles.
        let flipped: Vec<Triangle> = t.iter().map(|&[a, b, c]| [a, c, b]).collect();
        let f = Boundary::of(&v, &flipped);
        assert_eq!(f, b);
    }

    #[test]
    fn two_pieces_make_two_parts_in_vertex_order() {
        let (mut v, mut t) = ring();
        // A separate triangle with vertices 8, 9, 10, wound clockwise.
        v.extend([
            DVec2::new(5.0, 0.0),
            DVec2::new(5.0, 1.0),
            DVec2::new(6.0, 0.0),
        ]);
        t.insert(0, [8, 9, 10]);
        let b = Boundary::of(&v, &t);
        assert_eq!(b.parts.len(), 2);
        assert_eq!(b.parts[0].loops.len(), 2);
        assert_eq!(b.parts[1].loops, vec![vec![8, 10, 9]]);
        assert!(area(&v, &b.parts[1].loops[0]) > 0.0);
    }

    #[test]
    fn loops_touching_at_a_vertex_keep_the_fill() {
        // Two triangles sharing only vertex 0 (a bow tie): one part, the fill of its loops is
        // the sum of the two triangles' areas.
        let v = [
            (0.0, 0.0),
            (1.0, 0.0),
            (1.0, 1.0),
            (-1.0, 0.0),
            (-1.0, -1.0),
        ]
        .map(|(x, y)| DVec2::new(x, y))
        .to_vec();
        let t = vec![[0, 1, 2], [0, 3, 4]];
        let b = Boundary::of(&v, &t);
        assert_eq!(b.parts.len(), 1);
        let total: f64 = b.loops().map(|l| area(&v, l)).sum();
        assert!((total - 1.0).abs() < 1e-12, "{total}");
        assert_eq!(b.len(), 6);
        assert!(Boundary::of(&v, &[]).is_empty());
    }
}
