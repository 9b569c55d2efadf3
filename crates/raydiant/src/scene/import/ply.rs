//! PLY, through the `ply-rs-bw` crate, into our own vertex and face types (no per-element maps).

use super::mesh_err;
use crate::error::Error;
use crate::shape::MeshData;
use ply_rs_bw::parser::{Parser, Reader};
use ply_rs_bw::ply::{
    BeginList, Encoding, PropertyAccess, PropertyAccessResult, PropertyType, ScalarType,
};
use std::io::{BufRead, BufReader, Read};
use std::path::Path;

#[derive(Default)]
struct Vertex {
    p: [f32; 3],
    n: [f32; 3],
    uv: [f32; 2],
    uv1: [f32; 2],
    color: [f32; 4],
    tangent: [f32; 4],
}

impl PropertyAccess for Vertex {
    fn new() -> Self {
        Vertex::default()
    }
    fn set_float(&mut self, name: &str, v: f32) -> PropertyAccessResult {
        match name {
            "x" => self.p[0] = v,
            "y" => self.p[1] = v,
            "z" => self.p[2] = v,
            "nx" => self.n[0] = v,
            "ny" => self.n[1] = v,
            "nz" => self.n[2] = v,
            "u" | "s" | "texture_u" | "texture_s" => self.uv[0] = v,
            "v" | "t" | "texture_v" | "texture_t" => self.uv[1] = v,
            "u1" => self.uv1[0] = v,
            "v1" => self.uv1[1] = v,
            "red" => self.color[0] = v,
            "green" => self.color[1] = v,
            "blue" => self.color[2] = v,
            "alpha" => self.color[3] = v,
            "tx" => self.tangent[0] = v,
            "ty" => self.tangent[1] = v,
            "tz" => self.tangent[2] = v,
            "tw" => self.tangent[3] = v,
            _ => return PropertyAccessResult::Ignored,
        }
        PropertyAccessResult::Set
    }
    fn set_double(&mut self, name: &str, v: f64) -> PropertyAccessResult {
        self.set_float(name, v as f32)
    }
    // colours as bytes (the usual PLY vertex colour) are read as 0 to 1
    fn set_uchar(&mut self, name: &str, v: u8) -> PropertyAccessResult {
        match name {
            "red" | "green" | "blue" | "alpha" => self.set_float(name, v as f32 / 255.0),
            _ => PropertyAccessResult::Ignored,
        }
    }
}

#[derive(Default)]
struct Face {
    idx: Vec<u32>,
    signed: Vec<i32>,
}

impl PropertyAccess for Face {
    fn new() -> Self {
        Face::default()
    }
    fn begin_list_uint(&mut self, name: &str, _len: usize) -> BeginList<'_, u32> {
        if is_index_list(name) {
            BeginList::Fill(&mut self.idx)
        } else {
            BeginList::UseSetter
        }
    }
    fn begin_list_int(&mut self, name: &str, _len: usize) -> BeginList<'_, i32> {
        if is_index_list(name) {
            BeginList::Fill(&mut self.signed)
        } else {
            BeginList::UseSetter
        }
    }
    fn set_list_uchar(&mut self, name: &str, v: Vec<u8>) -> PropertyAccessResult {
        self.set_indices(name, v.into_iter().map(u32::from))
    }
    fn set_list_ushort(&mut self, name: &str, v: Vec<u16>) -> PropertyAccessResult {
        self.set_indices(name, v.into_iter().map(u32::from))
    }
    fn set_list_short(&mut self, name: &str, v: Vec<i16>) -> PropertyAccessResult {
        if !is_index_list(name) {
            return PropertyAccessResult::Ignored;
        }
        self.signed = v.into_iter().map(i32::from).collect();
        PropertyAccessResult::Set
    }
}

impl Face {
    fn set_indices(&mut self, name: &str, v: impl Iterator<Item = u32>) -> PropertyAccessResult {
        if !is_index_list(name) {
            return PropertyAccessResult::Ignored;
        }
        self.idx = v.collect();
        PropertyAccessResult::Set
    }
}

fn is_integer(t: &ScalarType) -> bool {
    !matches!(t, ScalarType::Float | ScalarType::Double)
}

fn is_index_list(name: &str) -> bool {
    name == "vertex_indices" || name == "vertex_index"
}

/// Counts the bytes the parser consumed, to say where a binary file went wrong.
struct Counting<R> {
    inner: R,
    pos: u64,
}

impl<R: Read> Read for Counting<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        self.pos += n as u64;
        Ok(n)
    }
}

impl<R: BufRead> BufRead for Counting<R> {
    fn fill_buf(&mut self) -> std::io::Result<&[u8]> {
        self.inner.fill_buf()
    }
    fn consume(&mut self, n: usize) {
        self.pos += n as u64;
        self.inner.consume(n)
    }
}

/// Reads a PLY file (ascii, binary little or big endian): `vertex` elements with `x y z` and
/// optionally `nx ny nz` and `u v` (or `s t`), and `face` elements with a `vertex_indices` list.
/// Polygons are split into triangle fans.
pub fn load_ply(path: &Path) -> Result<MeshData, Error> {
    crate::files::require_regular_file(path)?;
    let file = std::fs::File::open(path).map_err(|error| Error::Io {
        path: path.to_path_buf(),
        error,
    })?;
    read_ply(file, path)
}

/// [`load_ply`] from any reader; `path` names the file in messages.
pub fn read_ply(input: impl Read, path: &Path) -> Result<MeshData, Error> {
    let mut reader = Reader::new(Counting {
        inner: BufReader::with_capacity(1 << 16, input),
        pos: 0,
    });
    let vparser = Parser::<Vertex>::new();
    let fparser = Parser::<Face>::new();
    let header = vparser
        .read_header(&mut reader)
        .map_err(|e| mesh_err(path, format!("bad PLY header: {e}")))?;
    let binary = header.encoding != Encoding::Ascii;
    let mut data = MeshData::default();
    for (name, element) in &header.elements {
        let where_ = |reader: &Reader<Counting<_>>, e: &dyn std::fmt::Display| {
            let at = if binary {
                format!("at byte {}", reader.get_ref().pos)
            } else {
                format!("near line {}", reader.line())
            };
            mesh_err(
                path,
                format!("element '{name}' ({} declared) {at}: {e}", element.count),
            )
        };
        match name.as_str() {
            "vertex" => {
                let keys: Vec<&str> = element.properties.keys().map(|k| k.as_str()).collect();
                if let Some(k) = ["x", "y", "z"].iter().find(|k| !keys.contains(k)) {
                    return Err(mesh_err(
                        path,
                        format!(
                            "element 'vertex' has no '{k}' property: a vertex needs x, y and z"
                        ),
                    ));
                }
                let has_normals = ["nx", "ny", "nz"].iter().all(|k| keys.contains(k));
                let has_uvs = (keys.contains(&"u") && keys.contains(&"v"))
                    || (keys.contains(&"s") && keys.contains(&"t"));
                let all = |ks: &[&str]| ks.iter().all(|k| keys.contains(k));
                let has_uvs1 = all(&["u1", "v1"]);
                let has_colors = all(&["red", "green", "blue"]);
                let has_alpha = keys.contains(&"alpha");
                let has_tangents = all(&["tx", "ty", "tz", "tw"]);
                let vs = vparser
                    .read_payload_for_element(&mut reader, element, &header)
                    .map_err(|e| where_(&reader, &e))?;
                data.positions = vs.iter().map(|v| v.p).collect();
                if has_normals {
                    data.normals = vs.iter().map(|v| v.n).collect();
                }
                if has_uvs {
                    data.uvs = vs.iter().map(|v| v.uv).collect();
                }
                if has_uvs1 {
                    data.uvs1 = vs.iter().map(|v| v.uv1).collect();
                }
                if has_colors {
                    data.colors = vs
                        .iter()
                        .map(|v| {
                            let a = if has_alpha { v.color[3] } else { 1.0 };
                            [v.color[0], v.color[1], v.color[2], a]
                        })
                        .collect();
                }
                if has_tangents {
                    data.tangents = vs.iter().map(|v| v.tangent).collect();
                }
            }
            "face" => {
                let list = element.properties.values().find(|p| is_index_list(&p.name));
                match list.map(|p| &p.data_type) {
                    Some(PropertyType::List(_, item)) if is_integer(item) => {}
                    Some(t) => {
                        return Err(mesh_err(
                            path,
                            format!(
                                "element 'face': its vertex index list is of type {t:?}: indices must be integers"
                            ),
                        ))
                    }
                    None => {
                        return Err(mesh_err(
                            path,
                            "element 'face' has no vertex_indices (or vertex_index) list".into(),
                        ))
                    }
                }
                let fs = fparser
                    .read_payload_for_element(&mut reader, element, &header)
                    .map_err(|e| where_(&reader, &e))?;
                data.indices.reserve(fs.len());
                for (k, f) in fs.iter().enumerate() {
                    let idx: Vec<u32> = if !f.signed.is_empty() {
                        let mut v = Vec::with_capacity(f.signed.len());
                        for &i in &f.signed {
                            if i < 0 {
                                return Err(mesh_err(
                                    path,
                                    format!("face {k} has a negative vertex index {i}"),
                                ));
                            }
                            v.push(i as u32);
                        }
                        v
                    } else {
                        f.idx.clone()
                    };
                    for j in 1..idx.len().saturating_sub(1) {
                        data.indices.push([idx[0], idx[j], idx[j + 1]]);
                    }
                }
            }
            _ => {
                // other elements (edges, materials...) are read and ignored
                let _ = Parser::<Vertex>::new()
                    .read_payload_for_element(&mut reader, element, &header)
                    .map_err(|e| where_(&reader, &e))?;
            }
        }
    }
    if data.positions.is_empty() {
        return Err(mesh_err(path, "no vertex element".into()));
    }
    let n = data.positions.len() as u32;
    if let Some((k, bad)) = data
        .indices
        .iter()
        .enumerate()
        .find(|(_, t)| t.iter().any(|&i| i >= n))
    {
        return Err(mesh_err(
            path,
            format!(
                "triangle {k} refers to vertex {:?}, but there are only {n} vertices",
                bad
            ),
        ));
    }
    if data.positions.iter().flatten().any(|c| !c.is_finite()) {
        return Err(mesh_err(
            path,
            "a vertex position is NaN or infinite".into(),
        ));
    }
    Ok(data)
}
