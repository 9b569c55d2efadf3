//! The classic (Phong / Whitted) material: the coefficients of the lecture's
//! `C = C_local + C_reflected + C_transmitted` with `C_local = C_ambient + C_diffuse + C_specular`.

use crate::math::Color;
use crate::texture::Texture;

/// What happens to the transmitted share `k_t` when refraction is impossible (total internal
/// reflection).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TotalInternalReflection {
    /// Physically right: the light that cannot leave is reflected, so `k_t` joins `k_r`.
    Reflect,
    /// As Heckbert's business-card program does: the transmitted term is black.
    Black,
}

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
    pub tir: TotalInternalReflection,
    /// Shadow feelers pass through the surface, filtered by `transmit`, instead of stopping there
    /// (POV-Ray's shadows of filtering objects). The classic ray tracer's glass casts full shadows.
    pub transmit_shadows: bool,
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
        }
    }
}

/// The Phong exponent that matches a roughness `r` (Walter et al. 2007: `n = 2 / r^2 - 2`).
pub fn roughness_to_exponent(r: f32) -> f32 {
    let r = r.clamp(1e-3, 1.0);
    (2.0 / (r * r) - 2.0).max(0.0)
}
