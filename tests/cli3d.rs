//! The `morph` binary on meshes in space: 3D pairs and examples run through every command,
//! their files decode back, a run file repeats a 3D run, and bad meshes exit 2 naming the
//! defect.

mod common;

use std::path::Path;
use std::process::Output;

use common::{fresh_dir, morph, remove_dir};
use glam::DVec3;
use serde_json::Value;
use shapemorph::builtin3;

fn run(cwd: &Path, args: &[&str], want: i32) -> Output {
    let out = morph(cwd, args);
    assert_eq!(
        out.status.code(),
        Some(want),
        "morph {args:?}\nstdout: {}\nstderr: {}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn read(path: &Path) -> Vec<u8> {
    std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn json(path: &Path) -> Value {
    serde_json::from_slice(&read(path)).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn points(v: &Value) -> Vec<DVec3> {
    v.as_array()
        .expect("points")
        .iter()
        .map(|p| {
            let c: Vec<f64> = p
                .as_array()
                .expect("a point")
                .iter()
                .map(|x| x.as_f64().expect("a number"))
                .collect();
            assert_eq!(c.len(), 3, "three coordinates");
            DVec3::new(c[0], c[1], c[2])
        })
        .collect()
}

fn max_distance(a: &[DVec3], b: &[DVec3]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(p, q)| (*p - *q).length())
        .fold(0.0, f64::max)
}

/// The PNG at `path` decoded: its size and whether it has more than one colour.
fn png(path: &Path) -> (u32, u32, bool) {
    let image =
        tiny_skia::Pixmap::load_png(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let first = image.pixels()[0];
    let varied = image.pixels().iter().any(|p| *p != first);
    (image.width(), image.height(), varied)
}

#[test]
fn interpolate_a_mesh_in_space_from_source_to_target() {
    let dir = fresh_dir("cli3d-interpolate");
    let pair = builtin3::example3("tube-bend-270").expect("built in");
    for tets in ["face", "edge"] {
        let out = format!("exp-{tets}");
        run(
            &dir,
            &[
                "interpolate",
                "--example",
                "tube-bend-270",
                "--interp",
                "exp",
                "--tets",
                tets,
                "--frames",
                "9",
                "--size",
                "128x96",
                "--out",
                &out,
                "--quiet",
            ],
            0,
        );
        let t = json(&dir.join(&out).join("trajectory.json"));
        let frames = t["frames"].as_array().expect("frames");
        assert_eq!(frames.len(), 9);
        let first = points(&frames[0]["vertices"]);
        let last = points(&frames[8]["vertices"]);
        assert!(max_distance(&first, pair.source()) < 1e-9, "V(0) = P");
        assert!(max_distance(&last, pair.target()) < 1e-9, "V(1) = Q");
        assert_eq!(t["params"]["tets"], tets);
        // exp keeps every tetrahedron positive through the 270° bend.
        let ratio = t["summary"]["min_area_ratio"].as_f64().expect("a ratio");
        assert!(ratio > 0.0 && ratio < 1.0, "{tets}: {ratio}");
        assert_eq!(png(&dir.join(&out).join("frames/frame_00004.png")).0, 128);
        assert!(
            png(&dir.join(&out).join("frames/frame_00004.png")).2,
            "not blank"
        );
        let gif = read(&dir.join(&out).join("morph.gif"));
        assert_eq!(&gif[..6], b"GIF89a");
        assert!(png(&dir.join(&out).join("strip.png")).2);
    }
    remove_dir(&dir);
}

#[test]
fn simulate_a_mesh_reaches_the_target_with_all_terms_and_stalls_with_shape_alone() {
    let dir = fresh_dir("cli3d-simulate");
    let out = run(
        &dir,
        &[
            "simulate",
            "--example",
            "tube-bend-90",
            "--no-images",
            "--out",
            "all",
            "--json",
        ],
        0,
    );
    let v: Value = serde_json::from_slice(&out.stdout).expect("--json is JSON");
    assert_eq!(v["summary"]["converged"], true);
    assert!(v["summary"]["procrustes"].as_f64().expect("a number") < 1e-3);
    let csv = String::from_utf8(read(&dir.join("all/energy.csv"))).expect("UTF-8");
    assert_eq!(
        csv.lines().next(),
        Some("iteration,total,shape,edge,area,volume,centroid,procrustes")
    );
    let out = run(
        &dir,
        &[
            "simulate",
            "--example",
            "tube-bend-90",
            "--w-edge",
            "0",
            "--w-area",
            "0",
            "--w-volume",
            "0",
            "--w-centroid",
            "0",
            "--max-iters",
            "3000",
            "--no-write",
        ],
        0,
    );
    let summary: Value = serde_json::from_slice(&out.stdout).expect("--no-write prints JSON");
    assert_eq!(summary["converged"], false);
    assert!(summary["procrustes"].as_f64().expect("a number") > 0.1);
    remove_dir(&dir);
}

#[test]
fn render_and_compare_in_space() {
    let dir = fresh_dir("cli3d-render");
    let common = [
        "--size",
        "96x96",
        "--view",
        "-40,35",
        "--perspective",
        "--frames",
        "6",
    ];
    let mut args = vec![
        "interpolate",
        "--example",
        "box-twist-90",
        "--out",
        "run",
        "--quiet",
    ];
    args.extend(common);
    run(&dir, &args, 0);
    run(
        &dir,
        &[
            "render",
            "run/trajectory.json",
            "--out",
            "again",
            "--size",
            "96x96",
            "--view",
            "-40,35",
            "--perspective",
            "--quiet",
        ],
        0,
    );
    for file in ["frames/frame_00003.png", "morph.gif", "strip.png"] {
        assert!(
            read(&dir.join("run").join(file)) == read(&dir.join("again").join(file)),
            "{file}"
        );
    }
    // Another view is another picture.
    run(
        &dir,
        &[
            "render",
            "run/trajectory.json",
            "--out",
            "side",
            "--size",
            "96x96",
            "--view",
            "90,0",
            "--quiet",
        ],
        0,
    );
    assert!(read(&dir.join("run/strip.png")) != read(&dir.join("side/strip.png")));
    let mut args = vec![
        "compare",
        "--example",
        "box-twist-90",
        "--methods",
        "polar,exp,simulate",
        "--out",
        "cmp",
        "--json",
    ];
    args.extend(common);
    let out = run(&dir, &args, 0);
    let v: Value = serde_json::from_slice(&out.stdout).expect("--json is JSON");
    assert_eq!(v["rows"].as_array().map(Vec::len), Some(3));
    assert!(png(&dir.join("cmp/compare.png")).2);
    remove_dir(&dir);
}

#[test]
fn a_3d_run_repeats_from_its_run_file() {
    let dir = fresh_dir("cli3d-runfile");
    run(
        &dir,
        &[
            "simulate",
            "--example",
            "tube-bend-90",
            "--tets",
            "edge",
            "--w-volume",
            "2",
            "--max-iters",
            "300",
            "--view",
            "10,60",
            "--size",
            "64x64",
            "--frames",
            "5",
            "--out",
            "first",
            "--quiet",
        ],
        0,
    );
    let out = run(&dir, &["config", "first/trajectory.json"], 0);
    std::fs::write(dir.join("run.toml"), &out.stdout).expect("write");
    run(
        &dir,
        &[
            "simulate", "--config", "run.toml", "--out", "again", "--quiet",
        ],
        0,
    );
    for file in ["trajectory.json", "energy.csv", "strip.png"] {
        assert!(
            read(&dir.join("first").join(file)) == read(&dir.join("again").join(file)),
            "{file}"
        );
    }
    remove_dir(&dir);
}

#[test]
fn bad_meshes_exit_2_naming_the_defect() {
    let dir = fresh_dir("cli3d-bad");
    let tetra = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
    let moved = "v 0 0 0\nv 2 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
    let other_faces = "v 0 0 0\nv 2 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
    let flat_face = "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
    let nan = "v 0 0 0\nv nan 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
    let no_faces = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n";
    for (name, text) in [
        ("a.obj", tetra),
        ("b.obj", moved),
        ("other.obj", other_faces),
        ("flat.obj", flat_face),
        ("nan.obj", nan),
        ("none.obj", no_faces),
    ] {
        std::fs::write(dir.join(name), text).expect("write");
    }
    // The good pair runs, as a mesh in space.
    let out = run(
        &dir,
        &[
            "interpolate",
            "--source",
            "a.obj",
            "--target",
            "b.obj",
            "--no-write",
        ],
        0,
    );
    let summary: Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert!(summary["procrustes"].as_f64().expect("a number") < 1e-9);
    for (target, file, says) in [
        ("other.obj", "a.obj", "face"),
        ("flat.obj", "flat.obj", "degenerate"),
        ("nan.obj", "nan.obj", "finite"),
        ("none.obj", "none.obj", "face"),
    ] {
        let out = run(
            &dir,
            &[
                "simulate", "--source", "a.obj", "--target", target, "--out", "o",
            ],
            2,
        );
        let err = stderr(&out);
        assert!(err.contains(file) && err.contains(says), "{target}: {err}");
    }
    // A 3D pair file whose face is degenerate in the target.
    std::fs::write(
        dir.join("pair.json"),
        r#"{"source": [[0,0,0],[1,0,0],[0,1,0]], "target": [[0,0,0],[1,1,1],[2,2,2]], "triangles": [[0,1,2]]}"#,
    )
    .expect("write");
    let out = run(
        &dir,
        &["interpolate", "--input", "pair.json", "--out", "o"],
        2,
    );
    assert!(
        stderr(&out).contains("pair.json")
            && stderr(&out).contains("degenerate (zero area) in the target")
    );
    let out = run(
        &dir,
        &[
            "interpolate",
            "--example",
            "tube-bend-90",
            "--view",
            "30",
            "--out",
            "o",
        ],
        2,
    );
    assert!(stderr(&out).contains("--view"));
    let out = run(
        &dir,
        &[
            "interpolate",
            "--example",
            "tube-bend-90",
            "--perspective",
            "--fov",
            "200",
            "--out",
            "o",
        ],
        2,
    );
    assert!(stderr(&out).contains("--fov"));
    // Sweeps are of the 2D simulator: a mesh is refused, naming the flag that gave it.
    let out = run(
        &dir,
        &["sweep", "--example", "tube-bend-90", "--out", "o"],
        2,
    );
    assert!(stderr(&out).contains("--example") && stderr(&out).contains("2D pairs only"));
    assert!(!dir.join("o").exists(), "nothing was written");
    remove_dir(&dir);
}
