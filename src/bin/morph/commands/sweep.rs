//! `morph sweep`: a parameter sweep of the simulator (optionally one shard of it), or
//! `sweep merge` joining the shards' results.

use std::path::Path;

use shapemorph::Error;
use shapemorph::write::outdir::OutDir;

use super::{Outcome, claim_early, claim_or_default};
use crate::args::{SweepArgs, SweepCommand};
use crate::input::Input;
use crate::print::Voice;
use crate::progress::sweep_bar;

/// Runs `morph sweep`.
pub fn run(args: &SweepArgs, voice: Voice) -> anyhow::Result<Outcome> {
    use shapemorph::workflow::sweep::{self, Axes, Grid, Param, Shard, Shared, SweepFile};
    if let Some(SweepCommand::Merge(merge)) = &args.merge {
        let out = OutDir::claim(&merge.out)?;
        let files = merge
            .shards
            .iter()
            .map(|path| Ok((path.clone(), SweepFile::load(path)?)))
            .collect::<Result<Vec<_>, Error>>()?;
        let mut file = sweep::merge(&files)?;
        if let Some((w, h)) = merge.size {
            file.cell = [w, h];
        }
        sweep::write_sweep_into(out.staging(), &file)?;
        out.commit(&sweep::FILES)?;
        return report_sweep(&file, &merge.out, voice);
    }
    let a = &args.run;
    let mut axes = Axes {
        stepper: sweep::parse_steppers(&a.stepper)?,
        ..Axes::default()
    };
    for (param, text) in [
        (Param::Step, &a.step),
        (Param::Momentum, &a.momentum),
        (Param::WShape, &a.w_shape),
        (Param::WEdge, &a.w_edge),
        (Param::WArea, &a.w_area),
        (Param::WCentroid, &a.w_centroid),
    ] {
        *axes.values_mut(param) = param.parse(text)?;
    }
    let shared = Shared {
        max_iters: a.max_iters,
        tol: a.tol,
        align: a.align,
        frames: a.frames,
        spacing: a.spacing,
    };
    let grid = Grid::new(axes, shared)?;
    let shard = a.shard.as_deref().map(Shard::parse).transpose()?;
    let shard = shard.unwrap_or(Shard::WHOLE);
    sweep::picture_cells(&grid, a.size).map_err(|reason| Error::option("size", reason))?;
    let jobs = a
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    if jobs == 0 {
        return Err(Error::option("jobs", "'0': at least 1 run must go at a time").into());
    }
    let early = claim_early(a.out.as_deref(), false)?;
    let input = Input::load(&a.input)?;
    let out = claim_or_default(early, &input.name, "sweep")?;

    let bar = sweep_bar(voice, shard.runs(grid.len()).count() as u64);
    let rows = sweep::run_grid(&input.pair, &grid, shard, jobs, &|_, _| bar.inc(1))
        .map_err(|e| input.blame(e))?;
    bar.finish_and_clear();
    let file = SweepFile::new(
        &input.name,
        input.record.clone(),
        &input.pair,
        grid,
        shard,
        a.size,
        rows,
    );
    let dir = out.path().to_owned();
    sweep::write_sweep_into(out.staging(), &file)?;
    out.commit(&sweep::FILES)?;
    report_sweep(&file, &dir, voice)
}

/// Says how a sweep went: the JSON summary (rows, best run, out dir) or one human line.
pub fn report_sweep(
    file: &shapemorph::workflow::sweep::SweepFile,
    dir: &Path,
    voice: Voice,
) -> anyhow::Result<Outcome> {
    let best = file.ranked().first().copied();
    let clean = file.rows.iter().filter(|r| r.clean()).count();
    voice.report(&serde_json::json!({
        "rows": file.rows.len(),
        "runs": file.runs,
        "shard": file.shard.map(|s| s.to_string()),
        "clean": clean,
        "best": best.map(|b| serde_json::json!({
            "run": b.run,
            "params": b.params,
            "stop": b.stop,
            "converged": b.converged,
            "iterations": b.iterations,
            "procrustes": b.procrustes,
            "min_area_ratio": b.min_area_ratio,
            "flipped_iterates": b.flipped_iterates,
            "most_flipped": b.most_flipped,
            "crossing_frames": b.crossing_frames,
        })),
        "out": dir,
    }))?;
    let shard = file
        .shard
        .map(|s| format!(" (shard {s})"))
        .unwrap_or_default();
    voice.say(format_args!(
        "{}: {} of {} runs{shard}, {clean} converged without flips or crossings",
        file.name,
        file.rows.len(),
        file.runs
    ));
    if let Some(b) = best {
        voice.say(format_args!(
            "best: run {} ({}): {} after {} iterations, Procrustes distance {:.3e}, smallest area ratio {:.3}",
            b.run, b.params, b.stop, b.iterations, b.procrustes, b.min_area_ratio
        ));
    }
    voice.say(format_args!("wrote {}", dir.display()));
    Ok(Outcome::Done)
}
