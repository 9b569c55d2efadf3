//! glTF 2.0 (`.gltf` with external or embedded buffers and images, and `.glb`), read with the
//! `gltf` crate's document model onto the scene builder.
//!
//! - The node hierarchy (matrices or TRS) of the chosen scene (the default scene, or the first),
//!   meshes with indices, normals, two uv sets, tangents, vertex colours; triangles, strips and
//!   fans (points and lines are skipped with a warning); sparse accessors; morph targets at the
//!   weights the mesh or node gives; skins in the pose the nodes give (each vertex by its
//!   joints' `global(joint) inverse_bind`, the mesh node's own transform left out, as the
//!   spec asks); `EXT_mesh_gpu_instancing`.
//! - Each material as raydiant's `metallic_roughness` model (glTF's BRDF, appendix B; see
//!   [`crate::material::gltf`]), its textures with their samplers' wrap and filter modes and
//!   `KHR_texture_transform`; `alphaMode` MASK as a cut-out at `alphaCutoff`, BLEND as
//!   stochastic transparency; `KHR_materials_emissive_strength`, `_transmission`, `_ior`,
//!   `_volume`, `_clearcoat`, `_specular`; `KHR_lights_punctual` (candela and lux over 683 lm/W:
//!   raydiant's units are watts).
//! - Cameras (perspective with its aspect ratio, orthographic); a model without one is framed
//!   by a default camera looking at its bounds, and one without lights is lit by a sky.
//!
//! glTF's texture coordinates start at the image's top left; raydiant's at its bottom left, so
//! `v` becomes `1 - v` as a mesh is read, and a texture transform is carried over to match.
//! Both sides of every surface are shaded (`doubleSided` false only lets a rasteriser cull back
//! faces, which Cycles ignores too); occlusion textures are not read (a path tracer finds the
//! occlusion itself). Errors name the element by its JSON pointer (`model.gltf#/meshes/0`).

use super::builder::{
    Input, LightSpec, MaterialId, MaterialSpec, MeshId, MetalRoughSpec, ModelSpec, ObjectSpec,
    SceneBuilder, TextureRef, TextureSpec,
};
use super::{Background, Scene};
use crate::error::{Error, Location};
use crate::math::{Color, Transform, Vec2, Vec3};
use crate::shape::MeshData;
use crate::texture::{Mapping, Wrap};
use glam::{Affine2, Mat2, Mat4, Quat};
use gltf::accessor::{DataType, Dimensions};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The extensions raydiant reads. A file that requires another is refused; one that only
/// uses another gets a warning.
pub const SUPPORTED_EXTENSIONS: &[&str] = &[
    "KHR_lights_punctual",
    "KHR_texture_transform",
    "KHR_materials_emissive_strength",
    "KHR_materials_transmission",
    "KHR_materials_ior",
    "KHR_materials_volume",
    "KHR_materials_clearcoat",
    "KHR_materials_specular",
    "EXT_mesh_gpu_instancing",
];

/// Luminous efficacy: lumens per watt, by which glTF's photometric lights become raydiant's
/// radiometric ones.
pub const LUMENS_PER_WATT: f32 = 683.0;

/// Nodes visited at most (a node may be a child of several: a file could otherwise make an
/// exponential number of instances).
pub const MAX_NODE_VISITS: usize = 1 << 20;

/// Meshes placed at most (nodes, instances and primitives together).
pub const MAX_PLACEMENTS: usize = 1 << 22;

/// Choices a user makes about a glTF model.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct GltfOptions {
    /// The scene to render, by name or index; `None`: the file's default scene, or its first.
    pub scene: Option<String>,
    /// The camera, by name or index (cameras in file order); `None`: the first the scene
    /// places, or a default one framing the model.
    pub camera: Option<String>,
    /// An equirectangular environment image to light the model (instead of the sky).
    pub env: Option<PathBuf>,
    /// A constant sky radiance instead of the default sky.
    pub sky: Option<Color>,
    /// Keep each mesh's data in the builder, for [`SceneBuilder::write_toml`] (`convert`).
    pub keep_mesh_data: bool,
}

/// Whether `path` names a glTF file (`.gltf` or `.glb`).
pub fn is_gltf(path: &Path) -> bool {
    path.extension().is_some_and(|e| {
        let e = e.to_string_lossy();
        e.eq_ignore_ascii_case("gltf") || e.eq_ignore_ascii_case("glb")
    })
}

/// Reads a glTF file into a scene.
pub fn load_gltf(path: &Path, options: &GltfOptions) -> Result<Scene, Error> {
    gltf_builder(path, options)?.build()
}

/// Reads a glTF file onto a builder (to render, or to convert).
pub fn gltf_builder(path: &Path, options: &GltfOptions) -> Result<SceneBuilder, Error> {
    let bytes = crate::files::read_limited(path, crate::files::MAX_MODEL_BYTES, "glTF file")?;
    parse_gltf(&bytes, path, options)
}

/// A glTF file's bytes onto a builder; `path` names it in messages and its folder is where
/// relative URIs are read from.
pub fn parse_gltf(bytes: &[u8], path: &Path, options: &GltfOptions) -> Result<SceneBuilder, Error> {
    let file: Arc<Path> = Arc::from(path);
    let whole = Location::file(path);
    let (json, blob) = if bytes.starts_with(b"glTF") {
        let (json, bin) = split_glb(bytes)
            .map_err(|e| whole.error(format!("not a readable binary glTF (.glb) file: {e}")))?;
        (json.to_vec(), bin.map(|b| b.to_vec()))
    } else {
        (bytes.to_vec(), None)
    };
    let mut root: gltf::json::Root = serde_json::from_slice(&json).map_err(|e| {
        // serde_json counts lines and columns of the JSON text (of a .glb's JSON chunk)
        let at = if e.line() > 0 && !bytes.starts_with(b"glTF") {
            Location::new(&file, e.line() as u32, e.column() as u32)
        } else {
            whole.clone()
        };
        at.error(format!("not a glTF 2.0 document: {e}"))
    })?;
    if !root.asset.version.starts_with("2.") {
        return Err(Location::pointer(&file, "/asset/version").error(format!(
            "glTF version {:?}: raydiant reads glTF 2.0",
            root.asset.version
        )));
    }
    // extensions: one required and not read is an error, one used and not read a warning
    let mut warnings = Vec::new();
    for (i, e) in root.extensions_required.iter().enumerate() {
        if !SUPPORTED_EXTENSIONS.contains(&e.as_str()) {
            return Err(
                Location::pointer(&file, format!("/extensionsRequired/{i}")).error(format!(
                    "the model requires {e}, which raydiant does not read (it reads {})",
                    SUPPORTED_EXTENSIONS.join(", ")
                )),
            );
        }
    }
    for e in &root.extensions_used {
        if !SUPPORTED_EXTENSIONS.contains(&e.as_str()) {
            warnings.push(format!(
                "{}: the model uses {e}, which raydiant does not read: it is ignored",
                path.display()
            ));
        }
    }
    // (the gltf crate's validation refuses required extensions it has no model of: raydiant
    // reads those two from the JSON itself)
    root.extensions_required
        .retain(|e| e != "KHR_materials_clearcoat" && e != "EXT_mesh_gpu_instancing");
    // (the gltf crate's validation looks up a primitive's POSITION accessor before it checks
    // that the index is in range)
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, prim) in mesh.primitives.iter().enumerate() {
            let position = gltf::json::validation::Checked::Valid(gltf::Semantic::Positions);
            if let Some(i) = prim.attributes.get(&position) {
                if i.value() >= root.accessors.len() {
                    return Err(Location::pointer(
                        &file,
                        format!("/meshes/{m}/primitives/{p}/attributes/POSITION"),
                    )
                    .error(format!(
                        "accessor {} is past the {} accessors",
                        i.value(),
                        root.accessors.len()
                    )));
                }
            }
        }
    }
    let doc = gltf::Document::from_json(root).map_err(|e| validation_error(&file, e))?;
    let mut g = Importer {
        file: file.clone(),
        dir: path.parent().map(Path::to_path_buf).unwrap_or_default(),
        doc: &doc,
        buffers: Vec::new(),
        b: SceneBuilder::new(Location::file(path)),
        images: HashMap::new(),
        textures: HashMap::new(),
        materials: HashMap::new(),
        meshes: HashMap::new(),
        placed: 0,
        globals: None,
        visits: 0,
        bounds: crate::math::Aabb::EMPTY,
        camera: None,
        lights: 0,
    };
    if options.keep_mesh_data {
        g.b.keep_mesh_data();
    }
    for w in warnings {
        g.b.warn(w);
    }
    g.read_buffers(blob)?;
    g.import(options)?;
    Ok(g.b)
}

/// A `.glb` file's JSON chunk and its binary chunk, if any (the container of glTF's spec: a
/// 12-byte header `glTF`, version 2, length; then chunks of a length, a type and the bytes).
/// (The gltf crate's own reader subtracts a header length it has not checked.)
pub fn split_glb(bytes: &[u8]) -> Result<(&[u8], Option<&[u8]>), String> {
    let word = |at: usize| -> Option<u32> {
        let b = bytes.get(at..at.checked_add(4)?)?;
        Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    };
    let version = word(4).ok_or("the header is cut short")?;
    if version != 2 {
        return Err(format!("version {version}: raydiant reads glTF 2.0"));
    }
    let length = word(8).ok_or("the header is cut short")? as usize;
    if length > bytes.len() {
        return Err(format!(
            "the header says {length} bytes, the file has {}: it is truncated",
            bytes.len()
        ));
    }
    let bytes = &bytes[..length];
    // a chunk's type, its bytes, and where the next begins
    type Chunk<'a> = (u32, &'a [u8], usize);
    let chunk = |at: usize| -> Result<Option<Chunk>, String> {
        if at == bytes.len() {
            return Ok(None);
        }
        let (len, kind) = match (word(at), word(at + 4)) {
            (Some(l), Some(k)) if at + 8 <= bytes.len() => (l as usize, k),
            _ => return Err(format!("a chunk header at byte {at} is cut short")),
        };
        let data = (at + 8)
            .checked_add(len)
            .and_then(|end| bytes.get(at + 8..end))
            .ok_or_else(|| format!("the chunk at byte {at} says {len} bytes, past the end"))?;
        Ok(Some((kind, data, at + 8 + len)))
    };
    const JSON: u32 = 0x4E4F_534A;
    const BIN: u32 = 0x004E_4942;
    let Some((kind, json, next)) = chunk(12)? else {
        return Err("there is no JSON chunk".into());
    };
    if kind != JSON {
        return Err(format!("the first chunk is of type {kind:#x}, not JSON"));
    }
    let bin = match chunk(next)? {
        Some((BIN, data, _)) => Some(data),
        _ => None,
    };
    Ok((json, bin))
}

/// A validation error of the gltf crate, at its element's JSON pointer.
fn validation_error(file: &Arc<Path>, e: gltf::Error) -> Error {
    match e {
        gltf::Error::Validation(errors) => {
            let Some((path, what)) = errors.into_iter().next() else {
                return Location::file(file).error("not a valid glTF document");
            };
            let (pointer, value) = json_pointer(path.as_str());
            let what = match what {
                gltf::json::validation::Error::IndexOutOfBounds => "an index out of range",
                gltf::json::validation::Error::Invalid => "an invalid value",
                gltf::json::validation::Error::Missing => "a required property is missing",
                gltf::json::validation::Error::Oversize => "a size beyond what can be held",
                gltf::json::validation::Error::Unsupported => "an unsupported extension",
            };
            let value = value.map(|v| format!(" ({v})")).unwrap_or_default();
            Location::pointer(file, pointer).error(format!("{what}{value}"))
        }
        other => Location::file(file).error(format!("not a valid glTF document: {other}")),
    }
}

/// The gltf crate's path (`meshes[0].primitives[1].attributes["NORMAL"] = "x"`) as a JSON
/// pointer (`/meshes/0/primitives/1/attributes/NORMAL`), and the value it names, if any.
pub fn json_pointer(path: &str) -> (String, Option<String>) {
    let (path, value) = match path.split_once(" = ") {
        Some((p, v)) => (p, Some(v.to_string())),
        None => (path, None),
    };
    let mut out = String::new();
    let mut token = String::new();
    let mut chars = path.chars().peekable();
    let escape = |t: &str| t.replace('~', "~0").replace('/', "~1");
    while let Some(c) = chars.next() {
        match c {
            '.' => {
                if !token.is_empty() {
                    out += "/";
                    out += &escape(&token);
                    token.clear();
                }
            }
            '[' => {
                if !token.is_empty() {
                    out += "/";
                    out += &escape(&token);
                    token.clear();
                }
                let quoted = chars.peek() == Some(&'"');
                if quoted {
                    chars.next();
                }
                let mut key = String::new();
                for k in chars.by_ref() {
                    if (quoted && k == '"') || (!quoted && k == ']') {
                        break;
                    }
                    key.push(k);
                }
                if quoted {
                    // the closing bracket
                    chars.next();
                }
                out += "/";
                out += &escape(&key);
            }
            c => token.push(c),
        }
    }
    if !token.is_empty() {
        out += "/";
        out += &escape(&token);
    }
    (out, value)
}

/// What a texture is read as.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum Read {
    /// A colour (8-bit images through the sRGB curve).
    Color,
    /// Data, as stored.
    Data,
    /// The alpha channel, as stored.
    Alpha,
}

/// A texture reference of a glTF material: texture index, uv set, transform (offset, rotation,
/// scale), and the place it was written.
struct TexInfo {
    index: usize,
    set: u32,
    transform: Option<([f32; 2], f32, [f32; 2])>,
    pointer: String,
}

impl TexInfo {
    fn of(info: &gltf::texture::Info, pointer: String) -> TexInfo {
        let tt = info.texture_transform();
        TexInfo {
            index: info.texture().index(),
            set: tt
                .as_ref()
                .and_then(|t| t.tex_coord())
                .unwrap_or(info.tex_coord()),
            transform: tt.map(|t| (t.offset(), t.rotation(), t.scale())),
            pointer,
        }
    }

    /// A texture reference written in an extension the gltf crate has no model of (its JSON).
    fn from_json(
        v: &serde_json::Value,
        pointer: String,
        file: &Arc<Path>,
    ) -> Result<TexInfo, Error> {
        let bad = |m: &str| Location::pointer(file, pointer.clone()).error(m.to_string());
        let index = v
            .get("index")
            .and_then(|i| i.as_u64())
            .ok_or_else(|| bad("a texture reference needs an index"))? as usize;
        let mut set = v.get("texCoord").and_then(|i| i.as_u64()).unwrap_or(0) as u32;
        let mut transform = None;
        if let Some(t) = v
            .get("extensions")
            .and_then(|e| e.get("KHR_texture_transform"))
        {
            let (tr, s) = json_transform(t);
            transform = Some(tr);
            set = s.unwrap_or(set);
        }
        Ok(TexInfo {
            index,
            set,
            transform,
            pointer,
        })
    }
}

/// A `KHR_texture_transform` object's offset, rotation and scale (their defaults where absent
/// or malformed), and the uv set it names.
fn json_transform(t: &serde_json::Value) -> (([f32; 2], f32, [f32; 2]), Option<u32>) {
    let pair = |k: &str, d: [f32; 2]| -> [f32; 2] {
        t.get(k)
            .and_then(|a| a.as_array())
            .filter(|a| a.len() == 2)
            .map_or(d, |a| {
                [
                    a[0].as_f64().unwrap_or(d[0] as f64) as f32,
                    a[1].as_f64().unwrap_or(d[1] as f64) as f32,
                ]
            })
    };
    let rotation = t.get("rotation").and_then(|r| r.as_f64()).unwrap_or(0.0) as f32;
    let set = t
        .get("texCoord")
        .and_then(|i| i.as_u64())
        .map(|s| s.min(u32::MAX as u64) as u32);
    (
        (
            pair("offset", [0.0, 0.0]),
            rotation,
            pair("scale", [1.0, 1.0]),
        ),
        set,
    )
}

/// The uv map that looks up, in raydiant's coordinates (`v` up), what glTF's transform
/// `T R S` looks up in glTF's (`v` down): `F (T R S) F` with `F (u, v) = (u, 1 - v)`.
fn uv_transform(offset: [f32; 2], rotation: f32, scale: [f32; 2]) -> Affine2 {
    let (s, c) = rotation.sin_cos();
    // glTF's rotation matrix, written by rows [[c, s], [-s, c]]: columns (c, -s) and (s, c)
    let m = Affine2::from_translation(Vec2::from(offset))
        * Affine2::from_mat2(Mat2::from_cols(Vec2::new(c, -s), Vec2::new(s, c)))
        * Affine2::from_scale(Vec2::from(scale));
    let flip =
        Affine2::from_mat2_translation(Mat2::from_cols(Vec2::X, Vec2::NEG_Y), Vec2::new(0.0, 1.0));
    flip * m * flip
}

/// What makes a primitive's mesh: the primitive, the skin that poses it, the morph weights.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
struct MeshKey {
    mesh: usize,
    primitive: usize,
    skin: Option<usize>,
    weights: Vec<u32>,
}

/// Where an image's pixels are: its file (or in-memory name), and its encoded bytes where they
/// are held in memory.
type ImageSource = (PathBuf, Option<Arc<Vec<u8>>>);

/// Which accessor types an attribute may have.
type Types = &'static [(DataType, Dimensions)];

/// A primitive's material as made for the builder: the material, and the object's cut-out.
#[derive(Clone)]
struct MadeMaterial {
    id: MaterialId,
    alpha: Option<Input>,
}

struct Importer<'d> {
    file: Arc<Path>,
    dir: PathBuf,
    doc: &'d gltf::Document,
    buffers: Vec<Vec<u8>>,
    b: SceneBuilder,
    /// Each image's file (or in-memory name) and bytes.
    images: HashMap<usize, ImageSource>,
    /// Builder textures by (texture, uv set, transform bits, read).
    textures: HashMap<(usize, u32, [u32; 5], Read), TextureRef>,
    /// Builder materials by (material, whether the primitive has vertex colours).
    materials: HashMap<(Option<usize>, bool), MadeMaterial>,
    /// Meshes made of primitives, with their bounds.
    meshes: HashMap<MeshKey, (MeshId, crate::math::Aabb)>,
    /// Objects placed so far.
    placed: usize,
    /// Every node's global transform, once a skin asks for them.
    globals: Option<Vec<Mat4>>,
    visits: usize,
    /// The world bounds of everything placed (for a default camera).
    bounds: crate::math::Aabb,
    camera: Option<crate::camera::Camera>,
    lights: usize,
}

impl Importer<'_> {
    fn at(&self, pointer: impl Into<Arc<str>>) -> Location {
        Location::pointer(&self.file, pointer)
    }

    /// Every buffer's bytes: the .glb's binary chunk, a data URI, or a file beside the model.
    fn read_buffers(&mut self, blob: Option<Vec<u8>>) -> Result<(), Error> {
        let mut blob = blob;
        for buffer in self.doc.buffers() {
            let i = buffer.index();
            let at = self.at(format!("/buffers/{i}"));
            let data = match buffer.source() {
                gltf::buffer::Source::Bin => blob.take().ok_or_else(|| {
                    at.error("the buffer is the .glb's binary chunk, which the file does not have")
                })?,
                gltf::buffer::Source::Uri(uri) => self.read_uri(uri, &at, "buffer")?,
            };
            if data.len() < buffer.length() {
                return Err(at.error(format!(
                    "the buffer holds {} bytes, fewer than its byteLength {}",
                    data.len(),
                    buffer.length()
                )));
            }
            self.buffers.push(data);
        }
        Ok(())
    }

    /// The bytes a URI names: a `data:` URI's (base64), or a file relative to the model's.
    fn read_uri(&mut self, uri: &str, at: &Location, what: &str) -> Result<Vec<u8>, Error> {
        if let Some(rest) = uri.strip_prefix("data:") {
            let (_, data) = rest
                .split_once(";base64,")
                .ok_or_else(|| at.error(format!("a {what}'s data URI must be base64")))?;
            use base64::Engine;
            return base64::engine::general_purpose::STANDARD
                .decode(data)
                .map_err(|e| at.error(format!("a {what}'s data URI is not base64: {e}")));
        }
        let path = self.uri_path(uri, at)?;
        self.b.input(&path);
        crate::files::read_limited(&path, crate::files::MAX_MODEL_BYTES, what)
            .map_err(|e| at.error(format!("{what}: {e}")))
    }

    /// A relative URI (percent-encoded) as a path beside the model.
    fn uri_path(&self, uri: &str, at: &Location) -> Result<PathBuf, Error> {
        if uri.contains("://") || uri.starts_with('/') || uri.starts_with('\\') || uri.contains(':')
        {
            return Err(at.error(format!(
                "{uri:?}: raydiant reads files beside the model (relative URIs), not URLs or absolute paths"
            )));
        }
        let mut bytes = Vec::with_capacity(uri.len());
        let raw = uri.as_bytes();
        let hex = |c: u8| (c as char).to_digit(16).map(|d| d as u8);
        let mut k = 0;
        while k < raw.len() {
            if raw[k] == b'%' && k + 2 < raw.len() {
                if let (Some(a), Some(b)) = (hex(raw[k + 1]), hex(raw[k + 2])) {
                    bytes.push(a * 16 + b);
                    k += 3;
                    continue;
                }
            }
            bytes.push(raw[k]);
            k += 1;
        }
        let name = String::from_utf8(bytes)
            .map_err(|_| at.error(format!("{uri:?} is not a UTF-8 file name")))?;
        Ok(self.dir.join(name))
    }

    /// A buffer view's bytes, checked to lie in its buffer.
    fn view_bytes(&self, view: &gltf::buffer::View) -> Result<&[u8], Error> {
        let data = &self.buffers[view.buffer().index()];
        view.offset()
            .checked_add(view.length())
            .and_then(|end| data.get(view.offset()..end))
            .ok_or_else(|| {
                self.at(format!("/bufferViews/{}", view.index()))
                    .error(format!(
                        "bytes {}..{} lie past the end of buffer {} ({} bytes)",
                        view.offset(),
                        view.offset().saturating_add(view.length()),
                        view.buffer().index(),
                        data.len()
                    ))
            })
    }

    /// Checks that an accessor is of one of the `types` a semantic allows and that all it
    /// reads lies in its buffer views (so the gltf crate's readers never go past them).
    fn check_accessor(
        &self,
        acc: &gltf::Accessor,
        types: &[(DataType, Dimensions)],
        pointer: &str,
    ) -> Result<(), Error> {
        let at = || self.at(format!("/accessors/{}", acc.index()));
        if !types.contains(&(acc.data_type(), acc.dimensions())) {
            return Err(self.at(pointer.to_string()).error(format!(
                "accessor {} holds {:?} {:?}, which this attribute cannot be",
                acc.index(),
                acc.dimensions(),
                acc.data_type()
            )));
        }
        if acc.count() == 0 {
            return Err(at().error("an accessor of count 0"));
        }
        let fits = |view: &gltf::buffer::View, offset: usize, count: usize, elem: usize| {
            let bytes = self.view_bytes(view)?;
            let stride = view.stride().unwrap_or(elem);
            let end = (count - 1)
                .checked_mul(stride)
                .and_then(|x| x.checked_add(offset))
                .and_then(|x| x.checked_add(elem));
            match end {
                Some(end) if stride >= elem && end <= bytes.len() => Ok(()),
                _ => Err(at().error(format!(
                    "{count} elements of {elem} bytes every {stride} from byte {offset} do not fit buffer view {} ({} bytes)",
                    view.index(),
                    bytes.len()
                ))),
            }
        };
        let elem = acc.size();
        match acc.view() {
            Some(view) => fits(&view, acc.offset(), acc.count(), elem)?,
            None if acc.sparse().is_none() => {
                return Err(at().error("an accessor with neither a buffer view nor sparse values"))
            }
            None => {}
        }
        if let Some(sparse) = acc.sparse() {
            let n = sparse.count();
            if n == 0 || n > acc.count() {
                return Err(at().error(format!(
                    "sparse count {n} must be from 1 to the accessor's count {}",
                    acc.count()
                )));
            }
            let idx = sparse.indices();
            fits(&idx.view(), idx.offset(), n, idx.index_type().size())?;
            let val = sparse.values();
            fits(&val.view(), val.offset(), n, elem)?;
        }
        Ok(())
    }

    fn import(&mut self, options: &GltfOptions) -> Result<(), Error> {
        let doc = self.doc;
        let scene = match &options.scene {
            Some(s) => doc
                .scenes()
                .find(|sc| sc.name() == Some(s.as_str()) || s.parse() == Ok(sc.index()))
                .ok_or_else(|| {
                    let names: Vec<String> = doc
                        .scenes()
                        .map(|sc| {
                            sc.name()
                                .map_or(sc.index().to_string(), |n| format!("{n:?}"))
                        })
                        .collect();
                    Location::file(&self.file).error(format!(
                        "no scene {s:?} (the model has {})",
                        if names.is_empty() {
                            "none".to_string()
                        } else {
                            names.join(", ")
                        }
                    ))
                })?,
            None => match doc.default_scene().or_else(|| doc.scenes().next()) {
                Some(s) => s,
                None => return Err(Location::file(&self.file).error("the model has no scene")),
            },
        };
        // the camera asked for, by name or index
        let wanted = match &options.camera {
            Some(c) => Some(
                doc.cameras()
                    .find(|cam| cam.name() == Some(c.as_str()) || c.parse() == Ok(cam.index()))
                    .ok_or_else(|| {
                        Location::file(&self.file).error(format!(
                            "no camera {c:?} (the model has {})",
                            doc.cameras().len()
                        ))
                    })?
                    .index(),
            ),
            None => None,
        };
        let mut path = Vec::new();
        for node in scene.nodes() {
            self.node(&node, Mat4::IDENTITY, wanted, &mut path)?;
        }
        if let (Some(c), None) = (&options.camera, &self.camera) {
            return Err(Location::file(&self.file).error(format!(
                "camera {c:?} is not placed by any node of scene {}",
                scene.index()
            )));
        }
        self.b.settings.integrator = crate::scene::IntegratorKind::Path;
        self.b.settings.spp = 64;
        self.b.settings.max_depth = 12;
        let camera = match self.camera.take() {
            Some(c) => c,
            None => self.default_camera(),
        };
        self.b.camera = Some(camera);
        // the light: an environment image, a constant sky, or the default sky
        let whole = Location::file(&self.file);
        if let Some(env) = &options.env {
            self.b
                .environment(env, &crate::light::EnvOptions::default(), &whole)?;
        } else if let Some(c) = options.sky {
            self.b.background =
                Background::Environment(Arc::new(crate::light::Environment::constant(c)));
        } else if self.lights == 0 {
            self.b.background = Background::Environment(Arc::new(crate::light::Environment::new(
                default_sky(),
                1.0,
                0.0,
            )));
        }
        Ok(())
    }

    /// A camera looking at the model's bounds from the front and a little above (+z and +y
    /// in glTF's y-up frame), far enough that the bounding sphere fits a 40-degree view.
    fn default_camera(&self) -> crate::camera::Camera {
        let b = self.bounds;
        let (center, radius) = if b.min.x <= b.max.x {
            (
                (Vec3::from(b.min) + Vec3::from(b.max)) * 0.5,
                ((Vec3::from(b.max) - Vec3::from(b.min)).length() * 0.5).max(1e-3),
            )
        } else {
            (Vec3::ZERO, 1.0)
        };
        let fov = 40.0f32;
        let (w, h) = (self.b.settings.width as f32, self.b.settings.height as f32);
        // the narrower of the two view angles must hold the sphere
        let half = (fov.to_radians() * 0.5).tan() * (h / w).min(1.0);
        let dist = radius / half.atan().sin() * 1.05;
        let dir = Vec3::new(0.0, 0.25, 1.0).normalize();
        crate::camera::Camera::look_at(center + dir * dist, center, Vec3::Y, fov).unwrap_or_else(
            |_| {
                crate::camera::Camera::look_at(Vec3::Z * 3.0, Vec3::ZERO, Vec3::Y, fov)
                    .expect("a fixed camera")
            },
        )
    }

    fn node(
        &mut self,
        node: &gltf::Node,
        parent: Mat4,
        wanted_camera: Option<usize>,
        path: &mut Vec<usize>,
    ) -> Result<(), Error> {
        let at = self.at(format!("/nodes/{}", node.index()));
        if path.contains(&node.index()) {
            return Err(at.error("the node is its own ancestor (the hierarchy must be a tree)"));
        }
        self.visits += 1;
        if self.visits > MAX_NODE_VISITS {
            return Err(at.error(format!(
                "the hierarchy places more than {MAX_NODE_VISITS} nodes"
            )));
        }
        let local = Mat4::from_cols_array_2d(&node.transform().matrix());
        let global = parent * local;
        if !global.is_finite() {
            return Err(at.error("the node's transform is not finite"));
        }
        if let Some(cam) = node.camera() {
            if self.camera.is_none() && wanted_camera.is_none_or(|w| w == cam.index()) {
                self.camera = Some(self.camera_of(&cam, global, &at)?);
                // the image takes the camera's aspect ratio (640 pixels wide)
                let aspect = match cam.projection() {
                    gltf::camera::Projection::Perspective(p) => p.aspect_ratio(),
                    gltf::camera::Projection::Orthographic(o) => Some(o.xmag() / o.ymag()),
                };
                if let Some(a) = aspect.filter(|a| a.is_finite() && *a > 0.0) {
                    let h = (640.0 / a).round().clamp(1.0, 16384.0) as u32;
                    (self.b.settings.width, self.b.settings.height) = (640, h);
                }
            }
        }
        // (the gltf crate's light() unwraps a light the document may not have)
        let light = self.doc.as_json().nodes[node.index()]
            .extensions
            .as_ref()
            .and_then(|e| e.khr_lights_punctual.as_ref())
            .map(|l| l.light.value());
        if let Some(k) = light {
            if k >= self.doc.lights().map_or(0, |l| l.len()) {
                return Err(self
                    .at(format!(
                        "/nodes/{}/extensions/KHR_lights_punctual/light",
                        node.index()
                    ))
                    .error(format!("no light {k}")));
            }
            if let Some(light) = node.light() {
                self.light(&light, global, &at)?;
            }
        }
        if let Some(mesh) = node.mesh() {
            let placements = self.instances(node, global)?;
            self.mesh(node, &mesh, &placements)?;
        }
        path.push(node.index());
        for child in node.children() {
            self.node(&child, global, wanted_camera, path)?;
        }
        path.pop();
        Ok(())
    }

    /// The places of a node's mesh: the node's own, or one per `EXT_mesh_gpu_instancing`
    /// instance (the node's transform times the instance's TRS).
    fn instances(&self, node: &gltf::Node, global: Mat4) -> Result<Vec<Mat4>, Error> {
        let Some(ext) = node.extension_value("EXT_mesh_gpu_instancing") else {
            return Ok(vec![global]);
        };
        let pointer = format!("/nodes/{}/extensions/EXT_mesh_gpu_instancing", node.index());
        let attrs = ext.get("attributes");
        let accessor = |name: &str| -> Result<Option<gltf::Accessor>, Error> {
            match attrs.and_then(|a| a.get(name)) {
                None => Ok(None),
                Some(v) => {
                    let i = v.as_u64().unwrap_or(u64::MAX) as usize;
                    self.doc.accessors().nth(i).map(Some).ok_or_else(|| {
                        self.at(format!("{pointer}/attributes/{name}"))
                            .error(format!("no accessor {v}"))
                    })
                }
            }
        };
        let f3 = [(DataType::F32, Dimensions::Vec3)];
        let f4 = [(DataType::F32, Dimensions::Vec4)];
        let read3 =
            |acc: Option<gltf::Accessor>, name: &str| -> Result<Option<Vec<[f32; 3]>>, Error> {
                let Some(acc) = acc else { return Ok(None) };
                self.check_accessor(&acc, &f3, &format!("{pointer}/attributes/{name}"))?;
                Ok(gltf::accessor::Iter::<[f32; 3]>::new(acc, |b| {
                    self.buffers.get(b.index()).map(|v| v.as_slice())
                })
                .map(|it| it.collect()))
            };
        let t = read3(accessor("TRANSLATION")?, "TRANSLATION")?;
        let s = read3(accessor("SCALE")?, "SCALE")?;
        let r = match accessor("ROTATION")? {
            None => None,
            Some(acc) => {
                self.check_accessor(&acc, &f4, &format!("{pointer}/attributes/ROTATION"))?;
                gltf::accessor::Iter::<[f32; 4]>::new(acc, |b| {
                    self.buffers.get(b.index()).map(|v| v.as_slice())
                })
                .map(|it| it.collect::<Vec<_>>())
            }
        };
        let n = [
            t.as_ref().map(Vec::len),
            r.as_ref().map(Vec::len),
            s.as_ref().map(Vec::len),
        ];
        let count = n.iter().flatten().copied().max().unwrap_or(0);
        if n.iter().flatten().any(|&k| k != count) {
            return Err(self
                .at(pointer)
                .error("the instance attributes have different counts"));
        }
        Ok((0..count)
            .map(|k| {
                let tr = t.as_ref().map_or(Vec3::ZERO, |v| Vec3::from(v[k]));
                let sc = s.as_ref().map_or(Vec3::ONE, |v| Vec3::from(v[k]));
                let ro = r
                    .as_ref()
                    .map_or(Quat::IDENTITY, |v| Quat::from_array(v[k]).normalize());
                global * Mat4::from_scale_rotation_translation(sc.into(), ro, tr.into())
            })
            .collect())
    }

    fn camera_of(
        &self,
        cam: &gltf::Camera,
        global: Mat4,
        at: &Location,
    ) -> Result<crate::camera::Camera, Error> {
        let eye = global.transform_point3a(Vec3::ZERO);
        let forward = global.transform_vector3a(Vec3::NEG_Z);
        let up = global.transform_vector3a(Vec3::Y);
        let bad = |e| at.error(format!("camera {}: {e:?}", cam.index()));
        // (the gltf crate's projection() unwraps the object its type names, which validation
        // does not ask for)
        let raw = &self.doc.as_json().cameras[cam.index()];
        let given = match raw.type_ {
            gltf::json::validation::Checked::Valid(gltf::json::camera::Type::Perspective) => {
                raw.perspective.is_some()
            }
            gltf::json::validation::Checked::Valid(gltf::json::camera::Type::Orthographic) => {
                raw.orthographic.is_some()
            }
            gltf::json::validation::Checked::Invalid => false,
        };
        if !given {
            return Err(self
                .at(format!("/cameras/{}", cam.index()))
                .error("the camera's type names a projection it does not give"));
        }
        match cam.projection() {
            gltf::camera::Projection::Perspective(p) => {
                let yfov = p.yfov();
                if !(yfov > 0.0 && yfov < std::f32::consts::PI) {
                    return Err(self
                        .at(format!("/cameras/{}/perspective/yfov", cam.index()))
                        .error(format!("yfov {yfov} must be between 0 and pi radians")));
                }
                let aspect = match p.aspect_ratio() {
                    Some(a) if a > 0.0 && a.is_finite() => a,
                    Some(a) => {
                        return Err(self
                            .at(format!("/cameras/{}/perspective/aspectRatio", cam.index()))
                            .error(format!("aspectRatio {a} must be above 0")))
                    }
                    None => self.b.settings.width as f32 / self.b.settings.height as f32,
                };
                let hfov = 2.0 * ((yfov * 0.5).tan() * aspect).atan();
                if !(hfov < std::f32::consts::PI) {
                    return Err(self
                        .at(format!("/cameras/{}/perspective", cam.index()))
                        .error(format!(
                            "yfov {yfov} at aspectRatio {aspect} is 180 degrees wide or more"
                        )));
                }
                crate::camera::Camera::look_at(eye, eye + forward, up, hfov.to_degrees())
                    .map_err(bad)
            }
            gltf::camera::Projection::Orthographic(o) => {
                let (xmag, ymag) = (o.xmag().abs(), o.ymag().abs());
                if !(xmag > 0.0 && ymag > 0.0 && xmag.is_finite() && ymag.is_finite()) {
                    return Err(self
                        .at(format!("/cameras/{}/orthographic", cam.index()))
                        .error(format!("xmag {xmag} and ymag {ymag} must be above 0")));
                }
                let mut c =
                    crate::camera::Camera::look_at(eye, eye + forward, up, 60.0).map_err(bad)?;
                c.projection = crate::camera::Projection::Orthographic { half_width: xmag };
                Ok(c)
            }
        }
    }

    fn light(
        &mut self,
        light: &gltf::khr_lights_punctual::Light,
        global: Mat4,
        at: &Location,
    ) -> Result<(), Error> {
        let color = Color::from(light.color()).max(Color::ZERO);
        let power = light.intensity();
        if !(power >= 0.0 && power.is_finite() && color.is_finite()) {
            return Err(self
                .at(format!(
                    "/extensions/KHR_lights_punctual/lights/{}",
                    light.index()
                ))
                .error(format!("intensity {power} must be finite and not below 0")));
        }
        let intensity = color * (power / LUMENS_PER_WATT);
        let position = global.transform_point3a(Vec3::ZERO);
        let dir = global.transform_vector3a(Vec3::NEG_Z).normalize_or_zero();
        if dir == Vec3::ZERO {
            return Err(at.error("the light's node transform has no direction"));
        }
        let spec = match light.kind() {
            gltf::khr_lights_punctual::Kind::Point => LightSpec::Point {
                position,
                intensity,
                falloff: crate::light::Falloff::InverseSquare,
                body: None,
            },
            gltf::khr_lights_punctual::Kind::Directional => LightSpec::Directional {
                direction: dir,
                radiance: intensity,
            },
            gltf::khr_lights_punctual::Kind::Spot {
                inner_cone_angle,
                outer_cone_angle,
            } => {
                let outer = outer_cone_angle.to_degrees().clamp(0.01, 90.0);
                let inner = inner_cone_angle.to_degrees().clamp(0.0, outer);
                LightSpec::Spot {
                    position,
                    look_at: position + dir,
                    intensity,
                    falloff: crate::light::Falloff::InverseSquare,
                    angle: outer,
                    soft_edge: outer - inner,
                    edge: crate::light::SpotEdge::Smooth,
                    pattern: None,
                }
            }
        };
        self.b.light(spec, at)?;
        self.lights += 1;
        Ok(())
    }

    /// Every primitive of a node's mesh, placed at each of `placements`.
    fn mesh(
        &mut self,
        node: &gltf::Node,
        mesh: &gltf::Mesh,
        placements: &[Mat4],
    ) -> Result<(), Error> {
        let skin = node.skin();
        let weights = node.weights().or(mesh.weights());
        for prim in mesh.primitives() {
            let pointer = format!("/meshes/{}/primitives/{}", mesh.index(), prim.index());
            let at = self.at(pointer.clone());
            match prim.mode() {
                gltf::mesh::Mode::Triangles
                | gltf::mesh::Mode::TriangleStrip
                | gltf::mesh::Mode::TriangleFan => {}
                other => {
                    self.b.warn(format!(
                        "{at}: a primitive of {other:?} is skipped (raydiant renders surfaces)"
                    ));
                    continue;
                }
            }
            // the same primitive under the same skin and weights is the same mesh, wherever a
            // node places it (a skinned mesh does not move with its node)
            let key = MeshKey {
                mesh: mesh.index(),
                primitive: prim.index(),
                skin: skin.as_ref().map(|s| s.index()),
                weights: weights.map_or(Vec::new(), |w| w.iter().map(|x| x.to_bits()).collect()),
            };
            let cached = self.meshes.get(&key).copied();
            let (id, has_colors, local) = match cached {
                Some((id, bounds)) => {
                    let colors = prim.get(&gltf::Semantic::Colors(0)).is_some();
                    (id, colors, bounds)
                }
                None => {
                    let mut data = self.primitive(&prim, &pointer, weights)?;
                    if let Some(s) = &skin {
                        self.skin(s, &prim, &pointer, &mut data)?;
                    }
                    let has_colors = !data.colors.is_empty();
                    let bounds = crate::math::Aabb::from_points(
                        data.positions.iter().map(|p| Vec3::from(*p)),
                    );
                    let id = self.b.mesh(data, Vec::new(), &at)?;
                    self.meshes.insert(key, (id, bounds));
                    (id, has_colors, bounds)
                }
            };
            let material = self.material(prim.material(), has_colors)?;
            // a skinned mesh is placed by its joints, not by its node
            let skinned = skin.is_some();
            for &m in placements {
                let m = if skinned { Mat4::IDENTITY } else { m };
                let mut o = ObjectSpec::mesh(id).with_material(material.id);
                if m != Mat4::IDENTITY {
                    let t = Transform::new(glam::Affine3A::from_mat4(m)).ok_or_else(|| {
                        at.error("the node's transform is singular (a scale of 0)")
                    })?;
                    o = o.with_transform(t);
                }
                o.alpha = material.alpha.clone();
                self.placed += 1;
                if self.placed > MAX_PLACEMENTS {
                    return Err(at.error(format!(
                        "the model places more than {MAX_PLACEMENTS} meshes"
                    )));
                }
                self.b.object(o, &at)?;
                self.bounds = self
                    .bounds
                    .union(local.transformed(&glam::Affine3A::from_mat4(m)));
            }
        }
        Ok(())
    }

    /// A primitive's vertices and triangles (morph targets applied at `weights`).
    fn primitive(
        &mut self,
        prim: &gltf::Primitive,
        pointer: &str,
        weights: Option<&[f32]>,
    ) -> Result<MeshData, Error> {
        use DataType::{F32, U16, U32, U8};
        use Dimensions::{Scalar, Vec2 as V2, Vec3 as V3, Vec4 as V4};
        let attr = |name: &str| format!("{pointer}/attributes/{name}");
        let positions_acc = prim.get(&gltf::Semantic::Positions).ok_or_else(|| {
            self.at(format!("{pointer}/attributes"))
                .error("the primitive has no POSITION")
        })?;
        self.check_accessor(&positions_acc, &[(F32, V3)], &attr("POSITION"))?;
        let checks: [(gltf::Semantic, Types, &str); 7] = [
            (gltf::Semantic::Normals, &[(F32, V3)], "NORMAL"),
            (gltf::Semantic::Tangents, &[(F32, V4)], "TANGENT"),
            (
                gltf::Semantic::TexCoords(0),
                &[(F32, V2), (U8, V2), (U16, V2)],
                "TEXCOORD_0",
            ),
            (
                gltf::Semantic::TexCoords(1),
                &[(F32, V2), (U8, V2), (U16, V2)],
                "TEXCOORD_1",
            ),
            (
                gltf::Semantic::Colors(0),
                &[
                    (F32, V3),
                    (U8, V3),
                    (U16, V3),
                    (F32, V4),
                    (U8, V4),
                    (U16, V4),
                ],
                "COLOR_0",
            ),
            (
                gltf::Semantic::Joints(0),
                &[(U8, V4), (U16, V4)],
                "JOINTS_0",
            ),
            (
                gltf::Semantic::Weights(0),
                &[(F32, V4), (U8, V4), (U16, V4)],
                "WEIGHTS_0",
            ),
        ];
        let n = positions_acc.count();
        for (sem, types, name) in checks {
            if let Some(acc) = prim.get(&sem) {
                self.check_accessor(&acc, types, &attr(name))?;
                if acc.count() != n {
                    return Err(self
                        .at(attr(name))
                        .error(format!("{} values for {n} vertices", acc.count())));
                }
            }
        }
        if let Some(idx) = prim.indices() {
            self.check_accessor(
                &idx,
                &[(U8, Scalar), (U16, Scalar), (U32, Scalar)],
                &format!("{pointer}/indices"),
            )?;
        }
        for (k, target) in prim.morph_targets().enumerate() {
            for (acc, name) in [
                (target.positions(), "POSITION"),
                (target.normals(), "NORMAL"),
                (target.tangents(), "TANGENT"),
            ] {
                if let Some(acc) = acc {
                    let p = format!("{pointer}/targets/{k}/{name}");
                    self.check_accessor(&acc, &[(F32, V3)], &p)?;
                    if acc.count() != n {
                        return Err(self
                            .at(p)
                            .error(format!("{} values for {n} vertices", acc.count())));
                    }
                }
            }
        }
        let buffers = &self.buffers;
        let reader = prim.reader(|b| buffers.get(b.index()).map(|v| v.as_slice()));
        let mut positions: Vec<[f32; 3]> = reader
            .read_positions()
            .map(|it| it.collect())
            .unwrap_or_default();
        let mut normals: Vec<[f32; 3]> = reader
            .read_normals()
            .map(|it| it.collect())
            .unwrap_or_default();
        let mut tangents: Vec<[f32; 4]> = reader
            .read_tangents()
            .map(|it| it.collect())
            .unwrap_or_default();
        // morph targets at their weights (the node's, else the mesh's, else 0)
        for (k, (dp, dn, dt)) in reader.read_morph_targets().enumerate() {
            let w = weights.and_then(|w| w.get(k)).copied().unwrap_or(0.0);
            if w == 0.0 {
                continue;
            }
            if let Some(dp) = dp {
                for (p, d) in positions.iter_mut().zip(dp) {
                    *p = (Vec3::from(*p) + Vec3::from(d) * w).to_array();
                }
            }
            if let Some(dn) = dn {
                for (p, d) in normals.iter_mut().zip(dn) {
                    *p = (Vec3::from(*p) + Vec3::from(d) * w).to_array();
                }
            }
            if let Some(dt) = dt {
                for (p, d) in tangents.iter_mut().zip(dt) {
                    let t = Vec3::from_slice(&p[..3]) + Vec3::from(d) * w;
                    *p = [t.x, t.y, t.z, p[3]];
                }
            }
        }
        if positions.iter().flatten().any(|v| !v.is_finite()) {
            return Err(self
                .at(attr("POSITION"))
                .error("a vertex position is not finite"));
        }
        let flip = |uv: [f32; 2]| [uv[0], 1.0 - uv[1]];
        let uvs = reader
            .read_tex_coords(0)
            .map(|it| it.into_f32().map(flip).collect())
            .unwrap_or_default();
        let uvs1 = reader
            .read_tex_coords(1)
            .map(|it| it.into_f32().map(flip).collect())
            .unwrap_or_default();
        let colors = reader
            .read_colors(0)
            .map(|it| it.into_rgba_f32().collect())
            .unwrap_or_default();
        let list: Vec<u32> = match reader.read_indices() {
            Some(it) => it.into_u32().collect(),
            None => (0..n as u32).collect(),
        };
        if let Some(&bad) = list.iter().find(|&&i| i as usize >= n) {
            return Err(self
                .at(format!("{pointer}/indices"))
                .error(format!("index {bad} is past the {n} vertices")));
        }
        let indices: Vec<[u32; 3]> = match prim.mode() {
            gltf::mesh::Mode::TriangleStrip => (0..list.len().saturating_sub(2))
                .map(|i| {
                    // every other triangle turned back, so all face the same way
                    if i % 2 == 0 {
                        [list[i], list[i + 1], list[i + 2]]
                    } else {
                        [list[i], list[i + 2], list[i + 1]]
                    }
                })
                .collect(),
            gltf::mesh::Mode::TriangleFan => (1..list.len().saturating_sub(1))
                .map(|i| [list[i], list[i + 1], list[0]])
                .collect(),
            _ => list.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect(),
        };
        // normals: given, else the flat ones (the spec: "flat normals"); tangents: given, else
        // from the uv (per triangle, where the mesh is shaded)
        Ok(MeshData {
            positions,
            indices,
            normals,
            uvs,
            uvs1,
            colors,
            tangents,
            materials: Vec::new(),
        })
    }

    /// Poses a skinned primitive: each vertex by the sum over its joints of
    /// `weight global(joint) inverse_bind(joint)`.
    fn skin(
        &mut self,
        skin: &gltf::Skin,
        prim: &gltf::Primitive,
        pointer: &str,
        data: &mut MeshData,
    ) -> Result<(), Error> {
        let at = self.at(format!("/skins/{}", skin.index()));
        let joints: Vec<usize> = skin.joints().map(|j| j.index()).collect();
        let mut ibm = vec![Mat4::IDENTITY; joints.len()];
        if let Some(acc) = skin.inverse_bind_matrices() {
            self.check_accessor(
                &acc,
                &[(DataType::F32, Dimensions::Mat4)],
                &format!("/skins/{}/inverseBindMatrices", skin.index()),
            )?;
            if acc.count() < joints.len() {
                return Err(at.error("fewer inverse bind matrices than joints"));
            }
            let buffers = &self.buffers;
            let r = skin.reader(|b| buffers.get(b.index()).map(|v| v.as_slice()));
            if let Some(it) = r.read_inverse_bind_matrices() {
                for (m, x) in ibm.iter_mut().zip(it) {
                    *m = Mat4::from_cols_array_2d(&x);
                }
            }
        }
        // each joint's global transform in the pose the nodes give (worked out once a model)
        if self.globals.is_none() {
            self.globals = Some(self.node_globals());
        }
        let globals = self.globals.as_deref().unwrap_or_default();
        let mats: Vec<Mat4> = joints
            .iter()
            .zip(&ibm)
            .map(|(&j, b)| globals.get(j).copied().unwrap_or(Mat4::IDENTITY) * *b)
            .collect();
        let buffers = &self.buffers;
        let reader = prim.reader(|b| buffers.get(b.index()).map(|v| v.as_slice()));
        let (Some(jr), Some(wr)) = (reader.read_joints(0), reader.read_weights(0)) else {
            return Err(self
                .at(format!("{pointer}/attributes"))
                .error("a skinned primitive needs JOINTS_0 and WEIGHTS_0"));
        };
        for (v, (j, w)) in jr.into_u16().zip(wr.into_f32()).enumerate() {
            let mut m = Mat4::ZERO;
            for k in 0..4 {
                let ji = j[k] as usize;
                if w[k] == 0.0 {
                    continue;
                }
                let jm = mats.get(ji).ok_or_else(|| {
                    self.at(format!("{pointer}/attributes/JOINTS_0"))
                        .error(format!(
                            "joint {ji} of vertex {v}: the skin has {}",
                            mats.len()
                        ))
                })?;
                m += *jm * w[k];
            }
            if m == Mat4::ZERO {
                m = Mat4::IDENTITY;
            }
            if let Some(p) = data.positions.get_mut(v) {
                *p = m.transform_point3a(Vec3::from(*p)).to_array();
            }
            let nm = glam::Mat3A::from_mat4(m).inverse().transpose();
            if let Some(n) = data.normals.get_mut(v) {
                *n = (nm * Vec3::from(*n)).normalize_or_zero().to_array();
            }
            if let Some(t) = data.tangents.get_mut(v) {
                let d = m.transform_vector3a(Vec3::from_slice(&t[..3]));
                *t = [d.x, d.y, d.z, t[3]];
            }
        }
        if data.positions.iter().flatten().any(|x| !x.is_finite()) {
            return Err(at.error("the skin poses a vertex at a point that is not finite"));
        }
        Ok(())
    }

    /// Every node's global transform (nodes not in a scene's tree keep their own).
    fn node_globals(&self) -> Vec<Mat4> {
        let nodes: Vec<gltf::Node> = self.doc.nodes().collect();
        let mut parent = vec![None; nodes.len()];
        for n in &nodes {
            for c in n.children() {
                if c.index() < parent.len() && c.index() != n.index() {
                    parent[c.index()] = Some(n.index());
                }
            }
        }
        (0..nodes.len())
            .map(|i| {
                let mut m = Mat4::IDENTITY;
                let mut k = Some(i);
                let mut steps = 0;
                while let (Some(j), true) = (k, steps < nodes.len()) {
                    m = Mat4::from_cols_array_2d(&nodes[j].transform().matrix()) * m;
                    k = parent[j];
                    steps += 1;
                }
                m
            })
            .collect()
    }

    /// The builder texture of a glTF texture reference, read as `read`.
    fn texture(&mut self, info: &TexInfo, read: Read) -> Result<TextureRef, Error> {
        let bits = |x: f32| x.to_bits();
        let tbits = info.transform.map_or([0; 5], |(o, r, s)| {
            [bits(o[0]), bits(o[1]), bits(r), bits(s[0]), bits(s[1])]
        });
        let key = (info.index, info.set, tbits, read);
        if let Some(t) = self.textures.get(&key) {
            return Ok(t.clone());
        }
        let at = self.at(info.pointer.clone());
        let tex = self
            .doc
            .textures()
            .nth(info.index)
            .ok_or_else(|| at.error(format!("no texture {}", info.index)))?;
        if info.set > 1 {
            return Err(at.error(format!(
                "texCoord {}: raydiant reads TEXCOORD_0 and TEXCOORD_1",
                info.set
            )));
        }
        let image = tex.source();
        let (file, bytes) = match self.images.get(&image.index()) {
            Some(x) => x.clone(),
            None => {
                let x = self.image(&image)?;
                self.images.insert(image.index(), x.clone());
                x
            }
        };
        let sampler = tex.sampler();
        let wrap = |w: gltf::texture::WrappingMode| match w {
            gltf::texture::WrappingMode::ClampToEdge => Wrap::Clamp,
            gltf::texture::WrappingMode::MirroredRepeat => Wrap::Mirror,
            gltf::texture::WrappingMode::Repeat => Wrap::Repeat,
        };
        let mut transform = Affine2::from_mat2_translation(Mat2::IDENTITY, Vec2::ZERO);
        if let Some((o, r, s)) = info.transform {
            if !(o.iter().chain(&s).all(|v| v.is_finite()) && r.is_finite()) {
                return Err(at.error("KHR_texture_transform: values must be finite"));
            }
            transform = uv_transform(o, r, s);
        }
        let mapping = Mapping {
            set: info.set as u8,
            transform,
            wrap: [wrap(sampler.wrap_s()), wrap(sampler.wrap_t())],
            nearest: sampler.mag_filter() == Some(gltf::texture::MagFilter::Nearest),
        };
        let spec = TextureSpec::Image {
            file,
            bytes,
            mapping,
            alpha: read == Read::Alpha,
            encoding: crate::scene::builder::ImageEncoding::ByUse,
        };
        let id = self.b.texture(None, spec, &at)?;
        let r = TextureRef::Id(id);
        self.textures.insert(key, r.clone());
        Ok(r)
    }

    /// An image's file, or its bytes (a buffer view's or a data URI's) under a name that says
    /// where it is and what it is.
    fn image(&mut self, image: &gltf::Image) -> Result<ImageSource, Error> {
        let pointer = format!("/images/{}", image.index());
        let at = self.at(pointer.clone());
        let ext = |mime: &str| match mime {
            "image/jpeg" => "jpg",
            "image/png" => "png",
            _ => "img",
        };
        let file = self.file.clone();
        let name = |e: &str| PathBuf::from(format!("{}#{pointer}.{e}", file.display()));
        // (the gltf crate's source() unwraps what validation leaves open: an image in a
        // buffer view without its mimeType, an image with neither a view nor a URI)
        let raw = &self.doc.as_json().images[image.index()];
        match (&raw.buffer_view, &raw.uri) {
            (None, None) => return Err(at.error("the image has neither a bufferView nor a uri")),
            (Some(v), _) if raw.mime_type.is_none() => {
                let view = self
                    .doc
                    .views()
                    .nth(v.value())
                    .ok_or_else(|| at.error(format!("no buffer view {}", v.value())))?;
                let bytes = self.view_bytes(&view)?.to_vec();
                return Ok((name("img"), Some(Arc::new(bytes))));
            }
            _ => {}
        }
        Ok(match image.source() {
            gltf::image::Source::View { view, mime_type } => {
                let bytes = self.view_bytes(&view)?.to_vec();
                (name(ext(mime_type)), Some(Arc::new(bytes)))
            }
            gltf::image::Source::Uri { uri, mime_type } if uri.starts_with("data:") => {
                let mime = mime_type
                    .or_else(|| uri.strip_prefix("data:").and_then(|r| r.split(';').next()))
                    .unwrap_or("");
                let bytes = self.read_uri(uri, &at, "image")?;
                (name(ext(mime)), Some(Arc::new(bytes)))
            }
            gltf::image::Source::Uri { uri, .. } => (self.uri_path(uri, &at)?, None),
        })
    }

    /// The builder material of a glTF material (or the default one), and the cut-out its
    /// alpha mode makes.
    fn material(&mut self, m: gltf::Material, vertex_colors: bool) -> Result<MadeMaterial, Error> {
        let key = (m.index(), vertex_colors);
        if let Some(made) = self.materials.get(&key) {
            return Ok(made.clone());
        }
        let base = match m.index() {
            Some(i) => format!("/materials/{i}"),
            None => "/materials".to_string(),
        };
        let at = self.at(base.clone());
        let pbr = m.pbr_metallic_roughness();
        let mut g = MetalRoughSpec::default();
        let factor = pbr.base_color_factor();
        let rgb = Color::new(factor[0], factor[1], factor[2]);
        let unit = |x: f32, what: &str| -> Result<f32, Error> {
            if (0.0..=1.0).contains(&x) {
                Ok(x)
            } else {
                Err(at.error(format!("{what} {x} must be between 0 and 1")))
            }
        };
        if !rgb.is_finite() || rgb.min_element() < 0.0 || rgb.max_element() > 1.0 {
            return Err(at.error(format!(
                "baseColorFactor {factor:?} must lie between 0 and 1"
            )));
        }
        let alpha_factor = unit(factor[3], "baseColorFactor's alpha")?;
        // base colour: factor x texture x vertex colour
        let mut color = Input::Value(rgb);
        let mut alpha = Input::scalar(alpha_factor);
        if let Some(info) = pbr.base_color_texture() {
            let info = TexInfo::of(
                &info,
                format!("{base}/pbrMetallicRoughness/baseColorTexture"),
            );
            let t = self.texture(&info, Read::Color)?;
            color = self.product(Input::Texture(t), color, &at)?;
            if m.alpha_mode() != gltf::material::AlphaMode::Opaque {
                let a = self.texture(&info, Read::Alpha)?;
                alpha = self.product(Input::Texture(a), alpha, &at)?;
            }
        }
        if vertex_colors {
            let vc = self
                .b
                .texture(None, TextureSpec::VertexColor { alpha: false }, &at)?;
            color = self.product(Input::Texture(TextureRef::Id(vc)), color, &at)?;
            if m.alpha_mode() != gltf::material::AlphaMode::Opaque {
                let va = self
                    .b
                    .texture(None, TextureSpec::VertexColor { alpha: true }, &at)?;
                alpha = self.product(Input::Texture(TextureRef::Id(va)), alpha, &at)?;
            }
        }
        let metallic = unit(pbr.metallic_factor(), "metallicFactor")?;
        let roughness = unit(pbr.roughness_factor(), "roughnessFactor")?;
        let (mut metal_in, mut rough_in) = (Input::scalar(metallic), Input::scalar(roughness));
        if let Some(info) = pbr.metallic_roughness_texture() {
            let info = TexInfo::of(
                &info,
                format!("{base}/pbrMetallicRoughness/metallicRoughnessTexture"),
            );
            let t = self.texture(&info, Read::Data)?;
            metal_in = self.channel(&t, 2, metal_in, &at)?;
            rough_in = self.channel(&t, 1, rough_in, &at)?;
        }
        g.metallic = metal_in;
        let mut spec = MaterialSpec::new(ModelSpec::Plastic);
        spec.roughness = rough_in;
        if let Some(n) = m.normal_texture() {
            let tt = n
                .extension_value("KHR_texture_transform")
                .map(json_transform);
            let info = TexInfo {
                index: n.texture().index(),
                set: tt.and_then(|t| t.1).unwrap_or(n.tex_coord()),
                transform: tt.map(|t| t.0),
                pointer: format!("{base}/normalTexture"),
            };
            spec.normal_map = Some(self.texture(&info, Read::Data)?);
            spec.normal_scale = n.scale();
            if !spec.normal_scale.is_finite() {
                return Err(self
                    .at(format!("{base}/normalTexture/scale"))
                    .error(format!("scale {} must be finite", spec.normal_scale)));
            }
        }
        // emission: factor x strength x texture
        let strength = m.emissive_strength().unwrap_or(1.0);
        let emissive = Color::from(m.emissive_factor()) * strength;
        if !emissive.is_finite() || emissive.min_element() < 0.0 {
            return Err(at.error(format!(
                "emissiveFactor {:?} times emissive strength {strength} must be finite and not below 0",
                m.emissive_factor()
            )));
        }
        spec.emission = emissive;
        if let Some(info) = m.emissive_texture() {
            if emissive != Color::ZERO {
                let info = TexInfo::of(&info, format!("{base}/emissiveTexture"));
                spec.emission_texture = Some(self.texture(&info, Read::Color)?);
            }
        }
        // KHR_materials_ior, _specular, _transmission, _volume
        if let Some(ior) = m.ior() {
            if !(ior >= 1.0 && ior.is_finite()) {
                return Err(self
                    .at(format!("{base}/extensions/KHR_materials_ior/ior"))
                    .error(format!("ior {ior} must be at least 1")));
            }
            spec.classic.ior = ior;
        }
        if let Some(s) = m.specular() {
            let p = format!("{base}/extensions/KHR_materials_specular");
            let w = s.specular_factor();
            let c = Color::from(s.specular_color_factor());
            if !((0.0..=1.0).contains(&w) && c.is_finite()) || c.min_element() < 0.0 {
                return Err(self.at(p).error(format!(
                    "specularFactor {w} must be between 0 and 1, specularColorFactor {:?} not below 0",
                    s.specular_color_factor()
                )));
            }
            g.specular = Input::scalar(w);
            if let Some(info) = s.specular_texture() {
                let t = self.texture(
                    &TexInfo::of(&info, format!("{p}/specularTexture")),
                    Read::Alpha,
                )?;
                g.specular = self.product(Input::Texture(t), g.specular, &at)?;
            }
            g.specular_color = Input::Value(c);
            if let Some(info) = s.specular_color_texture() {
                let t = self.texture(
                    &TexInfo::of(&info, format!("{p}/specularColorTexture")),
                    Read::Color,
                )?;
                g.specular_color = self.product(Input::Texture(t), g.specular_color, &at)?;
            }
        }
        if let Some(t) = m.transmission() {
            let p = format!("{base}/extensions/KHR_materials_transmission");
            let f = t.transmission_factor();
            if !(0.0..=1.0).contains(&f) {
                return Err(self
                    .at(p)
                    .error(format!("transmissionFactor {f} must be between 0 and 1")));
            }
            g.transmission = Input::scalar(f);
            if let Some(info) = t.transmission_texture() {
                let tx = self.texture(
                    &TexInfo::of(&info, format!("{p}/transmissionTexture")),
                    Read::Data,
                )?;
                g.transmission = self.channel(&tx, 0, g.transmission, &at)?;
            }
        }
        if let Some(v) = m.volume() {
            g.volume = v.thickness_factor() > 0.0;
            // Beer's law inside: attenuationColor is what is left after attenuationDistance,
            // so sigma = -ln(color) / distance
            let (c, d) = (Color::from(v.attenuation_color()), v.attenuation_distance());
            if !(d > 0.0) || !c.is_finite() || c.min_element() < 0.0 || c.max_element() > 1.0 {
                return Err(self
                    .at(format!("{base}/extensions/KHR_materials_volume"))
                    .error(format!(
                        "attenuationDistance {d} must be above 0 and attenuationColor {:?} between 0 and 1",
                        v.attenuation_color()
                    )));
            }
            if g.volume && d.is_finite() && c != Color::ONE {
                let ln = |x: f32| -(x.max(1e-6)).ln() / d;
                spec.absorption = Some(Color::new(ln(c.x), ln(c.y), ln(c.z)));
            }
        }
        // KHR_materials_clearcoat, from its JSON
        if let Some(cc) = m.extension_value("KHR_materials_clearcoat") {
            let p = format!("{base}/extensions/KHR_materials_clearcoat");
            let num = |k: &str| cc.get(k).and_then(|v| v.as_f64()).map(|v| v as f32);
            let c = num("clearcoatFactor").unwrap_or(0.0);
            let r = num("clearcoatRoughnessFactor").unwrap_or(0.0);
            if !(0.0..=1.0).contains(&c) || !(0.0..=1.0).contains(&r) {
                return Err(self.at(p).error(format!(
                    "clearcoatFactor {c} and clearcoatRoughnessFactor {r} must be between 0 and 1"
                )));
            }
            g.clearcoat = Input::scalar(c);
            g.clearcoat_roughness = Input::scalar(r);
            if let Some(v) = cc.get("clearcoatTexture") {
                let info = TexInfo::from_json(v, format!("{p}/clearcoatTexture"), &self.file)?;
                let t = self.texture(&info, Read::Data)?;
                g.clearcoat = self.channel(&t, 0, g.clearcoat, &at)?;
            }
            if let Some(v) = cc.get("clearcoatRoughnessTexture") {
                let info =
                    TexInfo::from_json(v, format!("{p}/clearcoatRoughnessTexture"), &self.file)?;
                let t = self.texture(&info, Read::Data)?;
                g.clearcoat_roughness = self.channel(&t, 1, g.clearcoat_roughness, &at)?;
            }
            if cc.get("clearcoatNormalTexture").is_some() {
                self.b.warn(format!(
                    "{}: the clear coat's own normal map is not read: the coat follows the base's normal",
                    self.at(format!("{p}/clearcoatNormalTexture"))
                ));
            }
        }
        spec.model = ModelSpec::MetallicRoughness(Box::new(g));
        spec.color = Some(color);
        let id = self.b.material(None, spec, &at)?;
        // the cut-out
        let alpha = match m.alpha_mode() {
            gltf::material::AlphaMode::Opaque => None,
            gltf::material::AlphaMode::Blend => match alpha {
                Input::Value(c) if c.x >= 1.0 => None,
                a => Some(a),
            },
            gltf::material::AlphaMode::Mask => {
                let cutoff = m.alpha_cutoff().unwrap_or(0.5);
                if !(cutoff >= 0.0 && cutoff.is_finite()) {
                    return Err(self
                        .at(format!("{base}/alphaCutoff"))
                        .error(format!("alphaCutoff {cutoff} must be a number not below 0")));
                }
                match alpha {
                    Input::Value(c) => (c.x < cutoff).then(|| Input::scalar(0.0)),
                    a => {
                        let t = self.b.texture(
                            None,
                            TextureSpec::Threshold { input: a, cutoff },
                            &at,
                        )?;
                        Some(Input::Texture(TextureRef::Id(t)))
                    }
                }
            }
        };
        let made = MadeMaterial { id, alpha };
        self.materials.insert(key, made.clone());
        Ok(made)
    }

    /// `a b`: a value where both are, else a product texture (a factor of 1 drops out).
    fn product(&mut self, a: Input, b: Input, at: &Location) -> Result<Input, Error> {
        Ok(match (a, b) {
            (Input::Value(x), Input::Value(y)) => Input::Value(x * y),
            (t, Input::Value(y)) | (Input::Value(y), t) if y == Color::ONE => t,
            (a, b) => {
                let id = self.b.texture(None, TextureSpec::Scale { a, b }, at)?;
                Input::Texture(TextureRef::Id(id))
            }
        })
    }

    /// Channel `k` of texture `t`, times `factor`.
    fn channel(
        &mut self,
        t: &TextureRef,
        k: u8,
        factor: Input,
        at: &Location,
    ) -> Result<Input, Error> {
        let id = self.b.texture(
            None,
            TextureSpec::Channel {
                texture: t.clone(),
                channel: k,
            },
            at,
        )?;
        self.product(Input::Texture(TextureRef::Id(id)), factor, at)
    }
}

/// The default sky: a blue-white zenith over a grey horizon and a darker ground, 64 x 32
/// (an environment, so the path tracer samples it as a light).
fn default_sky() -> crate::image_io::Image {
    let (w, h) = (64u32, 32u32);
    let mut pixels = Vec::with_capacity((w * h) as usize);
    for y in 0..h {
        // v from 0 at the zenith to 1 at the nadir: elevation from +90 to -90 degrees
        let elev = (0.5 - (y as f32 + 0.5) / h as f32) * std::f32::consts::PI;
        let s = elev.sin();
        let c = if s >= 0.0 {
            let t = s.powf(0.5);
            Color::new(0.9, 0.9, 0.9) * (1.0 - t) + Color::new(0.55, 0.7, 1.0) * t
        } else {
            Color::new(0.35, 0.33, 0.3)
        };
        for _ in 0..w {
            pixels.push(c.to_array());
        }
    }
    crate::image_io::Image {
        width: w,
        height: h,
        pixels,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_become_json_pointers() {
        assert_eq!(
            json_pointer("meshes[0].primitives[1].attributes[\"NORMAL\"]"),
            ("/meshes/0/primitives/1/attributes/NORMAL".into(), None)
        );
        assert_eq!(
            json_pointer("nodes[3].mesh = \"7\""),
            ("/nodes/3/mesh".into(), Some("\"7\"".into()))
        );
        assert_eq!(json_pointer("a/b[\"c~d\"]").0, "/a~1b/c~0d");
    }

    #[test]
    fn a_texture_transform_looks_up_what_gltf_would() {
        // glTF: the uv (u, v_gltf) transformed by T R S, then looked up with v down.
        // raydiant: the stored uv is (u, 1 - v_gltf), looked up with v up.
        let (o, r, s) = ([0.25, 0.1], 0.3f32, [2.0, 0.5]);
        let m = uv_transform(o, r, s);
        for (u, v) in [(0.1f32, 0.2f32), (0.7, 0.9), (0.5, 0.5)] {
            let (sn, cs) = r.sin_cos();
            let (su, sv) = (u * s[0], v * s[1]);
            // rows [[c, s], [-s, c]]
            let gu = cs * su + sn * sv + o[0];
            let gv = -sn * su + cs * sv + o[1];
            let ours = m.transform_point2(Vec2::new(u, 1.0 - v));
            assert!(
                (ours - Vec2::new(gu, 1.0 - gv)).length() < 1e-5,
                "{ours} vs ({gu}, {})",
                1.0 - gv
            );
        }
    }
}
