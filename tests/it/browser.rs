//! The HTML viewer (`morph.html`, `compare.html`; docs/formats.md) in a real browser: headless
//! Chromium loads the page the `morph` binary wrote from a file URL, the test drives the
//! slider, the play button and the keyboard over the DevTools protocol, and compares a
//! screenshot of the drawing with the PNG frame the same run wrote. It also checks that the
//! page requested nothing but itself and logged no error.
//!
//! Chromium is driven over `--remote-debugging-pipe` (messages of JSON ended by a NUL byte on
//! file descriptors 3 and 4), so no WebSocket client is needed. Without Chromium
//! (`/usr/bin/chromium`, or `SHAPEMORPH_CHROMIUM`) each test prints a SKIP line and passes,
//! unless `SHAPEMORPH_REQUIRE_BROWSER=1` (as `.ci/run` sets), when it fails.
//!
//! The bound: at least 99 % of the drawing's pixels within 16 levels of the PNG on every
//! channel in the plane, 98 % in space (Skia in the browser and tiny-skia anti-alias edges a
//! little differently, and in space every face is filled on its own; measured: 99.99 %,
//! 99.95 % for compare's cells, 99.2 % in space). A wrong frame, view, colour or a missing
//! wireframe misses it by far (71–93 % measured), which the tests check too.

use crate::common;

use std::io::Write;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc::{Receiver, channel};
use std::time::{Duration, Instant};

use common::{fresh_dir, morph, remove_dir};
use serde_json::{Value, json};
use tiny_skia::Pixmap;

/// Pixels within this many levels (per channel) count as equal.
const LEVELS: u8 = 16;
/// The share of pixels that must be equal.
const SHARE: f64 = 0.99;
/// The longest a DevTools reply may take.
const REPLY: Duration = Duration::from_secs(30);

/// The Chromium binary, or `None` (after printing why) when the test is to be skipped.
fn chromium() -> Option<PathBuf> {
    let path = std::env::var_os("SHAPEMORPH_CHROMIUM")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("/usr/bin/chromium"));
    if path.is_file() {
        return Some(path);
    }
    let required = std::env::var("SHAPEMORPH_REQUIRE_BROWSER").is_ok_and(|v| v == "1");
    assert!(
        !required,
        "SHAPEMORPH_REQUIRE_BROWSER=1 but {} is missing (apt-get install chromium)",
        path.display()
    );
    eprintln!(
        "SKIP browser test: {} not found (install Debian's chromium, or set SHAPEMORPH_CHROMIUM)",
        path.display()
    );
    None
}

/// One headless Chromium driven over the DevTools pipe, attached to one page.
struct Browser {
    child: Child,
    to_browser: std::io::PipeWriter,
    from_browser: Receiver<Value>,
    next_id: u64,
    session: Option<String>,
    /// Every event received so far.
    events: Vec<Value>,
    /// Its profile folder, removed on drop.
    _profile: tempfile::TempDir,
}

impl Browser {
    /// Starts Chromium and attaches to a fresh blank page of 1400 × 1000 CSS px at scale 1.
    fn start(binary: &Path) -> Browser {
        let profile = tempfile::tempdir().expect("a profile folder");
        let (commands_read, commands_write) = std::io::pipe().expect("pipe");
        let (replies_read, replies_write) = std::io::pipe().expect("pipe");
        let (cr, rw) = (
            std::os::fd::AsRawFd::as_raw_fd(&commands_read),
            std::os::fd::AsRawFd::as_raw_fd(&replies_write),
        );
        let mut command = Command::new(binary);
        command
            .args([
                "--headless",
                "--no-sandbox",
                "--disable-gpu",
                "--disable-quic",
                "--no-first-run",
                "--disable-background-networking",
                "--disable-component-update",
                "--disable-sync",
                "--disable-extensions",
                "--hide-scrollbars",
                "--force-device-scale-factor=1",
                "--window-size=1400,1000",
                "--remote-debugging-pipe",
            ])
            .arg(format!("--user-data-dir={}", profile.path().display()))
            .arg("about:blank")
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::null());
        // SAFETY: between fork and exec only async-signal-safe calls (fcntl, dup2, close) on
        // descriptors this process owns: the pipe ends become descriptors 3 and 4, as
        // --remote-debugging-pipe expects (first moved above 10 so neither clobbers the other).
        #[allow(unsafe_code)]
        unsafe {
            command.pre_exec(move || {
                let high_cr = libc::fcntl(cr, libc::F_DUPFD, 10);
                let high_rw = libc::fcntl(rw, libc::F_DUPFD, 10);
                if high_cr < 0
                    || high_rw < 0
                    || libc::dup2(high_cr, 3) < 0
                    || libc::dup2(high_rw, 4) < 0
                {
                    return Err(std::io::Error::last_os_error());
                }
                libc::close(high_cr);
                libc::close(high_rw);
                Ok(())
            });
        }
        let child = command.spawn().expect("start chromium");
        drop(commands_read);
        drop(replies_write);
        let (tx, rx) = channel();
        std::thread::spawn(move || {
            let mut reader = std::io::BufReader::new(replies_read);
            let mut buf = Vec::new();
            loop {
                buf.clear();
                match std::io::BufRead::read_until(&mut reader, 0, &mut buf) {
                    Ok(0) | Err(_) => return,
                    Ok(_) => {
                        if buf.last() == Some(&0) {
                            buf.pop();
                        }
                        if let Ok(v) = serde_json::from_slice::<Value>(&buf)
                            && tx.send(v).is_err()
                        {
                            return;
                        }
                    }
                }
            }
        });
        let mut browser = Browser {
            child,
            to_browser: commands_write,
            from_browser: rx,
            next_id: 0,
            session: None,
            events: Vec::new(),
            _profile: profile,
        };
        let target = browser.call("Target.createTarget", json!({ "url": "about:blank" }));
        let target_id = target["targetId"].as_str().expect("a target").to_owned();
        let attached = browser.call(
            "Target.attachToTarget",
            json!({ "targetId": target_id, "flatten": true }),
        );
        browser.session = Some(attached["sessionId"].as_str().expect("a session").into());
        for domain in ["Network", "Runtime", "Log", "Page"] {
            browser.call(&format!("{domain}.enable"), json!({}));
        }
        browser.call(
            "Emulation.setDeviceMetricsOverride",
            json!({ "width": 1400, "height": 1000, "deviceScaleFactor": 1, "mobile": false }),
        );
        browser
    }

    /// Sends one command (to the page once attached) and waits for its reply's result.
    fn call(&mut self, method: &str, params: Value) -> Value {
        self.next_id += 1;
        let id = self.next_id;
        let mut message = json!({ "id": id, "method": method, "params": params });
        if let Some(s) = &self.session {
            message["sessionId"] = json!(s);
        }
        let mut bytes = serde_json::to_vec(&message).expect("json");
        bytes.push(0);
        self.to_browser
            .write_all(&bytes)
            .expect("write to chromium");
        let deadline = Instant::now() + REPLY;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            let reply = self
                .from_browser
                .recv_timeout(left)
                .unwrap_or_else(|e| panic!("no reply to {method}: {e}"));
            if reply["id"].as_u64() == Some(id) {
                assert!(reply.get("error").is_none(), "{method}: {reply}");
                return reply["result"].clone();
            }
            self.events.push(reply);
        }
    }

    /// Waits for an event named `method` that has not been seen yet (by count).
    fn wait_event(&mut self, method: &str, seen: usize) {
        let deadline = Instant::now() + REPLY;
        while self.events.iter().filter(|e| e["method"] == method).count() <= seen {
            let left = deadline.saturating_duration_since(Instant::now());
            let event = self
                .from_browser
                .recv_timeout(left)
                .unwrap_or_else(|e| panic!("no {method}: {e}"));
            self.events.push(event);
        }
    }

    /// The value of a JavaScript expression (awaited when it is a promise).
    fn eval(&mut self, expression: &str) -> Value {
        let r = self.call(
            "Runtime.evaluate",
            json!({ "expression": expression, "awaitPromise": true, "returnByValue": true }),
        );
        assert!(
            r.get("exceptionDetails").is_none(),
            "{expression}: {}",
            r["exceptionDetails"]
        );
        r["result"]["value"].clone()
    }

    /// Opens `url` and waits for its load event and two painted animation frames.
    fn open(&mut self, url: &str) {
        let seen = self
            .events
            .iter()
            .filter(|e| e["method"] == "Page.loadEventFired")
            .count();
        self.call("Page.navigate", json!({ "url": url }));
        self.wait_event("Page.loadEventFired", seen);
        self.settle();
    }

    /// Waits for two animation frames (the page has drawn what it was told to).
    fn settle(&mut self) {
        self.eval("new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))");
    }

    /// A key pressed and released, as the keyboard sends it.
    fn key(&mut self, key: &str, code: &str, key_code: u32) {
        for kind in ["keyDown", "keyUp"] {
            let mut params = json!({ "type": kind, "key": key, "code": code,
                "windowsVirtualKeyCode": key_code, "nativeVirtualKeyCode": key_code });
            if key == " " && kind == "keyDown" {
                params["text"] = json!(" ");
            }
            self.call("Input.dispatchKeyEvent", params);
        }
        self.settle();
    }

    /// The page's slider step.
    fn step(&mut self) -> u64 {
        self.eval("window.morphViewer.step")
            .as_u64()
            .expect("a step")
    }

    /// A screenshot of the `index`-th canvas, decoded.
    fn canvas_shot(&mut self, index: usize) -> Pixmap {
        let rect = self.eval(&format!(
            "(() => {{ const r = document.querySelectorAll('canvas')[{index}]\
             .getBoundingClientRect(); return [r.x + scrollX, r.y + scrollY, r.width, r.height]; }})()"
        ));
        let r: Vec<f64> = rect
            .as_array()
            .expect("a rectangle")
            .iter()
            .map(|v| v.as_f64().expect("a number"))
            .collect();
        self.shot([r[0], r[1], r[2], r[3]])
    }

    /// A screenshot of the page region `[x, y, width, height]` (CSS px at scale 1), decoded.
    fn shot(&mut self, [x, y, width, height]: [f64; 4]) -> Pixmap {
        let r = self.call(
            "Page.captureScreenshot",
            json!({ "format": "png", "captureBeyondViewport": true,
                "clip": { "x": x, "y": y, "width": width, "height": height, "scale": 1 } }),
        );
        let png = base64(r["data"].as_str().expect("image data"));
        Pixmap::decode_png(&png).expect("a PNG screenshot")
    }

    /// Fails on any request but `url` itself and on any error the page logged.
    fn assert_clean(&mut self, url: &str) {
        self.settle();
        let bare = url.split('#').next().unwrap_or(url);
        let mut requests = 0;
        for e in &self.events {
            let params = &e["params"];
            match e["method"].as_str().unwrap_or("") {
                "Network.requestWillBeSent" => {
                    let asked = params["request"]["url"].as_str().unwrap_or("");
                    let asked = asked.split('#').next().unwrap_or(asked);
                    assert_eq!(asked, bare, "the page asked for something else");
                    requests += 1;
                }
                "Runtime.consoleAPICalled" => {
                    assert_ne!(params["type"], "error", "console error: {params}");
                    assert_ne!(params["type"], "assert", "console assert: {params}");
                }
                "Runtime.exceptionThrown" => panic!("exception: {params}"),
                "Log.entryAdded" => {
                    assert_ne!(params["entry"]["level"], "error", "logged: {params}")
                }
                _ => {}
            }
        }
        assert!(requests >= 1, "the page itself was requested");
    }
}

impl Drop for Browser {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Standard base64 (with padding) decoded.
fn base64(text: &str) -> Vec<u8> {
    let value = |c: u8| match c {
        b'A'..=b'Z' => Some(c - b'A'),
        b'a'..=b'z' => Some(c - b'a' + 26),
        b'0'..=b'9' => Some(c - b'0' + 52),
        b'+' => Some(62),
        b'/' => Some(63),
        _ => None,
    };
    let digits: Vec<u8> = text.bytes().filter_map(value).collect();
    let mut out = Vec::with_capacity(digits.len() * 3 / 4);
    for chunk in digits.chunks(4) {
        let n = chunk
            .iter()
            .enumerate()
            .fold(0u32, |n, (i, &d)| n | (u32::from(d) << (18 - 6 * i)));
        let bytes = [(n >> 16) as u8, (n >> 8) as u8, n as u8];
        out.extend_from_slice(&bytes[..chunk.len().saturating_sub(1)]);
    }
    out
}

/// The share of pixels of `a` within [`LEVELS`] of `b` on every channel (same size asserted).
fn agreement(a: &Pixmap, b: &Pixmap) -> f64 {
    assert_eq!((a.width(), a.height()), (b.width(), b.height()), "sizes");
    let close = a
        .pixels()
        .iter()
        .zip(b.pixels())
        .filter(|(p, q)| {
            let (p, q) = (p.demultiply(), q.demultiply());
            [
                (p.red(), q.red()),
                (p.green(), q.green()),
                (p.blue(), q.blue()),
            ]
            .iter()
            .all(|&(x, y)| x.abs_diff(y) <= LEVELS)
        })
        .count();
    let share = close as f64 / a.pixels().len() as f64;
    eprintln!("agreement {share:.4}");
    share
}

/// How many pixels differ from the top-left one (the background).
fn inked(p: &Pixmap) -> usize {
    let bg = p.pixels()[0];
    p.pixels().iter().filter(|&&c| c != bg).count()
}

/// Runs morph, requiring success.
fn run(cwd: &Path, args: &[&str]) {
    let out = morph(cwd, args);
    assert!(
        out.status.success(),
        "morph {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The file URL of `path`.
fn url(path: &Path) -> String {
    format!(
        "file://{}",
        path.canonicalize().expect("an absolute path").display()
    )
}

/// Saves `image` to `docs/<name>` when `SHAPEMORPH_VIEWER_SHOTS` names the docs folder.
fn keep_shot(image: &Pixmap, name: &str) {
    if let Some(dir) = std::env::var_os("SHAPEMORPH_VIEWER_SHOTS") {
        let path = Path::new(&dir).join(name);
        image.save_png(&path).expect("save a screenshot");
        eprintln!("saved {}", path.display());
    }
}

/// The region of the whole viewer (controls, panels, plot), for a picture of it.
fn viewer_region(browser: &mut Browser) -> [f64; 4] {
    let r = browser.eval(
        "(() => { let w = 0, h = 0; \
         for (const id of ['title', 'controls', 'panels']) \
         for (const c of document.getElementById(id).children) { \
         const r = c.getBoundingClientRect(); w = Math.max(w, r.right); h = Math.max(h, r.bottom); } \
         return [0, 0, w + 12, h + 12]; })()",
    );
    let v: Vec<f64> = r
        .as_array()
        .expect("a region")
        .iter()
        .map(|v| v.as_f64().expect("a number"))
        .collect();
    [v[0], v[1], v[2], v[3]]
}

#[test]
fn simulate_viewer_matches_the_png_frames_and_plays() {
    let Some(binary) = chromium() else { return };
    let started = Instant::now();
    let dir = fresh_dir("browser-simulate");
    run(
        &dir,
        &[
            "simulate",
            "--example",
            "bar-bend-180",
            "--frames",
            "24",
            "--size",
            "400x300",
            "--format",
            "png,html",
            "--out",
            "run",
            "--quiet",
        ],
    );
    let page = dir.join("run/morph.html");
    let address = url(&page);
    let mut browser = Browser::start(&binary);
    browser.open(&format!("{address}#frame=0"));
    // energy curves: the total and the plane's four terms at least, and the marker
    let curves = browser.eval("document.querySelectorAll('#energy path.curve').length");
    assert!(curves.as_u64().expect("a count") >= 5, "{curves}");
    let marker_at =
        |b: &mut Browser| b.eval("document.getElementById('marker').getAttribute('x1')");
    let marker0 = marker_at(&mut browser);

    // the slider: frame 12, compared with frames/frame_00012.png
    browser.eval(
        "(() => { const s = document.getElementById('time'); s.value = '12'; \
         s.dispatchEvent(new Event('input', { bubbles: true })); })()",
    );
    browser.settle();
    assert_eq!(browser.step(), 12);
    assert_ne!(
        marker_at(&mut browser),
        marker0,
        "the marker moves with the frame"
    );
    let shot = browser.canvas_shot(0);
    let png = Pixmap::load_png(dir.join("run/frames/frame_00012.png")).expect("frame 12");
    let share = agreement(&shot, &png);
    assert!(
        share >= SHARE,
        "frame 12: {share:.4} of pixels within {LEVELS}"
    );
    // another frame's PNG does not match as well: the test tells frames apart
    let other = Pixmap::load_png(dir.join("run/frames/frame_00000.png")).expect("frame 0");
    assert!(agreement(&shot, &other) < share);

    // the keyboard: → steps one frame, compared with its PNG; ← steps back
    browser.key("ArrowRight", "ArrowRight", 39);
    assert_eq!(browser.step(), 13);
    let shot = browser.canvas_shot(0);
    let png = Pixmap::load_png(dir.join("run/frames/frame_00013.png")).expect("frame 13");
    let share = agreement(&shot, &png);
    assert!(share >= SHARE, "frame 13: {share:.4}");
    browser.key("ArrowLeft", "ArrowLeft", 37);
    assert_eq!(browser.step(), 12);

    // the play button plays (frames advance) and pauses; space does the same
    browser.eval("document.getElementById('play').click()");
    browser.eval("new Promise(r => setTimeout(r, 300))");
    assert_eq!(browser.eval("window.morphViewer.playing"), json!(true));
    browser.eval("document.getElementById('play').click()");
    let paused = browser.step();
    assert_ne!(paused, 12, "playing moved on");
    browser.eval("new Promise(r => setTimeout(r, 200))");
    assert_eq!(browser.step(), paused, "paused stays");
    browser.key(" ", "Space", 32);
    assert_eq!(browser.eval("window.morphViewer.playing"), json!(true));
    browser.key(" ", "Space", 32);
    assert_eq!(browser.eval("window.morphViewer.playing"), json!(false));

    // the wireframe toggle changes the drawing; on again, it matches the PNG again
    browser.eval("window.morphViewer.show(12)");
    browser.eval("document.getElementById('wireframe').click()");
    browser.settle();
    let bare = browser.canvas_shot(0);
    let png = Pixmap::load_png(dir.join("run/frames/frame_00012.png")).expect("frame 12");
    assert!(agreement(&bare, &png) < SHARE, "no wireframe differs");
    browser.eval("document.getElementById('wireframe').click()");
    browser.settle();
    assert!(agreement(&browser.canvas_shot(0), &png) >= SHARE);

    let region = viewer_region(&mut browser);
    let picture = browser.shot(region);
    keep_shot(&picture, "viewer-simulate.png");
    browser.assert_clean(&address);
    drop(browser);
    eprintln!(
        "browser simulate test: {:.2} s",
        started.elapsed().as_secs_f64()
    );
    remove_dir(&dir);
}

#[test]
fn compare_viewer_shows_every_method_on_one_slider() {
    let Some(binary) = chromium() else { return };
    let started = Instant::now();
    let dir = fresh_dir("browser-compare");
    // Cells the size of a frame, and as many columns as frames: cell c of row r in
    // compare.png is frame c of method r, drawn in the same shared view as the page.
    run(
        &dir,
        &[
            "compare",
            "--example",
            "bar-bend-90",
            "--frames",
            "5",
            "--strip-frames",
            "5",
            "--size",
            "160x160",
            "--strip-height",
            "160",
            "--format",
            "png,html",
            "--out",
            "cmp",
            "--quiet",
        ],
    );
    let figure = Pixmap::load_png(dir.join("cmp/compare.png")).expect("compare.png");
    let address = url(&dir.join("cmp/compare.html"));
    let mut browser = Browser::start(&binary);
    browser.open(&format!("{address}#frame=3"));
    assert_eq!(browser.step(), 3);
    let methods = 4;
    assert_eq!(
        browser.eval("document.querySelectorAll('canvas').length"),
        json!(methods)
    );
    let (cell, gap) = (160u32, shapemorph::render::scene::STRIP_GAP);
    let band = figure.width() - (5 * (cell + gap) - gap);
    for row in 0..methods {
        let x = band + 3 * (cell + gap);
        let y = row as u32 * (cell + gap);
        let want = figure
            .clone_rect(
                tiny_skia::IntRect::from_xywh(x as i32, y as i32, cell, cell).expect("rect"),
            )
            .expect("a cell");
        let shot = browser.canvas_shot(row);
        let share = agreement(&shot, &want);
        assert!(share >= SHARE, "method {row} at frame 3: {share:.4}");
    }
    // the slider moves every panel: at step 1 no panel matches its frame-3 cell as well
    browser.eval(
        "(() => { const s = document.getElementById('time'); s.value = '1'; \
         s.dispatchEvent(new Event('input', { bubbles: true })); })()",
    );
    browser.settle();
    for row in 0..methods {
        let x = band + 3 * (cell + gap);
        let want = figure
            .clone_rect(
                tiny_skia::IntRect::from_xywh(
                    x as i32,
                    (row as u32 * (cell + gap)) as i32,
                    cell,
                    cell,
                )
                .expect("rect"),
            )
            .expect("a cell");
        let x1 = band + (cell + gap);
        let at1 = figure
            .clone_rect(
                tiny_skia::IntRect::from_xywh(
                    x1 as i32,
                    (row as u32 * (cell + gap)) as i32,
                    cell,
                    cell,
                )
                .expect("rect"),
            )
            .expect("a cell");
        let shot = browser.canvas_shot(row);
        assert!(agreement(&shot, &at1) >= SHARE, "method {row} at frame 1");
        assert!(agreement(&shot, &want) < agreement(&shot, &at1));
    }
    browser.eval("window.morphViewer.show(2)");
    let region = viewer_region(&mut browser);
    let picture = browser.shot(region);
    keep_shot(&picture, "viewer-compare.png");
    browser.assert_clean(&address);
    drop(browser);
    eprintln!(
        "browser compare test: {:.2} s",
        started.elapsed().as_secs_f64()
    );
    remove_dir(&dir);
}

#[test]
fn space_viewer_draws_projected_faces_like_the_pngs() {
    let Some(binary) = chromium() else { return };
    let started = Instant::now();
    let dir = fresh_dir("browser-space");
    run(
        &dir,
        &[
            "interpolate",
            "--example",
            "tube-bend-90",
            "--frames",
            "6",
            "--size",
            "320x240",
            "--format",
            "png,html",
            "--out",
            "run",
            "--quiet",
        ],
    );
    let address = url(&dir.join("run/morph.html"));
    let mut browser = Browser::start(&binary);
    browser.open(&format!("{address}#frame=4"));
    assert_eq!(browser.step(), 4);
    let shot = browser.canvas_shot(0);
    assert!(inked(&shot) > 2000, "the faces are drawn");
    let png = Pixmap::load_png(dir.join("run/frames/frame_00004.png")).expect("frame 4");
    // Faces are filled one by one here, so anti-aliased seams may differ more than in 2D: a
    // looser bound.
    let share = agreement(&shot, &png);
    assert!(
        share >= 0.98,
        "3D frame 4: {share:.4} of pixels within {LEVELS}"
    );
    browser.assert_clean(&address);
    drop(browser);
    eprintln!("browser 3D test: {:.2} s", started.elapsed().as_secs_f64());
    remove_dir(&dir);
}

#[test]
fn coloured_parts_are_drawn_like_the_pngs() {
    let Some(binary) = chromium() else { return };
    let dir = fresh_dir("browser-colours");
    // The bent bar in two colour groups by the source's x: red → blue and green → half
    // transparent yellow.
    let pair = shapemorph::input::builtin::example("bar-bend-90").expect("built in");
    let colour = |r, g, b, a| shapemorph::Colour { r, g, b, a };
    let colours = pair
        .triangles()
        .iter()
        .map(|t| {
            if pair.source()[t[0]].x < 0.0 {
                [colour(230, 30, 40, 255), colour(20, 60, 220, 255)]
            } else {
                [colour(20, 170, 60, 255), colour(250, 210, 20, 128)]
            }
        })
        .collect();
    let pair = pair.with_colours(Some(colours)).expect("one per triangle");
    std::fs::write(dir.join("pair.json"), pair.to_json()).expect("write");
    for (input, out) in [("pair.json", "run"), ("plain.json", "plain")] {
        if input == "plain.json" {
            let plain = pair.clone().with_colours(None).expect("no colours");
            std::fs::write(dir.join(input), plain.to_json()).expect("write");
        }
        run(
            &dir,
            &[
                "interpolate",
                "--input",
                input,
                "--frames",
                "5",
                "--size",
                "400x300",
                "--format",
                "png,html",
                "--out",
                out,
                "--quiet",
            ],
        );
    }
    let address = url(&dir.join("run/morph.html"));
    let mut browser = Browser::start(&binary);
    browser.open(&format!("{address}#frame=1"));
    for frame in [1, 3] {
        browser.eval(&format!(
            "(() => {{ const s = document.getElementById('time'); s.value = '{frame}'; \
             s.dispatchEvent(new Event('input', {{ bubbles: true }})); }})()"
        ));
        browser.settle();
        assert_eq!(browser.step(), frame);
        let shot = browser.canvas_shot(0);
        let name = format!("frames/frame_{frame:05}.png");
        let png = Pixmap::load_png(dir.join("run").join(&name)).expect("PNG");
        let share = agreement(&shot, &png);
        assert!(
            share >= SHARE,
            "frame {frame}: {share:.4} of pixels within {LEVELS}"
        );
        // The same frame without colours differs: the page draws the colours.
        let plain = Pixmap::load_png(dir.join("plain").join(&name)).expect("PNG");
        assert!(agreement(&shot, &plain) < 0.9);
    }
    browser.assert_clean(&address);
    drop(browser);
    remove_dir(&dir);
}

/// The embedded data of a page the binary wrote.
fn page_data(path: &Path) -> Value {
    let page = std::fs::read_to_string(path).expect("a page");
    let start = page.find("id=\"data\">").expect("the data script") + "id=\"data\">".len();
    let end = start + page[start..].find("</script>").expect("its end");
    serde_json::from_str(&page[start..end]).expect("JSON data")
}

#[test]
fn html_format_writes_the_pages_deterministically_without_a_browser() {
    let dir = fresh_dir("browser-formats");
    let sim = [
        "simulate",
        "--example",
        "bar-bend-90",
        "--frames",
        "6",
        "--size",
        "120x90",
        "--format",
        "html",
        "--quiet",
        "--out",
    ];
    run(&dir, &[&sim[..], &["a"]].concat());
    run(&dir, &[&sim[..], &["b"]].concat());
    assert_eq!(
        common::files_under(&dir.join("a")),
        ["energy.csv", "morph.html", "trajectory.json"]
    );
    let a = std::fs::read(dir.join("a/morph.html")).expect("a");
    assert_eq!(
        a,
        std::fs::read(dir.join("b/morph.html")).expect("b"),
        "same run, same bytes"
    );
    // the energy curves hold the log's rows (energy.csv, read independently)
    let data = page_data(&dir.join("a/morph.html"));
    let csv = std::fs::read_to_string(dir.join("a/energy.csv")).expect("csv");
    let rows: Vec<Vec<f64>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().expect("a number")).collect())
        .collect();
    let energy = &data["panels"][0]["energy"];
    let iterations = energy["iterations"].as_array().expect("iterations");
    assert_eq!(iterations.len(), rows.len());
    for (k, row) in rows.iter().enumerate() {
        assert_eq!(iterations[k].as_f64(), Some(row[0]));
        let total = energy["series"][0]["values"][k]
            .as_f64()
            .unwrap_or(f64::NAN);
        assert!((total - row[1]).abs() <= 1e-3 * row[1].abs(), "row {k}");
    }
    // morph render of that run: the energies come from the frames
    run(
        &dir,
        &[
            "render",
            "a/trajectory.json",
            "--out",
            "r",
            "--size",
            "120x90",
            "--format",
            "html",
            "--quiet",
        ],
    );
    let rendered = page_data(&dir.join("r/morph.html"));
    assert_eq!(rendered["panels"][0]["frames"], data["panels"][0]["frames"]);
    assert!(rendered["panels"][0]["energy"]["series"][0]["values"].is_array());
    // compare with html only: compare.html and legend.txt, one panel per method
    run(
        &dir,
        &[
            "compare",
            "--example",
            "bar-bend-90",
            "--frames",
            "4",
            "--methods",
            "linear,polar",
            "--size",
            "100x80",
            "--format",
            "html",
            "--out",
            "c",
            "--quiet",
        ],
    );
    assert_eq!(
        common::files_under(&dir.join("c")),
        ["compare.html", "legend.txt"]
    );
    let compared = page_data(&dir.join("c/compare.html"));
    let labels: Vec<&str> = compared["panels"]
        .as_array()
        .expect("panels")
        .iter()
        .map(|p| p["label"].as_str().expect("a label"))
        .collect();
    assert_eq!(labels, ["linear", "polar"]);
    remove_dir(&dir);
}
