//! Mesh topology: the edges of a triangulation, which of them lie on its boundary, which
//! triangles share an edge, and the mesh's connected components.

use crate::mesh::pair::Triangle;

/// All edges of `triangles` once each, as `[min, max]`, sorted.
pub fn unique_edges(triangles: &[Triangle]) -> Vec<[usize; 2]> {
    let mut edges = all_edges(triangles);
    edges.dedup();
    edges
}

/// The edges that belong to exactly one triangle (the mesh boundary), as `[min, max]`, sorted.
pub fn boundary_edges(triangles: &[Triangle]) -> Vec<[usize; 2]> {
    let edges = all_edges(triangles);
    edges
        .chunk_by(|a, b| a == b)
        .filter(|run| run.len() == 1)
        .map(|run| run[0])
        .collect()
}

/// Every triangle's three edges as `[min, max]`, sorted, with repeats.
///
/// A counting sort by the smaller end, then a sort of each end's few partners: the order of
/// a sort of the whole list, in time linear in the mesh.
fn all_edges(triangles: &[Triangle]) -> Vec<[usize; 2]> {
    let n = triangles.iter().flatten().max().map_or(0, |&v| v + 1);
    let ends = |t: &Triangle| {
        [[t[0], t[1]], [t[1], t[2]], [t[2], t[0]]].map(|[a, b]| [a.min(b), a.max(b)])
    };
    let mut start = vec![0usize; n + 1];
    for t in triangles {
        for [a, _] in ends(t) {
            start[a + 1] += 1;
        }
    }
    for a in 0..n {
        start[a + 1] += start[a];
    }
    let mut next = start.clone();
    let mut partners = vec![0usize; start[n]];
    for t in triangles {
        for [a, b] in ends(t) {
            partners[next[a]] = b;
            next[a] += 1;
        }
    }
    let mut edges = Vec::with_capacity(partners.len());
    for a in 0..n {
        let bucket = &mut partners[start[a]..start[a + 1]];
        bucket.sort_unstable();
        edges.extend(bucket.iter().map(|&b| [a, b]));
    }
    edges
}

/// The smallest edge (as `[low, high]`) shared by more than two triangles, with the indices of
/// the triangles holding it, in order; `None` for a mesh whose every edge is on at most two
/// triangles (a 2-manifold with boundary).
pub fn overfull_edge(triangles: &[Triangle]) -> Option<([usize; 2], Vec<usize>)> {
    let mut edges: Vec<([usize; 2], usize)> = triangles
        .iter()
        .enumerate()
        .flat_map(|(k, t)| [([t[0], t[1]], k), ([t[1], t[2]], k), ([t[2], t[0]], k)])
        .map(|(e, k)| ([e[0].min(e[1]), e[0].max(e[1])], k))
        .collect();
    edges.sort_unstable();
    edges
        .chunk_by(|a, b| a.0 == b.0)
        .find(|run| run.len() > 2)
        .map(|run| (run[0].0, run.iter().map(|&(_, k)| k).collect()))
}

/// For each triangle, the triangles that share an edge with it, in increasing index order.
pub fn triangle_neighbours(triangles: &[Triangle]) -> Vec<Vec<usize>> {
    edge_neighbours(triangles)
}

/// For each element (a triangle, a tetrahedron: N vertex indices), the elements sharing at
/// least one edge (two vertices) with it, in increasing index order.
pub fn edge_neighbours<const N: usize>(elements: &[[usize; N]]) -> Vec<Vec<usize>> {
    let mut sides: Vec<([usize; 2], usize)> = elements
        .iter()
        .enumerate()
        .flat_map(|(k, e)| {
            (0..N).flat_map(move |a| (a + 1..N).map(move |b| ([e[a].min(e[b]), e[a].max(e[b])], k)))
        })
        .collect();
    sides.sort_unstable();
    let mut neighbours = vec![Vec::new(); elements.len()];
    for run in sides.chunk_by(|a, b| a.0 == b.0) {
        for (i, &(_, a)) in run.iter().enumerate() {
            for &(_, b) in &run[i + 1..] {
                neighbours[a].push(b);
                neighbours[b].push(a);
            }
        }
    }
    for list in &mut neighbours {
        list.sort_unstable();
        list.dedup();
    }
    neighbours
}

/// The connected components of the mesh's vertices (joined through triangles): for each
/// vertex, the number of its component, components numbered by their lowest vertex.
pub fn vertex_components(vertex_count: usize, triangles: &[Triangle]) -> Vec<usize> {
    // Union-find, then renumber in order of first appearance.
    let mut parent: Vec<usize> = (0..vertex_count).collect();
    fn root(parent: &mut [usize], mut v: usize) -> usize {
        while parent[v] != v {
            parent[v] = parent[parent[v]];
            v = parent[v];
        }
        v
    }
    for t in triangles {
        for &other in &t[1..] {
            let (a, b) = (root(&mut parent, t[0]), root(&mut parent, other));
            if a != b {
                parent[a.max(b)] = a.min(b);
            }
        }
    }
    let mut number = vec![usize::MAX; vertex_count];
    let mut next = 0;
    (0..vertex_count)
        .map(|v| {
            let r = root(&mut parent, v);
            if number[r] == usize::MAX {
                number[r] = next;
                next += 1;
            }
            number[r]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edges_of_a_split_square() {
        let tris = [[0, 1, 2], [0, 2, 3]];
        assert_eq!(boundary_edges(&tris), vec![[0, 1], [0, 3], [1, 2], [2, 3]]);
        assert_eq!(
            unique_edges(&tris),
            vec![[0, 1], [0, 2], [0, 3], [1, 2], [2, 3]]
        );
        assert_eq!(triangle_neighbours(&tris), vec![vec![1], vec![0]]);
    }

    #[test]
    fn edge_lists_match_a_sort_of_every_edge() {
        // Pseudo-random triangles over 40 vertices (some unused, some edges on many
        // triangles): the linear-time lists equal a plain sort of all 3·m edges.
        let mut state = 12345u64;
        let mut next = |m: usize| {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 33) as usize % m
        };
        let tris: Vec<Triangle> = (0..200).map(|_| [next(40), next(40), next(37)]).collect();
        let mut all: Vec<[usize; 2]> = tris
            .iter()
            .flat_map(|t| [[t[0], t[1]], [t[1], t[2]], [t[2], t[0]]])
            .map(|[a, b]| [a.min(b), a.max(b)])
            .collect();
        all.sort();
        assert_eq!(all_edges(&tris), all);
        let mut unique = all.clone();
        unique.dedup();
        assert_eq!(unique_edges(&tris), unique);
        let single: Vec<[usize; 2]> = unique
            .iter()
            .copied()
            .filter(|e| all.iter().filter(|f| *f == e).count() == 1)
            .collect();
        assert_eq!(boundary_edges(&tris), single);
        assert!(all_edges(&[]).is_empty());
    }

    #[test]
    fn components_and_neighbours_of_two_pieces() {
        // A strip of three triangles (0-1-2 share edges) and a separate triangle.
        let tris = [[0, 1, 2], [1, 3, 2], [3, 4, 2], [5, 6, 7]];
        assert_eq!(
            triangle_neighbours(&tris),
            vec![vec![1], vec![0, 2], vec![1], vec![]]
        );
        assert_eq!(vertex_components(8, &tris), vec![0, 0, 0, 0, 0, 1, 1, 1]);
        // Touching at a vertex only still joins the vertices.
        assert_eq!(vertex_components(5, &[[0, 1, 2], [2, 3, 4]]), vec![0; 5]);
    }

    #[test]
    fn overfull_edges_are_found_smallest_first() {
        // Two triangles on edge 0–1 are a manifold; a third (in any orientation) is not.
        assert_eq!(overfull_edge(&[[0, 1, 2], [1, 0, 3]]), None);
        assert_eq!(
            overfull_edge(&[[0, 1, 2], [1, 0, 3], [4, 1, 0]]),
            Some(([0, 1], vec![0, 1, 2]))
        );
        // Of two overfull edges the smallest is named: 2–3 before 5–6.
        let tris = [
            [5, 6, 0],
            [6, 5, 1],
            [5, 6, 4],
            [2, 3, 0],
            [3, 2, 1],
            [2, 3, 4],
        ];
        assert_eq!(overfull_edge(&tris), Some(([2, 3], vec![3, 4, 5])));
        assert_eq!(overfull_edge(&[]), None);
    }
}
