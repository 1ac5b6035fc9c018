//! Hostile input files through the `morph` binary: special files (a FIFO, `/dev/zero`, a
//! folder) and over-limit files wherever a file is read, strict pair files, SVG `<image>`
//! elements that must never be opened, and `morph config` fed a trajectory whose record would
//! inject TOML. Every case must exit 2 quickly with a message naming the file and the defect;
//! each run is killed after a deadline so a regression fails instead of hanging.

use std::ffi::CString;
use std::os::unix::ffi::OsStrExt;
use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use crate::common::{fresh_dir, remove_dir};

/// How long one run may take before it counts as hanging.
const DEADLINE: Duration = Duration::from_secs(20);

/// Runs `morph args` in `cwd`, killing it at [`DEADLINE`] (then the test fails).
fn morph_within(cwd: &Path, args: &[&str]) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_morph"))
        .args(args)
        .current_dir(cwd)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run morph");
    let start = Instant::now();
    loop {
        if child.try_wait().expect("wait for morph").is_some() {
            return child.wait_with_output().expect("morph's output");
        }
        if start.elapsed() > DEADLINE {
            let _ = child.kill();
            let _ = child.wait();
            panic!("morph {args:?} still running after {DEADLINE:?}");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// Runs `morph args`, asserts exit 2 and that stderr has every one of `needles`.
fn refused(cwd: &Path, args: &[&str], needles: &[&str]) -> String {
    let out = morph_within(cwd, args);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(2), "morph {args:?}: {stderr}");
    for needle in needles {
        assert!(
            stderr.contains(needle),
            "morph {args:?}: no {needle:?} in {stderr}"
        );
    }
    assert!(!stderr.contains("panicked"), "{stderr}");
    stderr
}

fn mkfifo(path: &Path) {
    let c = CString::new(path.as_os_str().as_bytes()).expect("no NUL");
    // SAFETY: `c` is a valid NUL-terminated path.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0, "mkfifo");
}

const SQUARE_SVG: &str = r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 100 100"><path d="M 10 10 L 90 10 L 90 90 L 10 90 Z"/></svg>"#;
const DISK_SVG: &str = r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 100 100"><circle cx="50" cy="50" r="40"/></svg>"#;

#[test]
fn special_files_are_refused_at_once_wherever_a_file_is_read() {
    let dir = fresh_dir("hostile-input-special");
    mkfifo(&dir.join("fifo.json"));
    mkfifo(&dir.join("fifo.svg"));
    mkfifo(&dir.join("fifo.toml"));
    std::fs::create_dir(dir.join("folder.json")).expect("a folder");
    std::fs::write(dir.join("b.svg"), DISK_SVG).expect("svg");
    let fifo = "not a regular file (a FIFO)";
    let device = "not a regular file (a character device)";
    for command in ["interpolate", "simulate", "prepare"] {
        refused(
            &dir,
            &[command, "--input", "fifo.json", "--out", "o"],
            &["fifo.json", fifo],
        );
        refused(
            &dir,
            &[command, "--input", "/dev/zero", "--out", "o"],
            &["/dev/zero", device],
        );
        refused(
            &dir,
            &[
                command, "--source", "fifo.svg", "--target", "b.svg", "--out", "o",
            ],
            &["fifo.svg", fifo],
        );
        refused(
            &dir,
            &[
                command, "--source", "b.svg", "--target", "fifo.svg", "--out", "o",
            ],
            &["fifo.svg", fifo],
        );
        refused(
            &dir,
            &[command, "--config", "fifo.toml", "--example", "bar-bend-90"],
            &["fifo.toml", fifo],
        );
        refused(
            &dir,
            &[command, "--config", "/dev/zero", "--example", "bar-bend-90"],
            &["/dev/zero", device],
        );
    }
    refused(
        &dir,
        &["interpolate", "--input", "folder.json", "--out", "o"],
        &["folder.json", "not a regular file (a directory)"],
    );
    refused(
        &dir,
        &["render", "fifo.json", "--out", "o"],
        &["fifo.json", fifo],
    );
    refused(
        &dir,
        &["render", "/dev/zero", "--out", "o"],
        &["/dev/zero", device],
    );
    refused(&dir, &["config", "fifo.json"], &["fifo.json", fifo]);
    refused(&dir, &["config", "/dev/zero"], &["/dev/zero", device]);
    // A symbolic link to a regular file is read.
    std::fs::write(dir.join("a.svg"), SQUARE_SVG).expect("svg");
    std::os::unix::fs::symlink(dir.join("a.svg"), dir.join("link.svg")).expect("symlink");
    let out = morph_within(
        &dir,
        &[
            "prepare", "--source", "link.svg", "--target", "b.svg", "--out", "p", "--quiet",
        ],
    );
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    remove_dir(&dir);
}

#[test]
fn files_over_the_limit_are_refused_before_reading() {
    let dir = fresh_dir("hostile-input-large");
    let sparse = |name: &str, len: u64| {
        let file = std::fs::File::create(dir.join(name)).expect("create");
        file.set_len(len).expect("a sparse file");
    };
    sparse("big.json", shapemorph::input::read::MAX_INPUT_BYTES + 1);
    sparse("big.svg", shapemorph::input::read::MAX_INPUT_BYTES + 1);
    sparse("big.toml", shapemorph::input::read::MAX_RUN_FILE_BYTES + 1);
    std::fs::write(dir.join("b.svg"), DISK_SVG).expect("svg");
    let start = Instant::now();
    refused(
        &dir,
        &["interpolate", "--input", "big.json", "--out", "o"],
        &["big.json", "larger than 256 MiB"],
    );
    refused(
        &dir,
        &[
            "prepare", "--source", "big.svg", "--target", "b.svg", "--out", "o",
        ],
        &["big.svg", "larger than 256 MiB"],
    );
    refused(
        &dir,
        &["render", "big.json", "--out", "o"],
        &["big.json", "larger than 256 MiB"],
    );
    refused(
        &dir,
        &["config", "big.json"],
        &["big.json", "larger than 256 MiB"],
    );
    refused(
        &dir,
        &[
            "simulate",
            "--config",
            "big.toml",
            "--example",
            "bar-bend-90",
        ],
        &["big.toml", "larger than 1 MiB"],
    );
    // Refused from the size, not after reading 256 MiB of zeros.
    assert!(
        start.elapsed() < Duration::from_secs(10),
        "{:?}",
        start.elapsed()
    );
    remove_dir(&dir);
}

#[test]
fn pair_files_are_strict() {
    let dir = fresh_dir("hostile-input-strict");
    let write = |name: &str, text: &str| std::fs::write(dir.join(name), text).expect("write");
    write(
        "typo.json",
        r#"{"source": [[0,0],[1,0],[0,1]], "target": [[0,0],[2,0],[0,1]], "triangles": [[0,1,2]], "tirangles": []}"#,
    );
    write(
        "array.json",
        r#"[null, [[0,0],[1,0],[0,1]], [[0,0],[2,0],[0,1]], [[0,1,2]]]"#,
    );
    write(
        "triple.json",
        r#"{"source": [[0,0],[1,0],[0.5,1],[0.5,-1],[0.5,2]],
            "target": [[0,0],[1,0],[0.5,1],[0.5,-1],[0.5,2]],
            "triangles": [[0,1,2],[1,0,3],[0,1,4]]}"#,
    );
    write(
        "thin.json",
        r#"{"source": [[0,0],[1,0],[1,1],[0,1],[0.5,4e-8]],
            "target": [[0,0],[2,0],[2,1],[0,1],[1,4e-8]],
            "triangles": [[0,1,4],[1,2,4],[2,3,4],[3,0,4]]}"#,
    );
    write(
        "thin3.json",
        r#"{"source": [[0,0,0],[1,0,0],[0.5,1e-9,0],[0,0,1]],
            "target": [[0,0,0],[1,0,0],[0,1,0],[0,0,1]],
            "triangles": [[0,2,1],[0,1,3],[0,3,2],[1,2,3]]}"#,
    );
    for command in ["interpolate", "simulate"] {
        refused(
            &dir,
            &[command, "--input", "typo.json", "--out", "o"],
            &["typo.json", "unknown field `tirangles`", "`triangles`"],
        );
        refused(
            &dir,
            &[command, "--input", "array.json", "--out", "o"],
            &["array.json", "a pair file is a JSON object", "not an array"],
        );
        refused(
            &dir,
            &[command, "--input", "triple.json", "--out", "o"],
            &[
                "triple.json",
                "the edge between vertices 0 and 1 belongs to 3 triangles (0, 1, 2)",
            ],
        );
        refused(
            &dir,
            &[command, "--input", "thin.json", "--out", "o"],
            &[
                "thin.json",
                "triangle 0 is too thin in the source",
                "4.0e-8",
            ],
        );
        refused(
            &dir,
            &[command, "--input", "thin3.json", "--out", "o"],
            &["thin3.json", "triangle 0 is too thin in the source"],
        );
    }
    remove_dir(&dir);
}

#[test]
fn svg_images_are_never_opened() {
    let dir = fresh_dir("hostile-input-svg-image");
    mkfifo(&dir.join("fifo"));
    std::fs::write(dir.join("b.svg"), DISK_SVG).expect("svg");
    for (k, href) in [
        "/dev/zero",
        "fifo",
        "/etc/passwd",
        "data:image/png;base64,iVBORw0KGgo=",
    ]
    .iter()
    .enumerate()
    {
        let name = format!("image-{k}.svg");
        std::fs::write(
            dir.join(&name),
            SQUARE_SVG.replace(
                "</svg>",
                &format!(r#"<image x="0" y="0" width="5" height="5" href="{href}"/></svg>"#),
            ),
        )
        .expect("svg");
        let out_dir = format!("p{k}");
        let out = morph_within(
            &dir,
            &[
                "prepare", "--source", &name, "--target", "b.svg", "--out", &out_dir, "--json",
            ],
        );
        assert_eq!(
            out.status.code(),
            Some(0),
            "{href}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        // The image is ignored: the pair is the square's, as without it.
        let plain = dir.join("plain.svg");
        std::fs::write(&plain, SQUARE_SVG).expect("svg");
        let reference = morph_within(
            &dir,
            &[
                "prepare",
                "--source",
                "plain.svg",
                "--target",
                "b.svg",
                "--out",
                "plain",
                "--json",
            ],
        );
        assert_eq!(reference.status.code(), Some(0));
        let pair = |d: &str| -> serde_json::Value {
            let text = std::fs::read_to_string(dir.join(d).join("pair.json")).expect("pair.json");
            let mut v: serde_json::Value = serde_json::from_str(&text).expect("JSON");
            v["name"] = serde_json::Value::Null;
            v
        };
        assert_eq!(pair(&out_dir), pair("plain"), "{href}");
    }
    remove_dir(&dir);
}

#[test]
fn morph_config_cannot_be_injected_into() {
    let dir = fresh_dir("hostile-input-config");
    let out = morph_within(
        &dir,
        &[
            "interpolate",
            "--example",
            "square-rotate-150",
            "--frames",
            "3",
            "--out",
            "t",
            "--quiet",
        ],
    );
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(dir.join("t/trajectory.json")).expect("trajectory");
    let trajectory: serde_json::Value = serde_json::from_str(&text).expect("JSON");
    let recorded: Vec<String> = trajectory["params"]["flags"]
        .as_object()
        .expect("flags")
        .keys()
        .cloned()
        .collect();
    let save = |name: &str, value: &serde_json::Value| {
        std::fs::write(dir.join(name), value.to_string()).expect("write");
    };
    // Hostile values: quoted, so the output has exactly the recorded keys.
    let hostile = "x\"\nstep = 1\n[table]\n'''\n]";
    let mut t = trajectory.clone();
    t["params"]["flags"]["example"] = serde_json::Value::String(hostile.into());
    t["params"]["flags"]["frames"] = serde_json::json!([hostile, "]\nalign = true"]);
    save("values.json", &t);
    let out = morph_within(&dir, &["config", "values.json"]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let toml_text = String::from_utf8(out.stdout).expect("UTF-8");
    let table: toml::Table = toml::from_str(&toml_text).expect("valid TOML");
    let mut want: Vec<String> = recorded.clone();
    want.push("command".into());
    want.sort();
    let keys: Vec<String> = table.keys().cloned().collect();
    assert_eq!(keys, want, "{toml_text}");
    assert_eq!(table["example"].as_str(), Some(hostile));
    // Hostile commands and flag names are refused, naming the file.
    for (k, command) in [
        "interpolate\nstep = 1",
        "interpolate\"",
        "]",
        "rm",
        "",
        "sweep merge x",
    ]
    .iter()
    .enumerate()
    {
        let mut t = trajectory.clone();
        t["command"] = serde_json::Value::String((*command).into());
        let name = format!("command-{k}.json");
        save(&name, &t);
        refused(&dir, &["config", &name], &[&name, "is not a morph command"]);
    }
    let mut t = trajectory.clone();
    t["command"] = serde_json::json!(["interpolate"]);
    save("command-array.json", &t);
    refused(
        &dir,
        &["config", "command-array.json"],
        &["command-array.json", "records no command"],
    );
    for (k, flag) in ["step\nalign", "a]", "command", "config", "w-area"]
        .iter()
        .enumerate()
    {
        let mut t = trajectory.clone();
        t["params"]["flags"][*flag] = serde_json::Value::String("1".into());
        let name = format!("flag-{k}.json");
        save(&name, &t);
        refused(&dir, &["config", &name], &[&name, "does not have"]);
    }
    remove_dir(&dir);
}
