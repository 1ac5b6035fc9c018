//! Colour by distortion: per-triangle strain of a frame relative to the target, a colour ramp,
//! frames filled triangle by triangle with that ramp, and a labelled colour bar.
//!
//! For triangle k the affine map from the frame V to the target Q is
//! M_k = E_Q E_V⁻¹, with edge matrices E = [x_j − x_i, x_l − x_i]. Two [`Measure`]s:
//!
//! * [`Measure::Stretch`]: ‖S(M_k) − I‖_F with S = [`crate::math::map2::stretch`] = (MᵀM)^½, so 0
//!   when the frame triangle is the target's up to a rotation (and translation);
//! * [`Measure::AreaRatio`]: |ln(a_k(V) / a_k(Q))|, 0 when the areas match.
//!
//! Under both measures a triangle that is flipped relative to the target (signed areas of
//! opposite sign), degenerate (zero area, in the frame or the target), has a non-finite or
//! out-of-range vertex, or whose value overflows, gets `+∞`: "undefined", drawn in
//! [`FLIPPED`] (magenta). (For `Stretch` this is a choice: S ignores reflections, so a
//! mirrored triangle would otherwise read as unstrained.)
//!
//! The ramp ([`colour`]) is viridis at seven stops, linearly interpolated: dark purple (0) →
//! blue → teal → green → yellow (max); its green channel and luminance rise strictly.
//!
//! [`render_distortion_frame`] draws like [`crate::render::plane::render_frame`] — overlay, fill,
//! wireframe — but the fill is one path per colour level (values quantised to 256 levels, the
//! ramp's 8-bit resolution, so at most 257 fills): each path is filled anti-aliased and then
//! stroked 1 px wide in its own colour, which covers the anti-aliasing seams between adjacent
//! triangles of different colour (at most a few percent of background remains on a seam, and
//! the silhouette grows by half a pixel).

use std::fmt;
use std::str::FromStr;

use glam::{DMat2, DVec2};
use tiny_skia::{FillRule, LineCap, LineJoin, Paint, Path, PathBuilder, Pixmap, Stroke, Transform};

use crate::math::map2::stretch;
use crate::mesh::pair::Triangle;
use crate::mesh::topology::unique_edges;
use crate::render::label::{draw_text, text_height};
use crate::render::plane::{
    Overlay, Style, Viewport, background_and_overlay, opaque, point, project, stroke_segments,
};

/// The colour of undefined values: flipped or degenerate triangles, NaN (magenta).
pub const FLIPPED: [u8; 3] = [255, 0, 255];

/// The seven viridis stops of the ramp, from value 0 to max.
pub const RAMP: [[u8; 3]; 7] = [
    [68, 1, 84],
    [68, 57, 131],
    [49, 104, 142],
    [33, 145, 140],
    [53, 183, 121],
    [144, 215, 67],
    [253, 231, 37],
];

/// Number of colour levels the fill is quantised into (plus one for undefined values).
pub const LEVELS: u32 = 256;

/// Width of the [`colour_bar`] in pixels.
pub const BAR_WIDTH: u32 = 90;

/// The smallest value [`shared_max`] returns.
pub const MIN_MAX: f64 = 1e-6;

/// Width of the same-colour stroke that closes seams between triangles, in pixels.
const SEAM_STROKE: f32 = 1.0;

/// Ink for the colour bar's text and frame.
const INK: [u8; 3] = [40, 40, 40];

/// Which per-triangle distortion to colour by.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Measure {
    /// ‖S(M) − I‖_F, the stretch of the frame-to-target map (0 for rotations).
    Stretch,
    /// |ln(a(V) / a(Q))|, the log area change (0 for equal areas).
    AreaRatio,
}

impl Measure {
    /// The name used on the command line and by [`FromStr`]: "stretch" or "area".
    pub fn name(self) -> &'static str {
        match self {
            Measure::Stretch => "stretch",
            Measure::AreaRatio => "area",
        }
    }

    /// A short formula for the colour bar.
    pub fn formula(self) -> &'static str {
        match self {
            Measure::Stretch => "norm(S-I)",
            Measure::AreaRatio => "abs ln(a/aQ)",
        }
    }
}

impl fmt::Display for Measure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Measure {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "stretch" => Ok(Measure::Stretch),
            "area" | "area-ratio" | "arearatio" => Ok(Measure::AreaRatio),
            other => Err(format!(
                "unknown distortion measure {other:?} (expected \"stretch\" or \"area\")"
            )),
        }
    }
}

/// The three corners of `t` in `points`, or `None` when an index is out of range or a corner
/// is non-finite.
fn corners(points: &[DVec2], t: &Triangle) -> Option<[DVec2; 3]> {
    let p = [points.get(t[0])?, points.get(t[1])?, points.get(t[2])?];
    p.iter()
        .all(|q| q.is_finite())
        .then(|| [*p[0], *p[1], *p[2]])
}

/// The edge matrix [b − a, c − a].
fn edges(p: [DVec2; 3]) -> DMat2 {
    DMat2::from_cols(p[1] - p[0], p[2] - p[0])
}

/// The distortion of one triangle (`+∞` when undefined).
fn triangle_distortion(frame: &[DVec2], target: &[DVec2], t: &Triangle, measure: Measure) -> f64 {
    let (Some(v), Some(q)) = (corners(frame, t), corners(target, t)) else {
        return f64::INFINITY;
    };
    let (ev, eq) = (edges(v), edges(q));
    // det E = twice the signed area.
    let (dv, dq) = (ev.determinant(), eq.determinant());
    let defined = dv.is_finite() && dq.is_finite() && dv != 0.0 && dq != 0.0;
    if !defined || (dv > 0.0) != (dq > 0.0) {
        return f64::INFINITY;
    }
    let d = match measure {
        Measure::Stretch => {
            let m = eq * ev.inverse();
            let s = stretch(m) - DMat2::IDENTITY;
            s.to_cols_array().iter().map(|e| e * e).sum::<f64>().sqrt()
        }
        Measure::AreaRatio => (dv / dq).ln().abs(),
    };
    if d.is_finite() { d } else { f64::INFINITY }
}

/// The distortion of every triangle of `frame` relative to `target` (`+∞` where undefined).
pub fn distortion(
    frame: &[DVec2],
    target: &[DVec2],
    triangles: &[Triangle],
    measure: Measure,
) -> Vec<f64> {
    triangles
        .iter()
        .map(|t| triangle_distortion(frame, target, t, measure))
        .collect()
}

/// The largest finite distortion over all frames (one colour scale for a whole GIF), at least
/// [`MIN_MAX`].
pub fn shared_max(
    frames: &[&[DVec2]],
    target: &[DVec2],
    triangles: &[Triangle],
    measure: Measure,
) -> f64 {
    frames
        .iter()
        .flat_map(|f| distortion(f, target, triangles, measure))
        .filter(|d| d.is_finite())
        .fold(MIN_MAX, f64::max)
}

/// The ramp at `t` in [0, 1] (clamped; NaN gives the first stop).
fn ramp(t: f64) -> [u8; 3] {
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    let segments = (RAMP.len() - 1) as f64;
    let x = t * segments;
    let i = (x.floor() as usize).min(RAMP.len() - 2);
    let f = x - i as f64;
    let (a, b) = (RAMP[i], RAMP[i + 1]);
    let mix = |a: u8, b: u8| (f64::from(a) + (f64::from(b) - f64::from(a)) * f).round() as u8;
    [mix(a[0], b[0]), mix(a[1], b[1]), mix(a[2], b[2])]
}

/// The position of `value` on the ramp, in [0, 1]; `None` for a non-finite value.
fn ramp_position(value: f64, max: f64) -> Option<f64> {
    if !value.is_finite() {
        return None;
    }
    let t = if max > 0.0 && max.is_finite() {
        value / max
    } else if max == f64::INFINITY || value <= 0.0 {
        0.0
    } else {
        1.0 // max ≤ 0 or NaN: every positive value is off the scale
    };
    Some(t.clamp(0.0, 1.0))
}

/// The viridis-like colour of `value` on a 0..=`max` scale: `RAMP[0]` (dark purple) at 0 and
/// below, `RAMP[6]` (yellow) at `max` and above, [`FLIPPED`] for a non-finite value.
pub fn colour(value: f64, max: f64) -> [u8; 3] {
    match ramp_position(value, max) {
        Some(t) => ramp(t),
        None => FLIPPED,
    }
}

/// The fill level of a value: 0..LEVELS on the ramp, LEVELS for undefined.
fn level(value: f64, max: f64) -> usize {
    match ramp_position(value, max) {
        Some(t) => (t * f64::from(LEVELS - 1)).round() as usize,
        None => LEVELS as usize,
    }
}

/// The colour drawn for a fill level.
fn level_colour(level: usize) -> [u8; 3] {
    if level >= LEVELS as usize {
        FLIPPED
    } else {
        ramp(level as f64 / f64::from(LEVELS - 1))
    }
}

/// Strokes `path` in opaque `rgb`, `width` pixels wide, round caps and joins.
fn stroke_path(pixmap: &mut Pixmap, path: &Path, rgb: [u8; 3], width: f32) {
    let mut paint = Paint::default();
    paint.set_color(opaque(rgb));
    let stroke = Stroke {
        width,
        line_cap: LineCap::Round,
        line_join: LineJoin::Round,
        ..Stroke::default()
    };
    pixmap.stroke_path(path, &paint, &stroke, Transform::identity(), None);
}

/// Adds triangle `t` to `pb` wound clockwise on screen; false when it is not drawable.
fn push_triangle(pb: &mut PathBuilder, points: &[Option<(f32, f32)>], t: &Triangle) -> bool {
    let (Some(a), Some(mut b), Some(mut c)) = (
        point(points, t[0]),
        point(points, t[1]),
        point(points, t[2]),
    ) else {
        return false;
    };
    let area = (b.0 - a.0) * (c.1 - a.1) - (b.1 - a.1) * (c.0 - a.0);
    if area == 0.0 || !area.is_finite() {
        return false;
    }
    if area < 0.0 {
        std::mem::swap(&mut b, &mut c);
    }
    pb.move_to(a.0, a.1);
    pb.line_to(b.0, b.1);
    pb.line_to(c.0, c.1);
    pb.close();
    true
}

/// A `width × height` pixmap of opaque `background` (1×1 should tiny-skia refuse the size).
fn blank(width: u32, height: u32, background: [u8; 3]) -> Pixmap {
    crate::render::plane::canvas(
        u64::from(width.max(1)),
        u64::from(height.max(1)),
        background,
    )
    .or_else(|_| crate::render::plane::canvas(1, 1, background))
    .expect("a 1×1 pixmap is always valid")
}

/// Renders a frame with triangle k filled in `colour(values[k], max)` (a missing value is
/// undefined): background, overlay, fill, then the wireframe if `style.wireframe`.
pub fn render_distortion_frame(
    vertices: &[DVec2],
    triangles: &[Triangle],
    values: &[f64],
    max: f64,
    overlay: Option<&Overlay>,
    viewport: &Viewport,
    style: &Style,
) -> Pixmap {
    let mut pixmap = background_and_overlay(overlay, viewport, style);
    let points = project(vertices, viewport);
    let mut buckets: Vec<Option<PathBuilder>> = (0..=LEVELS).map(|_| None).collect();
    for (k, t) in triangles.iter().enumerate() {
        let value = values.get(k).copied().unwrap_or(f64::NAN);
        let pb = buckets[level(value, max)].get_or_insert_with(PathBuilder::new);
        push_triangle(pb, &points, t);
    }
    for (lvl, pb) in buckets.into_iter().enumerate() {
        let Some(path) = pb.and_then(PathBuilder::finish) else {
            continue;
        };
        let rgb = level_colour(lvl);
        let mut paint = Paint::default();
        paint.set_color(opaque(rgb));
        pixmap.fill_path(
            &path,
            &paint,
            FillRule::Winding,
            Transform::identity(),
            None,
        );
        stroke_path(&mut pixmap, &path, rgb, SEAM_STROKE);
    }
    if style.wireframe {
        let edges = unique_edges(triangles);
        stroke_segments(
            &mut pixmap,
            &points,
            &edges,
            style.stroke,
            style.stroke_width,
        );
    }
    pixmap
}

/// A compact label for a tick value: up to three decimals, or scientific when tiny or huge.
fn tick_label(v: f64) -> String {
    if !v.is_finite() {
        return "inf".to_string();
    }
    if v != 0.0 && !(0.01..1000.0).contains(&v.abs()) {
        return format!("{v:.1e}");
    }
    let s = format!("{v:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    s.to_string()
}

/// Fills the pixel rectangle [x0, x1) × [y0, y1) (clipped) with opaque `rgb`.
fn fill_rect(pixmap: &mut Pixmap, x0: i64, y0: i64, x1: i64, y1: i64, rgb: [u8; 3]) {
    let (w, h) = (i64::from(pixmap.width()), i64::from(pixmap.height()));
    let (x0, x1) = (x0.clamp(0, w), x1.clamp(0, w));
    let (y0, y1) = (y0.clamp(0, h), y1.clamp(0, h));
    let ink = tiny_skia::ColorU8::from_rgba(rgb[0], rgb[1], rgb[2], 255).premultiply();
    let pixels = pixmap.pixels_mut();
    for y in y0..y1 {
        let row = (y * w) as usize;
        pixels[row + x0 as usize..row + x1 as usize].fill(ink);
    }
}

/// A white [`BAR_WIDTH`]-wide, `height`-tall colour bar: the measure's name and formula on top,
/// the ramp (max at the top, 0 at the bottom) with ticks at 0, max/2 and max, and a
/// [`FLIPPED`] swatch labelled "flip" below.
pub fn colour_bar(height: u32, max: f64, measure: Measure) -> Pixmap {
    let height = height.clamp(1, crate::render::plane::MAX_SIDE);
    let mut bar = blank(BAR_WIDTH, height, [255, 255, 255]);
    let h = i64::from(height);
    let line = i64::from(text_height(1)) + 3;
    let (left, right) = (6i64, 26i64);
    // Title, ramp, flip swatch; on a tiny bar the parts overlap and clip, never panic.
    let top = 4 + 2 * line + 4;
    let swatch = 10i64;
    let bottom = (h - 6 - swatch - 6).max(top + 1);
    draw_text(&mut bar, measure.name(), left as i32, 4, 1, INK);
    draw_text(
        &mut bar,
        measure.formula(),
        left as i32,
        (4 + line) as i32,
        1,
        INK,
    );
    let span = (bottom - top).max(1);
    for y in top..bottom {
        let t = (bottom - 1 - y) as f64 / (span - 1).max(1) as f64;
        fill_rect(&mut bar, left, y, right, y + 1, ramp(t));
    }
    let shown_max = if max.is_finite() && max > 0.0 {
        max
    } else {
        0.0
    };
    for (frac, value) in [(0.0, 0.0), (0.5, 0.5 * shown_max), (1.0, shown_max)] {
        let y = bottom - 1 - (frac * (span - 1) as f64).round() as i64;
        fill_rect(&mut bar, right, y, right + 4, y + 1, INK);
        let ty = y - i64::from(text_height(1)) / 2;
        draw_text(
            &mut bar,
            &tick_label(value),
            (right + 7) as i32,
            ty as i32,
            1,
            INK,
        );
    }
    let sy = bottom + 6;
    fill_rect(&mut bar, left, sy, right, sy + swatch, FLIPPED);
    draw_text(
        &mut bar,
        "flip",
        (right + 7) as i32,
        (sy + 1).min(i64::from(i32::MAX)) as i32,
        1,
        INK,
    );
    bar
}

/// `frame` with `bar` to its right, both top-aligned on `background`; the width is the sum.
pub fn with_colour_bar(frame: &Pixmap, bar: &Pixmap, background: [u8; 3]) -> Pixmap {
    let width = frame.width().saturating_add(bar.width());
    let height = frame.height().max(bar.height());
    let Some(mut out) = Pixmap::new(width, height) else {
        return frame.clone(); // too large to combine
    };
    out.fill(opaque(background));
    let out_w = width as usize;
    for (src, x) in [(frame, 0usize), (bar, frame.width() as usize)] {
        let row_bytes = 4 * src.width() as usize;
        let data = out.data_mut();
        for (row, line) in src.data().chunks_exact(row_bytes).enumerate() {
            let at = 4 * (row * out_w + x);
            data[at..at + row_bytes].copy_from_slice(line);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::geometry::Bounds;
    use crate::math::map2::rotation;

    const SQUARE: [DVec2; 4] = [
        DVec2::new(0.0, 0.0),
        DVec2::new(1.0, 0.0),
        DVec2::new(1.0, 1.0),
        DVec2::new(0.0, 1.0),
    ];
    const TRIS: [Triangle; 2] = [[0, 1, 2], [0, 2, 3]];

    fn fan() -> (Vec<DVec2>, Vec<Triangle>) {
        let pts = vec![
            DVec2::new(0.0, 0.0),
            DVec2::new(2.0, 0.1),
            DVec2::new(1.5, 1.3),
            DVec2::new(-0.2, 1.7),
            DVec2::new(-1.4, 0.4),
        ];
        (pts, vec![[0, 1, 2], [0, 2, 3], [0, 3, 4]])
    }

    fn rgb_at(p: &Pixmap, x: f32, y: f32) -> [u8; 3] {
        let c = p
            .pixel(x.floor() as u32, y.floor() as u32)
            .expect("inside")
            .demultiply();
        [c.red(), c.green(), c.blue()]
    }

    fn near(a: [u8; 3], b: [u8; 3], tol: i32) -> bool {
        (0..3).all(|i| (i32::from(a[i]) - i32::from(b[i])).abs() <= tol)
    }

    #[test]
    fn stretch_is_zero_for_rigid_motions() {
        let (target, tris) = fan();
        for theta in [0.0, 0.3, -2.0, 3.1] {
            let r = rotation(theta);
            let frame: Vec<DVec2> = target
                .iter()
                .map(|&p| r * p + DVec2::new(5.0, -3.0))
                .collect();
            for m in [Measure::Stretch, Measure::AreaRatio] {
                for d in distortion(&frame, &target, &tris, m) {
                    assert!(d.abs() < 1e-12, "{m} {theta}: {d}");
                }
            }
        }
    }

    #[test]
    fn stretch_of_a_known_affine_map() {
        // V = A Q with A = diag(2, 1), so M = E_Q E_V⁻¹ = A⁻¹ = diag(1/2, 1): ‖S − I‖ = 1/2.
        let (target, tris) = fan();
        let a = DMat2::from_diagonal(DVec2::new(2.0, 1.0));
        let frame: Vec<DVec2> = target.iter().map(|&p| a * p).collect();
        for d in distortion(&frame, &target, &tris, Measure::Stretch) {
            assert!((d - 0.5).abs() < 1e-12, "{d}");
        }
        // A = R diag(3, 1/2): M = diag(1/3, 2) Rᵀ, S = R diag(1/3, 2) Rᵀ, ‖S − I‖² = 4/9 + 1.
        let a = rotation(0.7) * DMat2::from_diagonal(DVec2::new(3.0, 0.5));
        let frame: Vec<DVec2> = target.iter().map(|&p| a * p).collect();
        let expected = ((2.0f64 / 3.0).powi(2) + 1.0).sqrt();
        for d in distortion(&frame, &target, &tris, Measure::Stretch) {
            assert!((d - expected).abs() < 1e-12, "{d} vs {expected}");
        }
    }

    #[test]
    fn area_ratio_of_a_doubled_frame_is_ln_4() {
        let (target, tris) = fan();
        let frame: Vec<DVec2> = target.iter().map(|&p| 2.0 * p).collect();
        for d in distortion(&frame, &target, &tris, Measure::AreaRatio) {
            assert!((d - 4f64.ln()).abs() < 1e-12, "{d}");
        }
        // Halved: |ln 1/4| is the same.
        let frame: Vec<DVec2> = target.iter().map(|&p| 0.5 * p).collect();
        for d in distortion(&frame, &target, &tris, Measure::AreaRatio) {
            assert!((d - 4f64.ln()).abs() < 1e-12, "{d}");
        }
    }

    #[test]
    fn flipped_and_degenerate_triangles_are_infinite_and_magenta() {
        // Vertex 1 pushed across the diagonal 0–2 flips triangle 0 only.
        let mut frame = SQUARE.to_vec();
        frame[1] = DVec2::new(0.2, 0.9);
        for m in [Measure::Stretch, Measure::AreaRatio] {
            let d = distortion(&frame, &SQUARE, &TRIS, m);
            assert_eq!(d[0], f64::INFINITY, "{m}");
            assert!(d[1].abs() < 1e-12, "{m}");
        }
        let d = distortion(&frame, &SQUARE, &TRIS, Measure::AreaRatio);
        let viewport = Viewport::fit(
            Bounds::EMPTY.with(DVec2::ZERO).with(DVec2::ONE),
            100,
            100,
            0.1,
        );
        let style = Style {
            wireframe: false,
            ..Style::default()
        };
        let p = render_distortion_frame(&frame, &TRIS, &d, 1.0, None, &viewport, &style);
        // The flipped triangle overlaps triangle 1 and is drawn over it (undefined goes last).
        let c = (frame[0] + frame[1] + frame[2]) / 3.0;
        let (x, y) = viewport.to_pixel(c);
        assert_eq!(rgb_at(&p, x, y), FLIPPED);
        assert_eq!(colour(f64::INFINITY, 1.0), FLIPPED);
        assert_eq!(colour(f64::NAN, 1.0), FLIPPED);
        // Degenerate: a collapsed frame triangle, a collapsed target triangle.
        let mut flat = SQUARE.to_vec();
        flat[1] = DVec2::new(0.5, 0.5);
        assert_eq!(
            distortion(&flat, &SQUARE, &TRIS, Measure::Stretch)[0],
            f64::INFINITY
        );
        assert_eq!(
            distortion(&SQUARE, &flat, &TRIS, Measure::AreaRatio)[0],
            f64::INFINITY
        );
    }

    #[test]
    fn ramp_is_monotone_with_documented_ends() {
        assert_eq!(colour(0.0, 2.0), RAMP[0]);
        assert_eq!(colour(-5.0, 2.0), RAMP[0]);
        assert_eq!(colour(2.0, 2.0), RAMP[6]);
        assert_eq!(colour(1e300, 2.0), RAMP[6]);
        let luminance = |c: [u8; 3]| {
            0.2126 * f64::from(c[0]) + 0.7152 * f64::from(c[1]) + 0.0722 * f64::from(c[2])
        };
        let mut prev = colour(0.0, 1.0);
        for i in 1..=1000 {
            let c = colour(f64::from(i) / 1000.0, 1.0);
            assert!(c[1] >= prev[1], "green falls at {i}");
            assert!(
                luminance(c) >= luminance(prev) - 1.0,
                "luminance falls at {i}"
            );
            prev = c;
        }
        for pair in RAMP.windows(2) {
            assert!(pair[1][1] > pair[0][1]);
            assert!(luminance(pair[1]) > luminance(pair[0]));
        }
        // Degenerate scales do not panic and stay on the ramp.
        assert_eq!(colour(1.0, 0.0), RAMP[6]);
        assert_eq!(colour(0.0, f64::NAN), RAMP[0]);
        assert_eq!(colour(1.0, f64::INFINITY), RAMP[0]);
    }

    #[test]
    fn measure_names_round_trip() {
        for m in [Measure::Stretch, Measure::AreaRatio] {
            assert_eq!(m.name().parse::<Measure>(), Ok(m));
            assert_eq!(m.to_string(), m.name());
        }
        assert!("shear".parse::<Measure>().is_err());
    }

    #[test]
    fn each_triangle_is_drawn_in_its_colour() {
        // Vertex 1 is only in triangle 0: moving it strains triangle 0, leaves triangle 1.
        let mut frame = SQUARE.to_vec();
        frame[1] = DVec2::new(1.6, -0.3);
        for m in [Measure::Stretch, Measure::AreaRatio] {
            let d = distortion(&frame, &SQUARE, &TRIS, m);
            assert!(d[0] > 0.1 && d[1].abs() < 1e-12, "{d:?}");
            let max = 1.3 * d[0];
            let viewport = Viewport::for_frames(&[&frame], &SQUARE, 120, 100, 0.1);
            let style = Style {
                wireframe: false,
                ..Style::default()
            };
            let p = render_distortion_frame(&frame, &TRIS, &d, max, None, &viewport, &style);
            for (k, t) in TRIS.iter().enumerate() {
                let c = (frame[t[0]] + frame[t[1]] + frame[t[2]]) / 3.0;
                let (x, y) = viewport.to_pixel(c);
                let got = rgb_at(&p, x, y);
                assert!(near(got, colour(d[k], max), 2), "{m} {k}: {got:?}");
            }
            // Outside the mesh: background.
            let (x, y) = viewport.to_pixel(DVec2::new(-0.05, -0.2));
            assert_eq!(rgb_at(&p, x, y), style.background);
            assert_eq!(rgb_at(&p, 0.0, 0.0), style.background);
            // Deterministic, and the wireframe and overlay draw without trouble.
            let again = render_distortion_frame(&frame, &TRIS, &d, max, None, &viewport, &style);
            assert_eq!(p.data(), again.data());
            let overlay_edges = [[0, 1], [1, 2], [2, 3], [3, 0]];
            let overlay = Overlay {
                vertices: &SQUARE,
                edges: &overlay_edges,
            };
            let a = render_distortion_frame(
                &frame,
                &TRIS,
                &d,
                max,
                Some(&overlay),
                &viewport,
                &Style::default(),
            );
            assert_ne!(a.data(), p.data());
        }
    }

    #[test]
    fn the_colour_bar_has_its_size_and_ink() {
        for height in [1, 7, 40, 300] {
            for max in [0.0, 1e-9, 1.386, 2500.0, f64::NAN, f64::INFINITY] {
                let bar = colour_bar(height, max, Measure::AreaRatio);
                assert_eq!((bar.width(), bar.height()), (BAR_WIDTH, height));
            }
        }
        let bar = colour_bar(300, 1.386, Measure::Stretch);
        let distinct: std::collections::BTreeSet<[u8; 4]> = bar
            .pixels()
            .iter()
            .map(|c| {
                let c = c.demultiply();
                [c.red(), c.green(), c.blue(), c.alpha()]
            })
            .collect();
        assert!(distinct.len() > 50, "{}", distinct.len());
        assert!(distinct.contains(&[253, 231, 37, 255]));
        assert!(distinct.contains(&[255, 0, 255, 255]));
        assert_eq!(bar.data(), colour_bar(300, 1.386, Measure::Stretch).data());
        let frame = blank(120, 200, [255, 255, 255]);
        let both = with_colour_bar(&frame, &bar, [255, 255, 255]);
        assert_eq!((both.width(), both.height()), (120 + BAR_WIDTH, 300));
        assert_eq!(
            rgb_at(&both, 120.0 + 10.0, 150.0),
            rgb_at(&bar, 10.0, 150.0)
        );
        assert_eq!(tick_label(0.0), "0");
        assert_eq!(tick_label(0.5), "0.5");
        assert_eq!(tick_label(1.386_29), "1.386");
    }

    #[test]
    fn shared_max_spans_frames_and_ignores_infinities() {
        let (target, tris) = fan();
        let f1: Vec<DVec2> = target.iter().map(|&p| 2.0 * p).collect();
        let f2: Vec<DVec2> = target.iter().map(|&p| 3.0 * p).collect();
        let mut f3 = target.clone();
        f3[2] = DVec2::new(f64::NAN, 0.0);
        let max = shared_max(&[&f1, &f2, &f3], &target, &tris, Measure::AreaRatio);
        assert!((max - 9f64.ln()).abs() < 1e-12);
        assert_eq!(
            shared_max(&[&target], &target, &tris, Measure::Stretch),
            MIN_MAX
        );
        assert_eq!(shared_max(&[], &target, &tris, Measure::Stretch), MIN_MAX);
    }

    #[test]
    fn garbage_input_does_not_panic() {
        let (target, mut tris) = fan();
        tris.push([0, 1, 99]);
        let mut frame = target.clone();
        frame[3] = DVec2::new(f64::NAN, f64::INFINITY);
        let huge: Vec<DVec2> = target.iter().map(|&p| p * 1e300).collect();
        for m in [Measure::Stretch, Measure::AreaRatio] {
            let d = distortion(&frame, &target, &tris, m);
            assert_eq!(d.len(), 4);
            assert!(d[1].is_infinite() && d[2].is_infinite() && d[3].is_infinite());
            let h = distortion(&huge, &target, &tris, m);
            assert!(h.iter().all(|v| !v.is_nan()));
            assert!(
                distortion(&[], &[], &tris, m)
                    .iter()
                    .all(|v| v.is_infinite())
            );
            let viewport = Viewport::for_frames(&[&frame], &target, 64, 64, 0.05);
            for max in [0.0, f64::NAN, 1.0] {
                let a = render_distortion_frame(
                    &frame,
                    &tris,
                    &d[..2],
                    max,
                    None,
                    &viewport,
                    &Style::default(),
                );
                let b = render_distortion_frame(
                    &frame,
                    &tris,
                    &d[..2],
                    max,
                    None,
                    &viewport,
                    &Style::default(),
                );
                assert_eq!(a.data(), b.data());
            }
            let _ =
                render_distortion_frame(&huge, &tris, &h, 1.0, None, &viewport, &Style::default());
        }
    }

    /// Writes /tmp/distortion.png: a bent bar coloured by stretch, with its colour bar.
    #[test]
    #[ignore = "writes a picture for inspection"]
    fn write_picture() {
        let (nx, ny) = (12usize, 3usize);
        let mut target = Vec::new();
        for j in 0..=ny {
            for i in 0..=nx {
                target.push(DVec2::new(i as f64 / 2.0, j as f64 / 2.0));
            }
        }
        let idx = |i: usize, j: usize| j * (nx + 1) + i;
        let mut tris = Vec::new();
        for j in 0..ny {
            for i in 0..nx {
                tris.push([idx(i, j), idx(i + 1, j), idx(i + 1, j + 1)]);
                tris.push([idx(i, j), idx(i + 1, j + 1), idx(i, j + 1)]);
            }
        }
        // Bend the bar around a circle, stretching the outside and squeezing the inside.
        let frame: Vec<DVec2> = target
            .iter()
            .map(|p| {
                let a = p.x / 6.0 * std::f64::consts::FRAC_PI_2;
                let r = 2.0 + p.y * (1.0 + 0.4 * (p.x / 6.0));
                DVec2::new(r * a.sin(), r * a.cos() - 1.0)
            })
            .collect();
        let mut frame = frame;
        frame[idx(6, 1)] += DVec2::new(0.9, 0.9); // fold: flips some neighbours
        let m = Measure::Stretch;
        let values = distortion(&frame, &target, &tris, m);
        let max = shared_max(&[&frame], &target, &tris, m);
        let viewport = Viewport::for_frames(&[&frame], &target, 360, 300, 0.05);
        let outline = crate::mesh::topology::boundary_edges(&tris);
        let overlay = Overlay {
            vertices: &target,
            edges: &outline,
        };
        let p = render_distortion_frame(
            &frame,
            &tris,
            &values,
            max,
            Some(&overlay),
            &viewport,
            &Style::default(),
        );
        let bar = colour_bar(300, max, m);
        with_colour_bar(&p, &bar, [255, 255, 255])
            .save_png("/tmp/distortion.png")
            .expect("write");
    }
}
