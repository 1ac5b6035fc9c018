//! Frame times of an interpolation (conventions §2, "Frame times: easing and extrapolation"):
//! which time t each of the F evenly spaced frames is drawn at.
//!
//! Frame f has the progress u = f / (F − 1) ∈ [0, 1]. An [`Ease`] curve maps u to an eased
//! progress s = ease(u) with ease(0) = 0 and ease(1) = 1, and the [`TimeRange`] A:B places it:
//! t = (1 − s)·A + s·B. So the ease shapes the run over the whole range (an `in-out` run over
//! −0.2:1.2 starts and ends slowly at −0.2 and 1.2, not at 0 and 1), and the ends are exactly A
//! and B. With the defaults (`linear`, 0:1) t = u to the bit, as before easing existed.
//!
//! A frame whose t lies outside [0, 1] is *extrapolated*: the local maps A(t) are continued
//! beyond the source and the target (conventions §2), and the frame is marked in
//! `trajectory.json` and in the pictures.

use std::f64::consts::PI;
use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// How the evenly spaced frame progress u ∈ [0, 1] maps to the eased progress s ∈ [0, 1]
/// (the curves of CSS and GSAP: `in`, `out`, `in-out` are their cubic "power2").
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum Ease {
    /// s = u: evenly spaced times.
    #[default]
    #[cfg_attr(
        feature = "cli",
        value(help = "s = u: evenly spaced times (as before)")
    )]
    Linear,
    /// s = u³: starts slowly.
    #[cfg_attr(feature = "cli", value(help = "s = u³: starts slowly"))]
    In,
    /// s = 1 − (1 − u)³: ends slowly.
    #[cfg_attr(feature = "cli", value(help = "s = 1 − (1 − u)³: ends slowly"))]
    Out,
    /// s = 4u³ for u < ½, else 1 − (2 − 2u)³ / 2: starts and ends slowly.
    #[cfg_attr(
        feature = "cli",
        value(help = "s = 4u³ (u < ½), 1 − (2 − 2u)³/2 (u ≥ ½): slow at both ends")
    )]
    InOut,
    /// s = (1 − cos πu) / 2: a gentler in-out.
    #[cfg_attr(feature = "cli", value(help = "s = (1 − cos πu)/2: a gentler in-out"))]
    SineInOut,
    /// s = u²(3 − 2u): the smoothstep polynomial, gentler still.
    #[cfg_attr(
        feature = "cli",
        value(help = "s = u²(3 − 2u): the smoothstep polynomial")
    )]
    Smoothstep,
}

names!(Ease {
    Linear => "linear",
    In => "in",
    Out => "out",
    InOut => "in-out",
    SineInOut => "sine-in-out",
    Smoothstep => "smoothstep",
});

impl Ease {
    /// Every curve, in the order of the command line's list.
    pub const ALL: [Ease; 6] = [
        Ease::Linear,
        Ease::In,
        Ease::Out,
        Ease::InOut,
        Ease::SineInOut,
        Ease::Smoothstep,
    ];

    /// s = ease(u) for u ∈ [0, 1]; the ends are exact (ease(0) = 0, ease(1) = 1) and every
    /// curve is non-decreasing. `linear` returns u itself.
    pub fn apply(self, u: f64) -> f64 {
        if self == Ease::Linear {
            return u;
        }
        if u <= 0.0 {
            return 0.0;
        }
        if u >= 1.0 {
            return 1.0;
        }
        match self {
            Ease::Linear => u,
            Ease::In => u * u * u,
            Ease::Out => {
                let v = 1.0 - u;
                1.0 - v * v * v
            }
            Ease::InOut => {
                if u < 0.5 {
                    4.0 * u * u * u
                } else {
                    let v = 2.0 - 2.0 * u;
                    1.0 - v * v * v / 2.0
                }
            }
            Ease::SineInOut => (1.0 - (PI * u).cos()) / 2.0,
            Ease::Smoothstep => u * u * (3.0 - 2.0 * u),
        }
    }

    /// True for `linear` (left out of a run's parameters, which then read as before).
    pub fn is_linear(&self) -> bool {
        *self == Ease::Linear
    }
}

/// The interpolation times A..B the frames span (`--t-range A:B`); 0:1 by default. Written in
/// a run's parameters as `[A, B]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(from = "[f64; 2]", into = "[f64; 2]")]
pub struct TimeRange {
    /// The first frame's time A.
    pub start: f64,
    /// The last frame's time B.
    pub end: f64,
}

impl TimeRange {
    /// The source to the target, 0:1.
    pub const UNIT: TimeRange = TimeRange {
        start: 0.0,
        end: 1.0,
    };
    /// The largest |A| and |B| accepted: beyond it the continued maps (S^t, R(tθ)) say little
    /// about the pair and soon overflow.
    pub const MAX_ABS: f64 = 10.0;

    /// True for 0:1 (left out of a run's parameters).
    pub fn is_unit(&self) -> bool {
        *self == TimeRange::UNIT
    }

    /// Checks A < B, both finite, |A|, |B| ≤ [`Self::MAX_ABS`]; errors name the option field
    /// `t_range`.
    pub fn validate(&self) -> Result<()> {
        let (a, b) = (self.start, self.end);
        if !a.is_finite() || !b.is_finite() {
            return Err(Error::option(
                "t_range",
                format!("{self} is not a range of finite times"),
            ));
        }
        if a.abs() > Self::MAX_ABS || b.abs() > Self::MAX_ABS {
            return Err(Error::option(
                "t_range",
                format!(
                    "{self} reaches beyond ±{}: times that far from [0, 1] are not supported",
                    Self::MAX_ABS
                ),
            ));
        }
        if a >= b {
            return Err(Error::option(
                "t_range",
                format!("{self} must start before it ends (A < B in A:B)"),
            ));
        }
        Ok(())
    }

    /// t = (1 − s)·A + s·B: exactly A at s = 0, B at s = 1, and s itself for 0:1.
    pub fn at(&self, s: f64) -> f64 {
        (1.0 - s) * self.start + s * self.end
    }
}

impl Default for TimeRange {
    fn default() -> Self {
        TimeRange::UNIT
    }
}

impl From<[f64; 2]> for TimeRange {
    fn from([start, end]: [f64; 2]) -> Self {
        TimeRange { start, end }
    }
}

impl From<TimeRange> for [f64; 2] {
    fn from(r: TimeRange) -> Self {
        [r.start, r.end]
    }
}

impl fmt::Display for TimeRange {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}", self.start, self.end)
    }
}

impl FromStr for TimeRange {
    type Err = String;

    /// Parses `A:B` (two numbers; the range is checked by [`TimeRange::validate`]).
    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || format!("'{s}' is not a time range A:B (two numbers, e.g. 0:1.3 or -0.2:1.2)");
        let (a, b) = s.split_once(':').ok_or_else(bad)?;
        let number = |x: &str| x.trim().parse::<f64>().map_err(|_| bad());
        Ok(TimeRange {
            start: number(a)?,
            end: number(b)?,
        })
    }
}

/// The time of frame `index` of `frames` (≥ 2): t = range.at(ease(index / (frames − 1))).
pub fn frame_time(index: usize, frames: usize, ease: Ease, range: TimeRange) -> f64 {
    let u = index as f64 / (frames - 1).max(1) as f64;
    range.at(ease.apply(u))
}

/// True when a frame at time `t` is extrapolated (t outside [0, 1]).
pub fn is_extrapolated(t: f64) -> bool {
    !(0.0..=1.0).contains(&t)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A curve and its closed form.
    type Closed = (Ease, fn(f64) -> f64);

    /// Each curve against its closed form written out here, with fixed ends and no descent.
    #[test]
    fn curves_match_their_closed_forms_and_are_monotone() {
        let closed: [Closed; 6] = [
            (Ease::Linear, |u| u),
            (Ease::In, |u| u.powi(3)),
            (Ease::Out, |u| 1.0 - (1.0 - u).powi(3)),
            (Ease::InOut, |u| {
                if u < 0.5 {
                    4.0 * u.powi(3)
                } else {
                    1.0 - (-2.0 * u + 2.0).powi(3) / 2.0
                }
            }),
            (Ease::SineInOut, |u| -((PI * u).cos() - 1.0) / 2.0),
            (Ease::Smoothstep, |u| 3.0 * u * u - 2.0 * u.powi(3)),
        ];
        for (ease, form) in closed {
            assert_eq!(ease.apply(0.0), 0.0, "{ease}");
            assert_eq!(ease.apply(1.0), 1.0, "{ease}");
            let mut last = 0.0;
            for k in 0..=1000 {
                let u = f64::from(k) / 1000.0;
                let s = ease.apply(u);
                assert!(
                    (s - form(u)).abs() < 1e-12,
                    "{ease} at {u}: {s} vs {}",
                    form(u)
                );
                assert!(s >= last, "{ease} falls at {u}");
                assert!((0.0..=1.0).contains(&s));
                last = s;
            }
        }
        // The symmetric curves pass through ½ at ½; in and out are reflections.
        for ease in [Ease::InOut, Ease::SineInOut, Ease::Smoothstep] {
            assert!((ease.apply(0.5) - 0.5).abs() < 1e-15, "{ease}");
        }
        for k in 0..=100 {
            let u = f64::from(k) / 100.0;
            assert!((Ease::In.apply(u) + Ease::Out.apply(1.0 - u) - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn names_round_trip() {
        for ease in Ease::ALL {
            assert_eq!(ease.name().parse::<Ease>(), Ok(ease));
            let json = serde_json::to_string(&ease).expect("writes");
            assert_eq!(json, format!("\"{}\"", ease.name()));
        }
        let e = "bounce".parse::<Ease>().expect_err("refused");
        assert!(e.contains("in-out") && e.contains("bounce"), "{e}");
    }

    /// The default times are k / (F − 1) to the bit; a range's ends are exact.
    #[test]
    fn default_times_are_the_old_ones_and_ends_are_exact() {
        for frames in [2, 3, 7, 60, 101] {
            for k in 0..frames {
                let old = k as f64 / (frames - 1) as f64;
                let new = frame_time(k, frames, Ease::Linear, TimeRange::UNIT);
                assert_eq!(new.to_bits(), old.to_bits());
            }
            for ease in Ease::ALL {
                for (a, b) in [(-0.2, 1.2), (0.0, 1.3), (0.1, 0.7), (-10.0, 10.0)] {
                    let range = TimeRange { start: a, end: b };
                    assert_eq!(frame_time(0, frames, ease, range), a);
                    assert_eq!(frame_time(frames - 1, frames, ease, range), b);
                }
            }
        }
        let range = TimeRange {
            start: -0.2,
            end: 1.2,
        };
        let t = frame_time(5, 11, Ease::InOut, range);
        assert!((t - (-0.2 + 1.4 * 0.5)).abs() < 1e-15);
        assert!(is_extrapolated(-0.2) && is_extrapolated(1.0000001));
        assert!(!is_extrapolated(0.0) && !is_extrapolated(1.0) && !is_extrapolated(0.5));
    }

    #[test]
    fn ranges_parse_and_bad_ones_are_refused_naming_the_field() {
        let r: TimeRange = "-0.2:1.2".parse().expect("parses");
        assert_eq!((r.start, r.end), (-0.2, 1.2));
        assert!(r.validate().is_ok());
        assert_eq!(r.to_string(), "-0.2:1.2");
        for bad in ["1.3", "a:b", "0:", ":1", "0:1:2", ""] {
            assert!(bad.parse::<TimeRange>().is_err(), "{bad}");
        }
        for (range, why) in [
            ("1:0", "start before"),
            ("0.5:0.5", "start before"),
            ("0:11", "±10"),
            ("-10.5:1", "±10"),
            ("nan:1", "finite"),
            ("0:inf", "finite"),
        ] {
            let r: TimeRange = range.parse().expect("two numbers");
            let e = r.validate().expect_err(range).to_string();
            assert!(e.contains("t_range") && e.contains(why), "{range}: {e}");
        }
        let json = serde_json::to_string(&r).expect("writes");
        assert_eq!(json, "[-0.2,1.2]");
        let back: TimeRange = serde_json::from_str(&json).expect("reads");
        assert_eq!(back, r);
    }
}
