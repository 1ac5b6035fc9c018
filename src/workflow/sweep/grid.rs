//! The grid of a sweep: the value lists of every varied parameter ([`Axes`]), the options
//! every run shares ([`Shared`]), the cartesian product numbered in a fixed order
//! ([`Grid`]), and the interleaved slices of it that shards run ([`Shard`]).
//!
//! **Order.** Run numbers r = 0..R−1 count through the product like digits of a mixed-radix
//! number: the stepper changes slowest, then `step`, `momentum`, `w-shape`, `w-edge`,
//! `w-area`, and `w-centroid` fastest, each through its list in the order given. So
//! `--step 0.02,0.05 --w-area 0,1` is run 0 = (0.02, 0), 1 = (0.02, 1), 2 = (0.05, 0),
//! 3 = (0.05, 1). Every parameter is crossed with every other, including `momentum` with
//! steppers that ignore it (only `momentum` uses μ).

use std::fmt;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::method::energy::weights::{PlaneWeights, Weights};
use crate::method::simulate::End;
use crate::method::simulate::options::SimulateOptions;
use crate::method::stepper::StepperKind;
use crate::record::frames::FrameSpacing;

use super::values::{MAX_VALUES, Param, canonical};

/// The value list of every parameter a sweep can vary (one value each when not varied).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Axes {
    /// The steppers (slowest-changing axis).
    pub stepper: Vec<StepperKind>,
    /// Step sizes δ.
    pub step: Vec<f64>,
    /// Momenta μ.
    pub momentum: Vec<f64>,
    /// Shape-term weights.
    pub w_shape: Vec<f64>,
    /// Edge-term weights.
    pub w_edge: Vec<f64>,
    /// Area-term weights.
    pub w_area: Vec<f64>,
    /// Centroid-term weights (fastest-changing axis).
    pub w_centroid: Vec<f64>,
}

impl Default for Axes {
    /// One value each: the `simulate` defaults.
    fn default() -> Self {
        let one = |p: Param| vec![p.default_value()];
        Axes {
            stepper: vec![StepperKind::default()],
            step: one(Param::Step),
            momentum: one(Param::Momentum),
            w_shape: one(Param::WShape),
            w_edge: one(Param::WEdge),
            w_area: one(Param::WArea),
            w_centroid: one(Param::WCentroid),
        }
    }
}

impl Axes {
    /// The value list of a numeric parameter.
    pub fn values(&self, p: Param) -> &[f64] {
        match p {
            Param::Step => &self.step,
            Param::Momentum => &self.momentum,
            Param::WShape => &self.w_shape,
            Param::WEdge => &self.w_edge,
            Param::WArea => &self.w_area,
            Param::WCentroid => &self.w_centroid,
        }
    }

    /// The value list of a numeric parameter, to set it.
    pub fn values_mut(&mut self, p: Param) -> &mut Vec<f64> {
        match p {
            Param::Step => &mut self.step,
            Param::Momentum => &mut self.momentum,
            Param::WShape => &mut self.w_shape,
            Param::WEdge => &mut self.w_edge,
            Param::WArea => &mut self.w_area,
            Param::WCentroid => &mut self.w_centroid,
        }
    }

    /// The length of every axis, slowest first (stepper, then [`Param::ALL`]).
    pub fn lengths(&self) -> [usize; 7] {
        let mut out = [self.stepper.len(), 0, 0, 0, 0, 0, 0];
        for (i, p) in Param::ALL.into_iter().enumerate() {
            out[i + 1] = self.values(p).len();
        }
        out
    }
}

/// The options every run of a sweep shares.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Shared {
    /// The iteration limit.
    pub max_iters: usize,
    /// The Procrustes tolerance.
    pub tol: f64,
    /// Run the alignment pre-pass first.
    pub align: bool,
    /// Frames kept per run (they decide the crossing count; the area ratio and the flips are
    /// measured over every iterate, as in `simulate`).
    pub frames: usize,
    /// What the frames are spaced evenly along.
    pub spacing: FrameSpacing,
}

impl Default for Shared {
    /// The `simulate` defaults.
    fn default() -> Self {
        let d = SimulateOptions::default();
        Shared {
            max_iters: d.max_iters,
            tol: d.tol,
            align: d.align,
            frames: d.frames,
            spacing: d.spacing,
        }
    }
}

/// The varied parameters of one run.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Params {
    /// The stepper.
    pub stepper: StepperKind,
    /// Step size δ.
    pub step: f64,
    /// Momentum μ.
    pub momentum: f64,
    /// The plane's term weights.
    pub weights: PlaneWeights,
}

impl Params {
    /// The value of a numeric parameter.
    pub fn value(&self, p: Param) -> f64 {
        match p {
            Param::Step => self.step,
            Param::Momentum => self.momentum,
            _ => p
                .term()
                .map_or(0.0, |t| (t.weight)(&Weights::from(self.weights))),
        }
    }
}

impl fmt::Display for Params {
    /// `stepper gd, step 0.05, momentum 0.9, w-shape 1, …` in canonical numbers.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "stepper {}", self.stepper)?;
        for p in Param::ALL {
            write!(f, ", {p} {}", canonical(self.value(p)))?;
        }
        Ok(())
    }
}

/// The whole sweep: the product of the axes, each run sharing `shared`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Grid {
    /// The value lists.
    pub axes: Axes,
    /// The options every run shares.
    pub shared: Shared,
}

impl Grid {
    /// A grid after checking it: no axis empty, at most `MAX_VALUES` runs, and every run's
    /// options valid (errors name the flag and, for a bad combination, the run).
    pub fn new(axes: Axes, shared: Shared) -> Result<Grid> {
        let grid = Grid { axes, shared };
        grid.validate()?;
        Ok(grid)
    }

    /// The checks of [`Grid::new`] (also run on grids read back from files).
    pub fn validate(&self) -> Result<()> {
        let lengths = self.axes.lengths();
        if lengths[0] == 0 {
            return Err(Error::option("stepper", "the list of steppers is empty"));
        }
        for (p, &n) in Param::ALL.iter().zip(&lengths[1..]) {
            if n == 0 {
                return Err(Error::option(p.field(), "the list of values is empty"));
            }
        }
        let total = lengths
            .iter()
            .try_fold(1usize, |acc, &n| acc.checked_mul(n))
            .filter(|&t| t <= MAX_VALUES);
        let Some(total) = total else {
            return Err(Error::option(
                "step",
                format!("the lists make more than {MAX_VALUES} runs"),
            ));
        };
        for r in 0..total {
            if let Err(Error::Option { option, reason }) =
                self.options(r).validate_in::<crate::math::dim::Plane>()
            {
                return Err(Error::option(
                    option,
                    format!("{reason} (run {r}: {})", self.params(r)),
                ));
            }
        }
        Ok(())
    }

    /// The number of runs R.
    pub fn len(&self) -> usize {
        self.axes.lengths().iter().product()
    }

    /// True when the grid has no runs (never, for a validated grid).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The axis positions of run `r`, slowest first (mixed radix, last axis fastest).
    pub fn digits(&self, r: usize) -> [usize; 7] {
        let lengths = self.axes.lengths();
        let mut digits = [0; 7];
        let mut rest = r;
        for i in (0..7).rev() {
            digits[i] = rest % lengths[i].max(1);
            rest /= lengths[i].max(1);
        }
        digits
    }

    /// The parameters of run `r` (`r < len()`).
    pub fn params(&self, r: usize) -> Params {
        let d = self.digits(r);
        let a = &self.axes;
        Params {
            stepper: a.stepper[d[0]],
            step: a.step[d[1]],
            momentum: a.momentum[d[2]],
            weights: PlaneWeights {
                shape: a.w_shape[d[3]],
                edge: a.w_edge[d[4]],
                area: a.w_area[d[5]],
                centroid: a.w_centroid[d[6]],
            },
        }
    }

    /// The full options of run `r`. The energy log is not kept (`log_every` = usize::MAX,
    /// so only the first and last iterations are logged).
    pub fn options(&self, r: usize) -> SimulateOptions {
        let p = self.params(r);
        SimulateOptions {
            weights: p.weights.into(),
            tets: SimulateOptions::DEFAULT_TETS,
            stepper: p.stepper,
            step: p.step,
            momentum: p.momentum,
            max_iters: self.shared.max_iters,
            tol: self.shared.tol,
            align: self.shared.align,
            frames: self.shared.frames,
            spacing: self.shared.spacing,
            log_every: usize::MAX,
            // Each cell shows the state its run reached, not the target it was placed on.
            end: End::Relaxed,
            turns: 0,
            chase: None,
        }
    }

    /// The parameters that take more than one value, in the grid's order (the stepper is
    /// `None` in this list's sense: see [`Grid::stepper_varies`]).
    pub fn varied(&self) -> Vec<Param> {
        Param::ALL
            .into_iter()
            .filter(|&p| self.axes.values(p).len() > 1)
            .collect()
    }

    /// True when more than one stepper is swept.
    pub fn stepper_varies(&self) -> bool {
        self.axes.stepper.len() > 1
    }
}

/// One of N interleaved slices of a grid: the runs r with r mod N = I − 1. `I` is 1-based
/// (1..=N), as batch schedulers number array tasks (Slurm's `$SLURM_ARRAY_TASK_ID` with
/// `--array=1-N`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Shard {
    /// I, in 1..=count.
    pub index: usize,
    /// N ≥ 1.
    pub count: usize,
}

impl Shard {
    /// The whole grid as one shard.
    pub const WHOLE: Shard = Shard { index: 1, count: 1 };

    /// A shard after checking 1 ≤ index ≤ count.
    pub fn new(index: usize, count: usize) -> Result<Shard> {
        if count == 0 || index == 0 || index > count {
            return Err(Error::option(
                "shard",
                format!("'{index}/{count}': I/N needs 1 ≤ I ≤ N (I is 1-based)"),
            ));
        }
        Ok(Shard { index, count })
    }

    /// Parses `I/N`, e.g. `2/8`.
    pub fn parse(text: &str) -> Result<Shard> {
        let bad = || {
            Error::option(
                "shard",
                format!("'{text}' is not I/N with whole numbers 1 ≤ I ≤ N (I is 1-based)"),
            )
        };
        let (i, n) = text.split_once('/').ok_or_else(bad)?;
        let i = i.trim().parse().map_err(|_| bad())?;
        let n = n.trim().parse().map_err(|_| bad())?;
        Shard::new(i, n).map_err(|_| bad())
    }

    /// True when run `r` belongs to this shard.
    pub fn contains(&self, r: usize) -> bool {
        r % self.count == self.index - 1
    }

    /// The runs of this shard among `0..total`, in order.
    pub fn runs(&self, total: usize) -> impl Iterator<Item = usize> + use<> {
        (self.index - 1..total).step_by(self.count)
    }

    /// True when this shard is the whole grid.
    pub fn is_whole(&self) -> bool {
        self.count == 1
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(step: &str, w_area: &str, stepper: &str) -> Grid {
        let axes = Axes {
            step: Param::Step.parse(step).unwrap(),
            w_area: Param::WArea.parse(w_area).unwrap(),
            stepper: super::super::values::parse_steppers(stepper).unwrap(),
            ..Axes::default()
        };
        Grid::new(axes, Shared::default()).unwrap()
    }

    #[test]
    fn runs_count_through_the_product_last_axis_fastest() {
        let g = grid("0.02,0.05", "0,1,10", "gd,adaptive");
        assert_eq!(g.len(), 12);
        let mut seen = Vec::new();
        for r in 0..g.len() {
            let p = g.params(r);
            // Independent decoding: r = ((stepper·2) + step)·3 + area.
            let (s, rest) = (r / 6, r % 6);
            assert_eq!(p.stepper, [StepperKind::Gd, StepperKind::Adaptive][s]);
            assert_eq!(p.step, [0.02, 0.05][rest / 3]);
            assert_eq!(p.weights.area, [0.0, 1.0, 10.0][rest % 3]);
            assert_eq!(p.momentum, SimulateOptions::DEFAULT_MOMENTUM);
            let o = g.options(r);
            assert_eq!(
                (o.step, PlaneWeights::from(o.weights), o.stepper),
                (p.step, p.weights, p.stepper)
            );
            seen.push((p.stepper.name(), p.step.to_bits(), p.weights.area.to_bits()));
        }
        seen.sort();
        seen.dedup();
        assert_eq!(seen.len(), 12, "every combination exactly once");
        assert_eq!(g.varied(), [Param::Step, Param::WArea]);
        assert!(g.stepper_varies());
    }

    #[test]
    fn a_combination_with_every_weight_zero_is_refused() {
        let mut axes = Axes::default();
        for p in [Param::WShape, Param::WEdge, Param::WArea, Param::WCentroid] {
            *axes.values_mut(p) = vec![1.0, 0.0];
        }
        let e = Grid::new(axes, Shared::default()).unwrap_err();
        assert!(e.is_bad_input() && e.to_string().contains("run 15"), "{e}");
    }

    #[test]
    fn shards_interleave_and_cover_the_grid_once() {
        let total = 10;
        let shards: Vec<Shard> = (1..=3).map(|i| Shard::new(i, 3).unwrap()).collect();
        let mut all: Vec<usize> = shards.iter().flat_map(|s| s.runs(total)).collect();
        assert_eq!(shards[0].runs(total).collect::<Vec<_>>(), [0, 3, 6, 9]);
        assert_eq!(shards[2].runs(total).collect::<Vec<_>>(), [2, 5, 8]);
        all.sort();
        assert_eq!(all, (0..total).collect::<Vec<_>>());
        for s in &shards {
            assert!(s.runs(total).all(|r| s.contains(r)));
        }
        assert_eq!(Shard::parse(" 2/3").unwrap(), shards[1]);
        assert_eq!(shards[1].to_string(), "2/3");
        for bad in ["0/3", "4/3", "1/0", "3", "a/b", "1/3/4", "-1/3", ""] {
            let e = Shard::parse(bad).unwrap_err();
            assert!(
                e.is_bad_input() && e.to_string().contains("option `shard`:"),
                "{e}"
            );
        }
    }
}
