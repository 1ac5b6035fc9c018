//! Rasterising triangle meshes in space with tiny-skia: a [`Camera`] (azimuth, elevation,
//! orthographic or perspective), a [`View`] fitted once to a whole trajectory, flat
//! [`Shading`], and the painter's algorithm.
//!
//! **Axes.** The world is y-up (as OBJ files usually are). The camera sits on the unit vector
//! d = (cos el · sin az, sin el, cos el · cos az) from the centre of the scene and looks back
//! along −d; "right" is r = (cos az, 0, −sin az) and "up" is u = d × r. So `--view 0,0` looks
//! down −z with x right and y up (a mesh in the xy-plane appears as the 2D renderer draws
//! it), a positive azimuth walks the camera round towards +x, a positive elevation raises it.
//! Camera coordinates of a point p are (x, y, z) = (r·(p − c), u·(p − c), d·(p − c)), z
//! growing towards the viewer.
//!
//! **Projection.** Orthographic by default: the picture plane holds (x, y). With
//! [`Projection::Perspective`] the eye is at distance D = R / sin(fov / 2) from the centre c,
//! R the radius of the sphere about c that holds every point of the run, so that sphere just
//! fills the field of view; a point is drawn at (x, y) · D / (D − z) (unchanged in the plane
//! through c, smaller behind it). Either way the projected points of every frame (and the
//! target) are then fitted into the image once ([`View::fit`], via the 2D
//! [`Viewport::fit`]), so the camera and the scale stay fixed over the run.
//!
//! **Drawing.** Faces are sorted back to front by the depth of their centroid (camera z for
//! orthographic, distance from the eye for perspective), ties broken by face index, and
//! filled in that order, each anti-aliased and grown by half a pixel on every side (mitred),
//! which covers the anti-aliasing seams between faces as a 1 px stroke in the face's own
//! colour would, in one fill (the silhouette grows by half a pixel), then, with
//! `style.wireframe`, stroked with the wireframe, so hidden edges stay hidden. A face is
//! *front-facing* when its corners run counter-clockwise in the picture plane (its normal
//! (p₁ − p₀) × (p₂ − p₀) points at the viewer). Faces are filled with flat Lambert shading
//! from a light fixed relative to the camera: colour = base · (a + (1 − a) · max(0, n·l)),
//! with n the unit normal of the side that faces the viewer (both sides are lit: a morph may
//! show a face's back) and `a` the ambient share; the base colour is `style.fill` for front
//! faces and [`Shading::back_fill`] for back faces, so the inside of an open mesh reads as
//! such. An optional [`Overlay`] (in picture-plane coordinates, e.g. the target's silhouette
//! from [`silhouette_edges`]) is drawn first, under the mesh, as in 2D.

use std::fmt;

use glam::{DVec2, DVec3};
use rayon::prelude::*;
use tiny_skia::{FillRule, LineCap, LineJoin, Paint, PathBuilder, Pixmap, Stroke, Transform};

use crate::error::{Error, Result};
use crate::math::dim::Space;
use crate::mesh::pair::Triangle;
use crate::record::trajectory::Trajectory;
use crate::render::distortion::{MIN_MAX, Measure, colour};
use crate::render::plane::{Overlay, Style, Viewport, background_and_overlay, opaque, project};
use crate::render::scene::{RenderDim, RenderOptions, Scene};

/// Default camera azimuth in degrees (about the y axis, from +z towards +x).
pub const DEFAULT_AZIMUTH: f64 = 30.0;
/// Default camera elevation in degrees (above the xz-plane).
pub const DEFAULT_ELEVATION: f64 = 20.0;
/// Default full field of view of [`Projection::Perspective`] in degrees.
pub const DEFAULT_FOV: f64 = 35.0;
/// The widest field of view accepted, in degrees.
pub const MAX_FOV: f64 = 170.0;
/// Default colour of back faces: a light lavender, a slightly different tint from the default
/// (front) fill.
pub const DEFAULT_BACK_FILL: [u8; 3] = [206, 188, 226];
/// Default share of a face's colour that does not depend on the light (0..=1).
pub const DEFAULT_AMBIENT: f64 = 0.35;
/// Default direction towards the light in camera coordinates (x right, y up, z towards the
/// viewer): from above left, in front. Normalised when used.
pub const DEFAULT_LIGHT: [f64; 3] = [-0.35, 0.55, 1.0];

/// How far each face is grown outward on screen, in pixels, to close the anti-aliasing seams
/// between faces (the same cover as a 1 px stroke in the face's own colour, in one fill).
pub(crate) const SEAM_GROWTH: f32 = 0.5;
/// The most a corner moves when a face is grown, in multiples of [`SEAM_GROWTH`] (sharp
/// corners are moved less than their miter would ask).
pub(crate) const MAX_MITER: f32 = 4.0;

/// How points in space are flattened onto the picture plane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Projection {
    /// Parallel projection along the view direction (sizes do not depend on depth).
    Orthographic,
    /// A pinhole camera whose view cone of full angle `fov_degrees` just holds the run's
    /// bounding sphere (see the module docs); nearer parts look larger.
    Perspective {
        /// Full field of view in degrees, in (0, [`MAX_FOV`]].
        fov_degrees: f64,
    },
}

/// Where the camera looks from and how it projects.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Degrees about the y axis, from +z towards +x (any finite value).
    pub azimuth: f64,
    /// Degrees above the xz-plane, in −90..=90.
    pub elevation: f64,
    /// Orthographic or perspective.
    pub projection: Projection,
}

impl Default for Camera {
    fn default() -> Self {
        Camera {
            azimuth: DEFAULT_AZIMUTH,
            elevation: DEFAULT_ELEVATION,
            projection: Projection::Orthographic,
        }
    }
}

impl fmt::Display for Camera {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{},{}", self.azimuth, self.elevation)?;
        if let Projection::Perspective { fov_degrees } = self.projection {
            write!(f, " perspective {fov_degrees}°")?;
        }
        Ok(())
    }
}

/// Parses `--view AZ,EL` (degrees, e.g. `30,20`); the values are checked by
/// [`Camera::validate`].
pub fn parse_view(s: &str) -> std::result::Result<(f64, f64), String> {
    let (a, e) = s
        .split_once(',')
        .ok_or_else(|| format!("'{s}' is not AZIMUTH,ELEVATION in degrees (e.g. 30,20)"))?;
    let number = |v: &str| {
        v.trim()
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| format!("'{s}': '{v}' is not a finite number of degrees"))
    };
    Ok((number(a)?, number(e)?))
}

impl Camera {
    /// An orthographic camera at `azimuth`, `elevation` degrees.
    pub fn new(azimuth: f64, elevation: f64) -> Camera {
        Camera {
            azimuth,
            elevation,
            projection: Projection::Orthographic,
        }
    }

    /// The same camera with a perspective projection of full field of view `fov_degrees`.
    pub fn perspective(self, fov_degrees: f64) -> Camera {
        Camera {
            projection: Projection::Perspective { fov_degrees },
            ..self
        }
    }

    /// Checks the values; errors name the option field (`azimuth`, `elevation`,
    /// `projection.fov_degrees`).
    pub fn validate(&self) -> Result<()> {
        if !self.azimuth.is_finite() || !(-90.0..=90.0).contains(&self.elevation) {
            return Err(Error::option(
                if self.azimuth.is_finite() {
                    "elevation"
                } else {
                    "azimuth"
                },
                format!(
                    "{},{}: the azimuth must be finite and the elevation in -90..=90 degrees",
                    self.azimuth, self.elevation
                ),
            ));
        }
        if let Projection::Perspective { fov_degrees } = self.projection
            && !(fov_degrees > 0.0 && fov_degrees <= MAX_FOV)
        {
            return Err(Error::option(
                "projection.fov_degrees",
                format!("{fov_degrees} is not in (0, {MAX_FOV}] degrees"),
            ));
        }
        Ok(())
    }

    /// The camera's right, up and towards-the-viewer unit vectors (r, u, d), a right-handed
    /// orthonormal basis.
    pub fn basis(&self) -> (DVec3, DVec3, DVec3) {
        let (az, el) = (self.azimuth.to_radians(), self.elevation.to_radians());
        let d = DVec3::new(el.cos() * az.sin(), el.sin(), el.cos() * az.cos());
        let r = DVec3::new(az.cos(), 0.0, -az.sin());
        (r, d.cross(r), d)
    }
}

/// How faces are lit and tinted (beyond the [`Style`]'s colours).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shading {
    /// Base colour of faces seen from the back.
    pub back_fill: [u8; 3],
    /// Share of the colour that does not depend on the light, in 0..=1.
    pub ambient: f64,
    /// Direction towards the light in camera coordinates (need not be unit length).
    pub light: DVec3,
}

impl Default for Shading {
    fn default() -> Self {
        Shading {
            back_fill: DEFAULT_BACK_FILL,
            ambient: DEFAULT_AMBIENT,
            light: DVec3::from_array(DEFAULT_LIGHT),
        }
    }
}

impl Shading {
    /// The brightness factor a + (1 − a) · max(0, n·l) for a visible-side unit normal `n` and
    /// unit light `l` (both in the same coordinates); a is clamped to 0..=1.
    pub fn brightness(&self, n: DVec3, l: DVec3) -> f64 {
        let a = if self.ambient.is_finite() {
            self.ambient.clamp(0.0, 1.0)
        } else {
            DEFAULT_AMBIENT
        };
        a + (1.0 - a) * n.dot(l).max(0.0)
    }
}

/// `rgb` scaled by `factor` (clamped to 0..=1), rounded.
fn scaled(rgb: [u8; 3], factor: f64) -> [u8; 3] {
    let f = if factor.is_finite() {
        factor.clamp(0.0, 1.0)
    } else {
        0.0
    };
    rgb.map(|c| (f64::from(c) * f).round() as u8)
}

/// A camera fixed over a run: its basis, the centre it looks at, the eye distance (for
/// perspective) and the 2D viewport the projected points are fitted into.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct View {
    right: DVec3,
    up: DVec3,
    towards: DVec3,
    centre: DVec3,
    /// Distance D of the eye from the centre (perspective only).
    eye_distance: Option<f64>,
    viewport: Viewport,
}

impl View {
    /// Fits the camera to every point of `frames` and `extra` (e.g. the target): it looks at
    /// the centre of their bounding box, and their projections fill a `width × height` image
    /// leaving `margin` free on each side ([`Viewport::fit`]). Non-finite points are ignored;
    /// without any finite point the view looks at the origin.
    pub fn fit(
        camera: &Camera,
        frames: &[&[DVec3]],
        extra: &[DVec3],
        width: u32,
        height: u32,
        margin: f64,
    ) -> View {
        let finite = || {
            frames
                .iter()
                .flat_map(|f| f.iter())
                .chain(extra)
                .copied()
                .filter(|p| p.is_finite())
        };
        let (lo, hi) = finite().fold(
            (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
            |(lo, hi), p| (lo.min(p), hi.max(p)),
        );
        let centre = if lo.x <= hi.x {
            0.5 * (lo + hi)
        } else {
            DVec3::ZERO
        };
        let centre = if centre.is_finite() {
            centre
        } else {
            DVec3::ZERO
        };
        let radius = finite().map(|p| (p - centre).length()).fold(0.0, f64::max);
        let radius = if radius.is_finite() && radius > 0.0 {
            radius
        } else {
            1.0
        };
        let eye_distance = match camera.projection {
            Projection::Orthographic => None,
            Projection::Perspective { fov_degrees } => {
                let half = (0.5 * fov_degrees.clamp(1e-3, MAX_FOV)).to_radians();
                Some(radius / half.sin())
            }
        };
        let (right, up, towards) = camera.basis();
        let mut view = View {
            right,
            up,
            towards,
            centre,
            eye_distance,
            viewport: Viewport::fit(crate::math::geometry::Bounds::EMPTY, width, height, margin),
        };
        let plane: Vec<DVec2> = finite().filter_map(|p| view.to_plane(p)).collect();
        view.viewport = Viewport::for_frames(&[&plane], &[], width, height, margin);
        view
    }

    /// The same view (camera, centre and world window) on an image of another size.
    pub fn resized(&self, width: u32, height: u32) -> View {
        View {
            viewport: self.viewport.resized(width, height),
            ..*self
        }
    }

    /// The 2D viewport the picture plane is drawn through.
    pub fn viewport(&self) -> Viewport {
        self.viewport
    }

    /// The point the camera looks at.
    pub fn centre(&self) -> DVec3 {
        self.centre
    }

    /// The camera's right, up and towards-the-viewer unit vectors.
    pub fn basis(&self) -> (DVec3, DVec3, DVec3) {
        (self.right, self.up, self.towards)
    }

    /// Camera coordinates (x right, y up, z towards the viewer) of `p`, relative to the centre.
    pub fn to_camera(&self, p: DVec3) -> DVec3 {
        let q = p - self.centre;
        DVec3::new(self.right.dot(q), self.up.dot(q), self.towards.dot(q))
    }

    /// The picture-plane position (y up) of `p`; `None` when it is not finite or (perspective)
    /// not in front of the eye.
    pub fn to_plane(&self, p: DVec3) -> Option<DVec2> {
        let c = self.to_camera(p);
        let flat = match self.eye_distance {
            None => c.truncate(),
            Some(d) => {
                let ahead = d - c.z;
                if ahead.partial_cmp(&(1e-9 * d)) != Some(std::cmp::Ordering::Greater) {
                    return None;
                }
                c.truncate() * (d / ahead)
            }
        };
        flat.is_finite().then_some(flat)
    }

    /// The pixel position (x right, y down) of `p`, or `None` as for [`View::to_plane`].
    pub fn to_pixel(&self, p: DVec3) -> Option<(f32, f32)> {
        self.to_plane(p).map(|q| self.viewport.to_pixel(q))
    }

    /// How near `p` is to the viewer (larger is nearer): camera z, or minus the distance from
    /// the eye for perspective.
    fn nearness(&self, p: DVec3) -> f64 {
        match self.eye_distance {
            None => self.to_camera(p).z,
            Some(d) => -(self.centre + self.towards * d - p).length(),
        }
    }

    /// The unit vector towards the light, in world coordinates, for a light given in camera
    /// coordinates.
    fn light_in_world(&self, light: DVec3) -> DVec3 {
        (self.right * light.x + self.up * light.y + self.towards * light.z).normalize_or_zero()
    }
}

/// Twice the signed area of the picture-plane triangle a, b, c (positive counter-clockwise,
/// y up).
fn plane_area2(a: DVec2, b: DVec2, c: DVec2) -> f64 {
    (b - a).perp_dot(c - a)
}

/// The edges of `triangles` that outline the mesh `vertices` as seen through `view`: edges of
/// one face only (the boundary of an open mesh) and edges between a front-facing and a
/// back-facing (or edge-on) face; `[min, max]`, sorted. Faces with an undrawable corner count
/// as not front-facing.
pub fn silhouette_edges(
    vertices: &[DVec3],
    triangles: &[Triangle],
    view: &View,
) -> Vec<[usize; 2]> {
    let plane: Vec<Option<DVec2>> = vertices.iter().map(|&p| view.to_plane(p)).collect();
    let front = |t: &Triangle| -> bool {
        let p = t.map(|i| plane.get(i).copied().flatten());
        match p {
            [Some(a), Some(b), Some(c)] => plane_area2(a, b, c) > 0.0,
            _ => false,
        }
    };
    let mut sides: Vec<([usize; 2], bool)> = triangles
        .iter()
        .flat_map(|t| {
            let f = front(t);
            [[t[0], t[1]], [t[1], t[2]], [t[2], t[0]]].map(|[a, b]| ([a.min(b), a.max(b)], f))
        })
        .collect();
    sides.sort_unstable();
    sides
        .chunk_by(|a, b| a.0 == b.0)
        .filter(|run| run.len() == 1 || run.iter().any(|s| s.1) != run.iter().all(|s| s.1))
        .map(|run| run[0].0)
        .collect()
}

/// The picture-plane positions of `vertices` (NaN where undrawable), for an [`Overlay`].
pub fn plane_points(vertices: &[DVec3], view: &View) -> Vec<DVec2> {
    vertices
        .iter()
        .map(|&p| view.to_plane(p).unwrap_or(DVec2::NAN))
        .collect()
}

/// The triangle's corners moved outward so that each edge moves `by` pixels along its normal
/// (a mitred offset; a corner moves at most [`MAX_MITER`] · `by`).
fn grown(corners: [(f32, f32); 3], by: f32) -> [(f32, f32); 3] {
    let p = corners.map(|(x, y)| DVec2::new(f64::from(x), f64::from(y)));
    let centre = (p[0] + p[1] + p[2]) / 3.0;
    // outward unit normal of edge i (from p[i] to p[i + 1])
    let normal = |i: usize| {
        let n = (p[(i + 1) % 3] - p[i]).perp().normalize_or_zero();
        if n.dot(p[i] - centre) < 0.0 { -n } else { n }
    };
    let n = [normal(0), normal(1), normal(2)];
    let by = f64::from(by);
    let limit = f64::from(MAX_MITER) * by;
    std::array::from_fn(|i| {
        let (a, b) = (n[(i + 2) % 3], n[i]); // the edges into and out of corner i
        let mut shift = (a + b) * (by / (1.0 + a.dot(b)).max(1e-6));
        if shift.length().is_nan() || shift.length() > limit {
            shift = shift.normalize_or_zero() * limit;
        }
        let q = p[i] + shift;
        (q.x as f32, q.y as f32)
    })
}

/// One mesh face ready to draw: its index in the mesh, its corners in pixels and its colour
/// (the HTML viewer, `crate::render::html`, embeds the index and the colour).
pub(crate) struct Face {
    pub(crate) index: usize,
    pub(crate) corners: [(f32, f32); 3],
    pub(crate) rgb: [u8; 3],
}

/// The drawable faces of one frame, back to front, shaded.
pub(crate) fn shaded_faces(
    vertices: &[DVec3],
    triangles: &[Triangle],
    face_colours: Option<&[[u8; 3]]>,
    view: &View,
    style: &Style,
    shading: &Shading,
) -> Vec<Face> {
    let plane = plane_points(vertices, view);
    let pixels = project(&plane, &view.viewport);
    let light = view.light_in_world(shading.light);
    let mut faces: Vec<(f64, usize, Face)> = triangles
        .iter()
        .enumerate()
        .filter_map(|(k, t)| {
            let corners = [
                pixels.get(t[0]).copied().flatten()?,
                pixels.get(t[1]).copied().flatten()?,
                pixels.get(t[2]).copied().flatten()?,
            ];
            let [a, b, c] = t.map(|i| vertices[i]);
            let [pa, pb, pc] = t.map(|i| plane[i]);
            let area = plane_area2(pa, pb, pc);
            let normal = (b - a).cross(c - a).normalize_or_zero();
            if area == 0.0 || !area.is_finite() || normal == DVec3::ZERO {
                return None; // edge-on or degenerate: covers nothing
            }
            let front = area > 0.0;
            let visible = if front { normal } else { -normal };
            let base = match face_colours {
                Some(colours) => colours.get(k).copied().unwrap_or(style.fill),
                None if front => style.fill,
                None => shading.back_fill,
            };
            let rgb = scaled(base, shading.brightness(visible, light));
            let depth = view.nearness((a + b + c) / 3.0);
            Some((
                depth,
                k,
                Face {
                    index: k,
                    corners,
                    rgb,
                },
            ))
        })
        .collect();
    // Far (small nearness) first; ties by face index, so the order is total and deterministic.
    faces.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
    faces.into_iter().map(|(_, _, f)| f).collect()
}

/// Renders one frame of a mesh in space: background, overlay (picture-plane coordinates),
/// then every face back to front, shaded (module docs), each followed by its wireframe if
/// `style.wireframe`. `face_colours`, when given, replaces the front and back base colours
/// face by face (e.g. a distortion ramp). Faces with a non-finite or undrawable corner, and
/// degenerate or edge-on faces, are skipped.
pub fn render_frame(
    vertices: &[DVec3],
    triangles: &[Triangle],
    face_colours: Option<&[[u8; 3]]>,
    overlay: Option<&Overlay>,
    view: &View,
    style: &Style,
    shading: &Shading,
) -> Pixmap {
    let mut pixmap = background_and_overlay(overlay, &view.viewport, style);
    let faces = shaded_faces(vertices, triangles, face_colours, view, style, shading);
    let wire_width = style.stroke_width;
    let wire = (style.wireframe && wire_width > 0.0 && wire_width.is_finite()).then(|| Stroke {
        width: wire_width,
        line_cap: LineCap::Round,
        line_join: LineJoin::Round,
        ..Stroke::default()
    });
    let mut wire_paint = Paint::default();
    wire_paint.set_color(opaque(style.stroke));
    let mut paint = Paint::default();
    let mut pb = PathBuilder::new();
    let id = Transform::identity();
    let triangle = |pb: &mut PathBuilder, [a, b, c]: [(f32, f32); 3]| {
        pb.move_to(a.0, a.1);
        pb.line_to(b.0, b.1);
        pb.line_to(c.0, c.1);
        pb.close();
        std::mem::take(pb).finish()
    };
    for face in &faces {
        if let Some(path) = triangle(&mut pb, grown(face.corners, SEAM_GROWTH)) {
            paint.set_color(opaque(face.rgb));
            pixmap.fill_path(&path, &paint, FillRule::Winding, id, None);
            pb = path.clear();
        }
        if let Some(wire) = &wire
            && let Some(path) = triangle(&mut pb, face.corners)
        {
            pixmap.stroke_path(&path, &wire_paint, wire, id, None);
            pb = path.clear();
        }
    }
    pixmap
}

/// Renders every frame (same triangles, colours, overlay and view) in parallel; the result is
/// in input order. `face_colours`, when given, holds one colour list per frame.
pub fn render_frames(
    frames: &[&[DVec3]],
    triangles: &[Triangle],
    face_colours: Option<&[Vec<[u8; 3]>]>,
    overlay: Option<&Overlay>,
    view: &View,
    style: &Style,
    shading: &Shading,
) -> Vec<Pixmap> {
    frames
        .par_iter()
        .enumerate()
        .map(|(i, vertices)| {
            let colours = face_colours.and_then(|c| c.get(i)).map(Vec::as_slice);
            render_frame(vertices, triangles, colours, overlay, view, style, shading)
        })
        .collect()
}

/// Corners of a space triangle in its own plane: p₀ at the origin, p₁ on the +x axis, p₂
/// above it (so counter-clockwise); NaN when the triangle is degenerate or not finite.
fn in_plane(p: [DVec3; 3]) -> [DVec2; 3] {
    let (e1, e2) = (p[1] - p[0], p[2] - p[0]);
    let n = e1.cross(e2);
    let len = e1.length();
    if !(n.length_squared() > 0.0 && len > 0.0 && n.is_finite()) {
        return [DVec2::NAN; 3];
    }
    let x = e1 / len;
    let y = n.normalize().cross(x);
    [
        DVec2::ZERO,
        DVec2::new(len, 0.0),
        DVec2::new(e2.dot(x), e2.dot(y)),
    ]
}

/// The per-face distortion of a frame in space relative to the target, under the 2D
/// [`Measure`]s of [`crate::render::distortion`] applied to each face's map in its own plane: both
/// faces are laid flat (`in_plane`), counter-clockwise, and M = E_Q E_V⁻¹ is the 2×2 map
/// between them (its stretch and area ratio do not depend on how each face was laid flat).
/// A face in space has no orientation of its own, so nothing counts as flipped; degenerate
/// faces and faces with an out-of-range or non-finite corner get `+∞` (undefined).
pub fn distortion(
    frame: &[DVec3],
    target: &[DVec3],
    triangles: &[Triangle],
    measure: Measure,
) -> Vec<f64> {
    let flat = |points: &[DVec3]| -> Vec<DVec2> {
        triangles
            .iter()
            .flat_map(
                |t| match [points.get(t[0]), points.get(t[1]), points.get(t[2])] {
                    [Some(&a), Some(&b), Some(&c)] => in_plane([a, b, c]),
                    _ => [DVec2::NAN; 3],
                },
            )
            .collect()
    };
    let faces: Vec<Triangle> = (0..triangles.len())
        .map(|k| [3 * k, 3 * k + 1, 3 * k + 2])
        .collect();
    crate::render::distortion::distortion(&flat(frame), &flat(target), &faces, measure)
}

/// The largest finite [`distortion`] over all frames (one colour scale for a run), at least
/// [`MIN_MAX`].
pub fn shared_max(
    frames: &[&[DVec3]],
    target: &[DVec3],
    triangles: &[Triangle],
    measure: Measure,
) -> f64 {
    frames
        .par_iter()
        .map(|f| {
            distortion(f, target, triangles, measure)
                .into_iter()
                .filter(|d| d.is_finite())
                .fold(MIN_MAX, f64::max)
        })
        .reduce(|| MIN_MAX, f64::max)
}

impl RenderDim for Space {
    fn html_panel(scene: &Scene<'_, Space>) -> crate::render::html::Panel {
        crate::render::html::space_panel(scene)
    }

    type View = View;
    type Camera = Camera;
    type Shading = Shading;

    fn fit_view(
        camera: &Camera,
        frames: &[&[DVec3]],
        extra: &[DVec3],
        width: u32,
        height: u32,
        margin: f64,
    ) -> View {
        View::fit(camera, frames, extra, width, height, margin)
    }

    fn viewport(view: &View) -> Viewport {
        view.viewport()
    }

    fn resized(view: &View, width: u32, height: u32) -> View {
        view.resized(width, height)
    }

    /// The placed target's silhouette as the camera sees it ([`silhouette_edges`], boundary
    /// edges included), in picture-plane coordinates.
    fn overlay(
        placed: &[DVec3],
        triangles: &[Triangle],
        view: &View,
    ) -> (Vec<DVec2>, Vec<[usize; 2]>) {
        let edges = silhouette_edges(placed, triangles, view);
        (plane_points(placed, view), edges)
    }

    fn shared_max(
        frames: &[&[DVec3]],
        target: &[DVec3],
        triangles: &[Triangle],
        measure: Measure,
    ) -> f64 {
        shared_max(frames, target, triangles, measure)
    }

    /// Each frame shaded ([`render_frame`]); with `colour_by`, each face filled by its in-plane
    /// distortion against the target ([`distortion`]), shaded like the plain fill.
    fn draw(scene: &Scene<'_, Space>, indices: &[usize], view: &View) -> Vec<Pixmap> {
        let t = scene.trajectory();
        let overlay = scene.overlay();
        let distortion_scale = scene.distortion_scale();
        indices
            .par_iter()
            .map(|&i| {
                let v = &t.frames[i].vertices;
                let colours: Option<Vec<[u8; 3]>> = distortion_scale.map(|(measure, max)| {
                    distortion(v, &t.target, &t.triangles, measure)
                        .into_iter()
                        .map(|d| colour(d, max))
                        .collect()
                });
                render_frame(
                    v,
                    &t.triangles,
                    colours.as_deref(),
                    overlay.as_ref(),
                    view,
                    &scene.options().style,
                    scene.shading(),
                )
            })
            .collect()
    }
}

impl<'a> Scene<'a, Space> {
    /// Frames the whole trajectory (and the target placed rigidly onto the last frame, with
    /// `target_outline`) in one fixed view of `camera` (check it first with
    /// [`Camera::validate`]); the target's silhouette is drawn faintly under every frame, so it
    /// shows only where the target sticks out of the current frame.
    pub fn new(
        trajectory: &'a Trajectory<DVec3>,
        options: &RenderOptions,
        camera: &Camera,
    ) -> Scene<'a, Space> {
        Scene::with_camera(trajectory, options, camera)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DQuat;

    fn rgb_at(p: &Pixmap, x: u32, y: u32) -> [u8; 3] {
        let c = p.pixel(x, y).expect("inside").demultiply();
        [c.red(), c.green(), c.blue()]
    }

    /// Flat light straight from the viewer, no ambient: brightness = n·d of the visible side.
    fn head_light() -> Shading {
        Shading {
            ambient: 0.0,
            light: DVec3::Z,
            ..Shading::default()
        }
    }

    fn plain_style(fill: [u8; 3]) -> Style {
        Style {
            background: [255, 255, 255],
            fill,
            wireframe: false,
            margin: 0.0,
            ..Style::default()
        }
    }

    /// A large triangle in the plane z = `z`, counter-clockwise seen from +z.
    fn tri_at(z: f64, shift: f64) -> [DVec3; 3] {
        [
            DVec3::new(-1.0 + shift, -1.0, z),
            DVec3::new(1.0 + shift, -1.0, z),
            DVec3::new(shift, 1.0, z),
        ]
    }

    #[test]
    fn basis_is_right_handed_and_front_view_is_the_plane() {
        for (az, el) in [(0.0, 0.0), (30.0, 20.0), (-140.0, 85.0), (10.0, 90.0)] {
            let (r, u, d) = Camera::new(az, el).basis();
            for v in [r, u, d] {
                assert!((v.length() - 1.0).abs() < 1e-12);
            }
            assert!(r.dot(u).abs() < 1e-12 && r.dot(d).abs() < 1e-12);
            assert!((r.cross(u) - d).length() < 1e-12);
        }
        let (r, u, d) = Camera::new(0.0, 0.0).basis();
        assert!((r - DVec3::X).length() < 1e-15);
        assert!((u - DVec3::Y).length() < 1e-15);
        assert!((d - DVec3::Z).length() < 1e-15);
        // raising the camera looks down: d gains +y
        assert!(Camera::new(0.0, 30.0).basis().2.y > 0.0);
        // a positive azimuth moves the camera towards +x
        assert!(Camera::new(30.0, 0.0).basis().2.x > 0.0);
    }

    #[test]
    fn flat_mesh_front_on_matches_the_2d_viewport() {
        let v = [
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(4.0, 0.0, 0.0),
            DVec3::new(1.0, 2.0, 0.0),
        ];
        let view = View::fit(&Camera::new(0.0, 0.0), &[&v], &[], 200, 100, 0.1);
        let flat: Vec<DVec2> = v.iter().map(|p| p.truncate()).collect();
        let vp = Viewport::for_frames(&[&flat], &[], 200, 100, 0.1);
        for (p, q) in v.iter().zip(&flat) {
            let (a, b) = (view.to_pixel(*p).expect("drawable"), vp.to_pixel(*q));
            assert!((a.0 - b.0).abs() < 1e-3 && (a.1 - b.1).abs() < 1e-3);
        }
    }

    #[test]
    fn near_face_hides_the_far_one_in_any_order() {
        // Two overlapping triangles facing the camera; the near one is shifted right a little.
        let far = tri_at(-1.0, 0.0);
        let near = tri_at(1.0, 0.6);
        let v: Vec<DVec3> = far.iter().chain(&near).copied().collect();
        let tris_a = [[0, 1, 2], [3, 4, 5]];
        let tris_b = [[3, 4, 5], [0, 1, 2]];
        let style = plain_style([200, 200, 200]);
        let near_colour = [255, 0, 0];
        let far_colour = [0, 0, 255];
        for camera in [
            Camera::new(0.0, 0.0),
            Camera::new(0.0, 0.0).perspective(40.0),
        ] {
            let view = View::fit(&camera, &[&v], &[], 120, 120, 0.05);
            let probe = DVec3::new(0.3, -0.5, 1.0); // inside both
            let (x, y) = view.to_pixel(probe).expect("drawable");
            for (tris, colours) in [
                (tris_a, [far_colour, near_colour]),
                (tris_b, [near_colour, far_colour]),
            ] {
                let img = render_frame(
                    &v,
                    &tris,
                    Some(&colours),
                    None,
                    &view,
                    &style,
                    &head_light(),
                );
                assert_eq!(rgb_at(&img, x as u32, y as u32), near_colour, "{camera:?}");
                // where only the far face is, the far colour shows
                let (fx, fy) = view
                    .to_pixel(DVec3::new(-0.85, -0.9, -1.0))
                    .expect("drawable");
                assert_eq!(rgb_at(&img, fx as u32, fy as u32), far_colour);
            }
        }
    }

    #[test]
    fn facing_the_light_is_brighter_than_grazing() {
        // Light from the viewer; one face faces the camera, the other is turned 80° about y.
        let turn = DQuat::from_rotation_y(80f64.to_radians());
        let facing = tri_at(0.0, -1.5);
        let grazing = tri_at(0.0, 0.0).map(|p| turn * p + DVec3::new(1.5, 0.0, 0.0));
        let v: Vec<DVec3> = facing.iter().chain(&grazing).copied().collect();
        let tris = [[0, 1, 2], [3, 4, 5]];
        let fill = [200, 160, 120];
        let style = plain_style(fill);
        let shading = Shading {
            ambient: 0.2,
            light: DVec3::Z,
            ..Shading::default()
        };
        let view = View::fit(&Camera::new(0.0, 0.0), &[&v], &[], 200, 100, 0.05);
        let img = render_frame(&v, &tris, None, None, &view, &style, &shading);
        let centre = |t: &[DVec3; 3]| {
            let (x, y) = view.to_pixel((t[0] + t[1] + t[2]) / 3.0).expect("drawable");
            rgb_at(&img, x as u32, y as u32)
        };
        let (lit, dim) = (centre(&facing), centre(&grazing));
        // closed forms: 0.2 + 0.8·cos 0 = 1 and 0.2 + 0.8·cos 80°
        let expect = |k: f64| fill.map(|c| (f64::from(c) * k).round() as u8);
        assert_eq!(lit, expect(1.0));
        let k = 0.2 + 0.8 * 80f64.to_radians().cos();
        for ch in 0..3 {
            assert!(lit[ch] > dim[ch]);
            assert!(
                i32::from(dim[ch]).abs_diff(i32::from(expect(k)[ch])) <= 1,
                "{dim:?}"
            );
        }
    }

    #[test]
    fn back_faces_get_their_own_tint_and_are_lit() {
        let front = tri_at(0.0, 0.0);
        let back = [front[0], front[2], front[1]]; // the same face wound the other way
        let style = plain_style([100, 150, 200]);
        let shading = head_light();
        let view = View::fit(&Camera::new(0.0, 0.0), &[&front], &[], 60, 60, 0.05);
        let (x, y) = view.to_pixel(DVec3::new(0.0, -0.3, 0.0)).expect("drawable");
        let f = render_frame(&front, &[[0, 1, 2]], None, None, &view, &style, &shading);
        let b = render_frame(&back, &[[0, 1, 2]], None, None, &view, &style, &shading);
        assert_eq!(rgb_at(&f, x as u32, y as u32), style.fill);
        // seen from behind, fully lit (the visible side faces the light)
        assert_eq!(rgb_at(&b, x as u32, y as u32), shading.back_fill);
    }

    #[test]
    fn rendering_is_stable_and_the_view_fixed() {
        // A tetrahedron; frame 1 moves one vertex, frame 2 equals frame 0.
        let a = vec![
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(0.0, 1.0, 0.0),
            DVec3::new(0.0, 0.0, 1.0),
        ];
        let mut b = a.clone();
        b[3] = DVec3::new(0.5, 0.5, 2.0);
        let tris = [[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]];
        let frames: [&[DVec3]; 3] = [&a, &b, &a];
        let view = View::fit(&Camera::default(), &frames, &[], 96, 80, 0.05);
        let style = Style::default();
        let shading = Shading::default();
        let imgs = render_frames(&frames, &tris, None, None, &view, &style, &shading);
        assert_eq!(imgs[0].data(), imgs[2].data());
        assert_ne!(imgs[0].data(), imgs[1].data());
        let again = render_frame(&a, &tris, None, None, &view, &style, &shading);
        assert_eq!(again.data(), imgs[0].data());
        // non-blank: some pixels differ from the background
        let bg = style.background;
        let ink = (0..80)
            .flat_map(|y| (0..96).map(move |x| (x, y)))
            .filter(|&(x, y)| rgb_at(&imgs[0], x, y) != bg)
            .count();
        assert!(ink > 200, "{ink} inked pixels");
        // every point of every frame lands inside the image
        for f in frames {
            for &p in f {
                let (x, y) = view.to_pixel(p).expect("drawable");
                assert!((0.0..=96.0).contains(&x) && (0.0..=80.0).contains(&y));
            }
        }
    }

    #[test]
    fn silhouette_of_a_tetrahedron_and_an_open_face() {
        let v = [
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(0.0, 1.0, 0.0),
            DVec3::new(0.0, 0.0, 1.0),
        ];
        // outward-wound tetrahedron seen along the diagonal: the slanted face is the only front one
        let tris = [[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]];
        let camera = Camera::new(45.0, 35.264_389_682_754_654);
        let view = View::fit(&camera, &[&v], &[], 64, 64, 0.05);
        let s = silhouette_edges(&v, &tris, &view);
        assert_eq!(s, vec![[1, 2], [1, 3], [2, 3]]);
        // one open triangle: its three edges are the boundary
        assert_eq!(
            silhouette_edges(&v, &[[0, 1, 2]], &view),
            vec![[0, 1], [0, 2], [1, 2]]
        );
    }

    #[test]
    fn in_plane_distortion_matches_closed_forms() {
        let target = [DVec3::ZERO, DVec3::X, DVec3::Y];
        // rotated rigidly in space: no stretch, no area change
        let r = DQuat::from_axis_angle(DVec3::new(1.0, 2.0, 3.0).normalize(), 2.0);
        let moved: Vec<DVec3> = target.iter().map(|&p| r * p + DVec3::ONE).collect();
        let tris = [[0, 1, 2]];
        for m in [Measure::Stretch, Measure::AreaRatio] {
            assert!(distortion(&moved, &target, &tris, m)[0] < 1e-12);
        }
        // stretched ×2 along x in its plane, then rotated: area ratio ln 2, and the stretch of
        // M = diag(1/2, 1) is ‖diag(−1/2, 0)‖ = 1/2
        let wide: Vec<DVec3> = [DVec3::ZERO, 2.0 * DVec3::X, DVec3::Y]
            .iter()
            .map(|&p| r * p)
            .collect();
        let area = distortion(&wide, &target, &tris, Measure::AreaRatio)[0];
        assert!((area - 2f64.ln()).abs() < 1e-12);
        let stretch = distortion(&wide, &target, &tris, Measure::Stretch)[0];
        assert!((stretch - 0.5).abs() < 1e-12, "{stretch}");
        // a mirrored face is not flipped in space; a degenerate one is undefined
        let mirrored = [DVec3::ZERO, DVec3::Y, DVec3::X];
        assert!(distortion(&mirrored, &target, &tris, Measure::AreaRatio)[0] < 1e-12);
        let flat = [DVec3::ZERO, DVec3::X, 2.0 * DVec3::X];
        assert_eq!(
            distortion(&flat, &target, &tris, Measure::Stretch)[0],
            f64::INFINITY
        );
    }

    #[test]
    fn camera_options_are_checked_and_parsed() {
        assert_eq!(parse_view("30,20"), Ok((30.0, 20.0)));
        assert_eq!(parse_view(" -45 , 10.5 "), Ok((-45.0, 10.5)));
        assert!(parse_view("30").is_err() && parse_view("a,1").is_err());
        assert!(parse_view("nan,1").is_err());
        assert!(Camera::default().validate().is_ok());
        assert!(
            Camera::new(0.0, 91.0)
                .validate()
                .is_err_and(|e| e.is_bad_input())
        );
        assert!(Camera::default().perspective(0.0).validate().is_err());
        assert!(
            Camera::default()
                .perspective(DEFAULT_FOV)
                .validate()
                .is_ok()
        );
    }
}
