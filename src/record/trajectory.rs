//! A finished morph: its frames and summary, as written to `trajectory.json` (conventions §5).
//!
//! Both methods produce a [`Trajectory`]; renderers and writers consume it and never need to
//! know which method made it. A 3D morph is a `Trajectory<DVec3>` ([`Trajectory3`]): the same
//! file with three coordinates per vertex (the mesh's own vertices; tetrisation's ghost
//! vertices are internal to the methods).
//!
//! JSON has no NaN or infinity (serde_json writes `null`), so every number of a summary or a
//! frame's energy that can be non-finite — a diverged run's — is written by [`lenient`]: a
//! number when finite, else the string `"NaN"`, `"inf"` or `"-inf"` (the form of the sweep's
//! `runs.jsonl`); `load` reads these back, and `null` as NaN (files written before). Frame
//! vertices are always finite: the simulator leaves out the iterate it diverged at when a
//! vertex of it is not finite.

use glam::{DVec2, DVec3};
use serde::{Deserialize, Serialize};

use crate::math::point::Point;
use crate::mesh::colour::Colour;
use crate::mesh::pair::Triangle;
use crate::record::terms::Terms;

/// f64 in JSON that survives non-finite values: a number when finite, else the string
/// `"NaN"`, `"inf"` or `"-inf"`. Reading accepts those (and `"Infinity"`, `"-Infinity"`) and
/// `null` as NaN, which serde_json wrote for non-finite numbers before.
pub mod lenient {
    use serde::{Deserialize, Deserializer, Serializer, de::Error as _};

    /// The text of a non-finite value.
    fn text(v: f64) -> &'static str {
        if v.is_nan() {
            "NaN"
        } else if v > 0.0 {
            "inf"
        } else {
            "-inf"
        }
    }

    /// Writes a number, or `"NaN"`, `"inf"`, `"-inf"`.
    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        if v.is_finite() {
            s.serialize_f64(*v)
        } else {
            s.serialize_str(text(*v))
        }
    }

    /// The lenient form of one value, as read.
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Either {
        Number(f64),
        Text(String),
        Null(()),
    }

    /// Reads a number, `null` (NaN) or one of `NaN`, `inf`, `-inf`, `Infinity`, `-Infinity`.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        match Either::deserialize(d)? {
            Either::Number(v) => Ok(v),
            Either::Null(()) => Ok(f64::NAN),
            Either::Text(t) => match t.as_str() {
                "NaN" => Ok(f64::NAN),
                "inf" | "Infinity" => Ok(f64::INFINITY),
                "-inf" | "-Infinity" => Ok(f64::NEG_INFINITY),
                _ => Err(D::Error::custom(format!(
                    "'{t}' is not a number (expected a number, \"NaN\", \"inf\" or \"-inf\")"
                ))),
            },
        }
    }

    /// The same for an optional value (`None` is left to the field's `skip_serializing_if`).
    pub mod option {
        use serde::{Deserialize, Deserializer, Serializer};

        /// Writes `None` as null, a value as [`super::serialize`] does.
        pub fn serialize<S: Serializer>(v: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
            match v {
                Some(v) if v.is_finite() => s.serialize_some(v),
                Some(v) => s.serialize_some(super::text(*v)),
                None => s.serialize_none(),
            }
        }

        /// Reads a missing or null value as `None`, anything else as [`super::deserialize`].
        pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
            Ok(match Option::<super::Either>::deserialize(d)? {
                None | Some(super::Either::Null(())) => None,
                Some(super::Either::Number(v)) => Some(v),
                Some(super::Either::Text(t)) => {
                    Some(super::deserialize(serde::de::value::StrDeserializer::<
                        D::Error,
                    >::new(&t))?)
                }
            })
        }
    }
}

/// One frame of a morph.
///
/// In `trajectory.json` a frame whose time lies outside [0, 1] (an interpolation extrapolated
/// with `t_range`, docs/conventions.md §2) also carries `"extrapolated": true`, right after
/// `t`; the mark follows from `t` ([`Frame::extrapolated`]), so it is not a field here: it is
/// written for such frames only (files without extrapolated frames are as before) and ignored
/// on reading.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(bound(deserialize = "P: Point"))]
pub struct Frame<P = DVec2> {
    /// Position in the frame sequence, from 0.
    pub index: usize,
    /// Frame time (interpolation): in [0, 1] from source to target, outside when extrapolated.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub t: Option<f64>,
    /// The simulator iteration this frame shows (simulation).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub iteration: Option<usize>,
    /// The weighted energy terms at this frame, in normalised units (simulation).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub energy: Option<Terms>,
    /// Vertex positions in input units.
    pub vertices: Vec<P>,
}

impl<P> Frame<P> {
    /// True when the frame's time lies outside [0, 1]: an extrapolated interpolation frame
    /// (never for a simulation's frames, which have no time).
    pub fn extrapolated(&self) -> bool {
        self.t.is_some_and(|t| !(0.0..=1.0).contains(&t))
    }
}

/// Written by hand only to add the derived `extrapolated` mark; otherwise what
/// `#[derive(Serialize)]` wrote (same keys, order and skipping), so files are unchanged.
impl<P: Serialize> Serialize for Frame<P> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct;
        let mark = self.extrapolated();
        let len = 2
            + usize::from(self.t.is_some())
            + usize::from(mark)
            + usize::from(self.iteration.is_some())
            + usize::from(self.energy.is_some());
        let mut st = s.serialize_struct("Frame", len)?;
        st.serialize_field("index", &self.index)?;
        if let Some(t) = &self.t {
            st.serialize_field("t", t)?;
        }
        if mark {
            st.serialize_field("extrapolated", &true)?;
        }
        if let Some(iteration) = &self.iteration {
            st.serialize_field("iteration", iteration)?;
        }
        if let Some(energy) = &self.energy {
            st.serialize_field("energy", energy)?;
        }
        st.serialize_field("vertices", &self.vertices)?;
        st.end()
    }
}

/// The figures that say how a run went (non-finite numbers written by [`lenient`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// True when the run reached the target within tolerance.
    pub converged: bool,
    /// Iterations taken (simulation) or frames computed (interpolation).
    pub iterations: usize,
    /// Procrustes distance of the last iterate (simulation) or frame from the target, in
    /// normalised units.
    #[serde(with = "lenient")]
    pub procrustes: f64,
    /// min over every state of the run and every element of its signed size relative to the
    /// source: aₖ(X) / aₖ(P) over triangles in 2D, vₜ(X) / vₜ(P̂) over tetrahedra in 3D; ≤ 0
    /// when an element inverted. A simulation's states are all its iterates (kept as frames or
    /// not), an interpolation's all its frames.
    #[serde(with = "lenient")]
    pub min_area_ratio: f64,
    /// How often and how badly elements inverted, over the same states as `min_area_ratio`.
    #[serde(default = "Flips::unrecorded")]
    pub flips: Flips,
    /// 2D: how many of the kept frames have an outline that crosses itself (two boundary edges
    /// without a common vertex meet); `None` (written as `null`) in 3D, where it is not
    /// measured.
    #[serde(default)]
    pub crossing_frames: Option<usize>,
    /// Why the run ended: `converged`, `iteration-limit`, `stalled`, `step-failed`, `diverged`
    /// (simulation, [`crate::method::simulate::Stop`]) or `done` (interpolation).
    pub stop: String,
    /// For a stalled simulation, which rule found it stationary (left out otherwise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
}

/// The inverted elements of one state: an element is inverted when its signed size relative
/// to the source is ≤ 0 (flipped, or collapsed to nothing).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inversions {
    /// The smallest ratio of any element (∞ when there are none; NaN ratios are ignored).
    pub min_ratio: f64,
    /// How many elements are inverted.
    pub count: usize,
}

impl Inversions {
    /// The state of no elements (the identity of [`merge`](Inversions::merge)).
    pub const NONE: Inversions = Inversions {
        min_ratio: f64::INFINITY,
        count: 0,
    };

    /// Adds one element of ratio `ratio`.
    #[inline(always)]
    pub fn note(&mut self, ratio: f64) {
        self.min_ratio = self.min_ratio.min(ratio);
        self.count += usize::from(ratio <= 0.0);
    }

    /// Both parts of a state together.
    pub fn merge(self, other: Inversions) -> Inversions {
        Inversions {
            min_ratio: self.min_ratio.min(other.min_ratio),
            count: self.count + other.count,
        }
    }

    /// The inversions of a state whose elements have the ratios `ratios`.
    pub fn of(ratios: impl IntoIterator<Item = f64>) -> Inversions {
        let mut s = Inversions::NONE;
        for r in ratios {
            s.note(r);
        }
        s
    }
}

/// How often and how badly the elements of a run inverted (`summary.flips`): counted over
/// every iterate of a simulation (kept as a frame or not) or every frame of an interpolation.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Flips {
    /// How many iterates (simulation) or frames (interpolation) had at least one inverted
    /// element.
    pub frames: usize,
    /// The most inverted elements in any one of them.
    pub most_elements: usize,
    /// The smallest ratio of any element in any of them (equal to `min_area_ratio`).
    #[serde(with = "lenient")]
    pub worst_ratio: f64,
    /// Where `worst_ratio` first occurred: the iteration (simulation) or frame index
    /// (interpolation).
    pub worst_at: usize,
}

impl Flips {
    /// Nothing recorded yet.
    pub const NONE: Flips = Flips {
        frames: 0,
        most_elements: 0,
        worst_ratio: f64::INFINITY,
        worst_at: 0,
    };

    /// What a file written before `flips` existed reads as: no counts, an unknown ratio.
    pub fn unrecorded() -> Flips {
        Flips {
            worst_ratio: f64::NAN,
            ..Flips::NONE
        }
    }

    /// Records state `at` (an iteration or a frame index), in increasing order of `at`.
    pub fn record(&mut self, at: usize, state: Inversions) {
        if state.count > 0 {
            self.frames += 1;
            self.most_elements = self.most_elements.max(state.count);
        }
        if state.min_ratio < self.worst_ratio {
            self.worst_ratio = state.min_ratio;
            self.worst_at = at;
        }
    }

    /// The record of states 0, 1, … with inversions `states`.
    pub fn of(states: impl IntoIterator<Item = Inversions>) -> Flips {
        let mut f = Flips::NONE;
        for (at, s) in states.into_iter().enumerate() {
            f.record(at, s);
        }
        f
    }

    /// True when some element inverted in some state.
    pub fn any(&self) -> bool {
        self.frames > 0
    }
}

impl Summary {
    /// The summary of frames that are not a run (a blend's): done, at the target, nothing
    /// inverted or crossed.
    pub fn done() -> Summary {
        Summary {
            converged: true,
            iterations: 0,
            procrustes: 0.0,
            min_area_ratio: 1.0,
            flips: Flips::NONE,
            crossing_frames: None,
            stop: "done".to_owned(),
            reason: None,
        }
    }

    /// True when an element inverted in some state or a kept frame's outline crosses itself.
    pub fn flipped(&self) -> bool {
        self.flips.any() || self.crossing_frames.unwrap_or(0) > 0
    }
}

/// A whole morph, as `trajectory.json` holds it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(bound(deserialize = "P: Point"))]
pub struct Trajectory<P = DVec2> {
    /// The command that made it (`simulate`, `interpolate`).
    pub command: String,
    /// Every parameter the run used.
    pub params: serde_json::Value,
    /// The shared triangles, as in the input.
    pub triangles: Vec<Triangle>,
    /// The fill colour of every triangle in the source and in the target, when the pair had
    /// them ([`crate::mesh::pair::Pair::colours`]): one `[source, target]` pair per triangle,
    /// blended along the frames by every picture ([`crate::record::colours`]). Left out of
    /// `trajectory.json` when `None`.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        with = "crate::record::colours::per_triangle"
    )]
    pub colours: Option<Vec<[Colour; 2]>>,
    /// The fill colour of every triangle at every key, for a keyframe run of coloured files
    /// (instead of `colours`); left out of `trajectory.json` when `None`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub key_colours: Option<crate::record::colours::KeyColours>,
    /// The target shape Q in input units (for overlays and re-rendering).
    pub target: Vec<P>,
    /// The frames, first to last.
    pub frames: Vec<Frame<P>>,
    /// The canvas of the input SVG files, when the pair came from SVG: `[x, y, width,
    /// height]` in SVG's orientation (y down), the union of both files' canvases in the
    /// coordinates the SVG reader gives (transforms and the viewBox flattened, see
    /// [`crate::input::svg::canvas`]). A vertex `(x, y)` of a frame is the SVG point `(x, −y)`.
    /// The vector outputs draw in these coordinates when it is set (docs/formats.md, "Vector
    /// outputs"); left out of `trajectory.json` otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub view_box: Option<[f64; 4]>,
    /// How the run went.
    pub summary: Summary,
}

/// A morph of a mesh in space.
pub type Trajectory3 = Trajectory<DVec3>;

impl<P: Point> Trajectory<P> {
    /// The frames' vertex lists, in order.
    pub fn frame_vertices(&self) -> Vec<&[P]> {
        self.frames.iter().map(|f| f.vertices.as_slice()).collect()
    }

    /// The fraction of the way from source to target that frame `k` shows, for blending its
    /// colours: an interpolation frame's time `t` clamped to [0, 1] (to the first and last key
    /// time with [`Trajectory::key_colours`]; an extrapolated frame keeps the end colour),
    /// otherwise (a simulation, whose frames are spaced evenly along its progress)
    /// `k / (frames − 1)`; 0 for a single frame.
    pub fn colour_time(&self, k: usize) -> f64 {
        let (lo, hi) = match &self.key_colours {
            Some(keys) if keys.times.len() >= 2 => {
                (keys.times[0], keys.times[keys.times.len() - 1])
            }
            _ => (0.0, 1.0),
        };
        match self.frames.get(k).and_then(|f| f.t) {
            Some(t) if t.is_nan() => lo,
            Some(t) => t.clamp(lo.min(hi), hi.max(lo)),
            None if self.frames.len() > 1 => k as f64 / (self.frames.len() - 1) as f64,
            None => 0.0,
        }
    }

    /// The trajectory as compact JSON, as `trajectory.json` holds it (one line: pretty
    /// printing would put every coordinate on a line of its own).
    pub fn to_json(&self) -> String {
        // Plain numbers, strings and maps always serialise.
        serde_json::to_string(self).unwrap_or_default() + "\n"
    }
}

/// The inversions of one frame `frame` of triangles relative to `source` (2D, signed areas).
pub fn area_inversions(source: &[DVec2], triangles: &[Triangle], frame: &[DVec2]) -> Inversions {
    Inversions::of(triangles.iter().map(|&t| {
        crate::math::geometry::triangle_area(frame, t)
            / crate::math::geometry::triangle_area(source, t)
    }))
}

/// min over frames and triangles of aₖ(frame) / aₖ(source) (conventions §5); in space the areas are
/// unsigned, so the ratio there cannot see an inversion (the 3D methods report the signed
/// volumes of their tetrahedra instead).
pub fn min_area_ratio<'a, P: Point>(
    source: &[P],
    triangles: &[Triangle],
    frames: impl IntoIterator<Item = &'a [P]>,
) -> f64 {
    let base: Vec<f64> = triangles
        .iter()
        .map(|&t| P::triangle_area(source, t))
        .collect();
    frames
        .into_iter()
        .flat_map(|v| {
            triangles
                .iter()
                .zip(&base)
                .map(move |(&t, a0)| P::triangle_area(v, t) / a0)
        })
        .fold(f64::INFINITY, f64::min)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, Serialize, Deserialize)]
    struct Number(#[serde(with = "lenient")] f64);

    #[test]
    fn non_finite_numbers_are_strings_that_read_back() {
        for (v, text) in [
            (f64::NAN, "\"NaN\""),
            (f64::INFINITY, "\"inf\""),
            (f64::NEG_INFINITY, "\"-inf\""),
            (1.5, "1.5"),
            (-0.0, "-0.0"),
        ] {
            let json = serde_json::to_string(&Number(v)).expect("writes");
            assert_eq!(json, text);
            let back: Number = serde_json::from_str(&json).expect("reads");
            assert_eq!(back.0.to_bits(), v.to_bits(), "{text}");
        }
        let read = |t: &str| serde_json::from_str::<Number>(t).map(|n| n.0);
        assert!(
            read("null").expect("null").is_nan(),
            "what serde_json wrote before"
        );
        assert_eq!(read("\"Infinity\"").ok(), Some(f64::INFINITY));
        assert_eq!(read("\"-Infinity\"").ok(), Some(f64::NEG_INFINITY));
        assert_eq!(read("3").ok(), Some(3.0));
        let e = read("\"lots\"").expect_err("refused");
        assert!(e.to_string().contains("'lots' is not a number"), "{e}");
    }

    #[test]
    fn terms_with_a_volume_round_trip_non_finite() {
        let terms = Terms {
            total: f64::INFINITY,
            shape: 1.0,
            edge: f64::NAN,
            area: 0.0,
            centroid: 2.0,
            volume: Some(f64::NEG_INFINITY),
        };
        let json = serde_json::to_string(&terms).expect("writes");
        assert_eq!(
            json,
            r#"{"total":"inf","shape":1.0,"edge":"NaN","area":0.0,"centroid":2.0,"volume":"-inf"}"#
        );
        let back: Terms = serde_json::from_str(&json).expect("reads");
        assert_eq!(serde_json::to_string(&back).expect("writes"), json);
        let plane: Terms =
            serde_json::from_str(r#"{"total":1,"shape":null,"edge":0,"area":0,"centroid":0}"#)
                .expect("reads");
        assert_eq!(plane.volume, None);
        assert!(plane.shape.is_nan());
    }

    /// The mark is written right after `t` for frames outside [0, 1] only, and skipped on
    /// reading; frames without it serialise as the derived form did (checked against a
    /// derived copy of the struct).
    #[test]
    fn extrapolated_frames_are_marked_and_others_unchanged() {
        #[derive(Serialize)]
        struct Derived {
            index: usize,
            #[serde(skip_serializing_if = "Option::is_none")]
            t: Option<f64>,
            #[serde(skip_serializing_if = "Option::is_none")]
            iteration: Option<usize>,
            #[serde(skip_serializing_if = "Option::is_none")]
            energy: Option<Terms>,
            vertices: Vec<DVec2>,
        }
        let terms = Terms {
            total: 1.0,
            shape: 0.5,
            edge: 0.25,
            area: 0.0,
            centroid: f64::NAN,
            volume: None,
        };
        let vertices = vec![DVec2::new(0.5, -1.0), DVec2::X];
        for (t, iteration, energy) in [
            (Some(0.0), None, None),
            (Some(1.0), None, None),
            (Some(0.25), None, None),
            (None, Some(7), Some(terms)),
            (None, None, None),
        ] {
            let frame = Frame {
                index: 3,
                t,
                iteration,
                energy,
                vertices: vertices.clone(),
            };
            assert!(!frame.extrapolated());
            let derived = Derived {
                index: 3,
                t,
                iteration,
                energy,
                vertices: vertices.clone(),
            };
            assert_eq!(
                serde_json::to_string(&frame).expect("writes"),
                serde_json::to_string(&derived).expect("writes")
            );
        }
        for t in [1.3, -0.2, 1.0 + f64::EPSILON] {
            let frame = Frame {
                index: 0,
                t: Some(t),
                iteration: None,
                energy: None,
                vertices: vertices.clone(),
            };
            assert!(frame.extrapolated());
            let json = serde_json::to_string(&frame).expect("writes");
            assert!(
                json.starts_with(&format!("{{\"index\":0,\"t\":{t:?},\"extrapolated\":true,")),
                "{json}"
            );
            let back: Frame = serde_json::from_str(&json).expect("reads back");
            assert_eq!(back, frame);
        }
    }

    #[test]
    fn colour_time_is_the_clamped_time_or_the_frame_progress() {
        let frame = |index: usize, t: Option<f64>| Frame {
            index,
            t,
            iteration: t.is_none().then_some(10 * index),
            energy: None,
            vertices: vec![DVec2::ZERO],
        };
        let run = |frames: Vec<Frame>| Trajectory {
            command: "test".into(),
            params: serde_json::Value::Null,
            triangles: vec![[0, 0, 0]],
            colours: None,
            key_colours: None,
            target: vec![DVec2::ZERO],
            frames,
            view_box: None,
            summary: Summary::done(),
        };
        let times = [-0.5, 0.0, 0.3, 1.0, 1.25, f64::NAN];
        let interpolated = run(times
            .iter()
            .enumerate()
            .map(|(i, &t)| frame(i, Some(t)))
            .collect());
        let got: Vec<f64> = (0..6).map(|k| interpolated.colour_time(k)).collect();
        assert_eq!(got, [0.0, 0.0, 0.3, 1.0, 1.0, 0.0]);
        let simulated = run((0..5).map(|i| frame(i, None)).collect());
        let got: Vec<f64> = (0..5).map(|k| simulated.colour_time(k)).collect();
        assert_eq!(got, [0.0, 0.25, 0.5, 0.75, 1.0]);
        assert_eq!(run(vec![frame(0, None)]).colour_time(0), 0.0);
    }

    #[test]
    fn area_ratio_sees_flips() {
        let src = [DVec2::ZERO, DVec2::X, DVec2::Y];
        let half = [DVec2::ZERO, DVec2::X * 0.5, DVec2::Y];
        let flipped = [DVec2::ZERO, -DVec2::X, DVec2::Y];
        let tris = [[0, 1, 2]];
        assert_eq!(min_area_ratio(&src, &tris, [&half[..]]), 0.5);
        assert_eq!(min_area_ratio(&src, &tris, [&half[..], &flipped[..]]), -1.0);
    }
}
