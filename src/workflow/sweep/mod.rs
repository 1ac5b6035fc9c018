//! Parameter sweeps of the 2D simulator: run a grid of step sizes, steppers, momenta and term
//! weights on one pair, in parallel, and tabulate and picture how each run went.
//!
//! Users of the simulator spend their time choosing the step and the weights; a sweep shows
//! many choices side by side. The pieces, in the order data flows:
//!
//! * `values` — what a flag's list means: `0.02,0.05,0.1`, `a:b:N` (N values evenly from
//!   a to b inclusive), `a:b:logN` (geometric, a, b > 0), each checked against its
//!   parameter's domain; values print back in a canonical form ([`canonical`]).
//! * `grid` — the cartesian product of the lists ([`Grid`]), numbered 0..R−1 with the
//!   stepper changing slowest and `w-centroid` fastest, every run a
//!   [`SimulateOptions`](crate::method::simulate::options::SimulateOptions) sharing max-iters, tol, align,
//!   frames and spacing; and [`Shard`] I/N (1-based), the runs r with r mod N = I − 1.
//! * `run` — the runs in parallel (one per core, each sequential inside), each reduced to
//!   its [`RunRow`] as soon as it ends, collected in run order: results do not depend on the
//!   thread count. A row's figures are those of `morph simulate` with the same options (the
//!   smallest area ratio and the flip counts over every iterate, the crossings over the kept
//!   frames).
//! * `files` — `sweep.json` ([`SweepFile`]: the grid, the shard, the pair, the rows with
//!   each run's final vertices — enough to redo every other file), `sweep.csv` and `sweep.md`
//!   (best first: converged without a flipped triangle in any iterate or a self-crossing
//!   outline, then Procrustes distance, then iterations, then run number; never wall time),
//!   and [`merge`] for shards.
//! * `picture` — `sweep.png`, a grid of final frames in one viewport, cells marked by
//!   outcome.
//!
//! [`write_sweep`] writes the four files into a claimed folder ([`crate::write::outdir`]); a merge writes them from the
//! shards' files, so merged output equals unsharded output apart from wall times.
//!
//! ```
//! use shapemorph::input::builtin;
//! use shapemorph::workflow::sweep::{Axes, Grid, Param, Shard, Shared, run_grid};
//!
//! let pair = builtin::example("bar-bend-90").expect("a built-in pair");
//! let axes = Axes {
//!     step: Param::Step.parse("0.02,0.05")?,
//!     w_area: Param::WArea.parse("0:10:3")?, // 0, 5, 10
//!     ..Axes::default()
//! };
//! let grid = Grid::new(axes, Shared { max_iters: 100, ..Shared::default() })?;
//! let rows = run_grid(&pair, &grid, Shard::WHOLE, 2, &|_done, _total| {})?;
//! assert_eq!(rows.len(), 6);
//! assert_eq!((rows[4].params.step, rows[4].params.weights.area), (0.05, 5.0));
//! # Ok::<(), shapemorph::Error>(())
//! ```

pub(crate) mod files;
pub(crate) mod grid;
pub(crate) mod picture;
pub(crate) mod run;
pub(crate) mod values;

use std::fs;
use std::path::{Path, PathBuf};

pub use files::{CSV_COLUMNS, SweepFile, csv, markdown, merge};
pub use grid::{Axes, Grid, Params, Shard, Shared};
pub use picture::{DEFAULT_CELL, picture_cells, sweep_picture};
pub use run::{FinalEnergy, RunRow, run_grid, run_one, worker_count};
pub use values::{Param, canonical, parse_steppers};

use crate::error::{Error, Result};
use crate::render::plane::Style;
use crate::write::outdir::OutDir;
use crate::write::output::{write_atomic, write_png};

/// The files [`write_sweep`] writes into its folder, in order.
pub const FILES: [&str; 4] = ["sweep.json", "sweep.csv", "sweep.md", "sweep.png"];

/// Writes `sweep.json`, `sweep.csv`, `sweep.md` and `sweep.png` (cells of `file.cell`) into
/// `dir`, claiming it ([`OutDir`]: the folder ends holding exactly these files of the
/// tool's); returns the paths written.
pub fn write_sweep(dir: &Path, file: &SweepFile) -> Result<Vec<PathBuf>> {
    let out = OutDir::claim(dir)?;
    let files: Vec<PathBuf> = write_sweep_into(out.staging(), file)?
        .iter()
        .map(|p| out.final_path(p))
        .collect();
    out.commit(&FILES)?;
    Ok(files)
}

/// The files of [`write_sweep`] written straight into `dir` (a claimed folder's staging),
/// creating it; returns the paths under `dir`.
pub fn write_sweep_into(dir: &Path, file: &SweepFile) -> Result<Vec<PathBuf>> {
    let cell = (file.cell[0], file.cell[1]);
    let path = |name: &str| dir.join(name);
    // Draw first: a bad cell size must fail before anything is written.
    let picture = sweep_picture(file, cell, &Style::default())
        .map_err(|reason| Error::option("size", reason))?;
    fs::create_dir_all(dir).map_err(|source| Error::Io {
        path: dir.to_owned(),
        source,
    })?;
    write_atomic(&path(FILES[0]), file.to_json().as_bytes())?;
    write_atomic(&path(FILES[1]), csv(file).as_bytes())?;
    write_atomic(&path(FILES[2]), markdown(file).as_bytes())?;
    write_png(&path(FILES[3]), &picture)?;
    Ok(FILES.iter().map(|n| path(n)).collect())
}
