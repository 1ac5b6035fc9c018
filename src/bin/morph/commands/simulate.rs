//! `morph simulate`: the shape-matching simulator on a pair in the plane or in space, written
//! as a run folder; a diverged or step-failed run is written and then exits 3.

use indicatif::ProgressBar;
use shapemorph::math::dim::{Plane, Space};
use shapemorph::mesh::shapes::{AnyShapes, Shapes};
use shapemorph::method::blend::KeyTimes;
use shapemorph::method::interpolate::InterpolateDim;
use shapemorph::method::simulate::keys::{key_frames, simulate_keys};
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
    if !args.input.keys.is_empty() {
        return keys(args, &options, voice);
    }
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

/// `morph simulate --keys`: the simulator chasing the keys in turn, written as one run folder
/// like a pair's (conventions §7, simulated keys).
fn keys(args: &SimulateArgs, options: &SimulateOptions, voice: Voice) -> anyhow::Result<Outcome> {
    let (camera, render) = super::check_render(&args.render, &args.output, options.frames)?;
    let times = super::key_times(&args.key_times);
    if let KeyTimes::Given(t) = &times {
        // The times alone (finite, increasing, one frame each) are checked before any input.
        if t.len() >= 2 {
            let resolved = times.resolve(t.len())?;
            key_frames(&resolved, options.frames, true)?;
        }
    }
    let early = super::claim_early(args.output.out.as_deref(), args.output.no_write)?;
    let (shapes, name) =
        crate::input::load_shapes(&args.input.keys, "keys", &args.input.prepare_options())?;
    if !args.output.no_write {
        let dim = if matches!(shapes, AnyShapes::Space(_)) {
            3
        } else {
            2
        };
        args.output.formats().check_dimension(dim)?;
    }
    let out = super::claim_for(early, args.output.no_write, &name, "simulate")?;
    let legs = match &shapes {
        AnyShapes::Plane(s) => s.len(),
        AnyShapes::Space(s) => s.len(),
    }
    .saturating_sub(1);
    let bar = simulation_bar(voice, options.max_iters.saturating_mul(legs));
    let keys = Keys {
        options,
        times: &times,
        render: &render,
        name: &name,
        args,
        out,
        voice,
        bar: &bar,
    };
    let stop = match shapes {
        AnyShapes::Plane(shapes) => keys.on::<Plane, _>(&shapes, &()),
        AnyShapes::Space(shapes) => keys.on::<Space, _>(&shapes, &camera),
    }?;
    Ok(stop.failure().map_or(Outcome::Done, Outcome::Failed))
}

/// What a key run needs besides its shapes.
struct Keys<'a> {
    options: &'a SimulateOptions,
    times: &'a KeyTimes,
    render: &'a RenderOptions,
    name: &'a str,
    args: &'a SimulateArgs,
    out: Option<OutDir>,
    voice: Voice,
    bar: &'a ProgressBar,
}

impl Keys<'_> {
    /// Simulates the sequence `shapes` and writes the run folder, in either dimension.
    fn on<D, P>(self, shapes: &Shapes<P>, camera: &D::Camera) -> anyhow::Result<Stop>
    where
        D: SimulateDim + InterpolateDim + RenderDim + shapemorph::math::dim::Dim<Point = P>,
        P: shapemorph::Point<Dim = D>,
    {
        let mut keys = simulate_keys(shapes, self.options, self.times, |it| {
            show_iterate(self.bar, it.iteration, it.terms.total, it.procrustes)
        })?;
        self.bar.finish_and_clear();
        let run = &mut keys.run;
        run.trajectory.params["input"] = serde_json::json!({ "keys": self.args.input.keys });
        let scene = Scene::<D>::with_camera(&run.trajectory, self.render, camera);
        finish_run(
            self.name,
            "simulate",
            &scene,
            Some(&run.log),
            &self.args.output,
            self.out,
            None,
            self.voice,
        )?;
        Ok(run.stop)
    }
}
