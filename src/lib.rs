//! # shapemorph
//!
//! Morph one 2D shape into another and show the result.
//!
//! A morph takes a source shape P and a target shape Q with the same vertices and a shared
//! triangulation (a [`Pair`]) and produces a [`Trajectory`] of frames from P to (a rigid image
//! of) Q, which [`output`] renders to PNG frames, a looping GIF and strips.
//!
//! The method here is the shape-matching simulator of the project's report (§2.2; Müller et
//! al. 2005): gradient descent on an energy made of a shape-matching term plus edge-length,
//! signed-area and centroid-distance terms ([`energy`]). The shape term alone stalls before the
//! target; with the constraint terms the state reaches Q's shape ([`demo`] reproduces the
//! report's figure 1). [`align`] is the optional rigid pre-pass.
//!
//! Data flows one way: input → validated [`Pair`] → method ([`simulate()`]) → [`Trajectory`] →
//! renderer ([`render`], [`animation`]) and writers ([`output`]).
//!
//! ```
//! use shapemorph::builtin;
//! use shapemorph::simulate::{SimulateOptions, simulate};
//!
//! let pair = builtin::example("bar-bend-90").expect("a built-in pair");
//! let run = simulate(&pair, &SimulateOptions::default(), |_| {})?;
//! let summary = &run.trajectory.summary;
//! assert!(summary.converged && summary.procrustes < 1e-3);
//! assert!(summary.min_area_ratio > 0.0); // no triangle flipped in any frame
//! # Ok::<(), shapemorph::Error>(())
//! ```
//!
//! The command-line tool `morph` (`src/main.rs`) only parses arguments and calls this library.

pub mod align;
pub mod animation;
pub mod builtin;
pub mod builtin3;
pub mod compare;
pub mod correspond;
pub mod demo;
pub mod distortion;
pub mod energy;
pub mod energy3;
pub mod error;
pub mod frames;
pub mod geometry;
pub mod interpolate;
pub mod interpolate3;
pub mod label;
pub mod map2;
pub mod map3;
pub mod obj;
pub mod outline;
pub mod output;
pub mod pair;
pub mod parallel;
pub mod plot;
pub mod point;
pub mod prepare;
pub mod procrustes;
pub mod render;
pub mod render3;
pub mod runfile;
pub mod simulate;
pub mod simulate3;
pub mod sparse;
pub mod stepper;
pub mod svg;
pub mod sweep;
pub mod tetrise;
pub mod topology;
pub mod trajectory;
pub mod triangulate;

pub use energy::{Energy, Terms, Weights};
pub use error::{Error, Result};
pub use frames::FrameSpacing;
pub use output::{RenderOptions, Scene, write_run};
pub use pair::{Pair, Pair3, PairError, Triangle};
pub use point::Point;
pub use render::{Style, Viewport};
pub use simulate::{Run, SimulateOptions, Simulation, Stop, simulate};
pub use stepper::StepperKind;
pub use trajectory::{Frame, Summary, Trajectory, Trajectory3};
