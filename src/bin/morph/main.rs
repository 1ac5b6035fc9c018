//! `morph`: the command-line face of shapemorph. It parses arguments and calls the library;
//! everything it does is available from Rust too. One file per command under `commands/`; the
//! grammar in `args.rs`, run files in `runfile.rs`, printing in `print.rs`.
//!
//! Exit status: 0 done, 1 failure, 2 bad input or options, 3 a run that diverged or whose
//! stepper gave up (its files are written).

// The `///` comments of the argument structs are clap's `--help` text, where `<name>` and
// `[default: …]` are literal, not HTML or links.
#![allow(rustdoc::invalid_html_tags, rustdoc::broken_intra_doc_links)]

mod args;
mod commands;
mod fields;
mod input;
mod print;
mod progress;
mod runfile;

use std::process::ExitCode;

use commands::Outcome;

fn main() -> ExitCode {
    let (cli, flags) = match args::parse() {
        Ok(parsed) => parsed,
        Err(e) => return print::fail(&e),
    };
    let status = match commands::process(cli, &flags) {
        Ok(Outcome::Done) => ExitCode::SUCCESS,
        Ok(Outcome::Failed(message)) => {
            print::complain(format_args!("morph: {}", fields::render(&message)));
            ExitCode::from(3)
        }
        Err(e) => print::fail(&e),
    };
    print::after_stdout(status)
}
