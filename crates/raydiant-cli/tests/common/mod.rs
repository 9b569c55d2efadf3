//! What the CLI's test files share.

use std::path::{Path, PathBuf};

/// A fresh folder for one test under the system's temporary folder, removed when the test ends
/// well (a failing test leaves it, to be looked at).
pub struct Scratch(PathBuf);

impl Scratch {
    /// `raydiant-PREFIX-PID-NAME`, emptied if a run before left it.
    pub fn new(prefix: &str, name: &str) -> Scratch {
        let d =
            std::env::temp_dir().join(format!("raydiant-{prefix}-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        Scratch(d)
    }
}

impl std::ops::Deref for Scratch {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<Path> for Scratch {
    fn as_ref(&self) -> &Path {
        &self.0
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            // a folder made read-only by a test is made writable again first
            use std::os::unix::fs::PermissionsExt;
            let _ = std::fs::set_permissions(&self.0, std::fs::Permissions::from_mode(0o755));
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}
