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
