//! A plane run as vector pictures, in memory: one SVG per frame, the animated `morph.svg`
//! and the outline paths of `paths.json` (docs/formats.md, "Vector outputs").
//!
//! A frame is drawn as its outline rather than its triangles: the loops of
//! [`Boundary::of`] (found once, on the first frame) filled with the non-zero rule, one path
//! of `M x y L … Z` loops per part, which is the union of the triangles for as long as the
//! mesh does not fold over itself — what the PNG's triangle fill shows. Under it the faint
//! outline of the placed target, over it the wireframe (its unique edges chained into few
//! polylines), in the colours and widths of the run's [`Style`], so an SVG frame looks like
//! its PNG. The loops keep their vertices from frame to frame, so every frame's `d` has the
//! same commands and only the numbers change: the animation swaps whole strings, one per
//! frame (`calcMode="discrete"`), and a script can tween them itself.
//!
//! A run with colours ([`crate::record::colours`]) outlines each colour group on its own
//! (the parts are the groups' parts, group after group) and fills it in the group's colour at
//! the frame's time fraction: one path per group in a frame, and in `morph.svg` a `fill` (and
//! `fill-opacity`) `<animate>` beside each part's `d` when its colour changes.
//!
//! Coordinates ([`SvgMap`]) are those of the PNG frames (the scene's [`Viewport`], `viewBox`
//! `0 0 W H`, so an SVG frame rasterises onto its PNG), or, when the run came from SVG files
//! ([`Trajectory::view_box`]), the input's own coordinates `(x, −y)` in its canvas, so the
//! morph drops back into the drawing it came from. Numbers are written with a fixed number of
//! decimals (3 at pixel scale) and trailing zeros trimmed: the same run gives the same bytes.
//! The render layer writes no files; `crate::write::output` does.

use std::fmt::Write as _;

use glam::DVec2;

use crate::math::point::Point;
use crate::mesh::boundary::Boundary;
use crate::mesh::colour::Colour;
use crate::mesh::pair::Triangle;
use crate::mesh::topology::unique_edges;
use crate::record::colours::ColourGroups;
use crate::record::trajectory::Trajectory;
use crate::render::plane::{Style, Viewport};
use crate::render::scene::{RenderDim, Scene};

/// Decimals of a coordinate at one pixel per unit: a thousandth of a pixel.
pub const PIXEL_DECIMALS: i32 = 3;

/// The largest magnitude a written coordinate takes (points beyond are clamped; no frame
/// that is framed at all comes near it).
pub const MAX_COORDINATE: f64 = 1e9;

/// Which coordinates the vector outputs use (`paths.json`'s `"coordinates"`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Coordinates {
    /// The PNG frames' pixels: x right, y down, `viewBox` `0 0 W H`.
    Pixels,
    /// The input SVG files' own coordinates: `(x, −y)` of a vertex, in their canvas.
    Input,
}

impl Coordinates {
    /// The name written in `paths.json`.
    pub fn name(self) -> &'static str {
        match self {
            Coordinates::Pixels => "pixels",
            Coordinates::Input => "input",
        }
    }
}

/// How world points (y up) become SVG user units (y down), with the `viewBox`, the picture's
/// size in pixels and the decimals numbers are written with.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SvgMap {
    /// Which coordinates these are.
    coordinates: Coordinates,
    /// The world point at the centre and pixels per world unit (pixels), or the identity
    /// with y negated (input).
    center: DVec2,
    scale: f64,
    /// `[x, y, width, height]` of the `viewBox`.
    view_box: [f64; 4],
    /// The picture's `width` and `height` attributes, in pixels.
    size: (u32, u32),
    /// Decimals of every coordinate written.
    decimals: usize,
}

impl SvgMap {
    /// The coordinates of `viewport`'s pixels, as [`Viewport::to_pixel`] computes them (in
    /// f64): `viewBox` `0 0 W H` at W × H pixels.
    pub fn pixels(viewport: &Viewport) -> SvgMap {
        let (w, h) = (viewport.width(), viewport.height());
        SvgMap {
            coordinates: Coordinates::Pixels,
            center: viewport.center(),
            scale: viewport.scale(),
            view_box: [0.0, 0.0, f64::from(w), f64::from(h)],
            size: (w, h),
            decimals: PIXEL_DECIMALS as usize,
        }
    }

    /// The input's own coordinates `(x, −y)` in `view_box` (`[x, y, width, height]`, y
    /// down), shown at `size` pixels; a view box that is not finite and positive in size falls
    /// back to a unit square. The picture's size is the view box fitted into `size`, keeping
    /// its aspect.
    pub fn input(view_box: [f64; 4], size: (u32, u32)) -> SvgMap {
        let usable =
            view_box.iter().all(|v| v.is_finite()) && view_box[2] > 0.0 && view_box[3] > 0.0;
        let view_box = if usable {
            view_box
        } else {
            [0.0, 0.0, 1.0, 1.0]
        };
        // The view box fitted into `size`, keeping its aspect (no letterbox bands).
        let fit = pixels_per_unit(view_box, (size.0.max(1), size.1.max(1)));
        let side = |units: f64| (units * fit).round().clamp(1.0, f64::from(u32::MAX)) as u32;
        let size = (side(view_box[2]), side(view_box[3]));
        SvgMap {
            coordinates: Coordinates::Input,
            center: DVec2::ZERO,
            scale: 1.0,
            view_box,
            size,
            decimals: decimals_at(pixels_per_unit(view_box, size)),
        }
    }

    /// The map a trajectory's vector outputs use: its input's coordinates when it has a
    /// [`Trajectory::view_box`], else `viewport`'s pixels.
    pub fn for_run<P>(trajectory: &Trajectory<P>, viewport: &Viewport) -> SvgMap {
        match trajectory.view_box {
            Some(view_box) => SvgMap::input(view_box, (viewport.width(), viewport.height())),
            None => SvgMap::pixels(viewport),
        }
    }

    /// The SVG point of world point `p`, each coordinate clamped to ±[`MAX_COORDINATE`] (NaN
    /// to 0).
    pub fn apply(&self, p: DVec2) -> DVec2 {
        let q = match self.coordinates {
            Coordinates::Pixels => {
                let d = (p - self.center) * self.scale;
                DVec2::new(0.5 * self.view_box[2] + d.x, 0.5 * self.view_box[3] - d.y)
            }
            Coordinates::Input => DVec2::new(p.x, -p.y),
        };
        let clamp = |v: f64| {
            if v.is_nan() {
                0.0
            } else {
                v.clamp(-MAX_COORDINATE, MAX_COORDINATE)
            }
        };
        DVec2::new(clamp(q.x), clamp(q.y))
    }

    /// Which coordinates these are.
    pub fn coordinates(&self) -> Coordinates {
        self.coordinates
    }

    /// `[x, y, width, height]` of the `viewBox`.
    pub fn view_box(&self) -> [f64; 4] {
        self.view_box
    }

    /// The picture's size in pixels (`width`, `height` attributes).
    pub fn size(&self) -> (u32, u32) {
        self.size
    }

    /// Pixels per user unit when the picture is shown at its size (the `viewBox` fitted in,
    /// as SVG's default `xMidYMid meet` does).
    pub fn pixels_per_unit(&self) -> f64 {
        pixels_per_unit(self.view_box, self.size)
    }

    /// Decimals every coordinate is written with.
    pub fn decimals(&self) -> usize {
        self.decimals
    }

    /// `v` as written: [`SvgMap::decimals`] decimals, trailing zeros trimmed.
    pub fn number(&self, v: f64) -> String {
        number(v, self.decimals)
    }

    /// A line width of `px` pixels in user units.
    fn width(&self, px: f32) -> String {
        number(f64::from(px) / self.pixels_per_unit(), self.decimals + 1)
    }
}

/// Pixels per unit of `view_box` shown at `size` (`meet`).
fn pixels_per_unit(view_box: [f64; 4], size: (u32, u32)) -> f64 {
    (f64::from(size.0) / view_box[2]).min(f64::from(size.1) / view_box[3])
}

/// Decimals that keep a thousandth of a pixel at `pixels_per_unit`, within 0..=9.
fn decimals_at(pixels_per_unit: f64) -> usize {
    let extra = if pixels_per_unit.is_finite() && pixels_per_unit > 0.0 {
        pixels_per_unit.log10().ceil()
    } else {
        0.0
    };
    (f64::from(PIXEL_DECIMALS) + extra).clamp(0.0, 9.0) as usize
}

/// `v` with `decimals` decimals, trailing zeros (and a trailing point) trimmed, `-0` as `0`:
/// a valid number in SVG and in JSON.
pub fn number(v: f64, decimals: usize) -> String {
    let v = if v.is_finite() { v } else { 0.0 };
    let mut s = format!("{v:.decimals$}");
    if s.contains('.') {
        let trimmed = s.trim_end_matches('0').trim_end_matches('.').len();
        s.truncate(trimmed);
    }
    if s == "-0" {
        s = "0".into();
    }
    s
}

/// `#rrggbb` of an RGB colour.
pub fn hex(rgb: [u8; 3]) -> String {
    format!("#{:02x}{:02x}{:02x}", rgb[0], rgb[1], rgb[2])
}

/// Text for an XML attribute or element: `&`, `<`, `>`, `"` escaped.
pub fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            _ => out.push(c),
        }
    }
    out
}

/// The unique edges of `triangles` chained into polylines (vertex index lists, each at least
/// two long): every edge in exactly one polyline, chains started at odd-degree vertices first
/// (in vertex order) so there are few of them, each going on along the unused edge to the
/// smallest vertex. Stroked with round joins and caps, the chains draw what the edges do.
pub fn edge_chains(triangles: &[Triangle]) -> Vec<Vec<usize>> {
    let edges = unique_edges(triangles);
    let n = edges.iter().map(|e| e[1] + 1).max().unwrap_or(0);
    // Adjacency as (neighbour, edge id), sorted by neighbour.
    let mut adjacent: Vec<Vec<(usize, usize)>> = vec![Vec::new(); n];
    for (k, &[a, b]) in edges.iter().enumerate() {
        adjacent[a].push((b, k));
        adjacent[b].push((a, k));
    }
    for list in &mut adjacent {
        list.sort_unstable();
    }
    let mut used = vec![false; edges.len()];
    let mut free: Vec<usize> = adjacent.iter().map(Vec::len).collect();
    let mut next = vec![0usize; n];
    let mut chains = Vec::new();
    let odd: Vec<usize> = (0..n).filter(|&v| free[v] % 2 == 1).collect();
    for start in odd.into_iter().chain(0..n) {
        while free[start] > 0 {
            let mut chain = vec![start];
            let mut at = start;
            loop {
                let list = &adjacent[at];
                while next[at] < list.len() && used[list[next[at]].1] {
                    next[at] += 1;
                }
                let Some(&(to, k)) = list.get(next[at]) else {
                    break;
                };
                used[k] = true;
                free[at] -= 1;
                free[to] -= 1;
                chain.push(to);
                at = to;
            }
            chains.push(chain);
        }
    }
    chains
}

/// A plane run ready to be written as vector pictures: the outline found on its first frame,
/// the wireframe's chains, the placed target's outline, the map into SVG coordinates and the
/// look (module docs).
#[derive(Clone, Debug)]
pub struct VectorScene {
    /// The frames' vertices in world coordinates (y up).
    frames: Vec<Vec<DVec2>>,
    /// Each frame's index and its time or iteration.
    times: Vec<(usize, Option<f64>, Option<usize>)>,
    /// The outline, oriented and grouped on the first frame; with colours, the outline of
    /// each colour group in turn.
    boundary: Boundary,
    /// With colours: the triangles by their end colours, the group each part of `boundary`
    /// outlines, and each frame's time fraction.
    colours: Option<PartColours>,
    /// The wireframe as polylines (empty without a wireframe).
    wire: Vec<Vec<usize>>,
    /// The `d` of the placed target's outline (without one: `None`).
    ghost: Option<String>,
    /// World to SVG.
    map: SvgMap,
    /// Colours and widths.
    style: Style,
    /// Frames per second of the animation.
    fps: f64,
}

/// The colours of a run's vector parts (module docs).
#[derive(Clone, Debug)]
struct PartColours {
    /// The triangles by their end colours.
    groups: ColourGroups,
    /// The group of each part of the outline.
    part_group: Vec<usize>,
    /// Each frame's time fraction ([`Trajectory::colour_time`]).
    times: Vec<f64>,
}

/// Why a run in space has no vector output (the reason of every refusal of `--format svg`
/// in 3D, from the command line to [`VectorScene::new`]).
pub const SVG_IS_2D: &str =
    "svg is for 2D runs only for now (this run is 3D); 3D runs support png,gif,html";

impl VectorScene {
    /// The vector form of `scene`, a plane run: in its input's coordinates when the
    /// trajectory has a [`Trajectory::view_box`], else in the pixels of the scene's view.
    /// Errors for a run in space (vector outputs are 2D only).
    pub fn new<D: RenderDim>(scene: &Scene<'_, D>) -> Result<VectorScene, String> {
        let viewport = D::viewport(&scene.view());
        VectorScene::with_map(scene, SvgMap::for_run(scene.trajectory(), &viewport))
    }

    /// The vector form of `scene` in the coordinates of `map` (e.g. the pixels of one cell of
    /// a comparison, [`SvgMap::pixels`] of the shared view resized). Errors for a run in space.
    pub fn with_map<D: RenderDim>(
        scene: &Scene<'_, D>,
        map: SvgMap,
    ) -> Result<VectorScene, String> {
        if D::DIM != 2 {
            return Err(SVG_IS_2D.to_string());
        }
        let trajectory = scene.trajectory();
        let plane = |v: &[D::Point]| -> Vec<DVec2> {
            v.iter()
                .map(|p| {
                    let c = p.coords();
                    DVec2::new(
                        c.first().copied().unwrap_or(0.0),
                        c.get(1).copied().unwrap_or(0.0),
                    )
                })
                .collect()
        };
        let frames: Vec<Vec<DVec2>> = trajectory
            .frames
            .iter()
            .map(|f| plane(&f.vertices))
            .collect();
        let times = trajectory
            .frames
            .iter()
            .map(|f| (f.index, f.t, f.iteration))
            .collect();
        let triangles = &trajectory.triangles;
        let colours = scene.colour_groups().map(|groups| PartColours {
            groups: groups.clone(),
            part_group: Vec::new(),
            times: (0..frames.len())
                .map(|k| trajectory.colour_time(k))
                .collect(),
        });
        let (boundary, colours) = match (colours, frames.first()) {
            (Some(mut colours), Some(first)) => {
                // Each colour group's own outline, groups in drawing order.
                let mut parts = Vec::new();
                for (k, group) in colours.groups.groups().iter().enumerate() {
                    let own: Vec<Triangle> =
                        group.triangles.iter().map(|&i| triangles[i]).collect();
                    for part in Boundary::of(first, &own).parts {
                        parts.push(part);
                        colours.part_group.push(k);
                    }
                }
                (Boundary { parts }, Some(colours))
            }
            (_, first) => (
                first
                    .map(|first| Boundary::of(first, triangles))
                    .unwrap_or_default(),
                None,
            ),
        };
        let style = scene.options().style;
        let wire = if style.wireframe && drawn(style.stroke_width) {
            edge_chains(triangles)
        } else {
            Vec::new()
        };
        let ghost = match scene.overlay() {
            Some(overlay) if drawn(style.outline_width) => {
                let outline = Boundary::of(overlay.vertices, triangles);
                let mut d = String::new();
                for ring in outline.loops() {
                    push_loop(&mut d, &map, overlay.vertices, ring, true);
                }
                (!d.is_empty()).then_some(d)
            }
            _ => None,
        };
        Ok(VectorScene {
            frames,
            times,
            boundary,
            colours,
            wire,
            ghost,
            map,
            style,
            fps: scene.options().fps,
        })
    }

    /// The map into SVG coordinates.
    pub fn map(&self) -> &SvgMap {
        &self.map
    }

    /// The number of frames.
    pub fn frame_count(&self) -> usize {
        self.frames.len()
    }

    /// The outline the frames are drawn with.
    pub fn boundary(&self) -> &Boundary {
        &self.boundary
    }

    /// The fill colour of part `part` at frame `frame` (its colour group's blend at the
    /// frame's time fraction); `None` for a run without colours, which fills every part in
    /// the style's colour, or an index out of range.
    pub fn part_colour(&self, frame: usize, part: usize) -> Option<Colour> {
        let c = self.colours.as_ref()?;
        let group = c.groups.groups().get(*c.part_group.get(part)?)?;
        Some(c.groups.group_at(group, *c.times.get(frame)?))
    }

    /// The `d` of part `part` at frame `frame`: one `M x y L x y … Z` per loop, outer loop
    /// first (empty for an index out of range).
    pub fn part_d(&self, frame: usize, part: usize) -> String {
        let mut d = String::new();
        if let (Some(v), Some(p)) = (self.frames.get(frame), self.boundary.parts.get(part)) {
            for ring in &p.loops {
                push_loop(&mut d, &self.map, v, ring, true);
            }
        }
        d
    }

    /// The `d` of every part at frame `frame`, parts one after the other.
    pub fn frame_d(&self, frame: usize) -> String {
        let parts: Vec<String> = (0..self.boundary.parts.len())
            .map(|p| self.part_d(frame, p))
            .collect();
        parts.join(" ")
    }

    /// The points of every loop of part `part` at frame `frame` in SVG coordinates, rounded as
    /// the `d` strings write them.
    pub fn part_loops(&self, frame: usize, part: usize) -> Vec<Vec<[String; 2]>> {
        let (Some(v), Some(p)) = (self.frames.get(frame), self.boundary.parts.get(part)) else {
            return Vec::new();
        };
        p.loops
            .iter()
            .map(|ring| {
                ring.iter()
                    .map(|&i| {
                        let q = self.map.apply(v.get(i).copied().unwrap_or(DVec2::ZERO));
                        [self.map.number(q.x), self.map.number(q.y)]
                    })
                    .collect()
            })
            .collect()
    }

    /// The `d` of the wireframe at frame `frame` (empty without one): each chain as
    /// `M x y l dx dy …`, to keep this, the longest path, short: the steps relative
    /// (differences of the rounded points, so nothing drifts), a hundredth of a pixel (one
    /// decimal fewer than the outlines: invisible in a line a pixel wide), leading zeros
    /// left out (`.25`, `-.5`, as SVG's path grammar allows).
    pub fn wire_d(&self, frame: usize) -> String {
        let mut d = String::new();
        let Some(v) = self.frames.get(frame) else {
            return d;
        };
        let decimals = self.map.decimals.saturating_sub(1);
        let scale = 10f64.powi(decimals as i32);
        // A point in whole units of the last decimal written.
        let at = |i: usize| {
            let q = self.map.apply(v.get(i).copied().unwrap_or(DVec2::ZERO));
            ((q.x * scale).round(), (q.y * scale).round())
        };
        let push = |d: &mut String, units: f64| {
            let text = number(units / scale, decimals);
            let text = match text.strip_prefix("0.") {
                Some(rest) => format!(".{rest}"),
                None => match text.strip_prefix("-0.") {
                    Some(rest) => format!("-.{rest}"),
                    None => text,
                },
            };
            if !(text.starts_with('-') || d.ends_with(['M', 'l'])) {
                d.push(' ');
            }
            d.push_str(&text);
        };
        for chain in &self.wire {
            let Some(&first) = chain.first() else {
                continue;
            };
            if !d.is_empty() {
                d.push(' ');
            }
            d.push('M');
            let mut last = at(first);
            push(&mut d, last.0);
            push(&mut d, last.1);
            for (k, &i) in chain.iter().enumerate().skip(1) {
                if k == 1 {
                    d.push('l');
                }
                let next = at(i);
                push(&mut d, next.0 - last.0);
                push(&mut d, next.1 - last.1);
                last = next;
            }
        }
        d
    }

    /// The `<svg …>` opening tag and the background.
    fn open(&self, out: &mut String) {
        let [x, y, w, h] = self.map.view_box.map(|v| self.map.number(v));
        let (pw, ph) = self.map.size;
        let _ = writeln!(
            out,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{pw}" height="{ph}" viewBox="{x} {y} {w} {h}">"#
        );
        let _ = writeln!(
            out,
            r#"<rect x="{x}" y="{y}" width="{w}" height="{h}" fill="{}"/>"#,
            hex(self.style.background)
        );
    }

    /// The attributes of a stroked line of `rgb` and `px` pixels.
    fn stroke(&self, rgb: [u8; 3], px: f32) -> String {
        format!(
            r#"fill="none" stroke="{}" stroke-width="{}" stroke-linecap="round" stroke-linejoin="round""#,
            hex(rgb),
            self.map.width(px)
        )
    }

    /// The attributes of the filled shape.
    fn fill(&self) -> String {
        format!(r#"fill="{}" fill-rule="nonzero""#, hex(self.style.fill))
    }

    /// The attributes of a part filled in `colour`: its `fill`, its `fill-opacity` when it
    /// is not opaque, the non-zero rule.
    fn fill_in(&self, colour: Colour) -> String {
        let mut out = format!(r#"fill="{}""#, colour.hex());
        if colour.a < 255 {
            let _ = write!(out, r#" fill-opacity="{}""#, opacity(colour));
        }
        out.push_str(r#" fill-rule="nonzero""#);
        out
    }

    /// `frames/frame_NNNNN.svg` of frame `frame`: background, target outline, the filled
    /// outline (all parts in one path, or with colours one path per colour group in its
    /// colour), the wireframe.
    pub fn frame_svg(&self, frame: usize) -> String {
        let mut out = String::new();
        self.open(&mut out);
        if let Some(ghost) = &self.ghost {
            let stroke = self.stroke(self.style.outline, self.style.outline_width);
            let _ = writeln!(out, r#"<path {stroke} d="{ghost}"/>"#);
        }
        if let Some(colours) = &self.colours {
            for (k, group) in colours.groups.groups().iter().enumerate() {
                let d: Vec<String> = (0..self.boundary.parts.len())
                    .filter(|&p| colours.part_group[p] == k)
                    .map(|p| self.part_d(frame, p))
                    .filter(|d| !d.is_empty())
                    .collect();
                if d.is_empty() {
                    continue;
                }
                let colour = colours
                    .groups
                    .group_at(group, colours.times.get(frame).copied().unwrap_or(0.0));
                let _ = writeln!(
                    out,
                    r#"<path {} d="{}"/>"#,
                    self.fill_in(colour),
                    d.join(" ")
                );
            }
        } else {
            let d = self.frame_d(frame);
            if !d.is_empty() {
                let _ = writeln!(out, r#"<path {} d="{d}"/>"#, self.fill());
            }
        }
        let wire = self.wire_d(frame);
        if !wire.is_empty() {
            let stroke = self.stroke(self.style.stroke, self.style.stroke_width);
            let _ = writeln!(out, r#"<path {stroke} d="{wire}"/>"#);
        }
        if let Some(tag) = self.tag(frame) {
            let _ = writeln!(out, "<text {}>{tag}</text>", self.tag_attributes());
        }
        out.push_str("</svg>\n");
        out
    }

    /// The corner tag of frame `frame` when it is extrapolated (its time outside [0, 1],
    /// docs/conventions.md §2): `t=1.30`, the text the PNG frames draw
    /// ([`crate::render::label::time_tag`]); `None` for any other frame.
    pub fn tag(&self, frame: usize) -> Option<String> {
        let (_, t, _) = self.times.get(frame)?;
        let t = (*t).filter(|t| !(0.0..=1.0).contains(t))?;
        Some(crate::render::label::time_tag(t))
    }

    /// The attributes of the corner tag's `<text>`: where the PNG frames draw it
    /// ([`crate::render::label::draw_corner_tag`]: inset by one font pixel from the top-left
    /// corner, glyphs 7 font pixels tall, the font pixel [`crate::render::label::tag_scale`]
    /// image pixels), in the wireframe's colour, a monospace font whose capitals are about as
    /// tall (10 font pixels to the em).
    fn tag_attributes(&self) -> String {
        let [x, y, _, _] = self.map.view_box;
        let font_pixel = f64::from(crate::render::label::tag_scale(self.map.size.1))
            / self.map.pixels_per_unit();
        let glyph = f64::from(crate::render::label::GLYPH_HEIGHT);
        format!(
            r#"x="{}" y="{}" font-family="monospace" font-size="{}" fill="{}""#,
            self.map.number(x + 2.0 * font_pixel),
            self.map.number(y + (2.0 + glyph) * font_pixel),
            self.map.number(10.0 * font_pixel),
            hex(self.style.stroke)
        )
    }

    /// The animation's length in seconds for `count` frames: `count / fps`.
    pub fn duration(&self, count: usize) -> f64 {
        count as f64 / self.fps
    }

    /// The animated elements (no `<svg>` around them) that play the frames `indices` in
    /// `duration` seconds, looping: the target outline, one path per part, the wireframe,
    /// each showing frame `indices[0]` until the animation runs (e.g. in a viewer without
    /// SMIL).
    pub fn animated_body(&self, indices: &[usize], duration: f64) -> String {
        let mut out = String::new();
        if let Some(ghost) = &self.ghost {
            let stroke = self.stroke(self.style.outline, self.style.outline_width);
            let _ = writeln!(out, r#"<path {stroke} d="{ghost}"/>"#);
        }
        let first = indices.first().copied().unwrap_or(0);
        let dur = number(duration, 6);
        let animate = |out: &mut String,
                       attributes: &str,
                       d: &dyn Fn(usize) -> String,
                       extra: &str| {
            let _ = write!(
                out,
                r#"<path {attributes} d="{}"><animate attributeName="d" dur="{dur}s" repeatCount="indefinite" calcMode="discrete" values=""#,
                d(first)
            );
            for (k, &i) in indices.iter().enumerate() {
                if k > 0 {
                    out.push(';');
                }
                out.push_str(&d(i));
            }
            out.push_str("\"/>");
            out.push_str(extra);
            out.push_str("</path>\n");
        };
        // The `<animate>` of attribute `name` through `values` of the frames, when they change.
        let changing = |name: &str, values: Vec<String>| {
            if values.windows(2).all(|w| w[0] == w[1]) {
                return String::new();
            }
            format!(
                r#"<animate attributeName="{name}" dur="{dur}s" repeatCount="indefinite" calcMode="discrete" values="{}"/>"#,
                values.join(";")
            )
        };
        for part in 0..self.boundary.parts.len() {
            if self.colours.is_some() {
                let colours: Vec<Colour> = indices
                    .iter()
                    .filter_map(|&i| self.part_colour(i, part))
                    .collect();
                let start = colours.first().copied().unwrap_or(Colour::rgb(0, 0, 0));
                let mut extra = changing("fill", colours.iter().map(Colour::hex).collect());
                extra.push_str(&changing(
                    "fill-opacity",
                    colours.iter().map(|&c| opacity(c)).collect(),
                ));
                animate(
                    &mut out,
                    &self.fill_in(start),
                    &|i| self.part_d(i, part),
                    &extra,
                );
            } else {
                animate(&mut out, &self.fill(), &|i| self.part_d(i, part), "");
            }
        }
        if !self.wire.is_empty() {
            let stroke = self.stroke(self.style.stroke, self.style.stroke_width);
            animate(&mut out, &stroke, &|i| self.wire_d(i), "");
        }
        // Each extrapolated frame's tag, visible during that frame only (and, before the
        // animation runs, when it is the first frame).
        let n = indices.len();
        for (k, &i) in indices.iter().enumerate() {
            let Some(tag) = self.tag(i) else {
                continue;
            };
            let mut values = Vec::new();
            let mut times = Vec::new();
            if k > 0 {
                values.push("hidden");
                times.push(0.0);
            }
            values.push("visible");
            times.push(k as f64 / n as f64);
            if k + 1 < n {
                values.push("hidden");
                times.push((k + 1) as f64 / n as f64);
            }
            let times: Vec<String> = times.iter().map(|t| number(*t, 6)).collect();
            let _ = writeln!(
                out,
                r#"<text {} visibility="{}">{tag}<animate attributeName="visibility" dur="{dur}s" repeatCount="indefinite" calcMode="discrete" values="{}" keyTimes="{}"/></text>"#,
                self.tag_attributes(),
                if k == 0 { "visible" } else { "hidden" },
                values.join(";"),
                times.join(";")
            );
        }
        out
    }

    /// `morph.svg`: every frame in order at the run's frame rate, looping, with the look of
    /// the frames (SMIL `<animate>` of each path's `d`, `calcMode="discrete"`: exactly the
    /// frames, each for 1/fps seconds).
    pub fn morph_svg(&self) -> String {
        let indices: Vec<usize> = (0..self.frames.len()).collect();
        let mut out = String::new();
        self.open(&mut out);
        out.push_str(&self.animated_body(&indices, self.duration(indices.len())));
        out.push_str("</svg>\n");
        out
    }

    /// `paths.json`: the coordinates (`"coordinates"`, `"viewBox"`, `"size"`), `"fps"`, and
    /// per frame its `"index"`, `"t"` or `"iteration"`, and per part its `"d"` and its
    /// `"loops"` as point lists (the numbers of the `d`), as one line of JSON per frame.
    pub fn paths_json(&self) -> String {
        let [x, y, w, h] = self.map.view_box.map(|v| self.map.number(v));
        let (pw, ph) = self.map.size;
        let fps = serde_json::to_string(&self.fps).unwrap_or_else(|_| "0".into());
        let mut out = format!(
            "{{\"coordinates\":\"{}\",\"viewBox\":[{x},{y},{w},{h}],\"size\":[{pw},{ph}],\"fps\":{fps},\"frames\":[",
            self.map.coordinates.name()
        );
        for (k, &(index, t, iteration)) in self.times.iter().enumerate() {
            out.push_str(if k == 0 { "\n" } else { ",\n" });
            let _ = write!(out, "{{\"index\":{index}");
            if let Some(t) = t.filter(|t| t.is_finite()) {
                let _ = write!(
                    out,
                    ",\"t\":{}",
                    serde_json::to_string(&t).unwrap_or_else(|_| "0".into())
                );
            }
            if let Some(iteration) = iteration {
                let _ = write!(out, ",\"iteration\":{iteration}");
            }
            out.push_str(",\"parts\":[");
            for part in 0..self.boundary.parts.len() {
                if part > 0 {
                    out.push(',');
                }
                let _ = write!(out, "{{\"d\":\"{}\",", self.part_d(k, part));
                if let Some(c) = self.part_colour(k, part) {
                    let _ = write!(out, "\"fill\":\"{}\",\"opacity\":{},", c.hex(), opacity(c));
                }
                out.push_str("\"loops\":[");
                for (r, ring) in self.part_loops(k, part).iter().enumerate() {
                    if r > 0 {
                        out.push(',');
                    }
                    out.push('[');
                    for (j, [px, py]) in ring.iter().enumerate() {
                        if j > 0 {
                            out.push(',');
                        }
                        let _ = write!(out, "[{px},{py}]");
                    }
                    out.push(']');
                }
                out.push_str("]}");
            }
            out.push_str("]}");
        }
        out.push_str("\n]}\n");
        out
    }
}

/// A colour's opacity as SVG and `paths.json` write it: three decimals, trailing zeros
/// trimmed (`1` when opaque).
fn opacity(c: Colour) -> String {
    number(c.opacity(), 3)
}

/// True for a line width that draws something.
fn drawn(width: f32) -> bool {
    width > 0.0 && width.is_finite()
}

/// Appends `M x y L x y …` of `ring`'s points of `vertices` (then `Z` when `close`), after a
/// space when `d` is not empty.
fn push_loop(d: &mut String, map: &SvgMap, vertices: &[DVec2], ring: &[usize], close: bool) {
    if ring.is_empty() {
        return;
    }
    if !d.is_empty() {
        d.push(' ');
    }
    for (k, &i) in ring.iter().enumerate() {
        let q = map.apply(vertices.get(i).copied().unwrap_or(DVec2::ZERO));
        d.push_str(match k {
            0 => "M",
            1 => " L",
            _ => " ",
        });
        let _ = write!(d, "{} {}", map.number(q.x), map.number(q.y));
    }
    if close {
        d.push_str(" Z");
    }
}

#[cfg(test)]
mod tests;
