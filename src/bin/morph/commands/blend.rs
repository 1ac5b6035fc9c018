//! `morph blend`: a weighted blend of N shapes (blend.json, blend.png) and blend grids
//! (blend-grid.png), written into one folder.

use shapemorph::Pair;
use shapemorph::math::dim::{Dim, Plane, Space};
use shapemorph::mesh::shapes::{AnyShapes, Shapes};
use shapemorph::method::blend::{Blend, BlendDim};
use shapemorph::method::interpolate::InterpolateOptions;
use shapemorph::render::scene::{RenderDim, RenderOptions, Scene};
use shapemorph::workflow::blend::{blend_colours, blend_grid, frames_trajectory};
use shapemorph::write::output::{write_atomic, write_png};

use super::{Outcome, claim_early, claim_or_default};
use crate::args::BlendArgs;
use crate::print::Voice;

/// The files `morph blend` may write (a commit replaces or removes them).
const BLEND_FILES: [&str; 4] = ["blend.json", "blend.png", "blend.svg", "blend-grid.png"];

/// Runs `morph blend`.
pub fn run(args: &BlendArgs, voice: Voice) -> anyhow::Result<Outcome> {
    let camera = args.render.camera()?;
    let render = args.render.options();
    render.validate()?;
    let early = claim_early(args.out.as_deref(), false)?;
    let (shapes, name) = crate::input::load_shapes(
        &args.shapes,
        "shapes",
        &shapemorph::input::prepare::PrepareOptions::default(),
    )?;
    let options = InterpolateOptions {
        area_weights: args.area_weights,
        consistent_rotations: !args.no_consistency,
        tets: args.tets.unwrap_or_default(),
        ..InterpolateOptions::default()
    };
    let out = claim_or_default(early, &name, "blend")?;
    match shapes {
        AnyShapes::Plane(s) => on::<Plane, _>(&s, &options, &render, &(), args, &out, voice),
        AnyShapes::Space(s) => on::<Space, _>(&s, &options, &render, &camera, args, &out, voice),
    }?;
    let dir = out.path().to_owned();
    out.commit(&BLEND_FILES)?;
    voice.say(format_args!("{name}: wrote {}", dir.display()));
    Ok(Outcome::Done)
}

/// The blend in one dimension, written into the staging folder.
fn on<D, P>(
    shapes: &Shapes<P>,
    options: &InterpolateOptions,
    render: &RenderOptions,
    camera: &D::Camera,
    args: &BlendArgs,
    out: &shapemorph::write::outdir::OutDir,
    voice: Voice,
) -> anyhow::Result<()>
where
    D: BlendDim + RenderDim + Dim<Point = P>,
    P: shapemorph::Point<Dim = D>,
{
    let blend = Blend::<D>::new(shapes, options)?;
    let staging = out.staging();
    if let Some(weights) = &args.shape_weights {
        let result = blend.blend(weights)?;
        // blend.json: a pair file from the first shape to the blend.
        let pair = Pair::new(
            shapes.name().map(|n| format!("{n}-blend")),
            shapes.shape(0).to_vec(),
            result.clone(),
            shapes.triangles().to_vec(),
        )
        .map_err(|defect| shapemorph::Error::Pair {
            name: "the blend".to_owned(),
            defect,
        })?;
        write_atomic(&staging.join("blend.json"), pair.to_json().as_bytes())?;
        let colours = blend_colours(shapes, std::slice::from_ref(weights));
        let trajectory = frames_trajectory(shapes.triangles(), vec![result], colours);
        let flat = RenderOptions {
            target_outline: false,
            ..*render
        };
        let scene = Scene::<D>::with_camera(&trajectory, &flat, camera);
        let image = scene.frames_at(&[0], scene.size()).remove(0);
        write_png(&staging.join("blend.png"), &image)?;
        // blend.svg: the blended outline as one SVG frame (the plane only; SVG is 2D).
        if D::DIM == 2 {
            let vector = shapemorph::render::vector::VectorScene::new(&scene)
                .map_err(|reason| shapemorph::Error::option("format", reason))?;
            write_atomic(&staging.join("blend.svg"), vector.frame_svg(0).as_bytes())?;
        }
        voice.report(
            &serde_json::json!({ "weights": weights, "metric_shape": blend.metric_shape() }),
        )?;
    }
    if args.grid {
        let picture = blend_grid(&blend, shapes, args.steps, render, camera)?;
        write_png(&staging.join("blend-grid.png"), &picture)?;
    }
    Ok(())
}
