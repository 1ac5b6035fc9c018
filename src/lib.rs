//! # shapemorph
//!
//! Morph one shape into another and show the result, in the plane and in space.
//!
//! A morph takes a source shape P and a target shape Q with the same vertices and a shared
//! triangulation (a [`Pair`]; [`Pair3`] for two poses of a triangle mesh in space) and produces
//! a [`Trajectory`] of frames from P to Q, which [`output`] renders to PNG frames, a looping GIF
//! and strips.
//!
//! Two families of methods:
//!
//! * [`interpolate`] (report §1; Alexa et al. 2000, Kaji et al. 2012): per-triangle affine maps
//!   blended linearly, by polar decomposition or exponentially, solved globally per frame with
//!   one sparse factorisation per run;
//! * [`simulate()`] (report §2.2; Müller et al. 2005): gradient descent on an energy made of a
//!   shape-matching term plus edge-length, signed-area and centroid-distance terms
//!   ([`energy`]). The shape term alone stalls before the target; with the constraint terms the
//!   state reaches Q's shape ([`demo`] reproduces the report's figure 1). [`align`] is the
//!   optional rigid pre-pass, and [`sweep`] runs grids of step sizes and weights in parallel.
//!
//! In space, faces become tetrahedra with ghost vertices ([`tetrise`], Kaji 2016), the maps are
//! 3×3 ([`map3`]), and [`interpolate3`], [`simulate3`] (with a signed-volume term, [`energy3`])
//! and the shaded renderer [`render3`] take the place of their 2D counterparts. What does not
//! depend on the dimension is written once over [`Point`]: pairs, trajectories, steppers,
//! frame selection and the output writer.
//!
//! Real shapes become pairs in [`prepare`]: whole SVG files are read into parts with holes
//! ([`svg`]), their outlines sampled jointly with corners kept and put in correspondence
//! ([`sample`], [`correspond`]), and each matched part given one compatible mesh with interior
//! Steiner vertices, valid in both shapes for every valid input ([`mesh`]); OBJ files keep
//! their own faces and `v` lines ([`obj`]).
//!
//! Data flows one way: input → validated [`Pair`] → method → [`Trajectory`] → renderer
//! ([`render`], [`render3`], [`animation`]) and writers ([`output`]).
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
//!
//! // The same in space: a tube bent by 90°, interpolated with exp.
//! use shapemorph::interpolate::Interp;
//! use shapemorph::interpolate3::{InterpolateOptions3, interpolate3};
//!
//! let tube = shapemorph::builtin3::example3("tube-bend-90").expect("a built-in mesh pair");
//! let options = InterpolateOptions3 { interp: Interp::Exp, ..InterpolateOptions3::default() };
//! let run = interpolate3(&tube, &options)?;
//! assert!(run.trajectory.summary.min_area_ratio > 0.0); // no tetrahedron inverted
//! # Ok::<(), shapemorph::Error>(())
//! ```
//!
//! The command-line tool `morph` (`src/main.rs`) only parses arguments and calls this library;
//! [`runfile`] gives it TOML run files.

#![warn(missing_docs)]

pub mod align;
pub mod animation;
pub mod builtin;
pub mod builtin3;
pub mod compare;
pub mod correspond;
pub mod crossing;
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
pub mod mesh;
pub mod obj;
pub mod outdir;
pub mod outline;
pub mod output;
pub mod pair;
pub mod parallel;
pub mod plot;
pub mod point;
pub mod prepare;
pub mod procrustes;
pub mod read;
pub mod render;
pub mod render3;
pub mod runfile;
pub mod sample;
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
