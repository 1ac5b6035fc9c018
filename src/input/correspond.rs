//! Automatic point correspondence between two closed outlines with the same point count.
//!
//! Two outlines resampled to n points ([`crate::input::svg::resample`]) correspond up to where each
//! starts and which way it runs. [`best_correspondence`] tries every cyclic shift of the target
//! (and optionally the reversed order) and keeps the one with the smallest Procrustes distance
//! to the source, i.e. after the optimal rotation and translation
//! ([`crate::math::procrustes::procrustes_distance`]); [`apply`] re-indexes the target accordingly.
//! The search is O(n²): fine for n ≤ 1000.
//!
//! Orientation: a morph's pair needs both outlines counter-clockwise with corresponding points.
//! Reversing the order of a CCW outline makes it clockwise, so for two CCW outlines a reversed
//! correspondence can never give a CCW target. The sensible use is therefore: orient both with
//! [`crate::input::svg::orient_ccw`] and search shifts only (`allow_reverse = false`). Reversal is for
//! callers whose outlines have unknown or mixed orientation; a reversed result keeps the
//! target's points but flips its orientation, so such a caller must check the orientations of
//! both re-indexed outlines (they agree only if the inputs had opposite orientations).
//!
//! Shapes as placed ([`MatchMode::Placed`], the default for SVG files): icons and glyphs are
//! drawn upright, and a rotation-invariant match turns them (a cloud onto a heart upside down).
//! [`placed_shift`] compares the points as placed, each whole shape normalised by its own
//! centroid and RMS radius (translation and uniform scale allowed, rotation not), and keeps the
//! shift with the least sum of squared distances. [`assign`] matches parts and holes of two
//! shapes by normalised position and size, optimally (the Hungarian method, [`assign_partial`]).

use glam::DVec2;

use crate::math::procrustes::procrustes_distance;

/// How the cyclic correspondence of two rings is chosen.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum MatchMode {
    /// As placed: translation and uniform scale allowed, rotation not ([`placed_shift`]).
    #[default]
    #[cfg_attr(
        feature = "cli",
        value(help = "As placed: translation and scale allowed, rotation not")
    )]
    Placed,
    /// Rotation-invariant: least Procrustes distance ([`best_correspondence`]).
    #[cfg_attr(
        feature = "cli",
        value(help = "Any rotation: least Procrustes distance")
    )]
    Rotation,
}

/// A shape's normalisation: `(p − centre) / scale`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placement {
    /// The centre subtracted.
    pub centre: DVec2,
    /// The scale divided by (positive).
    pub scale: f64,
}

impl Placement {
    /// The normalised point.
    pub fn apply(&self, p: DVec2) -> DVec2 {
        (p - self.centre) / self.scale
    }
}

/// The shift k minimising Σᵢ ‖a(source\[i\]) − b(target\[(i + k) mod n\])‖², with each side
/// normalised by its placement; ties go to the smaller shift. Lengths must agree (else 0).
pub fn placed_shift(source: &[DVec2], target: &[DVec2], a: &Placement, b: &Placement) -> usize {
    let n = source.len();
    if n == 0 || n != target.len() {
        return 0;
    }
    let p: Vec<DVec2> = source.iter().map(|&q| a.apply(q)).collect();
    let q: Vec<DVec2> = target.iter().map(|&x| b.apply(x)).collect();
    let mut best = (f64::INFINITY, 0);
    for k in 0..n {
        let d: f64 = (0..n)
            .map(|i| (p[i] - q[(i + k) % n]).length_squared())
            .sum();
        if d < best.0 {
            best = (d, k);
        }
    }
    best.1
}

/// A one-to-one assignment of `source` items to `target` items (same count) minimising the sum
/// of `cost[i][j]`: `result[i]` is the target item of source item i ([`assign_partial`] on a
/// square matrix).
pub fn assign(cost: &[Vec<f64>]) -> Vec<usize> {
    assign_partial(cost, cost.len())
        .into_iter()
        .enumerate()
        .map(|(i, j)| j.unwrap_or(i))
        .collect()
}

/// The least-cost assignment of a rectangular `rows × columns` cost matrix: `result[i]` is the
/// column of row i, or `None` for the `rows − columns` rows left without one when there are
/// more rows than columns (every column is then used once). With at least as many columns as
/// rows every row gets a distinct column. Missing entries and NaN cost infinity.
///
/// The Hungarian method (Kuhn 1955, Munkres 1957) with potentials, O(r²c) for r ≤ c: exact,
/// deterministic (the first minimum found in index order wins ties).
pub fn assign_partial(cost: &[Vec<f64>], columns: usize) -> Vec<Option<usize>> {
    let rows = cost.len();
    let at = |i: usize, j: usize| {
        let c = cost[i].get(j).copied().unwrap_or(f64::INFINITY);
        if c.is_nan() {
            f64::INFINITY
        } else {
            c.min(1e300)
        }
    };
    if rows == 0 || columns == 0 {
        return vec![None; rows];
    }
    // Work on n ≤ m: rows over columns, or the transpose.
    let transposed = rows > columns;
    let (n, m) = if transposed {
        (columns, rows)
    } else {
        (rows, columns)
    };
    let a = |i: usize, j: usize| if transposed { at(j, i) } else { at(i, j) };
    // 1-based potentials u (rows), v (columns); way[j] the previous column on the path;
    // p[j] the row of column j (0: none).
    let (mut u, mut v) = (vec![0.0f64; n + 1], vec![0.0f64; m + 1]);
    let (mut p, mut way) = (vec![0usize; m + 1], vec![0usize; m + 1]);
    for i in 1..=n {
        p[0] = i;
        let mut j0 = 0usize;
        let mut minv = vec![f64::INFINITY; m + 1];
        let mut used = vec![false; m + 1];
        loop {
            used[j0] = true;
            let i0 = p[j0];
            let (mut delta, mut j1) = (f64::INFINITY, 0usize);
            for j in 1..=m {
                if !used[j] {
                    let cur = a(i0 - 1, j - 1) - u[i0] - v[j];
                    if cur < minv[j] {
                        minv[j] = cur;
                        way[j] = j0;
                    }
                    if minv[j] < delta {
                        delta = minv[j];
                        j1 = j;
                    }
                }
            }
            if j1 == 0 {
                break; // only infinite costs remain (cannot happen with the clamp)
            }
            for j in 0..=m {
                if used[j] {
                    u[p[j]] += delta;
                    v[j] -= delta;
                } else {
                    minv[j] -= delta;
                }
            }
            j0 = j1;
            if p[j0] == 0 {
                break;
            }
        }
        while j0 != 0 {
            let j1 = way[j0];
            p[j0] = p[j1];
            j0 = j1;
        }
    }
    let mut result = vec![None; rows];
    for (j, &pj) in p.iter().enumerate().skip(1) {
        if pj != 0 {
            let (row, col) = if transposed {
                (j - 1, pj - 1)
            } else {
                (pj - 1, j - 1)
            };
            result[row] = Some(col);
        }
    }
    result
}

/// A re-indexing of the target: `target'[i] = target[(shift ± i) mod n]` (− when reversed).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Correspondence {
    /// Index of the target point that corresponds to source point 0.
    pub shift: usize,
    /// Whether the target runs the opposite way (target'\[i\] = target\[(shift − i) mod n\]).
    pub reversed: bool,
    /// Procrustes distance from the source to the re-indexed target (after rigid fit).
    pub distance: f64,
}

/// The re-indexed target: `target'[i] = target[(shift + i) mod n]`, or with `reversed`
/// `target[(shift − i) mod n]`; point i of the result corresponds to source point i.
///
/// A reversed correspondence flips the target's orientation (see the module docs). `shift` is
/// taken mod n; an empty target gives an empty result.
pub fn apply(target: &[DVec2], c: &Correspondence) -> Vec<DVec2> {
    let n = target.len();
    if n == 0 {
        return Vec::new();
    }
    let s = c.shift % n;
    (0..n)
        .map(|i| {
            if c.reversed {
                target[(s + n - i) % n]
            } else {
                target[(s + i) % n]
            }
        })
        .collect()
}

/// The cyclic shift (and, with `allow_reverse`, direction) of `target` closest to `source`.
///
/// Both slices must have the same length n (a mismatch or n = 0 gives shift 0, not reversed,
/// distance NaN for a mismatch and 0 for n = 0). Candidates are tried in the order (forward,
/// shift 0..n) then (reversed, shift 0..n); the first with the strictly smallest distance wins,
/// so ties go to forward and to the smaller shift, and the result is deterministic.
pub fn best_correspondence(
    source: &[DVec2],
    target: &[DVec2],
    allow_reverse: bool,
) -> Correspondence {
    let n = source.len();
    if n != target.len() {
        return Correspondence {
            shift: 0,
            reversed: false,
            distance: f64::NAN,
        };
    }
    let mut best = Correspondence {
        shift: 0,
        reversed: false,
        distance: if n == 0 { 0.0 } else { f64::INFINITY },
    };
    let directions: &[bool] = if allow_reverse {
        &[false, true]
    } else {
        &[false]
    };
    let mut candidate = Vec::with_capacity(n);
    for &reversed in directions {
        for shift in 0..n {
            let c = Correspondence {
                shift,
                reversed,
                distance: 0.0,
            };
            candidate.clear();
            candidate.extend((0..n).map(|i| {
                if reversed {
                    target[(shift + n - i) % n]
                } else {
                    target[(shift + i) % n]
                }
            }));
            let d = procrustes_distance(source, &candidate);
            if d < best.distance {
                best = Correspondence { distance: d, ..c };
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::input::svg::{orient_ccw, read_shape, resample};
    use crate::math::geometry::polygon_area;
    use crate::math::map2::rotation;

    /// An asymmetric closed outline of n points (CCW).
    fn blob(n: usize) -> Vec<DVec2> {
        (0..n)
            .map(|i| {
                let a = std::f64::consts::TAU * i as f64 / n as f64;
                let r = 1.0 + 0.3 * (2.0 * a).cos() + 0.15 * (3.0 * a + 0.4).sin();
                DVec2::new(r * a.cos(), r * a.sin())
            })
            .collect()
    }

    fn moved(p: &[DVec2], angle: f64, by: DVec2) -> Vec<DVec2> {
        p.iter().map(|&q| rotation(angle) * q + by).collect()
    }

    #[test]
    fn recovers_a_cyclic_shift() {
        let n = 50;
        let source = blob(n);
        for (k, angle) in [(0, 0.0), (7, 1.234), (49, -2.9), (25, 3.1)] {
            let m = moved(&source, angle, DVec2::new(3.0, -7.5));
            // target[j] = M(source[(j − k) mod n]), so target[(i + k) mod n] = M(source[i]).
            let target: Vec<DVec2> = (0..n).map(|j| m[(j + n - k) % n]).collect();
            let c = best_correspondence(&source, &target, false);
            assert_eq!(c.shift, k);
            assert!(!c.reversed);
            assert!(c.distance < 1e-12, "{}", c.distance);
            let applied = apply(&target, &c);
            assert!(procrustes_distance(&source, &applied) < 1e-12);
            for i in 0..n {
                assert_eq!(applied[i], m[i]);
            }
        }
    }

    #[test]
    fn recovers_a_reversed_shift() {
        let n = 40;
        let source = blob(n);
        for (k, angle) in [(0, 0.5), (13, -1.0), (39, 2.0)] {
            let m = moved(&source, angle, DVec2::new(-1.0, 2.0));
            // target[j] = M(source[(k − j) mod n]), so target[(k − i) mod n] = M(source[i]).
            let target: Vec<DVec2> = (0..n).map(|j| m[(k + n - j) % n]).collect();
            let c = best_correspondence(&source, &target, true);
            assert_eq!((c.shift, c.reversed), (k, true));
            assert!(c.distance < 1e-12, "{}", c.distance);
            let applied = apply(&target, &c);
            assert!(procrustes_distance(&source, &applied) < 1e-12);
            for i in 0..n {
                assert_eq!(applied[i], m[i]);
            }
            // The reversed target is clockwise: it needs allow_reverse to match.
            assert!(polygon_area(&target) < 0.0);
            let forward = best_correspondence(&source, &target, false);
            assert!(!forward.reversed && forward.distance > 1e-3);
        }
    }

    #[test]
    fn ties_and_edge_cases_are_deterministic() {
        // A square matches itself at shift 0 and 2 (180°) and 1, 3 (90°): the first wins.
        let sq = vec![
            DVec2::new(0.0, 0.0),
            DVec2::new(1.0, 0.0),
            DVec2::new(1.0, 1.0),
            DVec2::new(0.0, 1.0),
        ];
        let c = best_correspondence(&sq, &sq, true);
        assert_eq!((c.shift, c.reversed), (0, false));
        assert_eq!(best_correspondence(&[], &[], true).distance, 0.0);
        assert!(best_correspondence(&sq, &sq[..3], false).distance.is_nan());
        assert!(apply(&[], &c).is_empty());
    }

    #[test]
    fn matches_resampled_svg_outlines() {
        let text = include_str!("../../examples/svg/hand.svg");
        let mut a = read_shape(text, None, 30.0).expect("hand").parts[0]
            .outer
            .points
            .clone();
        orient_ccw(&mut a);
        let n = 64;
        let source = resample(&a, n);
        // The same outline started 21 points later, moved rigidly.
        let m = moved(&source, 0.8, DVec2::new(10.0, 20.0));
        let target: Vec<DVec2> = (0..n).map(|j| m[(j + n - 21) % n]).collect();
        let c = best_correspondence(&source, &target, false);
        assert_eq!(c.shift, 21);
        assert!(c.distance < 1e-9);
    }

    #[test]
    fn placed_shift_allows_move_and_scale_but_not_rotation() {
        let n = 60;
        let source = blob(n);
        let unit = Placement {
            centre: DVec2::ZERO,
            scale: 1.0,
        };
        for k in [0, 11, 59] {
            // Moved and scaled by 3, started k points later.
            let m: Vec<DVec2> = source
                .iter()
                .map(|&q| 3.0 * q + DVec2::new(5.0, -2.0))
                .collect();
            let target: Vec<DVec2> = (0..n).map(|j| m[(j + n - k) % n]).collect();
            let b = Placement {
                centre: DVec2::new(5.0, -2.0),
                scale: 3.0,
            };
            assert_eq!(placed_shift(&source, &target, &unit, &b), k);
        }
        // Turned by half a turn: the rigid match finds the turn, the placed match does not
        // (it pairs each point with the one now nearest it, about half-way round).
        let m = moved(&source, std::f64::consts::PI, DVec2::ZERO);
        assert_eq!(best_correspondence(&source, &m, false).shift, 0);
        let k = placed_shift(&source, &m, &unit, &unit);
        assert!((k as i64 - 30).abs() <= 6, "{k}");
        assert_eq!(placed_shift(&source, &source[..3], &unit, &unit), 0);
    }

    /// The least total over every injective map of the smaller side, by brute force.
    fn brute(c: &[Vec<f64>], rows: usize, cols: usize) -> f64 {
        let (n, m) = (rows.min(cols), rows.max(cols));
        let at = |i: usize, j: usize| if rows <= cols { c[i][j] } else { c[j][i] };
        let mut best = f64::INFINITY;
        for code in 0..m.pow(n as u32) {
            let p: Vec<usize> = (0..n).map(|d| code / m.pow(d as u32) % m).collect();
            let mut seen = vec![false; m];
            if p.iter().all(|&j| !std::mem::replace(&mut seen[j], true)) {
                best = best.min(p.iter().enumerate().map(|(i, &j)| at(i, j)).sum());
            }
        }
        best
    }

    #[test]
    fn assignment_is_optimal_against_brute_force() {
        // The greedy choice (0→0 at cost 1) forces 1→1 at cost 100; optimal is 0→1, 1→0.
        let cost = vec![vec![1.0, 2.0], vec![3.0, 100.0]];
        assert_eq!(assign(&cost), vec![1, 0]);
        for (rows, cols) in [(6, 6), (3, 6), (6, 3), (1, 5), (5, 1), (4, 4)] {
            for seed in 0..5usize {
                let c: Vec<Vec<f64>> = (0..rows)
                    .map(|i| {
                        (0..cols)
                            .map(|j| ((i * 7 + j * 13 + seed * 5) % 11) as f64 + 0.1 * seed as f64)
                            .collect()
                    })
                    .collect();
                let got = assign_partial(&c, cols);
                let used: Vec<usize> = got.iter().flatten().copied().collect();
                assert_eq!(used.len(), rows.min(cols));
                let mut sorted = used.clone();
                sorted.sort_unstable();
                sorted.dedup();
                assert_eq!(sorted.len(), used.len(), "a column used twice");
                let total: f64 = got
                    .iter()
                    .enumerate()
                    .filter_map(|(i, j)| j.map(|j| c[i][j]))
                    .sum();
                assert!(
                    (total - brute(&c, rows, cols)).abs() < 1e-9,
                    "{rows}x{cols} {seed}"
                );
            }
        }
        // Large: identity on a diagonal-cheap matrix.
        let n = 40;
        let d: Vec<Vec<f64>> = (0..n)
            .map(|i| {
                (0..n)
                    .map(|j| if i == j { 0.0 } else { 1.0 + (i + j) as f64 })
                    .collect()
            })
            .collect();
        assert_eq!(assign(&d), (0..n).collect::<Vec<_>>());
        assert!(assign(&[]).is_empty());
        assert_eq!(assign_partial(&[vec![], vec![]], 0), vec![None, None]);
    }
}
