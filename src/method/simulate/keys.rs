//! The simulator chasing a keyframe sequence (docs/conventions.md §7, "Simulated keys"): K ≥ 2
//! key shapes with one connectivity, each key the target of the next leg.
//!
//! Leg j (j = 1 … K − 1) is a pair simulation ([`simulate`], the same stepper and options,
//! `max_iters` per leg) from where leg j − 1 ended to key j. With the default `end` target a
//! converged leg's last frame is key j as placed (conventions §4), so the next leg starts at
//! that key. The legs' frames join into one trajectory: `frames` frames over the whole
//! sequence, key j at frame round(u_j (F − 1)) with u_j = (t_j − t_0) / (t_{K−1} − t_0) the
//! key times of [`KeyTimes`] (even by default, as for `interpolate --keys`, so one
//! `key_times` list places the keys alike in both commands, and every key's frame is known
//! before any leg runs: a descent's path length is not). The energy logs join with iterations
//! counted over the whole sequence, and `trajectory.json`'s `params` record the keys (`keys`,
//! `key_times`, `key_frames`) and one summary per leg (`legs`), whose `first_iteration`
//! marks the leg boundaries of `energy.csv` (its `leg` column, docs/formats.md).

use serde::Serialize;

use crate::error::{Error, Result};
use crate::math::point::Point;
use crate::mesh::pair::Pair;
use crate::mesh::shapes::Shapes;
use crate::method::blend::KeyTimes;
use crate::method::interpolate::InterpolateDim;
use crate::record::log::LogRow;
use crate::record::trajectory::{Flips, Frame, Summary, Trajectory};

use super::{Iterate, Run, SimulateDim, SimulateOptions, Stop, simulate};

/// How one leg of a key sequence went (one entry of `params.legs` in `trajectory.json`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Leg {
    /// The key this leg ends on (1 … K − 1).
    pub key: usize,
    /// The sequence's iteration this leg started at (the previous legs' iterations).
    pub first_iteration: usize,
    /// Iterations the leg took.
    pub iterations: usize,
    /// Why the leg stopped (the names of [`Stop::name`]).
    pub stop: String,
    /// For a stalled leg, which rule found it stationary.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// The leg reached its key within `tol`.
    pub converged: bool,
    /// The Procrustes distance of the leg's last iterate from its key (normalised units).
    #[serde(with = "crate::record::trajectory::lenient")]
    pub procrustes: f64,
}

/// A simulated key sequence: the joined run and how each leg went.
#[derive(Clone, Debug)]
pub struct KeysRun<D: crate::math::dim::Dim> {
    /// The joined trajectory and log; `stop` is the first leg's that did not converge (with
    /// its iteration counted over the sequence), or `converged`.
    pub run: Run<D>,
    /// One entry per leg that ran, in order (fewer than K − 1 when a leg failed).
    pub legs: Vec<Leg>,
    /// The frame index of each key reached: 0 for key 0, then each leg's last frame.
    pub key_frames: Vec<usize>,
}

/// The frame index of each key: round(u_j (F − 1)) for the key times `times`, checked to be
/// strictly increasing (every leg needs two frames); the error names `key_times` when the
/// times were given, else `frames`.
pub fn key_frames(times: &[f64], frames: usize, given: bool) -> Result<Vec<usize>> {
    let (t0, t1) = (times[0], times[times.len() - 1]);
    let last = (frames - 1) as f64;
    let at: Vec<usize> = times
        .iter()
        .map(|t| (((t - t0) / (t1 - t0)) * last).round() as usize)
        .collect();
    if let Some(j) = at.windows(2).position(|w| w[1] <= w[0]) {
        let field = if given { "key_times" } else { "frames" };
        return Err(Error::option(
            field,
            format!(
                "keys {j} and {} fall on the same frame {} of {frames}: give more frames or key \
                 times further apart (every leg needs at least two frames)",
                j + 1,
                at[j]
            ),
        ));
    }
    Ok(at)
}

/// Simulates the key sequence `shapes` (key 0 first) with `options` (its `frames` over the
/// whole sequence, `max_iters` per leg) at key times `times`, calling `observe` on every
/// iterate with iterations counted over the sequence. `align` is refused (it would move key
/// 0). A leg that does not converge hands its end to the next leg; a leg that fails
/// (diverged, step-failed) ends the sequence there.
pub fn simulate_keys<P: Point>(
    shapes: &Shapes<P>,
    options: &SimulateOptions,
    times: &KeyTimes,
    mut observe: impl FnMut(&Iterate<'_, P::Dim>) + Send,
) -> Result<KeysRun<P::Dim>>
where
    P::Dim: SimulateDim + InterpolateDim,
{
    options.validate_in::<P::Dim>()?;
    if options.align {
        return Err(Error::option(
            "align",
            "key sequences cannot align (the pre-pass would move key 0)",
        ));
    }
    let key_count = shapes.len();
    let key_times = times.resolve(key_count)?;
    let planned = key_frames(
        &key_times,
        options.frames,
        matches!(times, KeyTimes::Given(_)),
    )?;
    let triangles = shapes.triangles().to_vec();
    let mut x = shapes.shape(0).to_vec();
    let mut frames: Vec<Frame<P>> = Vec::new();
    let mut log: Vec<LogRow> = Vec::new();
    let mut legs: Vec<Leg> = Vec::new();
    let mut reached = vec![0usize];
    let mut flips = Flips::NONE;
    let mut offset = 0usize;
    let mut worst: Option<(Stop, Option<String>)> = None;
    let mut last_summary: Option<Summary> = None;
    for j in 1..key_count {
        let leg = Pair::new(
            shapes.name().map(|n| format!("{n}-leg-{j}")),
            x.clone(),
            shapes.shape(j).to_vec(),
            triangles.clone(),
        )
        .map_err(|e| Error::Numerical(format!("key leg {j}: its start is not valid: {e}")))?;
        let leg_options = SimulateOptions {
            frames: planned[j] - planned[j - 1] + 1,
            ..options.clone()
        };
        let first = j == 1;
        let r = simulate(&leg, &leg_options, |it| {
            if it.iteration > 0 || first {
                observe(&Iterate {
                    iteration: it.iteration + offset,
                    ..*it
                });
            }
        })?;
        let skip = usize::from(!first);
        log.extend(r.log.iter().skip(skip).map(|row| LogRow {
            iteration: row.iteration + offset,
            ..*row
        }));
        frames.extend(r.trajectory.frames.into_iter().skip(skip).map(|mut f| {
            f.iteration = f.iteration.map(|i| i + offset);
            f
        }));
        let s = &r.trajectory.summary;
        if s.flips.worst_ratio < flips.worst_ratio {
            flips.worst_ratio = s.flips.worst_ratio;
            flips.worst_at = s.flips.worst_at + offset;
        }
        flips.frames += s.flips.frames;
        flips.most_elements = flips.most_elements.max(s.flips.most_elements);
        legs.push(Leg {
            key: j,
            first_iteration: offset,
            iterations: s.iterations,
            stop: s.stop.clone(),
            reason: s.reason.clone(),
            converged: s.converged,
            procrustes: s.procrustes,
        });
        if worst.is_none() && r.stop != Stop::Converged {
            worst = Some((shifted(r.stop, offset), s.reason.clone()));
        }
        offset += s.iterations;
        reached.push(frames.len().saturating_sub(1));
        last_summary = Some(r.trajectory.summary);
        if let Some(f) = frames.last() {
            x = f.vertices.clone();
        }
        if r.stop.failure().is_some() {
            break;
        }
    }
    for (i, f) in frames.iter_mut().enumerate() {
        f.index = i;
    }
    let summary = last_summary.ok_or_else(|| Error::Numerical("keys: no leg ran".into()))?;
    let (stop, reason) = worst.unwrap_or((Stop::Converged, None));
    let mut params = <P::Dim as SimulateDim>::params(options);
    if let Some(map) = params.as_object_mut() {
        map.insert("keys".to_owned(), key_count.into());
        map.insert("key_times".to_owned(), key_times.into());
        map.insert("key_frames".to_owned(), reached.clone().into());
        map.insert(
            "legs".to_owned(),
            serde_json::to_value(&legs).unwrap_or_default(),
        );
    }
    let outline = <P::Dim as SimulateDim>::outline(&triangles);
    let crossing = <P::Dim as SimulateDim>::crossing_frames(&outline, &frames);
    let trajectory = Trajectory {
        command: "simulate".to_owned(),
        params,
        triangles,
        colours: None,
        key_colours: None,
        target: shapes.shape(key_count - 1).to_vec(),
        frames,
        view_box: None,
        summary: Summary {
            converged: stop == Stop::Converged && legs.len() == key_count - 1,
            iterations: offset,
            procrustes: summary.procrustes,
            min_area_ratio: flips.worst_ratio,
            flips,
            crossing_frames: crossing,
            stop: stop.name().to_owned(),
            reason,
        },
    };
    Ok(KeysRun {
        run: Run {
            trajectory,
            log,
            stop,
        },
        legs,
        key_frames: reached,
    })
}

/// `stop` with its iteration counted over the sequence (`offset` iterations before its leg).
fn shifted(stop: Stop, offset: usize) -> Stop {
    match stop {
        Stop::Diverged { iteration, step } => Stop::Diverged {
            iteration: iteration + offset,
            step,
        },
        Stop::StepFailed { iteration, step } => Stop::StepFailed {
            iteration: iteration + offset,
            step,
        },
        other => other,
    }
}

/// The leg of each energy-log row of a key run whose legs start at iterations `starts`
/// (`params.legs[..].first_iteration`): leg j (from 0) holds the iterations (s_j, s_{j+1}],
/// leg 0 also iteration 0, so a leg's boundary row (the state the next leg starts from) is the
/// last row of the leg that reached it.
pub fn leg_of(starts: &[usize], iteration: usize) -> usize {
    starts.iter().skip(1).filter(|&&s| s < iteration).count()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::input::builtin::key_set;
    use crate::mesh::shapes::AnyShapes;

    /// max_i ‖a_i − b_i‖ over the RMS radius of `b` about its centroid: how far a frame is
    /// from a key as placed (not up to a rigid motion), relative to the key's size.
    fn placed_gap<P: Point>(a: &[P], b: &[P]) -> f64 {
        let mean = b.iter().fold(P::ZERO, |s, p| s + *p) / b.len() as f64;
        let radius =
            (b.iter().map(|p| (*p - mean).length_squared()).sum::<f64>() / b.len() as f64).sqrt();
        a.iter()
            .zip(b)
            .map(|(x, y)| (*x - *y).length_squared().sqrt())
            .fold(0.0, f64::max)
            / radius
    }

    /// Checks a converged key run against its keys: the frame count, one leg per key after
    /// the first, key 0 as frame 0 bit for bit, and every leg's last frame on its key as
    /// placed, at the frames `at`.
    fn check_run<P: Point>(shapes: &Shapes<P>, run: &KeysRun<P::Dim>, frames: usize, at: &[usize])
    where
        P::Dim: crate::math::dim::Dim<Point = P>,
    {
        let t = &run.run.trajectory;
        assert_eq!(t.frames.len(), frames);
        assert_eq!(run.legs.len(), shapes.len() - 1);
        assert_eq!(run.key_frames, at);
        assert_eq!(t.params["key_frames"], serde_json::json!(at));
        assert_eq!(t.frames[0].vertices, shapes.shape(0));
        for (j, &f) in at.iter().enumerate() {
            let gap = placed_gap(&t.frames[f].vertices, shapes.shape(j));
            assert!(gap < 1e-9, "frame {f} is off key {j} by {gap:e}");
        }
        assert!(run.legs.iter().all(|l| l.converged));
        assert!(t.summary.converged);
        assert_eq!(
            t.summary.iterations,
            run.legs.iter().map(|l| l.iterations).sum::<usize>()
        );
        assert!(t.frames.iter().enumerate().all(|(i, f)| f.index == i));
        // One log over the sequence: iterations strictly increasing, ending at the total.
        let log = &run.run.log;
        assert!(log.windows(2).all(|w| w[0].iteration < w[1].iteration));
        assert_eq!(log.last().map(|r| r.iteration), Some(t.summary.iterations));
    }

    #[test]
    fn plane_keys_are_passed_at_their_frames() {
        let Some(AnyShapes::Plane(shapes)) = key_set("bar-keys") else {
            panic!("bar-keys is a plane key set")
        };
        let options = SimulateOptions {
            frames: 9,
            ..SimulateOptions::default()
        };
        let run = simulate_keys(&shapes, &options, &KeyTimes::Even, |_| {}).expect("runs");
        check_run(&shapes, &run, 9, &[0, 4, 8]);
        let given = KeyTimes::Given(vec![0.0, 0.25, 1.0]);
        let run = simulate_keys(&shapes, &options, &given, |_| {}).expect("runs");
        check_run(&shapes, &run, 9, &[0, 2, 8]);
        assert_eq!(
            run.run.trajectory.params["key_times"],
            serde_json::json!([0.0, 0.25, 1.0])
        );
        // Each leg is the pair simulation from the previous key to its key.
        let pair = shapes.pair(1, 2).expect("pair");
        let alone = simulate(
            &pair,
            &SimulateOptions {
                frames: 7,
                ..options.clone()
            },
            |_| {},
        )
        .expect("the second leg alone");
        let leg = &run.legs[1];
        assert_eq!(leg.iterations, alone.trajectory.summary.iterations);
        assert_eq!(leg.first_iteration, run.legs[0].iterations);
        for (a, b) in run.run.trajectory.frames[2..]
            .iter()
            .zip(&alone.trajectory.frames)
        {
            let gap = placed_gap(&a.vertices, &b.vertices);
            assert!(
                gap < 1e-9,
                "frame {} differs from the pair run by {gap:e}",
                a.index
            );
        }
    }

    #[test]
    fn space_keys_are_passed_at_their_frames() {
        let Some(AnyShapes::Space(shapes)) = key_set("tube-keys") else {
            panic!("tube-keys is a space key set")
        };
        let options = SimulateOptions {
            frames: 7,
            ..SimulateOptions::default()
        };
        let run = simulate_keys(&shapes, &options, &KeyTimes::Even, |_| {}).expect("runs");
        check_run(&shapes, &run, 7, &[0, 3, 6]);
    }

    #[test]
    fn a_leg_short_of_its_key_leaves_the_sequence_unconverged() {
        let Some(AnyShapes::Plane(shapes)) = key_set("bar-keys") else {
            panic!("bar-keys is a plane key set")
        };
        let options = SimulateOptions {
            frames: 9,
            max_iters: 3,
            ..SimulateOptions::default()
        };
        let mut seen = Vec::new();
        let run = simulate_keys(&shapes, &options, &KeyTimes::Even, |it| {
            seen.push(it.iteration)
        })
        .expect("runs");
        assert_eq!(
            run.legs.len(),
            2,
            "the next leg starts where the last one stopped"
        );
        assert!(run.legs.iter().all(|l| !l.converged && l.iterations == 3));
        let s = &run.run.trajectory.summary;
        assert!(!s.converged);
        assert_eq!(s.stop, "iteration-limit");
        assert_eq!(s.iterations, 6);
        assert_eq!(
            seen,
            (0..=6).collect::<Vec<_>>(),
            "iterations over the sequence"
        );
        assert_eq!(run.run.trajectory.frames.len(), 9);
        let e = simulate_keys(
            &shapes,
            &SimulateOptions {
                align: true,
                ..options
            },
            &KeyTimes::Even,
            |_| {},
        )
        .expect_err("align refused");
        assert!(e.to_string().contains("align"), "{e}");
    }

    #[test]
    fn key_frames_round_and_refuse_shared_frames() {
        assert_eq!(
            key_frames(&[0.0, 0.5, 1.0], 5, false).ok(),
            Some(vec![0, 2, 4])
        );
        assert_eq!(
            key_frames(&[0.0, 0.25, 1.0], 9, true).ok(),
            Some(vec![0, 2, 8])
        );
        let e = key_frames(&[0.0, 0.01, 1.0], 10, true).expect_err("shared frame");
        assert!(e.to_string().contains("key_times"), "{e}");
        let e = key_frames(&[0.0, 0.5, 1.0], 2, false).expect_err("too few frames");
        assert!(e.to_string().contains("frames"), "{e}");
    }

    #[test]
    fn rows_belong_to_the_leg_that_reached_them() {
        let starts = [0, 10, 25];
        let legs: Vec<usize> = [0, 1, 10, 11, 25, 26].map(|i| leg_of(&starts, i)).to_vec();
        assert_eq!(legs, vec![0, 0, 0, 1, 1, 2]);
    }
}
