//! A scene ready to render: objects (shape + transform + material), lights, camera and settings;
//! and how to read one from a scene file (`desc`: the format, `build`: from format to scene).

mod build;
pub mod desc;

pub use build::{load_scene, parse_scene};

use crate::camera::Camera;
use crate::light::Light;
use crate::material::Material;
use crate::math::{Aabb, Color, Ray, Transform, Vec2, Vec3};
use crate::shape::{Candidate, LocalHit, Shape};

/// A shape placed in the world with a material.
#[derive(Clone, Debug, PartialEq)]
pub struct Object {
    pub shape: Shape,
    /// Object-to-world transform; `None` when the shape is given in world coordinates.
    pub transform: Option<Transform>,
    /// Index into [`Scene::materials`].
    pub material: u32,
    pub name: Option<String>,
}

impl Object {
    pub fn new(shape: Shape, material: u32) -> Object {
        Object {
            shape,
            transform: None,
            material,
            name: None,
        }
    }

    pub fn with_transform(mut self, t: Transform) -> Object {
        self.transform = Some(t);
        self
    }

    pub fn named(mut self, name: &str) -> Object {
        self.name = Some(name.to_string());
        self
    }

    /// The box around the object in world coordinates.
    pub fn bounds(&self) -> Aabb {
        let b = self.shape.bounds();
        match &self.transform {
            Some(t) => b.transformed(&t.m),
            None => b,
        }
    }

    /// The nearest hit with `0 < t < t_max`: a transformed shape is hit by the ray carried into
    /// its own space (where `t` means the same point).
    #[inline]
    pub fn hit(&self, ray: &Ray, t_max: f32) -> Option<Candidate> {
        match &self.transform {
            None => self.shape.hit(ray, t_max),
            Some(tr) => self.shape.hit(&tr.ray_to_local(ray), t_max),
        }
    }

    /// The surface at a hit this object reported for `ray`, in world coordinates; normals come
    /// back through the inverse transpose.
    #[inline]
    pub fn surface(&self, ray: &Ray, c: &Candidate) -> LocalHit {
        match &self.transform {
            None => self.shape.surface(ray, c),
            Some(tr) => {
                let h = self.shape.surface(&tr.ray_to_local(ray), c);
                LocalHit {
                    t: h.t,
                    p: tr.point(h.p),
                    ng: tr.normal(h.ng),
                    ns: tr.normal(h.ns),
                    uv: h.uv,
                }
            }
        }
    }
}

/// A ray's nearest hit, in world coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    pub t: f32,
    pub p: Vec3,
    /// Geometric normal, pointing out of the surface (not toward the ray).
    pub ng: Vec3,
    /// Shading normal, on the same side as `ng`.
    pub ns: Vec3,
    pub uv: Vec2,
    /// True when the ray arrives on the side `ng` points to (from outside a solid).
    pub front_face: bool,
    /// Index into [`Scene::objects`].
    pub object: u32,
}

/// What a ray that hits nothing sees.
#[derive(Clone, Debug, PartialEq)]
pub enum Background {
    Color(Color),
    /// A blend from `bottom` (looking along `-up`) to `top` (looking along `up`), linear in the
    /// direction's `up` component.
    Gradient {
        top: Color,
        bottom: Color,
        up: Vec3,
    },
}

impl Background {
    #[inline]
    pub fn eval(&self, dir: Vec3) -> Color {
        match self {
            Background::Color(c) => *c,
            Background::Gradient { top, bottom, up } => {
                let s = 0.5 * (dir.dot(*up) + 1.0);
                *bottom + (*top - *bottom) * s.clamp(0.0, 1.0)
            }
        }
    }
}

/// How an image is made: resolution, samples, seed, recursion depth.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderSettings {
    pub width: u32,
    pub height: u32,
    pub spp: u32,
    pub seed: u64,
    /// Rays deeper than this (the camera ray is depth 1) return black.
    pub max_depth: u32,
}

impl Default for RenderSettings {
    fn default() -> RenderSettings {
        RenderSettings {
            width: 640,
            height: 480,
            spp: 1,
            seed: 0,
            max_depth: 8,
        }
    }
}

/// How linear values become 8-bit pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Encoding {
    /// The sRGB transfer curve (the standard for PNG).
    Srgb,
    /// `v^(1/gamma)`; `gamma = 1` writes linear values.
    Gamma(f32),
}

/// How the image is written.
#[derive(Clone, Debug, PartialEq)]
pub struct OutputSettings {
    /// File to write when none is given on the command line.
    pub file: Option<std::path::PathBuf>,
    /// Multiply by `2^exposure` before encoding.
    pub exposure: f32,
    pub encoding: Encoding,
}

impl Default for OutputSettings {
    fn default() -> OutputSettings {
        OutputSettings {
            file: None,
            exposure: 0.0,
            encoding: Encoding::Srgb,
        }
    }
}

/// Everything needed to render an image.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    pub camera: Camera,
    pub objects: Vec<Object>,
    pub materials: Vec<Material>,
    pub lights: Vec<Light>,
    pub background: Background,
    /// `I_ambient` of the lecture's `C_ambient`.
    pub ambient_light: Color,
    pub settings: RenderSettings,
    pub output: OutputSettings,
}

impl Scene {
    /// An empty scene seen by `camera`: no objects, no lights, a black background.
    pub fn new(camera: Camera) -> Scene {
        Scene {
            camera,
            objects: Vec::new(),
            materials: Vec::new(),
            lights: Vec::new(),
            background: Background::Color(Color::ZERO),
            ambient_light: Color::ZERO,
            settings: RenderSettings::default(),
            output: OutputSettings::default(),
        }
    }

    /// Adds a material and returns its index, for [`Object::new`].
    pub fn add_material(&mut self, m: Material) -> u32 {
        self.materials.push(m);
        (self.materials.len() - 1) as u32
    }

    /// The lecture's `intersect(ray)`: for each object, find the minimum `t > 0` where the ray
    /// hits it; the nearest over all objects wins.
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<Hit> {
        let mut best: Option<(usize, Candidate)> = None;
        let mut t_best = t_max;
        for (i, obj) in self.objects.iter().enumerate() {
            if let Some(c) = obj.hit(ray, t_best) {
                t_best = c.t;
                best = Some((i, c));
            }
        }
        let (i, c) = best?;
        let h = self.objects[i].surface(ray, &c);
        Some(Hit {
            t: h.t,
            p: h.p,
            ng: h.ng,
            ns: h.ns,
            uv: h.uv,
            front_face: ray.d.dot(h.ng) < 0.0,
            object: i as u32,
        })
    }

    /// Is anything in the way along `ray` before `t_max`? When the light has a `body`, a feeler
    /// whose first hit is that body reaches the light (Heckbert's `intersect(P, U) == l`).
    pub fn occluded(&self, ray: &Ray, t_max: f32, body: Option<u32>) -> bool {
        match body {
            None => self.objects.iter().any(|o| o.hit(ray, t_max).is_some()),
            Some(b) => match self.intersect(ray, t_max) {
                Some(h) => h.object != b,
                None => false,
            },
        }
    }

    /// The share of a light that gets through along a shadow feeler: 1 when nothing is in the way,
    /// 0 when an opaque surface is, and the product of the `transmit` colours of the surfaces crossed
    /// when every one in the way has `transmit_shadows` set (POV-Ray's filtered shadows).
    pub fn shadow_transmittance(&self, ray: &Ray, t_max: f32, body: Option<u32>) -> Color {
        if !self.materials.iter().any(|m| m.transmit_shadows) {
            return if self.occluded(ray, t_max, body) {
                Color::ZERO
            } else {
                Color::ONE
            };
        }
        let mut through = Color::ONE;
        let mut r = *ray;
        let mut t_left = t_max;
        // each crossing moves the ray past one surface; a bound keeps a degenerate case finite
        for _ in 0..64 {
            let Some(h) = self.intersect(&r, t_left) else {
                return through;
            };
            if Some(h.object) == body {
                return through;
            }
            let m = &self.materials[self.objects[h.object as usize].material as usize];
            if !m.transmit_shadows {
                return Color::ZERO;
            }
            through *= m.transmit;
            if through == Color::ZERO {
                return through;
            }
            let o = crate::math::offset_ray_origin(h.p, h.ng, r.d);
            t_left -= (o - r.o).length();
            if t_left <= 0.0 {
                return through;
            }
            r = Ray::new(o, r.d);
        }
        Color::ZERO
    }
}
