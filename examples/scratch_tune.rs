use shapemorph::{builtin, energy::Weights, simulate::*, stepper::StepperKind};
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let kind: StepperKind = args.get(1).map(|s| s.parse().unwrap()).unwrap_or_default();
    let step: f64 = args.get(2).map(|s| s.parse().unwrap()).unwrap_or(0.05);
    for name in builtin::names() {
        let pair = builtin::example(name).unwrap();
        for w in [Weights::default(), Weights::SHAPE_ONLY] {
            let opts = SimulateOptions {
                stepper: kind,
                step,
                weights: w,
                ..Default::default()
            };
            let t = std::time::Instant::now();
            let run = simulate(&pair, &opts, |_| {}).unwrap();
            let s = &run.trajectory.summary;
            println!(
                "{name:20} {:28} {:16} it={:6} d={:.2e} minA={:.3} last_minA={:.3} {:?}",
                w.describe(),
                s.stop,
                s.iterations,
                s.procrustes,
                s.min_area_ratio,
                shapemorph::trajectory::min_area_ratio(
                    pair.source(),
                    pair.triangles(),
                    [run.trajectory.frames.last().unwrap().vertices.as_slice()]
                ),
                t.elapsed()
            );
        }
    }
}
