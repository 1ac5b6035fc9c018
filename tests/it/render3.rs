//! 3D outputs: a run of a mesh in space written by `write_run` (every file decodes back, the
//! GIF is deterministic), frames stable and in one fixed view, distortion colouring, and the
//! 3D comparison with one shared camera.

use crate::common;

use std::fs;

use glam::{DQuat, DVec3};
use shapemorph::math::dim::Space;
use shapemorph::method::simulate::LogRow;
use shapemorph::record::trajectory::{Frame, Summary, Trajectory3};
use shapemorph::render::distortion::Measure;
use shapemorph::render::scene::{RenderOptions, STRIP_GAP, Scene};
use shapemorph::render::space::{Camera, View};
use shapemorph::workflow::compare::{COMPARE_GIF_FRAMES, Row, compare_image, write_compare};
use shapemorph::write::formats::Formats;
use shapemorph::write::output::write_run;
use shapemorph::{Terms, Triangle};
use tiny_skia::Pixmap;

/// The closed surface of the box [0, size] divided into `n` cells per axis, outward wound:
/// every lattice point on the surface once, two triangles per surface cell.
fn box_mesh(n: [usize; 3], size: DVec3) -> (Vec<DVec3>, Vec<Triangle>) {
    let mut index = std::collections::BTreeMap::new();
    let mut points = Vec::new();
    let mut id = |c: [usize; 3], points: &mut Vec<DVec3>| -> usize {
        *index.entry(c).or_insert_with(|| {
            let p = DVec3::new(
                size.x * c[0] as f64 / n[0] as f64,
                size.y * c[1] as f64 / n[1] as f64,
                size.z * c[2] as f64 / n[2] as f64,
            );
            points.push(p);
            points.len() - 1
        })
    };
    let mut triangles = Vec::new();
    for axis in 0..3 {
        let (u, v) = ((axis + 1) % 3, (axis + 2) % 3); // e_u × e_v = e_axis
        for side in [0, n[axis]] {
            for i in 0..n[u] {
                for j in 0..n[v] {
                    let corner = |di: usize, dj: usize| {
                        let mut c = [0; 3];
                        c[axis] = side;
                        c[u] = i + di;
                        c[v] = j + dj;
                        c
                    };
                    let q = [corner(0, 0), corner(1, 0), corner(1, 1), corner(0, 1)]
                        .map(|c| id(c, &mut points));
                    let (a, b) = ([q[0], q[1], q[2]], [q[0], q[2], q[3]]);
                    if side == 0 {
                        triangles.push([a[0], a[2], a[1]]);
                        triangles.push([b[0], b[2], b[1]]);
                    } else {
                        triangles.push(a);
                        triangles.push(b);
                    }
                }
            }
        }
    }
    (points, triangles)
}

/// A bar 4 × 1 × 1 twisted by t · 90° about its long (x) axis, `n` frames.
fn twist_run(n: usize) -> Trajectory3 {
    let (rest, triangles) = box_mesh([8, 2, 2], DVec3::new(4.0, 1.0, 1.0));
    let at = |t: f64| -> Vec<DVec3> {
        rest.iter()
            .map(|&p| {
                let q = p - DVec3::new(0.0, 0.5, 0.5);
                DQuat::from_rotation_x(t * p.x / 4.0 * std::f64::consts::FRAC_PI_2) * q
            })
            .collect()
    };
    let frames = (0..n)
        .map(|i| {
            let t = i as f64 / (n - 1) as f64;
            Frame {
                index: i,
                t: Some(t),
                iteration: None,
                energy: None,
                vertices: at(t),
            }
        })
        .collect();
    Trajectory3 {
        command: "test".into(),
        params: serde_json::json!({"twist": 90}),
        triangles,
        colours: None,
        key_colours: None,
        target: at(1.0),
        frames,
        view_box: None,
        summary: Summary {
            converged: true,
            iterations: n,
            procrustes: 0.0,
            min_area_ratio: 1.0,
            flips: shapemorph::record::trajectory::Flips {
                worst_ratio: 1.0,
                ..shapemorph::record::trajectory::Flips::NONE
            },
            crossing_frames: None,
            stop: "done".into(),
            reason: None,
        },
    }
}

/// Small frames so the test stays fast.
fn small() -> RenderOptions {
    RenderOptions {
        width: 96,
        height: 64,
        strip_frames: 4,
        strip_height: 32,
        ..RenderOptions::default()
    }
}

/// The frames of a GIF as shown ([`common::gif_screens`]) with the screen size.
fn decode_gif(bytes: &[u8]) -> (u16, u16, Vec<Vec<u8>>) {
    let ((w, h), frames) = common::gif_screens(bytes);
    (w, h, frames)
}

/// The straight RGB bytes of a pixmap.
fn rgb(p: &Pixmap) -> Vec<u8> {
    p.pixels()
        .iter()
        .flat_map(|c| {
            let c = c.demultiply();
            [c.red(), c.green(), c.blue()]
        })
        .collect()
}

#[test]
fn a_3d_run_writes_every_file_and_each_decodes() {
    let run = twist_run(6);
    let render = small();
    let scene = Scene::<Space>::new(&run, &render, &Camera::default());
    let log: Vec<LogRow> = (0..3)
        .map(|i| LogRow {
            iteration: i,
            terms: Terms {
                total: 1.0 / (1.0 + i as f64),
                shape: 0.5 / (1.0 + i as f64),
                edge: 0.5 / (1.0 + i as f64),
                area: 0.0,
                centroid: 0.0,
                volume: Some(0.25 / (1.0 + i as f64)),
            },
            procrustes: 0.1 / (1.0 + i as f64),
        })
        .collect();
    let dir = common::fresh_dir("render3-write-run");
    // a stale frame from a longer earlier run is removed
    fs::create_dir_all(dir.join("frames")).expect("frames dir");
    fs::write(dir.join("frames/frame_00009.png"), b"old").expect("stale frame");
    let written = write_run(&dir, &scene, Some(&log), Formats::DEFAULT).expect("written");
    let mut expected: Vec<String> = [
        "trajectory.json",
        "energy.csv",
        "energy.png",
        "morph.gif",
        "strip.png",
        "strip.gif",
    ]
    .map(String::from)
    .to_vec();
    expected.extend((0..6).map(|i| format!("frames/frame_{i:05}.png")));
    expected.sort();
    assert_eq!(common::files_under(&dir), expected);
    assert_eq!(written.files.len(), expected.len());
    assert!(common::hidden_entries(&dir).is_empty());

    let back: Trajectory3 =
        shapemorph::input::trajectory_file::load(&dir.join("trajectory.json")).expect("loads");
    assert_eq!(back, run);
    assert_eq!(
        shapemorph::input::trajectory_file::dimension(&dir.join("trajectory.json")).expect("dim"),
        3
    );
    let csv = fs::read_to_string(dir.join("energy.csv")).expect("csv");
    assert_eq!(csv.lines().count(), 1 + log.len());
    Pixmap::decode_png(&fs::read(dir.join("energy.png")).expect("png")).expect("decodes");

    let frames = scene.frames();
    for (i, frame) in frames.iter().enumerate() {
        let png = fs::read(dir.join(format!("frames/frame_{i:05}.png"))).expect("frame");
        let decoded = Pixmap::decode_png(&png).expect("decodes");
        assert_eq!((decoded.width(), decoded.height()), (96, 64));
        assert_eq!(decoded.data(), frame.data());
    }
    let gif = fs::read(dir.join("morph.gif")).expect("gif");
    let (w, h, gif_frames) = decode_gif(&gif);
    assert_eq!((w, h, gif_frames.len()), (96, 64, 6));
    // a 3D frame holds more shades than a 2D one, but the palette keeps them close
    for (src, out) in frames.iter().zip(&gif_frames) {
        let src = rgb(src);
        let out: Vec<u8> = out
            .chunks_exact(4)
            .flat_map(|c| [c[0], c[1], c[2]])
            .collect();
        let err: u64 = src
            .iter()
            .zip(&out)
            .map(|(a, b)| u64::from(a.abs_diff(*b)))
            .sum();
        assert!((err as f64) / (src.len() as f64) < 4.0);
    }
    let strip = Pixmap::decode_png(&fs::read(dir.join("strip.png")).expect("strip")).expect("png");
    let (cw, ch) = render.strip_cell();
    assert_eq!(
        (strip.width(), strip.height()),
        (4 * cw + 3 * STRIP_GAP, ch)
    );
    let (sw, sh, strip_frames) = decode_gif(&fs::read(dir.join("strip.gif")).expect("gif"));
    assert_eq!(
        (u32::from(sw), u32::from(sh), strip_frames.len()),
        (strip.width(), ch, 1)
    );

    // Writing again gives byte-identical files.
    let again = common::fresh_dir("render3-write-run-again");
    write_run(
        &again,
        &Scene::<Space>::new(&run, &render, &Camera::default()),
        Some(&log),
        Formats::DEFAULT,
    )
    .expect("written again");
    for name in [
        "morph.gif",
        "strip.png",
        "frames/frame_00003.png",
        "trajectory.json",
    ] {
        assert_eq!(
            fs::read(dir.join(name)).expect("first"),
            fs::read(again.join(name)).expect("second"),
            "{name}"
        );
    }
    common::remove_dir(&dir);
    common::remove_dir(&again);
}

#[test]
fn frames_are_non_blank_stable_and_in_one_view() {
    let mut run = twist_run(5);
    // frame 3 repeats frame 1: a scene at rest between them
    run.frames[3].vertices = run.frames[1].vertices.clone();
    let render = RenderOptions {
        target_outline: false,
        ..small()
    };
    let scene = Scene::<Space>::new(&run, &render, &Camera::default());
    let all = scene.frames();
    assert_eq!(all[1].data(), all[3].data());
    assert_ne!(all[0].data(), all[4].data());
    // a frame drawn alone is the same as drawn with the others: the view is fixed per run
    let alone = scene.frames_at(&[4], scene.size());
    assert_eq!(alone[0].data(), all[4].data());
    // the fitted view holds every vertex of every frame inside the image
    let view = scene.view();
    for f in &run.frames {
        for &p in &f.vertices {
            let (x, y) = view.to_pixel(p).expect("drawable");
            assert!((0.0..=96.0).contains(&x) && (0.0..=64.0).contains(&y));
        }
    }
    // non-blank: a good share of the picture is ink
    let bg = render.style.background;
    let ink = rgb(&all[0]).chunks_exact(3).filter(|c| *c != bg).count();
    assert!(ink > 96 * 64 / 10, "{ink}");
    // the same frames through a perspective camera differ but are as stable
    let persp = Scene::<Space>::new(&run, &render, &Camera::default().perspective(40.0));
    let p = persp.frames();
    assert_eq!(p[1].data(), p[3].data());
    assert_ne!(p[0].data(), all[0].data());
}

#[test]
fn target_silhouette_shows_where_the_target_sticks_out() {
    // The target is the twisted bar, which is also the last frame.
    let run = twist_run(3);
    let render = RenderOptions {
        width: 128,
        height: 96,
        ..small()
    };
    let with = Scene::<Space>::new(&run, &render, &Camera::default());
    let without = Scene::<Space>::new(
        &run,
        &RenderOptions {
            target_outline: false,
            ..render
        },
        &Camera::default(),
    );
    let (a, b) = (with.frames(), without.frames());
    let grey = render.style.outline;
    let ghostly = |images: &[Pixmap], k: usize| {
        rgb(&images[k])
            .chunks_exact(3)
            .filter(|c| *c == grey)
            .count()
    };
    // Beside the untwisted first frame the ghost shows in its own colour; on the last frame
    // (the target itself) it hides under the mesh but for anti-aliased slivers.
    assert!(ghostly(&a, 0) > 20, "{} {}", ghostly(&a, 0), ghostly(&a, 2));
    assert!(ghostly(&a, 2) * 4 < ghostly(&a, 0), "{}", ghostly(&a, 2));
    assert_eq!(ghostly(&b, 0), 0);
}

#[test]
fn colour_by_distortion_in_space() {
    let run = twist_run(4);
    let render = RenderOptions {
        colour_by: Some(Measure::Stretch),
        target_outline: false,
        ..small()
    };
    let scene = Scene::<Space>::new(&run, &render, &Camera::default());
    let (measure, max) = scene.distortion_scale().expect("colouring");
    assert_eq!(measure, Measure::Stretch);
    assert!(max > 0.01, "the twist strains the faces: {max}");
    let frames = scene.frames();
    // the colour bar widens every frame
    assert!(frames.iter().all(|f| f.width() > 96 && f.height() == 64));
    // the last frame is the target itself: every face unstrained, drawn in shades of the
    // ramp's first colour (dark purple), so no pixel is greener than it is blue
    let stride = frames[0].width() as usize;
    let last = rgb(&frames[3]);
    let first = rgb(&frames[0]);
    // pixels of the frame (left of the bar) that are greener than blue and fairly green
    let greenish = |img: &[u8]| {
        (0..64usize)
            .flat_map(|y| (0..96usize).map(move |x| 3 * (y * stride + x)))
            .filter(|&i| img[i + 1] > img[i + 2] && img[i + 1] > 100)
            .count()
    };
    assert_eq!(greenish(&last), 0);
    assert!(greenish(&first) > 50);
}

#[test]
fn comparison_of_3d_rows_shares_one_camera() {
    let short = twist_run(3);
    let mut wide = twist_run(5);
    // the second run ends twice as long: the shared view must hold it
    for f in wide.frames.iter_mut() {
        let t = f.t.unwrap_or(0.0);
        for p in f.vertices.iter_mut() {
            p.x *= 1.0 + t;
        }
    }
    wide.target = wide.frames[4].vertices.clone();
    let render = RenderOptions {
        target_outline: false,
        ..small()
    };
    let camera = Camera::new(20.0, 25.0);
    let rows = [Row::new("short", &short), Row::new("wide", &wide)];
    let figure = compare_image::<Space>(&rows, &render, &camera).expect("figure");
    let (cw, ch) = render.strip_cell();
    assert_eq!(figure.height(), 2 * ch + STRIP_GAP);
    let band = figure.width() - 4 * cw - 3 * STRIP_GAP;
    // both runs start from the same box: in one view their first cells are identical
    let cell = |r: u32, c: u32| -> Vec<u8> {
        let (x0, y0) = (band + c * (cw + STRIP_GAP), r * (ch + STRIP_GAP));
        (y0..y0 + ch)
            .flat_map(|y| (x0..x0 + cw).map(move |x| (x, y)))
            .flat_map(|(x, y)| {
                let c = figure.pixel(x, y).expect("inside").demultiply();
                [c.red(), c.green(), c.blue()]
            })
            .collect()
    };
    assert_eq!(cell(0, 0), cell(1, 0));
    assert_ne!(cell(0, 3), cell(1, 3));
    // the shared view is the one fitted over both runs
    let all: Vec<DVec3> = [&short, &wide]
        .iter()
        .flat_map(|r| r.frames.iter().flat_map(|f| f.vertices.iter().copied()))
        .collect();
    let fitted = View::fit(&camera, &[&all], &[], 96, 64, render.style.margin);
    let shared = shapemorph::render::scene::shared_view(
        &[
            Scene::<Space>::new(&short, &render, &camera),
            Scene::<Space>::new(&wide, &render, &camera),
        ],
        &render,
        &camera,
    );
    assert_eq!(shared, fitted);

    let dir = common::fresh_dir("render3-compare");
    let files = write_compare::<Space>(&dir, &rows, &render, &camera).expect("written");
    let png = Pixmap::decode_png(&fs::read(&files[0]).expect("png")).expect("decodes");
    assert_eq!(png.data(), figure.data());
    let gif = fs::read(&files[1]).expect("gif");
    let (_, gh, gif_frames) = decode_gif(&gif);
    assert_eq!(
        (u32::from(gh), gif_frames.len()),
        (2 * ch + STRIP_GAP, COMPARE_GIF_FRAMES)
    );
    let legend = fs::read_to_string(&files[2]).expect("legend");
    assert_eq!(legend.lines().count(), 2);
    // deterministic: written again, the GIF is the same bytes
    write_compare::<Space>(&dir, &rows, &render, &camera).expect("again");
    assert_eq!(fs::read(&files[1]).expect("gif"), gif);
    // a bad camera is refused as bad input, before anything is written
    let bad = Camera::new(0.0, 120.0);
    let err = write_compare::<Space>(&dir.join("bad"), &rows, &render, &bad).expect_err("refused");
    assert!(err.is_bad_input());
    assert!(!dir.join("bad").exists());
    common::remove_dir(&dir);
}
