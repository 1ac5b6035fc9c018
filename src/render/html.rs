//! The HTML viewer (`morph.html`, `compare.html`; docs/formats.md, "morph.html"): one
//! self-contained page that plays, scrubs and steps through a run's frames in any browser,
//! with no network access and no external script, style or font.
//!
//! The page is the template `viewer.html` beside this file with the run's data embedded as
//! JSON in a `<script type="application/json">`. Each [`Panel`] holds one run drawn at the
//! PNG frames' size and in their view, so a picture of frame k in the page is frame k's PNG:
//! every position is already mapped to the PNG's pixel frame
//! ([`crate::render::plane::Viewport::to_pixel`], rounded to 1/100 px). In the plane a frame
//! is its vertex positions; the page fills the outline loops of the mesh
//! ([`Boundary::of`] on the first frame) with the non-zero rule, strokes the triangles'
//! unique edges as the wireframe and the placed target's outline under it, in the
//! [`crate::render::plane::Style`]'s colours and widths; a run with colours
//! ([`crate::record::colours`]) has each colour group's loops instead, filled in order in the
//! group's colour at each frame. In space the faces are projected,
//! shaded and depth-sorted here, with the PNG renderer's own code
//! ([`crate::render::space`]): a frame is its vertices' pixel positions, the faces' drawing
//! order (back to front) and each face's colour; the page grows each face by the same half
//! pixel and draws them in that order. Simulations add their energy log (total, each term
//! and the Procrustes distance), drawn by the page as curves beside the shape with a marker
//! at the current frame's iteration. An extrapolated frame (time outside [0, 1]) carries its
//! corner tag (`t=1.30`, as the PNG frames draw it), shown beside the frame readout.
//!
//! Everything is in memory (a `String`); the write layer writes it. Output is deterministic:
//! data in fixed order, numbers rounded before printing.

use glam::{DVec2, DVec3};
use serde::Serialize;

use crate::math::dim::{Plane, Space};
use crate::mesh::boundary::Boundary;
use crate::mesh::pair::Triangle;
use crate::mesh::topology::unique_edges;
use crate::method::energy::TERMS;
use crate::record::colours::css;
use crate::record::log::LogRow;
use crate::record::terms::Terms;
use crate::record::trajectory::Trajectory;
use crate::render::distortion::colour;
use crate::render::plane::{Style, Viewport, project};
use crate::render::plot::{PROCRUSTES_COLOUR, TOTAL_COLOUR};
use crate::render::scene::Scene;
use crate::render::space::{MAX_MITER, SEAM_GROWTH, distortion, plane_points, shaded_faces};
use crate::render::vector::{escape, hex};

/// The page around the data: markup, style and script, with `{{TITLE}}` and `{{DATA}}` to
/// fill in.
const TEMPLATE: &str = include_str!("viewer.html");

/// The most energy-log rows a page embeds; longer logs are thinned to this many evenly
/// spaced rows, first and last kept.
pub const MAX_ENERGY_ROWS: usize = 1500;

/// `x` rounded to 1/100 (a pixel position), `None` when not finite.
fn centi(x: f64) -> Option<f64> {
    x.is_finite().then(|| (x * 100.0).round() / 100.0)
}

/// `x` to 4 significant digits (an energy), `None` when not finite.
fn significant(x: f64) -> Option<f64> {
    if !x.is_finite() {
        return None;
    }
    Some(format!("{x:.3e}").parse().unwrap_or(x))
}

/// The pixel positions of `points` (in the picture plane, y up) through `viewport`, flattened
/// to `[x0, y0, x1, y1, …]` and rounded; a point that is not finite or maps beyond
/// [`crate::render::plane::PIXEL_LIMIT`] ([`project`]) is a pair of nulls, as the PNG renderer leaves it out.
fn pixels(points: &[DVec2], viewport: &Viewport) -> Vec<Option<f64>> {
    project(points, viewport)
        .into_iter()
        .flat_map(|p| match p {
            Some((x, y)) => [centi(f64::from(x)), centi(f64::from(y))],
            None => [None, None],
        })
        .collect()
}

/// The drawing style as the page reads it.
#[derive(Clone, Debug, Serialize)]
struct PageStyle {
    background: String,
    fill: String,
    stroke: String,
    stroke_width: f32,
    outline: String,
    outline_width: f32,
    wireframe: bool,
}

impl PageStyle {
    fn of(style: &Style) -> PageStyle {
        let width = |w: f32| if w > 0.0 && w.is_finite() { w } else { 0.0 };
        PageStyle {
            background: hex(style.background),
            fill: hex(style.fill),
            stroke: hex(style.stroke),
            stroke_width: width(style.stroke_width),
            outline: hex(style.outline),
            outline_width: width(style.outline_width),
            wireframe: style.wireframe,
        }
    }
}

/// The placed target's outline: its points in pixels and the segments between them.
#[derive(Clone, Debug, Serialize)]
struct Outline {
    points: Vec<Option<f64>>,
    edges: Vec<[usize; 2]>,
}

/// One frame of a panel.
#[derive(Clone, Debug, Serialize)]
struct PageFrame {
    /// Interpolation time.
    #[serde(skip_serializing_if = "Option::is_none")]
    t: Option<f64>,
    /// An extrapolated frame's corner tag (`t=1.30`, [`crate::render::label::time_tag`]),
    /// shown beside the frame readout; left out for every other frame.
    #[serde(skip_serializing_if = "Option::is_none")]
    tag: Option<String>,
    /// Simulator iteration.
    #[serde(skip_serializing_if = "Option::is_none")]
    iteration: Option<usize>,
    /// Every vertex's pixel position, flattened.
    points: Vec<Option<f64>>,
    /// Space: the faces to draw, back to front.
    #[serde(skip_serializing_if = "Option::is_none")]
    order: Option<Vec<usize>>,
    /// Space: each drawn face's colour as 0xRRGGBB, in `order`.
    #[serde(skip_serializing_if = "Option::is_none")]
    colours: Option<Vec<u32>>,
    /// Plane with colours: each colour group's fill at this frame, as CSS `#rrggbb` (or
    /// `#rrggbbaa` when not opaque), in the order of the panel's `fills`.
    #[serde(skip_serializing_if = "Option::is_none")]
    fill: Option<Vec<String>>,
}

/// The energy log as curves: one series per quantity over the rows' iterations.
#[derive(Clone, Debug, Serialize)]
struct Energy {
    iterations: Vec<usize>,
    series: Vec<Series>,
}

/// One curve of the energy plot.
#[derive(Clone, Debug, Serialize)]
struct Series {
    name: &'static str,
    colour: String,
    width: f32,
    dashed: bool,
    values: Vec<Option<f64>>,
}

/// One run as the page draws it: its frames in the PNG frames' pixel frame, how they are
/// drawn, and optionally its energy curves (module docs). Build it with [`plane_panel`] or
/// [`space_panel`] (or [`crate::render::scene::RenderDim::html_panel`] for either).
#[derive(Clone, Debug, Serialize)]
pub struct Panel {
    label: String,
    kind: &'static str,
    width: u32,
    height: u32,
    style: PageStyle,
    /// Plane: the outline loops (vertex indices) filled with the non-zero rule.
    #[serde(skip_serializing_if = "Option::is_none")]
    loops: Option<Vec<Vec<usize>>>,
    /// Plane with colours (instead of `loops`): each colour group's outline loops, drawn in
    /// order, each filled with the non-zero rule in the frame's `fill` of its group.
    #[serde(skip_serializing_if = "Option::is_none")]
    fills: Option<Vec<Vec<Vec<usize>>>>,
    /// Plane: the wireframe's edges; space: empty (each face is stroked).
    edges: Vec<[usize; 2]>,
    /// Space: the faces.
    #[serde(skip_serializing_if = "Option::is_none")]
    triangles: Option<Vec<Triangle>>,
    /// Space: how far faces are grown (px) and the most a corner moves (× growth).
    #[serde(skip_serializing_if = "Option::is_none")]
    growth: Option<[f32; 2]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    target: Option<Outline>,
    frames: Vec<PageFrame>,
    #[serde(skip_serializing_if = "Option::is_none")]
    energy: Option<Energy>,
}

/// The frame times and iterations of `trajectory`, with `points` and (space) the faces.
fn page_frames<P>(
    trajectory: &Trajectory<P>,
    per_frame: impl Fn(&[P]) -> (Vec<Option<f64>>, Option<(Vec<usize>, Vec<u32>)>),
) -> Vec<PageFrame> {
    trajectory
        .frames
        .iter()
        .map(|f| {
            let (points, faces) = per_frame(&f.vertices);
            let (order, colours) = faces.unzip();
            PageFrame {
                fill: None,
                t: f.t.and_then(significant),
                tag: f
                    .t
                    .filter(|_| f.extrapolated())
                    .map(crate::render::label::time_tag),
                iteration: f.iteration,
                points,
                order,
                colours,
            }
        })
        .collect()
}

/// The placed target's outline of `scene` in pixels (with `target_outline`).
fn target_outline<D: crate::render::scene::RenderDim>(
    scene: &Scene<'_, D>,
    viewport: &Viewport,
) -> Option<Outline> {
    scene.overlay().map(|o| Outline {
        points: pixels(o.vertices, viewport),
        edges: o.edges.to_vec(),
    })
}

/// The panel of a run in the plane: the mesh's outline loops (found on the first frame), its
/// unique edges, the placed target's boundary and every frame's vertices, in the scene's view.
pub fn plane_panel(scene: &Scene<'_, Plane>) -> Panel {
    let trajectory = scene.trajectory();
    let viewport = scene.view();
    let triangles = &trajectory.triangles;
    let source = trajectory
        .frames
        .first()
        .map_or(trajectory.target.as_slice(), |f| f.vertices.as_slice());
    let loops_of = |triangles: &[Triangle]| -> Vec<Vec<usize>> {
        Boundary::of(source, triangles)
            .loops()
            .map(<[usize]>::to_vec)
            .collect()
    };
    let mut frames = page_frames(trajectory, |v: &[DVec2]| (pixels(v, &viewport), None));
    let (loops, fills) = match scene.colour_groups() {
        None => (Some(loops_of(triangles)), None),
        Some(groups) => {
            let fills = groups
                .groups()
                .iter()
                .map(|g| {
                    loops_of(
                        &g.triangles
                            .iter()
                            .map(|&k| triangles[k])
                            .collect::<Vec<_>>(),
                    )
                })
                .collect();
            for (k, frame) in frames.iter_mut().enumerate() {
                let at = groups.at(trajectory.colour_time(k));
                frame.fill = Some(at.iter().map(css).collect());
            }
            (None, Some(fills))
        }
    };
    Panel {
        label: String::new(),
        kind: "plane",
        width: viewport.width(),
        height: viewport.height(),
        style: PageStyle::of(&scene.options().style),
        loops,
        fills,
        edges: unique_edges(triangles),
        triangles: None,
        growth: None,
        target: target_outline(scene, &viewport),
        frames,
        energy: None,
    }
}

/// The panel of a run in space: every frame's faces projected, shaded and sorted back to
/// front exactly as the PNG renderer does ([`crate::render::space::render_frame`], with the
/// scene's camera, shading and distortion colours), and the placed target's silhouette.
pub fn space_panel(scene: &Scene<'_, Space>) -> Panel {
    let trajectory = scene.trajectory();
    let view = scene.view();
    let viewport = view.viewport();
    let style = scene.options().style;
    let shading = *scene.shading();
    let triangles = &trajectory.triangles;
    let frame = |v: &[DVec3]| {
        let colours: Option<Vec<[u8; 3]>> = scene.distortion_scale().map(|(measure, max)| {
            distortion(v, &trajectory.target, triangles, measure)
                .into_iter()
                .map(|d| colour(d, max))
                .collect()
        });
        let faces = shaded_faces(v, triangles, colours.as_deref(), &view, &style, &shading);
        let order = faces.iter().map(|f| f.index).collect();
        let rgb = faces
            .iter()
            .map(|f| {
                let [r, g, b] = f.rgb.map(u32::from);
                (r << 16) | (g << 8) | b
            })
            .collect();
        (
            pixels(&plane_points(v, &view), &viewport),
            Some((order, rgb)),
        )
    };
    Panel {
        label: String::new(),
        kind: "space",
        width: viewport.width(),
        height: viewport.height(),
        style: PageStyle::of(&style),
        loops: None,
        fills: None,
        edges: Vec::new(),
        triangles: Some(triangles.clone()),
        growth: Some([SEAM_GROWTH, MAX_MITER]),
        target: target_outline(scene, &viewport),
        frames: page_frames(trajectory, frame),
        energy: None,
    }
}

/// The energy rows a run's frames carry (a `morph render` of a simulation has no log, but its
/// frames have their iteration and energy); the Procrustes distance is not known there.
pub fn frame_energies<P>(trajectory: &Trajectory<P>) -> Vec<LogRow> {
    trajectory
        .frames
        .iter()
        .filter_map(|f| {
            Some(LogRow {
                iteration: f.iteration?,
                terms: f.energy?,
                procrustes: f64::NAN,
            })
        })
        .collect()
}

/// Up to [`MAX_ENERGY_ROWS`] rows of `log`, evenly spread, first and last kept.
fn thinned(log: &[LogRow]) -> Vec<&LogRow> {
    let n = log.len();
    if n <= MAX_ENERGY_ROWS {
        return log.iter().collect();
    }
    let m = MAX_ENERGY_ROWS;
    let mut picked: Vec<usize> = (0..m).map(|k| k * (n - 1) / (m - 1)).collect();
    picked.dedup();
    picked.into_iter().map(|i| &log[i]).collect()
}

impl Panel {
    /// The same panel with a caption (a compared method's name).
    pub fn with_label(mut self, label: impl Into<String>) -> Panel {
        self.label = label.into();
        self
    }

    /// The same panel with energy curves from `log` (nothing when it is empty): the total,
    /// every term of the registry that has a value in the log ([`TERMS`]) and the Procrustes
    /// distance when it is known, in the energy plot's colours.
    pub fn with_energy(mut self, log: &[LogRow]) -> Panel {
        if log.is_empty() {
            self.energy = None;
            return self;
        }
        let rows = thinned(log);
        let column = |value: &dyn Fn(&LogRow) -> f64| -> Vec<Option<f64>> {
            rows.iter().map(|r| significant(value(r))).collect()
        };
        let mut series = vec![Series {
            name: "total",
            colour: hex(TOTAL_COLOUR),
            width: 2.5,
            dashed: false,
            values: column(&|r| r.terms.total),
        }];
        for term in TERMS {
            let value = term.value;
            let get = |t: &Terms| value(t);
            if rows.iter().any(|r| get(&r.terms).is_some()) {
                series.push(Series {
                    name: term.label,
                    colour: hex(term.colour),
                    width: 1.5,
                    dashed: false,
                    values: column(&|r| get(&r.terms).unwrap_or(f64::NAN)),
                });
            }
        }
        if rows.iter().any(|r| r.procrustes.is_finite()) {
            series.push(Series {
                name: "procrustes",
                colour: hex(PROCRUSTES_COLOUR),
                width: 1.5,
                dashed: true,
                values: column(&|r| r.procrustes),
            });
        }
        self.energy = Some(Energy {
            iterations: rows.iter().map(|r| r.iteration).collect(),
            series,
        });
        self
    }

    /// The number of frames.
    pub fn frame_count(&self) -> usize {
        self.frames.len()
    }

    /// Whether energy curves are drawn.
    pub fn has_energy(&self) -> bool {
        self.energy.is_some()
    }
}

/// The page's data: the panels and the playback rate.
#[derive(Serialize)]
struct Data<'a> {
    title: &'a str,
    fps: f64,
    panels: &'a [Panel],
}

/// The whole page: `panels` side by side on one time slider (one panel for a run, one per
/// method for a comparison), played at `fps` frames per second at speed 1, titled `title`.
/// A panel with fewer frames than the longest shows at slider step s of S its frame
/// ⌊s · (n − 1) / S⌋, so all panels start and end together.
pub fn viewer(title: &str, panels: &[Panel], fps: f64) -> String {
    let data = Data {
        title,
        fps: if fps.is_finite() && fps > 0.0 {
            fps
        } else {
            crate::render::scene::RenderOptions::DEFAULT_FPS
        },
        panels,
    };
    // Plain structs of numbers and strings always serialise; `<` only occurs inside JSON
    // strings, where `\u003c` means the same, so the script element cannot be closed early.
    let json = serde_json::to_string(&data)
        .unwrap_or_default()
        .replace('<', "\\u003c");
    // The title goes only into the markup before the data, so neither can be mistaken for
    // the other's placeholder.
    let (head, tail) = TEMPLATE.split_once("{{DATA}}").unwrap_or((TEMPLATE, ""));
    let mut page = head.replace("{{TITLE}}", &escape(title));
    page.push_str(&json);
    page.push_str(tail);
    page
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::scene::RenderOptions;
    use serde_json::json;

    /// bar-bend-90 interpolated over `frames` frames.
    fn small_run(frames: usize) -> Trajectory {
        crate::method::interpolate::example_run("bar-bend-90", frames)
    }

    /// The JSON embedded in a page.
    fn embedded(page: &str) -> serde_json::Value {
        let start = page.find("id=\"data\">").expect("data script") + "id=\"data\">".len();
        let end = start + page[start..].find("</script>").expect("script end");
        serde_json::from_str(&page[start..end]).expect("valid JSON")
    }

    #[test]
    fn plane_points_are_the_viewports_pixels() {
        let trajectory = small_run(4);
        let options = RenderOptions {
            width: 200,
            height: 120,
            ..RenderOptions::default()
        };
        let scene = Scene::<Plane>::new(&trajectory, &options);
        let page = viewer("bar <test>", &[plane_panel(&scene)], 25.0);
        assert!(!page.contains("{{DATA}}") && page.contains("bar &lt;test&gt;"));
        // nothing to fetch: no external reference, and a policy that forbids any load
        assert!(!page.contains("https://") && !page.contains("src=\"") && !page.contains("<link"));
        assert!(page.contains("default-src 'none'"));
        let data = embedded(&page);
        let panel = &data["panels"][0];
        assert_eq!(
            (&panel["width"], &panel["height"]),
            (&json!(200), &json!(120))
        );
        let vp = scene.view();
        for (k, frame) in trajectory.frames.iter().enumerate() {
            let points = panel["frames"][k]["points"].as_array().expect("points");
            assert_eq!(points.len(), 2 * frame.vertices.len());
            for (i, &p) in frame.vertices.iter().enumerate() {
                let (x, y) = vp.to_pixel(p);
                let got = (
                    points[2 * i].as_f64().expect("x"),
                    points[2 * i + 1].as_f64().expect("y"),
                );
                assert!((got.0 - f64::from(x)).abs() <= 0.005 + 1e-9);
                assert!((got.1 - f64::from(y)).abs() <= 0.005 + 1e-9);
            }
        }
        // one loop (the bar has no hole) through every boundary vertex; every edge once
        let loops = panel["loops"].as_array().expect("loops");
        assert_eq!(loops.len(), 1);
        let boundary = crate::mesh::topology::boundary_edges(&trajectory.triangles);
        assert_eq!(loops[0].as_array().expect("loop").len(), boundary.len());
        let edges = panel["edges"].as_array().expect("edges").len();
        // Euler: E = V + F − 1 for a disk
        assert_eq!(
            edges,
            trajectory.frames[0].vertices.len() + trajectory.triangles.len() - 1
        );
        assert_eq!(panel["style"]["fill"], hex(options.style.fill));
    }

    #[test]
    fn energy_curves_follow_the_log_and_long_logs_are_thinned() {
        let trajectory = small_run(2);
        let scene = Scene::<Plane>::new(&trajectory, &RenderOptions::default());
        let row = |i: usize| LogRow {
            iteration: i,
            terms: Terms {
                total: 1.0 / (1.0 + i as f64),
                shape: 0.5,
                edge: 0.25,
                area: 0.0,
                centroid: 0.125,
                volume: None,
            },
            procrustes: 0.3,
        };
        let log: Vec<LogRow> = (0..5000).map(row).collect();
        let panel = plane_panel(&scene).with_energy(&log);
        let data = embedded(&viewer("t", &[panel], 25.0));
        let energy = &data["panels"][0]["energy"];
        let iterations = energy["iterations"].as_array().expect("iterations");
        assert_eq!(iterations.len(), MAX_ENERGY_ROWS);
        assert_eq!(iterations[0], 0);
        assert_eq!(iterations[MAX_ENERGY_ROWS - 1], 4999);
        let names: Vec<&str> = energy["series"]
            .as_array()
            .expect("series")
            .iter()
            .map(|s| s["name"].as_str().expect("name"))
            .collect();
        // the plane's terms, no volume
        assert_eq!(
            names,
            ["total", "shape", "edge", "area", "centroid", "procrustes"]
        );
        let total = &energy["series"][0]["values"];
        for (k, it) in iterations.iter().enumerate() {
            let i = it.as_u64().expect("int") as f64;
            let v = total[k].as_f64().expect("value");
            assert!((v - 1.0 / (1.0 + i)).abs() <= 1e-3 * v);
        }
        assert!(!plane_panel(&scene).with_energy(&[]).has_energy());
    }

    #[test]
    fn space_faces_are_every_drawable_face_once() {
        let pair = crate::input::builtin::space_example("tube-bend-90").expect("built-in pair");
        let options = crate::method::interpolate::InterpolateOptions {
            frames: 3,
            ..Default::default()
        };
        let trajectory = crate::method::interpolate::interpolate(&pair, &options)
            .expect("interpolates")
            .trajectory;
        let render = RenderOptions {
            width: 96,
            height: 64,
            ..RenderOptions::default()
        };
        let scene = Scene::<Space>::new(
            &trajectory,
            &render,
            &crate::render::space::Camera::default(),
        );
        let panel = space_panel(&scene);
        assert_eq!(panel.frame_count(), 3);
        for frame in &panel.frames {
            let order = frame.order.as_ref().expect("order");
            let mut sorted = order.clone();
            sorted.sort_unstable();
            sorted.dedup();
            assert_eq!(sorted.len(), order.len());
            assert!(order.len() <= trajectory.triangles.len() && !order.is_empty());
            assert_eq!(frame.colours.as_ref().map(Vec::len), Some(order.len()));
        }
    }
}
