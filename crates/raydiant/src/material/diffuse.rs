//! Lambert's diffuse reflection: `f = rho / pi`, the same radiance in every direction, drawn by
//! cosine-weighted hemisphere sampling.

use super::microfacet::Frame;
use super::BsdfSample;
use crate::math::{Color, Vec3};
use std::f32::consts::FRAC_1_PI;

/// A local direction (z up) with density `cos(theta) / pi`: Malley's method, a point of the unit
/// disk (Shirley's concentric map) lifted to the hemisphere.
#[inline]
pub fn sample_cosine((u, v): (f32, f32)) -> Vec3 {
    let (x, y) = crate::math::concentric_disk(u, v);
    let z = (1.0 - x * x - y * y).max(0.0).sqrt();
    Vec3::new(x, y, z)
}

/// A Lambertian surface of albedo `rho`.
#[derive(Clone, Debug)]
pub struct DiffuseBsdf {
    /// Reflectance, each channel in `[0, 1]`.
    pub albedo: Color,
    frame: Frame,
}

impl DiffuseBsdf {
    /// The shading normal it was made around.
    pub(super) fn normal(&self) -> Vec3 {
        self.frame.n
    }

    /// A Lambertian surface of `albedo` around normal `n`.
    pub fn new(albedo: Color, n: Vec3) -> DiffuseBsdf {
        DiffuseBsdf {
            albedo: albedo.clamp(Color::ZERO, Color::ONE),
            frame: Frame::new(n),
        }
    }

    /// `f = albedo / pi` above the surface, 0 below.
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Color {
        let n = self.frame.n;
        if n.dot(wo) <= 0.0 || n.dot(wi) <= 0.0 {
            return Color::ZERO;
        }
        self.albedo * FRAC_1_PI
    }

    /// `cos(theta) / pi` above the surface (cosine-weighted sampling).
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        let n = self.frame.n;
        if n.dot(wo) <= 0.0 {
            return 0.0;
        }
        n.dot(wi).max(0.0) * FRAC_1_PI
    }

    /// `f cos / pdf = rho`: the weight of a cosine-sampled direction is the albedo.
    pub fn sample(&self, wo: Vec3, u: (f32, f32)) -> Option<BsdfSample> {
        if self.frame.n.dot(wo) <= 0.0 {
            return None;
        }
        let l = sample_cosine(u);
        if l.z <= 0.0 {
            return None;
        }
        Some(BsdfSample::smooth(
            self.frame.world(l),
            self.albedo,
            l.z * FRAC_1_PI,
        ))
    }
}
