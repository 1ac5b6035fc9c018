//! `morph simulate`: the shape-matching simulator on a pair in the plane or in space, written
//! as a run folder; a diverged or step-failed run is written and then exits 3.

use indicatif::ProgressBar;
use shapemorph::math::dim::{Plane, Space};
use shapemorph::method::interpolate::InterpolateDim;
use shapemorph::method::simulate::{SimulateDim, SimulateOptions, Stop, simulate};
use shapemorph::render::scene::{RenderDim, RenderOptions, Scene};
use shapemorph::write::outdir::OutDir;

use super::{Outcome, finish_run, start_run};
use crate::args::{Flags, SimulateArgs};
use crate::input::{AnyInput, Input};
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
    let run = Run {
        args,
        options: &options,
        render: &render,
        out,
        voice,
        flags,
        bar: &bar,
    };
    let stop = match input {
        AnyInput::Plane(input) => run.on::<Plane>(input, &()),
        AnyInput::Space(input) => run.on::<Space>(input, &camera),
    }?;
    // A diverged or step-failed run is written, then exits 3 with what to change.
    Ok(stop.failure().map_or(Outcome::Done, Outcome::Failed))
}

/// What one simulation run needs besides its input.
struct Run<'a> {
    args: &'a SimulateArgs,
    options: &'a SimulateOptions,
    render: &'a RenderOptions,
    out: Option<OutDir>,
    voice: Voice,
    flags: &'a Flags,
    bar: &'a ProgressBar,
}

impl Run<'_> {
    /// Simulates `input` (its dimension's weights checked by the simulator) and writes the run
    /// folder, in either dimension (`camera` is `()` in the plane); returns why it stopped.
    fn on<D>(self, input: Input<D::Point>, camera: &D::Camera) -> anyhow::Result<Stop>
    where
        D: SimulateDim + InterpolateDim + RenderDim,
        D::Point: shapemorph::Point<Dim = D>,
    {
        let mut run = simulate(&input.pair, self.options, |it| {
            show_iterate(self.bar, it.iteration, it.terms.total, it.procrustes)
        })
        .map_err(|e| input.blame(e))?;
        self.bar.finish_and_clear();
        input.record_in(&mut run.trajectory, self.flags);
        let scene = Scene::<D>::with_camera(&run.trajectory, self.render, camera);
        finish_run(
            &input.name,
            "simulate",
            &scene,
            Some(&run.log),
            &self.args.output,
            self.out,
            input.obj.as_ref(),
            self.voice,
        )?;
        Ok(run.stop)
    }
}
