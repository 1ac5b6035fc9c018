//! The write layer: the run folder (claimed, staged, committed) and the files of a run.

pub mod formats;
pub mod outdir;
pub mod output;
