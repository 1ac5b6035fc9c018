//! The built-in plane examples: small, deterministic meshes whose target is the source passed
//! through a known smooth, orientation-preserving map (listed in the registry of
//! [`crate::input::builtin`]).
//!
//! Every example is built from scratch on each call (no caching) and is identical between
//! calls. Their validity (every triangle counter-clockwise in both shapes, every vertex used, one
//! connected mesh) is an invariant checked by this module's tests, so `validated` builds with
//! `expect`: a failure there is a bug in this file, never a user error.

use std::collections::{BTreeMap, BTreeSet};
use std::f64::consts::{PI, TAU};
use std::ops::Range;

use glam::DVec2;

use crate::mesh::pair::{Pair, Triangle};

/// A plane example before validation: (source, triangles, target).
pub(super) type Shapes = (Vec<DVec2>, Vec<Triangle>, Vec<DVec2>);

/// `bar-bend-90`.
pub(super) fn bar_bend_90() -> Shapes {
    bar_bend(90f64.to_radians())
}

/// `bar-bend-180`.
pub(super) fn bar_bend_180() -> Shapes {
    bar_bend(PI)
}

/// `bar-bend-300`.
pub(super) fn bar_bend_300() -> Shapes {
    bar_bend(300f64.to_radians())
}

/// `disk-twist`.
pub(super) fn disk_twist() -> Shapes {
    let m = disk_mesh(DISK_RINGS);
    let target = m.points.iter().map(|&p| twist(p)).collect();
    (m.points, m.triangles, target)
}

/// `disk-squash`.
pub(super) fn disk_squash() -> Shapes {
    let m = disk_mesh(DISK_RINGS);
    let target = m.points.iter().map(|&p| squash(p)).collect();
    (m.points, m.triangles, target)
}

/// `figure-arm`.
pub(super) fn figure_arm() -> Shapes {
    let m = figure_mesh();
    let target = m.points.iter().map(|&p| raise_arm(p)).collect();
    (m.points, m.triangles, target)
}

/// `square-rotate-150`.
pub(super) fn square_rotate_150() -> Shapes {
    let m = grid_mesh(0..6, 0..6, DVec2::splat(-1.0), 1.0 / 3.0, |_, _| true);
    let turn = DVec2::from_angle(SQUARE_TURN);
    let target = m.points.iter().map(|&p| turn.rotate(p)).collect();
    (m.points, m.triangles, target)
}

/// The validated pair of a plane example called `name`; the examples' validity is this
/// module's tested invariant, so a failure is a bug here, never a user error.
pub(super) fn validated(name: &str, (source, triangles, target): Shapes) -> Pair {
    let pair = Pair::new(Some(name.to_owned()), source, target, triangles);
    pair.unwrap_or_else(|e| panic!("built-in example '{name}' is invalid: {e}"))
}

/// A triangle mesh in the plane (one shape, before a target is made from it).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Mesh {
    /// Vertex positions.
    pub(crate) points: Vec<DVec2>,
    /// Counter-clockwise triangles.
    pub(crate) triangles: Vec<Triangle>,
}

/// A mesh of the cells (i, j) ∈ `cols` × `rows` for which `inside(i, j)` holds.
///
/// Cell (i, j) is the square `origin + size·([i, i+1] × [j, j+1])`. Vertices are the cells'
/// corners, each once, numbered row-major (by j, then i). Each cell becomes two
/// counter-clockwise triangles split along the diagonal through (i, j) when i + j is even and
/// through (i+1, j) when it is odd: the pattern is mirror-symmetric about any grid line, so a
/// bend either way meets the same mesh. Triangles are listed cell by cell, row-major.
pub(crate) fn grid_mesh(
    cols: Range<i32>,
    rows: Range<i32>,
    origin: DVec2,
    size: f64,
    inside: impl Fn(i32, i32) -> bool,
) -> Mesh {
    let cells: Vec<(i32, i32)> = rows
        .flat_map(|j| cols.clone().map(move |i| (i, j)))
        .filter(|&(i, j)| inside(i, j))
        .collect();
    // Corners keyed (j, i) so the set's order is row-major.
    let corners: BTreeSet<(i32, i32)> = cells
        .iter()
        .flat_map(|&(i, j)| [(j, i), (j, i + 1), (j + 1, i), (j + 1, i + 1)])
        .collect();
    let index: BTreeMap<(i32, i32), usize> =
        corners.iter().enumerate().map(|(k, &c)| (c, k)).collect();
    let points = corners
        .iter()
        .map(|&(j, i)| origin + size * DVec2::new(f64::from(i), f64::from(j)))
        .collect();
    let mut triangles = Vec::with_capacity(2 * cells.len());
    for &(i, j) in &cells {
        // a b / c d: c = (i, j) lower left, d lower right, a upper left, b upper right.
        let c = index[&(j, i)];
        let d = index[&(j, i + 1)];
        let a = index[&(j + 1, i)];
        let b = index[&(j + 1, i + 1)];
        if (i + j).rem_euclid(2) == 0 {
            triangles.push([c, d, b]);
            triangles.push([c, b, a]);
        } else {
            triangles.push([c, d, a]);
            triangles.push([d, b, a]);
        }
    }
    Mesh { points, triangles }
}

// ---------------------------------------------------------------------------------------------
// Bars

/// The bar's length L (along x, from 0 to L).
const BAR_LENGTH: f64 = 10.0;
/// The bar's half-width (y from −1 to 1).
const BAR_HALF_WIDTH: f64 = 1.0;
/// Cells along the bar; across it there are 4, so cells are 0.5 × 0.5.
const BAR_CELLS: i32 = 20;

/// The straight bar and its bend by `phi` radians, as (source, triangles, target).
fn bar_bend(phi: f64) -> (Vec<DVec2>, Vec<Triangle>, Vec<DVec2>) {
    bar_bend_cells(BAR_CELLS, phi)
}

/// The bar of the `bar-bend-*` examples at another resolution: `cells` square cells along it
/// (and `cells / 5` across, at least 1), bent by `degrees` (in (0, 360)). Used to test and
/// benchmark the methods on finer meshes: 500 cells give 501 × 101 = 50,601 vertices.
pub fn bent_bar(cells: u32, degrees: f64) -> Option<Pair> {
    let cells = i32::try_from(cells).ok().filter(|c| *c >= 5)?;
    if !(degrees > 0.0 && degrees < 360.0) {
        return None;
    }
    let (source, triangles, target) = bar_bend_cells(cells, degrees.to_radians());
    Pair::new(
        Some(format!("bar-{cells}-bend-{degrees}")),
        source,
        target,
        triangles,
    )
    .ok()
}

/// [`bar_bend`] with `cells` cells along the bar.
fn bar_bend_cells(cells: i32, phi: f64) -> (Vec<DVec2>, Vec<Triangle>, Vec<DVec2>) {
    let size = BAR_LENGTH / f64::from(cells);
    let across = ((2.0 * BAR_HALF_WIDTH / size).round() as i32).max(1);
    let m = grid_mesh(
        0..cells,
        0..across,
        DVec2::new(0.0, -BAR_HALF_WIDTH),
        size,
        |_, _| true,
    );
    let target = m.points.iter().map(|&p| bend(p, phi)).collect();
    (m.points, m.triangles, target)
}

/// The bar point p = (u, v) bent into an arc of total angle φ about the bar's middle.
///
/// With R = L/φ and θ = (u − L/2)/R: q = (L/2, R) + (R − v)(sin θ, −cos θ). The middle
/// cross-section u = L/2 stays put, both halves curl toward +y symmetrically (so source and
/// target overlap around the middle), the centre line v = 0 keeps its length L, and the
/// Jacobian determinant is (R − v)/R > 0 for v < R (R ≥ L/(2π) > 1 = the half-width).
fn bend(p: DVec2, phi: f64) -> DVec2 {
    let r = BAR_LENGTH / phi;
    let theta = (p.x - 0.5 * BAR_LENGTH) / r;
    let (sin, cos) = theta.sin_cos();
    DVec2::new(0.5 * BAR_LENGTH, r) + (r - p.y) * DVec2::new(sin, -cos)
}

// ---------------------------------------------------------------------------------------------
// Disks

/// Rings of the disk mesh: ring k (k = 1..=K) has radius k/K and 6k vertices.
const DISK_RINGS: usize = 8;
/// The twist at the rim, Θ (radians).
const TWIST: f64 = 90.0 * PI / 180.0;
/// The squash's axis scales (x, y), applied before its turn.
const SQUASH_SCALE: DVec2 = DVec2::new(1.6, 0.55);
/// The squash's turn (radians), applied after its scaling.
const SQUASH_TURN: f64 = 10.0 * PI / 180.0;

/// The unit disk: a centre vertex and `rings` concentric rings, ring k of radius k/K with 6k
/// vertices at angles 2πj/(6k), j = 0..6k.
///
/// The centre is fanned to ring 1; consecutive rings are stitched by merging them by angle
/// (always advance the ring whose next vertex has the smaller angle, compared exactly as
/// fractions of a turn; ties advance the outer ring), giving 6(2k − 1) triangles between rings
/// k − 1 and k: 1 + 3K(K + 1) vertices and 6K² triangles in all.
fn disk_mesh(rings: usize) -> Mesh {
    let mut points = vec![DVec2::ZERO];
    let mut start = vec![0usize];
    for k in 1..=rings {
        start.push(points.len());
        let n = 6 * k;
        let r = k as f64 / rings as f64;
        for j in 0..n {
            points.push(r * DVec2::from_angle(TAU * j as f64 / n as f64));
        }
    }
    let mut triangles = Vec::with_capacity(6 * rings * rings);
    if rings >= 1 {
        for j in 0..6 {
            triangles.push([0, start[1] + j, start[1] + (j + 1) % 6]);
        }
    }
    for k in 2..=rings {
        let (ni, no) = (6 * (k - 1), 6 * k);
        let inner = |a: usize| start[k - 1] + a % ni;
        let outer = |b: usize| start[k] + b % no;
        let (mut a, mut b) = (0, 0);
        while a < ni || b < no {
            // Next angles are (a+1)/ni and (b+1)/no turns.
            let advance_inner = b == no || (a < ni && (a + 1) * no < (b + 1) * ni);
            if advance_inner {
                // The inner edge runs counter-clockwise about the centre; the apex is outside it.
                triangles.push([inner(a), outer(b), inner(a + 1)]);
                a += 1;
            } else {
                triangles.push([outer(b), outer(b + 1), inner(a)]);
                b += 1;
            }
        }
    }
    Mesh { points, triangles }
}

/// The twist (r, α) → (r, α + Θr): a rotation about the centre by Θ·r.
///
/// In polar coordinates its Jacobian is [[1, 0], [Θ, 1]], of determinant 1: it preserves area
/// and orientation.
fn twist(p: DVec2) -> DVec2 {
    DVec2::from_angle(TWIST * p.length()).rotate(p)
}

/// The affine squash q = Rot(ψ)·diag(1.6, 0.55)·p, ψ = 10° (determinant 0.88 > 0).
fn squash(p: DVec2) -> DVec2 {
    DVec2::from_angle(SQUASH_TURN).rotate(SQUASH_SCALE * p)
}

// ---------------------------------------------------------------------------------------------
// Figure

/// x of the torso's right edge: the right shoulder joint.
const SHOULDER_X: f64 = 9.0;
/// y of the arms' centre line (arms span y 8..10).
const ARM_Y: f64 = 9.0;
/// The arm's length along its centre line over which the shoulder bends, J.
const JOINT: f64 = 3.0;
/// How far the right arm is raised, Φ (radians).
const RAISE: f64 = 100.0 * PI / 180.0;

/// The rigid turn of `square-rotate-150` (radians, counter-clockwise).
const SQUARE_TURN: f64 = 150.0 * PI / 180.0;

/// Whether unit cell (i, j) is part of the gingerbread figure (symmetric about x = 6.5).
///
/// Legs x 4..6 and 7..9 for y 0..4; torso x 4..9, y 4..10; arms x 0..4 and 9..13, y 8..10;
/// neck x 6..7, y 10..11; head x 5..8, y 11..14. Parts join through cell edges.
fn figure_cell(i: i32, j: i32) -> bool {
    let legs = (0..4).contains(&j) && ((4..6).contains(&i) || (7..9).contains(&i));
    let torso = (4..10).contains(&j) && (4..9).contains(&i);
    let arms = (8..10).contains(&j) && ((0..4).contains(&i) || (9..13).contains(&i));
    let neck = j == 10 && i == 6;
    let head = (11..14).contains(&j) && (5..8).contains(&i);
    legs || torso || arms || neck || head
}

/// The gingerbread figure on unit cells (106 vertices, 144 triangles).
fn figure_mesh() -> Mesh {
    grid_mesh(0..13, 0..14, DVec2::ZERO, 1.0, figure_cell)
}

/// The right arm raised by Φ: identity for u = x − x_shoulder ≤ 0, else with v = y − y_arm
/// and R = J/Φ a bend like the bar's (arc toward +y, pivot (x_shoulder, y_arm + R)):
/// q = pivot + (R − v)(sin(u/R), −cos(u/R)) for u ≤ J, continued straight along the end
/// tangent (cos Φ, sin Φ) for u > J.
///
/// Continuous (and C¹) at u = 0 and u = J; orientation-preserving since the bend's Jacobian
/// determinant is (R − v)/R > 0 (R ≈ 1.72 > the half-width 1) and the straight part is a rigid
/// motion. With Φ = 100° the tip ends up beside the head (x ≥ 9.5, head at x ≤ 8).
fn raise_arm(p: DVec2) -> DVec2 {
    let u = p.x - SHOULDER_X;
    if u <= 0.0 {
        return p;
    }
    let v = p.y - ARM_Y;
    let r = JOINT / RAISE;
    let pivot = DVec2::new(SHOULDER_X, ARM_Y + r);
    let on_arc = |theta: f64| {
        let (sin, cos) = theta.sin_cos();
        pivot + (r - v) * DVec2::new(sin, -cos)
    };
    if u <= JOINT {
        on_arc(u / r)
    } else {
        on_arc(RAISE) + (u - JOINT) * DVec2::from_angle(RAISE)
    }
}

// ---------------------------------------------------------------------------------------------
// Key sets (several poses of one mesh, for keyframe sequences and blends)

/// The bar of the `bar-bend-*` examples straight and then bent by each of `degrees` (non-zero),
/// as (triangles, poses): the poses of the built-in key sets `bar-keys` and `bar-four`.
pub(super) fn bar_poses(degrees: &[f64]) -> (Vec<Triangle>, Vec<Vec<DVec2>>) {
    let (source, triangles, _) = bar_bend(PI / 2.0);
    let mut poses = vec![source.clone()];
    for d in degrees {
        poses.push(source.iter().map(|&p| bend(p, d.to_radians())).collect());
    }
    (triangles, poses)
}

#[cfg(test)]
mod tests {
    use std::collections::{HashMap, HashSet};

    use super::*;
    use crate::input::builtin::{ALL, example};

    /// The plane examples' names, in order.
    fn names() -> impl Iterator<Item = &'static str> {
        ALL.iter().filter(|e| e.dimension() == 2).map(|e| e.name)
    }
    use crate::math::geometry::triangle_area;

    fn build(name: &str) -> Pair {
        example(name).unwrap_or_else(|| panic!("{name} is a built-in example"))
    }

    /// The index of the source vertex at `p` (exactly on the grid, up to rounding).
    fn at(pair: &Pair, p: DVec2) -> usize {
        let found: Vec<usize> = (0..pair.vertex_count())
            .filter(|&k| pair.source()[k].distance(p) < 1e-12)
            .collect();
        assert_eq!(found.len(), 1, "one source vertex at {p}");
        found[0]
    }

    /// The angle turning direction a into direction b, in (−π, π].
    fn turn(a: DVec2, b: DVec2) -> f64 {
        a.perp_dot(b).atan2(a.dot(b))
    }

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    #[test]
    fn registry_is_consistent() {
        let names: Vec<&str> = names().collect();
        assert_eq!(
            names,
            [
                "bar-bend-90",
                "bar-bend-180",
                "bar-bend-300",
                "disk-twist",
                "disk-squash",
                "figure-arm",
                "square-rotate-150"
            ]
        );
        assert!(example("no-such-example").is_none());
        assert!(example("").is_none());
    }

    #[test]
    fn every_example_is_valid_named_positive_connected_and_deterministic() {
        for name in names() {
            let pair = build(name);
            assert_eq!(pair.name(), Some(name));
            assert_eq!(build(name), pair, "{name} is deterministic");
            for (side, points) in [("source", pair.source()), ("target", pair.target())] {
                for (k, &t) in pair.triangles().iter().enumerate() {
                    let a = triangle_area(points, t);
                    assert!(a > 0.0, "{name}: triangle {k} has area {a} in the {side}");
                }
            }
            // Connected: flood over triangles sharing an edge.
            let tris = pair.triangles();
            let mut by_edge: HashMap<(usize, usize), Vec<usize>> = HashMap::new();
            for (k, t) in tris.iter().enumerate() {
                for e in 0..3 {
                    let (a, b) = (t[e], t[(e + 1) % 3]);
                    by_edge.entry((a.min(b), a.max(b))).or_default().push(k);
                }
            }
            assert!(
                by_edge.values().all(|ts| ts.len() <= 2),
                "{name} is manifold"
            );
            let mut seen = vec![false; tris.len()];
            let mut stack = vec![0];
            seen[0] = true;
            while let Some(k) = stack.pop() {
                for e in 0..3 {
                    let (a, b) = (tris[k][e], tris[k][(e + 1) % 3]);
                    for &n in &by_edge[&(a.min(b), a.max(b))] {
                        if !seen[n] {
                            seen[n] = true;
                            stack.push(n);
                        }
                    }
                }
            }
            assert!(seen.iter().all(|&s| s), "{name} is edge-connected");
            // A disk (no holes): V − E + F = 1.
            let euler = pair.vertex_count() as i64 - by_edge.len() as i64 + tris.len() as i64;
            assert_eq!(euler, 1, "{name} is a topological disk");
        }
    }

    #[test]
    fn grid_numbering_is_row_major_and_mesh_mirror_symmetric() {
        let pair = build("bar-bend-90");
        assert_eq!(pair.vertex_count(), 21 * 5);
        assert_eq!(pair.triangles().len(), 2 * 20 * 4);
        for (k, p) in pair.source().iter().enumerate() {
            let expect = DVec2::new(0.5 * (k % 21) as f64, -1.0 + 0.5 * (k / 21) as f64);
            assert_eq!(*p, expect, "vertex {k}");
        }
        // The edge set is unchanged by the reflections x → L − x and y → −y.
        let edges = |pair: &Pair, f: &dyn Fn(DVec2) -> DVec2| -> HashSet<(usize, usize)> {
            let mut out = HashSet::new();
            for t in pair.triangles() {
                for e in 0..3 {
                    let a = at(pair, f(pair.source()[t[e]]));
                    let b = at(pair, f(pair.source()[t[(e + 1) % 3]]));
                    out.insert((a.min(b), a.max(b)));
                }
            }
            out
        };
        let same = edges(&pair, &|p| p);
        assert_eq!(edges(&pair, &|p| DVec2::new(10.0 - p.x, p.y)), same);
        assert_eq!(edges(&pair, &|p| DVec2::new(p.x, -p.y)), same);
    }

    #[test]
    fn bars_bend_by_phi_and_keep_the_centre_line_length() {
        for (name, degrees) in [
            ("bar-bend-90", 90.0f64),
            ("bar-bend-180", 180.0),
            ("bar-bend-300", 300.0),
        ] {
            let phi = degrees.to_radians();
            let pair = build(name);
            let q = pair.target();
            let u = |i: usize| 0.5 * i as f64;
            let section = |i: usize| {
                q[at(&pair, DVec2::new(u(i), 1.0))] - q[at(&pair, DVec2::new(u(i), -1.0))]
            };
            // Cross-sections stay of width 2 and turn by φ in total, in equal steps.
            let mut total = 0.0;
            for i in 0..20 {
                assert!(close(section(i).length(), 2.0, 1e-12), "{name}");
                let step = turn(section(i), section(i + 1));
                assert!(close(step, phi / 20.0, 1e-12), "{name}: step {i}");
                total += step;
            }
            assert!(close(total, phi, 1e-9), "{name}: turned {total}");
            // The tangent at each end is normal to its cross-section; its turn is the same.
            let tangent = |i: usize| -section(i).perp();
            let end_turn = turn(tangent(0), tangent(20)).rem_euclid(TAU);
            assert!(close(end_turn, phi, 1e-9), "{name}: ends turned {end_turn}");
            // Centre line on the circle of radius R = L/φ about (L/2, R), arc length L.
            let r = 10.0 / phi;
            let pivot = DVec2::new(5.0, r);
            let centre = |i: usize| q[at(&pair, DVec2::new(u(i), 0.0))];
            let (mut arc, mut chords) = (0.0, 0.0);
            for i in 0..20 {
                assert!(close(centre(i).distance(pivot), r, 1e-12), "{name}");
                arc += r * turn(centre(i) - pivot, centre(i + 1) - pivot).abs();
                chords += centre(i).distance(centre(i + 1));
            }
            assert!(close(arc, 10.0, 1e-9), "{name}: arc {arc}");
            let chord = 2.0 * r * (0.25 / r).sin();
            assert!(close(chords, 20.0 * chord, 1e-9), "{name}: chords {chords}");
            // The middle cross-section stays put, and the bend goes toward +y.
            for v in [-1.0, -0.5, 0.0, 0.5, 1.0] {
                let k = at(&pair, DVec2::new(5.0, v));
                assert!(q[k].distance(pair.source()[k]) < 1e-12);
            }
            assert!(centre(0).y > 0.5 && centre(20).y > 0.5, "{name}");
        }
    }

    #[test]
    fn disks_have_the_designed_rings() {
        for name in ["disk-twist", "disk-squash"] {
            let pair = build(name);
            assert_eq!(pair.vertex_count(), 1 + 3 * 8 * 9);
            assert_eq!(pair.triangles().len(), 6 * 8 * 8);
            let mut per_ring = [0usize; 9];
            for p in pair.source() {
                let k = 8.0 * p.length();
                assert!(close(k, k.round(), 1e-12) && k.round() <= 8.0);
                per_ring[k.round() as usize] += 1;
            }
            assert_eq!(per_ring, [1, 6, 12, 18, 24, 30, 36, 42, 48]);
            assert_eq!(pair.source()[0], DVec2::ZERO);
        }
    }

    #[test]
    fn twist_rotates_each_vertex_by_theta_r() {
        let pair = build("disk-twist");
        let theta = 90f64.to_radians();
        for (p, q) in pair.source().iter().zip(pair.target()) {
            let r = p.length();
            assert!(close(q.length(), r, 1e-12));
            if r > 0.0 {
                assert!(close(turn(*p, *q), theta * r, 1e-12), "at {p}");
            } else {
                assert_eq!(*q, *p);
            }
        }
    }

    #[test]
    fn squash_is_the_affine_image() {
        let pair = build("disk-squash");
        let (s, c) = 10f64.to_radians().sin_cos();
        for (p, q) in pair.source().iter().zip(pair.target()) {
            let (x, y) = (1.6 * p.x, 0.55 * p.y);
            let expect = DVec2::new(c * x - s * y, s * x + c * y);
            assert!(q.distance(expect) < 1e-12, "at {p}");
        }
        for &t in pair.triangles() {
            let ratio = triangle_area(pair.target(), t) / triangle_area(pair.source(), t);
            assert!(close(ratio, 1.6 * 0.55, 1e-12));
        }
    }

    #[test]
    fn figure_raises_only_its_right_arm() {
        let pair = build("figure-arm");
        // By hand, row by row (y = 0..14): legs 4×6, y=4: 6, torso 3×6, arms 3×14, neck top 4,
        // head 3×4.
        assert_eq!(pair.vertex_count(), 24 + 6 + 18 + 3 * 14 + 4 + 12);
        // Cells: arms 2×8, torso 30, legs 2×8, neck 1, head 9.
        assert_eq!(pair.triangles().len(), 2 * (16 + 30 + 16 + 1 + 9));
        let (p, q) = (pair.source(), pair.target());
        for k in 0..pair.vertex_count() {
            let left_arm = p[k].x < 4.0;
            let legs = p[k].y < 4.0;
            let head = p[k].y > 11.0 - 1e-12;
            let torso = p[k].x <= 9.0;
            if left_arm || legs || head || torso {
                assert_eq!(q[k], p[k], "vertex {k} at {} moved", p[k]);
            } else {
                assert!(q[k] != p[k], "right-arm vertex {k} at {} stayed", p[k]);
            }
        }
        // The tip (x = 13) is above the shoulder's top (y = 10), beside the head (x > 8).
        let tip: Vec<usize> = (0..p.len()).filter(|&k| p[k].x == 13.0).collect();
        assert_eq!(tip.len(), 3);
        for &k in &tip {
            assert!(q[k].y > 10.0 + 1.0 && q[k].x > 9.0, "tip at {}", q[k]);
        }
        // The tip's cross-section turned by 100°; the straight part kept the arm's lengths.
        let (bottom, top) = (tip[0], tip[2]);
        let turned = turn(p[top] - p[bottom], q[top] - q[bottom]);
        assert!(close(turned, 100f64.to_radians(), 1e-12));
        assert!(close(q[top].distance(q[bottom]), 2.0, 1e-12));
    }

    #[test]
    fn arm_map_is_continuous_at_shoulder_and_joint() {
        for v in [-1.0, 0.0, 1.0] {
            let shoulder = DVec2::new(SHOULDER_X, ARM_Y + v);
            let after = raise_arm(shoulder + DVec2::new(1e-9, 0.0));
            assert!(after.distance(shoulder) < 1e-8, "v = {v}");
            let (before, after) = (
                raise_arm(shoulder + DVec2::new(JOINT - 1e-9, 0.0)),
                raise_arm(shoulder + DVec2::new(JOINT + 1e-9, 0.0)),
            );
            assert!(before.distance(after) < 1e-8, "v = {v}");
        }
    }

    #[test]
    fn square_turns_rigidly() {
        let pair = build("square-rotate-150");
        assert_eq!(pair.vertex_count(), 49);
        assert_eq!(pair.triangles().len(), 72);
        let (s, c) = 150f64.to_radians().sin_cos();
        for (p, q) in pair.source().iter().zip(pair.target()) {
            let expect = DVec2::new(c * p.x - s * p.y, s * p.x + c * p.y);
            assert!(q.distance(expect) < 1e-12);
        }
    }
}
