//! The shape-matching simulator (conventions §4; report §2.2): gradient descent on the energy of
//! [`crate::energy`] from X = P until X has Q's shape.
//!
//! [`Simulation`] is the stepping API: it hands back each iterate, so a caller can watch a run
//! or drive it. [`simulate`] runs it to the end, chooses the frames as it goes (bounded memory,
//! see [`crate::frames`]) and returns a [`Run`]: the [`Trajectory`] and the per-iteration
//! energy log.
//!
//! All work is in normalised units: X̂ = (X − mean Q) / s with s the RMS radius of Q; frames are
//! mapped back to input units. Triangles are re-oriented (for the energy only) so that every
//! target triangle has positive signed area.

use glam::DVec2;
use serde::{Deserialize, Serialize};

use crate::align::align;
use crate::crossing::crossing_frames;
use crate::energy::{Energy, Evaluation, Terms, Weights};
use crate::error::{Error, Result};
use crate::frames::{FrameSelector, FrameSpacing};
use crate::geometry::{centroid, rms_radius, triangle_area};
use crate::pair::{Pair, Triangle};
use crate::point::Point;
use crate::procrustes::procrustes_distance;
use crate::stepper::{Advance, Stepper, StepperKind};
use crate::trajectory::{Flips, Frame, Inversions, Summary, Trajectory};

/// Everything that defines a simulation run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulateOptions {
    /// The term weights.
    pub weights: Weights,
    /// The stepper.
    pub stepper: StepperKind,
    /// Step size δ (the initial step for `adaptive`).
    pub step: f64,
    /// Momentum μ in [0, 1) for the `momentum` stepper.
    pub momentum: f64,
    /// The iteration limit.
    pub max_iters: usize,
    /// Convergence tolerance on the Procrustes distance (normalised units).
    pub tol: f64,
    /// Run the shape-matching alignment pre-pass first (conventions §3).
    pub align: bool,
    /// How many frames to keep (≥ 2).
    pub frames: usize,
    /// What the frames are spaced evenly along.
    pub spacing: FrameSpacing,
    /// Log every N-th iteration to the energy log (the last one is always logged).
    pub log_every: usize,
}

impl SimulateOptions {
    /// Default step δ: stable for `gd` on the built-in examples, and the starting step of
    /// `adaptive`.
    pub const DEFAULT_STEP: f64 = 0.05;
    /// Default momentum μ.
    pub const DEFAULT_MOMENTUM: f64 = 0.9;
    /// Default iteration limit.
    pub const DEFAULT_MAX_ITERS: usize = 50_000;
    /// Default Procrustes tolerance (conventions §4).
    pub const DEFAULT_TOL: f64 = 1e-3;
    /// Default number of frames.
    pub const DEFAULT_FRAMES: usize = 60;

    /// Checks every value; the error names the CLI flag.
    pub fn validate(&self) -> Result<()> {
        let w = self.weights;
        for (flag, v) in [
            ("--w-shape", w.shape),
            ("--w-edge", w.edge),
            ("--w-area", w.area),
            ("--w-centroid", w.centroid),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::option(
                    flag,
                    format!("{v} is not a finite weight ≥ 0"),
                ));
            }
        }
        if w.shape + w.edge + w.area + w.centroid == 0.0 {
            return Err(Error::option(
                "--w-shape",
                "every weight is 0: there is nothing to minimise",
            ));
        }
        if !(self.step.is_finite() && self.step > 0.0) {
            return Err(Error::option(
                "--step",
                format!("{} is not a finite step > 0", self.step),
            ));
        }
        if !(self.momentum.is_finite() && (0.0..1.0).contains(&self.momentum)) {
            return Err(Error::option(
                "--momentum",
                format!("{} is not in [0, 1)", self.momentum),
            ));
        }
        if !(self.tol.is_finite() && self.tol >= 0.0) {
            return Err(Error::option(
                "--tol",
                format!("{} is not a finite tolerance ≥ 0", self.tol),
            ));
        }
        if self.frames < 2 {
            return Err(Error::option(
                "--frames",
                format!("{} frames: a morph needs at least 2", self.frames),
            ));
        }
        if self.log_every == 0 {
            return Err(Error::option("--log-every", "must be at least 1"));
        }
        Ok(())
    }
}

impl Default for SimulateOptions {
    fn default() -> Self {
        SimulateOptions {
            weights: Weights::default(),
            stepper: StepperKind::default(),
            step: Self::DEFAULT_STEP,
            momentum: Self::DEFAULT_MOMENTUM,
            max_iters: Self::DEFAULT_MAX_ITERS,
            tol: Self::DEFAULT_TOL,
            align: false,
            frames: Self::DEFAULT_FRAMES,
            spacing: FrameSpacing::default(),
            log_every: 1,
        }
    }
}

/// Why a run ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Stop {
    /// The Procrustes distance fell below the tolerance.
    Converged,
    /// The iteration limit was reached first (a valid result, as in the report's top row).
    IterationLimit,
    /// The state stopped moving short of the target: a stationary point of the energy.
    Stalled,
    /// The energy became non-finite or grew without bound at `iteration`.
    Diverged {
        /// The iteration at which divergence was detected.
        iteration: usize,
        /// The step size in use.
        step: f64,
    },
}

impl Stop {
    /// The name used in `trajectory.json`.
    pub fn name(&self) -> &'static str {
        match self {
            Stop::Converged => "converged",
            Stop::IterationLimit => "iteration-limit",
            Stop::Stalled => "stalled",
            Stop::Diverged { .. } => "diverged",
        }
    }
}

/// The energy is said to grow without bound once it exceeds this factor times
/// max(E(P), 1).
pub const DIVERGENCE_FACTOR: f64 = 1e6;

/// A gradient whose largest component is below this (normalised units) marks a stationary
/// point: the run has stalled.
pub const STALL_GRADIENT: f64 = 1e-12;

/// Procrustes distances estimated below this (plus twice the tolerance) are recomputed from
/// the residuals rather than trusted to the closed form.
pub const ACCURATE_BELOW: f64 = 1e-6;

/// The state of a simulation after some iterations, as handed to observers.
#[derive(Clone, Copy, Debug)]
pub struct Iterate<'a> {
    /// Iterations done so far (0 for the start).
    pub iteration: usize,
    /// The weighted energy terms.
    pub terms: Terms,
    /// The Procrustes distance to the target (normalised units).
    pub procrustes: f64,
    /// The step size the stepper will try next.
    pub step: f64,
    /// The vertices, normalised.
    pub normalised: &'a [DVec2],
}

/// One row of the energy log (`energy.csv`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LogRow {
    /// The iteration.
    pub iteration: usize,
    /// The weighted energy terms.
    pub terms: Terms,
    /// The Procrustes distance to the target.
    pub procrustes: f64,
}

/// The map between input units and normalised units: X̂ = (X − center) / scale, in the plane
/// or in space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Normalisation<P = DVec2> {
    /// mean(Q).
    pub center: P,
    /// s, the RMS radius of Q.
    pub scale: f64,
}

impl<P: Point> Normalisation<P> {
    /// The normalisation of conventions §4 for target `q`.
    pub fn of(q: &[P]) -> Normalisation<P> {
        Normalisation {
            center: centroid(q),
            scale: rms_radius(q),
        }
    }

    /// Input units to normalised.
    pub fn forward(&self, points: &[P]) -> Vec<P> {
        points
            .iter()
            .map(|p| (*p - self.center) / self.scale)
            .collect()
    }

    /// Normalised to input units.
    pub fn inverse(&self, points: &[P]) -> Vec<P> {
        points
            .iter()
            .map(|p| *p * self.scale + self.center)
            .collect()
    }
}

/// A running simulation: call [`step`](Simulation::step) until it returns a [`Stop`].
#[derive(Clone, Debug)]
pub struct Simulation {
    energy: Energy,
    stepper: Stepper,
    norm: Normalisation,
    target: Vec<DVec2>,
    x: Vec<DVec2>,
    grad: Vec<DVec2>,
    eval: Evaluation,
    procrustes: f64,
    /// Σᵢ ‖Δxᵢ‖² of the last step (normalised units).
    last_displacement_squared: f64,
    iteration: usize,
    max_iters: usize,
    tol: f64,
    bound: f64,
    stop: Option<Stop>,
    /// The run's first frame in input units: P, or P' after alignment.
    start: Vec<DVec2>,
}

impl Simulation {
    /// Starts a run from the pair's source (aligned first if the options say so).
    pub fn new(pair: &Pair, options: &SimulateOptions) -> Result<Simulation> {
        options.validate()?;
        let pair = if options.align {
            align(pair)
        } else {
            pair.clone()
        };
        let norm = Normalisation::of(pair.target());
        let target = norm.forward(pair.target());
        let triangles = oriented_on(&target, pair.triangles());
        let mut energy = Energy::new(&target, &triangles, options.weights);
        let x = norm.forward(pair.source());
        // Every iterate's triangles are measured against the start's, in the energy's pass.
        energy.watch_inversions(&x);
        let mut grad = vec![DVec2::ZERO; x.len()];
        let eval = energy.evaluate(&x, Some(&mut grad));
        let procrustes = procrustes_distance(&x, &target);
        let mut sim = Simulation {
            stepper: Stepper::new(options.stepper, options.step, options.momentum, x.len()),
            energy,
            norm,
            target,
            bound: DIVERGENCE_FACTOR * eval.terms.total.max(1.0),
            x,
            grad,
            eval,
            procrustes,
            last_displacement_squared: 0.0,
            iteration: 0,
            max_iters: options.max_iters,
            tol: options.tol,
            stop: None,
            start: pair.source().to_vec(),
        };
        sim.stop = sim.check(false);
        Ok(sim)
    }

    /// The current iterate.
    pub fn current(&self) -> Iterate<'_> {
        Iterate {
            iteration: self.iteration,
            terms: self.eval.terms,
            procrustes: self.procrustes,
            step: self.stepper.step_size(),
            normalised: &self.x,
        }
    }

    /// The current vertices in input units.
    pub fn vertices(&self) -> Vec<DVec2> {
        self.norm.inverse(&self.x)
    }

    /// The normalisation in use.
    pub fn normalisation(&self) -> Normalisation {
        self.norm
    }

    /// Why the run ended, once it has.
    pub fn stop(&self) -> Option<Stop> {
        self.stop
    }

    /// The current iterate's triangles relative to the start's: the smallest signed-area
    /// ratio aₖ(X) / aₖ(P) and how many are ≤ 0.
    pub fn inversions(&self) -> Inversions {
        self.energy.inversions(&self.x, &self.eval)
    }

    /// Advances one iteration (unless the run has ended) and returns the stop reason once the
    /// run is over.
    pub fn step(&mut self) -> Option<Stop> {
        if self.stop.is_some() {
            return self.stop;
        }
        let advance = self.stepper.advance(
            &mut self.energy,
            &mut self.x,
            &mut self.grad,
            &mut self.eval,
        );
        self.iteration += 1;
        self.last_displacement_squared = match advance {
            Advance::Moved {
                displacement_squared,
            } => displacement_squared,
            Advance::Stuck => 0.0,
        };
        // The closed form from the evaluation's moments is accurate to ~1e-8; near the
        // tolerance (or below what it resolves) the distance is recomputed from residuals.
        let estimate = self.eval.moments.procrustes_estimate();
        self.procrustes = if estimate < 2.0 * self.tol + ACCURATE_BELOW {
            procrustes_distance(&self.x, &self.target)
        } else {
            estimate
        };
        self.stop = self.check(advance == Advance::Stuck);
        self.stop
    }

    /// The stopping rules of conventions §4, in order of precedence.
    fn check(&self, stuck: bool) -> Option<Stop> {
        StopRule {
            bound: self.bound,
            tol: self.tol,
            max_iters: self.max_iters,
        }
        .check(
            self.iteration,
            self.eval.terms.total,
            self.procrustes,
            &self.grad,
            stuck,
            self.stepper.step_size(),
        )
    }
}

/// The stopping rules of conventions §4, shared by the 2D and 3D simulators.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StopRule {
    /// The energy above which the run has diverged ([`DIVERGENCE_FACTOR`] × the first).
    pub bound: f64,
    /// The Procrustes tolerance.
    pub tol: f64,
    /// The iteration limit.
    pub max_iters: usize,
}

impl StopRule {
    /// Why the run ends after `iteration` with energy `total`, Procrustes distance `procrustes`
    /// and gradient `grad` (`stuck`: the stepper could not move; `step`: its step size), or
    /// `None` to go on. Diverged before converged before stalled before the iteration limit.
    pub fn check<P: Point>(
        &self,
        iteration: usize,
        total: f64,
        procrustes: f64,
        grad: &[P],
        stuck: bool,
        step: f64,
    ) -> Option<Stop> {
        if !total.is_finite() || total > self.bound || !procrustes.is_finite() {
            return Some(Stop::Diverged { iteration, step });
        }
        if procrustes < self.tol {
            return Some(Stop::Converged);
        }
        if stuck || grad.iter().all(|g| g.max_abs() < STALL_GRADIENT) {
            return Some(Stop::Stalled);
        }
        if iteration >= self.max_iters {
            return Some(Stop::IterationLimit);
        }
        None
    }
}

/// The triangles with each one's corners ordered so that its area on `target` is positive.
pub fn oriented_on(target: &[DVec2], triangles: &[Triangle]) -> Vec<Triangle> {
    triangles
        .iter()
        .map(|&t| {
            if triangle_area(target, t) < 0.0 {
                [t[0], t[2], t[1]]
            } else {
                t
            }
        })
        .collect()
}

/// What the shared run loop needs of a simulation, in the plane ([`Simulation`]) or in space
/// ([`crate::simulate3::Simulation3`]).
pub(crate) trait Stepping {
    /// The vertex type of its frames.
    type Point: Point;
    /// What an observer is shown of each iterate.
    type Iterate<'a>
    where
        Self: 'a;
    /// The current iterate, for observers.
    fn current(&self) -> Self::Iterate<'_>;
    /// Why the run ended, once it has.
    fn stop(&self) -> Option<Stop>;
    /// Advances one iteration.
    fn step(&mut self) -> Option<Stop>;
    /// The energy log's row of the current iterate.
    fn row(&self) -> LogRow;
    /// The current iteration's frame (its vertices in input units: the start itself at
    /// iteration 0, not its round trip through normalised units), numbered later.
    fn frame(&self) -> Frame<Self::Point>;
    /// sqrt(mean ‖Δx‖²) of the last step over every unknown: the displacement spacing's key.
    fn rms_displacement(&self) -> f64;
    /// The current iterate's elements relative to the start's (from the energy's pass).
    fn inversions(&self) -> Inversions;
}

/// Runs `sim` to its end, choosing `frames` frames along `spacing` as it goes (in bounded
/// memory) and logging every `log_every`-th iteration and the last: the loop both simulators
/// share. Returns the numbered frames, the log, why the run stopped, and the inversions of
/// every iterate (kept as a frame or not).
pub(crate) fn run_loop<S: Stepping>(
    sim: &mut S,
    frames: usize,
    log_every: usize,
    spacing: FrameSpacing,
    mut observe: impl FnMut(&S::Iterate<'_>),
) -> (Vec<Frame<S::Point>>, Vec<LogRow>, Stop, Flips) {
    let mut selector = FrameSelector::new(frames);
    let mut log = Vec::new();
    let mut progress = 0.0;
    let mut flips = Flips::NONE;
    let stop = loop {
        observe(&sim.current());
        flips.record(sim.row().iteration, sim.inversions());
        if let Some(stop) = sim.stop() {
            break stop;
        }
        let row = sim.row();
        if row.iteration.is_multiple_of(log_every) {
            log.push(row);
        }
        selector.offer(progress, || sim.frame());
        sim.step();
        progress += match spacing {
            FrameSpacing::Iterations => 1.0,
            FrameSpacing::Displacement => sim.rms_displacement(),
        };
    };
    log.push(sim.row());
    let last = sim.frame();
    let mut frames = selector.finish(progress, last);
    for (i, f) in frames.iter_mut().enumerate() {
        f.index = i;
    }
    (frames, log, stop, flips)
}

impl Stepping for Simulation {
    type Point = DVec2;
    type Iterate<'a> = Iterate<'a>;

    fn current(&self) -> Iterate<'_> {
        Simulation::current(self)
    }

    fn stop(&self) -> Option<Stop> {
        self.stop
    }

    fn step(&mut self) -> Option<Stop> {
        Simulation::step(self)
    }

    fn row(&self) -> LogRow {
        LogRow {
            iteration: self.iteration,
            terms: self.eval.terms,
            procrustes: self.procrustes,
        }
    }

    fn frame(&self) -> Frame {
        Frame {
            index: 0,
            t: None,
            iteration: Some(self.iteration),
            energy: Some(self.eval.terms),
            vertices: if self.iteration == 0 {
                self.start.clone()
            } else {
                self.vertices()
            },
        }
    }

    fn rms_displacement(&self) -> f64 {
        (self.last_displacement_squared / self.x.len() as f64).sqrt()
    }

    fn inversions(&self) -> Inversions {
        self.energy.inversions(&self.x, &self.eval)
    }
}

/// A finished simulation: the trajectory, the energy log and why it stopped.
#[derive(Clone, Debug)]
pub struct Run {
    /// The frames and summary.
    pub trajectory: Trajectory,
    /// One row per logged iteration.
    pub log: Vec<LogRow>,
    /// Why the run ended.
    pub stop: Stop,
}

/// Runs a simulation to its end, calling `observe` on every iterate (including the first).
///
/// The loop runs on a thread of rayon's pool, so the parallel passes of every iteration start
/// from inside the pool rather than being handed over to it (a wake-up each).
pub fn simulate(
    pair: &Pair,
    options: &SimulateOptions,
    observe: impl FnMut(&Iterate) + Send,
) -> Result<Run> {
    let mut result = None;
    rayon::scope(|_| result = Some(run_to_end(pair, options, observe)));
    result.unwrap_or_else(|| Err(Error::option("simulate", "the run did not start")))
}

/// The body of [`simulate`].
fn run_to_end(
    pair: &Pair,
    options: &SimulateOptions,
    observe: impl FnMut(&Iterate),
) -> Result<Run> {
    let mut sim = Simulation::new(pair, options)?;
    let (frames, log, stop, flips) = run_loop(
        &mut sim,
        options.frames,
        options.log_every,
        options.spacing,
        observe,
    );
    let crossing = crossing_frames(
        pair.triangles(),
        frames.iter().map(|f| f.vertices.as_slice()),
    );
    let trajectory = Trajectory {
        command: "simulate".to_owned(),
        params: serde_json::to_value(options).unwrap_or_default(),
        triangles: pair.triangles().to_vec(),
        target: pair.target().to_vec(),
        frames,
        summary: Summary {
            converged: stop == Stop::Converged,
            iterations: sim.iteration,
            procrustes: sim.procrustes,
            min_area_ratio: flips.worst_ratio,
            flips,
            crossing_frames: Some(crossing),
            stop: stop.name().to_owned(),
        },
    };
    Ok(Run {
        trajectory,
        log,
        stop,
    })
}
