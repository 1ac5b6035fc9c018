//! What `morph` prints: the human lines and JSON summaries of a command ([`Voice`]), stdout that
//! never panics ([`emit`], and the closed-pipe handling of [`after_stdout`]), stderr
//! ([`complain`]), the flip warnings of a run, and errors with their exit status ([`fail`]).
//!
//! The library's messages about options go through [`crate::fields::render`], which spells the
//! option field names the library uses (`` `step` ``) as the flags they are here (`--step`).

use std::process::ExitCode;

use shapemorph::{Error, PairError, Summary};

use crate::fields;

/// What a command prints besides errors: the human lines, JSON, or nothing.
#[derive(Clone, Copy)]
pub struct Voice {
    /// `--quiet`: nothing but errors.
    pub quiet: bool,
    /// `--json`: stdout holds JSON only.
    pub json: bool,
}

impl Voice {
    /// Prints a human line unless `--quiet` or `--json`.
    pub fn say(&self, line: impl std::fmt::Display) {
        if !self.quiet && !self.json {
            emit(format_args!("{line}"));
        }
    }

    /// Prints a warning on stderr unless `--quiet` (with `--json` too: stdout stays JSON).
    pub fn warn(&self, line: impl std::fmt::Display) {
        if !self.quiet {
            complain(format_args!("morph: warning: {line}"));
        }
    }

    /// Prints `value` as JSON when `--json` was given.
    pub fn report(&self, value: &impl serde::Serialize) -> anyhow::Result<()> {
        if self.json {
            emit(format_args!("{}", serde_json::to_string_pretty(value)?));
        }
        Ok(())
    }
}

/// The first failure to write to stdout, if any: after it nothing more is printed, and
/// `main` ends quietly (a closed pipe, as `morph examples | head -1` makes) or with exit 1.
pub static STDOUT_FAILURE: std::sync::OnceLock<std::io::Error> = std::sync::OnceLock::new();

/// Writes one line to stdout without ever panicking (`println!` panics on a closed pipe or a
/// full disk); the first failure is kept in [`STDOUT_FAILURE`] and silences what follows.
pub fn emit(line: std::fmt::Arguments) {
    use std::io::Write;
    if STDOUT_FAILURE.get().is_some() {
        return;
    }
    let mut out = std::io::stdout().lock();
    if let Err(e) = writeln!(out, "{line}").and_then(|()| out.flush()) {
        let _ = STDOUT_FAILURE.set(e);
    }
}

/// Writes one line to stderr, ignoring failure (there is nowhere left to report it).
pub fn complain(line: std::fmt::Arguments) {
    use std::io::Write;
    let _ = writeln!(std::io::stderr().lock(), "{line}");
}

/// A method's flips for `compare`'s line: "no flips", or how many states flipped (and at most
/// how many elements), and the frames whose outline crosses itself.
pub fn flip_note(summary: &Summary, simulated: bool) -> String {
    let f = &summary.flips;
    let states = if simulated { "iterates" } else { "frames" };
    let mut note = if f.any() {
        format!(
            "flips in {} {states} (at most {})",
            f.frames, f.most_elements
        )
    } else {
        "no flips".to_owned()
    };
    if let Some(c) = summary.crossing_frames.filter(|&c| c > 0) {
        note += &format!(", outline crosses itself in {c} frames");
    }
    note
}

/// What to say when elements of a run inverted in some iterate or frame, or a kept frame's
/// outline crossed itself (`None` for a clean run): how many at worst, in how many states, the
/// worst ratio and where, and what to try. `kept` is the number of frames written; `interp` the
/// interpolation function used, if any.
pub fn flip_warning(
    summary: &Summary,
    command: &str,
    dim: usize,
    kept: usize,
    interp: Option<&str>,
) -> Option<String> {
    let flips = &summary.flips;
    let crossings = summary.crossing_frames.unwrap_or(0);
    // A diverged run has its own message (and exit status): flips are the least of it.
    if (!flips.any() && crossings == 0) || summary.stop == "diverged" {
        return None;
    }
    let simulated = command == "simulate";
    let (elements, size) = if dim == 3 {
        ("tetrahedra", "volume")
    } else {
        ("triangles", "area")
    };
    let mut what = Vec::new();
    if flips.any() {
        let (states, total, at) = if simulated {
            ("iterates", summary.iterations + 1, "iteration")
        } else {
            ("frames", summary.iterations, "frame")
        };
        what.push(format!(
            "up to {} {elements} inverted, in {} of {total} {states} (smallest {size} ratio {:.3} at {at} {})",
            flips.most_elements, flips.frames, flips.worst_ratio, flips.worst_at
        ));
    }
    if crossings > 0 {
        what.push(format!(
            "the outline crosses itself in {crossings} of {kept} frames"
        ));
    }
    let hint = match (simulated, interp, dim) {
        (true, _, 3) => "a smaller --step or a larger --w-volume",
        (true, _, _) => "a smaller --step or a larger --w-area",
        (false, Some("linear"), _) => {
            "--interp polar or exp instead of linear, --turns, or a finer mesh"
        }
        (false, _, _) => "--interp exp, --turns, or a finer mesh",
    };
    Some(format!("{}.\n  To avoid it, try {hint}.", what.join("; ")))
}

/// A library error as morph says it: option fields as flags ([`fields::render`]) in every
/// message the library writes about options (an option's own error, a pair the chosen method
/// cannot follow, the sampler's complaint about an SVG file). Messages that quote a data file's
/// own words are kept as they are: serde's "missing field `frames`" about a JSON file is about
/// the file's field, not the option.
fn said(error: &Error) -> String {
    /// A JSON or TOML file, whose messages may quote its fields in backticks.
    fn is_data_file(path: &std::path::Path) -> bool {
        path.extension()
            .is_some_and(|x| x.eq_ignore_ascii_case("json") || x.eq_ignore_ascii_case("toml"))
    }
    let parsed = |defect: &PairError| matches!(defect, PairError::Json(_));
    match error {
        Error::Option { option, reason } => format!(
            "invalid option {}: {}",
            fields::flag_or_field(option),
            fields::render(reason)
        ),
        Error::Input { path, defect } if !parsed(defect) => {
            format!(
                "{}: {}",
                path.display(),
                fields::render(&defect.to_string())
            )
        }
        Error::Pair { name, defect } if !parsed(defect) => {
            format!("pair '{name}': {}", fields::render(&defect.to_string()))
        }
        Error::BadFile { path, message } if !is_data_file(path) => {
            format!("{}: {}", path.display(), fields::render(message))
        }
        other => other.to_string(),
    }
}

/// The error's message with each cause in its chain appended once: a cause whose text the
/// message already holds (an I/O error's "path: cause") is not repeated. Option fields in an
/// option's message are said as flags ([`fields::render`]).
pub fn message(e: &anyhow::Error) -> String {
    // An option error names the option's field: say it as the flag (conventions: the library
    // knows no flags).
    let mut text = match e.downcast_ref::<Error>() {
        Some(error) => said(error),
        None => e.to_string(),
    };
    for cause in e.chain().skip(1) {
        let cause = cause.to_string();
        if !text.contains(&cause) {
            text.push_str(": ");
            text.push_str(&cause);
        }
    }
    text
}

/// Prints an error and chooses the exit status: 2 for bad input, 1 otherwise.
pub fn fail(e: &anyhow::Error) -> ExitCode {
    complain(format_args!("morph: {}", message(e)));
    let bad_input = e.downcast_ref::<Error>().is_some_and(Error::is_bad_input);
    ExitCode::from(if bad_input { 2 } else { 1 })
}

/// The exit status once the command is done: a stdout that failed turns success into exit 1,
/// except a closed pipe, which ends quietly as other Unix tools do.
pub fn after_stdout(status: ExitCode) -> ExitCode {
    match STDOUT_FAILURE.get() {
        Some(e) if e.kind() == std::io::ErrorKind::BrokenPipe => status,
        Some(e) if status == ExitCode::SUCCESS => {
            complain(format_args!("morph: cannot write to standard output: {e}"));
            ExitCode::FAILURE
        }
        _ => status,
    }
}
