//! Quality stage of compatible meshing: turns any valid compatible mesh into one with
//! well-shaped triangles in both shapes, at a requested vertex count.
//!
//! The connectivity is shared while each shape has its own positions, so the mesh is improved
//! with the operations of Surazhsky and Gotsman (2004, "High quality compatible
//! triangulations"): edge collapses, edge splits and edge flips change the shared
//! connectivity and are kept only if the mesh stays valid in *both* shapes, and smoothing moves
//! the interior vertices of each shape on its own. The schedule is the isotropic remeshing loop
//! of Botsch and Kobbelt (2004, "A remeshing approach to multiresolution modeling"): split the
//! edges longer than 4/3 of the target length, collapse those shorter than 4/5 of it, flip,
//! smooth, and repeat.
//!
//! * **Validity.** Every operation is checked before it is applied: each new or changed
//!   triangle must be counter-clockwise with twice its area above a floor (a small fraction of
//!   the shape's area) in both shapes, and collapses must satisfy the link condition. So the
//!   mesh is valid after every step. Boundary vertices (`0..boundary`) are never moved or
//!   removed and boundary edges are never split, so the outline is exactly the input's.
//! * **Sizes.** The target edge length is relative to each shape: `h·√area` in each shape,
//!   capped near the boundary by a size field that grows away from it at a fixed rate
//!   (`grading`, raised automatically up to 1.5 when the boundary is too dense for the
//!   request) from the boundary's own point spacing, so that triangles at the boundary are not
//!   forced to be thin. `h` is solved for so that the vertex count predicted over the shape is
//!   the requested one; a common factor on all sizes is then calibrated against the real
//!   count during the first rounds, and a last split or collapse pass closes the gap.
//! * **Shape criteria.** A flip is made when the quad is strictly convex in both shapes and the
//!   smaller of the two shapes' smallest angles grows (max-min over both shapes). A smoothing
//!   move goes to whichever of the one-ring's area-weighted centroid, the mean of the apexes
//!   that would make each ring triangle equilateral, or halfway to either, gives the largest
//!   smallest angle, and is kept only if that shape's one-ring stays valid and its smallest
//!   angle does not decrease. In the last rounds a vertex whose ring is still under 25° also
//!   tries a compass search (eight directions, two step lengths) on its ring's smallest angle. A collapse must not make the smallest angle around it worse than
//!   before, unless that stays above 25°.
//! * **Redistribution.** An initial overlay mesh crowds its Steiner vertices along the input
//!   triangulations' diagonals, which local smoothing undoes only over O(n) sweeps. So the
//!   first round, and later rounds while over 1 % of the triangles have an angle under 5°,
//!   first move each shape's interior vertices towards their harmonic (Tutte 1963) positions
//!   for the current connectivity, as far as each vertex's one-ring stays valid; this is the
//!   one move that may lower a local smallest angle (never validity).
//! * **Determinism.** Everything runs in fixed orders (slot order, or sorted by a key with
//!   index tie-breaks); there is no hashing and no randomness.

use glam::DVec2;

use rayon::prelude::*;

use crate::input::meshing::topology::{NONE, Topology, TopologyError, next, prev};
use crate::input::meshing::{CompatibleMesh, CompatibleShapes};

/// Default total vertex count wanted (boundary included): fine enough for an icon to bend.
pub const DEFAULT_VERTICES: usize = 600;
/// Default number of split/collapse/flip/smooth rounds.
pub const DEFAULT_ITERATIONS: usize = 8;
/// Default smoothing sweeps per shape in each round.
pub const DEFAULT_SMOOTHING_SWEEPS: usize = 2;
/// Default growth rate of the size field away from the boundary (size per unit distance).
pub const DEFAULT_GRADING: f64 = 0.5;
/// Default smallest triangle area accepted, as a fraction of the shape's area.
pub const DEFAULT_AREA_FLOOR: f64 = 1e-10;
/// Largest vertex count honoured (larger requests are clamped).
pub const MAX_VERTICES: usize = 1 << 22;
/// Largest iteration or sweep count honoured (larger requests are clamped).
pub const MAX_ROUNDS: usize = 200;

/// Split edges longer than this many target lengths (Botsch and Kobbelt 2004).
const SPLIT_RATIO: f64 = 4.0 / 3.0;
/// Collapse edges shorter than this many target lengths in both shapes.
const COLLAPSE_RATIO: f64 = 4.0 / 5.0;
/// A collapse may lower the local smallest angle as long as it stays above this (sine of 25°).
const COLLAPSE_SIN: f64 = 0.422_618_261_740_699_4;
/// Smallest gain (in sine of the smallest angle) for a flip, so flipping terminates.
const FLIP_GAIN: f64 = 1e-9;
/// A smoothing visit whose ring's smallest angle stays under this (sine of 25°) also tries a
/// compass search.
const SEARCH_SIN: f64 = 0.422_618_261_740_699_4;
/// The last rounds whose smoothing includes the compass search.
const SEARCH_ROUNDS: usize = 5;
/// Smallest gain (in sine of the smallest angle, about 0.03°) for a compass-search move.
const SEARCH_GAIN: f64 = 5e-4;
/// Unit directions of the compass search.
const COMPASS: [DVec2; 8] = [
    DVec2::new(1.0, 0.0),
    DVec2::new(
        std::f64::consts::FRAC_1_SQRT_2,
        std::f64::consts::FRAC_1_SQRT_2,
    ),
    DVec2::new(0.0, 1.0),
    DVec2::new(
        -std::f64::consts::FRAC_1_SQRT_2,
        std::f64::consts::FRAC_1_SQRT_2,
    ),
    DVec2::new(-1.0, 0.0),
    DVec2::new(
        -std::f64::consts::FRAC_1_SQRT_2,
        -std::f64::consts::FRAC_1_SQRT_2,
    ),
    DVec2::new(0.0, -1.0),
    DVec2::new(
        std::f64::consts::FRAC_1_SQRT_2,
        -std::f64::consts::FRAC_1_SQRT_2,
    ),
];
/// Most thinning rounds for a crowded input (see [`Remesher::run`]).
const DECIMATE_ROUNDS: usize = 12;
/// Most conjugate-gradient iterations per harmonic solve (the targets need not be exact).
const CG_ITERATIONS: usize = 40;
/// Rounds that start with a global harmonic redistribution ([`Remesher::relax`]).
const RELAX_ROUNDS: usize = 6;
/// A round relaxes only while more than this fraction of the triangles is a sliver.
const RELAX_SLIVER_FRACTION: f64 = 0.01;
/// Sine of the angle under which a triangle counts as a sliver here (5°).
const SLIVER_SIN: f64 = 0.087_155_742_747_658_17;
/// Range of the calibrated factor on all wanted sizes.
const MIN_SIGMA: f64 = 0.25;
/// See [`MIN_SIGMA`].
const MAX_SIGMA: f64 = 4.0;
/// Largest grading the size field is raised to when the boundary is too dense for the count.
const MAX_AUTO_GRADING: f64 = 1.5;
/// Cells along the longer side of the size-field grid.
const GRID_CELLS: usize = 64;

/// Options of [`improve`].
#[derive(Clone, Debug, PartialEq)]
pub struct ImproveOptions {
    /// Total vertex count wanted, boundary included (reached within a few percent when the
    /// boundary's spacing allows it; a dense boundary forces more).
    pub vertices: usize,
    /// Rounds of split, collapse, flip and smoothing.
    pub iterations: usize,
    /// Smoothing sweeps over each shape's interior vertices in each round.
    pub smoothing_sweeps: usize,
    /// How fast the wanted edge length may grow with the distance from the boundary (clamped
    /// to 0.05..=10; smaller gives a more uniform mesh with more vertices near the boundary).
    pub grading: f64,
    /// Smallest triangle area accepted for a new or changed triangle, as a fraction of the
    /// shape's area (negative or NaN means 0: only strictly positive triangles).
    pub area_floor: f64,
}

impl Default for ImproveOptions {
    fn default() -> Self {
        ImproveOptions {
            vertices: DEFAULT_VERTICES,
            iterations: DEFAULT_ITERATIONS,
            smoothing_sweeps: DEFAULT_SMOOTHING_SWEEPS,
            grading: DEFAULT_GRADING,
            area_floor: DEFAULT_AREA_FLOOR,
        }
    }
}

/// What [`improve`] did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ImproveReport {
    /// Vertices in triangles (or boundary) before.
    pub vertices_before: usize,
    /// Vertices after (boundary included).
    pub vertices_after: usize,
    /// Triangles before.
    pub triangles_before: usize,
    /// Triangles after.
    pub triangles_after: usize,
    /// Edge splits made.
    pub splits: usize,
    /// Edge collapses made.
    pub collapses: usize,
    /// Edge flips made.
    pub flips: usize,
    /// Smoothing moves kept (over both shapes).
    pub moves: usize,
    /// Final target edge length relative to √area of each shape (before the boundary cap).
    pub relative_edge_length: f64,
}

/// Why a mesh cannot be improved (the mesh is left untouched).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ImproveError {
    /// The two shapes have different vertex counts.
    #[error("the source has {source_len} vertices but the target has {target_len}")]
    LengthMismatch {
        /// Source vertex count.
        source_len: usize,
        /// Target vertex count.
        target_len: usize,
    },
    /// More boundary vertices than vertices.
    #[error("boundary count {boundary} exceeds the vertex count {vertices}")]
    BoundaryTooLarge {
        /// The boundary count.
        boundary: usize,
        /// The vertex count.
        vertices: usize,
    },
    /// Too many vertices or triangles for 32-bit indices.
    #[error(
        "the mesh is too large ({vertices} vertices, {triangles} triangles) for 32-bit indices"
    )]
    TooLarge {
        /// Vertex count.
        vertices: usize,
        /// Triangle count.
        triangles: usize,
    },
    /// A coordinate is NaN or infinite.
    #[error("vertex {vertex} has a non-finite coordinate in the {shape}")]
    NonFinite {
        /// The vertex.
        vertex: usize,
        /// "source" or "target".
        shape: &'static str,
    },
    /// A triangle refers to a vertex that does not exist.
    #[error("triangle {triangle} refers to vertex {index}, but there are only {vertices}")]
    IndexOutOfRange {
        /// The triangle.
        triangle: usize,
        /// The bad index.
        index: usize,
        /// The vertex count.
        vertices: usize,
    },
    /// A triangle uses one vertex twice.
    #[error("triangle {triangle} uses a vertex twice")]
    RepeatedVertex {
        /// The triangle.
        triangle: usize,
    },
    /// A triangle is not counter-clockwise (strictly positive area) in one shape.
    #[error("triangle {triangle} is not counter-clockwise in the {shape} (signed area {area:e})")]
    NotPositive {
        /// The triangle.
        triangle: usize,
        /// "source" or "target".
        shape: &'static str,
        /// Its signed area there.
        area: f64,
    },
    /// An edge is used by more than two triangles, or twice in the same direction.
    #[error("edge {a}–{b} is used by more than two triangles or twice in one direction")]
    NonManifoldEdge {
        /// One endpoint.
        a: usize,
        /// The other endpoint.
        b: usize,
    },
    /// The triangles around a vertex do not form one fan.
    #[error("the triangles around vertex {vertex} do not form one fan")]
    NonManifoldVertex {
        /// The vertex.
        vertex: usize,
    },
}

impl From<TopologyError> for ImproveError {
    fn from(e: TopologyError) -> Self {
        match e {
            TopologyError::NonManifoldEdge { a, b } => ImproveError::NonManifoldEdge { a, b },
            TopologyError::NonManifoldVertex { vertex } => {
                ImproveError::NonManifoldVertex { vertex }
            }
        }
    }
}

const SHAPE_NAMES: [&str; 2] = ["source", "target"];
/// Names of the shapes of an N-shape mesh in errors (N ≠ 2).
const SHAPE_LABELS: [&str; 8] = [
    "shape 0", "shape 1", "shape 2", "shape 3", "shape 4", "shape 5", "shape 6", "shape 7",
];

/// The name of shape `s` of `ns` in errors.
fn shape_name(ns: usize, s: usize) -> &'static str {
    if ns == 2 {
        SHAPE_NAMES[s]
    } else {
        SHAPE_LABELS
            .get(s)
            .copied()
            .unwrap_or("a shape after shape 7")
    }
}

/// Improves `mesh` in place (see the module docs); on error the mesh is unchanged.
///
/// The result is valid in both shapes, has the same boundary vertices (bit-identical, first,
/// in the same order) and is renumbered compactly: Steiner vertices follow the boundary in
/// the order of their first use in the triangle list.
pub fn improve(
    mesh: &mut CompatibleMesh,
    options: &ImproveOptions,
) -> Result<ImproveReport, ImproveError> {
    let n = mesh.source.len();
    if mesh.target.len() != n {
        return Err(ImproveError::LengthMismatch {
            source_len: n,
            target_len: mesh.target.len(),
        });
    }
    let mut shapes = CompatibleShapes {
        positions: vec![
            std::mem::take(&mut mesh.source),
            std::mem::take(&mut mesh.target),
        ],
        triangles: std::mem::take(&mut mesh.triangles),
        boundary: mesh.boundary,
    };
    let result = improve_shapes(&mut shapes, options);
    mesh.triangles = shapes.triangles;
    mesh.target = shapes.positions.pop().unwrap_or_default();
    mesh.source = shapes.positions.pop().unwrap_or_default();
    result
}

/// [`improve`] for a mesh of any number of shapes: every operation is kept only if it keeps
/// the mesh valid in *all* of them, and each shape is smoothed on its own (see the module
/// docs). On error the mesh is unchanged.
pub fn improve_shapes(
    mesh: &mut CompatibleShapes,
    options: &ImproveOptions,
) -> Result<ImproveReport, ImproveError> {
    validate(mesh)?;
    let n = mesh.positions[0].len();
    let topo = Topology::new(n, &mesh.triangles)?;
    let mut report = ImproveReport {
        vertices_before: n,
        triangles_before: mesh.triangles.len(),
        ..ImproveReport::default()
    };
    let mut r = Remesher::new(mesh, topo, options);
    r.run();
    r.write_back(mesh);
    report.vertices_after = mesh.positions[0].len();
    report.triangles_after = mesh.triangles.len();
    report.splits = r.splits;
    report.collapses = r.collapses;
    report.flips = r.flips;
    report.moves = r.moves;
    report.relative_edge_length = r.h * r.sigma;
    Ok(report)
}

fn validate(mesh: &CompatibleShapes) -> Result<(), ImproveError> {
    let ns = mesh.positions.len();
    let Some(n) = mesh.positions.first().map(Vec::len) else {
        return Err(ImproveError::LengthMismatch {
            source_len: 0,
            target_len: 0,
        });
    };
    if let Some(other) = mesh.positions.iter().find(|p| p.len() != n) {
        return Err(ImproveError::LengthMismatch {
            source_len: n,
            target_len: other.len(),
        });
    }
    if mesh.boundary > n {
        return Err(ImproveError::BoundaryTooLarge {
            boundary: mesh.boundary,
            vertices: n,
        });
    }
    // Room for the vertices and triangles that splits may add, and for NONE.
    if n >= (u32::MAX / 4) as usize || mesh.triangles.len() >= (u32::MAX / 4) as usize {
        return Err(ImproveError::TooLarge {
            vertices: n,
            triangles: mesh.triangles.len(),
        });
    }
    for (s, pts) in mesh.positions.iter().enumerate() {
        if let Some(v) = pts.iter().position(|p| !p.is_finite()) {
            return Err(ImproveError::NonFinite {
                vertex: v,
                shape: shape_name(ns, s),
            });
        }
    }
    for (t, tri) in mesh.triangles.iter().enumerate() {
        if let Some(&index) = tri.iter().find(|&&i| i >= n) {
            return Err(ImproveError::IndexOutOfRange {
                triangle: t,
                index,
                vertices: n,
            });
        }
        if tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2] {
            return Err(ImproveError::RepeatedVertex { triangle: t });
        }
        for (s, pts) in mesh.positions.iter().enumerate() {
            let a2 = (pts[tri[1]] - pts[tri[0]]).perp_dot(pts[tri[2]] - pts[tri[0]]);
            if a2.is_nan() || a2 <= 0.0 {
                return Err(ImproveError::NotPositive {
                    triangle: t,
                    shape: shape_name(ns, s),
                    area: 0.5 * a2,
                });
            }
        }
    }
    Ok(())
}

/// Sine of the smallest angle of triangle `pqr`, or -1 when twice its signed area is not
/// above `floor` (the validity test of every operation).
#[inline]
fn tri_quality(p: DVec2, q: DVec2, r: DVec2, floor: f64) -> f64 {
    let u = q - p;
    let v = r - p;
    let cross = u.perp_dot(v);
    if cross.is_nan() || cross <= floor {
        return -1.0;
    }
    let a = u.length_squared();
    let b = (r - q).length_squared();
    let c = v.length_squared();
    // The smallest angle is opposite the shortest edge; its sine is 2·area over the product
    // of the two longer edges.
    let longest_two = if a <= b && a <= c {
        b * c
    } else if b <= c {
        a * c
    } else {
        a * b
    };
    cross / longest_two.sqrt()
}

/// A size field on a grid: the wanted edge length near the boundary, growing with distance.
#[derive(Clone, Debug)]
struct SizeField {
    origin: DVec2,
    inv_cell: f64,
    nx: usize,
    ny: usize,
    values: Vec<f64>,
    /// Field values at the grid nodes inside the shape (for predicting vertex counts).
    inside: Vec<f64>,
}

impl SizeField {
    /// Seeds each grid node near a boundary vertex with that vertex's spacing plus
    /// `grading · distance`, then propagates the minimum with two chamfer sweeps.
    fn new(points: &[DVec2], seeds: &[(DVec2, f64)], grading: f64) -> SizeField {
        let mut lo = DVec2::splat(f64::INFINITY);
        let mut hi = DVec2::splat(f64::NEG_INFINITY);
        for p in points {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
        if !lo.is_finite() || !hi.is_finite() {
            lo = DVec2::ZERO;
            hi = DVec2::ONE;
        }
        let extent = (hi - lo).max_element();
        let cell = if extent > 0.0 {
            extent / GRID_CELLS as f64
        } else {
            1.0
        };
        let nx = ((hi.x - lo.x) / cell).ceil() as usize + 2;
        let ny = ((hi.y - lo.y) / cell).ceil() as usize + 2;
        let mut values = vec![f64::INFINITY; nx * ny];
        let node = |i: usize, j: usize| lo + DVec2::new(i as f64, j as f64) * cell;
        for &(p, s) in seeds {
            let g = (p - lo) / cell;
            let (gi, gj) = (g.x.floor() as isize, g.y.floor() as isize);
            for j in gj - 1..=gj + 2 {
                for i in gi - 1..=gi + 2 {
                    if i < 0 || j < 0 || i as usize >= nx || j as usize >= ny {
                        continue;
                    }
                    let (i, j) = (i as usize, j as usize);
                    let v = s + grading * (node(i, j) - p).length();
                    let slot = &mut values[j * nx + i];
                    if v < *slot {
                        *slot = v;
                    }
                }
            }
        }
        let step = grading * cell;
        let diag = step * std::f64::consts::SQRT_2;
        for _ in 0..2 {
            for j in 0..ny {
                for i in 0..nx {
                    let mut v = values[j * nx + i];
                    if i > 0 {
                        v = v.min(values[j * nx + i - 1] + step);
                    }
                    if j > 0 {
                        v = v.min(values[(j - 1) * nx + i] + step);
                        if i > 0 {
                            v = v.min(values[(j - 1) * nx + i - 1] + diag);
                        }
                        if i + 1 < nx {
                            v = v.min(values[(j - 1) * nx + i + 1] + diag);
                        }
                    }
                    values[j * nx + i] = v;
                }
            }
            for j in (0..ny).rev() {
                for i in (0..nx).rev() {
                    let mut v = values[j * nx + i];
                    if i + 1 < nx {
                        v = v.min(values[j * nx + i + 1] + step);
                    }
                    if j + 1 < ny {
                        v = v.min(values[(j + 1) * nx + i] + step);
                        if i + 1 < nx {
                            v = v.min(values[(j + 1) * nx + i + 1] + diag);
                        }
                        if i > 0 {
                            v = v.min(values[(j + 1) * nx + i - 1] + diag);
                        }
                    }
                    values[j * nx + i] = v;
                }
            }
        }
        SizeField {
            origin: lo,
            inv_cell: 1.0 / cell,
            nx,
            ny,
            values,
            inside: Vec::new(),
        }
    }

    /// Records the field at the grid nodes covered by the triangles (each node once).
    fn mark_inside(&mut self, pos: &[DVec2], triangles: &[[usize; 3]]) {
        let mut hit = vec![false; self.nx * self.ny];
        for t in triangles {
            let (a, b, c) = (pos[t[0]], pos[t[1]], pos[t[2]]);
            let g = |p: DVec2| (p - self.origin) * self.inv_cell;
            let (ga, gb, gc) = (g(a), g(b), g(c));
            let lo = ga.min(gb).min(gc).ceil().max(DVec2::ZERO);
            let hi = ga.max(gb).max(gc).floor();
            let area = (gb - ga).perp_dot(gc - ga);
            if area.is_nan() || area <= 0.0 {
                continue;
            }
            let (mut j, jmax) = (
                lo.y as usize,
                (hi.y.max(-1.0) as isize).min(self.ny as isize - 1),
            );
            while (j as isize) <= jmax {
                let (mut i, imax) = (
                    lo.x as usize,
                    (hi.x.max(-1.0) as isize).min(self.nx as isize - 1),
                );
                while (i as isize) <= imax {
                    let p = DVec2::new(i as f64, j as f64);
                    let inside = (gb - ga).perp_dot(p - ga) >= 0.0
                        && (gc - gb).perp_dot(p - gb) >= 0.0
                        && (ga - gc).perp_dot(p - gc) >= 0.0;
                    if inside {
                        hit[j * self.nx + i] = true;
                    }
                    i += 1;
                }
                j += 1;
            }
        }
        self.inside = hit
            .iter()
            .zip(&self.values)
            .filter(|(h, _)| **h)
            .map(|(_, v)| *v)
            .collect();
    }

    /// Predicted number of triangles of the wanted size (capped at `cap`) over the shape.
    fn triangles(&self, cap: f64) -> f64 {
        let cell2 = 1.0 / (self.inv_cell * self.inv_cell);
        let k = 4.0 / 3f64.sqrt();
        self.inside
            .iter()
            .map(|&v| {
                let size = v.min(cap);
                k * cell2 / (size * size)
            })
            .sum()
    }

    /// The field at `p` (bilinear; clamped to the grid).
    #[inline]
    fn at(&self, p: DVec2) -> f64 {
        let g = (p - self.origin) * self.inv_cell;
        let x = g.x.clamp(0.0, (self.nx - 1) as f64 - 1e-9);
        let y = g.y.clamp(0.0, (self.ny - 1) as f64 - 1e-9);
        if x.is_nan() || y.is_nan() {
            return f64::INFINITY;
        }
        let (i, j) = (x as usize, y as usize);
        let (fx, fy) = (x - i as f64, y - j as f64);
        let k = j * self.nx + i;
        let v00 = self.values[k];
        let v10 = self.values[k + 1];
        let v01 = self.values[k + self.nx];
        let v11 = self.values[k + self.nx + 1];
        let a = v00 + (v10 - v00) * fx;
        let b = v01 + (v11 - v01) * fx;
        let v = a + (b - a) * fy;
        if v.is_nan() { f64::INFINITY } else { v }
    }
}

/// Harmonic positions (uniform weights) of the free vertices of `sm` with every other vertex
/// held where it is: `deg(v)·x_v − Σ_{free u ~ v} x_u = Σ_{held u ~ v} x_u`, solved by
/// Jacobi-preconditioned conjugate gradients from the current positions (both coordinates as
/// one stacked system). `index` maps a vertex to its row, `u32::MAX` for held ones.
fn harmonic(sm: &Smoother, index: &[u32], pos: &[DVec2]) -> Vec<DVec2> {
    let n = sm.verts.len();
    let row = |k: usize| {
        let lo = if k == 0 { 0 } else { sm.start[k - 1] as usize };
        &sm.pairs[lo..sm.start[k] as usize]
    };
    // Compressed rows of the free neighbours (the held ones go to the right-hand side).
    let mut b = vec![DVec2::ZERO; n];
    let mut diag = vec![0.0; n];
    let mut ends = Vec::with_capacity(n);
    let mut cols: Vec<u32> = Vec::with_capacity(sm.pairs.len());
    for k in 0..n {
        for &[u, _] in row(k) {
            diag[k] += 1.0;
            let j = index[u as usize];
            if j == u32::MAX {
                b[k] += pos[u as usize];
            } else {
                cols.push(j);
            }
        }
        ends.push(cols.len());
    }
    let apply = |x: &[DVec2], out: &mut [DVec2]| {
        let mut lo = 0;
        for k in 0..n {
            let mut acc = diag[k] * x[k];
            for &j in &cols[lo..ends[k]] {
                acc -= x[j as usize];
            }
            lo = ends[k];
            out[k] = acc;
        }
    };
    let dot = |a: &[DVec2], c: &[DVec2]| a.iter().zip(c).map(|(p, q)| p.dot(*q)).sum::<f64>();
    let mut x: Vec<DVec2> = sm.verts.iter().map(|&v| pos[v as usize]).collect();
    let mut ax = vec![DVec2::ZERO; n];
    apply(&x, &mut ax);
    let mut r: Vec<DVec2> = b.iter().zip(&ax).map(|(p, q)| *p - *q).collect();
    let mut z: Vec<DVec2> = r.iter().zip(&diag).map(|(p, d)| *p / *d).collect();
    let mut p = z.clone();
    let mut rz = dot(&r, &z);
    let tol = 1e-20 * dot(&b, &b).max(f64::MIN_POSITIVE);
    let mut ap = vec![DVec2::ZERO; n];
    for _ in 0..(4 * n).clamp(20, CG_ITERATIONS) {
        if dot(&r, &r) <= tol {
            break;
        }
        apply(&p, &mut ap);
        let pap = dot(&p, &ap);
        if pap.is_nan() || pap <= 0.0 {
            break;
        }
        let alpha = rz / pap;
        for k in 0..n {
            x[k] += alpha * p[k];
            r[k] -= alpha * ap[k];
            z[k] = r[k] / diag[k];
        }
        let rz_new = dot(&r, &z);
        let beta = rz_new / rz;
        rz = rz_new;
        for k in 0..n {
            p[k] = z[k] + beta * p[k];
        }
    }
    x
}

/// The one-rings of the free interior vertices, flattened (compressed rows), for smoothing.
#[derive(Default)]
struct Smoother {
    /// The vertices, in index order.
    verts: Vec<u32>,
    /// End of each vertex's row in `pairs`.
    start: Vec<u32>,
    /// The other two corners of each ring triangle, counter-clockwise.
    pairs: Vec<[u32; 2]>,
    /// The ring triangles' slots.
    slots: Vec<u32>,
}

impl Smoother {
    /// One Gauss-Seidel sweep in one shape: each vertex moves to the area-weighted centroid of
    /// its ring triangles (or halfway there) if its ring stays valid and its smallest angle
    /// does not decrease. Returns the number of moves.
    fn sweep(
        &self,
        pos: &mut [DVec2],
        floor: f64,
        moved: &mut [bool],
        active: &mut [bool],
        search: bool,
    ) -> usize {
        let mut moves = 0;
        let mut lo = 0;
        for (k, &v) in self.verts.iter().enumerate() {
            let hi = self.start[k] as usize;
            let row = &self.pairs[lo..hi];
            lo = hi;
            if !active[v as usize] {
                continue;
            }
            active[v as usize] = false;
            let old_p = pos[v as usize];
            let mut old_q = f64::INFINITY;
            let mut sum = DVec2::ZERO;
            let mut wsum = 0.0;
            let mut apex = DVec2::ZERO;
            for &[b, c] in row {
                let (b, c) = (pos[b as usize], pos[c as usize]);
                old_q = old_q.min(tri_quality(old_p, b, c, floor));
                let w = (b - old_p).perp_dot(c - old_p).abs();
                sum += w * (old_p + b + c);
                wsum += w;
                // The apex that would make (p, b, c) equilateral (p is left of b → c).
                apex += 0.5 * (b + c) + (0.5 * 3f64.sqrt()) * (c - b).perp();
            }
            if wsum <= 0.0 || !wsum.is_finite() {
                continue;
            }
            let centroid = sum / (3.0 * wsum);
            let equilateral = apex / row.len() as f64;
            // The candidate whose ring has the largest smallest angle, if not below the old.
            let mut best = (old_q, old_p);
            for p in [
                centroid,
                equilateral,
                0.5 * (centroid + old_p),
                0.5 * (equilateral + old_p),
            ] {
                if p == old_p || !p.is_finite() {
                    continue;
                }
                let mut q = f64::INFINITY;
                for &[b, c] in row {
                    q = q.min(tri_quality(p, pos[b as usize], pos[c as usize], floor));
                    if q < best.0 || q <= 0.0 {
                        break;
                    }
                }
                if q > 0.0 && q >= best.0 {
                    best = (q, p);
                }
            }
            // A vertex whose ring is still poor also tries a compass search (eight directions,
            // two step lengths) that maximises its ring's smallest angle directly.
            if search && best.0 < SEARCH_SIN {
                let reach = row
                    .iter()
                    .map(|&[b, _]| (pos[b as usize] - best.1).length())
                    .fold(f64::INFINITY, f64::min);
                for step in [0.2 * reach, 0.05 * reach] {
                    let from = best.1;
                    for d in COMPASS {
                        let p = from + step * d;
                        // A search move must gain noticeably, so that it settles.
                        let need = best.0 + SEARCH_GAIN;
                        let mut q = f64::INFINITY;
                        for &[b, c] in row {
                            q = q.min(tri_quality(p, pos[b as usize], pos[c as usize], floor));
                            if q <= need {
                                break;
                            }
                        }
                        if q > need {
                            best = (q, p);
                        }
                    }
                }
            }
            if best.1 != old_p {
                pos[v as usize] = best.1;
                moved[k] = true;
                moves += 1;
                active[v as usize] = true;
                for &[b, _] in row {
                    active[b as usize] = true;
                }
            }
        }
        moves
    }
}

struct Remesher {
    topo: Topology,
    pos: Vec<Vec<DVec2>>,
    fixed: Vec<bool>,
    boundary: usize,
    /// Twice the smallest accepted triangle area, per shape.
    floor: Vec<f64>,
    /// √area of each shape.
    scale: Vec<f64>,
    field: Vec<SizeField>,
    /// Relative target edge length (times `scale` in each shape).
    h: f64,
    /// Factor on every wanted size, calibrated against the real vertex count.
    sigma: f64,
    wanted: usize,
    iterations: usize,
    sweeps: usize,
    ring_a: Vec<(u32, u8)>,
    ring_b: Vec<(u32, u8)>,
    verts: Vec<u32>,
    mark: Vec<u32>,
    stamp: u32,
    /// Triangle slots changed since their edges were last tested for a flip.
    dirty: Vec<bool>,
    /// Cached smallest quality over both shapes per triangle slot (NaN when stale).
    qual: Vec<f64>,
    /// Wanted edge length at each vertex, per shape (refreshed before each pass).
    vsize: Vec<Vec<f64>>,
    splits: usize,
    collapses: usize,
    flips: usize,
    moves: usize,
}

impl Remesher {
    fn new(mesh: &CompatibleShapes, topo: Topology, options: &ImproveOptions) -> Remesher {
        let ns = mesh.positions.len();
        let n = mesh.positions[0].len();
        let pos = mesh.positions.clone();
        let mut fixed: Vec<bool> = (0..n).map(|v| v < mesh.boundary).collect();
        // Boundary edges: their ends are fixed (a Steiner vertex there would be on the
        // outline), and they give the boundary spacing that seeds the size field.
        let mut len_sum = vec![vec![0.0; n]; ns];
        let mut len_cnt = vec![0u32; n];
        for (t, tri) in topo.tri.iter().enumerate() {
            for i in 0..3 {
                if topo.adj[t][i] == NONE {
                    let (a, b) = (tri[next(i)] as usize, tri[prev(i)] as usize);
                    fixed[a] = true;
                    fixed[b] = true;
                    len_cnt[a] += 1;
                    len_cnt[b] += 1;
                    for s in 0..ns {
                        let l = (pos[s][a] - pos[s][b]).length();
                        len_sum[s][a] += l;
                        len_sum[s][b] += l;
                    }
                }
            }
        }
        let grading = if options.grading.is_nan() {
            DEFAULT_GRADING
        } else {
            options.grading.clamp(0.05, 10.0)
        };
        let floor_rel = if options.area_floor > 0.0 {
            options.area_floor.min(1e-3)
        } else {
            0.0
        };
        let mut area = vec![0.0; ns];
        for tri in &mesh.triangles {
            for (s, a) in area.iter_mut().enumerate() {
                let p = &pos[s];
                *a += 0.5 * (p[tri[1]] - p[tri[0]]).perp_dot(p[tri[2]] - p[tri[0]]);
            }
        }
        let seeds: Vec<Vec<(DVec2, f64)>> = (0..ns)
            .map(|s| {
                (0..n)
                    .filter(|&v| len_cnt[v] > 0)
                    .map(|v| (pos[s][v], len_sum[s][v] / len_cnt[v] as f64))
                    .collect()
            })
            .collect();
        let boundary_used = (0..n).filter(|&v| fixed[v]).count();
        let wanted = options.vertices.min(MAX_VERTICES).max(boundary_used);
        // When even an unbounded interior size would give more vertices than wanted (a dense
        // boundary), the sizes are allowed to grow faster away from the boundary, up to
        // MAX_AUTO_GRADING.
        let mut grading = grading;
        let field = loop {
            let field: Vec<SizeField> = (0..ns)
                .map(|s| {
                    let mut f = SizeField::new(&pos[s], &seeds[s], grading);
                    f.mark_inside(&pos[s], &mesh.triangles);
                    f
                })
                .collect();
            let densest = field
                .iter()
                .map(|f| f.triangles(f64::INFINITY))
                .fold(f64::NEG_INFINITY, f64::max);
            let floor_count = 0.5 * (densest + boundary_used as f64);
            if floor_count <= wanted as f64 || grading >= MAX_AUTO_GRADING {
                break field;
            }
            grading = (grading * 1.5).min(MAX_AUTO_GRADING);
        };
        Remesher {
            topo,
            pos,
            fixed,
            boundary: mesh.boundary,
            floor: area.iter().map(|a| 2.0 * floor_rel * a).collect(),
            scale: area.iter().map(|a| a.max(0.0).sqrt()).collect(),
            field,
            h: 1.0,
            sigma: 1.0,
            wanted,
            iterations: options.iterations.min(MAX_ROUNDS),
            sweeps: options.smoothing_sweeps.min(MAX_ROUNDS),
            ring_a: Vec::new(),
            ring_b: Vec::new(),
            verts: Vec::new(),
            mark: vec![0; n],
            stamp: 0,
            dirty: Vec::new(),
            qual: Vec::new(),
            vsize: vec![Vec::new(); ns],
            splits: 0,
            collapses: 0,
            flips: 0,
            moves: 0,
        }
    }

    /// Every interior edge once, as `(t, i, a, b)`: edge `ab` is opposite corner `i` of live
    /// triangle `t`, whose neighbour across it has a slot no smaller than `t`.
    fn interior_edges(&self) -> impl Iterator<Item = (u32, usize, u32, u32)> + '_ {
        let topo = &self.topo;
        (0..topo.tri.len() as u32)
            .filter(|&t| topo.alive[t as usize])
            .flat_map(move |t| {
                (0..3).filter_map(move |i| {
                    let u = topo.adj[t as usize][i];
                    if u == NONE || u < t {
                        return None;
                    }
                    let tri = topo.tri[t as usize];
                    Some((t, i, tri[next(i)], tri[prev(i)]))
                })
            })
    }

    fn live_vertices(&self) -> usize {
        (0..self.topo.vtri.len())
            .filter(|&v| self.topo.vtri[v] != NONE || v < self.boundary)
            .count()
    }

    fn run(&mut self) {
        self.h = self.solve_h();
        let fixed = self.fixed.iter().filter(|&&f| f).count();
        // Splitting stops at a generous multiple of the wanted count, so that no request can
        // make the mesh explode; collapsing stops a little under it (splits refill evenly).
        let upper = self.wanted + self.wanted / 4 + 16;
        let lower = (self.wanted - self.wanted / 10).max(fixed);
        let calibrate_until = self.iterations.saturating_sub(1);
        // A crowded input (many more vertices than wanted) is first thinned by cheaper
        // rounds of collapses, flips, redistribution and a smoothing sweep, while that makes
        // progress.
        if self.iterations > 0 {
            for _ in 0..DECIMATE_ROUNDS {
                let before = self.live_vertices();
                if 2 * before <= 3 * self.wanted {
                    break;
                }
                self.collapse_pass(COLLAPSE_RATIO, upper);
                self.flip_pass(4);
                self.relax(1);
                self.flip_pass(4);
                self.smooth(1, false);
                if 100 * self.live_vertices() > 99 * before {
                    break;
                }
            }
        }
        for it in 0..self.iterations {
            self.split_pass(SPLIT_RATIO, upper);
            self.collapse_pass(COLLAPSE_RATIO, lower);
            if it < RELAX_ROUNDS && (it == 0 || self.sliver_fraction() > RELAX_SLIVER_FRACTION) {
                self.relax(3);
            }
            self.flip_pass(8);
            self.smooth(self.sweeps, it + SEARCH_ROUNDS >= self.iterations);
            self.flip_pass(4);
            // Calibrated once the first rounds have refined the input (whose count says
            // nothing yet), until the last round.
            if it >= 2 && it + 1 < calibrate_until && self.wanted > fixed {
                // All wanted sizes scale together; the interior count goes as 1/scale².
                let actual = (self.live_vertices().saturating_sub(fixed)).max(1) as f64;
                let want = (self.wanted - fixed) as f64;
                self.sigma = (self.sigma * (actual / want).sqrt().clamp(0.75, 1.33))
                    .clamp(MIN_SIGMA, MAX_SIGMA);
            }
        }
        // Bring the count to the wanted one: split the longest or collapse the shortest
        // edges (relative to the wanted size), then settle.
        let count = self.live_vertices();
        let slack = self.wanted / 32;
        if count + slack < self.wanted {
            self.split_pass(1.0, self.wanted);
        } else if count > self.wanted + slack {
            self.collapse_pass(1.0, self.wanted.max(fixed));
        }
        self.flip_pass(8);
        self.smooth(self.sweeps.max(1), true);
        self.flip_pass(8);
    }

    /// Fraction of the live triangles with an angle under 5° in either shape.
    fn sliver_fraction(&mut self) -> f64 {
        self.qual.resize(self.topo.tri.len(), f64::NAN);
        let (mut bad, mut all) = (0usize, 0usize);
        for t in 0..self.topo.tri.len() as u32 {
            if self.topo.alive[t as usize] {
                all += 1;
                if self.tq(t) < SLIVER_SIN {
                    bad += 1;
                }
            }
        }
        bad as f64 / all.max(1) as f64
    }

    /// Wanted edge length at `p` in shape `s`.
    #[inline]
    fn size(&self, s: usize, p: DVec2) -> f64 {
        self.sigma * (self.h * self.scale[s]).min(self.field[s].at(p))
    }

    /// Edge length over wanted length (the mean of the ends' sizes), the larger of the two
    /// shapes'.
    #[inline]
    fn ratio(&self, a: u32, b: u32) -> f64 {
        let mut r: f64 = 0.0;
        for s in 0..self.pos.len() {
            let (p, q) = (self.pos[s][a as usize], self.pos[s][b as usize]);
            let size = 0.5 * (self.vsize[s][a as usize] + self.vsize[s][b as usize]);
            r = r.max((p - q).length() / size);
        }
        r
    }

    /// Recomputes every vertex's wanted edge length (after moves or a change of `h`).
    fn refresh_sizes(&mut self) {
        for s in 0..self.pos.len() {
            let sizes: Vec<f64> = self.pos[s].iter().map(|&p| self.size(s, p)).collect();
            self.vsize[s] = sizes;
        }
    }

    /// Predicted vertex count for relative length `h`: triangles of the wanted size over the
    /// shape (the denser of the two shapes' totals), then V ≈ (T + B) / 2 (Euler).
    fn predict(&self, h: f64) -> f64 {
        let t = (0..self.pos.len())
            .map(|s| self.field[s].triangles(h * self.scale[s]))
            .fold(0.0, f64::max);
        let b = self.fixed.iter().filter(|&&f| f).count() as f64;
        0.5 * (t + b)
    }

    /// The relative length whose predicted vertex count is the wanted one.
    fn solve_h(&self) -> f64 {
        let wanted = self.wanted as f64;
        let count = |h: f64| self.predict(h);
        let (mut lo, mut hi) = (1e-4f64.ln(), 4f64.ln());
        if count(hi.exp()) >= wanted {
            return hi.exp();
        }
        if count(lo.exp()) <= wanted {
            return lo.exp();
        }
        for _ in 0..30 {
            let mid = 0.5 * (lo + hi);
            if count(mid.exp()) > wanted {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        (0.5 * (lo + hi)).exp()
    }

    /// Smallest quality of triangle `t` over both shapes (cached until `t` changes).
    #[inline]
    fn tq(&mut self, t: u32) -> f64 {
        let cached = self.qual[t as usize];
        if !cached.is_nan() {
            return cached;
        }
        let [a, b, c] = self.topo.tri[t as usize];
        let q = self.q3(a, b, c);
        self.qual[t as usize] = q;
        q
    }

    #[inline]
    fn q3(&self, a: u32, b: u32, c: u32) -> f64 {
        let mut q = f64::INFINITY;
        for s in 0..self.pos.len() {
            let p = &self.pos[s];
            q = q.min(tri_quality(
                p[a as usize],
                p[b as usize],
                p[c as usize],
                self.floor[s],
            ));
        }
        q
    }

    fn mark_dirty(&mut self, t: u32) {
        let t = t as usize;
        if self.dirty.len() <= t {
            self.dirty.resize(self.topo.tri.len().max(t + 1), true);
        }
        self.dirty[t] = true;
        if self.qual.len() <= t {
            self.qual.resize(self.topo.tri.len().max(t + 1), f64::NAN);
        }
        self.qual[t] = f64::NAN;
    }

    /// Max-min flips over both shapes until none improves (or `max_passes`); each pass tests
    /// only the edges of triangles changed since the previous one.
    fn flip_pass(&mut self, max_passes: usize) {
        self.dirty.resize(self.topo.tri.len(), true);
        self.qual.resize(self.topo.tri.len(), f64::NAN);
        let mut check = vec![false; self.topo.tri.len()];
        for _ in 0..max_passes {
            std::mem::swap(&mut check, &mut self.dirty);
            self.dirty.clear();
            self.dirty.resize(check.len(), false);
            let mut changed = 0;
            for t in 0..self.topo.tri.len() as u32 {
                if !self.topo.alive[t as usize] {
                    continue;
                }
                for i in 0..3 {
                    let u = self.topo.adj[t as usize][i];
                    if u == NONE || u < t || !(check[t as usize] || check[u as usize]) {
                        continue;
                    }
                    let tri = self.topo.tri[t as usize];
                    let (c, a, b) = (tri[i], tri[next(i)], tri[prev(i)]);
                    let j = (self.topo.corner(u, b) + 2) % 3;
                    let d = self.topo.tri[u as usize][j];
                    let need = self.tq(t).min(self.tq(u)) + FLIP_GAIN;
                    // Shape by shape, giving up as soon as the flip cannot gain.
                    let (mut qt, mut qu) = (f64::INFINITY, f64::INFINITY);
                    for s in 0..self.pos.len() {
                        let p = &self.pos[s];
                        let f = self.floor[s];
                        let (pa, pb) = (p[a as usize], p[b as usize]);
                        let (pc, pd) = (p[c as usize], p[d as usize]);
                        qt = qt.min(tri_quality(pc, pa, pd, f));
                        if qt <= need {
                            break;
                        }
                        qu = qu.min(tri_quality(pd, pb, pc, f));
                        if qu <= need {
                            break;
                        }
                    }
                    if qt.min(qu) > need {
                        self.topo.flip(t, i);
                        self.qual[t as usize] = qt;
                        self.qual[u as usize] = qu;
                        self.dirty[t as usize] = true;
                        self.dirty[u as usize] = true;
                        changed += 1;
                    }
                }
            }
            self.flips += changed;
            if changed == 0 {
                break;
            }
        }
    }

    /// Splits interior edges longer than `threshold` wanted lengths at their midpoint, longest
    /// first, while the vertex count is under `limit`.
    fn split_pass(&mut self, threshold: f64, limit: usize) {
        self.refresh_sizes();
        let mut cands: Vec<(f64, u32, u32)> = Vec::new();
        for (_, _, a, b) in self.interior_edges() {
            let r = self.ratio(a, b);
            if r > threshold {
                cands.push((r, a, b));
            }
        }
        cands.sort_by(|x, y| y.0.total_cmp(&x.0).then(x.1.cmp(&y.1)).then(x.2.cmp(&y.2)));
        let mut count = self.live_vertices();
        let mut ring = std::mem::take(&mut self.ring_a);
        for &(_, a, b) in &cands {
            if count >= limit {
                break;
            }
            let Some((t, i)) = self.topo.find_halfedge(a, b, &mut ring) else {
                continue;
            };
            let u = self.topo.adj[t as usize][i];
            if u == NONE {
                continue;
            }
            let c = self.topo.tri[t as usize][i];
            let j = (self.topo.corner(u, b) + 2) % 3;
            let d = self.topo.tri[u as usize][j];
            let mids: Vec<DVec2> = (0..self.pos.len())
                .map(|s| 0.5 * (self.pos[s][a as usize] + self.pos[s][b as usize]))
                .collect();
            let ok = (0..self.pos.len()).all(|s| {
                let p = &self.pos[s];
                let (pa, pb, pc, pd) = (p[a as usize], p[b as usize], p[c as usize], p[d as usize]);
                let m = mids[s];
                let f = self.floor[s];
                tri_quality(pc, pa, m, f) > 0.0
                    && tri_quality(pc, m, pb, f) > 0.0
                    && tri_quality(pd, pb, m, f) > 0.0
                    && tri_quality(pd, m, pa, f) > 0.0
            });
            if !ok {
                continue;
            }
            let m = self.topo.add_vertex();
            for (s, mid) in mids.into_iter().enumerate() {
                self.pos[s].push(mid);
                let size = self.size(s, mid);
                self.vsize[s].push(size);
            }
            self.fixed.push(false);
            self.mark.push(0);
            let (t2, u2) = self.topo.split(t, i, m);
            for x in [t, u, t2, u2] {
                self.mark_dirty(x);
            }
            self.splits += 1;
            count += 1;
        }
        self.ring_a = ring;
    }

    /// Collapses edges shorter than `threshold` wanted lengths in both shapes, shortest first,
    /// while the vertex count is over `limit`.
    fn collapse_pass(&mut self, threshold: f64, limit: usize) {
        self.refresh_sizes();
        self.qual.resize(self.topo.tri.len(), f64::NAN);
        let mut cands: Vec<(f64, u32, u32, u32, usize)> = Vec::new();
        for (t, i, a, b) in self.interior_edges() {
            if self.fixed[a as usize] && self.fixed[b as usize] {
                continue;
            }
            let r = self.ratio(a, b);
            if r < threshold {
                cands.push((r, a, b, t, i));
            }
        }
        cands.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)).then(x.2.cmp(&y.2)));
        let mut count = self.live_vertices();
        for &(_, a, b, t, i) in &cands {
            if count <= limit {
                break;
            }
            if self.topo.vtri[a as usize] == NONE || self.topo.vtri[b as usize] == NONE {
                continue;
            }
            if self.ratio(a, b) >= threshold {
                continue;
            }
            let (r, k) = if self.fixed[a as usize] {
                (b, a)
            } else if self.fixed[b as usize] || a < b {
                (a, b)
            } else {
                (b, a)
            };
            if self.try_collapse(r, k, (a, b, t, i)) {
                self.collapses += 1;
                count -= 1;
            }
        }
    }

    /// Collapses `r` into `k` if the link condition holds and the result is valid in both
    /// shapes, with no new edge too long and the local smallest angle not made bad.
    fn try_collapse(&mut self, r: u32, k: u32, hint: (u32, u32, u32, usize)) -> bool {
        let mut ring_r = std::mem::take(&mut self.ring_a);
        let mut ring_k = std::mem::take(&mut self.ring_b);
        let ok = self.collapse_with(r, k, hint, &mut ring_r, &mut ring_k);
        self.ring_a = ring_r;
        self.ring_b = ring_k;
        ok
    }

    fn collapse_with(
        &mut self,
        r: u32,
        k: u32,
        (ha, hb, ht, hi): (u32, u32, u32, usize),
        ring_r: &mut Vec<(u32, u8)>,
        ring_k: &mut Vec<(u32, u8)>,
    ) -> bool {
        // The half-edge r → k, from where the candidate edge was seen if it is still there.
        let topo = &self.topo;
        let still = topo.alive[ht as usize]
            && topo.tri[ht as usize][next(hi)] == ha
            && topo.tri[ht as usize][prev(hi)] == hb;
        let found = if still && ha == r {
            Some((ht, hi))
        } else if still && topo.adj[ht as usize][hi] != NONE {
            let u = topo.adj[ht as usize][hi];
            Some((u, (topo.corner(u, hb) + 2) % 3))
        } else {
            topo.find_halfedge(r, k, ring_r)
        };
        let Some((t, i)) = found else {
            return false;
        };
        let u = self.topo.adj[t as usize][i];
        if u == NONE {
            return false;
        }
        let boundary_r = self.topo.ring(r, ring_r);
        if boundary_r {
            return false;
        }
        let boundary_k = self.topo.ring(k, ring_k);
        // Link condition: r and k share exactly the two opposite vertices.
        self.stamp = self.stamp.wrapping_add(1);
        if self.stamp == 0 {
            self.mark.iter_mut().for_each(|m| *m = 0);
            self.stamp = 1;
        }
        let mut verts = std::mem::take(&mut self.verts);
        self.topo.ring_vertices(ring_r, false, &mut verts);
        for &v in &verts {
            self.mark[v as usize] = self.stamp;
        }
        self.topo.ring_vertices(ring_k, boundary_k, &mut verts);
        let common = verts
            .iter()
            .filter(|&&v| self.mark[v as usize] == self.stamp)
            .count();
        self.verts = verts;
        if common != 2 {
            return false;
        }
        // Old local quality (both shapes), over every triangle that changes or dies.
        let mut old = f64::INFINITY;
        for &(s, _) in ring_r.iter().chain(ring_k.iter()) {
            old = old.min(self.tq(s));
        }
        let movable = !self.fixed[k as usize];
        let mut chosen = vec![DVec2::ZERO; self.pos.len()];
        let mut worst_new = f64::INFINITY;
        for (s, slot) in chosen.iter_mut().enumerate() {
            let pk = self.pos[s][k as usize];
            let pr = self.pos[s][r as usize];
            let (sk, sr) = (self.vsize[s][k as usize], self.vsize[s][r as usize]);
            let cands: &[(DVec2, f64)] = if movable {
                &[(0.5 * (pk + pr), 0.5 * (sk + sr)), (pk, sk), (pr, sr)]
            } else {
                &[(pk, sk)]
            };
            let mut best = (f64::NEG_INFINITY, pk);
            for &(p, size) in cands {
                let q = self.collapse_quality(s, r, k, (p, size), t, u, ring_r, ring_k, movable);
                if q > best.0 {
                    best = (q, p);
                }
            }
            if best.0 <= 0.0 {
                return false;
            }
            *slot = best.1;
            worst_new = worst_new.min(best.0);
        }
        if worst_new < old.min(COLLAPSE_SIN) {
            return false;
        }
        for (s, p) in chosen.into_iter().enumerate() {
            if p != self.pos[s][k as usize] {
                self.pos[s][k as usize] = p;
                self.vsize[s][k as usize] = self.size(s, p);
            }
        }
        self.topo.collapse(t, i, ring_r);
        for &(x, _) in ring_r.iter().chain(if movable { &ring_k[..] } else { &[] }) {
            if x != t && x != u {
                self.mark_dirty(x);
            }
        }
        true
    }

    /// Smallest quality in shape `s` of the triangles around `r` and `k` after collapsing `r`
    /// into `k` placed at `p` (-1 if one is invalid or a new edge is too long).
    #[allow(clippy::too_many_arguments)]
    fn collapse_quality(
        &self,
        s: usize,
        r: u32,
        k: u32,
        (p, size_p): (DVec2, f64),
        t: u32,
        u: u32,
        ring_r: &[(u32, u8)],
        ring_k: &[(u32, u8)],
        movable: bool,
    ) -> f64 {
        let pos = &self.pos[s];
        let f = self.floor[s];
        let mut q = f64::INFINITY;
        let rings: &[&[(u32, u8)]] = if movable {
            &[ring_r, ring_k]
        } else {
            &[ring_r]
        };
        for (ring, was) in rings.iter().zip([r, k]) {
            let was_p = pos[was as usize];
            for &(tt, ci) in ring.iter() {
                if tt == t || tt == u {
                    continue;
                }
                let tri = self.topo.tri[tt as usize];
                let ci = ci as usize;
                let (b, c) = (tri[next(ci)], tri[prev(ci)]);
                let qq = tri_quality(p, pos[b as usize], pos[c as usize], f);
                if qq <= 0.0 {
                    return -1.0;
                }
                q = q.min(qq);
                // New (or moved) edges from k must not be too long, unless no longer than
                // the edge they replace (crowded input meshes have long edges everywhere).
                for x in [b, c] {
                    if x != k && x != r {
                        let pq = pos[x as usize];
                        let len = (pq - p).length();
                        let size = 0.5 * (size_p + self.vsize[s][x as usize]);
                        if len > SPLIT_RATIO * size && len > (pq - was_p).length() {
                            return -1.0;
                        }
                    }
                }
            }
        }
        q
    }

    /// `sweeps` smoothing sweeps of each shape (see [`Smoother`]); the rings are gathered once,
    /// since smoothing does not change the connectivity.
    /// `search` adds the compass search for poor vertices (the last rounds only: earlier ones
    /// are followed by remeshing anyway).
    fn smooth(&mut self, sweeps: usize, search: bool) {
        if sweeps == 0 {
            return;
        }
        let sm = self.gather_rings();
        let nv = self.topo.vtri.len();
        // The shapes are smoothed independently (each in its fixed sequential order), so
        // they run in parallel without changing the result.
        let run = |pos: &mut Vec<DVec2>, floor: f64| {
            let mut moved = vec![false; sm.verts.len()];
            // Vertices whose ring did not move since their last visit stay where they are.
            let mut active = vec![true; nv];
            let mut moves = 0;
            for _ in 0..sweeps {
                moves += sm.sweep(pos, floor, &mut moved, &mut active, search);
            }
            (moved, moves)
        };
        let moved = self.per_shape(run);
        self.mark_moved(&sm, &moved);
    }

    /// Runs `run` on every shape's positions (with its area floor) in parallel, adds up the
    /// moves, and returns which ring entries moved in any shape.
    fn per_shape(
        &mut self,
        run: impl Fn(&mut Vec<DVec2>, f64) -> (Vec<bool>, usize) + Sync,
    ) -> Vec<bool> {
        let floor = &self.floor;
        let results: Vec<(Vec<bool>, usize)> = self
            .pos
            .par_iter_mut()
            .zip(floor.par_iter())
            .map(|(p, &f)| run(p, f))
            .collect();
        let mut moved: Vec<bool> = Vec::new();
        for (m, k) in results {
            self.moves += k;
            if moved.is_empty() {
                moved = m;
            } else {
                moved.iter_mut().zip(&m).for_each(|(a, b)| *a = *a || *b);
            }
        }
        moved
    }

    /// Global redistribution of each shape's interior vertices: the harmonic (Tutte 1963,
    /// uniform weights) positions for the current connectivity and boundary are solved for by
    /// conjugate gradients, and each vertex then moves towards its target as far as (full,
    /// half or a quarter of the way) its one-ring stays valid. Local smoothing alone needs
    /// O(n) sweeps to undo the initial mesh's global crowding; this takes a few.
    fn relax(&mut self, sweeps: usize) {
        let sm = self.gather_rings();
        let n = sm.verts.len();
        if n == 0 {
            return;
        }
        let mut index = vec![u32::MAX; self.topo.vtri.len()];
        for (k, &v) in sm.verts.iter().enumerate() {
            index[v as usize] = k as u32;
        }
        let run = |pos: &mut Vec<DVec2>, floor: f64| {
            let mut moved = vec![false; n];
            let mut moves = 0;
            let target = harmonic(&sm, &index, pos);
            for _ in 0..sweeps {
                let mut lo = 0;
                for (k, &v) in sm.verts.iter().enumerate() {
                    let hi = sm.start[k] as usize;
                    let row = &sm.pairs[lo..hi];
                    lo = hi;
                    let old = pos[v as usize];
                    let goal = target[k];
                    if !goal.is_finite() || goal == old {
                        continue;
                    }
                    for t in [1.0, 0.5, 0.25] {
                        let p = old + t * (goal - old);
                        let ok = row.iter().all(|&[b, c]| {
                            tri_quality(p, pos[b as usize], pos[c as usize], floor) > 0.0
                        });
                        if ok {
                            pos[v as usize] = p;
                            moved[k] = true;
                            moves += 1;
                            break;
                        }
                    }
                }
            }
            (moved, moves)
        };
        // Independent per shape, so in parallel without changing the result.
        let moved = self.per_shape(run);
        self.mark_moved(&sm, &moved);
    }

    fn mark_moved(&mut self, sm: &Smoother, moved: &[bool]) {
        for (k, _) in sm.verts.iter().enumerate() {
            if moved[k] {
                let (lo, hi) = (if k == 0 { 0 } else { sm.start[k - 1] }, sm.start[k]);
                for e in lo..hi {
                    let t = sm.slots[e as usize];
                    self.mark_dirty(t);
                }
            }
        }
    }

    /// The one-rings of the free interior vertices (connectivity only).
    fn gather_rings(&mut self) -> Smoother {
        let mut sm = Smoother::default();
        let mut ring = std::mem::take(&mut self.ring_a);
        for v in 0..self.topo.vtri.len() as u32 {
            if self.fixed[v as usize] || self.topo.vtri[v as usize] == NONE {
                continue;
            }
            if self.topo.ring(v, &mut ring) {
                continue;
            }
            sm.verts.push(v);
            for &(t, ci) in &ring {
                let tri = self.topo.tri[t as usize];
                let ci = ci as usize;
                sm.pairs.push([tri[next(ci)], tri[prev(ci)]]);
                sm.slots.push(t);
            }
            sm.start.push(sm.pairs.len() as u32);
        }
        self.ring_a = ring;
        sm
    }

    /// Writes the live mesh back, renumbered: boundary first (unchanged), then Steiner
    /// vertices in order of first use by the triangles in slot order.
    fn write_back(&self, mesh: &mut CompatibleShapes) {
        let n = self.topo.vtri.len();
        let b = self.boundary;
        let mut map = vec![u32::MAX; n];
        for (v, m) in map.iter_mut().enumerate().take(b) {
            *m = v as u32;
        }
        let mut positions: Vec<Vec<DVec2>> = self.pos.iter().map(|p| p[..b].to_vec()).collect();
        let mut triangles = Vec::new();
        for tri in self.topo.live_triangles() {
            let mut out = [0usize; 3];
            for (o, &v) in out.iter_mut().zip(&tri) {
                if map[v as usize] == u32::MAX {
                    map[v as usize] = positions[0].len() as u32;
                    for (dst, p) in positions.iter_mut().zip(&self.pos) {
                        dst.push(p[v as usize]);
                    }
                }
                *o = map[v as usize] as usize;
            }
            triangles.push(out);
        }
        mesh.positions = positions;
        mesh.triangles = triangles;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::input::meshing::quality::{Quality, quality};
    use crate::input::meshing::testkit::*;

    /// Fan of two fixture rings resampled to `n` points, refined by `steps` random splits.
    fn region_pair(a: &str, b: &str, n: usize, steps: usize) -> CompatibleMesh {
        let ra = resample(&outer_ccw(a), n);
        let rb = resample(&outer_ccw(b), n);
        let ca = kernel_point(&ra).expect("star-shaped a");
        let cb = kernel_point(&rb).expect("star-shaped b");
        let mut m = star_fan(&ra, ca, &rb, cb);
        let mut rng = Rng(n as u64 * 7919 + steps as u64);
        refine_random(&mut m, &mut rng, steps);
        m
    }

    /// Wall and process CPU time per run of the bench cases (run with `--ignored
    /// --nocapture`; the CPU figure counts the smoothing thread too).
    #[test]
    #[ignore]
    fn timing() {
        let m0 = region_pair("icon-heart", "icon-star", 500, 3000);
        let opts = ImproveOptions {
            vertices: 2000,
            ..ImproveOptions::default()
        };
        let runs = 20;
        let (c0, t0) = (process_cpu_seconds(), std::time::Instant::now());
        for _ in 0..runs {
            let mut m = m0.clone();
            improve(&mut m, &opts).expect("valid");
        }
        let (cpu, wall) = (process_cpu_seconds() - c0, t0.elapsed().as_secs_f64());
        println!(
            "fan heart-star 500 → 2000: wall {:.1} ms, cpu {:.1} ms per run",
            wall * 1e3 / runs as f64,
            cpu * 1e3 / runs as f64
        );
    }

    /// Quality before/after, counts and CPU time of one pair; returns the after figures.
    fn run_pair(
        a: &str,
        b: &str,
        n: usize,
        steps: usize,
        want: usize,
    ) -> (Quality, Quality, usize) {
        let before = region_pair(a, b, n, steps);
        let mut m = before.clone();
        let opts = ImproveOptions {
            vertices: want,
            ..ImproveOptions::default()
        };
        let c0 = thread_cpu_seconds();
        let rep = improve(&mut m, &opts).expect("valid input");
        let cpu = (thread_cpu_seconds() - c0) * 1e3;
        assert_valid_like(&before, &m);
        let q0 = [&before.source, &before.target].map(|p| quality(p, &before.triangles));
        let q = [&m.source, &m.target].map(|p| quality(p, &m.triangles));
        println!(
            "{a} ↔ {b} (n={n}): V {} → {} (want {want}), cpu {cpu:.1} ms | before p5 {:.1}/{:.1} min {:.2}/{:.2} | after p5 {:.1}/{:.1} median {:.1}/{:.1} min {:.2}/{:.2} under 2°: {}/{}",
            rep.vertices_before,
            rep.vertices_after,
            q0[0].p5_angle,
            q0[1].p5_angle,
            q0[0].min_angle,
            q0[1].min_angle,
            q[0].p5_angle,
            q[1].p5_angle,
            q[0].median_angle,
            q[1].median_angle,
            q[0].min_angle,
            q[1].min_angle,
            q[0].below_2,
            q[1].below_2
        );
        (q[0], q[1], rep.vertices_after)
    }

    /// The brief's targets on fixture pairs (fans refined into thin triangles): the median
    /// pair's 5th-percentile smallest angle is at least 20° in both shapes, no triangle is
    /// under 2°, and the vertex count is within 15 % of the request.
    #[test]
    fn targets_on_fixture_pairs() {
        let pairs = [
            ("icon-heart", "icon-star"),
            ("icon-egg", "icon-lightning"),
            ("icon-cloud", "icon-star"),
            ("glyph-O", "icon-heart"),
            ("icon-shield", "icon-droplet"),
            ("icon-chat", "icon-hexagon"),
        ];
        for (n, steps, want) in [(200, 400, 600), (500, 3000, 2000)] {
            let mut p5 = [Vec::new(), Vec::new()];
            for (a, b) in pairs {
                let (qs, qt, v) = run_pair(a, b, n, steps, want);
                assert_eq!((qs.below_2, qt.below_2), (0, 0), "{a} ↔ {b}: a sliver");
                assert_eq!((qs.inverted, qt.inverted), (0, 0));
                let off = (v as f64 - want as f64).abs() / want as f64;
                assert!(off <= 0.15, "{a} ↔ {b}: {v} vertices for {want}");
                p5[0].push(qs.p5_angle);
                p5[1].push(qt.p5_angle);
            }
            for p in &mut p5 {
                p.sort_by(f64::total_cmp);
                let median = p[p.len() / 2 - 1].min(p[p.len() / 2]);
                assert!(median >= 20.0, "median pair p5 {median:.1}° (all: {p:?})");
            }
        }
    }

    /// Two concentric annuli (a glyph-like shape with a hole), radially different in the two
    /// shapes, triangulated as a strip and refined.
    fn annulus_pair(n: usize, rng: &mut Rng) -> CompatibleMesh {
        let mut source = Vec::new();
        let mut target = Vec::new();
        let angle = |i: usize| std::f64::consts::TAU * i as f64 / n as f64;
        let radial = |t: f64, r: f64| DVec2::new(t.cos(), t.sin()) * r;
        // Outer ring counter-clockwise, then the hole clockwise (hole vertex n + k sits at
        // angle index n - 1 - k).
        // Smooth but different radial profiles, the target stretched 2:1 with an off-centre
        // hole.
        let ro = |t: f64| 1.0 + 0.15 * (3.0 * t).sin();
        let ri = |t: f64| 0.4 + 0.1 * (2.0 * t).cos();
        for i in 0..n {
            source.push(radial(angle(i), 1.0));
            target.push(radial(angle(i), ro(angle(i))) * DVec2::new(2.0, 1.0));
        }
        for k in 0..n {
            let i = n - 1 - k;
            source.push(radial(angle(i), 0.5));
            target
                .push(radial(angle(i), ri(angle(i))) * DVec2::new(2.0, 1.0) + DVec2::new(0.3, 0.1));
        }
        let hole = |i: usize| n + (n - 1 - i % n);
        let mut triangles = Vec::new();
        for i in 0..n {
            let j = (i + 1) % n;
            triangles.push([i, j, hole(i)]);
            triangles.push([hole(i), j, hole(j)]);
        }
        let mut m = CompatibleMesh {
            source,
            target,
            triangles,
            boundary: 2 * n,
        };
        refine_random(&mut m, rng, 3 * n);
        m
    }

    #[test]
    fn annulus_keeps_its_hole_and_improves() {
        let mut rng = Rng(42);
        let before = annulus_pair(120, &mut rng);
        let mut m = before.clone();
        let rep = improve(&mut m, &ImproveOptions::default()).expect("valid");
        assert_valid_like(&before, &m);
        for p in [&m.source, &m.target] {
            let q = quality(p, &m.triangles);
            assert!(q.p5_angle >= 20.0 && q.below_2 == 0, "{q:?}");
        }
        let before_q = quality(&before.source, &before.triangles);
        assert!(
            before_q.p5_angle < 5.0,
            "the input should be poor: {before_q:?}"
        );
        assert!(
            rep.collapses > 0 && rep.flips > 0 && rep.moves > 0,
            "{rep:?}"
        );
        let v = m.source.len() as f64;
        assert!((v - 600.0).abs() <= 90.0, "{v} vertices");
    }

    #[test]
    fn deterministic_bit_for_bit() {
        let m0 = region_pair("icon-heart", "icon-star", 150, 300);
        let opts = ImproveOptions::default();
        let mut a = m0.clone();
        let mut b = m0.clone();
        let ra = improve(&mut a, &opts).expect("valid");
        let rb = improve(&mut b, &opts).expect("valid");
        assert_eq!(ra, rb);
        assert_eq!(a, b);
        let bits = |m: &CompatibleMesh| {
            m.source
                .iter()
                .chain(&m.target)
                .flat_map(|p| [p.x.to_bits(), p.y.to_bits()])
                .collect::<Vec<_>>()
        };
        assert_eq!(bits(&a), bits(&b));
        // The result is not the input, and improving it again keeps it valid.
        assert_ne!(a, m0);
        let mut c = a.clone();
        improve(&mut c, &opts).expect("valid");
        assert_valid_like(&a, &c);
    }

    #[test]
    fn slivery_fan_of_a_regular_polygon_is_repaired() {
        // 300 boundary points on a circle and on an ellipse, one fan vertex: 1.2° apex angles.
        let n = 300;
        let ring = |sx: f64| -> Vec<DVec2> {
            (0..n)
                .map(|i| {
                    let t = std::f64::consts::TAU * i as f64 / n as f64;
                    DVec2::new(sx * t.cos(), t.sin())
                })
                .collect()
        };
        let before = star_fan(&ring(1.0), DVec2::ZERO, &ring(3.0), DVec2::new(0.5, 0.0));
        let q0 = quality(&before.source, &before.triangles);
        assert!(q0.min_angle < 1.3);
        let mut m = before.clone();
        improve(
            &mut m,
            &ImproveOptions {
                vertices: 1000,
                ..ImproveOptions::default()
            },
        )
        .expect("valid");
        assert_valid_like(&before, &m);
        for p in [&m.source, &m.target] {
            let q = quality(p, &m.triangles);
            assert!(q.p5_angle >= 20.0 && q.min_angle >= 2.0, "{q:?}");
        }
    }

    #[test]
    fn invalid_inputs_are_refused_and_left_alone() {
        let ring: Vec<DVec2> = (0..6)
            .map(|i| {
                let t = std::f64::consts::TAU * i as f64 / 6.0;
                DVec2::new(t.cos(), t.sin())
            })
            .collect();
        let good = star_fan(&ring, DVec2::ZERO, &ring, DVec2::new(0.1, 0.0));
        let opts = ImproveOptions::default();
        let mut m = good.clone();
        m.target.pop();
        assert!(matches!(
            improve(&mut m, &opts),
            Err(ImproveError::LengthMismatch {
                source_len: 7,
                target_len: 6
            })
        ));
        let mut m = good.clone();
        m.target[6] = DVec2::new(5.0, 0.0); // the fan vertex outside: some triangles flip
        let before = m.clone();
        let e = improve(&mut m, &opts).expect_err("inverted in the target");
        assert!(
            matches!(
                e,
                ImproveError::NotPositive {
                    shape: "target",
                    ..
                }
            ),
            "{e}"
        );
        assert!(e.to_string().contains("target"));
        assert_eq!(m, before, "a refused mesh is unchanged");
        let mut m = good.clone();
        m.triangles.push([6, 0, 1]);
        assert!(matches!(
            improve(&mut m, &opts),
            Err(ImproveError::NonManifoldEdge { .. })
        ));
        let mut m = good.clone();
        m.triangles[0][1] = 99;
        assert!(matches!(
            improve(&mut m, &opts),
            Err(ImproveError::IndexOutOfRange {
                triangle: 0,
                index: 99,
                ..
            })
        ));
        let mut m = good.clone();
        m.source[3].x = f64::NAN;
        assert!(matches!(
            improve(&mut m, &opts),
            Err(ImproveError::NonFinite {
                vertex: 3,
                shape: "source"
            })
        ));
        let mut m = good;
        m.boundary = 8;
        assert!(matches!(
            improve(&mut m, &opts),
            Err(ImproveError::BoundaryTooLarge { .. })
        ));
    }

    #[test]
    fn degenerate_sizes_are_handled() {
        // No triangles: nothing to do, the boundary stays.
        let mut m = CompatibleMesh {
            source: vec![DVec2::ZERO, DVec2::X],
            target: vec![DVec2::ZERO, DVec2::Y],
            triangles: Vec::new(),
            boundary: 2,
        };
        let rep = improve(&mut m, &ImproveOptions::default()).expect("empty is valid");
        assert_eq!((rep.vertices_after, m.triangles.len()), (2, 0));
        // One triangle: no interior edge, so nothing can change.
        let one = CompatibleMesh {
            source: vec![DVec2::ZERO, DVec2::X, DVec2::Y],
            target: vec![DVec2::ZERO, DVec2::new(5.0, 0.0), DVec2::new(0.0, 0.1)],
            triangles: vec![[0, 1, 2]],
            boundary: 3,
        };
        let mut m = one.clone();
        improve(&mut m, &ImproveOptions::default()).expect("valid");
        assert_eq!(m, one);
        // A Steiner vertex nobody uses is dropped by the renumbering.
        let mut m = one.clone();
        m.source.push(DVec2::splat(0.2));
        m.target.push(DVec2::splat(0.2));
        improve(&mut m, &ImproveOptions::default()).expect("valid");
        assert_eq!(m, one);
    }

    #[test]
    fn vertex_count_follows_the_request() {
        let m0 = region_pair("glyph-O", "icon-egg", 200, 400);
        for want in [800, 1500, 3000] {
            let mut m = m0.clone();
            improve(
                &mut m,
                &ImproveOptions {
                    vertices: want,
                    ..ImproveOptions::default()
                },
            )
            .expect("valid");
            let v = m.source.len() as f64;
            assert!((v / want as f64 - 1.0).abs() <= 0.15, "{v} for {want}");
        }
        // A request under what the boundary allows gives the coarsest graded mesh: fewer than
        // twice the 200 boundary vertices.
        let mut m = m0.clone();
        improve(
            &mut m,
            &ImproveOptions {
                vertices: 0,
                ..ImproveOptions::default()
            },
        )
        .expect("valid");
        assert!(m.source.len() < 400, "{}", m.source.len());
        assert_valid_like(&m0, &m);
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]
        /// Random valid compatible meshes (random star-shaped pairs, fanned and refined into
        /// thin triangles) stay valid for any options.
        #[test]
        fn random_meshes_stay_valid(
            seed in 0u64..1_000_000,
            n in 4usize..40,
            steps in 0usize..200,
            vertices in 0usize..1500,
            iterations in 0usize..12,
            sweeps in 0usize..4,
            grading in -1.0f64..5.0,
            area_floor in -1e-3f64..1e-2,
            scale in 1e-3f64..1e3,
        ) {
            let mut rng = Rng(seed);
            let a = random_star(&mut rng, n, 0.2);
            let b: Vec<DVec2> = random_star(&mut rng, n, 0.05)
                .into_iter()
                .map(|p| p * DVec2::new(scale, 0.7 * scale) + DVec2::new(3.0, -1.0))
                .collect();
            let mut m = star_fan(&a, DVec2::ZERO, &b, DVec2::new(3.0, -1.0));
            refine_random(&mut m, &mut rng, steps);
            let before = m.clone();
            let opts = ImproveOptions { vertices, iterations, smoothing_sweeps: sweeps, grading, area_floor };
            improve(&mut m, &opts).expect("valid input");
            assert_valid_like(&before, &m);
        }
    }
}
