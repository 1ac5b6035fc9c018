//! Helpers shared by the integration tests: geometry and the conventions §4 energy written out
//! again from the formulas (independently of `src/`), and temp folders / process runs for the
//! CLI tests.
//!
//! Each test binary uses only some of these.
#![allow(dead_code)]

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use glam::DVec2;

/// Signed area of triangle `t` of `v`, positive when counter-clockwise.
pub fn area(v: &[DVec2], t: [usize; 3]) -> f64 {
    let (a, b, c) = (v[t[0]], v[t[1]], v[t[2]]);
    0.5 * ((b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x))
}

/// The mean of the points.
pub fn mean(v: &[DVec2]) -> DVec2 {
    v.iter().fold(DVec2::ZERO, |s, p| s + *p) / v.len() as f64
}

/// RMS distance of the points from their mean: conventions §4's scale s.
pub fn rms_radius(v: &[DVec2]) -> f64 {
    let c = mean(v);
    (v.iter().map(|p| (*p - c).length_squared()).sum::<f64>() / v.len() as f64).sqrt()
}

/// Plain RMS distance between corresponding points.
pub fn rms_distance(a: &[DVec2], b: &[DVec2]) -> f64 {
    assert_eq!(a.len(), b.len());
    (a.iter()
        .zip(b)
        .map(|(p, q)| (*p - *q).length_squared())
        .sum::<f64>()
        / a.len() as f64)
        .sqrt()
}

/// The points divided by `target`'s RMS radius about `target`'s mean (conventions §4).
pub fn normalise(points: &[DVec2], target: &[DVec2]) -> Vec<DVec2> {
    let (c, s) = (mean(target), rms_radius(target));
    points.iter().map(|p| (*p - c) / s).collect()
}

/// The Procrustes distance of `x` from `q` in conventions §4's normalised units (divided by the RMS
/// radius of `q`), from the library's `procrustes_distance` on points normalised here.
pub fn procrustes_normalised(x: &[DVec2], q: &[DVec2]) -> f64 {
    shapemorph::math::procrustes::procrustes_distance(&normalise(x, q), &normalise(q, q))
}

/// min over triangles of a_k(frame) / a_k(source): negative when a triangle flipped.
pub fn min_ratio(source: &[DVec2], frame: &[DVec2], triangles: &[[usize; 3]]) -> f64 {
    triangles
        .iter()
        .map(|&t| area(frame, t) / area(source, t))
        .fold(f64::INFINITY, f64::min)
}

/// The unique undirected edges of the triangles.
pub fn edges(triangles: &[[usize; 3]]) -> Vec<[usize; 2]> {
    let set: BTreeSet<[usize; 2]> = triangles
        .iter()
        .flat_map(|t| [[t[0], t[1]], [t[1], t[2]], [t[2], t[0]]])
        .map(|[a, b]| [a.min(b), a.max(b)])
        .collect();
    set.into_iter().collect()
}

/// conventions §4's weighted terms (shape, edge, area, centroid) at normalised `x` for normalised
/// target `q`, written straight from the formulas. Returns [total, shape, edge, area, centroid].
pub fn spec_energy(x: &[DVec2], q: &[DVec2], triangles: &[[usize; 3]], w: [f64; 4]) -> [f64; 5] {
    let n = x.len() as f64;
    let (cx, cq) = (mean(x), mean(q));
    // shape: A = (Σ x̃ q̃ᵀ) M⁻¹, E = ‖AᵀA − I‖²_F. Matrices as [[row0], [row1]].
    let mut xq = [[0.0; 2]; 2];
    let mut m = [[0.0; 2]; 2];
    for (xi, qi) in x.iter().zip(q) {
        let (a, b) = (*xi - cx, *qi - cq);
        let (a, b) = ([a.x, a.y], [b.x, b.y]);
        for r in 0..2 {
            for c in 0..2 {
                xq[r][c] += a[r] * b[c];
                m[r][c] += b[r] * b[c];
            }
        }
    }
    let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    let minv = [
        [m[1][1] / det, -m[0][1] / det],
        [-m[1][0] / det, m[0][0] / det],
    ];
    let mut a = [[0.0; 2]; 2];
    for r in 0..2 {
        for c in 0..2 {
            a[r][c] = (0..2).map(|k| xq[r][k] * minv[k][c]).sum();
        }
    }
    let mut shape = 0.0;
    for r in 0..2 {
        for c in 0..2 {
            let ata: f64 = (0..2).map(|k| a[k][r] * a[k][c]).sum();
            let id = if r == c { 1.0 } else { 0.0 };
            shape += (ata - id) * (ata - id);
        }
    }
    // edge: mean over unique edges of ((‖x_a − x_b‖ − ℓ) / ℓ)².
    let es = edges(triangles);
    let edge = es
        .iter()
        .map(|&[i, j]| {
            let l = (q[i] - q[j]).length();
            ((x[i] - x[j]).length() - l) / l
        })
        .map(|r| r * r)
        .sum::<f64>()
        / es.len() as f64;
    // area: mean over triangles of ((a(X) − a(Q)) / a(Q))², triangles oriented positively on Q
    // (re-orienting negates both areas, which leaves the ratio unchanged).
    let area_term = triangles
        .iter()
        .map(|&t| {
            let (ax, aq) = (area(x, t), area(q, t));
            let (ax, aq) = if aq < 0.0 { (-ax, -aq) } else { (ax, aq) };
            (ax - aq) / aq
        })
        .map(|r| r * r)
        .sum::<f64>()
        / triangles.len() as f64;
    // centroid: mean over vertices of (‖x_i − mean X‖ − ‖q̃_i‖)².
    let centroid = x
        .iter()
        .zip(q)
        .map(|(xi, qi)| (*xi - cx).length() - (*qi - cq).length())
        .map(|r| r * r)
        .sum::<f64>()
        / n;
    let terms = [w[0] * shape, w[1] * edge, w[2] * area_term, w[3] * centroid];
    [terms.iter().sum(), terms[0], terms[1], terms[2], terms[3]]
}

/// |a − b| ≤ tol · max(1, |a|, |b|).
pub fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * 1f64.max(a.abs()).max(b.abs())
}

/// A fresh, empty folder for one test under cargo's temp dir for integration tests (removed
/// first if an earlier run left it).
pub fn fresh_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("shapemorph-tests")
        .join(name);
    if dir.exists() {
        std::fs::remove_dir_all(&dir).expect("remove an old test folder");
    }
    std::fs::create_dir_all(&dir).expect("create the test folder");
    dir
}

/// Removes a test folder at the end of a passing test.
pub fn remove_dir(dir: &Path) {
    std::fs::remove_dir_all(dir).expect("remove the test folder");
}

/// Runs the `morph` binary with `args` in `cwd` (so any default `out/` would land there).
pub fn morph<S: AsRef<std::ffi::OsStr>>(cwd: &Path, args: &[S]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_morph"))
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("run morph")
}

/// The lock file every run keeps in its output folder (not one of the run's files).
pub const LOCK: &str = ".morph.lock";

/// Every file (not folder) under `dir`, as paths relative to it, sorted; run folders' lock
/// files ([`LOCK`]) are left out.
pub fn files_under(dir: &Path) -> Vec<String> {
    fn walk(root: &Path, dir: &Path, out: &mut Vec<String>) {
        for entry in std::fs::read_dir(dir).expect("read a folder") {
            let path = entry.expect("a folder entry").path();
            if path.file_name().is_some_and(|n| n == LOCK) {
                continue;
            }
            if path.is_dir() {
                walk(root, &path, out);
            } else {
                let rel = path.strip_prefix(root).expect("under the root");
                out.push(rel.to_string_lossy().replace('\\', "/"));
            }
        }
    }
    let mut out = Vec::new();
    walk(dir, dir, &mut out);
    out.sort();
    out
}

/// Every entry (file or folder) under `dir` whose name starts with '.', but the lock files.
pub fn hidden_entries(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_owned()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).expect("read a folder") {
            let entry = entry.expect("a folder entry");
            let name = entry.file_name().to_string_lossy().into_owned();
            if name.starts_with('.') && name != LOCK {
                out.push(entry.path());
            }
            if entry.path().is_dir() {
                stack.push(entry.path());
            }
        }
    }
    out
}

/// The frames of a GIF as a viewer shows them: each frame's rectangle drawn at its offset onto
/// the screen left by the previous one (transparent pixels keep what was there; disposal
/// `Background` clears the rectangle afterwards, `Previous` restores it), as RGBA screens of
/// the logical size; with the screen size. Checks that the GIF loops forever.
pub fn gif_screens(bytes: &[u8]) -> ((u16, u16), Vec<Vec<u8>>) {
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::RGBA);
    let mut decoder = options.read_info(bytes).expect("a GIF header");
    let (w, h) = (decoder.width(), decoder.height());
    let mut screen = vec![0u8; 4 * usize::from(w) * usize::from(h)];
    let mut shown = Vec::new();
    while let Some(f) = decoder.read_next_frame().expect("a GIF frame") {
        let before = screen.clone();
        let (left, top) = (usize::from(f.left), usize::from(f.top));
        let (fw, fh) = (usize::from(f.width), usize::from(f.height));
        assert!(
            left + fw <= usize::from(w) && top + fh <= usize::from(h),
            "frame inside"
        );
        for y in 0..fh {
            for x in 0..fw {
                let s = 4 * (y * fw + x);
                if f.buffer[s + 3] == 0 {
                    continue;
                }
                let d = 4 * ((top + y) * usize::from(w) + left + x);
                screen[d..d + 4].copy_from_slice(&f.buffer[s..s + 4]);
            }
        }
        shown.push(screen.clone());
        match f.dispose {
            gif::DisposalMethod::Background => {
                for y in 0..fh {
                    let d = 4 * ((top + y) * usize::from(w) + left);
                    screen[d..d + 4 * fw].fill(0);
                }
            }
            gif::DisposalMethod::Previous => screen = before,
            _ => {}
        }
    }
    assert_eq!(decoder.repeat(), gif::Repeat::Infinite, "the GIF loops");
    ((w, h), shown)
}

/// The closed rings (y up) as one tiny-skia path in SVG's orientation (y down): each ring a
/// subpath; `None` when there is nothing to draw.
pub fn rings_path<'a>(rings: impl IntoIterator<Item = &'a [DVec2]>) -> Option<tiny_skia::Path> {
    let mut pb = tiny_skia::PathBuilder::new();
    for ring in rings {
        for (i, p) in ring.iter().enumerate() {
            let (x, y) = (p.x as f32, -p.y as f32);
            if i == 0 {
                pb.move_to(x, y);
            } else {
                pb.line_to(x, y);
            }
        }
        pb.close();
    }
    pb.finish()
}
