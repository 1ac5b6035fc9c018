//! `morph simulate`: the shape-matching simulator on a pair in the plane or in space, written
//! as a run folder; a diverged or step-failed run is written and then exits 3.

use shapemorph::math::dim::{Plane, Space};
use shapemorph::method::simulate::simulate;
use shapemorph::render::scene::Scene;

use super::{Outcome, finish_run, start_run};
use crate::args::{Flags, SimulateArgs};
use crate::input::AnyInput;
use crate::print::Voice;
use crate::progress::{show_iterate, simulation_bar};

/// Runs `morph simulate`.
pub fn run(args: &SimulateArgs, voice: Voice, flags: &Flags) -> anyhow::Result<Outcome> {
    let options = args.options();
    // The shared values are checked before the input is read (bad values exit 2 at once).
    options.validate_in::<Plane>()?;
    let (input, out, camera, render) = start_run(
        &args.input,
        &args.render,
        &args.output,
        options.frames,
        "simulate",
    )?;
    let bar = simulation_bar(voice, options.max_iters);
    let stop = match input {
        AnyInput::Plane(input) => {
            let mut run = simulate(&input.pair, &options, |it| {
                show_iterate(&bar, it.iteration, it.terms.total, it.procrustes)
            })?;
            bar.finish_and_clear();
            input.record_in(&mut run.trajectory, flags);
            let scene = Scene::<Plane>::new(&run.trajectory, &render);
            finish_run(
                &input.name,
                "simulate",
                &scene,
                Some(&run.log),
                &args.output,
                out,
                input.obj.as_ref(),
                voice,
            )?;
            run.stop
        }
        AnyInput::Space(input) => {
            options.validate_in::<Space>()?;
            let mut run = simulate(&input.pair, &options, |it| {
                show_iterate(&bar, it.iteration, it.terms.total, it.procrustes)
            })
            .map_err(|e| input.blame(e))?;
            bar.finish_and_clear();
            input.record_in(&mut run.trajectory, flags);
            let scene = Scene::<Space>::new(&run.trajectory, &render, &camera);
            finish_run(
                &input.name,
                "simulate",
                &scene,
                Some(&run.log),
                &args.output,
                out,
                input.obj.as_ref(),
                voice,
            )?;
            run.stop
        }
    };
    // A diverged or step-failed run is written, then exits 3 with what to change.
    Ok(stop.failure().map_or(Outcome::Done, Outcome::Failed))
}
