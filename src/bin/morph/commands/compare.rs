//! `morph compare`: one strip per method (interpolations and the simulator) stacked in one
//! picture and one GIF, and the methods' summaries side by side. The running and the pictures
//! are the library's [`compare`]; this file parses `--methods`, claims the folder and prints.

use shapemorph::method::interpolate::Interp;
use shapemorph::method::simulate::SimulateOptions;
use shapemorph::workflow::compare::{COMPARE_FILES, CompareOptions, Method, compare};

use super::{Outcome, claim_early, claim_or_default};
use crate::args::CompareArgs;
use crate::input::AnyInput;
use crate::print::{Voice, flip_note};

/// Runs `morph compare`.
pub fn run(args: &CompareArgs, voice: Voice) -> anyhow::Result<Outcome> {
    let camera = args.render.camera()?;
    let render = args.render.options();
    render.validate()?;
    let methods = args
        .methods
        .iter()
        .map(|m| Method::parse(m))
        .collect::<shapemorph::Result<Vec<_>>>()?;
    let options = CompareOptions {
        methods,
        interpolation: args.interpolation.options(Interp::default()),
        simulate_tets: args
            .interpolation
            .tets
            .unwrap_or(SimulateOptions::DEFAULT_TETS),
    };
    let formats = args.formats.format;
    let early = claim_early(args.out.as_deref(), false)?;
    let input = AnyInput::load(&args.input)?;
    super::check_formats(formats, &input)?;
    let out = claim_or_default(early, input.name(), "compare")?;
    let dir = out.path().to_owned();
    let (name, summaries, ratio) = match input {
        AnyInput::Plane(input) => {
            let mut c = compare(&input.pair, &options).map_err(|e| input.blame(e))?;
            name_rows(&mut c.trajectories, &input.record);
            c.write_formats_into(out.staging(), &render, &(), formats)?;
            (input.name, c.summaries(), c.ratio())
        }
        AnyInput::Space(input) => {
            let mut c = compare(&input.pair, &options).map_err(|e| input.blame(e))?;
            name_rows(&mut c.trajectories, &input.record);
            c.write_formats_into(out.staging(), &render, &camera, formats)?;
            (input.name, c.summaries(), c.ratio())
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

/// Records the input in every row's params (`params.input`, as a run's `trajectory.json` has
/// it), so `compare.html` is titled with the input's name like `morph.html`.
fn name_rows<P>(rows: &mut [(String, shapemorph::Trajectory<P>)], record: &serde_json::Value) {
    for (_, trajectory) in rows {
        if let serde_json::Value::Object(map) = &mut trajectory.params {
            map.insert("input".into(), record.clone());
        }
    }
}
