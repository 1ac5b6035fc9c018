//! Whole SVG files to matched regions, against real icons and glyphs (Bootstrap Icons, MIT;
//! DejaVu Sans outlines, Bitstream Vera licence; both beside the fixtures): the sampled end
//! frames cover the shape a browser fills (IoU measured by rasterising the SVG's own path data
//! with tiny-skia, independently of the flattening), corners survive, upright shapes stay
//! upright, and defects are named.

use std::path::Path;

use glam::DVec2;
use shapemorph::input::correspond::MatchMode;
use shapemorph::input::meshing::Region;
use shapemorph::input::sample::{SampleOptions, region_pairs};
use shapemorph::input::svg::read_shape;
use shapemorph::math::geometry::polygon_area;
use tiny_skia::{FillRule, Paint, Pixmap, Transform};

fn fixture(name: &str) -> String {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/svg")
        .join(name);
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// Pixels of the raster grid and the map from SVG coordinates (y down) onto it.
struct Grid {
    size: u32,
    transform: Transform,
}

/// A grid of about `px` pixels over the box of the regions (given y up), with a margin.
fn grid(regions: &[Region], px: u32) -> Grid {
    let mut lo = DVec2::splat(f64::INFINITY);
    let mut hi = DVec2::splat(f64::NEG_INFINITY);
    for r in regions {
        for p in r.outer.iter() {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
    }
    let span = (hi - lo).max_element();
    let k = f64::from(px) * 0.9 / span;
    // SVG point (x, y_down) ↦ pixel ((x − lo.x) k + m, (y_down + hi.y) k + m).
    let m = f64::from(px) * 0.05;
    Grid {
        size: px,
        transform: Transform::from_row(
            k as f32,
            0.0,
            0.0,
            k as f32,
            (m - lo.x * k) as f32,
            (m + hi.y * k) as f32,
        ),
    }
}

/// The covered pixels (alpha ≥ 128) of a pixmap.
fn mask(p: &Pixmap) -> Vec<bool> {
    p.pixels().iter().map(|c| c.alpha() >= 128).collect()
}

/// The SVG's filled elements (all, or the one with `id`) painted by tiny-skia from usvg's path
/// data with each element's own fill rule and transform.
fn reference(text: &str, id: Option<&str>, g: &Grid) -> Vec<bool> {
    let tree = usvg::Tree::from_str(text, &usvg::Options::default()).expect("parses");
    let mut pix = Pixmap::new(g.size, g.size).expect("pixmap");
    let mut paint = Paint::default();
    paint.set_color_rgba8(0, 0, 0, 255);
    paint.anti_alias = false;
    fn walk(group: &usvg::Group, id: Option<&str>, g: &Grid, pix: &mut Pixmap, paint: &Paint) {
        for node in group.children() {
            match node {
                usvg::Node::Group(c) => walk(c, id, g, pix, paint),
                usvg::Node::Path(p) => {
                    let Some(fill) = p.fill() else { continue };
                    if !p.is_visible() || id.is_some_and(|i| i != p.id()) {
                        continue;
                    }
                    let rule = match fill.rule() {
                        usvg::FillRule::EvenOdd => FillRule::EvenOdd,
                        usvg::FillRule::NonZero => FillRule::Winding,
                    };
                    let t = g.transform.pre_concat(p.abs_transform());
                    pix.fill_path(p.data(), paint, rule, t, None);
                }
                _ => {}
            }
        }
    }
    walk(tree.root(), id, g, &mut pix, &paint);
    mask(&pix)
}

/// The regions (y up) painted even-odd: each outer ring minus its holes.
fn painted(regions: &[Region], g: &Grid) -> Vec<bool> {
    let mut pix = Pixmap::new(g.size, g.size).expect("pixmap");
    let mut paint = Paint::default();
    paint.set_color_rgba8(0, 0, 0, 255);
    paint.anti_alias = false;
    for r in regions {
        let path =
            crate::common::rings_path(std::iter::once(&r.outer).chain(&r.holes).map(Vec::as_slice))
                .expect("a path");
        pix.fill_path(&path, &paint, FillRule::EvenOdd, g.transform, None);
    }
    mask(&pix)
}

fn iou(a: &[bool], b: &[bool]) -> f64 {
    let inter = a.iter().zip(b).filter(|(x, y)| **x && **y).count();
    let union = a.iter().zip(b).filter(|(x, y)| **x || **y).count();
    inter as f64 / union.max(1) as f64
}

/// The IoU of each end frame against its file's filled shape, at `px` pixels.
fn end_frame_iou(source: &str, target: &str, options: &SampleOptions, px: u32) -> (f64, f64) {
    let pairs = region_pairs(source, target, options)
        .expect("region pairs")
        .regions;
    let (a, b): (Vec<Region>, Vec<Region>) = pairs.into_iter().unzip();
    let id = options.path_id.as_deref();
    let (ga, gb) = (grid(&a, px), grid(&b, px));
    (
        iou(&reference(source, id, &ga), &painted(&a, &ga)),
        iou(&reference(target, id, &gb), &painted(&b, &gb)),
    )
}

#[test]
fn raster_iou_is_independent_and_can_fail() {
    // A square against a triangle half its size: IoU 0.5 by hand; the same square: 1.
    let svg = r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 10 10"><path d="M0 0H10V10H0Z"/></svg>"#;
    let sq = Region {
        outer: vec![
            DVec2::new(0.0, -10.0),
            DVec2::new(10.0, -10.0),
            DVec2::new(10.0, 0.0),
            DVec2::new(0.0, 0.0),
        ],
        holes: vec![],
    };
    let tri = Region {
        outer: vec![sq.outer[0], sq.outer[1], sq.outer[2]],
        holes: vec![],
    };
    let g = grid(std::slice::from_ref(&sq), 400);
    let r = reference(svg, None, &g);
    assert!(iou(&r, &painted(std::slice::from_ref(&sq), &g)) > 0.999);
    let half = iou(&r, &painted(std::slice::from_ref(&tri), &g));
    assert!((half - 0.5).abs() < 0.01, "{half}");
}

const ICONS: [&str; 8] = [
    "house-fill.svg",
    "heart-fill.svg",
    "cloud-fill.svg",
    "star-fill.svg",
    "moon-fill.svg",
    "egg-fill.svg",
    "suit-spade-fill.svg",
    "lock-fill.svg",
];

#[test]
fn end_frames_cover_the_filled_shapes() {
    // Pairs of the same topology; IoU ≥ 0.99 on both sides at 1000 px.
    let pairs = [
        ("heart-fill.svg", "cloud-fill.svg"),
        ("star-fill.svg", "moon-fill.svg"),
        ("egg-fill.svg", "suit-spade-fill.svg"),
        ("moon-fill.svg", "heart-fill.svg"),
        ("glyph-O.svg", "glyph-D.svg"),
        ("glyph-A.svg", "glyph-e.svg"),
        ("glyph-B.svg", "glyph-8.svg"),
        ("lock-fill.svg", "glyph-A.svg"),
        ("house-fill.svg", "house-fill.svg"),
    ];
    for (a, b) in pairs {
        let (ta, tb) = (fixture(a), fixture(b));
        // As drawn: the IoU is against each file's own coordinates.
        let as_drawn = SampleOptions {
            fit: shapemorph::input::fit::Fit::None,
            ..SampleOptions::default()
        };
        let (ia, ib) = end_frame_iou(&ta, &tb, &as_drawn, 1000);
        assert!(ia >= 0.99 && ib >= 0.99, "{a} → {b}: IoU {ia:.4}, {ib:.4}");
    }
}

/// Figures for the report: IoU per fixture, point counts and time (run with --ignored
/// --nocapture). Reads /work/scratch/fixtures when present.
#[test]
#[ignore]
fn measure_all_fixtures() {
    let root = Path::new("/work/scratch/fixtures");
    let mut files: Vec<_> = ["icons", "glyphs"]
        .iter()
        .flat_map(|d| std::fs::read_dir(root.join(d)).into_iter().flatten())
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "svg"))
        .collect();
    files.sort();
    for f in &files {
        let text = std::fs::read_to_string(f).expect("read");
        let t0 = std::time::Instant::now();
        if std::env::var_os("MEASURE_PAIRS").is_some() {
            continue;
        }
        match region_pairs(&text, &text, &SampleOptions::default()).map(|m| m.regions) {
            Ok(pairs) => {
                let dt = t0.elapsed();
                let (a, _): (Vec<Region>, Vec<Region>) = pairs.into_iter().unzip();
                let points: usize = a
                    .iter()
                    .map(|r| r.outer.len() + r.holes.iter().map(Vec::len).sum::<usize>())
                    .sum();
                let holes: usize = a.iter().map(|r| r.holes.len()).sum();
                let g = grid(&a, 1000);
                let i = iou(&reference(&text, None, &g), &painted(&a, &g));
                let shape = read_shape(&text, None, 30.0).expect("shape");
                let corners: usize = shape.contours().map(|c| c.corners.len()).sum();
                println!(
                    "{:<28} parts {} holes {} corners {:>3} points {:>4} IoU {:.4} {:>6.1} ms",
                    f.file_name()
                        .map(|s| s.to_string_lossy())
                        .unwrap_or_default(),
                    a.len(),
                    holes,
                    corners,
                    points,
                    i,
                    dt.as_secs_f64() * 1e3
                );
            }
            Err(e) => println!("{}: {e}", f.display()),
        }
    }
    // Upright icon pairs of one part without holes: how many turn by more than 45° (the
    // rigid fit from source samples to target samples), as placed and with rotation.
    let simple: Vec<(String, String)> = files
        .iter()
        .filter(|f| f.to_string_lossy().contains("/icons/"))
        .filter_map(|f| {
            let text = std::fs::read_to_string(f).ok()?;
            let s = read_shape(&text, None, 30.0).ok()?;
            (s.parts.len() == 1 && s.parts[0].holes.is_empty()).then(|| {
                let name = f.file_name().map(|n| n.to_string_lossy().into_owned());
                (name.unwrap_or_default(), text)
            })
        })
        .collect();
    for mode in [MatchMode::Placed, MatchMode::Rotation] {
        let o = SampleOptions {
            match_mode: mode,
            ..SampleOptions::default()
        };
        let (mut count, mut turned, mut worst_iou, mut max_points) = (0, 0, 1.0f64, 0);
        let mut shortest = f64::INFINITY; // shortest sampled edge / bounding-box diagonal
        let t0 = std::time::Instant::now();
        for (i, (na, a)) in simple.iter().enumerate() {
            for (nb, b) in simple.iter().skip(i + 1) {
                let Ok(p) = region_pairs(a, b, &o).map(|m| m.regions) else {
                    println!("{na} → {nb}: failed");
                    continue;
                };
                count += 1;
                let (s, t) = (&p[0].0.outer, &p[0].1.outer);
                max_points = max_points.max(s.len());
                for ring in [s, t] {
                    let b = ring.iter().fold(
                        (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
                        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
                    );
                    let diag = (b.1 - b.0).length();
                    let n = ring.len();
                    for k in 0..n {
                        let e = (ring[(k + 1) % n] - ring[k]).length() / diag;
                        if e < shortest && std::env::var_os("SHOW_SHORT").is_some() {
                            println!(
                                "  shortest so far {e:.2e}: {na} → {nb} edge {k} at {}",
                                ring[k]
                            );
                        }
                        shortest = shortest.min(e);
                    }
                }
                let angle =
                    <shapemorph::math::dim::Plane as shapemorph::math::dim::Dim>::fit_rigid(s, t)
                        .angle()
                        .to_degrees();
                if angle.abs() > 45.0 {
                    turned += 1;
                }
                let (ra, rb): (Vec<Region>, Vec<Region>) = p.into_iter().unzip();
                let (ga, gb) = (grid(&ra, 500), grid(&rb, 500));
                worst_iou = worst_iou
                    .min(iou(&reference(a, None, &ga), &painted(&ra, &ga)))
                    .min(iou(&reference(b, None, &gb), &painted(&rb, &gb)));
            }
        }
        println!(
            "{mode:?}: {count} pairs of {} upright icons, {turned} turn > 45°, worst IoU {worst_iou:.4} (500 px), most points {max_points}, shortest edge {shortest:.2e} of the diagonal, {:.1} ms in all",
            simple.len(),
            t0.elapsed().as_secs_f64() * 1e3
        );
    }
}

#[test]
fn a_file_of_two_paths_is_read_whole() {
    // The Bootstrap house: roof-and-chimney path and body path, two parts.
    let house = fixture("house-fill.svg");
    let pairs = region_pairs(&house, &house, &SampleOptions::default())
        .expect("house")
        .regions;
    assert_eq!(pairs.len(), 2);
    let (a, _): (Vec<Region>, Vec<Region>) = pairs.into_iter().unzip();
    // The body (reaching SVG y = 15) is there, and the roof (reaching SVG y ≈ 1.2).
    assert!(a.iter().any(|r| r.outer.iter().any(|p| p.y < -14.99)));
    assert!(a.iter().any(|r| r.outer.iter().any(|p| p.y > -1.6)));
    let g = grid(&a, 1000);
    assert!(iou(&reference(&house, None, &g), &painted(&a, &g)) > 0.99);
    // --path-id picks one element; the roof alone covers far less.
    let o = SampleOptions {
        path_id: None,
        ..SampleOptions::default()
    };
    let roof = region_pairs(
        &house.replacen("<path d", "<path id=\"roof\" d", 1),
        &house.replacen("<path d", "<path id=\"roof\" d", 1),
        &SampleOptions {
            path_id: Some("roof".into()),
            ..o
        },
    )
    .expect("roof")
    .regions;
    assert_eq!(roof.len(), 1);
    let (r, _): (Vec<Region>, Vec<Region>) = roof.into_iter().unzip();
    assert!(iou(&reference(&house, None, &g), &painted(&r, &g)) < 0.6);
}

#[test]
fn all_icon_fixtures_read() {
    for f in ICONS {
        let s = read_shape(&fixture(f), None, 30.0).unwrap_or_else(|e| panic!("{f}: {e}"));
        assert!(!s.parts.is_empty(), "{f}");
    }
}

#[test]
fn slivers_and_dots_of_real_emoji_are_sampled_as_rings_that_cover_them() {
    // A swan's 31st part met a sliver of the piñata whose three samples fell on one of its
    // straight edges (a ring enclosing nothing); the teacher's folded outlines made triangles
    // too thin to solve. Every sampled ring turns the right way and the end frames cover what
    // resvg paints; both pairs morph.
    for (a, b) in [
        ("twemoji-1f9a2-swan.svg", "twemoji-1fa85-pinata.svg"),
        (
            "twemoji-1f469-1f3fc-200d-1f3eb-teacher.svg",
            "twemoji-1f5fc-tower.svg",
        ),
    ] {
        let (ta, tb) = (fixture(a), fixture(b));
        let as_drawn = SampleOptions {
            fit: shapemorph::input::fit::Fit::None,
            ..SampleOptions::default()
        };
        let pairs = region_pairs(&ta, &tb, &as_drawn)
            .expect("region pairs")
            .regions;
        for (k, (s, t)) in pairs.iter().enumerate() {
            for r in [s, t] {
                assert!(polygon_area(&r.outer) > 0.0, "{a} → {b}: region {k}");
                assert!(
                    r.holes.iter().all(|h| polygon_area(h) < 0.0),
                    "{a} → {b}: {k}"
                );
            }
        }
        let (ia, ib) = end_frame_iou(&ta, &tb, &as_drawn, 1000);
        assert!(ia >= 0.99 && ib >= 0.99, "{a} → {b}: IoU {ia:.4}, {ib:.4}");
        let dir = crate::common::fresh_dir(&format!("emoji-{a}"));
        let path = |n: &str| {
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("tests/fixtures/svg")
                .join(n)
        };
        let out = crate::common::morph(
            &dir,
            &[
                "interpolate".as_ref(),
                "--source".as_ref(),
                path(a).as_os_str(),
                "--target".as_ref(),
                path(b).as_os_str(),
                "--frames".as_ref(),
                "4".as_ref(),
                "--out".as_ref(),
                dir.join("run").as_os_str(),
            ],
        );
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{a} → {b}: {stderr}");
        crate::common::remove_dir(&dir);
    }
}
