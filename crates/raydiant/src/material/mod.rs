//! Materials. The classic (Phong / Whitted) material: the coefficients of the lecture's
//! `C = C_local + C_reflected + C_transmitted` with `C_local = C_ambient + C_diffuse + C_specular`.

pub mod conductor;

use crate::math::{Color, Vec3};
use crate::texture::Texture;
pub use conductor::{ConductorBsdf, Metal};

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
    /// A metal, for the path tracer: its complex index and GGX roughness `alpha` (replaces the
    /// classic lobes; the Whitted integrator sees it as a mirror of its normal-incidence colour).
    pub conductor: Option<(Metal, f32)>,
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
            conductor: None,
        }
    }
}

/// The Phong exponent that matches a roughness `r` (Walter et al. 2007: `n = 2 / r^2 - 2`).
pub fn roughness_to_exponent(r: f32) -> f32 {
    let r = r.clamp(1e-3, 1.0);
    (2.0 / (r * r) - 2.0).max(0.0)
}

/// Relative luminance of linear sRGB (Rec. 709 weights).
#[inline]
pub fn luminance(c: Color) -> f32 {
    0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z
}

/// A direction drawn from a BSDF: the direction, `f cos / pdf` (the throughput weight), the pdf
/// (solid angle), and whether it came from a delta lobe (a perfect mirror or refraction).
#[derive(Clone, Copy, Debug)]
pub struct BsdfSample {
    pub wi: Vec3,
    pub weight: Color,
    pub pdf: f32,
    pub delta: bool,
}

/// The physically based reading of a classic material, for the path tracer: an energy-conserving
/// mixture of a Lambertian lobe (`k_d color / pi`), a normalised Phong highlight
/// (`k_s (p + 2) / (2 pi) cos^p`), a mirror (`k_r`, a delta lobe, or a normalised Phong lobe of
/// the roughness' exponent) and a smooth dielectric (`k_t`, split by the exact Fresnel
/// reflectance). When the lobes' weights add up to more than 1 they are scaled down to 1.
pub struct ClassicBsdf {
    n: Vec3,
    eta: f32,
    diffuse: Color,
    specular: Color,
    shininess: f32,
    mirror: Color,
    mirror_exponent: Option<f32>,
    glass: Color,
    /// Probabilities of picking each lobe when sampling, in the order above.
    p: [f32; 4],
}

impl ClassicBsdf {
    /// `n` is the shading normal on the side the ray arrives from; `eta` the ratio of indices
    /// (outside over inside, as `refract` takes it) for that side.
    pub fn new(m: &Material, color: Color, n: Vec3, eta: f32) -> ClassicBsdf {
        let mut diffuse = (color * m.diffuse).clamp(Color::ZERO, Color::ONE);
        let mut specular = m.specular;
        let mut mirror = m.reflect;
        let mut glass = m.transmit;
        let total = (diffuse + specular + mirror + glass).max_element();
        if total > 1.0 {
            let s = 1.0 / total;
            diffuse *= s;
            specular *= s;
            mirror *= s;
            glass *= s;
        }
        let w = [diffuse, specular, mirror, glass].map(|c| c.max_element());
        let sum: f32 = w.iter().sum();
        let p = if sum > 0.0 {
            w.map(|x| x / sum)
        } else {
            [0.0; 4]
        };
        ClassicBsdf {
            n,
            eta,
            diffuse,
            specular,
            shininess: m.shininess,
            mirror,
            mirror_exponent: (m.reflect_roughness > 0.0)
                .then(|| roughness_to_exponent(m.reflect_roughness)),
            glass,
            p,
        }
    }

    /// True when some lobe is not a delta, so that light sampling can reach it.
    pub fn has_smooth_part(&self) -> bool {
        self.p[0] > 0.0 || self.p[1] > 0.0 || (self.p[2] > 0.0 && self.mirror_exponent.is_some())
    }

    /// Normalised Phong lobe around the mirror direction of `wo`: value and pdf.
    fn phong(&self, wo: Vec3, wi: Vec3, exponent: f32) -> (f32, f32) {
        let r = crate::math::reflect(-wo, self.n);
        let c = r.dot(wi).max(0.0);
        let lobe = c.powf(exponent) * (exponent + 2.0) / (2.0 * std::f32::consts::PI);
        let pdf = c.powf(exponent) * (exponent + 1.0) / (2.0 * std::f32::consts::PI);
        (lobe, pdf)
    }

    /// `f(wo, wi)` of the lobes that are not deltas.
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Color {
        if self.n.dot(wi) <= 0.0 || self.n.dot(wo) <= 0.0 {
            return Color::ZERO;
        }
        let mut f = self.diffuse * std::f32::consts::FRAC_1_PI;
        if self.p[1] > 0.0 {
            f += self.specular * self.phong(wo, wi, self.shininess).0;
        }
        if let (true, Some(e)) = (self.p[2] > 0.0, self.mirror_exponent) {
            f += self.mirror * self.phong(wo, wi, e).0;
        }
        f
    }

    /// The pdf (solid angle) with which `sample` draws `wi`, for the lobes that are not deltas.
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        let cos = self.n.dot(wi);
        if cos <= 0.0 || self.n.dot(wo) <= 0.0 {
            return 0.0;
        }
        let mut pdf = self.p[0] * cos * std::f32::consts::FRAC_1_PI;
        if self.p[1] > 0.0 {
            pdf += self.p[1] * self.phong(wo, wi, self.shininess).1;
        }
        if let (true, Some(e)) = (self.p[2] > 0.0, self.mirror_exponent) {
            pdf += self.p[2] * self.phong(wo, wi, e).1;
        }
        pdf
    }

    /// Draws a direction: a lobe by `u_lobe`, then a direction in it by `u`.
    pub fn sample(&self, wo: Vec3, u_lobe: f32, u: (f32, f32)) -> Option<BsdfSample> {
        let cdf = [
            self.p[0],
            self.p[0] + self.p[1],
            self.p[0] + self.p[1] + self.p[2],
        ];
        let lobe = if u_lobe < cdf[0] {
            0
        } else if u_lobe < cdf[1] {
            1
        } else if u_lobe < cdf[2] {
            2
        } else if self.p[3] > 0.0 {
            3
        } else {
            return None;
        };
        let smooth = |wi: Vec3| -> Option<BsdfSample> {
            let pdf = self.pdf(wo, wi);
            let cos = self.n.dot(wi);
            if pdf <= 0.0 || cos <= 0.0 {
                return None;
            }
            Some(BsdfSample {
                wi,
                weight: self.eval(wo, wi) * (cos / pdf),
                pdf,
                delta: false,
            })
        };
        match lobe {
            0 => {
                // cosine-weighted hemisphere: Malley's method, a disk point lifted to the hemisphere
                let (x, y) = crate::math::concentric_disk(u.0, u.1);
                let z = (1.0 - x * x - y * y).max(0.0).sqrt();
                let (t, b) = crate::math::orthonormal_basis(self.n);
                smooth((t * x + b * y + self.n * z).normalize())
            }
            1 => smooth(phong_direction(
                crate::math::reflect(-wo, self.n),
                self.shininess,
                u,
            )),
            2 => match self.mirror_exponent {
                Some(e) => smooth(phong_direction(crate::math::reflect(-wo, self.n), e, u)),
                None => Some(BsdfSample {
                    wi: crate::math::reflect(-wo, self.n),
                    weight: self.mirror / self.p[2],
                    pdf: self.p[2],
                    delta: true,
                }),
            },
            _ => {
                // smooth dielectric: reflect with the Fresnel reflectance F, refract otherwise
                let cos_i = self.n.dot(wo);
                let f = fresnel_dielectric(cos_i, self.eta);
                if u.0 < f {
                    Some(BsdfSample {
                        wi: crate::math::reflect(-wo, self.n),
                        weight: self.glass / self.p[3],
                        pdf: self.p[3] * f,
                        delta: true,
                    })
                } else {
                    let t = crate::math::refract(-wo, self.n, self.eta)?.normalize();
                    // (radiance scales by eta^2 across the boundary; entering and leaving a
                    // closed object cancel, so the factor is left out)
                    Some(BsdfSample {
                        wi: t,
                        weight: self.glass / self.p[3],
                        pdf: self.p[3] * (1.0 - f),
                        delta: true,
                    })
                }
            }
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

/// A BSDF at a shading point, for the path tracer: the closed set of scattering models.
pub enum Bsdf {
    Classic(ClassicBsdf),
    Conductor(ConductorBsdf),
}

impl Bsdf {
    /// The BSDF of material `m` with colour `color` at a point with shading normal `n` (on the side
    /// the ray arrives from) and index ratio `eta`.
    pub fn new(m: &Material, color: Color, n: Vec3, eta: f32) -> Bsdf {
        match m.conductor {
            Some((metal, alpha)) => Bsdf::Conductor(ConductorBsdf::new(metal, alpha, color, n)),
            None => Bsdf::Classic(ClassicBsdf::new(m, color, n, eta)),
        }
    }

    pub fn has_smooth_part(&self) -> bool {
        match self {
            Bsdf::Classic(b) => b.has_smooth_part(),
            Bsdf::Conductor(b) => !b.is_smooth(),
        }
    }

    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Color {
        match self {
            Bsdf::Classic(b) => b.eval(wo, wi),
            Bsdf::Conductor(b) => b.eval(wo, wi),
        }
    }

    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        match self {
            Bsdf::Classic(b) => b.pdf(wo, wi),
            Bsdf::Conductor(b) => b.pdf(wo, wi),
        }
    }

    pub fn sample(&self, wo: Vec3, u_lobe: f32, u: (f32, f32)) -> Option<BsdfSample> {
        match self {
            Bsdf::Classic(b) => b.sample(wo, u_lobe, u),
            Bsdf::Conductor(b) => b.sample(wo, u).map(|(wi, weight, pdf, delta)| BsdfSample {
                wi,
                weight,
                pdf,
                delta,
            }),
        }
    }
}
