//! Writes the built-in bent bar at another resolution as a pair file, to try the tools on a
//! finer mesh: `cargo run --release --example write_bar -- 500 180 bar-500.json` writes a
//! 500 × 100-cell bar (50,601 vertices) bent by 180°.

use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (Some(cells), Some(degrees), Some(path)) = (
        args.first().and_then(|s| s.parse::<u32>().ok()),
        args.get(1).and_then(|s| s.parse::<f64>().ok()),
        args.get(2),
    ) else {
        eprintln!("usage: write_bar CELLS DEGREES OUT.json   (CELLS ≥ 5, 0 < DEGREES < 360)");
        return ExitCode::from(2);
    };
    let Some(pair) = shapemorph::input::builtin::bent_bar(cells, degrees) else {
        eprintln!("write_bar: need CELLS ≥ 5 and 0 < DEGREES < 360");
        return ExitCode::from(2);
    };
    if let Err(e) =
        shapemorph::write::output::write_atomic(path.as_ref(), pair.to_json().as_bytes())
    {
        eprintln!("write_bar: {e}");
        return ExitCode::from(1);
    }
    println!(
        "wrote {path}: {} vertices, {} triangles",
        pair.vertex_count(),
        pair.triangles().len()
    );
    ExitCode::SUCCESS
}
