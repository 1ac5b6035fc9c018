//! Output folders under attack: planted symlinks, foreign files, a second run, a killed run,
//! a file where a folder should be, pair names that try to leave `out/`, and mixed commands.

use std::fs::{self, File, OpenOptions};
use std::os::unix::fs::symlink;
use std::path::Path;
use std::process::{Command, Output};
use std::time::{Duration, Instant};

use crate::common::{LOCK, files_under, fresh_dir, hidden_entries, morph, remove_dir};

/// A small, fast interpolation into `out` (relative to `cwd`).
fn small_run(cwd: &Path, out: &str, frames: &str) -> Output {
    morph(
        cwd,
        &[
            "interpolate",
            "--example",
            "bar-bend-90",
            "--frames",
            frames,
            "--size",
            "64x48",
            "--quiet",
            "--out",
            out,
        ],
    )
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Every file under `dir` with its bytes, but inside a killed run's staging folder.
fn snapshot(dir: &Path) -> Vec<(String, Vec<u8>)> {
    files_under(dir)
        .into_iter()
        .filter(|n| !n.starts_with(".morph-staging-"))
        .map(|n| {
            let bytes = fs::read(dir.join(&n)).expect("read");
            (n, bytes)
        })
        .collect()
}

#[test]
fn planted_symlinks_redirect_nothing() {
    let dir = fresh_dir("hostile-output-symlinks");
    let victim = dir.join("victim");
    fs::create_dir(&victim).expect("mkdir");
    fs::write(victim.join("frame_00000.png"), "victim's").expect("write");
    fs::write(victim.join("notes.txt"), "foreign").expect("write");
    let out = dir.join("out");
    fs::create_dir(&out).expect("mkdir");
    // The old predictable temporary names (any pid), and frames/ pointing at the victim.
    for name in ["trajectory.json", "morph.gif", "strip.png", "strip.gif"] {
        for pid in [std::process::id(), 1, 12345] {
            let link = out.join(format!(".{name}.tmp-{pid}"));
            symlink(victim.join("notes.txt"), link).expect("symlink");
        }
    }
    symlink(&victim, out.join("frames")).expect("symlink");
    let o = small_run(&dir, "out", "4");
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        fs::read(victim.join("frame_00000.png")).expect("v"),
        b"victim's"
    );
    assert_eq!(fs::read(victim.join("notes.txt")).expect("v"), b"foreign");
    assert_eq!(fs::read_dir(&victim).expect("victim").count(), 2);
    let frames = fs::symlink_metadata(out.join("frames")).expect("frames");
    assert!(frames.is_dir(), "frames/ is still a link");
    for k in 0..4 {
        let f = fs::symlink_metadata(out.join(format!("frames/frame_{k:05}.png"))).expect("f");
        assert!(f.file_type().is_file());
    }
    remove_dir(&dir);
}

#[test]
fn foreign_files_in_frames_survive_and_old_frames_go() {
    let dir = fresh_dir("hostile-output-foreign");
    let o = small_run(&dir, "out", "6");
    assert!(o.status.success(), "{}", stderr(&o));
    fs::write(dir.join("out/frames/keep-me.txt"), "mine").expect("write");
    fs::write(dir.join("out/mine.txt"), "mine").expect("write");
    let o = small_run(&dir, "out", "3");
    assert!(o.status.success(), "{}", stderr(&o));
    let frames = files_under(&dir.join("out/frames"));
    assert_eq!(
        frames,
        [
            "frame_00000.png",
            "frame_00001.png",
            "frame_00002.png",
            "keep-me.txt"
        ]
    );
    assert_eq!(fs::read(dir.join("out/mine.txt")).expect("mine"), b"mine");
    assert!(
        hidden_entries(&dir).is_empty(),
        "{:?}",
        hidden_entries(&dir)
    );
    remove_dir(&dir);
}

#[test]
fn a_busy_folder_is_refused_at_once() {
    let dir = fresh_dir("hostile-output-busy");
    let out = dir.join("out");
    fs::create_dir(&out).expect("mkdir");
    let lock = OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(out.join(LOCK))
        .expect("lock file");
    lock.try_lock().expect("the test holds the lock");
    let start = Instant::now();
    // a long run: it must not even start
    let o = small_run(&dir, "out", "400");
    assert!(start.elapsed() < Duration::from_secs(5));
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("out") && err.contains("another morph run"),
        "{err}"
    );
    assert!(files_under(&out).is_empty());
    drop(lock);
    let o = small_run(&dir, "out", "3");
    assert!(o.status.success(), "{}", stderr(&o));
    remove_dir(&dir);
}

#[test]
fn a_killed_run_leaves_the_previous_run() {
    let dir = fresh_dir("hostile-output-killed");
    let o = small_run(&dir, "out", "5");
    assert!(o.status.success(), "{}", stderr(&o));
    let before = snapshot(&dir.join("out"));
    let mut child = Command::new(env!("CARGO_BIN_EXE_morph"))
        .args([
            "interpolate",
            "--example",
            "bar-bend-180",
            "--frames",
            "400",
        ])
        .args(["--quiet", "--out", "out"])
        .current_dir(&dir)
        .spawn()
        .expect("spawn morph");
    std::thread::sleep(Duration::from_millis(500));
    child.kill().expect("kill");
    let status = child.wait().expect("wait");
    let after = snapshot(&dir.join("out"));
    if status.success() {
        // the machine was fast enough to finish: then the folder holds the whole new run
        assert_eq!(files_under(&dir.join("out/frames")).len(), 400);
    } else {
        let names = |s: &[(String, Vec<u8>)]| s.iter().map(|(n, _)| n.clone()).collect::<Vec<_>>();
        assert_eq!(
            names(&after),
            names(&before),
            "a killed run changed the folder"
        );
        assert!(after == before, "a killed run changed a file's bytes");
        // what it leaves is its hidden staging folder, which the next claim removes
        for entry in hidden_entries(&dir.join("out")) {
            let inside = entry.strip_prefix(dir.join("out")).expect("under");
            let top = inside.components().next().expect("a name");
            let top = top.as_os_str().to_string_lossy();
            assert!(top.starts_with(".morph-staging-"), "{entry:?}");
        }
    }
    assert!(!dir.join("out/INCOMPLETE").exists());
    let o = small_run(&dir, "out", "5");
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        snapshot(&dir.join("out")) == before,
        "the next run differs from the first"
    );
    assert!(
        hidden_entries(&dir).is_empty(),
        "{:?}",
        hidden_entries(&dir)
    );
    remove_dir(&dir);
}

#[test]
fn an_out_that_is_a_file_or_unwritable_is_refused_before_work() {
    let dir = fresh_dir("hostile-output-file");
    fs::write(dir.join("taken"), "a file").expect("write");
    let o = small_run(&dir, "taken", "400");
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("taken") && stderr(&o).contains("not a folder"));
    assert_eq!(fs::read(dir.join("taken")).expect("file"), b"a file");
    // A read-only folder (root writes anywhere, so only as another user).
    if unsafe { libc::geteuid() } != 0 {
        use std::os::unix::fs::PermissionsExt;
        let ro = dir.join("ro");
        fs::create_dir(&ro).expect("mkdir");
        fs::set_permissions(&ro, fs::Permissions::from_mode(0o555)).expect("chmod");
        let start = Instant::now();
        let o = small_run(&dir, "ro", "400");
        assert!(start.elapsed() < Duration::from_secs(5));
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(stderr(&o).contains("ro"), "{}", stderr(&o));
        fs::set_permissions(&ro, fs::Permissions::from_mode(0o755)).expect("chmod");
    }
    remove_dir(&dir);
}

#[test]
fn pair_names_cannot_leave_out() {
    let dir = fresh_dir("hostile-output-names");
    let o = morph(&dir, &["examples", "--write", "pairs", "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = fs::read_to_string(dir.join("pairs/bar-bend-90.json")).expect("pair");
    let mut pair: serde_json::Value = serde_json::from_str(&text).expect("json");
    for (i, (name, want)) in [
        ("../../escape", "escape-prepare"),
        ("/abs", "abs-prepare"),
        ("new\nline", "newline-prepare"),
    ]
    .into_iter()
    .enumerate()
    {
        pair["name"] = name.into();
        let file = format!("hostile-{i}.json");
        fs::write(dir.join(&file), pair.to_string()).expect("write");
        let o = morph(&dir, &["prepare", "--input", &file, "--quiet"]);
        assert!(o.status.success(), "{name:?}: {}", stderr(&o));
        assert!(
            dir.join("out").join(want).join("pair.json").is_file(),
            "{name:?}"
        );
    }
    let mut top: Vec<String> = fs::read_dir(&dir)
        .expect("read")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    top.sort();
    assert_eq!(
        top,
        [
            "hostile-0.json",
            "hostile-1.json",
            "hostile-2.json",
            "out",
            "pairs"
        ]
    );
    assert!(
        !dir.parent()
            .expect("parent")
            .join("escape-prepare")
            .exists()
    );
    remove_dir(&dir);
}

#[test]
fn a_link_planted_at_a_default_folder_is_refused() {
    let dir = fresh_dir("hostile-output-default-link");
    fs::create_dir_all(dir.join("out")).expect("out");
    fs::create_dir_all(dir.join("victim")).expect("victim");
    fs::write(dir.join("victim/trajectory.json"), b"theirs").expect("victim file");
    std::os::unix::fs::symlink("../victim", dir.join("out/bar-bend-90-interpolate"))
        .expect("a link");
    let o = morph(
        &dir,
        &["interpolate", "--example", "bar-bend-90", "--frames", "3"],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("symbolic link"), "{}", stderr(&o));
    assert_eq!(
        fs::read(dir.join("victim/trajectory.json")).expect("kept"),
        b"theirs"
    );
    assert_eq!(fs::read_dir(dir.join("victim")).expect("victim").count(), 1);
    // Through --out the user asks for it, and it is followed.
    let o = morph(
        &dir,
        &[
            "interpolate",
            "--example",
            "bar-bend-90",
            "--frames",
            "3",
            "--no-images",
            "--out",
            "out/bar-bend-90-interpolate",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        fs::read(dir.join("victim/trajectory.json"))
            .expect("ours")
            .starts_with(b"{")
    );
    remove_dir(&dir);
}

#[test]
fn two_commands_on_one_folder_leave_the_second() {
    let dir = fresh_dir("hostile-output-mixed");
    let o = morph(
        &dir,
        &[
            "simulate",
            "--example",
            "bar-bend-90",
            "--max-iters",
            "30",
            "--frames",
            "4",
            "--size",
            "64x48",
            "--quiet",
            "--out",
            "out",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(dir.join("out/energy.csv").is_file());
    let o = morph(
        &dir,
        &[
            "compare",
            "--example",
            "bar-bend-90",
            "--methods",
            "linear,polar",
            "--frames",
            "4",
            "--size",
            "64x48",
            "--quiet",
            "--out",
            "out",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        files_under(&dir.join("out")),
        ["compare.gif", "compare.png", "legend.txt"]
    );
    let o = small_run(&dir, "out", "3");
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        files_under(&dir.join("out")),
        [
            "frames/frame_00000.png",
            "frames/frame_00001.png",
            "frames/frame_00002.png",
            "morph.gif",
            "strip.gif",
            "strip.png",
            "trajectory.json"
        ]
    );
    remove_dir(&dir);
}

#[test]
fn too_many_pixels_are_refused_before_work() {
    let dir = fresh_dir("hostile-output-pixels");
    let start = Instant::now();
    let o = morph(
        &dir,
        &[
            "interpolate",
            "--example",
            "bar-bend-90",
            "--frames",
            "9000",
            "--size",
            "1024x1024",
            "--out",
            "out",
        ],
    );
    assert!(start.elapsed() < Duration::from_secs(5));
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--frames"), "{}", stderr(&o));
    assert!(
        !dir.join("out").exists(),
        "the refused run claimed a folder"
    );
    // With --no-images nothing is drawn, so the same count is fine.
    let o = morph(
        &dir,
        &[
            "interpolate",
            "--example",
            "bar-bend-90",
            "--frames",
            "9000",
            "--size",
            "1024x1024",
            "--no-images",
            "--quiet",
            "--out",
            "out",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let _ = File::open(dir.join("out/trajectory.json")).expect("written");
    remove_dir(&dir);
}
