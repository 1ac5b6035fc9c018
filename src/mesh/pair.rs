//! The pair model: a source shape, a target shape with the same vertex count, and the
//! triangulation they share (conventions §1, §5), validated on construction.
//!
//! A [`Pair`] that exists is valid: every later stage (energies, solvers, renderers) relies on
//! the checks made here and does not repeat them.
//!
//! One model serves both dimensions: `Pair` (= `Pair<DVec2>`) holds plane shapes and
//! [`Pair3`] (= `Pair<DVec3>`) two poses of a triangle mesh in space; the pair file is the same
//! with three coordinates per point. In space a face's area is unsigned, so the degenerate-face
//! test is the same and orientation is checked later, on the tetrahedra, by the methods.

use std::collections::HashMap;
use std::fmt;

use glam::{DVec2, DVec3};

use crate::math::geometry::rms_radius;
use crate::math::point::Point;
use crate::mesh::colour::Colour;

pub use crate::math::dim::Triangle;

/// Coordinates larger than this in magnitude are refused: they are almost surely a unit or
/// parsing mistake, and squaring them in the energies would lose all precision.
pub const MAX_COORDINATE: f64 = 1e12;

/// A triangle whose |area| is below this fraction of s² (s = the shape's RMS radius) is
/// degenerate.
pub const DEGENERATE_AREA_RATIO: f64 = 1e-12;

/// A triangle whose thinness 2|A| / L² (A its area, L its longest edge; equivalently its
/// height onto the longest edge divided by that edge, √3/2 for an equilateral triangle) is
/// below this in either shape is refused as too thin for the solvers.
///
/// The measure is scale-free and per triangle. Where it comes from: a unit square fanned
/// around a point at height h above its bottom edge interpolates accurately down to
/// h = 1e-5 (final Procrustes distance 1.5e-8), loses accuracy at h = 1e-7 (1.5e-3), and at
/// h = 4e-8 the interpolation's normal matrix can no longer be factorised. The thinnest
/// triangle of every built-in example, every shipped example and fixture and the meshes
/// `morph prepare` makes of the real icons and glyphs is above 6e-3, far from the threshold.
pub const MIN_THINNESS: f64 = 1e-6;

/// Which of the two shapes a defect is in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// The shape the morph starts from (P).
    Source,
    /// The shape the morph ends at (Q).
    Target,
}

impl fmt::Display for Side {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Side::Source => "source",
            Side::Target => "target",
        })
    }
}

/// What can be wrong with a pair, each naming the vertex or triangle at fault.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PairError {
    /// The file is not JSON of the pair format.
    #[error("not a valid pair file: {0}")]
    Json(String),
    /// The file's JSON is not an object (serde would otherwise accept `[name, source, ...]`).
    #[error(
        "not a valid pair file: a pair file is a JSON object {{\"source\": ..., \"target\": ..., \"triangles\": ...}}, not {found}"
    )]
    NotObject {
        /// What the file's JSON starts with instead: "an array", "a string", ...
        found: &'static str,
    },
    /// Source and target have different vertex counts.
    #[error("source has {source_count} vertices but target has {target_count}")]
    CountMismatch {
        /// Vertices in the source.
        source_count: usize,
        /// Vertices in the target.
        target_count: usize,
    },
    /// The triangle list is empty.
    #[error("no triangles")]
    NoTriangles,
    /// A coordinate is NaN or infinite.
    #[error("{side} vertex {vertex} has a non-finite coordinate")]
    NonFinite {
        /// Source or target.
        side: Side,
        /// The vertex index.
        vertex: usize,
    },
    /// A coordinate's magnitude exceeds [`MAX_COORDINATE`].
    #[error("{side} vertex {vertex} has a coordinate larger than {MAX_COORDINATE:e} in magnitude")]
    TooLarge {
        /// Source or target.
        side: Side,
        /// The vertex index.
        vertex: usize,
    },
    /// A triangle names a vertex that does not exist.
    #[error("triangle {triangle} has index {index}, but vertices are numbered 0..{count}")]
    IndexOutOfRange {
        /// The triangle's position in the list.
        triangle: usize,
        /// The offending index as written.
        index: i64,
        /// The number of vertices.
        count: usize,
    },
    /// A triangle names the same vertex twice.
    #[error("triangle {triangle} repeats vertex {vertex}")]
    RepeatedVertex {
        /// The triangle's position in the list.
        triangle: usize,
        /// The repeated vertex.
        vertex: usize,
    },
    /// Two triangles have the same three vertices.
    #[error("triangle {second} repeats triangle {first} (same three vertices)")]
    DuplicateTriangle {
        /// The earlier triangle.
        first: usize,
        /// The later one.
        second: usize,
    },
    /// A triangle has (near-)zero area in one of the shapes.
    #[error("triangle {triangle} is degenerate (zero area) in the {side}")]
    Degenerate {
        /// Source or target.
        side: Side,
        /// The triangle's position in the list.
        triangle: usize,
    },
    /// A triangle is too thin for the solvers in one of the shapes (see [`MIN_THINNESS`]).
    #[error(
        "triangle {triangle} is too thin in the {side}: its height is {thinness:.1e} of its longest edge (below {MIN_THINNESS:e}), which the solvers cannot handle; remesh the shape or remove the sliver"
    )]
    Thin {
        /// Source or target.
        side: Side,
        /// The triangle's position in the list.
        triangle: usize,
        /// Its thinness 2|A| / L².
        thinness: f64,
    },
    /// An edge belongs to more than two triangles, which no plane triangulation has (the
    /// triangles overlap).
    #[error(
        "the edge between vertices {} and {} belongs to {} triangles ({}); in the plane an edge belongs to at most two",
        edge[0], edge[1], triangles.len(),
        triangles.iter().map(|k| k.to_string()).collect::<Vec<_>>().join(", ")
    )]
    NonManifoldEdge {
        /// The edge's vertices (0-based), smaller first.
        edge: [usize; 2],
        /// The triangles holding it, in order.
        triangles: Vec<usize>,
    },
    /// Target triangles are oriented opposite to their source (det A_k ≤ 0), which a method
    /// that interpolates rotations cannot follow.
    #[error(
        "{} target triangle(s) are oriented opposite to the source (det A ≤ 0), which {method} interpolation cannot follow: triangles {}{}; use `interp` linear",
        triangles.len(),
        triangles.iter().take(12).map(|k| k.to_string()).collect::<Vec<_>>().join(", "),
        if triangles.len() > 12 { format!(" and {} more", triangles.len() - 12) } else { String::new() }
    )]
    OppositeOrientation {
        /// The triangles at fault, in order.
        triangles: Vec<usize>,
        /// The interpolation function that refuses them.
        method: String,
    },
    /// A vertex belongs to no triangle, so nothing ties it to the mesh.
    #[error("vertex {vertex} is in no triangle")]
    UnusedVertex {
        /// The vertex index.
        vertex: usize,
    },
    /// The per-triangle colours are not one per triangle.
    #[error(
        "{colours} colour entries for {triangles} triangles; give one [source, target] pair per triangle"
    )]
    ColourCount {
        /// Colour entries given.
        colours: usize,
        /// Triangles of the pair.
        triangles: usize,
    },
}

/// A validated pair in the plane or in space, as an input turned out to hold.
#[derive(Clone, Debug, PartialEq)]
pub enum AnyPair {
    /// Two plane shapes.
    Plane(Pair),
    /// Two poses of a triangle mesh in space.
    Space(Pair3),
}

/// A validated morph input: source P, target Q and their shared triangles T, in the plane
/// (`P = DVec2`, the default) or in space (`P = DVec3`, see [`Pair3`]); optionally the fill
/// colour of every triangle in the source and in the target ([`Pair::with_colours`]), which
/// the renderers blend along the morph.
#[derive(Clone, Debug, PartialEq)]
pub struct Pair<P = DVec2> {
    name: Option<String>,
    source: Vec<P>,
    target: Vec<P>,
    triangles: Vec<Triangle>,
    /// Per triangle, its colour in the source and in the target (one entry per triangle).
    colours: Option<Vec<[Colour; 2]>>,
}

/// Two poses of a triangle mesh in space: the input of the 3D methods.
pub type Pair3 = Pair<DVec3>;

impl<P: Point> Pair<P> {
    /// Validates and builds a pair whose triangle indices are as a file wrote them (possibly
    /// negative or out of range, which the checks name): the constructor the pair-file parser
    /// ([`crate::input::pair_file`]) uses.
    pub fn from_raw(
        name: Option<String>,
        source: Vec<P>,
        target: Vec<P>,
        triangles: &[[i64; 3]],
    ) -> Result<Pair<P>, PairError> {
        let triangles = check(&source, &target, triangles)?;
        Ok(Pair {
            name,
            source,
            target,
            triangles,
            colours: None,
        })
    }

    /// Validates and builds a pair.
    pub fn new(
        name: Option<String>,
        source: Vec<P>,
        target: Vec<P>,
        triangles: Vec<Triangle>,
    ) -> Result<Pair<P>, PairError> {
        let raw = triangles
            .iter()
            .map(|t| t.map(|i| i64::try_from(i).unwrap_or(i64::MAX)))
            .collect::<Vec<_>>();
        let triangles = check(&source, &target, &raw)?;
        Ok(Pair {
            name,
            source,
            target,
            triangles,
            colours: None,
        })
    }

    /// The same pair with a fill colour per triangle, `[source colour, target colour]` in
    /// triangle order (a shape read from SVG gives every triangle of a part that part's
    /// colour); `None` takes them away. Errors when there is not exactly one entry per
    /// triangle.
    pub fn with_colours(mut self, colours: Option<Vec<[Colour; 2]>>) -> Result<Pair<P>, PairError> {
        if let Some(c) = &colours
            && c.len() != self.triangles.len()
        {
            return Err(PairError::ColourCount {
                colours: c.len(),
                triangles: self.triangles.len(),
            });
        }
        self.colours = colours;
        Ok(self)
    }

    /// The fill colours of the triangles, `[source, target]` per triangle, if the pair has
    /// them.
    pub fn colours(&self) -> Option<&[[Colour; 2]]> {
        self.colours.as_deref()
    }

    /// The pair's name, if it has one.
    pub fn name(&self) -> Option<&str> {
        self.name.as_deref()
    }

    /// The name used for output folders: the pair's name, or `fallback`.
    pub fn name_or<'a>(&'a self, fallback: &'a str) -> &'a str {
        self.name.as_deref().unwrap_or(fallback)
    }

    /// The source shape P.
    pub fn source(&self) -> &[P] {
        &self.source
    }

    /// The target shape Q.
    pub fn target(&self) -> &[P] {
        &self.target
    }

    /// The shared triangles T.
    pub fn triangles(&self) -> &[Triangle] {
        &self.triangles
    }

    /// The number of vertices n.
    pub fn vertex_count(&self) -> usize {
        self.source.len()
    }

    /// The same pair with another source (e.g. after alignment); the source is re-validated,
    /// the colours kept.
    pub fn with_source(&self, source: Vec<P>) -> Result<Pair<P>, PairError> {
        Pair::new(
            self.name.clone(),
            source,
            self.target.clone(),
            self.triangles.clone(),
        )?
        .with_colours(self.colours.clone())
    }
}

/// Checks every invariant of conventions §5 and returns the triangles as indices.
fn check<P: Point>(
    source: &[P],
    target: &[P],
    triangles: &[[i64; 3]],
) -> Result<Vec<Triangle>, PairError> {
    if source.len() != target.len() {
        return Err(PairError::CountMismatch {
            source_count: source.len(),
            target_count: target.len(),
        });
    }
    for (side, points) in [(Side::Source, source), (Side::Target, target)] {
        for (vertex, p) in points.iter().enumerate() {
            if !p.is_finite() {
                return Err(PairError::NonFinite { side, vertex });
            }
            if p.max_abs() > MAX_COORDINATE {
                return Err(PairError::TooLarge { side, vertex });
            }
        }
    }
    if triangles.is_empty() {
        return Err(PairError::NoTriangles);
    }
    let count = source.len();
    let mut out = Vec::with_capacity(triangles.len());
    let mut seen: HashMap<[usize; 3], usize> = HashMap::with_capacity(triangles.len());
    let mut used = vec![false; count];
    for (k, raw) in triangles.iter().enumerate() {
        let mut t = [0usize; 3];
        for (slot, &index) in raw.iter().enumerate() {
            if index < 0 || index as u64 >= count as u64 {
                return Err(PairError::IndexOutOfRange {
                    triangle: k,
                    index,
                    count,
                });
            }
            t[slot] = index as usize;
        }
        let mut key = t;
        key.sort_unstable();
        if key[0] == key[1] || key[1] == key[2] {
            return Err(PairError::RepeatedVertex {
                triangle: k,
                vertex: key[1],
            });
        }
        if let Some(&first) = seen.get(&key) {
            return Err(PairError::DuplicateTriangle { first, second: k });
        }
        seen.insert(key, k);
        for i in t {
            used[i] = true;
        }
        out.push(t);
    }
    if let Some(vertex) = used.iter().position(|u| !u) {
        return Err(PairError::UnusedVertex { vertex });
    }
    for (side, points) in [(Side::Source, source), (Side::Target, target)] {
        let s = rms_radius(points);
        let tiny = DEGENERATE_AREA_RATIO * s * s;
        for (triangle, &t) in out.iter().enumerate() {
            let a = P::triangle_area(points, t);
            // Coordinates are finite here; s = 0 (all points equal) gives tiny = 0 and a = 0.
            if a.abs() <= tiny {
                return Err(PairError::Degenerate { side, triangle });
            }
        }
    }
    for (side, points) in [(Side::Source, source), (Side::Target, target)] {
        for (triangle, &t) in out.iter().enumerate() {
            let thinness = thinness(points, t);
            if thinness < MIN_THINNESS {
                return Err(PairError::Thin {
                    side,
                    triangle,
                    thinness,
                });
            }
        }
    }
    if P::DIM == 2 {
        check_manifold(&out)?;
    }
    Ok(out)
}

/// A triangle's thinness 2|A| / L², L its longest edge (see [`MIN_THINNESS`]).
pub fn thinness<P: Point>(points: &[P], t: Triangle) -> f64 {
    let longest = [(0, 1), (1, 2), (2, 0)]
        .iter()
        .map(|&(i, j)| (points[t[i]] - points[t[j]]).length_squared())
        .fold(0.0, f64::max);
    // Called on non-degenerate triangles, so `longest` > 0.
    2.0 * P::triangle_area(points, t).abs() / longest
}

/// Refuses an edge shared by more than two triangles (the smallest such edge).
fn check_manifold(triangles: &[Triangle]) -> Result<(), PairError> {
    match crate::mesh::topology::overfull_edge(triangles) {
        Some((edge, triangles)) => Err(PairError::NonManifoldEdge { edge, triangles }),
        None => Ok(()),
    }
}

/// Helpers for the parsers' fuzz tests.
#[cfg(test)]
pub(crate) mod testing {
    /// `text` with each edit applied in turn: at position `at` (wrapped), insert `c` when it is
    /// a digit or `at` is even, otherwise delete the character there.
    pub fn mutate(text: &str, edits: &[(usize, char)]) -> String {
        let mut chars: Vec<char> = text.chars().collect();
        for &(at, c) in edits {
            let at = at % (chars.len() + 1);
            if c.is_ascii_digit() || at.is_multiple_of(2) {
                chars.insert(at, c);
            } else if at < chars.len() {
                chars.remove(at);
            }
        }
        chars.into_iter().collect()
    }

    /// `bytes` with each edit `(position, kind, byte)` applied in turn at `position` (wrapped):
    /// kind 0 inserts, 1 deletes, 2 replaces, with `alphabet[byte % len]` as the new byte.
    pub fn mutate_bytes(bytes: &[u8], edits: &[(u16, u8, u8)], alphabet: &[u8]) -> Vec<u8> {
        let mut bytes = bytes.to_vec();
        for &(pos, kind, byte) in edits {
            let i = usize::from(pos) % (bytes.len() + 1);
            let b = alphabet[usize::from(byte) % alphabet.len()];
            match kind {
                0 => bytes.insert(i, b),
                1 if i < bytes.len() => {
                    bytes.remove(i);
                }
                _ if i < bytes.len() => bytes[i] = b,
                _ => {}
            }
        }
        bytes
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::input::pair_file::parse;

    fn defect(text: &str) -> PairError {
        parse::<DVec2>(text).expect_err("should be refused")
    }

    #[test]
    fn names_each_defect() {
        assert!(matches!(defect("{"), PairError::Json(_)));
        assert_eq!(
            defect(
                r#"{"source": [[0,0],[1,0],[0,1]], "target": [[0,0],[1,0]], "triangles": [[0,1,2]]}"#
            ),
            PairError::CountMismatch {
                source_count: 3,
                target_count: 2
            }
        );
        assert_eq!(
            defect(
                r#"{"source": [[0,0],[1,0],[0,1]], "target": [[0,0],[1,0],[0,1]], "triangles": []}"#
            ),
            PairError::NoTriangles
        );
        assert_eq!(
            defect(
                r#"{"source": [[0,0],[1,0],[0,1]], "target": [[0,0],[1,0],[0,1]], "triangles": [[0,1,3]]}"#
            ),
            PairError::IndexOutOfRange {
                triangle: 0,
                index: 3,
                count: 3
            }
        );
        assert_eq!(
            defect(
                r#"{"source": [[0,0],[1,0],[0,1]], "target": [[0,0],[1,0],[0,1]], "triangles": [[0,1,-1]]}"#
            ),
            PairError::IndexOutOfRange {
                triangle: 0,
                index: -1,
                count: 3
            }
        );
        assert_eq!(
            defect(
                r#"{"source": [[0,0],[1,0],[0,1]], "target": [[0,0],[1,0],[0,1]], "triangles": [[0,1,1]]}"#
            ),
            PairError::RepeatedVertex {
                triangle: 0,
                vertex: 1
            }
        );
        assert_eq!(
            defect(
                r#"{"source": [[0,0],[1,0],[0,1]], "target": [[0,0],[1,0],[0,1]], "triangles": [[0,1,2],[2,0,1]]}"#
            ),
            PairError::DuplicateTriangle {
                first: 0,
                second: 1
            }
        );
        assert_eq!(
            defect(
                r#"{"source": [[0,0],[1,0],[2,0]], "target": [[0,0],[1,0],[0,1]], "triangles": [[0,1,2]]}"#
            ),
            PairError::Degenerate {
                side: Side::Source,
                triangle: 0
            }
        );
        assert_eq!(
            defect(
                r#"{"source": [[0,0],[1,0],[0,1],[5,5]], "target": [[0,0],[1,0],[0,1],[5,5]], "triangles": [[0,1,2]]}"#
            ),
            PairError::UnusedVertex { vertex: 3 }
        );
        assert_eq!(
            defect(
                r#"{"source": [[0,0],[1,0],[0,1]], "target": [[0,0],[1,0],[0,1e13]], "triangles": [[0,1,2]]}"#
            ),
            PairError::TooLarge {
                side: Side::Target,
                vertex: 2
            }
        );
    }

    #[test]
    fn non_finite_coordinates_are_refused() {
        let v = vec![DVec2::ZERO, DVec2::X, DVec2::new(f64::NAN, 1.0)];
        let w = vec![DVec2::ZERO, DVec2::X, DVec2::Y];
        assert_eq!(
            Pair::new(None, v, w, vec![[0, 1, 2]]),
            Err(PairError::NonFinite {
                side: Side::Source,
                vertex: 2
            })
        );
        // JSON has no NaN; an overflowing literal is a parse error, not infinity.
        assert!(matches!(
            defect(
                r#"{"source": [[0,0],[1,0],[0,1e999]], "target": [[0,0],[1,0],[0,1]], "triangles": [[0,1,2]]}"#
            ),
            PairError::Json(_) | PairError::NonFinite { .. }
        ));
    }

    /// A unit square fanned around (0.5, h); the target stretched 2× in x with its apex at
    /// 2h, so the fan's bottom triangle has thinness h in both shapes.
    fn fan(h: f64) -> String {
        format!(
            r#"{{"source": [[0,0],[1,0],[1,1],[0,1],[0.5,{h:e}]],
                "target": [[0,0],[2,0],[2,1],[0,1],[1,{:e}]],
                "triangles": [[0,1,4],[1,2,4],[2,3,4],[3,0,4]]}}"#,
            2.0 * h
        )
    }

    #[test]
    fn an_edge_of_three_triangles_is_refused_in_the_plane() {
        // Three triangles on the edge 0–1: two on one side overlap.
        let text = r#"{"source": [[0,0],[1,0],[0.5,1],[0.5,-1],[0.5,2]],
            "target": [[0,0],[1,0],[0.5,1],[0.5,-1],[0.5,2]],
            "triangles": [[0,1,2],[1,0,3],[0,1,4]]}"#;
        let e = defect(text);
        assert_eq!(
            e,
            PairError::NonManifoldEdge {
                edge: [0, 1],
                triangles: vec![0, 1, 2]
            }
        );
        assert_eq!(
            e.to_string(),
            "the edge between vertices 0 and 1 belongs to 3 triangles (0, 1, 2); in the plane an edge belongs to at most two"
        );
        // Two triangles on an edge are fine.
        let two = text.replace(",[0,1,4]]", "]").replace(",[0.5,2]]", "]");
        assert!(parse::<DVec2>(&two).is_ok(), "{two}");
    }

    #[test]
    fn thinness_is_height_over_longest_edge() {
        let points = [DVec2::ZERO, DVec2::new(4.0, 0.0), DVec2::new(1.0, 0.5)];
        assert!((thinness(&points, [0, 1, 2]) - 0.5 / 4.0).abs() < 1e-15);
        let equilateral = [DVec2::ZERO, DVec2::X, DVec2::new(0.5, 0.75f64.sqrt())];
        assert!((thinness(&equilateral, [0, 1, 2]) - 0.75f64.sqrt()).abs() < 1e-15);
        // Scale-free: the same triangle a million times smaller.
        let small: Vec<DVec2> = points.iter().map(|p| *p * 1e-6).collect();
        assert!((thinness(&small, [0, 1, 2]) - 0.125).abs() < 1e-12);
    }

    #[test]
    fn a_triangle_too_thin_for_the_solver_is_refused_and_one_just_above_solves() {
        // Height 4e-8: the interpolation's normal matrix cannot be factorised.
        let e = defect(&fan(4e-8));
        let PairError::Thin {
            side: Side::Source,
            triangle: 0,
            thinness,
        } = e
        else {
            panic!("not refused as thin: {e:?}");
        };
        assert!((thinness - 4e-8).abs() < 1e-15);
        assert!(
            e.to_string()
                .starts_with("triangle 0 is too thin in the source")
        );
        // Only the target thin: named as the target's.
        let target_thin = fan(0.25).replace("[1,5e-1]", "[1,1e-8]");
        assert!(matches!(
            defect(&target_thin),
            PairError::Thin {
                side: Side::Target,
                triangle: 0,
                ..
            }
        ));
        // Just above the threshold: both methods run without a numerical failure.
        let pair = parse::<DVec2>(&fan(1.05 * MIN_THINNESS)).expect("accepted");
        let run = crate::method::interpolate::interpolate(
            &pair,
            &crate::method::interpolate::InterpolateOptions::default(),
        )
        .expect("interpolates");
        let last = &run.trajectory.frames.last().expect("frames").vertices;
        assert!(last.iter().all(|p| p.is_finite()));
        assert!(run.trajectory.summary.procrustes < 1e-3);
        let options = crate::method::simulate::SimulateOptions {
            max_iters: 2000,
            ..crate::method::simulate::SimulateOptions::default()
        };
        let run = crate::method::simulate::simulate(&pair, &options, |_| {}).expect("simulates");
        assert!(!matches!(
            run.stop,
            crate::method::simulate::Stop::Diverged { .. }
        ));
        assert!(run.trajectory.summary.procrustes.is_finite());
        let last = &run.trajectory.frames.last().expect("frames").vertices;
        assert!(last.iter().all(|p| p.is_finite()));
    }
}
