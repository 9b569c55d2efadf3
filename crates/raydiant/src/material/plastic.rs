//! Plastic: a diffuse base under a clear dielectric coating (Mitsuba's `plastic` and
//! `roughplastic`). The coating reflects `F(cos_o)` specularly (a mirror, or a GGX lobe when
//! rough); what it lets through is scattered by the base of albedo `rho`, bounces between base and
//! coating, and leaves through the coating:
//!
//! `f_diffuse = (1 - F(cos_i)) (1 - F(cos_o)) rho / (pi eta^2 (1 - rho F_dr))`,
//!
//! with `F_dr` the coating's internal diffuse reflectance (the share of light from the base that
//! the coating sends back down, averaged over the hemisphere) summing the inter-reflections as a
//! geometric series, and `1 / eta^2` the compression of radiance inside the coating. At `rho = 1`
//! a smooth plastic reflects everything: `(1 - F_dr_out) = eta^2 (1 - F_dr)`.

use super::diffuse::sample_cosine;
use super::microfacet::{reflect_local, reflection, Frame, Ggx};
use super::{fresnel_dielectric, BsdfSample};
use crate::math::{Color, Vec3};
use std::f32::consts::FRAC_1_PI;

/// Hemispherical average of the Fresnel reflectance, `int_0^1 F(mu) 2 mu dmu`, for light arriving
/// in a medium with index ratio `eta_i / eta_t` (past the critical angle F = 1).
pub fn diffuse_fresnel(eta_ratio: f32) -> f32 {
    let n = 1024;
    (0..n)
        .map(|k| {
            let mu = (k as f32 + 0.5) / n as f32;
            fresnel_dielectric(mu, eta_ratio) * 2.0 * mu / n as f32
        })
        .sum()
}

/// Mitsuba's plastic and roughplastic: a Lambertian base under a dielectric coating.
#[derive(Clone, Debug)]
pub struct PlasticBsdf {
    /// The base's reflectance, each channel in `[0, 1]`.
    pub albedo: Color,
    /// The coating's index over the outside's.
    pub eta: f32,
    /// The coating's microfacet distribution (alpha 0: smooth).
    pub ggx: Ggx,
    /// `F_dr` inside the coating ([`diffuse_fresnel`] of `eta`).
    pub fdr_inside: f32,
    frame: Frame,
}

impl PlasticBsdf {
    /// The shading normal it was made around.
    pub(super) fn normal(&self) -> Vec3 {
        self.frame.n
    }

    /// A plastic of base `albedo`, coating index `eta` and GGX `alpha`, around normal `n`.
    pub fn new(albedo: Color, eta: f32, alpha: f32, fdr_inside: f32, n: Vec3) -> PlasticBsdf {
        PlasticBsdf {
            albedo: albedo.clamp(Color::ZERO, Color::ONE),
            eta,
            ggx: Ggx::new(alpha),
            fdr_inside,
            frame: Frame::new(n),
        }
    }

    /// True when the coating is smooth (its specular lobe is a delta).
    pub fn is_smooth(&self) -> bool {
        self.ggx.is_smooth()
    }

    /// Coating reflectance from outside for the cosine `c`.
    fn fresnel(&self, c: f32) -> f32 {
        fresnel_dielectric(c, 1.0 / self.eta)
    }

    /// Probability of sampling the coating rather than the base, seen from `o`.
    fn p_coat(&self, o: Vec3) -> f32 {
        let f = self.fresnel(o.z);
        let d = (1.0 - f) * self.albedo.max_element();
        if f + d > 0.0 {
            f / (f + d)
        } else {
            1.0
        }
    }

    fn base(&self, o: Vec3, i: Vec3) -> Color {
        let t = (1.0 - self.fresnel(o.z)) * (1.0 - self.fresnel(i.z));
        self.albedo * (t * FRAC_1_PI / (self.eta * self.eta))
            / (Color::ONE - self.albedo * self.fdr_inside)
    }

    /// `f(wo, wi)`: the coating's glossy reflection plus the base seen through it.
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Color {
        let (o, i) = (self.frame.local(wo), self.frame.local(wi));
        if o.z <= 0.0 || i.z <= 0.0 {
            return Color::ZERO;
        }
        let mut f = self.base(o, i);
        if !self.is_smooth() {
            if let Some((spec, _, h)) = reflection(&self.ggx, o, i) {
                f += Color::splat(spec * self.fresnel(o.dot(h)));
            }
        }
        f
    }

    /// The solid-angle pdf of sampling `wi`.
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        let (o, i) = (self.frame.local(wo), self.frame.local(wi));
        if o.z <= 0.0 || i.z <= 0.0 {
            return 0.0;
        }
        let p = self.p_coat(o);
        let mut pdf = (1.0 - p) * i.z * FRAC_1_PI;
        if !self.is_smooth() {
            if let Some((_, spec_pdf, _)) = reflection(&self.ggx, o, i) {
                pdf += p * spec_pdf;
            }
        }
        pdf
    }

    /// Draws a direction: the coating's reflection or the base, chosen by their Fresnel shares.
    pub fn sample(&self, wo: Vec3, u_lobe: f32, u: (f32, f32)) -> Option<BsdfSample> {
        let o = self.frame.local(wo);
        if o.z <= 0.0 {
            return None;
        }
        let p = self.p_coat(o);
        if u_lobe < p && self.is_smooth() {
            return Some(BsdfSample::delta(
                self.frame.world(Vec3::new(-o.x, -o.y, o.z)),
                Color::splat(self.fresnel(o.z) / p),
                p,
            ));
        }
        let i = if u_lobe < p {
            reflect_local(o, self.ggx.sample_visible(o, u))
        } else {
            sample_cosine(u)
        };
        if i.z <= 0.0 {
            return None;
        }
        let wi = self.frame.world(i);
        let pdf = self.pdf(wo, wi);
        if pdf <= 0.0 {
            return None;
        }
        Some(BsdfSample::smooth(wi, self.eval(wo, wi) * (i.z / pdf), pdf))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn diffuse_fresnel_matches_known_values() {
        // from outside glass (1 / 1.5) about 0.092; from inside, 1 - (1 - 0.092) / 1.5^2 = 0.596
        let out = diffuse_fresnel(1.0 / 1.5);
        let inside = diffuse_fresnel(1.5);
        assert!((out - 0.0918).abs() < 2e-3, "{out}");
        assert!(
            (inside - (1.0 - (1.0 - out) / 2.25)).abs() < 2e-3,
            "{inside}"
        );
    }
}
