//! The shape-matching simulator (conventions §4; report §2.2), in the plane and in space:
//! gradient descent on the energy of [`crate::method::energy`] from X = P until X has Q's
//! shape.
//!
//! [`Simulation`] is the stepping API: it hands back each iterate, so a caller can watch a run
//! or drive it. [`simulate`] runs it to the end, chooses the frames as it goes (bounded memory,
//! see [`crate::record::frames`]) and returns a [`Run`]: the [`Trajectory`] and the per-iteration
//! energy log. Both are written once over the dimension (`D: SimulateDim`, [`Plane`] or
//! [`Space`]); what truly differs sits in `plane.rs` and `space.rs` behind [`SimulateDim`]: how
//! the unknowns and the energy are set up (in space the mesh vertices are followed by the
//! ghosts of the tetrisation, [`crate::mesh::tetrise`], and the energy compares them with the
//! target's extended pose), how a run is aligned first, what its `trajectory.json` records of
//! the options, and whether frame crossings are counted (plane only).
//!
//! The energy log is bounded: one row per `log_every`-th iteration while the run is short, and
//! once [`MAX_LOG_ROWS`] rows are held, every other row is dropped and the stride doubled, so
//! a run of any length keeps at most [`MAX_LOG_ROWS`] rows: those at the multiples of
//! `log_every × 2ᵏ` for the smallest k that fits, plus the last iterate (where the stop
//! reason was decided). The first row (iteration 0) is always kept.
//!
//! Stop reasons (conventions §4) say what happened: `stalled` only at a stationary point (the
//! gradient is tiny relative to the energy scale, [`STALL_GRADIENT`], or the energy cannot
//! resolve a smaller step), `step-failed` when the adaptive stepper ran out of step sizes
//! while the gradient still promised a decrease (huge weights), `diverged` when the energy
//! became non-finite or grew without bound. A start whose energy or gradient is already
//! non-finite is refused by [`Simulation::new`], naming the weight(s) responsible.
//!
//! All work is in normalised units ([`Normalisation`]): X̂ = (X − mean Q) / s with s the RMS
//! radius of Q's mesh vertices; frames are mapped back to input units and hold the mesh
//! vertices only. The Procrustes distance (progress and convergence) is over the mesh
//! vertices, with the best proper rotation. In the plane, triangles are re-oriented (for the
//! energy only) so that every target triangle has positive signed area. In space,
//! `summary.min_area_ratio` is min over every iterate and tetrahedron of vₜ(X) / vₜ(source)
//! with signed volumes (each iterate with its own ghosts), and `summary.crossing_frames` is
//! `None` (not measured for surfaces).

pub mod chase;
pub mod keys;
pub mod options;
mod plane;
mod space;

pub use plane::oriented_on;
pub use space::min_volume_ratio;

use std::fmt::Debug;

use glam::DVec2;

use crate::error::{Error, Result};
use crate::math::dim::{Dim, Plane, Space, Triangle};
use crate::math::point::Point;
use crate::mesh::pair::Pair;
use crate::method::energy::weights::Weights;
use crate::method::energy::{Energy, EnergyDim, Evaluation};
use crate::method::interpolate::InterpolateDim;
use crate::method::stepper::{Advance, Stepper, StepperKind};
use crate::record::frames::{FrameSelector, FrameSpacing};
use crate::record::terms::Terms;
use crate::record::trajectory::{Flips, Frame, Inversions, Summary, Trajectory};

pub use crate::mesh::normalisation::Normalisation;
pub use crate::record::log::LogRow;
pub use chase::Chase;
use options::SimulateOptions as Options;
pub use options::{End, SimulateOptions};

/// What the simulator needs of a dimension beyond its energy: the setup of a run's unknowns
/// and energy, the alignment pre-pass, the options it records and the crossing count.
/// Implemented in `plane.rs` and `space.rs`.
pub trait SimulateDim: EnergyDim {
    /// What a run keeps of its setup: the oriented triangles (plane) or the tetrisation
    /// (space).
    type Extra: Clone + Debug + Send + Sync;

    /// The pair with its source moved by the best proper rigid motion onto the target.
    fn align(pair: &Pair<Self::Point>) -> Pair<Self::Point>;

    /// The unknowns, targets and start of a run on `pair` in units of `norm`.
    fn setup(
        pair: &Pair<Self::Point>,
        norm: &Normalisation<Self::Point>,
        options: &Options,
    ) -> Setup<Self>;

    /// The mesh the energy of a set-up run is built on: the oriented triangles (plane), or the
    /// faces with their tetrisation (space).
    fn mesh<'a>(setup: &'a Setup<Self>, faces: &'a [Triangle]) -> Self::Mesh<'a>;

    /// The options as `trajectory.json` records them (`params`).
    fn params(options: &Options) -> serde_json::Value;

    /// The edges whose crossings [`crossing_frames`](Self::crossing_frames) looks for: the
    /// mesh's boundary (plane), or none (space).
    fn outline(triangles: &[Triangle]) -> Vec<[usize; 2]>;

    /// How many frames have two crossing `outline` edges (plane), or `None` (space).
    fn crossing_frames(outline: &[[usize; 2]], frames: &[Frame<Self::Point>]) -> Option<usize>;
}

/// A run's setup, in normalised units unless said otherwise.
#[derive(Clone, Debug)]
pub struct Setup<D: SimulateDim> {
    /// The target's mesh vertices.
    pub target: Vec<D::Point>,
    /// The target the energy compares with: Q̂, the mesh vertices and then the ghosts (the
    /// mesh vertices alone in the plane).
    pub target_extended: Vec<D::Point>,
    /// The unknowns at the start: the mesh vertices, then the ghosts.
    pub x: Vec<D::Point>,
    /// The run's first state in input units: P (or P' after alignment) with its ghosts.
    pub start: Vec<D::Point>,
    /// The number of mesh vertices n.
    pub n: usize,
    /// What the dimension keeps (oriented triangles, or the tetrisation).
    pub extra: D::Extra,
}

/// The energy of a set-up run with `weights`.
fn energy_of<D: SimulateDim>(setup: &Setup<D>, faces: &[Triangle], weights: Weights) -> Energy<D> {
    Energy::new(&setup.target_extended, D::mesh(setup, faces), weights)
}

/// Why a run ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Stop {
    /// The Procrustes distance fell below the tolerance.
    Converged,
    /// The iteration limit was reached first (a valid result, as in the report's top row).
    IterationLimit,
    /// The state stopped short of the target at a stationary point of the energy: the
    /// gradient's largest component is below [`STALL_GRADIENT`] × the energy scale, or the
    /// adaptive stepper's smallest step would lower E by less than E's rounding.
    Stalled,
    /// The adaptive stepper found no step that lowers the energy although the gradient is not
    /// small (typically huge weights make the energy too stiff for its step range): the state
    /// is not a stationary point and the run gave up.
    StepFailed {
        /// The iteration at which it gave up.
        iteration: usize,
        /// The last (smallest) step size tried.
        step: f64,
    },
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
            Stop::StepFailed { .. } => "step-failed",
            Stop::Diverged { .. } => "diverged",
        }
    }

    /// For a run that failed (`diverged`, `step-failed`), what happened and what to change,
    /// naming option fields in backticks; `None` for a run that ended well (converged, iteration limit,
    /// stalled).
    pub fn failure(&self) -> Option<String> {
        match *self {
            Stop::Diverged { iteration, step } => Some(format!(
                "the simulation diverged at iteration {iteration} (the energy became non-finite \
                 or grew without bound) with step {step}; try a smaller step, e.g. `step` {:.3e}, \
                 or `stepper` adaptive",
                step / 4.0
            )),
            Stop::StepFailed { iteration, step } => Some(format!(
                "the adaptive stepper found no step that lowers the energy at iteration \
                 {iteration} (it gave up at step {step:.3e}, {:e} of the initial step, although \
                 the gradient is not small): the energy is too stiff for its steps; try weights \
                 nearer 1 (`weights.shape`, `weights.edge`, `weights.area`, `weights.centroid`) or a much \
                 smaller `step`",
                Stepper::<DVec2>::MIN_STEP_RATIO
            )),
            _ => None,
        }
    }
}

impl std::fmt::Display for Stop {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The energy is said to grow without bound once it exceeds this factor times
/// max(E(P), 1).
pub const DIVERGENCE_FACTOR: f64 = 1e6;

/// A gradient whose largest component is below this times the energy scale
/// max(E(X), smallest non-zero weight) marks a stationary point: the run has stalled. With the
/// default weights and E ≤ 1 that is an absolute 1e-12 (normalised units); scaling every
/// weight by c scales E, its gradient and the threshold alike, so the verdict does not change.
pub const STALL_GRADIENT: f64 = 1e-12;

/// The window of the frozen-energy stall rule, in iterations: a run whose energy fell by less
/// than [`STALL_DECREASE`] of itself over the last this many iterations has stalled.
pub const STALL_WINDOW: usize = 200;

/// The relative decrease of the energy over [`STALL_WINDOW`] iterations below which a run has
/// stalled: at that rate a 1 % decrease would take over 10⁷ iterations.
pub const STALL_DECREASE: f64 = 1e-10;

/// Which rule found a stalled run at a stationary point (conventions §4).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stall {
    /// The gradient's largest component is below [`STALL_GRADIENT`] × the energy scale.
    Gradient,
    /// The energy fell by less than [`STALL_DECREASE`] of itself over the last
    /// [`STALL_WINDOW`] iterations.
    Frozen,
    /// The stepper's smallest step would lower the energy by less than its rounding.
    LineSearch,
    /// Every way down would turn a triangle (tetrahedron) over: one has collapsed on the path,
    /// and the flip-free line search cannot pass it (a local minimum of the flip-free states;
    /// see conventions §4 on hard cases).
    Blocked,
}

impl Stall {
    /// One sentence on the rule, for the summary's `reason`.
    pub fn describe(self) -> String {
        match self {
            Stall::Gradient => format!(
                "the gradient vanished: its largest component fell below {STALL_GRADIENT:e} of \
                 the energy scale"
            ),
            Stall::Frozen => format!(
                "the energy stopped changing: it fell by less than {STALL_DECREASE:e} of itself \
                 over the last {STALL_WINDOW} iterations"
            ),
            Stall::LineSearch => "the stepper found no step that lowers the energy by more than \
                                  its rounding"
                .to_owned(),
            Stall::Blocked => "every way down would turn an element over: one has collapsed on \
                               the path, and the flip-free line search cannot pass it"
                .to_owned(),
        }
    }
}

/// The most rows an energy log keeps (see the module docs): 10,000 rows are about 800 kB in
/// memory and 1 MB of `energy.csv`, whatever the run's length.
pub const MAX_LOG_ROWS: usize = 10_000;

/// Procrustes distances estimated below this (plus twice the tolerance) are recomputed from
/// the residuals rather than trusted to the closed form.
pub const ACCURATE_BELOW: f64 = 1e-6;

/// The state of a simulation after some iterations, as handed to observers.
#[derive(Clone, Copy, Debug)]
pub struct Iterate<'a, D: Dim = Plane> {
    /// Iterations done so far (0 for the start).
    pub iteration: usize,
    /// The weighted energy terms (`volume` set in space).
    pub terms: Terms,
    /// The Procrustes distance of the mesh vertices to the target (normalised units).
    pub procrustes: f64,
    /// The step size the stepper will try next.
    pub step: f64,
    /// The mesh vertices, normalised (without the ghosts).
    pub normalised: &'a [D::Point],
}

/// A running simulation: call [`step`](Simulation::step) until it returns a [`Stop`].
#[derive(Clone, Debug)]
pub struct Simulation<D: SimulateDim = Plane> {
    energy: Energy<D>,
    stepper: Stepper<D::Point>,
    norm: Normalisation<D::Point>,
    /// The oriented triangles (plane) or the tetrisation (space).
    extra: D::Extra,
    /// The target's mesh vertices, normalised.
    target: Vec<D::Point>,
    /// The unknowns: mesh vertices, then ghosts (normalised).
    x: Vec<D::Point>,
    grad: Vec<D::Point>,
    eval: Evaluation<D>,
    procrustes: f64,
    /// Σᵢ ‖Δxᵢ‖² over every unknown of the last step (normalised units).
    last_displacement_squared: f64,
    iteration: usize,
    max_iters: usize,
    tol: f64,
    bound: f64,
    /// The smallest non-zero weight: the floor of the energy scale of the stall test.
    floor: f64,
    stop: Option<Stop>,
    /// Which rule stopped a stalled run.
    stall: Option<Stall>,
    /// The energies of the last [`STALL_WINDOW`] + 1 iterates, oldest first.
    recent: std::collections::VecDeque<f64>,
    /// The run's first state in input units: P (or P' after alignment) with its ghosts.
    start: Vec<D::Point>,
    /// The number of mesh vertices n.
    n: usize,
}

impl<D: SimulateDim> Simulation<D> {
    /// Starts a run from the pair's source (aligned first if the options say so).
    pub fn new(pair: &Pair<D::Point>, options: &SimulateOptions) -> Result<Simulation<D>> {
        options.validate_in::<D>()?;
        let pair = if options.align {
            D::align(pair)
        } else {
            pair.clone()
        };
        let norm = Normalisation::of(pair.target());
        let setup = D::setup(&pair, &norm, options);
        let x = setup.x.clone();
        crate::record::frames::check_held(
            FrameSelector::<()>::held_at_most(options.frames),
            x.len(),
            options.frames,
        )?;
        // The first evaluation runs beside the factorisation of K̄ (lbfgs only). Every iterate's
        // elements are measured against the start's, in the energy's pass. A stiffness that
        // cannot be factorised (weights so large that it overflows) leaves the stepper with
        // the identity initial Hessian, scaled by its memory. The stepper (its buffers) is
        // built there too.
        let first = |energy: &mut Energy<D>| {
            energy.watch_inversions(&x);
            let mut grad = vec![D::Point::ZERO; x.len()];
            let eval = energy.evaluate(&x, Some(&mut grad));
            let stepper = Stepper::new(options.stepper, options.step, options.momentum, x.len());
            (grad, eval, stepper)
        };
        let mesh = D::mesh(&setup, pair.triangles());
        let (energy, (grad, eval, stepper)) = if options.stepper == StepperKind::Lbfgs {
            let (energy, first, _) =
                Energy::with_stiffness(&setup.target_extended, mesh, options.weights, first);
            (energy, first)
        } else {
            let mut energy = energy_of(&setup, pair.triangles(), options.weights);
            let first = first(&mut energy);
            (energy, first)
        };
        if !(eval.terms.total.is_finite() && eval.gradient_max.is_finite()) {
            let named = options.weights.named::<D>();
            return Err(non_finite_start(&named, |k| {
                let alone = options.weights.only::<D>(k);
                let mut grad = vec![D::Point::ZERO; x.len()];
                let e = energy_of(&setup, pair.triangles(), alone).evaluate(&x, Some(&mut grad));
                (e.terms.total, e.gradient_max)
            }));
        }
        let n = setup.n;
        let procrustes = D::procrustes_distance(&x[..n], &setup.target);
        let mut sim = Simulation {
            stepper,
            energy,
            norm,
            extra: setup.extra,
            target: setup.target,
            bound: DIVERGENCE_FACTOR * eval.terms.total.max(1.0),
            x,
            grad,
            eval,
            procrustes,
            last_displacement_squared: 0.0,
            iteration: 0,
            max_iters: options.max_iters,
            tol: options.tol,
            floor: options.weights.smallest::<D>(),
            stop: None,
            stall: None,
            recent: std::collections::VecDeque::from([eval.terms.total]),
            start: setup.start,
            n,
        };
        sim.stop = sim.check(None);
        Ok(sim)
    }

    /// The number of mesh vertices n.
    pub fn vertex_count(&self) -> usize {
        self.n
    }

    /// The current iterate.
    pub fn current(&self) -> Iterate<'_, D> {
        Iterate {
            iteration: self.iteration,
            terms: self.eval.terms,
            procrustes: self.procrustes,
            step: self.stepper.step_size(),
            normalised: &self.x[..self.n],
        }
    }

    /// The current mesh vertices in input units.
    pub fn vertices(&self) -> Vec<D::Point> {
        self.norm.inverse(&self.x[..self.n])
    }

    /// The current mesh vertices and ghosts in input units (the mesh vertices in the plane).
    pub fn extended_vertices(&self) -> Vec<D::Point> {
        self.norm.inverse(&self.x)
    }

    /// The normalisation in use.
    pub fn normalisation(&self) -> Normalisation<D::Point> {
        self.norm
    }

    /// Why the run ended, once it has.
    pub fn stop(&self) -> Option<Stop> {
        self.stop
    }

    /// Which rule stopped the run, when it stalled.
    pub fn stall(&self) -> Option<Stall> {
        self.stall
    }

    /// The current iterate's elements relative to the start's: the smallest signed-area
    /// (plane) or signed-volume (space) ratio and how many are ≤ 0.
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
            Advance::Stuck | Advance::Blocked | Advance::Failed { .. } => 0.0,
        };
        // The closed form from the evaluation's moments is accurate to ~1e-8; near the
        // tolerance (or below what it resolves) the distance is recomputed from residuals.
        let estimate = self.eval.moments.procrustes_estimate();
        self.procrustes = if estimate < 2.0 * self.tol + ACCURATE_BELOW {
            D::procrustes_distance(&self.x[..self.n], &self.target)
        } else {
            estimate
        };
        self.recent.push_back(self.eval.terms.total);
        if self.recent.len() > STALL_WINDOW + 1 {
            self.recent.pop_front();
        }
        self.stop = self.check(Some(advance));
        self.stop
    }

    /// Whether the energy fell by less than [`STALL_DECREASE`] of itself (or of the floor) over
    /// the last [`STALL_WINDOW`] iterations.
    fn frozen(&self) -> bool {
        match (self.recent.front(), self.recent.back()) {
            (Some(&old), Some(&now)) if self.recent.len() > STALL_WINDOW => {
                old - now <= STALL_DECREASE * now.abs().max(self.floor)
            }
            _ => false,
        }
    }

    /// The stopping rules of conventions §4, in order of precedence; records which rule found a
    /// stall.
    fn check(&mut self, advance: Option<Advance>) -> Option<Stop> {
        let rule = StopRule {
            bound: self.bound,
            tol: self.tol,
            max_iters: self.max_iters,
            floor: self.floor,
        };
        let frozen = self.frozen();
        let stop = rule.check(
            self.iteration,
            self.eval.terms.total,
            self.procrustes,
            &self.grad,
            advance,
            frozen,
            self.stepper.step_size(),
        );
        if stop == Some(Stop::Stalled) {
            self.stall = rule.stall(self.eval.terms.total, &self.grad, advance, frozen);
        }
        stop
    }

    /// The energy log's row of the current iterate.
    fn row(&self) -> LogRow {
        LogRow {
            iteration: self.iteration,
            terms: self.eval.terms,
            procrustes: self.procrustes,
        }
    }

    /// The current iteration's frame, with the ghosts (the volume ratios need them; the run
    /// drops them afterwards): the start itself at iteration 0, not its round trip through
    /// normalised units; numbered later.
    fn frame(&self) -> Frame<D::Point> {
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

    /// The frame on the path between frames `a` and `b` at λ ∈ (0, 1): the vertices (ghosts
    /// included) interpolated linearly — the segment the stepper's line search walked, so it
    /// inverts no element when `a` and `b` are consecutive iterates — with the iteration of `a`
    /// and no energy yet (the run evaluates it once the frame is placed).
    fn between(a: &Frame<D::Point>, b: &Frame<D::Point>, lambda: f64) -> Frame<D::Point> {
        // In parallel (each point on its own): a large mesh's frame is mostly fresh memory.
        use rayon::prelude::*;
        let vertices: Vec<D::Point> = a
            .vertices
            .par_iter()
            .zip(&b.vertices)
            .with_min_len(1 << 14)
            .map(|(&p, &q)| p + (q - p) * lambda)
            .collect();
        Frame {
            index: 0,
            t: None,
            iteration: a.iteration,
            energy: None,
            vertices,
        }
    }

    /// The energy of the state `vertices` (input units, ghosts included).
    fn energy_at(&mut self, vertices: &[D::Point]) -> Terms {
        self.energy.value(&self.norm.forward(vertices))
    }

    /// The energy of each of `frames`' own vertices: the frames split in two halves evaluated
    /// side by side (the second on a copy of the energy), each evaluation's sums over fixed
    /// chunks, so the bits do not depend on who evaluates which frame.
    fn frame_energies(&mut self, frames: &[&[D::Point]]) -> Vec<Terms> {
        /// Below this many frames a copy of the energy costs more than it saves.
        const SPLIT_FRAMES: usize = 4;
        if frames.len() < SPLIT_FRAMES {
            return frames.iter().map(|f| self.energy_at(f)).collect();
        }
        let (first, second) = frames.split_at(frames.len() / 2);
        let mut copy = self.energy.clone();
        let norm = &self.norm;
        let run = |energy: &mut Energy<D>, frames: &[&[D::Point]]| {
            // One buffer for the normalised vertices of every frame of the half.
            let mut x = Vec::new();
            let mut terms = Vec::with_capacity(frames.len());
            for f in frames {
                norm.forward_into(f, &mut x);
                terms.push(energy.value(&x));
            }
            terms
        };
        let energy = &mut self.energy;
        let (mut terms, rest) = rayon::join(|| run(energy, first), || run(&mut copy, second));
        terms.extend(rest);
        terms
    }

    /// sqrt(mean ‖Δx‖²) of the last step over every unknown, ghosts included (they move with
    /// the mesh): the displacement spacing's key.
    fn rms_displacement(&self) -> f64 {
        (self.last_displacement_squared / self.x.len() as f64).sqrt()
    }
}

impl Simulation<Space> {
    /// The tetrisation in use.
    pub fn tetrisation(&self) -> &crate::mesh::tetrise::Tetrisation {
        &self.extra
    }
}

/// The stopping rules of conventions §4, in the plane and in space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StopRule {
    /// The energy above which the run has diverged ([`DIVERGENCE_FACTOR`] × the first).
    pub bound: f64,
    /// The Procrustes tolerance.
    pub tol: f64,
    /// The iteration limit.
    pub max_iters: usize,
    /// The floor of the energy scale in the stall test: the smallest non-zero weight.
    pub floor: f64,
}

impl StopRule {
    /// Why the run ends after `iteration` with energy `total`, Procrustes distance `procrustes`
    /// and gradient `grad` (`advance`: what the last step did, `None` at the start; `step`: the
    /// stepper's step size), or `None` to go on. Diverged before converged before stalled
    /// (the gradient below [`STALL_GRADIENT`] × max(`total`, `floor`), or [`Advance::Stuck`])
    /// before step-failed ([`Advance::Failed`]) before the iteration limit.
    #[allow(clippy::too_many_arguments)]
    pub fn check<P: Point>(
        &self,
        iteration: usize,
        total: f64,
        procrustes: f64,
        grad: &[P],
        advance: Option<Advance>,
        frozen: bool,
        step: f64,
    ) -> Option<Stop> {
        if !total.is_finite() || total > self.bound || !procrustes.is_finite() {
            return Some(Stop::Diverged { iteration, step });
        }
        if procrustes < self.tol {
            return Some(Stop::Converged);
        }
        if self.stall(total, grad, advance, frozen).is_some() {
            return Some(Stop::Stalled);
        }
        if let Some(Advance::Failed { step }) = advance {
            return Some(Stop::StepFailed { iteration, step });
        }
        if iteration >= self.max_iters {
            return Some(Stop::IterationLimit);
        }
        None
    }
}

impl StopRule {
    /// Which stall rule holds, if any: the stepper's line search gave up below E's rounding
    /// ([`Advance::Stuck`]), the gradient's largest component is below [`STALL_GRADIENT`] ×
    /// max(`total`, `floor`), or the energy is `frozen` (see [`STALL_WINDOW`]).
    pub fn stall<P: Point>(
        &self,
        total: f64,
        grad: &[P],
        advance: Option<Advance>,
        frozen: bool,
    ) -> Option<Stall> {
        let threshold = STALL_GRADIENT * total.max(self.floor);
        if advance == Some(Advance::Stuck) {
            Some(Stall::LineSearch)
        } else if advance == Some(Advance::Blocked) {
            Some(Stall::Blocked)
        } else if grad.iter().all(|g| g.max_abs() < threshold) {
            Some(Stall::Gradient)
        } else if frozen {
            Some(Stall::Frozen)
        } else {
            None
        }
    }
}

/// The option error for a start whose energy or gradient is non-finite: `named` are the
/// weights by term name (as [`Weights::named`]), `alone(k)` the energy and largest gradient
/// component at the start with term k alone. Blames the terms non-finite alone, or, when only
/// their sum overflows, every term with a non-zero weight; the error names the weights' option fields.
pub(crate) fn non_finite_start(
    named: &[(&'static str, f64)],
    mut alone: impl FnMut(usize) -> (f64, f64),
) -> Error {
    let used: Vec<usize> = (0..named.len()).filter(|&k| named[k].1 != 0.0).collect();
    let mut blamed: Vec<(usize, f64, f64)> = Vec::new();
    for &k in &used {
        let (value, gradient) = alone(k);
        if !(value.is_finite() && gradient.is_finite()) {
            blamed.push((k, value, gradient));
        }
    }
    let alone_blamed = !blamed.is_empty();
    if !alone_blamed {
        blamed = used.iter().map(|&k| (k, f64::NAN, f64::NAN)).collect();
    }
    let flag = |k: usize| weight_field(named[k].0);
    let number = |w: f64| {
        if (1e-4..1e6).contains(&w) {
            w.to_string()
        } else {
            format!("{w:e}")
        }
    };
    let list: Vec<String> = blamed
        .iter()
        .map(|&(k, value, gradient)| {
            if alone_blamed {
                format!(
                    "`{}` {} (its term is {value:.3e}, its gradient up to {gradient:.3e})",
                    flag(k),
                    number(named[k].1)
                )
            } else {
                format!("`{}` {}", flag(k), number(named[k].1))
            }
        })
        .collect();
    let reason = if alone_blamed {
        format!(
            "the energy at the start is not finite: {}; use a smaller weight",
            list.join(", ")
        )
    } else {
        format!(
            "the energy at the start is not finite: the weighted terms overflow when added \
             ({}); use smaller weights",
            list.join(", ")
        )
    };
    Error::option(flag(blamed.first().map_or(0, |b| b.0)), reason)
}

/// The option field of the weight of term `name` (`weights.area`), from the registry.
fn weight_field(name: &str) -> &'static str {
    crate::method::energy::TermInfo::named(name).map_or("weights", |t| t.field)
}

/// The energy log of a run, bounded to [`MAX_LOG_ROWS`] rows (see the module docs).
#[derive(Clone, Debug)]
pub(crate) struct EnergyLog {
    rows: Vec<LogRow>,
    stride: usize,
}

impl EnergyLog {
    /// An empty log of every `log_every`-th iteration (at least 1).
    pub(crate) fn new(log_every: usize) -> EnergyLog {
        EnergyLog {
            rows: Vec::new(),
            stride: log_every.max(1),
        }
    }

    /// Offers an iterate's row (iterations increasing): kept when its iteration is a multiple
    /// of the stride; when [`MAX_LOG_ROWS`] − 1 rows would be exceeded, the stride doubles and
    /// the rows off it are dropped (iteration 0 is on every stride).
    pub(crate) fn offer(&mut self, row: LogRow) {
        if !row.iteration.is_multiple_of(self.stride) {
            return;
        }
        self.rows.push(row);
        if self.rows.len() >= MAX_LOG_ROWS {
            self.stride = self.stride.saturating_mul(2);
            let stride = self.stride;
            self.rows.retain(|r| r.iteration.is_multiple_of(stride));
        }
    }

    /// The stride rows are kept at now.
    #[cfg(test)]
    pub(crate) fn stride(&self) -> usize {
        self.stride
    }

    /// Ends the log with the last iterate's row (always kept) and returns the rows.
    pub(crate) fn finish(mut self, last: LogRow) -> Vec<LogRow> {
        if self.rows.last().map(|r| r.iteration) != Some(last.iteration) {
            self.rows.push(last);
        }
        self.rows
    }
}

/// What [`run_loop`] returns: the numbered frames (ghosts included), each frame's fraction of
/// the path, the log, why the run stopped, and the inversions of every iterate.
pub(crate) type Looped<P> = (Vec<Frame<P>>, Vec<f64>, Vec<LogRow>, Stop, Flips);

/// When frames are interpolated along the path rather than picked from the iterates.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Along {
    /// The stepper is `lbfgs` (few iterates: always along the path).
    pub lbfgs: bool,
    /// The frames will be placed on the target (along the path unless the run diverged).
    pub placed: bool,
}

impl Along {
    /// Frames at exactly even progress, interpolated between iterates, for `lbfgs` and for
    /// placed runs that did not diverge; otherwise (a legacy stepper ending relaxed, or
    /// diverged) the iterates nearest to even progress, as before placement existed.
    fn applies(self, stop: Stop) -> bool {
        self.lbfgs || (self.placed && !matches!(stop, Stop::Diverged { .. }))
    }
}

/// Runs `sim` to its end, choosing `frames` frames along `spacing` as it goes (in bounded
/// memory) and logging every `log_every`-th iteration and the last (bounded by
/// [`MAX_LOG_ROWS`], see the module docs): the loop of both dimensions. Returns the numbered
/// frames, the log, why the run stopped, and the inversions of every iterate (kept as a frame
/// or not). Frames with a non-finite vertex (the iterate a run diverged at) are left out, so
/// every written frame can be drawn; a non-finite displacement adds nothing to the progress.
pub(crate) fn run_loop<D: SimulateDim>(
    sim: &mut Simulation<D>,
    frames: usize,
    log_every: usize,
    spacing: FrameSpacing,
    along: Along,
    mut observe: impl FnMut(&Iterate<'_, D>),
) -> Looped<D::Point> {
    let mut selector = FrameSelector::new(frames);
    let mut log = EnergyLog::new(log_every);
    let mut progress = 0.0;
    let mut flips = Flips::NONE;
    let stop = loop {
        observe(&sim.current());
        flips.record(sim.row().iteration, sim.inversions());
        if let Some(stop) = sim.stop() {
            break stop;
        }
        log.offer(sim.row());
        selector.offer(progress, || sim.frame());
        sim.step();
        let advance = match spacing {
            FrameSpacing::Iterations => 1.0,
            FrameSpacing::Displacement => sim.rms_displacement(),
        };
        if advance.is_finite() {
            progress += advance;
        }
    };
    let log = log.finish(sim.row());
    let last = sim.frame();
    let mut placed: Vec<(f64, Frame<D::Point>)> = if along.applies(stop) {
        selector
            .finish_along(progress, last, Simulation::<D>::between)
            .into_iter()
            .map(|p| (p.fraction, p.payload))
            .collect()
    } else {
        let chosen = selector.finish(progress, last);
        let last = chosen.len().saturating_sub(1).max(1) as f64;
        chosen
            .into_iter()
            .enumerate()
            .map(|(k, f)| (k as f64 / last, f))
            .collect()
    };
    // Frames with a non-finite point (a diverged run's last ones) are dropped; each frame is
    // checked on its own, in parallel.
    let finite: Vec<bool> = {
        use rayon::prelude::*;
        placed
            .par_iter()
            .map(|(_, f)| f.vertices.iter().all(|p| p.is_finite()))
            .collect()
    };
    let mut finite = finite.into_iter();
    placed.retain(|_| finite.next().unwrap_or(false));
    let (fractions, mut frames): (Vec<f64>, Vec<Frame<D::Point>>) = placed.into_iter().unzip();
    for (i, f) in frames.iter_mut().enumerate() {
        f.index = i;
    }
    (frames, fractions, log, stop, flips)
}

/// A finished simulation: the trajectory, the energy log and why it stopped.
#[derive(Clone, Debug)]
pub struct Run<D: Dim = Plane> {
    /// The frames (mesh vertices only) and summary.
    pub trajectory: Trajectory<D::Point>,
    /// One row per logged iteration (`terms.volume` set in space).
    pub log: Vec<LogRow>,
    /// Why the run ended.
    pub stop: Stop,
}

/// Runs a simulation to its end, calling `observe` on every iterate (including the first); the
/// dimension follows from the pair's point type.
///
/// The loop runs on a thread of rayon's pool, so the parallel passes of every iteration start
/// from inside the pool rather than being handed over to it (a wake-up each).
pub fn simulate<P: Point>(
    pair: &Pair<P>,
    options: &SimulateOptions,
    observe: impl FnMut(&Iterate<'_, P::Dim>) + Send,
) -> Result<Run<P::Dim>>
where
    P::Dim: SimulateDim + InterpolateDim,
{
    let mut result = None;
    rayon::scope(|_| {
        result = Some(match options.chase {
            Some(c) => options
                .validate_in::<P::Dim>()
                .and_then(|()| chase::run(pair, options, c, observe)),
            None => simulate_one::<P::Dim>(pair, options, observe),
        })
    });
    result.unwrap_or_else(|| Err(Error::option("simulate", "the run did not start")))
}

/// Places `frames` on `target` when `options` end there and the run did not diverge
/// (conventions §4, ending where the target is), snapping a converged run's last frame onto
/// it; returns whether it placed them.
fn place_frames<D: Dim>(
    frames: &mut [Frame<D::Point>],
    fractions: &[f64],
    target: &[D::Point],
    options: &Options,
    stop: Stop,
) -> Result<bool> {
    if options.end != End::Target || matches!(stop, Stop::Diverged { .. }) {
        return Ok(false);
    }
    let mut vertices: Vec<&mut Vec<D::Point>> =
        frames.iter_mut().map(|f| &mut f.vertices).collect();
    crate::record::placement::place::<D, _>(
        &mut vertices,
        fractions,
        target,
        options.turns,
        stop == Stop::Converged,
    )?;
    Ok(true)
}

/// The body of [`simulate`] for one run (no chase).
fn simulate_one<D: SimulateDim>(
    pair: &Pair<D::Point>,
    options: &Options,
    observe: impl FnMut(&Iterate<'_, D>),
) -> Result<Run<D>> {
    // The outline's edges are found beside the set-up (a core is free while K̄ is factorised).
    let (sim, outline) = rayon::join(
        || Simulation::<D>::new(pair, options),
        || D::outline(pair.triangles()),
    );
    let mut sim = sim?;
    let n = sim.vertex_count();
    // Frames carry the ghosts out of the run loop (the frame API gives extended states).
    let (mut frames, fractions, log, stop, flips) = run_loop(
        &mut sim,
        options.frames,
        options.log_every,
        options.spacing,
        Along {
            lbfgs: options.stepper == StepperKind::Lbfgs,
            placed: options.end == End::Target,
        },
        observe,
    );
    // The frames still carry the ghosts, which move rigidly with the mesh.
    let placed = place_frames::<D>(&mut frames, &fractions, pair.target(), options, stop)?;
    // A frame's energy is that of its own vertices: interpolated frames have none yet, and a
    // converged run's placement blends in its residual (rigid motions change no term).
    let renew = |f: &Frame<D::Point>| f.energy.is_none() || (placed && stop == Stop::Converged);
    let stale: Vec<usize> = (1..frames.len()).filter(|&k| renew(&frames[k])).collect();
    let states: Vec<&[D::Point]> = stale.iter().map(|&k| &frames[k].vertices[..]).collect();
    let energies = sim.frame_energies(&states);
    for (k, terms) in stale.into_iter().zip(energies) {
        frames[k].energy = Some(terms);
    }
    for f in &mut frames {
        f.vertices.truncate(n);
    }
    let crossing = D::crossing_frames(&outline, &frames);
    let trajectory = Trajectory {
        command: "simulate".to_owned(),
        params: D::params(options),
        triangles: pair.triangles().to_vec(),
        colours: pair.colours().map(<[_]>::to_vec),
        key_colours: None,
        target: pair.target().to_vec(),
        frames,
        view_box: None,
        summary: Summary {
            converged: stop == Stop::Converged,
            iterations: sim.iteration,
            procrustes: sim.procrustes,
            min_area_ratio: flips.worst_ratio,
            flips,
            crossing_frames: crossing,
            stop: stop.name().to_owned(),
            reason: sim.stall().map(Stall::describe),
        },
    };
    Ok(Run {
        trajectory,
        log,
        stop,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::input::builtin::example;
    use crate::method::stepper::StepperKind;

    fn options(edit: impl FnOnce(&mut Options)) -> Options {
        let mut o = Options::default();
        edit(&mut o);
        o
    }

    fn run(name: &str, edit: impl FnOnce(&mut Options)) -> Result<Run> {
        let pair = example(name).expect("a built-in pair");
        simulate(&pair, &options(edit), |_| {})
    }

    #[test]
    fn iteration_limits_are_bounded() {
        let at = |n| options(|o| o.max_iters = n).validate();
        assert!(at(Options::MAX_MAX_ITERS).is_ok());
        for n in [Options::MAX_MAX_ITERS + 1, usize::MAX] {
            let message = at(n).expect_err("refused").to_string();
            assert!(message.contains("option `max_iters`:"), "{message}");
        }
    }

    /// A row at iteration `i` with made-up figures.
    fn row(i: usize) -> LogRow {
        LogRow {
            iteration: i,
            terms: Terms::default(),
            procrustes: i as f64,
        }
    }

    /// Checks a log of a run whose last iteration is `last`: bounded, increasing, first and
    /// last present, the rest on one power-of-two stride (times `base`).
    fn check_log(log: &[LogRow], last: usize, base: usize) {
        assert!(log.len() <= MAX_LOG_ROWS, "{} rows", log.len());
        assert_eq!(log[0].iteration, 0);
        assert_eq!(log[log.len() - 1].iteration, last);
        assert!(log.windows(2).all(|w| w[0].iteration < w[1].iteration));
        let stride = log[1].iteration;
        assert!(
            stride.is_multiple_of(base) && (stride / base).is_power_of_two(),
            "{stride}"
        );
        for (k, r) in log[..log.len() - 1].iter().enumerate() {
            assert_eq!(r.iteration, k * stride, "row {k}");
        }
        // The stride is the smallest that fits: half of it would have needed too many rows.
        if stride > base {
            assert!(
                last / (stride / 2) + 2 > MAX_LOG_ROWS - 1,
                "{stride} for {last}"
            );
        }
    }

    #[test]
    fn the_log_of_five_million_iterations_stays_bounded() {
        for (last, base) in [(5_000_000, 1), (5_000_000, 3), (9_998, 1), (12_345, 7)] {
            let mut log = EnergyLog::new(base);
            for i in 0..last {
                log.offer(row(i));
                assert!(log.rows.len() < MAX_LOG_ROWS);
            }
            let stride = log.stride();
            let rows = log.finish(row(last));
            check_log(&rows, last, base);
            if rows.len() > 2 {
                assert_eq!(rows[1].iteration, stride);
            }
        }
        // A short log keeps every row, and a stride of usize::MAX keeps iteration 0 and the last.
        let mut log = EnergyLog::new(1);
        (0..5).for_each(|i| log.offer(row(i)));
        assert_eq!(log.finish(row(5)).len(), 6);
        let mut log = EnergyLog::new(usize::MAX);
        (0..50).for_each(|i| log.offer(row(i)));
        let rows: Vec<usize> = log.finish(row(50)).iter().map(|r| r.iteration).collect();
        assert_eq!(rows, vec![0, 50]);
    }

    #[test]
    fn a_long_run_keeps_a_bounded_log() {
        // A tiny gd step with tolerance 0: the run goes to its limit, far past MAX_LOG_ROWS.
        let last = 3 * MAX_LOG_ROWS + 17;
        let pair = example("bar-bend-90").expect("a pair");
        let o = options(|o| {
            o.stepper = StepperKind::Gd;
            o.step = 1e-9;
            o.tol = 0.0;
            o.max_iters = last;
        });
        let r = simulate(&pair, &o, |_| {}).expect("a run");
        assert_eq!(r.stop, Stop::IterationLimit);
        check_log(&r.log, last, 1);
        assert_eq!(
            r.log[1].iteration, 4,
            "30,017 iterations need a stride of 4"
        );
        assert_eq!(r.log.len(), last / 4 + 2);
    }

    #[test]
    fn huge_weights_make_the_step_fail_not_stall() {
        for flag in ["area", "edge", "shape"] {
            let r = run("bar-bend-90", |o| {
                o.stepper = StepperKind::Adaptive;
                match flag {
                    "area" => o.weights.area = 1e16,
                    "edge" => o.weights.edge = 1e16,
                    _ => o.weights.shape = 1e16,
                }
            })
            .expect("a run");
            let Stop::StepFailed { iteration, step } = r.stop else {
                panic!("{flag}: {:?}", r.stop);
            };
            assert_eq!(r.trajectory.summary.stop, "step-failed");
            assert_eq!(iteration, r.trajectory.summary.iterations);
            // The last step tried: one halving above where the stepper stops trying.
            assert!(step < 2e-14 * Options::DEFAULT_STEP, "{step}");
            let message = r.stop.failure().expect("a failure");
            assert!(
                message.contains("`step`") && message.contains("weights"),
                "{message}"
            );
            assert_eq!(r.stop.to_string(), "step-failed");
        }
    }

    #[test]
    fn stalled_means_stationary_at_any_weight_scale() {
        // Tolerance 0 on a reachable target: the run ends where the gradient vanishes.
        let r = run("bar-bend-90", |o| o.tol = 0.0).expect("a run");
        assert_eq!(r.stop, Stop::Stalled);
        assert!(r.trajectory.summary.procrustes < 1e-9);
        assert_eq!(r.stop.failure(), None);
        // Every weight × 1e-30 and the gd step × 1e30: the same descent, and so the same
        // verdict (an absolute gradient threshold called it stalled at iteration 0).
        let limit = |scale: f64| {
            run("bar-bend-90", |o| {
                o.stepper = StepperKind::Gd;
                o.step = 0.01 / scale;
                o.max_iters = 40;
                o.weights = Weights {
                    shape: scale,
                    edge: scale,
                    area: scale,
                    volume: scale,
                    centroid: scale,
                };
            })
            .expect("a run")
        };
        let (plain, tiny) = (limit(1.0), limit(1e-30));
        assert_eq!(plain.stop, Stop::IterationLimit);
        assert_eq!(tiny.stop, Stop::IterationLimit);
        assert!(
            (plain.trajectory.summary.procrustes - tiny.trajectory.summary.procrustes).abs() < 1e-9
        );
    }

    #[test]
    fn the_stop_rule_orders_its_verdicts() {
        let rule = StopRule {
            bound: 1e6,
            tol: 1e-3,
            max_iters: 10,
            floor: 1.0,
        };
        let grad = |g: f64| vec![DVec2::new(g, -g)];
        let moved = Some(Advance::Moved {
            displacement_squared: 1.0,
        });
        let failed = Some(Advance::Failed { step: 1e-16 });
        let check =
            |total, d, g, advance, it| rule.check(it, total, d, &grad(g), advance, false, 0.1);
        assert_eq!(
            check(f64::NAN, 0.5, 1.0, moved, 1),
            Some(Stop::Diverged {
                iteration: 1,
                step: 0.1
            })
        );
        assert_eq!(
            check(2e6, 0.5, 1.0, moved, 1),
            Some(Stop::Diverged {
                iteration: 1,
                step: 0.1
            })
        );
        assert_eq!(check(1.0, 1e-4, 1.0, failed, 1), Some(Stop::Converged));
        assert_eq!(check(1.0, 0.5, 1.0, moved, 1), None);
        assert_eq!(
            check(1.0, 0.5, 1.0, failed, 1),
            Some(Stop::StepFailed {
                iteration: 1,
                step: 1e-16
            })
        );
        assert_eq!(
            check(1.0, 0.5, 1.0, Some(Advance::Stuck), 1),
            Some(Stop::Stalled)
        );
        assert_eq!(check(1.0, 0.5, 1.0, moved, 10), Some(Stop::IterationLimit));
        // The gradient threshold scales with max(E, floor): 1e-12 at E ≤ 1, 1e-6 at E = 1e6.
        assert_eq!(check(0.5, 0.5, 0.9e-12, moved, 1), Some(Stop::Stalled));
        assert_eq!(check(0.5, 0.5, 1.1e-12, moved, 1), None);
        assert_eq!(check(9e5, 0.5, 0.8e-6, failed, 1), Some(Stop::Stalled));
        assert_eq!(
            check(9e5, 0.5, 1e-6, failed, 1),
            Some(Stop::StepFailed {
                iteration: 1,
                step: 1e-16
            })
        );
    }

    #[test]
    fn a_non_finite_start_is_refused_naming_the_weight() {
        let pair = example("bar-bend-180").expect("a pair");
        let refuse = |weights: Weights| {
            let o = options(|o| o.weights = weights);
            let e = Simulation::<Plane>::new(&pair, &o).expect_err("refused");
            assert!(e.is_bad_input());
            e.to_string()
        };
        let w = Weights::default();
        let area = refuse(Weights { area: 1e308, ..w });
        assert!(
            area.contains("`weights.area`") && area.contains("1e308"),
            "{area}"
        );
        assert!(
            !area.contains("`weights.shape`") && !area.contains("`weights.edge`"),
            "{area}"
        );
        let two = refuse(Weights {
            area: 1e308,
            edge: 1e308,
            ..w
        });
        assert!(
            two.contains("`weights.area`") && two.contains("`weights.edge`"),
            "{two}"
        );
        assert!(!two.contains("`weights.centroid`"), "{two}");
        // Each term finite alone, their sum not: every used weight is named.
        // (w_shape E_shape = 1.797e308, just below f64::MAX, and w_centroid E_centroid = 1.2e306.)
        let sum = refuse(Weights {
            shape: 1.5035e308,
            centroid: 1e307,
            ..Weights::ZERO
        });
        assert!(
            sum.contains("overflow")
                && sum.contains("`weights.shape`")
                && sum.contains("`weights.centroid`"),
            "{sum}"
        );
        // Huge but finite weights start (and fail their step instead).
        assert!(Simulation::<Plane>::new(&pair, &options(|o| o.weights.area = 1e300)).is_ok());
    }

    #[test]
    fn frame_counts_are_bounded_before_any_work() {
        for frames in [
            0,
            1,
            MAX_FRAMES_PLUS_ONE,
            1 << 62,
            (1 << 62) + 1,
            usize::MAX,
        ] {
            let e = options(|o| o.frames = frames)
                .validate()
                .expect_err("refused");
            assert!(e.to_string().contains("option `frames`:"), "{e}");
        }
        assert!(
            options(|o| o.frames = Options::MAX_FRAMES)
                .validate()
                .is_ok()
        );
        // Other counts of any size do not overflow: they only bound the run.
        let r = run("bar-bend-90", |o| {
            o.frames = Options::MAX_FRAMES;
            o.log_every = usize::MAX;
            o.max_iters = Options::MAX_MAX_ITERS;
            o.stepper = StepperKind::Adaptive;
            o.end = End::Relaxed;
        })
        .expect("a run");
        assert_eq!(r.stop, Stop::Converged);
        let n = r.trajectory.summary.iterations;
        assert_eq!(
            r.trajectory.frames.len(),
            n + 1,
            "fewer iterates than frames: all kept"
        );
        let logged: Vec<usize> = r.log.iter().map(|l| l.iteration).collect();
        assert_eq!(logged, vec![0, n]);
    }

    const MAX_FRAMES_PLUS_ONE: usize = Options::MAX_FRAMES + 1;

    #[test]
    fn a_diverged_run_reads_back() {
        let r = run("bar-bend-180", |o| {
            o.stepper = StepperKind::Gd;
            o.weights.edge = 1e300;
        })
        .expect("a run");
        assert!(matches!(r.stop, Stop::Diverged { .. }), "{:?}", r.stop);
        let s = &r.trajectory.summary;
        assert!(!s.procrustes.is_finite(), "{s:?}");
        let last = r.log.last().expect("a row");
        assert!(!last.terms.total.is_finite());
        // Only finite frames are kept; the diverged iterate had non-finite vertices.
        assert!(
            r.trajectory
                .frames
                .iter()
                .all(|f| f.vertices.iter().all(|p| p.is_finite()))
        );
        let json = r.trajectory.to_json();
        assert!(json.contains("\"procrustes\":\"inf\""), "{json:.300}");
        assert!(
            !json.contains("null"),
            "serde_json's null for non-finite numbers"
        );
        let dir = tempfile::tempdir().expect("a temp dir");
        let path = dir.path().join("trajectory.json");
        std::fs::write(&path, &json).expect("write");
        let back: Trajectory = crate::input::trajectory_file::load(&path).expect("reads back");
        assert_eq!(back.summary.stop, "diverged");
        assert_eq!(back.summary.procrustes, f64::INFINITY);
        assert_eq!(back.frames.len(), r.trajectory.frames.len());
        assert!(
            back.frames[1]
                .energy
                .is_some_and(|e| e.total.is_nan() && e.shape == f64::INFINITY)
        );
        // What is read back writes the same bytes (NaN ≠ NaN, so compare the files).
        assert_eq!(back.to_json(), json);
    }
}
