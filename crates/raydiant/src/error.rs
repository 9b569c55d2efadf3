//! The library's errors. Each names what was wrong and where. Every kind but
//! [`Error::Internal`] is caused by the input (a file, an option, an output path): the command
//! line exits with 2 for those and with 1 for an internal failure (`docs/errors.md`).

use std::path::PathBuf;

/// What went wrong, and where.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read or written (an input that is missing or unreadable, an output
    /// that cannot be written: a read-only file, a full disk).
    #[error("{}: {error}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What the operating system said.
        error: std::io::Error,
    },
    /// A scene file is malformed or describes something impossible.
    #[error("{}:{line}:{column}: {message}", file.display())]
    Scene {
        /// The scene file.
        file: PathBuf,
        /// Line of the bad value, from 1.
        line: usize,
        /// Column of the bad value, from 1 (in characters).
        column: usize,
        /// What is wrong, and the value.
        message: String,
    },
    /// A mesh file is malformed, truncated or of an unknown kind.
    #[error("{}: {message}", path.display())]
    Mesh {
        /// The mesh file.
        path: PathBuf,
        /// What is wrong, and where in the file.
        message: String,
    },
    /// A render or output option is out of range.
    #[error("{0}")]
    Options(String),
    /// An input image is malformed, truncated, empty or of an unknown kind.
    #[error("{}: {message}", path.display())]
    Image {
        /// The image file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// Something went wrong inside raydiant, not in its input (an encoder failing on a valid
    /// image, worker threads that could not be started).
    #[error("{0}")]
    Internal(String),
}

impl Error {
    /// True for errors caused by the input (scene, options, paths), as opposed to internal failures.
    pub fn is_input_error(&self) -> bool {
        !matches!(self, Error::Internal(_))
    }
}
