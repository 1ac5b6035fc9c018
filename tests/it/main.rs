//! The integration tests, as one binary: every test module below links the crate once (ten
//! binaries each linking it took most of `cargo test`'s time on two cores).
//!
//! Modules by subject: the command line in 2D (`cli`) and 3D (`cli3d`), hostile input and
//! folders (`hostile`), real input files (`inputs`, `svg_shapes`), the methods against
//! independent computations (`simulate`, `simulate3`, `interpolate`, `interpolate3`), the
//! mesher's quality on real outlines (`mesh_quality`), 3D pictures (`render3`), run files
//! (`runfile`), sweeps (`sweep`), the vector outputs (`vector`), per-part colours through every
//! output (`colours`) and the HTML viewer in a real browser (`browser`). `common` holds the
//! shared helpers and the independent reference computations.

mod common;

/// The library's mesher under the path the shared test kit (`src/input/meshing/testkit.rs`)
/// expects, `crate::input::meshing`.
mod input {
    pub mod meshing {
        pub use shapemorph::input::meshing::*;
    }
}

mod blend;
mod browser;
mod cli;
mod cli3d;
mod colours;
mod ease;
mod hostile;
mod inputs;
mod interpolate;
mod interpolate3;
mod layers;
mod mesh_quality;
mod nshapes;
mod render3;
mod runfile;
mod simulate;
mod simulate3;
mod simulate_keys;
mod svg_paint;
mod svg_shapes;
mod sweep;
mod topology;
mod vector;
