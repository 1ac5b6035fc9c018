//! Outline pairs: two closed polygons with corresponding points, read from JSON.
//!
//! An outline file is `{"source_outline": [[x, y], ...], "target_outline": [[x, y], ...]}`
//! with an optional `"name"`. Point `i` of the source corresponds to point `i` of the target;
//! the closing point is implied (do not repeat the first point at the end). An outline pair is
//! the raw material for a [`crate::Pair`]: a later stage triangulates the interior once and
//! uses that triangulation for both shapes.
//!
//! [`OutlinePair::new`] checks everything a shared triangulation needs and names the defect:
//! both outlines have the same number (≥ 3) of finite, not absurdly large points, no two
//! consecutive points are equal, neither outline has zero area and neither crosses itself.
//! Errors use the file's own 0-based point numbering; segment `i–j` runs from point `i` to
//! point `j = (i + 1) mod n`.
//!
//! Orientation: an [`OutlinePair`] stores both outlines counter-clockwise (positive shoelace
//! area). If the source is clockwise, both outlines are reversed (point `i` becomes point
//! `n − 1 − i` in both, so the correspondence is kept). Source and target must run in the same
//! direction: a triangle cannot have positive area in one and negative area in the other
//! unless it flips, so no shared triangulation can be positive in both, and such a pair is
//! refused with [`OutlineError::OppositeDirections`].
//!
//! The self-intersection test compares every pair of non-adjacent segments, so it costs
//! O(n²): fine for the intended n ≤ 2000 (two million segment pairs). Segments count as
//! crossing when they come closer than 10⁻⁹ times the outline's RMS radius, so touching and
//! nearly touching segments are refused too; adjacent segments share an endpoint and only
//! count as crossing if they fold back onto each other.

use std::collections::BTreeMap;

use glam::DVec2;
use serde::{Deserialize, Serialize};

use crate::math::geometry::{point_segment_distance, polygon_area, rms_radius};
use crate::mesh::pair::{DEGENERATE_AREA_RATIO, MAX_COORDINATE, Side};

/// Segments closer than this fraction of the outline's RMS radius are taken to cross.
pub const CROSSING_TOLERANCE: f64 = 1e-9;

/// What can be wrong with an outline pair, each naming the outline and the point or segments.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OutlineError {
    /// The text is not JSON of the outline format.
    #[error("not a valid outline file: {0}")]
    Json(String),
    /// Source and target outlines have different numbers of points.
    #[error(
        "the source outline has {source_count} points but the target outline has {target_count}"
    )]
    CountMismatch {
        /// Points in the source outline.
        source_count: usize,
        /// Points in the target outline.
        target_count: usize,
    },
    /// An outline has fewer than three points.
    #[error("the {side} outline has {count} point(s); an outline needs at least 3")]
    TooFewPoints {
        /// Source or target.
        side: Side,
        /// The number of points.
        count: usize,
    },
    /// A coordinate is NaN or infinite.
    #[error("{side} outline point {point} has a non-finite coordinate")]
    NonFinite {
        /// Source or target.
        side: Side,
        /// The point index.
        point: usize,
    },
    /// A coordinate's magnitude exceeds [`MAX_COORDINATE`].
    #[error(
        "{side} outline point {point} has a coordinate larger than {MAX_COORDINATE:e} in magnitude"
    )]
    TooLarge {
        /// Source or target.
        side: Side,
        /// The point index.
        point: usize,
    },
    /// Two consecutive points are equal (`point` follows `previous`; the last point is
    /// followed by point 0, so a repeated closing point is reported here too).
    #[error(
        "{side} outline point {point} repeats point {previous} (consecutive points must differ; do not repeat the first point at the end)"
    )]
    RepeatedPoint {
        /// Source or target.
        side: Side,
        /// The earlier of the two points.
        previous: usize,
        /// The point equal to it.
        point: usize,
    },
    /// An outline encloses (near-)zero area.
    #[error("the {side} outline has zero area")]
    ZeroArea {
        /// Source or target.
        side: Side,
    },
    /// Two segments of an outline cross or touch.
    #[error(
        "the {side} outline crosses itself: segments {}–{} and {}–{} cross",
        first[0], first[1], second[0], second[1]
    )]
    SelfIntersection {
        /// Source or target.
        side: Side,
        /// The first segment as its two point indices.
        first: [usize; 2],
        /// The second segment as its two point indices.
        second: [usize; 2],
    },
    /// One outline is clockwise and the other counter-clockwise.
    #[error("the source and target outlines run in opposite directions; reverse one of them")]
    OppositeDirections,
}

/// A validated outline pair, both outlines counter-clockwise, point `i` ↔ point `i`.
#[derive(Clone, Debug, PartialEq)]
pub struct OutlinePair {
    /// The pair's name, if the file gives one.
    pub name: Option<String>,
    /// The source outline (counter-clockwise).
    pub source: Vec<DVec2>,
    /// The target outline (counter-clockwise), corresponding point by point.
    pub target: Vec<DVec2>,
}

/// The on-disk outline format (before validation): exactly these keys, so a misspelt one is
/// named rather than ignored.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct OutlineFile {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    name: Option<String>,
    source_outline: Vec<[f64; 2]>,
    target_outline: Vec<[f64; 2]>,
}

/// True if `text` is a JSON object with a `source_outline` key (an outline file, not a pair file).
pub fn is_outline_json(text: &str) -> bool {
    serde_json::from_str::<BTreeMap<String, serde::de::IgnoredAny>>(text)
        .map(|keys| keys.contains_key("source_outline"))
        .unwrap_or(false)
}

impl OutlinePair {
    /// Validates two outlines and builds the pair, reversing both if the source is clockwise.
    pub fn new(
        name: Option<String>,
        mut source: Vec<DVec2>,
        mut target: Vec<DVec2>,
    ) -> Result<OutlinePair, OutlineError> {
        if source.len() != target.len() {
            return Err(OutlineError::CountMismatch {
                source_count: source.len(),
                target_count: target.len(),
            });
        }
        let sides = [(Side::Source, &source), (Side::Target, &target)];
        for (side, points) in sides {
            if points.len() < 3 {
                return Err(OutlineError::TooFewPoints {
                    side,
                    count: points.len(),
                });
            }
        }
        for (side, points) in sides {
            for (point, p) in points.iter().enumerate() {
                if !p.is_finite() {
                    return Err(OutlineError::NonFinite { side, point });
                }
                if p.abs().max_element() > MAX_COORDINATE {
                    return Err(OutlineError::TooLarge { side, point });
                }
            }
        }
        for (side, points) in sides {
            let n = points.len();
            for previous in 0..n {
                let point = (previous + 1) % n;
                if points[previous] == points[point] {
                    return Err(OutlineError::RepeatedPoint {
                        side,
                        previous,
                        point,
                    });
                }
            }
        }
        let mut areas = [0.0; 2];
        for (slot, (side, points)) in sides.into_iter().enumerate() {
            let s = rms_radius(points);
            let area = polygon_area(points);
            if area.abs() <= DEGENERATE_AREA_RATIO * s * s {
                return Err(OutlineError::ZeroArea { side });
            }
            areas[slot] = area;
        }
        for (side, points) in sides {
            if let Some((first, second)) = first_crossing(points) {
                return Err(OutlineError::SelfIntersection {
                    side,
                    first,
                    second,
                });
            }
        }
        if (areas[0] > 0.0) != (areas[1] > 0.0) {
            return Err(OutlineError::OppositeDirections);
        }
        if areas[0] < 0.0 {
            source.reverse();
            target.reverse();
        }
        Ok(OutlinePair {
            name,
            source,
            target,
        })
    }

    /// Parses and validates an outline pair from the JSON text of an outline file.
    pub fn from_json(text: &str) -> Result<OutlinePair, OutlineError> {
        let file: OutlineFile =
            serde_json::from_str(text).map_err(|e| OutlineError::Json(e.to_string()))?;
        let points = |v: &[[f64; 2]]| v.iter().map(|&p| DVec2::from(p)).collect::<Vec<_>>();
        OutlinePair::new(
            file.name,
            points(&file.source_outline),
            points(&file.target_outline),
        )
    }

    /// The pair as outline-file JSON (counter-clockwise, as stored).
    pub fn to_json(&self) -> String {
        let file = OutlineFile {
            name: self.name.clone(),
            source_outline: self.source.iter().map(|p| p.to_array()).collect(),
            target_outline: self.target.iter().map(|p| p.to_array()).collect(),
        };
        // Serialising plain numbers and strings cannot fail.
        serde_json::to_string(&file).unwrap_or_default()
    }

    /// The number of points in each outline.
    pub fn len(&self) -> usize {
        self.source.len()
    }

    /// Always false: a validated outline has at least three points.
    pub fn is_empty(&self) -> bool {
        self.source.is_empty()
    }
}

/// The first pair of crossing segments (as point-index pairs), or `None` for a simple polygon.
fn first_crossing(points: &[DVec2]) -> Option<([usize; 2], [usize; 2])> {
    let n = points.len();
    let eps = CROSSING_TOLERANCE * rms_radius(points);
    let seg = |i: usize| (points[i], points[(i + 1) % n]);
    for i in 0..n {
        let (a, b) = seg(i);
        // Adjacent segment i+1 shares point i+1: it crosses only if it folds back along i.
        let c = points[(i + 2) % n];
        let (u, v) = (a - b, c - b);
        if u.perp_dot(v).abs() <= eps * u.length().max(v.length()) && u.dot(v) > 0.0 {
            return Some(([i, (i + 1) % n], [(i + 1) % n, (i + 2) % n]));
        }
        for j in i + 2..n {
            if i == 0 && j == n - 1 {
                continue; // adjacent through point 0
            }
            let (c, d) = seg(j);
            if segment_distance(a, b, c, d) <= eps {
                return Some(([i, (i + 1) % n], [j, (j + 1) % n]));
            }
        }
    }
    None
}

/// Distance between segments ab and cd (zero if they cross).
fn segment_distance(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> f64 {
    let side = |p: DVec2, q: DVec2, r: DVec2| (q - p).perp_dot(r - p);
    let (d1, d2) = (side(a, b, c), side(a, b, d));
    let (d3, d4) = (side(c, d, a), side(c, d, b));
    if d1 * d2 < 0.0 && d3 * d4 < 0.0 {
        return 0.0;
    }
    point_segment_distance(c, a, b)
        .min(point_segment_distance(d, a, b))
        .min(point_segment_distance(a, c, d))
        .min(point_segment_distance(b, c, d))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    const SQUARE: &str = r#"{"name": "sq",
        "source_outline": [[0,0],[1,0],[1,1],[0,1]],
        "target_outline": [[0,0],[2,0],[2,1],[0,1]]}"#;

    fn pts(v: &[[f64; 2]]) -> Vec<DVec2> {
        v.iter().map(|&p| DVec2::from(p)).collect()
    }

    fn defect(source: &[[f64; 2]], target: &[[f64; 2]]) -> OutlineError {
        OutlinePair::new(None, pts(source), pts(target)).expect_err("should be refused")
    }

    const SQ: [[f64; 2]; 4] = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];

    #[test]
    fn square_round_trips() {
        let p = OutlinePair::from_json(SQUARE).expect("valid");
        assert_eq!(p.name.as_deref(), Some("sq"));
        assert_eq!(p.len(), 4);
        assert_eq!(p.target[1], DVec2::new(2.0, 0.0));
        assert_eq!(OutlinePair::from_json(&p.to_json()).expect("round trip"), p);
    }

    #[test]
    fn clockwise_is_reversed_in_both() {
        let source = pts(&[[0.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, 0.0]]);
        let target = pts(&[[0.0, 0.0], [0.0, 1.0], [3.0, 1.0], [3.0, 0.0]]);
        let p = OutlinePair::new(None, source.clone(), target.clone()).expect("valid");
        assert!(polygon_area(&p.source) > 0.0 && polygon_area(&p.target) > 0.0);
        let n = source.len();
        for i in 0..n {
            assert_eq!(p.source[i], source[n - 1 - i]);
            assert_eq!(p.target[i], target[n - 1 - i]);
        }
    }

    #[test]
    fn names_each_defect() {
        assert!(matches!(
            OutlinePair::from_json("{"),
            Err(OutlineError::Json(_))
        ));
        assert!(matches!(
            OutlinePair::from_json(r#"{"source_outline": [[0,0]]}"#),
            Err(OutlineError::Json(_))
        ));
        // A misspelt key is named, not ignored.
        let misspelt = r#"{"source_outline": [[0,0],[1,0],[0,1]], "target_outline": [[0,0],[1,0],[0,1]], "nmae": "x"}"#;
        match OutlinePair::from_json(misspelt) {
            Err(OutlineError::Json(e)) => assert!(e.to_string().contains("nmae"), "{e}"),
            other => panic!("accepted an unknown key: {:?}", other.map(|p| p.name)),
        }
        assert_eq!(
            defect(&SQ, &SQ[..3]),
            OutlineError::CountMismatch {
                source_count: 4,
                target_count: 3
            }
        );
        assert_eq!(
            defect(&SQ[..2], &SQ[..2]),
            OutlineError::TooFewPoints {
                side: Side::Source,
                count: 2
            }
        );
        let closed = [SQ[0], SQ[1], SQ[2], SQ[3], SQ[0]];
        let five = [SQ[0], SQ[1], SQ[2], SQ[3], [0.0, 0.5]];
        assert_eq!(
            defect(&five, &closed),
            OutlineError::RepeatedPoint {
                side: Side::Target,
                previous: 4,
                point: 0
            }
        );
        let twice = [SQ[0], SQ[1], SQ[1], SQ[3]];
        assert_eq!(
            defect(&twice, &SQ),
            OutlineError::RepeatedPoint {
                side: Side::Source,
                previous: 1,
                point: 2
            }
        );
        let nan = [SQ[0], [f64::NAN, 0.0], SQ[2], SQ[3]];
        assert_eq!(
            defect(&SQ, &nan),
            OutlineError::NonFinite {
                side: Side::Target,
                point: 1
            }
        );
        let inf = [SQ[0], SQ[1], [1.0, f64::INFINITY], SQ[3]];
        assert_eq!(
            defect(&inf, &SQ),
            OutlineError::NonFinite {
                side: Side::Source,
                point: 2
            }
        );
        let huge = [SQ[0], SQ[1], SQ[2], [0.0, 1e13]];
        assert_eq!(
            defect(&huge, &SQ),
            OutlineError::TooLarge {
                side: Side::Source,
                point: 3
            }
        );
        let flat = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]];
        assert_eq!(
            defect(&SQ[..3], &flat),
            OutlineError::ZeroArea { side: Side::Target }
        );
        // Bow tie: segments 1–2 and 3–0 cross.
        let bow = [[0.0, 0.0], [2.0, 0.0], [0.0, 1.0], [1.0, 1.0]];
        let err = defect(&SQ, &bow);
        assert_eq!(
            err,
            OutlineError::SelfIntersection {
                side: Side::Target,
                first: [1, 2],
                second: [3, 0]
            }
        );
        assert_eq!(
            err.to_string(),
            "the target outline crosses itself: segments 1–2 and 3–0 cross"
        );
        // A larger one: an octagon-ish outline whose points 3 and 4 are swapped.
        let mut ring: Vec<[f64; 2]> = (0..10)
            .map(|k| {
                let a = k as f64 * std::f64::consts::TAU / 10.0;
                [a.cos(), a.sin()]
            })
            .collect();
        ring.swap(3, 4);
        let ok: Vec<[f64; 2]> = (0..10)
            .map(|k| {
                let a = k as f64 * std::f64::consts::TAU / 10.0;
                [2.0 * a.cos(), a.sin()]
            })
            .collect();
        assert_eq!(
            defect(&ring, &ok),
            OutlineError::SelfIntersection {
                side: Side::Source,
                first: [2, 3],
                second: [4, 5]
            }
        );
        // A spike folding back on its own segment.
        let spike = [[0.0, 0.0], [2.0, 0.0], [1.0, 0.0], [1.0, 1.0]];
        assert!(matches!(
            defect(&spike, &SQ),
            OutlineError::SelfIntersection {
                side: Side::Source,
                first: [0, 1],
                second: [1, 2]
            }
        ));
    }

    #[test]
    fn opposite_orientations_are_refused() {
        let cw = [SQ[3], SQ[2], SQ[1], SQ[0]];
        assert_eq!(defect(&SQ, &cw), OutlineError::OppositeDirections);
        assert_eq!(defect(&cw, &SQ), OutlineError::OppositeDirections);
    }

    #[test]
    fn tells_the_formats_apart() {
        assert!(is_outline_json(SQUARE));
        assert!(!is_outline_json(
            r#"{"source": [[0,0]], "target": [[0,0]], "triangles": []}"#
        ));
        assert!(!is_outline_json("[1, 2]"));
        assert!(!is_outline_json("{"));
        assert!(!is_outline_json(""));
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(512))]

        #[test]
        fn random_text_never_panics(text in "\\PC{0,200}") {
            let _ = is_outline_json(&text);
            let _ = OutlinePair::from_json(&text);
        }

        #[test]
        fn mutated_json_never_panics(
            edits in proptest::collection::vec((0usize..200, any::<char>()), 1..6)
        ) {
            let text = crate::mesh::pair::testing::mutate(SQUARE, &edits);
            let _ = is_outline_json(&text);
            let _ = OutlinePair::from_json(&text);
        }

        #[test]
        fn random_outlines_never_panic(
            points in proptest::collection::vec((-3.0f64..3.0, -3.0f64..3.0), 3..12),
            scale in prop_oneof![Just(1.0), Just(1e-300), Just(1e12), Just(f64::NAN)],
        ) {
            let source: Vec<DVec2> = points.iter().map(|&(x, y)| DVec2::new(x, y) * scale).collect();
            let target: Vec<DVec2> = points.iter().map(|&(x, y)| DVec2::new(2.0 * x, y)).collect();
            if let Ok(p) = OutlinePair::new(None, source, target) {
                prop_assert!(polygon_area(&p.source) > 0.0);
                prop_assert!(polygon_area(&p.target) > 0.0);
            }
        }
    }
}
