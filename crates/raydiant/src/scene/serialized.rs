//! Mitsuba's `serialized` mesh files: one or more meshes, each a 4-byte header (`0x041C` and a
//! version, 3 or 4) and a zlib stream of flags, (version 4) a name, the vertex and triangle
//! counts and the arrays; a table of the meshes' offsets and their count closes the file.
//! Every count and offset is checked against the file before anything is read by it.

use crate::error::Error;
use crate::shape::MeshData;
use std::io::Read;
use std::path::Path;

const MAGIC: u16 = 0x041C;
const HAS_NORMALS: u32 = 0x0001;
const HAS_UVS: u32 = 0x0002;
const HAS_COLORS: u32 = 0x0008;
const FACE_NORMALS: u32 = 0x0010;
const SINGLE: u32 = 0x1000;
const DOUBLE: u32 = 0x2000;

/// The most vertices or triangles a mesh may have (2^28; the arrays are checked against the
/// stream too).
const MAX_COUNT: u64 = 1 << 28;

/// Mesh `index` of the serialized file `path`, and whether it asks for face normals.
pub fn load_serialized(path: &Path, index: u32) -> Result<(MeshData, bool), Error> {
    let bytes = crate::files::read_limited(path, crate::files::MAX_MODEL_BYTES, "mesh file")?;
    read_serialized(&bytes, path, index)
}

/// [`load_serialized`] of a file's bytes (`path` names it in messages).
pub fn read_serialized(bytes: &[u8], path: &Path, index: u32) -> Result<(MeshData, bool), Error> {
    let bad = |m: String| Error::Mesh {
        path: path.to_path_buf(),
        message: m,
    };
    if bytes.len() < 8 {
        return Err(bad(format!(
            "{} bytes: too short for a serialized mesh",
            bytes.len()
        )));
    }
    let u16_at = |o: usize| u16::from_le_bytes([bytes[o], bytes[o + 1]]);
    let u32_at = |o: usize| u32::from_le_bytes(bytes[o..o + 4].try_into().unwrap());
    if u16_at(0) != MAGIC {
        return Err(bad(format!(
            "starts with {:#06x}, not a serialized mesh's {MAGIC:#06x}",
            u16_at(0)
        )));
    }
    let version = u16_at(2);
    if version != 3 && version != 4 {
        return Err(bad(format!("version {version}: raydiant reads 3 and 4")));
    }
    // the table at the end: offsets (u64 in version 4, u32 in 3), then the count
    let count = u32_at(bytes.len() - 4) as usize;
    let entry = if version == 4 { 8 } else { 4 };
    let start = count
        .checked_mul(entry)
        .and_then(|t| bytes.len().checked_sub(4 + t))
        .ok_or_else(|| {
            bad(format!(
                "its table says {count} meshes, more than the file holds"
            ))
        })?;
    if index as usize >= count {
        return Err(bad(format!(
            "shape_index {index}: the file holds {count} meshes (0 to {})",
            count.saturating_sub(1)
        )));
    }
    let at = start + index as usize * entry;
    let offset = if version == 4 {
        u64::from_le_bytes(bytes[at..at + 8].try_into().unwrap())
    } else {
        u64::from(u32_at(at))
    };
    let end = if index as usize + 1 < count {
        let n = at + entry;
        if version == 4 {
            u64::from_le_bytes(bytes[n..n + 8].try_into().unwrap())
        } else {
            u64::from(u32_at(n))
        }
    } else {
        start as u64
    };
    if offset.checked_add(4).is_none_or(|o| o > end) || end > start as u64 {
        return Err(bad(format!(
            "mesh {index}: its offset {offset} is outside the file's meshes (0 to {start})"
        )));
    }
    let (offset, end) = (offset as usize, end as usize);
    if u16_at(offset) != MAGIC || u16_at(offset + 2) != version {
        return Err(bad(format!(
            "mesh {index} at offset {offset}: no mesh header there"
        )));
    }
    // the stream inflates to at most what its arrays can be, which the counts bound
    let mut z = flate2::read::ZlibDecoder::new(&bytes[offset + 4..end]);
    let mut r = Reader { z: &mut z, read: 0 };
    let e = |r: &Reader, what: &str, err: std::io::Error| {
        bad(format!(
            "mesh {index}: {what} at byte {} of its stream: {err}",
            r.read
        ))
    };
    let flags = r.u32().map_err(|x| e(&r, "the flags", x))?;
    if flags & (SINGLE | DOUBLE) == 0 || flags & SINGLE != 0 && flags & DOUBLE != 0 {
        return Err(bad(format!(
            "mesh {index}: flags {flags:#x} say neither single nor double precision"
        )));
    }
    if version == 4 {
        // the mesh's name, up to a zero byte
        let mut n = 0;
        loop {
            if r.u8().map_err(|x| e(&r, "the name", x))? == 0 {
                break;
            }
            n += 1;
            if n > 1 << 16 {
                return Err(bad(format!("mesh {index}: its name does not end")));
            }
        }
    }
    let nv = r.u64().map_err(|x| e(&r, "the vertex count", x))?;
    let nt = r.u64().map_err(|x| e(&r, "the triangle count", x))?;
    if nv > MAX_COUNT || nt > MAX_COUNT {
        return Err(bad(format!(
            "mesh {index}: {nv} vertices and {nt} triangles: at most {MAX_COUNT} each"
        )));
    }
    let double = flags & DOUBLE != 0;
    // what the arrays take inflated, which deflate cannot make of fewer than 1/1032 as many
    // bytes (its largest ratio): a count that the stream cannot hold is refused before any
    // memory is given to it
    let width = if double { 8 } else { 4 };
    let per_vertex = 3
        + if flags & HAS_NORMALS != 0 { 3 } else { 0 }
        + if flags & HAS_UVS != 0 { 2 } else { 0 }
        + if flags & HAS_COLORS != 0 { 3 } else { 0 };
    let index_width = if nv > u64::from(u32::MAX) { 8 } else { 4 };
    let need = nv * per_vertex * width + nt * 3 * index_width;
    let can = (end - offset - 4) as u64 * 1032 + 64;
    if need > can {
        return Err(bad(format!(
            "mesh {index}: {nv} vertices and {nt} triangles need {need} bytes, more than its {} compressed bytes can hold",
            end - offset - 4
        )));
    }
    let floats = |r: &mut Reader, k: usize, what: &str| -> Result<Vec<f32>, Error> {
        let n = nv as usize * k;
        let mut v = Vec::with_capacity(n.min(1 << 20));
        for _ in 0..n {
            let x = if double {
                r.f64().map(|x| x as f32)
            } else {
                r.f32()
            }
            .map_err(|x| e(r, what, x))?;
            if !x.is_finite() {
                return Err(bad(format!("mesh {index}: {what}: {x} is not finite")));
            }
            v.push(x);
        }
        Ok(v)
    };
    let p = floats(&mut r, 3, "the positions")?;
    let mut data = MeshData {
        positions: p.chunks(3).map(|c| [c[0], c[1], c[2]]).collect(),
        ..MeshData::default()
    };
    if flags & HAS_NORMALS != 0 {
        let n = floats(&mut r, 3, "the normals")?;
        data.normals = n.chunks(3).map(|c| [c[0], c[1], c[2]]).collect();
    }
    if flags & HAS_UVS != 0 {
        let t = floats(&mut r, 2, "the uv")?;
        data.uvs = t.chunks(2).map(|c| [c[0], c[1]]).collect();
    }
    if flags & HAS_COLORS != 0 {
        let c = floats(&mut r, 3, "the colours")?;
        data.colors = c.chunks(3).map(|c| [c[0], c[1], c[2], 1.0]).collect();
    }
    let wide = nv > u64::from(u32::MAX);
    data.indices = Vec::with_capacity((nt as usize).min(1 << 20));
    for _ in 0..nt {
        let mut t = [0u32; 3];
        for k in &mut t {
            let i = if wide {
                r.u64().map_err(|x| e(&r, "the triangles", x))?
            } else {
                u64::from(r.u32().map_err(|x| e(&r, "the triangles", x))?)
            };
            if i >= nv {
                return Err(bad(format!(
                    "mesh {index}: triangle {}: vertex {i} is past the {nv} vertices",
                    data.indices.len()
                )));
            }
            *k = i as u32;
        }
        data.indices.push(t);
    }
    Ok((data, flags & FACE_NORMALS != 0))
}

struct Reader<'a, 'b> {
    z: &'a mut flate2::read::ZlibDecoder<&'b [u8]>,
    read: usize,
}

impl Reader<'_, '_> {
    fn take<const N: usize>(&mut self) -> std::io::Result<[u8; N]> {
        let mut b = [0u8; N];
        self.z.read_exact(&mut b)?;
        self.read += N;
        Ok(b)
    }
    fn u8(&mut self) -> std::io::Result<u8> {
        Ok(self.take::<1>()?[0])
    }
    fn u32(&mut self) -> std::io::Result<u32> {
        self.take().map(u32::from_le_bytes)
    }
    fn u64(&mut self) -> std::io::Result<u64> {
        self.take().map(u64::from_le_bytes)
    }
    fn f32(&mut self) -> std::io::Result<f32> {
        self.take().map(f32::from_le_bytes)
    }
    fn f64(&mut self) -> std::io::Result<f64> {
        self.take().map(f64::from_le_bytes)
    }
}
