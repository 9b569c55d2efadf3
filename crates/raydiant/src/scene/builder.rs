//! The scene builder: the one way to make a [`Scene`]. Every front end (the TOML scene file,
//! importers of other formats, a program) describes its scene to a [`SceneBuilder`] in the
//! renderer's own terms: shapes, materials by model, textures, meshes, lights, each with the
//! [`Location`] it was given at. [`SceneBuilder::build`] resolves every reference by name or
//! handle once, checks what only the whole scene can tell (a material that contains itself, an
//! area light whose object does not glow) and returns a scene that is ready to render: it owns
//! its BVH and light sampler, and nothing about it can be forgotten.
//!
//! ```
//! use raydiant::math::{Color, Vec3};
//! use raydiant::scene::{MaterialSpec, ModelSpec, Input, LightSpec, ObjectSpec, SceneBuilder};
//! use raydiant::shape::{Shape, Sphere};
//! use raydiant::light::Falloff;
//! use raydiant::error::Location;
//!
//! let here = Location::in_code();
//! let mut b = SceneBuilder::new(here.clone());
//! b.camera = Some(raydiant::Camera::look_at(Vec3::new(0.0, 0.0, -5.0), Vec3::ZERO, Vec3::Y, 40.0)?);
//! let red = b.material(Some("red"), MaterialSpec {
//!     color: Some(Input::Value(Color::new(0.8, 0.1, 0.1))),
//!     ..MaterialSpec::new(ModelSpec::Diffuse)
//! }, &here)?;
//! b.object(ObjectSpec::new(Shape::Sphere(Sphere::new(Vec3::ZERO, 1.0))).with_material(red), &here)?;
//! b.light(LightSpec::Point {
//!     position: Vec3::new(0.0, 5.0, -5.0),
//!     intensity: Color::splat(50.0),
//!     falloff: Falloff::InverseSquare,
//!     body: None,
//! }, &here)?;
//! let scene = b.build()?;
//! assert_eq!(scene.objects().len(), 1);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use super::{Background, Object, RenderSettings, Scene};
use crate::camera::Camera;
use crate::error::Error;
pub use crate::error::Location;
use crate::image_io::OutputSettings;
use crate::light::{Emitter, Falloff, Light};
use crate::material::{Material, MaterialKind, Metal, Model, TotalInternalReflection, MAX_NESTING};
use crate::math::{Color, Transform, Vec2, Vec3};
use crate::shape::{Mesh, MeshData, Shape};
use crate::texture::Texture;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

mod to_toml;

/// A material added to a builder (index into [`Scene::materials`] of the built scene).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct MaterialId(u32);

impl MaterialId {
    /// The built-in matte grey that an object without a material gets.
    pub const DEFAULT: MaterialId = MaterialId(0);

    /// Its index in [`Scene::materials`].
    pub fn index(self) -> u32 {
        self.0
    }
}

/// A texture added to a builder.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct TextureId(u32);

/// A mesh added to a builder: placed by any number of objects (instances), stored once.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct MeshId(u32);

/// An object added to a builder (index into [`Scene::objects`] of the built scene).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ObjectId(u32);

impl ObjectId {
    /// Its index in [`Scene::objects`].
    pub fn index(self) -> u32 {
        self.0
    }
}

/// A material by handle, or by name (resolved when the scene is built, so it may name a material
/// added later; an unknown name is an error at the name's location).
#[derive(Clone, Debug, PartialEq)]
pub enum MaterialRef {
    /// A material already added.
    Id(MaterialId),
    /// A material's name, and where the name was written.
    Name(String, Location),
}

impl From<MaterialId> for MaterialRef {
    fn from(id: MaterialId) -> MaterialRef {
        MaterialRef::Id(id)
    }
}

/// A texture by handle or by name (as [`MaterialRef`]).
#[derive(Clone, Debug, PartialEq)]
pub enum TextureRef {
    /// A texture already added.
    Id(TextureId),
    /// A texture's name, and where the name was written.
    Name(String, Location),
}

/// An object by handle or by name (as [`MaterialRef`]).
#[derive(Clone, Debug, PartialEq)]
pub enum ObjectRef {
    /// An object already added.
    Id(ObjectId),
    /// An object's name, and where the name was written.
    Name(String, Location),
}

/// A material parameter: one value, or a texture.
#[derive(Clone, Debug, PartialEq)]
pub enum Input {
    /// The same everywhere (a scalar parameter reads the first channel).
    Value(Color),
    /// A texture's colour at the hit's uv.
    Texture(TextureRef),
}

impl TextureSpec {
    /// The image in `file`, over the uv square as it is (repeated, bilinear).
    pub fn image(file: PathBuf) -> TextureSpec {
        TextureSpec::Image {
            file,
            bytes: None,
            mapping: crate::texture::Mapping::default(),
            alpha: false,
            encoding: ImageEncoding::ByUse,
        }
    }

    /// The image in `file` repeated `scale` times across the uv square.
    pub fn image_scaled(file: PathBuf, scale: Vec2) -> TextureSpec {
        let mut t = TextureSpec::image(file);
        if let TextureSpec::Image { mapping, .. } = &mut t {
            mapping.transform = glam::Affine2::from_scale(scale);
        }
        t
    }
}

impl Input {
    /// One scalar everywhere.
    pub fn scalar(x: f32) -> Input {
        Input::Value(Color::splat(x))
    }
}

/// How an 8-bit image's values become a texture's (EXR, HDR and PFM images are linear
/// whatever this says).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ImageEncoding {
    /// Through the sRGB curve where a colour reads it, as stored where data does (a
    /// roughness, a weight, a normal map): raydiant's and pbrt-v4's rule.
    #[default]
    ByUse,
    /// Through the sRGB curve whatever reads it (Mitsuba's `bitmap` without `raw`).
    Srgb,
    /// As stored whatever reads it, a colour too (Mitsuba's `raw`).
    Linear,
}

crate::names::named!(ImageEncoding, "image encoding" {
    ByUse = "by_use",
    Srgb = "srgb",
    Linear = "linear",
});

/// What a texture is made of.
#[derive(Clone, Debug, PartialEq)]
pub enum TextureSpec {
    /// Squares of `even` and `odd`, `scale` per uv unit ([`Texture::Checker`]).
    Checker {
        /// Colour where `floor(u s) + floor(v s)` is even.
        even: Color,
        /// Colour where it is odd.
        odd: Color,
        /// `s`: squares per uv unit.
        scale: f32,
    },
    /// An image file over the uv square: 8-bit images are sRGB (decoded to linear where the
    /// texture is a colour, read as stored where it is data: roughness, weight, a normal map);
    /// EXR and HDR are linear. Read when the scene is built, once per way it is read.
    Image {
        /// The file (for an image held in memory, the name messages give it: its extension
        /// says the format where the bytes do not).
        file: PathBuf,
        /// The encoded image, where a front end holds it in memory (an image inside a glTF
        /// buffer or data URI); `None`: read `file`.
        bytes: Option<Arc<Vec<u8>>>,
        /// Which uv, transformed how, wrapped and filtered how.
        mapping: crate::texture::Mapping,
        /// The image's alpha channel (1 where it has none), in all three channels, instead of
        /// its colour.
        alpha: bool,
        /// How an 8-bit image's values are read.
        encoding: ImageEncoding,
    },
    /// The product `a b` of two textures or colours ([`Texture::Scale`]).
    Scale {
        /// One factor.
        a: Input,
        /// The other.
        b: Input,
    },
    /// One channel of a texture, in all three ([`Texture::Channel`]).
    Channel {
        /// The texture.
        texture: TextureRef,
        /// 0 red, 1 green, 2 blue.
        channel: u8,
    },
    /// The surface's vertex colour, or its vertex alpha ([`Texture::VertexColor`]).
    VertexColor {
        /// The alpha, in all three channels, instead of the colour.
        alpha: bool,
    },
    /// 1 where the input's first channel is at least `cutoff`, else 0 ([`Texture::Threshold`]).
    Threshold {
        /// What is compared.
        input: Input,
        /// The cutoff.
        cutoff: f32,
    },
    /// `(1 - t) a + t b` with `t` from `amount` ([`Texture::Mix`]).
    Mix {
        /// At amount 0.
        a: Input,
        /// At amount 1.
        b: Input,
        /// The amount (a value, or a texture's first channel read as data).
        amount: Input,
    },
}

/// The classic coefficients of the lecture's shading model: what the Whitted integrator reads of
/// a classic, two-sided or blend material (the other models derive theirs, see
/// [`MaterialSpec`]), and the classic material's reading under the path tracer.
#[derive(Clone, Debug, PartialEq)]
pub struct Classic {
    /// `k_d`.
    pub diffuse: f32,
    /// `k_s`, the Phong highlight.
    pub specular: Color,
    /// The Phong exponent `p`.
    pub shininess: f32,
    /// `k_r`, the mirror reflection.
    pub reflect: Color,
    /// 0 (a perfect mirror) to 1: glossy reflection.
    pub reflect_roughness: f32,
    /// `k_t`, the refraction.
    pub transmit: Color,
    /// 0 (clear) to 1: translucency.
    pub transmit_roughness: f32,
    /// Index of refraction (also a dielectric's and a plastic coating's).
    pub ior: f32,
    /// What `k_t` does where refraction is impossible (also a dielectric's).
    pub tir: TotalInternalReflection,
}

impl Default for Classic {
    /// The defaults of [`Material::default`].
    fn default() -> Classic {
        let m = Material::default();
        Classic {
            diffuse: m.diffuse,
            specular: m.specular,
            shininess: m.shininess,
            reflect: m.reflect,
            reflect_roughness: m.reflect_roughness,
            transmit: m.transmit,
            transmit_roughness: m.transmit_roughness,
            ior: m.ior,
            tir: m.tir,
        }
    }
}

/// A material's scattering model, with what is the model's own.
#[derive(Clone, Debug, PartialEq)]
pub enum ModelSpec {
    /// The classic coefficients, read by both integrators.
    Classic,
    /// Lambertian, albedo `color`.
    Diffuse,
    /// A metal of this complex index; `color` tints it, `roughness` is GGX's.
    Conductor(Metal),
    /// Glass of index `classic.ior`; `color` tints what it transmits.
    Dielectric,
    /// A diffuse base of albedo `color` under a coating of index `classic.ior`.
    Plastic,
    /// A thin sheet of index `classic.ior`; `color` tints what passes straight through.
    ThinDielectric,
    /// Diffuse reflection of `color` and diffuse transmission of `transmittance`.
    DiffuseTransmission {
        /// What passes to the other side (a colour or a texture).
        transmittance: Input,
    },
    /// A metal under a clear coat of index `classic.ior` and roughness `roughness`; `color`
    /// tints the metal.
    CoatedConductor {
        /// The metal's complex index.
        metal: Metal,
        /// The metal's own roughness (a value or a texture's first channel).
        base_roughness: Input,
    },
    /// `front` on the side the geometric normal points to, `back` on the other.
    TwoSided {
        /// The front side's material.
        front: MaterialRef,
        /// The back side's material.
        back: MaterialRef,
    },
    /// `(1 - w) a + w b`, `w` in [0, 1] (a texture's first channel, or a value).
    Blend {
        /// The material at weight 0.
        a: MaterialRef,
        /// The material at weight 1.
        b: MaterialRef,
        /// The weight.
        weight: Input,
    },
    /// glTF's metallic-roughness material: base colour `color`, perceptual `roughness`, index
    /// `classic.ior`, and the rest here.
    MetallicRoughness(Box<MetalRoughSpec>),
    /// Disney's principled BSDF as Mitsuba has it: base colour `color`, `roughness`, index
    /// `classic.ior`, and the weights [`crate::material::PRINCIPLED_WEIGHTS`] names, in its
    /// order (each a value or a texture's first channel).
    Principled(Box<[Input; 9]>),
}

/// What glTF's metallic-roughness material has besides its base colour, roughness and index:
/// each a value or a texture (scalars read its first channel, as data).
#[derive(Clone, Debug, PartialEq)]
pub struct MetalRoughSpec {
    /// 0 (dielectric) to 1 (metal).
    pub metallic: Input,
    /// The weight of the dielectric's reflection, 0 to 1 (`KHR_materials_specular`).
    pub specular: Input,
    /// The colour of the dielectric's normal reflectance (`KHR_materials_specular`).
    pub specular_color: Input,
    /// The share of the dielectric that is glass, 0 to 1 (`KHR_materials_transmission`).
    pub transmission: Input,
    /// The glass bounds a volume, so refracts (`KHR_materials_volume` with a thickness);
    /// otherwise it is a thin wall.
    pub volume: bool,
    /// The clear coat's weight, 0 to 1 (`KHR_materials_clearcoat`).
    pub clearcoat: Input,
    /// The clear coat's perceptual roughness.
    pub clearcoat_roughness: Input,
}

impl Default for MetalRoughSpec {
    /// glTF's defaults: metallic 1, no extension.
    fn default() -> MetalRoughSpec {
        MetalRoughSpec {
            metallic: Input::scalar(1.0),
            specular: Input::scalar(1.0),
            specular_color: Input::scalar(1.0),
            transmission: Input::scalar(0.0),
            volume: false,
            clearcoat: Input::scalar(0.0),
            clearcoat_roughness: Input::scalar(0.0),
        }
    }
}

impl ModelSpec {
    /// The model of this name, where it has no parameters of its own (`None` for a conductor,
    /// a two-sided or a blend material).
    pub fn plain(kind: MaterialKind) -> Option<ModelSpec> {
        match kind {
            MaterialKind::Classic => Some(ModelSpec::Classic),
            MaterialKind::Diffuse => Some(ModelSpec::Diffuse),
            MaterialKind::Dielectric => Some(ModelSpec::Dielectric),
            MaterialKind::Plastic => Some(ModelSpec::Plastic),
            MaterialKind::ThinDielectric => Some(ModelSpec::ThinDielectric),
            MaterialKind::Conductor
            | MaterialKind::TwoSided
            | MaterialKind::Blend
            | MaterialKind::DiffuseTransmission
            | MaterialKind::CoatedConductor
            | MaterialKind::MetallicRoughness
            | MaterialKind::Principled => None,
        }
    }

    /// The model's name.
    pub fn kind(&self) -> MaterialKind {
        match self {
            ModelSpec::Classic => MaterialKind::Classic,
            ModelSpec::Diffuse => MaterialKind::Diffuse,
            ModelSpec::Conductor(_) => MaterialKind::Conductor,
            ModelSpec::Dielectric => MaterialKind::Dielectric,
            ModelSpec::Plastic => MaterialKind::Plastic,
            ModelSpec::ThinDielectric => MaterialKind::ThinDielectric,
            ModelSpec::DiffuseTransmission { .. } => MaterialKind::DiffuseTransmission,
            ModelSpec::CoatedConductor { .. } => MaterialKind::CoatedConductor,
            ModelSpec::TwoSided { .. } => MaterialKind::TwoSided,
            ModelSpec::Blend { .. } => MaterialKind::Blend,
            ModelSpec::MetallicRoughness(_) => MaterialKind::MetallicRoughness,
            ModelSpec::Principled(_) => MaterialKind::Principled,
        }
    }
}

/// A material as a front end describes it. What each model reads: every model its `emission`,
/// `normal_map`, `ambient` (the Whitted integrator's `C_ambient`) and `transmit_shadows`; a
/// classic material `color` and the `classic` coefficients; a diffuse one `color`; a conductor
/// `color` and `roughness`; a dielectric `color`, `roughness`, `classic.ior` and `classic.tir`; a
/// plastic `color`, `roughness` and `classic.ior`; two-sided and blend materials their
/// references and the `classic` coefficients the Whitted integrator shows of them. For the
/// Whitted integrator a conductor is a mirror of its normal-incidence colour, a dielectric a
/// clear refractor with its normal-incidence reflection, a plastic a diffuse surface with that
/// reflection. A parameter the model does not read ([`MaterialKind::reads`]) must keep its
/// default: given a value, it is an error (pbrt-v4's rule: nothing is silently ignored).
#[derive(Clone, Debug, PartialEq)]
pub struct MaterialSpec {
    /// The model.
    pub model: ModelSpec,
    /// Surface colour (albedo; a conductor's or dielectric's tint). `None`: grey 0.8, or white
    /// for a conductor's and a dielectric's tint under the path tracer.
    pub color: Option<Input>,
    /// Microfacet roughness, 0 (smooth) to 1 (GGX `alpha = r^2`); a texture's first channel.
    pub roughness: Input,
    /// A conductor's roughness across `u` (along `dp/dv`), `roughness` then being the one
    /// along `u`: an anisotropic metal. `None`: isotropic.
    pub roughness_v: Option<Input>,
    /// The microfacet distribution of a rough conductor, dielectric or plastic.
    pub distribution: crate::material::microfacet::Distribution,
    /// A plastic's inter-reflections divide by `1 - rho F_dr` (true) or `1 - F_dr` (false,
    /// Mitsuba's default).
    pub nonlinear: bool,
    /// A tangent-space normal map.
    pub normal_map: Option<TextureRef>,
    /// What the normal map's x and y are scaled by (glTF's `normalTexture.scale`; 1: as
    /// stored).
    pub normal_scale: f32,
    /// Light passes only on the same side of the bent and the unbent normal
    /// ([`Material::normal_map_mitsuba`](crate::material::Material::normal_map_mitsuba)).
    pub normal_map_mitsuba: bool,
    /// With `normal_map_mitsuba`: a bent normal facing away from the viewer is mirrored.
    pub normal_map_flip: bool,
    /// With `normal_map_mitsuba`: the shadowing term dims the light.
    pub normal_map_shadowing: bool,
    /// A bump map's heights (their luminance).
    pub bump_map: Option<TextureRef>,
    /// What the bump map's heights are multiplied by.
    pub bump_scale: f32,
    /// What a dielectric's, thin dielectric's or plastic's specular reflection is multiplied
    /// by (a colour or a texture). `None`: 1.
    pub specular_tint: Option<Input>,
    /// Emitted radiance.
    pub emission: Color,
    /// What `emission` is multiplied by over the surface (an emissive texture, as colour).
    pub emission_texture: Option<TextureRef>,
    /// Light absorbed per unit length inside a closed surface of this material (Beer's law;
    /// the path tracer's). `None`: none.
    pub absorption: Option<Color>,
    /// `k_a`.
    pub ambient: f32,
    /// Shadow feelers pass through, filtered by `classic.transmit`.
    pub transmit_shadows: bool,
    /// The classic coefficients.
    pub classic: Classic,
}

impl MaterialSpec {
    /// A material of `model` with every other parameter at its default.
    pub fn new(model: ModelSpec) -> MaterialSpec {
        let m = Material::default();
        MaterialSpec {
            model,
            color: None,
            roughness: Input::scalar(0.0),
            roughness_v: None,
            distribution: Default::default(),
            nonlinear: true,
            normal_map: None,
            normal_scale: 1.0,
            normal_map_mitsuba: false,
            normal_map_flip: true,
            normal_map_shadowing: true,
            bump_map: None,
            bump_scale: 1.0,
            specular_tint: None,
            emission: m.emission,
            emission_texture: None,
            absorption: None,
            ambient: m.ambient,
            transmit_shadows: m.transmit_shadows,
            classic: Classic::default(),
        }
    }

    /// The parameters given a value other than their default, by the names of
    /// [`MaterialKind::reads`].
    fn given(&self) -> Vec<&'static str> {
        let (c, d) = (&self.classic, Classic::default());
        [
            ("color", self.color.is_some()),
            ("roughness", self.roughness != Input::scalar(0.0)),
            ("roughness_v", self.roughness_v.is_some()),
            ("distribution", self.distribution != Default::default()),
            ("nonlinear", !self.nonlinear),
            ("specular_tint", self.specular_tint.is_some()),
            ("diffuse", c.diffuse != d.diffuse),
            ("specular", c.specular != d.specular),
            ("shininess", c.shininess != d.shininess),
            ("reflect", c.reflect != d.reflect),
            (
                "reflect_roughness",
                c.reflect_roughness != d.reflect_roughness,
            ),
            ("transmit", c.transmit != d.transmit),
            (
                "transmit_roughness",
                c.transmit_roughness != d.transmit_roughness,
            ),
            ("ior", c.ior != d.ior),
            ("total_internal_reflection", c.tir != d.tir),
        ]
        .into_iter()
        .filter_map(|(name, given)| given.then_some(name))
        .collect()
    }

    /// The materials it refers to.
    fn references(&self) -> Vec<&MaterialRef> {
        match &self.model {
            ModelSpec::TwoSided { front, back } => vec![front, back],
            ModelSpec::Blend { a, b, .. } => vec![a, b],
            _ => Vec::new(),
        }
    }
}

/// What an object is.
#[derive(Clone, Debug, PartialEq)]
pub enum Geometry {
    /// A shape of its own.
    Shape(Shape),
    /// A mesh added to the builder, shared with every other object that places it.
    Mesh(MeshId),
    /// Other objects combined by union, intersection or difference. The children become part
    /// of this object (they are not rendered on their own); each keeps its transform (child to
    /// this object's coordinates) and material (or takes this object's where it has none).
    Csg(crate::shape::CsgOp, Vec<ObjectRef>),
}

/// An object: geometry, material, placement, name.
#[derive(Clone, Debug, PartialEq)]
pub struct ObjectSpec {
    /// What it is, in its own coordinates.
    pub geometry: Geometry,
    /// Its material; `None`: a mesh's own materials (by slot), else the default.
    pub material: Option<MaterialRef>,
    /// Object to world; `None`: the identity.
    pub transform: Option<Transform>,
    /// Object to world when the shutter closes, for a moving object.
    pub transform_end: Option<Transform>,
    /// A name that lights (`body`, area lights) refer to, and where it was written.
    pub name: Option<(String, Location)>,
    /// A cut-out: 1 (or `None`) solid, 0 a hole, between a share of rays (a value or a
    /// texture's first channel).
    pub alpha: Option<Input>,
}

impl ObjectSpec {
    /// A shape in world coordinates with the default material.
    pub fn new(shape: Shape) -> ObjectSpec {
        ObjectSpec {
            geometry: Geometry::Shape(shape),
            material: None,
            transform: None,
            transform_end: None,
            name: None,
            alpha: None,
        }
    }

    /// A placement of a mesh added to the builder.
    pub fn mesh(mesh: MeshId) -> ObjectSpec {
        ObjectSpec {
            geometry: Geometry::Mesh(mesh),
            material: None,
            transform: None,
            transform_end: None,
            name: None,
            alpha: None,
        }
    }

    /// A CSG node over objects added to the builder (before or after it).
    pub fn csg(op: crate::shape::CsgOp, children: Vec<ObjectRef>) -> ObjectSpec {
        ObjectSpec {
            geometry: Geometry::Csg(op, children),
            ..ObjectSpec::mesh(MeshId(0))
        }
    }

    /// With material `m`.
    pub fn with_material(mut self, m: impl Into<MaterialRef>) -> ObjectSpec {
        self.material = Some(m.into());
        self
    }

    /// Moved by `t` (object to world).
    pub fn with_transform(mut self, t: Transform) -> ObjectSpec {
        self.transform = Some(t);
        self
    }
}

/// A light.
#[derive(Clone, Debug, PartialEq)]
pub enum LightSpec {
    /// Intensity from one point.
    Point {
        /// Where the light is.
        position: Vec3,
        /// Intensity.
        intensity: Color,
        /// How it falls with distance.
        falloff: Falloff,
        /// The object that is the light's visible body (a feeler that first hits it reaches the
        /// light).
        body: Option<ObjectRef>,
    },
    /// Light from infinitely far along one direction (the sun).
    Directional {
        /// The direction the light travels.
        direction: Vec3,
        /// Radiance along it.
        radiance: Color,
    },
    /// A point light limited to a cone with a soft edge.
    Spot {
        /// Where the light is.
        position: Vec3,
        /// A point on the cone's axis.
        look_at: Vec3,
        /// Intensity on the axis.
        intensity: Color,
        /// How it falls with distance.
        falloff: Falloff,
        /// Half-angle of the cone, degrees, below 180.
        angle: f32,
        /// Degrees inside `angle` over which the light fades in, at most `angle`.
        soft_edge: f32,
        /// How it fades there.
        edge: crate::light::SpotEdge,
        /// A picture it casts through its cone (a gobo), spanning `tan(angle)` either side of
        /// the axis at unit distance.
        pattern: Option<PatternSpec>,
    },
    /// A projector: a point light casting a slide, the picture `texture` whose width spans
    /// `fov` degrees, its height by the image's proportions (a square for a texture that is
    /// not an image). The irradiance on the picture's plane, one unit along the axis and
    /// facing the light, is `intensity` times the texture.
    Projector {
        /// Where the light is.
        position: Vec3,
        /// A point on its axis.
        look_at: Vec3,
        /// The irradiance the texture is multiplied by.
        intensity: Color,
        /// The angle across the picture's width (its `u`), degrees, below 180.
        fov: f32,
        /// The picture and its orientation.
        pattern: PatternSpec,
    },
    /// An object whose material glows, sampled as a light.
    Area {
        /// The object.
        object: ObjectRef,
        /// Shadow feelers per side from each shaded point (Whitted), 1 to
        /// [`crate::light::MAX_AREA_SAMPLES`].
        samples: u32,
        /// Whether it glows on both sides (else on the side its geometric normal points to).
        two_sided: bool,
    },
}

/// A picture a light casts, and which way it lies: `u_axis` and `v_axis` are the directions
/// in which the texture's `u` and `v` grow across it (made perpendicular to the light's axis
/// and `u_axis` to `v_axis`; mirrored pictures are allowed). For a picture upright as its
/// image file shows it, `v_axis` is up and `u_axis` is the light's axis crossed with up.
#[derive(Clone, Debug, PartialEq)]
pub struct PatternSpec {
    /// The picture.
    pub texture: TextureRef,
    /// The direction of growing `u`.
    pub u_axis: Vec3,
    /// The direction of growing `v`.
    pub v_axis: Vec3,
}

impl LightSpec {
    /// Where raydiant's scene format lists a light of this kind: point, directional, spot,
    /// projector, area (the order its front end reads them in, and so the order a written
    /// scene keeps).
    pub fn format_order(&self) -> usize {
        match self {
            LightSpec::Point { .. } => 0,
            LightSpec::Directional { .. } => 1,
            LightSpec::Spot { .. } => 2,
            LightSpec::Projector { .. } => 3,
            LightSpec::Area { .. } => 4,
        }
    }
}

/// A scene under construction (see the module's documentation).
#[derive(Clone, Debug)]
pub struct SceneBuilder {
    /// The camera (required).
    pub camera: Option<Camera>,
    /// Resolution, samples, depth, sampler, filter, integrator.
    pub settings: RenderSettings,
    /// How the image is written.
    pub output: OutputSettings,
    /// What rays that hit nothing see.
    pub background: Background,
    /// `I_ambient` of the lecture's `C_ambient`.
    pub ambient_light: Color,
    /// Where the scene as a whole comes from (for errors about it as a whole).
    source: Location,
    materials: Vec<(MaterialEntry, Location)>,
    material_names: HashMap<String, MaterialId>,
    textures: Vec<(TextureSpec, Location)>,
    texture_names: HashMap<String, TextureId>,
    meshes: Vec<(Arc<Mesh>, Vec<MaterialId>)>,
    /// Each mesh's data as it was given, where kept ([`SceneBuilder::keep_mesh_data`]).
    mesh_data: Vec<Option<Arc<MeshData>>>,
    keep_mesh_data: bool,
    /// Mesh files loaded, by (canonical path, smooth).
    mesh_files: HashMap<(PathBuf, bool), MeshId>,
    objects: Vec<(ObjectSpec, Location)>,
    object_names: HashMap<String, ObjectId>,
    /// Once built: the scene's index of each object given (none for a CSG node's child).
    scene_index: Vec<Option<u32>>,
    lights: Vec<(LightSpec, Location)>,
    warnings: Vec<String>,
    inputs: Vec<PathBuf>,
}

#[derive(Clone, Debug)]
enum MaterialEntry {
    Spec(MaterialSpec),
    Built(Material),
}

impl SceneBuilder {
    /// An empty scene from `source` (the scene file, or [`Location::in_code`]).
    pub fn new(source: Location) -> SceneBuilder {
        SceneBuilder {
            camera: None,
            settings: RenderSettings::default(),
            output: OutputSettings::default(),
            background: Background::Color(Color::ZERO),
            ambient_light: Color::ZERO,
            source,
            materials: vec![(
                MaterialEntry::Built(Material::default()),
                Location::in_code(),
            )],
            material_names: HashMap::new(),
            textures: Vec::new(),
            texture_names: HashMap::new(),
            meshes: Vec::new(),
            mesh_data: Vec::new(),
            keep_mesh_data: false,
            mesh_files: HashMap::new(),
            objects: Vec::new(),
            object_names: HashMap::new(),
            scene_index: Vec::new(),
            lights: Vec::new(),
            warnings: Vec::new(),
            inputs: Vec::new(),
        }
    }

    /// Keeps each mesh's data as it was given, beside the mesh built from it, so that
    /// [`SceneBuilder::write_toml`] can write it out (it costs the data's memory again).
    pub fn keep_mesh_data(&mut self) {
        self.keep_mesh_data = true;
    }

    /// Notes a file the scene was read from (an output must not replace it).
    pub fn input(&mut self, path: &Path) {
        self.inputs.push(path.to_path_buf());
    }

    /// Notes something worth telling the user that does not stop the scene from loading.
    pub fn warn(&mut self, warning: String) {
        self.warnings.push(warning);
    }

    /// Adds a texture, named (for [`TextureRef::Name`]) or not.
    pub fn texture(
        &mut self,
        name: Option<&str>,
        spec: TextureSpec,
        at: &Location,
    ) -> Result<TextureId, Error> {
        let id = TextureId(self.textures.len() as u32);
        new_name(&mut self.texture_names, name, id, "textures", at)?;
        self.textures.push((spec, at.clone()));
        Ok(id)
    }

    /// Adds a material, named (for [`MaterialRef::Name`]) or not. Its references and textures are
    /// resolved when the scene is built.
    pub fn material(
        &mut self,
        name: Option<&str>,
        spec: MaterialSpec,
        at: &Location,
    ) -> Result<MaterialId, Error> {
        let kind = spec.model.kind();
        if let Some(p) = spec.given().into_iter().find(|p| !kind.reads().contains(p)) {
            return Err(at.error(format!(
                "material{}: {p} is not read by a {:?} material (it reads {})",
                name.map_or(String::new(), |n| format!(" {n:?}")),
                kind.name(),
                kind.reads().join(", ")
            )));
        }
        if let ModelSpec::Blend {
            weight: Input::Value(w),
            ..
        } = &spec.model
        {
            check_blend_weight(w.x).map_err(|m| at.error(m))?;
        }
        for r in spec.references() {
            self.check_material_id(r, at)?;
        }
        self.add_material(name, MaterialEntry::Spec(spec), at)
    }

    /// Adds a finished material (an importer's, or a program's written field by field). It may not
    /// refer to other materials: a two-sided or blend material is a [`MaterialSpec`].
    pub fn finished_material(&mut self, m: Material, at: &Location) -> Result<MaterialId, Error> {
        if matches!(m.model, Model::TwoSided { .. } | Model::Blend { .. }) {
            return Err(at.error(
                "a finished material cannot refer to other materials: give a MaterialSpec",
            ));
        }
        self.add_material(None, MaterialEntry::Built(m), at)
    }

    /// A handle must be one of this builder's.
    fn check_material_id(&self, r: &MaterialRef, at: &Location) -> Result<(), Error> {
        match r {
            MaterialRef::Id(id) if id.0 as usize >= self.materials.len() => {
                Err(at.error(format!("no material {}", id.0)))
            }
            _ => Ok(()),
        }
    }

    fn add_material(
        &mut self,
        name: Option<&str>,
        m: MaterialEntry,
        at: &Location,
    ) -> Result<MaterialId, Error> {
        let id = MaterialId(self.materials.len() as u32);
        new_name(&mut self.material_names, name, id, "materials", at)?;
        self.materials.push((m, at.clone()));
        Ok(id)
    }

    /// Loads an `.obj` or `.ply` mesh file, once: a file placed again (with the same `smooth`) is
    /// the same mesh. `smooth = false` drops the file's vertex normals. An OBJ's MTL materials
    /// become the mesh's materials, by slot.
    pub fn load_mesh(&mut self, path: &Path, smooth: bool, at: &Location) -> Result<MeshId, Error> {
        let key = (
            std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf()),
            smooth,
        );
        if let Some(&id) = self.mesh_files.get(&key) {
            return Ok(id);
        }
        self.input(path);
        let file = super::import::load_mesh(path).map_err(|e| at.error(format!("mesh: {e}")))?;
        self.inputs.extend(file.files.iter().cloned());
        let mut data = file.data;
        if !smooth {
            data.normals.clear();
        }
        let kept = self.keep_mesh_data.then(|| Arc::new(data.clone()));
        let mesh = Mesh::new(data);
        if mesh.triangle_count() == 0 {
            return Err(at.error(format!("mesh {}: has no triangles", path.display())));
        }
        if mesh.degenerate > 0 {
            self.warn(format!(
                "{}: skipped {} degenerate triangles",
                path.display(),
                mesh.degenerate
            ));
        }
        let mut slots = Vec::new();
        for (_, m) in file.materials {
            slots.push(self.finished_material(m, at)?);
        }
        if !slots.is_empty() {
            slots.push(MaterialId::DEFAULT); // triangles with no material
        }
        let id = self.add_mesh(Arc::new(mesh), slots, kept);
        self.mesh_files.insert(key, id);
        Ok(id)
    }

    /// Adds a mesh made in memory; `slots` are the materials of its material slots (empty: the
    /// object's material everywhere).
    pub fn mesh(
        &mut self,
        data: MeshData,
        slots: Vec<MaterialId>,
        at: &Location,
    ) -> Result<MeshId, Error> {
        let kept = self.keep_mesh_data.then(|| Arc::new(data.clone()));
        let mesh = Mesh::new(data);
        if mesh.triangle_count() == 0 {
            return Err(at.error("mesh: has no triangles"));
        }
        if let Some(bad) = slots.iter().find(|m| m.0 as usize >= self.materials.len()) {
            return Err(at.error(format!("mesh: no material {}", bad.0)));
        }
        Ok(self.add_mesh(Arc::new(mesh), slots, kept))
    }

    fn add_mesh(
        &mut self,
        mesh: Arc<Mesh>,
        slots: Vec<MaterialId>,
        data: Option<Arc<MeshData>>,
    ) -> MeshId {
        self.meshes.push((mesh, slots));
        self.mesh_data.push(data);
        MeshId(self.meshes.len() as u32 - 1)
    }

    /// Adds an object; its shape must be one that can be rendered ([`Shape::check`]) and its
    /// name, if any, new.
    pub fn object(&mut self, spec: ObjectSpec, at: &Location) -> Result<ObjectId, Error> {
        match &spec.geometry {
            Geometry::Shape(s) => s
                .check()
                .map_err(|m| at.error(format!("{}: {m}", s.kind())))?,
            Geometry::Mesh(m) if m.0 as usize >= self.meshes.len() => {
                return Err(at.error(format!("no mesh {}", m.0)))
            }
            Geometry::Mesh(_) => {}
            Geometry::Csg(op, kids) if kids.len() < 2 => {
                return Err(at.error(format!(
                    "csg: a {} of {} child: a CSG node combines at least two",
                    op.name(),
                    kids.len()
                )))
            }
            Geometry::Csg(_, kids) => {
                for k in kids {
                    if let ObjectRef::Id(id) = k {
                        if id.0 as usize >= self.objects.len() {
                            return Err(at.error(format!("no object {}", id.0)));
                        }
                    }
                }
            }
        }
        if let Some(r) = &spec.material {
            self.check_material_id(r, at)?;
        }
        let id = ObjectId(self.objects.len() as u32);
        if let Some((n, name_at)) = &spec.name {
            new_name(&mut self.object_names, Some(n), id, "objects", name_at)?;
        }
        self.objects.push((spec, at.clone()));
        Ok(id)
    }

    /// Adds a light.
    pub fn light(&mut self, spec: LightSpec, at: &Location) -> Result<(), Error> {
        match &spec {
            LightSpec::Spot {
                position,
                look_at,
                angle,
                soft_edge,
                ..
            } => {
                if (*look_at - *position).normalize_or_zero() == Vec3::ZERO {
                    return Err(at.error("spot light: look_at is the light's position"));
                }
                if !(*angle < 180.0 && *soft_edge <= *angle) {
                    return Err(at.error(format!(
                        "spot light: angle {angle} must be below 180 and soft_edge {soft_edge} no larger than it"
                    )));
                }
            }
            LightSpec::Projector {
                position,
                look_at,
                fov,
                ..
            } => {
                if (*look_at - *position).normalize_or_zero() == Vec3::ZERO {
                    return Err(at.error("projector: look_at is the light's position"));
                }
                if !(*fov > 0.0 && *fov < 180.0) {
                    return Err(at.error(format!(
                        "projector: fov {fov} must be above 0 and below 180 degrees"
                    )));
                }
            }
            LightSpec::Directional { direction, .. } => {
                if direction.normalize_or_zero() == Vec3::ZERO {
                    return Err(at.error("directional light: the direction is zero"));
                }
            }
            LightSpec::Area { samples, .. } => {
                let max = crate::light::MAX_AREA_SAMPLES;
                if !(1..=max).contains(samples) {
                    return Err(at.error(format!(
                        "area light: samples must be 1 to {max}, found {samples}"
                    )));
                }
            }
            LightSpec::Point { .. } => {}
        }
        if let LightSpec::Point {
            body: Some(ObjectRef::Id(id)),
            ..
        }
        | LightSpec::Area {
            object: ObjectRef::Id(id),
            ..
        } = &spec
        {
            if id.0 as usize >= self.objects.len() {
                return Err(at.error(format!("no object {}", id.0)));
            }
        }
        self.lights.push((spec, at.clone()));
        Ok(())
    }

    /// Sets an environment image (`.exr` or `.hdr`) as the background and a light, scaled,
    /// turned and read as `options` say.
    pub fn environment(
        &mut self,
        path: &Path,
        options: &crate::light::EnvOptions,
        at: &Location,
    ) -> Result<(), Error> {
        let eight_bit = matches!(
            crate::image_io::extension(path).as_deref(),
            Some("png" | "jpg" | "jpeg" | "tga")
        );
        let img = if eight_bit {
            // an 8-bit sky: its sRGB values decoded to linear, as a colour texture's
            self.read_image(path, None, true, false)
        } else {
            self.linear_image(path)
        }
        .map_err(|e| at.error(format!("environment: {e}")))?;
        self.background =
            Background::Environment(Arc::new(crate::light::Environment::build(img, options)));
        Ok(())
    }

    /// A linear image the scene reads, made fit to light it: negative values clamped to zero
    /// with a warning, NaN or infinity an error.
    fn linear_image(&mut self, path: &Path) -> Result<crate::image_io::Image, Error> {
        self.input(path);
        let mut img = crate::image_io::read_linear_image(path)?;
        if let Some(w) = crate::image_io::clamp_radiance(&mut img, path)? {
            self.warn(w);
        }
        Ok(img)
    }

    /// The scene, ready to render: every name resolved, every material built, the BVH and the
    /// light sampler made.
    pub fn build(mut self) -> Result<Scene, Error> {
        let camera = self
            .camera
            .take()
            .ok_or_else(|| self.source.error("the scene has no camera"))?;
        let resolved = self.resolve_materials()?;
        let mut cx = Textures::default();
        let mut materials = Vec::with_capacity(self.materials.len());
        let entries = std::mem::take(&mut self.materials);
        for (k, (m, _)) in entries.into_iter().enumerate() {
            materials.push(match m {
                MaterialEntry::Built(m) => m,
                MaterialEntry::Spec(spec) => {
                    let refs = &resolved[k];
                    self.build_material(spec, refs, &mut cx)?
                }
            });
        }
        let mut scene = Scene::new(camera);
        scene.settings = self.settings.clone();
        scene.output = self.output.clone();
        scene.background = self.background.clone();
        scene.ambient_light = self.ambient_light;
        scene.materials = materials;
        let objects = std::mem::take(&mut self.objects);
        let csg = self.resolve_csg(&objects)?;
        // the scene's index of each object the builder was given (children of CSG nodes have
        // none: they are part of their node)
        let mut index = vec![None; objects.len()];
        for (k, (spec, at)) in objects.iter().enumerate() {
            if csg.parent[k].is_some() {
                continue;
            }
            let material = match &spec.material {
                None => MaterialId::DEFAULT,
                Some(r) => self.material_of(r)?,
            };
            let (shape, slots) = match &spec.geometry {
                Geometry::Shape(s) => (s.clone(), Vec::new()),
                Geometry::Mesh(m) => {
                    let (mesh, slots) = &self.meshes[m.0 as usize];
                    let slots = if spec.material.is_none() {
                        slots.iter().map(|s| s.0).collect()
                    } else {
                        Vec::new()
                    };
                    (Shape::Mesh(mesh.clone()), slots)
                }
                Geometry::Csg(..) => {
                    let mut tree = csg.trees[k].clone().expect("every CSG node is resolved");
                    for l in &mut tree.0 {
                        if l.material == u32::MAX {
                            l.material = material.0;
                        }
                    }
                    let tree = crate::shape::Csg::new(tree.0, tree.1)
                        .map_err(|m| at.error(format!("csg: {m}")))?;
                    (Shape::Csg(Arc::new(tree)), Vec::new())
                }
            };
            // a bump map follows dp/du and dp/dv, which only these shapes know exactly
            let bumped = std::iter::once(material.0)
                .chain(slots.iter().copied())
                .any(|m| scene.materials[m as usize].bump_map.is_some());
            if bumped && !matches!(shape, Shape::Quad(_) | Shape::Triangle(_) | Shape::Mesh(_)) {
                return Err(at.error(
                    "a bump map needs the surface's dp/dv, which raydiant has exactly for quads, triangles and meshes only yet; put it on one of those",
                ));
            }
            let alpha = match &spec.alpha {
                None => None,
                Some(Input::Value(a)) if a.x >= 1.0 => None,
                Some(i) => Some(self.input_of(i, true, &mut cx)?),
            };
            index[k] = Some(scene.objects.len() as u32);
            scene.objects.push(Object {
                shape,
                transform: spec.transform,
                transform_end: spec.transform_end,
                material: material.0,
                slot_materials: slots,
                name: spec.name.clone().map(|(n, _)| n),
                alpha,
            });
        }
        self.scene_index = index;
        for (spec, at) in std::mem::take(&mut self.lights) {
            let light = match spec {
                LightSpec::Point {
                    position,
                    intensity,
                    falloff,
                    body,
                } => Light::Point {
                    position,
                    intensity,
                    falloff,
                    body: match &body {
                        None => None,
                        Some(b) => Some(self.object_of(b, "point light: body")?.0),
                    },
                },
                LightSpec::Directional {
                    direction,
                    radiance,
                } => Light::Directional {
                    to_light: -direction.normalize(),
                    radiance,
                },
                LightSpec::Spot {
                    position,
                    look_at,
                    intensity,
                    falloff,
                    angle,
                    soft_edge,
                    edge,
                    pattern,
                } => {
                    let axis = (look_at - position).normalize();
                    let pattern = match pattern {
                        Some(p) => {
                            let t = angle.to_radians().tan().abs();
                            Some(self.pattern(&p, axis, Vec2::splat(t), false, &at, &mut cx)?)
                        }
                        None => None,
                    };
                    Light::Spot {
                        position,
                        axis,
                        intensity,
                        falloff,
                        cos_outer: angle.to_radians().cos(),
                        cos_inner: (angle - soft_edge).to_radians().cos(),
                        edge,
                        pattern,
                    }
                }
                LightSpec::Projector {
                    position,
                    look_at,
                    intensity,
                    fov,
                    pattern,
                } => {
                    let axis = (look_at - position).normalize();
                    let tan_u = (0.5 * fov).to_radians().tan();
                    let p =
                        self.pattern(&pattern, axis, Vec2::new(tan_u, 0.0), true, &at, &mut cx)?;
                    let cos = p.cos_corner();
                    Light::Spot {
                        position,
                        axis,
                        intensity,
                        falloff: Falloff::InverseSquare,
                        cos_outer: cos,
                        cos_inner: cos,
                        edge: crate::light::SpotEdge::Smooth,
                        pattern: Some(p),
                    }
                }
                LightSpec::Area {
                    object,
                    samples,
                    two_sided,
                } => {
                    let id = self.object_of(&object, "area light: object")?;
                    let at = match &object {
                        ObjectRef::Name(_, a) => a.clone(),
                        ObjectRef::Id(_) => at,
                    };
                    let obj = &scene.objects[id.0 as usize];
                    let what = obj.name.clone().unwrap_or_else(|| format!("#{}", id.0));
                    let radiance = scene.materials[obj.material as usize].emission;
                    if radiance == Color::ZERO {
                        return Err(at.error(format!(
                            "area light: object {what:?} has a material with no emission"
                        )));
                    }
                    if scene.materials[obj.material as usize]
                        .emission_texture
                        .is_some()
                    {
                        return Err(at.error(format!(
                            "area light: object {what:?} glows through a texture, which an area \
                             light's sampling cannot follow (it still glows where rays hit it)"
                        )));
                    }
                    let emitter = emitter_of(obj)
                        .map_err(|m| at.error(format!("area light: {what:?} {m}")))?;
                    Light::Area {
                        object: id.0,
                        emitter,
                        radiance,
                        samples,
                        two_sided,
                    }
                }
            };
            scene.lights.push(light);
        }
        scene.commit();
        scene.warnings = self.warnings;
        scene.inputs = self.inputs;
        Ok(scene)
    }

    fn material_of(&self, r: &MaterialRef) -> Result<MaterialId, Error> {
        match r {
            // (a handle is checked when it is given)
            MaterialRef::Id(id) => Ok(*id),
            MaterialRef::Name(n, at) => self.material_names.get(n).copied().ok_or_else(|| {
                at.error(format!(
                    "unknown material {n:?}{}",
                    known(self.material_names.keys())
                ))
            }),
        }
    }

    /// The object a reference names, among those the builder was given.
    fn given_object(&self, r: &ObjectRef, what: &str) -> Result<ObjectId, Error> {
        match r {
            ObjectRef::Id(id) => Ok(*id),
            ObjectRef::Name(n, at) => self.object_names.get(n).copied().ok_or_else(|| {
                at.error(format!(
                    "{what} {n:?} names no object{}",
                    known(self.object_names.keys())
                ))
            }),
        }
    }

    /// The scene's object for a reference (once the objects are built): an error for a child
    /// of a CSG node, which is part of its node.
    fn object_of(&self, r: &ObjectRef, what: &str) -> Result<ObjectId, Error> {
        let id = self.given_object(r, what)?;
        match self.scene_index.get(id.0 as usize).copied().flatten() {
            Some(i) => Ok(ObjectId(i)),
            None => {
                let (at, name) = match r {
                    ObjectRef::Name(n, at) => (at.clone(), format!("{n:?}")),
                    ObjectRef::Id(_) => (self.source.clone(), format!("#{}", id.0)),
                };
                Err(at.error(format!(
                    "{what} {name} is part of a CSG node: name the node instead"
                )))
            }
        }
    }

    /// Every CSG node's tree, its children's leaves gathered depth first (a child that is
    /// itself a node brings its own leaves, their transforms composed with its own), and the
    /// node each child belongs to. A child named by two nodes, a node that contains itself,
    /// a moving or cut-out child, or an open surface is an error at the node.
    fn resolve_csg(&self, objects: &[(ObjectSpec, Location)]) -> Result<CsgTrees, Error> {
        use crate::shape::{CsgLeaf, CsgNode};
        let mut out = CsgTrees {
            trees: vec![None; objects.len()],
            parent: vec![None; objects.len()],
        };
        // the node's own name, for messages
        let what = |k: usize| match &objects[k].0.name {
            Some((n, _)) => format!("{n:?}"),
            None => format!("#{k}"),
        };
        #[allow(clippy::too_many_arguments)]
        fn build(
            b: &SceneBuilder,
            objects: &[(ObjectSpec, Location)],
            k: usize,
            out: &mut CsgTrees,
            making: &mut Vec<usize>,
            what: &dyn Fn(usize) -> String,
        ) -> Result<(), Error> {
            if out.trees[k].is_some() {
                return Ok(());
            }
            // a node by its name, for messages (the place says which unnamed one)
            let node = |k: usize| match &objects[k].0.name {
                Some((n, _)) => format!(" {n:?}"),
                None => String::new(),
            };
            let (spec, at) = &objects[k];
            let Geometry::Csg(op, kids) = &spec.geometry else {
                return Ok(());
            };
            if making.contains(&k) {
                return Err(at.error(format!("csg{}: contains itself", node(k))));
            }
            making.push(k);
            let node_material = match &spec.material {
                Some(r) => Some(b.material_of(r)?),
                None => None,
            };
            let mut leaves: Vec<CsgLeaf> = Vec::new();
            let mut nodes = Vec::new();
            for r in kids {
                let c = b.given_object(r, "csg: child")?.0 as usize;
                let at_ref = match r {
                    ObjectRef::Name(_, a) => a.clone(),
                    ObjectRef::Id(_) => at.clone(),
                };
                if c == k {
                    return Err(at_ref.error(format!("csg{}: contains itself", node(k))));
                }
                if let Some(p) = out.parent[c] {
                    if p != k as u32 {
                        return Err(at_ref.error(format!(
                            "csg{}: child {} is already part of csg{}",
                            node(k),
                            what(c),
                            node(p as usize)
                        )));
                    }
                }
                out.parent[c] = Some(k as u32);
                let (child, _) = &objects[c];
                if child.transform_end.is_some() {
                    return Err(at_ref.error(format!(
                        "csg{}: child {} moves: move the whole node (its transform_end)",
                        node(k),
                        what(c)
                    )));
                }
                if child.alpha.is_some() {
                    return Err(at_ref.error(format!(
                        "csg{}: child {} has a cut-out (alpha): a solid with holes has no inside",
                        node(k),
                        what(c)
                    )));
                }
                // a child without a material takes the nearest node's that has one (or, at the
                // root, the default: see `build`)
                let material = match &child.material {
                    Some(r) => b.material_of(r)?,
                    None => node_material.unwrap_or(UNSET),
                };
                let shape = match &child.geometry {
                    Geometry::Shape(s) => Some(s.clone()),
                    Geometry::Mesh(m) => Some(Shape::Mesh(b.meshes[m.0 as usize].0.clone())),
                    Geometry::Csg(..) => None,
                };
                match shape {
                    Some(shape) => {
                        if let Some(why) = crate::shape::open_surface(&shape) {
                            return Err(at_ref.error(format!(
                                "csg{}: child {} is {why}",
                                node(k),
                                what(c)
                            )));
                        }
                        nodes.push(CsgNode::Leaf(leaves.len() as u32));
                        leaves.push(CsgLeaf {
                            shape,
                            transform: child.transform,
                            material: material.0,
                        });
                    }
                    None => {
                        build(b, objects, c, out, making, what)?;
                        let (sub_leaves, sub_root) = out.trees[c].clone().expect("built");
                        let offset = leaves.len() as u32;
                        for mut l in sub_leaves {
                            l.transform = match (child.transform, l.transform) {
                                (None, t) => t,
                                (Some(p), None) => Some(p),
                                (Some(p), Some(q)) => Transform::new(p.m * q.m),
                            };
                            if l.material == UNSET.0 {
                                l.material = material.0;
                            }
                            leaves.push(l);
                        }
                        nodes.push(shift_leaves(sub_root, offset));
                    }
                }
            }
            making.pop();
            out.trees[k] = Some((leaves, CsgNode::Op(*op, nodes)));
            Ok(())
        }
        const UNSET: MaterialId = MaterialId(u32::MAX);
        fn shift_leaves(n: crate::shape::CsgNode, by: u32) -> crate::shape::CsgNode {
            use crate::shape::CsgNode;
            match n {
                CsgNode::Leaf(i) => CsgNode::Leaf(i + by),
                CsgNode::Op(o, kids) => {
                    CsgNode::Op(o, kids.into_iter().map(|c| shift_leaves(c, by)).collect())
                }
            }
        }
        for k in 0..objects.len() {
            build(self, objects, k, &mut out, &mut Vec::new(), &what)?;
        }
        Ok(out)
    }

    /// Each material's references, resolved; then the check that two-sided and blend materials
    /// do not refer back to themselves, nor nest deeper than [`MAX_NESTING`] levels: one
    /// depth-first walk over the references, each material finished once (time linear in the
    /// number of materials).
    fn resolve_materials(&self) -> Result<Vec<Vec<u32>>, Error> {
        let mut refs = Vec::with_capacity(self.materials.len());
        for (m, _) in &self.materials {
            refs.push(match m {
                MaterialEntry::Built(_) => Vec::new(),
                MaterialEntry::Spec(s) => s
                    .references()
                    .into_iter()
                    .map(|r| self.material_of(r).map(|id| id.0))
                    .collect::<Result<Vec<u32>, Error>>()?,
            });
        }
        let name = |k: usize| -> String {
            self.material_names
                .iter()
                .find(|(_, id)| id.0 as usize == k)
                .map_or_else(|| format!("#{k}"), |(n, _)| n.clone())
        };
        #[derive(Clone, Copy, PartialEq)]
        enum State {
            New,
            OnPath,
            Done(u32),
        }
        let mut state = vec![State::New; refs.len()];
        for start in 0..refs.len() {
            if state[start] != State::New {
                continue;
            }
            // the path from `start`: (material, how many of its references are done)
            let mut path: Vec<(usize, usize)> = vec![(start, 0)];
            state[start] = State::OnPath;
            while let Some(top) = path.last_mut() {
                if let Some(&next) = refs[top.0].get(top.1) {
                    top.1 += 1;
                    let next = next as usize;
                    match state[next] {
                        State::OnPath => {
                            let from = path.iter().position(|p| p.0 == next).unwrap_or(0);
                            let mut chain: Vec<String> =
                                path[from..].iter().map(|p| name(p.0)).collect();
                            chain.push(name(next));
                            return Err(self.materials[next].1.error(format!(
                                "material {:?} contains itself: {}",
                                name(next),
                                chain.join(" -> ")
                            )));
                        }
                        State::New => {
                            state[next] = State::OnPath;
                            path.push((next, 0));
                        }
                        State::Done(_) => {}
                    }
                    continue;
                }
                // every reference done: a plain material is level 0, one that refers to others a
                // level above the highest of them
                let (m, _) = path.pop().expect("the path's top");
                let depth = refs[m]
                    .iter()
                    .map(|&r| match state[r as usize] {
                        State::Done(k) => k + 1,
                        _ => 1,
                    })
                    .max()
                    .unwrap_or(0);
                if depth > MAX_NESTING {
                    return Err(self.materials[m].1.error(format!(
                        "material {:?} nests two_sided and blend materials {depth} levels deep: at most {MAX_NESTING} are allowed",
                        name(m)
                    )));
                }
                state[m] = State::Done(depth);
            }
        }
        Ok(refs)
    }

    /// A texture as a material reads it; `data` reads an 8-bit image as stored (roughness,
    /// weight, normal maps) instead of decoding sRGB. Each (texture, reading) is made once.
    fn texture_of(
        &mut self,
        r: &TextureRef,
        data: bool,
        cx: &mut Textures,
    ) -> Result<Texture, Error> {
        let id = match r {
            TextureRef::Id(id) => *id,
            TextureRef::Name(n, at) => *self.texture_names.get(n).ok_or_else(|| {
                at.error(format!(
                    "unknown texture {n:?}{}",
                    known(self.texture_names.keys())
                ))
            })?,
        };
        if let Some(t) = cx.made.get(&(id, data)) {
            return Ok(t.clone());
        }
        let Some((spec, at)) = self.textures.get(id.0 as usize).cloned() else {
            return Err(self.source.error(format!("no texture {}", id.0)));
        };
        // a texture made of textures: none may be made of itself, and they nest as materials do
        if cx.making.contains(&id) {
            return Err(at.error("the texture is made of itself (a cycle of textures)"));
        }
        if cx.making.len() as u32 > crate::material::MAX_NESTING {
            return Err(at.error(format!(
                "textures nest more than {} deep",
                crate::material::MAX_NESTING
            )));
        }
        cx.making.push(id);
        let made = self.make_texture(spec, &at, data, cx);
        cx.making.pop();
        let made = made?;
        cx.made.insert((id, data), made.clone());
        Ok(made)
    }

    /// The texture `spec` says, its inputs read as `data` or colour.
    fn make_texture(
        &mut self,
        spec: TextureSpec,
        at: &Location,
        data: bool,
        cx: &mut Textures,
    ) -> Result<Texture, Error> {
        Ok(match spec {
            TextureSpec::Scale { a, b } => Texture::Scale(
                Box::new(self.input_of(&a, data, cx)?),
                Box::new(self.input_of(&b, data, cx)?),
            ),
            TextureSpec::Mix { a, b, amount } => Texture::Mix {
                a: Box::new(self.input_of(&a, data, cx)?),
                b: Box::new(self.input_of(&b, data, cx)?),
                amount: Box::new(self.input_of(&amount, true, cx)?),
            },
            TextureSpec::Checker { even, odd, scale } => Texture::Checker { even, odd, scale },
            TextureSpec::Channel { texture, channel } => Texture::Channel(
                Box::new(self.texture_of(&texture, data, cx)?),
                channel.min(2),
            ),
            TextureSpec::VertexColor { alpha: false } => Texture::VertexColor,
            TextureSpec::VertexColor { alpha: true } => Texture::VertexAlpha,
            TextureSpec::Threshold { input, cutoff } => {
                Texture::Threshold(Box::new(self.input_of(&input, true, cx)?), cutoff)
            }
            TextureSpec::Image {
                file,
                bytes,
                mapping,
                alpha,
                encoding,
            } => {
                let srgb = !alpha
                    && match encoding {
                        ImageEncoding::ByUse => !data,
                        ImageEncoding::Srgb => true,
                        ImageEncoding::Linear => false,
                    };
                let key = (file.clone(), srgb, alpha);
                let image = match cx.images.get(&key) {
                    Some(image) => image.clone(),
                    None => {
                        let image = self
                            .read_image(&file, bytes.as_deref().map(|b| b.as_slice()), srgb, alpha)
                            .map_err(|e| at.error(format!("image_texture: {e}")))?;
                        let image = Arc::new(image);
                        cx.images.insert(key, image.clone());
                        image
                    }
                };
                Texture::Image { image, mapping }
            }
        })
    }

    /// An image texture's pixels: from memory or the file; EXR, HDR and PFM linear, 8-bit
    /// images through the sRGB curve where `srgb`; or the alpha channel alone.
    fn read_image(
        &mut self,
        file: &Path,
        bytes: Option<&[u8]>,
        srgb: bool,
        alpha: bool,
    ) -> Result<crate::image_io::Image, Error> {
        let linear = matches!(
            crate::image_io::extension(file).as_deref(),
            Some("exr" | "hdr" | "pfm")
        );
        let owned;
        let bytes = match bytes {
            Some(b) => b,
            None if linear && !alpha => return self.linear_image(file),
            None => {
                self.input(file);
                owned = crate::files::read_limited(file, crate::files::MAX_IMAGE_BYTES, "image")?;
                &owned
            }
        };
        if alpha {
            crate::image_io::decode_alpha(bytes, file)
        } else if linear {
            let mut img = crate::image_io::decode_linear(bytes, file)?;
            if let Some(w) = crate::image_io::clamp_radiance(&mut img, file)? {
                self.warn(w);
            }
            Ok(img)
        } else {
            crate::image_io::decode_8bit(bytes, file, srgb)
        }
    }

    fn input_of(&mut self, i: &Input, data: bool, cx: &mut Textures) -> Result<Texture, Error> {
        match i {
            Input::Value(c) => Ok(Texture::Constant(*c)),
            Input::Texture(t) => self.texture_of(t, data, cx),
        }
    }

    /// A light's picture about `axis`, `tan_half` its half-extents at unit distance (a `v`
    /// extent of 0: the `u` one times the image's height over its width).
    fn pattern(
        &mut self,
        p: &PatternSpec,
        axis: Vec3,
        tan_half: Vec2,
        slide: bool,
        at: &Location,
        cx: &mut Textures,
    ) -> Result<Arc<crate::light::Pattern>, Error> {
        // Gram-Schmidt: u across the axis, v across both (each keeping its side)
        let u = (p.u_axis - axis * p.u_axis.dot(axis)).normalize_or_zero();
        let v = p.v_axis - axis * p.v_axis.dot(axis);
        let v = (v - u * v.dot(u)).normalize_or_zero();
        if u == Vec3::ZERO || v == Vec3::ZERO || !u.is_finite() || !v.is_finite() {
            return Err(at.error(
                "the light's picture: its u and v directions must not lie along the light's axis or along each other",
            ));
        }
        let texture = self.texture_of(&p.texture, false, cx)?;
        let tan_half = if tan_half.y > 0.0 {
            tan_half
        } else {
            let aspect = match &texture {
                Texture::Image { image, .. } => image.height as f32 / image.width as f32,
                _ => 1.0,
            };
            Vec2::new(tan_half.x, tan_half.x * aspect)
        };
        Ok(Arc::new(crate::light::Pattern {
            u_axis: u,
            v_axis: v,
            tan_half,
            texture,
            slide,
        }))
    }

    /// The material a spec describes, its references resolved to `refs`.
    fn build_material(
        &mut self,
        spec: MaterialSpec,
        refs: &[u32],
        cx: &mut Textures,
    ) -> Result<Material, Error> {
        let c = &spec.classic;
        let given_color = match &spec.color {
            Some(i) => Some(self.input_of(i, false, cx)?),
            None => None,
        };
        // the colour the classic coefficients are derived from
        let color = given_color
            .clone()
            .unwrap_or(Texture::Constant(Color::splat(0.8)));
        let roughness = match &spec.roughness {
            Input::Value(r) => r.x.min(1.0),
            Input::Texture(_) => 0.0,
        };
        let roughness_texture = match &spec.roughness {
            Input::Value(_) => Texture::Constant(Color::splat(roughness)),
            Input::Texture(t) => self.texture_of(t, true, cx)?,
        };
        let normal_map = match &spec.normal_map {
            Some(t) => Some(self.texture_of(t, true, cx)?),
            None => None,
        };
        let bump_map = match &spec.bump_map {
            Some(t) => Some(self.texture_of(t, true, cx)?),
            None => None,
        };
        let emission_texture = match &spec.emission_texture {
            Some(t) => Some(self.texture_of(t, false, cx)?),
            None => None,
        };
        let specular_tint = match &spec.specular_tint {
            Some(i) => Some(self.input_of(i, false, cx)?),
            None => None,
        };
        let model = match &spec.model {
            ModelSpec::Classic => Model::Classic,
            ModelSpec::Diffuse => Model::Diffuse,
            ModelSpec::Conductor(m) => Model::Conductor(*m),
            ModelSpec::Dielectric => Model::Dielectric,
            ModelSpec::Plastic => Model::Plastic {
                fdr_inside: crate::material::plastic::diffuse_fresnel(c.ior),
                nonlinear: spec.nonlinear,
                // one roughness for the whole surface: its coating's tables, worked out once
                rough: match &spec.roughness {
                    Input::Value(r) if r.x > 0.0 => {
                        let alpha = r.x.min(1.0) * r.x.min(1.0);
                        let d = crate::material::microfacet::Microfacet::new(alpha)
                            .with_kind(spec.distribution);
                        (!d.is_smooth()).then(|| {
                            Arc::new(crate::material::plastic::RoughCoating::new(d, c.ior))
                        })
                    }
                    _ => None,
                },
            },
            ModelSpec::ThinDielectric => Model::ThinDielectric { eta: c.ior },
            ModelSpec::DiffuseTransmission { transmittance } => Model::DiffuseTransmission {
                transmittance: self.input_of(transmittance, false, cx)?,
            },
            ModelSpec::CoatedConductor {
                metal,
                base_roughness,
            } => Model::CoatedConductor {
                metal: *metal,
                base_roughness: self.input_of(base_roughness, true, cx)?,
            },
            ModelSpec::TwoSided { .. } => Model::TwoSided {
                front: refs[0],
                back: refs[1],
            },
            ModelSpec::Blend { weight, .. } => Model::Blend {
                a: refs[0],
                b: refs[1],
                weight: self.input_of(weight, true, cx)?,
            },
            ModelSpec::MetallicRoughness(g) => {
                Model::MetallicRoughness(Box::new(crate::material::MetalRoughMaps {
                    metallic: self.input_of(&g.metallic, true, cx)?,
                    specular: self.input_of(&g.specular, true, cx)?,
                    specular_color: self.input_of(&g.specular_color, false, cx)?,
                    transmission: self.input_of(&g.transmission, true, cx)?,
                    volume: g.volume,
                    clearcoat: self.input_of(&g.clearcoat, true, cx)?,
                    clearcoat_roughness: self.input_of(&g.clearcoat_roughness, true, cx)?,
                }))
            }
            ModelSpec::Principled(w) => {
                let mut made: [Texture; 9] =
                    std::array::from_fn(|_| Texture::Constant(Color::ZERO));
                for (slot, i) in made.iter_mut().zip(w.iter()) {
                    *slot = self.input_of(i, true, cx)?;
                }
                Model::Principled(Box::new(made))
            }
        };
        // The Whitted integrator reads the classic coefficients: a metal is a mirror of its
        // normal-incidence colour, glass a clear refractor with its normal-incidence reflection
        // `F0 = ((n - 1) / (n + 1))^2`, a plastic a diffuse surface with that reflection.
        let f0 = ((c.ior - 1.0) / (c.ior + 1.0)).powi(2);
        let (reflect, reflect_roughness, diffuse, transmit) = match &model {
            Model::Conductor(mt) => (
                crate::material::conductor::fresnel_conductor(1.0, mt)
                    * given_color.as_ref().map_or(Color::ONE, color_tint),
                roughness,
                0.0,
                Color::ZERO,
            ),
            Model::Dielectric => (
                Color::splat(f0) * specular_tint.as_ref().map_or(Color::ONE, color_tint),
                roughness,
                0.0,
                color_tint(&color) * (1.0 - f0),
            ),
            Model::Plastic { .. } => (
                Color::splat(f0) * specular_tint.as_ref().map_or(Color::ONE, color_tint),
                roughness,
                1.0 - f0,
                Color::ZERO,
            ),
            Model::Diffuse | Model::DiffuseTransmission { .. } => {
                (Color::ZERO, 0.0, 1.0, Color::ZERO)
            }
            // a pane: both faces' reflection at normal incidence, 2 F0 / (1 + F0), the rest
            // straight through (the classic ior is 1)
            Model::ThinDielectric { .. } => {
                let r = 2.0 * f0 / (1.0 + f0);
                (
                    Color::splat(r) * specular_tint.as_ref().map_or(Color::ONE, color_tint),
                    0.0,
                    0.0,
                    color_tint(&color) * (1.0 - r),
                )
            }
            // metal: a mirror of its base colour; dielectric: diffuse with F0's reflection;
            // glass: F0 reflected, the rest refracted (the factors; textures are the path
            // tracer's)
            Model::MetallicRoughness(maps) => {
                let v = |t: &Texture| match t {
                    Texture::Constant(c) => c.x.clamp(0.0, 1.0),
                    _ => 1.0,
                };
                let (metal, glass) = (v(&maps.metallic), v(&maps.transmission));
                let tint = given_color.as_ref().map_or(Color::ONE, color_tint);
                (
                    tint * metal + Color::splat(f0 * (1.0 - metal)),
                    roughness,
                    (1.0 - metal) * (1.0 - glass) * (1.0 - f0),
                    tint * ((1.0 - metal) * glass * (1.0 - f0)),
                )
            }
            // the same reading of the principled weights: metal, glass (tinted by the
            // colour's square root, as its transmission is) and a diffuse base
            Model::Principled(w) => {
                let v = |t: &Texture| match t {
                    Texture::Constant(c) => c.x.clamp(0.0, 1.0),
                    _ => 0.0,
                };
                let (metal, glass) = (v(&w[0]), v(&w[1]));
                let tint = given_color.as_ref().map_or(Color::splat(0.8), color_tint);
                (
                    tint * metal + Color::splat(f0 * (1.0 - metal)),
                    roughness,
                    (1.0 - metal) * (1.0 - glass) * (1.0 - f0),
                    tint.map(f32::sqrt) * ((1.0 - metal) * glass * (1.0 - f0)),
                )
            }
            // the coat's reflection, and the metal's through the coat twice
            Model::CoatedConductor { metal, .. } => (
                Color::splat(f0)
                    + crate::material::conductor::fresnel_conductor(1.0, metal)
                        * given_color.as_ref().map_or(Color::ONE, color_tint)
                        * ((1.0 - f0) * (1.0 - f0)),
                roughness,
                0.0,
                Color::ZERO,
            ),
            _ => (
                c.reflect,
                c.reflect_roughness.min(1.0),
                c.diffuse,
                c.transmit,
            ),
        };
        // a metal's and a dielectric's colour is a tint: white unless given
        let color = match (&model, given_color) {
            (
                Model::Conductor(_)
                | Model::Dielectric
                | Model::ThinDielectric { .. }
                | Model::CoatedConductor { .. },
                None,
            ) => Texture::Constant(Color::ONE),
            (Model::DiffuseTransmission { .. }, None) => Texture::Constant(Color::splat(0.5)),
            _ => color,
        };
        // (a thin sheet does not bend the Whitted integrator's refracted ray)
        let ior = if matches!(model, Model::ThinDielectric { .. }) {
            1.0
        } else {
            c.ior
        };
        let roughness_v = match &spec.roughness_v {
            Some(i) => Some(self.input_of(i, true, cx)?),
            None => None,
        };
        Ok(Material {
            model,
            roughness: roughness_texture,
            roughness_v,
            distribution: spec.distribution,
            normal_map,
            color,
            ambient: spec.ambient,
            diffuse,
            specular: c.specular,
            shininess: c.shininess,
            reflect,
            reflect_roughness,
            transmit,
            transmit_roughness: c.transmit_roughness.min(1.0),
            ior,
            emission: spec.emission,
            emission_texture,
            normal_scale: spec.normal_scale,
            normal_map_mitsuba: spec.normal_map_mitsuba,
            normal_map_flip: spec.normal_map_flip,
            normal_map_shadowing: spec.normal_map_shadowing,
            bump_map,
            bump_scale: spec.bump_scale,
            absorption: spec.absorption,
            specular_tint,
            tir: c.tir,
            transmit_shadows: spec.transmit_shadows,
        })
    }
}

/// Registers `id` under `name`, which must be new among the builder's `kind`.
fn new_name<T>(
    names: &mut HashMap<String, T>,
    name: Option<&str>,
    id: T,
    kind: &str,
    at: &Location,
) -> Result<(), Error> {
    match name {
        Some(n) if names.contains_key(n) => Err(at.error(format!("two {kind} are named {n:?}"))),
        Some(n) => {
            names.insert(n.to_string(), id);
            Ok(())
        }
        None => Ok(()),
    }
}

/// A blend's weight is in [0, 1] (outside, one of the two materials would count negatively).
pub(crate) fn check_blend_weight(w: f32) -> Result<(), String> {
    if (0.0..=1.0).contains(&w) {
        Ok(())
    } else {
        Err(format!("weight must be in [0, 1], found {w}"))
    }
}

/// Textures made while building, by texture and reading.
#[derive(Default)]
struct Textures {
    made: HashMap<(TextureId, bool), Texture>,
    /// Images decoded, by file (or in-memory name), sRGB decoding and alpha: one decode each.
    images: HashMap<(PathBuf, bool, bool), Arc<crate::image_io::Image>>,
    /// The textures being made, outermost first (to find cycles).
    making: Vec<TextureId>,
}

/// The CSG nodes' trees by the index of the object given to the builder, and the node each
/// child belongs to.
struct CsgTrees {
    trees: Vec<Option<(Vec<crate::shape::CsgLeaf>, crate::shape::CsgNode)>>,
    parent: Vec<Option<u32>>,
}

/// The most triangles a height field may have to be an area light (its alias table is 64 bytes
/// a triangle).
const MAX_LIGHT_TRIANGLES: usize = 1 << 21;

/// The world-space surface of an object that is an area light. Quads, triangles, polygons,
/// meshes and height fields take any affine transform; disks, spheres, tori and lathes a transform that scales all axes alike.
fn emitter_of(obj: &Object) -> Result<Emitter, String> {
    if obj.alpha.is_some() {
        return Err("has a cut-out (alpha): an area light with holes is not supported".into());
    }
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
        Shape::Torus(tr) => {
            let s = uniform_scale().ok_or_else(not_uniform)?;
            Emitter::Torus(crate::shape::Torus::new(
                p(tr.center),
                vtx(tr.axis),
                tr.major_radius * s,
                tr.minor_radius * s,
            ))
        }
        Shape::Heightfield(h) => {
            let n = 2 * (h.nx - 1) * (h.nz - 1);
            if n > MAX_LIGHT_TRIANGLES {
                return Err(format!(
                    "is a heightfield of {n} triangles: an area light takes at most {MAX_LIGHT_TRIANGLES} (each sampled by area from a table), so give it fewer samples"
                ));
            }
            Emitter::triangles(h.triangles().map(|t| t.map(p)).collect())
        }
        Shape::Lathe(l) => Emitter::Lathe(Box::new(crate::light::PlacedLathe {
            lathe: l.clone(),
            to_world: t,
            scale: uniform_scale().ok_or_else(not_uniform)?,
        })),
        other => {
            let why = match other {
                Shape::Plane(_) => "a plane has no finite area",
                Shape::Csg(_) => {
                    "a CSG node's surface is found only along rays, with no map of its area to \
                     pick points on it"
                }
                Shape::Implicit(_) | Shape::Blob(_) => {
                    "a surface known only as the zero of a function has no map from the unit \
                     square onto it to pick points uniformly by area"
                }
                _ => "its area is not sampled",
            };
            let kind = other.kind();
            let article = if kind.starts_with(['a', 'e', 'i', 'o', 'u']) {
                "an"
            } else {
                "a"
            };
            return Err(format!(
                "is {article} {kind}: area lights are quads, disks, spheres, tori, lathes, \
                 triangles, polygons, meshes or height fields ({why}); a glowing material on it still glows \
                 where rays find it"
            ));
        }
    })
}

/// The constant colour of a texture, as a tint (white for a textured one).
fn color_tint(t: &Texture) -> Color {
    match t {
        Texture::Constant(c) => *c,
        _ => Color::ONE,
    }
}

/// ", known: a, b" for messages about unknown names.
pub(crate) fn known<'a, S: AsRef<str> + 'a>(names: impl Iterator<Item = &'a S>) -> String {
    let mut v: Vec<&str> = names.map(|s| s.as_ref()).collect();
    v.sort();
    if v.is_empty() {
        " (none are defined)".into()
    } else {
        format!(" (known: {})", v.join(", "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shape::{Disk, Sphere, Triangle};

    fn file() -> Arc<Path> {
        Arc::from(Path::new("scene.txt"))
    }

    fn at(line: u32) -> Location {
        Location::new(&file(), line, 3)
    }

    fn builder() -> SceneBuilder {
        let mut b = SceneBuilder::new(Location::file(&file()));
        b.camera =
            Some(Camera::look_at(Vec3::new(0.0, 0.0, -5.0), Vec3::ZERO, Vec3::Y, 40.0).unwrap());
        b
    }

    fn sphere() -> Shape {
        Shape::Sphere(Sphere::new(Vec3::ZERO, 1.0))
    }

    fn name(n: &str, line: u32) -> MaterialRef {
        MaterialRef::Name(n.into(), at(line))
    }

    fn err(r: Result<impl std::fmt::Debug, Error>) -> String {
        r.expect_err("an error").to_string()
    }

    #[test]
    fn an_images_encoding_decides_how_its_8_bit_values_are_read() {
        // one grey texel of 128: 0.502 as stored, 0.216 through the sRGB curve
        let mut png = Vec::new();
        image::ImageBuffer::<image::Rgb<u8>, _>::from_pixel(1, 1, image::Rgb([128, 128, 128]))
            .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
            .unwrap();
        let png = Arc::new(png);
        let (stored, decoded) = (128.0 / 255.0, 0.21586);
        for (encoding, colour, data) in [
            (ImageEncoding::ByUse, decoded, stored),
            (ImageEncoding::Srgb, decoded, decoded),
            (ImageEncoding::Linear, stored, stored),
        ] {
            let mut b = builder();
            let spec = TextureSpec::Image {
                file: "grey.png".into(),
                bytes: Some(png.clone()),
                mapping: Default::default(),
                alpha: false,
                encoding,
            };
            let t = TextureRef::Id(b.texture(None, spec, &at(1)).unwrap());
            let m = MaterialSpec {
                color: Some(Input::Texture(t.clone())),
                roughness: Input::Texture(t),
                ..MaterialSpec::new(ModelSpec::Plastic)
            };
            let m = b.material(None, m, &at(2)).unwrap();
            let mut o = ObjectSpec::new(sphere());
            o.material = Some(m.into());
            b.object(o, &at(3)).unwrap();
            let scene = b.build().unwrap();
            let m = &scene.materials()[scene.objects()[0].material as usize];
            let (c, r) = (m.color.eval(Vec2::ZERO).x, m.roughness.eval(Vec2::ZERO).x);
            assert!((c - colour).abs() < 1e-4, "{encoding:?}: colour {c}");
            assert!((r - data).abs() < 1e-4, "{encoding:?}: data {r}");
        }
    }

    #[test]
    fn locations_name_the_file_and_place() {
        assert_eq!(at(7).to_string(), "scene.txt:7:3");
        assert_eq!(
            Location::file(Path::new("a/b.pbrt")).to_string(),
            "a/b.pbrt"
        );
        assert_eq!(Location::in_code().to_string(), "scene built in code");
        // an error from the builder about a thing is at that thing's location
        let mut b = builder();
        let flat = Triangle::new(Vec3::ZERO, Vec3::X, Vec3::X * 2.0);
        let e = err(b.object(ObjectSpec::new(Shape::Triangle(flat)), &at(12)));
        assert!(e.starts_with("scene.txt:12:3: triangle: degenerate"), "{e}");
        let holed = Disk::new(Vec3::ZERO, Vec3::Y, 1.0, 1.0);
        let e = err(b.object(ObjectSpec::new(Shape::Disk(holed)), &at(13)));
        assert!(e.starts_with("scene.txt:13:3: disk: inner_radius"), "{e}");
        // and a scene without a camera is an error about the scene as a whole
        let e = err(SceneBuilder::new(Location::file(&file())).build());
        assert_eq!(e, "scene.txt: the scene has no camera");
    }

    #[test]
    fn names_resolve_in_any_order_and_unknown_names_are_errors_where_written() {
        // a two-sided material names one added after it; an object names both kinds
        let mut b = builder();
        let two = ModelSpec::TwoSided {
            front: name("red", 2),
            back: name("red", 2),
        };
        b.material(Some("both"), MaterialSpec::new(two), &at(1))
            .unwrap();
        let red = MaterialSpec {
            color: Some(Input::Value(Color::new(0.9, 0.1, 0.1))),
            ..MaterialSpec::new(ModelSpec::Diffuse)
        };
        let red = b.material(Some("red"), red, &at(3)).unwrap();
        let mut o = ObjectSpec::new(sphere()).with_material(name("both", 4));
        o.name = Some(("ball".into(), at(4)));
        let ball = b.object(o, &at(4)).unwrap();
        b.object(ObjectSpec::new(sphere()).with_material(red), &at(5))
            .unwrap();
        let lamp = LightSpec::Point {
            position: Vec3::Y,
            intensity: Color::ONE,
            falloff: Falloff::InverseSquare,
            body: Some(ObjectRef::Name("ball".into(), at(6))),
        };
        b.light(lamp, &at(6)).unwrap();
        let s = b.build().unwrap();
        let both = s.objects()[0].material as usize;
        assert_eq!(
            s.materials()[both].model,
            Model::TwoSided {
                front: red.index(),
                back: red.index()
            }
        );
        assert_eq!(s.objects()[1].material, red.index());
        assert_eq!(s.lights()[0].body(), Some(ball.index()));

        // an unknown name: an error at the name, listing the known ones
        let mut b = builder();
        b.material(Some("red"), MaterialSpec::new(ModelSpec::Diffuse), &at(1))
            .unwrap();
        b.object(
            ObjectSpec::new(sphere()).with_material(name("blue", 9)),
            &at(8),
        )
        .unwrap();
        assert_eq!(
            err(b.build()),
            "scene.txt:9:3: unknown material \"blue\" (known: red)"
        );
        let mut b = builder();
        let lamp = LightSpec::Area {
            object: ObjectRef::Name("ghost".into(), at(4)),
            samples: 2,
            two_sided: false,
        };
        b.light(lamp, &at(3)).unwrap();
        let e = err(b.build());
        assert!(
            e.starts_with("scene.txt:4:3: area light: object \"ghost\" names no object"),
            "{e}"
        );
        // two things of one kind with one name: an error at the second
        let mut b = builder();
        b.material(Some("m"), MaterialSpec::new(ModelSpec::Classic), &at(1))
            .unwrap();
        let e = err(b.material(Some("m"), MaterialSpec::new(ModelSpec::Classic), &at(2)));
        assert_eq!(e, "scene.txt:2:3: two materials are named \"m\"");
        let mut o = ObjectSpec::new(sphere());
        o.name = Some(("x".into(), at(5)));
        b.object(o.clone(), &at(5)).unwrap();
        o.name = Some(("x".into(), at(6)));
        assert_eq!(
            err(b.object(o, &at(6))),
            "scene.txt:6:3: two objects are named \"x\""
        );
    }

    #[test]
    fn a_material_that_contains_itself_is_an_error_at_the_first_on_the_cycle() {
        let mut b = builder();
        let blend = ModelSpec::Blend {
            a: name("b", 2),
            b: name("leaf", 2),
            weight: Input::scalar(0.5),
        };
        b.material(Some("a"), MaterialSpec::new(blend), &at(1))
            .unwrap();
        let two = ModelSpec::TwoSided {
            front: name("a", 4),
            back: name("leaf", 4),
        };
        b.material(Some("b"), MaterialSpec::new(two), &at(3))
            .unwrap();
        b.material(Some("leaf"), MaterialSpec::new(ModelSpec::Diffuse), &at(5))
            .unwrap();
        assert_eq!(
            err(b.build()),
            "scene.txt:1:3: material \"a\" contains itself: a -> b -> a"
        );
        // a blend's weight outside [0, 1]
        let mut b = builder();
        let leaf = b
            .material(None, MaterialSpec::new(ModelSpec::Diffuse), &at(1))
            .unwrap();
        let blend = ModelSpec::Blend {
            a: leaf.into(),
            b: leaf.into(),
            weight: Input::scalar(1.5),
        };
        let e = err(b.material(None, MaterialSpec::new(blend), &at(2)));
        assert_eq!(e, "scene.txt:2:3: weight must be in [0, 1], found 1.5");
    }

    #[test]
    fn the_classic_coefficients_follow_the_model() {
        // what the Whitted integrator reads of each model: a conductor mirrors its
        // normal-incidence colour, glass reflects F0 = ((n-1)/(n+1))^2 and transmits the rest,
        // plastic is diffuse under that reflection, a diffuse surface is k_d = 1 and nothing else
        let mut b = builder();
        let gold = Metal::preset("gold").unwrap();
        let ids: Vec<MaterialId> = [
            ModelSpec::Conductor(gold),
            ModelSpec::Dielectric,
            ModelSpec::Plastic,
            ModelSpec::Diffuse,
        ]
        .into_iter()
        .map(|m| b.material(None, MaterialSpec::new(m), &at(1)).unwrap())
        .collect();
        let s = b.build().unwrap();
        let m = |k: usize| &s.materials()[ids[k].index() as usize];
        let f0 = (0.5f32 / 2.5).powi(2);
        let metal = crate::material::conductor::fresnel_conductor(1.0, &gold);
        assert_eq!((m(0).reflect, m(0).diffuse), (metal, 0.0));
        assert_eq!(
            m(0).color,
            Texture::Constant(Color::ONE),
            "a metal's tint is white"
        );
        assert_eq!(m(1).reflect, Color::splat(f0));
        assert_eq!(m(1).color, Texture::Constant(Color::ONE), "clear glass");
        assert_eq!((m(2).reflect, m(2).diffuse), (Color::splat(f0), 1.0 - f0));
        assert_eq!((m(3).reflect, m(3).diffuse), (Color::ZERO, 1.0));
    }

    #[test]
    fn a_parameter_the_model_does_not_read_is_an_error() {
        let mut b = builder();
        let mut spec = MaterialSpec::new(ModelSpec::Diffuse);
        spec.classic.specular = Color::splat(0.5);
        assert_eq!(
            err(b.material(Some("d"), spec, &at(4))),
            "scene.txt:4:3: material \"d\": specular is not read by a \"diffuse\" material (it reads color)"
        );
        let mut spec = MaterialSpec::new(ModelSpec::Classic);
        spec.roughness = Input::scalar(0.2);
        let e = err(b.material(None, spec, &at(5)));
        assert!(e.contains("roughness is not read by a \"classic\""), "{e}");
        // what the model reads passes
        let mut spec = MaterialSpec::new(ModelSpec::Dielectric);
        spec.classic.ior = 1.33;
        spec.roughness = Input::scalar(0.1);
        spec.classic.tir = TotalInternalReflection::Black;
        b.material(None, spec, &at(6)).unwrap();
    }

    #[test]
    fn a_mesh_file_and_a_texture_are_read_once() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/mesh");
        let mut b = builder();
        let ply = dir.join("tetra_ascii.ply");
        let m1 = b.load_mesh(&ply, true, &at(1)).unwrap();
        let m2 = b
            .load_mesh(&dir.join("../mesh/tetra_ascii.ply"), true, &at(2))
            .unwrap();
        assert_eq!(m1, m2, "the same file is the same mesh");
        let flat = b.load_mesh(&ply, false, &at(3)).unwrap();
        assert_ne!(m1, flat, "without its normals it is another");
        for m in [m1, m2, flat] {
            b.object(ObjectSpec::mesh(m), &at(4)).unwrap();
        }
        // an OBJ's MTL materials become the mesh's, by slot
        let quads = b
            .load_mesh(&dir.join("two_quads.obj"), true, &at(5))
            .unwrap();
        b.object(ObjectSpec::mesh(quads), &at(5)).unwrap();
        let e = err(b.load_mesh(&dir.join("bad_index.obj"), true, &at(6)));
        assert!(
            e.starts_with("scene.txt:6:3: mesh: ") && e.contains("bad_index.obj"),
            "{e}"
        );
        // one image texture read as colour by two materials and as data by a third
        let tex =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/textures/bumps-normal.png");
        let spec = TextureSpec::image(tex);
        let t = b.texture(Some("bumps"), spec, &at(7)).unwrap();
        for r in [TextureRef::Id(t), TextureRef::Name("bumps".into(), at(8))] {
            let spec = MaterialSpec {
                color: Some(Input::Texture(r.clone())),
                normal_map: Some(r),
                ..MaterialSpec::new(ModelSpec::Diffuse)
            };
            b.material(None, spec, &at(8)).unwrap();
        }
        let s = b.build().unwrap();
        let Shape::Mesh(a) = &s.objects()[0].shape else {
            panic!()
        };
        let Shape::Mesh(c) = &s.objects()[1].shape else {
            panic!()
        };
        let Shape::Mesh(f) = &s.objects()[2].shape else {
            panic!()
        };
        assert!(Arc::ptr_eq(a, c) && !Arc::ptr_eq(a, f));
        assert!(!f.has_normals());
        assert_eq!(
            s.objects()[3].slot_materials.len(),
            3,
            "two MTL materials and the default"
        );
        let image = |t: &Texture| match t {
            Texture::Image { image, .. } => image.clone(),
            _ => panic!("an image texture"),
        };
        let n = s.materials().len();
        let (p, q) = (&s.materials()[n - 2], &s.materials()[n - 1]);
        assert!(Arc::ptr_eq(&image(&p.color), &image(&q.color)));
        let (normal_p, normal_q) = (
            image(p.normal_map.as_ref().unwrap()),
            image(q.normal_map.as_ref().unwrap()),
        );
        assert!(Arc::ptr_eq(&normal_p, &normal_q));
        assert!(
            !Arc::ptr_eq(&image(&p.color), &normal_p),
            "sRGB decoded, and as stored"
        );
        // every file read is an input
        assert!(s.inputs().iter().any(|f| f.ends_with("two_quads.mtl")));
        assert_eq!(
            s.inputs()
                .iter()
                .filter(|f| f.ends_with("bumps-normal.png"))
                .count(),
            2
        );
    }

    #[test]
    fn an_area_light_is_an_object_that_glows() {
        let mut b = builder();
        let dull = b.object(ObjectSpec::new(sphere()), &at(1)).unwrap();
        b.light(
            LightSpec::Area {
                object: ObjectRef::Id(dull),
                samples: 2,
                two_sided: false,
            },
            &at(2),
        )
        .unwrap();
        let e = err(b.build());
        assert!(
            e.starts_with(
                "scene.txt:2:3: area light: object \"#0\" has a material with no emission"
            ),
            "{e}"
        );
        let mut b = builder();
        let e = err(b.light(
            LightSpec::Area {
                object: ObjectRef::Id(ObjectId(3)),
                samples: 2,
                two_sided: false,
            },
            &at(2),
        ));
        assert_eq!(e, "scene.txt:2:3: no object 3");
        let e = err(b.light(
            LightSpec::Area {
                object: ObjectRef::Id(ObjectId(0)),
                samples: 0,
                two_sided: false,
            },
            &at(3),
        ));
        assert!(e.contains("samples must be 1 to 256, found 0"), "{e}");
    }
}
