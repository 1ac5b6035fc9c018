//! Tests of `morph sweep` and `morph sweep merge` through the built binary: the table has one
//! row per combination whose figures equal independent `morph simulate` runs, shards merge
//! into the unsharded sweep, bad ranges and bad shard sets exit 2, and sweep.png decodes to
//! the grid's size with its cells marked by outcome.

use crate::common;

use std::collections::BTreeSet;
use std::path::Path;
use std::process::Output;

use common::{fresh_dir, morph, remove_dir};
use serde_json::Value;
use tiny_skia::Pixmap;

fn code(out: &Output) -> i32 {
    out.status.code().expect("morph exited")
}

/// Runs morph and requires exit status `want`.
fn expect(cwd: &Path, args: &[&str], want: i32) -> Output {
    let out = morph(cwd, args);
    assert_eq!(
        code(&out),
        want,
        "morph {args:?}\nstdout: {}\nstderr: {}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// sweep.csv as a header and rows of cells.
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header = lines
        .next()
        .expect("a header")
        .split(',')
        .map(String::from)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    (header, rows)
}

fn read_json(path: &Path) -> Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The cell of `row` in the column named `name`.
fn cell<'a>(header: &[String], row: &'a [String], name: &str) -> &'a str {
    let i = header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name}"));
    &row[i]
}

fn num(s: &str) -> f64 {
    s.parse().unwrap_or_else(|_| panic!("not a number: {s}"))
}

/// The small sweep the tests share: 2 steppers × 2 steps × 2 area weights.
const GRID: [&str; 10] = [
    "--example",
    "bar-bend-90",
    "--stepper",
    "gd,adaptive",
    "--step",
    "0.02,0.05",
    "--w-area",
    "0,1",
    "--max-iters",
    "250",
];

fn sweep_args<'a>(extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec!["sweep"];
    args.extend_from_slice(&GRID);
    args.extend_from_slice(extra);
    args
}

#[test]
fn table_has_one_row_per_combination_matching_single_simulate_runs() {
    let dir = fresh_dir("sweep-table");
    let out = expect(&dir, &sweep_args(&["--out", "s", "--json"]), 0);
    let summary: Value = serde_json::from_slice(&out.stdout).expect("--json prints JSON");
    assert_eq!(summary["rows"], 8);
    assert_eq!(summary["out"], "s");
    let (header, rows) = read_csv(&dir.join("s/sweep.csv"));
    assert_eq!(rows.len(), 8);
    let combos: BTreeSet<(String, String, String)> = rows
        .iter()
        .map(|r| {
            (
                cell(&header, r, "stepper").to_owned(),
                cell(&header, r, "step").to_owned(),
                cell(&header, r, "w_area").to_owned(),
            )
        })
        .collect();
    let mut want = BTreeSet::new();
    for stepper in ["gd", "adaptive"] {
        for step in ["0.02", "0.05"] {
            for area in ["0", "1"] {
                want.insert((stepper.to_owned(), step.to_owned(), area.to_owned()));
            }
        }
    }
    assert_eq!(combos, want, "each combination exactly once");
    let runs: Vec<usize> = rows
        .iter()
        .map(|r| cell(&header, r, "run").parse().unwrap())
        .collect();
    assert_eq!(runs, (0..8).collect::<Vec<_>>(), "rows in run order");
    let mut verdicts = BTreeSet::new();
    for r in &rows {
        let (stepper, step, area) = (
            cell(&header, r, "stepper"),
            cell(&header, r, "step"),
            cell(&header, r, "w_area"),
        );
        let single = expect(
            &dir,
            &[
                "simulate",
                "--example",
                "bar-bend-90",
                "--stepper",
                stepper,
                "--step",
                step,
                "--w-area",
                area,
                "--max-iters",
                "250",
                "--no-write",
            ],
            0,
        );
        let s: Value = serde_json::from_slice(&single.stdout).expect("a summary");
        let what = format!("{stepper} {step} {area}");
        assert_eq!(
            cell(&header, r, "iterations"),
            s["iterations"].to_string(),
            "{what}"
        );
        assert_eq!(
            cell(&header, r, "converged"),
            s["converged"].to_string(),
            "{what}"
        );
        assert_eq!(
            cell(&header, r, "stop"),
            s["stop"].as_str().unwrap(),
            "{what}"
        );
        assert_eq!(
            num(cell(&header, r, "procrustes")),
            s["procrustes"].as_f64().unwrap()
        );
        assert_eq!(
            num(cell(&header, r, "min_area_ratio")),
            s["min_area_ratio"].as_f64().unwrap()
        );
        assert_eq!(
            cell(&header, r, "flipped_iterates"),
            s["flips"]["frames"].to_string(),
            "{what}"
        );
        assert_eq!(
            cell(&header, r, "most_flipped"),
            s["flips"]["most_elements"].to_string(),
            "{what}"
        );
        assert_eq!(
            cell(&header, r, "crossing_frames"),
            s["crossing_frames"].to_string(),
            "{what}"
        );
        verdicts.insert(cell(&header, r, "stop").to_owned());
    }
    // The grid is chosen so that some runs converge and some hit the limit.
    assert_eq!(verdicts.len(), 2, "{verdicts:?}");

    // sweep.json has the same rows; sweep.md lists each run once.
    let json = read_json(&dir.join("s/sweep.json"));
    let jrows = json["rows"].as_array().expect("rows");
    assert_eq!(jrows.len(), 8);
    for (j, r) in jrows.iter().zip(&rows) {
        assert_eq!(j["iterations"].to_string(), cell(&header, r, "iterations"));
        assert_eq!(
            j["procrustes"].as_f64().unwrap(),
            num(cell(&header, r, "procrustes"))
        );
        let vertices = j["vertices"].as_array().expect("final vertices");
        assert_eq!(vertices.len(), 105);
    }
    let md = std::fs::read_to_string(dir.join("s/sweep.md")).unwrap();
    let table: Vec<&str> = md
        .lines()
        .filter(|l| l.starts_with("| ") && !l.starts_with("| rank"))
        .collect();
    let mut md_runs: Vec<usize> = table
        .iter()
        .map(|l| l.split('|').nth(2).unwrap().trim().parse().unwrap())
        .collect();
    // Best first: every converged-without-flips run above every other.
    let clean = |run: usize| {
        let r = &rows[run];
        cell(&header, r, "converged") == "true"
            && num(cell(&header, r, "min_area_ratio")) > 0.0
            && cell(&header, r, "flipped_iterates") == "0"
            && cell(&header, r, "crossing_frames") == "0"
    };
    let first_unclean = md_runs.iter().position(|&r| !clean(r)).unwrap_or(8);
    assert!(md_runs[first_unclean..].iter().all(|&r| !clean(r)), "{md}");
    md_runs.sort();
    assert_eq!(md_runs, (0..8).collect::<Vec<_>>());
    remove_dir(&dir);
}

#[test]
fn sweep_png_is_the_grid_of_cells_marked_by_outcome() {
    let dir = fresh_dir("sweep-png");
    let (cw, ch) = (96u32, 80u32);
    expect(
        &dir,
        &sweep_args(&["--out", "s", "--size", "96x80", "--quiet"]),
        0,
    );
    let png = Pixmap::load_png(dir.join("s/sweep.png")).expect("sweep.png decodes");
    // 8 runs: the area and step axes (2 × 2 = 4 ≤ 2⌈√8⌉) make the columns, 2 rows.
    let cols = 4;
    assert_eq!((png.width(), png.height()), (cols * cw, 2 * ch));
    let (header, rows) = read_csv(&dir.join("s/sweep.csv"));
    let pixel = |x: u32, y: u32| {
        let p = png.pixel(x, y).unwrap();
        [p.red(), p.green(), p.blue()]
    };
    for (run, r) in rows.iter().enumerate() {
        let (x0, y0) = ((run as u32 % cols) * cw, (run as u32 / cols) * ch);
        let converged = cell(&header, r, "converged") == "true";
        let flipped = num(cell(&header, r, "min_area_ratio")) <= 0.0
            || cell(&header, r, "flipped_iterates") != "0"
            || cell(&header, r, "crossing_frames") != "0";
        let border = pixel(x0, y0 + ch / 2);
        let want = if converged && !flipped {
            [40, 160, 70]
        } else if flipped {
            [205, 50, 45]
        } else {
            [170, 170, 170]
        };
        assert_eq!(border, want, "run {run}'s border");
        // The frame fills part of the lower cell with mesh colours (not background).
        let inked = (y0 + ch / 3..y0 + ch - 4)
            .flat_map(|y| (x0 + 4..x0 + cw - 4).map(move |x| (x, y)))
            .filter(|&(x, y)| pixel(x, y) != [255, 255, 255])
            .count();
        assert!(inked > 100, "run {run}: only {inked} drawn pixels");
    }
    remove_dir(&dir);
}

/// sweep.json with every wall time removed.
fn timeless(mut v: Value) -> Value {
    for row in v["rows"].as_array_mut().expect("rows") {
        row.as_object_mut().unwrap().remove("wall_seconds");
    }
    v
}

/// sweep.csv without its wall_seconds column.
fn csv_timeless(path: &Path) -> Vec<Vec<String>> {
    let (header, rows) = read_csv(path);
    let t = header.iter().position(|h| h == "wall_seconds").unwrap();
    std::iter::once(header)
        .chain(rows)
        .map(|mut r| {
            r.remove(t);
            r
        })
        .collect()
}

#[test]
fn three_shards_merge_into_the_unsharded_sweep() {
    let dir = fresh_dir("sweep-shards");
    let extra = ["--w-edge", "0.5,1", "--size", "64x64", "--quiet"];
    let mut whole = sweep_args(&extra);
    whole.extend(["--out", "all", "--jobs", "2"]);
    expect(&dir, &whole, 0);
    for i in 1..=3 {
        let (shard, out) = (format!("{i}/3"), format!("shard-{i}"));
        let mut args = sweep_args(&extra);
        args.extend(["--shard", &shard, "--out", &out, "--jobs", "1"]);
        expect(&dir, &args, 0);
        let part = read_json(&dir.join(&out).join("sweep.json"));
        let runs: Vec<u64> = part["rows"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| r["run"].as_u64().unwrap())
            .collect();
        let want: Vec<u64> = (0..16).filter(|r| r % 3 == i - 1).collect();
        assert_eq!(runs, want, "shard {i}/3 runs r mod 3 = {}", i - 1);
    }
    // Given in any order.
    expect(
        &dir,
        &[
            "sweep",
            "merge",
            "shard-3",
            "shard-1",
            "shard-2/sweep.json",
            "--out",
            "merged",
        ],
        0,
    );
    assert_eq!(
        timeless(read_json(&dir.join("merged/sweep.json"))),
        timeless(read_json(&dir.join("all/sweep.json")))
    );
    assert_eq!(
        csv_timeless(&dir.join("merged/sweep.csv")),
        csv_timeless(&dir.join("all/sweep.csv"))
    );
    let png = |d: &str| std::fs::read(dir.join(d).join("sweep.png")).unwrap();
    assert_eq!(png("merged"), png("all"), "the pictures hold no wall time");
    let size = |d: &str| {
        let p = Pixmap::load_png(dir.join(d).join("sweep.png")).expect("a PNG");
        (p.width(), p.height())
    };
    assert_eq!(
        size("shard-2"),
        size("all"),
        "a shard pictures the whole grid"
    );
    let md_rows = |d: &str| -> Vec<String> {
        let md = std::fs::read_to_string(dir.join(d).join("sweep.md")).unwrap();
        md.lines()
            .map(|l| match l.rfind(" | ") {
                Some(i) if l.starts_with("| ") => l[..i].to_owned(),
                _ => l.to_owned(),
            })
            .collect()
    };
    assert_eq!(
        md_rows("merged"),
        md_rows("all"),
        "same order apart from wall time"
    );

    // Incomplete, duplicated and mismatched shard sets exit 2 saying what is wrong.
    let out = expect(
        &dir,
        &["sweep", "merge", "shard-1", "shard-3", "--out", "bad"],
        2,
    );
    assert!(
        stderr(&out).contains("missing shard 2/3"),
        "{}",
        stderr(&out)
    );
    let out = expect(
        &dir,
        &[
            "sweep", "merge", "shard-1", "shard-2", "shard-1", "shard-3", "--out", "bad",
        ],
        2,
    );
    assert!(stderr(&out).contains("given twice"), "{}", stderr(&out));
    let mut other = sweep_args(&["--w-edge", "0.5,2", "--quiet"]);
    other.extend(["--shard", "3/3", "--out", "other-3"]);
    expect(&dir, &other, 0);
    let out = expect(
        &dir,
        &[
            "sweep", "merge", "shard-1", "shard-2", "other-3", "--out", "bad",
        ],
        2,
    );
    assert!(stderr(&out).contains("different grid"), "{}", stderr(&out));
    let out = expect(
        &dir,
        &["sweep", "merge", "shard-1", "nowhere", "--out", "bad"],
        2,
    );
    assert!(stderr(&out).contains("nowhere"), "{}", stderr(&out));
    assert!(
        !dir.join("bad").exists(),
        "nothing written on a refused merge"
    );
    remove_dir(&dir);
}

#[test]
fn bad_lists_ranges_and_shards_exit_2_naming_them() {
    let dir = fresh_dir("sweep-bad");
    for (flag, value) in [
        ("--step", "0.1:0.01:log0"),
        ("--step", "0:1:log3"),
        ("--step", "x"),
        ("--step", ""),
        ("--w-area", "-1"),
        ("--w-edge", "1,1"),
        ("--momentum", "0.5:1:3"),
        ("--stepper", "gd,newton"),
        ("--shard", "4/3"),
        ("--shard", "0/3"),
        ("--jobs", "0"),
        ("--size", "8x8"),
    ] {
        let out = expect(
            &dir,
            &[
                "sweep",
                "--example",
                "bar-bend-90",
                flag,
                value,
                "--out",
                "never",
            ],
            2,
        );
        let message = stderr(&out);
        assert!(message.contains(flag), "{flag} {value}: {message}");
        if !value.is_empty() && flag != "--size" {
            assert!(message.contains(value), "{flag} {value}: {message}");
        }
    }
    let out = expect(
        &dir,
        &[
            "sweep",
            "--example",
            "bar-bend-90",
            "--w-shape",
            "0",
            "--w-edge",
            "0",
            "--w-area",
            "0,1",
            "--w-centroid",
            "0",
            "--out",
            "never",
        ],
        2,
    );
    assert!(stderr(&out).contains("run 0"), "{}", stderr(&out));
    expect(&dir, &["sweep", "merge", "--out", "never"], 2);
    assert!(
        !dir.join("never").exists(),
        "nothing written for bad arguments"
    );
    remove_dir(&dir);
}

/// A run that flips triangles on its way and converges anyway ranks below a clean converged
/// run, even when its Procrustes distance is smaller and its kept frames look clean: the
/// squashed disk with a large momentum step (flips early, recovers) against a small one.
#[test]
fn a_run_that_flipped_on_the_way_ranks_below_a_clean_one() {
    let dir = fresh_dir("sweep-flips");
    let args = [
        "sweep",
        "--example",
        "disk-squash",
        "--stepper",
        "momentum",
        "--step",
        "0.05,0.12",
        "--max-iters",
        "400",
        "--frames",
        "4",
        "--spacing",
        "iterations",
        "--out",
        "s",
        "--quiet",
    ];
    expect(&dir, &args, 0);
    let (header, rows) = read_csv(&dir.join("s/sweep.csv"));
    assert_eq!(rows.len(), 2);
    let step = |r: &[String]| cell(&header, r, "step").to_owned();
    let (small, large) = (&rows[0], &rows[1]);
    assert_eq!(
        (step(small), step(large)),
        ("0.05".to_owned(), "0.12".to_owned())
    );
    for r in [small, large] {
        assert_eq!(cell(&header, r, "converged"), "true");
    }
    assert_eq!(cell(&header, small, "flipped_iterates"), "0");
    let flips: usize = cell(&header, large, "flipped_iterates").parse().unwrap();
    assert!(flips > 0, "the large step flips triangles on the way");
    assert!(num(cell(&header, large, "min_area_ratio")) < 0.0);
    // sweep.md: the clean run first, and the flip count in its column.
    let md = std::fs::read_to_string(dir.join("s/sweep.md")).unwrap();
    let table: Vec<&str> = md
        .lines()
        .filter(|l| l.starts_with("| ") && !l.starts_with("| rank"))
        .collect();
    let run_of = |l: &str| l.split('|').nth(2).unwrap().trim().to_owned();
    assert_eq!(
        table.iter().map(|l| run_of(l)).collect::<Vec<_>>(),
        ["0", "1"],
        "{md}"
    );
    let most = cell(&header, large, "most_flipped");
    assert!(table[1].contains(&format!("| {flips} ({most}) |")), "{md}");
    // sweep.json carries the counts too.
    let json = read_json(&dir.join("s/sweep.json"));
    assert_eq!(json["rows"][1]["flipped_iterates"], flips);
    remove_dir(&dir);
}
