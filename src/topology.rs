//! Mesh topology: the edges of a triangulation and which of them lie on its boundary.

use crate::pair::Triangle;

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
fn all_edges(triangles: &[Triangle]) -> Vec<[usize; 2]> {
    let mut edges: Vec<[usize; 2]> = triangles
        .iter()
        .flat_map(|t| [[t[0], t[1]], [t[1], t[2]], [t[2], t[0]]])
        .map(|[a, b]| [a.min(b), a.max(b)])
        .collect();
    edges.sort_unstable();
    edges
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
    }
}
