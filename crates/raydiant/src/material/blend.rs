//! A blend of two BSDFs, `f = (1 - w) f_a + w f_b` (Mitsuba's `blendbsdf`, pbrt's mix): sampled
//! by picking one with probability `1 - w` or `w`, and evaluated, for multiple importance
//! sampling, as the same mixture of both pdfs.

use super::{Bsdf, BsdfSample, TransportMode};
use crate::math::{Color, Vec3};

/// `(1 - w) f_a + w f_b`: sampled by choosing one of the two with those probabilities.
pub struct BlendBsdf {
    /// The BSDF of material `a`.
    pub a: Bsdf,
    /// The BSDF of material `b`.
    pub b: Bsdf,
    /// The weight of `b`, in `[0, 1]`.
    pub w: f32,
    /// The shading normal (for the cosine of a sampled direction).
    n: Vec3,
}

impl BlendBsdf {
    /// The shading normal it was made around.
    pub(super) fn normal(&self) -> Vec3 {
        self.n
    }

    /// The blend of `a` and `b` with weight `w` (clamped to `[0, 1]`) around normal `n`.
    pub fn new(a: Bsdf, b: Bsdf, w: f32, n: Vec3) -> BlendBsdf {
        BlendBsdf {
            a,
            b,
            w: if w.is_finite() {
                w.clamp(0.0, 1.0)
            } else {
                0.0
            },
            n,
        }
    }

    /// `f(wo, wi)` for a path carrying `mode`: the blend of the two BSDFs.
    pub fn eval(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> Color {
        self.a.eval_mode(wo, wi, mode) * (1.0 - self.w) + self.b.eval_mode(wo, wi, mode) * self.w
    }

    /// The solid-angle pdf of sampling `wi`: the blend of the two pdfs.
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        self.a.pdf(wo, wi) * (1.0 - self.w) + self.b.pdf(wo, wi) * self.w
    }

    /// `u_lobe` below `w` picks `b`, and is stretched back to `[0, 1)` for that BSDF's own choice.
    pub fn sample(
        &self,
        wo: Vec3,
        u_lobe: f32,
        u: (f32, f32),
        mode: TransportMode,
    ) -> Option<BsdfSample> {
        let w = self.w;
        let (pick_b, u_lobe) = if u_lobe < w {
            (true, u_lobe / w)
        } else {
            (false, (u_lobe - w) / (1.0 - w))
        };
        let u_lobe = u_lobe.clamp(0.0, 1.0 - f32::EPSILON / 2.0);
        let (chosen, p) = if pick_b {
            (&self.b, w)
        } else {
            (&self.a, 1.0 - w)
        };
        let s = chosen.sample_mode(wo, u_lobe, u, mode)?;
        if s.delta {
            // a delta lobe only the chosen BSDF has: f w_c / (pdf w_c) is its own weight
            return Some(BsdfSample {
                pdf: s.pdf * p,
                ..s
            });
        }
        // a smooth direction either BSDF could have drawn: the mixture's f and pdf
        let pdf = self.pdf(wo, s.wi);
        if pdf <= 0.0 {
            return None;
        }
        let cos = self.n.dot(s.wi).abs();
        Some(BsdfSample {
            wi: s.wi,
            weight: self.eval(wo, s.wi, mode) * (cos / pdf),
            pdf,
            delta: false,
            eta: s.eta,
        })
    }
}
