//! The library's error type.
//!
//! Every failure a user can cause is an [`Error::Input`], [`Error::BadFile`], [`Error::Pair`]
//! or [`Error::Option`] ([`Error::is_bad_input`]; the CLI exits with status 2 for them). A
//! diverged simulation is not an error of the library (its partial result is still worth
//! writing); see [`crate::method::simulate::Stop::Diverged`].
//!
//! # Options are named by their fields
//!
//! The library knows no command line. A message about an option names it as the field of the
//! option struct that holds it, as written in Rust: [`Error::Option`]'s `option` is that field
//! (`"step"`, `"max_iters"`, `"frames"`, `"size"`; a nested one with a dot, `"weights.area"`),
//! and any other option a reason or a hint mentions is that field in backticks ("try a smaller
//! `` `step` ``, or `` `stepper` `` adaptive"). A front end says them in its own terms: the
//! `morph` binary turns each into the flag that sets it (`--step`, `--max-iters`, `--w-area`).

use std::path::PathBuf;

use crate::mesh::pair::PairError;

/// What can go wrong in shapemorph.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// An input file is unreadable or describes an invalid pair.
    #[error("{}: {defect}", path.display())]
    Input {
        /// The file that holds the defect.
        path: PathBuf,
        /// What is wrong with it.
        defect: PairError,
    },
    /// An input file (an outline, SVG or OBJ file) is unusable.
    #[error("{}: {message}", path.display())]
    BadFile {
        /// The file at fault.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
    /// A pair given in memory (a built-in example, a library caller's data) is invalid.
    #[error("pair '{name}': {defect}")]
    Pair {
        /// The pair's name, or `<unnamed>`.
        name: String,
        /// What is wrong with it.
        defect: PairError,
    },
    /// An option has a value that cannot work (a negative weight, zero frames, ...).
    #[error("invalid option `{option}`: {reason}")]
    Option {
        /// The option's field name, e.g. `step`, `max_iters` or `weights.area` (see the module
        /// documentation: options are named by their fields, never by a command line's flags).
        option: &'static str,
        /// Why the value is refused; other options it mentions are field names in backticks.
        reason: String,
    },
    /// Reading or writing a file failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or folder involved.
        path: PathBuf,
        /// The underlying failure.
        source: std::io::Error,
    },
    /// A numerical step failed that valid input should never make fail (worth reporting).
    #[error("numerical failure: {0}")]
    Numerical(String),
    /// Encoding an image or animation failed.
    #[error("{}: {message}", path.display())]
    Encode {
        /// The file being written.
        path: PathBuf,
        /// The encoder's message.
        message: String,
    },
}

impl Error {
    /// True for errors caused by the user's input or options (CLI exit status 2).
    pub fn is_bad_input(&self) -> bool {
        matches!(
            self,
            Error::Input { .. } | Error::BadFile { .. } | Error::Pair { .. } | Error::Option { .. }
        )
    }

    /// Shorthand for an [`Error::Option`] about the option field `option` (e.g. `"step"`).
    pub fn option(option: &'static str, reason: impl Into<String>) -> Self {
        Error::Option {
            option,
            reason: reason.into(),
        }
    }
}

/// The library's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
