//! From a scene file to a [`Scene`]: parse (serde), then resolve names to indices and turn
//! descriptions into shapes, materials and lights. Every error names the file, line and column.

use super::desc::*;
use super::import;
use super::{Background, Object, RenderSettings, Scene};
use crate::camera::{Camera, CameraError};
use crate::error::Error;
use crate::film::Filter;
use crate::image_io::{Encoding, OutputSettings};
use crate::light::{Emitter, Light};
use crate::material::{Material, Metal, Model, MAX_NESTING};
use crate::math::{Affine3A, Color, Transform, Vec2, Vec3};
use crate::shape::{Cuboid, Cylinder, Disk, Mesh, Plane, Polygon, Quad, Shape, Sphere, Triangle};
use crate::texture::Texture;
use glam::{Mat3A, Mat4};
use std::collections::HashMap;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use toml::Spanned;

/// Reads and builds the scene file at `path`.
pub fn load_scene(path: &Path) -> Result<Scene, Error> {
    let bytes = crate::files::read_limited(path, crate::files::MAX_SCENE_BYTES, "scene file")?;
    let src = String::from_utf8(bytes).map_err(|e| {
        // the place of the first byte that is not UTF-8, counted in the text before it
        let good = e.utf8_error().valid_up_to();
        let bytes = e.as_bytes();
        let before = std::str::from_utf8(&bytes[..good]).unwrap_or_default();
        let cx = Cx::new(path, before);
        cx.err(
            good..good,
            format!(
                "the file is not UTF-8 text: byte 0x{:02x} at offset {good}",
                bytes[good]
            ),
        )
    })?;
    parse_scene(&src, path)
}

/// Builds a scene from the text of a scene file; `path` is used in messages, and relative paths
/// in the file are taken from its folder.
pub fn parse_scene(src: &str, path: &Path) -> Result<Scene, Error> {
    let cx = Cx::new(path, src);
    let desc: SceneDesc = toml::from_str(src).map_err(|e| {
        let span = e.span().unwrap_or(0..0);
        let lines: Vec<&str> = e
            .message()
            .lines()
            .map(str::trim)
            .filter(|l| !l.is_empty())
            .collect();
        cx.err(span, lines.join(": "))
    })?;
    // the keys written in each material's table, for the check that each is read (a second
    // parse of the file, so only when it has materials)
    if !desc.material.is_empty() {
        let written: WrittenKeys = toml::from_str(src).map_err(|e| cx.err(0..0, e.to_string()))?;
        cx.check_material_keys(&desc, &written)?;
    }
    let mut scene = cx.build(desc)?;
    if path.exists() {
        scene.inputs.insert(0, path.to_path_buf());
    }
    Ok(scene)
}

/// The keys each `[material.NAME]` table of a file writes, with their places (read apart from
/// [`SceneDesc`], whose defaults hide which keys were given).
#[derive(serde::Deserialize)]
struct WrittenKeys {
    #[serde(default)]
    material: std::collections::BTreeMap<
        String,
        std::collections::BTreeMap<Spanned<String>, serde::de::IgnoredAny>,
    >,
}

/// What every material reads: its type, its glow, its normal map, the classic ambient term (the
/// Whitted integrator's `C_ambient` for any material) and whether shadow feelers pass it.
const COMMON_KEYS: &[&str] = &[
    "type",
    "emission",
    "normal_map",
    "ambient",
    "transmit_shadows",
];

/// The classic coefficients: a classic material's own, and what the Whitted integrator shows of
/// a two-sided or blend material.
const CLASSIC_KEYS: &[&str] = &[
    "color",
    "texture",
    "diffuse",
    "specular",
    "shininess",
    "reflect",
    "reflect_roughness",
    "transmit",
    "transmit_roughness",
    "ior",
    "total_internal_reflection",
];

/// The keys a material of this type reads besides [`COMMON_KEYS`] (`None`: no `type` given; a
/// classic material, or a conductor if it names a metal).
fn material_keys(kind: Option<MaterialKind>, metal: bool) -> Vec<&'static str> {
    let own: &[&str] = match (kind, metal) {
        (None, true) | (Some(MaterialKind::Conductor), _) => &[
            "metal",
            "metal_eta",
            "metal_k",
            "color",
            "texture",
            "roughness",
            "roughness_texture",
        ],
        (None, false) | (Some(MaterialKind::Classic), _) => CLASSIC_KEYS,
        (Some(MaterialKind::Diffuse), _) => &["color", "texture"],
        (Some(MaterialKind::Dielectric), _) => &[
            "ior",
            "color",
            "texture",
            "roughness",
            "roughness_texture",
            "total_internal_reflection",
        ],
        (Some(MaterialKind::Plastic), _) => {
            &["color", "texture", "ior", "roughness", "roughness_texture"]
        }
        (Some(MaterialKind::TwoSided), _) => &["front", "back"],
        (Some(MaterialKind::Blend), _) => &["a", "b", "weight", "weight_texture"],
    };
    let mut keys: Vec<&str> = COMMON_KEYS.iter().chain(own).copied().collect();
    if matches!(kind, Some(MaterialKind::TwoSided | MaterialKind::Blend)) {
        keys.extend(CLASSIC_KEYS);
    }
    keys
}

/// Resolves an object's `material` name to a material index.
type MaterialOf<'a> = dyn Fn(&Option<Spanned<String>>) -> Result<u32, Error> + 'a;

struct Cx<'a> {
    file: PathBuf,
    src: &'a str,
    /// Textures built so far, by name and whether they are read as data: a texture that many
    /// materials use is read once.
    textures: std::cell::RefCell<HashMap<(String, bool), Texture>>,
    /// The files read so far (meshes, images), for [`Scene::inputs`].
    inputs: std::cell::RefCell<Vec<PathBuf>>,
    /// Warnings met while reading those files.
    warnings: std::cell::RefCell<Vec<String>>,
}

fn v3(v: Vec3D) -> Vec3 {
    Vec3::from(v.0)
}
fn rgb(c: Rgb) -> Color {
    Color::from(c.0)
}

impl<'a> Cx<'a> {
    fn new(path: &Path, src: &'a str) -> Cx<'a> {
        Cx {
            file: path.to_path_buf(),
            src,
            textures: Default::default(),
            inputs: Default::default(),
            warnings: Default::default(),
        }
    }

    /// Notes a file that the scene reads.
    fn read(&self, path: &Path) {
        self.inputs.borrow_mut().push(path.to_path_buf());
    }

    /// A linear (`.exr` or `.hdr`) image the scene reads, made fit to light it: negative values
    /// clamped to zero with a warning, NaN or infinity an error.
    fn linear_image(&self, path: &Path) -> Result<crate::image_io::Image, Error> {
        self.read(path);
        let mut img = crate::image_io::read_linear_image(path)?;
        if let Some(w) = crate::image_io::clamp_radiance(&mut img, path)? {
            self.warnings.borrow_mut().push(w);
        }
        Ok(img)
    }

    /// An error at the byte range `span` of the file.
    fn err(&self, span: Range<usize>, message: String) -> Error {
        let at = span.start.min(self.src.len());
        let before = &self.src[..at];
        let line = before.matches('\n').count() + 1;
        let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
        Error::Scene {
            file: self.file.clone(),
            line,
            column,
            message,
        }
    }

    fn build(&self, d: SceneDesc) -> Result<Scene, Error> {
        let c = d.camera.get_ref();
        // an error about the camera points at the key it is about (the table's own span, which
        // a `[camera]` header does not have, only where no key is to blame)
        let at = |span: Range<usize>| {
            if span == (0..0) {
                d.camera.span()
            } else {
                span
            }
        };
        let (position, look_at, up) = (
            v3(*c.position.get_ref()),
            v3(*c.look_at.get_ref()),
            Vec3::from(c.up.get_ref().0),
        );
        let fov = c.fov.get_ref().0;
        let camera_err = |e: CameraError| {
            let span = match e {
                CameraError::LookAtIsPosition | CameraError::TooFarApart => c.look_at.span(),
                // (the default up is to blame only through the view direction)
                CameraError::UpParallelToView if c.up.span() == (0..0) => c.look_at.span(),
                CameraError::UpParallelToView => c.up.span(),
                CameraError::BadFov => c.fov.span(),
            };
            self.err(at(span), format!("camera: {e}"))
        };
        let mut camera = Camera::look_at(position, look_at, up, fov).map_err(camera_err)?;
        if let Some(w) = &c.screen_window {
            let r = w.get_ref().map(|r| r.0);
            if !(r[0] < r[1] && r[2] < r[3]) {
                return Err(self.err(
                    w.span(),
                    format!(
                        "camera: screen_window {r:?} must have x_min < x_max and y_min < y_max"
                    ),
                ));
            }
            camera.screen_window = Some(r);
        }
        let fov_tan = (fov.to_radians() * 0.5).tan();
        camera.focus_distance = match c.focus_distance {
            Some(f) => f.0,
            None => (look_at - position).length(),
        };
        camera.lens_radius = match (&c.aperture, &c.f_number) {
            (Some(_), Some(n)) => {
                return Err(self.err(
                    n.span(),
                    "camera: give aperture or f_number, not both".into(),
                ))
            }
            (Some(a), None) => a.get_ref().0,
            // focal length from the field of view: f = (sensor width / 2) / tan(fov / 2)
            (None, Some(n)) => c.sensor_width.0 * 0.5 / fov_tan / (2.0 * n.get_ref().0),
            (None, None) => 0.0,
        };
        if let Some(s) = &c.shutter {
            let [open, close] = *s.get_ref();
            if close.0 < open.0 {
                return Err(self.err(
                    s.span(),
                    format!(
                        "camera: shutter closes ({}) before it opens ({})",
                        close.0, open.0
                    ),
                ));
            }
            camera.shutter = [open.0, close.0];
        }
        if c.position_end.is_some() || c.look_at_end.is_some() {
            let p = c
                .position_end
                .as_ref()
                .map_or(position, |p| v3(*p.get_ref()));
            let l = c.look_at_end.as_ref().map_or(look_at, |l| v3(*l.get_ref()));
            let span = c
                .look_at_end
                .as_ref()
                .or(c.position_end.as_ref())
                .map_or(0..0, |s| s.span());
            camera = camera
                .moving_to(p, l, up)
                .map_err(|e| self.err(at(span), format!("camera at the shutter's close: {e}")))?;
        }
        let mut scene = Scene::new(camera);

        scene.settings = RenderSettings {
            width: d.render.resolution.0,
            height: d.render.resolution.1,
            spp: d.render.spp.0,
            seed: d.render.seed,
            max_depth: d.render.max_depth.0,
            integrator: d.render.integrator,
            sampler: d.render.sampler,
            filter: {
                let f = &d.render.filter;
                let r = |default: f32| f.radius.map_or(default, |r| r.0);
                match f.kind {
                    FilterKind::Box => Filter::Box { radius: r(0.5) },
                    FilterKind::Tent => Filter::Tent { radius: r(1.0) },
                    FilterKind::Gaussian => Filter::Gaussian {
                        radius: r(1.5),
                        sigma: f.sigma.map_or(0.5, |s| s.0),
                    },
                    FilterKind::Mitchell => Filter::Mitchell {
                        radius: r(2.0),
                        b: f.b.map_or(1.0 / 3.0, |b| b.0),
                        c: f.c.map_or(1.0 / 3.0, |c| c.0),
                    },
                }
            },
            filter_mode: d.render.filter.mode,
        };
        scene.output = OutputSettings {
            file: d.output.file.as_ref().map(PathBuf::from),
            exposure: d.output.exposure.0,
            tonemap: d.output.tonemap,
            encoding: match d.output.encoding {
                EncodingDesc::Srgb => Encoding::Srgb,
                EncodingDesc::Linear => Encoding::Gamma(1.0),
                EncodingDesc::Gamma => Encoding::Gamma(d.output.gamma.0),
            },
        };
        if let Some(w) = &d.world {
            let wd = w.get_ref();
            scene.ambient_light = rgb(wd.ambient_light);
            scene.background = match (wd.background, wd.background_top, wd.background_bottom) {
                (Some(c), None, None) => Background::Color(rgb(c)),
                (None, Some(t), Some(b)) => Background::Gradient {
                    top: rgb(t),
                    bottom: rgb(b),
                    up: Vec3::from(wd.up.0).normalize(),
                    power: wd.background_power.0,
                },
                (None, None, None) => match &wd.environment {
                    None => Background::Color(Color::ZERO),
                    Some(f) => {
                        let path = self
                            .file
                            .parent()
                            .unwrap_or(Path::new("."))
                            .join(f.get_ref());
                        let img = self
                            .linear_image(&path)
                            .map_err(|e| self.err(f.span(), format!("environment: {e}")))?;
                        Background::Environment(Arc::new(crate::light::Environment::new(
                            img,
                            wd.environment_scale.0,
                            wd.environment_rotation.0,
                        )))
                    }
                },
                _ => return Err(self.err(
                    w.span(),
                    "world: give either background, or both background_top and background_bottom"
                        .into(),
                )),
            };
        }

        // materials: the built-in default first, then the file's, by name
        // (indices are known before any is built: two-sided and blend materials refer to others)
        let materials: HashMap<&str, u32> = d
            .material
            .keys()
            .enumerate()
            .map(|(i, name)| (name.as_str(), i as u32 + 1))
            .collect();
        scene.materials.push(Material::default());
        for (name, m) in &d.material {
            scene.add_material(self.material(name, m, &d, &materials)?);
        }
        self.check_material_cycles(&d, &materials)?;
        let material = |m: &Option<Spanned<String>>| -> Result<u32, Error> {
            match m {
                None => Ok(0),
                Some(s) => materials.get(s.get_ref().as_str()).copied().ok_or_else(|| {
                    self.err(
                        s.span(),
                        format!(
                            "unknown material {:?}{}",
                            s.get_ref(),
                            known(materials.keys())
                        ),
                    )
                }),
            }
        };

        let mut names: HashMap<String, u32> = HashMap::new();
        macro_rules! add {
            ($list:expr, $kind:literal, |$o:ident| $make:expr) => {
                for item in &$list {
                    let $o = item.get_ref();
                    let shape: Result<Shape, String> = $make;
                    let shape = shape
                        .map_err(|m| self.err(item.span(), format!(concat!($kind, ": {}"), m)))?;
                    let obj = Object::new(shape, material(&$o.material)?);
                    self.place(
                        &mut scene,
                        &mut names,
                        obj,
                        &$o.name,
                        &$o.transform,
                        &$o.transform_end,
                    )?;
                }
            };
        }
        add!(d.sphere, "sphere", |o| Ok(Shape::Sphere(Sphere::new(
            v3(o.center),
            o.radius.0
        ))));
        add!(d.plane, "plane", |o| Ok(Shape::Plane(Plane::new(
            v3(o.point),
            Vec3::from(o.normal.0)
        ))));
        add!(d.disk, "disk", |o| {
            if o.inner_radius.0 >= o.radius.0 {
                Err(format!(
                    "inner_radius {} must be less than radius {}",
                    o.inner_radius.0, o.radius.0
                ))
            } else {
                Ok(Shape::Disk(Disk::new(
                    v3(o.center),
                    Vec3::from(o.normal.0),
                    o.radius.0,
                    o.inner_radius.0,
                )))
            }
        });
        add!(d.cylinder, "cylinder", |o| {
            if o.base == o.top {
                Err(format!("base and top are the same point {:?}", o.base.0))
            } else {
                Ok(Shape::Cylinder(Cylinder::new(
                    v3(o.base),
                    v3(o.top),
                    o.radius.0,
                    o.capped,
                )))
            }
        });
        add!(d.triangle, "triangle", |o| {
            let [a, b, c] = o.vertices.map(v3);
            let mut t = Triangle::new(a, b, c);
            t.normals = o.normals.map(|n| n.map(|d| Vec3::from(d.0).normalize()));
            t.uvs = o.uvs.map(|u| u.map(|[x, y]| Vec2::new(x.0, y.0)));
            if t.double_area() > 0.0 {
                Ok(Shape::Triangle(t))
            } else {
                Err(format!(
                    "degenerate (no area): vertices {:?}",
                    o.vertices.map(|v| v.0)
                ))
            }
        });
        add!(d.polygon, "polygon", |o| Polygon::new(
            o.vertices.iter().map(|v| v3(*v)).collect()
        )
        .map(Shape::Polygon)
        .map_err(|e| e.to_string()));
        add!(d.quad, "quad", |o| {
            let (u, v) = (v3(o.edge_u), v3(o.edge_v));
            if u.cross(v).length_squared() > 0.0 {
                Ok(Shape::Quad(Quad::new(v3(o.corner), u, v)))
            } else {
                Err(format!(
                    "edge_u {:?} and edge_v {:?} are parallel or zero",
                    o.edge_u.0, o.edge_v.0
                ))
            }
        });
        add!(d.cube, "box", |o| {
            let (a, b) = (v3(o.min), v3(o.max));
            if (b - a).abs().min_element() > 0.0 {
                Ok(Shape::Cuboid(Cuboid::new(a, b)))
            } else {
                Err(format!(
                    "min {:?} and max {:?} give a box with no volume",
                    o.min.0, o.max.0
                ))
            }
        });

        self.meshes(&d, &mut scene, &material, &mut names)?;

        for l in &d.point_light {
            let ld = l.get_ref();
            let body = match &ld.body {
                None => None,
                Some(b) => Some(*names.get(b.get_ref()).ok_or_else(|| {
                    self.err(
                        b.span(),
                        format!(
                            "point_light: body {:?} names no object{}",
                            b.get_ref(),
                            known(names.keys())
                        ),
                    )
                })?),
            };
            scene.lights.push(Light::Point {
                position: v3(ld.position),
                intensity: rgb(ld.color) * ld.intensity.0,
                falloff: ld.falloff,
                body,
            });
        }
        for l in &d.directional_light {
            let ld = l.get_ref();
            scene.lights.push(Light::Directional {
                to_light: -Vec3::from(ld.direction.0).normalize(),
                radiance: rgb(ld.color) * ld.intensity.0,
            });
        }
        for l in &d.spot_light {
            let ld = l.get_ref();
            let axis = (v3(ld.look_at) - v3(ld.position)).normalize_or_zero();
            if axis == Vec3::ZERO {
                return Err(self.err(
                    l.span(),
                    "spot_light: look_at is the light's position".into(),
                ));
            }
            let outer = ld.angle.0;
            if outer >= 180.0 || ld.soft_edge.0 > outer {
                return Err(self.err(
                    l.span(),
                    format!(
                        "spot_light: angle {outer} must be below 180 and soft_edge {} no larger than it",
                        ld.soft_edge.0
                    ),
                ));
            }
            scene.lights.push(Light::Spot {
                position: v3(ld.position),
                axis,
                intensity: rgb(ld.color) * ld.intensity.0,
                falloff: ld.falloff,
                cos_outer: outer.to_radians().cos(),
                cos_inner: (outer - ld.soft_edge.0).to_radians().cos(),
            });
        }
        for l in &d.area_light {
            let ld = l.get_ref();
            let name = ld.object.get_ref();
            let idx = *names.get(name).ok_or_else(|| {
                self.err(
                    ld.object.span(),
                    format!(
                        "area_light: object {name:?} names no object{}",
                        known(names.keys())
                    ),
                )
            })?;
            let obj = &scene.objects[idx as usize];
            let radiance = scene.materials[obj.material as usize].emission;
            if radiance == Color::ZERO {
                return Err(self.err(
                    ld.object.span(),
                    format!("area_light: object {name:?} has a material with no emission"),
                ));
            }
            let emitter = emitter_of(obj)
                .map_err(|m| self.err(ld.object.span(), format!("area_light: {name:?} {m}")))?;
            scene.lights.push(Light::Area {
                object: idx,
                emitter,
                radiance,
                samples: ld.samples.0,
            });
        }
        scene.commit();
        scene.inputs = self.inputs.take();
        scene.warnings.extend(self.warnings.take());
        Ok(scene)
    }

    /// `[[mesh]]` objects. A file placed several times is loaded once and shared (instancing).
    fn meshes(
        &self,
        d: &SceneDesc,
        scene: &mut Scene,
        material: &MaterialOf,
        names: &mut HashMap<String, u32>,
    ) -> Result<(), Error> {
        let base = self.file.parent().unwrap_or(Path::new("."));
        // (path, smooth) -> mesh and the scene materials of its slots
        let mut cache: HashMap<(PathBuf, bool), (Arc<Mesh>, Vec<u32>)> = HashMap::new();
        for item in &d.mesh {
            let o = item.get_ref();
            let path = base.join(o.file.get_ref());
            let key = (
                std::fs::canonicalize(&path).unwrap_or(path.clone()),
                o.smooth,
            );
            let (mesh, slots) = match cache.get(&key) {
                Some(hit) => hit.clone(),
                None => {
                    self.read(&path);
                    let file = import::load_mesh(&path)
                        .map_err(|e| self.err(o.file.span(), format!("mesh: {e}")))?;
                    self.inputs.borrow_mut().extend(file.files.iter().cloned());
                    let mut data = file.data;
                    if !o.smooth {
                        data.normals.clear();
                    }
                    let mesh = Arc::new(Mesh::new(data));
                    if mesh.degenerate > 0 {
                        scene.warnings.push(format!(
                            "{}: skipped {} degenerate triangles",
                            path.display(),
                            mesh.degenerate
                        ));
                    }
                    if mesh.triangle_count() == 0 {
                        return Err(self.err(
                            o.file.span(),
                            format!("mesh {}: has no triangles", path.display()),
                        ));
                    }
                    let mut slots: Vec<u32> = file
                        .materials
                        .into_iter()
                        .map(|(_, m)| scene.add_material(m))
                        .collect();
                    if !slots.is_empty() {
                        slots.push(0); // triangles with no material: the default
                    }
                    cache.insert(key, (mesh.clone(), slots.clone()));
                    (mesh, slots)
                }
            };
            let mut obj = Object::new(Shape::Mesh(mesh), material(&o.material)?);
            if o.material.is_none() {
                obj.slot_materials = slots;
            }
            self.place(scene, names, obj, &o.name, &o.transform, &o.transform_end)?;
        }
        Ok(())
    }

    /// An image texture: 8-bit images are sRGB and decoded to linear; EXR and HDR are linear.
    fn image_texture(&self, it: &Spanned<ImageTextureDesc>, data: bool) -> Result<Texture, Error> {
        let f = &it.get_ref().file;
        let path = self
            .file
            .parent()
            .unwrap_or(Path::new("."))
            .join(f.get_ref());
        let ext = crate::image_io::extension(&path);
        let image = match ext.as_deref() {
            Some("exr") | Some("hdr") => self.linear_image(&path),
            _ => {
                self.read(&path);
                crate::files::read_limited(&path, crate::files::MAX_IMAGE_BYTES, "image")
                    .and_then(|bytes: Vec<u8>| crate::image_io::decode_8bit(&bytes, &path, !data))
            }
        }
        .map_err(|e| self.err(f.span(), format!("image_texture: {e}")))?;
        let scale = it
            .get_ref()
            .scale
            .map_or(Vec2::ONE, |[u, v]| Vec2::new(u.0, v.0));
        Ok(Texture::Image {
            image: Arc::new(image),
            scale,
        })
    }

    /// Adds an object with its transforms and its name (which must be new).
    fn place(
        &self,
        scene: &mut Scene,
        names: &mut HashMap<String, u32>,
        mut obj: Object,
        name: &Option<Spanned<String>>,
        transform: &Option<Spanned<Vec<TransformOp>>>,
        transform_end: &Option<Spanned<Vec<TransformOp>>>,
    ) -> Result<(), Error> {
        if let Some(t) = transform {
            obj.transform = Some(self.transform(t)?);
        }
        if let Some(t) = transform_end {
            obj.transform_end = Some(self.transform(t)?);
        }
        if let Some(n) = name {
            let idx = scene.objects.len() as u32;
            if names.insert(n.get_ref().clone(), idx).is_some() {
                return Err(self.err(n.span(), format!("two objects are named {:?}", n.get_ref())));
            }
            obj.name = Some(n.get_ref().clone());
        }
        scene.objects.push(obj);
        Ok(())
    }

    /// A texture named in the file (a checker or an image texture); `data` reads an 8-bit image
    /// as it is stored (normal and roughness maps) instead of decoding sRGB.
    fn named_texture(
        &self,
        t: &Spanned<String>,
        d: &SceneDesc,
        data: bool,
    ) -> Result<Texture, Error> {
        let key = (t.get_ref().clone(), data);
        if let Some(done) = self.textures.borrow().get(&key) {
            return Ok(done.clone());
        }
        let made = match (d.checker.get(t.get_ref()), d.image_texture.get(t.get_ref())) {
            (Some(c), _) => Ok(Texture::Checker {
                even: rgb(c.even),
                odd: rgb(c.odd),
                scale: c.scale.0,
            }),
            (None, Some(it)) => self.image_texture(it, data),
            (None, None) => {
                let names = d.checker.keys().chain(d.image_texture.keys());
                Err(self.err(
                    t.span(),
                    format!("unknown texture {:?}{}", t.get_ref(), known(names)),
                ))
            }
        }?;
        self.textures.borrow_mut().insert(key, made.clone());
        Ok(made)
    }

    /// Every key of a material is read by some integrator for the material's type (pbrt-v4's
    /// rule: a parameter that nothing uses is an error, not a silent no-op).
    fn check_material_keys(&self, d: &SceneDesc, written: &WrittenKeys) -> Result<(), Error> {
        // (`metal` is a key only a conductor reads, and what makes an untyped material one)
        for (name, m) in &d.material {
            let md = m.get_ref();
            let kind = md.kind.as_ref().map(|k| *k.get_ref());
            let metal = md.metal.is_some() || md.metal_eta.is_some() || md.metal_k.is_some();
            let allowed = material_keys(kind, metal);
            let Some(keys) = written.material.get(name) else {
                continue;
            };
            if let Some(k) = keys
                .keys()
                .find(|k| !allowed.contains(&k.get_ref().as_str()))
            {
                let what = match (kind, metal) {
                    (None, false) => "a classic".to_string(),
                    (None, true) => "a conductor (it names a metal)".to_string(),
                    (Some(t), _) => format!("a {:?}", t.name()),
                };
                return Err(self.err(
                    k.span(),
                    format!(
                        "material {name:?}: {:?} is not read by {what} material (it reads {})",
                        k.get_ref(),
                        allowed.join(", ")
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Two-sided and blend materials must not refer back to themselves, nor nest deeper than
    /// [`MAX_NESTING`] levels. One depth-first walk over the references, each material
    /// finished once: time linear in the number of materials.
    fn check_material_cycles(
        &self,
        d: &SceneDesc,
        index: &HashMap<&str, u32>,
    ) -> Result<(), Error> {
        // the references a material's own type reads (a diffuse material's stray `front` is
        // not followed)
        fn refs<'d>(md: &'d MaterialDesc, index: &HashMap<&str, u32>) -> Vec<&'d Spanned<String>> {
            let r = match md.kind.as_ref().map(|k| *k.get_ref()) {
                Some(MaterialKind::TwoSided) => [&md.front, &md.back],
                Some(MaterialKind::Blend) => [&md.a, &md.b],
                _ => return Vec::new(),
            };
            r.into_iter()
                .flatten()
                .filter(|n| index.contains_key(n.get_ref().as_str()))
                .collect()
        }
        let refs = |md| refs(md, index);
        #[derive(Clone, Copy, PartialEq)]
        enum State {
            New,
            OnPath,
            Done(u32),
        }
        let mats: Vec<(&String, &Spanned<MaterialDesc>)> = d.material.iter().collect();
        let at = |name: &str| (index[name] - 1) as usize;
        let mut state = vec![State::New; mats.len()];
        for start in 0..mats.len() {
            if state[start] != State::New {
                continue;
            }
            // the path from `start`: (material, its references, how many of them are done)
            let mut path: Vec<(usize, Vec<&Spanned<String>>, usize)> =
                vec![(start, refs(mats[start].1.get_ref()), 0)];
            state[start] = State::OnPath;
            while let Some(top) = path.last_mut() {
                let next_ref = top.1.get(top.2).copied();
                if let Some(r) = next_ref {
                    top.2 += 1;
                    let next = at(r.get_ref());
                    match state[next] {
                        State::OnPath => {
                            let from = path.iter().position(|p| p.0 == next).unwrap_or(0);
                            let mut chain: Vec<&str> =
                                path[from..].iter().map(|p| mats[p.0].0.as_str()).collect();
                            chain.push(mats[next].0);
                            return Err(self.err(
                                mats[next].1.span(),
                                format!(
                                    "material {:?} contains itself: {}",
                                    mats[next].0,
                                    chain.join(" -> ")
                                ),
                            ));
                        }
                        State::New => {
                            state[next] = State::OnPath;
                            path.push((next, refs(mats[next].1.get_ref()), 0));
                        }
                        State::Done(_) => {}
                    }
                    continue;
                }
                // every reference done: a plain material is level 0, one that refers to others a
                // level above the highest of them
                let (m, rs, _) = path.pop().expect("the path's top");
                let depth = rs
                    .iter()
                    .map(|r| match state[at(r.get_ref())] {
                        State::Done(k) => k + 1,
                        _ => 1,
                    })
                    .max()
                    .unwrap_or(0);
                if depth > MAX_NESTING {
                    return Err(self.err(
                        mats[m].1.span(),
                        format!(
                            "material {:?} nests two_sided and blend materials {depth} levels deep: at most {MAX_NESTING} are allowed",
                            mats[m].0
                        ),
                    ));
                }
                state[m] = State::Done(depth);
            }
        }
        Ok(())
    }

    fn material(
        &self,
        name: &str,
        m: &Spanned<MaterialDesc>,
        d: &SceneDesc,
        index: &HashMap<&str, u32>,
    ) -> Result<Material, Error> {
        let md = m.get_ref();
        let color = match (&md.color, &md.texture) {
            (Some(_), Some(_)) => {
                return Err(self.err(
                    m.span(),
                    format!("material {name:?}: give color or texture, not both"),
                ))
            }
            (Some(c), None) => Texture::Constant(rgb(*c)),
            (None, None) => Texture::Constant(Color::splat(0.8)),
            (None, Some(t)) => self.named_texture(t, d, false)?,
        };
        let metal = match (&md.metal, md.metal_eta, md.metal_k) {
            (None, None, None) => None,
            (Some(name), None, None) => Some(Metal::preset(name.get_ref()).ok_or_else(|| {
                self.err(
                    name.span(),
                    format!(
                        "material {name_:?}: unknown metal {:?} (known: {})",
                        name.get_ref(),
                        Metal::PRESETS.join(", "),
                        name_ = name
                    ),
                )
            })?),
            (None, Some(e), Some(k)) => Some(Metal {
                eta: v3(e),
                k: v3(k),
            }),
            _ => {
                return Err(self.err(
                    m.span(),
                    format!("material {name:?}: give metal, or both metal_eta and metal_k"),
                ))
            }
        };
        // a metal's colour is a tint, white unless given
        let color = if metal.is_some() && md.color.is_none() && md.texture.is_none() {
            Texture::Constant(Color::ONE)
        } else {
            color
        };
        let roughness = md.roughness.0.min(1.0);
        let kind = md.kind.as_ref().map(|k| *k.get_ref());
        let reference = |field: &str, r: &Option<Spanned<String>>| -> Result<u32, Error> {
            let Some(r) = r else {
                return Err(self.err(
                    m.span(),
                    format!("material {name:?}: a {kind:?} material needs {field}"),
                ));
            };
            index.get(r.get_ref().as_str()).copied().ok_or_else(|| {
                self.err(
                    r.span(),
                    format!(
                        "material {name:?}: unknown material {:?}{}",
                        r.get_ref(),
                        known(index.keys())
                    ),
                )
            })
        };
        let model = match (kind, metal) {
            (Some(MaterialKind::Conductor), None) => {
                return Err(self.err(
                    m.span(),
                    format!("material {name:?}: a conductor needs metal, or metal_eta and metal_k"),
                ))
            }
            (None | Some(MaterialKind::Conductor), Some(mt)) => Model::Conductor(mt),
            (Some(k), Some(_)) => {
                return Err(self.err(
                    m.span(),
                    format!("material {name:?}: metal is for conductors, not a {k:?} material"),
                ))
            }
            (None | Some(MaterialKind::Classic), None) => Model::Classic,
            (Some(MaterialKind::Diffuse), None) => Model::Diffuse,
            (Some(MaterialKind::Dielectric), None) => Model::Dielectric,
            (Some(MaterialKind::Plastic), None) => Model::Plastic {
                fdr_inside: crate::material::plastic::diffuse_fresnel(md.ior.0),
            },
            (Some(MaterialKind::TwoSided), None) => Model::TwoSided {
                front: reference("front", &md.front)?,
                back: reference("back", &md.back)?,
            },
            (Some(MaterialKind::Blend), None) => Model::Blend {
                a: reference("a", &md.a)?,
                b: reference("b", &md.b)?,
                weight: match (&md.weight, &md.weight_texture) {
                    (Some(_), Some(t)) => {
                        return Err(self.err(
                            t.span(),
                            format!("material {name:?}: give weight or weight_texture, not both"),
                        ))
                    }
                    (Some(w), None) if w.get_ref().0 > 1.0 => {
                        return Err(self.err(
                            w.span(),
                            format!(
                                "material {name:?}: weight must be in [0, 1], found {}",
                                w.get_ref().0
                            ),
                        ))
                    }
                    (Some(w), None) => Texture::Constant(Color::splat(w.get_ref().0)),
                    (None, Some(t)) => self.named_texture(t, d, true)?,
                    (None, None) => Texture::Constant(Color::splat(0.5)),
                },
            },
        };
        let roughness_texture = match &md.roughness_texture {
            Some(t) => self.named_texture(t, d, true)?,
            None => Texture::Constant(Color::splat(roughness)),
        };
        let normal_map = match &md.normal_map {
            Some(t) => Some(self.named_texture(t, d, true)?),
            None => None,
        };
        // The Whitted integrator reads the classic coefficients: a metal is a mirror of its
        // normal-incidence colour, glass a clear refractor with its normal-incidence reflection, a
        // plastic a diffuse surface with that reflection; two-sided and blend materials show the
        // classic coefficients written in their own table.
        let f0 = ((md.ior.0 - 1.0) / (md.ior.0 + 1.0)).powi(2);
        let (reflect, reflect_roughness, diffuse, transmit) = match (&model, &metal) {
            (_, Some(mt)) => (
                crate::material::conductor::fresnel_conductor(1.0, mt) * color_tint(&color),
                roughness,
                0.0,
                Color::ZERO,
            ),
            (Model::Dielectric, _) => (
                Color::splat(f0),
                roughness,
                0.0,
                color_tint(&color) * (1.0 - f0),
            ),
            (Model::Plastic { .. }, _) => (Color::splat(f0), roughness, 1.0 - f0, Color::ZERO),
            (Model::Diffuse, _) => (Color::ZERO, 0.0, 1.0, Color::ZERO),
            _ => (
                rgb(md.reflect),
                md.reflect_roughness.0.min(1.0),
                md.diffuse.0,
                rgb(md.transmit),
            ),
        };
        // a dielectric's colour tints what it transmits: white unless given
        let color =
            if matches!(model, Model::Dielectric) && md.color.is_none() && md.texture.is_none() {
                Texture::Constant(Color::ONE)
            } else {
                color
            };
        Ok(Material {
            model,
            roughness: roughness_texture,
            normal_map,
            color,
            ambient: md.ambient.0,
            diffuse,
            specular: rgb(md.specular),
            shininess: md.shininess.0,
            reflect,
            reflect_roughness,
            transmit,
            transmit_roughness: md.transmit_roughness.0.min(1.0),
            ior: md.ior.0,
            emission: rgb(md.emission),
            tir: md.total_internal_reflection,
            transmit_shadows: md.transmit_shadows,
        })
    }

    /// The steps compose left to right: the first listed is applied to the shape first.
    fn transform(&self, t: &Spanned<Vec<TransformOp>>) -> Result<Transform, Error> {
        let mut m = Affine3A::IDENTITY;
        for op in t.get_ref() {
            let step = match op {
                TransformOp::Translate(v) => Affine3A::from_translation(Vec3::from(v.0).into()),
                TransformOp::Scale(s) => Affine3A::from_scale(Vec3::from(s.0).into()),
                TransformOp::RotateX(a) => Affine3A::from_rotation_x(a.0.to_radians()),
                TransformOp::RotateY(a) => Affine3A::from_rotation_y(a.0.to_radians()),
                TransformOp::RotateZ(a) => Affine3A::from_rotation_z(a.0.to_radians()),
                TransformOp::Rotate { axis, degrees } => Affine3A::from_axis_angle(
                    Vec3::from(axis.0).normalize().into(),
                    degrees.0.to_radians(),
                ),
                TransformOp::Matrix(rows) => {
                    let r = rows.map(|row| row.map(|x| x.0));
                    if r[3] != [0.0, 0.0, 0.0, 1.0] {
                        return Err(self.err(
                            t.span(),
                            format!(
                                "transform: a matrix's last row must be [0, 0, 0, 1], found {:?}",
                                r[3]
                            ),
                        ));
                    }
                    let m4 = Mat4::from_cols_array_2d(&r).transpose();
                    Affine3A {
                        matrix3: Mat3A::from_mat4(m4),
                        translation: m4.w_axis.truncate().into(),
                    }
                }
            };
            m = step * m;
        }
        Transform::new(m).ok_or_else(|| {
            let det = m.matrix3.determinant();
            let why = if !m.matrix3.is_finite() || !m.translation.is_finite() {
                "its entries overflow a 32-bit float".to_string()
            } else if !det.is_finite() {
                format!("its determinant {det} overflows: it scales by too much")
            } else {
                format!("it is singular (determinant {det:e}): it flattens space")
            };
            self.err(
                t.span(),
                format!("transform: the matrix cannot be inverted: {why}"),
            )
        })
    }
}

/// The world-space surface of an object that is an area light. Quads, triangles, polygons and meshes
/// take any affine transform; disks and spheres a transform that scales all axes alike.
fn emitter_of(obj: &Object) -> Result<Emitter, String> {
    if obj.transform_end.is_some() {
        return Err("moves: a moving area light is not supported".into());
    }
    let t = obj.transform.unwrap_or_else(Transform::identity);
    let p = |v: Vec3| t.point(v);
    let vtx = |v: Vec3| t.m.transform_vector3a(v);
    // the scale of a similarity, or None
    let uniform_scale = || {
        let c = [t.m.matrix3.x_axis, t.m.matrix3.y_axis, t.m.matrix3.z_axis]
            .map(|a| Vec3::from(a).length());
        let ok = (c[0] - c[1]).abs() < 1e-4 * c[0] && (c[0] - c[2]).abs() < 1e-4 * c[0];
        ok.then_some(c[0])
    };
    let not_uniform = || {
        "has a transform that scales its axes differently: not supported for an area light"
            .to_string()
    };
    Ok(match &obj.shape {
        Shape::Quad(q) => Emitter::Quad {
            corner: p(q.corner),
            edge_u: vtx(q.edge_u),
            edge_v: vtx(q.edge_v),
        },
        Shape::Disk(dk) => {
            let s = uniform_scale().ok_or_else(not_uniform)?;
            Emitter::Disk {
                center: p(dk.center),
                normal: t.normal(dk.normal),
                radius: dk.radius * s,
                inner_radius: dk.inner_radius * s,
            }
        }
        Shape::Sphere(sp) => {
            let s = uniform_scale().ok_or_else(not_uniform)?;
            Emitter::Sphere {
                center: p(sp.center),
                radius: sp.radius * s,
            }
        }
        Shape::Triangle(tr) => Emitter::triangles(vec![[p(tr.a), p(tr.b), p(tr.c)]]),
        Shape::Polygon(pg) => {
            let v = &pg.vertices;
            Emitter::triangles(
                (1..v.len() - 1)
                    .map(|i| [p(v[0]), p(v[i]), p(v[i + 1])])
                    .collect(),
            )
        }
        Shape::Mesh(m) => Emitter::triangles(m.triangles().map(|t| t.map(p)).collect()),
        other => {
            return Err(format!(
                "is a {}: area lights are quads, disks, spheres, triangles, polygons or meshes",
                other.kind()
            ))
        }
    })
}

/// The constant colour of a texture, as a metal's tint (white for a textured one).
fn color_tint(t: &Texture) -> Color {
    match t {
        Texture::Constant(c) => *c,
        _ => Color::ONE,
    }
}

/// ", known: a, b" for messages about unknown names.
fn known<'a, S: AsRef<str> + 'a>(names: impl Iterator<Item = &'a S>) -> String {
    let mut v: Vec<&str> = names.map(|s| s.as_ref()).collect();
    v.sort();
    if v.is_empty() {
        " (none are defined)".into()
    } else {
        format!(" (known: {})", v.join(", "))
    }
}
