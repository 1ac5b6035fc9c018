//! `adaptive`: accelerated gradient descent with Nesterov's schedule, restarts
//! when a step would raise the energy, and an Armijo-tested plain step that backs off and
//! grows (see the module docs of [`crate::method::stepper`]).

use rayon::prelude::*;

use crate::math::parallel::CHUNK;
use crate::math::point::Point;
use crate::method::stepper::{Advance, Objective, Stepper};

/// One accepted adaptive step, or the verdict that none could be found.
#[inline]
pub(super) fn advance<P: Point, O: Objective<P>>(
    stepper: &mut Stepper<P>,
    energy: &mut O,
    x: &mut Vec<P>,
    grad: &mut Vec<P>,
    eval: &mut O::Evaluation,
) -> Advance {
    loop {
        let d = stepper.step;
        // β = k/(k + 3) after k accepted steps since the last restart (Nesterov's
        // schedule), capped; a restart (or the first step) is a plain gradient step.
        let k = stepper.since_restart as f64;
        let beta = (k / (k + 3.0)).min(Stepper::<P>::MAX_BETA);
        let mut moved = 0.0;
        let tried = if beta > 0.0 {
            moved = trial_velocity_from(stepper, x, grad, d, beta);
            energy.evaluate_with_gradient(&stepper.trial, &mut stepper.trial_grad)
        } else {
            energy.evaluate_trial(x, grad, d, &mut stepper.trial, &mut stepper.trial_grad)
        };
        let slope = O::gradient_norm_squared(eval);
        // A gradient step must decrease the energy sufficiently (Armijo, c = ½, which on
        // a quadratic refuses any overshoot along −∇E); a momentum step must decrease it.
        let (now, then) = (O::total(&tried), O::total(eval));
        let accepted = if beta > 0.0 {
            now < then
        } else {
            now <= then - Stepper::<P>::ARMIJO * d * slope
        };
        if accepted {
            let displacement_squared = if beta > 0.0 {
                std::mem::swap(&mut stepper.velocity, &mut stepper.trial_velocity);
                moved
            } else {
                for ((v, t), p) in stepper
                    .velocity
                    .iter_mut()
                    .zip(&stepper.trial)
                    .zip(x.iter())
                {
                    *v = *t - *p;
                }
                d * d * slope
            };
            std::mem::swap(x, &mut stepper.trial);
            std::mem::swap(grad, &mut stepper.trial_grad);
            *eval = tried;
            if beta == 0.0 {
                stepper.step *= Stepper::<P>::GROWTH;
            }
            stepper.since_restart += 1;
            return Advance::Moved {
                displacement_squared,
            };
        }
        if beta > 0.0 {
            // The momentum overshot: drop it and retry downhill from here.
            stepper.since_restart = 0;
            continue;
        }
        stepper.step *= Stepper::<P>::BACKOFF;
        if stepper.step < Stepper::<P>::MIN_STEP_RATIO * stepper.initial_step {
            // The last refused step d promised a decrease ½d‖∇E‖²: one E cannot
            // resolve means a stationary point, one it can means the step failed.
            let promised = Stepper::<P>::ARMIJO * d * slope;
            return if promised <= Stepper::<P>::RESOLUTION * then.abs() {
                Advance::Stuck
            } else {
                Advance::Failed { step: d }
            };
        }
    }
}

/// trial = x + v', v' = βv − δ∇E (the adaptive stepper's momentum step), in one pass over
/// fixed chunks; returns Σ‖v'‖² summed in chunk order.
fn trial_velocity_from<P: Point>(
    stepper: &mut Stepper<P>,
    x: &[P],
    grad: &[P],
    d: f64,
    beta: f64,
) -> f64 {
    let velocity = &stepper.velocity;
    let partials: Vec<f64> = stepper
        .trial
        .par_chunks_mut(CHUNK)
        .zip(stepper.trial_velocity.par_chunks_mut(CHUNK))
        .enumerate()
        .with_min_len(if x.len() > CHUNK { 1 } else { usize::MAX })
        .map(|(c, (ts, tvs))| {
            let first = c * CHUNK;
            let mut sum = 0.0;
            for (k, (t, tv)) in ts.iter_mut().zip(tvs.iter_mut()).enumerate() {
                let i = first + k;
                *tv = velocity[i] * beta - grad[i] * d;
                *t = x[i] + *tv;
                sum += tv.length_squared();
            }
            sum
        })
        .collect();
    partials.iter().fold(0.0, |a, b| a + b)
}
