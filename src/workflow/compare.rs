//! Side-by-side comparison of morphs: one labelled row per trajectory, all drawn in one
//! shared viewport so their scales compare.
//!
//! Morphing methods are judged by looking at them together: [`compare_image`] stacks one strip
//! per trajectory (`compare.png`), [`compare_frames`] animates all rows at once
//! (`compare.gif`), [`compare_svg`] animates them as vector outlines (`compare.svg`, 2D), and
//! [`write_compare`] writes the pictures with a `legend.txt` of each row's summary. [`compare`]
//! runs the methods of a [`CompareOptions`] on one pair, in the plane or in space
//! ([`CompareDim`]), and [`Comparison::write_into`] writes the files; with `Formats::html`,
//! [`compare_page`] adds `compare.html`, the methods side by side in the HTML viewer on one
//! time slider ([`crate::render::html`], docs/formats.md).
//!
//! Rows of meshes in space are compared the same way by [`compare_image`] over [`Space`],
//! [`compare_frames`] and [`write_compare`], all rows seen through one camera and one view
//! fitted over every row ([`crate::render::scene::shared_view`]).
//!
//! Every row shows the same fractions of its run at the same time: a row with at least as
//! many frames as asked for is sampled evenly (first and last included, as
//! [`strip_indices`]); a shorter row has its frames spread over the same duration, each held
//! for several cells, so all rows start and end together.

use std::fs;
use std::path::{Path, PathBuf};

use glam::DVec2;
use tiny_skia::Pixmap;

use crate::error::{Error, Result};
use crate::math::dim::{Plane, Space};
use crate::math::point::Point;
use crate::mesh::pair::Pair;
use crate::mesh::tetrise::TetMode;
use crate::method::interpolate::{Interp, InterpolateDim, InterpolateOptions, interpolate};
use crate::method::simulate::{SimulateDim, SimulateOptions, simulate};
use crate::record::trajectory::{Summary, Trajectory};
use crate::render::animation::encode_gif;
use crate::render::label::{draw_text, text_height, text_width};
use crate::render::plane::canvas;
use crate::render::scene::{
    RenderDim, RenderOptions, STRIP_GAP, Scene, shared_view, strip_indices,
};
use crate::render::space::Camera;
use crate::render::vector::{SvgMap, VectorScene, escape, hex, number};
use crate::write::formats::Formats;
use crate::write::outdir::OutDir;
use crate::write::output::{input_name, write_atomic, write_png};

/// Frames in `compare.gif`.
pub const COMPARE_GIF_FRAMES: usize = 60;

/// Labels longer than this many characters are shortened in the pictures (`legend.txt` keeps
/// them whole).
pub const MAX_LABEL_CHARS: usize = 40;

/// One row of a comparison: a trajectory and the label drawn beside it.
#[derive(Clone, Debug)]
pub struct Row<'a, P = DVec2> {
    /// A short name for the row, e.g. the method that made the trajectory.
    pub label: String,
    /// The morph the row shows.
    pub trajectory: &'a Trajectory<P>,
}

impl<'a, P> Row<'a, P> {
    /// A row labelled `label` showing `trajectory`.
    pub fn new(label: impl Into<String>, trajectory: &'a Trajectory<P>) -> Row<'a, P> {
        Row {
            label: label.into(),
            trajectory,
        }
    }
}

/// `count` frame indices of a `len`-frame row, each the frame shown at time k / (count − 1):
/// [`strip_indices`] when the row has enough frames, otherwise its frames spread evenly
/// (each repeated), first and last included.
fn resample(len: usize, count: usize) -> Vec<usize> {
    if len >= count || len == 0 {
        return strip_indices(len, count);
    }
    // Here 1 ≤ len < count, so count ≥ 2.
    (0..count).map(|k| k * (len - 1) / (count - 1)).collect()
}

/// The text colour for a background: near-black on light, near-white on dark.
fn text_colour(background: [u8; 3]) -> [u8; 3] {
    let [r, g, b] = background.map(u32::from);
    if 299 * r + 587 * g + 114 * b >= 128_000 {
        [32, 32, 32]
    } else {
        [224, 224, 224]
    }
}

/// The text drawn in row `k`'s label band: its number and its (shortened) label.
fn band_text(k: usize, label: &str) -> String {
    let label = if label.chars().count() > MAX_LABEL_CHARS {
        let kept: String = label.chars().take(MAX_LABEL_CHARS - 2).collect();
        kept + ".."
    } else {
        label.to_string()
    };
    format!("{}. {label}", k + 1)
}

/// Where everything goes: a label band on the left of every row, then `columns` cells,
/// `STRIP_GAP` apart; rows stacked top to bottom, `STRIP_GAP` apart.
struct Layout {
    /// Width of the label band (the same in every row, so the cells line up).
    band_width: u32,
    /// Size of one cell.
    cell: (u32, u32),
    /// Cells per row.
    columns: usize,
    /// The text drawn in each row's band.
    texts: Vec<String>,
    /// Font scale of the labels.
    scale: u32,
    /// Background colour.
    background: [u8; 3],
}

impl Layout {
    /// The layout of `rows` with `columns` cells of the render's strip-cell size.
    fn new<P>(rows: &[Row<P>], render: &RenderOptions, columns: usize) -> Layout {
        let cell = render.strip_cell();
        // 2 px font pixels on the default 160 px cells; 1..=4 otherwise.
        let scale = (cell.1 / 64).clamp(1, 4);
        let texts: Vec<String> = rows
            .iter()
            .enumerate()
            .map(|(k, r)| band_text(k, &r.label))
            .collect();
        let widest = texts
            .iter()
            .map(|t| text_width(t, scale))
            .max()
            .unwrap_or(0);
        Layout {
            band_width: widest + 2 * padding(scale),
            cell,
            columns,
            texts,
            scale,
            background: render.style.background,
        }
    }

    /// The x of column `c`'s left edge.
    fn column_x(&self, c: usize) -> u64 {
        u64::from(self.band_width) + c as u64 * u64::from(self.cell.0 + STRIP_GAP)
    }

    /// The y of row `r`'s top edge.
    fn row_y(&self, r: usize) -> u64 {
        r as u64 * u64::from(self.cell.1 + STRIP_GAP)
    }

    /// The whole picture with every label drawn and the cells still blank, or an error if
    /// it would be larger than a viewport's largest side.
    fn canvas(&self) -> Result<Pixmap, String> {
        let rows = self.texts.len();
        let width = self.column_x(self.columns) - u64::from(STRIP_GAP);
        let height = self.row_y(rows) - u64::from(STRIP_GAP);
        let max = u64::from(crate::render::plane::MAX_SIDE);
        if width > max || height > max {
            return Err(format!(
                "a {width}×{height} comparison is larger than {max} px per side; \
                 use fewer rows, fewer strip frames or smaller cells"
            ));
        }
        let mut pixmap = Pixmap::new(width as u32, height as u32)
            .ok_or_else(|| format!("a {width}×{height} image is too large"))?;
        let [r, g, b] = self.background;
        pixmap.fill(tiny_skia::Color::from_rgba8(r, g, b, 255));
        let ink = text_colour(self.background);
        let pad = padding(self.scale) as i32;
        let text_y = (self.cell.1 as i32 - text_height(self.scale) as i32) / 2;
        for (k, text) in self.texts.iter().enumerate() {
            // Drawn into its own band so text taller than a row is clipped to the row.
            let mut band = canvas(
                u64::from(self.band_width.max(1)),
                u64::from(self.cell.1.max(1)),
                self.background,
            )?;
            draw_text(&mut band, text, pad, text_y, self.scale, ink);
            blit(&mut pixmap, &band, 0, self.row_y(k) as usize);
        }
        Ok(pixmap)
    }

    /// Copies `cell` into row `r`, column `c` of `canvas` (made by [`Layout::canvas`]).
    fn place(&self, canvas: &mut Pixmap, cell: &Pixmap, r: usize, c: usize) {
        blit(
            canvas,
            cell,
            self.column_x(c) as usize,
            self.row_y(r) as usize,
        );
    }
}

/// Blank space left and right of a label, in pixels.
fn padding(scale: u32) -> u32 {
    4 * scale
}

/// Copies `src` into `dst` with its top-left corner at (`x`, `y`), cut at `dst`'s edges.
fn blit(dst: &mut Pixmap, src: &Pixmap, x: usize, y: usize) {
    let (dst_w, dst_h) = (dst.width() as usize, dst.height() as usize);
    let src_w = src.width() as usize;
    if x >= dst_w {
        return;
    }
    let row_bytes = 4 * src_w.min(dst_w - x);
    let data = dst.data_mut();
    for (row, line) in src.data().chunks_exact(4 * src_w).enumerate() {
        if y + row >= dst_h {
            break;
        }
        let at = 4 * ((y + row) * dst_w + x);
        data[at..at + row_bytes].copy_from_slice(&line[..row_bytes]);
    }
}

/// Checks the options and that there are rows and every row has frames.
fn check_rows<P>(rows: &[Row<P>], render: &RenderOptions) -> Result<(), String> {
    render.validate().map_err(|e| e.to_string())?;
    if rows.is_empty() {
        return Err("a comparison needs at least one row".to_string());
    }
    if let Some((k, row)) = rows
        .iter()
        .enumerate()
        .find(|(_, r)| r.trajectory.frames.is_empty())
    {
        return Err(format!("row {} ({:?}) has no frames", k + 1, row.label));
    }
    Ok(())
}

/// Scenes of every row in one view fitted over all rows' points (and target outlines), after
/// [`check_rows`]; in space through `camera`, checked first.
fn shared_scenes<'a, D: CompareDim>(
    rows: &[Row<'a, D::Point>],
    render: &RenderOptions,
    camera: &D::Camera,
) -> Result<Vec<Scene<'a, D>>, String> {
    check_rows(rows, render)?;
    D::check_camera(camera).map_err(|e| e.to_string())?;
    let scenes: Vec<Scene<'a, D>> = rows
        .iter()
        .map(|r| Scene::with_camera(r.trajectory, render, camera))
        .collect();
    let view = shared_view(&scenes, render, camera);
    Ok(scenes.into_iter().map(|s| s.with_view(view)).collect())
}

/// Each scene's frames resampled to `count` ([`resample`]), at `cell` size; a frame shown
/// several times is rendered once and cloned.
fn resampled_cells<D: RenderDim>(
    scenes: &[Scene<D>],
    count: usize,
    cell: (u32, u32),
) -> Vec<Vec<Pixmap>> {
    scenes
        .iter()
        .map(|s| {
            let indices = resample(s.frame_count(), count);
            let mut distinct = indices.clone();
            distinct.dedup(); // indices never decrease
            let rendered = s.frames_at(&distinct, cell);
            let mut at = 0;
            indices
                .iter()
                .map(|&i| {
                    while distinct[at] != i {
                        at += 1;
                    }
                    rendered[at].clone()
                })
                .collect()
        })
        .collect()
}

/// The comparison figure: one row per trajectory, top to bottom in the given order, each a
/// label band ("1. label") followed by `render.strip_frames` cells of `render.strip_cell()`,
/// column k showing every row at the same fraction k / (strip_frames − 1) of its run; all rows
/// share one viewport. Errors for no rows, a row without frames, invalid options or a figure
/// too large.
///
/// The dimension is named (`compare_image::<Plane>(&rows, &render, &())`); in space every row
/// is seen through `camera` in one shared view.
pub fn compare_image<D: CompareDim>(
    rows: &[Row<D::Point>],
    render: &RenderOptions,
    camera: &D::Camera,
) -> Result<Pixmap, String> {
    figure(rows, &shared_scenes::<D>(rows, render, camera)?, render)
}

/// The figure of [`compare_image`] from the rows' scenes (one per row, in a shared view).
fn figure<P, D: RenderDim>(
    rows: &[Row<P>],
    scenes: &[Scene<D>],
    render: &RenderOptions,
) -> Result<Pixmap, String> {
    let layout = Layout::new(rows, render, render.strip_frames);
    let mut figure = layout.canvas()?;
    let cells = resampled_cells(scenes, render.strip_frames, layout.cell);
    for (r, row_cells) in cells.iter().enumerate() {
        for (c, cell) in row_cells.iter().enumerate() {
            layout.place(&mut figure, cell, r, c);
        }
    }
    Ok(figure)
}

/// The comparison animation: `frames` pictures of equal size, each one labelled cell of
/// `render.strip_cell()` per row stacked top to bottom, every row resampled to `frames`
/// frames so all start and end together; all rows share one viewport. Errors like
/// [`compare_image`], and for `frames == 0`. Every frame is held in memory.
pub fn compare_frames<D: CompareDim>(
    rows: &[Row<D::Point>],
    render: &RenderOptions,
    camera: &D::Camera,
    frames: usize,
) -> Result<Vec<Pixmap>, String> {
    if frames == 0 {
        return Err("an animation needs at least one frame".to_string());
    }
    animation(
        rows,
        &shared_scenes::<D>(rows, render, camera)?,
        render,
        frames,
    )
}

/// The animation of [`compare_frames`] from the rows' scenes (one per row, in a shared view).
fn animation<P, D: RenderDim>(
    rows: &[Row<P>],
    scenes: &[Scene<D>],
    render: &RenderOptions,
    frames: usize,
) -> Result<Vec<Pixmap>, String> {
    let layout = Layout::new(rows, render, 1);
    let template = layout.canvas()?;
    let cells = resampled_cells(scenes, frames, layout.cell);
    Ok((0..frames)
        .map(|k| {
            let mut frame = template.clone();
            for (r, row_cells) in cells.iter().enumerate() {
                layout.place(&mut frame, &row_cells[k], r, 0);
            }
            frame
        })
        .collect())
}

/// The comparison as one animated SVG (`compare.svg`, plane runs only): the layout of
/// [`compare_frames`] — a label band, then one cell per row, stacked — with each cell's
/// outline animated over `frames` frames resampled as the GIF's are, all rows in one shared
/// viewport and every cell in the pixels of its PNG cell ([`VectorScene`],
/// docs/formats.md, "Vector outputs"). Labels are SVG text in a monospace font. Errors like
/// [`compare_frames`], and for rows in space.
pub fn compare_svg<D: CompareDim>(
    rows: &[Row<D::Point>],
    render: &RenderOptions,
    camera: &D::Camera,
    frames: usize,
) -> Result<String, String> {
    if frames == 0 {
        return Err("an animation needs at least one frame".to_string());
    }
    let scenes = shared_scenes::<D>(rows, render, camera)?;
    let layout = Layout::new(rows, render, 1);
    let width = layout.column_x(1) - u64::from(STRIP_GAP);
    let height = layout.row_y(rows.len()) - u64::from(STRIP_GAP);
    let (cw, ch) = layout.cell;
    let mut out = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width}\" height=\"{height}\" viewBox=\"0 0 {width} {height}\">\n\
         <rect x=\"0\" y=\"0\" width=\"{width}\" height=\"{height}\" fill=\"{}\"/>\n",
        hex(layout.background)
    );
    // The bitmap font is 7 font pixels tall, its capitals about 0.7 em: the same height.
    let size = 10 * layout.scale;
    let pad = padding(layout.scale);
    let ink = hex(text_colour(layout.background));
    let duration = frames as f64 / render.fps;
    for (r, (text, scene)) in layout.texts.iter().zip(&scenes).enumerate() {
        let top = layout.row_y(r);
        let baseline = top as f64 + 0.5 * (f64::from(ch) + 0.7 * f64::from(size));
        out.push_str(&format!(
            "<text x=\"{pad}\" y=\"{}\" font-family=\"monospace\" font-size=\"{size}\" fill=\"{ink}\">{}</text>\n",
            number(baseline, 3),
            escape(text)
        ));
        let view = D::viewport(&D::resized(&scene.view(), cw, ch));
        let vector = VectorScene::with_map(scene, SvgMap::pixels(&view))?;
        let indices = resample(scene.frame_count(), frames);
        out.push_str(&format!(
            "<svg x=\"{}\" y=\"{top}\" width=\"{cw}\" height=\"{ch}\" viewBox=\"0 0 {cw} {ch}\">\n",
            layout.column_x(0)
        ));
        out.push_str(&vector.animated_body(&indices, duration));
        out.push_str("</svg>\n");
    }
    out.push_str("</svg>\n");
    Ok(out)
}

/// `legend.txt`: one line per row, `<number> <label as a quoted string> converged=<bool>
/// iterations=<n> procrustes=<x> min_area_ratio=<x> flipped=<n> most_flipped=<n>
/// crossing_frames=<n or -> stop=<reason>`, numbers in full precision (`flipped`: iterates or
/// frames with an inverted element, `most_flipped`: the most in one; `-`: not measured, 3D).
pub fn legend<P>(rows: &[Row<P>]) -> String {
    rows.iter()
        .enumerate()
        .map(|(k, r)| {
            let s = &r.trajectory.summary;
            format!(
                "{} {:?} converged={} iterations={} procrustes={} min_area_ratio={} flipped={} \
                 most_flipped={} crossing_frames={} stop={}\n",
                k + 1,
                r.label,
                s.converged,
                s.iterations,
                s.procrustes,
                s.min_area_ratio,
                s.flips.frames,
                s.flips.most_elements,
                s.crossing_frames
                    .map_or_else(|| "-".to_owned(), |c| c.to_string()),
                s.stop
            )
        })
        .collect()
}

/// The names a compare writes at the top of its folder.
pub const COMPARE_FILES: [&str; 5] = [
    "compare.png",
    "compare.gif",
    "compare.svg",
    "legend.txt",
    "compare.html",
];

/// Writes `dir/compare.png` ([`compare_image`]), `dir/compare.gif` ([`compare_frames`] with
/// [`COMPARE_GIF_FRAMES`] frames, looping) and `dir/legend.txt` ([`legend`]), claiming `dir`
/// ([`OutDir`]: the folder ends holding exactly these files of the tool's); returns the paths
/// written, in that order.
pub fn write_compare<D: CompareDim>(
    dir: &Path,
    rows: &[Row<D::Point>],
    render: &RenderOptions,
    camera: &D::Camera,
) -> Result<Vec<PathBuf>> {
    claimed(dir, |staging| {
        write_compare_into::<D>(staging, rows, render, camera)
    })
}

/// Claims `dir`, writes into its staging with `write`, commits; returns the final paths.
fn claimed(dir: &Path, write: impl FnOnce(&Path) -> Result<Vec<PathBuf>>) -> Result<Vec<PathBuf>> {
    let out = OutDir::claim(dir)?;
    let files: Vec<PathBuf> = write(out.staging())?
        .iter()
        .map(|p| out.final_path(p))
        .collect();
    out.commit(&COMPARE_FILES)?;
    Ok(files)
}

/// The files of [`write_compare`] written straight into `dir` (a claimed folder's staging),
/// creating it; returns the paths under `dir`.
pub fn write_compare_into<D: CompareDim>(
    dir: &Path,
    rows: &[Row<D::Point>],
    render: &RenderOptions,
    camera: &D::Camera,
) -> Result<Vec<PathBuf>> {
    write_compare_formats_into::<D>(dir, rows, render, camera, Formats::DEFAULT)
}

/// The files of [`write_compare_into`] chosen by `formats`: `compare.png` with `png`,
/// `compare.gif` with `gif`, `compare.svg` ([`compare_svg`], plane rows only, else an
/// error naming `format`) with `svg`, `compare.html` ([`compare_page`]) with `html`, and always
/// `legend.txt`; returns the paths under `dir`, in that order.
pub fn write_compare_formats_into<D: CompareDim>(
    dir: &Path,
    rows: &[Row<D::Point>],
    render: &RenderOptions,
    camera: &D::Camera,
    formats: Formats,
) -> Result<Vec<PathBuf>> {
    render.validate()?;
    D::check_camera(camera)?;
    formats.check_dimension(D::DIM)?;
    fs::create_dir_all(dir).map_err(|source| Error::Io {
        path: dir.to_owned(),
        source,
    })?;
    let encode = |path: &Path| {
        let path = path.to_owned();
        move |message| Error::Encode { path, message }
    };
    let mut files = Vec::new();

    if formats.png {
        let png = dir.join("compare.png");
        let figure = compare_image::<D>(rows, render, camera).map_err(encode(&png))?;
        write_png(&png, &figure)?;
        files.push(png);
    }

    if formats.gif {
        let gif = dir.join("compare.gif");
        let frames =
            compare_frames::<D>(rows, render, camera, COMPARE_GIF_FRAMES).map_err(encode(&gif))?;
        let bytes = encode_gif(&frames, render.delay_centiseconds(), true).map_err(encode(&gif))?;
        write_atomic(&gif, &bytes)?;
        files.push(gif);
    }

    if formats.svg {
        let svg = dir.join("compare.svg");
        let text =
            compare_svg::<D>(rows, render, camera, COMPARE_GIF_FRAMES).map_err(encode(&svg))?;
        write_atomic(&svg, text.as_bytes())?;
        files.push(svg);
    }

    let txt = dir.join("legend.txt");
    write_atomic(&txt, legend(rows).as_bytes())?;
    files.push(txt);

    if formats.html {
        let html = dir.join("compare.html");
        let page = compare_page::<D>(rows, render, camera).map_err(encode(&html))?;
        write_atomic(&html, page.as_bytes())?;
        files.push(html);
    }
    Ok(files)
}

/// `compare.html`: every row as a panel of the HTML viewer ([`crate::render::html::viewer`]),
/// captioned with its label, all at the full frame size in one view fitted over every row
/// (as the cells of [`compare_image`], there at strip size), on one time slider: at each step
/// every row shows the same fraction of its run. Errors like [`compare_image`].
pub fn compare_page<D: CompareDim>(
    rows: &[Row<D::Point>],
    render: &RenderOptions,
    camera: &D::Camera,
) -> Result<String, String> {
    let scenes = shared_scenes::<D>(rows, render, camera)?;
    let panels: Vec<crate::render::html::Panel> = rows
        .iter()
        .zip(&scenes)
        .map(|(row, scene)| D::html_panel(scene).with_label(row.label.clone()))
        .collect();
    let mut title = "morph compare".to_owned();
    if let Some(name) = rows.first().and_then(|r| input_name(r.trajectory)) {
        title.push(' ');
        title.push_str(&name);
    }
    Ok(crate::render::html::viewer(&title, &panels, render.fps))
}

/// What a comparison runs: an interpolation function, or the simulator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// The affine-map interpolation with this local function.
    Interpolate(Interp),
    /// The shape-matching simulator with its default options.
    Simulate,
}

impl Method {
    /// The name used in `methods` lists and as the row's label.
    pub fn name(self) -> &'static str {
        match self {
            Method::Interpolate(interp) => interp.name(),
            Method::Simulate => "simulate",
        }
    }

    /// Parses one entry of the `methods` option: an interpolation name or `simulate`; errors
    /// name the option field.
    pub fn parse(method: &str) -> Result<Method> {
        if method == "simulate" {
            return Ok(Method::Simulate);
        }
        method
            .parse()
            .map(Method::Interpolate)
            .map_err(|reason: String| Error::option("methods", format!("{reason}, or simulate")))
    }
}

/// Everything that defines a comparison run.
#[derive(Clone, Debug, PartialEq)]
pub struct CompareOptions {
    /// The rows, top to bottom: each method's row is labelled with its name.
    pub methods: Vec<Method>,
    /// The interpolations' options (each row sets its own `interp`); the simulator takes its
    /// `frames` and `align` from here.
    pub interpolation: InterpolateOptions,
    /// Space only: the simulator's tetrisation (the interpolations use `interpolation.tets`).
    pub simulate_tets: TetMode,
}

impl Default for CompareOptions {
    fn default() -> Self {
        CompareOptions {
            methods: vec![
                Method::Interpolate(Interp::Linear),
                Method::Interpolate(Interp::Polar),
                Method::Interpolate(Interp::Exp),
                Method::Simulate,
            ],
            interpolation: InterpolateOptions::default(),
            simulate_tets: SimulateOptions::DEFAULT_TETS,
        }
    }
}

/// What a comparison needs of a dimension: the methods, the pictures and the camera check.
pub trait CompareDim: InterpolateDim + SimulateDim + RenderDim {
    /// The element measure the summaries compare: "area" or "volume".
    const RATIO: &'static str;

    /// Checks the camera before any work (nothing to check in the plane).
    fn check_camera(camera: &Self::Camera) -> Result<()>;
}

impl CompareDim for Plane {
    const RATIO: &'static str = "area";

    fn check_camera(_: &()) -> Result<()> {
        Ok(())
    }
}

impl CompareDim for Space {
    const RATIO: &'static str = "volume";

    fn check_camera(camera: &Camera) -> Result<()> {
        camera.validate()
    }
}

/// A finished comparison: one labelled trajectory per method, in the order asked.
#[derive(Clone, Debug)]
pub struct Comparison<D: CompareDim = Plane> {
    /// Each row's label (its method's name) and trajectory.
    pub trajectories: Vec<(String, Trajectory<D::Point>)>,
}

impl<D: CompareDim> Comparison<D> {
    /// The rows to draw, borrowing the trajectories.
    pub fn rows(&self) -> Vec<Row<'_, D::Point>> {
        self.trajectories
            .iter()
            .map(|(label, t)| Row::new(label, t))
            .collect()
    }

    /// Each row's label and summary.
    pub fn summaries(&self) -> Vec<(String, Summary)> {
        self.trajectories
            .iter()
            .map(|(label, t)| (label.clone(), t.summary.clone()))
            .collect()
    }

    /// The element measure the summaries' `min_area_ratio` is of: "area" or "volume".
    pub fn ratio(&self) -> &'static str {
        D::RATIO
    }

    /// Writes `compare.png`, `compare.gif` and `legend.txt` into `dir` (a claimed folder's
    /// staging; see [`write_compare_into`]), through `camera` in space (`&()` in the plane).
    pub fn write_into(
        &self,
        dir: &Path,
        render: &RenderOptions,
        camera: &D::Camera,
    ) -> Result<Vec<PathBuf>> {
        write_compare_into::<D>(dir, &self.rows(), render, camera)
    }

    /// The files of [`write_compare_formats_into`] chosen by `formats`, into `dir` (a claimed
    /// folder's staging).
    pub fn write_formats_into(
        &self,
        dir: &Path,
        render: &RenderOptions,
        camera: &D::Camera,
        formats: Formats,
    ) -> Result<Vec<PathBuf>> {
        write_compare_formats_into::<D>(dir, &self.rows(), render, camera, formats)
    }
}

/// Runs every method of `options` on `pair`, in order, and collects the trajectories; the
/// dimension follows from the pair. The first failing method's error is returned.
pub fn compare<P>(pair: &Pair<P>, options: &CompareOptions) -> Result<Comparison<P::Dim>>
where
    P: Point,
    P::Dim: CompareDim,
{
    let mut trajectories = Vec::with_capacity(options.methods.len());
    for method in &options.methods {
        let trajectory = match method {
            Method::Simulate => {
                let simulate_options = SimulateOptions {
                    frames: options.interpolation.frames,
                    align: options.interpolation.align,
                    tets: options.simulate_tets,
                    ..SimulateOptions::default()
                };
                simulate(pair, &simulate_options, |_| {})?.trajectory
            }
            Method::Interpolate(interp) => {
                let interpolation = InterpolateOptions {
                    interp: *interp,
                    ..options.interpolation.clone()
                };
                interpolate(pair, &interpolation)?.trajectory
            }
        };
        trajectories.push((method.name().to_owned(), trajectory));
    }
    Ok(Comparison { trajectories })
}

#[cfg(test)]
mod tests {
    use glam::DVec2;

    use super::*;
    use crate::record::trajectory::{Frame, Summary};
    use crate::render::plane::Style;

    /// The unit square as two triangles, transformed by `f` at times 0, 1/(n−1), ..., 1.
    fn square_run(n: usize, f: impl Fn(f64, DVec2) -> DVec2) -> Trajectory {
        let corners = [
            DVec2::new(0.0, 0.0),
            DVec2::new(1.0, 0.0),
            DVec2::new(1.0, 1.0),
            DVec2::new(0.0, 1.0),
        ];
        let frames: Vec<Frame> = (0..n)
            .map(|i| {
                let t = i as f64 / (n - 1) as f64;
                Frame {
                    index: i,
                    t: Some(t),
                    iteration: None,
                    energy: None,
                    vertices: corners.iter().map(|&p| f(t, p)).collect(),
                }
            })
            .collect();
        Trajectory {
            command: "test".to_string(),
            params: serde_json::Value::Null,
            triangles: vec![[0, 1, 2], [0, 2, 3]],
            colours: None,
            key_colours: None,
            target: corners.iter().map(|&p| f(1.0, p)).collect(),
            frames,
            view_box: None,
            summary: Summary {
                converged: n < 9, // any rule that tells the two test runs apart
                iterations: n,
                procrustes: 0.125 / n as f64,
                min_area_ratio: 1.0,
                flips: crate::record::trajectory::Flips {
                    worst_ratio: 1.0,
                    ..crate::record::trajectory::Flips::NONE
                },
                crossing_frames: Some(0),
                stop: "done".to_string(),
                reason: None,
            },
        }
    }

    /// 5 frames sliding two units right; 9 frames growing to twice the size.
    fn runs() -> (Trajectory, Trajectory) {
        (
            square_run(5, |t, p| p + DVec2::new(2.0 * t, 0.0)),
            square_run(9, |t, p| p * (1.0 + t)),
        )
    }

    /// Black fill on white, no lines and no outline: a pixel is ink or background.
    fn ink_render() -> RenderOptions {
        RenderOptions {
            width: 120,
            height: 80,
            strip_height: 40,
            strip_frames: 5,
            target_outline: false,
            style: Style {
                background: [255, 255, 255],
                fill: [0, 0, 0],
                wireframe: false,
                ..Style::default()
            },
            ..RenderOptions::default()
        }
    }

    /// The RGB bytes of the `w × h` block at (`x`, `y`).
    fn crop(p: &Pixmap, x: u32, y: u32, w: u32, h: u32) -> Vec<u8> {
        let mut out = Vec::new();
        for row in y..y + h {
            for col in x..x + w {
                let c = p.pixel(col, row).expect("inside").demultiply();
                out.extend([c.red(), c.green(), c.blue()]);
            }
        }
        out
    }

    /// Pixels of the `w × h` block at (`x`, `y`) darker than mid-grey.
    fn dark(p: &Pixmap, x: u32, y: u32, w: u32, h: u32) -> usize {
        crop(p, x, y, w, h)
            .chunks_exact(3)
            .filter(|c| c[0] < 128)
            .count()
    }

    /// The label band's width: the figure's width less its cells and the gaps between them.
    fn band_width(figure: &Pixmap, render: &RenderOptions, columns: u32) -> u32 {
        let (cw, _) = render.strip_cell();
        figure.width() - columns * cw - (columns - 1) * STRIP_GAP
    }

    #[test]
    fn figure_stacks_labelled_rows_of_cells() {
        let (a, b) = runs();
        let render = ink_render();
        let rows = [Row::new("slide", &a), Row::new("grow x2", &b)];
        let figure = compare_image::<Plane>(&rows, &render, &()).expect("figure");
        let (cw, ch) = render.strip_cell();
        assert_eq!((cw, ch), (60, 40));
        assert_eq!(figure.height(), 2 * ch + STRIP_GAP);
        let band = band_width(&figure, &render, 5);
        // the band holds the longer label at the figure's font scale
        assert!(band > text_width("2. grow x2", 1), "band {band}");

        // Both bands hold text, and different text.
        let band0 = crop(&figure, 0, 0, band, ch);
        let band1 = crop(&figure, 0, ch + STRIP_GAP, band, ch);
        assert!(dark(&figure, 0, 0, band, ch) > 20);
        assert!(dark(&figure, 0, ch + STRIP_GAP, band, ch) > 20);
        assert_ne!(band0, band1);
        // The gap between the rows is blank.
        assert_eq!(dark(&figure, 0, ch, figure.width(), STRIP_GAP), 0);

        let cell = |r: u32, c: u32| (band + c * (cw + STRIP_GAP), r * (ch + STRIP_GAP));
        let ink = |r, c| {
            let (x, y) = cell(r, c);
            dark(&figure, x, y, cw, ch)
        };
        // One viewport: the rows' first frames (the same square) are the same pixels ...
        let ((x0, y0), (x1, y1)) = (cell(0, 0), cell(1, 0));
        assert_eq!(crop(&figure, x0, y0, cw, ch), crop(&figure, x1, y1, cw, ch));
        // ... and one scale: sliding keeps the area, growing ×2 quadruples it.
        let unit = ink(0, 0) as f64;
        assert!(unit > 20.0);
        for c in 1..5 {
            assert!((ink(0, c) as f64 - unit).abs() < 0.15 * unit, "cell {c}");
        }
        let grown = ink(1, 4) as f64 / unit;
        assert!((grown - 4.0).abs() < 0.3, "grew ×{grown} in area");
        // Column 2 is halfway through both runs: 1.5 × the side, 2.25 × the area.
        let half = ink(1, 2) as f64 / unit;
        assert!((half - 2.25).abs() < 0.25, "halfway ×{half}");
        // Fitted alone, the first frame of the slide would not match the growing square's.
        let alone = compare_image::<Plane>(&rows[..1], &render, &()).expect("one row");
        let band_alone = band_width(&alone, &render, 5);
        assert_ne!(
            crop(&alone, band_alone, 0, cw, ch),
            crop(&figure, x1, y1, cw, ch)
        );
    }

    #[test]
    fn short_rows_hold_frames_to_end_together() {
        assert_eq!(resample(5, 9), vec![0, 0, 1, 1, 2, 2, 3, 3, 4]);
        assert_eq!(resample(9, 5), strip_indices(9, 5));
        assert_eq!(resample(1, 4), vec![0; 4]);
        assert_eq!(resample(7, 1), vec![6]);
        for (len, count) in [(2, 60), (5, 60), (59, 60), (60, 60), (200, 60)] {
            let r = resample(len, count);
            assert_eq!((r.len(), r[0], r[count - 1]), (count, 0, len - 1));
            assert!(r.windows(2).all(|w| w[0] <= w[1]));
        }
    }

    #[test]
    fn animation_frames_move_all_rows_together() {
        let (a, b) = runs();
        let render = ink_render();
        let rows = [Row::new("slide", &a), Row::new("grow", &b)];
        let frames = compare_frames::<Plane>(&rows, &render, &(), 7).expect("frames");
        let (cw, ch) = render.strip_cell();
        assert_eq!(frames.len(), 7);
        let (w, h) = (frames[0].width(), frames[0].height());
        assert_eq!(h, 2 * ch + STRIP_GAP);
        let band = w - cw;
        assert!(frames.iter().all(|f| (f.width(), f.height()) == (w, h)));
        // Labels stay put; the first frame shows the same square in both rows; the last
        // shows the slid square and the grown one.
        for f in &frames {
            assert_eq!(crop(f, 0, 0, band, h), crop(&frames[0], 0, 0, band, h));
        }
        let row = |f: &Pixmap, r: u32| crop(f, band, r * (ch + STRIP_GAP), cw, ch);
        assert_eq!(row(&frames[0], 0), row(&frames[0], 1));
        let ink = |f: &Pixmap, r: u32| dark(f, band, r * (ch + STRIP_GAP), cw, ch) as f64;
        let unit = ink(&frames[0], 0);
        assert!((ink(&frames[6], 1) / unit - 4.0).abs() < 0.3);
        assert!((ink(&frames[6], 0) / unit - 1.0).abs() < 0.15);
        assert_ne!(row(&frames[0], 0), row(&frames[6], 0));
        // The animation's last cells are the figure's last column.
        let figure = compare_image::<Plane>(&rows, &render, &()).expect("figure");
        let fb = band_width(&figure, &render, 5);
        let last_x = fb + 4 * (cw + STRIP_GAP);
        for r in 0..2 {
            assert_eq!(
                row(&frames[6], r),
                crop(&figure, last_x, r * (ch + STRIP_GAP), cw, ch)
            );
        }
    }

    #[test]
    fn bad_input_is_an_error_not_a_panic() {
        let (a, _) = runs();
        let render = ink_render();
        let mut empty = a.clone();
        empty.frames.clear();
        assert!(compare_image::<Plane>(&[], &render, &()).is_err());
        assert!(compare_frames::<Plane>(&[], &render, &(), 3).is_err());
        let err =
            compare_image::<Plane>(&[Row::new("a", &a), Row::new("none", &empty)], &render, &())
                .expect_err("a row without frames");
        assert!(err.contains("row 2"), "{err}");
        assert!(compare_frames::<Plane>(&[Row::new("a", &a)], &render, &(), 0).is_err());
        let bad = RenderOptions {
            strip_frames: 0,
            ..render
        };
        assert!(compare_image::<Plane>(&[Row::new("a", &a)], &bad, &()).is_err());
        // Absurd labels are shortened, odd characters drawn as boxes: still a picture.
        let long = "\u{1F600}\t".repeat(10_000);
        let figure = compare_image::<Plane>(&[Row::new(&long, &a)], &render, &()).expect("figure");
        assert!(figure.width() < 1000);
        // Text taller than a row is cut at the row.
        let tiny = RenderOptions {
            strip_height: 3,
            ..render
        };
        let figure = compare_image::<Plane>(&[Row::new("ab", &a), Row::new("cd", &a)], &tiny, &());
        assert_eq!(figure.expect("figure").height(), 3 + STRIP_GAP + 3);
    }

    #[test]
    fn pictures_are_deterministic() {
        let (a, b) = runs();
        let render = RenderOptions {
            strip_height: 48,
            ..RenderOptions::default()
        };
        let rows = [Row::new("slide", &a), Row::new("grow", &b)];
        let one = compare_image::<Plane>(&rows, &render, &()).expect("figure");
        let two = compare_image::<Plane>(&rows, &render, &()).expect("figure");
        assert_eq!(one.data(), two.data());
        // the default style draws labels in the text colour, not the mesh colours
        let ink = text_colour(render.style.background);
        assert!(one.pixels().iter().any(|p| {
            let c = p.demultiply();
            [c.red(), c.green(), c.blue()] == ink
        }));
    }

    #[test]
    fn writes_png_gif_and_legend() {
        let (a, b) = runs();
        let render = ink_render();
        let rows = [Row::new("slide", &a), Row::new("grow \"x2\"\nnewline", &b)];
        let dir = std::env::temp_dir().join(format!(
            "shapemorph-compare-test-{}-{:?}",
            std::process::id(),
            std::thread::current().id()
        ));
        let _ = fs::remove_dir_all(&dir);
        let nested = dir.join("a/b");
        let files = write_compare::<Plane>(&nested, &rows, &render, &()).expect("written");
        let names: Vec<String> = files
            .iter()
            .map(|p| p.file_name().expect("name").to_string_lossy().into_owned())
            .collect();
        assert_eq!(names, ["compare.png", "compare.gif", "legend.txt"]);
        assert!(files.iter().all(|p| p.parent() == Some(nested.as_path())));

        let png = fs::read(&files[0]).expect("png");
        let decoded = Pixmap::decode_png(&png).expect("decodes");
        let figure = compare_image::<Plane>(&rows, &render, &()).expect("figure");
        assert_eq!(decoded.data(), figure.data());

        let gif = fs::read(&files[1]).expect("gif");
        let mut options = gif::DecodeOptions::new();
        options.set_color_output(gif::ColorOutput::RGBA);
        let mut decoder = options.read_info(gif.as_slice()).expect("gif header");
        assert_eq!(decoder.repeat(), gif::Repeat::Infinite);
        let (cw, ch) = render.strip_cell();
        assert_eq!(u32::from(decoder.height()), 2 * ch + STRIP_GAP);
        assert!(u32::from(decoder.width()) > cw);
        let mut count = 0;
        let mut delays = Vec::new();
        while let Some(frame) = decoder.read_next_frame().expect("frame") {
            count += 1;
            delays.push(frame.delay);
        }
        assert_eq!(count, COMPARE_GIF_FRAMES);
        assert!(delays.iter().all(|&d| d == render.delay_centiseconds()));

        let text = fs::read_to_string(&files[2]).expect("legend");
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 2, "{text}");
        assert!(lines[0].starts_with("1 \"slide\" converged=true iterations=5 "));
        assert!(lines[1].starts_with("2 \"grow \\\"x2\\\"\\nnewline\" converged=false "));
        for (line, run) in lines.iter().zip([&a, &b]) {
            let field = |name: &str| -> f64 {
                let at = line.find(&format!(" {name}=")).expect("field") + name.len() + 2;
                line[at..]
                    .split(' ')
                    .next()
                    .expect("value")
                    .parse()
                    .expect("a number")
            };
            assert_eq!(field("procrustes"), run.summary.procrustes);
            assert_eq!(field("min_area_ratio"), run.summary.min_area_ratio);
            assert_eq!(field("iterations"), run.summary.iterations as f64);
            assert_eq!(field("flipped"), run.summary.flips.frames as f64);
            assert_eq!(
                field("most_flipped"),
                run.summary.flips.most_elements as f64
            );
            assert_eq!(field("crossing_frames"), 0.0);
        }

        // Writing again gives the same bytes and leaves no temporary files.
        write_compare::<Plane>(&nested, &rows, &render, &()).expect("rewritten");
        assert_eq!(fs::read(&files[0]).expect("png"), png);
        assert_eq!(fs::read(&files[1]).expect("gif"), gif);
        // the three files and the lock file
        assert_eq!(fs::read_dir(&nested).expect("dir").count(), 4);
        assert!(nested.join(crate::write::outdir::LOCK).is_file());
        fs::remove_dir_all(&dir).expect("cleanup");
    }

    /// The library's compare runs each method in order, labels rows by method name and gives
    /// the trajectories a direct run gives, in the plane and in space.
    #[test]
    fn compare_runs_the_methods_in_order_in_both_dimensions() {
        let pair = crate::input::builtin::example("bar-bend-90").expect("built in");
        let options = CompareOptions {
            methods: vec![Method::Interpolate(Interp::Exp), Method::Simulate],
            interpolation: InterpolateOptions {
                frames: 4,
                ..InterpolateOptions::default()
            },
            ..CompareOptions::default()
        };
        let plane = compare(&pair, &options).expect("compares");
        let labels: Vec<&str> = plane.trajectories.iter().map(|(l, _)| l.as_str()).collect();
        assert_eq!(labels, ["exp", "simulate"]);
        assert_eq!(plane.ratio(), "area");
        let direct = interpolate(
            &pair,
            &InterpolateOptions {
                interp: Interp::Exp,
                ..options.interpolation.clone()
            },
        )
        .expect("interpolates");
        assert_eq!(plane.trajectories[0].1, direct.trajectory);
        assert_eq!(plane.trajectories[1].1.frames.len(), 4);

        let tube = crate::input::builtin::space_example("tube-bend-90").expect("built in");
        let options = CompareOptions {
            methods: vec![Method::Interpolate(Interp::Linear)],
            ..options
        };
        let space = compare(&tube, &options).expect("compares");
        assert_eq!(space.ratio(), "volume");
        assert_eq!(space.summaries().len(), 1);
        assert_eq!(space.summaries()[0].0, "linear");
    }

    /// `methods` entries parse by name; an unknown one names the option field.
    #[test]
    fn methods_parse_by_name() {
        assert_eq!(Method::parse("simulate").ok(), Some(Method::Simulate));
        assert_eq!(
            Method::parse("polar").ok(),
            Some(Method::Interpolate(Interp::Polar))
        );
        let e = Method::parse("cubic").expect_err("unknown");
        assert!(
            matches!(
                e,
                Error::Option {
                    option: "methods",
                    ..
                }
            ),
            "{e}"
        );
        assert!(e.to_string().contains("or simulate"), "{e}");
    }
}
