//! Keys and blends of N shapes from SVG files (docs/conventions.md §7): the N-shape compatible
//! mesh from real fixtures, checked against the pair path's sampling and the files' own
//! numbers, and bad inputs refused naming the file.

use std::path::{Path, PathBuf};

use glam::DVec2;
use serde_json::Value;

use crate::common::{area, fresh_dir, morph, remove_dir};

fn svg(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/svg")
        .join(name)
}

fn points(v: &Value) -> Vec<DVec2> {
    v.as_array()
        .expect("points")
        .iter()
        .map(|p| DVec2::new(p[0].as_f64().expect("x"), p[1].as_f64().expect("y")))
        .collect()
}

fn triangles(v: &Value) -> Vec<[usize; 3]> {
    v.as_array()
        .expect("triangles")
        .iter()
        .map(|t| [0, 1, 2].map(|k| t[k].as_u64().expect("index") as usize))
        .collect()
}

fn read_json(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).expect("read")).expect("json")
}

/// The pair path's sampling of `a` (jointly with `b`), from `morph prepare`: the boundary
/// points of its source, and its area.
fn pair_source(dir: &Path, a: &str, b: &str) -> (Vec<DVec2>, f64) {
    let out = dir.join(format!("pair-{a}-{b}"));
    let o = morph(
        dir,
        &[
            "prepare".as_ref(),
            "--source".as_ref(),
            svg(a).as_os_str(),
            "--target".as_ref(),
            svg(b).as_os_str(),
            "--out".as_ref(),
            out.as_os_str(),
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let pair = read_json(&out.join("pair.json"));
    let (s, t) = (points(&pair["source"]), triangles(&pair["triangles"]));
    let a: f64 = t.iter().map(|&tri| area(&s, tri)).sum();
    // The boundary points: ends of the edges that only one triangle has.
    let mut uses = std::collections::BTreeMap::new();
    for tri in &t {
        for k in 0..3 {
            let (u, v) = (tri[k], tri[(k + 1) % 3]);
            *uses.entry((u.min(v), u.max(v))).or_insert(0) += 1;
        }
    }
    let mut b: Vec<usize> = uses
        .iter()
        .filter(|e| *e.1 == 1)
        .flat_map(|(e, _)| [e.0, e.1])
        .collect();
    b.sort_unstable();
    b.dedup();
    (b.into_iter().map(|v| s[v]).collect(), a)
}

#[test]
fn three_svg_keys_run_and_pass_through_every_key() {
    let dir = fresh_dir("nshapes-keys");
    let names = ["heart-fill.svg", "star-fill.svg", "egg-fill.svg"];
    let out = dir.join("keys");
    let mut args: Vec<std::ffi::OsString> = vec!["interpolate".into(), "--keys".into()];
    args.extend(names.iter().map(|n| svg(n).into_os_string()));
    args.extend(["--frames", "9", "--format", "none", "--out"].map(Into::into));
    args.push(out.clone().into_os_string());
    let o = morph(&dir, &args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let tr = read_json(&out.join("trajectory.json"));
    let tris = triangles(&tr["triangles"]);
    let frames = tr["frames"].as_array().expect("frames");
    let first = points(&frames[0]["vertices"]);
    let last = points(&frames[frames.len() - 1]["vertices"]);
    // Every frame is one mesh; the first frame is the first key: every boundary point the pair
    // path samples for the heart (jointly with the star) is one of its vertices, and its area
    // is the heart's within the sampling tolerance (the extra boundary points, the heart's
    // samples against the egg, lie on its outline too).
    let (heart, heart_area) = pair_source(&dir, names[0], names[1]);
    for p in &heart {
        assert!(
            first.iter().any(|q| (*q - *p).length() < 1e-7),
            "heart point {p} missing"
        );
    }
    let a0: f64 = tris.iter().map(|&t| area(&first, t)).sum();
    assert!(
        (a0 - heart_area).abs() < 2e-3 * heart_area,
        "{a0} vs {heart_area}"
    );
    // The last frame is the last key: the egg's sampling against the heart, and the target.
    let (egg, egg_area) = pair_source(&dir, names[2], names[0]);
    let a2: f64 = tris.iter().map(|&t| area(&last, t)).sum();
    assert!(
        (a2 - egg_area).abs() < 2e-3 * egg_area,
        "{a2} vs {egg_area}"
    );
    assert!(egg.len() > 10);
    let target = points(&tr["target"]);
    let far = last
        .iter()
        .zip(&target)
        .map(|(a, b)| (*a - *b).length())
        .fold(0.0, f64::max);
    assert!(far < 1e-9, "{far}");
    // Every key is valid: the first and last frames have no inverted triangle.
    for f in [&first, &last] {
        assert!(tris.iter().all(|&t| area(f, t) > 0.0));
    }
    remove_dir(&dir);
}

/// `morph blend --shapes` of the fixture SVGs `names` with `weights` into `dir/out`: its
/// blend.json, after checking that the run succeeded.
fn blend_svgs(dir: &Path, names: &[&str], weights: &str, out: &str) -> Value {
    let out = dir.join(out);
    let mut args: Vec<std::ffi::OsString> = vec!["blend".into(), "--shapes".into()];
    args.extend(names.iter().map(|n| svg(n).into_os_string()));
    args.extend(["--weights", weights, "--out"].map(Into::into));
    args.push(out.clone().into_os_string());
    let o = morph(dir, &args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    read_json(&out.join("blend.json"))
}

#[test]
fn three_svg_blend_with_one_weight_returns_that_shape() {
    let dir = fresh_dir("nshapes-blend");
    let names = ["heart-fill.svg", "star-fill.svg", "egg-fill.svg"];
    let b = blend_svgs(&dir, &names, "0,1,0", "blend");
    let (t, tris) = (points(&b["target"]), triangles(&b["triangles"]));
    let (_, star_area) = pair_source(&dir, names[1], names[0]);
    let got: f64 = tris.iter().map(|&tri| area(&t, tri)).sum();
    assert!(
        (got - star_area).abs() < 2e-3 * star_area,
        "{got} vs {star_area}"
    );
    assert!(tris.iter().all(|&tri| area(&t, tri) > 0.0));
    // An even blend of three real shapes turns no triangle over (it did when the rotation
    // walk mixed representatives across the shapes: a crumpled mesh).
    let b = blend_svgs(&dir, &names, "0.34,0.33,0.33", "even");
    let t = points(&b["target"]);
    let flipped = tris.iter().filter(|&&tri| area(&t, tri) <= 0.0).count();
    assert_eq!(
        flipped,
        0,
        "{flipped} of {} triangles turned over",
        tris.len()
    );
    // A grid of three runs too.
    let grid = dir.join("grid");
    let mut args: Vec<std::ffi::OsString> = vec!["blend".into(), "--shapes".into()];
    args.extend(names.iter().map(|n| svg(n).into_os_string()));
    args.extend(["--grid", "--steps", "2", "--out"].map(Into::into));
    args.push(grid.clone().into_os_string());
    let o = morph(&dir, &args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(grid.join("blend-grid.png").exists());
    remove_dir(&dir);
}

#[test]
fn svg_keys_that_cannot_be_read_are_refused_naming_the_file() {
    let dir = fresh_dir("nshapes-bad");
    // Files of different parts and holes are keys like any others (tests/it/topology.rs); a
    // file that paints nothing is not.
    let empty = dir.join("empty.svg");
    std::fs::write(
        &empty,
        r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 24 24"><rect width="9" height="9" fill="none"/></svg>"#,
    )
    .expect("write");
    let mut args: Vec<std::ffi::OsString> = vec!["interpolate".into(), "--keys".into()];
    args.extend(
        ["heart-fill.svg", "star-fill.svg"]
            .iter()
            .map(|n| svg(n).into_os_string()),
    );
    args.push(empty.clone().into_os_string());
    args.extend(["--out".into(), dir.join("o").into_os_string()]);
    let o = morph(&dir, &args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("empty.svg") && err.lines().count() <= 2,
        "{err}"
    );
    assert!(!dir.join("o").join("trajectory.json").exists());
    // A missing file is named too.
    let o = morph(
        &dir,
        &[
            "blend".as_ref(),
            "--shapes".as_ref(),
            svg("heart-fill.svg").as_os_str(),
            svg("star-fill.svg").as_os_str(),
            dir.join("none.svg").as_os_str(),
            "--weights".as_ref(),
            "0.2,0.3,0.5".as_ref(),
        ],
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("none.svg"), "{err}");
    remove_dir(&dir);
}

/// A ring of `n` points, counter-clockwise: `radius(angle)` from the centre (0.2, −0.1).
fn ring(n: usize, radius: impl Fn(f64) -> f64) -> Vec<[f64; 2]> {
    (0..n)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / n as f64;
            let r = radius(a);
            [0.2 + r * a.cos(), -0.1 + r * a.sin()]
        })
        .collect()
}

#[test]
fn outline_files_as_keys_pass_through_each_of_their_outlines() {
    // Two outline files give four keys (each file's source, then its target): the shipped
    // blob-to-star and a file of a rounded square and a three-lobed shape, 24 points each.
    let dir = fresh_dir("nshapes-outlines");
    let blob = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/outlines/blob-to-star.json");
    let square = ring(24, |a| {
        1.0 / (a.cos().abs().powi(4) + a.sin().abs().powi(4)).powf(0.25)
    });
    let lobes = ring(24, |a| 1.0 + 0.3 * (3.0 * a).cos());
    let other = dir.join("square-to-lobes.json");
    let text = serde_json::json!({"source_outline": square, "target_outline": lobes});
    std::fs::write(&other, text.to_string()).expect("write");
    let outline = |key: &str| -> Vec<DVec2> {
        let v = read_json(&blob);
        points(&v[key])
    };
    let rings: Vec<Vec<DVec2>> = vec![
        outline("source_outline"),
        outline("target_outline"),
        points(&serde_json::json!(square)),
        points(&serde_json::json!(lobes)),
    ];
    let out = dir.join("keys");
    let o = morph(
        &dir,
        &[
            "interpolate".as_ref(),
            "--keys".as_ref(),
            blob.as_os_str(),
            other.as_os_str(),
            "--frames".as_ref(),
            "13".as_ref(),
            "--format".as_ref(),
            "none".as_ref(),
            "--out".as_ref(),
            out.as_os_str(),
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let t = read_json(&out.join("trajectory.json"));
    let frames = t["frames"].as_array().expect("frames");
    assert_eq!(frames.len(), 13);
    // Even key times: the keys are frames 0, 4, 8 and 12, and each holds every point of its
    // outline as a vertex.
    for (k, ring) in rings.iter().enumerate() {
        let vertices = points(&frames[4 * k]["vertices"]);
        for p in ring {
            let d = vertices
                .iter()
                .map(|v| v.distance(*p))
                .fold(f64::INFINITY, f64::min);
            assert!(d < 1e-9, "key {k}: point {p} is {d:e} from every vertex");
        }
    }
    // A file whose outlines have another point count is refused, naming it.
    let short = dir.join("short.json");
    let text = serde_json::json!({"source_outline": ring(20, |_| 1.0), "target_outline": ring(20, |_| 1.2)});
    std::fs::write(&short, text.to_string()).expect("write");
    let o = morph(
        &dir,
        &[
            "interpolate".as_ref(),
            "--keys".as_ref(),
            blob.as_os_str(),
            short.as_os_str(),
            "--out".as_ref(),
            dir.join("refused").as_os_str(),
        ],
    );
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("short.json"), "{err}");
    remove_dir(&dir);
}

#[test]
fn svg_keys_take_the_sampling_flags() {
    // --vertices and --refine reach the N-shape mesher as they reach a pair's: fewer vertices
    // for a smaller budget, four times the triangles per refinement, every key still valid.
    let dir = fresh_dir("nshapes-flags");
    let run = |extra: &[&str], name: &str| -> Value {
        let out = dir.join(name);
        let mut args: Vec<std::ffi::OsString> = vec!["interpolate".into(), "--keys".into()];
        args.extend(
            ["heart-fill.svg", "star-fill.svg", "egg-fill.svg"].map(|n| svg(n).into_os_string()),
        );
        args.extend(["--frames", "3", "--format", "none"].map(Into::into));
        args.extend(extra.iter().map(Into::into));
        args.extend(["--out".into(), out.clone().into_os_string()]);
        let o = morph(&dir, &args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        read_json(&out.join("trajectory.json"))
    };
    let counts = |t: &Value| {
        (
            points(&t["frames"][0]["vertices"]).len(),
            triangles(&t["triangles"]).len(),
        )
    };
    let plain = run(&[], "plain");
    let small = run(&["--vertices", "300"], "small");
    let refined = run(&["--refine", "1"], "refined");
    let (n, t) = counts(&plain);
    assert!(counts(&small).0 < n, "{:?} against {n}", counts(&small));
    assert_eq!(counts(&refined).1, 4 * t);
    let tris = triangles(&refined["triangles"]);
    for k in [0, 2] {
        let v = points(&refined["frames"][k]["vertices"]);
        assert!(tris.iter().all(|&tri| area(&v, tri) > 0.0), "key frame {k}");
    }
    remove_dir(&dir);
}
