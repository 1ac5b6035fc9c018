//! `gd`: fixed-step gradient descent X ← X − δ∇E, the report's algorithm.

use crate::math::point::Point;
use crate::method::stepper::{Advance, Objective, Stepper};

/// One `gd` step: X ← X − δ∇E, fused with the evaluation at the new X.
#[inline]
pub(super) fn advance<P: Point, O: Objective<P>>(
    stepper: &mut Stepper<P>,
    energy: &mut O,
    x: &mut [P],
    grad: &mut [P],
    eval: &mut O::Evaluation,
) -> Advance {
    let d = stepper.step;
    let displacement_squared = d * d * O::gradient_norm_squared(eval);
    *eval = energy.step_and_evaluate(x, grad, d);
    Advance::Moved {
        displacement_squared,
    }
}
