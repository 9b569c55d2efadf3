//! What the microfacet BSDFs share: a shading frame, and the Trowbridge-Reitz (GGX) distribution
//! of microfacet normals with Smith's masking and Heitz's sampling of the visible normals.

use crate::math::{orthonormal_basis, Vec3};
use std::f32::consts::PI;

/// An orthonormal frame around the shading normal `n`: directions go to local coordinates with
/// `z` along `n`, where the BSDFs are written.
#[derive(Clone, Copy, Debug)]
pub struct Frame {
    /// Tangent.
    pub t: Vec3,
    /// Bitangent.
    pub b: Vec3,
    /// Normal.
    pub n: Vec3,
}

impl Frame {
    /// A frame around the unit normal `n`.
    pub fn new(n: Vec3) -> Frame {
        let (t, b) = orthonormal_basis(n);
        Frame { t, b, n }
    }

    /// A frame around `n` whose tangent is `t` made perpendicular to `n` (Gram-Schmidt): an
    /// anisotropic BSDF's axes follow the surface's `dp/du`. A `t` along `n`, or zero, gives
    /// [`Frame::new`]'s.
    pub fn with_tangent(n: Vec3, t: Vec3) -> Frame {
        let t = (t - n * n.dot(t)).normalize_or_zero();
        if t == Vec3::ZERO || !t.is_finite() {
            return Frame::new(n);
        }
        Frame {
            t,
            b: n.cross(t),
            n,
        }
    }

    /// `w` in the frame's coordinates (`z` along the normal).
    #[inline]
    pub fn local(&self, w: Vec3) -> Vec3 {
        Vec3::new(w.dot(self.t), w.dot(self.b), w.dot(self.n))
    }

    /// `w` from the frame's coordinates back to the world.
    #[inline]
    pub fn world(&self, w: Vec3) -> Vec3 {
        self.t * w.x + self.b * w.y + self.n * w.z
    }
}

/// Below this `alpha` a surface is treated as perfectly smooth (a delta lobe).
pub const SMOOTH_ALPHA: f32 = 1e-3;

/// Trowbridge-Reitz (GGX) with roughness `alpha` (the slope scale; `alpha = roughness^2`),
/// the same in every direction or, anisotropic, `alpha_x` along the frame's tangent and
/// `alpha_y` along its bitangent (brushed metal: the highlight stretched across the brushing).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ggx {
    /// GGX `alpha` along the tangent (roughness squared).
    pub alpha_x: f32,
    /// GGX `alpha` along the bitangent.
    pub alpha_y: f32,
}

impl Ggx {
    /// The isotropic distribution of `alpha`.
    pub fn new(alpha: f32) -> Ggx {
        Ggx {
            alpha_x: alpha,
            alpha_y: alpha,
        }
    }

    /// The anisotropic distribution of `alpha_x` along the tangent, `alpha_y` across it.
    pub fn anisotropic(alpha_x: f32, alpha_y: f32) -> Ggx {
        Ggx { alpha_x, alpha_y }
    }

    /// True when both alphas are so small the surface is treated as smooth (a delta lobe).
    pub fn is_smooth(&self) -> bool {
        self.alpha_x.max(self.alpha_y) < SMOOTH_ALPHA
    }

    /// `D(h) = 1 / (pi a_x a_y cos^4 (1 + tan^2 (cos^2 phi / a_x^2 + sin^2 phi / a_y^2))^2)`
    /// for a local half vector (`z > 0`); with `a_x = a_y = a` the isotropic
    /// `1 / (pi a^2 cos^4 (1 + tan^2 / a^2)^2)`.
    pub fn d(&self, h: Vec3) -> f32 {
        let c2 = h.z * h.z;
        if c2 <= 0.0 {
            return 0.0;
        }
        let (ax, ay) = (self.alpha_x, self.alpha_y);
        // tan^2 (cos^2 phi / a_x^2 + sin^2 phi / a_y^2) = (x^2 / a_x^2 + y^2 / a_y^2) / z^2
        let e = 1.0 + (h.x * h.x / (ax * ax) + h.y * h.y / (ay * ay)) / c2;
        1.0 / (PI * ax * ay * c2 * c2 * e * e)
    }

    /// Smith's masking of one direction, either side: `G1 = 1 / (1 + Lambda)` with
    /// `Lambda = (sqrt(1 + a^2 tan^2) - 1) / 2`, `a^2 = cos^2 phi a_x^2 + sin^2 phi a_y^2` the
    /// roughness in the direction's azimuth.
    pub fn g1(&self, w: Vec3) -> f32 {
        let c2 = w.z * w.z;
        if c2 <= 0.0 {
            return 0.0;
        }
        // a^2 tan^2 = (a_x^2 x^2 + a_y^2 y^2) / z^2
        let a2t2 = (self.alpha_x * self.alpha_x * w.x * w.x
            + self.alpha_y * self.alpha_y * w.y * w.y)
            / c2;
        let lambda = ((1.0 + a2t2).sqrt() - 1.0) * 0.5;
        1.0 / (1.0 + lambda)
    }

    /// The separable masking-shadowing `G = G1(o) G1(i)`.
    pub fn g(&self, o: Vec3, i: Vec3) -> f32 {
        self.g1(o) * self.g1(i)
    }

    /// The density of visible normals seen from `o` (`o.z > 0`): `D_o(h) = G1(o) max(0, o.h) D(h)
    /// / o.z`, the pdf of [`Ggx::sample_visible`].
    pub fn pdf_visible(&self, o: Vec3, h: Vec3) -> f32 {
        let oh = o.dot(h);
        if oh <= 0.0 || o.z <= 0.0 {
            return 0.0;
        }
        self.g1(o) * oh * self.d(h) / o.z
    }

    /// Heitz's visible-normal sampling: stretch the view direction to the unit-roughness
    /// configuration, sample a point on the projected hemisphere, unstretch the normal.
    pub fn sample_visible(&self, o: Vec3, (u1, u2): (f32, f32)) -> Vec3 {
        let vh = Vec3::new(self.alpha_x * o.x, self.alpha_y * o.y, o.z).normalize();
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
        Vec3::new(self.alpha_x * nh.x, self.alpha_y * nh.y, nh.z.max(1e-6)).normalize()
    }
}

/// The GGX reflection lobe `f = D(h) G(o, i) F / (4 o.z i.z)` without its Fresnel factor, and the
/// pdf of drawing `i` by reflecting `o` about a visible normal: `D_o(h) / (4 o.h)` (the Jacobian of
/// the reflection). `None` unless both directions are above the surface.
pub fn reflection(ggx: &Ggx, o: Vec3, i: Vec3) -> Option<(f32, f32, Vec3)> {
    if o.z <= 0.0 || i.z <= 0.0 {
        return None;
    }
    let h = (o + i).normalize_or_zero();
    if h == Vec3::ZERO || h.z <= 0.0 {
        return None;
    }
    let oh = o.dot(h);
    if oh <= 0.0 {
        return None;
    }
    let f = ggx.d(h) * ggx.g(o, i) / (4.0 * o.z * i.z);
    let pdf = ggx.pdf_visible(o, h) / (4.0 * oh);
    Some((f, pdf, h))
}

/// Reflects local `o` about `h`.
#[inline]
pub fn reflect_local(o: Vec3, h: Vec3) -> Vec3 {
    h * (2.0 * o.dot(h)) - o
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `int f(h) dw` over the upper hemisphere by the midpoint rule on an `nt x np` grid of
    /// theta and phi.
    fn over_hemisphere(nt: u32, np: u32, f: impl Fn(Vec3) -> f32) -> f64 {
        let mut sum = 0.0f64;
        for a in 0..nt {
            let theta = (a as f32 + 0.5) / nt as f32 * PI / 2.0;
            for b in 0..np {
                let phi = (b as f32 + 0.5) / np as f32 * 2.0 * PI;
                let h = Vec3::new(
                    theta.sin() * phi.cos(),
                    theta.sin() * phi.sin(),
                    theta.cos(),
                );
                let dw = theta.sin() * (PI / 2.0 / nt as f32) * (2.0 * PI / np as f32);
                sum += (f(h) * dw) as f64;
            }
        }
        sum
    }

    #[test]
    fn ggx_distribution_is_normalised() {
        // the projected distribution integrates to 1: int D(h) cos(theta_h) dw = 1
        for alpha in [0.05f32, 0.2, 0.6, 1.0] {
            let g = Ggx::new(alpha);
            let nt = 4000;
            let mut sum = 0.0f64;
            for i in 0..nt {
                let theta = (i as f32 + 0.5) / nt as f32 * PI / 2.0;
                let h = Vec3::new(theta.sin(), 0.0, theta.cos());
                let dw = theta.sin() * (PI / 2.0 / nt as f32) * 2.0 * PI;
                sum += (g.d(h) * h.z * dw) as f64;
            }
            assert!((sum - 1.0).abs() < 0.01, "alpha {alpha}: {sum}");
        }
        // anisotropic: over theta and phi
        for (ax, ay) in [(0.1f32, 0.4f32), (0.5, 0.05)] {
            let g = Ggx::anisotropic(ax, ay);
            let sum = over_hemisphere(1000, 400, |h| g.d(h) * h.z);
            assert!((sum - 1.0).abs() < 0.01, "alpha {ax} {ay}: {sum}");
        }
    }

    #[test]
    fn visible_normals_integrate_to_one() {
        // int D_o(h) dw_h = 1 for any o: the projected area of the visible microfacets is o.z
        for g in [
            Ggx::new(0.1),
            Ggx::new(0.5),
            Ggx::anisotropic(0.1, 0.5),
            Ggx::anisotropic(0.6, 0.2),
        ] {
            let o = Vec3::new(0.6, 0.0, 0.8);
            let sum = over_hemisphere(400, 200, |h| g.pdf_visible(o, h));
            assert!((sum - 1.0).abs() < 0.01, "{g:?}: {sum}");
        }
    }
}
