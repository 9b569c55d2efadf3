//! A thin dielectric sheet (a window pane, a soap film): two parallel interfaces so close that
//! light leaves on the far side in the direction it came, without refraction's bend. Each
//! crossing reflects `R = F(cos)` of what arrives, so the light that bounces between the faces
//! adds up as a geometric series: reflected `R' = R + T^2 R / (1 - R^2)` (with `T = 1 - R`),
//! transmitted `T' = 1 - R'`. Both lobes are deltas (pbrt-v4's `thindielectric`).

use super::microfacet::Frame;
use super::{fresnel_dielectric, BsdfSample};
use crate::math::{Color, Vec3};

/// A thin sheet of index `eta` (over the outside's), its transmission tinted by `tint`.
#[derive(Clone, Debug)]
pub struct ThinDielectricBsdf {
    /// The sheet's index over the outside's.
    pub eta: f32,
    /// Tints what passes through.
    pub tint: Color,
    /// Tints what is reflected (1 for a physical pane; Mitsuba's `specular_reflectance`).
    pub reflect_tint: Color,
    frame: Frame,
}

impl ThinDielectricBsdf {
    /// The shading normal it was made around.
    pub(super) fn normal(&self) -> Vec3 {
        self.frame.n
    }

    /// A sheet of index `eta` around the shading normal `n` (on `wo`'s side).
    pub fn new(eta: f32, tint: Color, n: Vec3) -> ThinDielectricBsdf {
        ThinDielectricBsdf {
            eta,
            tint: tint.clamp(Color::ZERO, Color::ONE),
            reflect_tint: Color::ONE,
            frame: Frame::new(n),
        }
    }

    /// The sheet's reflectance `R'` for the cosine `c` (the series over both faces).
    pub fn reflectance(&self, c: f32) -> f32 {
        let r = fresnel_dielectric(c, 1.0 / self.eta);
        if r >= 1.0 {
            return 1.0;
        }
        let t = 1.0 - r;
        r + t * t * r / (1.0 - r * r)
    }

    /// Draws the mirror direction with probability `R'`, else the straight-through one; either
    /// carries weight 1 (times the tint of its side).
    pub fn sample(&self, wo: Vec3, u_lobe: f32) -> Option<BsdfSample> {
        let o = self.frame.local(wo);
        if o.z <= 0.0 {
            return None;
        }
        let r = self.reflectance(o.z);
        if u_lobe < r {
            let wi = self.frame.world(Vec3::new(-o.x, -o.y, o.z));
            Some(BsdfSample::delta(wi, self.reflect_tint, r))
        } else {
            Some(BsdfSample::delta(-wo, self.tint, 1.0 - r))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_pane_reflects_about_twice_one_face_and_passes_the_rest_straight() {
        let b = ThinDielectricBsdf::new(1.5, Color::ONE, Vec3::Z);
        // at normal incidence one face reflects 4%; two faces with the series 2R / (1 + R)
        let r0 = b.reflectance(1.0);
        assert!((r0 - 2.0 * 0.04 / 1.04).abs() < 1e-5, "{r0}");
        let wo = Vec3::new(0.6, 0.0, 0.8);
        let (mut refl, mut through) = (0.0, 0.0);
        let n = 10_000;
        for k in 0..n {
            let s = b.sample(wo, (k as f32 + 0.5) / n as f32).unwrap();
            assert!(s.delta && s.weight == Color::ONE && s.eta == 1.0);
            if s.wi.z > 0.0 {
                assert!((s.wi - Vec3::new(-0.6, 0.0, 0.8)).length() < 1e-6);
                refl += 1.0 / n as f32;
            } else {
                assert_eq!(s.wi, -wo, "no bend");
                through += 1.0 / n as f32;
            }
        }
        let r = b.reflectance(0.8);
        assert!((refl - r).abs() < 1e-3 && (refl + through - 1.0).abs() < 1e-4);
        // an index of 1 is no surface at all
        assert!(ThinDielectricBsdf::new(1.0, Color::ONE, Vec3::Z).reflectance(0.3) < 1e-6);
    }
}
