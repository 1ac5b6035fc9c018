//! Iterations and time to converge on the bent bar at several resolutions, for each stepper:
//! the table of the README's "Simulator convergence" section.
//!
//! `cargo run --release --example convergence -- [DEGREES] [STEPPERS] [CELLS…]`, e.g.
//! `cargo run --release --example convergence -- 180 lbfgs,adaptive 20 40 100 200 500`.

use std::time::Instant;

use shapemorph::input::builtin::bent_bar;
use shapemorph::{SimulateOptions, StepperKind, simulate};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let degrees: f64 = args.first().and_then(|a| a.parse().ok()).unwrap_or(180.0);
    let steppers: Vec<StepperKind> = args
        .get(1)
        .map(|a| a.split(',').filter_map(|s| s.parse().ok()).collect())
        .unwrap_or_else(|| vec![StepperKind::Lbfgs]);
    let cells: Vec<u32> = if args.len() > 2 {
        args[2..].iter().filter_map(|a| a.parse().ok()).collect()
    } else {
        vec![20, 40, 100, 200, 500]
    };
    println!("stepper\tcells\tvertices\titerations\tstop\tprocrustes\tmin_area_ratio\tseconds");
    for &kind in &steppers {
        for &c in &cells {
            let Some(pair) = bent_bar(c, degrees) else {
                eprintln!("no bar of {c} cells bent by {degrees}°");
                continue;
            };
            let options = SimulateOptions {
                stepper: kind,
                max_iters: 200_000,
                ..SimulateOptions::default()
            };
            let start = Instant::now();
            match simulate(&pair, &options, |_| {}) {
                Ok(run) => {
                    let s = &run.trajectory.summary;
                    println!(
                        "{kind}\t{c}\t{}\t{}\t{}\t{:.2e}\t{:.3}\t{:.3}",
                        pair.vertex_count(),
                        s.iterations,
                        s.stop,
                        s.procrustes,
                        s.min_area_ratio,
                        start.elapsed().as_secs_f64()
                    );
                }
                Err(e) => println!("{kind}\t{c}\t{}\terror: {e}", pair.vertex_count()),
            }
        }
    }
}
