//! The built-in disk twisted by any angle at the rim (`disk-twist` is 90°), written as a pair
//! file: `cargo run --release --example twist_disk -- DEGREES OUT.json`.

use glam::DVec2;
use shapemorph::Pair;
use shapemorph::input::builtin::example;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let degrees: f64 = args.first().and_then(|a| a.parse().ok()).unwrap_or(120.0);
    let out = args.get(1).cloned().unwrap_or_else(|| "disk.json".into());
    let disk = example("disk-twist").ok_or("no disk-twist example")?;
    let theta = degrees.to_radians();
    let target: Vec<DVec2> = disk
        .source()
        .iter()
        .map(|p| {
            let (r, a) = (p.length(), p.y.atan2(p.x));
            DVec2::new(r * (a + theta * r).cos(), r * (a + theta * r).sin())
        })
        .collect();
    let pair = Pair::new(
        Some(format!("disk-twist-{degrees}")),
        disk.source().to_vec(),
        target,
        disk.triangles().to_vec(),
    )?;
    std::fs::write(&out, pair.to_json())?;
    Ok(())
}
