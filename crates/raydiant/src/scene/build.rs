//! From a scene file to a [`Scene`]: parse (serde), then resolve names to indices and turn
//! descriptions into shapes, materials and lights. Every error names the file, line and column.

use super::desc::*;
use super::import;
use super::{Background, Encoding, Object, OutputSettings, RenderSettings, Scene};
use crate::camera::Camera;
use crate::error::Error;
use crate::film::Filter;
use crate::light::{Emitter, Falloff, Light};
use crate::material::{Material, Metal, Model, TotalInternalReflection};
use crate::math::{Affine3A, Color, Transform, Vec2, Vec3};
use crate::sampler::SamplerKind;
use crate::shape::{Cube, Cylinder, Disk, Mesh, Plane, Polygon, Quad, Shape, Sphere, Triangle};
use crate::texture::Texture;
use glam::{Mat3A, Mat4};
use std::collections::HashMap;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use toml::Spanned;

/// Reads and builds the scene file at `path`.
pub fn load_scene(path: &Path) -> Result<Scene, Error> {
    let src = std::fs::read_to_string(path).map_err(|error| Error::Io {
        path: path.to_path_buf(),
        error,
    })?;
    parse_scene(&src, path)
}

/// Builds a scene from the text of a scene file; `path` is used in messages.
pub fn parse_scene(src: &str, path: &Path) -> Result<Scene, Error> {
    let cx = Cx {
        file: path.to_path_buf(),
        src,
    };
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
    cx.build(desc)
}

/// Resolves an object's `material` name to a material index.
type MaterialOf<'a> = dyn Fn(&Option<Spanned<String>>) -> Result<u32, Error> + 'a;

struct Cx<'a> {
    file: PathBuf,
    src: &'a str,
}

fn v3(v: Vec3D) -> Vec3 {
    Vec3::from(v.0)
}
fn rgb(c: Rgb) -> Color {
    Color::from(c.0)
}

impl Cx<'_> {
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
        let mut camera =
            Camera::look_at(v3(c.position), v3(c.look_at), Vec3::from(c.up.0), c.fov.0)
                .map_err(|e| self.err(d.camera.span(), format!("camera: {e}")))?;
        if let Some(w) = c.screen_window {
            let w = w.map(|r| r.0);
            if !(w[0] < w[1] && w[2] < w[3]) {
                return Err(self.err(
                    d.camera.span(),
                    format!(
                        "camera: screen_window {w:?} must have x_min < x_max and y_min < y_max"
                    ),
                ));
            }
            camera.screen_window = Some(w);
        }
        let fov_tan = (c.fov.0.to_radians() * 0.5).tan();
        camera.focus_distance = match c.focus_distance {
            Some(f) => f.0,
            None => (v3(c.look_at) - v3(c.position)).length(),
        };
        camera.lens_radius = match (c.aperture, c.f_number) {
            (Some(_), Some(_)) => {
                return Err(self.err(
                    d.camera.span(),
                    "camera: give aperture or f_number, not both".into(),
                ))
            }
            (Some(a), None) => a.0,
            // focal length from the field of view: f = (sensor width / 2) / tan(fov / 2)
            (None, Some(n)) => c.sensor_width.0 * 0.5 / fov_tan / (2.0 * n.0),
            (None, None) => 0.0,
        };
        if let Some([open, close]) = c.shutter {
            if close.0 < open.0 {
                return Err(self.err(
                    d.camera.span(),
                    format!(
                        "camera: shutter closes ({}) before it opens ({})",
                        close.0, open.0
                    ),
                ));
            }
            camera.shutter = [open.0, close.0];
        }
        if c.position_end.is_some() || c.look_at_end.is_some() {
            let p = c.position_end.map_or(camera.position, v3);
            let l = c.look_at_end.map_or(v3(c.look_at), v3);
            camera = camera.moving_to(p, l, Vec3::from(c.up.0)).map_err(|e| {
                self.err(
                    d.camera.span(),
                    format!("camera at the shutter's close: {e}"),
                )
            })?;
        }
        let mut scene = Scene::new(camera);

        scene.settings = RenderSettings {
            width: d.render.resolution.0,
            height: d.render.resolution.1,
            spp: d.render.spp.0,
            seed: d.render.seed,
            max_depth: d.render.max_depth.0,
            integrator: match d.render.integrator {
                IntegratorKind::Whitted => super::IntegratorKind::Whitted,
                IntegratorKind::Path => super::IntegratorKind::Path,
            },
            sampler: match d.render.sampler {
                SamplerDesc::Stratified => SamplerKind::Stratified,
                SamplerDesc::Sobol => SamplerKind::Sobol,
                SamplerDesc::Independent => SamplerKind::Independent,
            },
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
            filter_mode: match d.render.filter.mode {
                FilterModeDesc::Splat => crate::film::FilterMode::Splat,
                FilterModeDesc::Importance => crate::film::FilterMode::Importance,
            },
        };
        scene.output = OutputSettings {
            file: d.output.file.as_ref().map(PathBuf::from),
            exposure: d.output.exposure.0,
            tonemap: match d.output.tonemap {
                TonemapDesc::Clamp => crate::image_io::Tonemap::Clamp,
                TonemapDesc::Reinhard => crate::image_io::Tonemap::Reinhard,
                TonemapDesc::Aces => crate::image_io::Tonemap::Aces,
            },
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
                        let img = load_hdr_image(&path)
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
                Ok(Shape::Cube(Cube::new(a, b)))
            } else {
                Err(format!(
                    "min {:?} and max {:?} give a box with no volume",
                    o.min.0, o.max.0
                ))
            }
        });

        self.meshes(&d, &mut scene, &material, &mut names)?;

        let falloff = |f: FalloffDesc| match f {
            FalloffDesc::InverseSquare => Falloff::InverseSquare,
            FalloffDesc::None => Falloff::None,
        };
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
                falloff: falloff(ld.falloff),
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
                falloff: falloff(ld.falloff),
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
                    let file = import::load_mesh(&path)
                        .map_err(|e| self.err(o.file.span(), format!("mesh: {e}")))?;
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
            Some("exr") | Some("hdr") => load_hdr_image(&path),
            _ => std::fs::read(&path)
                .map_err(|error| Error::Io {
                    path: path.clone(),
                    error,
                })
                .and_then(|bytes| {
                    image::load_from_memory(&bytes).map_err(|e| Error::Image {
                        path: path.clone(),
                        message: e.to_string(),
                    })
                })
                .map(|img| {
                    let rgb = img.to_rgb8();
                    crate::image_io::Image {
                        width: rgb.width(),
                        height: rgb.height(),
                        pixels: rgb
                            .pixels()
                            .map(|p| {
                                p.0.map(|c| {
                                    let v = c as f32 / 255.0;
                                    if data {
                                        v
                                    } else {
                                        crate::image_io::srgb_to_linear(v)
                                    }
                                })
                            })
                            .collect(),
                    }
                }),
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
        match (d.checker.get(t.get_ref()), d.image_texture.get(t.get_ref())) {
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
        }
    }

    /// Two-sided and blend materials must not refer back to themselves.
    fn check_material_cycles(
        &self,
        d: &SceneDesc,
        index: &HashMap<&str, u32>,
    ) -> Result<(), Error> {
        let refs = |md: &MaterialDesc| -> Vec<Spanned<String>> {
            [&md.front, &md.back, &md.a, &md.b]
                .into_iter()
                .flatten()
                .cloned()
                .collect()
        };
        for (start, m) in &d.material {
            // depth-first from each material, with the chain of names that led here; each
            // material is entered once (a blend of blends would otherwise be walked exponentially)
            let mut seen = std::collections::HashSet::new();
            let mut stack: Vec<(String, Vec<String>)> = vec![(start.clone(), vec![start.clone()])];
            while let Some((name, chain)) = stack.pop() {
                if !seen.insert(name.clone()) {
                    continue;
                }
                let Some(md) = d.material.get(&name) else {
                    continue;
                };
                for r in refs(md.get_ref()) {
                    let next = r.get_ref().clone();
                    if next == *start {
                        return Err(self.err(
                            m.span(),
                            format!(
                                "material {start:?} contains itself: {} -> {next}",
                                chain.join(" -> ")
                            ),
                        ));
                    }
                    if index.contains_key(next.as_str()) && !chain.contains(&next) {
                        let mut c = chain.clone();
                        c.push(next.clone());
                        stack.push((next, c));
                    }
                }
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
            tir: match md.total_internal_reflection {
                TirDesc::Reflect => TotalInternalReflection::Reflect,
                TirDesc::Black => TotalInternalReflection::Black,
            },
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
            self.err(
                t.span(),
                "transform: the matrix is singular (cannot be inverted)".into(),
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

/// A linear image from an `.exr` or `.hdr` file.
fn load_hdr_image(path: &Path) -> Result<crate::image_io::Image, Error> {
    let ext = crate::image_io::extension(path);
    match ext.as_deref() {
        Some("exr") => crate::image_io::read_exr(path),
        Some("hdr") => {
            let bytes = std::fs::read(path).map_err(|error| Error::Io {
                path: path.to_path_buf(),
                error,
            })?;
            let img = image::load_from_memory_with_format(&bytes, image::ImageFormat::Hdr)
                .map_err(|e| Error::Image {
                    path: path.to_path_buf(),
                    message: e.to_string(),
                })?
                .to_rgb32f();
            Ok(crate::image_io::Image {
                width: img.width(),
                height: img.height(),
                pixels: img.pixels().map(|p| p.0).collect(),
            })
        }
        _ => Err(Error::Image {
            path: path.to_path_buf(),
            message: "an environment image must be .exr or .hdr".into(),
        }),
    }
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
