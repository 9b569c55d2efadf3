//! Reading input files safely, and guarding the output: an input is read up to a size limit (so
//! `/dev/zero` or a runaway file is an error, not an exhausted memory), and an output is never one
//! of the inputs, never a file the user may not write, and never a directory.

use crate::error::Error;
use std::io::Read;
use std::path::{Path, PathBuf};

/// The largest scene file raydiant reads (64 MiB): scene files describe, meshes hold the data.
pub const MAX_SCENE_BYTES: u64 = 64 << 20;

/// The largest image file (texture, environment map, EXR to compare) raydiant reads (1 GiB).
pub const MAX_IMAGE_BYTES: u64 = 1 << 30;
/// The largest model file (a `.glb`, a glTF buffer) read.
pub const MAX_MODEL_BYTES: u64 = 1 << 30;

/// Reads the whole file at `path`, failing once it passes `limit` bytes.
pub fn read_limited(path: &Path, limit: u64, what: &str) -> Result<Vec<u8>, Error> {
    let io = |error| Error::Io {
        path: path.to_path_buf(),
        error,
    };
    let file = std::fs::File::open(path).map_err(io)?;
    if file.metadata().map_err(io)?.is_dir() {
        return Err(Error::Io {
            path: path.to_path_buf(),
            error: std::io::Error::new(std::io::ErrorKind::InvalidInput, "is a directory"),
        });
    }
    let mut bytes = Vec::new();
    file.take(limit + 1).read_to_end(&mut bytes).map_err(io)?;
    if bytes.len() as u64 > limit {
        return Err(Error::Io {
            path: path.to_path_buf(),
            error: std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                format!("larger than {} MiB: not a {what}", limit >> 20),
            ),
        });
    }
    Ok(bytes)
}

/// Fails unless `path` names a regular file (a mesh is read as it streams in, so a device or a
/// directory would be read for ever or fail obscurely).
pub fn require_regular_file(path: &Path) -> Result<(), Error> {
    let meta = std::fs::metadata(path).map_err(|error| Error::Io {
        path: path.to_path_buf(),
        error,
    })?;
    if meta.is_file() {
        Ok(())
    } else {
        Err(Error::Io {
            path: path.to_path_buf(),
            error: std::io::Error::new(std::io::ErrorKind::InvalidInput, "not a regular file"),
        })
    }
}

/// Whether two paths name the same file (the same device and inode on Unix, so hard and symbolic
/// links and other spellings of a path count); false when either does not exist.
pub fn same_file(a: &Path, b: &Path) -> bool {
    let (Ok(ma), Ok(mb)) = (std::fs::metadata(a), std::fs::metadata(b)) else {
        return false;
    };
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        ma.dev() == mb.dev() && ma.ino() == mb.ino()
    }
    #[cfg(not(unix))]
    {
        let _ = (ma, mb);
        match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
            (Ok(x), Ok(y)) => x == y,
            _ => false,
        }
    }
}

/// Checks that writing an image to `path` would replace none of `inputs` (the scene file and every
/// file it reads), that an existing file there is one the current user may write (as `cp` decides:
/// by opening it for writing, which truncates nothing), and that it is not a directory.
pub fn check_output_target(path: &Path, inputs: &[PathBuf]) -> Result<(), Error> {
    let refuse = |why: String| Error::Io {
        path: path.to_path_buf(),
        error: std::io::Error::new(std::io::ErrorKind::InvalidInput, why),
    };
    if let Some(input) = inputs.iter().find(|i| same_file(path, i)) {
        return Err(refuse(format!(
            "is an input of the render ({}): refusing to overwrite it",
            input.display()
        )));
    }
    match std::fs::metadata(path) {
        Ok(m) if m.is_dir() => Err(refuse("is a directory".into())),
        Ok(_) => match std::fs::OpenOptions::new().write(true).open(path) {
            Ok(_) => Ok(()),
            Err(e) if e.kind() == std::io::ErrorKind::PermissionDenied => Err(refuse(
                "exists and is not writable: refusing to replace it".into(),
            )),
            Err(error) => Err(Error::Io {
                path: path.to_path_buf(),
                error,
            }),
        },
        Err(_) => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_are_capped_and_links_are_the_same_file() {
        let dir = std::env::temp_dir().join(format!("raydiant-files-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("a.txt");
        std::fs::write(&f, b"0123456789").unwrap();
        assert_eq!(read_limited(&f, 10, "test").unwrap().len(), 10);
        let e = read_limited(&f, 9, "test").unwrap_err().to_string();
        assert!(e.contains("larger than"), "{e}");
        assert!(read_limited(&dir, 9, "test").is_err());
        assert!(same_file(&f, &dir.join(".").join("a.txt")));
        #[cfg(unix)]
        {
            let l = dir.join("link.txt");
            std::os::unix::fs::symlink(&f, &l).unwrap();
            assert!(same_file(&f, &l));
            assert!(check_output_target(&l, std::slice::from_ref(&f)).is_err());
        }
        assert!(!same_file(&f, &dir.join("missing")));
        assert!(check_output_target(&dir.join("b.png"), std::slice::from_ref(&f)).is_ok());
        assert!(check_output_target(&dir, &[]).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
