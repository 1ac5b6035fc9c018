//! Writing a run's output folder (conventions §5): `trajectory.json`, `energy.csv`,
//! `frames/frame_NNNNN.png`, `morph.gif`, `strip.png` and `strip.gif`, and on request
//! `frames/frame_NNNNN.obj` ([`ObjFrames`]): each frame as an OBJ file like the input's.
//!
//! A run in the plane is drawn by a [`Scene`], a mesh in space by a [`Scene3`]; both are a
//! [`Film`], which is all [`write_run`] and [`crate::workflow::compare`] need, so the files of a 3D run
//! are written by the same code and in the same way as those of a 2D run.
//!
//! [`write_run`] claims its folder ([`OutDir`]: locked, files staged in a private folder and
//! renamed into place at the end, never through a planted symlink), so the folder holds
//! exactly one complete run; [`write_run_into`] writes into a folder already claimed (the CLI
//! claims before computing; demo nests two runs in one claim). Every file is written through
//! an exclusive temporary file with an unpredictable name ([`write_atomic_with`]).
//!
//! Memory stays bounded whatever the frame count: frames are rendered a chunk at a time
//! (at most [`FRAME_BUDGET_BYTES`] of pixmaps at once). When all of a run's frames fit in that
//! budget they are rendered once; otherwise in two passes: one renders the frames, writes the
//! PNGs and counts the GIF palette's colours, the other reads the PNGs back (drawing a frame
//! again only if its PNG is not exactly its pixmap) and indexes them into the GIF in order
//! ([`GifWriter`]). The files are byte-identical either way.

use std::fs;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use glam::{DVec2, DVec3};
use rayon::prelude::*;
use tiny_skia::Pixmap;

use crate::error::{Error, Result};
use crate::input::obj::{ObjTemplate, write_minimal_obj};
use crate::math::point::Point;
use crate::math::procrustes::{fit_rigid, fit_rigid3};
use crate::mesh::topology::boundary_edges;
use crate::method::simulate::LogRow;
use crate::record::trajectory::{Trajectory, Trajectory3};
use crate::render::animation::{GifWriter, PaletteBuilder, encode_gif};
use crate::render::distortion::{
    Measure, colour, colour_bar, distortion, render_distortion_frame, shared_max, with_colour_bar,
};
use crate::render::plane::{Overlay, Style, Viewport, encode_png, render_frames, strip};
use crate::render::space::{
    Camera, Shading, View3, distortion3, plane_points, render_frame3, shared_max3, silhouette_edges,
};
use crate::write::outdir::OutDir;

/// How frames, GIFs and strips are drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderOptions {
    /// Frame width in pixels.
    pub width: u32,
    /// Frame height in pixels.
    pub height: u32,
    /// GIF frames per second.
    pub fps: f64,
    /// Colours, line widths, wireframe on/off, margin.
    pub style: Style,
    /// Draw the target's outline faintly under every frame, rigidly fitted onto the last frame
    /// (the simulator's energies are rigid-invariant, so the run ends at a rigid image of Q).
    pub target_outline: bool,
    /// How many evenly chosen frames the strip shows.
    pub strip_frames: usize,
    /// Height of one strip cell in pixels (its width follows the frame's aspect).
    pub strip_height: u32,
    /// Fill each triangle by its distortion against the target instead of one colour, with a
    /// colour bar to the right of every frame and of the strip.
    pub colour_by: Option<Measure>,
}

impl RenderOptions {
    /// Default frame width.
    pub const DEFAULT_WIDTH: u32 = 512;
    /// Default frame height.
    pub const DEFAULT_HEIGHT: u32 = 512;
    /// Default GIF speed.
    pub const DEFAULT_FPS: f64 = 25.0;
    /// Default number of strip cells.
    pub const DEFAULT_STRIP_FRAMES: usize = 8;
    /// Default strip cell height.
    pub const DEFAULT_STRIP_HEIGHT: u32 = 160;

    /// The largest frame side accepted (a frame is 4 bytes a pixel, so 64 MiB at this size;
    /// frames are streamed, a few at a time, so the frame count does not multiply it).
    pub const MAX_FRAME_SIDE: u32 = 4096;

    /// The most pixels a run may draw over all its frames (frames × width × height): 4·10⁹,
    /// i.e. 15,258 frames at 512×512 or 238 at 4096×4096. It bounds the run's time and disk
    /// (its PNGs), not its memory, which streaming bounds.
    pub const MAX_RUN_PIXELS: u64 = 4_000_000_000;

    /// Refuses `frames` frames at this size when they exceed [`Self::MAX_RUN_PIXELS`] (naming
    /// the option fields `frames` and `size`); call it before the run.
    pub fn check_frames(&self, frames: usize) -> Result<()> {
        let per_frame = u64::from(self.width) * u64::from(self.height);
        let total = (frames as u64).checked_mul(per_frame);
        if total.is_none_or(|t| t > Self::MAX_RUN_PIXELS) {
            let most = Self::MAX_RUN_PIXELS / per_frame.max(1);
            return Err(Error::option(
                "frames",
                format!(
                    "{frames} frames of {}x{} px exceed the limit of {} px drawn per run \
                     (at most {most} frames at this `size`); use fewer frames or a smaller `size`",
                    self.width,
                    self.height,
                    Self::MAX_RUN_PIXELS
                ),
            ));
        }
        Ok(())
    }

    /// Checks the values; errors name the option field (`size` for `width` and `height`).
    pub fn validate(&self) -> Result<()> {
        let side = 1..=Self::MAX_FRAME_SIDE;
        if !side.contains(&self.width) || !side.contains(&self.height) {
            return Err(Error::option(
                "size",
                format!(
                    "{}x{} is outside 1..={} px per side",
                    self.width,
                    self.height,
                    Self::MAX_FRAME_SIDE
                ),
            ));
        }
        if !(self.fps.is_finite() && self.fps > 0.0 && self.fps <= 100.0) {
            return Err(Error::option(
                "fps",
                format!("{} is not in (0, 100]", self.fps),
            ));
        }
        if self.strip_frames == 0 {
            return Err(Error::option("strip_frames", "must be at least 1"));
        }
        if !side.contains(&self.strip_height) {
            return Err(Error::option(
                "strip_height",
                format!(
                    "{} is outside 1..={}",
                    self.strip_height,
                    Self::MAX_FRAME_SIDE
                ),
            ));
        }
        let (cell, _) = self.strip_cell();
        let strip_width = (self.strip_frames as u64) * u64::from(cell + STRIP_GAP);
        if strip_width > u64::from(crate::render::plane::MAX_SIDE) {
            return Err(Error::option(
                "strip_frames",
                format!(
                    "{} cells of {cell} px make a strip wider than {} px; use fewer or lower ones",
                    self.strip_frames,
                    crate::render::plane::MAX_SIDE
                ),
            ));
        }
        Ok(())
    }

    /// The GIF frame delay in centiseconds (at least 2: most viewers slow anything faster).
    pub fn delay_centiseconds(&self) -> u16 {
        (100.0 / self.fps).round().clamp(2.0, 65535.0) as u16
    }

    /// The size of one strip cell: `strip_height` tall, the frame's aspect ratio.
    pub fn strip_cell(&self) -> (u32, u32) {
        let h = self.strip_height;
        let w = (f64::from(self.width) * f64::from(h) / f64::from(self.height))
            .round()
            .max(1.0) as u32;
        (w, h)
    }
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            width: Self::DEFAULT_WIDTH,
            height: Self::DEFAULT_HEIGHT,
            fps: Self::DEFAULT_FPS,
            style: Style::default(),
            target_outline: true,
            strip_frames: Self::DEFAULT_STRIP_FRAMES,
            strip_height: Self::DEFAULT_STRIP_HEIGHT,
            colour_by: None,
        }
    }
}

/// A run ready to draw: what [`write_run`] and [`crate::workflow::compare`] need from a scene, so the 2D
/// [`Scene`] and the 3D [`Scene3`] share the writer, the strip and the colour-bar code.
///
/// Implementors draw every frame in one fixed view (chosen when the scene is built), so
/// frames, strips and GIFs of one run line up.
pub trait Film: Sync {
    /// The trajectory's vertex type (`DVec2` or `DVec3`).
    type Point: Point;

    /// The trajectory drawn.
    fn trajectory(&self) -> &Trajectory<Self::Point>;

    /// How it is drawn.
    fn options(&self) -> &RenderOptions;

    /// The size (width, height) of a full frame, without a colour bar.
    fn size(&self) -> (u32, u32);

    /// With `colour_by`: the measure and the largest distortion over all frames (one scale).
    fn distortion_scale(&self) -> Option<(Measure, f64)>;

    /// The frames with the given indices at `size` (width, height), in the scene's fixed view,
    /// rendered in parallel, without colour bars.
    fn frames_at(&self, indices: &[usize], size: (u32, u32)) -> Vec<Pixmap>;

    /// The number of frames in the trajectory.
    fn frame_count(&self) -> usize {
        self.trajectory().frames.len()
    }

    /// Every frame at full size (with the colour bar when colouring by distortion); holds
    /// them all, so prefer [`Film::frames_range`] for long runs.
    fn frames(&self) -> Vec<Pixmap> {
        self.frames_range(0..self.frame_count())
    }

    /// The frames `range` at full size (with the colour bar when colouring by distortion).
    fn frames_range(&self, range: std::ops::Range<usize>) -> Vec<Pixmap> {
        let indices: Vec<usize> = range.collect();
        self.with_bar(self.frames_at(&indices, self.size()))
    }

    /// With distortion colouring, each image with the colour bar to its right.
    fn with_bar(&self, images: Vec<Pixmap>) -> Vec<Pixmap> {
        let Some((measure, max)) = self.distortion_scale() else {
            return images;
        };
        let background = self.options().style.background;
        images
            .iter()
            .map(|image| {
                with_colour_bar(image, &colour_bar(image.height(), max, measure), background)
            })
            .collect()
    }

    /// A row of `strip_frames` evenly chosen frames (first and last included).
    fn strip(&self) -> Result<Pixmap, String> {
        let options = self.options();
        let cells = self.frames_at(
            &strip_indices(self.frame_count(), options.strip_frames),
            options.strip_cell(),
        );
        let row = strip(&cells, STRIP_GAP, options.style.background)?;
        Ok(self.with_bar(vec![row]).remove(0))
    }
}

/// A trajectory drawn: the viewport shared by its frames and the faint target outline.
#[derive(Clone, Debug)]
pub struct Scene<'a> {
    trajectory: &'a Trajectory,
    outline: Option<(Vec<DVec2>, Vec<[usize; 2]>)>,
    viewport: Viewport,
    options: RenderOptions,
    /// With `colour_by`: the measure and the largest distortion over all frames (one scale).
    distortion: Option<(Measure, f64)>,
}

impl<'a> Scene<'a> {
    /// Frames the whole trajectory (and the outline) in one fixed viewport.
    pub fn new(trajectory: &'a Trajectory, options: &RenderOptions) -> Scene<'a> {
        let frames = trajectory.frame_vertices();
        let outline = match (options.target_outline, frames.last()) {
            (true, Some(last)) if trajectory.target.len() == last.len() => {
                let placed = fit_rigid(&trajectory.target, last).apply_all(&trajectory.target);
                Some((placed, boundary_edges(&trajectory.triangles)))
            }
            _ => None,
        };
        let extra = outline.as_ref().map(|(p, _)| p.as_slice()).unwrap_or(&[]);
        let viewport = Viewport::for_frames(
            &frames,
            extra,
            options.width,
            options.height,
            options.style.margin,
        );
        let distortion = options.colour_by.map(|measure| {
            let max = shared_max(&frames, &trajectory.target, &trajectory.triangles, measure);
            (measure, max)
        });
        Scene {
            trajectory,
            outline,
            viewport,
            options: *options,
            distortion,
        }
    }

    /// The same scene drawn in another (shared) viewport, e.g. one fitted over several runs.
    pub fn with_viewport(mut self, viewport: Viewport) -> Scene<'a> {
        self.viewport = viewport;
        self
    }

    /// The viewport every frame is drawn in.
    pub fn viewport(&self) -> Viewport {
        self.viewport
    }

    /// Every point the scene draws (frames and outline), for fitting a shared viewport.
    pub fn points(&self) -> Vec<DVec2> {
        let mut all: Vec<DVec2> = self
            .trajectory
            .frames
            .iter()
            .flat_map(|f| f.vertices.iter().copied())
            .collect();
        if let Some((p, _)) = &self.outline {
            all.extend_from_slice(p);
        }
        all
    }

    fn overlay(&self) -> Option<Overlay<'_>> {
        self.outline
            .as_ref()
            .map(|(vertices, edges)| Overlay { vertices, edges })
    }
}

impl Film for Scene<'_> {
    type Point = DVec2;

    fn trajectory(&self) -> &Trajectory {
        self.trajectory
    }

    fn options(&self) -> &RenderOptions {
        &self.options
    }

    fn size(&self) -> (u32, u32) {
        (self.viewport.width(), self.viewport.height())
    }

    fn distortion_scale(&self) -> Option<(Measure, f64)> {
        self.distortion
    }

    fn frames_at(&self, indices: &[usize], size: (u32, u32)) -> Vec<Pixmap> {
        let viewport = self.viewport.resized(size.0, size.1);
        let frames: Vec<&[DVec2]> = indices
            .iter()
            .map(|&i| self.trajectory.frames[i].vertices.as_slice())
            .collect();
        if let Some((measure, max)) = self.distortion {
            let (t, triangles) = (self.trajectory, &self.trajectory.triangles);
            let overlay = self.overlay();
            return frames
                .par_iter()
                .map(|v| {
                    let values = distortion(v, &t.target, triangles, measure);
                    render_distortion_frame(
                        v,
                        triangles,
                        &values,
                        max,
                        overlay.as_ref(),
                        &viewport,
                        &self.options.style,
                    )
                })
                .collect();
        }
        render_frames(
            &frames,
            &self.trajectory.triangles,
            self.overlay().as_ref(),
            &viewport,
            &self.options.style,
        )
    }
}

/// A trajectory of a mesh in space drawn ([`crate::render::space`]): the camera, the [`View3`]
/// fitted once over every frame and the placed target, and the target's faint silhouette.
///
/// With `target_outline`, the target is placed rigidly onto the last frame (as in 2D: the
/// simulator ends at a rigid image of Q) and its silhouette edges as seen by the camera
/// ([`silhouette_edges`], boundary edges included) are drawn under the mesh, so they show
/// only where the target sticks out of the current frame. With `colour_by`, each face is
/// filled by its in-plane distortion against the target ([`distortion3`]), shaded like the
/// plain fill, with the colour bar of the 2D renderer.
#[derive(Clone, Debug)]
pub struct Scene3<'a> {
    trajectory: &'a Trajectory3,
    camera: Camera,
    shading: Shading,
    view: View3,
    /// The target placed onto the last frame (with `target_outline`).
    placed_target: Option<Vec<DVec3>>,
    /// The placed target's silhouette in picture-plane coordinates, for `view`.
    ghost: Option<(Vec<DVec2>, Vec<[usize; 2]>)>,
    options: RenderOptions,
    distortion: Option<(Measure, f64)>,
}

impl<'a> Scene3<'a> {
    /// Frames the whole trajectory (and the placed target) in one fixed view of `camera`
    /// (check it first with [`Camera::validate`]).
    pub fn new(
        trajectory: &'a Trajectory3,
        options: &RenderOptions,
        camera: &Camera,
    ) -> Scene3<'a> {
        let frames = trajectory.frame_vertices();
        let placed_target = match (options.target_outline, frames.last()) {
            (true, Some(last)) if trajectory.target.len() == last.len() => {
                Some(fit_rigid3(&trajectory.target, last).apply_all(&trajectory.target))
            }
            _ => None,
        };
        let view = View3::fit(
            camera,
            &frames,
            placed_target.as_deref().unwrap_or(&[]),
            options.width,
            options.height,
            options.style.margin,
        );
        let distortion = options.colour_by.map(|measure| {
            let max = shared_max3(&frames, &trajectory.target, &trajectory.triangles, measure);
            (measure, max)
        });
        Scene3 {
            trajectory,
            camera: *camera,
            shading: Shading::default(),
            view,
            placed_target,
            ghost: None,
            options: *options,
            distortion,
        }
        .with_view(view)
    }

    /// The same scene seen through another (shared) view, e.g. one fitted over several runs.
    pub fn with_view(mut self, view: View3) -> Scene3<'a> {
        self.view = view;
        self.ghost = self.placed_target.as_ref().map(|target| {
            let edges = silhouette_edges(target, &self.trajectory.triangles, &view);
            (plane_points(target, &view), edges)
        });
        self
    }

    /// The same scene with other lighting and back-face tint.
    pub fn with_shading(mut self, shading: Shading) -> Scene3<'a> {
        self.shading = shading;
        self
    }

    /// The view every frame is drawn through.
    pub fn view(&self) -> View3 {
        self.view
    }

    /// The camera the view was fitted for.
    pub fn camera(&self) -> Camera {
        self.camera
    }

    /// Every point the scene draws (frames and the placed target), for fitting a shared view.
    pub fn points(&self) -> Vec<DVec3> {
        let mut all: Vec<DVec3> = self
            .trajectory
            .frames
            .iter()
            .flat_map(|f| f.vertices.iter().copied())
            .collect();
        if let Some(p) = &self.placed_target {
            all.extend_from_slice(p);
        }
        all
    }
}

impl Film for Scene3<'_> {
    type Point = DVec3;

    fn trajectory(&self) -> &Trajectory3 {
        self.trajectory
    }

    fn options(&self) -> &RenderOptions {
        &self.options
    }

    fn size(&self) -> (u32, u32) {
        let vp = self.view.viewport();
        (vp.width(), vp.height())
    }

    fn distortion_scale(&self) -> Option<(Measure, f64)> {
        self.distortion
    }

    fn frames_at(&self, indices: &[usize], size: (u32, u32)) -> Vec<Pixmap> {
        let view = self.view.resized(size.0, size.1);
        let t = self.trajectory;
        let overlay = self
            .ghost
            .as_ref()
            .map(|(vertices, edges)| Overlay { vertices, edges });
        indices
            .par_iter()
            .map(|&i| {
                let v = &t.frames[i].vertices;
                let colours: Option<Vec<[u8; 3]>> = self.distortion.map(|(measure, max)| {
                    distortion3(v, &t.target, &t.triangles, measure)
                        .into_iter()
                        .map(|d| colour(d, max))
                        .collect()
                });
                render_frame3(
                    v,
                    &t.triangles,
                    colours.as_deref(),
                    overlay.as_ref(),
                    &view,
                    &self.options.style,
                    &self.shading,
                )
            })
            .collect()
    }
}

/// One view of `camera` fitted over every point of several 3D scenes, at `options`' frame
/// size (the 3D [`shared_viewport`]).
pub fn shared_view(scenes: &[Scene3], options: &RenderOptions, camera: &Camera) -> View3 {
    let points: Vec<DVec3> = scenes.iter().flat_map(|s| s.points()).collect();
    View3::fit(
        camera,
        &[&points],
        &[],
        options.width,
        options.height,
        options.style.margin,
    )
}

/// Pixels between strip cells and between stacked rows.
pub const STRIP_GAP: u32 = 4;

/// `count` indices spread evenly over `0..len`, first and last included (all of them when
/// `len ≤ count`).
pub fn strip_indices(len: usize, count: usize) -> Vec<usize> {
    if len == 0 {
        return Vec::new();
    }
    if len <= count || count < 2 {
        return if count < 2 {
            vec![len - 1]
        } else {
            (0..len).collect()
        };
    }
    (0..count)
        .map(|k| (k * (len - 1) + (count - 1) / 2) / (count - 1))
        .collect()
}

/// Writes `bytes` to `path` through a temporary file in the same folder and a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    write_atomic_with(path, |w| w.write_all(bytes))
}

/// Streams a file to `path` through a temporary file in the same folder and a rename: `fill`
/// writes the contents (buffered); on any failure the temporary file is removed.
///
/// The temporary file is created exclusively (`O_EXCL`) with an unpredictable name
/// (`.NAME.XXXXXX.tmp`, mode 0666 less the umask), so a symlink planted in the folder can
/// never redirect the write; the rename replaces a symlink at `path` itself, not its target.
pub fn write_atomic_with(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<()> {
    use std::os::unix::fs::PermissionsExt;
    let io = |source| Error::Io {
        path: path.to_owned(),
        source,
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let tmp = tempfile::Builder::new()
        .prefix(&format!(".{name}."))
        .suffix(".tmp")
        .permissions(fs::Permissions::from_mode(0o666))
        .tempfile_in(parent)
        .map_err(io)?;
    let mut w = BufWriter::new(tmp);
    fill(&mut w).map_err(io)?;
    let tmp = w.into_inner().map_err(|e| io(e.into_error()))?;
    tmp.as_file().sync_data().map_err(io)?;
    tmp.persist(path).map_err(|e| io(e.error))?;
    Ok(())
}

/// `energy.csv`: `iteration,total,shape,edge,area,centroid,procrustes`, one row per log entry;
/// a 3D log (whose terms have a `volume`) gets a `volume` column after `area`:
/// `iteration,total,shape,edge,area,volume,centroid,procrustes`.
pub fn energy_csv(log: &[LogRow]) -> String {
    let volume = log.iter().any(|r| r.terms.volume.is_some());
    let mut out = String::from(if volume {
        "iteration,total,shape,edge,area,volume,centroid,procrustes\n"
    } else {
        "iteration,total,shape,edge,area,centroid,procrustes\n"
    });
    for r in log {
        let t = r.terms;
        let line = if volume {
            format!(
                "{},{},{},{},{},{},{},{}\n",
                r.iteration,
                t.total,
                t.shape,
                t.edge,
                t.area,
                t.volume.unwrap_or(0.0),
                t.centroid,
                r.procrustes
            )
        } else {
            format!(
                "{},{},{},{},{},{},{}\n",
                r.iteration, t.total, t.shape, t.edge, t.area, t.centroid, r.procrustes
            )
        };
        out.push_str(&line);
    }
    out
}

/// What [`write_run`] wrote.
#[derive(Clone, Debug, Default)]
pub struct Written {
    /// Every file written, in order.
    pub files: Vec<PathBuf>,
}

/// Encodes one GIF of `frames` into `path`.
fn write_gif(path: &Path, frames: &[Pixmap], delay: u16) -> Result<()> {
    let bytes = encode_gif(frames, delay, true).map_err(|message| Error::Encode {
        path: path.to_owned(),
        message,
    })?;
    write_atomic(path, &bytes)
}

/// Encodes one PNG into `path`.
pub fn write_png(path: &Path, pixmap: &Pixmap) -> Result<()> {
    let bytes = encode_png(pixmap).map_err(|message| Error::Encode {
        path: path.to_owned(),
        message,
    })?;
    write_atomic(path, &bytes)
}

/// Whether and how a run's frames are also written as OBJ files, `frames/frame_NNNNN.obj`.
#[derive(Clone, Copy, Debug, Default)]
pub enum ObjFrames<'a> {
    /// No OBJ frames (any left in `frames/` by an earlier run are removed with the images).
    #[default]
    Off,
    /// Each frame as a minimal OBJ: its `v` lines, then the run's triangles as `f` lines.
    Minimal,
    /// Each frame as the input OBJ file with only its `v` lines' coordinates replaced
    /// ([`ObjTemplate::write_frame`]), so UVs, normals, groups and materials survive.
    Like(&'a ObjTemplate),
}

impl<'a> ObjFrames<'a> {
    /// Off unless `on`; like `template` when there is one, else minimal.
    pub fn new(on: bool, template: Option<&'a ObjTemplate>) -> ObjFrames<'a> {
        match (on, template) {
            (false, _) => ObjFrames::Off,
            (true, None) => ObjFrames::Minimal,
            (true, Some(t)) => ObjFrames::Like(t),
        }
    }
}

/// Writes every frame of `trajectory` as `frames_dir/frame_NNNNN.obj` (atomically, in
/// parallel), creating the folder; nothing when `obj` is [`ObjFrames::Off`]. Returns the files
/// written. Meant for a fresh folder (a claimed [`OutDir`]'s staging): frames of earlier runs
/// are removed by the commit, not here.
pub fn write_obj_frames<P: Point>(
    frames_dir: &Path,
    trajectory: &Trajectory<P>,
    obj: ObjFrames,
) -> Result<Vec<PathBuf>> {
    if matches!(obj, ObjFrames::Off) {
        return Ok(Vec::new());
    }
    fs::create_dir_all(frames_dir).map_err(|source| Error::Io {
        path: frames_dir.to_owned(),
        source,
    })?;
    let names: Vec<PathBuf> = (0..trajectory.frames.len())
        .map(|i| frames_dir.join(format!("frame_{i:05}.obj")))
        .collect();
    trajectory
        .frames
        .par_iter()
        .zip(&names)
        .map(|(frame, path)| {
            write_atomic_with(path, |w| match obj {
                ObjFrames::Like(template) => template.write_frame(w, &frame.vertices),
                _ => write_minimal_obj(w, &frame.vertices, &trajectory.triangles),
            })
        })
        .collect::<Result<Vec<()>>>()?;
    Ok(names)
}

/// The names [`write_run`] may write at the top of its folder (what its commit owns).
pub const RUN_FILES: [&str; 7] = [
    "trajectory.json",
    "energy.csv",
    "energy.png",
    "frames",
    "morph.gif",
    "strip.png",
    "strip.gif",
];

/// The most bytes of frame pixmaps held at once while writing a run: 256 MiB (64 frames at
/// 512×512). A run whose frames all fit is rendered once, a longer one in two passes (see the module
/// docs).
pub const FRAME_BUDGET_BYTES: u64 = 256 << 20;

/// Writes the output folder of conventions §5 for a finished run: always `trajectory.json` (and
/// `energy.csv` when a log is given); with `images`, the frames, `morph.gif`, `strip.png`,
/// `strip.gif` and (with a log) `energy.png`, drawn by `scene` (build it with
/// [`Scene::new`] for a run in the plane, [`Scene3::new`] for a mesh in space). Claims `dir`
/// ([`OutDir`]), so the folder ends holding exactly this run's files.
pub fn write_run<F: Film>(
    dir: &Path,
    scene: &F,
    log: Option<&[LogRow]>,
    images: bool,
) -> Result<Written> {
    write_run_with(dir, scene, log, images, ObjFrames::Off)
}

/// [`write_run`], and with `obj` the frames as OBJ files too ([`write_obj_frames`]; written
/// with or without `images`).
pub fn write_run_with<F: Film>(
    dir: &Path,
    scene: &F,
    log: Option<&[LogRow]>,
    images: bool,
    obj: ObjFrames,
) -> Result<Written> {
    let out = OutDir::claim(dir)?;
    let staged = write_run_into(out.staging(), scene, log, images, obj)?;
    let written = staged.moved(out.staging(), dir);
    out.commit(&RUN_FILES)?;
    Ok(written)
}

impl Written {
    /// The same files with the folder `from` replaced by `to` (staging to the final folder).
    pub fn moved(self, from: &Path, to: &Path) -> Written {
        let files = self
            .files
            .into_iter()
            .map(|p| match p.strip_prefix(from) {
                Ok(rel) => to.join(rel),
                Err(_) => p,
            })
            .collect();
        Written { files }
    }
}

/// The files of [`write_run_with`] written straight into `dir`, a fresh folder (a claimed
/// [`OutDir`]'s staging, or a sub-folder of it); creates `dir`. Returns the paths under `dir`.
pub fn write_run_into<F: Film>(
    dir: &Path,
    scene: &F,
    log: Option<&[LogRow]>,
    images: bool,
    obj: ObjFrames,
) -> Result<Written> {
    write_run_budget(dir, scene, log, images, obj, FRAME_BUDGET_BYTES)
}

/// [`write_run_into`] holding at most `budget` bytes of frames at once.
fn write_run_budget<F: Film>(
    dir: &Path,
    scene: &F,
    log: Option<&[LogRow]>,
    images: bool,
    obj: ObjFrames,
    budget: u64,
) -> Result<Written> {
    let mut written = Written::default();
    let io = |path: &Path| {
        let path = path.to_owned();
        move |source| Error::Io { path, source }
    };
    fs::create_dir_all(dir).map_err(io(dir))?;
    let path = dir.join("trajectory.json");
    write_atomic_with(&path, |w| {
        serde_json::to_writer(&mut *w, scene.trajectory())?;
        w.write_all(b"\n")
    })?;
    written.files.push(path);
    if let Some(log) = log {
        let path = dir.join("energy.csv");
        write_atomic(&path, energy_csv(log).as_bytes())?;
        written.files.push(path);
        if images {
            let path = dir.join("energy.png");
            crate::render::plot::write_energy_plot(&path, log)?;
            written.files.push(path);
        }
    }
    let frames_dir = dir.join("frames");
    let objs = write_obj_frames(&frames_dir, scene.trajectory(), obj)?;
    written.files.extend(objs);
    if !images {
        return Ok(written);
    }
    fs::create_dir_all(&frames_dir).map_err(io(&frames_dir))?;
    let names = write_frames_and_gif(dir, scene, budget)?;
    written.files.extend(names);

    let strip_image = scene.strip().map_err(|message| Error::Encode {
        path: dir.join("strip.png"),
        message,
    })?;
    let path = dir.join("strip.png");
    write_png(&path, &strip_image)?;
    written.files.push(path);
    let path = dir.join("strip.gif");
    write_gif(
        &path,
        std::slice::from_ref(&strip_image),
        scene.options().delay_centiseconds(),
    )?;
    written.files.push(path);
    Ok(written)
}

/// The frames `range` for the GIF's second pass: read back from the PNGs just written (exact
/// for the opaque frames we draw, and cheaper than drawing), or drawn again when a PNG cannot
/// be read or holds a translucent pixel (premultiplying those again would not round-trip).
fn staged_or_rendered<F: Film>(
    scene: &F,
    names: &[PathBuf],
    range: std::ops::Range<usize>,
) -> Vec<Pixmap> {
    let read: Option<Vec<Pixmap>> = names[range.clone()]
        .par_iter()
        .map(|path| {
            Pixmap::load_png(path)
                .ok()
                .filter(|p| p.pixels().iter().all(|c| c.alpha() == 255))
        })
        .collect();
    read.unwrap_or_else(|| scene.frames_range(range))
}

/// Writes `dir/frames/frame_NNNNN.png` and `dir/morph.gif`, holding at most `budget` bytes of
/// frames at once (at least one frame); returns the PNGs' paths then the GIF's.
fn write_frames_and_gif<F: Film>(dir: &Path, scene: &F, budget: u64) -> Result<Vec<PathBuf>> {
    let count = scene.frame_count();
    let gif_path = dir.join("morph.gif");
    if count == 0 {
        return Err(Error::Encode {
            path: gif_path,
            message: "a GIF needs at least one frame".into(),
        });
    }
    let (w, h) = scene.size();
    // The colour bar widens a frame by well under its own width: count it as double.
    let bar = if scene.distortion_scale().is_some() {
        2
    } else {
        1
    };
    let frame_bytes = (4 * u64::from(w) * u64::from(h) * bar).max(1);
    let fits = (budget / frame_bytes).max(1);
    let names: Vec<PathBuf> = (0..count)
        .map(|i| dir.join("frames").join(format!("frame_{i:05}.png")))
        .collect();
    let write_pngs = |start: usize, pixmaps: &[Pixmap]| -> Result<()> {
        pixmaps
            .par_iter()
            .zip(&names[start..start + pixmaps.len()])
            .map(|(p, path)| write_png(path, p))
            .collect::<Result<Vec<()>>>()
            .map(|_| ())
    };
    let delay = scene.options().delay_centiseconds();
    let encode = |message: String| Error::Encode {
        path: gif_path.clone(),
        message,
    };
    if count as u64 <= fits {
        // Everything fits: render once.
        let pixmaps = scene.frames_range(0..count);
        write_pngs(0, &pixmaps)?;
        let bytes = encode_gif(&pixmaps, delay, true).map_err(encode)?;
        write_atomic(&gif_path, &bytes)?;
    } else {
        // A few frames per core, within the budget.
        let chunk = (4 * rayon::current_num_threads() as u64).clamp(1, fits) as usize;
        let ranges: Vec<std::ops::Range<usize>> = (0..count)
            .step_by(chunk)
            .map(|s| s..(s + chunk).min(count))
            .collect();
        let mut palette = PaletteBuilder::new();
        let mut size = (0, 0);
        for range in &ranges {
            let pixmaps = scene.frames_range(range.clone());
            if let Some(p) = pixmaps.first() {
                size = (p.width(), p.height());
            }
            palette.add(&pixmaps);
            write_pngs(range.start, &pixmaps)?;
        }
        let palette = palette.finish();
        let mut failure = None;
        let written = write_atomic_with(&gif_path, |out| {
            let run = || -> std::result::Result<(), String> {
                let mut gif = GifWriter::new(&mut *out, palette, size, delay, true)?;
                for range in &ranges {
                    gif.write_frames(&staged_or_rendered(scene, &names, range.clone()))?;
                }
                gif.finish().map(|_| ())
            };
            run().map_err(|message| {
                failure = Some(message);
                std::io::Error::other("GIF encoding failed")
            })
        });
        if let Some(message) = failure {
            return Err(encode(message));
        }
        written?;
    }
    let mut files = names;
    files.push(gif_path);
    Ok(files)
}

/// One viewport fitted over every point of several scenes, at `options`' frame size.
pub fn shared_viewport(scenes: &[Scene], options: &RenderOptions) -> Viewport {
    let points: Vec<DVec2> = scenes.iter().flat_map(|s| s.points()).collect();
    Viewport::for_frames(
        &[&points],
        &[],
        options.width,
        options.height,
        options.style.margin,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strip_indices_spread_evenly_with_both_ends() {
        assert_eq!(strip_indices(60, 8), vec![0, 8, 17, 25, 34, 42, 51, 59]);
        assert_eq!(strip_indices(3, 8), vec![0, 1, 2]);
        assert_eq!(strip_indices(10, 1), vec![9]);
        assert_eq!(strip_indices(0, 4), Vec::<usize>::new());
        for (len, count) in [(61, 7), (100, 2), (9, 9)] {
            let s = strip_indices(len, count);
            assert_eq!((s[0], s[s.len() - 1], s.len()), (0, len - 1, count));
            assert!(s.windows(2).all(|w| w[0] < w[1]));
        }
    }

    #[test]
    fn csv_has_a_header_and_a_row_per_entry() {
        let row = LogRow {
            iteration: 3,
            terms: crate::record::terms::Terms {
                total: 1.5,
                shape: 1.0,
                edge: 0.5,
                area: 0.0,
                centroid: 0.0,
                volume: None,
            },
            procrustes: 0.25,
        };
        let csv = energy_csv(&[
            row,
            LogRow {
                iteration: 4,
                ..row
            },
        ]);
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(
            lines,
            [
                "iteration,total,shape,edge,area,centroid,procrustes",
                "3,1.5,1,0.5,0,0,0.25",
                "4,1.5,1,0.5,0,0,0.25"
            ]
        );
        // A 3D log has a volume column.
        let row3 = LogRow {
            terms: crate::record::terms::Terms {
                volume: Some(0.125),
                ..row.terms
            },
            ..row
        };
        let csv = energy_csv(&[row3]);
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(
            lines,
            [
                "iteration,total,shape,edge,area,volume,centroid,procrustes",
                "3,1.5,1,0.5,0,0.125,0,0.25"
            ]
        );
    }

    /// A small 2D run: bar-bend-90 interpolated over `frames` frames.
    fn small_run(frames: usize) -> Trajectory {
        let pair = crate::input::builtin::example("bar-bend-90").expect("built-in pair");
        let options = crate::method::interpolate::InterpolateOptions {
            frames,
            ..Default::default()
        };
        crate::method::interpolate::interpolate(&pair, &options)
            .expect("interpolates")
            .trajectory
    }

    fn small_render() -> RenderOptions {
        RenderOptions {
            width: 64,
            height: 48,
            strip_frames: 3,
            strip_height: 20,
            ..RenderOptions::default()
        }
    }

    /// Every file under `dir` with its bytes, by relative path, sorted.
    fn contents(dir: &Path) -> Vec<(String, Vec<u8>)> {
        let mut out = Vec::new();
        let mut stack = vec![dir.to_owned()];
        while let Some(d) = stack.pop() {
            for entry in fs::read_dir(&d).expect("read").flatten() {
                let path = entry.path();
                if path.is_dir() {
                    stack.push(path);
                } else {
                    let rel = path
                        .strip_prefix(dir)
                        .expect("under")
                        .to_string_lossy()
                        .into();
                    out.push((rel, fs::read(&path).expect("read")));
                }
            }
        }
        out.sort();
        out
    }

    #[test]
    fn streamed_frames_equal_the_one_pass_files_and_the_pixmaps() {
        let trajectory = small_run(11);
        let render = small_render();
        let scene = Scene::new(&trajectory, &render);
        let root = tempfile::tempdir().expect("temp");
        let (one, streamed) = (root.path().join("one"), root.path().join("streamed"));
        write_run_budget(&one, &scene, None, true, ObjFrames::Off, u64::MAX).expect("one pass");
        // a budget of one frame: chunks of one, two passes
        write_run_budget(&streamed, &scene, None, true, ObjFrames::Off, 1).expect("streamed");
        let files = contents(&one);
        assert_eq!(files, contents(&streamed));
        assert!(files.iter().any(|(n, _)| n == "morph.gif"));

        // Independent check: decode the GIF and the PNGs and compare with the pixmaps.
        let pixmaps = scene.frames();
        let palette = crate::render::animation::Palette::from_frames(&pixmaps);
        let gif = fs::read(streamed.join("morph.gif")).expect("gif");
        let mut options = gif::DecodeOptions::new();
        options.set_color_output(gif::ColorOutput::RGBA);
        let mut decoder = options.read_info(gif.as_slice()).expect("header");
        let mut k = 0;
        while let Some(frame) = decoder.read_next_frame().expect("frame") {
            let want: Vec<u8> = pixmaps[k]
                .pixels()
                .iter()
                .flat_map(|p| {
                    // composited over white, as the GIF is (exact in premultiplied integers),
                    // then the palette's entry for it (anti-aliasing makes over 256 colours)
                    let lift = 255 - p.alpha();
                    let rgb = [p.red() + lift, p.green() + lift, p.blue() + lift];
                    let [r, g, b] = palette.colors()[usize::from(palette.index_of(rgb))];
                    [r, g, b, 255]
                })
                .collect();
            assert_eq!(frame.buffer.as_ref(), want.as_slice(), "GIF frame {k}");
            let png =
                Pixmap::load_png(streamed.join(format!("frames/frame_{k:05}.png"))).expect("png");
            assert_eq!(png.data(), pixmaps[k].data(), "PNG {k}");
            k += 1;
        }
        assert_eq!(k, 11);
    }

    #[test]
    fn a_failed_write_leaves_no_file_and_no_temporary() {
        let root = tempfile::tempdir().expect("temp");
        let path = root.path().join("out.txt");
        let err = write_atomic_with(&path, |w| {
            w.write_all(b"partial")?;
            Err(std::io::Error::other("disk full"))
        })
        .expect_err("fails");
        assert!(err.to_string().contains("disk full"), "{err}");
        assert_eq!(fs::read_dir(root.path()).expect("read").count(), 0);
    }

    #[test]
    fn planted_symlinks_never_redirect_a_write() {
        use std::os::unix::fs::symlink;
        let root = tempfile::tempdir().expect("temp");
        let dir = root.path().join("shared");
        fs::create_dir(&dir).expect("mkdir");
        let victim = root.path().join("victim.txt");
        fs::write(&victim, "precious").expect("write");
        // at the old predictable temporary name, and at the destination itself
        symlink(
            &victim,
            dir.join(format!(".a.txt.tmp-{}", std::process::id())),
        )
        .expect("ln");
        symlink(&victim, dir.join("a.txt")).expect("ln");
        write_atomic(&dir.join("a.txt"), b"mine").expect("written");
        assert_eq!(fs::read(&victim).expect("victim"), b"precious");
        let meta = fs::symlink_metadata(dir.join("a.txt")).expect("a.txt");
        assert!(meta.file_type().is_file());
        assert_eq!(fs::read(dir.join("a.txt")).expect("a"), b"mine");
    }

    #[test]
    fn a_run_folder_holds_exactly_the_last_run() {
        let trajectory = small_run(5);
        let render = small_render();
        let scene = Scene::new(&trajectory, &render);
        let root = tempfile::tempdir().expect("temp");
        let dir = root.path().join("run");
        let longer = small_run(9);
        write_run(&dir, &Scene::new(&longer, &render), None, true).expect("first");
        fs::write(dir.join("frames/mine.txt"), "foreign").expect("write");
        let written = write_run(&dir, &scene, None, false).expect("second");
        assert_eq!(written.files, [dir.join("trajectory.json")]);
        let mut names: Vec<String> = contents(&dir).into_iter().map(|(n, _)| n).collect();
        names.retain(|n| n != crate::write::outdir::LOCK);
        assert_eq!(names, ["frames/mine.txt", "trajectory.json"]);
    }

    #[test]
    fn frame_counts_are_checked_against_the_pixel_budget() {
        let o = RenderOptions::default();
        let most = (RenderOptions::MAX_RUN_PIXELS / (512 * 512)) as usize;
        assert_eq!(most, 15_258);
        assert!(o.check_frames(most).is_ok());
        let err = o.check_frames(most + 1).expect_err("over");
        assert!(
            err.is_bad_input() && err.to_string().contains("frames"),
            "{err}"
        );
        assert!(o.check_frames(usize::MAX).is_err());
    }

    #[test]
    fn delay_follows_fps() {
        let o = RenderOptions {
            fps: 25.0,
            ..RenderOptions::default()
        };
        assert_eq!(o.delay_centiseconds(), 4);
        assert_eq!(RenderOptions { fps: 100.0, ..o }.delay_centiseconds(), 2);
        assert!(RenderOptions { fps: 0.0, ..o }.validate().is_err());
    }
}
