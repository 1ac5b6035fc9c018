//! Frame times of the interpolations (docs/conventions.md §2, "Frame times"): easing and
//! extrapolation beyond [0, 1] against closed forms, the marks of extrapolated frames in
//! `trajectory.json` and in the pictures, the command line's checks, and replay.

use std::path::Path;

use glam::{DMat3, DVec2, DVec3};
use shapemorph::input::builtin::{self, space_example};
use shapemorph::math::geometry::{centroid, rms_radius};
use shapemorph::math::map2::rotation;
use shapemorph::method::interpolate::{
    Ease, ErrorKind, Interp, InterpolateOptions, Interpolator, TimeRange, interpolate,
};
use shapemorph::{Pair, Pair3};
use tiny_skia::Pixmap;

use crate::common::{fresh_dir, morph, remove_dir};

/// max_i ‖a_i − b_i‖ over the RMS radius of `b`.
fn gap<P: Copy + std::ops::Sub<Output = P>>(a: &[P], b: &[P], length: fn(P) -> f64) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| length(*x - *y))
        .fold(0.0, f64::max)
}

/// The source of `name` and its image turned by `degrees` about its centroid and shifted.
fn turned_pair(name: &str, degrees: f64, shift: DVec2) -> Pair {
    let base = builtin::example(name).expect("built in");
    let p = base.source().to_vec();
    let c = centroid(&p);
    let r = rotation(degrees.to_radians());
    let q = p.iter().map(|x| r * (*x - c) + c + shift).collect();
    Pair::new(Some("turned".into()), p, q, base.triangles().to_vec()).expect("valid")
}

/// The ease curve written out again: s(u) for the closed forms of docs/cli.md.
fn eased(ease: Ease, u: f64) -> f64 {
    match ease {
        Ease::Linear => u,
        Ease::In => u.powi(3),
        Ease::Out => 1.0 - (1.0 - u).powi(3),
        Ease::InOut if u < 0.5 => 4.0 * u.powi(3),
        Ease::InOut => 1.0 - (2.0 - 2.0 * u).powi(3) / 2.0,
        Ease::SineInOut => (1.0 - (std::f64::consts::PI * u).cos()) / 2.0,
        Ease::Smoothstep => u * u * (3.0 - 2.0 * u),
    }
}

/// A pure rotation by θ = 150° (with a shift), interpolated by polar and exp over 0:1.5 and
/// −0.5:1.5, is the source turned by t·θ about the centroid's straight path at every frame
/// t = A + (B − A)·ease(u) — past 180° at the end (225°), so the turn keeps its direction
/// beyond t = 1 and below 0; the frames outside [0, 1] and only they are marked.
#[test]
fn a_rotation_extrapolates_to_the_multiple_of_its_angle() {
    let theta = 150f64;
    let shift = DVec2::new(0.4, -0.3);
    let pair = turned_pair("disk-squash", theta, shift);
    let c = centroid(pair.source());
    let size = rms_radius(pair.source());
    for interp in [Interp::Polar, Interp::Exp] {
        for error in [ErrorKind::Frobenius, ErrorKind::Symmetric] {
            for ease in [Ease::Linear, Ease::InOut, Ease::Out] {
                for (a, b) in [(0.0, 1.5), (-0.5, 1.5)] {
                    let options = InterpolateOptions {
                        interp,
                        error,
                        ease,
                        t_range: TimeRange { start: a, end: b },
                        frames: 9,
                        ..InterpolateOptions::default()
                    };
                    let run = interpolate(&pair, &options).expect("runs");
                    let frames = &run.trajectory.frames;
                    assert_eq!(frames.len(), 9);
                    for (k, frame) in frames.iter().enumerate() {
                        let t = a + (b - a) * eased(ease, k as f64 / 8.0);
                        let got = frame.t.expect("a time");
                        assert!((got - t).abs() < 1e-12, "frame {k}: t {got} vs {t}");
                        let r = rotation((t * theta).to_radians());
                        let want: Vec<DVec2> = pair
                            .source()
                            .iter()
                            .map(|x| r * (*x - c) + c + shift * t)
                            .collect();
                        let off = gap(&frame.vertices, &want, DVec2::length) / size;
                        assert!(
                            off < 1e-8,
                            "{interp} {error} {ease} {a}:{b} frame {k} (t = {t}): off by {off:e}"
                        );
                        assert_eq!(frame.extrapolated(), !(0.0..=1.0).contains(&t), "t = {t}");
                    }
                    assert_eq!(frames[8].t, Some(b), "the range's end is exact");
                    let json = run.trajectory.to_json();
                    let marked = json.matches("\"extrapolated\":true").count();
                    let outside = frames.iter().filter(|f| f.extrapolated()).count();
                    assert!(outside > 0);
                    assert_eq!(marked, outside);
                }
            }
        }
    }
}

/// The same in space: a box turned by 120° about an oblique axis, exp and polar over 0:1.5,
/// ends turned by 180°, and at −0.5 by −60°.
#[test]
fn a_rotation_in_space_extrapolates_to_the_multiple_of_its_angle() {
    let base = space_example("box-twist-90").expect("built in");
    let p = base.source().to_vec();
    let c = centroid(&p);
    let axis = DVec3::new(1.0, -2.0, 2.0).normalize();
    let theta = 120f64.to_radians();
    let shift = DVec3::new(0.2, 0.5, -0.1);
    let q = p
        .iter()
        .map(|x| DMat3::from_axis_angle(axis, theta) * (*x - c) + c + shift)
        .collect();
    let pair = Pair3::new(None, p.clone(), q, base.triangles().to_vec()).expect("valid");
    let size = rms_radius(&p);
    for interp in [Interp::Polar, Interp::Exp] {
        let options = InterpolateOptions {
            interp,
            t_range: TimeRange {
                start: -0.5,
                end: 1.5,
            },
            frames: 5,
            ..InterpolateOptions::default()
        };
        let run = interpolate(&pair, &options).expect("runs");
        for frame in &run.trajectory.frames {
            let t = frame.t.expect("a time");
            let r = DMat3::from_axis_angle(axis, t * theta);
            let want: Vec<DVec3> = p.iter().map(|x| r * (*x - c) + c + shift * t).collect();
            let off = gap(&frame.vertices, &want, DVec3::length) / size;
            assert!(off < 1e-8, "{interp} at t = {t}: off by {off:e}");
            assert_eq!(frame.extrapolated(), !(0.0..=1.0).contains(&t));
        }
    }
}

/// The angle in degrees from the source's direction `from` to `to`.
fn turn(from: DVec2, to: DVec2) -> f64 {
    from.perp_dot(to).atan2(from.dot(to)).to_degrees()
}

/// The bend of `frame` of the bar: the angle between its two end caps (the edges through the
/// source's leftmost and rightmost vertices, bottom to top), as turned from the source's.
fn bend(source: &[DVec2], frame: &[DVec2]) -> f64 {
    // The cap at x: its lowest and highest vertex in the source.
    let cap = |x: f64| {
        let mut ends: Vec<usize> = (0..source.len())
            .filter(|&i| (source[i].x - x).abs() < 1e-9)
            .collect();
        ends.sort_by(|&i, &j| source[i].y.total_cmp(&source[j].y));
        let (low, high) = (ends[0], ends[ends.len() - 1]);
        turn(source[high] - source[low], frame[high] - frame[low])
    };
    let xs = source.iter().map(|p| p.x);
    let left = xs.clone().fold(f64::INFINITY, f64::min);
    let right = xs.fold(f64::NEG_INFINITY, f64::max);
    cap(right) - cap(left)
}

/// The 90° bar by exp at t = 1.3 is bent further than at t = 1: its end caps turn apart by
/// about 1.3 × 90°.
#[test]
fn a_bent_bar_bends_further_beyond_the_target() {
    let pair = builtin::example("bar-bend-90").expect("built in");
    let source = pair.source();
    let options = InterpolateOptions {
        interp: Interp::Exp,
        t_range: TimeRange {
            start: 0.0,
            end: 1.3,
        },
        frames: 2,
        ..InterpolateOptions::default()
    };
    let run = interpolate(&pair, &options).expect("runs");
    let last = &run.trajectory.frames[1];
    assert_eq!(last.t, Some(1.3));
    assert!(last.extrapolated());
    let at_one = Interpolator::new(&pair, &options)
        .expect("prepares")
        .frame(1.0);
    let (b1, b13) = (bend(source, &at_one), bend(source, &last.vertices));
    assert!((b1.abs() - 90.0).abs() < 1.0, "the target's bend: {b1}");
    assert!(
        b13.abs() > b1.abs() + 20.0 && (b13.abs() - 117.0).abs() < 5.0,
        "bend at 1: {b1:.2}°, at 1.3: {b13:.2}°"
    );
    assert_eq!(b1.signum(), b13.signum(), "the same way");
}

/// The frames of a run folder's `trajectory.json`: (t, marked).
fn marks(dir: &Path) -> Vec<(f64, bool)> {
    let text = std::fs::read_to_string(dir.join("trajectory.json")).expect("trajectory");
    let json: serde_json::Value = serde_json::from_str(&text).expect("JSON");
    json["frames"]
        .as_array()
        .expect("frames")
        .iter()
        .map(|f| {
            (
                f["t"].as_f64().expect("a time"),
                f.get("extrapolated") == Some(&serde_json::Value::Bool(true)),
            )
        })
        .collect()
}

/// Columns of the top-left `w × h` box of `image` holding a pixel of colour `ink`, grouped
/// into runs of adjacent columns; and whether any other pixel of the box is not background.
fn ink_groups(image: &Pixmap, w: u32, h: u32, ink: [u8; 3], background: [u8; 3]) -> usize {
    let pixel = |x: u32, y: u32| {
        let p = image.pixel(x, y).expect("inside");
        [p.red(), p.green(), p.blue()]
    };
    let mut groups = 0;
    let mut inside = false;
    for x in 0..w {
        let inked = (0..h).any(|y| pixel(x, y) == ink);
        for y in 0..h {
            let p = pixel(x, y);
            assert!(p == ink || p == background, "({x}, {y}) is {p:?}");
        }
        if inked && !inside {
            groups += 1;
        }
        inside = inked;
    }
    groups
}

/// In a run over 0:1.3 the frames beyond 1 are marked in the file and carry a `t=…` tag of six
/// glyphs in their top-left corner, in the wireframe's colour; the frames within [0, 1] have
/// nothing there but background.
#[test]
fn only_extrapolated_frames_carry_the_tag() {
    let dir = fresh_dir("ease-tag");
    let out = morph(
        &dir,
        &[
            "interpolate",
            "--example",
            "bar-bend-90",
            "--interp",
            "exp",
            "--t-range",
            "0:1.3",
            "--frames",
            "6",
            "--out",
            "run",
            "--quiet",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let run = dir.join("run");
    let frames = marks(&run);
    assert_eq!(frames.len(), 6);
    let style = shapemorph::render::plane::Style::default();
    let scale = 2; // a 512-pixel frame
    // "t=1.30": six glyphs of 5 columns and a blank one, 7 rows, inset by 2 font pixels; the
    // box checked reaches 2 pixels beyond.
    let (w, h) = ((2 + 6 * 6) * scale + 2, (2 + 7) * scale + 2);
    let mut tagged = 0;
    for (k, &(t, marked)) in frames.iter().enumerate() {
        assert_eq!(marked, t > 1.0, "frame {k} at {t}");
        let image = Pixmap::load_png(run.join(format!("frames/frame_{k:05}.png"))).expect("png");
        let groups = ink_groups(&image, w, h, style.stroke, style.background);
        if marked {
            assert_eq!(groups, 6, "frame {k} at {t}: the tag's glyphs");
            tagged += 1;
        } else {
            assert_eq!(groups, 0, "frame {k} at {t}: nothing in the corner");
        }
    }
    assert_eq!(tagged, 2, "t = 1.04 and 1.3 of 0, 0.26, …, 1.3");
    remove_dir(&dir);
}

/// A run without the flags and one with their defaults spelt out compute the same frames and
/// summary, have the same parameters but for the record of the flags, and mark nothing.
#[test]
fn the_defaults_change_nothing() {
    let dir = fresh_dir("ease-defaults");
    let base = [
        "interpolate",
        "--example",
        "bar-bend-90",
        "--frames",
        "7",
        "--no-images",
    ];
    let plain = morph(&dir, &[&base[..], &["--out", "plain"]].concat());
    let spelt = morph(
        &dir,
        &[
            &base[..],
            &["--out", "spelt", "--ease", "linear", "--t-range", "0:1"],
        ]
        .concat(),
    );
    assert!(plain.status.success() && spelt.status.success());
    let read = |name: &str| -> serde_json::Value {
        let text = std::fs::read_to_string(dir.join(name).join("trajectory.json")).expect("read");
        assert!(!text.contains("extrapolated"));
        let json: serde_json::Value = serde_json::from_str(&text).expect("JSON");
        assert!(json["params"].get("ease").is_none() && json["params"].get("t_range").is_none());
        json
    };
    let (mut a, mut b) = (read("plain"), read("spelt"));
    assert_eq!(a["frames"], b["frames"]);
    assert_eq!(a["summary"], b["summary"]);
    for (k, frame) in a["frames"].as_array().expect("frames").iter().enumerate() {
        assert_eq!(frame["t"].as_f64(), Some(k as f64 / 6.0));
    }
    let flags = b["params"]["flags"].as_object_mut().expect("flags");
    assert_eq!(flags.remove("ease"), Some("linear".into()));
    assert_eq!(flags.remove("t-range"), Some("0:1".into()));
    assert!(a["params"]["flags"].get("ease").is_none());
    a["params"]["flags"] = b["params"]["flags"].clone();
    assert_eq!(a["params"], b["params"]);
    remove_dir(&dir);
}

/// A run with an ease and a range that starts below 0 is recorded (`params.ease`,
/// `params.t_range`, the flags) and repeats byte for byte from its run file.
#[test]
fn an_eased_run_replays_from_its_run_file() {
    let dir = fresh_dir("ease-replay");
    let first = morph(
        &dir,
        &[
            "interpolate",
            "--example",
            "bar-bend-90",
            "--frames",
            "9",
            "--ease",
            "sine-in-out",
            "--t-range",
            "-0.2:1.2",
            "--size",
            "96x96",
            "--out",
            "first",
            "--quiet",
        ],
    );
    assert!(
        first.status.success(),
        "{}",
        String::from_utf8_lossy(&first.stderr)
    );
    let text = std::fs::read_to_string(dir.join("first/trajectory.json")).expect("read");
    let json: serde_json::Value = serde_json::from_str(&text).expect("JSON");
    assert_eq!(json["params"]["ease"], "sine-in-out");
    assert_eq!(json["params"]["t_range"], serde_json::json!([-0.2, 1.2]));
    let config = morph(&dir, &["config", "first/trajectory.json"]);
    assert!(config.status.success());
    std::fs::write(dir.join("run.toml"), &config.stdout).expect("write the run file");
    let again = morph(
        &dir,
        &[
            "interpolate",
            "--config",
            "run.toml",
            "--out",
            "again",
            "--quiet",
        ],
    );
    assert!(
        again.status.success(),
        "{}",
        String::from_utf8_lossy(&again.stderr)
    );
    for file in ["trajectory.json", "strip.png", "morph.gif"] {
        let a = std::fs::read(dir.join("first").join(file)).expect("first");
        let b = std::fs::read(dir.join("again").join(file)).expect("again");
        assert!(a == b, "{file} differs on replay");
    }
    let marked = marks(&dir.join("first"));
    assert_eq!(marked.first(), Some(&(-0.2, true)));
    assert_eq!(marked.last(), Some(&(1.2, true)));
    remove_dir(&dir);
}

/// Bad values exit with status 2 and a message naming the flag, for interpolate and compare,
/// and write nothing.
#[test]
fn bad_eases_and_ranges_are_refused_naming_the_flag() {
    let dir = fresh_dir("ease-bad");
    for command in ["interpolate", "compare"] {
        for (flag, value, says) in [
            ("--ease", "bounce", "in-out"),
            ("--t-range", "1:0", "must start before it ends"),
            ("--t-range", "0.5:0.5", "must start before it ends"),
            ("--t-range", "0:11", "±10"),
            ("--t-range", "-12:1", "±10"),
            ("--t-range", "0:nan", "finite"),
            ("--t-range", "1.3", "not a time range"),
            ("--t-range", "a:1", "not a time range"),
        ] {
            let out = morph(
                &dir,
                &[
                    command,
                    "--example",
                    "bar-bend-90",
                    flag,
                    value,
                    "--out",
                    "bad",
                ],
            );
            let stderr = String::from_utf8_lossy(&out.stderr);
            assert_eq!(
                out.status.code(),
                Some(2),
                "{command} {flag} {value}: {stderr}"
            );
            assert!(
                stderr.contains(flag) && stderr.contains(says),
                "{command} {flag} {value}: {stderr}"
            );
            assert!(!dir.join("bad").exists(), "{command} {flag} {value} wrote");
        }
    }
    remove_dir(&dir);
}
