//! The `morph` binary on meshes in space: 3D pairs and examples run through every command,
//! their files decode back, a run file repeats a 3D run, and bad meshes exit 2 naming the
//! defect.

use crate::common;

use std::path::Path;
use std::process::Output;

use common::{fresh_dir, morph, remove_dir};
use glam::DVec3;
use serde_json::Value;
use shapemorph::input::builtin;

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
    let pair = builtin::space_example("tube-bend-270").expect("built in");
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

/// The spot control mesh (Keenan Crane, public domain): 188 `v` lines, quads and pentagons
/// with texture coordinates whose UV islands split its vertices along seams.
fn spot() -> String {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/obj/spot_control_mesh_texture.obj"
    );
    String::from_utf8(read(Path::new(path))).expect("UTF-8")
}

/// `text` with every `v` line's position mapped by `f` (written in shortest round-trip form).
fn moved(text: &str, f: impl Fn(DVec3) -> DVec3) -> String {
    text.split_inclusive('\n')
        .map(|l| match l.strip_prefix("v ") {
            Some(rest) => {
                let c: Vec<f64> = rest
                    .split_whitespace()
                    .map(|t| t.parse().expect("a number"))
                    .collect();
                let p = f(DVec3::new(c[0], c[1], c[2]));
                format!("v {} {} {}\n", p.x, p.y, p.z)
            }
            None => l.to_owned(),
        })
        .collect()
}

/// A seamed closed mesh runs as one closed surface (no edge is a boundary: not torn along its
/// UV seams), and `--obj` writes each frame as the input file with only the v lines changed.
#[test]
fn a_seamed_obj_runs_whole_and_comes_back_as_obj_frames() {
    let dir = fresh_dir("cli3d-obj-frames");
    let source = spot();
    let bent = moved(&source, |p| {
        let a = 0.4 * p.z;
        DVec3::new(
            p.x,
            p.y * a.cos() - p.z * a.sin(),
            p.y * a.sin() + p.z * a.cos(),
        )
    });
    std::fs::write(dir.join("spot.obj"), &source).expect("write");
    std::fs::write(dir.join("bent.obj"), &bent).expect("write");
    let args = |out: &'static str, frames: &'static str| {
        [
            "interpolate",
            "--source",
            "spot.obj",
            "--target",
            "bent.obj",
            "--frames",
            frames,
            "--size",
            "64x64",
            "--obj",
            "--out",
            out,
            "--quiet",
        ]
    };
    run(&dir, &args("o", "5"), 0);
    let trajectory = json(&dir.join("o").join("trajectory.json"));
    let triangles: Vec<[usize; 3]> =
        serde_json::from_value(trajectory["triangles"].clone()).expect("triangles");
    assert_eq!(triangles.len(), 4 + 2 * 160 + 3 * 16);
    assert!(
        shapemorph::mesh::topology::boundary_edges(&triangles).is_empty(),
        "the run's mesh is torn"
    );
    let frames = trajectory["frames"].as_array().expect("frames");
    assert_eq!(frames.len(), 5);
    let source_lines: Vec<&str> = source.lines().collect();
    for (k, frame) in frames.iter().enumerate() {
        let vertices = points(&frame["vertices"]);
        assert_eq!(vertices.len(), 188, "one vertex per v line");
        let path = dir
            .join("o")
            .join("frames")
            .join(format!("frame_{k:05}.obj"));
        let text = String::from_utf8(read(&path)).expect("UTF-8");
        let back = shapemorph::input::obj::ObjTemplate::parse(&text).expect("an OBJ file");
        let bits = |p: &[DVec3]| -> Vec<[u64; 3]> {
            p.iter().map(|p| p.to_array().map(f64::to_bits)).collect()
        };
        assert_eq!(bits(&back.positions()), bits(&vertices), "frame {k}");
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), source_lines.len());
        for (a, b) in source_lines.iter().zip(&lines) {
            assert_eq!(a.starts_with("v "), b.starts_with("v "));
            if !a.starts_with("v ") {
                assert_eq!(a, b, "frame {k}: a line other than v changed");
            }
        }
    }
    // The last frame is the target: vertex i is still the file's i-th v line.
    let last = points(&frames[4]["vertices"]);
    let target = shapemorph::input::obj::ObjTemplate::parse(&bent)
        .expect("valid")
        .positions();
    assert!(max_distance(&last, &target) < 1e-9);
    // A shorter run into the same folder leaves no stale OBJ frames; without --obj, none.
    run(&dir, &args("o", "3"), 0);
    let objs = |out: &str| {
        let mut names: Vec<String> = std::fs::read_dir(dir.join(out).join("frames"))
            .expect("frames")
            .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
            .filter(|n| n.ends_with(".obj"))
            .collect();
        names.sort();
        names
    };
    assert_eq!(
        objs("o"),
        ["frame_00000.obj", "frame_00001.obj", "frame_00002.obj"]
    );
    run(
        &dir,
        &[
            "interpolate",
            "--source",
            "spot.obj",
            "--target",
            "bent.obj",
            "--frames",
            "3",
            "--size",
            "64x64",
            "--out",
            "o",
            "--quiet",
        ],
        0,
    );
    assert!(objs("o").is_empty());
    remove_dir(&dir);
}

/// `--obj` for an input that is not an OBJ file writes a minimal OBJ: v lines, then the
/// run's triangles as 1-based f lines.
#[test]
fn obj_frames_of_a_built_in_mesh_are_minimal_obj_files() {
    let dir = fresh_dir("cli3d-obj-minimal");
    run(
        &dir,
        &[
            "interpolate",
            "--example",
            "box-twist-90",
            "--frames",
            "3",
            "--no-images",
            "--obj",
            "--out",
            "o",
            "--quiet",
        ],
        0,
    );
    let trajectory = json(&dir.join("o").join("trajectory.json"));
    let triangles: Vec<[usize; 3]> =
        serde_json::from_value(trajectory["triangles"].clone()).expect("triangles");
    let last = points(&trajectory["frames"][2]["vertices"]);
    let text = String::from_utf8(read(&dir.join("o").join("frames").join("frame_00002.obj")))
        .expect("UTF-8");
    let (back, faces) = shapemorph::input::obj::read_obj3(&text).expect("an OBJ file");
    assert_eq!(faces, triangles);
    assert_eq!(back, last);
    assert!(
        text.lines()
            .all(|l| l.starts_with("v ") || l.starts_with("f "))
    );
    assert!(
        !dir.join("o")
            .join("frames")
            .join("frame_00000.png")
            .exists(),
        "--no-images draws nothing"
    );
    remove_dir(&dir);
}
