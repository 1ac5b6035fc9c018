//! Issue 11: the CLI and library under hostile input and hostile folders. One test binary, one
//! module per concern under `tests/hostile/` (a crate root's `mod x;` would look for
//! `tests/x.rs`, hence the paths): each drives `morph`, or the library's readers and writers,
//! with what a careless or malicious user, file or folder can give it, and checks the exit
//! status, the message and what is left on disk.

mod common;

#[path = "hostile/cli.rs"]
mod cli;
#[path = "hostile/fuzz.rs"]
mod fuzz;
#[path = "hostile/input.rs"]
mod input;
#[path = "hostile/output.rs"]
mod output;
#[path = "hostile/verdicts.rs"]
mod verdicts;
