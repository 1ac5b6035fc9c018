//! # shapemorph
//!
//! Morph one shape into another and show the result, in the plane and in space.
//!
//! A morph takes a source shape P and a target shape Q with the same vertices and a shared
//! triangulation (a [`Pair`]) and produces a [`Trajectory`] of frames from P to Q, which the
//! writers render to PNG frames, a looping GIF and strips. Two families of methods, each one
//! function for both dimensions:
//!
//! * [`interpolate`] (Alexa et al. 2000, Kaji et al. 2012; docs/conventions.md §2): per-element
//!   affine maps blended linearly, by polar decomposition or exponentially, solved globally per
//!   frame with one sparse factorisation per run;
//! * [`simulate`] (Müller et al. 2005; docs/conventions.md §4): descent on an energy made of a
//!   shape-matching term plus edge-length, area, volume (in space) and centroid-distance terms.
//!   The shape term alone stalls before the target; with the constraint terms the state reaches
//!   Q's shape. [`Simulation`] is the stepping API.
//!
//! The dimension is a type: [`Plane`] or [`Space`], both implementing [`Dim`]. In space, faces
//! become tetrahedra with ghost vertices (Kaji 2016) and the maps are 3×3; the calls are the
//! same, and the dimension follows from the pair's point type (`DVec2` or `DVec3`).
//!
//! Data flows one way: input ([`input`]: pair files, outlines, SVG, OBJ, built-in examples) →
//! validated [`Pair`] → method → [`Trajectory`] → renderer ([`render`]) and writers
//! ([`write`](mod@write)); [`workflow`] holds the multi-run jobs (compare, demo, sweep). The layers and
//! where each kind of change goes are described in docs/ARCHITECTURE.md.
//!
//! ```
//! use shapemorph::input::builtin;
//! use shapemorph::{Interp, InterpolateOptions, SimulateOptions, interpolate, simulate};
//!
//! let pair = builtin::example("bar-bend-90").expect("a built-in pair");
//! let run = simulate(&pair, &SimulateOptions::default(), |_| {})?;
//! let summary = &run.trajectory.summary;
//! assert!(summary.converged && summary.procrustes < 1e-3);
//! assert!(summary.min_area_ratio > 0.0); // no triangle flipped in any frame
//!
//! // The same in space: a tube bent by 90°, interpolated with exp.
//! let tube = builtin::space_example("tube-bend-90").expect("a built-in mesh pair");
//! let options = InterpolateOptions { interp: Interp::Exp, ..InterpolateOptions::default() };
//! let run = interpolate(&tube, &options)?;
//! assert!(run.trajectory.summary.min_area_ratio > 0.0); // no tetrahedron inverted
//! # Ok::<(), shapemorph::Error>(())
//! ```
//!
//! The command-line tool `morph` (`src/bin/morph/`, behind the default `cli` feature) only
//! parses arguments, calls this library and prints.

#![deny(unsafe_code)]

pub(crate) mod error;
pub mod input;
pub mod math;
pub mod mesh;
pub mod method;
pub mod record;
pub mod render;
pub mod workflow;
pub mod write;

pub use error::{Error, Result};
pub use math::dim::{Dim, Plane, RigidMotion, Space, Tet, Triangle};
pub use math::point::Point;
pub use mesh::boundary::{Boundary, BoundaryPart};
pub use mesh::colour::Colour;
pub use mesh::pair::{AnyPair, Pair, Pair3, PairError};
pub use mesh::tetrise::TetMode;
pub use method::energy::{Energy, TERMS, TermInfo, Weights};
pub use method::interpolate::{
    Constraint, Ease, ErrorKind, Interp, InterpolateOptions, InterpolationRun, Interpolator,
    TimeRange, interpolate,
};
pub use method::simulate::{Iterate, Run, SimulateOptions, Simulation, Stop, simulate};
pub use method::stepper::StepperKind;
pub use record::frames::FrameSpacing;
pub use record::log::LogRow;
pub use record::terms::Terms;
pub use record::trajectory::{Frame, Summary, Trajectory, Trajectory3};
pub use render::plane::{Style, Viewport};
pub use render::scene::{RenderDim, RenderOptions, Scene};
pub use render::space::Camera;
pub use write::formats::Formats;
pub use write::output::{ObjFrames, write_run, write_run_with};
