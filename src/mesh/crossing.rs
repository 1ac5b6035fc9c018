//! Self-crossing outlines: whether a frame's boundary edges meet anywhere but at the vertices
//! they share — an outline that passes through itself, which no triangle's orientation need
//! show (two arms of a bent bar can sweep through each other with every triangle positive).
//!
//! Two edges *cross* when they have no vertex in common and their closed segments meet
//! (touching counts). Edges with a common vertex are never compared: they always meet there.
//!
//! The test uses a uniform grid whose cell is the mean boundary-edge length: each edge is cut
//! into pieces no longer than a cell, each piece enters the cells its (slightly padded) box
//! covers, the (cell, edge) entries are sorted, and only edges sharing a cell are compared.
//! Two meeting segments share the cell of their meeting point, so nothing is missed. The
//! pieces number at most 2b for b edges, so the cost is O(b log b) for the sort plus the pairs
//! within cells — O(b) while the outline does not pile up in a few cells.

use glam::DVec2;

use crate::math::geometry::segments_meet;
use crate::mesh::pair::Triangle;
use crate::mesh::topology::boundary_edges;

/// True when two of `edges` (pairs of indices into `points`) without a common vertex meet.
/// A frame with a non-finite boundary point, or whose outline length overflows, is not judged
/// (false).
pub fn outline_crosses(points: &[DVec2], edges: &[[usize; 2]]) -> bool {
    if edges.len() < 2 {
        return false;
    }
    let segment = |e: [usize; 2]| (points[e[0]], points[e[1]]);
    if edges.iter().any(|&e| {
        let (a, b) = segment(e);
        !(a.is_finite() && b.is_finite())
    }) {
        return false;
    }
    let total: f64 = edges
        .iter()
        .map(|&e| {
            let (a, b) = segment(e);
            (b - a).length()
        })
        .sum();
    if !total.is_finite() {
        return false;
    }
    let mean = total / edges.len() as f64;
    // All-coincident points still meet: any positive cell puts them together.
    let h = if mean > 0.0 && mean.is_finite() {
        mean
    } else {
        1.0
    };
    let origin = edges
        .iter()
        .flat_map(|&e| e.map(|i| points[i]))
        .fold(DVec2::splat(f64::INFINITY), DVec2::min);
    let pad = 1e-9 * h;
    let cell = |v: f64, o: f64| ((v - o) / h).floor() as i64;
    let mut entries: Vec<(i64, i64, u32)> = Vec::with_capacity(4 * edges.len());
    for (k, &e) in edges.iter().enumerate() {
        let (a, b) = segment(e);
        let pieces = ((b - a).length() / h).ceil().max(1.0) as usize;
        for j in 0..pieces {
            let p = a + (b - a) * (j as f64 / pieces as f64);
            let q = a + (b - a) * ((j + 1) as f64 / pieces as f64);
            let (lo, hi) = (p.min(q) - pad, p.max(q) + pad);
            for cx in cell(lo.x, origin.x)..=cell(hi.x, origin.x) {
                for cy in cell(lo.y, origin.y)..=cell(hi.y, origin.y) {
                    entries.push((cx, cy, k as u32));
                }
            }
        }
    }
    entries.sort_unstable();
    entries.dedup();
    entries
        .chunk_by(|x, y| (x.0, x.1) == (y.0, y.1))
        .any(|run| {
            run.iter().enumerate().any(|(i, &(_, _, e))| {
                let e = edges[e as usize];
                run[i + 1..].iter().any(|&(_, _, f)| {
                    let f = edges[f as usize];
                    let shared = e.iter().any(|v| f.contains(v));
                    !shared && {
                        let ((a, b), (c, d)) = (segment(e), segment(f));
                        segments_meet(a, b, c, d)
                    }
                })
            })
        })
}

/// How many of `frames` (vertex lists over the mesh of `triangles`) have an outline that
/// crosses itself ([`outline_crosses`] on the mesh's boundary edges).
pub fn crossing_frames<'a>(
    triangles: &[Triangle],
    frames: impl IntoIterator<Item = &'a [DVec2]>,
) -> usize {
    let edges = boundary_edges(triangles);
    frames
        .into_iter()
        .filter(|v| outline_crosses(v, &edges))
        .count()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The edges of a closed ring of `n` points.
    fn ring(n: usize) -> Vec<[usize; 2]> {
        (0..n).map(|i| [i, (i + 1) % n]).collect()
    }

    /// Every pair, compared directly.
    fn brute_force(points: &[DVec2], edges: &[[usize; 2]]) -> bool {
        (0..edges.len()).any(|i| {
            (i + 1..edges.len()).any(|j| {
                let (e, f) = (edges[i], edges[j]);
                !e.iter().any(|v| f.contains(v))
                    && segments_meet(points[e[0]], points[e[1]], points[f[0]], points[f[1]])
            })
        })
    }

    #[test]
    fn a_square_does_not_cross_and_a_bow_tie_does() {
        let square = [DVec2::ZERO, DVec2::X, DVec2::ONE, DVec2::Y];
        assert!(!outline_crosses(&square, &ring(4)));
        let bow_tie = [DVec2::ZERO, DVec2::X, DVec2::Y, DVec2::ONE];
        assert!(outline_crosses(&bow_tie, &ring(4)));
    }

    #[test]
    fn touching_counts_and_shared_vertices_do_not() {
        // A vertex of the ring lies exactly on a non-adjacent edge.
        let pinched = [
            DVec2::new(0.0, 0.0),
            DVec2::new(2.0, 0.0),
            DVec2::new(2.0, 2.0),
            DVec2::new(1.0, 0.0),
            DVec2::new(0.0, 2.0),
        ];
        assert!(outline_crosses(&pinched, &ring(5)));
        // A fold back along the previous edge meets only that (adjacent) edge.
        let fold = [DVec2::ZERO, DVec2::X * 2.0, DVec2::X];
        assert!(!outline_crosses(&fold, &[[0, 1], [1, 2]]));
    }

    #[test]
    fn a_fine_circle_is_clean_and_one_dent_through_it_crosses() {
        let n = 4000;
        let mut circle: Vec<DVec2> = (0..n)
            .map(|i| {
                let a = std::f64::consts::TAU * i as f64 / n as f64;
                DVec2::new(a.cos(), a.sin())
            })
            .collect();
        assert!(!outline_crosses(&circle, &ring(n)));
        // Pull one vertex across to the far side: its two edges cross the opposite arc.
        circle[0] = DVec2::new(-1.5, 0.001);
        assert!(outline_crosses(&circle, &ring(n)));
    }

    #[test]
    fn agrees_with_every_pair_compared_on_random_rings() {
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let (mut crossing, mut clean) = (0, 0);
        for trial in 0..400 {
            let n = 5 + trial % 20;
            // A star-shaped ring with noisy radii: clean at small noise, crossing at large.
            let noise = if trial % 2 == 0 { 0.2 } else { 2.5 };
            let points: Vec<DVec2> = (0..n)
                .map(|i| {
                    let a = std::f64::consts::TAU * (i as f64 + noise * (next() - 0.5)) / n as f64;
                    let r = 1.0 + noise * next();
                    DVec2::new(a.cos(), a.sin()) * r
                })
                .collect();
            let edges = ring(n);
            let want = brute_force(&points, &edges);
            assert_eq!(outline_crosses(&points, &edges), want, "trial {trial}");
            if want {
                crossing += 1;
            } else {
                clean += 1;
            }
        }
        assert!(
            crossing > 50 && clean > 50,
            "{crossing} crossing, {clean} clean"
        );
    }

    #[test]
    fn the_mesh_boundary_of_a_bar_is_clean_until_it_is_folded_over_itself() {
        let pair = crate::input::builtin::bent_bar(40, 180.0).expect("bar");
        let edges = boundary_edges(pair.triangles());
        assert!(!outline_crosses(pair.source(), &edges));
        assert!(!outline_crosses(pair.target(), &edges));
        // Fold the straight bar's right half (x > 5) back over its left half, a little up and
        // in: its end edge (x = 0.3, y from −0.5 to 1.5) crosses the left half's top edge.
        // (No affine map could do it: they keep a simple outline simple.)
        let squashed: Vec<DVec2> = pair
            .source()
            .iter()
            .map(|&p| {
                if p.x > 5.0 {
                    DVec2::new(10.3 - p.x, p.y + 0.5)
                } else {
                    p
                }
            })
            .collect();
        assert!(outline_crosses(&squashed, &edges));
        assert_eq!(
            crossing_frames(
                pair.triangles(),
                [pair.source(), squashed.as_slice(), pair.target()]
            ),
            1
        );
    }
}
