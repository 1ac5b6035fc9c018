//! Issue 11: the CLI and library under hostile input and hostile folders. One module per concern:
//! each drives `morph`, or the library's readers and writers,
//! with what a careless or malicious user, file or folder can give it, and checks the exit
//! status, the message and what is left on disk.

mod cli;
mod fuzz;
mod input;
mod output;
mod verdicts;
