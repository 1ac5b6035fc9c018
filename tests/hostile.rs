//! Issue 11: the CLI under hostile input and hostile folders. One binary, one module per
//! concern.

mod common;

#[path = "hostile/output.rs"]
mod output;
