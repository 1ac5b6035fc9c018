//! An OBJ mesh twisted about its longest bounding-box axis, linearly from 0 at one end to
//! DEGREES at the other, written with the same faces (every line but the `v` lines is copied):
//! `cargo run --release --example twist_obj -- IN.obj DEGREES OUT.obj`. With the original as
//! source and the twist as target, `morph simulate --source IN.obj --target OUT.obj` morphs a
//! real mesh through a known deformation.

use std::fmt::Write as _;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [input, degrees, output] = args.as_slice() else {
        return Err("usage: twist_obj IN.obj DEGREES OUT.obj".into());
    };
    let degrees: f64 = degrees.parse()?;
    let text = std::fs::read_to_string(input)?;
    let parse = |line: &str| -> Option<[f64; 3]> {
        let mut it = line.strip_prefix("v ")?.split_whitespace();
        let mut p = [0.0; 3];
        for c in &mut p {
            *c = it.next()?.parse().ok()?;
        }
        Some(p)
    };
    let points: Vec<[f64; 3]> = text.lines().filter_map(parse).collect();
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for p in &points {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let axis = (0..3)
        .max_by(|&a, &b| (hi[a] - lo[a]).total_cmp(&(hi[b] - lo[b])))
        .ok_or("no vertices")?;
    let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
    let centre = [0.5 * (lo[u] + hi[u]), 0.5 * (lo[v] + hi[v])];
    let mut out = String::new();
    for line in text.lines() {
        match parse(line) {
            Some(p) => {
                let t = (p[axis] - lo[axis]) / (hi[axis] - lo[axis]);
                let (s, c) = (t * degrees.to_radians()).sin_cos();
                let (a, b) = (p[u] - centre[0], p[v] - centre[1]);
                let mut q = p;
                q[u] = centre[0] + c * a - s * b;
                q[v] = centre[1] + s * a + c * b;
                writeln!(out, "v {} {} {}", q[0], q[1], q[2])?;
            }
            None => writeln!(out, "{line}")?,
        }
    }
    std::fs::write(output, out)?;
    Ok(())
}
