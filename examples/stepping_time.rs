use shapemorph::input::builtin::bent_bar;
use shapemorph::{Plane, SimulateOptions, Simulation, StepperKind};
use std::time::Instant;
fn main() {
    let pair = bent_bar(500, 180.0).unwrap();
    for kind in [StepperKind::Lbfgs, StepperKind::Lbfgs] {
        let o = SimulateOptions {
            stepper: kind,
            ..SimulateOptions::default()
        };
        let t = Instant::now();
        let mut sim = Simulation::<Plane>::new(&pair, &o).unwrap();
        let setup = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let mut k = 0;
        while sim.step().is_none() {
            k += 1;
        }
        println!(
            "setup {setup:.3} s, {k} steps {:.3} s",
            t.elapsed().as_secs_f64()
        );
    }
}
