//! Steppers: how the simulator moves the state X downhill on the energy (conventions §4).
//!
//! * `gd` — X ← X − δ∇E, the report's algorithm, with a fixed step δ.
//! * `momentum` — the heavy ball: v ← μv − δ∇E, X ← X + v, a fixed step δ.
//! * `lbfgs` (the default) — limited-memory BFGS whose initial Hessian is the energy's constant
//!   stiffness, factorised once, with a line search that inverts no element (`lbfgs.rs`): a few
//!   dozen iterations at any resolution.
//! * `adaptive` — accelerated gradient descent that needs no tuning at any
//!   resolution. Each step is X ← X + v', v' = βv − δ∇E with Nesterov's schedule
//!   β = k/(k + 3) after k accepted steps (capped at [`Stepper::MAX_BETA`]). A step that would
//!   raise the energy is refused: the momentum is dropped (k = 0) and a plain gradient step
//!   taken instead, which must pass Armijo's test E(X − δ∇E) ≤ E(X) − ½δ‖∇E‖² or is retried
//!   with half the step; each accepted plain step grows δ by [`Stepper::GROWTH`]. The energy
//!   never rises, and the iteration count grows about linearly with the mesh's resolution
//!   instead of quadratically as for fixed-step descent, whose stable δ also shrinks on finer
//!   meshes.
//!
//! Every stepper leaves the energy and gradient of the new X behind, so each reports the same
//! figures.
//!
//! The steppers are written once for the plane and for space: [`Stepper`] is generic over the
//! point type ([`Point`]) and descends any [`Objective`] (the energy of
//! [`crate::method::energy`] in either dimension). Each stepper is one file (`gd.rs`,
//! `momentum.rs`, `adaptive.rs`, `lbfgs.rs`) with its `advance`; a new one is a file, a [`StepperKind`]
//! variant with its name, and its arm in [`Stepper::advance`].

mod adaptive;
mod gd;
pub mod lbfgs;
mod momentum;

use std::fmt;
use std::str::FromStr;

use glam::DVec2;
use serde::{Deserialize, Serialize};

use crate::math::point::Point;

/// What a stepper descends: an energy of the state X (a list of points) with its gradient, whose
/// evaluation can be fused with the step that leads to the new state.
///
/// Every method that takes a gradient buffer overwrites it with ∇E at the state it evaluates;
/// the fused calls must give the same bits as taking the step, then evaluating.
pub trait Objective<P: Point> {
    /// One evaluation: the energy's value, its gradient's norm and whatever else the energy
    /// reports.
    type Evaluation: Copy;

    /// E(X) of an evaluation.
    fn total(eval: &Self::Evaluation) -> f64;

    /// ‖∇E(X)‖² of an evaluation.
    fn gradient_norm_squared(eval: &Self::Evaluation) -> f64;

    /// Evaluates at `x`, writing ∇E(x) into `grad`.
    fn evaluate_with_gradient(&mut self, x: &[P], grad: &mut [P]) -> Self::Evaluation;

    /// X ← X − δ∇E in place (`grad` holds ∇E(X) on entry), then evaluates at the new X,
    /// writing its gradient into `grad`.
    fn step_and_evaluate(&mut self, x: &mut [P], grad: &mut [P], delta: f64) -> Self::Evaluation;

    /// Writes `trial` = `base` − δ `grad` and evaluates there, its gradient into `trial_grad`.
    fn evaluate_trial(
        &mut self,
        base: &[P],
        grad: &[P],
        delta: f64,
        trial: &mut [P],
        trial_grad: &mut [P],
    ) -> Self::Evaluation;

    /// Overwrites `v` with K⁻¹v (using `scratch` as it likes) for the objective's constant stiffness K (the
    /// `lbfgs` stepper's initial Hessian) and returns true, or leaves `v` and returns false
    /// when it has none.
    fn precondition(&self, _v: &mut [P], _scratch: &mut Vec<P>) -> bool {
        false
    }

    /// The largest α ≤ `cap` for which the segment from X to X − αD (`dir` = D) inverts no
    /// element: none oriented as on the target at X loses that orientation, none already
    /// inverted inverts further; `cap` when the objective has no elements to watch.
    fn flip_free_step(&self, _x: &[P], _dir: &[P], cap: f64) -> f64 {
        cap
    }
}

/// Which stepper to use.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum StepperKind {
    /// Limited-memory BFGS on the mesh's stiffness, with a flip-free line search (the default).
    #[default]
    #[cfg_attr(
        feature = "cli",
        value(
            help = "Limited-memory BFGS whose initial Hessian is the mesh's constant stiffness (factorised once), with a line search that never inverts a triangle"
        )
    )]
    Lbfgs,
    /// Accelerated descent with restarts and a step that backs off and grows.
    #[cfg_attr(
        feature = "cli",
        value(
            help = "Accelerated descent that never lets the energy rise: momentum restarts and the step backs off when it would, and grows while it falls"
        )
    )]
    Adaptive,
    /// Fixed-step gradient descent (the report's algorithm).
    #[cfg_attr(
        feature = "cli",
        value(help = "Fixed-step gradient descent X ← X − δ∇E (the report's algorithm)")
    )]
    Gd,
    /// Fixed-step heavy-ball momentum.
    #[cfg_attr(feature = "cli", value(help = "Heavy ball: v ← μv − δ∇E, X ← X + v"))]
    Momentum,
}

impl StepperKind {
    /// Every kind, in the order the CLI lists them.
    pub const ALL: [StepperKind; 4] = [
        StepperKind::Lbfgs,
        StepperKind::Adaptive,
        StepperKind::Gd,
        StepperKind::Momentum,
    ];

    /// The name used on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            StepperKind::Lbfgs => "lbfgs",
            StepperKind::Adaptive => "adaptive",
            StepperKind::Gd => "gd",
            StepperKind::Momentum => "momentum",
        }
    }
}

impl fmt::Display for StepperKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for StepperKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        StepperKind::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| {
                format!("unknown stepper '{s}' (expected lbfgs, adaptive, gd or momentum)")
            })
    }
}

/// What one call to [`Stepper::advance`] did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Advance {
    /// X moved by ΔX with Σᵢ ‖Δxᵢ‖² = `displacement_squared`; the evaluation is that of the
    /// new X.
    Moved {
        /// Σᵢ ‖Δxᵢ‖² of the move.
        displacement_squared: f64,
    },
    /// The adaptive stepper found no step that lowers the energy enough, and even the
    /// smallest step it tried would lower E by less than E's own rounding
    /// ([`Stepper::RESOLUTION`] × |E|): X is at a numerical stationary point and did not move.
    Stuck,
    /// Every descent step the `lbfgs` stepper could take would turn an element over: one has
    /// collapsed to (nearly) nothing in the way down, its first inverting step below
    /// [`lbfgs::Lbfgs::BLOCKED`]. X did not move.
    Blocked,
    /// The adaptive stepper gave up (its step fell below [`Stepper::MIN_STEP_RATIO`] × the
    /// initial step) although the gradient promised a decrease E could resolve: no step in
    /// its range lowers the energy — the energy is too stiff for it (huge weights) — and X did
    /// not move.
    Failed {
        /// The last step size tried.
        step: f64,
    },
}

/// A stepper with its state (velocity, current step size, scratch buffers), for states of
/// points `P` (`DVec2` by default, `DVec3` in space).
#[derive(Clone, Debug)]
pub struct Stepper<P: Point = DVec2> {
    kind: StepperKind,
    step: f64,
    initial_step: f64,
    momentum: f64,
    velocity: Vec<P>,
    trial: Vec<P>,
    trial_grad: Vec<P>,
    trial_velocity: Vec<P>,
    since_restart: usize,
    lbfgs: Option<Box<lbfgs::Lbfgs<P>>>,
}

impl<P: Point> Stepper<P> {
    /// Factor by which the adaptive step grows after an accepted step.
    pub const GROWTH: f64 = 1.2;
    /// Factor by which the adaptive step shrinks after a refused step.
    pub const BACKOFF: f64 = 0.5;
    /// The largest momentum factor β of the adaptive stepper.
    pub const MAX_BETA: f64 = 0.99;
    /// Armijo constant c of the adaptive stepper's sufficient-decrease test
    /// E(X − δ∇E) ≤ E(X) − c δ ‖∇E‖².
    pub const ARMIJO: f64 = 0.5;
    /// The adaptive stepper gives up when its step falls below this fraction of the initial one.
    pub const MIN_STEP_RATIO: f64 = 1e-14;
    /// When it gives up, the decrease ½δ‖∇E‖² its last step δ promised is compared with this
    /// multiple of |E|: below it, E cannot resolve the decrease and X is a numerical stationary
    /// point ([`Advance::Stuck`]); above it, the step failed ([`Advance::Failed`]).
    pub const RESOLUTION: f64 = 16.0 * f64::EPSILON;

    /// A stepper of `kind` with step δ = `step` (the initial step for `adaptive`) and
    /// momentum μ = `momentum` (used by `momentum` only), for `n` points.
    pub fn new(kind: StepperKind, step: f64, momentum: f64, n: usize) -> Stepper<P> {
        let scratch = |used: bool| {
            if used { vec![P::ZERO; n] } else { Vec::new() }
        };
        Stepper {
            kind,
            step,
            initial_step: step,
            momentum,
            velocity: scratch(kind != StepperKind::Gd),
            trial: scratch(kind == StepperKind::Adaptive),
            trial_grad: scratch(kind == StepperKind::Adaptive),
            trial_velocity: scratch(kind == StepperKind::Adaptive),
            since_restart: 0,
            lbfgs: (kind == StepperKind::Lbfgs).then(|| Box::new(lbfgs::Lbfgs::new(n))),
        }
    }

    /// The step size the next advance will try.
    pub fn step_size(&self) -> f64 {
        match &self.lbfgs {
            Some(l) => l.step(),
            None => self.step,
        }
    }

    /// The kind of this stepper.
    pub fn kind(&self) -> StepperKind {
        self.kind
    }

    /// Moves `x` one iteration downhill. On entry `grad` and `eval` hold ∇E(x) and the
    /// evaluation of x; on return they hold those of the new `x`.
    pub fn advance<O: Objective<P>>(
        &mut self,
        energy: &mut O,
        x: &mut Vec<P>,
        grad: &mut Vec<P>,
        eval: &mut O::Evaluation,
    ) -> Advance {
        match self.kind {
            StepperKind::Gd => gd::advance(self, energy, x, grad, eval),
            StepperKind::Momentum => momentum::advance(self, energy, x, grad, eval),
            StepperKind::Adaptive => adaptive::advance(self, energy, x, grad, eval),
            StepperKind::Lbfgs => match &mut self.lbfgs {
                Some(l) => l.advance(energy, x, grad, eval),
                None => Advance::Stuck,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::dim::{Plane, Space};
    use crate::method::energy::weights::Weights;
    use crate::method::energy::{Energy, testing::mesh};

    fn descend(kind: StepperKind, step: f64, iterations: usize) -> Vec<f64> {
        let (target, x0, triangles) = mesh();
        let mut energy = Energy::<Plane>::new(&target, &triangles, Weights::default());
        let mut x = x0;
        let mut grad = vec![DVec2::ZERO; x.len()];
        let mut eval = energy.evaluate(&x, Some(&mut grad));
        let mut stepper = Stepper::new(kind, step, 0.5, x.len());
        let mut totals = vec![eval.terms.total];
        for _ in 0..iterations {
            let before = x.clone();
            let advance = stepper.advance(&mut energy, &mut x, &mut grad, &mut eval);
            assert_eq!(
                eval.terms,
                energy.value(&x),
                "the evaluation is that of the new state"
            );
            let moved: f64 = x
                .iter()
                .zip(&before)
                .map(|(a, b)| (*a - *b).length_squared())
                .sum();
            if let Advance::Moved {
                displacement_squared,
            } = advance
            {
                // x_new − x_old loses digits to cancellation when the step is tiny.
                assert!(
                    (moved.sqrt() - displacement_squared.sqrt()).abs() < 1e-12,
                    "{moved} vs {displacement_squared}"
                );
            }
            totals.push(eval.terms.total);
        }
        totals
    }

    #[test]
    fn small_gd_steps_never_raise_the_energy() {
        let totals = descend(StepperKind::Gd, 0.01, 200);
        assert!(totals.windows(2).all(|w| w[1] <= w[0]), "{totals:?}");
        assert!(totals[200] < 0.5 * totals[0]);
    }

    #[test]
    fn adaptive_never_raises_the_energy_even_from_a_huge_step() {
        let totals = descend(StepperKind::Adaptive, 1e3, 100);
        assert!(totals.windows(2).all(|w| w[1] <= w[0]));
        assert!(totals[100] < 0.1 * totals[0]);
    }

    #[test]
    fn momentum_descends() {
        let totals = descend(StepperKind::Momentum, 0.01, 200);
        assert!(totals[200] < 0.1 * totals[0]);
    }

    #[test]
    fn the_same_steppers_descend_the_3d_energy() {
        use crate::method::energy::testing::mesh3;
        use glam::DVec3;
        let m = mesh3();
        for kind in StepperKind::ALL {
            let mut energy =
                Energy::<Space>::new(&m.target, (&m.faces, &m.tetrisation), Weights::default());
            let mut x = m.x.clone();
            let mut grad = vec![DVec3::ZERO; x.len()];
            let mut eval = energy.evaluate(&x, Some(&mut grad));
            let start = eval.terms.total;
            let mut stepper = Stepper::new(kind, 0.005, 0.5, x.len());
            for _ in 0..200 {
                stepper.advance(&mut energy, &mut x, &mut grad, &mut eval);
                assert_eq!(eval.terms, energy.value(&x), "{kind}");
            }
            assert!(
                eval.terms.total < 0.5 * start,
                "{kind}: {} vs {start}",
                eval.terms.total
            );
        }
    }

    #[test]
    fn adaptive_fails_on_a_stiff_energy_and_stays_put() {
        let (target, x0, triangles) = mesh();
        let w = Weights::default();
        let stiff = Weights { area: 1e16, ..w };
        let mut energy = Energy::<Plane>::new(&target, &triangles, stiff);
        let mut x = x0.clone();
        let mut grad = vec![DVec2::ZERO; x.len()];
        let mut eval = energy.evaluate(&x, Some(&mut grad));
        let before = eval;
        let mut stepper = Stepper::new(StepperKind::Adaptive, 0.05, 0.5, x.len());
        let advance = stepper.advance(&mut energy, &mut x, &mut grad, &mut eval);
        let Advance::Failed { step } = advance else {
            panic!("{advance:?}");
        };
        assert!((1e-14 * 0.05..2e-14 * 0.05).contains(&step), "{step}");
        // The promised decrease ½δ‖∇E‖² is far above E's rounding: not a stationary point.
        assert!(
            0.5 * step * before.gradient_norm_squared > 1e3 * f64::EPSILON * before.terms.total
        );
        assert_eq!(x, x0, "a failed step does not move");
        assert_eq!(eval, before);
    }

    #[test]
    fn names_round_trip() {
        for k in StepperKind::ALL {
            assert_eq!(k.name().parse::<StepperKind>(), Ok(k));
        }
        assert!("newton".parse::<StepperKind>().is_err());
    }
}
