//! Tests of the vector pictures against independent computations: the SVG frames rasterised
//! by resvg against the PNG frames, `paths.json`'s `d` strings parsed back by svgtypes against
//! the frames' boundary, `morph.svg` read by usvg and roxmltree, and a run from real SVG files
//! against the input file's own path as usvg reads it.

use super::*;
use crate::math::dim::Plane;
use crate::mesh::topology::boundary_edges;
use crate::render::scene::RenderOptions;
use tiny_skia::Pixmap;

/// An interpolation of a built-in example over `frames` frames.
fn run(example: &str, frames: usize) -> Trajectory {
    crate::method::interpolate::example_run(example, frames)
}

fn options(width: u32, height: u32, wireframe: bool) -> RenderOptions {
    let mut o = RenderOptions {
        width,
        height,
        ..RenderOptions::default()
    };
    o.style.wireframe = wireframe;
    o
}

/// The SVG drawn by resvg at its own size.
fn rasterise(svg: &str) -> Pixmap {
    let tree = usvg::Tree::from_str(svg, &usvg::Options::default()).expect("usvg parses it");
    let size = tree.size().to_int_size();
    let mut pixmap = Pixmap::new(size.width(), size.height()).expect("size");
    resvg::render(
        &tree,
        tiny_skia::Transform::identity(),
        &mut pixmap.as_mut(),
    );
    pixmap
}

/// The fraction of pixels whose channels all differ by at most `levels`, and the largest
/// difference.
fn agreement(a: &Pixmap, b: &Pixmap, levels: u8) -> (f64, u8) {
    assert_eq!((a.width(), a.height()), (b.width(), b.height()));
    let mut close = 0usize;
    let mut worst = 0u8;
    for (p, q) in a.pixels().iter().zip(b.pixels()) {
        let d = [
            p.red().abs_diff(q.red()),
            p.green().abs_diff(q.green()),
            p.blue().abs_diff(q.blue()),
            p.alpha().abs_diff(q.alpha()),
        ];
        let m = d.into_iter().max().unwrap_or(0);
        worst = worst.max(m);
        close += usize::from(m <= levels);
    }
    (close as f64 / a.pixels().len() as f64, worst)
}

/// How many pixels have exactly colour `rgb` (opaque).
fn count_colour(p: &Pixmap, rgb: [u8; 3]) -> usize {
    p.pixels()
        .iter()
        .filter(|c| [c.red(), c.green(), c.blue(), c.alpha()] == [rgb[0], rgb[1], rgb[2], 255])
        .count()
}

/// Points of `d` (absolute M, L, Z only), one list per subpath.
fn subpaths(d: &str) -> Vec<Vec<DVec2>> {
    use svgtypes::PathSegment as S;
    let mut out: Vec<Vec<DVec2>> = Vec::new();
    for segment in svgtypes::PathParser::from(d) {
        match segment.expect("a valid path") {
            S::MoveTo { abs: true, x, y } => out.push(vec![DVec2::new(x, y)]),
            S::LineTo { abs: true, x, y } => {
                out.last_mut().expect("after M").push(DVec2::new(x, y))
            }
            S::ClosePath { .. } => {}
            other => panic!("unexpected segment {other:?}"),
        }
    }
    out
}

/// Below this fraction of pixels within [`LEVELS`] of the PNG a frame fails.
const CLOSE_FRACTION: f64 = 0.99;
/// Levels (of 255) a pixel may differ by and still count as close.
const LEVELS: u8 = 16;

#[test]
fn svg_frames_rasterise_onto_the_png_frames() {
    let out = std::env::var("SHAPEMORPH_SVG_OUT").ok();
    for (example, size) in [("bar-bend-180", (160, 120)), ("figure-arm", (128, 128))] {
        let trajectory = run(example, 5);
        for wireframe in [false, true] {
            let render = options(size.0, size.1, wireframe);
            let scene = Scene::<Plane>::new(&trajectory, &render);
            let vector = VectorScene::new(&scene).expect("2D");
            assert_eq!(vector.map().coordinates(), Coordinates::Pixels);
            let pngs = scene.frames();
            for (k, png) in pngs.iter().enumerate() {
                let svg = vector.frame_svg(k);
                let raster = rasterise(&svg);
                let (close, worst) = agreement(&raster, png, LEVELS);
                assert!(
                    close >= CLOSE_FRACTION,
                    "{example} wireframe={wireframe} frame {k}: {close} within {LEVELS} (worst {worst})"
                );
                // Not blank: the fill colour covers a good part of both pictures.
                let fill = count_colour(&raster, render.style.fill);
                assert!(
                    fill > raster.pixels().len() / 50,
                    "{example} frame {k}: {fill}"
                );
                if let (Some(dir), true, 2) = (&out, wireframe, k) {
                    raster
                        .save_png(format!("{dir}/{example}-svg.png"))
                        .expect("saved");
                    png.save_png(format!("{dir}/{example}-png.png"))
                        .expect("saved");
                }
            }
        }
    }
}

#[test]
fn paths_json_round_trips_to_the_frames_boundary() {
    let trajectory = run("bar-bend-180", 7);
    let render = options(200, 150, true);
    let scene = Scene::<Plane>::new(&trajectory, &render);
    let vector = VectorScene::new(&scene).expect("2D");
    let json: serde_json::Value =
        serde_json::from_str(&vector.paths_json()).expect("paths.json is JSON");
    assert_eq!(json["coordinates"], "pixels");
    assert_eq!(json["viewBox"], serde_json::json!([0, 0, 200, 150]));
    assert_eq!(json["size"], serde_json::json!([200, 150]));
    assert_eq!(json["fps"].as_f64(), Some(render.fps));
    let frames = json["frames"].as_array().expect("frames");
    assert_eq!(frames.len(), trajectory.frames.len());
    // Independently: the boundary edges of the triangles (edges of exactly one triangle).
    let mut want_edges = boundary_edges(&trajectory.triangles);
    want_edges.sort_unstable();
    let viewport = scene.view();
    for (k, (frame, written)) in trajectory.frames.iter().zip(frames).enumerate() {
        assert_eq!(written["index"].as_u64(), Some(frame.index as u64));
        assert_eq!(written["t"].as_f64(), frame.t);
        let parts = written["parts"].as_array().expect("parts");
        assert_eq!(parts.len(), 1, "the bar is one piece");
        let mut edges = Vec::new();
        for part in parts {
            let d = part["d"].as_str().expect("d");
            let loops = subpaths(d);
            let listed: Vec<Vec<DVec2>> = part["loops"]
                .as_array()
                .expect("loops")
                .iter()
                .map(|ring| {
                    ring.as_array()
                        .expect("ring")
                        .iter()
                        .map(|p| DVec2::new(p[0].as_f64().expect("x"), p[1].as_f64().expect("y")))
                        .collect()
                })
                .collect();
            assert_eq!(loops, listed, "frame {k}: d and loops hold the same points");
            for ring in &loops {
                // Each point is a vertex of the frame at its pixel, to the thousandth
                // written (and f32's rounding in to_pixel); consecutive ones are boundary
                // edges.
                let ids: Vec<usize> = ring
                    .iter()
                    .map(|p| {
                        let (i, gap) = frame
                            .vertices
                            .iter()
                            .map(|&v| {
                                let (x, y) = viewport.to_pixel(v);
                                (DVec2::new(f64::from(x), f64::from(y)) - *p).length()
                            })
                            .enumerate()
                            .min_by(|a, b| a.1.total_cmp(&b.1))
                            .expect("vertices");
                        assert!(gap <= 1e-3, "frame {k}: {p} is {gap} px from vertex {i}");
                        i
                    })
                    .collect();
                for (j, &a) in ids.iter().enumerate() {
                    let b = ids[(j + 1) % ids.len()];
                    edges.push([a.min(b), a.max(b)]);
                }
            }
        }
        edges.sort_unstable();
        assert_eq!(edges, want_edges, "frame {k}: the loops are the boundary");
        // The wireframe's relative steps land on the frame's vertices too, to half its
        // hundredth of a pixel on each axis (so nothing drifts along a chain).
        let wire = vector.wire_d(k);
        let mut ends = 0;
        for segment in svgtypes::SimplifyingPathParser::from(wire.as_str()) {
            let (x, y) = match segment.expect("a valid path") {
                svgtypes::SimplePathSegment::MoveTo { x, y }
                | svgtypes::SimplePathSegment::LineTo { x, y } => (x, y),
                other => panic!("unexpected {other:?}"),
            };
            let gap = frame
                .vertices
                .iter()
                .map(|&v| {
                    let (px, py) = viewport.to_pixel(v);
                    (f64::from(px) - x).hypot(f64::from(py) - y)
                })
                .fold(f64::INFINITY, f64::min);
            assert!(
                gap <= 7.2e-3,
                "frame {k}: wire point ({x}, {y}) is {gap} px off"
            );
            ends += 1;
        }
        assert!(ends > want_edges.len(), "{ends} points");
    }
}

#[test]
fn morph_svg_plays_every_frame_at_the_run_fps() {
    let trajectory = run("bar-bend-90", 9);
    for wireframe in [false, true] {
        let render = RenderOptions {
            fps: 12.0,
            ..options(96, 64, wireframe)
        };
        let scene = Scene::<Plane>::new(&trajectory, &render);
        let vector = VectorScene::new(&scene).expect("2D");
        let text = vector.morph_svg();
        // Valid SVG: usvg reads it (showing the paths' own d, frame 0), and it looks like
        // frame 0's PNG.
        let raster = rasterise(&text);
        let (close, _) = agreement(&raster, &scene.frames_range(0..1)[0], LEVELS);
        assert!(close >= CLOSE_FRACTION, "{close}");
        let xml = usvg::roxmltree::Document::parse(&text).expect("XML");
        let animations: Vec<_> = xml
            .descendants()
            .filter(|n| n.has_tag_name("animate"))
            .collect();
        // One per part (the bar has one), and one for the wireframe.
        assert_eq!(animations.len(), 1 + usize::from(wireframe));
        for a in animations {
            assert_eq!(a.attribute("attributeName"), Some("d"));
            assert_eq!(a.attribute("calcMode"), Some("discrete"));
            assert_eq!(a.attribute("repeatCount"), Some("indefinite"));
            let values: Vec<&str> = a.attribute("values").expect("values").split(';').collect();
            assert_eq!(values.len(), trajectory.frames.len());
            let dur = a.attribute("dur").expect("dur");
            let seconds: f64 = dur
                .strip_suffix('s')
                .expect("seconds")
                .parse()
                .expect("number");
            assert!((seconds - 9.0 / 12.0).abs() < 1e-6, "{dur}");
            let path = a.parent().expect("in a path");
            assert_eq!(path.attribute("d"), Some(values[0]));
            // Every value has the commands of the first: only numbers change.
            let shape =
                |d: &str| -> String { d.chars().filter(char::is_ascii_alphabetic).collect() };
            assert!(values.iter().all(|v| shape(v) == shape(values[0])));
            if path.attribute("fill-rule").is_some() {
                for (k, v) in values.iter().enumerate() {
                    assert_eq!(*v, vector.part_d(k, 0));
                }
            }
        }
    }
}

#[test]
fn numbers_are_compact_and_the_same_run_gives_the_same_text() {
    assert_eq!(number(1.23449, 3), "1.234");
    assert_eq!(number(1.2355, 3), "1.236");
    assert_eq!(number(2.0, 3), "2");
    assert_eq!(number(-1.5, 3), "-1.5");
    assert_eq!(number(-0.0001, 3), "0");
    assert_eq!(number(120.0, 0), "120");
    assert_eq!(number(f64::NAN, 3), "0");
    assert_eq!(hex([166, 200, 8]), "#a6c808");
    assert_eq!(escape("a<b & \"c\">"), "a&lt;b &amp; &quot;c&quot;&gt;");
    // Input coordinates of a 16-unit canvas at 512 px: 32 px a unit, two more decimals.
    let map = SvgMap::input([0.0, 0.0, 16.0, 16.0], (512, 512));
    assert_eq!((map.pixels_per_unit(), map.decimals()), (32.0, 5));
    assert_eq!(map.apply(DVec2::new(3.0, -4.0)), DVec2::new(3.0, 4.0));
    let trajectory = run("disk-twist", 4);
    let render = options(64, 64, true);
    let make = || {
        let scene = Scene::<Plane>::new(&trajectory, &render);
        let v = VectorScene::new(&scene).expect("2D");
        (v.frame_svg(3), v.morph_svg(), v.paths_json())
    };
    assert_eq!(make(), make());
}

#[test]
fn edge_chains_hold_every_edge_once() {
    let trajectory = run("figure-arm", 2);
    let chains = edge_chains(&trajectory.triangles);
    let mut edges: Vec<[usize; 2]> = chains
        .iter()
        .flat_map(|c| c.windows(2).map(|w| [w[0].min(w[1]), w[0].max(w[1])]))
        .collect();
    edges.sort_unstable();
    // Independently: every triangle side, deduplicated.
    let mut want: Vec<[usize; 2]> = trajectory
        .triangles
        .iter()
        .flat_map(|t| [[t[0], t[1]], [t[1], t[2]], [t[2], t[0]]])
        .map(|[a, b]| [a.min(b), a.max(b)])
        .collect();
    want.sort_unstable();
    want.dedup();
    assert_eq!(edges, want);
    // Far fewer polylines than edges: the wireframe's d is mostly numbers.
    assert!(chains.len() * 4 < want.len(), "{} chains", chains.len());
    assert!(chains.iter().all(|c| c.len() >= 2));
}

#[test]
fn a_run_from_svg_files_draws_in_the_input_coordinates() {
    use crate::input::prepare::{PrepareOptions, Source, load, view_box};
    let fixtures = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/svg");
    let (heart, star) = (
        fixtures.join("heart-fill.svg"),
        fixtures.join("star-fill.svg"),
    );
    let source = Source::Files(heart.clone(), star);
    let pair = load(&source, &PrepareOptions::default()).expect("a pair");
    let options = crate::method::interpolate::InterpolateOptions {
        frames: 3,
        ..Default::default()
    };
    let mut trajectory = crate::method::interpolate::interpolate(&pair, &options)
        .expect("interpolates")
        .trajectory;
    trajectory.view_box = view_box(&source, crate::input::fit::Fit::None).expect("canvases");
    assert_eq!(trajectory.view_box, Some([0.0, 0.0, 16.0, 16.0]));
    let render = options_for_svg();
    let scene = Scene::<Plane>::new(&trajectory, &render);
    let vector = VectorScene::new(&scene).expect("2D");
    assert_eq!(vector.map().coordinates(), Coordinates::Input);
    if let Ok(dir) = std::env::var("SHAPEMORPH_SVG_OUT") {
        rasterise(&vector.frame_svg(1))
            .save_png(format!("{dir}/heart-star-svg.png"))
            .expect("saved");
    }
    let frame = vector.frame_svg(0);
    let xml = usvg::roxmltree::Document::parse(&frame).expect("XML");
    let root = xml.root_element();
    assert_eq!(root.attribute("viewBox"), Some("0 0 16 16"));
    let filled = xml
        .descendants()
        .find(|n| n.attribute("fill-rule") == Some("nonzero"))
        .expect("the filled path");
    let points: Vec<DVec2> = subpaths(filled.attribute("d").expect("d"))
        .into_iter()
        .flatten()
        .collect();
    assert!(points.len() > 20);
    // The heart as usvg reads the input file: its path in canvas coordinates, each curve
    // flattened finely here.
    let text = std::fs::read_to_string(&heart).expect("fixture");
    let tree = usvg::Tree::from_str(&text, &usvg::Options::default()).expect("heart");
    let mut outline: Vec<(DVec2, DVec2)> = Vec::new();
    collect_segments(tree.root(), &mut outline);
    assert!(!outline.is_empty());
    for p in &points {
        let gap = outline
            .iter()
            .map(|&(a, b)| point_segment(*p, a, b))
            .fold(f64::INFINITY, f64::min);
        assert!(gap < 2e-3, "{p} is {gap} units off the heart");
    }
}

/// The default look at 256 × 256.
fn options_for_svg() -> RenderOptions {
    options(256, 256, true)
}

/// Every path under `group` as line segments in canvas coordinates, curves cut in 256.
fn collect_segments(group: &usvg::Group, out: &mut Vec<(DVec2, DVec2)>) {
    use usvg::tiny_skia_path::PathSegment as S;
    for node in group.children() {
        match node {
            usvg::Node::Group(g) => collect_segments(g, out),
            usvg::Node::Path(path) => {
                let t = path.abs_transform();
                let map = |p: usvg::tiny_skia_path::Point| {
                    let mut q = [p];
                    t.map_points(&mut q);
                    DVec2::new(f64::from(q[0].x), f64::from(q[0].y))
                };
                let (mut at, mut start) = (DVec2::ZERO, DVec2::ZERO);
                for segment in path.data().segments() {
                    let curve: Vec<DVec2> = match segment {
                        S::MoveTo(p) => {
                            at = map(p);
                            start = at;
                            continue;
                        }
                        S::LineTo(p) => vec![at, map(p)],
                        S::QuadTo(c, p) => {
                            let (c, p) = (map(c), map(p));
                            (0..=256)
                                .map(|k| {
                                    let s = f64::from(k) / 256.0;
                                    at * (1.0 - s).powi(2) + c * 2.0 * s * (1.0 - s) + p * s * s
                                })
                                .collect()
                        }
                        S::CubicTo(c1, c2, p) => {
                            let (c1, c2, p) = (map(c1), map(c2), map(p));
                            (0..=256)
                                .map(|k| {
                                    let s = f64::from(k) / 256.0;
                                    let r = 1.0 - s;
                                    at * r.powi(3)
                                        + c1 * 3.0 * s * r * r
                                        + c2 * 3.0 * s * s * r
                                        + p * s.powi(3)
                                })
                                .collect()
                        }
                        S::Close => vec![at, start],
                    };
                    out.extend(curve.windows(2).map(|w| (w[0], w[1])));
                    at = *curve.last().expect("points");
                }
            }
            _ => {}
        }
    }
}

/// The distance from `p` to segment `ab`.
fn point_segment(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let ab = b - a;
    let s = if ab.length_squared() > 0.0 {
        ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a + ab * s - p).length()
}

#[test]
fn extrapolated_frames_carry_their_time_tag_in_the_frames_and_morph_svg() {
    use crate::method::interpolate::{InterpolateOptions, TimeRange, interpolate};
    let pair = crate::input::builtin::example("bar-bend-90").expect("built-in");
    let frames = 14;
    let trajectory = interpolate(
        &pair,
        &InterpolateOptions {
            frames,
            t_range: TimeRange {
                start: 0.0,
                end: 1.3,
            },
            ..InterpolateOptions::default()
        },
    )
    .expect("interpolates")
    .trajectory;
    // The marks as trajectory.json writes them, read back from its JSON.
    let json: serde_json::Value =
        serde_json::from_str(&trajectory.to_json()).expect("trajectory JSON");
    let marked: Vec<bool> = json["frames"]
        .as_array()
        .expect("frames")
        .iter()
        .map(|f| f.get("extrapolated") == Some(&serde_json::Value::Bool(true)))
        .collect();
    assert!(marked.iter().filter(|m| **m).count() >= 3, "{marked:?}");
    assert!(!marked[0]);
    let scene = Scene::<Plane>::new(&trajectory, &options(128, 96, true));
    let vector = VectorScene::new(&scene).expect("2D");
    let texts = |svg: &str| -> Vec<(String, Option<Vec<f64>>)> {
        let xml = usvg::roxmltree::Document::parse(svg).expect("XML");
        xml.descendants()
            .filter(|n| n.has_tag_name("text"))
            .map(|n| {
                let text: String = n.children().filter_map(|c| c.text()).collect();
                let keys = n
                    .children()
                    .find(|c| c.has_tag_name("animate"))
                    .and_then(|a| a.attribute("keyTimes"))
                    .map(|t| {
                        t.split(';')
                            .map(|v| v.parse::<f64>().expect("a key time"))
                            .collect()
                    });
                (text, keys)
            })
            .collect()
    };
    let tag = |k: usize| format!("t={:.2}", trajectory.frames[k].t.expect("a time"));
    for (k, &m) in marked.iter().enumerate() {
        let svg = vector.frame_svg(k);
        usvg::Tree::from_str(&svg, &usvg::Options::default()).expect("a valid SVG");
        let found = texts(&svg);
        if m {
            assert_eq!(found, vec![(tag(k), None)], "frame {k}");
        } else {
            assert!(found.is_empty(), "frame {k}: {found:?}");
        }
    }
    // morph.svg: one tag per extrapolated frame, visible from k/F to (k + 1)/F of the loop.
    let animated = vector.morph_svg();
    usvg::Tree::from_str(&animated, &usvg::Options::default()).expect("a valid SVG");
    let found = texts(&animated);
    let expected: Vec<(String, Vec<f64>)> = marked
        .iter()
        .enumerate()
        .filter(|(_, m)| **m)
        .map(|(k, _)| {
            let mut keys = vec![0.0, k as f64 / frames as f64];
            if k + 1 < frames {
                keys.push((k + 1) as f64 / frames as f64);
            }
            (tag(k), keys)
        })
        .collect();
    assert_eq!(found.len(), expected.len());
    for ((text, keys), (want, want_keys)) in found.iter().zip(&expected) {
        assert_eq!(text, want);
        let keys = keys.as_ref().expect("an animation of visibility");
        assert_eq!(keys.len(), want_keys.len(), "{text}");
        assert!(
            keys.iter()
                .zip(want_keys)
                .all(|(a, b)| (a - b).abs() < 1e-6),
            "{text}: {keys:?}"
        );
    }
    // Without extrapolated frames nothing is added.
    let plain = run("bar-bend-90", 9);
    let plain_scene = Scene::<Plane>::new(&plain, &options(128, 96, true));
    let plain_vector = VectorScene::new(&plain_scene).expect("2D");
    assert!(!plain_vector.morph_svg().contains("<text"));
    assert!((0..9).all(|k| !plain_vector.frame_svg(k).contains("<text")));
}
