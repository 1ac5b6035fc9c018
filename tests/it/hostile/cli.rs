//! Standard output and error: a closed pipe ends quietly, a full stdout is an error, a cause is
//! printed once; `--jobs` never spawns more threads than runs or cores.

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::common::{fresh_dir, morph, remove_dir};

fn run_with_stdout(args: &[&str], stdout: Stdio) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_morph"))
        .args(args)
        .stdout(stdout)
        .stderr(Stdio::piped())
        .output()
        .expect("run morph")
}

#[test]
fn a_closed_pipe_ends_quietly() {
    // The read end is closed before morph writes, so its first write gets EPIPE (SIGPIPE is
    // ignored by Rust programs), as `morph examples | head -1` does once head has exited.
    for args in [&["examples"][..], &["examples", "--json"], &["--help"]] {
        let (reader, writer) = std::io::pipe().expect("a pipe");
        drop(reader);
        let out = run_with_stdout(args, Stdio::from(writer));
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
        assert!(stderr.is_empty(), "{args:?} should end quietly: {stderr}");
    }
}

#[test]
fn a_full_stdout_is_an_error_with_exit_1() {
    let full = std::fs::OpenOptions::new().write(true).open("/dev/full");
    let Ok(full) = full else {
        eprintln!("no /dev/full on this machine: skipped");
        return;
    };
    let out = run_with_stdout(&["examples"], Stdio::from(full));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("standard output") && !stderr.contains("panicked"),
        "{stderr}"
    );
}

#[test]
fn an_io_error_prints_its_cause_once() {
    // A folder cannot be created inside a regular file: the OS error must appear once.
    let dir = fresh_dir("hostile-cli-cause-once");
    std::fs::write(dir.join("file"), b"x").expect("a file");
    let out = morph(&dir, &["examples", "--write", "file/pairs"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_ne!(out.status.code(), Some(0), "{stderr}");
    let cause = "Not a directory";
    assert_eq!(stderr.matches(cause).count(), 1, "{stderr}");
    assert!(stderr.contains("file/pairs"), "{stderr}");
    remove_dir(&dir);
}

#[test]
fn absurd_jobs_are_capped_at_the_runs_and_cores() {
    let dir = fresh_dir("hostile-cli-jobs");
    let started = Instant::now();
    let out = morph(
        &dir,
        &[
            "sweep",
            "--example",
            "bar-bend-90",
            "--step",
            "0.02,0.05",
            "--max-iters",
            "20",
            "--jobs",
            "1000000",
            "--out",
            "s",
        ],
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    // Two runs of 20 iterations each: seconds at most, whatever --jobs says.
    assert!(started.elapsed() < Duration::from_secs(60));
    assert!(dir.join("s/sweep.csv").is_file());
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    assert_eq!(
        shapemorph::workflow::sweep::worker_count(1_000_000, 2),
        2.min(cores)
    );
    assert_eq!(
        shapemorph::workflow::sweep::worker_count(1_000_000, 100_000),
        cores
    );
    assert_eq!(shapemorph::workflow::sweep::worker_count(0, 5), 1);
    assert_eq!(shapemorph::workflow::sweep::worker_count(3, 0), 1);
    remove_dir(&dir);
}

#[test]
fn render_refuses_a_trajectory_too_long_for_its_size_naming_size() {
    let dir = fresh_dir("hostile-cli-render-budget");
    let o = morph(
        &dir,
        &[
            "interpolate",
            "--example",
            "bar-bend-90",
            "--frames",
            "300",
            "--no-images",
            "--out",
            "run",
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // 300 frames × 4096² px = 5.0e9 px, over the 4e9 px a run may draw.
    let o = morph(
        &dir,
        &[
            "render",
            "run/trajectory.json",
            "--size",
            "4096x4096",
            "--out",
            "big",
        ],
    );
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("--size") && stderr.contains("run/trajectory.json"),
        "{stderr}"
    );
    assert!(!stderr.contains("--frames"), "{stderr}");
    assert!(
        !dir.join("big").exists(),
        "a refused render leaves no folder"
    );
    remove_dir(&dir);
}
