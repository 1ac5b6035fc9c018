//! Real shapes in, through the `morph` binary (docs/formats.md): outline pairs, SVG and OBJ files,
//! `morph prepare`, and bad inputs that exit 2 naming the file and write nothing.

use crate::common;

use std::path::Path;

use common::{fresh_dir, morph, remove_dir};
use shapemorph::Pair;
use shapemorph::input::pair_file;
use shapemorph::math::geometry::triangle_area;

fn code(out: &std::process::Output) -> i32 {
    out.status.code().expect("exited")
}

fn stderr(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn example(path: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join(path)
        .to_string_lossy()
        .into_owned()
}

/// The pair morph prepare wrote is valid, positively oriented in both shapes (a compatible
/// triangulation) and has a picture.
fn check_prepared(dir: &Path) -> Pair {
    let pair: Pair = pair_file::load(&dir.join("pair.json")).expect("a valid pair file");
    for &t in pair.triangles() {
        assert!(triangle_area(pair.source(), t) > 0.0 && triangle_area(pair.target(), t) > 0.0);
    }
    let png = tiny_skia::Pixmap::load_png(dir.join("prepare.png")).expect("prepare.png decodes");
    assert!(png.width() > png.height(), "two shapes side by side");
    pair
}

#[test]
fn prepare_from_an_outline_pair_and_from_svgs() {
    let dir = fresh_dir("prepare");
    let outline_file = example("examples/outlines/blob-to-star.json");
    let outlines: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&outline_file).expect("read")).expect("json");
    let ring = |key: &str| -> Vec<[f64; 2]> {
        outlines[key]
            .as_array()
            .expect("ring")
            .iter()
            .map(|p| [p[0].as_f64().expect("x"), p[1].as_f64().expect("y")])
            .collect()
    };
    let (ring_s, ring_t) = (ring("source_outline"), ring("target_outline"));
    for (vertices, refine) in [(200, 0), (120, 1)] {
        let out = dir.join(format!("outline-{vertices}-{refine}"));
        let run = morph(
            &dir,
            &[
                "prepare",
                "--input",
                &outline_file,
                "--vertices",
                &vertices.to_string(),
                "--refine",
                &refine.to_string(),
                "--size",
                "96x96",
                "--out",
                out.to_str().expect("utf-8"),
            ],
        );
        assert_eq!(code(&run), 0, "{}", stderr(&run));
        let pair = check_prepared(&out);
        // The outline's points come first, unchanged, in both shapes.
        let n = ring_s.len();
        for k in 0..n {
            assert_eq!(pair.source()[k].to_array(), ring_s[k]);
            assert_eq!(pair.target()[k].to_array(), ring_t[k]);
        }
        // Interior Steiner vertices at about the asked density (before refinement).
        if refine == 0 {
            let v = pair.vertex_count() as f64;
            assert!((v - 200.0).abs() <= 30.0, "{v} vertices for 200 asked");
        } else {
            assert!(pair.vertex_count() > 2 * 120, "{}", pair.vertex_count());
        }
    }
    // Outlines, shapes with holes, shapes of two parts.
    let svgs = [
        ("star", "blob"),
        ("blob", "letter"),
        ("hand", "blob"),
        ("donut", "frame"),
        ("dots", "bars"),
    ];
    for (a, b) in svgs {
        let out = dir.join(format!("{a}-{b}"));
        let run = morph(
            &dir,
            &[
                "prepare",
                "--source",
                &example(&format!("examples/svg/{a}.svg")),
                "--target",
                &example(&format!("examples/svg/{b}.svg")),
                "--size",
                "96x96",
                "--json",
                "--out",
                out.to_str().expect("utf-8"),
            ],
        );
        assert_eq!(code(&run), 0, "{a} → {b}: {}", stderr(&run));
        let pair = check_prepared(&out);
        let report: serde_json::Value = serde_json::from_slice(&run.stdout).expect("json report");
        assert_eq!(
            report["vertices"].as_u64(),
            Some(pair.vertex_count() as u64)
        );
        // The reported quality is that of the written pair, in each shape.
        for (side, points) in [("source", pair.source()), ("target", pair.target())] {
            let q = shapemorph::input::meshing::quality::quality(points, pair.triangles());
            let got = report["quality"][side]["p5_angle_degrees"]
                .as_f64()
                .expect("p5");
            assert_eq!(got, q.p5_angle, "{a} → {b} {side}");
            assert!(
                q.min_angle > 2.0,
                "{a} → {b} {side}: a {}° sliver",
                q.min_angle
            );
        }
        // Holes stay holes: the mesh's area is the filled area, not the outer ring's.
        let area = |points: &[glam::DVec2]| -> f64 {
            pair.triangles()
                .iter()
                .map(|&t| triangle_area(points, t))
                .sum()
        };
        if a == "donut" {
            let disc = std::f64::consts::PI * (80.0f64 * 80.0 - 35.0 * 35.0);
            assert!(
                (area(pair.source()) - disc).abs() < 0.01 * disc,
                "{}",
                area(pair.source())
            );
        }
        if a == "dots" {
            let dots = std::f64::consts::PI * (40.0f64 * 40.0 + 30.0 * 30.0);
            let bars = 60.0 * 140.0 + 60.0 * 70.0;
            assert!((area(pair.source()) - dots).abs() < 0.01 * dots);
            assert!((area(pair.target()) - bars).abs() < 1e-6 * bars);
        }
    }
    remove_dir(&dir);
}

/// The shipped SVG outlines morph under polar with the default meshing and no flipped triangle
/// in any frame.
#[test]
fn shipped_svgs_morph_under_polar_without_flips() {
    let dir = fresh_dir("svg-morph");
    for (a, b) in [
        ("star", "blob"),
        ("blob", "letter"),
        ("hand", "star"),
        ("letter", "blob"),
    ] {
        let run = morph(
            &dir,
            &[
                "interpolate",
                "--source",
                &example(&format!("examples/svg/{a}.svg")),
                "--target",
                &example(&format!("examples/svg/{b}.svg")),
                "--interp",
                "polar",
                "--frames",
                "21",
                "--no-write",
            ],
        );
        assert_eq!(code(&run), 0, "{a} → {b}: {}", stderr(&run));
        let summary: serde_json::Value = serde_json::from_slice(&run.stdout).expect("summary JSON");
        let ratio = summary["min_area_ratio"].as_f64().expect("ratio");
        assert!(ratio > 0.0, "{a} → {b}: a triangle flips (ratio {ratio})");
    }
    remove_dir(&dir);
}

/// Shapes with holes and shapes of two parts run through every method: interpolation ends
/// exactly on the target with no flip, the simulator converges with defaults and reports no
/// flipped iterate, and compare writes its rows.
#[test]
fn holes_and_parts_run_through_every_method() {
    let dir = fresh_dir("holes-parts");
    for (a, b) in [("donut", "frame"), ("dots", "bars")] {
        let files = [
            "--source".to_string(),
            example(&format!("examples/svg/{a}.svg")),
            "--target".to_string(),
            example(&format!("examples/svg/{b}.svg")),
        ];
        let summary = |words: &[&str]| -> serde_json::Value {
            let mut args: Vec<&str> = words.to_vec();
            args.extend(files.iter().map(String::as_str));
            args.push("--no-write");
            let run = morph(&dir, &args);
            assert_eq!(code(&run), 0, "{a} → {b} {words:?}: {}", stderr(&run));
            serde_json::from_slice(&run.stdout).expect("summary JSON")
        };
        let s = summary(&["interpolate", "--interp", "exp", "--frames", "9"]);
        assert!(
            s["procrustes"].as_f64().expect("distance") < 1e-9,
            "{a} → {b}: {s}"
        );
        assert!(
            s["min_area_ratio"].as_f64().expect("ratio") > 0.0,
            "{a} → {b}: {s}"
        );
        assert_eq!(s["flips"]["frames"].as_u64(), Some(0), "{a} → {b}: {s}");
        let s = summary(&["simulate"]);
        assert_eq!(s["converged"].as_bool(), Some(true), "{a} → {b}: {s}");
        assert_eq!(s["flips"]["frames"].as_u64(), Some(0), "{a} → {b}: {s}");
        assert_eq!(s["crossing_frames"].as_u64(), Some(0), "{a} → {b}: {s}");
        let out = dir.join(format!("compare-{a}-{b}"));
        let mut args = vec!["compare", "--methods", "polar,simulate", "--size", "96x96"];
        args.extend(files.iter().map(String::as_str));
        args.extend(["--out", out.to_str().expect("utf-8")]);
        let run = morph(&dir, &args);
        assert_eq!(code(&run), 0, "{a} → {b} compare: {}", stderr(&run));
        tiny_skia::Pixmap::load_png(out.join("compare.png")).expect("compare.png decodes");
        let legend = std::fs::read_to_string(out.join("legend.txt")).expect("legend.txt");
        let rows: Vec<&str> = legend.lines().collect();
        assert_eq!(rows.len(), 2, "{legend}");
        assert!(
            rows[0].starts_with("1 \"polar\"") && rows[1].starts_with("2 \"simulate\""),
            "{legend}"
        );
        assert!(rows.iter().all(|r| r.contains("flipped=0")), "{legend}");
    }
    remove_dir(&dir);
}

/// Outlines too different to share a triangulation without extra (Steiner) points: the C-shaped
/// letter against the hand at 48 points each (no triangulation of those points alone is valid
/// in both; the old dynamic program refused it). Steiner vertices make it mesh all the same.
#[test]
fn pairs_without_a_steiner_free_triangulation_mesh() {
    let dir = fresh_dir("no-compatible");
    let out = dir.join("out");
    let run = morph(
        &dir,
        &[
            "prepare",
            "--source",
            &example("examples/svg/letter.svg"),
            "--target",
            &example("examples/svg/hand.svg"),
            "--points",
            "48",
            "--match",
            "rotation",
            "--out",
            out.to_str().expect("utf-8"),
        ],
    );
    assert_eq!(code(&run), 0, "{}", stderr(&run));
    let pair = check_prepared(&out);
    assert!(pair.vertex_count() > 48, "interior vertices were added");
    remove_dir(&dir);
}

/// Every bad input exits 2 with one message naming the file and the defect, and writes nothing.
#[test]
fn bad_inputs_exit_2_name_the_file_and_write_nothing() {
    let dir = fresh_dir("bad-inputs");
    let write = |name: &str, text: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text).expect("write");
        p.to_string_lossy().into_owned()
    };
    let square = "[[0,0],[1,0],[1,1],[0,1]]";
    let outline = |s: &str, t: &str| format!(r#"{{"source_outline": {s}, "target_outline": {t}}}"#);
    let svg = |d: &str| {
        format!(
            r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 10 10"><path d="{d}"/></svg>"#
        )
    };
    let good_svg = write("good.svg", &svg("M1 1 L9 1 L9 9 L1 9 Z"));
    let obj = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 3 4\n";
    let good_obj = write("good.obj", obj);
    let cases: Vec<(Vec<String>, &str, Vec<&str>)> = vec![
        (
            vec![
                "--input".into(),
                write("lengths.json", &outline(square, "[[0,0],[1,0],[1,1]]")),
            ],
            "lengths.json",
            vec!["length"],
        ),
        (
            vec![
                "--input".into(),
                write("few.json", &outline("[[0,0],[1,0]]", "[[0,0],[1,0]]")),
            ],
            "few.json",
            vec!["3"],
        ),
        (
            vec![
                "--input".into(),
                write("repeat.json", &outline("[[0,0],[1,0],[1,0],[0,1]]", square)),
            ],
            "repeat.json",
            vec!["repeat"],
        ),
        (
            vec![
                "--input".into(),
                write("cross.json", &outline("[[0,0],[1,1],[1,0],[0,1]]", square)),
            ],
            "cross.json",
            vec!["cross"],
        ),
        (
            vec![
                "--input".into(),
                write(
                    "huge.json",
                    &outline("[[0,0],[1e300,0],[1,1],[0,1]]", square),
                ),
            ],
            "huge.json",
            vec!["large"],
        ),
        (
            vec![
                "--input".into(),
                write("broken.json", r#"{"source_outline": [[0,0],"#),
            ],
            "broken.json",
            vec![],
        ),
        (
            vec![
                "--source".into(),
                write("bad.svg", "<svg><path d="),
                "--target".into(),
                good_svg.clone(),
            ],
            "bad.svg",
            vec![],
        ),
        (
            vec![
                "--source".into(),
                write(
                    "unfilled.svg",
                    r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 10 10"><path fill="none" stroke="none" d="M1 1 L9 1 L9 9 Z"/><path fill="black" opacity="0" d="M1 1 L9 1 L9 9 Z"/></svg>"#,
                ),
                "--target".into(),
                good_svg.clone(),
            ],
            "unfilled.svg",
            vec!["nothing is painted"],
        ),
        (
            vec![
                "--source".into(),
                write("bad.obj", "v 0 0 0\nf 1 2 99\n"),
                "--target".into(),
                good_obj.clone(),
            ],
            "bad.obj",
            vec!["line 2: face refers to vertex 2 but the file has 1 v lines"],
        ),
        (
            vec![
                "--source".into(),
                good_obj.clone(),
                "--target".into(),
                write(
                    "unused.obj",
                    "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 9 9 0\nf 1 2 3\nf 1 3 4\n",
                ),
            ],
            "unused.obj",
            vec!["target mesh: line 5: vertex 5 (this v line) is used by no face"],
        ),
        (
            vec![
                "--source".into(),
                write(
                    "word.obj",
                    "v 0 0 0\nv 1 0 0\nv 1 1 0\n# then\nv 0 one 0\nf 1 2 3\nf 1 3 4\n",
                ),
                "--target".into(),
                good_obj.clone(),
            ],
            "word.obj",
            vec!["line 5: not a number 'one'"],
        ),
        (
            vec![
                "--source".into(),
                good_obj.clone(),
                "--target".into(),
                write(
                    "faces.obj",
                    "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 4\nf 2 3 4\n",
                ),
            ],
            "good.obj",
            vec![
                "face 1 differs",
                "line 5 of the source",
                "line 5 of the target",
            ],
        ),
        (
            vec![
                "--source".into(),
                write("noface.obj", "v 0 0 0\nv 1 0 0\n"),
                "--target".into(),
                good_obj.clone(),
            ],
            "noface.obj",
            vec!["face"],
        ),
        (
            vec![
                "--source".into(),
                good_svg.clone(),
                "--target".into(),
                good_obj.clone(),
            ],
            "good.svg",
            vec![".svg"],
        ),
    ];
    for (args, file, words) in cases {
        let out_dir = dir.join("out");
        let mut all: Vec<String> = vec!["prepare".into()];
        all.extend(args.iter().cloned());
        all.extend(["--out".into(), out_dir.to_string_lossy().into_owned()]);
        let run = morph(&dir, &all);
        let msg = stderr(&run);
        assert_eq!(code(&run), 2, "{args:?}: {msg}");
        assert!(
            msg.contains(file),
            "{args:?}: the message should name {file}: {msg}"
        );
        for w in words {
            assert!(
                msg.to_lowercase().contains(&w.to_lowercase()),
                "{args:?}: expected '{w}' in: {msg}"
            );
        }
        assert!(!msg.contains("panicked"), "{msg}");
        assert!(!out_dir.exists(), "{args:?} wrote {}", out_dir.display());
    }
    remove_dir(&dir);
}

/// A plane mesh from OBJ files keeps the file's vertex order and precision, UV seams do not
/// split it, and `--obj` writes each frame as the source file with x and y replaced and z (and
/// every other line) kept.
#[test]
fn plane_obj_files_keep_their_numbering_and_come_back_as_obj_frames() {
    let dir = fresh_dir("obj-plane");
    // A 3 × 1 strip of quads with texture coordinates split at a seam between the quads, used
    // by faces in another order than the v lines, in two groups, z = 7 everywhere.
    let source = "\
# a strip
o strip
v 0.3 0 7
v 1 0 7
v 2 0 7
v 3 0 7
v 0 1 7
v 1 1 7
v 2 1 7
v 3 1 7
vt 0 0
vt 1 0
vt 1 1
vt 0 1
g right
f 3/1 4/2 8/3 7/4
g left
f 1/1 2/2 6/3 5/4
f 2/1 3/2 7/3 6/4
";
    let target = source.replace("v 3 1 7", "v 3.5 1.25 7");
    std::fs::write(dir.join("a.obj"), source).expect("write");
    std::fs::write(dir.join("b.obj"), &target).expect("write");
    let run = morph(
        &dir,
        &[
            "prepare", "--source", "a.obj", "--target", "b.obj", "--out", "p",
        ],
    );
    assert_eq!(code(&run), 0, "{}", stderr(&run));
    let pair = check_prepared(&dir.join("p"));
    assert_eq!(pair.vertex_count(), 8, "one vertex per v line");
    assert_eq!(pair.source()[0].x, 0.3, "full precision");
    assert_eq!(pair.target()[7], glam::DVec2::new(3.5, 1.25), "file order");
    assert_eq!(pair.triangles()[0], [2, 3, 7], "the faces' own numbering");

    let run = morph(
        &dir,
        &[
            "interpolate",
            "--source",
            "a.obj",
            "--target",
            "b.obj",
            "--frames",
            "3",
            "--obj",
            "--size",
            "64x64",
            "--out",
            "o",
        ],
    );
    assert_eq!(code(&run), 0, "{}", stderr(&run));
    let trajectory: serde_json::Value = serde_json::from_slice(
        &std::fs::read(dir.join("o").join("trajectory.json")).expect("trajectory"),
    )
    .expect("JSON");
    for k in 0..3 {
        let vertices: Vec<[f64; 2]> =
            serde_json::from_value(trajectory["frames"][k]["vertices"].clone()).expect("points");
        let path = dir
            .join("o")
            .join("frames")
            .join(format!("frame_{k:05}.obj"));
        let text = std::fs::read_to_string(path).expect("an OBJ frame");
        let back = shapemorph::input::obj::ObjTemplate::parse(&text).expect("parses");
        for (p, v) in back.positions().iter().zip(&vertices) {
            assert_eq!([p.x.to_bits(), p.y.to_bits()], v.map(f64::to_bits));
            assert_eq!(p.z, 7.0, "z is the input's");
        }
        let kept = |t: &str| -> Vec<String> {
            t.lines()
                .map(|l| match l.strip_prefix("v ") {
                    Some(rest) => rest.split(' ').nth(2).unwrap_or_default().to_owned(),
                    None => l.to_owned(),
                })
                .collect()
        };
        assert_eq!(kept(&text), kept(source), "frame {k}");
    }
    remove_dir(&dir);
}
