use shapemorph::{builtin::bent_bar, simulate::*, stepper::StepperKind};
fn main() {
    let cells: u32 = std::env::args().nth(1).map(|s| s.parse().unwrap()).unwrap_or(500);
    let iters: usize = std::env::args().nth(2).map(|s| s.parse().unwrap()).unwrap_or(500);
    let pair = bent_bar(cells, 180.0).unwrap();
    let options = SimulateOptions { stepper: StepperKind::Gd, step: 1e-3, max_iters: iters, tol: 0.0, ..Default::default() };
    let t = std::time::Instant::now();
    let run = simulate(&pair, &options, |_| {}).unwrap();
    let el = t.elapsed();
    println!("n={} iters={} {:?} per iter, {:.1} ns/vertex", pair.vertex_count(), run.trajectory.summary.iterations, el / iters as u32, el.as_nanos() as f64 / (iters * pair.vertex_count()) as f64);
}
