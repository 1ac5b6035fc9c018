//! Tests of the `morph` binary (conventions §5 files, §6 command line): exit statuses, messages, and
//! the output folder decoded back (JSON, CSV, PNG, GIF). Each test runs in its own fresh
//! folder under cargo's integration-test temp dir, which is also the process's working
//! directory, so a stray default `out/` would be seen.

use crate::common;

use std::path::Path;
use std::process::Output;

use common::{files_under, fresh_dir, hidden_entries, morph, normalise, remove_dir};
use glam::DVec2;
use serde_json::Value;
use shapemorph::input::builtin;
use shapemorph::render::scene::STRIP_GAP;
use shapemorph::{Pair, Pair3};
use tiny_skia::Pixmap;

/// The process's exit code.
fn code(out: &Output) -> i32 {
    out.status
        .code()
        .expect("morph exited (not killed by a signal)")
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn stdout(out: &Output) -> String {
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Runs morph and requires exit status `want`, showing its output otherwise.
fn morph_expect(cwd: &Path, args: &[&str], want: i32) -> Output {
    let out = morph(cwd, args);
    assert_eq!(
        code(&out),
        want,
        "morph {args:?}\nstdout: {}\nstderr: {}",
        stdout(&out),
        stderr(&out)
    );
    out
}

fn read_json(path: &Path) -> Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

fn points(v: &Value) -> Vec<DVec2> {
    v.as_array()
        .expect("an array of points")
        .iter()
        .map(|p| {
            let p = p.as_array().expect("a point");
            assert_eq!(p.len(), 2, "a point is [x, y]");
            DVec2::new(num(&p[0]), num(&p[1]))
        })
        .collect()
}

/// One decoded GIF frame: width, height and RGBA pixels.
type GifFrame = (u16, u16, Vec<u8>);

/// The frames of a GIF as shown (RGBA screens, [`common::gif_screens`]) and its logical screen
/// size, checking it loops forever.
fn decode_gif(path: &Path) -> ((u16, u16), Vec<GifFrame>) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let (screen, shown) = common::gif_screens(&bytes);
    let frames = shown.into_iter().map(|s| (screen.0, screen.1, s)).collect();
    (screen, frames)
}

fn load_png(path: &Path) -> Pixmap {
    Pixmap::load_png(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Fraction of pixels that differ from the top-left (background) pixel.
fn ink(p: &Pixmap) -> f64 {
    let bg = p.pixels()[0];
    p.pixels().iter().filter(|c| **c != bg).count() as f64 / p.pixels().len() as f64
}

/// A picture is not blank: a fair share of it is drawn, and not all of it.
fn assert_drawn(p: &Pixmap, what: &str) {
    let f = ink(p);
    assert!((0.01..0.99).contains(&f), "{what}: {:.1}% drawn", 100.0 * f);
}

const SQUARE_SOURCE: &str = "[[0,0],[1,0],[1,1],[0,1]]";
const SQUARE_TARGET: &str = "[[0,0],[2,0],[2,1],[0,1]]";

fn pair_text(source: &str, target: &str, triangles: &str) -> String {
    format!(r#"{{"name": "sq", "source": {source}, "target": {target}, "triangles": {triangles}}}"#)
}

/// conventions §6: each bad pair file gives exit status 2 and a message naming the file and the
/// defect, and nothing is written (neither the --out folder nor anything else).
#[test]
fn bad_pair_files_exit_2_and_write_nothing() {
    let (s, t) = (SQUARE_SOURCE, SQUARE_TARGET);
    let good_tris = "[[0,1,2],[0,2,3]]";
    let cases: Vec<(&str, String, Vec<&str>)> = vec![
        (
            "not-json",
            r#"{"source": [[0,0], "#.to_owned(),
            vec!["not a valid pair file"],
        ),
        (
            "counts-differ",
            pair_text(s, "[[0,0],[2,0],[2,1]]", good_tris),
            vec!["source has 4 vertices", "target has 3"],
        ),
        (
            "index-out-of-range",
            pair_text(s, t, "[[0,1,2],[0,2,7]]"),
            vec!["triangle 1", "index 7"],
        ),
        (
            "negative-index",
            pair_text(s, t, "[[0,1,2],[0,2,-1]]"),
            vec!["triangle 1", "index -1"],
        ),
        (
            "repeated-triangle",
            pair_text(s, t, "[[0,1,2],[0,2,3],[2,0,1]]"),
            vec!["triangle 2", "triangle 0"],
        ),
        (
            "repeated-vertex",
            pair_text(s, t, "[[0,1,2],[0,3,3]]"),
            vec!["triangle 1", "vertex 3"],
        ),
        (
            "degenerate",
            // Vertex 3 of the target lies on the diagonal 0–2: triangle 1 has zero area there.
            pair_text(s, "[[0,0],[2,0],[2,1],[1,0.5]]", good_tris),
            vec!["triangle 1", "degenerate", "target"],
        ),
        (
            "non-finite",
            pair_text("[[0,0],[1,0],[1,1e999],[0,1]]", t, good_tris),
            vec!["out of range", "line 1"],
        ),
        (
            "too-large",
            pair_text(s, "[[0,0],[2,0],[2,1e13],[0,1]]", good_tris),
            vec!["target vertex 2"],
        ),
        ("no-triangles", pair_text(s, t, "[]"), vec!["no triangles"]),
        (
            "unused-vertex",
            pair_text(
                "[[0,0],[1,0],[1,1],[0,1],[5,5]]",
                "[[0,0],[2,0],[2,1],[0,1],[5,5]]",
                good_tris,
            ),
            vec!["vertex 4", "no triangle"],
        ),
    ];
    for (name, text, needles) in cases {
        let dir = fresh_dir(&format!("bad-pair-{name}"));
        let input = dir.join(format!("{name}.json"));
        std::fs::write(&input, text).expect("write the pair file");
        let out_dir = dir.join("out");
        let out = morph_expect(
            &dir,
            &[
                "simulate",
                "--input",
                input.to_str().expect("a UTF-8 path"),
                "--out",
                out_dir.to_str().expect("a UTF-8 path"),
                "--size",
                "96x64",
            ],
            2,
        );
        let err = stderr(&out);
        assert!(
            err.contains(input.to_str().expect("UTF-8")),
            "{name}: the message names the file: {err}"
        );
        for needle in needles {
            assert!(err.contains(needle), "{name}: no '{needle}' in: {err}");
        }
        assert!(!out_dir.exists(), "{name}: the output folder was created");
        assert_eq!(files_under(&dir), [format!("{name}.json")], "{name}");
        remove_dir(&dir);
    }

    // A file that does not exist.
    let dir = fresh_dir("bad-pair-missing");
    let input = dir.join("missing.json");
    let out_dir = dir.join("out");
    let out = morph_expect(
        &dir,
        &[
            "simulate",
            "--input",
            input.to_str().expect("UTF-8"),
            "--out",
            out_dir.to_str().expect("UTF-8"),
        ],
        2,
    );
    let err = stderr(&out);
    assert!(err.contains(input.to_str().expect("UTF-8")), "{err}");
    assert!(err.contains("cannot read"), "{err}");
    assert!(files_under(&dir).is_empty());
    remove_dir(&dir);
}

/// conventions §6: bad arguments give exit status 2 and write nothing; where the value reaches the
/// library's checks the message names the flag.
#[test]
fn bad_arguments_exit_2() {
    let cases: Vec<(&str, Vec<&str>, Option<&str>)> = vec![
        (
            "unknown-example",
            vec!["simulate", "--example", "no-such-pair"],
            Some("no-such-pair"),
        ),
        (
            "one-frame",
            vec!["simulate", "--example", "bar-bend-90", "--frames", "1"],
            Some("--frames"),
        ),
        (
            "negative-edge-weight",
            vec!["simulate", "--example", "bar-bend-90", "--w-edge", "-1"],
            None,
        ),
        (
            "negative-edge-weight-eq",
            vec!["simulate", "--example", "bar-bend-90", "--w-edge=-1"],
            Some("--w-edge"),
        ),
        (
            "zero-width",
            vec!["simulate", "--example", "bar-bend-90", "--size", "0x10"],
            Some("--size"),
        ),
        (
            "not-a-size",
            vec!["simulate", "--example", "bar-bend-90", "--size", "96"],
            Some("--size"),
        ),
        (
            "input-and-example",
            vec![
                "simulate",
                "--input",
                "pair.json",
                "--example",
                "bar-bend-90",
            ],
            Some("--input"),
        ),
        ("no-input", vec!["simulate"], None),
        (
            "zero-step",
            vec!["simulate", "--example", "bar-bend-90", "--step", "0"],
            Some("--step"),
        ),
        (
            "momentum-one",
            vec!["simulate", "--example", "bar-bend-90", "--momentum", "1"],
            Some("--momentum"),
        ),
        (
            "unknown-stepper",
            vec![
                "simulate",
                "--example",
                "bar-bend-90",
                "--stepper",
                "newton",
            ],
            Some("newton"),
        ),
        (
            "zero-fps",
            vec!["simulate", "--example", "bar-bend-90", "--fps", "0"],
            Some("--fps"),
        ),
        ("unknown-command", vec!["transmogrify"], None),
    ];
    for (name, mut args, needle) in cases {
        let dir = fresh_dir(&format!("bad-args-{name}"));
        let out_dir = dir.join("out");
        args.extend(["--out", out_dir.to_str().expect("UTF-8")]);
        let out = morph_expect(&dir, &args, 2);
        if let Some(needle) = needle {
            let err = stderr(&out);
            assert!(err.contains(needle), "{name}: no '{needle}' in: {err}");
        }
        assert!(files_under(&dir).is_empty(), "{name}: wrote something");
        remove_dir(&dir);
    }
}

/// conventions §6: a diverging run exits 3, says at which iteration and suggests a smaller step, and
/// still writes what it computed.
#[test]
fn diverging_run_exits_3_and_keeps_its_output() {
    let dir = fresh_dir("diverged");
    let out = morph_expect(
        &dir,
        &[
            "simulate",
            "--example",
            "bar-bend-180",
            "--stepper",
            "gd",
            "--step",
            "50",
            "--frames",
            "4",
            "--size",
            "96x64",
            "--out",
            "out",
        ],
        3,
    );
    let err = stderr(&out);
    let traj = read_json(&dir.join("out/trajectory.json"));
    let summary = &traj["summary"];
    assert_eq!(summary["stop"], "diverged");
    assert_eq!(summary["converged"], false);
    let iterations = summary["iterations"].as_u64().expect("iterations");
    assert!(
        err.contains(&format!("iteration {iterations}")),
        "the message names iteration {iterations}: {err}"
    );
    // The suggested step is a number below the one that diverged.
    let suggested: f64 = err
        .split("--step ")
        .nth(1)
        .and_then(|rest| rest.split([',', ' ']).next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no '--step <value>' suggestion in: {err}"));
    assert!(suggested > 0.0 && suggested < 50.0, "suggested {suggested}");
    // What was computed is there: the last frame is the diverged iterate.
    let frames = traj["frames"].as_array().expect("frames");
    assert_eq!(
        frames.last().expect("a frame")["iteration"].as_u64(),
        Some(iterations)
    );
    let csv = std::fs::read_to_string(dir.join("out/energy.csv")).expect("energy.csv");
    assert_eq!(csv.lines().count() as u64, 1 + iterations + 1);
    assert!(dir.join("out/morph.gif").exists());
    remove_dir(&dir);
}

/// conventions §5: a normal run writes every file of the output folder, each decoding to what the
/// run computed: trajectory.json (in input units), energy.csv, the frame PNGs, morph.gif
/// and strip.png; no temporary file is left behind.
#[test]
fn normal_run_writes_the_whole_output_folder() {
    let dir = fresh_dir("normal");
    let out = morph_expect(
        &dir,
        &[
            "simulate",
            "--example",
            "bar-bend-90",
            "--frames",
            "12",
            "--size",
            "96x64",
            "--strip-frames",
            "4",
            "--strip-height",
            "32",
            "--out",
            "out",
        ],
        0,
    );
    assert!(stdout(&out).contains("bar-bend-90"));
    let out_dir = dir.join("out");
    let pair = builtin::example("bar-bend-90").expect("built-in");
    let n = pair.vertex_count();

    // trajectory.json
    let traj = read_json(&out_dir.join("trajectory.json"));
    assert_eq!(traj["command"], "simulate");
    let params = &traj["params"];
    assert_eq!(params["frames"], 12);
    assert_eq!(params["stepper"], "lbfgs");
    assert_eq!(params["end"], "target");
    assert_eq!(params["input"]["example"], "bar-bend-90");
    let triangles: Vec<[usize; 3]> =
        serde_json::from_value(traj["triangles"].clone()).expect("triangles");
    assert_eq!(triangles, pair.triangles());
    let frames = traj["frames"].as_array().expect("frames");
    assert_eq!(frames.len(), 12);
    let summary = &traj["summary"];
    let iterations = summary["iterations"].as_u64().expect("iterations");
    let q = normalise(pair.target(), pair.target());
    let mut frame_iterations = Vec::new();
    let mut min_ratio = f64::INFINITY;
    for (k, f) in frames.iter().enumerate() {
        assert_eq!(f["index"], k);
        assert!(f.get("t").is_none(), "simulation frames have no t");
        let it = f["iteration"].as_u64().expect("iteration");
        frame_iterations.push(it);
        let e = &f["energy"];
        let [total, shape, edge, area, centroid] =
            ["total", "shape", "edge", "area", "centroid"].map(|key| num(&e[key]));
        assert!(
            (shape + edge + area + centroid - total).abs() <= 1e-12 * total.max(1.0),
            "frame {k}: terms do not sum to the total"
        );
        let v = points(&f["vertices"]);
        assert_eq!(v.len(), n);
        // Normalised units for the energy, recomputed from the written vertices.
        let want = common::spec_energy(
            &normalise(&v, pair.target()),
            &q,
            pair.triangles(),
            [1.0; 4],
        );
        assert!(
            (want[0] - total).abs() <= 1e-9 * total.max(1e-3),
            "frame {k}: energy {total} vs {}",
            want[0]
        );
        min_ratio = min_ratio.min(common::min_ratio(pair.source(), &v, pair.triangles()));
        if k == 0 {
            // Input units: frame 0 is the source as given.
            assert_eq!(it, 0);
            for (a, b) in v.iter().zip(pair.source()) {
                assert!((*a - *b).length() < 1e-12, "frame 0: {a} vs {b}");
            }
        }
        if k == 11 {
            assert_eq!(it, iterations);
            // A converged run ends on the target as placed (`--end target`, the default).
            for (a, b) in v.iter().zip(pair.target()) {
                assert!((*a - *b).length() < 1e-9, "last frame: {a} vs {b}");
            }
        }
    }
    // Frames between two iterates carry the earlier one's number.
    assert!(frame_iterations.windows(2).all(|w| w[0] <= w[1]));
    assert_eq!(summary["converged"], true);
    assert!(num(&summary["procrustes"]) < 1e-3);
    // Over every iterate: at most the minimum over the kept frames; nothing flipped here.
    assert!(num(&summary["min_area_ratio"]) <= min_ratio + 1e-12);
    assert!(num(&summary["min_area_ratio"]) > 0.0);
    assert_eq!(summary["flips"]["frames"], 0);
    assert_eq!(summary["crossing_frames"], 0);

    // energy.csv
    let csv = std::fs::read_to_string(out_dir.join("energy.csv")).expect("energy.csv");
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some("iteration,total,shape,edge,area,centroid,procrustes")
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| {
            let cells: Vec<f64> = l.split(',').map(|c| c.parse().expect("a number")).collect();
            assert_eq!(cells.len(), 7, "{l}");
            cells
        })
        .collect();
    assert_eq!(rows.len() as u64, iterations + 1);
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r[0], i as f64);
        assert!((r[2] + r[3] + r[4] + r[5] - r[1]).abs() <= 1e-12 * r[1].max(1.0));
    }
    // Frame 0 is iteration 0; the other frames lie between iterates (their energies were
    // checked against the formulas above).
    assert!(common::close(
        rows[0][1],
        num(&frames[0]["energy"]["total"]),
        1e-12
    ));
    let last = rows.last().expect("a row");
    assert!(common::close(last[6], num(&summary["procrustes"]), 1e-12));

    // frames/*.png
    let names: Vec<String> = files_under(&out_dir.join("frames"));
    let want: Vec<String> = (0..12).map(|i| format!("frame_{i:05}.png")).collect();
    assert_eq!(names, want);
    let pngs: Vec<Pixmap> = names
        .iter()
        .map(|name| load_png(&out_dir.join("frames").join(name)))
        .collect();
    for (name, p) in names.iter().zip(&pngs) {
        assert_eq!((p.width(), p.height()), (96, 64), "{name}");
        assert_drawn(p, name);
    }
    assert_ne!(pngs[0].data(), pngs[11].data(), "the shape moves");

    // morph.gif: 12 frames of 96×64, each close to its PNG (a palette may round colours).
    let (screen, gif_frames) = decode_gif(&out_dir.join("morph.gif"));
    assert_eq!(screen, (96, 64));
    assert_eq!(gif_frames.len(), 12);
    for (k, (w, h, rgba)) in gif_frames.iter().enumerate() {
        assert_eq!((*w, *h), (96, 64), "GIF frame {k}");
        let png = pngs[k].data();
        assert_eq!(rgba.len(), png.len());
        let diff: u64 = rgba
            .iter()
            .zip(png)
            .enumerate()
            .filter(|(i, _)| i % 4 != 3)
            .map(|(_, (a, b))| u64::from(a.abs_diff(*b)))
            .sum();
        let mean = diff as f64 / (96.0 * 64.0 * 3.0);
        assert!(
            mean < 4.0,
            "GIF frame {k} is {mean:.2} per channel from its PNG"
        );
    }

    // strip.png: 4 cells of 48×32 (the frame's aspect at the strip height), gaps between.
    let strip = load_png(&out_dir.join("strip.png"));
    assert_eq!(
        (strip.width(), strip.height()),
        (4 * 48 + 3 * STRIP_GAP, 32)
    );
    assert_drawn(&strip, "strip.png");

    assert_eq!(hidden_entries(&dir), Vec::<std::path::PathBuf>::new());
    remove_dir(&dir);
}

/// `--no-images` writes only trajectory.json and energy.csv; `--no-write` writes nothing and
/// prints the same summary as JSON.
#[test]
fn no_images_and_no_write() {
    let dir = fresh_dir("no-images");
    let base = ["simulate", "--example", "disk-squash", "--frames", "6"];
    let mut args = base.to_vec();
    args.extend(["--no-images", "--out", "out"]);
    morph_expect(&dir, &args, 0);
    assert_eq!(files_under(&dir), ["out/energy.csv", "out/trajectory.json"]);
    let written = read_json(&dir.join("out/trajectory.json"))["summary"].clone();
    remove_dir(&dir);

    let dir = fresh_dir("no-write");
    let mut args = base.to_vec();
    args.extend(["--no-write", "--out", "out"]);
    let out = morph_expect(&dir, &args, 0);
    assert!(files_under(&dir).is_empty(), "--no-write wrote files");
    assert!(!dir.join("out").exists());
    let printed: Value = serde_json::from_str(&stdout(&out)).expect("stdout is JSON");
    for key in ["converged", "iterations", "procrustes", "min_area_ratio"] {
        assert!(printed.get(key).is_some(), "no '{key}' in {printed}");
        assert_eq!(printed[key], written[key], "{key}");
    }
    assert_eq!(printed["converged"], true);
    remove_dir(&dir);
}

/// A rerun into the same folder with fewer frames leaves exactly the new frames.
#[test]
fn rerun_with_fewer_frames_leaves_only_the_new_ones() {
    let dir = fresh_dir("rerun");
    let run = |frames: &str| {
        morph_expect(
            &dir,
            &[
                "simulate",
                "--example",
                "bar-bend-90",
                "--frames",
                frames,
                "--size",
                "96x64",
                "--out",
                "out",
            ],
            0,
        )
    };
    run("12");
    assert_eq!(files_under(&dir.join("out/frames")).len(), 12);
    run("5");
    let want: Vec<String> = (0..5).map(|i| format!("frame_{i:05}.png")).collect();
    assert_eq!(files_under(&dir.join("out/frames")), want);
    let traj = read_json(&dir.join("out/trajectory.json"));
    assert_eq!(traj["frames"].as_array().map(Vec::len), Some(5));
    assert_eq!(decode_gif(&dir.join("out/morph.gif")).1.len(), 5);
    assert_eq!(hidden_entries(&dir), Vec::<std::path::PathBuf>::new());
    remove_dir(&dir);
}

/// `morph examples` lists every built-in pair; `--write DIR` writes each as a pair file that
/// loads back as the built-in (to rounding here; bit-for-bit in
/// `written_examples_load_back_bit_for_bit`).
#[test]
fn examples_list_and_write() {
    let dir = fresh_dir("examples");
    let out = morph_expect(&dir, &["examples"], 0);
    let listing = stdout(&out);
    for name in builtin::ALL.iter().map(|e| e.name) {
        assert!(
            listing
                .lines()
                .any(|l| l.split_whitespace().next() == Some(name)),
            "'{name}' not listed:\n{listing}"
        );
    }
    assert!(files_under(&dir).is_empty(), "listing wrote files");

    morph_expect(&dir, &["examples", "--write", "pairs"], 0);
    let mut want: Vec<String> = builtin::ALL
        .iter()
        .filter(|e| e.dimension() == 2)
        .map(|e| e.name)
        .chain(
            builtin::ALL
                .iter()
                .filter(|e| e.dimension() == 3)
                .map(|e| e.name),
        )
        .map(|n| format!("{n}.json"))
        .collect();
    want.sort();
    assert_eq!(files_under(&dir.join("pairs")), want);
    for name in builtin::ALL
        .iter()
        .filter(|e| e.dimension() == 3)
        .map(|e| e.name)
    {
        let loaded = Pair3::load(&dir.join("pairs").join(format!("{name}.json")))
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(Some(loaded), builtin::space_example(name), "{name}");
    }
    for name in builtin::ALL
        .iter()
        .filter(|e| e.dimension() == 2)
        .map(|e| e.name)
    {
        let loaded = <Pair>::load(&dir.join("pairs").join(format!("{name}.json")))
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let builtin = builtin::example(name).expect("built-in");
        assert_eq!(loaded.name(), Some(name));
        assert_eq!(loaded.triangles(), builtin.triangles(), "{name}");
        for (a, b) in [
            (loaded.source(), builtin.source()),
            (loaded.target(), builtin.target()),
        ] {
            assert_eq!(a.len(), b.len(), "{name}");
            for (p, q) in a.iter().zip(b) {
                assert!(
                    (*p - *q).length() <= 1e-15 * q.length().max(1.0),
                    "{name}: {p} vs {q}"
                );
            }
        }
    }
    remove_dir(&dir);
}

/// The pair files `morph examples --write` writes load back equal to the built-ins, bit for
/// bit (a pair file is the shared input format: writing and reading it must not move points).
#[test]
fn written_examples_load_back_bit_for_bit() {
    let dir = fresh_dir("examples-exact");
    morph_expect(&dir, &["examples", "--write", "pairs"], 0);
    let mut moved = Vec::new();
    for name in builtin::ALL
        .iter()
        .filter(|e| e.dimension() == 2)
        .map(|e| e.name)
    {
        let loaded = <Pair>::load(&dir.join("pairs").join(format!("{name}.json")))
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let builtin = builtin::example(name).expect("built-in");
        // The same in memory, without the CLI.
        let again = <Pair>::from_json(&builtin.to_json()).expect("valid");
        assert_eq!(loaded, again, "{name}: the CLI wrote something else");
        let count = loaded
            .source()
            .iter()
            .chain(loaded.target())
            .zip(builtin.source().iter().chain(builtin.target()))
            .filter(|(a, b)| a != b)
            .count();
        if count > 0 {
            moved.push(format!("{name}: {count} points moved"));
        }
    }
    assert!(moved.is_empty(), "{moved:?}");
    remove_dir(&dir);
}

/// `morph demo` writes figure 1 (two strips stacked: about twice a strip's height), its
/// animation and both runs, the shape-only one short of the target and the all-terms one
/// converged, and prints a table with both rows.
#[test]
fn demo_writes_figure_1() {
    let dir = fresh_dir("demo");
    let out = morph_expect(
        &dir,
        &[
            "demo",
            "--out",
            "demo",
            "--size",
            "96x64",
            "--strip-height",
            "40",
        ],
        0,
    );
    let d = dir.join("demo");
    let figure = load_png(&d.join("figure1.png"));
    let strip = load_png(&d.join("shape-only/strip.png"));
    assert_eq!(strip.height(), 40);
    // The rows are the strips behind a label band wide enough for "2. shape-only".
    let band = shapemorph::render::label::text_width("2. shape-only", 1);
    assert!(
        figure.width() >= strip.width() + band,
        "figure {} px wide, strip {}",
        figure.width(),
        strip.width()
    );
    assert!(
        (2 * strip.height()..=2 * strip.height() + 2 * STRIP_GAP).contains(&figure.height()),
        "figure {}px tall, strip {}px",
        figure.height(),
        strip.height()
    );
    assert_drawn(&figure, "figure1.png");
    let (screen, frames) = decode_gif(&d.join("figure1.gif"));
    assert!(frames.len() >= 2, "figure1.gif has {} frames", frames.len());
    // Each GIF frame shows both rows: a label band and one strip cell (60×40 at 96:64),
    // stacked twice.
    assert!(screen.0 >= 60 + band as u16, "{screen:?}");
    assert!(
        (80..=80 + 2 * STRIP_GAP as u16).contains(&screen.1),
        "{screen:?}"
    );

    let shape_only = read_json(&d.join("shape-only/trajectory.json"));
    let all_terms = read_json(&d.join("all-terms/trajectory.json"));
    assert_eq!(shape_only["summary"]["converged"], false);
    assert_eq!(all_terms["summary"]["converged"], true);
    assert!(num(&shape_only["summary"]["procrustes"]) > 0.1);

    let table = stdout(&out);
    let row = |label: &str| {
        table
            .lines()
            .find(|l| l.starts_with(label))
            .unwrap_or_else(|| panic!("no '{label}' row in:\n{table}"))
            .to_owned()
    };
    assert!(row("shape-only").contains("false"), "{table}");
    assert!(row("all-terms").contains("true"), "{table}");
    assert_eq!(hidden_entries(&dir), Vec::<std::path::PathBuf>::new());
    remove_dir(&dir);
}

/// The same input and options twice give byte-identical files.
#[test]
fn same_run_twice_gives_identical_bytes() {
    let dir = fresh_dir("twice");
    let input = dir.join("pair.json");
    let pair = builtin::example("figure-arm").expect("built-in");
    std::fs::write(&input, pair.to_json()).expect("write the pair");
    for out in ["a", "b"] {
        morph_expect(
            &dir,
            &[
                "simulate",
                "--input",
                "pair.json",
                "--frames",
                "8",
                "--size",
                "96x64",
                "--out",
                out,
            ],
            0,
        );
    }
    let files = files_under(&dir.join("a"));
    assert_eq!(files, files_under(&dir.join("b")));
    for must in [
        "trajectory.json",
        "energy.csv",
        "morph.gif",
        "strip.png",
        "frames/frame_00000.png",
        "frames/frame_00007.png",
    ] {
        assert!(files.iter().any(|f| f == must), "no {must}");
    }
    for f in &files {
        let a = std::fs::read(dir.join("a").join(f)).expect("read");
        let b = std::fs::read(dir.join("b").join(f)).expect("read");
        assert!(a == b, "{f} differs between identical runs");
    }
    remove_dir(&dir);
}

/// The simulation flags reach the run (recorded in params and visible in the files), and the
/// default output folder is out/<name>-simulate, named after the pair or else the file.
#[test]
fn flags_reach_the_run_and_default_folder_names() {
    let dir = fresh_dir("flags");
    // The report's top row: the shape term alone is a valid (exit 0) but unconverged result.
    morph_expect(
        &dir,
        &[
            "simulate",
            "--example",
            "bar-bend-180",
            "--w-shape",
            "1",
            "--w-edge",
            "0",
            "--w-area",
            "0",
            "--w-centroid",
            "0",
            "--log-every",
            "10",
            "--spacing",
            "iterations",
            "--frames",
            "5",
            "--no-images",
        ],
        0,
    );
    let folder = dir.join("out/bar-bend-180-simulate");
    let traj = read_json(&folder.join("trajectory.json"));
    assert_eq!(traj["summary"]["converged"], false);
    assert!(num(&traj["summary"]["procrustes"]) > 0.1);
    let w = &traj["params"]["weights"];
    assert_eq!(
        [
            w["shape"].clone(),
            w["edge"].clone(),
            w["area"].clone(),
            w["centroid"].clone()
        ],
        [1.0, 0.0, 0.0, 0.0].map(Value::from)
    );
    for frame in traj["frames"].as_array().expect("frames") {
        let e = &frame["energy"];
        assert_eq!(
            (num(&e["edge"]), num(&e["area"]), num(&e["centroid"])),
            (0.0, 0.0, 0.0)
        );
    }
    let n = traj["summary"]["iterations"].as_u64().expect("iterations");
    let csv = std::fs::read_to_string(folder.join("energy.csv")).expect("energy.csv");
    let logged: Vec<u64> = csv
        .lines()
        .skip(1)
        .map(|l| {
            l.split(',')
                .next()
                .and_then(|c| c.parse().ok())
                .expect("iteration")
        })
        .collect();
    let want: Vec<u64> = (0..=n).filter(|i| i % 10 == 0 || *i == n).collect();
    assert_eq!(logged, want);
    // Evenly spaced iterations.
    let its: Vec<f64> = traj["frames"]
        .as_array()
        .expect("frames")
        .iter()
        .map(|f| num(&f["iteration"]))
        .collect();
    let gap = n as f64 / 4.0;
    for (k, it) in its.iter().enumerate() {
        assert!((it - k as f64 * gap).abs() <= 0.25 * gap + 1.0, "{its:?}");
    }

    // An unnamed pair file is named after its stem; --align moves frame 0 onto Q.
    let pair = builtin::example("figure-arm").expect("built-in");
    let unnamed = Pair::new(
        None,
        pair.source().to_vec(),
        pair.target().to_vec(),
        pair.triangles().to_vec(),
    )
    .expect("valid");
    std::fs::write(dir.join("arm.json"), unnamed.to_json()).expect("write");
    morph_expect(
        &dir,
        &[
            "simulate",
            "--input",
            "arm.json",
            "--align",
            "--frames",
            "3",
            "--no-images",
        ],
        0,
    );
    let traj = read_json(&dir.join("out/arm-simulate/trajectory.json"));
    assert_eq!(traj["params"]["align"], true);
    let f0 = points(&traj["frames"][0]["vertices"]);
    let d = shapemorph::math::procrustes::procrustes_distance(pair.source(), pair.target());
    assert!((common::rms_distance(&f0, pair.target()) - d).abs() < 1e-9);
    assert!(common::rms_distance(pair.source(), pair.target()) > d + 1e-6);
    remove_dir(&dir);
}

/// `morph interpolate` writes the output folder with a `t` per frame, from V(0) = P to V(1) = Q.
#[test]
fn interpolate_writes_frames_from_p_to_q() {
    let dir = fresh_dir("interpolate-run");
    let out = dir.join("run");
    let out_s = out.to_string_lossy().into_owned();
    for interp in ["linear", "polar", "exp"] {
        morph_expect(
            &dir,
            &[
                "interpolate",
                "--example",
                "bar-bend-180",
                "--interp",
                interp,
                "--frames",
                "7",
                "--size",
                "96x64",
                "--out",
                &out_s,
            ],
            0,
        );
        let json = read_json(&out.join("trajectory.json"));
        assert_eq!(json["command"], "interpolate");
        assert_eq!(json["params"]["interp"], interp);
        let frames = json["frames"].as_array().expect("frames");
        assert_eq!(frames.len(), 7);
        for (k, f) in frames.iter().enumerate() {
            assert!((num(&f["t"]) - k as f64 / 6.0).abs() < 1e-15);
        }
        let pair = builtin::example("bar-bend-180").expect("bar");
        assert!(common::rms_distance(&points(&frames[0]["vertices"]), pair.source()) < 1e-9);
        assert!(common::rms_distance(&points(&frames[6]["vertices"]), pair.target()) < 1e-9);
        assert_eq!(common::files_under(&out.join("frames")).len(), 7);
        assert!(!out.join("energy.csv").exists());
        let ((w, h), gif) = decode_gif(&out.join("morph.gif"));
        assert_eq!(((w, h), gif.len()), ((96, 64), 7));
    }
    remove_dir(&dir);
}

/// A target triangle turned over: exit 2 naming the file and the triangles for polar/exp,
/// fine for linear.
#[test]
fn interpolate_refuses_opposite_orientation_for_polar_and_exp() {
    let dir = fresh_dir("interpolate-flip");
    // The second triangle's target is mirrored: (0,2,3) goes clockwise.
    let text = pair_text(
        SQUARE_SOURCE,
        "[[0,0],[2,0],[2,1],[3,0.5]]",
        "[[0,1,2],[0,2,3]]",
    );
    let input = dir.join("flip.json");
    std::fs::write(&input, text).expect("write");
    let input_s = input.to_string_lossy().into_owned();
    let out_s = dir.join("out").to_string_lossy().into_owned();
    for interp in ["polar", "exp"] {
        let out = morph_expect(
            &dir,
            &[
                "interpolate",
                "--input",
                &input_s,
                "--interp",
                interp,
                "--out",
                &out_s,
            ],
            2,
        );
        let msg = stderr(&out);
        assert!(
            msg.contains("flip.json") && msg.contains("triangles 1") && msg.contains("opposite"),
            "{msg}"
        );
        assert!(!dir.join("out").exists());
    }
    morph_expect(
        &dir,
        &[
            "interpolate",
            "--input",
            &input_s,
            "--interp",
            "linear",
            "--no-write",
        ],
        0,
    );
    let out = morph_expect(
        &dir,
        &[
            "interpolate",
            "--example",
            "bar-bend-90",
            "--pin",
            "100000",
            "--no-write",
        ],
        2,
    );
    assert!(stderr(&out).contains("--pin"));
    remove_dir(&dir);
}

/// `morph compare` writes compare.png (one labelled row per method), compare.gif and
/// legend.txt, in the order given.
#[test]
fn compare_writes_rows_in_order() {
    let dir = fresh_dir("compare");
    let out = dir.join("cmp");
    let out_s = out.to_string_lossy().into_owned();
    morph_expect(
        &dir,
        &[
            "compare",
            "--example",
            "bar-bend-90",
            "--methods",
            "exp,simulate,linear",
            "--frames",
            "9",
            "--size",
            "96x64",
            "--strip-frames",
            "4",
            "--strip-height",
            "40",
            "--out",
            &out_s,
        ],
        0,
    );
    let legend = std::fs::read_to_string(out.join("legend.txt")).expect("legend");
    let labels: Vec<&str> = legend
        .lines()
        .map(|l| l.split('"').nth(1).unwrap_or(""))
        .collect();
    assert_eq!(labels, ["exp", "simulate", "linear"]);
    let png = load_png(&out.join("compare.png"));
    // Three rows of 40 px cells (plus gaps).
    assert!(
        png.height() >= 3 * 40 && png.height() < 3 * 40 + 40,
        "{}",
        png.height()
    );
    assert_drawn(&png, "compare.png");
    let (_, frames) = decode_gif(&out.join("compare.gif"));
    assert_eq!(frames.len(), 60);
    let out = morph_expect(
        &dir,
        &[
            "compare",
            "--example",
            "bar-bend-90",
            "--methods",
            "polar,cubic",
        ],
        2,
    );
    assert!(stderr(&out).contains("cubic"));
    remove_dir(&dir);
}

/// `--quiet` prints nothing on stdout; `--json` prints one JSON document a script can read.
#[test]
fn quiet_and_json_on_every_command() {
    let dir = fresh_dir("quiet-json");
    let out_s = dir.join("run").to_string_lossy().into_owned();
    let quiet = morph_expect(
        &dir,
        &[
            "simulate",
            "--example",
            "bar-bend-90",
            "--no-images",
            "--out",
            &out_s,
            "--quiet",
        ],
        0,
    );
    assert!(quiet.stdout.is_empty(), "{}", stdout(&quiet));
    let json = morph_expect(
        &dir,
        &[
            "simulate",
            "--example",
            "bar-bend-90",
            "--no-images",
            "--out",
            &out_s,
            "--json",
        ],
        0,
    );
    let v: Value = serde_json::from_slice(&json.stdout).expect("simulate --json is JSON");
    assert_eq!(v["summary"]["converged"], true);
    let json = morph_expect(
        &dir,
        &[
            "--json",
            "interpolate",
            "--example",
            "bar-bend-90",
            "--no-images",
            "--out",
            &out_s,
        ],
        0,
    );
    let v: Value = serde_json::from_slice(&json.stdout).expect("interpolate --json is JSON");
    assert!(num(&v["summary"]["procrustes"]) < 1e-9);
    let json = morph_expect(&dir, &["examples", "--json"], 0);
    let v: Value = serde_json::from_slice(&json.stdout).expect("examples --json is JSON");
    let names: Vec<&str> = v
        .as_array()
        .expect("a list")
        .iter()
        .filter_map(|e| e["name"].as_str())
        .collect();
    assert_eq!(
        names,
        builtin::ALL
            .iter()
            .filter(|e| e.dimension() == 2)
            .map(|e| e.name)
            .chain(
                builtin::ALL
                    .iter()
                    .filter(|e| e.dimension() == 3)
                    .map(|e| e.name)
            )
            .collect::<Vec<_>>()
    );
    remove_dir(&dir);
}

/// `morph render` of a finished run's trajectory.json reproduces its frames, GIF and strip
/// byte for byte with the same options, and draws other sizes without recomputing.
#[test]
fn render_reproduces_a_run() {
    let dir = fresh_dir("render");
    let run = dir.join("run");
    let again = dir.join("again");
    let (run_s, again_s) = (
        run.to_string_lossy().into_owned(),
        again.to_string_lossy().into_owned(),
    );
    morph_expect(
        &dir,
        &[
            "simulate",
            "--example",
            "figure-arm",
            "--frames",
            "9",
            "--size",
            "96x64",
            "--out",
            &run_s,
        ],
        0,
    );
    let traj = run.join("trajectory.json").to_string_lossy().into_owned();
    morph_expect(
        &dir,
        &["render", &traj, "--size", "96x64", "--out", &again_s],
        0,
    );
    for file in [
        "frames/frame_00000.png",
        "frames/frame_00008.png",
        "morph.gif",
        "strip.png",
        "trajectory.json",
    ] {
        let (a, b) = (
            std::fs::read(run.join(file)).expect("original"),
            std::fs::read(again.join(file)).expect("rendered"),
        );
        assert!(a == b, "{file} differs after render");
    }
    let big = dir.join("big");
    morph_expect(
        &dir,
        &[
            "render",
            &traj,
            "--size",
            "160x120",
            "--strip-frames",
            "3",
            "--out",
            &big.to_string_lossy(),
        ],
        0,
    );
    let frame = load_png(&big.join("frames/frame_00004.png"));
    assert_eq!((frame.width(), frame.height()), (160, 120));
    // A broken trajectory file: exit 2 naming it.
    std::fs::write(dir.join("broken.json"), "{\"frames\": []}").expect("write");
    let out = morph_expect(
        &dir,
        &[
            "render",
            &dir.join("broken.json").to_string_lossy(),
            "--out",
            &dir.join("x").to_string_lossy(),
        ],
        2,
    );
    assert!(stderr(&out).contains("broken.json"));
    assert!(!dir.join("x").exists());
    remove_dir(&dir);
}

/// Every simulate output has energy.png: the energy plot at its default size, not blank.
#[test]
fn simulate_writes_an_energy_plot() {
    let dir = fresh_dir("energy-plot");
    let out = dir.join("run");
    morph_expect(
        &dir,
        &[
            "simulate",
            "--example",
            "bar-bend-90",
            "--frames",
            "5",
            "--size",
            "96x64",
            "--out",
            &out.to_string_lossy(),
        ],
        0,
    );
    let plot = load_png(&out.join("energy.png"));
    assert_eq!(
        (plot.width(), plot.height()),
        shapemorph::render::plot::DEFAULT_SIZE
    );
    assert_drawn(&plot, "energy.png");
    // --no-images writes no pictures at all.
    let bare = dir.join("bare");
    morph_expect(
        &dir,
        &[
            "simulate",
            "--example",
            "bar-bend-90",
            "--no-images",
            "--out",
            &bare.to_string_lossy(),
        ],
        0,
    );
    assert!(!bare.join("energy.png").exists());
    remove_dir(&dir);
}

/// `--colour-by` fills triangles by distortion and puts a colour bar beside every frame and the
/// strip; a flipped triangle is magenta.
#[test]
fn colour_by_distortion_adds_a_bar_and_marks_flips() {
    let dir = fresh_dir("colour-by");
    let out = dir.join("run");
    morph_expect(
        &dir,
        &[
            "interpolate",
            "--example",
            "bar-bend-90",
            "--frames",
            "5",
            "--size",
            "96x64",
            "--colour-by",
            "stretch",
            "--out",
            &out.to_string_lossy(),
        ],
        0,
    );
    let frame = load_png(&out.join("frames/frame_00002.png"));
    assert_eq!(frame.height(), 64);
    assert_eq!(
        frame.width(),
        96 + shapemorph::render::distortion::BAR_WIDTH
    );
    let ((w, h), gif) = decode_gif(&out.join("morph.gif"));
    assert_eq!(
        (u32::from(w), u32::from(h), gif.len()),
        (96 + shapemorph::render::distortion::BAR_WIDTH, 64, 5)
    );
    // A square whose second triangle is turned over in the target (allowed for linear): in
    // frame 0 that triangle is opposite to its target, so it is drawn magenta.
    let input = dir.join("flip.json");
    std::fs::write(
        &input,
        pair_text(
            SQUARE_SOURCE,
            "[[0,0],[2,0],[2,1],[3,0.5]]",
            "[[0,1,2],[0,2,3]]",
        ),
    )
    .expect("write");
    let out = dir.join("flip");
    morph_expect(
        &dir,
        &[
            "interpolate",
            "--input",
            &input.to_string_lossy(),
            "--interp",
            "linear",
            "--frames",
            "3",
            "--size",
            "128x128",
            "--colour-by",
            "area",
            "--no-target-outline",
            "--no-wireframe",
            "--out",
            &out.to_string_lossy(),
        ],
        0,
    );
    let first = load_png(&out.join("frames/frame_00000.png"));
    let magenta = first
        .pixels()
        .iter()
        .enumerate()
        .filter(|(i, p)| {
            (*i as u32 % first.width()) < 128 && (p.red(), p.green(), p.blue()) == (255, 0, 255)
        })
        .count();
    assert!(
        magenta > 500,
        "the turned-over triangle should be drawn magenta ({magenta} px)"
    );
    let out = morph_expect(
        &dir,
        &[
            "interpolate",
            "--example",
            "bar-bend-90",
            "--colour-by",
            "wobble",
            "--no-write",
        ],
        2,
    );
    assert!(stderr(&out).contains("wobble"));
    remove_dir(&dir);
}

/// A morph whose triangles invert is still a result: exit status 0, but a warning on stderr
/// saying how many, where and what to try — also with `--json` (stdout stays one JSON value),
/// not with `--quiet`. A clean morph prints nothing on stderr.
#[test]
fn flipped_morphs_warn_on_stderr_and_exit_0() {
    let dir = fresh_dir("flips-warn");
    // The 300° bar turned by 150°: linear blending inverts triangles mid-way.
    let bar = builtin::example("bar-bend-300").expect("bar");
    let centre = shapemorph::math::geometry::centroid(bar.target());
    let motion = shapemorph::RigidMotion::<shapemorph::Plane>::from_angle(
        150f64.to_radians(),
        centre,
        centre,
    );
    let pair = Pair::new(
        Some("bar-turned".into()),
        bar.source().to_vec(),
        motion.apply_all(bar.target()),
        bar.triangles().to_vec(),
    )
    .expect("valid");
    std::fs::write(dir.join("bar.json"), pair.to_json()).expect("write the pair");
    let args = |interp: &'static str, out: &'static str| {
        vec![
            "interpolate",
            "--input",
            "bar.json",
            "--interp",
            interp,
            "--no-images",
            "--out",
            out,
        ]
    };
    let out = morph_expect(&dir, &args("linear", "lin"), 0);
    let summary = read_json(&dir.join("lin/trajectory.json"))["summary"].clone();
    let flips = &summary["flips"];
    let (frames, most) = (
        flips["frames"].as_u64().unwrap(),
        flips["most_elements"].as_u64().unwrap(),
    );
    assert!(frames > 0 && most > 0, "{summary}");
    let err = stderr(&out);
    assert!(err.starts_with("morph: warning: "), "{err}");
    assert!(
        err.contains(&format!(
            "up to {most} triangles inverted, in {frames} of 60 frames"
        )),
        "{err}"
    );
    assert!(
        err.contains(&format!("at frame {}", flips["worst_at"])),
        "{err}"
    );
    assert!(
        err.contains("--interp polar or exp instead of linear"),
        "{err}"
    );
    assert!(err.lines().count() <= 2, "{err}");

    // --json: stdout is the JSON report alone, the warning still on stderr.
    let mut json = args("linear", "lin-json");
    json.push("--json");
    let out = morph_expect(&dir, &json, 0);
    let printed: Value = serde_json::from_str(&stdout(&out)).expect("stdout is JSON");
    assert_eq!(printed["summary"]["flips"], *flips);
    assert!(
        stderr(&out).contains("triangles inverted"),
        "{}",
        stderr(&out)
    );

    // --quiet: nothing at all.
    let mut quiet = args("linear", "lin-quiet");
    quiet.push("--quiet");
    let out = morph_expect(&dir, &quiet, 0);
    assert_eq!(stderr(&out), "");

    // polar keeps every triangle: no warning, and the summary still carries zeros.
    let out = morph_expect(&dir, &args("polar", "polar"), 0);
    assert_eq!(stderr(&out), "");
    let summary = read_json(&dir.join("polar/trajectory.json"))["summary"].clone();
    assert_eq!(summary["flips"]["frames"], 0);
    assert_eq!(summary["flips"]["most_elements"], 0);
    assert_eq!(summary["crossing_frames"], 0);

    // A simulation that flips triangles early and recovers: counted over every iterate, with
    // the simulator's advice.
    let out = morph_expect(
        &dir,
        &[
            "simulate",
            "--example",
            "disk-squash",
            "--stepper",
            "momentum",
            "--step",
            "0.12",
            "--max-iters",
            "200",
            "--no-write",
        ],
        0,
    );
    let printed: Value = serde_json::from_str(&stdout(&out)).expect("--no-write prints JSON");
    assert_eq!(printed["converged"], true);
    let err = stderr(&out);
    let iterates = printed["iterations"].as_u64().unwrap() + 1;
    assert!(
        err.contains(&format!(
            "in {} of {iterates} iterates",
            printed["flips"]["frames"]
        )),
        "{err}"
    );
    assert!(
        err.contains("a smaller --step or a larger --w-area"),
        "{err}"
    );
    remove_dir(&dir);
}

/// Every command's `--help` (long and short) names each of its flags, and its value choices
/// keep their descriptions now that the library's enums are the flags' value types.
#[test]
fn help_of_every_command_names_every_flag() {
    const GLOBAL: &str = "--quiet --json --config --help";
    const INPUT: &str = "--input --example --source --target --points --tolerance --match \
                         --start --vertices --refine --path-id";
    const RENDER: &str = "--size --fps --no-wireframe --no-target-outline --strip-frames \
                          --strip-height --colour-by --view --perspective --fov";
    const INTERPOLATION: &str = "--error --pin --area-weights --turns --no-consistency --align \
                                 --frames --tets";
    const OUTPUT: &str = "--out --no-images --no-write --obj";
    let commands: [(&[&str], String); 10] = [
        (&[], "--version".into()),
        (&["demo"], format!("--out {RENDER}")),
        (
            &["simulate"],
            format!(
                "{INPUT} --step --stepper --momentum --w-shape --w-edge --w-area --w-centroid \
                 --w-volume --tets --max-iters --tol --align --frames --spacing --log-every \
                 {OUTPUT} {RENDER}"
            ),
        ),
        (
            &["interpolate"],
            format!("{INPUT} --interp {INTERPOLATION} {OUTPUT} {RENDER}"),
        ),
        (
            &["compare"],
            format!("{INPUT} --methods {INTERPOLATION} --out {RENDER}"),
        ),
        (&["prepare"], format!("{INPUT} --out {RENDER}")),
        (&["render"], format!("--out {RENDER}")),
        (&["config"], String::new()),
        (&["examples"], "--write".into()),
        (
            &["sweep"],
            format!(
                "{INPUT} --stepper --step --momentum --w-shape --w-edge --w-area --w-centroid \
                 --max-iters --tol --align --frames --spacing --shard --out --size --jobs"
            ),
        ),
    ];
    let dir = fresh_dir("cli-help");
    let mut all = commands.to_vec();
    all.push((&["sweep", "merge"], "--out --size".into()));
    for (words, flags) in all {
        for help in ["--help", "-h"] {
            let mut args: Vec<&str> = words.to_vec();
            args.push(help);
            let out = morph(&dir, &args);
            assert_eq!(code(&out), 0, "morph {args:?}: {}", stderr(&out));
            let text = stdout(&out);
            // Each flag as a whole word of the help (`--step` is not `--step-…`).
            let named = |flag: &str| {
                text.match_indices(flag).any(|(at, _)| {
                    text[at + flag.len()..]
                        .chars()
                        .next()
                        .is_none_or(|c| !(c.is_ascii_alphanumeric() || c == '-'))
                })
            };
            for flag in flags.split_whitespace().chain(GLOBAL.split_whitespace()) {
                assert!(named(flag), "morph {args:?} does not list {flag}:\n{text}");
            }
        }
    }
    // The value choices are described in the long help, as before the enums moved.
    let long = stdout(&morph(&dir, &["simulate", "--help"]));
    for choice in [
        "- adaptive: Accelerated descent that never lets the energy rise",
        "- gd:       Fixed-step gradient descent X ← X − δ∇E (the report's algorithm)",
        "- momentum: Heavy ball: v ← μv − δ∇E, X ← X + v",
        "- displacement: Evenly along the cumulative RMS vertex displacement",
        "- placed:   As placed: translation and scale allowed, rotation not",
        "- face: One ghost per face",
    ] {
        assert!(
            long.contains(choice),
            "simulate --help lost {choice:?}:\n{long}"
        );
    }
    let long = stdout(&morph(&dir, &["interpolate", "--help"]));
    for choice in [
        "- linear: (1 − t) I + t A",
        "- exp:    R(tθ) S^t (Kaji et al. 2012)",
        "- frobenius: ‖A − B‖²: quadratic, one factorisation",
        "- symmetric: ‖S(A) − S(B)‖²: rotation-invariant",
    ] {
        assert!(
            long.contains(choice),
            "interpolate --help lost {choice:?}:\n{long}"
        );
    }
    remove_dir(&dir);
}
