//! The vector outputs through the command line (`--format svg`, docs/formats.md "Vector
//! outputs"): the files a run writes, a run from SVG files in the input's coordinates and
//! `render` reproducing them from `trajectory.json`, `compare.svg`, and 3D runs refused
//! before any work.

use crate::common;

use std::path::Path;

use common::{files_under, fresh_dir, morph, remove_dir};
use serde_json::Value;

/// Runs morph, requiring exit status `want`; returns its stderr.
fn morph_status(cwd: &Path, args: &[&str], want: i32) -> String {
    let out = morph(cwd, args);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(
        out.status.code(),
        Some(want),
        "morph {args:?}\nstdout: {}\nstderr: {stderr}",
        String::from_utf8_lossy(&out.stdout)
    );
    stderr
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn fixture(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/svg")
        .join(name)
        .to_string_lossy()
        .into_owned()
}

/// The `<animate>` elements of an SVG text, as (values count, dur attribute).
fn animations(text: &str) -> Vec<(usize, String)> {
    let xml = usvg::roxmltree::Document::parse(text).expect("XML");
    xml.descendants()
        .filter(|n| n.has_tag_name("animate"))
        .map(|n| {
            let values = n.attribute("values").expect("values").split(';').count();
            (values, n.attribute("dur").expect("dur").to_owned())
        })
        .collect()
}

#[test]
fn svg_input_runs_write_frames_in_the_input_coordinates_and_render_repeats_them() {
    let dir = fresh_dir("vector-svg-input");
    let (heart, star) = (fixture("heart-fill.svg"), fixture("star-fill.svg"));
    let run = dir.join("run");
    let run_s = run.to_string_lossy().into_owned();
    morph_status(
        &dir,
        &[
            "interpolate",
            "--source",
            &heart,
            "--target",
            &star,
            "--frames",
            "5",
            "--fps",
            "10",
            "--format",
            "svg",
            "--out",
            &run_s,
        ],
        0,
    );
    let files = files_under(&run);
    let frames: Vec<&String> = files
        .iter()
        .filter(|f| f.ends_with(".svg") && f.starts_with("frames/"))
        .collect();
    assert_eq!(frames.len(), 5, "{files:?}");
    assert!(files.contains(&"morph.svg".to_owned()) && files.contains(&"paths.json".to_owned()));
    assert!(
        !files
            .iter()
            .any(|f| f.ends_with(".png") || f.ends_with(".gif")),
        "svg only: {files:?}"
    );
    let trajectory: Value =
        serde_json::from_str(&read(&run.join("trajectory.json"))).expect("json");
    assert_eq!(
        trajectory["view_box"],
        serde_json::json!([0.0, 0.0, 16.0, 16.0])
    );
    let frame = read(&run.join("frames/frame_00000.svg"));
    let tree = usvg::Tree::from_str(&frame, &usvg::Options::default()).expect("a valid SVG");
    assert_eq!((tree.size().width(), tree.size().height()), (512.0, 512.0));
    assert!(frame.contains(r#"viewBox="0 0 16 16""#), "{frame}");
    let paths: Value = serde_json::from_str(&read(&run.join("paths.json"))).expect("json");
    assert_eq!(paths["coordinates"], "input");
    assert_eq!(paths["viewBox"], serde_json::json!([0, 0, 16, 16]));
    assert_eq!(paths["frames"].as_array().map(Vec::len), Some(5));
    // Every point of every frame lies in the canvas (the heart and the star fill it).
    for f in paths["frames"].as_array().expect("frames") {
        for part in f["parts"].as_array().expect("parts") {
            for ring in part["loops"].as_array().expect("loops") {
                for p in ring.as_array().expect("ring") {
                    let (x, y) = (p[0].as_f64().expect("x"), p[1].as_f64().expect("y"));
                    assert!(
                        (-0.5..=16.5).contains(&x) && (-0.5..=16.5).contains(&y),
                        "{p}"
                    );
                }
            }
        }
    }
    let morph_svg = read(&run.join("morph.svg"));
    usvg::Tree::from_str(&morph_svg, &usvg::Options::default()).expect("a valid SVG");
    let anims = animations(&morph_svg);
    assert!(!anims.is_empty());
    for (values, dur) in anims {
        assert_eq!(values, 5);
        assert_eq!(dur, "0.5s");
    }
    // `render` reads the canvas back from trajectory.json and writes the same files.
    let again = dir.join("again");
    let again_s = again.to_string_lossy().into_owned();
    let trajectory_s = run.join("trajectory.json").to_string_lossy().into_owned();
    morph_status(
        &dir,
        &[
            "render",
            &trajectory_s,
            "--fps",
            "10",
            "--format",
            "svg",
            "--out",
            &again_s,
        ],
        0,
    );
    for name in [
        "frames/frame_00000.svg",
        "frames/frame_00004.svg",
        "morph.svg",
        "paths.json",
    ] {
        assert_eq!(read(&run.join(name)), read(&again.join(name)), "{name}");
    }
    remove_dir(&dir);
}

#[test]
fn compare_svg_animates_every_row() {
    let dir = fresh_dir("vector-compare");
    let out = dir.join("cmp");
    let out_s = out.to_string_lossy().into_owned();
    morph_status(
        &dir,
        &[
            "compare",
            "--example",
            "bar-bend-90",
            "--methods",
            "linear,polar",
            "--frames",
            "7",
            "--format",
            "svg",
            "--out",
            &out_s,
        ],
        0,
    );
    assert_eq!(files_under(&out), ["compare.svg", "legend.txt"]);
    let text = read(&out.join("compare.svg"));
    usvg::Tree::from_str(&text, &usvg::Options::default()).expect("a valid SVG");
    let anims = animations(&text);
    // Two rows, each its one part and its wireframe, all over the GIF's 60 frames.
    assert_eq!(anims.len(), 4);
    let frames = shapemorph::workflow::compare::COMPARE_GIF_FRAMES;
    let dur = format!("{}s", frames as f64 / 25.0);
    assert!(
        anims.iter().all(|(v, d)| *v == frames && *d == dur),
        "{anims:?}"
    );
    assert!(text.contains(">1. linear</text>") && text.contains(">2. polar</text>"));
    remove_dir(&dir);
}

#[test]
fn svg_is_refused_for_3d_runs_before_any_work() {
    let dir = fresh_dir("vector-3d");
    let out = dir.join("o").to_string_lossy().into_owned();
    for args in [
        vec![
            "interpolate",
            "--example",
            "tube-bend-90",
            "--format",
            "svg",
            "--out",
            &out,
        ],
        vec![
            "simulate",
            "--example",
            "tube-bend-90",
            "--format",
            "png,svg",
            "--out",
            &out,
        ],
        vec![
            "compare",
            "--example",
            "tube-bend-90",
            "--format",
            "svg",
            "--out",
            &out,
        ],
    ] {
        let stderr = morph_status(&dir, &args, 2);
        assert!(
            stderr.contains("--format") && stderr.contains("png,gif,html"),
            "{args:?}: {stderr}"
        );
        assert!(!dir.join("o").exists(), "{args:?} left its folder");
    }
    // A 3D trajectory given to render.
    let run = dir.join("run").to_string_lossy().into_owned();
    morph_status(
        &dir,
        &[
            "interpolate",
            "--example",
            "tube-bend-90",
            "--frames",
            "2",
            "--format",
            "none",
            "--out",
            &run,
        ],
        0,
    );
    let trajectory = format!("{run}/trajectory.json");
    let stderr = morph_status(
        &dir,
        &["render", &trajectory, "--format", "svg", "--out", &out],
        2,
    );
    assert!(
        stderr.contains("--format") && stderr.contains("3D"),
        "{stderr}"
    );
    assert!(!dir.join("o").exists());
    remove_dir(&dir);
}

/// The JSON data embedded in a viewer page.
fn page_data(path: &Path) -> Value {
    let page = read(path);
    let start = page.find("id=\"data\">").expect("the data script") + "id=\"data\">".len();
    let end = start + page[start..].find("</script>").expect("its end");
    serde_json::from_str(&page[start..end]).expect("JSON data")
}

#[test]
fn extrapolated_frames_are_tagged_in_every_vector_output_and_compare_pages_are_titled() {
    let dir = fresh_dir("vector-extrapolated-tags");
    morph_status(
        &dir,
        &[
            "interpolate",
            "--example",
            "bar-bend-90",
            "--t-range",
            "0:1.3",
            "--frames",
            "14",
            "--size",
            "120x90",
            "--format",
            "svg,html",
            "--out",
            "x",
        ],
        0,
    );
    let trajectory: Value =
        serde_json::from_str(&read(&dir.join("x/trajectory.json"))).expect("trajectory.json");
    let frames = trajectory["frames"].as_array().expect("frames");
    let page = page_data(&dir.join("x/morph.html"));
    let mut tagged = 0;
    for (k, frame) in frames.iter().enumerate() {
        let extrapolated = frame.get("extrapolated") == Some(&Value::Bool(true));
        let want = format!("t={:.2}", frame["t"].as_f64().expect("t"));
        let svg = read(&dir.join(format!("x/frames/frame_{k:05}.svg")));
        let xml = usvg::roxmltree::Document::parse(&svg).expect("XML");
        let texts: Vec<String> = xml
            .descendants()
            .filter(|n| n.has_tag_name("text"))
            .map(|n| n.text().unwrap_or_default().to_owned())
            .collect();
        let tag = page["panels"][0]["frames"][k].get("tag");
        if extrapolated {
            tagged += 1;
            assert_eq!(texts, std::slice::from_ref(&want), "frame {k}");
            assert_eq!(tag, Some(&Value::String(want)), "frame {k} in the viewer");
        } else {
            assert!(texts.is_empty(), "frame {k}: {texts:?}");
            assert_eq!(tag, None, "frame {k} in the viewer");
        }
    }
    assert!(
        tagged >= 3,
        "0:1.3 over 14 frames extrapolates the last frames"
    );
    let animated = read(&dir.join("x/morph.svg"));
    assert_eq!(animated.matches("<text").count(), tagged);
    // compare.html is titled with the input, as morph.html is.
    morph_status(
        &dir,
        &[
            "compare",
            "--example",
            "bar-bend-90",
            "--frames",
            "4",
            "--size",
            "100x80",
            "--format",
            "html",
            "--out",
            "c",
        ],
        0,
    );
    let page = read(&dir.join("c/compare.html"));
    assert!(
        page.contains("<title>morph compare bar-bend-90</title>"),
        "{}",
        &page[..page.len().min(600)]
    );
    assert_eq!(
        page_data(&dir.join("c/compare.html"))["title"],
        "morph compare bar-bend-90"
    );
    remove_dir(&dir);
}
