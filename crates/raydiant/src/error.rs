//! The library's errors. Each names what was wrong and where. Every kind but
//! [`Error::Internal`] is caused by the input (a file, an option, an output path): the command
//! line exits with 2 for those and with 1 for an internal failure (`docs/errors.md`).

use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Where something in a scene was given: a file and a place in it. Every thing a front end adds
/// to a [`crate::scene::SceneBuilder`] carries one, so an error about it names the file (the one
/// it was written in, where files include others) and the place.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct Location {
    /// The file; `None` for a scene built in code.
    pub file: Option<Arc<Path>>,
    /// Line, from 1; 0 for the file as a whole.
    pub line: u32,
    /// Column, from 1, in characters.
    pub column: u32,
    /// In a JSON file (glTF), the element's JSON pointer (RFC 6901: `/meshes/0/primitives/1`),
    /// where a line and column would say less.
    pub pointer: Option<Arc<str>>,
}

impl Location {
    /// Line `line`, column `column` of `file`.
    pub fn new(file: &Arc<Path>, line: u32, column: u32) -> Location {
        Location {
            file: Some(file.clone()),
            line,
            column,
            pointer: None,
        }
    }

    /// The element at JSON pointer `pointer` of `file` (a glTF file's `/materials/2`).
    pub fn pointer(file: &Arc<Path>, pointer: impl Into<Arc<str>>) -> Location {
        Location {
            file: Some(file.clone()),
            line: 0,
            column: 0,
            pointer: Some(pointer.into()),
        }
    }

    /// A file as a whole.
    pub fn file(path: &Path) -> Location {
        Location {
            file: Some(Arc::from(path)),
            line: 0,
            column: 0,
            pointer: None,
        }
    }

    /// A thing made by a program, in no file.
    pub fn in_code() -> Location {
        Location {
            file: None,
            line: 0,
            column: 0,
            pointer: None,
        }
    }

    /// An [`Error::Scene`] here.
    pub fn error(&self, message: impl Into<String>) -> Error {
        Error::Scene {
            at: self.clone(),
            message: message.into(),
        }
    }
}

impl std::fmt::Display for Location {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        match &self.file {
            None => write!(f, "scene built in code"),
            Some(p) if self.pointer.is_some() => {
                write!(
                    f,
                    "{}#{}",
                    p.display(),
                    self.pointer.as_deref().unwrap_or("")
                )
            }
            Some(p) if self.line == 0 => write!(f, "{}", p.display()),
            Some(p) => write!(f, "{}:{}:{}", p.display(), self.line, self.column),
        }
    }
}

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
    /// A scene is malformed or describes something impossible: the message names the value, the
    /// location the place (file, line and column) it was given.
    #[error("{at}: {message}")]
    Scene {
        /// Where the bad value is.
        at: Location,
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
