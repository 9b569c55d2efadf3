//! Whitted's recursive ray tracer (1980), as the lecture builds it:
//! `C = C_local + C_reflected + C_transmitted`, with shadow feelers for `C_local`.

use super::{Integrator, Stats};
use crate::material::TotalInternalReflection;
use crate::math::{offset_ray_origin, reflect, refract, Color, Ray, Vec3};
use crate::scene::{Hit, Scene};

pub struct Whitted {
    /// The camera ray has depth 1; a ray deeper than this returns black.
    pub max_depth: u32,
}

impl Integrator for Whitted {
    fn li(&self, scene: &Scene, ray: &Ray, stats: &mut Stats) -> Color {
        stats.camera_rays += 1;
        self.trace(scene, ray, 1, stats)
    }
}

impl Whitted {
    /// The colour seen along `ray`, a ray of generation `depth`.
    pub fn trace(&self, scene: &Scene, ray: &Ray, depth: u32, stats: &mut Stats) -> Color {
        if depth > self.max_depth {
            return Color::ZERO;
        }
        match scene.intersect(ray, f32::INFINITY) {
            None => scene.background.eval(ray.d),
            Some(hit) => self.shade(scene, ray, &hit, depth, stats),
        }
    }

    fn shade(&self, scene: &Scene, ray: &Ray, hit: &Hit, depth: u32, stats: &mut Stats) -> Color {
        let m = &scene.materials[hit.material as usize];
        // Leaving a solid, the ray meets the back of the surface: flip the normals so they face the
        // ray (Heckbert's `if (d < 0) N = -N`), and the relative index becomes `1 / ior`.
        let (n, ng, eta) = if hit.front_face {
            (hit.ns, hit.ng, 1.0 / m.ior)
        } else {
            (-hit.ns, -hit.ng, m.ior)
        };
        let color = m.color.eval(hit.uv);
        let v = -ray.d;

        // C_local = C_ambient + sum over lights of (C_diffuse + C_specular), each light counted only
        // if a shadow feeler from the point reaches it.
        let mut c_local = m.emission + color * scene.ambient_light * m.ambient;
        for light in &scene.lights {
            let Some(ls) = light.sample(hit.p) else {
                continue;
            };
            let n_dot_l = n.dot(ls.wi);
            if n_dot_l <= 0.0 || ls.li == Color::ZERO {
                continue;
            }
            let through = self.shadow_ray(scene, hit.p, ng, ls.wi, ls.dist, light.body(), stats);
            if through == Color::ZERO {
                continue;
            }
            // Lambert: max(0, N.L) color I_light
            let diffuse = color * (m.diffuse * n_dot_l);
            // Phong: k_s (R.V)^p, with R the mirror image of L about N
            let specular = if m.specular != Color::ZERO {
                let r = reflect(-ls.wi, n);
                m.specular * r.dot(v).max(0.0).powf(m.shininess)
            } else {
                Color::ZERO
            };
            c_local += (diffuse + specular) * ls.li * through;
        }

        let mut k_reflect = m.reflect;
        let mut c = c_local;
        // C_transmitted = k_t C(intersect(P, refract(dir, N)))
        if m.transmit != Color::ZERO {
            match refract(ray.d, n, eta) {
                Some(t) => {
                    let t = t.normalize();
                    c += m.transmit * self.spawn(scene, hit.p, ng, t, depth, stats);
                }
                None if m.tir == TotalInternalReflection::Reflect => k_reflect += m.transmit,
                None => {}
            }
        }
        // C_reflected = k_r C(intersect(P, reflect(dir, N)))
        if k_reflect != Color::ZERO {
            let r = reflect(ray.d, n);
            c += k_reflect * self.spawn(scene, hit.p, ng, r, depth, stats);
        }
        c
    }

    /// A reflected or refracted ray from `p`, started off the surface to the side it goes.
    fn spawn(
        &self,
        scene: &Scene,
        p: Vec3,
        ng: Vec3,
        dir: Vec3,
        depth: u32,
        stats: &mut Stats,
    ) -> Color {
        if depth + 1 > self.max_depth {
            return Color::ZERO;
        }
        stats.secondary_rays += 1;
        let ray = Ray::new(offset_ray_origin(p, ng, dir), dir);
        self.trace(scene, &ray, depth + 1, stats)
    }

    /// The lecture's shadow feeler: how much of the light gets from the light to `p` (0 when
    /// something opaque lies between them).
    #[allow(clippy::too_many_arguments)]
    fn shadow_ray(
        &self,
        scene: &Scene,
        p: Vec3,
        ng: Vec3,
        to_light: Vec3,
        dist: f32,
        body: Option<u32>,
        stats: &mut Stats,
    ) -> Color {
        stats.shadow_rays += 1;
        let o = offset_ray_origin(p, ng, to_light);
        let t_max = if dist.is_finite() {
            (dist - (o - p).length()) * (1.0 - 1e-4)
        } else {
            f32::INFINITY
        };
        scene.shadow_transmittance(&Ray::new(o, to_light), t_max, body)
    }
}
