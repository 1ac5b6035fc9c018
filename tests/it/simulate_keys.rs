//! `morph simulate --keys` end to end (docs/conventions.md §7, simulated keys): the run folder
//! of a 2D and a 3D key sequence decoded back and checked against the key shapes (every key
//! at its frame, as placed), the `leg` column of `energy.csv` against the legs recorded in
//! `trajectory.json`, every picture a pair run writes, and bad `--key-times` refused with
//! exit 2 before any work.

use crate::common;

use std::path::Path;

use common::{fresh_dir, morph, procrustes_normalised, remove_dir, rms_distance, rms_radius};
use shapemorph::input::builtin::key_set;
use shapemorph::mesh::shapes::AnyShapes;
use shapemorph::{Trajectory, Trajectory3};
use tiny_skia::Pixmap;

/// Runs morph in `cwd`, requiring exit status `want`; returns its stderr.
fn run(cwd: &Path, args: &[&str], want: i32) -> String {
    let out = morph(cwd, args);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(want), "morph {args:?}: {stderr}");
    stderr
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The `leg` column of `energy.csv` checked against `legs` (each leg's first iteration and
/// count): leg j holds the rows after its first iteration up to its last, leg 0 also row 0.
fn check_energy_legs(csv: &str, legs: &[serde_json::Value]) {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
    assert_eq!(header.first(), Some(&"iteration"));
    assert_eq!(header.last(), Some(&"leg"));
    let mut rows = 0;
    for line in lines {
        let cells: Vec<&str> = line.split(',').collect();
        let iteration: u64 = cells[0].parse().expect("an iteration");
        let leg: usize = cells[cells.len() - 1].parse().expect("a leg");
        let l = &legs[leg];
        let first = l["first_iteration"].as_u64().expect("first_iteration");
        let last = first + l["iterations"].as_u64().expect("iterations");
        assert!(
            (iteration > first || iteration == 0) && iteration <= last,
            "row at iteration {iteration} is not in leg {leg} ({first}, {last}]"
        );
        rows += 1;
    }
    assert!(rows > legs.len(), "a row per iteration");
}

#[test]
fn plane_key_runs_write_every_output_with_the_keys_at_their_frames() {
    let dir = fresh_dir("simulate-keys-plane");
    run(
        &dir,
        &[
            "simulate",
            "--keys",
            "bar-keys",
            "--key-times",
            "0,0.25,1",
            "--frames",
            "9",
            "--format",
            "png,svg,gif,html",
            "--out",
            "k",
        ],
        0,
    );
    let Some(AnyShapes::Plane(shapes)) = key_set("bar-keys") else {
        panic!("bar-keys is a plane key set")
    };
    let out = dir.join("k");
    let t: Trajectory =
        serde_json::from_str(&read(&out.join("trajectory.json"))).expect("trajectory.json");
    assert_eq!(t.command, "simulate");
    assert_eq!(t.frames.len(), 9);
    assert_eq!(t.params["keys"], 3);
    // Keys at 0, 0.25, 1 of 9 frames: frames 0, round(0.25 · 8) = 2 and 8.
    assert_eq!(t.params["key_frames"], serde_json::json!([0, 2, 8]));
    for (frame, key) in [(0, 0), (2, 1), (8, 2)] {
        let (v, k) = (&t.frames[frame].vertices, shapes.shape(key));
        let procrustes = procrustes_normalised(v, k);
        assert!(
            procrustes < 1e-3,
            "frame {frame}: {procrustes:e} from key {key}"
        );
        let placed = rms_distance(v, k) / rms_radius(k);
        assert!(
            placed < 1e-9,
            "frame {frame} is {placed:e} off key {key} as placed"
        );
    }
    let legs = t.params["legs"].as_array().expect("legs");
    assert_eq!(legs.len(), 2);
    assert!(
        legs.iter()
            .all(|l| l["converged"] == true && l["stop"] == "converged")
    );
    assert_eq!(legs[1]["key"], 2);
    assert!(t.summary.converged);
    assert_eq!(
        t.summary.iterations as u64,
        legs.iter()
            .map(|l| l["iterations"].as_u64().expect("iterations"))
            .sum::<u64>()
    );
    assert_eq!(t.params["input"]["keys"], serde_json::json!(["bar-keys"]));
    check_energy_legs(&read(&out.join("energy.csv")), legs);
    // Every picture of a pair run, decoded: a PNG and an SVG per frame, the GIF's frames, the
    // strip, the energy plot, the animated SVG and the viewer.
    let first = Pixmap::load_png(out.join("frames/frame_00000.png")).expect("frame 0");
    for k in 0..9 {
        let png = Pixmap::load_png(out.join(format!("frames/frame_{k:05}.png"))).expect("png");
        assert_eq!((png.width(), png.height()), (first.width(), first.height()));
        let svg = read(&out.join(format!("frames/frame_{k:05}.svg")));
        usvg::Tree::from_str(&svg, &usvg::Options::default()).expect("an SVG frame parses");
    }
    assert!(!out.join("frames/frame_00009.png").exists());
    let gif = std::fs::read(out.join("morph.gif")).expect("morph.gif");
    let (_, screens) = common::gif_screens(&gif);
    assert_eq!(screens.len(), 9);
    for name in ["strip.png", "energy.png"] {
        Pixmap::load_png(out.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
    }
    let animated = read(&out.join("morph.svg"));
    usvg::Tree::from_str(&animated, &usvg::Options::default()).expect("morph.svg parses");
    let page = read(&out.join("morph.html"));
    assert!(page.starts_with("<!DOCTYPE html>"));
    assert!(page.contains("<title>morph simulate bar-keys</title>"));
    remove_dir(&dir);
}

#[test]
fn space_key_runs_pass_every_key() {
    let dir = fresh_dir("simulate-keys-space");
    run(
        &dir,
        &[
            "simulate",
            "--keys",
            "tube-keys",
            "--frames",
            "7",
            "--format",
            "png,gif,html",
            "--size",
            "160x120",
            "--out",
            "k",
        ],
        0,
    );
    let Some(AnyShapes::Space(shapes)) = key_set("tube-keys") else {
        panic!("tube-keys is a space key set")
    };
    let out = dir.join("k");
    let t: Trajectory3 =
        serde_json::from_str(&read(&out.join("trajectory.json"))).expect("trajectory.json");
    assert_eq!(t.frames.len(), 7);
    assert_eq!(t.params["key_frames"], serde_json::json!([0, 3, 6]));
    for (frame, key) in [(0, 0), (3, 1), (6, 2)] {
        let k = shapes.shape(key);
        let mean = k.iter().sum::<glam::DVec3>() / k.len() as f64;
        let radius =
            (k.iter().map(|p| (*p - mean).length_squared()).sum::<f64>() / k.len() as f64).sqrt();
        let gap = t.frames[frame]
            .vertices
            .iter()
            .zip(k)
            .map(|(a, b)| (*a - *b).length())
            .fold(0.0, f64::max)
            / radius;
        assert!(gap < 1e-9, "frame {frame} is {gap:e} off key {key}");
    }
    assert!(t.summary.converged);
    check_energy_legs(
        &read(&out.join("energy.csv")),
        t.params["legs"].as_array().expect("legs"),
    );
    for k in 0..7 {
        Pixmap::load_png(out.join(format!("frames/frame_{k:05}.png"))).expect("a frame");
    }
    let (_, screens) = common::gif_screens(&std::fs::read(out.join("morph.gif")).expect("gif"));
    assert_eq!(screens.len(), 7);
    assert!(read(&out.join("morph.html")).starts_with("<!DOCTYPE html>"));
    remove_dir(&dir);
}

#[test]
fn bad_key_times_exit_2_naming_the_flag_and_write_nothing() {
    let dir = fresh_dir("simulate-keys-bad");
    for (times, says) in [
        ("0,1", "2 times given for 3 keys"),
        ("0,0.5,0.5", "must increase strictly"),
        ("0,0.001,1", "fall on the same frame"),
        ("0,nan,1", "not a finite number"),
    ] {
        let stderr = run(
            &dir,
            &[
                "simulate",
                "--keys",
                "bar-keys",
                "--key-times",
                times,
                "--out",
                "k",
            ],
            2,
        );
        assert!(
            stderr.contains("--key-times") && stderr.contains(says),
            "{times}: {stderr}"
        );
        assert!(
            !dir.join("k/trajectory.json").exists(),
            "{times}: nothing written"
        );
    }
    // Even key times need a frame per key too; svg is refused for a sequence in space.
    let stderr = run(
        &dir,
        &[
            "simulate",
            "--keys",
            "bar-keys",
            "--frames",
            "2",
            "--no-write",
        ],
        2,
    );
    assert!(stderr.contains("--frames"), "{stderr}");
    let stderr = run(
        &dir,
        &[
            "simulate",
            "--keys",
            "tube-keys",
            "--format",
            "svg",
            "--out",
            "s",
        ],
        2,
    );
    assert!(stderr.contains("svg"), "{stderr}");
    remove_dir(&dir);
}
