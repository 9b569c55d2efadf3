//! The physically based reading of the classic (Phong / Whitted) material, so that scenes written
//! for the lecture's ray tracer render under the path tracer too.

use super::microfacet::Frame;
use super::{fresnel_dielectric, phong_direction, roughness_to_exponent, BsdfSample, Material};
use crate::math::{Color, Vec3};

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
    /// The shading normal it was made around.
    pub(super) fn normal(&self) -> Vec3 {
        self.n
    }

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
            Some(BsdfSample::smooth(wi, self.eval(wo, wi) * (cos / pdf), pdf))
        };
        match lobe {
            0 => {
                // cosine-weighted hemisphere
                let l = super::diffuse::sample_cosine(u);
                smooth(Frame::new(self.n).world(l).normalize())
            }
            1 => smooth(phong_direction(
                crate::math::reflect(-wo, self.n),
                self.shininess,
                u,
            )),
            2 => match self.mirror_exponent {
                Some(e) => smooth(phong_direction(crate::math::reflect(-wo, self.n), e, u)),
                None => Some(BsdfSample::delta(
                    crate::math::reflect(-wo, self.n),
                    self.mirror / self.p[2],
                    self.p[2],
                )),
            },
            _ => {
                // smooth dielectric: reflect with the Fresnel reflectance F, refract otherwise
                let cos_i = self.n.dot(wo);
                let f = fresnel_dielectric(cos_i, self.eta);
                if u.0 < f {
                    Some(BsdfSample::delta(
                        crate::math::reflect(-wo, self.n),
                        self.glass / self.p[3],
                        self.p[3] * f,
                    ))
                } else {
                    let t = crate::math::refract(-wo, self.n, self.eta)?.normalize();
                    // radiance is compressed by (n_t / n_i)^2 crossing into the denser side, so
                    // the weight carries (n_i / n_t)^2 = eta^2 (see dielectric.rs)
                    Some(BsdfSample {
                        wi: t,
                        weight: self.glass * (self.eta * self.eta) / self.p[3],
                        pdf: self.p[3] * (1.0 - f),
                        delta: true,
                        eta: 1.0 / self.eta,
                    })
                }
            }
        }
    }
}
