//! Which part of one shape meets which part of the other, when the two shapes have different
//! numbers of parts.
//!
//! A morph needs every part of the source to become something of the target and back. With equal
//! counts each part meets one part (the least-cost one-to-one assignment). With different counts,
//! the shape with more parts (the *many* side) has parts left over once every part of the other
//! side (the *few* side) has its one-to-one partner; each of those parts either
//!
//! * **shares** a part of the few side: that part is then cut into as many pieces as it has
//!   partners ([`crate::input::cut`]), each piece sized like and lying near its partner, so that
//!   the pieces tile it exactly at its end of the morph (flubber's "split into pieces", GSAP's
//!   added subpaths); or
//! * **grows out of a point** at its own place (shrinks into it, seen from the other end).
//!
//! The choice is by cost, in each shape's normalised frame (centroid and RMS radius of its whole
//! outline, [`crate::input::sample::placement`]): matching part x to part y costs
//! ‖cₓ − c_y‖² + (sₓ − s_y)² (c a part's area centroid, s the square root of its area); sharing y
//! costs the squared distance from cₓ to y's outline (zero when cₓ lies inside y); growing out of
//! a point costs sₓ², what matching a part of size zero at cₓ would cost. A left-over part shares
//! the part of least sharing cost when that is no more than its growing cost, and grows
//! otherwise: a bar of a pause sign lying over the play triangle shares it, a small ray far from
//! a crescent grows.

use crate::input::correspond::assign_partial;
use crate::mesh::pair::Side;

/// What one part of a morph is made of: parts of the two files, by index in document order.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Unit {
    /// Source part `source` becomes target part `target`.
    Pair {
        /// The source part.
        source: usize,
        /// The target part.
        target: usize,
    },
    /// Part `part` of `side` is cut into one piece per partner; piece k becomes (comes from)
    /// part `partners[k]` of the other side. The first partner is the one-to-one partner.
    Split {
        /// The side whose part is cut.
        side: Side,
        /// The part that is cut.
        part: usize,
        /// The other side's parts, one per piece.
        partners: Vec<usize>,
    },
    /// Part `part` of `side` grows out of (shrinks into) a point at its own place.
    Point {
        /// The side the part is on.
        side: Side,
        /// The part.
        part: usize,
    },
}

/// The costs of matching the parts of two shapes, `a` the source's and `b` the target's
/// (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct PartCosts {
    /// `pair[i][j]`: source part i becomes target part j.
    pub pair: Vec<Vec<f64>>,
    /// `share[i][j]`: source part i takes a piece of target part j.
    pub share_source: Vec<Vec<f64>>,
    /// `share[j][i]`: target part j takes a piece of source part i.
    pub share_target: Vec<Vec<f64>>,
    /// Growing out of a point, per source part.
    pub grow_source: Vec<f64>,
    /// Growing out of a point, per target part.
    pub grow_target: Vec<f64>,
}

/// The units of a morph of `na` source parts into `nb` target parts, in a fixed order: first
/// one unit per part of the few side (in its order: a pair, or a split when it has further
/// partners), then the parts that grow out of a point (in the many side's order).
pub fn match_parts(costs: &PartCosts) -> Vec<Unit> {
    let (na, nb) = (costs.grow_source.len(), costs.grow_target.len());
    if na == 0 || nb == 0 {
        // Everything of the other side grows out of a point.
        let (side, n) = if na == 0 {
            (Side::Target, nb)
        } else {
            (Side::Source, na)
        };
        return (0..n).map(|part| Unit::Point { side, part }).collect();
    }
    // The few side's parts as rows, the many side's as columns.
    let few_is_source = na <= nb;
    let (few, many) = if few_is_source { (na, nb) } else { (nb, na) };
    let pair = |f: usize, m: usize| {
        if few_is_source {
            costs.pair[f][m]
        } else {
            costs.pair[m][f]
        }
    };
    let rows: Vec<Vec<f64>> = (0..few)
        .map(|f| (0..many).map(|m| pair(f, m)).collect())
        .collect();
    let one: Vec<usize> = assign_partial(&rows, many)
        .into_iter()
        .enumerate()
        .map(|(f, m)| m.unwrap_or(f))
        .collect();
    let mut taken = vec![false; many];
    for &m in &one {
        taken[m] = true;
    }
    let mut partners: Vec<Vec<usize>> = one.iter().map(|&m| vec![m]).collect();
    let mut grow = Vec::new();
    for m in (0..many).filter(|&m| !taken[m]) {
        let (share, grow_cost) = if few_is_source {
            (&costs.share_target[m], costs.grow_target[m])
        } else {
            (&costs.share_source[m], costs.grow_source[m])
        };
        let best = (0..few).fold(None, |best: Option<(f64, usize)>, f| {
            let c = share.get(f).copied().unwrap_or(f64::INFINITY);
            match best {
                Some((b, _)) if b <= c => best,
                _ if c.is_nan() => best,
                _ => Some((c, f)),
            }
        });
        match best {
            Some((c, f)) if c <= grow_cost => partners[f].push(m),
            _ => grow.push(m),
        }
    }
    let (few_side, many_side) = if few_is_source {
        (Side::Source, Side::Target)
    } else {
        (Side::Target, Side::Source)
    };
    let mut units: Vec<Unit> = partners
        .into_iter()
        .enumerate()
        .map(|(f, p)| {
            if p.len() == 1 {
                let (source, target) = if few_is_source { (f, p[0]) } else { (p[0], f) };
                Unit::Pair { source, target }
            } else {
                Unit::Split {
                    side: few_side,
                    part: f,
                    partners: p,
                }
            }
        })
        .collect();
    units.extend(grow.into_iter().map(|part| Unit::Point {
        side: many_side,
        part,
    }));
    units
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Costs from 1-D "parts": a centre and a size each, sharing cost zero inside the other's
    /// extent (centre ± size / 2) and the squared gap outside.
    fn costs(a: &[(f64, f64)], b: &[(f64, f64)]) -> PartCosts {
        let pair = |x: &(f64, f64), y: &(f64, f64)| (x.0 - y.0).powi(2) + (x.1 - y.1).powi(2);
        let share = |x: &(f64, f64), y: &(f64, f64)| {
            let gap = ((x.0 - y.0).abs() - 0.5 * y.1).max(0.0);
            gap * gap
        };
        PartCosts {
            pair: a
                .iter()
                .map(|x| b.iter().map(|y| pair(x, y)).collect())
                .collect(),
            share_source: a
                .iter()
                .map(|x| b.iter().map(|y| share(x, y)).collect())
                .collect(),
            share_target: b
                .iter()
                .map(|y| a.iter().map(|x| share(y, x)).collect())
                .collect(),
            grow_source: a.iter().map(|x| x.1 * x.1).collect(),
            grow_target: b.iter().map(|y| y.1 * y.1).collect(),
        }
    }

    #[test]
    fn equal_counts_pair_one_to_one_by_least_total_cost() {
        let u = match_parts(&costs(&[(0.0, 1.0), (5.0, 1.0)], &[(5.1, 1.0), (0.2, 1.0)]));
        assert_eq!(
            u,
            vec![
                Unit::Pair {
                    source: 0,
                    target: 1
                },
                Unit::Pair {
                    source: 1,
                    target: 0
                }
            ]
        );
    }

    #[test]
    fn two_bars_over_one_triangle_cut_it_and_a_far_dot_grows() {
        // Pause (two bars inside the triangle's extent) → play (one triangle).
        let u = match_parts(&costs(&[(-0.5, 0.6), (0.5, 0.6)], &[(0.0, 2.0)]));
        assert_eq!(
            u,
            vec![Unit::Split {
                side: Side::Target,
                part: 0,
                partners: vec![0, 1]
            }]
        );
        // A small dot far from the only other part grows out of a point.
        let u = match_parts(&costs(&[(0.0, 2.0)], &[(0.1, 2.0), (9.0, 0.3)]));
        assert_eq!(
            u,
            vec![
                Unit::Pair {
                    source: 0,
                    target: 0
                },
                Unit::Point {
                    side: Side::Target,
                    part: 1
                }
            ]
        );
    }

    #[test]
    fn every_part_is_in_exactly_one_unit() {
        for (na, nb) in [(1, 5), (5, 1), (3, 7), (7, 3), (0, 2), (2, 0), (4, 4)] {
            let a: Vec<(f64, f64)> = (0..na)
                .map(|i| (i as f64 * 1.3, 0.5 + 0.1 * i as f64))
                .collect();
            let b: Vec<(f64, f64)> = (0..nb)
                .map(|j| (j as f64 * 0.7, 0.4 + 0.2 * j as f64))
                .collect();
            let (mut seen_a, mut seen_b) = (vec![0; na], vec![0; nb]);
            for unit in match_parts(&costs(&a, &b)) {
                match unit {
                    Unit::Pair { source, target } => {
                        seen_a[source] += 1;
                        seen_b[target] += 1;
                    }
                    Unit::Split {
                        side,
                        part,
                        partners,
                    } => {
                        assert!(partners.len() >= 2);
                        let (whole, pieces) = match side {
                            Side::Source => (&mut seen_a, &mut seen_b),
                            Side::Target => (&mut seen_b, &mut seen_a),
                        };
                        whole[part] += 1;
                        for p in partners {
                            pieces[p] += 1;
                        }
                    }
                    Unit::Point { side, part } => match side {
                        Side::Source => seen_a[part] += 1,
                        Side::Target => seen_b[part] += 1,
                    },
                }
            }
            assert!(seen_a.iter().chain(&seen_b).all(|&c| c == 1), "{na}→{nb}");
        }
    }
}
