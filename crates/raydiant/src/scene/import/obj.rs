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
    crate::files::require_regular_file(path)?;
    let bytes = std::fs::read(path).map_err(|error| Error::Io {
        path: path.to_path_buf(),
        error,
    })?;
    let base = path.parent().unwrap_or(Path::new(".")).to_path_buf();
    let libraries = std::cell::RefCell::new(Vec::new());
    // what was wrong with a library, said with its name and line (tobj's error says neither)
    let problem = std::cell::RefCell::new(None);
    let result = read_obj(&bytes, path, &|name: &Path| {
        let full = base.join(name);
        libraries.borrow_mut().push(full.clone());
        let bytes = crate::files::read_limited(&full, crate::files::MAX_SCENE_BYTES, "MTL file")
            .map_err(|e| {
                problem.replace(Some(e.to_string()));
                tobj::LoadError::OpenFileFailed
            })?;
        // (checked here to say where; `read_mtl` would check it again)
        super::check_mtl(&bytes).map_err(|m| {
            problem.replace(Some(format!("{}: {m}", full.display())));
            tobj::LoadError::MaterialParseError
        })?;
        tobj::load_mtl_buf(&mut std::io::Cursor::new(&bytes))
    });
    let mut out = match (result, problem.into_inner()) {
        (Err(_), Some(p)) => return Err(mesh_err(path, format!("its material library {p}"))),
        (r, _) => r?,
    };
    out.files = libraries.into_inner();
    Ok(out)
}

/// Reads an OBJ file held in memory; `mtl` loads a material library that it names (relative to
/// its folder). `path` names the file in messages.
pub fn read_obj(
    bytes: &[u8],
    path: &Path,
    mtl: &dyn Fn(&Path) -> super::MtlResult,
) -> Result<MeshFile, Error> {
    let opts = tobj::LoadOptions {
        single_index: true,
        triangulate: true,
        ignore_points: true,
        ignore_lines: true,
    };
    // tobj trusts what it should check: a face index past the vertices overflows its arithmetic
    if let Some((n, line)) = first_bad_line(&String::from_utf8_lossy(bytes)) {
        return Err(mesh_err(
            path,
            format!("line {n}: not a valid vertex or face: {line:?}"),
        ));
    }
    let (models, mats) = tobj::load_obj_buf(&mut std::io::Cursor::new(bytes), &opts, mtl)
        .map_err(|e| mesh_err(path, e.to_string()))?;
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

/// The first line that tobj would misread (a vertex without three numbers, a face index that is
/// zero, not a number or past the vertices read so far: tobj's index arithmetic overflows on
/// those), numbered from 1, with the line. tobj reports neither where nor, for some, anything.
fn first_bad_line(text: &str) -> Option<(usize, &str)> {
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
            "f" | "l" | "p" => {
                rest.is_empty()
                    || rest.iter().any(|w| {
                        let parts: Vec<&str> = w.split('/').collect();
                        let ok = |s: &str, n: i64| {
                            s.is_empty() || s.parse::<i64>().is_ok_and(|k| k != 0 && k.abs() <= n)
                        };
                        parts.len() > 3
                            || parts[0].is_empty()
                            || !ok(parts[0], nv)
                            || parts.get(1).is_some_and(|s| !ok(s, nt))
                            || parts.get(2).is_some_and(|s| !ok(s, nn))
                    })
                    || (kw == "f" && rest.len() < 3)
            }
            _ => false,
        };
        if bad {
            return Some((i + 1, line.trim()));
        }
    }
    None
}
