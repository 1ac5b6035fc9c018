//! Rasterising mesh frames with tiny-skia: the drawing [`Style`], the world-to-pixel
//! [`Viewport`], edge extraction for wireframes and outlines, and assembling frames into
//! strips and stacks (the report's figures).
//!
//! A frame is drawn in three layers, bottom to top: the optional [`Overlay`] (e.g. the faint
//! outline of the target, so it reads as a ghost that never hides the mesh), the mesh fill,
//! then the wireframe. The fill is a single path of same-wound triangles filled with the
//! non-zero rule, so the anti-aliased result is the union of the triangles: no seams along
//! shared edges and no holes where the mesh folds over itself. A run with colours
//! ([`crate::record::colours`]) fills one such path per colour group, in the group's colour
//! at the frame's time fraction and with its opacity, groups in order ([`Fill::Groups`]).

use glam::DVec2;
use rayon::prelude::*;
use tiny_skia::{
    Color, FillRule, LineCap, LineJoin, Paint, Path, PathBuilder, Pixmap, Stroke, Transform,
};

use crate::math::dim::Plane;
use crate::math::geometry::Bounds;
use crate::mesh::colour::Colour;
use crate::mesh::pair::Pair;
use crate::mesh::pair::Triangle;
use crate::mesh::topology::{boundary_edges, unique_edges};
use crate::record::colours::{ColourGroup, ColourGroups};
use crate::render::distortion::{Measure, distortion, render_distortion_frame, shared_max};
use crate::render::scene::{RenderDim, RenderOptions, STRIP_GAP, Scene};

/// Default background colour: white.
pub const DEFAULT_BACKGROUND: [u8; 3] = [255, 255, 255];
/// Default mesh fill colour: a light blue.
pub const DEFAULT_FILL: [u8; 3] = [166, 200, 238];
/// Default wireframe colour: a darker blue.
pub const DEFAULT_STROKE: [u8; 3] = [38, 84, 150];
/// Default wireframe width in pixels.
pub const DEFAULT_STROKE_WIDTH: f32 = 1.0;
/// Default overlay (target outline) colour: a faint grey.
pub const DEFAULT_OUTLINE: [u8; 3] = [180, 180, 180];
/// Default overlay line width in pixels.
pub const DEFAULT_OUTLINE_WIDTH: f32 = 1.5;
/// Default margin on each side, as a fraction of the image size.
pub const DEFAULT_MARGIN: f64 = 0.05;

/// The largest margin fraction [`Viewport::fit`] accepts (larger values are clamped).
pub const MAX_MARGIN: f64 = 0.45;
/// The largest image side a [`Viewport`] has; larger requests are clamped to it.
pub const MAX_SIDE: u32 = 16384;
/// Vertices mapping farther than this many pixels from the origin are not drawn (with their
/// triangles and edges): such a viewport does not frame the mesh, and f32 geometry that far
/// out loses sub-pixel precision.
pub const PIXEL_LIMIT: f32 = 1.0e6;

/// How a frame looks: colours (RGB), line widths in pixels and the framing margin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Style {
    /// Colour of the whole image before anything is drawn.
    pub background: [u8; 3],
    /// Colour of the mesh interior.
    pub fill: [u8; 3],
    /// Whether to stroke every mesh edge.
    pub wireframe: bool,
    /// Colour of the wireframe.
    pub stroke: [u8; 3],
    /// Wireframe width in pixels; a width ≤ 0 (or NaN) draws nothing.
    pub stroke_width: f32,
    /// Colour of the overlay lines.
    pub outline: [u8; 3],
    /// Overlay line width in pixels; a width ≤ 0 (or NaN) draws nothing.
    pub outline_width: f32,
    /// Margin on each side as a fraction of the image, for callers that fit a [`Viewport`].
    pub margin: f64,
}

impl Default for Style {
    fn default() -> Self {
        Style {
            background: DEFAULT_BACKGROUND,
            fill: DEFAULT_FILL,
            wireframe: true,
            stroke: DEFAULT_STROKE,
            stroke_width: DEFAULT_STROKE_WIDTH,
            outline: DEFAULT_OUTLINE,
            outline_width: DEFAULT_OUTLINE_WIDTH,
            margin: DEFAULT_MARGIN,
        }
    }
}

/// An opaque tiny-skia colour from RGB.
pub(crate) fn opaque(rgb: [u8; 3]) -> Color {
    Color::from_rgba8(rgb[0], rgb[1], rgb[2], 255)
}

/// A uniform, centred map from world coordinates (y up) to pixels (y down) of an image of a
/// given size.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Viewport {
    /// The world point shown at the image centre.
    center: DVec2,
    /// Pixels per world unit (> 0, finite).
    scale: f64,
    /// Image width in pixels (1..=MAX_SIDE).
    width: u32,
    /// Image height in pixels (1..=MAX_SIDE).
    height: u32,
}

impl Viewport {
    /// Fits `bounds` into a `width × height` image keeping its aspect ratio, centred, leaving
    /// `margin` (a fraction of the image, clamped to 0..=[`MAX_MARGIN`]) free on each side.
    ///
    /// Sizes are clamped to 1..=[`MAX_SIDE`]. A box that is flat on one axis is fitted by the
    /// other; a single point, an empty or a non-finite box shows one world unit across the
    /// smaller image side.
    pub fn fit(bounds: Bounds, width: u32, height: u32, margin: f64) -> Viewport {
        let width = width.clamp(1, MAX_SIDE);
        let height = height.clamp(1, MAX_SIDE);
        let margin = if margin.is_finite() {
            margin.clamp(0.0, MAX_MARGIN)
        } else {
            0.0
        };
        let usable = DVec2::new(f64::from(width), f64::from(height)) * (1.0 - 2.0 * margin);
        let usable_min = usable.x.min(usable.y);
        let usable_bounds = !bounds.is_empty() && bounds.min.is_finite() && bounds.max.is_finite();
        let (center, size) = if usable_bounds {
            (bounds.center(), bounds.size())
        } else {
            (DVec2::ZERO, DVec2::ZERO)
        };
        let center = if center.is_finite() {
            center
        } else {
            DVec2::ZERO
        };
        // An axis of zero extent leaves the decision to the other (min ignores its infinity).
        let per_axis = |usable: f64, extent: f64| {
            if extent > 0.0 {
                usable / extent
            } else {
                f64::INFINITY
            }
        };
        let scale = per_axis(usable.x, size.x).min(per_axis(usable.y, size.y));
        let scale = if scale.is_finite() && scale > 0.0 {
            scale
        } else {
            usable_min
        };
        Viewport {
            center,
            scale,
            width,
            height,
        }
    }

    /// Fits the union bounding box of all frames and the `extra` points (e.g. the target), so
    /// one viewport stays fixed over a whole trajectory; non-finite points are ignored.
    pub fn for_frames(
        frames: &[&[DVec2]],
        extra: &[DVec2],
        width: u32,
        height: u32,
        margin: f64,
    ) -> Viewport {
        let bounds = frames
            .iter()
            .flat_map(|f| f.iter())
            .chain(extra.iter())
            .filter(|p| p.is_finite())
            .fold(Bounds::EMPTY, |b, p| b.with(*p));
        Viewport::fit(bounds, width, height, margin)
    }

    /// The pixel position (x right, y down; pixel centres at half-integers) of world point `p`.
    pub fn to_pixel(&self, p: DVec2) -> (f32, f32) {
        let d = (p - self.center) * self.scale;
        (
            (0.5 * f64::from(self.width) + d.x) as f32,
            (0.5 * f64::from(self.height) - d.y) as f32,
        )
    }

    /// The same world window (same centre, all of it still visible) on an image of another
    /// size, clamped like [`Viewport::fit`]; used for strip cells.
    pub fn resized(&self, width: u32, height: u32) -> Viewport {
        let width = width.clamp(1, MAX_SIDE);
        let height = height.clamp(1, MAX_SIDE);
        let ratio = (f64::from(width) / f64::from(self.width))
            .min(f64::from(height) / f64::from(self.height));
        Viewport {
            center: self.center,
            scale: self.scale * ratio,
            width,
            height,
        }
    }

    /// Image width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Image height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Pixels per world unit.
    pub fn scale(&self) -> f64 {
        self.scale
    }

    /// The world point at the image centre.
    pub fn center(&self) -> DVec2 {
        self.center
    }
}

/// Lines drawn with the style's outline colour and width under the mesh, e.g. the boundary
/// edges of the target placed in world coordinates.
#[derive(Clone, Copy, Debug)]
pub struct Overlay<'a> {
    /// The overlay's own points, in world coordinates.
    pub vertices: &'a [DVec2],
    /// Segments as index pairs into `vertices`.
    pub edges: &'a [[usize; 2]],
}

/// Pixel positions of the vertices; `None` for those that are non-finite or beyond
/// [`PIXEL_LIMIT`].
pub(crate) fn project(vertices: &[DVec2], viewport: &Viewport) -> Vec<Option<(f32, f32)>> {
    vertices
        .iter()
        .map(|&p| {
            if !p.is_finite() {
                return None;
            }
            let (x, y) = viewport.to_pixel(p);
            (x.abs() <= PIXEL_LIMIT && y.abs() <= PIXEL_LIMIT).then_some((x, y))
        })
        .collect()
}

/// The projected point `i`, or `None` when out of range or not drawable.
pub(crate) fn point(points: &[Option<(f32, f32)>], i: usize) -> Option<(f32, f32)> {
    points.get(i).copied().flatten()
}

/// One path of all drawable segments (None when there are none).
fn segments_path(points: &[Option<(f32, f32)>], edges: &[[usize; 2]]) -> Option<Path> {
    let mut pb = PathBuilder::with_capacity(2 * edges.len(), 2 * edges.len());
    for &[a, b] in edges {
        if let (Some(a), Some(b)) = (point(points, a), point(points, b)) {
            pb.move_to(a.0, a.1);
            pb.line_to(b.0, b.1);
        }
    }
    pb.finish()
}

/// Strokes `edges` with an opaque round-capped line, if the width is positive.
pub(crate) fn stroke_segments(
    pixmap: &mut Pixmap,
    points: &[Option<(f32, f32)>],
    edges: &[[usize; 2]],
    rgb: [u8; 3],
    width: f32,
) {
    // `!(width > 0)` also refuses NaN.
    if !(width > 0.0 && width.is_finite()) {
        return;
    }
    if let Some(path) = segments_path(points, edges) {
        let mut paint = Paint::default();
        paint.set_color(opaque(rgb));
        let stroke = Stroke {
            width,
            line_cap: LineCap::Round,
            line_join: LineJoin::Round,
            ..Stroke::default()
        };
        pixmap.stroke_path(&path, &paint, &stroke, Transform::identity(), None);
    }
}

/// One path holding every drawable triangle, all wound the same way in screen space.
fn fill_path<'a>(
    points: &[Option<(f32, f32)>],
    triangles: impl ExactSizeIterator<Item = &'a Triangle>,
) -> Option<Path> {
    let mut pb = PathBuilder::with_capacity(4 * triangles.len(), 3 * triangles.len());
    for t in triangles {
        let (Some(a), Some(mut b), Some(mut c)) = (
            point(points, t[0]),
            point(points, t[1]),
            point(points, t[2]),
        ) else {
            continue;
        };
        let area = (b.0 - a.0) * (c.1 - a.1) - (b.1 - a.1) * (c.0 - a.0);
        if area == 0.0 || !area.is_finite() {
            continue; // covers nothing
        }
        if area < 0.0 {
            std::mem::swap(&mut b, &mut c);
        }
        pb.move_to(a.0, a.1);
        pb.line_to(b.0, b.1);
        pb.line_to(c.0, c.1);
        pb.close();
    }
    pb.finish()
}

/// Renders with precomputed wireframe edges (shared by [`render_frame`] and [`render_frames`]).
/// The bottom layers of every frame: the background and, if given, the overlay's lines.
pub(crate) fn background_and_overlay(
    overlay: Option<&Overlay>,
    viewport: &Viewport,
    style: &Style,
) -> Pixmap {
    let mut pixmap = Pixmap::new(viewport.width, viewport.height)
        .expect("a Viewport's size (1..=MAX_SIDE per side) is a valid pixmap size");
    pixmap.fill(opaque(style.background));
    if let Some(overlay) = overlay {
        let points = project(overlay.vertices, viewport);
        stroke_segments(
            &mut pixmap,
            &points,
            overlay.edges,
            style.outline,
            style.outline_width,
        );
    }
    pixmap
}

/// A tiny-skia colour of a part's fill, with its opacity.
pub(crate) fn paint_colour(c: Colour) -> Color {
    Color::from_rgba8(c.r, c.g, c.b, c.a)
}

/// The colour `c` (with its opacity) shows when filled over opaque `background`: one
/// pixel filled by tiny-skia, so it is exactly what a frame's interior pixels hold.
pub(crate) fn over_background(c: Colour, background: [u8; 3]) -> [u8; 3] {
    let mut pixmap = Pixmap::new(1, 1).expect("a 1×1 pixmap is always valid");
    pixmap.fill(opaque(background));
    if let Some(rect) = tiny_skia::Rect::from_xywh(-1.0, -1.0, 3.0, 3.0) {
        fill_in(&mut pixmap, &PathBuilder::from_rect(rect), paint_colour(c));
    }
    let p = pixmap.pixels()[0].demultiply();
    [p.red(), p.green(), p.blue()]
}

/// Fills `path` (non-zero) in `colour`, anti-aliased.
fn fill_in(pixmap: &mut Pixmap, path: &Path, colour: Color) {
    let mut paint = Paint::default();
    paint.set_color(colour);
    pixmap.fill_path(path, &paint, FillRule::Winding, Transform::identity(), None);
}

/// How the mesh is filled: the style's one colour, or each colour group in its own colour.
#[derive(Clone, Copy, Debug)]
pub enum Fill<'a> {
    /// Every triangle in [`Style::fill`], as one path.
    Plain,
    /// Group k's triangles as one path in `colours[k]` (with its opacity), groups in order
    /// (later ones drawn over earlier ones).
    Groups {
        /// The triangles of each group.
        groups: &'a ColourGroups,
        /// Each group's colour in this frame.
        colours: &'a [Colour],
    },
}

fn render_with_edges(
    vertices: &[DVec2],
    triangles: &[Triangle],
    edges: &[[usize; 2]],
    fill: Fill,
    overlay: Option<&Overlay>,
    viewport: &Viewport,
    style: &Style,
) -> Pixmap {
    let mut pixmap = background_and_overlay(overlay, viewport, style);
    let points = project(vertices, viewport);
    match fill {
        Fill::Plain => {
            if let Some(path) = fill_path(&points, triangles.iter()) {
                fill_in(&mut pixmap, &path, opaque(style.fill));
            }
        }
        Fill::Groups { groups, colours } => {
            // Consecutive groups of one colour in this frame are filled as one path, so the
            // pieces of a cut part meet without a seam once their colours agree (at the end
            // frame, say); the drawing order stays that of the groups.
            let mut run: Vec<&Triangle> = Vec::new();
            let list: Vec<(&ColourGroup, Colour)> = groups
                .groups()
                .iter()
                .zip(colours.iter().copied())
                .collect();
            for (i, (group, colour)) in list.iter().enumerate() {
                run.extend(group.triangles.iter().filter_map(|&k| triangles.get(k)));
                if list.get(i + 1).is_some_and(|next| next.1 == *colour) {
                    continue;
                }
                if let Some(path) = fill_path(&points, run.drain(..)) {
                    fill_in(&mut pixmap, &path, paint_colour(*colour));
                }
            }
        }
    }
    if style.wireframe {
        stroke_segments(
            &mut pixmap,
            &points,
            edges,
            style.stroke,
            style.stroke_width,
        );
    }
    pixmap
}

/// Renders one mesh frame: background, overlay, seamless anti-aliased fill, then the wireframe
/// if `style.wireframe`. Triangles with a non-finite, far-off or out-of-range vertex are
/// skipped.
pub fn render_frame(
    vertices: &[DVec2],
    triangles: &[Triangle],
    overlay: Option<&Overlay>,
    viewport: &Viewport,
    style: &Style,
) -> Pixmap {
    render_filled_frame(vertices, triangles, Fill::Plain, overlay, viewport, style)
}

/// [`render_frame`] with the mesh filled as `fill` says: in the style's colour or each colour
/// group in its own colour ([`Fill::Groups`]).
pub fn render_filled_frame(
    vertices: &[DVec2],
    triangles: &[Triangle],
    fill: Fill,
    overlay: Option<&Overlay>,
    viewport: &Viewport,
    style: &Style,
) -> Pixmap {
    let edges = if style.wireframe {
        unique_edges(triangles)
    } else {
        Vec::new()
    };
    render_with_edges(vertices, triangles, &edges, fill, overlay, viewport, style)
}

/// Renders every frame (same triangles, overlay and viewport) in parallel; the result is in
/// input order.
pub fn render_frames(
    frames: &[&[DVec2]],
    triangles: &[Triangle],
    overlay: Option<&Overlay>,
    viewport: &Viewport,
    style: &Style,
) -> Vec<Pixmap> {
    let edges = if style.wireframe {
        unique_edges(triangles)
    } else {
        Vec::new()
    };
    frames
        .par_iter()
        .map(|vertices| {
            render_with_edges(
                vertices,
                triangles,
                &edges,
                Fill::Plain,
                overlay,
                viewport,
                style,
            )
        })
        .collect()
}

/// A `width × height` pixmap of opaque `background`, or an error for a size tiny-skia refuses.
pub(crate) fn canvas(width: u64, height: u64, background: [u8; 3]) -> Result<Pixmap, String> {
    let too_big = || format!("a {width}×{height} image is too large");
    let w = u32::try_from(width).map_err(|_| too_big())?;
    let h = u32::try_from(height).map_err(|_| too_big())?;
    let mut pixmap = Pixmap::new(w, h).ok_or_else(too_big)?;
    pixmap.fill(opaque(background));
    Ok(pixmap)
}

/// Copies `src` into `dst` with its top-left corner at (`x`, `y`); the caller sized `dst` to
/// hold it. Pixels are copied, not blended.
fn blit(dst: &mut Pixmap, src: &Pixmap, x: usize, y: usize) {
    let dst_w = dst.width() as usize;
    let src_w = src.width() as usize;
    let row_bytes = 4 * src_w;
    let data = dst.data_mut();
    for (row, line) in src.data().chunks_exact(row_bytes).enumerate() {
        let at = 4 * ((y + row) * dst_w + x);
        data[at..at + row_bytes].copy_from_slice(line);
    }
}

/// The cells side by side in one row, `gap` pixels of `background` apart; cells of unequal
/// height are top-aligned. Errors for no cells or an image too large.
pub fn strip(cells: &[Pixmap], gap: u32, background: [u8; 3]) -> Result<Pixmap, String> {
    if cells.is_empty() {
        return Err("a strip needs at least one cell".to_string());
    }
    let gaps = u64::from(gap) * (cells.len() as u64 - 1);
    let width = cells.iter().map(|c| u64::from(c.width())).sum::<u64>() + gaps;
    let height = cells
        .iter()
        .map(|c| u64::from(c.height()))
        .max()
        .unwrap_or(1);
    let mut out = canvas(width, height, background)?;
    let mut x = 0usize;
    for cell in cells {
        blit(&mut out, cell, x, 0);
        x += cell.width() as usize + gap as usize;
    }
    Ok(out)
}

/// The images stacked top to bottom, `gap` pixels of `background` apart, left-aligned; the
/// width is the widest image's. Errors for no images or an image too large.
pub fn stack(rows: &[Pixmap], gap: u32, background: [u8; 3]) -> Result<Pixmap, String> {
    if rows.is_empty() {
        return Err("a stack needs at least one image".to_string());
    }
    let gaps = u64::from(gap) * (rows.len() as u64 - 1);
    let height = rows.iter().map(|r| u64::from(r.height())).sum::<u64>() + gaps;
    let width = rows.iter().map(|r| u64::from(r.width())).max().unwrap_or(1);
    let mut out = canvas(width, height, background)?;
    let mut y = 0usize;
    for row in rows {
        blit(&mut out, row, 0, y);
        y += row.height() as usize + gap as usize;
    }
    Ok(out)
}

/// The pixmap as PNG file bytes.
pub fn encode_png(pixmap: &Pixmap) -> Result<Vec<u8>, String> {
    pixmap.encode_png().map_err(|e| e.to_string())
}

/// A picture of both triangulated shapes side by side (source left, target right), each
/// framed on its own: the picture `morph prepare` writes. A pair with colours shows each
/// shape in its own colours.
pub fn pair_picture(pair: &Pair, render: &RenderOptions) -> Result<Pixmap, String> {
    let style = Style { ..render.style };
    let groups = pair.colours().map(ColourGroups::of);
    let cells: Vec<Pixmap> = [(pair.source(), 0.0), (pair.target(), 1.0)]
        .iter()
        .map(|&(shape, t)| {
            let viewport =
                Viewport::fit(Bounds::of(shape), render.width, render.height, style.margin);
            let colours = groups.as_ref().map(|g| g.at(t)).unwrap_or_default();
            let fill = match &groups {
                Some(groups) => Fill::Groups {
                    groups,
                    colours: &colours,
                },
                None => Fill::Plain,
            };
            render_filled_frame(shape, pair.triangles(), fill, None, &viewport, &style)
        })
        .collect();
    strip(&cells, STRIP_GAP, style.background)
}

impl RenderDim for Plane {
    fn html_panel(scene: &Scene<'_, Plane>) -> crate::render::html::Panel {
        crate::render::html::plane_panel(scene)
    }

    type View = Viewport;
    type Camera = ();
    type Shading = ();

    fn fit_view(
        _camera: &(),
        frames: &[&[DVec2]],
        extra: &[DVec2],
        width: u32,
        height: u32,
        margin: f64,
    ) -> Viewport {
        Viewport::for_frames(frames, extra, width, height, margin)
    }

    fn viewport(view: &Viewport) -> Viewport {
        *view
    }

    fn resized(view: &Viewport, width: u32, height: u32) -> Viewport {
        view.resized(width, height)
    }

    /// The placed target's boundary edges (the same in every view).
    fn overlay(
        placed: &[DVec2],
        triangles: &[Triangle],
        _view: &Viewport,
    ) -> (Vec<DVec2>, Vec<[usize; 2]>) {
        (placed.to_vec(), boundary_edges(triangles))
    }

    fn shared_max(
        frames: &[&[DVec2]],
        target: &[DVec2],
        triangles: &[Triangle],
        measure: Measure,
    ) -> f64 {
        shared_max(frames, target, triangles, measure)
    }

    /// One colour per frame, or each triangle by its distortion against the target
    /// ([`render_distortion_frame`]).
    fn draw(scene: &Scene<'_, Plane>, indices: &[usize], viewport: &Viewport) -> Vec<Pixmap> {
        let trajectory = scene.trajectory();
        let style = &scene.options().style;
        let frames: Vec<&[DVec2]> = indices
            .iter()
            .map(|&i| trajectory.frames[i].vertices.as_slice())
            .collect();
        if let Some((measure, max)) = scene.distortion_scale() {
            let (t, triangles) = (trajectory, &trajectory.triangles);
            let overlay = scene.overlay();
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
                        viewport,
                        style,
                    )
                })
                .collect();
        }
        let Some(groups) = scene.colour_groups() else {
            return render_frames(
                &frames,
                &trajectory.triangles,
                scene.overlay().as_ref(),
                viewport,
                style,
            );
        };
        // Each frame's groups in their colours at its time fraction.
        let edges = if style.wireframe {
            unique_edges(&trajectory.triangles)
        } else {
            Vec::new()
        };
        let overlay = scene.overlay();
        indices
            .par_iter()
            .zip(&frames)
            .map(|(&i, v)| {
                let colours = groups.at(trajectory.colour_time(i));
                let fill = Fill::Groups {
                    groups,
                    colours: &colours,
                };
                let triangles = &trajectory.triangles;
                render_with_edges(
                    v,
                    triangles,
                    &edges,
                    fill,
                    overlay.as_ref(),
                    viewport,
                    style,
                )
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::geometry::signed_area;

    /// White background, black fill, no lines: coverage reads straight off any channel.
    fn ink_style() -> Style {
        Style {
            background: [255, 255, 255],
            fill: [0, 0, 0],
            wireframe: false,
            ..Style::default()
        }
    }

    /// Coverage of each pixel by a black-on-white fill, in 0..=1.
    fn coverage(p: &Pixmap) -> Vec<f64> {
        p.pixels()
            .iter()
            .map(|c| {
                let c = c.demultiply();
                1.0 - f64::from(c.red()) / 255.0
            })
            .collect()
    }

    fn rgb_at(p: &Pixmap, x: u32, y: u32) -> [u8; 3] {
        let c = p.pixel(x, y).expect("inside").demultiply();
        [c.red(), c.green(), c.blue()]
    }

    fn square() -> (Vec<DVec2>, Vec<Triangle>) {
        let v = vec![
            DVec2::new(0.0, 0.0),
            DVec2::new(1.0, 0.0),
            DVec2::new(1.0, 1.0),
            DVec2::new(0.0, 1.0),
        ];
        (v, vec![[0, 1, 2], [0, 2, 3]])
    }

    #[test]
    fn triangle_coverage_matches_its_area() {
        let v = [
            DVec2::new(1.3, 2.1),
            DVec2::new(8.7, 3.4),
            DVec2::new(4.2, 9.6),
        ];
        let window = Bounds::of(&[DVec2::ZERO, DVec2::new(10.0, 10.0)]);
        let vp = Viewport::fit(window, 200, 200, 0.0);
        assert_eq!(vp.scale(), 20.0);
        let img = render_frame(&v, &[[0, 1, 2]], None, &vp, &ink_style());
        let covered: f64 = coverage(&img).iter().sum();
        let expected = signed_area(v[0], v[1], v[2]).abs() * 20.0 * 20.0;
        assert!(
            (covered - expected).abs() < 0.01 * expected,
            "covered {covered} vs area {expected}"
        );
        // clockwise corners cover the same area
        let img_cw = render_frame(&v, &[[0, 2, 1]], None, &vp, &ink_style());
        let covered_cw: f64 = coverage(&img_cw).iter().sum();
        assert!((covered_cw - expected).abs() < 0.01 * expected);
    }

    #[test]
    fn shared_viewport_is_fixed_over_frames() {
        // Triangle 0 stays put; triangle 1 swings out to the right and up.
        let a = vec![
            DVec2::new(0.0, 0.0),
            DVec2::new(1.0, 0.0),
            DVec2::new(0.0, 1.0),
            DVec2::new(1.0, 1.0),
        ];
        let mut b = a.clone();
        b[3] = DVec2::new(4.0, 2.0);
        let tris = [[0, 1, 2], [1, 3, 2]];
        let frames: [&[DVec2]; 2] = [&a, &b];
        let margin = 0.1;
        let vp = Viewport::for_frames(&frames, &[], 300, 200, margin);
        // The union box is 4 × 2, scaled uniformly into 240 × 160 usable pixels.
        assert!((vp.scale() - 60.0).abs() < 1e-12);
        let imgs = render_frames(&frames, &tris, None, &vp, &ink_style());
        assert_eq!(imgs.len(), 2);
        for (img, verts) in imgs.iter().zip(frames) {
            assert_eq!((img.width(), img.height()), (300, 200));
            for &p in verts {
                let (x, y) = vp.to_pixel(p);
                assert!((29.99..=270.01).contains(&x) && (19.99..=180.01).contains(&y));
            }
            // nothing drawn within the margin band (fully white there)
            let cov = coverage(img);
            for y in 0..200u32 {
                for x in 0..300u32 {
                    if !(29..=271).contains(&x) || !(19..=181).contains(&y) {
                        assert_eq!(cov[(y * 300 + x) as usize], 0.0, "ink at {x},{y}");
                    }
                }
            }
            // the fixed triangle's centroid pixel is inked in both frames
            let c = (a[0] + a[1] + a[2]) / 3.0;
            let (x, y) = vp.to_pixel(c);
            assert_eq!(rgb_at(img, x as u32, y as u32), [0, 0, 0]);
        }
        for i in 0..3 {
            assert_eq!(vp.to_pixel(a[i]), vp.to_pixel(b[i]));
        }
        // uniform scale: a unit step in x and in y are the same length in pixels
        let (x0, y0) = vp.to_pixel(DVec2::ZERO);
        let (x1, _) = vp.to_pixel(DVec2::X);
        let (_, y1) = vp.to_pixel(DVec2::Y);
        assert_eq!(x1 - x0, y0 - y1);
        // y up in the world is up (smaller y) in the image
        assert!(y1 < y0);
    }

    #[test]
    fn no_seam_along_a_shared_diagonal() {
        let (v, tris) = square();
        let style = Style {
            wireframe: false,
            ..Style::default()
        };
        let vp = Viewport::fit(Bounds::of(&v), 101, 101, 0.1);
        let img = render_frame(&v, &tris, None, &vp, &style);
        let fill = style.fill;
        // Walk the diagonal from (0,0) to (1,1) well inside the square.
        for k in 5..=95 {
            let p = DVec2::splat(f64::from(k) / 100.0);
            let (x, y) = vp.to_pixel(p);
            for (dx, dy) in [(0, 0), (1, 0), (0, 1), (-1, 0), (0, -1)] {
                let px = rgb_at(&img, (x as i32 + dx) as u32, (y as i32 + dy) as u32);
                assert_eq!(px, fill, "seam at diagonal step {k}");
            }
        }
    }

    #[test]
    fn folded_mesh_fills_the_union() {
        // Two overlapping triangles with opposite orientation: a naive non-zero fill would
        // cancel to a hole where they overlap.
        let v = [
            DVec2::new(0.0, 0.0),
            DVec2::new(4.0, 0.0),
            DVec2::new(2.0, 4.0),
            DVec2::new(1.0, 1.0),
            DVec2::new(3.0, 1.0),
            DVec2::new(2.0, -2.0),
        ];
        let tris = [[0, 1, 2], [3, 4, 5]]; // ccw, then cw
        assert!(signed_area(v[3], v[4], v[5]) < 0.0);
        let vp = Viewport::fit(Bounds::of(&v), 120, 120, 0.0);
        let img = render_frame(&v, &tris, None, &vp, &ink_style());
        let (x, y) = vp.to_pixel(DVec2::new(2.0, 0.5));
        assert_eq!(rgb_at(&img, x as u32, y as u32), [0, 0, 0]);
    }

    #[test]
    fn non_finite_vertices_skip_only_their_triangles() {
        let (mut v, tris) = square();
        v.push(DVec2::new(f64::NAN, 0.0));
        v.push(DVec2::new(1e300, 0.0));
        let tris = [tris[0], tris[1], [0, 4, 1], [1, 5, 2], [0, 1, 99]];
        let vp = Viewport::fit(Bounds::of(&v[..4]), 50, 50, 0.0);
        let style = Style {
            wireframe: true,
            ..ink_style()
        };
        let img = render_frame(&v, &tris, None, &vp, &style);
        let (x, y) = vp.to_pixel(DVec2::splat(0.5));
        assert_eq!(rgb_at(&img, x as u32, y as u32), [0, 0, 0]);
        // for_frames ignores the NaN point (1e300 is finite and would count)
        let frames: [&[DVec2]; 1] = [&v[..5]];
        assert_eq!(Viewport::for_frames(&frames, &[], 50, 50, 0.0), vp);
    }

    #[test]
    fn degenerate_bounds_give_a_finite_viewport() {
        let cases = [
            Bounds::EMPTY,
            Bounds::of(&[DVec2::new(3.0, 4.0)]),
            Bounds::of(&[DVec2::new(0.0, 1.0), DVec2::new(5.0, 1.0)]),
            Bounds::of(&[DVec2::new(f64::INFINITY, 0.0), DVec2::ZERO]),
        ];
        for b in cases {
            let vp = Viewport::fit(b, 0, 64, f64::NAN);
            assert!(vp.scale().is_finite() && vp.scale() > 0.0);
            assert_eq!((vp.width(), vp.height()), (1, 64));
            let (x, y) = vp.to_pixel(DVec2::new(3.0, 4.0));
            assert!(x.is_finite() && y.is_finite());
        }
        // a single point sits at the image centre
        let vp = Viewport::fit(Bounds::of(&[DVec2::new(3.0, 4.0)]), 80, 60, 0.1);
        assert_eq!(vp.to_pixel(DVec2::new(3.0, 4.0)), (40.0, 30.0));
        // a horizontal segment is fitted by its width
        let vp = Viewport::fit(
            Bounds::of(&[DVec2::new(0.0, 1.0), DVec2::new(5.0, 1.0)]),
            100,
            100,
            0.0,
        );
        assert_eq!(vp.scale(), 20.0);
    }

    #[test]
    fn resized_keeps_the_world_window() {
        let b = Bounds::of(&[DVec2::new(-1.0, -2.0), DVec2::new(3.0, 2.0)]);
        let vp = Viewport::fit(b, 400, 400, 0.0);
        let half = vp.resized(200, 100);
        assert_eq!((half.width(), half.height()), (200, 100));
        assert_eq!(half.center(), vp.center());
        // the box still fits: its corners land inside the smaller image
        for p in [b.min, b.max] {
            let (x, y) = half.to_pixel(p);
            assert!((0.0..=200.0).contains(&x) && (0.0..=100.0).contains(&y));
        }
        assert_eq!(half.scale(), vp.scale() / 4.0);
    }

    #[test]
    fn overlay_is_drawn_under_the_mesh() {
        let (v, tris) = square();
        // a vertical outline through the middle of the square and beyond it
        let ov = [DVec2::new(0.5, -1.0), DVec2::new(0.5, 2.0)];
        let edges = [[0, 1]];
        let overlay = Overlay {
            vertices: &ov,
            edges: &edges,
        };
        let style = Style {
            wireframe: false,
            outline_width: 3.0,
            ..Style::default()
        };
        let vp = Viewport::fit(
            Bounds::of(&[DVec2::splat(-1.0), DVec2::splat(2.0)]),
            90,
            90,
            0.0,
        );
        let img = render_frame(&v, &tris, Some(&overlay), &vp, &style);
        let (x, y_in) = vp.to_pixel(DVec2::new(0.5, 0.5));
        let (_, y_out) = vp.to_pixel(DVec2::new(0.5, 1.5));
        assert_eq!(rgb_at(&img, x as u32, y_in as u32), style.fill);
        assert_eq!(rgb_at(&img, x as u32, y_out as u32), style.outline);
    }

    #[test]
    fn strip_and_stack_sizes_and_placement() {
        let cell = |w, h, rgb: [u8; 3]| {
            let mut p = Pixmap::new(w, h).expect("size");
            p.fill(opaque(rgb));
            p
        };
        let red = [255, 0, 0];
        let green = [0, 255, 0];
        let bg = [9, 9, 9];
        let row = strip(
            &[cell(10, 6, red), cell(10, 6, green), cell(10, 6, red)],
            4,
            bg,
        )
        .expect("strip");
        assert_eq!((row.width(), row.height()), (3 * 10 + 2 * 4, 6));
        assert_eq!(rgb_at(&row, 9, 5), red);
        assert_eq!(rgb_at(&row, 10, 0), bg);
        assert_eq!(rgb_at(&row, 14, 0), green);
        assert_eq!(rgb_at(&row, 37, 5), red);

        let narrow = cell(7, 3, green);
        let fig = stack(&[row, narrow], 2, bg).expect("stack");
        assert_eq!((fig.width(), fig.height()), (38, 6 + 2 + 3));
        assert_eq!(rgb_at(&fig, 0, 7), bg);
        assert_eq!(rgb_at(&fig, 6, 8), green);
        assert_eq!(rgb_at(&fig, 7, 8), bg);
        assert!(strip(&[], 1, bg).is_err() && stack(&[], 1, bg).is_err());
    }

    #[test]
    fn png_round_trips() {
        let (v, tris) = square();
        let vp = Viewport::fit(Bounds::of(&v), 32, 24, DEFAULT_MARGIN);
        let img = render_frame(&v, &tris, None, &vp, &Style::default());
        let png = encode_png(&img).expect("encode");
        assert_eq!(&png[1..4], b"PNG");
        let back = Pixmap::decode_png(&png).expect("decode");
        assert_eq!(back.data(), img.data());
    }
}
