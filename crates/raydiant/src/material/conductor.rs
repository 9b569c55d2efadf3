//! Conductors (metals): Fresnel reflectance from a complex index of refraction `eta + i k`, smooth
//! (a mirror) or rough, with the Trowbridge-Reitz (GGX) microfacet distribution and its visible
//! normals sampled (Heitz 2018).

use super::microfacet::{reflect_local, reflection, Frame, Microfacet};
use super::BsdfSample;
use crate::math::{Color, Vec3};

/// A metal's complex index of refraction for the red, green and blue primaries.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Metal {
    /// The real part of the complex index of refraction, per primary.
    pub eta: Color,
    /// The imaginary part (extinction), per primary.
    pub k: Color,
}

impl Metal {
    /// Common metals' indices, averaged over each primary's wavelengths (as in pbrt's and
    /// Mitsuba's RGB modes).
    pub fn preset(name: &str) -> Option<Metal> {
        let m = |e: [f32; 3], k: [f32; 3]| Metal {
            eta: Color::from(e),
            k: Color::from(k),
        };
        Some(match name {
            "gold" => m([0.143, 0.374, 1.442], [3.983, 2.385, 1.603]),
            "silver" => m([0.155, 0.117, 0.138], [4.828, 3.122, 2.147]),
            "copper" => m([0.200, 0.924, 1.102], [3.912, 2.452, 2.142]),
            "aluminium" | "aluminum" => m([1.657, 0.880, 0.521], [9.224, 6.270, 4.837]),
            _ => return None,
        })
    }

    /// The names [`Metal::preset`] knows.
    pub const PRESETS: [&'static str; 4] = ["gold", "silver", "copper", "aluminium"];
}

/// Fresnel reflectance of a conductor for the cosine of the incident angle: the mean of the s
/// and p polarisations for `eta + i k` (pbrt-v3's `FrConductor`, from the outside medium of index 1).
pub fn fresnel_conductor(cos_i: f32, m: &Metal) -> Color {
    let c = cos_i.clamp(0.0, 1.0);
    let (c2, s2) = (c * c, 1.0 - c * c);
    let (eta2, k2) = (m.eta * m.eta, m.k * m.k);
    let t0 = eta2 - k2 - Color::splat(s2);
    let a2b2 = (t0 * t0 + eta2 * k2 * 4.0).powf(0.5);
    let t1 = a2b2 + Color::splat(c2);
    let a = ((a2b2 + t0) * 0.5).max(Color::ZERO).powf(0.5);
    let t2 = a * (2.0 * c);
    let rs = (t1 - t2) / (t1 + t2);
    let t3 = a2b2 * c2 + Color::splat(s2 * s2);
    let t4 = t2 * s2;
    let rp = rs * (t3 - t4) / (t3 + t4);
    (rp + rs) * 0.5
}

/// A conductor at a shading point: `f = D G F / (4 cos_o cos_i)` with GGX `D` and the separable
/// Smith `G`; `alpha` below [`SMOOTH_ALPHA`](super::microfacet::SMOOTH_ALPHA) is a perfect mirror.
#[derive(Clone, Debug)]
pub struct ConductorBsdf {
    /// The metal's complex index.
    pub metal: Metal,
    /// The microfacet distribution (alpha 0: a smooth mirror).
    pub dist: Microfacet,
    /// A tint multiplied in (1 for a physical metal).
    pub tint: Color,
    frame: Frame,
}

impl ConductorBsdf {
    /// The shading normal it was made around.
    pub(super) fn normal(&self) -> Vec3 {
        self.frame.n
    }

    /// A conductor of `metal`, GGX roughness `alpha`, tinted by `tint`, around normal `n`.
    pub fn new(metal: Metal, alpha: f32, tint: Color, n: Vec3) -> ConductorBsdf {
        ConductorBsdf {
            metal,
            dist: Microfacet::new(alpha),
            tint,
            frame: Frame::new(n),
        }
    }

    /// An anisotropic conductor: GGX `dist` in the frame of normal `n` and the surface's
    /// tangent `dpdu` (its `alpha_x` along the tangent).
    pub fn anisotropic(
        metal: Metal,
        dist: Microfacet,
        tint: Color,
        n: Vec3,
        dpdu: Vec3,
    ) -> ConductorBsdf {
        ConductorBsdf {
            metal,
            dist,
            tint,
            frame: Frame::with_tangent(n, dpdu),
        }
    }

    /// True when the surface is a perfect mirror (a delta lobe).
    pub fn is_smooth(&self) -> bool {
        self.dist.is_smooth()
    }

    /// `f(wo, wi)`: Fresnel times the GGX microfacet BRDF (0 for a smooth mirror).
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Color {
        if self.is_smooth() {
            return Color::ZERO;
        }
        let (o, i) = (self.frame.local(wo), self.frame.local(wi));
        match reflection(&self.dist, o, i) {
            Some((f, _, h)) => self.tint * fresnel_conductor(o.dot(h), &self.metal) * f,
            None => Color::ZERO,
        }
    }

    /// The pdf of `sample`: visible normals, and the reflection's Jacobian `1 / (4 o.h)`.
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        if self.is_smooth() {
            return 0.0;
        }
        let (o, i) = (self.frame.local(wo), self.frame.local(wi));
        reflection(&self.dist, o, i).map_or(0.0, |(_, pdf, _)| pdf)
    }

    /// A reflected direction: a mirror, or the reflection about a visible normal.
    pub fn sample(&self, wo: Vec3, u: (f32, f32)) -> Option<BsdfSample> {
        let o = self.frame.local(wo);
        if o.z <= 0.0 {
            return None;
        }
        if self.is_smooth() {
            return Some(BsdfSample::delta(
                self.frame.world(Vec3::new(-o.x, -o.y, o.z)),
                self.tint * fresnel_conductor(o.z, &self.metal),
                1.0,
            ));
        }
        let h = self.dist.sample_normal(o, u);
        let i = reflect_local(o, h);
        let (f, pdf, h) = reflection(&self.dist, o, i)?;
        if pdf <= 0.0 {
            return None;
        }
        let weight = self.tint * fresnel_conductor(o.dot(h), &self.metal) * (f * i.z / pdf);
        Some(BsdfSample::smooth(self.frame.world(i), weight, pdf))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fresnel_at_normal_incidence_matches_the_closed_form() {
        // F(0) = ((eta - 1)^2 + k^2) / ((eta + 1)^2 + k^2)
        let m = Metal::preset("gold").unwrap();
        let f = fresnel_conductor(1.0, &m);
        let want = ((m.eta - 1.0) * (m.eta - 1.0) + m.k * m.k)
            / ((m.eta + 1.0) * (m.eta + 1.0) + m.k * m.k);
        assert!((f - want).abs().max_element() < 1e-4, "{f:?} vs {want:?}");
        // gold is yellow, and every metal reflects everything at grazing angles
        assert!(f.x > f.z && f.y > f.z);
        assert!(
            (fresnel_conductor(0.0, &m) - Color::ONE)
                .abs()
                .max_element()
                < 1e-3
        );
    }

    #[test]
    fn an_anisotropic_highlight_stretches_across_the_tangent() {
        // rough along the tangent (x), smooth across it: the lobe spreads in the x-z plane and
        // stays narrow in y-z
        let gold = Metal::preset("gold").unwrap();
        let b = ConductorBsdf::anisotropic(
            gold,
            Microfacet::anisotropic(0.5, 0.05),
            Color::ONE,
            Vec3::Z,
            Vec3::new(1.0, 0.0, 0.3),
        );
        let wo = Vec3::Z;
        let tilt = |x: f32, y: f32| b.eval(wo, Vec3::new(x, y, 1.0).normalize()).y;
        assert!(
            tilt(0.3, 0.0) > 20.0 * tilt(0.0, 0.3),
            "{} {}",
            tilt(0.3, 0.0),
            tilt(0.0, 0.3)
        );
        // and the same distribution turned a quarter turn with its tangent turns with it
        let turned = ConductorBsdf::anisotropic(
            gold,
            Microfacet::anisotropic(0.5, 0.05),
            Color::ONE,
            Vec3::Z,
            Vec3::Y,
        );
        let t2 = |x: f32, y: f32| turned.eval(wo, Vec3::new(x, y, 1.0).normalize()).y;
        assert!((t2(0.0, 0.3) - tilt(0.3, 0.0)).abs() < 1e-3 * tilt(0.3, 0.0));
    }
}
