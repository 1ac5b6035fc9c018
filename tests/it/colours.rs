//! Per-part fill colours through every output (docs/formats.md, "Colours"): a pair of three
//! coloured parts built by `pair_from_regions`, morphed, and every picture read back — PNG
//! and GIF pixels inside each part, SVG frames rasterised by resvg, `morph.svg`'s fill
//! animations, `paths.json`'s fills and the viewer's data — against the OKLab blend of the
//! part's two colours computed here from Ottosson's published matrices (the inverse matrices
//! by inverting them, not the library's constants).

use crate::common;

use std::path::Path;

use glam::{DMat3, DVec2, DVec3};
use serde_json::Value;
use shapemorph::input::meshing::Region;
use shapemorph::input::prepare::{PrepareOptions, pair_from_regions};
use shapemorph::render::distortion::Measure;
use shapemorph::{
    Colour, Formats, InterpolateOptions, Pair, Plane, RenderOptions, Scene, SimulateOptions, Style,
    Trajectory, interpolate, simulate, write_run,
};
use tiny_skia::Pixmap;

use common::{fresh_dir, gif_screens, morph, remove_dir};

// ---------------------------------------------------------------------------------------------
// OKLab, written out again (Björn Ottosson, "A perceptual color space for image processing",
// 2020): linear sRGB → LMS (M1), cube root, → Lab (M2).

/// M1: linear sRGB to LMS, as published.
fn m1() -> DMat3 {
    DMat3::from_cols_array(&[
        0.4122214708,
        0.2119034982,
        0.0883024619,
        0.5363325363,
        0.6806995451,
        0.2817188376,
        0.0514459929,
        0.1073969566,
        0.6299787005,
    ])
}

/// M2: cube-rooted LMS to Lab, as published.
fn m2() -> DMat3 {
    DMat3::from_cols_array(&[
        0.2104542553,
        1.9779984951,
        0.0259040371,
        0.7936177850,
        -2.4285922050,
        0.7827717662,
        -0.0040720468,
        0.4505937099,
        -0.8086757660,
    ])
}

fn decode(v: u8) -> f64 {
    let c = f64::from(v) / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

fn encode(l: f64) -> u8 {
    let c = if l <= 0.0031308 {
        12.92 * l
    } else {
        1.055 * l.powf(1.0 / 2.4) - 0.055
    };
    (c.clamp(0.0, 1.0) * 255.0).round() as u8
}

fn lab(c: Colour) -> DVec3 {
    let lms = m1() * DVec3::new(decode(c.r), decode(c.g), decode(c.b));
    m2() * DVec3::new(lms.x.cbrt(), lms.y.cbrt(), lms.z.cbrt())
}

fn srgb(lab: DVec3) -> [u8; 3] {
    let l = m2().inverse() * lab;
    let rgb = m1().inverse() * (l * l * l);
    [encode(rgb.x), encode(rgb.y), encode(rgb.z)]
}

/// The colour `t` of the way from `a` to `b` (t clamped): the OKLab midpoint line, alpha
/// linear; the ends exactly.
fn blend(a: Colour, b: Colour, t: f64) -> ([u8; 3], f64) {
    let t = t.clamp(0.0, 1.0);
    let alpha = (f64::from(a.a) + (f64::from(b.a) - f64::from(a.a)) * t) / 255.0;
    let rgb = if t == 0.0 {
        [a.r, a.g, a.b]
    } else if t == 1.0 {
        [b.r, b.g, b.b]
    } else {
        srgb(lab(a).lerp(lab(b), t))
    };
    (rgb, alpha)
}

/// What `rgb` at opacity `alpha` shows over white.
fn over_white((rgb, alpha): ([u8; 3], f64)) -> [u8; 3] {
    rgb.map(|c| (f64::from(c) * alpha + 255.0 * (1.0 - alpha)).round() as u8)
}

fn near(a: [u8; 3], b: [u8; 3], tol: u8) -> bool {
    (0..3).all(|i| a[i].abs_diff(b[i]) <= tol)
}

#[test]
fn the_test_blend_meets_the_published_reference_values() {
    // Ottosson's table: white (1, 0, 0) and the primaries.
    for (c, want) in [
        (Colour::rgb(255, 255, 255), [1.0, 0.0, 0.0]),
        (Colour::rgb(255, 0, 0), [0.627955, 0.224863, 0.125846]),
        (Colour::rgb(0, 0, 255), [0.452014, -0.032457, -0.311528]),
    ] {
        let l = lab(c);
        assert!(
            (l - DVec3::from(want)).abs().max_element() < 2e-4,
            "{c:?}: {l}"
        );
    }
    assert_eq!(srgb(lab(Colour::rgb(12, 200, 97))), [12, 200, 97]);
}

// ---------------------------------------------------------------------------------------------
// The coloured pair.

const RED: Colour = Colour::rgb(230, 30, 40);
const BLUE: Colour = Colour::rgb(20, 60, 220);
const GREEN: Colour = Colour::rgb(20, 170, 60);
/// Half transparent.
const YELLOW: Colour = Colour {
    r: 250,
    g: 210,
    b: 20,
    a: 128,
};
const PURPLE: Colour = Colour::rgb(120, 40, 160);

/// A rectangle's ring, `per_side` points a side, counter-clockwise from its lower left corner
/// (clockwise when `!ccw`).
fn rect(x0: f64, y0: f64, x1: f64, y1: f64, per_side: usize, ccw: bool) -> Vec<DVec2> {
    let corners = [
        DVec2::new(x0, y0),
        DVec2::new(x1, y0),
        DVec2::new(x1, y1),
        DVec2::new(x0, y1),
    ];
    let mut ring = Vec::new();
    for k in 0..4 {
        let (a, b) = (corners[k], corners[(k + 1) % 4]);
        for i in 0..per_side {
            ring.push(a.lerp(b, i as f64 / per_side as f64));
        }
    }
    if !ccw {
        ring.reverse();
    }
    ring
}

/// Three parts: a square with a square hole (red → blue), a square (green → half transparent
/// yellow), and a square coloured in the target only (purple on both sides).
fn regions() -> Vec<(Region, Region)> {
    vec![
        (
            Region {
                outer: rect(0.0, 0.0, 4.0, 4.0, 8, true),
                holes: vec![rect(1.5, 1.5, 2.5, 2.5, 3, false)],
            },
            Region {
                outer: rect(0.0, 0.5, 5.0, 3.5, 8, true),
                holes: vec![rect(2.0, 1.6, 3.0, 2.4, 3, false)],
            },
        ),
        (
            Region {
                outer: rect(6.0, 0.0, 9.0, 3.0, 6, true),
                holes: Vec::new(),
            },
            Region {
                outer: rect(6.5, 0.0, 8.5, 4.0, 6, true),
                holes: Vec::new(),
            },
        ),
        (
            Region {
                outer: rect(11.0, 0.0, 13.0, 2.0, 4, true),
                holes: Vec::new(),
            },
            Region {
                outer: rect(10.5, 0.0, 13.5, 2.5, 4, true),
                holes: Vec::new(),
            },
        ),
    ]
}

/// Each part's colours as given to the mesher, and as the pair must carry them.
const GIVEN: [[Option<Colour>; 2]; 3] = [
    [Some(RED), Some(BLUE)],
    [Some(GREEN), Some(YELLOW)],
    [None, Some(PURPLE)],
];
const ENDS: [[Colour; 2]; 3] = [[RED, BLUE], [GREEN, YELLOW], [PURPLE, PURPLE]];

fn coloured_pair(refine: u32) -> Pair {
    let options = PrepareOptions {
        vertices: 400,
        refine,
        ..PrepareOptions::default()
    };
    pair_from_regions(
        Some("three-parts".into()),
        &regions(),
        &GIVEN,
        &options,
        Path::new("three-parts"),
    )
    .expect("the three parts mesh")
}

/// Even-odd point-in-polygon of `p` in `ring`.
fn inside(ring: &[DVec2], p: DVec2) -> bool {
    let mut c = false;
    for i in 0..ring.len() {
        let (a, b) = (ring[i], ring[(i + 1) % ring.len()]);
        if (a.y > p.y) != (b.y > p.y) && p.x < a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x) {
            c = !c;
        }
    }
    c
}

fn in_region(r: &Region, p: DVec2) -> bool {
    inside(&r.outer, p) && !r.holes.iter().any(|h| inside(h, p))
}

/// The part (0..3) whose region holds triangle `k`'s centroid in `points` (side 0: source).
fn part_of(points: &[DVec2], t: [usize; 3], side: usize) -> usize {
    let c = (points[t[0]] + points[t[1]] + points[t[2]]) / 3.0;
    let regions = regions();
    let found: Vec<usize> = (0..3)
        .filter(|&k| {
            in_region(
                if side == 0 {
                    &regions[k].0
                } else {
                    &regions[k].1
                },
                c,
            )
        })
        .collect();
    assert_eq!(found.len(), 1, "centroid {c} in parts {found:?}");
    found[0]
}

#[test]
fn every_triangle_carries_its_parts_colours_also_after_refining() {
    for refine in [0, 1] {
        let pair = coloured_pair(refine);
        let colours = pair.colours().expect("a coloured pair");
        assert_eq!(colours.len(), pair.triangles().len());
        for (k, (&t, ends)) in pair.triangles().iter().zip(colours).enumerate() {
            let in_source = part_of(pair.source(), t, 0);
            assert_eq!(part_of(pair.target(), t, 1), in_source, "triangle {k}");
            assert_eq!(*ends, ENDS[in_source], "triangle {k} (refine {refine})");
        }
    }
    // No colour anywhere: no colours at all; a part without one among coloured ones takes
    // the renderers' default fill.
    let options = PrepareOptions {
        vertices: 400,
        ..PrepareOptions::default()
    };
    let plain = pair_from_regions(None, &regions(), &[], &options, Path::new("x")).expect("mesh");
    assert_eq!(plain.colours(), None);
    let none = [[None, None]; 3];
    let plain2 =
        pair_from_regions(None, &regions(), &none, &options, Path::new("x")).expect("mesh");
    assert_eq!(plain2, plain);
    let one = [[None, None], [Some(GREEN), None], [None, None]];
    let some = pair_from_regions(None, &regions(), &one, &options, Path::new("x")).expect("mesh");
    let fill = Style::default().fill;
    let default = Colour::rgb(fill[0], fill[1], fill[2]);
    for (&t, ends) in some
        .triangles()
        .iter()
        .zip(some.colours().expect("colours"))
    {
        let want = if part_of(some.source(), t, 0) == 1 {
            [GREEN, GREEN]
        } else {
            [default, default]
        };
        assert_eq!(*ends, want);
    }
}

// ---------------------------------------------------------------------------------------------
// The pictures.

/// Per part, the pixel (x, y) of frame `frame`'s viewport at the centroid of the part's
/// triangle with the largest inradius there (in pixels, at least 3 with the wireframe, so its
/// 1 px lines stay clear of the pixel, else 1.5).
fn probes(trajectory: &Trajectory, scene: &Scene, frame: usize) -> Vec<(u32, u32)> {
    let least = if scene.options().style.wireframe {
        3.0
    } else {
        1.5
    };
    let viewport = scene.view();
    let v = &trajectory.frames[frame].vertices;
    let colours = trajectory.colours.as_ref().expect("colours");
    (0..3)
        .map(|part| {
            let best = trajectory
                .triangles
                .iter()
                .zip(colours)
                .filter(|(_, ends)| **ends == ENDS[part])
                .map(|(t, _)| {
                    let p = t.map(|i| {
                        let (x, y) = viewport.to_pixel(v[i]);
                        DVec2::new(f64::from(x), f64::from(y))
                    });
                    let (a, b, c) = (
                        (p[1] - p[2]).length(),
                        (p[2] - p[0]).length(),
                        (p[0] - p[1]).length(),
                    );
                    let area = 0.5 * (p[1] - p[0]).perp_dot(p[2] - p[0]).abs();
                    (2.0 * area / (a + b + c), (p[0] + p[1] + p[2]) / 3.0)
                })
                .max_by(|x, y| x.0.total_cmp(&y.0))
                .expect("a triangle of the part");
            assert!(best.0 > least, "part {part}'s best inradius {} px", best.0);
            (best.1.x as u32, best.1.y as u32)
        })
        .collect()
}

fn rgb_at(p: &Pixmap, (x, y): (u32, u32)) -> [u8; 3] {
    let c = p.pixel(x, y).expect("inside").demultiply();
    [c.red(), c.green(), c.blue()]
}

fn options() -> RenderOptions {
    RenderOptions {
        target_outline: false,
        ..RenderOptions::default()
    }
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// A `#rrggbb` text's bytes.
fn rgb_of(text: &str) -> [u8; 3] {
    let c = shapemorph::record::colours::parse_css(text).expect("a colour");
    [c.r, c.g, c.b]
}

#[test]
fn every_output_blends_the_part_colours_along_the_morph() {
    let pair = coloured_pair(0);
    let run = interpolate(
        &pair,
        &InterpolateOptions {
            frames: 5,
            ..InterpolateOptions::default()
        },
    )
    .expect("interpolates");
    let trajectory = run.trajectory;
    let times: Vec<f64> = trajectory.frames.iter().map(|f| f.t.expect("t")).collect();
    assert_eq!(times, [0.0, 0.25, 0.5, 0.75, 1.0]);
    let options = options();
    let scene = Scene::<Plane>::new(&trajectory, &options);
    let dir = fresh_dir("colours-outputs");
    write_run(&dir, &scene, None, Formats::ALL).expect("writes");
    let pngs: Vec<Pixmap> = (0..5)
        .map(|k| Pixmap::load_png(dir.join(format!("frames/frame_{k:05}.png"))).expect("PNG"))
        .collect();
    let gif = std::fs::read(dir.join("morph.gif")).expect("GIF");
    let (_, screens) = gif_screens(&gif);
    assert_eq!(screens.len(), 5);
    // The frames hold more colours than a GIF palette, so its cut had to keep the fills.
    let mut seen = std::collections::HashSet::new();
    for p in &pngs {
        seen.extend(p.pixels().iter().map(|c| (c.red(), c.green(), c.blue())));
    }
    assert!(seen.len() > 256, "{} colours only", seen.len());
    for (k, &t) in times.iter().enumerate() {
        let svg = read(&dir.join(format!("frames/frame_{k:05}.svg")));
        let tree = usvg::Tree::from_str(&svg, &usvg::Options::default()).expect("an SVG");
        let mut raster = Pixmap::new(512, 512).expect("size");
        resvg::render(
            &tree,
            tiny_skia::Transform::identity(),
            &mut raster.as_mut(),
        );
        for (part, probe) in probes(&trajectory, &scene, k).into_iter().enumerate() {
            let [a, b] = ENDS[part];
            let want = over_white(blend(a, b, t));
            let png = rgb_at(&pngs[k], probe);
            // Opaque fills are exact up to the blend's rounding; a translucent one is
            // composited in 8 bits.
            assert!(
                near(png, want, 2),
                "frame {k} part {part}: PNG {png:?}, want {want:?}"
            );
            let at = 4 * (probe.1 as usize * 512 + probe.0 as usize);
            assert_eq!(&screens[k][at..at + 3], &png, "frame {k} part {part}: GIF");
            let drawn = rgb_at(&raster, probe);
            assert!(
                near(drawn, want, 2),
                "frame {k} part {part}: SVG {drawn:?}, want {want:?}"
            );
        }
    }
    // morph.svg: per part one `fill` animation (none for the part of one colour) and, for
    // the translucent one, `fill-opacity`; values per frame.
    let text = read(&dir.join("morph.svg"));
    let xml = usvg::roxmltree::Document::parse(&text).expect("XML");
    let paths: Vec<_> = xml
        .descendants()
        .filter(|n| n.has_tag_name("path") && n.attribute("fill").is_some_and(|f| f != "none"))
        .collect();
    assert_eq!(paths.len(), 3, "one path per part");
    for path in paths {
        let first = rgb_of(path.attribute("fill").expect("fill"));
        let part = (0..3)
            .find(|&p| near(first, blend(ENDS[p][0], ENDS[p][1], 0.0).0, 0))
            .expect("a part's source colour");
        let animation = |name: &str| {
            path.children()
                .find(|n| n.has_tag_name("animate") && n.attribute("attributeName") == Some(name))
                .map(|n| {
                    n.attribute("values")
                        .expect("values")
                        .split(';')
                        .map(str::to_owned)
                        .collect::<Vec<_>>()
                })
        };
        match animation("fill") {
            None => assert_eq!(ENDS[part][0], ENDS[part][1], "part {part} changes colour"),
            Some(values) => {
                assert_eq!(values.len(), 5);
                for (v, &t) in values.iter().zip(&times) {
                    let want = blend(ENDS[part][0], ENDS[part][1], t).0;
                    assert!(
                        near(rgb_of(v), want, 1),
                        "part {part} at {t}: {v} vs {want:?}"
                    );
                }
            }
        }
        match animation("fill-opacity") {
            None => assert_ne!(part, 1, "the translucent part has no opacity animation"),
            Some(values) => {
                assert_eq!(part, 1);
                let got: Vec<f64> = values
                    .iter()
                    .map(|v| v.parse().expect("a number"))
                    .collect();
                for (o, &t) in got.iter().zip(&times) {
                    // Alpha is rounded to a byte, and written with three decimals.
                    assert!(
                        (o - blend(GREEN, YELLOW, t).1).abs() < 0.6 / 255.0 + 5e-4,
                        "{o} at {t}"
                    );
                }
            }
        }
    }
    // paths.json: every part's fill and opacity per frame.
    let paths: Value = serde_json::from_str(&read(&dir.join("paths.json"))).expect("JSON");
    let frames = paths["frames"].as_array().expect("frames");
    let parts0 = frames[0]["parts"].as_array().expect("parts");
    assert_eq!(parts0.len(), 3);
    for (j, p0) in parts0.iter().enumerate() {
        let first = rgb_of(p0["fill"].as_str().expect("fill"));
        let part = (0..3)
            .find(|&p| near(first, blend(ENDS[p][0], ENDS[p][1], 0.0).0, 0))
            .expect("a part");
        for k in [0, 2, 4] {
            let entry = &frames[k]["parts"][j];
            let (want, alpha) = blend(ENDS[part][0], ENDS[part][1], times[k]);
            assert!(near(rgb_of(entry["fill"].as_str().expect("fill")), want, 1));
            let opacity = entry["opacity"].as_f64().expect("opacity");
            assert!(
                (opacity - alpha).abs() < 0.6 / 255.0 + 5e-4,
                "{opacity} vs {alpha}"
            );
        }
    }
    // The viewer: the groups' fills per frame.
    let html = read(&dir.join("morph.html"));
    let data = html
        .split("<script type=\"application/json\" id=\"data\">")
        .nth(1)
        .and_then(|rest| rest.split("</script>").next())
        .expect("the page's data");
    let data: Value = serde_json::from_str(data).expect("JSON");
    let panel = &data["panels"][0];
    assert!(panel.get("loops").is_none());
    assert_eq!(panel["fills"].as_array().expect("fills").len(), 3);
    for (k, &t) in times.iter().enumerate() {
        let fill = panel["frames"][k]["fill"].as_array().expect("fill");
        for (g, ends) in ENDS.iter().enumerate() {
            let text = fill[g].as_str().expect("a colour");
            let c = shapemorph::record::colours::parse_css(text).expect("css");
            let (want, alpha) = blend(ends[0], ends[1], t);
            assert!(
                near([c.r, c.g, c.b], want, 1),
                "viewer frame {k} group {g}: {text}"
            );
            assert!((f64::from(c.a) / 255.0 - alpha).abs() < 0.6 / 255.0 + 1e-9);
        }
    }
    // trajectory.json carries the colours: `morph render` draws the same frames.
    let again = dir.join("again");
    let out = morph(
        &dir,
        &[
            "render",
            "trajectory.json",
            "--out",
            again.to_str().expect("UTF-8"),
            "--no-target-outline",
            "--format",
            "png",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for k in 0..5 {
        let name = format!("frames/frame_{k:05}.png");
        assert_eq!(
            std::fs::read(again.join(&name)).expect("PNG"),
            std::fs::read(dir.join(&name)).expect("PNG"),
            "{name}"
        );
    }
    remove_dir(&dir);
}

/// Over many frames the parts' blends are more colours than a median cut keeps apart: the
/// palette keeps them ([`Scene::fill_colours`]), so the GIF shows each part's exact colour.
#[test]
fn a_long_gif_keeps_every_frames_fill_colours() {
    let pair = coloured_pair(0);
    let run = interpolate(
        &pair,
        &InterpolateOptions {
            frames: 40,
            ..InterpolateOptions::default()
        },
    )
    .expect("interpolates");
    let trajectory = run.trajectory;
    let options = options();
    let scene = Scene::<Plane>::new(&trajectory, &options);
    let frames = scene.frames();
    let keep = scene.fill_colours();
    // Every part's colour at every frame over white, each once (purple is one colour).
    assert_eq!(keep.len(), 2 * 40 + 1, "{keep:?}");
    let decoded = |gif: Vec<u8>| gif_screens(&gif).1;
    let kept = decoded(
        shapemorph::render::animation::encode_gif_keeping(&frames, 4, true, &keep).expect("GIF"),
    );
    let cut = decoded(shapemorph::render::animation::encode_gif(&frames, 4, true).expect("GIF"));
    let (mut exact, mut exact_without, mut probed) = (0, 0, 0);
    for (k, frame) in frames.iter().enumerate() {
        for probe in probes(&trajectory, &scene, k) {
            let at = 4 * (probe.1 as usize * 512 + probe.0 as usize);
            let png = rgb_at(frame, probe);
            assert!(keep.contains(&png), "frame {k}: {png:?} is a fill colour");
            exact += usize::from(kept[k][at..at + 3] == png);
            exact_without += usize::from(cut[k][at..at + 3] == png);
            probed += 1;
        }
    }
    assert_eq!(exact, probed);
    // Without keeping them, the median cut alone merges some (what the palette is for).
    assert!(exact_without < probed, "{exact_without} of {probed}");
}

#[test]
fn simulation_and_extrapolated_frames_blend_by_progress_and_clamp() {
    let pair = coloured_pair(0);
    let mut options = options();
    options.style.wireframe = false;
    // A simulation's frames have no time: frame k of 5 shows k / 4 of the way.
    let run = simulate(
        &pair,
        &SimulateOptions {
            frames: 5,
            ..SimulateOptions::default()
        },
        |_| {},
    )
    .expect("simulates");
    let trajectory = run.trajectory;
    assert!(trajectory.frames.iter().all(|f| f.t.is_none()));
    let scene = Scene::<Plane>::new(&trajectory, &options);
    let frames = scene.frames();
    for (k, image) in frames.iter().enumerate() {
        for (part, probe) in probes(&trajectory, &scene, k).into_iter().enumerate() {
            let want = over_white(blend(ENDS[part][0], ENDS[part][1], k as f64 / 4.0));
            let got = rgb_at(image, probe);
            assert!(
                near(got, want, 2),
                "simulation frame {k} part {part}: {got:?} vs {want:?}"
            );
        }
    }
    // An interpolation over t = -0.5..1.5 keeps the end colours outside 0..1.
    let run = interpolate(
        &pair,
        &InterpolateOptions {
            frames: 5,
            t_range: shapemorph::TimeRange {
                start: -0.5,
                end: 1.5,
            },
            ..InterpolateOptions::default()
        },
    )
    .expect("interpolates");
    let trajectory = run.trajectory;
    let scene = Scene::<Plane>::new(&trajectory, &options);
    for (k, image) in scene.frames().iter().enumerate() {
        let t = trajectory.frames[k].t.expect("t");
        for (part, probe) in probes(&trajectory, &scene, k).into_iter().enumerate() {
            let want = over_white(blend(ENDS[part][0], ENDS[part][1], t));
            let got = rgb_at(image, probe);
            assert!(
                near(got, want, 2),
                "t = {t} part {part}: {got:?} vs {want:?}"
            );
        }
    }
}

#[test]
fn colour_by_overrides_the_colours_and_space_ignores_them() {
    let pair = coloured_pair(0);
    let run = interpolate(
        &pair,
        &InterpolateOptions {
            frames: 3,
            ..InterpolateOptions::default()
        },
    )
    .expect("interpolates");
    let coloured = run.trajectory;
    let plain = Trajectory {
        colours: None,
        ..coloured.clone()
    };
    let distortion = RenderOptions {
        colour_by: Some(Measure::Stretch),
        ..options()
    };
    let a = Scene::<Plane>::new(&coloured, &distortion);
    assert!(a.colour_groups().is_none());
    let b = Scene::<Plane>::new(&plain, &distortion);
    for (x, y) in a.frames().iter().zip(b.frames()) {
        assert_eq!(x.data(), y.data());
    }
    // The same pair with every part in the default fill draws exactly as without colours.
    let fill = Style::default().fill;
    let default = Colour::rgb(fill[0], fill[1], fill[2]);
    let same = Trajectory {
        colours: Some(vec![[default, default]; coloured.triangles.len()]),
        ..coloured.clone()
    };
    let options = RenderOptions::default();
    let (x, y) = (
        Scene::<Plane>::new(&same, &options),
        Scene::<Plane>::new(&plain, &options),
    );
    for (p, q) in x.frames().iter().zip(y.frames()) {
        assert_eq!(p.data(), q.data());
    }
    let (vx, vy) = (
        shapemorph::render::vector::VectorScene::new(&x).expect("2D"),
        shapemorph::render::vector::VectorScene::new(&y).expect("2D"),
    );
    assert_eq!(vx.frame_svg(1), vy.frame_svg(1));
    assert_eq!(vx.morph_svg(), vy.morph_svg());
    // In space the colours are not drawn.
    let tube = shapemorph::input::builtin::space_example("tube-bend-90").expect("built in");
    let run = interpolate(
        &tube,
        &InterpolateOptions {
            frames: 2,
            ..InterpolateOptions::default()
        },
    )
    .expect("interpolates");
    let mut with = run.trajectory.clone();
    with.colours = Some(vec![[RED, BLUE]; with.triangles.len()]);
    let camera = shapemorph::Camera::default();
    let p = Scene::<shapemorph::Space>::new(&with, &options, &camera).frames();
    let q = Scene::<shapemorph::Space>::new(&run.trajectory, &options, &camera).frames();
    for (p, q) in p.iter().zip(&q) {
        assert_eq!(p.data(), q.data());
    }
}

#[test]
fn a_coloured_pair_file_runs_from_the_command_line_and_bad_colours_exit_2() {
    let dir = fresh_dir("colours-cli");
    let pair = coloured_pair(0);
    std::fs::write(dir.join("pair.json"), pair.to_json()).expect("write");
    let out = morph(
        &dir,
        &[
            "interpolate",
            "--input",
            "pair.json",
            "--frames",
            "3",
            "--format",
            "svg",
            "--out",
            "run",
            "--quiet",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let svg = read(&dir.join("run/frames/frame_00001.svg"));
    let want = blend(RED, BLUE, 0.5).0;
    assert!(
        svg.lines().any(|l| l.starts_with("<path fill=\"#")
            && l.split('"')
                .nth(1)
                .is_some_and(|f| near(rgb_of(f), want, 1))),
        "{svg}"
    );
    // One colour entry too few: exit 2, naming the file and the defect.
    let text = pair.to_json();
    let mut value: Value = serde_json::from_str(&text).expect("JSON");
    value["colours"].as_array_mut().expect("colours").pop();
    std::fs::write(dir.join("short.json"), value.to_string()).expect("write");
    let out = morph(
        &dir,
        &["interpolate", "--input", "short.json", "--no-write"],
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    let triangles = pair.triangles().len();
    assert!(
        stderr.contains("short.json")
            && stderr.contains(&format!(
                "{} colour entries for {triangles} triangles",
                triangles - 1
            )),
        "{stderr}"
    );
    // A colour that is not hex text.
    value["colours"][0][1] = Value::from("blue");
    std::fs::write(dir.join("named.json"), value.to_string()).expect("write");
    let out = morph(
        &dir,
        &["interpolate", "--input", "named.json", "--no-write"],
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("named.json")
            && stderr.contains("colour 'blue' of triangle 0 is not #rrggbb"),
        "{stderr}"
    );
    remove_dir(&dir);
}

/// The fill colours usvg (a second SVG reader) finds in a file: every path's plain fill.
fn usvg_fills(path: &Path) -> Vec<[u8; 3]> {
    fn walk(group: &usvg::Group, out: &mut Vec<[u8; 3]>) {
        for node in group.children() {
            match node {
                usvg::Node::Group(g) => walk(g, out),
                usvg::Node::Path(p) => {
                    if let Some(usvg::Paint::Color(c)) = p.fill().map(|f| f.paint()) {
                        out.push([c.red, c.green, c.blue]);
                    }
                }
                _ => {}
            }
        }
    }
    let tree =
        usvg::Tree::from_str(&read(path), &usvg::Options::default()).expect("usvg parses it");
    let mut out = Vec::new();
    walk(tree.root(), &mut out);
    out
}

#[test]
fn keys_and_blends_of_coloured_files_carry_every_keys_colours() {
    use shapemorph::input::prepare::shapes_from_svgs;
    use shapemorph::method::blend::{Blend, KeyTimes, interpolate_keys};
    use shapemorph::record::colours::ColourGroups;
    use shapemorph::workflow::blend::blend_colours;
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/svg");
    // A red apple with a green leaf and a brown stem, a heart in the default currentColor
    // (black), a rainbow of six bands.
    let files = ["twemoji-1f34e.svg", "heart-fill.svg", "twemoji-1f308.svg"].map(|n| dir.join(n));
    let shapes = shapes_from_svgs(&files, &PrepareOptions::default()).expect("keys");
    let colours = shapes.colours().expect("coloured files give colours");
    let run = interpolate_keys(
        &shapes,
        &InterpolateOptions {
            frames: 9,
            ..InterpolateOptions::default()
        },
        &KeyTimes::Even,
    )
    .expect("runs");
    let keys = run.trajectory.key_colours.as_ref().expect("key colours");
    assert_eq!(keys.times, vec![0.0, 0.5, 1.0]);
    assert!(run.trajectory.colours.is_none());
    let groups = ColourGroups::of_keys(&keys.colours, &keys.times);
    let tris = shapes.triangles();
    for (j, file) in files.iter().enumerate() {
        // Every colour the file paints is a colour of the frame at its key time, and every
        // other colour there belongs to parts that are points in that key (a vanishing area).
        let painted = usvg_fills(file);
        let at = groups.at(keys.times[j]);
        let v = shapes.shape(j);
        let total: f64 = tris.iter().map(|&t| common::area(v, t)).sum();
        for c in &painted {
            assert!(
                at.iter().any(|a| [a.r, a.g, a.b] == *c),
                "key {j}: {c:?} missing from {at:?}"
            );
        }
        for (g, a) in groups.groups().iter().zip(&at) {
            if !painted.contains(&[a.r, a.g, a.b]) {
                let area: f64 = g.triangles.iter().map(|&k| common::area(v, tris[k])).sum();
                assert!(
                    area < 1e-4 * total,
                    "key {j}: {a:?} covers {area} of {total}"
                );
            }
        }
    }
    // Between keys each group is the OKLab blend (written out here) of its two keys around.
    for g in groups.groups() {
        let got = groups.group_at(g, 0.25);
        let (want, _) = blend(g.keys[0], g.keys[1], 0.5);
        assert!(near([got.r, got.g, got.b], want, 1), "{got:?} vs {want:?}");
        let got = groups.group_at(g, 0.75);
        let (want, _) = blend(g.keys[1], g.keys[2], 0.5);
        assert!(near([got.r, got.g, got.b], want, 1), "{got:?} vs {want:?}");
    }
    // A blend with all weight on one shape has its colours; an even blend the OKLab mean.
    let blend_run = Blend::new(&shapes, &InterpolateOptions::default()).expect("blend");
    assert_eq!(blend_run.shape_count(), 3);
    let third = 1.0 / 3.0;
    let mixed =
        blend_colours(&shapes, &[vec![0.0, 1.0, 0.0], vec![third, third, third]]).expect("colours");
    for (k, keys) in colours.iter().enumerate() {
        assert_eq!(mixed[k][0], keys[1]);
        let mean = (lab(keys[0]) + lab(keys[1]) + lab(keys[2])) / 3.0;
        let got = mixed[k][1];
        assert!(near([got.r, got.g, got.b], srgb(mean), 1), "{got:?}");
    }
}
