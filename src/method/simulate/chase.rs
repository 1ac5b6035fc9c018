//! Continuation for hard cases (conventions §4, "Chasing"): the simulator chases a target that
//! moves from P to Q along the affine-map interpolation, in K stages.
//!
//! A large twist or turn can leave the descent in a local minimum of the flip-free states (the
//! `lbfgs` line search is then blocked by a collapsed triangle). The interpolation (polar or
//! exp, conventions §2) knows how to turn each triangle; its frames Q₁ … Q_K = Q at
//! t = k/K are intermediate targets near enough to one another that each stage's descent,
//! started where the previous one ended, reaches its own target. The stages' frames are joined
//! into one path, and the run's frames are chosen evenly along it and placed on Q as any run's.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::math::geometry::rms_distance;
use crate::math::point::Point;
use crate::mesh::pair::Pair;
use crate::method::interpolate::{Interp, InterpolateDim, InterpolateOptions, interpolate};
use crate::record::frames::FrameSelector;
use crate::record::log::LogRow;
use crate::record::trajectory::{Flips, Frame, Summary, Trajectory};

use super::options::{End, SimulateOptions};
use super::{Run, SimulateDim, Stop};

/// How a run chases the interpolated path: `stages` intermediate targets along `interp`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Chase {
    /// The number of stages K (intermediate targets at t = k/K, the last one Q).
    pub stages: usize,
    /// The interpolation the targets follow (`polar` or `exp`; `linear` also works but can
    /// crush triangles on the way).
    pub interp: Interp,
}

impl Chase {
    /// The most stages a run may have.
    pub const MAX_STAGES: usize = 1000;
    /// The default interpolation of the path.
    pub const DEFAULT_INTERP: Interp = Interp::Polar;
}

/// Runs the simulation of `options` (whose `chase` is set) as K stages, each a whole run from
/// where the last one ended to the next intermediate target. `observe` sees every stage's
/// iterates with iterations counted over the whole run.
pub(super) fn run<P: Point>(
    pair: &Pair<P>,
    options: &SimulateOptions,
    chase: Chase,
    mut observe: impl FnMut(&super::Iterate<'_, P::Dim>),
) -> Result<Run<P::Dim>>
where
    P::Dim: SimulateDim + InterpolateDim,
{
    if chase.stages == 0 || chase.stages > Chase::MAX_STAGES {
        return Err(Error::option(
            "chase",
            format!(
                "{} stages: give 1 to {} (or no chase)",
                chase.stages,
                Chase::MAX_STAGES
            ),
        ));
    }
    let pair = if options.align {
        <P::Dim as SimulateDim>::align(pair)
    } else {
        pair.clone()
    };
    let path = interpolate(
        &pair,
        &InterpolateOptions {
            interp: chase.interp,
            frames: chase.stages + 1,
            tets: options.tets,
            ..InterpolateOptions::default()
        },
    )?;
    let stage_options = SimulateOptions {
        end: End::Relaxed,
        chase: None,
        align: false,
        ..options.clone()
    };
    let mut x = pair.source().to_vec();
    let mut offset = 0usize;
    let mut log: Vec<LogRow> = Vec::new();
    let mut frames: Vec<Frame<P>> = Vec::new();
    let mut flips = Flips::NONE;
    let mut stop = Stop::Converged;
    let mut last_summary: Option<Summary> = None;
    let targets = &path.trajectory.frames[1..];
    for (k, target) in targets.iter().enumerate() {
        let stage = Pair::new(
            pair.name().map(|n| format!("{n}-stage-{}", k + 1)),
            x.clone(),
            // The last target is Q itself, not its round trip through the interpolation.
            if k + 1 == targets.len() {
                pair.target().to_vec()
            } else {
                target.vertices.clone()
            },
            pair.triangles().to_vec(),
        )
        .map_err(|e| Error::Numerical(format!("chase stage {}: {e}", k + 1)))?;
        let remaining = options.max_iters.saturating_sub(offset);
        let o = SimulateOptions {
            max_iters: remaining,
            ..stage_options.clone()
        };
        let r = super::simulate_one::<P::Dim>(&stage, &o, |it| {
            if it.iteration > 0 || k == 0 {
                let shifted = super::Iterate {
                    iteration: it.iteration + offset,
                    ..*it
                };
                observe(&shifted);
            }
        })?;
        let skip = usize::from(k > 0);
        log.extend(r.log.iter().skip(skip).map(|row| LogRow {
            iteration: row.iteration + offset,
            ..*row
        }));
        frames.extend(r.trajectory.frames.into_iter().skip(skip).map(|mut f| {
            f.iteration = f.iteration.map(|i| i + offset);
            f
        }));
        let f = r.trajectory.summary.flips;
        if f.worst_ratio < flips.worst_ratio {
            flips.worst_ratio = f.worst_ratio;
            flips.worst_at = f.worst_at + offset;
        }
        flips.frames += f.frames;
        flips.most_elements = flips.most_elements.max(f.most_elements);
        offset += r.trajectory.summary.iterations;
        stop = r.stop;
        last_summary = Some(r.trajectory.summary);
        if let Some(f) = frames.last() {
            x = f.vertices.clone();
        }
        let last_stage = k + 1 == targets.len();
        if !last_stage && r.stop != Stop::Converged {
            // A stage that could not reach its target ends the chase where it stopped.
            break;
        }
    }
    let summary = last_summary.ok_or_else(|| Error::Numerical("chase: no stage ran".into()))?;
    // The stages' frames form one path; choose the run's frames evenly along it. Each stage's
    // energies measure its own target, so the chosen frames carry none (energy.csv holds the
    // stages' logs).
    let last_frame = frames
        .pop()
        .ok_or_else(|| Error::Numerical("chase: no frames".into()))?;
    let mut selector = FrameSelector::new(options.frames);
    let mut key = 0.0;
    let mut previous: Option<Vec<P>> = None;
    for mut f in frames {
        if let Some(p) = &previous {
            key += rms_distance(p, &f.vertices);
        }
        previous = Some(f.vertices.clone());
        f.energy = None;
        selector.offer(key, || f);
    }
    if let Some(p) = &previous {
        key += rms_distance(p, &last_frame.vertices);
    }
    let last_frame = Frame {
        energy: None,
        ..last_frame
    };
    let placed = selector.finish_along(key, last_frame, super::Simulation::<P::Dim>::between);
    let fractions: Vec<f64> = placed.iter().map(|p| p.fraction).collect();
    let mut frames: Vec<Frame<P>> = placed.into_iter().map(|p| p.payload).collect();
    for (i, f) in frames.iter_mut().enumerate() {
        f.index = i;
    }
    super::place_frames::<P::Dim>(&mut frames, &fractions, pair.target(), options, stop)?;
    let outline = <P::Dim as SimulateDim>::outline(pair.triangles());
    let crossing = <P::Dim as SimulateDim>::crossing_frames(&outline, &frames);
    let trajectory = Trajectory {
        command: "simulate".to_owned(),
        params: <P::Dim as SimulateDim>::params(options),
        triangles: pair.triangles().to_vec(),
        colours: pair.colours().map(<[_]>::to_vec),
        key_colours: None,
        target: pair.target().to_vec(),
        frames,
        view_box: None,
        summary: Summary {
            iterations: offset,
            min_area_ratio: flips.worst_ratio,
            flips,
            crossing_frames: crossing,
            ..summary
        },
    };
    Ok(Run {
        trajectory,
        log,
        stop,
    })
}
