//! `momentum`: the heavy ball, v ← μv − δ∇E, X ← X + v, with a fixed step δ.

use rayon::prelude::*;

use crate::math::parallel::CHUNK;
use crate::math::point::Point;
use crate::method::stepper::{Advance, Objective, Stepper};

/// One heavy-ball step, then the evaluation at the new X.
#[inline]
pub(super) fn advance<P: Point, O: Objective<P>>(
    stepper: &mut Stepper<P>,
    energy: &mut O,
    x: &mut [P],
    grad: &mut [P],
    eval: &mut O::Evaluation,
) -> Advance {
    let (d, mu) = (stepper.step, stepper.momentum);
    let g: &[P] = grad;
    // v ← μv − δ∇E and X ← X + v in one pass; Σ‖v‖² summed in chunk order.
    let partials: Vec<f64> = x
        .par_chunks_mut(CHUNK)
        .zip(stepper.velocity.par_chunks_mut(CHUNK))
        .enumerate()
        .map(|(c, (xs, vs))| {
            let mut sum = 0.0;
            for (k, (p, v)) in xs.iter_mut().zip(vs.iter_mut()).enumerate() {
                *v = *v * mu - g[c * CHUNK + k] * d;
                *p += *v;
                sum += v.length_squared();
            }
            sum
        })
        .collect();
    let displacement_squared = partials.iter().fold(0.0, |a, b| a + b);
    *eval = energy.evaluate_with_gradient(x, grad);
    Advance::Moved {
        displacement_squared,
    }
}
