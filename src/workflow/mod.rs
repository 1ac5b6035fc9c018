//! The workflow layer: the multi-run jobs the command line offers — compare, demo, sweep.

pub mod blend;
pub mod compare;
pub mod demo;
pub mod sweep;
