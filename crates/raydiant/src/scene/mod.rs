//! A scene ready to render: objects (shape + transform + material), lights, camera and settings.
//! [`SceneBuilder`] is the one way to make one; the scene file (`desc`: the format, `native`:
//! from the format to the builder) is its first front end.

pub mod builder;
pub mod desc;
pub mod gltf;
pub mod import;
pub mod mitsuba;
mod native;
pub mod nff;
pub mod pbrt;
pub mod serialized;

pub use builder::{
    Classic, Geometry, Input, LightSpec, Location, MaterialId, MaterialRef, MaterialSpec, MeshId,
    MetalRoughSpec, ModelSpec, ObjectId, ObjectRef, ObjectSpec, SceneBuilder, TextureId,
    TextureRef, TextureSpec,
};
pub use native::parse_scene;

/// Reads the scene at `path`, by its extension: a pbrt-v4 file (`.pbrt`, `.pbrt.gz`) through
/// [`pbrt::load_pbrt`], anything else as raydiant's own TOML.
pub fn load_scene(path: &std::path::Path) -> Result<Scene, crate::Error> {
    load_scene_with(path, pbrt::PbrtOptions::default())
}

/// [`load_scene`] with the options of the pbrt reader (`strict`: a warning is an error).
pub fn load_scene_with(
    path: &std::path::Path,
    pbrt_options: pbrt::PbrtOptions,
) -> Result<Scene, crate::Error> {
    load_scene_opts(
        path,
        &LoadOptions {
            pbrt: pbrt_options,
            ..LoadOptions::default()
        },
    )
}

/// What the readers of the formats that have choices are told.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LoadOptions {
    /// The pbrt reader's.
    pub pbrt: pbrt::PbrtOptions,
    /// The glTF reader's: which scene and camera, what light.
    pub gltf: gltf::GltfOptions,
    /// A Mitsuba scene's parameters, `(name, value)` over its `<default>`s (`-D name=value`).
    pub mitsuba: Vec<(String, String)>,
}

/// [`load_scene`] with each reader's options: raydiant's TOML, pbrt-v4 (`.pbrt`,
/// `.pbrt.gz`), glTF 2.0 (`.gltf`, `.glb`), Mitsuba 3 (`.xml`) or NFF (`.nff`), by the file's
/// name.
pub fn load_scene_opts(
    path: &std::path::Path,
    options: &LoadOptions,
) -> Result<Scene, crate::Error> {
    if is_pbrt(path) {
        pbrt::load_pbrt(path, options.pbrt)
    } else if gltf::is_gltf(path) {
        gltf::load_gltf(path, &options.gltf)
    } else if mitsuba::is_mitsuba(path) {
        mitsuba::load_mitsuba(path, &options.mitsuba)
    } else if is_nff(path) {
        nff::load_nff(path)
    } else {
        native::load_scene(path)
    }
}

/// Whether `path` names an NFF file (`.nff`).
pub fn is_nff(path: &std::path::Path) -> bool {
    path.extension()
        .is_some_and(|e| e.to_string_lossy().eq_ignore_ascii_case("nff"))
}

/// Whether `path` names a pbrt file (`.pbrt` or `.pbrt.gz`).
pub fn is_pbrt(path: &std::path::Path) -> bool {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    name.ends_with(".pbrt") || name.ends_with(".pbrt.gz")
}

use crate::accel::bvh::{BuildOptions, Bvh, RayInv};
use crate::camera::Camera;
use crate::light::Light;
use crate::material::Material;
use crate::math::{Aabb, Color, Ray, Transform, Vec2, Vec3};
use crate::shape::{moller_trumbore_edges, Candidate, LocalHit, Ray4, Shape, Tri4};

/// A shape placed in the world with a material.
#[derive(Clone, Debug, PartialEq)]
pub struct Object {
    /// What it is, in its own coordinates.
    pub shape: Shape,
    /// Object-to-world transform; `None` when the shape is given in world coordinates.
    pub transform: Option<Transform>,
    /// For a moving object: its transform when the shutter closes (`transform`, or the identity,
    /// is where it is when the shutter opens). In between it moves smoothly.
    pub transform_end: Option<Transform>,
    /// Index into [`Scene::materials`].
    pub material: u32,
    /// For a mesh with several materials: the scene material of each of the mesh's material
    /// slots (empty: `material` everywhere).
    pub slot_materials: Vec<u32>,
    /// Its name in the scene file, if any (for lights' `body` and messages).
    pub name: Option<String>,
    /// A cut-out: the surface is there where the texture's first channel at the hit is 1, not
    /// there where it is 0, and there for that share of rays in between (stochastic
    /// transparency, decided by a hash of the ray so that a render stays a function of its
    /// inputs). `None`: everywhere.
    pub alpha: Option<crate::texture::Texture>,
}

/// How many cut-out surfaces one ray passes through at most before it is taken to hit nothing
/// (a bound for degenerate stacks; a forest seen edge-on crosses a few dozen leaves).
pub const MAX_CUT_OUTS: u32 = 256;

impl Object {
    /// Whether the surface is there at `hit` for `ray` (the ray as first traced; `layer` counts
    /// the cut-outs it has passed): alpha 1 is solid, 0 a hole, `a` in between there for a
    /// share `a` of rays (pbrt-v4's rule, with a hash of the ray for the chance).
    pub fn is_there(&self, hit: &Hit, ray: &Ray, layer: u32) -> bool {
        let Some(alpha) = &self.alpha else {
            return true;
        };
        let a = alpha.eval_at(&hit.tex()).x;
        if a >= 1.0 {
            return true;
        }
        if !(a > 0.0) {
            return false;
        }
        crate::sampler::ray_hash(ray.o.to_array(), ray.d.to_array(), layer) < a
    }

    /// An object of `shape` and material index `material`, in world coordinates (the builder
    /// makes them from [`ObjectSpec`]s; the tests here place shapes directly).
    #[cfg(test)]
    fn new(shape: Shape, material: u32) -> Object {
        Object {
            shape,
            transform: None,
            transform_end: None,
            material,
            slot_materials: Vec::new(),
            name: None,
            alpha: None,
        }
    }

    #[cfg(test)]
    fn with_transform(mut self, t: Transform) -> Object {
        self.transform = Some(t);
        self
    }

    /// The box around the object in world coordinates (over its whole motion, if it moves: the
    /// union of the boxes at 33 moments, widened by 1% for the curve between them).
    pub fn bounds(&self) -> Aabb {
        let b = self.shape.bounds();
        match (&self.transform, &self.transform_end) {
            (_, Some(_)) => {
                let mut u = Aabb::EMPTY;
                for k in 0..=32 {
                    if let Some(t) = self.transform_at(k as f32 / 32.0) {
                        u = u.union(b.transformed(&t.m));
                    }
                }
                let pad = (u.max - u.min) * 0.01;
                Aabb {
                    min: u.min - pad,
                    max: u.max + pad,
                }
            }
            (Some(t), None) => b.transformed(&t.m),
            (None, None) => b,
        }
    }

    /// The object-to-world transform at time `s` of the shutter (0 open, 1 close).
    #[inline]
    pub fn transform_at(&self, s: f32) -> Option<Transform> {
        match &self.transform_end {
            None => self.transform,
            Some(end) => {
                let start = self.transform.unwrap_or_else(Transform::identity);
                start.lerp(end, s.clamp(0.0, 1.0)).or(Some(start))
            }
        }
    }

    /// The nearest hit with `0 < t < t_max`: a transformed shape is hit by the ray carried into
    /// its own space (where `t` means the same point).
    #[inline]
    pub fn hit(&self, ray: &Ray, t_max: f32) -> Option<Candidate> {
        if self.transform_end.is_some() {
            let tr = self.transform_at(ray.time)?;
            return self.shape.hit(&tr.ray_to_local(ray), t_max);
        }
        match &self.transform {
            None => self.shape.hit(ray, t_max),
            Some(tr) => self.shape.hit(&tr.ray_to_local(ray), t_max),
        }
    }

    /// Is the object hit anywhere in `(0, t_max)`?
    #[inline]
    pub fn occluded(&self, ray: &Ray, t_max: f32) -> bool {
        if self.transform_end.is_some() {
            return match self.transform_at(ray.time) {
                Some(tr) => self.shape.occluded(&tr.ray_to_local(ray), t_max),
                None => false,
            };
        }
        match &self.transform {
            None => self.shape.occluded(ray, t_max),
            Some(tr) => self.shape.occluded(&tr.ray_to_local(ray), t_max),
        }
    }

    /// The material at a hit: the object's, or that of the mesh triangle's material slot.
    #[inline]
    pub fn material_at(&self, c: &Candidate) -> u32 {
        match &self.shape {
            Shape::Mesh(m) if !self.slot_materials.is_empty() => m
                .material_slot(c.part)
                .and_then(|s| self.slot_materials.get(s as usize).copied())
                .unwrap_or(self.material),
            Shape::Csg(t) => t.material_at(c),
            _ => self.material,
        }
    }

    /// The surface at a hit this object reported for `ray`, in world coordinates; normals come
    /// back through the inverse transpose.
    #[inline]
    pub fn surface(&self, ray: &Ray, c: &Candidate) -> LocalHit {
        self.surface_with(ray, c, true)
    }

    /// [`Object::surface`], with the uv worked out only if `uv` (else they may be zero).
    #[inline]
    pub fn surface_with(&self, ray: &Ray, c: &Candidate, uv: bool) -> LocalHit {
        let moving;
        let transform = if self.transform_end.is_some() {
            moving = self.transform_at(ray.time);
            &moving
        } else {
            &self.transform
        };
        match transform {
            None => self.shape.surface_with(ray, c, uv),
            Some(tr) => {
                let h = self.shape.surface_with(&tr.ray_to_local(ray), c, uv);
                LocalHit {
                    t: h.t,
                    p: tr.point(h.p),
                    ng: tr.normal(h.ng),
                    ns: tr.normal(h.ns),
                    uv: h.uv,
                    dpdu: tr.vector(h.dpdu),
                    dpdv: tr.vector(h.dpdv),
                }
            }
        }
    }
}

/// A ray's nearest hit, in world coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Distance along the ray.
    pub t: f32,
    /// The point hit.
    pub p: Vec3,
    /// Geometric normal, pointing out of the surface (not toward the ray).
    pub ng: Vec3,
    /// Shading normal, on the same side as `ng`.
    pub ns: Vec3,
    /// Surface coordinates at the hit.
    pub uv: Vec2,
    /// `dp/du`, the tangent that orients a normal map.
    pub dpdu: Vec3,
    /// `dp/dv` (exact on quads, triangles and meshes), what a bump map's slope in `v` follows.
    pub dpdv: Vec3,
    /// The side of the bitangent `dp/dv`: `+1` where it is `ns x dpdu`, `-1` where the surface's
    /// uv are mirrored.
    pub bitangent_sign: f32,
    /// A mesh's second set of uv (`uv` where it has none).
    pub uv1: Vec2,
    /// A mesh's vertex colour, RGBA (white where it has none).
    pub color: [f32; 4],
    /// True when the ray arrives on the side `ng` points to (from outside a solid).
    pub front_face: bool,
    /// Index into [`Scene::objects`].
    pub object: u32,
    /// Index into [`Scene::materials`].
    pub material: u32,
    /// The moment of the ray that found the hit (for the rays spawned from it).
    pub time: f32,
}

impl Hit {
    /// What textures are looked up by here.
    pub fn tex(&self) -> crate::texture::TexCoord {
        crate::texture::TexCoord {
            uv: self.uv,
            uv1: self.uv1,
            color: self.color,
        }
    }
}

/// What a ray that hits nothing sees.
#[derive(Clone, Debug, PartialEq)]
pub enum Background {
    /// One colour everywhere.
    Color(Color),
    /// A blend from `bottom` (looking along `-up`) to `top` (looking along `up`):
    /// `top + (bottom - top) (1 - s)^power` with `s = (1 + d . up) / 2`; power 1 is linear.
    Gradient {
        /// Colour looking along `up`.
        top: Color,
        /// Colour looking along `-up`.
        bottom: Color,
        /// Unit vector: the gradient's up.
        up: Vec3,
        /// Shape of the blend: 1 is linear.
        power: f32,
    },
    /// An environment image all around (and a light the path tracer samples).
    Environment(std::sync::Arc<crate::light::Environment>),
}

impl Background {
    /// What a ray in direction `dir` sees.
    #[inline]
    pub fn eval(&self, dir: Vec3) -> Color {
        match self {
            Background::Color(c) => *c,
            Background::Gradient {
                top,
                bottom,
                up,
                power,
            } => {
                let s = (0.5 * (dir.dot(*up) + 1.0)).clamp(0.0, 1.0);
                let w = if *power == 1.0 {
                    1.0 - s
                } else {
                    (1.0 - s).powf(*power)
                };
                *top + (*bottom - *top) * w
            }
            Background::Environment(e) => e.eval(dir),
        }
    }
}

/// How an image is made: resolution, samples, seed, recursion depth.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderSettings {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Samples per pixel.
    pub spp: u32,
    /// Seed of the sample pattern.
    pub seed: u64,
    /// Rays deeper than this (the camera ray is depth 1) return black.
    pub max_depth: u32,
    /// The sample pattern.
    pub sampler: crate::sampler::SamplerKind,
    /// The pixel reconstruction filter.
    pub filter: crate::film::Filter,
    /// Splatting or importance sampling of the filter.
    pub filter_mode: crate::film::FilterMode,
    /// The light transport algorithm.
    pub integrator: IntegratorKind,
    /// Photons a pass (photon mapping); 0: as many as the image has pixels.
    pub photons: u32,
    /// Each pixel's photon-gathering radius before the first pass, in scene units; 0: from the
    /// scene's size and the photons a pass ([`RenderSettings::photon_radius_for`]). For
    /// photon mapping, the largest radius a density estimate reaches.
    pub photon_radius: f32,
    /// Photon mapping: photons emitted for the caustic map; 0: as many as `photons`.
    pub caustic_photons: u32,
    /// Photon mapping: the nearest photons a density estimate takes; 0: 64.
    pub photon_k: u32,
    /// BDPT: also render the image of each strategy's weighted contribution
    /// ([`crate::Rendered::strategies`]).
    pub strategy_images: bool,
    /// BDPT's strategy images: each strategy's weighted contribution (they sum to the image;
    /// pbrt's `visualizeweights`), or where false its own estimate of the light it can carry,
    /// without its weight (pbrt's `visualizestrategies`).
    pub strategy_weights: bool,
    /// The path tracer: what the camera sees directly of lights (an emitting surface, the
    /// sky) is black; their light reaches the image only by way of other surfaces (Mitsuba's
    /// `hide_emitters`).
    pub hide_emitters: bool,
    /// The AOVs to render beside the image ([`crate::aov`]), in the order given.
    pub aovs: Vec<crate::aov::Aov>,
    /// Adaptive sampling: a pixel takes no more samples once the estimated error of its value
    /// relative to white falls below this ([`crate::film::Moments::error`]; checked every
    /// [`crate::render::ADAPTIVE_STEP`] passes from `adaptive_min` on); 0: off, every pixel
    /// takes `spp`.
    pub adaptive: f32,
    /// Adaptive sampling: the samples every pixel takes before the first check
    /// ([`crate::render::ADAPTIVE_MIN`] unless set).
    pub adaptive_min: u32,
}

impl RenderSettings {
    /// The photons a pass: `photons`, or the image's pixels where it is 0.
    pub fn photons_per_pass(&self) -> u32 {
        if self.photons > 0 {
            self.photons
        } else {
            (self.width as u64 * self.height as u64)
                .min(crate::integrator::sppm::MAX_PHOTONS as u64) as u32
        }
    }

    /// The initial photon radius for a scene whose bounding sphere has radius `bound`:
    /// `photon_radius`, or where it is 0, `bound sqrt(128 / (pi N))` for `N` photons a pass
    /// (about the radius within which a pass's photons, spread over surfaces the size of the
    /// scene, put a dozen).
    pub fn photon_radius_for(&self, bound: f32) -> f32 {
        if self.photon_radius > 0.0 {
            self.photon_radius
        } else {
            bound * (128.0 / (std::f32::consts::PI * self.photons_per_pass() as f32)).sqrt()
        }
    }
}

/// Which integrator renders the image.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum IntegratorKind {
    /// Whitted recursion with the distribution ray tracer's stochastic effects.
    #[default]
    Whitted,
    /// Physically based path tracing with next-event estimation and MIS.
    Path,
    /// Paths from the lights, each vertex joined to the camera ([`crate::integrator::LightTracer`]).
    Light,
    /// Stochastic progressive photon mapping ([`crate::integrator::Sppm`]).
    Sppm,
    /// Jensen's photon mapping: a global and a caustic photon map, final gathering
    /// ([`crate::integrator::photon`]).
    Photon,
    /// Bidirectional path tracing with multiple importance sampling over all strategies
    /// ([`crate::integrator::bdpt`]).
    Bdpt,
    /// Vertex connection and merging: BDPT's strategies and photon mapping's merges, weighted
    /// together ([`crate::integrator::vcm`]).
    Vcm,
}

crate::names::named!(IntegratorKind, "integrator" {
    Whitted = "whitted",
    Path = "path",
    Light = "light",
    Sppm = "sppm",
    Photon = "photon",
    Bdpt = "bdpt",
    Vcm = "vcm",
});

impl Default for RenderSettings {
    fn default() -> RenderSettings {
        RenderSettings {
            width: 640,
            height: 480,
            spp: 1,
            seed: 0,
            max_depth: 8,
            sampler: Default::default(),
            filter: Default::default(),
            filter_mode: Default::default(),
            integrator: Default::default(),
            photons: 0,
            photon_radius: 0.0,
            caustic_photons: 0,
            photon_k: 0,
            strategy_images: false,
            aovs: Vec::new(),
            adaptive: 0.0,
            adaptive_min: crate::render::ADAPTIVE_MIN,
            strategy_weights: true,
            hide_emitters: false,
        }
    }
}

/// Everything needed to render an image, ready to render: made by [`SceneBuilder::build`],
/// which builds its BVH and light sampler. Its geometry, materials and lights do not change
/// after; its settings and output may ([`Scene::settings_mut`], [`Scene::output_mut`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    pub(crate) camera: Camera,
    pub(crate) objects: Vec<Object>,
    /// Index 0 is the default matte grey.
    pub(crate) materials: Vec<Material>,
    pub(crate) lights: Vec<Light>,
    pub(crate) background: Background,
    pub(crate) ambient_light: Color,
    pub(crate) settings: RenderSettings,
    pub(crate) output: crate::image_io::OutputSettings,
    pub(crate) warnings: Vec<String>,
    pub(crate) inputs: Vec<std::path::PathBuf>,
    accel: SceneAccel,
}

/// The nearest hit along a ray, before its surface is worked out: the object, its position in
/// the scene's BVH when the BVH found it (a world-space triangle's surface is written down
/// there), and the shape's candidate.
#[derive(Clone, Copy, Debug)]
struct Nearest {
    object: u32,
    bvh_position: Option<u32>,
    c: Candidate,
}

/// Up to this many bounded objects, the scene tests them in a loop rather than through its BVH.
const LINEAR_OBJECTS: usize = 4;

/// The instance level: a BVH over the objects that have finite bounds, and a list of those that
/// do not (infinite planes).
#[derive(Clone, Debug, Default, PartialEq)]
struct SceneAccel {
    bvh: Bvh,
    /// Object indices in BVH order.
    order: Vec<u32>,
    unbounded: Vec<u32>,
    lights: LightPower,
    /// Whether any material lets shadow feelers through (else any hit blocks them).
    transmit_shadows: bool,
    /// Whether any object has a cut-out (else the nearest hit is the answer).
    has_alpha: bool,
    /// For each object in BVH order: its shape, where the scene tests it without going through
    /// the object ([`Direct`]).
    direct: Vec<Direct>,
    /// The objects tested in a loop, in order, with their shapes: the unbounded ones, then,
    /// where there are at most [`LINEAR_OBJECTS`] others, those too (else the BVH has them).
    linear: Vec<(u32, Direct)>,
    /// For the same objects, when the triangle has no vertex normals or uv: its unit normal, so
    /// that the hit's surface is written down here without going through the object.
    flat_normals: Vec<Option<Vec3>>,
    /// For each BVH position that starts a leaf whose objects are all such triangles, the index
    /// in `blocks` of those triangles laid out for one four-wide test (else `NO_BLOCK`).
    leaf_block: Vec<u32>,
    blocks: Vec<Tri4>,
    /// For each object (by index): whether nothing reads the uv of its hits (no cut-out, and
    /// its one material's textures do not depend on them), so they are not worked out.
    uv_unread: Vec<bool>,
}

/// No block for the leaf starting here.
const NO_BLOCK: u32 = u32::MAX;

/// An object's shape as the scene tests it: a sphere, a plane or a triangle in world
/// coordinates (not moving) directly, with the shape's own arithmetic (so the same bits), and
/// anything else through its object. On a scene of a few spheres and a plane, going through
/// the object (its transform's checks, then the match over every kind of shape, whose tag is
/// folded into another field's spare values) cost as much as the test itself.
#[derive(Clone, Debug, PartialEq)]
enum Direct {
    /// A triangle's corner and edges.
    Triangle([Vec3; 3]),
    /// A sphere, tested as [`crate::shape::Sphere::hit`].
    Sphere(crate::shape::Sphere),
    /// A plane, tested as [`crate::shape::Plane::hit`].
    Plane(crate::shape::Plane),
    /// Any other object (placed, moving, or of another shape): through [`Object::hit`].
    Object,
}

impl Direct {
    fn of(o: &Object) -> Direct {
        match (&o.shape, &o.transform, &o.transform_end) {
            (Shape::Triangle(t), None, None) => Direct::Triangle([t.a, t.b - t.a, t.c - t.a]),
            (Shape::Sphere(s), None, None) => Direct::Sphere(s.clone()),
            (Shape::Plane(p), None, None) => Direct::Plane(p.clone()),
            _ => Direct::Object,
        }
    }

    /// The nearest hit of object `i` (whose shape this is) in `(0, t_max)`.
    #[inline(always)]
    fn hit(&self, objects: &[Object], i: u32, ray: &Ray, t_max: f32) -> Option<Candidate> {
        match self {
            Direct::Triangle([a, e1, e2]) => {
                let (t, u, v) = moller_trumbore_edges(ray, *a, *e1, *e2, t_max)?;
                Some(Candidate { t, u, v, part: 0 })
            }
            Direct::Sphere(s) => s.hit(ray, t_max),
            Direct::Plane(p) => p.hit(ray, t_max),
            Direct::Object => objects[i as usize].hit(ray, t_max),
        }
    }

    /// Whether object `i` is hit anywhere in `(0, t_max)`.
    #[inline(always)]
    fn occluded(&self, objects: &[Object], i: u32, ray: &Ray, t_max: f32) -> bool {
        match self {
            Direct::Object => objects[i as usize].occluded(ray, t_max),
            d => d.hit(objects, i, ray, t_max).is_some(),
        }
    }
}

impl SceneAccel {
    /// The object at BVH position `k` and its hit, if any.
    #[inline]
    fn hit(&self, objects: &[Object], k: u32, ray: &Ray, t_max: f32) -> Option<(u32, Candidate)> {
        let i = self.order[k as usize];
        let c = self.direct[k as usize].hit(objects, i, ray, t_max)?;
        Some((i, c))
    }

    #[inline]
    fn occluded(&self, objects: &[Object], k: u32, ray: &Ray, t_max: f32) -> bool {
        self.direct[k as usize].occluded(objects, self.order[k as usize], ray, t_max)
    }

    /// The surface at a hit of the object at BVH position `k`: for a flat world-space triangle,
    /// what [`crate::shape::Triangle::surface`] gives, with the normal computed once at build.
    #[inline]
    fn surface(&self, objects: &[Object], k: u32, ray: &Ray, c: &Candidate) -> LocalHit {
        let obj = &objects[self.order[k as usize] as usize];
        match (&obj.shape, self.flat_normals[k as usize]) {
            (Shape::Triangle(tri), Some(ng)) => {
                let w = 1.0 - c.u - c.v;
                LocalHit {
                    t: c.t,
                    p: tri.a * w + tri.b * c.u + tri.c * c.v,
                    ng,
                    ns: ng,
                    uv: Vec2::new(c.u, c.v),
                    dpdu: tri.b - tri.a,
                    dpdv: tri.c - tri.a,
                }
            }
            _ => obj.surface(ray, c),
        }
    }
}

/// The area lights with the probability of choosing each, in proportion to its power
/// (luminance of the radiance times the area), for the path tracer's light sampling.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LightPower {
    /// Index into `Scene::lights` of each area light.
    light: Vec<usize>,
    cdf: crate::sampler::Cdf,
    prob: Vec<f32>,
    /// For each object, the position in `light` of its area light, if it is one.
    /// (indexed by object: an emitter hit looks it up, so no hashing)
    by_object: Vec<Option<u32>>,
    /// Whether each light (by position in `light`) glows on both sides.
    two_sided: Vec<bool>,
    /// Probability of sampling the environment instead of an area light.
    pub env_prob: f32,
    /// Whether some area light is a set of triangles (whose sampling reads memory at random).
    triangles: bool,
}

/// What light sampling chose.
pub enum LightChoice {
    /// An area light: its index in `Scene::lights` and the probability of choosing it.
    Area(usize, f32),
    /// The environment, with the probability of choosing it.
    Environment(f32),
}

impl LightPower {
    fn new(lights: &[Light], has_env: bool) -> LightPower {
        let mut out = LightPower::default();
        let mut power = Vec::new();
        for (i, l) in lights.iter().enumerate() {
            if let Light::Area {
                object,
                emitter,
                radiance,
                two_sided,
                ..
            } = l
            {
                let o = *object as usize;
                if out.by_object.len() <= o {
                    out.by_object.resize(o + 1, None);
                }
                out.by_object[o] = Some(out.light.len() as u32);
                out.light.push(i);
                out.two_sided.push(*two_sided);
                out.triangles |= matches!(emitter, crate::light::Emitter::Triangles(_));
                let sides = if *two_sided { 2.0 } else { 1.0 };
                power.push(crate::math::luminance(*radiance).max(1e-6) * emitter.area() * sides);
            }
        }
        out.env_prob = match (has_env, power.is_empty()) {
            (false, _) => 0.0,
            (true, true) => 1.0,
            (true, false) => 0.5,
        };
        let total: f32 = power.iter().sum();
        out.prob = power
            .iter()
            .map(|p| p / total * (1.0 - out.env_prob))
            .collect();
        out.cdf = crate::sampler::Cdf::new(&power);
        out
    }

    /// A light for `u` in `[0, 1)`: the environment with probability `env_prob`, else an area
    /// light in proportion to its power.
    pub fn choose_any(&self, u: f32) -> Option<LightChoice> {
        self.choose_any_with(|| u)
    }

    /// True when some area light is a set of triangles (a mesh, a polygon): light sampling
    /// then reads a triangle at random, which [`LightPower::prefetch`] can ask for early.
    pub fn has_triangles(&self) -> bool {
        self.triangles
    }

    /// True when there is nothing to choose: one area light and no environment, or only the
    /// environment (so no random number is needed).
    pub fn single(&self) -> bool {
        self.light.len() + (self.env_prob > 0.0) as usize == 1
    }

    /// [`LightPower::choose_any`] drawing its number from `u` only when there is a choice.
    #[inline]
    pub fn choose_any_with(&self, u: impl FnOnce() -> f32) -> Option<LightChoice> {
        let u = if self.single() { 0.5 } else { u() };
        if u < self.env_prob {
            return Some(LightChoice::Environment(self.env_prob));
        }
        let u = (u - self.env_prob) / (1.0 - self.env_prob);
        self.choose(u).map(|(i, p)| LightChoice::Area(i, p))
    }

    /// An area light for `u` in `[0, 1)`: its index in `Scene::lights` and the probability of the
    /// choice.
    pub fn choose(&self, u: f32) -> Option<(usize, f32)> {
        if self.light.is_empty() {
            return None;
        }
        let (k, _) = self.cdf.sample(u);
        Some((self.light[k], self.prob[k]))
    }

    /// True when area light `k` (a position from [`LightPower::index_of`]) glows on both
    /// sides.
    pub fn two_sided(&self, k: usize) -> bool {
        self.two_sided[k]
    }

    /// The index in `Scene::lights` of area light `k` (a position from
    /// [`LightPower::index_of`]).
    pub fn light_index(&self, k: usize) -> usize {
        self.light[k]
    }

    /// Whether a glowing surface, hit on its front (`front_face`) or back, sends its emission
    /// back along the ray: an area light on its front only (both sides if two-sided), as its
    /// light sampling counts it; other glowing surfaces on both sides.
    pub fn emits_toward(&self, object: u32, front_face: bool) -> bool {
        match self.index_of(object) {
            Some(k) => front_face || self.two_sided[k],
            None => true,
        }
    }

    /// Which area light (as a position for [`LightPower::pdf_li`]) an object is.
    pub fn index_of(&self, object: u32) -> Option<usize> {
        self.by_object
            .get(object as usize)
            .copied()
            .flatten()
            .map(|k| k as usize)
    }

    /// The pdf (solid angle, choice included) with which [`LightPower::sample_li`] from `from`
    /// would have drawn the point `hit` of area light `k` (a position from
    /// [`LightPower::index_of`]).
    pub fn pdf_li(&self, scene: &Scene, k: usize, from: Vec3, hit: &Hit) -> f32 {
        scene.lights[self.light[k]].pdf_li(from, hit.p, hit.ng, self.prob[k])
    }

    /// The pdf (solid angle, choice included) with which [`LightPower::sample_li`] draws the
    /// sky's direction `d`.
    pub fn pdf_env(&self, env: &crate::light::Environment, d: Vec3) -> f32 {
        self.env_prob * env.pdf(d)
    }

    /// Next-event estimation's light at `p`: the sky or an area light, chosen in proportion to
    /// power (`u_choose` is drawn only where there is a choice), and a direction toward it for
    /// `u`, its pdf including the choice. Point, spot and directional lights are not chosen
    /// here: no other strategy finds them, so every one is sampled at every point.
    #[inline]
    pub fn sample_li(
        &self,
        scene: &Scene,
        p: Vec3,
        u_choose: impl FnOnce() -> f32,
        u: (f32, f32),
    ) -> Option<crate::light::LightSample> {
        self.draw(scene, u_choose, u)?.toward(scene, p)
    }

    /// Starts reading the memory that [`LightPower::draw`] with the same numbers will read
    /// ([`Emitter::prefetch`](crate::light::Emitter::prefetch)); changes nothing.
    #[inline]
    pub fn prefetch(&self, scene: &Scene, u_choose: impl FnOnce() -> f32, u: (f32, f32)) {
        if let Some(LightChoice::Area(light, _)) = self.choose_any_with(u_choose) {
            if let Light::Area { emitter, .. } = &scene.lights[light] {
                emitter.prefetch(u.0);
            }
        }
    }

    /// The first half of [`LightPower::sample_li`], which does not depend on the point lit: the
    /// light chosen and its point (or the sky's direction).
    #[inline]
    pub fn draw(
        &self,
        scene: &Scene,
        u_choose: impl FnOnce() -> f32,
        u: (f32, f32),
    ) -> Option<LightDraw> {
        match self.choose_any_with(u_choose)? {
            LightChoice::Environment(p_env) => match &scene.background {
                Background::Environment(env) => {
                    let (wi, pdf) = env.sample(u);
                    Some(LightDraw::Sky {
                        wi,
                        pdf: pdf * p_env,
                    })
                }
                _ => None,
            },
            LightChoice::Area(light, p_choose) => match &scene.lights[light] {
                Light::Area { emitter, .. } => {
                    let (point, normal) = emitter.sample(u.0, u.1);
                    Some(LightDraw::Area {
                        light,
                        p_choose,
                        point,
                        normal,
                    })
                }
                _ => None,
            },
        }
    }
}

/// A light drawn for next-event estimation before the point it lights is known
/// ([`LightPower::draw`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LightDraw {
    /// A point of an area light.
    Area {
        /// The light's index in `Scene::lights`.
        light: usize,
        /// The probability with which it was chosen.
        p_choose: f32,
        /// The point drawn on it (uniform by area).
        point: Vec3,
        /// The surface normal there, toward its front.
        normal: Vec3,
    },
    /// A direction of the sky.
    Sky {
        /// The direction.
        wi: Vec3,
        /// Its pdf (solid angle), times the probability with which the sky was chosen.
        pdf: f32,
    },
}

impl LightDraw {
    /// The light arriving at `p` from what was drawn: `None` from behind a one-sided light,
    /// or where the sky's density is 0.
    #[inline]
    pub fn toward(&self, scene: &Scene, p: Vec3) -> Option<crate::light::LightSample> {
        match *self {
            LightDraw::Area {
                light,
                p_choose,
                point,
                normal,
            } => scene.lights[light].li_from_point(p, point, normal, p_choose),
            LightDraw::Sky { wi, pdf } => {
                let Background::Environment(env) = &scene.background else {
                    return None;
                };
                env.li_from(wi, pdf)
            }
        }
    }
}

impl Scene {
    /// An empty scene seen by `camera` (the builder fills it and calls [`Scene::commit`]).
    pub(crate) fn new(camera: Camera) -> Scene {
        Scene {
            camera,
            objects: Vec::new(),
            materials: Vec::new(),
            lights: Vec::new(),
            background: Background::Color(Color::ZERO),
            ambient_light: Color::ZERO,
            settings: RenderSettings::default(),
            output: Default::default(),
            warnings: Vec::new(),
            inputs: Vec::new(),
            accel: SceneAccel::default(),
        }
    }

    /// The camera.
    pub fn camera(&self) -> &Camera {
        &self.camera
    }

    /// The objects; [`Hit::object`] indexes them.
    pub fn objects(&self) -> &[Object] {
        &self.objects
    }

    /// The materials; index 0 is the default matte grey, [`Hit::material`] indexes them.
    pub fn materials(&self) -> &[Material] {
        &self.materials
    }

    /// The lights.
    pub fn lights(&self) -> &[Light] {
        &self.lights
    }

    /// What rays that hit nothing see.
    pub fn background(&self) -> &Background {
        &self.background
    }

    /// `I_ambient` of the lecture's `C_ambient`.
    pub fn ambient_light(&self) -> Color {
        self.ambient_light
    }

    /// Resolution, samples, depth, sampler, filter, integrator.
    pub fn settings(&self) -> &RenderSettings {
        &self.settings
    }

    /// The settings, to change (they are not part of what the scene built).
    pub fn settings_mut(&mut self) -> &mut RenderSettings {
        &mut self.settings
    }

    /// For a quick preview: at most `n x n` shadow feelers per area light and shaded point
    /// (the Whitted integrator's soft shadows, noisier; nothing the BVH or the light sampler
    /// depends on changes).
    pub fn cap_area_samples(&mut self, n: u32) {
        for l in &mut self.lights {
            if let Light::Area { samples, .. } = l {
                *samples = (*samples).min(n.max(1));
            }
        }
    }

    /// How the image is written.
    pub fn output(&self) -> &crate::image_io::OutputSettings {
        &self.output
    }

    /// How the image is written, to change.
    pub fn output_mut(&mut self) -> &mut crate::image_io::OutputSettings {
        &mut self.output
    }

    /// Things worth telling the user that did not stop the scene from loading (degenerate
    /// triangles skipped, ...).
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// The files the scene was read from: the scene file, its meshes (and their material
    /// libraries), textures and environment map. An output must not replace any of them.
    pub fn inputs(&self) -> &[std::path::PathBuf] {
        &self.inputs
    }

    /// Builds the BVH over the objects and the light sampler, once, when the builder is done.
    pub(crate) fn commit(&mut self) {
        let boxes: Vec<Aabb> = self.objects.iter().map(|o| o.bounds()).collect();
        let unbounded: Vec<u32> = (0..self.objects.len() as u32)
            .filter(|&i| !boxes[i as usize].is_finite())
            .collect();
        let options = BuildOptions {
            max_leaf: 2,
            ..BuildOptions::default()
        };
        let (bvh, order) = Bvh::build(&boxes, options);
        // per object in BVH order: its shape as the scene tests it, and for a world-space
        // triangle without vertex normals or uv its unit normal (as Triangle::surface computes
        // it, so the same bits)
        let direct: Vec<Direct> = order
            .iter()
            .map(|&i| Direct::of(&self.objects[i as usize]))
            .collect();
        let triangles: Vec<Option<[Vec3; 3]>> = direct
            .iter()
            .map(|d| match d {
                Direct::Triangle(t) => Some(*t),
                _ => None,
            })
            .collect();
        let flat_normals: Vec<Option<Vec3>> = order
            .iter()
            .zip(&triangles)
            .map(|(&i, tri)| match (&self.objects[i as usize].shape, tri) {
                (Shape::Triangle(t), Some([_, e1, e2]))
                    if t.normals.is_none() && t.uvs.is_none() =>
                {
                    Some(e1.cross(*e2).normalize())
                }
                _ => None,
            })
            .collect();
        // leaves of up to four world-space triangles, each as one block: one SIMD test instead of
        // a scalar one per triangle, no branch per triangle (same t, u, v, bit for bit)
        let mut leaf_block = vec![NO_BLOCK; order.len()];
        let mut blocks = Vec::new();
        for (first, count, _) in bvh.leaves() {
            let range = first as usize..(first + count) as usize;
            let tris: Option<Vec<[Vec3; 3]>> = triangles[range].iter().copied().collect();
            if let Some(tris) = tris.filter(|t| t.len() <= 4) {
                let mut b = Tri4::EMPTY;
                for (lane, [a, e1, e2]) in tris.into_iter().enumerate() {
                    b.set(lane, a, e1, e2);
                }
                leaf_block[first as usize] = blocks.len() as u32;
                blocks.push(b);
            }
        }
        self.accel = SceneAccel {
            leaf_block,
            blocks,
            linear: unbounded
                .iter()
                .map(|&i| (i, Direct::of(&self.objects[i as usize])))
                .chain(
                    (order.len() <= LINEAR_OBJECTS)
                        .then(|| order.iter().copied().zip(direct.iter().cloned()))
                        .into_iter()
                        .flatten(),
                )
                .collect(),
            direct,
            flat_normals,
            bvh,
            order,
            unbounded,
            lights: LightPower::new(
                &self.lights,
                matches!(self.background, Background::Environment(_)),
            ),
            transmit_shadows: self.materials.iter().any(|m| m.transmit_shadows),
            has_alpha: self.objects.iter().any(|o| o.alpha.is_some()),
            uv_unread: self
                .objects
                .iter()
                .map(|o| {
                    o.alpha.is_none()
                        && o.slot_materials.is_empty()
                        && !matches!(o.shape, Shape::Csg(_))
                        && self
                            .materials
                            .get(o.material as usize)
                            .is_some_and(|m| !m.reads_uv())
                })
                .collect(),
        };
    }

    /// The area lights and their probabilities.
    pub fn light_power(&self) -> &LightPower {
        &self.accel.lights
    }

    /// The lecture's `intersect(ray)`: for each object, find the minimum `t > 0` where the ray
    /// hits it; the nearest over all objects wins. A hit where an object's alpha cuts it out is
    /// passed through, and the search goes on beyond it.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<Hit> {
        // (inlined, so that the hit is written where the caller keeps it: copying it out of
        // nested calls was 7% of a Whitted render's time)
        if !self.accel.has_alpha {
            return self.first_surface(ray, t_max);
        }
        self.intersect_cut_outs(ray, t_max)
    }

    /// [`Scene::intersect`] in a scene where some object has a cut-out.
    #[inline(never)]
    fn intersect_cut_outs(&self, ray: &Ray, t_max: f32) -> Option<Hit> {
        let mut h = self.first_surface(ray, t_max)?;
        let mut r = *ray;
        let mut t_left = t_max;
        // each cut-out moves the ray past one surface; a bound keeps a degenerate case finite
        for layer in 0..MAX_CUT_OUTS {
            if self.objects[h.object as usize].is_there(&h, ray, layer) {
                // past a cut-out, the distance along the ray given
                if layer > 0 {
                    h.t = (h.p - ray.o).dot(ray.d) / ray.d.length_squared();
                }
                return Some(h);
            }
            let o = crate::math::offset_ray_origin(h.p, h.ng, r.d);
            t_left -= (o - r.o).length() / r.d.length();
            if t_left <= 0.0 {
                return None;
            }
            r = Ray::new(o, r.d).at_time(ray.time);
            h = self.first_surface(&r, t_left)?;
        }
        None
    }

    /// The nearest surface along `ray` before `t_max`, cut out or not.
    #[inline]
    fn first_surface(&self, ray: &Ray, t_max: f32) -> Option<Hit> {
        let n = self.nearest(ray, t_max)?;
        Some(self.surface_of(ray, &n))
    }

    /// The nearest hit along `ray` before `t_max`, cut out or not, without its surface: what a
    /// shadow feeler needs to know which object (and so which material) is in its way.
    fn nearest(&self, ray: &Ray, t_max: f32) -> Option<Nearest> {
        let mut best = None;
        let mut t_best = t_max;
        // (a handful of bounded objects are in the list too: testing them all costs less than
        // a traversal)
        for (i, d) in &self.accel.linear {
            if let Some(c) = d.hit(&self.objects, *i, ray, t_best) {
                t_best = c.t;
                best = Some(Nearest {
                    object: *i,
                    bvh_position: None,
                    c,
                });
            }
        }
        if self.accel.order.len() <= LINEAR_OBJECTS {
            best
        } else {
            self.nearest_in_bvh(ray, t_best).or(best)
        }
    }

    /// The nearest hit before `t_max` of the objects in the scene's BVH. (Apart from the loop
    /// over a few objects, so that the loop's frame is not the traversal's.)
    #[inline(never)]
    fn nearest_in_bvh(&self, ray: &Ray, t_max: f32) -> Option<Nearest> {
        let accel = &self.accel;
        let mut best = None;
        let inv = RayInv::new(ray);
        let r4 = Ray4::new(ray);
        accel
            .bvh
            .closest_leaves(&inv, t_max, |first, count, t_max| {
                if let Some(b) = accel.blocks.get(accel.leaf_block[first as usize] as usize) {
                    let (lane, t, u, v) = b.nearest(&r4, t_max)?;
                    let k = first + lane as u32;
                    best = Some(Nearest {
                        object: accel.order[k as usize],
                        bvh_position: Some(k),
                        c: Candidate { t, u, v, part: 0 },
                    });
                    return Some(t);
                }
                let mut t_max = t_max;
                let mut found = None;
                for k in first..first + count {
                    if let Some((i, c)) = accel.hit(&self.objects, k, ray, t_max) {
                        t_max = c.t;
                        found = Some(c.t);
                        best = Some(Nearest {
                            object: i,
                            bvh_position: Some(k),
                            c,
                        });
                    }
                }
                found
            });
        best
    }

    /// The surface at the hit [`Scene::nearest`] found along `ray`.
    #[inline]
    fn surface_of(&self, ray: &Ray, n: &Nearest) -> Hit {
        let (i, c, best_k) = (n.object, n.c, n.bvh_position);
        let obj = &self.objects[i as usize];
        let h = match best_k {
            Some(k) => self.accel.surface(&self.objects, k, ray, &c),
            None => {
                let uv = !self
                    .accel
                    .uv_unread
                    .get(i as usize)
                    .copied()
                    .unwrap_or(false);
                obj.surface_with(ray, &c, uv)
            }
        };
        let (mut uv1, mut color, mut bitangent_sign) = (h.uv, [1.0; 4], 1.0);
        if let Shape::Mesh(m) = &obj.shape {
            if m.has_attributes() {
                let (second, col, sign) = m.attributes(&c);
                uv1 = second.unwrap_or(h.uv);
                color = col;
                // a mirroring placement turns the frame over
                let mirrored = obj.transform.as_ref().is_some_and(Transform::mirrors);
                bitangent_sign = if mirrored { -sign } else { sign };
            }
        }
        Hit {
            t: h.t,
            p: h.p,
            ng: h.ng,
            ns: h.ns,
            uv: h.uv,
            dpdu: h.dpdu,
            dpdv: h.dpdv,
            bitangent_sign,
            uv1,
            color,
            front_face: ray.d.dot(h.ng) < 0.0,
            object: i,
            material: obj.material_at(&c),
            time: ray.time,
        }
    }

    /// Is anything in the way along `ray` before `t_max`? When the light has a `body`, a feeler
    /// whose first hit is that body reaches the light (Heckbert's `intersect(P, U) == l`).
    pub fn occluded(&self, ray: &Ray, t_max: f32, body: Option<u32>) -> bool {
        match body {
            // (a cut-out needs the hit's surface coordinates: the nearest hit that is there)
            None if self.accel.has_alpha => self.intersect(ray, t_max).is_some(),
            None => {
                let accel = &self.accel;
                let objects = &self.objects;
                accel
                    .linear
                    .iter()
                    .any(|(i, d)| d.occluded(objects, *i, ray, t_max))
                    || (accel.order.len() > LINEAR_OBJECTS
                        && accel.bvh.any(&RayInv::new(ray), t_max, |k, t_max| {
                            accel.occluded(objects, k, ray, t_max)
                        }))
            }
            // (without cut-outs, which object is first is all a feeler needs: no surface)
            Some(b) if !self.accel.has_alpha => {
                self.nearest(ray, t_max).is_some_and(|n| n.object != b)
            }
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
        if !self.accel.transmit_shadows {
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
            // Which object is first, and its material, decide whether the feeler goes on; only
            // a surface it crosses needs its point and normal worked out (a cut-out needs the
            // surface to tell whether it is there at all).
            // The feeler ends at the light's body (all of it got through so far) or at an
            // opaque surface (none did); else it crosses the surface.
            let ends = |object: u32, material: u32| {
                if Some(object) == body {
                    Some(through)
                } else if !self.materials[material as usize].transmit_shadows {
                    Some(Color::ZERO)
                } else {
                    None
                }
            };
            let h = if self.accel.has_alpha {
                let Some(h) = self.intersect(&r, t_left) else {
                    return through;
                };
                if let Some(c) = ends(h.object, h.material) {
                    return c;
                }
                h
            } else {
                let Some(n) = self.nearest(&r, t_left) else {
                    return through;
                };
                if let Some(c) = ends(n.object, self.objects[n.object as usize].material_at(&n.c)) {
                    return c;
                }
                self.surface_of(&r, &n)
            };
            through *= self.materials[h.material as usize].transmit;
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shape::{Cuboid, Cylinder, Disk, Plane, Polygon, Quad, Sphere, Triangle};
    use glam::Affine3A;

    /// Each shape placed by a transform is hit where the same shape built directly in world
    /// coordinates is hit, with the same normal.
    #[test]
    fn transformed_shapes_agree_with_shapes_built_in_place() {
        // a rigid motion plus uniform scale: maps each shape to a shape of the same kind
        let m = Affine3A::from_translation(glam::Vec3::new(0.5, -1.0, 3.0))
            * Affine3A::from_rotation_y(90f32.to_radians())
            * Affine3A::from_scale(glam::Vec3::splat(2.0));
        let t = Transform::new(m).unwrap();
        let p = |v: Vec3| t.point(v);
        let d = |v: Vec3| t.m.transform_vector3a(v);
        let pairs: Vec<(Shape, Shape)> = vec![
            (
                Shape::Sphere(Sphere::new(Vec3::new(0.1, 0.2, 0.3), 0.7)),
                Shape::Sphere(Sphere::new(p(Vec3::new(0.1, 0.2, 0.3)), 1.4)),
            ),
            (
                Shape::Plane(Plane::new(Vec3::ZERO, Vec3::Y)),
                Shape::Plane(Plane::new(p(Vec3::ZERO), d(Vec3::Y))),
            ),
            (
                Shape::Disk(Disk::new(Vec3::ZERO, Vec3::Z, 1.0, 0.2)),
                Shape::Disk(Disk::new(p(Vec3::ZERO), d(Vec3::Z), 2.0, 0.4)),
            ),
            (
                Shape::Cylinder(Cylinder::new(Vec3::ZERO, Vec3::Y, 0.5, true)),
                Shape::Cylinder(Cylinder::new(p(Vec3::ZERO), p(Vec3::Y), 1.0, true)),
            ),
            (
                Shape::Triangle(Triangle::new(Vec3::ZERO, Vec3::X, Vec3::Y)),
                Shape::Triangle(Triangle::new(p(Vec3::ZERO), p(Vec3::X), p(Vec3::Y))),
            ),
            (
                Shape::Polygon(
                    Polygon::new(vec![Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y])
                        .unwrap(),
                ),
                Shape::Polygon(
                    Polygon::new(vec![
                        p(Vec3::ZERO),
                        p(Vec3::X),
                        p(Vec3::new(1.0, 1.0, 0.0)),
                        p(Vec3::Y),
                    ])
                    .unwrap(),
                ),
            ),
            (
                Shape::Quad(Quad::new(Vec3::ZERO, Vec3::X, Vec3::Z)),
                Shape::Quad(Quad::new(p(Vec3::ZERO), d(Vec3::X), d(Vec3::Z))),
            ),
            (
                Shape::Cuboid(Cuboid::new(Vec3::splat(-0.5), Vec3::new(0.5, 1.0, 0.25))),
                Shape::Cuboid(Cuboid::new(
                    p(Vec3::splat(-0.5)),
                    p(Vec3::new(0.5, 1.0, 0.25)),
                )),
            ),
        ];
        for (local, world) in pairs {
            let kind = local.kind();
            let a = Object::new(local, 0).with_transform(t);
            let b = Object::new(world, 0);
            let target = a.bounds();
            let centre = if target.is_finite() {
                (target.min + target.max) * 0.5
            } else {
                p(Vec3::ZERO)
            };
            let (mut hits, mut mismatches) = (0, 0);
            for i in 0..400u32 {
                let u = |k: u32| crate::sampler::uniform(5, i, k, 0, 0) * 2.0 - 1.0;
                let o = centre + Vec3::new(u(0), u(1), u(2)).normalize() * 8.0;
                let aim = centre + Vec3::new(u(3), u(4), u(5)) * 1.5;
                let ray = Ray::new(o, (aim - o).normalize());
                match (a.hit(&ray, f32::INFINITY), b.hit(&ray, f32::INFINITY)) {
                    (None, None) => {}
                    (Some(ca), Some(cb)) => {
                        hits += 1;
                        assert!((ca.t - cb.t).abs() < 1e-3, "{kind}: t {} vs {}", ca.t, cb.t);
                        let (ha, hb) = (a.surface(&ray, &ca), b.surface(&ray, &cb));
                        assert!((ha.p - hb.p).length() < 1e-3, "{kind}: point");
                        assert!(
                            (ha.ng - hb.ng).length() < 1e-3,
                            "{kind}: normal {:?} vs {:?}",
                            ha.ng,
                            hb.ng
                        );
                    }
                    // a ray that grazes an edge may fall either way, by rounding
                    _ => mismatches += 1,
                }
            }
            assert!(hits > 40, "{kind}: the rays should hit often ({hits})");
            assert!(
                mismatches <= 2,
                "{kind}: {mismatches} rays hit one and miss the other"
            );
        }
    }

    #[test]
    fn shadow_feelers_stop_at_opaque_objects_and_pass_filtering_ones() {
        let scene = |transmit_shadows: bool| {
            let at = Location::in_code();
            let mut b = SceneBuilder::new(at.clone());
            b.camera = Some(crate::Camera::look_at(Vec3::ZERO, Vec3::Z, Vec3::Y, 40.0).unwrap());
            let glass = b
                .finished_material(
                    crate::material::Material {
                        transmit: Color::splat(0.5),
                        transmit_shadows,
                        ..Default::default()
                    },
                    &at,
                )
                .unwrap();
            let sphere = Shape::Sphere(Sphere::new(Vec3::new(0.0, 0.0, 5.0), 1.0));
            b.object(ObjectSpec::new(sphere).with_material(glass), &at)
                .unwrap();
            b.build().unwrap()
        };
        let s = scene(true);
        let ray = Ray::new(Vec3::ZERO, Vec3::Z);
        // two crossings of a sphere that passes half: a quarter gets through
        let through = s.shadow_transmittance(&ray, 10.0, None);
        assert!(
            (through - Color::splat(0.25)).length() < 1e-6,
            "{through:?}"
        );
        assert_eq!(
            s.shadow_transmittance(&ray, 3.0, None),
            Color::ONE,
            "light before it"
        );
        let s = scene(false);
        assert_eq!(s.shadow_transmittance(&ray, 10.0, None), Color::ZERO);
        assert_eq!(
            s.shadow_transmittance(&ray, 10.0, Some(0)),
            Color::ONE,
            "the light's own body"
        );
    }

    #[test]
    fn triangle_leaves_tested_four_wide_find_what_a_loop_over_the_triangles_finds() {
        // a few hundred world-space triangles (so the BVH's leaves become four-wide blocks): the
        // scene's nearest hit must be the brute-force one, bit for bit, and its surface that of
        // the triangle's own `surface`
        let u = |i: u32, k: u32| crate::sampler::uniform(3, i, 0, 0, k);
        let at = Location::in_code();
        let mut b = SceneBuilder::new(at.clone());
        b.camera = Some(crate::Camera::look_at(Vec3::ZERO, Vec3::Z, Vec3::Y, 40.0).unwrap());
        let point = |i: u32, k: u32| Vec3::new(u(i, k), u(i, k + 1), u(i, k + 2)) * 4.0 - 2.0;
        for i in 0..300 {
            let a = point(i, 0);
            let t = Triangle::new(a, a + (point(i, 3) * 0.2), a + (point(i, 6) * 0.2));
            b.object(ObjectSpec::new(Shape::Triangle(t)), &at).unwrap();
        }
        let scene = b.build().unwrap();
        assert!(
            !scene.accel.blocks.is_empty(),
            "leaves of triangles become blocks"
        );
        let rays = (0..3000).map(|i| {
            let o = point(1000 + i, 0) * 1.5;
            Ray::new(o, (point(1000 + i, 3) - o).normalize())
        });
        let hits = nearest_is_brute_force(&scene, rays);
        assert!(hits > 300, "{hits}");
    }

    /// Checks the scene's nearest hit of each ray against a loop over its objects' own tests:
    /// the same `t` (bit for bit) and object, the object's own surface (its uv wherever the
    /// material reads them), and feelers that agree. Returns the number of rays that hit.
    fn nearest_is_brute_force(scene: &Scene, rays: impl Iterator<Item = Ray>) -> usize {
        let mut hits = 0;
        for (i, ray) in rays.enumerate() {
            let mut want: Option<(u32, Candidate)> = None;
            for (k, obj) in scene.objects.iter().enumerate() {
                let t_max = want.map_or(f32::INFINITY, |w| w.1.t);
                if let Some(c) = obj.hit(&ray, t_max) {
                    want = Some((k as u32, c));
                }
            }
            let got = scene.intersect(&ray, f32::INFINITY);
            match (want, got) {
                (None, None) => assert!(!scene.occluded(&ray, f32::INFINITY, None)),
                (Some((k, c)), Some(h)) => {
                    hits += 1;
                    assert_eq!(h.t.to_bits(), c.t.to_bits(), "ray {i}");
                    assert_eq!(h.object, k, "ray {i}");
                    let s = scene.objects[k as usize].surface(&ray, &c);
                    assert_eq!((h.p, h.ng, h.dpdu), (s.p, s.ng, s.dpdu), "ray {i}");
                    if scene.materials[h.material as usize].reads_uv() {
                        assert_eq!(h.uv, s.uv, "ray {i}");
                    }
                    assert!(scene.occluded(&ray, h.t * 1.0001, None), "ray {i}");
                    assert!(!scene.occluded(&ray, h.t * 0.9999, None), "ray {i}");
                }
                (w, g) => panic!("ray {i}: {w:?} vs {g:?}"),
            }
        }
        hits
    }

    /// Spheres and planes, which the scene tests itself (`Direct`), in a scene small enough to
    /// be tested in a loop and in one with a BVH (with a placed sphere, which goes through its
    /// object): the same hits as the objects' own tests; and the uv of a hit are there wherever
    /// its material reads them (a checker), though they are skipped for a plain colour.
    #[test]
    fn spheres_and_planes_tested_directly_find_what_the_objects_find() {
        let u = |i: u32, k: u32| crate::sampler::uniform(4, i, 0, 0, k);
        let point = |i: u32, k: u32| Vec3::new(u(i, k), u(i, k + 1), u(i, k + 2)) * 4.0 - 2.0;
        for spheres in [2, 40] {
            let at = Location::in_code();
            let mut b = SceneBuilder::new(at.clone());
            b.camera = Some(crate::Camera::look_at(Vec3::ZERO, Vec3::Z, Vec3::Y, 40.0).unwrap());
            let plane = Plane::new(Vec3::new(0.0, -1.5, 0.0), Vec3::new(0.1, 1.0, 0.0));
            b.object(ObjectSpec::new(Shape::Plane(plane)), &at).unwrap();
            for i in 0..spheres {
                let s = Sphere::new(point(i, 0), 0.1 + 0.5 * u(i, 3));
                b.object(ObjectSpec::new(Shape::Sphere(s)), &at).unwrap();
            }
            if spheres > LINEAR_OBJECTS as u32 {
                let m = Affine3A::from_translation(glam::Vec3::new(0.3, 0.2, 0.1))
                    * Affine3A::from_scale(glam::Vec3::new(1.0, 2.0, 0.5));
                let s = ObjectSpec::new(Shape::Sphere(Sphere::new(Vec3::ZERO, 0.4)))
                    .with_transform(Transform::new(m).unwrap());
                b.object(s, &at).unwrap();
            }
            let mut scene = b.build().unwrap();
            // every other object reads its uv through a checker
            scene.materials.push(Material {
                color: crate::texture::Texture::Checker {
                    even: Color::ONE,
                    odd: Color::ZERO,
                    scale: 8.0,
                },
                ..Material::default()
            });
            let checker = scene.materials.len() as u32 - 1;
            for o in scene.objects.iter_mut().step_by(2) {
                o.material = checker;
            }
            scene.commit();
            let direct = scene
                .accel
                .direct
                .iter()
                .chain(scene.accel.linear.iter().map(|l| &l.1));
            assert!(direct.clone().any(|d| matches!(d, Direct::Sphere(_))));
            assert!(direct.clone().any(|d| matches!(d, Direct::Plane(_))));
            assert_eq!(
                direct.clone().any(|d| matches!(d, Direct::Object)),
                spheres > LINEAR_OBJECTS as u32
            );
            let rays = (0..3000).map(|i| {
                let o = point(1000 + i, 0) * 1.5;
                Ray::new(o, (point(1000 + i, 3) - o).normalize())
            });
            let hits = nearest_is_brute_force(&scene, rays);
            assert!(hits > 500, "{spheres} spheres: {hits}");
        }
    }
}
