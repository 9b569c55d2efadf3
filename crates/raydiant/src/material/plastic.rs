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
//!
//! That is the `nonlinear` form. Mitsuba's default, the linear one, divides by `1 - F_dr`
//! instead of `1 - rho F_dr` (it treats the base's colour as the colour after the
//! inter-reflections, so a saturated colour does not deepen).
//!
//! A rough coating lets through less than a smooth one: with [`RoughCoating`] the smooth
//! `1 - F(cos)` become the rough interface's transmittance `T(cos)`, the albedo of its
//! microfacet transmission lobe (less than `1 - R`: light the microfacets mask is lost), and
//! `F_dr` the internal average of its reflection lobe's albedo, tabulated once per material
//! as Mitsuba's `roughplastic` does.

use super::diffuse::sample_cosine;
use super::microfacet::{reflect_local, reflection, Frame, Microfacet};
use super::{fresnel_dielectric, BsdfSample};
use crate::math::{Color, Vec3};
use std::f32::consts::FRAC_1_PI;
use std::sync::Arc;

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

/// Entries of [`RoughCoating`]'s transmittance table, over `cos` from 0 to 1 (Mitsuba's 64).
pub const ROUGH_TABLE: usize = 64;

/// The rough coating's transmittance and internal reflectance, worked out once for one
/// distribution and index.
#[derive(Clone, Debug, PartialEq)]
pub struct RoughCoating {
    /// `T(cos_k)` at `cos_k = k / (ROUGH_TABLE - 1)` (the first at 1e-6).
    pub transmittance: [f32; ROUGH_TABLE],
    /// The internal diffuse reflectance, `2 mean_k(R_inside(cos_k) cos_k)` over the same
    /// cosines (Mitsuba's sum; light from the base meets the interface from inside, where
    /// total internal reflection counts in).
    pub internal: f32,
}

impl RoughCoating {
    /// The tables of the rough interface `dist` between outside and a coating of relative
    /// index `eta`.
    pub fn new(dist: Microfacet, eta: f32) -> RoughCoating {
        let cos = |k: usize| (k as f32 / (ROUGH_TABLE - 1) as f32).max(1e-6);
        let mut transmittance = [0.0; ROUGH_TABLE];
        let mut internal = 0.0;
        for (k, t) in transmittance.iter_mut().enumerate() {
            *t = lobe_albedo(&dist, cos(k), eta, true);
            internal += lobe_albedo(&dist, cos(k), 1.0 / eta, false) * cos(k);
        }
        RoughCoating {
            transmittance,
            internal: 2.0 * internal / ROUGH_TABLE as f32,
        }
    }

    /// `T(cos)`, linear between the table's entries.
    pub fn t(&self, cos: f32) -> f32 {
        let x = cos.clamp(0.0, 1.0) * (ROUGH_TABLE - 1) as f32;
        let k = (x as usize).min(ROUGH_TABLE - 2);
        let w = x - k as f32;
        (1.0 - w) * self.transmittance[k] + w * self.transmittance[k + 1]
    }
}

/// The albedo of a rough dielectric interface of relative index `eta` (the far side's over
/// this side's) for light leaving at cosine `mu`: its reflection lobe's `int F D G / (4 o.z
/// i.z) i.z dw_i`, or (`transmit`) its transmission lobe's integral, light's flux through the
/// interface (without radiance's `1 / eta^2`). Both by the lobe's own sampling on a 64 x 64
/// grid of midpoints: a normal `h` drawn with density `p(h)` carries
/// `F' G(o, i) |o.h| D(h) / (o.z p(h))` to the direction `i` it reflects or refracts `o` to,
/// `F'` being `F(o.h)` or `1 - F(o.h)` (for GGX's visible normals, `F' G1(i)`).
fn lobe_albedo(dist: &Microfacet, mu: f32, eta: f32, transmit: bool) -> f32 {
    let o = Vec3::new((1.0 - mu * mu).max(0.0).sqrt(), 0.0, mu);
    let n = 64;
    let mut sum = 0.0f64;
    for a in 0..n {
        for b in 0..n {
            let u = ((a as f32 + 0.5) / n as f32, (b as f32 + 0.5) / n as f32);
            let h = dist.sample_normal(o, u);
            let oh = o.dot(h);
            let p = dist.pdf_normal(o, h);
            if oh <= 0.0 || p <= 0.0 {
                continue;
            }
            let fr = fresnel_dielectric(oh, 1.0 / eta);
            let (i, share) = if transmit {
                match super::dielectric::refract_local(o, h, eta) {
                    Some(t) => (t.normalize(), 1.0 - fr),
                    None => continue,
                }
            } else {
                (reflect_local(o, h), fr)
            };
            if (i.z > 0.0) == transmit {
                continue; // sent to the wrong side of the surface
            }
            let w = share * dist.g(o, i) * oh * dist.d(h) / (o.z * p);
            sum += f64::from(w);
        }
    }
    (sum / (n * n) as f64).min(1.0) as f32
}

/// Mitsuba's plastic and roughplastic: a Lambertian base under a dielectric coating.
#[derive(Clone, Debug)]
pub struct PlasticBsdf {
    /// The base's reflectance, each channel in `[0, 1]`.
    pub albedo: Color,
    /// The coating's index over the outside's.
    pub eta: f32,
    /// The coating's microfacet distribution (alpha 0: smooth).
    pub dist: Microfacet,
    /// `F_dr` inside the coating ([`diffuse_fresnel`] of `eta`).
    pub fdr_inside: f32,
    /// The inter-reflections' sum divides by `1 - rho F_dr` (true) or `1 - F_dr`.
    pub nonlinear: bool,
    /// A rough coating's tables (`None`: the smooth Fresnel terms).
    pub rough: Option<Arc<RoughCoating>>,
    /// Tints the coating's reflection (1 for a physical coat; Mitsuba's
    /// `specular_reflectance`); what it lets through to the base is `1 - F` still.
    pub coat_tint: Color,
    frame: Frame,
}

impl PlasticBsdf {
    /// The shading normal it was made around.
    pub(super) fn normal(&self) -> Vec3 {
        self.frame.n
    }

    /// A plastic of base `albedo`, coating index `eta` and GGX `alpha`, around normal `n`, in
    /// the nonlinear form with the smooth Fresnel terms.
    pub fn new(albedo: Color, eta: f32, alpha: f32, fdr_inside: f32, n: Vec3) -> PlasticBsdf {
        PlasticBsdf {
            albedo: albedo.clamp(Color::ZERO, Color::ONE),
            eta,
            dist: Microfacet::new(alpha),
            fdr_inside,
            nonlinear: true,
            rough: None,
            coat_tint: Color::ONE,
            frame: Frame::new(n),
        }
    }

    /// The same plastic with coating `dist`, the `nonlinear` form or not, and `rough`'s tables.
    pub fn with_coating(
        self,
        dist: Microfacet,
        nonlinear: bool,
        rough: Option<Arc<RoughCoating>>,
    ) -> PlasticBsdf {
        PlasticBsdf {
            dist,
            nonlinear,
            rough: rough.filter(|_| !dist.is_smooth()),
            ..self
        }
    }

    /// What the coating lets through at cosine `c`: `1 - F(c)`, or the rough `T(c)`.
    fn transmit(&self, c: f32) -> f32 {
        match &self.rough {
            Some(r) => r.t(c),
            None => 1.0 - self.fresnel(c),
        }
    }

    /// True when the coating is smooth (its specular lobe is a delta).
    pub fn is_smooth(&self) -> bool {
        self.dist.is_smooth()
    }

    /// Coating reflectance from outside for the cosine `c`.
    fn fresnel(&self, c: f32) -> f32 {
        fresnel_dielectric(c, 1.0 / self.eta)
    }

    /// Probability of sampling the coating rather than the base, seen from `o`: the coating's
    /// share `F` (or `1 - T` when rough) against the base's `1 - F`, weighted `w` and `1 - w`
    /// with `w = s / (s + mean(rho))`, `s` the coat tint's mean (Mitsuba's choice, which leans
    /// toward the coating: its reflection of a small bright light is what the base's sampling
    /// would find least often).
    fn p_coat(&self, o: Vec3) -> f32 {
        let f = 1.0 - self.transmit(o.z);
        let mean = |c: Color| (c.x + c.y + c.z) / 3.0;
        let s = mean(self.coat_tint);
        let w = if s > 0.0 {
            s / (s + mean(self.albedo))
        } else {
            0.0
        };
        let (c, d) = (f * w, (1.0 - f) * (1.0 - w));
        if c + d > 0.0 {
            c / (c + d)
        } else {
            1.0
        }
    }

    fn base(&self, o: Vec3, i: Vec3) -> Color {
        let t = self.transmit(o.z) * self.transmit(i.z);
        let fdr = self.rough.as_ref().map_or(self.fdr_inside, |r| r.internal);
        let sum = if self.nonlinear {
            Color::ONE - self.albedo * fdr
        } else {
            Color::splat(1.0 - fdr)
        };
        self.albedo * (t * FRAC_1_PI / (self.eta * self.eta)) / sum
    }

    /// `f(wo, wi)`: the coating's glossy reflection plus the base seen through it.
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Color {
        let (o, i) = (self.frame.local(wo), self.frame.local(wi));
        if o.z <= 0.0 || i.z <= 0.0 {
            return Color::ZERO;
        }
        let mut f = self.base(o, i);
        if !self.is_smooth() {
            if let Some((spec, _, h)) = reflection(&self.dist, o, i) {
                f += self.coat_tint * (spec * self.fresnel(o.dot(h)));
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
            if let Some((_, spec_pdf, _)) = reflection(&self.dist, o, i) {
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
                self.coat_tint * (self.fresnel(o.z) / p),
                p,
            ));
        }
        let i = if u_lobe < p {
            reflect_local(o, self.dist.sample_normal(o, u))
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
    use crate::material::microfacet::Distribution;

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

    #[test]
    fn a_rough_coating_passes_less_than_a_smooth_one_and_converges_to_it() {
        let eta = 1.5;
        // nearly smooth: the table is the smooth Fresnel transmittance
        let smooth = RoughCoating::new(Microfacet::new(0.002), eta);
        for mu in [0.2f32, 0.5, 0.9] {
            let want = 1.0 - fresnel_dielectric(mu, 1.0 / eta);
            assert!(
                (smooth.t(mu) - want).abs() < 0.01,
                "{mu}: {} {want}",
                smooth.t(mu)
            );
        }
        assert!(
            (smooth.internal - diffuse_fresnel(eta)).abs() < 0.02,
            "{}",
            smooth.internal
        );
        // rough: what is reflected and what is let through never sum past 1, and at grazing
        // angles the microfacets mask some of it (single scattering loses energy); from
        // inside, rough facets let out some of what a smooth face reflects totally
        for kind in [Distribution::Ggx, Distribution::Beckmann] {
            let d = Microfacet::new(0.6).with_kind(kind);
            let rough = RoughCoating::new(d, eta);
            for mu in [0.05f32, 0.3, 0.6, 0.95] {
                let sum = lobe_albedo(&d, mu, eta, true) + lobe_albedo(&d, mu, eta, false);
                assert!(sum < 1.002, "{kind:?} {mu}: {sum}");
                if mu < 0.1 {
                    assert!(sum < 0.97, "{kind:?} {mu}: {sum}");
                }
            }
            assert!(
                rough.internal < smooth.internal,
                "{kind:?}: {}",
                rough.internal
            );
            assert!(rough.transmittance.iter().all(|t| (0.0..=1.0).contains(t)));
        }
    }

    #[test]
    fn the_linear_form_divides_by_one_minus_f_dr() {
        let n = Vec3::Z;
        let o = Vec3::new(0.3, 0.0, 0.9).normalize();
        let i = Vec3::new(-0.5, 0.2, 0.7).normalize();
        let rho = Color::new(0.9, 0.5, 0.1);
        let fdr = diffuse_fresnel(1.5);
        let nl = PlasticBsdf::new(rho, 1.5, 0.0, fdr, n);
        let lin = nl.clone().with_coating(Microfacet::new(0.0), false, None);
        let (a, b) = (nl.eval(o, i), lin.eval(o, i));
        for k in 0..3 {
            let ratio = b[k] / a[k];
            let want = (1.0 - rho[k] * fdr) / (1.0 - fdr);
            assert!((ratio - want).abs() < 1e-4, "{k}: {ratio} {want}");
        }
    }
}
