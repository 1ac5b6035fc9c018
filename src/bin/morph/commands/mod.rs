//! The commands, one file each, and what several of them share: claiming the output folder
//! before any work, checking the render options first, and writing a finished run.

mod blend;
mod compare;
mod config;
mod demo;
mod examples;
mod interpolate;
mod prepare;
mod render;
mod simulate;
mod sweep;

use std::path::{Path, PathBuf};

use shapemorph::Error;
use shapemorph::render::scene::{RenderDim, RenderOptions, Scene};
use shapemorph::render::space::Camera;
use shapemorph::write::outdir::{OutDir, safe_name};
use shapemorph::write::output::{ObjFrames, RUN_FILES, write_run_into};

use crate::args::{Cli, Command, Flags, InputArgs, OutputArgs, RenderArgs};
use crate::input::AnyInput;
use crate::print::{Voice, emit, flip_warning};

/// What a command asks the process to exit with.
pub enum Outcome {
    /// The command did what it was asked.
    Done,
    /// The run diverged or its stepper gave up: its files are written, and it exits 3.
    Failed(String),
}

/// Runs the parsed command.
pub fn process(cli: Cli, flags: &Flags) -> anyhow::Result<Outcome> {
    let voice = Voice {
        quiet: cli.quiet,
        json: cli.json,
    };
    match cli.command {
        Command::Demo { out, render } => demo::run(&out, &render, voice),
        Command::Simulate(args) => simulate::run(&args, voice, flags),
        Command::Interpolate(args) => interpolate::run(&args, voice, flags),
        Command::Blend(args) => blend::run(&args, voice),
        Command::Config { trajectory } => config::run(&trajectory),
        Command::Compare(args) => compare::run(&args, voice),
        Command::Examples { write } => examples::run(write.as_deref(), voice),
        Command::Render {
            trajectory,
            out,
            render,
            formats,
        } => render::run(&trajectory, &out, &render, formats.format, voice),
        Command::Prepare { input, out, render } => prepare::run(&input, out, &render, voice),
        Command::Sweep(args) => sweep::run(&args, voice),
    }
}

/// `out/<name>-<command>`, the default output folder, with the (untrusted) name made safe.
pub fn default_dir(name: &str, command: &str) -> PathBuf {
    Path::new("out").join(format!("{}-{command}", safe_name(name)))
}

/// Claims the folder `--out` names, if any, before anything is loaded or computed (so a busy,
/// unwritable or non-folder `--out` fails at once); nothing with `--no-write`.
pub fn claim_early(out: Option<&Path>, no_write: bool) -> Result<Option<OutDir>, Error> {
    match out {
        Some(dir) if !no_write => OutDir::claim(dir).map(Some),
        _ => Ok(None),
    }
}

/// The claimed output folder: the early claim, else `out/<name>-<command>` claimed now
/// (before computing); `None` with `--no-write`.
pub fn claim_for(
    early: Option<OutDir>,
    no_write: bool,
    name: &str,
    command: &str,
) -> Result<Option<OutDir>, Error> {
    match early {
        None if no_write => Ok(None),
        early => claim_or_default(early, name, command).map(Some),
    }
}

/// The early claim, else `out/<name>-<command>` claimed now.
pub fn claim_or_default(early: Option<OutDir>, name: &str, command: &str) -> Result<OutDir, Error> {
    match early {
        Some(out) => Ok(out),
        None => {
            // A default folder is made by morph, so a link there was planted by someone else:
            // refuse it rather than write (and clean up) wherever it points.
            let dir = default_dir(name, command);
            if dir
                .symlink_metadata()
                .is_ok_and(|m| m.file_type().is_symlink())
            {
                return Err(Error::option(
                    "out",
                    format!(
                        "the default folder {} is a symbolic link; give --out to write through it",
                        dir.display()
                    ),
                ));
            }
            OutDir::claim(&dir)
        }
    }
}

/// What `simulate` and `interpolate` check and claim before any work: the render options, the
/// frame count (its own bound, then what drawing that many frames would cost), the `--out`
/// folder, the input, and then the default folder named after it.
pub fn start_run(
    input: &InputArgs,
    render: &RenderArgs,
    output: &OutputArgs,
    frames: usize,
    command: &str,
) -> anyhow::Result<(AnyInput, Option<OutDir>, Camera, RenderOptions)> {
    let (camera, render) = check_render(render, output, frames)?;
    let early = claim_early(output.out.as_deref(), output.no_write)?;
    let input = AnyInput::load(input)?;
    if !output.no_write {
        check_formats(output.formats(), &input)?;
    }
    let out = claim_for(early, output.no_write, input.name(), command)?;
    Ok((input, out, camera, render))
}

/// The camera and render options, checked with the frame count (its own bound, then what
/// drawing that many frames would cost): the first checks of every run, pair or keys.
pub fn check_render(
    render: &RenderArgs,
    output: &OutputArgs,
    frames: usize,
) -> anyhow::Result<(Camera, RenderOptions)> {
    let camera = render.camera()?;
    let render = render.options();
    render.validate()?;
    shapemorph::record::frames::check_frames(frames)?;
    if output.formats().raster() && !output.no_write {
        render.check_frames(frames)?;
    }
    Ok((camera, render))
}

/// `--key-times` as the library takes it: the given times, or even ones.
pub fn key_times(given: &Option<Vec<f64>>) -> shapemorph::method::blend::KeyTimes {
    use shapemorph::method::blend::KeyTimes;
    given.clone().map_or(KeyTimes::Even, KeyTimes::Given)
}

/// Refuses `--format svg` for a pair in space before any work: vector output is 2D only.
pub fn check_formats(
    formats: shapemorph::write::formats::Formats,
    input: &AnyInput,
) -> Result<(), Error> {
    let dim = match input {
        AnyInput::Space(_) => 3,
        _ => 2,
    };
    formats.check_dimension(dim)
}

/// Writes a finished run into its claimed folder `out` (or prints its summary with
/// `--no-write`, when `out` is `None`) and says what happened.
#[allow(clippy::too_many_arguments)]
pub fn finish_run<D: RenderDim>(
    name: &str,
    command: &str,
    scene: &Scene<D>,
    log: Option<&[shapemorph::method::simulate::LogRow]>,
    output: &OutputArgs,
    out: Option<OutDir>,
    obj: Option<&shapemorph::input::obj::ObjTemplate>,
    voice: Voice,
) -> anyhow::Result<()> {
    let trajectory = scene.trajectory();
    let summary = &trajectory.summary;
    let interp = trajectory.params.get("interp").and_then(|v| v.as_str());
    let warning = flip_warning(summary, command, D::DIM, trajectory.frames.len(), interp);
    let Some(out) = out else {
        // conventions §6: --no-write prints the summary as JSON, whatever else was asked.
        emit(format_args!("{}", serde_json::to_string_pretty(summary)?));
        if let Some(w) = warning {
            voice.warn(w);
        }
        return Ok(());
    };
    let dir = out.path().to_owned();
    let obj = ObjFrames::new(output.obj, obj);
    write_run_into(out.staging(), scene, log, output.formats(), obj)?;
    out.commit(&RUN_FILES)?;
    voice.report(&serde_json::json!({ "summary": summary, "out": dir }))?;
    voice.say(format_args!(
        "{name}: {}{} after {} {}, Procrustes distance {:.3e}, smallest {} ratio {:.3}; wrote {}",
        summary.stop,
        summary
            .reason
            .as_ref()
            .map_or(String::new(), |r| format!(" ({r})")),
        summary.iterations,
        if command == "simulate" {
            "iterations"
        } else {
            "frames"
        },
        summary.procrustes,
        if D::DIM == 3 { "volume" } else { "area" },
        summary.min_area_ratio,
        dir.display()
    ));
    if let Some(w) = warning {
        voice.warn(w);
    }
    Ok(())
}
