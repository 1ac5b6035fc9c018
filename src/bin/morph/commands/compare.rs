//! `morph compare`: one strip per method (interpolations and the simulator) stacked in one
//! picture and one GIF, and the methods' summaries side by side.
//!
//! The orchestration (running each method, in the plane or in space) is here against today's
//! API; it is meant to move into `shapemorph::workflow::compare`, after which this file keeps
//! only the parse of `--methods`, the folder claim and the printing.

use shapemorph::method::interpolate::{Interp, interpolate};
use shapemorph::method::interpolate3::interpolate3;
use shapemorph::method::simulate::{SimulateOptions, simulate};
use shapemorph::method::simulate3::{SimulateOptions3, simulate3};
use shapemorph::workflow::compare::{
    COMPARE_FILES, Row, Row3, write_compare_into, write_compare3_into,
};
use shapemorph::{Error, Summary, Trajectory};

use super::{Outcome, claim_early, claim_or_default};
use crate::args::CompareArgs;
use crate::input::AnyInput;
use crate::print::{Voice, flip_note};

/// The method of a `--methods` entry: an interpolation function, or `None` for `simulate`.
pub fn compare_method(method: &str) -> Result<Option<Interp>, Error> {
    if method == "simulate" {
        return Ok(None);
    }
    method
        .parse()
        .map(Some)
        .map_err(|reason: String| Error::option("methods", format!("{reason}, or simulate")))
}

/// Runs `morph compare`.
pub fn run(args: &CompareArgs, voice: Voice) -> anyhow::Result<Outcome> {
    let camera = args.render.camera()?;
    let render = args.render.options();
    render.validate()?;
    let methods = args
        .methods
        .iter()
        .map(|m| Ok((m.clone(), compare_method(m)?)))
        .collect::<Result<Vec<_>, Error>>()?;
    let early = claim_early(args.out.as_deref(), false)?;
    let input = AnyInput::load(&args.input)?;
    let out = claim_or_default(early, input.name(), "compare")?;
    let dir = out.path().to_owned();
    let (name, summaries, ratio) = match input {
        AnyInput::Plane(input) => {
            let mut trajectories = Vec::with_capacity(methods.len());
            for (label, method) in &methods {
                let trajectory = match method {
                    None => {
                        let options = SimulateOptions {
                            frames: args.interpolation.frames,
                            align: args.interpolation.align,
                            ..SimulateOptions::default()
                        };
                        simulate(&input.pair, &options, |_| {})?.trajectory
                    }
                    Some(interp) => {
                        interpolate(&input.pair, &args.interpolation.options(*interp))
                            .map_err(|e| input.blame(e))?
                            .trajectory
                    }
                };
                trajectories.push((label.clone(), trajectory));
            }
            let rows: Vec<Row> = trajectories.iter().map(|(l, t)| Row::new(l, t)).collect();
            write_compare_into(out.staging(), &rows, &render)?;
            (input.name, summaries_of(&trajectories), "area")
        }
        AnyInput::Space(input) => {
            let mut trajectories = Vec::with_capacity(methods.len());
            for (label, method) in &methods {
                let trajectory = match method {
                    None => {
                        let options = SimulateOptions3 {
                            frames: args.interpolation.frames,
                            align: args.interpolation.align,
                            tets: args
                                .interpolation
                                .tets
                                .unwrap_or(SimulateOptions3::DEFAULT_TETS),
                            ..SimulateOptions3::default()
                        };
                        simulate3(&input.pair, &options, |_| {})
                            .map_err(|e| input.blame(e))?
                            .trajectory
                    }
                    Some(interp) => {
                        interpolate3(&input.pair, &args.interpolation.options3(*interp))
                            .map_err(|e| input.blame(e))?
                            .trajectory
                    }
                };
                trajectories.push((label.clone(), trajectory));
            }
            let rows: Vec<Row3> = trajectories.iter().map(|(l, t)| Row::new(l, t)).collect();
            write_compare3_into(out.staging(), &rows, &render, &camera)?;
            (input.name, summaries_of(&trajectories), "volume")
        }
    };
    out.commit(&COMPARE_FILES)?;
    let rows: Vec<_> = summaries
        .iter()
        .map(|(label, summary)| serde_json::json!({ "method": label, "summary": summary }))
        .collect();
    voice.report(&serde_json::json!({ "rows": rows, "out": dir }))?;
    for (label, summary) in &summaries {
        voice.say(format_args!(
            "{label:<10} Procrustes distance {:.3e}, smallest {ratio} ratio {:.3}, {}",
            summary.procrustes,
            summary.min_area_ratio,
            flip_note(summary, label == "simulate")
        ));
    }
    let flipped: Vec<&str> = summaries
        .iter()
        .filter(|(_, s)| s.flipped())
        .map(|(label, _)| label.as_str())
        .collect();
    if !flipped.is_empty() {
        voice.warn(format_args!(
            "elements inverted or an outline crossed itself with {} (see the lines above or \
             --json's summaries)",
            flipped.join(", ")
        ));
    }
    voice.say(format_args!("wrote {} ({name})", dir.display()));
    Ok(Outcome::Done)
}

/// Each row's label and summary.
pub fn summaries_of<P>(trajectories: &[(String, Trajectory<P>)]) -> Vec<(String, Summary)> {
    trajectories
        .iter()
        .map(|(label, t)| (label.clone(), t.summary.clone()))
        .collect()
}
