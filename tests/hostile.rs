//! Issue 11: the CLI under hostile input, flags and folders. One binary; each helper's cases in
//! a module of `tests/hostile/`.

mod common;
#[path = "hostile/verdicts.rs"]
mod verdicts;
