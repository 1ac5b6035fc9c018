//! The value lists of a sweep's flags: what `--step 0.02,0.05,0.1`, `--w-area 0:10:5` or
//! `--step 0.01:0.2:log5` mean, checked against each parameter's domain, and printed back in
//! one canonical form.
//!
//! A list is comma-separated items; an item is a number or a range:
//! * `a:b:N` — N values evenly spaced from a to b inclusive: v_k = a + (b − a)·k/(N − 1);
//! * `a:b:logN` — N values geometrically spaced from a to b inclusive (a, b > 0):
//!   v_k = exp(ln a + (ln b − ln a)·k/(N − 1)).
//!
//! Both endpoints are exactly a and b (not the rounded formula). N = 1 is accepted only when
//! a = b; N = 0, an empty item or list, a value outside the parameter's domain, and a value
//! given twice are errors naming the option field and the text.

use std::fmt;

use crate::error::{Error, Result};
use crate::method::energy::TermInfo;
use crate::method::simulate::options::SimulateOptions;
use crate::method::stepper::StepperKind;

/// The most values one flag may expand to (and the most runs a grid may have): beyond this a
/// typo such as `0:1:1000000000` would exhaust memory before any run starts.
pub const MAX_VALUES: usize = 100_000;

/// A numeric parameter a sweep can vary, in the grid's order (slowest first after the
/// stepper).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Param {
    /// The step size δ (`--step`), > 0.
    Step,
    /// The momentum μ (`--momentum`), in [0, 1).
    Momentum,
    /// The weight of the shape-matching term (`--w-shape`), ≥ 0.
    WShape,
    /// The weight of the edge-length term (`--w-edge`), ≥ 0.
    WEdge,
    /// The weight of the signed-area term (`--w-area`), ≥ 0.
    WArea,
    /// The weight of the centroid-distance term (`--w-centroid`), ≥ 0.
    WCentroid,
}

impl Param {
    /// Every parameter, in the grid's order.
    pub const ALL: [Param; 6] = [
        Param::Step,
        Param::Momentum,
        Param::WShape,
        Param::WEdge,
        Param::WArea,
        Param::WCentroid,
    ];

    /// The energy term whose weight the parameter is, from the registry
    /// ([`crate::method::energy::TERMS`]); `None` for the step and the momentum.
    pub fn term(self) -> Option<&'static TermInfo> {
        let name = match self {
            Param::Step | Param::Momentum => return None,
            Param::WShape => "shape",
            Param::WEdge => "edge",
            Param::WArea => "area",
            Param::WCentroid => "centroid",
        };
        TermInfo::named(name)
    }

    /// The option field errors name, e.g. `step` or `weights.area` (the CLI maps it to its
    /// flag).
    pub fn field(self) -> &'static str {
        match (self, self.term()) {
            (Param::Step, _) => "step",
            (Param::Momentum, _) => "momentum",
            (_, Some(t)) => t.field,
            (_, None) => "weights",
        }
    }

    /// The name in `sweep.csv`'s header and `sweep.json`, e.g. `w_area`.
    pub fn column(self) -> &'static str {
        match (self, self.term()) {
            (Param::Step, _) => "step",
            (Param::Momentum, _) => "momentum",
            (_, Some(t)) => t.sweep_column,
            (_, None) => "w",
        }
    }

    /// The short name in `sweep.png`'s cell labels, e.g. `wa`.
    pub fn short(self) -> &'static str {
        match (self, self.term()) {
            (Param::Step, _) => "s",
            (Param::Momentum, _) => "m",
            (_, Some(t)) => t.sweep_short,
            (_, None) => "w",
        }
    }

    /// The `simulate` default: the list a sweep uses when the flag is not given.
    pub fn default_value(self) -> f64 {
        match (self, self.term()) {
            (Param::Step, _) => SimulateOptions::DEFAULT_STEP,
            (Param::Momentum, _) => SimulateOptions::DEFAULT_MOMENTUM,
            (_, Some(t)) => t.default,
            (_, None) => 0.0,
        }
    }

    /// Why `v` is outside the parameter's domain, if it is.
    fn refuse(self, v: f64) -> Option<&'static str> {
        let ok = v.is_finite()
            && match self {
                Param::Step => v > 0.0,
                Param::Momentum => (0.0..1.0).contains(&v),
                _ => v >= 0.0,
            };
        (!ok).then_some(match self {
            Param::Step => "a step must be finite and > 0",
            Param::Momentum => "a momentum must be in [0, 1)",
            _ => "a weight must be finite and ≥ 0",
        })
    }

    /// Parses the flag's value list (see the module docs); errors name the option field and
    /// the text.
    pub fn parse(self, text: &str) -> Result<Vec<f64>> {
        let field = self.field();
        let bad = |reason: String| Error::option(field, format!("'{text}': {reason}"));
        if text.trim().is_empty() {
            return Err(bad("an empty list".into()));
        }
        let mut values = Vec::new();
        for item in text.split(',').map(str::trim) {
            if item.is_empty() {
                return Err(bad("an empty item in the list".into()));
            }
            let expanded = if item.contains(':') {
                expand_range(item).map_err(|r| bad(format!("range '{item}': {r}")))?
            } else {
                vec![number(item).map_err(&bad)?]
            };
            values.extend(expanded);
            if values.len() > MAX_VALUES {
                return Err(bad(format!("more than {MAX_VALUES} values")));
            }
        }
        for (i, &v) in values.iter().enumerate() {
            if let Some(reason) = self.refuse(v) {
                return Err(bad(format!("{} is refused: {reason}", canonical(v))));
            }
            if values[..i].contains(&v) {
                return Err(bad(format!(
                    "{} is given twice (each combination runs once)",
                    canonical(v)
                )));
            }
        }
        Ok(values)
    }
}

impl fmt::Display for Param {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.term() {
            Some(t) => write!(f, "w-{}", t.name),
            None => f.write_str(self.column()),
        }
    }
}

/// One finite number (−0 is read as 0, so that it prints back as `0`).
fn number(text: &str) -> std::result::Result<f64, String> {
    match text.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v + 0.0),
        _ => Err(format!("'{text}' is not a finite number")),
    }
}

/// The values of one `a:b:N` or `a:b:logN` range.
fn expand_range(item: &str) -> std::result::Result<Vec<f64>, String> {
    let parts: Vec<&str> = item.split(':').map(str::trim).collect();
    let [a, b, n] = parts[..] else {
        return Err("expected a:b:N or a:b:logN".into());
    };
    let (a, b) = (number(a)?, number(b)?);
    let (log, count) = match n.strip_prefix("log") {
        Some(rest) => (true, rest),
        None => (false, n),
    };
    let count: usize = count
        .parse()
        .map_err(|_| format!("'{n}' is not N or logN with N a whole number"))?;
    if count == 0 {
        return Err("N = 0 values: the range is empty".into());
    }
    if count > MAX_VALUES {
        return Err(format!("N = {count} is more than {MAX_VALUES} values"));
    }
    if count == 1 && a != b {
        return Err(format!(
            "N = 1 cannot go from {} to {}",
            canonical(a),
            canonical(b)
        ));
    }
    if log && !(a > 0.0 && b > 0.0) {
        return Err("a log range needs both ends > 0".into());
    }
    let last = count - 1;
    Ok((0..count)
        .map(|k| {
            if k == 0 {
                a
            } else if k == last {
                b
            } else {
                let f = k as f64 / last as f64;
                if log {
                    (a.ln() + (b.ln() - a.ln()) * f).exp()
                } else {
                    a + (b - a) * f
                }
            }
        })
        .collect())
}

/// Parses a `--stepper` list such as `gd,momentum,adaptive` (no repeats, not empty).
pub fn parse_steppers(text: &str) -> Result<Vec<StepperKind>> {
    let bad = |reason: String| Error::option("stepper", format!("'{text}': {reason}"));
    if text.trim().is_empty() {
        return Err(bad("an empty list".into()));
    }
    let mut kinds = Vec::new();
    for item in text.split(',').map(str::trim) {
        let kind: StepperKind = item.parse().map_err(bad)?;
        if kinds.contains(&kind) {
            return Err(bad(format!("{kind} is given twice")));
        }
        kinds.push(kind);
    }
    Ok(kinds)
}

/// The canonical text of a value: the shortest digits that read back to the same f64, in
/// plain notation for 1e-4 ≤ |v| < 1e15 (and 0), in exponent notation (`1e-7`, `2.5e20`)
/// otherwise.
pub fn canonical(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 || (1e-4..1e15).contains(&a) || !v.is_finite() {
        format!("{}", v + 0.0)
    } else {
        format!("{v:e}")
    }
}

/// A value list in canonical form, comma-separated (what the flag could be given as).
pub fn canonical_list(values: &[f64]) -> String {
    values
        .iter()
        .map(|&v| canonical(v))
        .collect::<Vec<_>>()
        .join(",")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn message(e: Error) -> String {
        assert!(e.is_bad_input(), "{e}");
        e.to_string()
    }

    #[test]
    fn lists_keep_their_order() {
        assert_eq!(
            Param::Step.parse("0.02, 0.05,0.1").unwrap(),
            [0.02, 0.05, 0.1]
        );
        assert_eq!(Param::WArea.parse("10,0,1").unwrap(), [10.0, 0.0, 1.0]);
    }

    #[test]
    fn linear_ranges_are_evenly_spaced_with_exact_ends() {
        // Quarters are exact in binary, so the hand values are exact.
        assert_eq!(
            Param::WArea.parse("0:1:5").unwrap(),
            [0.0, 0.25, 0.5, 0.75, 1.0]
        );
        assert_eq!(Param::WArea.parse("2:1:3").unwrap(), [2.0, 1.5, 1.0]);
        // 0.1 + (0.3 − 0.1)·1 is not exactly 0.3 in f64; the end must be.
        let v = Param::Step.parse("0.1:0.3:3").unwrap();
        assert_eq!((v[0], v[2], v.len()), (0.1, 0.3, 3));
        assert!((v[1] - 0.2).abs() < 1e-16);
        assert_eq!(Param::Step.parse("0.5:0.5:1").unwrap(), [0.5]);
    }

    #[test]
    fn log_ranges_are_geometric_with_exact_ends() {
        let v = Param::Step.parse("0.01:1:log3").unwrap();
        assert_eq!((v[0], v[2], v.len()), (0.01, 1.0, 3));
        assert!((v[1] - 0.1).abs() < 1e-15);
        let v = Param::Step.parse("0.01:0.2:log5").unwrap();
        assert_eq!((v[0], v[4], v.len()), (0.01, 0.2, 5));
        let ratio = 20f64.powf(0.25);
        for (k, &got) in v.iter().enumerate().take(4).skip(1) {
            let want = 0.01 * ratio.powi(k as i32);
            assert!((got - want).abs() < 1e-15 * want, "{k}: {got} vs {want}");
        }
        // A list may mix values and ranges.
        assert_eq!(
            Param::WEdge.parse("0,1:100:log3").unwrap().len(),
            4,
            "0 then 1, 10, 100"
        );
    }

    #[test]
    fn malformed_or_empty_ranges_name_the_flag_and_text() {
        for (param, text) in [
            (Param::Step, "0.1:0.01:log0"),
            (Param::Step, "0:1:log3"),
            (Param::Step, "-1:1:log3"),
            (Param::Step, "x"),
            (Param::Step, ""),
            (Param::Step, "0.1,,0.2"),
            (Param::Step, "0.1:0.2"),
            (Param::Step, "0.1:0.2:3:4"),
            (Param::Step, "0.1:0.2:three"),
            (Param::Step, "0.1:0.2:0"),
            (Param::Step, "0.1:0.2:1"),
            (Param::Step, "0"),
            (Param::Step, "inf"),
            (Param::WArea, "-1"),
            (Param::WArea, "1,-0.5"),
            (Param::WArea, "-1:1:3"),
            (Param::Momentum, "1"),
            (Param::WShape, "1,1"),
            (Param::WShape, "0:1:2,1"),
            (Param::Step, "0:1:200000"),
        ] {
            let text_owned = text.to_string();
            let m = message(param.parse(text).unwrap_err());
            assert!(m.contains(&format!("option `{}`:", param.field())), "{m}");
            assert!(m.contains(&format!("'{text_owned}'")), "{m}");
        }
    }

    #[test]
    fn steppers_parse_and_refuse_repeats() {
        assert_eq!(
            parse_steppers("gd,momentum,adaptive").unwrap(),
            [
                StepperKind::Gd,
                StepperKind::Momentum,
                StepperKind::Adaptive
            ]
        );
        for text in ["", "gd,gd", "newton", "gd,"] {
            assert!(message(parse_steppers(text).unwrap_err()).contains("option `stepper`:"));
        }
    }

    #[test]
    fn canonical_text_reads_back_to_the_same_value() {
        assert_eq!(canonical(0.1), "0.1");
        assert_eq!(canonical(10.0), "10");
        assert_eq!(canonical(-0.0), "0");
        assert_eq!(canonical(1e-7), "1e-7");
        assert_eq!(canonical(2.5e20), "2.5e20");
        for v in [0.1, 1.0 / 3.0, 1e-7, 123456.789, 2.5e20, 0.0001, 9.99e-5] {
            assert_eq!(canonical(v).parse::<f64>().unwrap(), v);
        }
        assert_eq!(canonical_list(&[0.02, 1.0]), "0.02,1");
    }
}
