//! Conductors (metals): Fresnel reflectance from a complex index of refraction `eta + i k`, smooth
//! (a mirror) or rough, with the Trowbridge-Reitz (GGX) microfacet distribution and its visible
//! normals sampled (Heitz 2018).

use crate::math::{orthonormal_basis, Color, Vec3};
use std::f32::consts::PI;

/// A metal's complex index of refraction for the red, green and blue primaries.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Metal {
    pub eta: Color,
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
/// Smith `G`; `alpha` below 1e-3 is a perfect mirror.
#[derive(Clone, Debug)]
pub struct ConductorBsdf {
    pub metal: Metal,
    pub alpha: f32,
    /// A tint multiplied in (1 for a physical metal).
    pub tint: Color,
    n: Vec3,
    t: Vec3,
    b: Vec3,
}

impl ConductorBsdf {
    pub fn new(metal: Metal, alpha: f32, tint: Color, n: Vec3) -> ConductorBsdf {
        let (t, b) = orthonormal_basis(n);
        ConductorBsdf {
            metal,
            alpha,
            tint,
            n,
            t,
            b,
        }
    }

    pub fn is_smooth(&self) -> bool {
        self.alpha < 1e-3
    }

    fn local(&self, w: Vec3) -> Vec3 {
        Vec3::new(w.dot(self.t), w.dot(self.b), w.dot(self.n))
    }

    fn world(&self, w: Vec3) -> Vec3 {
        self.t * w.x + self.b * w.y + self.n * w.z
    }

    /// Trowbridge-Reitz: `D(h) = 1 / (pi a^2 cos^4 (1 + tan^2 / a^2)^2)` for a local half vector.
    fn d(&self, h: Vec3) -> f32 {
        let a2 = self.alpha * self.alpha;
        let c2 = h.z * h.z;
        let tan2 = (1.0 - c2).max(0.0) / c2;
        let e = 1.0 + tan2 / a2;
        1.0 / (PI * a2 * c2 * c2 * e * e)
    }

    /// Smith's masking for one direction: `Lambda = (sqrt(1 + a^2 tan^2) - 1) / 2`.
    fn g1(&self, w: Vec3) -> f32 {
        let c2 = w.z * w.z;
        if c2 <= 0.0 {
            return 0.0;
        }
        let tan2 = (1.0 - c2).max(0.0) / c2;
        let lambda = ((1.0 + self.alpha * self.alpha * tan2).sqrt() - 1.0) * 0.5;
        1.0 / (1.0 + lambda)
    }

    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Color {
        if self.is_smooth() {
            return Color::ZERO;
        }
        let (o, i) = (self.local(wo), self.local(wi));
        if o.z <= 0.0 || i.z <= 0.0 {
            return Color::ZERO;
        }
        let h = (o + i).normalize_or_zero();
        if h == Vec3::ZERO {
            return Color::ZERO;
        }
        let f = fresnel_conductor(o.dot(h), &self.metal);
        self.tint * f * (self.d(h) * self.g1(o) * self.g1(i) / (4.0 * o.z * i.z))
    }

    /// The pdf of `sample`: visible normals, `D_o(h) = G1(o) max(0, o.h) D(h) / o.z`, and the
    /// reflection's Jacobian `1 / (4 o.h)`.
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        if self.is_smooth() {
            return 0.0;
        }
        let (o, i) = (self.local(wo), self.local(wi));
        if o.z <= 0.0 || i.z <= 0.0 {
            return 0.0;
        }
        let h = (o + i).normalize_or_zero();
        if h == Vec3::ZERO || h.z <= 0.0 {
            return 0.0;
        }
        let oh = o.dot(h);
        if oh <= 0.0 {
            return 0.0;
        }
        self.g1(o) * self.d(h) / (4.0 * o.z)
    }

    /// Heitz's visible-normal sampling: stretch the view direction to the unit-roughness
    /// configuration, sample a point on the projected hemisphere, unstretch the normal.
    fn sample_h(&self, o: Vec3, (u1, u2): (f32, f32)) -> Vec3 {
        let vh = Vec3::new(self.alpha * o.x, self.alpha * o.y, o.z).normalize();
        let len2 = vh.x * vh.x + vh.y * vh.y;
        let t1 = if len2 > 0.0 {
            Vec3::new(-vh.y, vh.x, 0.0) / len2.sqrt()
        } else {
            Vec3::X
        };
        let t2 = vh.cross(t1);
        let r = u1.sqrt();
        let phi = 2.0 * PI * u2;
        let p1 = r * phi.cos();
        let s = 0.5 * (1.0 + vh.z);
        let p2 = (1.0 - s) * (1.0 - p1 * p1).max(0.0).sqrt() + s * r * phi.sin();
        let nh = t1 * p1 + t2 * p2 + vh * (1.0 - p1 * p1 - p2 * p2).max(0.0).sqrt();
        Vec3::new(self.alpha * nh.x, self.alpha * nh.y, nh.z.max(1e-6)).normalize()
    }

    /// A reflected direction: `(wi, weight = f cos / pdf, pdf, delta)`.
    pub fn sample(&self, wo: Vec3, u: (f32, f32)) -> Option<(Vec3, Color, f32, bool)> {
        let o = self.local(wo);
        if o.z <= 0.0 {
            return None;
        }
        if self.is_smooth() {
            let wi = self.world(Vec3::new(-o.x, -o.y, o.z));
            return Some((
                wi,
                self.tint * fresnel_conductor(o.z, &self.metal),
                1.0,
                true,
            ));
        }
        let h = self.sample_h(o, u);
        let i = h * (2.0 * o.dot(h)) - o;
        if i.z <= 0.0 {
            return None;
        }
        let wi = self.world(i);
        let pdf = self.pdf(wo, wi);
        if pdf <= 0.0 {
            return None;
        }
        Some((wi, self.eval(wo, wi) * (i.z / pdf), pdf, false))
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
    fn ggx_distribution_is_normalised() {
        // the projected distribution integrates to 1: int D(h) cos(theta_h) dw = 1
        for alpha in [0.05f32, 0.2, 0.6, 1.0] {
            let b =
                ConductorBsdf::new(Metal::preset("silver").unwrap(), alpha, Color::ONE, Vec3::Z);
            let (nt, np) = (2000, 8);
            let mut sum = 0.0f64;
            for i in 0..nt {
                let theta = (i as f32 + 0.5) / nt as f32 * PI / 2.0;
                let h = Vec3::new(theta.sin(), 0.0, theta.cos());
                let dw = theta.sin() * (PI / 2.0 / nt as f32) * 2.0 * PI;
                sum += (b.d(h) * h.z * dw) as f64 * np as f64 / np as f64;
            }
            assert!((sum - 1.0).abs() < 0.01, "alpha {alpha}: {sum}");
        }
    }
}
