//! Triangle-neighbour adjacency with O(1) local edits, for the mesh improvement stage.
//!
//! Each triangle stores its three vertices counter-clockwise and, for each corner `i`, the
//! triangle across the edge opposite that corner (the edge `v[i+1] → v[i+2]`), or [`NONE`] on
//! the boundary. Each vertex stores one incident triangle, from which its one-ring is walked.
//! Edge flips, edge splits and edge collapses then touch only the triangles around the edge,
//! so a remeshing pass costs O(edges), with no rebuild per operation. The connectivity is
//! purely combinatorial: callers check the geometry (in both shapes) before editing.
//!
//! Freed triangle slots are reused last-freed-first, so the slot order, and hence the output,
//! depends only on the sequence of operations.

use std::fmt;

/// Marker for "no triangle" (a boundary edge's missing neighbour, a dead vertex's triangle).
pub const NONE: u32 = u32::MAX;

/// Why a triangle list is not a manifold triangulation.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum TopologyError {
    /// An edge is used by more than two triangles, or twice in the same direction.
    NonManifoldEdge {
        /// One endpoint.
        a: usize,
        /// The other endpoint.
        b: usize,
    },
    /// The triangles around a vertex do not form a single fan.
    NonManifoldVertex {
        /// The vertex.
        vertex: usize,
    },
}

impl fmt::Display for TopologyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TopologyError::NonManifoldEdge { a, b } => write!(
                f,
                "edge {a}–{b} is used by more than two triangles or twice in one direction"
            ),
            TopologyError::NonManifoldVertex { vertex } => {
                write!(
                    f,
                    "the triangles around vertex {vertex} do not form one fan"
                )
            }
        }
    }
}

/// Triangle `t = (c, a, b)` and its neighbour `u = (d, b, a)` across edge `ab`, with the four
/// outer neighbours, named by the edge they share (`n_ca` is across `ca` from `t`, and so on).
struct Diamond {
    u: u32,
    c: u32,
    a: u32,
    b: u32,
    d: u32,
    n_ca: u32,
    n_bc: u32,
    n_db: u32,
    n_ad: u32,
}

/// Next corner index (counter-clockwise) in a triangle.
#[inline]
pub fn next(i: usize) -> usize {
    if i == 2 { 0 } else { i + 1 }
}

/// Previous corner index in a triangle.
#[inline]
pub fn prev(i: usize) -> usize {
    if i == 0 { 2 } else { i - 1 }
}

/// Triangle-neighbour mesh connectivity (see the module docs).
#[derive(Clone, Debug)]
pub struct Topology {
    /// Vertices of each triangle slot, counter-clockwise.
    pub tri: Vec<[u32; 3]>,
    /// `adj[t][i]`: the triangle across the edge opposite corner `i` of `t`, or [`NONE`].
    pub adj: Vec<[u32; 3]>,
    /// Whether each triangle slot is in use.
    pub alive: Vec<bool>,
    /// Free triangle slots, reused last first.
    free: Vec<u32>,
    /// One live triangle at each vertex, or [`NONE`] for a vertex in no triangle.
    pub vtri: Vec<u32>,
}

impl Topology {
    /// Builds the connectivity of `triangles` over `vertices` vertices.
    ///
    /// The caller has checked that indices are in range and distinct within a triangle.
    pub fn new(vertices: usize, triangles: &[[usize; 3]]) -> Result<Topology, TopologyError> {
        let n = triangles.len();
        let tri: Vec<[u32; 3]> = triangles
            .iter()
            .map(|t| [t[0] as u32, t[1] as u32, t[2] as u32])
            .collect();
        // (min, max, triangle, corner), sorted: the (at most two) uses of an edge are adjacent.
        let mut edges: Vec<(u32, u32, u32, u8)> = Vec::with_capacity(3 * n);
        for (t, v) in tri.iter().enumerate() {
            for i in 0..3 {
                let (a, b) = (v[next(i)], v[prev(i)]);
                edges.push((a.min(b), a.max(b), t as u32, i as u8));
            }
        }
        edges.sort_unstable();
        let mut adj = vec![[NONE; 3]; n];
        let mut k = 0;
        while k < edges.len() {
            let (a, b, t, i) = edges[k];
            let mut m = k + 1;
            while m < edges.len() && edges[m].0 == a && edges[m].1 == b {
                m += 1;
            }
            match m - k {
                1 => {}
                2 => {
                    let (_, _, u, j) = edges[k + 1];
                    // Opposite directions: v[next(i)] of t must be v[prev(j)] of u.
                    if tri[t as usize][next(i as usize)] != tri[u as usize][prev(j as usize)] {
                        return Err(TopologyError::NonManifoldEdge {
                            a: a as usize,
                            b: b as usize,
                        });
                    }
                    adj[t as usize][i as usize] = u;
                    adj[u as usize][j as usize] = t;
                }
                _ => {
                    return Err(TopologyError::NonManifoldEdge {
                        a: a as usize,
                        b: b as usize,
                    });
                }
            }
            k = m;
        }
        let mut vtri = vec![NONE; vertices];
        let mut uses = vec![0u32; vertices];
        for (t, v) in tri.iter().enumerate() {
            for &x in v {
                if vtri[x as usize] == NONE {
                    vtri[x as usize] = t as u32;
                }
                uses[x as usize] += 1;
            }
        }
        let topo = Topology {
            tri,
            adj,
            alive: vec![true; n],
            free: Vec::new(),
            vtri,
        };
        let mut ring = Vec::new();
        for (v, &used) in uses.iter().enumerate() {
            if topo.vtri[v] != NONE {
                topo.ring(v as u32, &mut ring);
                if ring.len() != used as usize {
                    return Err(TopologyError::NonManifoldVertex { vertex: v });
                }
            }
        }
        Ok(topo)
    }

    /// Corner of vertex `v` in triangle `t` (which must contain it).
    #[inline]
    pub fn corner(&self, t: u32, v: u32) -> usize {
        let x = &self.tri[t as usize];
        if x[0] == v {
            0
        } else if x[1] == v {
            1
        } else {
            debug_assert_eq!(x[2], v);
            2
        }
    }

    /// The triangles around `v` as `(triangle, corner of v)`, counter-clockwise; for a vertex
    /// on the boundary the walk starts at the boundary edge leaving it. Returns whether `v` is
    /// on the boundary.
    pub fn ring(&self, v: u32, out: &mut Vec<(u32, u8)>) -> bool {
        out.clear();
        let start = self.vtri[v as usize];
        if start == NONE {
            return false;
        }
        // Rotate clockwise to the boundary (or all the way round).
        let mut t = start;
        let mut boundary = false;
        loop {
            let i = self.corner(t, v);
            let n = self.adj[t as usize][prev(i)];
            if n == NONE {
                boundary = true;
                break;
            }
            if n == start {
                break;
            }
            t = n;
        }
        let first = t;
        loop {
            let i = self.corner(t, v);
            out.push((t, i as u8));
            let n = self.adj[t as usize][next(i)];
            if n == NONE || n == first {
                break;
            }
            t = n;
        }
        boundary
    }

    /// The neighbours of `v` in counter-clockwise order (given its ring from [`Self::ring`]).
    pub fn ring_vertices(&self, ring: &[(u32, u8)], boundary: bool, out: &mut Vec<u32>) {
        out.clear();
        for &(t, i) in ring {
            out.push(self.tri[t as usize][next(i as usize)]);
        }
        if boundary && let Some(&(t, i)) = ring.last() {
            out.push(self.tri[t as usize][prev(i as usize)]);
        }
    }

    /// The triangle holding the directed edge `a → b` and the corner opposite it.
    pub fn find_halfedge(&self, a: u32, b: u32, ring: &mut Vec<(u32, u8)>) -> Option<(u32, usize)> {
        self.ring(a, ring);
        ring.iter().find_map(|&(t, i)| {
            (self.tri[t as usize][next(i as usize)] == b).then_some((t, prev(i as usize)))
        })
    }

    fn replace_adj(&mut self, n: u32, old: u32, new: u32) {
        if n == NONE {
            return;
        }
        let a = &mut self.adj[n as usize];
        for x in a.iter_mut() {
            if *x == old {
                *x = new;
                return;
            }
        }
        debug_assert!(false, "triangle {n} is not adjacent to {old}");
    }

    fn alloc(&mut self) -> u32 {
        if let Some(t) = self.free.pop() {
            self.alive[t as usize] = true;
            t
        } else {
            self.tri.push([0; 3]);
            self.adj.push([NONE; 3]);
            self.alive.push(true);
            (self.tri.len() - 1) as u32
        }
    }

    /// Adds a vertex that is in no triangle yet; returns its index.
    pub fn add_vertex(&mut self) -> u32 {
        self.vtri.push(NONE);
        (self.vtri.len() - 1) as u32
    }

    /// The two triangles at the interior edge opposite corner `i` of `t`, as read by
    /// [`Self::flip`] and [`Self::split`].
    fn diamond(&self, t: u32, i: usize) -> Diamond {
        let u = self.adj[t as usize][i];
        debug_assert_ne!(u, NONE);
        let [c, a, b] = [
            self.tri[t as usize][i],
            self.tri[t as usize][next(i)],
            self.tri[t as usize][prev(i)],
        ];
        let j = (self.corner(u, b) + 2) % 3; // corner of d in u is the one before b
        debug_assert_eq!(self.tri[u as usize][prev(j)], a);
        Diamond {
            u,
            c,
            a,
            b,
            d: self.tri[u as usize][j],
            n_ca: self.adj[t as usize][prev(i)],
            n_bc: self.adj[t as usize][next(i)],
            n_db: self.adj[u as usize][prev(j)],
            n_ad: self.adj[u as usize][next(j)],
        }
    }

    /// Flips the interior edge opposite corner `i` of `t`: triangles `(c, a, b)`, `(d, b, a)`
    /// become `(c, a, d)`, `(d, b, c)`. Returns the other triangle's slot.
    pub fn flip(&mut self, t: u32, i: usize) -> u32 {
        let Diamond {
            u,
            c,
            a,
            b,
            d,
            n_ca,
            n_bc,
            n_db,
            n_ad,
        } = self.diamond(t, i);
        self.tri[t as usize] = [c, a, d];
        self.adj[t as usize] = [n_ad, u, n_ca];
        self.tri[u as usize] = [d, b, c];
        self.adj[u as usize] = [n_bc, t, n_db];
        self.replace_adj(n_ad, u, t);
        self.replace_adj(n_bc, t, u);
        self.vtri[a as usize] = t;
        self.vtri[c as usize] = t;
        self.vtri[b as usize] = u;
        self.vtri[d as usize] = u;
        u
    }

    /// Splits the interior edge opposite corner `i` of `t` at the new vertex `m` (from
    /// [`Self::add_vertex`]): two triangles become four. Returns the two new slots.
    pub fn split(&mut self, t: u32, i: usize, m: u32) -> (u32, u32) {
        let Diamond {
            u,
            c,
            a,
            b,
            d,
            n_ca,
            n_bc,
            n_db,
            n_ad,
        } = self.diamond(t, i);
        let t2 = self.alloc();
        let u2 = self.alloc();
        self.tri[t as usize] = [c, a, m];
        self.adj[t as usize] = [u2, t2, n_ca];
        self.tri[t2 as usize] = [c, m, b];
        self.adj[t2 as usize] = [u, n_bc, t];
        self.tri[u as usize] = [d, b, m];
        self.adj[u as usize] = [t2, u2, n_db];
        self.tri[u2 as usize] = [d, m, a];
        self.adj[u2 as usize] = [t, n_ad, u];
        self.replace_adj(n_bc, t, t2);
        self.replace_adj(n_ad, u, u2);
        self.vtri[m as usize] = t;
        self.vtri[a as usize] = t;
        self.vtri[c as usize] = t;
        self.vtri[b as usize] = t2;
        self.vtri[d as usize] = u;
        (t2, u2)
    }

    /// Collapses vertex `r` into its neighbour `k` along the interior edge `r → k`, which is
    /// opposite corner `i` of `t`... given as the half-edge `(t, i)` with `t = (c, r, k)`.
    ///
    /// `ring_r` is `r`'s ring. The caller has checked the link condition; `r` must not be on
    /// the boundary. The two triangles at the edge die; `r` is left in no triangle.
    pub fn collapse(&mut self, t: u32, i: usize, ring_r: &[(u32, u8)]) {
        let u = self.adj[t as usize][i];
        debug_assert_ne!(u, NONE);
        let [c, r, k] = [
            self.tri[t as usize][i],
            self.tri[t as usize][next(i)],
            self.tri[t as usize][prev(i)],
        ];
        // u = (d, k, r)
        let j = (self.corner(u, k) + 2) % 3;
        let d = self.tri[u as usize][j];
        let n_kc = self.adj[t as usize][next(i)]; // edge k → c, opposite r
        let n_cr = self.adj[t as usize][prev(i)]; // edge c → r, opposite k
        let n_rd = self.adj[u as usize][next(j)]; // edge r → d, opposite k
        let n_dk = self.adj[u as usize][prev(j)]; // edge d → k, opposite r
        self.replace_adj(n_kc, t, n_cr);
        self.replace_adj(n_cr, t, n_kc);
        self.replace_adj(n_rd, u, n_dk);
        self.replace_adj(n_dk, u, n_rd);
        for &(s, ci) in ring_r {
            if s != t && s != u {
                self.tri[s as usize][ci as usize] = k;
            }
        }
        for s in [t, u] {
            self.alive[s as usize] = false;
            self.tri[s as usize] = [NONE; 3];
            self.adj[s as usize] = [NONE; 3];
        }
        // The free list is reused last-first; push u then t so t is reused first.
        self.free.push(u);
        self.free.push(t);
        self.vtri[r as usize] = NONE;
        self.vtri[k as usize] = n_cr;
        self.vtri[c as usize] = n_cr;
        self.vtri[d as usize] = n_rd;
    }

    /// The live triangles, in slot order.
    pub fn live_triangles(&self) -> impl Iterator<Item = [u32; 3]> + '_ {
        self.tri
            .iter()
            .zip(&self.alive)
            .filter(|(_, a)| **a)
            .map(|(t, _)| *t)
    }

    /// Checks every adjacency link against the triangles (for tests and debugging).
    #[cfg(test)]
    pub fn check(&self) -> Result<(), String> {
        for (t, v) in self.tri.iter().enumerate() {
            if !self.alive[t] {
                continue;
            }
            for i in 0..3 {
                let n = self.adj[t][i];
                if n == NONE {
                    continue;
                }
                if !self.alive[n as usize] {
                    return Err(format!("triangle {t} points to dead {n}"));
                }
                let (a, b) = (v[next(i)], v[prev(i)]);
                let w = self.tri[n as usize];
                let ok = (0..3).any(|j| {
                    w[j] == b && w[next(j)] == a && self.adj[n as usize][prev(j)] == t as u32
                });
                if !ok {
                    return Err(format!("triangles {t} and {n} disagree about edge {a}-{b}"));
                }
            }
        }
        for (v, &t) in self.vtri.iter().enumerate() {
            if t != NONE && (!self.alive[t as usize] || !self.tri[t as usize].contains(&(v as u32)))
            {
                return Err(format!("vertex {v} points to triangle {t} that lacks it"));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 3×3 grid of vertices, 8 triangles.
    fn grid() -> (usize, Vec<[usize; 3]>) {
        let id = |i: usize, j: usize| j * 3 + i;
        let mut t = Vec::new();
        for j in 0..2 {
            for i in 0..2 {
                t.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                t.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
        (9, t)
    }

    #[test]
    fn rings_of_interior_and_boundary_vertices() {
        let (n, t) = grid();
        let topo = Topology::new(n, &t).expect("manifold");
        topo.check().expect("consistent");
        let mut ring = Vec::new();
        let mut vs = Vec::new();
        let b = topo.ring(4, &mut ring);
        assert!(!b);
        assert_eq!(ring.len(), 6);
        topo.ring_vertices(&ring, b, &mut vs);
        let mut sorted = vs.clone();
        sorted.sort();
        // The grid's diagonals run 0–4–8, so 2 and 6 are not neighbours of 4.
        assert_eq!(sorted, vec![0, 1, 3, 5, 7, 8]);
        let b = topo.ring(0, &mut ring);
        assert!(b);
        topo.ring_vertices(&ring, b, &mut vs);
        assert_eq!(vs, vec![1, 4, 3]);
    }

    #[test]
    fn flip_split_collapse_keep_links_consistent() {
        let (n, t) = grid();
        let mut topo = Topology::new(n, &t).expect("manifold");
        let mut ring = Vec::new();
        let (t0, i0) = topo.find_halfedge(0, 4, &mut ring).expect("edge 0-4");
        topo.flip(t0, i0);
        topo.check().expect("after flip");
        assert!(
            topo.find_halfedge(1, 3, &mut ring).is_some()
                || topo.find_halfedge(3, 1, &mut ring).is_some()
        );
        assert!(topo.find_halfedge(0, 4, &mut ring).is_none());
        let m = topo.add_vertex();
        let (t1, i1) = topo.find_halfedge(4, 5, &mut ring).expect("edge 4-5");
        topo.split(t1, i1, m);
        topo.check().expect("after split");
        assert_eq!(topo.live_triangles().count(), 10);
        // Collapse the new vertex back into 4.
        let (t2, i2) = topo.find_halfedge(m, 4, &mut ring).expect("edge m-4");
        // The half-edge m → 4 lies in t2 opposite corner i2; collapse wants (c, r, k).
        assert_eq!(topo.tri[t2 as usize][next(i2)], m);
        topo.ring(m, &mut ring);
        let r = ring.clone();
        topo.collapse(t2, i2, &r);
        topo.check().expect("after collapse");
        assert_eq!(topo.live_triangles().count(), 8);
        assert_eq!(topo.vtri[m as usize], NONE);
    }

    #[test]
    fn rejects_an_edge_in_three_triangles() {
        let t = vec![[0, 1, 2], [1, 0, 3], [0, 1, 4]];
        assert!(matches!(
            Topology::new(5, &t),
            Err(TopologyError::NonManifoldEdge { a: 0, b: 1 })
        ));
    }

    #[test]
    fn rejects_a_bowtie_vertex() {
        let t = vec![[0, 1, 2], [0, 3, 4]];
        assert_eq!(
            Topology::new(5, &t).err(),
            Some(TopologyError::NonManifoldVertex { vertex: 0 })
        );
    }
}
