//! Issue 11's hostile-input and hostile-folder tests, in one binary: each module drives
//! `morph` (or the library's readers and writers) with what a careless or malicious user, file
//! or folder can give it, and checks the exit status, the message and what is left on disk.

mod common;

#[path = "hostile/cli.rs"]
mod cli;
