//! `morph interpolate`: affine-map interpolation of a pair in the plane or in space, written as
//! a run folder.

use shapemorph::math::dim::{Plane, Space};
use shapemorph::method::interpolate::interpolate;
use shapemorph::render::scene::Scene;

use super::{Outcome, finish_run, start_run};
use crate::args::{Flags, InterpolateArgs};
use crate::input::AnyInput;
use crate::print::Voice;

/// Runs `morph interpolate`.
pub fn run(args: &InterpolateArgs, voice: Voice, flags: &Flags) -> anyhow::Result<Outcome> {
    let options = args.interpolation.options(args.interp);
    let (input, out, camera, render) = start_run(
        &args.input,
        &args.render,
        &args.output,
        options.frames,
        "interpolate",
    )?;
    match input {
        AnyInput::Plane(input) => {
            let mut run = interpolate(&input.pair, &options).map_err(|e| input.blame(e))?;
            input.record_in(&mut run.trajectory, flags);
            let scene = Scene::<Plane>::new(&run.trajectory, &render);
            finish_run(
                &input.name,
                "interpolate",
                &scene,
                None,
                &args.output,
                out,
                input.obj.as_ref(),
                voice,
            )?;
        }
        AnyInput::Space(input) => {
            let mut run = interpolate(&input.pair, &options).map_err(|e| input.blame(e))?;
            input.record_in(&mut run.trajectory, flags);
            let scene = Scene::<Space>::new(&run.trajectory, &render, &camera);
            finish_run(
                &input.name,
                "interpolate",
                &scene,
                None,
                &args.output,
                out,
                input.obj.as_ref(),
                voice,
            )?;
        }
    }
    Ok(Outcome::Done)
}
