//! `morph interpolate`: affine-map interpolation of a pair in the plane or in space, written as
//! a run folder.

use shapemorph::math::dim::{Plane, Space};
use shapemorph::mesh::shapes::{AnyShapes, Shapes};
use shapemorph::method::blend::{BlendDim, KeyTimes, interpolate_keys};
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
    if !args.input.keys.is_empty() {
        return keys(args, &options, voice);
    }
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

/// `morph interpolate --keys`: a keyframe sequence through the shapes, written as a run folder
/// like a pair's (conventions §7).
fn keys(
    args: &InterpolateArgs,
    options: &InterpolateOptions,
    voice: Voice,
) -> anyhow::Result<Outcome> {
    let (camera, render) = super::check_render(&args.render, &args.output, options.frames)?;
    let early = super::claim_early(args.output.out.as_deref(), args.output.no_write)?;
    let (shapes, name) =
        crate::input::load_shapes(&args.input.keys, "keys", &args.input.prepare_options())?;
    let out = super::claim_for(early, args.output.no_write, &name, "interpolate")?;
    let times = super::key_times(&args.key_times);
    match shapes {
        AnyShapes::Plane(shapes) => keys_on::<Plane, _>(
            &shapes,
            options,
            &times,
            &render,
            &(),
            &name,
            args,
            out,
            voice,
        ),
        AnyShapes::Space(shapes) => keys_on::<Space, _>(
            &shapes, options, &times, &render, &camera, &name, args, out, voice,
        ),
    }?;
    Ok(Outcome::Done)
}

/// The keyframe run in one dimension.
#[allow(clippy::too_many_arguments)]
fn keys_on<D, P>(
    shapes: &Shapes<P>,
    options: &InterpolateOptions,
    times: &KeyTimes,
    render: &RenderOptions,
    camera: &D::Camera,
    name: &str,
    args: &InterpolateArgs,
    out: Option<OutDir>,
    voice: Voice,
) -> anyhow::Result<()>
where
    D: BlendDim + RenderDim + shapemorph::math::dim::Dim<Point = P>,
    P: shapemorph::Point<Dim = D>,
{
    let mut run = interpolate_keys(shapes, options, times)?;
    run.trajectory.params["input"] = serde_json::json!({ "keys": args.input.keys });
    let scene = Scene::<D>::with_camera(&run.trajectory, render, camera);
    finish_run(
        name,
        "interpolate",
        &scene,
        None,
        &args.output,
        out,
        None,
        voice,
    )
}
