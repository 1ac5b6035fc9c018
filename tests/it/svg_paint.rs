//! What an SVG file paints, read as parts: strokes as filled outlines, overlapping elements
//! united, later elements covering earlier ones, each part with its colour.
//!
//! Real icons (Lucide, Feather, Tabler, Heroicons, Iconoir, Ionicons, Simple Icons, Twemoji;
//! licences beside the fixtures) are checked against resvg's own rendering of the file: the
//! parts are filled from our polylines with tiny-skia, and the painted masks (and, for
//! opaque multi-colour files, the mask of every colour) must agree to an IoU of 0.99. Both
//! sides are rasterised without anti-aliasing (`shape-rendering: crispEdges`, so a pixel is
//! painted when its centre is inside), and a pixel counts as painted when its alpha is not 0,
//! so semi-transparent parts count by where they are. Strokes, caps, joins, unions and clips
//! are also checked against closed forms.

use std::f64::consts::PI;
use std::path::Path;

use shapemorph::input::svg::{Part, Shape, SvgError, read_shape};
use shapemorph::math::geometry::polygon_area;
use shapemorph::mesh::colour::Colour;
use tiny_skia::{FillRule, Paint, Pixmap, Transform};

fn fixture(name: &str) -> String {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/svg")
        .join(name);
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn svg(body: &str) -> String {
    format!(
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="100" height="100" viewBox="0 0 100 100">{body}</svg>"#
    )
}

fn shape(body: &str) -> Shape {
    read_shape(&svg(body), None, 30.0).unwrap_or_else(|e| panic!("{body}: {e}"))
}

/// The area a part covers: its outer ring less its holes.
fn area(p: &Part) -> f64 {
    polygon_area(&p.outer.points) + p.holes.iter().map(|h| polygon_area(&h.points)).sum::<f64>()
}

fn total_area(s: &Shape) -> f64 {
    s.parts.iter().map(area).sum()
}

/// resvg's rendering of the file at `k` pixels per unit, without anti-aliasing.
fn resvg_render(text: &str, px: f32) -> (Pixmap, f32) {
    let options = usvg::Options {
        shape_rendering: usvg::ShapeRendering::CrispEdges,
        ..usvg::Options::default()
    };
    let tree = usvg::Tree::from_str(text, &options).expect("usvg parses the fixture");
    let size = tree.size();
    let k = px / size.width().max(size.height());
    let mut pix = Pixmap::new(
        (size.width() * k).ceil() as u32,
        (size.height() * k).ceil() as u32,
    )
    .expect("pixmap");
    resvg::render(&tree, Transform::from_scale(k, k), &mut pix.as_mut());
    (pix, k)
}

/// Our parts filled from their polylines (y flipped back), each in its colour, without
/// anti-aliasing.
fn our_render(shape: &Shape, w: u32, h: u32, k: f32) -> Pixmap {
    let mut pix = Pixmap::new(w, h).expect("pixmap");
    for part in &shape.parts {
        let c = part.colour.unwrap_or(Colour::rgb(128, 128, 128));
        let mut paint = Paint::default();
        paint.set_color_rgba8(c.r, c.g, c.b, c.a);
        paint.anti_alias = false;
        let path = crate::common::rings_path(
            std::iter::once(&part.outer)
                .chain(&part.holes)
                .map(|r| r.points.as_slice()),
        )
        .expect("a path");
        pix.fill_path(
            &path,
            &paint,
            FillRule::EvenOdd,
            Transform::from_scale(k, k),
            None,
        );
    }
    pix
}

fn iou(a: &[bool], b: &[bool]) -> f64 {
    let inter = a.iter().zip(b).filter(|(x, y)| **x && **y).count();
    let union = a.iter().zip(b).filter(|(x, y)| **x || **y).count();
    inter as f64 / union.max(1) as f64
}

/// The painted mask's IoU against resvg at `px` pixels, and for each colour of the parts the
/// share of the painted pixels it has in resvg's picture and its mask's IoU (a resvg pixel is
/// of a colour when its RGBA is exactly that colour).
fn compare(text: &str, px: f32) -> (f64, Vec<(Colour, f64, f64)>) {
    let shape = read_shape(text, None, 30.0).unwrap_or_else(|e| panic!("{e}"));
    let (reference, k) = resvg_render(text, px);
    let ours = our_render(&shape, reference.width(), reference.height(), k);
    let painted = |p: &Pixmap| -> Vec<bool> { p.pixels().iter().map(|c| c.alpha() > 0).collect() };
    let (a, b) = (painted(&reference), painted(&ours));
    let total = a.iter().filter(|x| **x).count().max(1) as f64;
    let mut colours: Vec<Colour> = shape.parts.iter().filter_map(|p| p.colour).collect();
    colours.sort_by_key(|c| (c.r, c.g, c.b, c.a));
    colours.dedup();
    let of = |p: &Pixmap, c: Colour| -> Vec<bool> {
        p.pixels()
            .iter()
            .map(|q| {
                let d = q.demultiply();
                (d.red(), d.green(), d.blue(), d.alpha()) == (c.r, c.g, c.b, c.a)
            })
            .collect()
    };
    let per_colour = colours
        .into_iter()
        .map(|c| {
            let (x, y) = (of(&reference, c), of(&ours, c));
            let share = x.iter().filter(|v| **v).count() as f64 / total;
            (c, share, iou(&x, &y))
        })
        .collect();
    (iou(&a, &b), per_colour)
}

/// Stroked icons (round, miter and bevel joins; caps; dashes; closed and open paths;
/// polylines, circles, rects), filled icons with self-overlapping subpaths, clip paths,
/// opacity: the painted region matches resvg's.
const ICONS: [&str; 15] = [
    "lucide-door-open.svg",
    "lucide-circle-dot-dashed.svg",
    "feather-settings.svg",
    "feather-activity.svg",
    "tabler-brand-parsinta.svg",
    "tabler-brand-figma.svg",
    "heroicons-newspaper.svg",
    "heroicons-cog-solid.svg",
    "iconoir-text-box.svg",
    "iconoir-database-settings.svg",
    "iconoir-style-border.svg",
    "iconoir-apple-shortcuts-solid.svg",
    "ionicons-heart-outline.svg",
    "ionicons-color-palette-outline.svg",
    "simple-icons-asda.svg",
];

/// Multi-colour emoji (opaque ones, so that resvg's pixels keep the parts' colours; popcorn
/// has a part at opacity 0.6 and is compared by its painted region only).
const EMOJI: [&str; 6] = [
    "twemoji-1f600.svg",
    "twemoji-1f34e.svg",
    "twemoji-1f1ef-1f1f5.svg",
    "twemoji-1f308.svg",
    "twemoji-1f6dc.svg",
    "twemoji-1f37f.svg",
];

#[test]
fn real_icons_cover_what_resvg_paints() {
    for name in ICONS.iter().chain(&EMOJI) {
        let (painted, _) = compare(&fixture(name), 1000.0);
        assert!(painted >= 0.99, "{name}: painted IoU {painted:.4}");
    }
}

#[test]
fn each_colour_of_an_emoji_covers_what_resvg_paints_in_it() {
    for name in EMOJI.iter().filter(|n| !n.contains("1f37f")) {
        let (painted, colours) = compare(&fixture(name), 1000.0);
        assert!(painted >= 0.99, "{name}: painted IoU {painted:.4}");
        assert!(colours.len() >= 2, "{name}: {} colours", colours.len());
        // Colours of at least 1% of the picture agree to 0.99; all colours together, each
        // weighted by its share, too.
        let mut weighted = 0.0;
        for &(c, share, i) in &colours {
            weighted += share * i;
            if share >= 0.01 {
                assert!(
                    i >= 0.99,
                    "{name}: colour {} ({share:.3}): IoU {i:.4}",
                    c.hex()
                );
            }
        }
        let shares: f64 = colours.iter().map(|c| c.1).sum();
        assert!(
            weighted / shares >= 0.99,
            "{name}: weighted IoU {:.4}",
            weighted / shares
        );
    }
}

#[test]
fn the_comparison_can_fail() {
    // A file whose top element is drawn under the others gives a different picture: the
    // per-colour comparison sees it.
    let text = fixture("twemoji-1f1ef-1f1f5.svg");
    let shape = read_shape(&text, None, 30.0).expect("flag");
    assert_eq!(shape.parts.len(), 2, "white field with a hole, red disc");
    let mut swapped = shape.clone();
    swapped.parts.reverse();
    let white = swapped
        .parts
        .iter_mut()
        .find(|p| p.colour == Some(Colour::rgb(0xee, 0xee, 0xee)))
        .expect("the white field");
    white.holes.clear();
    let (reference, k) = resvg_render(&text, 400.0);
    let ours = our_render(&swapped, reference.width(), reference.height(), k);
    let red = |p: &Pixmap| -> Vec<bool> {
        p.pixels()
            .iter()
            .map(|q| q.demultiply().red() > 0xd0 && q.demultiply().green() < 0x40)
            .collect()
    };
    assert!(iou(&red(&reference), &red(&ours)) < 0.1);
}

#[test]
fn overlapping_circles_read_as_their_union() {
    // Two discs of radius r, centres d apart: 2πr² less the lens 2r²·acos(d/2r) − (d/2)·√(4r² − d²).
    let (r, d) = (20.0f64, 24.0f64);
    let s = shape(&format!(
        r#"<circle cx="30" cy="50" r="{r}"/><circle cx="{}" cy="50" r="{r}"/>"#,
        30.0 + d
    ));
    assert_eq!(s.parts.len(), 1);
    assert!(s.parts[0].holes.is_empty());
    let lens = 2.0 * r * r * (d / (2.0 * r)).acos() - 0.5 * d * (4.0 * r * r - d * d).sqrt();
    let exact = 2.0 * PI * r * r - lens;
    let got = total_area(&s);
    assert!((got - exact).abs() < 1e-4 * exact, "{got} vs {exact}");
    // The two crossing points are nodes: (30 + d/2, 50 ± √(r² − d²/4)), y flipped, up to the
    // flattening (chords 10⁻⁴ of the box's diagonal inside the arcs, crossing at an angle).
    let h = (r * r - d * d / 4.0).sqrt();
    let c = &s.parts[0].outer;
    for y in [-50.0 + h, -50.0 - h] {
        let at = glam::DVec2::new(30.0 + d / 2.0, y);
        let k = c
            .points
            .iter()
            .position(|p| (*p - at).length() < 0.02)
            .unwrap_or_else(|| panic!("no point near {at}"));
        assert!(c.nodes.contains(&k) && c.corners.contains(&k), "{at}");
    }
}

#[test]
fn strokes_are_filled_outlines_by_their_caps_and_joins() {
    let (r, len) = (4.0f64, 80.0f64);
    let line = |cap: &str| {
        total_area(&shape(&format!(
            r#"<path d="M 10 50 H 90" fill="none" stroke="black" stroke-width="{}" stroke-linecap="{cap}"/>"#,
            2.0 * r
        )))
    };
    let close = |got: f64, exact: f64| (got - exact).abs() < 1e-4 * exact;
    // Butt: the rectangle; square: half a width longer at each end; round: a stadium.
    let (butt, square, round) = (line("butt"), line("square"), line("round"));
    assert!(close(butt, 2.0 * r * len), "{butt}");
    assert!(close(square, 2.0 * r * (len + 2.0 * r)), "{square}");
    let stadium = 2.0 * r * len + PI * r * r;
    assert!(close(round, stadium), "{round} vs {stadium}");
    // A right-angled corner, 40 + 40 long, butt caps: the two arms overlap in an r × r
    // square; a miter join adds the outer r × r square, a bevel half of it, a round join a
    // quarter disc.
    let corner = |join: &str| {
        total_area(&shape(&format!(
            r#"<path d="M 10 10 L 50 10 L 50 50" fill="none" stroke="black" stroke-width="{}" stroke-linejoin="{join}"/>"#,
            2.0 * r
        )))
    };
    let arms = 2.0 * (40.0 * 2.0 * r) - r * r;
    assert!(close(corner("miter"), arms + r * r), "{}", corner("miter"));
    assert!(
        close(corner("bevel"), arms + r * r / 2.0),
        "{}",
        corner("bevel")
    );
    let quarter = arms + PI * r * r / 4.0;
    assert!(close(corner("round"), quarter), "{}", corner("round"));
    // Past the miter limit (a 90° corner needs 1.414) the miter is cut to a bevel.
    let cut = total_area(&shape(&format!(
        r#"<path d="M 10 10 L 50 10 L 50 50" fill="none" stroke="black" stroke-width="{}" stroke-miterlimit="1.2"/>"#,
        2.0 * r
    )));
    assert!(close(cut, arms + r * r / 2.0), "{cut}");
    // A stroked closed square: the band between the squares of sides 40 ± 2r.
    let band = total_area(&shape(&format!(
        r#"<rect x="30" y="30" width="40" height="40" fill="none" stroke="black" stroke-width="{}"/>"#,
        2.0 * r
    )));
    assert!(
        close(band, (40.0 + 2.0 * r).powi(2) - (40.0 - 2.0 * r).powi(2)),
        "{band}"
    );
    // Dashes "10 10" along 80: four dashes of 10.
    let dashed = shape(&format!(
        r#"<path d="M 10 50 H 90" fill="none" stroke="black" stroke-width="{}" stroke-dasharray="10 10"/>"#,
        2.0 * r
    ));
    assert_eq!(dashed.parts.len(), 4);
    assert!(close(total_area(&dashed), 4.0 * 10.0 * 2.0 * r));
}

#[test]
fn a_stroke_scales_with_its_element() {
    // A vertical line of width 4 under scale(2, 1) is 8 wide: the stroke is drawn in the
    // element's own units, as a browser does.
    let s = shape(
        r#"<g transform="scale(2 1)"><path d="M 10 10 V 40" stroke="black" stroke-width="4"/></g>"#,
    );
    let got = total_area(&s);
    assert!((got - 8.0 * 30.0).abs() < 1e-3, "{got}");
}

#[test]
fn later_elements_cover_earlier_ones_and_colours_stay_apart() {
    // A red square, then a blue one over its corner: red loses the overlap.
    let s = shape(
        r##"<rect x="10" y="10" width="40" height="40" fill="red"/><rect x="30" y="30" width="40" height="40" fill="#0000ff" fill-opacity="0.5"/>"##,
    );
    assert_eq!(s.parts.len(), 2);
    let red = Colour::rgb(255, 0, 0);
    let blue = Colour {
        a: 128,
        ..Colour::rgb(0, 0, 255)
    };
    let of = |c: Colour| -> f64 {
        s.parts
            .iter()
            .filter(|p| p.colour == Some(c))
            .map(area)
            .sum()
    };
    assert!((of(red) - (1600.0 - 400.0)).abs() < 1e-6, "{}", of(red));
    assert!((of(blue) - 1600.0).abs() < 1e-6, "{}", of(blue));
    // Fill under stroke by default; paint-order="stroke" puts the fill over it.
    let body = |order: &str| {
        format!(
            r#"<rect x="30" y="30" width="20" height="20" fill="red" stroke="blue" stroke-width="4" paint-order="{order}"/>"#
        )
    };
    let blue = Colour::rgb(0, 0, 255);
    for (order, red_area, blue_area) in [
        ("normal", 16.0 * 16.0, 24.0 * 24.0 - 16.0 * 16.0),
        ("stroke", 20.0 * 20.0, 24.0 * 24.0 - 20.0 * 20.0),
    ] {
        let s = shape(&body(order));
        let of = |c: Colour| -> f64 {
            s.parts
                .iter()
                .filter(|p| p.colour == Some(c))
                .map(area)
                .sum()
        };
        // Stroke outlines come in f32 from the stroker.
        assert!(
            (of(red) - red_area).abs() < 1e-4,
            "{order}: red {}",
            of(red)
        );
        assert!(
            (of(blue) - blue_area).abs() < 1e-4,
            "{order}: blue {}",
            of(blue)
        );
    }
    // A red disc on a white square: the square has a hole where the disc is.
    let s = shape(
        r#"<rect width="100" height="100" fill="white"/><circle cx="50" cy="50" r="20" fill="red"/>"#,
    );
    let white = s
        .parts
        .iter()
        .find(|p| p.colour == Some(Colour::rgb(255, 255, 255)))
        .expect("white");
    assert_eq!(white.holes.len(), 1);
    assert!((area(white) - (10000.0 - PI * 400.0)).abs() < 0.05 * PI * 400.0 / 100.0);
}

#[test]
fn opacities_multiply_into_the_colour() {
    let s = shape(
        r#"<g opacity="0.5"><g opacity="0.5"><rect width="10" height="10" fill="rgb(10, 20, 30)" fill-opacity="0.8"/></g></g>"#,
    );
    // 0.5 × 0.5 × 0.8 × 255 = 51.
    assert_eq!(
        s.parts[0].colour,
        Some(Colour {
            r: 10,
            g: 20,
            b: 30,
            a: 51
        })
    );
    // currentColor is black unless a color is set; a gradient takes its first stop.
    let s = shape(r#"<rect width="10" height="10" fill="currentColor"/>"#);
    assert_eq!(s.parts[0].colour, Some(Colour::rgb(0, 0, 0)));
    let s = shape(r##"<g color="#123456"><rect width="10" height="10" fill="currentColor"/></g>"##);
    assert_eq!(s.parts[0].colour, Some(Colour::rgb(0x12, 0x34, 0x56)));
    let s = shape(
        r##"<defs><linearGradient id="g"><stop offset="0" stop-color="#ff8800" stop-opacity="0.5"/><stop offset="1" stop-color="blue"/></linearGradient></defs><rect width="10" height="10" fill="url(#g)"/>"##,
    );
    assert_eq!(
        s.parts[0].colour,
        Some(Colour {
            a: 128,
            ..Colour::rgb(0xff, 0x88, 0)
        })
    );
}

#[test]
fn invisible_elements_are_not_shape() {
    // The icon with a transparent background rectangle, hidden and unused elements around it
    // reads as the icon alone.
    let icon = r#"<path d="M 20 20 L 80 20 L 50 80 Z" fill="none" stroke="black" stroke-width="4" stroke-linejoin="round"/>"#;
    let noise = r#"<rect width="100" height="100" fill="transparent"/>
        <rect width="100" height="100" opacity="0"/>
        <g style="display: none"><rect width="100" height="100"/></g>
        <rect width="100" height="100" visibility="hidden"/>
        <rect width="100" height="100" fill="none" stroke="red" stroke-width="0"/>
        <defs><rect id="r" width="100" height="100"/></defs>"#;
    let alone = shape(icon);
    assert_eq!(shape(&format!("{noise}{icon}")), alone);
    // A real Tabler icon starts with a rectangle with stroke="none" fill="none".
    let parsinta = fixture("tabler-brand-parsinta.svg");
    let s = read_shape(&parsinta, None, 30.0).expect("parsinta");
    assert!(
        s.parts
            .iter()
            .all(|p| polygon_area(&p.outer.points) < 0.5 * 24.0 * 24.0)
    );
    // Its arc at opacity .5 is a part of its own colour: black at half alpha.
    assert!(s.parts.iter().any(|p| p.colour
        == Some(Colour {
            a: 128,
            ..Colour::rgb(0, 0, 0)
        })));
    // Nothing painted at all: an error that says so.
    let e = read_shape(&svg(noise), None, 30.0).expect_err("nothing");
    assert!(matches!(e, SvgError::NothingPainted { .. }));
    assert_eq!(
        e.to_string(),
        "nothing is painted: of 4 elements, 1 hidden (visibility), 1 without fill or stroke, 2 fully transparent"
    );
}

#[test]
fn a_clip_path_cuts_what_it_clips() {
    // A disc of radius 30 clipped to the left half of the canvas: half a disc.
    let s = shape(
        r#"<clipPath id="c"><rect width="50" height="100"/></clipPath><circle cx="50" cy="50" r="30" clip-path="url(#c)"/>"#,
    );
    let got = total_area(&s);
    let exact = PI * 900.0 / 2.0;
    assert!((got - exact).abs() < 1e-4 * exact, "{got} vs {exact}");
    // The cut edge is straight: its two ends are corners.
    assert_eq!(s.parts[0].outer.corners.len(), 2);
    // The same in the clipped element's bounding-box units, and through a nested clip path
    // that changes nothing (its square holds the whole disc).
    let s = shape(
        r#"<clipPath id="o"><rect width="90" height="90"/></clipPath><clipPath id="c" clipPathUnits="objectBoundingBox" clip-path="url(#o)"><rect width="0.5" height="1"/></clipPath><circle cx="50" cy="50" r="30" clip-path="url(#c)"/>"#,
    );
    let got = total_area(&s);
    assert!((got - exact).abs() < 1e-4 * exact, "{got} vs {exact}");
    // Clipped away entirely: nothing is painted.
    let e = read_shape(
        &svg(r#"<clipPath id="c"><rect width="10" height="10"/></clipPath><circle cx="50" cy="50" r="30" clip-path="url(#c)"/>"#),
        None,
        30.0,
    )
    .expect_err("clipped away");
    assert!(e.to_string().starts_with("nothing is painted: "), "{e}");
}

#[test]
fn reading_is_deterministic() {
    for name in ICONS.iter().chain(&EMOJI) {
        let text = fixture(name);
        let a = read_shape(&text, None, 30.0).expect("reads");
        let b = read_shape(&text, None, 30.0).expect("reads");
        assert_eq!(a, b, "{name}");
    }
}

/// The narrowest fold of a closed polyline: at each point that turns back (the next segment
/// heads against the one before), the width of the triangle it makes with its neighbours
/// (twice its area over its longer leg).
fn narrowest_fold(ring: &[glam::DVec2]) -> f64 {
    let n = ring.len();
    (0..n)
        .filter_map(|i| {
            let (a, b, c) = (ring[(i + n - 1) % n], ring[i], ring[(i + 1) % n]);
            let (u, v) = (b - a, c - b);
            (u.dot(v) < 0.0).then(|| u.perp_dot(v).abs() / u.length().max(v.length()))
        })
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn outlines_united_on_the_grid_keep_no_hair_wide_fold() {
    // Uniting this emoji's layers on the integer grid folded some outlines back on
    // themselves 1e-4 of an edge off it; the triangles at such a fold were too thin to
    // factorise the interpolation's normal matrix (the file morphs: svg_shapes.rs).
    let text = fixture("twemoji-1f469-1f3fc-200d-1f3eb-teacher.svg");
    let s = read_shape(&text, None, 30.0).expect("reads");
    let hair = shapemorph::input::svg::DENSE_TOLERANCE * s.diagonal();
    for (k, p) in s.parts.iter().enumerate() {
        for ring in std::iter::once(&p.outer).chain(&p.holes) {
            let w = narrowest_fold(&ring.points);
            assert!(w > hair, "part {k}: a fold {w:.2e} wide (hair {hair:.2e})");
        }
    }
    // Unfolding changed nothing a renderer paints.
    let (painted, _) = compare(&text, 1000.0);
    assert!(painted >= 0.99, "painted IoU {painted:.4}");
}
