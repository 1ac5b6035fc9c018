//! The first root of a polynomial of degree ≤ 3 on an interval: how far a mesh vertex motion
//! X + αD can go before an element's signed measure reaches zero (a triangle's area is
//! quadratic in α, a tetrahedron's volume cubic), so a line search can stop short of an
//! inversion (conventions §4, the `lbfgs` stepper).

/// The smallest α in (0, `cap`] with c₀ + c₁α + c₂α² + c₃α³ = 0, for c₀ > 0 (a measure that is
/// positive now); `None` when the polynomial stays positive on (0, `cap`].
///
/// The interval is split at the derivative's roots into pieces on which the polynomial is
/// monotone; the first piece whose end value is ≤ 0 holds the root, found by bisection to
/// full precision, and the value returned is the bisection's lower end, where the polynomial
/// is still > 0. Exact for any coefficients, without the cancellation of closed-form roots.
pub fn first_root(c: [f64; 4], cap: f64) -> Option<f64> {
    let p = |a: f64| c[0] + a * (c[1] + a * (c[2] + a * c[3]));
    if c[0].is_nan() || c[0] <= 0.0 || cap.is_nan() || cap <= 0.0 {
        return None;
    }
    // Most elements are far from inverting: p(α) ≥ c₀ − cap(|c₁| + cap(|c₂| + cap|c₃|)) on
    // [0, cap], and a positive bound settles it without the search.
    if c[0] - cap * (c[1].abs() + cap * (c[2].abs() + cap * c[3].abs())) > 0.0 {
        return None;
    }
    // Roots of p' = c₁ + 2c₂α + 3c₃α² inside (0, cap), in increasing order.
    let mut cuts = [cap; 3];
    let mut count = 0;
    let (a, b, k) = (3.0 * c[3], 2.0 * c[2], c[1]);
    let mut push = |r: f64| {
        if r > 0.0 && r < cap {
            cuts[count] = r;
            count += 1;
        }
    };
    if a == 0.0 {
        if b != 0.0 {
            push(-k / b);
        }
    } else {
        let disc = b * b - 4.0 * a * k;
        if disc >= 0.0 {
            // The stable pair of roots of aα² + bα + k.
            let q = -0.5 * (b + b.signum() * disc.sqrt());
            let (r1, r2) = if q != 0.0 { (q / a, k / q) } else { (0.0, 0.0) };
            let (lo, hi) = if r1 <= r2 { (r1, r2) } else { (r2, r1) };
            push(lo);
            push(hi);
        }
    }
    cuts[..count].sort_by(f64::total_cmp);
    let mut lo = 0.0;
    for &hi in cuts[..count].iter().chain(std::iter::once(&cap)) {
        if p(hi) <= 0.0 {
            return Some(bisect(&p, lo, hi));
        }
        lo = hi;
    }
    None
}

/// The first α in (0, `cap`] at which an element's measure c₀ + c₁α + c₂α² + c₃α³ (in the
/// orientation it has on the target) stops being acceptable: reaches 0 when it is positive now
/// (c₀ > 0: the element must not invert), or falls below its value now when it is not (an
/// element already inverted, or rounded to a sign it should not have, may open up but must not
/// invert further; a margin of 1e-6 of |c₀| allows for rounding). `None` when it stays
/// acceptable on (0, `cap`].
pub fn first_loss(c: [f64; 4], cap: f64) -> Option<f64> {
    let floor = if c[0] > 0.0 {
        0.0
    } else {
        c[0] - 1e-6 * c[0].abs() - f64::MIN_POSITIVE
    };
    first_root([c[0] - floor, c[1], c[2], c[3]], cap)
}

/// Bisects p on [lo, hi] with p(lo) > 0 ≥ p(hi), p monotone there; returns the last point
/// found with p > 0.
fn bisect(p: &impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if p(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The coefficients of (α − r₁)(α − r₂)(α − r₃)·s, for s < 0 so the value at 0 is positive
    /// when every root is positive.
    fn cubic(r: [f64; 3], s: f64) -> [f64; 4] {
        let [a, b, c] = r;
        [
            -s * a * b * c,
            s * (a * b + b * c + a * c),
            -s * (a + b + c),
            s,
        ]
    }

    #[test]
    fn finds_the_first_of_three_roots() {
        let c = cubic([0.3, 0.7, 2.0], -1.0);
        let r = first_root(c, 5.0).expect("a root");
        assert!((r - 0.3).abs() < 1e-12, "{r}");
        // Just before the root the polynomial is still positive.
        let p = |a: f64| c[0] + a * (c[1] + a * (c[2] + a * c[3]));
        assert!(p(r) > 0.0);
        assert_eq!(first_root(c, 0.25), None, "the root is past the cap");
    }

    #[test]
    fn a_double_root_and_a_touching_minimum() {
        // (α − 1)²: touches zero at 1 (counted: the measure reaches 0).
        let r = first_root([1.0, -2.0, 1.0, 0.0], 3.0).expect("a root");
        assert!((r - 1.0).abs() < 1e-7, "{r}");
        // 1 − α + α²: a positive minimum, no root.
        assert_eq!(first_root([1.0, -1.0, 1.0, 0.0], 10.0), None);
        // A cubic that dips to a positive minimum, then falls through zero later.
        let c = cubic([-1.0, 1.5, 1.5 + 1e-3], 1.0);
        let c = [c[0] + 1e-3, c[1], c[2], c[3]];
        let p = |a: f64| c[0] + a * (c[1] + a * (c[2] + a * c[3]));
        if let Some(r) = first_root(c, 4.0) {
            assert!(p(r) > 0.0 && p(r + 1e-9) <= 1e-6);
        }
    }

    #[test]
    fn an_inverted_measure_may_open_but_not_invert_further() {
        // −1 + 2α: opening up, acceptable all the way.
        assert_eq!(first_loss([-1.0, 2.0, 0.0, 0.0], 1.0), None);
        // −1 − α: inverting further at once (beyond the margin of 1e-6).
        let r = first_loss([-1.0, -1.0, 0.0, 0.0], 1.0).expect("a loss");
        assert!(r <= 1.1e-6, "{r}");
        // Positive: the first root, as first_root.
        assert_eq!(
            first_loss([1.0, -2.0, 0.0, 0.0], 1.0),
            first_root([1.0, -2.0, 0.0, 0.0], 1.0)
        );
        // Zero now and shrinking: blocked at once.
        assert!(first_loss([0.0, -1.0, 0.0, 0.0], 1.0).expect("a loss") < 1e-300);
    }

    #[test]
    fn linear_and_constant_measures() {
        let r = first_root([2.0, -4.0, 0.0, 0.0], 1.0).expect("a root");
        assert!((r - 0.5).abs() < 1e-15);
        assert_eq!(first_root([2.0, 4.0, 0.0, 0.0], 1.0), None);
        assert_eq!(first_root([2.0, 0.0, 0.0, 0.0], 1.0), None);
        assert_eq!(
            first_root([0.0, -1.0, 0.0, 0.0], 1.0),
            None,
            "not positive now"
        );
        assert_eq!(first_root([1.0, -1.0, 0.0, 0.0], f64::NAN), None);
    }

    #[test]
    fn random_cubics_agree_with_dense_sampling() {
        // A fixed pseudo-random sequence; the first sign change found by fine sampling must
        // lie just after the root returned.
        let mut s = 12345u64;
        let mut next = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        for _ in 0..2000 {
            let c = [
                next().abs() + 1e-3,
                3.0 * next(),
                3.0 * next(),
                3.0 * next(),
            ];
            let p = |a: f64| c[0] + a * (c[1] + a * (c[2] + a * c[3]));
            let steps = 20_000;
            let sampled = (1..=steps)
                .map(|k| 2.0 * k as f64 / steps as f64)
                .find(|&a| p(a) <= 0.0);
            match (first_root(c, 2.0), sampled) {
                (Some(r), Some(a)) => {
                    assert!(r <= a + 1e-12 && p(r) > 0.0, "{c:?}: {r} vs {a}");
                    assert!(a - r <= 2.0 / steps as f64 + 1e-9, "{c:?}: {r} vs {a}");
                }
                // A root so shallow that the sampling steps over it.
                (Some(r), None) => assert!(p(r) > 0.0 && p(r) < 1e-6, "{c:?}"),
                (None, Some(a)) => panic!("{c:?}: missed the root near {a}"),
                (None, None) => {}
            }
        }
    }
}
