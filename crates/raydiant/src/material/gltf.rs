//! glTF 2.0's metallic-roughness material, as the glTF specification defines its BRDF (its
//! appendix B), with the extensions that change it (`KHR_materials_specular`, `_ior`,
//! `_transmission`, `_volume`, `_clearcoat`). With `F(f0, c) = f0 + (1 - f0) (1 - c)^5`
//! (Schlick) and `spec(a)` the GGX microfacet lobe `D G / (4 |n.o| |n.i|)` of `a = roughness^2`:
//!
//! - metal: `spec(a) F(base_color, o.h)`;
//! - dielectric: `(1 - s max(F_d)) base_color / pi + s F_d spec(a)`, with
//!   `F_d = F(min(((ior - 1) / (ior + 1))^2 specular_color, 1), o.h)` and `s` the specular
//!   weight (`fresnel_mix` of `KHR_materials_specular`: 1 and white without it, so
//!   `f0 = 0.04` at the default ior 1.5);
//! - `material = mix(dielectric, metal, metallic)`;
//! - transmission `T` replaces that share of the dielectric by glass tinted by the base
//!   colour: a refracting boundary of index `ior` when the volume has a thickness
//!   (`KHR_materials_volume`), a thin wall (no bend) when it has none. The glass reflects
//!   and transmits by the exact Fresnel terms (as raydiant's dielectric), not Schlick's;
//! - a clear coat of weight `c` on top: `mix(material, spec(a_c), c F(0.04, n.o))`.
//!
//! Roughness 0 makes a lobe a delta (a mirror, clear glass), sampled apart from the rest.

use super::diffuse::sample_cosine;
use super::microfacet::{reflect_local, reflection, Frame, Microfacet};
use super::{fresnel_dielectric, BsdfSample, DielectricBsdf, ThinDielectricBsdf};
use crate::math::{luminance, Color, Vec3};
use std::f32::consts::FRAC_1_PI;

/// Schlick's Fresnel approximation `f0 + (f90 - f0) (1 - c)^5`.
#[inline]
pub fn schlick(f0: Color, f90: f32, c: f32) -> Color {
    let m = (1.0 - c.clamp(0.0, 1.0)).powi(5);
    f0 + (Color::splat(f90) - f0) * m
}

/// What a glTF material is at one surface point (its factors times its textures).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MetalRough {
    /// Base colour (linear), each channel in `[0, 1]`.
    pub base: Color,
    /// 0 (dielectric) to 1 (metal).
    pub metallic: f32,
    /// Perceptual roughness, 0 to 1 (GGX `alpha = r^2`).
    pub roughness: f32,
    /// Index of refraction (1.5 by default: `f0 = 0.04`).
    pub ior: f32,
    /// `KHR_materials_specular`'s weight of the dielectric's reflection (1 by default).
    pub specular: f32,
    /// `KHR_materials_specular`'s colour of the dielectric's normal reflectance (white).
    pub specular_color: Color,
    /// `KHR_materials_transmission`'s share of the dielectric that is glass.
    pub transmission: f32,
    /// The glass refracts (a volume with a thickness, `KHR_materials_volume`); `false`: a
    /// thin wall.
    pub volume: bool,
    /// `KHR_materials_clearcoat`'s weight.
    pub clearcoat: f32,
    /// The coat's perceptual roughness.
    pub clearcoat_roughness: f32,
}

impl Default for MetalRough {
    /// glTF's defaults: white, metallic 1, roughness 1, and no extension.
    fn default() -> MetalRough {
        MetalRough {
            base: Color::ONE,
            metallic: 1.0,
            roughness: 1.0,
            ior: 1.5,
            specular: 1.0,
            specular_color: Color::ONE,
            transmission: 0.0,
            volume: false,
            clearcoat: 0.0,
            clearcoat_roughness: 0.0,
        }
    }
}

/// The glass under a transmissive material.
#[derive(Clone, Debug)]
enum Glass {
    /// A refracting boundary (with a volume behind it).
    Thick(DielectricBsdf),
    /// A smooth thin wall: straight through.
    Thin(ThinDielectricBsdf),
    /// A rough thin wall: the GGX reflection lobe, its transmitted share mirrored to the far
    /// side (no bend, the blur of the roughness).
    ThinRough {
        ggx: Microfacet,
        eta: f32,
        tint: Color,
    },
}

impl Glass {
    fn is_delta(&self) -> bool {
        match self {
            Glass::Thick(d) => d.is_smooth(),
            Glass::Thin(_) => true,
            Glass::ThinRough { .. } => false,
        }
    }

    /// `f` and pdf of the rough thin wall in local coordinates.
    fn thin_rough(
        ggx: &Microfacet,
        eta: f32,
        tint: Color,
        o: Vec3,
        i: Vec3,
    ) -> Option<(Color, f32)> {
        let m = Vec3::new(i.x, i.y, i.z.abs());
        let (spec, pdf, h) = reflection(ggx, o, m)?;
        let fr = fresnel_dielectric(o.dot(h), 1.0 / eta);
        Some(if i.z > 0.0 {
            (Color::splat(spec * fr), pdf * fr)
        } else {
            (tint * (spec * (1.0 - fr)), pdf * (1.0 - fr))
        })
    }
}

/// The glTF BSDF at a point, in the shading frame.
#[derive(Clone, Debug)]
pub struct MetallicRoughnessBsdf {
    p: MetalRough,
    ggx: Microfacet,
    coat: Microfacet,
    /// The dielectric's normal reflectance.
    f0: Color,
    glass: Option<Glass>,
    frame: Frame,
}

/// The lobes' shares of the light leaving toward `o`, for choosing one to sample.
struct Shares {
    diffuse: f32,
    specular: f32,
    glass: f32,
    coat: f32,
}

impl MetallicRoughnessBsdf {
    /// The BSDF of `p` around shading normal `n`, seen from the side `front_face` says
    /// (for the glass's index).
    pub fn new(p: MetalRough, n: Vec3, front_face: bool) -> MetallicRoughnessBsdf {
        let p = MetalRough {
            base: p.base.clamp(Color::ZERO, Color::ONE),
            metallic: p.metallic.clamp(0.0, 1.0),
            roughness: p.roughness.clamp(0.0, 1.0),
            ior: if p.ior.is_finite() && p.ior >= 1.0 {
                p.ior
            } else {
                1.5
            },
            specular: p.specular.clamp(0.0, 1.0),
            specular_color: p.specular_color.max(Color::ZERO),
            transmission: p.transmission.clamp(0.0, 1.0),
            clearcoat: p.clearcoat.clamp(0.0, 1.0),
            clearcoat_roughness: p.clearcoat_roughness.clamp(0.0, 1.0),
            volume: p.volume,
        };
        let alpha = p.roughness * p.roughness;
        let r0 = ((p.ior - 1.0) / (p.ior + 1.0)).powi(2);
        let glass = (p.transmission > 0.0 && p.metallic < 1.0).then(|| {
            if p.volume {
                let eta = if front_face { p.ior } else { 1.0 / p.ior };
                Glass::Thick(DielectricBsdf::new(eta, alpha, p.base, n))
            } else if Microfacet::new(alpha).is_smooth() {
                Glass::Thin(ThinDielectricBsdf::new(p.ior, p.base, n))
            } else {
                Glass::ThinRough {
                    ggx: Microfacet::new(alpha),
                    eta: p.ior,
                    tint: p.base,
                }
            }
        });
        MetallicRoughnessBsdf {
            ggx: Microfacet::new(alpha),
            coat: Microfacet::new(p.clearcoat_roughness * p.clearcoat_roughness),
            f0: (p.specular_color * r0).min(Color::ONE),
            glass,
            frame: Frame::new(n),
            p,
        }
    }

    /// The shading normal it was made around.
    pub(super) fn normal(&self) -> Vec3 {
        self.frame.n
    }

    /// The index ratio of a refraction through its glass (`n_t / n_i`), 1 where it has none.
    pub(super) fn refraction_eta(&self) -> f32 {
        match &self.glass {
            Some(Glass::Thick(d)) => d.eta,
            _ => 1.0,
        }
    }

    /// The weight of the opaque dielectric, the metal and the glass.
    fn weights(&self) -> (f32, f32, f32) {
        let (m, t) = (self.p.metallic, self.p.transmission);
        let glass = if self.glass.is_some() { t } else { 0.0 };
        ((1.0 - m) * (1.0 - glass), m, (1.0 - m) * glass)
    }

    /// The clear coat's share at `o`: `c F(0.04, n.o)`.
    fn coat_share(&self, o: Vec3) -> f32 {
        if self.p.clearcoat == 0.0 {
            return 0.0;
        }
        self.p.clearcoat * schlick(Color::splat(0.04), 1.0, o.z).x
    }

    fn shares(&self, o: Vec3) -> Shares {
        let (wd, wm, wg) = self.weights();
        let coat = self.coat_share(o);
        let below = 1.0 - coat;
        let fd = schlick(self.f0, 1.0, o.z).max_element() * self.p.specular;
        let fm = luminance(schlick(self.p.base, 1.0, o.z));
        Shares {
            diffuse: below * wd * (1.0 - fd) * luminance(self.p.base).max(0.0),
            specular: below * (wd * fd + wm * fm),
            glass: below * wg,
            coat,
        }
    }

    /// The lobes' probabilities of being sampled, in the order diffuse, specular, glass, coat.
    fn probabilities(&self, o: Vec3) -> [f32; 4] {
        let s = self.shares(o);
        let w = [s.diffuse, s.specular, s.glass, s.coat];
        let sum: f32 = w.iter().sum();
        if !(sum > 0.0) {
            return [1.0, 0.0, 0.0, 0.0];
        }
        w.map(|x| x / sum)
    }

    /// True when some lobe is not a delta.
    pub fn has_smooth_part(&self) -> bool {
        let (wd, wm, wg) = self.weights();
        wd > 0.0
            || (wm > 0.0 && !self.ggx.is_smooth())
            || (wg > 0.0 && self.glass.as_ref().is_some_and(|g| !g.is_delta()))
            || (self.p.clearcoat > 0.0 && !self.coat.is_smooth())
    }

    /// `f(o, i)` of the lobes that are not deltas, in local coordinates.
    fn eval_local(&self, o: Vec3, i: Vec3) -> Color {
        if o.z <= 0.0 || i.z == 0.0 {
            return Color::ZERO;
        }
        let (wd, wm, wg) = self.weights();
        let mut f = Color::ZERO;
        if i.z > 0.0 {
            let h = (o + i).normalize_or_zero();
            let oh = o.dot(h).max(0.0);
            let fd = schlick(self.f0, 1.0, oh) * self.p.specular;
            if wd > 0.0 {
                f += self.p.base * (wd * (1.0 - fd.max_element()) * FRAC_1_PI);
            }
            if !self.ggx.is_smooth() {
                if let Some((spec, _, _)) = reflection(&self.ggx, o, i) {
                    let fm = schlick(self.p.base, 1.0, oh);
                    f += (fd * wd + fm * wm) * spec;
                }
            }
        }
        if wg > 0.0 {
            f += self.glass_eval(o, i) * wg;
        }
        let coat = self.coat_share(o);
        if coat > 0.0 {
            f *= 1.0 - coat;
            if i.z > 0.0 && !self.coat.is_smooth() {
                if let Some((spec, _, _)) = reflection(&self.coat, o, i) {
                    f += Color::splat(coat * spec);
                }
            }
        }
        f
    }

    fn glass_eval(&self, o: Vec3, i: Vec3) -> Color {
        match &self.glass {
            Some(Glass::Thick(d)) => d.eval(self.frame.world(o), self.frame.world(i)),
            Some(Glass::ThinRough { ggx, eta, tint }) => {
                Glass::thin_rough(ggx, *eta, *tint, o, i).map_or(Color::ZERO, |(f, _)| f)
            }
            _ => Color::ZERO,
        }
    }

    fn glass_pdf(&self, o: Vec3, i: Vec3) -> f32 {
        match &self.glass {
            Some(Glass::Thick(d)) => d.pdf(self.frame.world(o), self.frame.world(i)),
            Some(Glass::ThinRough { ggx, eta, tint }) => {
                Glass::thin_rough(ggx, *eta, *tint, o, i).map_or(0.0, |(_, p)| p)
            }
            _ => 0.0,
        }
    }

    /// The solid-angle pdf of sampling local `i` from `o`, over the lobes that are not deltas.
    fn pdf_local(&self, o: Vec3, i: Vec3) -> f32 {
        if o.z <= 0.0 {
            return 0.0;
        }
        let [pd, ps, pg, pc] = self.probabilities(o);
        let mut pdf = 0.0;
        if i.z > 0.0 {
            pdf += pd * i.z * FRAC_1_PI;
            if ps > 0.0 && !self.ggx.is_smooth() {
                pdf += ps * reflection(&self.ggx, o, i).map_or(0.0, |(_, p, _)| p);
            }
            if pc > 0.0 && !self.coat.is_smooth() {
                pdf += pc * reflection(&self.coat, o, i).map_or(0.0, |(_, p, _)| p);
            }
        }
        if pg > 0.0 {
            pdf += pg * self.glass_pdf(o, i);
        }
        pdf
    }

    /// `f(wo, wi)` of the lobes that are not deltas.
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Color {
        self.eval_local(self.frame.local(wo), self.frame.local(wi))
    }

    /// The solid-angle pdf with which `sample` draws `wi` (lobes that are not deltas).
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        self.pdf_local(self.frame.local(wo), self.frame.local(wi))
    }

    /// Draws a direction: `u_lobe` picks a lobe by its share of the light leaving toward
    /// `wo` (and, rescaled, the glass's reflection or transmission), `u` the direction in it.
    pub fn sample(&self, wo: Vec3, u_lobe: f32, u: (f32, f32)) -> Option<BsdfSample> {
        let o = self.frame.local(wo);
        if o.z <= 0.0 {
            return None;
        }
        let p = self.probabilities(o);
        let mut k = 0;
        let mut acc = 0.0;
        while k < 3 && u_lobe >= acc + p[k] {
            acc += p[k];
            k += 1;
        }
        if p[k] <= 0.0 {
            return None;
        }
        let u_rest = ((u_lobe - acc) / p[k]).clamp(0.0, 1.0 - f32::EPSILON);
        let coat = self.coat_share(o);
        let mirror = Vec3::new(-o.x, -o.y, o.z);
        let i = match k {
            0 => sample_cosine(u),
            1 if self.ggx.is_smooth() => {
                // the mirror of the dielectric's and the metal's reflections
                let (wd, wm, _) = self.weights();
                let fd = schlick(self.f0, 1.0, o.z) * self.p.specular;
                let fm = schlick(self.p.base, 1.0, o.z);
                let w = (fd * wd + fm * wm) * ((1.0 - coat) / p[1]);
                return Some(BsdfSample::delta(self.frame.world(mirror), w, p[1]));
            }
            1 => reflect_local(o, self.ggx.sample_normal(o, u)),
            2 => {
                let (_, _, wg) = self.weights();
                let scale = wg * (1.0 - coat) / p[2];
                let s = match self.glass.as_ref()? {
                    Glass::Thick(d) => d.sample(wo, u_rest, u)?,
                    Glass::Thin(t) => t.sample(wo, u_rest)?,
                    Glass::ThinRough { ggx, eta, .. } => {
                        let h = ggx.sample_normal(o, u);
                        let r = reflect_local(o, h);
                        let fr = fresnel_dielectric(o.dot(h), 1.0 / eta);
                        let i = if u_rest < fr {
                            r
                        } else {
                            Vec3::new(r.x, r.y, -r.z)
                        };
                        return self.smooth_sample(o, i);
                    }
                };
                if s.delta {
                    return Some(BsdfSample {
                        weight: s.weight * scale,
                        pdf: s.pdf * p[2],
                        ..s
                    });
                }
                self.frame.local(s.wi)
            }
            _ if self.coat.is_smooth() => {
                return Some(BsdfSample::delta(
                    self.frame.world(mirror),
                    Color::splat(coat / p[3]),
                    p[3],
                ));
            }
            _ => reflect_local(o, self.coat.sample_normal(o, u)),
        };
        self.smooth_sample(o, i)
    }

    /// The sample of local direction `i` drawn from a lobe that is not a delta: every such
    /// lobe's value and pdf.
    fn smooth_sample(&self, o: Vec3, i: Vec3) -> Option<BsdfSample> {
        if i.z == 0.0 || !i.is_finite() {
            return None;
        }
        let pdf = self.pdf_local(o, i);
        if !(pdf > 0.0) {
            return None;
        }
        let f = self.eval_local(o, i);
        let refracted = i.z < 0.0 && matches!(self.glass, Some(Glass::Thick(_)));
        Some(BsdfSample {
            wi: self.frame.world(i).normalize(),
            weight: f * (i.z.abs() / pdf),
            pdf,
            delta: false,
            eta: if refracted {
                self.refraction_eta()
            } else {
                1.0
            },
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Directional albedo by Monte Carlo over the sampled directions, and the same integral by
    /// eval / pdf where the sampler is checked against its own density.
    fn check_sampling(b: &MetallicRoughnessBsdf, wo: Vec3) -> Color {
        let n = 200_000;
        let mut sum = Color::ZERO;
        let mut seed = 1u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 40) as f32) / (1u64 << 24) as f32
        };
        for _ in 0..n {
            let (ul, u1, u2) = (rnd(), rnd(), rnd());
            if let Some(s) = b.sample(wo, ul, (u1, u2)) {
                assert!(s.weight.is_finite() && s.weight.min_element() >= 0.0);
                if !s.delta {
                    // the weight is f cos / pdf of every lobe that could have drawn it
                    let f = b.eval(wo, s.wi);
                    let pdf = b.pdf(wo, s.wi);
                    let w = f * (s.wi.dot(b.normal()).abs() / pdf);
                    assert!(
                        (w - s.weight).abs().max_element() < 1e-3 * (1.0 + w.max_element()),
                        "{w} vs {}",
                        s.weight
                    );
                }
                sum += s.weight;
            }
        }
        sum / n as f32
    }

    #[test]
    fn white_dielectric_at_normal_incidence_reflects_four_percent_and_diffuses_the_rest() {
        // rough 1, metallic 0, white: albedo = diffuse (1 - F) + specular F, close to 1
        // (GGX at roughness 1 loses some energy to single scattering)
        let p = MetalRough {
            metallic: 0.0,
            roughness: 0.5,
            ..MetalRough::default()
        };
        let b = MetallicRoughnessBsdf::new(p, Vec3::Z, true);
        let a = check_sampling(&b, Vec3::Z);
        assert!(a.x > 0.93 && a.x <= 1.0, "{a}");
        // a smooth one: exactly F(1) = 0.04 mirrored and the rest diffuse (0.96 x 1)
        let p = MetalRough {
            roughness: 0.0,
            ..p
        };
        let b = MetallicRoughnessBsdf::new(p, Vec3::Z, true);
        let a = check_sampling(&b, Vec3::Z);
        assert!((a.x - 1.0).abs() < 0.01, "{a}");
    }

    #[test]
    fn a_smooth_metal_reflects_its_base_colour_at_normal_incidence() {
        let p = MetalRough {
            base: Color::new(0.9, 0.6, 0.2),
            roughness: 0.0,
            ..MetalRough::default()
        };
        let b = MetallicRoughnessBsdf::new(p, Vec3::Z, true);
        let s = b.sample(Vec3::Z, 0.5, (0.3, 0.3)).unwrap();
        assert!(s.delta && (s.wi - Vec3::Z).length() < 1e-6);
        assert!(
            (s.weight - p.base).abs().max_element() < 1e-6,
            "{}",
            s.weight
        );
        assert!(!b.has_smooth_part());
        // toward grazing, Schlick's curve rises to white: base + (1 - base) (1 - cos)^5
        let c = 0.2f32;
        let wo = Vec3::new((1.0 - c * c).sqrt(), 0.0, c);
        let s = b.sample(wo, 0.5, (0.3, 0.3)).unwrap();
        let want = p.base + (Color::ONE - p.base) * (1.0 - c).powi(5);
        assert!((s.weight - want).abs().max_element() < 1e-5, "{}", s.weight);
    }

    #[test]
    fn rough_lobes_sample_as_they_evaluate() {
        for p in [
            MetalRough {
                base: Color::new(0.8, 0.3, 0.1),
                metallic: 0.3,
                roughness: 0.4,
                clearcoat: 0.7,
                clearcoat_roughness: 0.2,
                ..MetalRough::default()
            },
            MetalRough {
                metallic: 0.0,
                roughness: 0.3,
                transmission: 0.8,
                volume: true,
                ..MetalRough::default()
            },
            MetalRough {
                metallic: 0.0,
                roughness: 0.3,
                transmission: 1.0,
                ..MetalRough::default()
            },
        ] {
            let b = MetallicRoughnessBsdf::new(p, Vec3::Z, true);
            let a = check_sampling(&b, Vec3::new(0.5, 0.1, 0.86).normalize());
            assert!(a.max_element() <= 1.02, "{p:?}: albedo {a}");
        }
    }

    #[test]
    fn a_clear_thin_wall_passes_what_it_does_not_reflect_tinted() {
        let p = MetalRough {
            base: Color::new(1.0, 0.5, 0.25),
            metallic: 0.0,
            roughness: 0.0,
            transmission: 1.0,
            ..MetalRough::default()
        };
        let b = MetallicRoughnessBsdf::new(p, Vec3::Z, true);
        let wo = Vec3::new(0.3, 0.0, 0.954).normalize();
        let (mut through, n) = (Color::ZERO, 10_000);
        for k in 0..n {
            let s = b
                .sample(wo, (k as f32 + 0.5) / n as f32, (0.5, 0.5))
                .unwrap();
            if s.wi.dot(Vec3::Z) < 0.0 {
                assert!((s.wi + wo).length() < 1e-5, "straight through");
                through += s.weight;
            }
        }
        let t = through / n as f32;
        // two faces reflect about 8%: the rest passes, tinted
        assert!(
            (t.x - 0.92).abs() < 0.02 && (t.y / t.x - 0.5).abs() < 1e-3,
            "{t}"
        );
    }
}
