//! Wavefront OBJ meshes in and out: pairs from two OBJ files with the same faces, in the plane
//! ([`obj_pair`], z ignored) or in space ([`obj_pair3`], two poses of a 3D mesh), and frames
//! written back as OBJ files like the input ([`ObjTemplate::write_frame`]).
//!
//! **Vertices are the `v` lines, in file order, at full `f64` precision**: vertex `i` of a pair,
//! and of every frame of a run, is the file's `i`-th `v` line, so a frame's positions can be
//! pasted into the user's own file line by line. Texture and normal indices (`v/vt`, `v//vn`,
//! `v/vt/vn`) are read past and never split or renumber vertices: a closed mesh with UV seams
//! stays one closed surface. (A loader that makes one vertex per distinct `v/vt/vn` triple, as
//! renderers want, tears such a mesh open along its seams.) Negative indices count back from
//! the last `v` line before the face. `o`, `g`, `s`, `usemtl`, `mtllib`, `vt`, `vn`, comments
//! and unknown statements are accepted and ignored; faces in several groups are simply one mesh
//! in the file's global numbering; `l` and `p` elements are ignored.
//!
//! Faces with more than three corners are split into triangles by ear clipping (Meisters 1975)
//! in the face's own plane — the plane of its Newell normal (Sutherland et al. 1974) in space,
//! the xy plane for a plane pair — so concave faces are split correctly and every triangle is
//! oriented like its face. Source and target must get the same triangles, so an ear is cut
//! only where it is an ear of the face in both files; for convex faces this gives the fan from
//! the first corner. In the plane a face with no such ear is refused. In space a twisted
//! (non-planar) face can cross itself in its Newell plane and have no ear; it is then cut at
//! its most convex corner, which still gives a surface that follows the face's corner order.
//!
//! Every defect of a file names its line (1-based): a number that is not one, a face referring
//! to a vertex that does not exist, a degenerate face, a `v` line no face uses, two faces that
//! are the same. The source and target must have the same faces in the same order (and the same
//! number of `v` lines); the first face that differs is named by its line in each file. In the
//! plane an edge shared by more than two faces (a folded, overlapping triangulation) is refused;
//! in space it is allowed — open and non-manifold meshes are valid surfaces, and tetrisation
//! gives a face shared along such an edge its own face tetrahedron ([`crate::mesh::tetrise`]).
//!
//! Memory is proportional to the text: no number in the file sizes an allocation.

use std::collections::BTreeMap;
use std::fmt;
use std::io::{self, Write};
use std::ops::Range;

use glam::{DVec2, DVec3};

use crate::math::point::Point;
use crate::mesh::pair::{DEGENERATE_AREA_RATIO, Pair, Pair3, PairError, Side, Triangle};

/// The most corners a face may have (ear clipping a concave face takes time cubic in them).
pub const MAX_FACE_CORNERS: usize = 1024;

/// A face's corners as the file numbers them (1-based), for messages.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Corners(pub Vec<usize>);

impl fmt::Display for Corners {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("f")?;
        for c in &self.0 {
            write!(f, " {c}")?;
        }
        Ok(())
    }
}

/// Line numbers, for messages.
fn lines_list(lines: &[usize]) -> String {
    lines
        .iter()
        .map(|l| l.to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

/// What can be wrong with an OBJ file or an OBJ pair; lines are 1-based, vertex numbers are as
/// in the file's `f` lines (1-based, the `v` lines' order).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ObjError {
    /// A token that should be a number is not one.
    #[error("line {line}: not a number '{token}'")]
    NotANumber {
        /// The line.
        line: usize,
        /// The token as written.
        token: String,
    },
    /// A coordinate is NaN or infinite (or overflows `f64`).
    #[error("line {line}: '{token}' is not a finite number")]
    NonFinite {
        /// The line.
        line: usize,
        /// The token as written.
        token: String,
    },
    /// A coordinate's magnitude exceeds [`crate::mesh::pair::MAX_COORDINATE`].
    #[error(
        "line {line}: a coordinate is larger than {:e} in magnitude",
        crate::mesh::pair::MAX_COORDINATE
    )]
    TooLarge {
        /// The `v` line.
        line: usize,
    },
    /// A `v` line with fewer than three coordinates.
    #[error("line {line}: a v line needs x, y and z, this one has {found} number(s)")]
    MissingCoordinate {
        /// The line.
        line: usize,
        /// How many numbers it has.
        found: usize,
    },
    /// A face corner that is not `v`, `v/vt`, `v//vn` or `v/vt/vn` with whole numbers.
    #[error(
        "line {line}: '{token}' is not a face corner (v, v/vt, v//vn or v/vt/vn, whole numbers)"
    )]
    BadCorner {
        /// The line.
        line: usize,
        /// The token as written.
        token: String,
    },
    /// A face refers to vertex 0 (OBJ counts from 1).
    #[error("line {line}: face refers to vertex 0, but OBJ numbers vertices from 1")]
    IndexZero {
        /// The line.
        line: usize,
    },
    /// A face refers to a vertex past the last `v` line.
    #[error("line {line}: face refers to vertex {index} but the file has {count} v lines")]
    IndexOutOfRange {
        /// The line.
        line: usize,
        /// The index as written.
        index: i64,
        /// The number of `v` lines in the file.
        count: usize,
    },
    /// A negative (relative) index reaching back before the first `v` line.
    #[error("line {line}: face refers to vertex {index} but only {before} v lines come before it")]
    RelativeOutOfRange {
        /// The line.
        line: usize,
        /// The index as written (negative).
        index: i64,
        /// The `v` lines before this line.
        before: usize,
    },
    /// A face with fewer than three corners.
    #[error("line {line}: a face needs at least 3 vertices, this one has {corners}")]
    TooFewCorners {
        /// The line.
        line: usize,
        /// Its corners.
        corners: usize,
    },
    /// A face with more than [`MAX_FACE_CORNERS`] corners.
    #[error(
        "line {line}: a face with {corners} vertices is more than {MAX_FACE_CORNERS}; split it"
    )]
    TooManyCorners {
        /// The line.
        line: usize,
        /// Its corners.
        corners: usize,
    },
    /// A face names one vertex twice.
    #[error("line {line}: face uses vertex {vertex} twice")]
    RepeatedCorner {
        /// The line.
        line: usize,
        /// The vertex (1-based).
        vertex: usize,
    },
    /// A face of (near-)zero area: its corners are collinear or coincide.
    #[error("line {line}: face is degenerate (zero area: its corners are collinear or coincide)")]
    DegenerateFace {
        /// The line.
        line: usize,
    },
    /// A face that ear clipping cannot split (it crosses itself, or the source and target
    /// faces are concave in ways no one set of triangles fits).
    #[error(
        "line {line}: face cannot be split into triangles in its plane (it crosses itself, or is concave differently in the source and the target); split it into triangles in the file"
    )]
    Untriangulable {
        /// The line (of the source file, for a pair).
        line: usize,
    },
    /// A line continued with a backslash.
    #[error("line {line}: a line continued with '\\' is not supported; join it with the next")]
    Continuation {
        /// The line.
        line: usize,
    },
    /// A `v` line that no face uses: nothing would tie it to the mesh.
    #[error("line {line}: vertex {vertex} (this v line) is used by no face")]
    UnusedVertex {
        /// The `v` line.
        line: usize,
        /// The vertex (1-based).
        vertex: usize,
    },
    /// Two faces with the same corners (or sharing a triangle after splitting).
    #[error("line {second}: face repeats the face on line {first} (the same vertices)")]
    DuplicateFace {
        /// The earlier face's line.
        first: usize,
        /// The later face's line.
        second: usize,
    },
    /// The mesh has no faces.
    #[error("the mesh has no faces")]
    NoFaces,
    /// A defect of one file, naming which.
    #[error("{side} mesh: {defect}")]
    In {
        /// Source or target.
        side: Side,
        /// What is wrong with that mesh.
        defect: Box<ObjError>,
    },
    /// The meshes have different numbers of faces.
    #[error(
        "the source has {source_faces} faces but the target has {target_faces}; the first face without a counterpart is on line {line} of the {side}"
    )]
    FaceCountMismatch {
        /// Faces in the source.
        source_faces: usize,
        /// Faces in the target.
        target_faces: usize,
        /// The file with more faces.
        side: Side,
        /// The line of its first face the other file lacks.
        line: usize,
    },
    /// A face differs between the meshes.
    #[error(
        "face {face} differs: it is '{source_face}' on line {source_line} of the source but '{target_face}' on line {target_line} of the target"
    )]
    DifferentFaces {
        /// The face's position among the file's faces (1-based).
        face: usize,
        /// Its line in the source.
        source_line: usize,
        /// Its line in the target.
        target_line: usize,
        /// Its corners in the source.
        source_face: Corners,
        /// Its corners in the target.
        target_face: Corners,
    },
    /// The meshes have different numbers of `v` lines.
    #[error("the source has {source_count} v lines but the target has {target_count}")]
    VertexCountMismatch {
        /// `v` lines in the source.
        source_count: usize,
        /// `v` lines in the target.
        target_count: usize,
    },
    /// An edge belongs to more than two faces' triangles (refused in the plane).
    #[error(
        "the edge between vertices {} and {} belongs to {faces} triangles (of the faces on lines {})",
        edge[0], edge[1], lines_list(lines)
    )]
    NonManifoldEdge {
        /// The edge's two vertices (1-based), smaller first.
        edge: [usize; 2],
        /// How many triangles contain it.
        faces: usize,
        /// The lines of the faces holding those triangles.
        lines: Vec<usize>,
    },
    /// The pair built from the meshes is invalid (a defect with no line to name).
    #[error(transparent)]
    Pair(#[from] PairError),
}

impl ObjError {
    /// This defect, said to be in `side`'s file.
    fn in_side(self, side: Side) -> ObjError {
        ObjError::In {
            side,
            defect: Box::new(self),
        }
    }
}

/// One `v` line: its position and where its x, y, z are written in the text.
#[derive(Clone, Debug, PartialEq)]
struct VLine {
    line: usize,
    position: DVec3,
    coords: [Range<usize>; 3],
}

/// One `f` line: its corners as 0-based vertex indices.
#[derive(Clone, Debug, PartialEq)]
struct Face {
    line: usize,
    corners: Vec<usize>,
}

/// A parsed OBJ file, kept whole: its `v` lines (positions at full precision and where their
/// coordinates sit in the text) and its faces, plus the text itself, so that frames of a run
/// can be written as this file with only the `v` lines' coordinates replaced
/// ([`ObjTemplate::write_frame`]).
#[derive(Clone, Debug, PartialEq)]
pub struct ObjTemplate {
    text: String,
    vertices: Vec<VLine>,
    faces: Vec<Face>,
}

/// Parses one OBJ number.
fn number(token: &str, line: usize) -> Result<f64, ObjError> {
    let value: f64 = token.parse().map_err(|_| ObjError::NotANumber {
        line,
        token: token.to_owned(),
    })?;
    if !value.is_finite() {
        return Err(ObjError::NonFinite {
            line,
            token: token.to_owned(),
        });
    }
    Ok(value)
}

/// The tokens of `line` (split on ASCII whitespace) with their byte ranges, offset by `start`.
fn tokens(line: &str, start: usize) -> Vec<(&str, Range<usize>)> {
    let mut out = Vec::new();
    let mut begin = None;
    for (i, c) in line.char_indices() {
        match (c.is_ascii_whitespace(), begin) {
            (true, Some(b)) => {
                out.push((&line[b..i], start + b..start + i));
                begin = None;
            }
            (false, None) => begin = Some(i),
            _ => {}
        }
    }
    if let Some(b) = begin {
        out.push((&line[b..], start + b..start + line.len()));
    }
    out
}

/// One face corner's vertex reference, resolved against `before` earlier `v` lines: a 0-based
/// index, or for a positive reference the index to check against the total count later.
fn corner(token: &str, line: usize, before: usize) -> Result<usize, ObjError> {
    let bad = || ObjError::BadCorner {
        line,
        token: token.to_owned(),
    };
    let mut parts = token.split('/');
    let v = parts.next().unwrap_or_default();
    let rest: Vec<&str> = parts.collect();
    let whole = |s: &str| s.parse::<i64>().is_ok();
    if rest.len() > 2 || rest.iter().any(|s| !s.is_empty() && !whole(s)) {
        return Err(bad());
    }
    if rest.len() == 2 && rest[0].is_empty() && rest[1].is_empty() {
        return Err(bad());
    }
    let index: i64 = v.parse().map_err(|_| bad())?;
    match index {
        0 => Err(ObjError::IndexZero { line }),
        i if i > 0 => usize::try_from(i - 1).map_err(|_| bad()),
        i => {
            let back = usize::try_from(i.unsigned_abs()).unwrap_or(usize::MAX);
            before
                .checked_sub(back)
                .ok_or(ObjError::RelativeOutOfRange {
                    line,
                    index: i,
                    before,
                })
        }
    }
}

/// The Newell normal of a polygon (twice its vector area), computed about its first corner so
/// that a mesh far from the origin loses no precision.
fn newell(points: &[DVec3]) -> DVec3 {
    let o = points.first().copied().unwrap_or(DVec3::ZERO);
    let mut n = DVec3::ZERO;
    for (i, &p) in points.iter().enumerate() {
        let (p, q) = (p - o, points[(i + 1) % points.len()] - o);
        n += DVec3::new(
            (p.y - q.y) * (p.z + q.z),
            (p.z - q.z) * (p.x + q.x),
            (p.x - q.x) * (p.y + q.y),
        );
    }
    n
}

/// The squared diagonal of the points' bounding box.
fn diagonal_squared<P: Point>(points: &[P]) -> f64 {
    let mut sum = 0.0;
    for axis in 0..P::DIM {
        let (lo, hi) = points
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p[axis]), hi.max(p[axis]))
            });
        if hi >= lo {
            sum += (hi - lo) * (hi - lo);
        }
    }
    sum
}

impl ObjTemplate {
    /// Parses an OBJ text (see the module docs); errors name the line.
    pub fn parse(text: &str) -> Result<ObjTemplate, ObjError> {
        let mut vertices = Vec::new();
        let mut faces = Vec::new();
        let mut start = 0;
        for (k, raw) in text.split_inclusive('\n').enumerate() {
            let line = k + 1;
            let offset = start;
            start += raw.len();
            let mut body = raw.strip_suffix('\n').unwrap_or(raw);
            body = body.strip_suffix('\r').unwrap_or(body);
            let mut skip = 0;
            if k == 0
                && let Some(b) = body.strip_prefix('\u{feff}')
            {
                skip = body.len() - b.len();
                body = b;
            }
            if let Some(hash) = body.find('#') {
                body = &body[..hash];
            }
            if body.trim_end().ends_with('\\') {
                return Err(ObjError::Continuation { line });
            }
            let words = tokens(body, offset + skip);
            let Some(((keyword, _), args)) = words.split_first() else {
                continue;
            };
            match *keyword {
                "v" => {
                    if args.len() < 3 {
                        return Err(ObjError::MissingCoordinate {
                            line,
                            found: args.len(),
                        });
                    }
                    let mut xyz = [0.0; 3];
                    for (slot, (token, _)) in xyz.iter_mut().zip(args) {
                        *slot = number(token, line)?;
                    }
                    for (token, _) in &args[3..] {
                        // w or vertex colours: kept verbatim, but they must be numbers.
                        token.parse::<f64>().map_err(|_| ObjError::NotANumber {
                            line,
                            token: (*token).to_owned(),
                        })?;
                    }
                    let position = DVec3::from_array(xyz);
                    if position.abs().max_element() > crate::mesh::pair::MAX_COORDINATE {
                        return Err(ObjError::TooLarge { line });
                    }
                    vertices.push(VLine {
                        line,
                        position,
                        coords: [args[0].1.clone(), args[1].1.clone(), args[2].1.clone()],
                    });
                }
                "f" => {
                    if args.len() > MAX_FACE_CORNERS {
                        return Err(ObjError::TooManyCorners {
                            line,
                            corners: args.len(),
                        });
                    }
                    let corners = args
                        .iter()
                        .map(|(token, _)| corner(token, line, vertices.len()))
                        .collect::<Result<Vec<usize>, ObjError>>()?;
                    if corners.len() < 3 {
                        return Err(ObjError::TooFewCorners {
                            line,
                            corners: corners.len(),
                        });
                    }
                    faces.push(Face { line, corners });
                }
                _ => {} // vt, vn, o, g, s, usemtl, mtllib, l, p and the rest: not geometry we use
            }
        }
        let count = vertices.len();
        for face in &faces {
            if let Some(&c) = face.corners.iter().find(|&&c| c >= count) {
                return Err(ObjError::IndexOutOfRange {
                    line: face.line,
                    index: i64::try_from(c).map_or(i64::MAX, |c| c + 1),
                    count,
                });
            }
            let mut sorted = face.corners.clone();
            sorted.sort_unstable();
            if let Some(w) = sorted.windows(2).find(|w| w[0] == w[1]) {
                return Err(ObjError::RepeatedCorner {
                    line: face.line,
                    vertex: w[0] + 1,
                });
            }
        }
        if faces.is_empty() {
            return Err(ObjError::NoFaces);
        }
        let file = ObjTemplate {
            text: text.to_owned(),
            vertices,
            faces,
        };
        file.check_faces()?;
        Ok(file)
    }

    /// Refuses degenerate faces, faces repeating another's corners and unused `v` lines.
    fn check_faces(&self) -> Result<(), ObjError> {
        let mut seen: BTreeMap<Vec<usize>, usize> = BTreeMap::new();
        let mut used = vec![false; self.vertices.len()];
        for face in &self.faces {
            let points = self.face_points(face);
            let normal = newell(&points);
            if normal.length() <= 2.0 * DEGENERATE_AREA_RATIO * diagonal_squared(&points) {
                return Err(ObjError::DegenerateFace { line: face.line });
            }
            let mut key = face.corners.clone();
            key.sort_unstable();
            if let Some(&first) = seen.get(&key) {
                return Err(ObjError::DuplicateFace {
                    first,
                    second: face.line,
                });
            }
            seen.insert(key, face.line);
            for &c in &face.corners {
                used[c] = true;
            }
        }
        if let Some(i) = used.iter().position(|u| !u) {
            return Err(ObjError::UnusedVertex {
                line: self.vertices[i].line,
                vertex: i + 1,
            });
        }
        Ok(())
    }

    fn face_points(&self, face: &Face) -> Vec<DVec3> {
        face.corners
            .iter()
            .map(|&c| self.vertices[c].position)
            .collect()
    }

    /// The number of `v` lines (= the mesh's vertices).
    pub fn vertex_count(&self) -> usize {
        self.vertices.len()
    }

    /// The number of `f` lines.
    pub fn face_count(&self) -> usize {
        self.faces.len()
    }

    /// The positions of the `v` lines, in file order.
    pub fn positions(&self) -> Vec<DVec3> {
        self.vertices.iter().map(|v| v.position).collect()
    }

    /// The 1-based line number of vertex `i`'s `v` line.
    pub fn v_line(&self, i: usize) -> Option<usize> {
        self.vertices.get(i).map(|v| v.line)
    }

    /// The text this template was parsed from.
    pub fn text(&self) -> &str {
        &self.text
    }

    /// True when every vertex has the same z (a plane mesh).
    pub fn is_flat(&self) -> bool {
        self.vertices
            .first()
            .is_none_or(|p| self.vertices.iter().all(|q| q.position.z == p.position.z))
    }

    /// Writes this file with its `v` lines' coordinates replaced by `vertices` (one per `v`
    /// line, in order), every other byte kept: `vt`, `vn`, `f`, groups, materials, comments,
    /// line endings and any components after z. Plane points replace x and y and keep the
    /// file's z. Coordinates are written in Rust's shortest round-trip form, so they parse
    /// back to the same `f64`.
    pub fn write_frame<P: Point>(&self, w: &mut dyn Write, vertices: &[P]) -> io::Result<()> {
        if vertices.len() != self.vertices.len() {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!(
                    "the frame has {} vertices but the OBJ file has {} v lines",
                    vertices.len(),
                    self.vertices.len()
                ),
            ));
        }
        let bytes = self.text.as_bytes();
        let dim = P::DIM.min(3);
        let mut at = 0;
        for (v, p) in self.vertices.iter().zip(vertices) {
            w.write_all(&bytes[at..v.coords[0].start])?;
            for axis in 0..dim {
                if axis > 0 {
                    let gap = v.coords[axis - 1].end..v.coords[axis].start;
                    w.write_all(&bytes[gap])?;
                }
                write!(w, "{}", p[axis])?;
            }
            at = v.coords[dim - 1].end;
        }
        w.write_all(&bytes[at..])
    }

    /// [`ObjTemplate::write_frame`] into a string.
    pub fn frame_text<P: Point>(&self, vertices: &[P]) -> io::Result<String> {
        let mut out = Vec::with_capacity(self.text.len() + self.text.len() / 2);
        self.write_frame(&mut out, vertices)?;
        String::from_utf8(out).map_err(|e| io::Error::new(io::ErrorKind::InvalidData, e))
    }
}

/// Writes a minimal OBJ of a mesh: one `v x y z` line per vertex (z = 0 for plane points),
/// then one `f a b c` line per triangle, 1-based; coordinates in shortest round-trip form.
pub fn write_minimal_obj<P: Point>(
    w: &mut dyn Write,
    vertices: &[P],
    triangles: &[Triangle],
) -> io::Result<()> {
    for p in vertices {
        let z = if P::DIM > 2 { p[2] } else { 0.0 };
        writeln!(w, "v {} {} {}", p[0], p[1], z)?;
    }
    for t in triangles {
        writeln!(w, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1)?;
    }
    Ok(())
}

/// The cross product of `b − a` and `c − a`.
fn cross(a: DVec2, b: DVec2, c: DVec2) -> f64 {
    (b - a).perp_dot(c - a)
}

/// A polygon in its plane, oriented: `sign` is +1 for counter-clockwise, −1 for clockwise.
struct Flat {
    points: Vec<DVec2>,
    sign: f64,
    tiny: f64,
}

impl Flat {
    fn new(points: Vec<DVec2>) -> Option<Flat> {
        let n = points.len();
        let o = points.first().copied().unwrap_or(DVec2::ZERO);
        let twice_area: f64 = (0..n)
            .map(|i| (points[i] - o).perp_dot(points[(i + 1) % n] - o))
            .sum();
        let tiny = DEGENERATE_AREA_RATIO * diagonal_squared(&points);
        (twice_area.abs() > 2.0 * tiny).then_some(Flat {
            points,
            sign: twice_area.signum(),
            tiny,
        })
    }

    /// True when corner `b` of the remaining polygon, between `a` and `c`, is an ear: convex,
    /// with no other remaining corner inside or on the triangle.
    fn is_ear(&self, remaining: &[usize], a: usize, b: usize, c: usize) -> bool {
        let (pa, pb, pc) = (self.points[a], self.points[b], self.points[c]);
        if self.sign * cross(pa, pb, pc) <= self.tiny {
            return false;
        }
        remaining.iter().all(|&q| {
            if q == a || q == b || q == c {
                return true;
            }
            let p = self.points[q];
            let inside = self.sign * cross(pa, pb, p) >= 0.0
                && self.sign * cross(pb, pc, p) >= 0.0
                && self.sign * cross(pc, pa, p) >= 0.0;
            !inside
        })
    }
}

/// The face's plane coordinates: the Newell plane in space (the projection keeps the face's
/// orientation counter-clockwise), x and y in the plane.
fn flatten<P: Point>(points: &[DVec3]) -> Vec<DVec2> {
    if P::DIM == 2 {
        return points.iter().map(|p| p.truncate()).collect();
    }
    let n = newell(points).normalize_or_zero();
    let helper = if n.x.abs() < 0.9 { DVec3::X } else { DVec3::Y };
    let u = n.cross(helper).normalize_or_zero();
    let v = n.cross(u);
    let o = points.first().copied().unwrap_or(DVec3::ZERO);
    points
        .iter()
        .map(|&p| DVec2::new((p - o).dot(u), (p - o).dot(v)))
        .collect()
}

/// Splits one face into triangles (positions in the face) that are ears in every one of
/// `shapes`: the first ear after the first corner each time, so a convex face gives the fan
/// from its first corner. `None` when no such ear is left — unless `twisted_ok`, for a face in
/// space: a non-planar (twisted) face can cross itself in its Newell plane and have no ear,
/// and is then cut at its most convex corner, and its last triangle is not checked for
/// orientation.
fn ear_clip(shapes: &[Flat], n: usize, twisted_ok: bool) -> Option<Vec<[usize; 3]>> {
    let mut remaining: Vec<usize> = (0..n).collect();
    let mut out = Vec::with_capacity(n.saturating_sub(2));
    while remaining.len() > 3 {
        let m = remaining.len();
        let around = |k: usize| {
            (
                remaining[(k + m - 1) % m],
                remaining[k],
                remaining[(k + 1) % m],
            )
        };
        let ear = (1..=m).map(|k| k % m).find(|&k| {
            let (a, b, c) = around(k);
            shapes.iter().all(|s| s.is_ear(&remaining, a, b, c))
        });
        let ear = match ear {
            Some(ear) => ear,
            None if twisted_ok => {
                let convexity = |k: usize| {
                    let (a, b, c) = around(k);
                    shapes
                        .iter()
                        .map(|s| s.sign * cross(s.points[a], s.points[b], s.points[c]))
                        .fold(f64::INFINITY, f64::min)
                };
                // The first of the most convex corners (a fixed choice: deterministic).
                (0..m).fold(0, |best, k| {
                    if convexity(k) > convexity(best) {
                        k
                    } else {
                        best
                    }
                })
            }
            None => return None,
        };
        out.push([
            remaining[(ear + m - 1) % m],
            remaining[ear],
            remaining[(ear + 1) % m],
        ]);
        remaining.remove(ear);
    }
    let [a, b, c] = [remaining[0], remaining[1], remaining[2]];
    let oriented = shapes
        .iter()
        .all(|s| s.sign * cross(s.points[a], s.points[b], s.points[c]) > s.tiny);
    // Ears cut from a simple polygon leave a triangle oriented like it; one that is not shows
    // a face crossing itself in its plane, acceptable only for a (twisted) face in space.
    if !oriented && !twisted_ok {
        return None;
    }
    out.push([a, b, c]);
    Some(out)
}

/// The triangles of a mesh's faces (the same in every one of `files`, which have the same
/// faces), with the index of the face each comes from.
fn triangulate<P: Point>(
    files: &[(Side, &ObjTemplate)],
) -> Result<(Vec<Triangle>, Vec<usize>), ObjError> {
    let Some((_, first)) = files.first() else {
        return Ok((Vec::new(), Vec::new()));
    };
    let mut triangles = Vec::with_capacity(first.faces.len() * 2);
    let mut origin = Vec::with_capacity(first.faces.len() * 2);
    for (f, face) in first.faces.iter().enumerate() {
        let corners = &face.corners;
        if corners.len() == 3 {
            triangles.push([corners[0], corners[1], corners[2]]);
            origin.push(f);
            continue;
        }
        let mut shapes = Vec::with_capacity(files.len());
        for &(side, file) in files {
            let own = &file.faces[f];
            let flat = Flat::new(flatten::<P>(&file.face_points(own)))
                .ok_or_else(|| ObjError::DegenerateFace { line: own.line }.in_side(side))?;
            shapes.push(flat);
        }
        let ears = ear_clip(&shapes, corners.len(), P::DIM == 3)
            .ok_or(ObjError::Untriangulable { line: face.line })?;
        for [a, b, c] in ears {
            triangles.push([corners[a], corners[b], corners[c]]);
            origin.push(f);
        }
    }
    Ok((triangles, origin))
}

/// Compares two files' faces and `v` counts: the first difference, by line in each file.
fn compare_faces(source: &ObjTemplate, target: &ObjTemplate) -> Result<(), ObjError> {
    let (s, t) = (&source.faces, &target.faces);
    if let Some(k) = (0..s.len().min(t.len())).find(|&k| s[k].corners != t[k].corners) {
        let numbered = |f: &Face| Corners(f.corners.iter().map(|c| c + 1).collect());
        return Err(ObjError::DifferentFaces {
            face: k + 1,
            source_line: s[k].line,
            target_line: t[k].line,
            source_face: numbered(&s[k]),
            target_face: numbered(&t[k]),
        });
    }
    if s.len() != t.len() {
        let (side, line) = if s.len() > t.len() {
            (Side::Source, s[t.len()].line)
        } else {
            (Side::Target, t[s.len()].line)
        };
        return Err(ObjError::FaceCountMismatch {
            source_faces: s.len(),
            target_faces: t.len(),
            side,
            line,
        });
    }
    if source.vertex_count() != target.vertex_count() {
        return Err(ObjError::VertexCountMismatch {
            source_count: source.vertex_count(),
            target_count: target.vertex_count(),
        });
    }
    Ok(())
}

/// A [`PairError`] of a pair built from these files, said by line where it has one.
fn by_line(e: PairError, source: &ObjTemplate, target: &ObjTemplate, origin: &[usize]) -> ObjError {
    let file = |side| match side {
        Side::Source => source,
        Side::Target => target,
    };
    let face_line = |side, triangle: usize| {
        origin
            .get(triangle)
            .and_then(|&f| file(side).faces.get(f))
            .map(|f| f.line)
    };
    let v_line = |side, vertex| file(side).v_line(vertex);
    let mapped = match &e {
        PairError::Degenerate { side, triangle } => {
            face_line(*side, *triangle).map(|line| ObjError::DegenerateFace { line }.in_side(*side))
        }
        PairError::DuplicateTriangle { first, second } => face_line(Side::Source, *first)
            .zip(face_line(Side::Source, *second))
            .map(|(first, second)| ObjError::DuplicateFace { first, second }.in_side(Side::Source)),
        PairError::UnusedVertex { vertex } => v_line(Side::Source, *vertex).map(|line| {
            ObjError::UnusedVertex {
                line,
                vertex: vertex + 1,
            }
            .in_side(Side::Source)
        }),
        PairError::TooLarge { side, vertex } => {
            v_line(*side, *vertex).map(|line| ObjError::TooLarge { line }.in_side(*side))
        }
        _ => None,
    };
    mapped.unwrap_or(ObjError::Pair(e))
}

/// Refuses an edge shared by more than two triangles (the smallest such edge), naming the
/// lines of the faces holding it.
fn check_manifold(
    faces: &[Triangle],
    origin: &[usize],
    file: &ObjTemplate,
) -> Result<(), ObjError> {
    match crate::mesh::topology::overfull_edge(faces) {
        Some((edge, holding)) => {
            let mut lines: Vec<usize> = holding
                .iter()
                .filter_map(|&k| origin.get(k).and_then(|&f| file.faces.get(f)))
                .map(|f| f.line)
                .collect();
            lines.dedup();
            Err(ObjError::NonManifoldEdge {
                edge: [edge[0] + 1, edge[1] + 1],
                faces: holding.len(),
                lines,
            })
        }
        None => Ok(()),
    }
}

/// Parses one side's text, naming the side in errors.
fn parse_side(side: Side, text: &str) -> Result<ObjTemplate, ObjError> {
    ObjTemplate::parse(text).map_err(|e| e.in_side(side))
}

/// The points, in the dimension of `P`, of a parsed file.
fn points_of<P: Point>(file: &ObjTemplate) -> Vec<P> {
    file.vertices
        .iter()
        .map(|v| {
            let mut p = P::ZERO;
            for axis in 0..P::DIM.min(3) {
                p[axis] = v.position[axis];
            }
            p
        })
        .collect()
}

/// The pair of two parsed files with the same faces, in the dimension of `P`.
fn pair_of<P: Point>(
    source: &ObjTemplate,
    target: &ObjTemplate,
    name: Option<String>,
) -> Result<Pair<P>, ObjError> {
    compare_faces(source, target)?;
    let (triangles, origin) = triangulate::<P>(&[(Side::Source, source), (Side::Target, target)])?;
    if P::DIM == 2 {
        check_manifold(&triangles, &origin, source)?;
    }
    Pair::new(name, points_of(source), points_of(target), triangles)
        .map_err(|e| by_line(e, source, target, &origin))
}

/// The plane pair (z ignored) of two parsed OBJ files with the same faces.
pub fn plane_pair(
    source: &ObjTemplate,
    target: &ObjTemplate,
    name: Option<String>,
) -> Result<Pair, ObjError> {
    pair_of(source, target, name)
}

/// The pair in space (two poses of a mesh) of two parsed OBJ files with the same faces; edges
/// shared by more than two faces are allowed (see the module docs).
pub fn space_pair(
    source: &ObjTemplate,
    target: &ObjTemplate,
    name: Option<String>,
) -> Result<Pair3, ObjError> {
    pair_of(source, target, name)
}

/// Reads an OBJ mesh in the plane: the `v` lines' x, y in file order and the faces split into
/// triangles (0-based).
pub fn read_obj(text: &str) -> Result<(Vec<DVec2>, Vec<Triangle>), ObjError> {
    let file = ObjTemplate::parse(text)?;
    let (triangles, _) = triangulate::<DVec2>(&[(Side::Source, &file)])?;
    Ok((points_of(&file), triangles))
}

/// Reads an OBJ mesh in space: the `v` lines' x, y, z in file order and the faces split into
/// triangles (0-based).
pub fn read_obj3(text: &str) -> Result<(Vec<DVec3>, Vec<Triangle>), ObjError> {
    let file = ObjTemplate::parse(text)?;
    let (triangles, _) = triangulate::<DVec3>(&[(Side::Source, &file)])?;
    Ok((file.positions(), triangles))
}

/// N poses' positions (one list per pose) and their one triangle list.
pub type Poses<P> = (Vec<Vec<P>>, Vec<Triangle>);

/// Reads N poses of one OBJ mesh (the same faces and `v` count in every text) with one
/// triangulation for all: each polygon is split by the ear clipping of the pair path, valid in
/// every pose at once, so poses whose quads bend differently still share their triangles.
/// Positions are in `P`'s dimension (x, y in the plane). An error comes with the index of the
/// text at fault (0 for a polygon no split suits in all poses).
pub fn read_obj_poses<P: Point>(texts: &[&str]) -> Result<Poses<P>, (usize, ObjError)> {
    let files = texts
        .iter()
        .enumerate()
        .map(|(k, t)| ObjTemplate::parse(t).map_err(|e| (k, e)))
        .collect::<Result<Vec<_>, _>>()?;
    let Some(first) = files.first() else {
        return Ok((Vec::new(), Vec::new()));
    };
    for (k, file) in files.iter().enumerate().skip(1) {
        compare_faces(first, file).map_err(|e| (k, e))?;
    }
    let sides: Vec<(Side, &ObjTemplate)> = files.iter().map(|f| (Side::Source, f)).collect();
    let (triangles, _) = triangulate::<P>(&sides).map_err(|e| (0, e))?;
    Ok((files.iter().map(points_of::<P>).collect(), triangles))
}

/// Builds a plane pair (z ignored) from source and target OBJ texts with identical faces.
pub fn obj_pair(
    source_text: &str,
    target_text: &str,
    name: Option<String>,
) -> Result<Pair, ObjError> {
    let (source, target) = parse_pair(source_text, target_text)?;
    plane_pair(&source, &target, name)
}

/// Builds a 3D pair (two poses of a mesh) from source and target OBJ texts with identical
/// faces; edges shared by more than two faces are allowed (see the module docs).
pub fn obj_pair3(
    source_text: &str,
    target_text: &str,
    name: Option<String>,
) -> Result<Pair3, ObjError> {
    let (source, target) = parse_pair(source_text, target_text)?;
    space_pair(&source, &target, name)
}

/// Parses both texts of an OBJ pair, naming the side in errors.
pub fn parse_pair(
    source_text: &str,
    target_text: &str,
) -> Result<(ObjTemplate, ObjTemplate), ObjError> {
    Ok((
        parse_side(Side::Source, source_text)?,
        parse_side(Side::Target, target_text)?,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::topology::boundary_edges;
    use proptest::prelude::*;

    const SQUARE: &str = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 3 4\n";
    const WIDE: &str = "v 0 0 5\nv 2 0 5\nv 2 1 5\nv 0 1 5\nf 1 2 3\nf 1 3 4\n";

    /// A unit cube whose faces carry texture coordinates laid out as a cross: the UV islands
    /// split its corners (14 vt for 8 v), and one face uses the relative form.
    const SEAMED_CUBE: &str = "\
# a seamed cube
mtllib cube.mtl
o Cube
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
v 0 0 1
v 1 0 1
v 1 1 1
v 0 1 1
vt 0.25 0
vt 0.5 0
vt 0 0.25
vt 0.25 0.25
vt 0.5 0.25
vt 0.75 0.25
vt 1 0.25
vt 0 0.5
vt 0.25 0.5
vt 0.5 0.5
vt 0.75 0.5
vt 1 0.5
vt 0.25 0.75
vt 0.5 0.75
vn 0 0 -1
vn 0 0 1
usemtl wood
s off
g bottom
f 1/4/1 4/9/1 3/10/1 2/5/1
g top
f 5/1/2 6/2/2 7/5/2 8/4/2
g sides
f 1/3 2/4 6/9 5/8
f 2/5 3/6 7/11 6/10
f 3/6/ 4/7 8/12 7/11
f -8/13 -4/14 -1/10 -5/9
l 1 7
p 3
";

    fn cube_moved() -> String {
        // The same file with every v line moved: x doubled, z + 1.
        SEAMED_CUBE
            .lines()
            .map(|l| match l.strip_prefix("v ") {
                Some(rest) => {
                    let c: Vec<f64> = rest.split(' ').map(|t| t.parse().expect("n")).collect();
                    format!("v {} {} {}", 2.0 * c[0], c[1], c[2] + 1.0)
                }
                None => l.to_owned(),
            })
            .collect::<Vec<_>>()
            .join("\n")
            + "\n"
    }

    /// `text` with every v line moved by `d`.
    fn moved_by(text: &str, d: DVec3) -> String {
        text.lines()
            .map(|l| match l.strip_prefix("v ") {
                Some(rest) => {
                    let c: Vec<f64> = rest.split(' ').map(|t| t.parse().expect("n")).collect();
                    format!("v {} {} {}\n", c[0] + d.x, c[1] + d.y, c[2] + d.z)
                }
                None => format!("{l}\n"),
            })
            .collect()
    }

    fn fixture() -> String {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/fixtures/obj/spot_control_mesh_texture.obj"
        );
        std::fs::read_to_string(path).expect("the spot fixture")
    }

    /// Edge-connected components of a triangle list.
    fn components(n: usize, triangles: &[Triangle]) -> usize {
        let mut parent: Vec<usize> = (0..n).collect();
        fn root(parent: &mut [usize], mut i: usize) -> usize {
            while parent[i] != i {
                parent[i] = parent[parent[i]];
                i = parent[i];
            }
            i
        }
        for t in triangles {
            for e in [[t[0], t[1]], [t[1], t[2]]] {
                let (a, b) = (root(&mut parent, e[0]), root(&mut parent, e[1]));
                parent[a] = b;
            }
        }
        (0..n).filter(|&i| root(&mut parent, i) == i).count()
    }

    /// The vector area of a triangle (half the cross product).
    fn vector_area(p: &[DVec3], t: Triangle) -> DVec3 {
        0.5 * (p[t[1]] - p[t[0]]).cross(p[t[2]] - p[t[0]])
    }

    #[test]
    fn two_triangle_square() {
        let pair = obj_pair(SQUARE, WIDE, Some("sq".into())).expect("valid");
        assert_eq!(pair.name(), Some("sq"));
        assert_eq!(pair.triangles(), &[[0, 1, 2], [0, 2, 3]]);
        assert_eq!(pair.source()[2], DVec2::new(1.0, 1.0));
        assert_eq!(pair.target()[1], DVec2::new(2.0, 0.0));
    }

    #[test]
    fn two_poses_in_space_keep_z() {
        let pair = obj_pair3(SQUARE, WIDE, Some("sq".into())).expect("valid");
        assert_eq!(pair.triangles(), &[[0, 1, 2], [0, 2, 3]]);
        assert_eq!(pair.source()[2], DVec3::new(1.0, 1.0, 0.0));
        assert_eq!(pair.target()[1], DVec3::new(2.0, 0.0, 5.0));
        assert_eq!(
            obj_pair(SQUARE, WIDE, None).expect("valid").target()[1],
            DVec2::new(2.0, 0.0)
        );
    }

    #[test]
    fn a_uv_seam_does_not_split_vertices() {
        let (points, triangles) = read_obj3(SEAMED_CUBE).expect("valid");
        assert_eq!(points.len(), 8, "one vertex per v line");
        assert_eq!(triangles.len(), 12);
        assert_eq!(components(8, &triangles), 1);
        assert!(boundary_edges(&triangles).is_empty(), "closed: not torn");
        // Every face is oriented outwards: the vector areas sum to zero (closed) and the
        // divergence theorem gives volume 1.
        let total: DVec3 = triangles.iter().map(|&t| vector_area(&points, t)).sum();
        assert!(total.length() < 1e-12);
        let volume: f64 = triangles
            .iter()
            .map(|t| points[t[0]].dot(points[t[1]].cross(points[t[2]])) / 6.0)
            .sum();
        assert!((volume - 1.0).abs() < 1e-12, "{volume}");
        // The relative face -8 -4 -1 -5 is 1 5 8 4 (the x = 0 side).
        assert_eq!(&triangles[10..], &[[0, 4, 7], [0, 7, 3]]);
        let pair = obj_pair3(SEAMED_CUBE, &cube_moved(), None).expect("a valid pair");
        assert_eq!(pair.vertex_count(), 8);
        assert_eq!(pair.target()[6], DVec3::new(2.0, 1.0, 2.0));
    }

    #[test]
    fn the_spot_control_mesh_stays_one_closed_surface() {
        let text = fixture();
        let v_lines = text.lines().filter(|l| l.starts_with("v ")).count();
        let file = ObjTemplate::parse(&text).expect("valid");
        assert_eq!(file.vertex_count(), v_lines);
        assert_eq!(v_lines, 188);
        let (points, triangles) = read_obj3(&text).expect("valid");
        assert_eq!(points.len(), 188);
        // 4 triangles, 160 quads and 16 pentagons.
        assert_eq!(triangles.len(), 4 + 160 * 2 + 16 * 3);
        assert_eq!(components(points.len(), &triangles), 1);
        assert!(boundary_edges(&triangles).is_empty(), "torn open");
        // Genus 0: V − E + F = 2.
        let mut edges: Vec<[usize; 2]> = triangles
            .iter()
            .flat_map(|t| [[t[0], t[1]], [t[1], t[2]], [t[2], t[0]]])
            .map(|[a, b]| [a.min(b), a.max(b)])
            .collect();
        edges.sort_unstable();
        edges.dedup();
        assert_eq!(
            points.len() as i64 - edges.len() as i64 + triangles.len() as i64,
            2
        );
        // Each polygon's triangles carry its Newell vector area (they tile it, same side).
        let mut k = 0;
        for face in &file.faces {
            let n = face.corners.len() - 2;
            let sum: DVec3 = triangles[k..k + n]
                .iter()
                .map(|&t| vector_area(&points, t))
                .sum();
            let newell_area = 0.5 * newell(&file.face_points(face));
            assert!((sum - newell_area).length() < 1e-12 * newell_area.length().max(1.0));
            k += n;
        }
        // The first v line, exactly as written.
        assert_eq!(points[0], DVec3::new(0.413568, -0.285346, -0.140958));
    }

    #[test]
    fn coordinates_keep_full_precision_and_file_order() {
        // The faces use the vertices in the order 3, 1, 2: the numbering stays the file's.
        let text = "v 0.3 0.1 0\nv 1 0.7 0\nv 0 1 0.30000000000000004\nf 3 1 2\n";
        let (points, triangles) = read_obj3(text).expect("valid");
        assert_eq!(points[0].x, 0.3);
        assert_eq!(points[0].x.to_bits(), 0.3f64.to_bits());
        assert_eq!(points[2].z, 0.30000000000000004);
        assert_eq!(points[1], DVec3::new(1.0, 0.7, 0.0));
        assert_eq!(triangles, vec![[2, 0, 1]]);
        // w and vertex colours after x y z are tolerated.
        let (points, _) =
            read_obj3("v 1 2 3 1.0\nv 4 5 6 0.5 0.5 0.5\nv 0 0 1\nf 1 2 3\n").expect("valid");
        assert_eq!(points[1], DVec3::new(4.0, 5.0, 6.0));
    }

    #[test]
    fn a_concave_pentagon_is_tiled_by_three_triangles() {
        // An arrow-head pentagon, concave at (1, 1); the fan from corner 1 would stick out.
        let text = "v 0 0 0\nv 2 0 0\nv 2 2 0\nv 1 1 0\nv 0 2 0\nf 1 2 3 4 5\n";
        let (points, triangles) = read_obj(text).expect("valid");
        assert_eq!(triangles.len(), 3);
        let polygon_area = {
            let n = points.len();
            (0..n)
                .map(|i| points[i].perp_dot(points[(i + 1) % n]))
                .sum::<f64>()
                / 2.0
        };
        assert_eq!(polygon_area, 3.0);
        let areas: Vec<f64> = triangles
            .iter()
            .map(|&t| crate::math::geometry::triangle_area(&points, t))
            .collect();
        assert!(
            areas.iter().all(|&a| a > 0.0),
            "oriented like the face: {areas:?}"
        );
        assert!((areas.iter().sum::<f64>() - polygon_area).abs() < 1e-12);
        // Every triangle's centroid lies inside the pentagon (not in the notch).
        for &t in &triangles {
            let c = (points[t[0]] + points[t[1]] + points[t[2]]) / 3.0;
            assert!(
                !(c.y > 1.0 && c.x > 2.0 - c.y && c.x < c.y),
                "{c} in the notch"
            );
        }
        // The same face tilted in space and given clockwise: same tiling, oriented like it.
        let tilted = "v 0 0 0\nv 0 2 1\nv 2 2 1\nv 1 1 0.5\nv 2 0 0\nf 1 2 3 4 5\n";
        let (p3, t3) = read_obj3(tilted).expect("valid");
        assert_eq!(t3.len(), 3);
        let face_area = 0.5 * newell(&p3);
        let sum: DVec3 = t3.iter().map(|&t| vector_area(&p3, t)).sum();
        assert!((sum - face_area).length() < 1e-12);
        assert!(t3.iter().all(|&t| vector_area(&p3, t).dot(face_area) > 0.0));
        // Far from the origin (centred sums): the same triangles.
        let far = moved_by(text, DVec3::new(1e9, -3e8, 5e8));
        assert_eq!(read_obj3(&far).expect("valid").1, triangles);
        assert_eq!(
            read_obj(&moved_by(text, DVec3::new(1e9, -3e8, 0.0)))
                .expect("valid")
                .1,
            triangles
        );
        // A convex quad gives the fan from its first corner.
        let (_, quad) = read_obj("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n").expect("valid");
        assert_eq!(quad, vec![[0, 1, 2], [0, 2, 3]]);
    }

    #[test]
    fn source_and_target_get_the_same_triangles() {
        // Convex in the source, concave at corner 4 in the target: only the diagonal 2–4
        // splits both, so both get it (a fan from corner 1 would fold the target).
        let source = "v 0 0 0\nv 2 0 0\nv 2 2 0\nv 0 2 0\nf 1 2 3 4\n";
        let target = "v 0 0 0\nv 2 0 0\nv 2 2 0\nv 1.5 0.5 0\nf 1 2 3 4\n";
        let pair = obj_pair(source, target, None).expect("valid");
        assert_eq!(pair.triangles(), &[[1, 2, 3], [0, 1, 3]]);
        // (The target's corner 4 sits inside the fan's first triangle.)
        for shape in [pair.source(), pair.target()] {
            assert!(
                pair.triangles()
                    .iter()
                    .all(|&t| crate::math::geometry::triangle_area(shape, t) > 0.0)
            );
        }
        // Concave at opposite corners: no diagonal fits both.
        let other = "v 1.5 1.5 0\nv 2 0 0\nv 2 2 0\nv 0 2 0\nf 1 2 3 4\n";
        assert_eq!(
            obj_pair(other, target, None),
            Err(ObjError::Untriangulable { line: 5 })
        );
    }

    #[test]
    fn faces_in_several_groups_are_one_mesh() {
        let two = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\no a\nf 1 2 3\no b\ng x\nf 2 4 3\n";
        let (points, triangles) = read_obj(two).expect("one mesh");
        assert_eq!(points.len(), 4);
        assert_eq!(triangles, vec![[0, 1, 2], [1, 3, 2]]);
    }

    #[test]
    fn every_message_names_its_line() {
        let cases: Vec<(&str, ObjError, &str)> = vec![
            (
                "v 0 0 0\nv 1 0 0\nv 0 1 0\n# faces\nf 1 2 40\n",
                ObjError::IndexOutOfRange {
                    line: 5,
                    index: 40,
                    count: 3,
                },
                "line 5: face refers to vertex 40 but the file has 3 v lines",
            ),
            (
                "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nv 1 1 1\nv 0 0 abc\n",
                ObjError::NotANumber {
                    line: 6,
                    token: "abc".into(),
                },
                "line 6: not a number 'abc'",
            ),
            (
                "v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n",
                ObjError::NonFinite {
                    line: 2,
                    token: "nan".into(),
                },
                "line 2: 'nan' is not a finite number",
            ),
            (
                "v 0 0 0\nv 1e400 0 0\nv 0 1 0\nf 1 2 3\n",
                ObjError::NonFinite {
                    line: 2,
                    token: "1e400".into(),
                },
                "line 2: '1e400' is not a finite number",
            ),
            (
                "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n",
                ObjError::DegenerateFace { line: 4 },
                "line 4: face is degenerate",
            ),
            (
                "v 0 0 0\nv 1 0 0\nv 5 5 5\nv 0 1 0\nf 1 2 4\n",
                ObjError::UnusedVertex { line: 3, vertex: 3 },
                "line 3: vertex 3 (this v line) is used by no face",
            ),
            (
                "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\ng again\nf 2 3 1\n",
                ObjError::DuplicateFace {
                    first: 4,
                    second: 6,
                },
                "line 6: face repeats the face on line 4",
            ),
            (
                "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 2 3\n",
                ObjError::RepeatedCorner { line: 4, vertex: 2 },
                "line 4: face uses vertex 2 twice",
            ),
            (
                "v 0 0 0\nv 1 0 0\nf 1 2 -3\nv 0 1 0\n",
                ObjError::RelativeOutOfRange {
                    line: 3,
                    index: -3,
                    before: 2,
                },
                "line 3: face refers to vertex -3 but only 2 v lines come before it",
            ),
            (
                "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n",
                ObjError::IndexZero { line: 4 },
                "line 4: face refers to vertex 0",
            ),
            (
                "v 0 0 0\nv 1 0\nv 0 1 0\nf 1 2 3\n",
                ObjError::MissingCoordinate { line: 2, found: 2 },
                "line 2: a v line needs x, y and z",
            ),
            (
                "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2/x 3\n",
                ObjError::BadCorner {
                    line: 4,
                    token: "2/x".into(),
                },
                "line 4: '2/x' is not a face corner",
            ),
            (
                "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n",
                ObjError::TooFewCorners {
                    line: 4,
                    corners: 2,
                },
                "line 4: a face needs at least 3 vertices",
            ),
            (
                "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 \\\n 3\n",
                ObjError::Continuation { line: 4 },
                "line 4: a line continued",
            ),
            (
                "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 4 3 2\n",
                ObjError::RepeatedCorner { line: 5, vertex: 2 },
                "line 5: face uses vertex 2 twice",
            ),
            (
                "v 0 0 0\nv 4 0 0\nv 0 1 0\nv 1 3 0\nf 1 2 3 4\n",
                ObjError::Untriangulable { line: 5 },
                "line 5: face cannot be split",
            ),
            (
                "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 2e12\nf 1 2 3\nf 1 2 4\n",
                ObjError::TooLarge { line: 4 },
                "line 4: a coordinate is larger than",
            ),
            ("v 0 0 0\nv 1 0 0\n", ObjError::NoFaces, "no faces"),
        ];
        for (text, error, says) in cases {
            let got = ObjTemplate::parse(text)
                .and_then(|f| triangulate::<DVec2>(&[(Side::Source, &f)]).map(|_| ()));
            assert_eq!(got, Err(error), "{text:?}");
            let message = got.unwrap_err().to_string();
            assert!(
                message.starts_with(says) || message.contains(says),
                "{message}"
            );
        }
        // A BOM, CRLF line endings and comments do not disturb the numbering.
        let crlf = "\u{feff}v 0 0 0\r\nv 1 0 0 # right\r\nv 0 1 0\r\nf 1 2 9\r\n";
        assert_eq!(
            ObjTemplate::parse(crlf),
            Err(ObjError::IndexOutOfRange {
                line: 4,
                index: 9,
                count: 3
            })
        );
    }

    #[test]
    fn pair_mismatches_name_the_face_in_each_file() {
        let other = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n# swapped\nf 1 2 3\nf 1 4 3\n";
        let err = obj_pair3(SQUARE, other, None).unwrap_err();
        assert_eq!(
            err,
            ObjError::DifferentFaces {
                face: 2,
                source_line: 6,
                target_line: 7,
                source_face: Corners(vec![1, 3, 4]),
                target_face: Corners(vec![1, 4, 3]),
            }
        );
        assert_eq!(
            err.to_string(),
            "face 2 differs: it is 'f 1 3 4' on line 6 of the source but 'f 1 4 3' on line 7 of the target"
        );
        assert_eq!(
            obj_pair(
                SQUARE,
                "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 3 4\nf 4 2 1\n",
                None
            ),
            Err(ObjError::FaceCountMismatch {
                source_faces: 2,
                target_faces: 3,
                side: Side::Target,
                line: 7
            })
        );
        assert_eq!(
            obj_pair(
                SQUARE,
                "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 1 0\nf 1 2 3\nf 1 3 5\nf 1 3 4\n",
                None
            )
            .map(|_| ()),
            Err(ObjError::DifferentFaces {
                face: 2,
                source_line: 6,
                target_line: 7,
                source_face: Corners(vec![1, 3, 4]),
                target_face: Corners(vec![1, 3, 5]),
            })
        );
        assert_eq!(
            obj_pair("v 0 0 0\nv 1 0 0\n", SQUARE, None),
            Err(ObjError::NoFaces.in_side(Side::Source))
        );
        // Degenerate in the target only: named by the target's line.
        let flat_target = "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 0 1 0\n\nf 1 2 3\nf 1 3 4\n";
        assert_eq!(
            obj_pair3(SQUARE, flat_target, None),
            Err(ObjError::DegenerateFace { line: 6 }.in_side(Side::Target))
        );
        // Upright: a valid face in space, degenerate in the plane (named by line).
        let upright = "v 0 0 0\nv 1 0 0\nv 0 0 1\nf 1 2 3\n";
        assert!(obj_pair3(upright, upright, None).is_ok());
        assert_eq!(
            obj_pair(upright, upright, None),
            Err(ObjError::DegenerateFace { line: 4 }.in_side(Side::Source))
        );
        // Three faces on one edge: refused in the plane (by vertex and line), fine in space.
        let fan = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nv 0 -1 0\nf 1 2 3\nf 2 1 4\nf 1 2 5\n";
        let err = obj_pair(fan, fan, None).unwrap_err();
        assert_eq!(
            err,
            ObjError::NonManifoldEdge {
                edge: [1, 2],
                faces: 3,
                lines: vec![6, 7, 8]
            }
        );
        assert_eq!(
            err.to_string(),
            "the edge between vertices 1 and 2 belongs to 3 triangles (of the faces on lines 6, 7, 8)"
        );
        let fan3 = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nv 0 -1 0\nf 1 2 3\nf 2 1 4\nf 1 2 5\n";
        assert!(obj_pair3(fan3, fan3, None).is_ok());
        assert!(matches!(
            obj_pair3(SQUARE, "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 9 9 9\nf 1 2 3\nf 1 3 4\n", None),
            Err(ObjError::In { side: Side::Target, ref defect }) if **defect == ObjError::UnusedVertex { line: 5, vertex: 5 }
        ));
    }

    #[test]
    fn a_frame_written_like_the_file_reads_back_bit_for_bit() {
        let file = ObjTemplate::parse(SEAMED_CUBE).expect("valid");
        let frame: Vec<DVec3> = file
            .positions()
            .iter()
            .enumerate()
            .map(|(i, p)| *p * 0.1 + DVec3::new(1.0 / 3.0, -1e-20 * i as f64, 12345.678901234567))
            .collect();
        let text = file.frame_text(&frame).expect("same count");
        let back = ObjTemplate::parse(&text).expect("parses");
        assert_eq!(back.positions().len(), frame.len());
        for (a, b) in back.positions().iter().zip(&frame) {
            assert_eq!(
                a.to_array().map(f64::to_bits),
                b.to_array().map(f64::to_bits)
            );
        }
        // Every line but the v lines is the input's, in place.
        let (input, output): (Vec<&str>, Vec<&str>) =
            (SEAMED_CUBE.lines().collect(), text.lines().collect());
        assert_eq!(input.len(), output.len());
        for (a, b) in input.iter().zip(&output) {
            if a.starts_with("v ") {
                assert!(b.starts_with("v "));
            } else {
                assert_eq!(a, b);
            }
        }
        // A plane frame keeps each v line's z and anything after it (w, colours), and CRLF.
        let flat = "v 0 0 7 1.0\r\nv 1 0 7 0.5 0.5 0.5\r\nv 0 1 7\r\nvt 0 0\r\nf 1/1 2/1 3/1\r\n";
        let file = ObjTemplate::parse(flat).expect("valid");
        let text = file
            .frame_text(&[
                DVec2::new(0.1, 0.2),
                DVec2::new(-3.0, 0.3),
                DVec2::new(5.0, 1e-7),
            ])
            .expect("same count");
        assert_eq!(
            text,
            "v 0.1 0.2 7 1.0\r\nv -3 0.3 7 0.5 0.5 0.5\r\nv 5 0.0000001 7\r\nvt 0 0\r\nf 1/1 2/1 3/1\r\n"
        );
        assert!(file.frame_text(&[DVec2::ZERO]).is_err());
        // The minimal OBJ of a non-OBJ input reads back as the same mesh.
        let mut out = Vec::new();
        let points = [DVec3::new(0.1, 0.2, 0.3), DVec3::X, DVec3::Y, DVec3::Z];
        let faces = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
        write_minimal_obj(&mut out, &points, &faces).expect("written");
        let (p, t) = read_obj3(std::str::from_utf8(&out).expect("utf-8")).expect("parses");
        assert_eq!(p, points);
        assert_eq!(t, faces);
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(512))]

        #[test]
        fn random_text_never_panics(text in "[vfog0-9 ./#\\-\n]{0,200}") {
            let _ = read_obj(&text);
            let _ = obj_pair(&text, SQUARE, None);
            let _ = obj_pair3(&text, SQUARE, None);
        }

        #[test]
        fn mutated_obj_never_panics(
            edits in proptest::collection::vec((0usize..64, any::<char>()), 1..6)
        ) {
            let text = crate::mesh::pair::testing::mutate(SQUARE, &edits);
            let _ = obj_pair(&text, SQUARE, None);
            let _ = obj_pair(SQUARE, &text, None);
            let _ = obj_pair3(&text, SQUARE, None);
            if let Ok(file) = ObjTemplate::parse(&text) {
                let frame = file.positions();
                let back = ObjTemplate::parse(&file.frame_text(&frame).expect("same count"));
                prop_assert_eq!(back.map(|b| b.positions()), Ok(frame));
            }
        }

        #[test]
        fn random_polygons_are_tiled(
            radii in proptest::collection::vec(0.2f64..1.0, 3..12),
            tilt in -1.0f64..1.0,
        ) {
            // A star-shaped polygon (concave in places) around the origin, tilted in space.
            let n = radii.len();
            let points: Vec<DVec3> = radii
                .iter()
                .enumerate()
                .map(|(i, r)| {
                    let a = std::f64::consts::TAU * i as f64 / n as f64;
                    let (x, y) = (r * a.cos(), r * a.sin());
                    DVec3::new(x, y, tilt * x)
                })
                .collect();
            let mut text: String = points.iter().map(|p| format!("v {} {} {}\n", p.x, p.y, p.z)).collect();
            text.push('f');
            for i in 1..=n {
                text.push_str(&format!(" {i}"));
            }
            text.push('\n');
            if let Ok((p, t)) = read_obj3(&text) {
                prop_assert_eq!(t.len(), n - 2);
                let face = 0.5 * newell(&p);
                let sum: DVec3 = t.iter().map(|&t| vector_area(&p, t)).sum();
                prop_assert!((sum - face).length() < 1e-9);
                for &t in &t {
                    prop_assert!(vector_area(&p, t).dot(face) > 0.0);
                }
            }
        }
    }
}
