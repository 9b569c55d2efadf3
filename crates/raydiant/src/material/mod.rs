//! Materials. The classic (Phong / Whitted) material: the coefficients of the lecture's
//! `C = C_local + C_reflected + C_transmitted` with `C_local = C_ambient + C_diffuse + C_specular`.

pub mod blend;
pub mod classic;
pub mod coated;
pub mod conductor;
pub mod dielectric;
pub mod diffuse;
pub mod gltf;
pub mod microfacet;
pub mod plastic;
pub mod principled;
pub mod thin;
pub mod translucent;
pub mod twosided;

use crate::math::{Color, Vec3};
use crate::texture::{TexCoord, Texture};
pub use blend::BlendBsdf;
pub use classic::ClassicBsdf;
pub use coated::CoatedConductorBsdf;
pub use conductor::{ConductorBsdf, Metal};
pub use dielectric::DielectricBsdf;
pub use diffuse::DiffuseBsdf;
pub use gltf::{MetalRough, MetallicRoughnessBsdf};
pub use plastic::PlasticBsdf;
pub use principled::{Principled, PrincipledBsdf};
pub use thin::ThinDielectricBsdf;
pub use translucent::DiffuseTransmissionBsdf;
use twosided::two_sided_pick;

/// Which scattering model a material follows under the path tracer. The classic coefficients
/// (`diffuse`, `specular`, `reflect`...) are what the Whitted integrator sees in every case.
#[derive(Clone, Debug, PartialEq)]
pub enum Model {
    /// The physically based reading of the classic coefficients ([`ClassicBsdf`]).
    Classic,
    /// Lambertian, albedo `color` ([`DiffuseBsdf`]).
    Diffuse,
    /// A metal ([`ConductorBsdf`]): complex index, GGX roughness, `color` a tint.
    Conductor(Metal),
    /// Glass ([`DielectricBsdf`]): index `ior`, GGX roughness, `color` tints the transmission.
    Dielectric,
    /// A diffuse base of albedo `color` under a coating of index `ior` ([`PlasticBsdf`]).
    Plastic {
        /// The coating's internal diffuse reflectance, computed once from `ior`.
        fdr_inside: f32,
        /// The inter-reflections divide by `1 - rho F_dr` (true) or by `1 - F_dr` (Mitsuba's
        /// default linear form).
        nonlinear: bool,
        /// A rough coating's transmittance tables, worked out once where the roughness is one
        /// value (`None`: smooth, or a roughness texture, which keeps the smooth Fresnel terms).
        rough: Option<std::sync::Arc<plastic::RoughCoating>>,
    },
    /// A thin sheet of index `eta` ([`ThinDielectricBsdf`]): light passes straight through;
    /// `color` tints it. (The classic `ior` is 1: the Whitted ray goes straight on too.)
    ThinDielectric {
        /// The sheet's index.
        eta: f32,
    },
    /// Diffuse reflection of `color` and diffuse transmission of `transmittance`
    /// ([`DiffuseTransmissionBsdf`]).
    DiffuseTransmission {
        /// What passes to the other side, diffusely.
        transmittance: Texture,
    },
    /// A metal under a clear coat of index `ior` and roughness `roughness`
    /// ([`CoatedConductorBsdf`]); `color` tints the metal.
    CoatedConductor {
        /// The metal.
        metal: Metal,
        /// The metal's own GGX roughness (first channel).
        base_roughness: Texture,
    },
    /// Material `front` on the side the geometric normal points to, `back` on the other.
    TwoSided {
        /// Index of the front side's material.
        front: u32,
        /// Index of the back side's material.
        back: u32,
    },
    /// `(1 - w) a + w b`, `w` from a texture (its first channel) ([`BlendBsdf`]).
    Blend {
        /// Index of the material at weight 0.
        a: u32,
        /// Index of the material at weight 1.
        b: u32,
        /// The weight `w`, from the texture's first channel.
        weight: Texture,
    },
    /// glTF's metallic-roughness material ([`MetallicRoughnessBsdf`]): base colour `color`,
    /// `roughness`, index `ior`, and the rest here.
    MetallicRoughness(Box<MetalRoughMaps>),
    /// Disney's principled BSDF as Mitsuba has it ([`PrincipledBsdf`]): base colour `color`,
    /// `roughness`, index `ior`, and the weights named by [`PRINCIPLED_WEIGHTS`] (each a
    /// texture's first channel), in that order.
    Principled(Box<[Texture; 9]>),
}

/// The principled material's weights besides its colour, roughness and index, in the order
/// [`Model::Principled`] holds them: Mitsuba's names, and raydiant's keys.
pub const PRINCIPLED_WEIGHTS: [&str; 9] = [
    "metallic",
    "spec_trans",
    "anisotropic",
    "spec_tint",
    "sheen",
    "sheen_tint",
    "clearcoat",
    "clearcoat_gloss",
    "flatness",
];

/// The parameters of glTF's metallic-roughness material besides its base colour, roughness
/// and index, each a texture's first channel (or colour).
#[derive(Clone, Debug, PartialEq)]
pub struct MetalRoughMaps {
    /// 0 (dielectric) to 1 (metal).
    pub metallic: Texture,
    /// The weight of the dielectric's reflection (`KHR_materials_specular`).
    pub specular: Texture,
    /// The colour of the dielectric's normal reflectance (`KHR_materials_specular`).
    pub specular_color: Texture,
    /// The share that is glass (`KHR_materials_transmission`).
    pub transmission: Texture,
    /// The glass bounds a volume, which refracts (`KHR_materials_volume` with a thickness).
    pub volume: bool,
    /// The clear coat's weight (`KHR_materials_clearcoat`).
    pub clearcoat: Texture,
    /// The clear coat's roughness.
    pub clearcoat_roughness: Texture,
}

/// What happens to the transmitted share `k_t` when refraction is impossible (total internal
/// reflection).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum TotalInternalReflection {
    /// Physically right: the light that cannot leave is reflected, so `k_t` joins `k_r`.
    #[default]
    Reflect,
    /// As Heckbert's business-card program does: the transmitted term is black.
    Black,
}

crate::names::named!(TotalInternalReflection, "total internal reflection" {
    Reflect = "reflect",
    Black = "black",
});

/// A material's model, by name (the scene file's `type`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MaterialKind {
    /// The classic material (the default).
    Classic,
    /// Lambertian.
    Diffuse,
    /// A metal.
    Conductor,
    /// Glass.
    Dielectric,
    /// A diffuse base under a clear coating.
    Plastic,
    /// A thin sheet of glass: no refraction's bend.
    ThinDielectric,
    /// Diffuse reflection and diffuse transmission.
    DiffuseTransmission,
    /// A metal under a clear coat.
    CoatedConductor,
    /// A material per side.
    TwoSided,
    /// glTF's metallic-roughness material.
    MetallicRoughness,
    /// Disney's principled BSDF, as Mitsuba has it.
    Principled,
    /// A blend of two materials.
    Blend,
}

crate::names::named!(MaterialKind, "material type" {
    Classic = "classic",
    Diffuse = "diffuse",
    Conductor = "conductor",
    Dielectric = "dielectric",
    Plastic = "plastic",
    ThinDielectric = "thin_dielectric",
    DiffuseTransmission = "diffuse_transmission",
    CoatedConductor = "coated_conductor",
    TwoSided = "two_sided",
    Blend = "blend",
    MetallicRoughness = "metallic_roughness",
    Principled = "principled",
});

impl MaterialKind {
    /// The parameters of a [`crate::scene::MaterialSpec`] this model reads besides those every
    /// model reads (`emission`, `normal_map`, `ambient`, `transmit_shadows`) and its own (a
    /// metal, a blend's or two-sided material's references and weight). The classic
    /// coefficients count for two-sided and blend materials: the Whitted integrator shows them.
    /// Both the builder and the scene file's key check follow this one table.
    pub fn reads(self) -> &'static [&'static str] {
        const CLASSIC: &[&str] = &[
            "color",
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
        match self {
            MaterialKind::Classic | MaterialKind::TwoSided | MaterialKind::Blend => CLASSIC,
            MaterialKind::Diffuse => &["color"],
            MaterialKind::Conductor => &["color", "roughness", "roughness_v", "distribution"],
            MaterialKind::Dielectric => &[
                "ior",
                "color",
                "roughness",
                "total_internal_reflection",
                "distribution",
                "specular_tint",
            ],
            MaterialKind::Plastic => &[
                "color",
                "ior",
                "roughness",
                "distribution",
                "nonlinear",
                "specular_tint",
            ],
            MaterialKind::ThinDielectric => &["ior", "color", "specular_tint"],
            MaterialKind::DiffuseTransmission => &["color"],
            MaterialKind::CoatedConductor => &["color", "ior", "roughness"],
            MaterialKind::MetallicRoughness | MaterialKind::Principled => {
                &["color", "ior", "roughness"]
            }
        }
    }
}

/// A surface's appearance: the classic coefficients (Whitted) and the scattering model the path tracer reads (`model`).
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    /// Surface colour (albedo), a texture.
    pub color: Texture,
    /// `k_a`: share of the scene's ambient light reflected: `C_ambient = k_a color I_ambient`.
    pub ambient: f32,
    /// `k_d`: Lambert's diffuse term `C_diffuse = k_d max(0, N.L) color I_light`.
    pub diffuse: f32,
    /// `k_s`: Phong's highlight `C_specular = k_s (R.V)^p I_light`.
    pub specular: Color,
    /// Phong exponent `p`.
    pub shininess: f32,
    /// `k_r`: weight of the mirror ray, `C_reflected`.
    pub reflect: Color,
    /// Roughness of the mirror in `[0, 1]`: 0 is a perfect mirror; above it the reflected ray is
    /// drawn from a Phong lobe around the mirror direction (glossy reflection).
    pub reflect_roughness: f32,
    /// `k_t`: weight of the refracted ray, `C_transmitted`.
    pub transmit: Color,
    /// Roughness of the refraction (translucency), as `reflect_roughness`.
    pub transmit_roughness: f32,
    /// Index of refraction of the inside relative to the outside.
    pub ior: f32,
    /// Light the surface gives off itself.
    pub emission: Color,
    /// What the transmitted share does where refraction is impossible.
    pub tir: TotalInternalReflection,
    /// Shadow feelers pass through the surface, filtered by `transmit`, instead of stopping there
    /// (POV-Ray's shadows of filtering objects). The classic ray tracer's glass casts full shadows.
    pub transmit_shadows: bool,
    /// The path tracer's scattering model.
    pub model: Model,
    /// Microfacet roughness in `[0, 1]` (first channel of the texture); GGX `alpha = r^2`.
    pub roughness: Texture,
    /// For an anisotropic conductor: the roughness across the surface's `u` direction (along
    /// `dp/dv`), `roughness` being the one along `u`. `None`: isotropic.
    pub roughness_v: Option<Texture>,
    /// The microfacet distribution of a rough conductor, dielectric or plastic.
    pub distribution: microfacet::Distribution,
    /// A tangent-space normal map (`2 rgb - 1`, +z along the normal, +x along increasing u).
    pub normal_map: Option<Texture>,
    /// What the normal map's x and y are scaled by (1: as stored).
    pub normal_scale: f32,
    /// Light passes only in directions on the same side of the bent shading normal as of the
    /// unbent one (Mitsuba's `normalmap`): a map that tilts the normal cannot let light in from
    /// below the surface it decorates. `false`: every direction the bent normal's BSDF passes.
    pub normal_map_mitsuba: bool,
    /// With `normal_map_mitsuba`: a bent normal facing away from the viewer is mirrored about
    /// the unbent one (Mitsuba's `flip_invalid_normals`, on by default).
    pub normal_map_flip: bool,
    /// With `normal_map_mitsuba`: light is dimmed by Estevez et al.'s shadowing term
    /// ([`ClippedBsdf`]; Mitsuba's `use_shadowing_function`, on by default).
    pub normal_map_shadowing: bool,
    /// A bump map: heights whose slope in `(u, v)` tilts the shading normal (Blinn 1978), as
    /// Mitsuba's `bumpmap` reads it (the luminance of the texture, times `bump_scale`).
    pub bump_map: Option<Texture>,
    /// What the bump map's heights are multiplied by.
    pub bump_scale: f32,
    /// What `emission` is multiplied by over the surface (an emissive texture). `None`: 1.
    pub emission_texture: Option<Texture>,
    /// Inside a closed surface of this material, light is absorbed at this rate per unit
    /// length (Beer's law: a path of length `d` inside keeps `exp(-absorption d)`); the path
    /// tracer follows it. `None`: nothing absorbed.
    pub absorption: Option<Color>,
    /// What a dielectric's, thin dielectric's or plastic's specular reflection is multiplied by
    /// (Mitsuba's `specular_reflectance`; physically 1, which `None` means). Only the reflected
    /// light is tinted: what the surface lets through is still `1 - F`.
    pub specular_tint: Option<Texture>,
}

impl Default for Material {
    /// A matte grey.
    fn default() -> Material {
        Material {
            color: Texture::Constant(Color::splat(0.8)),
            ambient: 1.0,
            diffuse: 1.0,
            specular: Color::ZERO,
            shininess: 50.0,
            reflect: Color::ZERO,
            reflect_roughness: 0.0,
            transmit: Color::ZERO,
            transmit_roughness: 0.0,
            ior: 1.5,
            emission: Color::ZERO,
            tir: TotalInternalReflection::Reflect,
            transmit_shadows: false,
            model: Model::Classic,
            roughness: Texture::Constant(Color::ZERO),
            roughness_v: None,
            distribution: microfacet::Distribution::Ggx,
            normal_map: None,
            normal_scale: 1.0,
            normal_map_mitsuba: false,
            normal_map_flip: true,
            normal_map_shadowing: true,
            bump_map: None,
            bump_scale: 1.0,
            emission_texture: None,
            absorption: None,
            specular_tint: None,
        }
    }
}

impl Material {
    /// Whether shading a hit with this material may read the hit's uv: any texture of it that
    /// depends on them, and every model this does not look inside (a two-sided material's
    /// sides, glTF's and the principled model's maps), counted as reading them.
    pub fn reads_uv(&self) -> bool {
        let own = [
            Some(&self.color),
            Some(&self.roughness),
            self.roughness_v.as_ref(),
            self.normal_map.as_ref(),
            self.bump_map.as_ref(),
            self.emission_texture.as_ref(),
            self.specular_tint.as_ref(),
        ];
        let model = !matches!(
            &self.model,
            Model::Classic
                | Model::Diffuse
                | Model::Conductor(_)
                | Model::Dielectric
                | Model::Plastic { .. }
                | Model::ThinDielectric { .. }
        );
        model || own.into_iter().flatten().any(Texture::reads_uv)
    }
}

impl Material {
    /// The shading normal at a hit: `ns` itself, or bent by the normal map. The map's texel
    /// `c` in `[0, 1]^3` is the normal `2 c - 1` in the tangent frame `(T, B, N)`: `N = ns`,
    /// `T` the surface's `dp/du` made perpendicular to it (Gram-Schmidt), `B = N x T` (times
    /// `sign`, -1 where the uv are mirrored, so that `B` follows `dp/dv`). The map's x and y
    /// are scaled by `normal_scale` (glTF's `normalTexture.scale`).
    pub fn shading_normal(&self, ns: Vec3, dpdu: Vec3, sign: f32, tex: &TexCoord) -> Vec3 {
        let Some(map) = &self.normal_map else {
            return ns;
        };
        let mut c = map.eval_at(tex) * 2.0 - Color::ONE;
        c.x *= self.normal_scale;
        c.y *= self.normal_scale;
        let t = (dpdu - ns * ns.dot(dpdu)).normalize_or_zero();
        let t = if t == Vec3::ZERO {
            crate::math::orthonormal_basis(ns).0
        } else {
            t
        };
        let b = ns.cross(t) * sign;
        let n = (t * c.x + b * c.y + ns * c.z).normalize_or_zero();
        if n == Vec3::ZERO || !n.is_finite() {
            ns
        } else {
            n
        }
    }
}

impl Material {
    /// The shading normal a bump map makes, if the material has one. A height field `h` over
    /// the surface moves each point along the normal, `p' = p + h n`; with the derivative of `n`
    /// left out (Mitsuba's choice, which makes a constant offset of `h` change nothing),
    /// `dp'/du = dp/du + n dh/du` and likewise in `v`, where `dp/du` and `dp/dv` are first made
    /// tangent to `n` (the shading normal); the bent normal is `dp'/du x dp'/dv`, normalised and
    /// turned to `ng`'s side. The slopes are central differences over `h = 1e-4` in uv: exact
    /// for a bilinear image (linear across a texel) but within `1e-4` of a texel's edge.
    pub fn bump_normal(
        &self,
        ns: Vec3,
        ng: Vec3,
        dpdu: Vec3,
        dpdv: Vec3,
        tex: &TexCoord,
    ) -> Option<Vec3> {
        let map = self.bump_map.as_ref()?;
        const H: f32 = 1e-4;
        let height = |du: f32, dv: f32| {
            let d = crate::math::Vec2::new(du, dv);
            let at = TexCoord {
                uv: tex.uv + d,
                uv1: tex.uv1 + d,
                color: tex.color,
            };
            crate::math::luminance(map.eval_at(&at))
        };
        let gu = (height(H, 0.0) - height(-H, 0.0)) / (2.0 * H) * self.bump_scale;
        let gv = (height(0.0, H) - height(0.0, -H)) / (2.0 * H) * self.bump_scale;
        let du = dpdu + ns * (gu - ns.dot(dpdu));
        let dv = dpdv + ns * (gv - ns.dot(dpdv));
        let n = du.cross(dv).normalize_or_zero();
        if n == Vec3::ZERO || !n.is_finite() {
            return Some(ns);
        }
        Some(if n.dot(ng) < 0.0 { -n } else { n })
    }

    /// True when the shading normal is bent by a map (normal or bump).
    pub fn bends_normal(&self) -> bool {
        self.normal_map.is_some() || self.bump_map.is_some()
    }
}

impl Material {
    /// The radiance the surface gives off at a point: `emission`, times the emissive texture.
    #[inline]
    pub fn emitted(&self, tex: &TexCoord) -> Color {
        match &self.emission_texture {
            _ if self.emission == Color::ZERO => Color::ZERO,
            None => self.emission,
            Some(t) => self.emission * t.eval_at(tex).max(Color::ZERO),
        }
    }
}

/// The Phong exponent that matches a roughness `r` (Walter et al. 2007: `n = 2 / r^2 - 2`).
pub fn roughness_to_exponent(r: f32) -> f32 {
    let r = r.clamp(1e-3, 1.0);
    (2.0 / (r * r) - 2.0).max(0.0)
}

/// What a path carries through a BSDF (Veach 1997, chapter 5): radiance, on paths from the
/// camera, or importance, on paths from the lights. A BSDF is not symmetric for both: a
/// refraction compresses radiance into a smaller solid angle (`1 / eta^2`, which importance does
/// not have), and a shading normal that differs from the surface's breaks reciprocity, which
/// light paths correct for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TransportMode {
    /// Camera paths: the BSDF as it is.
    Radiance,
    /// Light paths: the adjoint BSDF, at a surface of geometric normal `ng` (either side).
    Importance {
        /// The surface's geometric normal.
        ng: Vec3,
    },
}

/// Veach's correction for light paths where the shading normal `ns` is not the surface's `ng`:
/// `|wo.ns| |wi.ng| / (|wo.ng| |wi.ns|)` (1 where they agree). An adjoint BSDF's
/// `f* |wi.ns|` must be `f |wo.ns|` as seen by the camera path that would have gone the other
/// way; the true projected area is `|wi.ng|`, which this factor puts back.
pub fn shading_correction(wo: Vec3, wi: Vec3, ns: Vec3, ng: Vec3) -> f32 {
    let den = wo.dot(ng).abs() * wi.dot(ns).abs();
    if den == 0.0 {
        return 0.0;
    }
    wo.dot(ns).abs() * wi.dot(ng).abs() / den
}

/// A direction drawn from a BSDF: the direction, `f cos / pdf` (the throughput weight), the pdf
/// (solid angle), and whether it came from a delta lobe (a perfect mirror or refraction).
#[derive(Clone, Copy, Debug)]
pub struct BsdfSample {
    /// The direction drawn (world space, unit).
    pub wi: Vec3,
    /// `f cos / pdf`: what the path's throughput is multiplied by.
    pub weight: Color,
    /// Its solid-angle pdf (for a delta lobe, the lobe's probability).
    pub pdf: f32,
    /// True when it came from a delta lobe (a perfect mirror or refraction).
    pub delta: bool,
    /// For a refraction, the index of the side entered over that of the side left (`n_t / n_i`):
    /// radiance is scaled by `1 / eta^2` in `weight`. 1 for a reflection.
    pub eta: f32,
}

impl BsdfSample {
    /// A reflected direction from a lobe that is not a delta.
    pub fn smooth(wi: Vec3, weight: Color, pdf: f32) -> BsdfSample {
        BsdfSample {
            wi,
            weight,
            pdf,
            delta: false,
            eta: 1.0,
        }
    }

    /// A reflected direction from a delta lobe (`pdf` is then the lobe's probability).
    pub fn delta(wi: Vec3, weight: Color, pdf: f32) -> BsdfSample {
        BsdfSample {
            delta: true,
            ..BsdfSample::smooth(wi, weight, pdf)
        }
    }
}

/// A direction from the (unnormalised) Phong lobe `cos^n` around `axis`.
pub fn phong_direction(axis: Vec3, n: f32, (u, v): (f32, f32)) -> Vec3 {
    let cos_t = u.powf(1.0 / (n + 1.0));
    let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
    let phi = 2.0 * std::f32::consts::PI * v;
    let (t, b) = crate::math::orthonormal_basis(axis);
    (t * (sin_t * phi.cos()) + b * (sin_t * phi.sin()) + axis * cos_t).normalize()
}

/// Exact Fresnel reflectance of unpolarised light at a smooth dielectric boundary, for the cosine
/// `cos_i` of the incident angle and the index ratio `eta = n_i / n_t`: the mean of the s and p
/// reflectances `((n_i cos_i - n_t cos_t) / (n_i cos_i + n_t cos_t))^2` and
/// `((n_t cos_i - n_i cos_t) / (n_t cos_i + n_i cos_t))^2`; 1 past the critical angle.
pub fn fresnel_dielectric(cos_i: f32, eta: f32) -> f32 {
    let cos_i = cos_i.clamp(0.0, 1.0);
    let sin2_t = eta * eta * (1.0 - cos_i * cos_i);
    if sin2_t >= 1.0 {
        return 1.0;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    // with n_i = eta, n_t = 1 (only the ratio matters)
    let rs = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    let rp = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    0.5 * (rs * rs + rp * rp)
}

/// Where a BSDF is evaluated: the shading normal on the side the ray arrives from, the surface
/// coordinates (for textures), and which side of the surface the ray arrives on.
#[derive(Clone, Copy, Debug)]
pub struct ShadingPoint {
    /// Shading normal, on the side the ray arrives from.
    pub n: Vec3,
    /// Surface coordinates (and vertex colour) of the hit, for textures.
    pub tex: TexCoord,
    /// The surface's `dp/du` at the hit: the direction an anisotropic BSDF's tangent follows.
    pub dpdu: Vec3,
    /// True when the ray arrives on the side the geometric normal points to (outside a solid).
    pub front_face: bool,
    /// The shading normal before the material's normal map bent it (on the side the ray
    /// arrives from), where the material asks that light cross neither ([`Material::normal_map_mitsuba`]).
    pub unbent: Option<Vec3>,
}

/// How many levels of two-sided and blend materials may stand above a plain one. A blend of two
/// blends builds and evaluates both, so a shaded hit costs up to `2^levels` BSDFs (256 here); a
/// scene file deeper than this is an error, and a scene built in code deeper than this (or with a
/// cycle) shades black there.
pub const MAX_NESTING: u32 = 8;

/// A BSDF at a shading point, for the path tracer: the closed set of scattering models.
pub enum Bsdf {
    /// The classic material read physically.
    Classic(ClassicBsdf),
    /// Lambertian.
    Diffuse(DiffuseBsdf),
    /// A metal.
    Conductor(ConductorBsdf),
    /// Glass.
    Dielectric(DielectricBsdf),
    /// A diffuse base under a clear coating.
    Plastic(PlasticBsdf),
    /// A thin sheet of glass.
    ThinDielectric(ThinDielectricBsdf),
    /// Diffuse reflection and transmission.
    DiffuseTransmission(DiffuseTransmissionBsdf),
    /// A metal under a clear coat.
    CoatedConductor(CoatedConductorBsdf),
    /// A blend of two.
    Blend(Box<BlendBsdf>),
    /// glTF's metallic-roughness material.
    MetallicRoughness(Box<MetallicRoughnessBsdf>),
    /// Disney's principled BSDF as Mitsuba has it.
    Principled(Box<PrincipledBsdf>),
    /// Another, around a bent normal, passing light only on the unbent normal's side of it too
    /// ([`Material::normal_map_mitsuba`]).
    Clipped(Box<ClippedBsdf>),
}

/// A BSDF around a bent shading normal whose light is cut where a direction is on the other side
/// of the unbent normal: `f(wo, wi) = 0` and `pdf = 0` unless `(wi . n_bent)(wi . n) > 0`, and a
/// sampled direction across it carries nothing (Mitsuba's `normalmap` and `bumpmap`).
///
/// Light that passes is dimmed by Estevez et al.'s shadowing term (Ray Tracing Gems, 2019,
/// chapter 12), which hides the hard terminator a bent normal draws where light grazes the
/// unbent surface: the bent normal is read as a microfacet distribution of
/// `alpha^2 = min(tan^2 theta_b / 8, 1)` around the unbent one (`theta_b` the angle between
/// them), and a direction at `theta` from the unbent normal keeps Smith's
/// `G1 = 2 / (1 + sqrt(1 + alpha^2 tan^2 theta))` of it.
pub struct ClippedBsdf {
    /// The BSDF around the bent normal.
    pub inner: Bsdf,
    /// The unbent shading normal.
    pub unbent: Vec3,
    /// The shadowing term's `alpha^2`.
    alpha2: f32,
}

impl ClippedBsdf {
    /// `inner` around a bent normal, `unbent` the normal before the map bent it.
    /// Without `shadowing`, the light that passes is not dimmed.
    pub fn new(inner: Bsdf, unbent: Vec3, shadowing: bool) -> ClippedBsdf {
        let c2 = inner.normal().dot(unbent).powi(2).max(1e-12);
        ClippedBsdf {
            // (alpha 0: G1 = 1, no shadowing)
            alpha2: if shadowing {
                (0.125 * (1.0 - c2) / c2).clamp(0.0, 1.0)
            } else {
                0.0
            },
            inner,
            unbent,
        }
    }

    /// True when `wi` is on the same side of both normals.
    #[inline]
    fn passes(&self, wi: Vec3) -> bool {
        wi.dot(self.unbent) * wi.dot(self.inner.normal()) > 0.0
    }

    /// The shadowing term `G1` toward `wi`.
    #[inline]
    fn shadowing(&self, wi: Vec3) -> f32 {
        let c2 = wi.dot(self.unbent).powi(2).max(1e-12);
        let tan2 = (1.0 - c2).max(0.0) / c2;
        2.0 / (1.0 + (1.0 + self.alpha2 * tan2).sqrt())
    }
}

impl Bsdf {
    /// The BSDF of material `index` of `materials` at `sp` (two-sided and blend materials refer
    /// to others in the same list).
    pub fn new(materials: &[Material], index: u32, sp: &ShadingPoint) -> Bsdf {
        let inner = Bsdf::nested(materials, index, sp, 0);
        match sp.unbent {
            Some(unbent) => {
                let shadowing = materials
                    .get(index as usize)
                    .is_none_or(|m| m.normal_map_shadowing);
                Bsdf::Clipped(Box::new(ClippedBsdf::new(inner, unbent, shadowing)))
            }
            None => inner,
        }
    }

    fn nested(materials: &[Material], index: u32, sp: &ShadingPoint, depth: u32) -> Bsdf {
        let m = &materials[index as usize];
        let n = sp.n;
        let color = m.color.eval_at(&sp.tex);
        let alpha = || {
            let r = m.roughness.eval_at(&sp.tex).x.clamp(0.0, 1.0);
            r * r
        };
        let dist = |a: f32| microfacet::Microfacet::new(a).with_kind(m.distribution);
        let specular_tint = || {
            m.specular_tint
                .as_ref()
                .map_or(Color::ONE, |t| t.eval_at(&sp.tex).max(Color::ZERO))
        };
        if depth > MAX_NESTING {
            return Bsdf::Diffuse(DiffuseBsdf::new(Color::ZERO, n));
        }
        match &m.model {
            // a classic material with only its Lambertian lobe is the diffuse BSDF (cheaper)
            Model::Classic
                if m.specular == Color::ZERO
                    && m.reflect == Color::ZERO
                    && m.transmit == Color::ZERO =>
            {
                Bsdf::Diffuse(DiffuseBsdf::new(color * m.diffuse, n))
            }
            Model::Classic => {
                let eta = if sp.front_face { 1.0 / m.ior } else { m.ior };
                Bsdf::Classic(ClassicBsdf::new(m, color, n, eta))
            }
            Model::Diffuse => Bsdf::Diffuse(DiffuseBsdf::new(color, n)),
            Model::Conductor(metal) => match &m.roughness_v {
                None => {
                    let mut b = ConductorBsdf::new(*metal, alpha(), color, n);
                    b.dist = b.dist.with_kind(m.distribution);
                    Bsdf::Conductor(b)
                }
                Some(rv) => {
                    let r = rv.eval_at(&sp.tex).x.clamp(0.0, 1.0);
                    let d = microfacet::Microfacet::anisotropic(alpha(), r * r)
                        .with_kind(m.distribution);
                    Bsdf::Conductor(ConductorBsdf::anisotropic(*metal, d, color, n, sp.dpdu))
                }
            },
            Model::Dielectric => {
                let eta = if sp.front_face { m.ior } else { 1.0 / m.ior };
                let mut b = DielectricBsdf::new(eta, alpha(), color, n);
                b.dist = b.dist.with_kind(m.distribution);
                b.reflect_tint = specular_tint();
                Bsdf::Dielectric(b)
            }
            Model::Plastic {
                fdr_inside,
                nonlinear,
                rough,
            } => {
                let a = alpha();
                let mut b = PlasticBsdf::new(color, m.ior, a, *fdr_inside, n).with_coating(
                    dist(a),
                    *nonlinear,
                    rough.clone(),
                );
                b.coat_tint = specular_tint();
                Bsdf::Plastic(b)
            }
            Model::ThinDielectric { eta } => {
                let mut b = ThinDielectricBsdf::new(*eta, color, n);
                b.reflect_tint = specular_tint();
                Bsdf::ThinDielectric(b)
            }
            Model::DiffuseTransmission { transmittance } => Bsdf::DiffuseTransmission(
                DiffuseTransmissionBsdf::new(color, transmittance.eval_at(&sp.tex), n),
            ),
            Model::CoatedConductor {
                metal,
                base_roughness,
            } => {
                let r = base_roughness.eval_at(&sp.tex).x.clamp(0.0, 1.0);
                let base = ConductorBsdf::new(*metal, r * r, color, n);
                Bsdf::CoatedConductor(CoatedConductorBsdf::new(m.ior, alpha(), base, n))
            }
            Model::TwoSided { front, back } => {
                let side = two_sided_pick(*front, *back, sp.front_face);
                Bsdf::nested(materials, side, sp, depth + 1)
            }
            Model::Blend { a, b, weight } => Bsdf::Blend(Box::new(BlendBsdf::new(
                Bsdf::nested(materials, *a, sp, depth + 1),
                Bsdf::nested(materials, *b, sp, depth + 1),
                weight.eval_at(&sp.tex).x,
                n,
            ))),
            Model::MetallicRoughness(maps) => {
                let at = |t: &Texture| t.eval_at(&sp.tex);
                let p = MetalRough {
                    base: color,
                    metallic: at(&maps.metallic).x,
                    roughness: at(&m.roughness).x,
                    ior: m.ior,
                    specular: at(&maps.specular).x,
                    specular_color: at(&maps.specular_color),
                    transmission: at(&maps.transmission).x,
                    volume: maps.volume,
                    clearcoat: at(&maps.clearcoat).x,
                    clearcoat_roughness: at(&maps.clearcoat_roughness).x,
                };
                Bsdf::MetallicRoughness(Box::new(MetallicRoughnessBsdf::new(p, n, sp.front_face)))
            }
            Model::Principled(w) => {
                let at = |k: usize| w[k].eval_at(&sp.tex).x;
                let p = Principled {
                    base: color,
                    roughness: m.roughness.eval_at(&sp.tex).x,
                    anisotropic: at(2),
                    metallic: at(0),
                    spec_trans: at(1),
                    eta: m.ior,
                    spec_tint: at(3),
                    sheen: at(4),
                    sheen_tint: at(5),
                    clearcoat: at(6),
                    clearcoat_gloss: at(7),
                    flatness: at(8),
                };
                Bsdf::Principled(Box::new(PrincipledBsdf::new(p, n, sp.dpdu, sp.front_face)))
            }
        }
    }

    /// True when some lobe is not a delta, so that light sampling can reach it.
    pub fn has_smooth_part(&self) -> bool {
        match self {
            Bsdf::Classic(b) => b.has_smooth_part(),
            Bsdf::Diffuse(_) => true,
            Bsdf::Conductor(b) => !b.is_smooth(),
            Bsdf::Dielectric(b) => !b.is_smooth(),
            Bsdf::Plastic(_) => true,
            Bsdf::ThinDielectric(_) => false,
            Bsdf::DiffuseTransmission(_) => true,
            Bsdf::CoatedConductor(b) => b.has_smooth_part(),
            Bsdf::Blend(b) => b.a.has_smooth_part() || b.b.has_smooth_part(),
            Bsdf::MetallicRoughness(b) => b.has_smooth_part(),
            Bsdf::Principled(_) => true,
            Bsdf::Clipped(c) => c.inner.has_smooth_part(),
        }
    }

    /// False when `sample` ignores its `u_lobe` (a single lobe).
    pub fn has_lobes(&self) -> bool {
        match self {
            Bsdf::Clipped(c) => c.inner.has_lobes(),
            b => !matches!(b, Bsdf::Diffuse(_) | Bsdf::Conductor(_)),
        }
    }

    /// `f(wo, wi)` of the lobes that are not deltas.
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Color {
        match self {
            Bsdf::Classic(b) => b.eval(wo, wi),
            Bsdf::Diffuse(b) => b.eval(wo, wi),
            Bsdf::Conductor(b) => b.eval(wo, wi),
            Bsdf::Dielectric(b) => b.eval(wo, wi),
            Bsdf::Plastic(b) => b.eval(wo, wi),
            Bsdf::ThinDielectric(_) => Color::ZERO,
            Bsdf::DiffuseTransmission(b) => b.eval(wo, wi),
            Bsdf::CoatedConductor(b) => b.eval(wo, wi),
            Bsdf::Blend(b) => b.eval(wo, wi, TransportMode::Radiance),
            Bsdf::MetallicRoughness(b) => b.eval(wo, wi),
            Bsdf::Principled(b) => b.eval(wo, wi),
            Bsdf::Clipped(c) if c.passes(wi) => c.inner.eval(wo, wi) * c.shadowing(wi),
            Bsdf::Clipped(_) => Color::ZERO,
        }
    }

    /// The pdf (solid angle) with which `sample` draws `wi`, for the lobes that are not deltas.
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        match self {
            Bsdf::Classic(b) => b.pdf(wo, wi),
            Bsdf::Diffuse(b) => b.pdf(wo, wi),
            Bsdf::Conductor(b) => b.pdf(wo, wi),
            Bsdf::Dielectric(b) => b.pdf(wo, wi),
            Bsdf::Plastic(b) => b.pdf(wo, wi),
            Bsdf::ThinDielectric(_) => 0.0,
            Bsdf::DiffuseTransmission(b) => b.pdf(wo, wi),
            Bsdf::CoatedConductor(b) => b.pdf(wo, wi),
            Bsdf::Blend(b) => b.pdf(wo, wi),
            Bsdf::MetallicRoughness(b) => b.pdf(wo, wi),
            Bsdf::Principled(b) => b.pdf(wo, wi),
            Bsdf::Clipped(c) if c.passes(wi) => c.inner.pdf(wo, wi),
            Bsdf::Clipped(_) => 0.0,
        }
    }

    /// Draws a direction: `u_lobe` picks a lobe, `u` the direction in it.
    pub fn sample(&self, wo: Vec3, u_lobe: f32, u: (f32, f32)) -> Option<BsdfSample> {
        match self {
            Bsdf::Classic(b) => b.sample(wo, u_lobe, u),
            Bsdf::Diffuse(b) => b.sample(wo, u),
            Bsdf::Conductor(b) => b.sample(wo, u),
            Bsdf::Dielectric(b) => b.sample(wo, u_lobe, u),
            Bsdf::Plastic(b) => b.sample(wo, u_lobe, u),
            Bsdf::ThinDielectric(b) => b.sample(wo, u_lobe),
            Bsdf::DiffuseTransmission(b) => b.sample(wo, u_lobe, u),
            Bsdf::CoatedConductor(b) => b.sample(wo, u_lobe, u),
            Bsdf::Blend(b) => b.sample(wo, u_lobe, u, TransportMode::Radiance),
            Bsdf::MetallicRoughness(b) => b.sample(wo, u_lobe, u),
            Bsdf::Principled(b) => b.sample(wo, u_lobe, u),
            Bsdf::Clipped(c) => c.inner.sample(wo, u_lobe, u).and_then(|mut s| {
                s.weight *= c.shadowing(s.wi);
                c.passes(s.wi).then_some(s)
            }),
        }
    }

    /// The shading normal the BSDF was made around (its `cos theta` is taken against it).
    pub fn normal(&self) -> Vec3 {
        match self {
            Bsdf::Classic(b) => b.normal(),
            Bsdf::Diffuse(b) => b.normal(),
            Bsdf::Conductor(b) => b.normal(),
            Bsdf::Dielectric(b) => b.normal(),
            Bsdf::Plastic(b) => b.normal(),
            Bsdf::ThinDielectric(b) => b.normal(),
            Bsdf::DiffuseTransmission(b) => b.normal(),
            Bsdf::CoatedConductor(b) => b.normal(),
            Bsdf::Blend(b) => b.normal(),
            Bsdf::MetallicRoughness(b) => b.normal(),
            Bsdf::Principled(b) => b.normal(),
            Bsdf::Clipped(c) => c.inner.normal(),
        }
    }

    /// `f(wo, wi)` for a path carrying `mode` ([`TransportMode`]): [`Bsdf::eval`] for
    /// radiance; for importance, its adjoint `f*(wo, wi) = f(wi, wo)`, which for a refraction
    /// lacks radiance's `1 / eta^2` and, where the shading normal is not the surface's, carries
    /// Veach's correction ([`shading_correction`]).
    pub fn eval_mode(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> Color {
        let TransportMode::Importance { ng } = mode else {
            return self.eval(wo, wi);
        };
        match self {
            Bsdf::Blend(b) => b.eval(wo, wi, mode),
            Bsdf::Clipped(c) if c.passes(wi) => c.inner.eval_mode(wo, wi, mode) * c.shadowing(wi),
            Bsdf::Clipped(_) => Color::ZERO,
            _ => {
                let f = self.eval(wo, wi);
                let n = self.normal();
                // a pair on the two sides of the shading normal is a refraction: only glass
                // bends it, and its BTDF has the 1 / eta^2 that importance does not
                let eta2 = match self {
                    Bsdf::Dielectric(b) if wo.dot(n) * wi.dot(n) < 0.0 => b.eta * b.eta,
                    Bsdf::MetallicRoughness(b) if wo.dot(n) * wi.dot(n) < 0.0 => {
                        b.refraction_eta() * b.refraction_eta()
                    }
                    Bsdf::Principled(b) if wo.dot(n) * wi.dot(n) < 0.0 => {
                        b.refraction_eta() * b.refraction_eta()
                    }
                    _ => 1.0,
                };
                f * (eta2 * shading_correction(wo, wi, n, ng))
            }
        }
    }

    /// [`Bsdf::sample`] for a path carrying `mode`: the same direction and pdf; for importance,
    /// the weight of the adjoint ([`Bsdf::eval_mode`]).
    pub fn sample_mode(
        &self,
        wo: Vec3,
        u_lobe: f32,
        u: (f32, f32),
        mode: TransportMode,
    ) -> Option<BsdfSample> {
        let TransportMode::Importance { ng } = mode else {
            return self.sample(wo, u_lobe, u);
        };
        match self {
            Bsdf::Blend(b) => return b.sample(wo, u_lobe, u, mode),
            Bsdf::Clipped(c) => {
                return c.inner.sample_mode(wo, u_lobe, u, mode).and_then(|mut s| {
                    s.weight *= c.shadowing(s.wi);
                    c.passes(s.wi).then_some(s)
                })
            }
            _ => {}
        }
        let mut s = self.sample(wo, u_lobe, u)?;
        // (the sample's eta is what its weight was divided by twice: 1 for a reflection)
        s.weight *= s.eta * s.eta * shading_correction(wo, s.wi, self.normal(), ng);
        Some(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A material reads uv where some texture of it depends on them, however deep, and where
    /// its model is one `reads_uv` does not look inside.
    #[test]
    fn which_materials_read_uv() {
        use crate::texture::Texture;
        let checker = Texture::Checker {
            even: Color::ONE,
            odd: Color::ZERO,
            scale: 1.0,
        };
        let plain = Material::default();
        assert!(!plain.reads_uv());
        assert!(Material {
            color: checker.clone(),
            ..Material::default()
        }
        .reads_uv());
        let mixed = Texture::Mix {
            a: Box::new(Texture::Constant(Color::ONE)),
            b: Box::new(Texture::VertexColor),
            amount: Box::new(Texture::Channel(Box::new(checker.clone()), 0)),
        };
        assert!(Material {
            bump_map: Some(mixed),
            ..Material::default()
        }
        .reads_uv());
        let vertex = Texture::Scale(
            Box::new(Texture::VertexColor),
            Box::new(Texture::Constant(Color::ONE)),
        );
        assert!(!Material {
            color: vertex,
            ..Material::default()
        }
        .reads_uv());
        assert!(Material {
            model: Model::TwoSided { front: 0, back: 0 },
            ..Material::default()
        }
        .reads_uv());
    }
    use crate::math::Vec2;

    #[test]
    fn normal_map_bends_the_normal_in_the_tangent_frame() {
        // a texel for the tangent-space normal (sin 30, 0, cos 30): tilted 30 degrees toward +u
        let (s, c) = (0.5f32, 0.75f32.sqrt());
        let texel = Color::new(0.5 + 0.5 * s, 0.5, 0.5 + 0.5 * c);
        let m = Material {
            normal_map: Some(Texture::Constant(texel)),
            ..Material::default()
        };
        // dp/du need not be perpendicular to the normal: Gram-Schmidt makes it so
        for dpdu in [Vec3::X, Vec3::new(2.0, 0.0, 0.7)] {
            let n = m.shading_normal(Vec3::Z, dpdu, 1.0, &TexCoord::at(Vec2::ZERO));
            assert!((n - Vec3::new(s, 0.0, c)).length() < 2e-3, "{n:?}");
        }
        // +y of the map goes along N x T
        let m = Material {
            normal_map: Some(Texture::Constant(Color::new(
                0.5,
                0.5 + 0.5 * s,
                0.5 + 0.5 * c,
            ))),
            ..Material::default()
        };
        let at = TexCoord::at(Vec2::ZERO);
        let n = m.shading_normal(Vec3::Z, Vec3::X, 1.0, &at);
        assert!((n - Vec3::new(0.0, s, c)).length() < 2e-3, "{n:?}");
        // where the uv are mirrored, +y goes the other way (along dp/dv)
        let n = m.shading_normal(Vec3::Z, Vec3::X, -1.0, &at);
        assert!((n - Vec3::new(0.0, -s, c)).length() < 2e-3, "{n:?}");
        // the scale tilts it further (glTF's normalTexture.scale)
        let scaled = Material {
            normal_scale: 2.0,
            ..m.clone()
        };
        let n = scaled.shading_normal(Vec3::Z, Vec3::X, 1.0, &at);
        assert!(
            (n - Vec3::new(0.0, 2.0 * s, c).normalize()).length() < 2e-3,
            "{n:?}"
        );
        // without a map the normal is kept
        assert_eq!(
            Material::default().shading_normal(Vec3::Y, Vec3::X, 1.0, &at),
            Vec3::Y
        );
    }

    #[test]
    fn roughness_comes_from_the_texture_at_the_hit() {
        // a checker of roughness 0 and 0.5: a mirror on one square, a rough metal on the other
        let m = Material {
            model: Model::Conductor(Metal::preset("gold").unwrap()),
            roughness: Texture::Checker {
                even: Color::ZERO,
                odd: Color::splat(0.5),
                scale: 1.0,
            },
            ..Material::default()
        };
        let at = |u: f32| {
            let sp = ShadingPoint {
                n: Vec3::Z,
                tex: TexCoord::at(Vec2::new(u, 0.5)),
                dpdu: Vec3::X,
                front_face: true,
                unbent: None,
            };
            Bsdf::new(std::slice::from_ref(&m), 0, &sp)
        };
        assert!(!at(0.5).has_smooth_part());
        assert!(at(1.5).has_smooth_part());
    }

    #[test]
    fn a_clipped_bsdf_passes_no_light_across_the_unbent_normal() {
        let m = Material {
            model: Model::Diffuse,
            color: Texture::Constant(Color::splat(0.5)),
            ..Material::default()
        };
        // bent 30 degrees toward +x from the unbent +z
        let bent = Vec3::new(0.5, 0.0, 0.75f32.sqrt());
        let sp = |unbent| ShadingPoint {
            n: bent,
            tex: TexCoord::at(Vec2::ZERO),
            dpdu: Vec3::X,
            front_face: true,
            unbent,
        };
        let plain = Bsdf::new(std::slice::from_ref(&m), 0, &sp(None));
        let clipped = Bsdf::new(std::slice::from_ref(&m), 0, &sp(Some(Vec3::Z)));
        let wo = Vec3::Z;
        // above the bent normal, below the unbent one: the plain BSDF passes it, the clipped not
        let low = Vec3::new(1.0, 0.0, -0.2).normalize();
        assert!(plain.eval(wo, low).x > 0.1 && plain.pdf(wo, low) > 0.0);
        assert_eq!(clipped.eval(wo, low), Color::ZERO);
        assert_eq!(clipped.pdf(wo, low), 0.0);
        // above both: the same pdf, the value dimmed by the shadowing term: alpha^2 =
        // tan^2(30 deg) / 8 = 1/24, and at theta from the unbent normal
        // G1 = 2 / (1 + sqrt(1 + tan^2 theta / 24))
        let high = Vec3::new(0.3, 0.2, 0.9).normalize();
        assert_eq!(clipped.pdf(wo, high), plain.pdf(wo, high));
        let tan2 = (1.0 - high.z * high.z) / (high.z * high.z);
        let g = 2.0 / (1.0 + (1.0 + tan2 / 24.0).sqrt());
        let (c, p) = (clipped.eval(wo, high), plain.eval(wo, high));
        assert!((c.x - p.x * g).abs() < 1e-5 && g < 0.999, "{c} {p} {g}");
        // grazing the unbent surface, it dims more
        let graze = Vec3::new(1.0, 0.0, 0.05).normalize();
        assert!(clipped.eval(wo, graze).x < 0.8 * plain.eval(wo, graze).x);
        // no sample lands below the unbent normal; the others are the plain BSDF's
        for k in 0..1000u32 {
            let u = (
                crate::sampler::uniform(4, k, 0, 0, 0),
                crate::sampler::uniform(4, k, 0, 0, 1),
            );
            let p = plain.sample(wo, 0.5, u).unwrap();
            match clipped.sample(wo, 0.5, u) {
                Some(c) => assert!(c.wi == p.wi && c.wi.z > 0.0 && c.weight.x <= p.weight.x),
                None => assert!(p.wi.z <= 0.0),
            }
        }
    }

    /// A direction on the sphere for `(u, v)` in `[0, 1)^2` (a few fixed ones for the tests).
    fn sphere_dir(u: f32, v: f32) -> Vec3 {
        let z = 1.0 - 2.0 * u;
        let r = (1.0 - z * z).max(0.0).sqrt();
        let phi = 2.0 * std::f32::consts::PI * v;
        Vec3::new(r * phi.cos(), r * phi.sin(), z)
    }

    fn close(a: Color, b: Color, tol: f32) -> bool {
        (a - b).abs().max_element() <= tol * a.abs().max_element().max(b.abs().max_element())
    }

    #[test]
    fn importance_through_glass_is_radiance_the_other_way() {
        // the adjoint of glass seen from outside, f*(o, i), is the radiance BSDF the other way,
        // f(i, o), as the glass seen from inside gives it: for a refraction, f(o, i) eta^2 (the
        // 1 / eta^2 that radiance has and importance does not); a reflection is symmetric
        let mode = TransportMode::Importance { ng: Vec3::Z };
        let glass =
            |eta: f32, n: Vec3| Bsdf::Dielectric(DielectricBsdf::new(eta, 0.09, Color::ONE, n));
        let (outside, inside) = (glass(1.5, Vec3::Z), glass(1.0 / 1.5, -Vec3::Z));
        let mut checked = 0;
        for k in 0..64 {
            let o = sphere_dir(0.5 * (k % 8) as f32 / 8.0 + 0.01, (k / 8) as f32 / 8.0);
            for j in 0..32 {
                let i = sphere_dir((j % 8) as f32 / 8.0 + 0.03, (j / 8) as f32 / 4.0 + 0.1);
                let (a, b) = if i.z > 0.0 {
                    (outside.eval_mode(o, i, mode), outside.eval(i, o))
                } else {
                    (outside.eval_mode(o, i, mode), inside.eval(i, o))
                };
                if a.max_element() > 1e-3 {
                    checked += 1;
                }
                assert!(close(a, b, 1e-3), "{o:?} {i:?}: {a:?} vs {b:?}");
            }
        }
        assert!(checked > 200, "{checked}");
        // radiance is the BSDF itself
        let (o, i) = (
            Vec3::new(0.3, 0.1, 0.9).normalize(),
            Vec3::new(-0.2, 0.0, -1.0).normalize(),
        );
        assert_eq!(
            outside.eval_mode(o, i, TransportMode::Radiance),
            outside.eval(o, i)
        );
        assert!(outside.eval(o, i).x > 0.0);
    }

    #[test]
    fn a_bent_shading_normal_gives_camera_and_light_paths_the_same_measurement() {
        // per unit of the surface's own projected area, what a camera path gathers at a vertex,
        // f(a, b) |b.ns| / |b.ng|, is what the light path going the other way carries,
        // f*(b, a) |a.ns| / |a.ng| (Veach's correction makes the two agree)
        let ng = Vec3::Z;
        let ns = Vec3::new(0.4, 0.0, 1.0).normalize();
        let mode = TransportMode::Importance { ng };
        for bsdf in [
            Bsdf::Diffuse(DiffuseBsdf::new(Color::splat(0.7), ns)),
            Bsdf::Blend(Box::new(BlendBsdf::new(
                Bsdf::Diffuse(DiffuseBsdf::new(Color::splat(0.7), ns)),
                Bsdf::Dielectric(DielectricBsdf::new(1.5, 0.2, Color::ONE, ns)),
                0.4,
                ns,
            ))),
        ] {
            for k in 0..16 {
                for j in 0..16 {
                    let a = sphere_dir(0.45 * k as f32 / 16.0 + 0.02, j as f32 / 16.0);
                    let b = sphere_dir(0.45 * j as f32 / 16.0 + 0.04, k as f32 / 16.0 + 0.3);
                    let camera = bsdf.eval(a, b) * (b.dot(ns).abs() / b.dot(ng).abs());
                    let light = bsdf.eval_mode(b, a, mode) * (a.dot(ns).abs() / a.dot(ng).abs());
                    assert!(
                        close(camera, light, 1e-3),
                        "{a:?} {b:?}: {camera:?} vs {light:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn sampling_for_importance_weighs_by_the_adjoint() {
        // every smooth sample's weight is f* |cos| / pdf, for glass, a blend holding glass, and
        // a diffuse transmitter, with a bent shading normal
        let ng = Vec3::Z;
        let ns = Vec3::new(0.2, -0.1, 1.0).normalize();
        let mode = TransportMode::Importance { ng };
        let bsdfs = [
            Bsdf::Dielectric(DielectricBsdf::new(1.5, 0.2, Color::ONE, ns)),
            Bsdf::Blend(Box::new(BlendBsdf::new(
                Bsdf::DiffuseTransmission(DiffuseTransmissionBsdf::new(
                    Color::splat(0.3),
                    Color::splat(0.5),
                    ns,
                )),
                Bsdf::Dielectric(DielectricBsdf::new(1.33, 0.3, Color::ONE, ns)),
                0.5,
                ns,
            ))),
        ];
        let wo = Vec3::new(0.3, 0.2, 0.9).normalize();
        for bsdf in &bsdfs {
            let mut refracted = 0;
            for k in 0..256 {
                let u = ((k % 16) as f32 / 16.0 + 0.01, (k / 16) as f32 / 16.0 + 0.02);
                let Some(s) = bsdf.sample_mode(wo, (k as f32 * 0.618).fract(), u, mode) else {
                    continue;
                };
                assert!(!s.delta);
                refracted += (s.wi.dot(ns) < 0.0) as u32;
                let want = bsdf.eval_mode(wo, s.wi, mode) * (s.wi.dot(ns).abs() / s.pdf);
                assert!(
                    close(s.weight, want, 2e-3),
                    "{k}: {:?} vs {want:?}",
                    s.weight
                );
            }
            assert!(refracted > 50, "{refracted}");
        }
    }
}
