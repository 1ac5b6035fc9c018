//! Issue 11: the CLI and library under hostile input and hostile folders. One test binary,
//! one module per concern under `tests/hostile/`.

mod common;

#[path = "hostile/fuzz.rs"]
mod fuzz;
#[path = "hostile/input.rs"]
mod input;
