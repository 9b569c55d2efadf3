//! Mesh files: Wavefront OBJ (with MTL materials) and PLY (ascii and binary). Each loader turns a
//! file into [`MeshData`]; a malformed or truncated file is an error that names the file and the
//! line (text) or byte offset (binary).

mod obj;
mod ply;

use crate::error::Error;
use crate::material::Material;
use crate::shape::MeshData;
use std::path::Path;

pub use obj::{load_obj, read_obj};
pub use ply::{load_ply, read_ply};

/// A loaded mesh file: the geometry and, for OBJ, the materials its slots name.
#[derive(Clone, Debug, Default)]
pub struct MeshFile {
    /// Positions, triangles and what else the file holds per vertex and triangle.
    pub data: MeshData,
    /// One per material slot of `data.materials` (OBJ's MTL materials); empty for PLY.
    pub materials: Vec<(String, Material)>,
    /// The other files it read (an OBJ's MTL libraries).
    pub files: Vec<std::path::PathBuf>,
}

/// Loads an `.obj` or `.ply` file, by its extension.
pub fn load_mesh(path: &Path) -> Result<MeshFile, Error> {
    let ext = crate::image_io::extension(path);
    match ext.as_deref() {
        Some("obj") => load_obj(path),
        Some("ply") => load_ply(path).map(|data| MeshFile {
            data,
            ..MeshFile::default()
        }),
        _ => Err(Error::Mesh {
            path: path.to_path_buf(),
            message: "unknown mesh format: use .obj or .ply".into(),
        }),
    }
}

/// What reading an MTL material library gives: its materials and their names (tobj's types).
pub type MtlResult = tobj::MTLLoadResult;

/// Reads an MTL material library held in memory.
pub fn read_mtl(bytes: &[u8]) -> MtlResult {
    check_mtl(bytes).map_err(|_| tobj::LoadError::MaterialParseError)?;
    tobj::load_mtl_buf(&mut std::io::Cursor::new(bytes))
}

/// What tobj's MTL reader does not check before it relies on it: a colour (`Ka`, `Kd`, `Ks`,
/// `Ke`) has three numbers. The first line without them, numbered from 1.
pub fn check_mtl(bytes: &[u8]) -> Result<(), String> {
    for (i, line) in String::from_utf8_lossy(bytes).lines().enumerate() {
        let mut words = line.split_whitespace();
        if let Some(kw @ ("Ka" | "Kd" | "Ks" | "Ke")) = words.next() {
            let numbers = words.take(3).filter(|w| w.parse::<f32>().is_ok()).count();
            if numbers < 3 {
                return Err(format!(
                    "line {}: {kw} needs three numbers: {:?}",
                    i + 1,
                    line.trim()
                ));
            }
        }
    }
    Ok(())
}

/// A mesh error on one line: a parser's message over several lines is joined with `: `.
fn mesh_err(path: &Path, message: String) -> Error {
    let lines: Vec<&str> = message
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect();
    Error::Mesh {
        path: path.to_path_buf(),
        message: lines.join(": "),
    }
}
