//! # shapemorph
//!
//! Morph one shape into another and show the result, in the plane and in space.
//!
//! A morph takes a source shape P and a target shape Q with the same vertices and a shared
//! triangulation (a [`Pair`]; [`Pair3`] for two poses of a triangle mesh in space) and produces
//! a [`Trajectory`] of frames from P to Q, which [`output`](mod@crate::write::output) renders to PNG frames, a looping GIF
//! and strips.
//!
//! Two families of methods:
//!
//! * [`interpolate`](mod@crate::method::interpolate) (report §1; Alexa et al. 2000, Kaji et al. 2012): per-triangle affine maps
//!   blended linearly, by polar decomposition or exponentially, solved globally per frame with
//!   one sparse factorisation per run;
//! * [`simulate()`](crate::method::simulate::simulate) (report §2.2; Müller et al. 2005): gradient descent on an energy made of a
//!   shape-matching term plus edge-length, signed-area and centroid-distance terms
//!   ([`energy`](mod@crate::method::energy)). The shape term alone stalls before the target; with the constraint terms the
//!   state reaches Q's shape ([`demo`](mod@crate::workflow::demo) reproduces the report's figure 1). [`align`](mod@crate::mesh::align) is the
//!   optional rigid pre-pass, and [`sweep`](mod@crate::workflow::sweep) runs grids of step sizes and weights in parallel.
//!
//! In space, faces become tetrahedra with ghost vertices ([`tetrise`](mod@crate::mesh::tetrise), Kaji 2016), the maps are
//! 3×3 ([`map3`](mod@crate::math::map3)), and [`interpolate3`](mod@crate::method::interpolate3), [`simulate3`](mod@crate::method::simulate3) (with a signed-volume term, [`energy3`](mod@crate::method::energy3))
//! and the shaded renderer [`render3`](mod@crate::render::space) take the place of their 2D counterparts. What does not
//! depend on the dimension is written once over [`Point`]: pairs, trajectories, steppers,
//! frame selection and the output writer.
//!
//! Real shapes become pairs in [`prepare`](mod@crate::input::prepare): whole SVG files are read into parts with holes
//! ([`svg`](mod@crate::input::svg)), their outlines sampled jointly with corners kept and put in correspondence
//! ([`sample`](mod@crate::input::sample), [`correspond`](mod@crate::input::correspond)), and each matched part given one compatible mesh with interior
//! Steiner vertices, valid in both shapes for every valid input ([`mesh`](mod@crate::input::meshing)); OBJ files keep
//! their own faces and `v` lines ([`obj`](mod@crate::input::obj)).
//!
//! Data flows one way: input → validated [`Pair`] → method → [`Trajectory`] → renderer
//! ([`render`](mod@crate::render::plane), [`render3`](mod@crate::render::space), [`animation`](mod@crate::render::animation)) and writers ([`output`](mod@crate::write::output)).
//!
//! ```
//! use shapemorph::input::builtin;
//! use shapemorph::method::simulate::{SimulateOptions, simulate};
//!
//! let pair = builtin::example("bar-bend-90").expect("a built-in pair");
//! let run = simulate(&pair, &SimulateOptions::default(), |_| {})?;
//! let summary = &run.trajectory.summary;
//! assert!(summary.converged && summary.procrustes < 1e-3);
//! assert!(summary.min_area_ratio > 0.0); // no triangle flipped in any frame
//!
//! // The same in space: a tube bent by 90°, interpolated with exp.
//! use shapemorph::method::interpolate::Interp;
//! use shapemorph::method::interpolate3::{InterpolateOptions3, interpolate3};
//!
//! let tube = shapemorph::input::builtin3::example3("tube-bend-90").expect("a built-in mesh pair");
//! let options = InterpolateOptions3 { interp: Interp::Exp, ..InterpolateOptions3::default() };
//! let run = interpolate3(&tube, &options)?;
//! assert!(run.trajectory.summary.min_area_ratio > 0.0); // no tetrahedron inverted
//! # Ok::<(), shapemorph::Error>(())
//! ```
//!
//! The command-line tool `morph` (`src/bin/morph/`, behind the default `cli` feature) only
//! parses arguments, reads run files and calls this library.

// Lints shared by every target are in Cargo.toml's [lints] table.
#![deny(unsafe_code)]

pub mod error;
pub mod input;
pub mod math;
pub mod mesh;
pub mod method;
pub mod record;
pub mod render;
pub mod workflow;
pub mod write;

pub use error::{Error, Result};
pub use math::point::Point;
pub use mesh::pair::{Pair, Pair3, PairError, Triangle};
pub use method::energy::{Energy, Terms, Weights};
pub use method::simulate::{Run, SimulateOptions, Simulation, Stop, simulate};
pub use method::stepper::StepperKind;
pub use record::frames::FrameSpacing;
pub use record::trajectory::{Frame, Summary, Trajectory, Trajectory3};
pub use render::plane::{Style, Viewport};
pub use render::scene::{RenderOptions, Scene};
pub use write::output::write_run;
