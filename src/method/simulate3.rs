//! The shape-matching simulator in space (conventions §4 for triangle meshes; issue 6 item 4):
//! gradient descent on the energy of [`crate::method::energy3`] from X = P (with P's tetrisation
//! ghosts) until the mesh has Q's shape.
//!
//! It mirrors the 2D [simulator](mod@crate::method::simulate): the same steppers ([`crate::method::stepper`],
//! shared through [`crate::method::stepper::Objective`]), the same stopping rules ([`Stop`]:
//! converged at `tol`, iteration limit, stalled, step-failed, diverged; a non-finite start
//! refused naming the weights), the same frame selection
//! ([`FrameSelector`]) and the same energy log ([`LogRow`], with
//! `volume` set, bounded to [`MAX_LOG_ROWS`](crate::method::simulate::MAX_LOG_ROWS) rows). What is 3D:
//!
//! * the unknowns are the n mesh vertices followed by the ghosts of [`Tetrisation`]
//!   (`--tets face|edge`), initialised from the source pose's own ghosts; the energy compares
//!   them with the target's extended pose Q̂ (Q with its own ghosts);
//! * the Procrustes distance (progress and convergence) is over the mesh's n vertices only, with
//!   the best proper 3D rotation (Kabsch, [`crate::math::procrustes::procrustes_distance3`]), in
//!   normalised units;
//! * frames hold the mesh's n vertices only (ghosts are internal), in input units;
//! * `summary.min_area_ratio` is, in 3D, min over every iterate and tetrahedron of
//!   vₜ(X) / vₜ(source) with signed volumes of the tetrahedra (each iterate with its own
//!   ghosts): negative when a tetrahedron inverts, which unsigned face areas cannot show.
//!   It is taken in the volume term's pass ([`Energy3::watch_inversions`]), so
//!   `summary.flips` counts every iterate; `summary.crossing_frames` is `None` (not measured
//!   for surfaces);
//! * `--align` removes the best proper rigid motion of the mesh vertices (3D Kabsch) first.
//!
//! Normalisation: X̂ = (X − mean Q) / s with s the RMS distance of Q's mesh vertices from their
//! centroid; ghosts are placed on the normalised poses (their construction commutes with
//! translation and scaling).

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::math::procrustes::procrustes_distance3;
use crate::mesh::align::align3;
use crate::mesh::pair::Pair3;
use crate::mesh::tetrise::{TetMode, Tetrisation, signed_volume};
use crate::method::energy::Terms;
use crate::method::energy3::{Energy3, Evaluation3, Weights3};
use crate::method::simulate::{
    ACCURATE_BELOW, DIVERGENCE_FACTOR, LogRow, Normalisation, SimulateOptions, Stepping, Stop,
    StopRule, non_finite_start, run_loop,
};
use crate::method::stepper::{Advance, Stepper, StepperKind};
use crate::record::frames::{FrameSelector, FrameSpacing};
use crate::record::trajectory::{Frame, Inversions, Summary, Trajectory3};

/// Everything that defines a 3D simulation run: the 2D options plus the volume weight (in
/// [`Weights3`]) and the tetrisation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulateOptions3 {
    /// The term weights.
    pub weights: Weights3,
    /// Which ghost vertices make the tetrahedra (`--tets face|edge`).
    pub tets: TetMode,
    /// The stepper.
    pub stepper: StepperKind,
    /// Step size δ (the initial step for `adaptive`).
    pub step: f64,
    /// Momentum μ in [0, 1) for the `momentum` stepper.
    pub momentum: f64,
    /// The iteration limit.
    pub max_iters: usize,
    /// Convergence tolerance on the Procrustes distance of the mesh vertices (normalised units).
    pub tol: f64,
    /// Run the shape-matching alignment pre-pass first (3D Kabsch).
    pub align: bool,
    /// How many frames to keep (≥ 2).
    pub frames: usize,
    /// What the frames are spaced evenly along.
    pub spacing: FrameSpacing,
    /// Log every N-th iteration to the energy log (the last one is always logged).
    pub log_every: usize,
}

impl SimulateOptions3 {
    /// Default step δ (as in 2D).
    pub const DEFAULT_STEP: f64 = SimulateOptions::DEFAULT_STEP;
    /// Default momentum μ (as in 2D).
    pub const DEFAULT_MOMENTUM: f64 = SimulateOptions::DEFAULT_MOMENTUM;
    /// Default iteration limit (as in 2D).
    pub const DEFAULT_MAX_ITERS: usize = SimulateOptions::DEFAULT_MAX_ITERS;
    /// Default Procrustes tolerance (as in 2D, conventions §4).
    pub const DEFAULT_TOL: f64 = SimulateOptions::DEFAULT_TOL;
    /// Default number of frames (as in 2D).
    pub const DEFAULT_FRAMES: usize = SimulateOptions::DEFAULT_FRAMES;
    /// Default tetrisation: one ghost per interior edge. Coupling neighbouring faces through
    /// their shared ghost is what lets the descent bend a mesh far: with face ghosts
    /// `arm-raise-90` does not reach the tolerance in 50,000 iterations, with edge ghosts it
    /// converges in 2,206 (and the 270° tube in 2,403 instead of 9,385).
    pub const DEFAULT_TETS: TetMode = TetMode::Edge;

    /// Checks every value; the error names the CLI flag.
    pub fn validate(&self) -> Result<()> {
        let w = self.weights;
        for (flag, v) in [
            ("--w-shape", w.shape),
            ("--w-edge", w.edge),
            ("--w-area", w.area),
            ("--w-volume", w.volume),
            ("--w-centroid", w.centroid),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::option(
                    flag,
                    format!("{v} is not a finite weight ≥ 0"),
                ));
            }
        }
        if w.named().iter().all(|(_, v)| *v == 0.0) {
            return Err(Error::option(
                "--w-shape",
                "every weight is 0: there is nothing to minimise",
            ));
        }
        // The options shared with 2D are checked by the 2D rules.
        SimulateOptions {
            weights: Default::default(),
            stepper: self.stepper,
            step: self.step,
            momentum: self.momentum,
            max_iters: self.max_iters,
            tol: self.tol,
            align: self.align,
            frames: self.frames,
            spacing: self.spacing,
            log_every: self.log_every,
        }
        .validate()
    }
}

impl Default for SimulateOptions3 {
    fn default() -> Self {
        SimulateOptions3 {
            weights: Weights3::default(),
            tets: Self::DEFAULT_TETS,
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

/// The state of a 3D simulation after some iterations, as handed to observers.
#[derive(Clone, Copy, Debug)]
pub struct Iterate3<'a> {
    /// Iterations done so far (0 for the start).
    pub iteration: usize,
    /// The weighted energy terms (`volume` set).
    pub terms: Terms,
    /// The Procrustes distance of the mesh vertices to the target (normalised units).
    pub procrustes: f64,
    /// The step size the stepper will try next.
    pub step: f64,
    /// The mesh vertices, normalised (without the ghosts).
    pub normalised: &'a [DVec3],
}

/// The map between input units and normalised units for meshes: the centre and scale of Q's
/// mesh vertices (ghosts not included).
pub type Normalisation3 = Normalisation<DVec3>;

/// A running 3D simulation: call [`step`](Simulation3::step) until it returns a [`Stop`].
#[derive(Clone, Debug)]
pub struct Simulation3 {
    energy: Energy3,
    stepper: Stepper<DVec3>,
    norm: Normalisation3,
    tetrisation: Tetrisation,
    /// The target's mesh vertices, normalised.
    target: Vec<DVec3>,
    /// The unknowns: mesh vertices, then ghosts (normalised).
    x: Vec<DVec3>,
    grad: Vec<DVec3>,
    eval: Evaluation3,
    procrustes: f64,
    /// Σᵢ ‖Δxᵢ‖² over the mesh vertices and ghosts of the last step (normalised units).
    last_displacement_squared: f64,
    iteration: usize,
    max_iters: usize,
    tol: f64,
    bound: f64,
    /// The smallest non-zero weight: the floor of the energy scale of the stall test.
    floor: f64,
    stop: Option<Stop>,
    /// The run's first state in input units: P (or P' after alignment) with its ghosts.
    start: Vec<DVec3>,
}

impl Simulation3 {
    /// Starts a run from the pair's source (aligned first if the options say so).
    pub fn new(pair: &Pair3, options: &SimulateOptions3) -> Result<Simulation3> {
        options.validate()?;
        let pair = if options.align {
            align3(pair)
        } else {
            pair.clone()
        };
        let faces = pair.triangles();
        let n = pair.vertex_count();
        let tetrisation = Tetrisation::new(faces, n, options.tets);
        let norm = Normalisation3::of(pair.target());
        let target = norm.forward(pair.target());
        let target_extended = tetrisation.extend(&target, faces);
        let mut energy = Energy3::new(&target_extended, faces, &tetrisation, options.weights);
        let x = tetrisation.extend(&norm.forward(pair.source()), faces);
        // Every iterate's tetrahedra are measured against the start's, in the energy's pass.
        energy.watch_inversions(&x);
        crate::record::frames::check_held(
            FrameSelector::<()>::held_at_most(options.frames),
            x.len(),
            options.frames,
        )?;
        let mut grad = vec![DVec3::ZERO; x.len()];
        let eval = energy.evaluate(&x, Some(&mut grad));
        if !(eval.terms.total.is_finite() && eval.gradient_max.is_finite()) {
            let named = options.weights.named();
            return Err(non_finite_start(&named, |k| {
                let alone = options.weights.only(k);
                let mut grad = vec![DVec3::ZERO; x.len()];
                let e = Energy3::new(&target_extended, faces, &tetrisation, alone)
                    .evaluate(&x, Some(&mut grad));
                (e.terms.total, e.gradient_max)
            }));
        }
        let procrustes = procrustes_distance3(&x[..n], &target);
        let start = tetrisation.extend(pair.source(), faces);
        let mut sim = Simulation3 {
            stepper: Stepper::new(options.stepper, options.step, options.momentum, x.len()),
            energy,
            norm,
            tetrisation,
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
            floor: options.weights.smallest(),
            stop: None,
            start,
        };
        sim.stop = sim.check(None);
        Ok(sim)
    }

    /// The number of mesh vertices n.
    pub fn vertex_count(&self) -> usize {
        self.tetrisation.vertex_count()
    }

    /// The tetrisation in use.
    pub fn tetrisation(&self) -> &Tetrisation {
        &self.tetrisation
    }

    /// The current iterate.
    pub fn current(&self) -> Iterate3<'_> {
        Iterate3 {
            iteration: self.iteration,
            terms: self.eval.terms,
            procrustes: self.procrustes,
            step: self.stepper.step_size(),
            normalised: &self.x[..self.vertex_count()],
        }
    }

    /// The current mesh vertices in input units.
    pub fn vertices(&self) -> Vec<DVec3> {
        self.norm.inverse(&self.x[..self.vertex_count()])
    }

    /// The current mesh vertices and ghosts in input units.
    pub fn extended_vertices(&self) -> Vec<DVec3> {
        self.norm.inverse(&self.x)
    }

    /// The normalisation in use.
    pub fn normalisation(&self) -> Normalisation3 {
        self.norm
    }

    /// Why the run ended, once it has.
    pub fn stop(&self) -> Option<Stop> {
        self.stop
    }

    /// The current iterate's tetrahedra relative to the start's: the smallest signed-volume
    /// ratio vₜ(X) / vₜ(P̂) and how many are ≤ 0.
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
            Advance::Stuck | Advance::Failed { .. } => 0.0,
        };
        // As in 2D: the closed form from the moments, recomputed from residuals near `tol`.
        let estimate = self.eval.moments.procrustes_estimate();
        self.procrustes = if estimate < 2.0 * self.tol + ACCURATE_BELOW {
            procrustes_distance3(&self.x[..self.vertex_count()], &self.target)
        } else {
            estimate
        };
        self.stop = self.check(Some(advance));
        self.stop
    }

    /// The stopping rules of conventions §4, in order of precedence (as in 2D).
    fn check(&self, advance: Option<Advance>) -> Option<Stop> {
        StopRule {
            bound: self.bound,
            tol: self.tol,
            max_iters: self.max_iters,
            floor: self.floor,
        }
        .check(
            self.iteration,
            self.eval.terms.total,
            self.procrustes,
            &self.grad,
            advance,
            self.stepper.step_size(),
        )
    }
}

impl Stepping for Simulation3 {
    type Point = DVec3;
    type Iterate<'a> = Iterate3<'a>;

    fn current(&self) -> Iterate3<'_> {
        Simulation3::current(self)
    }

    fn stop(&self) -> Option<Stop> {
        self.stop
    }

    fn step(&mut self) -> Option<Stop> {
        Simulation3::step(self)
    }

    fn row(&self) -> LogRow {
        LogRow {
            iteration: self.iteration,
            terms: self.eval.terms,
            procrustes: self.procrustes,
        }
    }

    /// With the ghosts (the volume ratios need them; the run drops them afterwards).
    fn frame(&self) -> Frame<DVec3> {
        Frame {
            index: 0,
            t: None,
            iteration: Some(self.iteration),
            energy: Some(self.eval.terms),
            vertices: if self.iteration == 0 {
                self.start.clone()
            } else {
                self.extended_vertices()
            },
        }
    }

    /// Over every unknown, ghosts included (they move with the mesh).
    fn rms_displacement(&self) -> f64 {
        (self.last_displacement_squared / self.x.len() as f64).sqrt()
    }

    fn inversions(&self) -> Inversions {
        self.energy.inversions(&self.x, &self.eval)
    }
}

/// A finished 3D simulation: the trajectory, the energy log and why it stopped.
#[derive(Clone, Debug)]
pub struct Run3 {
    /// The frames (mesh vertices only) and summary.
    pub trajectory: Trajectory3,
    /// One row per logged iteration (`terms.volume` set).
    pub log: Vec<LogRow>,
    /// Why the run ended.
    pub stop: Stop,
}

/// min over `frames` and tetrahedra of vₜ(frame) / vₜ(source), signed volumes of extended
/// poses (mesh vertices, then ghosts): negative when a tetrahedron inverts.
pub fn min_volume_ratio<'a>(
    source: &[DVec3],
    tets: &Tetrisation,
    frames: impl IntoIterator<Item = &'a [DVec3]>,
) -> f64 {
    let base: Vec<f64> = tets
        .tets()
        .iter()
        .map(|&t| signed_volume(source, t))
        .collect();
    frames
        .into_iter()
        .flat_map(|v| {
            tets.tets()
                .iter()
                .zip(&base)
                .map(move |(&t, v0)| signed_volume(v, t) / v0)
        })
        .fold(f64::INFINITY, f64::min)
}

/// Runs a 3D simulation to its end, calling `observe` on every iterate (including the first).
///
/// As in 2D, the loop runs on a thread of rayon's pool.
pub fn simulate3(
    pair: &Pair3,
    options: &SimulateOptions3,
    observe: impl FnMut(&Iterate3) + Send,
) -> Result<Run3> {
    let mut result = None;
    rayon::scope(|_| result = Some(run_to_end(pair, options, observe)));
    result.unwrap_or_else(|| Err(Error::option("simulate", "the run did not start")))
}

/// The body of [`simulate3`].
fn run_to_end(
    pair: &Pair3,
    options: &SimulateOptions3,
    observe: impl FnMut(&Iterate3),
) -> Result<Run3> {
    let mut sim = Simulation3::new(pair, options)?;
    let n = sim.vertex_count();
    // Frames carry the ghosts out of the run loop (the frame API gives extended states).
    let (mut frames, log, stop, flips) = run_loop(
        &mut sim,
        options.frames,
        options.log_every,
        options.spacing,
        observe,
    );
    for f in &mut frames {
        f.vertices.truncate(n);
    }
    let trajectory = Trajectory3 {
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
            crossing_frames: None,
            stop: stop.name().to_owned(),
        },
    };
    Ok(Run3 {
        trajectory,
        log,
        stop,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::input::builtin3::bent_tube;
    use crate::math::geometry::{centroid, rms_radius};

    #[test]
    fn volume_ratio_is_one_at_the_source_and_minus_one_mirrored() {
        let pair = bent_tube(4, 5, 90.0).expect("tube");
        let tets = Tetrisation::new(pair.triangles(), pair.vertex_count(), TetMode::Face);
        let source = tets.extend(pair.source(), pair.triangles());
        assert!((min_volume_ratio(&source, &tets, [source.as_slice()]) - 1.0).abs() < 1e-12);
        let mirrored: Vec<DVec3> = source
            .iter()
            .map(|p| *p * DVec3::new(1.0, 1.0, -1.0))
            .collect();
        let r = min_volume_ratio(&source, &tets, [source.as_slice(), mirrored.as_slice()]);
        assert!((r + 1.0).abs() < 1e-12);
    }

    #[test]
    fn normalisation_round_trips_and_has_unit_radius() {
        let pair = bent_tube(4, 5, 90.0).expect("tube");
        let norm = Normalisation3::of(pair.target());
        let q = norm.forward(pair.target());
        assert!((rms_radius(&q) - 1.0).abs() < 1e-12);
        assert!(centroid(&q).length() < 1e-12);
        let back = norm.inverse(&q);
        assert!(
            back.iter()
                .zip(pair.target())
                .all(|(a, b)| (*a - *b).length() < 1e-12)
        );
    }
}
