//! `morph prepare`: the pair file built from outlines, SVG or OBJ files, and a picture of both
//! triangulated shapes with their mesh quality.

use std::path::PathBuf;

use shapemorph::Error;
use shapemorph::render::plane::pair_picture;
use shapemorph::write::output::write_atomic;

use super::{Outcome, claim_early, claim_or_default};
use crate::args::{InputArgs, RenderArgs};
use crate::input::Input;
use crate::print::Voice;

/// Runs `morph prepare`.
pub fn run(
    input: &InputArgs,
    out: Option<PathBuf>,
    render: &RenderArgs,
    voice: Voice,
) -> anyhow::Result<Outcome> {
    let render = render.options();
    render.validate()?;
    let early = claim_early(out.as_deref(), false)?;
    let input = Input::load(input)?;
    let out = claim_or_default(early, &input.name, "prepare")?;
    let dir = out.path().to_owned();
    let staging = out.staging();
    write_atomic(&staging.join("pair.json"), input.pair.to_json().as_bytes())?;
    let picture = pair_picture(&input.pair, &render).map_err(|message| Error::Encode {
        path: dir.join("prepare.png"),
        message,
    })?;
    shapemorph::write::output::write_png(&staging.join("prepare.png"), &picture)?;
    out.commit(&["pair.json", "prepare.png"])?;
    let [q_source, q_target] = [input.pair.source(), input.pair.target()]
        .map(|points| shapemorph::input::meshing::quality::quality(points, input.pair.triangles()));
    let figures = |q: &shapemorph::input::meshing::quality::Quality| {
        serde_json::json!({
            "min_angle_degrees": q.min_angle,
            "p5_angle_degrees": q.p5_angle,
            "median_angle_degrees": q.median_angle,
            "below_2_degrees": q.below_2,
        })
    };
    voice.report(&serde_json::json!({
        "name": input.name,
        "vertices": input.pair.vertex_count(),
        "triangles": input.pair.triangles().len(),
        "min_angle_degrees": q_source.min_angle.min(q_target.min_angle),
        "quality": { "source": figures(&q_source), "target": figures(&q_target) },
        "out": dir,
    }))?;
    voice.say(format_args!(
        "{}: {} vertices, {} triangles; smallest angle {:.1}° / {:.1}°, 5th percentile {:.1}° / {:.1}° (source / target); wrote {}",
        input.name,
        input.pair.vertex_count(),
        input.pair.triangles().len(),
        q_source.min_angle,
        q_target.min_angle,
        q_source.p5_angle,
        q_target.p5_angle,
        dir.display()
    ));
    Ok(Outcome::Done)
}
