//! Light leaving the lights: a ray from each kind of light with the densities it was drawn
//! with, for the integrators that start paths at the lights (a light tracer, photon mapping,
//! bidirectional path tracing). pbrt-v4's `SampleLe` and `PDF_Le` in raydiant's terms.
//!
//! A light's emitted power is `int int L cos dA dw`; drawing a ray means drawing where it starts
//! (density `pdf_pos` over area, or 1 for a point light's one point) and where it goes
//! (`pdf_dir` over solid angle, or 1 for a directional light's one direction). The ray then
//! carries `le cos / (pdf_pos pdf_dir)` of power, the estimator a light path starts from.

use super::{concentric_disk, orthonormal_basis, Environment, Falloff, Light};
use crate::math::{Color, Ray, Vec3};
use std::f32::consts::{FRAC_1_PI, PI};

/// A ray leaving a light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EmissionSample {
    /// Where it starts and where it goes (unit direction).
    pub ray: Ray,
    /// The surface normal at the start, on the side the ray leaves by (area lights); `None` for
    /// point, spot, directional and environment lights.
    pub normal: Option<Vec3>,
    /// The radiance (area, directional, environment) or intensity (point, spot) along the ray.
    pub le: Color,
    /// The density of the start: over area, or 1 for a point light's position.
    pub pdf_pos: f32,
    /// The density of the direction: over solid angle, or 1 for a directional light's.
    pub pdf_dir: f32,
}

/// A direction about the unit `axis` with density `cos / pi` (Malley's method).
fn cosine_about(axis: Vec3, u: (f32, f32)) -> (Vec3, f32) {
    let l = crate::material::diffuse::sample_cosine(u);
    let (t, b) = orthonormal_basis(axis);
    (t * l.x + b * l.y + axis * l.z, l.z * FRAC_1_PI)
}

/// A direction uniform on the sphere (density `1 / 4 pi`).
fn uniform_sphere((u, v): (f32, f32)) -> Vec3 {
    let z = 1.0 - 2.0 * u;
    let s = (1.0 - z * z).max(0.0).sqrt();
    let phi = 2.0 * PI * v;
    Vec3::new(s * phi.cos(), s * phi.sin(), z)
}

/// A direction uniform in the cone of half-angle `acos(cos_max)` about the unit `axis`
/// (density `1 / (2 pi (1 - cos_max))`).
fn uniform_cone(axis: Vec3, cos_max: f32, (u, v): (f32, f32)) -> Vec3 {
    let cos = 1.0 - u * (1.0 - cos_max);
    let sin = (1.0 - cos * cos).max(0.0).sqrt();
    let phi = 2.0 * PI * v;
    let (t, b) = orthonormal_basis(axis);
    t * (sin * phi.cos()) + b * (sin * phi.sin()) + axis * cos
}

/// The disk through which light from infinitely far away enters the scene's bounding sphere
/// `(centre, radius)`: perpendicular to `dir` (the way the light travels), on the sphere's side
/// the light comes from. Returns the ray's start for `u` and the disk's density `1 / pi r^2`.
fn entry_disk(dir: Vec3, (centre, radius): (Vec3, f32), u: (f32, f32)) -> (Vec3, f32) {
    let (t, b) = orthonormal_basis(dir);
    let (x, y) = concentric_disk(u.0, u.1);
    let p = centre - dir * radius + (t * x + b * y) * radius;
    (p, 1.0 / (PI * radius * radius))
}

impl Light {
    /// A ray leaving the light, `u_pos` choosing where and `u_dir` which way, with its
    /// densities; `bounds` is the scene's bounding sphere (centre, radius), which a directional
    /// light's rays enter through. `None` where the light sends nothing that way.
    ///
    /// A point or spot light of [`Falloff::None`] (the classic tracer's lights that do not dim
    /// with distance) has no physical emission and sends no rays.
    pub fn sample_le(
        &self,
        u_pos: (f32, f32),
        u_dir: (f32, f32),
        bounds: (Vec3, f32),
    ) -> Option<EmissionSample> {
        match self {
            Light::Point {
                position,
                intensity,
                falloff: Falloff::InverseSquare,
                ..
            } => Some(EmissionSample {
                ray: Ray::new(*position, uniform_sphere(u_dir)),
                normal: None,
                le: *intensity,
                pdf_pos: 1.0,
                pdf_dir: 1.0 / (4.0 * PI),
            }),
            Light::Spot {
                position,
                axis,
                falloff: Falloff::InverseSquare,
                cos_outer,
                ..
            } => {
                let d = uniform_cone(*axis, *cos_outer, u_dir);
                let le = self.intensity_toward(d);
                Some(EmissionSample {
                    ray: Ray::new(*position, d),
                    normal: None,
                    le,
                    pdf_pos: 1.0,
                    pdf_dir: 1.0 / (2.0 * PI * (1.0 - cos_outer)),
                })
            }
            Light::Point { .. } | Light::Spot { .. } => None,
            Light::Directional { to_light, radiance } => {
                let (o, pdf_pos) = entry_disk(-*to_light, bounds, u_pos);
                Some(EmissionSample {
                    ray: Ray::new(o, -*to_light),
                    normal: None,
                    le: *radiance,
                    pdf_pos,
                    pdf_dir: 1.0,
                })
            }
            Light::Area {
                emitter,
                radiance,
                two_sided,
                ..
            } => {
                let (q, n) = emitter.sample(u_pos.0, u_pos.1);
                // a two-sided light picks its side with the first number, reused within it
                let (n, u_dir, side) = if *two_sided {
                    if u_dir.0 < 0.5 {
                        (n, (u_dir.0 * 2.0, u_dir.1), 0.5)
                    } else {
                        (-n, (u_dir.0 * 2.0 - 1.0, u_dir.1), 0.5)
                    }
                } else {
                    (n, u_dir, 1.0)
                };
                let (d, pdf) = cosine_about(n, u_dir);
                if pdf <= 0.0 {
                    return None;
                }
                Some(EmissionSample {
                    ray: Ray::new(q, d),
                    normal: Some(n),
                    le: *radiance,
                    pdf_pos: 1.0 / emitter.area(),
                    pdf_dir: pdf * side,
                })
            }
        }
    }

    /// The densities with which [`Light::sample_le`] would have drawn `ray` (leaving the light's
    /// surface with normal `n` there, for an area light): `(pdf_pos, pdf_dir)`. For the delta
    /// parts (a point light's position, a directional light's direction) they are 0: a ray not
    /// drawn cannot be met by chance.
    pub fn pdf_le(&self, ray: &Ray, n: Vec3, bounds: (Vec3, f32)) -> (f32, f32) {
        match self {
            Light::Point {
                falloff: Falloff::InverseSquare,
                ..
            } => (0.0, 1.0 / (4.0 * PI)),
            Light::Spot {
                axis,
                falloff: Falloff::InverseSquare,
                cos_outer,
                ..
            } => {
                let inside = ray.d.dot(*axis) > *cos_outer;
                (
                    0.0,
                    if inside {
                        1.0 / (2.0 * PI * (1.0 - cos_outer))
                    } else {
                        0.0
                    },
                )
            }
            Light::Point { .. } | Light::Spot { .. } => (0.0, 0.0),
            Light::Directional { .. } => (1.0 / (PI * bounds.1 * bounds.1), 0.0),
            Light::Area {
                emitter, two_sided, ..
            } => {
                let c = ray.d.dot(n);
                let cos = if *two_sided {
                    c.abs() * 0.5
                } else {
                    c.max(0.0)
                };
                (1.0 / emitter.area(), cos * FRAC_1_PI)
            }
        }
    }

    /// A point or spot light's intensity toward the unit direction `d` (the spot's smooth edge
    /// included).
    pub(super) fn intensity_toward(&self, d: Vec3) -> Color {
        match self {
            Light::Spot {
                axis,
                intensity,
                cos_outer,
                cos_inner,
                edge,
                pattern,
                ..
            } => {
                let cos = d.dot(*axis);
                if cos <= *cos_outer {
                    return Color::ZERO;
                }
                let intensity = match pattern {
                    Some(p) => *intensity * p.factor(d, *axis),
                    None => *intensity,
                };
                let s = if cos >= *cos_inner {
                    1.0
                } else if *edge == super::SpotEdge::Linear {
                    // (outer angle - angle) / (outer angle - inner angle)
                    let (outer, inner) = (cos_outer.acos(), cos_inner.acos());
                    ((outer - cos.min(1.0).acos()) / (outer - inner)).clamp(0.0, 1.0)
                } else {
                    let x = (cos - cos_outer) / (cos_inner - cos_outer);
                    x * x * (3.0 - 2.0 * x)
                };
                intensity * s
            }
            Light::Point { intensity, .. } => *intensity,
            _ => Color::ZERO,
        }
    }
}

impl Environment {
    /// A ray of the sky's light entering the scene's bounding sphere `bounds`: its direction
    /// drawn as light sampling draws it (by luminance), its start on the disk perpendicular to
    /// it on the sphere's far side from where it comes.
    pub fn sample_le(
        &self,
        u_pos: (f32, f32),
        u_dir: (f32, f32),
        bounds: (Vec3, f32),
    ) -> Option<EmissionSample> {
        let (wi, pdf) = self.sample(u_dir);
        if !(pdf > 0.0) {
            return None;
        }
        let (o, pdf_pos) = entry_disk(-wi, bounds, u_pos);
        Some(EmissionSample {
            ray: Ray::new(o, -wi),
            normal: None,
            le: self.eval(wi),
            pdf_pos,
            pdf_dir: pdf,
        })
    }

    /// The densities with which [`Environment::sample_le`] would have drawn `ray`.
    pub fn pdf_le(&self, ray: &Ray, bounds: (Vec3, f32)) -> (f32, f32) {
        (1.0 / (PI * bounds.1 * bounds.1), self.pdf(-ray.d))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::light::Emitter;
    use crate::sampler::uniform;

    const BOUNDS: (Vec3, f32) = (Vec3::new(1.0, 2.0, 3.0), 4.0);

    fn lights() -> Vec<(&'static str, Light)> {
        let quad = Emitter::Quad {
            corner: Vec3::ZERO,
            edge_u: Vec3::X * 2.0,
            edge_v: Vec3::Z * 0.5,
        };
        let area = |two_sided| Light::Area {
            object: 0,
            emitter: quad.clone(),
            radiance: Color::splat(3.0),
            samples: 1,
            two_sided,
        };
        vec![
            (
                "point",
                Light::Point {
                    position: Vec3::ONE,
                    intensity: Color::splat(2.0),
                    falloff: Falloff::InverseSquare,
                    body: None,
                },
            ),
            (
                "spot",
                Light::Spot {
                    position: Vec3::ZERO,
                    axis: Vec3::new(0.0, -1.0, 1.0).normalize(),
                    intensity: Color::splat(2.0),
                    falloff: Falloff::InverseSquare,
                    cos_outer: 40f32.to_radians().cos(),
                    cos_inner: 30f32.to_radians().cos(),
                    edge: crate::light::SpotEdge::Smooth,
                    pattern: None,
                },
            ),
            (
                "spot with a gobo",
                Light::Spot {
                    position: Vec3::ZERO,
                    axis: Vec3::new(0.0, -1.0, 1.0).normalize(),
                    intensity: Color::splat(2.0),
                    falloff: Falloff::InverseSquare,
                    cos_outer: 40f32.to_radians().cos(),
                    cos_inner: 30f32.to_radians().cos(),
                    edge: crate::light::SpotEdge::Linear,
                    pattern: Some(std::sync::Arc::new(checks(false))),
                },
            ),
            (
                "projector",
                Light::Spot {
                    position: Vec3::ZERO,
                    axis: Vec3::new(0.0, -1.0, 1.0).normalize(),
                    intensity: Color::splat(2.0),
                    falloff: Falloff::InverseSquare,
                    cos_outer: checks(true).cos_corner(),
                    cos_inner: checks(true).cos_corner(),
                    edge: crate::light::SpotEdge::Smooth,
                    pattern: Some(std::sync::Arc::new(checks(true))),
                },
            ),
            (
                "directional",
                Light::Directional {
                    to_light: Vec3::new(1.0, 2.0, 2.0) / 3.0,
                    radiance: Color::splat(5.0),
                },
            ),
            ("one-sided area", area(false)),
            ("two-sided area", area(true)),
        ]
    }

    /// A picture of 2 x 2 checks, 1 and 0.25, about the lights' axis `(0, -1, 1)`: a gobo
    /// spanning `tan(40 degrees)`, or a slide 1.2 wide and 0.8 high at unit distance.
    fn checks(slide: bool) -> crate::light::Pattern {
        let axis = Vec3::new(0.0, -1.0, 1.0).normalize();
        let u_axis = Vec3::X;
        crate::light::Pattern {
            u_axis,
            v_axis: axis.cross(u_axis),
            tan_half: if slide {
                glam::Vec2::new(0.6, 0.4)
            } else {
                glam::Vec2::splat(40f32.to_radians().tan())
            },
            texture: crate::texture::Texture::Checker {
                even: Color::ONE,
                odd: Color::splat(0.25),
                scale: 2.0,
            },
            slide,
        }
    }

    /// The light's power, analytically: 4 pi I for a point light; for a spot light
    /// `2 pi I (int_{cos_outer}^1 s(c) dc)` with its smooth edge integrated numerically; `pi L
    /// A` per side for an area light; `L pi r^2` through the bounding sphere's disk for a
    /// directional light.
    fn power(light: &Light) -> f32 {
        match light {
            Light::Point { intensity, .. } => 4.0 * PI * intensity.x,
            // a slide: int I dw over the picture = int tex / cos^3 cos^3 dA = I mean(tex) * area
            // of the picture at unit distance (the checks' mean is 0.625)
            Light::Spot {
                intensity,
                pattern: Some(p),
                ..
            } if p.slide => intensity.x * 0.625 * 4.0 * p.tan_half.x * p.tan_half.y,
            // a gobo: the cone numerically, over its angle and around it
            Light::Spot {
                axis,
                cos_outer,
                pattern: Some(_),
                ..
            } => {
                let (t, b) = orthonormal_basis(*axis);
                let (n, m) = (2000, 2000);
                let mut s = 0.0f64;
                for k in 0..n {
                    let c = cos_outer + (1.0 - cos_outer) * (k as f32 + 0.5) / n as f32;
                    let r = (1.0 - c * c).max(0.0).sqrt();
                    for j in 0..m {
                        let phi = 2.0 * PI * (j as f32 + 0.5) / m as f32;
                        let d = *axis * c + (t * phi.cos() + b * phi.sin()) * r;
                        s += light.intensity_toward(d).x as f64;
                    }
                }
                (s * 2.0 * std::f64::consts::PI * (1.0 - *cos_outer as f64) / (n * m) as f64) as f32
            }
            Light::Spot {
                axis, cos_outer, ..
            } => {
                let n = 100_000;
                let (t, _) = orthonormal_basis(*axis);
                let mut s = 0.0f64;
                for k in 0..n {
                    let c = cos_outer + (1.0 - cos_outer) * (k as f32 + 0.5) / n as f32;
                    let d = *axis * c + t * (1.0 - c * c).max(0.0).sqrt();
                    s += light.intensity_toward(d).x as f64 * (1.0 - cos_outer) as f64 / n as f64;
                }
                (2.0 * std::f64::consts::PI * s) as f32
            }
            Light::Directional { radiance, .. } => radiance.x * PI * BOUNDS.1 * BOUNDS.1,
            Light::Area {
                emitter,
                radiance,
                two_sided,
                ..
            } => radiance.x * PI * emitter.area() * if *two_sided { 2.0 } else { 1.0 },
        }
    }

    #[test]
    fn emitted_rays_carry_the_lights_power_and_report_their_densities() {
        for (name, light) in lights() {
            let n = 200_000u32;
            let mut sum = 0.0f64;
            for i in 0..n {
                let u = |d| uniform(9, i, 0, 0, d);
                let Some(e) = light.sample_le((u(0), u(1)), (u(2), u(3)), BOUNDS) else {
                    continue;
                };
                assert!((e.ray.d.length() - 1.0).abs() < 1e-5, "{name}");
                // the power estimator: le cos / (pdf_pos pdf_dir), cos at a surface only
                let cos = e.normal.map_or(1.0, |nrm| nrm.dot(e.ray.d));
                assert!(cos >= 0.0, "{name}: leaves by its normal's side");
                sum += (e.le.x * cos / (e.pdf_pos * e.pdf_dir)) as f64 / n as f64;
                // pdf_le gives the densities sample_le drew with (the delta parts 0)
                let (pp, pd) = light.pdf_le(&e.ray, e.normal.unwrap_or(Vec3::Z), BOUNDS);
                match light {
                    Light::Point { .. } | Light::Spot { .. } => {
                        assert!(pp == 0.0 && (pd - e.pdf_dir).abs() < 1e-5 * pd, "{name}")
                    }
                    Light::Directional { .. } => {
                        assert!((pp - e.pdf_pos).abs() < 1e-5 * pp && pd == 0.0, "{name}")
                    }
                    Light::Area { .. } => assert!(
                        (pp - e.pdf_pos).abs() < 1e-5 * pp
                            && (pd - e.pdf_dir).abs() < 1e-4 * pd.max(1e-3),
                        "{name}: {pd} vs {}",
                        e.pdf_dir
                    ),
                }
                // a directional light's rays start on the bounding sphere's entry disk
                if let Light::Directional { to_light, .. } = light {
                    let off = e.ray.o - (BOUNDS.0 + to_light * BOUNDS.1);
                    assert!(
                        off.dot(to_light).abs() < 1e-3 && off.length() <= BOUNDS.1 * 1.0001,
                        "{name}"
                    );
                }
            }
            let want = power(&light) as f64;
            assert!(
                (sum - want).abs() < 0.01 * want,
                "{name}: power {sum} vs {want}"
            );
        }
    }

    #[test]
    fn a_two_sided_area_light_sends_half_its_rays_each_way() {
        let (_, light) = lights().pop().unwrap();
        let n = 10_000;
        let up = (0..n)
            .filter_map(|i| {
                let u = |d| uniform(4, i, 0, 0, d);
                light.sample_le((u(0), u(1)), (u(2), u(3)), BOUNDS)
            })
            .filter(|e| e.ray.d.y > 0.0)
            .count();
        assert!((up as f32 / n as f32 - 0.5).abs() < 0.02, "{up}");
    }

    #[test]
    fn the_sky_sends_its_light_in_through_the_bounds() {
        // a uniform sky of radiance 1: the power entering a sphere of radius r is L pi r^2 from
        // each of the 4 pi directions
        let env = Environment::new(
            crate::image_io::Image {
                width: 8,
                height: 4,
                pixels: vec![[1.0; 3]; 32],
            },
            1.0,
            0.0,
        );
        let n = 100_000u32;
        let mut sum = 0.0f64;
        for i in 0..n {
            let u = |d| uniform(2, i, 0, 0, d);
            // (a direction exactly at a pole has no density: drawn with probability 0)
            let Some(e) = env.sample_le((u(0), u(1)), (u(2), u(3)), BOUNDS) else {
                continue;
            };
            let (pp, pd) = env.pdf_le(&e.ray, BOUNDS);
            assert!((pp - e.pdf_pos).abs() < 1e-6 * pp && (pd - e.pdf_dir).abs() < 1e-3 * pd);
            sum += (e.le.x / (e.pdf_pos * e.pdf_dir)) as f64 / n as f64;
        }
        let want = (4.0 * PI * PI * BOUNDS.1 * BOUNDS.1) as f64;
        assert!((sum - want).abs() < 0.01 * want, "{sum} vs {want}");
    }
}
