//! Disney's principled BSDF (Burley 2012 and 2015) in the form Mitsuba 3's `principled`
//! gives it, so that the same parameters make the same picture. At a point, with
//! `brdf = (1 - metallic)(1 - spec_trans)` and `bsdf = (1 - metallic) spec_trans` the weights
//! of the opaque and the glassy base, and `w(c) = (1 - c)^5` Schlick's weight:
//!
//! - main specular, GGX of `alpha = roughness^2` (stretched to `alpha / a` and `alpha a` along
//!   `dp/du` and across it by `anisotropic`, `a = sqrt(1 - 0.9 anisotropic)`; at least 0.001):
//!   `F D G / (4 cos_o cos_i)`, its Fresnel term
//!   `F = (1 - metallic)(1 - spec_tint) F_d + metallic S(base) + (1 - metallic) spec_tint S(tint R0)`
//!   with `F_d` the exact dielectric Fresnel term of index `eta`, `S(r0) = r0 + (1 - r0) w(o.h)`,
//!   `tint = base / luminance(base)` and `R0 = ((eta - 1) / (eta + 1))^2`; seen from inside,
//!   `F = bsdf F_d`;
//! - specular transmission through the same microfacets, tinted by `sqrt(base)`:
//!   `sqrt(base) bsdf (1 - F_d) D G |o.h| |i.h| / (cos_o cos_i (o.h + eta i.h)^2)` (Walter et
//!   al. 2007, radiance's `1 / eta^2` cancelled against the Jacobian's `eta^2`);
//! - diffuse with retro-reflection, `brdf base / pi (f_d + f_r)`:
//!   `f_d = (1 - w(cos_o) / 2)(1 - w(cos_i) / 2)`,
//!   `f_r = R_r (w_o + w_i + w_o w_i (R_r - 1))`, `R_r = 2 roughness (h.i)^2`, blended by
//!   `flatness` toward Hanrahan and Krueger's flattened subsurface
//!   `1.25 (F_ss (1 / (cos_o + cos_i) - 1/2) + 1/2)`, `F_ss = (1 + (R_r / 2 - 1) w_o)(1 + (R_r / 2 - 1) w_i)`;
//! - sheen, `sheen (1 - metallic) w(h.i) lerp(1, tint, sheen_tint)`;
//! - clear coat, `clearcoat / 4 F_c D_c G_c` with GTR1 normals
//!   `D_c = (a^2 - 1) / (pi ln(a^2) (1 + (a^2 - 1) cos^2))`, `a = lerp(0.1, 0.001, clearcoat_gloss)`,
//!   Smith's GGX masking of roughness 0.25 for `G_c`, and Schlick's `F_c` of `R0 = 0.04`.
//!   (Mitsuba's coat has no `1 / (4 cos_o cos_i)`: its value was found by evaluating the
//!   plugin, and is kept so that the pictures agree.)
//!
//! The diffuse, sheen and coat lobes live on the front side only. Sampling picks the diffuse
//! lobe, the coat or the microfacets with probabilities `brdf`, `clearcoat / 4` and 1
//! (normalised), then within the microfacets reflection or transmission by their Fresnel
//! shares; the weight is the BSDF over the whole mixture's density.

use super::diffuse::sample_cosine;
use super::microfacet::{reflect_local, Frame, Microfacet};
use super::{fresnel_dielectric, BsdfSample};
use crate::math::{Color, Vec3};
use std::f32::consts::{FRAC_1_PI, PI};

/// What the principled BSDF is at one surface point (Mitsuba's parameters, each in `[0, 1]`
/// but `eta`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Principled {
    /// The base colour.
    pub base: Color,
    /// Roughness of the main specular lobes.
    pub roughness: f32,
    /// 0 isotropic, toward 1 stretched along `dp/du`.
    pub anisotropic: f32,
    /// The share that is metal.
    pub metallic: f32,
    /// The share of the dielectric that transmits (glass).
    pub spec_trans: f32,
    /// The index of refraction inside over outside.
    pub eta: f32,
    /// How much of the dielectric's reflection is tinted by the base colour.
    pub spec_tint: f32,
    /// The sheen lobe's weight.
    pub sheen: f32,
    /// How much the sheen is tinted by the base colour.
    pub sheen_tint: f32,
    /// The clear coat's weight.
    pub clearcoat: f32,
    /// The clear coat's gloss: 0 rough (GTR1 `a = 0.1`), 1 sharp (`a = 0.001`).
    pub clearcoat_gloss: f32,
    /// The diffuse lobe blended toward the flattened subsurface approximation.
    pub flatness: f32,
}

impl Default for Principled {
    /// Mitsuba's defaults: base 0.5, roughness 0.5, `specular = 0.5` (`eta` 1.5), the rest 0.
    fn default() -> Principled {
        Principled {
            base: Color::splat(0.5),
            roughness: 0.5,
            anisotropic: 0.0,
            metallic: 0.0,
            spec_trans: 0.0,
            eta: 1.5,
            spec_tint: 0.0,
            sheen: 0.0,
            sheen_tint: 0.0,
            clearcoat: 0.0,
            clearcoat_gloss: 0.0,
            flatness: 0.0,
        }
    }
}

/// The index Mitsuba's `specular` stands for: `R0 = 0.08 specular` is the normal reflectance
/// `((eta - 1) / (eta + 1))^2`, so `eta = 2 / (1 - sqrt(0.08 specular)) - 1`.
pub fn eta_of_specular(specular: f32) -> f32 {
    2.0 / (1.0 - (0.08 * specular).sqrt()) - 1.0
}

/// Schlick's weight `(1 - c)^5`.
#[inline]
fn schlick_weight(c: f32) -> f32 {
    let m = (1.0 - c).clamp(0.0, 1.0);
    let m2 = m * m;
    m2 * m2 * m
}

/// Luminance as Mitsuba takes it of linear sRGB (the Y row of its RGB-to-XYZ matrix).
#[inline]
fn luminance(c: Color) -> f32 {
    0.212671 * c.x + 0.715160 * c.y + 0.072169 * c.z
}

/// The principled BSDF at a point, in the shading frame.
#[derive(Clone, Debug)]
pub struct PrincipledBsdf {
    p: Principled,
    /// The ray arrives from outside.
    front: bool,
    /// The index of the far side over the near: `eta` from outside, `1 / eta` from inside.
    eta_path: f32,
    /// The main specular GGX.
    spec: Microfacet,
    /// The coat's GTR1 `a^2`.
    coat_a2: f32,
    /// The base colour over its luminance (white where it is black): the tint of the
    /// specular and the sheen.
    tint: Color,
    frame: Frame,
}

impl PrincipledBsdf {
    /// The BSDF of `p` around the shading normal `n` (on the ray's side), its anisotropy along
    /// `dpdu`; `front`: the ray arrives from outside.
    pub fn new(p: Principled, n: Vec3, dpdu: Vec3, front: bool) -> PrincipledBsdf {
        let unit = |x: f32| {
            if x.is_finite() {
                x.clamp(0.0, 1.0)
            } else {
                0.0
            }
        };
        let eta = if p.eta.is_finite() && p.eta > 0.0 {
            // (an index of 1 would make transmission a delta: Mitsuba's 1.001)
            if p.eta == 1.0 {
                1.001
            } else {
                p.eta
            }
        } else {
            1.5
        };
        let p = Principled {
            base: p.base.clamp(Color::ZERO, Color::ONE),
            roughness: unit(p.roughness),
            anisotropic: unit(p.anisotropic),
            metallic: unit(p.metallic),
            spec_trans: unit(p.spec_trans),
            eta,
            spec_tint: unit(p.spec_tint),
            sheen: unit(p.sheen),
            sheen_tint: unit(p.sheen_tint),
            clearcoat: unit(p.clearcoat),
            clearcoat_gloss: unit(p.clearcoat_gloss),
            flatness: unit(p.flatness),
        };
        let r2 = p.roughness * p.roughness;
        let spec = if p.anisotropic > 0.0 {
            let a = (1.0 - 0.9 * p.anisotropic).sqrt();
            Microfacet::anisotropic((r2 / a).max(0.001), (r2 * a).max(0.001))
        } else {
            Microfacet::new(r2.max(0.001))
        };
        let a = 0.1 + (0.001 - 0.1) * p.clearcoat_gloss;
        let lum = luminance(p.base);
        let tint = if lum > 0.0 { p.base / lum } else { Color::ONE };
        PrincipledBsdf {
            p,
            front,
            eta_path: if front { eta } else { 1.0 / eta },
            spec,
            coat_a2: a * a,
            tint,
            frame: Frame::with_tangent(n, dpdu),
        }
    }

    /// The shading normal it was made around.
    pub(super) fn normal(&self) -> Vec3 {
        self.frame.n
    }

    /// The index a refraction through it enters over the one it leaves.
    pub fn refraction_eta(&self) -> f32 {
        self.eta_path
    }

    fn brdf(&self) -> f32 {
        (1.0 - self.p.metallic) * (1.0 - self.p.spec_trans)
    }

    fn bsdf(&self) -> f32 {
        (1.0 - self.p.metallic) * self.p.spec_trans
    }

    /// The dielectric's Fresnel term for the cosine `c` to the microfacet, seen from the ray's
    /// side.
    fn f_dielectric(&self, c: f32) -> f32 {
        fresnel_dielectric(c, 1.0 / self.eta_path)
    }

    /// Schlick's approximation `r0 + (1 - r0) w` from outside, its weight `w` of the cosine
    /// `c` (of the transmitted cosine where the inside is the thinner medium).
    fn schlick(&self, r0: Color, c: f32) -> Color {
        let w = if self.p.eta > 1.0 {
            schlick_weight(c.abs())
        } else {
            let cos_t2 = 1.0 - (1.0 - c * c) / (self.p.eta * self.p.eta);
            schlick_weight(cos_t2.max(0.0).sqrt())
        };
        r0 + (Color::ONE - r0) * w
    }

    /// The main specular lobe's Fresnel term (metal, tint and dielectric blended).
    fn f_principled(&self, c: f32, f_d: f32) -> Color {
        if !self.front {
            return Color::splat(self.bsdf() * f_d);
        }
        let (m, st) = (self.p.metallic, self.p.spec_tint);
        let r0 = ((self.p.eta - 1.0) / (self.p.eta + 1.0)).powi(2);
        let mut f = Color::splat((1.0 - m) * (1.0 - st) * f_d);
        if m > 0.0 {
            f += self.schlick(self.p.base, c) * m;
        }
        if st > 0.0 {
            f += self.schlick(self.tint * r0, c) * ((1.0 - m) * st);
        }
        f
    }

    /// The clear coat's GTR1 density of normals `h`.
    fn d_coat(&self, h: Vec3) -> f32 {
        let a2 = self.coat_a2;
        let d = (a2 - 1.0) / (PI * a2.ln() * (1.0 + (a2 - 1.0) * h.z * h.z));
        if d * h.z > 1e-20 {
            d
        } else {
            0.0
        }
    }

    /// Smith's GGX masking of roughness 0.25 of one direction `v` by the microfacet `h`.
    fn g1_coat(v: Vec3, h: Vec3) -> f32 {
        if v.dot(h) * v.z <= 0.0 {
            return 0.0;
        }
        if v.z == 1.0 {
            return 1.0;
        }
        let c2 = v.z * v.z;
        let t2 = (1.0 - c2) / c2;
        2.0 / (1.0 + (1.0 + 0.0625 * t2).sqrt())
    }

    /// The half vector of the pair on `o`'s side, for a reflection or a refraction.
    fn half(&self, o: Vec3, i: Vec3) -> Option<Vec3> {
        let h = if i.z > 0.0 {
            o + i
        } else {
            o + i * self.eta_path
        };
        let h = h.normalize_or_zero();
        if h == Vec3::ZERO || !h.is_finite() {
            return None;
        }
        Some(if h.z < 0.0 { -h } else { h })
    }

    /// The lobes' probabilities: (diffuse, coat, microfacets) summing to 1.
    fn lobe_shares(&self) -> (f32, f32, f32) {
        if !self.front {
            return (0.0, 0.0, 1.0);
        }
        let (d, c) = (self.brdf(), 0.25 * self.p.clearcoat);
        let total = 1.0 + d + c;
        (d / total, c / total, 1.0 / total)
    }

    /// Within the microfacets, the share that reflects for the dielectric Fresnel term `f_d`.
    fn reflect_share(&self, f_d: f32) -> f32 {
        if self.front {
            1.0 - self.bsdf() * (1.0 - f_d)
        } else if self.bsdf() > 0.0 {
            f_d
        } else {
            1.0
        }
    }

    /// `f(o, i)` and its pdf in local coordinates.
    fn eval_pdf(&self, o: Vec3, i: Vec3) -> (Color, f32) {
        if o.z <= 0.0 || i.z == 0.0 || (!self.front && self.bsdf() <= 0.0) {
            return (Color::ZERO, 0.0);
        }
        let Some(h) = self.half(o, i) else {
            return (Color::ZERO, 0.0);
        };
        let reflect = i.z > 0.0;
        let (oh, ih) = (o.dot(h), i.dot(h));
        let compatible = oh > 0.0 && if reflect { ih > 0.0 } else { ih < 0.0 };
        // (a reflection's o.h and i.h are equal but for rounding, which near the critical
        // angle from inside the steep Fresnel term magnifies: their mean keeps f reciprocal)
        let f_d = self.f_dielectric(if reflect { 0.5 * (oh + ih) } else { oh });
        let (p_diffuse, p_coat, p_spec) = self.lobe_shares();
        let p_reflect = p_spec * self.reflect_share(f_d);
        let mut f = Color::ZERO;
        let mut pdf = 0.0;
        if compatible {
            let d = self.spec.d(h);
            let g = self.spec.g1(o) * self.spec.g1(i);
            let vis = self.spec.pdf_normal(o, h);
            if reflect {
                f += self.f_principled(oh, f_d) * (d * g / (4.0 * o.z * i.z));
                let dh = 1.0 / (4.0 * ih);
                pdf += p_reflect * vis * dh;
                if self.front && self.p.clearcoat > 0.0 {
                    let f_c = self.schlick(Color::splat(0.04), oh).x;
                    let d_c = self.d_coat(h);
                    let g_c = Self::g1_coat(o, h) * Self::g1_coat(i, h);
                    f += Color::splat(0.25 * self.p.clearcoat * f_c * d_c * g_c);
                    pdf += p_coat * d_c * h.z * dh;
                }
            } else if self.bsdf() > 0.0 && f_d < 1.0 {
                let denom = oh + self.eta_path * ih;
                let t = self.bsdf() * (1.0 - f_d) * d * g * (oh * ih).abs()
                    / (o.z * i.z.abs() * denom * denom);
                f += self.p.base.map(f32::sqrt) * t;
                let jac = self.eta_path * self.eta_path * ih.abs() / (denom * denom);
                pdf += (p_spec - p_reflect) * vis * jac;
            }
        }
        if reflect && self.front {
            pdf += p_diffuse * i.z * FRAC_1_PI;
            let brdf = self.brdf();
            if brdf > 0.0 {
                let (wo, wi) = (schlick_weight(i.z), schlick_weight(o.z));
                let cos_d = h.dot(i);
                let rr = 2.0 * self.p.roughness * cos_d * cos_d;
                let diffuse = (1.0 - 0.5 * wi) * (1.0 - 0.5 * wo);
                let retro = rr * (wo + wi + wo * wi * (rr - 1.0));
                let mut k = diffuse + retro;
                if self.p.flatness > 0.0 {
                    let f90 = 0.5 * rr;
                    let fss = (1.0 + (f90 - 1.0) * wo) * (1.0 + (f90 - 1.0) * wi);
                    let ss = 1.25 * (fss * (1.0 / (o.z + i.z) - 0.5) + 0.5);
                    k += (ss - k) * self.p.flatness;
                }
                f += self.p.base * (brdf * FRAC_1_PI * k);
                if self.p.sheen > 0.0 && self.p.metallic < 1.0 {
                    let sheen = Color::ONE + (self.tint - Color::ONE) * self.p.sheen_tint;
                    f += sheen
                        * (self.p.sheen * (1.0 - self.p.metallic) * schlick_weight(cos_d.abs()));
                }
            }
        }
        (f, pdf)
    }

    /// `f(wo, wi)`.
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Color {
        self.eval_pdf(self.frame.local(wo), self.frame.local(wi)).0
    }

    /// The solid-angle pdf with which `sample` draws `wi`.
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        self.eval_pdf(self.frame.local(wo), self.frame.local(wi)).1
    }

    /// Draws a direction: `u_lobe` picks the diffuse lobe, the coat or the microfacets (then
    /// their reflection or transmission by the Fresnel shares), `u` the direction in it.
    pub fn sample(&self, wo: Vec3, u_lobe: f32, u: (f32, f32)) -> Option<BsdfSample> {
        let o = self.frame.local(wo);
        if o.z <= 0.0 || (!self.front && self.bsdf() <= 0.0) {
            return None;
        }
        let (p_diffuse, p_coat, p_spec) = self.lobe_shares();
        let i = if u_lobe < p_diffuse {
            sample_cosine(u)
        } else if u_lobe < p_diffuse + p_coat {
            // GTR1: cos^2 = (1 - a2^(1 - u)) / (1 - a2), uniform in azimuth
            let a2 = self.coat_a2;
            let c2 = (1.0 - a2.powf(1.0 - u.1)) / (1.0 - a2);
            let (c, s) = (c2.clamp(0.0, 1.0).sqrt(), (1.0 - c2).clamp(0.0, 1.0).sqrt());
            let phi = 2.0 * PI * u.0;
            let m = Vec3::new(phi.cos() * s, phi.sin() * s, c);
            if o.dot(m) <= 0.0 {
                return None;
            }
            Some(reflect_local(o, m)).filter(|i| i.z > 0.0)?
        } else {
            let m = self.spec.sample_normal(o, u);
            let om = o.dot(m);
            if om <= 0.0 {
                return None;
            }
            let share = self.reflect_share(self.f_dielectric(om));
            let v = (u_lobe - p_diffuse - p_coat) / p_spec;
            // (a microfacet may send a direction to the other side than its lobe's: dropped,
            // as Mitsuba drops it, since the other lobe's density would be read for it)
            if v < share {
                Some(reflect_local(o, m)).filter(|i| i.z > 0.0)?
            } else {
                let t = super::dielectric::refract_local(o, m, self.eta_path)?.normalize();
                Some(t).filter(|i| i.z < 0.0)?
            }
        };
        if i.z == 0.0 || !i.is_finite() {
            return None;
        }
        let (f, pdf) = self.eval_pdf(o, i);
        if !(pdf > 0.0) {
            return None;
        }
        Some(BsdfSample {
            wi: self.frame.world(i),
            weight: f * (i.z.abs() / pdf),
            pdf,
            delta: false,
            eta: if i.z < 0.0 { self.eta_path } else { 1.0 },
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Three parameter sets: a plain rough diffuse-and-specular, everything on the front
    /// (metal, tint, sheen, coat, `specular = 0.7`), and glass (transmission, anisotropy,
    /// coat, flatness).
    fn set(k: usize) -> Principled {
        let d = Principled::default();
        match k {
            0 => Principled {
                base: Color::new(0.8, 0.3, 0.2),
                roughness: 0.4,
                ..d
            },
            1 => Principled {
                base: Color::new(0.2, 0.5, 0.9),
                roughness: 0.3,
                metallic: 0.4,
                spec_tint: 0.6,
                sheen: 0.7,
                sheen_tint: 0.5,
                clearcoat: 0.8,
                clearcoat_gloss: 0.3,
                eta: eta_of_specular(0.7),
                ..d
            },
            _ => Principled {
                base: Color::new(0.9, 0.8, 0.6),
                roughness: 0.25,
                spec_trans: 0.7,
                eta: 1.45,
                anisotropic: 0.5,
                clearcoat: 0.5,
                clearcoat_gloss: 0.9,
                flatness: 0.4,
                ..d
            },
        }
    }

    fn dir(theta: f32, phi: f32) -> Vec3 {
        let (t, p) = (theta.to_radians(), phi.to_radians());
        Vec3::new(t.sin() * p.cos(), t.sin() * p.sin(), t.cos())
    }

    /// Mitsuba 3.9.1's `principled` evaluated from Python (`bsdf.eval` and `bsdf.pdf`, the
    /// shading frame the identity, `si.wi` the first direction, `wo` the second, in degrees of
    /// (theta, phi)): its value carries the cosine of the second direction.
    /// (parameter set, first direction, second direction, value, pdf).
    type Case = (usize, (f32, f32), (f32, f32), [f64; 3], f64);

    #[rustfmt::skip]
    const MITSUBA: &[Case] = &[
        (
            0,
            (30.0, 0.0),
            (40.0, 180.0),
            [2.8746456e-01, 1.6554146e-01, 1.4115682e-01],
            1.1995611e+00,
        ),
        (
            0,
            (10.0, 20.0),
            (70.0, 200.0),
            [8.8014260e-02, 3.3785090e-02, 2.2939257e-02],
            6.8703800e-02,
        ),
        (
            0,
            (60.0, 90.0),
            (20.0, 250.0),
            [2.4691498e-01, 9.7467616e-02, 6.7578144e-02],
            2.3555364e-01,
        ),
        (
            0,
            (45.0, 0.0),
            (45.0, 0.0),
            [1.8072891e-01, 6.8043791e-02, 4.5506768e-02],
            1.1798287e-01,
        ),
        (0, (35.0, 10.0), (150.0, 200.0), [0.0, 0.0, 0.0], 0.0),
        (
            0,
            (80.0, 0.0),
            (80.0, 180.0),
            [5.0550423e+00, 5.0366111e+00, 5.0329251e+00],
            7.6440673e+00,
        ),
        (
            1,
            (30.0, 0.0),
            (40.0, 180.0),
            [3.7138027e-01, 8.1934583e-01, 1.4166330e+00],
            1.9329368e+00,
        ),
        (
            1,
            (10.0, 20.0),
            (70.0, 200.0),
            [1.4512463e-02, 3.5090666e-02, 6.2528268e-02],
            4.9217578e-02,
        ),
        (
            1,
            (60.0, 90.0),
            (20.0, 250.0),
            [4.6208609e-02, 1.0892597e-01, 1.9254909e-01],
            1.5237334e-01,
        ),
        (
            1,
            (45.0, 0.0),
            (45.0, 0.0),
            [2.8037354e-02, 6.9044344e-02, 1.2372032e-01],
            7.9347342e-02,
        ),
        (
            1,
            (80.0, 0.0),
            (80.0, 180.0),
            [2.2431915e+01, 2.6553574e+01, 3.2049118e+01],
            3.1563175e+01,
        ),
        (
            2,
            (30.0, 0.0),
            (40.0, 180.0),
            [2.7892929e-01, 2.7229992e-01, 2.5904113e-01],
            1.4365424e+00,
        ),
        (
            2,
            (10.0, 20.0),
            (70.0, 200.0),
            [2.8479798e-02, 2.5382916e-02, 1.9189151e-02],
            2.8711526e-02,
        ),
        (
            2,
            (60.0, 90.0),
            (20.0, 250.0),
            [7.7663258e-02, 6.9220021e-02, 5.2333537e-02],
            7.2758995e-02,
        ),
        (
            2,
            (45.0, 0.0),
            (45.0, 0.0),
            [5.8362551e-02, 5.1926062e-02, 3.9053086e-02],
            4.9776338e-02,
        ),
        (
            2,
            (35.0, 10.0),
            (150.0, 200.0),
            [8.3938882e-02, 7.9138331e-02, 6.8535812e-02],
            1.3061675e-01,
        ),
        (
            2,
            (140.0, 30.0),
            (160.0, 200.0),
            [8.2801934e-03, 8.2801934e-03, 8.2801934e-03],
            1.1831404e-02,
        ),
        (
            2,
            (140.0, 30.0),
            (20.0, 200.0),
            [3.1600592e-03, 2.9793323e-03, 2.5801777e-03],
            2.2637777e-03,
        ),
        (
            2,
            (80.0, 0.0),
            (80.0, 180.0),
            [4.1377949e+01, 4.1376125e+01, 4.1372475e+01],
            8.1566216e+01,
        ),
    ];

    #[test]
    fn the_value_and_pdf_are_mitsubas() {
        for &(k, a, b, value, pdf) in MITSUBA {
            let (wo, wi) = (dir(a.0, a.1), dir(b.0, b.1));
            // raydiant's normal is on the ray's side: from inside, the flipped one
            let front = wo.z > 0.0;
            let n = if front { Vec3::Z } else { -Vec3::Z };
            let bsdf = PrincipledBsdf::new(set(k), n, Vec3::X, front);
            let got = bsdf.eval(wo, wi) * wi.z.abs();
            let want = Color::from(value.map(|v| v as f32));
            let pdf = pdf as f32;
            assert!(
                (got - want).abs().max_element() <= 2e-4 * want.max_element().max(1e-3),
                "{k} {a:?} {b:?}: {got} against Mitsuba's {want}"
            );
            if want != Color::ZERO {
                let p = bsdf.pdf(wo, wi);
                assert!(
                    (p - pdf).abs() <= 2e-4 * pdf,
                    "{k} {a:?} {b:?}: pdf {p} against {pdf}"
                );
            }
        }
    }
}
