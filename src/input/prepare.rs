//! Turning real shapes into pairs (and N SVG or outline files into `Shapes`, see
//! [`shapes_from_svgs`]): outline pairs, SVG files and OBJ meshes become the pair
//! format of conventions §5, which every method then runs on unchanged.
//!
//! * an outline pair (two closed polygons with corresponding points) gets a compatible mesh
//!   with interior Steiner vertices ([`crate::input::meshing::compatible_mesh`]: valid in both shapes
//!   for every valid pair, improved to `vertices` vertices with good angles in both), then is
//!   optionally refined K times (each triangle into four through its edge midpoints);
//! * two SVG files are read whole and sampled jointly into matched regions
//!   ([`crate::input::sample::region_pairs`]: parts, holes, corners kept) and meshed the same way;
//! * two OBJ meshes with the same faces give the pair directly: a plane pair (z ignored) when
//!   every vertex of both files has one z, else a pair in space ([`load_any`]).
//!
//! Errors name the file at fault and what is wrong with it.

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::input::correspond::MatchMode;
use crate::input::fit::Fit;
use crate::input::meshing::improve::ImproveOptions;
use crate::input::meshing::{CompatibleMesh, MeshOptions, Region, compatible_mesh};
use crate::input::obj::{ObjError, ObjTemplate, obj_pair, parse_pair, plane_pair, space_pair};
use crate::input::outline::{OutlinePair, is_outline_json};
use crate::input::pair_file::{self, dimension_of};
use crate::input::read::file_stem;
use crate::input::sample::{SampleOptions, region_pairs};
use crate::input::triangulate::{refine, refine_per_triangle, refine_shapes};
use crate::mesh::colour::Colour;
use crate::mesh::pair::{Pair, PairError, Side, Triangle};
use crate::mesh::topology::vertex_components;

/// How outlines become a pair.
#[derive(Clone, Debug, PartialEq)]
pub struct PrepareOptions {
    /// Points per SVG ring (`None`: as many as the tolerance needs).
    pub points: Option<usize>,
    /// SVG sampling tolerance, a fraction of the shape's bounding-box diagonal.
    pub tolerance: f64,
    /// How SVG rings are put in correspondence.
    pub match_mode: MatchMode,
    /// Source path node I ↔ target path node J (SVG only).
    pub start: Option<(usize, usize)>,
    /// Vertices wanted in the compatible mesh (boundary included; a dense boundary can force
    /// more).
    pub vertices: usize,
    /// Times each triangle is split into four after meshing.
    pub refine: u32,
    /// The id of the SVG path to use (default: the first closed path).
    pub path_id: Option<String>,
    /// How two SVG files are brought to one size ([`Fit`]; default: their viewBoxes).
    pub fit: Fit,
}

impl PrepareOptions {
    /// Default refinement: none (the mesh already has interior vertices at `vertices`).
    pub const DEFAULT_REFINE: u32 = 0;
    /// Default vertex count of the compatible mesh: fine enough for an icon to bend.
    pub const DEFAULT_VERTICES: usize = crate::input::meshing::improve::DEFAULT_VERTICES;
    /// Most vertices accepted for `vertices` (checked before any work).
    pub const MAX_VERTICES: usize = 200_000;
    /// The most refinement steps accepted (each multiplies the triangles by four).
    pub const MAX_REFINE: u32 = 6;

    /// Checks the values; errors name the option field (`vertices`, `refine`, the sampling
    /// fields), which the command line maps to its flags.
    pub fn validate(&self) -> Result<()> {
        if let Err(crate::input::sample::ShapeError::Option { flag, message }) =
            self.sample_options().validate()
        {
            return Err(Error::option(flag, message));
        }
        if !(3..=Self::MAX_VERTICES).contains(&self.vertices) {
            return Err(Error::option(
                "vertices",
                format!("{} is outside 3..={}", self.vertices, Self::MAX_VERTICES),
            ));
        }
        if self.refine > Self::MAX_REFINE {
            return Err(Error::option(
                "refine",
                format!(
                    "{} is more than {} (each step makes four times the triangles)",
                    self.refine,
                    Self::MAX_REFINE
                ),
            ));
        }
        Ok(())
    }
}

impl PrepareOptions {
    /// The SVG sampling options these stand for.
    pub fn sample_options(&self) -> SampleOptions {
        SampleOptions {
            tolerance: self.tolerance,
            match_mode: self.match_mode,
            start: self.start,
            points: self.points,
            path_id: self.path_id.clone(),
            fit: self.fit,
            ..SampleOptions::default()
        }
    }
}

impl Default for PrepareOptions {
    fn default() -> Self {
        PrepareOptions {
            points: crate::input::sample::DEFAULT_POINTS,
            tolerance: crate::input::sample::DEFAULT_TOLERANCE,
            match_mode: crate::input::sample::DEFAULT_MATCH,
            start: crate::input::sample::DEFAULT_START,
            vertices: Self::DEFAULT_VERTICES,
            refine: Self::DEFAULT_REFINE,
            path_id: None,
            fit: Fit::default(),
        }
    }
}

/// An error about one input file.
fn bad(path: &Path, message: impl ToString) -> Error {
    Error::BadFile {
        path: path.to_owned(),
        message: message.to_string(),
    }
}

/// Reads a file's text; errors name it.
fn read(path: &Path) -> Result<String> {
    crate::input::read::read_input(path, crate::input::read::MAX_INPUT_BYTES)
}

impl PrepareOptions {
    /// The meshing options these stand for.
    pub fn mesh_options(&self) -> MeshOptions {
        MeshOptions {
            improve: ImproveOptions {
                vertices: self.vertices,
                ..ImproveOptions::default()
            },
            ..MeshOptions::default()
        }
    }
}

/// The colour a part without one takes in a pair where other parts have colours: the
/// renderers' default fill (`crate::render::plane::DEFAULT_FILL`), so such a part looks as
/// it does in a pair without colours.
pub const UNCOLOURED_PART: Colour = Colour::rgb(166, 200, 238);

/// The pair of matched regions: one compatible mesh of all parts, then `refine`
/// subdivisions. Errors are reported against `path`.
///
/// `colours[k]` is the fill colour of region pair `k` in the source and in the target (a
/// missing entry counts as no colour); every triangle of that part's mesh gets them
/// ([`Pair::colours`]). Where only one side has a colour it serves both; a part with none
/// takes [`UNCOLOURED_PART`]; a pair where no part has a colour has no colours.
pub fn pair_from_regions(
    name: Option<String>,
    parts: &[(Region, Region)],
    colours: &[[Option<Colour>; 2]],
    options: &PrepareOptions,
    path: &Path,
) -> Result<Pair> {
    let CompatibleMesh {
        source,
        target,
        triangles,
        ..
    } = compatible_mesh(parts, &options.mesh_options()).map_err(|e| bad(path, e))?;
    let per_triangle = triangle_colours(parts, colours, source.len(), &triangles);
    let (source, target, triangles) = refine(&source, &target, &triangles, options.refine);
    let per_triangle = per_triangle.map(|c| refine_per_triangle(&c, options.refine));
    let input = |defect| Error::Input {
        path: path.to_owned(),
        defect,
    };
    Pair::new(name, source, target, triangles)
        .and_then(|pair| pair.with_colours(per_triangle))
        .map_err(input)
}

/// The end colours of every triangle of the compatible mesh of `parts` (`vertices` vertices),
/// or `None` when no part has a colour (see [`pair_from_regions`]).
fn triangle_colours(
    parts: &[(Region, Region)],
    colours: &[[Option<Colour>; 2]],
    vertices: usize,
    triangles: &[Triangle],
) -> Option<Vec<[Colour; 2]>> {
    let first: Vec<&Region> = parts.iter().map(|(a, _)| a).collect();
    let colours: Vec<Vec<Option<Colour>>> = colours.iter().map(|c| c.to_vec()).collect();
    let keys = region_triangle_colours(&first, &colours, 2, vertices, triangles)?;
    Some(keys.iter().map(|k| [k[0], k[1]]).collect())
}

/// The colours of every triangle of the compatible mesh of N shapes' regions (`regions`: the
/// first shape's, `vertices` vertices) in each of the `shapes` shapes: `colours[r][k]` is region
/// r's colour in shape k (a missing entry counts as no colour). A region with no colour in a
/// shape takes its colour in the nearest shape before (else after) that has one, a region with
/// none anywhere [`UNCOLOURED_PART`]; `None` when no region has a colour.
///
/// The mesh numbers the boundary points first, region after region (each region's outer ring,
/// then its holes), and no triangle joins two regions, so the lowest vertex of a triangle's
/// connected component is a boundary point of its own region.
fn region_triangle_colours(
    regions: &[&Region],
    colours: &[Vec<Option<Colour>>],
    shapes: usize,
    vertices: usize,
    triangles: &[Triangle],
) -> Option<Vec<Vec<Colour>>> {
    let given = |r: usize, k: usize| colours.get(r).and_then(|c| c.get(k)).copied().flatten();
    if (0..regions.len()).all(|r| (0..shapes).all(|k| given(r, k).is_none())) {
        return None;
    }
    let keys: Vec<Vec<Colour>> = (0..regions.len())
        .map(|r| {
            (0..shapes)
                .map(|k| {
                    (0..=k)
                        .rev()
                        .find_map(|j| given(r, j))
                        .or_else(|| (k..shapes).find_map(|j| given(r, j)))
                        .unwrap_or(UNCOLOURED_PART)
                })
                .collect()
        })
        .collect();
    // The first boundary point of each region: region r owns vertices first[r]..first[r + 1].
    let first: Vec<usize> = regions
        .iter()
        .scan(0usize, |next, region| {
            let start = *next;
            *next += region.outer.len() + region.holes.iter().map(Vec::len).sum::<usize>();
            Some(start)
        })
        .collect();
    let component = vertex_components(vertices, triangles);
    let mut lowest = vec![usize::MAX; vertices];
    for (v, &c) in component.iter().enumerate() {
        lowest[c] = lowest[c].min(v);
    }
    let region_of = |v: usize| first.partition_point(|&f| f <= v).saturating_sub(1);
    Some(
        triangles
            .iter()
            .map(|t| keys[region_of(lowest[component[t[0]]])].clone())
            .collect(),
    )
}

/// The pair of an outline pair (see the module docs). Errors are reported against `path`.
pub fn pair_from_outlines(
    outlines: &OutlinePair,
    options: &PrepareOptions,
    path: &Path,
) -> Result<Pair> {
    let region = |ring: &[glam::DVec2]| Region {
        outer: ring.to_vec(),
        holes: Vec::new(),
    };
    let parts = [(region(&outlines.source), region(&outlines.target))];
    pair_from_regions(outlines.name.clone(), &parts, &[], options, path)
}

/// The pair of two SVG files (see the module docs).
pub fn pair_from_svgs(source: &Path, target: &Path, options: &PrepareOptions) -> Result<Pair> {
    options.validate()?;
    let (a, b) = (read(source)?, read(target)?);
    let parts = region_pairs(&a, &b, &options.sample_options()).map_err(|e| {
        let path = if e.side() == Some(Side::Target) {
            target
        } else {
            source
        };
        bad(path, e)
    })?;
    let name = source
        .file_stem()
        .zip(target.file_stem())
        .map(|(a, b)| format!("{}-to-{}", a.to_string_lossy(), b.to_string_lossy()));
    pair_from_regions(name, &parts.regions, &parts.colours, options, source)
}

/// The pair of two OBJ meshes with the same faces, in the plane (z ignored).
pub fn pair_from_objs(source: &Path, target: &Path) -> Result<Pair> {
    let (s, t) = (read(source)?, read(target)?);
    let name = file_stem(source);
    obj_pair(&s, &t, name).map_err(|e| blame_obj(source, target, e))
}

/// An OBJ pair's error against the file at fault: a defect of one file names that file, extra
/// faces name the file that has them; another mismatch between them names the source.
fn blame_obj(source: &Path, target: &Path, e: ObjError) -> Error {
    let side = match &e {
        ObjError::In { side, .. }
        | ObjError::FaceCountMismatch { side, .. }
        | ObjError::Pair(PairError::NonFinite { side, .. })
        | ObjError::Pair(PairError::TooLarge { side, .. })
        | ObjError::Pair(PairError::Degenerate { side, .. }) => *side,
        _ => Side::Source,
    };
    bad(if side == Side::Target { target } else { source }, e)
}

/// A file name's extension in lower case.
fn extension(path: &Path) -> String {
    path.extension()
        .map(|e| e.to_string_lossy().to_lowercase())
        .unwrap_or_default()
}

/// Where a pair comes from.
#[derive(Clone, Debug, PartialEq)]
pub enum Source {
    /// One JSON file: a pair file or an outline pair.
    File(PathBuf),
    /// Two shape files (SVG or OBJ, told by their extension).
    Files(PathBuf, PathBuf),
}

/// Loads a pair from a pair file, an outline file, two SVG files or two OBJ files.
pub fn load(source: &Source, options: &PrepareOptions) -> Result<Pair> {
    match source {
        Source::File(path) => {
            let text = read(path)?;
            if is_outline_json(&text) {
                options.validate()?;
                let outlines = OutlinePair::from_json(&text).map_err(|e| bad(path, e))?;
                pair_from_outlines(&outlines, options, path)
            } else {
                pair_file::parse(&text).map_err(|defect| Error::Input {
                    path: path.clone(),
                    defect,
                })
            }
        }
        Source::Files(a, b) => match (extension(a).as_str(), extension(b).as_str()) {
            ("svg", "svg") => pair_from_svgs(a, b, options),
            ("obj", "obj") => pair_from_objs(a, b),
            (x, y) => Err(bad(
                a,
                format!(
                    "`source` and `target` must both be .svg or both be .obj (got .{x} and .{y})"
                ),
            )),
        },
    }
}

/// The canvas the pair's shapes are drawn on when `source` is two SVG files, `[x, y, width,
/// height]` with y down, for [`crate::record::trajectory::Trajectory::view_box`]; `None` for any
/// other input. With `fit` [`Fit::ViewBox`] or [`Fit::Bbox`] the target is drawn in the source's
/// frame, so this is the source's canvas ([`crate::input::svg::canvas`]); with [`Fit::None`] it
/// is the union of both files' canvases. Errors name the file that does not parse.
pub fn view_box(source: &Source, fit: Fit) -> Result<Option<[f64; 4]>> {
    let Source::Files(a, b) = source else {
        return Ok(None);
    };
    if extension(a) != "svg" || extension(b) != "svg" {
        return Ok(None);
    }
    let canvas = |path: &Path| crate::input::svg::canvas(&read(path)?).map_err(|e| bad(path, e));
    let p = canvas(a)?;
    if fit != Fit::None {
        return Ok(Some(p));
    }
    let q = canvas(b)?;
    let (x0, y0) = (p[0].min(q[0]), p[1].min(q[1]));
    let x1 = (p[0] + p[2]).max(q[0] + q[2]);
    let y1 = (p[1] + p[3]).max(q[1] + q[3]);
    Ok(Some([x0, y0, x1 - x0, y1 - y0]))
}

#[doc(hidden)]
use crate::mesh::pair::AnyPair;

/// Loads a pair of either dimension: a pair file with three coordinates per point gives a
/// [`AnyPair::Space`]; everything else loads as [`load`] does.
pub fn load_any(source: &Source, options: &PrepareOptions) -> Result<AnyPair> {
    load_with_obj(source, options).map(|(pair, _)| pair)
}

/// [`load_any`], and for two OBJ files the source file parsed ([`ObjTemplate`]), so a run's
/// frames can be written as OBJ files like it. Each file is read and parsed once.
pub fn load_with_obj(
    source: &Source,
    options: &PrepareOptions,
) -> Result<(AnyPair, Option<ObjTemplate>)> {
    if let Source::Files(a, b) = source
        && [a, b].iter().all(|p| extension(p) == "obj")
    {
        let (s, t) = (read(a)?, read(b)?);
        let (s, t) = parse_pair(&s, &t).map_err(|e| blame_obj(a, b, e))?;
        let name = file_stem(a);
        // A plane pair when every vertex of both files has one z, else a pair in space.
        let pair = if s.is_flat() && t.is_flat() {
            plane_pair(&s, &t, name).map(AnyPair::Plane)
        } else {
            space_pair(&s, &t, name).map(AnyPair::Space)
        };
        return pair.map(|p| (p, Some(s))).map_err(|e| blame_obj(a, b, e));
    }
    if let Source::File(path) = source {
        let text = read(path)?;
        if !is_outline_json(&text) && dimension_of(&text) == Some(3) {
            return pair_file::parse(&text)
                .map(|p| (AnyPair::Space(p), None))
                .map_err(|defect| Error::Input {
                    path: path.clone(),
                    defect,
                });
        }
    }
    load(source, options).map(|p| (AnyPair::Plane(p), None))
}

/// The N shapes of matched regions (`shapes[k]`: the parts of shape k): one compatible mesh
/// valid in all ([`crate::input::meshing::compatible_meshes`]), as a [`Shapes`](crate::mesh::shapes::Shapes). A meshing
/// defect of one shape is reported against its file in `paths`.
pub fn shapes_from_regions(
    name: Option<String>,
    shapes: &[Vec<Region>],
    colours: &[Vec<Option<Colour>>],
    options: &PrepareOptions,
    paths: &[PathBuf],
) -> Result<crate::mesh::shapes::Shapes<glam::DVec2>> {
    use crate::input::meshing::{MeshError, compatible_meshes};
    fn shape_of(e: &MeshError) -> usize {
        match e {
            MeshError::InShapes { shape, .. } => *shape,
            MeshError::PartCountMismatch { shape, .. } => *shape,
            MeshError::InPart { defect, .. } => shape_of(defect),
            _ => 0,
        }
    }
    let mesh = compatible_meshes(shapes, &options.mesh_options()).map_err(|e| {
        let k = shape_of(&e).min(paths.len().saturating_sub(1));
        bad(&paths[k], e)
    })?;
    let first: Vec<&Region> = shapes
        .first()
        .map(|s| s.iter().collect())
        .unwrap_or_default();
    let per_triangle = region_triangle_colours(
        &first,
        colours,
        shapes.len(),
        mesh.positions.first().map_or(0, Vec::len),
        &mesh.triangles,
    );
    // `refine` splits every triangle by its edge midpoints in every shape at once.
    let (positions, triangles) = if options.refine > 0 {
        let shapes: Vec<&[glam::DVec2]> = mesh.positions.iter().map(Vec::as_slice).collect();
        refine_shapes(&shapes, &mesh.triangles, options.refine)
    } else {
        (mesh.positions, mesh.triangles)
    };
    let per_triangle = per_triangle.map(|c| refine_per_triangle(&c, options.refine));
    let triangles: Vec<[i64; 3]> = triangles.iter().map(|t| t.map(|v| v as i64)).collect();
    let named: Vec<(Option<String>, Vec<glam::DVec2>)> = positions
        .into_iter()
        .zip(paths)
        .map(|(p, path)| (file_stem(path), p))
        .collect();
    crate::mesh::shapes::Shapes::from_raw(name, &triangles, named).map_err(|e| {
        use crate::mesh::shapes::ShapesError;
        let k = match &e {
            ShapesError::Shape { shape, .. } | ShapesError::CountMismatch { shape, .. } => *shape,
            _ => 0,
        };
        // The mesh is ours, not the file's: say what may avoid the defect.
        bad(
            &paths[k.min(paths.len().saturating_sub(1))],
            format!("{e} (in the mesh made for these files; another `vertices` or `tolerance` may avoid it)"),
        )
    })?
    .with_colours(per_triangle)
    .map_err(|e| bad(&paths[0], e))
}

/// N ≥ 2 SVG files as [`Shapes`](crate::mesh::shapes::Shapes): every file is matched through
/// the first ([`crate::input::hub`]: parts and holes met, cut or grown out of points as for a
/// pair) and sampled jointly with it, the first file's samplings are merged so that every shape
/// keeps its own samples, and the N shapes are meshed compatibly ([`shapes_from_regions`]).
/// Errors name the file at fault.
pub fn shapes_from_svgs(
    paths: &[PathBuf],
    options: &PrepareOptions,
) -> Result<crate::mesh::shapes::Shapes<glam::DVec2>> {
    options.validate()?;
    if paths.len() < 2 {
        return Err(Error::option(
            "keys",
            "give at least two SVG files".to_owned(),
        ));
    }
    let texts: Vec<String> = paths.iter().map(|p| read(p)).collect::<Result<_>>()?;
    let sample = options.sample_options();
    let mut read_shapes = Vec::with_capacity(texts.len());
    for (k, text) in texts.iter().enumerate() {
        let mut shape =
            crate::input::svg::read_shape(text, sample.path_id.as_deref(), sample.corner_angle)
                .map_err(|e| bad(&paths[k], e))?;
        if k > 0 {
            crate::input::sample::fit_onto(
                &mut shape,
                &read_shapes[0],
                [&texts[0], text],
                sample.fit,
            )
            .map_err(|e| {
                bad(
                    if e.side() == Some(Side::Source) {
                        &paths[0]
                    } else {
                        &paths[k]
                    },
                    e,
                )
            })?;
        }
        read_shapes.push(shape);
    }
    let sets = crate::input::hub::region_sets(&read_shapes, &sample)
        .map_err(|e| bad(&paths[e.file.min(paths.len() - 1)], e.error))?;
    let (shapes, colours) = (sets.shapes, sets.colours);
    let stems: Vec<String> = paths
        .iter()
        .map(|p| file_stem(p).unwrap_or_else(|| "shape".into()))
        .collect();
    shapes_from_regions(Some(stems.join("-")), &shapes, &colours, options, paths)
}

/// Outline files as [`Shapes`](crate::mesh::shapes::Shapes): each file gives its two outlines
/// (source, then target) as two consecutive shapes, all with one point count, corresponding
/// point by point as given; meshed compatibly ([`shapes_from_regions`]).
pub fn shapes_from_outlines(
    paths: &[PathBuf],
    options: &PrepareOptions,
) -> Result<crate::mesh::shapes::Shapes<glam::DVec2>> {
    options.validate()?;
    let mut shapes = Vec::new();
    let mut owners = Vec::new();
    for p in paths {
        let o = OutlinePair::from_json(&read(p)?).map_err(|e| bad(p, e))?;
        for ring in [o.source, o.target] {
            if let Some(first) = shapes.first() {
                let first: &Vec<Region> = first;
                if ring.len() != first[0].outer.len() {
                    return Err(bad(
                        p,
                        format!(
                            "its outlines have {} points, but {}'s have {}",
                            ring.len(),
                            paths[0].display(),
                            first[0].outer.len()
                        ),
                    ));
                }
            }
            shapes.push(vec![Region {
                outer: ring,
                holes: Vec::new(),
            }]);
            owners.push(p.clone());
        }
    }
    let name = file_stem(&paths[0]);
    shapes_from_regions(name, &shapes, &[], options, &owners)
}
