//! The library's errors. Each names what was wrong and where.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read or written.
    #[error("{}: {error}", path.display())]
    Io {
        path: PathBuf,
        error: std::io::Error,
    },
    /// A scene file is malformed or describes something impossible.
    #[error("{}:{line}:{column}: {message}", file.display())]
    Scene {
        file: PathBuf,
        line: usize,
        column: usize,
        message: String,
    },
    /// A mesh file is malformed, truncated or of an unknown kind.
    #[error("{}: {message}", path.display())]
    Mesh { path: PathBuf, message: String },
    /// A render or output option is out of range.
    #[error("{0}")]
    Options(String),
    /// An image could not be encoded.
    #[error("{}: {message}", path.display())]
    Image { path: PathBuf, message: String },
}

impl Error {
    /// True for errors caused by the input (scene, options, paths), as opposed to internal failures.
    pub fn is_input_error(&self) -> bool {
        !matches!(self, Error::Image { .. })
    }
}
