//! `morph interpolate`: affine-map interpolation of a pair in the plane or in space, written as
//! a run folder.

use shapemorph::math::dim::{Plane, Space};
use shapemorph::method::interpolate::{InterpolateDim, InterpolateOptions, interpolate};
use shapemorph::render::scene::{RenderDim, RenderOptions, Scene};
use shapemorph::write::outdir::OutDir;

use super::{Outcome, finish_run, start_run};
use crate::args::{Flags, InterpolateArgs};
use crate::input::{AnyInput, Input};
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
    let run = Run {
        args,
        options: &options,
        render: &render,
        out,
        voice,
        flags,
    };
    match input {
        AnyInput::Plane(input) => run.on::<Plane>(input, &()),
        AnyInput::Space(input) => run.on::<Space>(input, &camera),
    }?;
    Ok(Outcome::Done)
}

/// What one interpolation run needs besides its input.
struct Run<'a> {
    args: &'a InterpolateArgs,
    options: &'a InterpolateOptions,
    render: &'a RenderOptions,
    out: Option<OutDir>,
    voice: Voice,
    flags: &'a Flags,
}

impl Run<'_> {
    /// Interpolates `input` and writes the run folder, in either dimension (`camera` is `()`
    /// in the plane).
    fn on<D>(self, input: Input<D::Point>, camera: &D::Camera) -> anyhow::Result<()>
    where
        D: InterpolateDim + RenderDim,
        D::Point: shapemorph::Point<Dim = D>,
    {
        let mut run = interpolate(&input.pair, self.options).map_err(|e| input.blame(e))?;
        input.record_in(&mut run.trajectory, self.flags);
        let scene = Scene::<D>::with_camera(&run.trajectory, self.render, camera);
        finish_run(
            &input.name,
            "interpolate",
            &scene,
            None,
            &self.args.output,
            self.out,
            input.obj.as_ref(),
            self.voice,
        )
    }
}
