//! Whitted's recursive ray tracer (1980), as the lecture builds it:
//! `C = C_local + C_reflected + C_transmitted`, with shadow feelers for `C_local`; and the
//! distribution ray tracer's stochastic effects on top of it (Cook, Porter and Carpenter 1984):
//! area lights sampled by `n x n` stratified feelers (soft shadows), and glossy reflection and
//! translucency by rays drawn around the mirror and refraction directions. Depth of field, motion
//! blur and antialiasing come from the camera samples (`render.rs`).

use super::{Integrator, Stats};
use crate::light::Light;
use crate::material::{phong_direction, roughness_to_exponent, TotalInternalReflection};
use crate::math::{offset_ray_origin, reflect, refract, Color, Ray, Vec3};
use crate::sampler::SampleRef;
use crate::scene::{Hit, Scene};
use std::f32::consts::FRAC_1_PI;

/// Whitted's ray tracer with the distribution ray tracer's effects (soft shadows, glossy rays).
pub struct Whitted {
    /// The camera ray has depth 1; a ray deeper than this returns black.
    pub max_depth: u32,
}

/// A branch of the ray tree whose weight (the product of the `k_r` and `k_t` above it) has no
/// channel above this is not traced: it could change no pixel by more than this fraction of the
/// light it would find (Hall and Greenberg's adaptive depth control, 1983). Without it, a glass
/// ball's tree doubles with every level.
pub const MIN_RAY_WEIGHT: f32 = 1e-4;

/// Most rays (camera, reflected and refracted) in one camera sample's ray tree. A tree whose
/// coefficients sum to more than one at each level (reflect 1, transmit 1) grows as `2^depth`
/// whatever the weights; it is cut here and counted in [`Stats::cut_trees`].
pub const MAX_TREE_RAYS: u32 = 4096;

/// A ray of the tree still to be traced: where it goes, its generation and its weight.
#[derive(Clone, Copy)]
struct Branch {
    ray: Ray,
    depth: u32,
    weight: Color,
}

thread_local! {
    /// Each thread's stack of branches still to trace, kept between samples.
    static BRANCHES: std::cell::RefCell<Vec<Branch>> = const { std::cell::RefCell::new(Vec::new()) };
}

impl Integrator for Whitted {
    /// The recursion `C = C_local + k_t C_transmitted + k_r C_reflected` unrolled: every ray of
    /// the tree carries the product of the coefficients above it, so the pixel is the sum of
    /// each ray's `C_local` times its weight. The rays wait on an explicit stack (depth first,
    /// as the recursion visits them), so no depth can overflow the thread's stack.
    fn li(&self, scene: &Scene, ray: &Ray, sample: &SampleRef, stats: &mut Stats) -> Color {
        stats.camera_rays += 1;
        BRANCHES.with(|b| {
            let mut stack = b.borrow_mut();
            stack.clear();
            let mut c = Color::ZERO;
            let (mut rays, mut cut) = (1u32, false);
            let mut next = Some(Branch {
                ray: *ray,
                depth: 1,
                weight: Color::ONE,
            });
            while let Some(br) = next.take().or_else(|| stack.pop()) {
                // (a reflected or refracted ray is counted when it is traced, not when queued:
                // the tree's budget may drop it)
                stats.secondary_rays += (br.depth > 1) as u64;
                let local = match scene.intersect(&br.ray, br.ray.t_max) {
                    None => scene.background.eval(br.ray.d),
                    Some(hit) => {
                        self.shade(scene, &br, &hit, sample, stats, &mut |child: Branch| {
                            if rays >= MAX_TREE_RAYS {
                                cut = true;
                                return;
                            }
                            rays += 1;
                            stack.push(child);
                        })
                    }
                };
                c += br.weight * local;
            }
            stats.cut_trees += cut as u64;
            c
        })
    }
}

/// Sample dimensions: the camera uses 0 (pixel), 1 (lens) and 2 (time); each depth then has a
/// block for its glossy rays and its area-light feelers.
fn dim(depth: u32, k: u32) -> u32 {
    crate::sampler::dims::WHITTED.at(depth, k)
}

impl Whitted {
    /// `C_local` at a hit of the branch `br`; the reflected and refracted rays it spawns go to
    /// `spawn`, weighted.
    fn shade(
        &self,
        scene: &Scene,
        br: &Branch,
        hit: &Hit,
        sample: &SampleRef,
        stats: &mut Stats,
        spawn: &mut dyn FnMut(Branch),
    ) -> Color {
        let (ray, depth) = (&br.ray, br.depth);
        let m = &scene.materials[hit.material as usize];
        // Leaving a solid, the ray meets the back of the surface: flip the normals so they face the
        // ray (Heckbert's `if (d < 0) N = -N`), and the relative index becomes `1 / ior`.
        let tex = hit.tex();
        let ns = m
            .bump_normal(hit.ns, hit.ng, hit.dpdu, hit.dpdv, &tex)
            .unwrap_or_else(|| m.shading_normal(hit.ns, hit.dpdu, hit.bitangent_sign, &tex));
        let (n, ng, eta) = if hit.front_face {
            (ns, hit.ng, 1.0 / m.ior)
        } else {
            (-ns, -hit.ng, m.ior)
        };
        let color = m.color.eval_at(&tex);
        let v = -ray.d;

        // C_local = C_ambient + sum over lights of (C_diffuse + C_specular), each light counted only
        // as far as shadow feelers from the point reach it.
        let mut c_local = m.emitted(&tex) + color * scene.ambient_light * m.ambient;
        // Lambert: max(0, N.L) color I_light; Phong: k_s (R.V)^p I_light, R the mirror image of L
        let brdf = |wi: Vec3, n_dot_l: f32| {
            let diffuse = color * (m.diffuse * n_dot_l);
            let specular = if m.specular != Color::ZERO {
                m.specular * reflect(-wi, n).dot(v).max(0.0).powf(m.shininess)
            } else {
                Color::ZERO
            };
            diffuse + specular
        };
        for (li, light) in scene.lights.iter().enumerate() {
            // The lecture's area light as n x n point lights at stratified points of it. Each
            // stands for area A / n^2 and gives irradiance L cos(theta_light) (A / n^2) / d^2;
            // a Lambertian surface reflects E / pi of it. A point, spot or directional light is
            // one feeler.
            let (ns, per) = match light {
                Light::Area {
                    emitter, samples, ..
                } => {
                    let ns = (*samples).max(1);
                    (ns, Some(emitter.area() / (ns * ns) as f32))
                }
                _ => (1, None),
            };
            for i in 0..ns {
                for j in 0..ns {
                    let u = match per {
                        None => (0.5, 0.5),
                        Some(_) => {
                            let (ju, jv) = if ns == 1 {
                                sample.get2(dim(depth, 2) + 64 * li as u32)
                            } else {
                                let k = (1 << 30)
                                    ^ (depth << 24)
                                    ^ ((li as u32) << 16)
                                    ^ (2 * (i * ns + j));
                                (sample.independent(k), sample.independent(k + 1))
                            };
                            ((i as f32 + ju) / ns as f32, (j as f32 + jv) / ns as f32)
                        }
                    };
                    let Some(ls) = light.sample_li(hit.p, u, 1.0) else {
                        continue;
                    };
                    let n_dot_l = n.dot(ls.wi);
                    if n_dot_l <= 0.0 || (per.is_none() && ls.li == Color::ZERO) {
                        continue;
                    }
                    let (i_light, dist, body) = match per {
                        Some(per) => (
                            ls.li * (ls.cos_light * per / ls.dist2 * FRAC_1_PI),
                            ls.dist * (1.0 - 1e-3),
                            None,
                        ),
                        None => (ls.li, ls.dist, light.body()),
                    };
                    let through = self.shadow_ray(scene, hit, ng, ls.wi, dist, body, stats);
                    if through == Color::ZERO {
                        continue;
                    }
                    c_local += brdf(ls.wi, n_dot_l) * i_light * through;
                }
            }
        }

        let mut k_reflect = m.reflect;
        // a child ray of weight `k` times this one's, started off the surface to the side it
        // goes, at the same moment; not traced below the depth limit or the weight cut-off
        let mut child = |k: Color, dir: Vec3| {
            let weight = br.weight * k;
            if depth + 1 > self.max_depth || !(weight.max_element() > MIN_RAY_WEIGHT) {
                return;
            }
            spawn(Branch {
                ray: Ray::new(offset_ray_origin(hit.p, ng, dir), dir).at_time(ray.time),
                depth: depth + 1,
                weight,
            });
        };
        // C_transmitted = k_t C(intersect(P, refract(dir, N)))
        if m.transmit != Color::ZERO {
            match refract(ray.d, n, eta) {
                Some(t) => {
                    let mut t = t.normalize();
                    if m.transmit_roughness > 0.0 {
                        t = phong_direction(
                            t,
                            roughness_to_exponent(m.transmit_roughness),
                            sample.get2(dim(depth, 1)),
                        );
                        if t.dot(ng) > 0.0 {
                            t = reflect(t, ng); // drawn above the surface: fold it back through
                        }
                    }
                    child(m.transmit, t);
                }
                None if m.tir == TotalInternalReflection::Reflect => k_reflect += m.transmit,
                None => {}
            }
        }
        // C_reflected = k_r C(intersect(P, reflect(dir, N)))
        if k_reflect != Color::ZERO {
            let mut r = reflect(ray.d, n);
            if m.reflect_roughness > 0.0 {
                r = phong_direction(
                    r,
                    roughness_to_exponent(m.reflect_roughness),
                    sample.get2(dim(depth, 0)),
                );
                if r.dot(ng) < 0.0 {
                    r = reflect(r, ng); // drawn below the surface: mirror it back above
                }
            }
            child(k_reflect, r);
        }
        c_local
    }

    /// The lecture's shadow feeler: how much of the light gets from the light to the hit point
    /// (0 when something opaque lies between them).
    #[allow(clippy::too_many_arguments)]
    fn shadow_ray(
        &self,
        scene: &Scene,
        hit: &Hit,
        ng: Vec3,
        to_light: Vec3,
        dist: f32,
        body: Option<u32>,
        stats: &mut Stats,
    ) -> Color {
        stats.shadow_rays += 1;
        let o = offset_ray_origin(hit.p, ng, to_light);
        let t_max = if dist.is_finite() {
            (dist - (o - hit.p).length()) * (1.0 - 1e-4)
        } else {
            f32::INFINITY
        };
        scene.shadow_transmittance(&Ray::new(o, to_light).at_time(hit.time), t_max, body)
    }
}
