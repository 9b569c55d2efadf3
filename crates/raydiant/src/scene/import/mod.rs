//! Mesh files: Wavefront OBJ (with MTL materials) and PLY (ascii and binary). Each loader turns a
//! file into [`MeshData`]; a malformed or truncated file is an error that names the file and the
//! line (text) or byte offset (binary).

mod obj;
mod ply;

use crate::error::Error;
use crate::material::Material;
use crate::shape::MeshData;
use std::path::Path;

pub use obj::load_obj;
pub use ply::load_ply;

/// A loaded mesh file: the geometry and, for OBJ, the materials its slots name.
#[derive(Clone, Debug, Default)]
pub struct MeshFile {
    pub data: MeshData,
    /// One per material slot of `data.materials` (OBJ's MTL materials); empty for PLY.
    pub materials: Vec<(String, Material)>,
}

/// Loads an `.obj` or `.ply` file, by its extension.
pub fn load_mesh(path: &Path) -> Result<MeshFile, Error> {
    let ext = crate::image_io::extension(path);
    match ext.as_deref() {
        Some("obj") => load_obj(path),
        Some("ply") => load_ply(path).map(|data| MeshFile {
            data,
            materials: Vec::new(),
        }),
        _ => Err(Error::Mesh {
            path: path.to_path_buf(),
            message: "unknown mesh format: use .obj or .ply".into(),
        }),
    }
}

fn mesh_err(path: &Path, message: String) -> Error {
    Error::Mesh {
        path: path.to_path_buf(),
        message,
    }
}
