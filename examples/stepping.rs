//! Drives a simulation by hand through the stepping API and prints its progress: the same
//! morph on a coarse and a 25× finer bar, with the fixed-step `gd` stepper and the default
//! `adaptive` one.
//!
//! `cargo run --release --example stepping`

use shapemorph::input::builtin::bent_bar;
use shapemorph::{SimulateOptions, Simulation, StepperKind};

fn main() -> Result<(), shapemorph::Error> {
    for cells in [20, 100] {
        let pair = bent_bar(cells, 180.0).expect("a valid bar");
        for stepper in [StepperKind::Gd, StepperKind::Adaptive] {
            let options = SimulateOptions {
                stepper,
                step: 0.2,
                max_iters: 5_000,
                ..SimulateOptions::default()
            };
            let mut sim: Simulation = Simulation::new(&pair, &options)?;
            let stop = loop {
                if let Some(stop) = sim.step() {
                    break stop;
                }
            };
            let it = sim.current();
            println!(
                "{:>5} vertices, {:<8} step 0.2: {:<16} after {:>5} iterations, E = {:.3e}, d = {:.3e}",
                pair.vertex_count(),
                stepper.name(),
                stop.name(),
                it.iteration,
                it.terms.total,
                it.procrustes
            );
        }
    }
    Ok(())
}
