//! A conductor under a clear dielectric coat (lacquered brass, a car's clear coat over metal
//! flakes): the coat reflects `F(cos_o)` specularly, a mirror or a GGX lobe of its own roughness;
//! what it lets in is reflected by the metal and leaves through the coat again:
//!
//! `f = f_coat + (1 - F(cos_o)) (1 - F(cos_i)) f_metal`.
//!
//! This is the first-order layered model (as a renderer's clear-coat lobe is): the metal is
//! seen at the outside angles, and the light that the coat sends back down to the metal for a
//! second pass is not counted. pbrt-v4's `coatedconductor` follows the light through the layers
//! by a random walk instead; for a smooth coat of index 1.5 over a bright metal the second pass
//! adds `R_metal F / (1 - R_metal F)`, about 4% at normal incidence.

use super::conductor::ConductorBsdf;
use super::microfacet::{reflect_local, reflection, Frame, Microfacet};
use super::{fresnel_dielectric, BsdfSample};
use crate::math::{Color, Vec3};

/// A conductor `base` under a coat of index `eta` and GGX roughness `coat`.
#[derive(Clone, Debug)]
pub struct CoatedConductorBsdf {
    /// The coat's index over the outside's.
    pub eta: f32,
    /// The coat's microfacet distribution (alpha 0: smooth).
    pub coat: Microfacet,
    /// The metal under it.
    pub base: ConductorBsdf,
    frame: Frame,
}

impl CoatedConductorBsdf {
    /// The shading normal it was made around.
    pub(super) fn normal(&self) -> Vec3 {
        self.frame.n
    }

    /// A coat of index `eta` and GGX `alpha` over `base`, around the shading normal `n`.
    pub fn new(eta: f32, alpha: f32, base: ConductorBsdf, n: Vec3) -> CoatedConductorBsdf {
        CoatedConductorBsdf {
            eta,
            coat: Microfacet::new(alpha),
            base,
            frame: Frame::new(n),
        }
    }

    /// True when some lobe is not a delta.
    pub fn has_smooth_part(&self) -> bool {
        !self.coat.is_smooth() || !self.base.is_smooth()
    }

    /// The coat's reflectance from outside for the cosine `c`.
    fn fresnel(&self, c: f32) -> f32 {
        fresnel_dielectric(c, 1.0 / self.eta)
    }

    /// The probability of drawing the coat's lobe rather than the metal's, seen from `o`.
    fn p_coat(&self, o: Vec3) -> f32 {
        let f = self.fresnel(o.z);
        let through = (1.0 - f) * (1.0 - f) * self.base.tint.max_element();
        if f + through > 0.0 {
            (f / (f + through)).clamp(0.05, 0.95)
        } else {
            1.0
        }
    }

    /// `f(wo, wi)` of the lobes that are not deltas.
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Color {
        let (o, i) = (self.frame.local(wo), self.frame.local(wi));
        if o.z <= 0.0 || i.z <= 0.0 {
            return Color::ZERO;
        }
        let mut f =
            self.base.eval(wo, wi) * ((1.0 - self.fresnel(o.z)) * (1.0 - self.fresnel(i.z)));
        if !self.coat.is_smooth() {
            if let Some((spec, _, h)) = reflection(&self.coat, o, i) {
                f += Color::splat(spec * self.fresnel(o.dot(h)));
            }
        }
        f
    }

    /// The solid-angle pdf of drawing `wi`, for the lobes that are not deltas.
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        let (o, i) = (self.frame.local(wo), self.frame.local(wi));
        if o.z <= 0.0 || i.z <= 0.0 {
            return 0.0;
        }
        let p = self.p_coat(o);
        let mut pdf = (1.0 - p) * self.base.pdf(wo, wi);
        if !self.coat.is_smooth() {
            if let Some((_, spec_pdf, _)) = reflection(&self.coat, o, i) {
                pdf += p * spec_pdf;
            }
        }
        pdf
    }

    /// Draws the coat's reflection or the metal's, chosen by `u_lobe`.
    pub fn sample(&self, wo: Vec3, u_lobe: f32, u: (f32, f32)) -> Option<BsdfSample> {
        let o = self.frame.local(wo);
        if o.z <= 0.0 {
            return None;
        }
        let p = self.p_coat(o);
        let i = if u_lobe < p {
            if self.coat.is_smooth() {
                let wi = self.frame.world(Vec3::new(-o.x, -o.y, o.z));
                return Some(BsdfSample::delta(
                    wi,
                    Color::splat(self.fresnel(o.z) / p),
                    p,
                ));
            }
            reflect_local(o, self.coat.sample_normal(o, u))
        } else {
            let s = self.base.sample(wo, u)?;
            if s.delta {
                // the metal's mirror: seen through the coat at the same angle both ways
                let t = 1.0 - self.fresnel(o.z);
                return Some(BsdfSample::delta(
                    s.wi,
                    s.weight * (t * t / (1.0 - p)),
                    1.0 - p,
                ));
            }
            self.frame.local(s.wi)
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
