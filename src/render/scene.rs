//! A run ready to draw: one [`Scene`] over the dimension, the options it is drawn with
//! ([`RenderOptions`]) and the strip layout shared by the writers and the comparison figure.
//!
//! A scene holds a trajectory, one view fixed over all its frames (chosen when the scene is
//! built, so frames, strips and GIFs of one run line up), the target placed rigidly onto the
//! last frame (drawn faintly under every frame) and, with `colour_by`, one distortion scale.
//! What differs by dimension — the view type, how it is fitted, how the placed target becomes
//! an overlay and how a frame is drawn — is the [`RenderDim`] extension of
//! [`crate::math::dim::Dim`], implemented in [`crate::render::plane`] and
//! [`crate::render::space`] (docs/ARCHITECTURE.md, "2D and 3D once"). The render layer only
//! makes pictures in memory; the write layer turns a scene into files.

use std::fmt::Debug;

use glam::DVec2;
use tiny_skia::Pixmap;

use crate::error::{Error, Result};
use crate::math::dim::{Dim, Plane};
use crate::mesh::pair::Triangle;
use crate::record::colours::ColourGroups;
use crate::record::trajectory::Trajectory;
use crate::render::distortion::{Measure, colour_bar, with_colour_bar};
use crate::render::plane::{Overlay, Style, Viewport, strip};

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

/// The per-dimension part of drawing a [`Scene`]: implemented by [`Plane`] (in
/// [`crate::render::plane`]) and [`crate::math::dim::Space`] (in [`crate::render::space`]).
pub trait RenderDim: Dim {
    /// The view fixed over a run: a [`Viewport`] in the plane, a [`crate::render::space::View`]
    /// in space.
    type View: Copy + Debug + Send + Sync;
    /// What the view is fitted for: nothing in the plane, a [`crate::render::space::Camera`]
    /// in space.
    type Camera: Copy + Debug + Send + Sync;
    /// How faces are lit: nothing in the plane, [`crate::render::space::Shading`] in space.
    type Shading: Copy + Debug + Default + Send + Sync;

    /// The view of `camera` fitted over every point of `frames` and `extra` into a
    /// `width × height` image, leaving `margin` free on each side.
    fn fit_view(
        camera: &Self::Camera,
        frames: &[&[Self::Point]],
        extra: &[Self::Point],
        width: u32,
        height: u32,
        margin: f64,
    ) -> Self::View;

    /// The 2D viewport the view draws into (its size).
    fn viewport(view: &Self::View) -> Viewport;

    /// The same view drawn at another image size.
    fn resized(view: &Self::View, width: u32, height: u32) -> Self::View;

    /// The faint overlay of the placed target in `view`: its points in the picture plane and
    /// the edges drawn between them.
    fn overlay(
        placed: &[Self::Point],
        triangles: &[Triangle],
        view: &Self::View,
    ) -> (Vec<DVec2>, Vec<[usize; 2]>);

    /// The largest finite distortion of `frames` against `target` under `measure` (one colour
    /// scale for a run).
    fn shared_max(
        frames: &[&[Self::Point]],
        target: &[Self::Point],
        triangles: &[Triangle],
        measure: Measure,
    ) -> f64;

    /// The frames of `scene` with the given indices drawn in `view`, in parallel, without
    /// colour bars.
    fn draw(scene: &Scene<'_, Self>, indices: &[usize], view: &Self::View) -> Vec<Pixmap>;

    /// The HTML viewer's panel of `scene` ([`crate::render::html`]).
    fn html_panel(scene: &Scene<'_, Self>) -> crate::render::html::Panel;
}

/// A trajectory drawn: the view shared by its frames, the placed target and its faint overlay,
/// and with `colour_by` the distortion scale (module docs).
#[derive(Clone, Debug)]
pub struct Scene<'a, D: RenderDim = Plane> {
    trajectory: &'a Trajectory<D::Point>,
    camera: D::Camera,
    shading: D::Shading,
    view: D::View,
    /// The target placed onto the last frame (with `target_outline`).
    placed_target: Option<Vec<D::Point>>,
    /// The placed target as an overlay for `view`.
    ghost: Option<(Vec<DVec2>, Vec<[usize; 2]>)>,
    options: RenderOptions,
    /// With `colour_by`: the measure and the largest distortion over all frames (one scale).
    distortion: Option<(Measure, f64)>,
    /// The triangles by their end colours, for a plane run with colours and no `colour_by`.
    colour_groups: Option<ColourGroups>,
}

impl<'a, D: RenderDim> Scene<'a, D> {
    /// Frames the whole trajectory (and the placed target) in one fixed view of `camera`, in
    /// either dimension (`&()` in the plane): what `Scene::<Plane>::new` and
    /// `Scene::<Space>::new` call, for code generic over the dimension.
    pub fn with_camera(
        trajectory: &'a Trajectory<D::Point>,
        options: &RenderOptions,
        camera: &D::Camera,
    ) -> Scene<'a, D> {
        let camera = *camera;
        let frames = trajectory.frame_vertices();
        let placed_target = match (options.target_outline, frames.last()) {
            (true, Some(last)) if trajectory.target.len() == last.len() => {
                Some(D::fit_rigid(&trajectory.target, last).apply_all(&trajectory.target))
            }
            _ => None,
        };
        let view = D::fit_view(
            &camera,
            &frames,
            placed_target.as_deref().unwrap_or(&[]),
            options.width,
            options.height,
            options.style.margin,
        );
        let distortion = options.colour_by.map(|measure| {
            let max = D::shared_max(&frames, &trajectory.target, &trajectory.triangles, measure);
            (measure, max)
        });
        let colour_groups = match (
            &trajectory.colours,
            &trajectory.key_colours,
            distortion,
            D::DIM,
        ) {
            (_, Some(keys), None, 2) => Some(ColourGroups::of_keys(&keys.colours, &keys.times)),
            (Some(colours), None, None, 2) => Some(ColourGroups::of(colours)),
            _ => None,
        };
        Scene {
            trajectory,
            camera,
            shading: D::Shading::default(),
            view,
            placed_target,
            ghost: None,
            options: *options,
            distortion,
            colour_groups,
        }
        .with_view(view)
    }

    /// The same scene drawn in another (shared) view, e.g. one fitted over several runs
    /// ([`shared_view`]).
    pub fn with_view(mut self, view: D::View) -> Scene<'a, D> {
        self.view = view;
        self.ghost = self
            .placed_target
            .as_ref()
            .map(|target| D::overlay(target, &self.trajectory.triangles, &view));
        self
    }

    /// The same scene with other lighting (and, in space, back-face tint).
    pub fn with_shading(mut self, shading: D::Shading) -> Scene<'a, D> {
        self.shading = shading;
        self
    }

    /// The view every frame is drawn in.
    pub fn view(&self) -> D::View {
        self.view
    }

    /// The camera the view was fitted for.
    pub fn camera(&self) -> D::Camera {
        self.camera
    }

    /// How faces are lit.
    pub fn shading(&self) -> &D::Shading {
        &self.shading
    }

    /// The placed target's overlay in the scene's view (with `target_outline`).
    pub fn overlay(&self) -> Option<Overlay<'_>> {
        self.ghost
            .as_ref()
            .map(|(vertices, edges)| Overlay { vertices, edges })
    }

    /// Every point the scene draws (frames and the placed target), for fitting a shared view.
    pub fn points(&self) -> Vec<D::Point> {
        let mut all: Vec<D::Point> = self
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

    /// The trajectory drawn.
    pub fn trajectory(&self) -> &'a Trajectory<D::Point> {
        self.trajectory
    }

    /// How it is drawn.
    pub fn options(&self) -> &RenderOptions {
        &self.options
    }

    /// The size (width, height) of a full frame, without a colour bar.
    pub fn size(&self) -> (u32, u32) {
        let vp = D::viewport(&self.view);
        (vp.width(), vp.height())
    }

    /// With `colour_by`: the measure and the largest distortion over all frames (one scale).
    pub fn distortion_scale(&self) -> Option<(Measure, f64)> {
        self.distortion
    }

    /// The triangles grouped by their end colours, when the frames are filled in the run's
    /// colours: a plane run whose trajectory has colours, drawn without `colour_by` (which
    /// overrides them; the space renderer ignores colours).
    pub fn colour_groups(&self) -> Option<&ColourGroups> {
        self.colour_groups.as_ref()
    }

    /// The colours the frames' fills show where nothing else is drawn over the background:
    /// every colour group's colour at every frame's time fraction, composited over the
    /// background as the renderer composites it (an opaque colour is itself), in frame
    /// order, each once. Empty without [`Scene::colour_groups`]. A GIF's palette keeps these
    /// exactly ([`crate::render::animation::PaletteBuilder::keep`]).
    pub fn fill_colours(&self) -> Vec<[u8; 3]> {
        let Some(groups) = &self.colour_groups else {
            return Vec::new();
        };
        let background = self.options.style.background;
        let mut seen = std::collections::HashSet::new();
        let mut out = Vec::new();
        for k in 0..self.frame_count() {
            for c in groups.at(self.trajectory.colour_time(k)) {
                let rgb = crate::render::plane::over_background(c, background);
                if seen.insert(rgb) {
                    out.push(rgb);
                }
            }
        }
        out
    }

    /// The frames with the given indices at `size` (width, height), in the scene's fixed view,
    /// rendered in parallel, without colour bars; an extrapolated frame (time outside [0, 1])
    /// carries its time in the top-left corner (`t=1.30`, in the wireframe's colour).
    pub fn frames_at(&self, indices: &[usize], size: (u32, u32)) -> Vec<Pixmap> {
        let view = D::resized(&self.view, size.0, size.1);
        let mut images = D::draw(self, indices, &view);
        let ink = self.options().style.stroke;
        for (image, &i) in images.iter_mut().zip(indices) {
            if let Some(frame) = self.trajectory.frames.get(i).filter(|f| f.extrapolated()) {
                let t = frame.t.unwrap_or_default();
                crate::render::label::draw_corner_tag(
                    image,
                    &crate::render::label::time_tag(t),
                    ink,
                );
            }
        }
        images
    }

    /// The number of frames in the trajectory.
    pub fn frame_count(&self) -> usize {
        self.trajectory.frames.len()
    }

    /// Every frame at full size (with the colour bar when colouring by distortion); holds
    /// them all, so prefer [`Scene::frames_range`] for long runs.
    pub fn frames(&self) -> Vec<Pixmap> {
        self.frames_range(0..self.frame_count())
    }

    /// The frames `range` at full size (with the colour bar when colouring by distortion).
    pub fn frames_range(&self, range: std::ops::Range<usize>) -> Vec<Pixmap> {
        let indices: Vec<usize> = range.collect();
        self.with_bar(self.frames_at(&indices, self.size()))
    }

    /// With distortion colouring, each image with the colour bar to its right.
    pub fn with_bar(&self, images: Vec<Pixmap>) -> Vec<Pixmap> {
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
    pub fn strip(&self) -> Result<Pixmap, String> {
        let options = self.options();
        let cells = self.frames_at(
            &strip_indices(self.frame_count(), options.strip_frames),
            options.strip_cell(),
        );
        let row = strip(&cells, STRIP_GAP, options.style.background)?;
        Ok(self.with_bar(vec![row]).remove(0))
    }
}

impl<'a> Scene<'a, Plane> {
    /// Frames the whole trajectory (and the outline) in one fixed viewport.
    pub fn new(trajectory: &'a Trajectory, options: &RenderOptions) -> Scene<'a, Plane> {
        Scene::with_camera(trajectory, options, &())
    }
}

/// One view of `camera` fitted over every point of several scenes, at `options`' frame size
/// (in the plane the camera is `()`).
pub fn shared_view<D: RenderDim>(
    scenes: &[Scene<'_, D>],
    options: &RenderOptions,
    camera: &D::Camera,
) -> D::View {
    let points: Vec<D::Point> = scenes.iter().flat_map(|s| s.points()).collect();
    D::fit_view(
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
