//! Light sources of the classic ray tracer: point, directional and spot.

use crate::math::{Color, Vec3};

/// How a point or spot light's intensity falls with distance `r`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Falloff {
    /// `I / r^2`: physically right.
    InverseSquare,
    /// `I`: the classic (and POV-Ray's default) choice.
    None,
}

impl Falloff {
    #[inline]
    fn apply(self, i: Color, dist2: f32) -> Color {
        match self {
            Falloff::InverseSquare => i / dist2,
            Falloff::None => i,
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub enum Light {
    Point {
        position: Vec3,
        intensity: Color,
        falloff: Falloff,
        /// The object that is this light's visible body (a glowing sphere around it, as in
        /// Heckbert's program): a shadow feeler whose first hit is this object reaches the light.
        body: Option<u32>,
    },
    Directional {
        /// Unit vector toward the light (opposite to the direction the light travels).
        to_light: Vec3,
        radiance: Color,
    },
    Spot {
        position: Vec3,
        /// Unit vector along the cone's axis, away from the light.
        axis: Vec3,
        intensity: Color,
        falloff: Falloff,
        /// Cosine of the half-angle outside which there is no light.
        cos_outer: f32,
        /// Cosine of the half-angle inside which the light is full.
        cos_inner: f32,
    },
}

/// Light arriving at a point from one light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightSample {
    /// Unit direction from the point toward the light, `L`.
    pub wi: Vec3,
    /// Distance to the light (infinite for a directional light).
    pub dist: f32,
    /// Incident light `I_light` at the point, before the cosine and shadowing.
    pub li: Color,
}

impl Light {
    /// The light arriving at `p`, or `None` where it gives none (outside a spot's cone).
    #[inline]
    pub fn sample(&self, p: Vec3) -> Option<LightSample> {
        match self {
            Light::Point {
                position,
                intensity,
                falloff,
                ..
            } => {
                let v = *position - p;
                let d2 = v.length_squared();
                let dist = d2.sqrt();
                Some(LightSample {
                    wi: v / dist,
                    dist,
                    li: falloff.apply(*intensity, d2),
                })
            }
            Light::Directional { to_light, radiance } => Some(LightSample {
                wi: *to_light,
                dist: f32::INFINITY,
                li: *radiance,
            }),
            Light::Spot {
                position,
                axis,
                intensity,
                falloff,
                cos_outer,
                cos_inner,
            } => {
                let v = *position - p;
                let d2 = v.length_squared();
                let dist = d2.sqrt();
                let wi = v / dist;
                let cos = -wi.dot(*axis);
                if cos <= *cos_outer {
                    return None;
                }
                // smooth edge between the outer and inner cone
                let s = if cos >= *cos_inner {
                    1.0
                } else {
                    let x = (cos - cos_outer) / (cos_inner - cos_outer);
                    x * x * (3.0 - 2.0 * x)
                };
                Some(LightSample {
                    wi,
                    dist,
                    li: falloff.apply(*intensity * s, d2),
                })
            }
        }
    }

    /// The object whose hit by a shadow feeler counts as reaching the light.
    pub fn body(&self) -> Option<u32> {
        match self {
            Light::Point { body, .. } => *body,
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_square_and_none() {
        let l = |falloff| Light::Point {
            position: Vec3::new(0.0, 2.0, 0.0),
            intensity: Color::ONE,
            falloff,
            body: None,
        };
        let s = l(Falloff::InverseSquare).sample(Vec3::ZERO).unwrap();
        assert!((s.li.x - 0.25).abs() < 1e-6 && (s.dist - 2.0).abs() < 1e-6);
        assert_eq!(s.wi, Vec3::Y);
        assert_eq!(l(Falloff::None).sample(Vec3::ZERO).unwrap().li, Color::ONE);
    }

    #[test]
    fn spot_cone() {
        let l = Light::Spot {
            position: Vec3::new(0.0, 1.0, 0.0),
            axis: -Vec3::Y,
            intensity: Color::ONE,
            falloff: Falloff::None,
            cos_outer: 30f32.to_radians().cos(),
            cos_inner: 20f32.to_radians().cos(),
        };
        assert_eq!(l.sample(Vec3::ZERO).unwrap().li, Color::ONE);
        let edge = l
            .sample(Vec3::new(25f32.to_radians().tan(), 0.0, 0.0))
            .unwrap();
        assert!(edge.li.x > 0.0 && edge.li.x < 1.0);
        assert!(l.sample(Vec3::new(1.0, 0.0, 0.0)).is_none());
    }
}
