//! Wavefront OBJ with MTL materials, through the `tobj` crate.

use super::{mesh_err, MeshFile};
use crate::error::Error;
use crate::material::Material;
use crate::math::Color;
use crate::texture::Texture;
use std::path::Path;

/// Reads an OBJ file (triangulating polygons) and the MTL files it names. All its objects become
/// one mesh; each triangle's material slot is its OBJ material (slot `n`, after the file's `n`
/// materials, is "no material").
pub fn load_obj(path: &Path) -> Result<MeshFile, Error> {
    if let Err(error) = std::fs::metadata(path) {
        return Err(Error::Io {
            path: path.to_path_buf(),
            error,
        });
    }
    let opts = tobj::LoadOptions {
        single_index: true,
        triangulate: true,
        ignore_points: true,
        ignore_lines: true,
    };
    let (models, mats) = tobj::load_obj(path, &opts).map_err(|e| describe(path, e))?;
    let mtl = mats.map_err(|e| mesh_err(path, format!("its material library: {e}")))?;
    let mut out = MeshFile::default();
    let none_slot = mtl.len() as u32;
    for m in &models {
        let mesh = &m.mesh;
        let base = out.data.positions.len() as u32;
        let nv = mesh.positions.len() / 3;
        out.data
            .positions
            .extend(mesh.positions.chunks_exact(3).map(|p| [p[0], p[1], p[2]]));
        let normals = mesh.normals.len() == mesh.positions.len();
        let uvs = mesh.texcoords.len() / 2 == nv;
        // keep attributes only when every object has them
        if normals && (out.data.normals.len() == base as usize) {
            out.data
                .normals
                .extend(mesh.normals.chunks_exact(3).map(|n| [n[0], n[1], n[2]]));
        } else {
            out.data.normals.clear();
        }
        if uvs && (out.data.uvs.len() == base as usize) {
            out.data
                .uvs
                .extend(mesh.texcoords.chunks_exact(2).map(|t| [t[0], t[1]]));
        } else {
            out.data.uvs.clear();
        }
        let slot = mesh.material_id.map_or(none_slot, |i| i as u32);
        for t in mesh.indices.chunks_exact(3) {
            out.data
                .indices
                .push([base + t[0], base + t[1], base + t[2]]);
            out.data.materials.push(slot);
        }
    }
    if out.data.positions.iter().flatten().any(|c| !c.is_finite()) {
        return Err(mesh_err(
            path,
            "a vertex position is NaN or infinite".into(),
        ));
    }
    out.materials = mtl.iter().map(|m| (m.name.clone(), classic(m))).collect();
    Ok(out)
}

/// MTL's Phong parameters in the classic material: `Kd` colour, `Ks` highlight with exponent `Ns`,
/// `Ni` index of refraction, dissolve `d` below 1 as transmission, `Ke` emission, and mirror
/// reflection `Ks` for the reflective illumination models (3 to 7).
fn classic(m: &tobj::Material) -> Material {
    let rgb = |c: Option<[f32; 3]>| c.map(Color::from);
    let mut out = Material {
        color: Texture::Constant(rgb(m.diffuse).unwrap_or(Color::splat(0.8))),
        specular: rgb(m.specular).unwrap_or(Color::ZERO),
        shininess: m.shininess.filter(|s| *s > 0.0).unwrap_or(50.0),
        ior: m.optical_density.filter(|s| *s > 0.0).unwrap_or(1.5),
        emission: rgb(m.emissive).unwrap_or(Color::ZERO),
        ..Material::default()
    };
    if let Some(d) = m.dissolve.filter(|d| *d < 1.0) {
        out.transmit = Color::splat((1.0 - d).clamp(0.0, 1.0));
        out.diffuse = d.clamp(0.0, 1.0);
    }
    if matches!(m.illumination_model, Some(3..=7)) {
        out.reflect = out.specular;
    }
    out
}

/// tobj reports what went wrong but not where: find the first line of that kind that does not
/// parse, and name it.
fn describe(path: &Path, e: tobj::LoadError) -> Error {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let (mut nv, mut nt, mut nn) = (0i64, 0i64, 0i64);
    for (i, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        let Some(kw) = words.next() else { continue };
        let rest: Vec<&str> = words.collect();
        let floats =
            |min: usize| rest.len() >= min && rest.iter().all(|w| w.parse::<f32>().is_ok());
        let bad = match kw {
            "v" => {
                nv += 1;
                !floats(3)
            }
            "vt" => {
                nt += 1;
                !floats(1)
            }
            "vn" => {
                nn += 1;
                !floats(3)
            }
            "f" => {
                rest.len() < 3
                    || rest.iter().any(|w| {
                        let parts: Vec<&str> = w.split('/').collect();
                        let ok = |s: &str, n: i64| {
                            s.is_empty() || s.parse::<i64>().is_ok_and(|k| k != 0 && k.abs() <= n)
                        };
                        parts.is_empty()
                            || parts[0].is_empty()
                            || !ok(parts[0], nv)
                            || parts.get(1).is_some_and(|s| !ok(s, nt))
                            || parts.get(2).is_some_and(|s| !ok(s, nn))
                    })
            }
            _ => false,
        };
        if bad {
            return mesh_err(path, format!("line {}: {e}: {:?}", i + 1, line.trim()));
        }
    }
    mesh_err(path, e.to_string())
}
