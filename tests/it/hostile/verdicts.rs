//! Right verdicts and bounded run state (issue 11): each defect's repro now gives the right
//! stop reason, exit status and message, and what a diverged run writes reads back.

use std::process::Output;

use crate::common::{fresh_dir, morph, remove_dir};

fn text(o: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// The `"stop"` of a `--no-write` summary on stdout.
fn stop_of(stdout: &str) -> String {
    let v: serde_json::Value = serde_json::from_str(stdout).expect("a JSON summary");
    v["stop"].as_str().expect("a stop").to_owned()
}

#[test]
fn huge_weights_are_step_failed_not_stalled() {
    // Before: "stalled after 1 iterations", exit 0, with the energy near 1e14.
    let dir = fresh_dir("verdicts-step-failed");
    for flag in ["--w-area", "--w-edge", "--w-shape"] {
        let o = morph(
            &dir,
            &[
                "simulate",
                "--example",
                "bar-bend-90",
                "--stepper",
                "adaptive",
                flag,
                "1e16",
                "--no-write",
            ],
        );
        let (out, err) = text(&o);
        assert_eq!(stop_of(&out), "step-failed", "{flag}: {out}{err}");
        // Like a diverged run: written (or printed), then exit 3 with what to change.
        assert_eq!(o.status.code(), Some(3), "{flag}: {err}");
        assert!(
            err.contains("found no step that lowers the energy"),
            "{flag}: {err}"
        );
    }
    // The summary line names it too.
    let out = dir.join("run");
    let o = morph(
        &dir,
        &[
            "simulate",
            "--example",
            "bar-bend-90",
            "--stepper",
            "adaptive",
            "--w-area",
            "1e16",
            "--no-images",
            "--out",
            out.to_str().expect("utf-8"),
        ],
    );
    let (stdout, stderr) = text(&o);
    assert!(
        format!("{stdout}{stderr}").contains("step-failed after 1 iterations"),
        "{stdout}{stderr}"
    );
    remove_dir(&dir);
}

/// The default stepper on the same stiff weights: its stiffness absorbs a huge edge weight
/// (it converges); a huge area weight drowns the other terms in the energy's rounding, and the
/// run says it stalled because its energy froze, within the stall window of the freeze.
#[test]
fn the_default_stepper_on_huge_weights_converges_or_says_why_it_stalled() {
    let dir = fresh_dir("verdicts-lbfgs-stiff");
    let summary = |flag: &str| -> serde_json::Value {
        let o = morph(
            &dir,
            &[
                "simulate",
                "--example",
                "bar-bend-90",
                flag,
                "1e16",
                "--no-write",
            ],
        );
        let (out, err) = text(&o);
        assert_eq!(o.status.code(), Some(0), "{flag}: {err}");
        serde_json::from_str(&out).expect("a JSON summary")
    };
    let edge = summary("--w-edge");
    assert_eq!(edge["stop"], "converged", "{edge}");
    assert!(edge.get("reason").is_none(), "{edge}");
    let area = summary("--w-area");
    assert_eq!(area["stop"], "stalled", "{area}");
    let reason = area["reason"].as_str().expect("a reason");
    assert!(reason.contains("energy stopped changing"), "{reason}");
    // Frozen for at most the window (200 iterations) plus the time it took to freeze.
    assert!(
        area["iterations"].as_u64().expect("iterations") < 5_000,
        "{area}"
    );
    remove_dir(&dir);
}

#[test]
fn a_non_finite_start_is_refused_naming_the_weight() {
    let dir = fresh_dir("verdicts-non-finite-start");
    let o = morph(
        &dir,
        &["simulate", "--example", "bar-bend-180", "--w-area", "1e308"],
    );
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--w-area") && err.contains("not finite"),
        "{err}"
    );
    assert!(!err.contains("--w-edge"), "{err}");
    assert!(!dir.join("out").exists(), "nothing is written");
    // In space too (the centroid term's sum overflows at 1.7e308 on the tube).
    let o = morph(
        &dir,
        &[
            "simulate",
            "--example",
            "tube-bend-90",
            "--w-centroid",
            "1.7e308",
            "--no-write",
        ],
    );
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--w-centroid 1.7e308") && !err.contains("--w-volume"),
        "{err}"
    );
    remove_dir(&dir);
}

#[test]
fn huge_frame_counts_exit_2_naming_frames() {
    // 4 × (2⁶² + 1) wrapped to 4: the run silently kept 4 frames.
    let dir = fresh_dir("verdicts-frames");
    for n in [
        "4611686018427387905",
        "18446744073709551615",
        "10001",
        "100000",
    ] {
        for command in [
            vec!["simulate", "--example", "bar-bend-90"],
            vec!["interpolate", "--example", "bar-bend-90"],
            vec!["simulate", "--example", "tube-bend-90"],
            vec!["interpolate", "--example", "tube-bend-90"],
        ] {
            let mut args = command.clone();
            args.extend(["--frames", n, "--no-write"]);
            let o = morph(&dir, &args);
            let (_, err) = text(&o);
            assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
            assert!(
                err.contains("--frames") && err.contains("at most 10000"),
                "{err}"
            );
        }
    }
    remove_dir(&dir);
}

#[test]
fn a_diverged_run_renders_and_configures() {
    // Non-finite energies and distances were written as null, which render refused.
    let dir = fresh_dir("verdicts-diverged");
    let out = dir.join("run");
    let out_s = out.to_str().expect("utf-8");
    let o = morph(
        &dir,
        &[
            "simulate",
            "--example",
            "bar-bend-180",
            "--stepper",
            "gd",
            "--w-edge",
            "1e300",
            "--out",
            out_s,
        ],
    );
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert!(err.contains("diverged at iteration 1"), "{err}");
    let json = std::fs::read_to_string(out.join("trajectory.json")).expect("a trajectory");
    assert!(!json.contains("null"), "no null numbers");
    assert!(json.contains("\"procrustes\":\"inf\""));
    let csv = std::fs::read_to_string(out.join("energy.csv")).expect("a log");
    assert!(
        csv.lines()
            .nth(2)
            .is_some_and(|l| l.contains("NaN") || l.contains("inf")),
        "{csv}"
    );
    assert!(out.join("energy.png").is_file());
    let again = dir.join("again");
    let o = morph(
        &dir,
        &[
            "render",
            out.join("trajectory.json").to_str().expect("utf-8"),
            "--out",
            again.to_str().expect("utf-8"),
        ],
    );
    assert!(o.status.success(), "{:?}", text(&o));
    assert!(again.join("morph.gif").is_file());
    let o = morph(
        &dir,
        &[
            "config",
            out.join("trajectory.json").to_str().expect("utf-8"),
        ],
    );
    let (config, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(
        config.contains("w-edge = 1e300") || config.contains("w-edge = \"1e300\""),
        "{config}"
    );
    remove_dir(&dir);
}

#[test]
fn a_long_run_writes_a_bounded_energy_log() {
    // 30,017 iterations at a tiny gd step, tolerance 0: a row per iteration would be 30,018.
    let dir = fresh_dir("verdicts-log");
    let out = dir.join("run");
    let o = morph(
        &dir,
        &[
            "simulate",
            "--example",
            "bar-bend-90",
            "--stepper",
            "gd",
            "--step",
            "1e-9",
            "--tol",
            "0",
            "--max-iters",
            "30017",
            "--no-images",
            "--out",
            out.to_str().expect("utf-8"),
        ],
    );
    assert!(o.status.success(), "{:?}", text(&o));
    let csv = std::fs::read_to_string(out.join("energy.csv")).expect("a log");
    let iterations: Vec<usize> = csv
        .lines()
        .skip(1)
        .map(|l| {
            l.split(',')
                .next()
                .and_then(|i| i.parse().ok())
                .expect("an iteration")
        })
        .collect();
    assert!(iterations.len() <= 10_000, "{} rows", iterations.len());
    assert_eq!(iterations[0], 0);
    let last = *iterations.last().expect("rows");
    let stride = iterations[1];
    assert!(stride.is_power_of_two() && stride > 1, "{stride}");
    assert!(iterations.windows(2).all(|w| w[0] < w[1]));
    assert!(
        iterations[..iterations.len() - 1]
            .iter()
            .enumerate()
            .all(|(k, &i)| i == k * stride)
    );
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("trajectory.json")).expect("a trajectory"),
    )
    .expect("JSON");
    assert_eq!(summary["summary"]["iterations"].as_u64(), Some(last as u64));
    remove_dir(&dir);
}
