//! `lbfgs` (the default): limited-memory BFGS whose initial Hessian is the energy's constant
//! stiffness K (conventions §4; Liu, Bouaziz & Kavan 2017), with a line search that never
//! inverts an element and never lets the energy rise.
//!
//! Each iteration:
//! 1. the direction D = H∇E by the two-loop recursion over the last [`Lbfgs::MEMORY`] pairs
//!    (sₖ = Xₖ₊₁ − Xₖ, yₖ = ∇Eₖ₊₁ − ∇Eₖ), whose middle step is one solve with K (factorised
//!    once per run); without a K (every weight but the shape's 0) it is γ∇E with γ = sᵀy/yᵀy
//!    of the last pair;
//! 2. the step X − αD starts at α = 1, or at [`Lbfgs::FLIP_MARGIN`] times the first α at which an
//!    element would invert, when that comes sooner (so the whole segment keeps every element's
//!    orientation: a flip-free iterate stays flip-free);
//! 3. α is halved until Armijo's test E(X − αD) ≤ E(X) − c α ∇E·D holds ([`Lbfgs::ARMIJO`]);
//! 4. the pair (s, y) joins the memory when sᵀy > 0 (curvature), the oldest leaving.
//!
//! A direction that does not descend, or a line search that runs out of halvings, drops the
//! memory and retries from K⁻¹∇E; when that fails too, the verdict is [`Advance::Stuck`] if the
//! decrease its last step promised is below E's rounding, else [`Advance::Failed`]. When even
//! K⁻¹∇E would invert an element within [`Lbfgs::BLOCKED`] of X, the element has collapsed in
//! the way down and the verdict is [`Advance::Blocked`].
//!
//! Every dot product is summed over fixed chunks in order, so the iterates have the same bits
//! whatever the thread count.

use std::collections::VecDeque;

use rayon::prelude::*;

use crate::math::parallel::{CHUNK, chunks_mut_map, for_chunks_mut, sum_chunks};
use crate::math::point::Point;
use crate::method::stepper::{Advance, Objective};

/// One remembered pair: s, y and ρ = 1/(sᵀy).
#[derive(Clone, Debug)]
struct Pair<P> {
    s: Vec<P>,
    y: Vec<P>,
    rho: f64,
}

/// The L-BFGS stepper's state: its memory and scratch buffers.
#[derive(Clone, Debug)]
pub struct Lbfgs<P: Point> {
    pairs: VecDeque<Pair<P>>,
    /// Pairs dropped from the memory, kept to reuse their buffers.
    spare: Vec<Pair<P>>,
    direction: Vec<P>,
    trial: Vec<P>,
    trial_grad: Vec<P>,
    coefficients: Vec<f64>,
    /// The stiffness solve's buffer.
    scratch: Vec<P>,
    /// The scale γ of the identity initial Hessian, when the objective has no stiffness.
    gamma: f64,
    /// The last accepted α.
    step: f64,
}

impl<P: Point> Lbfgs<P> {
    /// The number of (s, y) pairs remembered.
    pub const MEMORY: usize = 8;
    /// Armijo constant c of the sufficient-decrease test.
    pub const ARMIJO: f64 = 1e-4;
    /// The fraction of the first inverting α at which the line search starts when that α is
    /// below 1.
    pub const FLIP_MARGIN: f64 = 0.9;
    /// The most halvings of α in one line search.
    pub const MAX_HALVINGS: usize = 60;
    /// A first inverting step below this, with the memory dropped, means an element has
    /// collapsed in the way down ([`Advance::Blocked`]).
    pub const BLOCKED: f64 = 1e-12;
    /// A decrease below this multiple of |E| is below E's rounding (see [`Advance::Stuck`]).
    pub const RESOLUTION: f64 = 16.0 * f64::EPSILON;

    /// A stepper for states of `n` points, its memory allocated and written once here (for a
    /// large mesh, megabytes whose first touch would otherwise fall in the first iterations;
    /// the run builds the stepper while K̄ is factorised).
    pub fn new(n: usize) -> Lbfgs<P> {
        // Written, not merely reserved: `vec![ZERO; n]` may leave the pages untouched.
        let written = || {
            let mut v = Vec::with_capacity(n);
            v.resize(n, P::ZERO);
            v
        };
        let mut scratch = Vec::with_capacity(n);
        scratch.resize(n, P::ZERO);
        scratch.clear();
        Lbfgs {
            pairs: VecDeque::with_capacity(Self::MEMORY),
            spare: (0..Self::MEMORY)
                .map(|_| Pair {
                    s: written(),
                    y: written(),
                    rho: 0.0,
                })
                .collect(),
            direction: written(),
            trial: written(),
            trial_grad: written(),
            coefficients: vec![0.0; Self::MEMORY],
            scratch,
            gamma: 0.0,
            step: 1.0,
        }
    }

    /// The last accepted step α (1 before the first).
    pub fn step(&self) -> f64 {
        self.step
    }

    /// Drops the memory.
    fn forget(&mut self) {
        self.spare.extend(self.pairs.drain(..));
    }

    /// Moves `x` one iteration downhill; on entry `grad` and `eval` are those of `x`, on return
    /// those of the new `x`.
    pub fn advance<O: Objective<P>>(
        &mut self,
        energy: &mut O,
        x: &mut Vec<P>,
        grad: &mut Vec<P>,
        eval: &mut O::Evaluation,
    ) -> Advance {
        let now = O::total(eval);
        let mut last_promise = f64::INFINITY;
        let mut last_step = 0.0;
        let mut blocked = false;
        for attempt in 0..2 {
            if attempt == 1 {
                if self.pairs.is_empty() {
                    break;
                }
                self.forget();
            }
            // The slope ∇E·D and |D|² come out of the recursion's last pass.
            let (slope, length_squared) = self.direction_from(energy, grad);
            if !(slope > 0.0 && slope.is_finite()) {
                // Not a descent direction (rounding in a stale memory): start afresh.
                continue;
            }
            let cap = energy.flip_free_step(x, &self.direction, 1.0);
            if cap < Self::BLOCKED {
                blocked = true;
                continue;
            }
            let mut alpha = if cap < 1.0 {
                Self::FLIP_MARGIN * cap
            } else {
                1.0
            };
            for _ in 0..Self::MAX_HALVINGS {
                let tried = energy.evaluate_trial(
                    x,
                    &self.direction,
                    alpha,
                    &mut self.trial,
                    &mut self.trial_grad,
                );
                let then = O::total(&tried);
                let promise = Self::ARMIJO * alpha * slope;
                last_promise = alpha * slope;
                last_step = alpha;
                if then.is_finite() && then <= now - promise {
                    let moved = alpha * alpha * length_squared;
                    self.remember(x, grad);
                    std::mem::swap(x, &mut self.trial);
                    std::mem::swap(grad, &mut self.trial_grad);
                    *eval = tried;
                    self.step = alpha;
                    return Advance::Moved {
                        displacement_squared: moved,
                    };
                }
                if alpha * slope <= Self::RESOLUTION * now.abs() {
                    break;
                }
                alpha *= 0.5;
            }
        }
        if blocked && last_step == 0.0 {
            Advance::Blocked
        } else if last_promise <= Self::RESOLUTION * now.abs() || last_step == 0.0 {
            Advance::Stuck
        } else {
            Advance::Failed { step: last_step }
        }
    }

    /// direction = H∇E by the two-loop recursion; returns (∇E·direction, |direction|²).
    ///
    /// Each update q ← q + c·w shares its pass with the dot product the next step needs (the
    /// next pair's, or at the end ∇E·q and q·q), so every vector is read once per pair.
    fn direction_from<O: Objective<P>>(&mut self, energy: &O, grad: &[P]) -> (f64, f64) {
        let q = &mut self.direction;
        q.copy_from_slice(grad);
        let m = self.pairs.len();
        // First loop, newest pair first: aᵢ = ρᵢ sᵢ·q, q ← q − aᵢ yᵢ.
        if let Some(newest) = self.pairs.back() {
            let mut s_dot_q = dot(&newest.s, q);
            for i in (0..m).rev() {
                let pair = &self.pairs[i];
                let a = pair.rho * s_dot_q;
                self.coefficients[i] = a;
                let next = i.checked_sub(1).map(|j| self.pairs[j].s.as_slice());
                s_dot_q = axpy_dot(q, -a, &pair.y, next);
            }
        }
        if !energy.precondition(q, &mut self.scratch) {
            let gamma = if self.gamma > 0.0 {
                self.gamma
            } else {
                // No curvature known yet: a first step that moves no point by more than 0.1
                // (normalised units, where the target's RMS radius is 1).
                let largest = q.iter().fold(0.0_f64, |a, p| a.max(p.max_abs()));
                if largest > 0.0 { 0.1 / largest } else { 1.0 }
            };
            scale(q, gamma);
        }
        // Second loop, oldest pair first: bᵢ = ρᵢ yᵢ·q, q ← q + (aᵢ − bᵢ) sᵢ.
        let Some(oldest) = self.pairs.front() else {
            return slope_and_length(grad, q);
        };
        let mut y_dot_q = dot(&oldest.y, q);
        for i in 0..m {
            let pair = &self.pairs[i];
            let b = pair.rho * y_dot_q;
            let c = self.coefficients[i] - b;
            if i + 1 < m {
                y_dot_q = axpy_dot(q, c, &pair.s, Some(&self.pairs[i + 1].y));
            } else {
                return axpy_slope_length(q, c, &pair.s, grad);
            }
        }
        slope_and_length(grad, q)
    }

    /// Adds the pair from `x`, `grad` to the trial state, when its curvature sᵀy is positive.
    fn remember(&mut self, x: &[P], grad: &[P]) {
        let mut pair = self.spare.pop().unwrap_or_else(|| Pair {
            s: vec![P::ZERO; x.len()],
            y: vec![P::ZERO; x.len()],
            rho: 0.0,
        });
        let (sy, yy) = differences(
            &mut pair.s,
            &mut pair.y,
            (&self.trial, x),
            (&self.trial_grad, grad),
        );
        if sy > 0.0 && sy.is_finite() && yy > 0.0 {
            self.gamma = sy / yy;
            pair.rho = 1.0 / sy;
            if self.pairs.len() == Self::MEMORY {
                self.spare.extend(self.pairs.pop_front());
            }
            self.pairs.push_back(pair);
        } else {
            self.spare.push(pair);
        }
    }
}

/// Σᵢ aᵢ·bᵢ over fixed chunks, in order.
fn dot<P: Point>(a: &[P], b: &[P]) -> f64 {
    sum_chunks(a.len(), |r| r.fold(0.0, |s, i| s + a[i].dot(b[i])))
}

/// v ← v + c·w, returning Σᵢ zᵢ·vᵢ of the new v (0 without `z`), in one pass over fixed
/// chunks whose partial sums are added in order.
fn axpy_dot<P: Point>(v: &mut [P], c: f64, w: &[P], z: Option<&[P]>) -> f64 {
    let partials = chunks_mut_map(v, |first, chunk| {
        let w = &w[first..first + chunk.len()];
        match z {
            Some(z) => {
                let z = &z[first..first + chunk.len()];
                let mut sum = 0.0;
                for ((p, &wi), &zi) in chunk.iter_mut().zip(w).zip(z) {
                    *p += wi * c;
                    sum += zi.dot(*p);
                }
                sum
            }
            None => {
                for (p, &wi) in chunk.iter_mut().zip(w) {
                    *p += wi * c;
                }
                0.0
            }
        }
    });
    partials.into_iter().fold(0.0, |a, b| a + b)
}

/// v ← v + c·w, returning (Σ gᵢ·vᵢ, Σ vᵢ·vᵢ) of the new v in the same pass.
fn axpy_slope_length<P: Point>(v: &mut [P], c: f64, w: &[P], g: &[P]) -> (f64, f64) {
    let partials = chunks_mut_map(v, |first, chunk| {
        let range = first..first + chunk.len();
        let (mut slope, mut length) = (0.0, 0.0);
        for ((p, &wi), &gi) in chunk.iter_mut().zip(&w[range.clone()]).zip(&g[range]) {
            *p += wi * c;
            slope += gi.dot(*p);
            length += p.dot(*p);
        }
        (slope, length)
    });
    partials
        .into_iter()
        .fold((0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1))
}

/// (Σ gᵢ·vᵢ, Σ vᵢ·vᵢ) over fixed chunks, in order.
fn slope_and_length<P: Point>(g: &[P], v: &[P]) -> (f64, f64) {
    (dot(g, v), dot(v, v))
}

/// v ← c·v.
fn scale<P: Point>(v: &mut [P], c: f64) {
    for_chunks_mut(v, |_, chunk| chunk.iter_mut().for_each(|p| *p = *p * c));
}

/// s ← a − b and y ← c − d in one pass, returning (sᵀy, yᵀy) summed over fixed chunks in order.
fn differences<P: Point>(
    s: &mut [P],
    y: &mut [P],
    (a, b): (&[P], &[P]),
    (c, d): (&[P], &[P]),
) -> (f64, f64) {
    let chunk = |k: usize, sc: &mut [P], yc: &mut [P]| {
        let first = k * CHUNK;
        let (mut sy, mut yy) = (0.0, 0.0);
        for (j, (si, yi)) in sc.iter_mut().zip(yc.iter_mut()).enumerate() {
            let i = first + j;
            *si = a[i] - b[i];
            *yi = c[i] - d[i];
            sy += si.dot(*yi);
            yy += yi.dot(*yi);
        }
        (sy, yy)
    };
    let partials: Vec<(f64, f64)> = if s.len() <= CHUNK {
        vec![chunk(0, s, y)]
    } else {
        s.par_chunks_mut(CHUNK)
            .zip(y.par_chunks_mut(CHUNK))
            .enumerate()
            .map(|(k, (sc, yc))| chunk(k, sc, yc))
            .collect()
    };
    partials
        .into_iter()
        .fold((0.0, 0.0), |acc, p| (acc.0 + p.0, acc.1 + p.1))
}
