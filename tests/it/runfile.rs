//! Run files through the `morph` binary: a run written back as TOML by `morph config` repeats
//! to the byte under `--config`, flags on the command line override the file, and bad run
//! files exit 2 naming the file and the defect.

use crate::common;

use std::path::Path;
use std::process::Output;

use common::{fresh_dir, morph, remove_dir};
use serde_json::Value;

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

fn read(path: &Path) -> Vec<u8> {
    std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn params(path: &Path) -> Value {
    let t: Value = serde_json::from_slice(&read(path)).expect("trajectory JSON");
    t["params"].clone()
}

/// `morph config` of a run's trajectory.json, saved as `name`.
fn write_back(dir: &Path, run: &str, name: &str) {
    let out = run_config(dir, &format!("{run}/trajectory.json"));
    std::fs::write(dir.join(name), &out.stdout).expect("write the run file");
}

fn run_config(dir: &Path, trajectory: &str) -> Output {
    run(dir, &["config", trajectory], 0)
}

#[test]
fn a_simulation_repeated_from_its_run_file_is_identical() {
    let dir = fresh_dir("runfile-simulate");
    run(
        &dir,
        &[
            "simulate",
            "--example",
            "bar-bend-90",
            "--stepper",
            "momentum",
            "--step",
            "0.02",
            "--w-area",
            "3",
            "--w-edge",
            "0.5",
            "--max-iters",
            "400",
            "--frames",
            "9",
            "--align",
            "--size",
            "96x64",
            "--no-wireframe",
            "--out",
            "first",
            "--quiet",
        ],
        0,
    );
    // Every parameter used is recorded, the render flags too.
    let flags = params(&dir.join("first/trajectory.json"))["flags"].clone();
    for (key, want) in [
        ("stepper", "momentum"),
        ("step", "0.02"),
        ("w-area", "3"),
        ("max-iters", "400"),
        ("align", "true"),
        ("size", "96x64"),
        ("no-wireframe", "true"),
        ("w-shape", "1"),
    ] {
        assert_eq!(flags[key], want, "flag {key}");
    }
    assert!(
        flags.get("out").is_none(),
        "where a run writes is not recorded"
    );
    write_back(&dir, "first", "run.toml");
    let toml = String::from_utf8(read(&dir.join("run.toml"))).expect("UTF-8");
    assert!(toml.contains("command = \"simulate\"") && toml.contains("step = 0.02"));
    run(
        &dir,
        &[
            "simulate", "--config", "run.toml", "--out", "again", "--quiet",
        ],
        0,
    );
    for file in ["trajectory.json", "energy.csv", "strip.png", "morph.gif"] {
        assert!(
            read(&dir.join("first").join(file)) == read(&dir.join("again").join(file)),
            "{file} differs"
        );
    }
    remove_dir(&dir);
}

#[test]
fn an_interpolation_repeated_from_its_run_file_is_identical() {
    let dir = fresh_dir("runfile-interpolate");
    run(
        &dir,
        &[
            "interpolate",
            "--example",
            "bar-bend-300",
            "--interp",
            "exp",
            "--error",
            "symmetric",
            "--pin",
            "3",
            "--frames",
            "7",
            "--no-images",
            "--out",
            "first",
        ],
        0,
    );
    write_back(&dir, "first", "run.toml");
    run(
        &dir,
        &[
            "interpolate",
            "--config",
            "run.toml",
            "--no-images",
            "--out",
            "again",
        ],
        0,
    );
    assert!(read(&dir.join("first/trajectory.json")) == read(&dir.join("again/trajectory.json")));
    remove_dir(&dir);
}

#[test]
fn the_command_line_overrides_the_run_file() {
    let dir = fresh_dir("runfile-override");
    run(&dir, &["examples", "--write", "pairs", "--quiet"], 0);
    std::fs::write(
        dir.join("run.toml"),
        "command = \"simulate\"\nexample = \"bar-bend-90\"\nstep = 0.02\nmax_iters = 50\nw-area = 4\n",
    )
    .expect("write");
    run(
        &dir,
        &[
            "simulate",
            "--config",
            "run.toml",
            "--step",
            "0.03",
            "--input",
            "pairs/bar-bend-180.json",
            "--no-images",
            "--out",
            "o",
        ],
        0,
    );
    let p = params(&dir.join("o/trajectory.json"));
    assert_eq!(p["step"], 0.03, "the command line's step wins");
    assert_eq!(
        p["max_iters"], 50,
        "the file's iteration limit holds (w_area spelt with _)"
    );
    assert_eq!(p["weights"]["area"], 4.0);
    assert_eq!(
        p["input"]["file"], "pairs/bar-bend-180.json",
        "--input replaces the file's example"
    );
    remove_dir(&dir);
}

#[test]
fn bad_run_files_exit_2_naming_the_file_and_the_defect() {
    let dir = fresh_dir("runfile-bad");
    for (name, text, says) in [
        ("syntax.toml", "step = \n", "not a valid TOML run file"),
        ("unknown.toml", "stepsize = 0.1\n", "unknown key 'stepsize'"),
        (
            "kind.toml",
            "align = 3\n",
            "key 'align': a switch takes true or false",
        ),
        ("table.toml", "[weights]\narea = 1\n", "key 'weights'"),
        (
            "other.toml",
            "command = \"interpolate\"\n",
            "is for `morph interpolate`",
        ),
    ] {
        std::fs::write(dir.join(name), text).expect("write");
        let out = run(
            &dir,
            &[
                "simulate",
                "--config",
                name,
                "--example",
                "bar-bend-90",
                "--no-write",
            ],
            2,
        );
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(name) && err.contains(says), "{name}: {err}");
        assert!(out.stdout.is_empty(), "{name}: nothing computed");
    }
    let out = run(
        &dir,
        &[
            "simulate",
            "--config",
            "absent.toml",
            "--example",
            "bar-bend-90",
        ],
        2,
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("absent.toml"));
    // A value of the wrong type is clap's to refuse, also with status 2.
    std::fs::write(dir.join("nan.toml"), "step = \"fast\"\n").expect("write");
    run(
        &dir,
        &[
            "simulate",
            "--config",
            "nan.toml",
            "--example",
            "bar-bend-90",
        ],
        2,
    );
    // A trajectory without a flag record cannot give a run file.
    std::fs::write(dir.join("t.json"), "{}").expect("write");
    run(&dir, &["config", "t.json"], 2);
    assert!(!dir.join("out").exists(), "nothing was written");
    remove_dir(&dir);
}

#[test]
fn a_sweep_takes_its_lists_and_ranges_from_a_run_file() {
    let dir = fresh_dir("runfile-sweep");
    std::fs::write(
        dir.join("sweep.toml"),
        "command = \"sweep\"\nexample = \"bar-bend-90\"\nstep = [0.03, 0.05]\nw-area = \"0.5:2:log3\"\nmax-iters = 200\n",
    )
    .expect("write");
    run(
        &dir,
        &[
            "sweep",
            "--config",
            "sweep.toml",
            "--out",
            "file",
            "--quiet",
        ],
        0,
    );
    run(
        &dir,
        &[
            "sweep",
            "--example",
            "bar-bend-90",
            "--step",
            "0.03,0.05",
            "--w-area",
            "0.5,1,2",
            "--max-iters",
            "200",
            "--out",
            "flags",
            "--quiet",
        ],
        0,
    );
    // The same six runs, the same figures: only the wall-time column may differ.
    let rows = |name: &str| -> Vec<String> {
        let text = String::from_utf8(read(&dir.join(name).join("sweep.csv"))).expect("UTF-8");
        let header: Vec<&str> = text.lines().next().expect("a header").split(',').collect();
        let wall = header
            .iter()
            .position(|c| c.starts_with("wall"))
            .expect("a wall-time column");
        text.lines()
            .map(|l| {
                let mut cells: Vec<&str> = l.split(',').collect();
                cells.remove(wall);
                cells.join(",")
            })
            .collect()
    };
    assert_eq!(rows("file").len(), 7, "a header and 2 × 3 runs");
    assert_eq!(rows("file"), rows("flags"));
    remove_dir(&dir);
}

#[test]
fn a_run_file_may_say_where_to_write_and_configures_sweep_merge() {
    let dir = fresh_dir("runfile-out");
    std::fs::write(
        dir.join("run.toml"),
        "command = \"simulate\"\nexample = \"bar-bend-90\"\nmax-iters = 30\nout = \"from-file\"\nno-images = true\n",
    )
    .expect("write");
    run(&dir, &["simulate", "--config", "run.toml", "--quiet"], 0);
    assert!(dir.join("from-file/trajectory.json").exists());
    assert!(
        !dir.join("from-file/morph.gif").exists(),
        "no-images from the file"
    );
    for i in 1..=2 {
        let shard = format!("{i}/2");
        let out = format!("shard-{i}");
        run(
            &dir,
            &[
                "sweep",
                "--example",
                "bar-bend-90",
                "--step",
                "0.03,0.05",
                "--max-iters",
                "50",
                "--shard",
                &shard,
                "--out",
                &out,
                "--quiet",
            ],
            0,
        );
    }
    std::fs::write(dir.join("merge.toml"), "out = \"merged\"\nquiet = true\n").expect("write");
    let out = run(
        &dir,
        &[
            "sweep",
            "merge",
            "shard-1",
            "shard-2",
            "--config",
            "merge.toml",
        ],
        0,
    );
    assert!(out.stdout.is_empty(), "quiet from the file");
    let csv = String::from_utf8(read(&dir.join("merged/sweep.csv"))).expect("UTF-8");
    assert_eq!(csv.lines().count(), 3, "a header and both runs");
    remove_dir(&dir);
}
