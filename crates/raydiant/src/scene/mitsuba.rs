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
    Classic, Input, LightSpec, MaterialId, MaterialSpec, ModelSpec, ObjectRef, ObjectSpec,
    SceneBuilder,
};
use super::Scene;
use crate::error::{Error, Location};
use crate::material::Metal;
use crate::math::{Color, Transform, Vec3};
use crate::shape::{Cuboid, Disk, Quad, Shape, Sphere};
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
    let bytes = crate::files::read_limited(path, crate::files::MAX_SCENE_BYTES, "scene file")?;
    let text = String::from_utf8(bytes).map_err(|e| {
        Location::file(path).error(format!(
            "the file is not UTF-8 text: a bad byte at offset {}",
            e.utf8_error().valid_up_to()
        ))
    })?;
    parse_mitsuba(&text, path, params)
}

/// A Mitsuba scene's text onto a builder (`path` for messages and relative files).
pub fn parse_mitsuba(
    text: &str,
    path: &Path,
    params: &[(String, String)],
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
    };
    let root = doc.root_element();
    if root.tag_name().name() != "scene" {
        return Err(r.at(root).error(format!(
            "the root element is <{}>: a Mitsuba scene is a <scene>",
            root.tag_name().name()
        )));
    }
    match root.attribute("version") {
        Some(v) if v.starts_with("3.") || v.starts_with("2.") => {}
        Some(v) => {
            return Err(r.at(root).error(format!(
                "scene version {v:?}: raydiant reads Mitsuba 3's format (versions 2 and 3)"
            )))
        }
        None => return Err(r.at(root).error("the <scene> has no version")),
    }
    // the defaults first (a parameter given by the caller wins)
    for n in root.children().filter(|n| n.is_element()) {
        if n.tag_name().name() == "default" {
            let name = r.attr_raw(n, "name")?.to_string();
            let value = r.attr_raw(n, "value")?.to_string();
            r.params.entry(name).or_insert(value);
        }
    }
    r.b.settings.integrator = crate::scene::IntegratorKind::Path;
    r.b.settings.max_depth = crate::render::MAX_DEPTH;
    (r.b.settings.width, r.b.settings.height) = (768, 576);
    for n in root.children().filter(|n| n.is_element()) {
        r.element(n)?;
    }
    if let Some((fov, axis, at)) = r.fov.take() {
        r.camera_fov(fov, &axis, &at)?;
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
}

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
            "rgb" | "spectrum" | "float" => {
                let v = self.numbers(n, &self.attr(n, "value")?)?;
                let c = match v[..] {
                    [x] => Color::splat(x),
                    [r, g, b] if n.tag_name().name() == "rgb" => Color::new(r, g, b),
                    _ if n.tag_name().name() == "spectrum" => {
                        return Err(self.not_yet(n, "a spectrum of wavelength-value pairs"))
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
            "include" => Err(self.not_yet(n, "<include>")),
            other => Err(self.not_yet(n, &format!("<{other}>"))),
        }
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
                "hide_emitters" => return Err(self.not_yet(p, "hide_emitters")),
                other => return Err(self.not_yet(p, &format!("integrator parameter {other:?}"))),
            }
        }
        Ok(())
    }

    fn sensor(&mut self, n: Node) -> Result<(), Error> {
        let kind = self.attr(n, "type")?;
        if kind != "perspective" {
            return Err(self.not_yet(n, &format!("sensor {kind:?}")));
        }
        let props = self.props(n);
        let fov = self.float_prop(&props, "fov", 39.3077)?;
        let axis = match props.get("fov_axis") {
            Some(&a) => self.attr(a, "value")?,
            None => "x".into(),
        };
        let m = self.to_world(&props)?.map_or(Mat4::IDENTITY, |x| x.0);
        let eye = m.transform_point3a(Vec3::ZERO);
        let forward = m.transform_vector3a(Vec3::Z);
        let up = m.transform_vector3a(Vec3::Y);
        let cam = crate::camera::Camera::look_at(eye, eye + forward, up, 40.0)
            .map_err(|e| self.at(n).error(format!("sensor: {e:?}")))?;
        self.b.camera = Some(cam);
        self.fov = Some((fov, axis, self.at(n)));
        for c in n.children().filter(|c| c.is_element()) {
            match (c.tag_name().name(), c.attribute("name")) {
                ("sampler", _) => {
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
                (_, Some("fov" | "fov_axis" | "to_world")) => {}
                (_, Some("near_clip" | "far_clip" | "focus_distance")) => {}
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
            c.fov_degrees = hfov;
        }
        Ok(())
    }

    /// A BSDF (and its id, if it has one).
    fn bsdf(&mut self, n: Node) -> Result<MaterialId, Error> {
        let kind = self.attr(n, "type")?;
        let props = self.props(n);
        let at = self.at(n);
        let allowed: &[&str] = match kind.as_str() {
            "diffuse" => &["reflectance"],
            "conductor" => &["material", "eta", "k", "specular_reflectance"],
            "roughconductor" => &[
                "material",
                "eta",
                "k",
                "specular_reflectance",
                "distribution",
                "alpha",
                "sample_visible",
            ],
            "dielectric" | "thindielectric" => &["int_ior", "ext_ior"],
            "roughdielectric" => &[
                "int_ior",
                "ext_ior",
                "distribution",
                "alpha",
                "sample_visible",
            ],
            _ => &[],
        };
        if kind != "twosided" {
            self.only(n, &props, allowed)?;
        }
        let spec = match kind.as_str() {
            "twosided" => {
                let inner: Vec<Node> = n
                    .children()
                    .filter(|c| c.is_element() && c.tag_name().name() == "bsdf")
                    .collect();
                let id = match inner[..] {
                    [one] => self.bsdf(one)?,
                    _ => return Err(self.not_yet(n, "a twosided BSDF of other than one BSDF")),
                };
                // raydiant's opaque models already reflect on both sides
                if let Some(name) = n.attribute("id") {
                    self.bsdfs.insert(name.to_string(), id);
                }
                return Ok(id);
            }
            "diffuse" => MaterialSpec {
                color: Some(Input::Value(self.color_prop(
                    &props,
                    "reflectance",
                    Color::splat(0.5),
                )?)),
                ..MaterialSpec::new(ModelSpec::Diffuse)
            },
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
                            crate::scene::pbrt::named_metal(&name).ok_or_else(|| {
                                self.not_yet(m, &format!("the conductor {name:?}"))
                            })?
                        }
                    }
                    None if props.contains_key("eta") => Metal {
                        eta: self.color_prop(&props, "eta", Color::ZERO)?,
                        k: self.color_prop(&props, "k", Color::ONE)?,
                    },
                    None => Metal {
                        eta: Color::ZERO,
                        k: Color::ONE,
                    },
                };
                let mut s = MaterialSpec::new(ModelSpec::Conductor(metal));
                if let Some(&t) = props.get("specular_reflectance") {
                    s.color = Some(Input::Value(self.color_prop(
                        &props,
                        "specular_reflectance",
                        Color::ONE,
                    )?));
                    let _ = t;
                }
                if kind == "roughconductor" {
                    self.microfacet(&props, &mut s)?;
                }
                s
            }
            "dielectric" | "roughdielectric" | "thindielectric" => {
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
                let eta = ior(self, "int_ior", 1.5046)? / ior(self, "ext_ior", 1.000277)?;
                if !(eta > 0.0 && eta.is_finite()) {
                    return Err(at.error(format!("the relative index {eta} must be above 0")));
                }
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
                if kind == "roughdielectric" {
                    self.microfacet(&props, &mut s)?;
                }
                s
            }
            other => return Err(self.not_yet(n, &format!("the BSDF {other:?}"))),
        };
        let id = self.b.material(None, spec.clone(), &at)?;
        self.specs.insert(id, spec);
        if let Some(name) = n.attribute("id") {
            self.bsdfs.insert(name.to_string(), id);
        }
        Ok(id)
    }

    /// Mitsuba's default BSDF: diffuse, reflectance 0.5.
    fn default_bsdf() -> MaterialSpec {
        MaterialSpec {
            color: Some(Input::Value(Color::splat(0.5))),
            ..MaterialSpec::new(ModelSpec::Diffuse)
        }
    }

    /// A rough BSDF's `alpha` (GGX; raydiant's roughness is its square root).
    fn microfacet(&self, props: &HashMap<String, Node>, s: &mut MaterialSpec) -> Result<(), Error> {
        if let Some(&d) = props.get("distribution") {
            let v = self.attr(d, "value")?;
            if v != "ggx" {
                return Err(self.not_yet(d, &format!("the {v:?} microfacet distribution")));
            }
        } else {
            // Mitsuba's default is Beckmann
            return Err(self.at(props.values().next().copied().unwrap_or_else(|| self.doc.root_element()))
                .error("a rough BSDF without distribution=\"ggx\": Mitsuba's default, Beckmann, is not read yet"));
        }
        if props.contains_key("alpha_u") || props.contains_key("alpha_v") {
            return Err(self.not_yet(props["alpha_u"], "an anisotropic alpha"));
        }
        let alpha = self.float_prop(props, "alpha", 0.1)?;
        s.roughness = Input::scalar(alpha.max(0.0).sqrt().min(1.0));
        Ok(())
    }

    fn shape(&mut self, n: Node) -> Result<(), Error> {
        let kind = self.attr(n, "type")?;
        let props = self.props(n);
        let at = self.at(n);
        let allowed: &[&str] = match kind.as_str() {
            "sphere" => &["to_world", "center", "radius"],
            "obj" | "ply" => &["to_world", "filename", "face_normals", "flip_normals"],
            _ => &["to_world"],
        };
        self.only(n, &props, allowed)?;
        let world = self.to_world(&props)?;
        let m = world.as_ref().map_or(Mat4::IDENTITY, |x| x.0);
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
                ObjectSpec::new(Shape::Quad(Quad::new(
                    c,
                    p(1.0, -1.0) - c,
                    p(-1.0, 1.0) - c,
                )))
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
                let mut o = ObjectSpec::new(Shape::Sphere(Sphere::new(c, r.abs())));
                o.transform = transform(m)?;
                o
            }
            "disk" => {
                let mut o = ObjectSpec::new(Shape::Disk(Disk::new(Vec3::ZERO, Vec3::Z, 1.0, 0.0)));
                o.transform = transform(m)?;
                o
            }
            "obj" | "ply" => {
                let fname = match props.get("filename") {
                    Some(&f) => self.attr(f, "value")?,
                    None => return Err(at.error(format!("{kind}: no filename"))),
                };
                for k in ["face_normals", "flip_normals"] {
                    if let Some(&p) = props.get(k) {
                        if self.attr(p, "value")? == "true" {
                            return Err(self.not_yet(p, k));
                        }
                    }
                }
                let id = self.b.load_mesh(&self.dir.join(fname), true, &at)?;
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
        let material = match (material, glow) {
            (m, Some((_, radiance))) => {
                let mut spec = match m {
                    Some(id) => self
                        .specs
                        .get(&id)
                        .cloned()
                        .unwrap_or_else(Self::default_bsdf),
                    None => Self::default_bsdf(),
                };
                spec.emission = radiance;
                self.b.material(None, spec, &at)?
            }
            (Some(id), None) => id,
            (None, None) => self.b.material(None, Self::default_bsdf(), &at)?,
        };
        object.material = Some(material.into());
        let id = self.b.object(object, &at)?;
        self.objects += 1;
        if let Some((e, _)) = glow {
            self.b.light(
                LightSpec::Area {
                    object: ObjectRef::Id(id),
                    samples: 1,
                    two_sided: false,
                },
                &self.at(e),
            )?;
        }
        Ok(())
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
            ("constant", ()) => {
                let c = self.color_prop(&props, "radiance", Color::ONE)?;
                self.b.background = super::Background::Environment(Arc::new(
                    crate::light::Environment::constant(c),
                ));
                Ok(())
            }
            (other, _) => Err(self.not_yet(n, &format!("the emitter {other:?}"))),
        }
    }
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
