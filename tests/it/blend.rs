//! `morph interpolate --keys` and `morph blend` end to end: files decoded and checked against
//! the library and the key shapes; bad shapes files exit 2 naming the defect.

use std::process::Command;

use shapemorph::input::builtin::key_set;
use shapemorph::math::dim::Plane;
use shapemorph::mesh::shapes::AnyShapes;
use shapemorph::method::blend::Blend;
use shapemorph::method::interpolate::InterpolateOptions;
use shapemorph::{Pair, Trajectory};

fn morph(args: &[&str], dir: &std::path::Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_morph"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("morph runs")
}

#[test]
fn bad_shapes_files_exit_2_naming_file_and_defect() {
    let dir = tempfile::tempdir().expect("temp dir");
    let cases = [
        (
            r#"{"triangles":[[0,1,2]],"shapes":[{"vertices":[[0,0],[1,0],[0,1]]},{"vertices":[[0,0],[1,0]]}]}"#,
            "shape 1 (unnamed) has 2 vertices but shape 0 has 3",
        ),
        (
            r#"{"triangles":[[0,1,2]],"shapes":[{"vertices":[[0,0],[1,0],[0,1]]}]}"#,
            "1 shape(s) given",
        ),
        (
            r#"{"triangles":[[0,1,5]],"shapes":[{"name":"a","vertices":[[0,0],[1,0],[0,1]]},{"vertices":[[0,0],[2,0],[0,1]]}]}"#,
            "shape 0 ('a'): triangle 0 has index 5",
        ),
        (
            r#"{"triangles":[[0,1,2]],"shapes":[{"vertices":[[0,0],[1,0],[0,1]]},{"vertices":[[0,0],[1,0],[2,0]]}]}"#,
            "shape 1 (unnamed): triangle 0 is degenerate",
        ),
        (
            r#"{"triangles":[[0,1,2]],"shape":[]}"#,
            "not a valid shapes file",
        ),
    ];
    for (k, (text, says)) in cases.iter().enumerate() {
        let file = format!("bad{k}.json");
        std::fs::write(dir.path().join(&file), text).expect("write");
        for args in [
            vec!["blend", "--shapes", &file, "--weights", "0.5,0.5"],
            vec!["interpolate", "--keys", &file, "--no-write"],
        ] {
            let out = morph(&args, dir.path());
            let stderr = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
            assert!(
                stderr.contains(&file) && stderr.contains(says),
                "{args:?}: {stderr}"
            );
        }
    }
    let out = morph(
        &["blend", "--shapes", "bar-keys", "--weights", "0.5,0.6,0.1"],
        dir.path(),
    );
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--weights"));
}

#[test]
fn blend_writes_the_library_blend_and_keys_pass_the_keys() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = morph(
        &[
            "blend",
            "--shapes",
            "bar-keys",
            "--weights",
            "0.6,0.3,0.1",
            "--grid",
            "--steps",
            "2",
            "--out",
            "b",
        ],
        dir.path(),
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let pair: Pair =
        Pair::load(&dir.path().join("b/blend.json")).expect("blend.json is a pair file");
    let Some(AnyShapes::Plane(shapes)) = key_set("bar-keys") else {
        panic!("plane key set")
    };
    let expected = Blend::<Plane>::new(&shapes, &InterpolateOptions::default())
        .and_then(|b| b.blend(&[0.6, 0.3, 0.1]))
        .expect("blend");
    assert_eq!(pair.source(), shapes.shape(0));
    assert!(
        pair.target()
            .iter()
            .zip(&expected)
            .all(|(a, b)| (*a - *b).length() < 1e-9)
    );
    for png in ["b/blend.png", "b/blend-grid.png"] {
        let bytes = std::fs::read(dir.path().join(png)).expect(png);
        assert_eq!(&bytes[1..4], b"PNG", "{png}");
    }
    // blend.svg: the blend's outline, one point per boundary vertex of the mesh.
    let svg = std::fs::read_to_string(dir.path().join("b/blend.svg")).expect("blend.svg");
    usvg::Tree::from_str(&svg, &usvg::Options::default()).expect("blend.svg parses");
    let fill = svg
        .lines()
        .find(|l| l.contains("<path") && !l.contains("fill=\"none\""))
        .expect("a filled path");
    let d = fill
        .split(" d=\"")
        .nth(1)
        .and_then(|r| r.split('"').next())
        .expect("d");
    let points = svgtypes::PathParser::from(d)
        .filter(|s| {
            matches!(
                s,
                Ok(svgtypes::PathSegment::MoveTo { .. } | svgtypes::PathSegment::LineTo { .. })
            )
        })
        .count();
    let outline = shapemorph::Boundary::of(shapes.shape(0), shapes.triangles());
    assert_eq!(points, outline.len(), "one point per boundary vertex");
    // Keys at times 0, 0.25, 1 with 5 frames at u = 0, 0.25, …: frames 0, 1 and 4 are keys.
    let out = morph(
        &[
            "interpolate",
            "--keys",
            "bar-keys",
            "--key-times",
            "0,0.25,1",
            "--frames",
            "5",
            "--format",
            "none",
            "--out",
            "k",
        ],
        dir.path(),
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(dir.path().join("k/trajectory.json")).expect("trajectory");
    let trajectory: Trajectory = serde_json::from_str(&text).expect("parses");
    for (frame, key) in [(0, 0), (1, 1), (4, 2)] {
        let d = trajectory.frames[frame]
            .vertices
            .iter()
            .zip(shapes.shape(key))
            .map(|(a, b)| (*a - *b).length())
            .fold(0.0, f64::max);
        assert!(d < 1e-9, "frame {frame} off key {key} by {d:e}");
    }
}

#[test]
fn obj_poses_with_quads_bent_differently_share_one_triangulation() {
    // Spot (Keenan Crane's control mesh, quads) and two copies twisted about z by ±40° per
    // unit height: each pose alone would split some quads along the other diagonal, so the
    // set is triangulated once for all poses. The keys run, and its end frames are the poses.
    let dir = crate::common::fresh_dir("blend-obj-poses");
    let fixture = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/obj/spot_control_mesh_texture.obj");
    let text = std::fs::read_to_string(&fixture).expect("fixture");
    let twisted = |degrees: f64| -> (String, Vec<[f64; 3]>) {
        let mut points = Vec::new();
        let lines: Vec<String> = text
            .lines()
            .map(|l| {
                let mut f = l.split_whitespace();
                if f.next() != Some("v") {
                    return l.to_owned();
                }
                let c: Vec<f64> = f.take(3).map(|x| x.parse().expect("a number")).collect();
                let a = degrees.to_radians() * c[2];
                let p = [
                    c[0] * a.cos() - c[1] * a.sin(),
                    c[0] * a.sin() + c[1] * a.cos(),
                    c[2],
                ];
                points.push(p);
                format!("v {} {} {}", p[0], p[1], p[2])
            })
            .collect();
        (lines.join("\n"), points)
    };
    let names = ["a.obj", "b.obj", "c.obj"];
    let mut poses = Vec::new();
    for (name, degrees) in names.iter().zip([0.0, 40.0, -40.0]) {
        let (obj, points) = twisted(degrees);
        std::fs::write(dir.join(name), obj).expect("write");
        poses.push(points);
    }
    let o = morph(
        &[
            "interpolate",
            "--keys",
            "a.obj",
            "b.obj",
            "c.obj",
            "--frames",
            "5",
            "--format",
            "none",
            "--out",
            "keys",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let t: Trajectory<glam::DVec3> = serde_json::from_str(
        &std::fs::read_to_string(dir.join("keys/trajectory.json")).expect("trajectory"),
    )
    .expect("json");
    for (frame, pose) in [(0, &poses[0]), (4, &poses[2])] {
        let v = &t.frames[frame].vertices;
        assert_eq!(v.len(), pose.len());
        let d = v
            .iter()
            .zip(pose.iter())
            .map(|(p, q)| {
                (p.x - q[0])
                    .abs()
                    .max((p.y - q[1]).abs())
                    .max((p.z - q[2]).abs())
            })
            .fold(0.0, f64::max);
        assert!(d < 1e-6, "frame {frame} is {d:e} off its pose");
    }
    crate::common::remove_dir(&dir);
}
