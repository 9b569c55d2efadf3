//! Dielectrics (glass, water): light is reflected with the exact Fresnel reflectance and refracted
//! otherwise, through a smooth surface (two delta lobes) or a rough one (Walter et al. 2007,
//! "Microfacet models for refraction through rough surfaces", with GGX and visible-normal
//! sampling). Past the critical angle everything is reflected (total internal reflection).
//!
//! Radiance crossing into a denser medium is compressed into a smaller solid angle: the BTDF
//! carries `1 / eta^2` (`eta = n_t / n_i`, pbrt's and Mitsuba's convention for radiance), which
//! cancels for a path that enters and leaves a closed object.

use super::microfacet::{reflect_local, Frame, Microfacet};
use super::{fresnel_dielectric, BsdfSample};
use crate::math::{Color, Vec3};

/// A dielectric boundary seen from one side: `eta` is the index of the far side over that of the
/// side the light leaves toward (`n_t / n_i` for `wo`'s side), `tint` colours what is transmitted.
#[derive(Clone, Debug)]
pub struct DielectricBsdf {
    /// Index of refraction inside over outside, as the ray sees it.
    pub eta: f32,
    /// The microfacet distribution (alpha 0: smooth glass).
    pub dist: Microfacet,
    /// Tints the transmitted light.
    pub tint: Color,
    /// Tints the reflected light (1 for physical glass; Mitsuba's `specular_reflectance`).
    pub reflect_tint: Color,
    frame: Frame,
}

/// Refraction of local `o` (pointing away from the surface, on the side `h` points to) through a
/// microfacet of normal `h`, with `eta = n_t / n_i`: Snell's law `sin_t = sin_i / eta`, so
/// `t = -o / eta + h (cos_i / eta - cos_t)`. `None` past the critical angle.
pub fn refract_local(o: Vec3, h: Vec3, eta: f32) -> Option<Vec3> {
    let cos_i = o.dot(h);
    let sin2_t = (1.0 - cos_i * cos_i).max(0.0) / (eta * eta);
    if sin2_t >= 1.0 {
        return None;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    Some(-o / eta + h * (cos_i / eta - cos_t))
}

impl DielectricBsdf {
    /// The shading normal it was made around.
    pub(super) fn normal(&self) -> Vec3 {
        self.frame.n
    }

    /// `n` is the shading normal on `wo`'s side, `eta = n_t / n_i` for that side.
    pub fn new(eta: f32, alpha: f32, tint: Color, n: Vec3) -> DielectricBsdf {
        DielectricBsdf {
            eta,
            dist: Microfacet::new(alpha),
            tint,
            reflect_tint: Color::ONE,
            frame: Frame::new(n),
        }
    }

    /// True when the surface is smooth (two delta lobes).
    pub fn is_smooth(&self) -> bool {
        self.dist.is_smooth() || self.eta == 1.0
    }

    /// Fresnel reflectance for the cosine `c` between `o` and the (micro)normal.
    fn fresnel(&self, c: f32) -> f32 {
        // fresnel_dielectric takes n_i / n_t
        fresnel_dielectric(c, 1.0 / self.eta)
    }

    /// The generalised half vector of a pair (Walter's `h_t = -(eta_i o + eta_t i)`, turned to
    /// the side of the normal), whether the pair is a reflection, and the value and pdf of the
    /// rough lobes.
    fn rough(&self, o: Vec3, i: Vec3) -> Option<(f32, f32)> {
        if o.z <= 0.0 || i.z == 0.0 {
            return None;
        }
        let reflect = i.z > 0.0;
        let h = if reflect { o + i } else { o + i * self.eta };
        let h = h.normalize_or_zero();
        if h == Vec3::ZERO {
            return None;
        }
        let h = if h.z < 0.0 { -h } else { h };
        let (oh, ih) = (o.dot(h), i.dot(h));
        // the microfacet must face o, and i must be on the side it claims
        if oh <= 0.0 || (reflect && ih <= 0.0) || (!reflect && ih >= 0.0) {
            return None;
        }
        let d = self.dist.d(h);
        let g = self.dist.g(o, i);
        let fr = self.fresnel(oh);
        let vis = self.dist.pdf_normal(o, h);
        if reflect {
            let f = d * g * fr / (4.0 * o.z * i.z);
            let pdf = vis / (4.0 * oh) * fr;
            Some((f, pdf))
        } else {
            // dh/di = |i.h| / (i.h + o.h / eta)^2 (pbrt-v4's form of Walter's Jacobian)
            let denom = ih + oh / self.eta;
            if denom == 0.0 {
                return None;
            }
            let jac = ih.abs() / (denom * denom);
            let t = 1.0 - fr;
            let f = d * g * t * (ih.abs() * oh)
                / (o.z * i.z.abs() * denom * denom)
                / (self.eta * self.eta);
            let pdf = vis * jac * t;
            Some((f, pdf))
        }
    }

    /// `f(wo, wi)`: reflection and transmission through GGX microfacets (0 for smooth glass).
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Color {
        if self.is_smooth() {
            return Color::ZERO;
        }
        let (o, i) = (self.frame.local(wo), self.frame.local(wi));
        match self.rough(o, i) {
            Some((f, _)) if i.z > 0.0 => self.reflect_tint * f,
            Some((f, _)) => self.tint * f,
            None => Color::ZERO,
        }
    }

    /// The solid-angle pdf of sampling `wi`.
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        if self.is_smooth() {
            return 0.0;
        }
        let (o, i) = (self.frame.local(wo), self.frame.local(wi));
        self.rough(o, i).map_or(0.0, |(_, pdf)| pdf)
    }

    /// Reflect with probability `F`, refract otherwise, about the normal (smooth) or a visible
    /// microfacet normal (rough); `u_lobe` makes the choice.
    pub fn sample(&self, wo: Vec3, u_lobe: f32, u: (f32, f32)) -> Option<BsdfSample> {
        let o = self.frame.local(wo);
        if o.z <= 0.0 {
            return None;
        }
        if self.is_smooth() {
            let f = self.fresnel(o.z);
            return if u_lobe < f {
                Some(BsdfSample::delta(
                    self.frame.world(Vec3::new(-o.x, -o.y, o.z)),
                    self.reflect_tint,
                    f,
                ))
            } else {
                let t = refract_local(o, Vec3::Z, self.eta)?;
                Some(BsdfSample {
                    wi: self.frame.world(t).normalize(),
                    weight: self.tint / (self.eta * self.eta),
                    pdf: 1.0 - f,
                    delta: true,
                    eta: self.eta,
                })
            };
        }
        let h = self.dist.sample_normal(o, u);
        if o.dot(h) <= 0.0 {
            return None; // (a visible normal faces o; this guards rounding)
        }
        let fr = self.fresnel(o.dot(h));
        let i = if u_lobe < fr {
            reflect_local(o, h)
        } else {
            refract_local(o, h, self.eta)?.normalize()
        };
        if (u_lobe < fr) != (i.z > 0.0) {
            return None; // the microfacet sent it to the wrong side of the surface
        }
        let (f, pdf) = self.rough(o, i)?;
        if pdf <= 0.0 {
            return None;
        }
        let tint = if i.z > 0.0 {
            self.reflect_tint
        } else {
            self.tint
        };
        Some(BsdfSample {
            wi: self.frame.world(i),
            weight: tint * (f * i.z.abs() / pdf),
            pdf,
            delta: false,
            eta: if i.z > 0.0 { 1.0 } else { self.eta },
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_reflect_tint_colours_only_what_is_reflected() {
        let mut b = DielectricBsdf::new(1.5, 0.0, Color::new(0.5, 0.5, 0.5), Vec3::Z);
        b.reflect_tint = Color::new(1.0, 0.0, 0.25);
        let wo = Vec3::new(0.6, 0.0, 0.8);
        let r = b.sample(wo, 0.0, (0.5, 0.5)).unwrap();
        assert!(r.wi.z > 0.0 && r.weight == Color::new(1.0, 0.0, 0.25));
        let t = b.sample(wo, 0.999, (0.5, 0.5)).unwrap();
        assert!(t.wi.z < 0.0 && t.weight == Color::splat(0.5 / 2.25));
        // rough: the reflection lobe is tinted, the transmission lobe is not
        let mut rough = DielectricBsdf::new(1.5, 0.2, Color::ONE, Vec3::Z);
        rough.reflect_tint = Color::new(1.0, 0.0, 0.25);
        let up = rough.eval(wo, Vec3::new(-0.6, 0.0, 0.8));
        assert!(up.x > 0.0 && up.y == 0.0 && (up.z - 0.25 * up.x).abs() < 1e-6 * up.x);
        let down = rough.eval(wo, Vec3::new(-0.3, 0.0, -0.95).normalize());
        assert!(down.x > 0.0 && down.x == down.y && down.y == down.z);
    }

    #[test]
    fn refraction_obeys_snell() {
        let o = Vec3::new(0.6, 0.0, 0.8);
        let t = refract_local(o, Vec3::Z, 1.5).unwrap();
        assert!((t.length() - 1.0).abs() < 1e-5);
        // sin_t = sin_i / eta, on the far side, continuing the same way
        assert!((t.x.abs() - 0.6 / 1.5).abs() < 1e-5 && t.z < 0.0 && t.x < 0.0);
        // from inside glass at 45 degrees: beyond the critical angle (41.8)
        let o = Vec3::new(1.0, 0.0, 1.0).normalize();
        assert!(refract_local(o, Vec3::Z, 1.0 / 1.5).is_none());
    }

    #[test]
    fn rough_transmission_is_reciprocal_up_to_eta_squared() {
        // Veach's generalised reciprocity for a radiance BTDF: f(o, i) / n_o^2 = f(i, o) / n_i^2,
        // each divided by the index on the side of its first (outgoing) direction
        let (n_out, n_in) = (1.0f32, 1.5f32);
        let outside = DielectricBsdf::new(n_in / n_out, 0.3, Color::ONE, Vec3::Z);
        let inside = DielectricBsdf::new(n_out / n_in, 0.3, Color::ONE, -Vec3::Z);
        let o = Vec3::new(0.3, 0.1, 0.9).normalize();
        for i in [
            Vec3::new(-0.2, 0.0, -0.95).normalize(),
            Vec3::new(0.1, 0.3, -0.8).normalize(),
            Vec3::new(-0.5, -0.1, -0.6).normalize(),
        ] {
            let a = outside.eval(o, i).x / (n_out * n_out);
            let b = inside.eval(i, o).x / (n_in * n_in);
            assert!(a > 0.0 && (a - b).abs() < 1e-4 * a.max(b), "{a} vs {b}");
        }
    }
}
