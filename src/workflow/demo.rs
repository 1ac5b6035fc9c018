//! The report's figure 1 from a built-in pair: the same morph simulated twice, with the
//! shape-matching term alone (it stalls short of the target) and with the shape, edge, area
//! and centroid terms (it reaches the target). Both runs descend with `adaptive`, accelerated
//! gradient descent, and end where the descent left them (`end` relaxed): the figure shows the
//! report's relaxation itself, not the quasi-Newton path of the default `lbfgs` stepper.

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::input::builtin;
use crate::math::dim::Plane;
use crate::method::energy::Weights;
use crate::method::simulate::{End, Run, SimulateOptions, simulate};
use crate::method::stepper::StepperKind;
use crate::record::trajectory::Summary;
use crate::render::scene::{RenderOptions, Scene, shared_view};
use crate::workflow::compare::{Row, compare_frames, compare_image};
use crate::write::formats::Formats;
use crate::write::outdir::OutDir;
use crate::write::output::{ObjFrames, write_atomic, write_png, write_run_into};

/// The built-in pair the demo morphs.
pub const DEMO_EXAMPLE: &str = "bar-bend-180";

/// Frames in the demo's side-by-side animation `figure1.gif`.
pub const FIGURE_GIF_FRAMES: usize = 60;

/// One row of the demo's table.
#[derive(Clone, Debug)]
pub struct DemoRow {
    /// The sub-folder the run was written to (`shape-only`, `all-terms`).
    pub label: &'static str,
    /// The terms used, e.g. `shape+edge+area+centroid`.
    pub terms: String,
    /// How the run went.
    pub summary: Summary,
}

/// What the demo did.
#[derive(Clone, Debug)]
pub struct DemoReport {
    /// One row per run, top row of the figure first.
    pub rows: Vec<DemoRow>,
    /// The figure and animation written.
    pub files: Vec<PathBuf>,
}

impl DemoReport {
    /// The table the CLI prints.
    pub fn table(&self) -> String {
        let mut s = format!(
            "{:<10} {:<26} {:<10} {:>10} {:>11} {:>15}\n",
            "run", "terms", "converged", "iterations", "procrustes", "min area ratio"
        );
        for r in &self.rows {
            s.push_str(&format!(
                "{:<10} {:<26} {:<10} {:>10} {:>11.3e} {:>15.3}\n",
                r.label,
                r.terms,
                r.summary.converged,
                r.summary.iterations,
                r.summary.procrustes,
                r.summary.min_area_ratio
            ));
        }
        s
    }
}

/// Runs both simulations of figure 1 and writes `out/{shape-only,all-terms}/` (each a full
/// output folder with its own `morph.gif`), `out/figure1.png` (the two strips stacked and
/// labelled, top = shape term only) and `out/figure1.gif` (both rows moving together). All
/// pictures share one viewport, so the rows compare at the same scale. Claims `out`
/// ([`OutDir`]), so it ends holding exactly the demo's files.
pub fn demo(out: &Path, render: &RenderOptions) -> Result<DemoReport> {
    let dir = OutDir::claim(out)?;
    let mut report = demo_into(dir.staging(), render)?;
    report.files = report.files.iter().map(|p| dir.final_path(p)).collect();
    dir.commit(&DEMO_FILES)?;
    Ok(report)
}

/// The names the demo writes at the top of its folder.
pub const DEMO_FILES: [&str; 4] = ["shape-only", "all-terms", "figure1.png", "figure1.gif"];

/// The files of [`demo`] written straight into `out` (a claimed folder's staging), creating
/// it; the report's paths are under `out`.
pub fn demo_into(out: &Path, render: &RenderOptions) -> Result<DemoReport> {
    render.validate()?;
    let pair = builtin::example(DEMO_EXAMPLE)
        .ok_or_else(|| Error::option("demo", "the demo pair is missing"))?;
    let runs: Vec<(&'static str, Weights)> = vec![
        ("shape-only", Weights::SHAPE_ONLY),
        ("all-terms", Weights::default()),
    ];
    let results: Vec<(&'static str, Weights, Run)> = runs
        .into_iter()
        .map(|(label, weights)| {
            let options = SimulateOptions {
                weights,
                stepper: StepperKind::Adaptive,
                end: End::Relaxed,
                ..SimulateOptions::default()
            };
            simulate(&pair, &options, |_| {}).map(|run| (label, weights, run))
        })
        .collect::<Result<_>>()?;

    let scenes: Vec<Scene> = results
        .iter()
        .map(|(_, _, run)| Scene::<Plane>::new(&run.trajectory, render))
        .collect();
    let viewport = shared_view(&scenes, render, &());
    let scenes: Vec<Scene> = scenes.into_iter().map(|s| s.with_view(viewport)).collect();
    for ((label, _, run), scene) in results.iter().zip(&scenes) {
        write_run_into(
            &out.join(label),
            scene,
            Some(&run.log),
            Formats::DEFAULT,
            ObjFrames::Off,
        )?;
    }

    // The figure and its animation label each row with the terms it used.
    let rows: Vec<Row> = results
        .iter()
        .map(|(label, _, run)| Row::new(*label, &run.trajectory))
        .collect();
    let mut files = Vec::new();
    let path = out.join("figure1.png");
    let figure = compare_image::<Plane>(&rows, render, &()).map_err(|message| Error::Encode {
        path: path.clone(),
        message,
    })?;
    write_png(&path, &figure)?;
    files.push(path);

    let path = out.join("figure1.gif");
    let frames =
        compare_frames::<Plane>(&rows, render, &(), FIGURE_GIF_FRAMES).map_err(|message| {
            Error::Encode {
                path: path.clone(),
                message,
            }
        })?;
    let gif = crate::render::animation::encode_gif(&frames, render.delay_centiseconds(), true)
        .map_err(|message| Error::Encode {
            path: path.clone(),
            message,
        })?;
    write_atomic(&path, &gif)?;
    files.push(path);

    let rows = results
        .iter()
        .map(|(label, weights, run)| DemoRow {
            label,
            terms: weights.describe::<crate::math::dim::Plane>(),
            summary: run.trajectory.summary.clone(),
        })
        .collect();
    Ok(DemoReport { rows, files })
}
