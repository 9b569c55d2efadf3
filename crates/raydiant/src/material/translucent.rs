//! Diffuse transmission (a lampshade, a leaf, paper): Lambert's law on both sides. Of the light
//! arriving, a share `R` is scattered back uniformly in radiance, `f = R / pi`, and a share `T`
//! leaves the other side the same way, `f = T / pi`. Each side is drawn by cosine-weighted
//! sampling, chosen in proportion to the larger channel of `R` and of `T` (pbrt-v4's
//! `diffusetransmission`).

use super::diffuse::sample_cosine;
use super::microfacet::Frame;
use super::BsdfSample;
use crate::math::{Color, Vec3};
use std::f32::consts::FRAC_1_PI;

/// A surface reflecting `reflectance` and transmitting `transmittance`, both diffusely.
#[derive(Clone, Debug)]
pub struct DiffuseTransmissionBsdf {
    /// `R`, each channel in `[0, 1]`.
    pub reflectance: Color,
    /// `T`, each channel in `[0, 1]`, with `R + T <= 1`.
    pub transmittance: Color,
    frame: Frame,
}

impl DiffuseTransmissionBsdf {
    /// The shading normal it was made around.
    pub(super) fn normal(&self) -> Vec3 {
        self.frame.n
    }

    /// `R` and `T` around the shading normal `n` (on `wo`'s side); where `R + T` exceeds 1 in a
    /// channel, both are scaled down so that the surface makes no light.
    pub fn new(reflectance: Color, transmittance: Color, n: Vec3) -> DiffuseTransmissionBsdf {
        let (r, t) = (
            reflectance.clamp(Color::ZERO, Color::ONE),
            transmittance.clamp(Color::ZERO, Color::ONE),
        );
        let sum = (r + t).max(Color::ONE);
        DiffuseTransmissionBsdf {
            reflectance: r / sum,
            transmittance: t / sum,
            frame: Frame::new(n),
        }
    }

    /// The probability of drawing a reflected direction.
    fn p_reflect(&self) -> f32 {
        let (r, t) = (
            self.reflectance.max_element(),
            self.transmittance.max_element(),
        );
        if r + t > 0.0 {
            r / (r + t)
        } else {
            0.0
        }
    }

    /// `R / pi` on `wo`'s side, `T / pi` on the other.
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Color {
        let (o, i) = (self.frame.n.dot(wo), self.frame.n.dot(wi));
        if o <= 0.0 || i == 0.0 {
            return Color::ZERO;
        }
        if i > 0.0 {
            self.reflectance * FRAC_1_PI
        } else {
            self.transmittance * FRAC_1_PI
        }
    }

    /// The side's probability times `|cos| / pi`.
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        let (o, i) = (self.frame.n.dot(wo), self.frame.n.dot(wi));
        if o <= 0.0 || (self.reflectance + self.transmittance).max_element() == 0.0 {
            return 0.0;
        }
        let p = self.p_reflect();
        let side = if i > 0.0 { p } else { 1.0 - p };
        side * i.abs() * FRAC_1_PI
    }

    /// Picks a side by `u_lobe`, then a cosine-weighted direction on it: the weight is that
    /// side's `R` or `T` over the side's probability.
    pub fn sample(&self, wo: Vec3, u_lobe: f32, u: (f32, f32)) -> Option<BsdfSample> {
        if self.frame.n.dot(wo) <= 0.0 {
            return None;
        }
        let p = self.p_reflect();
        let l = sample_cosine(u);
        if l.z <= 0.0 || (self.reflectance + self.transmittance).max_element() == 0.0 {
            return None;
        }
        let (l, weight, side) = if u_lobe < p {
            (l, self.reflectance / p, p)
        } else {
            (
                Vec3::new(l.x, l.y, -l.z),
                self.transmittance / (1.0 - p),
                1.0 - p,
            )
        };
        Some(BsdfSample::smooth(
            self.frame.world(l),
            weight,
            side * l.z.abs() * FRAC_1_PI,
        ))
    }
}
