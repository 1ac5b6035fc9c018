//! `morph render`: a finished run drawn again from its trajectory.json (another size, frame
//! rate or strip) without recomputing it.

use std::path::Path;

use shapemorph::Error;
use shapemorph::math::dim::{Plane, Space};
use shapemorph::render::scene::Scene;
use shapemorph::write::formats::Formats;
use shapemorph::write::outdir::OutDir;
use shapemorph::write::output::{ObjFrames, RUN_FILES, write_run_into};

use super::Outcome;
use crate::args::RenderArgs;
use crate::fields;
use crate::print::Voice;

/// Runs `morph render TRAJECTORY --out DIR`.
pub fn run(
    path: &Path,
    out: &Path,
    render: &RenderArgs,
    formats: Formats,
    voice: Voice,
) -> anyhow::Result<Outcome> {
    let camera = render.camera()?;
    let render = render.options();
    render.validate()?;
    // A trajectory's frame count is not a flag of `render`: only --size can make it fit.
    let fits = |frames: usize| {
        render.check_frames(frames).map_err(|e| match e {
            // Said as flags already, so that the advice to use fewer frames can go (whether
            // the library spells it `frames` or --frames).
            Error::Option { reason, .. } => Error::option(
                "size",
                format!("{}: {}", path.display(), fields::render(&reason))
                    .replace("fewer frames or ", "")
                    .replace("fewer --frames or ", ""),
            ),
            e => e,
        })
    };
    let space = shapemorph::input::trajectory_file::dimension(path)? == 3;
    formats.check_dimension(if space { 3 } else { 2 })?;
    let dir = OutDir::claim(out)?;
    let staging = dir.staging();
    let off = ObjFrames::Off;
    let frames = if space {
        let trajectory = shapemorph::input::trajectory_file::load::<glam::DVec3>(path)?;
        fits(trajectory.frames.len())?;
        let scene = Scene::<Space>::new(&trajectory, &render, &camera);
        write_run_into(staging, &scene, None, formats, off)?;
        trajectory.frames.len()
    } else {
        let trajectory = shapemorph::input::trajectory_file::load(path)?;
        fits(trajectory.frames.len())?;
        write_run_into(
            staging,
            &Scene::<Plane>::new(&trajectory, &render),
            None,
            formats,
            off,
        )?;
        trajectory.frames.len()
    };
    dir.commit(&RUN_FILES)?;
    voice.report(&serde_json::json!({ "frames": frames, "out": out }))?;
    voice.say(format_args!(
        "rendered {} frames of {}; wrote {}",
        frames,
        path.display(),
        out.display()
    ));
    Ok(Outcome::Done)
}
