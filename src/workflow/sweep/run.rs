//! Running a sweep: every run of a [`Grid`] (or of one [`Shard`] of it) through
//! [`simulate`], in parallel, each reduced to a [`RunRow`] as soon as it ends.
//!
//! **Parallelism.** One run per rayon task on a pool of `jobs` threads (at most one per run
//! and per core: [`worker_count`]); each run is
//! sequential inside (the simulator splits only meshes of more than `CHUNK` elements, and then
//! into the same pool, so nothing is oversubscribed). Rows are collected in run order, so the
//! result does not depend on the thread count or on which run finishes first; each run is
//! itself deterministic.
//!
//! **Memory.** A run holds at most its frame candidates while it runs (see
//! [`crate::record::frames`]) and no energy log; once it ends only its row and final vertices are
//! kept, never its iterates.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use glam::DVec2;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::mesh::pair::Pair;
use crate::method::simulate::simulate;
use crate::record::terms::Terms;

use super::grid::{Grid, Params, Shard};

/// The `stop` of a diverged run (`Stop::Diverged`'s name).
const DIVERGED: &str = "diverged";
/// The `stop` of a run whose stepper gave up (`Stop::StepFailed`'s name).
const STEP_FAILED: &str = "step-failed";

/// What a finished run keeps: its parameters, how it went, and its final vertices.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunRow {
    /// The run number r in the grid.
    pub run: usize,
    /// The varied parameters of the run.
    pub params: Params,
    /// Why it ended: `converged`, `iteration-limit`, `stalled`, `step-failed` or `diverged`.
    pub stop: String,
    /// True when the Procrustes distance fell below the tolerance.
    pub converged: bool,
    /// Iterations taken.
    pub iterations: usize,
    /// The final Procrustes distance (normalised units).
    #[serde(with = "lenient")]
    pub procrustes: f64,
    /// min over the run's iterates (kept as frames or not) and triangles of
    /// aₖ(X) / aₖ(source); ≤ 0 when a triangle flipped.
    #[serde(with = "lenient")]
    pub min_area_ratio: f64,
    /// How many iterates had a flipped triangle (`summary.flips.frames`).
    pub flipped_iterates: usize,
    /// The most triangles flipped in any one iterate (`summary.flips.most_elements`).
    pub most_flipped: usize,
    /// How many kept frames have a self-crossing outline (`summary.crossing_frames`).
    pub crossing_frames: usize,
    /// The final weighted energy terms (normalised units).
    pub energy: FinalEnergy,
    /// Wall time of the run in seconds (the only figure that differs between repeats).
    #[serde(with = "lenient")]
    pub wall_seconds: f64,
    /// The final frame in input units; `None` when a coordinate is not finite (a diverged
    /// run).
    pub vertices: Option<Vec<DVec2>>,
}

impl RunRow {
    /// True when a triangle flipped in some iterate or a kept frame's outline crossed itself.
    pub fn flipped(&self) -> bool {
        self.flipped_iterates > 0 || self.crossing_frames > 0 || self.min_area_ratio <= 0.0
    }

    /// True when the run converged, no triangle flipped in any iterate and no kept frame's
    /// outline crossed itself: the runs `sweep.md` lists first and `sweep.png` marks green.
    pub fn clean(&self) -> bool {
        self.converged && !self.flipped() && !self.min_area_ratio.is_nan()
    }

    /// True when the run diverged or its stepper gave up, a triangle flipped or an outline
    /// crossed itself (marked red in `sweep.png`).
    pub fn failed(&self) -> bool {
        self.stop == DIVERGED
            || self.stop == STEP_FAILED
            || self.min_area_ratio.is_nan()
            || self.flipped()
    }

    /// The ranking of `sweep.md`: clean runs first, then smaller Procrustes distance (NaN
    /// last), fewer iterations, smaller run number. Wall time plays no part.
    pub fn rank_cmp(&self, other: &RunRow) -> std::cmp::Ordering {
        let d = |r: &RunRow| {
            if r.procrustes.is_nan() {
                f64::INFINITY
            } else {
                r.procrustes
            }
        };
        other
            .clean()
            .cmp(&self.clean())
            .then(d(self).total_cmp(&d(other)))
            .then(self.iterations.cmp(&other.iterations))
            .then(self.run.cmp(&other.run))
    }
}

/// The final energy terms, each possibly non-finite (written as text then).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FinalEnergy {
    /// E.
    #[serde(with = "lenient")]
    pub total: f64,
    /// The weighted shape term.
    #[serde(with = "lenient")]
    pub shape: f64,
    /// The weighted edge term.
    #[serde(with = "lenient")]
    pub edge: f64,
    /// The weighted area term.
    #[serde(with = "lenient")]
    pub area: f64,
    /// The weighted centroid term.
    #[serde(with = "lenient")]
    pub centroid: f64,
}

impl From<Terms> for FinalEnergy {
    fn from(t: Terms) -> Self {
        FinalEnergy {
            total: t.total,
            shape: t.shape,
            edge: t.edge,
            area: t.area,
            centroid: t.centroid,
        }
    }
}

/// f64 in JSON that survives non-finite values: a number when finite, else the string
/// `"NaN"`, `"inf"` or `"-inf"` (JSON has no such numbers and serde_json would write null).
pub mod lenient {
    use serde::{Deserialize, Deserializer, Serializer, de::Error as _};

    /// Writes a number, or its Rust text when not finite.
    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        if v.is_finite() {
            s.serialize_f64(*v)
        } else {
            s.serialize_str(&v.to_string())
        }
    }

    /// Reads a number or one of `NaN`, `inf`, `-inf`.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Either {
            Number(f64),
            Text(String),
        }
        match Either::deserialize(d)? {
            Either::Number(v) => Ok(v),
            Either::Text(t) => match t.as_str() {
                "NaN" | "inf" | "-inf" => t.parse().map_err(D::Error::custom),
                _ => Err(D::Error::custom(format!("'{t}' is not a number"))),
            },
        }
    }
}

/// Runs one run of the grid and reduces it to its row.
pub fn run_one(pair: &Pair, grid: &Grid, r: usize) -> Result<RunRow> {
    let options = grid.options(r);
    let start = Instant::now();
    let run = simulate(pair, &options, |_| {})?;
    let wall_seconds = start.elapsed().as_secs_f64();
    let summary = run.trajectory.summary;
    // The final iterate (a diverged run leaves it out when a vertex of it is not finite).
    let last = run
        .trajectory
        .frames
        .last()
        .filter(|f| f.iteration == Some(summary.iterations));
    let vertices = last
        .map(|f| f.vertices.clone())
        .filter(|v| v.iter().all(|p| p.is_finite()));
    let energy = last.and_then(|f| f.energy).unwrap_or(Terms {
        total: f64::NAN,
        shape: f64::NAN,
        edge: f64::NAN,
        area: f64::NAN,
        centroid: f64::NAN,
        volume: None,
    });
    Ok(RunRow {
        run: r,
        params: grid.params(r),
        stop: summary.stop,
        converged: summary.converged,
        iterations: summary.iterations,
        procrustes: summary.procrustes,
        min_area_ratio: summary.min_area_ratio,
        flipped_iterates: summary.flips.frames,
        most_flipped: summary.flips.most_elements,
        crossing_frames: summary.crossing_frames.unwrap_or(0),
        energy: energy.into(),
        wall_seconds,
        vertices,
    })
}

/// The threads a sweep of `runs` runs uses when `jobs` are asked for: never more than the
/// runs, nor than the machine's cores (each run is CPU-bound, so more threads only spin and
/// share the cores), and at least one.
pub fn worker_count(jobs: usize, runs: usize) -> usize {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    jobs.min(runs).min(cores).max(1)
}

/// Runs every run of `shard` of `grid` on `pair`, `jobs` at a time (capped by
/// [`worker_count`]), calling
/// `progress(finished, total)` after each (from worker threads, in finishing order); returns
/// the rows in run order.
pub fn run_grid(
    pair: &Pair,
    grid: &Grid,
    shard: Shard,
    jobs: usize,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<RunRow>> {
    grid.validate()?;
    if jobs == 0 {
        return Err(Error::option("jobs", "must be at least 1"));
    }
    let runs: Vec<usize> = shard.runs(grid.len()).collect();
    let total = runs.len();
    let jobs = worker_count(jobs, total);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .thread_name(|i| format!("sweep-{i}"))
        .build()
        .map_err(|e| Error::Numerical(format!("cannot start {jobs} worker threads: {e}")))?;
    let finished = AtomicUsize::new(0);
    let rows: Vec<Result<RunRow>> = pool.install(|| {
        runs.par_iter()
            .with_max_len(1)
            .map(|&r| {
                let row = run_one(pair, grid, r);
                progress(finished.fetch_add(1, Ordering::Relaxed) + 1, total);
                row
            })
            .collect()
    });
    rows.into_iter().collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::input::builtin;
    use crate::method::simulate::SimulateOptions;
    use crate::workflow::sweep::grid::{Axes, Shared};
    use crate::workflow::sweep::values::Param;

    fn small_grid() -> Grid {
        let axes = Axes {
            step: Param::Step.parse("0.02,0.05").unwrap(),
            w_area: Param::WArea.parse("0,1").unwrap(),
            ..Axes::default()
        };
        let shared = Shared {
            max_iters: 150,
            ..Shared::default()
        };
        Grid::new(axes, shared).unwrap()
    }

    #[test]
    fn rows_equal_single_runs_in_run_order_whatever_the_thread_count() {
        let pair = builtin::example("bar-bend-90").unwrap();
        let grid = small_grid();
        let calls = AtomicUsize::new(0);
        let progress = |done: usize, total: usize| {
            assert!(done >= 1 && done <= total && total == 4);
            calls.fetch_add(1, Ordering::Relaxed);
        };
        let two = run_grid(&pair, &grid, Shard::WHOLE, 2, &progress).unwrap();
        let one = run_grid(&pair, &grid, Shard::WHOLE, 1, &|_, _| {}).unwrap();
        assert_eq!(calls.load(Ordering::Relaxed), 4);
        assert_eq!(two.len(), 4);
        for (r, (a, b)) in two.iter().zip(&one).enumerate() {
            assert_eq!(a.run, r);
            let timeless = |x: &RunRow| RunRow {
                wall_seconds: 0.0,
                ..x.clone()
            };
            assert_eq!(timeless(a), timeless(b));
            // The same figures as simulate() called directly with those options.
            let o = SimulateOptions {
                weights: a.params.weights.into(),
                step: a.params.step,
                max_iters: 150,
                end: crate::method::simulate::End::Relaxed,
                ..SimulateOptions::default()
            };
            let run = simulate(&pair, &o, |_| {}).unwrap();
            let s = &run.trajectory.summary;
            assert_eq!(
                (a.iterations, a.procrustes, a.min_area_ratio, a.converged),
                (s.iterations, s.procrustes, s.min_area_ratio, s.converged)
            );
            assert_eq!(
                a.vertices.as_deref(),
                Some(run.trajectory.frames.last().unwrap().vertices.as_slice())
            );
        }
        let shard = run_grid(&pair, &grid, Shard::new(2, 3).unwrap(), 2, &|_, _| {}).unwrap();
        assert_eq!(shard.iter().map(|r| r.run).collect::<Vec<_>>(), [1]);
    }

    #[test]
    fn ranking_puts_clean_runs_first_then_distance_iterations_number() {
        let pair = builtin::example("bar-bend-90").unwrap();
        let base = run_one(&pair, &small_grid(), 0).unwrap();
        let row = |run, converged, d, iters, ratio| RunRow {
            run,
            converged,
            procrustes: d,
            iterations: iters,
            min_area_ratio: ratio,
            wall_seconds: run as f64, // must not matter
            ..base.clone()
        };
        assert_eq!((base.flipped_iterates, base.crossing_frames), (0, 0));
        let mut rows = [
            row(0, false, 0.5, 10, 0.5),
            row(1, true, 1e-4, 10, -0.1), // converged but flipped
            row(2, true, 5e-4, 30, 0.5),
            row(3, true, 5e-4, 20, 0.5),
            row(4, false, f64::NAN, 5, 0.5),
            row(5, true, 5e-4, 20, 0.5),
            // converged, positive at the end, but flipped in some iterates
            RunRow {
                flipped_iterates: 3,
                most_flipped: 2,
                ..row(6, true, 2e-4, 10, 0.5)
            },
            // converged without flips, but an outline crossed itself
            RunRow {
                crossing_frames: 1,
                ..row(7, true, 3e-4, 10, 0.5)
            },
        ];
        assert!(!rows[6].clean() && rows[6].failed());
        assert!(!rows[7].clean() && rows[7].failed());
        rows.sort_by(RunRow::rank_cmp);
        let order: Vec<usize> = rows.iter().map(|r| r.run).collect();
        assert_eq!(order, [3, 5, 2, 1, 6, 7, 0, 4]);
    }

    #[test]
    fn non_finite_figures_survive_json() {
        let pair = builtin::example("bar-bend-90").unwrap();
        let mut row = run_one(&pair, &small_grid(), 0).unwrap();
        row.procrustes = f64::NAN;
        row.energy.total = f64::INFINITY;
        row.energy.shape = f64::NEG_INFINITY;
        let text = serde_json::to_string(&row).unwrap();
        let back: RunRow = serde_json::from_str(&text).unwrap();
        assert!(back.procrustes.is_nan());
        assert_eq!(
            (back.energy.total, back.energy.shape),
            (f64::INFINITY, f64::NEG_INFINITY)
        );
        assert_eq!(back.vertices, row.vertices);
        assert!(serde_json::from_str::<RunRow>(&text.replace("\"NaN\"", "\"nope\"")).is_err());
    }
}
