//! Progress bars (indicatif) on stderr: a spinner for a simulation's iterations and a bar for a
//! sweep's runs, hidden with `--quiet` or `--json` and whenever stderr is not a terminal.

use indicatif::{ProgressBar, ProgressStyle};

use crate::print::Voice;

/// A progress bar of `len` steps, hidden unless stderr is a terminal and the user wants it.
fn bar(voice: Voice, len: u64, template: &str) -> ProgressBar {
    let bar = if voice.quiet || voice.json {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(len)
    };
    bar.set_style(
        ProgressStyle::with_template(template).unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar
}

/// A progress bar for a simulation of at most `len` iterations.
pub fn simulation_bar(voice: Voice, len: usize) -> ProgressBar {
    bar(
        voice,
        len as u64,
        "{spinner} simulate {pos}/{len} it  {msg}  [{elapsed}]",
    )
}

/// Shows an iterate on the bar (every 64th, to keep drawing cheap).
pub fn show_iterate(bar: &ProgressBar, iteration: usize, total: f64, procrustes: f64) {
    if iteration.is_multiple_of(64) {
        bar.set_position(iteration as u64);
        bar.set_message(format!("E {total:.3e}  d {procrustes:.3e}"));
    }
}

/// A progress bar for a sweep of `runs` runs.
pub fn sweep_bar(voice: Voice, runs: u64) -> ProgressBar {
    bar(
        voice,
        runs,
        "{bar:30} sweep {pos}/{len} runs  [{elapsed} < {eta}]",
    )
}
