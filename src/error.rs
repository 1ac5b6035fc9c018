//! The library's error type.
//!
//! Every failure a user can cause is an [`Error::Input`] or [`Error::Option`]: the CLI maps both
//! to exit status 2. A diverged simulation is not an error of the library (its partial result is
//! still worth writing); see [`crate::method::simulate::Stop::Diverged`].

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
    #[error("invalid option {option}: {reason}")]
    Option {
        /// The option's name as the CLI spells it, e.g. `--step`.
        option: &'static str,
        /// Why the value is refused.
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

    /// Shorthand for an [`Error::Option`].
    pub fn option(option: &'static str, reason: impl Into<String>) -> Self {
        Error::Option {
            option,
            reason: reason.into(),
        }
    }
}

/// The library's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
