//! Unbiased Monte Carlo path tracing (Kajiya 1986) with next-event estimation: at each bounce a
//! shadow ray to a point of a light chosen in proportion to its power, and a ray drawn from the
//! BSDF; the two estimates of the light reaching the point are combined by multiple importance
//! sampling with the power heuristic (Veach 1995). Russian roulette ends paths whose throughput
//! has become small, without bias.

use super::{Integrator, Stats};
use crate::material::Bsdf;
use crate::math::{offset_ray_origin, Color, Ray};
use crate::sampler::SampleRef;
use crate::scene::{Background, Scene};

/// The path tracer: Kajiya's estimator with next-event estimation, MIS and Russian roulette.
pub struct PathTracer {
    /// Longest path, in segments from the camera (1: direct lighting).
    pub max_depth: u32,
    /// Lights the camera sees directly are black ([`crate::scene::RenderSettings::hide_emitters`]).
    pub hide_emitters: bool,
}

/// Veach's power heuristic with exponent 2: `w_a = p_a^2 / (p_a^2 + p_b^2)`, computed as
/// `1 / (1 + (p_b / p_a)^2)` so that huge pdfs (a light seen from a point of the floor a million
/// units away) do not overflow the squares into `inf / inf`.
#[inline]
pub fn power_heuristic(pa: f32, pb: f32) -> f32 {
    if !(pa > 0.0) {
        return 0.0;
    }
    let r = pb / pa;
    if r.is_nan() {
        return 0.5; // both infinite
    }
    1.0 / (1.0 + r * r)
}

/// The vertices whose light points are asked for from memory before the path starts.
const EARLY_VERTICES: usize = 4;

/// Sample dimensions of a path vertex at `depth`: light choice, light point, BSDF lobe and
/// direction, Russian roulette.
fn dim(depth: u32, k: u32) -> u32 {
    crate::sampler::dims::PATH.at(depth, k)
}

impl Integrator for PathTracer {
    fn li(&self, scene: &Scene, camera_ray: &Ray, sample: &SampleRef, stats: &mut Stats) -> Color {
        stats.camera_rays += 1;
        let lights = scene.light_power();
        let mut l = Color::ZERO;
        let mut beta = Color::ONE;
        let mut ray = *camera_ray;
        // how the last direction was chosen: its BSDF pdf (solid angle), or None for a delta lobe
        // or the camera (emission then counts in full)
        let mut last_pdf: Option<f32> = None;
        // the product of eta^2 over the refractions so far
        let mut eta_scale = 1.0f32;
        // `max_depth` segments from the camera end at vertex `max_depth - 1`, whose light
        // sampling and BSDF ray both look for the light reaching it; that last BSDF ray is still
        // traced, for the light it finds only (pbrt-v4's way), so that the weights of the two
        // strategies still sum to one there. (Without it the cut loses the BSDF's share of the
        // direct light at every last vertex: a diffuse quad under a uniform sky came out at
        // 0.089 of 0.5 with `max_depth = 1`.)
        // the points that next-event estimation will draw on the lights do not depend on the
        // hits: for an emissive mesh (a random triangle each, a cache miss) the first vertices'
        // are asked for now, and arrive while the rays are traced
        let mut early = [None; EARLY_VERTICES];
        if lights.has_triangles() {
            for (depth, u) in early.iter_mut().enumerate().take(self.max_depth as usize) {
                let d = depth as u32;
                let u_light = sample.get2(dim(d, 1));
                lights.prefetch(scene, || sample.get1(dim(d, 0)), u_light);
                *u = Some(u_light);
            }
        }
        // the absorption of the medium the ray travels in (inside a closed surface of a
        // material that absorbs), for Beer's law along each segment
        let mut inside: Option<Color> = None;
        for depth in 0..=self.max_depth {
            // this vertex's numbers for the light point and the BSDF direction, drawn before the
            // ray is traced: they do not depend on the hit, and the processor computes them
            // while it waits on the traversal (dimensions are numbered, so the order of the
            // calls changes no value)
            let u_bsdf = sample.get2(dim(depth, 3));
            let u_light = match early.get(depth as usize) {
                Some(Some(u)) => *u,
                _ => sample.get2(dim(depth, 1)),
            };
            let Some(hit) = scene.intersect(&ray, ray.t_max) else {
                // the sky: weighted against the chance that light sampling found the same direction
                let w = match (&scene.background, last_pdf) {
                    (Background::Environment(env), Some(pdf_bsdf)) => {
                        power_heuristic(pdf_bsdf, lights.pdf_env(env, ray.d))
                    }
                    _ => 1.0,
                };
                if !(self.hide_emitters && depth == 0) {
                    l += beta * scene.background.eval(ray.d) * w;
                }
                break;
            };
            if let Some(sigma) = inside {
                // Beer's law: what a segment of length d keeps, exp(-sigma d)
                let d = hit.t * ray.d.length();
                beta *= Color::new(
                    (-sigma.x * d).exp(),
                    (-sigma.y * d).exp(),
                    (-sigma.z * d).exp(),
                );
            }
            let m = &scene.materials[hit.material as usize];
            // light emitted by the surface hit, toward the ray. An area light emits on its front
            // side only unless it is two-sided (the sides its sampling counts); other glowing
            // surfaces on both sides.
            let le = m.emitted(&hit.tex());
            if le != Color::ZERO && !(self.hide_emitters && depth == 0) {
                let w = match (lights.index_of(hit.object), last_pdf) {
                    _ if !lights.emits_toward(hit.object, hit.front_face) => 0.0,
                    (Some(k), Some(pdf_bsdf)) => {
                        power_heuristic(pdf_bsdf, lights.pdf_li(scene, k, ray.o, &hit))
                    }
                    _ => 1.0,
                };
                l += beta * le * w;
            }
            if depth == self.max_depth {
                break; // the ray past the last vertex: its light only
            }
            // the light for next-event estimation, drawn first (it does not depend on the
            // BSDF, and the work on the BSDF below overlaps its reads)
            let drawn = lights.draw(scene, || sample.get1(dim(depth, 0)), u_light);
            let (sp, ng) = super::shading_point(m, &hit, -ray.d);
            let n = sp.n;
            let bsdf = Bsdf::new(&scene.materials, hit.material, &sp);
            let wo = -ray.d;

            // the direction the path goes on in, drawn from the BSDF now though it is used after
            // the light sampling: the two do not depend on each other, so the processor works
            // out this long chain (a division, polynomials, a square root) while the shadow
            // feeler is traced. (The lobe's number only for a BSDF with a choice of lobes.)
            let u_lobe = if bsdf.has_lobes() {
                sample.get1(dim(depth, 2))
            } else {
                0.5
            };
            let next = bsdf.sample(wo, u_lobe, u_bsdf);

            // next-event estimation: one light, chosen in proportion to its power, weighted
            // against the BSDF's chance of finding it; the delta lights, which nothing else finds
            let v = super::Vertex {
                p: hit.p,
                n,
                ng,
                wo,
                bsdf: &bsdf,
                time: ray.time,
            };
            v.add_direct(scene, drawn, true, beta, &mut l, stats);

            // continue the path in the direction drawn above
            let Some(bs) = next else {
                break;
            };
            beta *= bs.weight;
            last_pdf = (!bs.delta).then_some(bs.pdf);
            // through an absorbing surface: into its medium from the front, out from the back
            if let Some(sigma) = m.absorption {
                if bs.wi.dot(ng) < 0.0 {
                    inside = hit.front_face.then_some(sigma);
                }
            }
            if beta == Color::ZERO {
                break;
            }
            // a refraction scales radiance by 1 / eta^2; undone for the roulette (pbrt's
            // etaScale), so that paths inside glass are not killed for it
            eta_scale *= bs.eta * bs.eta;
            // Russian roulette from the second vertex on (pbrt-v4's rule): continue with
            // probability q, the largest channel of the throughput, and divide by it to stay
            // unbiased. (The largest channel, not the luminance: a path off the red wall carries
            // red light that luminance would call dim and cut, at a high price in red noise.)
            if depth >= 1 {
                let q = (beta.max_element() * eta_scale).clamp(0.05, 1.0);
                if sample.get1(dim(depth, 4)) >= q {
                    break;
                }
                beta /= q;
            }
            stats.secondary_rays += 1;
            ray = Ray::new(offset_ray_origin(hit.p, ng, bs.wi), bs.wi).at_time(ray.time);
        }
        l
    }
}

#[cfg(test)]
mod tests {
    use super::power_heuristic;

    #[test]
    fn power_heuristic_weights_sum_to_one_and_never_overflow() {
        for (a, b) in [
            (1.0, 1.0),
            (2.0, 1.0),
            (1e-30, 3.0),
            (2e22, 5e21),
            (f32::INFINITY, 1.0),
            (1e38, 1e38),
        ] {
            let (wa, wb) = (power_heuristic(a, b), power_heuristic(b, a));
            assert!(wa.is_finite() && wb.is_finite(), "{a} {b}");
            assert!((wa + wb - 1.0).abs() < 1e-5, "{a} {b}: {wa} + {wb}");
        }
        assert_eq!(power_heuristic(0.0, 1.0), 0.0);
        assert!((power_heuristic(3.0, 1.0) - 0.9).abs() < 1e-6);
    }
}
