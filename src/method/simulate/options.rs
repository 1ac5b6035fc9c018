//! [`SimulateOptions`]: everything that defines a simulation run, in the plane or in space, and
//! its checks. Errors name the option's field (`step`, `weights.area`), never a flag.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::math::dim::Dim;
use crate::mesh::tetrise::TetMode;
use crate::method::energy::weights::Weights;
use crate::method::stepper::StepperKind;
use crate::record::frames::FrameSpacing;

/// Everything that defines a simulation run. `weights.volume` and `tets` are used in space
/// only (ignored in the plane, and left out of the plane's `trajectory.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulateOptions {
    /// The term weights.
    pub weights: Weights,
    /// Which ghost vertices make the tetrahedra (space only).
    pub tets: TetMode,
    /// The stepper.
    pub stepper: StepperKind,
    /// Step size δ (the initial step for `adaptive`).
    pub step: f64,
    /// Momentum μ in [0, 1) for the `momentum` stepper.
    pub momentum: f64,
    /// The iteration limit.
    pub max_iters: usize,
    /// Convergence tolerance on the Procrustes distance of the mesh vertices (normalised
    /// units).
    pub tol: f64,
    /// Run the shape-matching alignment pre-pass first (conventions §3; Kabsch in space).
    pub align: bool,
    /// How many frames to keep (≥ 2).
    pub frames: usize,
    /// What the frames are spaced evenly along.
    pub spacing: FrameSpacing,
    /// Log every N-th iteration to the energy log (the last one is always logged).
    pub log_every: usize,
    /// Where the morph ends: on the target as placed (the rigid motion from the relaxed state
    /// to Q spread over the frames), or on the relaxed state itself. A file without the field
    /// was made before placement existed, so it reads as `relaxed`; `relaxed` is left out when
    /// written, so such runs keep the bytes of those files.
    #[serde(default = "End::relaxed", skip_serializing_if = "End::is_relaxed")]
    pub end: End,
    /// Extra full turns added to the spread rotation (with `end` target): 0 turns the short way.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub turns: i32,
    /// Chase a target moving along the interpolation from P to Q in stages (conventions §4),
    /// for turns too large for one descent; `None` (the default) runs one descent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub chase: Option<super::chase::Chase>,
}

/// Whether `turns` is 0 (left out of files).
pub(super) fn is_zero(turns: &i32) -> bool {
    *turns == 0
}

/// Where a simulation's last frame is (conventions §4).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum End {
    /// On the target Q as placed: the best rigid motion from the relaxed state onto Q is spread
    /// over the frames, and a converged run's last frame is Q itself.
    #[default]
    #[cfg_attr(
        feature = "cli",
        value(
            help = "On the target as placed: the rigid motion from the relaxed shape to the target is spread over the frames"
        )
    )]
    Target,
    /// Where the energy left it: the target's shape, rigidly moved (the energy does not see
    /// rotations).
    #[cfg_attr(
        feature = "cli",
        value(help = "Where the descent left it: the target's shape, turned and moved as it came")
    )]
    Relaxed,
}

impl End {
    /// `Relaxed`: the reading of a file that has no `end`.
    pub fn relaxed() -> End {
        End::Relaxed
    }

    /// Whether this is `Relaxed`.
    pub fn is_relaxed(&self) -> bool {
        *self == End::Relaxed
    }

    /// The name used on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            End::Target => "target",
            End::Relaxed => "relaxed",
        }
    }
}

impl SimulateOptions {
    /// Default step δ: stable for `gd` on the built-in examples, and the starting step of
    /// `adaptive`.
    pub const DEFAULT_STEP: f64 = 0.05;
    /// Default momentum μ.
    pub const DEFAULT_MOMENTUM: f64 = 0.9;
    /// Default iteration limit.
    pub const DEFAULT_MAX_ITERS: usize = 50_000;
    /// Default Procrustes tolerance (conventions §4).
    pub const DEFAULT_TOL: f64 = 1e-3;
    /// Default number of frames.
    pub const DEFAULT_FRAMES: usize = 60;
    /// Default tetrisation: one ghost per interior edge. Coupling neighbouring faces through
    /// their shared ghost is what lets the descent bend a mesh far: with face ghosts
    /// `arm-raise-90` does not reach the tolerance in 50,000 iterations, with edge ghosts it
    /// converges in 2,206 (and the 270° tube in 2,403 instead of 9,385).
    pub const DEFAULT_TETS: TetMode = TetMode::Edge;
    /// The most frames a run may keep ([`crate::record::frames::MAX_FRAMES`]).
    pub const MAX_FRAMES: usize = crate::record::frames::MAX_FRAMES;
    /// The largest iteration limit accepted (10⁹: days of work on a large mesh, and far below
    /// where any count could overflow; memory does not grow with it, see
    /// [`super::MAX_LOG_ROWS`]).
    pub const MAX_MAX_ITERS: usize = 1_000_000_000;

    /// Checks every value used in dimension `D` (the weights of `D`'s terms); the error names
    /// the option's field.
    pub fn validate_in<D: Dim>(&self) -> Result<()> {
        for t in Weights::terms::<D>() {
            let v = (t.weight)(&self.weights);
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::option(
                    t.field,
                    format!("{v} is not a finite weight ≥ 0"),
                ));
            }
        }
        if self.weights.named::<D>().iter().all(|(_, v)| *v == 0.0) {
            return Err(Error::option(
                "weights.shape",
                "every weight is 0: there is nothing to minimise",
            ));
        }
        if !(self.step.is_finite() && self.step > 0.0) {
            return Err(Error::option(
                "step",
                format!("{} is not a finite step > 0", self.step),
            ));
        }
        if !(self.momentum.is_finite() && (0.0..1.0).contains(&self.momentum)) {
            return Err(Error::option(
                "momentum",
                format!("{} is not in [0, 1)", self.momentum),
            ));
        }
        if !(self.tol.is_finite() && self.tol >= 0.0) {
            return Err(Error::option(
                "tol",
                format!("{} is not a finite tolerance ≥ 0", self.tol),
            ));
        }
        crate::record::frames::check_frames(self.frames)?;
        if self.max_iters > Self::MAX_MAX_ITERS {
            return Err(Error::option(
                "max_iters",
                format!("{} is above {}", self.max_iters, Self::MAX_MAX_ITERS),
            ));
        }
        if self.log_every == 0 {
            return Err(Error::option("log_every", "must be at least 1"));
        }
        Ok(())
    }

    /// Checks every value, the volume weight included (as in space).
    pub fn validate(&self) -> Result<()> {
        self.validate_in::<crate::math::dim::Space>()
    }
}

impl Default for SimulateOptions {
    fn default() -> Self {
        SimulateOptions {
            weights: Weights::default(),
            tets: Self::DEFAULT_TETS,
            stepper: StepperKind::default(),
            step: Self::DEFAULT_STEP,
            momentum: Self::DEFAULT_MOMENTUM,
            max_iters: Self::DEFAULT_MAX_ITERS,
            tol: Self::DEFAULT_TOL,
            align: false,
            frames: Self::DEFAULT_FRAMES,
            spacing: FrameSpacing::default(),
            log_every: 1,
            end: End::default(),
            turns: 0,
            chase: None,
        }
    }
}
