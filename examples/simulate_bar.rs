//! Simulates the built-in 180° bar with default options and writes the full output folder.
//!
//! `cargo run --release --example simulate_bar` → `out/example-bar-bend-180/`.

use shapemorph::input::builtin;
use shapemorph::math::dim::Plane;
use shapemorph::{Formats, RenderOptions, Scene, SimulateOptions, simulate, write_run};

fn main() -> Result<(), shapemorph::Error> {
    let pair = builtin::example("bar-bend-180").expect("a built-in pair");
    let run = simulate(&pair, &SimulateOptions::default(), |_| {})?;
    let summary = &run.trajectory.summary;
    println!(
        "{}: {} after {} iterations (Procrustes distance {:.2e}, smallest area ratio {:.3})",
        pair.name_or("pair"),
        summary.stop,
        summary.iterations,
        summary.procrustes,
        summary.min_area_ratio
    );
    let scene = Scene::<Plane>::new(&run.trajectory, &RenderOptions::default());
    let dir = std::path::Path::new("out/example-bar-bend-180");
    write_run(dir, &scene, Some(&run.log), Formats::DEFAULT)?;
    println!("wrote {}", dir.display());
    Ok(())
}
