use shapemorph::{builtin, simulate::*, stepper::StepperKind};
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let name = &args[1];
    let kind: StepperKind = args[2].parse().unwrap();
    let step: f64 = args[3].parse().unwrap();
    let iters: usize = args[4].parse().unwrap();
    let pair = builtin::example(name).unwrap();
    let opts = SimulateOptions {
        stepper: kind,
        step,
        max_iters: iters,
        ..Default::default()
    };
    let run = simulate(&pair, &opts, |it| {
        if it.iteration % (iters / 10).max(1) == 0 {
            println!(
                "{} E={:.3e} d={:.3e} step={:.2e}",
                it.iteration, it.terms.total, it.procrustes, it.step
            )
        }
    })
    .unwrap();
    println!("{:?}", run.trajectory.summary);
}
