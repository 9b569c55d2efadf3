//! Mitsuba 3's XML scenes, read onto the scene builder (a first part of the format: what
//! Bitterli's scenes in their Mitsuba versions use most).
//!
//! - `<scene version>`; `<default name value>` and `$name` in any attribute, overridden by the
//!   caller's parameters (Mitsuba's `-D name=value`); `id` and `<ref id>` for BSDFs.
//! - `<transform name="to_world">` of `translate`, `scale`, `rotate` (an axis and degrees),
//!   `matrix` (16 values, by rows) and `lookat`, applied in the order written.
//! - Values: `float`, `integer`, `boolean`, `string`, `rgb`, `point`, `vector`, and a
//!   `spectrum` of one value.
//! - `integrator` `path` and `direct` (`max_depth`: Mitsuba's 2 is raydiant's 1, direct
//!   light), `ptracer` (the light tracer); `sensor` `perspective` (`fov`, `fov_axis`) with its
//!   `sampler` (`sample_count`, `seed`) and `hdrfilm` (`width`, `height`, `rfilter` `box`,
//!   `tent`, `gaussian`).
//! - BSDFs: `diffuse`, `conductor` and `roughconductor` (GGX; `material` by symbol, or `eta`
//!   and `k`), `dielectric`, `roughdielectric` and `thindielectric` (`int_ior`, `ext_ior` by
//!   value or Mitsuba's names), `twosided` (raydiant's opaque models shade both sides).
//! - Shapes: `rectangle`, `cube`, `sphere`, `disk`, `obj`, `ply`, each with its `to_world`, a
//!   BSDF (nested or by `ref`) and an `area` emitter (`radiance`); emitters `point`,
//!   `directional` and `constant`.
//!
//! Anything else is an error at its element (line and column) that says it is not read yet,
//! as the pbrt importer reports what it does not read.

use super::builder::{
    Classic, ImageEncoding, Input, LightSpec, MaterialId, MaterialSpec, ModelSpec, ObjectRef,
    ObjectSpec, PatternSpec, SceneBuilder, TextureRef, TextureSpec,
};
use super::Scene;
use crate::error::{Error, Location};
use crate::material::Metal;
use crate::math::{Color, Transform, Vec3};
use crate::shape::{Cuboid, Cylinder, Disk, Quad, Shape, Sphere};
use crate::texture::Wrap;
use glam::{Affine3A, Mat4};
use roxmltree::Node;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Whether `path` names a Mitsuba scene (`.xml`).
pub fn is_mitsuba(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.to_string_lossy().eq_ignore_ascii_case("xml"))
}

/// Reads a Mitsuba 3 scene, with `params` (name, value) over its `<default>`s.
pub fn load_mitsuba(path: &Path, params: &[(String, String)]) -> Result<Scene, Error> {
    mitsuba_builder(path, params)?.build()
}

/// Reads a Mitsuba 3 scene onto a builder.
pub fn mitsuba_builder(path: &Path, params: &[(String, String)]) -> Result<SceneBuilder, Error> {
    read_mitsuba(path, params, false)
}

/// [`mitsuba_builder`] keeping each mesh's data in the builder, for
/// [`SceneBuilder::write_toml`] (`convert`).
pub fn mitsuba_builder_keeping_meshes(
    path: &Path,
    params: &[(String, String)],
) -> Result<SceneBuilder, Error> {
    read_mitsuba(path, params, true)
}

fn read_mitsuba(
    path: &Path,
    params: &[(String, String)],
    keep_mesh_data: bool,
) -> Result<SceneBuilder, Error> {
    let bytes = crate::files::read_limited(path, crate::files::MAX_SCENE_BYTES, "scene file")?;
    let text = String::from_utf8(bytes).map_err(|e| {
        Location::file(path).error(format!(
            "the file is not UTF-8 text: a bad byte at offset {}",
            e.utf8_error().valid_up_to()
        ))
    })?;
    parse(&text, path, params, keep_mesh_data)
}

/// A Mitsuba scene's text onto a builder (`path` for messages and relative files).
pub fn parse_mitsuba(
    text: &str,
    path: &Path,
    params: &[(String, String)],
) -> Result<SceneBuilder, Error> {
    parse(text, path, params, false)
}

fn parse(
    text: &str,
    path: &Path,
    params: &[(String, String)],
    keep_mesh_data: bool,
) -> Result<SceneBuilder, Error> {
    let file: Arc<Path> = Arc::from(path);
    let doc = roxmltree::Document::parse(text).map_err(|e| {
        let p = e.pos();
        Location::new(&file, p.row, p.col).error(format!("not well-formed XML: {e}"))
    })?;
    let mut r = Reader {
        file: file.clone(),
        dir: path.parent().map(Path::to_path_buf).unwrap_or_default(),
        doc: &doc,
        b: SceneBuilder::new(Location::new(&file, 1, 1)),
        params: params.iter().cloned().collect(),
        bsdfs: HashMap::new(),
        specs: HashMap::new(),
        objects: 0,
        fov: None,
        mirrored: false,
        textures: HashMap::new(),
        masks: HashMap::new(),
        black: None,
        meshes: HashMap::new(),
        depth: 0,
        groups: HashMap::new(),
        spectra: Default::default(),
        search: Vec::new(),
    };
    if keep_mesh_data {
        r.b.keep_mesh_data();
    }
    r.b.settings.integrator = crate::scene::IntegratorKind::Path;
    r.b.settings.max_depth = crate::render::MAX_DEPTH;
    (r.b.settings.width, r.b.settings.height) = (768, 576);
    r.body(doc.root_element())?;
    for p in r.spectra.take() {
        r.b.input(&p);
    }
    if let Some((fov, axis, at)) = r.fov.take() {
        r.camera_fov(fov, &axis, &at)?;
    }
    if r.mirrored {
        if let Some(c) = &mut r.b.camera {
            let a = r.b.settings.height as f32 / r.b.settings.width as f32;
            c.screen_window = Some([1.0, -1.0, -a, a]);
        }
    }
    Ok(r.b)
}

struct Reader<'a, 'input> {
    file: Arc<Path>,
    dir: PathBuf,
    doc: &'a roxmltree::Document<'input>,
    b: SceneBuilder,
    params: HashMap<String, String>,
    bsdfs: HashMap<String, MaterialId>,
    /// What each material was made of (an emitting shape takes a copy that glows).
    specs: HashMap<MaterialId, MaterialSpec>,
    objects: u32,
    /// The sensor's field of view, its axis and place, applied once the film's size is known.
    fov: Option<(f32, String, Location)>,
    /// The sensor's to_world mirrors the image (raydiant's camera frame is right-handed).
    mirrored: bool,
    /// Textures defined at the top, by id.
    textures: HashMap<String, TextureRef>,
    /// The opacity of `mask` BSDFs, which the shapes that use them take as their cut-out.
    masks: HashMap<MaterialId, Input>,
    /// The black back of one-sided BSDFs, once made.
    black: Option<MaterialId>,
    /// Mesh files loaded, by how they were read.
    meshes: HashMap<(PathBuf, MeshFormat, bool, bool), crate::scene::builder::MeshId>,
    /// How many `<include>`s deep this file is.
    depth: u32,
    /// Spectrum files read (the scene's inputs, told to the builder at the end: a colour is
    /// read where the reader is not mutable).
    spectra: std::cell::RefCell<Vec<PathBuf>>,
    /// The shapegroups, by id: their shapes, to be placed by instances.
    groups: HashMap<String, Vec<ObjectSpec>>,
    /// Folders `<path>` added, searched for files before this file's folder, the latest
    /// first (Mitsuba's file resolver, to which `<path>` prepends).
    search: Vec<PathBuf>,
}

/// How a mesh file is read.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum MeshFormat {
    Obj,
    Ply,
    /// Mitsuba's serialized meshes, the one of this index.
    Serialized(u32),
}

/// The deepest `<include>` of an `<include>` (a file that includes itself stops there).
const MAX_INCLUDE_DEPTH: u32 = 16;

impl Reader<'_, '_> {
    fn at(&self, n: Node) -> Location {
        let p = self.doc.text_pos_at(n.range().start);
        Location::new(&self.file, p.row, p.col)
    }

    /// An attribute as written.
    fn attr_raw<'n>(&self, n: Node<'n, '_>, key: &str) -> Result<&'n str, Error> {
        n.attribute(key).ok_or_else(|| {
            self.at(n)
                .error(format!("<{}> has no {key}", n.tag_name().name()))
        })
    }

    /// An attribute with its `$parameters` put in.
    fn attr(&self, n: Node, key: &str) -> Result<String, Error> {
        let raw = self.attr_raw(n, key)?;
        self.subst(raw, n)
    }

    fn subst(&self, raw: &str, n: Node) -> Result<String, Error> {
        let mut out = String::new();
        let mut rest = raw;
        while let Some(k) = rest.find('$') {
            out += &rest[..k];
            let after = &rest[k + 1..];
            let len = after
                .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
                .unwrap_or(after.len());
            let name = &after[..len];
            let v = self.params.get(name).ok_or_else(|| {
                self.at(n).error(format!(
                    "${name}: no <default name=\"{name}\"> and no parameter of that name"
                ))
            })?;
            out += v;
            rest = &after[len..];
        }
        out += rest;
        Ok(out)
    }

    /// Every named property of `n` is one of `allowed` (a parameter nothing reads is an
    /// error, as in the pbrt importer).
    fn only(&self, n: Node, props: &HashMap<String, Node>, allowed: &[&str]) -> Result<(), Error> {
        let mut keys: Vec<&String> = props.keys().collect();
        keys.sort();
        match keys.into_iter().find(|k| !allowed.contains(&k.as_str())) {
            None => Ok(()),
            Some(k) => Err(self.at(props[k]).error(format!(
                "<{} type=\"{}\">: the parameter {k:?} is not read yet (it reads {})",
                n.tag_name().name(),
                n.attribute("type").unwrap_or(""),
                allowed.join(", ")
            ))),
        }
    }

    fn not_yet(&self, n: Node, what: &str) -> Error {
        self.at(n).error(format!("{what} is not read yet"))
    }

    /// The properties of an element: its children `<float name=...>` and the like, by name.
    fn props<'n, 'i>(&self, n: Node<'n, 'i>) -> HashMap<String, Node<'n, 'i>> {
        n.children()
            .filter(|c| c.is_element())
            .filter_map(|c| c.attribute("name").map(|k| (k.to_string(), c)))
            .collect()
    }

    fn number(&self, n: Node) -> Result<f32, Error> {
        let v = self.attr(n, "value")?;
        v.trim()
            .parse::<f32>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| self.at(n).error(format!("{v:?} is not a finite number")))
    }

    fn float_prop(
        &self,
        props: &HashMap<String, Node>,
        name: &str,
        default: f32,
    ) -> Result<f32, Error> {
        match props.get(name) {
            None => Ok(default),
            Some(&n) => match n.tag_name().name() {
                "float" | "integer" => self.number(n),
                t => Err(self
                    .at(n)
                    .error(format!("{name} must be a <float>, found <{t}>"))),
            },
        }
    }

    fn numbers(&self, n: Node, s: &str) -> Result<Vec<f32>, Error> {
        s.split(|c: char| c == ',' || c.is_whitespace())
            .filter(|w| !w.is_empty())
            .map(|w| {
                w.parse::<f32>()
                    .ok()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| self.at(n).error(format!("{w:?} is not a finite number")))
            })
            .collect()
    }

    /// A colour property: `<rgb value="r, g, b">` (or one value), a `<spectrum>` of one value,
    /// a `<float>`.
    fn color_prop(
        &self,
        props: &HashMap<String, Node>,
        name: &str,
        default: Color,
    ) -> Result<Color, Error> {
        let Some(&n) = props.get(name) else {
            return Ok(default);
        };
        match n.tag_name().name() {
            "spectrum" if n.attribute("type") == Some("blackbody") => {
                let p = self.props(n);
                self.only(n, &p, &["temperature", "scale"])?;
                let t = match p.get("temperature") {
                    Some(_) => self.float_prop(&p, "temperature", 0.0)?,
                    None => return Err(self.at(n).error("blackbody: no temperature")),
                };
                self.blackbody(n, t, self.float_prop(&p, "scale", 1.0)?)
            }
            "blackbody" => {
                // Mitsuba 0.6's form: temperature="5000K" (kelvin) and a multiplier
                let t = self.attr(n, "temperature")?;
                let t = t.trim().trim_end_matches(['K', 'k']);
                let t = self.numbers(n, t)?.first().copied().unwrap_or(0.0);
                let scale = match n.attribute("multiplier") {
                    Some(m) => self
                        .numbers(n, &self.subst(m, n)?)?
                        .first()
                        .copied()
                        .unwrap_or(1.0),
                    None => 1.0,
                };
                self.blackbody(n, t, scale)
            }
            "spectrum" if n.attribute("filename").is_some() => {
                // a file of "wavelength value" lines ('#' comments), as Mitsuba reads one
                if n.attribute("value").is_some() {
                    return Err(self
                        .at(n)
                        .error("a spectrum is a value or a filename, not both"));
                }
                let path = self.resolve(&self.attr(n, "filename")?);
                let bytes = crate::files::read_limited(
                    &path,
                    crate::files::MAX_SCENE_BYTES,
                    "spectrum file",
                )
                .map_err(|e| self.at(n).error(format!("spectrum: {e}")))?;
                let text = String::from_utf8_lossy(&bytes);
                let mut pairs = Vec::new();
                for (k, line) in text.lines().enumerate() {
                    let line = line.split('#').next().unwrap_or("").trim();
                    if line.is_empty() {
                        continue;
                    }
                    let bad = || {
                        self.at(n).error(format!(
                            "spectrum {}:{}: {line:?} is not a wavelength and a value",
                            path.display(),
                            k + 1
                        ))
                    };
                    let mut w = line.split_whitespace().map(str::parse::<f32>);
                    match (w.next(), w.next(), w.next()) {
                        (Some(Ok(l)), Some(Ok(v)), None) => pairs.push((l, v)),
                        _ => return Err(bad()),
                    }
                }
                self.spectra.borrow_mut().push(path.clone());
                self.pairs_rgb(n, &pairs, &format!("spectrum {}", path.display()))
            }
            "spectrum" if self.attr(n, "value")?.contains(':') => {
                // wavelength:value pairs, reduced to RGB as the pbrt importer reduces spectra
                let text = self.attr(n, "value")?;
                let mut pairs = Vec::new();
                for item in text.split(',').map(str::trim).filter(|w| !w.is_empty()) {
                    let bad = || {
                        self.at(n)
                            .error(format!("{item:?} is not wavelength:value"))
                    };
                    let (l, v) = item.split_once(':').ok_or_else(bad)?;
                    match (l.trim().parse::<f32>(), v.trim().parse::<f32>()) {
                        (Ok(l), Ok(v)) => pairs.push((l, v)),
                        _ => return Err(bad()),
                    }
                }
                self.pairs_rgb(n, &pairs, "a spectrum of pairs")
            }
            "rgb" | "spectrum" | "float" => {
                let v = self.numbers(n, &self.attr(n, "value")?)?;
                let c = match v[..] {
                    [x] => Color::splat(x),
                    [r, g, b] if n.tag_name().name() == "rgb" => Color::new(r, g, b),
                    _ if n.tag_name().name() == "spectrum" => {
                        return Err(self.at(n).error(format!(
                            "{name}: a spectrum is one value or wavelength:value pairs, found {} values",
                            v.len()
                        )))
                    }
                    _ => {
                        return Err(self
                            .at(n)
                            .error(format!("{name}: expected 3 values, found {}", v.len())))
                    }
                };
                if c.min_element() < 0.0 {
                    return Err(self.at(n).error(format!("{name}: {c} is below 0")));
                }
                Ok(c)
            }
            "texture" => Err(self.not_yet(n, "a texture")),
            t => Err(self
                .at(n)
                .error(format!("{name} must be an <rgb>, found <{t}>"))),
        }
    }

    /// Wavelength-value pairs reduced to RGB as the pbrt importer reduces spectra (each
    /// channel's matching-function-weighted mean): two or more, finite, in increasing
    /// wavelength, values at least 0.
    fn pairs_rgb(&self, n: Node, pairs: &[(f32, f32)], what: &str) -> Result<Color, Error> {
        if let Some((l, v)) = pairs
            .iter()
            .find(|(l, v)| !(l.is_finite() && v.is_finite() && *v >= 0.0))
        {
            return Err(self.at(n).error(format!(
                "{what}: {l}:{v} must be a finite wavelength and a value of at least 0"
            )));
        }
        if pairs.len() < 2 || pairs.windows(2).any(|w| w[1].0 <= w[0].0) {
            return Err(self.at(n).error(format!(
                "{what}: needs two or more pairs, in increasing wavelength"
            )));
        }
        let rgb = super::pbrt::spectrum::mean_rgb(super::pbrt::spectrum::piecewise(pairs));
        Ok(Color::from(rgb.map(|c| c.max(0.0))))
    }

    /// A black body of `t` kelvin as light: its colour of luminance 1 (as the pbrt importer
    /// reduces one), times `scale`.
    fn blackbody(&self, n: Node, t: f32, scale: f32) -> Result<Color, Error> {
        if !(t > 0.0 && scale >= 0.0) {
            return Err(self.at(n).error(format!(
                "blackbody: temperature {t} must be above 0 K and scale {scale} at least 0"
            )));
        }
        let rgb = super::pbrt::spectrum::emission_rgb(|l| super::pbrt::spectrum::blackbody(l, t))
            .ok_or_else(|| {
            self.at(n)
                .error(format!("blackbody: no visible light at {t} K"))
        })?;
        Ok(Color::from(rgb) * scale)
    }

    /// A `<point>` or `<vector>`: `value="x, y, z"` (or one value for all three), or `x`, `y`,
    /// `z` attributes (0 where absent).
    fn vec3(&self, n: Node) -> Result<Vec3, Error> {
        self.vec3_or(n, 0.0)
    }

    /// [`Reader::vec3`] with `absent` for an `x`, `y` or `z` not written (a scale's is 1).
    fn vec3_or(&self, n: Node, absent: f32) -> Result<Vec3, Error> {
        if let Some(v) = n.attribute("value") {
            let v = self.numbers(n, &self.subst(v, n)?)?;
            return match v[..] {
                [x] => Ok(Vec3::splat(x)),
                [x, y, z] => Ok(Vec3::new(x, y, z)),
                _ => Err(self
                    .at(n)
                    .error(format!("expected 3 values, found {}", v.len()))),
            };
        }
        let c = |k: &str| -> Result<f32, Error> {
            match n.attribute(k) {
                None => Ok(absent),
                Some(s) => {
                    let v = self.numbers(n, &self.subst(s, n)?)?;
                    v.first()
                        .copied()
                        .ok_or_else(|| self.at(n).error(format!("{k} has no value")))
                }
            }
        };
        Ok(Vec3::new(c("x")?, c("y")?, c("z")?))
    }

    /// A `<transform>`: its operations applied in the order written.
    fn transform(&self, t: Node) -> Result<Mat4, Error> {
        let mut m = Mat4::IDENTITY;
        for op in t.children().filter(|c| c.is_element()) {
            let step = match op.tag_name().name() {
                "translate" => Mat4::from_translation(self.vec3(op)?.into()),
                "scale" => Mat4::from_scale(self.vec3_or(op, 1.0)?.into()),
                "rotate" => {
                    let axis = match op.attribute("axis") {
                        Some(a) => {
                            let v = self.numbers(op, &self.subst(a, op)?)?;
                            match v[..] {
                                [x, y, z] => Vec3::new(x, y, z),
                                _ => return Err(self.at(op).error("axis: expected 3 values")),
                            }
                        }
                        None => self.vec3(op)?,
                    };
                    let angle = self
                        .numbers(op, &self.attr(op, "angle")?)?
                        .first()
                        .copied()
                        .unwrap_or(0.0);
                    let axis = axis.normalize_or_zero();
                    if axis == Vec3::ZERO {
                        return Err(self.at(op).error("rotate: the axis is zero"));
                    }
                    Mat4::from_axis_angle(axis.into(), angle.to_radians())
                }
                "matrix" => {
                    let v = self.numbers(op, &self.attr(op, "value")?)?;
                    match v.len() {
                        16 => Mat4::from_cols_array(&[
                            v[0], v[4], v[8], v[12], v[1], v[5], v[9], v[13], v[2], v[6], v[10],
                            v[14], v[3], v[7], v[11], v[15],
                        ]),
                        9 => Mat4::from_cols_array(&[
                            v[0], v[3], v[6], 0.0, v[1], v[4], v[7], 0.0, v[2], v[5], v[8], 0.0,
                            0.0, 0.0, 0.0, 1.0,
                        ]),
                        k => {
                            return Err(self
                                .at(op)
                                .error(format!("matrix: expected 16 (or 9) values, found {k}")))
                        }
                    }
                }
                "lookat" => {
                    let get = |k: &str| -> Result<Vec3, Error> {
                        let v = self.numbers(op, &self.attr(op, k)?)?;
                        match v[..] {
                            [x, y, z] => Ok(Vec3::new(x, y, z)),
                            _ => Err(self.at(op).error(format!("{k}: expected 3 values"))),
                        }
                    };
                    let (o, t, up) = (get("origin")?, get("target")?, get("up")?);
                    let dir = (t - o).normalize_or_zero();
                    let left = up.cross(dir).normalize_or_zero();
                    if dir == Vec3::ZERO || left == Vec3::ZERO {
                        return Err(self
                            .at(op)
                            .error("lookat: the target is the origin, or up is along the view"));
                    }
                    let new_up = dir.cross(left);
                    Mat4::from_cols(
                        left.extend(0.0),
                        new_up.extend(0.0),
                        dir.extend(0.0),
                        o.extend(1.0),
                    )
                }
                other => return Err(self.not_yet(op, &format!("<{other}> in a transform"))),
            };
            m = step * m;
        }
        if !m.is_finite() {
            return Err(self.at(t).error("the transform is not finite"));
        }
        Ok(m)
    }

    fn to_world(&self, props: &HashMap<String, Node>) -> Result<Option<(Mat4, Location)>, Error> {
        match props.get("to_world") {
            None => Ok(None),
            Some(&t) if t.tag_name().name() == "transform" => {
                Ok(Some((self.transform(t)?, self.at(t))))
            }
            Some(&t) => Err(self.at(t).error("to_world must be a <transform>")),
        }
    }

    fn element(&mut self, n: Node) -> Result<(), Error> {
        match n.tag_name().name() {
            "default" => Ok(()),
            "integrator" => self.integrator(n),
            "sensor" => self.sensor(n),
            "bsdf" => {
                self.bsdf(n)?;
                Ok(())
            }
            "shape" => self.shape(n),
            "emitter" => self.emitter(n),
            "texture" => {
                let id = self.attr(n, "id")?;
                let t = self.texture(n)?;
                self.textures.insert(id, t);
                Ok(())
            }
            "include" => self.include(n),
            "path" => {
                // a folder to look for files in, relative to this file's
                let dir = self.dir.join(self.attr(n, "value")?);
                if !dir.is_dir() {
                    return Err(self
                        .at(n)
                        .error(format!("path {}: not a folder", dir.display())));
                }
                self.search.insert(0, dir);
                Ok(())
            }
            other => Err(self.not_yet(n, &format!("<{other}>"))),
        }
    }

    /// A file named in the scene: an absolute path as it is; a relative one in the first of
    /// the `<path>` folders that has it, else in this file's folder.
    fn resolve(&self, name: &str) -> PathBuf {
        let name = Path::new(name);
        if name.is_absolute() {
            return name.to_path_buf();
        }
        self.search
            .iter()
            .map(|d| d.join(name))
            .find(|p| p.exists())
            .unwrap_or_else(|| self.dir.join(name))
    }

    /// `<include filename>`: the elements of another scene file (relative to this one's
    /// folder), read here as if written in place, its `<default>`s joining this file's.
    fn include(&mut self, n: Node) -> Result<(), Error> {
        let path = self.resolve(&self.attr(n, "filename")?);
        if self.depth >= MAX_INCLUDE_DEPTH {
            return Err(self.at(n).error(format!(
                "include {}: more than {MAX_INCLUDE_DEPTH} includes deep (a file that includes itself?)",
                path.display()
            )));
        }
        let bytes =
            crate::files::read_limited(&path, crate::files::MAX_SCENE_BYTES, "included file")
                .map_err(|e| self.at(n).error(format!("include: {e}")))?;
        let text = String::from_utf8(bytes).map_err(|e| {
            self.at(n).error(format!(
                "include {}: not UTF-8 text: a bad byte at offset {}",
                path.display(),
                e.utf8_error().valid_up_to()
            ))
        })?;
        let file: Arc<Path> = Arc::from(path.as_path());
        let doc = roxmltree::Document::parse(&text).map_err(|e| {
            let p = e.pos();
            Location::new(&file, p.row, p.col).error(format!("not well-formed XML: {e}"))
        })?;
        self.b.input(&path);
        let placeholder = SceneBuilder::new(self.at(n));
        let mut sub = Reader {
            file,
            dir: path.parent().map(Path::to_path_buf).unwrap_or_default(),
            doc: &doc,
            b: std::mem::replace(&mut self.b, placeholder),
            params: std::mem::take(&mut self.params),
            bsdfs: std::mem::take(&mut self.bsdfs),
            specs: std::mem::take(&mut self.specs),
            objects: self.objects,
            fov: self.fov.take(),
            mirrored: self.mirrored,
            textures: std::mem::take(&mut self.textures),
            masks: std::mem::take(&mut self.masks),
            black: self.black,
            meshes: std::mem::take(&mut self.meshes),
            depth: self.depth + 1,
            groups: std::mem::take(&mut self.groups),
            spectra: Default::default(),
            search: std::mem::take(&mut self.search),
        };
        let result = sub.body(doc.root_element());
        self.search = std::mem::take(&mut sub.search);
        self.spectra.borrow_mut().extend(sub.spectra.take());
        self.b = sub.b;
        self.params = sub.params;
        self.bsdfs = sub.bsdfs;
        self.specs = sub.specs;
        self.objects = sub.objects;
        self.fov = sub.fov;
        self.mirrored = sub.mirrored;
        self.textures = sub.textures;
        self.masks = sub.masks;
        self.black = sub.black;
        self.meshes = sub.meshes;
        self.groups = sub.groups;
        result
    }

    /// A `<scene>`'s version, its `<default>`s (where no parameter of that name is set), then
    /// its elements in order.
    fn body(&mut self, root: Node) -> Result<(), Error> {
        if root.tag_name().name() != "scene" {
            return Err(self.at(root).error(format!(
                "the root element is <{}>: a Mitsuba scene is a <scene>",
                root.tag_name().name()
            )));
        }
        match root.attribute("version") {
            Some(v) if v.starts_with("3.") || v.starts_with("2.") => {}
            Some(v) => {
                return Err(self.at(root).error(format!(
                    "scene version {v:?}: raydiant reads Mitsuba 3's format (versions 2 and 3)"
                )))
            }
            None => return Err(self.at(root).error("the <scene> has no version")),
        }
        for n in root.children().filter(|n| n.is_element()) {
            if n.tag_name().name() == "default" {
                let name = self.attr_raw(n, "name")?.to_string();
                let value = self.attr_raw(n, "value")?.to_string();
                self.params.entry(name).or_insert(value);
            }
        }
        for n in root.children().filter(|n| n.is_element()) {
            self.element(n)?;
        }
        Ok(())
    }

    fn integrator(&mut self, n: Node) -> Result<(), Error> {
        let kind = self.attr(n, "type")?;
        let props = self.props(n);
        let depth = |r: &Self| -> Result<u32, Error> {
            let d = match props.get("max_depth") {
                None => -1,
                Some(&p) => r.number(p)? as i64,
            };
            // Mitsuba counts path vertices: 2 is direct lighting, raydiant's 1
            match d {
                -1 => Ok(crate::render::MAX_DEPTH),
                d if d >= 2 && d <= crate::render::MAX_DEPTH as i64 + 1 => Ok(d as u32 - 1),
                d => Err(r
                    .at(props.get("max_depth").copied().unwrap_or(n))
                    .error(format!(
                        "max_depth {d}: raydiant renders 2 (direct light) to {} or -1 (no limit)",
                        crate::render::MAX_DEPTH + 1
                    ))),
            }
        };
        match kind.as_str() {
            "path" => {
                self.b.settings.integrator = crate::scene::IntegratorKind::Path;
                self.b.settings.max_depth = depth(self)?;
            }
            "direct" => {
                self.b.settings.integrator = crate::scene::IntegratorKind::Path;
                self.b.settings.max_depth = 1;
            }
            "ptracer" => {
                self.b.settings.integrator = crate::scene::IntegratorKind::Light;
                self.b.settings.max_depth = depth(self)?;
            }
            "moment" | "aov" => {
                // (the nested integrator is what renders)
                match n
                    .children()
                    .find(|c| c.is_element() && c.tag_name().name() == "integrator")
                {
                    Some(inner) => return self.integrator(inner),
                    None => return Err(self.at(n).error(format!("{kind}: no nested integrator"))),
                }
            }
            other => return Err(self.not_yet(n, &format!("integrator {other:?}"))),
        }
        for (k, &p) in &props {
            match k.as_str() {
                "max_depth" => {}
                "rr_depth" => self.b.warn(format!(
                    "{}: rr_depth is not read: raydiant's roulette starts at the second bounce",
                    self.at(p)
                )),
                "hide_emitters" => self.b.settings.hide_emitters = self.boolean(p)?,
                other => return Err(self.not_yet(p, &format!("integrator parameter {other:?}"))),
            }
        }
        Ok(())
    }

    fn sensor(&mut self, n: Node) -> Result<(), Error> {
        let kind = self.attr(n, "type")?;
        if !matches!(kind.as_str(), "perspective" | "thinlens" | "orthographic") {
            return Err(self.not_yet(n, &format!("sensor {kind:?}")));
        }
        let props = self.props(n);
        let m = self.to_world(&props)?.map_or(Mat4::IDENTITY, |x| x.0);
        let eye = m.transform_point3a(Vec3::ZERO);
        let forward = m.transform_vector3a(Vec3::Z);
        let up = m.transform_vector3a(Vec3::Y);
        let mut cam = crate::camera::Camera::look_at(eye, eye + forward, up, 40.0)
            .map_err(|e| self.at(n).error(format!("sensor: {e:?}")))?;
        // Mitsuba's image runs along the camera's -x: a to_world that mirrors turns it over
        self.mirrored = cam.right.dot(m.transform_vector3a(-Vec3::X)) < 0.0;
        if kind == "orthographic" {
            // the view is camera space's [-1, 1] across, scaled by to_world
            let half_width = m.transform_vector3a(Vec3::X).length();
            cam.projection = crate::camera::Projection::Orthographic { half_width };
        } else {
            let fov = self.float_prop(&props, "fov", 39.3077)?;
            let axis = match props.get("fov_axis") {
                Some(&a) => self.attr(a, "value")?,
                None => "x".into(),
            };
            self.fov = Some((fov, axis, self.at(n)));
        }
        if kind == "thinlens" {
            let radius = match props.get("aperture_radius") {
                Some(_) => self.float_prop(&props, "aperture_radius", 0.0)?,
                None => return Err(self.at(n).error("thinlens: no aperture_radius")),
            };
            let focus = self.float_prop(&props, "focus_distance", 0.0)?;
            if !(radius >= 0.0 && focus > 0.0) {
                return Err(self.at(n).error(format!(
                    "thinlens: aperture_radius {radius} must be at least 0 and focus_distance {focus} above 0"
                )));
            }
            cam.lens_radius = radius;
            cam.focus_distance = focus;
        }
        // Mitsuba's clipping planes, its defaults too: distances along the view
        let near = self.float_prop(&props, "near_clip", 0.01)?;
        let far = self.float_prop(&props, "far_clip", 10000.0)?;
        if !(near >= 0.0 && far > near) {
            let at = props.get("far_clip").or(props.get("near_clip")).copied();
            return Err(self.at(at.unwrap_or(n)).error(format!(
                "sensor: near_clip {near} and far_clip {far}: need 0 <= near_clip < far_clip"
            )));
        }
        cam.clip = [near, far];
        self.b.camera = Some(cam);
        for c in n.children().filter(|c| c.is_element()) {
            match (c.tag_name().name(), c.attribute("name")) {
                ("sampler", _) => {
                    use crate::sampler::SamplerKind;
                    // Mitsuba's samplers as raydiant's nearest: plain random numbers, strata,
                    // or a low-discrepancy sequence
                    self.b.settings.sampler = match self.attr(c, "type")?.as_str() {
                        "independent" => SamplerKind::Independent,
                        "stratified" | "multijitter" | "orthogonal" => SamplerKind::Stratified,
                        "ldsampler" => SamplerKind::Sobol,
                        other => return Err(self.not_yet(c, &format!("the sampler {other:?}"))),
                    };
                    let sp = self.props(c);
                    if let Some(&s) = sp.get("sample_count") {
                        let v = self.number(s)?;
                        if !(v >= 1.0 && v <= crate::render::MAX_SPP as f32) {
                            return Err(self.at(s).error(format!("sample_count {v} out of range")));
                        }
                        self.b.settings.spp = v as u32;
                    }
                    if let Some(&s) = sp.get("seed") {
                        self.b.settings.seed = self.number(s)?.max(0.0) as u64;
                    }
                }
                ("film", _) => self.film(c)?,
                (_, Some("fov" | "fov_axis" | "to_world")) if kind != "orthographic" => {}
                (_, Some("to_world")) => {}
                (_, Some("aperture_radius" | "focus_distance")) if kind == "thinlens" => {}
                (_, Some("near_clip" | "far_clip")) => {}
                (t, _) => return Err(self.not_yet(c, &format!("<{t}> in a sensor"))),
            }
        }
        Ok(())
    }

    fn film(&mut self, n: Node) -> Result<(), Error> {
        let kind = self.attr(n, "type")?;
        if kind != "hdrfilm" {
            return Err(self.not_yet(n, &format!("film {kind:?}")));
        }
        let props = self.props(n);
        let side = |r: &Self, k: &str, d: f32| -> Result<u32, Error> {
            let v = r.float_prop(&props, k, d)?;
            if !(1.0..=65536.0).contains(&v) {
                return Err(r.at(props[k]).error(format!("{k} {v}: 1 to 65536 pixels")));
            }
            Ok(v as u32)
        };
        self.b.settings.width = side(self, "width", 768.0)?;
        self.b.settings.height = side(self, "height", 576.0)?;
        // Mitsuba's default reconstruction filter
        self.b.settings.filter = crate::film::Filter::Gaussian {
            radius: 2.0,
            sigma: 0.5,
        };
        for c in n.children().filter(|c| c.is_element()) {
            if c.tag_name().name() == "rfilter" {
                self.b.settings.filter = match self.attr(c, "type")?.as_str() {
                    "box" => crate::film::Filter::Box { radius: 0.5 },
                    "tent" => crate::film::Filter::Tent { radius: 1.0 },
                    "gaussian" => {
                        let sigma = self.float_prop(&self.props(c), "stddev", 0.5)?;
                        crate::film::Filter::Gaussian {
                            radius: 4.0 * sigma,
                            sigma,
                        }
                    }
                    "mitchell" => {
                        let p = self.props(c);
                        self.only(c, &p, &["B", "C"])?;
                        crate::film::Filter::Mitchell {
                            radius: 2.0,
                            b: self.float_prop(&p, "B", 1.0 / 3.0)?,
                            c: self.float_prop(&p, "C", 1.0 / 3.0)?,
                        }
                    }
                    "lanczos" => {
                        let p = self.props(c);
                        self.only(c, &p, &["lobes"])?;
                        let lobes = self.float_prop(&p, "lobes", 3.0)?;
                        if !(1.0..=crate::render::MAX_FILTER_RADIUS).contains(&lobes) {
                            return Err(self.at(c).error(format!(
                                "lanczos: lobes {lobes} must be from 1 to {}",
                                crate::render::MAX_FILTER_RADIUS
                            )));
                        }
                        crate::film::Filter::Lanczos {
                            radius: lobes,
                            tau: lobes,
                        }
                    }
                    other => return Err(self.not_yet(c, &format!("rfilter {other:?}"))),
                };
            }
        }
        Ok(())
    }

    /// The camera's horizontal field of view from Mitsuba's `fov` along `fov_axis`.
    fn camera_fov(&mut self, fov: f32, axis: &str, at: &Location) -> Result<(), Error> {
        let (w, h) = (self.b.settings.width as f32, self.b.settings.height as f32);
        let t = (fov.to_radians() * 0.5).tan();
        let tan_x = match axis {
            "x" => t,
            "y" => t * w / h,
            "diagonal" => t * w / (w * w + h * h).sqrt(),
            "smaller" if w <= h => t,
            "smaller" => t * w / h,
            "larger" if w >= h => t,
            "larger" => t * w / h,
            other => {
                return Err(at.error(format!(
                    "fov_axis {other:?}: x, y, diagonal, smaller or larger"
                )))
            }
        };
        let hfov = 2.0 * tan_x.atan().to_degrees();
        if !(hfov > 0.0 && hfov < 180.0) {
            return Err(at.error(format!(
                "fov {fov}: the view must be above 0 and below 180 degrees wide"
            )));
        }
        if let Some(c) = &mut self.b.camera {
            c.set_fov_degrees(hfov);
        }
        Ok(())
    }

    /// A BSDF (and its id, if it has one). Outside a `twosided`, a BSDF that only reflects
    /// (diffuse, conductor, plastic) is black seen from behind, as in Mitsuba.
    fn bsdf(&mut self, n: Node) -> Result<MaterialId, Error> {
        self.bsdf_sided(n, false)
    }

    fn bsdf_sided(&mut self, n: Node, in_twosided: bool) -> Result<MaterialId, Error> {
        let kind = self.attr(n, "type")?;
        let at = self.at(n);
        // the BSDFs inside a wrapper
        let kids: Vec<Node> = n
            .children()
            .filter(|c| c.is_element() && matches!(c.tag_name().name(), "bsdf" | "ref"))
            .filter(|c| c.attribute("name").is_none())
            .collect();
        let id = match kind.as_str() {
            "twosided" => {
                let id = match kids[..] {
                    [one] => self.bsdf_child(one, true)?,
                    _ => return Err(self.not_yet(n, "a twosided BSDF of other than one BSDF")),
                };
                // raydiant's opaque models reflect on both sides: the inner BSDF as it is
                id
            }
            "blendbsdf" => {
                let props = self.props(n);
                self.only(n, &props, &["weight"])?;
                let weight = self.input(&props, "weight", Color::splat(0.5))?;
                let (a, b) = match kids[..] {
                    [a, b] => (
                        self.bsdf_child(a, in_twosided)?,
                        self.bsdf_child(b, in_twosided)?,
                    ),
                    _ => return Err(at.error("blendbsdf: it blends two BSDFs")),
                };
                let spec = MaterialSpec::new(ModelSpec::Blend {
                    a: a.into(),
                    b: b.into(),
                    weight,
                });
                self.add_bsdf(spec, &at)?
            }
            "mask" => {
                let props = self.props(n);
                self.only(n, &props, &["opacity"])?;
                let opacity = self.input(&props, "opacity", Color::splat(0.5))?;
                let id = match kids[..] {
                    [one] => self.bsdf_child(one, in_twosided)?,
                    _ => return Err(at.error("mask: it holds one BSDF")),
                };
                // raydiant's cut-outs belong to the object: the shapes that use this take it
                let spec = self
                    .specs
                    .get(&id)
                    .cloned()
                    .unwrap_or_else(Self::default_bsdf);
                let id = self.add_bsdf(spec, &at)?;
                self.masks.insert(id, opacity);
                id
            }
            "bumpmap" => {
                let props = self.props(n);
                let Some(heights) = n
                    .children()
                    .find(|c| c.is_element() && c.tag_name().name() == "texture")
                else {
                    return Err(at.error("bumpmap: no <texture> of heights"));
                };
                let mut allowed = vec!["scale", "flip_invalid_normals", "use_shadowing_function"];
                allowed.extend(heights.attribute("name"));
                self.only(n, &props, &allowed)?;
                let (flip, shadowing) = self.perturbation_options(&props)?;
                let map = self.texture(heights)?;
                let bsdfs: Vec<Node> = kids
                    .iter()
                    .copied()
                    .filter(|c| c.tag_name().name() != "texture")
                    .collect();
                let (mut spec, reflecting) = match bsdfs[..] {
                    [one] if one.tag_name().name() == "bsdf" => self.leaf(one)?,
                    _ => return Err(self.not_yet(n, "a bumpmap of other than one plain BSDF")),
                };
                spec.bump_map = Some(map);
                spec.bump_scale = self.float_prop(&props, "scale", 1.0)?;
                self.perturbed(spec, reflecting, (flip, shadowing), in_twosided, &at)?
            }
            "normalmap" => {
                let props = self.props(n);
                self.only(
                    n,
                    &props,
                    &[
                        "normalmap",
                        "flip_invalid_normals",
                        "use_shadowing_function",
                    ],
                )?;
                let (flip, shadowing) = self.perturbation_options(&props)?;
                let map = match props.get("normalmap") {
                    Some(&t) if matches!(t.tag_name().name(), "texture" | "ref") => {
                        self.texture_input(t)?
                    }
                    _ => return Err(at.error("normalmap: no <texture name=\"normalmap\">")),
                };
                let (mut spec, reflecting) = match kids[..] {
                    [one] if one.tag_name().name() == "bsdf" => self.leaf(one)?,
                    _ => return Err(self.not_yet(n, "a normalmap of other than one plain BSDF")),
                };
                spec.normal_map = Some(map);
                self.perturbed(spec, reflecting, (flip, shadowing), in_twosided, &at)?
            }
            _ => {
                let (spec, reflecting) = self.leaf(n)?;
                let id = self.add_bsdf(spec, &at)?;
                if reflecting && !in_twosided {
                    self.one_sided(id, &at)?
                } else {
                    id
                }
            }
        };
        if let Some(name) = n.attribute("id") {
            self.bsdfs.insert(name.to_string(), id);
        }
        Ok(id)
    }

    /// The BSDF of a normalmap or bumpmap: `spec` (its map set) perturbed as Mitsuba perturbs
    /// it (no light across the unbent normal; the flip of a normal facing away and the
    /// shadowing term where `flip` and `shadowing` say), black from behind where it only reflects.
    fn perturbed(
        &mut self,
        mut spec: MaterialSpec,
        reflecting: bool,
        (flip, shadowing): (bool, bool),
        in_twosided: bool,
        at: &Location,
    ) -> Result<MaterialId, Error> {
        spec.normal_map_mitsuba = true;
        spec.normal_map_flip = flip;
        spec.normal_map_shadowing = shadowing;
        let id = self.add_bsdf(spec, at)?;
        if reflecting && !in_twosided {
            self.one_sided(id, at)
        } else {
            Ok(id)
        }
    }

    /// `flip_invalid_normals` and `use_shadowing_function` of a normalmap or bumpmap (both true
    /// by default): raydiant's `normal_map_flip` and `normal_map_shadowing`.
    fn perturbation_options(&self, props: &HashMap<String, Node>) -> Result<(bool, bool), Error> {
        let flag = |key: &str| match props.get(key) {
            Some(&b) => self.boolean(b),
            None => Ok(true),
        };
        Ok((
            flag("flip_invalid_normals")?,
            flag("use_shadowing_function")?,
        ))
    }

    /// A nested `<bsdf>`, or a `<ref>` to one.
    fn bsdf_child(&mut self, c: Node, in_twosided: bool) -> Result<MaterialId, Error> {
        if c.tag_name().name() == "ref" {
            let id = self.attr(c, "id")?;
            return self.bsdfs.get(&id).copied().ok_or_else(|| {
                self.at(c)
                    .error(format!("no BSDF with id {id:?} (before this)"))
            });
        }
        self.bsdf_sided(c, in_twosided)
    }

    fn add_bsdf(&mut self, spec: MaterialSpec, at: &Location) -> Result<MaterialId, Error> {
        let id = self.b.material(None, spec.clone(), at)?;
        self.specs.insert(id, spec);
        Ok(id)
    }

    /// `front` on the side the shape's normal points to, black behind.
    fn one_sided(&mut self, front: MaterialId, at: &Location) -> Result<MaterialId, Error> {
        let back = match self.black {
            Some(b) => b,
            None => {
                let black = MaterialSpec {
                    color: Some(Input::Value(Color::ZERO)),
                    ..MaterialSpec::new(ModelSpec::Diffuse)
                };
                let b = self.b.material(None, black, at)?;
                self.black = Some(b);
                b
            }
        };
        let mask = self.masks.get(&front).cloned();
        // (the normal map bends the shading normal before a side is chosen: the wrapper holds
        // its front's)
        let normal_map = self.specs.get(&front).and_then(|s| s.normal_map.clone());
        let normal_map_mitsuba = self.specs.get(&front).is_some_and(|s| s.normal_map_mitsuba);
        let (normal_map_flip, normal_map_shadowing) =
            self.specs.get(&front).map_or((true, true), |s| {
                (s.normal_map_flip, s.normal_map_shadowing)
            });
        let (bump_map, bump_scale) = self
            .specs
            .get(&front)
            .map_or((None, 1.0), |s| (s.bump_map.clone(), s.bump_scale));
        let spec = MaterialSpec {
            normal_map,
            normal_map_mitsuba,
            normal_map_flip,
            normal_map_shadowing,
            bump_map,
            bump_scale,
            ..MaterialSpec::new(ModelSpec::TwoSided {
                front: front.into(),
                back: back.into(),
            })
        };
        let id = self.add_bsdf(spec, at)?;
        if let Some(m) = mask {
            self.masks.insert(id, m);
        }
        Ok(id)
    }

    /// A BSDF of one model (not a wrapper of others), and whether it only reflects.
    fn leaf(&mut self, n: Node) -> Result<(MaterialSpec, bool), Error> {
        let kind = self.attr(n, "type")?;
        let props = self.props(n);
        let at = self.at(n);
        const ROUGH: [&str; 5] = [
            "distribution",
            "alpha",
            "alpha_u",
            "alpha_v",
            "sample_visible",
        ];
        let allowed: Vec<&str> = match kind.as_str() {
            "diffuse" => vec!["reflectance"],
            "conductor" => vec!["material", "eta", "k", "specular_reflectance"],
            "roughconductor" => [
                &["material", "eta", "k", "specular_reflectance"][..],
                &ROUGH,
            ]
            .concat(),
            "dielectric" | "thindielectric" => vec![
                "int_ior",
                "ext_ior",
                "specular_reflectance",
                "specular_transmittance",
            ],
            "roughdielectric" => [
                &[
                    "int_ior",
                    "ext_ior",
                    "specular_reflectance",
                    "specular_transmittance",
                ][..],
                &ROUGH[..2],
                &ROUGH[4..],
            ]
            .concat(),
            "plastic" => vec![
                "diffuse_reflectance",
                "specular_reflectance",
                "int_ior",
                "ext_ior",
                "nonlinear",
            ],
            "roughplastic" => [
                &[
                    "diffuse_reflectance",
                    "specular_reflectance",
                    "int_ior",
                    "ext_ior",
                    "nonlinear",
                ][..],
                &ROUGH[..2],
                &ROUGH[4..],
            ]
            .concat(),
            "principled" => [
                &[
                    "base_color",
                    "roughness",
                    "eta",
                    "specular",
                    "main_specular_sampling_rate",
                    "clearcoat_sampling_rate",
                    "diffuse_reflectance_sampling_rate",
                ][..],
                &crate::material::PRINCIPLED_WEIGHTS[..],
            ]
            .concat(),
            other => return Err(self.not_yet(n, &format!("the BSDF {other:?}"))),
        };
        self.only(n, &props, &allowed)?;
        // an index by value or by Mitsuba's name
        let ior = |r: &Self, k: &str, d: f32| -> Result<f32, Error> {
            match props.get(k) {
                None => Ok(d),
                Some(&p) if p.tag_name().name() == "string" => {
                    let name = r.attr(p, "value")?;
                    ior_named(&name).ok_or_else(|| {
                        r.at(p)
                            .error(format!("{k}: no index of refraction named {name:?}"))
                    })
                }
                Some(&p) => r.number(p),
            }
        };
        let relative = |r: &Self, int: f32| -> Result<f32, Error> {
            let eta = ior(r, "int_ior", int)? / ior(r, "ext_ior", 1.000277)?;
            if !(eta > 0.0 && eta.is_finite()) || eta == 1.0 {
                return Err(at.error(format!(
                    "the relative index {eta} must be above 0 and not 1"
                )));
            }
            Ok(eta)
        };
        Ok(match kind.as_str() {
            "diffuse" => (
                MaterialSpec {
                    color: Some(self.input(&props, "reflectance", Color::splat(0.5))?),
                    ..MaterialSpec::new(ModelSpec::Diffuse)
                },
                true,
            ),
            "conductor" | "roughconductor" => {
                let metal = match props.get("material") {
                    Some(&m) => {
                        let name = self.attr(m, "value")?;
                        if name == "none" {
                            Metal {
                                eta: Color::ZERO,
                                k: Color::ONE,
                            }
                        } else {
                            mitsuba_metal(&name).ok_or_else(|| {
                                self.at(m).error(format!(
                                    "no conductor named {name:?} (Mitsuba's are {})",
                                    MITSUBA_METALS
                                        .iter()
                                        .map(|m| m.0)
                                        .collect::<Vec<_>>()
                                        .join(", ")
                                ))
                            })?
                        }
                    }
                    None if props.contains_key("eta") => Metal {
                        eta: self.color_prop(&props, "eta", Color::ZERO)?,
                        k: self.color_prop(&props, "k", Color::ONE)?,
                    },
                    // Mitsuba's default, "none": a perfect mirror
                    None => Metal {
                        eta: Color::ZERO,
                        k: Color::ONE,
                    },
                };
                let mut s = MaterialSpec::new(ModelSpec::Conductor(metal));
                if props.contains_key("specular_reflectance") {
                    s.color = Some(self.input(&props, "specular_reflectance", Color::ONE)?);
                }
                if kind == "roughconductor" {
                    self.microfacet(&props, &mut s, true)?;
                }
                (s, true)
            }
            "dielectric" | "roughdielectric" | "thindielectric" => {
                let eta = relative(self, 1.5046)?;
                let model = if kind == "thindielectric" {
                    ModelSpec::ThinDielectric
                } else {
                    ModelSpec::Dielectric
                };
                let mut s = MaterialSpec {
                    classic: Classic {
                        ior: eta,
                        ..Classic::default()
                    },
                    ..MaterialSpec::new(model)
                };
                if props.contains_key("specular_transmittance") {
                    s.color = Some(self.input(&props, "specular_transmittance", Color::ONE)?);
                }
                s.specular_tint = self.specular_tint(&props)?;
                if kind == "roughdielectric" {
                    self.microfacet(&props, &mut s, false)?;
                }
                (s, false)
            }
            "plastic" | "roughplastic" => {
                let eta = relative(self, 1.49)?;
                let nonlinear = match props.get("nonlinear") {
                    Some(&p) => self.boolean(p)?,
                    None => false,
                };
                let mut s = MaterialSpec {
                    color: Some(self.input(&props, "diffuse_reflectance", Color::splat(0.5))?),
                    nonlinear,
                    specular_tint: self.specular_tint(&props)?,
                    classic: Classic {
                        ior: eta,
                        ..Classic::default()
                    },
                    ..MaterialSpec::new(ModelSpec::Plastic)
                };
                if kind == "roughplastic" {
                    self.microfacet(&props, &mut s, false)?;
                }
                (s, true)
            }
            "principled" => (self.principled(&props)?, false),
            _ => unreachable!("the kinds above are the ones `allowed` lets through"),
        })
    }

    /// `principled`: raydiant's principled material, which handles both sides as Mitsuba's
    /// does (black from inside unless it transmits). `eta`, or `specular` (0.5 by default)
    /// standing for `eta = 2 / (1 - sqrt(0.08 specular)) - 1`; the sampling rates change only
    /// the noise, and raydiant keeps its own (a warning says so).
    fn principled(&mut self, props: &HashMap<String, Node>) -> Result<MaterialSpec, Error> {
        let eta = match (props.get("eta"), props.get("specular")) {
            (Some(&e), Some(_)) => {
                return Err(self
                    .at(e)
                    .error("principled: give eta or specular, not both"))
            }
            (Some(&e), None) => self.number(e)?,
            (None, s) => {
                let specular = match s {
                    Some(&s) => self.number(s)?,
                    None => 0.5,
                };
                if !(0.0..12.5).contains(&specular) {
                    return Err(self.at(props["specular"]).error(format!(
                        "principled: specular {specular} must be at least 0 and below 12.5"
                    )));
                }
                crate::material::principled::eta_of_specular(specular.max(1e-3))
            }
        };
        if !(eta > 0.0 && eta.is_finite()) {
            return Err(self
                .at(props["eta"])
                .error(format!("principled: eta {eta} must be above 0")));
        }
        for k in [
            "main_specular_sampling_rate",
            "clearcoat_sampling_rate",
            "diffuse_reflectance_sampling_rate",
        ] {
            if let Some(&r) = props.get(k) {
                self.number(r)?;
                self.b.warn(format!(
                    "{}: principled's {k} changes only how it is sampled; raydiant samples by its own rates (the same image, other noise)",
                    self.at(r)
                ));
            }
        }
        let mut w: [Input; 9] = std::array::from_fn(|_| Input::scalar(0.0));
        for (slot, k) in w.iter_mut().zip(crate::material::PRINCIPLED_WEIGHTS) {
            *slot = self.input(props, k, Color::ZERO)?;
        }
        Ok(MaterialSpec {
            color: Some(self.input(props, "base_color", Color::splat(0.5))?),
            roughness: self.input(props, "roughness", Color::splat(0.5))?,
            classic: Classic {
                ior: eta,
                ..Classic::default()
            },
            ..MaterialSpec::new(ModelSpec::Principled(Box::new(w)))
        })
    }

    /// A dielectric's or plastic's `specular_reflectance`, where given: raydiant's
    /// `specular_tint`.
    fn specular_tint(&mut self, props: &HashMap<String, Node>) -> Result<Option<Input>, Error> {
        if !props.contains_key("specular_reflectance") {
            return Ok(None);
        }
        self.input(props, "specular_reflectance", Color::ONE)
            .map(Some)
    }

    /// Mitsuba's default BSDF: diffuse, reflectance 0.5.
    fn default_bsdf() -> MaterialSpec {
        MaterialSpec {
            color: Some(Input::Value(Color::splat(0.5))),
            ..MaterialSpec::new(ModelSpec::Diffuse)
        }
    }

    /// A rough BSDF's `distribution` (Beckmann unless `ggx`) and `alpha` (raydiant's roughness
    /// is its square root), or a conductor's `alpha_u` and `alpha_v` (anisotropic, `u` along
    /// the surface's `dp/du`).
    fn microfacet(
        &mut self,
        props: &HashMap<String, Node>,
        s: &mut MaterialSpec,
        anisotropic: bool,
    ) -> Result<(), Error> {
        use crate::material::microfacet::Distribution;
        s.distribution = match props.get("distribution") {
            None => Distribution::Beckmann,
            Some(&d) => match self.attr(d, "value")?.as_str() {
                "beckmann" => Distribution::Beckmann,
                "ggx" => Distribution::Ggx,
                v => {
                    return Err(self
                        .at(d)
                        .error(format!("distribution {v:?}: beckmann or ggx")))
                }
            },
        };
        match (
            self.alpha_root(props, "alpha_u")?,
            self.alpha_root(props, "alpha_v")?,
        ) {
            (Some(u), Some(v)) if anisotropic => {
                if props.contains_key("alpha") {
                    return Err(self
                        .at(props["alpha"])
                        .error("give alpha, or alpha_u and alpha_v, not both"));
                }
                s.roughness = u;
                s.roughness_v = Some(v);
            }
            (None, None) => {
                s.roughness = self
                    .alpha_root(props, "alpha")?
                    .unwrap_or(Input::scalar(0.1f32.sqrt()));
            }
            _ => {
                let k = if props.contains_key("alpha_u") {
                    "alpha_u"
                } else {
                    "alpha_v"
                };
                return Err(self
                    .at(props[k])
                    .error("alpha_u and alpha_v come together, on a roughconductor"));
            }
        }
        Ok(())
    }

    /// A roughness from Mitsuba's `alpha` parameter `k`: `sqrt(alpha)`. `None` where absent.
    fn alpha_root(
        &mut self,
        props: &HashMap<String, Node>,
        k: &str,
    ) -> Result<Option<Input>, Error> {
        if !props.contains_key(k) {
            return Ok(None);
        }
        match self.input(props, k, Color::splat(0.1))? {
            Input::Value(a) => Ok(Some(Input::scalar(a.x.max(0.0).sqrt().min(1.0)))),
            Input::Texture(_) => Err(self.not_yet(props[k], &format!("a textured {k}"))),
        }
    }

    fn boolean(&self, n: Node) -> Result<bool, Error> {
        match self.attr(n, "value")?.as_str() {
            "true" => Ok(true),
            "false" => Ok(false),
            v => Err(self.at(n).error(format!("{v:?} is not true or false"))),
        }
    }

    /// A colour or scalar parameter that may be a texture: a value (as
    /// [`Reader::color_prop`]), a nested `<texture>`, or a `<ref>` to a texture by id. (An
    /// 8-bit bitmap is decoded as Mitsuba decodes it, through the sRGB curve unless `raw`,
    /// whatever reads it.)
    fn input(
        &mut self,
        props: &HashMap<String, Node>,
        name: &str,
        default: Color,
    ) -> Result<Input, Error> {
        match props.get(name) {
            Some(&t) if matches!(t.tag_name().name(), "texture" | "ref") => {
                Ok(Input::Texture(self.texture_input(t)?))
            }
            _ => Ok(Input::Value(self.color_prop(props, name, default)?)),
        }
    }

    /// A nested `<texture>` or a `<ref>` to one.
    fn texture_input(&mut self, t: Node) -> Result<TextureRef, Error> {
        if t.tag_name().name() == "ref" {
            self.texture_ref(t)
        } else {
            self.texture(t)
        }
    }

    /// A `<ref id>` to a texture defined at the top of the scene.
    fn texture_ref(&self, r: Node) -> Result<TextureRef, Error> {
        let id = self.attr(r, "id")?;
        match self.textures.get(&id) {
            Some(t) => Ok(t.clone()),
            None => Err(self
                .at(r)
                .error(format!("no texture with id {id:?} (before this)"))),
        }
    }

    /// A `<texture>`: `bitmap`, `checkerboard` or `mesh_attribute`.
    fn texture(&mut self, t: Node) -> Result<TextureRef, Error> {
        let kind = self.attr(t, "type")?;
        let props = self.props(t);
        let at = self.at(t);
        // to_uv's 2D part: (u, v) -> (m00 u + m01 v + m03, m10 u + m11 v + m13)
        let to_uv = match props.get("to_uv") {
            Some(&x) => {
                let m = self.transform(x)?;
                glam::Affine2::from_cols(
                    glam::Vec2::new(m.x_axis.x, m.x_axis.y),
                    glam::Vec2::new(m.y_axis.x, m.y_axis.y),
                    glam::Vec2::new(m.w_axis.x, m.w_axis.y),
                )
            }
            None => glam::Affine2::IDENTITY,
        };
        let spec = match kind.as_str() {
            "bitmap" => {
                self.only(
                    t,
                    &props,
                    &["filename", "filter_type", "wrap_mode", "raw", "to_uv"],
                )?;
                let file = match props.get("filename") {
                    Some(&f) => self.resolve(&self.attr(f, "value")?),
                    None => return Err(at.error("bitmap: no filename")),
                };
                let nearest = match props.get("filter_type") {
                    None => false,
                    Some(&f) => match self.attr(f, "value")?.as_str() {
                        "bilinear" => false,
                        "nearest" => true,
                        v => {
                            return Err(self
                                .at(f)
                                .error(format!("filter_type {v:?}: bilinear or nearest")))
                        }
                    },
                };
                // Mitsuba decodes an 8-bit image through the sRGB curve unless it is `raw`,
                // whatever reads it (a roughness too)
                let raw = match props.get("raw") {
                    Some(&r) => self.boolean(r)?,
                    None => false,
                };
                let wrap = match props.get("wrap_mode") {
                    None => Wrap::Repeat,
                    Some(&w) => match self.attr(w, "value")?.as_str() {
                        "repeat" => Wrap::Repeat,
                        "mirror" => Wrap::Mirror,
                        "clamp" => Wrap::Clamp,
                        v => {
                            return Err(self
                                .at(w)
                                .error(format!("wrap_mode {v:?}: repeat, mirror or clamp")))
                        }
                    },
                };
                // Mitsuba's v runs down the image from its top row, raydiant's up from the
                // bottom: the lookup is at (u, 1 - v) of to_uv's uv
                let flip = glam::Affine2::from_cols(glam::Vec2::X, -glam::Vec2::Y, glam::Vec2::Y);
                TextureSpec::Image {
                    file,
                    bytes: None,
                    mapping: crate::texture::Mapping {
                        set: 0,
                        transform: flip * to_uv,
                        wrap: [wrap; 2],
                        nearest,
                    },
                    alpha: false,
                    encoding: if raw {
                        ImageEncoding::Linear
                    } else {
                        ImageEncoding::Srgb
                    },
                }
            }
            "checkerboard" => {
                self.only(t, &props, &["color0", "color1", "to_uv"])?;
                // Mitsuba's squares are half a uv unit: color0 where the fractions of u and v
                // are on the same side of 1/2, raydiant's `even` at scale 2
                let s = to_uv.matrix2;
                if s.x_axis.y != 0.0
                    || s.y_axis.x != 0.0
                    || s.x_axis.x != s.y_axis.y
                    || to_uv.translation != glam::Vec2::ZERO
                {
                    return Err(self.not_yet(
                        props["to_uv"],
                        "a checkerboard's to_uv other than one scale for u and v",
                    ));
                }
                TextureSpec::Checker {
                    even: self.color_prop(&props, "color0", Color::splat(0.4))?,
                    odd: self.color_prop(&props, "color1", Color::splat(0.2))?,
                    scale: 2.0 * s.x_axis.x,
                }
            }
            "mesh_attribute" => {
                self.only(t, &props, &["name"])?;
                let name = match props.get("name") {
                    Some(&p) => self.attr(p, "value")?,
                    None => return Err(at.error("mesh_attribute: no name")),
                };
                if name != "vertex_color" {
                    return Err(self.not_yet(t, &format!("the mesh attribute {name:?}")));
                }
                TextureSpec::VertexColor { alpha: false }
            }
            other => return Err(self.not_yet(t, &format!("the texture {other:?}"))),
        };
        Ok(TextureRef::Id(self.b.texture(None, spec, &at)?))
    }

    fn shape(&mut self, n: Node) -> Result<(), Error> {
        match self.attr(n, "type")?.as_str() {
            "shapegroup" => return self.shapegroup(n),
            "instance" => return self.instance(n),
            _ => {}
        }
        let (object, light) = self.shape_object(n)?;
        let id = self.b.object(object, &self.at(n))?;
        self.objects += 1;
        if let Some(at) = light {
            self.b.light(
                LightSpec::Area {
                    object: ObjectRef::Id(id),
                    samples: 1,
                    two_sided: false,
                },
                &at,
            )?;
        }
        Ok(())
    }

    /// `<shape type="shapegroup" id>`: shapes kept under the id, not placed themselves.
    fn shapegroup(&mut self, n: Node) -> Result<(), Error> {
        let id = self.attr(n, "id")?;
        let mut members = Vec::new();
        for c in n.children().filter(|c| c.is_element()) {
            if c.tag_name().name() != "shape" {
                return Err(self.at(c).error(format!(
                    "<{}> in a shapegroup: it holds shapes",
                    c.tag_name().name()
                )));
            }
            if matches!(c.attribute("type"), Some("shapegroup" | "instance")) {
                return Err(self.not_yet(c, "a shapegroup or instance inside a shapegroup"));
            }
            let (object, light) = self.shape_object(c)?;
            if light.is_some() {
                return Err(self
                    .at(c)
                    .error("an emitter in a shapegroup (Mitsuba's instances do not emit)"));
            }
            members.push(object);
        }
        if members.is_empty() {
            return Err(self.at(n).error(format!("shapegroup {id:?}: no shapes")));
        }
        self.groups.insert(id, members);
        Ok(())
    }

    /// `<shape type="instance">`: a shapegroup's shapes placed again by the instance's
    /// `to_world` (meshes shared, not copied).
    fn instance(&mut self, n: Node) -> Result<(), Error> {
        let props = self.props(n);
        self.only(n, &props, &["to_world"])?;
        let m = self.to_world(&props)?.map_or(Mat4::IDENTITY, |x| x.0);
        let Some(r) = n
            .children()
            .find(|c| c.is_element() && c.tag_name().name() == "ref")
        else {
            return Err(self.at(n).error("instance: no <ref id> to a shapegroup"));
        };
        let id = self.attr(r, "id")?;
        let Some(members) = self.groups.get(&id).cloned() else {
            return Err(self
                .at(r)
                .error(format!("no shapegroup with id {id:?} (before this)")));
        };
        let at = self.at(n);
        for mut o in members {
            let inner = o.transform.as_ref().map_or(Affine3A::IDENTITY, |t| t.m);
            o.transform = Some(
                Transform::new(Affine3A::from_mat4(m) * inner)
                    .ok_or_else(|| at.error("instance: to_world cannot be inverted"))?,
            );
            self.b.object(o, &at)?;
            self.objects += 1;
        }
        Ok(())
    }

    /// A shape as an object, not yet added, and where its area light is (if it has one).
    fn shape_object(&mut self, n: Node) -> Result<(ObjectSpec, Option<Location>), Error> {
        let kind = self.attr(n, "type")?;
        let props = self.props(n);
        let at = self.at(n);
        let allowed: &[&str] = match kind.as_str() {
            "sphere" => &["to_world", "center", "radius", "flip_normals"],
            "cylinder" => &["to_world", "p0", "p1", "radius", "flip_normals"],
            "obj" | "ply" => &["to_world", "filename", "face_normals", "flip_normals"],
            "serialized" => &[
                "to_world",
                "filename",
                "shape_index",
                "face_normals",
                "flip_normals",
            ],
            "rectangle" | "disk" => &["to_world", "flip_normals"],
            _ => &["to_world"],
        };
        self.only(n, &props, allowed)?;
        let world = self.to_world(&props)?;
        let m = world.as_ref().map_or(Mat4::IDENTITY, |x| x.0);
        let flip = match props.get("flip_normals") {
            Some(&p) => self.boolean(p)?,
            None => false,
        };
        // the material: nested or by reference
        let mut material = None;
        let mut emitter = None;
        for c in n.children().filter(|c| c.is_element()) {
            match c.tag_name().name() {
                "bsdf" => material = Some(self.bsdf(c)?),
                "ref" => {
                    let id = self.attr(c, "id")?;
                    material = Some(*self.bsdfs.get(&id).ok_or_else(|| {
                        self.at(c)
                            .error(format!("no BSDF with id {id:?} (before this)"))
                    })?);
                }
                "emitter" => emitter = Some(c),
                _ => {}
            }
        }
        let transform = |m: Mat4| -> Result<Option<Transform>, Error> {
            if m == Mat4::IDENTITY {
                return Ok(None);
            }
            Transform::new(Affine3A::from_mat4(m))
                .map(Some)
                .ok_or_else(|| at.error("to_world cannot be inverted"))
        };
        let mut object = match kind.as_str() {
            // a quad in world coordinates (an affine map keeps a parallelogram one)
            "rectangle" => {
                let p = |x: f32, y: f32| m.transform_point3a(Vec3::new(x, y, 0.0));
                let c = p(-1.0, -1.0);
                let (eu, ev) = (p(1.0, -1.0) - c, p(-1.0, 1.0) - c);
                // the normal is eu x ev: flipped, the edges swap (and u with v)
                let (eu, ev) = if flip { (ev, eu) } else { (eu, ev) };
                ObjectSpec::new(Shape::Quad(Quad::new(c, eu, ev)))
            }
            "cube" => {
                let mut o = ObjectSpec::new(Shape::Cuboid(Cuboid::new(-Vec3::ONE, Vec3::ONE)));
                o.transform = transform(m)?;
                o
            }
            "sphere" => {
                let c = match props.get("center") {
                    Some(&p) => self.vec3(p)?,
                    None => Vec3::ZERO,
                };
                let r = self.float_prop(&props, "radius", 1.0)?;
                if !(r > 0.0) {
                    return Err(at.error(format!("sphere: radius {r} must be above 0")));
                }
                // raydiant's unit sphere has its pole on +y and u = 1/2 + atan2(z, x) / 2 pi;
                // Mitsuba's has its pole on +z and u = atan2(y, x) / 2 pi: (x, y, z) ->
                // (-x, -z, y) takes one onto the other, uv, dp/du and all (a mirror: the two
                // parametrisations turn opposite ways)
                let onto = Mat4::from_cols(
                    -Vec3::X.extend(0.0),
                    Vec3::Z.extend(0.0),
                    -Vec3::Y.extend(0.0),
                    glam::Vec4::W,
                );
                let placed = m
                    * Mat4::from_translation(c.into())
                    * Mat4::from_scale(glam::Vec3::splat(r))
                    * onto;
                let mut o = ObjectSpec::new(Shape::Sphere(Sphere::new(Vec3::ZERO, 1.0)));
                o.transform = transform(placed)?;
                if flip {
                    return Err(self.not_yet(props["flip_normals"], "a sphere's flip_normals"));
                }
                o
            }
            "disk" => {
                let nz = if flip { -Vec3::Z } else { Vec3::Z };
                let mut o = ObjectSpec::new(Shape::Disk(Disk::new(Vec3::ZERO, nz, 1.0, 0.0)));
                o.transform = transform(m)?;
                o
            }
            "cylinder" => {
                if flip {
                    return Err(self.not_yet(props["flip_normals"], "a cylinder's flip_normals"));
                }
                let p0 = match props.get("p0") {
                    Some(&p) => self.vec3(p)?,
                    None => Vec3::ZERO,
                };
                let p1 = match props.get("p1") {
                    Some(&p) => self.vec3(p)?,
                    None => Vec3::Z,
                };
                let r = self.float_prop(&props, "radius", 1.0)?;
                if p0 == p1 || !(r > 0.0) {
                    return Err(
                        at.error("cylinder: p0 and p1 must differ and the radius be above 0")
                    );
                }
                // Mitsuba's cylinder is open at both ends
                let mut o = ObjectSpec::new(Shape::Cylinder(Cylinder::new(p0, p1, r, false)));
                o.transform = transform(m)?;
                o
            }
            "obj" | "ply" | "serialized" => {
                let fname = match props.get("filename") {
                    Some(&f) => self.attr(f, "value")?,
                    None => return Err(at.error(format!("{kind}: no filename"))),
                };
                let face_normals = match props.get("face_normals") {
                    Some(&p) => self.boolean(p)?,
                    None => false,
                };
                let index = match props.get("shape_index") {
                    None => 0,
                    Some(&p) => {
                        let v = self.number(p)?;
                        if !(v >= 0.0 && v.fract() == 0.0 && v < u32::MAX as f32) {
                            return Err(self
                                .at(p)
                                .error(format!("shape_index {v}: a whole number from 0")));
                        }
                        v as u32
                    }
                };
                let kind = match kind.as_str() {
                    "obj" => MeshFormat::Obj,
                    "ply" => MeshFormat::Ply,
                    _ => MeshFormat::Serialized(index),
                };
                let path = self.resolve(&fname);
                let id = self.mesh_file(&path, kind, face_normals, flip, &at)?;
                let mut o = ObjectSpec::mesh(id);
                o.transform = transform(m)?;
                o
            }
            other => return Err(self.not_yet(n, &format!("the shape {other:?}"))),
        };
        // an area emitter: the shape's material, glowing (a copy: a BSDF may be shared)
        let glow = match emitter {
            Some(e) if self.attr(e, "type")? == "area" => {
                let ep = self.props(e);
                for (k, &p) in &ep {
                    if k != "radiance" {
                        return Err(self.not_yet(p, &format!("the area emitter's {k:?}")));
                    }
                }
                Some((e, self.color_prop(&ep, "radiance", Color::ONE)?))
            }
            Some(e) => {
                return Err(self
                    .at(e)
                    .error("a shape's emitter must be an area emitter"))
            }
            None => None,
        };
        let mat_mask = material.and_then(|m| self.masks.get(&m).cloned());
        let material = match (material, glow) {
            (m, Some((_, radiance))) => {
                let mut spec = match m {
                    Some(id) => self
                        .specs
                        .get(&id)
                        .cloned()
                        .unwrap_or_else(Self::default_bsdf),
                    // an emitter's default BSDF is black (Mitsuba's: its light alone)
                    None => MaterialSpec {
                        color: Some(Input::Value(Color::ZERO)),
                        ..MaterialSpec::new(ModelSpec::Diffuse)
                    },
                };
                spec.emission = radiance;
                self.b.material(None, spec, &at)?
            }
            (Some(id), None) => id,
            (None, None) => {
                let id = self.add_bsdf(Self::default_bsdf(), &at)?;
                self.one_sided(id, &at)?
            }
        };
        if let Some(m) = mat_mask {
            object.alpha = Some(m);
        }
        object.material = Some(material.into());
        Ok((object, glow.map(|(e, _)| self.at(e))))
    }

    /// A mesh file as Mitsuba reads it: an OBJ's v turned over (Mitsuba's image rows run down
    /// from v = 0, and it flips OBJ's v to keep images the right way up), its vertex normals
    /// dropped for `face_normals`, its faces turned for `flip_normals`. Each way a file is read
    /// is loaded once.
    fn mesh_file(
        &mut self,
        path: &Path,
        format: MeshFormat,
        face_normals: bool,
        flip: bool,
        at: &Location,
    ) -> Result<crate::scene::builder::MeshId, Error> {
        let key = (path.to_path_buf(), format, face_normals, flip);
        if let Some(&id) = self.meshes.get(&key) {
            return Ok(id);
        }
        self.b.input(path);
        let mesh_err = |e: Error| at.error(format!("mesh: {e}"));
        let (mut data, face_normals) = match format {
            MeshFormat::Serialized(index) => {
                let (data, faces) =
                    super::serialized::load_serialized(path, index).map_err(mesh_err)?;
                (data, face_normals || faces)
            }
            _ => (
                super::import::load_mesh(path).map_err(mesh_err)?.data,
                face_normals,
            ),
        };
        data.materials.clear();
        if format == MeshFormat::Obj {
            for uv in &mut data.uvs {
                uv[1] = 1.0 - uv[1];
            }
        }
        if face_normals {
            data.normals.clear();
        } else if data.normals.is_empty() {
            data.normals = angle_weighted_normals(&data.positions, &data.indices);
        }
        if flip {
            for t in &mut data.indices {
                t.swap(1, 2);
            }
            for n in &mut data.normals {
                *n = n.map(|c| -c);
            }
        }
        if data.indices.is_empty() {
            return Err(at.error(format!("mesh {}: has no triangles", path.display())));
        }
        let id = self.b.mesh(data, Vec::new(), at)?;
        self.meshes.insert(key, id);
        Ok(id)
    }

    fn emitter(&mut self, n: Node) -> Result<(), Error> {
        let kind = self.attr(n, "type")?;
        let props = self.props(n);
        let at = self.at(n);
        match (kind.as_str(), ()) {
            ("area", _) => Err(at.error("an area emitter belongs inside a <shape>")),
            ("point", ()) => {
                let position = match props.get("position") {
                    Some(&p) => self.vec3(p)?,
                    None => self
                        .to_world(&props)?
                        .map_or(Vec3::ZERO, |(m, _)| m.transform_point3a(Vec3::ZERO)),
                };
                let intensity = self.color_prop(&props, "intensity", Color::ONE)?;
                self.b.light(
                    LightSpec::Point {
                        position,
                        intensity,
                        falloff: crate::light::Falloff::InverseSquare,
                        body: None,
                    },
                    &at,
                )
            }
            ("directional", ()) => {
                let direction = match props.get("direction") {
                    Some(&p) => self.vec3(p)?,
                    None => Vec3::Z,
                };
                let radiance = self.color_prop(&props, "irradiance", Color::ONE)?;
                self.b.light(
                    LightSpec::Directional {
                        direction,
                        radiance,
                    },
                    &at,
                )
            }
            ("spot", ()) => {
                self.only(
                    n,
                    &props,
                    &[
                        "to_world",
                        "intensity",
                        "cutoff_angle",
                        "beam_width",
                        "texture",
                    ],
                )?;
                let m = self.to_world(&props)?.map_or(Mat4::IDENTITY, |x| x.0);
                let position = m.transform_point3a(Vec3::ZERO);
                let dir = m.transform_vector3a(Vec3::Z);
                // Mitsuba's spot looks its texture up at (1/2 + x / (2 z tan(cutoff)), the
                // same in y), x, y, z the direction in the light's frame: u grows along the
                // frame's x, Mitsuba's v along its y (found by evaluating its plugin)
                let pattern = match props.get("texture") {
                    Some(&t) => Some(PatternSpec {
                        texture: self.texture_input(t)?,
                        u_axis: m.transform_vector3a(Vec3::X),
                        v_axis: m.transform_vector3a(Vec3::Y),
                    }),
                    None => None,
                };
                let cutoff = self.float_prop(&props, "cutoff_angle", 20.0)?;
                let beam = self.float_prop(&props, "beam_width", cutoff * 0.75)?;
                if !(cutoff > 0.0 && cutoff < 180.0 && beam >= 0.0) {
                    return Err(at.error(format!(
                        "spot: cutoff_angle {cutoff} must be above 0 and below 180, beam_width {beam} at least 0"
                    )));
                }
                self.b.light(
                    LightSpec::Spot {
                        position,
                        look_at: position + dir,
                        intensity: self.color_prop(&props, "intensity", Color::ONE)?,
                        falloff: crate::light::Falloff::InverseSquare,
                        angle: cutoff,
                        soft_edge: (cutoff - beam).max(0.0),
                        edge: crate::light::SpotEdge::Linear,
                        pattern,
                    },
                    &at,
                )
            }
            ("projector", ()) => {
                self.only(n, &props, &["to_world", "irradiance", "scale", "fov"])?;
                let m = self.to_world(&props)?.map_or(Mat4::IDENTITY, |x| x.0);
                let position = m.transform_point3a(Vec3::ZERO);
                let dir = m.transform_vector3a(Vec3::Z);
                let fov = self.float_prop(&props, "fov", 90.0)?;
                if !(fov > 0.0 && fov < 180.0) {
                    return Err(at.error(format!(
                        "projector: fov {fov} must be above 0 and below 180"
                    )));
                }
                let texture = match props.get("irradiance") {
                    Some(&t) if matches!(t.tag_name().name(), "texture" | "ref") => {
                        self.texture_input(t)?
                    }
                    Some(_) => {
                        // one colour: a texture of it alone
                        let c = self.color_prop(&props, "irradiance", Color::ONE)?;
                        let constant = TextureSpec::Scale {
                            a: Input::Value(c),
                            b: Input::Value(Color::ONE),
                        };
                        TextureRef::Id(self.b.texture(None, constant, &at)?)
                    }
                    None => return Err(at.error("projector: no irradiance (a texture, its slide)")),
                };
                // Mitsuba's projector is its perspective camera turned around: u grows along
                // the frame's -x, v along its -y, fov across the width; the intensity is
                // pi scale times the texture over cos^3 (found by evaluating its plugin: the
                // irradiance on the plane one unit ahead is pi scale times the texel)
                let scale = self.float_prop(&props, "scale", 1.0)?;
                self.b.light(
                    LightSpec::Projector {
                        position,
                        look_at: position + dir,
                        intensity: Color::splat(std::f32::consts::PI * scale),
                        fov,
                        pattern: PatternSpec {
                            texture,
                            u_axis: m.transform_vector3a(-Vec3::X),
                            v_axis: m.transform_vector3a(-Vec3::Y),
                        },
                    },
                    &at,
                )
            }
            ("constant", ()) => {
                let c = self.color_prop(&props, "radiance", Color::ONE)?;
                self.b.background = super::Background::Environment(Arc::new(
                    crate::light::Environment::constant(c),
                ));
                Ok(())
            }
            ("envmap", ()) => {
                self.only(
                    n,
                    &props,
                    &["filename", "scale", "to_world", "mis_compensation"],
                )?;
                let Some(&f) = props.get("filename") else {
                    return Err(at.error("envmap: no filename"));
                };
                let path = self.resolve(&self.attr(f, "value")?);
                // mis_compensation changes only how directions are drawn, not what they see:
                // read and left to raydiant's own density
                if let Some(&m) = props.get("mis_compensation") {
                    self.boolean(m)?;
                }
                // Mitsuba turns the map by to_world's inverse applied to a direction: its
                // rotation (a translation moves nothing at infinity)
                let to_world = match self.to_world(&props)? {
                    None => None,
                    Some((m, tat)) => {
                        let r = glam::Mat3A::from_mat4(m);
                        crate::light::environment::check_rotation(r)
                            .map_err(|e| tat.error(format!("envmap: to_world {e}")))?;
                        Some(r)
                    }
                };
                let options = crate::light::EnvOptions {
                    scale: self.float_prop(&props, "scale", 1.0)?,
                    rotation_degrees: 0.0,
                    to_world,
                    filter: crate::light::EnvFilter::BilinearPoles,
                };
                if !(options.scale > 0.0) {
                    return Err(
                        at.error(format!("envmap: scale {} must be above 0", options.scale))
                    );
                }
                self.b.environment(&path, &options, &self.at(f))
            }
            (other, _) => Err(self.not_yet(n, &format!("the emitter {other:?}"))),
        }
    }
}

/// Vertex normals for a mesh file without them, as Mitsuba makes them: each face's unit
/// normal added to its corners weighted by the face's angle there (Thürmer and Wüthrich's
/// mean, which a vertex's fan of thin triangles does not sway).
fn angle_weighted_normals(positions: &[[f32; 3]], indices: &[[u32; 3]]) -> Vec<[f32; 3]> {
    let mut normals = vec![Vec3::ZERO; positions.len()];
    let p = |i: u32| Vec3::from(positions[i as usize]);
    for t in indices {
        let v = [p(t[0]), p(t[1]), p(t[2])];
        let n = (v[1] - v[0]).cross(v[2] - v[0]).normalize_or_zero();
        if n == Vec3::ZERO {
            continue;
        }
        for j in 0..3 {
            let d0 = (v[(j + 1) % 3] - v[j]).normalize_or_zero();
            let d1 = (v[(j + 2) % 3] - v[j]).normalize_or_zero();
            normals[t[j] as usize] += n * d0.dot(d1).clamp(-1.0, 1.0).acos();
        }
    }
    normals
        .into_iter()
        .map(|n| {
            let n = n.normalize_or_zero();
            [n.x, n.y, n.z]
        })
        .collect()
}

/// Mitsuba's conductor presets as its RGB variants see them: the complex index `eta + i k` of
/// each, reduced from its spectral data to linear sRGB by Mitsuba itself (3.9.1, `scalar_rgb`,
/// read back with `mi.traverse` of a `conductor` of that `material`). raydiant's own reduction
/// of pbrt-v4's tables differs by a few percent, which Mitsuba's z-test sees.
const MITSUBA_METALS: &[(&str, [f32; 3], [f32; 3])] = &[
    (
        "a-C",
        [2.94405, 2.22714, 1.96816],
        [0.887465, 0.799299, 0.81529],
    ),
    (
        "Ag",
        [0.155276, 0.116728, 0.138388],
        [4.82835, 3.12222, 2.1469],
    ),
    ("Al", [1.6575, 0.880405, 0.521244], [9.22381, 6.2695, 4.837]),
    (
        "AlAs",
        [3.6053, 3.23294, 2.21632],
        [0.000679437, 0.0, 0.00751271],
    ),
    ("AlSb", [0.0, 4.13937, 4.66925], [0.0, 0.0940091, 1.30057]),
    (
        "Au",
        [0.143036, 0.375307, 1.44205],
        [3.983, 2.38556, 1.60336],
    ),
    (
        "Be",
        [4.18501, 3.18503, 2.78406],
        [3.83547, 3.01012, 2.86899],
    ),
    ("Cr", [4.36967, 2.91651, 1.6549], [5.20655, 4.23131, 3.7547]),
    ("CsI", [2.1449, 1.70232, 1.66243], [0.0, 0.0, 0.0]),
    (
        "Cu",
        [0.201005, 0.92375, 1.10222],
        [3.91326, 2.45305, 2.14209],
    ),
    (
        "Cu2O",
        [3.55177, 2.94987, 2.75188],
        [0.114207, 0.193897, 0.606134],
    ),
    (
        "CuO",
        [3.24754, 2.44781, 2.21022],
        [0.52109, 0.570031, 0.722179],
    ),
    ("d-C", [2.70872, 2.31883, 2.2289], [0.0, 0.0, 0.0]),
    (
        "Hg",
        [2.39894, 1.44003, 0.90957],
        [6.32759, 4.37192, 3.42176],
    ),
    (
        "HgTe",
        [4.77904, 3.2312, 2.6599],
        [1.63161, 1.58081, 1.72929],
    ),
    (
        "Ir",
        [3.0863, 2.08219, 1.61791],
        [5.59215, 4.06709, 3.26731],
    ),
    (
        "K",
        [0.0640432, 0.0464098, 0.0381849],
        [2.1042, 1.34894, 0.913126],
    ),
    (
        "Li",
        [0.265791, 0.195618, 0.220949],
        [3.54015, 2.31112, 1.66861],
    ),
    (
        "MgO",
        [2.08958, 1.65072, 1.59488],
        [4.3327e-12, 0.0, 2.49865e-11],
    ),
    (
        "Mo",
        [4.48397, 3.52513, 2.77631],
        [4.11144, 3.42083, 3.15061],
    ),
    (
        "Na_palik",
        [0.0602694, 0.0561409, 0.0619884],
        [3.17927, 2.11249, 1.57904],
    ),
    (
        "Nb",
        [3.42007, 2.79009, 2.39563],
        [3.44139, 2.73767, 2.57975],
    ),
    (
        "Ni_palik",
        [2.3673, 1.66337, 1.46708],
        [4.49881, 3.05015, 2.34544],
    ),
    (
        "Rh",
        [2.58579, 1.86022, 1.55426],
        [6.78226, 4.70299, 3.97607],
    ),
    (
        "Se",
        [4.05831, 2.84294, 2.82085],
        [0.75405, 0.638444, 0.521808],
    ),
    (
        "SiC",
        [3.17234, 2.52597, 2.47937],
        [7.53766e-07, 0.0, 1.01925e-05],
    ),
    ("SnTe", [4.52425, 1.98164, 1.28159], [0.0, 0.0, 0.0]),
    (
        "Ta",
        [2.06272, 2.39294, 2.62793],
        [2.40836, 1.74149, 1.94703],
    ),
    (
        "Te",
        [7.39023, 4.4821, 2.63711],
        [3.25602, 3.52706, 3.29205],
    ),
    ("ThF4", [1.83071, 1.44223, 1.38765], [0.0, 0.0, 0.0]),
    (
        "TiC",
        [3.70053, 2.83742, 2.58229],
        [3.26564, 2.35159, 2.17279],
    ),
    (
        "TiN",
        [1.64845, 1.15052, 1.37982],
        [3.36833, 1.9435, 1.10207],
    ),
    (
        "TiO2",
        [3.45661, 2.80174, 2.90517],
        [0.000105265, 0.0, 0.000652887],
    ),
    (
        "VC",
        [3.65757, 2.75274, 2.53267],
        [3.0683, 2.19869, 1.96319],
    ),
    (
        "V_palik",
        [4.27758, 3.51295, 2.76107],
        [3.4913, 2.88945, 3.11152],
    ),
    (
        "VN",
        [2.8656, 2.11919, 1.94009],
        [3.03224, 2.05612, 1.61631],
    ),
    (
        "W",
        [4.37082, 3.30025, 2.99841],
        [3.50064, 2.60487, 2.27323],
    ),
];

fn mitsuba_metal(name: &str) -> Option<Metal> {
    MITSUBA_METALS
        .iter()
        .find(|(n, _, _)| *n == name)
        .map(|(_, eta, k)| Metal {
            eta: Color::from(*eta),
            k: Color::from(*k),
        })
}

/// Mitsuba's named indices of refraction (its `ior.h`).
fn ior_named(name: &str) -> Option<f32> {
    Some(match name {
        "vacuum" => 1.0,
        "helium" => 1.000036,
        "hydrogen" => 1.000132,
        "air" => 1.000277,
        "carbon dioxide" => 1.00045,
        "water" => 1.3330,
        "acetone" => 1.36,
        "ethanol" => 1.361,
        "carbon tetrachloride" => 1.461,
        "glycerol" => 1.4729,
        "benzene" => 1.501,
        "silicone oil" => 1.52045,
        "bromine" => 1.661,
        "water ice" => 1.31,
        "fused quartz" => 1.458,
        "pyrex" => 1.470,
        "acrylic glass" => 1.49,
        "polypropylene" => 1.49,
        "bk7" => 1.5046,
        "sodium chloride" => 1.544,
        "amber" => 1.55,
        "pet" => 1.5750,
        "diamond" => 2.419,
        _ => return None,
    })
}
